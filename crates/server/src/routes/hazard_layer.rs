//! `GET /hazard-layer?bbox=...`: the sub-network of a box with every score, as `/route`
//! sees it, plus the zones with their bands and the nodes classed as in the study's Fig. 1.

use crate::embedded::ATTRIBUTION;
use crate::error::ErrorBody;
use crate::error::{AppError, Result};
use crate::middleware::{not_modified, query_tag, with_tag};
use crate::routes::params::{HazardQuery, Params, de, string_enum, text};
use crate::routes::route::{FeatureCollectionType, FeatureType, LineString, Size};
use crate::service::layer::{LayerRequest, ScoredBox, scored_box};
use crate::state::AppState;
use axum::Json;
use axum::extract::{RawQuery, State};
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use shyway_core::node_classes::{NodeClass as CoreNodeClass, classify_nodes};
use shyway_core::route::SubnetBc;
use shyway_core::zones::{ZoneKind, ZoneShape, ZoneSource, Zones};
use shyway_core::{BBox, Cancel, HazardParams, StreetGraph};
use std::sync::Arc;
use utoipa::openapi::schema::ObjectBuilder;
use utoipa::{IntoParams, ToSchema};

/// The query of `GET /hazard-layer` and `GET /hazard-layer.png` (with [`HazardQuery`]).
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct LayerQuery {
    /// The box, `MIN_LON,MIN_LAT,MAX_LON,MAX_LAT` (side at most `max_box_side_m`).
    #[serde(default, deserialize_with = "de::numbers4")]
    #[param(required, schema_with = bbox_schema)]
    pub bbox: Option<[f64; 4]>,
    /// A configured profile (built in: `type1`, the default, and `type2`).
    #[serde(default)]
    pub profile: Option<String>,
}

fn bbox_schema() -> ObjectBuilder {
    let lon = r"-?0*(180(\.0+)?|(1[0-7][0-9]|[1-9]?[0-9])(\.[0-9]+)?)";
    let lat = r"-?0*(90(\.0+)?|[1-8]?[0-9](\.[0-9]+)?)";
    text(&format!("^{lon},{lat},{lon},{lat}$")).description(Some(
        "The box, `MIN_LON,MIN_LAT,MAX_LON,MAX_LAT` in decimal degrees, with MIN < MAX and a \
         side of at most the configured `max_box_side_m`.",
    ))
}

impl LayerRequest {
    /// Reads and checks the parameters.
    pub fn parse(state: &AppState, mut p: Params) -> Result<Self> {
        let q: LayerQuery = p.typed()?;
        let params = p.hazard()?;
        p.finish()?;
        let v = q.bbox.ok_or_else(|| {
            AppError::InvalidQuery("missing bbox=MIN_LON,MIN_LAT,MAX_LON,MAX_LAT".into())
        })?;
        let profile = q.profile.unwrap_or_else(|| "type1".into());
        Self::new(state, v, profile, params)
    }
}

/// `"edge"`.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum EdgeLayer {
    /// The only value.
    Edge,
}

/// `"zone"`.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ZoneLayer {
    /// The only value.
    Zone,
}

/// `"node"`.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum NodeLayer {
    /// The only value.
    Node,
}

/// An edge of the sub-network with its scores.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct EdgeProperties {
    /// `edge`.
    pub layer: EdgeLayer,
    /// OSM id of the first node.
    pub u: i64,
    /// OSM id of the second node.
    pub v: i64,
    /// Key among parallel edges.
    pub key: u16,
    /// OSM way id.
    pub way_id: i64,
    /// The way's `highway` tag.
    pub highway: String,
    /// The way's name.
    pub name: Option<String>,
    /// Whether the way has a cycle lane.
    pub lane: bool,
    /// Metres.
    pub length_m: f64,
    /// HAZ score (per metre costing: the mean over the edge's stretches).
    pub haz: f64,
    /// PA score.
    pub pa: f64,
    /// IC score.
    pub ic: f64,
    /// Raw edge betweenness.
    pub bc_raw: f64,
    /// Betweenness scaled to `[0, bc_max]`.
    pub bc: f64,
    /// Main-road score by road class.
    pub road: f64,
    /// HAZ + PA + BC + IC + main-road score.
    pub score: f64,
}

/// An edge as a GeoJSON Feature.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct EdgeFeature {
    /// `Feature`.
    #[serde(rename = "type")]
    pub kind: FeatureType,
    /// The edge's geometry.
    pub geometry: LineString,
    /// Its scores.
    pub properties: EdgeProperties,
}

/// `"Point"`.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
pub enum PointType {
    /// The only value.
    Point,
}

/// A GeoJSON Point.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Point {
    /// `Point`.
    #[serde(rename = "type")]
    pub kind: PointType,
    /// `[lon, lat]`.
    pub coordinates: [f64; 2],
}

/// `"Polygon"`.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
pub enum PolygonType {
    /// The only value.
    Polygon,
}

/// A GeoJSON Polygon.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Polygon {
    /// `Polygon`.
    #[serde(rename = "type")]
    pub kind: PolygonType,
    /// Rings of `[lon, lat]` positions, the outer first.
    pub coordinates: Vec<Vec<[f64; 2]>>,
}

/// A zone's geometry.
#[derive(Debug, Clone, Serialize, ToSchema)]
#[serde(untagged)]
pub enum ZoneGeometry {
    /// A point zone.
    Point(Point),
    /// A polygon zone.
    Polygon(Polygon),
}

impl ZoneGeometry {
    /// The GeoJSON geometry of a zone's shape.
    pub fn of(shape: &ZoneShape) -> Self {
        match shape {
            ZoneShape::Point(p) => ZoneGeometry::Point(Point {
                kind: PointType::Point,
                coordinates: [p.lon, p.lat],
            }),
            ZoneShape::Polygon(rings) => ZoneGeometry::Polygon(Polygon {
                kind: PolygonType::Polygon,
                coordinates: rings
                    .iter()
                    .map(|r| r.iter().map(|p| [p.lon, p.lat]).collect())
                    .collect(),
            }),
        }
    }
}

/// A zone with its bands.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ZoneProperties {
    /// `zone`.
    pub layer: ZoneLayer,
    /// `shared_space`, `intersection` or `charging_station`.
    #[schema(schema_with = zone_kinds)]
    pub kind: ZoneKind,
    /// The zone's name.
    pub name: Option<String>,
    /// Outer radii of its bands, metres.
    pub bands_m: Vec<f64>,
}

/// The zone kinds' schema.
pub fn zone_kinds() -> ObjectBuilder {
    string_enum(&["shared_space", "intersection", "charging_station"])
}

/// A zone as a GeoJSON Feature.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ZoneFeature {
    /// `Feature`.
    #[serde(rename = "type")]
    pub kind: FeatureType,
    /// Where the zone is.
    pub geometry: ZoneGeometry,
    /// What it is.
    pub properties: ZoneProperties,
}

/// A node's class, as in the study's Fig. 1.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum NodeClass {
    /// Within 100 m of a shared space.
    #[serde(rename = "zone_100")]
    Zone100,
    /// Within 200 m.
    #[serde(rename = "zone_200")]
    Zone200,
    /// Within 300 m.
    #[serde(rename = "zone_300")]
    Zone300,
    /// Within the PA radius of a specific intersection.
    #[serde(rename = "intersection_100")]
    Intersection100,
}

impl From<CoreNodeClass> for NodeClass {
    fn from(c: CoreNodeClass) -> Self {
        match c {
            CoreNodeClass::Zone100 => NodeClass::Zone100,
            CoreNodeClass::Zone200 => NodeClass::Zone200,
            CoreNodeClass::Zone300 => NodeClass::Zone300,
            CoreNodeClass::Intersection100 => NodeClass::Intersection100,
        }
    }
}

/// A classified node.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct NodeProperties {
    /// `node`.
    pub layer: NodeLayer,
    /// Its class.
    pub class: NodeClass,
    /// OSM id.
    pub osm_id: i64,
    /// Distance to the nearest shared space, metres.
    pub zone_m: f64,
    /// Distance to the nearest specific intersection, metres.
    pub intersection_m: f64,
}

/// A node as a GeoJSON Feature.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct NodeFeature {
    /// `Feature`.
    #[serde(rename = "type")]
    pub kind: FeatureType,
    /// Where the node is.
    pub geometry: Point,
    /// Its class.
    pub properties: NodeProperties,
}

/// A feature of the layer: an edge, a zone or a classified node (`properties.layer`).
#[derive(Debug, Clone, Serialize, ToSchema)]
#[serde(untagged)]
pub enum LayerFeature {
    /// An edge.
    Edge(EdgeFeature),
    /// A zone.
    Zone(ZoneFeature),
    /// A node.
    Node(NodeFeature),
}

/// The parameters in force and what the layer cost.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct LayerMeta {
    /// Profile.
    pub profile: String,
    /// The box, `[min_lon, min_lat, max_lon, max_lat]`.
    #[serde(rename = "box")]
    pub bbox: [f64; 4],
    /// The sub-network's size.
    pub subnetwork: Size,
    /// Betweenness time, milliseconds (of the computation, when cached).
    pub bc_ms: f64,
    /// Whether the betweenness came from the cache.
    pub bc_cached: bool,
    /// Width of one hazard band in this box, metres (`params.band_m`, or narrower where
    /// the box is dense with shared spaces: `params.band_share`).
    pub band_width_m: f64,
    /// The hyperparameters in force (see `/route`'s `meta.params`).
    #[schema(value_type = Object)]
    pub params: HazardParams,
    /// Where the zones came from (see `/route`'s `meta.zones`).
    #[schema(value_type = Object)]
    pub zones: ZoneSource,
    /// Data attribution.
    pub attribution: String,
}

/// `GET /hazard-layer`: every edge of the box with its scores, the zones and the classified
/// nodes.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct LayerCollection {
    /// `FeatureCollection`.
    #[serde(rename = "type")]
    pub kind: FeatureCollectionType,
    /// Edges, then zones, then nodes.
    pub features: Vec<LayerFeature>,
    /// Parameters in force, sizes and timings.
    pub meta: LayerMeta,
}

/// Computes the layer (CPU-bound); stops soon after `cancel` is cancelled.
pub fn layer(
    state: &AppState,
    req: &LayerRequest,
    cancel: &Cancel,
) -> Result<(Arc<SubnetBc>, LayerCollection)> {
    let ScoredBox {
        graph,
        sub,
        cached,
        scores,
    } = scored_box(state, req, cancel)?;
    let zones = &state.city().zones;
    let mut features = Vec::with_capacity(sub.net.edge_count() + 64);
    for (i, &e) in sub.net.edges.iter().enumerate() {
        let edge = graph.edge(e);
        let (u, v) = graph.endpoints(e);
        features.push(LayerFeature::Edge(EdgeFeature {
            kind: FeatureType::Feature,
            geometry: LineString::new(edge.geometry.iter().map(|p| [p.lon, p.lat]).collect()),
            properties: EdgeProperties {
                layer: EdgeLayer::Edge,
                u: graph.node(u).osm_id.0,
                v: graph.node(v).osm_id.0,
                key: edge.key,
                way_id: edge.way_id().0,
                highway: edge.highway().to_string(),
                name: edge.way.name.clone(),
                lane: edge.way.has_lane,
                length_m: (edge.length_m * 10.0).round() / 10.0,
                haz: scores.haz[i],
                pa: scores.pa[i],
                ic: scores.ic[i],
                bc_raw: sub.bc_raw[i],
                bc: scores.bc[i],
                road: scores.road[i],
                score: scores.score(i),
            },
        }));
    }
    features.extend(zone_features(zones, &req.params, scores.band_m, &req.bbox));
    features.extend(node_features(&graph, &sub, zones, &req.params));
    let body = LayerCollection {
        kind: FeatureCollectionType::FeatureCollection,
        features,
        meta: LayerMeta {
            profile: req.profile.clone(),
            bbox: req.bbox.to_array(),
            subnetwork: Size {
                nodes: sub.net.node_count(),
                edges: sub.net.edge_count(),
            },
            bc_ms: sub.compute_ms,
            bc_cached: cached,
            band_width_m: (scores.band_m * 10.0).round() / 10.0,
            params: req.params.clone(),
            zones: zones.source.clone(),
            attribution: ATTRIBUTION.to_string(),
        },
    };
    Ok((sub, body))
}

fn zone_features(
    zones: &Zones,
    params: &HazardParams,
    band_m: f64,
    bbox: &BBox,
) -> Vec<LayerFeature> {
    // Zones whose outer band could reach into the box.
    let margin = 3.0 * params.band_m.max(params.pa_radius_m) / 111_000.0;
    let grown = BBox {
        min_lon: bbox.min_lon - margin * 2.0,
        min_lat: bbox.min_lat - margin,
        max_lon: bbox.max_lon + margin * 2.0,
        max_lat: bbox.max_lat + margin,
    };
    zones
        .zones
        .iter()
        .filter(|z| grown.contains(z.anchor()))
        .map(|z| {
            let geometry = ZoneGeometry::of(&z.shape);
            let bands_m: Vec<f64> = match z.kind {
                ZoneKind::SharedSpace => (1..=3).map(|k| k as f64 * band_m).collect(),
                ZoneKind::Intersection => vec![params.pa_radius_m],
                ZoneKind::ChargingStation => vec![],
            };
            LayerFeature::Zone(ZoneFeature {
                kind: FeatureType::Feature,
                geometry,
                properties: ZoneProperties {
                    layer: ZoneLayer::Zone,
                    kind: z.kind,
                    name: z.name.clone(),
                    bands_m,
                },
            })
        })
        .collect()
}

fn node_features(
    graph: &StreetGraph,
    sub: &SubnetBc,
    zones: &Zones,
    params: &HazardParams,
) -> Vec<LayerFeature> {
    classify_nodes(graph, sub, zones, params)
        .into_iter()
        .map(|c| {
            let node = graph.node(c.node);
            let d = c.distances;
            LayerFeature::Node(NodeFeature {
                kind: FeatureType::Feature,
                geometry: Point {
                    kind: PointType::Point,
                    coordinates: [node.pos.lon, node.pos.lat],
                },
                properties: NodeProperties {
                    layer: NodeLayer::Node,
                    class: c.class.into(),
                    osm_id: node.osm_id.0,
                    zone_m: (d.shared_space_m * 10.0).round() / 10.0,
                    intersection_m: (d.intersection_m * 10.0).round() / 10.0,
                },
            })
        })
        .collect()
}

/// `GET /hazard-layer?bbox=MIN_LON,MIN_LAT,MAX_LON,MAX_LAT&profile=type1[&preset=..]`
#[utoipa::path(get, path = "/hazard-layer", tag = "routing",
    summary = "Every edge of a box with HAZ, PA, IC, BC and score; zones; classified nodes",
    params(LayerQuery, HazardQuery),
    responses(
        (status = 200, description = "The layer", body = LayerCollection),
        (status = 304, description = "Unchanged (If-None-Match)"),
        (status = 400, description = "Malformed, out-of-range or too large box", body = ErrorBody),
        (status = 422, description = "The box holds no network", body = ErrorBody),
        (status = 503, description = "Overloaded, timed out or shutting down; see Retry-After", body = ErrorBody),
    ))]
pub async fn get_hazard_layer(
    State(state): State<AppState>,
    headers: HeaderMap,
    RawQuery(q): RawQuery,
) -> Result<Response> {
    let req = LayerRequest::parse(&state, Params::from_query(q.as_deref())?)?;
    let tag = query_tag(state.instance(), "/hazard-layer", q.as_deref());
    if let Some(unchanged) = not_modified(&headers, &tag) {
        return Ok(unchanged);
    }
    let work = state.work().clone();
    let body = work
        .run("hazard-layer", move |cancel| {
            layer(&state, &req, cancel).map(|(_, v)| v)
        })
        .await?;
    Ok(with_tag(Json(body).into_response(), &tag))
}
