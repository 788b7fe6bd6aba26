//! PNG plots of simulated trajectories like the study's Fig. 6.
//!
//! One colour per agent, group members share one; the start is a big circle, the end a small
//! dot; obstacles in ink, the section dashed grey; axes in metres with ticks and labels; a
//! legend on the right. Text is DejaVu Sans ([`crate::text`]), colours come from
//! [`crate::palette`].
//!
//! Takes plain data ([`Scene`], local metres), so this crate does not depend on the simulation:
//! the server turns a `shyway_sim::Outcome` into a [`Scene`].

use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash, Transform};

use crate::palette;
use crate::text;

/// One agent's trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track<'a> {
    /// Positions `[x, y]` in metres, one per recorded time step.
    pub samples: &'a [[f64; 2]],
    /// Kind name, shown in the legend.
    pub kind: &'a str,
    /// Group: the members of one group share a colour and a legend row.
    pub group: Option<u32>,
}

/// What a trajectory plot shows, in local metres.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene<'a> {
    /// The agents, in request order (legend rows are numbered by this index).
    pub tracks: Vec<Track<'a>>,
    /// Obstacle segments `[x1, y1, x2, y2]`.
    pub obstacles: &'a [[f64; 4]],
    /// The section line `[x1, y1, x2, y2]`, drawn dashed.
    pub section: Option<[f64; 4]>,
}

/// Text size in pixels for a bitmap-era `scale` (1 or 2): the cap height of DejaVu Sans at this
/// size is about the 7 px per scale step the old 5x7 labels had.
fn text_size(scale: f32) -> f32 {
    10.0 * scale
}

/// Draws `s` with the top of its capitals at `y` (the layout below was made for top-aligned
/// labels).
fn put_text(pm: &mut Pixmap, s: &str, x: f32, y: f32, scale: f32, color: Color) {
    text::draw_text(pm, s, x, y + 7.0 * scale, text_size(scale), color);
}

fn text_width(s: &str, scale: f32) -> f32 {
    text::text_width(s, text_size(scale))
}

fn nice_step(range: f64, target: f64) -> f64 {
    let raw = (range / target).max(1e-9);
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let n = if f < 1.5 {
        1.0
    } else if f < 3.5 {
        2.0
    } else if f < 7.5 {
        5.0
    } else {
        10.0
    };
    n * mag
}

fn fmt_tick(v: f64, step: f64) -> String {
    if step >= 1.0 {
        format!("{}", v.round() as i64)
    } else {
        let d = (-step.log10().floor()) as usize;
        format!("{v:.d$}")
    }
}

/// Largest picture side, pixels (a 8192 x 8192 picture is 256 MiB of pixels).
pub const MAX_SIDE: u32 = 8192;

/// Render the trajectories of `scene` as a PNG of `width` x `height` pixels (each at least 200 x
/// 150, at most [`MAX_SIDE`]; values outside are raised or lowered).
pub fn trajectories_png(scene: &Scene<'_>, width: u32, height: u32) -> Vec<u8> {
    let (w, h) = (width.clamp(200, MAX_SIDE), height.clamp(150, MAX_SIDE));
    let mut pm = Pixmap::new(w, h).expect("non-zero size");
    pm.fill(palette::paper());
    let scale_txt = if w >= 600 { 2.0 } else { 1.0 };
    let (ml, mr, mt, mb) = (
        16.0 + 8.0 * 6.0 * scale_txt as f64,
        26.0 * 6.0 * scale_txt as f64,
        14.0,
        24.0 + 14.0 * scale_txt as f64,
    );
    let plot_w = (w as f64 - ml - mr).max(50.0);
    let plot_h = (h as f64 - mt - mb).max(50.0);

    // data bounds
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    let mut grow = |p: [f64; 2]| {
        x0 = x0.min(p[0]);
        y0 = y0.min(p[1]);
        x1 = x1.max(p[0]);
        y1 = y1.max(p[1]);
    };
    for a in &scene.tracks {
        a.samples.iter().for_each(|p| grow(*p));
    }
    for o in scene.obstacles {
        grow([o[0], o[1]]);
        grow([o[2], o[3]]);
    }
    if x0 > x1 {
        (x0, y0, x1, y1) = (0.0, 0.0, 1.0, 1.0);
    }
    let pad = 0.05 * (x1 - x0).max(y1 - y0).max(1.0);
    (x0, y0, x1, y1) = (x0 - pad, y0 - pad, x1 + pad, y1 + pad);
    // equal aspect ratio
    let s = (plot_w / (x1 - x0)).min(plot_h / (y1 - y0));
    let cx = (x0 + x1) / 2.0;
    let cy = (y0 + y1) / 2.0;
    let (x0, x1) = (cx - plot_w / s / 2.0, cx + plot_w / s / 2.0);
    let (y0, y1) = (cy - plot_h / s / 2.0, cy + plot_h / s / 2.0);
    let tx = |x: f64| (ml + (x - x0) * s) as f32;
    let ty = |y: f64| (mt + plot_h - (y - y0) * s) as f32;

    let black = palette::ink();
    let grey = palette::muted();
    let light = palette::grid();
    let mut paint = Paint {
        anti_alias: true,
        ..Paint::default()
    };

    // grid and ticks
    let sx = nice_step(x1 - x0, 8.0);
    let sy = nice_step(y1 - y0, 6.0);
    let thin = Stroke {
        width: 1.0,
        ..Stroke::default()
    };
    let mut k = (x0 / sx).ceil() as i64;
    while (k as f64) * sx <= x1 {
        let x = k as f64 * sx;
        let mut pb = PathBuilder::new();
        pb.move_to(tx(x), ty(y0));
        pb.line_to(tx(x), ty(y1));
        if let Some(p) = pb.finish() {
            paint.set_color(light);
            pm.stroke_path(&p, &paint, &thin, Transform::identity(), None);
        }
        let l = fmt_tick(x, sx);
        put_text(
            &mut pm,
            &l,
            tx(x) - text_width(&l, scale_txt) / 2.0,
            ty(y0) + 4.0,
            scale_txt,
            black,
        );
        k += 1;
    }
    let mut k = (y0 / sy).ceil() as i64;
    while (k as f64) * sy <= y1 {
        let y = k as f64 * sy;
        let mut pb = PathBuilder::new();
        pb.move_to(tx(x0), ty(y));
        pb.line_to(tx(x1), ty(y));
        if let Some(p) = pb.finish() {
            paint.set_color(light);
            pm.stroke_path(&p, &paint, &thin, Transform::identity(), None);
        }
        let l = fmt_tick(y, sy);
        put_text(
            &mut pm,
            &l,
            tx(x0) - text_width(&l, scale_txt) - 4.0,
            ty(y) - 3.5 * scale_txt,
            scale_txt,
            black,
        );
        k += 1;
    }
    // frame
    if let Some(r) = Rect::from_ltrb(tx(x0), ty(y1), tx(x1), ty(y0)) {
        let p = PathBuilder::from_rect(r);
        paint.set_color(black);
        pm.stroke_path(&p, &paint, &thin, Transform::identity(), None);
    }
    let xl = "x (m)";
    put_text(
        &mut pm,
        xl,
        tx((x0 + x1) / 2.0) - text_width(xl, scale_txt) / 2.0,
        ty(y0) + 8.0 + 8.0 * scale_txt,
        scale_txt,
        black,
    );
    put_text(&mut pm, "y (m)", 4.0, mt as f32, scale_txt, black);

    // section
    if let Some(l) = scene.section {
        let mut pb = PathBuilder::new();
        pb.move_to(tx(l[0]), ty(l[1]));
        pb.line_to(tx(l[2]), ty(l[3]));
        if let Some(p) = pb.finish() {
            let st = Stroke {
                width: 2.0,
                dash: StrokeDash::new(vec![6.0, 4.0], 0.0),
                ..Stroke::default()
            };
            paint.set_color(grey);
            pm.stroke_path(&p, &paint, &st, Transform::identity(), None);
        }
    }
    // obstacles
    let thick = Stroke {
        width: 4.0,
        ..Stroke::default()
    };
    for o in scene.obstacles {
        let mut pb = PathBuilder::new();
        pb.move_to(tx(o[0]), ty(o[1]));
        pb.line_to(tx(o[2]), ty(o[3]));
        if let Some(p) = pb.finish() {
            paint.set_color(black);
            pm.stroke_path(&p, &paint, &thick, Transform::identity(), None);
        }
    }

    // colours: one per agent, shared within a group
    let mut keys: Vec<(Option<u32>, usize)> = Vec::new();
    let color_idx: Vec<usize> = scene
        .tracks
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let key = match a.group {
                Some(g) => (Some(g), usize::MAX),
                None => (None, i),
            };
            match keys.iter().position(|k| *k == key) {
                Some(p) => p,
                None => {
                    keys.push(key);
                    keys.len() - 1
                }
            }
        })
        .collect();
    let col = |k: usize| palette::series(k, 255);
    let line = Stroke {
        width: 2.0,
        ..Stroke::default()
    };
    for (i, a) in scene.tracks.iter().enumerate() {
        paint.set_color(col(color_idx[i]));
        if a.samples.len() >= 2 {
            let mut pb = PathBuilder::new();
            pb.move_to(tx(a.samples[0][0]), ty(a.samples[0][1]));
            for p in &a.samples[1..] {
                pb.line_to(tx(p[0]), ty(p[1]));
            }
            if let Some(p) = pb.finish() {
                pm.stroke_path(&p, &paint, &line, Transform::identity(), None);
            }
        }
        if let Some(st) = a.samples.first()
            && let Some(c) = PathBuilder::from_circle(tx(st[0]), ty(st[1]), 7.0)
        {
            pm.fill_path(&c, &paint, FillRule::Winding, Transform::identity(), None);
        }
        if let Some(en) = a.samples.last()
            && let Some(c) = PathBuilder::from_circle(tx(en[0]), ty(en[1]), 3.0)
        {
            paint.set_color(black);
            pm.fill_path(&c, &paint, FillRule::Winding, Transform::identity(), None);
            paint.set_color(col(color_idx[i]));
            if let Some(c2) = PathBuilder::from_circle(tx(en[0]), ty(en[1]), 2.0) {
                pm.fill_path(&c2, &paint, FillRule::Winding, Transform::identity(), None);
            }
        }
    }

    // legend
    let lx = (ml + plot_w + 14.0) as f32;
    let mut ly = mt as f32;
    let row = 10.0 * scale_txt + 4.0;
    let max_rows = ((h as f32 - ly - 3.0 * row) / row).max(1.0) as usize;
    for (n, key) in keys.iter().enumerate() {
        if n + 1 >= max_rows && keys.len() > max_rows {
            put_text(
                &mut pm,
                &format!("+{} more", keys.len() - n),
                lx,
                ly,
                scale_txt,
                black,
            );
            ly += row;
            break;
        }
        let members: Vec<usize> = (0..scene.tracks.len())
            .filter(|&i| color_idx[i] == n)
            .collect();
        let kind = scene.tracks[members[0]].kind;
        let label = match key.0 {
            Some(g) => format!("G{g} {kind} ×{}", members.len()),
            None => format!("{} {kind}", members[0]),
        };
        paint.set_color(col(n));
        if let Some(r) = Rect::from_xywh(lx, ly, 7.0 * scale_txt, 7.0 * scale_txt) {
            pm.fill_rect(r, &paint, Transform::identity(), None);
        }
        let short: String = label.chars().take(20).collect();
        put_text(&mut pm, &short, lx + 10.0 * scale_txt, ly, scale_txt, black);
        ly += row;
    }
    ly += row / 2.0;
    paint.set_color(grey);
    if let Some(c) = PathBuilder::from_circle(lx + 4.0, ly + 3.5 * scale_txt, 7.0) {
        pm.fill_path(&c, &paint, FillRule::Winding, Transform::identity(), None);
    }
    put_text(
        &mut pm,
        "start",
        lx + 14.0 + 4.0 * scale_txt,
        ly,
        scale_txt,
        black,
    );
    ly += row + 4.0;
    if let Some(c) = PathBuilder::from_circle(lx + 4.0, ly + 3.5 * scale_txt, 3.0) {
        pm.fill_path(&c, &paint, FillRule::Winding, Transform::identity(), None);
    }
    put_text(
        &mut pm,
        "end",
        lx + 14.0 + 4.0 * scale_txt,
        ly,
        scale_txt,
        black,
    );

    pm.encode_png().unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two agents crossing and a group of two walking side by side, a wall and a section.
    fn scene<'a>(tracks: &'a [Vec<[f64; 2]>], obstacles: &'a [[f64; 4]]) -> Scene<'a> {
        let kinds = ["pedestrian", "type1", "pedestrian", "pedestrian"];
        let groups = [None, None, Some(7), Some(7)];
        Scene {
            tracks: tracks
                .iter()
                .zip(kinds)
                .zip(groups)
                .map(|((s, kind), group)| Track {
                    samples: s,
                    kind,
                    group,
                })
                .collect(),
            obstacles,
            section: Some([5.0, -3.0, 5.0, 3.0]),
        }
    }

    fn tracks() -> Vec<Vec<[f64; 2]>> {
        let line = |y0: f64, dx: f64, dy: f64| -> Vec<[f64; 2]> {
            (0..40)
                .map(|k| [k as f64 * dx, y0 + k as f64 * dy])
                .collect()
        };
        vec![
            line(-2.0, 0.25, 0.1),
            line(2.0, 0.25, -0.1),
            line(-1.0, 0.2, 0.0),
            line(-0.5, 0.2, 0.0),
        ]
    }

    fn has(pm: &Pixmap, rgb: (u8, u8, u8)) -> bool {
        pm.pixels().iter().any(|p| {
            let c = p.demultiply();
            (c.red(), c.green(), c.blue()) == rgb && c.alpha() == 255
        })
    }

    #[test]
    fn png_size_colours_and_determinism() {
        let t = tracks();
        let obstacles = [[0.0, 4.0, 10.0, 4.0]];
        let s = scene(&t, &obstacles);
        let png = trajectories_png(&s, 640, 480);
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        assert!(png.len() > 1000);
        assert_eq!(
            png,
            trajectories_png(&s, 640, 480),
            "same input, same bytes"
        );
        let pm = Pixmap::decode_png(&png).unwrap();
        assert_eq!((pm.width(), pm.height()), (640, 480));
        // three colours: one per lone agent, one shared by the group; no fourth
        for k in 0..3 {
            assert!(has(&pm, palette::SERIES[k]), "colour {k} missing");
        }
        assert!(!has(&pm, palette::SERIES[3]), "the group has one colour");
        let ink = palette::ink();
        let ink = (
            (ink.red() * 255.0) as u8,
            (ink.green() * 255.0) as u8,
            (ink.blue() * 255.0) as u8,
        );
        assert!(has(&pm, ink), "obstacles, frame and text in ink");
    }

    #[test]
    fn sizes_are_clamped_and_empty_scenes_render() {
        let png = trajectories_png(&Scene::default(), 10, 100_000);
        let pm = Pixmap::decode_png(&png).unwrap();
        assert_eq!((pm.width(), pm.height()), (200, MAX_SIDE));
        let t = tracks();
        let small = trajectories_png(&scene(&t, &[]), 300, 200);
        let pm = Pixmap::decode_png(&small).unwrap();
        assert_eq!((pm.width(), pm.height()), (300, 200));
    }

    #[test]
    fn many_agents_fold_the_legend() {
        let t: Vec<Vec<[f64; 2]>> = (0..60)
            .map(|k| vec![[0.0, k as f64], [10.0, k as f64]])
            .collect();
        let s = Scene {
            tracks: t
                .iter()
                .map(|s| Track {
                    samples: s,
                    kind: "pedestrian",
                    group: None,
                })
                .collect(),
            ..Scene::default()
        };
        let pm = Pixmap::decode_png(&trajectories_png(&s, 400, 300)).unwrap();
        assert_eq!((pm.width(), pm.height()), (400, 300));
        for k in 0..palette::SERIES.len() {
            assert!(has(&pm, palette::SERIES[k]), "colour {k} missing");
        }
    }
}
