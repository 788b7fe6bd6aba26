//! Point-to-point shortest paths: Dijkstra and A*.
//!
//! Both return `Some((cost, edge_ids))` for a cheapest path from `source` to
//! `target` (the edge ids in travel order, empty when `source == target`) or
//! `None` when the target is unreachable. Among parallel edges the cheaper
//! one is used (the lower edge id on equal cost).
//!
//! The weight function maps an edge id to its cost (for instance its length
//! in metres, `|e| g.length(e)`, or a travel time in seconds). A cost that is
//! negative, NaN or `+inf` makes the edge unusable.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::csr::Csr;

const NO_EDGE: u32 = u32::MAX;

/// Maps an `f64` to a `u64` with the same total order (IEEE `totalOrder`).
#[inline]
fn ordered_bits(x: f64) -> u64 {
    let b = x.to_bits();
    if b >> 63 == 1 { !b } else { b | (1 << 63) }
}

#[inline]
fn usable(w: f64) -> bool {
    (0.0..f64::INFINITY).contains(&w)
}

fn check_nodes(g: &Csr, source: u32, target: u32) {
    let n = g.node_count();
    assert!(
        (source as usize) < n && (target as usize) < n,
        "source {source} / target {target} out of range (n = {n})"
    );
}

fn unwind(g: &Csr, pred_edge: &[u32], source: u32, target: u32) -> Vec<u32> {
    let mut path = Vec::new();
    let mut v = target;
    while v != source {
        let e = pred_edge[v as usize];
        path.push(e);
        v = g.tails()[e as usize];
    }
    path.reverse();
    path
}

/// Cheapest path from `source` to `target` by Dijkstra's algorithm
/// (binary heap, lazy deletion, stops when `target` is settled).
///
/// ```
/// use shyway_betweenness::{Csr, dijkstra};
/// let g = Csr::from_edges(3, &[(0, 1, 100.0), (1, 2, 50.0), (0, 2, 200.0), (0, 1, 80.0)]).unwrap();
/// assert_eq!(dijkstra(&g, 0, 2, |e| g.length(e)), Some((130.0, vec![3, 1])));
/// assert_eq!(dijkstra(&g, 2, 0, |e| g.length(e)), None);
/// ```
///
/// # Panics
/// If `source` or `target` is not a node id.
pub fn dijkstra(
    g: &Csr,
    source: u32,
    target: u32,
    weight: impl Fn(u32) -> f64,
) -> Option<(f64, Vec<u32>)> {
    check_nodes(g, source, target);
    let n = g.node_count();
    let mut dist = vec![f64::INFINITY; n];
    let mut pred_edge = vec![NO_EDGE; n];
    let mut heap = BinaryHeap::new();
    dist[source as usize] = 0.0;
    heap.push(Reverse((ordered_bits(0.0), source)));
    while let Some(Reverse((key, v))) = heap.pop() {
        let dv = dist[v as usize];
        if key != ordered_bits(dv) {
            continue;
        }
        if v == target {
            return Some((dv, unwind(g, &pred_edge, source, target)));
        }
        for e in g.out_edges(v) {
            let w = weight(e.id);
            if !usable(w) {
                continue;
            }
            let nd = dv + w;
            let t = e.target as usize;
            if nd < dist[t] {
                dist[t] = nd;
                pred_edge[t] = e.id;
                heap.push(Reverse((ordered_bits(nd), e.target)));
            }
        }
    }
    None
}

/// Cheapest path from `source` to `target` by A*, guided by
/// `heuristic(node)`, an estimate of the remaining cost from `node` to
/// `target` in the units of `weight`.
///
/// The heuristic must be *admissible* (never above the true remaining cost)
/// for the result to be optimal; it need not be consistent (nodes are
/// re-opened when a cheaper path to them appears), but a consistent one,
/// such as the straight-line distance when costs are lengths in metres,
/// expands every node at most once. `heuristic` is called at most once per
/// node; NaN and negative values count as `0`, `+inf` prunes the node.
/// With `heuristic = |_| 0.0` this is Dijkstra.
///
/// ```
/// use shyway_betweenness::{Csr, astar};
/// let xy = [(0.0, 0.0), (100.0, 0.0), (100.0, 60.0)];
/// let g = Csr::from_edges(3, &[(0, 1, 100.0), (1, 2, 60.0), (0, 2, 200.0)]).unwrap();
/// let h = |v: u32| {
///     let (x, y) = xy[v as usize];
///     (x - 100.0f64).hypot(y - 60.0)
/// };
/// assert_eq!(astar(&g, 0, 2, |e| g.length(e), h), Some((160.0, vec![0, 1])));
/// ```
///
/// # Panics
/// If `source` or `target` is not a node id.
pub fn astar(
    g: &Csr,
    source: u32,
    target: u32,
    weight: impl Fn(u32) -> f64,
    heuristic: impl Fn(u32) -> f64,
) -> Option<(f64, Vec<u32>)> {
    check_nodes(g, source, target);
    let n = g.node_count();
    let mut dist = vec![f64::INFINITY; n];
    let mut h_cache = vec![f64::NAN; n];
    let mut pred_edge = vec![NO_EDGE; n];
    let mut heap = BinaryHeap::new();
    let mut h_of = |v: u32| {
        let c = &mut h_cache[v as usize];
        if c.is_nan() {
            let h = heuristic(v);
            *c = if h >= 0.0 { h } else { 0.0 };
        }
        *c
    };
    dist[source as usize] = 0.0;
    let h0 = h_of(source);
    if h0 == f64::INFINITY {
        return None;
    }
    heap.push(Reverse((ordered_bits(h0), ordered_bits(0.0), source)));
    while let Some(Reverse((_, gkey, v))) = heap.pop() {
        let dv = dist[v as usize];
        if gkey != ordered_bits(dv) {
            continue; // stale: a cheaper path to v was found after this push
        }
        if v == target {
            return Some((dv, unwind(g, &pred_edge, source, target)));
        }
        for e in g.out_edges(v) {
            let w = weight(e.id);
            if !usable(w) {
                continue;
            }
            let nd = dv + w;
            let t = e.target as usize;
            if nd < dist[t] {
                let h = h_of(e.target);
                if h == f64::INFINITY {
                    continue;
                }
                dist[t] = nd;
                pred_edge[t] = e.id;
                heap.push(Reverse((ordered_bits(nd + h), ordered_bits(nd), e.target)));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordered_bits_is_monotone() {
        let xs = [
            f64::NEG_INFINITY,
            -2.0,
            -0.0,
            0.0,
            1e-300,
            1.0,
            3.5,
            f64::INFINITY,
        ];
        for w in xs.windows(2) {
            assert!(ordered_bits(w[0]) <= ordered_bits(w[1]), "{w:?}");
        }
    }

    #[test]
    fn trivial_and_blocked_paths() {
        let g = Csr::from_edges(3, &[(0, 1, 1.0), (1, 2, 1.0), (0, 0, 0.0)]).unwrap();
        assert_eq!(dijkstra(&g, 1, 1, |e| g.length(e)), Some((0.0, vec![])));
        assert_eq!(
            astar(&g, 1, 1, |e| g.length(e), |_| 0.0),
            Some((0.0, vec![]))
        );
        let blocked = |e: u32| if e == 1 { f64::INFINITY } else { 1.0 };
        assert_eq!(dijkstra(&g, 0, 2, blocked), None);
        assert_eq!(astar(&g, 0, 2, blocked, |_| 0.0), None);
        assert_eq!(dijkstra(&g, 0, 2, |_| f64::NAN), None);
        assert_eq!(astar(&g, 0, 2, |e| g.length(e), |_| f64::INFINITY), None);
    }
}
