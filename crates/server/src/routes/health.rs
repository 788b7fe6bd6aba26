//! `GET /health`: liveness, graph counts and data attribution.

use crate::embedded::ATTRIBUTION;
use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use serde::Serialize;
use serde_json::Value;
use shyway_core::ZoneKind;
use shyway_core::zones::ZoneSource;
use std::collections::BTreeMap;
use utoipa::ToSchema;

/// A profile's graph.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct GraphCounts {
    /// Nodes.
    pub nodes: usize,
    /// Edges.
    pub edges: usize,
    /// Total edge length, km.
    pub total_length_km: f64,
    /// OSM ways used.
    pub ways_used: usize,
    /// Node references the extract does not hold.
    pub skipped_refs: usize,
    /// Components dropped (smaller than the largest).
    pub components_dropped: usize,
    /// `[min_lon, min_lat, max_lon, max_lat]`.
    pub bbox: [f64; 4],
}

/// The zones in use.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ZoneCounts {
    /// Where they came from: `{"type": "file", "detail": NAME}` or `{"type": "map"}`.
    #[schema(value_type = Object)]
    pub source: ZoneSource,
    /// Shared spaces.
    pub shared_spaces: usize,
    /// Specific intersections.
    pub intersections: usize,
    /// Charging stations.
    pub charging_stations: usize,
    /// For zones from the map's tags: which tags produced how many (`[{tag, count}]`).
    #[schema(value_type = Option<Vec<Object>>)]
    pub by_tag: Option<Value>,
}

/// Start-up times, milliseconds.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct LoadTimes {
    /// Reading the map.
    pub parse: u64,
    /// Building the graphs.
    pub build: u64,
    /// Measuring zone distances.
    pub zone_distances: u64,
}

/// `GET /health`.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Health {
    /// Always `ok` when the service answers.
    pub status: String,
    /// Service version.
    pub version: String,
    /// City display name: the configuration's `city`, else made from the map's file name
    /// (`sao_paulo.osm.pbf` -> `Sao Paulo`).
    pub city: String,
    /// File name of the map the graphs come from.
    pub map: String,
    /// Where the city is, for the page.
    pub area: crate::city::Area,
    /// Per profile.
    pub graphs: BTreeMap<String, GraphCounts>,
    /// Zones in use.
    pub zones: ZoneCounts,
    /// Start-up times.
    pub load_ms: LoadTimes,
    /// Seconds since start-up.
    pub uptime_s: f64,
    /// The vector instructions of the simulation's neighbour pass on this machine: `avx512` or
    /// `avx2` (the batched pass), `sse2` (the pair loop, about 3x slower for large crowds).
    pub simulation_simd: String,
    /// Data attribution.
    pub attribution: String,
}

/// Reports status, the city (display name and area: box, centre, default simulation
/// anchor), graph counts per profile, the zones in use and attribution.
#[utoipa::path(get, path = "/health", tag = "service",
    summary = "Status, graph counts per profile, zones in use, attribution",
    responses((status = 200, description = "The service is up", body = Health)))]
pub async fn health(State(state): State<AppState>) -> Json<Health> {
    let city = state.city();
    let graphs = city
        .graphs
        .iter()
        .map(|(name, g)| {
            let r = g.report();
            (
                name.clone(),
                GraphCounts {
                    nodes: r.nodes,
                    edges: r.edges,
                    total_length_km: (r.total_length_m / 10.0).round() / 100.0,
                    ways_used: r.ways_used,
                    skipped_refs: r.skipped_refs,
                    components_dropped: r.components_dropped,
                    bbox: g.bbox().to_array(),
                },
            )
        })
        .collect();
    let zones = &city.zones;
    Json(Health {
        status: "ok".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        city: city.name.clone(),
        // The file name only: a deployment's paths are nobody's business.
        map: std::path::Path::new(&city.map_label)
            .file_name()
            .map_or(city.map_label.as_str(), |n| n.to_str().unwrap_or("map"))
            .to_string(),
        // Where the page starts and where a simulation runs unless the user picks a place.
        area: city.area.clone(),
        graphs,
        zones: ZoneCounts {
            source: zones.source.clone(),
            shared_spaces: zones.count(ZoneKind::SharedSpace),
            intersections: zones.count(ZoneKind::Intersection),
            charging_stations: zones.count(ZoneKind::ChargingStation),
            by_tag: zones
                .report
                .as_ref()
                .map(|r| serde_json::to_value(&r.by_tag).unwrap_or(Value::Null)),
        },
        load_ms: LoadTimes {
            parse: city.parse_time.as_millis() as u64,
            build: city.build_time.as_millis() as u64,
            zone_distances: city.zone_field_time.as_millis() as u64,
        },
        uptime_s: (state.uptime_s() * 10.0).round() / 10.0,
        simulation_simd: shyway_sim::simd_level().name().into(),
        attribution: ATTRIBUTION.into(),
    })
}
