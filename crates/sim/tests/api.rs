//! Public API: determinism, presets, GeoJSON, limits, sweep, properties.

use std::time::Duration;

use proptest::prelude::*;
use shyway_sim::presets::{self, NAMES, PresetOptions, build_with};
use shyway_sim::{Limits, Model, NeighbourMode, Scenario, SimError, SweepSpec, run, sweep};

fn small() -> Scenario {
    serde_json::from_str(
        r#"{"agents": [
            {"position": [0, 0], "velocity": [1.6, 0], "goal": [12, 0], "kind": "type1"},
            {"position": [12, 0.3], "velocity": [-1.3, 0], "goal": [0, 0.3], "kind": "pedestrian", "group": 4},
            {"position": [12, 1.0], "velocity": [-1.3, 0], "goal": [0, 1.0], "kind": "pedestrian", "group": 4}
        ],
        "obstacles": [[6, 2, 6, 4]], "max_time_s": 40, "seed": 3, "noise": 0.2,
        "section": {"line": [6, -3, 6, 3]}, "include_local": true}"#,
    )
    .unwrap()
}

#[test]
fn same_seed_same_output() {
    let s = small();
    let a = run(&s, &Limits::default()).unwrap().to_geojson();
    let b = run(&s, &Limits::default()).unwrap().to_geojson();
    assert_eq!(a, b);
    let mut t = s.clone();
    t.seed = 4;
    let c = run(&t, &Limits::default()).unwrap().to_geojson();
    assert_ne!(a, c, "noise must depend on the seed");
}

#[test]
fn grid_and_threads_are_deterministic_for_big_crowds() {
    let s = presets::crowd(600, 2, Model::Paper);
    let mut s = s;
    s.steps = Some(5);
    let a = run(&s, &Limits::unlimited()).unwrap();
    let b = run(&s, &Limits::unlimited()).unwrap();
    assert_eq!(a, b);
}

#[test]
fn grid_with_large_cutoff_matches_exact() {
    let mut s = presets::crowd(150, 5, Model::Pysocialforce);
    // grid mode also drops pair terms below exp(-13.8) = 1e-6 (forces::SKIP_GRID)
    s.steps = Some(3);
    s.neighbours.mode = NeighbourMode::Exact;
    let e = run(&s, &Limits::unlimited()).unwrap();
    s.neighbours.mode = NeighbourMode::Grid;
    s.neighbours.cutoff_m = 100.0;
    let g = run(&s, &Limits::unlimited()).unwrap();
    for (a, b) in e.agents.iter().zip(&g.agents) {
        for (p, q) in a.samples.iter().zip(&b.samples) {
            assert!((p[0] - q[0]).abs() < 1e-4 && (p[1] - q[1]).abs() < 1e-4);
        }
    }
}

/// The grid mode's batched neighbour pass (`pair_batch`, branch-free with polynomial `exp` and
/// `atan2`) gives the forces of the pair-by-pair loop, in a crowd of mixed kinds, in the
/// bidirectional corridor with and without anisotropy, with an agent standing exactly on
/// another (the batched pass hands that agent to the pair loop) and with arrived agents.
#[test]
fn batched_pair_pass_matches_pair_by_pair() {
    use shyway_sim::Simulation;
    let mut cases = vec![
        ("crowd", presets::crowd(400, 7, Model::Paper)),
        (
            "corridor",
            presets::corridor(600, 60.0, 10.0, 1, true, Model::Paper),
        ),
    ];
    let mut aniso = cases[1].1.clone();
    aniso.anisotropy = Some(0.5);
    cases.push(("corridor, anisotropy 0.5", aniso));
    let mut tie = cases[0].1.clone();
    tie.agents[1].position = tie.agents[0].position;
    tie.agents[1].velocity = tie.agents[0].velocity;
    cases.push(("crowd, two agents on one spot", tie));
    let mut arrived = cases[1].1.clone();
    for a in arrived.agents.iter_mut().take(50) {
        a.goal = a.position;
    }
    cases.push(("corridor, 50 arrived", arrived));
    for ((name, mut s), steps) in cases.into_iter().flat_map(|c| [(c.clone(), 0), (c, 15)]) {
        s.neighbours.mode = NeighbourMode::Grid;
        let mut sim = Simulation::new(&s, &Limits::unlimited()).unwrap();
        sim.set_recording(false);
        for _ in 0..steps {
            sim.step();
        }
        let name = format!("{name}, after {steps} steps");
        sim.set_batched_pairs(false);
        let pair = sim.forces();
        sim.set_batched_pairs(true);
        let batched = sim.forces();
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        for (a, b) in pair.iter().zip(&batched) {
            worst = worst.max((a[0] - b[0]).abs().max((a[1] - b[1]).abs()));
            scale = scale.max(a[0].abs().max(a[1].abs()));
        }
        assert!(scale > 0.1, "{name}: forces act ({scale})");
        eprintln!("{name}: max |dF| {worst:.2e} of forces up to {scale:.2} m/s^2");
        // polynomial exp / atan2 (1e-11 relative) and reassociated sums
        assert!(worst < 1e-9, "{name}: max |dF| {worst:e} m/s^2");
    }
}

#[test]
fn geojson_shape() {
    let out = run(&small(), &Limits::default()).unwrap();
    let g = out.to_geojson();
    assert_eq!(g["type"], "FeatureCollection");
    let feats = g["features"].as_array().unwrap();
    let traj: Vec<_> = feats
        .iter()
        .filter(|f| f["properties"]["feature"] == "trajectory")
        .collect();
    assert_eq!(traj.len(), 3);
    for (i, f) in traj.iter().enumerate() {
        assert_eq!(f["geometry"]["type"], "LineString");
        assert_eq!(f["properties"]["agent"], i);
        let n = f["geometry"]["coordinates"].as_array().unwrap().len();
        assert_eq!(f["properties"]["times"].as_array().unwrap().len(), n);
        assert_eq!(f["properties"]["local_xy"].as_array().unwrap().len(), n);
        assert_eq!(
            f["properties"]["local_xy"][0],
            serde_json::json!([[0.0, 0.0], [12.0, 0.3], [12.0, 1.0]][i])
        );
    }
    assert_eq!(traj[1]["properties"]["group"], 4);
    assert!(
        feats
            .iter()
            .any(|f| f["properties"]["feature"] == "obstacle")
    );
    assert_eq!(g["meta"]["crs"]["coordinates"], "local_metres");
    let m = &g["meta"]["metrics"];
    assert_eq!(m["all_arrived"], true);
    assert!(m["end_time_s"].as_f64().unwrap() > 5.0);
    assert_eq!(m["section"]["crossings"], 3);
    assert!(m["closest_by_kinds"]["pedestrian-type1"]["gap_m"].is_number());
    assert!(m["spacing"]["min_m"].as_f64().unwrap() >= 0.0);
}

#[test]
fn anchor_gives_lon_lat() {
    let mut s = small();
    s.anchor = Some([35.0, 139.0]);
    let g = run(&s, &Limits::default()).unwrap().to_geojson();
    let c = &g["features"][0]["geometry"]["coordinates"][0];
    assert_eq!(c[0].as_f64().unwrap(), 139.0);
    assert_eq!(c[1].as_f64().unwrap(), 35.0);
    let last = g["features"][0]["geometry"]["coordinates"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .clone();
    // ~12 m east: 12 / (N cos 35 deg) in degrees ~ 1.3e-4
    assert!(
        (last[0].as_f64().unwrap() - 139.0 - 1.31e-4).abs() < 1e-5,
        "{last}"
    );
    assert_eq!(g["meta"]["crs"]["coordinates"], "lon_lat_wgs84");
}

#[test]
fn limits_bound_requests() {
    let s = small();
    let l = Limits {
        max_wall_time: Duration::ZERO,
        ..Limits::default()
    };
    assert!(matches!(
        run(&s, &l),
        Err(SimError::WallTimeExceeded { .. })
    ));
    let l = Limits {
        max_samples: 10,
        ..Limits::default()
    };
    assert!(matches!(run(&s, &l), Err(SimError::TooManySamples { .. })));
}

#[test]
fn presets_run_with_both_models() {
    for name in NAMES {
        for t in ["type1", "type2"] {
            for model in [Model::Paper, Model::Pysocialforce] {
                let s = build_with(
                    name,
                    t,
                    &PresetOptions {
                        model,
                        ..PresetOptions::default()
                    },
                )
                .unwrap();
                let out = run(&s, &Limits::default()).unwrap();
                let m = &out.metrics;
                assert!(m.arrived > 0, "{name} {t} {model:?}");
                if model == Model::Paper {
                    assert!(m.all_arrived, "{name} {t}: {} of {}", m.arrived, m.agents);
                }
                for a in &out.agents {
                    assert!(
                        a.samples
                            .iter()
                            .all(|p| p[0].is_finite() && p[1].is_finite())
                    );
                }
            }
        }
    }
}

#[test]
fn sweep_reports_progress() {
    let spec = SweepSpec {
        presets: vec!["two_opposite".into(), "street_low".into()],
        pmd_types: vec!["type1".into(), "type2".into()],
        crowd_sizes: vec![None, Some(5)],
        seeds: vec![1],
        model: Model::Paper,
    };
    let mut calls = Vec::new();
    let rows = sweep(&spec, &Limits::default(), |d, t| calls.push((d, t))).unwrap();
    assert_eq!(rows.len(), 8);
    assert_eq!(calls.first(), Some(&(0, 8)));
    assert_eq!(calls.last(), Some(&(8, 8)));
    assert!(rows.iter().any(|r| r.pedestrians == 5));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn random_scenarios_stay_finite(
        agents in prop::collection::vec(
            ((-20.0f64..20.0, -20.0f64..20.0), (-2.0f64..2.0, -2.0f64..2.0), (-20.0f64..20.0, -20.0f64..20.0), 0usize..3, prop::option::of(0u32..3)),
            1..12),
        obstacles in prop::collection::vec((-20.0f64..20.0, -20.0f64..20.0, -20.0f64..20.0, -20.0f64..20.0), 0..4),
        pysf in any::<bool>(),
    ) {
        let kinds = ["pedestrian", "type1", "type2"];
        let json = serde_json::json!({
            "agents": agents.iter().map(|(p, v, g, k, grp)| serde_json::json!({
                "position": [p.0, p.1], "velocity": [v.0, v.1], "goal": [g.0, g.1],
                "kind": kinds[*k], "group": grp})).collect::<Vec<_>>(),
            "obstacles": obstacles.iter().map(|o| [o.0, o.1, o.2, o.3]).collect::<Vec<_>>(),
            "model": if pysf { "pysocialforce" } else { "paper" },
            "steps": 60,
        });
        let s: Scenario = serde_json::from_value(json).unwrap();
        let out = run(&s, &Limits::default()).unwrap();
        for a in &out.agents {
            for p in &a.samples {
                prop_assert!(p[0].is_finite() && p[1].is_finite());
            }
        }
        let g = out.to_geojson();
        prop_assert!(serde_json::to_string(&g).is_ok());
    }
}

/// `AgentSpec::gate`: the agent walks through the gate line (here off its straight path, in a
/// wall whose other opening is on that path), then on to its goal.
#[test]
fn an_agent_passes_its_gate_first() {
    let s: Scenario = serde_json::from_str(
        r#"{"agents": [{"position": [-5, 0], "velocity": [1.3, 0], "goal": [5, 0],
            "gate": [0, 3, 0, 4]}],
        "obstacles": [[0, -10, 0, -1], [0, 1, 0, 3], [0, 4, 0, 10]], "max_time_s": 60}"#,
    )
    .unwrap();
    let out = run(&s, &Limits::default()).unwrap();
    let a = &out.agents[0];
    assert!(a.arrival_s.is_some(), "never arrived");
    let k = a.samples.iter().position(|p| p[0] > 0.0).unwrap();
    let (p, q) = (a.samples[k - 1], a.samples[k]);
    let y = p[1] + (q[1] - p[1]) * (0.0 - p[0]) / (q[0] - p[0]);
    assert!(
        (3.0..=4.0).contains(&y),
        "crossed x = 0 at y = {y}, not in the gate"
    );
    // without the gate it takes the straight way through the other opening
    let mut t = s.clone();
    t.agents[0].gate = None;
    let b = &run(&t, &Limits::default()).unwrap().agents[0];
    assert!(b.samples.iter().all(|p| p[1].abs() < 1.0));
}
