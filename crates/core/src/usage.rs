//! Observed pedestrian / PMD usage density (the study's IC), from GeoJSON or CSV.
//!
//! Counts are given at points (attributed to edges within `radius_m`) or per OSM way id.
//! Before use they are normalised: divided by the largest count, times `ic_max`.

use crate::geometry::{LocalFrame, LonLat, point_polyline_distance};
use crate::graph::StreetGraph;
use crate::ids::{EdgeIx, OsmWayId};
use rustc_hash::FxHashMap;

/// Observed counts.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UsageDensity {
    /// Counts at points.
    pub points: Vec<(LonLat, f64)>,
    /// Counts per way.
    pub ways: FxHashMap<OsmWayId, f64>,
    /// Radius in metres within which a point count applies to an edge.
    pub radius_m: f64,
}

/// A malformed usage document.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("usage density, {where_}: {message}")]
pub struct UsageError {
    /// Feature index or CSV line.
    pub where_: String,
    /// What is wrong.
    pub message: String,
}

/// Largest number of observations accepted.
pub const MAX_USAGE_ROWS: usize = 200_000;

impl UsageDensity {
    /// Parses CSV with a header: `lat,lon,count` or `way_id,count`.
    ///
    /// ```
    /// let u = shyway_core::usage::UsageDensity::from_csv("lat,lon,count\n45.46,9.19,120\n").unwrap();
    /// assert_eq!(u.points.len(), 1);
    /// ```
    pub fn from_csv(text: &str) -> Result<Self, UsageError> {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header: Vec<String> = lines
            .next()
            .ok_or_else(|| err("line 1", "empty file"))?
            .split(',')
            .map(|s| s.trim().to_ascii_lowercase())
            .collect();
        let col = |name: &str| header.iter().position(|h| h == name);
        let mut out = UsageDensity {
            radius_m: 50.0,
            ..Default::default()
        };
        let count_col = col("count").ok_or_else(|| err("header", "needs a count column"))?;
        for (i, line) in lines.enumerate() {
            if i >= MAX_USAGE_ROWS {
                return Err(err("file", &format!("more than {MAX_USAGE_ROWS} rows")));
            }
            let at = format!("line {}", i + 2);
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let num = |c: usize| -> Result<f64, UsageError> {
                cells
                    .get(c)
                    .and_then(|s| s.parse::<f64>().ok())
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| err(&at, "not a finite number"))
            };
            let count = num(count_col)?;
            if count < 0.0 {
                return Err(err(&at, "counts cannot be negative"));
            }
            if let Some(w) = col("way_id") {
                let id = cells
                    .get(w)
                    .and_then(|s| s.parse::<i64>().ok())
                    .ok_or_else(|| err(&at, "bad way_id"))?;
                out.ways.insert(OsmWayId(id), count);
            } else if let (Some(la), Some(lo)) = (col("lat"), col("lon")) {
                let p = LonLat::new(num(lo)?, num(la)?);
                if !p.is_valid() {
                    return Err(err(&at, "not a valid lat/lon"));
                }
                out.points.push((p, count));
            } else {
                return Err(err("header", "needs lat,lon or way_id columns"));
            }
        }
        Ok(out)
    }

    /// Parses a GeoJSON FeatureCollection of Points with `properties.count`, or of
    /// features with `properties.way_id` and `properties.count`.
    pub fn from_geojson(value: &serde_json::Value) -> Result<Self, UsageError> {
        let features = value
            .get("features")
            .and_then(|f| f.as_array())
            .ok_or_else(|| err("document", "expected a FeatureCollection"))?;
        if features.len() > MAX_USAGE_ROWS {
            return Err(err(
                "document",
                &format!("more than {MAX_USAGE_ROWS} features"),
            ));
        }
        let mut out = UsageDensity {
            radius_m: 50.0,
            ..Default::default()
        };
        for (i, f) in features.iter().enumerate() {
            let at = format!("feature {i}");
            let props = f
                .get("properties")
                .ok_or_else(|| err(&at, "no properties"))?;
            let count = props
                .get("count")
                .and_then(|c| c.as_f64())
                .filter(|c| c.is_finite() && *c >= 0.0)
                .ok_or_else(|| err(&at, "needs a non-negative numeric count"))?;
            if let Some(w) = props.get("way_id").and_then(|w| w.as_i64()) {
                out.ways.insert(OsmWayId(w), count);
                continue;
            }
            let c = f
                .pointer("/geometry/coordinates")
                .and_then(|c| c.as_array())
                .filter(|_| f.pointer("/geometry/type").and_then(|t| t.as_str()) == Some("Point"))
                .ok_or_else(|| err(&at, "needs a Point geometry or a way_id"))?;
            let (Some(lon), Some(lat)) = (
                c.first().and_then(|v| v.as_f64()),
                c.get(1).and_then(|v| v.as_f64()),
            ) else {
                return Err(err(&at, "bad coordinates"));
            };
            let p = LonLat::new(lon, lat);
            if !p.is_valid() {
                return Err(err(&at, "not a valid lon/lat"));
            }
            out.points.push((p, count));
        }
        Ok(out)
    }

    fn max_count(&self) -> f64 {
        self.points
            .iter()
            .map(|p| p.1)
            .chain(self.ways.values().copied())
            .fold(0.0, f64::max)
    }

    /// IC per edge in `[0, ic_max]`: the largest count applying to the edge, normalised by
    /// the largest count of the whole document.
    pub fn edge_values(&self, graph: &StreetGraph, edges: &[EdgeIx], ic_max: f64) -> Vec<f64> {
        let max = self.max_count();
        if max <= 0.0 {
            return vec![0.0; edges.len()];
        }
        let frame: &LocalFrame = graph.frame();
        let pts: Vec<([f64; 2], f64)> = self
            .points
            .iter()
            .map(|(p, c)| (frame.project(*p), *c))
            .collect();
        edges
            .iter()
            .map(|&e| {
                let edge = graph.edge(e);
                let mut v = self.ways.get(&edge.way_id()).copied().unwrap_or(0.0);
                if !pts.is_empty() {
                    let line: Vec<[f64; 2]> =
                        edge.geometry.iter().map(|p| frame.project(*p)).collect();
                    for (p, c) in &pts {
                        if *c > v && point_polyline_distance(*p, &line) <= self.radius_m {
                            v = *c;
                        }
                    }
                }
                v / max * ic_max
            })
            .collect()
    }
}

fn err(where_: &str, message: &str) -> UsageError {
    UsageError {
        where_: where_.into(),
        message: message.into(),
    }
}
