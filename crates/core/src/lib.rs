//! Shyway's core: the street graph of a city built from OpenStreetMap, the hazard model of
//! socially acceptable PMD routing, and the routing itself.
//!
//! The crate does no I/O of its own (readers take `impl Read`) and knows nothing of HTTP.
//!
//! ```no_run
//! use shyway_core::{build_graph, read_pbf, BuildOptions, Profile};
//! let file = std::fs::File::open("config/milan.osm.pbf").unwrap();
//! let data = read_pbf(std::io::BufReader::new(file)).unwrap();
//! let graph = build_graph(&data, &Profile::type1(), &BuildOptions::default()).unwrap();
//! println!("{} nodes, {} edges", graph.node_count(), graph.edge_count());
//! ```

pub mod build;
pub mod evaluate;
pub mod flows;
pub mod geometry;
pub mod graph;
pub mod hazard;
pub mod highway;
pub mod ids;
pub mod node_classes;
pub mod osm;
pub mod place;
pub mod place_demand;
pub mod profile;
pub mod route;
pub mod snap;
pub mod spatial_index;
pub mod subnet;
pub mod subnet_bc;
pub mod usage;
pub mod zones;

pub use build::{BuildError, BuildOptions, KeepComponent, build_graph};
pub use geometry::{BBox, LocalFrame, LonLat};
pub use graph::{Edge, ImportReport, Node, StreetGraph};
pub use hazard::{HazardParams, Penalty};
pub use ids::{EdgeIx, NodeIx, OsmNodeId, OsmWayId};
pub use osm::{Obstacles, OsmData, OsmError, read_pbf};
pub use place::{Entrance, Place, PlaceError, PlaceLimits, PlaceMode, PlaceOutline, build_place};
pub use profile::Profile;
pub use route::{
    BatteryOutcome, BoxGrowth, GrowthReport, RouteError, RouteOutcome, RouteQuery, route,
    route_until, route_with_battery, route_with_battery_until,
};
pub use shyway_cancel::{Cancel, Cancelled};
pub use snap::{Snap, TooFar};
pub use subnet_bc::{BcCache, BcCaps, BcError, BcEvent, BcMode, CacheTotals};
pub use zones::field::ZoneField;
pub use zones::from_map::MapZonesReport;
pub use zones::{Zone, ZoneKind, ZoneShape, ZoneSource, Zones, ZonesError};
