//! Sources that need no search of their own.
//!
//! A node `v` with a single out-neighbour `u` reaches everything through `u`:
//! its shortest paths are `v -> u` followed by `u`'s shortest paths (with
//! positive lengths no shortest path from `u` comes back through `v`, since
//! `v` only leads back to `u`). So Brandes from `v` is Brandes from `u` with
//! other target weights, plus the counts on the arc `v -> u`. On street
//! networks a quarter of the nodes are like this (dead ends, one-way streets).
//!
//! Such nodes form trees hanging from a *root*, a node with a search of its
//! own; one weighted search from the root gives the dependencies of its whole
//! tree (see `Scratch::run_group` in `bc.rs` for the arithmetic). A directed
//! cycle of such nodes has no root; one of its nodes is made the root.

/// The fold trees of a graph, one group per root.
#[derive(Debug)]
pub(crate) struct Folding {
    /// Group `i` is `members[off[i]..off[i + 1]]`.
    pub off: Vec<u32>,
    /// Per group: the root first, then the other members top-down (every
    /// member after its parent).
    pub members: Vec<u32>,
    /// Per member: position of its parent within its group (`0` is the
    /// root); unused for roots.
    pub parent: Vec<u32>,
    /// Per member: number of arcs between it and its root.
    pub depth: Vec<u32>,
    /// Per member: number of members in its subtree, itself included.
    pub sub: Vec<u32>,
    /// Per member: pair id of its arc to its parent; unused for roots.
    pub chain_pair: Vec<u32>,
}

const NONE: u32 = u32::MAX;

impl Folding {
    /// Builds the fold trees of a graph of `n` nodes; `single_out(v)` is
    /// `Some((head, pair_id))` if `v` has exactly one out-neighbour, `head`,
    /// reached by the node pair `pair_id`.
    pub fn new(n: usize, single_out: impl Fn(u32) -> Option<(u32, u32)>) -> Self {
        let mut parent = vec![NONE; n];
        let mut pair = vec![NONE; n];
        for v in 0..n as u32 {
            if let Some((head, p)) = single_out(v) {
                parent[v as usize] = head;
                pair[v as usize] = p;
            }
        }
        // Break cycles of single-out nodes: walk each parent chain once; a
        // walk that meets itself has found a cycle, whose meeting node
        // becomes a root.
        let mut state = vec![0u8; n]; // 0 unseen, 1 on the current walk, 2 done
        let mut walk = Vec::new();
        for v in 0..n {
            let mut x = v;
            loop {
                match state[x] {
                    2 => break,
                    1 => {
                        parent[x] = NONE;
                        break;
                    }
                    _ => {}
                }
                state[x] = 1;
                walk.push(x);
                match parent[x] {
                    NONE => break,
                    p => x = p as usize,
                }
            }
            for &y in &walk {
                state[y] = 2;
            }
            walk.clear();
        }
        // Children lists (counting sort by parent).
        let mut child_off = vec![0u32; n + 1];
        for &p in &parent {
            if p != NONE {
                child_off[p as usize + 1] += 1;
            }
        }
        for v in 0..n {
            child_off[v + 1] += child_off[v];
        }
        let mut fill = child_off[..n].to_vec();
        let mut children = vec![0u32; child_off[n] as usize];
        for (v, &p) in parent.iter().enumerate() {
            if p != NONE {
                children[fill[p as usize] as usize] = v as u32;
                fill[p as usize] += 1;
            }
        }
        // Groups top-down, breadth-first from each root.
        let mut f = Folding {
            off: vec![0],
            members: Vec::with_capacity(n),
            parent: Vec::with_capacity(n),
            depth: Vec::with_capacity(n),
            sub: Vec::with_capacity(n),
            chain_pair: Vec::with_capacity(n),
        };
        let roots = (0..n).filter(|&v| parent[v] == NONE);
        for root in roots {
            let start = f.members.len();
            f.members.push(root as u32);
            f.parent.push(0);
            f.depth.push(0);
            f.chain_pair.push(NONE);
            let mut head = start;
            while head < f.members.len() {
                let x = f.members[head] as usize;
                let depth = f.depth[head] + 1;
                for &c in &children[child_off[x] as usize..child_off[x + 1] as usize] {
                    f.members.push(c);
                    f.parent.push((head - start) as u32);
                    f.depth.push(depth);
                    f.chain_pair.push(pair[c as usize]);
                }
                head += 1;
            }
            let end = f.members.len();
            f.sub.resize(end, 1);
            for k in (start + 1..end).rev() {
                let p = start + f.parent[k] as usize;
                f.sub[p] += f.sub[k];
            }
            f.off.push(end as u32);
        }
        debug_assert_eq!(f.members.len(), n);
        f
    }

    /// Number of groups (roots).
    pub fn groups(&self) -> usize {
        self.off.len() - 1
    }

    /// Member positions `off[i]..off[i + 1]` of group `i`.
    pub fn range(&self, i: usize) -> std::ops::Range<usize> {
        self.off[i] as usize..self.off[i + 1] as usize
    }

    /// Group `i`: the position of its root (member `k`'s per-member data is
    /// at `base + k`) and its members, root first.
    pub fn group(&self, i: usize) -> (usize, &[u32]) {
        let range = self.range(i);
        (range.start, &self.members[range])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains_trees_and_cycles() {
        // 0 -> 1 -> 2 (2 has two out-neighbours), 3 -> 1, and the one-way
        // ring 4 -> 5 -> 6 -> 4.
        let out: Vec<Option<(u32, u32)>> = vec![
            Some((1, 10)),
            Some((2, 11)),
            None,
            Some((1, 13)),
            Some((5, 14)),
            Some((6, 15)),
            Some((4, 16)),
        ];
        let f = Folding::new(out.len(), |v| out[v as usize]);
        assert_eq!(f.groups(), 2);
        let g0 = &f.members[f.range(0)];
        assert_eq!(g0, &[2, 1, 0, 3]);
        assert_eq!(&f.depth[f.range(0)], &[0, 1, 2, 2]);
        assert_eq!(&f.sub[f.range(0)], &[4, 3, 1, 1]);
        assert_eq!(&f.chain_pair[f.range(0)][1..], &[11, 10, 13]);
        // The ring is cut at the node where the first walk met itself.
        let g1 = &f.members[f.range(1)];
        assert_eq!(g1, &[4, 6, 5]);
        assert_eq!(&f.sub[f.range(1)], &[3, 2, 1]);
    }
}
