//! A [`Scenario`] from plain place geometry: walls, entrances and arrival flows per entrance
//! (local metres, x east, y north). The caller (the server, from core's map places) does the
//! map work; this module knows only segments and points.
//!
//! * **Arrivals.** Each [`PlaceFlow`] sends `per_hour` agents of one kind through an entrance
//!   during `duration_s`, at even headways `3600 / per_hour` s with a seeded random phase. The
//!   simulation starts every agent at t = 0, so an agent due at time `t` starts on the
//!   street axis outside its entrance, `speed x t` metres upstream (plus 1 m), and walks in:
//!   it crosses the entrance at about its arrival time. Outside the outline there are no walls.
//! * **Routes.** Social force agents walk straight at their goal, which fails in a non-convex
//!   place. A grid of `grid_m` cells (cells within [`CLEARANCE_M`] of a wall blocked, entrance
//!   gaps closed) gives a shortest path from the entrance to the destination entrance; its
//!   line-of-sight corners become the agent's waypoints. The goal is 1.5 m outside the
//!   destination gap; agents leave on arrival.
//! * **Metrics inside the place** ([`place_metrics`]): only samples with both agents inside
//!   the outline count, so the queue on the approach does not.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::collections::BinaryHeap;

use crate::geom::V2;
use crate::outcome::Outcome;
use crate::scenario::{AgentSpec, Scenario};
use crate::types::builtin_types;

/// Cells closer than this to a wall are not walkable for the route grid, m.
pub const CLEARANCE_M: f64 = 0.45;
/// Most route-grid cells; a coarser cell is used above.
pub const MAX_GRID_CELLS: usize = 300_000;

/// Errors of [`build_place_scene`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlaceSceneError {
    /// A flow names an entrance that does not exist or has a bad rate.
    #[error("flow {index}: {reason}")]
    BadFlow {
        /// Index of the flow.
        index: usize,
        /// What is wrong.
        reason: String,
    },
    /// The flows ask for more agents than allowed.
    #[error("the flows make {n} agents in {duration_s} s, at most {max} allowed")]
    TooManyAgents {
        /// Agents asked for.
        n: usize,
        /// Limit.
        max: usize,
        /// Duration, s.
        duration_s: f64,
    },
    /// The place needs two entrances connected inside it.
    #[error("{0}")]
    NoRoute(String),
    /// Bad duration or geometry.
    #[error("{0}")]
    Bad(String),
}

/// One entrance: the centre of its gap, the unit vector into the place, its width.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SceneEntrance {
    /// Gap centre, m.
    pub xy: V2,
    /// Unit vector pointing into the place.
    pub inward: V2,
    /// Gap width, m.
    pub width_m: f64,
}

/// Agents of one kind entering through one entrance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlaceFlow {
    /// Entrance index.
    pub from: usize,
    /// Destination entrance; `None` = a random other entrance reachable from `from`.
    pub to: Option<usize>,
    /// Arrivals per hour.
    pub per_hour: f64,
    /// Agent kind (`pedestrian`, `type1`, `type2`).
    pub kind: String,
}

/// What [`build_place_scene`] needs.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaceSceneSpec {
    /// Wall segments `[x1, y1, x2, y2]`.
    pub walls: Vec<[f64; 4]>,
    /// The place's outline (closed ring), for the metrics inside it.
    pub outline: Vec<V2>,
    /// Entrances.
    pub entrances: Vec<SceneEntrance>,
    /// Arrival flows.
    pub flows: Vec<PlaceFlow>,
    /// Arrivals happen during `[0, duration_s)`, s.
    pub duration_s: f64,
    /// Seed of phases, lateral offsets and random destinations.
    pub seed: u64,
    /// Route grid cell, m (default 1).
    pub grid_m: f64,
    /// Most agents.
    pub max_agents: usize,
}

/// One agent's place in the flows.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Arrival {
    /// Entrance it comes in through.
    pub from: usize,
    /// Entrance it leaves through.
    pub to: usize,
    /// When it reaches its entrance, s.
    pub at_s: f64,
}

/// The scenario and what each agent is.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaceScene {
    /// The scenario to run (agents in arrival order per flow).
    pub scenario: Scenario,
    /// Per agent, in scenario order.
    pub arrivals: Vec<Arrival>,
    /// Arrivals dropped because their entrance reaches no other entrance inside the place.
    pub unroutable: usize,
}

struct Grid {
    x0: f64,
    y0: f64,
    cell: f64,
    nx: usize,
    ny: usize,
    free: Vec<bool>,
}

fn seg_dist(p: V2, s: &[f64; 4]) -> f64 {
    crate::geom::norm(crate::geom::sub(
        p,
        crate::geom::nearest_on_segment(p, [s[0], s[1]], [s[2], s[3]]),
    ))
}

impl Grid {
    fn new(walls: &[[f64; 4]], closed: &[[f64; 4]], pts: &[V2], cell: f64) -> Grid {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let mut grow = |p: V2| {
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        };
        for s in walls.iter().chain(closed) {
            grow([s[0], s[1]]);
            grow([s[2], s[3]]);
        }
        for p in pts {
            grow(*p);
        }
        let mut cell = cell.max(0.25);
        let span = [hi[0] - lo[0] + 2.0, hi[1] - lo[1] + 2.0];
        while (span[0] / cell).ceil() * (span[1] / cell).ceil() > MAX_GRID_CELLS as f64 {
            cell *= 1.5;
        }
        let (nx, ny) = (
            (span[0] / cell).ceil() as usize + 1,
            (span[1] / cell).ceil() as usize + 1,
        );
        let mut g = Grid {
            x0: lo[0] - 1.0,
            y0: lo[1] - 1.0,
            cell,
            nx,
            ny,
            free: vec![true; nx * ny],
        };
        let reach = CLEARANCE_M.max(cell * 0.5);
        for s in walls.iter().chain(closed) {
            let (ax, bx) = (s[0].min(s[2]) - reach, s[0].max(s[2]) + reach);
            let (ay, by) = (s[1].min(s[3]) - reach, s[1].max(s[3]) + reach);
            let (i0, j0) = g.ij([ax, ay]);
            let (i1, j1) = g.ij([bx, by]);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    if seg_dist(g.centre(i, j), s) < reach {
                        g.free[j * g.nx + i] = false;
                    }
                }
            }
        }
        g
    }
    fn ij(&self, p: V2) -> (usize, usize) {
        let i = ((p[0] - self.x0) / self.cell)
            .floor()
            .clamp(0.0, (self.nx - 1) as f64);
        let j = ((p[1] - self.y0) / self.cell)
            .floor()
            .clamp(0.0, (self.ny - 1) as f64);
        (i as usize, j as usize)
    }
    fn centre(&self, i: usize, j: usize) -> V2 {
        [
            self.x0 + (i as f64 + 0.5) * self.cell,
            self.y0 + (j as f64 + 0.5) * self.cell,
        ]
    }
    /// The nearest free cell to `p` within a few cells.
    fn free_near(&self, p: V2) -> Option<usize> {
        let (i, j) = self.ij(p);
        let mut best: Option<(f64, usize)> = None;
        for dj in -3i64..=3 {
            for di in -3i64..=3 {
                let (ii, jj) = (i as i64 + di, j as i64 + dj);
                if ii < 0 || jj < 0 || ii >= self.nx as i64 || jj >= self.ny as i64 {
                    continue;
                }
                let k = jj as usize * self.nx + ii as usize;
                if self.free[k] {
                    let c = self.centre(ii as usize, jj as usize);
                    let d = (c[0] - p[0]).hypot(c[1] - p[1]);
                    if best.is_none_or(|b| d < b.0) {
                        best = Some((d, k));
                    }
                }
            }
        }
        best.map(|b| b.1)
    }
    /// Grid distances (m) from cell `src` over free cells, 8-connected.
    fn field(&self, src: usize) -> Vec<f64> {
        let mut dist = vec![f64::INFINITY; self.free.len()];
        let mut heap = BinaryHeap::new();
        dist[src] = 0.0;
        heap.push((std::cmp::Reverse(0u64), src));
        let diag = std::f64::consts::SQRT_2;
        while let Some((std::cmp::Reverse(dq), k)) = heap.pop() {
            let d = dq as f64 / 1000.0;
            if d > dist[k] + 1e-9 {
                continue;
            }
            let (i, j) = ((k % self.nx) as i64, (k / self.nx) as i64);
            for (di, dj, w) in [
                (1, 0, 1.0),
                (-1, 0, 1.0),
                (0, 1, 1.0),
                (0, -1, 1.0),
                (1, 1, diag),
                (1, -1, diag),
                (-1, 1, diag),
                (-1, -1, diag),
            ] {
                let (ii, jj) = (i + di, j + dj);
                if ii < 0 || jj < 0 || ii >= self.nx as i64 || jj >= self.ny as i64 {
                    continue;
                }
                let kk = jj as usize * self.nx + ii as usize;
                // No corner cutting past a blocked cell.
                if !self.free[kk]
                    || !self.free[j as usize * self.nx + ii as usize]
                    || !self.free[jj as usize * self.nx + i as usize]
                {
                    continue;
                }
                let nd = d + w * self.cell;
                if nd < dist[kk] {
                    dist[kk] = nd;
                    heap.push((std::cmp::Reverse((nd * 1000.0) as u64), kk));
                }
            }
        }
        dist
    }
    fn clear_line(&self, a: V2, b: V2) -> bool {
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let n = (len / (self.cell * 0.4)).ceil().max(1.0) as usize;
        (0..=n).all(|s| {
            let t = s as f64 / n as f64;
            let (i, j) = self.ij([a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]);
            self.free[j * self.nx + i]
        })
    }
    /// Waypoints from cell `start` down the field to its source, corners only.
    fn path(&self, field: &[f64], start: usize) -> Option<Vec<V2>> {
        if !field[start].is_finite() {
            return None;
        }
        let mut cells = vec![start];
        let mut k = start;
        while field[k] > 0.0 {
            let (i, j) = ((k % self.nx) as i64, (k / self.nx) as i64);
            let mut next = k;
            for dj in -1..=1 {
                for di in -1..=1 {
                    let (ii, jj) = (i + di, j + dj);
                    if ii < 0 || jj < 0 || ii >= self.nx as i64 || jj >= self.ny as i64 {
                        continue;
                    }
                    let kk = jj as usize * self.nx + ii as usize;
                    if field[kk] < field[next] {
                        next = kk;
                    }
                }
            }
            if next == k || cells.len() > self.free.len() {
                break;
            }
            cells.push(next);
            k = next;
        }
        let pts: Vec<V2> = cells
            .iter()
            .map(|k| self.centre(k % self.nx, k / self.nx))
            .collect();
        // String pulling: keep a point only when the straight line past it is blocked.
        let mut out = Vec::new();
        let mut anchor = pts[0];
        let mut last = pts[0];
        for p in pts.iter().skip(1) {
            if !self.clear_line(anchor, *p) {
                out.push(last);
                anchor = last;
            }
            last = *p;
        }
        Some(out)
    }
}

fn speed_of(kind: &str) -> f64 {
    builtin_types().get(kind).map_or(1.3, |t| t.desired_speed)
}

/// Builds the scenario; see the module docs.
pub fn build_place_scene(spec: &PlaceSceneSpec) -> Result<PlaceScene, PlaceSceneError> {
    if !(spec.duration_s.is_finite() && spec.duration_s > 0.0 && spec.duration_s <= 3600.0) {
        return Err(PlaceSceneError::Bad(format!(
            "duration_s must be in (0, 3600], got {}",
            spec.duration_s
        )));
    }
    let ne = spec.entrances.len();
    if ne < 2 {
        return Err(PlaceSceneError::NoRoute(format!(
            "the place has {ne} entrance(s); agents need at least two to walk through it"
        )));
    }
    let kinds = builtin_types();
    let mut total = 0usize;
    for (i, f) in spec.flows.iter().enumerate() {
        let bad = |reason: String| PlaceSceneError::BadFlow { index: i, reason };
        if f.from >= ne || f.to.is_some_and(|t| t >= ne || t == f.from) {
            return Err(bad(format!(
                "entrances are 0..{}, got from {} to {:?}",
                ne - 1,
                f.from,
                f.to
            )));
        }
        if !(f.per_hour.is_finite() && f.per_hour >= 0.0) {
            return Err(bad(format!("per_hour must be >= 0, got {}", f.per_hour)));
        }
        if !kinds.contains_key(&f.kind) {
            return Err(bad(format!("unknown kind {:?}", f.kind)));
        }
        total += (f.per_hour * spec.duration_s / 3600.0).ceil() as usize;
    }
    if total > spec.max_agents {
        return Err(PlaceSceneError::TooManyAgents {
            n: total,
            max: spec.max_agents,
            duration_s: spec.duration_s,
        });
    }
    // Each entrance's inner point, 1.5 m in, and the gap closed for the route grid.
    let inner: Vec<V2> = spec
        .entrances
        .iter()
        .map(|e| [e.xy[0] + e.inward[0] * 1.5, e.xy[1] + e.inward[1] * 1.5])
        .collect();
    let closed: Vec<[f64; 4]> = spec
        .entrances
        .iter()
        .map(|e| {
            let t = [-e.inward[1], e.inward[0]];
            let h = e.width_m / 2.0 + 0.2;
            [
                e.xy[0] - t[0] * h,
                e.xy[1] - t[1] * h,
                e.xy[0] + t[0] * h,
                e.xy[1] + t[1] * h,
            ]
        })
        .collect();
    let grid = Grid::new(&spec.walls, &closed, &inner, spec.grid_m);
    let cells: Vec<Option<usize>> = inner.iter().map(|p| grid.free_near(*p)).collect();
    let fields: Vec<Option<Vec<f64>>> = cells.iter().map(|c| c.map(|c| grid.field(c))).collect();
    let reach = |a: usize, b: usize| -> bool {
        matches!((&fields[b], cells[a]), (Some(f), Some(c)) if f[c].is_finite())
    };

    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut agents = Vec::new();
    let mut arrivals = Vec::new();
    let mut unroutable = 0;
    for f in &spec.flows {
        if f.per_hour <= 0.0 {
            continue;
        }
        let headway = 3600.0 / f.per_hour;
        let mut t = rng.random_range(0.0..1.0) * headway.min(spec.duration_s);
        let e = spec.entrances[f.from];
        let speed = speed_of(&f.kind);
        while t < spec.duration_s {
            let to = match f.to {
                Some(to) if reach(f.from, to) => Some(to),
                Some(_) => None,
                None => {
                    let options: Vec<usize> = (0..ne)
                        .filter(|&b| b != f.from && reach(f.from, b))
                        .collect();
                    (!options.is_empty()).then(|| options[rng.random_range(0..options.len())])
                }
            };
            let Some(to) = to else {
                unroutable += 1;
                t += headway;
                continue;
            };
            let field = fields[to].as_ref().expect("reachable");
            let mut waypoints = grid
                .path(field, cells[f.from].expect("reachable"))
                .unwrap_or_default();
            waypoints.insert(0, inner[f.from]);
            waypoints.push(inner[to]);
            let g = spec.entrances[to];
            let goal = [g.xy[0] - g.inward[0] * 1.5, g.xy[1] - g.inward[1] * 1.5];
            let lateral = (e.width_m / 2.0 - 0.5).max(0.0);
            let off = if lateral > 0.0 {
                rng.random_range(-lateral..lateral)
            } else {
                0.0
            };
            let tan = [-e.inward[1], e.inward[0]];
            let back = 1.0 + speed * t;
            let position = [
                e.xy[0] - e.inward[0] * back + tan[0] * off,
                e.xy[1] - e.inward[1] * back + tan[1] * off,
            ];
            agents.push(AgentSpec {
                position,
                velocity: [e.inward[0] * speed, e.inward[1] * speed],
                goal,
                kind: f.kind.clone(),
                group: None,
                tau: None,
                desired_speed: None,
                waypoints,
                gate: None,
            });
            arrivals.push(Arrival {
                from: f.from,
                to,
                at_s: t,
            });
            t += headway;
        }
    }
    if agents.is_empty() {
        return Err(PlaceSceneError::NoRoute(if unroutable > 0 {
            format!("none of the {unroutable} arrivals can reach another entrance inside the place")
        } else {
            "the flows bring no agents in the duration".to_string()
        }));
    }
    // Long enough for the last arrival to cross the place slowly.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &spec.outline {
        lo = [lo[0].min(p[0]), lo[1].min(p[1])];
        hi = [hi[0].max(p[0]), hi[1].max(p[1])];
    }
    let diag = (hi[0] - lo[0]).hypot(hi[1] - lo[1]);
    // Built through serde so fields added to `Scenario` later keep their defaults here.
    let mut scenario: Scenario = serde_json::from_value(serde_json::json!({
        "agents": [],
        "obstacles": spec.walls,
        "model": "paper",
        "max_time_s": (spec.duration_s + 3.0 * diag / 1.0 + 30.0).ceil(),
        "seed": spec.seed,
        "leave_on_arrival": true,
        "stop_when_arrived": true,
    }))
    .map_err(|e| PlaceSceneError::Bad(format!("scenario: {e}")))?;
    scenario.agents = agents;
    Ok(PlaceScene {
        scenario,
        arrivals,
        unroutable,
    })
}

/// Whether `p` lies inside the closed `ring` (even-odd rule; the first point repeated last).
pub fn point_in_ring(p: V2, ring: &[V2]) -> bool {
    let mut inside = false;
    for w in ring.windows(2) {
        let (a, b) = (w[0], w[1]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Conflict metrics inside a place's outline, what a planner compares between demands.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlaceMetrics {
    /// Agents run.
    pub agents: usize,
    /// PMDs among them.
    pub pmds: usize,
    /// Agents that reached their destination entrance.
    pub arrived: usize,
    /// Shy distance used (gap between bodies), m.
    pub shy_distance_m: f64,
    /// Distinct PMD-pedestrian pairs that came closer than the shy distance inside.
    pub pmd_pedestrian_encounters: usize,
    /// Time PMD-pedestrian pairs spent below the shy distance inside, pair-s.
    pub pmd_pedestrian_below_shy_s: f64,
    /// Distinct PMD-PMD pairs below the shy distance inside.
    pub pmd_pmd_encounters: usize,
    /// Distinct pedestrian-pedestrian pairs below the shy distance inside.
    pub pedestrian_encounters: usize,
    /// Smallest PMD-pedestrian body gap inside, m.
    pub closest_pmd_pedestrian_gap_m: Option<f64>,
    /// Mean time PMDs spent inside, s (arrived PMDs).
    pub pmd_mean_time_inside_s: Option<f64>,
    /// Mean time pedestrians spent inside, s (arrived pedestrians).
    pub pedestrian_mean_time_inside_s: Option<f64>,
    /// Encounters per 100 PMDs.
    pub encounters_per_100_pmds: Option<f64>,
    /// PMD-pedestrian encounters per hour of the time anyone was inside (`None` if nobody was).
    pub pmd_pedestrian_encounters_per_hour: Option<f64>,
    /// Crossings of a PMD's path with a pedestrian's path inside (each point where the two
    /// polylines of 0.1 s samples cross counts once).
    pub pmd_pedestrian_crossings: usize,
    /// Smallest post-encroachment time over those crossings, s: the time between the first
    /// of the two passing the crossing point and the second (Allen et al. 1978).
    pub min_pmd_pedestrian_pet_s: Option<f64>,
    /// Crossings with a post-encroachment time below [`PET_SEVERE_S`].
    pub pmd_pedestrian_crossings_pet_below_1s: usize,
    /// Mean speed of PMDs while inside, m/s.
    pub pmd_mean_speed_inside_mps: Option<f64>,
    /// Mean speed of pedestrians while inside, m/s.
    pub pedestrian_mean_speed_inside_mps: Option<f64>,
    /// Share of the PMDs' time inside spent below half their kind's desired speed (a speed
    /// drop: braking or weaving behind pedestrians).
    pub pmd_slowed_share: Option<f64>,
    /// Mean number of agents per m^2 of the outline's area over the time anyone was inside.
    pub mean_density_per_m2: Option<f64>,
    /// Largest local density: agents within [`LOCAL_DENSITY_RADIUS_M`] of an agent inside
    /// (itself included) per m^2 of that disc, at any step.
    pub peak_local_density_per_m2: f64,
}

/// Post-encroachment time below which a crossing counts as severe, s (the usual threshold for
/// serious conflicts in PET studies).
pub const PET_SEVERE_S: f64 = 1.0;

/// Radius of the disc of the local density, m.
pub const LOCAL_DENSITY_RADIUS_M: f64 = 2.0;

/// Area of a closed ring (shoelace), m^2.
fn ring_area(ring: &[V2]) -> f64 {
    ring.windows(2)
        .map(|w| w[0][0] * w[1][1] - w[1][0] * w[0][1])
        .sum::<f64>()
        .abs()
        / 2.0
}

/// Where segments `p0 p1` and `q0 q1` cross: the parameters `(s, u)` along each, in [0, 1].
fn segment_crossing(p0: V2, p1: V2, q0: V2, q1: V2) -> Option<(f64, f64)> {
    let r = [p1[0] - p0[0], p1[1] - p0[1]];
    let d = [q1[0] - q0[0], q1[1] - q0[1]];
    let den = r[0] * d[1] - r[1] * d[0];
    if den == 0.0 {
        return None; // parallel or a standing agent
    }
    let w = [q0[0] - p0[0], q0[1] - p0[1]];
    let s = (w[0] * d[1] - w[1] * d[0]) / den;
    let u = (w[0] * r[1] - w[1] * r[0]) / den;
    ((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&u)).then_some((s, u))
}

/// Post-encroachment times of the crossings of PMD and pedestrian paths inside `outline`:
/// pedestrian path segments are binned in a 1 m grid, each PMD segment is tested against the
/// segments of the cells its bounding box touches, and a crossing of each PMD-pedestrian pair
/// is counted once per pair of segments.
fn crossing_pets(out: &Outcome, live: &[usize], outline: &[V2]) -> Vec<f64> {
    const CELL: f64 = 1.0;
    let cell = |x: f64| (x / CELL).floor() as i64;
    // The grid cells a segment's bounding box touches.
    let cells = |w: &[V2]| {
        let (x0, x1) = (cell(w[0][0].min(w[1][0])), cell(w[0][0].max(w[1][0])));
        let (y0, y1) = (cell(w[0][1].min(w[1][1])), cell(w[0][1].max(w[1][1])));
        (x0..=x1).flat_map(move |cx| (y0..=y1).map(move |cy| (cx, cy)))
    };
    let segs = |i: usize| {
        let s = &out.agents[i].samples[..live[i]];
        s.windows(2).enumerate().filter(|(_, w)| w[0] != w[1])
    };
    let mut grid: std::collections::HashMap<(i64, i64), Vec<(usize, usize)>> =
        std::collections::HashMap::new();
    for (i, _) in out.agents.iter().enumerate().filter(|(_, a)| !a.is_pmd) {
        for (k, w) in segs(i) {
            for c in cells(w) {
                grid.entry(c).or_default().push((i, k));
            }
        }
    }
    let mut pets = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for (i, _) in out.agents.iter().enumerate().filter(|(_, a)| a.is_pmd) {
        for (k, w) in segs(i) {
            seen.clear();
            for c in cells(w) {
                for &(j, m) in grid.get(&c).map_or(&[][..], |v| &v[..]) {
                    if !seen.insert((j, m)) {
                        continue;
                    }
                    let q = &out.agents[j].samples[m..m + 2];
                    let Some((s, u)) = segment_crossing(w[0], w[1], q[0], q[1]) else {
                        continue;
                    };
                    let at = [
                        w[0][0] + s * (w[1][0] - w[0][0]),
                        w[0][1] + s * (w[1][1] - w[0][1]),
                    ];
                    if point_in_ring(at, outline) {
                        let (ti, tj) = ((k as f64 + s) * out.dt, (m as f64 + u) * out.dt);
                        pets.push((ti - tj).abs());
                    }
                }
            }
        }
    }
    pets
}

/// Per agent, how many of its samples are live: an agent that left stops recording, so its
/// last sample (where it arrived) is not a position it keeps standing at.
fn live_samples(out: &Outcome) -> Vec<usize> {
    out.agents
        .iter()
        .map(|a| match a.arrival_s {
            Some(_) => a.samples.len().saturating_sub(1),
            None => a.samples.len(),
        })
        .collect()
}

/// Computes [`PlaceMetrics`] from a recorded outcome; `outline` is the closed ring.
pub fn place_metrics(out: &Outcome, outline: &[V2]) -> PlaceMetrics {
    let kinds = builtin_types();
    let radius: Vec<f64> = out
        .agents
        .iter()
        .map(|a| kinds.get(&a.kind).map_or(0.3, |t| t.radius))
        .collect();
    let shy = out.metrics.shy_distance_m;
    let n = out.agents.len();
    let steps = out
        .agents
        .iter()
        .map(|a| a.samples.len())
        .max()
        .unwrap_or(0);
    let live = live_samples(out);
    let desired: Vec<f64> = out
        .agents
        .iter()
        .map(|a| kinds.get(&a.kind).map_or(1.3, |t| t.desired_speed))
        .collect();
    let area = ring_area(outline);
    let mut pairs = std::collections::BTreeSet::new();
    let mut below_pp = 0.0;
    let mut closest: Option<f64> = None;
    let mut time_inside = vec![0.0; n];
    let mut now_inside = Vec::with_capacity(n);
    let mut near = Vec::with_capacity(n);
    let (mut occupied_steps, mut inside_sum) = (0usize, 0usize);
    let mut peak_near = 0usize;
    // (distance, time) moved inside, and time below half the desired speed, per PMD / not
    let mut moved = [(0.0f64, 0.0f64); 2];
    let mut slowed_s = 0.0;
    for k in 0..steps {
        now_inside.clear();
        for (i, a) in out.agents.iter().enumerate() {
            if k < live[i]
                && let Some(p) = a.samples.get(k)
                && point_in_ring(*p, outline)
            {
                now_inside.push((i, *p));
                time_inside[i] += out.dt;
                if let Some(q) = a.samples.get(k + 1).filter(|_| k + 1 < live[i]) {
                    let step = (q[0] - p[0]).hypot(q[1] - p[1]);
                    let m = &mut moved[usize::from(a.is_pmd)];
                    m.0 += step;
                    m.1 += out.dt;
                    if a.is_pmd && step / out.dt < 0.5 * desired[i] {
                        slowed_s += out.dt;
                    }
                }
            }
        }
        if !now_inside.is_empty() {
            occupied_steps += 1;
            inside_sum += now_inside.len();
        }
        near.clear();
        near.resize(now_inside.len(), 1usize);
        for x in 0..now_inside.len() {
            for y in x + 1..now_inside.len() {
                let ((i, p), (j, q)) = (now_inside[x], now_inside[y]);
                let dist = (p[0] - q[0]).hypot(p[1] - q[1]);
                if dist <= LOCAL_DENSITY_RADIUS_M {
                    near[x] += 1;
                    near[y] += 1;
                }
                let gap = dist - radius[i] - radius[j];
                let (pi, pj) = (out.agents[i].is_pmd, out.agents[j].is_pmd);
                if pi != pj {
                    closest = Some(closest.map_or(gap, |c: f64| c.min(gap)));
                }
                if gap < shy {
                    pairs.insert((i, j));
                    if pi != pj {
                        below_pp += out.dt;
                    }
                }
            }
        }
        peak_near = peak_near.max(near.iter().copied().max().unwrap_or(0));
    }
    let pets = crossing_pets(out, &live, outline);
    let occupied_s = occupied_steps as f64 * out.dt;
    let mean_speed = |m: (f64, f64)| (m.1 > 0.0).then(|| m.0 / m.1);
    let (mut pp, mut mm, mut hh) = (0, 0, 0);
    for (i, j) in &pairs {
        match (out.agents[*i].is_pmd, out.agents[*j].is_pmd) {
            (true, true) => mm += 1,
            (false, false) => hh += 1,
            _ => pp += 1,
        }
    }
    let mean = |pmd: bool| {
        let v: Vec<f64> = out
            .agents
            .iter()
            .zip(&time_inside)
            .filter(|(a, _)| a.is_pmd == pmd && a.arrival_s.is_some())
            .map(|(_, t)| *t)
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let pmds = out.agents.iter().filter(|a| a.is_pmd).count();
    PlaceMetrics {
        agents: n,
        pmds,
        arrived: out.agents.iter().filter(|a| a.arrival_s.is_some()).count(),
        shy_distance_m: shy,
        pmd_pedestrian_encounters: pp,
        pmd_pedestrian_below_shy_s: below_pp,
        pmd_pmd_encounters: mm,
        pedestrian_encounters: hh,
        closest_pmd_pedestrian_gap_m: closest,
        pmd_mean_time_inside_s: mean(true),
        pedestrian_mean_time_inside_s: mean(false),
        encounters_per_100_pmds: (pmds > 0).then(|| 100.0 * pp as f64 / pmds as f64),
        pmd_pedestrian_encounters_per_hour: (occupied_s > 0.0)
            .then(|| pp as f64 * 3600.0 / occupied_s),
        pmd_pedestrian_crossings: pets.len(),
        min_pmd_pedestrian_pet_s: pets.iter().copied().reduce(f64::min),
        pmd_pedestrian_crossings_pet_below_1s: pets.iter().filter(|&&t| t < PET_SEVERE_S).count(),
        pmd_mean_speed_inside_mps: mean_speed(moved[1]),
        pedestrian_mean_speed_inside_mps: mean_speed(moved[0]),
        pmd_slowed_share: (moved[1].1 > 0.0).then(|| slowed_s / moved[1].1),
        mean_density_per_m2: (occupied_steps > 0 && area > 0.0)
            .then(|| inside_sum as f64 / occupied_steps as f64 / area),
        peak_local_density_per_m2: peak_near as f64
            / (std::f64::consts::PI * LOCAL_DENSITY_RADIUS_M * LOCAL_DENSITY_RADIUS_M),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An L-shaped corridor with entrances at both ends; pedestrians from the west, PMDs from
    /// the north: straight from one entrance to the other goes through the wall.
    fn l_corridor(ped_per_hour: f64, pmd_per_hour: f64) -> (PlaceSceneSpec, Vec<V2>) {
        // Outer L: (0,0)-(20,0)-(20,20)-(16,20) ... inner corner at (16,4).
        let ring: Vec<V2> = vec![
            [0.0, 0.0],
            [20.0, 0.0],
            [20.0, 20.0],
            [16.0, 20.0],
            [16.0, 4.0],
            [0.0, 4.0],
            [0.0, 0.0],
        ];
        let mut walls: Vec<[f64; 4]> = ring
            .windows(2)
            .map(|w| [w[0][0], w[0][1], w[1][0], w[1][1]])
            .collect();
        // Gaps: west end (x = 0, y in [0.5, 3.5]) and north end (y = 20, x in [16.5, 19.5]).
        let gap = |s: &[f64; 4]| (s[0] == 0.0 && s[2] == 0.0) || (s[1] == 20.0 && s[3] == 20.0);
        walls.retain(|s| !gap(s));
        walls.push([0.0, 0.0, 0.0, 0.5]);
        walls.push([0.0, 3.5, 0.0, 4.0]);
        walls.push([16.0, 20.0, 16.5, 20.0]);
        walls.push([19.5, 20.0, 20.0, 20.0]);
        let spec = PlaceSceneSpec {
            walls,
            outline: ring.clone(),
            entrances: vec![
                SceneEntrance {
                    xy: [0.0, 2.0],
                    inward: [1.0, 0.0],
                    width_m: 3.0,
                },
                SceneEntrance {
                    xy: [18.0, 20.0],
                    inward: [0.0, -1.0],
                    width_m: 3.0,
                },
            ],
            flows: vec![
                PlaceFlow {
                    from: 0,
                    to: None,
                    per_hour: ped_per_hour,
                    kind: "pedestrian".into(),
                },
                PlaceFlow {
                    from: 1,
                    to: Some(0),
                    per_hour: pmd_per_hour,
                    kind: "type1".into(),
                },
            ],
            duration_s: 30.0,
            seed: 3,
            grid_m: 0.5,
            max_agents: 100,
        };
        (spec, ring)
    }

    /// An L-shaped corridor: straight from one entrance to the other goes through the wall.
    #[test]
    fn agents_route_around_a_corner_and_arrive() {
        let (spec, ring) = l_corridor(360.0, 180.0);
        let scene = build_place_scene(&spec).unwrap();
        assert_eq!(scene.arrivals.len(), 3 + 2);
        assert!(scene.scenario.agents.iter().all(|a| a.waypoints.len() >= 3));
        let out = crate::run(&scene.scenario, &crate::Limits::default()).unwrap();
        assert!(out.metrics.all_arrived, "{:?}", out.metrics.arrived);
        let m = place_metrics(&out, &ring);
        assert_eq!((m.agents, m.pmds, m.arrived), (5, 2, 5));
        // Nobody crossed the inner block (x < 16, y > 4).
        for a in &out.agents {
            assert!(a.samples.iter().all(|p| !(p[0] < 15.8 && p[1] > 4.2)));
        }
    }

    /// The binned search of crossings finds exactly what testing every PMD segment against
    /// every pedestrian segment finds (the brute force is the reference).
    #[test]
    fn crossings_match_brute_force() {
        let (spec, ring) = l_corridor(720.0, 360.0);
        let scene = build_place_scene(&spec).unwrap();
        let out = crate::run(&scene.scenario, &crate::Limits::default()).unwrap();
        let live = live_samples(&out);
        let mut fast = crossing_pets(&out, &live, &ring);
        let mut brute = Vec::new();
        for (i, a) in out.agents.iter().enumerate().filter(|(_, a)| a.is_pmd) {
            for (j, b) in out.agents.iter().enumerate().filter(|(_, b)| !b.is_pmd) {
                for (k, w) in a.samples[..live[i]].windows(2).enumerate() {
                    for (m, q) in b.samples[..live[j]].windows(2).enumerate() {
                        if w[0] == w[1] || q[0] == q[1] {
                            continue;
                        }
                        if let Some((s, u)) = segment_crossing(w[0], w[1], q[0], q[1]) {
                            let at = [
                                w[0][0] + s * (w[1][0] - w[0][0]),
                                w[0][1] + s * (w[1][1] - w[0][1]),
                            ];
                            if point_in_ring(at, &ring) {
                                brute.push(
                                    ((k as f64 + s) * out.dt - (m as f64 + u) * out.dt).abs(),
                                );
                            }
                        }
                    }
                }
            }
        }
        fast.sort_by(f64::total_cmp);
        brute.sort_by(f64::total_cmp);
        assert!(
            !brute.is_empty(),
            "the PMDs' and pedestrians' paths cross in the corner"
        );
        assert_eq!(fast, brute);
        let m = place_metrics(&out, &ring);
        assert_eq!(m.pmd_pedestrian_crossings, brute.len());
        assert_eq!(m.min_pmd_pedestrian_pet_s, Some(brute[0]));
    }

    /// One PMD and one pedestrian crossing a square at right angles: one crossing, its
    /// post-encroachment time the difference of their passing times; speeds near the desired
    /// ones; densities from the two bodies.
    #[test]
    fn a_right_angle_crossing_has_one_pet() {
        let ring: Vec<V2> = vec![
            [-12.0, -12.0],
            [12.0, -12.0],
            [12.0, 12.0],
            [-12.0, 12.0],
            [-12.0, -12.0],
        ];
        let mut s: crate::Scenario = serde_json::from_value(serde_json::json!({
            "agents": [
                {"position": [-11, 0], "velocity": [1.6, 0], "goal": [11, 0], "kind": "type1"},
                {"position": [0, -16], "velocity": [0, 1.3], "goal": [0, 11], "kind": "pedestrian"}
            ],
            "max_time_s": 30
        }))
        .unwrap();
        s.stop_when_arrived = Some(true);
        let out = crate::run(&s, &crate::Limits::default()).unwrap();
        let m = place_metrics(&out, &ring);
        assert_eq!(m.pmd_pedestrian_crossings, 1);
        // the PMD passes x = 0 after ~11 / 1.6 = 6.9 s, the pedestrian y = 0 after ~16 / 1.3 = 12.3 s
        let pet = m.min_pmd_pedestrian_pet_s.unwrap();
        assert!((4.0..7.0).contains(&pet), "PET {pet}");
        assert_eq!(m.pmd_pedestrian_crossings_pet_below_1s, 0);
        let v = m.pmd_mean_speed_inside_mps.unwrap();
        assert!((1.4..=1.7).contains(&v), "PMD speed {v}");
        let v = m.pedestrian_mean_speed_inside_mps.unwrap();
        assert!((1.1..=1.4).contains(&v), "pedestrian speed {v}");
        assert_eq!(m.pmd_slowed_share, Some(0.0));
        let d = m.mean_density_per_m2.unwrap();
        assert!(d > 1.0 / 576.0 && d <= 2.0 / 576.0, "mean density {d}");
        // never within 2 m of each other: one body in the 2 m disc
        let one = 1.0 / (std::f64::consts::PI * 4.0);
        assert!((m.peak_local_density_per_m2 - one).abs() < 1e-12);
    }

    #[test]
    fn bad_flows_are_refused() {
        let spec = PlaceSceneSpec {
            walls: vec![],
            outline: vec![],
            entrances: vec![
                SceneEntrance {
                    xy: [0.0, 0.0],
                    inward: [1.0, 0.0],
                    width_m: 2.0,
                };
                2
            ],
            flows: vec![PlaceFlow {
                from: 0,
                to: Some(0),
                per_hour: 10.0,
                kind: "pedestrian".into(),
            }],
            duration_s: 10.0,
            seed: 1,
            grid_m: 1.0,
            max_agents: 10,
        };
        assert!(matches!(
            build_place_scene(&spec),
            Err(PlaceSceneError::BadFlow { index: 0, .. })
        ));
        let mut many = spec.clone();
        many.flows[0].to = Some(1);
        many.flows[0].per_hour = 36_000.0;
        assert!(matches!(
            build_place_scene(&many),
            Err(PlaceSceneError::TooManyAgents { .. })
        ));
    }
}
