//! Times shyway-betweenness against networkit and (optionally) NetworkX on
//! the same synthetic street grids and prints one table.
//!
//! ```text
//! cargo run -p shyway-betweenness --release --example bench_vs_reference -- \
//!     [--sides 30,60,60s] [--graph-json PATH]... [--repeat 3] [--threads N] \
//!     [--networkx] [--networkx-max-nodes 1000]
//! ```
//!
//! `--graph-json PATH` (repeatable) adds a graph from a JSON file
//! `{"n", "edges": [[tail, head, length_m], ...]}`, e.g. a real 5 km box of
//! Milan made by `tests/reference/bc/osm_box_graph.py`. `--sides ''` skips the grids.
//!
//! A side `S` is the `S x S` test street grid (`testgraph::street_grid`, seed
//! 1); `Ss` is the same grid with node ids shuffled, as in imported map data.
//!
//! Needs `python3` with `pip install -r tests/reference/requirements-bc.txt`.
//! Reference times are measured inside Python around the computation only
//! (graph construction excluded); ours cover `betweenness(&csr)` (edges and
//! nodes, including the per-call preprocessing). Best of `--repeat` runs.
//! NetworkX is very slow (~150 s on 3,600 nodes), so `--networkx` runs it
//! only on graphs with at most `--networkx-max-nodes` nodes, edges only.

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use shyway_betweenness::bc::betweenness_classic;
use shyway_betweenness::testgraph::{GridParams, TestGraph, shuffle_nodes, street_grid};
use shyway_betweenness::{Csr, betweenness};

struct Args {
    sides: Vec<(usize, bool)>,
    files: Vec<String>,
    repeat: usize,
    threads: Option<usize>,
    networkx: bool,
    networkx_max_nodes: usize,
}

fn parse_args() -> Args {
    let mut a = Args {
        sides: vec![(30, false), (60, false), (60, true)],
        files: Vec::new(),
        repeat: 3,
        threads: None,
        networkx: false,
        networkx_max_nodes: 1000,
    };
    let mut it = std::env::args().skip(1);
    let usage = "usage: bench_vs_reference [--sides 30,60,60s] [--graph-json PATH]... \
                 [--repeat N] [--threads N] \
                 [--networkx] [--networkx-max-nodes N]";
    while let Some(arg) = it.next() {
        let mut value = || {
            it.next()
                .unwrap_or_else(|| panic!("{arg} needs a value\n{usage}"))
        };
        match arg.as_str() {
            "--sides" => {
                a.sides = value()
                    .split(',')
                    .filter(|s| !s.trim().is_empty())
                    .map(|s| {
                        let s = s.trim();
                        let shuffled = s.ends_with('s');
                        let side = s.trim_end_matches('s').parse();
                        (side.expect("--sides: e.g. 30,60,60s"), shuffled)
                    })
                    .collect();
            }
            "--graph-json" => a.files.push(value()),
            "--repeat" => a.repeat = value().parse().expect("--repeat: integer"),
            "--threads" => a.threads = Some(value().parse().expect("--threads: integer")),
            "--networkx" => a.networkx = true,
            "--networkx-max-nodes" => {
                a.networkx_max_nodes = value().parse().expect("--networkx-max-nodes: integer");
            }
            "-h" | "--help" => {
                println!("{usage}");
                std::process::exit(0);
            }
            other => panic!("unknown argument {other}\n{usage}"),
        }
    }
    a.repeat = a.repeat.max(1);
    a
}

/// CPU time (user + system, all threads) of this process in seconds, from
/// `/proc/self/stat` (Linux; 10 ms resolution at the usual 100 ticks/s).
fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
    Some(ticks as f64 / 100.0)
}

struct Row {
    name: String,
    n: usize,
    m: usize,
    ours: f64,
    classic: f64,
    nk: Option<f64>,
    ours_cpu: Option<f64>,
    nk_cpu: Option<f64>,
    nx: Option<f64>,
    nk_dev: common::Deviation,
    nk_node_dev: common::Deviation,
    nx_dev: Option<common::Deviation>,
}

fn fmt_secs(s: Option<f64>) -> String {
    s.map_or_else(|| "-".to_owned(), |s| format!("{s:.3}"))
}

fn fmt_ratio(r: Option<f64>) -> String {
    r.map_or_else(|| "-".to_owned(), |r| format!("{r:.1}x"))
}

fn fmt_dev(d: Option<common::Deviation>) -> String {
    d.map_or_else(
        || "-".to_owned(),
        |d| format!("{:.1e}/{:.1e}", d.max_abs, d.max_rel),
    )
}

fn main() {
    let args = parse_args();
    if let Some(t) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
            .expect("rayon pool");
    }
    let threads = rayon::current_num_threads();
    let dir = common::temp_dir("bench");
    let mut rows = Vec::new();
    let mut graphs: Vec<(String, TestGraph)> = Vec::new();
    for &(side, shuffled) in &args.sides {
        let mut tg = street_grid(&GridParams::sized(side, side), 1);
        let mut name = format!("grid {side}x{side}");
        if shuffled {
            tg = shuffle_nodes(&tg, 2);
            name.push_str(" shuf");
        }
        graphs.push((name, tg));
    }
    for file in &args.files {
        let (n, edges) = common::read_graph(std::path::Path::new(file));
        let stem = std::path::Path::new(file)
            .file_stem()
            .map_or_else(|| file.clone(), |s| s.to_string_lossy().into_owned());
        let coords = Vec::new();
        graphs.push((stem, TestGraph { n, edges, coords }));
    }
    for (i, (name, tg)) in graphs.into_iter().enumerate() {
        let g = Csr::from_edges(tg.n, &tg.edges).expect("valid graph");
        eprintln!("{name}: {} nodes, {} edges", tg.n, tg.edges.len());

        let ours_bc = betweenness(&g); // warm-up, and the values to compare
        let mut times = Vec::new();
        let cpu0 = process_cpu_seconds();
        for _ in 0..args.repeat {
            let t0 = Instant::now();
            let bc = betweenness(&g);
            times.push(t0.elapsed().as_secs_f64());
            assert_eq!(bc, ours_bc, "results must be deterministic");
        }
        let ours = times.iter().copied().fold(f64::INFINITY, f64::min);
        // Mean CPU seconds per run (the comparison below is also per run).
        let ours_cpu = cpu0
            .zip(process_cpu_seconds())
            .map(|(a, b)| (b - a) / args.repeat as f64);
        // The same without the hierarchy sweeps (a bucket-queue search per
        // fold group), for the sweeps' own speed-up.
        let classic = (0..args.repeat)
            .map(|_| {
                let t0 = Instant::now();
                std::hint::black_box(betweenness_classic(&g));
                t0.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min);

        let path = dir.join(format!("graph{i}.json"));
        common::write_graph(&path, tg.n, &tg.edges, None);
        let repeat = args.repeat.to_string();
        let threads_arg = threads.to_string();
        eprintln!("  networkit ...");
        let nk = common::run_script(
            "networkit_bc.py",
            &path,
            &["--repeat", &repeat, "--threads", &threads_arg],
        );
        let nk_secs = nk["seconds"].as_f64();
        let nk_cpu = nk["all_cpu_seconds"].as_array().map(|v| {
            v.iter().filter_map(serde_json::Value::as_f64).sum::<f64>() / v.len().max(1) as f64
        });
        let nk_dev = common::deviation(&ours_bc.edges, &common::floats(&nk, "edge_bc"));
        let nk_node_dev = common::deviation(&ours_bc.nodes, &common::floats(&nk, "node_bc"));

        let (nx_secs, nx_dev) = if args.networkx && tg.n <= args.networkx_max_nodes {
            eprintln!("  networkx (slow) ...");
            let nx = common::run_script("networkx_bc.py", &path, &["--what", "edges"]);
            let dev = common::deviation(&ours_bc.edges, &common::floats(&nx, "edge_bc"));
            (nx["edge_seconds"].as_f64(), Some(dev))
        } else {
            (None, None)
        };
        rows.push(Row {
            name,
            n: tg.n,
            m: tg.edges.len(),
            ours,
            classic,
            nk: nk_secs,
            ours_cpu,
            nk_cpu,
            nx: nx_secs,
            nk_dev,
            nk_node_dev,
            nx_dev,
        });
    }
    let _ = std::fs::remove_dir_all(&dir);

    println!();
    println!(
        "exact edge (+node) betweenness, {threads} threads; wall = best of {r} runs, \
         cpu = mean process CPU time of {r} runs (all threads); networkx: 1 run, 1 thread; \
         classic = ours without the hierarchy sweeps (a bucket-queue search per fold group)",
        r = args.repeat
    );
    println!(
        "{:<17} {:>6} {:>6} | {:>8} {:>8} {:>8} | {:>8} {:>7} | {:>8} {:>8} {:>7} | {:>8} {:>7} | {:>15} {:>15} {:>15}",
        "graph",
        "nodes",
        "edges",
        "ours s",
        "classic s",
        "cl/ours",
        "nk s",
        "nk/ours",
        "ours cpu",
        "nk cpu",
        "nk/ours",
        "nx s",
        "nx/ours",
        "edge dev nk",
        "node dev nk",
        "edge dev nx"
    );
    for r in rows {
        println!(
            "{:<17} {:>6} {:>6} | {:>8.3} {:>8.3} {:>8} | {:>8} {:>7} | {:>8} {:>8} {:>7} | {:>8} {:>7} | {:>15} {:>15} {:>15}",
            r.name,
            r.n,
            r.m,
            r.ours,
            r.classic,
            fmt_ratio(Some(r.classic / r.ours)),
            fmt_secs(r.nk),
            fmt_ratio(r.nk.map(|t| t / r.ours)),
            fmt_secs(r.ours_cpu),
            fmt_secs(r.nk_cpu),
            fmt_ratio(r.nk_cpu.zip(r.ours_cpu).map(|(a, b)| a / b)),
            fmt_secs(r.nx),
            fmt_ratio(r.nx.map(|t| t / r.ours)),
            fmt_dev(Some(r.nk_dev)),
            fmt_dev(Some(r.nk_node_dev)),
            fmt_dev(r.nx_dev),
        );
        for (what, d) in [
            ("networkit edges", Some(r.nk_dev)),
            ("networkit nodes", Some(r.nk_node_dev)),
            ("networkx edges", r.nx_dev),
        ] {
            if let Some(d) = d
                && d.violations > 0
            {
                println!(
                    "  WARNING: {what}: {} values beyond tolerance",
                    d.violations
                );
            }
        }
    }
    println!("dev = max abs / max rel deviation of our values from the reference's");
}
