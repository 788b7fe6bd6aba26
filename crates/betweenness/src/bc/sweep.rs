//! Brandes from each fold group over a contraction hierarchy, in flat sweeps.
//!
//! When a source's shortest paths are unique, with every other candidate
//! distance more than `tie_tol` away, they form a tree, all path counts are
//! 1, and the dependencies are subtree sums: integers, which the classic
//! search and NetworkX compute exactly too. Then no priority queue is needed
//! over the whole graph. With a [`Hierarchy`] (PHAST, Delling et al. 2011):
//!
//! 1. a small Dijkstra from the source over the arcs that go up in rank;
//! 2. one pass over the arcs that go down, sorted by head in descending
//!    rank: `d[head] = min(d[head], d[tail] + len)`, noting how close a
//!    candidate came to the head's distance so far. Every node's distance is
//!    now exact up to rounding, and a node whose two best candidates lie
//!    within `tie_tol` marks a (near-)tie;
//! 3. if there is none, the same arcs backwards add each node's subtree sum
//!    to the tree arc into it (the one whose candidate gave its distance),
//!    then the up-search's tree arcs in reverse settling order.
//!
//! Both passes are single flat loops with no data-dependent branch, over
//! arrays in sweep order. The sums land on hierarchy arcs, summed over a
//! chunk of sources; a shortcut's sum is passed to its two parts at the end.
//! Because the hierarchy keeps every path within `tie_tol` of shortest (see
//! [`crate::hierarchy`]), a tie anywhere in the source's shortest paths
//! shows up as two close candidates at some node, and that source gets the
//! classic search instead ([`Scratch::run_group`]), as do all remaining
//! sources of a chunk where ties turn out to be common.
//!
//! On a street network with real (surveyed) lengths ties are rare (none on
//! the Milan boxes), and the sweeps, hierarchy included, take a quarter to a
//! third of the classic search's time.
//!
//! A single zero-length two-way street `u <-> v` (otherwise positive
//! lengths; [`PairGraph::zero_pair`]) would send every source to the
//! NetworkX-order search, since its ends always tie over it. Instead its
//! ends get the two top ranks, so that every path to them is an up-path and
//! all their other arcs go down: the up-search sees any tie between their
//! other routes, and after the down arcs' backward pass the flows below
//! each end are at hand, from which [`zero_pair_flows`] gives NetworkX's
//! values at the street (which depend on the end settled first). Fold
//! groups are not used then (one source per lane), and a source with a tie
//! gets the NetworkX-order search.

use std::sync::atomic::{AtomicUsize, Ordering};

use super::accumulate::add_chains;
use super::keep_if;
use super::pair_graph::PairGraph;
use super::parallel::{RawSums, group_at, raw_sums, raw_sums_folded, sum_over_chunks};
use super::search::{Scratch, Strategy};
use crate::fold::Folding;
use crate::heap::RadixHeap;
use crate::hierarchy::Hierarchy;
use shyway_cancel::{Cancel, Cancelled};

/// An arc going down in rank, by sweep positions (16 bytes: the passes
/// stream these).
#[derive(Debug, Clone, Copy)]
struct DownArc {
    tail: u32,
    head: u32,
    len: f64,
}

/// An arc going up in rank out of a node (CSR by tail position).
#[derive(Debug, Clone, Copy)]
struct UpArc {
    head: u32,
    id: u32,
    len: f64,
}

/// The hierarchy laid out for the sweeps. Position `p` is the node of rank
/// `n - 1 - p`, so the downward pass runs over ascending positions.
#[derive(Debug)]
pub(super) struct Sweep {
    /// Internal node id to position, and back.
    pos: Vec<u32>,
    node_at: Vec<u32>,
    up_off: Vec<u32>,
    up: Vec<UpArc>,
    /// Sorted by head position, then tail position; `down_id`: their
    /// hierarchy arc ids.
    down: Vec<DownArc>,
    down_id: Vec<u32>,
    /// Parts of shortcut `originals + i`.
    parts: Vec<(u32, u32)>,
    /// Hierarchy arcs `0..originals` are the forward arcs of the pair graph.
    originals: usize,
    tol: f64,
    /// With a zero-length two-way street (see [`ZeroPair`]): its ends hold
    /// positions 0 and 1, and these are the hierarchy ids of its arcs
    /// `0 -> 1` (`down[0]`) and `1 -> 0` (an up arc).
    zero: Option<(u32, u32)>,
}

impl Sweep {
    pub(super) fn new(g: &PairGraph, zero: Option<(u32, u32)>) -> Self {
        let n = g.n;
        let input =
            (0..n as u32).flat_map(|u| g.fwd_arcs(u).iter().map(move |a| (u, a.node, a.len)));
        // The zero-length street's ends get the two top ranks.
        let last = zero.map_or(Vec::new(), |(u, v)| vec![v, u]);
        let h = Hierarchy::build_with_last(n, input, g.tie_tol, &last);
        let pos: Vec<u32> = h.rank.iter().map(|&r| (n - 1) as u32 - r).collect();
        let mut node_at = vec![0u32; n];
        for (v, &p) in pos.iter().enumerate() {
            node_at[p as usize] = v as u32;
        }
        let mut down: Vec<(DownArc, u32)> = Vec::new();
        let mut up_off = vec![0u32; n + 1];
        for &id in &h.kept {
            let a = h.arcs[id as usize];
            let (tail, head) = (pos[a.tail as usize], pos[a.head as usize]);
            if tail < head {
                down.push((
                    DownArc {
                        tail,
                        head,
                        len: a.len,
                    },
                    id,
                ));
            } else {
                up_off[tail as usize + 1] += 1;
            }
        }
        down.sort_unstable_by_key(|(a, id)| (a.head, a.tail, *id));
        let (down, down_id): (Vec<DownArc>, Vec<u32>) = down.into_iter().unzip();
        for p in 0..n {
            up_off[p + 1] += up_off[p];
        }
        let mut fill = up_off[..n].to_vec();
        let mut up = vec![
            UpArc {
                head: 0,
                id: 0,
                len: 0.0
            };
            up_off[n] as usize
        ];
        for &id in &h.kept {
            let a = h.arcs[id as usize];
            let (tail, head) = (pos[a.tail as usize], pos[a.head as usize]);
            if tail > head {
                let at = &mut fill[tail as usize];
                up[*at as usize] = UpArc {
                    head,
                    id,
                    len: a.len,
                };
                *at += 1;
            }
        }
        let originals = g.fwd.len();
        let parts = h.arcs[originals..]
            .iter()
            .map(|a| a.parts.expect("arcs after the input arcs are shortcuts"))
            .collect();
        let zero = zero.map(|_| {
            let down_zero = down_id[0];
            assert!(down[0].tail == 0 && down[0].head == 1 && down[0].len == 0.0);
            let from_1 = &up[up_off[1] as usize..up_off[2] as usize];
            let up_zero = from_1
                .iter()
                .find(|a| a.head == 0 && a.len == 0.0)
                .expect("the zero-length arc 1 -> 0 goes up")
                .id;
            (down_zero, up_zero)
        });
        Self {
            pos,
            node_at,
            up_off,
            up,
            down,
            down_id,
            parts,
            originals,
            tol: g.tie_tol,
            zero,
        }
    }

    fn arcs(&self) -> usize {
        self.originals + self.parts.len()
    }
}

/// Sources swept together, one per lane: the passes over the arcs are the
/// same for all of them, so their loop and arc loads are shared and the
/// per-lane arithmetic runs in vector registers.
pub(super) const LANES: usize = 8;

/// Per node, per lane: distance, subtree sum.
#[derive(Debug, Clone, Copy)]
struct Slot {
    d: [f64; LANES],
    flow: [f64; LANES],
}

const EMPTY: Slot = Slot {
    d: [f64::INFINITY; LANES],
    flow: [0.0; LANES],
};

/// `min` as a single instruction (`f64::min` also orders NaN, which costs a
/// compare and a blend): `b` if either is NaN.
#[inline(always)]
fn lo(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

/// NetworkX's dependencies at a zero-length two-way street between positions
/// 0 and 1, on one lane, after the down arcs' backward pass.
///
/// NetworkX settles the end reached first, `f`, then the other, `s`, at the
/// same distance over the zero arc, and then counts the arc `s -> f` as a
/// second shortest path into the settled `f` (`sigma[f]` doubles, `P[f]`
/// gains `s`). With tree-shaped paths otherwise and `F_f`, `F_s` the target
/// weights below each end (its own included, `s` not below `f`), its
/// accumulation gives `f -> s` the value `2 F_s`, both `s -> f` and `f`'s
/// tree arc `F_f / 2 + F_s` (which flows on to the source), `s` the node
/// value `F_s - 1` although `2 F_s` flows into it, and the source (when it
/// is `f`) no node value. All of it is exact (halves of integers).
/// `via_up_zero`: `f`'s tree arc is the zero arc `1 -> 0`.
fn zero_pair_flows(
    slot: &mut [Slot],
    reach: &mut [f64],
    arc_acc: &mut [f64],
    l: usize,
    root: u32,
    via_up_zero: bool,
    (down_zero, up_zero): (u32, u32),
) {
    // The top end 0 is reached over up arcs only, so its tree arc is its
    // up-search parent; the root has none.
    let first: u32 = if root <= 1 {
        root
    } else {
        u32::from(via_up_zero)
    };
    let second = 1 - first;
    let (f1, f2) = (slot[first as usize].flow[l], slot[second as usize].flow[l]);
    let (to_second, to_first) = if first == 0 {
        (down_zero, up_zero)
    } else {
        (up_zero, down_zero)
    };
    let back = f1 * 0.5 + f2;
    arc_acc[to_second as usize] += 2.0 * f2;
    arc_acc[to_first as usize] += back;
    slot[first as usize].flow[l] = back;
    // `second` passes nothing on (over the up arc 0 <- 1 it would add 0).
    slot[second as usize].flow[l] = 0.0;
    reach[second as usize] += f2;
    if first == root {
        reach[first as usize] += back;
    }
}

/// One lane's up-search.
#[derive(Debug)]
struct UpSearch {
    /// Distances and tree arcs `(tail position, arc id)`.
    dist: Vec<f64>,
    par: Vec<(u32, u32)>,
    touched: Vec<u32>,
    settled: Vec<u32>,
}

impl UpSearch {
    /// Dijkstra over the up arcs from position `r`; whether two candidate
    /// distances of a node came within `tol`.
    fn run(&mut self, sw: &Sweep, r: u32, heap: &mut RadixHeap) -> bool {
        let mut near = false;
        heap.clear();
        self.dist[r as usize] = 0.0;
        self.touched.push(r);
        heap.push(0.0f64.to_bits(), r);
        while let Some((key, p)) = heap.pop() {
            let d = self.dist[p as usize];
            if key != d.to_bits() {
                continue; // stale
            }
            self.settled.push(p);
            let arcs = &sw.up[sw.up_off[p as usize] as usize..sw.up_off[p as usize + 1] as usize];
            for a in arcs {
                let nd = d + a.len;
                let w = a.head as usize;
                let old = self.dist[w];
                near |= (nd - old).abs() <= sw.tol;
                if nd < old {
                    if old == f64::INFINITY {
                        self.touched.push(a.head);
                    }
                    self.dist[w] = nd;
                    self.par[w] = (p, a.id);
                    heap.push(nd.to_bits(), a.head);
                }
            }
        }
        near
    }

    fn clear(&mut self) {
        for &p in &self.touched {
            self.dist[p as usize] = f64::INFINITY;
        }
        self.touched.clear();
        self.settled.clear();
    }
}

/// Per-thread buffers of the sweeps, reused across sources.
#[derive(Debug)]
pub(super) struct SweepScratch {
    slot: Vec<Slot>,
    up: Vec<UpSearch>,
    heap: RadixHeap,
    /// Sums per hierarchy arc over the chunk's swept sources; the down arcs'
    /// first by position in [`Sweep::down`] (the backward pass then writes
    /// them in order, not scattered).
    arc_acc: Vec<f64>,
    down_acc: Vec<f64>,
    /// Per position: summed target weight of the swept sources that reach
    /// it (it is an inner node of all their paths to it but its own).
    reach: Vec<f64>,
}

impl SweepScratch {
    fn new(sw: &Sweep) -> Self {
        let n = sw.pos.len();
        Self {
            slot: vec![EMPTY; n],
            up: (0..LANES)
                .map(|_| UpSearch {
                    dist: vec![f64::INFINITY; n],
                    par: vec![(0, 0); n],
                    touched: Vec::new(),
                    settled: Vec::new(),
                })
                .collect(),
            heap: RadixHeap::new(),
            arc_acc: vec![0.0; sw.arcs()],
            down_acc: vec![0.0; sw.down.len()],
            reach: vec![0.0; n],
        }
    }

    /// Brandes from every member of the fold groups `groups` (at most
    /// [`LANES`]) by one sweep from each root, as [`Scratch::run_group`]
    /// does by one search per group. Returns per lane whether its group is
    /// done; a group whose root's shortest paths have a (near-)tie is not
    /// (nothing of it was added).
    fn run_groups(
        &mut self,
        sw: &Sweep,
        fold: &Folding,
        groups: &[usize],
        fold_tmp: &mut Vec<(f64, f64, f64)>,
        pair_acc: &mut [f64],
        node_acc: &mut [f64],
    ) -> [bool; LANES] {
        debug_assert!(groups.len() <= LANES);
        let mut root = [u32::MAX; LANES];
        let mut weight = [0.0; LANES];
        let mut near = [false; LANES];
        for s in &mut self.slot {
            // Field by field: a `fill(EMPTY)` copied the 192 bytes with a call per node.
            s.d = [f64::INFINITY; LANES];
            s.flow = [0.0; LANES];
        }
        for (l, &gi) in groups.iter().enumerate() {
            let (_, members) = fold.group(gi);
            root[l] = sw.pos[members[0] as usize];
            weight[l] = members.len() as f64;
            let up = &mut self.up[l];
            near[l] = up.run(sw, root[l], &mut self.heap);
            for &p in &up.touched {
                self.slot[p as usize].d[l] = up.dist[p as usize];
            }
        }
        let slot: &mut [Slot] = &mut self.slot;
        // Smallest gap between a candidate and its head's distance so far:
        // if the best and another candidate of a node lie within `tol`,
        // whichever comes second meets a distance between the two.
        let mut gap = [f64::INFINITY; LANES];
        // The zero-length arc `0 -> 1` first (it is `down[0]`) and without a
        // gap: the two ends always tie over it; a tie of their other
        // routes shows up in the up-search, where both ends are reached.
        let skip = usize::from(sw.zero.is_some());
        if skip == 1 {
            let (top, next) = slot.split_at_mut(1);
            next[0].d = std::array::from_fn(|l| lo(next[0].d[l], top[0].d[l] + 0.0));
        }
        for a in &sw.down[skip..] {
            // Down arcs run from lower to higher positions.
            let (before, from_head) = slot.split_at_mut(a.head as usize);
            let tail = &before[a.tail as usize];
            let h = &mut from_head[0];
            let c: [f64; LANES] = std::array::from_fn(|l| tail.d[l] + a.len);
            // NaN (both infinite: unreached) keeps the gap.
            gap = std::array::from_fn(|l| lo((c[l] - h.d[l]).abs(), gap[l]));
            h.d = std::array::from_fn(|l| lo(h.d[l], c[l]));
        }
        for l in 0..LANES {
            near[l] |= gap[l] <= sw.tol;
        }
        let mut reached = [0usize; LANES];
        for (s, reach) in slot.iter_mut().zip(self.reach.iter_mut()) {
            let mut sum = 0.0;
            for l in 0..LANES {
                let hit = s.d[l] < f64::INFINITY;
                s.flow[l] = keep_if(hit, weight[l]);
                sum += s.flow[l];
                reached[l] += usize::from(hit);
            }
            *reach += sum;
        }
        let lanes = groups.len();
        let done: [bool; LANES] = std::array::from_fn(|l| l < lanes && !near[l]);
        if done[..lanes].contains(&false) {
            // Take the tied lanes out again, exactly (small integers).
            for (s, reach) in slot.iter_mut().zip(self.reach.iter_mut()) {
                for (flow, _) in s.flow[..lanes].iter_mut().zip(done).filter(|(_, ok)| !ok) {
                    *reach -= *flow;
                    *flow = 0.0;
                }
            }
        }
        for (l, &gi) in groups.iter().enumerate() {
            if !done[l] {
                continue;
            }
            self.reach[root[l] as usize] -= weight[l];
            // Target weights as in `Scratch::run_group`: members below a node
            // in the fold tree reach it over their chains, not over the root.
            let (base, members) = fold.group(gi);
            for (k, &x) in members.iter().enumerate().skip(1) {
                let s = &mut slot[sw.pos[x as usize] as usize];
                if s.d[l] < f64::INFINITY {
                    s.flow[l] -= f64::from(fold.sub[base + k]);
                }
            }
        }
        for (a, acc) in sw.down[skip..]
            .iter()
            .zip(self.down_acc[skip..].iter_mut())
            .rev()
        {
            let (before, from_head) = slot.split_at_mut(a.head as usize);
            let tail = &mut before[a.tail as usize];
            let head = &from_head[0];
            // Exactly the candidate that gave the head its distance (no
            // other came within `tol`); unreached heads carry 0.
            let f: [f64; LANES] =
                std::array::from_fn(|l| keep_if(tail.d[l] + a.len == head.d[l], head.flow[l]));
            tail.flow = std::array::from_fn(|l| tail.flow[l] + f[l]);
            // Pairwise: independent adds (the sum is exact either way, integers).
            let sum = ((f[0] + f[1]) + (f[2] + f[3])) + ((f[4] + f[5]) + (f[6] + f[7]));
            *acc += sum;
        }
        let arc_acc: &mut [f64] = &mut self.arc_acc;
        if let Some((down_zero, up_zero)) = sw.zero {
            for l in 0..lanes {
                if !done[l] || slot[0].d[l] == f64::INFINITY {
                    continue;
                }
                zero_pair_flows(
                    slot,
                    &mut self.reach,
                    arc_acc,
                    l,
                    root[l],
                    self.up[l].par[0].1 == up_zero,
                    (down_zero, up_zero),
                );
            }
        }
        for (l, &gi) in groups.iter().enumerate() {
            let up = &mut self.up[l];
            if done[l] {
                for &p in up.settled.iter().rev() {
                    let f = slot[p as usize].flow[l];
                    if p != root[l] && slot[p as usize].d[l] == up.dist[p as usize] {
                        let (tail, id) = up.par[p as usize];
                        slot[tail as usize].flow[l] += f;
                        arc_acc[id as usize] += f;
                    }
                }
                if fold.range(gi).len() > 1 {
                    let reached_at =
                        |x: u32| slot[sw.pos[x as usize] as usize].d[l] < f64::INFINITY;
                    add_chains(
                        fold, gi, fold_tmp, reached_at, reached[l], pair_acc, node_acc,
                    );
                }
            }
            up.clear();
        }
        done
    }

    /// Passes the chunk's arc sums down to the pair graph's arcs (a shortcut
    /// to its parts, created before it) and into the pair and node sums.
    fn flush(&mut self, sw: &Sweep, g: &PairGraph, pair_acc: &mut [f64], node_acc: &mut [f64]) {
        let acc = &mut self.arc_acc;
        for (f, &id) in self.down_acc.iter_mut().zip(&sw.down_id) {
            acc[id as usize] += std::mem::take(f);
        }
        for i in (0..sw.parts.len()).rev() {
            let f = std::mem::take(&mut acc[sw.originals + i]);
            let (a, b) = sw.parts[i];
            acc[a as usize] += f;
            acc[b as usize] += f;
        }
        for (f, arc) in acc.iter_mut().zip(&g.fwd) {
            // A node's dependency is its in-flow less its own target weight.
            pair_acc[arc.pair as usize] += *f;
            node_acc[arc.node as usize] += *f;
            *f = 0.0;
        }
        for (p, reach) in self.reach.iter_mut().enumerate() {
            node_acc[sw.node_at[p] as usize] -= std::mem::take(reach);
        }
    }
}

/// A chunk gives up on the sweeps once this many of its sources had ties and
/// they are more than half of those tried (a tied source costs a lane of a
/// sweep and then its classic search).
const GIVE_UP_AFTER: usize = 8;

/// Sources probed by the classic search before the hierarchy is built; if
/// half of them meet a (near-)tie, ties are the rule (lengths on a coarse
/// raster, unit grids) and the sweeps are not tried.
const PROBES: usize = 8;

/// What the sweeps did in one betweenness computation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct SweepStats {
    /// Fold groups (searches) in all.
    pub groups: usize,
    /// Groups done by a sweep.
    pub swept: usize,
    /// Groups tried in a sweep that had a (near-)tie and got the classic search.
    pub tied: usize,
    /// Whether the probes found ties common and the sweeps were not tried.
    pub skipped: bool,
}

/// Whether at least half of [`PROBES`] sources spread over the graph meet
/// a (near-)tie in the classic search.
fn ties_common(g: &PairGraph, strategy: Strategy) -> bool {
    let mut scratch = Scratch::new(g.n, g.fwd.len(), strategy);
    scratch.tie_tol = g.tie_tol;
    let mut tied = 0;
    for i in 0..PROBES {
        scratch.near_tie = false;
        scratch.search_fast(g, strategy, (i * g.n / PROBES) as u32);
        scratch.reset();
        tied += usize::from(scratch.near_tie);
    }
    2 * tied >= PROBES
}

/// [`raw_sums_folded`] with the sweeps where they apply: the same
/// sums (exactly, for every source without ties: integers). With `groups`,
/// only the sources of those fold groups.
pub(super) fn raw_sums_swept(
    g: &PairGraph,
    fold: &Folding,
    groups: Option<&[u32]>,
    strategy: Strategy,
    cancel: &Cancel,
) -> Result<(RawSums, SweepStats), Cancelled> {
    let items = groups.map_or(fold.groups(), <[u32]>::len);
    let mut stats = SweepStats {
        groups: items,
        ..SweepStats::default()
    };
    // With the NetworkX-order search (zero lengths), only a single
    // zero-length two-way street and one-node groups are swept; ties then go
    // to that search, source by source.
    let zero = if strategy == Strategy::Exact {
        match g.zero_pair() {
            Some(z) if g.n >= 2 && (0..fold.groups()).all(|gi| fold.range(gi).len() == 1) => {
                Some(z)
            }
            _ => {
                stats.skipped = true;
                let mut external = vec![0u32; g.n];
                for (x, &i) in g.to_int.iter().enumerate() {
                    external[i as usize] = x as u32;
                }
                let sources: Vec<u32> = (0..items)
                    .flat_map(|i| fold.group(group_at(groups, i)).1.to_vec())
                    .map(|i| external[i as usize])
                    .collect();
                return Ok((raw_sums(g, &sources, strategy, cancel)?, stats));
            }
        }
    } else {
        None
    };
    if zero.is_none() && (g.n < 2 || ties_common(g, strategy)) {
        stats.skipped = true;
        return Ok((raw_sums_folded(g, fold, groups, strategy, cancel)?, stats));
    }
    let sw = Sweep::new(g, zero);
    // A source with a tie: its group's search, or NetworkX's per member.
    let classic = |scratch: &mut Scratch, gi: usize, pair_acc: &mut [f64], node_acc: &mut [f64]| {
        if zero.is_some() {
            for &x in fold.group(gi).1 {
                scratch.run(g, strategy, x, pair_acc, node_acc);
            }
        } else {
            scratch.run_group(g, strategy, fold, gi, pair_acc, node_acc);
        }
    };
    let swept = AtomicUsize::new(0);
    let tied = AtomicUsize::new(0);
    let sums = sum_over_chunks(
        g,
        items,
        cancel,
        || {
            (
                Scratch::new(g.n, g.fwd.len(), strategy),
                SweepScratch::new(&sw),
            )
        },
        |(scratch, sweeps), range, pair_acc, node_acc| {
            let (mut tried, mut ties) = (0, 0);
            let mut next = range.start;
            while next < range.end {
                if cancel.is_cancelled() {
                    return;
                }
                if ties >= GIVE_UP_AFTER && ties * 2 > tried {
                    let gi = group_at(groups, next);
                    classic(scratch, gi, pair_acc, node_acc);
                    next += 1;
                    continue;
                }
                let batch: Vec<usize> = (next..range.end.min(next + LANES))
                    .map(|i| group_at(groups, i))
                    .collect();
                next += batch.len();
                tried += batch.len();
                let fold_tmp = &mut scratch.fold_tmp;
                let done = sweeps.run_groups(&sw, fold, &batch, fold_tmp, pair_acc, node_acc);
                for (&gi, _) in batch.iter().zip(done).filter(|(_, ok)| !ok) {
                    ties += 1;
                    classic(scratch, gi, pair_acc, node_acc);
                }
                swept.fetch_add(batch.len(), Ordering::Relaxed);
            }
            tied.fetch_add(ties, Ordering::Relaxed);
            sweeps.flush(&sw, g, pair_acc, node_acc);
        },
    );
    stats.tied = tied.into_inner();
    stats.swept = swept.into_inner() - stats.tied;
    Ok((sums?, stats))
}

#[cfg(test)]
mod tests {
    use super::super::test_common as common;
    use crate::Csr;
    use crate::bc::driver::{Force, betweenness_and_stats};
    use crate::testgraph::{GridParams, street_grid};

    fn close(a: &[f64], b: &[f64]) {
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(1e-300),
                "{i}: {x} vs {y}"
            );
        }
    }

    /// Every source of `g` is swept, and the values are the classic
    /// search's to the bit (tie-free sources give integer sums).
    fn assert_all_swept_exactly(g: &Csr) {
        let (swept, stats) = betweenness_and_stats(g, Force::Auto);
        let stats = stats.unwrap();
        assert!(!stats.skipped && stats.tied == 0, "{stats:?}");
        assert_eq!(stats.swept, stats.groups);
        assert_eq!(swept, betweenness_and_stats(g, Force::Classic).0);
    }

    #[test]
    fn sweeps_give_the_classic_values_exactly() {
        for seed in 0..4 {
            let tg = street_grid(&GridParams::sized(25, 25), seed);
            assert_all_swept_exactly(&Csr::from_edges(tg.n, &tg.edges).unwrap());
        }
    }

    #[test]
    fn sources_with_ties_get_the_classic_search() {
        // A jittered grid with a diamond of two exactly equal detours
        // (10 + 20 m and 20 + 10 m) hung between two of its nodes.
        let mut tg = street_grid(&GridParams::sized(12, 12), 5);
        let (a, b) = (0u32, 1u32);
        let (x, y) = (tg.n as u32, tg.n as u32 + 1);
        tg.n += 2;
        for (u, v, len) in [(a, x, 10.0), (x, b, 20.0), (a, y, 20.0), (y, b, 10.0)] {
            tg.edges.push((u, v, len));
            tg.edges.push((v, u, len));
        }
        let g = Csr::from_edges(tg.n, &tg.edges).unwrap();
        let (swept, stats) = betweenness_and_stats(&g, Force::Auto);
        let stats = stats.unwrap();
        assert!(
            !stats.skipped && stats.tied > 0 && stats.swept > 0,
            "{stats:?}"
        );
        assert_eq!(stats.swept + stats.tied, stats.groups);
        let exact = betweenness_and_stats(&g, Force::Exact).0;
        close(&swept.edges, &exact.edges);
        close(&swept.nodes, &exact.nodes);
    }

    #[test]
    fn every_source_of_a_real_milan_box_is_swept() {
        // The 1.2 km box of central Milan of the reference cross-checks
        // (OSMnx lengths): no ties, so a change that made the tie check
        // over-eager (and everything slow again) fails here.
        let path = common::repo_root().join("tests/reference/bc/milan_duomo_1200m.json");
        let (n, edges) = common::read_graph(&path);
        assert_all_swept_exactly(&Csr::from_edges(n, &edges).unwrap());
    }

    /// Diagnosis on graph JSON files named in `$BC_GRAPHS` (comma-separated):
    /// strategy, sweep stats and time per box. `cargo test --release -- --ignored graph_file_stats --nocapture`.
    #[test]
    #[ignore = "needs $BC_GRAPHS"]
    fn graph_file_stats() {
        use crate::bc::pair_graph::PairGraph;
        let Ok(files) = std::env::var("BC_GRAPHS") else {
            return;
        };
        for f in files.split(',') {
            let (n, edges) = common::read_graph(std::path::Path::new(f));
            let g = Csr::from_edges(n, &edges).unwrap();
            let pg = PairGraph::new(&g);
            let zero = pg.fwd.iter().filter(|a| a.len == 0.0).count();
            println!(
                "{f}: n {n} m {} arcs {} fast {} min_len {} zero arcs {zero} (pair {:?}) strategy {:?} folds {}",
                edges.len(),
                pg.fwd.len(),
                pg.fast,
                pg.min_len,
                pg.zero_pair(),
                pg.strategy(),
                pg.folding().groups()
            );
            for force in [Force::Auto, Force::Classic] {
                let mut best = f64::INFINITY;
                let mut stats = None;
                for _ in 0..3 {
                    let t = std::time::Instant::now();
                    stats = betweenness_and_stats(&g, force).1;
                    best = best.min(t.elapsed().as_secs_f64());
                }
                println!("  {force:?}: best {:.1} ms, {stats:?}", best * 1e3);
            }
        }
    }

    /// A street grid where node `y` is mapped twice: a new node `x` at the
    /// same point, joined to `y` by a zero-length two-way street, takes over
    /// every other of `y`'s arcs (as two OSM nodes at one spot do).
    fn grid_with_a_doubled_node(side: usize, seed: u64, y: u32) -> Csr {
        let mut tg = street_grid(&GridParams::sized(side, side), seed);
        let x = tg.n as u32;
        tg.n += 1;
        let mut k = 0;
        for e in &mut tg.edges {
            if e.0 == y || e.1 == y {
                let other = if e.0 == y { e.1 } else { e.0 };
                if other % 2 == 0 || k % 3 == 1 {
                    if e.0 == y {
                        e.0 = x;
                    } else {
                        e.1 = x;
                    }
                }
                k += 1;
            }
        }
        tg.edges.extend([(x, y, 0.0), (y, x, 0.0)]);
        Csr::from_edges(tg.n, &tg.edges).unwrap()
    }

    #[test]
    fn a_zero_length_street_is_swept_with_networkx_values() {
        // Its two ends tie over it from every source, and NetworkX counts the
        // zero arc back into the end settled first as a second path: the
        // sweeps reproduce the NetworkX-order search's values to the bit.
        for (seed, y) in [(1, 0), (2, 77), (3, 200), (4, 399)] {
            let g = grid_with_a_doubled_node(20, seed, y);
            let pg = crate::bc::pair_graph::PairGraph::new(&g);
            assert!(pg.zero_pair().is_some());
            let (swept, stats) = betweenness_and_stats(&g, Force::Auto);
            let stats = stats.unwrap();
            assert!(!stats.skipped && stats.swept > stats.tied, "{stats:?}");
            assert_eq!(stats.groups, g.node_count());
            assert_eq!(
                swept,
                betweenness_and_stats(&g, Force::Exact).0,
                "seed {seed}"
            );
        }
        // A second zero-length street: no sweeps, the NetworkX-order search.
        let mut tg = street_grid(&GridParams::sized(10, 10), 1);
        tg.edges
            .extend([(0, 11, 0.0), (11, 0, 0.0), (5, 16, 0.0), (16, 5, 0.0)]);
        let g = Csr::from_edges(tg.n, &tg.edges).unwrap();
        assert!(
            crate::bc::pair_graph::PairGraph::new(&g)
                .zero_pair()
                .is_none()
        );
        let (ours, stats) = betweenness_and_stats(&g, Force::Auto);
        assert!(stats.is_none());
        assert_eq!(ours, betweenness_and_stats(&g, Force::Exact).0);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(300))]

        /// Random multigraphs with one zero-length two-way street: the
        /// sweeps (ties to the NetworkX-order search) give its values.
        #[test]
        fn zero_length_street_sweeps_agree_with_networkx_order(
            n in 2usize..16,
            ends in (0usize..16, 0usize..16),
            raw in proptest::collection::vec((0usize..16, 0usize..16, 1u32..400, 0u8..3), 0..60),
        ) {
            // Two distinct ends.
            let u = ends.0 % n;
            let (u, v) = (u as u32, ((u + 1 + ends.1 % (n - 1)) % n) as u32);
            let mut edges: Vec<(u32, u32, f64)> = raw
                .iter()
                .map(|&(a, b, l, kind)| {
                    let len = match kind {
                        0 => f64::from(l / 20) * 0.5 + 0.5,
                        1 => f64::from(l / 40 + 1) * 0.1,
                        _ => f64::from(l) * 0.731,
                    };
                    ((a % n) as u32, (b % n) as u32, len)
                })
                .collect();
            edges.extend([(u, v, 0.0), (v, u, 0.0)]);
            let g = Csr::from_edges(n, &edges).unwrap();
            let (ours, _) = betweenness_and_stats(&g, Force::Auto);
            let exact = betweenness_and_stats(&g, Force::Exact).0;
            for (x, y) in ours.edges.iter().zip(&exact.edges).chain(ours.nodes.iter().zip(&exact.nodes)) {
                proptest::prop_assert!((x - y).abs() <= 1e-12 + 1e-9 * y.abs(), "{} vs {}", x, y);
            }
        }
    }

    #[test]
    fn common_ties_skip_the_sweeps() {
        let params = GridParams {
            quantum_m: Some(50.0),
            jitter_m: 0.0,
            ..GridParams::sized(12, 12)
        };
        let tg = street_grid(&params, 1);
        let g = Csr::from_edges(tg.n, &tg.edges).unwrap();
        let (ours, stats) = betweenness_and_stats(&g, Force::Auto);
        assert!(stats.unwrap().skipped);
        let exact = betweenness_and_stats(&g, Force::Exact).0;
        close(&ours.edges, &exact.edges);
        close(&ours.nodes, &exact.nodes);
    }
}
