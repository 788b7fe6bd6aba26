//! `shyway evaluate`: the study's Table 1 experiment on the loaded city, with progress,
//! a Markdown table, a CSV of every pair and pictures.

use super::args::{DataArgs, overrides};
use crate::city;
use crate::config::Config;
use anyhow::Context;
use clap::Args;
use shyway_core::evaluate::{
    Column, Experiment, PairResult, evaluate_pair, sample_pairs, summarize,
};
use shyway_core::{BcCache, BcMode, BoxGrowth, HazardParams, LonLat, Penalty, StreetGraph};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// `shyway evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// Data sources.
    #[command(flatten)]
    pub data: DataArgs,
    /// Origin-destination pairs to sample.
    #[arg(long, default_value_t = 1000)]
    pub pairs: usize,
    /// Smallest straight-line distance of a pair, km.
    #[arg(long, default_value_t = 4.5)]
    pub min_km: f64,
    /// Largest straight-line distance of a pair, km.
    #[arg(long, default_value_t = 6.5)]
    pub max_km: f64,
    /// RNG seed for the pairs.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Profile (network) to route on.
    #[arg(long, default_value = "type1")]
    pub profile: String,
    /// Sampled betweenness with this many sources instead of exact.
    #[arg(long)]
    pub bc_sources: Option<usize>,
    /// Factor of the length-proportional variant shown beside the study's form.
    #[arg(long, default_value_t = 10.0)]
    pub per_metre_factor: f64,
    /// Growth factor of a box without a route (default: `routing.box_growth`); 1 keeps
    /// the study's fixed box, so such a pair counts as without a route.
    #[arg(long)]
    pub box_growth: Option<f64>,
    /// Output folder for table.md, pairs.csv, increments.png, example.png.
    #[arg(long, default_value = "artifacts/evaluate")]
    pub out: PathBuf,
}

/// The study's Table 1, for the report.
const STUDY: [(&str, f64, f64, f64); 3] = [
    ("table1-col1", 7161.2, 8445.3, 17.9),
    ("table1-col2", 7161.2, 7814.9, 9.12),
    ("table1-col3", 7161.2, 8029.1, 12.1),
];

/// Runs the experiment.
pub fn run(args: EvaluateArgs) -> anyhow::Result<()> {
    let config = Config::resolve(&overrides(&args.data, None, false))?;
    let t0 = Instant::now();
    let city = city::load(&config)?;
    let graph = city
        .graphs
        .get(&args.profile)
        .with_context(|| format!("no profile {:?}", args.profile))?;
    eprintln!(
        "loaded {} in {:.1} s",
        city.map_label,
        t0.elapsed().as_secs_f64()
    );
    let mut columns: Vec<Column> = (1..=3)
        .map(|c| Column {
            name: format!("table1-col{c}"),
            params: HazardParams::table1(c).expect("three columns"),
        })
        .collect();
    let per_metre = HazardParams {
        penalty: Penalty::PerMetre {
            factor: args.per_metre_factor,
        },
        ..HazardParams::study()
    };
    columns.push(Column {
        name: format!("col2-per-metre-x{}", args.per_metre_factor),
        params: per_metre,
    });
    // The service's default costing beside the study's columns.
    columns.push(Column {
        name: "exposure".into(),
        params: HazardParams::exposure(),
    });
    let bc = match args.bc_sources {
        Some(k) => BcMode::Sampled {
            sources: k,
            seed: args.seed,
        },
        None => BcMode::Exact,
    };
    let mut growth = config.routing.growth();
    if let Some(f) = args.box_growth {
        anyhow::ensure!(
            f.is_finite() && (1.0..=4.0).contains(&f),
            "--box-growth {f}: must be a number in [1, 4]"
        );
        growth.factor = f;
    }
    let ex = Experiment {
        graph,
        zones: &city.zones,
        columns,
        box_m: config.routing.box_m,
        bc,
        growth,
    };
    let pairs = sample_pairs(
        graph,
        args.pairs,
        args.min_km * 1000.0,
        args.max_km * 1000.0,
        args.seed,
    );
    anyhow::ensure!(
        !pairs.is_empty(),
        "no node pairs {}-{} km apart in this graph",
        args.min_km,
        args.max_km
    );
    let bar = indicatif::ProgressBar::new(pairs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} pairs, eta {eta} {msg}",
        )
        .expect("valid template"),
    );
    // Every column of a pair shares the pair's box.
    let cache = BcCache::new(2);
    let t1 = Instant::now();
    let mut results: Vec<PairResult> = Vec::with_capacity(pairs.len());
    let mut failed = 0usize;
    for (i, pair) in pairs.iter().enumerate() {
        match evaluate_pair(&ex, &cache, *pair, i) {
            Ok(r) => results.push(r),
            Err(e) => {
                failed += 1;
                if failed <= 3 {
                    bar.suspend(|| eprintln!("pair {i}: {e}"));
                }
            }
        }
        bar.inc(1);
        if i % 10 == 0 {
            bar.set_message(format!("({failed} without route)"));
        }
        // The bar only draws on a terminal; logs get a line every 5 %.
        let step = (pairs.len() / 20).max(1);
        if bar.is_hidden() && ((i + 1) % step == 0 || i + 1 == pairs.len()) {
            let el = t1.elapsed().as_secs_f64();
            eprintln!(
                "progress: {}/{} pairs, {failed} without route, {el:.0} s elapsed, eta {:.0} s",
                i + 1,
                pairs.len(),
                el / (i + 1) as f64 * (pairs.len() - i - 1) as f64
            );
        }
    }
    bar.finish();
    let elapsed = t1.elapsed().as_secs_f64();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let summary = summarize(&ex.columns, &results);
    let md = table(
        &args, &summary, &results, failed, elapsed, graph, &city.name, growth,
    );
    print!("{md}");
    std::fs::write(args.out.join("table.md"), &md)?;
    std::fs::write(args.out.join("pairs.csv"), csv(&ex.columns, &results))?;
    let incs: Vec<Vec<f64>> = (0..ex.columns.len())
        .map(|c| results.iter().map(|r| r.columns[c].increment_pct).collect())
        .collect();
    let names: Vec<&str> = ex.columns.iter().map(|c| c.name.as_str()).collect();
    std::fs::write(
        args.out.join("increments.png"),
        shyway_render::chart::histograms_png(
            &names,
            &incs,
            "route length increment over the shortest route (%)",
        ),
    )?;
    if let Some(example) = example_png(&ex, &results) {
        std::fs::write(args.out.join("example.png"), example)?;
    }
    eprintln!(
        "wrote {}/{{table.md, pairs.csv, increments.png, example.png}}",
        args.out.display()
    );
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn table(
    args: &EvaluateArgs,
    rows: &[shyway_core::evaluate::SummaryRow],
    results: &[PairResult],
    failed: usize,
    elapsed: f64,
    graph: &StreetGraph,
    city: &str,
    growth: BoxGrowth,
) -> String {
    let mut s = String::new();
    let n = results.len().max(1) as f64;
    let _ = writeln!(
        s,
        "## Table 1 on {city} ({} network), {} pairs {}-{} km apart (seed {}), {} without a route\n",
        args.profile,
        results.len(),
        args.min_km,
        args.max_km,
        args.seed,
        failed
    );
    let _ = writeln!(
        s,
        "| column | HAZ 0-100 | HAZ 100-200 | HAZ 200-300 | PA | BC max | penalty | avg shortest (m) | avg new (m) | % increment | mean / median per-pair % | pairs changed | study: avg shortest / new / % (Delhi) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        let p = HazardParams::preset(&r.name).unwrap_or_else(|| HazardParams {
            penalty: Penalty::PerMetre {
                factor: args.per_metre_factor,
            },
            ..HazardParams::study()
        });
        let study = STUDY
            .iter()
            .find(|(name, ..)| *name == r.name)
            .map(|(_, a, b, c)| format!("{a} / {b} / {c}"))
            .unwrap_or_else(|| "–".into());
        let penalty = match p.penalty {
            Penalty::PerEdge => "per edge (eq. 2)".to_string(),
            Penalty::PerMetre { factor } => format!("per metre x{factor}"),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.1} | {:.2} | {:.2} / {:.2} | {:.0} % | {} |",
            r.name,
            p.haz[0],
            p.haz[1],
            p.haz[2],
            p.pa,
            p.bc_max,
            penalty,
            r.mean_shortest_m,
            r.mean_new_m,
            r.increment_of_means_pct,
            r.mean_increment_pct,
            r.median_increment_pct,
            r.changed_share * 100.0,
            study
        );
    }
    let mean_nodes = results.iter().map(|r| r.subnet[0] as f64).sum::<f64>() / n;
    let mean_edges = results.iter().map(|r| r.subnet[1] as f64).sum::<f64>() / n;
    let mean_bc = results.iter().map(|r| r.bc_ms).sum::<f64>() / n;
    let _ = writeln!(
        s,
        "\nExposure of the social routes (mean metres in the inner 0-100 m band / on main roads): {}",
        rows.iter()
            .map(|r| format!(
                "{} {:.0} / {:.0}",
                r.name, r.mean_inner_band_m, r.mean_main_road_m
            ))
            .collect::<Vec<_>>()
            .join("; ")
    );
    let short_inner = results
        .iter()
        .map(|r| r.shortest_exposure.band_m[0])
        .sum::<f64>()
        / n;
    let short_main = results
        .iter()
        .map(|r| r.shortest_exposure.main_road_m)
        .sum::<f64>()
        / n;
    let _ = writeln!(
        s,
        "Shortest routes: {short_inner:.0} m inner band, {short_main:.0} m main roads."
    );
    let _ = writeln!(
        s,
        "Sub-networks: mean {mean_nodes:.0} nodes, {mean_edges:.0} edges; betweenness {mean_bc:.0} ms per box on average; {} graph nodes in all.",
        graph.node_count()
    );
    let grown = results.iter().filter(|r| r.box_growth.grew()).count();
    let whole = results.iter().filter(|r| r.box_growth.whole_graph).count();
    let _ = writeln!(
        s,
        "Box growth {}: {grown} of {} routed pairs needed a larger box than the first one tried ({} in a grown box, {whole} on the whole network with the largest box's betweenness); {failed} without a route.",
        if growth.enabled() {
            format!("x{} up to {:.0} m", growth.factor, growth.max_side_m)
        } else {
            "off (routing.box_growth = 1)".to_string()
        },
        results.len(),
        grown - whole,
    );
    let _ = writeln!(
        s,
        "Whole run: {elapsed:.1} s ({:.2} s per pair, all columns).",
        elapsed / n
    );
    s
}

fn csv(columns: &[Column], results: &[PairResult]) -> String {
    let mut s = String::from(
        "pair,from_node,to_node,euclid_m,shortest_m,subnet_nodes,subnet_edges,bc_ms,box_tried_m,box_used_m,box_steps,whole_graph",
    );
    for c in columns {
        let _ = write!(
            s,
            ",{0}_length_m,{0}_increment_pct,{0}_inner_band_m,{0}_main_road_m",
            c.name
        );
    }
    s.push('\n');
    for r in results {
        let _ = write!(
            s,
            "{},{},{},{:.1},{:.1},{},{},{:.1},{:.0},{:.0},{},{}",
            r.index,
            r.nodes[0],
            r.nodes[1],
            r.euclid_m,
            r.shortest_m,
            r.subnet[0],
            r.subnet[1],
            r.bc_ms,
            r.box_growth.tried_m,
            r.box_growth.used_m,
            r.box_growth.steps,
            r.box_growth.whole_graph
        );
        for c in &r.columns {
            let _ = write!(
                s,
                ",{:.1},{:.3},{:.1},{:.1}",
                c.length_m, c.increment_pct, c.exposure.band_m[0], c.exposure.main_road_m
            );
        }
        s.push('\n');
    }
    s
}

/// Draws the pair whose column-2 increment is the median of the changed ones, as Fig. 3.
fn example_png(ex: &Experiment, results: &[PairResult]) -> Option<Vec<u8>> {
    let mut changed: Vec<&PairResult> = results
        .iter()
        .filter(|r| r.columns[1].increment_pct > 1e-9)
        .collect();
    changed.sort_by(|a, b| {
        a.columns[1]
            .increment_pct
            .total_cmp(&b.columns[1].increment_pct)
    });
    let pick = changed.get(changed.len() / 2)?;
    let g = ex.graph;
    let a = g.node_by_osm(shyway_core::OsmNodeId(pick.nodes[0]))?;
    let b = g.node_by_osm(shyway_core::OsmNodeId(pick.nodes[1]))?;
    let q = shyway_core::RouteQuery {
        from: g.node(a).pos,
        to: g.node(b).pos,
        params: ex.columns[1].params.clone(),
        box_m: ex.box_m,
        box_snap_m: 0.0,
        box_side_step_m: 0.0,
        snap_max_m: 1.0,
        zones: ex.zones,
        usage: None,
        bc: ex.bc,
        growth: ex.growth,
    };
    let o = shyway_core::route(g, &BcCache::new(0), &q).ok()?;
    let line = |edges: &[shyway_core::EdgeIx]| -> Vec<LonLat> {
        edges
            .iter()
            .flat_map(|e| g.edge(*e).geometry.iter().copied())
            .collect()
    };
    let (social, shortest) = (line(&o.social.edges), line(&o.shortest.edges));
    let base = shyway_render::BaseLayer::from_graph(g);
    let hazard = shyway_render::HazardLayer::from_zones(ex.zones);
    let routes = shyway_render::figure::RouteComparison {
        social: &social,
        shortest: &shortest,
        social_label: format!(
            "social route {:.0} m (+{:.1} %)",
            o.social.length_m, o.increment_pct
        ),
        shortest_label: format!("shortest route {:.0} m", o.shortest.length_m),
        notes: vec![
            format!(
                "inner band {:.0} -> {:.0} m, main roads {:.0} -> {:.0} m",
                o.shortest_exposure.band_m[0],
                o.social_exposure.band_m[0],
                o.shortest_exposure.main_road_m,
                o.social_exposure.main_road_m
            ),
            format!("pair {} of the evaluation, Table 1 column 2", pick.index),
        ],
    };
    Some(shyway_render::figure::route_comparison(
        &base,
        Some(&hazard),
        &routes,
        shyway_render::FigureOptions::default(),
    ))
}
