//! Criterion benchmarks: exact betweenness on synthetic street grids of the
//! size of a Milan test box (60 x 60, ~3,600 nodes, ~7,600 edges) and smaller.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use shyway_betweenness::testgraph::{GridParams, street_grid};
use shyway_betweenness::{Csr, betweenness, dijkstra, edge_betweenness_sampled};

fn graph(side: usize) -> Csr {
    let tg = street_grid(&GridParams::sized(side, side), 1);
    Csr::from_edges(tg.n, &tg.edges).expect("valid test graph")
}

fn bench_betweenness(c: &mut Criterion) {
    let mut group = c.benchmark_group("betweenness_exact");
    group.sample_size(10);
    for side in [30, 60] {
        let g = graph(side);
        group.bench_with_input(BenchmarkId::from_parameter(side * side), &g, |b, g| {
            b.iter(|| betweenness(g))
        });
    }
    group.finish();

    let g = graph(60);
    let mut group = c.benchmark_group("betweenness_sampled_3600");
    group.sample_size(10);
    for k in [100, 360] {
        group.bench_with_input(BenchmarkId::from_parameter(k), &k, |b, &k| {
            b.iter(|| edge_betweenness_sampled(&g, k, 7))
        });
    }
    group.finish();

    c.bench_function("dijkstra_corner_to_corner_3600", |b| {
        b.iter(|| dijkstra(&g, 0, (g.node_count() - 1) as u32, |e| g.length(e)))
    });
}

criterion_group!(benches, bench_betweenness);
criterion_main!(benches);
