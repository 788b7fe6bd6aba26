//! Criterion bench: one 0.4 s step of the benchmark crowd (`presets::crowd`), both models,
//! 50 / 200 / 1000 / 10,000 agents, grid neighbours (10 m cut-off). The same scenarios are timed
//! in pysocialforce by `tests/reference/sim/bench_pysocialforce.py`; the example
//! `bench_vs_pysocialforce` prints both side by side.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use shyway_sim::{Limits, Model, Simulation, presets::crowd};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    g.sample_size(10);
    for model in [Model::Pysocialforce, Model::Paper] {
        for n in [50usize, 200, 1000, 10_000] {
            let mut s = crowd(n, 1, model);
            s.dt = Some(0.4);
            s.steps = Some(u64::MAX / 4);
            let mut sim = Simulation::new(&s, &Limits::unlimited()).unwrap();
            sim.set_recording(false);
            g.bench_with_input(BenchmarkId::new(format!("{model:?}"), n), &n, |b, _| {
                b.iter(|| sim.step())
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
