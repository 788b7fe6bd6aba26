//! Text with the embedded DejaVu Sans (Bitstream Vera licence, `fonts/LICENSE-DejaVu.txt`).

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use std::sync::OnceLock;
use tiny_skia::{Color, Pixmap};

static FONT_BYTES: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).expect("the embedded font parses"))
}

/// Width in pixels of `text` at `size` pixels.
pub fn text_width(text: &str, size: f32) -> f32 {
    let f = font().as_scaled(PxScale::from(size));
    let mut w = 0.0;
    let mut prev = None;
    for ch in text.chars() {
        let id = f.glyph_id(ch);
        if let Some(p) = prev {
            w += f.kern(p, id);
        }
        w += f.h_advance(id);
        prev = Some(id);
    }
    w
}

/// Draws `text` with its baseline starting at (`x`, `y`); returns the width drawn.
pub fn draw_text(pixmap: &mut Pixmap, text: &str, x: f32, y: f32, size: f32, color: Color) -> f32 {
    let f = font().as_scaled(PxScale::from(size));
    let (w, h) = (pixmap.width() as i32, pixmap.height() as i32);
    let stride = pixmap.width() as usize;
    let pixels = pixmap.pixels_mut();
    let mut caret = x;
    let mut prev = None;
    for ch in text.chars() {
        let id = f.glyph_id(ch);
        if let Some(p) = prev {
            caret += f.kern(p, id);
        }
        let glyph = id.with_scale_and_position(PxScale::from(size), point(caret, y));
        caret += f.h_advance(id);
        prev = Some(id);
        let Some(outline) = font().outline_glyph(glyph) else {
            continue;
        };
        let b = outline.px_bounds();
        outline.draw(|gx, gy, cov| {
            let px = b.min.x as i32 + gx as i32;
            let py = b.min.y as i32 + gy as i32;
            if px < 0 || py < 0 || px >= w || py >= h {
                return;
            }
            let a = (cov.clamp(0.0, 1.0) * color.alpha()).clamp(0.0, 1.0);
            if a <= 0.0 {
                return;
            }
            let dst = &mut pixels[py as usize * stride + px as usize];
            let inv = 1.0 - a;
            let mix =
                |s: f32, d: u8| ((s * a * 255.0) + d as f32 * inv).round().clamp(0.0, 255.0) as u8;
            let r = mix(color.red(), dst.red());
            let g = mix(color.green(), dst.green());
            let bl = mix(color.blue(), dst.blue());
            let al = ((a * 255.0) + dst.alpha() as f32 * inv)
                .round()
                .clamp(0.0, 255.0) as u8;
            // Premultiplied: a colour channel never exceeds alpha.
            if let Some(c) =
                tiny_skia::PremultipliedColorU8::from_rgba(r.min(al), g.min(al), bl.min(al), al)
            {
                *dst = c;
            }
        });
    }
    caret - x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_ink() {
        let mut p = Pixmap::new(120, 30).unwrap();
        let w = draw_text(&mut p, "Shyway 1 km", 2.0, 20.0, 14.0, Color::BLACK);
        assert!(w > 50.0 && (w - text_width("Shyway 1 km", 14.0)).abs() < 0.01);
        assert!(p.pixels().iter().filter(|c| c.alpha() > 128).count() > 40);
    }
}
