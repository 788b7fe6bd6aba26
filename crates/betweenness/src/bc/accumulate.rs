//! The accumulation: dependencies propagated back over a search's DAG.
//!
//! Brandes' second half, run after each search on the same [`Scratch`]: the
//! NetworkX-order variant re-derives predecessors from each node's reverse
//! arcs, the fast one replays the search's tape backwards in one flat loop.
//! Also here, because they are accumulation with other target weights: a
//! fold group's single search standing in for all its members
//! ([`Scratch::run_group`]), and the closed-form sums over the group's
//! chains ([`add_chains`]), which the sweeps use as well.

use super::keep_if;
use super::pair_graph::{Arc, PairGraph};
use super::search::{NodeState, Scratch, Strategy, UNREACHED};
use crate::fold::Folding;

impl Scratch {
    /// Brandes from source `s` (internal id): the search `strategy` picks,
    /// its accumulation into `pair_acc` and `node_acc`, then the buffers reset.
    pub(super) fn run(
        &mut self,
        g: &PairGraph,
        strategy: Strategy,
        s: u32,
        pair_acc: &mut [f64],
        node_acc: &mut [f64],
    ) {
        match strategy {
            Strategy::Exact => {
                self.search_exact(g, s);
                self.accumulate_exact(g, s, pair_acc, node_acc);
            }
            Strategy::Radix | Strategy::Buckets { .. } => {
                self.search_fast(g, strategy, s);
                self.accumulate_fast(g, 1.0, pair_acc, node_acc);
            }
        }
        self.reset();
    }

    /// Brandes from every member of fold group `gi` (see [`crate::fold`])
    /// with one search from its root `r`; positive lengths only.
    ///
    /// A member `s` (other than `r`) reaches every target beyond `r` over its
    /// chain `s -> .. -> r` and then `r`'s shortest paths, and reaches the
    /// nodes of its chain over the chain. So on `r`'s shortest-path DAG a
    /// target `t` is reached by all `G` members, less the `sub(t)` members
    /// below `t` in `r`'s tree: the accumulation runs with target weight
    /// `G - sub(t)` (`delta` starts at `-sub(t)`, the `1` becomes `G`). The
    /// chain arcs and chain nodes then get, from each member below them, the
    /// number of its targets beyond them, added in closed form.
    pub(super) fn run_group(
        &mut self,
        g: &PairGraph,
        strategy: Strategy,
        fold: &Folding,
        gi: usize,
        pair_acc: &mut [f64],
        node_acc: &mut [f64],
    ) {
        let (base, members) = fold.group(gi);
        let r = members[0];
        for (k, &x) in members.iter().enumerate().skip(1) {
            self.st[x as usize].delta = -f64::from(fold.sub[base + k]);
        }
        // Shifting all distances by a member's chain length changes their
        // rounding, which can turn a tie into a non-tie or back; so a group
        // whose root search meets any (near-)tie gets one search per member.
        self.tie_tol = if members.len() > 1 { g.tie_tol } else { -1.0 };
        self.near_tie = false;
        self.search_fast(g, strategy, r);
        self.tie_tol = -1.0;
        if self.near_tie {
            for &x in &members[1..] {
                self.st[x as usize].delta = 0.0;
            }
            self.accumulate_fast(g, 1.0, pair_acc, node_acc);
            self.reset();
            for &x in &members[1..] {
                self.st[x as usize] = UNREACHED;
            }
            for &x in &members[1..] {
                self.run(g, strategy, x, pair_acc, node_acc);
            }
            return;
        }
        self.accumulate_fast(g, members.len() as f64, pair_acc, node_acc);
        if members.len() > 1 {
            let Self {
                st,
                order,
                fold_tmp,
                ..
            } = &mut *self;
            let reached = |x: u32| st[x as usize].dist.is_finite();
            add_chains(fold, gi, fold_tmp, reached, order.len(), pair_acc, node_acc);
            for &x in &members[1..] {
                self.st[x as usize] = UNREACHED;
            }
        }
        self.reset();
    }

    /// Brandes accumulation over `order` in reverse. The predecessors of `w`
    /// are exactly the reached `v` with `dist[v] + len(v, w) == dist[w]`
    /// (the set NetworkX collects in `P[w]`), found by re-scanning `w`'s
    /// reverse arcs. With zero lengths a predecessor may come later in
    /// `order` than `w` (NetworkX then loses its contribution; so do we).
    fn accumulate_exact(
        &mut self,
        g: &PairGraph,
        s: u32,
        pair_acc: &mut [f64],
        node_acc: &mut [f64],
    ) {
        let Self { st, order, .. } = self;
        for &w in order.iter().rev() {
            let wi = w as usize;
            let dw = st[wi].dist;
            let coeff = (1.0 + st[wi].delta) / st[wi].sigma;
            let range = g.rev_range(w);
            for (arc, acc) in g.rev[range.clone()].iter().zip(&mut pair_acc[range]) {
                let v = &mut st[arc.node as usize];
                if v.dist + arc.len == dw {
                    let c = v.sigma * coeff;
                    *acc += c;
                    v.delta += c;
                }
            }
            if w != s {
                node_acc[wi] += st[wi].delta;
            }
        }
    }

    /// [`accumulate_exact`](Self::accumulate_exact) for positive lengths,
    /// over the arcs the search recorded ([`Scratch::tape`]) backwards:
    /// every arc out of `w` comes before every arc into `w` whose tail
    /// precedes `w` on a shortest path, so `w`'s dependency is complete when
    /// those are reached. One flat, branch-free loop (adding `0.0` for arcs
    /// that are not on a shortest path); then the node sums. `weight` is the
    /// target weight (`1` for plain Brandes; see [`run_group`](Self::run_group)).
    fn accumulate_fast(
        &mut self,
        g: &PairGraph,
        weight: f64,
        pair_acc: &mut [f64],
        node_acc: &mut [f64],
    ) {
        let Self {
            st,
            order,
            tape,
            tape_len,
            ..
        } = self;
        // Slices, for the reason given in `search_dial_once` (search.rs).
        let st: &mut [NodeState] = st;
        let rev: &[Arc] = &g.rev;
        for &(pair, w) in tape[..*tape_len].iter().rev() {
            let arc = rev[pair as usize];
            let sw = st[w as usize];
            let v = &mut st[arc.node as usize];
            // NetworkX's `coeff = (1 + delta[w]) / sigma[w]`, then `sigma[v] * coeff`;
            // once per arc, as the flat loop sees no node boundaries (keeping
            // 1 / sigma per node instead measured no faster).
            let coeff = (weight + sw.delta) / sw.sigma;
            let c = keep_if(v.dist + arc.len == sw.dist, v.sigma * coeff);
            pair_acc[pair as usize] += c;
            v.delta += c;
        }
        for &w in order.iter().skip(1) {
            node_acc[w as usize] += st[w as usize].delta;
        }
    }
}

/// The chain arcs and chain nodes of fold group `gi` (more than one member)
/// after its root's search has been accumulated with the group's target
/// weights (see [`Scratch::run_group`]): each gets, from each member below
/// it, the number of that member's targets beyond it, in closed form.
/// `reached(x)`: whether the root's search reached node `x`; `reached_count`:
/// how many nodes it reached, the root included.
pub(super) fn add_chains(
    fold: &Folding,
    gi: usize,
    fold_tmp: &mut Vec<(f64, f64, f64)>,
    reached: impl Fn(u32) -> bool,
    reached_count: usize,
    pair_acc: &mut [f64],
    node_acc: &mut [f64],
) {
    let (base, members) = fold.group(gi);
    let r = members[0];
    let reached_count = reached_count as f64;
    // q[k]: number of targets of member k; sum[k]: sum over k's
    // subtree of q - depth; above[k]: ancestors of k (root excluded)
    // that the root does not reach.
    let len = members.len();
    fold_tmp.clear();
    fold_tmp.resize(len, (0.0, 0.0, 0.0));
    for k in 1..len {
        let p = fold.parent[base + k] as usize;
        let above = fold_tmp[p].2
            + if p != 0 && !reached(members[p]) {
                1.0
            } else {
                0.0
            };
        let x = members[k];
        let q = reached_count + above - if reached(x) { 1.0 } else { 0.0 };
        fold_tmp[k] = (q, q - f64::from(fold.depth[base + k]), above);
    }
    for k in (1..len).rev() {
        let (q, sum, _) = fold_tmp[k];
        let x = members[k] as usize;
        let sub = f64::from(fold.sub[base + k]);
        // Paths from the members below x (x included) across x's arc.
        let across = sum + sub * f64::from(fold.depth[base + k]);
        pair_acc[fold.chain_pair[base + k] as usize] += across;
        // x is inner to the same paths except its own; the `+ sub`
        // undoes the `-sub(x)` start of delta, which the
        // accumulation added for a reached x.
        node_acc[x] += across - q + if reached(x as u32) { sub } else { 0.0 };
        let p = fold.parent[base + k] as usize;
        fold_tmp[p].1 += sum;
    }
    node_acc[r as usize] += fold_tmp[0].1;
}
