//! Deterministic synthetic street networks for tests and benchmarks.
//!
//! [`street_grid`] builds a perturbed grid that looks like a city district:
//! intersections jittered around a regular grid, two-way streets (one edge
//! per direction), some one-way streets, some removed blocks, a few parallel
//! edges (equal or longer length) and self-loops. Lengths are in metres and
//! never shorter than the straight-line distance between the intersections,
//! so [`TestGraph::coords`] gives an admissible A* heuristic.
//!
//! ```
//! use shyway_betweenness::testgraph::{street_grid, GridParams};
//! let g = street_grid(&GridParams::default(), 1);
//! assert_eq!(g.n, 3600);
//! assert!((7_000..8_200).contains(&g.edges.len()));
//! assert_eq!(g.edges, street_grid(&GridParams::default(), 1).edges);
//! ```

use crate::rng::SplitMix64;

/// Parameters of [`street_grid`].
#[derive(Debug, Clone, PartialEq)]
pub struct GridParams {
    /// Intersections per column.
    pub rows: usize,
    /// Intersections per row.
    pub cols: usize,
    /// Grid spacing in metres.
    pub spacing_m: f64,
    /// Maximum displacement of an intersection along each axis, in metres.
    pub jitter_m: f64,
    /// Street length = straight-line distance times a factor drawn uniformly
    /// from `1.0..max_detour` (curved streets).
    pub max_detour: f64,
    /// Fraction of grid blocks to remove (only where both ends keep >= 2 streets).
    pub removed_fraction: f64,
    /// Fraction of the remaining streets that are one-way (random direction).
    pub one_way_fraction: f64,
    /// Fraction of streets with an extra parallel edge (half equal, half longer).
    pub parallel_fraction: f64,
    /// Fraction of intersections with a self-loop (a small loop road).
    pub self_loop_fraction: f64,
    /// If set, lengths are rounded *up* to a multiple of this many metres,
    /// which creates many exactly tied shortest paths.
    pub quantum_m: Option<f64>,
}

impl Default for GridParams {
    /// A 60 x 60 district of ~5 km x 5 km with about 3,600 nodes and 7,600
    /// directed edges, lengths about 20-200 m: the size of a Milan test box.
    fn default() -> Self {
        Self {
            rows: 60,
            cols: 60,
            spacing_m: 85.0,
            jitter_m: 25.0,
            max_detour: 1.3,
            removed_fraction: 0.36,
            one_way_fraction: 0.45,
            parallel_fraction: 0.02,
            self_loop_fraction: 0.005,
            quantum_m: None,
        }
    }
}

impl GridParams {
    /// A 12 x 12 grid (144 nodes) for fast unit tests.
    pub fn small() -> Self {
        Self {
            rows: 12,
            cols: 12,
            ..Self::default()
        }
    }

    /// Same as the default with `rows x cols` intersections.
    pub fn sized(rows: usize, cols: usize) -> Self {
        Self {
            rows,
            cols,
            ..Self::default()
        }
    }
}

/// A generated graph: `n` nodes, `(tail, head, length_m)` edges (edge id =
/// index) and planar coordinates in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct TestGraph {
    /// Number of nodes.
    pub n: usize,
    /// `(tail, head, length_m)`; the index is the edge id.
    pub edges: Vec<(u32, u32, f64)>,
    /// `(x, y)` of each node in metres.
    pub coords: Vec<(f64, f64)>,
}

impl TestGraph {
    /// Straight-line distance in metres between two nodes.
    pub fn euclid(&self, a: u32, b: u32) -> f64 {
        let (ax, ay) = self.coords[a as usize];
        let (bx, by) = self.coords[b as usize];
        (ax - bx).hypot(ay - by)
    }
}

/// Generates a perturbed street grid, deterministic in `seed`.
pub fn street_grid(p: &GridParams, seed: u64) -> TestGraph {
    let mut rng = SplitMix64::new(seed ^ 0x5348_5957_4159_0001);
    let (rows, cols) = (p.rows, p.cols);
    let n = rows * cols;
    let id = |r: usize, c: usize| (r * cols + c) as u32;
    let coords: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let (r, c) = (i / cols, i % cols);
            (
                c as f64 * p.spacing_m + rng.range_f64(-p.jitter_m, p.jitter_m),
                r as f64 * p.spacing_m + rng.range_f64(-p.jitter_m, p.jitter_m),
            )
        })
        .collect();
    let mut segments = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            if c + 1 < cols {
                segments.push((id(r, c), id(r, c + 1)));
            }
            if r + 1 < rows {
                segments.push((id(r, c), id(r + 1, c)));
            }
        }
    }
    // Remove blocks while keeping every intersection at degree >= 2.
    let mut degree = vec![0u32; n];
    for &(a, b) in &segments {
        degree[a as usize] += 1;
        degree[b as usize] += 1;
    }
    let mut kept = Vec::with_capacity(segments.len());
    for &(a, b) in &segments {
        let removable = degree[a as usize] > 2 && degree[b as usize] > 2;
        if removable && rng.chance(p.removed_fraction) {
            degree[a as usize] -= 1;
            degree[b as usize] -= 1;
        } else {
            kept.push((a, b));
        }
    }
    let euclid = |a: u32, b: u32| {
        let (ax, ay) = coords[a as usize];
        let (bx, by) = coords[b as usize];
        (ax - bx).hypot(ay - by)
    };
    let quantise = |x: f64| match p.quantum_m {
        Some(q) => (x / q).ceil() * q,
        None => x,
    };
    let mut edges = Vec::with_capacity(kept.len() * 2);
    for &(a, b) in &kept {
        let len = quantise(euclid(a, b) * rng.range_f64(1.0, p.max_detour));
        let (a, b) = if rng.chance(0.5) { (a, b) } else { (b, a) };
        edges.push((a, b, len));
        if !rng.chance(p.one_way_fraction) {
            edges.push((b, a, len));
        }
        if rng.chance(p.parallel_fraction) {
            let extra = if rng.chance(0.5) {
                len
            } else {
                quantise(len * rng.range_f64(1.05, 1.5))
            };
            edges.push((a, b, extra));
        }
    }
    for v in 0..n as u32 {
        if rng.chance(p.self_loop_fraction) {
            edges.push((v, v, quantise(rng.range_f64(20.0, 120.0))));
        }
    }
    TestGraph { n, edges, coords }
}

/// The same graph with node ids permuted at random (deterministic in
/// `seed`), e.g. to mimic the arbitrary id order of imported map data.
/// Edge ids and edge order are kept.
pub fn shuffle_nodes(g: &TestGraph, seed: u64) -> TestGraph {
    let mut rng = SplitMix64::new(seed ^ 0x5348_5957_4159_0002);
    let mut perm: Vec<u32> = (0..g.n as u32).collect();
    for i in (1..perm.len()).rev() {
        let j = rng.below(i as u64 + 1) as usize;
        perm.swap(i, j);
    }
    let mut coords = vec![(0.0, 0.0); g.n];
    for (old, &new) in perm.iter().enumerate() {
        coords[new as usize] = g.coords[old];
    }
    TestGraph {
        n: g.n,
        edges: g
            .edges
            .iter()
            .map(|&(u, v, w)| (perm[u as usize], perm[v as usize], w))
            .collect(),
        coords,
    }
}
