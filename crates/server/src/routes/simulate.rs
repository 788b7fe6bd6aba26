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

use crate::error::AppError;
use crate::state::AppState;
use axum::body::{Body, Bytes, HttpBody};
use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use axum::http::{HeaderMap, HeaderValue, header};
use axum::response::Response;
use serde::Deserialize;
use shyway_sim::presets::{self, PresetOptions};
use shyway_sim::{Limits, Model, Scenario, SimError};
use std::pin::Pin;
use std::time::Duration;

/// Default picture size, pixels.
pub const DEFAULT_PNG_SIZE: (u32, u32) = (900, 600);
/// Largest picture side, pixels.
pub const MAX_PNG_SIDE: u32 = 4000;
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

/// Query of `GET /simulate`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PresetQuery {
    /// Preset name, one of [`presets::NAMES`].
    pub preset: Option<String>,
    /// PMD kind: `type1` or `type2` (default `type2`).
    pub pmd_type: Option<String>,
    /// `paper` (default) or `pysocialforce`.
    pub model: Option<String>,
    /// Placement seed (default 1).
    pub seed: Option<u64>,
    /// `LAT,LON` of the local origin.
    pub anchor: Option<String>,
    /// Add `local_xy` to each trajectory.
    pub include_local: Option<bool>,
    /// Pedestrians in the scene (default: the preset's).
    pub pedestrians: Option<usize>,
    /// PMDs in `gate` and the streets (default: the preset's).
    pub pmds: Option<usize>,
    /// `geojson` (default) or `png`.
    pub format: Option<String>,
    /// PNG width, pixels.
    pub width: Option<u32>,
    /// PNG height, pixels.
    pub height: Option<u32>,
}

/// Query of `POST /simulate`: only the output format; the scenario is the body.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PostQuery {
    /// `geojson` (default) or `png`.
    pub format: Option<String>,
    /// PNG width, pixels.
    pub width: Option<u32>,
    /// PNG height, pixels.
    pub height: Option<u32>,
}

fn query<T>(q: std::result::Result<Query<T>, QueryRejection>) -> Result<T, AppError> {
    q.map(|Query(t)| t)
        .map_err(|e| AppError::InvalidQuery(e.body_text()))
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
    if !png {
        if width.is_some() || height.is_some() {
            return Err(AppError::InvalidQuery(
                "width and height apply to format=png only".into(),
            ));
        }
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
        let model = q.model.as_deref().map_or(Ok(Model::Paper), parse_model)?;
        let anchor = q.anchor.as_deref().map(parse_anchor).transpose()?;
        // Bound the crowd before placing it (placement is quadratic in the crowd).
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
        Format::GeoJson => (
            serde_json::to_vec(&out.to_geojson()).map_err(|e| AppError::Internal(e.to_string()))?,
            "application/geo+json",
        ),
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
pub async fn get_simulate(
    State(state): State<AppState>,
    q: std::result::Result<Query<PresetQuery>, QueryRejection>,
) -> Result<Response, SimulateError> {
    preset_response(state, query(q)?, false).await
}

/// `GET /simulate.png?preset=...`.
pub async fn get_simulate_png(
    State(state): State<AppState>,
    q: std::result::Result<Query<PresetQuery>, QueryRejection>,
) -> Result<Response, SimulateError> {
    preset_response(state, query(q)?, true).await
}

fn is_json(headers: &HeaderMap) -> bool {
    let Some(ct) = headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
    else {
        return false;
    };
    let essence = ct
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_ascii_lowercase();
    essence == "application/json"
        || (essence.starts_with("application/") && essence.ends_with("+json"))
}

/// Reads at most `max` bytes of body; more is a 413.
async fn read_body(headers: &HeaderMap, body: Body, max: usize) -> Result<Bytes, AppError> {
    let too_large =
        || AppError::PayloadTooLarge(format!("the request body is larger than {max} bytes"));
    let declared = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    if declared.is_some_and(|n| n > max as u64) {
        return Err(too_large());
    }
    let mut body = body;
    let mut buf: Vec<u8> = Vec::new();
    while let Some(frame) = std::future::poll_fn(|cx| Pin::new(&mut body).poll_frame(cx)).await {
        let frame = frame.map_err(|e| {
            // The body limit layer's own error: the same 413 as a body counted here.
            let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(&e);
            while let Some(c) = cause {
                if c.is::<http_body_util::LengthLimitError>() {
                    return too_large();
                }
                cause = c.source();
            }
            AppError::InvalidQuery(format!("could not read the request body: {e}"))
        })?;
        if let Ok(data) = frame.into_data() {
            if buf.len() + data.len() > max {
                return Err(too_large());
            }
            buf.extend_from_slice(&data);
        }
    }
    Ok(Bytes::from(buf))
}

/// Decodes a scenario; syntax errors are `InvalidQuery`, well-formed JSON with wrong content
/// (unknown fields, wrong types, unknown model) is `InvalidValue`.
pub fn parse_scenario(bytes: &[u8]) -> Result<Scenario, AppError> {
    serde_json::from_slice(bytes).map_err(|e| {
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
pub async fn post_simulate(
    State(state): State<AppState>,
    q: std::result::Result<Query<PostQuery>, QueryRejection>,
    headers: HeaderMap,
    body: Body,
) -> Result<Response, SimulateError> {
    let q = query(q)?;
    let format = format_of(q.format.as_deref(), q.width, q.height, false)?;
    if !is_json(&headers) {
        return Err(AppError::UnsupportedMediaType(
            "POST /simulate takes a scenario as Content-Type: application/json".into(),
        ));
    }
    let cfg = &state.config().limits;
    let limits = limits_of(cfg);
    let bytes = read_body(&headers, body, cfg.max_body_bytes).await?;
    off_executor(&state, move |cancel| {
        let s = parse_scenario(&bytes)?;
        run_blocking(&s, &limits, format, cancel)
    })
    .await
}
