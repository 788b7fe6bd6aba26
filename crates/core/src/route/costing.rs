//! Costing: the per-edge scores HAZ, PA, BC, IC and the main-road score of a sub-network,
//! from its zone distances, its road classes, its betweenness and the observed usage, on
//! the box's band width ([`adaptive_band_m`]). The search turns them into weights.

use crate::graph::StreetGraph;
use crate::hazard::{HazardParams, Penalty, adaptive_band_m};
use crate::subnet_bc::{EdgeZoneDistances, SubnetBc};
use crate::usage::UsageDensity;
use crate::zones::Zones;
use shyway_cancel::{Cancel, Cancelled};
use std::sync::Arc;

/// Per-edge scores of a sub-network, by local edge id.
#[derive(Debug, Clone, Default)]
pub struct EdgeScores {
    /// Distances to the nearest zones, as the sub-network keeps them.
    pub distances: Arc<EdgeZoneDistances>,
    /// HAZ.
    pub haz: Vec<f64>,
    /// PA.
    pub pa: Vec<f64>,
    /// BC, scaled to `[0, bc_max]`.
    pub bc: Vec<f64>,
    /// IC, scaled to `[0, ic_max]`.
    pub ic: Vec<f64>,
    /// The main-road score by road class ([`HazardParams::main_road`]).
    pub road: Vec<f64>,
    /// Width of one HAZ band in this box, metres ([`adaptive_band_m`]).
    pub band_m: f64,
}

impl EdgeScores {
    /// HAZ + PA + BC + IC + main-road score of local edge `e`.
    pub fn score(&self, e: usize) -> f64 {
        self.haz[e] + self.pa[e] + self.bc[e] + self.ic[e] + self.road[e]
    }
}

/// Scores every edge of a sub-network.
pub fn score_edges(
    graph: &StreetGraph,
    sub: &SubnetBc,
    zones: &Zones,
    params: &HazardParams,
    usage: Option<&UsageDensity>,
) -> EdgeScores {
    match score_edges_until(graph, sub, zones, params, usage, &Cancel::never()) {
        Ok(s) => s,
        Err(Cancelled) => unreachable!("a token that is never cancelled"),
    }
}

/// [`score_edges`] that stops soon after `cancel` is cancelled.
pub fn score_edges_until(
    graph: &StreetGraph,
    sub: &SubnetBc,
    zones: &Zones,
    params: &HazardParams,
    usage: Option<&UsageDensity>,
    cancel: &Cancel,
) -> Result<EdgeScores, Cancelled> {
    let m = sub.net.edge_count();
    let d = sub.zone_distances_until(graph, zones, cancel)?;
    let edges = &sub.net.edges;
    let length = |i: usize| graph.edge(edges[i]).length_m;
    let stretches = |i: usize| d.profiles.stretches(i, length(i), d.zone_m[i]);
    let band_m = adaptive_band_m(params, (0..m).flat_map(stretches));
    let per_metre = matches!(params.penalty, Penalty::PerMetre { .. });
    let haz = match per_metre {
        // Each stretch pays its own band: the edge's HAZ is their length-weighted mean.
        true => (0..m)
            .map(|i| {
                let len = length(i);
                if len.is_nan() || len <= 0.0 {
                    return params.haz_at(d.zone_m[i], band_m);
                }
                stretches(i)
                    .map(|(z, l)| params.haz_at(z, band_m) * l)
                    .sum::<f64>()
                    / len
            })
            .collect(),
        // Equation 2: the edge's nearest point decides.
        false => d.zone_m.iter().map(|&z| params.haz_at(z, band_m)).collect(),
    };
    let pa = (0..m)
        .map(|i| {
            let pa = params.pa_at(d.intersection_m[i]);
            // Per metre, an intersection charges the metres within its radius (at most a
            // diameter of the edge), not the whole of a long edge passing it.
            match per_metre {
                true if length(i) > 0.0 => pa * (2.0 * params.pa_radius_m / length(i)).min(1.0),
                _ => pa,
            }
        })
        .collect();
    let roads = params.main_road.iter().any(|&w| w > 0.0);
    Ok(EdgeScores {
        haz,
        road: match roads {
            true => edges
                .iter()
                .map(|&e| params.main_road_at(graph.edge(e).class()))
                .collect(),
            false => vec![0.0; m],
        },
        band_m,
        pa,
        distances: Arc::clone(&d),
        bc: sub.scaled(params.bc_max),
        ic: match usage {
            Some(u) if params.ic_max > 0.0 => u.edge_values(graph, &sub.net.edges, params.ic_max),
            _ => vec![0.0; m],
        },
    })
}
