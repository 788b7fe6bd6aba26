//! The hazard model of equations (2) and (3): per-edge scores HAZ, PA, BC and IC.
//!
//! Distances are in metres, scores are dimensionless, the penalty an edge carries is
//! `score x L_sp` metres (the study's form) or `score x length x factor` metres
//! (the length-proportional variant).

use crate::geometry::{LocalFrame, LonLat, point_polyline_distance, point_segment_distance};
use crate::graph::Edge;
use crate::zones::{ZoneKind, ZoneShape, Zones};
use rstar::primitives::{GeomWithData, Rectangle};
use rstar::{AABB, PointDistance, RTree, RTreeObject, SelectionFunction};
use serde::{Deserialize, Serialize};
use std::cell::Cell;
use std::sync::OnceLock;

/// How an edge's score turns into extra cost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Penalty {
    /// Equation (2): `length + score x L_sp`, charged once per edge whatever its length.
    PerEdge,
    /// `length + score x length x factor`: a long hazardous edge costs more than a short one.
    PerMetre {
        /// Metres of penalty per metre of edge per unit of score.
        factor: f64,
    },
}

/// Hyperparameters of the cost function (Table 1 and the options around it).
///
/// Two families share these fields. The default, [`HazardParams::exposure`], charges every
/// metre of exposure (metres inside a shared space, in each band around one, near a
/// specific intersection, on main roads by class and by betweenness) with `penalty =
/// per_metre`, on bands that narrow where a box is dense with zones (`band_share`). The
/// study's equation (2), [`HazardParams::study`] and the `table1-col*` presets, charges
/// `score x L_sp` once per edge on fixed 100 m bands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HazardParams {
    /// HAZ for edges within one, two and three bands of a shared-space zone.
    pub haz: [f64; 3],
    /// Width of one HAZ band in metres (the study: 100 m); with `band_share` the widest a
    /// band may be.
    pub band_m: f64,
    /// PA for edges within `pa_radius_m` of a specific intersection.
    pub pa: f64,
    /// Radius of the PA zone in metres (the study: 100 m).
    pub pa_radius_m: f64,
    /// Upper end of the min-max scaled betweenness range (lower end 0).
    pub bc_max: f64,
    /// Upper end of the normalised usage density range (0: IC off).
    pub ic_max: f64,
    /// Extra metres per metre on edges without a PMD lane (0: off, the study's equation).
    pub no_lane_penalty: f64,
    /// Penalty form.
    pub penalty: Penalty,
    /// Longest social route allowed, as a multiple of L_sp (0: no cap, the study's
    /// equation). When the social route is longer, the penalties are scaled down until it
    /// fits (see [`crate::route::DetourCap`]).
    #[serde(default)]
    pub max_detour: f64,
    /// Score of an edge inside a shared space (within [`INSIDE_M`] of its outline or
    /// point), when above `haz[0]` (0: `haz[0]`, the study's equation).
    #[serde(default)]
    pub inside: f64,
    /// Score of an edge on a trunk, primary, secondary and tertiary road (and their links),
    /// added to HAZ + PA + BC + IC (0: off, the study's equation).
    #[serde(default)]
    pub main_road: [f64; 4],
    /// Adaptive bands: the share of a box's street length that the first band may cover at
    /// most. The band width is then the largest, from [`MIN_BAND_M`] up to `band_m`, whose
    /// first band holds no more than this share of the box's edge metres (0: fixed bands of
    /// `band_m`, the study's equation). See [`adaptive_band_m`].
    #[serde(default)]
    pub band_share: f64,
}

/// Edges closer than this to a shared space (metres) are inside it.
pub const INSIDE_M: f64 = 1.0;

/// The narrowest an adaptive band becomes, metres.
pub const MIN_BAND_M: f64 = 10.0;

/// The named presets: the default exposure costing, the study's equation (Table 1,
/// column 2) and the three Table 1 columns.
pub const PRESETS: &[&str] = &[
    "exposure",
    "study",
    "table1-col1",
    "table1-col2",
    "table1-col3",
];

impl Default for HazardParams {
    /// [`HazardParams::exposure`].
    fn default() -> Self {
        Self::exposure()
    }
}

/// A parameter is out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} = {value}: {why}")]
pub struct InvalidParam {
    /// Parameter name.
    pub name: &'static str,
    /// The value given.
    pub value: f64,
    /// The allowed range.
    pub why: &'static str,
}

impl HazardParams {
    /// Column 1, 2 or 3 of Table 1: equation (2), per edge, fixed 100 m bands.
    pub fn table1(column: usize) -> Option<Self> {
        let (haz, pa, bc) = match column {
            1 => ([0.5, 0.4, 0.3], 0.2, 0.15),
            2 => ([0.2, 0.16, 0.12], 0.08, 0.06),
            3 => ([0.3, 0.24, 0.18], 0.12, 0.09),
            _ => return None,
        };
        Some(Self {
            haz,
            band_m: 100.0,
            pa,
            pa_radius_m: 100.0,
            bc_max: bc,
            ic_max: 0.0,
            no_lane_penalty: 0.0,
            penalty: Penalty::PerEdge,
            max_detour: 0.0,
            inside: 0.0,
            main_road: [0.0; 4],
            band_share: 0.0,
        })
    }

    /// The study's optimum: equation (2) with Table 1, column 2.
    pub fn study() -> Self {
        Self::table1(2).expect("column 2 exists")
    }

    /// The default costing: every metre of exposure charged, so that a detour pays only
    /// where it leaves exposure behind (what a route minimises, `length + penalty`, makes
    /// the social route's penalty never above the shortest route's).
    ///
    /// Scores per metre of edge, each times `factor` 1.8 in metres of cost: inside a
    /// shared space 3, in its first, second and third band 1.5, 0.6 and 0.2, within 30 m
    /// of a specific intersection 2 (on at most 60 m of an edge), on a trunk, primary,
    /// secondary or tertiary road 0.5, and up to 0.3 by betweenness; bands of at most
    /// 100 m, narrowed so that the first holds at most 10 % of a box's street length.
    ///
    /// Calibrated on seeded pairs in six cities and Porto's centre, both profiles
    /// (tests/load/promise.py, docs/promise.md): stronger zone scores leave more routes
    /// on main roads, stronger main-road scores push more into zones, a larger factor
    /// lengthens São Paulo's routes past a 20 % median increment. Main roads score alike
    /// by class: by class, a route trades a short primary for a long tertiary and meets
    /// more main road in all.
    pub fn exposure() -> Self {
        Self {
            haz: [1.5, 0.6, 0.2],
            band_m: 100.0,
            pa: 2.0,
            pa_radius_m: 30.0,
            bc_max: 0.3,
            ic_max: 0.0,
            no_lane_penalty: 0.0,
            penalty: Penalty::PerMetre { factor: 1.8 },
            max_detour: 0.0,
            inside: 3.0,
            main_road: [0.5; 4],
            band_share: 0.1,
        }
    }

    /// A preset by name (see [`PRESETS`]).
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "exposure" => Some(Self::exposure()),
            "study" => Some(Self::study()),
            _ => {
                let col = PRESETS.iter().position(|p| *p == name)?;
                Self::table1(col - 1)
            }
        }
    }

    /// Checks every value is finite and within a sane range.
    pub fn validate(&self) -> Result<(), InvalidParam> {
        let check = |name, value: f64, lo: f64, hi: f64, why| {
            if value.is_finite() && (lo..=hi).contains(&value) {
                Ok(())
            } else {
                Err(InvalidParam { name, value, why })
            }
        };
        for h in self.haz {
            check("haz", h, 0.0, 10.0, "each HAZ score must be in [0, 10]")?;
        }
        check("band_m", self.band_m, 1.0, 2000.0, "must be in [1, 2000] m")?;
        check("pa", self.pa, 0.0, 10.0, "must be in [0, 10]")?;
        check(
            "pa_radius_m",
            self.pa_radius_m,
            1.0,
            2000.0,
            "must be in [1, 2000] m",
        )?;
        check("bc_max", self.bc_max, 0.0, 10.0, "must be in [0, 10]")?;
        check("ic_max", self.ic_max, 0.0, 10.0, "must be in [0, 10]")?;
        check(
            "no_lane_penalty",
            self.no_lane_penalty,
            0.0,
            100.0,
            "must be in [0, 100]",
        )?;
        check("inside", self.inside, 0.0, 10.0, "must be in [0, 10]")?;
        for m in self.main_road {
            check(
                "main_road",
                m,
                0.0,
                10.0,
                "each main-road score must be in [0, 10]",
            )?;
        }
        check(
            "band_share",
            self.band_share,
            0.0,
            1.0,
            "must be in [0, 1] (0: fixed bands)",
        )?;
        if self.max_detour != 0.0 {
            check(
                "max_detour",
                self.max_detour,
                1.0,
                100.0,
                "must be 0 (no cap) or in [1, 100] times the shortest length",
            )?;
        }
        if let Penalty::PerMetre { factor } = self.penalty {
            check("factor", factor, 0.0, 1000.0, "must be in [0, 1000]")?;
        }
        Ok(())
    }

    /// HAZ of an edge at distance `d` metres from the nearest shared-space zone, with
    /// bands `band_m` wide (the box's width, [`adaptive_band_m`]).
    pub fn haz_at(&self, d: f64, band_m: f64) -> f64 {
        match Self::band_at(d, band_m) {
            Some(0) if d < INSIDE_M => self.haz[0].max(self.inside),
            Some(b) => self.haz[b],
            None => 0.0,
        }
    }

    /// The hazard band (0, 1, 2) of distance `d` with bands `band_m` wide, if any.
    pub fn band_at(d: f64, band_m: f64) -> Option<usize> {
        let b = (d / band_m).floor();
        (b < 3.0).then_some(b as usize)
    }

    /// The hazard band (0, 1, 2) an edge at distance `d` falls in with bands of `band_m`,
    /// if any.
    pub fn band_of(&self, d: f64) -> Option<usize> {
        Self::band_at(d, self.band_m)
    }

    /// The main-road score of an edge of road class `class`.
    pub fn main_road_at(&self, class: crate::highway::HighwayClass) -> f64 {
        class.main_rank().map_or(0.0, |r| self.main_road[r])
    }

    /// PA of an edge at distance `d` metres from the nearest specific intersection.
    pub fn pa_at(&self, d: f64) -> f64 {
        if d < self.pa_radius_m { self.pa } else { 0.0 }
    }

    /// Extra cost in metres of an edge of `length_m` with `score`, for a trip whose
    /// shortest path is `lsp_m` long.
    pub fn penalty_m(&self, score: f64, length_m: f64, lsp_m: f64, has_lane: bool) -> f64 {
        let lane = if has_lane {
            0.0
        } else {
            self.no_lane_penalty * length_m
        };
        lane + match self.penalty {
            Penalty::PerEdge => score * lsp_m,
            Penalty::PerMetre { factor } => score * length_m * factor,
        }
    }
}

/// The band width of a box: `params.band_m` with fixed bands (`band_share` 0), else the
/// widest band from [`MIN_BAND_M`] up to `band_m` whose first band holds at most
/// `band_share` of the edge metres, from `(distance to the nearest shared space, length)`
/// of every edge (metres).
///
/// In a centre dense with pedestrian streets a 100 m band covers every street, so every
/// route pays the same and the band steers nothing; narrowed, it again tells a street
/// beside a square from one a block away.
///
/// ```
/// use shyway_core::hazard::{HazardParams, adaptive_band_m};
/// let p = HazardParams::exposure(); // band_m 100, band_share 0.1
/// // 100 edges of 10 m at 0, 1, 2, ... 99 m: 10 % of the metres lie closer than 10 m.
/// let edges: Vec<(f64, f64)> = (0..100).map(|i| (i as f64, 10.0)).collect();
/// assert_eq!(adaptive_band_m(&p, edges.iter().copied()), 10.0);
/// // Sparse zones: the first band keeps its 100 m.
/// let far: Vec<(f64, f64)> = (0..100).map(|i| (100.0 + 30.0 * i as f64, 10.0)).collect();
/// assert_eq!(adaptive_band_m(&p, far.iter().copied()), 100.0);
/// ```
pub fn adaptive_band_m(params: &HazardParams, edges: impl Iterator<Item = (f64, f64)>) -> f64 {
    if params.band_share <= 0.0 {
        return params.band_m;
    }
    let cap = params.band_m;
    let floor = MIN_BAND_M.min(cap);
    let mut total = 0.0;
    let mut near: Vec<(f64, f64)> = Vec::new();
    for (d, len) in edges {
        if len.is_nan() || len <= 0.0 {
            continue;
        }
        total += len;
        if d < cap {
            near.push((d, len));
        }
    }
    let allowed = params.band_share * total;
    if near.iter().map(|x| x.1).sum::<f64>() <= allowed {
        return cap;
    }
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    // The first distance at which the metres closer than it would exceed the share.
    let mut below = 0.0;
    for (d, len) in near {
        if below + len > allowed {
            return d.clamp(floor, cap);
        }
        below += len;
    }
    cap
}

/// Distances in metres from one edge to the nearest zone of each kind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ZoneDistances {
    /// To the nearest shared-space zone (0 inside a polygon zone).
    pub shared_space_m: f64,
    /// To the nearest specific intersection.
    pub intersection_m: f64,
}

/// Zones projected into a local frame, ready for many distance queries.
///
/// The geometry sits in R-trees (built on first use): shared-space points and polygon
/// ring segments, polygon envelopes for containment, and intersection points. A query
/// bounds the answer by nearest-neighbour searches from the edge's vertices, then measures
/// exactly only the pieces within that bound, so the distances are those of a scan over
/// every zone at a cost that grows with the zones near the edge, not with all of them.
#[derive(Debug)]
pub struct ProjectedZones {
    shared_points: Vec<[f64; 2]>,
    /// Rings (exterior first, then holes) of each shared-space polygon, in the frame.
    shared_polygons: Vec<Vec<Vec<[f64; 2]>>>,
    intersections: Vec<[f64; 2]>,
    shared_index: OnceLock<SharedIndex>,
    intersection_index: OnceLock<RTree<GeomWithData<[f64; 2], usize>>>,
}

/// A piece of shared-space geometry: a zone point (`a == b`) or a segment of a polygon
/// ring, with the polygon and ring it belongs to.
#[derive(Debug, Clone, Copy)]
struct Piece {
    a: [f64; 2],
    b: [f64; 2],
    /// `(polygon, ring)` for a ring segment, `None` for a zone point.
    ring: Option<(u32, u32)>,
}

impl Piece {
    /// Distance to segment `p`-`q` (a point when `p == q`).
    fn segment_distance(&self, p: [f64; 2], q: [f64; 2]) -> f64 {
        match self.ring {
            None => point_segment_distance(self.a, p, q),
            Some(_) => segment_segment_distance(self.a, self.b, p, q),
        }
    }

    /// Distance to point `p`.
    fn point_distance(&self, p: [f64; 2]) -> f64 {
        match self.ring {
            None => ((p[0] - self.a[0]).powi(2) + (p[1] - self.a[1]).powi(2)).sqrt(),
            Some(_) => point_segment_distance(p, self.a, self.b),
        }
    }
}

impl RTreeObject for Piece {
    type Envelope = AABB<[f64; 2]>;

    fn envelope(&self) -> Self::Envelope {
        AABB::from_corners(self.a, self.b)
    }
}

impl PointDistance for Piece {
    fn distance_2(&self, p: &[f64; 2]) -> f64 {
        self.point_distance(*p).powi(2)
    }
}

/// The shared-space R-trees.
#[derive(Debug)]
struct SharedIndex {
    pieces: RTree<Piece>,
    /// Each polygon's envelope, with the polygon's index.
    envelopes: RTree<GeomWithData<Rectangle<[f64; 2]>, u32>>,
}

impl SharedIndex {
    fn build(points: &[[f64; 2]], polygons: &[Vec<Vec<[f64; 2]>>]) -> Self {
        let mut pieces: Vec<Piece> = points
            .iter()
            .map(|&a| Piece {
                a,
                b: a,
                ring: None,
            })
            .collect();
        let mut envelopes = Vec::with_capacity(polygons.len());
        for (pi, rings) in polygons.iter().enumerate() {
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for (ri, ring) in rings.iter().enumerate() {
                for p in ring {
                    lo = [lo[0].min(p[0]), lo[1].min(p[1])];
                    hi = [hi[0].max(p[0]), hi[1].max(p[1])];
                }
                let ring_id = Some((pi as u32, ri as u32));
                pieces.extend(closed_segments(ring).map(|(a, b)| Piece {
                    a,
                    b,
                    ring: ring_id,
                }));
            }
            if lo[0] <= hi[0] {
                envelopes.push(GeomWithData::new(
                    Rectangle::from_corners(lo, hi),
                    pi as u32,
                ));
            }
        }
        Self {
            pieces: RTree::bulk_load(pieces),
            envelopes: RTree::bulk_load(envelopes),
        }
    }

    /// True when `p` is strictly inside a polygon: inside its exterior ring and in none
    /// of its holes, by the winding number of each ring (as geo's point-in-polygon).
    /// Only the ring segments crossing the ray from `p` eastwards are looked at.
    fn inside(&self, p: [f64; 2]) -> bool {
        self.envelopes.locate_all_at_point(&p).any(|env| {
            let polygon = env.data;
            let ray = AABB::from_corners(p, [env.geom().upper()[0], p[1]]);
            let mut winding: Vec<(u32, i32)> = Vec::new();
            for piece in self.pieces.locate_in_envelope_intersecting(&ray) {
                let Some((pi, ri)) = piece.ring else { continue };
                if pi != polygon {
                    continue;
                }
                let w = crossing(piece.a, piece.b, p);
                if w != 0 {
                    match winding.iter_mut().find(|(r, _)| *r == ri) {
                        Some((_, n)) => *n += w,
                        None => winding.push((ri, w)),
                    }
                }
            }
            let of = |ring| winding.iter().find(|(r, _)| *r == ring).map_or(0, |w| w.1);
            of(0) != 0 && winding.iter().all(|&(r, n)| r == 0 || n == 0)
        })
    }

    /// Distance from a polyline to the nearest shared space, 0 inside a polygon (the
    /// first vertex is tested when `test_inside`).
    fn line_distance(&self, line: &[[f64; 2]], test_inside: bool, bound: Option<f64>) -> f64 {
        let Some(&first) = line.first() else {
            return f64::INFINITY;
        };
        if self.pieces.size() == 0 {
            return f64::INFINITY;
        }
        if test_inside && self.inside(first) {
            return 0.0;
        }
        if line.len() == 1 {
            return self.point_distance(first);
        }
        nearest_to_line(&self.pieces, line, bound, |piece, p, q| {
            piece.segment_distance(p, q)
        })
    }

    /// Distance from a point to the nearest shared space, 0 inside a polygon.
    fn point_distance(&self, p: [f64; 2]) -> f64 {
        if self.inside(p) {
            return 0.0;
        }
        // Not `nearest_neighbor`: its min-max pruning compares our segment distances with
        // envelope corner distances computed another way, and a last-bit difference can
        // drop the nearest piece. The iterator prunes by envelope distance only.
        self.pieces
            .nearest_neighbor_iter(&p)
            .next()
            .map_or(f64::INFINITY, |piece| piece.point_distance(p))
    }
}

/// Up to this many items [`nearest_to_line`] measures them all.
const SCAN_UP_TO: usize = 32;

/// The minimum of `dist(item, segment)` over the items of `tree` and the segments of
/// `line` (two vertices or more), measuring only the items that can be nearest: the
/// nearest neighbours of the vertices bound the answer, and each segment descends only
/// into the tree nodes whose envelope lies within the best distance found so far of
/// the segment (a capsule around it, not a box: a box of that half-width would take in
/// most of a large ring seen from afar).
fn nearest_to_line<T>(
    tree: &RTree<T>,
    line: &[[f64; 2]],
    known_bound: Option<f64>,
    dist: impl Fn(&T, [f64; 2], [f64; 2]) -> f64,
) -> f64
where
    T: RTreeObject<Envelope = AABB<[f64; 2]>> + PointDistance,
{
    // A few items (Milan's 15 points): a plain scan beats the tree searches.
    if tree.size() <= SCAN_UP_TO {
        let mut best = f64::INFINITY;
        for item in tree.iter() {
            for w in line.windows(2) {
                best = best.min(dist(item, w[0], w[1]));
            }
        }
        return best;
    }
    // `nearest_neighbor` may, by a rounding difference, answer a slightly farther item
    // (see `SharedIndex::point_distance`): that loosens the bound, it does not break it.
    let bound = known_bound.unwrap_or_else(|| {
        line.iter()
            .filter_map(|v| tree.nearest_neighbor(v).map(|t| t.distance_2(v).sqrt()))
            .fold(f64::INFINITY, f64::min)
    });
    let mut best = f64::INFINITY;
    // The threshold only prunes; a little slack keeps rounding from pruning the nearest.
    let slack = |d: f64| d * (1.0 + 1e-9) + 1e-9;
    let threshold = Cell::new(slack(bound));
    for w in line.windows(2) {
        let near = Capsule {
            p: w[0],
            q: w[1],
            radius: &threshold,
        };
        for item in tree.locate_with_selection_function(near) {
            let d = dist(item, w[0], w[1]);
            if d < best {
                best = d;
                threshold.set(slack(best.min(bound)));
            }
        }
        if best == 0.0 {
            break;
        }
    }
    best
}

/// Selects the tree nodes whose envelope is within `radius` (read as the search goes,
/// so it can shrink) of segment `p`-`q`.
struct Capsule<'a> {
    p: [f64; 2],
    q: [f64; 2],
    radius: &'a Cell<f64>,
}

impl Capsule<'_> {
    /// The cheap test first: the box around the segment grown by the radius.
    fn in_box(&self, e: &AABB<[f64; 2]>, r: f64) -> bool {
        let (lo, hi) = (e.lower(), e.upper());
        lo[0] <= self.p[0].max(self.q[0]) + r
            && hi[0] >= self.p[0].min(self.q[0]) - r
            && lo[1] <= self.p[1].max(self.q[1]) + r
            && hi[1] >= self.p[1].min(self.q[1]) - r
    }
}

impl<T: RTreeObject<Envelope = AABB<[f64; 2]>>> SelectionFunction<T> for Capsule<'_> {
    fn should_unpack_parent(&self, envelope: &AABB<[f64; 2]>) -> bool {
        let r = self.radius.get();
        self.in_box(envelope, r) && box_segment_distance(envelope, self.p, self.q) <= r
    }

    fn should_unpack_leaf(&self, leaf: &T) -> bool {
        // A leaf's exact distance costs about what the capsule test would.
        self.in_box(&leaf.envelope(), self.radius.get())
    }
}

/// Distance from segment `p`-`q` to a box: 0 when they meet. Two disjoint convex shapes
/// are nearest at a vertex of one of them, so apart from the crossing test this is the
/// segment's ends to the box and the box's corners to the segment.
fn box_segment_distance(b: &AABB<[f64; 2]>, p: [f64; 2], q: [f64; 2]) -> f64 {
    let (lo, hi) = (b.lower(), b.upper());
    if segment_meets_box(lo, hi, p, q) {
        return 0.0;
    }
    let to_box = |x: [f64; 2]| {
        let dx = (lo[0] - x[0]).max(x[0] - hi[0]).max(0.0);
        let dy = (lo[1] - x[1]).max(x[1] - hi[1]).max(0.0);
        (dx * dx + dy * dy).sqrt()
    };
    [lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]]
        .into_iter()
        .map(|c| point_segment_distance(c, p, q))
        .fold(to_box(p).min(to_box(q)), f64::min)
}

/// True when segment `p`-`q` has a point in the closed box `lo`-`hi` (Liang-Barsky clipping).
fn segment_meets_box(lo: [f64; 2], hi: [f64; 2], p: [f64; 2], q: [f64; 2]) -> bool {
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for axis in 0..2 {
        let d = q[axis] - p[axis];
        if d == 0.0 {
            if p[axis] < lo[axis] || p[axis] > hi[axis] {
                return false;
            }
            continue;
        }
        let (mut a, mut b) = ((lo[axis] - p[axis]) / d, (hi[axis] - p[axis]) / d);
        if a > b {
            std::mem::swap(&mut a, &mut b);
        }
        t0 = t0.max(a);
        t1 = t1.min(b);
        if t0 > t1 {
            return false;
        }
    }
    true
}

/// The segments of a ring, closed as geo closes it (last vertex back to the first).
fn closed_segments(ring: &[[f64; 2]]) -> impl Iterator<Item = ([f64; 2], [f64; 2])> + '_ {
    let closing = match (ring.first(), ring.last()) {
        (Some(&f), Some(&l)) if ring.len() > 1 && f != l => Some((l, f)),
        _ => None,
    };
    ring.windows(2).map(|w| (w[0], w[1])).chain(closing)
}

/// `(b - a) x (p - a)`: positive when `p` is left of `a -> b`.
fn cross(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// The winding-number contribution of ring segment `a -> b` for point `p`: +1 for an
/// upward crossing of the eastward ray from `p`, -1 for a downward one (geo's rules).
fn crossing(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> i32 {
    if a[1] <= p[1] {
        if b[1] > p[1] && cross(a, b, p) > 0.0 {
            return 1;
        }
    } else if b[1] <= p[1] && cross(a, b, p) < 0.0 {
        return -1;
    }
    0
}

/// True when segments `a`-`b` and `c`-`d` share a point.
fn segments_intersect(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    let on = |p: [f64; 2], q: [f64; 2], x: [f64; 2]| {
        p[0].min(q[0]) <= x[0]
            && x[0] <= p[0].max(q[0])
            && p[1].min(q[1]) <= x[1]
            && x[1] <= p[1].max(q[1])
    };
    ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
        || (d1 == 0.0 && on(c, d, a))
        || (d2 == 0.0 && on(c, d, b))
        || (d3 == 0.0 && on(a, b, c))
        || (d4 == 0.0 && on(a, b, d))
}

/// Distance between segments `a`-`b` and `c`-`d`: 0 when they meet, else the nearest
/// endpoint-to-segment distance.
fn segment_segment_distance(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> f64 {
    if segments_intersect(a, b, c, d) {
        return 0.0;
    }
    point_segment_distance(a, c, d)
        .min(point_segment_distance(b, c, d))
        .min(point_segment_distance(c, a, b))
        .min(point_segment_distance(d, a, b))
}

impl ProjectedZones {
    /// Projects `zones` into `frame`.
    pub fn new(zones: &Zones, frame: &LocalFrame) -> Self {
        let mut out = ProjectedZones {
            shared_points: Vec::new(),
            shared_polygons: Vec::new(),
            intersections: Vec::new(),
            shared_index: OnceLock::new(),
            intersection_index: OnceLock::new(),
        };
        for z in &zones.zones {
            match (&z.shape, z.kind) {
                (ZoneShape::Point(p), ZoneKind::SharedSpace) => {
                    out.shared_points.push(frame.project(*p))
                }
                (ZoneShape::Point(p), ZoneKind::Intersection) => {
                    out.intersections.push(frame.project(*p))
                }
                (ZoneShape::Polygon(rings), ZoneKind::SharedSpace) => {
                    out.shared_polygons.push(
                        rings
                            .iter()
                            .map(|r| r.iter().map(|p| frame.project(*p)).collect())
                            .collect(),
                    );
                }
                _ => {}
            }
        }
        out
    }

    fn shared(&self) -> &SharedIndex {
        self.shared_index
            .get_or_init(|| SharedIndex::build(&self.shared_points, &self.shared_polygons))
    }

    fn intersection_tree(&self) -> &RTree<GeomWithData<[f64; 2], usize>> {
        self.intersection_index.get_or_init(|| {
            RTree::bulk_load(
                self.intersections
                    .iter()
                    .enumerate()
                    .map(|(i, &p)| GeomWithData::new(p, i))
                    .collect(),
            )
        })
    }

    /// Distances from an edge to the nearest zones.
    pub fn distances(&self, edge: &Edge, frame: &LocalFrame) -> ZoneDistances {
        let line: Vec<[f64; 2]> = edge.geometry.iter().map(|p| frame.project(*p)).collect();
        self.line_distances(&line)
    }

    /// [`ProjectedZones::distances`] of an edge whose first vertex's distances are
    /// known (its source node's [`ProjectedZones::point_distances`], in this frame or one
    /// within a fraction of a per cent of it), with its last vertex's when known: the
    /// containment test is skipped when the first vertex is outside every polygon, and
    /// the ends bound the search instead of nearest-neighbour searches from every vertex.
    pub fn distances_knowing_ends(
        &self,
        edge: &Edge,
        frame: &LocalFrame,
        first: ZoneDistances,
        last: Option<ZoneDistances>,
    ) -> ZoneDistances {
        let line: Vec<[f64; 2]> = edge.geometry.iter().map(|p| frame.project(*p)).collect();
        self.line_distances_knowing_ends(&line, first, last)
    }

    /// [`ProjectedZones::distances_knowing_ends`] of a line already projected (metres).
    pub(crate) fn line_distances_knowing_ends(
        &self,
        line: &[[f64; 2]],
        first: ZoneDistances,
        last: Option<ZoneDistances>,
    ) -> ZoneDistances {
        if first.shared_space_m == 0.0 {
            // Inside a polygon or on its outline: 0 either way.
            let intersection_m = self.line_distances(line).intersection_m;
            return ZoneDistances {
                shared_space_m: 0.0,
                intersection_m,
            };
        }
        // The ends' distances bound the line's; the slack covers the frames' difference.
        let bound = |a: f64, b: Option<f64>| {
            let d = b.map_or(a, |b| a.min(b));
            d.is_finite().then_some(d * (1.0 + 2e-3) + 1e-6)
        };
        self.line_distances_with(
            line,
            false,
            bound(first.shared_space_m, last.map(|l| l.shared_space_m)),
            bound(first.intersection_m, last.map(|l| l.intersection_m)),
        )
    }

    /// Distances from a polyline in the frame to the nearest zones.
    /// [`ProjectedZones::distances`] of a line already projected (metres).
    pub(crate) fn line_distances(&self, line: &[[f64; 2]]) -> ZoneDistances {
        self.line_distances_with(line, true, None, None)
    }

    /// `test_inside`: whether the first vertex may be inside a polygon. The bounds, when
    /// given, are at least the distances sought.
    fn line_distances_with(
        &self,
        line: &[[f64; 2]],
        test_inside: bool,
        shared_bound: Option<f64>,
        intersection_bound: Option<f64>,
    ) -> ZoneDistances {
        let tree = self.intersection_tree();
        let intersection_m = match line {
            _ if tree.size() == 0 => f64::INFINITY,
            [] => f64::INFINITY,
            [only] => tree
                .nearest_neighbor(only)
                .map_or(f64::INFINITY, |p| point_polyline_distance(*p.geom(), line)),
            _ => nearest_to_line(tree, line, intersection_bound, |p, a, b| {
                point_segment_distance(*p.geom(), a, b)
            }),
        };
        ZoneDistances {
            shared_space_m: self.shared().line_distance(line, test_inside, shared_bound),
            intersection_m,
        }
    }

    /// Distances from a point to the nearest zones, with the semantics of
    /// [`ProjectedZones::distances`] (0 inside a polygon, the hole's outline inside a hole).
    pub fn point_distances(&self, p: LonLat, frame: &LocalFrame) -> ZoneDistances {
        self.xy_distances(frame.project(p))
    }

    /// Distance from a projected point to the nearest shared space, 0 inside a polygon.
    pub(crate) fn shared_space_at(&self, p: [f64; 2]) -> f64 {
        self.shared().point_distance(p)
    }

    fn xy_distances(&self, p: [f64; 2]) -> ZoneDistances {
        ZoneDistances {
            shared_space_m: self.shared().point_distance(p),
            intersection_m: self
                .intersection_tree()
                .nearest_neighbor(&p)
                .map_or(f64::INFINITY, |q| point_polyline_distance(*q.geom(), &[p])),
        }
    }

    /// The intersection points within `radius_m` of an edge, by index.
    pub fn intersections_near(&self, edge: &Edge, frame: &LocalFrame, radius_m: f64) -> Vec<usize> {
        let line: Vec<[f64; 2]> = edge.geometry.iter().map(|p| frame.project(*p)).collect();
        self.intersections_near_line(&line, radius_m)
    }

    fn intersections_near_line(&self, line: &[[f64; 2]], radius_m: f64) -> Vec<usize> {
        if line.is_empty() || radius_m.is_nan() || radius_m <= 0.0 {
            return Vec::new();
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in line {
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        }
        let env = AABB::from_corners(
            [lo[0] - radius_m, lo[1] - radius_m],
            [hi[0] + radius_m, hi[1] + radius_m],
        );
        let mut near: Vec<usize> = self
            .intersection_tree()
            .locate_in_envelope_intersecting(&env)
            .filter(|p| point_polyline_distance(*p.geom(), line) < radius_m)
            .map(|p| p.data)
            .collect();
        near.sort_unstable();
        near
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::zones::{Zone, ZoneSource};
    use proptest::prelude::*;

    /// The scan over every zone that [`ProjectedZones`] replaced, kept as the reference.
    struct BruteZones {
        shared_points: Vec<[f64; 2]>,
        shared_polygons: Vec<geo::Polygon<f64>>,
        intersections: Vec<[f64; 2]>,
    }

    impl BruteZones {
        fn new(zones: &Zones, frame: &LocalFrame) -> Self {
            let mut out = BruteZones {
                shared_points: Vec::new(),
                shared_polygons: Vec::new(),
                intersections: Vec::new(),
            };
            for z in &zones.zones {
                match (&z.shape, z.kind) {
                    (ZoneShape::Point(p), ZoneKind::SharedSpace) => {
                        out.shared_points.push(frame.project(*p))
                    }
                    (ZoneShape::Point(p), ZoneKind::Intersection) => {
                        out.intersections.push(frame.project(*p))
                    }
                    (ZoneShape::Polygon(rings), ZoneKind::SharedSpace) => {
                        out.shared_polygons.push(frame.project_polygon(rings));
                    }
                    _ => {}
                }
            }
            out
        }

        fn line_distances(&self, line: &[[f64; 2]]) -> ZoneDistances {
            let nearest = |pts: &[[f64; 2]]| {
                pts.iter()
                    .map(|p| point_polyline_distance(*p, line))
                    .fold(f64::INFINITY, f64::min)
            };
            let mut shared = nearest(&self.shared_points);
            if !self.shared_polygons.is_empty() {
                use geo::{Distance, Euclidean};
                let ls = geo::LineString::from(
                    line.iter()
                        .map(|&[x, y]| geo::coord! { x: x, y: y })
                        .collect::<Vec<_>>(),
                );
                for poly in &self.shared_polygons {
                    shared = shared.min(Euclidean.distance(&ls, poly));
                }
            }
            ZoneDistances {
                shared_space_m: shared,
                intersection_m: nearest(&self.intersections),
            }
        }

        fn xy_distances(&self, p: [f64; 2]) -> ZoneDistances {
            use geo::{Distance, Euclidean};
            let near = |pts: &[[f64; 2]]| {
                pts.iter()
                    .map(|q| point_polyline_distance(*q, &[p]))
                    .fold(f64::INFINITY, f64::min)
            };
            let point = geo::Point::new(p[0], p[1]);
            ZoneDistances {
                shared_space_m: self
                    .shared_polygons
                    .iter()
                    .map(|poly| Euclidean.distance(&point, poly))
                    .fold(near(&self.shared_points), f64::min),
                intersection_m: near(&self.intersections),
            }
        }

        fn intersections_near_line(&self, line: &[[f64; 2]], radius_m: f64) -> Vec<usize> {
            (0..self.intersections.len())
                .filter(|&i| point_polyline_distance(self.intersections[i], line) < radius_m)
                .collect()
        }
    }

    fn porto() -> LocalFrame {
        LocalFrame::new(LonLat::new(-8.61, 41.15))
    }

    /// A star-shaped ring around `c`: `n` vertices at jittered, evenly spaced angles,
    /// radii in `[r / 2, r]`; with n >= 5 it holds the disk of radius `r / 4` around `c`.
    fn star(c: [f64; 2], r: f64, jitter: &[(f64, f64)]) -> Vec<[f64; 2]> {
        let n = jitter.len() as f64;
        let mut ring: Vec<[f64; 2]> = jitter
            .iter()
            .enumerate()
            .map(|(i, &(ja, jr))| {
                let a = (i as f64 + 0.3 * ja) * std::f64::consts::TAU / n;
                let rr = r * (0.5 + 0.5 * jr);
                [c[0] + rr * a.cos(), c[1] + rr * a.sin()]
            })
            .collect();
        ring.push(ring[0]);
        ring
    }

    #[derive(Debug, Clone)]
    struct PolySpec {
        c: [f64; 2],
        r: f64,
        outer: Vec<(f64, f64)>,
        holes: usize,
        hole: Vec<(f64, f64)>,
    }

    impl PolySpec {
        /// Exterior ring, then 0 to 2 holes inside the `r / 4` disk.
        fn rings(&self) -> Vec<Vec<[f64; 2]>> {
            let mut rings = vec![star(self.c, self.r, &self.outer)];
            let h = |dx: f64, hr: f64| star([self.c[0] + dx, self.c[1]], hr, &self.hole);
            match self.holes {
                1 => rings.push(h(0.0, 0.2 * self.r)),
                2 => {
                    rings.push(h(-0.12 * self.r, 0.1 * self.r));
                    rings.push(h(0.12 * self.r, 0.1 * self.r));
                }
                _ => {}
            }
            rings
        }
    }

    fn unit() -> impl Strategy<Value = (f64, f64)> {
        (-1.0..1.0f64, 0.0..1.0f64)
    }

    fn poly_spec() -> impl Strategy<Value = PolySpec> {
        (
            (-400.0..400.0f64, -400.0..400.0f64),
            10.0..250.0f64,
            prop::collection::vec(unit(), 5..14),
            0..3usize,
            prop::collection::vec(unit(), 5..9),
        )
            .prop_map(|((x, y), r, outer, holes, hole)| PolySpec {
                c: [x, y],
                r,
                outer,
                holes,
                hole,
            })
    }

    fn xy() -> impl Strategy<Value = [f64; 2]> {
        (-600.0..600.0f64, -600.0..600.0f64).prop_map(|(x, y)| [x, y])
    }

    /// A polyline of 1 to 5 vertices as steps from its start.
    fn shape() -> impl Strategy<Value = Vec<[f64; 2]>> {
        prop::collection::vec((-120.0..120.0f64, -120.0..120.0f64), 0..5).prop_map(|steps| {
            let mut at = [0.0, 0.0];
            let mut line = vec![at];
            for (dx, dy) in steps {
                at = [at[0] + dx, at[1] + dy];
                line.push(at);
            }
            line
        })
    }

    fn close(a: f64, b: f64) -> bool {
        a == b || (a - b).abs() <= 1e-9
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// The indexed distances equal the scan over every zone: points, polygons with
        /// holes, edges crossing, inside (in the body or a hole) and outside polygons,
        /// and edges through zone vertices and points.
        #[test]
        fn indexed_distances_equal_brute_force(
            points in prop::collection::vec(xy(), 0..6),
            polys in prop::collection::vec(poly_spec(), 0..4),
            inters in prop::collection::vec(xy(), 0..6),
            starts in prop::collection::vec(xy(), 1..6),
            shapes in prop::collection::vec(shape(), 1..5),
            radius in 1.0..300.0f64,
        ) {
            let frame = porto();
            let mut zones = Vec::new();
            let mut zone = |kind, shape| zones.push(Zone { kind, name: None, shape });
            let ll = |p: [f64; 2]| frame.unproject(p);
            for (i, &p) in points.iter().enumerate() {
                zone(ZoneKind::SharedSpace, ZoneShape::Point(ll(p)));
                if i == 0 {
                    // Coincident zones.
                    zone(ZoneKind::SharedSpace, ZoneShape::Point(ll(p)));
                }
            }
            for p in &polys {
                let rings = p.rings().iter().map(|r| r.iter().map(|&q| ll(q)).collect()).collect();
                zone(ZoneKind::SharedSpace, ZoneShape::Polygon(rings));
            }
            for &p in &inters {
                zone(ZoneKind::Intersection, ZoneShape::Point(ll(p)));
                zone(ZoneKind::ChargingStation, ZoneShape::Point(ll(p)));
            }
            let zones = Zones {
                zones,
                source: ZoneSource::Request,
                report: None,
            };
            let indexed = ProjectedZones::new(&zones, &frame);
            let brute = BruteZones::new(&zones, &frame);

            // Where edges start: random points, polygon centres (in a hole or the body),
            // between holes, polygon vertices and zone points.
            let mut origins = starts.clone();
            for p in &polys {
                origins.push(p.c);
                origins.push([p.c[0], p.c[1] + 0.22 * p.r]);
                origins.push([p.c[0] + 0.12 * p.r, p.c[1]]);
                let rings = p.rings();
                origins.push(rings[0][0]);
                origins.push(rings.last().expect("a ring")[2]);
            }
            origins.extend(points.iter().copied());
            origins.extend(inters.iter().copied());
            let mut lines: Vec<Vec<[f64; 2]>> = Vec::new();
            for o in &origins {
                for s in &shapes {
                    lines.push(s.iter().map(|d| [o[0] + d[0], o[1] + d[1]]).collect());
                    // Scaled down: stays inside a hole or the body.
                    lines.push(s.iter().map(|d| [o[0] + d[0] * 0.01, o[1] + d[1] * 0.01]).collect());
                }
            }
            for p in &polys {
                // Along the outline: from vertex to vertex, and a vertex repeated.
                let r = &p.rings()[0];
                lines.push(vec![r[0], r[2]]);
                lines.push(vec![r[1], r[1], r[3]]);
            }
            for line in &lines {
                // Only where geo can answer (it panics on one-vertex lines).
                if line.len() < 2 {
                    continue;
                }
                let (a, b) = (indexed.line_distances(line), brute.line_distances(line));
                prop_assert!(close(a.shared_space_m, b.shared_space_m), "{line:?}: {a:?} vs {b:?}");
                prop_assert_eq!(a.intersection_m, b.intersection_m);
                // Knowing the ends' distances (as the zone field does) changes nothing.
                let ends = (indexed.xy_distances(line[0]), indexed.xy_distances(line[line.len() - 1]));
                for last in [None, Some(ends.1)] {
                    let k = indexed.line_distances_knowing_ends(line, ends.0, last);
                    prop_assert!(close(k.shared_space_m, b.shared_space_m), "{line:?}: {k:?} vs {b:?}");
                    prop_assert!(close(k.intersection_m, b.intersection_m), "{line:?}: {k:?} vs {b:?}");
                }
                prop_assert_eq!(
                    indexed.intersections_near_line(line, radius),
                    brute.intersections_near_line(line, radius)
                );
                for &v in line {
                    let (a, b) = (indexed.xy_distances(v), brute.xy_distances(v));
                    prop_assert!(close(a.shared_space_m, b.shared_space_m), "{v:?}: {a:?} vs {b:?}");
                    prop_assert_eq!(a.intersection_m, b.intersection_m);
                }
            }
        }
    }

    #[test]
    fn no_zones_of_a_kind_is_infinitely_far() {
        let frame = porto();
        let empty = ProjectedZones::new(&Zones::empty(ZoneSource::Request), &frame);
        let line = [[0.0, 0.0], [10.0, 0.0]];
        let d = empty.line_distances(&line);
        assert_eq!(d.shared_space_m, f64::INFINITY);
        assert_eq!(d.intersection_m, f64::INFINITY);
        assert_eq!(empty.xy_distances([0.0, 0.0]), d);
        assert!(empty.intersections_near_line(&line, 100.0).is_empty());
    }

    #[test]
    fn inside_a_polygon_is_zero_and_inside_a_hole_is_the_hole_outline() {
        let frame = porto();
        let square = |h: f64| {
            vec![[-h, -h], [h, -h], [h, h], [-h, h], [-h, -h]]
                .into_iter()
                .map(|p| frame.unproject(p))
                .collect::<Vec<_>>()
        };
        let zones = Zones {
            zones: vec![Zone {
                kind: ZoneKind::SharedSpace,
                name: None,
                shape: ZoneShape::Polygon(vec![square(100.0), square(10.0)]),
            }],
            source: ZoneSource::Request,
            report: None,
        };
        let z = ProjectedZones::new(&zones, &frame);
        let d = |line: &[[f64; 2]]| z.line_distances(line).shared_space_m;
        assert_eq!(d(&[[50.0, 50.0], [60.0, 50.0]]), 0.0);
        assert!((d(&[[0.0, 0.0], [2.0, 0.0]]) - 8.0).abs() < 1e-6);
        assert!((d(&[[150.0, 0.0], [150.0, 10.0]]) - 50.0).abs() < 1e-6);
        assert!((z.xy_distances([0.0, 1.0]).shared_space_m - 9.0).abs() < 1e-6);
        assert_eq!(z.xy_distances([-50.0, 70.0]).shared_space_m, 0.0);
        assert!((z.xy_distances([0.0, -130.0]).shared_space_m - 30.0).abs() < 1e-6);
    }

    #[test]
    fn bands_follow_table1_column2() {
        let p = HazardParams::study();
        assert_eq!(p.haz_at(0.0, p.band_m), 0.20);
        assert_eq!(p.haz_at(99.9, p.band_m), 0.20);
        assert_eq!(p.haz_at(100.0, p.band_m), 0.16);
        assert_eq!(p.haz_at(250.0, p.band_m), 0.12);
        assert_eq!(p.haz_at(300.0, p.band_m), 0.0);
        assert_eq!(p.pa_at(99.0), 0.08);
        assert_eq!(p.pa_at(100.0), 0.0);
        assert_eq!(HazardParams::preset("table1-col1").unwrap().bc_max, 0.15);
        assert_eq!(HazardParams::preset("study"), HazardParams::table1(2));
        assert!(HazardParams::preset("col4").is_none());
        // The study's bands do not adapt, whatever the zones.
        let dense = [(0.0, 50.0), (5.0, 50.0)];
        assert_eq!(adaptive_band_m(&p, dense.into_iter()), 100.0);
    }

    #[test]
    fn exposure_costing_charges_inside_above_the_first_band_and_main_roads_by_class() {
        use crate::highway::HighwayClass;
        let p = HazardParams::exposure();
        assert!(p.validate().is_ok());
        assert_eq!(p.haz_at(0.0, 20.0), p.inside);
        assert_eq!(p.haz_at(5.0, 20.0), p.haz[0]);
        assert_eq!(p.haz_at(25.0, 20.0), p.haz[1]);
        assert_eq!(p.haz_at(60.0, 20.0), 0.0);
        assert!(p.main_road_at(HighwayClass::Tertiary) > 0.0);
        assert_eq!(p.main_road_at(HighwayClass::MinorRoad), 0.0);
        // Per metre: a 200 m edge pays twice what a 100 m edge with the same score pays.
        assert_eq!(
            p.penalty_m(0.5, 200.0, 1000.0, true),
            2.0 * p.penalty_m(0.5, 100.0, 1000.0, true)
        );
        // Every edge inside: the band cannot narrow below MIN_BAND_M.
        let inside = [(0.0, 50.0), (0.0, 50.0)];
        assert_eq!(adaptive_band_m(&p, inside.into_iter()), MIN_BAND_M);
    }

    #[test]
    fn validation_rejects_nan_and_negative() {
        let mut p = HazardParams::default();
        p.haz[1] = f64::NAN;
        assert!(p.validate().is_err());
        let p = HazardParams {
            pa: -0.1,
            ..HazardParams::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "pa");
    }
}
