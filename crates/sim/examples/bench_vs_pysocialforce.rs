//! shyway-sim against pysocialforce 1.1.2 on the same scenarios ([`shyway_sim::presets::crowd`]:
//! pedestrians at 0.3 / m^2 between two walls, counterflow), time per 0.4 s step.
//!
//! `cargo run -p shyway-sim --release --example bench_vs_pysocialforce [-- STEPS]`
//!
//! Runs `tests/reference/sim/bench_pysocialforce.py` (python3 + pysocialforce) for 50, 200 and
//! 1000 agents; 10,000 agents are run in Rust only (pysocialforce's all-pairs arrays would take
//! n^2 x 16 B = 1.6 GB each). Rust columns: `pysocialforce` model with the grid (default 10 m
//! cut-off) and all pairs, and the `paper` model with the grid at dt 0.4 s.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use shyway_sim::{Limits, Model, NeighbourMode, Scenario, Simulation, presets::crowd};

fn rust_ms(s: &Scenario, steps: u64) -> f64 {
    let mut sim = Simulation::new(s, &Limits::unlimited()).expect("scenario");
    for _ in 0..2 {
        sim.step();
    }
    let t0 = Instant::now();
    for _ in 0..steps {
        sim.step();
    }
    t0.elapsed().as_secs_f64() * 1000.0 / steps as f64
}

fn main() {
    let steps: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let sizes = [50usize, 200, 1000, 10_000];
    let dir = std::env::temp_dir().join(format!("shyway-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut files = Vec::new();
    for &n in &sizes[..3] {
        let s = crowd(n, 1, Model::Pysocialforce);
        let f = dir.join(format!("crowd_{n}.json"));
        std::fs::write(&f, serde_json::to_vec(&s).unwrap()).unwrap();
        files.push(f);
    }
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/reference/sim/bench_pysocialforce.py");
    eprintln!("timing pysocialforce ...");
    let py = Command::new("python3")
        .arg(&script)
        .arg("--steps")
        .arg(steps.to_string())
        .args(&files)
        .output();
    let mut py_ms: Vec<Option<f64>> = vec![None; sizes.len()];
    match py {
        Ok(o) if o.status.success() => {
            for line in String::from_utf8_lossy(&o.stdout).lines() {
                if let Ok(v) = serde_json::from_str::<serde_json::Value>(line) {
                    let n = v["agents"].as_u64().unwrap_or(0) as usize;
                    if let Some(k) = sizes.iter().position(|&s| s == n) {
                        py_ms[k] = v["ms_per_step"].as_f64();
                    }
                }
            }
        }
        Ok(o) => eprintln!(
            "pysocialforce bench failed: {}",
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => eprintln!("python3 not available: {e}"),
    }
    println!(
        "rayon threads: {}; {steps} timed steps after 2 warm-up steps",
        rayon::current_num_threads()
    );
    println!(
        "| agents | pysocialforce (ms/step) | rust pysf grid (ms/step) | ratio | rust pysf exact (ms/step) | ratio | rust paper grid (ms/step) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (k, &n) in sizes.iter().enumerate() {
        let s = crowd(n, 1, Model::Pysocialforce);
        let grid = rust_ms(&s, steps);
        let exact = if n <= 1000 {
            let mut e = s.clone();
            e.neighbours.mode = NeighbourMode::Exact;
            Some(rust_ms(&e, steps))
        } else {
            None
        };
        let mut p = crowd(n, 1, Model::Paper);
        p.dt = Some(0.4);
        let paper = rust_ms(&p, steps);
        let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.3}"));
        let r = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => format!("{:.0}x", a / b),
            _ => "-".into(),
        };
        println!(
            "| {n} | {} | {grid:.3} | {} | {} | {} | {paper:.3} |",
            f(py_ms[k]),
            r(py_ms[k], Some(grid)),
            f(exact),
            r(py_ms[k], exact),
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
