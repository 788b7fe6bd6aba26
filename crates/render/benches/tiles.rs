//! Tile rendering on the real Milan graph: a dense centre tile per zoom, drawn, and drawn and
//! encoded; plus the hazard overlay. `cargo bench -p shyway-render --bench tiles`.

use criterion::{Criterion, criterion_group, criterion_main};
use shyway_core::{BuildOptions, LonLat, Profile, ZoneSource, Zones};
use shyway_render::{
    BaseLayer, HazardLayer, TileId, encode_png, render_base_png, render_base_tile,
    render_hazard_png,
};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config");
    let pbf = std::fs::read(format!("{dir}/milan.osm.pbf")).unwrap();
    let data = shyway_core::read_pbf(&pbf[..]).unwrap();
    let graph =
        shyway_core::build_graph(&data, &Profile::type1(), &BuildOptions::default()).unwrap();
    let zones = Zones::from_geojson(
        &std::fs::read_to_string(format!("{dir}/milan-zones.geojson")).unwrap(),
        ZoneSource::File("milan".into()),
    )
    .unwrap();
    let base = BaseLayer::from_graph(&graph);
    let hazard = HazardLayer::from_zones(&zones);
    let duomo = LonLat::new(9.19, 45.4642);
    let mut g = c.benchmark_group("tile");
    g.sample_size(30);
    for z in [12u8, 14, 16, 18] {
        let t = TileId::containing(duomo, z);
        g.bench_function(format!("base_draw_z{z}"), |b| {
            b.iter(|| black_box(render_base_tile(&base, black_box(t))))
        });
        g.bench_function(format!("base_draw_png_z{z}"), |b| {
            b.iter(|| black_box(render_base_png(&base, black_box(t))))
        });
    }
    let t = TileId::containing(duomo, 16);
    let drawn = render_base_tile(&base, t);
    g.bench_function("png_encode_only_z16", |b| {
        b.iter(|| black_box(encode_png(&drawn)))
    });
    g.bench_function("hazard_png_z16", |b| {
        b.iter(|| black_box(render_hazard_png(&hazard, black_box(t))))
    });
    g.finish();
    c.bench_function("layer_from_graph", |b| {
        b.iter(|| black_box(BaseLayer::from_graph(&graph)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
