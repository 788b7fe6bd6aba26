//! Tiles, figures and the page, in process, on the embedded Milan.

mod common;

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use serde_json::Value;
use shyway_server::{AppState, router};

fn state() -> AppState {
    common::milan()
}

struct Answer {
    status: StatusCode,
    headers: axum::http::HeaderMap,
    body: Vec<u8>,
}

impl Answer {
    fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or(Value::Null)
    }
}

async fn get_with(app: axum::Router, uri: &str, inm: Option<&str>) -> Answer {
    let mut req = Request::get(uri);
    if let Some(tag) = inm {
        req = req.header(header::IF_NONE_MATCH, tag);
    }
    let (status, headers, body) = common::call(app, req.body(Body::empty()).unwrap()).await;
    Answer {
        status,
        headers,
        body,
    }
}

async fn get(uri: &str) -> Answer {
    get_with(router(state()), uri, None).await
}

fn png_size(b: &[u8]) -> (u32, u32) {
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

// z16 tile over the Duomo.
const DUOMO_Z16: &str = "16/34441/23454.png";

#[tokio::test]
async fn base_tiles_are_pngs_with_cache_headers_and_etags() {
    let app = router(state());
    let a = get_with(app.clone(), &format!("/tiles/{DUOMO_Z16}"), None).await;
    assert_eq!(a.status, StatusCode::OK);
    assert_eq!(a.headers[header::CONTENT_TYPE], "image/png");
    assert_eq!(a.headers[header::CACHE_CONTROL], "public, max-age=86400");
    assert_eq!(png_size(&a.body), (256, 256));
    let tag = a.headers[header::ETAG].to_str().unwrap().to_owned();
    // The same router answers from its cache, byte for byte, and honours If-None-Match.
    let b = get_with(app.clone(), &format!("/tiles/{DUOMO_Z16}"), None).await;
    assert_eq!(a.body, b.body);
    let c = get_with(app.clone(), &format!("/tiles/{DUOMO_Z16}"), Some(&tag)).await;
    assert_eq!(c.status, StatusCode::NOT_MODIFIED);
    assert!(c.body.is_empty());
    // The two profiles draw different networks.
    let t2 = get_with(app, &format!("/tiles/{DUOMO_Z16}?profile=type2"), None).await;
    assert_eq!(t2.status, StatusCode::OK);
    assert_ne!(t2.body, a.body);
}

#[tokio::test]
async fn tiles_outside_the_data_are_small_and_valid() {
    let sea = get("/tiles/14/8192/8192.png").await;
    assert_eq!(sea.status, StatusCode::OK);
    assert_eq!(png_size(&sea.body), (256, 256));
    assert!(sea.body.len() < 4000, "{} bytes", sea.body.len());
    let duomo = get(&format!("/tiles/{DUOMO_Z16}")).await;
    assert!(duomo.body.len() > 4 * sea.body.len());
    let world = get("/tiles/0/0/0.png").await;
    assert_eq!(world.status, StatusCode::OK);
}

#[tokio::test]
async fn impossible_tiles_are_400_invalid_value() {
    for uri in [
        "/tiles/21/0/0.png",
        "/tiles/z/0/0.png",
        "/tiles/3/-1/0.png",
        "/tiles/3/0/0.jpg",
        "/tiles/3/0/0",
        "/tiles/hazard/25/0/0.png",
        "/tiles/14/8610/5863.png?profile=bus",
    ] {
        let a = get(uri).await;
        assert_eq!(a.status, StatusCode::BAD_REQUEST, "{uri}");
        assert_eq!(a.json()["code"], "InvalidValue", "{uri}");
        assert!(a.json()["message"].as_str().unwrap().len() > 10);
    }
    let a = get("/tiles/3/0/0.png?colour=red").await;
    assert_eq!(a.status, StatusCode::BAD_REQUEST);
    // A well-formed address outside the world at its zoom: no such tile (the document
    // cannot say that x and y stay below 2^z, so this is not a malformed request).
    for uri in [
        "/tiles/3/8/0.png",
        "/tiles/3/0/8.png",
        "/tiles/hazard/1/2/0.png",
    ] {
        let a = get(uri).await;
        assert_eq!(a.status, StatusCode::NOT_FOUND, "{uri}");
        assert_eq!(a.json()["code"], "NotFound", "{uri}");
    }
}

#[tokio::test]
async fn hazard_tiles_show_the_zones() {
    let near = get(&format!("/tiles/hazard/{DUOMO_Z16}")).await;
    let far = get("/tiles/hazard/16/34400/23500.png").await;
    assert_eq!(near.status, StatusCode::OK);
    assert_eq!(far.status, StatusCode::OK);
    assert!(near.body.len() > 2 * far.body.len());
    assert!(near.headers.contains_key(header::ETAG));
}

#[tokio::test]
async fn hazard_layer_figure() {
    let a =
        get("/hazard-layer.png?bbox=9.182,45.460,9.198,45.468&width=600&height=400&profile=type1")
            .await;
    assert_eq!(a.status, StatusCode::OK, "{:?}", a.json());
    assert_eq!(a.headers[header::CONTENT_TYPE], "image/png");
    assert_eq!(png_size(&a.body), (600, 400));
    let big = get("/hazard-layer.png?bbox=8.0,44.0,10.0,46.0").await;
    assert_eq!(big.status, StatusCode::BAD_REQUEST);
    assert_eq!(big.json()["code"], "TooBig");
    let bad = get("/hazard-layer.png?bbox=9.18,45.46,9.19,45.47&shade=rainbow").await;
    assert_eq!(bad.json()["code"], "InvalidValue");
    let small = get("/hazard-layer.png?bbox=9.18,45.46,9.19,45.47&width=50").await;
    assert_eq!(small.json()["code"], "InvalidValue");
}

#[tokio::test]
async fn route_figure() {
    let a =
        get("/route.png?from=45.4705,9.1795&to=45.4745,9.2050&profile=type1&width=800&height=600")
            .await;
    assert_eq!(a.status, StatusCode::OK, "{:?}", a.json());
    assert_eq!(png_size(&a.body), (800, 600));
    let sea = get("/route.png?from=45.4705,9.1795&to=44.40,8.93").await;
    assert_eq!(sea.status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(sea.json()["code"], "NoSegment");
}

#[tokio::test]
async fn the_page_and_its_files() {
    let index = get("/").await;
    assert_eq!(index.status, StatusCode::OK);
    let html = String::from_utf8(index.body).unwrap();
    assert!(html.contains("static/leaflet/leaflet.js") && html.contains("static/js/main.js"));
    for f in [
        "/static/js/main.js",
        "/static/js/api.js",
        "/static/app.css",
        "/static/leaflet/leaflet.js",
        "/static/leaflet/leaflet.css",
        "/static/leaflet/images/marker-icon.png",
    ] {
        assert_eq!(get(f).await.status, StatusCode::OK, "{f}");
    }
    for f in ["/static/nope.js", "/nope", "/tiles"] {
        let a = get(f).await;
        assert_eq!(a.status, StatusCode::NOT_FOUND, "{f}");
        assert_eq!(a.json()["code"], "NotFound", "{f}");
    }
}

#[tokio::test]
async fn tilejson_describes_the_layers() {
    let a = get("/tiles.json?profile=type2").await;
    assert_eq!(a.status, StatusCode::OK);
    let j = a.json();
    assert_eq!(j["tilejson"], "3.0.0");
    assert!(j["tiles"][0].as_str().unwrap().ends_with("profile=type2"));
    let c = j["center"].as_array().unwrap();
    let (lon, lat) = (c[0].as_f64().unwrap(), c[1].as_f64().unwrap());
    assert!(
        (lon - 9.19).abs() < 0.08 && (lat - 45.465).abs() < 0.05,
        "{lon}, {lat}"
    );
    assert!(j["attribution"].as_str().unwrap().contains("OpenStreetMap"));
    assert_eq!(
        get("/tiles.json?profile=x").await.status,
        StatusCode::BAD_REQUEST
    );
}
