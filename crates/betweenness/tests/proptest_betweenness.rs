//! Property tests: betweenness against a brute-force all-pairs reference on
//! random multigraphs, and the sampling scale against the exact values.

use proptest::prelude::*;
use shyway_betweenness::{Csr, betweenness, betweenness_from_sources, edge_betweenness};

/// Random multigraph with small positive integer lengths (many exact ties),
/// parallel edges and self-loops.
fn multigraph() -> impl Strategy<Value = (usize, Vec<(u32, u32, f64)>)> {
    (1usize..11).prop_flat_map(|n| {
        let edge = (0..n as u32, 0..n as u32, 1u32..5).prop_map(|(u, v, w)| (u, v, f64::from(w)));
        (Just(n), prop::collection::vec(edge, 0..45))
    })
}

/// Brute force: all-pairs distances and shortest-path counts over node pairs
/// (parallel edges collapsed to their minimum length), then
/// `sum_{s != t} sigma(s, u) sigma(v, t) / sigma(s, t)` for every tight pair
/// `(u, v)`, normalised and split over minimum-length keys like NetworkX.
fn reference(n: usize, edges: &[(u32, u32, f64)]) -> (Vec<f64>, Vec<f64>) {
    let inf = f64::INFINITY;
    let mut w = vec![vec![inf; n]; n];
    for &(u, v, l) in edges {
        if u != v {
            let x = &mut w[u as usize][v as usize];
            *x = x.min(l);
        }
    }
    let mut d = vec![vec![inf; n]; n];
    for (i, row) in d.iter_mut().enumerate() {
        row[i] = 0.0;
        for j in 0..n {
            row[j] = row[j].min(w[i][j]);
        }
    }
    for k in 0..n {
        for i in 0..n {
            for j in 0..n {
                let via = d[i][k] + d[k][j];
                if via < d[i][j] {
                    d[i][j] = via;
                }
            }
        }
    }
    // sigma[s][t]: number of shortest s-t paths, by increasing distance.
    let mut sigma = vec![vec![0.0f64; n]; n];
    for s in 0..n {
        let mut order: Vec<usize> = (0..n).filter(|&t| d[s][t].is_finite()).collect();
        order.sort_by(|&a, &b| d[s][a].total_cmp(&d[s][b]));
        sigma[s][s] = 1.0;
        for &t in &order {
            if t == s {
                continue;
            }
            sigma[s][t] = (0..n)
                .filter(|&u| u != t && d[s][u] + w[u][t] == d[s][t])
                .map(|u| sigma[s][u])
                .sum();
        }
    }
    let mut pair = vec![vec![0.0f64; n]; n];
    let mut node = vec![0.0f64; n];
    for s in 0..n {
        for t in 0..n {
            if s == t || !d[s][t].is_finite() {
                continue;
            }
            for u in 0..n {
                for v in 0..n {
                    if u != v && d[s][u] + w[u][v] + d[v][t] == d[s][t] {
                        pair[u][v] += sigma[s][u] * sigma[v][t] / sigma[s][t];
                    }
                }
                if u != s && u != t && d[s][u] + d[u][t] == d[s][t] {
                    node[u] += sigma[s][u] * sigma[u][t] / sigma[s][t];
                }
            }
        }
    }
    let escale = if n >= 2 {
        1.0 / (n * (n - 1)) as f64
    } else {
        1.0
    };
    let nscale = if n >= 3 {
        1.0 / ((n - 1) * (n - 2)) as f64
    } else {
        1.0
    };
    let edge_bc = edges
        .iter()
        .map(|&(u, v, l)| {
            let (u, v) = (u as usize, v as usize);
            if u == v || l != w[u][v] {
                return 0.0;
            }
            let keys = edges
                .iter()
                .filter(|&&(a, b, m)| a as usize == u && b as usize == v && m == l)
                .count();
            pair[u][v] * escale / keys as f64
        })
        .collect();
    (edge_bc, node.iter().map(|x| x * nscale).collect())
}

fn close(a: &[f64], b: &[f64]) -> Result<(), TestCaseError> {
    prop_assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        prop_assert!(
            (x - y).abs() <= 1e-12 + 1e-9 * y.abs(),
            "index {}: {} vs {}",
            i,
            x,
            y
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn matches_brute_force((n, edges) in multigraph()) {
        let g = Csr::from_edges(n, &edges).unwrap();
        let bc = betweenness(&g);
        let (edge_ref, node_ref) = reference(n, &edges);
        close(&bc.edges, &edge_ref)?;
        close(&bc.nodes, &node_ref)?;
    }

    #[test]
    fn sampled_scale_extrapolates_linearly((n, edges) in multigraph(), split in 0usize..11) {
        // Raw sums are additive over sources: k1 (n-1) b(S1) + k2 (n-1) b(S2)
        // = n (n-1) b(all) for a partition S1, S2 of the nodes.
        let g = Csr::from_edges(n, &edges).unwrap();
        let split = split.min(n);
        let s1: Vec<u32> = (0..split as u32).collect();
        let s2: Vec<u32> = (split as u32..n as u32).collect();
        let exact = edge_betweenness(&g);
        let b1 = betweenness_from_sources(&g, &s1).edges;
        let b2 = betweenness_from_sources(&g, &s2).edges;
        let combined: Vec<f64> = b1
            .iter()
            .zip(&b2)
            .map(|(x, y)| (x * s1.len() as f64 + y * s2.len() as f64) / n as f64)
            .collect();
        close(&combined, &exact)?;
    }
}

#[test]
fn node_ids_do_not_matter() {
    use shyway_betweenness::testgraph::{GridParams, shuffle_nodes, street_grid};
    let tg = street_grid(&GridParams::sized(15, 15), 21);
    let shuffled = shuffle_nodes(&tg, 4);
    let a = betweenness(&Csr::from_edges(tg.n, &tg.edges).unwrap());
    let b = betweenness(&Csr::from_edges(shuffled.n, &shuffled.edges).unwrap());
    // Edge ids are kept, so edge values must agree directly.
    close(&a.edges, &b.edges).unwrap();
    // Node values agree through the permutation, read off the edges' tails.
    for (e, &(u, _, _)) in tg.edges.iter().enumerate() {
        let pu = shuffled.edges[e].0;
        let (x, y) = (a.nodes[u as usize], b.nodes[pu as usize]);
        assert!(
            (x - y).abs() <= 1e-12 + 1e-9 * y.abs(),
            "node {u}: {x} vs {y}"
        );
    }
}
