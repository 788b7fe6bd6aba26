//! Exposure: what a found route passes through (HAZ bands, intersections, main roads,
//! lanes), reported so that a route can be explained, not used to find it.

use super::EdgeScores;
use crate::geometry::LocalFrame;
use crate::graph::StreetGraph;
use crate::hazard::{HazardParams, ProjectedZones};
use crate::subnet::SubNetwork;
use serde::Serialize;

/// Why a route is what it is: its exposure to each hazard.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Exposure {
    /// Metres in each HAZ band (bands of [`super::RouteOutcome::band_m`]: 0-100,
    /// 100-200, 200-300 m with the study's fixed bands), stretch by stretch
    /// ([`crate::zones::profile`]).
    pub band_m: [f64; 3],
    /// Metres inside a shared space (within [`crate::hazard::INSIDE_M`] of it; part of
    /// `band_m[0]`).
    pub inside_m: f64,
    /// The penalty the route's cost charges for all of it, metres: cost minus length under
    /// the full social weights, the measure the social route minimises beside its length.
    pub penalty_m: f64,
    /// Distinct specific intersections passed within the PA radius.
    pub intersections_passed: usize,
    /// Metres on main roads (trunk, primary, secondary, tertiary and links).
    pub main_road_m: f64,
    /// Of those, metres on trunk, primary, secondary and tertiary roads.
    pub main_road_class_m: [f64; 4],
    /// Metres with a PMD lane.
    pub lane_m: f64,
    /// Sum of scaled BC over the path's edges.
    pub bc_sum: f64,
    /// Sum of HAZ + PA + BC + IC over the path's edges.
    pub score_sum: f64,
    /// Edges on the path.
    pub edges: usize,
}

/// The exposure of the path `local` (local edge ids of `net`) on a trip whose shortest
/// path is `lsp_m` long.
#[allow(clippy::too_many_arguments)]
pub(super) fn exposure(
    graph: &StreetGraph,
    net: &SubNetwork,
    scores: &EdgeScores,
    zones: &ProjectedZones,
    frame: &LocalFrame,
    params: &HazardParams,
    lsp_m: f64,
    local: &[u32],
) -> Exposure {
    let mut x = Exposure {
        band_m: [0.0; 3],
        inside_m: 0.0,
        penalty_m: 0.0,
        intersections_passed: 0,
        main_road_m: 0.0,
        main_road_class_m: [0.0; 4],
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
        let d = &scores.distances;
        for (zone_m, m) in d.profiles.stretches(ei, edge.length_m, d.zone_m[ei]) {
            if let Some(b) = HazardParams::band_at(zone_m, scores.band_m) {
                x.band_m[b] += m;
            }
            if zone_m < crate::hazard::INSIDE_M {
                x.inside_m += m;
            }
        }
        if let Some(r) = edge.class().main_rank() {
            x.main_road_m += edge.length_m;
            x.main_road_class_m[r] += edge.length_m;
        }
        x.penalty_m += params.penalty_m(scores.score(ei), edge.length_m, lsp_m, edge.way.has_lane);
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
