//! `GET /openapi.json` against the real router: it is OpenAPI 3.1, it names every route the
//! router serves (read from the router's source), every documented path reaches a handler,
//! and no documented query parameter is rejected as unknown.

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

/// `.route("/x", ...)`, `.route_service("/x", ...)` and `.nest_service("/x", ...)` in the
/// router's source files, with `{param}` kept as OpenAPI writes it.
fn routes_in_source() -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for file in [
        "crates/server/src/app.rs",
        "crates/server/src/routes/tiles.rs",
    ] {
        let text = std::fs::read_to_string(repo(file)).unwrap();
        for call in [".route(", ".route_service(", ".nest_service("] {
            for (i, _) in text.match_indices(call) {
                let rest = text[i + call.len()..].trim_start();
                let Some(rest) = rest.strip_prefix('"') else {
                    continue;
                };
                let path = &rest[..rest.find('"').unwrap()];
                out.insert(if call == ".nest_service(" {
                    format!("{path}/{{file}}")
                } else {
                    path.to_string()
                });
            }
        }
    }
    out
}

#[tokio::test]
async fn the_document_covers_every_route() {
    let doc = doc().await;
    assert_eq!(doc["openapi"], "3.1.0");
    let documented: BTreeSet<String> = doc["paths"].as_object().unwrap().keys().cloned().collect();
    let served = routes_in_source();
    assert!(served.len() >= 10, "{served:?}");
    let missing: Vec<_> = served.difference(&documented).collect();
    assert!(missing.is_empty(), "served but not documented: {missing:?}");
    let extra: Vec<_> = documented.difference(&served).collect();
    assert!(extra.is_empty(), "documented but not served: {extra:?}");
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
            // Parameters that only apply together with another one.
            let companion = match name {
                "bc_sources" | "seed" if path.contains("route") => Some("bc=sampled"),
                "factor" => Some("penalty=per_metre"),
                _ => None,
            };
            pairs.extend(companion.map(String::from));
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
