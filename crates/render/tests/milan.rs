//! Pixel checks of tiles and figures drawn from the real Milan graph (config/milan.osm.pbf).

use shyway_core::{BBox, BuildOptions, LonLat, Profile, StreetGraph, ZoneSource, Zones};
use shyway_render::figure::{RouteComparison, hazard_map, route_comparison};
use shyway_render::{
    BaseLayer, EdgeValues, FigureOptions, HazardLayer, Pixmap, TileId, empty_tile_png,
    render_base_png, render_hazard_png,
};
use std::sync::OnceLock;

const DUOMO: LonLat = LonLat::new(9.1900, 45.4642);
const LORETO: LonLat = LonLat::new(9.2163, 45.4858);

struct Fixture {
    graph: StreetGraph,
    base: BaseLayer,
    hazard: HazardLayer,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config");
        let pbf = std::fs::read(format!("{dir}/milan.osm.pbf")).unwrap();
        let data = shyway_core::read_pbf(&pbf[..]).unwrap();
        let graph =
            shyway_core::build_graph(&data, &Profile::type1(), &BuildOptions::default()).unwrap();
        let zones_text = std::fs::read_to_string(format!("{dir}/milan-zones.geojson")).unwrap();
        let zones = Zones::from_geojson(&zones_text, ZoneSource::File("milan".into())).unwrap();
        let base = BaseLayer::from_graph(&graph);
        let hazard = HazardLayer::from_zones(&zones);
        Fixture {
            graph,
            base,
            hazard,
        }
    })
}

fn opaque_share(png: &[u8]) -> f64 {
    let p = Pixmap::decode_png(png).unwrap();
    p.pixels().iter().filter(|c| c.alpha() > 0).count() as f64 / p.pixels().len() as f64
}

fn count(png: &[u8], pred: impl Fn(u8, u8, u8, u8) -> bool) -> usize {
    let p = Pixmap::decode_png(png).unwrap();
    p.pixels()
        .iter()
        .map(|c| c.demultiply())
        .filter(|c| pred(c.red(), c.green(), c.blue(), c.alpha()))
        .count()
}

#[test]
fn a_tile_over_the_duomo_has_roads() {
    let f = fixture();
    assert!(f.base.len() > 1000, "{} roads", f.base.len());
    assert!(f.base.len() < f.graph.edge_count());
    for z in [13u8, 15, 16, 18] {
        let png = render_base_png(&f.base, TileId::containing(DUOMO, z));
        let share = opaque_share(&png);
        assert!(
            share > 0.03,
            "z{z}: only {share:.3} of the pixels are roads"
        );
        let white = count(&png, |r, g, b, a| a > 200 && r > 240 && g > 240 && b > 240);
        let grey = count(&png, |r, g, b, a| {
            a > 200 && (140..200).contains(&r) && r.abs_diff(g) < 20 && r.abs_diff(b) < 30
        });
        if z >= 15 {
            // White fills inside grey casings.
            assert!(white > 50 && grey > 50, "z{z}: {white} white, {grey} grey");
        } else {
            // No casings at low zoom: the streets are drawn in the outline grey.
            assert!(white == 0 && grey > 200, "z{z}: {white} white, {grey} grey");
        }
    }
}

#[test]
fn a_tile_in_the_sea_is_the_empty_tile() {
    let f = fixture();
    let sea = TileId::containing(LonLat::new(0.0, 0.0), 14);
    assert_eq!(render_base_png(&f.base, sea), empty_tile_png());
    assert_eq!(render_hazard_png(&f.hazard, sea), empty_tile_png());
    assert_eq!(opaque_share(empty_tile_png()), 0.0);
    // The whole world at zoom 0 shows Milan's primaries as a speck at most, but is valid.
    let world = render_base_png(&f.base, TileId::new(0, 0, 0).unwrap());
    assert!(Pixmap::decode_png(&world).is_ok());
}

#[test]
fn tiles_are_deterministic() {
    let f = fixture();
    let t = TileId::containing(DUOMO, 16);
    let a = render_base_png(&f.base, t);
    let b = render_base_png(&f.base, t);
    assert_eq!(a, b);
    let again = BaseLayer::from_graph(&f.graph);
    assert_eq!(a, render_base_png(&again, t));
    assert_eq!(
        render_hazard_png(&f.hazard, t),
        render_hazard_png(&f.hazard, t)
    );
}

#[test]
fn low_zoom_skips_minor_roads() {
    let f = fixture();
    let t12 = TileId::containing(DUOMO, 12);
    let mut p = Pixmap::new(256, 256).unwrap();
    let drawn12 = f.base.render(&mut p, &t12.view());
    // The same area at zoom 16 equivalence: every class.
    let mut v = t12.view();
    v.px_per_m *= 16.0;
    v.width *= 16;
    v.height *= 16;
    let all = {
        let mut big = Pixmap::new(v.width, v.height).unwrap();
        f.base.render(&mut big, &v)
    };
    assert!(drawn12 > 100 && drawn12 < all, "{drawn12} of {all}");
}

#[test]
fn hazard_tiles_show_pink_bands_and_violet_intersections() {
    let f = fixture();
    let duomo = render_hazard_png(&f.hazard, TileId::containing(DUOMO, 16));
    // The Duomo's 100 m band is the deep pink, seen through the overlay's opacity.
    let pink = count(&duomo, |r, g, b, a| a > 80 && r > 180 && g < 120 && b > 100);
    assert!(pink > 1000, "{pink} pink pixels");
    let loreto = render_hazard_png(&f.hazard, TileId::containing(LORETO, 16));
    let violet = count(&loreto, |r, g, b, a| {
        a > 80 && b > 150 && r < 160 && g < 100
    });
    assert!(violet > 1000, "{violet} violet pixels");
    // Far from every zone: the empty tile.
    let far = render_hazard_png(&f.hazard, TileId::containing(LonLat::new(9.10, 45.42), 16));
    assert_eq!(far, empty_tile_png());
}

#[test]
fn edge_values_shade_edges() {
    let f = fixture();
    let lines: Vec<(Vec<LonLat>, f64)> = f
        .graph
        .edges()
        .take(20_000)
        .enumerate()
        .map(|(i, (_, _, _, e))| (e.geometry.clone(), (i % 7) as f64))
        .collect();
    let shaded = HazardLayer::from_zones(&Zones::empty(ZoneSource::Map))
        .with_edge_values(EdgeValues::new(lines, None));
    assert_eq!(shaded.edge_values().unwrap().max(), 6.0);
    let t = TileId::containing(DUOMO, 15);
    let png = render_hazard_png(&shaded, t);
    assert!(opaque_share(&png) > 0.02);
}

#[test]
fn figures_have_map_legend_and_attribution() {
    let f = fixture();
    let area = BBox {
        min_lon: 9.175,
        min_lat: 45.458,
        max_lon: 9.205,
        max_lat: 45.472,
    };
    let png = hazard_map(
        &f.base,
        &f.hazard,
        area,
        FigureOptions {
            width: 900,
            height: 700,
            title: Some("Hazard map".into()),
            ..FigureOptions::default()
        },
    );
    let p = Pixmap::decode_png(&png).unwrap();
    assert_eq!((p.width(), p.height()), (900, 700));
    // Dark text in the bottom-right attribution strip.
    let ink = (680..700)
        .flat_map(|y| (500..900).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let c = p.pixel(x, y).unwrap();
            c.red() < 90 && c.green() < 90 && c.blue() < 90
        })
        .count();
    assert!(ink > 100, "{ink} dark pixels in the attribution strip");

    let social = [
        LonLat::new(9.1830, 45.4610),
        LonLat::new(9.1880, 45.4600),
        LonLat::new(9.1960, 45.4605),
    ];
    let shortest = [LonLat::new(9.1830, 45.4610), LonLat::new(9.1960, 45.4605)];
    let png = route_comparison(
        &f.base,
        Some(&f.hazard),
        &RouteComparison {
            social: &social,
            shortest: &shortest,
            social_label: "social 1120 m".into(),
            shortest_label: "shortest 1010 m".into(),
            notes: vec!["+10.9 %".into()],
        },
        FigureOptions::default(),
    );
    let blue = count(&png, |r, g, b, _| {
        r < 60 && (90..140).contains(&g) && b > 190
    });
    assert!(blue > 500, "{blue} blue pixels of the social route");
}
