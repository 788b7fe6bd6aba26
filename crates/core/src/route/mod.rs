//! Socially acceptable routing: equation (2)/(3) edge weights on the query's sub-network,
//! searched with A*, next to the plain shortest route.
//!
//! A query goes snap -> sub-network and betweenness (cached) -> costing ([`score_edges`])
//! -> search (Dijkstra, A*, [`DetourCap`]) -> [`Exposure`]; the battery journeys
//! ([`route_with_battery`]) are made of whole queries. This module holds the query and
//! answer types and the entry points that wire those steps; each step has its own file.

mod battery;
mod costing;
mod exposure;
mod search;

pub use crate::subnet_bc::{BcCache, BcError, BcMode, EdgeZoneDistances, SubnetBc};
pub use battery::{
    BatteryOutcome, ChargingStop, MAX_STATIONS_TRIED, route_with_battery, route_with_battery_until,
};
pub use costing::{EdgeScores, score_edges, score_edges_until};
pub use exposure::Exposure;
pub use search::{DETOUR_STEPS, DetourCap};

use crate::geometry::{LocalFrame, LonLat};
use crate::graph::StreetGraph;
use crate::hazard::{HazardParams, ProjectedZones};
use crate::ids::{EdgeIx, NodeIx};
use crate::snap::TooFar;
use crate::subnet::{SquareBox, SubNetwork};
use crate::usage::UsageDensity;
use crate::zones::Zones;
use serde::Serialize;
use shyway_cancel::{Cancel, Cancelled};
use std::time::Instant;

/// Errors of a route query.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RouteError {
    /// The origin or destination is too far from the network.
    #[error("{which}: {source}")]
    TooFar {
        /// `origin` or `destination`.
        which: &'static str,
        /// Details.
        source: TooFar,
    },
    /// Both points snap to the same node.
    #[error("origin and destination snap to the same street node {0}; pick points farther apart")]
    SamePoint(i64),
    /// No route: no path at all in the profile's graph, or none within the box when the
    /// box may not grow ([`BoxGrowth::NONE`]).
    #[error("no route from {from} to {to} for profile {profile}: {reason}")]
    NoRoute {
        /// Origin OSM node.
        from: i64,
        /// Destination OSM node.
        to: i64,
        /// Side of the largest box tried, metres (0 when none was: no path exists at all).
        side_m: f64,
        /// Profile.
        profile: String,
        /// Why, in words.
        reason: String,
    },
    /// A parameter is out of range.
    #[error(transparent)]
    Invalid(#[from] crate::hazard::InvalidParam),
    /// The query is over a cost cap ([`crate::subnet_bc::BcCaps`]); nothing was computed.
    #[error("{0}")]
    TooBig(String),
    /// The query was cancelled (timed out, dropped, or the service is shutting down).
    #[error("cancelled")]
    Cancelled,
    /// The destination is beyond the battery range and no charging station helps.
    #[error(
        "the route is {length_m:.0} m, beyond the battery range of {range_m:.0} m, and no charging station within range makes both legs fit"
    )]
    OutOfRange {
        /// Length of the direct social route, metres.
        length_m: f64,
        /// The range, metres.
        range_m: f64,
    },
}

/// Everything a route query can set.
#[derive(Debug, Clone)]
pub struct RouteQuery<'a> {
    /// Origin.
    pub from: LonLat,
    /// Destination.
    pub to: LonLat,
    /// Cost function hyperparameters.
    pub params: HazardParams,
    /// Sub-network box side in metres (the study: 5000).
    pub box_m: f64,
    /// Grid the box centre snaps to, in metres (0: exact midpoint).
    pub box_snap_m: f64,
    /// Step a grown box side is rounded up to, in metres (0: the side the pair needs);
    /// see [`SquareBox::for_pair`].
    pub box_side_step_m: f64,
    /// Farthest a point may be from the network, in metres.
    pub snap_max_m: f64,
    /// Zones in force.
    pub zones: &'a Zones,
    /// Observed usage density for IC, if any.
    pub usage: Option<&'a UsageDensity>,
    /// Betweenness mode.
    pub bc: BcMode,
    /// How the box grows when it holds no route.
    pub growth: BoxGrowth,
}

/// How a query's box grows when the origin cannot reach the destination inside it (a
/// one-way network cut by the box), before the whole-graph fallback.
///
/// The side is multiplied by `factor` per step, the last step clamped to `max_side_m` and
/// to the cache's caps ([`crate::subnet_bc::BcCaps`]): growth never makes a query
/// [`RouteError::TooBig`]. When the largest box allowed still has no path, the search runs
/// on the whole graph with that box's betweenness (0 outside it, after scaling). Only
/// pairs in different strongly connected components get [`RouteError::NoRoute`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct BoxGrowth {
    /// Side multiplier per step (1: no growth and no fallback, the study's fixed box).
    pub factor: f64,
    /// Largest side a grown box may have, metres.
    pub max_side_m: f64,
}

impl BoxGrowth {
    /// The fixed box: a pair whose box holds no path answers [`RouteError::NoRoute`].
    pub const NONE: BoxGrowth = BoxGrowth {
        factor: 1.0,
        max_side_m: 0.0,
    };

    /// x1.5 steps up to 8 km (the service's default box limit).
    pub const DEFAULT: BoxGrowth = BoxGrowth {
        factor: 1.5,
        max_side_m: 8000.0,
    };

    /// Whether a box without a path grows (and then falls back to the whole graph).
    pub fn enabled(&self) -> bool {
        self.factor > 1.0
    }
}

impl Default for BoxGrowth {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// What the box did for one query: reported in `/route`'s `meta` and per pair by the
/// evaluation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GrowthReport {
    /// Side of the first box tried, metres.
    pub tried_m: f64,
    /// Side of the box whose betweenness the route used, metres (the largest box tried
    /// when `whole_graph`).
    pub used_m: f64,
    /// Growth steps taken (0: the first box held a route).
    pub steps: usize,
    /// Whether the search ran on the whole graph (no box allowed held a path).
    pub whole_graph: bool,
    /// Why the box grew, e.g. `no path within the 5000 m box`; `None` when it did not.
    pub reason: Option<String>,
}

impl GrowthReport {
    /// Whether the first box was not enough.
    pub fn grew(&self) -> bool {
        self.steps > 0 || self.whole_graph
    }
}

impl From<BcError> for RouteError {
    fn from(e: BcError) -> Self {
        match e {
            BcError::TooBig(m) => RouteError::TooBig(m),
            BcError::Cancelled => RouteError::Cancelled,
        }
    }
}

impl From<Cancelled> for RouteError {
    fn from(_: Cancelled) -> Self {
        RouteError::Cancelled
    }
}

/// A path through the graph.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoutePath {
    /// Graph nodes along the path, origin first.
    pub nodes: Vec<NodeIx>,
    /// Graph edges along the path.
    pub edges: Vec<EdgeIx>,
    /// Length in metres.
    pub length_m: f64,
    /// Cost under the social weights, metres.
    pub cost: f64,
}

impl RoutePath {
    /// The path's geometry, origin first: each edge's polyline, the vertex two edges share
    /// given once.
    pub fn coords(&self, graph: &StreetGraph) -> Vec<LonLat> {
        let mut out: Vec<LonLat> = Vec::new();
        for &e in &self.edges {
            let g = &graph.edge(e).geometry;
            let skip = usize::from(!out.is_empty());
            out.extend(g.iter().skip(skip).copied());
        }
        out
    }
}

/// Timings of a route query, milliseconds.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Timings {
    /// Snapping.
    pub snap_ms: f64,
    /// Sub-network and betweenness (0 on a cache hit).
    pub subnet_ms: f64,
    /// Betweenness alone, as computed (also on a hit: when it was computed).
    pub bc_ms: f64,
    /// Scores.
    pub score_ms: f64,
    /// Dijkstra + A*.
    pub search_ms: f64,
    /// All.
    pub total_ms: f64,
}

/// The answer to a route query.
#[derive(Debug, Clone, Serialize)]
pub struct RouteOutcome {
    /// The socially acceptable route.
    pub social: RoutePath,
    /// The shortest route (by length).
    pub shortest: RoutePath,
    /// L_sp, the shortest path length in metres.
    pub lsp_m: f64,
    /// Social route length over shortest, minus one, in percent.
    pub increment_pct: f64,
    /// Exposure of the social route.
    pub social_exposure: Exposure,
    /// Exposure of the shortest route.
    pub shortest_exposure: Exposure,
    /// Width of one HAZ band in the box, metres (`params.band_m`, or narrower where the
    /// box is dense with zones: [`crate::hazard::adaptive_band_m`]).
    pub band_m: f64,
    /// The box used.
    pub square: SquareBox,
    /// Sub-network nodes.
    pub subnet_nodes: usize,
    /// Sub-network edges.
    pub subnet_edges: usize,
    /// Whether the betweenness came from the cache.
    pub bc_cached: bool,
    /// The detour cap and whether it bound.
    pub detour: DetourCap,
    /// Snap distances in metres (origin, destination).
    pub snap_m: [f64; 2],
    /// Whether and how the box grew.
    pub box_growth: GrowthReport,
    /// Timings.
    pub timings: Timings,
}

/// Routes one query on `graph`, using `cache` for the sub-network betweenness.
pub fn route(
    graph: &StreetGraph,
    cache: &BcCache,
    q: &RouteQuery,
) -> Result<RouteOutcome, RouteError> {
    route_until(graph, cache, q, &Cancel::never())
}

/// [`route`] that stops with [`RouteError::Cancelled`] soon after `cancel` is cancelled;
/// a box over the cache's caps is refused ([`RouteError::TooBig`]) before any work.
pub fn route_until(
    graph: &StreetGraph,
    cache: &BcCache,
    q: &RouteQuery,
    cancel: &Cancel,
) -> Result<RouteOutcome, RouteError> {
    let t0 = Instant::now();
    q.params.validate()?;
    let so = graph
        .snap(q.from, q.snap_max_m)
        .map_err(|source| RouteError::TooFar {
            which: "origin",
            source,
        })?;
    let sd = graph
        .snap(q.to, q.snap_max_m)
        .map_err(|source| RouteError::TooFar {
            which: "destination",
            source,
        })?;
    if so.node == sd.node {
        return Err(RouteError::SamePoint(graph.node(so.node).osm_id.0));
    }
    let (po, pd) = (graph.node(so.node).pos, graph.node(sd.node).pos);
    let snap_ms = ms(t0);

    let t1 = Instant::now();
    let first = SquareBox::for_pair(
        po,
        pd,
        q.box_m,
        q.box_snap_m,
        q.box_side_step_m,
        graph.frame(),
    );
    let no_route = |side_m: f64, reason: String| RouteError::NoRoute {
        from: graph.node(so.node).osm_id.0,
        to: graph.node(sd.node).osm_id.0,
        side_m,
        profile: graph.report().profile.clone(),
        reason,
    };
    // Decided at once from the components computed at load (one search of the graph when
    // it holds several): no box can help then.
    if !graph.has_path(so.node, sd.node) {
        let (co, cd) = (graph.component(so.node), graph.component(sd.node));
        return Err(no_route(
            0.0,
            format!(
                "no path exists in the whole network: nothing leads from the origin's \
                 strongly connected component ({co}) to the destination's ({cd})"
            ),
        ));
    }
    let caps = cache.caps();
    // A first box over the caps is refused as before (the cache says why).
    caps.admit(graph, &first)?;
    let (square, whole_graph, growth) =
        grow_box(graph, q.growth, caps, first, (so.node, sd.node), cancel).map_err(
            |e| match e {
                GrowError::Fixed(side) => no_route(
                    side,
                    format!(
                        "no path within the {side:.0} m sub-network, and the box may not grow \
                     (routing.box_growth = 1)"
                    ),
                ),
                GrowError::Cancelled => RouteError::Cancelled,
            },
        )?;
    let (boxed, bc_cached) = cache.get_until(graph, square, q.bc, cancel)?;
    let sub = if whole_graph {
        cancel.check()?;
        std::sync::Arc::new(SubnetBc::spread_over(graph, &boxed))
    } else {
        boxed
    };
    let subnet_ms = ms(t1);

    let used = square.side_m;
    let no_path = || no_route(used, format!("no path within the {used:.0} m sub-network"));
    let (lo, ld) = match (sub.net.local(so.node), sub.net.local(sd.node)) {
        (Some(a), Some(b)) => (a, b),
        _ => return Err(no_path()),
    };

    let t2 = Instant::now();
    let scores = score_edges_until(graph, &sub, q.zones, &q.params, q.usage, cancel)?;
    let score_ms = ms(t2);

    cancel.check()?;
    let t3 = Instant::now();
    let found = search::search(
        graph,
        &sub.net,
        &scores,
        &q.params,
        (lo, ld),
        pd,
        cancel,
        no_path,
    )?;
    let search_ms = ms(t3);

    let csr = &sub.net.csr;
    let to_path = |local: &[u32], cost: f64| {
        let edges: Vec<EdgeIx> = local.iter().map(|&e| sub.net.edges[e as usize]).collect();
        let mut nodes = vec![so.node];
        nodes.extend(edges.iter().map(|&e| graph.endpoints(e).1));
        RoutePath {
            length_m: local.iter().map(|&e| csr.length(e)).sum(),
            nodes,
            edges,
            cost,
        }
    };
    let shortest = to_path(&found.shortest, found.shortest_cost);
    let social = to_path(&found.social, found.social_cost);
    let frame = LocalFrame::new(sub.square.center);
    let projected = ProjectedZones::new(q.zones, &frame);
    let exposure = |local: &[u32]| {
        exposure::exposure(
            graph,
            &sub.net,
            &scores,
            &projected,
            &frame,
            &q.params,
            found.lsp_m,
            local,
        )
    };
    Ok(RouteOutcome {
        increment_pct: (social.length_m / shortest.length_m - 1.0) * 100.0,
        social_exposure: exposure(&found.social),
        shortest_exposure: exposure(&found.shortest),
        band_m: scores.band_m,
        social,
        shortest,
        lsp_m: found.lsp_m,
        square,
        subnet_nodes: sub.net.node_count(),
        subnet_edges: sub.net.edge_count(),
        bc_cached,
        detour: found.detour,
        snap_m: [so.distance_m, sd.distance_m],
        box_growth: growth,
        timings: Timings {
            snap_ms,
            subnet_ms,
            bc_ms: sub.compute_ms,
            score_ms,
            search_ms,
            total_ms: ms(t0),
        },
    })
}

/// Why [`grow_box`] found no box.
enum GrowError {
    /// Growth is off and the box of this side has no path.
    Fixed(f64),
    /// The query was cancelled.
    Cancelled,
}

/// The box a query uses: `first` when it holds a path from `o` to `d`, else `first`
/// grown by `growth.factor` per step (centre kept) up to `growth.max_side_m` and the caps;
/// when even the largest admitted box has none, that box with `whole_graph = true`.
///
/// Each step only searches the box's nodes for a path (a few milliseconds); betweenness
/// is computed for the box returned alone. At most `log(max / first) / log(factor)` steps.
fn grow_box(
    graph: &StreetGraph,
    growth: BoxGrowth,
    caps: crate::subnet_bc::BcCaps,
    first: SquareBox,
    (o, d): (NodeIx, NodeIx),
    cancel: &Cancel,
) -> Result<(SquareBox, bool, GrowthReport), GrowError> {
    let mut report = GrowthReport {
        tried_m: first.side_m,
        used_m: first.side_m,
        steps: 0,
        whole_graph: false,
        reason: None,
    };
    let mut square = first;
    let limit = growth.max_side_m.min(caps.max_side_m);
    loop {
        if SubNetwork::reachable_within(graph, &square.bbox, o, d) {
            report.used_m = square.side_m;
            return Ok((square, false, report));
        }
        if report.reason.is_none() {
            report.reason = Some(format!("no path within the {:.0} m box", first.side_m));
        }
        if !growth.enabled() {
            return Err(GrowError::Fixed(square.side_m));
        }
        cancel.check().map_err(|_| GrowError::Cancelled)?;
        let side = (square.side_m * growth.factor).min(limit);
        let next = SquareBox::new(square.center, side);
        // Stop at the caps: the last admitted box lends its betweenness to the whole graph.
        let over = if side <= square.side_m * (1.0 + 1e-9) {
            Some(format!("the largest box allowed is {limit:.0} m"))
        } else {
            caps.admit(graph, &next)
                .err()
                .map(|_| format!("the next step, {side:.0} m, is over the betweenness caps"))
        };
        if let Some(why) = over {
            report.reason = Some(format!(
                "no path within the {:.0} m box nor the largest box allowed, {:.0} m ({why}): \
                 searched the whole network with that box's betweenness (0 outside it)",
                first.side_m, square.side_m
            ));
            report.used_m = square.side_m;
            report.whole_graph = true;
            return Ok((square, true, report));
        }
        square = next;
        report.steps += 1;
    }
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
