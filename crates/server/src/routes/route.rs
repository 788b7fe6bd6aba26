//! `GET /route` and `POST /route`: the socially acceptable route next to the shortest.

use crate::embedded::ATTRIBUTION;
use crate::error::ErrorBody;
use crate::error::{AppError, Result};
use crate::middleware::{not_modified, query_tag, with_tag};
use crate::routes::body::read_json;
use crate::routes::params::{
    HazardQuery, Params, de, finite, lat_lon, point_body_schema, point_schema, string_enum,
};
use crate::service::profile_graph;
use crate::service::route::{RouteRequest, route};
use crate::state::AppState;
use axum::Json;
use axum::body::Body;
use axum::extract::{RawQuery, State};
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use shyway_core::route::{ChargingStop, Exposure, RoutePath};
use shyway_core::usage::UsageDensity;
use shyway_core::zones::{ZoneSource, Zones};
use shyway_core::{BcMode, HazardParams, LonLat, RouteOutcome, StreetGraph};
use std::sync::Arc;
use utoipa::openapi::OneOfBuilder;
use utoipa::openapi::schema::{ObjectBuilder, Schema, Type};
use utoipa::{IntoParams, ToSchema};

/// Largest number of sampled betweenness sources a request may ask for.
pub const MAX_BC_SOURCES: usize = 100_000;

/// The query of `GET /route` and `GET /route.png` (with [`HazardQuery`]).
#[derive(Debug, Clone, Default, Deserialize, IntoParams, ToSchema)]
#[into_params(parameter_in = Query)]
pub struct RouteQuery {
    /// Origin, `LAT,LON` (in a JSON body also `[lat, lon]`).
    #[serde(default, deserialize_with = "de::point")]
    #[param(required, schema_with = point_schema)]
    #[schema(required, schema_with = point_body_schema)]
    pub from: Option<[f64; 2]>,
    /// Destination, `LAT,LON` (in a JSON body also `[lat, lon]`).
    #[serde(default, deserialize_with = "de::point")]
    #[param(required, schema_with = point_schema)]
    #[schema(required, schema_with = point_body_schema)]
    pub to: Option<[f64; 2]>,
    /// A configured profile (built in: `type1`, the default, and `type2`).
    #[serde(default)]
    pub profile: Option<String>,
    /// Side of the sub-network box in metres (500 to the configured `max_box_side_m`).
    #[serde(default, deserialize_with = "de::number")]
    #[param(minimum = 500.0, maximum = 8000.0)]
    #[schema(minimum = 500.0, maximum = 8000.0)]
    pub box_m: Option<f64>,
    /// `exact` (default) or `sampled` betweenness.
    #[serde(default)]
    #[param(schema_with = bc_schema)]
    #[schema(schema_with = bc_schema)]
    pub bc: Option<String>,
    /// Sources of sampled betweenness (default 256; applies to `bc=sampled` only).
    #[serde(default, deserialize_with = "de::number")]
    #[param(value_type = Option<u64>, minimum = 1, maximum = 100000)]
    #[schema(value_type = Option<u64>, minimum = 1, maximum = 100000)]
    pub bc_sources: Option<f64>,
    /// Seed of sampled betweenness (default 0; applies to `bc=sampled` only).
    #[serde(default, deserialize_with = "de::number")]
    #[param(value_type = Option<u64>, minimum = 0, maximum = 1000000000000000_u64)]
    #[schema(value_type = Option<u64>, minimum = 0, maximum = 1000000000000000_u64)]
    pub seed: Option<f64>,
    /// Battery range in metres, 100 m to 1000 km: beyond it the route stops at a charging
    /// station.
    #[serde(default, deserialize_with = "de::number")]
    #[param(minimum = 100.0, maximum = 1000000.0)]
    #[schema(minimum = 100.0, maximum = 1000000.0)]
    pub battery_range_m: Option<f64>,
    /// Longest social route as a multiple of the shortest: 0 (no cap) or 1 to 100; default
    /// from `routing.max_detour` (1.5). When it binds, the penalties are scaled down until
    /// the route fits, and `meta.detour_cap` says so.
    #[serde(default, deserialize_with = "de::number")]
    #[param(schema_with = detour_schema)]
    #[schema(schema_with = detour_schema)]
    pub max_detour: Option<f64>,
}

/// `bc`.
fn bc_schema() -> ObjectBuilder {
    string_enum(&["exact", "sampled"]).description(Some(
        "`exact` (default) or `sampled` betweenness (with `bc_sources` and `seed`).",
    ))
}

/// `max_detour`: 0, or 1 to 100.
fn detour_schema() -> Schema {
    Schema::OneOf(
        OneOfBuilder::new()
            .description(Some(
                "Longest social route as a multiple of the shortest: 0 (no cap) or 1 to 100; \
                 default from `routing.max_detour`.",
            ))
            .item(
                ObjectBuilder::new()
                    .schema_type(Type::Number)
                    .minimum(Some(0.0))
                    .maximum(Some(0.0)),
            )
            .item(
                ObjectBuilder::new()
                    .schema_type(Type::Number)
                    .minimum(Some(1.0))
                    .maximum(Some(100.0)),
            )
            .build(),
    )
}

/// `POST /route`: the parameters of `GET /route` as a JSON object (points as `[lat, lon]`
/// or `"lat,lon"`), plus the request's own zones and usage counts.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
pub struct RouteBody {
    /// Route parameters.
    #[serde(flatten)]
    pub route: RouteQuery,
    /// Hazard hyperparameters.
    #[serde(flatten)]
    pub hazard: HazardQuery,
    /// Zones replacing the city's: a GeoJSON FeatureCollection of points (and, for shared
    /// spaces, polygons) with a `kind` property (`shared_space`, `intersection`,
    /// `charging_station`) and an optional `name`.
    #[serde(default)]
    #[schema(schema_with = zones_schema)]
    pub zones: Option<Value>,
    /// Usage counts for IC (needs `ic_max` > 0): a GeoJSON FeatureCollection whose features
    /// carry `way_id` and a non-negative `count`, or CSV text with a `count` column.
    #[serde(default)]
    #[schema(schema_with = usage_schema)]
    pub usage: Option<Value>,
}

fn zones_schema() -> Schema {
    let doc = serde_json::json!({
        "type": "object",
        "required": ["type", "features"],
        "properties": {
            "type": {"type": "string", "enum": ["FeatureCollection"]},
            "features": {"type": "array", "maxItems": 10000, "items": {
                "type": "object",
                "required": ["type", "geometry", "properties"],
                "properties": {
                    "type": {"type": "string", "enum": ["Feature"]},
                    "geometry": {
                        "type": "object", "required": ["type", "coordinates"],
                        "properties": {
                            "type": {"type": "string", "enum": ["Point"]},
                            "coordinates": {"type": "array", "minItems": 2, "maxItems": 2, "items": {"type": "number"}, "prefixItems": [
                                {"type": "number", "minimum": -180.0, "maximum": 180.0},
                                {"type": "number", "minimum": -90.0, "maximum": 90.0}]}
                        }
                    },
                    "properties": {
                        "type": "object", "required": ["kind"],
                        "properties": {
                            "kind": {"type": "string", "enum": ["shared_space", "intersection", "charging_station"]},
                            "name": {"type": ["string", "null"]}
                        }
                    }
                }
            }}
        }
    });
    serde_json::from_value(doc).expect("a schema")
}

fn usage_schema() -> Schema {
    let doc = serde_json::json!({
        "type": "object",
        "required": ["type", "features"],
        "properties": {
            "type": {"type": "string", "enum": ["FeatureCollection"]},
            "features": {"type": "array", "maxItems": 1000, "items": {
                "type": "object",
                "required": ["type", "properties"],
                "properties": {
                    "type": {"type": "string", "enum": ["Feature"]},
                    "properties": {
                        "type": "object", "required": ["way_id", "count"],
                        "properties": {
                            "way_id": {"type": "integer", "minimum": -9223372036854775807_i64, "maximum": 9223372036854775807_i64},
                            "count": {"type": "number", "minimum": 0.0}
                        }
                    }
                }
            }}
        }
    });
    serde_json::from_value(doc).expect("a schema")
}

impl RouteBody {
    /// Reads the body's keys from parameters (a POST body), rejecting any other.
    pub fn from_params(mut p: Params) -> Result<Self> {
        let mut keys: Vec<String> = RouteQuery::into_params(|| None)
            .into_iter()
            .chain(HazardQuery::into_params(|| None))
            .map(|p| p.name)
            .collect();
        keys.extend(["zones".to_string(), "usage".to_string()]);
        let body = p.typed_keys(keys.iter().map(String::as_str))?;
        p.finish()?;
        Ok(body)
    }

    /// Reads a GET query: [`RouteQuery`] and [`HazardQuery`], no zones or usage.
    pub fn from_query(p: &mut Params) -> Result<Self> {
        Ok(RouteBody {
            route: p.typed()?,
            hazard: p.typed()?,
            zones: None,
            usage: None,
        })
    }
}

impl RouteRequest {
    /// Checks a request.
    pub fn parse(state: &AppState, body: RouteBody) -> Result<Self> {
        let RouteBody {
            route: q,
            hazard,
            zones,
            usage,
        } = body;
        let from = q
            .from
            .ok_or_else(|| AppError::InvalidQuery("missing from=LAT,LON".into()))
            .and_then(|p| lat_lon("from", p))?;
        let to =
            q.to.ok_or_else(|| AppError::InvalidQuery("missing to=LAT,LON".into()))
                .and_then(|p| lat_lon("to", p))?;
        let profile = q.profile.unwrap_or_else(|| "type1".into());
        profile_graph(state, &profile)?;
        let mut params = hazard.params()?;
        let routing = &state.config().routing;
        params.max_detour = finite("max_detour", q.max_detour)?.unwrap_or(routing.max_detour);
        params
            .validate()
            .map_err(|e| AppError::InvalidValue(e.to_string()))?;
        let box_m = finite("box_m", q.box_m)?.unwrap_or(routing.box_m);
        if !(500.0..=state.config().limits.max_box_side_m).contains(&box_m) {
            return Err(AppError::InvalidValue(format!(
                "box_m = {box_m}: the box side must be between 500 m and {} m",
                state.config().limits.max_box_side_m
            )));
        }
        // Checked whatever `bc` is, used with `bc=sampled` only.
        let sources = q.bc_sources.unwrap_or(256.0);
        if !(1.0..=MAX_BC_SOURCES as f64).contains(&sources) || sources.fract() != 0.0 {
            return Err(AppError::InvalidValue(format!(
                "bc_sources must be a whole number in [1, {MAX_BC_SOURCES}]"
            )));
        }
        let seed = q.seed.unwrap_or(0.0);
        if !(0.0..=1e15).contains(&seed) || seed.fract() != 0.0 {
            return Err(AppError::InvalidValue(
                "seed must be a non-negative whole number".into(),
            ));
        }
        let bc = match q.bc.as_deref() {
            None | Some("exact") => BcMode::Exact,
            Some("sampled") => BcMode::Sampled {
                sources: sources as usize,
                seed: seed as u64,
            },
            Some(other) => {
                return Err(AppError::InvalidValue(format!(
                    "bc must be exact or sampled, got {other:?}"
                )));
            }
        };
        let zones = match zones {
            None | Some(Value::Null) => None,
            Some(v) => Some(Arc::new(
                Zones::from_json(v, ZoneSource::Request)
                    .map_err(|e| AppError::InvalidValue(format!("zones: {e}")))?,
            )),
        };
        let usage = match usage {
            None | Some(Value::Null) => None,
            Some(Value::String(csv)) => Some(Arc::new(
                UsageDensity::from_csv(&csv).map_err(|e| AppError::InvalidValue(e.to_string()))?,
            )),
            Some(v) => Some(Arc::new(
                UsageDensity::from_geojson(&v)
                    .map_err(|e| AppError::InvalidValue(e.to_string()))?,
            )),
        };
        let battery_range_m = finite("battery_range_m", q.battery_range_m)?;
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

fn path_geometry(graph: &StreetGraph, path: &RoutePath) -> Vec<[f64; 2]> {
    lon_lat(path.coords(graph))
}

fn lon_lat(coords: Vec<LonLat>) -> Vec<[f64; 2]> {
    coords.into_iter().map(|p| [p.lon, p.lat]).collect()
}

/// `"FeatureCollection"`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
pub enum FeatureCollectionType {
    /// The only value.
    FeatureCollection,
}

/// `"Feature"`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
pub enum FeatureType {
    /// The only value.
    Feature,
}

/// `"LineString"`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
pub enum LineStringType {
    /// The only value.
    LineString,
}

/// A GeoJSON LineString, `[lon, lat]` positions.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
pub struct LineString {
    /// `LineString`.
    #[serde(rename = "type")]
    pub kind: LineStringType,
    /// `[lon, lat]` positions (local metres `[x, y]` for a simulation without anchor).
    pub coordinates: Vec<[f64; 2]>,
}

impl LineString {
    /// From positions.
    pub fn new(coordinates: Vec<[f64; 2]>) -> Self {
        LineString {
            kind: LineStringType::LineString,
            coordinates,
        }
    }
}

/// What a route passes: metres in the zone bands, intersections, main roads, lanes.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ExposureReport {
    /// Metres within the first, second and third band of a shared space (bands
    /// `meta.band_width_m` wide: 0-100, 100-200 and 200-300 m with the study's bands).
    pub band_m: [f64; 3],
    /// Metres inside a shared space (part of `band_m[0]`).
    pub inside_m: f64,
    /// The penalty the social cost charges for this route, metres (cost minus length under
    /// the request's weights): what the social route keeps at or below the shortest's.
    pub penalty_m: f64,
    /// Specific intersections passed.
    pub intersections_passed: usize,
    /// Metres on main roads.
    pub main_road_m: f64,
    /// Of those, metres on trunk, primary, secondary and tertiary roads (with their links).
    pub main_road_class_m: [f64; 4],
    /// Share of the length on main roads.
    pub main_road_share: f64,
    /// Metres on roads with a cycle lane.
    pub lane_m: f64,
    /// Sum of the scaled betweenness of the edges.
    pub bc_sum: f64,
    /// Sum of the edge scores.
    pub score_sum: f64,
    /// Edges.
    pub edges: usize,
}

impl ExposureReport {
    fn new(x: &Exposure, length_m: f64) -> Self {
        ExposureReport {
            band_m: x.band_m.map(round1),
            inside_m: round1(x.inside_m),
            penalty_m: round1(x.penalty_m),
            intersections_passed: x.intersections_passed,
            main_road_m: round1(x.main_road_m),
            main_road_class_m: x.main_road_class_m.map(round1),
            main_road_share: if length_m > 0.0 {
                round3(x.main_road_m / length_m)
            } else {
                0.0
            },
            lane_m: round1(x.lane_m),
            bc_sum: round6(x.bc_sum),
            score_sum: round6(x.score_sum),
            edges: x.edges,
        }
    }
}

/// `social` or `shortest`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RouteKind {
    /// The socially acceptable route (equation 2).
    Social,
    /// The shortest route.
    Shortest,
}

/// A charging stop on the way.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct StopReport {
    /// The station's name, if the map has one.
    pub name: Option<String>,
    /// Latitude.
    pub lat: f64,
    /// Longitude.
    pub lon: f64,
}

impl StopReport {
    fn new(s: &ChargingStop) -> Self {
        StopReport {
            name: s.name.clone(),
            lat: s.at.lat,
            lon: s.at.lon,
        }
    }
}

/// One leg of a route with a charging stop.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Leg {
    /// Metres.
    pub length_m: f64,
    /// Cost (metres plus penalties).
    pub cost: f64,
    /// What the leg passes.
    pub exposure: ExposureReport,
}

/// The properties of a route.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RouteProperties {
    /// Which route.
    pub kind: RouteKind,
    /// Metres.
    pub length_m: f64,
    /// Cost (metres plus penalties).
    pub cost: f64,
    /// OSM ids of the nodes passed.
    pub node_ids: Vec<i64>,
    /// What the route passes.
    pub exposure: ExposureReport,
    /// Social route only: how much longer than the shortest, percent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub increment_pct: Option<f64>,
    /// Social route with a battery range only: the charging stop.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub charging_stop: Option<StopReport>,
    /// Social route with a charging stop only: to and from the station.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub legs: Option<Vec<Leg>>,
}

/// A route as a GeoJSON Feature.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RouteFeature {
    /// `Feature`.
    #[serde(rename = "type")]
    pub kind: FeatureType,
    /// The path.
    pub geometry: LineString,
    /// Length, cost and exposure.
    pub properties: RouteProperties,
}

/// Nodes and edges.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
pub struct Size {
    /// Nodes.
    pub nodes: usize,
    /// Edges.
    pub edges: usize,
}

/// The detour cap in force.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
pub struct DetourReport {
    /// The cap as a multiple of the shortest length (0: none).
    pub max: f64,
    /// Whether the uncapped social route was longer than the cap.
    pub bound: bool,
    /// The penalty scale used (1 when the cap did not bind).
    pub scale: f64,
}

/// What the sub-network box did: grown when the first one held no route.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct BoxGrowthReport {
    /// Side of the first box tried, metres.
    pub tried_m: f64,
    /// Side of the box whose betweenness the route used, metres.
    pub used_m: f64,
    /// Growth steps (`routing.box_growth` each; 0: the first box held a route).
    pub steps: usize,
    /// Whether no box allowed held a path, so that the route was searched on the whole
    /// network with the used box's betweenness (0 outside it).
    pub whole_graph: bool,
    /// Why the box grew; null when it did not.
    pub reason: Option<String>,
}

/// Timings of a route, milliseconds.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
pub struct RouteTimings {
    /// Snapping the points.
    pub snap: f64,
    /// Building the sub-network.
    pub subnetwork: f64,
    /// Betweenness (0 when cached).
    pub betweenness: f64,
    /// Edge scores.
    pub scores: f64,
    /// Both searches.
    pub search: f64,
    /// All of it.
    pub total: f64,
}

/// The promise of a social route: never more exposed than the shortest route under the
/// measure it minimises. A route minimises `length + penalty`; being at least as long as
/// the shortest route, its penalty is at most the shortest's (with any detour cap, which
/// only scales the penalty down).
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct PromiseReport {
    /// The measure: `penalty_m`, metres of cost charged for exposure.
    pub measure: &'static str,
    /// The social route's penalty, metres.
    pub social_penalty_m: f64,
    /// The shortest route's penalty, metres.
    pub shortest_penalty_m: f64,
    /// Whether the social route's is at most the shortest's.
    pub kept: bool,
}

impl PromiseReport {
    fn new(social: &Exposure, shortest: &Exposure) -> Self {
        PromiseReport {
            measure: "penalty_m",
            social_penalty_m: round1(social.penalty_m),
            shortest_penalty_m: round1(shortest.penalty_m),
            // Sums over different edge orders: allow their rounding.
            kept: social.penalty_m <= shortest.penalty_m + 1e-6 * (1.0 + shortest.penalty_m),
        }
    }
}

/// The parameters in force and what the answer cost.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RouteMeta {
    /// Profile.
    pub profile: String,
    /// The sub-network box, `[min_lon, min_lat, max_lon, max_lat]`.
    #[serde(rename = "box")]
    pub bbox: [f64; 4],
    /// Its side, metres.
    pub box_side_m: f64,
    /// Its size.
    pub subnetwork: Size,
    /// Length of the shortest route, metres (L_sp of equation 2).
    pub lsp_m: f64,
    /// How much longer the social route is, percent.
    pub increment_pct: f64,
    /// Distances from the points to the network, metres.
    pub snap_m: [f64; 2],
    /// Width of one hazard band in this box, metres: `params.band_m`, or narrower where
    /// the box is dense with shared spaces (`params.band_share`).
    pub band_width_m: f64,
    /// The social route's promise, checked on this answer.
    pub promise: PromiseReport,
    /// The hyperparameters in force (`HazardParams`: `haz`, `band_m`, `pa`, `pa_radius_m`,
    /// `bc_max`, `ic_max`, `no_lane_penalty`, `penalty`, `max_detour`, `inside`,
    /// `main_road`, `band_share`).
    #[schema(value_type = Object)]
    pub params: HazardParams,
    /// Betweenness: `{"mode": "exact"}` or `{"mode": "sampled", "sources", "seed"}`.
    #[schema(value_type = Object)]
    pub bc: BcMode,
    /// Whether the betweenness came from the cache.
    pub bc_cached: bool,
    /// The detour cap.
    pub detour_cap: DetourReport,
    /// Whether and why the box grew.
    pub box_growth: BoxGrowthReport,
    /// The battery range asked for, metres.
    pub battery_range_m: Option<f64>,
    /// The charging stop, with a battery range that needs one.
    pub charging_stop: Option<StopReport>,
    /// Where the zones came from: `{"type": "file", "detail": NAME}`, `{"type": "map"}` or
    /// `{"type": "request"}`.
    #[schema(value_type = Object)]
    pub zones: ZoneSource,
    /// Timings, milliseconds.
    pub timings_ms: RouteTimings,
    /// Data attribution.
    pub attribution: String,
}

/// `GET /route`: the social and the shortest route.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct RouteCollection {
    /// `FeatureCollection`.
    #[serde(rename = "type")]
    pub kind: FeatureCollectionType,
    /// The `social` route, then the `shortest`.
    pub features: Vec<RouteFeature>,
    /// Parameters in force, sizes, timings and attribution.
    pub meta: RouteMeta,
}

/// The GeoJSON answer for an outcome (and its charging stop, if any).
pub fn outcome_geojson(
    req: &RouteRequest,
    o: &RouteOutcome,
    stop: Option<&ChargingStop>,
    graph: &StreetGraph,
    zones_source: &ZoneSource,
) -> RouteCollection {
    let ids = |path: &RoutePath| -> Vec<i64> {
        path.nodes.iter().map(|n| graph.node(*n).osm_id.0).collect()
    };
    let feature = |kind: RouteKind, path: &RoutePath, x: &Exposure| RouteFeature {
        kind: FeatureType::Feature,
        geometry: LineString::new(path_geometry(graph, path)),
        properties: RouteProperties {
            kind,
            length_m: round1(path.length_m),
            cost: round1(path.cost),
            node_ids: ids(path),
            exposure: ExposureReport::new(x, path.length_m),
            increment_pct: (kind == RouteKind::Social).then(|| round3(o.increment_pct)),
            charging_stop: None,
            legs: None,
        },
    };
    let t = &o.timings;
    let social = match stop {
        None => feature(RouteKind::Social, &o.social, &o.social_exposure),
        Some(stop) => {
            let (a, b) = (&stop.to_station, &stop.from_station);
            let mut f = feature(RouteKind::Social, &a.social, &a.social_exposure);
            f.geometry.coordinates = lon_lat(stop.social_coords(graph));
            let node_ids = stop
                .social_nodes()
                .iter()
                .map(|n| graph.node(*n).osm_id.0)
                .collect();
            let leg = |x: &RouteOutcome| Leg {
                length_m: round1(x.social.length_m),
                cost: round1(x.social.cost),
                exposure: ExposureReport::new(&x.social_exposure, x.social.length_m),
            };
            let p = &mut f.properties;
            p.node_ids = node_ids;
            p.length_m = round1(stop.length_m());
            p.cost = round1(stop.cost());
            p.increment_pct = Some(round3(stop.increment_pct(o.shortest.length_m)));
            p.charging_stop = Some(StopReport::new(stop));
            p.legs = Some(vec![leg(a), leg(b)]);
            f
        }
    };
    RouteCollection {
        kind: FeatureCollectionType::FeatureCollection,
        features: vec![
            social,
            feature(RouteKind::Shortest, &o.shortest, &o.shortest_exposure),
        ],
        meta: RouteMeta {
            profile: req.profile.clone(),
            bbox: o.square.bbox.to_array(),
            box_side_m: round1(o.square.side_m),
            subnetwork: Size {
                nodes: o.subnet_nodes,
                edges: o.subnet_edges,
            },
            lsp_m: round1(o.lsp_m),
            increment_pct: round3(o.increment_pct),
            snap_m: o.snap_m.map(round1),
            band_width_m: round1(o.band_m),
            promise: PromiseReport::new(&o.social_exposure, &o.shortest_exposure),
            params: req.params.clone(),
            bc: req.bc,
            bc_cached: o.bc_cached,
            detour_cap: DetourReport {
                max: o.detour.max,
                bound: o.detour.bound,
                scale: round3(o.detour.scale),
            },
            box_growth: BoxGrowthReport {
                tried_m: round1(o.box_growth.tried_m),
                used_m: round1(o.box_growth.used_m),
                steps: o.box_growth.steps,
                whole_graph: o.box_growth.whole_graph,
                reason: o.box_growth.reason.clone(),
            },
            battery_range_m: req.battery_range_m,
            charging_stop: stop.map(StopReport::new),
            zones: zones_source.clone(),
            timings_ms: RouteTimings {
                snap: round3(t.snap_ms),
                subnetwork: round3(t.subnet_ms),
                betweenness: round3(t.bc_ms),
                scores: round3(t.score_ms),
                search: round3(t.search_ms),
                total: round3(t.total_ms),
            },
            attribution: ATTRIBUTION.to_string(),
        },
    }
}

async fn answer(state: AppState, req: RouteRequest) -> Result<Json<RouteCollection>> {
    let work = state.work().clone();
    let body = work
        .run("route", move |cancel| {
            let (o, stop, graph) = route(&state, &req, cancel)?;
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
#[utoipa::path(get, path = "/route", tag = "routing",
    summary = "Socially acceptable route next to the shortest one",
    params(RouteQuery, HazardQuery),
    responses(
        (status = 200, description = "Both routes with exposure reports", body = RouteCollection),
        (status = 304, description = "Unchanged (If-None-Match)"),
        (status = 400, description = "Malformed or out-of-range parameter", body = ErrorBody),
        (status = 422, description = "A point off the network, or no route", body = ErrorBody),
        (status = 503, description = "Overloaded, timed out or shutting down; see Retry-After", body = ErrorBody),
    ))]
pub async fn get_route(
    State(state): State<AppState>,
    headers: HeaderMap,
    RawQuery(q): RawQuery,
) -> Result<Response> {
    let mut p = Params::from_query(q.as_deref())?;
    let body = RouteBody::from_query(&mut p)?;
    p.finish()?;
    let req = RouteRequest::parse(&state, body)?;
    let tag = query_tag(state.instance(), "/route", q.as_deref());
    if let Some(unchanged) = not_modified(&headers, &tag) {
        return Ok(unchanged);
    }
    Ok(with_tag(answer(state, req).await?.into_response(), &tag))
}

/// `POST /route` with the same parameters in a JSON body, plus `zones` and `usage`.
#[utoipa::path(post, path = "/route", tag = "routing",
    summary = "Route with the request's own zones and usage counts",
    request_body(content = RouteBody, content_type = "application/json"),
    responses(
        (status = 200, description = "Both routes with exposure reports", body = RouteCollection),
        (status = 400, description = "Malformed body or out-of-range value", body = ErrorBody),
        (status = 413, description = "Body over the limit", body = ErrorBody),
        (status = 415, description = "Not application/json", body = ErrorBody),
        (status = 422, description = "A point off the network, or no route", body = ErrorBody),
        (status = 503, description = "Overloaded, timed out or shutting down; see Retry-After", body = ErrorBody),
    ))]
pub async fn post_route(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Body,
) -> Result<Json<RouteCollection>> {
    let max = state.config().limits.max_body_bytes;
    let bytes = read_json(&headers, body, max).await?;
    let value: Value = serde_json::from_slice(&bytes)
        .map_err(|e| AppError::InvalidQuery(format!("malformed JSON: {e}")))?;
    let body = RouteBody::from_params(Params::from_json(value)?)?;
    let req = RouteRequest::parse(&state, body)?;
    answer(state, req).await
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
