//! Reading OpenStreetMap `.osm.pbf` data from any byte stream.
//!
//! [`read_pbf`] keeps what routing and the hazard model need (highway ways with their tags,
//! the coordinates of every node, features that mark shared spaces, and the tagged nodes and
//! ways that zones derived from the map read: traffic signals, crossings, mini-roundabouts,
//! charging stations); [`crate::build`] turns that into a [`crate::StreetGraph`] per profile.

use crate::geometry::LonLat;
use crate::ids::{OsmNodeId, OsmWayId};
use crate::profile::TagLookup;
use rayon::prelude::*;
use rustc_hash::FxHashMap as HashMap;
use std::io::Read;

pub mod obstacles;
pub use obstacles::{ObstacleKind, ObstacleWay, Obstacles};

/// Errors while reading an OSM extract.
#[derive(Debug, thiserror::Error)]
pub enum OsmError {
    /// The stream could not be decoded as OSM PBF (truncated, corrupt, not PBF at all).
    #[error("not a readable OSM PBF file: {0}")]
    Decode(String),
    /// The file decoded but holds no ways tagged `highway`.
    #[error("the file holds no highway ways ({nodes} nodes, {ways} ways in all)")]
    NoHighways {
        /// Nodes seen.
        nodes: usize,
        /// Ways seen.
        ways: usize,
    },
}

/// A `Result` whose error is [`OsmError`].
pub type Result<T> = std::result::Result<T, OsmError>;

/// One OSM way tagged `highway`, with all its tags.
#[derive(Debug, Clone)]
pub struct OsmWay {
    /// The way's OSM id.
    pub id: OsmWayId,
    /// Node references in way order (some may be missing from the file).
    pub nodes: Vec<OsmNodeId>,
    /// All tags of the way, sorted by key.
    pub tags: Vec<(String, String)>,
}

impl TagLookup for OsmWay {
    fn tag(&self, key: &str) -> Option<&str> {
        self.tags
            .binary_search_by(|(k, _)| k.as_str().cmp(key))
            .ok()
            .map(|i| self.tags[i].1.as_str())
    }
}

/// One tagged OSM node kept for zones derived from the map (signals, crossings, chargers).
#[derive(Debug, Clone)]
pub struct OsmNode {
    /// The node's OSM id.
    pub id: OsmNodeId,
    /// Its position.
    pub pos: LonLat,
    /// All tags of the node, sorted by key.
    pub tags: Vec<(String, String)>,
}

impl TagLookup for OsmNode {
    fn tag(&self, key: &str) -> Option<&str> {
        self.tags
            .binary_search_by(|(k, _)| k.as_str().cmp(key))
            .ok()
            .map(|i| self.tags[i].1.as_str())
    }
}

/// What the map itself marks as a shared space (pedestrian areas, squares, markets).
#[derive(Debug, Clone)]
pub struct MapFeature {
    /// `node/ID` or `way/ID`.
    pub source: String,
    /// The tag that qualified it, e.g. `place=square`.
    pub reason: String,
    /// The feature's name, when tagged.
    pub name: Option<String>,
    /// Its outline (closed ways), or a single point (nodes and open ways' nodes).
    pub outline: Vec<OsmNodeId>,
    /// Position of node features.
    pub point: Option<LonLat>,
    /// Whether a closed outline is an area (`area=yes`, a square, a market, `area:highway`)
    /// rather than a ring-shaped street.
    pub area: bool,
}

/// The parts of an extract Shyway uses.
#[derive(Debug, Default)]
pub struct OsmData {
    /// Coordinates of every node in the file.
    pub nodes: HashMap<OsmNodeId, LonLat>,
    /// Ways tagged `highway`, sorted by id.
    pub ways: Vec<OsmWay>,
    /// Shared-space features found in the map (for zones derived from the map).
    pub shared_space_features: Vec<MapFeature>,
    /// Tagged nodes that zones derived from the map read ([`zone_node`]), sorted by id.
    pub zone_nodes: Vec<OsmNode>,
    /// Ways other than highways that zones derived from the map read (charging stations
    /// mapped as outlines), sorted by id.
    pub zone_ways: Vec<OsmWay>,
    /// Building outlines, barriers and pedestrian-area polygons (ways only), sorted by id,
    /// for scenes built from the map ([`obstacles`]).
    pub obstacle_ways: Vec<ObstacleWay>,
    /// Number of ways of any kind in the file.
    pub total_ways: usize,
}

/// Tags that mark a shared space in the map itself.
fn shared_space_reason(tags: &dyn TagLookup) -> Option<String> {
    let checks: [(&str, &[&str]); 4] = [
        ("highway", &["pedestrian"]),
        ("place", &["square"]),
        ("amenity", &["marketplace"]),
        ("area:highway", &["pedestrian"]),
    ];
    for (key, values) in checks {
        if let Some(v) = tags.tag(key)
            && values.contains(&v)
        {
            return Some(format!("{key}={v}"));
        }
    }
    None
}

/// Whether a node's tags matter to zones derived from the map: traffic signals, crossings,
/// mini-roundabouts and charging stations.
pub fn zone_node(tags: &dyn TagLookup) -> bool {
    matches!(
        tags.tag("highway"),
        Some("traffic_signals" | "crossing" | "mini_roundabout")
    ) || tags.tag("crossing").is_some()
        || charging_tag(tags)
}

/// Whether an object is tagged as a charging station (`amenity=charging_station`, or the
/// rarer `amenity=bicycle_charging` / `amenity=bicycle_charging_station`).
pub fn charging_tag(tags: &dyn TagLookup) -> bool {
    matches!(
        tags.tag("amenity"),
        Some("charging_station" | "bicycle_charging" | "bicycle_charging_station")
    )
}

/// Reads an OSM PBF stream. Ways referencing nodes absent from the file are kept; the
/// graph builder skips (and counts) the missing references.
///
/// Blocks are decoded in parallel; the result does not depend on the thread count.
pub fn read_pbf(reader: impl Read + Send) -> Result<OsmData> {
    let mut pbf = osmpbfreader::OsmPbfReader::new(StrictEof(reader));
    // The decoder asserts on short reads and may index out of bounds on corrupt blocks;
    // a bad file must be an error, never a crash.
    let blobs = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        pbf.blobs().collect::<std::result::Result<Vec<_>, _>>()
    }))
    .map_err(|_| OsmError::Decode("the decoder failed on a malformed block".into()))?
    .map_err(|e| OsmError::Decode(describe(&e)))?;
    if blobs.is_empty() {
        return Err(OsmError::Decode("empty file: no OSM data blocks".into()));
    }
    let parts = blobs
        .par_iter()
        .map(|blob| {
            std::panic::catch_unwind(|| decode_blob(blob))
                .unwrap_or_else(|_| Err(OsmError::Decode("malformed data block".into())))
        })
        .collect::<Result<Vec<Partial>>>()?;
    let mut data = OsmData {
        nodes: HashMap::with_capacity_and_hasher(
            parts.iter().map(|p| p.nodes.len()).sum(),
            Default::default(),
        ),
        ..OsmData::default()
    };
    let mut member_ways: HashMap<i64, Vec<OsmNodeId>> = HashMap::default();
    let mut shared_relations = Vec::new();
    for part in parts {
        shared_relations.extend(part.shared_relations);
        // Only the members of shared-space relations are kept past the merge.
        member_ways.extend(part.member_ways);
        data.nodes.extend(part.nodes);
        data.ways.extend(part.ways);
        data.shared_space_features.extend(part.features);
        data.zone_nodes.extend(part.zone_nodes);
        data.zone_ways.extend(part.zone_ways);
        data.obstacle_ways.extend(part.obstacle_ways);
        data.total_ways += part.total_ways;
    }
    if data.ways.is_empty() {
        return Err(OsmError::NoHighways {
            nodes: data.nodes.len(),
            ways: data.total_ways,
        });
    }
    data.ways.sort_by_key(|w| w.id);
    let wanted: rustc_hash::FxHashSet<i64> = shared_relations
        .iter()
        .flat_map(|r| r.outer.iter().copied())
        .collect();
    member_ways.retain(|id, _| wanted.contains(id));
    data.shared_space_features.extend(relation_features(
        &shared_relations,
        &member_ways,
        &data.ways,
    ));
    drop(member_ways);
    data.shared_space_features
        .sort_by(|a, b| a.source.cmp(&b.source));
    data.zone_nodes.sort_by_key(|n| n.id);
    data.zone_ways.sort_by_key(|w| w.id);
    data.obstacle_ways.sort_by_key(|w| w.id);
    Ok(data)
}

/// Turns a short read inside a block into an error instead of a short buffer, which the
/// decoder would otherwise assert on.
struct StrictEof<R>(R);

impl<R: Read> Read for StrictEof<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        match self.0.read(buf)? {
            0 if !buf.is_empty() => Err(std::io::Error::new(
                std::io::ErrorKind::UnexpectedEof,
                "end of file",
            )),
            n => Ok(n),
        }
    }
}

#[derive(Default)]
struct Partial {
    nodes: Vec<(OsmNodeId, LonLat)>,
    ways: Vec<OsmWay>,
    features: Vec<MapFeature>,
    /// Untagged ways: the members of multipolygon relations, until their rings are built.
    member_ways: Vec<(i64, Vec<OsmNodeId>)>,
    /// Multipolygon relations that mark a shared space.
    shared_relations: Vec<SharedRelation>,
    zone_nodes: Vec<OsmNode>,
    zone_ways: Vec<OsmWay>,
    obstacle_ways: Vec<ObstacleWay>,
    total_ways: usize,
}

fn sorted_tags(tags: &osmpbfreader::Tags) -> Vec<(String, String)> {
    let mut tags: Vec<(String, String)> = tags
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    tags.sort();
    tags
}

/// Whether a shared-space outline is an area rather than a ring-shaped street.
fn is_area(tags: &dyn TagLookup, reason: &str) -> bool {
    reason != "highway=pedestrian" || tags.tag("area") == Some("yes")
}

fn decode_blob(blob: &osmpbfreader::fileformat::Blob) -> Result<Partial> {
    let block = osmpbfreader::primitive_block_from_blob(blob)
        .map_err(|e| OsmError::Decode(describe(&e)))?;
    let mut part = Partial::default();
    for obj in osmpbfreader::blocks::iter(&block) {
        absorb(&mut part, obj);
    }
    Ok(part)
}

fn describe(e: &osmpbfreader::Error) -> String {
    match e {
        osmpbfreader::Error::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            "the file ends in the middle of a block (truncated?)".into()
        }
        other => other.to_string(),
    }
}

fn absorb(data: &mut Partial, obj: osmpbfreader::OsmObj) {
    match obj {
        osmpbfreader::OsmObj::Node(n) => {
            let pos = LonLat::new(n.lon(), n.lat());
            let id = OsmNodeId(n.id.0);
            if !n.tags.is_empty()
                && let Some(reason) = shared_space_reason(&n.tags)
            {
                data.features.push(MapFeature {
                    source: format!("node/{}", id.0),
                    reason,
                    name: n.tags.tag("name").map(String::from),
                    outline: Vec::new(),
                    point: Some(pos),
                    area: false,
                });
            }
            if !n.tags.is_empty() && zone_node(&n.tags) {
                data.zone_nodes.push(OsmNode {
                    id,
                    pos,
                    tags: sorted_tags(&n.tags),
                });
            }
            data.nodes.push((id, pos));
        }
        osmpbfreader::OsmObj::Way(w) => {
            data.total_ways += 1;
            let nodes: Vec<OsmNodeId> = w.nodes.iter().map(|n| OsmNodeId(n.0)).collect();
            if let Some(ob) = obstacles::obstacle_way(w.id.0, &w.tags, &nodes) {
                data.obstacle_ways.push(ob);
            }
            if let Some(reason) = shared_space_reason(&w.tags) {
                // Pedestrian streets are routable too: they are both a way and a zone.
                data.features.push(MapFeature {
                    source: format!("way/{}", w.id.0),
                    area: is_area(&w.tags, &reason),
                    reason,
                    name: w.tags.tag("name").map(String::from),
                    outline: nodes.clone(),
                    point: None,
                });
            }
            if w.tags.is_empty() {
                data.member_ways.push((w.id.0, nodes.clone()));
            }
            if w.tags.tag("highway").is_some() {
                data.ways.push(OsmWay {
                    id: OsmWayId(w.id.0),
                    nodes,
                    tags: sorted_tags(&w.tags),
                });
            } else if charging_tag(&w.tags) {
                data.zone_ways.push(OsmWay {
                    id: OsmWayId(w.id.0),
                    nodes,
                    tags: sorted_tags(&w.tags),
                });
            }
        }
        osmpbfreader::OsmObj::Relation(r) => {
            if r.tags.tag("type") == Some("multipolygon")
                && let Some(reason) = shared_space_reason(&r.tags)
            {
                data.shared_relations.push(SharedRelation {
                    id: r.id.0,
                    reason,
                    name: r.tags.tag("name").map(String::from),
                    outer: r
                        .refs
                        .iter()
                        .filter(|m| m.role != "inner")
                        .filter_map(|m| m.member.way().map(|w| w.0))
                        .collect(),
                });
            }
        }
    }
}

/// A multipolygon relation tagged as a shared space (a square, a pedestrian area, a
/// market): Helsinki's Senaatintori and Kauppatori are mapped so.
struct SharedRelation {
    id: i64,
    reason: String,
    name: Option<String>,
    /// Member ways of role `outer` (or no role).
    outer: Vec<i64>,
}

/// The closed rings the ways `parts` (node lists) make when joined end to end; parts
/// that close no ring are left out.
fn join_rings(mut parts: Vec<Vec<OsmNodeId>>) -> Vec<Vec<OsmNodeId>> {
    let mut rings = Vec::new();
    parts.retain(|p| p.len() >= 2);
    while let Some(mut ring) = parts.pop() {
        // Bounded: each pass either closes the ring or consumes a part.
        while ring.first() != ring.last() {
            let end = *ring.last().expect("two nodes or more");
            let Some(i) = parts
                .iter()
                .position(|p| p.first() == Some(&end) || p.last() == Some(&end))
            else {
                break;
            };
            let mut next = parts.swap_remove(i);
            if next.first() != Some(&end) {
                next.reverse();
            }
            ring.extend_from_slice(&next[1..]);
        }
        if ring.len() >= 4 && ring.first() == ring.last() {
            rings.push(ring);
        }
    }
    rings
}

/// The outer rings of the shared-space relations, as area features (holes left out: the
/// monument in a square is still the square).
fn relation_features(
    relations: &[SharedRelation],
    member_ways: &HashMap<i64, Vec<OsmNodeId>>,
    highway_ways: &[OsmWay],
) -> Vec<MapFeature> {
    let nodes_of = |id: i64| -> Option<Vec<OsmNodeId>> {
        member_ways.get(&id).cloned().or_else(|| {
            highway_ways
                .binary_search_by_key(&OsmWayId(id), |w| w.id)
                .ok()
                .map(|i| highway_ways[i].nodes.clone())
        })
    };
    let mut out = Vec::new();
    for r in relations {
        let parts: Vec<Vec<OsmNodeId>> = r.outer.iter().filter_map(|&w| nodes_of(w)).collect();
        for (k, ring) in join_rings(parts).into_iter().enumerate() {
            out.push(MapFeature {
                source: format!("relation/{}#{k}", r.id),
                reason: r.reason.clone(),
                name: r.name.clone(),
                outline: ring,
                point: None,
                area: true,
            });
        }
    }
    out
}

#[cfg(test)]
mod relation_tests {
    use super::*;

    #[test]
    fn ways_join_into_rings_in_either_direction_and_open_chains_are_left_out() {
        let n = |ids: &[i64]| ids.iter().map(|&i| OsmNodeId(i)).collect::<Vec<_>>();
        // Two halves of a square, the second drawn backwards; a closed way; an open chain.
        let rings = join_rings(vec![
            n(&[1, 2, 3]),
            n(&[1, 4, 3]),
            n(&[10, 11, 12, 10]),
            n(&[20, 21]),
        ]);
        assert_eq!(rings.len(), 2, "{rings:?}");
        assert!(rings.contains(&n(&[10, 11, 12, 10])));
        let square = rings
            .iter()
            .find(|r| r.len() == 5)
            .expect("the joined square");
        assert_eq!(square.first(), square.last());
        let mut inner: Vec<i64> = square[..4].iter().map(|x| x.0).collect();
        inner.sort();
        assert_eq!(inner, [1, 2, 3, 4]);
    }
}
