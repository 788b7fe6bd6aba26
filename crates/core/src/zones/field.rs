//! Distances from every edge and node of a graph to one zone set, measured once.
//!
//! A route's HAZ and PA need, for each edge of its 5 km box, the distance to the nearest
//! shared space and to the nearest specific intersection. Measured per box, that is a
//! geometry job on every cold box (indexing the zones in the box's frame, then one query
//! per edge: most of a cold route in a city whose map gives many shared spaces). The
//! city's zones do not change while it is served, so the [`ZoneField`] measures every
//! edge and node once, at load, and a box's distances become a lookup.
//!
//! Distances are measured in equirectangular frames centred on latitude strips of
//! [`STRIP_M`] metres, so every edge is measured in a frame centred within `STRIP_M / 2`
//! (2 km) of its latitude: no farther than a box's frame (within 2.5 km), so no less
//! accurate (the frames' scale error is about `tan(lat) * offset / R`, 3e-4 at 45° and
//! 2 km: 3 mm per 10 m).

use crate::geometry::{LocalFrame, LonLat};
use crate::graph::StreetGraph;
use crate::hazard::{ProjectedZones, ZoneDistances};
use crate::ids::{EdgeIx, NodeIx};
use crate::zones::Zones;
use crate::zones::profile::{self, ExposureProfiles};
use rayon::prelude::*;
use shyway_cancel::{Cancel, Cancelled};
use std::time::Instant;

/// Height of the latitude strips whose frames measure the distances, metres.
pub const STRIP_M: f64 = 4_000.0;

/// Edges or nodes measured per parallel task (each checks the cancel token first).
const CHUNK: usize = 512;

/// Distances from every edge and node of one graph to one zone set (metres, as
/// [`ProjectedZones::distances`] and [`ProjectedZones::point_distances`] give them).
#[derive(Debug, Clone, PartialEq)]
pub struct ZoneField {
    fingerprint: u64,
    edges: Vec<ZoneDistances>,
    nodes: Vec<ZoneDistances>,
    profiles: ExposureProfiles,
    /// Latitude strips that held edges or nodes (frames built).
    pub strips: usize,
    /// Time the measuring took, milliseconds.
    pub compute_ms: f64,
}

impl ZoneField {
    /// Measures every edge and node of `graph` against `zones`.
    pub fn compute(graph: &StreetGraph, zones: &Zones) -> Self {
        match Self::compute_until(graph, zones, &Cancel::never()) {
            Ok(f) => f,
            Err(Cancelled) => unreachable!("a token that is never cancelled"),
        }
    }

    /// [`ZoneField::compute`] that stops soon after `cancel` is cancelled.
    pub fn compute_until(
        graph: &StreetGraph,
        zones: &Zones,
        cancel: &Cancel,
    ) -> Result<Self, Cancelled> {
        let t = Instant::now();
        let origin = graph.frame().origin();
        let strip_of = |p: LonLat| {
            let y = graph.frame().project(p)[1];
            (y / STRIP_M).floor() as i64
        };
        // Work items grouped by strip: edges by their first vertex, nodes by position.
        let mut by_strip: std::collections::BTreeMap<i64, (Vec<u32>, Vec<u32>)> =
            Default::default();
        for (e, from, ..) in graph.edges() {
            // An edge's geometry starts at its source node (a graph invariant).
            by_strip
                .entry(strip_of(graph.node(from).pos))
                .or_default()
                .0
                .push(e.0);
        }
        for n in 0..graph.node_count() as u32 {
            let at = graph.node(NodeIx(n)).pos;
            by_strip.entry(strip_of(at)).or_default().1.push(n);
        }
        // NaN: not measured yet.
        let empty = ZoneDistances {
            shared_space_m: f64::NAN,
            intersection_m: f64::NAN,
        };
        let mut edges = vec![empty; graph.edge_count()];
        let mut profiles: Vec<Option<Vec<f64>>> = vec![None; graph.edge_count()];
        let mut nodes = vec![empty; graph.node_count()];
        let strips = by_strip.len();
        for (strip, (strip_edges, strip_nodes)) in by_strip {
            cancel.check()?;
            let centre_y = (strip as f64 + 0.5) * STRIP_M;
            let centre = graph.frame().unproject([0.0, centre_y]);
            let frame = LocalFrame::new(LonLat::new(origin.lon, centre.lat));
            let projected = ProjectedZones::new(zones, &frame);
            let measured = par_map_until(&strip_nodes, cancel, |&n| {
                projected.point_distances(graph.node(NodeIx(n)).pos, &frame)
            })?;
            for (&n, d) in strip_nodes.iter().zip(measured) {
                nodes[n as usize] = d;
            }
            // An edge's source node was measured just above (same strip); its target is
            // measured when its strip came first.
            let measured = par_map_until(&strip_edges, cancel, |&e| {
                let (from, to) = graph.endpoints(EdgeIx(e));
                let last = Some(nodes[to.ix()]).filter(|d| !d.shared_space_m.is_nan());
                // One projection serves the distances and the profile.
                let line: Vec<[f64; 2]> = graph
                    .edge(EdgeIx(e))
                    .geometry
                    .iter()
                    .map(|p| frame.project(*p))
                    .collect();
                let d = projected.line_distances_knowing_ends(&line, nodes[from.ix()], last);
                (d, profile::measure(&projected, &line, d.shared_space_m))
            })?;
            for (&e, (d, p)) in strip_edges.iter().zip(measured) {
                edges[e as usize] = d;
                profiles[e as usize] = p;
            }
        }
        Ok(Self {
            fingerprint: zones.fingerprint(),
            edges,
            nodes,
            profiles: ExposureProfiles::from_profiles(profiles),
            strips,
            compute_ms: t.elapsed().as_secs_f64() * 1e3,
        })
    }

    /// True when the field was measured against `zones` (the same kinds and geometry).
    pub fn is_for(&self, zones: &Zones) -> bool {
        self.fingerprint == zones.fingerprint()
    }

    /// The fingerprint of the zone set measured ([`Zones::fingerprint`]).
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// Distances from edge `e`.
    pub fn edge(&self, e: EdgeIx) -> ZoneDistances {
        self.edges[e.ix()]
    }

    /// Distances from node `n`.
    pub fn node(&self, n: NodeIx) -> ZoneDistances {
        self.nodes[n.ix()]
    }

    /// The edges' exposure profiles, by edge index.
    pub fn profiles(&self) -> &ExposureProfiles {
        &self.profiles
    }

    /// Bytes held on the heap.
    pub fn heap_bytes(&self) -> usize {
        (self.edges.capacity() + self.nodes.capacity()) * std::mem::size_of::<ZoneDistances>()
            + self.profiles.heap_bytes()
    }
}

/// `f` over `items` in parallel chunks of [`CHUNK`], in order (the same values on any
/// number of threads), each chunk checking `cancel` first.
pub(crate) fn par_map_until<T: Sync, R: Send>(
    items: &[T],
    cancel: &Cancel,
    f: impl Fn(&T) -> R + Sync,
) -> Result<Vec<R>, Cancelled> {
    let chunks: Vec<Vec<R>> = items
        .par_chunks(CHUNK)
        .map(|chunk| {
            cancel.check()?;
            Ok(chunk.iter().map(&f).collect())
        })
        .collect::<Result<_, Cancelled>>()?;
    Ok(chunks.into_iter().flatten().collect())
}
