//! Typed identifiers, so that an OSM id is never mistaken for a graph index.

use serde::{Deserialize, Serialize};
use std::fmt;

/// An OpenStreetMap node id, as users see it in responses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct OsmNodeId(pub i64);

/// An OpenStreetMap way id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct OsmWayId(pub i64);

/// Index of a node in a [`crate::StreetGraph`] (dense, `0..node_count`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct NodeIx(pub u32);

/// Index of a directed edge in a [`crate::StreetGraph`] (dense, `0..edge_count`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct EdgeIx(pub u32);

impl NodeIx {
    /// The index as `usize`, for slice access.
    pub fn ix(self) -> usize {
        self.0 as usize
    }
}

impl EdgeIx {
    /// The index as `usize`, for slice access.
    pub fn ix(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Display for OsmNodeId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

impl fmt::Display for OsmWayId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}
