//! Writes sample tiles (as 3 x 3 mosaics) and figures of Milan to `artifacts/render/` and
//! prints how long tiles take: `cargo run --release -p shyway-render --example samples`.

use shyway_core::{BBox, BuildOptions, LonLat, Profile, ZoneSource, Zones};
use shyway_render::figure::{RouteComparison, hazard_map, route_comparison};
use shyway_render::{
    BaseLayer, FigureOptions, HazardLayer, Pixmap, TileId, render_base_tile, render_hazard_tile,
};
use std::time::Instant;
use tiny_skia::{PixmapPaint, Transform};

fn main() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config");
    let out = concat!(env!("CARGO_MANIFEST_DIR"), "/../../artifacts/render");
    std::fs::create_dir_all(out).unwrap();
    let pbf = std::fs::read(format!("{dir}/milan.osm.pbf")).unwrap();
    let data = shyway_core::read_pbf(&pbf[..]).unwrap();
    let zones = Zones::from_geojson(
        &std::fs::read_to_string(format!("{dir}/milan-zones.geojson")).unwrap(),
        ZoneSource::File("milan".into()),
    )
    .unwrap();
    let hazard = HazardLayer::from_zones(&zones);
    for z in [14u8, 16, 18] {
        let t = TileId::containing(LonLat::new(9.19, 45.4642), z);
        let s = Instant::now();
        for _ in 0..10 {
            std::hint::black_box(render_hazard_tile(&hazard, t));
        }
        println!(
            "hazard z{z}: {:.2} ms per tile",
            s.elapsed().as_secs_f64() * 100.0
        );
    }
    for profile in [Profile::type1(), Profile::type2()] {
        let graph = shyway_core::build_graph(&data, &profile, &BuildOptions::default()).unwrap();
        let t0 = Instant::now();
        let base = BaseLayer::from_graph(&graph);
        println!(
            "{}: {} edges -> {} roads, layer built in {:.1} ms",
            profile.name,
            graph.edge_count(),
            base.len(),
            t0.elapsed().as_secs_f64() * 1e3
        );
        for z in [12u8, 14, 15, 16, 17] {
            let c = TileId::containing(LonLat::new(9.19, 45.4642), z);
            let mut mosaic = Pixmap::new(768, 768).unwrap();
            mosaic.fill(tiny_skia::Color::from_rgba8(0xf2, 0xef, 0xe9, 0xff));
            let mut times = Vec::new();
            for dy in 0..3u32 {
                for dx in 0..3u32 {
                    let t = TileId::new(z as u32, (c.x + dx - 1) as u64, (c.y + dy - 1) as u64)
                        .unwrap();
                    let s = Instant::now();
                    let tile = render_base_tile(&base, t);
                    let png = shyway_render::encode_png(&tile);
                    times.push(s.elapsed().as_secs_f64() * 1e3);
                    let hz = render_hazard_tile(&hazard, t);
                    let tile = Pixmap::decode_png(&png).unwrap();
                    for layer in [&tile, &hz] {
                        mosaic.draw_pixmap(
                            (dx * 256) as i32,
                            (dy * 256) as i32,
                            layer.as_ref(),
                            &PixmapPaint::default(),
                            Transform::identity(),
                            None,
                        );
                    }
                }
            }
            times.sort_by(f64::total_cmp);
            println!(
                "  z{z}: render+png per tile median {:.2} ms, max {:.2} ms",
                times[4], times[8]
            );
            if profile.name == "type1" {
                mosaic.save_png(format!("{out}/mosaic-z{z}.png")).unwrap();
            }
        }
        if profile.name == "type1" {
            let area = BBox {
                min_lon: 9.172,
                min_lat: 45.456,
                max_lon: 9.206,
                max_lat: 45.474,
            };
            let png = hazard_map(
                &base,
                &hazard,
                area,
                FigureOptions {
                    title: Some("Milan centre: shared-space bands and intersections".into()),
                    ..FigureOptions::default()
                },
            );
            std::fs::write(format!("{out}/hazard-map.png"), png).unwrap();
            let social = [
                LonLat::new(9.1830, 45.4610),
                LonLat::new(9.1850, 45.4560),
                LonLat::new(9.1960, 45.4580),
                LonLat::new(9.2000, 45.4605),
            ];
            let shortest = [LonLat::new(9.1830, 45.4610), LonLat::new(9.2000, 45.4605)];
            let png = route_comparison(
                &base,
                Some(&hazard),
                &RouteComparison {
                    social: &social,
                    shortest: &shortest,
                    social_label: "social route, 2120 m".into(),
                    shortest_label: "shortest route, 1330 m".into(),
                    notes: vec!["increment +59.4 %".into()],
                },
                FigureOptions {
                    title: Some("Route comparison (sample lines)".into()),
                    ..FigureOptions::default()
                },
            );
            std::fs::write(format!("{out}/route-comparison.png"), png).unwrap();
        }
    }
    println!("wrote {out}");
}
