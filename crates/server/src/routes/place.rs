//! `POST /simulate/place`: the social force simulation on a real place of the loaded city.
//!
//! The body names a place, a zone of the city (`{"zone": "3"}` by index or name), a GeoJSON
//! Polygon (`{"polygon": {...}}`) or a disc (`{"point": [lon, lat], "radius_m": 40}`; a
//! Point zone is a disc too), and the demand: pedestrians and PMDs per hour over the
//! entrances. Core builds the walls and entrances from the map
//! ([`shyway_core::place::build_place`]), sim the scenario
//! ([`shyway_sim::place_scene::build_place_scene`]); the answer is GeoJSON in lon/lat: the
//! outline, the walls, buildings and barriers, the entrances and one trajectory per agent
//! (from its entrance to its exit), with `meta.place` and, per run, `meta.runs.NAME`:
//! `metrics` (the whole run) and `place_metrics` (conflicts inside the outline). The run is
//! `given` (PMDs from `pmd_per_hour` or `pmd_flows`), or `shortest` and `social` side by side
//! with `pmd_from_routes` ([`shyway_core::place_demand`]).

use crate::error::{AppError, ErrorBody};
use crate::routes::body::read_json;
use crate::routes::simulate::{limits_of, sim_error};
use crate::state::AppState;
use axum::body::Body;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, header};
use axum::response::Response;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use shyway_core::HazardParams;
use shyway_core::geometry::LonLat;
use shyway_core::place::{Place, PlaceError, PlaceLimits, PlaceOutline, build_place};
use shyway_core::place_demand::{DemandError, DemandOptions, RouteDemand, entrance_demand_until};
use shyway_core::zones::ZoneShape;
use shyway_core::zones::names::FindError;
use shyway_sim::place_scene::{
    PlaceFlow, PlaceSceneError, PlaceSceneSpec, SceneEntrance, build_place_scene, place_metrics,
};
use std::time::Instant;
use utoipa::ToSchema;

/// Default disc radius of a Point zone or a `point` place, m.
pub const DEFAULT_RADIUS_M: f64 = 40.0;
/// Longest arrival window, s.
pub const MAX_DURATION_S: f64 = 900.0;
/// Most agents of one place run (also bounded by `limits.max_agents`).
pub const MAX_PLACE_AGENTS: usize = 1_500;

/// Which place.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PlaceSpec {
    /// A zone of the loaded city: its `id` in `GET /zones`, or its name (case and accents
    /// ignored; a prefix that only one name has will do).
    #[serde(default)]
    pub zone: Option<String>,
    /// A GeoJSON Polygon in lon/lat (the exterior ring is used).
    #[serde(default)]
    #[schema(value_type = Option<Object>)]
    pub polygon: Option<Value>,
    /// The centre `[lon, lat]` of a disc.
    #[serde(default)]
    pub point: Option<[f64; 2]>,
    /// Disc radius for `point` and Point zones, m (default 40).
    #[serde(default)]
    pub radius_m: Option<f64>,
}

/// PMDs through one entrance (ids from an earlier answer's entrance features).
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PmdFlowBody {
    /// Entrance the PMDs come in through.
    pub from: usize,
    /// Entrance they leave through; absent = a random other one.
    #[serde(default)]
    pub to: Option<usize>,
    /// Arrivals per hour.
    pub per_hour: f64,
}

/// The body of `POST /simulate/place`.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PlaceBody {
    /// The place.
    pub place: PlaceSpec,
    /// Pedestrians per hour over all entrances, shared by gap width (default 600).
    #[serde(default)]
    pub pedestrians_per_hour: Option<f64>,
    /// PMDs per hour over all entrances, shared equally (default 120); ignored with `pmd_flows`.
    #[serde(default)]
    pub pmd_per_hour: Option<f64>,
    /// PMD arrivals per entrance instead of `pmd_per_hour`.
    #[serde(default)]
    pub pmd_flows: Option<Vec<PmdFlowBody>>,
    /// PMD kind, `type1` (default) or `type2`.
    #[serde(default)]
    pub pmd_type: Option<String>,
    /// Arrival window, s (default 120, at most 900).
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Seed of phases, offsets and destinations (default 1).
    #[serde(default)]
    pub seed: Option<u64>,
    /// Profile whose street graph gives the entrances (default `type1`).
    #[serde(default)]
    pub profile: Option<String>,
    /// Trajectory sample interval in the answer, s (default 0.5).
    #[serde(default)]
    pub sample_s: Option<f64>,
    /// PMD arrivals from the routing instead of `pmd_flows`: the place runs twice, under
    /// the shortest and under the social routes' demand, and `meta.comparison` sets the
    /// two side by side (`pmd_per_hour` is then the PMD trips of the sampled OD set).
    #[serde(default)]
    pub pmd_from_routes: Option<RoutesDemandBody>,
}

/// Trips sampled around the place to route.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RoutesDemandBody {
    /// Origin-destination pairs (default 30, at most 100).
    #[serde(default)]
    pub pairs: Option<usize>,
    /// Nearest trip end to the place, m (default 300).
    #[serde(default)]
    pub min_m: Option<f64>,
    /// Farthest, m (default 1200).
    #[serde(default)]
    pub max_m: Option<f64>,
    /// Sampling seed (default 1).
    #[serde(default)]
    pub seed: Option<u64>,
}

/// The answer: a GeoJSON FeatureCollection with `meta`.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct PlaceCollection {
    /// `FeatureCollection`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Outline, walls, obstacles, entrances, trajectories (`properties.role`).
    #[schema(value_type = Vec<Object>)]
    pub features: Vec<Value>,
    /// `place`, `demand`, `runs` (per demand: `place_metrics`, `metrics`, `pmd_per_hour_in`),
    /// `timings_ms`.
    #[schema(value_type = Object)]
    pub meta: Value,
}

fn place_error(e: PlaceError) -> AppError {
    match e {
        PlaceError::TooBig { .. } => AppError::TooBig(e.to_string()),
        PlaceError::NoEntrances | PlaceError::NoStreetSpace => AppError::NoRoute(e.to_string()),
        PlaceError::BadOutline(_) => AppError::InvalidValue(e.to_string()),
    }
}

fn scene_error(e: PlaceSceneError) -> AppError {
    match e {
        PlaceSceneError::TooManyAgents { .. } => AppError::TooBig(e.to_string()),
        PlaceSceneError::NoRoute(_) => AppError::NoRoute(e.to_string()),
        PlaceSceneError::BadFlow { .. } | PlaceSceneError::Bad(_) => {
            AppError::InvalidValue(e.to_string())
        }
    }
}

fn ring_of(polygon: &Value) -> Result<Vec<LonLat>, AppError> {
    let bad = |m: &str| AppError::InvalidValue(format!("place.polygon: {m}"));
    if polygon.get("type").and_then(Value::as_str) != Some("Polygon") {
        return Err(bad("must be a GeoJSON Polygon"));
    }
    let ring = polygon
        .get("coordinates")
        .and_then(Value::as_array)
        .and_then(|r| r.first())
        .and_then(Value::as_array)
        .ok_or_else(|| bad("coordinates must be [[[lon, lat], ...]]"))?;
    if ring.len() > PlaceLimits::default().max_vertices + 1 {
        return Err(AppError::TooBig(format!(
            "place.polygon has {} vertices, at most {} allowed",
            ring.len(),
            PlaceLimits::default().max_vertices
        )));
    }
    ring.iter()
        .map(|p| match p.as_array().map(|a| a.as_slice()) {
            Some([lon, lat, ..]) => match (lon.as_f64(), lat.as_f64()) {
                (Some(lon), Some(lat)) => Ok(LonLat::new(lon, lat)),
                _ => Err(bad("positions must be numbers")),
            },
            _ => Err(bad("positions must be [lon, lat]")),
        })
        .collect()
}

/// Resolves the place to an outline and a label.
fn outline_of(state: &AppState, spec: &PlaceSpec) -> Result<(PlaceOutline, String), AppError> {
    let radius = spec.radius_m.unwrap_or(DEFAULT_RADIUS_M);
    let given = [
        spec.zone.is_some(),
        spec.polygon.is_some(),
        spec.point.is_some(),
    ];
    if given.iter().filter(|g| **g).count() != 1 {
        return Err(AppError::InvalidValue(
            "place needs exactly one of zone, polygon or point".into(),
        ));
    }
    if let Some(z) = &spec.zone {
        let (i, zone) = state.city().zones.find(z).map_err(|e| match e {
            FindError::NotFound { .. } => AppError::NotFound(e.to_string()),
            FindError::Ambiguous { .. } => AppError::InvalidValue(e.to_string()),
        })?;
        let label = zone.name.clone().unwrap_or_else(|| format!("zone {i}"));
        let outline = match &zone.shape {
            ZoneShape::Point(p) => PlaceOutline::Disc {
                centre: *p,
                radius_m: radius,
            },
            ZoneShape::Polygon(rings) => PlaceOutline::Polygon(rings[0].clone()),
        };
        return Ok((outline, label));
    }
    if let Some(p) = &spec.polygon {
        return Ok((PlaceOutline::Polygon(ring_of(p)?), "polygon".into()));
    }
    let [lon, lat] = spec.point.expect("one of three");
    Ok((
        PlaceOutline::Disc {
            centre: LonLat::new(lon, lat),
            radius_m: radius,
        },
        "disc".into(),
    ))
}

fn lonlat(place: &Place, xy: [f64; 2]) -> [f64; 2] {
    let p = place.frame.unproject(xy);
    [(p.lon * 1e7).round() / 1e7, (p.lat * 1e7).round() / 1e7]
}

/// The parsed and checked request.
struct Job {
    outline: PlaceOutline,
    label: String,
    profile: String,
    peds: f64,
    pmds: f64,
    pmd_flows: Option<Vec<PmdFlowBody>>,
    pmd_type: String,
    duration_s: f64,
    seed: u64,
    sample_s: f64,
    from_routes: Option<RoutesDemandBody>,
}

fn parse(state: &AppState, bytes: &[u8]) -> Result<Job, AppError> {
    let body: PlaceBody = serde_json::from_slice(bytes)
        .map_err(|e| AppError::InvalidQuery(format!("bad place request: {e}")))?;
    let (outline, label) = outline_of(state, &body.place)?;
    let rate = |name: &str, v: Option<f64>, d: f64| {
        let v = v.unwrap_or(d);
        if v.is_finite() && (0.0..=20_000.0).contains(&v) {
            Ok(v)
        } else {
            Err(AppError::InvalidValue(format!(
                "{name} must be in [0, 20000], got {v}"
            )))
        }
    };
    let duration_s = body.duration_s.unwrap_or(120.0);
    if !(duration_s.is_finite() && duration_s > 0.0 && duration_s <= MAX_DURATION_S) {
        return Err(AppError::InvalidValue(format!(
            "duration_s must be in (0, {MAX_DURATION_S}], got {duration_s}"
        )));
    }
    let sample_s = body.sample_s.unwrap_or(0.5);
    if !(sample_s.is_finite() && (0.1..=10.0).contains(&sample_s)) {
        return Err(AppError::InvalidValue(format!(
            "sample_s must be in [0.1, 10], got {sample_s}"
        )));
    }
    if body.pmd_from_routes.is_some() && body.pmd_flows.is_some() {
        return Err(AppError::InvalidValue(
            "give pmd_flows or pmd_from_routes, not both".into(),
        ));
    }
    if let Some(r) = &body.pmd_from_routes
        && r.pairs
            .is_some_and(|p| p == 0 || p > shyway_core::place_demand::MAX_PAIRS)
    {
        return Err(AppError::TooBig(format!(
            "pmd_from_routes.pairs must be in 1..={}",
            shyway_core::place_demand::MAX_PAIRS
        )));
    }
    let pmd_type = body.pmd_type.unwrap_or_else(|| "type1".into());
    if !crate::routes::simulate::PMD_TYPES.contains(&pmd_type.as_str()) {
        return Err(AppError::InvalidValue(format!(
            "pmd_type must be type1 or type2, got {pmd_type:?}"
        )));
    }
    let profile = body.profile.unwrap_or_else(|| "type1".into());
    if !state.city().graphs.contains_key(&profile) {
        return Err(AppError::InvalidValue(format!(
            "unknown profile {profile:?}"
        )));
    }
    Ok(Job {
        outline,
        label,
        profile,
        peds: rate("pedestrians_per_hour", body.pedestrians_per_hour, 600.0)?,
        pmds: rate("pmd_per_hour", body.pmd_per_hour, 120.0)?,
        pmd_flows: body.pmd_flows,
        pmd_type,
        duration_s,
        seed: body.seed.unwrap_or(1),
        sample_s,
        from_routes: body.pmd_from_routes,
    })
}

/// One simulated demand: its flows, scene, outcome and metrics inside.
struct Run {
    name: &'static str,
    flows: Vec<PlaceFlow>,
    scene: shyway_sim::place_scene::PlaceScene,
    out: shyway_sim::Outcome,
    metrics: shyway_sim::place_scene::PlaceMetrics,
    sim_ms: f64,
}

fn simulate(
    state: &AppState,
    place: &Place,
    job: &Job,
    name: &'static str,
    flows: Vec<PlaceFlow>,
    cancel: &shyway_core::Cancel,
) -> Result<Run, AppError> {
    let limits = limits_of(&state.config().limits);
    let spec = PlaceSceneSpec {
        walls: place.walls.clone(),
        outline: place.outline.clone(),
        entrances: place
            .entrances
            .iter()
            .map(|e| SceneEntrance {
                xy: e.xy,
                inward: e.inward,
                width_m: e.width_m,
            })
            .collect(),
        flows: flows.clone(),
        duration_s: job.duration_s,
        seed: job.seed,
        grid_m: 0.5,
        max_agents: limits.max_agents.min(MAX_PLACE_AGENTS),
    };
    let mut scene = build_place_scene(&spec).map_err(scene_error)?;
    fit_horizon(&mut scene.scenario, job.duration_s, &limits);
    let t1 = Instant::now();
    let out = shyway_sim::run_until(&scene.scenario, &limits, cancel).map_err(sim_error)?;
    crate::metrics::sim_steps(out.steps);
    let sim_ms = t1.elapsed().as_secs_f64() * 1e3;
    let metrics = place_metrics(&out, &place.outline);
    Ok(Run {
        name,
        flows,
        scene,
        out,
        metrics,
        sim_ms,
    })
}

/// Clips a place scene's horizon to the step and sample budgets. The scene allows the last
/// arrival a slow crossing (three times the place's diagonal at 1 m/s), but a run stops
/// once every agent has arrived: the horizon bounds the run, it is not its length. So a
/// horizon over the budget is cut to it, as long as the arrivals' window and 30 s of
/// crossing still fit (else the run is refused, naming the limit, as before).
fn fit_horizon(scenario: &mut shyway_sim::Scenario, duration_s: f64, limits: &shyway_sim::Limits) {
    let dt = scenario.effective_dt();
    let agents = scenario.agents.len().max(1) as u64;
    let by_samples = (limits.max_samples / agents).saturating_sub(1);
    let steps = limits.max_steps.min(by_samples);
    // Half a step short of the budget: `ceil(t / dt)` then gives `steps` exactly.
    let budget_s = (steps as f64 - 0.5) * dt;
    if let Some(t) = scenario.max_time_s
        && t > budget_s
        && duration_s + 30.0 <= budget_s
    {
        scenario.max_time_s = Some(budget_s);
    }
}

/// PMD flows of one route kind's passages: each path stands for `total / routed` trips/h.
fn flows_of(d: &RouteDemand, routed: usize, total: f64, kind: &str) -> Vec<PlaceFlow> {
    let mut m: std::collections::BTreeMap<(usize, Option<usize>), usize> = Default::default();
    for p in &d.passages {
        *m.entry((p.from, p.to)).or_default() += 1;
    }
    m.into_iter()
        .map(|((from, to), n)| PlaceFlow {
            from,
            to,
            per_hour: total * n as f64 / routed.max(1) as f64,
            kind: kind.to_string(),
        })
        .collect()
}

fn run(state: &AppState, job: Job, cancel: &shyway_core::Cancel) -> Result<Response, AppError> {
    let t0 = Instant::now();
    let city = state.city();
    let graph = &city.graphs[&job.profile];
    let place = build_place(
        &job.outline,
        graph,
        &city.obstacles,
        &PlaceLimits::default(),
    )
    .map_err(place_error)?;
    let place_ms = t0.elapsed().as_secs_f64() * 1e3;
    let ne = place.entrances.len();
    let total_w: f64 = place.entrances.iter().map(|e| e.width_m).sum();
    let peds: Vec<PlaceFlow> = place
        .entrances
        .iter()
        .map(|e| PlaceFlow {
            from: e.id,
            to: None,
            per_hour: job.peds * e.width_m / total_w,
            kind: "pedestrian".into(),
        })
        .collect();
    let with = |pmd: Vec<PlaceFlow>| peds.iter().cloned().chain(pmd).collect::<Vec<_>>();
    let mut demand_meta = Value::Null;
    let mut routing_ms = 0.0;
    let runs: Vec<Run> = if let Some(r) = &job.from_routes {
        let t = Instant::now();
        let cfg = state.config();
        let params = HazardParams {
            max_detour: cfg.routing.max_detour,
            ..HazardParams::default()
        };
        let opts = DemandOptions {
            pairs: r.pairs.unwrap_or(30),
            min_m: r.min_m.unwrap_or(300.0),
            max_m: r.max_m.unwrap_or(1200.0),
            seed: r.seed.unwrap_or(1),
            box_m: cfg.routing.box_m,
            box_snap_m: cfg.routing.box_snap_m,
            snap_max_m: cfg.snap_max_m,
            params,
        };
        let d = entrance_demand_until(graph, state.bc_cache(), &city.zones, &place, &opts, cancel)
            .map_err(|e| match e {
                DemandError::Invalid(m) => AppError::InvalidValue(m),
                DemandError::Route(e) => AppError::from(e),
            })?;
        routing_ms = t.elapsed().as_secs_f64() * 1e3;
        demand_meta = json!({"pairs": opts.pairs, "routed": d.routed, "skipped": d.skipped,
            "ring_m": [opts.min_m, opts.max_m], "seed": opts.seed,
            "shortest": {"through": d.shortest.through, "per_entrance": d.shortest.per_entrance},
            "social": {"through": d.social.through, "per_entrance": d.social.per_entrance}});
        let mut runs = Vec::new();
        for (name, rd) in [("shortest", &d.shortest), ("social", &d.social)] {
            let flows = with(flows_of(rd, d.routed, job.pmds, &job.pmd_type));
            runs.push(simulate(state, &place, &job, name, flows, cancel)?);
        }
        runs
    } else {
        let mut pmd = Vec::new();
        match &job.pmd_flows {
            Some(list) => {
                for f in list {
                    if !(f.per_hour.is_finite() && (0.0..=20_000.0).contains(&f.per_hour)) {
                        return Err(AppError::InvalidValue(format!(
                            "pmd_flows per_hour must be in [0, 20000], got {}",
                            f.per_hour
                        )));
                    }
                    pmd.push(PlaceFlow {
                        from: f.from,
                        to: f.to,
                        per_hour: f.per_hour,
                        kind: job.pmd_type.clone(),
                    });
                }
            }
            None => pmd.extend(place.entrances.iter().map(|e| PlaceFlow {
                from: e.id,
                to: None,
                per_hour: job.pmds / ne as f64,
                kind: job.pmd_type.clone(),
            })),
        }
        vec![simulate(state, &place, &job, "given", with(pmd), cancel)?]
    };

    let mut features = Vec::new();
    let ring: Vec<[f64; 2]> = place.outline.iter().map(|p| lonlat(&place, *p)).collect();
    features.push(
        json!({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring]},
        "properties": {"role": "outline", "name": job.label, "mode": place.mode}}),
    );
    let walls: Vec<Value> = place
        .walls
        .iter()
        .map(|w| json!([lonlat(&place, [w[0], w[1]]), lonlat(&place, [w[2], w[3]])]))
        .collect();
    features.push(
        json!({"type": "Feature", "geometry": {"type": "MultiLineString", "coordinates": walls},
        "properties": {"role": "walls", "segments": place.walls.len()}}),
    );
    for o in place.obstacles.iter().chain(&place.walkable_areas) {
        let pts: Vec<[f64; 2]> = o.points.iter().map(|p| lonlat(&place, *p)).collect();
        let closed = pts.len() >= 4 && pts.first() == pts.last();
        let geometry = if closed {
            json!({"type": "Polygon", "coordinates": [pts]})
        } else {
            json!({"type": "LineString", "coordinates": pts})
        };
        features.push(json!({"type": "Feature", "geometry": geometry,
            "properties": {"role": o.kind, "tag": o.tag, "osm": format!("way/{}", o.way_id)}}));
    }
    for s in &place.street_space {
        let pts: Vec<[f64; 2]> = s.iter().map(|p| lonlat(&place, *p)).collect();
        features.push(
            json!({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [pts]},
            "properties": {"role": "street_space"}}),
        );
    }
    for e in &place.entrances {
        let count = |r: &Run, out: bool| {
            r.scene
                .arrivals
                .iter()
                .filter(|a| if out { a.to == e.id } else { a.from == e.id })
                .count()
        };
        let arrivals: serde_json::Map<String, Value> = runs
            .iter()
            .map(|r| {
                (
                    r.name.to_string(),
                    json!({"in": count(r, false), "out": count(r, true)}),
                )
            })
            .collect();
        features.push(json!({"type": "Feature",
            "geometry": {"type": "Point", "coordinates": lonlat(&place, e.xy)},
            "properties": {"role": "entrance", "id": e.id, "width_m": e.width_m,
                "highway": e.highway, "name": e.name, "inward": e.inward, "agents": arrivals}}));
    }
    let mut runs_meta = serde_json::Map::new();
    for r in &runs {
        let out = &r.out;
        let every = ((job.sample_s / out.dt).round() as usize).max(1);
        for (i, (a, arr)) in out.agents.iter().zip(&r.scene.arrivals).enumerate() {
            // From the first sample inside the outline to the last: the approach queue
            // outside is how the sim staggers arrivals, not part of the place.
            let inside: Vec<usize> = a
                .samples
                .iter()
                .enumerate()
                .filter(|(_, p)| shyway_sim::place_scene::point_in_ring(**p, &place.outline))
                .map(|(k, _)| k)
                .collect();
            let (Some(&first), Some(&last)) = (inside.first(), inside.last()) else {
                continue;
            };
            let mut ks: Vec<usize> = (first..=last).step_by(every).collect();
            if ks.last() != Some(&last) {
                ks.push(last);
            }
            let mut coords: Vec<[f64; 2]> =
                ks.iter().map(|k| lonlat(&place, a.samples[*k])).collect();
            if coords.len() == 1 {
                coords.push(coords[0]);
                ks.push(ks[0]);
            }
            let times: Vec<f64> = ks
                .iter()
                .map(|k| (*k as f64 * out.dt * 100.0).round() / 100.0)
                .collect();
            features.push(json!({"type": "Feature",
                "geometry": {"type": "LineString", "coordinates": coords},
                "properties": {"role": "trajectory", "run": r.name, "agent": i, "kind": a.kind,
                    "is_pmd": a.is_pmd, "from": arr.from, "to": arr.to,
                    "due_s": (arr.at_s * 100.0).round() / 100.0,
                    "arrived": a.arrival_s.is_some(), "times_s": times}}));
        }
        let mut metrics =
            serde_json::to_value(&out.metrics).map_err(|e| AppError::Internal(e.to_string()))?;
        if let Some(m) = metrics.as_object_mut() {
            // Per-agent rows double the answer; the trajectories carry what the page needs.
            m.remove("per_agent");
        }
        let pmd_in: f64 = r
            .flows
            .iter()
            .filter(|f| f.kind != "pedestrian")
            .map(|f| f.per_hour)
            .sum();
        runs_meta.insert(
            r.name.to_string(),
            json!({"place_metrics": r.metrics, "metrics": metrics,
                "pmd_per_hour_in": (pmd_in * 10.0).round() / 10.0 + 0.0,
                "agents": r.scene.arrivals.len(), "unroutable": r.scene.unroutable,
                "sim_ms": r.sim_ms.round()}),
        );
    }
    let meta = json!({
        "place": {
            "name": job.label, "mode": place.mode, "profile": job.profile,
            "area_m2": place.area_m2.round(), "walkable_m2": place.walkable_m2.round(),
            "entrances": ne, "obstacles": place.obstacles.len(),
            "walkable_areas": place.walkable_areas.len(), "wall_segments": place.walls.len(),
            "origin": [place.frame.origin().lon, place.frame.origin().lat],
        },
        "demand": {
            "pedestrians_per_hour": job.peds, "pmd_per_hour": job.pmds, "pmd_type": job.pmd_type,
            "duration_s": job.duration_s, "seed": job.seed, "from_routes": demand_meta,
        },
        "dt_s": runs[0].out.dt,
        "runs": runs_meta,
        "timings_ms": {"place_ms": place_ms.round(), "routing_ms": routing_ms.round(),
            "total_ms": (t0.elapsed().as_secs_f64() * 1e3).round()},
    });
    let body = PlaceCollection {
        kind: "FeatureCollection".into(),
        features,
        meta,
    };
    let bytes = serde_json::to_vec(&body).map_err(|e| AppError::Internal(e.to_string()))?;
    let mut r = Response::new(axum::body::Body::from(bytes));
    r.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/geo+json"),
    );
    Ok(r)
}

/// `POST /simulate/place`.
#[utoipa::path(post, path = "/simulate/place", tag = "simulation",
    summary = "Run the simulation on a real place of the map (a zone, a polygon or a disc)",
    request_body(content = PlaceBody, content_type = "application/json"),
    responses(
        (status = 200, description = "Outline, walls, obstacles, entrances, trajectories and metrics", content(
            (PlaceCollection = "application/geo+json"),
        )),
        (status = 400, description = "Malformed, invalid or too large request", body = ErrorBody),
        (status = 404, description = "No such zone", body = ErrorBody),
        (status = 413, description = "Body over the limit", body = ErrorBody),
        (status = 415, description = "Not application/json", body = ErrorBody),
        (status = 422, description = "The place has no entrances or no street space", body = ErrorBody),
        (status = 503, description = "Overloaded, timed out or shutting down; see Retry-After", body = ErrorBody),
    ))]
pub async fn post_simulate_place(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Body,
) -> Result<Response, AppError> {
    let body = read_json(&headers, body, state.config().limits.max_body_bytes).await?;
    let job = parse(&state, &body)?;
    let st = state.clone();
    state
        .work()
        .run("simulation", move |cancel| run(&st, job, cancel))
        .await
}

#[cfg(test)]
mod tests {
    use super::fit_horizon;

    fn scenario(max_time_s: f64, agents: usize) -> shyway_sim::Scenario {
        let agent = serde_json::json!(
            {"position": [0, 0], "velocity": [1, 0], "goal": [10, 0], "kind": "type1"}
        );
        serde_json::from_value(serde_json::json!({
            "agents": vec![agent; agents],
            "max_time_s": max_time_s,
        }))
        .unwrap()
    }

    #[test]
    fn a_slow_crossing_allowance_is_cut_to_the_budget_but_never_the_arrivals_window() {
        let limits = shyway_sim::Limits {
            max_steps: 2_000,
            max_samples: 1_000_000,
            ..shyway_sim::Limits::default()
        };
        let mut s = scenario(1_000.0, 10);
        let dt = s.effective_dt();
        fit_horizon(&mut s, 10.0, &limits);
        let steps = (s.max_time_s.unwrap() / dt - 1e-9).ceil() as u64;
        assert_eq!(steps, 2_000, "{:?} at dt {dt}", s.max_time_s);
        // Samples bind first with many agents: 1,000 agents x (999 + 1) samples.
        let mut s = scenario(1_000.0, 1_000);
        fit_horizon(&mut s, 10.0, &limits);
        let steps = (s.max_time_s.unwrap() / dt - 1e-9).ceil() as u64;
        assert_eq!(steps, 999);
        // An arrivals' window longer than the budget is left for the limit to refuse.
        let mut s = scenario(1_000.0, 10);
        fit_horizon(&mut s, 2_000.0 * dt, &limits);
        assert_eq!(s.max_time_s, Some(1_000.0));
        // Within the budget: untouched.
        let mut s = scenario(40.0, 10);
        fit_horizon(&mut s, 10.0, &limits);
        assert_eq!(s.max_time_s, Some(40.0));
    }
}
