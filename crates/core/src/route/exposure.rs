//! Exposure: what a found route passes through (HAZ bands, intersections, main roads,
//! lanes), reported so that a route can be explained, not used to find it.

use super::EdgeScores;
use crate::geometry::LocalFrame;
use crate::graph::StreetGraph;
use crate::hazard::{HazardParams, ProjectedZones};
use crate::subnet::SubNetwork;
use serde::Serialize;

/// Highway classes counted as busy main roads in exposure reports.
pub const MAIN_ROADS: &[&str] = &[
    "trunk",
    "trunk_link",
    "primary",
    "primary_link",
    "secondary",
    "secondary_link",
    "tertiary",
    "tertiary_link",
];

/// Why a route is what it is: its exposure to each hazard.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Exposure {
    /// Metres in each HAZ band (0-100, 100-200, 200-300 m by default).
    pub band_m: [f64; 3],
    /// Distinct specific intersections passed within the PA radius.
    pub intersections_passed: usize,
    /// Metres on main roads (primary, secondary, tertiary and links).
    pub main_road_m: f64,
    /// Metres with a PMD lane.
    pub lane_m: f64,
    /// Sum of scaled BC over the path's edges.
    pub bc_sum: f64,
    /// Sum of HAZ + PA + BC + IC over the path's edges.
    pub score_sum: f64,
    /// Edges on the path.
    pub edges: usize,
}

/// The exposure of the path `local` (local edge ids of `net`).
pub(super) fn exposure(
    graph: &StreetGraph,
    net: &SubNetwork,
    scores: &EdgeScores,
    zones: &ProjectedZones,
    frame: &LocalFrame,
    params: &HazardParams,
    local: &[u32],
) -> Exposure {
    let mut x = Exposure {
        band_m: [0.0; 3],
        intersections_passed: 0,
        main_road_m: 0.0,
        lane_m: 0.0,
        bc_sum: 0.0,
        score_sum: 0.0,
        edges: local.len(),
    };
    // A set: an intersection near several edges of the path counts once.
    let mut passed = std::collections::BTreeSet::new();
    for &e in local {
        let ei = e as usize;
        let edge = graph.edge(net.edges[ei]);
        if let Some(b) = params.band_of(scores.distances.zone_m[ei]) {
            x.band_m[b] += edge.length_m;
        }
        if MAIN_ROADS.contains(&edge.highway()) {
            x.main_road_m += edge.length_m;
        }
        if edge.way.has_lane {
            x.lane_m += edge.length_m;
        }
        x.bc_sum += scores.bc[ei];
        x.score_sum += scores.score(ei);
        passed.extend(zones.intersections_near(edge, frame, params.pa_radius_m));
    }
    x.intersections_passed = passed.len();
    x
}
