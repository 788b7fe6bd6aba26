//! Routing on the real Milan extract with the city's zones.

use shyway_core::route::{SubnetBc, score_edges};
use shyway_core::subnet::SquareBox;
use shyway_core::zones::{ZoneSource, Zones};
use shyway_core::{
    BcCache, BcMode, BoxGrowth, BuildOptions, HazardParams, LonLat, Penalty, Profile, RouteError,
    RouteQuery, StreetGraph, build_graph, read_pbf, route,
};
use std::path::PathBuf;
use std::sync::OnceLock;

fn repo(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(p)
}

fn milan() -> &'static (StreetGraph, StreetGraph, Zones) {
    static CITY: OnceLock<(StreetGraph, StreetGraph, Zones)> = OnceLock::new();
    CITY.get_or_init(|| {
        let bytes = std::fs::read(repo("config/milan.osm.pbf")).unwrap();
        let data = read_pbf(bytes.as_slice()).unwrap();
        let t1 = build_graph(&data, &Profile::type1(), &BuildOptions::default()).unwrap();
        let t2 = build_graph(&data, &Profile::type2(), &BuildOptions::default()).unwrap();
        let text = std::fs::read_to_string(repo("config/milan-zones.geojson")).unwrap();
        (
            t1,
            t2,
            Zones::from_geojson(&text, ZoneSource::File("milan".into())).unwrap(),
        )
    })
}

fn query(zones: &Zones, from: LonLat, to: LonLat) -> RouteQuery<'_> {
    RouteQuery {
        from,
        to,
        params: HazardParams::default(),
        box_m: 5000.0,
        box_snap_m: 0.0,
        box_side_step_m: 0.0,
        snap_max_m: 300.0,
        zones,
        usage: None,
        bc: BcMode::Exact,
        growth: BoxGrowth::DEFAULT,
    }
}

// Castello Sforzesco to Porta Venezia, across the pedestrian centre.
const CASTELLO: LonLat = LonLat::new(9.1795, 45.4705);
const VENEZIA: LonLat = LonLat::new(9.2050, 45.4745);
const DUOMO: LonLat = LonLat::new(9.1900, 45.4642);

#[test]
fn social_route_is_cheaper_under_its_weights_and_never_shorter() {
    let (g1, g2, zones) = milan();
    let cache = BcCache::new(8);
    for g in [g1, g2] {
        let o = route(g, &cache, &query(zones, CASTELLO, VENEZIA)).unwrap();
        assert!(o.social.length_m >= o.shortest.length_m - 1e-6);
        assert!((o.lsp_m - o.shortest.length_m).abs() < 1e-6);
        assert!(
            o.social.cost <= o.shortest.cost + 1e-6,
            "{} vs {}",
            o.social.cost,
            o.shortest.cost
        );
        assert!(o.increment_pct >= 0.0);
        assert_eq!(o.social.nodes.len(), o.social.edges.len() + 1);
        // The hazard model must steer away from the shared-space core.
        assert!(o.social_exposure.band_m[0] <= o.shortest_exposure.band_m[0] + 1e-6);
        assert!(o.social_exposure.score_sum <= o.shortest_exposure.score_sum + 1e-9);
        assert!(
            o.subnet_nodes > 1000,
            "a 5 km box of central Milan: {}",
            o.subnet_nodes
        );
    }
}

#[test]
fn astar_equals_dijkstra_under_the_same_weights() {
    let (g1, _, zones) = milan();
    let cache = BcCache::new(8);
    let targets = [
        VENEZIA,
        LonLat::new(9.1700, 45.4550),
        LonLat::new(9.2000, 45.4550),
        LonLat::new(9.1880, 45.4820),
    ];
    for penalty in [Penalty::PerEdge, Penalty::PerMetre { factor: 10.0 }] {
        for to in targets {
            let mut q = query(zones, DUOMO, to);
            q.params.penalty = penalty;
            let o = route(g1, &cache, &q).unwrap();
            // Plain Dijkstra with equation (2)'s weights on the same sub-network.
            let square = o.square;
            let (sub, hit) = cache.get(g1, square, BcMode::Exact);
            assert!(hit);
            let scores = score_edges(g1, &sub, zones, &q.params, None);
            let csr = &sub.net.csr;
            let lo = sub.net.local(o.social.nodes[0]).unwrap();
            let ld = sub.net.local(*o.social.nodes.last().unwrap()).unwrap();
            let (cost, _) = shyway_betweenness::dijkstra(csr, lo, ld, |e| {
                let len = csr.length(e);
                len + q
                    .params
                    .penalty_m(scores.score(e as usize), len, o.lsp_m, false)
            })
            .unwrap();
            assert!(
                (cost - o.social.cost).abs() < 1e-6 * cost,
                "{cost} vs {}",
                o.social.cost
            );
        }
    }
}

#[test]
fn the_cache_serves_the_second_query_of_a_box() {
    let (g1, _, zones) = milan();
    let cache = BcCache::new(4);
    let a = route(g1, &cache, &query(zones, CASTELLO, VENEZIA)).unwrap();
    let b = route(g1, &cache, &query(zones, CASTELLO, VENEZIA)).unwrap();
    assert!(!a.bc_cached && b.bc_cached);
    assert_eq!(a.social, b.social);
    assert_eq!(cache.stats(), (1, 1));
}

#[test]
fn far_points_and_bad_parameters_are_errors() {
    let (g1, _, zones) = milan();
    let cache = BcCache::new(1);
    let sea = LonLat::new(12.0, 44.0);
    assert!(matches!(
        route(g1, &cache, &query(zones, sea, DUOMO)),
        Err(RouteError::TooFar {
            which: "origin",
            ..
        })
    ));
    let mut q = query(zones, CASTELLO, VENEZIA);
    q.params.haz[0] = f64::NAN;
    assert!(matches!(route(g1, &cache, &q), Err(RouteError::Invalid(_))));
    assert!(matches!(
        route(g1, &cache, &query(zones, DUOMO, DUOMO)),
        Err(RouteError::SamePoint(_))
    ));
}

/// The betweenness of a real Milan sub-network equals NetworkX's
/// `edge_betweenness_centrality(G, weight="length", normalized=True)`.
#[test]
fn subnetwork_betweenness_equals_networkx() {
    let (g1, g2, _) = milan();
    let dir = std::env::temp_dir().join(format!("shyway-bc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (g, side) in [(g1, 700.0), (g2, 1200.0)] {
        let sub = SubnetBc::compute(g, SquareBox::new(DUOMO, side), BcMode::Exact);
        let edges: Vec<(u32, u32, f64)> = (0..sub.net.edge_count() as u32)
            .map(|e| sub.net.csr.edge(e))
            .collect();
        assert!(sub.net.node_count() > 150, "{} nodes", sub.net.node_count());
        let input = dir.join("graph.json");
        let output = dir.join("bc.json");
        std::fs::write(
            &input,
            serde_json::json!({"n": sub.net.node_count(), "edges": edges}).to_string(),
        )
        .unwrap();
        let status =
            std::process::Command::new(std::env::var("SHYWAY_PYTHON").unwrap_or("python3".into()))
                .arg(repo("tests/reference/bc/networkx_bc.py"))
                .args([&input, &output])
                .args(["--what", "edges"])
                .status()
                .expect("python3 runs");
        assert!(
            status.success(),
            "networkx reference failed (pip install -r tests/reference/requirements.txt)"
        );
        let out: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&output).unwrap()).unwrap();
        let want: Vec<f64> = out["edge_bc"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(want.len(), sub.bc_raw.len());
        let mut worst = 0.0f64;
        for (a, b) in sub.bc_raw.iter().zip(&want) {
            let d = (a - b).abs();
            assert!(d <= 1e-12 + 1e-9 * b.abs(), "{a} vs {b}");
            worst = worst.max(d);
        }
        eprintln!(
            "{} nodes, {} edges: max |bc - networkx| = {worst:e}",
            sub.net.node_count(),
            sub.net.edge_count()
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A box keeps its edges' zone distances per zone set: a second query with the same zones
/// reuses them, other zones get their own, and both equal a fresh computation.
#[test]
fn zone_distances_are_kept_per_zone_set() {
    let (_, g2, zones) = milan();
    let sub = SubnetBc::compute(g2, SquareBox::new(DUOMO, 1500.0), BcMode::Exact);
    let first = sub.zone_distances(g2, zones);
    assert!(std::sync::Arc::ptr_eq(
        &first,
        &sub.zone_distances(g2, zones)
    ));
    assert!(first.zone_m.iter().any(|&d| d < 100.0));
    // Same zones under another name: same fingerprint.
    let mut renamed = zones.clone();
    renamed.source = ZoneSource::Request;
    assert!(std::sync::Arc::ptr_eq(
        &first,
        &sub.zone_distances(g2, &renamed)
    ));
    // One zone moved ~1 km: other distances, computed afresh.
    let mut moved = zones.clone();
    if let shyway_core::zones::ZoneShape::Point(p) = &mut moved.zones[0].shape {
        p.lat += 0.01;
    }
    assert_ne!(zones.fingerprint(), moved.fingerprint());
    let other = sub.zone_distances(g2, &moved);
    assert!(!std::sync::Arc::ptr_eq(&first, &other));
    let fresh = SubnetBc::compute(g2, SquareBox::new(DUOMO, 1500.0), BcMode::Exact);
    assert_eq!(*fresh.zone_distances(g2, &moved), *other);
    assert_eq!(*fresh.zone_distances(g2, zones), *first);
    // Both sets are kept.
    assert!(std::sync::Arc::ptr_eq(
        &first,
        &sub.zone_distances(g2, zones)
    ));
    assert!(std::sync::Arc::ptr_eq(
        &other,
        &sub.zone_distances(g2, &moved)
    ));
    // Scores read the kept distances.
    let scores = score_edges(g2, &sub, &moved, &HazardParams::default(), None);
    assert!(std::sync::Arc::ptr_eq(&scores.distances, &other));
}

/// The detour cap: a social route longer than `max_detour x L_sp` is replaced by the route
/// under scaled-down penalties that fits, and the outcome says the cap bound.
#[test]
fn detour_cap_binds_and_keeps_the_route_within_it() {
    let (g1, _, zones) = milan();
    let cache = BcCache::new(8);
    let mut q = query(zones, CASTELLO, VENEZIA);
    q.params = HazardParams::preset("table1-col1").unwrap();
    let free = route(g1, &cache, &q).unwrap();
    assert!(!free.detour.bound && free.detour.scale == 1.0);
    assert!(free.increment_pct > 2.0, "{}", free.increment_pct);
    // A cap below the uncapped increment binds.
    let cap = 1.0 + free.increment_pct / 200.0;
    q.params.max_detour = cap;
    let capped = route(g1, &cache, &q).unwrap();
    assert!(capped.detour.bound);
    assert!(capped.detour.scale < 1.0 && capped.detour.scale >= 0.0);
    assert!(capped.social.length_m <= cap * capped.lsp_m + 1e-6);
    assert!(capped.social.length_m >= capped.shortest.length_m - 1e-6);
    // Under the full weights it costs at least the free social route (that one is optimal).
    assert!(capped.social.cost >= free.social.cost - 1e-6);
    // A cap the route already fits changes nothing.
    q.params.max_detour = 1.0 + free.increment_pct / 100.0 + 0.01;
    let loose = route(g1, &cache, &q).unwrap();
    assert!(!loose.detour.bound);
    assert_eq!(loose.social.edges, free.social.edges);
}
