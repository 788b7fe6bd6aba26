//! The simulation state and its step (the metrics it gathers are assembled in
//! [`crate::metrics`]).

use shyway_cancel::Cancel;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::forces::{SKIP_EXACT, SKIP_GRID, paper, pysf, social_core_pre};
use crate::geom::{V2, add, crossing, dot, nearest_on_segment, norm, normalize, scale, sub};
use crate::grid::{Grid, SegmentIndex};
use crate::metrics::{Acc, PairMin, RunFacts};
use crate::outcome::{AgentTrack, Outcome};
use crate::pair_batch::{self, NbColumns, NbSums, Receiver, Scratch};
use crate::scenario::{Limits, Model, Resolved, Scenario, Section, WAYPOINT_RADIUS_M};
use crate::types::Factors;
use crate::{MAX_KINDS, Result, SimError};

/// Grid mode skips the pedestrian potential (eq. 6) of a source whose ellipse semi-minor axis
/// `b` is at least this, m: there `|f| <= 2 (V0 / sigma) (1/2 + s / (4 b)) e^(-b / sigma)`
/// (`L / (4 b) <= 1/2 + s / (4 b)`, `|grad| <= 2`, field-of-view weight <= 1), which for
/// `s <= b` is at most `10.5 e^(-b / 0.3)`, below `e^-SKIP_GRID` (1e-6 m/s^2, the grid mode's
/// tolerance for the social force too) once `b >= 0.3 (13.8 + ln 10.5) = 4.85 m`. The test
/// uses the lower bound `b >= sqrt(d (d - s))` (triangle inequality `|r - s e| >= d - s`),
/// `d` the centre distance and `s = |v_j| dt_p`.
pub(crate) const PED_SKIP_B_GRID: f64 = 4.85;

/// Grid mode bins agents in cells of this fraction of the cut-off and visits the cells that
/// meet the cut-off disc: in the 1000-agent corridor 24 % fewer neighbours to test than the
/// 3 x 3 cells of the cut-off's size.
const GRID_CELLS_PER_CUTOFF: f64 = 4.0;

/// Below this many agents in the scene the force pass runs on one thread.
const PAR_MIN_AGENTS: usize = 256;

#[derive(Debug, Clone, Copy)]
struct PassOut {
    f: V2,
    near: [f64; MAX_KINDS],
    nearest: (f64, u32),
}

/// Neighbour data in grid (or id) order, one cache line each.
#[derive(Debug, Clone, Copy)]
struct Nb {
    p: V2,
    v: V2,
    e: V2,
    speed: f64,
    idx: u32,
    kind: u32,
}

#[derive(Debug)]
enum Env {
    Paper {
        segs: Vec<[f64; 4]>,
        index: SegmentIndex,
    },
    Pysf {
        pts: Vec<V2>,
        grid: Grid,
    },
}

/// A running simulation. [`crate::run`] drives it to the end; use it directly to step manually
/// (benchmarks, streaming).
#[derive(Debug)]
pub struct Simulation {
    model: Model,
    r: Resolved,
    n: usize,
    pos: Vec<V2>,
    vel: Vec<V2>,
    /// current target (next waypoint or the goal)
    goal: Vec<V2>,
    final_goal: Vec<V2>,
    waypoints: Vec<Vec<V2>>,
    wp_idx: Vec<usize>,
    /// The gate each agent still has to pass (`AgentSpec::gate`, paper model; `None` once
    /// passed).
    gates: Vec<Option<[f64; 4]>>,
    tau: Vec<f64>,
    v0: Vec<f64>,
    vmax: Vec<f64>,
    radius: Vec<f64>,
    factors: Vec<Factors>,
    is_pmd: Vec<bool>,
    in_scene: Vec<bool>,
    arrival: Vec<Option<f64>>,
    /// desired direction and speed, refreshed each step (paper model)
    edir: Vec<V2>,
    speed: Vec<f64>,
    env: Env,
    k: u64,
    finished: bool,
    rng: ChaCha8Rng,
    noise: f64,
    /// Helbing-Johansson anisotropy of the paper model's agent-agent forces (off when `None`).
    anisotropy: Option<f64>,
    /// Sliding friction constant of the body contact, kg/(m s) (0 with `body_friction: false`).
    kappa: f64,
    section: Option<Section>,
    record: bool,
    tracks: Vec<Vec<V2>>,
    acc: Acc,
    buf: Vec<PassOut>,
    ids: Vec<u32>,
    scenario_obstacles: Vec<[f64; 4]>,
    anchor: Option<[f64; 2]>,
    include_local: bool,
    kind_names: Vec<String>,
    kind_of: Vec<usize>,
    /// The kinds (indices into `kind_names`) that have at least one agent.
    kinds_present: Vec<usize>,
    /// Walls binned with a reach of the largest radius plus one step at the largest speed: the
    /// walls an agent may touch within a step (contact forces, overlap metrics).
    contact_walls: SegmentIndex,
    /// Largest body radius, m, and largest speed cap, m/s.
    max_r: f64,
    max_vmax: f64,
    /// Grid mode of the `paper` model through [`crate::pair_batch`] rather than the pair-by-pair
    /// loop (default where the CPU has AVX2).
    batched_pairs: bool,
    /// Neighbours column-wise for the batched pass (kept to reuse its allocation).
    cols: NbColumns,
}

impl Simulation {
    /// Validate `s` against `limits` and set up the initial state.
    pub fn new(s: &Scenario, limits: &Limits) -> Result<Simulation> {
        let r = s.resolve(limits)?;
        let n = s.agents.len();
        let mut tau = Vec::with_capacity(n);
        let mut v0 = Vec::with_capacity(n);
        let mut vmax = Vec::with_capacity(n);
        let mut radius = Vec::with_capacity(n);
        let mut factors = Vec::with_capacity(n);
        let mut is_pmd = Vec::with_capacity(n);
        for (i, a) in s.agents.iter().enumerate() {
            let t = &r.kind_types[r.kind_idx[i]];
            radius.push(t.radius);
            factors.push(t.factors);
            is_pmd.push(t.is_pmd);
            match s.model {
                Model::Paper => {
                    let d = a.desired_speed.unwrap_or(t.desired_speed);
                    tau.push(a.tau.unwrap_or(paper::TAU));
                    v0.push(d);
                    vmax.push(d * t.max_speed_factor);
                }
                Model::Pysocialforce => {
                    let init = norm(a.velocity);
                    tau.push(pysf::RELAXATION_TIME);
                    v0.push(pysf::MAX_SPEED_MULTIPLIER * init);
                    vmax.push(pysf::MAX_SPEED_MULTIPLIER * init);
                }
            }
        }
        let env = match s.model {
            Model::Paper => {
                let max_r = radius.iter().cloned().fold(0.0, f64::max);
                let reach = paper::WALL_RANGE.max(paper::OBST_RANGE) + max_r + 1e-9;
                Env::Paper {
                    index: SegmentIndex::build(&r.obstacles, reach),
                    segs: r.obstacles.clone(),
                }
            }
            Model::Pysocialforce => {
                let pts: Vec<V2> = r
                    .obstacles
                    .iter()
                    .flat_map(|o| pysf::sample_segment(*o))
                    .collect();
                let ids: Vec<u32> = (0..pts.len() as u32).collect();
                let reach = pysf::OBST_THRESHOLD + 2.0 * pysf::AGENT_RADIUS + 1e-9;
                Env::Pysf {
                    grid: Grid::build(&pts, &ids, reach),
                    pts,
                }
            }
        };
        let pos: Vec<V2> = s.agents.iter().map(|a| a.position).collect();
        let max_r = radius.iter().cloned().fold(0.0, f64::max);
        let max_vmax = vmax.iter().cloned().fold(0.0, f64::max);
        let contact_walls = SegmentIndex::build(&r.obstacles, max_r + max_vmax * r.dt + 1e-9);
        let mut sim = Simulation {
            contact_walls,
            max_r,
            max_vmax,
            // with two f64 lanes the batched pass, which evaluates every pair in full, is
            // slower than the pair loop with its early exits (measured 0.11 vs 0.077 s per
            // simulated s in the 1000-agent corridor)
            batched_pairs: pair_batch::simd_level() >= pair_batch::SimdLevel::Avx2,
            cols: NbColumns::default(),
            model: s.model,
            n,
            tracks: pos.iter().map(|p| vec![*p]).collect(),
            vel: s.agents.iter().map(|a| a.velocity).collect(),
            goal: s
                .agents
                .iter()
                .map(|a| a.waypoints.first().copied().unwrap_or(a.goal))
                .collect(),
            final_goal: s.agents.iter().map(|a| a.goal).collect(),
            waypoints: s.agents.iter().map(|a| a.waypoints.clone()).collect(),
            wp_idx: vec![0; n],
            gates: s
                .agents
                .iter()
                .map(|a| a.gate.filter(|_| s.model == Model::Paper))
                .collect(),
            pos,
            tau,
            v0,
            vmax,
            radius,
            factors,
            is_pmd,
            in_scene: vec![true; n],
            arrival: vec![None; n],
            edir: vec![[0.0; 2]; n],
            speed: vec![0.0; n],
            env,
            k: 0,
            finished: false,
            rng: ChaCha8Rng::seed_from_u64(s.seed),
            noise: s.noise,
            anisotropy: s.anisotropy,
            kappa: if s.body_friction == Some(false) {
                0.0
            } else {
                paper::FRICTION_KAPPA
            },
            section: s.section,
            record: true,
            acc: Acc::new(n),
            buf: Vec::new(),
            ids: Vec::with_capacity(n),
            scenario_obstacles: r.obstacles.clone(),
            anchor: s.anchor,
            include_local: s.include_local,
            kind_names: r.kind_names.clone(),
            kind_of: r.kind_idx.clone(),
            kinds_present: {
                let mut k = r.kind_idx.clone();
                k.sort_unstable();
                k.dedup();
                k
            },
            r,
        };
        for i in 0..n {
            if let Some(t) = sim.gate_target(i) {
                sim.goal[i] = t;
            }
        }
        Ok(sim)
    }

    /// The target of agent `i` while it has a gate to pass: the nearest point of the gate line
    /// shortened by the agent's radius at both ends (the midpoint when the line is shorter than
    /// the body).
    fn gate_target(&self, i: usize) -> Option<V2> {
        let g = self.gates[i]?;
        let (a, b) = ([g[0], g[1]], [g[2], g[3]]);
        let (u, l) = normalize(sub(b, a));
        let r = self.radius[i];
        if l <= 2.0 * r {
            return Some(scale(add(a, b), 0.5));
        }
        Some(nearest_on_segment(
            self.pos[i],
            add(a, scale(u, r)),
            sub(b, scale(u, r)),
        ))
    }

    /// Evaluate the `paper` model's agent-agent terms in grid mode batched (`true`, the default
    /// where the CPU has AVX2 or AVX-512, see [`crate::simd_level`]) or pair by pair (`false`,
    /// the reference it is checked against, and the default elsewhere). The two agree to about
    /// 3e-11 m/s^2 per agent; for benchmarks and cross-checks.
    pub fn set_batched_pairs(&mut self, on: bool) {
        self.batched_pairs = on;
    }

    /// Turn trajectory recording off (benchmarks); metrics are still gathered.
    pub fn set_recording(&mut self, on: bool) {
        self.record = on;
    }

    /// Simulated time of the current state, s.
    pub fn time(&self) -> f64 {
        self.k as f64 * self.r.dt
    }

    /// Steps done so far.
    pub fn steps_done(&self) -> u64 {
        self.k
    }

    /// Current positions (agents that left keep their last position).
    pub fn positions(&self) -> &[V2] {
        &self.pos
    }

    /// Current velocities.
    pub fn velocities(&self) -> &[V2] {
        &self.vel
    }

    /// Whether the run has ended (all steps done, or everyone arrived with `stop_when_arrived`).
    pub fn is_finished(&self) -> bool {
        self.finished
    }

    fn check_arrivals(&mut self) {
        let t = self.time();
        for i in 0..self.n {
            if let Some(t) = self.gate_target(i) {
                self.goal[i] = t; // the gate comes first: no waypoint, no arrival before it
                continue;
            }
            let wps = &self.waypoints[i];
            while self.wp_idx[i] < wps.len()
                && norm(sub(wps[self.wp_idx[i]], self.pos[i])) < WAYPOINT_RADIUS_M
            {
                self.wp_idx[i] += 1;
                self.goal[i] = wps
                    .get(self.wp_idx[i])
                    .copied()
                    .unwrap_or(self.final_goal[i]);
            }
            if self.in_scene[i]
                && self.arrival[i].is_none()
                && self.wp_idx[i] == wps.len()
                && norm(sub(self.final_goal[i], self.pos[i])) < self.r.arrival_radius
            {
                self.arrival[i] = Some(t);
                if self.r.leave_on_arrival {
                    self.in_scene[i] = false;
                }
            }
        }
    }

    /// Advance one step. Returns false (and does nothing) once the run has ended.
    pub fn step(&mut self) -> bool {
        if self.finished {
            return false;
        }
        self.check_arrivals();
        if self.k >= self.r.steps
            || (self.r.stop_when_arrived && self.arrival.iter().all(|a| a.is_some()))
        {
            self.finished = true;
            return false;
        }
        let t = self.time();
        let dt = self.r.dt;
        let (force, buf) = self.compute_forces();
        self.metrics_on_state(t, &buf);
        self.buf = buf;
        let mut force = force;
        if self.noise > 0.0 && self.model == Model::Paper {
            for &i in &self.ids {
                let (a, b) = gauss_pair(&mut self.rng);
                force[i as usize] = add(force[i as usize], [a * self.noise, b * self.noise]);
            }
        }
        // agents that may touch something within the step: sub-stepped with contact forces
        let substepped = if self.model == Model::Paper {
            self.contact_substeps(&force)
        } else {
            Vec::new()
        };
        // integrate
        let section = self.section;
        for idx in 0..self.ids.len() {
            let i = self.ids[idx] as usize;
            let p0 = self.pos[i];
            let moving = self.arrival[i].is_none();
            let mut v = add(self.vel[i], scale(force[i], dt));
            let mut done = None;
            match self.model {
                Model::Pysocialforce => {
                    v = pysf::cap(v, self.vmax[i]);
                    if norm(sub(self.goal[i], p0)) < pysf::FREEZE_DISTANCE {
                        v = [0.0, 0.0];
                    }
                }
                Model::Paper => {
                    done = substepped.get(i).copied().flatten();
                    v = self.cap_paper(i, v);
                }
            }
            let p1 = match done {
                Some((ps, vs)) => {
                    v = vs;
                    ps
                }
                None => add(p0, scale(v, dt)),
            };
            self.pos[i] = p1;
            self.vel[i] = v;
            if self.record {
                self.tracks[i].push(p1);
            }
            if moving {
                self.acc.spacing.add(norm(sub(p1, p0)));
            }
            if let Some(g) = self.gates[i]
                && crossing(p0, p1, [g[0], g[1]], [g[2], g[3]]).is_some()
            {
                self.gates[i] = None;
                self.goal[i] = self.waypoints[i]
                    .get(self.wp_idx[i])
                    .copied()
                    .unwrap_or(self.final_goal[i]);
            }
            if let Some(sec) = section
                && self.acc.pass_time[i].is_none()
            {
                let l = sec.line;
                if let Some(s) = crossing(p0, p1, [l[0], l[1]], [l[2], l[3]]) {
                    self.acc.pass_time[i] = Some(t + s * dt);
                }
            }
        }
        self.k += 1;
        true
    }

    /// The paper model's speed cap, and zero velocity once arrived.
    #[inline]
    fn cap_paper(&self, i: usize, v: V2) -> V2 {
        if self.arrival[i].is_some() {
            return [0.0, 0.0];
        }
        let (_, s) = normalize(v);
        if s > self.vmax[i] {
            scale(v, self.vmax[i] / s)
        } else {
            v
        }
    }

    /// Helbing-Farkas-Vicsek body contact for the agents that may touch another body or a wall
    /// within this step (centre distance below the radii plus what both can travel in `dt`):
    /// those agents are integrated in `ceil(dt / CONTACT_SUBSTEP_S)` symplectic Euler sub-steps
    /// with the contact forces re-evaluated at every sub-step and `force` (the other forces,
    /// evaluated at the start of the step) held constant. Returns the end-of-step position and
    /// velocity per agent index for those agents, `None` for the others (which take the plain
    /// step). Serial and in a fixed order, so deterministic.
    fn contact_substeps(&self, force: &[V2]) -> Vec<Option<(V2, V2)>> {
        let dt = self.r.dt;
        let margin = 2.0 * self.max_vmax * dt + 1e-9;
        let reach = 2.0 * self.max_r + margin;
        if self.ids.is_empty() {
            return Vec::new();
        }
        let grid = Grid::build(&self.pos, &self.ids, reach);
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        let mut walls: Vec<(u32, u32)> = Vec::new();
        for &i in &self.ids {
            let iu = i as usize;
            let p_i = self.pos[iu];
            grid.for_each_near(p_i, |j| {
                let ju = j as usize;
                if ju > iu {
                    let lim = self.radius[iu] + self.radius[ju] + margin;
                    let d = sub(p_i, self.pos[ju]);
                    if dot(d, d) < lim * lim {
                        pairs.push((i, j));
                    }
                }
            });
            let wlim = self.radius[iu] + self.vmax[iu] * dt + 1e-9;
            for &w in self.contact_walls.near(p_i) {
                let sg = self.scenario_obstacles[w as usize];
                let q = nearest_on_segment(p_i, [sg[0], sg[1]], [sg[2], sg[3]]);
                if norm(sub(p_i, q)) < wlim {
                    walls.push((i, w));
                }
            }
        }
        if pairs.is_empty() && walls.is_empty() {
            return Vec::new();
        }
        // local slots for the agents involved, in first-seen order
        let mut slot = vec![u32::MAX; self.n];
        let mut members: Vec<usize> = Vec::new();
        let mut take = |i: u32, slot: &mut Vec<u32>| {
            let iu = i as usize;
            if slot[iu] == u32::MAX {
                slot[iu] = members.len() as u32;
                members.push(iu);
            }
        };
        for &(i, j) in &pairs {
            take(i, &mut slot);
            take(j, &mut slot);
        }
        for &(i, _) in &walls {
            take(i, &mut slot);
        }
        let mut x: Vec<V2> = members.iter().map(|&i| self.pos[i]).collect();
        let mut v: Vec<V2> = members.iter().map(|&i| self.vel[i]).collect();
        let pairs: Vec<(usize, usize)> = pairs
            .iter()
            .map(|&(i, j)| (slot[i as usize] as usize, slot[j as usize] as usize))
            .collect();
        let nsub = (dt / paper::CONTACT_SUBSTEP_S - 1e-9).ceil().max(1.0) as usize;
        let h = dt / nsub as f64;
        let mut a: Vec<V2> = vec![[0.0; 2]; members.len()];
        for _ in 0..nsub {
            for (k, &i) in members.iter().enumerate() {
                a[k] = force[i];
            }
            for &(ka, kb) in &pairs {
                let (i, j) = (members[ka], members[kb]);
                let c = paper::contact_with(
                    x[ka],
                    v[ka],
                    self.radius[i],
                    x[kb],
                    v[kb],
                    self.radius[j],
                    self.tie_direction(i, j),
                    self.kappa,
                );
                a[ka] = add(a[ka], c);
                a[kb] = sub(a[kb], c);
            }
            for &(i, w) in &walls {
                let k = slot[i as usize] as usize;
                let sg = self.scenario_obstacles[w as usize];
                let q = nearest_on_segment(x[k], [sg[0], sg[1]], [sg[2], sg[3]]);
                let c =
                    paper::wall_contact_with(x[k], v[k], self.radius[i as usize], q, self.kappa);
                a[k] = add(a[k], c);
            }
            for (k, &i) in members.iter().enumerate() {
                v[k] = self.cap_paper(i, add(v[k], scale(a[k], h)));
                x[k] = add(x[k], scale(v[k], h));
            }
            // Hard limit: a collision faster than the springs can stop in the overlap budget
            // (a PMD at 3.6 m/s meets a body: overlap ~ dv / sqrt(2 k / m) = 7 cm) is resolved
            // by projecting the positions (one Gauss-Seidel pass of the non-penetration
            // constraint of position-based dynamics, Mueller et al. 2007, as used for crowds by
            // Weiss et al. 2017) back to PROJECT_ABOVE_M of overlap and removing the approaching
            // normal velocity (a perfectly inelastic collision). Below that depth only the
            // springs act.
            for &(ka, kb) in &pairs {
                let (i, j) = (members[ka], members[kb]);
                let (n, d) = normalize(sub(x[ka], x[kb]));
                let excess = self.radius[i] + self.radius[j] - d - paper::PROJECT_ABOVE_M;
                if excess <= 0.0 {
                    continue;
                }
                let n = if d > 0.0 { n } else { self.tie_direction(i, j) };
                let (wa, wb) = match (self.arrival[i].is_none(), self.arrival[j].is_none()) {
                    (true, true) => (0.5, 0.5),
                    (true, false) => (1.0, 0.0),
                    (false, true) => (0.0, 1.0),
                    (false, false) => continue,
                };
                x[ka] = add(x[ka], scale(n, wa * excess));
                x[kb] = sub(x[kb], scale(n, wb * excess));
                let vn = dot(sub(v[ka], v[kb]), n);
                if vn < 0.0 {
                    v[ka] = sub(v[ka], scale(n, wa * vn));
                    v[kb] = add(v[kb], scale(n, wb * vn));
                }
            }
            for &(i, w) in &walls {
                let k = slot[i as usize] as usize;
                let sg = self.scenario_obstacles[w as usize];
                let q = nearest_on_segment(x[k], [sg[0], sg[1]], [sg[2], sg[3]]);
                let (n, d) = normalize(sub(x[k], q));
                let excess = self.radius[i as usize] - d - paper::PROJECT_ABOVE_M;
                if excess > 0.0 && d > 0.0 && self.arrival[i as usize].is_none() {
                    x[k] = add(x[k], scale(n, excess));
                    let vn = dot(v[k], n);
                    if vn < 0.0 {
                        v[k] = sub(v[k], scale(n, vn));
                    }
                }
            }
        }
        let mut out = vec![None; self.n];
        for (k, &i) in members.iter().enumerate() {
            out[i] = Some((x[k], v[k]));
        }
        out
    }

    /// Total force (m/s^2, without the optional noise and without the `paper` model's body
    /// contact, which is sub-stepped inside [`Simulation::step`]) on every agent in the current
    /// state; zero for agents not in the scene. Does not advance the simulation.
    pub fn forces(&mut self) -> Vec<V2> {
        let (f, buf) = self.compute_forces();
        self.buf = buf;
        f
    }

    fn compute_forces(&mut self) -> (Vec<V2>, Vec<PassOut>) {
        self.ids.clear();
        self.ids
            .extend((0..self.n as u32).filter(|&i| self.in_scene[i as usize]));
        if self.model == Model::Paper {
            for &i in &self.ids {
                let i = i as usize;
                self.edir[i] = normalize(sub(self.goal[i], self.pos[i])).0;
                self.speed[i] = norm(self.vel[i]);
            }
        }
        let grid = if self.r.exact {
            None
        } else {
            Some(Grid::build(
                &self.pos,
                &self.ids,
                self.r.cutoff / GRID_CELLS_PER_CUTOFF,
            ))
        };
        let order: &[u32] = match &grid {
            Some(g) => g.items(),
            None => &self.ids,
        };
        let nbs: Vec<Nb> = order
            .iter()
            .map(|&j| {
                let ju = j as usize;
                Nb {
                    p: self.pos[ju],
                    v: self.vel[ju],
                    e: self.edir[ju],
                    speed: self.speed[ju],
                    idx: j,
                    kind: self.kind_of[ju] as u32,
                }
            })
            .collect();
        let batched = self.batched_pairs && self.model == Model::Paper && grid.is_some();
        let mut cols = std::mem::take(&mut self.cols);
        cols.clear();
        // centre distance beyond which no pedestrian potential is evaluated in this step
        let mut top_speed = 0.0f64;
        if batched {
            for nb in &nbs {
                cols.push(nb.p, nb.v, nb.e, nb.speed, nb.idx, nb.kind);
                top_speed = top_speed.max(nb.speed);
            }
        }
        let ped_reach = pair_batch::ped_reach(top_speed).min(self.r.cutoff);
        let mut buf = std::mem::take(&mut self.buf);
        {
            let this = &*self;
            let g = grid.as_ref();
            let nbs = &nbs[..];
            let c = batched.then_some((&cols, ped_reach));
            if this.ids.len() >= PAR_MIN_AGENTS {
                this.ids
                    .par_iter()
                    .map_init(Scratch::default, |scratch, &i| {
                        this.agent_pass(i as usize, g, nbs, c, scratch)
                    })
                    .collect_into_vec(&mut buf);
            } else {
                let mut scratch = Scratch::default();
                buf.clear();
                buf.extend(
                    this.ids
                        .iter()
                        .map(|&i| this.agent_pass(i as usize, g, nbs, c, &mut scratch)),
                );
            }
        }
        self.cols = cols;
        // group forces, in pysocialforce's order (coherence, repulsion, gaze)
        let mut force: Vec<V2> = vec![[0.0; 2]; self.n];
        for (k, &i) in self.ids.iter().enumerate() {
            force[i as usize] = buf[k].f;
        }
        self.group_forces(&mut force);
        (force, buf)
    }

    /// The direction in which agent `i` is pushed away from agent `j` when both stand on exactly
    /// the same point with the same velocity (where the social force would be `0/0`, see
    /// [`crate::forces`]): the unit vector from j's current target to i's, so that two agents
    /// heading apart are pushed apart the way they want to go; when the targets coincide as well,
    /// `-x` for the lower index and `+x` for the higher one. Antisymmetric, so the pair is
    /// pushed apart, and independent of the neighbour search order.
    fn tie_direction(&self, i: usize, j: usize) -> V2 {
        let (u, d) = normalize(sub(self.goal[i], self.goal[j]));
        if d > 0.0 {
            u
        } else if i < j {
            [-1.0, 0.0]
        } else {
            [1.0, 0.0]
        }
    }

    /// The neighbour terms of agent `i`, pair by pair (exact mode, the `pysocialforce` model,
    /// and the grid mode's fallback when two agents coincide); only the distances when
    /// `frozen`.
    fn neighbour_sums(&self, i: usize, grid: Option<&Grid>, nbs: &[Nb], frozen: bool) -> NbSums {
        let mut out = NbSums::empty();
        let p_i = self.pos[i];
        let v_i = self.vel[i];
        let cut2 = self.r.cutoff * self.r.cutoff;
        let mut soc = [0.0f64; 2];
        let mut rep = [0.0f64; 2];
        let paper_model = self.model == Model::Paper;
        let e_i = self.edir[i];
        let skip = if grid.is_some() {
            SKIP_GRID
        } else {
            SKIP_EXACT
        };
        let mut visit = |nb: &Nb| {
            let ju = nb.idx as usize;
            if ju == i {
                return;
            }
            let p_j = nb.p;
            let d = sub(p_i, p_j);
            let d2 = dot(d, d);
            if grid.is_some() && d2 >= cut2 {
                return;
            }
            let dist = d2.sqrt();
            let kj = nb.kind as usize;
            if dist < out.near[kj] {
                out.near[kj] = dist;
            }
            if dist < out.nearest.0 {
                out.nearest = (dist, nb.idx);
            }
            if frozen {
                return;
            }
            let tie = if d2 == 0.0 {
                self.tie_direction(i, ju)
            } else {
                [0.0; 2]
            };
            // normalize(d), sharing the square root above (the same arithmetic)
            let dd = if dist == 0.0 {
                [0.0, 0.0]
            } else {
                [d[0] / dist, d[1] / dist]
            };
            if paper_model {
                // Helbing & Johansson 2009: w = lambda + (1 - lambda) (1 + cos phi) / 2, phi the
                // angle between e_i and the direction to j (-d / dist)
                let w = match self.anisotropy {
                    Some(l) if dist > 0.0 => l + (1.0 - l) * (1.0 - dot(d, e_i) / dist) / 2.0,
                    _ => 1.0,
                };
                let s = social_core_pre(dd, dist, v_i, nb.v, true, skip, tie);
                soc[0] += w * s[0];
                soc[1] += w * s[1];
                // grid mode: skip the pedestrian potential where it is provably below
                // e^-SKIP_GRID (see PED_SKIP_B_GRID)
                let sj = nb.speed * paper::PED_STEP_S;
                let far = grid.is_some()
                    && sj <= PED_SKIP_B_GRID
                    && dist > sj
                    && dist * (dist - sj) > PED_SKIP_B_GRID * PED_SKIP_B_GRID;
                if !far {
                    let r = paper::ped_repulsion_pre(d, dist, nb.speed, nb.e, e_i);
                    rep[0] += w * r[0];
                    rep[1] += w * r[1];
                }
            } else {
                let s = social_core_pre(dd, dist, v_i, nb.v, false, skip, tie);
                soc[0] += s[0];
                soc[1] += s[1];
            }
        };
        match grid {
            Some(g) => {
                for (a, b) in g.disc_row_ranges(p_i, self.r.cutoff) {
                    for nb in &nbs[a..b] {
                        visit(nb);
                    }
                }
            }
            None => {
                for nb in nbs {
                    visit(nb);
                }
            }
        }
        out.soc = soc;
        out.rep = rep;
        out
    }

    /// The neighbour terms of agent `i` in grid mode, one block through [`crate::pair_batch`],
    /// the pedestrian potential out to `ped_reach` m; `None` when another agent stands exactly
    /// on `i` (the scalar loop has the rule for that).
    fn neighbour_sums_batched(
        &self,
        i: usize,
        grid: &Grid,
        (cols, ped_reach): (&NbColumns, f64),
        scratch: &mut Scratch,
    ) -> Option<NbSums> {
        let rc = Receiver {
            p: self.pos[i],
            v: self.vel[i],
            e: self.edir[i],
            cut2: self.r.cutoff * self.r.cutoff,
            lambda: self.anisotropy.unwrap_or(1.0),
        };
        pair_batch::neighbour_sums(
            &rc,
            cols,
            &self.kinds_present,
            grid.disc_row_ranges(rc.p, self.r.cutoff),
            grid.disc_row_ranges(rc.p, ped_reach),
            scratch,
        )
    }

    /// Forces from neighbours and environment on agent `i` (without group forces), plus the
    /// nearest-neighbour data for the metrics. `batch` (the neighbours column-wise, in grid
    /// order, and the step's pedestrian-potential reach) selects the batched pass of
    /// [`crate::pair_batch`].
    fn agent_pass(
        &self,
        i: usize,
        grid: Option<&Grid>,
        nbs: &[Nb],
        batch: Option<(&NbColumns, f64)>,
        scratch: &mut Scratch,
    ) -> PassOut {
        let p_i = self.pos[i];
        let v_i = self.vel[i];
        let frozen = match self.model {
            Model::Paper => self.arrival[i].is_some(),
            Model::Pysocialforce => norm(sub(self.goal[i], p_i)) < pysf::FREEZE_DISTANCE,
        };
        let batched = match (grid, batch) {
            (Some(g), Some(c)) => self.neighbour_sums_batched(i, g, c, scratch),
            _ => None,
        };
        let sums = batched.unwrap_or_else(|| self.neighbour_sums(i, grid, nbs, frozen));
        let mut out = PassOut {
            f: [0.0; 2],
            near: sums.near,
            nearest: sums.nearest,
        };
        let (soc, rep) = (sums.soc, sums.rep);
        if frozen {
            return out;
        }
        let fac = self.factors[i];
        match &self.env {
            Env::Paper { segs, index } => {
                let r_i = self.radius[i];
                let mut wall = [0.0f64; 2];
                let mut best: Option<(f64, V2)> = None;
                let near = index.near(p_i);
                for (k, &s) in near.iter().enumerate() {
                    let s = segs[s as usize];
                    let q = nearest_on_segment(p_i, [s[0], s[1]], [s[2], s[3]]);
                    let d = norm(sub(p_i, q));
                    if best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, q));
                    }
                    if joint_counted_elsewhere(p_i, q, s, k, near, segs) {
                        continue;
                    }
                    let w = paper::wall(p_i, q, r_i);
                    wall[0] += w[0];
                    wall[1] += w[1];
                }
                let obst = best.map_or([0.0; 2], |(_, q)| paper::obstacle(p_i, q, r_i));
                let goal = paper::goal(p_i, v_i, self.goal[i], self.v0[i], self.tau[i]);
                out.f = [
                    fac.goal * goal[0]
                        + fac.ped_repulsive * rep[0]
                        + fac.space_repulsive * wall[0]
                        + fac.social * soc[0]
                        + fac.obstacle * obst[0],
                    fac.goal * goal[1]
                        + fac.ped_repulsive * rep[1]
                        + fac.space_repulsive * wall[1]
                        + fac.social * soc[1]
                        + fac.obstacle * obst[1],
                ];
            }
            Env::Pysf { pts, grid } => {
                let desired = pysf::desired(p_i, v_i, self.goal[i], self.vmax[i]);
                let mut contrib: Vec<(u32, V2)> = Vec::new();
                grid.for_each_near(p_i, |q| {
                    if let Some(c) = pysf::obstacle_point(p_i, pts[q as usize]) {
                        contrib.push((q, c));
                    }
                });
                contrib.sort_unstable_by_key(|c| c.0);
                let mut obst = [0.0f64; 2];
                for (_, c) in &contrib {
                    obst[0] += c[0];
                    obst[1] += c[1];
                }
                let soc = scale(soc, fac.social);
                let obst = scale(obst, fac.obstacle);
                out.f = add(add(desired, soc), obst);
            }
        }
        out
    }

    fn group_forces(&self, force: &mut [V2]) {
        let pysf_model = self.model == Model::Pysocialforce;
        for group in &self.r.groups {
            let members: Vec<usize> = group
                .iter()
                .copied()
                .filter(|&i| self.in_scene[i] && (pysf_model || self.arrival[i].is_none()))
                .collect();
            let n = members.len();
            if n == 0 {
                continue;
            }
            let com = {
                let mut c = [0.0; 2];
                for &m in &members {
                    c = add(c, self.pos[m]);
                }
                [c[0] / n as f64, c[1] / n as f64]
            };
            let com_others = |i: usize| -> V2 {
                let mut c = [0.0; 2];
                for &m in &members {
                    if m != i {
                        c = add(c, self.pos[m]);
                    }
                }
                [c[0] / (n - 1) as f64, c[1] / (n - 1) as f64]
            };
            if pysf_model {
                let threshold = (n as f64 - 1.0) / 2.0;
                let mut coh = vec![[0.0; 2]; n];
                let mut rep = vec![[0.0; 2]; n];
                let mut gaze = vec![[0.0; 2]; n];
                for (a, &i) in members.iter().enumerate() {
                    let fv = sub(com, self.pos[i]);
                    // quirk: pysocialforce takes the norms with `stateutils.speeds(force_vec)`,
                    // which reads columns 2:4 of a two-column array, i.e. nothing: norm 0.
                    let nrm = 0.0;
                    let soft = ((nrm - threshold).tanh() + 1.0) / 2.0;
                    coh[a] = [fv[0] * soft, fv[1] * soft];
                    for &k in &members {
                        if k == i {
                            continue;
                        }
                        let d = sub(self.pos[i], self.pos[k]);
                        if norm(d) <= pysf::GROUP_REP_THRESHOLD {
                            rep[a] = add(rep[a], d);
                        }
                    }
                    if n > 1 {
                        let (dir, dist) = normalize(sub(self.goal[i], self.pos[i]));
                        let (cdir, cdist) = normalize(sub(com_others(i), self.pos[i]));
                        let prod = dir[0] * cdir[0] + dir[1] * cdir[1];
                        let m = cdist * prod / dist;
                        gaze[a] = [m * dir[0], m * dir[1]];
                    }
                }
                for (a, &i) in members.iter().enumerate() {
                    if norm(sub(self.goal[i], self.pos[i])) < pysf::FREEZE_DISTANCE {
                        continue; // frozen: its force is discarded anyway
                    }
                    let f = add(add(add(force[i], coh[a]), rep[a]), gaze[a]);
                    force[i] = f;
                }
            } else {
                if n < 2 {
                    continue;
                }
                for &i in &members {
                    let mut f = paper::group_coherence(self.pos[i], com, n);
                    for &k in &members {
                        if k != i {
                            f = add(
                                f,
                                paper::group_repulsion(
                                    self.pos[i],
                                    self.radius[i],
                                    self.pos[k],
                                    self.radius[k],
                                ),
                            );
                        }
                    }
                    f = add(
                        f,
                        paper::group_gaze(self.pos[i], self.vel[i], self.edir[i], com_others(i)),
                    );
                    force[i] = add(force[i], f);
                }
            }
        }
    }

    fn metrics_on_state(&mut self, t: f64, buf: &[PassOut]) {
        let dt = self.r.dt;
        let shy = self.r.shy;
        let nk = self.kind_names.len();
        for (k, &i) in self.ids.iter().enumerate() {
            let i = i as usize;
            let o = &buf[k];
            let ki = self.kind_of[i];
            if self.arrival[i].is_none() && norm(self.vel[i]) < self.r.stop_speed {
                self.acc.stopped[i] += dt;
            }
            let mut gap = f64::INFINITY;
            for kj in 0..nk {
                if o.near[kj].is_finite() {
                    let g = o.near[kj] - self.radius[i] - self.r.kind_types[kj].radius;
                    gap = gap.min(g);
                    if ki <= kj && self.acc.pair_improves(ki, kj, o.near[kj]) {
                        // rare: find the partner at exactly that distance
                        let partner = self
                            .ids
                            .iter()
                            .map(|&j| j as usize)
                            .find(|&j| {
                                j != i && self.kind_of[j] == kj && {
                                    let d = sub(self.pos[i], self.pos[j]);
                                    dot(d, d).sqrt() == o.near[kj]
                                }
                            })
                            .unwrap_or(i);
                        self.acc.pair_update(
                            ki,
                            kj,
                            o.near[kj],
                            t,
                            [i.min(partner), i.max(partner)],
                        );
                    }
                }
            }
            if gap < shy {
                self.acc.below_shy[i] += dt;
            }
            if gap < 0.0 {
                self.acc.agent_contact[i] += dt;
                if self.acc.deepest_agent.is_none_or(|d| -gap > d.0) {
                    self.acc.deepest_agent = Some((-gap, t, i));
                }
            }
            let p_i = self.pos[i];
            let wall_gap = self
                .contact_walls
                .near(p_i)
                .iter()
                .map(|&w| {
                    let sg = self.scenario_obstacles[w as usize];
                    norm(sub(
                        p_i,
                        nearest_on_segment(p_i, [sg[0], sg[1]], [sg[2], sg[3]]),
                    ))
                })
                .fold(f64::INFINITY, f64::min)
                - self.radius[i];
            if wall_gap < 0.0 {
                self.acc.wall_contact_s += dt;
                if self.acc.deepest_wall.is_none_or(|d| -wall_gap > d.0) {
                    self.acc.deepest_wall = Some((-wall_gap, t));
                }
            }
            if gap < self.acc.min_gap[i] {
                self.acc.min_gap[i] = gap;
            }
            if o.nearest.0.is_finite()
                && self
                    .acc
                    .overall
                    .as_ref()
                    .is_none_or(|p| o.nearest.0 < p.centre)
            {
                self.acc.overall = Some(PairMin {
                    centre: o.nearest.0,
                    time: t,
                    agents: [i.min(o.nearest.1 as usize), i.max(o.nearest.1 as usize)],
                });
            }
        }
        if let Some(sec) = self.section {
            self.acc.observe_density(&sec, &self.pos, &self.ids);
        }
    }

    /// End the run and build the [`Outcome`].
    pub fn finish(mut self) -> Outcome {
        self.check_arrivals();
        self.finished = true;
        let n = self.n;
        let sim_time = self.time();
        let metrics = self.acc.into_metrics(&RunFacts {
            r: &self.r,
            arrival: &self.arrival,
            is_pmd: &self.is_pmd,
            radius: &self.radius,
            section: self.section,
            sim_time,
            steps: self.k,
        });
        let dt = self.r.dt;
        let agents = (0..n)
            .map(|i| AgentTrack {
                kind: self.kind_names[self.kind_of[i]].clone(),
                is_pmd: self.is_pmd[i],
                group: None,
                samples: std::mem::take(&mut self.tracks[i]),
                arrival_s: self.arrival[i],
            })
            .collect();
        let steps = self.k;
        Outcome {
            model: self.model,
            dt,
            agents,
            obstacles: self.scenario_obstacles,
            anchor: self.anchor,
            include_local: self.include_local,
            section: self.section,
            exact_neighbours: self.r.exact,
            cutoff_m: self.r.cutoff,
            metrics,
            recorded: self.record,
            friction_kappa: self.kappa,
            steps,
        }
    }
}

/// Points closer than this are the same wall joint, m (nearest points computed from different
/// segments differ by rounding only).
const JOINT_EPS_M: f64 = 1e-9;

/// Whether the wall force of segment `s` (the `k`-th of `near`), whose nearest point to `p` is
/// `q`, is already represented by another segment of the same polyline. Eq. (5) is one force per
/// boundary, from the nearest point of the boundary; summing it over segments counted a joint
/// twice, where two segments meet and `q` is their common endpoint: at a convex corner (a door
/// jamb) both segments' nearest point is the corner, and in front of a wall that continues
/// through a joint (a split wall, a jamb seen from the room) the joint's force came on top of the
/// wall's own. So a nearest point at an endpoint shared with another near segment is skipped
/// when that segment's nearest point is an interior point (it covers the boundary there), or
/// the same joint and that segment comes first in `near` (the joint counts once).
fn joint_counted_elsewhere(
    p: V2,
    q: V2,
    s: [f64; 4],
    k: usize,
    near: &[u32],
    segs: &[[f64; 4]],
) -> bool {
    let at = |a: V2, b: V2| norm(sub(a, b)) < JOINT_EPS_M;
    let (a, b) = ([s[0], s[1]], [s[2], s[3]]);
    if !(at(q, a) || at(q, b)) {
        return false; // interior nearest point: the segment's own
    }
    near.iter().enumerate().any(|(m, &o)| {
        if m == k {
            return false;
        }
        let o = segs[o as usize];
        let (oa, ob) = ([o[0], o[1]], [o[2], o[3]]);
        if !(at(q, oa) || at(q, ob)) {
            return false; // does not meet s at q
        }
        let oq = nearest_on_segment(p, oa, ob);
        if at(oq, q) {
            m < k // the same joint: counted by the first segment
        } else {
            !(at(oq, oa) || at(oq, ob)) // the other covers the boundary here with its interior
        }
    })
}

fn gauss_pair(rng: &mut ChaCha8Rng) -> (f64, f64) {
    // Box-Muller
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random::<f64>();
    let r = (-2.0 * u1.ln()).sqrt();
    let a = 2.0 * std::f64::consts::PI * u2;
    (r * a.cos(), r * a.sin())
}

/// Run a scenario to the end, within `limits`.
pub fn run(s: &Scenario, limits: &Limits) -> Result<Outcome> {
    run_until(s, limits, &Cancel::never())
}

/// [`run`] that stops with [`SimError::Cancelled`] soon after `cancel` is cancelled
/// (checked between steps, like the wall time).
pub fn run_until(s: &Scenario, limits: &Limits, cancel: &Cancel) -> Result<Outcome> {
    let start = Instant::now();
    let mut sim = Simulation::new(s, limits)?;
    let groups: Vec<Option<u32>> = s.agents.iter().map(|a| a.group).collect();
    while sim.step() {
        if start.elapsed() > limits.max_wall_time {
            return Err(SimError::WallTimeExceeded {
                limit_ms: limits.max_wall_time.as_millis(),
                steps_done: sim.steps_done(),
            });
        }
        if cancel.is_cancelled() {
            return Err(SimError::Cancelled {
                steps_done: sim.steps_done(),
            });
        }
    }
    let mut out = sim.finish();
    for (a, g) in out.agents.iter_mut().zip(groups) {
        a.group = g;
    }
    Ok(out)
}
