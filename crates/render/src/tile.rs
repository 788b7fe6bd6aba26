//! XYZ tiles: 256 x 256 pixels, Web Mercator, `y` counted from the north.

use crate::base::BaseLayer;
use crate::hazard::HazardLayer;
use crate::mercator::{HALF_WORLD_M, View};
use std::sync::OnceLock;
use tiny_skia::Pixmap;

/// Tile side in pixels.
pub const TILE_SIZE: u32 = 256;
/// The deepest zoom level served.
pub const MAX_ZOOM: u8 = 20;

/// Why a tile address is impossible.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TileError {
    /// `z` above [`MAX_ZOOM`].
    Zoom(u32),
    /// `x` or `y` not below `2^z`.
    OutOfRange {
        /// The zoom.
        z: u8,
        /// Column.
        x: u64,
        /// Row.
        y: u64,
    },
}

impl std::fmt::Display for TileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TileError::Zoom(z) => write!(f, "zoom {z} is above the deepest level, {MAX_ZOOM}"),
            TileError::OutOfRange { z, x, y } => write!(
                f,
                "tile {x}/{y} does not exist at zoom {z}: x and y must be below {}",
                1u64 << z
            ),
        }
    }
}

impl std::error::Error for TileError {}

/// A tile address.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TileId {
    /// Zoom, 0 to [`MAX_ZOOM`].
    pub z: u8,
    /// Column from the antimeridian eastwards.
    pub x: u32,
    /// Row from the north.
    pub y: u32,
}

impl TileId {
    /// Checks and builds an address.
    pub fn new(z: u32, x: u64, y: u64) -> Result<Self, TileError> {
        if z > MAX_ZOOM as u32 {
            return Err(TileError::Zoom(z));
        }
        let n = 1u64 << z;
        if x >= n || y >= n {
            return Err(TileError::OutOfRange { z: z as u8, x, y });
        }
        Ok(TileId {
            z: z as u8,
            x: x as u32,
            y: y as u32,
        })
    }

    /// The tile containing a coordinate at zoom `z`.
    pub fn containing(p: shyway_core::LonLat, z: u8) -> Self {
        let m = crate::mercator::project(p);
        let size = 2.0 * HALF_WORLD_M / (1u64 << z) as f64;
        let n = (1u64 << z) as f64;
        let x = ((m[0] + HALF_WORLD_M) / size).floor().clamp(0.0, n - 1.0);
        let y = ((HALF_WORLD_M - m[1]) / size).floor().clamp(0.0, n - 1.0);
        TileId {
            z,
            x: x as u32,
            y: y as u32,
        }
    }

    /// The pixel view of this tile.
    pub fn view(&self) -> View {
        let size = 2.0 * HALF_WORLD_M / (1u64 << self.z) as f64;
        View {
            left: -HALF_WORLD_M + self.x as f64 * size,
            top: HALF_WORLD_M - self.y as f64 * size,
            px_per_m: TILE_SIZE as f64 / size,
            width: TILE_SIZE,
            height: TILE_SIZE,
        }
    }
}

fn blank() -> Pixmap {
    Pixmap::new(TILE_SIZE, TILE_SIZE).expect("256 x 256 is a valid size")
}

/// Draws a base-layer tile (transparent where there are no roads).
pub fn render_base_tile(layer: &BaseLayer, tile: TileId) -> Pixmap {
    let mut p = blank();
    layer.render(&mut p, &tile.view());
    p
}

/// Draws a hazard-overlay tile (transparent where there is nothing).
pub fn render_hazard_tile(layer: &HazardLayer, tile: TileId) -> Pixmap {
    let mut p = blank();
    layer.render(&mut p, &tile.view());
    p
}

/// A base-layer tile as PNG; outside the data the shared empty tile.
pub fn render_base_png(layer: &BaseLayer, tile: TileId) -> Vec<u8> {
    let view = tile.view();
    if !layer.shows_anything(&view) {
        return empty_tile_png().to_vec();
    }
    encode_png(&render_base_tile(layer, tile))
}

/// A hazard-overlay tile as PNG; where nothing shows the shared empty tile.
pub fn render_hazard_png(layer: &HazardLayer, tile: TileId) -> Vec<u8> {
    if !layer.shows_anything(&tile.view()) {
        return empty_tile_png().to_vec();
    }
    encode_png(&render_hazard_tile(layer, tile))
}

/// PNG bytes of a pixmap (RGBA, deterministic).
pub fn encode_png(p: &Pixmap) -> Vec<u8> {
    p.encode_png()
        .expect("encoding a valid pixmap to memory cannot fail")
}

/// A fully transparent 256 x 256 PNG, encoded once.
pub fn empty_tile_png() -> &'static [u8] {
    static EMPTY: OnceLock<Vec<u8>> = OnceLock::new();
    EMPTY.get_or_init(|| encode_png(&blank()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use shyway_core::LonLat;

    #[test]
    fn addresses() {
        assert!(TileId::new(21, 0, 0).is_err());
        assert!(TileId::new(3, 8, 0).is_err());
        assert!(TileId::new(3, 7, 7).is_ok());
        assert!(TileId::new(20, (1 << 20) - 1, 0).is_ok());
        let t = TileId::containing(LonLat::new(9.19, 45.4642), 14);
        assert_eq!((t.x, t.y), (8610, 5863));
        let v = t.view();
        let (px, py) = v.lonlat_to_px(LonLat::new(9.19, 45.4642));
        assert!((0.0..256.0).contains(&px) && (0.0..256.0).contains(&py));
    }

    #[test]
    fn empty_tile_is_a_transparent_png() {
        let png = empty_tile_png();
        let p = Pixmap::decode_png(png).unwrap();
        assert_eq!((p.width(), p.height()), (256, 256));
        assert!(p.pixels().iter().all(|c| c.alpha() == 0));
    }
}
