//! Named scenarios. The study gives no geometry; these are our designs (all coordinates local
//! metres, x east, y north; every agent starts at t = 0 moving towards its goal at its kind's
//! desired speed; `dt` is the model's default).
//!
//! | name | geometry | agents |
//! |---|---|---|
//! | `two_opposite` | open space; two short walls `[6,-2,6,-0.6]`, `[14,1,14,2.5]` ending 0.6 m from the agents' straight paths | 2 PMDs: (0,0)->(20,0) and (20,0.4)->(0,0.4) |
//! | `three_agents` | walls `[7,-2.5,7,-0.9]`, `[13,0.9,13,2.5]` | 3 PMDs: (0,0)->(20,0), (20,0.5)->(0,-0.5), (10,-8)->(10,8) crossing both |
//! | `five_with_group` | open space | 5 PMDs: a group of two side by side (0,+-y)->(20,+-y), y = max(0.4, R + 0.05) for body radius R, one against them (20,0)->(0,0), two crossing (10,-10)->(10,10) and (3,9)->(17,-9) |
//! | `gate` | a wall along x = 0 from y = -8 to 8 with a 2.4 m gate (y in [-1.2, 1.2]); section = the gate | low crowd: 16 pedestrians + 4 PMDs, half entering (start x in [-14,-5]) and half leaving (x in \[5,14\]), y in [-5,5]; each goal is the start mirrored through a random point `c` of the gate (|y| <= 0.6), and the point 1.5 m past `c` on the far side is the agent's waypoint |
//! | `street_low` | street 50 m x 6 m: walls `[0,-3,50,-3]`, `[0,3,50,3]`; section = cross-section x = 25 | 20 pedestrians scattered along the street walking to either end (x = 0.5 or 49.5) + 4 PMDs riding end to end (2 each way) |
//! | `street_heavy` | same street | 120 pedestrians (0.4 per m^2) + 8 PMDs |
//!
//! Random placement uses ChaCha8 seeded with [`PresetOptions::seed`] (default 1), with at least
//! 1 m between start points. `pmd_type` is the kind of every PMD (`type1`, `type2`, or any kind
//! the caller later adds to `types`); pedestrians are `pedestrian`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::geom::{V2, normalize, sub};
use crate::scenario::{AgentSpec, Model, Scenario, Section};
use crate::types::builtin_types;
use crate::{Result, SimError};

/// Names accepted by [`build`].
pub const NAMES: &[&str] = &[
    "two_opposite",
    "three_agents",
    "five_with_group",
    "gate",
    "street_low",
    "street_heavy",
];

/// Options of [`build_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PresetOptions {
    /// Number of pedestrians (default: the preset's; the first three presets have none, and extra
    /// pedestrians there cross the scene at random).
    pub pedestrians: Option<usize>,
    /// Number of PMDs for `gate` and the streets (default: the preset's).
    pub pmds: Option<usize>,
    /// Placement seed (also the scenario's `seed`).
    pub seed: u64,
    /// Model to put in the scenario.
    pub model: Model,
}

impl Default for PresetOptions {
    fn default() -> Self {
        PresetOptions {
            pedestrians: None,
            pmds: None,
            seed: 1,
            model: Model::Paper,
        }
    }
}

/// The preset `name` with PMDs of kind `pmd_type` and default options.
pub fn build(name: &str, pmd_type: &str) -> Result<Scenario> {
    build_with(name, pmd_type, &PresetOptions::default())
}

fn speed_of(kind: &str) -> f64 {
    builtin_types().get(kind).map_or(1.3, |t| t.desired_speed)
}

fn agent(kind: &str, p: V2, g: V2, group: Option<u32>) -> AgentSpec {
    let (e, _) = normalize(sub(g, p));
    let s = speed_of(kind);
    AgentSpec {
        position: p,
        velocity: [e[0] * s, e[1] * s],
        goal: g,
        kind: kind.to_string(),
        group,
        tau: None,
        desired_speed: None,
        waypoints: Vec::new(),
        gate: None,
    }
}

fn free_spot(rng: &mut ChaCha8Rng, taken: &[V2], x: (f64, f64), y: (f64, f64), min_d: f64) -> V2 {
    let mut p = [0.0; 2];
    for _ in 0..200 {
        p = [rng.random_range(x.0..x.1), rng.random_range(y.0..y.1)];
        if taken
            .iter()
            .all(|q| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) >= min_d * min_d)
        {
            break;
        }
    }
    p
}

/// The preset `name` with PMDs of kind `pmd_type`.
pub fn build_with(name: &str, pmd_type: &str, o: &PresetOptions) -> Result<Scenario> {
    if pmd_type.is_empty() {
        return Err(SimError::UnknownKind {
            index: 0,
            kind: pmd_type.to_string(),
            known: builtin_types()
                .keys()
                .cloned()
                .collect::<Vec<_>>()
                .join(", "),
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(o.seed);
    let k = pmd_type;
    let mut agents: Vec<AgentSpec> = Vec::new();
    let mut obstacles: Vec<[f64; 4]> = Vec::new();
    let mut section = None;
    let mut max_time = 60.0;
    // area for extra pedestrians in the small presets
    let mut extra_area = ((0.0, 20.0), (-6.0, 6.0));
    match name {
        "two_opposite" => {
            obstacles = vec![[6.0, -2.0, 6.0, -0.6], [14.0, 1.0, 14.0, 2.5]];
            agents.push(agent(k, [0.0, 0.0], [20.0, 0.0], None));
            agents.push(agent(k, [20.0, 0.4], [0.0, 0.4], None));
        }
        "three_agents" => {
            obstacles = vec![[7.0, -2.5, 7.0, -0.9], [13.0, 0.9, 13.0, 2.5]];
            agents.push(agent(k, [0.0, 0.0], [20.0, 0.0], None));
            agents.push(agent(k, [20.0, 0.5], [0.0, -0.5], None));
            agents.push(agent(k, [10.0, -8.0], [10.0, 8.0], None));
            extra_area = ((0.0, 20.0), (-8.0, 8.0));
        }
        "five_with_group" => {
            // side by side, bodies 0.1 m apart at least (type2 bodies would overlap at +-0.4)
            let y = builtin_types()
                .get(k)
                .map_or(0.4, |t| (t.radius + 0.05).max(0.4));
            agents.push(agent(k, [0.0, -y], [20.0, -y], Some(1)));
            agents.push(agent(k, [0.0, y], [20.0, y], Some(1)));
            agents.push(agent(k, [20.0, 0.0], [0.0, 0.0], None));
            agents.push(agent(k, [10.0, -10.0], [10.0, 10.0], None));
            agents.push(agent(k, [3.0, 9.0], [17.0, -9.0], None));
            extra_area = ((0.0, 20.0), (-10.0, 10.0));
        }
        "gate" => {
            obstacles = vec![[0.0, -8.0, 0.0, -1.2], [0.0, 1.2, 0.0, 8.0]];
            section = Some(Section {
                line: [0.0, -1.2, 0.0, 1.2],
                depth_m: 2.0,
            });
            max_time = 300.0;
            let peds = o.pedestrians.unwrap_or(16);
            let pmds = o.pmds.unwrap_or(4);
            let mut taken: Vec<V2> = Vec::new();
            let total = peds + pmds;
            for a in 0..total {
                // interleave PMDs among pedestrians, alternate directions
                let is_pmd = pmds > 0 && a % (total / pmds.max(1)).max(1) == 0 && {
                    let placed = agents.iter().filter(|x| x.kind == k).count();
                    placed < pmds
                };
                let kind = if is_pmd { k } else { "pedestrian" };
                let side = if a % 2 == 0 { -1.0 } else { 1.0 };
                let xr = if side < 0.0 {
                    (-14.0, -5.0)
                } else {
                    (5.0, 14.0)
                };
                let p = free_spot(&mut rng, &taken, xr, (-5.0, 5.0), 1.0);
                taken.push(p);
                let c = [0.0, rng.random_range(-0.6..0.6)];
                let s = rng.random_range(0.9..1.1);
                let g = [c[0] + (c[0] - p[0]) * s, c[1] + (c[1] - p[1]) * s];
                let mut a = agent(kind, p, g, None);
                // a waypoint 1.5 m past the gate: only reachable through the opening
                a.waypoints = vec![[-side * 1.5, c[1]]];
                agents.push(a);
            }
            // top up if the interleaving placed fewer PMDs than asked
            let placed = agents.iter().filter(|x| x.kind == k).count();
            for a in agents
                .iter_mut()
                .filter(|x| x.kind != k)
                .take(pmds - placed.min(pmds))
            {
                let s = speed_of(k) / speed_of("pedestrian");
                a.kind = k.to_string();
                a.velocity = [a.velocity[0] * s, a.velocity[1] * s];
            }
        }
        "street_low" | "street_heavy" => {
            let heavy = name == "street_heavy";
            obstacles = vec![[0.0, -3.0, 50.0, -3.0], [0.0, 3.0, 50.0, 3.0]];
            section = Some(Section {
                line: [25.0, -3.0, 25.0, 3.0],
                depth_m: 2.0,
            });
            max_time = 300.0;
            let peds = o.pedestrians.unwrap_or(if heavy { 120 } else { 20 });
            let pmds = o.pmds.unwrap_or(if heavy { 8 } else { 4 });
            let mut taken: Vec<V2> = Vec::new();
            for m in 0..pmds {
                let east = m % 2 == 0;
                let x = if east { (0.5, 3.0) } else { (47.0, 49.5) };
                let p = free_spot(&mut rng, &taken, x, (-2.0, 2.0), 1.0);
                taken.push(p);
                let gx = if east { 49.5 } else { 0.5 };
                let g = [gx, rng.random_range(-2.0..2.0)];
                agents.push(agent(k, p, g, None));
            }
            for _ in 0..peds {
                let p = free_spot(&mut rng, &taken, (2.0, 48.0), (-2.4, 2.4), 1.0);
                taken.push(p);
                let gx = if rng.random_bool(0.5) { 49.5 } else { 0.5 };
                let g = [gx, rng.random_range(-2.4..2.4)];
                agents.push(agent("pedestrian", p, g, None));
            }
        }
        _ => return Err(SimError::UnknownPreset(name.to_string())),
    }
    if matches!(name, "two_opposite" | "three_agents" | "five_with_group") {
        let n = o.pedestrians.unwrap_or(0);
        let ((x0, x1), (y0, y1)) = extra_area;
        let mut taken: Vec<V2> = agents.iter().map(|a| a.position).collect();
        for _ in 0..n {
            let p = free_spot(&mut rng, &taken, (x0, x1), (y0, y1), 1.0);
            taken.push(p);
            let g = [x0 + x1 - p[0], y0 + y1 - p[1]];
            agents.push(agent("pedestrian", p, g, None));
        }
    }
    Ok(Scenario {
        agents,
        obstacles,
        obstacle_order: Default::default(),
        model: o.model,
        dt: None,
        steps: None,
        max_time_s: Some(max_time),
        seed: o.seed,
        anchor: None,
        include_local: false,
        section,
        shy_distance_m: Some(0.5),
        types: Default::default(),
        neighbours: Default::default(),
        leave_on_arrival: None,
        arrival_radius_m: None,
        stop_speed_mps: None,
        stop_when_arrived: None,
        noise: 0.0,
        anisotropy: None,
        body_friction: None,
    })
}

/// Benchmark crowd: `n` pedestrians at 0.3 per m^2 in a square of side `sqrt(n / 0.3)` between
/// two walls (its top and bottom edges), half walking east and half west (1.0-1.4 m/s) to goals
/// just beyond the opposite edge. Grid neighbours (`neighbours.mode = "grid"`), 100 steps.
pub fn crowd(n: usize, seed: u64, model: Model) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let side = (n as f64 / 0.3).sqrt().max(2.0);
    let mut agents = Vec::with_capacity(n);
    for k in 0..n {
        let p = [
            rng.random_range(0.0..side),
            rng.random_range(0.5..side - 0.5),
        ];
        let east = k % 2 == 0;
        let g = [
            if east { side + 1.0 } else { -1.0 },
            rng.random_range(0.5..side - 0.5),
        ];
        let sp = rng.random_range(1.0..1.4);
        let (e, _) = normalize(sub(g, p));
        agents.push(AgentSpec {
            position: p,
            velocity: [e[0] * sp, e[1] * sp],
            goal: g,
            kind: "pedestrian".into(),
            group: None,
            tau: None,
            desired_speed: None,
            waypoints: Vec::new(),
            gate: None,
        });
    }
    let mut s =
        build_with("two_opposite", "type1", &PresetOptions::default()).expect("built-in preset");
    s.agents = agents;
    s.obstacles = vec![[0.0, 0.0, side, 0.0], [0.0, side, side, side]];
    s.model = model;
    s.max_time_s = None;
    s.steps = Some(100);
    s.dt = Some(0.4);
    s.neighbours.mode = crate::NeighbourMode::Grid;
    s.stop_when_arrived = Some(false);
    s
}

/// Corridor of `length` x `width` m (walls `y = 0` and `y = width`, extended 100 m beyond
/// both ends so that agents leaving it stay between walls) holding `n` pedestrians on a
/// jittered square lattice (seeded ChaCha8; bodies never overlap at the start), all walking
/// east, or with `bidirectional` east and west in a checkerboard, at 1.3 m/s to goals 90 m past the
/// far end. Grid neighbours, arrived agents leave, 0.1 s steps, `max_time_s` 30. Used for the
/// fundamental diagram and the JuPedSim comparison (`docs/simulation-validation.md`).
pub fn corridor(
    n: usize,
    length: f64,
    width: f64,
    seed: u64,
    bidirectional: bool,
    model: Model,
) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let r = 0.3;
    // lattice with about n cells, cols / rows ~ length / usable width
    let usable = (width - 2.0 * r - 0.1).max(0.0);
    let rows = ((n as f64 * usable / length).sqrt().round() as usize).max(1);
    let cols = n.div_ceil(rows);
    let dx = length / cols as f64;
    let dy = if rows > 1 {
        usable / (rows - 1) as f64
    } else {
        0.0
    };
    let jx = ((dx - 2.0 * r - 0.02) / 2.0).max(0.0);
    let jy = if rows > 1 {
        ((dy - 2.0 * r - 0.02) / 2.0).clamp(0.0, 0.05)
    } else {
        0.0
    };
    let mut agents = Vec::with_capacity(n);
    for k in 0..n {
        let (c, row) = (k / rows, k % rows);
        let mut p = [
            (c as f64 + 0.5) * dx,
            r + 0.05 + row as f64 * dy + if rows == 1 { usable / 2.0 } else { 0.0 },
        ];
        if jx > 0.0 {
            p[0] += rng.random_range(-jx..=jx);
        }
        if jy > 0.0 {
            p[1] += rng.random_range(-jy..=jy);
        }
        // checkerboard, so that no lanes are formed at the start
        let east = !bidirectional || (c + row) % 2 == 0;
        let g = [if east { length + 90.0 } else { -90.0 }, p[1]];
        agents.push(agent("pedestrian", p, g, None));
    }
    let mut s =
        build_with("two_opposite", "type1", &PresetOptions::default()).expect("built-in preset");
    s.agents = agents;
    s.obstacles = vec![
        [-100.0, 0.0, length + 100.0, 0.0],
        [-100.0, width, length + 100.0, width],
    ];
    s.model = model;
    s.seed = seed;
    s.max_time_s = Some(30.0);
    s.neighbours.mode = crate::NeighbourMode::Grid;
    s.shy_distance_m = Some(0.5);
    s
}

/// The fundamental-diagram corridor (`docs/simulation-validation.md`): pedestrians at density
/// `rho` (1/m^2) in a `length` x 3 m corridor, all walking east, on a staggered lattice of about
/// isotropic spacing (`round(3 sqrt(rho))` rows, at most 4 so that bodies of radius 0.3 m fit
/// between the walls; jitter up to +-5 cm along x), desired speeds drawn from Weidmann's
/// free-speed distribution N(1.34, `v0_sd`) m/s clipped to [0.8, 1.9] and starting at it,
/// neighbour cut-off 4 m, the `paper` model with the given `anisotropy`. The corridor is open:
/// measure in a box well inside the crowd.
pub fn fd_corridor(
    rho: f64,
    length: f64,
    seed: u64,
    v0_sd: f64,
    anisotropy: Option<f64>,
) -> Scenario {
    let w = 3.0;
    let n = (rho * length * w).round() as usize;
    let mut s = corridor(n, length, w, seed, false, Model::Paper);
    let rows = ((w * rho.sqrt()).round() as usize).clamp(1, 4);
    let cols = n.div_ceil(rows);
    let dx = length / cols as f64;
    let (y0, y1) = (0.35, w - 0.35);
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(1000));
    for (k, a) in s.agents.iter_mut().enumerate() {
        let (c, row) = (k / rows, k % rows);
        let y = if rows == 1 {
            w / 2.0
        } else {
            y0 + (y1 - y0) * row as f64 / (rows - 1) as f64
        };
        let stagger = if row % 2 == 1 { 0.5 * dx } else { 0.0 };
        let jitter = (0.5 * (dx - 0.62)).clamp(0.0, 0.05);
        let x = (c as f64 + 0.25) * dx + stagger + rng.random_range(-1.0..=1.0) * jitter;
        a.position = [x, y];
        a.goal = [length + 90.0, y];
        // Box-Muller
        let u1: f64 = rng.random_range(1e-12..1.0);
        let u2: f64 = rng.random_range(0.0..1.0);
        let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
        let v0 = (1.34 + v0_sd * z).clamp(0.8, 1.9);
        a.desired_speed = Some(v0);
        a.velocity = [v0, 0.0];
    }
    s.neighbours.cutoff_m = 4.0;
    s.anisotropy = anisotropy;
    s
}

/// Bottleneck: a 10 m x 8 m room (`x` in [-10, 0], `y` in [-4, 4]) whose right wall has an exit of
/// `exit_width` m centred on `y = 0`, continued by a 2 m long passage of the same width; `n`
/// pedestrians on a jittered lattice in the room (x in [-9.5, -1]) walk to `(6, 0)`, past a
/// waypoint in the passage. The section is the exit line. Paper-model defaults otherwise,
/// `max_time_s` 200.
pub fn bottleneck(n: usize, exit_width: f64, seed: u64, model: Model) -> Scenario {
    let h = exit_width / 2.0;
    let mut s = corridor(n, 8.5, 7.4, seed, false, model);
    for a in &mut s.agents {
        // the corridor lattice spans x in [0, 8.5], y in [0, 7.4]: move it into the room
        a.position = [a.position[0] - 9.5, a.position[1] - 3.7];
        a.goal = [6.0, 0.0];
        a.waypoints = vec![[1.0, 0.0]];
        a.velocity = [0.0, 0.0]; // start at rest (the paper model's v0 is the kind's)
    }
    s.obstacles = vec![
        [-10.0, -4.0, 0.0, -4.0],
        [-10.0, 4.0, 0.0, 4.0],
        [-10.0, -4.0, -10.0, 4.0],
        [0.0, -4.0, 0.0, -h],
        [0.0, h, 0.0, 4.0],
        [0.0, -h, 2.0, -h],
        [0.0, h, 2.0, h],
    ];
    s.section = Some(Section {
        line: [0.0, -h, 0.0, h],
        depth_m: 1.0,
    });
    s.max_time_s = Some(200.0);
    s
}

/// Pedestrian body radius of the bottleneck validation, m: half the shoulder breadth of an
/// adult, 0.46 m (Weidmann 1993's body ellipse 0.46 m x 0.28 m; Fruin 1971: 0.457 m). Through a
/// gap a body has to fit its shoulders; the built-in pedestrian's 0.3 m disc (0.28 m^2) is
/// 2.5 times the area of that ellipse (0.10 m^2) and makes a 0.8 m exit 1.33 bodies wide.
pub const SHOULDER_RADIUS_M: f64 = 0.23;

/// [`bottleneck`] as the validation runs it (`docs/simulation-validation.md`, "Validation:
/// bottleneck flow"): the `paper` model with pedestrians of radius [`SHOULDER_RADIUS_M`] and
/// without the body contact's sliding friction (`body_friction: false`); everything else as
/// in the study's model (no anisotropy). With `gate` every agent steers to the nearest point of
/// the exit line until it has passed it (`AgentSpec::gate`) instead of to the waypoint in the
/// middle of the passage.
pub fn bottleneck_validation(n: usize, exit_width: f64, seed: u64, gate: bool) -> Scenario {
    let mut s = bottleneck(n, exit_width, seed, Model::Paper);
    let mut t = builtin_types()["pedestrian"].clone();
    t.radius = SHOULDER_RADIUS_M;
    s.types.insert("pedestrian".into(), t);
    s.body_friction = Some(false);
    if gate {
        let h = exit_width / 2.0;
        for a in &mut s.agents {
            a.gate = Some([0.0, -h, 0.0, h]);
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_presets_build_and_validate() {
        for n in NAMES {
            for t in ["type1", "type2"] {
                let s = build(n, t).unwrap();
                s.validate(&crate::Limits::default()).unwrap();
                assert!(s.agents.iter().any(|a| a.kind == t), "{n} {t}");
            }
        }
        assert!(matches!(
            build("nope", "type1"),
            Err(SimError::UnknownPreset(_))
        ));
        let g = build("gate", "type2").unwrap();
        assert_eq!(g.agents.iter().filter(|a| a.kind == "type2").count(), 4);
        assert_eq!(g.agents.len(), 20);
        let h = build("street_heavy", "type1").unwrap();
        assert_eq!(h.agents.len(), 128);
    }
}
