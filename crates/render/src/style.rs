//! How each road class looks, zoom by zoom.

use tiny_skia::Color;

/// Road classes in drawing order, bottom first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum RoadClass {
    /// `footway`, `path`, `steps`, `bridleway`, `corridor`.
    Footway,
    /// `track`.
    Track,
    /// `cycleway`.
    Cycleway,
    /// `service`.
    Service,
    /// `pedestrian`.
    Pedestrian,
    /// `residential`, `unclassified`, `living_street`, `road` and anything unknown.
    Minor,
    /// `tertiary` (and its links).
    Tertiary,
    /// `secondary` (and its links).
    Secondary,
    /// `primary` (and its links).
    Primary,
    /// `trunk` and `motorway`, should a profile ever keep them.
    Trunk,
}

/// Every class, in drawing order.
pub const CLASSES: [RoadClass; 10] = [
    RoadClass::Footway,
    RoadClass::Track,
    RoadClass::Cycleway,
    RoadClass::Service,
    RoadClass::Pedestrian,
    RoadClass::Minor,
    RoadClass::Tertiary,
    RoadClass::Secondary,
    RoadClass::Primary,
    RoadClass::Trunk,
];

impl RoadClass {
    /// The class of an OSM `highway=*` value (`*_link` counts as its road).
    pub fn of_highway(highway: &str) -> Self {
        match highway.strip_suffix("_link").unwrap_or(highway) {
            "footway" | "path" | "steps" | "bridleway" | "corridor" => RoadClass::Footway,
            "track" => RoadClass::Track,
            "cycleway" => RoadClass::Cycleway,
            "service" => RoadClass::Service,
            "pedestrian" => RoadClass::Pedestrian,
            "tertiary" => RoadClass::Tertiary,
            "secondary" => RoadClass::Secondary,
            "primary" => RoadClass::Primary,
            "trunk" | "motorway" => RoadClass::Trunk,
            _ => RoadClass::Minor,
        }
    }

    /// Its look.
    pub fn style(self) -> RoadStyle {
        let rgb = |r, g, b| Color::from_rgba8(r, g, b, 255);
        match self {
            RoadClass::Footway => RoadStyle {
                min_zoom: 15.0,
                width_z16: 1.4,
                fill: rgb(0xe8, 0x76, 0x6b),
                casing: None,
                dash: Some([3.0, 2.0]),
            },
            RoadClass::Track => RoadStyle {
                min_zoom: 15.0,
                width_z16: 1.4,
                fill: rgb(0x99, 0x6d, 0x1f),
                casing: None,
                dash: Some([4.0, 2.0]),
            },
            RoadClass::Cycleway => RoadStyle {
                min_zoom: 14.0,
                width_z16: 1.6,
                fill: rgb(0x2b, 0x5c, 0xe6),
                casing: None,
                dash: Some([4.0, 2.0]),
            },
            RoadClass::Service => RoadStyle {
                min_zoom: 15.0,
                width_z16: 2.4,
                fill: rgb(0xff, 0xff, 0xff),
                casing: Some(rgb(0xb8, 0xb3, 0xaa)),
                dash: None,
            },
            RoadClass::Pedestrian => RoadStyle {
                min_zoom: 14.0,
                width_z16: 4.0,
                fill: rgb(0xdd, 0xdd, 0xe8),
                casing: Some(rgb(0x99, 0x99, 0xaa)),
                dash: None,
            },
            RoadClass::Minor => RoadStyle {
                min_zoom: 13.0,
                width_z16: 4.5,
                fill: rgb(0xff, 0xff, 0xff),
                casing: Some(rgb(0xb0, 0xaa, 0xa0)),
                dash: None,
            },
            RoadClass::Tertiary => RoadStyle {
                min_zoom: 11.0,
                width_z16: 6.0,
                fill: rgb(0xff, 0xff, 0xf2),
                casing: Some(rgb(0x9c, 0x96, 0x80)),
                dash: None,
            },
            RoadClass::Secondary => RoadStyle {
                min_zoom: 10.0,
                width_z16: 7.0,
                fill: rgb(0xf7, 0xf9, 0xbb),
                casing: Some(rgb(0x70, 0x78, 0x24)),
                dash: None,
            },
            RoadClass::Primary => RoadStyle {
                min_zoom: 8.0,
                width_z16: 8.0,
                fill: rgb(0xfc, 0xd6, 0xa4),
                casing: Some(rgb(0xa0, 0x6b, 0x00)),
                dash: None,
            },
            RoadClass::Trunk => RoadStyle {
                min_zoom: 6.0,
                width_z16: 9.0,
                fill: rgb(0xf9, 0xb2, 0x9c),
                casing: Some(rgb(0xc8, 0x4e, 0x2f)),
                dash: None,
            },
        }
    }
}

/// The look of one road class.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadStyle {
    /// Lowest zoom at which the class is drawn.
    pub min_zoom: f64,
    /// Line width in pixels at zoom 16.
    pub width_z16: f32,
    /// Line colour.
    pub fill: Color,
    /// Outline colour, from zoom 15 on.
    pub casing: Option<Color>,
    /// Dash pattern (on, off) in multiples of the line width.
    pub dash: Option<[f32; 2]>,
}

impl RoadStyle {
    /// Line width in pixels at a (fractional) zoom: grows by 1.6x per zoom level.
    pub fn width(&self, zoom: f64) -> f32 {
        let w = self.width_z16 as f64 * 1.6f64.powf(zoom - 16.0);
        w.clamp(0.6, 48.0) as f32
    }

    /// Whether roads of this class show at `zoom`.
    pub fn visible(&self, zoom: f64) -> bool {
        zoom + 1e-9 >= self.min_zoom
    }
}

/// The widest line any class draws at `zoom`, casing included, in pixels.
pub fn max_width(zoom: f64) -> f32 {
    CLASSES
        .iter()
        .map(|c| c.style().width(zoom) + 2.0)
        .fold(0.0, f32::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_and_widths() {
        assert_eq!(RoadClass::of_highway("primary_link"), RoadClass::Primary);
        assert_eq!(RoadClass::of_highway("living_street"), RoadClass::Minor);
        assert_eq!(RoadClass::of_highway("steps"), RoadClass::Footway);
        let s = RoadClass::Minor.style();
        assert!(s.width(17.0) > s.width(16.0));
        assert!(!RoadClass::Footway.style().visible(12.0));
        assert!(RoadClass::Primary.style().visible(10.0));
    }
}
