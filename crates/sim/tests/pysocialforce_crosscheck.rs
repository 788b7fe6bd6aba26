//! Cross-check of the `pysocialforce` model against pysocialforce 1.1.2 itself.
//!
//! Runs `tests/reference/sim/pysf_reference.py` (python3 with `pip install -r
//! tests/reference/requirements-sim.txt`) on the same scenarios and requires positions to agree
//! to 1e-6 m for as long as the reference run is numerically stable (the script measures that: a
//! run with start positions perturbed by 1e-12 m must stay within 1e-6 m). Fails, never skips,
//! when python or the package is missing.

#![allow(clippy::needless_range_loop)]

use std::path::PathBuf;
use std::process::Command;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shyway_sim::presets::{PresetOptions, build_with};
use shyway_sim::{AgentSpec, Limits, Model, NeighbourMode, Scenario, run};

const TOL: f64 = 1e-6;

fn script() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/reference/sim/pysf_reference.py")
}

fn reference(name: &str, s: &Scenario) -> (Vec<Vec<[f64; 2]>>, usize) {
    let dir = std::env::temp_dir().join(format!("shyway-sim-xcheck-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let inp = dir.join(format!("{name}.json"));
    let out = dir.join(format!("{name}.out.json"));
    std::fs::write(&inp, serde_json::to_vec(s).unwrap()).unwrap();
    let res = Command::new("python3")
        .arg(script())
        .arg(&inp)
        .arg(&out)
        .output()
        .unwrap_or_else(|e| panic!("cannot run python3 (needed for the cross-check): {e}"));
    assert!(
        res.status.success(),
        "pysf_reference.py failed for {name} (pip install -r tests/reference/requirements-sim.txt):\n{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let _ = std::fs::remove_file(&inp);
    let _ = std::fs::remove_file(&out);
    assert_eq!(v["pysocialforce_version"], "1.1.2");
    let pos: Vec<Vec<[f64; 2]>> = serde_json::from_value(v["positions"].clone()).unwrap();
    let stable = v["stable_steps"].as_u64().unwrap() as usize;
    (pos, stable)
}

/// Returns (max deviation within the stable horizon, horizon, steps compared).
fn compare(name: &str, mut s: Scenario, min_stable: usize) -> (f64, usize) {
    s.model = Model::Pysocialforce;
    s.neighbours.mode = NeighbourMode::Exact;
    s.stop_when_arrived = Some(false);
    let (refpos, stable) = reference(name, &s);
    let out = run(&s, &Limits::unlimited()).unwrap();
    let steps = refpos.len();
    let horizon = stable.min(steps);
    let mut max_dev: f64 = 0.0;
    for (i, a) in out.agents.iter().enumerate() {
        assert_eq!(a.samples.len(), steps, "{name}: sample count of agent {i}");
        for k in 0..horizon {
            let (p, q) = (a.samples[k], refpos[k][i]);
            let d = (p[0] - q[0]).abs().max((p[1] - q[1]).abs());
            assert!(
                d <= TOL,
                "{name}: agent {i} step {k}: rust {p:?} vs pysocialforce {q:?} (|d| = {d:e})"
            );
            max_dev = max_dev.max(d);
        }
    }
    // after the horizon, report how far apart they drift (not asserted), and how long the two
    // agree in fact (a discontinuity at the very start, e.g. the sign of a zero angle between
    // two agents walking side by side, makes the perturbed reference diverge at once although
    // both implementations take the same branch)
    let mut late: f64 = 0.0;
    let mut agree = steps;
    for k in 0..steps {
        let mut dk: f64 = 0.0;
        for (i, a) in out.agents.iter().enumerate() {
            let (p, q) = (a.samples[k], refpos[k][i]);
            dk = dk.max((p[0] - q[0]).abs().max((p[1] - q[1]).abs()));
        }
        if k >= horizon {
            late = late.max(dk);
        }
        if (dk > TOL || dk.is_nan()) && agree == steps {
            agree = k;
        }
    }
    eprintln!(
        "{name}: {} agents, {} steps, stable horizon {horizon}, max deviation there {max_dev:.3e} m; agree to 1e-6 for {agree} of {steps} samples (max after horizon {late:.3e} m)",
        out.agents.len(),
        steps - 1
    );
    assert!(
        agree >= min_stable,
        "{name}: agreement for only {agree} samples (< {min_stable})"
    );
    (max_dev, horizon)
}

fn preset(name: &str, pmd: &str, steps: u64) -> Scenario {
    let mut s = build_with(
        name,
        pmd,
        &PresetOptions {
            model: Model::Pysocialforce,
            ..PresetOptions::default()
        },
    )
    .unwrap();
    s.max_time_s = None;
    s.steps = Some(steps);
    // waypoints are not a pysocialforce feature
    for a in &mut s.agents {
        a.waypoints.clear();
    }
    s
}

/// pysocialforce has one global social/obstacle factor: give every agent the same kind.
fn all_kind(mut s: Scenario, kind: &str) -> Scenario {
    for a in &mut s.agents {
        a.kind = kind.to_string();
    }
    s
}

fn random_crowd(n: usize, seed: u64, groups: bool) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut agents = Vec::new();
    for k in 0..n {
        let p: [f64; 2] = [rng.random_range(0.0..15.0), rng.random_range(0.0..15.0)];
        let g = [rng.random_range(0.0..15.0), rng.random_range(0.0..15.0)];
        let sp = if k == 0 {
            0.0
        } else {
            rng.random_range(0.5..1.5)
        }; // agent 0 at rest
        let d: [f64; 2] = [g[0] - p[0], g[1] - p[1]];
        let l = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-9);
        agents.push(AgentSpec {
            position: p,
            velocity: [d[0] / l * sp, d[1] / l * sp],
            goal: g,
            kind: "pedestrian".into(),
            group: (groups && k % 4 != 3).then_some((k / 4) as u32),
            tau: None,
            desired_speed: None,
            waypoints: Vec::new(),
            gate: None,
        });
    }
    let mut s: Scenario = serde_json::from_str(r#"{"agents": []}"#).unwrap();
    s.agents = agents;
    s.obstacles = vec![[2.0, 7.0, 6.0, 7.5], [10.0, 2.0, 10.0, 6.0]];
    s.steps = Some(80);
    s
}

#[test]
fn crosscheck_against_pysocialforce() {
    let mut worst: f64 = 0.0;
    let cases: Vec<(&str, Scenario, usize)> = vec![
        (
            "two_opposite_type1",
            preset("two_opposite", "type1", 60),
            40,
        ),
        (
            "three_agents_type2",
            preset("three_agents", "type2", 60),
            40,
        ),
        (
            "five_with_group_type1",
            preset("five_with_group", "type1", 60),
            30,
        ),
        ("gate_type1", preset("gate", "type1", 120), 20),
        (
            "street_low_all_type2",
            all_kind(preset("street_low", "type2", 100), "type2"),
            20,
        ),
        ("random_groups_40", random_crowd(40, 7, true), 20),
        ("random_50", random_crowd(50, 11, false), 20),
    ];
    for (name, s, min_stable) in cases {
        let (d, _) = compare(name, s, min_stable);
        worst = worst.max(d);
    }
    eprintln!("cross-check: worst deviation {worst:.3e} m");
}

#[test]
fn crosscheck_pysocialforce_tuple_order_and_dt() {
    // obstacles written in pysocialforce's (x1, x2, y1, y2) order, and a non-default step width
    let mut s = preset("two_opposite", "type1", 50);
    s.obstacle_order = shyway_sim::ObstacleOrder::X1x2y1y2;
    s.obstacles = vec![[6.0, 6.0, -2.0, -0.2], [14.0, 14.0, 0.6, 2.5]];
    s.dt = Some(0.2);
    compare("two_opposite_xxyy_dt02", s, 30);
}
