//! Routing: the social and the shortest route of a checked request, and a profile's graph.

use crate::error::{AppError, Result};
use crate::state::AppState;
use shyway_core::route::ChargingStop;
use shyway_core::usage::UsageDensity;
use shyway_core::zones::Zones;
use shyway_core::{
    BcMode, Cancel, HazardParams, LonLat, RouteOutcome, RouteQuery as CoreQuery, StreetGraph,
};
use std::sync::Arc;

/// A parsed route request.
#[derive(Debug, Clone)]
pub struct RouteRequest {
    /// Origin.
    pub from: LonLat,
    /// Destination.
    pub to: LonLat,
    /// Profile name.
    pub profile: String,
    /// Hyperparameters.
    pub params: HazardParams,
    /// Box side, metres.
    pub box_m: f64,
    /// Betweenness mode.
    pub bc: BcMode,
    /// Zones sent with the request (what-if studies), else the city's.
    pub zones: Option<Arc<Zones>>,
    /// Usage density (IC).
    pub usage: Option<Arc<UsageDensity>>,
    /// Battery range in metres: beyond it, the route stops at a charging station.
    pub battery_range_m: Option<f64>,
}

/// The graph of a profile, or a 400 naming the profiles there are.
pub fn profile_graph(state: &AppState, name: &str) -> Result<Arc<StreetGraph>> {
    state.city().graphs.get(name).cloned().ok_or_else(|| {
        AppError::InvalidValue(format!(
            "unknown profile {name:?}; expected one of {}",
            state
                .city()
                .graphs
                .keys()
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        ))
    })
}

/// Runs a parsed request (CPU-bound: call it off the async executor, see
/// [`crate::work::Work::run`]); stops soon after `cancel` is cancelled. With a battery
/// range the answer may carry a charging stop.
pub fn route(
    state: &AppState,
    req: &RouteRequest,
    cancel: &Cancel,
) -> Result<(RouteOutcome, Option<ChargingStop>, Arc<StreetGraph>)> {
    let graph = profile_graph(state, &req.profile)?;
    let zones = req
        .zones
        .clone()
        .unwrap_or_else(|| Arc::clone(&state.city().zones));
    let q = CoreQuery {
        from: req.from,
        to: req.to,
        params: req.params.clone(),
        box_m: req.box_m,
        box_snap_m: state.config().routing.box_snap_m,
        box_side_step_m: 0.0,
        snap_max_m: state.config().snap_max_m,
        zones: &zones,
        usage: req.usage.as_deref(),
        bc: req.bc,
        growth: state.config().routing.growth(),
    };
    match req.battery_range_m {
        None => {
            let outcome = shyway_core::route_until(&graph, state.bc_cache(), &q, cancel)?;
            Ok((outcome, None, graph))
        }
        Some(range) => {
            let b =
                shyway_core::route_with_battery_until(&graph, state.bc_cache(), &q, range, cancel)?;
            Ok((b.direct, b.stop, graph))
        }
    }
}
