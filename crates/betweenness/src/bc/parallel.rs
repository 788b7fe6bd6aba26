//! The parallel part: sources spread over rayon threads, sums in a fixed order.
//!
//! Every way of computing betweenness (per source, per fold group, by the
//! sweeps) ends up here: items are cut into [`CHUNKS`] fixed chunks, each
//! chunk sums into its own accumulators with per-thread buffers, and the
//! chunk sums are added in order, so the result does not depend on the
//! number of threads. Cancellation is checked between sources; a cancelled
//! run throws its partial sums away.

use rayon::prelude::*;

use super::pair_graph::PairGraph;
use super::search::{Scratch, Strategy};
use crate::fold::Folding;
use shyway_cancel::{Cancel, Cancelled};

/// Number of source chunks; fixed so that results do not depend on the
/// number of threads.
const CHUNKS: usize = 32;

/// Raw (unscaled) pair sums and node sums (by external id).
pub(crate) type RawSums = (Vec<f64>, Vec<f64>);

/// Raw (unscaled) pair and node sums over `sources` (external ids); node
/// sums are returned by external id.
pub(super) fn raw_sums(
    g: &PairGraph,
    sources: &[u32],
    strategy: Strategy,
    cancel: &Cancel,
) -> Result<RawSums, Cancelled> {
    sum_over(
        g,
        strategy,
        sources.len(),
        cancel,
        |scratch, i, pair_acc, node_acc| {
            let s = g.to_int[sources[i] as usize];
            scratch.run(g, strategy, s, pair_acc, node_acc);
        },
    )
}

/// [`raw_sums`] over all sources, one search per fold group (positive
/// lengths only); with `groups`, over the sources of those fold groups only.
pub(super) fn raw_sums_folded(
    g: &PairGraph,
    fold: &Folding,
    groups: Option<&[u32]>,
    strategy: Strategy,
    cancel: &Cancel,
) -> Result<RawSums, Cancelled> {
    sum_over(
        g,
        strategy,
        groups.map_or(fold.groups(), <[u32]>::len),
        cancel,
        |scratch, i, pair_acc, node_acc| {
            let gi = group_at(groups, i);
            scratch.run_group(g, strategy, fold, gi, pair_acc, node_acc);
        },
    )
}

/// The `i`-th fold group of a run over `groups` (all groups when `None`).
#[inline]
pub(super) fn group_at(groups: Option<&[u32]>, i: usize) -> usize {
    groups.map_or(i, |ids| ids[i] as usize)
}

/// Runs `work(scratch, i, pair_acc, node_acc)` for `i in 0..items` in
/// parallel and sums the accumulators in a fixed order.
fn sum_over(
    g: &PairGraph,
    strategy: Strategy,
    items: usize,
    cancel: &Cancel,
    work: impl Fn(&mut Scratch, usize, &mut [f64], &mut [f64]) + Sync,
) -> Result<RawSums, Cancelled> {
    sum_over_chunks(
        g,
        items,
        cancel,
        || Scratch::new(g.n, g.fwd.len(), strategy),
        |scratch, range, pair_acc, node_acc| {
            for i in range {
                if cancel.is_cancelled() {
                    return;
                }
                work(scratch, i, pair_acc, node_acc);
            }
        },
    )
}

/// Runs `work(scratch, chunk, pair_acc, node_acc)` over [`CHUNKS`] fixed
/// chunks of `0..items` in parallel, `scratch` from `new_scratch` per
/// thread, and sums the chunks' accumulators in order (so the result does
/// not depend on the number of threads). Node sums come back by external id.
///
/// `work` should return early once `cancel` is cancelled; the partial sums are then
/// thrown away and the result is `Err(Cancelled)`.
pub(super) fn sum_over_chunks<S>(
    g: &PairGraph,
    items: usize,
    cancel: &Cancel,
    new_scratch: impl Fn() -> S + Sync + Send,
    work: impl Fn(&mut S, std::ops::Range<usize>, &mut [f64], &mut [f64]) + Sync + Send,
) -> Result<RawSums, Cancelled> {
    let pairs = g.rev.len();
    let n = g.n;
    if items == 0 {
        return Ok((vec![0.0; pairs], vec![0.0; n]));
    }
    let chunk = items.div_ceil(CHUNKS);
    let chunks: Vec<std::ops::Range<usize>> = (0..items)
        .step_by(chunk)
        .map(|start| start..(start + chunk).min(items))
        .collect();
    let parts: Vec<(Vec<f64>, Vec<f64>)> = chunks
        .into_par_iter()
        .map_init(&new_scratch, |scratch, range| {
            if cancel.is_cancelled() {
                return (Vec::new(), Vec::new());
            }
            let mut pair_acc = vec![0.0; pairs];
            let mut node_acc = vec![0.0; n];
            work(scratch, range, &mut pair_acc, &mut node_acc);
            (pair_acc, node_acc)
        })
        .collect();
    // Cancellation latches, so a chunk that stopped early is seen here.
    cancel.check()?;
    let mut parts = parts.into_iter();
    let (mut pair_sum, mut node_sum) = parts.next().unwrap_or_default();
    for (p, q) in parts {
        pair_sum.iter_mut().zip(&p).for_each(|(a, b)| *a += b);
        node_sum.iter_mut().zip(&q).for_each(|(a, b)| *a += b);
    }
    // Node sums back to external ids.
    let node_sum = g.to_int.iter().map(|&i| node_sum[i as usize]).collect();
    Ok((pair_sum, node_sum))
}
