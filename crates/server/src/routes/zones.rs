//! `GET /zones`: the loaded city's zones with the ids and names the other endpoints take
//! (`/simulate/place`'s `place.zone`).

use crate::error::{AppError, ErrorBody, Result};
use crate::routes::hazard_layer::{ZoneGeometry, zone_kinds};
use crate::routes::params::Params;
use crate::routes::route::{FeatureCollectionType, FeatureType};
use crate::state::AppState;
use axum::Json;
use axum::extract::{RawQuery, State};
use serde::{Deserialize, Serialize};
use shyway_core::ZoneKind;
use shyway_core::zones::names::fold;
use utoipa::{IntoParams, ToSchema};

/// `GET /zones` filters.
#[derive(Debug, Clone, Default, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ZonesQuery {
    /// Only zones of this kind: `shared_space`, `intersection` or `charging_station`.
    #[serde(default)]
    #[param(schema_with = zone_kinds)]
    pub kind: Option<String>,
    /// Only zones whose name contains this, case and accents ignored.
    #[serde(default)]
    pub q: Option<String>,
}

/// What a zone is.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ZoneEntry {
    /// Its id: the index `/simulate/place` takes as `place.zone`.
    pub id: usize,
    /// Its name, unique in the city (a repeated name gets " (2)", " (3)", west to east).
    pub name: Option<String>,
    /// Its kind.
    #[schema(schema_with = zone_kinds)]
    pub kind: ZoneKind,
    /// Its area, square metres (0 for a point).
    pub area_m2: f64,
}

/// A zone as a GeoJSON Feature.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ZoneListFeature {
    /// `Feature`.
    #[serde(rename = "type")]
    pub kind: FeatureType,
    /// Its point or polygon.
    pub geometry: ZoneGeometry,
    /// Id, name, kind, area.
    pub properties: ZoneEntry,
}

/// `GET /zones`: every zone of the city (or those the filters keep), in id order.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ZoneList {
    /// `FeatureCollection`.
    #[serde(rename = "type")]
    pub kind: FeatureCollectionType,
    /// The zones.
    pub features: Vec<ZoneListFeature>,
}

/// Lists the zones in use with their ids, unique names, kinds and areas.
#[utoipa::path(get, path = "/zones", tag = "routing",
    summary = "The city's zones: ids, unique names, kinds, areas and geometry",
    params(ZonesQuery),
    responses(
        (status = 200, description = "The zones", body = ZoneList),
        (status = 400, description = "Malformed or unknown parameter", body = ErrorBody),
    ))]
pub async fn get_zones(
    State(state): State<AppState>,
    RawQuery(q): RawQuery,
) -> Result<Json<ZoneList>> {
    let mut p = Params::from_query(q.as_deref())?;
    let query: ZonesQuery = p.typed()?;
    p.finish()?;
    let kind = match query.kind.as_deref() {
        None => None,
        Some(s) => Some(ZoneKind::parse(s).ok_or_else(|| {
            AppError::InvalidValue(format!(
                "kind must be shared_space, intersection or charging_station, got {s:?}"
            ))
        })?),
    };
    let needle = query.q.as_deref().map(fold);
    if needle.as_deref() == Some("") {
        return Err(AppError::InvalidValue(
            "q must hold a letter or a digit".into(),
        ));
    }
    let features = state
        .city()
        .zones
        .zones
        .iter()
        .enumerate()
        .filter(|(_, z)| kind.is_none_or(|k| k == z.kind))
        .filter(|(_, z)| match (&needle, &z.name) {
            (None, _) => true,
            (Some(n), Some(name)) => fold(name).contains(n.as_str()),
            (Some(_), None) => false,
        })
        .map(|(id, z)| ZoneListFeature {
            kind: FeatureType::Feature,
            geometry: ZoneGeometry::of(&z.shape),
            properties: ZoneEntry {
                id,
                name: z.name.clone(),
                kind: z.kind,
                area_m2: z.area_m2().round(),
            },
        })
        .collect();
    Ok(Json(ZoneList {
        kind: FeatureCollectionType::FeatureCollection,
        features,
    }))
}
