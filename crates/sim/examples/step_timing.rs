//! Time steps of the benchmark crowd in Rust only.
//!
//! `cargo run -p shyway-sim --release --example step_timing -- N [STEPS] [paper|pysocialforce] [CUTOFF]`

use std::time::Instant;

use shyway_sim::{Limits, Model, Simulation, presets::crowd};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(1).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let steps: u64 = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let model = if a.get(3).map(String::as_str) == Some("paper") {
        Model::Paper
    } else {
        Model::Pysocialforce
    };
    let mut s = crowd(n, 1, model);
    s.dt = Some(0.4);
    if let Some(c) = a.get(4).and_then(|s| s.parse().ok()) {
        s.neighbours.cutoff_m = c;
    }
    let mut sim = Simulation::new(&s, &Limits::unlimited()).unwrap();
    sim.set_recording(false);
    sim.step();
    let mut times = Vec::new();
    for _ in 0..steps {
        let t0 = Instant::now();
        sim.step();
        times.push(t0.elapsed().as_secs_f64() * 1000.0);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{n} agents {model:?} cutoff {} m, threads {}: median {:.2} ms/step, min {:.2}, max {:.2}",
        s.neighbours.cutoff_m,
        rayon::current_num_threads(),
        times[times.len() / 2],
        times[0],
        times[times.len() - 1]
    );
}
