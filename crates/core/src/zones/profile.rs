//! Exposure profiles: how far from the nearest shared space each stretch of an edge runs.
//!
//! An edge's distance to a zone is its nearest point's. Charged per metre, that makes a
//! 120 m street that touches a pedestrian street at one end "inside" for all its 120 m, and
//! in a centre where most streets meet a pedestrian one every street is inside: the bands
//! saturate and steer nothing. A profile cuts an edge into equal pieces of at most
//! [`PIECE_M`] (at most [`MAX_PIECES`]) and keeps the distance from each piece's midpoint,
//! so that the metres inside a zone, in each band and beyond are the edge's own.
//!
//! Only edges within [`PROFILE_REACH_M`] of a shared space have one (the study's three
//! 100 m bands); farther edges are beyond every band at any width up to 100 m.

use crate::hazard::ProjectedZones;

/// Longest piece of a profile, metres.
pub const PIECE_M: f64 = 5.0;

/// Most pieces per edge (a longer edge gets longer pieces).
pub const MAX_PIECES: usize = 16;

/// Edges nearer than this to a shared space (metres) get a profile.
pub const PROFILE_REACH_M: f64 = 300.0;

/// Distances are kept in decimetres (`u16`: up to 6,553.5 m, saturating).
const DM: f64 = 10.0;

/// How many pieces an edge of `length_m` metres is cut into.
///
/// ```
/// use shyway_core::zones::profile::pieces_of;
/// assert_eq!(pieces_of(3.0), 1);
/// assert_eq!(pieces_of(12.0), 3);
/// assert_eq!(pieces_of(1_000.0), 16);
/// ```
pub fn pieces_of(length_m: f64) -> usize {
    if length_m.is_nan() || length_m <= 0.0 {
        return 1;
    }
    ((length_m / PIECE_M).ceil() as usize).clamp(1, MAX_PIECES)
}

/// The profiles of a list of edges (by position in the list), flat.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExposureProfiles {
    /// `offsets[i]..offsets[i + 1]` index edge `i`'s distances; empty: no profile.
    offsets: Vec<u32>,
    /// Piece midpoint distances to the nearest shared space, decimetres.
    dm: Vec<u16>,
}

impl ExposureProfiles {
    /// From one optional profile per edge, in order (metres).
    pub fn from_profiles(profiles: impl IntoIterator<Item = Option<Vec<f64>>>) -> Self {
        let mut out = ExposureProfiles {
            offsets: vec![0],
            dm: Vec::new(),
        };
        for p in profiles {
            out.push(p.as_deref().unwrap_or(&[]));
        }
        out
    }

    fn push(&mut self, metres: &[f64]) {
        self.dm.extend(
            metres
                .iter()
                .map(|&d| (d * DM).round().clamp(0.0, 65_535.0) as u16),
        );
        self.offsets.push(self.dm.len() as u32);
    }

    /// The profiles of `edges` (indexes into `self`), in that order.
    pub fn gather(&self, edges: impl IntoIterator<Item = usize>) -> Self {
        let mut out = ExposureProfiles {
            offsets: vec![0],
            dm: Vec::new(),
        };
        for e in edges {
            let (a, b) = self.range(e);
            out.dm.extend_from_slice(&self.dm[a..b]);
            out.offsets.push(out.dm.len() as u32);
        }
        out
    }

    fn range(&self, e: usize) -> (usize, usize) {
        match (self.offsets.get(e), self.offsets.get(e + 1)) {
            (Some(&a), Some(&b)) => (a as usize, b as usize),
            _ => (0, 0),
        }
    }

    /// Edges held.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// True when no edge is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Edge `e`'s piece distances, metres (empty: no profile, the edge is farther than
    /// [`PROFILE_REACH_M`] or was not profiled).
    pub fn pieces(&self, e: usize) -> impl ExactSizeIterator<Item = f64> + '_ {
        let (a, b) = self.range(e);
        self.dm[a..b].iter().map(|&d| f64::from(d) / DM)
    }

    /// `(distance, metres)` of each stretch of edge `e` of `length_m` metres whose nearest
    /// distance is `nearest_m`: its pieces, or the whole edge at `nearest_m` without a
    /// profile.
    pub fn stretches(
        &self,
        e: usize,
        length_m: f64,
        nearest_m: f64,
    ) -> impl Iterator<Item = (f64, f64)> + '_ {
        let pieces = self.pieces(e);
        let n = pieces.len();
        let whole = (n == 0).then_some((nearest_m, length_m));
        let each = length_m / n.max(1) as f64;
        whole.into_iter().chain(pieces.map(move |d| (d, each)))
    }

    /// Bytes held on the heap.
    pub fn heap_bytes(&self) -> usize {
        self.offsets.capacity() * 4 + self.dm.capacity() * 2
    }
}

/// The profile of a polyline (projected metres) `nearest_m` from the nearest shared space:
/// `None` beyond [`PROFILE_REACH_M`], else the distance from each of
/// [`pieces_of`]`(length)` equal pieces' midpoints.
pub fn measure(zones: &ProjectedZones, line: &[[f64; 2]], nearest_m: f64) -> Option<Vec<f64>> {
    if nearest_m.is_nan() || nearest_m >= PROFILE_REACH_M || line.len() < 2 {
        return None;
    }
    let seg_len: Vec<f64> = line
        .windows(2)
        .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
        .collect();
    let total: f64 = seg_len.iter().sum();
    let n = pieces_of(total);
    let mut out = Vec::with_capacity(n);
    let (mut seg, mut start) = (0, 0.0);
    for i in 0..n {
        let at = (i as f64 + 0.5) / n as f64 * total;
        while seg + 1 < seg_len.len() && start + seg_len[seg] < at {
            start += seg_len[seg];
            seg += 1;
        }
        let t = if seg_len[seg] > 0.0 {
            ((at - start) / seg_len[seg]).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (a, b) = (line[seg], line[seg + 1]);
        let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        // Never nearer than the edge's nearest point (a last-bit difference otherwise).
        out.push(zones.shared_space_at(p).max(nearest_m));
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{LocalFrame, LonLat};
    use crate::zones::{Zone, ZoneKind, ZoneShape, ZoneSource, Zones};

    #[test]
    fn an_edge_touching_a_square_is_inside_only_where_it_is() {
        let frame = LocalFrame::new(LonLat::new(9.19, 45.46));
        let ll = |x: f64, y: f64| frame.unproject([x, y]);
        // A 20 m square at the origin; an edge from its corner 100 m east.
        let square = vec![
            ll(-20.0, -20.0),
            ll(0.0, -20.0),
            ll(0.0, 0.0),
            ll(-20.0, 0.0),
        ];
        let mut ring = square.clone();
        ring.push(square[0]);
        let zones = Zones {
            zones: vec![Zone {
                kind: ZoneKind::SharedSpace,
                name: None,
                shape: ZoneShape::Polygon(vec![ring]),
            }],
            source: ZoneSource::Request,
            report: None,
        };
        let projected = ProjectedZones::new(&zones, &frame);
        let p = measure(&projected, &[[0.0, 0.0], [100.0, 0.0]], 0.0).unwrap();
        assert_eq!(p.len(), MAX_PIECES);
        assert!((p[0] - 100.0 / 32.0).abs() < 1e-6, "{p:?}");
        assert!((p[15] - (100.0 - 100.0 / 32.0)).abs() < 1e-6, "{p:?}");
        let profiles = ExposureProfiles::from_profiles([Some(p), None]);
        let inner: f64 = profiles
            .stretches(0, 100.0, 0.0)
            .filter(|&(d, _)| d < 10.0)
            .map(|(_, m)| m)
            .sum();
        // Pieces of 6.25 m with midpoints at 3.1 and 9.4 m: 12.5 m within 10 m.
        assert!((inner - 12.5).abs() < 1e-9, "{inner}");
        assert_eq!(
            profiles.stretches(1, 50.0, 400.0).collect::<Vec<_>>(),
            [(400.0, 50.0)]
        );
        assert_eq!(profiles.gather([1, 0]).pieces(1).count(), MAX_PIECES);
        assert!(measure(&projected, &[[400.0, 0.0], [500.0, 0.0]], 400.0).is_none());
    }
}
