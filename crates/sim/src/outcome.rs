//! The result of a run and its GeoJSON form.

use serde_json::{Value, json};

use crate::geom::V2;
use crate::metrics::Metrics;
use crate::scenario::{Model, Section};

/// One agent's trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentTrack {
    /// Kind name.
    pub kind: String,
    /// Whether the kind is a PMD.
    pub is_pmd: bool,
    /// Group id from the request.
    pub group: Option<u32>,
    /// Positions at `t = k * dt`, `k = 0, 1, ...` (the start included), local metres. An agent that
    /// left the scene on arrival stops at its arrival sample.
    pub samples: Vec<V2>,
    /// Arrival time, s.
    pub arrival_s: Option<f64>,
}

/// Result of [`crate::run`].
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Model that ran.
    pub model: Model,
    /// Time step, s.
    pub dt: f64,
    /// Agents in request order.
    pub agents: Vec<AgentTrack>,
    /// Obstacles `[x1, y1, x2, y2]`, local metres.
    pub obstacles: Vec<[f64; 4]>,
    /// `[lat, lon]` of the local origin.
    pub anchor: Option<[f64; 2]>,
    /// Whether features carry `local_xy`.
    pub include_local: bool,
    /// The marked section.
    pub section: Option<Section>,
    /// Whether agent-agent forces used all pairs.
    pub exact_neighbours: bool,
    /// Grid cut-off, m (unused when exact).
    pub cutoff_m: f64,
    /// Metrics.
    pub metrics: Metrics,
    /// Whether trajectories were recorded.
    pub recorded: bool,
    /// Sliding friction constant of the `paper` model's body contact, kg/(m s) (0 when the
    /// scenario turned it off with `body_friction: false`).
    pub friction_kappa: f64,
    /// Time steps computed.
    pub steps: u64,
}

/// WGS84 semi-major axis, m.
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS84 first eccentricity squared.
pub const WGS84_E2: f64 = 6.694_379_990_141_33e-3;

/// Local metres -> `[lon, lat]` on the tangent plane at `anchor = [lat0, lon0]`:
///
/// ```text
/// M = a (1 - e^2) / (1 - e^2 sin^2 lat0)^(3/2)     (meridian radius of curvature)
/// N = a / sqrt(1 - e^2 sin^2 lat0)                 (prime vertical radius of curvature)
/// lat = lat0 + (y / M) * 180/pi
/// lon = lon0 + (x / (N cos lat0)) * 180/pi
/// ```
///
/// with WGS84 `a` and `e^2`; `x` points east, `y` north. Error below 1 cm within 1 km of the
/// anchor at mid latitudes (the neglected terms are of order (d/R)^2).
pub fn local_to_lonlat(anchor: [f64; 2], p: V2) -> [f64; 2] {
    let lat0 = anchor[0].to_radians();
    let s2 = lat0.sin().powi(2);
    let w = 1.0 - WGS84_E2 * s2;
    let m = WGS84_A * (1.0 - WGS84_E2) / w.powf(1.5);
    let n = WGS84_A / w.sqrt();
    [
        anchor[1] + (p[0] / (n * lat0.cos())).to_degrees(),
        anchor[0] + (p[1] / m).to_degrees(),
    ]
}

fn round(v: f64, digits: i32) -> f64 {
    let f = 10f64.powi(digits);
    (v * f).round() / f
}

impl Outcome {
    /// Density (1/m^2) and mean speed (m/s) in the box `x` in `[x.0, x.1)` of a corridor
    /// `width` m wide over `t` in `[t.0, t.1)` s (docs/simulation-validation.md): the
    /// agent-samples inside the box per sample and box area, and the mean over them of the
    /// displacement to the next sample / dt. `None` when nobody was inside.
    pub fn box_density_speed(
        &self,
        x: (f64, f64),
        width: f64,
        t: (f64, f64),
    ) -> Option<(f64, f64)> {
        let dt = self.dt;
        let (k0, k1) = ((t.0 / dt).round() as usize, (t.1 / dt).round() as usize);
        let (mut count, mut vsum) = (0usize, 0.0);
        for k in k0..k1 {
            for a in &self.agents {
                let (Some(p), Some(q)) = (a.samples.get(k), a.samples.get(k + 1)) else {
                    continue;
                };
                if (x.0..x.1).contains(&p[0]) {
                    count += 1;
                    vsum += ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt() / dt;
                }
            }
        }
        (count > 0).then(|| {
            let density = count as f64 / (k1 - k0) as f64 / ((x.1 - x.0) * width);
            (density, vsum / count as f64)
        })
    }

    /// The body-contact model that ran (`meta.contact`).
    pub fn contact_json(&self) -> Value {
        use crate::forces::paper;
        match self.model {
            Model::Paper => {
                let nsub = (self.dt / paper::CONTACT_SUBSTEP_S - 1e-9).ceil().max(1.0);
                json!({
                    "model": "helbing_farkas_vicsek_2000",
                    "body_k_kg_per_s2": paper::BODY_K,
                    "friction_kappa_kg_per_m_s": self.friction_kappa,
                    "mass_kg": paper::MASS_KG,
                    "substep_s": self.dt / nsub,
                    "project_above_m": paper::PROJECT_ABOVE_M,
                    "note": "compression k g n and sliding friction kappa g dv_t on overlapping bodies and walls, sub-stepped; overlaps deeper than project_above_m are projected apart (position-based dynamics)",
                })
            }
            Model::Pysocialforce => json!({
                "model": "none",
                "note": "pysocialforce 1.1.2 has no body force: bodies may overlap (see metrics.overlap)",
            }),
        }
    }

    fn coord(&self, p: V2) -> Value {
        match self.anchor {
            Some(a) => {
                let ll = local_to_lonlat(a, p);
                json!([round(ll[0], 9), round(ll[1], 9)])
            }
            None => json!([round(p[0], 6), round(p[1], 6)]),
        }
    }

    /// GeoJSON FeatureCollection: one LineString per agent (properties `agent`, `kind`, `group`,
    /// `times`, `arrival_s`, and `local_xy` with `include_local`), one per obstacle
    /// (`obstacle` index), the section if any, and a foreign member `meta` with the metrics.
    /// Coordinates are `[lon, lat]` with an anchor, else local metres (`meta.crs` says which).
    pub fn to_geojson(&self) -> Value {
        let mut features = Vec::with_capacity(self.agents.len() + self.obstacles.len() + 1);
        for (i, a) in self.agents.iter().enumerate() {
            let mut samples = a.samples.clone();
            if samples.len() == 1 {
                samples.push(samples[0]); // a LineString needs two positions
            }
            let coords: Vec<Value> = samples.iter().map(|p| self.coord(*p)).collect();
            let times: Vec<Value> = (0..a.samples.len().max(1))
                .map(|k| json!(round(k as f64 * self.dt, 6)))
                .collect();
            let mut props = json!({
                "feature": "trajectory",
                "agent": i,
                "kind": a.kind,
                "is_pmd": a.is_pmd,
                "group": a.group,
                "times": times,
                "arrival_s": a.arrival_s,
            });
            if self.include_local {
                props["local_xy"] = Value::Array(
                    a.samples
                        .iter()
                        .map(|p| json!([round(p[0], 6), round(p[1], 6)]))
                        .collect(),
                );
            }
            features.push(json!({
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": coords},
                "properties": props,
            }));
        }
        for (k, o) in self.obstacles.iter().enumerate() {
            features.push(json!({
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": [
                    self.coord([o[0], o[1]]), self.coord([o[2], o[3]])]},
                "properties": {"feature": "obstacle", "obstacle": k, "local": o},
            }));
        }
        if let Some(s) = &self.section {
            let l = s.line;
            features.push(json!({
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": [
                    self.coord([l[0], l[1]]), self.coord([l[2], l[3]])]},
                "properties": {"feature": "section", "local": l, "depth_m": s.depth_m},
            }));
        }
        let crs = match self.anchor {
            Some(a) => json!({
                "coordinates": "lon_lat_wgs84",
                "anchor_lat_lon": a,
                "projection": "local tangent plane at the anchor: lat = lat0 + y/M, lon = lon0 + x/(N cos lat0) (WGS84 radii of curvature M, N), x east, y north",
            }),
            None => json!({
                "coordinates": "local_metres",
                "note": "no anchor given: coordinates are local metres [x, y], not longitude/latitude",
            }),
        };
        json!({
            "type": "FeatureCollection",
            "features": features,
            "meta": {
                "model": self.model,
                "dt_s": self.dt,
                "crs": crs,
                "neighbours": if self.exact_neighbours {
                    json!({"mode": "exact"})
                } else {
                    json!({"mode": "grid", "cutoff_m": self.cutoff_m})
                },
                "contact": self.contact_json(),
                "metrics": self.metrics,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_scale() {
        // 1 km north at 45 deg: 1000 / M = 0.0089983 deg; 1 km east: 1000 / (N cos 45) in degrees
        let ll = local_to_lonlat([45.0, 10.0], [0.0, 1000.0]);
        assert!((ll[1] - 45.0 - 0.008_998_3).abs() < 2e-6, "{ll:?}");
        assert_eq!(ll[0], 10.0);
        let ll = local_to_lonlat([45.0, 10.0], [1000.0, 0.0]);
        assert!((ll[0] - 10.0 - 0.012_683).abs() < 2e-6, "{ll:?}");
    }
}
