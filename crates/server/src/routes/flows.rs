//! `POST /flows`, `GET /flows/{id}`, `DELETE /flows/{id}`: origin-destination batches as
//! background jobs, with edge flows of the social and shortest routes and an optional
//! what-if comparison.
//!
//! A batch can take minutes, so `POST` answers `202 Accepted` with a `Location`; the client
//! polls `GET` for progress and, when done, the result. Small batches (`wait: true`, up to
//! `flows.sync_max_pairs` pairs) answer at once. Jobs live in memory ([`crate::jobs`]).

use crate::error::{AppError, ErrorBody, Result};
use crate::jobs::{JobState, JobView};
use crate::routes::body::read_json;
use crate::routes::params::{HazardQuery, Params};
use crate::service::route::profile_graph;
use crate::state::AppState;
use axum::Json;
use axum::body::Body;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use shyway_core::flows::export::{comparison_geojson, to_geojson};
use shyway_core::flows::od::{read_csv, read_geojson, sample_od};
use shyway_core::flows::{
    FlowComparison, FlowOptions, FlowResult, FlowScenario, OdPair, OdSet, RowError,
    run_scenarios_until,
};
use shyway_core::zones::{ZoneSource, Zones};
use shyway_core::{BcMode, Cancel, HazardParams, StreetGraph};
use std::sync::Arc;
use utoipa::ToSchema;

/// "Sample N pairs A-B km apart", as `shyway evaluate` does.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SampleSpec {
    /// Pairs to sample (1 to `flows.max_pairs`).
    #[schema(minimum = 1)]
    pub pairs: u64,
    /// Smallest straight-line distance, km (default 2).
    #[serde(default)]
    pub min_km: Option<f64>,
    /// Largest straight-line distance, km (default 5).
    #[serde(default)]
    pub max_km: Option<f64>,
    /// Seed (default 1).
    #[serde(default)]
    pub seed: Option<u64>,
}

/// Scenario B of a what-if comparison: other zones and/or another preset.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CompareSpec {
    /// Zones of scenario B (a FeatureCollection like `zones`); default: scenario A's.
    #[serde(default)]
    #[schema(value_type = Option<Object>)]
    pub zones: Option<Value>,
    /// Hyperparameter preset of scenario B; default: scenario A's parameters.
    #[serde(default)]
    pub preset: Option<String>,
}

/// The body of `POST /flows`: an OD set (`od` or `sample`), the scenario, an optional
/// comparison scenario.
#[derive(Debug, Clone, Default, Deserialize, ToSchema)]
pub struct FlowsBody {
    /// The pairs: CSV text (`from_lat,from_lon,to_lat,to_lon[,trips][,id]`) or a GeoJSON
    /// FeatureCollection of LineStrings (first point origin, last destination) or of Points
    /// with `role` = `origin`/`destination` and a shared `pair` id; optional `trips`.
    #[serde(default)]
    #[schema(schema_with = od_schema)]
    pub od: Option<Value>,
    /// Or sample pairs.
    #[serde(default)]
    pub sample: Option<SampleSpec>,
    /// Profile (default `type2`).
    #[serde(default)]
    pub profile: Option<String>,
    /// Zones of scenario A (default: the city's).
    #[serde(default)]
    #[schema(value_type = Option<Object>)]
    pub zones: Option<Value>,
    /// Scenario B.
    #[serde(default)]
    pub compare: Option<CompareSpec>,
    /// Answer with the result at once (only up to `flows.sync_max_pairs` pairs).
    #[serde(default)]
    pub wait: Option<bool>,
    /// Betweenness estimated from this percent of the exact computation's source groups
    /// (1-100; default 100, exact): about that share of the time, routes a little
    /// different (docs/flows.md measures how much).
    #[serde(default)]
    #[schema(minimum = 1, maximum = 100)]
    pub bc_percent: Option<u32>,
    /// Hazard hyperparameters of scenario A.
    #[serde(flatten)]
    pub hazard: HazardQuery,
}

/// `od`: CSV text or a GeoJSON FeatureCollection.
fn od_schema() -> utoipa::openapi::schema::Schema {
    let doc = serde_json::json!({
        "oneOf": [
            {"type": "string", "description": "CSV with a header: from_lat,from_lon,to_lat,to_lon[,trips][,id]"},
            {"type": "object", "required": ["type", "features"], "properties": {
                "type": {"type": "string", "enum": ["FeatureCollection"]},
                "features": {"type": "array", "items": {"type": "object"}}
            }}
        ]
    });
    serde_json::from_value(doc).expect("a schema")
}

/// One scenario of a batch.
#[derive(Debug, Clone)]
struct Scenario {
    params: HazardParams,
    zones: Arc<Zones>,
}

/// A checked batch.
#[derive(Debug, Clone)]
struct Batch {
    graph: Arc<StreetGraph>,
    pairs: Vec<OdPair>,
    bad_rows: Vec<RowError>,
    a: Scenario,
    b: Option<Scenario>,
    options: FlowOptions,
}

/// What a done job holds.
#[derive(Debug)]
pub struct FlowsOutcome {
    a: FlowResult,
    b: Option<FlowResult>,
    bad_rows: Vec<RowError>,
    graph: Arc<StreetGraph>,
    zones: [Arc<Zones>; 2],
}

fn zones_of(state: &AppState, v: Option<Value>, what: &str) -> Result<Arc<Zones>> {
    match v {
        None | Some(Value::Null) => Ok(Arc::clone(&state.city().zones)),
        Some(v) => Ok(Arc::new(
            Zones::from_json(v, ZoneSource::Request)
                .map_err(|e| AppError::InvalidValue(format!("{what}: {e}")))?,
        )),
    }
}

impl Batch {
    fn parse(state: &AppState, body: FlowsBody) -> Result<(Self, bool)> {
        let limits = &state.config().flows;
        let profile = body.profile.unwrap_or_else(|| "type2".into());
        let graph = profile_graph(state, &profile)?;
        let mut params = body.hazard.params()?;
        params.max_detour = state.config().routing.max_detour;
        let (pairs, bad_rows) = match (body.od, body.sample) {
            (Some(_), Some(_)) => {
                return Err(AppError::InvalidQuery(
                    "give either od or sample, not both".into(),
                ));
            }
            (None, None) => {
                return Err(AppError::InvalidQuery(
                    "missing od (CSV text or a GeoJSON FeatureCollection) or sample".into(),
                ));
            }
            (Some(od), None) => {
                let set: OdSet = match od {
                    Value::String(csv) => read_csv(csv.as_bytes()),
                    v @ Value::Object(_) => read_geojson(v.to_string().as_bytes()),
                    _ => {
                        return Err(AppError::InvalidQuery(
                            "od must be CSV text or a GeoJSON FeatureCollection".into(),
                        ));
                    }
                }
                .map_err(|e| AppError::InvalidValue(format!("od: {e}")))?;
                (set.pairs, set.errors)
            }
            (None, Some(s)) => {
                let (min_km, max_km) = (s.min_km.unwrap_or(2.0), s.max_km.unwrap_or(5.0));
                if !(min_km.is_finite()
                    && max_km.is_finite()
                    && 0.0 <= min_km
                    && min_km < max_km
                    && max_km <= 100.0)
                {
                    return Err(AppError::InvalidValue(format!(
                        "sample: need 0 <= min_km < max_km <= 100, got {min_km} and {max_km}"
                    )));
                }
                if s.pairs == 0 || s.pairs > limits.max_pairs as u64 {
                    return Err(AppError::TooBig(format!(
                        "sample.pairs = {}: a batch has 1 to {} pairs (flows.max_pairs)",
                        s.pairs, limits.max_pairs
                    )));
                }
                let pairs = sample_od(
                    &graph,
                    s.pairs as usize,
                    min_km * 1000.0,
                    max_km * 1000.0,
                    s.seed.unwrap_or(1),
                );
                if pairs.is_empty() {
                    return Err(AppError::InvalidValue(format!(
                        "sample: the {profile} network has no two nodes {min_km}-{max_km} km apart; ask for shorter pairs"
                    )));
                }
                (pairs, Vec::new())
            }
        };
        if pairs.len() > limits.max_pairs {
            return Err(AppError::TooBig(format!(
                "{} pairs: a batch has at most {} (flows.max_pairs); split it",
                pairs.len(),
                limits.max_pairs
            )));
        }
        if pairs.is_empty() {
            return Err(AppError::InvalidValue(format!(
                "no usable pair ({} rows rejected{})",
                bad_rows.len(),
                bad_rows
                    .first()
                    .map(|r| format!(", the first: row {}: {}", r.row, r.reason))
                    .unwrap_or_default()
            )));
        }
        let a = Scenario {
            params: params.clone(),
            zones: zones_of(state, body.zones, "zones")?,
        };
        let b = match body.compare {
            None => None,
            Some(c) => {
                let params = match c.preset {
                    None => params,
                    Some(name) => HazardQuery {
                        preset: Some(name),
                        ..HazardQuery::default()
                    }
                    .params()?,
                };
                let zones = match c.zones {
                    None | Some(Value::Null) => Arc::clone(&a.zones),
                    v => zones_of(state, v, "compare.zones")?,
                };
                Some(Scenario { params, zones })
            }
        };
        let wait = body.wait.unwrap_or(false);
        if wait && pairs.len() > limits.sync_max_pairs {
            return Err(AppError::TooBig(format!(
                "wait: true answers at once only up to {} pairs (flows.sync_max_pairs); this batch has {}: submit it without wait and poll",
                limits.sync_max_pairs,
                pairs.len()
            )));
        }
        let bc = match body.bc_percent {
            None => BcMode::Exact,
            Some(p @ 1..=100) => BcMode::from_percent(p, 1),
            Some(p) => {
                return Err(AppError::InvalidValue(format!(
                    "bc_percent must be a whole number in [1, 100], got {p}"
                )));
            }
        };
        let routing = &state.config().routing;
        Ok((
            Batch {
                graph,
                pairs,
                bad_rows,
                a,
                b,
                options: FlowOptions {
                    box_m: routing.box_m,
                    box_snap_m: routing.box_snap_m,
                    box_side_step_m: 0.0,
                    snap_max_m: state.config().snap_max_m,
                    bc,
                    group_by_box: true,
                    shard: None,
                    growth: routing.growth(),
                },
            },
            wait,
        ))
    }

    fn units(&self) -> u64 {
        self.pairs.len() as u64 * if self.b.is_some() { 2 } else { 1 }
    }

    /// Runs both scenarios on `threads` threads; `progress(done, total)` counts pairs.
    fn run(
        self,
        state: &AppState,
        threads: usize,
        cancel: &Cancel,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<FlowsOutcome> {
        let total = self.units();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .thread_name(|i| format!("flows-{i}"))
            .build()
            .map_err(|e| AppError::Internal(format!("flows thread pool: {e}")))?;
        let mut scenarios = vec![FlowScenario {
            zones: &self.a.zones,
            params: &self.a.params,
        }];
        if let Some(b) = &self.b {
            scenarios.push(FlowScenario {
                zones: &b.zones,
                params: &b.params,
            });
        }
        // One pass for A and B: each box's betweenness serves both.
        let mut results = pool
            .install(|| {
                run_scenarios_until(
                    &self.graph,
                    state.bc_cache(),
                    &scenarios,
                    &self.pairs,
                    &self.options,
                    cancel,
                    &|done, _| progress(done as u64, total),
                )
            })
            .map_err(flow_error)?
            .into_iter();
        let a = results
            .next()
            .ok_or_else(|| AppError::Internal("flows: no result for scenario A".into()))?;
        let b = results.next();
        let zb = self
            .b
            .as_ref()
            .map_or_else(|| Arc::clone(&self.a.zones), |s| Arc::clone(&s.zones));
        Ok(FlowsOutcome {
            a,
            b,
            bad_rows: self.bad_rows,
            graph: self.graph,
            zones: [self.a.zones, zb],
        })
    }
}

fn flow_error(e: shyway_core::flows::FlowError) -> AppError {
    use shyway_core::flows::FlowError as E;
    match e {
        E::Cancelled => AppError::ShuttingDown,
        E::Invalid(p) => AppError::InvalidValue(p.to_string()),
        other => AppError::Internal(other.to_string()),
    }
}

/// Progress of a job.
#[derive(Debug, Serialize, ToSchema)]
pub struct JobProgress {
    /// Pairs routed so far (a comparison counts each pair twice).
    pub done: u64,
    /// Pairs to route.
    pub total: u64,
}

/// A row of the OD input that was left out.
#[derive(Debug, Serialize, ToSchema)]
pub struct BadRow {
    /// Row (CSV line from 1, header included) or feature index (from 0).
    pub row: u64,
    /// Why.
    pub reason: String,
}

/// The answer of a done job.
#[derive(Debug, Serialize, ToSchema)]
pub struct FlowsResultBody {
    /// Scenario A: edges with `flow_social`, `flow_shortest`, `delta` (trips), zones with
    /// pass counts per band, `meta.summary` with totals.
    #[schema(value_type = Object)]
    pub flows: Value,
    /// Scenario B, when compared.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Object>)]
    pub compare_flows: Option<Value>,
    /// B minus A: edge flow differences, per-zone pass differences, total exposure
    /// differences in `meta`.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Object>)]
    pub difference: Option<Value>,
    /// Input rows left out, with reasons.
    pub bad_rows: Vec<BadRow>,
    /// Scenario A's pairs without a route, one by one (the counts by reason are in
    /// `flows.meta.summary.failed`).
    pub failed_pairs: Vec<FailedPair>,
    /// Scenario B's, when compared.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compare_failed_pairs: Option<Vec<FailedPair>>,
}

/// A pair of the batch without a route.
#[derive(Debug, Serialize, ToSchema)]
pub struct FailedPair {
    /// Its position in the OD set (from 0).
    pub index: u64,
    /// Its id in the input (a CSV `id` column or a feature's `id`), else its index.
    pub id: String,
    /// Trips it carried.
    pub trips: f64,
    /// The reason code, as counted in `summary.failed` (`too_big`, `no_route`, ...).
    pub reason: String,
    /// The error's text.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
}

fn failed_pairs(r: &shyway_core::flows::FlowResult) -> Vec<FailedPair> {
    r.pairs
        .iter()
        .filter(|p| p.status != "ok")
        .map(|p| FailedPair {
            index: p.index,
            id: p.id.clone(),
            trips: p.trips,
            reason: p.status.clone(),
            detail: p.detail.clone(),
        })
        .collect()
}

/// A job as `POST` and `GET` show it.
#[derive(Debug, Serialize, ToSchema)]
pub struct FlowsJob {
    /// The job id.
    pub id: String,
    /// `queued`, `running`, `done`, `failed` or `cancelled`.
    pub state: JobState,
    /// Pairs done and total.
    pub progress: JobProgress,
    /// Seconds since it was created.
    pub age_s: f64,
    /// Seconds it has computed.
    pub elapsed_s: f64,
    /// Seconds until a finished job is dropped.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub expires_in_s: Option<f64>,
    /// Why a failed job failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<ErrorBody>,
    /// Where to poll.
    pub href: String,
    /// The result, once done.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub result: Option<FlowsResultBody>,
}

fn result_body(o: &FlowsOutcome) -> FlowsResultBody {
    let flows = to_geojson(&o.a, &o.graph, &o.zones[0]);
    let (compare_flows, difference) = match &o.b {
        None => (None, None),
        Some(b) => (
            Some(to_geojson(b, &o.graph, &o.zones[1])),
            Some(comparison_geojson(
                &FlowComparison::new(&o.a, b),
                &o.graph,
                // Zone passes are indexed by B's list (A's when the lists are the same).
                &o.zones[1],
            )),
        ),
    };
    FlowsResultBody {
        flows,
        compare_flows,
        difference,
        failed_pairs: failed_pairs(&o.a),
        compare_failed_pairs: o.b.as_ref().map(failed_pairs),
        bad_rows: o
            .bad_rows
            .iter()
            .map(|r| BadRow {
                row: r.row as u64,
                reason: r.reason.clone(),
            })
            .collect(),
    }
}

fn job_body(v: &JobView<FlowsOutcome>) -> FlowsJob {
    FlowsJob {
        href: format!("/flows/{}", v.id),
        id: v.id.clone(),
        state: v.state,
        progress: JobProgress {
            done: v.progress.0,
            total: v.progress.1,
        },
        age_s: round1(v.age_s),
        elapsed_s: round1(v.elapsed_s),
        expires_in_s: v.expires_in_s.map(round1),
        error: v.error.as_ref().map(|(code, message)| ErrorBody {
            code,
            message: message.clone(),
        }),
        result: v.result.as_deref().map(result_body),
    }
}

fn round1(x: f64) -> f64 {
    (x * 10.0).round() / 10.0
}

/// `POST /flows`.
#[utoipa::path(post, path = "/flows", tag = "flows",
    summary = "Route an origin-destination batch: edge flows of social and shortest routes, optionally under two scenarios",
    request_body(content = FlowsBody, content_type = "application/json"),
    responses(
        (status = 202, description = "Job created; poll the Location", body = FlowsJob),
        (status = 200, description = "Done at once (`wait: true`, a small batch)", body = FlowsJob),
        (status = 400, description = "Malformed body, out-of-range value, or over the limits", body = ErrorBody),
        (status = 413, description = "Body over the limit", body = ErrorBody),
        (status = 415, description = "Not application/json", body = ErrorBody),
        (status = 503, description = "Too many jobs in flight, or shutting down; see Retry-After", body = ErrorBody),
    ))]
pub async fn post_flows(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Body,
) -> Result<Response> {
    let bytes = read_json(&headers, body, state.config().limits.max_body_bytes).await?;
    let value: Value = serde_json::from_slice(&bytes)
        .map_err(|e| AppError::InvalidQuery(format!("malformed JSON: {e}")))?;
    let mut p = Params::from_json(value)?;
    let keys: Vec<String> = [
        "od",
        "sample",
        "profile",
        "zones",
        "compare",
        "wait",
        "bc_percent",
    ]
    .into_iter()
    .map(String::from)
    .chain(
        <HazardQuery as utoipa::IntoParams>::into_params(|| None)
            .into_iter()
            .map(|p| p.name),
    )
    .collect();
    let body: FlowsBody = p.typed_keys(keys.iter().map(String::as_str))?;
    p.finish()?;
    let (batch, wait) = Batch::parse(&state, body)?;
    let threads = state.config().flows.threads;
    if wait {
        let s = state.clone();
        let units = batch.units();
        let outcome = state
            .work()
            .run("flows", move |cancel| {
                batch.run(&s, threads, cancel, &|_, _| {})
            })
            .await?;
        let body = FlowsJob {
            id: String::new(),
            state: JobState::Done,
            progress: JobProgress {
                done: units,
                total: units,
            },
            age_s: 0.0,
            elapsed_s: 0.0,
            expires_in_s: None,
            error: None,
            href: String::new(),
            result: Some(result_body(&outcome)),
        };
        return Ok(Json(body).into_response());
    }
    let s = state.clone();
    let id = state
        .flow_jobs()
        .submit("flows", batch.units(), move |cancel, progress| {
            batch.run(&s, threads, cancel, &|done, total| {
                progress.set(done, total)
            })
        })?;
    let view = state.flow_jobs().get(&id)?;
    let mut response = (StatusCode::ACCEPTED, Json(job_body(&view))).into_response();
    if let Ok(v) = HeaderValue::from_str(&format!("/flows/{id}")) {
        response.headers_mut().insert(header::LOCATION, v);
    }
    Ok(response)
}

/// `GET /flows/{id}`.
#[utoipa::path(get, path = "/flows/{id}", tag = "flows",
    summary = "A batch's state and progress; its result once done",
    params(("id" = String, Path, description = "Job id from POST /flows")),
    responses(
        (status = 200, description = "The job", body = FlowsJob),
        (status = 404, description = "No such job (expired, or the service restarted)", body = ErrorBody),
    ))]
pub async fn get_flows(State(state): State<AppState>, Path(id): Path<String>) -> Result<Response> {
    let view = state.flow_jobs().get(&id)?;
    // A job changes while it runs: a client revalidates every poll (the ETag still saves
    // the body once it is done).
    Ok(([(header::CACHE_CONTROL, "no-cache")], Json(job_body(&view))).into_response())
}
/// `DELETE /flows/{id}`.
#[utoipa::path(delete, path = "/flows/{id}", tag = "flows",
    summary = "Cancel a batch (or drop a finished one)",
    params(("id" = String, Path, description = "Job id from POST /flows")),
    responses(
        (status = 200, description = "Cancelled or dropped", body = FlowsJob),
        (status = 404, description = "No such job", body = ErrorBody),
    ))]
pub async fn delete_flows(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response> {
    let before = state.flow_jobs().get(&id)?;
    state.flow_jobs().cancel(&id)?;
    let mut body = job_body(&before);
    body.state = JobState::Cancelled;
    body.result = None;
    Ok(Json(body).into_response())
}
