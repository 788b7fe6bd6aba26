//! The zone field measured at load gives the distances a box measures for itself: on
//! Milan with its zones file, on a small real extract with zones from its map, and on Porto
//! (many merged precincts) when the shared extracts are present.

use shyway_core::hazard::ProjectedZones;
use shyway_core::route::SubnetBc;
use shyway_core::subnet::SquareBox;
use shyway_core::zones::{ZoneShape, ZoneSource, Zones, zones_from_map};
use shyway_core::{
    BcCache, BcMode, BuildOptions, HazardParams, LocalFrame, LonLat, Profile, StreetGraph,
    ZoneField, build_graph, read_pbf,
};
use std::path::PathBuf;
use std::sync::Arc;

fn repo(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(p)
}

fn load(path: &PathBuf, zones: Option<&str>) -> (StreetGraph, Zones) {
    let bytes = std::fs::read(path).expect("extract present");
    let data = read_pbf(bytes.as_slice()).unwrap();
    let graph = build_graph(&data, &Profile::type2(), &BuildOptions::default()).unwrap();
    let zones = match zones {
        Some(file) => {
            let text = std::fs::read_to_string(repo(file)).unwrap();
            Zones::from_geojson(&text, ZoneSource::File(file.into())).unwrap()
        }
        None => zones_from_map(&data),
    };
    (graph, zones)
}

/// Equal up to the frames' scale difference (a box frame is centred within 2.5 km of an
/// edge, a strip frame within 1 km: a few 1e-4 of the distance at these latitudes).
fn close(a: f64, b: f64) -> bool {
    (a.is_infinite() && b.is_infinite()) || (a - b).abs() <= 1e-3 * a.max(b) + 1e-6
}

/// Every edge and node of `square` reads from the field what the box measures itself, and
/// the HAZ bands and PA agree wherever a distance is not within the tolerance of a bound.
fn check_box(graph: &StreetGraph, zones: &Zones, field: &ZoneField, square: SquareBox) -> usize {
    let measured = SubnetBc::compute(
        graph,
        square,
        BcMode::Sampled {
            sources: 4,
            seed: 1,
        },
    );
    let looked_up = SubnetBc::compute(
        graph,
        square,
        BcMode::Sampled {
            sources: 4,
            seed: 1,
        },
    )
    .with_zone_field(Some(Arc::new(field.clone())));
    assert!(measured.zone_field_for(zones).is_none());
    assert!(looked_up.zone_field_for(zones).is_some());
    let (a, b) = (
        measured.zone_distances(graph, zones),
        looked_up.zone_distances(graph, zones),
    );
    assert_eq!(a.zone_m.len(), b.zone_m.len());
    let params = HazardParams::default();
    let near_bound = |d: f64| {
        (1..=3)
            .map(|k| k as f64 * params.band_m)
            .chain([params.pa_radius_m])
            .any(|bound| (d - bound).abs() <= 1e-3 * bound)
    };
    for i in 0..a.zone_m.len() {
        let e = measured.net.edges[i];
        assert!(
            close(a.zone_m[i], b.zone_m[i]),
            "edge {e:?}: zone {} measured, {} looked up",
            a.zone_m[i],
            b.zone_m[i]
        );
        assert!(
            close(a.intersection_m[i], b.intersection_m[i]),
            "edge {e:?}: intersection {} measured, {} looked up",
            a.intersection_m[i],
            b.intersection_m[i]
        );
        if !near_bound(a.zone_m[i]) {
            assert_eq!(
                params.haz_at(a.zone_m[i], params.band_m),
                params.haz_at(b.zone_m[i], params.band_m)
            );
        }
        if !near_bound(a.intersection_m[i]) {
            assert_eq!(
                params.pa_at(a.intersection_m[i]),
                params.pa_at(b.intersection_m[i])
            );
        }
    }
    let frame = LocalFrame::new(square.center);
    let projected = ProjectedZones::new(zones, &frame);
    for &n in &measured.net.nodes {
        let (m, f) = (
            projected.point_distances(graph.node(n).pos, &frame),
            field.node(n),
        );
        assert!(close(m.shared_space_m, f.shared_space_m), "node {n:?}");
        assert!(close(m.intersection_m, f.intersection_m), "node {n:?}");
    }
    a.zone_m
        .iter()
        .filter(|&&d| d < 3.0 * params.band_m)
        .count()
}

#[test]
fn milan_boxes_read_from_the_field_what_they_measure() {
    let (graph, zones) = load(
        &repo("config/milan.osm.pbf"),
        Some("config/milan-zones.geojson"),
    );
    let field = ZoneField::compute(&graph, &zones);
    assert!(field.is_for(&zones));
    assert!(field.strips >= 2, "{} strips", field.strips);
    let mut banded = 0;
    for centre in [
        LonLat::new(9.1900, 45.4642),
        LonLat::new(9.1650, 45.4800),
        LonLat::new(9.2200, 45.4450),
    ] {
        banded += check_box(&graph, &zones, &field, SquareBox::new(centre, 2000.0));
    }
    assert!(banded > 100, "{banded} edges in a band");
}

#[test]
fn map_zones_read_from_the_field_what_they_measure() {
    let (graph, zones) = load(&repo("tests/fixtures/delhi_ina.osm.pbf"), None);
    assert!(!zones.zones.is_empty());
    let field = ZoneField::compute(&graph, &zones);
    let c = graph.frame().origin();
    check_box(&graph, &zones, &field, SquareBox::new(c, 3000.0));
}

#[test]
fn porto_precincts_read_from_the_field_what_they_measure() {
    let path = repo("../shared/osm/porto.osm.pbf");
    if !path.exists() {
        eprintln!("skipped: ../shared/osm/porto.osm.pbf absent");
        return;
    }
    let (graph, zones) = load(&path, None);
    let field = ZoneField::compute(&graph, &zones);
    eprintln!(
        "porto: {} edges, {} strips, {:.0} ms",
        graph.edge_count(),
        field.strips,
        field.compute_ms
    );
    let banded = check_box(
        &graph,
        &zones,
        &field,
        SquareBox::new(LonLat::new(-8.6110, 41.1450), 2500.0),
    );
    assert!(banded > 500, "{banded} edges in a band");
}

/// A cache given a field hands it to its entries; a query with other zones measures them.
#[test]
fn the_cache_hands_the_field_to_its_entries() {
    let (graph, zones) = load(
        &repo("config/milan.osm.pbf"),
        Some("config/milan-zones.geojson"),
    );
    let field = Arc::new(ZoneField::compute(&graph, &zones));
    let cache = BcCache::new(4).with_zone_field("type2", Arc::clone(&field));
    let square = SquareBox::new(LonLat::new(9.1900, 45.4642), 1500.0);
    let (sub, _) = cache.get(
        &graph,
        square,
        BcMode::Sampled {
            sources: 4,
            seed: 1,
        },
    );
    assert!(sub.zone_field_for(&zones).is_some());
    let d = sub.zone_distances(&graph, &zones);
    for (i, &e) in sub.net.edges.iter().enumerate() {
        assert_eq!(d.zone_m[i], field.edge(e).shared_space_m);
    }
    let mut moved = zones.clone();
    if let ZoneShape::Point(p) = &mut moved.zones[0].shape {
        p.lat += 0.01;
    }
    assert!(sub.zone_field_for(&moved).is_none());
    let fresh = SubnetBc::compute(
        &graph,
        square,
        BcMode::Sampled {
            sources: 4,
            seed: 1,
        },
    );
    assert_eq!(
        *sub.zone_distances(&graph, &moved),
        *fresh.zone_distances(&graph, &moved)
    );
}
