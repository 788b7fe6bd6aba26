//! Network planning on a small real extract: flows add up exactly, box grouping and thread
//! count change nothing, and merged shards equal a single run bit for bit.

use shyway_core::flows::od::{OdPair, sample_od};
use shyway_core::flows::{
    FlowOptions, FlowResult, FlowScenario, Shard, run_flows_until, run_scenarios_until,
};
use shyway_core::zones::zones_from_map;
use shyway_core::{
    BcCache, BcMode, BuildOptions, Cancel, HazardParams, Profile, StreetGraph, Zones, build_graph,
    read_pbf,
};
use std::sync::OnceLock;

fn city() -> &'static (StreetGraph, Zones) {
    static CITY: OnceLock<(StreetGraph, Zones)> = OnceLock::new();
    CITY.get_or_init(|| {
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/fixtures/kotka_clipped.osm.pbf");
        let data = read_pbf(std::fs::File::open(path).unwrap()).unwrap();
        let g = build_graph(&data, &Profile::type1(), &BuildOptions::default()).unwrap();
        let mut zones = zones_from_map(&data);
        // Shared spaces on a few nodes, so that routes pass zones whatever the map tags.
        let step = (g.node_count() / 7).max(1);
        let features: Vec<String> = (0..g.node_count())
            .step_by(step)
            .map(|i| {
                let p = g.node(shyway_core::NodeIx(i as u32)).pos;
                format!(
                    r#"{{"type":"Feature","properties":{{"kind":"shared_space"}},"geometry":{{"type":"Point","coordinates":[{},{}]}}}}"#,
                    p.lon, p.lat
                )
            })
            .collect();
        let extra = Zones::from_geojson(
            &format!(r#"{{"type":"FeatureCollection","features":[{}]}}"#, features.join(",")),
            shyway_core::ZoneSource::Request,
        )
        .unwrap();
        zones.zones.extend(extra.zones);
        (g, zones)
    })
}

fn pairs() -> Vec<OdPair> {
    let (g, _) = city();
    let mut p = sample_od(g, 60, 200.0, 1500.0, 3);
    // Weights that do not add exactly in floating point, and pairs that fail.
    for (i, x) in p.iter_mut().enumerate() {
        x.trips = 0.1 + (i % 7) as f64 * 0.3;
    }
    let mut off = p[0].clone();
    off.from.lat += 1.0;
    p.push(off);
    let mut dup = p[1].clone();
    dup.id = "dup".into();
    p.push(dup);
    p
}

fn opts(group: bool, shard: Option<Shard>) -> FlowOptions {
    FlowOptions {
        box_m: 1500.0,
        box_snap_m: 400.0,
        box_side_step_m: 0.0,
        snap_max_m: 300.0,
        bc: BcMode::Exact,
        group_by_box: group,
        shard,
        growth: shyway_core::BoxGrowth::DEFAULT,
    }
}

fn run(threads: usize, group: bool, shard: Option<Shard>) -> FlowResult {
    let (g, zones) = city();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let pairs = pairs();
    let seen = std::sync::atomic::AtomicUsize::new(0);
    pool.install(|| {
        run_flows_until(
            g,
            &BcCache::new(8),
            zones,
            &HazardParams::table1(1).unwrap(),
            &pairs,
            &opts(group, shard),
            &Cancel::never(),
            &|done, total| {
                assert!(done <= total);
                seen.fetch_max(done, std::sync::atomic::Ordering::Relaxed);
            },
        )
        .unwrap()
    })
}

#[test]
fn flows_add_up_and_shards_merge_bit_for_bit() {
    let whole = run(2, true, None);
    let t = &whole.totals;
    assert_eq!(t.pairs as usize, pairs().len());
    assert!(t.routed >= 40, "{} routed", t.routed);
    assert_eq!(t.failed.get("origin_off_map"), Some(&1));
    assert_eq!(t.pairs, t.routed + t.failed.values().sum::<u64>());
    // Every social edge's flow is the trips of the routes through it.
    let per_edge: i64 = t.edges.values().map(|f| f[0]).sum();
    let (g, _) = city();
    let mut expected = 0i64;
    for (p, r) in pairs().iter().zip(&whole.pairs) {
        if r.status == "ok" {
            let o = shyway_core::route(
                g,
                &BcCache::new(0),
                &shyway_core::RouteQuery {
                    from: p.from,
                    to: p.to,
                    params: HazardParams::table1(1).unwrap(),
                    box_m: 1500.0,
                    box_snap_m: 400.0,
                    box_side_step_m: 0.0,
                    snap_max_m: 300.0,
                    zones: &city().1,
                    usage: None,
                    bc: BcMode::Exact,
                    growth: shyway_core::BoxGrowth::DEFAULT,
                },
            )
            .unwrap();
            expected += (p.trips * 1e6).round() as i64 * o.social.edges.len() as i64;
            assert_eq!(o.social.length_m, r.social_m);
        }
    }
    assert_eq!(per_edge, expected);
    assert_eq!(t.hist_pairs.iter().sum::<u64>(), t.routed);
    assert!(whole.sharing.pairs_sharing > 0, "{:?}", whole.sharing);
    assert!(!t.zones.is_empty(), "some route passes a zone");

    let json = serde_json::to_string(&whole).unwrap();
    // Grouping and thread count are only speed.
    assert_eq!(serde_json::to_string(&run(1, false, None)).unwrap(), json);
    // Shards, computed in another order and round-tripped through JSON, merge exactly.
    let parts: Vec<FlowResult> = [2u32, 0, 1]
        .iter()
        .map(|&k| {
            let part = run(
                1 + k as usize % 2,
                k != 1,
                Some(Shard { index: k, count: 3 }),
            );
            serde_json::from_str(&serde_json::to_string(&part).unwrap()).unwrap()
        })
        .collect();
    assert!(parts.iter().all(|p| p.totals.pairs > 0));
    let merged = FlowResult::merge(parts.clone()).unwrap();
    assert_eq!(serde_json::to_string(&merged).unwrap(), json);
    assert_eq!(merged, whole);
    // A shard twice, or a part of another run, is refused.
    assert!(FlowResult::merge(vec![parts[0].clone(), parts[0].clone()]).is_err());
    let mut other = parts[1].clone();
    other.meta.params.pa = 0.3;
    assert!(FlowResult::merge(vec![parts[0].clone(), other]).is_err());
}

#[test]
fn cancelled_run_stops_and_bad_shard_is_refused() {
    let (g, zones) = city();
    let cancel = Cancel::new();
    cancel.cancel();
    let r = run_flows_until(
        g,
        &BcCache::new(4),
        zones,
        &HazardParams::default(),
        &pairs(),
        &opts(true, None),
        &cancel,
        &|_, _| {},
    );
    assert_eq!(r.unwrap_err(), shyway_core::flows::FlowError::Cancelled);
    let r = run_flows_until(
        g,
        &BcCache::new(4),
        zones,
        &HazardParams::default(),
        &pairs(),
        &opts(true, Some(Shard { index: 3, count: 3 })),
        &Cancel::never(),
        &|_, _| {},
    );
    assert!(matches!(
        r,
        Err(shyway_core::flows::FlowError::BadShard { .. })
    ));
}

#[test]
fn scenarios_in_one_pass_equal_separate_runs_with_one_betweenness_per_box() {
    let (g, zones) = city();
    let pairs = pairs();
    let (pa, pb) = (
        HazardParams::table1(1).unwrap(),
        HazardParams::table1(3).unwrap(),
    );
    // Scenario B also drops every other zone: other zones and other parameters.
    let mut zb = zones.clone();
    zb.zones = zones.zones.iter().step_by(2).cloned().collect();
    let o = opts(true, None);
    let separate = |z: &Zones, p: &HazardParams| {
        let cache = BcCache::new(2);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let r = pool
            .install(|| run_flows_until(g, &cache, z, p, &pairs, &o, &Cancel::never(), &|_, _| {}));
        (r.unwrap(), cache.stats().1)
    };
    let ((a, computed_a), (b, computed_b)) = (separate(zones, &pa), separate(&zb, &pb));
    assert_ne!(a.totals, b.totals, "the scenarios should differ");
    let cache = BcCache::new(2);
    let max_total = std::sync::atomic::AtomicUsize::new(0);
    // One thread, so that the 2-entry cache holds the box of the group being routed.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let both = pool
        .install(|| {
            run_scenarios_until(
                g,
                &cache,
                &[
                    FlowScenario { zones, params: &pa },
                    FlowScenario {
                        zones: &zb,
                        params: &pb,
                    },
                ],
                &pairs,
                &o,
                &Cancel::never(),
                &|done, total| {
                    assert!(done <= total);
                    max_total.fetch_max(total, std::sync::atomic::Ordering::Relaxed);
                },
            )
        })
        .unwrap();
    assert_eq!(both, vec![a.clone(), b]);
    assert_eq!(max_total.into_inner(), 2 * pairs.len());
    // A box's betweenness is computed once for both scenarios (a 2-entry cache holds one
    // thread's box while its pairs run): as many computations as one scenario alone.
    let (_, computed) = cache.stats();
    assert_eq!(
        computed,
        computed_a.max(computed_b),
        "{computed_a} {computed_b}"
    );
    assert!(computed < computed_a + computed_b);
}
