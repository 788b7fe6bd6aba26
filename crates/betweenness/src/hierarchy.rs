//! A contraction hierarchy that keeps every near-shortest path.
//!
//! Nodes are contracted one by one, least important first (edge difference
//! plus contracted neighbours, updated lazily; Geisberger et al. 2008).
//! Contracting `x` adds a shortcut `u -> w` for each arc pair `u -> x -> w`
//! unless a witness search from `u` that avoids `x` finds a path *shorter by
//! more than `tol`*: unlike a plain hierarchy, a witness of (nearly) equal
//! length does not suppress the shortcut, and parallel arcs of nearly equal
//! length are both kept. So
//! every path within `tol` of shortest is represented by exactly one
//! up-then-down path of the hierarchy (each arc stands for one path), which
//! is what lets [`crate::bc`] detect ties instead of hiding them.
//!
//! Lengths in metres; `tol` far above the rounding of any sum of lengths.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::heap::RadixHeap;

/// One arc of the hierarchy.
#[derive(Debug, Clone, Copy)]
pub(crate) struct HArc {
    pub tail: u32,
    pub head: u32,
    /// Length in metres (for a shortcut, the sum of its parts).
    pub len: f64,
    /// For a shortcut, the arcs `tail -> middle` and `middle -> head` it
    /// stands for (both created earlier).
    pub parts: Option<(u32, u32)>,
}

/// The hierarchy: ranks, and arcs whose ids start with the input arcs.
#[derive(Debug)]
pub(crate) struct Hierarchy {
    /// Contraction rank of each node (`0` contracted first).
    pub rank: Vec<u32>,
    /// The input arcs (same ids), then the shortcuts in creation order.
    pub arcs: Vec<HArc>,
    /// Ids of the arcs that are part of the hierarchy: every shortcut and
    /// every input arc that no shortcut made strictly longer than needed.
    pub kept: Vec<u32>,
}

/// Settled-node limit of a witness search. A search that stops early adds
/// the shortcut, which is never wrong, only an extra arc.
const WITNESS_LIMIT: usize = 25;

impl Hierarchy {
    /// Builds the hierarchy of `n` nodes and the arcs `(tail, head, len)`
    /// (positive lengths, no self-loops, at most one arc per node pair).
    #[cfg(test)]
    pub fn build(n: usize, input: impl IntoIterator<Item = (u32, u32, f64)>, tol: f64) -> Self {
        Self::build_with_last(n, input, tol, &[])
    }

    /// [`Hierarchy::build`] with the nodes `last` contracted last, in this
    /// order (so the last of them gets the top rank `n - 1`). Arcs among
    /// them may have length `0`.
    pub fn build_with_last(
        n: usize,
        input: impl IntoIterator<Item = (u32, u32, f64)>,
        tol: f64,
        last: &[u32],
    ) -> Self {
        let mut b = Builder::new(n, tol);
        for (tail, head, len) in input {
            b.add_arc(tail, head, len, None);
        }
        let mut held = vec![false; n];
        for &x in last {
            held[x as usize] = true;
        }
        let mut queue = BinaryHeap::with_capacity(n);
        for x in 0..n as u32 {
            if !held[x as usize] {
                queue.push(Reverse((b.priority(x), x)));
            }
        }
        let mut rank = vec![0u32; n];
        let mut next = 0u32;
        while let Some(Reverse((prio, x))) = queue.pop() {
            if b.done[x as usize] || held[x as usize] {
                continue;
            }
            // Lazy update: contract only if still no worse than the next one.
            let now = b.priority(x);
            if now > prio
                && let Some(&Reverse((best, _))) = queue.peek()
                && now > best
            {
                queue.push(Reverse((now, x)));
                continue;
            }
            let neighbours = b.contract(x);
            rank[x as usize] = next;
            next += 1;
            for y in neighbours {
                b.deleted[y as usize] += 1;
                queue.push(Reverse((b.priority(y), y)));
            }
        }
        for &x in last {
            b.contract(x);
            rank[x as usize] = next;
            next += 1;
        }
        Self {
            rank,
            arcs: b.arcs,
            kept: b.kept,
        }
    }
}

struct Builder {
    tol: f64,
    arcs: Vec<HArc>,
    kept: Vec<u32>,
    /// Live arcs between uncontracted nodes, by tail (`node` = head) and by
    /// head (`node` = tail), with their lengths inline so that the witness
    /// searches need not look them up.
    out: Vec<Vec<Adj>>,
    inn: Vec<Vec<Adj>>,
    done: Vec<bool>,
    /// Contracted neighbours of each node.
    deleted: Vec<u32>,
    search: Witness,
    /// Marks the heads of a contraction's out-arcs during its witness searches.
    target: Vec<bool>,
    /// Reused lists: a contraction's arcs and the `(in, out)` pairs that
    /// need a shortcut.
    ins: Vec<Adj>,
    outs: Vec<Adj>,
    found: Vec<(Adj, Adj)>,
}

/// An arc seen from one end: the other end, its id and length.
#[derive(Debug, Clone, Copy)]
struct Adj {
    node: u32,
    id: u32,
    len: f64,
}

/// Buffers of the witness searches.
struct Witness {
    dist: Vec<f64>,
    touched: Vec<u32>,
    heap: RadixHeap,
}

impl Witness {
    /// Dijkstra from `s` over `out` avoiding `avoid`, up to distance `bound`
    /// or `limit` settled nodes, or until the `targets` nodes marked in
    /// `target` are settled; leaves distances in `dist`.
    #[allow(clippy::too_many_arguments)]
    fn run(
        &mut self,
        out: &[Vec<Adj>],
        s: u32,
        avoid: u32,
        bound: f64,
        limit: usize,
        target: &[bool],
        mut targets: usize,
    ) {
        for &v in &self.touched {
            self.dist[v as usize] = f64::INFINITY;
        }
        self.touched.clear();
        self.heap.clear();
        self.dist[s as usize] = 0.0;
        self.touched.push(s);
        self.heap.push(0, s);
        let mut settled = 0;
        while let Some((key, v)) = self.heap.pop() {
            let d = f64::from_bits(key);
            if d > self.dist[v as usize] {
                continue;
            }
            if d > bound || settled == limit {
                break;
            }
            settled += 1;
            if target[v as usize] {
                targets -= 1;
                if targets == 0 {
                    break;
                }
            }
            for a in &out[v as usize] {
                if a.node == avoid {
                    continue;
                }
                let nd = d + a.len;
                let w = a.node as usize;
                if nd < self.dist[w] {
                    if self.dist[w] == f64::INFINITY {
                        self.touched.push(a.node);
                    }
                    self.dist[w] = nd;
                    self.heap.push(nd.to_bits(), a.node);
                }
            }
        }
    }
}

impl Builder {
    fn new(n: usize, tol: f64) -> Self {
        Self {
            tol,
            arcs: Vec::new(),
            kept: Vec::new(),
            out: vec![Vec::new(); n],
            inn: vec![Vec::new(); n],
            done: vec![false; n],
            deleted: vec![0; n],
            search: Witness {
                dist: vec![f64::INFINITY; n],
                touched: Vec::new(),
                heap: RadixHeap::new(),
            },
            target: vec![false; n],
            ins: Vec::new(),
            outs: Vec::new(),
            found: Vec::new(),
        }
    }

    fn add_arc(&mut self, tail: u32, head: u32, len: f64, parts: Option<(u32, u32)>) {
        let id = self.arcs.len() as u32;
        self.arcs.push(HArc {
            tail,
            head,
            len,
            parts,
        });
        self.out[tail as usize].push(Adj {
            node: head,
            id,
            len,
        });
        self.inn[head as usize].push(Adj {
            node: tail,
            id,
            len,
        });
    }

    /// Arc pairs `u -> x -> w` that need a shortcut, into `found`.
    fn shortcuts(&mut self, x: u32) {
        self.found.clear();
        self.ins.clone_from(&self.inn[x as usize]);
        self.outs.clone_from(&self.out[x as usize]);
        for &a1 in &self.ins {
            let u = a1.node;
            let bound = self
                .outs
                .iter()
                .filter(|a| a.node != u)
                .map(|a| a1.len + a.len)
                .fold(f64::NEG_INFINITY, f64::max);
            if bound == f64::NEG_INFINITY {
                continue;
            }
            let mut targets = 0;
            for a2 in &self.outs {
                let w = a2.node as usize;
                if a2.node != u && !self.target[w] {
                    self.target[w] = true;
                    targets += 1;
                }
            }
            let limit = WITNESS_LIMIT;
            let bound = bound + self.tol;
            self.search
                .run(&self.out, u, x, bound, limit, &self.target, targets);
            for a2 in &self.outs {
                self.target[a2.node as usize] = false;
            }
            for &a2 in &self.outs {
                // No witness shorter by more than `tol` (unreached: infinite).
                let witness = self.search.dist[a2.node as usize];
                if a2.node != u && witness >= a1.len + a2.len - self.tol {
                    self.found.push((a1, a2));
                }
            }
        }
    }

    /// Edge difference, counting every arc pair `u -> x -> w` as a shortcut
    /// (no witness searches: as good an order on street networks, at a
    /// fifth of the cost), plus contracted neighbours.
    fn priority(&self, x: u32) -> i64 {
        let (ins, outs) = (&self.inn[x as usize], &self.out[x as usize]);
        let mut pairs = 0i64;
        for a1 in ins {
            pairs += outs.iter().filter(|a2| a2.node != a1.node).count() as i64;
        }
        pairs - (ins.len() + outs.len()) as i64 + i64::from(self.deleted[x as usize])
    }

    /// Contracts `x`: adds its shortcuts, keeps its arcs as hierarchy arcs
    /// and takes them out of the remaining graph. Returns its neighbours.
    fn contract(&mut self, x: u32) -> Vec<u32> {
        self.shortcuts(x);
        let found = std::mem::take(&mut self.found);
        for &(a1, a2) in &found {
            let (u, w) = (a1.node, a2.node);
            let len = a1.len + a2.len;
            // An existing arc u -> w longer than the shortcut can never be
            // on a shortest path again: drop it.
            let tol = self.tol;
            let mut dropped = Vec::new();
            self.out[u as usize].retain(|a| {
                let dominated = a.node == w && a.len > len + tol;
                if dominated {
                    dropped.push(a.id);
                }
                !dominated
            });
            for id in dropped {
                self.inn[w as usize].retain(|b| b.id != id);
            }
            self.add_arc(u, w, len, Some((a1.id, a2.id)));
        }
        self.found = found;
        self.done[x as usize] = true;
        let mut neighbours = Vec::new();
        for a in std::mem::take(&mut self.out[x as usize]) {
            self.inn[a.node as usize].retain(|b| b.id != a.id);
            self.kept.push(a.id);
            neighbours.push(a.node);
        }
        for a in std::mem::take(&mut self.inn[x as usize]) {
            self.out[a.node as usize].retain(|b| b.id != a.id);
            self.kept.push(a.id);
            neighbours.push(a.node);
        }
        neighbours.sort_unstable();
        neighbours.dedup();
        neighbours
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Shortest distances over the hierarchy: up from `s`, then every node
    /// in descending rank over the arcs that go down.
    fn hierarchy_distances(h: &Hierarchy, n: usize, s: u32) -> Vec<f64> {
        let mut d = vec![f64::INFINITY; n];
        d[s as usize] = 0.0;
        let mut by_rank: Vec<u32> = (0..n as u32).collect();
        by_rank.sort_by_key(|&v| h.rank[v as usize]);
        // Up: ranks increase along every arc, so ascending rank is a topological order.
        for &v in &by_rank {
            for &a in &h.kept {
                let arc = h.arcs[a as usize];
                if arc.tail == v && h.rank[arc.head as usize] > h.rank[v as usize] {
                    let nd = d[v as usize] + arc.len;
                    d[arc.head as usize] = d[arc.head as usize].min(nd);
                }
            }
        }
        for &v in by_rank.iter().rev() {
            for &a in &h.kept {
                let arc = h.arcs[a as usize];
                if arc.tail == v && h.rank[arc.head as usize] < h.rank[v as usize] {
                    let nd = d[v as usize] + arc.len;
                    d[arc.head as usize] = d[arc.head as usize].min(nd);
                }
            }
        }
        d
    }

    #[test]
    fn up_down_distances_are_shortest_distances() {
        let tg = crate::testgraph::street_grid(&crate::testgraph::GridParams::sized(9, 7), 2);
        let g = crate::Csr::from_edges(tg.n, &tg.edges).unwrap();
        let mut arcs = Vec::new();
        for u in 0..g.node_count() as u32 {
            for e in g.out_edges(u) {
                match arcs.iter_mut().find(|(a, b, _)| (*a, *b) == (u, e.target)) {
                    Some(arc) => arc.2 = f64::min(arc.2, e.length),
                    None if u != e.target => arcs.push((u, e.target, e.length)),
                    None => {}
                }
            }
        }
        let n = g.node_count();
        let h = Hierarchy::build(n, arcs.iter().copied(), 1e-7);
        for s in [0u32, 17, 40] {
            let want: Vec<f64> = (0..n as u32)
                .map(|t| crate::dijkstra(&g, s, t, |e| g.length(e)).map_or(f64::INFINITY, |p| p.0))
                .collect();
            let got = hierarchy_distances(&h, n, s);
            for t in 0..n {
                assert!(
                    (want[t] - got[t]).abs() < 1e-6 || want[t] == got[t],
                    "{s} -> {t}"
                );
            }
        }
    }
}
