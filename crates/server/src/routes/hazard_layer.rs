//! `GET /hazard-layer?bbox=...`: the sub-network of a box with every score, as `/route`
//! sees it, plus the zones with their bands and the nodes classed as in the study's Fig. 1.

use crate::embedded::ATTRIBUTION;
use crate::error::{AppError, Result};
use crate::middleware::{not_modified, query_tag, with_tag};
use crate::routes::params::Params;
use crate::routes::route::profile_graph;
use crate::state::AppState;
use axum::Json;
use axum::extract::{RawQuery, State};
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use serde_json::{Value, json};
use shyway_core::NodeIx;
use shyway_core::geometry::LocalFrame;
use shyway_core::hazard::{ProjectedZones, ZoneDistances};
use shyway_core::route::{SubnetBc, score_edges_until};
use shyway_core::subnet::SquareBox;
use shyway_core::zones::{ZoneKind, ZoneShape, Zones};
use shyway_core::{BBox, BcMode, Cancel, HazardParams, LonLat, StreetGraph};
use std::sync::Arc;

/// A parsed hazard-layer request.
#[derive(Debug, Clone)]
pub struct LayerRequest {
    /// The box.
    pub bbox: BBox,
    /// Profile.
    pub profile: String,
    /// Hyperparameters.
    pub params: HazardParams,
}

impl LayerRequest {
    /// Reads and checks the parameters.
    pub fn parse(state: &AppState, mut p: Params) -> Result<Self> {
        let v = p.numbers("bbox")?.ok_or_else(|| {
            AppError::InvalidQuery("missing bbox=MIN_LON,MIN_LAT,MAX_LON,MAX_LAT".into())
        })?;
        let [min_lon, min_lat, max_lon, max_lat] = v[..] else {
            return Err(AppError::InvalidQuery(
                "bbox takes four numbers: MIN_LON,MIN_LAT,MAX_LON,MAX_LAT".into(),
            ));
        };
        let bbox = BBox {
            min_lon,
            min_lat,
            max_lon,
            max_lat,
        };
        let valid =
            LonLat::new(min_lon, min_lat).is_valid() && LonLat::new(max_lon, max_lat).is_valid();
        if !valid || min_lon >= max_lon || min_lat >= max_lat {
            return Err(AppError::InvalidValue(format!(
                "bbox {v:?} is not a box: expected MIN_LON < MAX_LON and MIN_LAT < MAX_LAT within WGS84 ranges"
            )));
        }
        let profile = p.string("profile")?.unwrap_or_else(|| "type1".into());
        profile_graph(state, &profile)?;
        let params = p.hazard()?;
        p.finish()?;
        let limit = state.config().limits.max_box_side_m;
        let side = SquareBox::from_bbox(bbox).side_m;
        if side > limit {
            return Err(AppError::TooBig(format!(
                "the box's longer side is {side:.0} m, more than the limit of {limit:.0} m"
            )));
        }
        Ok(Self {
            bbox,
            profile,
            params,
        })
    }
}

/// Computes the layer (CPU-bound); stops soon after `cancel` is cancelled.
pub fn layer(
    state: &AppState,
    req: &LayerRequest,
    cancel: &Cancel,
) -> Result<(Arc<SubnetBc>, Value)> {
    let graph = profile_graph(state, &req.profile)?;
    let square = SquareBox::from_bbox(req.bbox);
    let (sub, cached) = state
        .bc_cache()
        .get_until(&graph, square, BcMode::Exact, cancel)?;
    let zones = &state.city().zones;
    let scores = score_edges_until(&graph, &sub, zones, &req.params, None, cancel)?;
    let mut features = Vec::with_capacity(sub.net.edge_count() + 64);
    for (i, &e) in sub.net.edges.iter().enumerate() {
        let edge = graph.edge(e);
        let (u, v) = graph.endpoints(e);
        features.push(json!({
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": edge.geometry.iter().map(|p| [p.lon, p.lat]).collect::<Vec<_>>()},
            "properties": {
                "layer": "edge",
                "u": graph.node(u).osm_id.0,
                "v": graph.node(v).osm_id.0,
                "key": edge.key,
                "way_id": edge.way_id().0,
                "highway": edge.highway(),
                "name": edge.way.name,
                "lane": edge.way.has_lane,
                "length_m": (edge.length_m * 10.0).round() / 10.0,
                "haz": scores.haz[i],
                "pa": scores.pa[i],
                "ic": scores.ic[i],
                "bc_raw": sub.bc_raw[i],
                "bc": scores.bc[i],
                "score": scores.score(i),
            },
        }));
    }
    features.extend(zone_features(zones, &req.params, &req.bbox));
    features.extend(node_features(&graph, &sub, zones, &req.params));
    let body = json!({
        "type": "FeatureCollection",
        "features": features,
        "meta": {
            "profile": req.profile,
            "box": req.bbox.to_array(),
            "subnetwork": {"nodes": sub.net.node_count(), "edges": sub.net.edge_count()},
            "bc_ms": sub.compute_ms,
            "bc_cached": cached,
            "params": req.params,
            "zones": zones.source,
            "attribution": ATTRIBUTION,
        },
    });
    Ok((sub, body))
}

fn zone_features(zones: &Zones, params: &HazardParams, bbox: &BBox) -> Vec<Value> {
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
            let geometry = match &z.shape {
                ZoneShape::Point(p) => json!({"type": "Point", "coordinates": [p.lon, p.lat]}),
                ZoneShape::Polygon(rings) => json!({"type": "Polygon", "coordinates":
                    rings.iter().map(|r| r.iter().map(|p| [p.lon, p.lat]).collect::<Vec<_>>()).collect::<Vec<_>>()}),
            };
            let bands_m: Vec<f64> = match z.kind {
                ZoneKind::SharedSpace => (1..=3).map(|k| k as f64 * params.band_m).collect(),
                ZoneKind::Intersection => vec![params.pa_radius_m],
                ZoneKind::ChargingStation => vec![],
            };
            json!({
                "type": "Feature",
                "geometry": geometry,
                "properties": {"layer": "zone", "kind": z.kind, "name": z.name, "bands_m": bands_m},
            })
        })
        .collect()
}

fn node_features(
    graph: &StreetGraph,
    sub: &SubnetBc,
    zones: &Zones,
    params: &HazardParams,
) -> Vec<Value> {
    // The distances measured at load when they are for these zones; else measured here.
    let distances: Box<dyn Fn(NodeIx) -> ZoneDistances + '_> = match sub.zone_field_for(zones) {
        Some(field) => Box::new(|n| field.node(n)),
        None => {
            let frame = LocalFrame::new(sub.square.center);
            let projected = ProjectedZones::new(zones, &frame);
            Box::new(move |n| projected.point_distances(graph.node(n).pos, &frame))
        }
    };
    let mut out = Vec::new();
    for &n in &sub.net.nodes {
        let pos = graph.node(n).pos;
        let d = distances(n);
        let (dz, di) = (d.shared_space_m, d.intersection_m);
        let class = match params.band_of(dz) {
            Some(0) => "zone_100",
            Some(1) => "zone_200",
            Some(2) => "zone_300",
            _ if di < params.pa_radius_m => "intersection_100",
            _ => continue,
        };
        out.push(json!({
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": [pos.lon, pos.lat]},
            "properties": {"layer": "node", "class": class, "osm_id": graph.node(n).osm_id.0,
                "zone_m": (dz * 10.0).round() / 10.0, "intersection_m": (di * 10.0).round() / 10.0},
        }));
    }
    out
}

/// `GET /hazard-layer?bbox=MIN_LON,MIN_LAT,MAX_LON,MAX_LAT&profile=type1[&preset=..]`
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
