//! `GET /health`: liveness, graph counts and data attribution.

use crate::embedded::ATTRIBUTION;
use crate::state::AppState;
use axum::Json;
use axum::extract::State;
use serde_json::{Value, json};
use shyway_core::ZoneKind;

/// Reports status, the city (display name and area: box, centre, default simulation
/// anchor), graph counts per profile, the zones in use and attribution.
pub async fn health(State(state): State<AppState>) -> Json<Value> {
    let city = state.city();
    let graphs: serde_json::Map<String, Value> = city
        .graphs
        .iter()
        .map(|(name, g)| {
            let r = g.report();
            (
                name.clone(),
                json!({
                    "nodes": r.nodes,
                    "edges": r.edges,
                    "total_length_km": (r.total_length_m / 10.0).round() / 100.0,
                    "ways_used": r.ways_used,
                    "skipped_refs": r.skipped_refs,
                    "components_dropped": r.components_dropped,
                    "bbox": g.bbox().to_array(),
                }),
            )
        })
        .collect();
    let zones = &city.zones;
    Json(json!({
        "status": "ok",
        "version": env!("CARGO_PKG_VERSION"),
        "city": city.name,
        // The file name only: a deployment's paths are nobody's business.
        "map": std::path::Path::new(&city.map_label)
            .file_name()
            .map_or(city.map_label.as_str(), |n| n.to_str().unwrap_or("map")),
        // Where the page starts and where a simulation runs unless the user picks a place.
        "area": serde_json::to_value(&city.area).unwrap_or(Value::Null),
        "graphs": graphs,
        "zones": {
            "source": zones.source,
            "shared_spaces": zones.count(ZoneKind::SharedSpace),
            "intersections": zones.count(ZoneKind::Intersection),
            "charging_stations": zones.count(ZoneKind::ChargingStation),
            "by_tag": zones.report.as_ref().map(|r| &r.by_tag),
        },
        "load_ms": {
            "parse": city.parse_time.as_millis() as u64,
            "build": city.build_time.as_millis() as u64,
            "zone_distances": city.zone_field_time.as_millis() as u64,
        },
        "uptime_s": (state.uptime_s() * 10.0).round() / 10.0,
        "attribution": ATTRIBUTION,
    }))
}
