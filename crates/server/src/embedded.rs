//! The default city, compiled into the binary so that a fresh clone serves without data files.

/// Milan's OpenStreetMap extract (© OpenStreetMap contributors, ODbL 1.0).
pub static MILAN_PBF: &[u8] = include_bytes!("../../../config/milan.osm.pbf");

/// Milan's shared-space zones and specific intersections.
pub static MILAN_ZONES: &str = include_str!("../../../config/milan-zones.geojson");

/// Attribution every response and page showing the map data must carry.
pub const ATTRIBUTION: &str =
    "Map data © OpenStreetMap contributors, ODbL 1.0, https://www.openstreetmap.org/copyright";
