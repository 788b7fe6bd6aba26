//! `shyway flows`: network planning on the loaded city. An OD set (file, sample or two
//! point sets) is routed social and shortest; the flows per edge and zone are written as
//! GeoJSON, CSV, a Markdown summary and PNGs, optionally against a what-if scenario, for
//! the whole set or one shard of it (`--shard K/N`, then `shyway flows merge`).

use super::args::{DataArgs, overrides};
use crate::city::{self, City};
use crate::config::Config;
use anyhow::{Context, ensure};
use clap::{Args, Subcommand};
use serde::{Deserialize, Serialize};
use shyway_core::flows::export::{
    FlowSummary, comparison_geojson, edges_csv, pairs_csv, to_geojson,
};
use shyway_core::flows::od::{self, OdPair, RowError};
use shyway_core::flows::{
    FlowComparison, FlowOptions, FlowResult, FlowScenario, Shard, run_scenarios_until,
};
use shyway_core::zones::{ZoneSource, Zones};
use shyway_core::{BcCache, BcCaps, BcMode, Cancel, HazardParams, StreetGraph};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// `shyway flows`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct FlowsArgs {
    /// `merge`: add shard results.
    #[command(subcommand)]
    pub action: Option<FlowsAction>,
    /// The run.
    #[command(flatten)]
    pub run: RunArgs,
}

/// Subcommands of `shyway flows`.
#[derive(Debug, Subcommand)]
pub enum FlowsAction {
    /// Add the `part.json` of every shard of one run and write what a single run writes.
    Merge(MergeArgs),
}

/// `shyway flows merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Data sources (the same map and zones as the shards).
    #[command(flatten)]
    pub data: DataArgs,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Shard results (`part.json` files or the folders holding them).
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// Leave out the PNG pictures.
    #[arg(long)]
    pub no_png: bool,
}

/// `shyway flows` (a run).
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Data sources.
    #[command(flatten)]
    pub data: DataArgs,
    /// OD file: CSV `from_lat,from_lon,to_lat,to_lon[,trips][,id]` or GeoJSON.
    #[arg(long, conflicts_with_all = ["sample", "from_points"])]
    pub od: Option<PathBuf>,
    /// Sample this many node pairs instead (as `shyway evaluate` does).
    #[arg(long)]
    pub sample: Option<usize>,
    /// Smallest straight-line distance of a sampled pair, km.
    #[arg(long, default_value_t = 4.5)]
    pub min_km: f64,
    /// Largest straight-line distance of a sampled pair, km.
    #[arg(long, default_value_t = 6.5)]
    pub max_km: f64,
    /// RNG seed of the sample.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Every point of this set (CSV `lat,lon[,id]` or GeoJSON Points) to every point of
    /// `--to-points`.
    #[arg(long, requires = "to_points")]
    pub from_points: Option<PathBuf>,
    /// Destinations for `--from-points`.
    #[arg(long, requires = "from_points")]
    pub to_points: Option<PathBuf>,
    /// Profile (network).
    #[arg(long, default_value = "type1")]
    pub profile: String,
    /// Table 1 column of the parameters (1, 2 or 3).
    #[arg(long, default_value_t = 2)]
    pub column: usize,
    /// What-if scenario B: these zones instead of the city's.
    #[arg(long, conflicts_with = "compare_column")]
    pub compare_zones: Option<PathBuf>,
    /// What-if scenario B: this Table 1 column.
    #[arg(long)]
    pub compare_column: Option<usize>,
    /// What-if scenario B: this preset (`table1-col1` ...).
    #[arg(long, conflicts_with_all = ["compare_zones", "compare_column"])]
    pub compare_preset: Option<String>,
    /// Only slice K of N (K from 0): `--shard 0/4`.
    #[arg(long)]
    pub shard: Option<String>,
    /// Output folder.
    #[arg(long, default_value = "artifacts/flows")]
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Route in input order instead of box by box (for measuring; same result).
    #[arg(long)]
    pub no_group: bool,
    /// Box centre grid in metres (default: the config's routing.box_snap_m).
    #[arg(long)]
    pub box_snap_m: Option<f64>,
    /// Step a grown box side is rounded up to, metres (0: each pair's own side, as /route).
    #[arg(long, default_value_t = 0.0)]
    pub box_side_step_m: f64,
    /// Farthest an OD point may be from the network, metres (default: the config's).
    #[arg(long)]
    pub snap_max_m: Option<f64>,
    /// Sampled betweenness with this many sources instead of exact.
    #[arg(long)]
    pub bc_sources: Option<usize>,
    /// Estimated betweenness from this percent of the exact computation's source groups
    /// (about that share of its time; see docs/flows.md for the error).
    #[arg(long, conflicts_with = "bc_sources", value_parser = clap::value_parser!(u32).range(1..=100))]
    pub bc_percent: Option<u32>,
    /// Leave out the PNG pictures.
    #[arg(long)]
    pub no_png: bool,
}

/// What a run (or shard) writes as `part.json`: everything `merge` needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Part {
    /// Where the OD set came from.
    source: String,
    /// Input rows left out (the same in every shard).
    row_errors: Vec<RowError>,
    /// Scenario A.
    a: FlowResult,
    /// Scenario B, when comparing, and its label.
    b: Option<(String, FlowResult)>,
}

/// Runs `shyway flows`.
pub fn run(args: FlowsArgs) -> anyhow::Result<()> {
    match args.action {
        Some(FlowsAction::Merge(m)) => merge(m),
        None => run_flows(args.run),
    }
}

fn load(data: &DataArgs) -> anyhow::Result<(Config, City)> {
    let config = Config::resolve(&overrides(data, None, false))?;
    let t0 = Instant::now();
    let city = city::load(&config)?;
    eprintln!(
        "loaded {} in {:.1} s",
        city.map_label,
        t0.elapsed().as_secs_f64()
    );
    Ok((config, city))
}

fn parse_shard(s: &str) -> anyhow::Result<Shard> {
    let (k, n) = s
        .split_once('/')
        .with_context(|| format!("--shard {s:?}: expected K/N, e.g. 0/4"))?;
    let shard = Shard {
        index: k
            .trim()
            .parse()
            .with_context(|| format!("--shard {s:?}: K"))?,
        count: n
            .trim()
            .parse()
            .with_context(|| format!("--shard {s:?}: N"))?,
    };
    ensure!(
        shard.count >= 1 && shard.index < shard.count,
        "--shard {s:?}: need 0 <= K < N"
    );
    Ok(shard)
}

fn open(path: &Path) -> anyhow::Result<std::io::BufReader<std::fs::File>> {
    Ok(std::io::BufReader::new(
        std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?,
    ))
}

/// The OD pairs, the rows left out and a label of the source.
fn od_pairs(
    a: &RunArgs,
    graph: &StreetGraph,
) -> anyhow::Result<(Vec<OdPair>, Vec<RowError>, String)> {
    if let Some(path) = &a.od {
        let set = od::read_od(open(path)?).with_context(|| path.display().to_string())?;
        return Ok((set.pairs, set.errors, path.display().to_string()));
    }
    if let (Some(f), Some(t)) = (&a.from_points, &a.to_points) {
        let (from, mut errors) = od::read_points(open(f)?)?;
        let (to, e2) = od::read_points(open(t)?)?;
        errors.extend(e2);
        let pairs = od::pairs_between(&from, &to)?;
        return Ok((pairs, errors, format!("{} x {}", f.display(), t.display())));
    }
    let n = a
        .sample
        .context("give --od FILE, --sample N or --from-points A --to-points B")?;
    ensure!(
        a.min_km.is_finite() && a.max_km >= a.min_km && a.min_km >= 0.0,
        "--min-km/--max-km: need 0 <= min <= max"
    );
    let pairs = od::sample_od(graph, n, a.min_km * 1000.0, a.max_km * 1000.0, a.seed);
    ensure!(
        !pairs.is_empty(),
        "no node pairs {}-{} km apart in this graph",
        a.min_km,
        a.max_km
    );
    Ok((
        pairs,
        Vec::new(),
        format!(
            "{n} sampled pairs {}-{} km apart (seed {})",
            a.min_km, a.max_km, a.seed
        ),
    ))
}

fn column(c: usize) -> anyhow::Result<HazardParams> {
    HazardParams::table1(c).with_context(|| format!("no Table 1 column {c} (1, 2 or 3)"))
}

fn run_flows(a: RunArgs) -> anyhow::Result<()> {
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    let params = column(a.column)?;
    let b_params = match (&a.compare_column, &a.compare_preset) {
        (Some(c), _) => Some(column(*c)?),
        (_, Some(p)) => Some(
            HazardParams::preset(p)
                .with_context(|| format!("no preset {p:?} (table1-col1, -col2, -col3)"))?,
        ),
        _ => None,
    };
    let b_zones = match &a.compare_zones {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            Some(
                Zones::from_geojson(&text, ZoneSource::File(path.display().to_string()))
                    .with_context(|| path.display().to_string())?,
            )
        }
        None => None,
    };
    let threads = a
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    ensure!((1..=512).contains(&threads), "--threads must be in 1..=512");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting the worker threads")?;
    let (config, city) = load(&a.data)?;
    let graph = city
        .graphs
        .get(&a.profile)
        .with_context(|| format!("no profile {:?}", a.profile))?
        .clone();
    let (pairs, row_errors, source) = od_pairs(&a, &graph)?;
    eprintln!(
        "{} pairs from {source}, {} rows left out",
        pairs.len(),
        row_errors.len()
    );
    let opts = FlowOptions {
        box_m: config.routing.box_m,
        box_snap_m: a.box_snap_m.unwrap_or(config.routing.box_snap_m),
        box_side_step_m: a.box_side_step_m,
        snap_max_m: a.snap_max_m.unwrap_or(config.snap_max_m),
        bc: match (a.bc_sources, a.bc_percent) {
            (Some(k), _) => BcMode::Sampled {
                sources: k,
                seed: a.seed,
            },
            (None, Some(percent)) => BcMode::from_percent(percent, a.seed),
            (None, None) => BcMode::Exact,
        },
        group_by_box: !a.no_group,
        shard,
        growth: config.routing.growth(),
    };
    ensure!(
        opts.box_snap_m.is_finite() && (0.0..=1000.0).contains(&opts.box_snap_m),
        "--box-snap-m must be in [0, 1000]"
    );
    // A few boxes per thread: a thread's box stays while its pairs run.
    let cache = BcCache::bounded(
        threads * 3 + 2,
        (config.routing.bc_cache_mb.max(64.0) * 1024.0 * 1024.0) as usize,
        BcCaps::NONE,
    );
    let cache = match city.zone_fields.get(&a.profile) {
        Some(f) => cache.with_zone_field(&a.profile, Arc::clone(f)),
        None => cache,
    };
    let t0 = Instant::now();
    let b_label = match (&a.compare_zones, &a.compare_column, &a.compare_preset) {
        (Some(z), _, _) => Some(format!("zones {}", z.display())),
        (_, Some(c), _) => Some(format!("table1-col{c}")),
        (_, _, Some(pr)) => Some(pr.clone()),
        _ => None,
    };
    let b_params = b_label
        .as_ref()
        .map(|_| b_params.clone().unwrap_or_else(|| params.clone()));
    let mut scenarios = vec![FlowScenario {
        zones: &city.zones,
        params: &params,
    }];
    if let Some(p) = &b_params {
        scenarios.push(FlowScenario {
            zones: b_zones.as_ref().unwrap_or(&city.zones),
            params: p,
        });
    }
    // Both scenarios in one pass: a box's betweenness serves A and B.
    let label = if scenarios.len() > 1 {
        "scenarios A and B"
    } else {
        "scenario A"
    };
    let bar = progress_bar(label);
    let last = std::sync::atomic::AtomicUsize::new(0);
    let results = pool.install(|| {
        run_scenarios_until(
            &graph,
            &cache,
            &scenarios,
            &pairs,
            &opts,
            &Cancel::never(),
            &|done, total| {
                bar.set_length(total as u64);
                bar.inc(1);
                // The bar only draws on a terminal; logs get a line every 5 %.
                let step = (total / 20).max(1);
                if bar.is_hidden() && (done % step == 0 || done == total) {
                    let seen = last.fetch_max(done, std::sync::atomic::Ordering::Relaxed);
                    if seen < done {
                        let el = t0.elapsed().as_secs_f64();
                        eprintln!(
                            "{label}: {done}/{total} routes, {el:.0} s elapsed, eta {:.0} s",
                            el / done as f64 * (total - done) as f64
                        );
                    }
                }
            },
        )
    });
    bar.finish_and_clear();
    let mut results = results?.into_iter();
    let result_a = results.next().context("scenario A's result")?;
    eprintln!(
        "scenario A: {} pairs ({} routed) in {:.1} s; {} boxes, {} pairs share one",
        result_a.totals.pairs,
        result_a.totals.routed,
        t0.elapsed().as_secs_f64(),
        result_a.sharing.boxes,
        result_a.sharing.pairs_sharing
    );
    let b = match (b_label, results.next()) {
        (Some(l), Some(r)) => {
            eprintln!(
                "scenario B ({l}): {} pairs ({} routed)",
                r.totals.pairs, r.totals.routed
            );
            Some((l, r))
        }
        _ => None,
    };
    let elapsed = t0.elapsed().as_secs_f64();
    let part = Part {
        source,
        row_errors,
        a: result_a,
        b,
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    write_outputs(&a.out, &part, &graph, &city, b_zones.as_ref(), a.no_png)?;
    let (hits, misses) = cache.stats();
    let timing = serde_json::json!({
        "elapsed_s": elapsed,
        "threads": threads,
        "grouped": !a.no_group,
        "bc_cache_hits": hits,
        "bc_computed": misses,
        "peak_rss_mb": super::import::peak_rss_mb(),
    });
    std::fs::write(
        a.out.join("timing.json"),
        serde_json::to_string_pretty(&timing)?,
    )?;
    eprintln!(
        "routing took {elapsed:.1} s ({misses} betweenness computations, {hits} cache hits); wrote {}",
        a.out.display()
    );
    Ok(())
}

fn progress_bar(label: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{label} {{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} pairs, eta {{eta}}"
        ))
        .expect("valid template"),
    );
    bar
}

fn merge(m: MergeArgs) -> anyhow::Result<()> {
    let mut parts = Vec::new();
    for p in &m.parts {
        let path = if p.is_dir() {
            p.join("part.json")
        } else {
            p.clone()
        };
        let part: Part = serde_json::from_reader(open(&path)?)
            .with_context(|| format!("{}: not a shyway flows part.json", path.display()))?;
        parts.push(part);
    }
    let first = parts[0].clone();
    for p in &parts[1..] {
        ensure!(
            p.source == first.source && p.row_errors == first.row_errors,
            "the parts come from different OD inputs"
        );
        ensure!(
            p.b.as_ref().map(|b| &b.0) == first.b.as_ref().map(|b| &b.0),
            "the parts compare different scenarios"
        );
    }
    let b_label = first.b.as_ref().map(|b| b.0.clone());
    let mut a_parts = Vec::new();
    let mut b_parts = Vec::new();
    for p in parts {
        a_parts.push(p.a);
        if let Some((_, b)) = p.b {
            b_parts.push(b);
        }
    }
    let a = FlowResult::merge(a_parts)?;
    if !a.shards.is_empty() {
        eprintln!(
            "note: shards {:?} only; the merge is partial",
            a.shards
                .iter()
                .map(|s| format!("{}/{}", s.index, s.count))
                .collect::<Vec<_>>()
        );
    }
    let b = match b_label {
        Some(l) => Some((l, FlowResult::merge(b_parts)?)),
        None => None,
    };
    let (_, city) = load(&m.data)?;
    let graph = city
        .graphs
        .get(&a.meta.profile)
        .with_context(|| format!("no profile {:?} in this city", a.meta.profile))?
        .clone();
    ensure!(
        a.meta.graph == [graph.node_count() as u64, graph.edge_count() as u64],
        "the parts were computed on another map"
    );
    ensure!(
        a.meta.zones_fingerprint == city.zones.fingerprint(),
        "the parts were computed with other zones (give the same --zones)"
    );
    // A what-if zone set is identified by its fingerprint only; its geometry is not in the
    // parts, so the B zones of the comparison are drawn only when they are the city's.
    let part = Part {
        source: first.source,
        row_errors: first.row_errors,
        a,
        b,
    };
    std::fs::create_dir_all(&m.out).with_context(|| format!("creating {}", m.out.display()))?;
    write_outputs(&m.out, &part, &graph, &city, None, m.no_png)?;
    eprintln!("merged {} parts into {}", m.parts.len(), m.out.display());
    Ok(())
}

/// Writes part.json, flows.geojson, edges.csv, pairs.csv, rows.csv, summary.md and the
/// PNGs (and the comparison's files). Everything here is a function of `part`, so a merge
/// writes the same bytes as a single run.
fn write_outputs(
    out: &Path,
    part: &Part,
    graph: &StreetGraph,
    city: &City,
    b_zones: Option<&Zones>,
    no_png: bool,
) -> anyhow::Result<()> {
    let w = |name: &str, bytes: &[u8]| -> anyhow::Result<()> {
        std::fs::write(out.join(name), bytes).with_context(|| format!("writing {name}"))
    };
    w("part.json", serde_json::to_string(part)?.as_bytes())?;
    let a = &part.a;
    let zones = &city.zones;
    w(
        "flows.geojson",
        serde_json::to_string(&to_geojson(a, graph, zones))?.as_bytes(),
    )?;
    w("edges.csv", edges_csv(a, graph).as_bytes())?;
    w("pairs.csv", pairs_csv(a).as_bytes())?;
    let mut rows = String::from("row,reason\n");
    for e in &part.row_errors {
        let _ = writeln!(rows, "{},\"{}\"", e.row, e.reason.replace('"', "\"\""));
    }
    w("rows.csv", rows.as_bytes())?;
    let comparison = part.b.as_ref().map(|(l, b)| (l, FlowComparison::new(a, b)));
    if let Some((_, c)) = &comparison {
        let bz = b_zones.unwrap_or(zones);
        w(
            "compare.geojson",
            serde_json::to_string(&comparison_geojson(c, graph, bz))?.as_bytes(),
        )?;
    }
    w(
        "summary.md",
        summary_md(
            part,
            comparison.as_ref().map(|(l, c)| (l.as_str(), c)),
            &city.name,
        )
        .as_bytes(),
    )?;
    if !no_png {
        pictures(out, part, graph, comparison.as_ref().map(|(_, c)| c))?;
    }
    Ok(())
}

fn summary_md(part: &Part, cmp: Option<(&str, &FlowComparison)>, city: &str) -> String {
    let a = &part.a;
    let s = FlowSummary::of(a);
    let p = &a.meta.params;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Flows on {city} ({} network): {}\n",
        a.meta.profile, part.source
    );
    if !a.shards.is_empty() {
        let _ = writeln!(
            md,
            "Shards {} only.\n",
            a.shards
                .iter()
                .map(|s| format!("{}/{}", s.index, s.count))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let _ = writeln!(
        md,
        "Parameters: HAZ {:?}, PA {}, BC max {}; box {:.0} m on a {:.0} m grid; betweenness {}.\n",
        p.haz,
        p.pa,
        p.bc_max,
        a.meta.options.box_m,
        a.meta.options.box_snap_m,
        match a.meta.options.bc {
            BcMode::Exact => "exact".to_string(),
            BcMode::Sampled { sources, seed } =>
                format!("sampled from {sources} sources (seed {seed})"),
            BcMode::Estimated { percent, seed } => {
                format!("estimated from {percent} % of the source groups (seed {seed})")
            }
        }
    );
    let _ = writeln!(
        md,
        "- OD rows: {} pairs read, {} rows left out (see rows.csv)",
        a.meta.total_pairs,
        part.row_errors.len()
    );
    let failed: Vec<String> = s.failed.iter().map(|(k, v)| format!("{v} {k}")).collect();
    let _ = writeln!(
        md,
        "- Pairs: {} tried, {} routed ({:.1} trips of {:.1}); without a route: {}",
        s.pairs,
        s.routed,
        s.routed_trips,
        s.trips,
        if failed.is_empty() {
            "none".into()
        } else {
            failed.join(", ")
        }
    );
    let _ = writeln!(
        md,
        "- Boxes: {} distinct for {} pairs; {} pairs ({:.0} %) share their box with another pair",
        s.boxes[0],
        s.boxes[1],
        s.boxes[2],
        100.0 * s.boxes[2] as f64 / s.boxes[1].max(1) as f64
    );
    let _ = writeln!(md, "- Directed edges carrying flow: {}\n", s.edges_used);
    let _ = writeln!(
        md,
        "| trip-weighted | social | shortest | social - shortest |\n|---|---|---|---|"
    );
    let rows: [(&str, f64, f64); 7] = [
        ("PMD-km", s.social.length_km, s.shortest.length_km),
        (
            "km in band 0 (closest to shared spaces)",
            s.social.band_km[0],
            s.shortest.band_km[0],
        ),
        ("km in band 1", s.social.band_km[1], s.shortest.band_km[1]),
        ("km in band 2", s.social.band_km[2], s.shortest.band_km[2]),
        (
            "km on main roads",
            s.social.main_road_km,
            s.shortest.main_road_km,
        ),
        ("km with a PMD lane", s.social.lane_km, s.shortest.lane_km),
        (
            "intersections passed",
            s.social.intersections,
            s.shortest.intersections,
        ),
    ];
    for (name, x, y) in rows {
        let _ = writeln!(md, "| {name} | {x:.1} | {y:.1} | {:+.1} |", x - y);
    }
    let _ = writeln!(
        md,
        "\nIncrement of the total length: {:.2} %; {:.0} % of routed trips take a longer social route.\n",
        s.increment_of_totals_pct,
        s.changed_share * 100.0
    );
    let mut zones: Vec<(u32, [[i64; 3]; 2])> =
        a.totals.zones.iter().map(|(z, c)| (*z, *c)).collect();
    zones.sort_by_key(|(z, c)| (std::cmp::Reverse(c[1][0]), *z));
    if !zones.is_empty() {
        let _ = writeln!(
            md,
            "Zones passed most closely by the shortest routes (trips whose route comes closest within band 0 / 1 / 2):\n\n| zone | social | shortest |\n|---|---|---|"
        );
        for (z, c) in zones.iter().take(10) {
            let t = |v: [i64; 3]| v.map(|x| format!("{:.1}", x as f64 / 1e6)).join(" / ");
            let _ = writeln!(md, "| {z} | {} | {} |", t(c[0]), t(c[1]));
        }
        md.push('\n');
    }
    if let Some((label, c)) = cmp {
        let _ = writeln!(
            md,
            "### What-if: scenario B = {label}\n\n| social routes, trip-weighted | A | B | B - A |\n|---|---|---|---|"
        );
        let rows: [(&str, f64, f64); 6] = [
            ("PMD-km", c.a.length_km, c.b.length_km),
            ("km in band 0", c.a.band_km[0], c.b.band_km[0]),
            ("km in band 1", c.a.band_km[1], c.b.band_km[1]),
            ("km in band 2", c.a.band_km[2], c.b.band_km[2]),
            ("km on main roads", c.a.main_road_km, c.b.main_road_km),
            ("intersections passed", c.a.intersections, c.b.intersections),
        ];
        for (name, x, y) in rows {
            let _ = writeln!(md, "| {name} | {x:.1} | {y:.1} | {:+.1} |", y - x);
        }
        let changed = c.edges.values().filter(|f| f[0] != f[1]).count();
        let _ = writeln!(
            md,
            "\nPairs routed: A {}, B {}; {changed} directed edges change flow (compare.geojson).\n",
            c.routed[0], c.routed[1]
        );
    }
    md
}

fn pictures(
    out: &Path,
    part: &Part,
    graph: &StreetGraph,
    cmp: Option<&FlowComparison>,
) -> anyhow::Result<()> {
    use shyway_render::figure::{shortest_color, social_color};
    use shyway_render::flows::{FlowLine, FlowStyle, flow_map};
    let a = &part.a;
    let s = FlowSummary::of(a);
    let base = shyway_render::BaseLayer::from_graph(graph);
    let geom = |e: u32| graph.edge(shyway_core::EdgeIx(e)).geometry.as_slice();
    let lines = |f: &dyn Fn(&[i64; 2]) -> f64| -> Vec<FlowLine<'_>> {
        a.totals
            .edges
            .iter()
            .map(|(e, v)| FlowLine {
                coords: geom(*e),
                value: f(v),
            })
            .collect()
    };
    let style = |pos: &str, neg: &str| FlowStyle {
        positive: social_color(),
        negative: shortest_color(),
        positive_label: pos.into(),
        negative_label: neg.into(),
        max_width: 12.0,
    };
    let opts = |title: String| shyway_render::FigureOptions {
        title: Some(title),
        ..shyway_render::FigureOptions::default()
    };
    let notes = vec![
        format!("{} pairs routed, {:.1} trips", s.routed, s.routed_trips),
        format!(
            "PMD-km social {:.1} / shortest {:.1} (+{:.2} %)",
            s.social.length_km, s.shortest.length_km, s.increment_of_totals_pct
        ),
    ];
    let social = lines(&|v| v[0] as f64 / 1e6);
    let all: Vec<&[shyway_core::LonLat]> = social.iter().map(|l| l.coords).collect();
    let area = shyway_render::figure::area_of(&all, 0.03);
    std::fs::write(
        out.join("flow_social.png"),
        flow_map(
            &base,
            &social,
            &style("social flow", ""),
            &notes,
            area,
            opts("Social route flows".into()),
        ),
    )?;
    let mut shortest_style = style("shortest flow", "");
    shortest_style.positive = shortest_color();
    std::fs::write(
        out.join("flow_shortest.png"),
        flow_map(
            &base,
            &lines(&|v| v[1] as f64 / 1e6),
            &shortest_style,
            &notes,
            area,
            opts("Shortest route flows".into()),
        ),
    )?;
    std::fs::write(
        out.join("flow_delta.png"),
        flow_map(
            &base,
            &lines(&|v| (v[0] - v[1]) as f64 / 1e6),
            &style(
                "more trips on the social routes",
                "fewer trips on the social routes",
            ),
            &notes,
            area,
            opts("Social minus shortest route flows".into()),
        ),
    )?;
    let incs: Vec<f64> = a
        .pairs
        .iter()
        .filter(|p| p.status == "ok")
        .map(|p| p.increment_pct)
        .collect();
    std::fs::write(
        out.join("increments.png"),
        shyway_render::chart::histograms_png(
            &["social route vs shortest, per routed pair"],
            &[incs],
            "route length increment over the shortest route (%)",
        ),
    )?;
    if let Some(c) = cmp {
        let diff: Vec<FlowLine> = c
            .edges
            .iter()
            .map(|(e, f)| FlowLine {
                coords: geom(*e),
                value: f[1] - f[0],
            })
            .collect();
        std::fs::write(
            out.join("compare_delta.png"),
            flow_map(
                &base,
                &diff,
                &style("more trips under B", "fewer trips under B"),
                &[format!(
                    "social PMD-km A {:.1} -> B {:.1}; band 0 km {:+.1}",
                    c.a.length_km, c.b.length_km, c.diff.band_km[0]
                )],
                area,
                opts("What-if: social flow B minus A".into()),
            ),
        )?;
    }
    Ok(())
}
