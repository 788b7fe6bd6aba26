//! Service configuration: a TOML file merged with command-line arguments and environment.
//!
//! Precedence, highest first: command line / environment (`SHYWAY_*`), the config file,
//! the built-in defaults (the embedded default city).

use serde::Deserialize;
use shyway_core::Profile;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

/// Errors while reading configuration.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The config file could not be read.
    #[error("config file {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The config file is not valid TOML or has unknown keys.
    #[error("config file {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        message: String,
    },
    /// A value is out of range.
    #[error("config: {0}")]
    Invalid(String),
}

/// A `Result` whose error is [`ConfigError`].
pub type Result<T> = std::result::Result<T, ConfigError>;

/// Per-request bounds.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    /// Largest request body in bytes.
    pub max_body_bytes: usize,
    /// Request timeout in seconds.
    pub request_timeout_s: f64,
    /// Requests served at once before new ones are shed with 503.
    pub max_concurrent_requests: usize,
    /// Largest side of a `/hazard-layer` box in metres.
    pub max_box_side_m: f64,
    /// Most agents in one `/simulate` scenario.
    pub max_agents: usize,
    /// Most time steps of one `/simulate` run.
    pub max_steps: u64,
    /// Most trajectory samples (agents x (steps + 1)) of one `/simulate` run: bounds memory and
    /// the size of the response.
    pub max_samples: u64,
    /// Wall time one `/simulate` run may take, in seconds; beyond it the request fails with
    /// `TooBig`.
    pub max_wall_time_s: f64,
    /// CPU-bound jobs (routes, layers, figures, tiles, simulations) running at once; more
    /// wait for a slot within their request timeout (default: the machine's cores).
    pub max_running_jobs: usize,
    /// Open client connections; beyond it a new connection is closed at once.
    pub max_connections: usize,
    /// Seconds a client may take to send a request's headers (also the idle time allowed
    /// between requests on a kept-alive connection).
    pub header_timeout_s: f64,
    /// Seconds SIGTERM/SIGINT waits for in-flight requests before cancelling their work.
    pub shutdown_grace_s: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_body_bytes: 2 * 1024 * 1024,
            request_timeout_s: 30.0,
            max_concurrent_requests: 64,
            max_box_side_m: 10_000.0,
            max_agents: 2000,
            max_steps: 20_000,
            max_samples: 1_000_000,
            max_wall_time_s: 10.0,
            max_running_jobs: std::thread::available_parallelism().map_or(2, |n| n.get()),
            max_connections: 512,
            header_timeout_s: 10.0,
            shutdown_grace_s: 5.0,
        }
    }
}

/// Routing settings.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Routing {
    /// Default sub-network box side in metres (the study: 5000).
    pub box_m: f64,
    /// Grid the box centre snaps to, in metres, so nearby queries share betweenness
    /// (0: the exact midpoint, as the study).
    pub box_snap_m: f64,
    /// Sub-networks whose betweenness is kept in memory.
    pub bc_cache_boxes: usize,
    /// Memory the betweenness cache may hold, in MiB (an 8 km type1 box of Milan is about
    /// 6 MB, a 5 km type2 box about 1.5 MB).
    pub bc_cache_mb: f64,
    /// Memory the rendered-tile cache may hold, in MiB.
    pub tile_cache_mb: f64,
    /// Largest sub-network (nodes) whose exact betweenness a request may ask for.
    pub max_bc_nodes: usize,
    /// Default cap on the social route's length as a multiple of the shortest (0: none;
    /// a request's `max_detour` overrides it).
    pub max_detour: f64,
    /// When a box holds no route (a one-way network cut by the box), its side grows by
    /// this factor per step (1: never; such a pair answers `NoRoute`, as the study's fixed
    /// box).
    pub box_growth: f64,
    /// Largest side a grown box may reach, metres (at most `limits.max_box_side_m`);
    /// beyond it the route is searched on the whole network with the largest box's
    /// betweenness.
    pub max_box_m: f64,
}

impl Routing {
    /// The box growth these settings ask for.
    pub fn growth(&self) -> shyway_core::BoxGrowth {
        shyway_core::BoxGrowth {
            factor: self.box_growth,
            max_side_m: self.max_box_m,
        }
    }
}

impl Default for Routing {
    fn default() -> Self {
        Self {
            box_m: 5000.0,
            box_snap_m: 100.0,
            bc_cache_boxes: 128,
            bc_cache_mb: 192.0,
            tile_cache_mb: 32.0,
            max_bc_nodes: 20_000,
            max_detour: 1.5,
            box_growth: 1.5,
            max_box_m: 8000.0,
        }
    }
}

/// Origin-destination batches (`POST /flows`): what one job may ask and how many are kept.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Flows {
    /// Most pairs in one batch (CSV rows, features or sampled pairs).
    pub max_pairs: usize,
    /// Batches queued or running at once; more are refused with 503 `Overloaded`.
    pub max_jobs: usize,
    /// Batches computing at once (each takes one of `limits.max_running_jobs`).
    pub max_running: usize,
    /// Threads one batch routes on (the rest of the machine keeps answering single requests).
    pub threads: usize,
    /// Finished batches kept for `GET /flows/{id}`.
    pub keep_jobs: usize,
    /// Seconds a finished batch is kept.
    pub keep_s: f64,
    /// Largest batch that may answer at once (`wait: true`).
    pub sync_max_pairs: usize,
}

impl Default for Flows {
    fn default() -> Self {
        let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
        Self {
            max_pairs: 20_000,
            max_jobs: 4,
            max_running: 1,
            threads: (cores / 2).max(1),
            keep_jobs: 16,
            keep_s: 3600.0,
            sync_max_pairs: 50,
        }
    }
}

impl Flows {
    fn validate(&self) -> Result<()> {
        check_range("flows.max_pairs", self.max_pairs as f64, 1.0, 1e6, "")?;
        check_range("flows.max_jobs", self.max_jobs as f64, 1.0, 1000.0, "")?;
        check_range("flows.max_running", self.max_running as f64, 1.0, 64.0, "")?;
        check_range("flows.threads", self.threads as f64, 1.0, 256.0, "")?;
        check_range("flows.keep_jobs", self.keep_jobs as f64, 0.0, 10_000.0, "")?;
        check_range("flows.keep_s", self.keep_s, 0.0, 7.0 * 86_400.0, "s")?;
        check_range(
            "flows.sync_max_pairs",
            self.sync_max_pairs as f64,
            0.0,
            1e4,
            "",
        )
    }
}

/// The configuration file's shape (`config/shyway.toml`).
#[derive(Debug, Clone, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FileConfig {
    /// Address to listen on.
    pub listen: Option<SocketAddr>,
    /// Map extract (`.osm.pbf`); relative paths are relative to the config file.
    pub map: Option<PathBuf>,
    /// Zones GeoJSON; relative paths are relative to the config file.
    pub zones: Option<PathBuf>,
    /// Display name of the city.
    pub city: Option<String>,
    /// Farthest a query point may be from the network, in metres.
    pub snap_max_m: Option<f64>,
    /// Request bounds.
    #[serde(default)]
    pub limits: Limits,
    /// Routing settings.
    #[serde(default)]
    pub routing: Routing,
    /// Origin-destination batches.
    #[serde(default)]
    pub flows: Flows,
    /// Profiles, replacing the built-in `type1` / `type2` of the same name.
    #[serde(default)]
    pub profiles: std::collections::BTreeMap<String, Profile>,
    /// Emit JSON logs.
    #[serde(default)]
    pub json_logs: bool,
    /// Browser origins allowed to call the API cross-origin (CORS), e.g.
    /// `["https://dashboard.example.org"]`; `["*"]` allows any; empty: same origin only.
    #[serde(default)]
    pub cors_origins: Vec<String>,
}

impl FileConfig {
    /// Reads and parses a config file; relative data paths become relative to its folder.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_owned(),
            source,
        })?;
        let mut cfg: FileConfig = toml::from_str(&text).map_err(|e| ConfigError::Parse {
            path: path.to_owned(),
            message: e.message().to_string(),
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        for p in [&mut cfg.map, &mut cfg.zones].into_iter().flatten() {
            if p.is_relative() {
                *p = base.join(&*p);
            }
        }
        Ok(cfg)
    }
}

/// Where the map comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum MapSource {
    /// The Milan extract compiled into the binary.
    Embedded,
    /// A file on disk.
    File(PathBuf),
}

/// Where zones come from.
#[derive(Debug, Clone, PartialEq)]
pub enum ZonesSource {
    /// The Milan zones compiled into the binary (with the embedded map only).
    Embedded,
    /// A GeoJSON file.
    File(PathBuf),
    /// Derived from the map's own tags.
    FromMap,
}

/// The merged configuration the service runs with.
#[derive(Debug, Clone)]
pub struct Config {
    /// Address to listen on.
    pub listen: SocketAddr,
    /// Map source.
    pub map: MapSource,
    /// Zones source.
    pub zones: ZonesSource,
    /// City name for `/health`.
    pub city: String,
    /// Snap limit in metres.
    pub snap_max_m: f64,
    /// Request bounds.
    pub limits: Limits,
    /// Routing settings.
    pub routing: Routing,
    /// Origin-destination batches.
    pub flows: Flows,
    /// Routing profiles.
    pub profiles: Vec<Profile>,
    /// JSON logs.
    pub json_logs: bool,
    /// CORS origins (validated: `*` or `scheme://host[:port]`); empty: same origin only.
    pub cors_origins: Vec<String>,
}

/// What the command line (or environment) overrides.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `--config`.
    pub config: Option<PathBuf>,
    /// `--map`.
    pub map: Option<PathBuf>,
    /// `--zones`.
    pub zones: Option<PathBuf>,
    /// `--listen`.
    pub listen: Option<SocketAddr>,
    /// `--json-logs`.
    pub json_logs: bool,
}

impl Config {
    /// Merges defaults, the config file (if any) and overrides.
    pub fn resolve(o: &Overrides) -> Result<Self> {
        let file = match &o.config {
            Some(path) => FileConfig::load(path)?,
            None => FileConfig::default(),
        };
        let map_path = o.map.clone().or(file.map.clone());
        let zones_path = o.zones.clone().or(file.zones.clone());
        let map = map_path
            .clone()
            .map_or(MapSource::Embedded, MapSource::File);
        let zones = match (zones_path, &map) {
            (Some(z), _) => ZonesSource::File(z),
            (None, MapSource::Embedded) => ZonesSource::Embedded,
            (None, MapSource::File(_)) => ZonesSource::FromMap,
        };
        let city = file.city.clone().unwrap_or_else(|| match &map {
            MapSource::Embedded => "Milan".to_string(),
            MapSource::File(p) => p
                .file_name()
                .and_then(|n| n.to_str())
                .map(|n| n.trim_end_matches(".osm.pbf").to_string())
                .unwrap_or_else(|| "custom".into()),
        });
        let snap_max_m = file.snap_max_m.unwrap_or(300.0);
        check_range("snap_max_m", snap_max_m, 1.0, 10_000.0, "m")?;
        file.limits.validate()?;
        file.routing.validate(&file.limits)?;
        file.flows.validate()?;
        for origin in &file.cors_origins {
            check_origin(origin)?;
        }
        let mut profiles = Profile::defaults();
        for (name, mut p) in file.profiles {
            p.name = name.clone();
            match profiles.iter_mut().find(|q| q.name == name) {
                Some(q) => *q = p,
                None => profiles.push(p),
            }
        }
        Ok(Config {
            listen: o
                .listen
                .or(file.listen)
                .unwrap_or_else(|| SocketAddr::from(([127, 0, 0, 1], 8080))),
            map,
            zones,
            city,
            snap_max_m,
            limits: file.limits,
            routing: file.routing,
            flows: file.flows,
            profiles,
            json_logs: o.json_logs || file.json_logs,
            cors_origins: file.cors_origins,
        })
    }
}

/// A CORS origin is `*` or `scheme://host[:port]` (no path, no trailing slash).
fn check_origin(origin: &str) -> Result<()> {
    if origin == "*" {
        return Ok(());
    }
    let ok = origin.split_once("://").is_some_and(|(scheme, rest)| {
        matches!(scheme, "http" | "https")
            && !rest.is_empty()
            && rest
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | ':' | '[' | ']'))
    });
    if ok {
        Ok(())
    } else {
        Err(ConfigError::Invalid(format!(
            "cors_origins: {origin:?} is not \"*\" or an origin like \"https://dashboard.example.org\""
        )))
    }
}

/// `key = value` must be a finite number in `[lo, hi]`.
fn check_range(key: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<()> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::Invalid(format!(
            "{key} = {value}: must be a number in [{lo}, {hi}]{}{unit}",
            if unit.is_empty() { "" } else { " " }
        )))
    }
}

/// A whole number `key = value` must be in `[lo, hi]`.
fn check_count(key: &str, value: usize, lo: usize, hi: usize) -> Result<()> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::Invalid(format!(
            "{key} = {value}: must be a whole number in [{lo}, {hi}]"
        )))
    }
}

impl Limits {
    /// Every limit within a range that leaves a working service: one error naming the key
    /// and the allowed range.
    pub fn validate(&self) -> Result<()> {
        check_count("limits.max_body_bytes", self.max_body_bytes, 1024, 1 << 30)?;
        check_range(
            "limits.request_timeout_s",
            self.request_timeout_s,
            0.1,
            3600.0,
            "s",
        )?;
        check_count(
            "limits.max_concurrent_requests",
            self.max_concurrent_requests,
            1,
            100_000,
        )?;
        check_range(
            "limits.max_box_side_m",
            self.max_box_side_m,
            500.0,
            100_000.0,
            "m",
        )?;
        check_count("limits.max_agents", self.max_agents, 1, 1_000_000)?;
        check_count("limits.max_steps", self.max_steps as usize, 1, 10_000_000)?;
        check_count(
            "limits.max_samples",
            self.max_samples as usize,
            1,
            1_000_000_000,
        )?;
        check_range(
            "limits.max_wall_time_s",
            self.max_wall_time_s,
            0.1,
            3600.0,
            "s",
        )?;
        check_count("limits.max_running_jobs", self.max_running_jobs, 1, 1024)?;
        check_count("limits.max_connections", self.max_connections, 1, 1_000_000)?;
        check_range(
            "limits.header_timeout_s",
            self.header_timeout_s,
            0.1,
            3600.0,
            "s",
        )?;
        check_range(
            "limits.shutdown_grace_s",
            self.shutdown_grace_s,
            0.0,
            600.0,
            "s",
        )?;
        Ok(())
    }
}

impl Routing {
    /// Every routing setting within its range (the box within `limits.max_box_side_m`).
    pub fn validate(&self, limits: &Limits) -> Result<()> {
        check_range(
            "routing.box_m",
            self.box_m,
            500.0,
            limits.max_box_side_m,
            "m",
        )?;
        check_range("routing.box_snap_m", self.box_snap_m, 0.0, 1000.0, "m")?;
        check_count("routing.bc_cache_boxes", self.bc_cache_boxes, 0, 100_000)?;
        check_range("routing.bc_cache_mb", self.bc_cache_mb, 0.0, 1e6, "MiB")?;
        check_range("routing.tile_cache_mb", self.tile_cache_mb, 0.0, 1e6, "MiB")?;
        check_count("routing.max_bc_nodes", self.max_bc_nodes, 100, 10_000_000)?;
        check_range(
            "routing.box_growth",
            self.box_growth,
            1.0,
            4.0,
            "x per step",
        )?;
        check_range(
            "routing.max_box_m",
            self.max_box_m,
            500.0,
            limits.max_box_side_m,
            "m",
        )?;
        if self.max_detour != 0.0 {
            check_range("routing.max_detour", self.max_detour, 1.0, 100.0, "x L_sp")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn resolve(toml: &str) -> Result<Config> {
        let dir = std::env::temp_dir().join(format!("shyway-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{:x}.toml", {
            use std::hash::{Hash, Hasher};
            let mut h = std::collections::hash_map::DefaultHasher::new();
            toml.hash(&mut h);
            h.finish()
        }));
        std::fs::write(&path, toml).unwrap();
        Config::resolve(&Overrides {
            config: Some(path),
            ..Overrides::default()
        })
    }

    #[test]
    fn out_of_range_values_name_the_key_and_the_range() {
        for (toml, key) in [
            (
                "[limits]\nrequest_timeout_s = -1",
                "limits.request_timeout_s",
            ),
            (
                "[limits]\nrequest_timeout_s = nan",
                "limits.request_timeout_s",
            ),
            (
                "[limits]\nrequest_timeout_s = inf",
                "limits.request_timeout_s",
            ),
            (
                "[limits]\nrequest_timeout_s = 0",
                "limits.request_timeout_s",
            ),
            (
                "[limits]\nmax_concurrent_requests = 0",
                "limits.max_concurrent_requests",
            ),
            ("[limits]\nmax_body_bytes = 0", "limits.max_body_bytes"),
            ("[limits]\nmax_box_side_m = -1", "limits.max_box_side_m"),
            ("[limits]\nmax_running_jobs = 0", "limits.max_running_jobs"),
            ("[limits]\nmax_connections = 0", "limits.max_connections"),
            ("[routing]\nbox_m = nan", "routing.box_m"),
            ("[routing]\nbox_m = 11000", "routing.box_m"),
            ("[routing]\nbox_growth = 0.5", "routing.box_growth"),
            ("[routing]\nmax_box_m = 11000", "routing.max_box_m"),
            ("[routing]\nbc_cache_mb = -5", "routing.bc_cache_mb"),
            ("snap_max_m = 0", "snap_max_m"),
            ("[flows]\nmax_pairs = 0", "flows.max_pairs"),
            ("[flows]\nmax_jobs = 0", "flows.max_jobs"),
            ("[flows]\nkeep_s = -1", "flows.keep_s"),
        ] {
            let err = resolve(toml).unwrap_err().to_string();
            assert!(
                err.contains(key) && err.contains("must be"),
                "{toml}: {err}"
            );
            assert!(!err.contains('\n'), "one line: {err}");
        }
        assert!(resolve("[limits]\nrequest_timeout_s = 5\n[routing]\nbc_cache_mb = 64").is_ok());
    }

    #[test]
    fn the_documented_config_file_is_the_defaults() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/shyway.toml");
        let cfg = FileConfig::load(&path).expect("config/shyway.toml parses");
        assert_eq!(cfg.flows, Flows::default());
    }
}
