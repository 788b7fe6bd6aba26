//! Parsing request parameters into domain types, with errors a client can act on.
//!
//! GET query strings and POST JSON bodies share one shape: query values are strings,
//! JSON values may also be numbers and arrays.

use crate::error::{AppError, Result};
use serde_json::{Map, Value};
use shyway_core::{HazardParams, LonLat, Penalty};

/// Parameters as a JSON object, from either a query string or a body.
#[derive(Debug)]
pub struct Params {
    map: Map<String, Value>,
    used: Vec<&'static str>,
}

impl Params {
    /// From a raw query string. Repeated keys are an error.
    pub fn from_query(raw: Option<&str>) -> Result<Self> {
        let pairs: Vec<(String, String)> = serde_urlencoded::from_str(raw.unwrap_or(""))
            .map_err(|e| AppError::InvalidQuery(format!("malformed query string: {e}")))?;
        let mut map = Map::new();
        for (k, v) in pairs {
            if map.insert(k.clone(), Value::String(v)).is_some() {
                return Err(AppError::InvalidQuery(format!(
                    "parameter {k:?} given twice"
                )));
            }
        }
        Ok(Self {
            map,
            used: Vec::new(),
        })
    }

    /// From a decoded JSON body, which must be an object.
    pub fn from_json(value: Value) -> Result<Self> {
        match value {
            Value::Object(map) => Ok(Self {
                map,
                used: Vec::new(),
            }),
            _ => Err(AppError::InvalidQuery(
                "the body must be a JSON object".into(),
            )),
        }
    }

    /// Removes and returns a raw value.
    pub fn take(&mut self, key: &'static str) -> Option<Value> {
        self.used.push(key);
        self.map.remove(key)
    }

    /// A string parameter.
    pub fn string(&mut self, key: &'static str) -> Result<Option<String>> {
        match self.take(key) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(other) => Err(AppError::InvalidQuery(format!(
                "{key} must be a string, got {other}"
            ))),
        }
    }

    /// A finite number parameter.
    pub fn number(&mut self, key: &'static str) -> Result<Option<f64>> {
        let v = match self.take(key) {
            None | Some(Value::Null) => return Ok(None),
            Some(Value::Number(n)) => n.as_f64(),
            Some(Value::String(s)) => s.trim().parse::<f64>().ok(),
            Some(_) => None,
        };
        match v {
            Some(x) if x.is_finite() => Ok(Some(x)),
            Some(x) => Err(AppError::InvalidValue(format!(
                "{key} must be a finite number, got {x}"
            ))),
            None => Err(AppError::InvalidQuery(format!("{key} must be a number"))),
        }
    }

    /// A list of finite numbers, `a,b,c` or a JSON array.
    pub fn numbers(&mut self, key: &'static str) -> Result<Option<Vec<f64>>> {
        let parts: Vec<Option<f64>> = match self.take(key) {
            None | Some(Value::Null) => return Ok(None),
            Some(Value::String(s)) => s.split(',').map(|p| p.trim().parse::<f64>().ok()).collect(),
            Some(Value::Array(a)) => a.iter().map(|v| v.as_f64()).collect(),
            Some(_) => vec![None],
        };
        let mut out = Vec::with_capacity(parts.len());
        for p in parts {
            match p {
                Some(x) if x.is_finite() => out.push(x),
                Some(x) => {
                    return Err(AppError::InvalidValue(format!(
                        "{key}: {x} is not a finite number"
                    )));
                }
                None => {
                    return Err(AppError::InvalidQuery(format!(
                        "{key} must be a comma-separated list of numbers"
                    )));
                }
            }
        }
        Ok(Some(out))
    }

    /// A `LAT,LON` point (or `[lat, lon]` in JSON).
    pub fn point(&mut self, key: &'static str) -> Result<Option<LonLat>> {
        let Some(v) = self.numbers(key)? else {
            return Ok(None);
        };
        let [lat, lon] = v[..] else {
            return Err(AppError::InvalidQuery(format!("{key} must be LAT,LON")));
        };
        if !(-90.0..=90.0).contains(&lat) || !(-180.0..=180.0).contains(&lon) {
            return Err(AppError::InvalidValue(format!(
                "{key} = {lat},{lon} is not a valid LAT,LON (latitude within ±90, longitude within ±180)"
            )));
        }
        Ok(Some(LonLat::new(lon, lat)))
    }

    /// A required point.
    pub fn required_point(&mut self, key: &'static str) -> Result<LonLat> {
        self.point(key)?
            .ok_or_else(|| AppError::InvalidQuery(format!("missing {key}=LAT,LON")))
    }

    /// Fails on any parameter not read: a typo should not pass silently.
    pub fn finish(self) -> Result<()> {
        if let Some(k) = self.map.keys().next() {
            return Err(AppError::InvalidQuery(format!("unknown parameter {k:?}")));
        }
        Ok(())
    }

    /// The hazard hyperparameters: a preset, then individual overrides.
    pub fn hazard(&mut self) -> Result<HazardParams> {
        let mut p = match self.string("preset")? {
            None => HazardParams::default(),
            Some(name) => HazardParams::preset(&name).ok_or_else(|| {
                AppError::InvalidValue(format!(
                    "unknown preset {name:?}; expected one of {}",
                    shyway_core::hazard::PRESETS.join(", ")
                ))
            })?,
        };
        if let Some(h) = self.numbers("haz")? {
            p.haz = h.try_into().map_err(|_| {
                AppError::InvalidQuery(
                    "haz takes three scores, for 0-100, 100-200 and 200-300 m".into(),
                )
            })?;
        }
        let set = |slot: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *slot = v;
            }
        };
        set(&mut p.pa, self.number("pa")?);
        set(&mut p.bc_max, self.number("bc_max")?);
        set(&mut p.ic_max, self.number("ic_max")?);
        set(&mut p.band_m, self.number("band_m")?);
        set(&mut p.pa_radius_m, self.number("pa_radius_m")?);
        set(&mut p.no_lane_penalty, self.number("no_lane_penalty")?);
        let factor = self.number("factor")?;
        match self.string("penalty")?.as_deref() {
            None | Some("per_edge") => {
                if factor.is_some() {
                    return Err(AppError::InvalidQuery(
                        "factor applies only with penalty=per_metre".into(),
                    ));
                }
            }
            Some("per_metre") => {
                p.penalty = Penalty::PerMetre {
                    factor: factor.unwrap_or(10.0),
                }
            }
            Some(other) => {
                return Err(AppError::InvalidValue(format!(
                    "penalty must be per_edge (the study's equation 2) or per_metre, got {other:?}"
                )));
            }
        }
        p.validate()
            .map_err(|e| AppError::InvalidValue(e.to_string()))?;
        Ok(p)
    }
}
