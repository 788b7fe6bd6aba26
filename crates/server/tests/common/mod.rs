//! Helpers shared by the in-process API tests.
// Each test binary uses its own subset of these.
#![allow(dead_code)]

use axum::Router;
use axum::body::Body;
use axum::http::{HeaderMap, Request, StatusCode};
use http_body_util::BodyExt;
use shyway_server::config::{Config, Overrides};
use shyway_server::{AppState, city};
use std::sync::OnceLock;
use tower::ServiceExt;

/// The service state on the embedded Milan, loaded once per test binary.
pub fn milan() -> AppState {
    static STATE: OnceLock<AppState> = OnceLock::new();
    STATE
        .get_or_init(|| {
            let config = Config::resolve(&Overrides::default()).unwrap();
            AppState::new(city::load(&config).unwrap(), config)
        })
        .clone()
}

/// Sends one request through `app` and collects the answer.
pub async fn call(app: Router, req: Request<Body>) -> (StatusCode, HeaderMap, Vec<u8>) {
    let resp = app.oneshot(req).await.expect("the router is infallible");
    let status = resp.status();
    let headers = resp.headers().clone();
    let body = resp
        .into_body()
        .collect()
        .await
        .unwrap()
        .to_bytes()
        .to_vec();
    (status, headers, body)
}
