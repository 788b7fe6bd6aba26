//! Last-resort ways (type1's primary roads): kept where the rest of the network has no
//! alternative, left out where a street runs alongside.

use shyway_core::osm::{OsmData, OsmWay};
use shyway_core::{
    BuildOptions, KeepComponent, LonLat, OsmNodeId, OsmWayId, Profile, StreetGraph, build_graph,
    read_pbf,
};
use std::path::PathBuf;

/// Two residential streets 900 m apart joined only by a primary bridge; a primary running
/// alongside the west street; a primary spur off the east street that leads nowhere.
fn river_town() -> OsmData {
    let mut data = OsmData::default();
    let at = |x: f64, y: f64| LonLat::new(x * 0.001, 45.0 + y * 0.001);
    for (id, pos) in [
        (1, at(0.0, 0.0)),
        (2, at(1.0, 0.0)),
        (3, at(2.0, 0.0)),
        (4, at(14.0, 0.0)),
        (5, at(15.0, 0.0)),
        (6, at(16.0, 0.0)),
        (10, at(8.0, 0.0)),
        (11, at(1.0, 0.2)),
        (12, at(16.0, 3.0)),
    ] {
        data.nodes.insert(OsmNodeId(id), pos);
    }
    let way = |id: i64, highway: &str, nodes: &[i64]| OsmWay {
        id: OsmWayId(id),
        nodes: nodes.iter().map(|&n| OsmNodeId(n)).collect(),
        tags: vec![("highway".into(), highway.into())],
    };
    data.ways = vec![
        way(1, "residential", &[1, 2, 3]),
        way(2, "residential", &[4, 5, 6]),
        way(100, "primary", &[3, 10, 4]),
        way(101, "primary", &[1, 11, 3]),
        way(102, "primary", &[6, 12]),
    ];
    data.total_ways = data.ways.len();
    data
}

fn ways_in(g: &StreetGraph) -> Vec<i64> {
    let mut ids: Vec<i64> = g.edges().map(|(_, _, _, e)| e.way_id().0).collect();
    ids.sort_unstable();
    ids.dedup();
    ids
}

#[test]
fn last_resort_ways_fill_gaps_only() {
    let data = river_town();
    let g = build_graph(&data, &Profile::type1(), &BuildOptions::default()).unwrap();
    assert_eq!(
        ways_in(&g),
        vec![1, 2, 100],
        "the bridge joins the two sides"
    );
    let r = g.report();
    // The bridge (~940 m) is kept; the parallel primary (~160 m) and the spur (~330 m) are not.
    assert!((900.0..1000.0).contains(&r.last_resort_kept_m), "{r:?}");
    assert!((400.0..600.0).contains(&r.last_resort_dropped_m), "{r:?}");

    // Without last-resort classes the two sides are apart: only one is kept.
    let none = Profile {
        last_resort: Vec::new(),
        ..Profile::type1()
    };
    let g = build_graph(&data, &none, &BuildOptions::default()).unwrap();
    assert_eq!(ways_in(&g).len(), 1);
    assert_eq!(g.report().components_dropped, 1);

    // An alternative longer than the extra allowed does not count: a street around, 4.5 km
    // longer than the bridge, leaves it needed at 1 km extra, not at 5 km.
    let mut data = river_town();
    let around = |x: f64, y: f64| LonLat::new(x * 0.001, 45.0 + y * 0.001);
    for (id, pos) in [(20, around(2.0, -20.0)), (21, around(14.0, -20.0))] {
        data.nodes.insert(OsmNodeId(id), pos);
    }
    data.ways.push(OsmWay {
        id: OsmWayId(3),
        nodes: [3, 20, 21, 4].map(OsmNodeId).to_vec(),
        tags: vec![("highway".into(), "residential".into())],
    });
    let g = build_graph(&data, &Profile::type1(), &BuildOptions::default()).unwrap();
    assert!(ways_in(&g).contains(&100), "needed at 1 km extra");
    let lenient = Profile {
        last_resort_extra_m: 5000.0,
        ..Profile::type1()
    };
    let g = build_graph(&data, &lenient, &BuildOptions::default()).unwrap();
    assert!(
        !ways_in(&g).contains(&100),
        "the street around counts at 5 km extra"
    );
}

/// Type2 rides pedestrian streets and footways only where a PMD key lets it in.
#[test]
fn fast_pmds_keep_off_pedestrian_streets_unless_allowed() {
    let p = Profile::type2();
    let tags = |pairs: &[(&'static str, &'static str)]| pairs.to_vec();
    assert!(!p.accepts(&tags(&[("highway", "pedestrian")])));
    assert!(p.accepts(&tags(&[("highway", "pedestrian"), ("bicycle", "yes")])));
    assert!(p.accepts(&tags(&[("highway", "footway"), ("bicycle", "designated")])));
    assert!(!p.accepts(&tags(&[("highway", "footway"), ("bicycle", "no")])));
    assert!(p.accepts(&tags(&[
        ("highway", "pedestrian"),
        ("electric_scooter", "yes")
    ])));
    assert!(Profile::type1().accepts(&tags(&[("highway", "pedestrian")])));
}

/// On a real city with a river, rail lines and ring roads: neither all nor none of its
/// primary roads are kept for type1 (Porto, when the shared extracts are present; measured
/// 436 km kept, 230 km left out, of which many are the only road between villages).
#[test]
fn porto_keeps_the_primary_roads_type1_needs() {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/osm/porto.osm.pbf");
    if !file.exists() {
        eprintln!("skipped: {} absent", file.display());
        return;
    }
    let data = read_pbf(std::fs::read(&file).unwrap().as_slice()).unwrap();
    let keep = BuildOptions {
        keep: KeepComponent::LargestStrong,
    };
    let g = build_graph(&data, &Profile::type1(), &keep).unwrap();
    let r = g.report();
    eprintln!(
        "porto type1: {:.1} km of primary kept, {:.1} km left out; {} nodes",
        r.last_resort_kept_m / 1e3,
        r.last_resort_dropped_m / 1e3,
        r.nodes
    );
    assert!(r.last_resort_kept_m > 10_000.0, "{r:?}");
    assert!(r.last_resort_dropped_m > 10_000.0, "{r:?}");
}
