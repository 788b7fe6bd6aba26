//! Times exact betweenness on graph JSON files, ours only (for profiling):
//! the default (hierarchy sweeps) and, with `--classic`, side by side with
//! the classic search per source, in alternating rounds, with the ratio and
//! the largest relative difference between the two.
//!
//! ```text
//! cargo run -p shyway-betweenness --release --example bc_time -- [--repeat N] [--classic] GRAPH.json...
//! ```
#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use shyway_betweenness::{Csr, bc::betweenness_classic, betweenness};

fn main() {
    let mut repeat = 5;
    let mut files = Vec::new();
    let mut classic = false;
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        if a == "--classic" {
            classic = true;
        } else if a == "--repeat" {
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
        let mut best = [f64::INFINITY; 2];
        let mut sum = [0.0; 2];
        let mut results = [None, None];
        for _ in 0..repeat {
            for (k, run) in [betweenness, betweenness_classic].into_iter().enumerate() {
                if k == 1 && !classic {
                    continue;
                }
                let t = Instant::now();
                let bc = run(&g);
                let s = t.elapsed().as_secs_f64();
                best[k] = best[k].min(s);
                sum[k] += s;
                results[k] = Some(bc);
            }
        }
        println!(
            "{f}: {n} nodes, {} edges: best {:.3} s, mean {:.3} s",
            edges.len(),
            best[0],
            sum[0] / repeat as f64
        );
        if let [Some(ours), Some(other)] = &results {
            let dev = ours
                .edges
                .iter()
                .zip(&other.edges)
                .chain(ours.nodes.iter().zip(&other.nodes))
                .map(|(a, b)| (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE))
                .fold(0.0, f64::max);
            println!(
                "  classic: best {:.3} s, mean {:.3} s; classic / sweeps {:.2}x; max relative difference {dev:.1e}",
                best[1],
                sum[1] / repeat as f64,
                best[1] / best[0]
            );
        }
    }
}
