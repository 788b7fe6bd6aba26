//! The single-source searches: a shortest-path DAG with path counts.
//!
//! From one source, each search settles every reachable node with its
//! distance and number of shortest paths (NetworkX's `sigma`) and leaves
//! what the accumulation needs in [`Scratch`]: the settling order and, for
//! the fast searches, the tape of arcs that lowered or tied a distance.
//! [`Strategy`] picks the search once per graph: NetworkX's own heap
//! discipline when zero lengths make the pop order matter, else a bucket
//! queue (Dial, optionally with a small heap for light arcs) or a radix
//! heap. The per-thread buffers live here too, reused across sources, so
//! nothing is allocated per source.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::bucket::{BUCKETS, BucketPool, MAX_CAP, Queue, next_bucket, round_small};
use super::keep_if;
use super::pair_graph::{Adjacency, PairGraph};
use crate::heap::RadixHeap;

/// How single-source searches order their nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Strategy {
    /// Zero (or negligible) lengths: NetworkX's own heap discipline.
    Exact,
    /// Positive lengths, monotone radix heap.
    Radix,
    /// Positive lengths, bucket queue (Dial): `bucket(d) = round(d * inv)`,
    /// [`BUCKETS`] cyclic buckets. Without `light` arcs the bucket width is a
    /// hair below the minimum length, so a bucket's nodes are final when it
    /// is reached and are taken in any order. With `light` arcs (shorter
    /// than a bucket) the current bucket is ordered by a small binary heap
    /// that also takes the pushes landing in it.
    Buckets { inv: f64, light: bool },
}

impl PairGraph {
    pub(super) fn strategy(&self) -> Strategy {
        if !self.fast {
            return Strategy::Exact;
        }
        if self.fwd.is_empty() {
            return Strategy::Radix;
        }
        // Bucket width a hair below the minimum length, so that with rounding
        // every relaxation from bucket `b` lands in a bucket `> b`; if that
        // needs too many buckets, wider buckets and light arcs.
        let mut inv = (1.0 + 1e-6) / self.min_len;
        let mut light = false;
        if (self.max_len * inv).ceil() + 3.0 > BUCKETS as f64 {
            inv = (BUCKETS - 3) as f64 / self.max_len;
            light = true;
        }
        // Empty buckets are skipped 64 at a time through the occupancy
        // bitmap; the queue pays off while the number of bitmap words a search
        // sweeps (about a cycle each) stays within some 16 per node. Estimate
        // the sweep from the farthest distance seen from a few nodes.
        let probes = [0, self.n / 3, 2 * self.n / 3, self.n - 1];
        let far = probes
            .iter()
            .map(|&s| self.max_distance_from(s as u32))
            .fold(0.0, f64::max);
        let total: f64 = self.fwd.iter().map(|a| a.len).sum();
        if far * inv / 64.0 > 16.0 * self.n as f64 || total * inv >= (1u64 << 50) as f64 {
            return Strategy::Radix;
        }
        Strategy::Buckets { inv, light }
    }

    /// Largest finite shortest-path distance from `s` (plain Dijkstra).
    fn max_distance_from(&self, s: u32) -> f64 {
        let mut dist = vec![f64::INFINITY; self.n];
        let mut heap = RadixHeap::new();
        dist[s as usize] = 0.0;
        heap.push(0, s);
        let mut far = 0.0f64;
        while let Some((key, v)) = heap.pop() {
            let dv = dist[v as usize];
            if key != dv.to_bits() {
                continue;
            }
            far = far.max(dv);
            for a in self.fwd_arcs(v) {
                let nd = dv + a.len;
                if nd < dist[a.node as usize] {
                    dist[a.node as usize] = nd;
                    heap.push(nd.to_bits(), a.node);
                }
            }
        }
        far
    }
}

/// Search state for the exact (NetworkX heap order) path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Seen {
    Unseen,
    Tentative,
    Settled,
}

/// Per-node search state, kept together for locality (one bounds check, one
/// cache line).
#[derive(Debug, Clone, Copy)]
pub(super) struct NodeState {
    /// Tentative, then final, distance from the source in metres.
    pub(super) dist: f64,
    /// Number of shortest paths from the source (NetworkX's `sigma`).
    pub(super) sigma: f64,
    /// Brandes dependency (NetworkX's `delta`).
    pub(super) delta: f64,
    /// Settled by the bucket searches: its later queue entries are stale.
    pub(super) settled: bool,
}

pub(super) const UNREACHED: NodeState = NodeState {
    dist: f64::INFINITY,
    sigma: 0.0,
    delta: 0.0,
    settled: false,
};

/// Relaxes arc `$a` out of a settled node with state `$sv` into the bucket
/// queue `$q` (`bucket(d) = round(d * inv) mod BUCKETS`), branch-free: the
/// node is always written after the bucket's last entry, and the bucket's
/// length grows only if it improves the head. Counts ties into `sigma` and
/// records the arc in `$tape` at `$t` if it lowers or ties the head; if
/// `$ties`, keeps the smallest gap between two candidate distances of a node
/// in `$gap` (a float minimum keeps the check off the general registers).
/// A bucket that is full wraps around onto its own entries; the search
/// notices when it reaches that bucket (see [`BucketPool`]). A macro rather
/// than a function: as a function (even `inline(always)`) the Dial loop ran
/// some 10 % slower.
macro_rules! relax {
    ($st:ident, $q:ident, $sv:ident, $a:ident, $gap:ident, $cap:ident, $ties:ident, $tape:ident, $t:ident) => {{
        let nd = $sv.dist + $a.len;
        let w = &mut $st[$a.node as usize];
        if $ties {
            let d = (nd - w.dist).abs();
            // Not `f64::min`, whose NaN handling costs instructions (no NaN here).
            $gap = if d < $gap { d } else { $gap };
        }
        let improved = nd < w.dist;
        let counts = improved | (nd == w.dist);
        // improved: sigma = sv; tie: sigma += sv; else unchanged. `improved`
        // is a coin toss, so no branch on it: the old count is kept by a
        // multiplication with 0 or 1, which the compiler cannot turn into a
        // branch as it did a select or mask (twice the mispredictions).
        let kept = w.sigma * f64::from(u8::from(!improved));
        w.sigma = kept + keep_if(counts, $sv.sigma);
        // Recorded for the accumulation if it may end on a shortest path.
        $tape[$t] = ($a.pair, $a.node);
        $t += usize::from(counts);
        // `min` rather than a select on `improved`, which LLVM made a branch.
        w.dist = nd.min(w.dist);
        let b = round_small(nd * $q.inv) & (BUCKETS - 1);
        let len = $q.lens[b] as usize;
        $q.entries[b][len & ($cap - 1)] = $a.node;
        $q.lens[b] = (len + usize::from(improved)) as u32;
        $q.occupied[b >> 6] |= u64::from(improved) << (b & 63);
    }};
}

/// Per-thread buffers, reused across sources.
#[derive(Debug)]
pub(super) struct Scratch {
    pub(super) st: Vec<NodeState>,
    /// Nodes in settling order (NetworkX's `S`); `order[0]` is the source.
    pub(super) order: Vec<u32>,
    /// `(pair id, head)` of every arc a fast search relaxed that lowered or
    /// tied its head's distance (no other can end on a shortest path), in
    /// the order their tails were settled, then the arcs into the dead-end
    /// tree nodes it added; the first `tape_len`. The relaxation appends
    /// branch-free (always writes, advances by 0 or 1), and the accumulation
    /// runs over it backwards in one flat loop, with no per-node loop whose
    /// exit (a node's 1-4 arcs) mispredicts.
    pub(super) tape: Vec<(u32, u32)>,
    pub(super) tape_len: usize,
    radix: RadixHeap,
    pub(super) pool: BucketPool,
    /// Order within the current bucket when there are light arcs.
    local: BinaryHeap<Reverse<(u64, u32)>>,
    /// Per member of a fold group: targets, subtree sum, unreached ancestors.
    pub(super) fold_tmp: Vec<(f64, f64, f64)>,
    /// Set by the fast searches when two candidate distances of a node came
    /// within `tie_tol` of each other (a tie or near-tie); `tie_tol < 0`
    /// turns the check off.
    pub(super) near_tie: bool,
    pub(super) tie_tol: f64,
    // Exact path only.
    seen: Vec<Seen>,
    first_pred: Vec<u32>,
    exact_heap: BinaryHeap<Reverse<(u64, u32, u32)>>,
}

impl Scratch {
    /// Buffers for `n` nodes and `arcs` node pairs.
    pub(super) fn new(n: usize, arcs: usize, strategy: Strategy) -> Self {
        let extra = if strategy == Strategy::Exact { n } else { 0 };
        // Room for every arc and every tree node.
        let tape = if strategy == Strategy::Exact {
            0
        } else {
            arcs + n + 1
        };
        Self {
            st: vec![UNREACHED; n],
            order: Vec::with_capacity(n),
            tape: vec![(0, 0); tape],
            tape_len: 0,
            radix: RadixHeap::new(),
            pool: BucketPool::new(matches!(strategy, Strategy::Buckets { .. })),
            local: BinaryHeap::new(),
            fold_tmp: Vec::new(),
            near_tie: false,
            tie_tol: -1.0,
            seen: vec![Seen::Unseen; extra],
            first_pred: vec![0; extra],
            exact_heap: BinaryHeap::with_capacity(extra),
        }
    }

    /// The searches for positive lengths; from a node outside the dead-end
    /// trees over the core, then the reached tree nodes appended to `order`.
    pub(super) fn search_fast(&mut self, g: &PairGraph, strategy: Strategy, s: u32) {
        let from_core = !g.in_tree[s as usize];
        let adj = g.adjacency(from_core);
        match strategy {
            Strategy::Buckets { inv, light } => self.search_buckets(adj, s, inv, light),
            _ => self.search_radix(adj, s),
        }
        if from_core {
            for t in &g.tree_nodes {
                let su = self.st[t.parent as usize];
                if su.dist.is_finite() {
                    // The same sum as a relaxation of u -> x, so that the
                    // accumulation finds u as x's predecessor.
                    let w = &mut self.st[t.node as usize];
                    w.dist = su.dist + t.len;
                    w.sigma = su.sigma;
                    self.order.push(t.node);
                    self.tape[self.tape_len] = (t.pair, t.node);
                    self.tape_len += 1;
                }
            }
        }
    }

    pub(super) fn reset(&mut self) {
        for &w in &self.order {
            self.st[w as usize] = UNREACHED;
        }
        if !self.seen.is_empty() {
            for &w in &self.order {
                self.seen[w as usize] = Seen::Unseen;
            }
        }
        self.order.clear();
    }

    /// Dijkstra with path counting for positive lengths (see [`PairGraph::fast`]):
    /// the pop order among equal distances cannot change the result.
    fn search_radix(&mut self, g: Adjacency<'_>, s: u32) {
        let Self {
            st,
            order,
            tape,
            tape_len,
            radix,
            near_tie,
            tie_tol,
            ..
        } = self;
        let tie_tol = *tie_tol;
        let mut t = 0;
        radix.clear();
        st[s as usize].dist = 0.0;
        st[s as usize].sigma = 1.0;
        radix.push(0.0f64.to_bits(), s);
        while let Some((key, v)) = radix.pop() {
            let sv = st[v as usize];
            if key != sv.dist.to_bits() {
                continue; // stale entry
            }
            order.push(v);
            for a in g.of(v) {
                let nd = sv.dist + a.len;
                let w = &mut st[a.node as usize];
                *near_tie |= (nd - w.dist).abs() <= tie_tol;
                if nd > w.dist {
                    continue;
                }
                if nd < w.dist {
                    w.dist = nd;
                    w.sigma = sv.sigma;
                    radix.push(nd.to_bits(), a.node);
                } else {
                    w.sigma += sv.sigma;
                }
                tape[t] = (a.pair, a.node);
                t += 1;
            }
        }
        *tape_len = t;
    }

    /// Same as [`search_radix`](Self::search_radix) with a bucket queue whose
    /// buckets are final when reached (or, with light arcs, ordered by a
    /// small heap); the relaxation is branch-free. A search that fills a
    /// bucket of the pool is undone and redone with more room.
    fn search_buckets(&mut self, g: Adjacency<'_>, s: u32, inv: f64, light: bool) {
        while !self.pool.exhausted {
            let done = match self.pool.cap {
                8 => self.search_with_room::<8>(g, s, inv, light),
                32 => self.search_with_room::<32>(g, s, inv, light),
                128 => self.search_with_room::<128>(g, s, inv, light),
                _ => self.search_with_room::<MAX_CAP>(g, s, inv, light),
            };
            if done {
                return;
            }
            // Undo the partial search; `delta` may hold a fold group's
            // starting values and stays.
            for w in &mut self.st {
                w.dist = f64::INFINITY;
                w.sigma = 0.0;
                w.settled = false;
            }
            self.order.clear();
            self.local.clear();
            self.pool.grow();
        }
        self.search_radix(g, s);
    }

    /// The bucket search with room for `CAP` entries per bucket, with the
    /// near-tie check only where a fold group needs it.
    fn search_with_room<const CAP: usize>(
        &mut self,
        g: Adjacency<'_>,
        s: u32,
        inv: f64,
        light: bool,
    ) -> bool {
        match (light, self.tie_tol >= 0.0) {
            (false, false) => self.search_dial_once::<CAP, false>(g, s, inv),
            (false, true) => self.search_dial_once::<CAP, true>(g, s, inv),
            (true, false) => self.search_light_once::<CAP, false>(g, s, inv),
            (true, true) => self.search_light_once::<CAP, true>(g, s, inv),
        }
    }

    /// Puts the source into bucket 0 of an empty queue.
    fn start_buckets(&mut self, s: u32) {
        self.st[s as usize].dist = 0.0;
        self.st[s as usize].sigma = 1.0;
        self.pool.entries[0] = s;
        self.pool.lens[0] = 1;
        self.pool.occupied[0] |= 1;
        self.order.clear();
        self.order.resize(self.st.len(), 0);
    }

    /// Dial's algorithm: no arc is shorter than a bucket, so no push lands
    /// in the bucket being processed, and its entries are read in place and
    /// in any order. `false` if a bucket ran out of room.
    fn search_dial_once<const CAP: usize, const TIES: bool>(
        &mut self,
        g: Adjacency<'_>,
        s: u32,
        inv: f64,
    ) -> bool {
        self.start_buckets(s);
        let Self {
            st,
            order,
            tape,
            tape_len,
            pool,
            near_tie,
            tie_tol,
            ..
        } = self;
        // Slices and locals rather than the vectors in `self`: the compiler
        // then keeps their pointers and lengths in registers instead of
        // reloading them after every store.
        let st: &mut [NodeState] = st;
        let order_buf: &mut [u32] = order;
        let tape: &mut [(u32, u32)] = tape;
        let mut t = 0;
        let q = Queue::<CAP>::new(pool, inv);
        let mut gap = f64::INFINITY;
        let mut settled = 0usize;
        let mut idx = 0usize;
        let mut overflow = false;
        while let Some(found) = next_bucket(q.occupied, idx) {
            idx = found;
            q.occupied[idx >> 6] &= !(1u64 << (idx & 63));
            let len = q.lens[idx] as usize;
            q.lens[idx] = 0;
            if len >= CAP {
                overflow = true;
                break;
            }
            for i in 0..len {
                let v = q.entries[idx][i];
                let sv = st[v as usize];
                if sv.settled {
                    continue; // stale entry
                }
                st[v as usize].settled = true;
                order_buf[settled] = v;
                settled += 1;
                for a in g.of(v) {
                    relax!(st, q, sv, a, gap, CAP, TIES, tape, t);
                }
            }
            idx = (idx + 1) & (BUCKETS - 1);
        }
        order.truncate(settled);
        *tape_len = t;
        if TIES {
            *near_tie |= gap <= *tie_tol;
        }
        !overflow
    }

    /// The bucket search with light arcs: the current bucket's entries, and
    /// those that light arcs push into it meanwhile, are taken in order
    /// through a small heap (a single entry directly). `false` if a bucket
    /// ran out of room.
    fn search_light_once<const CAP: usize, const TIES: bool>(
        &mut self,
        g: Adjacency<'_>,
        s: u32,
        inv: f64,
    ) -> bool {
        self.start_buckets(s);
        let Self {
            st,
            order,
            tape,
            tape_len,
            pool,
            local,
            near_tie,
            tie_tol,
            ..
        } = self;
        let mut t = 0;
        let q = Queue::<CAP>::new(pool, inv);
        let mut gap = f64::INFINITY;
        let mut settled = 0usize;
        let mut cur = 0usize;
        let mut overflow = false;
        // Entries of bucket `idx` into the heap, keyed by their nodes'
        // current distances; settled nodes' stale entries left out.
        let to_heap = |local: &mut BinaryHeap<_>, st: &[NodeState], bucket: &[u32]| {
            for &v in bucket {
                let sv = st[v as usize];
                if !sv.settled {
                    local.push(Reverse((sv.dist.to_bits(), v)));
                }
            }
        };
        'buckets: while let Some(idx) = next_bucket(q.occupied, cur & (BUCKETS - 1)) {
            cur += idx.wrapping_sub(cur & (BUCKETS - 1)) & (BUCKETS - 1);
            q.occupied[idx >> 6] &= !(1u64 << (idx & 63));
            let len = q.lens[idx] as usize;
            q.lens[idx] = 0;
            if len >= CAP {
                overflow = true;
                break;
            }
            let mut single = None;
            if len == 1 {
                single = Some(q.entries[idx][0]);
            } else {
                to_heap(local, st, &q.entries[idx][..len]);
            }
            loop {
                let v = if let Some(Reverse((key, v))) = local.pop() {
                    if key != st[v as usize].dist.to_bits() {
                        continue; // improved since it entered the heap
                    }
                    v
                } else if let Some(v) = single.take() {
                    v
                } else {
                    break;
                };
                let sv = st[v as usize];
                if sv.settled {
                    continue; // stale entry
                }
                st[v as usize].settled = true;
                order[settled] = v;
                settled += 1;
                for a in g.of(v) {
                    relax!(st, q, sv, a, gap, CAP, TIES, tape, t);
                }
                let pushed = q.lens[idx] as usize;
                if pushed > 0 {
                    q.lens[idx] = 0;
                    q.occupied[idx >> 6] &= !(1u64 << (idx & 63));
                    if pushed >= CAP {
                        overflow = true;
                        break 'buckets;
                    }
                    to_heap(local, st, &q.entries[idx][..pushed]);
                }
            }
            cur += 1;
        }
        order.truncate(settled);
        *tape_len = t;
        if TIES {
            *near_tie |= gap <= *tie_tol;
        }
        !overflow
    }

    /// Literal transcription of NetworkX's `_single_source_dijkstra_path_basic`
    /// (heap of `(dist, counter)`, `sigma[v] += sigma[pred]` on pop, ties to
    /// settled nodes counted), minus the predecessor lists, which
    /// [`accumulate_exact`](Self::accumulate_exact) re-derives.
    pub(super) fn search_exact(&mut self, g: &PairGraph, s: u32) {
        let Self {
            st,
            order,
            seen,
            first_pred,
            exact_heap: heap,
            ..
        } = self;
        heap.clear();
        let mut counter = 0u32;
        st[s as usize].sigma = 1.0;
        st[s as usize].dist = 0.0;
        seen[s as usize] = Seen::Tentative;
        first_pred[s as usize] = s;
        heap.push(Reverse((0.0f64.to_bits(), counter, s)));
        while let Some(Reverse((key, _, v))) = heap.pop() {
            let vi = v as usize;
            if seen[vi] == Seen::Settled {
                continue;
            }
            st[vi].sigma += st[first_pred[vi] as usize].sigma;
            seen[vi] = Seen::Settled;
            order.push(v);
            let dv = f64::from_bits(key);
            for a in g.fwd_arcs(v) {
                let w = a.node as usize;
                let nd = dv + a.len;
                let sw = seen[w];
                if sw != Seen::Settled && (sw == Seen::Unseen || nd < st[w].dist) {
                    st[w].dist = nd;
                    seen[w] = Seen::Tentative;
                    counter += 1;
                    heap.push(Reverse((nd.to_bits(), counter, a.node)));
                    st[w].sigma = 0.0;
                    first_pred[w] = v;
                } else if nd == st[w].dist {
                    st[w].sigma += st[vi].sigma;
                }
            }
        }
    }
}
