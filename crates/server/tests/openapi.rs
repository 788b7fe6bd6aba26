//! `GET /openapi.json` against the real router: it is OpenAPI 3.1, it names every route the
//! router serves, every documented path reaches a handler, every response has a schema, and
//! no documented query parameter is rejected as unknown.

use axum::body::Body;
use axum::http::{Method, Request, StatusCode, header};
use http_body_util::BodyExt;
use serde_json::Value;
use shyway_server::config::{Config, Overrides};
use shyway_server::{AppState, city, router};
use std::collections::BTreeSet;
use std::path::PathBuf;
use std::sync::OnceLock;
use tower::ServiceExt;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn state() -> AppState {
    static S: OnceLock<AppState> = OnceLock::new();
    S.get_or_init(|| {
        let config = Config::resolve(&Overrides {
            map: Some(repo("tests/fixtures/delhi_ina.osm.pbf")),
            ..Overrides::default()
        })
        .expect("config");
        let city = city::load(&config).expect("fixture city loads");
        AppState::new(city, config)
    })
    .clone()
}

async fn call(method: Method, uri: &str) -> (StatusCode, Vec<u8>) {
    let req = Request::builder()
        .method(method)
        .uri(uri)
        .body(Body::empty())
        .unwrap();
    let resp = router(state()).oneshot(req).await.unwrap();
    let status = resp.status();
    (
        status,
        resp.into_body()
            .collect()
            .await
            .unwrap()
            .to_bytes()
            .to_vec(),
    )
}

async fn doc() -> Value {
    let (status, body) = call(Method::GET, "/openapi.json").await;
    assert_eq!(status, StatusCode::OK);
    serde_json::from_slice(&body).unwrap()
}

/// The API surface: every path the router serves, as OpenAPI writes it. A new route is
/// added here and documented with `#[utoipa::path]` on its handler.
const SERVED: &[&str] = &[
    "/",
    "/favicon.ico",
    "/flows",
    "/flows/{id}",
    "/hazard-layer",
    "/hazard-layer.png",
    "/health",
    "/index.html",
    "/metrics",
    "/openapi.json",
    "/route",
    "/route.png",
    "/simulate",
    "/simulate.png",
    "/simulate/place",
    "/static/{file}",
    "/tiles.json",
    "/tiles/hazard/{z}/{x}/{y}",
    "/tiles/{z}/{x}/{y}",
    "/zones",
];

#[tokio::test]
async fn the_document_covers_every_route() {
    let doc = doc().await;
    assert_eq!(doc["openapi"], "3.1.0");
    let documented: BTreeSet<String> = doc["paths"].as_object().unwrap().keys().cloned().collect();
    let served: BTreeSet<String> = SERVED.iter().map(|s| s.to_string()).collect();
    assert_eq!(documented, served);
}

#[tokio::test]
async fn every_response_has_a_schema() {
    let doc = doc().await;
    for (path, ops) in doc["paths"].as_object().unwrap() {
        for (method, op) in ops.as_object().unwrap() {
            for (status, r) in op["responses"].as_object().unwrap() {
                if ["304", "308"].contains(&status.as_str()) {
                    continue;
                }
                let content = r["content"].as_object();
                assert!(
                    content.is_some_and(|c| c.values().all(|m| m["schema"].is_object())),
                    "{method} {path} {status}: {r}"
                );
            }
        }
    }
    let s = &doc["components"]["schemas"];
    for name in [
        "RouteCollection",
        "RouteProperties",
        "LayerCollection",
        "EdgeProperties",
        "NodeProperties",
        "ZoneProperties",
        "SimCollection",
        "TrajectoryProperties",
        "ErrorBody",
        "Health",
        "TileJson",
    ] {
        assert!(s[name].is_object(), "{name}");
    }
}

fn example_path(path: &str) -> String {
    path.replace("{z}", "3")
        .replace("{x}", "2")
        .replace("{y}", "1.png")
        .replace("{file}", "app.css")
}

#[tokio::test]
async fn every_documented_operation_reaches_its_handler() {
    let doc = doc().await;
    for (path, ops) in doc["paths"].as_object().unwrap() {
        for method in ops.as_object().unwrap().keys() {
            let method = Method::from_bytes(method.to_uppercase().as_bytes()).unwrap();
            let (status, body) = call(method.clone(), &example_path(path)).await;
            let text = String::from_utf8_lossy(&body);
            assert!(
                !text.contains("no endpoint at") && status != StatusCode::METHOD_NOT_ALLOWED,
                "{method} {path}: {status} {text}"
            );
            assert!(
                !status.is_server_error(),
                "{method} {path}: {status} {text}"
            );
        }
    }
}

/// A plausible value of a parameter's schema (it may still be out of range: that gives
/// `InvalidValue`, which says nothing, but never "unknown parameter").
fn value_for(param: &Value) -> String {
    if let Some(ex) = param.get("example") {
        return ex.as_str().map_or_else(|| ex.to_string(), str::to_string);
    }
    match param["schema"]["type"].as_str() {
        Some("integer") => "1".into(),
        Some("number") => "1.5".into(),
        Some("boolean") => "true".into(),
        _ => "x".into(),
    }
}

#[tokio::test]
async fn no_documented_query_parameter_is_unknown_to_its_handler() {
    let doc = doc().await;
    let mut checked = 0;
    for (path, ops) in doc["paths"].as_object().unwrap() {
        let Some(op) = ops.get("get") else { continue };
        let params = op["parameters"].as_array().cloned().unwrap_or_default();
        let query: Vec<&Value> = params.iter().filter(|p| p["in"] == "query").collect();
        let required: Vec<String> = query
            .iter()
            .filter(|p| p["required"] == true)
            .map(|p| format!("{}={}", p["name"].as_str().unwrap(), value_for(p)))
            .collect();
        for p in &query {
            let name = p["name"].as_str().unwrap();
            let mut pairs = required.clone();
            if p["required"] != true {
                pairs.push(format!("{name}={}", value_for(p)));
            }
            // A key no handler reads, sorting after every real one.
            pairs.push("zz_not_a_parameter=1".into());
            let uri = format!("{}?{}", example_path(path), pairs.join("&"));
            let (status, body) = call(Method::GET, &uri).await;
            let text = String::from_utf8_lossy(&body);
            assert!(
                !text.contains(&format!("unknown parameter \\\"{name}\\\""))
                    && !text.contains(&format!("unknown field `{name}`")),
                "{uri}: {status} {text}"
            );
            assert!(!status.is_server_error(), "{uri}: {status} {text}");
            checked += 1;
        }
    }
    assert!(checked > 40, "only {checked} parameters checked");
}

/// Every error body the service sends carries a documented code.
#[tokio::test]
async fn error_codes_are_documented() {
    let doc = doc().await;
    let codes = doc["components"]["schemas"]["ErrorBody"]["properties"]["code"]["enum"]
        .as_array()
        .unwrap()
        .clone();
    for uri in [
        "/route",
        "/nowhere",
        "/tiles/3/9/0.png",
        "/simulate?preset=x",
    ] {
        let (_, body) = call(Method::GET, uri).await;
        let v: Value = serde_json::from_slice(&body).unwrap();
        assert!(codes.contains(&v["code"]), "{uri}: {v}");
    }
}

#[tokio::test]
async fn a_wrong_method_gets_the_json_error_shape() {
    let req = Request::delete("/route").body(Body::empty()).unwrap();
    let resp = router(state()).oneshot(req).await.unwrap();
    assert_eq!(resp.status(), StatusCode::METHOD_NOT_ALLOWED);
    assert!(resp.headers().contains_key(header::ALLOW));
    let body = resp.into_body().collect().await.unwrap().to_bytes();
    let v: Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(v["code"], "MethodNotAllowed");
}
