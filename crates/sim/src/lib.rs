//! # shyway-sim
//!
//! Social force simulation of personal mobility devices (PMDs) among pedestrians, after
//! Mishra, Rajendran & Har (the "study", `shared/paper`). Pure library: no I/O, no async,
//! deterministic (a seeded ChaCha8 generator is the only randomness).
//!
//! Two models ([`Model`]):
//! * `paper` (default): the study's equations (4)-(10) with all five Table 2 factors acting;
//!   see [`forces::paper`].
//! * `pysocialforce`: pysocialforce 1.1.2's stock behaviour, quirks included; see
//!   [`forces::pysf`]. Cross-checked against the package in `tests/pysocialforce_crosscheck.rs`.
//!
//! Entry points: [`Scenario`] (serde), [`Limits`], [`run`] -> [`Outcome`],
//! [`Outcome::to_geojson`], [`presets::build`], [`sweep()`]. Pictures of an [`Outcome`] are drawn
//! by `shyway-render` (`trajectories_png`, from plain data), called by the server.
//!
//! ## Neighbour search and its error
//! Agent-agent forces use a uniform grid with a cut-off (default [`DEFAULT_CUTOFF_M`] = 10 m,
//! centre to centre) or all pairs (`neighbours.mode = "exact"`; `auto`, the default, is exact up
//! to [`scenario::AUTO_EXACT_MAX_AGENTS`] agents). See the crate README for the measured force
//! error of the cut-off.
//!
//! ## Degenerate input
//! A run never panics and never puts NaN or infinity into its trajectories or metrics
//! (property test `degenerate_scenes_never_panic_and_stay_finite` in `tests/degenerate.rs`).
//! What is not a valid scene is a [`SimError`] from validation, before anything runs:
//! non-finite numbers anywhere, coordinates (positions, goals, waypoints, obstacles, section)
//! beyond +-[`scenario::MAX_COORD_M`], velocities beyond +-100 m/s, kinds with a negative or
//! huge radius (outside [0, 5] m) or desired speed (outside [0, 50] m/s), a section line
//! shorter than [`scenario::MIN_SECTION_M`] or a section depth in (0, 1 mm), a non-positive
//! `dt`. Everything else is a scene with a defined behaviour:
//! * **Coincident agents** (exactly the same position): the social force uses the package's
//!   arithmetic, in which the direction between them is the zero vector; with different
//!   velocities that still gives a finite force along their relative velocity. With equal
//!   velocities as well it would be `0/0`; instead each is pushed with unit strength (times its
//!   social factor) along a deterministic direction, the unit vector from the other's current
//!   target to its own, or, if the targets coincide too, `-x` for the lower and `+x` for the
//!   higher index (see [`forces`]). The paper model's elliptical potential gives no force at
//!   zero distance, and group members on the same point do not repel each other through the
//!   group repulsion (its direction is the zero vector). The metrics count such pairs with a
//!   centre distance of 0.
//! * **Zero-length obstacles**: the `paper` model treats them as points (the nearest point of
//!   the segment is its end); the `pysocialforce` model samples `int(length x 10)` points per
//!   segment like the package, so a segment shorter than 0.1 m, a zero-length one included,
//!   has no points and no effect.
//! * **Agents inside or on an obstacle**: forces grow as `exp(-(d - R)/b)` with a negative
//!   body distance but stay finite (a body radius is at most 5 m) and speeds are capped, so the
//!   agent is pushed out. An agent whose centre lies exactly on a segment (or a sampled point)
//!   gets no force from it: the direction is undefined (zero vector).
//! * **Agent at its goal**: the goal direction is the zero vector, so the goal force only
//!   brakes; the agent arrives on the first check (`arrival_radius_m` > 0; with 0 it never
//!   counts as arrived). In `pysocialforce` it is frozen there like any agent within 0.5 m.
//! * **Zero speeds and radii**: a desired speed of 0 (or, in `pysocialforce`, an initial
//!   velocity of 0) means the agent never moves; a radius of 0 is a point body.

pub mod error;
mod fastmath;
pub mod forces;
mod geom;
mod grid;
pub mod metrics;
pub mod outcome;
mod pair_batch;
pub mod place_scene;
pub mod presets;
pub mod scenario;
mod sim;
pub mod sweep;
pub mod types;

pub use error::{Result, SimError};
pub use geom::V2;
pub use metrics::Metrics;
pub use outcome::{AgentTrack, Outcome, local_to_lonlat};
pub use pair_batch::{SimdLevel, simd_level};
pub use scenario::{
    AgentSpec, DEFAULT_CUTOFF_M, DEFAULT_DT_PAPER, Limits, Model, NeighbourMode, Neighbours,
    ObstacleOrder, Scenario, Section,
};
pub use shyway_cancel::Cancel;
pub use sim::{Simulation, run, run_until};
pub use sweep::{SweepRow, SweepSpec, sweep};
pub use types::{AgentType, Factors, builtin_types};

/// At most this many distinct kinds may appear in one scenario.
pub const MAX_KINDS: usize = 16;
