//! Property tests: simplification keeps shortest-path lengths between kept nodes.

use proptest::prelude::*;
use shyway_core::geometry::haversine_m;
use shyway_core::osm::{OsmData, OsmWay};
use shyway_core::{BuildOptions, KeepComponent, LonLat, OsmNodeId, OsmWayId, Profile, build_graph};
use std::collections::{BinaryHeap, HashMap};

/// Random ways over a small jittered grid of nodes; some one-way, some clipped.
fn arb_data() -> impl Strategy<Value = OsmData> {
    let way = (
        prop::collection::vec(0i64..36, 2..8),
        prop::sample::select(vec![None, Some("yes"), Some("-1")]),
    );
    (
        prop::collection::vec(way, 1..25),
        prop::collection::vec(0.0f64..1.0, 72),
    )
        .prop_map(|(ways, jitter)| {
            let mut data = OsmData::default();
            for id in 0..36i64 {
                if id == 35 {
                    continue; // referenced but missing: a clipped extract
                }
                let (x, y) = ((id % 6) as f64, (id / 6) as f64);
                let lon = 9.0 + 0.001 * (x + 0.3 * jitter[2 * id as usize]);
                let lat = 45.0 + 0.001 * (y + 0.3 * jitter[2 * id as usize + 1]);
                data.nodes.insert(OsmNodeId(id), LonLat::new(lon, lat));
            }
            for (i, (nodes, oneway)) in ways.into_iter().enumerate() {
                let mut tags = vec![("highway".to_string(), "residential".to_string())];
                if let Some(o) = oneway {
                    tags.push(("oneway".into(), o.into()));
                }
                tags.sort();
                data.ways.push(OsmWay {
                    id: OsmWayId(i as i64 + 1),
                    nodes: nodes.into_iter().map(OsmNodeId).collect(),
                    tags,
                });
            }
            data
        })
}

/// Dijkstra over the raw, unsimplified way segments, respecting one-way tags as the
/// profile does.
fn raw_distances(data: &OsmData, profile: &Profile, from: OsmNodeId) -> HashMap<OsmNodeId, f64> {
    let mut adj: HashMap<OsmNodeId, Vec<(OsmNodeId, f64)>> = HashMap::new();
    for w in &data.ways {
        let (fwd, bwd) = profile.directions(w);
        for pair in w.nodes.windows(2) {
            let (Some(a), Some(b)) = (data.nodes.get(&pair[0]), data.nodes.get(&pair[1])) else {
                continue;
            };
            if pair[0] == pair[1] {
                continue;
            }
            let d = haversine_m(*a, *b);
            if fwd {
                adj.entry(pair[0]).or_default().push((pair[1], d));
            }
            if bwd {
                adj.entry(pair[1]).or_default().push((pair[0], d));
            }
        }
    }
    dijkstra(&adj, from)
}

fn dijkstra(
    adj: &HashMap<OsmNodeId, Vec<(OsmNodeId, f64)>>,
    from: OsmNodeId,
) -> HashMap<OsmNodeId, f64> {
    #[derive(PartialEq)]
    struct Item(f64, OsmNodeId);
    impl Eq for Item {}
    impl PartialOrd for Item {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Item {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            o.0.total_cmp(&self.0)
        }
    }
    let mut dist = HashMap::from([(from, 0.0)]);
    let mut heap = BinaryHeap::from([Item(0.0, from)]);
    while let Some(Item(d, n)) = heap.pop() {
        if d > dist[&n] {
            continue;
        }
        for &(m, w) in adj.get(&n).into_iter().flatten() {
            let nd = d + w;
            if dist.get(&m).is_none_or(|&old| nd < old) {
                dist.insert(m, nd);
                heap.push(Item(nd, m));
            }
        }
    }
    dist
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn simplified_graph_preserves_shortest_paths(data in arb_data(), two_way in any::<bool>()) {
        let profile = if two_way { Profile::type1() } else { Profile::type2() };
        for keep in [KeepComponent::All, KeepComponent::LargestStrong] {
            let Ok(g) = build_graph(&data, &profile, &BuildOptions { keep }) else {
                continue; // every way was clipped away
            };
            let mut adj: HashMap<OsmNodeId, Vec<(OsmNodeId, f64)>> = HashMap::new();
            for (_, u, v, e) in g.edges() {
                adj.entry(g.node(u).osm_id).or_default().push((g.node(v).osm_id, e.length_m));
            }
            for (_, n) in g.nodes() {
                let raw = raw_distances(&data, &profile, n.osm_id);
                let simple = dijkstra(&adj, n.osm_id);
                for (_, m) in g.nodes() {
                    match (raw.get(&m.osm_id), simple.get(&m.osm_id)) {
                        (Some(a), Some(b)) => prop_assert!((a - b).abs() < 1e-6, "{a} vs {b}"),
                        (None, None) => {}
                        // Within one strongly connected component every raw path between
                        // two kept nodes stays inside it, so nothing may be lost.
                        (Some(a), None) => prop_assert!(false, "lost a path of {a} m"),
                        (None, Some(b)) => prop_assert!(false, "invented a path of {b} m"),
                    }
                }
            }
        }
    }
}
