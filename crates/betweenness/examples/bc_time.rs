//! Times exact betweenness on graph JSON files, ours only (for profiling).
//!
//! ```text
//! cargo run -p shyway-betweenness --release --example bc_time -- [--repeat N] GRAPH.json...
//! ```
#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use shyway_betweenness::{Csr, betweenness};

fn main() {
    let mut repeat = 5;
    let mut files = Vec::new();
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        if a == "--repeat" {
            repeat = it.next().and_then(|v| v.parse().ok()).expect("--repeat N");
        } else {
            files.push(a);
        }
    }
    for f in files {
        let (n, edges) = if let Some(side) = f.strip_prefix("grid:") {
            let side: usize = side.parse().expect("grid:SIDE");
            let tg = shyway_betweenness::testgraph::street_grid(
                &shyway_betweenness::testgraph::GridParams::sized(side, side),
                1,
            );
            (tg.n, tg.edges)
        } else {
            common::read_graph(std::path::Path::new(&f))
        };
        let g = Csr::from_edges(n, &edges).expect("valid graph");
        let mut best = f64::INFINITY;
        let mut sum = 0.0;
        for _ in 0..repeat {
            let t = Instant::now();
            let bc = betweenness(&g);
            let s = t.elapsed().as_secs_f64();
            std::hint::black_box(bc);
            best = best.min(s);
            sum += s;
        }
        println!(
            "{f}: {n} nodes, {} edges: best {best:.3} s, mean {:.3} s",
            edges.len(),
            sum / repeat as f64
        );
    }
}
