//! Which OSM ways a PMD type may use, and in which directions.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Read access to an OSM object's tags.
pub trait TagLookup {
    /// The value of tag `key`, if present.
    fn tag(&self, key: &str) -> Option<&str>;
}

impl TagLookup for Vec<(&str, &str)> {
    fn tag(&self, key: &str) -> Option<&str> {
        self.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
    }
}

impl TagLookup for osmpbfreader::Tags {
    fn tag(&self, key: &str) -> Option<&str> {
        self.get(key).map(|v| v.as_str())
    }
}

/// A routing profile: the network one PMD type rides on.
///
/// `type1` is close to walking (small, slow PMDs), `type2` close to cycling (fast PMDs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// Profile name, as used in `?profile=`.
    #[serde(default)]
    pub name: String,
    /// `highway=*` values this PMD may use.
    pub highways: Vec<String>,
    /// `highway=*` values this PMD may use only where a tag grants it (one of
    /// [`Profile::override_keys`] with one of [`Profile::allow_values`]): e.g. a pedestrian
    /// street with `bicycle=yes`, what most cities ask of fast PMDs.
    #[serde(default)]
    pub only_if_allowed: Vec<String>,
    /// `highway=*` values this PMD rides only where its other ways offer no alternative:
    /// a stretch of them between two points of the rest of the network is kept when that
    /// network has no path between them at most [`Profile::last_resort_extra_m`] longer
    /// than the stretch (a bridge, the one road across a rail line), and left out where
    /// streets run alongside.
    #[serde(default)]
    pub last_resort: Vec<String>,
    /// How much longer (metres) than a last-resort stretch an alternative may be and
    /// still count as one: a detour a rider takes to stay off the main road.
    #[serde(default = "default_last_resort_extra_m")]
    pub last_resort_extra_m: f64,
    /// Whether `oneway` restrictions apply to this PMD.
    #[serde(default)]
    pub respect_oneway: bool,
    /// Tags that, with one of [`Profile::allow_values`], lift `access=no/private` and
    /// `oneway` for this PMD (e.g. `bicycle=designated`).
    #[serde(default = "default_override_keys")]
    pub override_keys: Vec<String>,
    /// Values of the override keys that grant access.
    #[serde(default = "default_allow_values")]
    pub allow_values: Vec<String>,
    /// Tag values that exclude a way: `key = [values]`, e.g. `bicycle = ["no"]`.
    #[serde(default)]
    pub deny: BTreeMap<String, Vec<String>>,
    /// Tags whose values count as a lane this PMD can use (`cycleway=lane`, `highway=cycleway`).
    #[serde(default = "default_lane_keys")]
    pub lane_keys: Vec<String>,
}

/// How a profile may use a way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// Part of the profile's network.
    Regular,
    /// Used only where the regular network offers no alternative ([`Profile::last_resort`]).
    LastResort,
}

/// Highway classes no PMD may use, whatever a profile says.
pub const NEVER_HIGHWAYS: &[&str] = &["motorway", "motorway_link", "trunk", "trunk_link"];

fn default_last_resort_extra_m() -> f64 {
    1000.0
}

fn default_override_keys() -> Vec<String> {
    ["bicycle", "electric_scooter", "pmd", "mofa"]
        .map(String::from)
        .to_vec()
}

fn default_allow_values() -> Vec<String> {
    ["yes", "designated", "permissive"]
        .map(String::from)
        .to_vec()
}

fn default_lane_keys() -> Vec<String> {
    [
        "cycleway",
        "cycleway:left",
        "cycleway:right",
        "cycleway:both",
    ]
    .map(String::from)
    .to_vec()
}

fn strings(values: &[&str]) -> Vec<String> {
    values.iter().map(|s| s.to_string()).collect()
}

impl Profile {
    /// Small, slow PMDs, close to walking: one-way restrictions do not apply.
    pub fn type1() -> Self {
        Profile {
            name: "type1".into(),
            highways: strings(&[
                "footway",
                "pedestrian",
                "living_street",
                "path",
                "cycleway",
                "residential",
                "service",
                "unclassified",
                "tertiary",
                "tertiary_link",
                "secondary",
                "secondary_link",
                "track",
                "road",
                "busway",
                "bridleway",
            ]),
            only_if_allowed: Vec::new(),
            // Slow PMDs ride a primary road where nothing else crosses the gap: what their
            // riders do, and without it a river or a ring road cuts their network in two.
            last_resort: strings(&["primary", "primary_link"]),
            last_resort_extra_m: default_last_resort_extra_m(),
            respect_oneway: false,
            override_keys: default_override_keys(),
            allow_values: default_allow_values(),
            deny: BTreeMap::new(),
            lane_keys: default_lane_keys(),
        }
    }

    /// Fast PMDs, close to cycling: roads up to primary, `oneway` respected unless
    /// `oneway:bicycle=no` or an opposite cycle lane.
    pub fn type2() -> Self {
        let mut deny = BTreeMap::new();
        deny.insert("bicycle".to_string(), strings(&["no", "dismount"]));
        Profile {
            name: "type2".into(),
            highways: strings(&[
                "cycleway",
                "primary",
                "primary_link",
                "secondary",
                "secondary_link",
                "tertiary",
                "tertiary_link",
                "unclassified",
                "residential",
                "living_street",
                "service",
                "road",
                "track",
                "path",
                "busway",
            ]),
            // Pedestrian streets and footways only where the map lets bicycles (or PMDs)
            // in: most cities keep fast devices off pedestrian-only streets.
            only_if_allowed: strings(&["pedestrian", "footway"]),
            last_resort: Vec::new(),
            last_resort_extra_m: default_last_resort_extra_m(),
            respect_oneway: true,
            override_keys: default_override_keys(),
            allow_values: default_allow_values(),
            deny,
            lane_keys: default_lane_keys(),
        }
    }

    /// The two built-in profiles.
    pub fn defaults() -> Vec<Profile> {
        vec![Profile::type1(), Profile::type2()]
    }

    fn allows_by_override(&self, tags: &dyn TagLookup) -> bool {
        self.override_keys.iter().any(|k| {
            tags.tag(k)
                .is_some_and(|v| self.allow_values.iter().any(|a| a == v))
        })
    }

    /// Whether a way with these tags belongs to this profile's network (last-resort
    /// ways included: see [`Profile::access`]).
    pub fn accepts(&self, tags: &dyn TagLookup) -> bool {
        self.access(tags).is_some()
    }

    /// How this PMD may use a way with these tags, if at all.
    pub fn access(&self, tags: &dyn TagLookup) -> Option<Access> {
        let highway = tags.tag("highway")?;
        let listed = |list: &[String]| list.iter().any(|h| h == highway);
        let access = if NEVER_HIGHWAYS.contains(&highway) {
            return None;
        } else if listed(&self.highways)
            || listed(&self.only_if_allowed) && self.allows_by_override(tags)
        {
            Access::Regular
        } else if listed(&self.last_resort) {
            Access::LastResort
        } else {
            return None;
        };
        self.open_to_this_pmd(tags, highway).then_some(access)
    }

    fn open_to_this_pmd(&self, tags: &dyn TagLookup, highway: &str) -> bool {
        if tags.tag("area") == Some("yes") {
            return false;
        }
        for (key, values) in &self.deny {
            if tags.tag(key).is_some_and(|v| values.iter().any(|d| d == v)) {
                return false;
            }
        }
        let closed = matches!(tags.tag("access"), Some("no" | "private"))
            || matches!(tags.tag("vehicle"), Some("no" | "private")) && highway != "footway";
        !closed || self.allows_by_override(tags)
    }

    /// Directions this PMD may ride a way: `(forward, backward)` along the node order.
    pub fn directions(&self, tags: &dyn TagLookup) -> (bool, bool) {
        if !self.respect_oneway {
            return (true, true);
        }
        let contraflow = matches!(tags.tag("oneway:bicycle"), Some("no"))
            || [
                "cycleway",
                "cycleway:left",
                "cycleway:right",
                "cycleway:both",
            ]
            .iter()
            .any(|k| tags.tag(k).is_some_and(|v| v.starts_with("opposite")));
        match tags.tag("oneway") {
            Some("yes" | "true" | "1") if !contraflow => (true, false),
            Some("-1" | "reverse") if !contraflow => (false, true),
            Some("no" | "false" | "0") => (true, true),
            None if matches!(tags.tag("junction"), Some("roundabout" | "circular"))
                && !contraflow =>
            {
                (true, false)
            }
            _ => (true, true),
        }
    }

    /// Whether the way offers this PMD a lane of its own (cycleway, cycle lane or track).
    pub fn has_lane(&self, tags: &dyn TagLookup) -> bool {
        tags.tag("highway") == Some("cycleway")
            || self.lane_keys.iter().any(|k| {
                tags.tag(k)
                    .is_some_and(|v| !matches!(v, "no" | "none" | "separate" | "shared"))
            })
            || matches!(tags.tag("bicycle"), Some("designated"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tags<'a>(pairs: &[(&'a str, &'a str)]) -> Vec<(&'a str, &'a str)> {
        pairs.to_vec()
    }

    #[test]
    fn never_motorways_whatever_the_profile() {
        let mut p = Profile::type2();
        p.highways.push("motorway".into());
        assert!(!p.accepts(&tags(&[("highway", "motorway")])));
    }

    #[test]
    fn private_access_needs_a_pmd_tag() {
        let p = Profile::type1();
        assert!(!p.accepts(&tags(&[("highway", "service"), ("access", "private")])));
        assert!(p.accepts(&tags(&[
            ("highway", "service"),
            ("access", "private"),
            ("bicycle", "yes")
        ])));
    }

    #[test]
    fn oneway_rules_for_fast_pmds() {
        let p = Profile::type2();
        assert_eq!(p.directions(&tags(&[("oneway", "yes")])), (true, false));
        assert_eq!(p.directions(&tags(&[("oneway", "-1")])), (false, true));
        assert_eq!(
            p.directions(&tags(&[("oneway", "yes"), ("oneway:bicycle", "no")])),
            (true, true)
        );
        assert_eq!(
            p.directions(&tags(&[("oneway", "yes"), ("cycleway", "opposite_lane")])),
            (true, true)
        );
        assert_eq!(
            p.directions(&tags(&[("junction", "roundabout")])),
            (true, false)
        );
        assert_eq!(
            Profile::type1().directions(&tags(&[("oneway", "yes")])),
            (true, true)
        );
    }
}
