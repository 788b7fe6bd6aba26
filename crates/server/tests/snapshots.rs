//! Snapshot tests: fixed `/route`, `/hazard-layer` and `/simulate` requests on the small real
//! extracts in `tests/fixtures` (zones from their maps) and on the embedded Milan (its zones
//! file), answered in process and compared with the `.snap` files in `tests/snapshots/`.
//!
//! Each answer is reduced to a reviewable summary (route lengths, node ids and exposure; layer
//! counts and the first features in a fixed order; simulation metrics and the first and last
//! positions), floats rounded, and timings redacted, so that a change in behaviour shows up as
//! a diff to review. See CONTRIBUTING.md for how to review and update the snapshots.

mod common;

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use serde_json::{Map, Value, json};
use shyway_server::config::{Config, Overrides};
use shyway_server::{AppState, city, router};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// One city and its fixed requests.
struct Case {
    /// Snapshot name prefix.
    name: &'static str,
    /// Route end points, `[lat, lon]` (checked to route on both profiles).
    from: [f64; 2],
    to: [f64; 2],
    /// A small central box for `/hazard-layer`, `[min_lon, min_lat, max_lon, max_lat]`.
    bbox: [f64; 4],
    /// Where the simulation is anchored, `[lat, lon]` (near the city's default anchor).
    anchor: [f64; 2],
}

/// Keys whose values vary between runs or machines (timings), redacted in every snapshot;
/// [`assert_only_known_varying`] refuses an answer with any other key that looks like one.
const VARYING: &[&str] = &[".meta.timings_ms", ".meta.bc_ms"];

fn fixture(file: &str) -> AppState {
    let map = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures")
        .join(file);
    let config = Config::resolve(&Overrides {
        map: Some(map),
        ..Overrides::default()
    })
    .expect("config");
    AppState::new(city::load(&config).expect("fixture city loads"), config)
}

async fn get(state: &AppState, uri: &str) -> (StatusCode, String, Value) {
    let req = Request::get(uri).body(Body::empty()).unwrap();
    let (status, headers, bytes) = common::call(router(state.clone()), req).await;
    let content_type = headers
        .get(header::CONTENT_TYPE)
        .map(|v| v.to_str().unwrap().to_owned())
        .unwrap_or_default();
    let body = serde_json::from_slice(&bytes)
        .unwrap_or_else(|e| panic!("{uri}: not JSON ({e}): {}", String::from_utf8_lossy(&bytes)));
    assert_eq!(status, StatusCode::OK, "{uri}: {body}");
    (status, content_type, body)
}

/// Rounds every non-integer number in `v` to `decimals` decimal places.
fn round(v: &mut Value, decimals: i32) {
    match v {
        Value::Number(n) if n.is_f64() => {
            let scale = 10f64.powi(decimals);
            let x = (n.as_f64().unwrap() * scale).round() / scale;
            // -0.0 and 0.0 print differently; keep one of them
            *v = json!(if x == 0.0 { 0.0 } else { x });
        }
        Value::Array(a) => a.iter_mut().for_each(|x| round(x, decimals)),
        Value::Object(o) => o.values_mut().for_each(|x| round(x, decimals)),
        _ => {}
    }
}

fn rounded(mut v: Value, decimals: i32) -> Value {
    round(&mut v, decimals);
    v
}

/// Paths (`.a.b`) of keys that look like timings or per-process values.
fn varying_keys(v: &Value, path: &str, out: &mut Vec<String>) {
    match v {
        Value::Object(o) => {
            for (k, x) in o {
                let p = format!("{path}.{k}");
                if k.ends_with("_ms") || k == "uptime_s" || k == "instance" {
                    out.push(p.clone());
                }
                varying_keys(x, &p, out);
            }
        }
        Value::Array(a) => a
            .iter()
            .for_each(|x| varying_keys(x, &format!("{path}[]"), out)),
        _ => {}
    }
}

fn assert_only_known_varying(v: &Value) {
    let mut found = Vec::new();
    varying_keys(v, "", &mut found);
    for p in found {
        assert!(
            VARYING.contains(&p.as_str()),
            "{p} looks like a timing: add it to VARYING"
        );
    }
}

fn coord(c: &Value) -> Value {
    rounded(c.clone(), 7)
}

/// A route answer without its coordinates: per feature the properties, the number of
/// points and the end points; the meta as answered (timings redacted).
fn route_summary(status: StatusCode, content_type: &str, body: &Value) -> Value {
    let features: Vec<Value> = body["features"]
        .as_array()
        .expect("features")
        .iter()
        .map(|f| {
            let coords = f["geometry"]["coordinates"].as_array().expect("coords");
            json!({
                "properties": rounded(f["properties"].clone(), 6),
                "geometry": {
                    "type": f["geometry"]["type"],
                    "points": coords.len(),
                    "first": coord(&coords[0]),
                    "last": coord(coords.last().unwrap()),
                },
            })
        })
        .collect();
    json!({
        "status": status.as_u16(),
        "content_type": content_type,
        "features": features,
        "meta": rounded(body["meta"].clone(), 6),
    })
}

fn count_by(features: &[&Value], key: &str) -> BTreeMap<String, usize> {
    let mut m = BTreeMap::new();
    for f in features {
        let k = match &f["properties"][key] {
            Value::String(s) => s.clone(),
            Value::Null => "null".into(),
            other => other.to_string(),
        };
        *m.entry(k).or_insert(0) += 1;
    }
    m
}

/// Up to `n` features' properties (floats rounded), sorted by `key`.
fn first_by(features: &[&Value], n: usize, key: impl Fn(&Value) -> String) -> Vec<Value> {
    let mut v: Vec<&Value> = features.to_vec();
    v.sort_by_cached_key(|f| key(f));
    v.iter()
        .take(n)
        .map(|f| {
            let mut p = rounded(f["properties"].clone(), 6);
            p["geometry_type"] = f["geometry"]["type"].clone();
            p
        })
        .collect()
}

/// A hazard layer: feature counts per layer and class, totals, the first few features of each
/// layer in a fixed order, and the meta (timings redacted).
fn hazard_summary(status: StatusCode, content_type: &str, body: &Value) -> Value {
    let all = body["features"].as_array().expect("features");
    let layer = |name: &str| -> Vec<&Value> {
        all.iter()
            .filter(|f| f["properties"]["layer"] == name)
            .collect()
    };
    let (edges, nodes, zones) = (layer("edge"), layer("node"), layer("zone"));
    assert_eq!(
        edges.len() + nodes.len() + zones.len(),
        all.len(),
        "every feature is an edge, a node or a zone"
    );
    let sum = |key: &str| {
        edges
            .iter()
            .filter_map(|f| f["properties"][key].as_f64())
            .sum::<f64>()
    };
    let num = |v: &Value| v.as_f64().unwrap_or(f64::NAN);
    json!({
        "status": status.as_u16(),
        "content_type": content_type,
        "counts": {
            "features": all.len(),
            "edge": edges.len(),
            "node": nodes.len(),
            "zone": zones.len(),
            "edges_by_highway": count_by(&edges, "highway"),
            "nodes_by_class": count_by(&nodes, "class"),
            "zones_by_kind": count_by(&zones, "kind"),
        },
        "edge_totals": rounded(json!({
            "length_m": sum("length_m"),
            "haz": sum("haz"),
            "pa": sum("pa"),
            "ic": sum("ic"),
            "bc_raw": sum("bc_raw"),
            "bc": sum("bc"),
            "score": sum("score"),
            "max_score": edges.iter().map(|f| num(&f["properties"]["score"])).fold(0.0, f64::max),
        }), 3),
        "first_edges": first_by(&edges, 5, |f| {
            let p = &f["properties"];
            format!("{:020} {:020} {:05}", p["u"].as_u64().unwrap(), p["v"].as_u64().unwrap(), p["key"].as_u64().unwrap())
        }),
        "highest_score_edges": first_by(&edges, 3, |f| {
            let p = &f["properties"];
            // descending score (rounded, so that the order is stable), then (u, v, key)
            let s = (num(&p["score"]) * 1e6).round() as i64;
            format!("{:020} {:020} {:020} {:05}", i64::MAX - s, p["u"].as_u64().unwrap(), p["v"].as_u64().unwrap(), p["key"].as_u64().unwrap())
        }),
        "first_nodes": first_by(&nodes, 5, |f| format!("{:020}", f["properties"]["osm_id"].as_u64().unwrap())),
        "first_zones": first_by(&zones, 5, |f| {
            let p = &f["properties"];
            format!("{} {} {}", p["kind"], p["name"], f["geometry"])
        }),
        "meta": rounded(body["meta"].clone(), 6),
    })
}

/// A simulation: the meta (metrics included), per agent its properties (sample times
/// reduced to their count and the last) with the first and last positions, and the other
/// features (walls, section).
fn simulate_summary(status: StatusCode, content_type: &str, body: &Value) -> Value {
    let all = body["features"].as_array().expect("features");
    let mut agents = Vec::new();
    let mut others = Vec::new();
    for f in all {
        let p = &f["properties"];
        if p.get("agent").is_some() {
            let coords = f["geometry"]["coordinates"].as_array().expect("coords");
            let mut props: Map<String, Value> = p.as_object().unwrap().clone();
            let times = props.remove("times").expect("times");
            let times = times.as_array().unwrap();
            assert_eq!(times.len(), coords.len());
            props.insert("samples".into(), json!(coords.len()));
            props.insert(
                "last_time_s".into(),
                times.last().cloned().unwrap_or(Value::Null),
            );
            props.insert("first".into(), coord(&coords[0]));
            props.insert("last".into(), coord(coords.last().unwrap()));
            agents.push(rounded(Value::Object(props), 6));
        } else {
            others.push(json!({
                "properties": rounded(p.clone(), 6),
                "geometry": rounded(f["geometry"].clone(), 7),
            }));
        }
    }
    json!({
        "status": status.as_u16(),
        "content_type": content_type,
        "agents": agents,
        "other_features": others,
        "meta": rounded(body["meta"].clone(), 6),
    })
}

/// Compares `summary` with `snapshots/snapshots__{name}.snap`, the request as its info, maps
/// sorted and the [`VARYING`] keys redacted.
fn snapshot(name: &str, uri: &str, summary: &Value) {
    let mut settings = insta::Settings::clone_current();
    settings.set_info(&uri);
    settings.set_omit_expression(true);
    settings.set_sort_maps(true);
    for selector in VARYING {
        settings.add_redaction(selector, "[varies]");
    }
    settings.bind(|| insta::assert_json_snapshot!(name, summary));
}

async fn snapshot_city(state: AppState, case: Case) {
    let name = case.name;
    let [fa, fo] = case.from;
    let [ta, to] = case.to;
    for profile in ["type1", "type2"] {
        let uri = format!("/route?from={fa},{fo}&to={ta},{to}&profile={profile}");
        let (status, ct, body) = get(&state, &uri).await;
        assert_only_known_varying(&body);
        let summary = route_summary(status, &ct, &body);
        snapshot(&format!("{name}__route_{profile}"), &uri, &summary);
    }

    let [w, s, e, n] = case.bbox;
    let uri = format!("/hazard-layer?bbox={w},{s},{e},{n}&profile=type1");
    let (status, ct, body) = get(&state, &uri).await;
    assert_only_known_varying(&body);
    let summary = hazard_summary(status, &ct, &body);
    snapshot(&format!("{name}__hazard_layer"), &uri, &summary);

    let [aa, ao] = case.anchor;
    let uri = format!("/simulate?preset=gate&pmd_type=type2&seed=7&anchor={aa},{ao}");
    let (status, ct, body) = get(&state, &uri).await;
    assert_only_known_varying(&body);
    let summary = simulate_summary(status, &ct, &body);
    snapshot(&format!("{name}__simulate"), &uri, &summary);
}

#[tokio::test]
async fn delhi_ina() {
    let case = Case {
        name: "delhi_ina",
        from: [28.56983, 77.20442],
        to: [28.572, 77.20901],
        bbox: [77.2049, 28.569, 77.2089, 28.5726],
        anchor: [28.5697, 77.2051],
    };
    snapshot_city(fixture("delhi_ina.osm.pbf"), case).await;
}

#[tokio::test]
async fn kotka_clipped() {
    let case = Case {
        name: "kotka_clipped",
        from: [60.5273, 26.9472],
        to: [60.5333, 26.9552],
        bbox: [26.9472, 60.5283, 26.9552, 60.5323],
        anchor: [60.5303, 26.9512],
    };
    snapshot_city(fixture("kotka_clipped.osm.pbf"), case).await;
}

#[tokio::test]
async fn aguascalientes() {
    let case = Case {
        name: "aguascalientes",
        from: [21.8674, -102.2781],
        to: [21.8734, -102.2701],
        bbox: [-102.2805, 21.8709, -102.2765, 21.8745],
        anchor: [21.8727, -102.2785],
    };
    snapshot_city(fixture("aguascalientes.osm.pbf"), case).await;
}

#[tokio::test]
async fn milan_embedded() {
    let case = Case {
        name: "milan",
        from: [45.4705, 9.1795],
        to: [45.4745, 9.2050],
        bbox: [9.187, 45.4641, 9.193, 45.4677],
        anchor: [45.4659, 9.1899],
    };
    snapshot_city(common::milan(), case).await;
}
