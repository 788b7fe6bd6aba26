//! Socially acceptable routing: equation (2)/(3) edge weights on the query's sub-network,
//! searched with A*, next to the plain shortest route.

use crate::geometry::{LocalFrame, LonLat, haversine_m};
use crate::graph::StreetGraph;
use crate::hazard::{HazardParams, ProjectedZones};
use crate::ids::{EdgeIx, NodeIx};
use crate::snap::TooFar;
use crate::subnet::{SquareBox, SubNetwork};
pub use crate::subnet_bc::{BcCache, BcError, BcMode, EdgeZoneDistances, SubnetBc};
use crate::usage::UsageDensity;
use crate::zones::Zones;
use serde::Serialize;
use shyway_cancel::{Cancel, Cancelled};
use std::sync::Arc;
use std::time::Instant;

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
    /// No path in the sub-network.
    #[error(
        "no route from {from} to {to} within the {side_m:.0} m sub-network of profile {profile}"
    )]
    NoRoute {
        /// Origin OSM node.
        from: i64,
        /// Destination OSM node.
        to: i64,
        /// Box side in metres.
        side_m: f64,
        /// Profile.
        profile: String,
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
    /// Farthest a point may be from the network, in metres.
    pub snap_max_m: f64,
    /// Zones in force.
    pub zones: &'a Zones,
    /// Observed usage density for IC, if any.
    pub usage: Option<&'a UsageDensity>,
    /// Betweenness mode.
    pub bc: BcMode,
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

/// Per-edge scores of a sub-network, by local edge id.
#[derive(Debug, Clone, Default)]
pub struct EdgeScores {
    /// Distances to the nearest zones, as the sub-network keeps them.
    pub distances: Arc<EdgeZoneDistances>,
    /// HAZ.
    pub haz: Vec<f64>,
    /// PA.
    pub pa: Vec<f64>,
    /// BC, scaled to `[0, bc_max]`.
    pub bc: Vec<f64>,
    /// IC, scaled to `[0, ic_max]`.
    pub ic: Vec<f64>,
}

impl EdgeScores {
    /// HAZ + PA + BC + IC of local edge `e`.
    pub fn score(&self, e: usize) -> f64 {
        self.haz[e] + self.pa[e] + self.bc[e] + self.ic[e]
    }
}

/// Scores every edge of a sub-network.
pub fn score_edges(
    graph: &StreetGraph,
    sub: &SubnetBc,
    zones: &Zones,
    params: &HazardParams,
    usage: Option<&UsageDensity>,
) -> EdgeScores {
    match score_edges_until(graph, sub, zones, params, usage, &Cancel::never()) {
        Ok(s) => s,
        Err(Cancelled) => unreachable!("a token that is never cancelled"),
    }
}

/// [`score_edges`] that stops soon after `cancel` is cancelled.
pub fn score_edges_until(
    graph: &StreetGraph,
    sub: &SubnetBc,
    zones: &Zones,
    params: &HazardParams,
    usage: Option<&UsageDensity>,
    cancel: &Cancel,
) -> Result<EdgeScores, Cancelled> {
    let m = sub.net.edge_count();
    let d = sub.zone_distances_until(graph, zones, cancel)?;
    Ok(EdgeScores {
        haz: d.zone_m.iter().map(|&z| params.haz_at(z)).collect(),
        pa: d.intersection_m.iter().map(|&i| params.pa_at(i)).collect(),
        distances: Arc::clone(&d),
        bc: sub.scaled(params.bc_max),
        ic: match usage {
            Some(u) if params.ic_max > 0.0 => u.edge_values(graph, &sub.net.edges, params.ic_max),
            _ => vec![0.0; m],
        },
    })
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
    let square = SquareBox::for_pair(po, pd, q.box_m, q.box_snap_m, graph.frame());
    let (sub, bc_cached) = cache.get_until(graph, square, q.bc, cancel)?;
    let subnet_ms = ms(t1);

    let no_route = || RouteError::NoRoute {
        from: graph.node(so.node).osm_id.0,
        to: graph.node(sd.node).osm_id.0,
        side_m: square.side_m,
        profile: graph.report().profile.clone(),
    };
    let (lo, ld) = match (sub.net.local(so.node), sub.net.local(sd.node)) {
        (Some(a), Some(b)) => (a, b),
        _ => return Err(no_route()),
    };

    let t2 = Instant::now();
    let scores = score_edges_until(graph, &sub, q.zones, &q.params, q.usage, cancel)?;
    let score_ms = ms(t2);

    cancel.check()?;
    let t3 = Instant::now();
    let csr = &sub.net.csr;
    let (lsp, shortest_local) =
        shyway_betweenness::dijkstra(csr, lo, ld, |e| csr.length(e)).ok_or_else(no_route)?;
    let lane: Vec<bool> = sub
        .net
        .edges
        .iter()
        .map(|&e| graph.edge(e).way.has_lane)
        .collect();
    let weight = |e: u32| {
        let len = csr.length(e);
        len + q
            .params
            .penalty_m(scores.score(e as usize), len, lsp, lane[e as usize])
    };
    let target = pd;
    let heuristic =
        |v: u32| haversine_m(graph.node(sub.net.nodes[v as usize]).pos, target) * (1.0 - 1e-9);
    let (mut cost, mut social_local) =
        shyway_betweenness::astar(csr, lo, ld, weight, heuristic).ok_or_else(no_route)?;
    let length_of = |path: &[u32]| path.iter().map(|&e| csr.length(e)).sum::<f64>();
    let mut detour = DetourCap {
        max: q.params.max_detour,
        bound: false,
        scale: 1.0,
    };
    let limit_m = q.params.max_detour * lsp;
    if q.params.max_detour > 0.0 && length_of(&social_local) > limit_m {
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
                len + scale
                    * q.params
                        .penalty_m(scores.score(e as usize), len, lsp, lane[e as usize])
            };
            let (_, path) =
                shyway_betweenness::astar(csr, lo, ld, scaled, heuristic).ok_or_else(no_route)?;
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
    let search_ms = ms(t3);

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
    let shortest_cost: f64 = shortest_local.iter().map(|&e| weight(e)).sum();
    let shortest = to_path(&shortest_local, shortest_cost);
    let social = to_path(&social_local, cost);
    let frame = LocalFrame::new(square.center);
    let projected = ProjectedZones::new(q.zones, &frame);
    let exposure = |local: &[u32]| {
        exposure(
            graph, &sub.net, &scores, &projected, &frame, &q.params, local,
        )
    };
    Ok(RouteOutcome {
        increment_pct: (social.length_m / shortest.length_m - 1.0) * 100.0,
        social_exposure: exposure(&social_local),
        shortest_exposure: exposure(&shortest_local),
        social,
        shortest,
        lsp_m: lsp,
        square,
        subnet_nodes: sub.net.node_count(),
        subnet_edges: sub.net.edge_count(),
        bc_cached,
        detour,
        snap_m: [so.distance_m, sd.distance_m],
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

fn exposure(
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

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// A route that may stop at a charging station on the way.
#[derive(Debug, Clone, Serialize)]
pub struct BatteryOutcome {
    /// The direct query (its social route is the answer when no stop is needed).
    pub direct: RouteOutcome,
    /// With a stop: the station's name and position, and the two legs.
    pub stop: Option<ChargingStop>,
}

/// A charging stop and the legs around it.
#[derive(Debug, Clone, Serialize)]
pub struct ChargingStop {
    /// The station's name, if listed.
    pub name: Option<String>,
    /// Its position.
    pub at: LonLat,
    /// Origin to station.
    pub to_station: RouteOutcome,
    /// Station to destination.
    pub from_station: RouteOutcome,
}

impl ChargingStop {
    /// Social length of both legs, metres.
    pub fn length_m(&self) -> f64 {
        self.to_station.social.length_m + self.from_station.social.length_m
    }
}

/// Stations tried, nearest detour first.
pub const MAX_STATIONS_TRIED: usize = 5;

/// Routes with a battery range of `range_m` metres: when the social route is longer, the
/// trip goes via the charging station (of `q.zones`) whose two legs each fit the range
/// and cost least under the social weights.
pub fn route_with_battery(
    graph: &StreetGraph,
    cache: &BcCache,
    q: &RouteQuery,
    range_m: f64,
) -> Result<BatteryOutcome, RouteError> {
    route_with_battery_until(graph, cache, q, range_m, &Cancel::never())
}

/// [`route_with_battery`] that stops soon after `cancel` is cancelled.
pub fn route_with_battery_until(
    graph: &StreetGraph,
    cache: &BcCache,
    q: &RouteQuery,
    range_m: f64,
    cancel: &Cancel,
) -> Result<BatteryOutcome, RouteError> {
    let direct = route_until(graph, cache, q, cancel)?;
    if direct.social.length_m <= range_m {
        return Ok(BatteryOutcome { direct, stop: None });
    }
    let mut stations: Vec<(f64, &crate::zones::Zone)> = q
        .zones
        .of_kind(crate::zones::ZoneKind::ChargingStation)
        .map(|z| {
            let at = z.anchor();
            (haversine_m(q.from, at) + haversine_m(at, q.to), z)
        })
        .filter(|(_, z)| haversine_m(q.from, z.anchor()) <= range_m)
        .collect();
    stations.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best: Option<(f64, ChargingStop)> = None;
    for (_, z) in stations.into_iter().take(MAX_STATIONS_TRIED) {
        let at = z.anchor();
        let leg = |from, to| {
            route_until(
                graph,
                cache,
                &RouteQuery {
                    from,
                    to,
                    ..q.clone()
                },
                cancel,
            )
        };
        let (a, b) = (leg(q.from, at), leg(at, q.to));
        // A cancelled or refused leg ends the search; an unroutable one skips the station.
        for r in [&a, &b] {
            if let Err(e @ (RouteError::Cancelled | RouteError::TooBig(_))) = r {
                return Err(e.clone());
            }
        }
        let (Ok(a), Ok(b)) = (a, b) else {
            continue;
        };
        if a.social.length_m > range_m || b.social.length_m > range_m {
            continue;
        }
        let cost = a.social.cost + b.social.cost;
        if best.as_ref().is_none_or(|(c, _)| cost < *c) {
            best = Some((
                cost,
                ChargingStop {
                    name: z.name.clone(),
                    at,
                    to_station: a,
                    from_station: b,
                },
            ));
        }
    }
    match best {
        Some((_, stop)) => Ok(BatteryOutcome {
            direct,
            stop: Some(stop),
        }),
        None => Err(RouteError::OutOfRange {
            length_m: direct.social.length_m,
            range_m,
        }),
    }
}
