//! Loading a city: the map, one graph per profile, and the zones.

use crate::config::{Config, MapSource, ZonesSource};
use crate::embedded;
use rayon::prelude::*;
use shyway_core::zones::zones_from_map;
use shyway_core::{BuildOptions, ImportReport, OsmData, Profile, StreetGraph, ZoneSource, Zones};
use std::collections::BTreeMap;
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
    /// Time spent decoding the map.
    pub parse_time: Duration,
    /// Time spent building all graphs.
    pub build_time: Duration,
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
    Ok(City {
        name: config.city.clone(),
        map_label,
        graphs,
        profiles: config
            .profiles
            .iter()
            .map(|p| (p.name.clone(), p.clone()))
            .collect(),
        zones: Arc::new(zones),
        parse_time,
        build_time,
    })
}
