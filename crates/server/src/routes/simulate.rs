//! `/simulate`: the shared-space social force simulation (`shyway-sim`) over HTTP.
//!
//! * `POST /simulate` with a scenario JSON, exactly as [`shyway_sim::Scenario`] accepts it
//!   (`Content-Type: application/json`), optional `?format=png&width=W&height=H`.
//! * `GET /simulate?preset=NAME&pmd_type=type1|type2&model=paper|pysocialforce&seed=N`
//!   `&anchor=LAT,LON&include_local=true&pedestrians=N&pmds=N&format=geojson|png`.
//! * `GET /simulate.png?...`: the same as `format=png`.
//!
//! The answer is the GeoJSON FeatureCollection of [`shyway_sim::Outcome::to_geojson`]
//! (`application/geo+json`) or the Fig. 6-style PNG of
//! [`crate::sim_png::trajectories_png`]. Runs go to [`crate::work::Work::run`], bounded by the
//! `[limits]` of the configuration (agents, steps, samples, wall time). Every failure has the
//! JSON shape of [`AppError`]; limits answer 400 with code `TooBig`, as everywhere.

use crate::error::{AppError, ErrorBody};
use crate::routes::body::read_json;
use crate::routes::params::{string_enum, text};
use crate::routes::png::Binary;
use crate::routes::route::{FeatureCollectionType, FeatureType, LineString};
use crate::state::AppState;
use axum::body::Body;
use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use axum::http::{HeaderMap, HeaderValue, header};
use axum::response::Response;
use serde::Deserialize;
use serde::Serialize;
use shyway_sim::presets::{self, PresetOptions};
use shyway_sim::{Limits, Model, Scenario, SimError};
use std::time::Duration;
use utoipa::openapi::schema::ObjectBuilder;
use utoipa::{IntoParams, ToSchema};

/// Default picture size, pixels.
pub const DEFAULT_PNG_SIZE: (u32, u32) = (900, 600);
/// Largest picture side, pixels.
pub const MAX_PNG_SIDE: u32 = 4000;
/// Largest preset seed: 2^53 - 1, exact in any JSON reader.
pub const MAX_SEED: u64 = (1 << 53) - 1;
/// PMD kinds a preset may be asked for.
pub const PMD_TYPES: &[&str] = &["type1", "type2"];

/// A `/simulate` failure: the service's one error type (`TooBig` is 400 here as on every
/// endpoint; 413 is kept for a body over `limits.max_body_bytes`).
pub type SimulateError = AppError;

/// The one mapping of simulation errors to client errors.
pub fn sim_error(e: SimError) -> AppError {
    let msg = e.to_string();
    match e {
        SimError::TooManyAgents { .. }
        | SimError::TooManySteps { .. }
        | SimError::TooManySamples { .. }
        | SimError::WallTimeExceeded { .. } => AppError::TooBig(msg),
        SimError::Cancelled { .. } => AppError::ShuttingDown,
        SimError::NotFinite { .. }
        | SimError::NoAgents
        | SimError::UnknownKind { .. }
        | SimError::BadDt(_)
        | SimError::BadDuration(_)
        | SimError::OutOfRange { .. }
        | SimError::TooManyKinds(_)
        | SimError::BadType { .. }
        | SimError::UnknownPreset(_) => AppError::InvalidValue(msg),
    }
}

/// The simulation bounds of the service configuration.
pub fn limits_of(l: &crate::config::Limits) -> Limits {
    // request_timeout_s also bounds the request: a run never outlives it by much.
    let wall = l.max_wall_time_s.min(l.request_timeout_s);
    Limits {
        max_agents: l.max_agents,
        max_steps: l.max_steps,
        max_samples: l.max_samples,
        max_wall_time: Duration::try_from_secs_f64(wall).unwrap_or(Duration::from_secs(10)),
    }
}

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// GeoJSON FeatureCollection.
    GeoJson,
    /// PNG picture of the given size.
    Png(u32, u32),
}

/// Query of `GET /simulate` and `GET /simulate.png`.
#[derive(Debug, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct PresetQuery {
    /// Preset name, one of [`presets::NAMES`].
    #[param(required = true, schema_with = preset_names)]
    pub preset: Option<String>,
    /// PMD kind: `type1` or `type2` (default `type2`).
    #[param(schema_with = pmd_types)]
    pub pmd_type: Option<String>,
    /// `paper` (default) or `pysocialforce`.
    #[param(schema_with = models)]
    pub model: Option<String>,
    /// Placement seed (default 1), at most 2^53 - 1 (exact in any JSON reader).
    #[param(maximum = 9007199254740991_u64)]
    pub seed: Option<u64>,
    /// `LAT,LON` of the local origin (latitude within ±89).
    #[param(schema_with = anchor_schema)]
    pub anchor: Option<String>,
    /// Add `local_xy` to each trajectory.
    pub include_local: Option<bool>,
    /// Pedestrians in the scene (default: the preset's; at most the published maximum,
    /// which follows from `limits.max_samples` and `limits.max_agents`).
    #[param(value_type = Option<u32>)]
    pub pedestrians: Option<usize>,
    /// PMDs in `gate` and the streets (default: the preset's; the same maximum).
    #[param(value_type = Option<u32>)]
    pub pmds: Option<usize>,
    /// `geojson` (default; also `json`) or `png` (`/simulate.png`: `png` only).
    #[param(schema_with = formats)]
    pub format: Option<String>,
    /// PNG width, pixels, 100-4000 (default 900; applies to `format=png` only).
    #[param(minimum = 100, maximum = 4000)]
    pub width: Option<u32>,
    /// PNG height, pixels, 100-4000 (default 600; applies to `format=png` only).
    #[param(minimum = 100, maximum = 4000)]
    pub height: Option<u32>,
}

/// Query of `POST /simulate`: only the output format; the scenario is the body.
#[derive(Debug, Default, Deserialize, IntoParams)]
#[serde(deny_unknown_fields)]
#[into_params(parameter_in = Query)]
pub struct PostQuery {
    /// `geojson` (default; also `json`) or `png`.
    #[param(schema_with = formats)]
    pub format: Option<String>,
    /// PNG width, pixels, 100-4000 (default 900; applies to `format=png` only).
    #[param(minimum = 100, maximum = 4000)]
    pub width: Option<u32>,
    /// PNG height, pixels, 100-4000 (default 600; applies to `format=png` only).
    #[param(minimum = 100, maximum = 4000)]
    pub height: Option<u32>,
}

fn preset_names() -> ObjectBuilder {
    string_enum(presets::NAMES)
        .examples([serde_json::Value::from("five_with_group")])
        .description(Some("The preset scenario."))
}

fn pmd_types() -> ObjectBuilder {
    string_enum(PMD_TYPES).description(Some("PMD kind: `type1` or `type2` (default)."))
}

fn models() -> ObjectBuilder {
    string_enum(&["paper", "pysocialforce"])
        .description(Some("Force model: `paper` (default) or `pysocialforce`."))
}

fn formats() -> ObjectBuilder {
    string_enum(&["geojson", "json", "png"])
        .description(Some("`geojson` (default; also `json`) or `png`."))
}

fn anchor_schema() -> ObjectBuilder {
    text(
        r"^-?0*(89(\.0+)?|([1-7]?[0-9]|8[0-8])(\.[0-9]+)?),-?0*(180(\.0+)?|(1[0-7][0-9]|[1-9]?[0-9])(\.[0-9]+)?)$",
    )
    .description(Some(
        "`LAT,LON` of the scene's local origin (latitude within ±89); output in `[lon, lat]`.",
    ))
}

/// The longest preset: 300 s at the paper model's 0.1 s step.
const LONGEST_PRESET_STEPS: u64 = 3000;

/// The most pedestrians, and the most PMDs, a preset request may add: what keeps the
/// largest preset within `max_agents` and `max_samples` (a few agents of the preset's own
/// left over). The document publishes it as the parameters' maximum.
pub fn crowd_cap(limits: &Limits) -> usize {
    let by_samples = limits.max_samples / (LONGEST_PRESET_STEPS + 1);
    (by_samples.min(limits.max_agents as u64) as usize / 2).saturating_sub(8)
}

fn query<T>(q: std::result::Result<Query<T>, QueryRejection>) -> Result<T, AppError> {
    q.map(|Query(t)| t)
        .map_err(|e| AppError::InvalidQuery(e.body_text()))
}

/// `"trajectory"`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TrajectoryFeature {
    /// The only value.
    Trajectory,
}

/// `"obstacle"`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ObstacleFeature {
    /// The only value.
    Obstacle,
}

/// `"section"`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum SectionFeature {
    /// The only value.
    Section,
}

/// An agent's trajectory.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryProperties {
    /// `trajectory`.
    pub feature: TrajectoryFeature,
    /// The agent's index in the scenario.
    pub agent: usize,
    /// Its kind (`pedestrian`, `type1`, `type2` or a scenario's own).
    pub kind: String,
    /// Whether the kind is a PMD.
    pub is_pmd: bool,
    /// Its group.
    pub group: Option<u32>,
    /// Time of each position, s.
    pub times: Vec<f64>,
    /// When it reached its goal, s.
    pub arrival_s: Option<f64>,
    /// Positions in local metres (with `include_local`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub local_xy: Option<Vec<[f64; 2]>>,
}

/// An obstacle (wall segment).
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ObstacleProperties {
    /// `obstacle`.
    pub feature: ObstacleFeature,
    /// Its index in the scenario.
    pub obstacle: usize,
    /// `[x1, y1, x2, y2]`, local metres.
    pub local: [f64; 4],
}

/// The marked section (gate or street cross-section).
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SectionProperties {
    /// `section`.
    pub feature: SectionFeature,
    /// `[x1, y1, x2, y2]`, local metres.
    pub local: [f64; 4],
    /// Half-depth of the density rectangle, m.
    pub depth_m: f64,
}

/// What a feature of a simulation is.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(untagged)]
pub enum SimProperties {
    /// A trajectory.
    Trajectory(TrajectoryProperties),
    /// An obstacle.
    Obstacle(ObstacleProperties),
    /// The section.
    Section(SectionProperties),
}

/// A feature of a simulation: a LineString with its properties.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SimFeature {
    /// `Feature`.
    #[serde(rename = "type")]
    pub kind: FeatureType,
    /// `[lon, lat]` with an anchor, else local `[x, y]` metres.
    pub geometry: LineString,
    /// What it is.
    pub properties: SimProperties,
}

/// The run's settings and metrics.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SimMeta {
    /// `paper` or `pysocialforce`.
    #[schema(schema_with = models)]
    pub model: String,
    /// Time step, s.
    pub dt_s: f64,
    /// What the coordinates are: `{"coordinates": "lon_lat_wgs84", "anchor_lat_lon",
    /// "projection"}` or `{"coordinates": "local_metres", "note"}`.
    #[schema(value_type = Object)]
    pub crs: serde_json::Value,
    /// Neighbour search: `{"mode": "exact"}` or `{"mode": "grid", "cutoff_m"}`.
    #[schema(value_type = Object)]
    pub neighbours: serde_json::Value,
    /// Body contact: `{"model": "helbing_farkas_vicsek_2000", "body_k_kg_per_s2",
    /// "friction_kappa_kg_per_m_s", "mass_kg", "substep_s", "project_above_m", "note"}`
    /// (`paper`) or `{"model": "none", "note"}` (`pysocialforce`).
    #[schema(value_type = Object)]
    pub contact: serde_json::Value,
    /// `shyway_sim::Metrics`: arrivals, end times, time below the shy distance, stopped
    /// time, closest approaches, body overlap (`overlap`), section flow and density, spacing and per-agent metrics.
    #[schema(value_type = Object)]
    pub metrics: serde_json::Value,
}

/// `/simulate`: trajectories, obstacles and the section as GeoJSON, with metrics.
#[derive(Debug, Clone, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SimCollection {
    /// `FeatureCollection`.
    #[serde(rename = "type")]
    pub kind: FeatureCollectionType,
    /// One trajectory per agent, then the obstacles and the section.
    pub features: Vec<SimFeature>,
    /// Settings and metrics.
    pub meta: SimMeta,
}

fn format_of(
    format: Option<&str>,
    width: Option<u32>,
    height: Option<u32>,
    png_path: bool,
) -> Result<Format, AppError> {
    let png = match (format, png_path) {
        (None, p) => p,
        (Some("png"), _) => true,
        (Some("geojson" | "json"), false) => false,
        (Some(f), true) => {
            return Err(AppError::InvalidValue(format!(
                "format {f:?} on /simulate.png: only png"
            )));
        }
        (Some(f), false) => {
            return Err(AppError::InvalidValue(format!(
                "format must be geojson or png, got {f:?}"
            )));
        }
    };
    // Checked whatever the format, used for PNG only.
    for (name, v) in [("width", width), ("height", height)] {
        if let Some(v) = v
            && !(100..=MAX_PNG_SIDE).contains(&v)
        {
            return Err(AppError::InvalidValue(format!(
                "{name} must be in [100, {MAX_PNG_SIDE}] pixels, got {v}"
            )));
        }
    }
    if !png {
        return Ok(Format::GeoJson);
    }
    let (w, h) = (
        width.unwrap_or(DEFAULT_PNG_SIZE.0),
        height.unwrap_or(DEFAULT_PNG_SIZE.1),
    );
    for (name, v) in [("width", w), ("height", h)] {
        if !(100..=MAX_PNG_SIDE).contains(&v) {
            return Err(AppError::InvalidValue(format!(
                "{name} must be in [100, {MAX_PNG_SIDE}] pixels, got {v}"
            )));
        }
    }
    Ok(Format::Png(w, h))
}

/// Parses `LAT,LON`.
pub fn parse_anchor(s: &str) -> Result<[f64; 2], AppError> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let nums: Option<Vec<f64>> = match parts.as_slice() {
        [a, b] => a.parse().ok().zip(b.parse().ok()).map(|(a, b)| vec![a, b]),
        _ => None,
    };
    let Some(v) = nums else {
        return Err(AppError::InvalidQuery(format!(
            "anchor must be LAT,LON in degrees, got {s:?}"
        )));
    };
    let (lat, lon) = (v[0], v[1]);
    if !(lat.is_finite() && (-89.0..=89.0).contains(&lat)) {
        return Err(AppError::InvalidValue(format!(
            "anchor latitude must be in [-89, 89], got {}",
            parts[0]
        )));
    }
    if !(lon.is_finite() && (-180.0..=180.0).contains(&lon)) {
        return Err(AppError::InvalidValue(format!(
            "anchor longitude must be in [-180, 180], got {}",
            parts[1]
        )));
    }
    Ok([lat, lon])
}

/// Parses a model name.
pub fn parse_model(s: &str) -> Result<Model, AppError> {
    match s {
        "paper" => Ok(Model::Paper),
        "pysocialforce" => Ok(Model::Pysocialforce),
        other => Err(AppError::InvalidValue(format!(
            "model must be paper or pysocialforce, got {other:?}"
        ))),
    }
}

/// What a preset request asks to run, checked, before anything is built.
#[derive(Debug, Clone)]
pub struct PresetRequest {
    /// Preset name.
    pub name: String,
    /// PMD kind.
    pub pmd_type: String,
    /// Options.
    pub options: PresetOptions,
    /// Anchor.
    pub anchor: Option<[f64; 2]>,
    /// Include local samples.
    pub include_local: bool,
}

impl PresetRequest {
    /// Checks a `GET /simulate` query (without the format).
    pub fn from_query(q: &PresetQuery, limits: &Limits) -> Result<Self, AppError> {
        let name = q.preset.clone().ok_or_else(|| {
            AppError::InvalidQuery(format!(
                "preset is required (one of {}); POST a scenario for anything else",
                presets::NAMES.join(", ")
            ))
        })?;
        if !presets::NAMES.contains(&name.as_str()) {
            return Err(sim_error(SimError::UnknownPreset(name)));
        }
        let pmd_type = q.pmd_type.clone().unwrap_or_else(|| "type2".into());
        if !PMD_TYPES.contains(&pmd_type.as_str()) {
            return Err(AppError::InvalidValue(format!(
                "pmd_type must be type1 or type2, got {pmd_type:?}"
            )));
        }
        if let Some(seed) = q.seed
            && seed > MAX_SEED
        {
            return Err(AppError::InvalidValue(format!(
                "seed must be at most {MAX_SEED} (2^53 - 1), got {seed}"
            )));
        }
        let model = q.model.as_deref().map_or(Ok(Model::Paper), parse_model)?;
        let anchor = q.anchor.as_deref().map(parse_anchor).transpose()?;
        // Bound the crowd before placing it (placement is quadratic in the crowd).
        let cap = crowd_cap(limits);
        for (name, n) in [("pedestrians", q.pedestrians), ("pmds", q.pmds)] {
            if let Some(n) = n
                && n > cap
            {
                return Err(AppError::TooBig(format!(
                    "{name} = {n}: at most {cap} (limits.max_samples and limits.max_agents)"
                )));
            }
        }
        let extra = q
            .pedestrians
            .unwrap_or(0)
            .saturating_add(q.pmds.unwrap_or(0));
        if extra > limits.max_agents {
            return Err(sim_error(SimError::TooManyAgents {
                n: extra,
                max: limits.max_agents,
            }));
        }
        Ok(PresetRequest {
            name,
            pmd_type,
            options: PresetOptions {
                pedestrians: q.pedestrians,
                pmds: q.pmds,
                seed: q.seed.unwrap_or(1),
                model,
            },
            anchor,
            include_local: q.include_local.unwrap_or(false),
        })
    }

    /// The scenario.
    pub fn build(&self) -> Result<Scenario, SimError> {
        let mut s = presets::build_with(&self.name, &self.pmd_type, &self.options)?;
        s.anchor = self.anchor;
        s.include_local = self.include_local;
        Ok(s)
    }
}

/// Runs a scenario and renders the answer; blocking, call off the executor.
pub fn run_blocking(
    s: &Scenario,
    limits: &Limits,
    format: Format,
    cancel: &shyway_core::Cancel,
) -> Result<Response, AppError> {
    let out = shyway_sim::run_until(s, limits, cancel).map_err(sim_error)?;
    crate::metrics::sim_steps(out.steps);
    let (bytes, content_type) = match format {
        Format::GeoJson => {
            // Through the documented type: an answer that does not fit it is a bug.
            let typed: SimCollection = serde_json::from_value(out.to_geojson())
                .map_err(|e| AppError::Internal(format!("simulation GeoJSON: {e}")))?;
            (
                serde_json::to_vec(&typed).map_err(|e| AppError::Internal(e.to_string()))?,
                "application/geo+json",
            )
        }
        Format::Png(w, h) => (crate::sim_png::trajectories_png(&out, w, h), "image/png"),
    };
    let mut r = Response::new(Body::from(bytes));
    r.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    Ok(r)
}

async fn off_executor<F>(state: &AppState, f: F) -> Result<Response, SimulateError>
where
    F: FnOnce(&shyway_core::Cancel) -> Result<Response, AppError> + Send + 'static,
{
    state.work().run("simulation", f).await
}

async fn preset_response(
    state: AppState,
    q: PresetQuery,
    png_path: bool,
) -> Result<Response, SimulateError> {
    let limits = limits_of(&state.config().limits);
    let format = format_of(q.format.as_deref(), q.width, q.height, png_path)?;
    let req = PresetRequest::from_query(&q, &limits)?;
    off_executor(&state, move |cancel| {
        let s = req.build().map_err(sim_error)?;
        run_blocking(&s, &limits, format, cancel)
    })
    .await
}

/// `GET /simulate?preset=...`.
#[utoipa::path(get, path = "/simulate", tag = "simulation",
    summary = "Run a preset scenario: trajectories (GeoJSON) and metrics, or a PNG",
    params(PresetQuery),
    responses(
        (status = 200, description = "Trajectories and metrics", content(
            (SimCollection = "application/geo+json"),
            (Binary = "image/png"),
        )),
        (status = 304, description = "Unchanged (If-None-Match)"),
        (status = 400, description = "Unknown preset, out-of-range value or over the limits", body = ErrorBody),
        (status = 503, description = "Overloaded, timed out or shutting down; see Retry-After", body = ErrorBody),
    ))]
pub async fn get_simulate(
    State(state): State<AppState>,
    q: std::result::Result<Query<PresetQuery>, QueryRejection>,
) -> Result<Response, SimulateError> {
    preset_response(state, query(q)?, false).await
}

/// `GET /simulate.png?preset=...`.
#[utoipa::path(get, path = "/simulate.png", tag = "simulation",
    summary = "A preset scenario's trajectories as a PNG",
    params(PresetQuery),
    responses(
        (status = 200, description = "The figure", content_type = "image/png", body = Binary),
        (status = 304, description = "Unchanged (If-None-Match)"),
        (status = 400, description = "Unknown preset, out-of-range value or over the limits", body = ErrorBody),
        (status = 503, description = "Overloaded, timed out or shutting down; see Retry-After", body = ErrorBody),
    ))]
pub async fn get_simulate_png(
    State(state): State<AppState>,
    q: std::result::Result<Query<PresetQuery>, QueryRejection>,
) -> Result<Response, SimulateError> {
    preset_response(state, query(q)?, true).await
}

/// Decodes a scenario; syntax errors are `InvalidQuery`, well-formed JSON with wrong content
/// (unknown fields, wrong types, unknown model) is `InvalidValue`.
pub fn parse_scenario(bytes: &[u8]) -> Result<Scenario, AppError> {
    serde_json::from_slice::<ScenarioBody>(bytes)
        .map(|b| b.0)
        .map_err(|e| {
            use serde_json::error::Category;
            match e.classify() {
                Category::Data => AppError::InvalidValue(format!("invalid scenario: {e}")),
                Category::Syntax | Category::Eof | Category::Io => {
                    AppError::InvalidQuery(format!("the body is not valid JSON: {e}"))
                }
            }
        })
}

/// `POST /simulate` with a scenario body.
#[utoipa::path(post, path = "/simulate", tag = "simulation",
    summary = "Run a scenario given as JSON",
    params(PostQuery),
    request_body(content = ScenarioBody, content_type = "application/json"),
    responses(
        (status = 200, description = "Trajectories and metrics", content(
            (SimCollection = "application/geo+json"),
            (Binary = "image/png"),
        )),
        (status = 400, description = "Malformed, invalid or too large scenario", body = ErrorBody),
        (status = 413, description = "Body over the limit", body = ErrorBody),
        (status = 415, description = "Not application/json", body = ErrorBody),
        (status = 503, description = "Overloaded, timed out or shutting down; see Retry-After", body = ErrorBody),
    ))]
pub async fn post_simulate(
    State(state): State<AppState>,
    q: std::result::Result<Query<PostQuery>, QueryRejection>,
    headers: HeaderMap,
    body: Body,
) -> Result<Response, SimulateError> {
    let q = query(q)?;
    let format = format_of(q.format.as_deref(), q.width, q.height, false)?;
    let cfg = &state.config().limits;
    let limits = limits_of(cfg);
    let bytes = read_json(&headers, body, cfg.max_body_bytes).await?;
    off_executor(&state, move |cancel| {
        let s = parse_scenario(&bytes)?;
        run_blocking(&s, &limits, format, cancel)
    })
    .await
}

/// The body of `POST /simulate`: a [`Scenario`], exactly as `shyway-sim` reads it.
#[derive(Debug, Clone, Deserialize)]
#[serde(transparent)]
pub struct ScenarioBody(pub Scenario);

impl utoipa::PartialSchema for ScenarioBody {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        let xy = serde_json::json!({"type": "array", "items": {"type": "number", "minimum": -1.0e6, "maximum": 1.0e6}, "minItems": 2, "maxItems": 2});
        let line = serde_json::json!({"type": "array", "items": {"type": "number", "minimum": -1.0e6, "maximum": 1.0e6}, "minItems": 4, "maxItems": 4});
        let doc = serde_json::json!({
            "type": "object",
            "description": "A scenario (`shyway_sim::Scenario`): agents in local metres, walls, model, step and duration. Unknown fields are rejected; `steps` and `max_time_s` exclude each other; agents x (steps + 1) is bounded by `limits.max_samples`.",
            "additionalProperties": false,
            "required": ["agents"],
            "properties": {
                "agents": {"type": "array", "minItems": 1, "items": {
                    "type": "object", "additionalProperties": false, "required": ["position", "goal"],
                    "properties": {
                        "position": xy, "goal": xy,
                        "velocity": {"type": "array", "items": {"type": "number", "minimum": -100.0, "maximum": 100.0}, "minItems": 2, "maxItems": 2},
                        "kind": {"type": "string", "enum": ["pedestrian", "type1", "type2"], "description": "Or a name from `types`."},
                        "group": {"type": ["integer", "null"], "minimum": 0, "maximum": 4294967295_u64},
                        "tau": {"type": ["number", "null"], "minimum": 0.01, "maximum": 100.0},
                        "desired_speed": {"type": ["number", "null"], "minimum": 0.0, "maximum": 50.0},
                        "waypoints": {"type": "array", "items": xy, "maxItems": 1000},
                        "gate": {"type": ["array", "null"], "items": {"type": "number", "minimum": -1.0e6, "maximum": 1.0e6}, "minItems": 4, "maxItems": 4, "description": "`paper` model only: a line `[x1, y1, x2, y2]` (an exit) the agent passes first, steering to its nearest point (shortened by the body radius) until it has crossed it."}
                    }
                }},
                "obstacles": {"type": "array", "items": line},
                "obstacle_order": {"type": "string", "enum": ["x1y1x2y2", "x1x2y1y2"]},
                "model": {"type": "string", "enum": ["paper", "pysocialforce"]},
                "dt": {"type": ["number", "null"], "exclusiveMinimum": 0.0, "maximum": 10.0},
                "steps": {"type": ["integer", "null"], "minimum": 1},
                "max_time_s": {"type": ["number", "null"], "exclusiveMinimum": 0.0},
                "seed": {"type": "integer", "minimum": 0, "maximum": 18446744073709551615_u64},
                "anchor": {"type": ["array", "null"], "items": {"type": "number"}, "prefixItems": [{"type": "number", "minimum": -89.0, "maximum": 89.0}, {"type": "number", "minimum": -180.0, "maximum": 180.0}], "minItems": 2, "maxItems": 2},
                "include_local": {"type": "boolean"},
                "section": {"type": ["object", "null"], "additionalProperties": false, "required": ["line"], "properties": {"line": line, "depth_m": {"type": "number", "minimum": 0.0, "maximum": 1.0e4}}},
                "shy_distance_m": {"type": ["number", "null"], "minimum": 0.0, "maximum": 100.0},
                "types": {"type": "object", "maxProperties": 0, "description": "Extra or overriding agent kinds (`shyway_sim::AgentType`: desired_speed, radius, max_speed_factor, factors, is_pmd); not described further here."},
                "neighbours": {"type": "object", "additionalProperties": false, "properties": {"mode": {"type": "string", "enum": ["auto", "grid", "exact"]}, "cutoff_m": {"type": "number", "minimum": 0.5, "maximum": 1000.0}}},
                "leave_on_arrival": {"type": ["boolean", "null"]},
                "arrival_radius_m": {"type": ["number", "null"], "minimum": 0.0, "maximum": 1000.0},
                "stop_speed_mps": {"type": ["number", "null"], "minimum": 0.0, "maximum": 100.0},
                "stop_when_arrived": {"type": ["boolean", "null"]},
                "noise": {"type": "number", "minimum": 0.0, "maximum": 100.0},
                "anisotropy": {"type": ["number", "null"], "minimum": 0.0, "maximum": 1.0, "description": "`paper` model only, off when absent (as in the presets): agent-agent forces weighted by `lambda + (1 - lambda) (1 + cos phi) / 2` (Helbing & Johansson 2009), see docs/simulation-validation.md."},
                "body_friction": {"type": ["boolean", "null"], "description": "`paper` model only, on when absent: Helbing, Farkas & Vicsek's sliding friction in body contact; `false` keeps compression and the overlap projection (the bottleneck validation's setting, docs/simulation-validation.md)."}
            },
            "example": {"agents": [{"position": [0, 0], "velocity": [1, 0], "goal": [10, 0], "kind": "type1"}], "obstacles": [[5, 1, 5, 3]], "max_time_s": 30}
        });
        utoipa::openapi::RefOr::T(
            serde_json::from_value(doc).expect("the scenario schema is a schema"),
        )
    }
}

impl ToSchema for ScenarioBody {}
