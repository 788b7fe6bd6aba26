//! PNG plots of trajectories like the study's Fig. 6 (feature `render`, tiny-skia).
//!
//! One colour per agent, group members share one; the start is a big circle, the end a small
//! dot; obstacles black, the section dashed grey; axes in metres with ticks and labels from a
//! tiny built-in 5x7 bitmap font; a legend on the right.

use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash, Transform};

use crate::outcome::Outcome;

const PALETTE: [(u8, u8, u8); 12] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
    (0, 0, 128),
    (128, 0, 0),
];

/// 5x7 glyphs, one `u8` per row (low 5 bits, MSB = left column).
fn glyph(c: char) -> [u8; 7] {
    match c.to_ascii_uppercase() {
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        ':' => [0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        '_' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F],
        '+' => [0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00],
        ',' => [0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08],
        _ => [0; 7],
    }
}

fn text(pm: &mut Pixmap, s: &str, x: f32, y: f32, scale: f32, color: Color) {
    let mut paint = Paint::default();
    paint.set_color(color);
    for (k, c) in s.chars().enumerate() {
        let g = glyph(c);
        let ox = x + k as f32 * 6.0 * scale;
        for (row, bits) in g.iter().enumerate() {
            for col in 0..5 {
                if bits & (0x10 >> col) != 0
                    && let Some(r) = Rect::from_xywh(
                        ox + col as f32 * scale,
                        y + row as f32 * scale,
                        scale,
                        scale,
                    )
                {
                    pm.fill_rect(r, &paint, Transform::identity(), None);
                }
            }
        }
    }
}

fn text_width(s: &str, scale: f32) -> f32 {
    s.chars().count() as f32 * 6.0 * scale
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

/// Render the trajectories of `out` as a PNG of `width` x `height` pixels (each at least 200 x
/// 150, at most [`MAX_SIDE`]; values outside are raised or lowered).
pub fn trajectories_png(out: &Outcome, width: u32, height: u32) -> Vec<u8> {
    let (w, h) = (width.clamp(200, MAX_SIDE), height.clamp(150, MAX_SIDE));
    let mut pm = Pixmap::new(w, h).expect("non-zero size");
    pm.fill(Color::WHITE);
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
    for a in &out.agents {
        a.samples.iter().for_each(|p| grow(*p));
    }
    for o in &out.obstacles {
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

    let black = Color::from_rgba8(0, 0, 0, 255);
    let grey = Color::from_rgba8(150, 150, 150, 255);
    let light = Color::from_rgba8(230, 230, 230, 255);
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
        text(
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
        text(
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
    let xl = "X (M)";
    text(
        &mut pm,
        xl,
        tx((x0 + x1) / 2.0) - text_width(xl, scale_txt) / 2.0,
        ty(y0) + 8.0 + 8.0 * scale_txt,
        scale_txt,
        black,
    );
    text(&mut pm, "Y (M)", 4.0, mt as f32, scale_txt, black);

    // section
    if let Some(sec) = &out.section {
        let l = sec.line;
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
    for o in &out.obstacles {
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
    let color_idx: Vec<usize> = out
        .agents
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
    let col = |k: usize| {
        let (r, g, b) = PALETTE[k % PALETTE.len()];
        Color::from_rgba8(r, g, b, 255)
    };
    let line = Stroke {
        width: 2.0,
        ..Stroke::default()
    };
    for (i, a) in out.agents.iter().enumerate() {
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
            text(
                &mut pm,
                &format!("+{} MORE", keys.len() - n),
                lx,
                ly,
                scale_txt,
                black,
            );
            ly += row;
            break;
        }
        let members: Vec<usize> = (0..out.agents.len())
            .filter(|&i| color_idx[i] == n)
            .collect();
        let kind = &out.agents[members[0]].kind;
        let label = match key.0 {
            Some(g) => format!("G{g} {kind} X{}", members.len()),
            None => format!("{} {kind}", members[0]),
        };
        paint.set_color(col(n));
        if let Some(r) = Rect::from_xywh(lx, ly, 7.0 * scale_txt, 7.0 * scale_txt) {
            pm.fill_rect(r, &paint, Transform::identity(), None);
        }
        let short: String = label.chars().take(20).collect();
        text(&mut pm, &short, lx + 10.0 * scale_txt, ly, scale_txt, black);
        ly += row;
    }
    ly += row / 2.0;
    paint.set_color(grey);
    if let Some(c) = PathBuilder::from_circle(lx + 4.0, ly + 3.5 * scale_txt, 7.0) {
        pm.fill_path(&c, &paint, FillRule::Winding, Transform::identity(), None);
    }
    text(
        &mut pm,
        "START",
        lx + 14.0 + 4.0 * scale_txt,
        ly,
        scale_txt,
        black,
    );
    ly += row + 4.0;
    if let Some(c) = PathBuilder::from_circle(lx + 4.0, ly + 3.5 * scale_txt, 3.0) {
        pm.fill_path(&c, &paint, FillRule::Winding, Transform::identity(), None);
    }
    text(
        &mut pm,
        "END",
        lx + 14.0 + 4.0 * scale_txt,
        ly,
        scale_txt,
        black,
    );

    pm.encode_png().unwrap_or_default()
}
