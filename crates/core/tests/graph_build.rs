//! Graph building on small real extracts copied from shared/osm into tests/fixtures.

use shyway_core::geometry::{haversine_m, polyline_length_m};
use shyway_core::{BuildOptions, KeepComponent, Profile, StreetGraph, build_graph, read_pbf};
use std::collections::{HashMap, HashSet};
use std::path::PathBuf;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures")
        .join(name)
}

fn load(name: &str, profile: &Profile, keep: KeepComponent) -> StreetGraph {
    let bytes = std::fs::read(fixture(name)).expect("fixture present");
    let data = read_pbf(bytes.as_slice()).expect("fixture decodes");
    build_graph(&data, profile, &BuildOptions { keep }).expect("graph builds")
}

fn check_invariants(g: &StreetGraph) {
    let mut keys: HashMap<(u32, u32), HashSet<u16>> = HashMap::new();
    for (_, u, v, e) in g.edges() {
        assert!(e.geometry.len() >= 2);
        let (first, last) = (e.geometry[0], e.geometry[e.geometry.len() - 1]);
        assert_eq!(first, g.node(u).pos, "geometry starts at the source");
        assert_eq!(last, g.node(v).pos, "geometry ends at the target");
        assert!((e.length_m - polyline_length_m(&e.geometry)).abs() < 1e-6);
        assert!(e.length_m >= haversine_m(first, last) - 1e-6);
        assert!(
            keys.entry((u.0, v.0)).or_default().insert(e.key),
            "parallel keys distinct"
        );
    }
    let ids: HashSet<_> = g.nodes().map(|(_, n)| n.osm_id).collect();
    assert_eq!(ids.len(), g.node_count());
    for (ix, n) in g.nodes() {
        assert_eq!(g.node_by_osm(n.osm_id), Some(ix));
    }
}

#[test]
fn clipped_extract_builds_and_counts_missing_references() {
    let g = load(
        "kotka_clipped.osm.pbf",
        &Profile::type1(),
        KeepComponent::LargestStrong,
    );
    let r = g.report();
    assert!(r.skipped_refs > 0, "kotka is clipped: {r:?}");
    assert!(r.nodes > 100 && r.edges > 200, "{r:?}");
    check_invariants(&g);
}

#[test]
fn slow_profile_is_two_way_everywhere() {
    let g = load(
        "delhi_ina.osm.pbf",
        &Profile::type1(),
        KeepComponent::LargestStrong,
    );
    check_invariants(&g);
    let mut arcs: HashMap<(u32, u32), usize> = HashMap::new();
    for (_, u, v, _) in g.edges() {
        *arcs.entry((u.0, v.0)).or_default() += 1;
    }
    for ((u, v), n) in &arcs {
        assert_eq!(arcs.get(&(*v, *u)), Some(n), "reverse of {u}->{v}");
    }
}

#[test]
fn fast_profile_respects_oneway_and_stays_strongly_connected() {
    for name in [
        "aguascalientes.osm.pbf",
        "delhi_ina.osm.pbf",
        "kotka_clipped.osm.pbf",
    ] {
        let g = load(name, &Profile::type2(), KeepComponent::LargestStrong);
        check_invariants(&g);
        let sccs = petgraph::algo::kosaraju_scc(g.petgraph());
        assert_eq!(sccs.len(), 1, "{name}: one strongly connected component");
        let all = load(name, &Profile::type2(), KeepComponent::All);
        assert!(all.node_count() >= g.node_count());
        assert!(all.report().total_length_m >= g.report().total_length_m);
    }
}

#[test]
fn import_is_deterministic() {
    let a = load(
        "aguascalientes.osm.pbf",
        &Profile::type2(),
        KeepComponent::LargestStrong,
    );
    let b = load(
        "aguascalientes.osm.pbf",
        &Profile::type2(),
        KeepComponent::LargestStrong,
    );
    let ea: Vec<_> = a
        .edges()
        .map(|(_, u, v, e)| (u, v, e.way_id(), e.key))
        .collect();
    let eb: Vec<_> = b
        .edges()
        .map(|(_, u, v, e)| (u, v, e.way_id(), e.key))
        .collect();
    assert_eq!(ea, eb);
}

#[test]
fn bad_bytes_are_errors_not_panics() {
    let good = std::fs::read(fixture("delhi_ina.osm.pbf")).unwrap();
    assert!(read_pbf(&[][..]).is_err(), "empty");
    assert!(read_pbf(&b"not a pbf file at all"[..]).is_err(), "garbage");
    for cut in [10, 100, good.len() / 3, good.len() / 2, good.len() - 7] {
        assert!(read_pbf(&good[..cut]).is_err(), "truncated at {cut}");
    }
    let mut corrupt = good.clone();
    let mid = corrupt.len() / 2;
    for b in &mut corrupt[mid..mid + 64] {
        *b ^= 0x5a;
    }
    assert!(read_pbf(corrupt.as_slice()).is_err(), "corrupt");
}

#[test]
fn snapping_refuses_points_far_from_the_network() {
    let g = load(
        "delhi_ina.osm.pbf",
        &Profile::type1(),
        KeepComponent::LargestStrong,
    );
    let (_, n) = g.nodes().next().unwrap();
    let snap = g.snap(n.pos, 300.0).expect("a node snaps");
    assert!(snap.distance_m < 1.0);
    let far = shyway_core::LonLat::new(n.pos.lon + 0.1, n.pos.lat);
    let err = g.snap(far, 300.0).unwrap_err();
    assert!(err.distance_m > 300.0);
}

/// OSMnx's figures for the same file and filter (tests/reference/osm, by-way
/// simplification and largest strongly connected component, as Shyway builds).
fn osmnx_expected(file: &str, profile: &str) -> serde_json::Value {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/reference/osm/expected")
        .join(format!("{file}-{profile}-byway-scc.json"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn graphs_match_osmnx_on_the_same_extracts() {
    for file in ["kotka_clipped", "delhi_ina", "aguascalientes"] {
        // OSMnx has no last-resort rule: type1 is compared without it (its effect is
        // tested in tests/last_resort.rs).
        let type1 = Profile {
            last_resort: Vec::new(),
            ..Profile::type1()
        };
        for profile in [type1, Profile::type2()] {
            let g = load(
                &format!("{file}.osm.pbf"),
                &profile,
                KeepComponent::LargestStrong,
            );
            let want = osmnx_expected(file, &profile.name);
            let r = g.report();
            assert_eq!(
                r.nodes as u64,
                want["nodes"].as_u64().unwrap(),
                "{file} {}",
                profile.name
            );
            assert_eq!(
                r.edges as u64,
                want["edges"].as_u64().unwrap(),
                "{file} {}",
                profile.name
            );
            let km = want["length_m"].as_f64().unwrap();
            assert!(
                (r.total_length_m - km).abs() < 0.01 * 2.0 + 1e-6 * km,
                "{file}: {} vs {km}",
                r.total_length_m
            );
        }
    }
}
