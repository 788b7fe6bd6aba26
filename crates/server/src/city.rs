//! Loading a city: the map, one graph per profile, and the zones.

use crate::config::{Config, MapSource, ZonesSource};
use crate::embedded;
use rayon::prelude::*;
use serde::Serialize;
use shyway_core::ZoneField;
use shyway_core::geometry::point_in_ring;
use shyway_core::zones::zones_from_map;
use shyway_core::{
    BBox, BuildOptions, ImportReport, LocalFrame, LonLat, OsmData, Profile, StreetGraph, ZoneKind,
    ZoneShape, ZoneSource, Zones,
};
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Errors that stop start-up; each names the file and the problem in one line.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The map file cannot be opened.
    #[error("map file {path}: {source}")]
    MapIo {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The map file cannot be decoded.
    #[error("map file {path}: {source}")]
    MapData {
        /// The file.
        path: String,
        /// What is wrong.
        source: shyway_core::OsmError,
    },
    /// A profile yields no network.
    #[error("map file {path}: {source}")]
    Build {
        /// The file.
        path: String,
        /// What is wrong.
        source: shyway_core::BuildError,
    },
    /// The zones file cannot be read.
    #[error("zones file {path}: {source}")]
    ZonesIo {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The zones file is malformed.
    #[error("zones file {path}: {source}")]
    Zones {
        /// The file.
        path: String,
        /// What is wrong.
        source: shyway_core::ZonesError,
    },
}

/// A loaded city.
#[derive(Debug)]
pub struct City {
    /// Display name.
    pub name: String,
    /// Where the map came from (`embedded:milan.osm.pbf` or a path).
    pub map_label: String,
    /// One graph per profile name.
    pub graphs: BTreeMap<String, Arc<StreetGraph>>,
    /// The profiles, by name.
    pub profiles: BTreeMap<String, Profile>,
    /// Zones in use.
    pub zones: Arc<Zones>,
    /// Where the city is and where its simulations run, from the graphs and the zones.
    pub area: Area,
    /// Time spent decoding the map.
    pub parse_time: Duration,
    /// Time spent building all graphs.
    pub build_time: Duration,
    /// Each graph's distances to `zones`, by profile name, measured at load.
    pub zone_fields: BTreeMap<String, Arc<ZoneField>>,
    /// Time spent measuring them.
    pub zone_field_time: Duration,
    /// Buildings, barriers and walkable areas of the map, for scenes of real places
    /// (`POST /simulate/place`); empty for a map with roads only.
    pub obstacles: Arc<shyway_core::Obstacles>,
}

impl City {
    /// Import reports, one per profile.
    pub fn reports(&self) -> Vec<&ImportReport> {
        self.graphs.values().map(|g| g.report()).collect()
    }
}

/// Decodes the configured map.
pub fn read_map(source: &MapSource) -> Result<(OsmData, String), LoadError> {
    match source {
        MapSource::Embedded => {
            let label = "embedded:milan.osm.pbf".to_string();
            shyway_core::read_pbf(embedded::MILAN_PBF)
                .map(|d| (d, label.clone()))
                .map_err(|source| LoadError::MapData {
                    path: label,
                    source,
                })
        }
        MapSource::File(path) => {
            let file = std::fs::File::open(path).map_err(|source| LoadError::MapIo {
                path: path.clone(),
                source,
            })?;
            let label = path.display().to_string();
            shyway_core::read_pbf(std::io::BufReader::with_capacity(1 << 20, file))
                .map(|d| (d, label.clone()))
                .map_err(|source| LoadError::MapData {
                    path: label,
                    source,
                })
        }
    }
}

/// Builds every profile's graph, in parallel.
pub fn build_graphs(
    data: &OsmData,
    profiles: &[Profile],
    label: &str,
) -> Result<BTreeMap<String, Arc<StreetGraph>>, LoadError> {
    let results: Vec<_> = profiles
        .par_iter()
        .map(|p| shyway_core::build_graph(data, p, &BuildOptions::default()))
        .collect();
    let mut graphs = BTreeMap::new();
    for (p, r) in profiles.iter().zip(results) {
        let graph = r.map_err(|source| LoadError::Build {
            path: label.into(),
            source,
        })?;
        graphs.insert(p.name.clone(), Arc::new(graph));
    }
    Ok(graphs)
}

/// Loads zones from the configured source.
pub fn load_zones(source: &ZonesSource, data: &OsmData) -> Result<Zones, LoadError> {
    match source {
        ZonesSource::Embedded => Zones::from_geojson(
            embedded::MILAN_ZONES,
            ZoneSource::File("embedded:milan-zones.geojson".into()),
        )
        .map_err(|source| LoadError::Zones {
            path: "embedded:milan-zones.geojson".into(),
            source,
        }),
        ZonesSource::File(path) => {
            let text = std::fs::read_to_string(path).map_err(|source| LoadError::ZonesIo {
                path: path.clone(),
                source,
            })?;
            let label = path.display().to_string();
            Zones::from_geojson(&text, ZoneSource::File(label.clone())).map_err(|source| {
                LoadError::Zones {
                    path: label,
                    source,
                }
            })
        }
        ZonesSource::FromMap => Ok(zones_from_map(data)),
    }
}

/// Loads the whole city the configuration names.
pub fn load(config: &Config) -> Result<City, LoadError> {
    let t0 = Instant::now();
    let (data, map_label) = read_map(&config.map)?;
    let parse_time = t0.elapsed();
    // Zones are checked before the slower graph build so a bad file fails fast.
    let zones = load_zones(&config.zones, &data)?;
    let t1 = Instant::now();
    let graphs = build_graphs(&data, &config.profiles, &map_label)?;
    let build_time = t1.elapsed();
    let t2 = Instant::now();
    let zone_fields = graphs
        .iter()
        .map(|(name, g)| (name.clone(), Arc::new(ZoneField::compute(g, &zones))))
        .collect();
    let zone_field_time = t2.elapsed();
    let area = Area::of(&graphs, &zones);
    let obstacles = Arc::new(shyway_core::Obstacles::from_osm(
        &data.obstacle_ways,
        &data.nodes,
    ));
    Ok(City {
        obstacles,
        name: display_name(&config.city, &config.map),
        map_label,
        graphs,
        area,
        profiles: config
            .profiles
            .iter()
            .map(|p| (p.name.clone(), p.clone()))
            .collect(),
        zones: Arc::new(zones),
        parse_time,
        build_time,
        zone_fields,
        zone_field_time,
    })
}

/// The name to show for the city. The configuration's `city` is used as written, except
/// when it is only the map's file name (what the configuration falls back to without a
/// `city` key): then it is made readable, `sao_paulo` -> `Sao Paulo`.
pub fn display_name(city: &str, map: &MapSource) -> String {
    let stem = match map {
        MapSource::File(p) => p.file_name().and_then(|n| n.to_str()).map(file_stem),
        MapSource::Embedded => None,
    };
    if stem.is_some_and(|s| s == city || s == file_stem(city)) || city.ends_with(".pbf") {
        readable_name(file_stem(city))
    } else {
        city.to_string()
    }
}

fn file_stem(name: &str) -> &str {
    name.trim_end_matches(".pbf").trim_end_matches(".osm")
}

/// `sao_paulo` -> `Sao Paulo`, `porto-latest` -> `Porto Latest`: words split at `_`, `-`
/// and `.`, each capitalised.
pub fn readable_name(stem: &str) -> String {
    let words: Vec<String> = stem
        .split(['_', '-', '.', ' '])
        .filter(|w| !w.is_empty())
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|f| f.to_uppercase().chain(c).collect())
                .unwrap_or_default()
        })
        .collect();
    if words.is_empty() {
        "custom".into()
    } else {
        words.join(" ")
    }
}

/// Where the loaded city is, for the page: its extent, a centre where the network is
/// densest and the default place of a simulation.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Area {
    /// Union of the graphs' boxes, `[west, south, east, north]`.
    pub bbox: [f64; 4],
    /// Median node position over all graphs (where the network is densest), `{lon, lat}`.
    #[schema(value_type = Object)]
    pub centre: LonLat,
    /// Where a simulation runs unless asked elsewhere.
    pub sim_anchor: SimAnchor,
}

/// The default place of a simulation.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct SimAnchor {
    /// The point, `{lon, lat}`.
    #[schema(value_type = Object)]
    pub pos: LonLat,
    /// The zone's name, when it has one.
    pub name: Option<String>,
    /// How it was chosen (see [`sim_anchor`]): `largest_shared_space` (the largest
    /// polygon where shared spaces are densest), `densest_shared_spaces` (no polygon
    /// there: the shared space with the most around it) or `centre` (no shared space in
    /// the network's box).
    pub rule: &'static str,
    /// The zone's area in square metres, for a polygon.
    pub area_m2: Option<f64>,
}

impl Area {
    /// From the loaded graphs and zones. Only shared spaces inside the graphs' box count.
    pub fn of(graphs: &BTreeMap<String, Arc<StreetGraph>>, zones: &Zones) -> Self {
        let mut bbox = BBox::EMPTY;
        for g in graphs.values() {
            let b = g.bbox();
            bbox.extend(LonLat::new(b.min_lon, b.min_lat));
            bbox.extend(LonLat::new(b.max_lon, b.max_lat));
        }
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied()
        };
        let nodes = || graphs.values().flat_map(|g| g.nodes().map(|(_, n)| n.pos));
        let centre = match (
            median(nodes().map(|p| p.lon).collect()),
            median(nodes().map(|p| p.lat).collect()),
        ) {
            (Some(lon), Some(lat)) => LonLat::new(lon, lat),
            _ => bbox.center(),
        };
        let sim_anchor = sim_anchor(zones, &bbox, centre);
        Area {
            bbox: bbox.to_array(),
            centre,
            sim_anchor,
        }
    }
}

/// Width of the kernel that finds where shared spaces cluster, in metres.
pub const HEART_KERNEL_M: f64 = 400.0;
/// How far from where shared spaces cluster the default square may lie, in metres.
pub const HEART_RADIUS_M: f64 = 600.0;

/// The default place of a simulation: where the city's shared spaces are densest (the
/// shared space with the most others around it, by a Gaussian kernel of
/// [`HEART_KERNEL_M`]; ties to the one nearest `centre`), and there the largest polygon
/// (square, pedestrian area) within [`HEART_RADIUS_M`]; else that shared space itself;
/// `centre` when the network's box holds no shared space. The largest polygon of the
/// whole extract would do for a city centre's extract but not for a region's (Porto's
/// is a car park 22 km north of the centre).
pub fn sim_anchor(zones: &Zones, bbox: &BBox, centre: LonLat) -> SimAnchor {
    let frame = LocalFrame::new(centre);
    let shared: Vec<(&shyway_core::Zone, [f64; 2])> = zones
        .of_kind(ZoneKind::SharedSpace)
        .filter(|z| bbox.contains(z.anchor()))
        .map(|z| (z, frame.project(z.anchor())))
        .collect();
    if shared.is_empty() {
        return SimAnchor {
            pos: centre,
            name: None,
            rule: "centre",
            area_m2: None,
        };
    }
    // Density of shared spaces at each one, from the grid cells within 3 kernel widths.
    let cell = |p: [f64; 2]| {
        (
            (p[0] / HEART_KERNEL_M).floor() as i64,
            (p[1] / HEART_KERNEL_M).floor() as i64,
        )
    };
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (i, (_, p)) in shared.iter().enumerate() {
        grid.entry(cell(*p)).or_default().push(i);
    }
    let d2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
    let density = |p: [f64; 2]| {
        let (cx, cy) = cell(p);
        let mut sum = 0.0;
        for gx in cx - 3..=cx + 3 {
            for gy in cy - 3..=cy + 3 {
                for &j in grid.get(&(gx, gy)).map_or(&[][..], Vec::as_slice) {
                    sum += (-d2(p, shared[j].1) / (HEART_KERNEL_M * HEART_KERNEL_M)).exp();
                }
            }
        }
        sum
    };
    let scored: Vec<(f64, f64)> = shared
        .iter()
        .map(|(_, p)| (density(*p), d2(*p, [0.0, 0.0])))
        .collect();
    let heart = (0..shared.len())
        .max_by(|&a, &b| {
            let (da, ca) = scored[a];
            let (db, cb) = scored[b];
            // Densities within a millionth are a tie, broken by nearness to the centre.
            if (da - db).abs() <= 1e-6 * da.max(db) {
                cb.total_cmp(&ca)
            } else {
                da.total_cmp(&db)
            }
        })
        .unwrap_or(0);
    let (heart_zone, heart_xy) = shared[heart];
    let largest = shared
        .iter()
        .filter_map(|(z, _)| match &z.shape {
            ZoneShape::Polygon(rings) => Some((z, polygon_area_m2(rings), inner_point(&rings[0]))),
            ZoneShape::Point(_) => None,
        })
        .filter(|(_, area, pos)| {
            *area > 0.0 && d2(frame.project(*pos), heart_xy) <= HEART_RADIUS_M * HEART_RADIUS_M
        })
        .max_by(|a, b| a.1.total_cmp(&b.1));
    match largest {
        Some((z, area, pos)) => SimAnchor {
            pos,
            name: z.name.clone(),
            rule: "largest_shared_space",
            area_m2: Some(area.round()),
        },
        None => SimAnchor {
            pos: match &heart_zone.shape {
                ZoneShape::Polygon(rings) => inner_point(&rings[0]),
                ZoneShape::Point(p) => *p,
            },
            name: heart_zone.name.clone(),
            rule: "densest_shared_spaces",
            area_m2: None,
        },
    }
}

/// Area of a polygon (exterior minus holes) in square metres, in a local frame.
pub fn polygon_area_m2(rings: &[Vec<LonLat>]) -> f64 {
    let Some(origin) = rings.first().and_then(|r| r.first()) else {
        return 0.0;
    };
    let frame = LocalFrame::new(*origin);
    let ring_area = |ring: &Vec<LonLat>| {
        let pts: Vec<[f64; 2]> = ring.iter().map(|p| frame.project(*p)).collect();
        let n = pts.len();
        (0..n)
            .map(|i| {
                let (a, b) = (pts[i], pts[(i + 1) % n]);
                a[0] * b[1] - b[0] * a[1]
            })
            .sum::<f64>()
            .abs()
            / 2.0
    };
    let outer = ring_area(&rings[0]);
    let holes: f64 = rings[1..].iter().map(ring_area).sum();
    (outer - holes).max(0.0)
}

/// A point of the ring's inside: its area centroid when that lies inside (convex and most
/// squares), else the middle of the widest stretch of the horizontal line through the
/// centroid that lies inside.
pub fn inner_point(ring: &[LonLat]) -> LonLat {
    let Some(origin) = ring.first() else {
        return LonLat::new(0.0, 0.0);
    };
    let frame = LocalFrame::new(*origin);
    let pts: Vec<[f64; 2]> = ring.iter().map(|p| frame.project(*p)).collect();
    let n = pts.len();
    let (mut a2, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (p, q) = (pts[i], pts[(i + 1) % n]);
        let c = p[0] * q[1] - q[0] * p[1];
        a2 += c;
        cx += (p[0] + q[0]) * c;
        cy += (p[1] + q[1]) * c;
    }
    if a2.abs() < 1e-9 {
        return *origin;
    }
    let c = [cx / (3.0 * a2), cy / (3.0 * a2)];
    if point_in_ring(c, &pts) {
        return frame.unproject(c);
    }
    let mut xs: Vec<f64> = (0..n)
        .filter_map(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            ((a[1] > c[1]) != (b[1] > c[1]))
                .then(|| a[0] + (c[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]))
        })
        .collect();
    xs.sort_by(f64::total_cmp);
    xs.chunks_exact(2)
        .max_by(|p, q| (p[1] - p[0]).total_cmp(&(q[1] - q[0])))
        .map_or(*origin, |w| frame.unproject([(w[0] + w[1]) / 2.0, c[1]]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readable_names_from_file_names() {
        assert_eq!(readable_name("sao_paulo"), "Sao Paulo");
        assert_eq!(readable_name("delhi_hauz_khas"), "Delhi Hauz Khas");
        assert_eq!(readable_name("porto-latest"), "Porto Latest");
        assert_eq!(readable_name("__"), "custom");
        let file = MapSource::File("/data/sao_paulo.osm.pbf".into());
        assert_eq!(display_name("sao_paulo", &file), "Sao Paulo");
        // A name the configuration gives is kept as written.
        assert_eq!(display_name("São Paulo", &file), "São Paulo");
        assert_eq!(display_name("Milan", &MapSource::Embedded), "Milan");
    }

    fn square(lon: f64, lat: f64, d: f64) -> Vec<LonLat> {
        vec![
            LonLat::new(lon, lat),
            LonLat::new(lon + d, lat),
            LonLat::new(lon + d, lat + d),
            LonLat::new(lon, lat + d),
            LonLat::new(lon, lat),
        ]
    }

    fn zone(name: &str, shape: ZoneShape) -> shyway_core::Zone {
        shyway_core::Zone {
            kind: ZoneKind::SharedSpace,
            name: Some(name.into()),
            shape,
        }
    }

    #[test]
    fn anchor_is_the_largest_square_where_shared_spaces_cluster() {
        let bbox = BBox {
            min_lon: -8.7,
            min_lat: 41.1,
            max_lon: -8.5,
            max_lat: 41.2,
        };
        let centre = LonLat::new(-8.58, 41.17);
        let pt =
            |name: &str, lon: f64, lat: f64| zone(name, ZoneShape::Point(LonLat::new(lon, lat)));
        // A cluster of pedestrian streets around (-8.61, 41.146), one lonely street nearer
        // the network's centre.
        let mut zones = Zones {
            zones: vec![
                pt("lonely", -8.581, 41.171),
                pt("a", -8.611, 41.146),
                pt("heart", -8.610, 41.146),
                pt("b", -8.609, 41.146),
                pt("c", -8.610, 41.147),
            ],
            source: ZoneSource::Map,
            report: None,
        };
        let a = sim_anchor(&zones, &bbox, centre);
        assert_eq!(
            (a.name.as_deref(), a.rule),
            (Some("heart"), "densest_shared_spaces")
        );
        // Squares: a small one by the cluster, a big one 3 km away, a huge one off the map.
        zones.zones.push(zone(
            "small square",
            ZoneShape::Polygon(vec![square(-8.6125, 41.1445, 0.001)]),
        ));
        zones.zones.push(zone(
            "far car park",
            ZoneShape::Polygon(vec![square(-8.65, 41.17, 0.004)]),
        ));
        zones.zones.push(zone(
            "outside",
            ZoneShape::Polygon(vec![square(9.0, 45.0, 0.1)]),
        ));
        let a = sim_anchor(&zones, &bbox, centre);
        assert_eq!(
            (a.name.as_deref(), a.rule),
            (Some("small square"), "largest_shared_space")
        );
        assert!(
            (a.pos.lon + 8.612).abs() < 1e-6 && (a.pos.lat - 41.145).abs() < 1e-6,
            "{a:?}"
        );
        // 0.001 degree: 84 m east-west at this latitude by 111 m north-south.
        let area = a.area_m2.unwrap();
        assert!((area - 83.7 * 111.2).abs() / area < 0.02, "{area}");
        let none = Zones::empty(ZoneSource::Map);
        assert_eq!(sim_anchor(&none, &bbox, centre).rule, "centre");
    }

    #[test]
    fn inner_point_of_an_l_shape_is_inside() {
        // An L whose centroid falls in its notch.
        let l = vec![
            LonLat::new(0.0, 0.0),
            LonLat::new(0.003, 0.0),
            LonLat::new(0.003, 0.0005),
            LonLat::new(0.0005, 0.0005),
            LonLat::new(0.0005, 0.003),
            LonLat::new(0.0, 0.003),
            LonLat::new(0.0, 0.0),
        ];
        let p = inner_point(&l);
        let frame = LocalFrame::new(l[0]);
        let pts: Vec<[f64; 2]> = l.iter().map(|q| frame.project(*q)).collect();
        assert!(point_in_ring(frame.project(p), &pts), "{p:?}");
        assert!(p.lon > 0.0 && p.lon < 0.0005, "{p:?}");
    }
}
