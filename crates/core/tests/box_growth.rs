//! A box that cuts the way back on a one-way network grows (or the route falls back to the
//! whole graph); only pairs with no path at all answer `NoRoute`.

use shyway_core::osm::{OsmData, OsmWay};
use shyway_core::subnet::{SquareBox, SubNetwork};
use shyway_core::zones::{ZoneSource, Zones};
use shyway_core::{
    BcCache, BcCaps, BcMode, BoxGrowth, BuildOptions, HazardParams, KeepComponent, LonLat,
    OsmNodeId, OsmWayId, Profile, RouteError, RouteOutcome, RouteQuery, StreetGraph, build_graph,
    route,
};

/// A point `x` metres east and `y` metres north of (9 E, 45 N).
fn at(x: f64, y: f64) -> LonLat {
    LonLat::new(
        9.0 + x / (111_320.0 * 45f64.to_radians().cos()),
        45.0 + y / 111_320.0,
    )
}

fn way(id: i64, nodes: &[i64], oneway: Option<&str>) -> OsmWay {
    let mut tags = vec![("highway".to_string(), "residential".to_string())];
    if let Some(v) = oneway {
        tags.push(("oneway".into(), v.into()));
    }
    OsmWay {
        id: OsmWayId(id),
        nodes: nodes.iter().map(|&n| OsmNodeId(n)).collect(),
        tags,
    }
}

const O: LonLat = LonLat::new(9.0 - 2000.0 / 78_715.13, 45.0);
const D: LonLat = LonLat::new(9.0 + 2000.0 / 78_715.13, 45.0);

/// A one-way street west to east from O to D, 4 km; the one-way way back leaves the
/// 5 km box around them (3.2 km north, the box reaches 2.5 km); a short two-way spur at
/// each end and at the loop's corners; and a one-way spur S -> middle that nothing leads back to (kept when the
/// build keeps the weak component).
fn loop_town() -> OsmData {
    let mut data = OsmData::default();
    for (id, pos) in [
        (1, at(-2000.0, 0.0)),
        (2, at(0.0, 0.0)),
        (3, at(2000.0, 0.0)),
        (4, at(2000.0, 3200.0)),
        (5, at(-2000.0, 3200.0)),
        (6, at(-2000.0, -200.0)),
        (7, at(2000.0, -200.0)),
        (8, at(0.0, -1000.0)),
        (9, at(2000.0, 3400.0)),
        (10, at(-2000.0, 3400.0)),
    ] {
        data.nodes.insert(OsmNodeId(id), pos);
    }
    data.ways = vec![
        way(1, &[1, 2, 3], Some("yes")),
        way(2, &[3, 4, 5, 1], Some("yes")),
        way(3, &[1, 6], None),
        way(4, &[3, 7], None),
        way(5, &[8, 2], Some("yes")),
        // Dead ends at the loop's corners make them intersections: the box cuts there.
        way(6, &[4, 9], None),
        way(7, &[5, 10], None),
    ];
    data.total_ways = data.ways.len();
    data
}

fn town(keep: KeepComponent) -> StreetGraph {
    build_graph(&loop_town(), &Profile::type2(), &BuildOptions { keep }).unwrap()
}

fn query<'a>(zones: &'a Zones, from: LonLat, to: LonLat, growth: BoxGrowth) -> RouteQuery<'a> {
    RouteQuery {
        from,
        to,
        params: HazardParams::default(),
        box_m: 5000.0,
        box_snap_m: 0.0,
        box_side_step_m: 0.0,
        snap_max_m: 50.0,
        zones,
        usage: None,
        bc: BcMode::Exact,
        growth,
    }
}

fn no_zones() -> Zones {
    Zones::from_geojson(
        r#"{"type":"FeatureCollection","features":[]}"#,
        ZoneSource::File("none".into()),
    )
    .unwrap()
}

/// The path is a walk along graph edges from the origin's node to the destination's.
fn assert_walk(g: &StreetGraph, o: &RouteOutcome) {
    for path in [&o.social, &o.shortest] {
        assert_eq!(path.nodes.len(), path.edges.len() + 1);
        for (i, &e) in path.edges.iter().enumerate() {
            assert_eq!(g.endpoints(e), (path.nodes[i], path.nodes[i + 1]));
        }
        assert!(path.length_m > 0.0);
    }
}

#[test]
fn a_box_that_cuts_the_way_back_grows() {
    let g = town(KeepComponent::default());
    let zones = no_zones();
    let cache = BcCache::new(4);
    // Eastbound fits the first box.
    let there = route(&g, &cache, &query(&zones, O, D, BoxGrowth::DEFAULT)).unwrap();
    assert_eq!(there.box_growth.steps, 0);
    assert!(!there.box_growth.grew() && there.box_growth.reason.is_none());
    assert_eq!(there.box_growth.used_m, 5000.0);
    // Westbound only by the loop 3.2 km north: one x1.5 step (7.5 km).
    let back = route(&g, &cache, &query(&zones, D, O, BoxGrowth::DEFAULT)).unwrap();
    let b = &back.box_growth;
    assert_eq!((b.tried_m, b.steps, b.whole_graph), (5000.0, 1, false));
    assert!((b.used_m - 7500.0).abs() < 1e-6, "{}", b.used_m);
    assert_eq!(back.square.side_m, b.used_m);
    assert!(
        b.reason
            .as_deref()
            .unwrap()
            .contains("no path within the 5000 m box"),
        "{b:?}"
    );
    assert_walk(&g, &back);
    assert!(
        back.shortest.length_m > 10_000.0,
        "{}",
        back.shortest.length_m
    );
    // The study's fixed box: no route, saying why.
    let err = route(&g, &cache, &query(&zones, D, O, BoxGrowth::NONE)).unwrap_err();
    match err {
        RouteError::NoRoute { side_m, reason, .. } => {
            assert_eq!(side_m, 5000.0);
            assert!(reason.contains("box_growth = 1"), "{reason}");
        }
        e => panic!("{e}"),
    }
}

#[test]
fn different_components_answer_no_route_at_once() {
    let g = town(KeepComponent::LargestWeak);
    assert!(g.component_count() > 1);
    let s = at(0.0, -1000.0);
    let zones = no_zones();
    let cache = BcCache::new(4);
    // S reaches O (S -> middle -> ... -> O) but nothing leads back to S.
    let spur = route(&g, &cache, &query(&zones, s, O, BoxGrowth::DEFAULT)).unwrap();
    assert!(spur.box_growth.grew());
    let before = cache.stats();
    let err = route(&g, &cache, &query(&zones, O, s, BoxGrowth::DEFAULT)).unwrap_err();
    match err {
        RouteError::NoRoute { side_m, reason, .. } => {
            assert_eq!(side_m, 0.0, "no box was tried");
            assert!(reason.contains("strongly connected component"), "{reason}");
        }
        e => panic!("{e}"),
    }
    assert_eq!(cache.stats(), before, "no box was looked up or computed");
}

#[test]
fn growth_stops_at_the_caps_and_falls_back_to_the_whole_graph() {
    let g = town(KeepComponent::default());
    let zones = no_zones();
    // The side cap: no larger box than the first, which lends its betweenness.
    let caps = BcCaps {
        max_side_m: 5000.0,
        max_nodes: usize::MAX,
    };
    let cache = BcCache::bounded(4, usize::MAX, caps);
    let o = route(&g, &cache, &query(&zones, D, O, BoxGrowth::DEFAULT)).unwrap();
    let b = &o.box_growth;
    assert_eq!(
        (b.steps, b.whole_graph, b.used_m),
        (0, true, 5000.0),
        "{b:?}"
    );
    assert!(
        b.reason.as_deref().unwrap().contains("whole network"),
        "{b:?}"
    );
    assert_eq!(o.subnet_nodes, g.node_count());
    assert_walk(&g, &o);

    // The node cap: exactly the first box's nodes, so the first growth step is refused.
    let first = SquareBox::new(
        LonLat::new((O.lon + D.lon) / 2.0, (O.lat + D.lat) / 2.0),
        5000.0,
    );
    let caps = BcCaps {
        max_side_m: f64::INFINITY,
        max_nodes: SubNetwork::estimate_nodes(&g, &first.bbox),
    };
    let cache = BcCache::bounded(4, usize::MAX, caps);
    let o = route(&g, &cache, &query(&zones, D, O, BoxGrowth::DEFAULT)).unwrap();
    assert!(
        o.box_growth.whole_graph && o.box_growth.steps == 0,
        "{:?}",
        o.box_growth
    );

    // The growth limit: one step clamped to 6 km (which still cuts the loop at 3.2 km
    // north), then the whole graph with the 6 km box's betweenness.
    let cache = BcCache::new(4);
    let growth = BoxGrowth {
        factor: 1.5,
        max_side_m: 6000.0,
    };
    let o = route(&g, &cache, &query(&zones, D, O, growth)).unwrap();
    let b = &o.box_growth;
    assert_eq!((b.steps, b.whole_graph), (1, true), "{b:?}");
    assert!((b.used_m - 6000.0).abs() < 1e-6, "{b:?}");
    assert!((o.square.side_m - 6000.0).abs() < 1e-6);
}

/// A grid of `n x n` nodes 700 m apart whose streets are one-way either way or two-way,
/// at random from `seed`.
fn random_grid(n: i64, seed: u64) -> OsmData {
    let mut data = OsmData::default();
    let id = |i: i64, j: i64| i * n + j + 1;
    for i in 0..n {
        for j in 0..n {
            data.nodes
                .insert(OsmNodeId(id(i, j)), at(i as f64 * 700.0, j as f64 * 700.0));
        }
    }
    // SplitMix64: a small deterministic generator, enough to orient streets.
    let mut state = seed;
    let mut next = move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    };
    let mut w = 0;
    for i in 0..n {
        for j in 0..n {
            for (di, dj) in [(1, 0), (0, 1)] {
                if i + di >= n || j + dj >= n {
                    continue;
                }
                let oneway = match next() % 5 {
                    0 | 1 => Some("yes"),
                    2 | 3 => Some("-1"),
                    _ => None,
                };
                w += 1;
                data.ways
                    .push(way(w, &[id(i, j), id(i + di, j + dj)], oneway));
            }
        }
    }
    data.total_ways = data.ways.len();
    data
}

#[test]
fn every_pair_in_one_component_gets_a_route() {
    let zones = no_zones();
    let mut grown = 0;
    let mut whole = 0;
    for seed in 1..=3 {
        let g = build_graph(
            &random_grid(8, seed),
            &Profile::type2(),
            &BuildOptions::default(),
        )
        .unwrap();
        assert_eq!(
            g.component_count(),
            1,
            "the build keeps the largest component"
        );
        // Caps that stop growth early for far pairs, so that the fallback is exercised too.
        let caps = BcCaps {
            max_side_m: 4000.0,
            max_nodes: usize::MAX,
        };
        let cache = BcCache::bounded(8, usize::MAX, caps);
        let pairs = shyway_core::evaluate::sample_pairs(&g, 40, 500.0, 2500.0, seed);
        assert!(pairs.len() >= 20, "{}", pairs.len());
        for (a, b) in pairs {
            let mut q = query(&zones, g.node(a).pos, g.node(b).pos, BoxGrowth::DEFAULT);
            q.box_m = 1500.0;
            let o = route(&g, &cache, &q).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            assert_eq!(o.social.nodes[0], a);
            assert_eq!(*o.social.nodes.last().unwrap(), b);
            assert_walk(&g, &o);
            grown += usize::from(o.box_growth.grew());
            whole += usize::from(o.box_growth.whole_graph);
            // The search ran on a box within the caps, or on the whole graph.
            assert!(o.box_growth.used_m <= 4000.0 + 1e-6);
        }
    }
    assert!(grown > 0 && whole > 0, "grown {grown}, whole graph {whole}");
}
