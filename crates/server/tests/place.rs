//! `POST /simulate/place` in process: a real place of an extract with buildings (Delhi INA
//! fixture), a Milan zone point (street space), and bad requests.

mod common;

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use serde_json::{Value, json};
use shyway_server::config::{Config, Overrides};
use shyway_server::{AppState, city, router};
use std::path::PathBuf;
use std::sync::OnceLock;

fn delhi() -> AppState {
    static S: OnceLock<AppState> = OnceLock::new();
    S.get_or_init(|| {
        let config = Config::resolve(&Overrides {
            map: Some(
                PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                    .join("../../tests/fixtures/delhi_ina.osm.pbf"),
            ),
            ..Overrides::default()
        })
        .unwrap();
        AppState::new(city::load(&config).unwrap(), config)
    })
    .clone()
}

async fn post(state: AppState, body: Value) -> (StatusCode, Value) {
    let req = Request::builder()
        .method("POST")
        .uri("/simulate/place")
        .header(header::CONTENT_TYPE, "application/json")
        .body(Body::from(body.to_string()))
        .unwrap();
    let (status, _, bytes) = common::call(router(state), req).await;
    (
        status,
        serde_json::from_slice(&bytes).expect("a JSON answer"),
    )
}

fn role<'a>(fc: &'a Value, role: &str) -> Vec<&'a Value> {
    fc["features"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["properties"]["role"] == role)
        .collect()
}

fn xy(v: &Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

/// Point in ring, in degrees (small areas: a plane is fine).
fn inside(ring: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut c = false;
    for w in ring.windows(2) {
        let (a, b) = (w[0], w[1]);
        if (a[1] > p[1]) != (b[1] > p[1])
            && p[0] < a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0])
        {
            c = !c;
        }
    }
    c
}

/// Distance in metres from `p` to the ring's edges (equirectangular at the latitude).
fn dist_m(ring: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let k = p[1].to_radians().cos();
    let m = 111_195.0;
    let to = |q: [f64; 2]| [(q[0] - p[0]) * k * m, (q[1] - p[1]) * m];
    ring.windows(2)
        .map(|w| {
            let (a, b) = (to(w[0]), to(w[1]));
            let d = [b[0] - a[0], b[1] - a[1]];
            let l2 = d[0] * d[0] + d[1] * d[1];
            let t = if l2 > 0.0 {
                (-(a[0] * d[0] + a[1] * d[1]) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (a[0] + t * d[0]).hypot(a[1] + t * d[1])
        })
        .fold(f64::INFINITY, f64::min)
}

#[tokio::test]
async fn a_place_with_buildings_has_entrances_and_nobody_walks_through_a_building() {
    let (status, fc) = post(
        delhi(),
        json!({"place": {"polygon": {"type": "Polygon", "coordinates": [[[77.2050, 28.5700],
                   [77.2080, 28.5700], [77.2080, 28.5718], [77.2050, 28.5718], [77.2050, 28.5700]]]}},
               "pedestrians_per_hour": 900, "pmd_per_hour": 240, "duration_s": 60}),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{fc}");
    let meta = &fc["meta"];
    eprintln!("place {}\nruns {}", meta["place"], meta["runs"]);
    assert_eq!(meta["place"]["mode"], "outline");
    let entrances = role(&fc, "entrance");
    let buildings = role(&fc, "building");
    assert!(entrances.len() >= 2, "{}", meta["place"]);
    assert!(!buildings.is_empty(), "{}", meta["place"]);
    assert_eq!(
        entrances.len() as u64,
        meta["place"]["entrances"].as_u64().unwrap()
    );
    let tracks = role(&fc, "trajectory");
    assert!(tracks.len() >= 10, "{} trajectories", tracks.len());
    assert!(
        meta["runs"]["given"]["place_metrics"]["agents"]
            .as_u64()
            .unwrap()
            >= 10
    );
    let rings: Vec<Vec<[f64; 2]>> = buildings
        .iter()
        .filter(|b| b["geometry"]["type"] == "Polygon")
        .map(|b| {
            b["geometry"]["coordinates"][0]
                .as_array()
                .unwrap()
                .iter()
                .map(xy)
                .collect()
        })
        .collect();
    let mut points = 0;
    for t in &tracks {
        for p in t["geometry"]["coordinates"].as_array().unwrap() {
            let p = xy(p);
            points += 1;
            for r in &rings {
                // A body centre may touch a wall's line by a few centimetres, never go in.
                assert!(
                    !inside(r, p) || dist_m(r, p) < 0.15,
                    "agent {} at {p:?} is {:.2} m inside a building",
                    t["properties"]["agent"],
                    dist_m(r, p)
                );
            }
        }
    }
    assert!(points > 100);
}

#[tokio::test]
async fn pmd_demand_from_shortest_and_social_routes_runs_side_by_side() {
    let (status, fc) = post(
        delhi(),
        json!({"place": {"polygon": {"type": "Polygon", "coordinates": [[[77.2050, 28.5700],
                   [77.2080, 28.5700], [77.2080, 28.5718], [77.2050, 28.5718], [77.2050, 28.5700]]]}},
               "pedestrians_per_hour": 300, "pmd_per_hour": 600, "duration_s": 40,
               "pmd_from_routes": {"pairs": 6, "min_m": 200, "max_m": 450}}),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{fc}");
    let meta = &fc["meta"];
    eprintln!("demand {}\nruns {}", meta["demand"], meta["runs"]);
    let d = &meta["demand"]["from_routes"];
    assert!(d["routed"].as_u64().unwrap() > 0, "{d}");
    for run in ["shortest", "social"] {
        let through = d[run]["through"].as_u64().unwrap();
        let per: u64 = d[run]["per_entrance"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .sum();
        assert_eq!(through, per, "{run}: {d}");
        let r = &meta["runs"][run];
        assert!(
            r["place_metrics"]["agents"].as_u64().unwrap() > 0,
            "{run}: {r}"
        );
        let pm = &r["place_metrics"];
        assert!(
            pm["peak_local_density_per_m2"].as_f64().unwrap() > 0.0,
            "{pm}"
        );
        assert!(pm["mean_density_per_m2"].as_f64().unwrap() > 0.0, "{pm}");
        assert!(
            pm["pedestrian_mean_speed_inside_mps"].as_f64().unwrap() > 0.3,
            "{pm}"
        );
        let crossings = pm["pmd_pedestrian_crossings"].as_u64().unwrap();
        let severe = pm["pmd_pedestrian_crossings_pet_below_1s"]
            .as_u64()
            .unwrap();
        assert!(severe <= crossings, "{pm}");
        assert_eq!(
            pm["min_pmd_pedestrian_pet_s"].is_null(),
            crossings == 0,
            "{pm}"
        );
        // Each route through the place stands for 600 / routed PMDs per hour.
        let want = 600.0 * through as f64 / d["routed"].as_f64().unwrap();
        assert!(
            (r["pmd_per_hour_in"].as_f64().unwrap() - want).abs() < 0.1,
            "{run}: {r}"
        );
        assert!(
            role(&fc, "trajectory")
                .iter()
                .any(|t| t["properties"]["run"] == run)
        );
    }
}

#[tokio::test]
async fn a_milan_zone_point_is_its_street_space() {
    let state = common::milan();
    let (status, fc) = post(
        state,
        json!({"place": {"zone": "Corso Vittorio Emanuele II", "radius_m": 40}, "pedestrians_per_hour": 600,
               "pmd_per_hour": 120, "duration_s": 30}),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{fc}");
    let place = &fc["meta"]["place"];
    assert_eq!(place["mode"], "street_space");
    assert!(!role(&fc, "street_space").is_empty());
    assert!(place["walkable_m2"].as_f64().unwrap() < place["area_m2"].as_f64().unwrap());
    assert!(place["entrances"].as_u64().unwrap() >= 2, "{place}");
}

#[tokio::test]
async fn bad_places_are_refused_with_json() {
    let bowtie = json!({"type": "Polygon", "coordinates": [[[77.208, 28.569], [77.209, 28.570], [77.209, 28.569], [77.208, 28.570], [77.208, 28.569]]]});
    let huge = json!({"type": "Polygon", "coordinates": [[[77.0, 28.0], [77.5, 28.0], [77.5, 28.5], [77.0, 28.5], [77.0, 28.0]]]});
    // A field far from every street: no entrances.
    let empty = json!({"type": "Polygon", "coordinates": [[[10.0, 10.0], [10.001, 10.0], [10.001, 10.001], [10.0, 10.001], [10.0, 10.0]]]});
    for (body, want, code) in [
        (
            json!({"place": {"polygon": bowtie}}),
            StatusCode::BAD_REQUEST,
            "InvalidValue",
        ),
        (
            json!({"place": {"polygon": huge}}),
            StatusCode::BAD_REQUEST,
            "TooBig",
        ),
        (
            json!({"place": {"polygon": empty}}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "NoRoute",
        ),
        (
            json!({"place": {"zone": "nowhere"}}),
            StatusCode::NOT_FOUND,
            "NotFound",
        ),
        (
            json!({"place": {}}),
            StatusCode::BAD_REQUEST,
            "InvalidValue",
        ),
        (
            json!({"place": {"point": [77.2085, 28.5695]}, "duration_s": 5000}),
            StatusCode::BAD_REQUEST,
            "InvalidValue",
        ),
        (
            json!({"place": {"point": [77.2085, 28.5695]}, "pedestrians_per_hour": 20000, "duration_s": 900}),
            StatusCode::BAD_REQUEST,
            "TooBig",
        ),
        (
            json!({"place": {"point": [77.2085, 28.5695]}, "extra": 1}),
            StatusCode::BAD_REQUEST,
            "InvalidQuery",
        ),
    ] {
        let (status, err) = post(delhi(), body.clone()).await;
        assert_eq!(status, want, "{body} -> {err}");
        assert_eq!(err["code"], code, "{body} -> {err}");
    }
}

/// A city from the shared extracts (`/work/shared/osm`), for the measurements of the README.
fn shared(name: &str) -> AppState {
    let config = Config::resolve(&Overrides {
        map: Some(PathBuf::from(format!("/work/shared/osm/{name}.osm.pbf"))),
        ..Overrides::default()
    })
    .unwrap();
    AppState::new(city::load(&config).unwrap(), config)
}

#[tokio::test]
#[ignore = "reads /work/shared/osm; prints counts and metrics (--nocapture)"]
async fn shared_places_measured() {
    for (name, place) in [
        // Senate Square, Helsinki.
        (
            "helsinki",
            json!({"point": [24.9524, 60.1692], "radius_m": 70}),
        ),
        // IIT Delhi / Hauz Khas, the box centre.
        (
            "delhi_hauz_khas",
            json!({"point": [77.19, 28.545], "radius_m": 80}),
        ),
    ] {
        let state = shared(name);
        let c = state.city().obstacles.counts();
        let t = std::time::Instant::now();
        let (status, fc) = post(
            state,
            json!({"place": place, "pedestrians_per_hour": 900, "pmd_per_hour": 600,
                   "duration_s": 120, "pmd_from_routes": {"pairs": 30}}),
        )
        .await;
        let meta = &fc["meta"];
        println!(
            "{name}: {} buildings, {} barriers, {} walkable areas, {:.2} MB in memory",
            c.buildings,
            c.barriers,
            c.walkable_areas,
            c.bytes as f64 / 1e6
        );
        println!(
            "  status {status}, {:.1} s: place {}",
            t.elapsed().as_secs_f64(),
            meta["place"]
        );
        println!("  demand {}", meta["demand"]["from_routes"]);
        for run in ["shortest", "social"] {
            println!(
                "  {run}: pmd/h in {} place_metrics {}",
                meta["runs"][run]["pmd_per_hour_in"], meta["runs"][run]["place_metrics"]
            );
        }
        println!(
            "  timings {} {fc:.0}",
            meta["timings_ms"],
            fc = if status.is_success() {
                String::new()
            } else {
                fc.to_string()
            }
        );
    }
}
