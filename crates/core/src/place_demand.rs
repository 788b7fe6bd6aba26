//! PMD demand of a place from the routing: which sampled trips the shortest and the social
//! routes send through the place's entrances.
//!
//! [`entrance_demand_until`] samples `pairs` origin-destination pairs on a ring around the
//! place (origin at a random bearing and distance in `[min_m, max_m]`, destination on the far
//! side, bearing + 180 deg +- 60 deg), routes each ([`crate::route_until`]: both the social
//! and the shortest path) and, for each path, finds the first and the last entrance it passes
//! (an edge of the path that crosses the outline at that entrance). If the sampled trips stand
//! for `pmd_per_hour` PMD trips in all, an entrance's arrival rate is
//! `pmd_per_hour x (paths entering there) / (pairs routed)`.

use crate::geometry::{LocalFrame, LonLat};
use crate::graph::StreetGraph;
use crate::hazard::HazardParams;
use crate::ids::EdgeIx;
use crate::place::Place;
use crate::route::{RouteError, RouteQuery, route_until};
use crate::subnet_bc::{BcCache, BcMode};
use crate::zones::Zones;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use shyway_cancel::Cancel;

/// Most pairs one demand estimate may route.
pub const MAX_PAIRS: usize = 100;

/// How to sample trips.
#[derive(Debug, Clone, PartialEq)]
pub struct DemandOptions {
    /// Pairs to route (at most [`MAX_PAIRS`]).
    pub pairs: usize,
    /// Nearest origin or destination to the place's centre, m.
    pub min_m: f64,
    /// Farthest, m.
    pub max_m: f64,
    /// Sampling seed.
    pub seed: u64,
    /// Routing box side, m.
    pub box_m: f64,
    /// Box-centre snap grid, m.
    pub box_snap_m: f64,
    /// Farthest a sampled point may be from the network, m.
    pub snap_max_m: f64,
    /// Cost parameters.
    pub params: HazardParams,
}

/// One path's passage through the place.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Passage {
    /// Entrance it comes in through.
    pub from: usize,
    /// Entrance it leaves through (`None` if it ends inside).
    pub to: Option<usize>,
}

/// Demand of one route kind.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RouteDemand {
    /// Paths that pass through the place.
    pub through: usize,
    /// Their passages.
    pub passages: Vec<Passage>,
    /// Paths entering per entrance.
    pub per_entrance: Vec<usize>,
}

/// The demand under both route kinds.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct EntranceDemand {
    /// Pairs routed (pairs with no route or too far from the network are skipped).
    pub routed: usize,
    /// Pairs skipped.
    pub skipped: usize,
    /// Shortest routes.
    pub shortest: RouteDemand,
    /// Social routes.
    pub social: RouteDemand,
}

/// Errors of [`entrance_demand_until`].
#[derive(Debug, thiserror::Error)]
pub enum DemandError {
    /// Bad options.
    #[error("{0}")]
    Invalid(String),
    /// A routing error that is not about one pair (bounds, cancellation).
    #[error(transparent)]
    Route(#[from] RouteError),
}

fn passage(edges: &[EdgeIx], place: &Place) -> Option<Passage> {
    let at = |e: &EdgeIx| place.entrances.iter().position(|x| x.edges.contains(e));
    let hits: Vec<usize> = edges.iter().filter_map(at).collect();
    let from = *hits.first()?;
    let to = hits.iter().rev().copied().find(|t| *t != from);
    Some(Passage { from, to })
}

/// Estimates the entrance demand; see the module docs.
pub fn entrance_demand_until(
    graph: &StreetGraph,
    cache: &BcCache,
    zones: &Zones,
    place: &Place,
    o: &DemandOptions,
    cancel: &Cancel,
) -> Result<EntranceDemand, DemandError> {
    if o.pairs == 0 || o.pairs > MAX_PAIRS {
        return Err(DemandError::Invalid(format!(
            "pairs must be in 1..={MAX_PAIRS}, got {}",
            o.pairs
        )));
    }
    if !(o.min_m.is_finite() && o.max_m.is_finite() && 50.0 <= o.min_m && o.min_m < o.max_m)
        || o.max_m > 5_000.0
    {
        return Err(DemandError::Invalid(format!(
            "the ring must satisfy 50 <= min_m < max_m <= 5000, got [{}, {}]",
            o.min_m, o.max_m
        )));
    }
    let centre: LonLat = place.frame.origin();
    let frame = LocalFrame::new(centre);
    let mut rng = ChaCha8Rng::seed_from_u64(o.seed);
    let ne = place.entrances.len();
    let mut out = EntranceDemand {
        shortest: RouteDemand {
            per_entrance: vec![0; ne],
            ..RouteDemand::default()
        },
        social: RouteDemand {
            per_entrance: vec![0; ne],
            ..RouteDemand::default()
        },
        ..EntranceDemand::default()
    };
    let pt = |rng: &mut ChaCha8Rng, bearing: f64| {
        let r = rng.random_range(o.min_m..o.max_m);
        frame.unproject([r * bearing.cos(), r * bearing.sin()])
    };
    for _ in 0..o.pairs {
        cancel.check().map_err(RouteError::from)?;
        let a = rng.random_range(0.0..std::f64::consts::TAU);
        let b =
            a + std::f64::consts::PI + rng.random_range(-1.0..1.0) * std::f64::consts::FRAC_PI_3;
        let (from, to) = (pt(&mut rng, a), pt(&mut rng, b));
        let q = RouteQuery {
            from,
            to,
            params: o.params.clone(),
            box_m: o.box_m,
            box_snap_m: o.box_snap_m,
            box_side_step_m: 0.0,
            snap_max_m: o.snap_max_m,
            zones,
            usage: None,
            bc: BcMode::Exact,
            growth: crate::route::BoxGrowth::DEFAULT,
        };
        let r = match route_until(graph, cache, &q, cancel) {
            Ok(r) => r,
            Err(
                RouteError::TooFar { .. } | RouteError::SamePoint(_) | RouteError::NoRoute { .. },
            ) => {
                out.skipped += 1;
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        out.routed += 1;
        for (path, d) in [
            (&r.shortest, &mut out.shortest),
            (&r.social, &mut out.social),
        ] {
            if let Some(p) = passage(&path.edges, place) {
                d.through += 1;
                d.per_entrance[p.from] += 1;
                d.passages.push(p);
            }
        }
    }
    Ok(out)
}
