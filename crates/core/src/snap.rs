//! Snapping coordinates to the network with an R*-tree.

use crate::geometry::{LocalFrame, LonLat, haversine_m};
use crate::graph::{Edge, Node};
use crate::ids::{EdgeIx, NodeIx};
use petgraph::graph::DiGraph;
use rstar::primitives::{GeomWithData, Line};
use rstar::{PointDistance, RTree};

type Segment = GeomWithData<Line<[f64; 2]>, u32>;
type Point = GeomWithData<[f64; 2], u32>;

/// Nearest-edge and nearest-node lookups in the graph's local metric frame.
#[derive(Debug)]
pub struct SpatialIndex {
    segments: RTree<Segment>,
    nodes: RTree<Point>,
}

/// A coordinate snapped to the network.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Snap {
    /// The nearest edge.
    pub edge: EdgeIx,
    /// The node the route starts or ends at: the nearer end of that edge.
    pub node: NodeIx,
    /// Distance in metres from the query point to the edge.
    pub distance_m: f64,
    /// Distance in metres from the query point to the chosen node.
    pub node_distance_m: f64,
}

/// The point is farther from the network than allowed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "the point ({lat:.6}, {lon:.6}) is {distance_m:.0} m from the nearest street, more than {max_m:.0} m"
)]
pub struct TooFar {
    /// Latitude of the query point.
    pub lat: f64,
    /// Longitude of the query point.
    pub lon: f64,
    /// Distance to the nearest edge in metres (infinite on an empty graph).
    pub distance_m: f64,
    /// The configured limit in metres.
    pub max_m: f64,
}

impl SpatialIndex {
    /// `segments` are `(from, to, edge)`: each piece of geometry once, whatever its
    /// directions.
    pub(crate) fn build(
        graph: &DiGraph<Node, Edge, u32>,
        segments: &[(LonLat, LonLat, u32)],
        frame: &LocalFrame,
    ) -> Self {
        let segments = segments
            .iter()
            .map(|(a, b, e)| GeomWithData::new(Line::new(frame.project(*a), frame.project(*b)), *e))
            .collect();
        let nodes = graph
            .node_indices()
            .map(|i| GeomWithData::new(frame.project(graph[i].pos), i.index() as u32))
            .collect();
        Self {
            segments: RTree::bulk_load(segments),
            nodes: RTree::bulk_load(nodes),
        }
    }

    /// Nodes whose position lies in the box `[min, max]` of the local frame (metres).
    pub fn nodes_in(&self, min: [f64; 2], max: [f64; 2]) -> Vec<NodeIx> {
        let env = rstar::AABB::from_corners(min, max);
        let mut out: Vec<NodeIx> = self
            .nodes
            .locate_in_envelope(&env)
            .map(|p| NodeIx(p.data))
            .collect();
        out.sort_unstable();
        out
    }

    /// How many nodes lie in the box `[min, max]` of the local frame (metres), without
    /// collecting them: the cost estimate of a sub-network before it is built.
    pub fn count_in(&self, min: [f64; 2], max: [f64; 2]) -> usize {
        let env = rstar::AABB::from_corners(min, max);
        self.nodes.locate_in_envelope(&env).count()
    }

    /// The nearest edge, if any, with its planar distance in metres.
    pub fn nearest_edge(&self, frame: &LocalFrame, p: LonLat) -> Option<(EdgeIx, f64)> {
        let q = frame.project(p);
        let hit = self.segments.nearest_neighbor(&q)?;
        Some((EdgeIx(hit.data), hit.distance_2(&q).sqrt()))
    }
}

impl crate::StreetGraph {
    /// Snaps `p` to the nearest edge, then to the nearer of that edge's two ends.
    ///
    /// Fails with [`TooFar`] when the nearest edge is more than `max_m` metres away, so that
    /// a point in the sea or outside the data is an error, not a silent snap.
    pub fn snap(&self, p: LonLat, max_m: f64) -> Result<Snap, TooFar> {
        let too_far = |distance_m| TooFar {
            lat: p.lat,
            lon: p.lon,
            distance_m,
            max_m,
        };
        let (edge, distance_m) = self
            .index
            .nearest_edge(&self.frame, p)
            .ok_or(too_far(f64::INFINITY))?;
        if distance_m > max_m {
            return Err(too_far(distance_m));
        }
        let (u, v) = self.endpoints(edge);
        let du = haversine_m(p, self.node(u).pos);
        let dv = haversine_m(p, self.node(v).pos);
        let (node, node_distance_m) = if du <= dv { (u, du) } else { (v, dv) };
        Ok(Snap {
            edge,
            node,
            distance_m,
            node_distance_m,
        })
    }
}
