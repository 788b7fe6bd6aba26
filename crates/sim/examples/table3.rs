//! Type-1 / Type-2 end times of the presets next to the study's Table 3.
//!
//! `cargo run -p shyway-sim --release --example table3 [-- MODEL [SEEDS]]`
//! (MODEL `paper` (default) or `pysocialforce`; SEEDS, default 5, placement seeds 1..=SEEDS).

use shyway_sim::{Limits, Model, SweepSpec, sweep};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let model = match args.get(1).map(String::as_str) {
        Some("pysocialforce") => Model::Pysocialforce,
        _ => Model::Paper,
    };
    let seeds: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    let spec = SweepSpec {
        presets: vec![
            "two_opposite".into(),
            "three_agents".into(),
            "five_with_group".into(),
            "gate".into(),
            "street_low".into(),
            "street_heavy".into(),
        ],
        pmd_types: vec!["type1".into(), "type2".into()],
        crowd_sizes: vec![None],
        seeds: (1..=seeds).collect(),
        model,
    };
    let rows = sweep(&spec, &Limits::unlimited(), |d, t| {
        eprint!("\r{d}/{t}");
    })
    .expect("sweep");
    eprintln!();
    let study = |p: &str| match p {
        "gate" => "67 / 88",
        "street_low" => "42 / 51",
        "street_heavy" => "50 / 55",
        _ => "-",
    };
    let fmt = |v: Option<f64>| v.map_or("n/a".to_string(), |x| format!("{x:.1}"));
    println!(
        "model: {model:?}, seeds 1..={seeds} (mean over seeds; n/a = not everyone arrived in 300 s)"
    );
    println!(
        "| preset | agents | end time T1 / T2 (s) | PMD end time T1 / T2 (s) | arrived T1 / T2 | min PMD-ped gap T1 / T2 (m) | study Table 3 T1 / T2 (s) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for p in &spec.presets {
        let get = |t: &str| -> Vec<&shyway_sim::SweepRow> {
            rows.iter()
                .filter(|r| &r.preset == p && r.pmd_type == t)
                .collect()
        };
        let mean = |rs: &[&shyway_sim::SweepRow],
                    f: &dyn Fn(&shyway_sim::SweepRow) -> Option<f64>| {
            let v: Vec<f64> = rs.iter().filter_map(|r| f(r)).collect();
            (v.len() == rs.len() && !v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        };
        let (a, b) = (get("type1"), get("type2"));
        let arrived = |rs: &[&shyway_sim::SweepRow]| {
            let x: usize = rs.iter().map(|r| r.arrived).sum();
            let n: usize = rs.iter().map(|r| r.agents).sum();
            format!("{x}/{n}")
        };
        println!(
            "| {p} | {} | {} / {} | {} / {} | {} / {} | {} / {} | {} |",
            a[0].agents,
            fmt(mean(&a, &|r| r.end_time_s)),
            fmt(mean(&b, &|r| r.end_time_s)),
            fmt(mean(&a, &|r| r.pmd_end_time_s)),
            fmt(mean(&b, &|r| r.pmd_end_time_s)),
            arrived(&a),
            arrived(&b),
            fmt(mean(&a, &|r| r.min_pmd_pedestrian_gap_m)),
            fmt(mean(&b, &|r| r.min_pmd_pedestrian_gap_m)),
            study(p)
        );
    }
}
