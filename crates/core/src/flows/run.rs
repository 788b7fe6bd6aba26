//! Routing a whole OD set: pairs grouped by their box so each box's betweenness is
//! computed once, in parallel, deterministic whatever the thread count, order or shard.

use super::aggregate::{FlowTotals, ZoneNear};
use super::od::OdPair;
use crate::graph::StreetGraph;
use crate::hazard::HazardParams;
use crate::route::{BcCache, BcMode, BoxGrowth, RouteError, RouteQuery, route_until};
use crate::subnet::SquareBox;
use crate::zones::Zones;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use shyway_cancel::Cancel;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Errors that stop a flow run (a pair without a route does not).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FlowError {
    /// A parameter is out of range.
    #[error(transparent)]
    Invalid(#[from] crate::hazard::InvalidParam),
    /// The shard is not `K/N` with `K < N`.
    #[error("shard {index}/{count}: need 0 <= K < N")]
    BadShard {
        /// K.
        index: u32,
        /// N.
        count: u32,
    },
    /// The run was cancelled.
    #[error("cancelled")]
    Cancelled,
    /// Partial results that do not belong to one run.
    #[error("cannot merge: {0}")]
    Mismatch(String),
}

/// One slice of a run: the box groups whose rank modulo `count` is `index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K, from 0.
    pub index: u32,
    /// N.
    pub count: u32,
}

/// How the pairs are routed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlowOptions {
    /// Sub-network box side, metres.
    pub box_m: f64,
    /// Grid the box centre snaps to, metres (0: exact midpoint, no two pairs share).
    pub box_snap_m: f64,
    /// Step a grown box side is rounded up to, metres (0: the side each pair needs, as
    /// `/route` does). Pairs 4.5-6.5 km apart almost all need more than 5 km, each a
    /// different side: a step lets pairs of similar length and place share a box.
    #[serde(default)]
    pub box_side_step_m: f64,
    /// Farthest an origin or destination may be from the network, metres.
    pub snap_max_m: f64,
    /// Betweenness mode.
    pub bc: BcMode,
    /// Route the pairs of one box one after another (its betweenness computed once and
    /// held by the cache while they run); `false` routes in input order (for measuring).
    /// The result is the same either way.
    pub group_by_box: bool,
    /// Only this slice, or all.
    pub shard: Option<Shard>,
    /// How a box without a route grows ([`BoxGrowth::DEFAULT`] when a partial result
    /// written before this field is read).
    #[serde(default = "default_growth")]
    pub growth: BoxGrowth,
}

fn default_growth() -> BoxGrowth {
    BoxGrowth::DEFAULT
}

/// What happened to one pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairRecord {
    /// Position in the OD set.
    pub index: u64,
    /// The input's id.
    pub id: String,
    /// Trips.
    pub trips: f64,
    /// `ok` or a reason code (`too_far`, `same_point`, `no_route`, `too_big`, ...).
    pub status: String,
    /// The error's text when there is no route.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub detail: Option<String>,
    /// Shortest route length, metres (0 without a route).
    pub shortest_m: f64,
    /// Social route length, metres (0 without a route).
    pub social_m: f64,
    /// Social over shortest length minus one, percent.
    pub increment_pct: f64,
}

/// How many pairs shared a box with another pair.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct BoxSharing {
    /// Distinct boxes among the pairs that snapped.
    pub boxes: u64,
    /// Pairs that snapped (have a box).
    pub pairs_with_box: u64,
    /// Pairs whose box at least one other pair also has.
    pub pairs_sharing: u64,
}

/// What identifies a run, so that only its own shards merge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlowMeta {
    /// Profile (network) name.
    pub profile: String,
    /// Graph size, nodes and edges.
    pub graph: [u64; 2],
    /// Cost function parameters.
    pub params: HazardParams,
    /// [`Zones::fingerprint`] of the zones in force.
    pub zones_fingerprint: u64,
    /// Zones in the list (per-zone counts index into it).
    pub zone_count: u64,
    /// Routing options; `shard` and `group_by_box` are cleared (they do not change results).
    pub options: FlowOptions,
    /// Pairs in the whole OD set.
    pub total_pairs: u64,
}

/// The result of a run or of a shard of one; [`FlowResult::merge`] adds shards exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlowResult {
    /// The run.
    pub meta: FlowMeta,
    /// Shards included, sorted (empty for a whole run).
    pub shards: Vec<Shard>,
    /// Exact totals.
    pub totals: FlowTotals,
    /// Box sharing of the pairs included.
    pub sharing: BoxSharing,
    /// Every pair included, by index.
    pub pairs: Vec<PairRecord>,
}

/// A short code for why a pair has no route.
pub fn reason_code(e: &RouteError) -> &'static str {
    match e {
        RouteError::TooFar { which, .. } if *which == "origin" => "origin_off_map",
        RouteError::TooFar { .. } => "destination_off_map",
        RouteError::SamePoint(_) => "same_point",
        RouteError::NoRoute { .. } => "no_route",
        RouteError::Invalid(_) => "invalid",
        RouteError::TooBig(_) => "too_big",
        RouteError::Cancelled => "cancelled",
        RouteError::OutOfRange { .. } => "out_of_range",
    }
}

type BoxKey = [i64; 5];

fn box_key(graph: &StreetGraph, p: &OdPair, o: &FlowOptions) -> Option<BoxKey> {
    let a = graph.snap(p.from, o.snap_max_m).ok()?;
    let b = graph.snap(p.to, o.snap_max_m).ok()?;
    if a.node == b.node {
        return None;
    }
    let sq = SquareBox::for_pair(
        graph.node(a.node).pos,
        graph.node(b.node).pos,
        o.box_m,
        o.box_snap_m,
        o.box_side_step_m,
        graph.frame(),
    );
    let k = sq.bbox.to_array().map(|v| (v * 1e7).round() as i64);
    Some([k[0], k[1], k[2], k[3], sq.side_m.round() as i64])
}

/// One scenario of a run: the zones and cost parameters the pairs are routed under.
#[derive(Debug, Clone, Copy)]
pub struct FlowScenario<'a> {
    /// Zones in force.
    pub zones: &'a Zones,
    /// Cost function parameters.
    pub params: &'a HazardParams,
}

/// Routes `pairs` (social and shortest) under `params` and `zones` and adds up the flows.
///
/// `cache` should hold at least a few boxes per thread (the pairs of a box run one after
/// another on one thread). `progress(done, total)` is called after every pair of this
/// shard, from worker threads. Stops with [`FlowError::Cancelled`] soon after `cancel`.
#[allow(clippy::too_many_arguments)]
pub fn run_flows_until(
    graph: &StreetGraph,
    cache: &BcCache,
    zones: &Zones,
    params: &HazardParams,
    pairs: &[OdPair],
    opts: &FlowOptions,
    cancel: &Cancel,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<FlowResult, FlowError> {
    let one = [FlowScenario { zones, params }];
    let mut r = run_scenarios_until(graph, cache, &one, pairs, opts, cancel, progress)?;
    Ok(r.remove(0))
}

/// [`run_flows_until`] for several scenarios of one OD set (a what-if comparison): each
/// box's pairs are routed under every scenario while its betweenness, which does not
/// depend on zones or parameters, is at hand, so a box is computed once for all of them.
/// The results, one per scenario in order, equal separate runs'. `progress` counts
/// pair-scenarios (`total` = pairs x scenarios).
pub fn run_scenarios_until(
    graph: &StreetGraph,
    cache: &BcCache,
    scenarios: &[FlowScenario<'_>],
    pairs: &[OdPair],
    opts: &FlowOptions,
    cancel: &Cancel,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<FlowResult>, FlowError> {
    for sc in scenarios {
        sc.params.validate()?;
    }
    if let Some(s) = opts.shard
        && (s.count == 0 || s.index >= s.count)
    {
        return Err(FlowError::BadShard {
            index: s.index,
            count: s.count,
        });
    }
    // Boxes: cheap (two snaps per pair), and every shard computes the same ones.
    let keys: Vec<Option<BoxKey>> = pairs.par_iter().map(|p| box_key(graph, p, opts)).collect();
    let mut groups: BTreeMap<BoxKey, Vec<usize>> = BTreeMap::new();
    let mut loose = Vec::new();
    for (i, k) in keys.iter().enumerate() {
        match k {
            Some(k) => groups.entry(*k).or_default().push(i),
            None => loose.push(i),
        }
    }
    cancel.check().map_err(|_| FlowError::Cancelled)?;
    // Groups in key order, then the pairs without a box one by one: the shards' slices.
    let all: Vec<Vec<usize>> = groups
        .into_values()
        .chain(loose.into_iter().map(|i| vec![i]))
        .collect();
    let mine: Vec<Vec<usize>> = match opts.shard {
        None => all,
        Some(s) => all
            .into_iter()
            .enumerate()
            .filter(|(g, _)| *g as u64 % s.count as u64 == s.index as u64)
            .map(|(_, g)| g)
            .collect(),
    };
    let mut sharing = BoxSharing::default();
    for g in &mine {
        if keys[g[0]].is_some() {
            sharing.boxes += 1;
            sharing.pairs_with_box += g.len() as u64;
            if g.len() > 1 {
                sharing.pairs_sharing += g.len() as u64;
            }
        }
    }
    let work: Vec<Vec<usize>> = if opts.group_by_box {
        mine
    } else {
        let mut flat: Vec<usize> = mine.into_iter().flatten().collect();
        flat.sort_unstable();
        flat.into_iter().map(|i| vec![i]).collect()
    };
    let units: usize = work.iter().map(Vec::len).sum();
    let total = units * scenarios.len();
    let near: Vec<Option<ZoneNear>> = scenarios
        .iter()
        .map(|sc| {
            (!sc.zones.zones.is_empty())
                .then(|| ZoneNear::new(graph, sc.zones, 3.0 * sc.params.band_m))
        })
        .collect();
    let done = AtomicUsize::new(0);
    let route_one = |i: usize, sc: usize| -> Result<(PairRecord, FlowTotals), FlowError> {
        let p = &pairs[i];
        let FlowScenario { zones, params } = scenarios[sc];
        let q = RouteQuery {
            from: p.from,
            to: p.to,
            params: params.clone(),
            box_m: opts.box_m,
            box_snap_m: opts.box_snap_m,
            box_side_step_m: opts.box_side_step_m,
            snap_max_m: opts.snap_max_m,
            zones,
            usage: None,
            bc: opts.bc,
            growth: opts.growth,
        };
        let mut t = FlowTotals::new();
        let mut rec = PairRecord {
            index: i as u64,
            id: p.id.clone(),
            trips: p.trips,
            status: "ok".into(),
            detail: None,
            shortest_m: 0.0,
            social_m: 0.0,
            increment_pct: 0.0,
        };
        match route_until(graph, cache, &q, cancel) {
            Ok(o) => {
                t.add_route(
                    p.trips,
                    &o.social.edges,
                    &o.shortest.edges,
                    [o.social.length_m, o.shortest.length_m],
                    [&o.social_exposure, &o.shortest_exposure],
                    o.increment_pct,
                    near[sc].as_ref().map(|n| (n, params)),
                );
                rec.shortest_m = o.shortest.length_m;
                rec.social_m = o.social.length_m;
                rec.increment_pct = o.increment_pct;
            }
            Err(RouteError::Cancelled) => return Err(FlowError::Cancelled),
            Err(e) => {
                let code = reason_code(&e);
                t.add_failure(p.trips, code);
                rec.status = code.into();
                rec.detail = Some(e.to_string());
            }
        }
        progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
        Ok((rec, t))
    };
    // Per group, per scenario: its records and totals.
    type Part = Vec<(Vec<PairRecord>, FlowTotals)>;
    let parts: Vec<Part> = work
        .par_iter()
        .map(|group| {
            let mut out: Part = (0..scenarios.len())
                .map(|_| (Vec::with_capacity(group.len()), FlowTotals::new()))
                .collect();
            for &i in group {
                for (sc, (recs, tot)) in out.iter_mut().enumerate() {
                    let (r, t) = route_one(i, sc)?;
                    recs.push(r);
                    tot.add(&t);
                }
            }
            Ok(out)
        })
        .collect::<Result<_, FlowError>>()?;
    // Per scenario: all groups' records and totals, moved out of the parts.
    let mut sums: Vec<(Vec<PairRecord>, FlowTotals)> = (0..scenarios.len())
        .map(|_| (Vec::with_capacity(units), FlowTotals::new()))
        .collect();
    for part in parts {
        for ((records, totals), (r, t)) in sums.iter_mut().zip(part) {
            totals.add(&t);
            records.extend(r);
        }
    }
    let mut results = Vec::with_capacity(scenarios.len());
    for (scenario, (mut records, totals)) in scenarios.iter().zip(sums) {
        records.sort_by_key(|r| r.index);
        results.push(FlowResult {
            meta: FlowMeta {
                profile: graph.report().profile.clone(),
                graph: [graph.node_count() as u64, graph.edge_count() as u64],
                params: scenario.params.clone(),
                zones_fingerprint: scenario.zones.fingerprint(),
                zone_count: scenario.zones.zones.len() as u64,
                options: FlowOptions {
                    shard: None,
                    group_by_box: false,
                    ..opts.clone()
                },
                total_pairs: pairs.len() as u64,
            },
            shards: opts.shard.into_iter().collect(),
            totals,
            sharing: sharing.clone(),
            pairs: records,
        });
    }
    Ok(results)
}

impl FlowResult {
    /// Adds the shards of one run. Integer totals make the sum exact, so merging every
    /// shard of a run gives what the whole run gives, bit for bit (shards listed empty).
    pub fn merge(parts: Vec<FlowResult>) -> Result<FlowResult, FlowError> {
        let mut it = parts.into_iter();
        let mut out = it
            .next()
            .ok_or_else(|| FlowError::Mismatch("no partial results".into()))?;
        for p in it {
            if p.meta != out.meta {
                return Err(FlowError::Mismatch(
                    "the parts come from different runs (OD set, network, parameters, zones or options differ)"
                        .into(),
                ));
            }
            for s in &p.shards {
                if out.shards.contains(s) {
                    return Err(FlowError::Mismatch(format!(
                        "shard {}/{} given twice",
                        s.index, s.count
                    )));
                }
            }
            if p.shards.is_empty() || out.shards.is_empty() {
                return Err(FlowError::Mismatch("a whole run cannot merge".into()));
            }
            out.shards.extend(p.shards);
            out.totals.add(&p.totals);
            out.sharing.boxes += p.sharing.boxes;
            out.sharing.pairs_with_box += p.sharing.pairs_with_box;
            out.sharing.pairs_sharing += p.sharing.pairs_sharing;
            out.pairs.extend(p.pairs);
        }
        out.shards.sort_by_key(|s| (s.count, s.index));
        out.pairs.sort_by_key(|r| r.index);
        // Every shard of one split present: the result is the whole run's.
        let n = out.shards.first().map(|s| s.count);
        if let Some(n) = n
            && out.shards.len() == n as usize
            && out
                .shards
                .iter()
                .enumerate()
                .all(|(k, s)| s.count == n && s.index == k as u32)
        {
            out.shards.clear();
        }
        Ok(out)
    }
}
