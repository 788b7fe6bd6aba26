//! The multigraph as the searches see it: one arc per node pair.
//!
//! NetworkX's weight function on a multigraph takes the minimum over the
//! parallel edges, so every search runs on node pairs, not edges; the pair
//! graph holds the collapsed forward and reverse arcs, the map from edges
//! back to pairs (for splitting a pair's value over its keys), and what is
//! derived once per graph rather than per source: the locality renumbering,
//! the dead-end trees the fast searches leave out, the fold groups and the
//! tolerances that decide which search is safe.

use crate::csr::Csr;
use crate::fold::Folding;

/// Arc of the collapsed (one arc per node pair) adjacency.
#[derive(Debug, Clone, Copy)]
pub(super) struct Arc {
    /// Minimum length in metres over the parallel edges of this node pair.
    pub(super) len: f64,
    /// The other end: head for forward arcs, tail for reverse arcs.
    pub(super) node: u32,
    /// Pair id (the position of the pair's reverse arc), which the
    /// accumulation sums into.
    pub(super) pair: u32,
}

/// Breadth-first order of the nodes over the graph's edges taken as
/// undirected, components in order of their smallest node id: nearby nodes
/// get nearby internal ids, which keeps the per-source scans cache-friendly
/// whatever the input id order. Returns `(to_internal, to_external)`.
fn locality_order(g: &Csr) -> (Vec<u32>, Vec<u32>) {
    let n = g.node_count();
    let mut deg = vec![0u32; n + 1];
    for e in 0..g.edge_count() as u32 {
        let (u, v, _) = g.edge(e);
        deg[u as usize + 1] += 1;
        deg[v as usize + 1] += 1;
    }
    for v in 0..n {
        deg[v + 1] += deg[v];
    }
    let mut fill = deg[..n].to_vec();
    let mut nbr = vec![0u32; 2 * g.edge_count()];
    for e in 0..g.edge_count() as u32 {
        let (u, v, _) = g.edge(e);
        nbr[fill[u as usize] as usize] = v;
        fill[u as usize] += 1;
        nbr[fill[v as usize] as usize] = u;
        fill[v as usize] += 1;
    }
    const NONE: u32 = u32::MAX;
    let mut to_int = vec![NONE; n];
    let mut to_ext = Vec::with_capacity(n);
    for root in 0..n {
        if to_int[root] != NONE {
            continue;
        }
        to_int[root] = to_ext.len() as u32;
        to_ext.push(root as u32);
        let mut head = to_ext.len() - 1;
        while head < to_ext.len() {
            let v = to_ext[head] as usize;
            head += 1;
            for &w in &nbr[deg[v] as usize..deg[v + 1] as usize] {
                if to_int[w as usize] == NONE {
                    to_int[w as usize] = to_ext.len() as u32;
                    to_ext.push(w);
                }
            }
        }
    }
    (to_int, to_ext)
}

/// The multigraph collapsed to node pairs, as NetworkX's search sees it.
/// Nodes are renumbered internally by [`locality_order`]; each node's arcs
/// keep the order of its edges.
#[derive(Debug)]
pub(super) struct PairGraph {
    pub(super) n: usize,
    /// External (caller's) node id to internal id.
    pub(super) to_int: Vec<u32>,
    /// Forward arcs of each node, in order of first occurrence of the pair
    /// among the node's edges (NetworkX's adjacency order).
    fwd_off: Vec<u32>,
    pub(super) fwd: Vec<Arc>,
    /// Reverse arcs of each node; the position of an arc is its pair id.
    rev_off: Vec<u32>,
    pub(super) rev: Vec<Arc>,
    /// Forward arcs without the arcs into dead-end trees (see
    /// [`PairGraph::tree_nodes`]); tree nodes have none.
    core_off: Vec<u32>,
    pub(super) core: Vec<Arc>,
    /// Dead-end trees, parents first: a tree node's only arcs, apart from
    /// those to its own subtree, are to and from its parent. A search from
    /// outside a tree reaches the tree only through its root's parent, so the
    /// fast searches leave trees out and add them after (a tenth of the arcs
    /// of a street network).
    pub(super) tree_nodes: Vec<TreeNode>,
    pub(super) in_tree: Vec<bool>,
    /// Pair id of each edge if the edge has its pair's minimum length, else `u32::MAX`.
    pub(super) edge_pair: Vec<u32>,
    /// Number of minimum-length edges of each pair.
    pub(super) pair_keys: Vec<u32>,
    /// Whether no tie can reach an already settled node (all lengths > 0 and
    /// not absorbed by rounding), so that the pop order among equal distances
    /// cannot change the result.
    pub(super) fast: bool,
    /// Smallest and largest arc length (fast path bucket queue).
    pub(super) min_len: f64,
    pub(super) max_len: f64,
    /// Two distances closer than this may compare differently once shifted
    /// by a chain length (see
    /// [`Scratch::run_group`](super::search::Scratch::run_group)): far above
    /// the rounding error of any sum of arc lengths, far below real length
    /// differences.
    pub(super) tie_tol: f64,
}

/// A node of a dead-end tree (see [`PairGraph::tree_nodes`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct TreeNode {
    pub(super) node: u32,
    pub(super) parent: u32,
    /// Length of `parent -> node` in metres.
    pub(super) len: f64,
    /// Pair id of `parent -> node`.
    pub(super) pair: u32,
}

impl PairGraph {
    pub(super) fn new(g: &Csr) -> Self {
        let n = g.node_count();
        let m = g.edge_count();
        const NONE: u32 = u32::MAX;
        // Forward pairs in first-occurrence order; `slot[v]` = pair index of
        // (u, v) while processing u, valid when `owner[v] == u`.
        let mut owner = vec![NONE; n];
        let mut slot = vec![0u32; n];
        let mut fwd_off = Vec::with_capacity(n + 1);
        let mut fwd: Vec<Arc> = Vec::with_capacity(m);
        let mut fwd_tail: Vec<u32> = Vec::with_capacity(m);
        let mut edge_fwd = vec![NONE; m];
        let (to_int, to_ext) = locality_order(g);
        fwd_off.push(0u32);
        for u in 0..n as u32 {
            for e in g.out_edges(to_ext[u as usize]) {
                let target = to_int[e.target as usize];
                if target == u {
                    continue;
                }
                let v = target as usize;
                if owner[v] == u {
                    let a = &mut fwd[slot[v] as usize];
                    if e.length < a.len {
                        a.len = e.length;
                    }
                    edge_fwd[e.id as usize] = slot[v];
                } else {
                    owner[v] = u;
                    slot[v] = fwd.len() as u32;
                    edge_fwd[e.id as usize] = fwd.len() as u32;
                    fwd.push(Arc {
                        len: e.length,
                        node: target,
                        pair: 0,
                    });
                    fwd_tail.push(u);
                }
            }
            fwd_off.push(fwd.len() as u32);
        }
        // Reverse arcs: counting sort of the pairs by head, stable in tail.
        let pairs = fwd.len();
        let mut rev_off = vec![0u32; n + 1];
        for a in &fwd {
            rev_off[a.node as usize + 1] += 1;
        }
        for v in 0..n {
            rev_off[v + 1] += rev_off[v];
        }
        let mut fill = rev_off[..n].to_vec();
        let mut rev = vec![
            Arc {
                len: 0.0,
                node: 0,
                pair: 0
            };
            pairs
        ];
        for (a, &tail) in fwd.iter_mut().zip(&fwd_tail) {
            let pos = &mut fill[a.node as usize];
            rev[*pos as usize] = Arc {
                len: a.len,
                node: tail,
                pair: *pos,
            };
            a.pair = *pos;
            *pos += 1;
        }
        let mut edge_pair = vec![NONE; m];
        let mut pair_keys = vec![0u32; pairs];
        for e in 0..m {
            let f = edge_fwd[e];
            if f != NONE && g.length(e as u32) == fwd[f as usize].len {
                let p = fwd[f as usize].pair;
                edge_pair[e] = p;
                pair_keys[p as usize] += 1;
            }
        }
        // Fast path iff every arc length exceeds the rounding slack of any
        // distance: no shortest-path distance exceeds the sum of all arc
        // lengths, and fl(d + w) > d when w > d * 2^-53.
        let total: f64 = fwd.iter().map(|a| a.len).sum();
        let min = fwd.iter().map(|a| a.len).fold(f64::INFINITY, f64::min);
        let fast = fwd.is_empty() || (total.is_finite() && min > total * f64::EPSILON);
        let max_len = fwd.iter().map(|a| a.len).fold(0.0, f64::max);
        let mut pg = Self {
            n,
            to_int,
            fwd_off,
            fwd,
            rev_off,
            rev,
            core_off: Vec::new(),
            core: Vec::new(),
            tree_nodes: Vec::new(),
            in_tree: Vec::new(),
            edge_pair,
            pair_keys,
            fast,
            min_len: min,
            max_len,
            tie_tol: total * 1e-11,
        };
        (pg.in_tree, pg.tree_nodes) = pg.dead_end_trees();
        (pg.core_off, pg.core) = pg.core_arcs();
        pg
    }

    /// Strips dead-end trees leaf by leaf: a node whose only arcs, apart
    /// from those to stripped nodes, are one to and one from the same
    /// parent, where the parent keeps another out-neighbour. A stripped
    /// node's parent is looked at again (a worklist, not sweeps: a long path
    /// numbered against its direction would take a sweep per node). Returns
    /// [`PairGraph::in_tree`] and [`PairGraph::tree_nodes`].
    fn dead_end_trees(&self) -> (Vec<bool>, Vec<TreeNode>) {
        let mut in_tree = vec![false; self.n];
        let mut stripped = Vec::new();
        let mut work: Vec<u32> = (0..self.n as u32).rev().collect();
        while let Some(x) = work.pop() {
            if in_tree[x as usize] {
                continue;
            }
            let kept = |a: &&Arc| !in_tree[a.node as usize];
            let mut out = self.fwd_arcs(x).iter().filter(kept);
            let mut back = self.rev[self.rev_range(x)].iter().filter(kept);
            if let (Some(o), None, Some(b), None) =
                (out.next(), out.next(), back.next(), back.next())
                && o.node == b.node
                && o.node != x
                && self.fwd_arcs(o.node).iter().filter(kept).count() >= 2
            {
                in_tree[x as usize] = true;
                stripped.push(TreeNode {
                    node: x,
                    parent: o.node,
                    len: b.len,
                    pair: b.pair,
                });
                work.push(o.node);
            }
        }
        // Parents before children, for adding them after a search.
        stripped.reverse();
        (in_tree, stripped)
    }

    /// [`PairGraph::core_off`] and [`PairGraph::core`]: the forward arcs
    /// between nodes outside the dead-end trees.
    fn core_arcs(&self) -> (Vec<u32>, Vec<Arc>) {
        let mut core_off = Vec::with_capacity(self.n + 1);
        let mut core = Vec::with_capacity(self.fwd.len());
        core_off.push(0u32);
        for v in 0..self.n as u32 {
            if !self.in_tree[v as usize] {
                let arcs = self.fwd_arcs(v).iter();
                core.extend(arcs.filter(|a| !self.in_tree[a.node as usize]));
            }
            core_off.push(core.len() as u32);
        }
        (core_off, core)
    }

    /// Fold groups of the nodes with a single out-neighbour (see
    /// [`crate::fold`]).
    pub(super) fn folding(&self) -> Folding {
        Folding::new(self.n, |v| match self.fwd_arcs(v) {
            [only] => {
                let range = self.rev_range(only.node);
                let at = self.rev[range.clone()].iter().position(|a| a.node == v)?;
                Some((only.node, (range.start + at) as u32))
            }
            _ => None,
        })
    }

    /// The arcs a fast search relaxes: the core arcs when it starts outside
    /// the dead-end trees (they are added after the search), else all.
    pub(super) fn adjacency(&self, from_core: bool) -> Adjacency<'_> {
        if from_core {
            Adjacency {
                off: &self.core_off,
                arcs: &self.core,
            }
        } else {
            Adjacency {
                off: &self.fwd_off,
                arcs: &self.fwd,
            }
        }
    }

    /// The one zero-length two-way street `(u, v)` (internal ids) that alone
    /// keeps the graph off the fast path: exactly two arcs of length `0`,
    /// `u -> v` and `v -> u`, and every other arc long enough for
    /// [`PairGraph::fast`]. The sweeps reproduce NetworkX's treatment of it
    /// (see `sweep.rs`).
    pub(super) fn zero_pair(&self) -> Option<(u32, u32)> {
        if self.fast {
            return None;
        }
        let total: f64 = self.fwd.iter().map(|a| a.len).sum();
        if !total.is_finite() {
            return None;
        }
        let mut zero = Vec::new();
        for u in 0..self.n as u32 {
            for a in self.fwd_arcs(u) {
                if a.len == 0.0 {
                    if zero.len() == 2 {
                        return None;
                    }
                    zero.push((u, a.node));
                } else if a.len <= total * f64::EPSILON {
                    return None;
                }
            }
        }
        match zero[..] {
            [(u, v), (x, y)] if u == y && v == x && u != v => Some((u, v)),
            _ => None,
        }
    }

    #[inline]
    pub(super) fn fwd_arcs(&self, v: u32) -> &[Arc] {
        let v = v as usize;
        &self.fwd[self.fwd_off[v] as usize..self.fwd_off[v + 1] as usize]
    }

    #[inline]
    pub(super) fn rev_range(&self, v: u32) -> std::ops::Range<usize> {
        let v = v as usize;
        self.rev_off[v] as usize..self.rev_off[v + 1] as usize
    }
}

/// Forward arcs in compressed-sparse-row form: all of a graph's, or its
/// core's.
#[derive(Debug, Clone, Copy)]
pub(super) struct Adjacency<'a> {
    off: &'a [u32],
    arcs: &'a [Arc],
}

impl<'a> Adjacency<'a> {
    #[inline]
    pub(super) fn of(&self, v: u32) -> &'a [Arc] {
        let v = v as usize;
        &self.arcs[self.off[v] as usize..self.off[v + 1] as usize]
    }
}
