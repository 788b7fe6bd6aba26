//! Compact directed multigraph in compressed-sparse-row form.

/// Why [`Csr::from_edges`] rejected its input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CsrError {
    /// Node ids are `u32` and `u32::MAX` is reserved, so at most `u32::MAX` nodes.
    #[error("graph has {0} nodes; at most {max} are supported (u32 node ids)", max = u32::MAX)]
    TooManyNodes(usize),
    /// Edge ids are `u32` and `u32::MAX` is reserved, so at most `u32::MAX` edges.
    #[error("graph has {0} edges; at most {max} are supported (u32 edge ids)", max = u32::MAX)]
    TooManyEdges(usize),
    /// An edge endpoint is not a node id in `0..n`.
    #[error("edge {edge} refers to node {node}, but the graph has only {n} nodes")]
    NodeOutOfRange {
        /// Index of the offending edge in the input slice (its edge id).
        edge: usize,
        /// The endpoint that is out of range.
        node: u32,
        /// Number of nodes of the graph.
        n: usize,
    },
    /// An edge length is negative, NaN or infinite.
    #[error("edge {edge} has length {length} m; lengths must be finite and >= 0")]
    InvalidLength {
        /// Index of the offending edge in the input slice (its edge id).
        edge: usize,
        /// The rejected length in metres.
        length: f64,
    },
}

/// One outgoing edge as seen from its tail node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutEdge {
    /// Edge id (index in the slice given to [`Csr::from_edges`]).
    pub id: u32,
    /// Head node of the edge.
    pub target: u32,
    /// Length of the edge in metres.
    pub length: f64,
}

/// A compact directed multigraph: `u32` node ids `0..n`, `u32` edge ids `0..m`
/// and one length in metres per edge.
///
/// Parallel edges and self-loops are allowed. Out-edges of every node are
/// stored contiguously (compressed sparse row), ordered by edge id.
///
/// ```
/// use shyway_betweenness::Csr;
/// // 0 -> 1 (120 m), 1 -> 0 (120 m), and a parallel, longer 0 -> 1 (150 m).
/// let g = Csr::from_edges(2, &[(0, 1, 120.0), (1, 0, 120.0), (0, 1, 150.0)]).unwrap();
/// assert_eq!(g.node_count(), 2);
/// assert_eq!(g.edge_count(), 3);
/// let out: Vec<u32> = g.out_edges(0).map(|e| e.id).collect();
/// assert_eq!(out, vec![0, 2]);
/// assert!(Csr::from_edges(2, &[(0, 2, 1.0)]).is_err());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Csr {
    /// `offsets[v]..offsets[v + 1]` is the range of `v`'s out-edges; length `n + 1`.
    offsets: Vec<u32>,
    /// Head node of each out-edge, in CSR order.
    targets: Vec<u32>,
    /// Length in metres of each out-edge, in CSR order.
    weights: Vec<f64>,
    /// Edge id of each out-edge, in CSR order.
    edge_ids: Vec<u32>,
    /// Tail node by edge id.
    tails: Vec<u32>,
    /// Head node by edge id.
    heads: Vec<u32>,
    /// Length in metres by edge id.
    lengths: Vec<f64>,
}

impl Csr {
    /// Bytes held on the heap by the graph's arrays (at their capacity).
    pub fn heap_bytes(&self) -> usize {
        4 * (self.offsets.capacity()
            + self.targets.capacity()
            + self.edge_ids.capacity()
            + self.tails.capacity()
            + self.heads.capacity())
            + 8 * (self.weights.capacity() + self.lengths.capacity())
    }

    /// Builds the graph from `(tail, head, length_m)` triples; the edge id of
    /// each edge is its index in `edges`.
    ///
    /// Lengths are in metres and must be finite and `>= 0` (`-0.0` is stored
    /// as `0.0`).
    ///
    /// # Errors
    /// [`CsrError`] if `n` or `edges.len()` do not fit `u32` ids, an endpoint
    /// is not in `0..n`, or a length is negative, NaN or infinite.
    pub fn from_edges(n: usize, edges: &[(u32, u32, f64)]) -> Result<Self, CsrError> {
        if n >= u32::MAX as usize {
            return Err(CsrError::TooManyNodes(n));
        }
        let m = edges.len();
        if m >= u32::MAX as usize {
            return Err(CsrError::TooManyEdges(m));
        }
        let mut tails = Vec::with_capacity(m);
        let mut heads = Vec::with_capacity(m);
        let mut lengths = Vec::with_capacity(m);
        let mut offsets = vec![0u32; n + 1];
        for (i, &(u, v, w)) in edges.iter().enumerate() {
            for node in [u, v] {
                if node as usize >= n {
                    return Err(CsrError::NodeOutOfRange { edge: i, node, n });
                }
            }
            if !(w.is_finite() && w >= 0.0) {
                return Err(CsrError::InvalidLength { edge: i, length: w });
            }
            tails.push(u);
            heads.push(v);
            // `+ 0.0` turns -0.0 into +0.0 so that bit patterns order like values.
            lengths.push(w + 0.0);
            offsets[u as usize + 1] += 1;
        }
        for v in 0..n {
            offsets[v + 1] += offsets[v];
        }
        let mut fill: Vec<u32> = offsets[..n].to_vec();
        let mut targets = vec![0u32; m];
        let mut weights = vec![0f64; m];
        let mut edge_ids = vec![0u32; m];
        for e in 0..m {
            let slot = &mut fill[tails[e] as usize];
            let pos = *slot as usize;
            *slot += 1;
            targets[pos] = heads[e];
            weights[pos] = lengths[e];
            edge_ids[pos] = e as u32;
        }
        Ok(Self {
            offsets,
            targets,
            weights,
            edge_ids,
            tails,
            heads,
            lengths,
        })
    }

    /// Number of nodes `n`.
    pub fn node_count(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Number of edges `m`.
    pub fn edge_count(&self) -> usize {
        self.tails.len()
    }

    /// `(tail, head, length_m)` of edge `e`.
    ///
    /// # Panics
    /// If `e >= edge_count()`.
    pub fn edge(&self, e: u32) -> (u32, u32, f64) {
        let e = e as usize;
        (self.tails[e], self.heads[e], self.lengths[e])
    }

    /// Length in metres of edge `e`.
    ///
    /// # Panics
    /// If `e >= edge_count()`.
    pub fn length(&self, e: u32) -> f64 {
        self.lengths[e as usize]
    }

    /// Edge lengths in metres, indexed by edge id.
    pub fn lengths(&self) -> &[f64] {
        &self.lengths
    }

    /// Out-degree of `v` (parallel edges and self-loops counted).
    ///
    /// # Panics
    /// If `v >= node_count()`.
    pub fn out_degree(&self, v: u32) -> usize {
        let v = v as usize;
        (self.offsets[v + 1] - self.offsets[v]) as usize
    }

    /// Out-edges of `v` in edge-id order.
    ///
    /// # Panics
    /// If `v >= node_count()`.
    pub fn out_edges(&self, v: u32) -> impl ExactSizeIterator<Item = OutEdge> + '_ {
        let range = self.out_range(v);
        self.edge_ids[range.clone()]
            .iter()
            .zip(&self.targets[range.clone()])
            .zip(&self.weights[range])
            .map(|((&id, &target), &length)| OutEdge { id, target, length })
    }

    /// CSR offsets: `offsets()[v]..offsets()[v + 1]` indexes `v`'s out-edges
    /// in [`targets`](Self::targets), [`weights`](Self::weights) and
    /// [`edge_ids`](Self::edge_ids).
    pub fn offsets(&self) -> &[u32] {
        &self.offsets
    }

    /// Head node of each out-edge, in CSR order.
    pub fn targets(&self) -> &[u32] {
        &self.targets
    }

    /// Length in metres of each out-edge, in CSR order.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Edge id of each out-edge, in CSR order.
    pub fn edge_ids(&self) -> &[u32] {
        &self.edge_ids
    }

    pub(crate) fn out_range(&self, v: u32) -> std::ops::Range<usize> {
        let v = v as usize;
        self.offsets[v] as usize..self.offsets[v + 1] as usize
    }

    pub(crate) fn tails(&self) -> &[u32] {
        &self.tails
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builds_csr_in_edge_id_order() {
        let g = Csr::from_edges(3, &[(2, 0, 1.0), (0, 1, 2.0), (2, 1, 3.0), (0, 1, 4.0)]).unwrap();
        assert_eq!(g.offsets(), &[0, 2, 2, 4]);
        assert_eq!(g.edge_ids(), &[1, 3, 0, 2]);
        assert_eq!(g.targets(), &[1, 1, 0, 1]);
        assert_eq!(g.weights(), &[2.0, 4.0, 1.0, 3.0]);
        assert_eq!(g.edge(2), (2, 1, 3.0));
        assert_eq!(g.out_degree(1), 0);
    }

    #[test]
    fn rejects_bad_input() {
        assert_eq!(
            Csr::from_edges(2, &[(0, 1, 1.0), (1, 5, 1.0)]),
            Err(CsrError::NodeOutOfRange {
                edge: 1,
                node: 5,
                n: 2
            })
        );
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            let err = Csr::from_edges(2, &[(0, 1, bad)]).unwrap_err();
            assert!(matches!(err, CsrError::InvalidLength { edge: 0, .. }));
        }
        let g = Csr::from_edges(2, &[(0, 1, -0.0)]).unwrap();
        assert_eq!(g.length(0).to_bits(), 0.0f64.to_bits());
        assert!(Csr::from_edges(0, &[]).unwrap().edge_count() == 0);
    }
}
