//! Shared-space zones, specific intersections and charging stations, as a city lists them.
//!
//! Input is a GeoJSON FeatureCollection whose features carry `properties.kind`:
//! `shared_space` (a zone centre, or a Polygon zone: meso-unavailability),
//! `intersection` (micro-unavailability) or `charging_station`, and optionally `name`; other
//! properties are ignored. Without a zones file the zones can be derived from the map's own
//! tags ([`zones_from_map`], rules in [`from_map`]); [`Zones::to_geojson`] writes
//! them back in the format read here, so that an office can edit and reload them.

use crate::geometry::{BBox, LonLat};
use crate::osm::OsmData;
use serde::Serialize;

pub mod field;
pub mod from_map;
pub mod names;
pub mod profile;

/// What a zone means for the hazard model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ZoneKind {
    /// A shared space (pedestrian area, square, market): banded HAZ score.
    SharedSpace,
    /// A specific intersection without a dedicated lane: PA score.
    Intersection,
    /// A charging station, for battery-constrained routes.
    ChargingStation,
}

impl ZoneKind {
    /// From its name in a zones file or a query: `shared_space`, `intersection`,
    /// `charging_station`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "shared_space" => Some(Self::SharedSpace),
            "intersection" => Some(Self::Intersection),
            "charging_station" => Some(Self::ChargingStation),
            _ => None,
        }
    }
}

/// A zone's geometry in degrees.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type", content = "coordinates")]
pub enum ZoneShape {
    /// A centre point.
    Point(LonLat),
    /// A polygon: exterior ring then holes; distances are to the outline, 0 inside.
    Polygon(Vec<Vec<LonLat>>),
}

/// One zone.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Zone {
    /// Its kind.
    pub kind: ZoneKind,
    /// A label, when given.
    pub name: Option<String>,
    /// Its geometry.
    pub shape: ZoneShape,
}

impl Zone {
    /// A representative point: the point itself, or the exterior ring's vertex mean.
    pub fn anchor(&self) -> LonLat {
        match &self.shape {
            ZoneShape::Point(p) => *p,
            ZoneShape::Polygon(rings) => {
                let ring = &rings[0];
                let n = ring.len().max(1) as f64;
                LonLat::new(
                    ring.iter().map(|p| p.lon).sum::<f64>() / n,
                    ring.iter().map(|p| p.lat).sum::<f64>() / n,
                )
            }
        }
    }

    /// Area in square metres (0 for a point zone): the exterior ring's less the holes',
    /// in a frame at the zone's anchor.
    pub fn area_m2(&self) -> f64 {
        use geo::Area;
        match &self.shape {
            ZoneShape::Point(_) => 0.0,
            ZoneShape::Polygon(rings) => crate::geometry::LocalFrame::new(self.anchor())
                .project_polygon(rings)
                .unsigned_area(),
        }
    }
}

/// Where a set of zones came from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case", tag = "type", content = "detail")]
pub enum ZoneSource {
    /// A city's GeoJSON file (name given).
    File(String),
    /// Derived from the map's tags.
    Map,
    /// Sent with a request.
    Request,
}

/// A set of zones.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Zones {
    /// The zones.
    pub zones: Vec<Zone>,
    /// Their origin.
    pub source: ZoneSource,
    /// For zones derived from the map: which tags produced how many.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub report: Option<from_map::MapZonesReport>,
}

/// Largest number of features a zones document may hold.
pub const MAX_ZONE_FEATURES: usize = 10_000;
/// Largest number of vertices over all polygons of a zones document.
pub const MAX_ZONE_VERTICES: usize = 200_000;

/// Errors in a zones document.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ZonesError {
    /// Not JSON or not GeoJSON.
    #[error("not valid GeoJSON: {0}")]
    Syntax(String),
    /// Valid GeoJSON of the wrong type.
    #[error("expected a FeatureCollection, got a {0}")]
    NotACollection(&'static str),
    /// A feature is unusable.
    #[error("feature {index}: {message}")]
    Feature {
        /// Position in the collection.
        index: usize,
        /// What is wrong.
        message: String,
    },
    /// Over [`MAX_ZONE_FEATURES`] or [`MAX_ZONE_VERTICES`].
    #[error("too large: {0}")]
    TooLarge(String),
}

impl Zones {
    /// No zones at all.
    pub fn empty(source: ZoneSource) -> Self {
        Self {
            zones: Vec::new(),
            source,
            report: None,
        }
    }

    /// Parses a GeoJSON FeatureCollection.
    ///
    /// ```
    /// use shyway_core::zones::{Zones, ZoneSource, ZoneKind};
    /// let text = r#"{"type":"FeatureCollection","features":[{"type":"Feature",
    ///   "properties":{"kind":"shared_space","name":"Duomo"},
    ///   "geometry":{"type":"Point","coordinates":[9.19,45.4642]}}]}"#;
    /// let zones = Zones::from_geojson(text, ZoneSource::Request).unwrap();
    /// assert_eq!(zones.zones[0].kind, ZoneKind::SharedSpace);
    /// ```
    pub fn from_geojson(text: &str, source: ZoneSource) -> Result<Self, ZonesError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| ZonesError::Syntax(e.to_string()))?;
        Self::from_json(value, source)
    }

    /// Parses an already decoded JSON value (e.g. part of a request body).
    pub fn from_json(value: serde_json::Value, source: ZoneSource) -> Result<Self, ZonesError> {
        let gj = geojson::GeoJson::from_json_value(value)
            .map_err(|e| ZonesError::Syntax(e.to_string()))?;
        let fc = match gj {
            geojson::GeoJson::FeatureCollection(fc) => fc,
            geojson::GeoJson::Feature(_) => return Err(ZonesError::NotACollection("Feature")),
            geojson::GeoJson::Geometry(_) => return Err(ZonesError::NotACollection("Geometry")),
        };
        if fc.features.len() > MAX_ZONE_FEATURES {
            return Err(ZonesError::TooLarge(format!(
                "{} features, at most {MAX_ZONE_FEATURES}",
                fc.features.len()
            )));
        }
        let mut vertices = 0usize;
        let mut zones = Vec::with_capacity(fc.features.len());
        for (index, f) in fc.features.into_iter().enumerate() {
            let err = |message: String| ZonesError::Feature { index, message };
            let kind_str = f
                .property("kind")
                .and_then(|v| v.as_str())
                .map(String::from)
                .ok_or_else(|| err("missing string property \"kind\"".into()))?;
            let kind_str = kind_str.as_str();
            let kind = ZoneKind::parse(kind_str).ok_or_else(|| {
                err(format!(
                    "unknown kind {kind_str:?} (expected shared_space, intersection or charging_station)"
                ))
            })?;
            let name = f
                .property("name")
                .and_then(|v| v.as_str())
                .map(String::from);
            let geometry = f.geometry.ok_or_else(|| err("no geometry".into()))?;
            let pos = |c: &Vec<f64>| -> Result<LonLat, ZonesError> {
                let p = match c.as_slice() {
                    [lon, lat, ..] => LonLat::new(*lon, *lat),
                    _ => return Err(err("a position needs [lon, lat]".into())),
                };
                if p.is_valid() {
                    Ok(p)
                } else {
                    Err(err(format!(
                        "position [{}, {}] is not a valid lon/lat",
                        p.lon, p.lat
                    )))
                }
            };
            let shape = match &geometry.value {
                geojson::Value::Point(c) => ZoneShape::Point(pos(c)?),
                geojson::Value::Polygon(rings) if kind == ZoneKind::SharedSpace => {
                    let rings = rings
                        .iter()
                        .map(|r| r.iter().map(pos).collect::<Result<Vec<_>, _>>())
                        .collect::<Result<Vec<_>, _>>()?;
                    if rings.is_empty() || rings[0].len() < 4 {
                        return Err(err("a polygon needs a ring of at least 4 positions".into()));
                    }
                    vertices += rings.iter().map(Vec::len).sum::<usize>();
                    if vertices > MAX_ZONE_VERTICES {
                        return Err(ZonesError::TooLarge(format!(
                            "more than {MAX_ZONE_VERTICES} polygon vertices"
                        )));
                    }
                    ZoneShape::Polygon(rings)
                }
                other => {
                    return Err(err(format!(
                        "a {kind_str} must be a Point{}, not a {}",
                        if kind == ZoneKind::SharedSpace {
                            " or Polygon"
                        } else {
                            ""
                        },
                        other.type_name()
                    )));
                }
            };
            zones.push(Zone { kind, name, shape });
        }
        names::disambiguate(&mut zones);
        Ok(Self {
            zones,
            source,
            report: None,
        })
    }

    /// Writes the zones as a GeoJSON FeatureCollection that [`Zones::from_geojson`] reads
    /// back to the same zones: `properties.kind`, `name` when given, and for zones derived
    /// from the map the tag that produced each (`properties.tag`, ignored by the reader).
    pub fn to_geojson(&self) -> serde_json::Value {
        use serde_json::json;
        let pos = |p: &LonLat| json!([p.lon, p.lat]);
        let tags = self.report.as_ref().map(|r| &r.zone_tags);
        let features: Vec<serde_json::Value> = self
            .zones
            .iter()
            .enumerate()
            .map(|(i, z)| {
                let mut props = serde_json::Map::new();
                props.insert("kind".into(), json!(z.kind));
                if let Some(name) = &z.name {
                    props.insert("name".into(), json!(name));
                }
                if let Some(tag) = tags.and_then(|t| t.get(i)) {
                    props.insert("tag".into(), json!(tag));
                }
                let geometry = match &z.shape {
                    ZoneShape::Point(p) => json!({"type": "Point", "coordinates": pos(p)}),
                    ZoneShape::Polygon(rings) => json!({
                        "type": "Polygon",
                        "coordinates": rings
                            .iter()
                            .map(|r| r.iter().map(pos).collect::<Vec<_>>())
                            .collect::<Vec<_>>(),
                    }),
                };
                json!({"type": "Feature", "properties": props, "geometry": geometry})
            })
            .collect();
        json!({"type": "FeatureCollection", "features": features})
    }

    /// A hash of what the hazard scores read (kinds and geometry, not names or source),
    /// so that distances computed for one set can be reused for the same set.
    pub fn fingerprint(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        let point = |p: &LonLat, h: &mut std::collections::hash_map::DefaultHasher| {
            p.lon.to_bits().hash(h);
            p.lat.to_bits().hash(h);
        };
        self.zones.len().hash(&mut h);
        for z in &self.zones {
            z.kind.hash(&mut h);
            match &z.shape {
                ZoneShape::Point(p) => {
                    0u8.hash(&mut h);
                    point(p, &mut h);
                }
                ZoneShape::Polygon(rings) => {
                    1u8.hash(&mut h);
                    rings.len().hash(&mut h);
                    for ring in rings {
                        ring.len().hash(&mut h);
                        ring.iter().for_each(|p| point(p, &mut h));
                    }
                }
            }
        }
        h.finish()
    }

    /// Zones of one kind.
    pub fn of_kind(&self, kind: ZoneKind) -> impl Iterator<Item = &Zone> {
        self.zones.iter().filter(move |z| z.kind == kind)
    }

    /// Number of zones of one kind.
    pub fn count(&self, kind: ZoneKind) -> usize {
        self.of_kind(kind).count()
    }

    /// The extent of all zones.
    pub fn bbox(&self) -> BBox {
        let mut b = BBox::EMPTY;
        for z in &self.zones {
            match &z.shape {
                ZoneShape::Point(p) => b.extend(*p),
                ZoneShape::Polygon(r) => r[0].iter().for_each(|p| b.extend(*p)),
            }
        }
        b
    }
}

/// Zones derived from the map's tags: merged shared-space precincts, signalised junctions
/// and roundabouts on main roads without a cycle provision, and charging stations, with a
/// report of which tags produced how many ([`Zones::report`]). Rules: [`from_map`].
pub fn zones_from_map(data: &OsmData) -> Zones {
    from_map::derive(data)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_square_with_a_hole_has_the_area_between() {
        let frame = crate::geometry::LocalFrame::new(LonLat::new(-8.61, 41.15));
        let ring = |h: f64| {
            let pts = [[-h, -h], [h, -h], [h, h], [-h, h], [-h, -h]];
            pts.iter().map(|&p| frame.unproject(p)).collect::<Vec<_>>()
        };
        let z = Zone {
            kind: ZoneKind::SharedSpace,
            name: None,
            shape: ZoneShape::Polygon(vec![ring(50.0), ring(10.0)]),
        };
        assert!(
            (z.area_m2() - (10_000.0 - 400.0)).abs() < 1.0,
            "{}",
            z.area_m2()
        );
    }

    use super::*;

    #[test]
    fn rejects_unknown_kinds_and_bad_positions() {
        let bad_kind = r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"kind":"park"},"geometry":{"type":"Point","coordinates":[9.1,45.4]}}]}"#;
        assert!(matches!(
            Zones::from_geojson(bad_kind, ZoneSource::Request),
            Err(ZonesError::Feature { index: 0, .. })
        ));
        let bad_pos = r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"kind":"intersection"},"geometry":{"type":"Point","coordinates":[45.4,99.1]}}]}"#;
        assert!(Zones::from_geojson(bad_pos, ZoneSource::Request).is_err());
        assert!(matches!(
            Zones::from_geojson("{", ZoneSource::Request),
            Err(ZonesError::Syntax(_))
        ));
    }

    #[test]
    fn accepts_polygon_shared_spaces() {
        let text = r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{"kind":"shared_space"},"geometry":{"type":"Polygon","coordinates":[[[9.1,45.4],[9.2,45.4],[9.2,45.5],[9.1,45.4]]]}}]}"#;
        let z = Zones::from_geojson(text, ZoneSource::Request).unwrap();
        assert!(matches!(z.zones[0].shape, ZoneShape::Polygon(_)));
    }
}
