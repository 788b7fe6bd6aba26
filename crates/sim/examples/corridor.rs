//! Corridor measurements of the `paper` model (see `docs/simulation-validation.md`):
//!
//! * `fd [--anisotropy LAMBDA] [--v0-sd SD] [--seed S] [--json]`: fundamental diagram. The 100 m x 3 m
//!   corridor of [`fd_corridor`] filled at density rho, everybody walking east; mean speed and
//!   density in the box x in [45, 55] m over t in [5, 25] s (the box stays inside the crowd, its
//!   density stays within ~10 % of the initial one). Prints `rho_init rho_box speed flow` per
//!   line, as JSON with `--json`.
//! * `bench N T [CUTOFF] [--batched-only | --pair-loop-only]`: N pedestrians (default 1000) in
//!   a 100 m x 10 m corridor, bidirectional (checkerboard start), simulated for T s (default
//!   20): wall time per simulated second and the deepest overlap (CUTOFF: the grid cut-off,
//!   default 10 m), with the batched neighbour pass and then with the pair loop, and their
//!   ratio (`tests/reference/sim/speed_table.py` runs it beside JuPedSim).
//!
//! * `scenario N L W BIDIR`: the corridor scenario as JSON (for the JuPedSim script);
//!   `fd-scenario RHO`: the fundamental-diagram corridor at density RHO;
//!   `bottleneck-scenario B`: the bottleneck with a B m exit.
//! * `bottleneck [--anisotropy LAMBDA] [--radius R] [--no-friction] [--seed S] [--validation [--gate]]`:
//!   specific flow through 0.8, 1.0 and 1.2 m exits of [`shyway_sim::presets::bottleneck`]
//!   (the study model), or with `--validation` of
//!   [`shyway_sim::presets::bottleneck_validation`] (shoulder-width bodies, no friction; with
//!   `--gate` steering to the nearest point of the exit), with the other options on top.
//!
//! `cargo run -p shyway-sim --release --example corridor -- fd|bench [N] [T]`

use std::time::Instant;

use shyway_sim::presets::{corridor, fd_corridor};
use shyway_sim::{Limits, Model, Simulation};

/// (density in the box, mean speed, specific flow) for initial density `rho`: corridor 100 m
/// long, box x in [45, 55] m, t in [5, 25] s (see `docs/simulation-validation.md`). The same
/// measurement as `crates/sim/tests/validation.rs` (`Outcome::box_density_speed`).
pub fn fd_point(rho: f64, seed: u64, v0_sd: f64, anisotropy: Option<f64>) -> (f64, f64, f64) {
    let mut s = fd_corridor(rho, 100.0, seed, v0_sd, anisotropy);
    s.max_time_s = Some(25.0);
    let out = shyway_sim::run(&s, &Limits::unlimited()).expect("run");
    let (density, speed) = out
        .box_density_speed((45.0, 55.0), 3.0, (5.0, 25.0))
        .unwrap_or((0.0, 0.0));
    (density, speed, density * speed)
}

/// Override the pedestrian kind's body radius in `s`.
fn set_pedestrian_radius(s: &mut shyway_sim::Scenario, r: f64) {
    let mut t = shyway_sim::builtin_types()["pedestrian"].clone();
    t.radius = r;
    s.types.insert("pedestrian".into(), t);
}

/// `--anisotropy LAMBDA` on the command line.
fn anisotropy_arg(args: &[String]) -> Option<f64> {
    let k = args.iter().position(|a| a == "--anisotropy")?;
    args.get(k + 1).and_then(|a| a.parse().ok())
}

/// `--v0-sd SD` on the command line, default Weidmann's 0.26 m/s.
fn v0_sd_arg(args: &[String]) -> f64 {
    args.iter()
        .position(|a| a == "--v0-sd")
        .and_then(|k| args.get(k + 1))
        .and_then(|a| a.parse().ok())
        .unwrap_or(0.26)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1).map(String::as_str) {
        Some("scenario") => {
            // the corridor as scenario JSON, for tests/reference/sim/jupedsim_corridor.py
            let num = |k: usize, d: f64| args.get(k).and_then(|a| a.parse().ok()).unwrap_or(d);
            let s = corridor(
                num(2, 1000.0) as usize,
                num(3, 100.0),
                num(4, 10.0),
                1,
                num(5, 1.0) != 0.0,
                Model::Paper,
            );
            println!("{}", serde_json::to_string(&s).expect("json"));
        }
        Some("fd-scenario") => {
            // the fundamental-diagram corridor (study model) at density RHO, for JuPedSim
            let rho: f64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(1.0);
            let s = fd_corridor(rho, 100.0, 1, v0_sd_arg(&args), None);
            println!("{}", serde_json::to_string(&s).expect("json"));
        }
        Some("bottleneck-scenario") => {
            let b: f64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(1.0);
            let s = shyway_sim::presets::bottleneck(150, b, 1, Model::Paper);
            println!("{}", serde_json::to_string(&s).expect("json"));
        }
        Some("bottleneck") => {
            let val = |name: &str| {
                args.iter()
                    .position(|a| a == name)
                    .and_then(|k| args.get(k + 1))
                    .and_then(|a| a.parse::<f64>().ok())
            };
            let seed = val("--seed").map_or(1, |v| v as u64);
            for b in [0.8, 1.0, 1.2] {
                let mut s = if args.iter().any(|a| a == "--validation") {
                    shyway_sim::presets::bottleneck_validation(
                        150,
                        b,
                        seed,
                        args.iter().any(|a| a == "--gate"),
                    )
                } else {
                    shyway_sim::presets::bottleneck(150, b, seed, Model::Paper)
                };
                s.anisotropy = anisotropy_arg(&args);
                if let Some(r) = val("--radius") {
                    set_pedestrian_radius(&mut s, r);
                }
                if args.iter().any(|a| a == "--no-friction") {
                    s.body_friction = Some(false);
                }
                let out = shyway_sim::run(&s, &Limits::unlimited()).expect("run");
                let crossed = out.metrics.section_crossings();
                let Some(js) = out.metrics.steady_specific_flow(b) else {
                    println!("width {b} crossed {crossed} (too few for a flow)");
                    continue;
                };
                println!(
                    "width {b} crossed {crossed} specific_flow_per_m_s {js:.3} deepest_agent_m {:.4} deepest_wall_m {:.4}",
                    out.metrics.overlap.deepest_agent_m, out.metrics.overlap.deepest_wall_m
                );
            }
        }
        Some("bench") => {
            let n: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(1000);
            let t: f64 = args.get(3).and_then(|a| a.parse().ok()).unwrap_or(20.0);
            let mut s = corridor(n, 100.0, 10.0, 1, true, Model::Paper);
            s.max_time_s = Some(t);
            s.stop_when_arrived = Some(false);
            if let Some(c) = args.get(4).and_then(|a| a.parse().ok()) {
                s.neighbours.cutoff_m = c;
            }
            // the batched neighbour pass (the default) and the pair loop it replaced, side by
            // side in one run (`--batched-only` skips the second)
            let mut walls = Vec::new();
            let only = |flag: &str| args.iter().any(|a| a == flag);
            for batched in [true, false] {
                if (!batched && only("--batched-only")) || (batched && only("--pair-loop-only")) {
                    continue;
                }
                let mut sim = Simulation::new(&s, &Limits::unlimited()).expect("scenario");
                sim.set_recording(false);
                sim.set_batched_pairs(batched);
                let t0 = Instant::now();
                while sim.step() {}
                let wall = t0.elapsed().as_secs_f64();
                let out = sim.finish();
                let o = &out.metrics.overlap;
                let per = wall / out.metrics.sim_time_s;
                walls.push(per);
                println!(
                    "{} agents {n} sim_s {t} dt {} wall_s {wall:.3} wall_per_sim_s {per:.4} deepest_agent_m {:.4} deepest_wall_m {:.4} agent_contact_s {:.1} arrived {}",
                    if batched {
                        format!("batched ({:?})", shyway_sim::simd_level())
                    } else {
                        "pair-loop".to_string()
                    },
                    out.dt,
                    o.deepest_agent_m,
                    o.deepest_wall_m,
                    o.agent_contact_s,
                    out.metrics.arrived
                );
            }
            if let [b, p] = walls[..] {
                println!("pair-loop / batched wall time: {:.2}", p / b);
            }
        }
        _ => {
            let json = args.iter().any(|a| a == "--json");
            let (sd, lambda) = (v0_sd_arg(&args), anisotropy_arg(&args));
            let seed = args
                .iter()
                .position(|a| a == "--seed")
                .and_then(|k| args.get(k + 1))
                .and_then(|a| a.parse().ok())
                .unwrap_or(1);
            let mut rows = Vec::new();
            for rho in [0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.5] {
                let (d, v, f) = fd_point(rho, seed, sd, lambda);
                rows.push(
                    serde_json::json!({"rho_init": rho, "density": d, "speed": v, "flow": f}),
                );
                if !json {
                    println!("{rho} {d:.3} {v:.3} {f:.3}");
                }
            }
            if json {
                println!("{}", serde_json::Value::Array(rows));
            }
        }
    }
}
