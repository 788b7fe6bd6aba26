//! Brandes betweenness centrality with NetworkX 3.x semantics.
//!
//! # What exactly is computed
//!
//! The graph is treated like NetworkX's `nx.MultiDiGraph` with one edge per
//! [`Csr`](crate::Csr) edge (added in edge-id order, key = edge id, attribute `length`):
//!
//! * **Shortest-path search.** Dijkstra from every source over *node pairs*:
//!   parallel edges `u -> v` are collapsed to their minimum length, as
//!   NetworkX's weight function on a multigraph takes the minimum over keys.
//!   Path counts use exact `f64` equality of tentative distances
//!   (`dist[v] + len == dist[w]` is a tie: `sigma[w] += sigma[v]`).
//! * **Accumulation** (Brandes) per node pair `(v, w)`.
//! * **Rescaling** for directed, normalised betweenness: pair values are
//!   multiplied by `1 / (k (n - 1))` with `k` the number of sources (`k = n`
//!   for the exact variant), node values (endpoints excluded) by
//!   `1 / ((n - 1)(n - 2))`; no rescaling when `n < 2` (edges) or `n < 3`
//!   (nodes), as in NetworkX.
//! * **Multigraph keys** (`_add_edge_keys`): the value of pair `(u, v)` is split
//!   equally among the parallel edges whose length equals the pair's minimum;
//!   longer parallel edges get `0`.
//! * **Self-loops get `0`** and are ignored by the search. This matches
//!   NetworkX for self-loops of positive length. For a self-loop of length
//!   `0` NetworkX's tie test accepts the loop as a zero-length detour: the
//!   loop gets a nonzero value and the node's path count is doubled, which
//!   can skew other edges too. This crate deliberately does not copy that;
//!   it is the only known difference.
//!
//! # How
//!
//! Brandes' algorithm from every source, in parallel over sources (rayon),
//! except that a node with a single out-neighbour gets no search of its own:
//! its dependencies follow from its neighbour's search with other target
//! weights (`fold.rs`; a quarter of the nodes of a street network,
//! about 1.3x less work). Sampled sources each get their own search.
//! Dead-end trees (two-way, hanging from one node; a tenth of the arcs) are
//! left out of the searches from outside them and added after each, every
//! node at its parent's distance plus the arc and with its path count
//! (1.25x).
//! Searches use per-thread buffers that are reused, so nothing is allocated
//! per source. Nodes are renumbered internally in breadth-first order for cache
//! locality. Predecessors are not stored: the accumulation re-tests
//! `dist[v] + len == dist[w]` with the same floating-point operation, which
//! gives exactly NetworkX's predecessor sets, on each node's incoming node
//! pairs (NetworkX-order search) or, after the fast searches, on a record of
//! the arcs whose relaxation lowered or tied a distance, read backwards in
//! one flat loop (a per-node loop mispredicts its exit about every other
//! node: 1.08x, and the record skips half the arcs).
//!
//! * If all lengths are positive and not negligible against the total length
//!   (the normal case for streets), the order in which equal distances are
//!   settled cannot change the result, and the search uses a bucket queue
//!   with an occupancy bitmap and branch-free relaxation; the 8,192 buckets
//!   live in one preallocated pool of node ids with a fixed room per bucket,
//!   so the relaxation loop has no capacity check, no call and no bounds
//!   check on the queue (a bucket that fills up makes the search start over
//!   with more room). Buckets are
//!   slightly narrower than the shortest edge, so a bucket's nodes are final
//!   when it is reached, unless that needs more than 8,192 buckets; then
//!   buckets are 1/8,189 of the longest edge and the few shorter ("light")
//!   arcs are ordered by a small heap within the current bucket. A radix
//!   heap is the fallback for extreme length ranges.
//! * Otherwise (zero-length edges) the search reproduces NetworkX's heap
//!   discipline exactly — a binary heap of `(dist, push counter)` with lazy
//!   deletion, arcs in NetworkX's adjacency order, and NetworkX's handling
//!   of ties that reach already settled nodes — so that even then the
//!   results agree. The one common case, a single zero-length two-way
//!   street (two map nodes at the same point; one in some 5 km boxes of
//!   Porto, where it made everything 14x slower), is still swept, source by
//!   source, with NetworkX's values at that street reproduced exactly (see
//!   `sweep.rs`); sources with another tie get the NetworkX-order search.
//!
//! **Sweeps** (`sweep.rs`, the default for positive lengths): a source whose
//! shortest paths have no (near-)tie has a shortest-path *tree*, path counts
//! 1 and integer dependencies, so the search and accumulation can run as two
//! flat passes over a contraction hierarchy (PHAST) instead, eight sources
//! at a time in vector lanes: 3-4.3x less time on 5 km boxes of Milan than
//! the searches below, and bitwise the same values. Sources with a tie
//! get the classic search described next; if ties are the rule (probed on a
//! few sources first) no hierarchy is built.
//!
//! Results are deterministic: sources are split into a fixed number of
//! chunks, independent of the number of threads, and chunk sums are added in
//! order.
//!
//! # Layout
//!
//! The submodules follow the computation, each using only those listed
//! before it: `bucket` (the cyclic bucket queue), `pair_graph` (the
//! multigraph collapsed to node pairs, with its dead-end trees and fold
//! groups), `search` (one source's shortest-path DAG with path counts),
//! `accumulate` (the dependencies propagated back, per source or per fold
//! group), `parallel` (sources in fixed chunks over rayon, cancel checks),
//! `sweep` (the hierarchy sweeps for tie-free sources) and `driver` (the
//! entry points re-exported here, and NetworkX's rescaling).

mod accumulate;
mod bucket;
mod driver;
mod pair_graph;
mod parallel;
mod search;
mod sweep;

pub use driver::{
    Betweenness, betweenness, betweenness_classic, betweenness_from_sources,
    betweenness_from_sources_until, betweenness_unfolded, edge_betweenness,
    edge_betweenness_estimated, edge_betweenness_estimated_until, edge_betweenness_sampled,
    edge_betweenness_sampled_until, edge_betweenness_until, node_betweenness, sample_sources,
};

// Graph JSON reading for the unit tests, shared with the cross-check tests.
#[cfg(test)]
#[path = "../tests/common/mod.rs"]
mod test_common;

/// `x` if `cond`, else `0.0`, by bit masking (keeps hot loops branch-free).
#[inline]
fn keep_if(cond: bool, x: f64) -> f64 {
    f64::from_bits(x.to_bits() & u64::from(cond).wrapping_neg())
}
