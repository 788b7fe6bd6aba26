//! Error of the sampled estimates `edge_betweenness_sampled` (k sources)
//! and `edge_betweenness_estimated` (the same share of fold groups, swept)
//! against the exact values on a real-size synthetic street grid (default 60 x 60,
//! ~3,600 nodes, ~7,800 edges, like a 5 km box of Milan).
//!
//! ```text
//! cargo run -p shyway-betweenness --release --example sampled_error -- [side] [seeds]
//! ```
//!
//! Columns: `k` sources; time; mean |error| divided by the mean exact value
//! (over all edges); max |error| divided by the max exact value; mean
//! relative error over the top 1 % of edges by exact value; overlap of the
//! top 100 edges. Averaged over `seeds` seeds (default 5).

use std::time::Instant;

use shyway_betweenness::testgraph::{GridParams, street_grid};
use shyway_betweenness::{
    Csr, edge_betweenness, edge_betweenness_estimated, edge_betweenness_sampled,
};

fn top(values: &[f64], count: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..values.len()).collect();
    idx.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
    idx.truncate(count);
    idx
}

fn main() {
    let mut args = std::env::args().skip(1);
    let side: usize = args
        .next()
        .map_or(60, |s| s.parse().expect("side: integer"));
    let seeds: u64 = args
        .next()
        .map_or(5, |s| s.parse().expect("seeds: integer"));
    let tg = street_grid(&GridParams::sized(side, side), 1);
    let g = Csr::from_edges(tg.n, &tg.edges).expect("valid graph");
    let t0 = Instant::now();
    let exact = edge_betweenness(&g);
    let exact_secs = t0.elapsed().as_secs_f64();
    let m = exact.len() as f64;
    let mean_exact = exact.iter().sum::<f64>() / m;
    let max_exact = exact.iter().copied().fold(0.0, f64::max);
    let top1 = top(&exact, (exact.len() / 100).max(1));
    let top100 = top(&exact, 100);
    println!(
        "{}x{} grid: {} nodes, {} edges; exact in {:.3} s on {} threads; {} seeds per k",
        side,
        side,
        tg.n,
        tg.edges.len(),
        exact_secs,
        rayon::current_num_threads(),
        seeds
    );
    println!(
        "{:>9} {:>6} {:>6} {:>9} | {:>14} {:>13} {:>14} {:>12}",
        "method",
        "k",
        "k/n",
        "time s",
        "mean|err|/mean",
        "max|err|/max",
        "top1% rel err",
        "top100 hits"
    );
    // `sampled`: k sources, each its own search; `estimated`: the same share of the
    // exact computation's fold groups, swept.
    type Estimate<'a> = (&'a str, Box<dyn Fn(f64, u64) -> Vec<f64> + 'a>);
    let methods: [Estimate; 2] = [
        (
            "sampled",
            Box::new(|frac, seed| {
                let k = ((tg.n as f64 * frac).round() as usize).max(1);
                edge_betweenness_sampled(&g, k, seed)
            }),
        ),
        (
            "estimated",
            Box::new(|frac, seed| edge_betweenness_estimated(&g, frac, seed)),
        ),
    ];
    for (name, estimate) in &methods {
        for frac in [0.01, 0.025, 0.05, 0.1, 0.25, 0.5] {
            let k = ((tg.n as f64 * frac).round() as usize).max(1);
            let (mut secs, mut mean_err, mut max_err, mut top_err, mut hits) =
                (0.0, 0.0, 0.0, 0.0, 0.0);
            for seed in 0..seeds {
                let t0 = Instant::now();
                let est = estimate(frac, seed);
                secs += t0.elapsed().as_secs_f64();
                let err: Vec<f64> = est.iter().zip(&exact).map(|(a, b)| (a - b).abs()).collect();
                mean_err += err.iter().sum::<f64>() / m / mean_exact;
                max_err += err.iter().copied().fold(0.0, f64::max) / max_exact;
                top_err += top1.iter().map(|&e| err[e] / exact[e]).sum::<f64>() / top1.len() as f64;
                let est_top = top(&est, 100);
                hits += top100.iter().filter(|e| est_top.contains(e)).count() as f64;
            }
            let s = seeds as f64;
            println!(
                "{:>9} {:>6} {:>5.1}% {:>9.4} | {:>13.1}% {:>12.1}% {:>13.1}% {:>12.1}",
                name,
                k,
                frac * 100.0,
                secs / s,
                100.0 * mean_err / s,
                100.0 * max_err / s,
                100.0 * top_err / s,
                hits / s
            );
        }
    }
}
