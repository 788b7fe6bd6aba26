//! The sub-network a query sees: the nodes inside a box and the edges between them.

use crate::geometry::{BBox, LocalFrame, LonLat};
use crate::graph::StreetGraph;
use crate::ids::{EdgeIx, NodeIx};
use rustc_hash::FxHashMap;
use serde::Serialize;
use shyway_betweenness::Csr;

/// A square box in a local metric frame, with its extent in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SquareBox {
    /// Centre in degrees.
    pub center: LonLat,
    /// Side in metres.
    pub side_m: f64,
    /// Extent in degrees.
    pub bbox: BBox,
}

impl SquareBox {
    /// A square of `side_m` metres centred on `center`.
    pub fn new(center: LonLat, side_m: f64) -> Self {
        let frame = LocalFrame::new(center);
        let h = side_m / 2.0;
        let sw = frame.unproject([-h, -h]);
        let ne = frame.unproject([h, h]);
        SquareBox {
            center,
            side_m,
            bbox: BBox {
                min_lon: sw.lon,
                min_lat: sw.lat,
                max_lon: ne.lon,
                max_lat: ne.lat,
            },
        }
    }

    /// A box given by its extent (a `/hazard-layer` request); `side_m` is its longer side.
    pub fn from_bbox(bbox: BBox) -> Self {
        let center = bbox.center();
        let frame = LocalFrame::new(center);
        let a = frame.project(LonLat::new(bbox.min_lon, bbox.min_lat));
        let b = frame.project(LonLat::new(bbox.max_lon, bbox.max_lat));
        SquareBox {
            center,
            side_m: (b[0] - a[0]).abs().max((b[1] - a[1]).abs()),
            bbox,
        }
    }

    /// The study's box for an origin-destination pair: side `box_m` centred on the
    /// midpoint; when the origin or destination falls outside it, the side becomes
    /// `max(|dx|, |dy|) + 500 m`.
    ///
    /// With `snap_m > 0` the centre snaps to a grid of that many metres (in the frame of
    /// `grid_frame`), so that nearby queries share a box and its betweenness; the side then
    /// grows as needed to keep both points 250 m inside. With `side_step_m > 0` a grown
    /// side is rounded up to `box_m` plus a multiple of `side_step_m`, so that pairs of
    /// similar lengths share a box too (a batch's choice: see `flows`).
    pub fn for_pair(
        o: LonLat,
        d: LonLat,
        box_m: f64,
        snap_m: f64,
        side_step_m: f64,
        grid_frame: &LocalFrame,
    ) -> Self {
        let mid = LonLat::new((o.lon + d.lon) / 2.0, (o.lat + d.lat) / 2.0);
        let center = if snap_m > 0.0 {
            let [x, y] = grid_frame.project(mid);
            grid_frame.unproject([(x / snap_m).round() * snap_m, (y / snap_m).round() * snap_m])
        } else {
            mid
        };
        let frame = LocalFrame::new(center);
        let (po, pd) = (frame.project(o), frame.project(d));
        let reach = [po[0], po[1], pd[0], pd[1]]
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        let side = if reach > box_m / 2.0 {
            // With an exact centre, 2 x reach = max(|dx|, |dy|).
            let need = 2.0 * reach + 500.0;
            if side_step_m > 0.0 {
                box_m + ((need - box_m) / side_step_m).ceil() * side_step_m
            } else {
                need
            }
        } else {
            box_m
        };
        SquareBox::new(center, side)
    }
}

/// The window of the graph's spatial index (local metres) that covers `bbox`.
fn index_window(graph: &StreetGraph, bbox: &BBox) -> ([f64; 2], [f64; 2]) {
    let frame = graph.frame();
    let a = frame.project(LonLat::new(bbox.min_lon, bbox.min_lat));
    let b = frame.project(LonLat::new(bbox.max_lon, bbox.max_lat));
    // The graph's frame is not the box's: take a margin, then filter in degrees.
    let m = 0.01 * (b[0] - a[0]).abs().max((b[1] - a[1]).abs()) + 1.0;
    ([a[0] - m, a[1] - m], [b[0] + m, b[1] + m])
}

/// The part of a graph inside a box, as a compact graph for the algorithms.
#[derive(Debug)]
pub struct SubNetwork {
    /// Local node id -> graph node.
    pub nodes: Vec<NodeIx>,
    /// Local edge id -> graph edge.
    pub edges: Vec<EdgeIx>,
    /// The compact graph (local ids), lengths in metres.
    pub csr: Csr,
    local_of: FxHashMap<NodeIx, u32>,
}

impl SubNetwork {
    /// An upper bound of the nodes [`SubNetwork::extract`] takes for `bbox`, from the
    /// spatial index alone (about a millisecond): what admission control reads before
    /// any work starts.
    pub fn estimate_nodes(graph: &StreetGraph, bbox: &BBox) -> usize {
        let (min, max) = index_window(graph, bbox);
        graph.index().count_in(min, max)
    }

    /// Nodes inside `bbox` (degrees) and the edges with both ends among them.
    pub fn extract(graph: &StreetGraph, bbox: &BBox) -> Self {
        let (min, max) = index_window(graph, bbox);
        let nodes: Vec<NodeIx> = graph
            .index()
            .nodes_in(min, max)
            .into_iter()
            .filter(|n| bbox.contains(graph.node(*n).pos))
            .collect();
        Self::of_nodes(graph, nodes)
    }

    /// The whole graph as one sub-network (the fallback when no box holds a route).
    pub fn whole(graph: &StreetGraph) -> Self {
        Self::of_nodes(graph, graph.nodes().map(|(n, _)| n).collect())
    }

    /// Whether `to` can be reached from `from` along edges with both ends in `bbox`: the
    /// sub-network [`SubNetwork::extract`] would give has a path. A search over the
    /// box's nodes without building it (no betweenness is computed for a box that cannot
    /// serve the query).
    pub fn reachable_within(graph: &StreetGraph, bbox: &BBox, from: NodeIx, to: NodeIx) -> bool {
        let inside = |n: NodeIx| bbox.contains(graph.node(n).pos);
        if !inside(from) || !inside(to) {
            return false;
        }
        let mut seen = rustc_hash::FxHashSet::default();
        seen.insert(from);
        let mut stack = vec![from];
        while let Some(n) = stack.pop() {
            if n == to {
                return true;
            }
            for (_, t) in graph.out_edges(n) {
                if inside(t) && seen.insert(t) {
                    stack.push(t);
                }
            }
        }
        false
    }

    fn of_nodes(graph: &StreetGraph, nodes: Vec<NodeIx>) -> Self {
        let local_of: FxHashMap<NodeIx, u32> = nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (*n, i as u32))
            .collect();
        let mut edges = Vec::new();
        let mut triples = Vec::new();
        for (i, n) in nodes.iter().enumerate() {
            for (e, t) in graph.out_edges(*n) {
                if let Some(&j) = local_of.get(&t) {
                    edges.push(e);
                    triples.push((i as u32, j, graph.edge(e).length_m));
                }
            }
        }
        // Order edges by graph id so that the local numbering is deterministic.
        let mut order: Vec<usize> = (0..edges.len()).collect();
        order.sort_by_key(|&k| edges[k]);
        let edges: Vec<EdgeIx> = order.iter().map(|&k| edges[k]).collect();
        let triples: Vec<(u32, u32, f64)> = order.iter().map(|&k| triples[k]).collect();
        let csr = Csr::from_edges(nodes.len(), &triples).expect("graph lengths are finite");
        SubNetwork {
            nodes,
            edges,
            csr,
            local_of,
        }
    }

    /// The local id of a graph node, if it lies in the box.
    pub fn local(&self, n: NodeIx) -> Option<u32> {
        self.local_of.get(&n).copied()
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of edges.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// Bytes held on the heap (vectors at capacity, the id map at its capacity).
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        let (n, m) = (self.nodes.capacity(), self.edges.capacity());
        // Hash map: key, value and one control byte per bucket, buckets ~ 8/7 x capacity.
        let map = self.local_of.capacity() * 8 / 7 * (size_of::<(NodeIx, u32)>() + 1);
        n * size_of::<NodeIx>() + m * size_of::<EdgeIx>() + map + self.csr.heap_bytes()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_grows_when_the_pair_does_not_fit() {
        let frame = LocalFrame::new(LonLat::new(9.19, 45.46));
        let o = frame.unproject([-1000.0, 0.0]);
        let d = frame.unproject([1000.0, 500.0]);
        let b = SquareBox::for_pair(o, d, 5000.0, 0.0, 0.0, &frame);
        assert_eq!(b.side_m, 5000.0);
        let o = frame.unproject([-3000.0, 0.0]);
        let d = frame.unproject([3000.0, 1000.0]);
        let b = SquareBox::for_pair(o, d, 5000.0, 0.0, 0.0, &frame);
        assert!((b.side_m - 6500.0).abs() < 1.0, "{}", b.side_m);
        let b = SquareBox::for_pair(o, d, 5000.0, 0.0, 1000.0, &frame);
        assert!((b.side_m - 7000.0).abs() < 1e-9, "{}", b.side_m);
    }
}
