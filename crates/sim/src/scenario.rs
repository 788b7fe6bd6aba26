//! The request: [`Scenario`] (serde JSON), its validation, and [`Limits`].

use std::collections::BTreeMap;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::geom::V2;
use crate::types::{AgentType, builtin_types};
use crate::{MAX_KINDS, Result, SimError};

/// Which force model to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    /// The study's equations (4)-(10) with all five Table 2 factors (see [`crate::forces::paper`]).
    #[default]
    Paper,
    /// pysocialforce 1.1.2 stock behaviour, quirks included (see [`crate::forces::pysf`]).
    Pysocialforce,
}

/// How neighbours are found for agent-agent forces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NeighbourMode {
    /// `exact` up to [`AUTO_EXACT_MAX_AGENTS`] agents, `grid` above.
    #[default]
    Auto,
    /// Uniform grid, agent-agent forces only within `cutoff_m`.
    Grid,
    /// All pairs (O(n^2)), no cut-off.
    Exact,
}

/// Default time step of the `paper` model, s.
pub const DEFAULT_DT_PAPER: f64 = 0.1;

/// `auto` uses all pairs up to this many agents.
pub const AUTO_EXACT_MAX_AGENTS: usize = 128;
/// Default agent-agent cut-off of the grid mode, m.
pub const DEFAULT_CUTOFF_M: f64 = 10.0;

fn default_cutoff() -> f64 {
    DEFAULT_CUTOFF_M
}

/// Neighbour search settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Neighbours {
    /// `auto` (default), `grid` or `exact`.
    #[serde(default)]
    pub mode: NeighbourMode,
    /// Cut-off distance of the grid mode (centre to centre), m. Default 10.
    #[serde(default = "default_cutoff")]
    pub cutoff_m: f64,
}

impl Default for Neighbours {
    fn default() -> Self {
        Neighbours {
            mode: NeighbourMode::Auto,
            cutoff_m: DEFAULT_CUTOFF_M,
        }
    }
}

/// How the four numbers of an obstacle are ordered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObstacleOrder {
    /// `[x1, y1, x2, y2]` (default).
    #[default]
    X1y1x2y2,
    /// `[x1, x2, y1, y2]`, pysocialforce's tuple order, so that obstacle lists written for
    /// pysocialforce can be pasted unchanged.
    X1x2y1y2,
}

/// One agent of the request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentSpec {
    /// Start position `[x, y]`, local metres.
    pub position: V2,
    /// Initial velocity `[vx, vy]`, m/s. The pysocialforce model derives the agent's desired and
    /// maximum speed from it (1.3 x |velocity|): an agent at rest never moves there.
    #[serde(default)]
    pub velocity: V2,
    /// Goal `[x, y]`.
    pub goal: V2,
    /// Kind: `pedestrian`, `type1`, `type2` or a name from the scenario's `types`.
    #[serde(default = "default_kind")]
    pub kind: String,
    /// Group id; agents sharing an id form a group (Moussaid 2010 group forces).
    #[serde(default)]
    pub group: Option<u32>,
    /// Relaxation time, s (paper model; default 0.5). pysocialforce ignores it (its desired force
    /// reads the 0.5 s relaxation time from its config).
    #[serde(default)]
    pub tau: Option<f64>,
    /// Override of the kind's desired speed, m/s (paper model only).
    #[serde(default)]
    pub desired_speed: Option<f64>,
    /// Intermediate targets visited in order before `goal` (an agent switches to the next one
    /// once within [`WAYPOINT_RADIUS_M`]). Not a pysocialforce feature: there it is an extension
    /// that swaps the goal column.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub waypoints: Vec<V2>,
    /// A line `[x1, y1, x2, y2]` (an exit, a door) the agent passes before its waypoints and
    /// goal; `paper` model only (`pysocialforce` ignores it). Until a step of the agent crosses
    /// the line, its target is the nearest point of the line shortened by the agent's body
    /// radius at both ends (its midpoint when shorter than the body), i.e. it walks the
    /// shortest way through the opening instead of towards one fixed point; afterwards it
    /// heads for its waypoints and goal. Waypoints are not consumed before the gate is passed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gate: Option<[f64; 4]>,
}

/// An agent moves on to its next waypoint when closer than this, m.
pub const WAYPOINT_RADIUS_M: f64 = 1.0;

fn default_kind() -> String {
    "pedestrian".to_string()
}

/// A marked segment (gate or street cross-section) for pass-by times, flow and density.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Section {
    /// The line `[x1, y1, x2, y2]` agents cross.
    pub line: [f64; 4],
    /// Density is measured in the rectangle reaching this far on both sides of the line, m
    /// (default 2, so the area is `length x 4 m`).
    #[serde(default = "default_depth")]
    pub depth_m: f64,
}

fn default_depth() -> f64 {
    2.0
}

/// A complete simulation request. This is what the HTTP API accepts verbatim.
///
/// Unknown fields are rejected. Minimal example:
/// ```
/// let s: shyway_sim::Scenario = serde_json::from_str(r#"{
///   "agents": [{"position": [0, 0], "velocity": [1, 0], "goal": [10, 0], "kind": "type1"}],
///   "obstacles": [[5, 1, 5, 3]], "max_time_s": 30
/// }"#).unwrap();
/// let out = shyway_sim::run(&s, &shyway_sim::Limits::default()).unwrap();
/// assert!(out.metrics.all_arrived);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The agents; their index in this list is their id in the output.
    pub agents: Vec<AgentSpec>,
    /// Obstacles, line segments in local metres (order see `obstacle_order`).
    #[serde(default)]
    pub obstacles: Vec<[f64; 4]>,
    /// Order of the obstacle numbers, default `x1y1x2y2`.
    #[serde(default)]
    pub obstacle_order: ObstacleOrder,
    /// `paper` (default) or `pysocialforce`.
    #[serde(default)]
    pub model: Model,
    /// Time step, s. Default 0.4 for `pysocialforce` (its step width, which the study used) and
    /// [`DEFAULT_DT_PAPER`] = 0.1 for `paper`: at 0.4 s the explicit Euler step of the paper
    /// model's stiff terms (gaze force `-4 alpha v`: `4 alpha dt > 1` for alpha > 0.63 rad; wall
    /// force `a/b = 100 s^-2`) overshoots and oscillates.
    #[serde(default)]
    pub dt: Option<f64>,
    /// Number of steps. Give either this or `max_time_s`; neither means `max_time_s` = 300.
    #[serde(default)]
    pub steps: Option<u64>,
    /// Simulated duration, s (`steps = ceil(max_time_s / dt)`).
    #[serde(default)]
    pub max_time_s: Option<f64>,
    /// Seed of the fluctuation force (`noise`); presets also use it to place their crowds.
    #[serde(default)]
    pub seed: u64,
    /// `[lat, lon]` of the local origin; turns output coordinates into `[lon, lat]`.
    #[serde(default)]
    pub anchor: Option<[f64; 2]>,
    /// Add `local_xy` (local metres) to every trajectory feature.
    #[serde(default)]
    pub include_local: bool,
    /// Marked gate/street segment for pass-by times, flow and density.
    #[serde(default)]
    pub section: Option<Section>,
    /// Shy distance (gap between bodies, i.e. centre distance minus both radii), m. Default 0.5.
    #[serde(default)]
    pub shy_distance_m: Option<f64>,
    /// Extra or overriding kinds.
    #[serde(default)]
    pub types: BTreeMap<String, AgentType>,
    /// Neighbour search.
    #[serde(default)]
    pub neighbours: Neighbours,
    /// Whether arrived agents leave the scene. Default: true for `paper`, false for
    /// `pysocialforce` (which freezes them at their goal).
    #[serde(default)]
    pub leave_on_arrival: Option<bool>,
    /// An agent has arrived when closer than this to its goal, m. Default 0.5.
    #[serde(default)]
    pub arrival_radius_m: Option<f64>,
    /// An agent counts as stopped/waiting below this speed, m/s. Default 0.1.
    #[serde(default)]
    pub stop_speed_mps: Option<f64>,
    /// End the run as soon as every agent has arrived. Default true.
    #[serde(default)]
    pub stop_when_arrived: Option<bool>,
    /// Standard deviation of a Gaussian fluctuation force per axis, m/s^2 (paper model only,
    /// default 0). Drawn from ChaCha8 seeded with `seed`.
    #[serde(default)]
    pub noise: f64,
    /// Anisotropy `lambda` in [0, 1] of the `paper` model's agent-agent forces (off when absent,
    /// as in the study's presets): the social and pedestrian-repulsive force on i from j are
    /// multiplied by `lambda + (1 - lambda) (1 + cos phi) / 2`, `phi` the angle between i's
    /// desired direction and the direction to j (Helbing & Johansson 2009, "Pedestrian, crowd
    /// and evacuation dynamics", Encyclopedia of Complexity and Systems Science). So a
    /// neighbour straight behind acts with weight `lambda`, one straight ahead with 1. Used by
    /// the validation corridor and bottleneck (`docs/simulation-validation.md`); ignored by
    /// `pysocialforce`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub anisotropy: Option<f64>,
    /// Whether the `paper` model's body contact has Helbing, Farkas & Vicsek's sliding friction
    /// `kappa g dv_t` (default, absent: yes, as in the study's presets). `false` keeps the
    /// compression force and the overlap projection and drops the friction, between bodies and
    /// with walls: the option the bottleneck validation uses (`docs/simulation-validation.md`,
    /// where the friction makes every crowd at an exit of 0.8 m arch and clog). Ignored by
    /// `pysocialforce`, which has no body force.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_friction: Option<bool>,
}

/// Bounds on a request, for a server.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Maximum number of agents.
    pub max_agents: usize,
    /// Maximum number of steps.
    pub max_steps: u64,
    /// Maximum agents x (steps + 1) trajectory samples (memory bound).
    pub max_samples: u64,
    /// Maximum wall time; checked between steps.
    pub max_wall_time: Duration,
}

impl Default for Limits {
    /// 20,000 agents, 100,000 steps, 50 million samples, 60 s.
    fn default() -> Self {
        Limits {
            max_agents: 20_000,
            max_steps: 100_000,
            max_samples: 50_000_000,
            max_wall_time: Duration::from_secs(60),
        }
    }
}

impl Limits {
    /// No bounds at all (tests, benches).
    pub fn unlimited() -> Self {
        Limits {
            max_agents: usize::MAX,
            max_steps: u64::MAX,
            max_samples: u64::MAX,
            max_wall_time: Duration::MAX,
        }
    }
}

/// Resolved per-agent parameters.
#[derive(Debug, Clone)]
pub(crate) struct Resolved {
    pub dt: f64,
    pub steps: u64,
    pub leave_on_arrival: bool,
    pub arrival_radius: f64,
    pub stop_speed: f64,
    pub stop_when_arrived: bool,
    pub shy: f64,
    pub exact: bool,
    pub cutoff: f64,
    /// Obstacles normalised to `[x1, y1, x2, y2]`.
    pub obstacles: Vec<[f64; 4]>,
    /// Dense kind index per agent.
    pub kind_idx: Vec<usize>,
    /// Kind names by dense index.
    pub kind_names: Vec<String>,
    pub kind_types: Vec<AgentType>,
    /// Groups (member agent indices, in request order), only groups with >= 1 member.
    pub groups: Vec<Vec<usize>>,
}

fn finite(field: impl FnOnce() -> String, v: &[f64]) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(SimError::NotFinite { field: field() })
    }
}

fn range(field: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(SimError::OutOfRange {
            field: field.to_string(),
            reason: format!("must be in [{lo}, {hi}], got {v}"),
        })
    }
}

/// Largest coordinate magnitude accepted, m.
pub const MAX_COORD_M: f64 = 1.0e6;

/// Shortest section line and smallest non-zero section depth accepted, m (1 mm): keeps flow per
/// metre and density per square metre finite.
pub const MIN_SECTION_M: f64 = 1.0e-3;

/// Most obstacle sample points of the `pysocialforce` model (10 per metre of wall), i.e.
/// 100 km of wall.
pub const MAX_OBSTACLE_POINTS: usize = 1_000_000;

impl Scenario {
    /// Check the request against the model's rules and the limits, without running it.
    pub fn validate(&self, limits: &Limits) -> Result<()> {
        self.resolve(limits).map(|_| ())
    }

    /// The effective time step, s.
    pub fn effective_dt(&self) -> f64 {
        self.dt.unwrap_or(match self.model {
            Model::Paper => DEFAULT_DT_PAPER,
            Model::Pysocialforce => crate::forces::pysf::STEP_WIDTH,
        })
    }

    pub(crate) fn resolve(&self, limits: &Limits) -> Result<Resolved> {
        if self.agents.is_empty() {
            return Err(SimError::NoAgents);
        }
        if self.agents.len() > limits.max_agents {
            return Err(SimError::TooManyAgents {
                n: self.agents.len(),
                max: limits.max_agents,
            });
        }
        let dt = self.effective_dt();
        if !(dt.is_finite() && dt > 0.0 && dt <= 10.0) {
            return Err(SimError::BadDt(dt));
        }
        let steps = match (self.steps, self.max_time_s) {
            (Some(_), Some(_)) => {
                return Err(SimError::BadDuration(
                    "give either steps or max_time_s, not both".into(),
                ));
            }
            (Some(0), None) => return Err(SimError::BadDuration("steps must be >= 1".into())),
            (Some(n), None) => n,
            (None, t) => {
                let t = t.unwrap_or(300.0);
                if !(t.is_finite() && t > 0.0) {
                    return Err(SimError::BadDuration(format!(
                        "max_time_s must be a positive finite number, got {t}"
                    )));
                }
                let n = (t / dt - 1e-9).ceil();
                if n > u64::MAX as f64 / 2.0 {
                    return Err(SimError::TooManySteps {
                        n: u64::MAX,
                        max: limits.max_steps,
                    });
                }
                (n as u64).max(1)
            }
        };
        if steps > limits.max_steps {
            return Err(SimError::TooManySteps {
                n: steps,
                max: limits.max_steps,
            });
        }
        let samples = (self.agents.len() as u64).saturating_mul(steps.saturating_add(1));
        if samples > limits.max_samples {
            return Err(SimError::TooManySamples {
                n: samples,
                max: limits.max_samples,
            });
        }

        let mut table = builtin_types();
        for (name, t) in &self.types {
            t.validate(name)?;
            table.insert(name.clone(), t.clone());
        }

        let mut kind_names: Vec<String> = Vec::new();
        let mut kind_idx = Vec::with_capacity(self.agents.len());
        let mut group_ids: Vec<u32> = Vec::new();
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for (i, a) in self.agents.iter().enumerate() {
            finite(|| format!("agents[{i}].position"), &a.position)?;
            finite(|| format!("agents[{i}].velocity"), &a.velocity)?;
            finite(|| format!("agents[{i}].goal"), &a.goal)?;
            if a.waypoints.len() > 1000 {
                return Err(SimError::OutOfRange {
                    field: format!("agents[{i}].waypoints"),
                    reason: "at most 1000 waypoints".into(),
                });
            }
            if let Some(g) = a.gate {
                let field = || format!("agents[{i}].gate");
                finite(field, &g)?;
                if g.iter().any(|c| c.abs() > MAX_COORD_M) {
                    return Err(SimError::OutOfRange {
                        field: field(),
                        reason: format!("coordinates must be within +-{MAX_COORD_M} m"),
                    });
                }
            }
            for (w, p) in a.waypoints.iter().enumerate() {
                finite(|| format!("agents[{i}].waypoints[{w}]"), p)?;
                if p.iter().any(|c| c.abs() > MAX_COORD_M) {
                    return Err(SimError::OutOfRange {
                        field: format!("agents[{i}].waypoints[{w}]"),
                        reason: format!("coordinates must be within +-{MAX_COORD_M} m"),
                    });
                }
            }
            for (f, v) in [("position", a.position), ("goal", a.goal)] {
                if v.iter().any(|c| c.abs() > MAX_COORD_M) {
                    return Err(SimError::OutOfRange {
                        field: format!("agents[{i}].{f}"),
                        reason: format!("coordinates must be within +-{MAX_COORD_M} m"),
                    });
                }
            }
            if a.velocity.iter().any(|c| c.abs() > 100.0) {
                return Err(SimError::OutOfRange {
                    field: format!("agents[{i}].velocity"),
                    reason: "must be within +-100 m/s".into(),
                });
            }
            if let Some(t) = a.tau {
                range(&format!("agents[{i}].tau"), t, 0.01, 100.0)?;
            }
            if let Some(s) = a.desired_speed {
                range(&format!("agents[{i}].desired_speed"), s, 0.0, 50.0)?;
            }
            if !table.contains_key(&a.kind) {
                return Err(SimError::UnknownKind {
                    index: i,
                    kind: a.kind.clone(),
                    known: table.keys().cloned().collect::<Vec<_>>().join(", "),
                });
            }
            let k = match kind_names.iter().position(|n| n == &a.kind) {
                Some(k) => k,
                None => {
                    kind_names.push(a.kind.clone());
                    kind_names.len() - 1
                }
            };
            kind_idx.push(k);
            if let Some(g) = a.group {
                match group_ids.iter().position(|x| *x == g) {
                    Some(p) => groups[p].push(i),
                    None => {
                        group_ids.push(g);
                        groups.push(vec![i]);
                    }
                }
            }
        }
        if kind_names.len() > MAX_KINDS {
            return Err(SimError::TooManyKinds(kind_names.len()));
        }
        let kind_types = kind_names.iter().map(|n| table[n].clone()).collect();

        let mut obstacles = Vec::with_capacity(self.obstacles.len());
        for (i, o) in self.obstacles.iter().enumerate() {
            finite(|| format!("obstacles[{i}]"), o)?;
            if o.iter().any(|c| c.abs() > MAX_COORD_M) {
                return Err(SimError::OutOfRange {
                    field: format!("obstacles[{i}]"),
                    reason: format!("coordinates must be within +-{MAX_COORD_M} m"),
                });
            }
            obstacles.push(match self.obstacle_order {
                ObstacleOrder::X1y1x2y2 => *o,
                ObstacleOrder::X1x2y1y2 => [o[0], o[2], o[1], o[3]],
            });
        }
        if self.model == Model::Pysocialforce {
            // pysocialforce samples each segment at 10 points per metre before the first step:
            // bound that memory and time (a 2 km wall is 20,000 points).
            let points: f64 = obstacles
                .iter()
                .map(|o| {
                    let (dx, dy) = (o[0] - o[2], o[1] - o[3]);
                    ((dx * dx + dy * dy).sqrt() * crate::forces::pysf::RESOLUTION).floor()
                })
                .sum();
            if points > MAX_OBSTACLE_POINTS as f64 {
                return Err(SimError::OutOfRange {
                    field: "obstacles".into(),
                    reason: format!(
                        "the pysocialforce model samples obstacles at 10 points per metre: \
                         {points} points exceed the limit of {MAX_OBSTACLE_POINTS}"
                    ),
                });
            }
        }
        if let Some(a) = self.anchor {
            finite(|| "anchor".into(), &a)?;
            range("anchor[0] (lat)", a[0], -89.0, 89.0)?;
            range("anchor[1] (lon)", a[1], -180.0, 180.0)?;
        }
        if let Some(s) = &self.section {
            finite(|| "section.line".into(), &s.line)?;
            if s.line.iter().any(|c| c.abs() > MAX_COORD_M) {
                return Err(SimError::OutOfRange {
                    field: "section.line".into(),
                    reason: format!("coordinates must be within +-{MAX_COORD_M} m"),
                });
            }
            range("section.depth_m", s.depth_m, 0.0, 1.0e4)?;
            if s.depth_m > 0.0 && s.depth_m < MIN_SECTION_M {
                return Err(SimError::OutOfRange {
                    field: "section.depth_m".into(),
                    reason: format!("must be 0 or at least {MIN_SECTION_M} m, got {}", s.depth_m),
                });
            }
            let (dx, dy) = (s.line[2] - s.line[0], s.line[3] - s.line[1]);
            let len = (dx * dx + dy * dy).sqrt();
            if len < MIN_SECTION_M {
                return Err(SimError::OutOfRange {
                    field: "section.line".into(),
                    reason: if len == 0.0 {
                        "has zero length".into()
                    } else {
                        format!("is {len} m long, shorter than {MIN_SECTION_M} m")
                    },
                });
            }
        }
        let shy = self.shy_distance_m.unwrap_or(0.5);
        range("shy_distance_m", shy, 0.0, 100.0)?;
        let arrival_radius = self.arrival_radius_m.unwrap_or(0.5);
        range("arrival_radius_m", arrival_radius, 0.0, 1.0e3)?;
        let stop_speed = self.stop_speed_mps.unwrap_or(0.1);
        range("stop_speed_mps", stop_speed, 0.0, 100.0)?;
        range("noise", self.noise, 0.0, 100.0)?;
        if let Some(l) = self.anisotropy {
            range("anisotropy", l, 0.0, 1.0)?;
        }
        range("neighbours.cutoff_m", self.neighbours.cutoff_m, 0.5, 1.0e3)?;
        let exact = match self.neighbours.mode {
            NeighbourMode::Exact => true,
            NeighbourMode::Grid => false,
            NeighbourMode::Auto => self.agents.len() <= AUTO_EXACT_MAX_AGENTS,
        };
        Ok(Resolved {
            dt,
            steps,
            leave_on_arrival: self.leave_on_arrival.unwrap_or(self.model == Model::Paper),
            arrival_radius,
            stop_speed,
            stop_when_arrived: self.stop_when_arrived.unwrap_or(true),
            shy,
            exact,
            cutoff: self.neighbours.cutoff_m,
            obstacles,
            kind_idx,
            kind_names,
            kind_types,
            groups,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one() -> Scenario {
        serde_json::from_str(
            r#"{"agents":[{"position":[0,0],"velocity":[1,0],"goal":[5,0],"kind":"type1"}]}"#,
        )
        .unwrap()
    }

    #[test]
    fn pysocialforce_obstacle_samples_are_bounded() {
        let l = Limits::default();
        let mut s = one();
        s.model = Model::Pysocialforce;
        s.obstacles = vec![[-1.0e6, 0.0, 1.0e6, 0.0]];
        assert!(matches!(
            s.validate(&l),
            Err(SimError::OutOfRange { ref field, .. }) if field == "obstacles"
        ));
        s.obstacles = vec![[0.0, 5.0, 2000.0, 5.0]; 40];
        assert!(s.validate(&l).is_ok());
        // the paper model indexes segments instead of sampling them
        s.model = Model::Paper;
        s.obstacles = vec![[-1.0e6, 0.0, 1.0e6, 0.0]; 5];
        assert!(s.validate(&l).is_ok());
    }

    #[test]
    fn validation_errors() {
        let l = Limits::default();
        assert!(one().validate(&l).is_ok());
        let mut s = one();
        s.agents.clear();
        assert_eq!(s.validate(&l), Err(SimError::NoAgents));
        let mut s = one();
        s.agents[0].position[0] = f64::NAN;
        assert!(matches!(s.validate(&l), Err(SimError::NotFinite { .. })));
        let mut s = one();
        s.agents[0].kind = "hoverboard".into();
        assert!(matches!(s.validate(&l), Err(SimError::UnknownKind { .. })));
        let mut s = one();
        s.dt = Some(0.0);
        assert_eq!(s.validate(&l), Err(SimError::BadDt(0.0)));
        let mut s = one();
        s.dt = Some(f64::INFINITY);
        assert!(matches!(s.validate(&l), Err(SimError::BadDt(_))));
        let mut s = one();
        s.steps = Some(10);
        s.max_time_s = Some(3.0);
        assert!(matches!(s.validate(&l), Err(SimError::BadDuration(_))));
        let mut s = one();
        s.obstacles.push([0.0, f64::NAN, 1.0, 1.0]);
        assert!(matches!(s.validate(&l), Err(SimError::NotFinite { .. })));
        let mut s = one();
        s.steps = Some(1000);
        let small = Limits {
            max_steps: 10,
            ..Limits::default()
        };
        assert!(matches!(
            s.validate(&small),
            Err(SimError::TooManySteps { .. })
        ));
        let small = Limits {
            max_agents: 0,
            ..Limits::default()
        };
        assert!(matches!(
            one().validate(&small),
            Err(SimError::TooManyAgents { .. })
        ));
    }

    #[test]
    fn unknown_fields_rejected() {
        let r: std::result::Result<Scenario, _> =
            serde_json::from_str(r#"{"agents":[],"modle":"paper"}"#);
        assert!(r.is_err());
    }

    #[test]
    fn custom_type() {
        let s: Scenario = serde_json::from_str(
            r#"{"agents":[{"position":[0,0],"velocity":[1,0],"goal":[5,0],"kind":"bike"}],
            "types":{"bike":{"desired_speed":4,"radius":0.6,"is_pmd":true,
            "factors":{"goal":1,"ped_repulsive":2,"space_repulsive":1,"social":6,"obstacle":12}}}}"#,
        )
        .unwrap();
        let r = s.resolve(&Limits::default()).unwrap();
        assert_eq!(r.kind_types[0].desired_speed, 4.0);
    }
}
