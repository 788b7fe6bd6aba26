//! Building a simplified [`StreetGraph`] from [`OsmData`] for one [`Profile`].
//!
//! The topology follows OSMnx: first a raw graph of consecutive way nodes, then only its
//! largest connected component is kept, then interstitial nodes fold into edge geometry.
//! Unlike OSMnx's default, an edge never spans two OSM ways (as `simplify_graph(G,
//! edge_attrs_differ=["osmid"])`), so each edge keeps one way id and one highway class.

use crate::geometry::{BBox, LocalFrame, LonLat, polyline_length_m};
use crate::graph::{Edge, ImportReport, Node, StreetGraph, WayInfo};
use crate::highway::HighwayClass;
use crate::ids::{NodeIx, OsmNodeId};
use crate::osm::{OsmData, OsmWay};
use crate::profile::{Access, Profile, TagLookup};
use crate::spatial_index::SpatialIndex;
use petgraph::graph::{DiGraph, NodeIndex};
use rustc_hash::FxHashMap as HashMap;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Which part of the network to keep.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KeepComponent {
    /// The largest strongly connected component: every node can reach every other.
    #[default]
    LargestStrong,
    /// The largest weakly connected component (OSMnx's default).
    LargestWeak,
    /// Everything.
    All,
}

/// Options for [`build_graph`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BuildOptions {
    /// Which component to keep.
    #[serde(default)]
    pub keep: KeepComponent,
}

/// Errors while building a graph.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// The profile accepts no way of this extract.
    #[error("profile {profile:?} accepts none of the {ways} highway ways in the extract")]
    EmptyNetwork {
        /// Profile name.
        profile: String,
        /// Highway ways in the file.
        ways: usize,
    },
}

/// Tags an edge keeps for PMD decisions and reports.
const KEPT_TAGS: &[&str] = &[
    "access",
    "bicycle",
    "cycleway",
    "cycleway:both",
    "cycleway:left",
    "cycleway:right",
    "foot",
    "junction",
    "lanes",
    "maxspeed",
    "oneway",
    "oneway:bicycle",
    "segregated",
    "service",
    "surface",
];

/// A run of consecutive way nodes that are all present (and, later, all kept).
struct Piece<'a> {
    way: &'a OsmWay,
    nodes: Vec<u32>,
    forward: bool,
    backward: bool,
    /// Of a [`Profile::last_resort`] class: kept only where needed.
    last_resort: bool,
}

/// Builds the street graph of `profile` from `data`.
pub fn build_graph(
    data: &OsmData,
    profile: &Profile,
    options: &BuildOptions,
) -> Result<StreetGraph, BuildError> {
    let mut report = ImportReport {
        profile: profile.name.clone(),
        ..ImportReport::default()
    };

    // Raw nodes get dense ids in order of first use, so the result is deterministic.
    let t0 = std::time::Instant::now();
    let mut raw_of: HashMap<OsmNodeId, u32> = HashMap::default();
    let mut raw_osm: Vec<OsmNodeId> = Vec::new();
    let mut raw_pos: Vec<LonLat> = Vec::new();
    let mut pieces: Vec<Piece> = Vec::new();
    for way in &data.ways {
        let Some(access) = profile.access(way) else {
            continue;
        };
        let last_resort = access == Access::LastResort;
        let (forward, backward) = profile.directions(way);
        report.ways_used += 1;
        let mut run: Vec<u32> = Vec::new();
        for id in &way.nodes {
            match data.nodes.get(id) {
                Some(pos) => {
                    let raw = *raw_of.entry(*id).or_insert_with(|| {
                        raw_osm.push(*id);
                        raw_pos.push(*pos);
                        (raw_osm.len() - 1) as u32
                    });
                    if run.last() != Some(&raw) {
                        run.push(raw);
                    }
                }
                None => {
                    // A clipped extract: split here rather than draw a straight line over
                    // the unknown part.
                    report.skipped_refs += 1;
                    push_piece(
                        &mut pieces,
                        way,
                        std::mem::take(&mut run),
                        (forward, backward),
                        last_resort,
                    );
                }
            }
        }
        push_piece(&mut pieces, way, run, (forward, backward), last_resort);
    }
    let pieces =
        keep_needed_last_resort(pieces, &raw_pos, profile.last_resort_extra_m, &mut report);
    if pieces.is_empty() {
        return Err(BuildError::EmptyNetwork {
            profile: profile.name.clone(),
            ways: data.ways.len(),
        });
    }

    let t_pieces = t0.elapsed();
    let keep = kept_raw_nodes(raw_osm.len(), &pieces, options.keep, &mut report);
    report.nodes_dropped = keep.iter().filter(|k| !**k).count();
    report.raw_nodes = raw_osm.len() - report.nodes_dropped;

    // Split pieces where they leave the kept component.
    let pieces: Vec<Piece> = pieces
        .into_iter()
        .flat_map(|p| {
            let mut out = Vec::new();
            let mut run = Vec::new();
            for &n in &p.nodes {
                if keep[n as usize] {
                    run.push(n);
                } else {
                    push_piece(
                        &mut out,
                        p.way,
                        std::mem::take(&mut run),
                        (p.forward, p.backward),
                        p.last_resort,
                    );
                }
            }
            push_piece(&mut out, p.way, run, (p.forward, p.backward), p.last_resort);
            out
        })
        .collect();

    // A raw node is a graph node when it ends a piece or is used more than once
    // (a junction of two ways, or a way crossing itself). The closing node of a ring
    // (a closed way) is no end: rings are cut only where they meet other ways, as OSMnx
    // does, and a ring that meets nothing keeps its first node.
    let t_scc = t0.elapsed();
    let mut pieces = pieces;
    let mut uses = vec![0u8; raw_osm.len()];
    for p in &pieces {
        let ring = p.is_ring();
        let counted = if ring { &p.nodes[1..] } else { &p.nodes[..] };
        for &n in counted {
            uses[n as usize] = uses[n as usize].saturating_add(1);
        }
        if !ring {
            for end in [p.nodes[0], p.nodes[p.nodes.len() - 1]] {
                uses[end as usize] = u8::MAX;
            }
        }
    }
    for p in pieces.iter_mut().filter(|p| p.is_ring()) {
        match p.nodes[1..].iter().position(|&n| uses[n as usize] >= 2) {
            // Rotate so the ring starts and ends at a graph node; direction is kept.
            Some(k) => {
                let body = &p.nodes[1..];
                let mut rotated: Vec<u32> = body[k..].iter().chain(&body[..k]).copied().collect();
                rotated.push(rotated[0]);
                p.nodes = rotated;
            }
            None => uses[p.nodes[0] as usize] = u8::MAX,
        }
    }

    // Graph nodes in ascending OSM id order: stable across runs and thread counts.
    let mut graph_raw: Vec<u32> = (0..raw_osm.len() as u32)
        .filter(|&n| uses[n as usize] >= 2)
        .collect();
    graph_raw.sort_by_key(|&n| raw_osm[n as usize]);
    let mut node_of = vec![u32::MAX; raw_osm.len()];
    let mut graph: DiGraph<Node, Edge, u32> =
        DiGraph::with_capacity(graph_raw.len(), graph_raw.len() * 3);
    let mut by_osm = HashMap::with_capacity_and_hasher(graph_raw.len(), Default::default());
    let mut bbox = BBox::EMPTY;
    for &n in &graph_raw {
        let ix = graph.add_node(Node {
            osm_id: raw_osm[n as usize],
            pos: raw_pos[n as usize],
        });
        node_of[n as usize] = ix.index() as u32;
        by_osm.insert(raw_osm[n as usize], NodeIx(ix.index() as u32));
    }

    let t_nodes = t0.elapsed();
    let mut keys: HashMap<(u32, u32), u16> = HashMap::default();
    let mut segments: Vec<(LonLat, LonLat, u32)> = Vec::new();
    for p in &pieces {
        let tag = |k: &str| p.way.tag(k);
        let way = Arc::new(WayInfo {
            way_id: p.way.id,
            highway: tag("highway").unwrap_or_default().to_string(),
            class: HighwayClass::parse(tag("highway").unwrap_or_default()),
            name: tag("name").map(String::from),
            tags: KEPT_TAGS
                .iter()
                .filter_map(|k| tag(k).map(|v| (k.to_string(), v.to_string())))
                .collect(),
            has_lane: profile.has_lane(p.way),
        });
        let mut start = 0;
        for i in 1..p.nodes.len() {
            if node_of[p.nodes[i] as usize] == u32::MAX {
                continue;
            }
            let span = &p.nodes[start..=i];
            let geometry: Vec<LonLat> = span.iter().map(|&n| raw_pos[n as usize]).collect();
            for pt in &geometry {
                bbox.extend(*pt);
            }
            let length_m = polyline_length_m(&geometry);
            let (u, v) = (node_of[span[0] as usize], node_of[p.nodes[i] as usize]);
            let mut add = |from: u32, to: u32, geometry: Vec<LonLat>| {
                let key = keys.entry((from, to)).or_insert(0);
                let edge = Edge {
                    way: Arc::clone(&way),
                    key: *key,
                    geometry,
                    length_m,
                };
                *key += 1;
                report.total_length_m += length_m;
                graph
                    .add_edge(
                        NodeIndex::new(from as usize),
                        NodeIndex::new(to as usize),
                        edge,
                    )
                    .index() as u32
            };
            // Both directions share one geometry, so the spatial index holds it once.
            let first = match (p.forward, p.backward) {
                (true, true) => {
                    let id = add(u, v, geometry.clone());
                    add(v, u, geometry.iter().rev().copied().collect());
                    id
                }
                (true, false) => add(u, v, geometry.clone()),
                _ => add(v, u, geometry.iter().rev().copied().collect()),
            };
            segments.extend(geometry.windows(2).map(|w| (w[0], w[1], first)));
            start = i;
        }
    }

    report.nodes = graph.node_count();
    report.edges = graph.edge_count();
    let frame = LocalFrame::new(bbox.center());
    let t_edges = t0.elapsed();
    let index = SpatialIndex::build(
        graph.node_indices().map(|i| graph[i].pos),
        &segments,
        &frame,
    );
    let scc = crate::graph::scc_ids(&graph);
    tracing::debug!(profile = %profile.name, ?t_pieces, ?t_scc, ?t_nodes, ?t_edges, total = ?t0.elapsed(), "graph build phases");
    Ok(StreetGraph {
        graph,
        by_osm,
        frame,
        bbox,
        report,
        index,
        scc,
    })
}

impl Piece<'_> {
    /// A closed way: first and last node are the same, with something in between.
    fn is_ring(&self) -> bool {
        self.nodes.len() >= 4 && self.nodes[0] == self.nodes[self.nodes.len() - 1]
    }
}

fn push_piece<'a>(
    pieces: &mut Vec<Piece<'a>>,
    way: &'a OsmWay,
    nodes: Vec<u32>,
    (forward, backward): (bool, bool),
    last_resort: bool,
) {
    if nodes.len() >= 2 {
        pieces.push(Piece {
            way,
            nodes,
            forward,
            backward,
            last_resort,
        });
    }
}

/// A Dijkstra queue entry: distance, then raw node (ties by node: deterministic).
#[derive(PartialEq)]
struct Queued(f64, u32);

impl Eq for Queued {}

impl Ord for Queued {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

impl PartialOrd for Queued {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

/// Keeps the stretches of last-resort pieces that the regular network has no alternative
/// for, and drops the rest.
///
/// A stretch is a shortest chain of last-resort segments between two raw nodes of the
/// regular network that passes through none: it is needed when the regular network has no
/// path between its ends at most `extra_m` longer. Both are measured undirected
/// (a slow PMD may walk its device against a one-way street; the question is whether the
/// streets connect at all).
fn keep_needed_last_resort<'a>(
    pieces: Vec<Piece<'a>>,
    pos: &[LonLat],
    extra_m: f64,
    report: &mut ImportReport,
) -> Vec<Piece<'a>> {
    if !pieces.iter().any(|p| p.last_resort) {
        return pieces;
    }
    let n = pos.len();
    let seg_len = |a: u32, b: u32| crate::geometry::haversine_m(pos[a as usize], pos[b as usize]);
    // Adjacency by raw node: the regular network, and the last-resort one with segment ids.
    let mut regular: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
    let mut spare: Vec<Vec<(u32, f64, u32)>> = vec![Vec::new(); n];
    // Last-resort segments are numbered in piece order, as the split below walks them.
    let mut segments = 0u32;
    for p in &pieces {
        for w in p.nodes.windows(2) {
            let (a, b, d) = (w[0], w[1], seg_len(w[0], w[1]));
            if p.last_resort {
                let id = segments;
                segments += 1;
                spare[a as usize].push((b, d, id));
                spare[b as usize].push((a, d, id));
            } else {
                regular[a as usize].push((b, d));
                regular[b as usize].push((a, d));
            }
        }
    }
    let attached = |x: u32| !regular[x as usize].is_empty();
    let mut needed = vec![false; segments as usize];
    let mut dist = vec![f64::INFINITY; n];
    let mut via: Vec<Option<(u32, u32)>> = vec![None; n]; // (previous node, segment)
    let mut touched: Vec<u32> = Vec::new();
    let mut heap = std::collections::BinaryHeap::new();
    for a in (0..n as u32).filter(|&a| attached(a) && !spare[a as usize].is_empty()) {
        // Chains from `a` along last-resort segments, stopping at the regular network.
        for &t in &touched {
            dist[t as usize] = f64::INFINITY;
            via[t as usize] = None;
        }
        touched.clear();
        dist[a as usize] = 0.0;
        touched.push(a);
        heap.push(Queued(0.0, a));
        let mut ends: Vec<(u32, f64)> = Vec::new();
        while let Some(Queued(d, v)) = heap.pop() {
            if d > dist[v as usize] {
                continue;
            }
            if v != a && attached(v) {
                ends.push((v, d));
                continue;
            }
            for &(w, len, seg) in &spare[v as usize] {
                let nd = d + len;
                if nd < dist[w as usize] {
                    if dist[w as usize].is_infinite() {
                        touched.push(w);
                    }
                    dist[w as usize] = nd;
                    via[w as usize] = Some((v, seg));
                    heap.push(Queued(nd, w));
                }
            }
        }
        // Each pair once: from its lower end.
        ends.retain(|&(b, _)| b > a);
        if ends.is_empty() {
            continue;
        }
        let reach = ends.iter().map(|&(_, d)| d).fold(0.0, f64::max) + extra_m;
        let around = bounded_distances(&regular, a, reach);
        for (b, chain) in ends {
            if around.get(&b).is_some_and(|&d| d <= chain + extra_m) {
                continue;
            }
            let mut at = b;
            while let Some((prev, seg)) = via[at as usize] {
                needed[seg as usize] = true;
                at = prev;
            }
        }
    }
    // Split last-resort pieces into their runs of needed segments.
    let mut out = Vec::with_capacity(pieces.len());
    let mut next_segment = needed.iter();
    for p in pieces {
        if !p.last_resort {
            out.push(p);
            continue;
        }
        let mut run: Vec<u32> = Vec::new();
        for (w, &keep) in p.nodes.windows(2).zip(next_segment.by_ref()) {
            let len = seg_len(w[0], w[1]);
            if keep {
                report.last_resort_kept_m += len;
                if run.is_empty() {
                    run.push(w[0]);
                }
                run.push(w[1]);
            } else {
                report.last_resort_dropped_m += len;
                push_piece(
                    &mut out,
                    p.way,
                    std::mem::take(&mut run),
                    (p.forward, p.backward),
                    true,
                );
            }
        }
        push_piece(&mut out, p.way, run, (p.forward, p.backward), true);
    }
    out
}

/// Distances from `from` over `adjacency` up to `reach` metres.
fn bounded_distances(adjacency: &[Vec<(u32, f64)>], from: u32, reach: f64) -> HashMap<u32, f64> {
    let mut dist: HashMap<u32, f64> = HashMap::default();
    let mut heap = std::collections::BinaryHeap::new();
    dist.insert(from, 0.0);
    heap.push(Queued(0.0, from));
    while let Some(Queued(d, v)) = heap.pop() {
        if d > dist[&v] {
            continue;
        }
        for &(w, len) in &adjacency[v as usize] {
            let nd = d + len;
            if nd <= reach && dist.get(&w).is_none_or(|&old| nd < old) {
                dist.insert(w, nd);
                heap.push(Queued(nd, w));
            }
        }
    }
    dist
}

/// Marks the raw nodes of the component to keep.
fn kept_raw_nodes(
    n: usize,
    pieces: &[Piece],
    keep: KeepComponent,
    report: &mut ImportReport,
) -> Vec<bool> {
    if keep == KeepComponent::All {
        return vec![true; n];
    }
    let mut raw: DiGraph<(), (), u32> = DiGraph::with_capacity(n, n * 2);
    for _ in 0..n {
        raw.add_node(());
    }
    for p in pieces {
        for w in p.nodes.windows(2) {
            let (a, b) = (NodeIndex::new(w[0] as usize), NodeIndex::new(w[1] as usize));
            if p.forward || keep == KeepComponent::LargestWeak {
                raw.add_edge(a, b, ());
            }
            if p.backward || keep == KeepComponent::LargestWeak {
                raw.add_edge(b, a, ());
            }
        }
    }
    // On a symmetric graph strong components are the weak ones.
    let components = petgraph::algo::kosaraju_scc(&raw);
    let used: Vec<bool> = {
        let mut used = vec![false; n];
        for p in pieces {
            for &x in &p.nodes {
                used[x as usize] = true;
            }
        }
        used
    };
    let components: Vec<Vec<NodeIndex>> = components
        .into_iter()
        .filter(|c| used[c[0].index()])
        .collect();
    report.components_dropped = components.len().saturating_sub(1);
    let largest = components
        .iter()
        .max_by_key(|c| {
            (
                c.len(),
                std::cmp::Reverse(c.iter().map(|x| x.index()).min()),
            )
        })
        .cloned()
        .unwrap_or_default();
    let mut kept = vec![false; n];
    for x in largest {
        kept[x.index()] = true;
    }
    kept
}
