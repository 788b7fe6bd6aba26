//! Writes the sub-network of one square box, exactly as `/route` sees it, as
//! graph JSON for the betweenness benchmarks (`bc_time`, `bench_vs_reference
//! --graph-json`): `{"n": N, "edges": [[tail, head, length_m], ...]}`, local
//! node and edge ids, full-precision lengths in metres.
//!
//! ```text
//! cargo run -p shyway-core --release --example box_graph -- PBF PROFILE LAT,LON SIDE_M OUT.json
//! ```
//! e.g. `config/milan.osm.pbf type1 45.4642,9.19 5000 /tmp/type1_duomo.json`.

use shyway_core::subnet::{SquareBox, SubNetwork};
use shyway_core::{BuildOptions, LonLat, Profile, build_graph, read_pbf};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [pbf, profile, center, side, out] = args.as_slice() else {
        return Err("usage: box_graph PBF PROFILE LAT,LON SIDE_M OUT.json".into());
    };
    let profile = match profile.as_str() {
        "type1" => Profile::type1(),
        "type2" => Profile::type2(),
        other => return Err(format!("unknown profile {other}").into()),
    };
    let (lat, lon) = center.split_once(',').ok_or("LAT,LON")?;
    let center = LonLat::new(lon.trim().parse()?, lat.trim().parse()?);
    let data = read_pbf(std::io::BufReader::new(std::fs::File::open(pbf)?))?;
    let graph = build_graph(&data, &profile, &BuildOptions::default())?;
    let sub = SubNetwork::extract(&graph, &SquareBox::new(center, side.parse()?).bbox);
    let edges: Vec<(u32, u32, f64)> = (0..sub.csr.edge_count() as u32)
        .map(|e| sub.csr.edge(e))
        .collect();
    let json = serde_json::json!({ "n": sub.csr.node_count(), "edges": edges });
    std::fs::write(out, serde_json::to_string(&json)?)?;
    eprintln!(
        "{}: {} nodes, {} edges",
        out,
        sub.csr.node_count(),
        edges.len()
    );
    Ok(())
}
