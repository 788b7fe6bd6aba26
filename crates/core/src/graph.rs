//! The street graph: a directed multigraph of intersections and dead ends.

use crate::geometry::{BBox, LocalFrame, LonLat};
use crate::highway::HighwayClass;
use crate::ids::{EdgeIx, NodeIx, OsmNodeId, OsmWayId};
use crate::spatial_index::SpatialIndex;
use petgraph::graph::{DiGraph, EdgeIndex, NodeIndex};
use petgraph::visit::EdgeRef;
use rustc_hash::FxHashMap as HashMap;
use serde::Serialize;
use std::sync::Arc;

/// A graph node: an intersection or a dead end.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Node {
    /// The OSM node id.
    pub osm_id: OsmNodeId,
    /// Position in degrees.
    pub pos: LonLat,
}

/// What all edges of one OSM way share.
#[derive(Debug, Clone, PartialEq)]
pub struct WayInfo {
    /// The OSM way id.
    pub way_id: OsmWayId,
    /// `highway=*` value.
    pub highway: String,
    /// The class of `highway`.
    pub class: HighwayClass,
    /// The way's name, if tagged.
    pub name: Option<String>,
    /// Tags that matter for PMDs (`cycleway*`, `bicycle`, `foot`, `oneway*`, `segregated`, ...).
    pub tags: Vec<(String, String)>,
    /// Whether the profile sees a lane of its own on this way.
    pub has_lane: bool,
}

/// A directed edge: one way (or part of one) between two graph nodes, in one direction.
#[derive(Debug, Clone, PartialEq)]
pub struct Edge {
    /// The way the edge belongs to (shared by all its edges).
    pub way: Arc<WayInfo>,
    /// Distinguishes parallel edges between the same two nodes (0, 1, ...), as in OSMnx.
    pub key: u16,
    /// Geometry from the source node to the target node, interstitial nodes included.
    pub geometry: Vec<LonLat>,
    /// Length along the geometry in metres (haversine).
    pub length_m: f64,
}

impl Edge {
    /// The OSM way id.
    pub fn way_id(&self) -> OsmWayId {
        self.way.way_id
    }

    /// The `highway=*` value.
    pub fn highway(&self) -> &str {
        &self.way.highway
    }

    /// The road class of [`Edge::highway`].
    pub fn class(&self) -> HighwayClass {
        self.way.class
    }

    /// The value of a kept tag.
    pub fn tag(&self, key: &str) -> Option<&str> {
        self.way
            .tags
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

/// What happened while a graph was built, reported when it loads.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ImportReport {
    /// Profile name.
    pub profile: String,
    /// Nodes in the final graph.
    pub nodes: usize,
    /// Directed edges in the final graph.
    pub edges: usize,
    /// Sum of edge lengths in metres.
    pub total_length_m: f64,
    /// Ways the profile accepted.
    pub ways_used: usize,
    /// Way node references missing from the file (clipped extracts), skipped.
    pub skipped_refs: usize,
    /// Strongly (or weakly) connected components dropped.
    pub components_dropped: usize,
    /// Raw (unsimplified) nodes in dropped components.
    pub nodes_dropped: usize,
    /// Raw nodes before simplification, in the kept component.
    pub raw_nodes: usize,
    /// Metres of last-resort ways kept: the regular network had no alternative.
    pub last_resort_kept_m: f64,
    /// Metres of last-resort ways left out: the regular network had an alternative.
    pub last_resort_dropped_m: f64,
}

/// A directed street multigraph for one profile, with a spatial index.
#[derive(Debug)]
pub struct StreetGraph {
    pub(crate) graph: DiGraph<Node, Edge, u32>,
    pub(crate) by_osm: HashMap<OsmNodeId, NodeIx>,
    pub(crate) frame: LocalFrame,
    pub(crate) bbox: BBox,
    pub(crate) report: ImportReport,
    pub(crate) index: SpatialIndex,
    /// Strongly connected component of every node, by node index, computed once at build:
    /// two nodes have a path between them (both ways) exactly when their ids are equal.
    pub(crate) scc: Vec<u32>,
}

impl StreetGraph {
    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.graph.node_count()
    }

    /// Number of directed edges.
    pub fn edge_count(&self) -> usize {
        self.graph.edge_count()
    }

    /// The node at `ix`.
    pub fn node(&self, ix: NodeIx) -> &Node {
        &self.graph[NodeIndex::new(ix.ix())]
    }

    /// The edge at `ix`.
    pub fn edge(&self, ix: EdgeIx) -> &Edge {
        &self.graph[EdgeIndex::new(ix.ix())]
    }

    /// Source and target of an edge.
    pub fn endpoints(&self, ix: EdgeIx) -> (NodeIx, NodeIx) {
        let (a, b) = self
            .graph
            .edge_endpoints(EdgeIndex::new(ix.ix()))
            .expect("edge index from this graph");
        (NodeIx(a.index() as u32), NodeIx(b.index() as u32))
    }

    /// Looks a node up by its OSM id.
    pub fn node_by_osm(&self, id: OsmNodeId) -> Option<NodeIx> {
        self.by_osm.get(&id).copied()
    }

    /// All nodes with their indices.
    pub fn nodes(&self) -> impl Iterator<Item = (NodeIx, &Node)> {
        self.graph
            .node_indices()
            .map(|i| (NodeIx(i.index() as u32), &self.graph[i]))
    }

    /// All edges as `(index, source, target, edge)`.
    pub fn edges(&self) -> impl Iterator<Item = (EdgeIx, NodeIx, NodeIx, &Edge)> {
        self.graph.edge_references().map(|e| {
            (
                EdgeIx(e.id().index() as u32),
                NodeIx(e.source().index() as u32),
                NodeIx(e.target().index() as u32),
                e.weight(),
            )
        })
    }

    /// Outgoing edges of a node as `(edge, target)`.
    pub fn out_edges(&self, n: NodeIx) -> impl Iterator<Item = (EdgeIx, NodeIx)> + '_ {
        self.graph.edges(NodeIndex::new(n.ix())).map(|e| {
            (
                EdgeIx(e.id().index() as u32),
                NodeIx(e.target().index() as u32),
            )
        })
    }

    /// The local metric frame of this city (centred on the data).
    pub fn frame(&self) -> &LocalFrame {
        &self.frame
    }

    /// The extent of the graph.
    pub fn bbox(&self) -> BBox {
        self.bbox
    }

    /// What the import did.
    pub fn report(&self) -> &ImportReport {
        &self.report
    }

    /// The spatial index over nodes and edge segments.
    pub fn index(&self) -> &SpatialIndex {
        &self.index
    }

    /// The strongly connected component of a node: a path from `a` to `b` exists in the
    /// whole graph exactly when `component(a) == component(b)` (then one exists both ways).
    pub fn component(&self, n: NodeIx) -> u32 {
        self.scc[n.ix()]
    }

    /// Whether a path leads from `from` to `to`: at once when they share a strongly
    /// connected component, else by one search over the graph (linear in its size; only
    /// graphs built with more than one component get there).
    pub fn has_path(&self, from: NodeIx, to: NodeIx) -> bool {
        if self.component(from) == self.component(to) {
            return true;
        }
        let mut seen = vec![false; self.node_count()];
        seen[from.ix()] = true;
        let mut stack = vec![from];
        while let Some(n) = stack.pop() {
            if n == to {
                return true;
            }
            for (_, t) in self.out_edges(n) {
                if !std::mem::replace(&mut seen[t.ix()], true) {
                    stack.push(t);
                }
            }
        }
        false
    }

    /// Number of strongly connected components (1 when the build kept the largest one).
    pub fn component_count(&self) -> usize {
        self.scc.iter().max().map_or(0, |&m| m as usize + 1)
    }

    /// The underlying petgraph graph, for algorithms this crate does not offer.
    pub fn petgraph(&self) -> &DiGraph<Node, Edge, u32> {
        &self.graph
    }
}

/// Strongly connected component ids of `graph`'s nodes, numbered in order of first node.
pub(crate) fn scc_ids(graph: &DiGraph<Node, Edge, u32>) -> Vec<u32> {
    let mut ids = vec![u32::MAX; graph.node_count()];
    let mut components = petgraph::algo::kosaraju_scc(graph);
    // Numbered by their smallest node so that the ids do not depend on the algorithm's order.
    components.iter_mut().for_each(|c| c.sort_unstable());
    components.sort_unstable_by_key(|c| c[0]);
    for (k, c) in components.iter().enumerate() {
        for n in c {
            ids[n.index()] = k as u32;
        }
    }
    ids
}
