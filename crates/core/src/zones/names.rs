//! Zone names as planners use them: unique within a city, found without case or accents.
//!
//! A map names many precincts alike ("Mikonkatu" twice in Helsinki, "Passagem 1" in São
//! Paulo), and people type "Praca da Liberdade" for "Praça da Liberdade". Names are made
//! unique once, when a zone set is built ([`disambiguate`]: the second "Mikonkatu" from
//! the west is "Mikonkatu (2)"), and [`Zones::find`] matches an index, a name, its folded
//! form (lower case, accents and punctuation dropped) or a unique folded prefix.

use super::{Zone, Zones};
use std::collections::BTreeMap;

/// The form names are compared in: ASCII transliteration, lower case, runs of anything
/// but letters and digits as one space.
///
/// ```
/// use shyway_core::zones::names::fold;
/// assert_eq!(fold("Praça da  Liberdade"), "praca da liberdade");
/// assert_eq!(fold("Yrjö-Koskisen katu"), "yrjo koskisen katu");
/// ```
pub fn fold(name: &str) -> String {
    let ascii = deunicode::deunicode(name).to_lowercase();
    ascii
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

/// Makes the names of `zones` unique: the second and later zones of one name, ordered
/// west to east by their anchor (then south to north), get " (2)", " (3)", ...
pub fn disambiguate(zones: &mut [Zone]) {
    let mut by_name: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for (i, z) in zones.iter().enumerate() {
        if let Some(n) = &z.name {
            by_name.entry(n.clone()).or_default().push(i);
        }
    }
    for (name, mut idx) in by_name {
        if idx.len() < 2 {
            continue;
        }
        idx.sort_by(|&a, &b| {
            let (pa, pb) = (zones[a].anchor(), zones[b].anchor());
            pa.lon.total_cmp(&pb.lon).then(pa.lat.total_cmp(&pb.lat))
        });
        for (k, &i) in idx.iter().enumerate().skip(1) {
            zones[i].name = Some(format!("{name} ({})", k + 1));
        }
    }
}

/// Why [`Zones::find`] found no zone.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FindError {
    /// Nothing matches.
    #[error(
        "no zone {query:?} in this city ({count} zones; give an index or a name, see GET /zones)"
    )]
    NotFound {
        /// What was asked.
        query: String,
        /// Zones in the city.
        count: usize,
    },
    /// A prefix matches several names.
    #[error("{query:?} matches {} zones: {}; give the whole name", .names.len(), .names.join(", "))]
    Ambiguous {
        /// What was asked.
        query: String,
        /// Up to ten of the names it matches.
        names: Vec<String>,
    },
}

impl Zones {
    /// The zone `query` names: an index into the list, a name, a name without case or
    /// accents ([`fold`]), or a folded prefix that only one name has.
    pub fn find(&self, query: &str) -> Result<(usize, &Zone), FindError> {
        if let Ok(i) = query.trim().parse::<usize>()
            && let Some(z) = self.zones.get(i)
        {
            return Ok((i, z));
        }
        let named = || {
            self.zones
                .iter()
                .enumerate()
                .filter_map(|(i, z)| z.name.as_deref().map(|n| (i, z, n)))
        };
        if let Some((i, z, _)) = named().find(|(_, _, n)| *n == query) {
            return Ok((i, z));
        }
        let q = fold(query);
        if q.is_empty() {
            return Err(self.not_found(query));
        }
        // Each name folded once, for the whole-name and the prefix match.
        let folded: Vec<(usize, &Zone, &str, String)> =
            named().map(|(i, z, n)| (i, z, n, fold(n))).collect();
        if let Some((i, z, ..)) = folded.iter().find(|f| f.3 == q) {
            return Ok((*i, *z));
        }
        let prefixed: Vec<(usize, &Zone, &str)> = folded
            .iter()
            .filter(|f| f.3.starts_with(&q))
            .map(|f| (f.0, f.1, f.2))
            .collect();
        match prefixed.as_slice() {
            [] => Err(self.not_found(query)),
            [(i, z, _)] => Ok((*i, *z)),
            many => Err(FindError::Ambiguous {
                query: query.to_string(),
                names: many.iter().take(10).map(|m| m.2.to_string()).collect(),
            }),
        }
    }

    fn not_found(&self, query: &str) -> FindError {
        FindError::NotFound {
            query: query.to_string(),
            count: self.zones.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::LonLat;
    use crate::zones::{ZoneKind, ZoneShape, ZoneSource};

    fn zone(name: &str, lon: f64) -> Zone {
        Zone {
            kind: ZoneKind::SharedSpace,
            name: Some(name.into()),
            shape: ZoneShape::Point(LonLat::new(lon, 41.0)),
        }
    }

    #[test]
    fn names_become_unique_west_to_east_and_are_found_without_accents() {
        let mut zones = vec![
            zone("Mikonkatu", 24.95),
            zone("Praça da Liberdade", -8.61),
            zone("Mikonkatu", 24.94),
            zone("Rua de Santa Catarina", -8.60),
        ];
        disambiguate(&mut zones);
        assert_eq!(zones[2].name.as_deref(), Some("Mikonkatu"));
        assert_eq!(zones[0].name.as_deref(), Some("Mikonkatu (2)"));
        let zones = Zones {
            zones,
            source: ZoneSource::Request,
            report: None,
        };
        assert_eq!(zones.find("praca da liberdade").unwrap().0, 1);
        assert_eq!(zones.find("PRAÇA DA LIBERDADE").unwrap().0, 1);
        assert_eq!(zones.find("Rua de Santa").unwrap().0, 3);
        assert_eq!(zones.find("Mikonkatu (2)").unwrap().0, 0);
        assert_eq!(zones.find("3").unwrap().0, 3);
        assert!(matches!(
            zones.find("mikonk"),
            Err(FindError::Ambiguous { names, .. }) if names.len() == 2
        ));
        assert!(matches!(
            zones.find("Aliados"),
            Err(FindError::NotFound { count: 4, .. })
        ));
        assert!(matches!(zones.find("  "), Err(FindError::NotFound { .. })));
    }
}
