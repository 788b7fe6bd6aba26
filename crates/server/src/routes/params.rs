//! Parsing request parameters into domain types, with errors a client can act on.
//!
//! GET query strings and POST JSON bodies share one shape: query values are strings,
//! JSON values may also be numbers and arrays. [`Params`] holds either as a JSON object;
//! [`Params::typed`] takes the keys of a typed request (an `IntoParams` type, the same one the
//! OpenAPI document describes) and deserializes them, and [`Params::finish`] rejects the rest.

use crate::error::{AppError, Result};
use serde::Deserialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};
use shyway_core::{HazardParams, LonLat, Penalty};
use utoipa::openapi::schema::{ObjectBuilder, Schema, SchemaType, Type};
use utoipa::openapi::{Array, RefOr};
use utoipa::{IntoParams, ToSchema};

/// Parameters as a JSON object, from either a query string or a body.
#[derive(Debug)]
pub struct Params {
    map: Map<String, Value>,
}

impl Params {
    /// From a raw query string. Repeated keys are an error.
    pub fn from_query(raw: Option<&str>) -> Result<Self> {
        let pairs: Vec<(String, String)> = serde_urlencoded::from_str(raw.unwrap_or(""))
            .map_err(|e| AppError::InvalidQuery(format!("malformed query string: {e}")))?;
        Self::from_pairs(pairs)
    }

    /// From decoded key-value pairs (a query string's, or `KEY=VALUE` flags). Repeated keys are
    /// an error.
    pub fn from_pairs(pairs: impl IntoIterator<Item = (String, String)>) -> Result<Self> {
        let mut map = Map::new();
        for (k, v) in pairs {
            if map.insert(k.clone(), Value::String(v)).is_some() {
                return Err(AppError::InvalidQuery(format!(
                    "parameter {k:?} given twice"
                )));
            }
        }
        Ok(Self { map })
    }

    /// From a decoded JSON body, which must be an object.
    pub fn from_json(value: Value) -> Result<Self> {
        match value {
            Value::Object(map) => Ok(Self { map }),
            _ => Err(AppError::InvalidQuery(
                "the body must be a JSON object".into(),
            )),
        }
    }

    /// Takes the parameters `T` declares (its [`IntoParams`] names) and deserializes them.
    /// Serde's type errors are `InvalidQuery`, an unknown enum value is `InvalidValue`.
    pub fn typed<T: DeserializeOwned + IntoParams>(&mut self) -> Result<T> {
        let names: Vec<String> = T::into_params(|| None)
            .into_iter()
            .map(|p| p.name)
            .collect();
        self.typed_keys(names.iter().map(String::as_str))
    }

    /// Takes `keys` and deserializes them into a `T` (nulls count as absent).
    pub fn typed_keys<'a, T: DeserializeOwned>(
        &mut self,
        keys: impl IntoIterator<Item = &'a str>,
    ) -> Result<T> {
        let mut sub = Map::new();
        for k in keys {
            if let Some(v) = self.map.remove(k)
                && !v.is_null()
            {
                sub.insert(k.to_string(), v);
            }
        }
        serde_path_to_error::deserialize(Value::Object(sub)).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner().to_string();
            let msg = if path == "." {
                inner.clone()
            } else {
                format!("{path}: {inner}")
            };
            if inner.starts_with("unknown variant") || inner.starts_with("invalid value") {
                AppError::InvalidValue(msg)
            } else {
                AppError::InvalidQuery(msg)
            }
        })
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
        let q: HazardQuery = self.typed()?;
        q.params()
    }
}

/// Hazard hyperparameters (the study's Table 1), shared by the routing endpoints: a preset,
/// then individual overrides.
#[derive(Debug, Clone, Default, Deserialize, IntoParams, ToSchema)]
#[into_params(parameter_in = Query)]
pub struct HazardQuery {
    /// A named costing: `exposure` (the default: every metre of exposure charged), `study`
    /// (equation 2 with Table 1, column 2) or a Table 1 column.
    #[serde(default)]
    #[param(schema_with = preset_schema)]
    #[schema(schema_with = preset_schema)]
    pub preset: Option<String>,
    /// Three HAZ scores (each 0-10) for the first, second and third band.
    #[serde(default, deserialize_with = "de::numbers3")]
    #[param(schema_with = haz_schema)]
    #[schema(schema_with = haz_body_schema)]
    pub haz: Option<[f64; 3]>,
    /// Pedestrian-area penalty, 0-10.
    #[serde(default, deserialize_with = "de::number")]
    #[param(minimum = 0.0, maximum = 10.0)]
    #[schema(minimum = 0.0, maximum = 10.0)]
    pub pa: Option<f64>,
    /// Largest betweenness penalty, 0-10.
    #[serde(default, deserialize_with = "de::number")]
    #[param(minimum = 0.0, maximum = 10.0)]
    #[schema(minimum = 0.0, maximum = 10.0)]
    pub bc_max: Option<f64>,
    /// Largest intersection-count penalty (with `usage`), 0-10.
    #[serde(default, deserialize_with = "de::number")]
    #[param(minimum = 0.0, maximum = 10.0)]
    #[schema(minimum = 0.0, maximum = 10.0)]
    pub ic_max: Option<f64>,
    /// Band width in metres, 1-2000.
    #[serde(default, deserialize_with = "de::number")]
    #[param(minimum = 1.0, maximum = 2000.0)]
    #[schema(minimum = 1.0, maximum = 2000.0)]
    pub band_m: Option<f64>,
    /// Pedestrian-area radius in metres, 1-2000.
    #[serde(default, deserialize_with = "de::number")]
    #[param(minimum = 1.0, maximum = 2000.0)]
    #[schema(minimum = 1.0, maximum = 2000.0)]
    pub pa_radius_m: Option<f64>,
    /// Extra metres per metre on roads without a cycle lane, 0-100.
    #[serde(default, deserialize_with = "de::number")]
    #[param(minimum = 0.0, maximum = 100.0)]
    #[schema(minimum = 0.0, maximum = 100.0)]
    pub no_lane_penalty: Option<f64>,
    /// `per_metre` (the default costing) or `per_edge` (the study's equation 2).
    #[serde(default)]
    #[param(schema_with = penalty_schema)]
    #[schema(schema_with = penalty_schema)]
    pub penalty: Option<String>,
    /// Factor of the `per_metre` penalty, 0-1000 (the preset's: 1.8 with `exposure`; 10 when
    /// `penalty=per_metre` turns a per-edge preset; ignored with `per_edge`).
    #[serde(default, deserialize_with = "de::number")]
    #[param(minimum = 0.0, maximum = 1000.0)]
    #[schema(minimum = 0.0, maximum = 1000.0)]
    pub factor: Option<f64>,
    /// Score inside a shared space, 0-10 (0: the first band's).
    #[serde(default, deserialize_with = "de::number")]
    #[param(minimum = 0.0, maximum = 10.0)]
    #[schema(minimum = 0.0, maximum = 10.0)]
    pub inside: Option<f64>,
    /// Four scores (each 0-10) for trunk, primary, secondary and tertiary roads.
    #[serde(default, deserialize_with = "de::scores4")]
    #[param(schema_with = main_road_schema)]
    #[schema(schema_with = main_road_body_schema)]
    pub main_road: Option<[f64; 4]>,
    /// Adaptive bands: the largest share of the box's street length the first band may
    /// cover, 0-1 (0: fixed bands of `band_m`).
    #[serde(default, deserialize_with = "de::number")]
    #[param(minimum = 0.0, maximum = 1.0)]
    #[schema(minimum = 0.0, maximum = 1.0)]
    pub band_share: Option<f64>,
}

impl HazardQuery {
    /// The hyperparameters: the preset, then the overrides, checked.
    pub fn params(&self) -> Result<HazardParams> {
        let mut p = match self.preset.clone() {
            None => HazardParams::default(),
            Some(name) => HazardParams::preset(&name).ok_or_else(|| {
                AppError::InvalidValue(format!(
                    "unknown preset {name:?}; expected one of {}",
                    shyway_core::hazard::PRESETS.join(", ")
                ))
            })?,
        };
        if let Some(h) = self.haz {
            p.haz = h;
        }
        let set = |slot: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *slot = v;
            }
        };
        set(&mut p.pa, finite("pa", self.pa)?);
        set(&mut p.bc_max, finite("bc_max", self.bc_max)?);
        set(&mut p.ic_max, finite("ic_max", self.ic_max)?);
        set(&mut p.band_m, finite("band_m", self.band_m)?);
        set(&mut p.pa_radius_m, finite("pa_radius_m", self.pa_radius_m)?);
        set(
            &mut p.no_lane_penalty,
            finite("no_lane_penalty", self.no_lane_penalty)?,
        );
        if let Some(m) = self.main_road {
            p.main_road = m;
        }
        set(&mut p.inside, finite("inside", self.inside)?);
        set(&mut p.band_share, finite("band_share", self.band_share)?);
        let factor = finite("factor", self.factor)?;
        if let Some(f) = factor
            && !(0.0..=1000.0).contains(&f)
        {
            return Err(AppError::InvalidValue(format!(
                "factor = {f}: must be in [0, 1000]"
            )));
        }
        match self.penalty.as_deref() {
            // `factor` belongs to `per_metre`; with `per_edge` there is nothing to scale.
            Some("per_edge") => p.penalty = Penalty::PerEdge,
            None | Some("per_metre") => {
                let preset = match p.penalty {
                    Penalty::PerMetre { factor } => Some(factor),
                    Penalty::PerEdge => None,
                };
                if self.penalty.is_some() || preset.is_some() {
                    p.penalty = Penalty::PerMetre {
                        factor: factor.or(preset).unwrap_or(10.0),
                    }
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

/// `Some(x)` when finite, else the `InvalidValue` naming the parameter.
pub fn finite(key: &str, v: Option<f64>) -> Result<Option<f64>> {
    match v {
        Some(x) if !x.is_finite() => Err(AppError::InvalidValue(format!(
            "{key} must be a finite number, got {x}"
        ))),
        v => Ok(v),
    }
}

/// Checks a `[lat, lon]` pair: finite, latitude within ±90, longitude within ±180.
pub fn lat_lon(key: &str, [lat, lon]: [f64; 2]) -> Result<LonLat> {
    if !lat.is_finite() || !lon.is_finite() {
        return Err(AppError::InvalidValue(format!(
            "{key}: {lat},{lon} is not a finite LAT,LON"
        )));
    }
    if !(-90.0..=90.0).contains(&lat) || !(-180.0..=180.0).contains(&lon) {
        return Err(AppError::InvalidValue(format!(
            "{key} = {lat},{lon} is not a valid LAT,LON (latitude within ±90, longitude within ±180)"
        )));
    }
    Ok(LonLat::new(lon, lat))
}

/// `LAT,LON` in decimal degrees as the parsers accept it: latitude -90 to 90, longitude
/// -180 to 180.
pub const POINT_PATTERN: &str = r"^-?0*(90(\.0+)?|[1-8]?[0-9](\.[0-9]+)?),-?0*(180(\.0+)?|(1[0-7][0-9]|[1-9]?[0-9])(\.[0-9]+)?)$";
/// Three HAZ scores, each 0 to 10.
pub const HAZ_PATTERN: &str = r"^(-0+(\.0+)?|0*(10(\.0+)?|[0-9](\.[0-9]+)?)),(-0+(\.0+)?|0*(10(\.0+)?|[0-9](\.[0-9]+)?)),(-0+(\.0+)?|0*(10(\.0+)?|[0-9](\.[0-9]+)?))$";

/// A string with a pattern (the service's document adds examples in the loaded city).
pub fn text(pattern: &str) -> ObjectBuilder {
    ObjectBuilder::new()
        .schema_type(Type::String)
        .pattern(Some(pattern))
}

/// `haz` in a query.
pub fn haz_schema() -> ObjectBuilder {
    text(HAZ_PATTERN)
        .examples([Value::from("0.2,0.16,0.12")])
        .description(Some(
            "Three HAZ scores (each 0-10) for the 0-100, 100-200 and 200-300 m bands.",
        ))
}

/// A `LAT,LON` point in a query.
pub fn point_schema() -> ObjectBuilder {
    text(POINT_PATTERN).description(Some("A point, `LAT,LON` in decimal degrees."))
}

/// A string schema with these values.
pub fn string_enum(values: &[&str]) -> ObjectBuilder {
    ObjectBuilder::new()
        .schema_type(Type::String)
        .enum_values(Some(values.iter().copied()))
}

/// `preset`: the default costing, the study's and the Table 1 columns.
pub fn preset_schema() -> ObjectBuilder {
    string_enum(shyway_core::hazard::PRESETS)
        .examples([Value::from("exposure"), Value::from("study")])
        .description(Some(
            "A named costing: `exposure` (default: every metre of exposure charged), `study` \
             (equation 2, Table 1 column 2) or a Table 1 column; other parameters override it.",
        ))
}

/// `penalty`.
pub fn penalty_schema() -> ObjectBuilder {
    string_enum(&["per_edge", "per_metre"]).description(Some(
        "`per_metre` (the default costing, with `factor`) or `per_edge` (the study's equation 2).",
    ))
}

/// Four main-road scores, each 0 to 10.
pub const SCORES4_PATTERN: &str = r"^(-0+(\.0+)?|0*(10(\.0+)?|[0-9](\.[0-9]+)?))(,(-0+(\.0+)?|0*(10(\.0+)?|[0-9](\.[0-9]+)?))){3}$";

/// `main_road` in a query.
pub fn main_road_schema() -> ObjectBuilder {
    text(SCORES4_PATTERN)
        .examples([Value::from("0.6,0.45,0.3,0.15")])
        .description(Some(
            "Four scores (each 0-10) for trunk, primary, secondary and tertiary roads.",
        ))
}

/// `main_road` in a JSON body: four scores, or the query form.
pub fn main_road_body_schema() -> Schema {
    let list = Array::builder()
        .items(number_in(0.0, 10.0))
        .min_items(Some(4))
        .max_items(Some(4));
    one_of_text(list.into(), SCORES4_PATTERN)
}

fn number_in(lo: f64, hi: f64) -> ObjectBuilder {
    ObjectBuilder::new()
        .schema_type(Type::Number)
        .minimum(Some(lo))
        .maximum(Some(hi))
}

/// `haz` in a JSON body: three scores, or the query form.
pub fn haz_body_schema() -> Schema {
    let list = Array::builder()
        .items(number_in(0.0, 10.0))
        .min_items(Some(3))
        .max_items(Some(3));
    one_of_text(list.into(), HAZ_PATTERN)
}

/// A point in a JSON body: `[lat, lon]` or `"lat,lon"`.
pub fn point_body_schema() -> Schema {
    let pair = Array::builder()
        .prefix_items([number_in(-90.0, 90.0), number_in(-180.0, 180.0)])
        .items(RefOr::T(Schema::Object(
            ObjectBuilder::new()
                .schema_type(SchemaType::AnyValue)
                .build(),
        )))
        .min_items(Some(2))
        .max_items(Some(2));
    one_of_text(pair.into(), POINT_PATTERN)
}

fn one_of_text(list: Schema, pattern: &str) -> Schema {
    let text = ObjectBuilder::new()
        .schema_type(Type::String)
        .pattern(Some(pattern));
    Schema::OneOf(
        utoipa::openapi::OneOfBuilder::new()
            .item(list)
            .item(text)
            .build(),
    )
}

/// Lenient deserializers: a query string holds text, a JSON body numbers and arrays.
pub mod de {
    use serde::de::{Deserialize, Deserializer, Error};
    use serde_json::Value;

    /// A decimal number as written in a query (`-12.5`; `NaN` and `inf` are read so that
    /// the range checks can name them).
    pub fn decimal(s: &str) -> Option<f64> {
        let t = s.strip_prefix('-').unwrap_or(s);
        let (int, frac) = t.split_once('.').map_or((t, None), |(a, b)| (a, Some(b)));
        let digits = |x: &str| !x.is_empty() && x.bytes().all(|b| b.is_ascii_digit());
        if digits(int) && frac.is_none_or(digits) {
            s.parse().ok()
        } else {
            s.parse::<f64>().ok().filter(|x| !x.is_finite())
        }
    }

    /// A number, or a string holding one.
    pub fn number<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        match Value::deserialize(d)? {
            Value::Null => Ok(None),
            Value::Number(n) => Ok(n.as_f64()),
            Value::String(s) => s
                .trim()
                .parse()
                .map(Some)
                .map_err(|_| D::Error::custom(format!("expected a number, got {s:?}"))),
            other => Err(D::Error::custom(format!("expected a number, got {other}"))),
        }
    }

    fn numbers<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
        what: &str,
    ) -> Result<Option<[f64; N]>, D::Error> {
        let parts: Vec<Option<f64>> = match Value::deserialize(d)? {
            Value::Null => return Ok(None),
            Value::String(s) => {
                let parts: Vec<&str> = s.split(',').collect();
                if parts.len() == N
                    && let Some(p) = parts
                        .iter()
                        .find(|p| decimal(p).is_none() && p.trim().parse::<f64>().is_ok())
                {
                    // A number, but not written as a decimal (`1e3`, `+1`, ` 1`).
                    return Err(D::Error::invalid_value(
                        serde::de::Unexpected::Str(p),
                        &"a decimal number such as -12.5",
                    ));
                }
                parts.into_iter().map(decimal).collect()
            }
            Value::Array(a) => a.iter().map(Value::as_f64).collect(),
            _ => vec![None],
        };
        let parts: Option<Vec<f64>> = parts.into_iter().collect();
        parts
            .and_then(|v| <[f64; N]>::try_from(v).ok())
            .map(Some)
            .ok_or_else(|| D::Error::custom(format!("expected {what}")))
    }

    /// `LAT,LON` or `[lat, lon]`.
    pub fn point<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
        numbers(d, "LAT,LON")
    }

    /// Three numbers (HAZ scores).
    pub fn numbers3<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 3]>, D::Error> {
        numbers(
            d,
            "three HAZ scores, for 0-100, 100-200 and 200-300 m (haz takes three scores)",
        )
    }

    /// Four scores (main roads by class).
    pub fn scores4<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 4]>, D::Error> {
        numbers(
            d,
            "four scores, for trunk, primary, secondary and tertiary roads",
        )
    }

    /// Four numbers (a box).
    pub fn numbers4<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 4]>, D::Error> {
        numbers(d, "four numbers: MIN_LON,MIN_LAT,MAX_LON,MAX_LAT")
    }
}
