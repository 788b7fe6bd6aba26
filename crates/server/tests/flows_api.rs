//! `POST /flows`, `GET /flows/{id}`, `DELETE /flows/{id}` in process, on a real extract.

mod common;

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use serde_json::{Value, json};
use shyway_server::config::{Config, Overrides};
use shyway_server::{AppState, city, router};
use std::path::PathBuf;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn state_with(f: impl FnOnce(&mut Config)) -> AppState {
    let mut config = Config::resolve(&Overrides {
        map: Some(repo("tests/fixtures/delhi_ina.osm.pbf")),
        ..Overrides::default()
    })
    .expect("config");
    f(&mut config);
    AppState::new(city::load(&config).expect("fixture city loads"), config)
}

fn state() -> AppState {
    static S: OnceLock<AppState> = OnceLock::new();
    S.get_or_init(|| {
        state_with(|c| {
            c.flows.max_pairs = 400;
            c.flows.sync_max_pairs = 10;
        })
    })
    .clone()
}

async fn send(
    state: &AppState,
    method: &str,
    uri: &str,
    body: Option<Value>,
) -> (StatusCode, Option<String>, Value) {
    let mut req = Request::builder().method(method).uri(uri);
    let body = match body {
        Some(v) => {
            req = req.header(header::CONTENT_TYPE, "application/json");
            Body::from(v.to_string())
        }
        None => Body::empty(),
    };
    let (status, headers, bytes) =
        common::call(router(state.clone()), req.body(body).unwrap()).await;
    let location = headers
        .get(header::LOCATION)
        .map(|v| v.to_str().unwrap().to_string());
    let json = serde_json::from_slice(&bytes).unwrap_or(Value::Null);
    (status, location, json)
}

async fn wait_done(state: &AppState, href: &str) -> Value {
    let t = Instant::now();
    loop {
        let (status, _, job) = send(state, "GET", href, None).await;
        assert_eq!(status, StatusCode::OK, "{job}");
        match job["state"].as_str().unwrap() {
            "queued" | "running" => {}
            _ => return job,
        }
        assert!(
            t.elapsed() < Duration::from_secs(300),
            "job never finished: {job}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

#[tokio::test]
async fn a_batch_runs_in_the_background_and_its_totals_match_the_single_routes() {
    let s = state();
    let (status, location, job) = send(
        &s,
        "POST",
        "/flows",
        Some(json!({"sample": {"pairs": 12, "min_km": 0.5, "max_km": 2.0, "seed": 3}, "profile": "type2"})),
    )
    .await;
    assert_eq!(status, StatusCode::ACCEPTED, "{job}");
    let href = location.expect("a Location header");
    assert_eq!(href, job["href"].as_str().unwrap());
    assert_eq!(job["progress"]["total"], 12);
    let done = wait_done(&s, &href).await;
    assert_eq!(done["state"], "done", "{done}");
    assert_eq!(done["progress"]["done"], 12);
    let flows = &done["result"]["flows"];
    let summary = &flows["meta"]["summary"];
    assert_eq!(summary["pairs"], 12);
    let routed = summary["routed"].as_u64().unwrap();
    assert!(routed >= 10, "{summary}");
    let edges: Vec<&Value> = flows["features"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["properties"]["layer"] == "edge")
        .collect();
    assert!(!edges.is_empty());

    // The same pairs one by one on GET /route: the batch's trip-km are theirs.
    let mut social_m = 0.0;
    let mut shortest_m = 0.0;
    let pairs = sampled_pairs(&s, 12, 0.5, 2.0, 3);
    let mut ok = 0;
    for (from, to) in pairs {
        let uri = format!(
            "/route?from={},{}&to={},{}&profile=type2",
            from[1], from[0], to[1], to[0]
        );
        let (status, _, fc) = send(&s, "GET", &uri, None).await;
        if status != StatusCode::OK {
            continue;
        }
        ok += 1;
        for f in fc["features"].as_array().unwrap() {
            match f["properties"]["kind"].as_str() {
                Some("social") => social_m += f["properties"]["length_m"].as_f64().unwrap(),
                Some("shortest") => shortest_m += f["properties"]["length_m"].as_f64().unwrap(),
                _ => {}
            }
        }
    }
    assert_eq!(ok, routed);
    let km = |side: &str| summary[side]["length_km"].as_f64().unwrap();
    // /route rounds lengths to 0.1 m.
    assert!(
        (km("social") * 1000.0 - social_m).abs() < 0.1 * ok as f64 + 1e-6,
        "{} vs {social_m}",
        km("social")
    );
    assert!((km("shortest") * 1000.0 - shortest_m).abs() < 0.1 * ok as f64 + 1e-6);
}

/// The pairs `sample` gives, as [lon, lat] points, from the core's own sampler.
fn sampled_pairs(
    s: &AppState,
    n: usize,
    min_km: f64,
    max_km: f64,
    seed: u64,
) -> Vec<([f64; 2], [f64; 2])> {
    let graph = &s.city().graphs["type2"];
    shyway_core::flows::od::sample_od(graph, n, min_km * 1000.0, max_km * 1000.0, seed)
        .into_iter()
        .map(|p| ([p.from.lon, p.from.lat], [p.to.lon, p.to.lat]))
        .collect()
}

#[tokio::test]
async fn bad_rows_are_reported_and_never_stop_the_run() {
    let s = state();
    let graph = &s.city().graphs["type2"];
    let pairs = shyway_core::flows::od::sample_od(graph, 3, 500.0, 2000.0, 9);
    let mut csv = String::from("from_lat,from_lon,to_lat,to_lon,trips,id\n");
    for (i, p) in pairs.iter().enumerate() {
        csv.push_str(&format!(
            "{},{},{},{},2,good{i}\n",
            p.from.lat, p.from.lon, p.to.lat, p.to.lon
        ));
    }
    csv.push_str("not,a,number,row,1,bad\n");
    csv.push_str("10.0,10.0,10.001,10.001,1,offmap\n");
    let p = &pairs[0];
    csv.push_str(&format!(
        "{},{},{},{},1,same\n",
        p.from.lat, p.from.lon, p.from.lat, p.from.lon
    ));
    let (status, _, job) = send(&s, "POST", "/flows", Some(json!({"od": csv, "wait": true}))).await;
    assert_eq!(status, StatusCode::OK, "{job}");
    assert_eq!(job["state"], "done");
    let r = &job["result"];
    let bad = r["bad_rows"].as_array().unwrap();
    assert!(!bad.is_empty(), "{r}");
    assert!(
        bad.iter().any(|b| b["row"] == 5),
        "the unparseable line 5: {bad:?}"
    );
    let summary = &r["flows"]["meta"]["summary"];
    let failed = summary["failed"].as_object().unwrap();
    let failed_total: u64 = failed.values().map(|v| v.as_u64().unwrap()).sum();
    // Each pair without a route is listed with its id and the reason counted.
    let listed = r["failed_pairs"].as_array().unwrap();
    assert_eq!(listed.len() as u64, failed_total, "{listed:?}");
    assert!(listed.iter().any(|f| f["id"] == "offmap"), "{listed:?}");
    for f in listed {
        let reason = f["reason"].as_str().unwrap();
        assert!(failed.contains_key(reason), "{f}");
        let id = f["id"].as_str().unwrap();
        assert!(
            ["offmap", "same", "good0", "good1", "good2"].contains(&id),
            "{f}"
        );
    }
    // Three good pairs with 2 trips each; the off-map and same-point rows are left out
    // either as bad rows or as pairs without a route, with a reason.
    assert_eq!(
        summary["routed_trips"].as_f64().unwrap(),
        2.0 * summary["routed"].as_f64().unwrap()
    );
    assert_eq!(
        bad.len() as u64 + summary["pairs"].as_u64().unwrap(),
        6,
        "{bad:?} {summary}"
    );
    assert_eq!(
        summary["routed"].as_u64().unwrap() + failed_total,
        summary["pairs"].as_u64().unwrap()
    );
}

#[tokio::test]
async fn a_comparison_gives_the_difference_of_two_scenarios() {
    let s = state();
    let (status, _, job) = send(
        &s,
        "POST",
        "/flows",
        Some(json!({
            "sample": {"pairs": 6, "min_km": 0.5, "max_km": 2.0, "seed": 5},
            "preset": "table1-col2",
            "compare": {"preset": "table1-col1"},
            "wait": true
        })),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{job}");
    assert_eq!(job["progress"]["total"], 12, "each pair twice");
    let r = &job["result"];
    let d = &r["difference"]["meta"];
    let a = r["flows"]["meta"]["summary"]["social"]["length_km"]
        .as_f64()
        .unwrap();
    let b = r["compare_flows"]["meta"]["summary"]["social"]["length_km"]
        .as_f64()
        .unwrap();
    assert!((d["a"]["length_km"].as_f64().unwrap() - a).abs() < 1e-9);
    assert!((d["diff"]["length_km"].as_f64().unwrap() - (b - a)).abs() < 1e-9);
}

#[tokio::test]
async fn an_estimated_betweenness_batch_routes_and_says_how() {
    let s = state();
    let body = |percent: u32| {
        json!({
            "sample": {"pairs": 6, "min_km": 0.5, "max_km": 2.0, "seed": 5},
            "bc_percent": percent,
            "wait": true
        })
    };
    let (status, _, est) = send(&s, "POST", "/flows", Some(body(30))).await;
    assert_eq!(status, StatusCode::OK, "{est}");
    let run = &est["result"]["flows"]["meta"]["run"];
    assert_eq!(run["options"]["bc"]["mode"], "estimated", "{run}");
    assert_eq!(run["options"]["bc"]["percent"], 30);
    let summary = &est["result"]["flows"]["meta"]["summary"];
    assert_eq!(summary["routed"], 6, "{summary}");
    // 100 percent is the exact computation.
    let (_, _, exact) = send(&s, "POST", "/flows", Some(body(100))).await;
    assert_eq!(
        exact["result"]["flows"]["meta"]["run"]["options"]["bc"]["mode"],
        "exact"
    );
}

#[tokio::test]
async fn limits_hold_before_any_work() {
    let s = state();
    let cases = [
        (json!({"sample": {"pairs": 401}}), "TooBig"),
        (
            json!({"sample": {"pairs": 11, "min_km": 0.5, "max_km": 2}, "wait": true}),
            "TooBig",
        ),
        (
            json!({"sample": {"pairs": 5, "min_km": 50, "max_km": 60}}),
            "InvalidValue",
        ),
        (
            json!({"sample": {"pairs": 5, "min_km": 3, "max_km": 1}}),
            "InvalidValue",
        ),
        (json!({"sample": {"pairs": 5}, "od": "a,b"}), "InvalidQuery"),
        (json!({}), "InvalidQuery"),
        (json!({"sample": {"pairs": 5}, "colour": 1}), "InvalidQuery"),
        (
            json!({"sample": {"pairs": 5}, "profile": "bus"}),
            "InvalidValue",
        ),
        (
            json!({"sample": {"pairs": 5}, "compare": {"preset": "nope"}}),
            "InvalidValue",
        ),
        (json!({"od": 7}), "InvalidQuery"),
        (
            json!({"sample": {"pairs": 5}, "bc_percent": 0}),
            "InvalidValue",
        ),
        (
            json!({"sample": {"pairs": 5}, "bc_percent": 101}),
            "InvalidValue",
        ),
        (
            json!({"sample": {"pairs": 5}, "bc_percent": -5}),
            "InvalidValue",
        ),
        (
            json!({"od": "from_lat,from_lon,to_lat,to_lon\nx,y,z,w\n"}),
            "InvalidValue",
        ),
    ];
    for (body, code) in cases {
        let (status, _, err) = send(&s, "POST", "/flows", Some(body.clone())).await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{body} -> {err}");
        assert_eq!(err["code"], code, "{body} -> {err}");
    }
    let (status, _, err) = send(&s, "GET", "/flows/0123456789abcdef", None).await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    assert_eq!(err["code"], "NotFound");
    assert!(err["message"].as_str().unwrap().contains("restarted"));
}

#[tokio::test]
async fn jobs_in_flight_are_capped_and_delete_cancels() {
    let s = state_with(|c| {
        c.flows.max_jobs = 1;
        c.flows.max_pairs = 5000;
    });
    let big = json!({"sample": {"pairs": 5000, "min_km": 0.5, "max_km": 3.0}, "profile": "type1"});
    let (status, location, job) = send(&s, "POST", "/flows", Some(big.clone())).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{job}");
    let href = location.unwrap();
    let (status, _, err) = send(&s, "POST", "/flows", Some(big)).await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{err}");
    assert_eq!(err["code"], "Overloaded");

    let (status, _, job) = send(&s, "DELETE", &href, None).await;
    assert_eq!(status, StatusCode::OK, "{job}");
    assert_eq!(job["state"], "cancelled");
    let (_, _, job) = send(&s, "GET", &href, None).await;
    assert_eq!(job["state"], "cancelled");
    assert!(job["progress"]["done"].as_u64().unwrap() < 5000);
    // Room for a new job once the first is cancelled.
    let (status, _, job) = send(
        &s,
        "POST",
        "/flows",
        Some(json!({"sample": {"pairs": 2, "min_km": 0.5, "max_km": 2.0}})),
    )
    .await;
    assert_eq!(status, StatusCode::ACCEPTED, "{job}");
}

#[tokio::test]
async fn a_running_job_is_never_served_from_a_cache() {
    let s = state();
    let (_, location, _) = send(
        &s,
        "POST",
        "/flows",
        Some(json!({"sample": {"pairs": 3, "min_km": 0.5, "max_km": 2.0}})),
    )
    .await;
    let req = Request::builder()
        .uri(location.unwrap())
        .body(Body::empty())
        .unwrap();
    let (status, headers, _) = common::call(router(s.clone()), req).await;
    assert_eq!(status, StatusCode::OK);
    // The default `public, max-age=300` would freeze a polling page at its first answer.
    assert_eq!(headers[header::CACHE_CONTROL], "no-cache");
}
