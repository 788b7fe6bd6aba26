//! Zones derived from the map, on small real extracts (tests/fixtures) and, when present,
//! on the shared city extracts (../shared/osm, skipped when absent).

use shyway_core::zones::zones_from_map;
use shyway_core::{OsmData, ZoneKind, ZoneSource, Zones, read_pbf};
use std::path::PathBuf;

fn read(path: &PathBuf) -> OsmData {
    let bytes = std::fs::read(path).expect("extract present");
    read_pbf(bytes.as_slice()).expect("extract decodes")
}

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures")
        .join(name)
}

fn shared(name: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/osm")
        .join(name);
    p.exists().then_some(p)
}

fn signals(data: &OsmData) -> usize {
    data.zone_nodes
        .iter()
        .filter(|n| {
            n.tags
                .iter()
                .any(|(k, v)| k == "highway" && v == "traffic_signals")
        })
        .count()
}

/// The counts every derivation must satisfy: each zone's tag is in the report, zones by tag
/// add up, no kind has more zones than objects read, and the GeoJSON reads back equal.
fn check(zones: &Zones) {
    let r = zones.report.as_ref().expect("a report");
    assert_eq!(r.zone_tags.len(), zones.zones.len());
    let by_tag: usize = r.by_tag.iter().map(|t| t.zones).sum();
    assert_eq!(by_tag, zones.zones.len());
    for kind in [
        ZoneKind::SharedSpace,
        ZoneKind::Intersection,
        ZoneKind::ChargingStation,
    ] {
        let rows = r.by_tag.iter().filter(|t| t.kind == kind);
        let (z, o): (usize, usize) = rows.fold((0, 0), |(z, o), t| (z + t.zones, o + t.objects));
        assert_eq!(z, zones.count(kind));
        if kind != ZoneKind::SharedSpace {
            assert!(z <= o, "{kind:?}: {z} zones from {o} objects");
        }
    }
    let text = serde_json::to_string(&zones.to_geojson()).unwrap();
    let back = Zones::from_geojson(&text, ZoneSource::File("round trip".into()))
        .expect("the written zones read back");
    assert_eq!(back.zones, zones.zones, "round trip");
}

#[test]
fn fixtures_give_plausible_counts_and_round_trip() {
    for name in [
        "delhi_ina.osm.pbf",
        "aguascalientes.osm.pbf",
        "kotka_clipped.osm.pbf",
    ] {
        let data = read(&fixture(name));
        let zones = zones_from_map(&data);
        check(&zones);
        let n = zones.count(ZoneKind::Intersection);
        if signals(&data) >= 5 {
            assert!(n > 0, "{name}: {} signals, no intersection", signals(&data));
        }
        assert!(n <= signals(&data) + 50, "{name}: {n} intersections");
        eprintln!(
            "{name}: {} signals\n{}",
            signals(&data),
            zones.report.unwrap()
        );
    }
}

#[test]
fn porto_precincts_merge_its_pedestrian_ways() {
    let Some(path) = shared("porto.osm.pbf") else {
        eprintln!("skipped: ../shared/osm/porto.osm.pbf absent");
        return;
    };
    let data = read(&path);
    let ways = data
        .shared_space_features
        .iter()
        .filter(|f| f.reason == "highway=pedestrian")
        .count();
    assert!(ways > 1500, "{ways} pedestrian ways");
    let zones = zones_from_map(&data);
    check(&zones);
    let shared = zones.count(ZoneKind::SharedSpace);
    assert!(
        shared * 3 < data.shared_space_features.len(),
        "{shared} zones from {} members",
        data.shared_space_features.len()
    );
    assert!(zones.count(ZoneKind::Intersection) > 20);
    eprintln!("{}", zones.report.unwrap());
}
