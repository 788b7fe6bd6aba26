//! Run a scenario JSON file and print the GeoJSON outcome.
//!
//! `cargo run -p shyway-sim --release --example run_scenario -- SCENARIO.json`
//! (a preset instead of a file: `preset:NAME:PMD_TYPE[:MODEL]`). For a PNG of the trajectories
//! use `shyway simulate --png` (the pictures are drawn by `shyway-render`).

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(src) = args.get(1) else {
        eprintln!("usage: run_scenario SCENARIO.json|preset:NAME:PMD_TYPE[:MODEL]");
        std::process::exit(2);
    };
    let scenario: shyway_sim::Scenario = if let Some(p) = src.strip_prefix("preset:") {
        let mut it = p.splitn(3, ':');
        let name = it.next().unwrap_or_default();
        let pmd = it.next().unwrap_or("type1");
        let model = match it.next() {
            Some("pysocialforce") => shyway_sim::Model::Pysocialforce,
            _ => shyway_sim::Model::Paper,
        };
        let o = shyway_sim::presets::PresetOptions {
            model,
            ..Default::default()
        };
        shyway_sim::presets::build_with(name, pmd, &o).expect("preset")
    } else {
        serde_json::from_slice(&std::fs::read(src).expect("read scenario")).expect("parse scenario")
    };
    let out = shyway_sim::run(&scenario, &shyway_sim::Limits::unlimited()).expect("run");
    println!("{}", out.to_geojson());
}
