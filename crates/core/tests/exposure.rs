//! Social routes against shortest routes on several real cities, zones from their maps.
//!
//! A social route promises one thing: its penalty (`Exposure::penalty_m`, cost minus
//! length) is no higher than the shortest route's. A route minimises length + penalty and
//! is at least as long as the shortest, so this holds for any additive costing: the
//! study's equation 2 (per edge, `score x L_sp`) and the default exposure costing (per
//! metre). Neither promises fewer metres of each kind: equation 2 counts per edge, so a
//! route of fewer, longer edges near a zone can score less with more metres there, and any
//! weighted sum may trade metres of one hazard for more of another. So the check is: every
//! pair where the social route has more inner-band or main-road metres is explained by the
//! detour cap, a tie in length, or a lower penalty (what the search guarantees: this fails
//! if costing or search break it); the social route is never longer than the cap; and the
//! shares per city and costing are printed (`--nocapture`). tests/load/promise.py measures
//! the shares against issue 23's targets with the service.

use shyway_core::zones::zones_from_map;
use shyway_core::{
    BcCache, BcMode, BoxGrowth, BuildOptions, HazardParams, LonLat, NodeIx, Profile, RouteQuery,
    StreetGraph, Zones, build_graph, read_pbf, route,
};
use std::path::PathBuf;

/// More than this many metres counts as more (edge lengths are rounded nowhere, but two
/// routes of equal length may differ in the last bits).
const MORE_M: f64 = 0.5;

fn path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

fn load(file: &PathBuf) -> (StreetGraph, Zones) {
    let bytes = std::fs::read(file).unwrap();
    let data = read_pbf(bytes.as_slice()).unwrap();
    let graph = build_graph(&data, &Profile::type2(), &BuildOptions::default()).unwrap();
    (graph, zones_from_map(&data))
}

/// Seeded pairs of graph nodes 0.5-3 km apart (xorshift: no dependency, same pairs on every
/// machine).
fn pairs(graph: &StreetGraph, n: usize, seed: u64) -> Vec<(LonLat, LonLat)> {
    let mut s = seed | 1;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    let nodes = graph.node_count() as u64;
    let mut out = Vec::new();
    for _ in 0..n * 200 {
        if out.len() == n {
            break;
        }
        let a = graph.node(NodeIx((next() % nodes) as u32)).pos;
        let b = graph.node(NodeIx((next() % nodes) as u32)).pos;
        let d = shyway_core::geometry::haversine_m(a, b);
        if (500.0..3000.0).contains(&d) {
            out.push((a, b));
        }
    }
    out
}

#[derive(Default, Debug)]
struct Shares {
    routed: usize,
    inner: [usize; 3],
    main: [usize; 3],
    capped: usize,
    explained_by_score: usize,
}

fn compare(more: f64, less: f64) -> usize {
    if more > less + MORE_M {
        2
    } else if more + MORE_M < less {
        0
    } else {
        1
    }
}

fn check_city(name: &str, file: &PathBuf, n: usize) -> Shares {
    let (graph, zones) = load(file);
    let mut shares = Shares::default();
    for preset in ["exposure", "study"] {
        // The service's default cap (config/shyway.toml); the core's default has none.
        let params = HazardParams {
            max_detour: 1.5,
            ..HazardParams::preset(preset).unwrap()
        };
        let s = check_costing(&format!("{name} ({preset})"), &graph, &zones, &params, n);
        shares.routed += s.routed;
    }
    shares
}

fn check_costing(
    name: &str,
    graph: &StreetGraph,
    zones: &Zones,
    params: &HazardParams,
    n: usize,
) -> Shares {
    let cache = BcCache::new(4);
    let mut shares = Shares::default();
    for (i, (from, to)) in pairs(graph, n, 0x5eed + n as u64).into_iter().enumerate() {
        let q = RouteQuery {
            from,
            to,
            params: params.clone(),
            box_m: 3000.0,
            box_snap_m: 500.0,
            box_side_step_m: 0.0,
            snap_max_m: 100.0,
            zones,
            usage: None,
            bc: BcMode::Sampled {
                sources: 48,
                seed: 7,
            },
            growth: BoxGrowth::DEFAULT,
        };
        let Ok(o) = route(graph, &cache, &q) else {
            continue;
        };
        shares.routed += 1;
        let (s, p) = (&o.social_exposure, &o.shortest_exposure);
        let (ls, lp) = (o.social.length_m, o.shortest.length_m);
        let what =
            format!("{name} pair {i}: social {ls:.1} m vs shortest {lp:.1} m, {s:?} vs {p:?}");
        assert!(ls + 1e-6 >= lp, "{what}");
        assert!(
            ls <= params.max_detour * o.lsp_m + 1e-6,
            "{what}: over the {}x cap",
            params.max_detour
        );
        // What the route minimises beside its length never gets worse.
        assert!(s.penalty_m <= p.penalty_m * (1.0 + 1e-9) + 1e-6, "{what}");
        let inner = compare(s.band_m[0], p.band_m[0]);
        let main = compare(s.main_road_m, p.main_road_m);
        shares.inner[inner] += 1;
        shares.main[main] += 1;
        shares.capped += o.detour.bound as usize;
        if inner == 2 || main == 2 {
            let tie = (ls - lp).abs() <= MORE_M;
            let by_score = s.penalty_m < p.penalty_m - 1e-6;
            assert!(tie || o.detour.bound || by_score, "{what}: unexplained");
            shares.explained_by_score += (by_score && !tie && !o.detour.bound) as usize;
        }
    }
    eprintln!(
        "{name}: {} routed; inner band fewer/equal/more {:?}; main road {:?}; cap bound {}; \
         more metres explained by a lower penalty {}",
        shares.routed, shares.inner, shares.main, shares.capped, shares.explained_by_score
    );
    shares
}

#[test]
fn small_extracts_keep_the_promise() {
    let mut routed = 0;
    for name in ["delhi_ina", "kotka_clipped", "aguascalientes"] {
        routed += check_city(name, &path(&format!("tests/fixtures/{name}.osm.pbf")), 12).routed;
    }
    assert!(routed >= 12, "{routed} pairs routed");
}

#[test]
fn shared_cities_keep_the_promise() {
    let mut seen = 0;
    for name in [
        "porto",
        "porto_alegre",
        "sao_paulo",
        "helsinki",
        "delhi_hauz_khas",
    ] {
        let file = path(&format!("../shared/osm/{name}.osm.pbf"));
        if !file.exists() {
            eprintln!("skipped {name}: {} absent", file.display());
            continue;
        }
        let s = check_city(name, &file, 20);
        assert!(s.routed >= 3, "{name}: {} pairs routed", s.routed);
        seen += 1;
    }
    eprintln!("{seen} shared cities checked");
}
