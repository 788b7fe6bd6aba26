//! Prometheus metrics: `GET /metrics`, per-route request counts and latencies, and the
//! domain counters handlers call.
//!
//! Built on the `metrics` facade with `metrics-exporter-prometheus`'s recorder, installed once
//! per process (the first [`handle`] call). Without an installed recorder every call here is
//! a cheap no-op, so handlers may call them from tests too.
//!
//! Exported series:
//!
//! | name | type | labels |
//! |---|---|---|
//! | `shyway_http_requests_total` | counter | `method`, `route` (matched path, `unmatched` otherwise), `status` (`2xx`..`5xx`) |
//! | `shyway_http_request_duration_seconds` | histogram | `method`, `route` |
//! | `shyway_http_requests_in_flight` | gauge | |
//! | `shyway_bc_computations_total`, `shyway_bc_computation_seconds` | counter, histogram | |
//! | `shyway_bc_cancelled_total` | counter | (computations stopped because every request that wanted them had gone) |
//! | `shyway_bc_refused_total` | counter | (boxes over `max_box_side_m` / `max_bc_nodes`, refused before any work) |
//! | `shyway_cache_hits_total`, `shyway_cache_misses_total` | counter | `kind` |
//! | `shyway_cache_bytes`, `shyway_cache_entries` | gauge | `kind` (`betweenness`, `tiles`) |
//! | `shyway_jobs_running` | gauge | (CPU-bound jobs holding a work slot) |
//! | `shyway_connections_open`, `shyway_connections_refused_total` | gauge, counter | |
//! | `shyway_simulations_total`, `shyway_sim_steps_total` | counter | |

use axum::extract::{MatchedPath, Request};
use axum::http::{HeaderValue, Method, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use metrics_exporter_prometheus::{Matcher, PrometheusBuilder, PrometheusHandle};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

const REQUESTS: &str = "shyway_http_requests_total";
const DURATION: &str = "shyway_http_request_duration_seconds";
const IN_FLIGHT: &str = "shyway_http_requests_in_flight";
const BC_TOTAL: &str = "shyway_bc_computations_total";
const BC_SECONDS: &str = "shyway_bc_computation_seconds";
const CACHE_HITS: &str = "shyway_cache_hits_total";
const CACHE_MISSES: &str = "shyway_cache_misses_total";
const BC_CANCELLED: &str = "shyway_bc_cancelled_total";
const BC_REFUSED: &str = "shyway_bc_refused_total";
const CACHE_BYTES: &str = "shyway_cache_bytes";
const CACHE_ENTRIES: &str = "shyway_cache_entries";
const JOBS: &str = "shyway_jobs_running";
const CONNECTIONS: &str = "shyway_connections_open";
const CONNECTIONS_REFUSED: &str = "shyway_connections_refused_total";
const SIMULATIONS: &str = "shyway_simulations_total";
const SIM_STEPS: &str = "shyway_sim_steps_total";

/// Latency buckets in seconds: 0.5 ms to 30 s (the default request timeout).
const LATENCY_BUCKETS: &[f64] = &[
    0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0,
];

/// The label of requests no route matched (keeps the label set bounded).
pub const UNMATCHED: &str = "unmatched";

static HANDLE: OnceLock<Option<PrometheusHandle>> = OnceLock::new();

/// The process's Prometheus recorder, installed on first use. `None` if another global
/// recorder was installed first (then `/metrics` answers with an empty body).
pub fn handle() -> Option<&'static PrometheusHandle> {
    HANDLE.get_or_init(install).as_ref()
}

fn install() -> Option<PrometheusHandle> {
    let builder = PrometheusBuilder::new()
        .set_buckets_for_metric(Matcher::Full(DURATION.into()), LATENCY_BUCKETS)
        .ok()?
        .set_buckets_for_metric(Matcher::Full(BC_SECONDS.into()), LATENCY_BUCKETS)
        .ok()?;
    let handle = match builder.install_recorder() {
        Ok(h) => h,
        Err(e) => {
            tracing::warn!(error = %e, "metrics recorder not installed");
            return None;
        }
    };
    describe();
    // Histograms buffer samples until drained; drain them even if nobody scrapes.
    let upkeep = handle.clone();
    let spawned = std::thread::Builder::new()
        .name("metrics-upkeep".into())
        .spawn(move || {
            loop {
                std::thread::sleep(Duration::from_secs(5));
                upkeep.run_upkeep();
            }
        });
    if let Err(e) = spawned {
        tracing::warn!(error = %e, "metrics upkeep thread not started");
    }
    Some(handle)
}

fn describe() {
    use ::metrics::{Unit, describe_counter, describe_gauge, describe_histogram};
    describe_counter!(
        REQUESTS,
        "HTTP requests answered, by route and status class"
    );
    describe_histogram!(
        DURATION,
        Unit::Seconds,
        "Time to the response head, by route"
    );
    describe_gauge!(IN_FLIGHT, "HTTP requests being served");
    describe_counter!(BC_TOTAL, "Sub-network betweenness computations");
    describe_histogram!(
        BC_SECONDS,
        Unit::Seconds,
        "Time per betweenness computation"
    );
    describe_counter!(
        BC_CANCELLED,
        "Betweenness computations stopped because every request that wanted them had gone"
    );
    describe_counter!(
        BC_REFUSED,
        "Boxes refused before any work: over max_box_side_m or max_bc_nodes"
    );
    describe_gauge!(CACHE_BYTES, Unit::Bytes, "Bytes held, by cache");
    describe_gauge!(CACHE_ENTRIES, "Entries held, by cache");
    describe_gauge!(JOBS, "CPU-bound jobs holding a work slot");
    describe_gauge!(CONNECTIONS, "Open client connections");
    describe_counter!(
        CONNECTIONS_REFUSED,
        "Connections closed at once because max_connections were open"
    );
    describe_counter!(CACHE_HITS, "Cache hits, by cache");
    describe_counter!(CACHE_MISSES, "Cache misses, by cache");
    describe_counter!(SIMULATIONS, "Simulations run");
    describe_counter!(SIM_STEPS, "Simulation steps computed");
}

/// What the betweenness cache did (its observer): counts computations, hits, misses,
/// cancellations and refusals, and sets the cache's size gauges.
pub fn bc_event(event: shyway_core::BcEvent, totals: shyway_core::CacheTotals) {
    use shyway_core::BcEvent;
    match event {
        BcEvent::Hit => cache_hit("betweenness"),
        BcEvent::Computed { ms, .. } => {
            cache_miss("betweenness");
            ::metrics::counter!(BC_TOTAL).increment(1);
            ::metrics::histogram!(BC_SECONDS).record(ms / 1000.0);
        }
        BcEvent::Cancelled => ::metrics::counter!(BC_CANCELLED).increment(1),
        BcEvent::Refused => ::metrics::counter!(BC_REFUSED).increment(1),
        BcEvent::Evicted { .. } => {}
    }
    cache_size("betweenness", totals.entries, totals.bytes);
}

/// The cache `kind` holds `entries` entries of `bytes` bytes in all.
pub fn cache_size(kind: &'static str, entries: usize, bytes: usize) {
    ::metrics::gauge!(CACHE_BYTES, "kind" => kind).set(bytes as f64);
    ::metrics::gauge!(CACHE_ENTRIES, "kind" => kind).set(entries as f64);
}

/// `n` CPU-bound jobs hold a work slot now.
pub fn jobs_running(n: usize) {
    ::metrics::gauge!(JOBS).set(n as f64);
}

/// `n` client connections are open now.
pub fn connections_open(n: usize) {
    ::metrics::gauge!(CONNECTIONS).set(n as f64);
}

/// A connection was closed at once: `max_connections` were open.
pub fn connection_refused() {
    ::metrics::counter!(CONNECTIONS_REFUSED).increment(1);
}

/// A lookup in the cache `kind` (for example `"bc"`) was a hit.
pub fn cache_hit(kind: &'static str) {
    ::metrics::counter!(CACHE_HITS, "kind" => kind).increment(1);
}

/// A lookup in the cache `kind` was a miss.
pub fn cache_miss(kind: &'static str) {
    ::metrics::counter!(CACHE_MISSES, "kind" => kind).increment(1);
}

/// One simulation ran `n` steps (call once per simulation).
pub fn sim_steps(n: u64) {
    ::metrics::counter!(SIMULATIONS).increment(1);
    ::metrics::counter!(SIM_STEPS).increment(n);
}

/// `GET /metrics`: the Prometheus text exposition format.
#[utoipa::path(get, path = "/metrics", tag = "service",
    summary = "Prometheus metrics (text exposition format)",
    responses((status = 200, description = "Metrics", content_type = "text/plain", body = String)))]
pub async fn render() -> Response {
    let body = handle().map(|h| h.render()).unwrap_or_default();
    let mut response = body.into_response();
    let headers = response.headers_mut();
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/plain; version=0.0.4; charset=utf-8"),
    );
    headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    response
}

/// The route label of a request: the matched path template, never the raw path.
pub fn route_label(req: &Request) -> String {
    req.extensions()
        .get::<MatchedPath>()
        .map_or_else(|| UNMATCHED.to_string(), |p| p.as_str().to_string())
}

fn method_label(method: &Method) -> &'static str {
    match *method {
        Method::GET => "GET",
        Method::POST => "POST",
        Method::HEAD => "HEAD",
        Method::OPTIONS => "OPTIONS",
        Method::PUT => "PUT",
        Method::DELETE => "DELETE",
        Method::PATCH => "PATCH",
        _ => "other",
    }
}

fn status_class(status: u16) -> &'static str {
    match status / 100 {
        1 => "1xx",
        2 => "2xx",
        3 => "3xx",
        4 => "4xx",
        _ => "5xx",
    }
}

/// Decrements the in-flight gauge even when the client goes away mid-request.
struct InFlight;

impl InFlight {
    fn start() -> Self {
        ::metrics::gauge!(IN_FLIGHT).increment(1.0);
        InFlight
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        ::metrics::gauge!(IN_FLIGHT).decrement(1.0);
    }
}

/// Middleware (`axum::middleware::from_fn(track)`, added with `Router::layer` so that the
/// matched path is known): counts and times every request.
pub async fn track(req: Request, next: Next) -> Response {
    let start = Instant::now();
    let route = route_label(&req);
    let method = method_label(req.method());
    let _guard = InFlight::start();
    let response = next.run(req).await;
    let status = status_class(response.status().as_u16());
    ::metrics::counter!(REQUESTS, "method" => method, "route" => route.clone(), "status" => status)
        .increment(1);
    ::metrics::histogram!(DURATION, "method" => method, "route" => route)
        .record(start.elapsed().as_secs_f64());
    response
}

/// The `tracing` span of one request, carrying the matched route (for `TraceLayer`'s
/// `make_span_with`).
pub fn request_span(req: &Request) -> tracing::Span {
    tracing::info_span!(
        "request",
        method = %req.method(),
        route = %route_label(req),
        uri = %req.uri(),
        version = ?req.version(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_classes() {
        assert_eq!(status_class(200), "2xx");
        assert_eq!(status_class(304), "3xx");
        assert_eq!(status_class(422), "4xx");
        assert_eq!(status_class(503), "5xx");
    }

    #[test]
    fn methods_are_bounded() {
        assert_eq!(method_label(&Method::GET), "GET");
        assert_eq!(method_label(&Method::from_bytes(b"BREW").unwrap()), "other");
    }
}
