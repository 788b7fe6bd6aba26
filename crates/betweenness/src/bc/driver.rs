//! The entry points: which computation to run, and NetworkX's scaling.
//!
//! Each public function builds the [`PairGraph`], picks the search
//! [`Strategy`] and one of three ways to cover the sources (the hierarchy
//! sweeps, one search per fold group, or one search per source; see
//! [`Force`]), runs it through the parallel chunks, and rescales the raw
//! sums like NetworkX ([`finish`]). The `_until` variants take a [`Cancel`]
//! token; the others pass one that never fires.

use super::pair_graph::PairGraph;
use super::parallel::{raw_sums, raw_sums_folded};
use super::search::Strategy;
use super::sweep;
use crate::csr::Csr;
use crate::fold::Folding;
use crate::rng::SplitMix64;
use shyway_cancel::{Cancel, Cancelled};

/// Edge and node betweenness from one pass of Brandes' algorithm.
#[derive(Debug, Clone, PartialEq)]
pub struct Betweenness {
    /// Normalised edge betweenness, indexed by edge id (NetworkX's
    /// `edge_betweenness_centrality(G, weight="length", normalized=True)`).
    pub edges: Vec<f64>,
    /// Normalised node betweenness without endpoints, indexed by node id
    /// (NetworkX's `betweenness_centrality(G, weight="length", normalized=True)`).
    pub nodes: Vec<f64>,
}

/// Scales raw sums like NetworkX's `_rescale` and splits pair values over
/// parallel keys like `_add_edge_keys`. `sources = None` means all nodes.
fn finish(g: &PairGraph, raw: (Vec<f64>, Vec<f64>), sources: Option<&[u32]>) -> Betweenness {
    let (pair_raw, mut nodes) = raw;
    let n = g.n;
    let k = sources.map_or(n, <[u32]>::len);
    // Edges: endpoints included, N = n.
    let pair_scale = if n < 2 {
        1.0
    } else {
        1.0 / (k as f64 * (n - 1) as f64)
    };
    let edges = g
        .edge_pair
        .iter()
        .map(|&p| {
            if p == u32::MAX {
                0.0
            } else {
                let p = p as usize;
                (pair_raw[p] * pair_scale) / f64::from(g.pair_keys[p])
            }
        })
        .collect();
    // Nodes: endpoints excluded, N = n - 1.
    if n >= 3 {
        let big_n = (n - 1) as f64;
        match sources {
            // NetworkX turns k == n into the exact case for nodes.
            Some(src) if src.len() != n => {
                let kf = src.len() as f64;
                let scale_source = if src.len() > 1 {
                    1.0 / ((kf - 1.0) * (big_n - 1.0))
                } else {
                    f64::NAN
                };
                let scale_nonsource = 1.0 / (kf * (big_n - 1.0));
                let mut is_source = vec![false; n];
                for &s in src {
                    is_source[s as usize] = true;
                }
                for (v, b) in nodes.iter_mut().enumerate() {
                    *b *= if is_source[v] {
                        scale_source
                    } else {
                        scale_nonsource
                    };
                }
            }
            _ => {
                let scale = 1.0 / (big_n * (big_n - 1.0));
                nodes.iter_mut().for_each(|b| *b *= scale);
            }
        }
    }
    Betweenness { edges, nodes }
}

fn all_sources(n: usize) -> Vec<u32> {
    (0..n as u32).collect()
}

/// Which search to use; `Auto` picks by the graph's lengths.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Force {
    Auto,
    /// `Auto` with one search per source (no fold groups).
    Unfolded,
    /// `Auto` without the hierarchy sweeps (see [`sweep`]).
    Classic,
    #[cfg(test)]
    Exact,
    #[cfg(test)]
    Radix,
    /// Bucket queue with wide buckets (a third of the longest arc), so that
    /// most arcs are light.
    #[cfg(test)]
    Light,
}

pub(crate) fn betweenness_with(g: &Csr, force: Force) -> Betweenness {
    betweenness_and_stats(g, force).0
}

/// [`betweenness_with`] and, when the sweeps were considered, what they did.
pub(crate) fn betweenness_and_stats(
    g: &Csr,
    force: Force,
) -> (Betweenness, Option<sweep::SweepStats>) {
    match betweenness_and_stats_until(g, force, &Cancel::never()) {
        Ok(r) => r,
        Err(Cancelled) => unreachable!("a token that is never cancelled"),
    }
}

/// [`betweenness_and_stats`], stopping with `Err(Cancelled)` soon after `cancel` is.
pub(crate) fn betweenness_and_stats_until(
    g: &Csr,
    force: Force,
    cancel: &Cancel,
) -> Result<(Betweenness, Option<sweep::SweepStats>), Cancelled> {
    let pg = PairGraph::new(g);
    let sources = all_sources(pg.n);
    let strategy = match force {
        Force::Auto | Force::Unfolded | Force::Classic => pg.strategy(),
        #[cfg(test)]
        Force::Exact => Strategy::Exact,
        #[cfg(test)]
        Force::Radix if pg.fast => Strategy::Radix,
        #[cfg(test)]
        Force::Radix => Strategy::Exact,
        #[cfg(test)]
        Force::Light if pg.fast && !pg.fwd.is_empty() => Strategy::Buckets {
            inv: 3.0 / pg.max_len,
            light: true,
        },
        #[cfg(test)]
        Force::Light => Strategy::Exact,
    };
    let mut stats = None;
    let raw = if force == Force::Auto && strategy == Strategy::Exact && pg.zero_pair().is_some() {
        // One zero-length two-way street (two nodes mapped at the same
        // point): the sweeps still apply, source by source (see `sweep`).
        let single = Folding::new(pg.n, |_| None);
        let (raw, s) = sweep::raw_sums_swept(&pg, &single, None, strategy, cancel)?;
        stats = Some(s);
        raw
    } else if strategy == Strategy::Exact || force == Force::Unfolded {
        raw_sums(&pg, &sources, strategy, cancel)?
    } else if force == Force::Auto {
        let (raw, s) = sweep::raw_sums_swept(&pg, &pg.folding(), None, strategy, cancel)?;
        stats = Some(s);
        raw
    } else {
        raw_sums_folded(&pg, &pg.folding(), None, strategy, cancel)?
    };
    Ok((finish(&pg, raw, None), stats))
}

/// [`betweenness`] without the hierarchy sweeps: every fold group gets a
/// bucket-queue (or radix-heap) search. The same values up to summation
/// order; for benchmarks and cross-checks.
pub fn betweenness_classic(g: &Csr) -> Betweenness {
    betweenness_with(g, Force::Classic)
}

/// Exact edge and node betweenness in one pass (see the [module docs](crate::bc)
/// for the precise NetworkX-compatible semantics). Edge lengths are read from
/// the graph, in metres.
///
/// ```
/// use shyway_betweenness::{Csr, betweenness};
/// // A one-way triangle 0 -> 1 -> 2 -> 0 of 100 m streets.
/// let g = Csr::from_edges(3, &[(0, 1, 100.0), (1, 2, 100.0), (2, 0, 100.0)]).unwrap();
/// let bc = betweenness(&g);
/// // Each edge carries 3 of the 6 ordered pairs' shortest paths: 3 / (3 * 2).
/// assert!(bc.edges.iter().all(|&b| (b - 0.5).abs() < 1e-12));
/// // Each node is inside one of the 2 * 1 = 2 possible paths.
/// assert!(bc.nodes.iter().all(|&b| (b - 0.5).abs() < 1e-12));
/// ```
pub fn betweenness(g: &Csr) -> Betweenness {
    betweenness_with(g, Force::Auto)
}

/// [`betweenness`] with one search per source, without the fold groups: the
/// same values up to summation order. For benchmarks and cross-checks.
pub fn betweenness_unfolded(g: &Csr) -> Betweenness {
    betweenness_with(g, Force::Unfolded)
}

/// Exact normalised edge betweenness, indexed by edge id; equal (up to
/// floating-point summation order) to NetworkX's
/// `nx.edge_betweenness_centrality(G, weight="length", normalized=True)` on
/// the equivalent `nx.MultiDiGraph`. Lengths are in metres (only their ratios
/// matter).
///
/// ```
/// use shyway_betweenness::{Csr, edge_betweenness};
/// // Two parallel 50 m edges 0 -> 1 share the pair's value; the 80 m one gets 0.
/// let g = Csr::from_edges(2, &[(0, 1, 50.0), (0, 1, 80.0), (0, 1, 50.0)]).unwrap();
/// assert_eq!(edge_betweenness(&g), vec![0.25, 0.0, 0.25]);
/// ```
pub fn edge_betweenness(g: &Csr) -> Vec<f64> {
    betweenness(g).edges
}

/// [`edge_betweenness`] that stops soon after `cancel` is cancelled (it is checked
/// between sources), with `Err(Cancelled)` and nothing computed.
///
/// ```
/// use shyway_betweenness::{Cancel, Csr, edge_betweenness_until, testgraph::{street_grid, GridParams}};
/// let t = street_grid(&GridParams::sized(20, 20), 1);
/// let g = Csr::from_edges(t.n, &t.edges).unwrap();
/// let cancel = Cancel::new();
/// assert!(edge_betweenness_until(&g, &cancel).is_ok());
/// cancel.cancel();
/// assert!(edge_betweenness_until(&g, &cancel).is_err());
/// ```
pub fn edge_betweenness_until(g: &Csr, cancel: &Cancel) -> Result<Vec<f64>, Cancelled> {
    Ok(betweenness_and_stats_until(g, Force::Auto, cancel)?.0.edges)
}

/// Exact normalised node betweenness (endpoints excluded), indexed by node
/// id; NetworkX's `nx.betweenness_centrality(G, weight="length",
/// normalized=True)`.
pub fn node_betweenness(g: &Csr) -> Vec<f64> {
    betweenness(g).nodes
}

/// Betweenness from the given source nodes only, scaled like NetworkX's `k`
/// option with exactly these sampled sources: pair sums are extrapolated by
/// `n / k` and normalised by `1 / (n (n - 1))`, i.e. multiplied by
/// `1 / (k (n - 1))`; node values use NetworkX's separate scales for source
/// (`1 / ((k - 1)(n - 2))`) and non-source (`1 / (k (n - 2))`) nodes.
///
/// Sources should be distinct (NetworkX samples without replacement); a
/// repeated source is counted as often as it is listed. An empty list gives
/// all zeros.
///
/// # Panics
/// If a source is not a node id.
pub fn betweenness_from_sources(g: &Csr, sources: &[u32]) -> Betweenness {
    match betweenness_from_sources_until(g, sources, &Cancel::never()) {
        Ok(b) => b,
        Err(Cancelled) => unreachable!("a token that is never cancelled"),
    }
}

/// [`betweenness_from_sources`] that stops soon after `cancel` is cancelled.
///
/// # Panics
/// If a source is not a node id.
pub fn betweenness_from_sources_until(
    g: &Csr,
    sources: &[u32],
    cancel: &Cancel,
) -> Result<Betweenness, Cancelled> {
    let pg = PairGraph::new(g);
    for &s in sources {
        assert!(
            (s as usize) < pg.n,
            "source {s} is not a node id (n = {})",
            pg.n
        );
    }
    if sources.is_empty() {
        return Ok(Betweenness {
            edges: vec![0.0; g.edge_count()],
            nodes: vec![0.0; pg.n],
        });
    }
    let raw = raw_sums(&pg, sources, pg.strategy(), cancel)?;
    Ok(finish(&pg, raw, Some(sources)))
}

/// `k` distinct nodes of `0..n`, uniformly at random and deterministic in
/// `seed` (partial Fisher–Yates with SplitMix64); all nodes if `k >= n`.
pub fn sample_sources(n: usize, k: usize, seed: u64) -> Vec<u32> {
    let mut ids = all_sources(n);
    let k = k.min(n);
    let mut rng = SplitMix64::new(seed);
    for i in 0..k {
        let j = i + rng.below((n - i) as u64) as usize;
        ids.swap(i, j);
    }
    ids.truncate(k);
    ids.sort_unstable();
    ids
}

/// Approximate normalised edge betweenness from `k` sources sampled with
/// [`sample_sources`]`(n, k, seed)`, scaled like NetworkX's
/// `edge_betweenness_centrality(G, k=k, weight="length")`: an unbiased
/// estimate of [`edge_betweenness`]. `k >= n` gives the exact values, `k = 0`
/// all zeros.
///
/// Measured error (`examples/sampled_error.rs`, 60 x 60 test street grid
/// with 3,600 nodes and 7,807 edges, mean of 5 seeds):
///
/// | k (of n) | mean abs err / mean | max abs err / max | rel err, top 1 % edges | top-100 overlap |
/// |---|---|---|---|---|
/// | 36 (1 %) | 32 % | 20 % | 8.7 % | 84 |
/// | 180 (5 %) | 16 % | 9.9 % | 7.8 % | 92 |
/// | 360 (10 %) | 12 % | 7.6 % | 4.5 % | 95 |
/// | 900 (25 %) | 6.8 % | 3.8 % | 2.1 % | 97 |
/// | 1800 (50 %) | 4.1 % | 2.5 % | 1.5 % | 98 |
///
/// Errors shrink roughly like `1 / sqrt(k)`; high-betweenness edges are
/// estimated much better than the many low ones, and the time is
/// proportional to `k`.
pub fn edge_betweenness_sampled(g: &Csr, k: usize, seed: u64) -> Vec<f64> {
    let sources = sample_sources(g.node_count(), k, seed);
    betweenness_from_sources(g, &sources).edges
}

/// [`edge_betweenness_sampled`] that stops soon after `cancel` is cancelled.
pub fn edge_betweenness_sampled_until(
    g: &Csr,
    k: usize,
    seed: u64,
    cancel: &Cancel,
) -> Result<Vec<f64>, Cancelled> {
    let sources = sample_sources(g.node_count(), k, seed);
    Ok(betweenness_from_sources_until(g, &sources, cancel)?.edges)
}

/// An unbiased estimate of [`edge_betweenness`] from the sources of a random
/// `share` (in `(0, 1]`) of the fold groups, swept like the exact computation
/// and extrapolated by the inverse of the share of groups drawn.
///
/// [`edge_betweenness_sampled`] gives each sampled source a search of its own
/// and so costs more per source than the exact computation (which folds and
/// sweeps); this keeps both, so its time is about `share` of the exact time
/// plus the hierarchy's build. A group is a source and the single-exit nodes
/// that hang from it (a quarter of a street network's nodes), so sources are
/// drawn in clusters: for the same share the error is somewhat larger than
/// with independent sources. Groups are drawn without replacement, each with
/// probability `k / groups`, deterministic in `seed`; `share >= 1` is the exact
/// computation. Graphs with zero-length edges (no sweeps) fall back to
/// [`edge_betweenness_sampled`] with `share` of the nodes.
///
/// ```
/// use shyway_betweenness::{edge_betweenness, edge_betweenness_estimated, Csr};
/// use shyway_betweenness::testgraph::{street_grid, GridParams};
/// let t = street_grid(&GridParams::sized(30, 30), 3);
/// let g = Csr::from_edges(t.n, &t.edges).unwrap();
/// let exact = edge_betweenness(&g);
/// assert_eq!(edge_betweenness_estimated(&g, 1.0, 7), exact);
/// let est = edge_betweenness_estimated(&g, 0.3, 7);
/// let sum = |v: &[f64]| v.iter().sum::<f64>();
/// // The total (the mean path length, in edges) is estimated within a few percent.
/// assert!((sum(&est) / sum(&exact) - 1.0).abs() < 0.05);
/// ```
pub fn edge_betweenness_estimated(g: &Csr, share: f64, seed: u64) -> Vec<f64> {
    match edge_betweenness_estimated_until(g, share, seed, &Cancel::never()) {
        Ok(b) => b,
        Err(Cancelled) => unreachable!("a token that is never cancelled"),
    }
}

/// [`edge_betweenness_estimated`] that stops soon after `cancel` is cancelled.
pub fn edge_betweenness_estimated_until(
    g: &Csr,
    share: f64,
    seed: u64,
    cancel: &Cancel,
) -> Result<Vec<f64>, Cancelled> {
    if share.is_nan() || share >= 1.0 {
        return edge_betweenness_until(g, cancel);
    }
    let share = share.max(0.0);
    let pg = PairGraph::new(g);
    let strategy = pg.strategy();
    if strategy == Strategy::Exact {
        let k = (share * pg.n as f64).ceil() as usize;
        return edge_betweenness_sampled_until(g, k, seed, cancel);
    }
    // Systematic sampling: every `step`-th group from a random offset. Groups are in
    // the breadth-first order of their roots, so this spreads the sources over the
    // graph (less variance than independent draws), and each group is drawn with
    // probability exactly 1 / step, so scaling by `step` is unbiased.
    let step = (1.0 / share.max(1e-6)).round().max(1.0) as usize;
    let offset = SplitMix64::new(seed).below(step as u64) as usize;
    Ok(estimated_systematic(&pg, strategy, step, offset, cancel)?.edges)
}

/// Betweenness from the fold groups `offset, offset + step, ...`, scaled by `step`.
fn estimated_systematic(
    pg: &PairGraph,
    strategy: Strategy,
    step: usize,
    offset: usize,
    cancel: &Cancel,
) -> Result<Betweenness, Cancelled> {
    let fold = pg.folding();
    let picked: Vec<u32> = (offset..fold.groups())
        .step_by(step)
        .map(|i| i as u32)
        .collect();
    let ((mut pairs, mut nodes), _) =
        sweep::raw_sums_swept(pg, &fold, Some(&picked), strategy, cancel)?;
    let up = step as f64;
    pairs.iter_mut().for_each(|x| *x *= up);
    nodes.iter_mut().for_each(|x| *x *= up);
    Ok(finish(pg, (pairs, nodes), None))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bc::bucket::MAX_CAP;
    use crate::bc::search::Scratch;

    /// Equal up to summation order: abs 1e-12 + rel 1e-9, entry by entry.
    fn assert_close(ours: &[f64], other: &[f64]) {
        assert_eq!(ours.len(), other.len());
        for (x, y) in ours.iter().zip(other) {
            assert!((x - y).abs() <= 1e-12 + 1e-9 * y.abs(), "{x} vs {y}");
        }
    }

    #[test]
    fn estimates_over_every_offset_average_to_the_exact_values() {
        // Systematic samples with offsets 0..step partition the fold groups, so their
        // mean is the exact betweenness: the estimator is unbiased, and each offset's
        // estimate is near it.
        let t = crate::testgraph::street_grid(&crate::testgraph::GridParams::sized(18, 18), 4);
        let g = Csr::from_edges(t.n, &t.edges).unwrap();
        let exact = betweenness(&g);
        let pg = PairGraph::new(&g);
        let strategy = pg.strategy();
        assert_ne!(
            strategy,
            Strategy::Exact,
            "a street grid has positive lengths"
        );
        for step in [2, 3, 4] {
            let mut mean_edges = vec![0.0; g.edge_count()];
            for offset in 0..step {
                let est =
                    estimated_systematic(&pg, strategy, step, offset, &Cancel::never()).unwrap();
                assert_ne!(est.edges, exact.edges, "one offset is a sample, not all");
                for (m, e) in mean_edges.iter_mut().zip(&est.edges) {
                    *m += e / step as f64;
                }
            }
            assert_close(&mean_edges, &exact.edges);
        }
        // Share 1 is exact; a cancelled token stops it.
        assert_eq!(edge_betweenness_estimated(&g, 1.0, 3), exact.edges);
        let cancel = Cancel::new();
        cancel.cancel();
        assert!(edge_betweenness_estimated_until(&g, 0.25, 3, &cancel).is_err());
    }

    #[test]
    fn tiny_cases() {
        assert!(edge_betweenness(&Csr::from_edges(0, &[]).unwrap()).is_empty());
        let one = Csr::from_edges(1, &[(0, 0, 3.0)]).unwrap();
        assert_eq!(betweenness(&one).edges, vec![0.0]);
        assert_eq!(betweenness(&one).nodes, vec![0.0]);
        // Path 0 -> 1 -> 2.
        let g = Csr::from_edges(3, &[(0, 1, 1.0), (1, 2, 1.0)]).unwrap();
        let bc = betweenness(&g);
        // Edge 0 lies on 0->1 and 0->2: 2 / 6.
        assert_eq!(bc.edges, vec![2.0 / 6.0, 2.0 / 6.0]);
        assert_eq!(bc.nodes, vec![0.0, 0.5, 0.0]);
    }

    #[test]
    fn ties_split_paths() {
        // Diamond 0 -> {1, 2} -> 3 with equal lengths, plus a zero-length edge.
        let edges = [(0, 1, 1.0), (0, 2, 1.0), (1, 3, 1.0), (2, 3, 1.0)];
        let bc = betweenness(&Csr::from_edges(4, &edges).unwrap());
        // Pair 0->1: paths 0->1 and half of 0->3.
        let e = 1.5 / 12.0;
        assert_eq!(bc.edges, vec![e, e, e, e]);
        assert_eq!(bc.nodes, vec![0.0, 0.5 / 6.0, 0.5 / 6.0, 0.0]);
    }

    #[test]
    fn fast_and_exact_paths_agree_without_zero_lengths() {
        let tg = crate::testgraph::street_grid(&crate::testgraph::GridParams::small(), 3);
        let g = Csr::from_edges(tg.n, &tg.edges).unwrap();
        let pg = PairGraph::new(&g);
        assert!(pg.fast);
        assert!(matches!(pg.strategy(), Strategy::Buckets { .. }));
        let a = betweenness_with(&g, Force::Auto);
        let b = betweenness_with(&g, Force::Exact);
        let c = betweenness_with(&g, Force::Radix);
        let d = betweenness_with(&g, Force::Light);
        for other in [&b, &c, &d] {
            assert_close(&a.edges, &other.edges);
            assert_close(&a.nodes, &other.nodes);
        }
    }

    #[test]
    fn zero_lengths_take_the_exact_path() {
        let g = Csr::from_edges(3, &[(0, 1, 0.0), (1, 2, 5.0)]).unwrap();
        assert!(!PairGraph::new(&g).fast);
        assert_eq!(PairGraph::new(&g).strategy(), Strategy::Exact);
        let bc = betweenness(&g);
        assert_eq!(bc.edges, vec![2.0 / 6.0, 2.0 / 6.0]);
        // Zero-length self-loops get 0 (NetworkX would double count here).
        let g = Csr::from_edges(2, &[(0, 0, 0.0), (0, 1, 1.0)]).unwrap();
        assert_eq!(edge_betweenness(&g), vec![0.0, 0.5]);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]

        /// Bucket queue, radix heap, the NetworkX-order search and one search
        /// per source (no fold groups) agree on random multigraphs with
        /// positive float lengths.
        #[test]
        fn strategies_agree(
            n in 1usize..20,
            raw in proptest::collection::vec((0usize..20, 0usize..20, 1u32..400, 0u8..3), 0..70),
        ) {
            // Lengths on a 0.5 m raster (exact ties), on a 0.1 m raster
            // (ties that rounding makes or breaks: 0.1 + 0.2 != 0.3), or
            // arbitrary.
            let edges: Vec<(u32, u32, f64)> = raw
                .iter()
                .map(|&(u, v, l, kind)| {
                    let len = match kind {
                        0 => f64::from(l / 20) * 0.5 + 0.5,
                        1 => f64::from(l / 40 + 1) * 0.1,
                        _ => f64::from(l) * 0.731,
                    };
                    ((u % n) as u32, (v % n) as u32, len)
                })
                .collect();
            let g = Csr::from_edges(n, &edges).unwrap();
            let a = betweenness_with(&g, Force::Auto);
            for other in [
                betweenness_with(&g, Force::Unfolded),
                betweenness_with(&g, Force::Exact),
                betweenness_with(&g, Force::Radix),
                betweenness_with(&g, Force::Light),
            ] {
                for (x, y) in a.edges.iter().zip(&other.edges).chain(a.nodes.iter().zip(&other.nodes)) {
                    proptest::prop_assert!((x - y).abs() <= 1e-12 + 1e-9 * y.abs(), "{} vs {}", x, y);
                }
            }
        }
    }

    #[test]
    fn fold_groups_fall_back_where_rounding_decides_a_tie() {
        // Node 0 leads only to 1, 3 only to 0: both fold into root 1. From 1,
        // 1 -> 3 (0.3 m) beats 1 -> 2 -> 3 (0.1 + 0.2 = 0.30000000000000004);
        // from 0 the sums start at 70 and the two routes tie exactly
        // (70.1 + 0.2 == 70 + 0.3), so NetworkX splits 0's paths to 3.
        let edges = [
            (0, 1, 70.0),
            (1, 0, 70.0),
            (1, 2, 0.1),
            (2, 3, 0.2),
            (1, 3, 0.3),
            (3, 0, 70.0),
            (2, 1, 0.1),
        ];
        assert_eq!(70.0 + 0.1 + 0.2, 70.0 + 0.3);
        assert_ne!(0.1 + 0.2, 0.3);
        let g = Csr::from_edges(4, &edges).unwrap();
        let folded = betweenness_with(&g, Force::Auto);
        let plain = betweenness_with(&g, Force::Unfolded);
        assert_close(&folded.edges, &plain.edges);
        assert_close(&folded.nodes, &plain.nodes);
    }

    /// A wheel: `spokes` two-way spokes of 1 m from a hub, their ends on a
    /// two-way rim of 1 m segments. All ends land in one bucket, so the
    /// pool must grow (or give way to the radix heap).
    fn wheel(spokes: u32) -> Csr {
        let mut edges = Vec::new();
        for v in 1..=spokes {
            let next = v % spokes + 1;
            edges.extend([(0, v, 1.0), (v, 0, 1.0), (v, next, 1.0), (next, v, 1.0)]);
        }
        Csr::from_edges(spokes as usize + 1, &edges).unwrap()
    }

    #[test]
    fn full_buckets_grow_the_pool_or_give_way_to_the_radix_heap() {
        // 300 spokes: room for 8, then 32, 128, 512 per bucket.
        // 3000 spokes: more than MAX_CAP allows, so the radix heap.
        for (spokes, cap, exhausted) in [(300, 512, false), (3000, MAX_CAP, true)] {
            let g = wheel(spokes);
            let pg = PairGraph::new(&g);
            let strategy = pg.strategy();
            let Strategy::Buckets { inv, light } = strategy else {
                panic!("{strategy:?}");
            };
            for light_arcs in [false, true] {
                let mut scratch = Scratch::new(pg.n, pg.fwd.len(), strategy);
                let (mut pairs, mut nodes) = (vec![0.0; pg.rev.len()], vec![0.0; pg.n]);
                let light_strategy = Strategy::Buckets {
                    inv,
                    light: light_arcs || light,
                };
                scratch.run(&pg, light_strategy, pg.to_int[0], &mut pairs, &mut nodes);
                assert_eq!(scratch.pool.cap, cap, "{spokes} spokes");
                assert_eq!(scratch.pool.exhausted, exhausted, "{spokes} spokes");
                // The hub's search reaches each end over its spoke.
                assert_eq!(pairs.iter().filter(|&&p| p == 1.0).count(), spokes as usize);
                assert_eq!(
                    pairs.iter().filter(|&&p| p == 0.0).count(),
                    3 * spokes as usize
                );
                assert!(
                    scratch
                        .st
                        .iter()
                        .all(|w| w.dist.is_infinite() && w.delta == 0.0)
                );
            }
            let a = betweenness_with(&g, Force::Auto);
            let b = betweenness_with(&g, Force::Radix);
            assert_close(&a.edges, &b.edges);
            assert_close(&a.nodes, &b.nodes);
        }
    }

    #[test]
    fn dead_end_trees_are_added_after_the_search_and_searched_from_in_full() {
        // A street grid with two-way dead ends hung on some of its nodes,
        // single (leaves) and of two segments (their ends are leaves).
        let tg = crate::testgraph::street_grid(&crate::testgraph::GridParams::small(), 7);
        let mut edges = tg.edges.clone();
        let mut n = tg.n as u32;
        for (i, at) in (0..tg.n as u32).step_by(5).enumerate() {
            let len = 3.0 + (i % 7) as f64 * 11.3;
            edges.extend([(at, n, len), (n, at, len)]);
            if i % 2 == 0 {
                edges.extend([(n, n + 1, 0.7 * len), (n + 1, n, 0.7 * len)]);
                n += 1;
            }
            n += 1;
        }
        let g = Csr::from_edges(n as usize, &edges).unwrap();
        let pg = PairGraph::new(&g);
        assert!(
            pg.tree_nodes.len() > 10,
            "{} tree nodes",
            pg.tree_nodes.len()
        );
        assert_eq!(pg.core.len() + 2 * pg.tree_nodes.len(), pg.fwd.len());
        let a = betweenness_with(&g, Force::Auto);
        for other in [
            betweenness_with(&g, Force::Unfolded),
            betweenness_with(&g, Force::Exact),
            betweenness_with(&g, Force::Radix),
            betweenness_with(&g, Force::Light),
        ] {
            assert_close(&a.edges, &other.edges);
            assert_close(&a.nodes, &other.nodes);
        }
        // A two-way path is one deep tree from each end, down to the two
        // nodes that keep each other.
        let path: Vec<(u32, u32, f64)> = (0..399u32)
            .flat_map(|v| {
                [
                    (v, v + 1, 1.0 + f64::from(v % 3)),
                    (v + 1, v, 1.0 + f64::from(v % 3)),
                ]
            })
            .collect();
        let g_path = Csr::from_edges(400, &path).unwrap();
        assert_eq!(PairGraph::new(&g_path).tree_nodes.len(), 398);
        let (a, b) = (
            betweenness(&g_path),
            betweenness_with(&g_path, Force::Exact),
        );
        assert_close(&a.edges, &b.edges);
        assert_close(&a.nodes, &b.nodes);
        // Sampled sources, tree nodes among them, against the NetworkX-order search.
        let in_tree = |s: u32| pg.in_tree[pg.to_int[s as usize] as usize];
        let mut sources: Vec<u32> = (0..n).filter(|&s| in_tree(s)).step_by(2).collect();
        sources.extend((0..n).filter(|&s| !in_tree(s)).step_by(7));
        sources.sort_unstable();
        let fast = betweenness_from_sources(&g, &sources);
        let exact = finish(
            &pg,
            raw_sums(&pg, &sources, Strategy::Exact, &Cancel::never()).unwrap(),
            Some(&sources),
        );
        assert_close(&fast.edges, &exact.edges);
        assert_close(&fast.nodes, &exact.nodes);
    }

    #[test]
    fn wide_length_range_uses_light_arcs() {
        // 1 mm next to ~200 m would need too many buckets of 1 mm.
        let mut tg = crate::testgraph::street_grid(&crate::testgraph::GridParams::sized(30, 30), 8);
        tg.edges[3].2 = 0.001;
        let g = Csr::from_edges(tg.n, &tg.edges).unwrap();
        let pg = PairGraph::new(&g);
        assert!(matches!(
            pg.strategy(),
            Strategy::Buckets { light: true, .. }
        ));
        let a = betweenness_with(&g, Force::Auto);
        let b = betweenness_with(&g, Force::Exact);
        assert_close(&a.edges, &b.edges);
    }

    #[test]
    fn sampling_all_nodes_is_exact_and_sampling_is_deterministic() {
        let tg = crate::testgraph::street_grid(&crate::testgraph::GridParams::small(), 5);
        let g = Csr::from_edges(tg.n, &tg.edges).unwrap();
        let exact = edge_betweenness(&g);
        let all = edge_betweenness_sampled(&g, tg.n + 10, 1);
        assert_close(&exact, &all);
        assert_eq!(
            edge_betweenness_sampled(&g, 20, 9),
            edge_betweenness_sampled(&g, 20, 9)
        );
        assert!(edge_betweenness_sampled(&g, 0, 9).iter().all(|&b| b == 0.0));
        let s = sample_sources(100, 10, 4);
        assert_eq!(s.len(), 10);
        assert!(s.windows(2).all(|w| w[0] < w[1]));
    }

    /// A token cancelled while the sources run stops every search path (sweeps,
    /// classic, sampled) with `Err`, and an untouched token gives the usual values.
    #[test]
    fn cancelling_stops_every_search_path() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let tg = crate::testgraph::street_grid(&crate::testgraph::GridParams::sized(40, 40), 3);
        let g = Csr::from_edges(tg.n, &tg.edges).unwrap();
        let live = Cancel::new();
        assert_eq!(
            edge_betweenness_until(&g, &live).unwrap(),
            edge_betweenness(&g)
        );
        for force in [Force::Auto, Force::Classic, Force::Unfolded] {
            // Cancelled after a few checks, i.e. in the middle of the run.
            let root = Cancel::new();
            let checks = AtomicUsize::new(0);
            let token = root.child();
            let r = std::thread::scope(|s| {
                let t = s.spawn(|| betweenness_and_stats_until(&g, force, &token));
                while checks.fetch_add(1, Ordering::Relaxed) < 3 && !t.is_finished() {
                    std::thread::sleep(std::time::Duration::from_micros(200));
                }
                root.cancel();
                t.join().unwrap()
            });
            // Either it finished before the cancel (a fast machine) with the usual
            // values, or it stopped.
            if let Ok((b, _)) = r {
                assert_eq!(b, betweenness_with(&g, force));
            }
            assert!(betweenness_and_stats_until(&g, force, &root).is_err());
        }
        let done = Cancel::new();
        done.cancel();
        assert!(edge_betweenness_sampled_until(&g, 50, 1, &done).is_err());
        assert_eq!(
            edge_betweenness_sampled_until(&g, 50, 1, &Cancel::never()).unwrap(),
            edge_betweenness_sampled(&g, 50, 1)
        );
    }
}
