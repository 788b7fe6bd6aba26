//! The study's experiment (section 2.5, Table 1): many origin-destination pairs, routed
//! under several hyperparameter sets, compared with the shortest route.

use crate::geometry::haversine_m;
use crate::graph::StreetGraph;
use crate::hazard::HazardParams;
use crate::ids::NodeIx;
use crate::route::{
    BcCache, BcMode, BoxGrowth, Exposure, GrowthReport, RouteError, RouteQuery, route,
};
use crate::zones::Zones;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Samples `n` node pairs whose straight-line distance lies in `[min_m, max_m]` metres,
/// deterministically from `seed`. Gives fewer when the graph has too few such pairs.
pub fn sample_pairs(
    graph: &StreetGraph,
    n: usize,
    min_m: f64,
    max_m: f64,
    seed: u64,
) -> Vec<(NodeIx, NodeIx)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let count = graph.node_count() as u32;
    let mut out = Vec::with_capacity(n);
    if count < 2 {
        return out;
    }
    let mut attempts = 0usize;
    while out.len() < n && attempts < n * 10_000 {
        attempts += 1;
        let a = NodeIx(rng.random_range(0..count));
        let b = NodeIx(rng.random_range(0..count));
        let d = haversine_m(graph.node(a).pos, graph.node(b).pos);
        if a != b && (min_m..=max_m).contains(&d) {
            out.push((a, b));
        }
    }
    out
}

/// One configuration of the experiment.
#[derive(Debug, Clone, Serialize)]
pub struct Column {
    /// A label, e.g. `table1-col2`.
    pub name: String,
    /// Its hyperparameters.
    pub params: HazardParams,
}

/// The result of one pair under one column.
#[derive(Debug, Clone, Serialize)]
pub struct ColumnResult {
    /// Social route length in metres.
    pub length_m: f64,
    /// Increment over the shortest route, percent.
    pub increment_pct: f64,
    /// Exposure of the social route.
    pub exposure: Exposure,
}

/// The result of one pair.
#[derive(Debug, Clone, Serialize)]
pub struct PairResult {
    /// Index of the pair.
    pub index: usize,
    /// Origin and destination OSM node ids.
    pub nodes: [i64; 2],
    /// Straight-line distance in metres.
    pub euclid_m: f64,
    /// Shortest route length in metres (L_sp).
    pub shortest_m: f64,
    /// Exposure of the shortest route (under the first column's bands).
    pub shortest_exposure: Exposure,
    /// One result per column.
    pub columns: Vec<ColumnResult>,
    /// Sub-network nodes and edges.
    pub subnet: [usize; 2],
    /// Betweenness time in milliseconds.
    pub bc_ms: f64,
    /// Whether and how the pair's box grew.
    pub box_growth: GrowthReport,
}

/// What an experiment runs: its columns and sub-network settings.
#[derive(Debug, Clone)]
pub struct Experiment<'a> {
    /// The street graph.
    pub graph: &'a StreetGraph,
    /// Zones in force.
    pub zones: &'a Zones,
    /// Hyperparameter sets.
    pub columns: Vec<Column>,
    /// Box side in metres.
    pub box_m: f64,
    /// Betweenness mode.
    pub bc: BcMode,
    /// How a box without a route grows.
    pub growth: BoxGrowth,
}

/// Routes one pair under every column; the sub-network's betweenness is computed once.
pub fn evaluate_pair(
    ex: &Experiment,
    cache: &BcCache,
    pair: (NodeIx, NodeIx),
    index: usize,
) -> Result<PairResult, RouteError> {
    let (graph, zones, columns, box_m, bc) = (ex.graph, ex.zones, &ex.columns, ex.box_m, ex.bc);
    let (a, b) = (graph.node(pair.0).pos, graph.node(pair.1).pos);
    let mut results = Vec::with_capacity(columns.len());
    let mut first = None;
    for c in columns {
        let q = RouteQuery {
            from: a,
            to: b,
            params: c.params.clone(),
            box_m,
            box_snap_m: 0.0,
            box_side_step_m: 0.0,
            snap_max_m: 1.0,
            zones,
            usage: None,
            bc,
            growth: ex.growth,
        };
        let o = route(graph, cache, &q)?;
        results.push(ColumnResult {
            length_m: o.social.length_m,
            increment_pct: o.increment_pct,
            exposure: o.social_exposure.clone(),
        });
        first.get_or_insert(o);
    }
    let o = first.expect("at least one column");
    Ok(PairResult {
        index,
        nodes: [graph.node(pair.0).osm_id.0, graph.node(pair.1).osm_id.0],
        euclid_m: haversine_m(a, b),
        shortest_m: o.shortest.length_m,
        shortest_exposure: o.shortest_exposure,
        columns: results,
        subnet: [o.subnet_nodes, o.subnet_edges],
        bc_ms: o.timings.bc_ms,
        box_growth: o.box_growth,
    })
}

/// Averages over pairs, one row per column, as Table 1 reports them.
#[derive(Debug, Clone, Serialize)]
pub struct SummaryRow {
    /// Column name.
    pub name: String,
    /// Mean shortest route length, metres.
    pub mean_shortest_m: f64,
    /// Mean social route length, metres.
    pub mean_new_m: f64,
    /// Increment of the means, percent (Table 1's "% increment").
    pub increment_of_means_pct: f64,
    /// Mean of the per-pair increments, percent.
    pub mean_increment_pct: f64,
    /// Median per-pair increment, percent.
    pub median_increment_pct: f64,
    /// Share of pairs whose social route differs in length from the shortest.
    pub changed_share: f64,
    /// Mean metres in the inner band (0-100 m), social route.
    pub mean_inner_band_m: f64,
    /// Mean main-road metres, social route.
    pub mean_main_road_m: f64,
}

/// Table 1 rows from pair results.
pub fn summarize(columns: &[Column], pairs: &[PairResult]) -> Vec<SummaryRow> {
    let n = pairs.len().max(1) as f64;
    let mean_shortest = pairs.iter().map(|p| p.shortest_m).sum::<f64>() / n;
    columns
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut incs: Vec<f64> = pairs.iter().map(|p| p.columns[i].increment_pct).collect();
            incs.sort_by(f64::total_cmp);
            let mean_new = pairs.iter().map(|p| p.columns[i].length_m).sum::<f64>() / n;
            SummaryRow {
                name: c.name.clone(),
                mean_shortest_m: mean_shortest,
                mean_new_m: mean_new,
                increment_of_means_pct: (mean_new / mean_shortest - 1.0) * 100.0,
                mean_increment_pct: incs.iter().sum::<f64>() / n,
                median_increment_pct: incs.get(incs.len() / 2).copied().unwrap_or(0.0),
                changed_share: incs.iter().filter(|x| **x > 1e-9).count() as f64 / n,
                mean_inner_band_m: pairs
                    .iter()
                    .map(|p| p.columns[i].exposure.band_m[0])
                    .sum::<f64>()
                    / n,
                mean_main_road_m: pairs
                    .iter()
                    .map(|p| p.columns[i].exposure.main_road_m)
                    .sum::<f64>()
                    / n,
            }
        })
        .collect()
}
