use shyway_betweenness::testgraph::{GridParams, shuffle_nodes, street_grid};
use shyway_betweenness::{Csr, betweenness};
use std::time::Instant;
fn main() {
    let side: usize = std::env::args().nth(1).map_or(60, |s| s.parse().unwrap());
    let reps: usize = std::env::args().nth(2).map_or(3, |s| s.parse().unwrap());
    let shuffle = std::env::args().nth(3).is_some();
    let mut tg = street_grid(&GridParams::sized(side, side), 1);
    if shuffle {
        tg = shuffle_nodes(&tg, 5);
    }
    let g = Csr::from_edges(tg.n, &tg.edges).unwrap();
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global()
        .unwrap();
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        let bc = betweenness(&g);
        std::hint::black_box(&bc);
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "n={} m={} shuffle={shuffle} 1 thread best {:.3} s = {:.1} us/source",
        tg.n,
        tg.edges.len(),
        best,
        best / tg.n as f64 * 1e6
    );
}
