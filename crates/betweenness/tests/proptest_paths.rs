//! Property tests: Dijkstra against Bellman-Ford, and A* against Dijkstra
//! (as easbar/fast_paths does), on random multigraphs with parallel edges,
//! self-loops and zero-cost edges.

use proptest::prelude::*;
use shyway_betweenness::{Csr, astar, dijkstra};

/// Random multigraph: `n` nodes and edges with integer lengths (so that
/// path sums are exact and ties are frequent).
fn multigraph() -> impl Strategy<Value = (usize, Vec<(u32, u32, f64)>)> {
    (1usize..14).prop_flat_map(|n| {
        let edge = (0..n as u32, 0..n as u32, 0u32..25).prop_map(|(u, v, w)| (u, v, f64::from(w)));
        (Just(n), prop::collection::vec(edge, 0..60))
    })
}

/// All distances to `target` by Bellman-Ford on reversed edges.
fn distances_to(n: usize, edges: &[(u32, u32, f64)], target: u32) -> Vec<f64> {
    let mut d = vec![f64::INFINITY; n];
    d[target as usize] = 0.0;
    for _ in 0..n {
        for &(u, v, w) in edges {
            let nd = d[v as usize] + w;
            if nd < d[u as usize] {
                d[u as usize] = nd;
            }
        }
    }
    d
}

/// Checks that `path` is a walk from `s` to `t` whose cost is `cost`, and
/// that every edge on it is a cheapest one among its parallel edges.
fn check_path(g: &Csr, s: u32, t: u32, cost: f64, path: &[u32]) {
    let mut at = s;
    let mut sum = 0.0;
    for &e in path {
        let (u, v, w) = g.edge(e);
        assert_eq!(u, at, "path is not connected");
        let cheapest = g
            .out_edges(u)
            .filter(|o| o.target == v)
            .map(|o| o.length)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(
            w, cheapest,
            "edge {e} is not the cheaper of its parallel edges"
        );
        sum += w;
        at = v;
    }
    assert_eq!(at, t, "path does not end at the target");
    assert_eq!(sum, cost, "path cost differs from the returned cost");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn dijkstra_matches_bellman_ford((n, edges) in multigraph(), s in 0u32..14, t in 0u32..14) {
        let (s, t) = (s % n as u32, t % n as u32);
        let g = Csr::from_edges(n, &edges).unwrap();
        let reference = distances_to(n, &edges, t)[s as usize];
        match dijkstra(&g, s, t, |e| g.length(e)) {
            Some((cost, path)) => {
                prop_assert_eq!(cost, reference);
                check_path(&g, s, t, cost, &path);
            }
            None => prop_assert!(reference.is_infinite()),
        }
    }

    #[test]
    fn astar_matches_dijkstra(
        (n, edges) in multigraph(),
        s in 0u32..14,
        t in 0u32..14,
        alpha in 0.0f64..=1.0,
        factors in prop::collection::vec(0.0f64..=1.0, 14),
    ) {
        let (s, t) = (s % n as u32, t % n as u32);
        let g = Csr::from_edges(n, &edges).unwrap();
        let expected = dijkstra(&g, s, t, |e| g.length(e)).map(|(c, _)| c);
        let to_t = distances_to(n, &edges, t);
        // Zero, consistent (scaled exact) and merely admissible (per-node
        // random fraction, inconsistent) heuristics; +inf where unreachable.
        let heuristics: [Box<dyn Fn(u32) -> f64>; 3] = [
            Box::new(|_| 0.0),
            Box::new(|v| to_t[v as usize] * alpha),
            Box::new(|v| {
                let d = to_t[v as usize];
                if d.is_finite() { d * factors[v as usize] } else { d }
            }),
        ];
        for h in &heuristics {
            let got = astar(&g, s, t, |e| g.length(e), h);
            prop_assert_eq!(got.as_ref().map(|(c, _)| *c), expected);
            if let Some((cost, path)) = got {
                check_path(&g, s, t, cost, &path);
            }
        }
    }

    #[test]
    fn astar_with_straight_line_heuristic_matches_dijkstra(
        pts in prop::collection::vec((0.0f64..1000.0, 0.0f64..1000.0), 2..25),
        raw in prop::collection::vec((0usize..25, 0usize..25, 1.0f64..2.0), 0..80),
        s in 0usize..25,
        t in 0usize..25,
    ) {
        // Lengths >= straight-line distance, so the Euclidean heuristic is
        // consistent: float lengths, as on real streets.
        let n = pts.len();
        let dist = |a: usize, b: usize| (pts[a].0 - pts[b].0).hypot(pts[a].1 - pts[b].1);
        let edges: Vec<(u32, u32, f64)> = raw
            .iter()
            .map(|&(u, v, f)| (u % n, v % n, f))
            .map(|(u, v, f)| (u as u32, v as u32, dist(u, v) * f))
            .collect();
        let (s, t) = (s % n, t % n);
        let g = Csr::from_edges(n, &edges).unwrap();
        let d = dijkstra(&g, s as u32, t as u32, |e| g.length(e));
        let a = astar(&g, s as u32, t as u32, |e| g.length(e), |v| dist(v as usize, t));
        match (d, a) {
            (None, None) => {}
            (Some((dc, _)), Some((ac, path))) => {
                prop_assert!((dc - ac).abs() <= 1e-9 * dc.max(1.0), "{} vs {}", dc, ac);
                let sum: f64 = path.iter().map(|&e| g.length(e)).sum();
                prop_assert!((sum - ac).abs() <= 1e-9 * ac.max(1.0));
            }
            (d, a) => prop_assert!(false, "dijkstra {:?} vs astar {:?}", d, a),
        }
    }

    #[test]
    fn custom_weights_and_blocked_edges(
        (n, edges) in multigraph(),
        s in 0u32..14,
        t in 0u32..14,
        blocked in prop::collection::vec(any::<bool>(), 60),
    ) {
        let (s, t) = (s % n as u32, t % n as u32);
        let g = Csr::from_edges(n, &edges).unwrap();
        // Blocked edges cost +inf; others cost 1 + length (seconds, say).
        let weight = |e: u32| if blocked[e as usize] { f64::INFINITY } else { 1.0 + g.length(e) };
        let kept: Vec<(u32, u32, f64)> = edges
            .iter()
            .enumerate()
            .filter(|&(i, _)| !blocked[i])
            .map(|(_, &(u, v, w))| (u, v, 1.0 + w))
            .collect();
        let reference = distances_to(n, &kept, t)[s as usize];
        let got = dijkstra(&g, s, t, weight);
        prop_assert_eq!(got.as_ref().map(|(c, _)| *c), reference.is_finite().then_some(reference));
        if let Some((_, path)) = got {
            prop_assert!(path.iter().all(|&e| !blocked[e as usize]));
        }
        let a = astar(&g, s, t, weight, |_| 0.0).map(|(c, _)| c);
        prop_assert_eq!(a, reference.is_finite().then_some(reference));
    }
}
