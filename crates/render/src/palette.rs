//! The one palette of Shyway's pictures: map figures ([`crate::figure`]), charts
//! ([`crate::chart`]) and simulation plots ([`crate::trajectories`]).

use tiny_skia::Color;

/// Categorical colours for series and agents (matplotlib's tab10, then navy and maroon), in
/// the order they are handed out.
pub const SERIES: [(u8, u8, u8); 12] = [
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

/// The `k`-th categorical colour (repeating after [`SERIES`]' length), with alpha `a`.
pub fn series(k: usize, a: u8) -> Color {
    let (r, g, b) = SERIES[k % SERIES.len()];
    Color::from_rgba8(r, g, b, a)
}

/// Text, frames, axes and obstacles.
pub fn ink() -> Color {
    Color::from_rgba8(0x22, 0x22, 0x22, 0xff)
}

/// Secondary lines (a marked section, axes of charts), start/end swatches.
pub fn muted() -> Color {
    Color::from_rgba8(150, 150, 150, 255)
}

/// Grid lines of plots.
pub fn grid() -> Color {
    Color::from_rgba8(230, 230, 230, 255)
}

/// Background of charts and plots.
pub fn paper() -> Color {
    Color::WHITE
}

/// Background of map figures.
pub fn map_background() -> Color {
    Color::from_rgba8(0xf2, 0xef, 0xe9, 0xff)
}
