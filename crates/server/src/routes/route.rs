//! `GET /route` and `POST /route`: the socially acceptable route next to the shortest.

use crate::embedded::ATTRIBUTION;
use crate::error::{AppError, Result};
use crate::middleware::{not_modified, query_tag, with_tag};
use crate::routes::params::Params;
use crate::state::AppState;
use axum::Json;
use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{RawQuery, State};
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};
use shyway_core::route::{ChargingStop, Exposure, RoutePath};
use shyway_core::usage::UsageDensity;
use shyway_core::zones::{ZoneSource, Zones};
use shyway_core::{
    BcMode, Cancel, HazardParams, LonLat, RouteError, RouteOutcome, RouteQuery, StreetGraph,
};
use std::sync::Arc;

/// A parsed route request.
#[derive(Debug, Clone)]
pub struct RouteRequest {
    /// Origin.
    pub from: LonLat,
    /// Destination.
    pub to: LonLat,
    /// Profile name.
    pub profile: String,
    /// Hyperparameters.
    pub params: HazardParams,
    /// Box side, metres.
    pub box_m: f64,
    /// Betweenness mode.
    pub bc: BcMode,
    /// Zones sent with the request (what-if studies), else the city's.
    pub zones: Option<Arc<Zones>>,
    /// Usage density (IC).
    pub usage: Option<Arc<UsageDensity>>,
    /// Battery range in metres: beyond it, the route stops at a charging station.
    pub battery_range_m: Option<f64>,
}

/// Largest number of sampled betweenness sources a request may ask for.
const MAX_BC_SOURCES: usize = 100_000;

impl RouteRequest {
    /// Reads a request from parameters (query or body).
    pub fn parse(state: &AppState, mut p: Params) -> Result<Self> {
        let from = p.required_point("from")?;
        let to = p.required_point("to")?;
        let profile = p.string("profile")?.unwrap_or_else(|| "type1".into());
        profile_graph(state, &profile)?;
        let mut params = p.hazard()?;
        let routing = &state.config().routing;
        params.max_detour = p.number("max_detour")?.unwrap_or(routing.max_detour);
        params
            .validate()
            .map_err(|e| AppError::InvalidValue(e.to_string()))?;
        let box_m = p.number("box_m")?.unwrap_or(routing.box_m);
        if !(500.0..=state.config().limits.max_box_side_m).contains(&box_m) {
            return Err(AppError::InvalidValue(format!(
                "box_m = {box_m}: the box side must be between 500 m and {} m",
                state.config().limits.max_box_side_m
            )));
        }
        let bc = match p.string("bc")?.as_deref() {
            None | Some("exact") => BcMode::Exact,
            Some("sampled") => {
                let sources = p.number("bc_sources")?.unwrap_or(256.0);
                if !(1.0..=MAX_BC_SOURCES as f64).contains(&sources) || sources.fract() != 0.0 {
                    return Err(AppError::InvalidValue(format!(
                        "bc_sources must be a whole number in [1, {MAX_BC_SOURCES}]"
                    )));
                }
                let seed = p.number("seed")?.unwrap_or(0.0);
                if seed < 0.0 || seed.fract() != 0.0 || seed > 1e15 {
                    return Err(AppError::InvalidValue(
                        "seed must be a non-negative whole number".into(),
                    ));
                }
                BcMode::Sampled {
                    sources: sources as usize,
                    seed: seed as u64,
                }
            }
            Some(other) => {
                return Err(AppError::InvalidValue(format!(
                    "bc must be exact or sampled, got {other:?}"
                )));
            }
        };
        let zones = match p.take("zones") {
            None | Some(Value::Null) => None,
            Some(v) => Some(Arc::new(
                Zones::from_json(v, ZoneSource::Request)
                    .map_err(|e| AppError::InvalidValue(format!("zones: {e}")))?,
            )),
        };
        let usage = match p.take("usage") {
            None | Some(Value::Null) => None,
            Some(Value::String(csv)) => Some(Arc::new(
                UsageDensity::from_csv(&csv).map_err(|e| AppError::InvalidValue(e.to_string()))?,
            )),
            Some(v) => Some(Arc::new(
                UsageDensity::from_geojson(&v)
                    .map_err(|e| AppError::InvalidValue(e.to_string()))?,
            )),
        };
        let battery_range_m = p.number("battery_range_m")?;
        if let Some(r) = battery_range_m
            && !(100.0..=1_000_000.0).contains(&r)
        {
            return Err(AppError::InvalidValue(format!(
                "battery_range_m = {r}: must be between 100 m and 1000 km"
            )));
        }
        if usage.is_some() && params.ic_max == 0.0 {
            return Err(AppError::InvalidQuery(
                "usage density given but ic_max is 0: set ic_max to weigh it".into(),
            ));
        }
        p.finish()?;
        Ok(RouteRequest {
            from,
            to,
            profile,
            params,
            box_m,
            bc,
            zones,
            usage,
            battery_range_m,
        })
    }
}

/// The graph of a profile, or a 400 naming the profiles there are.
pub fn profile_graph(state: &AppState, name: &str) -> Result<Arc<StreetGraph>> {
    state.city().graphs.get(name).cloned().ok_or_else(|| {
        AppError::InvalidValue(format!(
            "unknown profile {name:?}; expected one of {}",
            state
                .city()
                .graphs
                .keys()
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        ))
    })
}

/// Runs a parsed request (CPU-bound: call it off the async executor, see
/// [`crate::work::Work::run`]); stops soon after `cancel` is cancelled. With a battery
/// range the answer may carry a charging stop.
pub fn run(
    state: &AppState,
    req: &RouteRequest,
    cancel: &Cancel,
) -> Result<(RouteOutcome, Option<ChargingStop>, Arc<StreetGraph>)> {
    let graph = profile_graph(state, &req.profile)?;
    let zones = req
        .zones
        .clone()
        .unwrap_or_else(|| Arc::clone(&state.city().zones));
    let q = RouteQuery {
        from: req.from,
        to: req.to,
        params: req.params.clone(),
        box_m: req.box_m,
        box_snap_m: state.config().routing.box_snap_m,
        snap_max_m: state.config().snap_max_m,
        zones: &zones,
        usage: req.usage.as_deref(),
        bc: req.bc,
    };
    match req.battery_range_m {
        None => {
            let outcome = shyway_core::route_until(&graph, state.bc_cache(), &q, cancel)?;
            Ok((outcome, None, graph))
        }
        Some(range) => {
            let b =
                shyway_core::route_with_battery_until(&graph, state.bc_cache(), &q, range, cancel)?;
            Ok((b.direct, b.stop, graph))
        }
    }
}

/// Maps routing errors to the API's codes.
pub fn route_error(e: RouteError) -> AppError {
    AppError::from(e)
}

fn path_geometry(graph: &StreetGraph, path: &RoutePath) -> Vec<[f64; 2]> {
    let mut coords: Vec<[f64; 2]> = Vec::new();
    for &e in &path.edges {
        let g = &graph.edge(e).geometry;
        let skip = usize::from(!coords.is_empty());
        coords.extend(g.iter().skip(skip).map(|p| [p.lon, p.lat]));
    }
    coords
}

fn exposure_json(x: &Exposure, length_m: f64) -> Value {
    json!({
        "band_m": x.band_m.map(round1),
        "intersections_passed": x.intersections_passed,
        "main_road_m": round1(x.main_road_m),
        "main_road_share": if length_m > 0.0 { round3(x.main_road_m / length_m) } else { 0.0 },
        "lane_m": round1(x.lane_m),
        "bc_sum": round6(x.bc_sum),
        "score_sum": round6(x.score_sum),
        "edges": x.edges,
    })
}

/// The GeoJSON answer for an outcome (and its charging stop, if any).
pub fn outcome_geojson(
    req: &RouteRequest,
    o: &RouteOutcome,
    stop: Option<&ChargingStop>,
    graph: &StreetGraph,
    zones_source: &ZoneSource,
) -> Value {
    let feature = |kind: &str, path: &RoutePath, x: &Exposure| {
        let node_ids: Vec<i64> = path.nodes.iter().map(|n| graph.node(*n).osm_id.0).collect();
        let mut props = json!({
            "kind": kind,
            "length_m": round1(path.length_m),
            "cost": round1(path.cost),
            "node_ids": node_ids,
            "exposure": exposure_json(x, path.length_m),
        });
        if kind == "social" {
            props["increment_pct"] = json!(round3(o.increment_pct));
        }
        json!({
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": path_geometry(graph, path)},
            "properties": props,
        })
    };
    let t = &o.timings;
    let social = match stop {
        None => feature("social", &o.social, &o.social_exposure),
        Some(stop) => {
            let (a, b) = (&stop.to_station, &stop.from_station);
            let mut f = feature("social", &a.social, &a.social_exposure);
            let mut coords = path_geometry(graph, &a.social);
            coords.extend(path_geometry(graph, &b.social).into_iter().skip(1));
            f["geometry"]["coordinates"] = json!(coords);
            let mut ids: Vec<i64> = a
                .social
                .nodes
                .iter()
                .map(|n| graph.node(*n).osm_id.0)
                .collect();
            ids.extend(
                b.social
                    .nodes
                    .iter()
                    .skip(1)
                    .map(|n| graph.node(*n).osm_id.0),
            );
            let length = stop.length_m();
            let p = &mut f["properties"];
            p["node_ids"] = json!(ids);
            p["length_m"] = json!(round1(length));
            p["cost"] = json!(round1(a.social.cost + b.social.cost));
            p["increment_pct"] = json!(round3((length / o.shortest.length_m - 1.0) * 100.0));
            p["charging_stop"] = json!({"name": stop.name, "lat": stop.at.lat, "lon": stop.at.lon});
            p["legs"] = json!([
                {"length_m": round1(a.social.length_m), "cost": round1(a.social.cost), "exposure": exposure_json(&a.social_exposure, a.social.length_m)},
                {"length_m": round1(b.social.length_m), "cost": round1(b.social.cost), "exposure": exposure_json(&b.social_exposure, b.social.length_m)},
            ]);
            f
        }
    };
    json!({
        "type": "FeatureCollection",
        "features": [
            social,
            feature("shortest", &o.shortest, &o.shortest_exposure),
        ],
        "meta": {
            "profile": req.profile,
            "box": o.square.bbox.to_array(),
            "box_side_m": round1(o.square.side_m),
            "subnetwork": {"nodes": o.subnet_nodes, "edges": o.subnet_edges},
            "lsp_m": round1(o.lsp_m),
            "increment_pct": round3(o.increment_pct),
            "snap_m": o.snap_m.map(round1),
            "params": req.params,
            "bc": req.bc,
            "bc_cached": o.bc_cached,
            "detour_cap": {"max": o.detour.max, "bound": o.detour.bound, "scale": round3(o.detour.scale)},
            "battery_range_m": req.battery_range_m,
            "charging_stop": stop.map(|s| json!({"name": s.name, "lat": s.at.lat, "lon": s.at.lon})),
            "zones": zones_source,
            "timings_ms": {
                "snap": round3(t.snap_ms),
                "subnetwork": round3(t.subnet_ms),
                "betweenness": round3(t.bc_ms),
                "scores": round3(t.score_ms),
                "search": round3(t.search_ms),
                "total": round3(t.total_ms),
            },
            "attribution": ATTRIBUTION,
        },
    })
}

async fn answer(state: AppState, req: RouteRequest) -> Result<Json<Value>> {
    let work = state.work().clone();
    let body = work
        .run("route", move |cancel| {
            let (o, stop, graph) = run(&state, &req, cancel)?;
            let source = match &req.zones {
                Some(z) => z.source.clone(),
                None => state.city().zones.source.clone(),
            };
            Ok(outcome_geojson(&req, &o, stop.as_ref(), &graph, &source))
        })
        .await?;
    Ok(Json(body))
}

/// `GET /route?from=LAT,LON&to=LAT,LON&profile=type1&preset=table1-col2...`
pub async fn get_route(
    State(state): State<AppState>,
    headers: HeaderMap,
    RawQuery(q): RawQuery,
) -> Result<Response> {
    let req = RouteRequest::parse(&state, Params::from_query(q.as_deref())?)?;
    let tag = query_tag(state.instance(), "/route", q.as_deref());
    if let Some(unchanged) = not_modified(&headers, &tag) {
        return Ok(unchanged);
    }
    Ok(with_tag(answer(state, req).await?.into_response(), &tag))
}

/// `POST /route` with the same parameters in a JSON body, plus `zones` and `usage`.
pub async fn post_route(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: std::result::Result<Bytes, BytesRejection>,
) -> Result<Json<Value>> {
    let value = json_body(&headers, body)?;
    let req = RouteRequest::parse(&state, Params::from_json(value)?)?;
    answer(state, req).await
}

/// Checks the content type and decodes a JSON body, with the API's errors.
pub fn json_body(
    headers: &HeaderMap,
    body: std::result::Result<Bytes, BytesRejection>,
) -> Result<Value> {
    let ct = headers
        .get(axum::http::header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("");
    let mime = ct
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    if mime != "application/json" && !mime.ends_with("+json") {
        return Err(AppError::UnsupportedMediaType(format!(
            "the body must be JSON (Content-Type: application/json), got {:?}",
            if ct.is_empty() { "nothing" } else { ct }
        )));
    }
    let bytes = body.map_err(|e| {
        if e.status() == axum::http::StatusCode::PAYLOAD_TOO_LARGE {
            AppError::PayloadTooLarge(format!("the body is over the limit: {e}"))
        } else {
            AppError::InvalidQuery(format!("could not read the body: {e}"))
        }
    })?;
    if bytes.is_empty() {
        return Err(AppError::InvalidQuery("empty body".into()));
    }
    serde_json::from_slice(&bytes)
        .map_err(|e| AppError::InvalidQuery(format!("malformed JSON: {e}")))
}

fn round1(x: f64) -> f64 {
    (x * 10.0).round() / 10.0
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

fn round6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}
