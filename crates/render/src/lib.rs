//! Shyway's raster rendering: 256-px XYZ Web-Mercator tiles of the street graph and of the
//! hazard overlay (zone bands, intersections, betweenness shading), and PNG figures for
//! reports (a hazard map, a route comparison) with legend, scale bar and attribution.
//!
//! Pure: no I/O, no async. Everything draws with [`tiny_skia`] (anti-aliased) and text with
//! the embedded DejaVu Sans font ([`ab_glyph`]).
//!
//! ```
//! use shyway_render::{BaseLayer, TileId, render_base_png};
//! let layer = BaseLayer::from_polylines(std::iter::empty::<(&str, Vec<shyway_core::LonLat>)>());
//! let png = render_base_png(&layer, TileId::new(14, 8610, 5863).unwrap());
//! assert_eq!(&png[1..4], b"PNG");
//! ```

pub mod base;
pub mod cache;
pub mod figure;
pub mod hazard;
pub mod mercator;
pub mod style;
pub mod text;
pub mod tile;

pub use base::BaseLayer;
pub use cache::{TileCache, etag};
pub use figure::{Figure, FigureOptions, LegendItem, Swatch};
pub use hazard::{EdgeValues, HazardLayer, HazardStyle};
pub use mercator::{MercRect, View};
pub use tile::{
    MAX_ZOOM, TILE_SIZE, TileError, TileId, empty_tile_png, encode_png, render_base_png,
    render_base_tile, render_hazard_png, render_hazard_tile,
};
pub use tiny_skia::{Color, Pixmap};
