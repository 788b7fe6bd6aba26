//! Search: the shortest route (Dijkstra, which gives L_sp), the social route (A* under the
//! equation (2)/(3) weights) and the detour cap that bisects the penalty scale when the
//! social route is too long.

use super::{EdgeScores, RouteError};
use crate::geometry::{LonLat, haversine_m};
use crate::graph::StreetGraph;
use crate::hazard::HazardParams;
use crate::subnet::SubNetwork;
use serde::Serialize;
use shyway_cancel::Cancel;

/// Bisection steps of the penalty scale when the detour cap binds (the scale is then
/// known to 1/1024).
pub const DETOUR_STEPS: usize = 10;

/// The cap on the social route's length ([`HazardParams::max_detour`]) and what it did.
///
/// When the social route is longer than `max x L_sp`, the route becomes the one found with
/// every penalty multiplied by `scale`, the largest scale (to 1/1024, by bisection) whose
/// route fits: the most socially acceptable route within the cap that this family of
/// weights reaches (not an exact resource-constrained search).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DetourCap {
    /// The cap as a multiple of L_sp (0: none).
    pub max: f64,
    /// Whether the uncapped social route was longer than the cap.
    pub bound: bool,
    /// The penalty scale used (1 when the cap did not bind).
    pub scale: f64,
}

/// The two routes found, as local edge ids of the sub-network.
pub(super) struct Searched {
    /// L_sp, metres.
    pub lsp_m: f64,
    /// The shortest route.
    pub shortest: Vec<u32>,
    /// Its cost under the full social weights.
    pub shortest_cost: f64,
    /// The social route (within the detour cap).
    pub social: Vec<u32>,
    /// Its cost under the full social weights.
    pub social_cost: f64,
    /// The detour cap and whether it bound.
    pub detour: DetourCap,
}

/// Finds the shortest and the social route from local node `lo` to `ld` (at `target`);
/// `no_route` is the error when they are not connected.
#[allow(clippy::too_many_arguments)]
pub(super) fn search(
    graph: &StreetGraph,
    net: &SubNetwork,
    scores: &EdgeScores,
    params: &HazardParams,
    (lo, ld): (u32, u32),
    target: LonLat,
    cancel: &Cancel,
    no_route: impl Fn() -> RouteError,
) -> Result<Searched, RouteError> {
    let csr = &net.csr;
    let (lsp, shortest_local) =
        shyway_betweenness::dijkstra(csr, lo, ld, |e| csr.length(e)).ok_or_else(&no_route)?;
    let lane: Vec<bool> = net
        .edges
        .iter()
        .map(|&e| graph.edge(e).way.has_lane)
        .collect();
    let weight = |e: u32| {
        let len = csr.length(e);
        len + params.penalty_m(scores.score(e as usize), len, lsp, lane[e as usize])
    };
    // Just under the straight-line distance, so that rounding cannot make it inadmissible.
    let heuristic =
        |v: u32| haversine_m(graph.node(net.nodes[v as usize]).pos, target) * (1.0 - 1e-9);
    let (mut cost, mut social_local) =
        shyway_betweenness::astar(csr, lo, ld, weight, heuristic).ok_or_else(&no_route)?;
    let length_of = |path: &[u32]| path.iter().map(|&e| csr.length(e)).sum::<f64>();
    let mut detour = DetourCap {
        max: params.max_detour,
        bound: false,
        scale: 1.0,
    };
    let limit_m = params.max_detour * lsp;
    if params.max_detour > 0.0 && length_of(&social_local) > limit_m {
        // Bisect the penalty scale: the largest scale whose route fits the cap (scale 0
        // is a shortest route, which always fits).
        detour.bound = true;
        let (mut fits, mut too_long) = (0.0_f64, 1.0_f64);
        let mut best = shortest_local.clone();
        for _ in 0..DETOUR_STEPS {
            cancel.check()?;
            let scale = 0.5 * (fits + too_long);
            let scaled = |e: u32| {
                let len = csr.length(e);
                len + scale * params.penalty_m(scores.score(e as usize), len, lsp, lane[e as usize])
            };
            let (_, path) =
                shyway_betweenness::astar(csr, lo, ld, scaled, heuristic).ok_or_else(&no_route)?;
            if length_of(&path) <= limit_m {
                fits = scale;
                best = path;
            } else {
                too_long = scale;
            }
        }
        detour.scale = fits;
        // Reported under the full social weights, like an uncapped route.
        cost = best.iter().map(|&e| weight(e)).sum();
        social_local = best;
    }
    let shortest_cost: f64 = shortest_local.iter().map(|&e| weight(e)).sum();
    Ok(Searched {
        lsp_m: lsp,
        shortest: shortest_local,
        shortest_cost,
        social: social_local,
        social_cost: cost,
        detour,
    })
}
