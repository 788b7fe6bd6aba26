//! Degenerate scenes: coincident agents, zero-length and crossing obstacles, agents on
//! obstacles and at their goals, zero and extreme radii, speeds and factors, both models. A run
//! either fails validation with a [`SimError`] or ends with finite trajectories and metrics;
//! it never panics (see the crate docs, "Degenerate input").

use proptest::prelude::*;
use serde_json::{Value, json};
use shyway_sim::{Limits, Model, Outcome, Scenario, SimError, run};

/// Every trajectory sample, GeoJSON coordinate and metric is a finite number.
fn assert_finite(out: &Outcome) -> Result<(), TestCaseError> {
    for (i, a) in out.agents.iter().enumerate() {
        for p in &a.samples {
            prop_assert!(p[0].is_finite() && p[1].is_finite(), "agent {i}: {p:?}");
        }
        if let Some(t) = a.arrival_s {
            prop_assert!(t.is_finite());
        }
    }
    // serde_json would turn NaN / infinity into `null`, which is also how it writes `None`:
    // read the Debug form instead, where they appear as the tokens `NaN` and `inf`.
    let dbg = format!("{:?}", out.metrics);
    prop_assert!(
        !dbg.split(|c: char| !c.is_ascii_alphanumeric())
            .any(|t| t == "NaN" || t == "inf"),
        "non-finite metric in {dbg}"
    );
    let g = out.to_geojson();
    for f in g["features"].as_array().unwrap() {
        for c in f["geometry"]["coordinates"].as_array().unwrap() {
            prop_assert!(
                c.as_array().unwrap().iter().all(Value::is_f64),
                "coordinate {c}"
            );
        }
    }
    Ok(())
}

/// A coordinate from a small pool (so that exact coincidences are common) or anywhere nearby.
fn coord() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => prop::sample::select(vec![0.0, 0.0, 1.0, -1.0, 0.35, 2.5]),
        2 => -6.0f64..6.0,
        1 => prop::sample::select(vec![1.0e6, -1.0e6, 1.0e-300, 5e-324, 0.1, 0.05]),
    ]
}

fn point() -> impl Strategy<Value = [f64; 2]> {
    (coord(), coord()).prop_map(|(x, y)| [x, y])
}

fn velocity() -> impl Strategy<Value = [f64; 2]> {
    prop_oneof![
        2 => Just([0.0, 0.0]),
        2 => Just([1.0, 0.0]),
        2 => (-3.0f64..3.0, -3.0f64..3.0).prop_map(|(x, y)| [x, y]),
        1 => prop::sample::select(vec![[100.0, -100.0], [-100.0, 0.0], [1e-300, 0.0]]),
    ]
}

/// Kinds: the built-in ones and custom ones at the edges of (and beyond) the allowed ranges.
const KINDS: [&str; 5] = ["pedestrian", "type1", "type2", "still", "extreme"];

/// The custom kinds; `bad` (an invalid radius) only when some agent uses it, as every type of
/// the table is validated.
fn types(bad_radius: Option<f64>) -> Value {
    let mut t = json!({
        // zero speed, zero radius, zero factors
        "still": {"desired_speed": 0.0, "radius": 0.0, "max_speed_factor": 1.0,
            "factors": {"goal": 0, "ped_repulsive": 0, "space_repulsive": 0, "social": 0,
                        "obstacle": 0}},
        // the largest accepted values
        "extreme": {"desired_speed": 50.0, "radius": 5.0, "max_speed_factor": 10.0, "is_pmd": true,
            "factors": {"goal": 1000, "ped_repulsive": 1000, "space_repulsive": 1000,
                        "social": 1000, "obstacle": 1000}},
    });
    if let Some(r) = bad_radius {
        // negative or huge radius: must be a validation error
        t["bad"] = json!({"desired_speed": 1.0, "radius": r,
            "factors": {"goal": 1, "ped_repulsive": 1, "space_repulsive": 1, "social": 1,
                        "obstacle": 1}});
    }
    t
}

#[derive(Debug, Clone)]
struct AgentIn {
    pos: [f64; 2],
    vel: [f64; 2],
    /// `None`: the goal is the start position.
    goal: Option<[f64; 2]>,
    kind: usize,
    group: Option<u32>,
    waypoint: Option<[f64; 2]>,
    /// Copy the previous agent's position and velocity (exact coincidence).
    copy_prev: bool,
}

fn agent() -> impl Strategy<Value = AgentIn> {
    (
        point(),
        velocity(),
        prop::option::weighted(0.8, point()),
        prop_oneof![6 => 0usize..3, 2 => Just(3usize), 2 => Just(4usize)],
        prop::option::of(0u32..2),
        prop::option::weighted(0.15, point()),
        prop::bool::weighted(0.3),
    )
        .prop_map(
            |(pos, vel, goal, kind, group, waypoint, copy_prev)| AgentIn {
                pos,
                vel,
                goal,
                kind,
                group,
                waypoint,
                copy_prev,
            },
        )
}

fn obstacle() -> impl Strategy<Value = [f64; 4]> {
    prop_oneof![
        // zero length
        2 => point().prop_map(|p| [p[0], p[1], p[0], p[1]]),
        3 => (point(), point()).prop_map(|(a, b)| [a[0], a[1], b[0], b[1]]),
        // short ones around pysocialforce's 0.1 m sampling threshold
        1 => (point(), 0.0f64..0.3).prop_map(|(a, l)| [a[0], a[1], a[0] + l, a[1]]),
    ]
}

#[derive(Debug, Clone)]
struct SceneIn {
    agents: Vec<AgentIn>,
    obstacles: Vec<[f64; 4]>,
    pysf: bool,
    grid: bool,
    dt: Option<f64>,
    steps: u64,
    noise: f64,
    bad_radius: f64,
    /// Give this agent (modulo the count) the invalid kind `bad`.
    bad_agent: Option<usize>,
    section: Option<([f64; 4], f64)>,
    arrival_radius: Option<f64>,
    leave: Option<bool>,
}

fn scene() -> impl Strategy<Value = SceneIn> {
    (
        prop::collection::vec(agent(), 1..7),
        prop::collection::vec(obstacle(), 0..4),
        any::<bool>(),
        prop::bool::weighted(0.3),
        prop::option::of(prop::sample::select(vec![0.01, 0.1, 0.4, 1.0, 10.0])),
        1u64..25,
        prop::sample::select(vec![0.0, 0.0, 1.0, 100.0]),
        (
            prop::sample::select(vec![-0.1, 5.5, 1e300]),
            prop::option::weighted(0.05, 0usize..8),
        ),
        prop::option::weighted(
            0.3,
            (
                prop_oneof![
                    6 => (point(), point()).prop_map(|(a, b)| [a[0], a[1], b[0], b[1]]),
                    1 => point().prop_map(|a| [a[0], a[1], a[0], a[1]]),
                    1 => point().prop_map(|a| [a[0], a[1], a[0] + 1e-9, a[1]]),
                ],
                prop::sample::select(vec![0.0, 2.0, 2.0, 2.0, 1e-300]),
            ),
        ),
        prop::option::of(prop::sample::select(vec![0.0, 0.5, 1000.0])),
        prop::option::of(any::<bool>()),
    )
        .prop_map(
            |(
                agents,
                obstacles,
                pysf,
                grid,
                dt,
                steps,
                noise,
                (bad_radius, bad_agent),
                section,
                arrival_radius,
                leave,
            )| SceneIn {
                agents,
                obstacles,
                pysf,
                grid,
                dt,
                steps,
                noise,
                bad_radius,
                bad_agent,
                section,
                arrival_radius,
                leave,
            },
        )
}

/// The index of the agent of the invalid kind, if any.
fn bad_agent(s: &SceneIn) -> Option<usize> {
    s.bad_agent.map(|k| k % s.agents.len())
}

fn build(s: &SceneIn) -> Scenario {
    let mut prev: Option<([f64; 2], [f64; 2])> = None;
    let bad = bad_agent(s);
    let agents: Vec<Value> = s
        .agents
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let (pos, vel) = match (a.copy_prev, prev) {
                (true, Some(p)) => p,
                _ => (a.pos, a.vel),
            };
            prev = Some((pos, vel));
            let mut v = json!({
                "position": pos, "velocity": vel, "goal": a.goal.unwrap_or(pos),
                "kind": if bad == Some(i) { "bad" } else { KINDS[a.kind] }, "group": a.group,
            });
            if let Some(w) = a.waypoint {
                v["waypoints"] = json!([w, pos]);
            }
            v
        })
        .collect();
    let mut j = json!({
        "agents": agents,
        "obstacles": s.obstacles,
        "model": if s.pysf { "pysocialforce" } else { "paper" },
        "neighbours": {"mode": if s.grid { "grid" } else { "exact" }, "cutoff_m": 0.5},
        "dt": s.dt,
        "steps": s.steps,
        "noise": s.noise,
        "seed": 7,
        "types": types(bad.map(|_| s.bad_radius)),
        "arrival_radius_m": s.arrival_radius,
        "leave_on_arrival": s.leave,
        "stop_when_arrived": false,
    });
    if let Some((line, depth)) = s.section {
        j["section"] = json!({"line": line, "depth_m": depth});
    }
    serde_json::from_value(j).unwrap()
}

/// Cases of the property test: 1024 by default (under a second in the test profile),
/// `PROPTEST_CASES` overrides.
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1024)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn degenerate_scenes_never_panic_and_stay_finite(input in scene()) {
        let s = build(&input);
        let uses_bad = bad_agent(&input).is_some();
        match run(&s, &Limits::default()) {
            Ok(out) => {
                prop_assert!(!uses_bad, "a radius of {} was accepted", input.bad_radius);
                assert_finite(&out)?;
            }
            Err(SimError::BadType { name, .. }) => prop_assert!(uses_bad && name == "bad"),
            // the only other validation errors these scenes can meet: pysocialforce's bound
            // on obstacle sample points (walls across +-1e6 m), obstacles reaching beyond
            // 1e6 m (short ones from 1e6), too short sections and depths
            Err(SimError::OutOfRange { field, reason }) => prop_assert!(
                !uses_bad
                    && (field.starts_with("obstacles")
                        || field == "section.line"
                        || field == "section.depth_m"),
                "unexpected error {field}: {reason}"
            ),
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }
}

fn two_at_origin(goals: [[f64; 2]; 2], model: Model) -> Scenario {
    let mut s: Scenario = serde_json::from_value(json!({
        "agents": [
            {"position": [0, 0], "velocity": [1, 0], "goal": goals[0]},
            {"position": [0, 0], "velocity": [1, 0], "goal": goals[1]},
        ],
        "steps": 1,
    }))
    .unwrap();
    s.model = model;
    s
}

/// The `POST /simulate` body of issue 14: two agents at rest on the same spot.
#[test]
fn coincident_agents_at_rest_run() {
    let s: Scenario = serde_json::from_str(
        r#"{"agents":[{"position":[0,0],"goal":[10,0]},{"position":[0,0],"goal":[-10,0]}],"steps":1}"#,
    )
    .unwrap();
    for model in [Model::Paper, Model::Pysocialforce] {
        let mut s = s.clone();
        s.model = model;
        let out = run(&s, &Limits::default()).unwrap();
        for a in &out.agents {
            assert!(a.samples.iter().flatten().all(|c| c.is_finite()));
        }
        assert_eq!(out.metrics.closest_approach.unwrap().centre_m, 0.0);
        if model == Model::Paper {
            // pushed apart towards their goals
            assert!(out.agents[0].samples[1][0] > 0.0);
            assert!(out.agents[1].samples[1][0] < 0.0);
        }
    }
}

#[test]
fn coincident_agents_are_pushed_apart_deterministically() {
    for model in [Model::Paper, Model::Pysocialforce] {
        // different goals: along the goal difference (here +-y, across their common heading)
        let out = run(
            &two_at_origin([[10.0, 1.0], [10.0, -1.0]], model),
            &Limits::default(),
        )
        .unwrap();
        let (a, b) = (out.agents[0].samples[1], out.agents[1].samples[1]);
        assert!(a[1] > 0.0 && b[1] < 0.0, "{model:?}: {a:?} {b:?}");
        assert_eq!(a[1], -b[1], "{model:?}: symmetric");
        // the same goal: the lower index goes to -x, the higher to +x
        let out = run(
            &two_at_origin([[10.0, 0.0], [10.0, 0.0]], model),
            &Limits::default(),
        )
        .unwrap();
        let (a, b) = (out.agents[0].samples[1], out.agents[1].samples[1]);
        assert!(a[0] < b[0], "{model:?}: {a:?} {b:?}");
        assert!(a.iter().chain(&b).all(|c| c.is_finite()));
    }
}

#[test]
fn zero_length_obstacle_is_a_point_in_paper_and_absent_in_pysocialforce() {
    let base = |model: &str, obstacles: Value| -> Scenario {
        serde_json::from_value(json!({
            "agents": [{"position": [0, 0], "velocity": [1, 0], "goal": [10, 0]}],
            "obstacles": obstacles, "model": model, "steps": 40,
        }))
        .unwrap()
    };
    let l = Limits::default();
    // paper: the point [3, 0.2] pushes the agent to -y like a point obstacle would
    let with = run(&base("paper", json!([[3, 0.2, 3, 0.2]])), &l).unwrap();
    let without = run(&base("paper", json!([])), &l).unwrap();
    let y = |o: &Outcome| o.agents[0].samples.last().unwrap()[1];
    assert!(
        y(&with) < y(&without) - 0.01,
        "{} {}",
        y(&with),
        y(&without)
    );
    // pysocialforce: fewer than one sample point, no effect at all (as in the package)
    let with = run(&base("pysocialforce", json!([[3, 0.2, 3, 0.2]])), &l).unwrap();
    let without = run(&base("pysocialforce", json!([])), &l).unwrap();
    assert_eq!(with.agents[0].samples, without.agents[0].samples);
}

#[test]
fn degenerate_validation_errors() {
    let l = Limits::default();
    let one = |extra: Value| -> Scenario {
        let mut j = json!({"agents": [{"position": [0, 0], "goal": [5, 0]}], "steps": 2});
        for (k, v) in extra.as_object().unwrap() {
            j[k] = v.clone();
        }
        serde_json::from_value(j).unwrap()
    };
    let field = |s: &Scenario| match s.validate(&l) {
        Err(SimError::OutOfRange { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    let s = one(json!({"agents": [{"position": [0, 0], "goal": [5, 0], "waypoints": [[1e7, 0]]}]}));
    assert_eq!(field(&s), "agents[0].waypoints[0]");
    let s = one(json!({"section": {"line": [0, 0, 0, 1e-9]}}));
    assert_eq!(field(&s), "section.line");
    let s = one(json!({"section": {"line": [0, 0, 0, 1e300]}}));
    assert_eq!(field(&s), "section.line");
    let s = one(json!({"section": {"line": [0, 0, 0, 1], "depth_m": 1e-300}}));
    assert_eq!(field(&s), "section.depth_m");
    assert!(
        one(json!({"section": {"line": [0, 0, 0, 1], "depth_m": 0}}))
            .validate(&l)
            .is_ok()
    );
}
