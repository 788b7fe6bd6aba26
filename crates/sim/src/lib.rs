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
//! [`Outcome::to_geojson`], [`presets::build`], [`sweep()`], and with the default `render` feature
//! [`render::trajectories_png`].
//!
//! ## Neighbour search and its error
//! Agent-agent forces use a uniform grid with a cut-off (default [`DEFAULT_CUTOFF_M`] = 10 m,
//! centre to centre) or all pairs (`neighbours.mode = "exact"`; `auto`, the default, is exact up
//! to [`scenario::AUTO_EXACT_MAX_AGENTS`] agents). See the crate README for the measured force
//! error of the cut-off.

pub mod error;
pub mod forces;
mod geom;
mod grid;
pub mod metrics;
pub mod outcome;
pub mod presets;
#[cfg(feature = "render")]
pub mod render;
pub mod scenario;
mod sim;
pub mod sweep;
pub mod types;

pub use error::{Result, SimError};
pub use geom::V2;
pub use metrics::Metrics;
pub use outcome::{AgentTrack, Outcome, local_to_lonlat};
pub use scenario::{
    AgentSpec, DEFAULT_CUTOFF_M, DEFAULT_DT_PAPER, Limits, Model, NeighbourMode, Neighbours,
    ObstacleOrder, Scenario, Section,
};
pub use sim::{Simulation, run};
pub use sweep::{SweepRow, SweepSpec, sweep};
pub use types::{AgentType, Factors, builtin_types};

/// At most this many distinct kinds may appear in one scenario.
pub const MAX_KINDS: usize = 16;
