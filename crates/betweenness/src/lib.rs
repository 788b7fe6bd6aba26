//! Fast, exact edge betweenness centrality and shortest paths on a compact
//! directed street multigraph.
//!
//! * [`Csr`]: the graph, `u32` node ids `0..n`, `u32` edge ids `0..m`, one
//!   length in metres per edge; parallel edges and self-loops allowed.
//! * [`edge_betweenness`], [`node_betweenness`], [`betweenness`] (both at
//!   once): exact Brandes betweenness, equal to NetworkX 3.x's
//!   `edge_betweenness_centrality` / `betweenness_centrality` with
//!   `weight="length", normalized=True` on the equivalent `nx.MultiDiGraph`
//!   (see [`bc`] for the exact semantics, including parallel edges).
//! * [`edge_betweenness_sampled`], [`betweenness_from_sources`]: the same from
//!   a subset of sources, scaled like NetworkX's `k` option.
//! * [`dijkstra`], [`astar`]: point-to-point cheapest paths as edge-id lists
//!   under any non-negative per-edge cost.
//! * [`testgraph`]: deterministic synthetic street grids for tests and benchmarks.
//!
//! Betweenness runs in parallel over sources on the current rayon thread pool
//! with per-thread buffers (no allocation per source); sources without ties
//! are swept over a contraction hierarchy ([`bc`] explains how). Lengths only matter
//! through their ratios and sums; metres are the convention throughout.
//!
//! # Checked against and measured
//!
//! Every edge and node value agrees with NetworkX 3.6.1 and networkit 11.3
//! to a relative 2.2e-16 (one rounding) on the test graphs of
//! `tests/reference_crosscheck.rs` (including a real 1.2 km box of Milan)
//! and on real 5 km boxes of Milan. On the 60 x 60 test grid (3,600 nodes,
//! 7,807 edges, the size of a Milan test box) exact edge and node
//! betweenness takes 0.03 s on 2 cores, 24-26x less than networkit; on real
//! 5 km boxes of Milan (3,200-4,800 nodes) 0.04-0.08 s, 23-31x less than
//! networkit and some 5,000x less than NetworkX. Run
//! `cargo run -p shyway-betweenness --release --example bench_vs_reference`
//! to reproduce; `tests/reference/bc/README.md` has the full table.
//!
//! ```
//! use shyway_betweenness::{Csr, edge_betweenness, dijkstra};
//! // A two-way street 0 <-> 1 <-> 2 (80 m and 120 m) and a one-way bypass 0 -> 2 of 250 m.
//! let g = Csr::from_edges(
//!     3,
//!     &[(0, 1, 80.0), (1, 0, 80.0), (1, 2, 120.0), (2, 1, 120.0), (0, 2, 250.0)],
//! )
//! .unwrap();
//! let bc = edge_betweenness(&g);
//! // The bypass is longer than 80 + 120 m, so no shortest path uses it.
//! assert_eq!(bc[4], 0.0);
//! // 0 -> 1 carries the pairs (0, 1) and (0, 2): 2 of n (n - 1) = 6.
//! assert!((bc[0] - 2.0 / 6.0).abs() < 1e-15);
//! assert_eq!(dijkstra(&g, 0, 2, |e| g.length(e)), Some((200.0, vec![0, 2])));
//! ```

pub mod bc;
mod csr;
mod fold;
mod heap;
mod hierarchy;
mod path;
mod rng;
pub mod testgraph;

pub use bc::{
    Betweenness, betweenness, betweenness_from_sources, betweenness_from_sources_until,
    edge_betweenness, edge_betweenness_estimated, edge_betweenness_estimated_until,
    edge_betweenness_sampled, edge_betweenness_sampled_until, edge_betweenness_until,
    node_betweenness, sample_sources,
};
pub use csr::{Csr, CsrError, OutEdge};
pub use path::{astar, dijkstra};
pub use shyway_cancel::{Cancel, Cancelled};
