//! HTTP layers around every route: CORS for dashboards and `ETag` / `Cache-Control` on
//! successful GETs (compression is tower-http's `CompressionLayer`, added in `app.rs`).

use crate::error::AppError;
use axum::body::Body;
use axum::body::HttpBody as _;
use axum::extract::Request;
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::time::Duration;
use tower_http::cors::{AllowOrigin, CorsLayer};

/// Largest response body the `ETag` layer hashes; bigger or streamed bodies pass untouched.
pub const ETAG_MAX_BODY: usize = 32 * 1024 * 1024;

/// `Cache-Control` of successful GETs whose handler set none: every answer is a function of
/// the request and the data loaded at start-up, so caches may keep it for a while.
pub const DEFAULT_CACHE_CONTROL: &str = "public, max-age=300";

/// Paths whose answers change from call to call: never cached.
const UNCACHEABLE: &[&str] = &["/health", "/metrics"];

/// The CORS layer for `origins` (config `cors_origins`): `None` when empty (same origin
/// only, no CORS headers at all), any origin for `"*"`, otherwise exactly the listed ones.
pub fn cors(origins: &[String]) -> Option<CorsLayer> {
    if origins.is_empty() {
        return None;
    }
    let allow = if origins.iter().any(|o| o == "*") {
        AllowOrigin::any()
    } else {
        AllowOrigin::list(origins.iter().filter_map(|o| HeaderValue::from_str(o).ok()))
    };
    Some(
        CorsLayer::new()
            .allow_origin(allow)
            .allow_methods([Method::GET, Method::HEAD, Method::POST, Method::OPTIONS])
            .allow_headers([header::CONTENT_TYPE, header::IF_NONE_MATCH])
            .expose_headers([header::ETAG, header::RETRY_AFTER])
            .max_age(Duration::from_secs(3600)),
    )
}

/// FNV-1a, 64 bits: stable across builds and replicas, so every replica behind a load
/// balancer gives the same tag for the same body.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The weak tag of a body (weak: the gzip/br encodings of it carry the same tag).
pub fn etag_of(bytes: &[u8]) -> String {
    format!("W/\"{:x}-{:016x}\"", bytes.len(), fnv1a(bytes))
}

/// The weak tag of a GET answer that is a function of its query alone, for this process
/// (`instance`, see [`AppState::instance`](crate::state::AppState::instance)): `/route` and
/// `/hazard-layer` bodies also carry timings and cache flags, so hashing the body would
/// never match; this tag also lets a repeated query be answered before any work is done.
pub fn query_tag(instance: u64, path: &str, query: Option<&str>) -> String {
    etag_of(format!("{instance:x} {path}?{}", query.unwrap_or("")).as_bytes())
}

/// `304 Not Modified` for a request whose `If-None-Match` matches `tag`.
pub fn not_modified(headers: &HeaderMap, tag: &str) -> Option<Response> {
    let hit = headers
        .get(header::IF_NONE_MATCH)
        .is_some_and(|v| matches(v, tag));
    hit.then(|| with_tag(StatusCode::NOT_MODIFIED.into_response(), tag))
}

/// `response` with `tag` as its `ETag` and the default `Cache-Control`.
pub fn with_tag(mut response: Response, tag: &str) -> Response {
    let h = response.headers_mut();
    h.insert(
        header::ETAG,
        HeaderValue::from_str(tag).expect("hex tags are valid header values"),
    );
    h.entry(header::CACHE_CONTROL)
        .or_insert(HeaderValue::from_static(DEFAULT_CACHE_CONTROL));
    response
}

/// Whether an `If-None-Match` value matches `tag` (weak comparison, lists, `*`).
fn matches(if_none_match: &HeaderValue, tag: &str) -> bool {
    let Ok(value) = if_none_match.to_str() else {
        return false;
    };
    let bare = |t: &str| t.trim().trim_start_matches("W/").to_string();
    let want = bare(tag);
    value.split(',').any(|t| t.trim() == "*" || bare(t) == want)
}

/// Middleware: a successful GET/HEAD with an in-memory body gets an `ETag` and, unless the
/// handler chose one, `Cache-Control`; a matching `If-None-Match` gets `304 Not Modified`.
pub async fn etag(req: Request, next: Next) -> Response {
    let cacheable_method = matches!(*req.method(), Method::GET | Method::HEAD);
    let uncacheable_path = UNCACHEABLE.contains(&req.uri().path());
    let if_none_match = req.headers().get(header::IF_NONE_MATCH).cloned();
    let response = next.run(req).await;
    if !cacheable_method || response.status() != StatusCode::OK {
        return response;
    }
    if uncacheable_path {
        let mut response = response;
        response
            .headers_mut()
            .entry(header::CACHE_CONTROL)
            .or_insert(HeaderValue::from_static("no-store"));
        return response;
    }
    if response.headers().contains_key(header::ETAG) {
        return response;
    }
    let (parts, body) = response.into_parts();
    match body.size_hint().exact() {
        Some(n) if n <= ETAG_MAX_BODY as u64 => {}
        _ => return Response::from_parts(parts, body),
    }
    let bytes = match axum::body::to_bytes(body, ETAG_MAX_BODY).await {
        Ok(b) => b,
        Err(e) => return crate::error::AppError::Internal(e.to_string()).into_response(),
    };
    let tag = etag_of(&bytes);
    let response = with_tag(Response::from_parts(parts, Body::from(bytes)), &tag);
    if if_none_match.is_some_and(|v| matches(&v, &tag)) {
        let mut not_modified = with_tag(StatusCode::NOT_MODIFIED.into_response(), &tag);
        let h = not_modified.headers_mut();
        for name in [header::CACHE_CONTROL, header::VARY] {
            if let Some(v) = response.headers().get(&name) {
                h.insert(name, v.clone());
            }
        }
        return not_modified;
    }
    response
}

/// Middleware: every error the framework answers by itself gets the one JSON error shape:
/// the bare `405 Method Not Allowed` of a known path (code `MethodNotAllowed`, keeping its
/// `Allow` header), the `413` of a declared `Content-Length` over `limits.max_body_bytes`
/// (`PayloadTooLarge`, answered before the body is read), and a static file whose name the
/// file system refuses (a 404, not an empty 500). Every response gets
/// `X-Content-Type-Options: nosniff`.
pub async fn json_errors(req: Request, next: Next) -> Response {
    let method = req.method().clone();
    let path = req.uri().path().to_owned();
    let response = next.run(req).await;
    let status = response.status();
    let mut out = if !status.is_client_error() && !status.is_server_error()
        || response.headers().contains_key(header::CONTENT_TYPE)
            && status != StatusCode::PAYLOAD_TOO_LARGE
    {
        response
    } else {
        let allow = response.headers().get(header::ALLOW).cloned();
        // The framework's status, as an `AppError` (whose match holds every code and
        // status); the catch-all arms keep the framework's own status.
        let (error, keep_status) = match status {
            StatusCode::METHOD_NOT_ALLOWED => (
                AppError::MethodNotAllowed(format!("{path} does not take {method}")),
                false,
            ),
            StatusCode::PAYLOAD_TOO_LARGE => (
                AppError::PayloadTooLarge(
                    "the request body is over the limit (limits.max_body_bytes)".to_string(),
                ),
                false,
            ),
            s if s.is_server_error() && path.starts_with("/static/") => {
                (AppError::NotFound("no such file".to_string()), false)
            }
            s if s.is_server_error() => (AppError::Internal(String::new()), true),
            s => (
                AppError::InvalidQuery(s.canonical_reason().unwrap_or("bad request").to_string()),
                true,
            ),
        };
        let (code, error_status) = error.code_and_status();
        let status = if keep_status { status } else { error_status };
        let body = crate::error::ErrorBody {
            code,
            message: error.to_string(),
        };
        let mut out = (status, axum::Json(body)).into_response();
        if let Some(allow) = allow {
            out.headers_mut().insert(header::ALLOW, allow);
        }
        out
    };
    out.headers_mut().insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tags_are_stable_and_distinct() {
        assert_eq!(etag_of(b"abc"), etag_of(b"abc"));
        assert_ne!(etag_of(b"abc"), etag_of(b"abd"));
        // FNV-1a's published test vector.
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn if_none_match_forms() {
        let tag = etag_of(b"x");
        let strong = tag.trim_start_matches("W/").to_string();
        for v in [tag.clone(), strong, format!("\"zzz\", {tag}"), "*".into()] {
            assert!(matches(&HeaderValue::from_str(&v).unwrap(), &tag), "{v}");
        }
        assert!(!matches(&HeaderValue::from_static("\"other\""), &tag));
    }

    async fn call(app: &axum::Router, req: Request) -> Response {
        use tower::ServiceExt;
        app.clone().oneshot(req).await.unwrap()
    }

    #[tokio::test]
    async fn not_modified_when_the_tag_matches() {
        use axum::routing::get;
        let app = axum::Router::new()
            .route("/fixed", get(|| async { "the same body every time" }))
            .route(
                "/private",
                get(|| async { ([(header::CACHE_CONTROL, "private")], "mine") }),
            )
            .layer(axum::middleware::from_fn(etag));
        let get = |uri: &str| Request::get(uri).body(Body::empty()).unwrap();
        let first = call(&app, get("/fixed")).await;
        assert_eq!(first.status(), StatusCode::OK);
        let tag = first.headers()[header::ETAG].clone();
        assert_eq!(tag, etag_of(b"the same body every time").as_str());
        assert_eq!(
            first.headers()[header::CACHE_CONTROL],
            DEFAULT_CACHE_CONTROL
        );
        let mut req = get("/fixed");
        req.headers_mut().insert(header::IF_NONE_MATCH, tag.clone());
        let second = call(&app, req).await;
        assert_eq!(second.status(), StatusCode::NOT_MODIFIED);
        assert_eq!(second.headers()[header::ETAG], tag);
        let body = axum::body::to_bytes(second.into_body(), 1024)
            .await
            .unwrap();
        assert!(body.is_empty());
        // A stale tag gets the full body; a handler's own Cache-Control is kept.
        let mut req = get("/fixed");
        req.headers_mut()
            .insert(header::IF_NONE_MATCH, HeaderValue::from_static("W/\"0-0\""));
        assert_eq!(call(&app, req).await.status(), StatusCode::OK);
        let private = call(&app, get("/private")).await;
        assert_eq!(private.headers()[header::CACHE_CONTROL], "private");
        // POST is never tagged.
        let post = Request::post("/fixed").body(Body::empty()).unwrap();
        assert!(call(&app, post).await.headers().get(header::ETAG).is_none());
    }

    #[tokio::test]
    async fn framework_errors_get_the_app_error_codes() {
        use axum::routing::get;
        let app = axum::Router::new()
            .route("/only-get", get(|| async { "ok" }))
            .route("/bare-408", get(|| async { StatusCode::REQUEST_TIMEOUT }))
            .layer(axum::middleware::from_fn(json_errors));
        let json = |r: Response| async move {
            let body = axum::body::to_bytes(r.into_body(), 1024).await.unwrap();
            serde_json::from_slice::<serde_json::Value>(&body).unwrap()
        };
        let del = Request::delete("/only-get").body(Body::empty()).unwrap();
        let r = call(&app, del).await;
        assert_eq!(r.status(), StatusCode::METHOD_NOT_ALLOWED);
        assert!(r.headers().contains_key(header::ALLOW));
        let v = json(r).await;
        assert_eq!(v["code"], "MethodNotAllowed");
        assert_eq!(v["message"], "/only-get does not take DELETE");
        // Any other bare client error keeps its status, with the InvalidQuery code.
        let r = call(&app, Request::get("/bare-408").body(Body::empty()).unwrap()).await;
        assert_eq!(r.status(), StatusCode::REQUEST_TIMEOUT);
        assert_eq!(json(r).await["code"], "InvalidQuery");
    }

    #[test]
    fn cors_from_config() {
        assert!(cors(&[]).is_none());
        assert!(cors(&["*".into()]).is_some());
        assert!(cors(&["https://dash.example.org".into()]).is_some());
    }
}
