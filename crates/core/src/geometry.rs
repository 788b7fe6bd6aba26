//! Distances on the Earth and a local metric frame.
//!
//! Coordinates are `[lon, lat]` in degrees (GeoJSON order); distances are in metres.

use serde::{Deserialize, Serialize};

/// Mean Earth radius in metres, the value OSMnx uses, so lengths are comparable.
pub const EARTH_RADIUS_M: f64 = 6_371_009.0;

/// A WGS84 coordinate, `lon` and `lat` in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LonLat {
    /// Longitude in degrees, east positive.
    pub lon: f64,
    /// Latitude in degrees, north positive.
    pub lat: f64,
}

impl LonLat {
    /// A coordinate from longitude and latitude in degrees.
    pub const fn new(lon: f64, lat: f64) -> Self {
        Self { lon, lat }
    }

    /// True when both parts are finite and within the WGS84 ranges.
    pub fn is_valid(&self) -> bool {
        self.lon.is_finite()
            && self.lat.is_finite()
            && (-180.0..=180.0).contains(&self.lon)
            && (-90.0..=90.0).contains(&self.lat)
    }
}

/// Great-circle distance in metres (haversine formula, as OSMnx's `great_circle`).
///
/// ```
/// use shyway_core::geometry::{haversine_m, LonLat};
/// let d = haversine_m(LonLat::new(9.19, 45.4642), LonLat::new(9.19, 45.4652));
/// assert!((d - 111.2).abs() < 0.1);
/// ```
pub fn haversine_m(a: LonLat, b: LonLat) -> f64 {
    let (lat1, lat2) = (a.lat.to_radians(), b.lat.to_radians());
    let dlat = lat2 - lat1;
    let dlon = (b.lon - a.lon).to_radians();
    let h = (dlat / 2.0).sin().powi(2) + lat1.cos() * lat2.cos() * (dlon / 2.0).sin().powi(2);
    2.0 * EARTH_RADIUS_M * h.sqrt().min(1.0).asin()
}

/// Length in metres of a polyline, summed segment by segment.
pub fn polyline_length_m(points: &[LonLat]) -> f64 {
    points.windows(2).map(|w| haversine_m(w[0], w[1])).sum()
}

/// An equirectangular projection around a reference point: `x` east, `y` north, in metres.
///
/// Within a city (a few tens of km) its distance error is well under 1 %, which is what
/// boxes, snapping and zone distances need; lengths reported to users use [`haversine_m`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    origin: LonLat,
    m_per_deg_lon: f64,
    m_per_deg_lat: f64,
}

impl LocalFrame {
    /// A frame centred on `origin`.
    pub fn new(origin: LonLat) -> Self {
        let m_per_deg_lat = EARTH_RADIUS_M.to_radians();
        Self {
            origin,
            m_per_deg_lon: m_per_deg_lat * origin.lat.to_radians().cos(),
            m_per_deg_lat,
        }
    }

    /// The frame's origin.
    pub fn origin(&self) -> LonLat {
        self.origin
    }

    /// Projects to local metres `[x, y]`.
    pub fn project(&self, p: LonLat) -> [f64; 2] {
        [
            (p.lon - self.origin.lon) * self.m_per_deg_lon,
            (p.lat - self.origin.lat) * self.m_per_deg_lat,
        ]
    }

    /// Rings (the exterior, then holes) as a planar polygon in this frame; no rings give
    /// an empty polygon.
    pub fn project_polygon(&self, rings: &[Vec<LonLat>]) -> geo::Polygon<f64> {
        let ring = |r: &Vec<LonLat>| {
            geo::LineString::from(
                r.iter()
                    .map(|p| {
                        let [x, y] = self.project(*p);
                        geo::coord! { x: x, y: y }
                    })
                    .collect::<Vec<_>>(),
            )
        };
        match rings.split_first() {
            Some((outer, holes)) => {
                geo::Polygon::new(ring(outer), holes.iter().map(ring).collect())
            }
            None => geo::Polygon::new(geo::LineString::new(Vec::new()), Vec::new()),
        }
    }

    /// Inverse of [`LocalFrame::project`].
    pub fn unproject(&self, xy: [f64; 2]) -> LonLat {
        LonLat::new(
            self.origin.lon + xy[0] / self.m_per_deg_lon,
            self.origin.lat + xy[1] / self.m_per_deg_lat,
        )
    }
}

/// Distance in metres from point `p` to segment `a`-`b`, all in one planar frame.
pub fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (cx, cy) = (a[0] + t * dx, a[1] + t * dy);
    ((p[0] - cx).powi(2) + (p[1] - cy).powi(2)).sqrt()
}

/// Whether `p` lies inside the polygon `ring` (planar coordinates, the ring closed or not), by
/// the even-odd rule; a point on the border may fall either way.
///
/// ```
/// use shyway_core::geometry::point_in_ring;
/// let square = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
/// assert!(point_in_ring([5.0, 5.0], &square));
/// assert!(!point_in_ring([15.0, 5.0], &square));
/// ```
pub fn point_in_ring(p: [f64; 2], ring: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let n = ring.len();
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + n - 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1])
            && p[0] < (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]) + a[0]
        {
            inside = !inside;
        }
    }
    inside
}

/// Minimum distance in metres from `p` to a polyline given in the same planar frame.
pub fn point_polyline_distance(p: [f64; 2], line: &[[f64; 2]]) -> f64 {
    match line {
        [] => f64::INFINITY,
        [only] => ((p[0] - only[0]).powi(2) + (p[1] - only[1]).powi(2)).sqrt(),
        _ => line
            .windows(2)
            .map(|w| point_segment_distance(p, w[0], w[1]))
            .fold(f64::INFINITY, f64::min),
    }
}

/// An axis-aligned box in degrees: `[min_lon, min_lat, max_lon, max_lat]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BBox {
    /// West edge, degrees.
    pub min_lon: f64,
    /// South edge, degrees.
    pub min_lat: f64,
    /// East edge, degrees.
    pub max_lon: f64,
    /// North edge, degrees.
    pub max_lat: f64,
}

impl BBox {
    /// The empty box, which [`BBox::extend`] grows.
    pub const EMPTY: BBox = BBox {
        min_lon: f64::INFINITY,
        min_lat: f64::INFINITY,
        max_lon: f64::NEG_INFINITY,
        max_lat: f64::NEG_INFINITY,
    };

    /// Grows the box to hold `p`.
    pub fn extend(&mut self, p: LonLat) {
        self.min_lon = self.min_lon.min(p.lon);
        self.min_lat = self.min_lat.min(p.lat);
        self.max_lon = self.max_lon.max(p.lon);
        self.max_lat = self.max_lat.max(p.lat);
    }

    /// True when `p` lies inside or on the border.
    pub fn contains(&self, p: LonLat) -> bool {
        (self.min_lon..=self.max_lon).contains(&p.lon)
            && (self.min_lat..=self.max_lat).contains(&p.lat)
    }

    /// The centre of the box.
    pub fn center(&self) -> LonLat {
        LonLat::new(
            (self.min_lon + self.max_lon) / 2.0,
            (self.min_lat + self.max_lat) / 2.0,
        )
    }

    /// As `[min_lon, min_lat, max_lon, max_lat]`.
    pub fn to_array(&self) -> [f64; 4] {
        [self.min_lon, self.min_lat, self.max_lon, self.max_lat]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_frame_round_trips_and_matches_haversine() {
        let frame = LocalFrame::new(LonLat::new(9.19, 45.46));
        let p = LonLat::new(9.21, 45.47);
        let xy = frame.project(p);
        let back = frame.unproject(xy);
        assert!((back.lon - p.lon).abs() < 1e-12 && (back.lat - p.lat).abs() < 1e-12);
        let planar = (xy[0].powi(2) + xy[1].powi(2)).sqrt();
        let great = haversine_m(frame.origin(), p);
        assert!((planar - great).abs() / great < 1e-3, "{planar} vs {great}");
    }

    #[test]
    fn segment_distance_clamps_to_ends() {
        assert_eq!(
            point_segment_distance([0.0, 1.0], [0.0, 0.0], [2.0, 0.0]),
            1.0
        );
        assert_eq!(
            point_segment_distance([3.0, 0.0], [0.0, 0.0], [2.0, 0.0]),
            1.0
        );
        assert_eq!(
            point_segment_distance([5.0, 4.0], [1.0, 1.0], [1.0, 1.0]),
            5.0
        );
    }
}
