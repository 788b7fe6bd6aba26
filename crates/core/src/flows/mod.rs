//! Network planning: many origin-destination pairs routed at once, their flows added up
//! per directed edge and zone, and two scenarios compared.
//!
//! [`od`] reads OD sets, [`run::run_flows_until`] routes them (grouped by box, parallel,
//! shardable), [`aggregate`] holds the exact totals, [`compare`] the what-if difference and
//! [`export`] the GeoJSON and CSV views.

pub mod aggregate;
pub mod compare;
pub mod export;
pub mod od;
pub mod run;

pub use aggregate::{FlowTotals, SideTotals, ZoneNear};
pub use compare::FlowComparison;
pub use od::{OdError, OdPair, OdSet, RowError};
pub use run::{
    BoxSharing, FlowError, FlowMeta, FlowOptions, FlowResult, FlowScenario, PairRecord, Shard,
    run_flows_until, run_scenarios_until,
};
