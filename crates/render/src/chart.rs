//! Small statistical charts for reports (distributions of the evaluation's increments).
//!
//! They take plain numbers; the text is DejaVu Sans ([`crate::text`]) and the colours come from
//! [`crate::palette`].

use crate::palette;
use crate::text::{draw_text, text_width};
use tiny_skia::{Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};

/// One histogram panel per series, stacked, sharing the x axis (in the series' unit).
///
/// Bins are 1 unit wide up to the 98th percentile of all values; the rest falls in the
/// last bin, which is labelled as such.
pub fn histograms_png(names: &[&str], series: &[Vec<f64>], x_label: &str) -> Vec<u8> {
    let (w, panel_h, top, left, right, bottom) = (900u32, 170u32, 50u32, 70u32, 30u32, 60u32);
    let h = top + panel_h * series.len().max(1) as u32 + bottom;
    let mut pm = Pixmap::new(w, h).expect("non-zero size");
    pm.fill(palette::paper());
    let black = palette::ink();
    let mut all: Vec<f64> = series
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    all.sort_by(f64::total_cmp);
    let hi = all
        .get((all.len() * 98 / 100).min(all.len().saturating_sub(1)))
        .copied()
        .unwrap_or(1.0)
        .max(1.0);
    let bins = (hi.ceil() as usize).clamp(5, 60);
    let bin_w = hi.ceil() / bins as f64;
    draw_text(&mut pm, x_label, left as f32, 28.0, 18.0, black);
    let plot_w = (w - left - right) as f32;
    for (k, (name, values)) in names.iter().zip(series).enumerate() {
        let y0 = (top + panel_h * k as u32) as f32;
        let mut counts = vec![0usize; bins];
        for v in values.iter().filter(|v| v.is_finite()) {
            let b = ((v.max(0.0) / bin_w) as usize).min(bins - 1);
            counts[b] += 1;
        }
        let max = counts.iter().copied().max().unwrap_or(1).max(1) as f32;
        let mut paint = Paint::default();
        paint.set_color(palette::series(k, 220));
        let bar_w = plot_w / bins as f32;
        let inner_h = panel_h as f32 - 40.0;
        for (i, c) in counts.iter().enumerate() {
            let bh = inner_h * *c as f32 / max;
            if let Some(rect) = Rect::from_xywh(
                left as f32 + i as f32 * bar_w + 1.0,
                y0 + 20.0 + inner_h - bh,
                bar_w - 2.0,
                bh.max(0.5),
            ) {
                pm.fill_rect(rect, &paint, Transform::identity(), None);
            }
        }
        let mean = values.iter().sum::<f64>() / values.len().max(1) as f64;
        let mut sorted = values.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
        let label = format!(
            "{name}: n = {}, mean {mean:.2}, median {median:.2}, max count {}",
            values.len(),
            max as usize
        );
        draw_text(&mut pm, &label, left as f32 + 6.0, y0 + 16.0, 14.0, black);
        axis(&mut pm, left as f32, y0 + 20.0 + inner_h, plot_w);
        let mean_x = left as f32 + (mean / (bin_w * bins as f64)) as f32 * plot_w;
        let mut mp = Paint::default();
        let mut mean_ink = palette::ink();
        mean_ink.set_alpha(200.0 / 255.0);
        mp.set_color(mean_ink);
        if let Some(path) = line(mean_x, y0 + 20.0, mean_x, y0 + 20.0 + inner_h) {
            pm.stroke_path(
                &path,
                &mp,
                &Stroke {
                    width: 1.5,
                    ..Stroke::default()
                },
                Transform::identity(),
                None,
            );
        }
    }
    let base_y = (top + panel_h * series.len() as u32) as f32;
    for i in 0..=5 {
        let v = hi.ceil() * i as f64 / 5.0;
        let label = if i == 5 {
            format!("{v:.0}+")
        } else {
            format!("{v:.0}")
        };
        let x = left as f32 + plot_w * i as f32 / 5.0 - text_width(&label, 13.0) / 2.0;
        draw_text(&mut pm, &label, x, base_y + 8.0, 13.0, black);
    }
    draw_text(
        &mut pm,
        "vertical line: mean",
        left as f32,
        base_y + 34.0,
        12.0,
        black,
    );
    pm.encode_png()
        .expect("PNG encoding of an in-memory pixmap")
}

fn line(x0: f32, y0: f32, x1: f32, y1: f32) -> Option<tiny_skia::Path> {
    let mut pb = PathBuilder::new();
    pb.move_to(x0, y0);
    pb.line_to(x1, y1);
    pb.finish()
}

fn axis(pm: &mut Pixmap, x: f32, y: f32, w: f32) {
    let mut p = Paint::default();
    p.set_color(palette::ink());
    if let Some(path) = line(x, y, x + w, y) {
        pm.stroke_path(
            &path,
            &p,
            &Stroke {
                width: 1.0,
                ..Stroke::default()
            },
            Transform::identity(),
            None,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histograms_size_colours_and_determinism() {
        let a: Vec<f64> = (0..200).map(|k| (k % 37) as f64 * 0.7).collect();
        let b: Vec<f64> = (0..50).map(|k| k as f64 * 0.3).chain([f64::NAN]).collect();
        let png = histograms_png(
            &["social", "battery"],
            &[a.clone(), b.clone()],
            "increment (%)",
        );
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(
            png,
            histograms_png(&["social", "battery"], &[a, b], "increment (%)")
        );
        let pm = Pixmap::decode_png(&png).unwrap();
        assert_eq!((pm.width(), pm.height()), (900, 50 + 2 * 170 + 60));
        let bar = |k: usize| {
            let c = palette::series(k, 220);
            pm.pixels().iter().any(|p| {
                let d = p.demultiply();
                (d.red() as i32 - (c.red() * 255.0) as i32).abs() <= 40
                    && (d.blue() as i32 - (c.blue() * 255.0) as i32).abs() <= 40
                    && (d.green() as i32 - (c.green() * 255.0) as i32).abs() <= 40
                    && d.alpha() == 255
                    && (d.red(), d.green(), d.blue()) != (255, 255, 255)
            })
        };
        assert!(bar(0) && bar(1));
        let empty = Pixmap::decode_png(&histograms_png(&[], &[], "x")).unwrap();
        assert_eq!((empty.width(), empty.height()), (900, 50 + 170 + 60));
    }
}
