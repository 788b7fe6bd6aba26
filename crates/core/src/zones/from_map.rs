//! Zones derived from the map's own tags, as a city office would list them.
//!
//! The study (Mishra, Rajendran, Har) knows two kinds of unavailability of a PMD's road
//! type: *meso-unavailability*, a shared space spanning an area or zone, and
//! *micro-unavailability*, a specific intersection (or road) without the PMD's lane. It also
//! routes to charging stations when the battery runs low. From an OSM extract:
//!
//! **Shared spaces** (meso). Every `highway=pedestrian` way or area, `area:highway=pedestrian`,
//! `place=square` and `amenity=marketplace` is a member. Members that share a node or come
//! within [`MERGE_M`] of each other belong to one precinct (single linkage), and a precinct
//! is one zone: the union of its members buffered by half that distance (streets become
//! ribbons, areas grow by [`MERGE_M`]/2, square nodes become discs), simplified to
//! [`SIMPLIFY_M`]. A precinct of 300 short ways is one polygon. Its name is a member square's
//! name, else its members' most frequent name; its tag is its members' most frequent tag.
//!
//! **Intersections** (micro). A *main junction node* is a node where roads (vehicle
//! `highway` classes) meet with at least three arms and at least one arm is a main road
//! ([`HighwayClass::is_main_road`]: trunk, primary, secondary, tertiary and their links).
//! - *Signalised junctions*: each `highway=traffic_signals` node on a road marks the main
//!   junction node nearest to it within [`SIGNAL_M`] (signals stand on the approaches);
//!   signals with none (mid-block pedestrian lights, signals on minor roads only) are left
//!   out. Marked junction nodes within [`CLUSTER_M`] of each other are one junction (a dual
//!   carriageway crossing has two to four nodes), one zone at their mean.
//! - *Roundabouts*: ways tagged `junction=roundabout|circular` sharing nodes form one ring,
//!   one zone at the mean of its nodes, when a main road is part of it or meets it. Signal
//!   junctions within the ring's radius plus [`SIGNAL_M`] belong to the roundabout.
//! - *Dedicated PMD provision* takes a junction out, as the study counts only intersections
//!   *without* the PMD's lane: a cycle crossing within [`PROVISION_M`] of it (a node tagged
//!   `crossing=*`/`highway=crossing` with `bicycle=yes|designated`, `crossing=toucan`, a
//!   way tagged `cycleway=crossing` or a `footway|path=crossing` with `bicycle=yes|designated`,
//!   or a `highway=cycleway` crossing one of its roads at a shared node), or a cycle lane or
//!   track through it: at least two arms that the graph's lane test
//!   ([`crate::Profile::has_lane`]) accepts (a `highway=cycleway` arm counts); for a
//!   roundabout, a lane on the ring itself.
//!
//! **Charging stations**. Nodes and outlines (at their vertex mean) tagged
//! `amenity=charging_station`, and the rare `amenity=bicycle_charging(_station)`. OSM says
//! which vehicles a station serves with `bicycle=*`, `scooter=*`, `motorcar=*`, … = yes, and
//! sockets with `socket:*`. Kept: stations for bicycles or scooters, stations with a
//! household socket (`socket:schuko`, `socket:typee`, `socket:bs1363`, …), and stations that
//! name no vehicle. Left out: stations that name only cars, trucks or buses.
//!
//! Coordinates are rounded to 1e-7 degrees, so that the written GeoJSON reads back equal.
//! [`zones_from_map`](crate::zones::zones_from_map) returns the zones with a
//! [`MapZonesReport`]: how many zones each tag produced and what was left out, and why.

use crate::geometry::{LocalFrame, LonLat};
use crate::highway::HighwayClass;
use crate::ids::OsmNodeId;
use crate::osm::{OsmData, charging_tag};
use crate::profile::{Profile, TagLookup};
use crate::zones::{Zone, ZoneKind, ZoneShape, ZoneSource, Zones};
use geo::{Buffer, Distance, Euclidean, Simplify};
use rstar::primitives::{GeomWithData, Rectangle};
use rstar::{AABB, RTree};
use rustc_hash::FxHashMap as HashMap;
use serde::Serialize;
use std::collections::BTreeMap;

/// Shared-space members nearer than this (metres) join one precinct.
pub const MERGE_M: f64 = 20.0;
/// Tolerance (metres) of the simplified precinct outline.
pub const SIMPLIFY_M: f64 = 1.0;
/// A signal marks the nearest main junction node within this many metres.
pub const SIGNAL_M: f64 = 30.0;
/// Signalised junction nodes within this many metres are one junction.
pub const CLUSTER_M: f64 = 35.0;
/// A cycle crossing within this many metres of a junction node is a PMD provision.
pub const PROVISION_M: f64 = 30.0;

/// Keys whose `yes` says a charging station serves bicycles or scooters.
const PMD_VEHICLES: &[&str] = &["bicycle", "scooter", "electric_scooter", "pmd", "moped"];
/// Keys whose `yes` says a charging station serves cars, trucks or buses.
const CAR_VEHICLES: &[&str] = &["motorcar", "motor_vehicle", "car", "truck", "hgv", "bus"];
/// Household sockets a PMD charger plugs into.
const HOUSEHOLD_SOCKETS: &[&str] = &[
    "socket:schuko",
    "socket:typee",
    "socket:type_e",
    "socket:typef",
    "socket:bs1363",
    "socket:nema_5_15",
    "socket:nema_5_20",
    "socket:as3112",
    "socket:cee_blue",
];

/// How many zones one tag produced.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct TagCount {
    /// The zone kind.
    pub kind: ZoneKind,
    /// The tag, e.g. `highway=traffic_signals`.
    pub tag: String,
    /// Zones produced.
    pub zones: usize,
    /// Map objects read: signal nodes, roundabout rings, shared-space members, stations.
    pub objects: usize,
    /// Objects or candidates left out, by reason.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub left_out: BTreeMap<String, usize>,
}

/// What [`zones_from_map`](crate::zones::zones_from_map) derived, by tag.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Default)]
pub struct MapZonesReport {
    /// One row per tag that produced or could have produced zones.
    pub by_tag: Vec<TagCount>,
    /// The tag of each zone, in zone order (written to GeoJSON as `properties.tag`).
    #[serde(skip)]
    pub zone_tags: Vec<String>,
}

impl MapZonesReport {
    fn row(&mut self, kind: ZoneKind, tag: &str) -> &mut TagCount {
        let i = match self
            .by_tag
            .iter()
            .position(|r| r.kind == kind && r.tag == tag)
        {
            Some(i) => i,
            None => {
                self.by_tag.push(TagCount {
                    kind,
                    tag: tag.to_string(),
                    zones: 0,
                    objects: 0,
                    left_out: BTreeMap::new(),
                });
                self.by_tag.len() - 1
            }
        };
        &mut self.by_tag[i]
    }

    fn leave_out(&mut self, kind: ZoneKind, tag: &str, reason: &str) {
        *self
            .row(kind, tag)
            .left_out
            .entry(reason.to_string())
            .or_default() += 1;
    }
}

impl std::fmt::Display for MapZonesReport {
    /// One line per tag: `intersection  highway=traffic_signals: 120 zones from 410 objects (left out: ...)`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for r in &self.by_tag {
            let kind = match r.kind {
                ZoneKind::SharedSpace => "shared_space",
                ZoneKind::Intersection => "intersection",
                ZoneKind::ChargingStation => "charging_station",
            };
            write!(
                f,
                "  {kind:<16} {:<48} {:>5} zones from {:>6} objects",
                r.tag, r.zones, r.objects
            )?;
            if !r.left_out.is_empty() {
                let parts: Vec<String> =
                    r.left_out.iter().map(|(k, v)| format!("{v} {k}")).collect();
                write!(f, " (left out: {})", parts.join(", "))?;
            }
            writeln!(f)?;
        }
        Ok(())
    }
}

/// Disjoint sets with path halving.
struct UnionFind(Vec<usize>);

impl UnionFind {
    fn new(n: usize) -> Self {
        Self((0..n).collect())
    }
    fn find(&mut self, mut i: usize) -> usize {
        while self.0[i] != i {
            self.0[i] = self.0[self.0[i]];
            i = self.0[i];
        }
        i
    }
    fn union(&mut self, a: usize, b: usize) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.0[a.max(b)] = a.min(b);
        }
    }
    /// Groups of indices, each sorted, ordered by their smallest index.
    fn groups(&mut self) -> Vec<Vec<usize>> {
        let mut by_root: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        for i in 0..self.0.len() {
            let r = self.find(i);
            by_root.entry(r).or_default().push(i);
        }
        by_root.into_values().collect()
    }
}

/// Points in local metres, indexed for radius queries.
struct PointIndex(RTree<GeomWithData<[f64; 2], usize>>);

impl PointIndex {
    fn new(points: impl IntoIterator<Item = [f64; 2]>) -> Self {
        Self(RTree::bulk_load(
            points
                .into_iter()
                .enumerate()
                .map(|(i, p)| GeomWithData::new(p, i))
                .collect(),
        ))
    }
    fn within(&self, p: [f64; 2], r: f64) -> impl Iterator<Item = usize> + '_ {
        self.0.locate_within_distance(p, r * r).map(|g| g.data)
    }
    fn any_within(&self, p: [f64; 2], r: f64) -> bool {
        self.within(p, r).next().is_some()
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn mean(points: &[[f64; 2]]) -> [f64; 2] {
    let n = points.len().max(1) as f64;
    [
        points.iter().map(|p| p[0]).sum::<f64>() / n,
        points.iter().map(|p| p[1]).sum::<f64>() / n,
    ]
}

fn is_yes(tags: &dyn TagLookup, key: &str) -> bool {
    matches!(tags.tag(key), Some("yes" | "designated"))
}

/// What the roads say about one node.
#[derive(Debug, Default, Clone, Copy)]
struct NodeInfo {
    /// Road arms at the node (2 where a way passes through, 1 where it ends).
    arms: u8,
    /// A main road is one of them.
    main: bool,
    /// Arms (roads or cycleways) with a cycle lane or track.
    lane_arms: u8,
    /// A `highway=cycleway` uses the node.
    cycleway: bool,
}

/// Derives all zones and the report (see the module doc for the rules).
pub fn derive(data: &OsmData) -> Zones {
    let mut bbox = crate::geometry::BBox::EMPTY;
    for w in &data.ways {
        if let Some(p) = w.nodes.first().and_then(|n| data.nodes.get(n)) {
            bbox.extend(*p);
        }
    }
    let frame = LocalFrame::new(bbox.center());
    let mut report = MapZonesReport::default();
    let mut zones = Vec::new();
    shared_spaces(data, &frame, &mut zones, &mut report);
    intersections(data, &frame, &mut zones, &mut report);
    charging_stations(data, &mut zones, &mut report);
    super::names::disambiguate(&mut zones);
    Zones {
        zones,
        source: ZoneSource::Map,
        report: Some(report),
    }
}

fn push(
    zones: &mut Vec<Zone>,
    report: &mut MapZonesReport,
    kind: ZoneKind,
    tag: &str,
    name: Option<String>,
    shape: ZoneShape,
) {
    report.row(kind, tag).zones += 1;
    report.zone_tags.push(tag.to_string());
    let shape = match shape {
        ZoneShape::Point(p) => ZoneShape::Point(round(p)),
        ZoneShape::Polygon(rings) => ZoneShape::Polygon(
            rings
                .into_iter()
                .map(|r| r.into_iter().map(round).collect())
                .collect(),
        ),
    };
    zones.push(Zone { kind, name, shape });
}

/// Rounds to 1e-7 degrees (about 1 cm, OSM's own precision), so that the GeoJSON text
/// (shortest decimals) reads back to the very same numbers.
fn round(p: LonLat) -> LonLat {
    let r = |v: f64| (v * 1e7).round() / 1e7;
    LonLat::new(r(p.lon), r(p.lat))
}

// ---------------------------------------------------------------- shared spaces

/// One shared-space member in local metres.
struct Member {
    geometry: geo::Geometry<f64>,
    nodes: Vec<OsmNodeId>,
    reason: String,
    name: Option<String>,
}

fn shared_spaces(
    data: &OsmData,
    frame: &LocalFrame,
    zones: &mut Vec<Zone>,
    report: &mut MapZonesReport,
) {
    let kind = ZoneKind::SharedSpace;
    let xy = |p: LonLat| {
        let [x, y] = frame.project(p);
        geo::coord! { x: x, y: y }
    };
    let mut members = Vec::new();
    for f in &data.shared_space_features {
        report.row(kind, &f.reason).objects += 1;
        let geometry: geo::Geometry<f64> = if let Some(p) = f.point {
            geo::Point(xy(p)).into()
        } else {
            let ring: Vec<geo::Coord<f64>> = f
                .outline
                .iter()
                .filter_map(|n| data.nodes.get(n).map(|p| xy(*p)))
                .collect();
            let closed = f.outline.len() >= 4 && f.outline.first() == f.outline.last();
            match ring.len() {
                0 => {
                    report.leave_out(kind, &f.reason, "outside the extract");
                    continue;
                }
                1 => geo::Point(ring[0]).into(),
                n if f.area && closed && n == f.outline.len() => {
                    geo::Polygon::new(geo::LineString::from(ring), Vec::new()).into()
                }
                _ => geo::LineString::from(ring).into(),
            }
        };
        members.push(Member {
            geometry,
            nodes: f.outline.clone(),
            reason: f.reason.clone(),
            name: f.name.clone(),
        });
    }
    let mut sets = UnionFind::new(members.len());
    // Shared nodes.
    let mut by_node: HashMap<OsmNodeId, usize> = HashMap::default();
    for (i, m) in members.iter().enumerate() {
        for n in &m.nodes {
            if let Some(&j) = by_node.get(n) {
                sets.union(i, j);
            } else {
                by_node.insert(*n, i);
            }
        }
    }
    // Nearness.
    use geo::BoundingRect;
    let rects: Vec<Option<geo::Rect<f64>>> =
        members.iter().map(|m| m.geometry.bounding_rect()).collect();
    let tree = RTree::bulk_load(
        rects
            .iter()
            .enumerate()
            .filter_map(|(i, r)| {
                r.map(|r| {
                    GeomWithData::new(
                        Rectangle::from_corners([r.min().x, r.min().y], [r.max().x, r.max().y]),
                        i,
                    )
                })
            })
            .collect(),
    );
    for (i, r) in rects.iter().enumerate() {
        let Some(r) = r else { continue };
        let env = AABB::from_corners(
            [r.min().x - MERGE_M, r.min().y - MERGE_M],
            [r.max().x + MERGE_M, r.max().y + MERGE_M],
        );
        for other in tree.locate_in_envelope_intersecting(&env) {
            let j = other.data;
            if j > i
                && sets.find(i) != sets.find(j)
                && Euclidean.distance(&members[i].geometry, &members[j].geometry) < MERGE_M
            {
                sets.union(i, j);
            }
        }
    }
    for group in sets.groups() {
        let collection = geo::GeometryCollection::new_from(
            group.iter().map(|&i| members[i].geometry.clone()).collect(),
        );
        let merged = collection.buffer(MERGE_M / 2.0).simplify(SIMPLIFY_M);
        let tag = most_frequent(group.iter().map(|&i| members[i].reason.as_str()))
            .unwrap_or("highway=pedestrian")
            .to_string();
        let name = group
            .iter()
            .find(|&&i| members[i].reason == "place=square" && members[i].name.is_some())
            .and_then(|&i| members[i].name.clone())
            .or_else(|| {
                most_frequent(group.iter().filter_map(|&i| members[i].name.as_deref()))
                    .map(String::from)
            });
        let ring = |ls: &geo::LineString<f64>| -> Vec<LonLat> {
            ls.0.iter().map(|c| frame.unproject([c.x, c.y])).collect()
        };
        for poly in merged.0 {
            if poly.exterior().0.len() < 4 {
                continue;
            }
            let mut rings = vec![ring(poly.exterior())];
            rings.extend(poly.interiors().iter().filter(|r| r.0.len() >= 4).map(ring));
            push(
                zones,
                report,
                ZoneKind::SharedSpace,
                &tag,
                name.clone(),
                ZoneShape::Polygon(rings),
            );
        }
    }
}

/// The most frequent item, ties broken by the smallest.
fn most_frequent<'a>(items: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for s in items {
        *counts.entry(s).or_default() += 1;
    }
    counts
        .iter()
        .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
        .map(|(s, _)| *s)
}

// ---------------------------------------------------------------- intersections

fn intersections(
    data: &OsmData,
    frame: &LocalFrame,
    zones: &mut Vec<Zone>,
    report: &mut MapZonesReport,
) {
    let kind = ZoneKind::Intersection;
    let (tag_ts, tag_rb) = ("highway=traffic_signals", "junction=roundabout");
    // Rows in a fixed order, present even when empty.
    report.row(kind, tag_ts);
    report.row(kind, tag_rb);
    let lanes = Profile::type2();
    let pos = |n: &OsmNodeId| data.nodes.get(n).map(|p| frame.project(*p));

    // What the roads and cycleways say about each node.
    let mut info: HashMap<OsmNodeId, NodeInfo> = HashMap::default();
    let mut crossing_points: Vec<[f64; 2]> = Vec::new();
    for w in &data.ways {
        let highway = w.tag("highway").unwrap_or("");
        let road = HighwayClass::parse(highway).is_road();
        let cycleway = highway == "cycleway";
        if !road && !cycleway {
            let crossing_way = matches!(w.tag("footway").or(w.tag("path")), Some("crossing"))
                && (is_yes(w, "bicycle") || w.tag("cycleway") == Some("crossing"));
            if crossing_way {
                crossing_points.extend(w.nodes.iter().filter_map(pos));
            }
            continue;
        }
        if cycleway && w.tag("cycleway") == Some("crossing") {
            crossing_points.extend(w.nodes.iter().filter_map(pos));
        }
        let main = HighwayClass::parse(highway).is_main_road();
        let lane = lanes.has_lane(w);
        let last = w.nodes.len().saturating_sub(1);
        for (i, n) in w.nodes.iter().enumerate() {
            let arms = if i == 0 || i == last { 1 } else { 2 };
            let e = info.entry(*n).or_default();
            if road {
                e.arms = e.arms.saturating_add(arms);
                e.main |= main;
            } else {
                e.cycleway = true;
            }
            if lane {
                e.lane_arms = e.lane_arms.saturating_add(arms);
            }
        }
    }
    // A cycleway sharing a node with a road crosses (or joins) it there.
    for (n, i) in &info {
        if i.cycleway && i.arms > 0 {
            crossing_points.extend(pos(n));
        }
    }
    for n in &data.zone_nodes {
        let crossing = n.tag("highway") == Some("crossing") || n.tag("crossing").is_some();
        let cycle = is_yes(n, "bicycle")
            || n.tag("crossing") == Some("toucan")
            || n.tag("crossing_ref") == Some("toucan");
        if crossing && cycle {
            crossing_points.push(frame.project(n.pos));
        }
    }
    crossing_points.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    let crossings = PointIndex::new(crossing_points);

    // Main junction nodes, in id order.
    let mut junctions: Vec<(OsmNodeId, [f64; 2])> = info
        .iter()
        .filter(|(_, i)| i.arms >= 3 && i.main)
        .filter_map(|(n, _)| pos(n).map(|p| (*n, p)))
        .collect();
    junctions.sort_by_key(|(n, _)| *n);
    let junction_index = PointIndex::new(junctions.iter().map(|(_, p)| *p));

    // Roundabout rings.
    let ring_ways: Vec<&crate::osm::OsmWay> = data
        .ways
        .iter()
        .filter(|w| {
            matches!(w.tag("junction"), Some("roundabout" | "circular"))
                && HighwayClass::parse(w.tag("highway").unwrap_or("")).is_road()
        })
        .collect();
    let mut sets = UnionFind::new(ring_ways.len());
    let mut by_node: HashMap<OsmNodeId, usize> = HashMap::default();
    for (i, w) in ring_ways.iter().enumerate() {
        for n in &w.nodes {
            if let Some(&j) = by_node.get(n) {
                sets.union(i, j);
            } else {
                by_node.insert(*n, i);
            }
        }
    }
    // (centre, radius) of every main roundabout, kept or not, to absorb its signals.
    let mut rings: Vec<([f64; 2], f64)> = Vec::new();
    let mut kept_rings: Vec<[f64; 2]> = Vec::new();
    for group in sets.groups() {
        report.row(kind, tag_rb).objects += 1;
        let mut nodes: Vec<OsmNodeId> = group
            .iter()
            .flat_map(|&i| ring_ways[i].nodes.iter().copied())
            .collect();
        nodes.sort();
        nodes.dedup();
        let points: Vec<[f64; 2]> = nodes.iter().filter_map(pos).collect();
        if points.is_empty() {
            report.leave_out(kind, tag_rb, "outside the extract");
            continue;
        }
        let main = nodes.iter().any(|n| info.get(n).is_some_and(|i| i.main));
        if !main {
            report.leave_out(kind, tag_rb, "no main road");
            continue;
        }
        let centre = mean(&points);
        let radius = points.iter().map(|p| dist(*p, centre)).fold(0.0, f64::max);
        rings.push((centre, radius));
        if group.iter().any(|&i| lanes.has_lane(ring_ways[i])) {
            report.leave_out(kind, tag_rb, "cycle lane or track");
        } else if crossings.any_within(centre, radius + PROVISION_M) {
            report.leave_out(kind, tag_rb, "cycle crossing");
        } else {
            kept_rings.push(centre);
        }
    }

    // Signals mark junction nodes.
    let mut marked: Vec<usize> = Vec::new();
    for n in &data.zone_nodes {
        if n.tag("highway") != Some("traffic_signals") {
            continue;
        }
        report.row(kind, tag_ts).objects += 1;
        if info.get(&n.id).is_none_or(|i| i.arms == 0) {
            report.leave_out(kind, tag_ts, "signal not on a road");
            continue;
        }
        let p = frame.project(n.pos);
        let nearest = junction_index.within(p, SIGNAL_M).min_by(|&a, &b| {
            dist(junctions[a].1, p)
                .total_cmp(&dist(junctions[b].1, p))
                .then(a.cmp(&b))
        });
        match nearest {
            Some(j) => marked.push(j),
            None => report.leave_out(kind, tag_ts, "signal at no main junction"),
        }
    }
    marked.sort_unstable();
    marked.dedup();
    let marked_index = PointIndex::new(marked.iter().map(|&j| junctions[j].1));
    let mut sets = UnionFind::new(marked.len());
    for (a, &j) in marked.iter().enumerate() {
        for b in marked_index.within(junctions[j].1, CLUSTER_M) {
            sets.union(a, b);
        }
    }
    let mut points_out: Vec<([f64; 2], &str)> = Vec::new();
    for group in sets.groups() {
        let points: Vec<[f64; 2]> = group.iter().map(|&a| junctions[marked[a]].1).collect();
        let centre = mean(&points);
        if rings.iter().any(|(c, r)| dist(*c, centre) <= r + SIGNAL_M) {
            report.leave_out(kind, tag_ts, "junction part of a roundabout");
            continue;
        }
        let lane_arms: u32 = group
            .iter()
            .map(|&a| u32::from(info[&junctions[marked[a]].0].lane_arms))
            .sum();
        if lane_arms >= 2 {
            report.leave_out(kind, tag_ts, "junction with a cycle lane or track");
        } else if points.iter().any(|p| crossings.any_within(*p, PROVISION_M)) {
            report.leave_out(kind, tag_ts, "junction with a cycle crossing");
        } else {
            points_out.push((centre, tag_ts));
        }
    }
    points_out.extend(kept_rings.into_iter().map(|c| (c, tag_rb)));
    for (p, tag) in points_out {
        push(
            zones,
            report,
            kind,
            tag,
            None,
            ZoneShape::Point(frame.unproject(p)),
        );
    }
}

// ---------------------------------------------------------------- charging stations

fn charging_stations(data: &OsmData, zones: &mut Vec<Zone>, report: &mut MapZonesReport) {
    let kind = ZoneKind::ChargingStation;
    let mut found: Vec<(LonLat, &dyn TagLookup)> = Vec::new();
    for n in &data.zone_nodes {
        if charging_tag(n) {
            found.push((n.pos, n));
        }
    }
    for w in &data.zone_ways {
        let points: Vec<LonLat> = w
            .nodes
            .iter()
            .filter_map(|n| data.nodes.get(n).copied())
            .collect();
        if points.is_empty() {
            continue;
        }
        let n = points.len() as f64;
        let centre = LonLat::new(
            points.iter().map(|p| p.lon).sum::<f64>() / n,
            points.iter().map(|p| p.lat).sum::<f64>() / n,
        );
        found.push((centre, w));
    }
    for (p, tags) in found {
        let amenity = format!("amenity={}", tags.tag("amenity").unwrap_or(""));
        let pmd = PMD_VEHICLES.iter().any(|k| is_yes(tags, k));
        let socket = HOUSEHOLD_SOCKETS
            .iter()
            .any(|k| tags.tag(k).is_some_and(|v| v != "no" && v != "0"));
        let cars = CAR_VEHICLES.iter().any(|k| is_yes(tags, k));
        let tag = if amenity != "amenity=charging_station" {
            amenity
        } else if pmd {
            format!("{amenity} + bicycle|scooter=yes")
        } else if socket {
            format!("{amenity} + household socket")
        } else if !cars {
            format!("{amenity} (vehicles not given)")
        } else {
            let tag = format!("{amenity} (cars only)");
            report.row(kind, &tag).objects += 1;
            report.leave_out(kind, &tag, "cars only");
            continue;
        };
        report.row(kind, &tag).objects += 1;
        let name = tags
            .tag("name")
            .or_else(|| tags.tag("operator"))
            .map(String::from);
        push(zones, report, kind, &tag, name, ZoneShape::Point(p));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ids::OsmWayId;
    use crate::osm::{MapFeature, OsmNode, OsmWay};

    /// A tiny map in a 1 m = 1e-5 degree-ish grid around (9.19, 45.46).
    struct Map(OsmData);

    fn ll(x: f64, y: f64) -> LonLat {
        // About 1 m per unit.
        LonLat::new(9.19 + x / 78_000.0, 45.46 + y / 111_200.0)
    }

    fn tags(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
        let mut t: Vec<(String, String)> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        t.sort();
        t
    }

    impl Map {
        fn new() -> Self {
            Map(OsmData::default())
        }
        fn node(&mut self, id: i64, x: f64, y: f64) -> &mut Self {
            self.0.nodes.insert(OsmNodeId(id), ll(x, y));
            self
        }
        fn way(&mut self, id: i64, nodes: &[i64], t: &[(&str, &str)]) -> &mut Self {
            self.0.ways.push(OsmWay {
                id: OsmWayId(id),
                nodes: nodes.iter().map(|&n| OsmNodeId(n)).collect(),
                tags: tags(t),
            });
            self
        }
        fn tagged(&mut self, id: i64, t: &[(&str, &str)]) -> &mut Self {
            let pos = self.0.nodes[&OsmNodeId(id)];
            self.0.zone_nodes.push(OsmNode {
                id: OsmNodeId(id),
                pos,
                tags: tags(t),
            });
            self
        }
        fn pedestrian(&mut self, id: i64, nodes: &[i64]) -> &mut Self {
            self.way(id, nodes, &[("highway", "pedestrian")]);
            self.0.shared_space_features.push(MapFeature {
                source: format!("way/{id}"),
                reason: "highway=pedestrian".into(),
                name: Some("Rua".into()),
                outline: nodes.iter().map(|&n| OsmNodeId(n)).collect(),
                point: None,
                area: false,
            });
            self
        }
        /// A primary road west-east (nodes 1-2-3) crossed by a residential street (4-2-5).
        fn crossroads() -> Self {
            let mut m = Map::new();
            m.node(1, -200.0, 0.0)
                .node(2, 0.0, 0.0)
                .node(3, 200.0, 0.0)
                .node(4, 0.0, -200.0)
                .node(5, 0.0, 200.0)
                .node(6, -15.0, 0.0)
                .node(7, 100.0, 0.0);
            m.way(10, &[1, 6, 2], &[("highway", "primary")])
                .way(11, &[2, 7, 3], &[("highway", "primary")])
                .way(12, &[4, 2, 5], &[("highway", "residential")]);
            m
        }
        fn count(&self, kind: ZoneKind) -> usize {
            derive(&self.0).count(kind)
        }
    }

    #[test]
    fn a_signal_on_an_approach_makes_one_junction() {
        let mut m = Map::crossroads();
        m.tagged(6, &[("highway", "traffic_signals")]);
        let z = derive(&m.0);
        assert_eq!(z.count(ZoneKind::Intersection), 1);
        let p = z.zones[0].anchor();
        assert!(crate::geometry::haversine_m(p, ll(0.0, 0.0)) < 1.0);
        let r = z.report.unwrap();
        assert_eq!(r.zone_tags, vec!["highway=traffic_signals"]);
    }

    #[test]
    fn mid_block_signals_and_minor_junctions_are_not_intersections() {
        let mut m = Map::crossroads();
        m.tagged(
            7,
            &[
                ("highway", "traffic_signals"),
                ("crossing", "traffic_signals"),
            ],
        );
        assert_eq!(m.count(ZoneKind::Intersection), 0);
        let mut m = Map::crossroads();
        m.0.ways[0].tags = tags(&[("highway", "residential")]);
        m.0.ways[1].tags = tags(&[("highway", "residential")]);
        m.tagged(6, &[("highway", "traffic_signals")]);
        assert_eq!(m.count(ZoneKind::Intersection), 0);
    }

    #[test]
    fn cycle_provisions_take_a_junction_out() {
        let mut lane = Map::crossroads();
        lane.0.ways[0].tags = tags(&[("highway", "primary"), ("cycleway", "lane")]);
        lane.0.ways[1].tags = tags(&[("highway", "primary"), ("cycleway", "track")]);
        lane.tagged(6, &[("highway", "traffic_signals")]);
        assert_eq!(lane.count(ZoneKind::Intersection), 0);
        let mut crossing = Map::crossroads();
        crossing
            .node(8, 0.0, 10.0)
            .tagged(6, &[("highway", "traffic_signals")]);
        crossing.tagged(8, &[("highway", "crossing"), ("bicycle", "designated")]);
        assert_eq!(crossing.count(ZoneKind::Intersection), 0);
        let mut toucan = Map::crossroads();
        toucan.tagged(6, &[("highway", "traffic_signals"), ("crossing", "toucan")]);
        assert_eq!(toucan.count(ZoneKind::Intersection), 0);
    }

    #[test]
    fn dual_carriageway_nodes_are_one_junction() {
        let mut m = Map::crossroads();
        // A second carriageway 20 m north, crossed by the residential street at node 9.
        m.node(9, 0.0, 20.0)
            .node(20, -200.0, 20.0)
            .node(21, 200.0, 20.0);
        m.0.ways[2].nodes = [4, 2, 9, 5].map(OsmNodeId).to_vec();
        m.way(
            13,
            &[21, 9, 20],
            &[("highway", "primary"), ("oneway", "yes")],
        );
        // A signal on each carriageway's approach.
        m.node(22, 15.0, 20.0);
        m.0.ways.last_mut().unwrap().nodes = [21, 22, 9, 20].map(OsmNodeId).to_vec();
        m.tagged(6, &[("highway", "traffic_signals")])
            .tagged(22, &[("highway", "traffic_signals")]);
        let z = derive(&m.0);
        assert_eq!(z.count(ZoneKind::Intersection), 1, "{:?}", z.report);
    }

    #[test]
    fn a_roundabout_on_a_main_road_is_one_zone_at_its_centre() {
        let mut m = Map::new();
        let r = 20.0;
        for (i, a) in (0..8).map(|i| (i, i as f64 * std::f64::consts::PI / 4.0)) {
            m.node(100 + i, r * a.cos(), r * a.sin());
        }
        m.way(
            30,
            &[100, 101, 102, 103, 104],
            &[("highway", "secondary"), ("junction", "roundabout")],
        )
        .way(
            31,
            &[104, 105, 106, 107, 100],
            &[("highway", "secondary"), ("junction", "roundabout")],
        )
        .node(1, 200.0, 0.0)
        .way(32, &[1, 100], &[("highway", "secondary")]);
        let z = derive(&m.0);
        assert_eq!(z.count(ZoneKind::Intersection), 1);
        assert!(crate::geometry::haversine_m(z.zones[0].anchor(), ll(0.0, 0.0)) < 1.0);
        m.0.ways[1].tags = tags(&[
            ("highway", "secondary"),
            ("junction", "roundabout"),
            ("cycleway", "lane"),
        ]);
        assert_eq!(m.count(ZoneKind::Intersection), 0);
    }

    #[test]
    fn touching_and_near_pedestrian_ways_are_one_precinct() {
        let mut m = Map::new();
        m.node(1, 0.0, 0.0)
            .node(2, 50.0, 0.0)
            .node(3, 50.0, 50.0)
            .node(4, 60.0, 60.0)
            .node(5, 60.0, 120.0)
            .node(6, 500.0, 0.0)
            .node(7, 550.0, 0.0);
        m.pedestrian(1, &[1, 2]).pedestrian(2, &[2, 3]); // shared node
        m.pedestrian(3, &[4, 5]); // 14 m away
        m.pedestrian(4, &[6, 7]); // far
        let z = derive(&m.0);
        assert_eq!(z.count(ZoneKind::SharedSpace), 2);
        assert!(
            z.zones
                .iter()
                .all(|z| matches!(z.shape, ZoneShape::Polygon(_)))
        );
        let r = z.report.unwrap();
        let row = &r.by_tag[0];
        assert_eq!(
            (row.tag.as_str(), row.zones, row.objects),
            ("highway=pedestrian", 2, 4)
        );
    }

    #[test]
    fn charging_stations_for_pmds_and_unspecified_are_kept_car_only_left_out() {
        let mut m = Map::crossroads();
        m.tagged(
            1,
            &[
                ("amenity", "charging_station"),
                ("bicycle", "yes"),
                ("name", "Bici"),
            ],
        )
        .tagged(3, &[("amenity", "charging_station")])
        .tagged(4, &[("amenity", "charging_station"), ("motorcar", "yes")])
        .tagged(
            5,
            &[
                ("amenity", "charging_station"),
                ("motorcar", "yes"),
                ("socket:schuko", "2"),
            ],
        );
        let z = derive(&m.0);
        assert_eq!(z.count(ZoneKind::ChargingStation), 3);
        assert_eq!(z.zones[0].name.as_deref(), Some("Bici"));
    }

    #[test]
    fn geojson_round_trip_equals() {
        let mut m = Map::crossroads();
        m.tagged(6, &[("highway", "traffic_signals")])
            .tagged(3, &[("amenity", "charging_station"), ("name", "Posto")])
            .pedestrian(40, &[4, 5]);
        let z = derive(&m.0);
        let text = serde_json::to_string(&z.to_geojson()).unwrap();
        let back = Zones::from_geojson(&text, ZoneSource::Request).unwrap();
        assert_eq!(back.zones, z.zones);
        assert!(text.contains("\"tag\":\"highway=traffic_signals\""));
    }
}
