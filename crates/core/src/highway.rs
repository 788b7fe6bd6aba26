//! Road classes: OpenStreetMap's `highway=*` values as one enum, with the groupings the
//! hazard model, the exposure reports and the map-derived zones share (main roads,
//! junction arms), so that no list of strings is repeated.

use serde::Serialize;

/// A `highway=*` class, as far as Shyway tells classes apart.
///
/// ```
/// use shyway_core::highway::HighwayClass;
/// let c = HighwayClass::parse("secondary_link");
/// assert_eq!(c, HighwayClass::Secondary);
/// assert!(c.is_main_road() && c.is_road());
/// assert!(!HighwayClass::parse("footway").is_road());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum HighwayClass {
    /// `motorway`, `motorway_link`.
    Motorway,
    /// `trunk`, `trunk_link`.
    Trunk,
    /// `primary`, `primary_link`.
    Primary,
    /// `secondary`, `secondary_link`.
    Secondary,
    /// `tertiary`, `tertiary_link`.
    Tertiary,
    /// `unclassified`, `residential`, `living_street`, `service`, `road`, `busway`: roads
    /// that are not main roads.
    MinorRoad,
    /// `cycleway`.
    Cycleway,
    /// `pedestrian`.
    Pedestrian,
    /// Anything else (`footway`, `path`, `track`, `steps`, ... or no tag).
    Other,
}

impl HighwayClass {
    /// Main road classes, busiest first: what the exposure reports count as main roads and
    /// what the costing charges by class.
    pub const MAIN: [HighwayClass; 4] = [
        HighwayClass::Trunk,
        HighwayClass::Primary,
        HighwayClass::Secondary,
        HighwayClass::Tertiary,
    ];

    /// The class of a `highway=*` value (a `_link` belongs to its road's class).
    pub fn parse(value: &str) -> Self {
        match value.strip_suffix("_link").unwrap_or(value) {
            "motorway" => Self::Motorway,
            "trunk" => Self::Trunk,
            "primary" => Self::Primary,
            "secondary" => Self::Secondary,
            "tertiary" => Self::Tertiary,
            "unclassified" | "residential" | "living_street" | "service" | "road" | "busway" => {
                Self::MinorRoad
            }
            "cycleway" => Self::Cycleway,
            "pedestrian" => Self::Pedestrian,
            _ => Self::Other,
        }
    }

    /// Busy main roads: trunk, primary, secondary and tertiary (and their links).
    pub fn is_main_road(self) -> bool {
        self.main_rank().is_some()
    }

    /// The position in [`HighwayClass::MAIN`] (0: trunk), `None` for other classes.
    pub fn main_rank(self) -> Option<usize> {
        Self::MAIN.iter().position(|&c| c == self)
    }

    /// Roads whose ways are the arms of a junction: motorways down to minor roads
    /// (footways and cycleways are not).
    pub fn is_road(self) -> bool {
        matches!(
            self,
            Self::Motorway
                | Self::Trunk
                | Self::Primary
                | Self::Secondary
                | Self::Tertiary
                | Self::MinorRoad
        )
    }
}

#[cfg(test)]
mod tests {
    use super::HighwayClass;

    #[test]
    fn links_belong_to_their_road_and_main_roads_rank_busiest_first() {
        assert_eq!(HighwayClass::parse("trunk_link"), HighwayClass::Trunk);
        assert_eq!(HighwayClass::parse("tertiary"), HighwayClass::Tertiary);
        assert_eq!(HighwayClass::Trunk.main_rank(), Some(0));
        assert_eq!(HighwayClass::Tertiary.main_rank(), Some(3));
        assert!(!HighwayClass::Motorway.is_main_road());
        assert!(HighwayClass::Motorway.is_road());
        assert!(HighwayClass::parse("living_street").is_road());
        assert!(!HighwayClass::parse("living_street").is_main_road());
        assert_eq!(HighwayClass::parse(""), HighwayClass::Other);
        assert_eq!(HighwayClass::parse("steps"), HighwayClass::Other);
    }
}
