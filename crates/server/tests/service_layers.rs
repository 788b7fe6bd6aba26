//! The layers around every route, on the real router in process: `/metrics`, CORS,
//! compression, `ETag` / `Cache-Control`, and the bad-`cors_origins` config error.

mod common;

use axum::body::Body;
use axum::http::{HeaderMap, Request, StatusCode, header};
use shyway_server::config::{Config, Overrides};
use shyway_server::{AppState, city, router};
use std::path::PathBuf;
use std::sync::OnceLock;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn config() -> Config {
    Config::resolve(&Overrides {
        map: Some(repo("tests/fixtures/delhi_ina.osm.pbf")),
        ..Overrides::default()
    })
    .expect("config")
}

fn state_with(cors: &[&str]) -> AppState {
    let mut config = config();
    config.cors_origins = cors.iter().map(|s| s.to_string()).collect();
    let city = city::load(&config).expect("fixture city loads");
    AppState::new(city, config)
}

fn state() -> AppState {
    static S: OnceLock<AppState> = OnceLock::new();
    S.get_or_init(|| state_with(&[])).clone()
}

async fn send(state: AppState, req: Request<Body>) -> (StatusCode, HeaderMap, Vec<u8>) {
    common::call(router(state), req).await
}

fn get(uri: &str) -> Request<Body> {
    Request::get(uri).body(Body::empty()).unwrap()
}

#[tokio::test]
async fn metrics_count_requests_per_matched_route() {
    let s = state();
    assert_eq!(send(s.clone(), get("/health")).await.0, StatusCode::OK);
    assert_eq!(
        send(s.clone(), get("/no/such/thing/123")).await.0,
        StatusCode::NOT_FOUND
    );
    shyway_server::metrics::cache_hit("test");
    shyway_server::metrics::cache_miss("test");
    // The real handlers count what they compute: a hazard layer computes the box's
    // betweenness (through the cache's observer), a simulation its steps.
    let c = s.city().graphs["type1"].bbox().center();
    let bbox = format!(
        "{},{},{},{}",
        c.lon - 0.003,
        c.lat - 0.003,
        c.lon + 0.003,
        c.lat + 0.003
    );
    let layer = send(s.clone(), get(&format!("/hazard-layer?bbox={bbox}"))).await;
    assert_eq!(layer.0, StatusCode::OK);
    // The simulation counters move by a real /simulate request (nothing else in this
    // test binary simulates).
    let scrape =
        |s: AppState| async move { String::from_utf8(send(s, get("/metrics")).await.2).unwrap() };
    let before = scrape(s.clone()).await;
    assert_eq!(
        send(s.clone(), get("/simulate?preset=gate")).await.0,
        StatusCode::OK
    );
    let (status, headers, body) = send(s, get("/metrics")).await;
    assert_eq!(status, StatusCode::OK);
    assert!(
        headers[header::CONTENT_TYPE]
            .to_str()
            .unwrap()
            .starts_with("text/plain; version=0.0.4")
    );
    let text = String::from_utf8(body).unwrap();
    let has = |needle: &str| {
        assert!(
            text.lines().any(|l| l.contains(needle)),
            "{needle} missing from:\n{text}"
        )
    };
    has(r#"shyway_http_requests_total{method="GET",route="/health",status="2xx"}"#);
    // The raw path never becomes a label.
    has(r#"shyway_http_requests_total{method="GET",route="unmatched",status="4xx"}"#);
    assert!(!text.contains("/no/such/thing"));
    has(r#"shyway_http_request_duration_seconds_bucket{method="GET",route="/health",le="0.005"}"#);
    has(r#"shyway_cache_hits_total{kind="test"}"#);
    has(r#"shyway_cache_misses_total{kind="test"}"#);
    has("shyway_bc_computations_total");
    has("shyway_bc_computation_seconds_bucket");
    has(r#"shyway_cache_misses_total{kind="betweenness"}"#);
    has(r#"shyway_cache_bytes{kind="betweenness"}"#);
    has("shyway_jobs_running");
    let counter_in = |text: &str, name: &str| -> f64 {
        text.lines()
            .find(|l| l.starts_with(&format!("{name} ")))
            .and_then(|l| l.rsplit(' ').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or(0.0)
    };
    let counter = |name: &str| counter_in(&text, name);
    let moved = |name: &str| counter(name) - counter_in(&before, name);
    assert!(
        moved("shyway_sim_steps_total") >= 1.0,
        "{before}\n---\n{text}"
    );
    assert_eq!(moved("shyway_simulations_total"), 1.0, "{text}");
    assert!(counter("shyway_bc_computations_total") >= 1.0);
    has("shyway_http_requests_in_flight");
}

#[tokio::test]
async fn responses_are_compressed_on_request() {
    for (accept, encoding) in [("gzip", "gzip"), ("br", "br"), ("br, gzip", "br")] {
        let req = Request::get("/health")
            .header(header::ACCEPT_ENCODING, accept)
            .body(Body::empty())
            .unwrap();
        let (status, headers, _) = send(state(), req).await;
        assert_eq!(status, StatusCode::OK);
        assert_eq!(headers[header::CONTENT_ENCODING], encoding, "{accept}");
    }
    let (_, headers, body) = send(state(), get("/health")).await;
    assert!(headers.get(header::CONTENT_ENCODING).is_none());
    assert!(body.starts_with(b"{"));
}

#[tokio::test]
async fn health_and_metrics_are_not_cached() {
    for path in ["/health", "/metrics"] {
        let (_, headers, _) = send(state(), get(path)).await;
        assert_eq!(headers[header::CACHE_CONTROL], "no-store", "{path}");
        assert!(headers.get(header::ETAG).is_none(), "{path}");
    }
}

#[tokio::test]
async fn no_cors_headers_unless_configured() {
    let req = Request::get("/health")
        .header(header::ORIGIN, "https://elsewhere.example")
        .body(Body::empty())
        .unwrap();
    let (_, headers, _) = send(state(), req).await;
    assert!(headers.get(header::ACCESS_CONTROL_ALLOW_ORIGIN).is_none());
}

#[tokio::test]
async fn cors_allows_exactly_the_configured_origins() {
    let s = state_with(&["https://dash.example.org"]);
    let preflight = Request::options("/route")
        .header(header::ORIGIN, "https://dash.example.org")
        .header(header::ACCESS_CONTROL_REQUEST_METHOD, "POST")
        .header(header::ACCESS_CONTROL_REQUEST_HEADERS, "content-type")
        .body(Body::empty())
        .unwrap();
    let (status, headers, _) = send(s.clone(), preflight).await;
    assert!(status.is_success(), "{status}");
    assert_eq!(
        headers[header::ACCESS_CONTROL_ALLOW_ORIGIN],
        "https://dash.example.org"
    );
    assert!(
        headers[header::ACCESS_CONTROL_ALLOW_METHODS]
            .to_str()
            .unwrap()
            .contains("POST")
    );
    let other = Request::get("/health")
        .header(header::ORIGIN, "https://evil.example")
        .body(Body::empty())
        .unwrap();
    let (_, headers, _) = send(s, other).await;
    assert!(headers.get(header::ACCESS_CONTROL_ALLOW_ORIGIN).is_none());

    let any = state_with(&["*"]);
    let req = Request::get("/health")
        .header(header::ORIGIN, "https://anyone.example")
        .body(Body::empty())
        .unwrap();
    let (_, headers, _) = send(any, req).await;
    assert_eq!(headers[header::ACCESS_CONTROL_ALLOW_ORIGIN], "*");
}

#[test]
fn a_bad_cors_origin_stops_start_up_with_a_message() {
    let dir = std::env::temp_dir().join(format!("shyway-cors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.toml");
    std::fs::write(&file, "cors_origins = [\"dash.example.org/path\"]\n").unwrap();
    let err = Config::resolve(&Overrides {
        config: Some(file),
        ..Overrides::default()
    })
    .unwrap_err()
    .to_string();
    std::fs::remove_dir_all(&dir).ok();
    assert!(err.contains("cors_origins"), "{err}");
    assert!(err.contains("dash.example.org/path"), "{err}");
}

#[tokio::test]
async fn successful_gets_carry_an_etag_and_cache_control() {
    // Two points on the Delhi INA fixture's network (its bounding box centre and near it).
    let bbox = state().city().graphs["type1"].bbox().to_array();
    let (lat, lon) = ((bbox[1] + bbox[3]) / 2.0, (bbox[0] + bbox[2]) / 2.0);
    let uri = format!(
        "/route?from={lat},{lon}&to={},{}&profile=type1",
        lat + 0.002,
        lon + 0.002
    );
    let (status, headers, body) = send(state(), get(&uri)).await;
    if status != StatusCode::OK {
        panic!("{uri}: {status} {}", String::from_utf8_lossy(&body));
    }
    let tag = headers[header::ETAG].to_str().unwrap().to_string();
    assert!(tag.starts_with("W/\""), "{tag}");
    assert_eq!(headers[header::CACHE_CONTROL], "public, max-age=300");
    // `/route` is tagged by its query (its body carries timings): asking again with the
    // tag gives 304 and no body, answered before any routing.
    let conditional = |uri: &str, tag: &str| {
        Request::get(uri)
            .header(header::IF_NONE_MATCH, tag)
            .body(Body::empty())
            .unwrap()
    };
    let (status, headers, body) = send(state(), conditional(&uri, &tag)).await;
    assert_eq!(status, StatusCode::NOT_MODIFIED);
    assert!(body.is_empty());
    assert_eq!(headers[header::ETAG], tag.as_str());
    // Another query is another resource.
    let other = format!("{uri}&preset=table1-col1");
    let (status, headers, _) = send(state(), conditional(&other, &tag)).await;
    assert_eq!(status, StatusCode::OK);
    assert_ne!(headers[header::ETAG], tag.as_str());
    // Another process (state) does not take this one's tags: its data may differ.
    let fresh = state_with(&[]);
    let (status, _, _) = send(fresh, conditional(&uri, &tag)).await;
    assert_eq!(status, StatusCode::OK);
    // The hazard layer is tagged the same way.
    let layer = format!(
        "/hazard-layer?bbox={},{},{},{}&profile=type1",
        lon - 0.003,
        lat - 0.003,
        lon + 0.003,
        lat + 0.003
    );
    let (status, headers, _) = send(state(), get(&layer)).await;
    assert_eq!(status, StatusCode::OK);
    let layer_tag = headers[header::ETAG].to_str().unwrap().to_string();
    let (status, _, _) = send(state(), conditional(&layer, &layer_tag)).await;
    assert_eq!(status, StatusCode::NOT_MODIFIED);
    // Errors are never tagged.
    let (status, headers, _) = send(state(), get("/route?from=1,2")).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    assert!(headers.get(header::ETAG).is_none());
}
