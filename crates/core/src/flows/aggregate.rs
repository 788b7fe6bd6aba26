//! Trip-weighted totals of many routes, in exact integers so that they add up in any
//! order: a shard merge equals a single run bit for bit.
//!
//! Why integers: floating-point addition is not associative, so sums of per-pair flows
//! would depend on how pairs were split among threads and shards. A pair's trips become
//! micro-trips (`round(trips x 1e6)`, an `i64`), lengths become whole millimetres, and
//! every weighted total is an `i128` of micro-trip-millimetres. Rounding happens once per
//! pair, before any sum, so the totals are the same however the pairs are grouped; the
//! rounding error is below 1e-6 trips and 1 mm per pair.

use crate::geometry::{
    LocalFrame, LonLat, point_in_ring, point_polyline_distance, point_segment_distance,
};
use crate::graph::StreetGraph;
use crate::hazard::HazardParams;
use crate::route::Exposure;
use crate::zones::{ZoneKind, ZoneShape, Zones};
use rayon::prelude::*;
use rstar::{AABB, RTree, primitives::GeomWithData, primitives::Rectangle};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Micro-trips per trip.
pub const MICRO: f64 = 1e6;
/// Increment histogram bins: `[0]` unchanged (< 1e-9 %), `[k]` for `k` in `1..=50` the
/// increments in `(k-1, k]` %, `[51]` above 50 %.
pub const HIST_BINS: usize = 52;

/// A pair's trips as micro-trips.
pub fn micro_trips(trips: f64) -> i64 {
    (trips * MICRO).round() as i64
}

fn mm(m: f64) -> i128 {
    (m * 1000.0).round() as i128
}

/// The histogram bin of an increment in percent.
pub fn hist_bin(increment_pct: f64) -> usize {
    if increment_pct.is_nan() || increment_pct < 1e-9 {
        0
    } else {
        (increment_pct.ceil() as usize).clamp(1, HIST_BINS - 1)
    }
}

/// Weighted totals of one kind of route (social or shortest), in micro-trip-millimetres
/// (lengths) or micro-trips x count (intersections).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SideTotals {
    /// Route length.
    pub length: i128,
    /// Length in each HAZ band (see [`Exposure::band_m`]).
    pub band: [i128; 3],
    /// Length on main roads.
    pub main_road: i128,
    /// Length with a PMD lane.
    pub lane: i128,
    /// Specific intersections passed within the PA radius.
    pub intersections: i128,
}

impl SideTotals {
    fn add_route(&mut self, w: i64, length_m: f64, x: &Exposure) {
        let w = w as i128;
        self.length += w * mm(length_m);
        for (b, m) in self.band.iter_mut().zip(x.band_m) {
            *b += w * mm(m);
        }
        self.main_road += w * mm(x.main_road_m);
        self.lane += w * mm(x.lane_m);
        self.intersections += w * x.intersections_passed as i128;
    }

    fn add(&mut self, o: &SideTotals) {
        self.length += o.length;
        for (a, b) in self.band.iter_mut().zip(o.band) {
            *a += b;
        }
        self.main_road += o.main_road;
        self.lane += o.lane;
        self.intersections += o.intersections;
    }

    /// Trip-weighted kilometres of a total in micro-trip-millimetres.
    pub fn km(v: i128) -> f64 {
        v as f64 / (MICRO * 1e6)
    }
}

/// Trip-weighted flows and totals of a set of routed pairs. Every field adds exactly.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FlowTotals {
    /// Pairs tried.
    pub pairs: u64,
    /// Pairs routed.
    pub routed: u64,
    /// Micro-trips of the pairs tried.
    pub trips: i64,
    /// Micro-trips of the pairs routed.
    pub routed_trips: i64,
    /// Micro-trips per directed graph edge (`EdgeIx`): `[social, shortest]`; only edges
    /// some route uses.
    pub edges: BTreeMap<u32, [i64; 2]>,
    /// Social route totals.
    pub social: SideTotals,
    /// Shortest route totals.
    pub shortest: SideTotals,
    /// Per zone (index into the zone list), `[social, shortest]`, micro-trips whose route
    /// comes closest to the zone within band 0, 1 or 2 (`band_m` wide each).
    pub zones: BTreeMap<u32, [[i64; 3]; 2]>,
    /// Micro-trips per increment bin ([`hist_bin`]).
    pub hist_trips: Vec<i64>,
    /// Pairs per increment bin.
    pub hist_pairs: Vec<u64>,
    /// Pairs without a route, by reason code.
    pub failed: BTreeMap<String, u64>,
}

impl FlowTotals {
    /// Empty totals.
    pub fn new() -> Self {
        FlowTotals {
            hist_trips: vec![0; HIST_BINS],
            hist_pairs: vec![0; HIST_BINS],
            ..Default::default()
        }
    }

    /// Adds another set of totals.
    pub fn add(&mut self, o: &FlowTotals) {
        self.pairs += o.pairs;
        self.routed += o.routed;
        self.trips += o.trips;
        self.routed_trips += o.routed_trips;
        for (e, f) in &o.edges {
            let s = self.edges.entry(*e).or_default();
            s[0] += f[0];
            s[1] += f[1];
        }
        self.social.add(&o.social);
        self.shortest.add(&o.shortest);
        for (z, c) in &o.zones {
            let s = self.zones.entry(*z).or_default();
            for side in 0..2 {
                for b in 0..3 {
                    s[side][b] += c[side][b];
                }
            }
        }
        for (a, b) in self.hist_trips.iter_mut().zip(&o.hist_trips) {
            *a += b;
        }
        for (a, b) in self.hist_pairs.iter_mut().zip(&o.hist_pairs) {
            *a += b;
        }
        for (k, v) in &o.failed {
            *self.failed.entry(k.clone()).or_default() += v;
        }
    }

    /// Records a pair without a route.
    pub fn add_failure(&mut self, trips: f64, reason: &str) {
        self.pairs += 1;
        self.trips += micro_trips(trips);
        *self.failed.entry(reason.to_owned()).or_default() += 1;
    }

    /// Records a routed pair.
    #[allow(clippy::too_many_arguments)]
    pub fn add_route(
        &mut self,
        trips: f64,
        social_edges: &[crate::ids::EdgeIx],
        shortest_edges: &[crate::ids::EdgeIx],
        lengths_m: [f64; 2],
        exposure: [&Exposure; 2],
        increment_pct: f64,
        zones: Option<(&ZoneNear, &HazardParams)>,
    ) {
        let w = micro_trips(trips);
        self.pairs += 1;
        self.routed += 1;
        self.trips += w;
        self.routed_trips += w;
        for (side, edges) in [social_edges, shortest_edges].into_iter().enumerate() {
            for e in edges {
                self.edges.entry(e.0).or_default()[side] += w;
            }
            if let Some((near, params)) = zones {
                for (z, band) in near.closest_bands(edges, params.band_m) {
                    self.zones.entry(z).or_default()[side][band] += w;
                }
            }
        }
        self.social.add_route(w, lengths_m[0], exposure[0]);
        self.shortest.add_route(w, lengths_m[1], exposure[1]);
        let b = hist_bin(increment_pct);
        self.hist_trips[b] += w;
        self.hist_pairs[b] += 1;
    }
}

/// For every graph edge, the zones (shared spaces and specific intersections) within
/// `reach_m` and their distances: what per-zone pass counts read.
#[derive(Debug)]
pub struct ZoneNear {
    near: Vec<Vec<(u32, f32)>>,
}

/// A zone's geometry in the graph's frame.
enum Geom {
    Point([f64; 2]),
    Rings(Vec<Vec<[f64; 2]>>),
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

fn segments_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    (d1 > 0.0) != (d2 > 0.0) && (d3 > 0.0) != (d4 > 0.0)
}

impl Geom {
    /// Distance from a polyline: 0 when it enters a polygon (outside its holes).
    fn distance(&self, line: &[[f64; 2]]) -> f64 {
        match self {
            Geom::Point(p) => point_polyline_distance(*p, line),
            Geom::Rings(rings) => {
                let inside = |p: [f64; 2]| {
                    point_in_ring(p, &rings[0]) && !rings[1..].iter().any(|h| point_in_ring(p, h))
                };
                if line.iter().any(|p| inside(*p)) {
                    return 0.0;
                }
                let mut d = f64::INFINITY;
                for ring in rings {
                    for (i, &a) in ring.iter().enumerate() {
                        let b = ring[(i + 1) % ring.len()];
                        for w in line.windows(2) {
                            if segments_cross(a, b, w[0], w[1]) {
                                return 0.0;
                            }
                            d = d.min(point_segment_distance(a, w[0], w[1]));
                        }
                        if line.len() == 1 {
                            d = d.min(point_segment_distance(line[0], a, b));
                        }
                        for p in line {
                            d = d.min(point_segment_distance(*p, a, b));
                        }
                    }
                }
                d
            }
        }
    }
}

impl ZoneNear {
    /// Measures, in parallel, every edge of `graph` against the shared-space and
    /// intersection zones of `zones` (charging stations are not passed "near").
    pub fn new(graph: &StreetGraph, zones: &Zones, reach_m: f64) -> Self {
        let frame: &LocalFrame = graph.frame();
        let geoms: Vec<(u32, Geom)> = zones
            .zones
            .iter()
            .enumerate()
            .filter(|(_, z)| z.kind != ZoneKind::ChargingStation)
            .map(|(i, z)| {
                let g = match &z.shape {
                    ZoneShape::Point(p) => Geom::Point(frame.project(*p)),
                    ZoneShape::Polygon(rings) => Geom::Rings(
                        rings
                            .iter()
                            .map(|r| r.iter().map(|p: &LonLat| frame.project(*p)).collect())
                            .collect(),
                    ),
                };
                (i as u32, g)
            })
            .collect();
        let envelope = |g: &Geom| -> Rectangle<[f64; 2]> {
            let pts: Vec<[f64; 2]> = match g {
                Geom::Point(p) => vec![*p],
                Geom::Rings(r) => r.iter().flatten().copied().collect(),
            };
            let env = AABB::from_points(pts.iter());
            Rectangle::from_corners(env.lower(), env.upper())
        };
        let tree = RTree::bulk_load(
            geoms
                .iter()
                .enumerate()
                .map(|(k, (_, g))| GeomWithData::new(envelope(g), k))
                .collect(),
        );
        let near = (0..graph.edge_count())
            .into_par_iter()
            .map(|e| {
                if geoms.is_empty() {
                    return Vec::new();
                }
                let edge = graph.edge(crate::ids::EdgeIx(e as u32));
                let line: Vec<[f64; 2]> = edge.geometry.iter().map(|p| frame.project(*p)).collect();
                let env = AABB::from_points(line.iter());
                let (lo, hi) = (env.lower(), env.upper());
                let query = AABB::from_corners(
                    [lo[0] - reach_m, lo[1] - reach_m],
                    [hi[0] + reach_m, hi[1] + reach_m],
                );
                let mut out: Vec<(u32, f32)> = tree
                    .locate_in_envelope_intersecting(&query)
                    .filter_map(|r| {
                        let (z, g) = &geoms[r.data];
                        let d = g.distance(&line);
                        (d < reach_m).then_some((*z, d as f32))
                    })
                    .collect();
                out.sort_by_key(|(z, _)| *z);
                out
            })
            .collect();
        ZoneNear { near }
    }

    /// The zones a path passes within three bands of `band_m`, each with the band of its
    /// closest approach, by zone index.
    pub fn closest_bands(
        &self,
        edges: &[crate::ids::EdgeIx],
        band_m: f64,
    ) -> impl Iterator<Item = (u32, usize)> {
        let mut best: BTreeMap<u32, f32> = BTreeMap::new();
        for e in edges {
            for &(z, d) in self.near.get(e.ix()).map_or(&[][..], |v| v.as_slice()) {
                let b = best.entry(z).or_insert(f32::INFINITY);
                *b = b.min(d);
            }
        }
        best.into_iter().filter_map(move |(z, d)| {
            let band = (d as f64 / band_m).floor();
            (band < 3.0).then_some((z, band as usize))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_and_fixed_point() {
        assert_eq!(hist_bin(0.0), 0);
        assert_eq!(hist_bin(0.5), 1);
        assert_eq!(hist_bin(1.0), 1);
        assert_eq!(hist_bin(1.01), 2);
        assert_eq!(hist_bin(400.0), HIST_BINS - 1);
        assert_eq!(micro_trips(0.1) * 3, micro_trips(0.3));
        assert_eq!(SideTotals::km(mm(1500.0) * micro_trips(2.0) as i128), 3.0);
    }

    #[test]
    fn polygon_distance_is_zero_when_crossing() {
        let sq = Geom::Rings(vec![vec![
            [0.0, 0.0],
            [10.0, 0.0],
            [10.0, 10.0],
            [0.0, 10.0],
        ]]);
        assert_eq!(sq.distance(&[[-5.0, 5.0], [15.0, 5.0]]), 0.0);
        assert_eq!(sq.distance(&[[5.0, 5.0]]), 0.0);
        assert!((sq.distance(&[[-5.0, 20.0], [15.0, 20.0]]) - 10.0).abs() < 1e-9);
        assert!((Geom::Point([0.0, 3.0]).distance(&[[-1.0, 0.0], [1.0, 0.0]]) - 3.0).abs() < 1e-9);
    }
}
