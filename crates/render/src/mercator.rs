//! Spherical Web Mercator (EPSG:3857) and the pixel view of a map area.

use shyway_core::{BBox, LonLat};
use std::f64::consts::PI;

/// The sphere radius of Web Mercator, metres.
pub const EARTH_RADIUS_M: f64 = 6_378_137.0;
/// Half the width of the projected world, metres.
pub const HALF_WORLD_M: f64 = PI * EARTH_RADIUS_M;
/// The latitude where the square world ends.
pub const MAX_LAT: f64 = 85.051_128_779_806_59;

/// Projects to Web Mercator metres `[x, y]` (y north).
pub fn project(p: LonLat) -> [f64; 2] {
    let lat = p.lat.clamp(-MAX_LAT, MAX_LAT).to_radians();
    [
        EARTH_RADIUS_M * p.lon.to_radians(),
        EARTH_RADIUS_M * (PI / 4.0 + lat / 2.0).tan().ln(),
    ]
}

/// Back from Web Mercator metres to degrees.
pub fn unproject(m: [f64; 2]) -> LonLat {
    let lon = (m[0] / EARTH_RADIUS_M).to_degrees();
    let lat = (2.0 * (m[1] / EARTH_RADIUS_M).exp().atan() - PI / 2.0).to_degrees();
    LonLat::new(lon, lat)
}

/// Mercator metres per metre on the ground at latitude `lat` (degrees).
pub fn stretch(lat: f64) -> f64 {
    1.0 / lat.clamp(-MAX_LAT, MAX_LAT).to_radians().cos()
}

/// An axis-aligned rectangle in Mercator metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MercRect {
    /// West.
    pub min_x: f64,
    /// South.
    pub min_y: f64,
    /// East.
    pub max_x: f64,
    /// North.
    pub max_y: f64,
}

impl MercRect {
    /// The empty rectangle that [`MercRect::extend`] grows.
    pub const EMPTY: MercRect = MercRect {
        min_x: f64::INFINITY,
        min_y: f64::INFINITY,
        max_x: f64::NEG_INFINITY,
        max_y: f64::NEG_INFINITY,
    };

    /// The projection of a box in degrees.
    pub fn from_bbox(b: BBox) -> Self {
        let a = project(LonLat::new(b.min_lon, b.min_lat));
        let c = project(LonLat::new(b.max_lon, b.max_lat));
        MercRect {
            min_x: a[0],
            min_y: a[1],
            max_x: c[0],
            max_y: c[1],
        }
    }

    /// Grows to hold `p`.
    pub fn extend(&mut self, p: [f64; 2]) {
        self.min_x = self.min_x.min(p[0]);
        self.min_y = self.min_y.min(p[1]);
        self.max_x = self.max_x.max(p[0]);
        self.max_y = self.max_y.max(p[1]);
    }

    /// Grows by `d` metres on every side.
    pub fn inflate(&self, d: f64) -> Self {
        MercRect {
            min_x: self.min_x - d,
            min_y: self.min_y - d,
            max_x: self.max_x + d,
            max_y: self.max_y + d,
        }
    }

    /// True when the two rectangles overlap (touching counts).
    pub fn intersects(&self, o: &MercRect) -> bool {
        self.min_x <= o.max_x
            && o.min_x <= self.max_x
            && self.min_y <= o.max_y
            && o.min_y <= self.max_y
    }

    /// True when nothing was added.
    pub fn is_empty(&self) -> bool {
        self.min_x > self.max_x || self.min_y > self.max_y
    }

    /// Width in metres.
    pub fn width(&self) -> f64 {
        self.max_x - self.min_x
    }

    /// Height in metres.
    pub fn height(&self) -> f64 {
        self.max_y - self.min_y
    }
}

/// A rectangle of pixels looking at the map: the Mercator point at the top-left pixel corner
/// and a scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Mercator x of the left edge.
    pub left: f64,
    /// Mercator y of the top edge.
    pub top: f64,
    /// Pixels per Mercator metre.
    pub px_per_m: f64,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

impl View {
    /// A view of `width` x `height` pixels that shows all of `area` (centred, aspect kept),
    /// leaving `pad` pixels free on every side.
    pub fn fit(area: MercRect, width: u32, height: u32, pad: f64) -> Self {
        let w = (width as f64 - 2.0 * pad).max(1.0);
        let h = (height as f64 - 2.0 * pad).max(1.0);
        let px_per_m = (w / area.width().max(1.0)).min(h / area.height().max(1.0));
        let cx = (area.min_x + area.max_x) / 2.0;
        let cy = (area.min_y + area.max_y) / 2.0;
        View {
            left: cx - width as f64 / 2.0 / px_per_m,
            top: cy + height as f64 / 2.0 / px_per_m,
            px_per_m,
            width,
            height,
        }
    }

    /// Pixel position of a Mercator point.
    pub fn to_px(&self, m: [f64; 2]) -> (f32, f32) {
        (
            ((m[0] - self.left) * self.px_per_m) as f32,
            ((self.top - m[1]) * self.px_per_m) as f32,
        )
    }

    /// Pixel position of a coordinate.
    pub fn lonlat_to_px(&self, p: LonLat) -> (f32, f32) {
        self.to_px(project(p))
    }

    /// The Mercator rectangle the view covers.
    pub fn rect(&self) -> MercRect {
        MercRect {
            min_x: self.left,
            max_x: self.left + self.width as f64 / self.px_per_m,
            min_y: self.top - self.height as f64 / self.px_per_m,
            max_y: self.top,
        }
    }

    /// The equivalent (fractional) XYZ zoom level of this scale.
    pub fn zoom(&self) -> f64 {
        (self.px_per_m * 2.0 * HALF_WORLD_M / 256.0).log2()
    }

    /// Ground metres per pixel at the view's centre.
    pub fn ground_m_per_px(&self) -> f64 {
        let r = self.rect();
        let lat = unproject([0.0, (r.min_y + r.max_y) / 2.0]).lat;
        1.0 / self.px_per_m / stretch(lat)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let p = LonLat::new(9.19, 45.4642);
        let q = unproject(project(p));
        assert!((p.lon - q.lon).abs() < 1e-9 && (p.lat - q.lat).abs() < 1e-9);
        assert!((project(LonLat::new(180.0, 0.0))[0] - HALF_WORLD_M).abs() < 1e-6);
        assert!((project(LonLat::new(0.0, MAX_LAT))[1] - HALF_WORLD_M).abs() < 1e-3);
    }

    #[test]
    fn fit_centres_and_keeps_aspect() {
        let area = MercRect {
            min_x: 0.0,
            min_y: 0.0,
            max_x: 1000.0,
            max_y: 500.0,
        };
        let v = View::fit(area, 200, 200, 0.0);
        assert!((v.px_per_m - 0.2).abs() < 1e-12);
        let (x, y) = v.to_px([500.0, 250.0]);
        assert!((x - 100.0).abs() < 1e-4 && (y - 100.0).abs() < 1e-4);
    }
}
