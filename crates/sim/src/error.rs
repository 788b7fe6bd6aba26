//! Error type of the crate.

use thiserror::Error;

/// Everything that can go wrong when validating or running a scenario.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// A number in the request is NaN or infinite.
    #[error("{field} is not a finite number")]
    NotFinite {
        /// Where the number was found, e.g. `agents[3].position`.
        field: String,
    },
    /// The scenario has no agents.
    #[error("the scenario has no agents")]
    NoAgents,
    /// An agent refers to a kind that is neither built in nor in `types`.
    #[error("agents[{index}] has unknown kind {kind:?} (known: {known})")]
    UnknownKind {
        /// Index of the agent in the request.
        index: usize,
        /// The kind it asked for.
        kind: String,
        /// Comma separated list of known kinds.
        known: String,
    },
    /// The time step is not in (0, 10] s.
    #[error("dt must be in (0, 10] s, got {0}")]
    BadDt(f64),
    /// Neither a valid `steps` nor `max_time_s`, or both.
    #[error("bad duration: {0}")]
    BadDuration(String),
    /// A value is out of its allowed range.
    #[error("{field}: {reason}")]
    OutOfRange {
        /// Offending field.
        field: String,
        /// Human readable reason.
        reason: String,
    },
    /// Too many agents for the [`crate::Limits`].
    #[error("{n} agents exceed the limit of {max}")]
    TooManyAgents {
        /// Requested.
        n: usize,
        /// Allowed.
        max: usize,
    },
    /// Too many steps for the [`crate::Limits`].
    #[error("{n} steps exceed the limit of {max}")]
    TooManySteps {
        /// Requested.
        n: u64,
        /// Allowed.
        max: u64,
    },
    /// Agents x steps exceed the sample limit of [`crate::Limits`].
    #[error("{n} trajectory samples exceed the limit of {max}")]
    TooManySamples {
        /// Requested (agents x (steps + 1)).
        n: u64,
        /// Allowed.
        max: u64,
    },
    /// The run took longer than [`crate::Limits::max_wall_time`].
    #[error("wall time limit of {limit_ms} ms exceeded after {steps_done} steps")]
    WallTimeExceeded {
        /// The limit.
        limit_ms: u128,
        /// Steps completed before stopping.
        steps_done: u64,
    },
    /// The run was cancelled (its request timed out or the service is shutting down).
    #[error("cancelled after {steps_done} steps")]
    Cancelled {
        /// Steps completed before stopping.
        steps_done: u64,
    },
    /// More distinct kinds in one scenario than the metrics support.
    #[error("{0} distinct kinds in one scenario, at most {max} are supported", max = crate::MAX_KINDS)]
    TooManyKinds(usize),
    /// A type definition is invalid.
    #[error("type {name:?}: {reason}")]
    BadType {
        /// Type name.
        name: String,
        /// Why.
        reason: String,
    },
    /// Unknown preset name.
    #[error("unknown preset {0:?} (known: {known})", known = crate::presets::NAMES.join(", "))]
    UnknownPreset(String),
}

/// `Result` with [`SimError`].
pub type Result<T> = std::result::Result<T, SimError>;
