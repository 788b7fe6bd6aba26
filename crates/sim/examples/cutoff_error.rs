//! Force error of the grid cut-off: total force per agent with `grid` (several cut-offs) against
//! `exact`, on the benchmark crowd (pedestrians at 0.3 / m^2 moving at 1.0-1.4 m/s), after
//! 20 steps so that the crowd has organised itself, for both models.
//!
//! `cargo run -p shyway-sim --release --example cutoff_error [-- N]`

use shyway_sim::{Limits, Model, NeighbourMode, Simulation, presets::crowd};

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    println!(
        "| model | cut-off (m) | max |dF| (m/s^2) | RMS |dF| (m/s^2) | RMS |F| (m/s^2) | max |dF| / RMS |F| |"
    );
    println!("|---|---|---|---|---|---|");
    for model in [Model::Pysocialforce, Model::Paper] {
        let mut base = crowd(n, 3, model);
        base.dt = Some(if model == Model::Paper { 0.1 } else { 0.4 });
        // evolve a little with exact forces, then compare on that state
        base.neighbours.mode = NeighbourMode::Exact;
        base.steps = Some(20);
        let warm = shyway_sim::run(&base, &Limits::unlimited()).expect("run");
        let mut state = base.clone();
        for (a, t) in state.agents.iter_mut().zip(&warm.agents) {
            a.position = *t.samples.last().unwrap();
        }
        // velocities: rerun the same steps in a Simulation to get them
        let mut sim = Simulation::new(&base, &Limits::unlimited()).unwrap();
        while sim.step() {}
        for (a, v) in state.agents.iter_mut().zip(sim.velocities()) {
            if model == Model::Paper {
                a.velocity = *v;
            }
        }
        let exact = {
            let mut s = state.clone();
            s.neighbours.mode = NeighbourMode::Exact;
            if model == Model::Pysocialforce {
                // keep the initial speeds (max speed = 1.3 x initial) and set the evolved velocity
                // through a one-step-free path: forces depend on the current velocity only
                for (a, v) in s.agents.iter_mut().zip(sim.velocities()) {
                    let l = (v[0] * v[0] + v[1] * v[1]).sqrt();
                    if l > 0.0 {
                        a.velocity = *v;
                    }
                }
            }
            Simulation::new(&s, &Limits::unlimited()).unwrap().forces()
        };
        let rms_f =
            (exact.iter().map(|f| f[0] * f[0] + f[1] * f[1]).sum::<f64>() / n as f64).sqrt();
        for cut in [3.0, 5.0, 8.0, 10.0, 12.0, 15.0] {
            let mut s = state.clone();
            if model == Model::Pysocialforce {
                for (a, v) in s.agents.iter_mut().zip(sim.velocities()) {
                    let l = (v[0] * v[0] + v[1] * v[1]).sqrt();
                    if l > 0.0 {
                        a.velocity = *v;
                    }
                }
            }
            s.neighbours.mode = NeighbourMode::Grid;
            s.neighbours.cutoff_m = cut;
            let g = Simulation::new(&s, &Limits::unlimited()).unwrap().forces();
            let errs: Vec<f64> = g
                .iter()
                .zip(&exact)
                .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt())
                .collect();
            let max = errs.iter().cloned().fold(0.0, f64::max);
            let rms = (errs.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt();
            println!(
                "| {model:?} | {cut} | {max:.2e} | {rms:.2e} | {rms_f:.2} | {:.1e} |",
                max / rms_f
            );
        }
    }
}
