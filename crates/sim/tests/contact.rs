//! Body contact of the `paper` model (Helbing, Farkas & Vicsek 2000 forces, sub-stepped, with a
//! position projection beyond 1 cm): no two bodies, and no body and wall, overlap by more than
//! 2 cm in any preset or in a dense bidirectional corridor. The overlap is measured here from
//! the recorded trajectories, independently of the run's own `metrics.overlap`, and the two
//! must agree. Also: Weidmann's free speed at low density.

use shyway_sim::presets::{NAMES, PresetOptions, build_with, corridor};
use shyway_sim::{Limits, Model, Outcome, Scenario, builtin_types, run};

const MAX_OVERLAP_M: f64 = 0.02;

fn seg_dist(p: [f64; 2], s: [f64; 4]) -> f64 {
    let (dx, dy) = (s[2] - s[0], s[3] - s[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p[0] - s[0]) * dx + (p[1] - s[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((p[0] - s[0] - t * dx).powi(2) + (p[1] - s[1] - t * dy).powi(2)).sqrt()
}

/// (deepest agent-agent, deepest agent-wall) overlap over all recorded samples, m.
fn measured(s: &Scenario, out: &Outcome) -> (f64, f64) {
    let types = builtin_types();
    let radius: Vec<f64> = s.agents.iter().map(|a| types[&a.kind].radius).collect();
    let len = out.agents.iter().map(|a| a.samples.len()).max().unwrap();
    let max_r = radius.iter().cloned().fold(0.0, f64::max);
    let (mut aa, mut aw) = (0.0f64, 0.0f64);
    let mut idx: Vec<usize> = Vec::new();
    for k in 0..len {
        idx.clear();
        idx.extend((0..s.agents.len()).filter(|&i| out.agents[i].samples.len() > k));
        // sort by x so that the pair loop can stop early (bodies are at most 1 m across)
        idx.sort_by(|&a, &b| out.agents[a].samples[k][0].total_cmp(&out.agents[b].samples[k][0]));
        for (m, &i) in idx.iter().enumerate() {
            let pi = out.agents[i].samples[k];
            for &j in &idx[m + 1..] {
                let pj = out.agents[j].samples[k];
                if pj[0] - pi[0] > radius[i] + max_r {
                    break;
                }
                let d = ((pi[0] - pj[0]).powi(2) + (pi[1] - pj[1]).powi(2)).sqrt();
                aa = aa.max(radius[i] + radius[j] - d);
            }
            for w in &s.obstacles {
                aw = aw.max(radius[i] - seg_dist(pi, *w));
            }
        }
    }
    (aa, aw)
}

#[test]
fn presets_keep_bodies_apart() {
    let mut report = Vec::new();
    for name in NAMES {
        for kind in ["type1", "type2"] {
            let s = build_with(name, kind, &PresetOptions::default()).unwrap();
            let out = run(&s, &Limits::unlimited()).unwrap();
            let (aa, aw) = measured(&s, &out);
            let o = &out.metrics.overlap;
            report.push(format!("{name}/{kind}: agents {aa:.4} m, walls {aw:.4} m"));
            assert!(
                aa <= MAX_OVERLAP_M,
                "{name}/{kind}: bodies {aa} m into each other"
            );
            assert!(
                aw <= MAX_OVERLAP_M,
                "{name}/{kind}: a body {aw} m into a wall"
            );
            // the run's metric sees every recorded state but the last one
            assert!(
                o.deepest_agent_m <= aa + 1e-12,
                "{name}/{kind}: {o:?} vs {aa}"
            );
            assert!(
                o.deepest_wall_m <= aw + 1e-12,
                "{name}/{kind}: {o:?} vs {aw}"
            );
            assert!(
                (o.deepest_agent_m > 0.0) == (o.agent_contact_s > 0.0),
                "{name}/{kind}: {o:?}"
            );
        }
    }
    eprintln!("{}", report.join("\n"));
}

#[test]
fn pysocialforce_model_still_overlaps() {
    // no body force there (bit-exact to the package): the metric must see the overlap
    let o = PresetOptions {
        model: Model::Pysocialforce,
        ..Default::default()
    };
    let s = build_with("street_heavy", "type1", &o).unwrap();
    let out = run(&s, &Limits::unlimited()).unwrap();
    assert!(
        out.metrics.overlap.deepest_agent_m > 0.05,
        "{:?}",
        out.metrics.overlap
    );
    assert_eq!(out.to_geojson()["meta"]["contact"]["model"], "none");
}

#[test]
fn dense_bidirectional_corridor_keeps_bodies_apart() {
    // 1000 pedestrians at 1 / m^2 in a 100 m x 10 m corridor, checkerboard counterflow
    let mut s = corridor(1000, 100.0, 10.0, 1, true, Model::Paper);
    s.max_time_s = Some(10.0);
    let out = run(&s, &Limits::unlimited()).unwrap();
    let (aa, aw) = measured(&s, &out);
    eprintln!(
        "corridor: agents {aa:.4} m, walls {aw:.4} m, {:?}",
        out.metrics.overlap
    );
    assert!(
        out.metrics.overlap.agent_contact_s > 0.0,
        "no contact at all: test too easy"
    );
    assert!(aa <= MAX_OVERLAP_M, "bodies {aa} m into each other");
    assert!(aw <= MAX_OVERLAP_M, "a body {aw} m into a wall");
}

/// Weidmann (1993): speed at density `rho`, m/s.
fn weidmann(rho: f64) -> f64 {
    1.34 * (1.0 - (-1.913 * (1.0 / rho - 1.0 / 5.4)).exp())
}

/// Mean speed and density in the box x in [15, 25] m over t in [4, 14] s of a 40 m x 3 m
/// unidirectional corridor filled at `rho` (as `examples/corridor.rs fd`).
fn fd_point(rho: f64) -> (f64, f64) {
    let (l, w) = (40.0, 3.0);
    let mut s = corridor((rho * l * w).round() as usize, l, w, 1, false, Model::Paper);
    s.max_time_s = Some(14.0);
    let out = run(&s, &Limits::unlimited()).unwrap();
    let (mut count, mut vsum, mut samples) = (0usize, 0.0, 0usize);
    for k in 40..140 {
        samples += 1;
        for a in &out.agents {
            let (Some(p), Some(q)) = (a.samples.get(k), a.samples.get(k + 1)) else {
                continue;
            };
            if (15.0..25.0).contains(&p[0]) {
                count += 1;
                vsum += ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt() / out.dt;
            }
        }
    }
    (
        count as f64 / samples as f64 / (10.0 * w),
        vsum / count as f64,
    )
}

#[test]
fn free_flow_speed_is_weidmanns() {
    // At low density the fundamental diagram is the free speed: Weidmann's 1.34 m/s (his
    // survey's standard deviation is 0.26 m/s); the pedestrian's desired speed is 1.3 m/s.
    // (At higher densities the paper model does NOT follow Weidmann: its speed stays near or
    // above the desired speed, see docs/simulation-validation.md.)
    let (rho, v) = fd_point(0.25);
    let expect = weidmann(rho);
    assert!((rho - 0.25).abs() < 0.05, "box density {rho}");
    assert!(
        (v - expect).abs() < 0.1,
        "speed {v} m/s at {rho} / m^2, Weidmann {expect}"
    );
}

/// Force on one pedestrian at rest at `p` (goal far to the east) among `walls`.
fn wall_force(p: [f64; 2], walls: Vec<[f64; 4]>) -> [f64; 2] {
    let mut s = corridor(1, 10.0, 10.0, 1, false, Model::Paper);
    s.agents[0].position = p;
    s.agents[0].velocity = [0.0, 0.0];
    s.agents[0].goal = [50.0, p[1]];
    s.obstacles = walls;
    let mut sim = shyway_sim::Simulation::new(&s, &Limits::unlimited()).unwrap();
    sim.forces()[0]
}

/// Eq. (5) is one force per boundary: a wall split into two segments, or a door jamb (a wall
/// and the passage wall meeting at a corner), pushes like one boundary, not twice at the joint.
#[test]
fn a_wall_joint_counts_once() {
    let close = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9;
    // straight wall x = 0, split at y = 0: the same force as unsplit, in front of the joint
    // and beside it
    for p in [[-0.5, 0.0], [-0.5, 0.2], [-0.4, -1.0]] {
        let one = wall_force(p, vec![[0.0, -4.0, 0.0, 4.0]]);
        let two = wall_force(p, vec![[0.0, -4.0, 0.0, 0.0], [0.0, 0.0, 0.0, 4.0]]);
        assert!(close(one, two), "{p:?}: {one:?} vs {two:?}");
    }
    // a jamb: wall x = 0 below y = -0.4 and a passage wall y = -0.4 for x in [0, 2]; in front
    // of the opening both segments' nearest point is the corner, counted once
    let jamb = vec![[0.0, -4.0, 0.0, -0.4], [0.0, -0.4, 2.0, -0.4]];
    for p in [[-0.3, 0.0], [-0.2, -0.1]] {
        let l = wall_force(p, jamb.clone());
        let corner = wall_force(p, vec![[0.0, -4.0, 0.0, -0.4]]);
        assert!(close(l, corner), "{p:?}: {l:?} vs {corner:?}");
    }
    // in the passage the passage wall acts alone, in front of the wall the wall alone
    let l = wall_force([0.5, -0.1], jamb.clone());
    let passage = wall_force([0.5, -0.1], vec![[0.0, -0.4, 2.0, -0.4]]);
    assert!(close(l, passage), "{l:?} vs {passage:?}");
    let l = wall_force([-0.5, -1.0], jamb.clone());
    let wall = wall_force([-0.5, -1.0], vec![[0.0, -4.0, 0.0, -0.4]]);
    assert!(close(l, wall), "{l:?} vs {wall:?}");
}
