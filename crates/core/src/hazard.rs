//! The hazard model of equations (2) and (3): per-edge scores HAZ, PA, BC and IC.
//!
//! Distances are in metres, scores are dimensionless, the penalty an edge carries is
//! `score x L_sp` metres (the study's form) or `score x length x factor` metres
//! (the length-proportional variant).

use crate::geometry::{LocalFrame, point_polyline_distance};
use crate::graph::Edge;
use crate::zones::{ZoneKind, ZoneShape, Zones};
use serde::{Deserialize, Serialize};

/// How an edge's score turns into extra cost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Penalty {
    /// Equation (2): `length + score x L_sp`, charged once per edge whatever its length.
    PerEdge,
    /// `length + score x length x factor`: a long hazardous edge costs more than a short one.
    PerMetre {
        /// Metres of penalty per metre of edge per unit of score.
        factor: f64,
    },
}

/// Hyperparameters of the cost function (Table 1 and the options around it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HazardParams {
    /// HAZ for edges within one, two and three bands of a shared-space zone.
    pub haz: [f64; 3],
    /// Width of one HAZ band in metres (the study: 100 m).
    pub band_m: f64,
    /// PA for edges within `pa_radius_m` of a specific intersection.
    pub pa: f64,
    /// Radius of the PA zone in metres (the study: 100 m).
    pub pa_radius_m: f64,
    /// Upper end of the min-max scaled betweenness range (lower end 0).
    pub bc_max: f64,
    /// Upper end of the normalised usage density range (0: IC off).
    pub ic_max: f64,
    /// Extra metres per metre on edges without a PMD lane (0: off, the study's equation).
    pub no_lane_penalty: f64,
    /// Penalty form.
    pub penalty: Penalty,
    /// Longest social route allowed, as a multiple of L_sp (0: no cap, the study's
    /// equation). When the social route is longer, the penalties are scaled down until it
    /// fits (see [`crate::route::DetourCap`]).
    #[serde(default)]
    pub max_detour: f64,
}

/// The named Table 1 columns.
pub const PRESETS: &[&str] = &["table1-col1", "table1-col2", "table1-col3"];

impl Default for HazardParams {
    /// Table 1, column 2: the study's optimum.
    fn default() -> Self {
        Self::table1(2).expect("column 2 exists")
    }
}

/// A parameter is out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} = {value}: {why}")]
pub struct InvalidParam {
    /// Parameter name.
    pub name: &'static str,
    /// The value given.
    pub value: f64,
    /// The allowed range.
    pub why: &'static str,
}

impl HazardParams {
    /// Column 1, 2 or 3 of Table 1.
    pub fn table1(column: usize) -> Option<Self> {
        let (haz, pa, bc) = match column {
            1 => ([0.5, 0.4, 0.3], 0.2, 0.15),
            2 => ([0.2, 0.16, 0.12], 0.08, 0.06),
            3 => ([0.3, 0.24, 0.18], 0.12, 0.09),
            _ => return None,
        };
        Some(Self {
            haz,
            band_m: 100.0,
            pa,
            pa_radius_m: 100.0,
            bc_max: bc,
            ic_max: 0.0,
            no_lane_penalty: 0.0,
            penalty: Penalty::PerEdge,
            max_detour: 0.0,
        })
    }

    /// A preset by name (`table1-col1`, `table1-col2`, `table1-col3`).
    pub fn preset(name: &str) -> Option<Self> {
        let col = PRESETS.iter().position(|p| *p == name)?;
        Self::table1(col + 1)
    }

    /// Checks every value is finite and within a sane range.
    pub fn validate(&self) -> Result<(), InvalidParam> {
        let check = |name, value: f64, lo: f64, hi: f64, why| {
            if value.is_finite() && (lo..=hi).contains(&value) {
                Ok(())
            } else {
                Err(InvalidParam { name, value, why })
            }
        };
        for h in self.haz {
            check("haz", h, 0.0, 10.0, "each HAZ score must be in [0, 10]")?;
        }
        check("band_m", self.band_m, 1.0, 2000.0, "must be in [1, 2000] m")?;
        check("pa", self.pa, 0.0, 10.0, "must be in [0, 10]")?;
        check(
            "pa_radius_m",
            self.pa_radius_m,
            1.0,
            2000.0,
            "must be in [1, 2000] m",
        )?;
        check("bc_max", self.bc_max, 0.0, 10.0, "must be in [0, 10]")?;
        check("ic_max", self.ic_max, 0.0, 10.0, "must be in [0, 10]")?;
        check(
            "no_lane_penalty",
            self.no_lane_penalty,
            0.0,
            100.0,
            "must be in [0, 100]",
        )?;
        if self.max_detour != 0.0 {
            check(
                "max_detour",
                self.max_detour,
                1.0,
                100.0,
                "must be 0 (no cap) or in [1, 100] times the shortest length",
            )?;
        }
        if let Penalty::PerMetre { factor } = self.penalty {
            check("factor", factor, 0.0, 1000.0, "must be in [0, 1000]")?;
        }
        Ok(())
    }

    /// HAZ of an edge at distance `d` metres from the nearest shared-space zone.
    pub fn haz_at(&self, d: f64) -> f64 {
        match (d / self.band_m).floor() {
            x if x < 1.0 => self.haz[0],
            x if x < 2.0 => self.haz[1],
            x if x < 3.0 => self.haz[2],
            _ => 0.0,
        }
    }

    /// The hazard band (0, 1, 2) an edge at distance `d` falls in, if any.
    pub fn band_of(&self, d: f64) -> Option<usize> {
        let b = (d / self.band_m).floor();
        (b < 3.0).then_some(b as usize)
    }

    /// PA of an edge at distance `d` metres from the nearest specific intersection.
    pub fn pa_at(&self, d: f64) -> f64 {
        if d < self.pa_radius_m { self.pa } else { 0.0 }
    }

    /// Extra cost in metres of an edge of `length_m` with `score`, for a trip whose
    /// shortest path is `lsp_m` long.
    pub fn penalty_m(&self, score: f64, length_m: f64, lsp_m: f64, has_lane: bool) -> f64 {
        let lane = if has_lane {
            0.0
        } else {
            self.no_lane_penalty * length_m
        };
        lane + match self.penalty {
            Penalty::PerEdge => score * lsp_m,
            Penalty::PerMetre { factor } => score * length_m * factor,
        }
    }
}

/// Distances in metres from one edge to the nearest zone of each kind.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ZoneDistances {
    /// To the nearest shared-space zone (0 inside a polygon zone).
    pub shared_space_m: f64,
    /// To the nearest specific intersection.
    pub intersection_m: f64,
}

/// Zones projected into a local frame, ready for many distance queries.
#[derive(Debug)]
pub struct ProjectedZones {
    shared_points: Vec<[f64; 2]>,
    shared_polygons: Vec<geo::Polygon<f64>>,
    intersections: Vec<[f64; 2]>,
}

impl ProjectedZones {
    /// Projects `zones` into `frame`.
    pub fn new(zones: &Zones, frame: &LocalFrame) -> Self {
        let mut out = ProjectedZones {
            shared_points: Vec::new(),
            shared_polygons: Vec::new(),
            intersections: Vec::new(),
        };
        for z in &zones.zones {
            match (&z.shape, z.kind) {
                (ZoneShape::Point(p), ZoneKind::SharedSpace) => {
                    out.shared_points.push(frame.project(*p))
                }
                (ZoneShape::Point(p), ZoneKind::Intersection) => {
                    out.intersections.push(frame.project(*p))
                }
                (ZoneShape::Polygon(rings), ZoneKind::SharedSpace) => {
                    let ring = |r: &Vec<crate::LonLat>| {
                        geo::LineString::from(
                            r.iter()
                                .map(|p| {
                                    let [x, y] = frame.project(*p);
                                    geo::coord! { x: x, y: y }
                                })
                                .collect::<Vec<_>>(),
                        )
                    };
                    out.shared_polygons.push(geo::Polygon::new(
                        ring(&rings[0]),
                        rings[1..].iter().map(ring).collect(),
                    ));
                }
                _ => {}
            }
        }
        out
    }

    /// Distances from an edge to the nearest zones.
    pub fn distances(&self, edge: &Edge, frame: &LocalFrame) -> ZoneDistances {
        let line: Vec<[f64; 2]> = edge.geometry.iter().map(|p| frame.project(*p)).collect();
        let nearest = |pts: &[[f64; 2]]| {
            pts.iter()
                .map(|p| point_polyline_distance(*p, &line))
                .fold(f64::INFINITY, f64::min)
        };
        let mut shared = nearest(&self.shared_points);
        if !self.shared_polygons.is_empty() {
            use geo::{Distance, Euclidean};
            let ls = geo::LineString::from(
                line.iter()
                    .map(|&[x, y]| geo::coord! { x: x, y: y })
                    .collect::<Vec<_>>(),
            );
            for poly in &self.shared_polygons {
                shared = shared.min(Euclidean.distance(&ls, poly));
            }
        }
        ZoneDistances {
            shared_space_m: shared,
            intersection_m: nearest(&self.intersections),
        }
    }

    /// The intersection points within `radius_m` of an edge, by index.
    pub fn intersections_near(&self, edge: &Edge, frame: &LocalFrame, radius_m: f64) -> Vec<usize> {
        let line: Vec<[f64; 2]> = edge.geometry.iter().map(|p| frame.project(*p)).collect();
        (0..self.intersections.len())
            .filter(|&i| point_polyline_distance(self.intersections[i], &line) < radius_m)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_follow_table1_column2() {
        let p = HazardParams::default();
        assert_eq!(p.haz_at(0.0), 0.20);
        assert_eq!(p.haz_at(99.9), 0.20);
        assert_eq!(p.haz_at(100.0), 0.16);
        assert_eq!(p.haz_at(250.0), 0.12);
        assert_eq!(p.haz_at(300.0), 0.0);
        assert_eq!(p.pa_at(99.0), 0.08);
        assert_eq!(p.pa_at(100.0), 0.0);
        assert_eq!(HazardParams::preset("table1-col1").unwrap().bc_max, 0.15);
        assert!(HazardParams::preset("col4").is_none());
    }

    #[test]
    fn validation_rejects_nan_and_negative() {
        let mut p = HazardParams::default();
        p.haz[1] = f64::NAN;
        assert!(p.validate().is_err());
        let p = HazardParams {
            pa: -0.1,
            ..HazardParams::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "pa");
    }
}
