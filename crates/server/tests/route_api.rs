//! `/route` and `/hazard-layer` in process, on the embedded Milan with its zones.

mod common;

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use serde_json::{Value, json};
use shyway_server::{AppState, router};

fn state() -> AppState {
    common::milan()
}

async fn send(req: Request<Body>) -> (StatusCode, Value) {
    let (status, _, bytes) = common::call(router(state()), req).await;
    let body = serde_json::from_slice(&bytes)
        .unwrap_or_else(|_| json!({"raw": String::from_utf8_lossy(&bytes)}));
    (status, body)
}

async fn get(uri: &str) -> (StatusCode, Value) {
    send(Request::get(uri).body(Body::empty()).unwrap()).await
}

async fn post(uri: &str, content_type: &str, body: impl Into<Body>) -> (StatusCode, Value) {
    send(
        Request::post(uri)
            .header(header::CONTENT_TYPE, content_type)
            .body(body.into())
            .unwrap(),
    )
    .await
}

const PAIR: &str = "from=45.4705,9.1795&to=45.4745,9.2050";

#[tokio::test]
async fn route_returns_social_and_shortest_with_an_explanation() {
    let (status, body) = get(&format!("/route?{PAIR}&profile=type1")).await;
    assert_eq!(status, StatusCode::OK, "{body}");
    let f = body["features"].as_array().unwrap();
    assert_eq!(f.len(), 2);
    let (social, shortest) = (&f[0]["properties"], &f[1]["properties"]);
    assert_eq!(social["kind"], "social");
    assert_eq!(shortest["kind"], "shortest");
    assert!(social["length_m"].as_f64().unwrap() >= shortest["length_m"].as_f64().unwrap());
    assert!(social["increment_pct"].as_f64().unwrap() >= 0.0);
    assert!(social["exposure"]["band_m"].as_array().unwrap().len() == 3);
    let ids = social["node_ids"].as_array().unwrap();
    let coords = f[0]["geometry"]["coordinates"].as_array().unwrap();
    assert!(ids.len() >= 2 && coords.len() >= ids.len());
    let meta = &body["meta"];
    assert_eq!(meta["box"].as_array().unwrap().len(), 4);
    assert!(meta["subnetwork"]["nodes"].as_u64().unwrap() > 1000);
    // The default costing: per metre of exposure, and the promise checked on the answer.
    assert_eq!(meta["params"]["haz"], json!([1.5, 0.6, 0.2]));
    assert_eq!(meta["promise"]["measure"], "penalty_m");
    assert_eq!(meta["promise"]["kept"], true, "{}", meta["promise"]);
    assert!(
        social["exposure"]["penalty_m"].as_f64().unwrap()
            <= shortest["exposure"]["penalty_m"].as_f64().unwrap()
    );
    assert!(meta["band_width_m"].as_f64().unwrap() <= 100.0);
    let (status, study) = get(&format!("/route?{PAIR}&profile=type1&preset=study")).await;
    assert_eq!(status, StatusCode::OK, "{study}");
    assert_eq!(study["meta"]["params"]["haz"], json!([0.2, 0.16, 0.12]));
    assert_eq!(study["meta"]["params"]["penalty"], "per_edge");
    assert_eq!(study["meta"]["band_width_m"], json!(100.0));
    assert_eq!(study["meta"]["promise"]["kept"], true);
    assert!(
        meta["attribution"]
            .as_str()
            .unwrap()
            .contains("OpenStreetMap")
    );
}

#[tokio::test]
async fn presets_and_overrides_change_the_parameters_in_force() {
    let (status, body) = get(&format!("/route?{PAIR}&preset=table1-col1&pa=0.3")).await;
    assert_eq!(status, StatusCode::OK, "{body}");
    assert_eq!(body["meta"]["params"]["haz"], json!([0.5, 0.4, 0.3]));
    assert_eq!(body["meta"]["params"]["pa"], json!(0.3));
    let (status, body) = get(&format!("/route?{PAIR}&penalty=per_metre&factor=5")).await;
    assert_eq!(status, StatusCode::OK, "{body}");
    assert_eq!(
        body["meta"]["params"]["penalty"],
        json!({"per_metre": {"factor": 5.0}})
    );
}

#[tokio::test]
async fn post_route_takes_its_own_zones_for_what_if_studies() {
    // A shared space right on the shortest route's path pushes the social route away.
    let (_, base) = get(&format!("/route?{PAIR}")).await;
    let shortest = base["features"][1]["geometry"]["coordinates"]
        .as_array()
        .unwrap();
    let mid = &shortest[shortest.len() / 2];
    let body = json!({
        "from": [45.4705, 9.1795], "to": [45.4745, 9.2050],
        "zones": {"type": "FeatureCollection", "features": [
            {"type": "Feature", "properties": {"kind": "shared_space"}, "geometry": {"type": "Point", "coordinates": mid}}
        ]}
    });
    let (status, out) = post("/route", "application/json", body.to_string()).await;
    assert_eq!(status, StatusCode::OK, "{out}");
    assert_eq!(out["meta"]["zones"]["type"], "request");
    let band = &out["features"][0]["properties"]["exposure"]["band_m"];
    let short_band = &out["features"][1]["properties"]["exposure"]["band_m"];
    assert!(band[0].as_f64().unwrap() <= short_band[0].as_f64().unwrap());
}

#[tokio::test]
async fn bad_route_requests_get_the_right_status_and_code() {
    let cases: &[(&str, StatusCode, &str)] = &[
        ("/route", StatusCode::BAD_REQUEST, "InvalidQuery"),
        (
            "/route?from=45.47,9.18",
            StatusCode::BAD_REQUEST,
            "InvalidQuery",
        ),
        (
            "/route?from=abc&to=45.47,9.2",
            StatusCode::BAD_REQUEST,
            "InvalidQuery",
        ),
        (
            "/route?from=NaN,9.18&to=45.47,9.2",
            StatusCode::BAD_REQUEST,
            "InvalidValue",
        ),
        (
            "/route?from=inf,9.18&to=45.47,9.2",
            StatusCode::BAD_REQUEST,
            "InvalidValue",
        ),
        (
            "/route?from=95,9.18&to=45.47,9.2",
            StatusCode::BAD_REQUEST,
            "InvalidValue",
        ),
        // Swapped lat/lon: a valid point, in Somalia.
        (
            "/route?from=9.1795,45.4705&to=45.4745,9.2050",
            StatusCode::UNPROCESSABLE_ENTITY,
            "NoSegment",
        ),
        (
            "/route?from=44.0,12.5&to=45.4745,9.2050",
            StatusCode::UNPROCESSABLE_ENTITY,
            "NoSegment",
        ),
        (
            "/route?from=45.4705,9.1795&to=45.4745,9.2050&preset=col9",
            StatusCode::BAD_REQUEST,
            "InvalidValue",
        ),
        (
            "/route?from=45.4705,9.1795&to=45.4745,9.2050&profile=car",
            StatusCode::BAD_REQUEST,
            "InvalidValue",
        ),
        (
            "/route?from=45.4705,9.1795&to=45.4745,9.2050&pa=-1",
            StatusCode::BAD_REQUEST,
            "InvalidValue",
        ),
        (
            "/route?from=45.4705,9.1795&to=45.4745,9.2050&haz=1e300,0,0",
            StatusCode::BAD_REQUEST,
            "InvalidValue",
        ),
        (
            "/route?from=45.4705,9.1795&to=45.4745,9.2050&haz=0.1,0.2",
            StatusCode::BAD_REQUEST,
            "InvalidQuery",
        ),
        (
            "/route?from=45.4705,9.1795&to=45.4745,9.2050&box_m=100000",
            StatusCode::BAD_REQUEST,
            "InvalidValue",
        ),
        (
            "/route?from=45.4705,9.1795&to=45.4745,9.2050&colour=red",
            StatusCode::BAD_REQUEST,
            "InvalidQuery",
        ),
        (
            "/route?from=45.4705,9.1795&from=45.4705,9.1795&to=45.4745,9.2050",
            StatusCode::BAD_REQUEST,
            "InvalidQuery",
        ),
        (
            "/route?from=45.4705,9.1795&to=45.4705,9.1795",
            StatusCode::BAD_REQUEST,
            "InvalidValue",
        ),
    ];
    for (uri, status, code) in cases {
        let (s, body) = get(uri).await;
        assert_eq!(
            (s, body["code"].as_str().unwrap_or("?")),
            (*status, *code),
            "{uri}: {body}"
        );
        assert!(body["message"].as_str().is_some_and(|m| !m.is_empty()));
    }
}

#[tokio::test]
async fn bad_route_bodies_get_the_right_status_and_code() {
    let ok = json!({"from": [45.4705, 9.1795], "to": [45.4745, 9.2050]}).to_string();
    let (s, b) = post("/route", "text/plain", ok.clone()).await;
    assert_eq!(
        (s, b["code"].as_str()),
        (
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            Some("UnsupportedMediaType")
        )
    );
    let (s, b) = post("/route", "application/json", "{\"from\": [45.47,").await;
    assert_eq!(
        (s, b["code"].as_str()),
        (StatusCode::BAD_REQUEST, Some("InvalidQuery"))
    );
    let (s, b) = post("/route", "application/json", "").await;
    assert_eq!(
        (s, b["code"].as_str()),
        (StatusCode::BAD_REQUEST, Some("InvalidQuery"))
    );
    let (s, b) = post("/route", "application/json", "[1,2]").await;
    assert_eq!(
        (s, b["code"].as_str()),
        (StatusCode::BAD_REQUEST, Some("InvalidQuery"))
    );
    let huge = format!("{{\"pad\": \"{}\"}}", "x".repeat(3 * 1024 * 1024));
    let (s, b) = post("/route", "application/json", huge).await;
    assert_eq!(
        (s, b["code"].as_str()),
        (StatusCode::PAYLOAD_TOO_LARGE, Some("PayloadTooLarge"))
    );
    let deep = format!("{}{}", "[".repeat(5000), "]".repeat(5000));
    let (s, b) = post("/route", "application/json", deep).await;
    assert_eq!(
        (s, b["code"].as_str()),
        (StatusCode::BAD_REQUEST, Some("InvalidQuery"))
    );
    let bad_zones = json!({"from": [45.4705, 9.1795], "to": [45.4745, 9.2050],
        "zones": {"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"kind": "volcano"}, "geometry": {"type": "Point", "coordinates": [9.19, 45.46]}}]}});
    let (s, b) = post("/route", "application/json", bad_zones.to_string()).await;
    assert_eq!(
        (s, b["code"].as_str()),
        (StatusCode::BAD_REQUEST, Some("InvalidValue")),
        "{b}"
    );
}

#[tokio::test]
async fn hazard_layer_shows_the_subnetwork_with_scores_zones_and_classed_nodes() {
    let (status, body) = get("/hazard-layer?bbox=9.180,45.458,9.200,45.470&profile=type1").await;
    assert_eq!(status, StatusCode::OK, "{body}");
    let features = body["features"].as_array().unwrap();
    let layer = |name: &str| {
        features
            .iter()
            .filter(|f| f["properties"]["layer"] == name)
            .count()
    };
    assert!(layer("edge") > 500, "{}", layer("edge"));
    assert!(layer("zone") >= 5);
    assert!(layer("node") > 50);
    let edge = features
        .iter()
        .find(|f| f["properties"]["layer"] == "edge")
        .unwrap();
    for key in [
        "u", "v", "key", "way_id", "highway", "length_m", "haz", "pa", "ic", "bc_raw", "bc",
        "road", "score",
    ] {
        assert!(edge["properties"].get(key).is_some(), "edge property {key}");
    }
    let max_bc = features
        .iter()
        .filter_map(|f| f["properties"]["bc"].as_f64())
        .fold(0.0, f64::max);
    let bc_max = shyway_core::HazardParams::default().bc_max;
    assert!(
        (max_bc - bc_max).abs() < 1e-12,
        "BC scaled to [0, {bc_max}]: {max_bc}"
    );
    assert!(
        features
            .iter()
            .any(|f| f["properties"]["class"] == "zone_100")
    );
    let (status, body) = get("/hazard-layer?bbox=9.0,45.3,9.4,45.6").await;
    assert_eq!(
        (status, body["code"].as_str()),
        (StatusCode::BAD_REQUEST, Some("TooBig"))
    );
    let (status, body) = get("/hazard-layer?bbox=9.2,45.47,9.18,45.458").await;
    assert_eq!(
        (status, body["code"].as_str()),
        (StatusCode::BAD_REQUEST, Some("InvalidValue"))
    );
    let (status, body) = get("/hazard-layer").await;
    assert_eq!(
        (status, body["code"].as_str()),
        (StatusCode::BAD_REQUEST, Some("InvalidQuery"))
    );
}

#[tokio::test]
async fn battery_range_routes_via_the_charging_station_that_fits() {
    let (_, base) = get(&format!("/route?{PAIR}")).await;
    let social = base["features"][0]["geometry"]["coordinates"]
        .as_array()
        .unwrap();
    let length = base["features"][0]["properties"]["length_m"]
        .as_f64()
        .unwrap();
    let mid = &social[social.len() / 2];
    let zones = json!({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"kind": "charging_station", "name": "Midway"}, "geometry": {"type": "Point", "coordinates": mid}},
        {"type": "Feature", "properties": {"kind": "charging_station", "name": "Too far"}, "geometry": {"type": "Point", "coordinates": [9.30, 45.52]}}
    ]});
    let range = (length * 0.7).round();
    let body = json!({"from": [45.4705, 9.1795], "to": [45.4745, 9.2050], "battery_range_m": range, "zones": zones});
    let (status, out) = post("/route", "application/json", body.to_string()).await;
    assert_eq!(status, StatusCode::OK, "{out}");
    let p = &out["features"][0]["properties"];
    assert_eq!(p["charging_stop"]["name"], "Midway");
    for leg in p["legs"].as_array().unwrap() {
        assert!(leg["length_m"].as_f64().unwrap() <= range, "{leg}");
    }
    // Within range: no stop.
    let body = json!({"from": [45.4705, 9.1795], "to": [45.4745, 9.2050], "battery_range_m": length * 2.0, "zones": zones});
    let (_, out) = post("/route", "application/json", body.to_string()).await;
    assert!(
        out["features"][0]["properties"]
            .get("charging_stop")
            .is_none()
    );
    // Out of range with no station close enough.
    let (status, out) = get(&format!("/route?{PAIR}&battery_range_m=500")).await;
    assert_eq!(
        (status, out["code"].as_str()),
        (StatusCode::UNPROCESSABLE_ENTITY, Some("NoRoute")),
        "{out}"
    );
}

#[tokio::test]
async fn zones_are_listed_with_unique_names_and_found_without_case_or_accents() {
    let (status, body) = get("/zones").await;
    assert_eq!(status, StatusCode::OK, "{body}");
    let features = body["features"].as_array().unwrap();
    assert!(features.len() >= 20, "{}", features.len());
    let mut names = std::collections::BTreeSet::new();
    for (i, f) in features.iter().enumerate() {
        assert_eq!(f["properties"]["id"], json!(i));
        if let Some(n) = f["properties"]["name"].as_str() {
            assert!(names.insert(n.to_string()), "{n} twice");
        }
    }
    let (status, body) = get("/zones?kind=shared_space&q=VITTORIO%20emanuele").await;
    assert_eq!(status, StatusCode::OK, "{body}");
    let found = body["features"].as_array().unwrap();
    assert!(!found.is_empty());
    assert!(
        found
            .iter()
            .all(|f| f["properties"]["kind"] == "shared_space")
    );
    // Milan's city file lists points: no area.
    assert_eq!(found[0]["properties"]["area_m2"], json!(0.0));
    for bad in [
        "/zones?kind=square",
        "/zones?colour=red",
        "/zones?q=%20-%20",
    ] {
        let (status, body) = get(bad).await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{bad}: {body}");
    }
}
