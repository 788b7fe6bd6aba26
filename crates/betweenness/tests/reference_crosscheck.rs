//! Cross-check against NetworkX and networkit, run through
//! `tests/reference/bc/*.py` with `python3` (or `$SHYWAY_PYTHON`).
//!
//! These tests FAIL (they do not skip) when Python, NetworkX or networkit is
//! missing: install them with `pip install -r tests/reference/requirements-bc.txt`.
//! Run with `--nocapture` to see the measured deviations.

mod common;

use common::{assert_matches, floats, run_script, temp_dir, write_graph};
use shyway_betweenness::testgraph::{GridParams, street_grid};
use shyway_betweenness::{Csr, betweenness, betweenness_from_sources, sample_sources};

struct Case {
    name: &'static str,
    n: usize,
    edges: Vec<(u32, u32, f64)>,
}

/// Appends a hand-made gadget attached to node `at`: a triple of parallel
/// edges (two of equal minimum length, one longer), a two-way street, a
/// one-way street and a "decimal" near-tie (0.1 + 0.2 != 0.3 in f64, so only
/// one of the two routes is shortest — for NetworkX too).
fn add_gadget(n: &mut usize, edges: &mut Vec<(u32, u32, f64)>, at: u32) {
    let a = *n as u32;
    let (b, c) = (a + 1, a + 2);
    *n += 3;
    edges.extend([
        (at, a, 40.0),
        (at, a, 40.0),
        (at, a, 55.0),
        (a, at, 40.0),
        (a, b, 0.1),
        (b, c, 0.2),
        (a, c, 0.3),
        (c, at, 70.0),
        (b, a, 0.1),
    ]);
}

fn cases() -> Vec<Case> {
    // Many exact ties: lengths rounded up to 10 m, more parallel edges.
    let tie = GridParams {
        rows: 16,
        cols: 16,
        quantum_m: Some(10.0),
        parallel_fraction: 0.1,
        self_loop_fraction: 0.03,
        ..GridParams::default()
    };
    let g = street_grid(&tie, 11);
    let (mut n, mut edges) = (g.n, g.edges);
    add_gadget(&mut n, &mut edges, 17);
    let tie_case = Case {
        name: "tie-heavy 16x16 grid, 10 m quantum",
        n,
        edges,
    };

    // Realistic unrounded lengths, one-way streets, some parallel edges.
    let real = street_grid(
        &GridParams {
            parallel_fraction: 0.06,
            ..GridParams::sized(17, 17)
        },
        12,
    );
    let real_case = Case {
        name: "perturbed 17x17 grid, float lengths",
        n: real.n,
        edges: real.edges,
    };

    // Zero-length edges (which NetworkX handles with settled-node ties),
    // exercising the exact NetworkX heap-order emulation.
    let z = street_grid(
        &GridParams {
            quantum_m: Some(20.0),
            ..GridParams::sized(10, 10)
        },
        13,
    );
    let mut edges = z.edges;
    let m = edges.len();
    for i in (0..m).step_by(7) {
        let (u, v, _) = edges[i];
        if u != v {
            edges.push((u, v, 0.0));
            if i % 2 == 0 {
                edges.push((v, u, 0.0));
            }
        }
    }
    let zero_case = Case {
        name: "10x10 grid with zero-length edges",
        n: z.n,
        edges,
    };
    // A real street graph: 1.2 km box around Milan's Duomo, made by
    // tests/reference/bc/osm_box_graph.py (map data (c) OpenStreetMap
    // contributors, ODbL 1.0).
    let (n, edges) =
        common::read_graph(&common::repo_root().join("tests/reference/bc/milan_duomo_1200m.json"));
    let milan_case = Case {
        name: "Milan Duomo 1.2 km box (OSM)",
        n,
        edges,
    };
    // One node of a jittered grid mapped twice (two map nodes at one point):
    // a single zero-length two-way street, which the sweeps handle.
    let d = street_grid(&GridParams::sized(14, 14), 21);
    let (y, x) = (90u32, d.n as u32);
    let mut edges = d.edges;
    for (k, e) in edges.iter_mut().enumerate() {
        if k % 2 == 0 && e.0 == y {
            e.0 = x;
        } else if k % 2 == 0 && e.1 == y {
            e.1 = x;
        }
    }
    edges.extend([(x, y, 0.0), (y, x, 0.0)]);
    let doubled_case = Case {
        name: "14x14 grid with one node mapped twice (one zero-length street)",
        n: d.n + 1,
        edges,
    };
    vec![tie_case, real_case, zero_case, milan_case, doubled_case]
}

fn has_zero_length(c: &Case) -> bool {
    c.edges.iter().any(|&(u, v, w)| w == 0.0 && u != v)
}

#[test]
fn cases_contain_what_they_claim() {
    let cs = cases();
    let tie = &cs[0];
    let mut pairs = std::collections::HashMap::<(u32, u32), Vec<f64>>::new();
    for &(u, v, w) in &tie.edges {
        pairs.entry((u, v)).or_default().push(w);
    }
    let parallel: Vec<&Vec<f64>> = pairs.values().filter(|ws| ws.len() > 1).collect();
    assert!(parallel.iter().any(|ws| ws.iter().all(|&w| w == ws[0])));
    assert!(parallel.iter().any(|ws| ws.iter().any(|&w| w != ws[0])));
    let one_way = pairs
        .keys()
        .filter(|(u, v)| u != v && !pairs.contains_key(&(*v, *u)))
        .count();
    assert!(one_way > 50, "one-way streets: {one_way}");
    assert!(tie.edges.iter().any(|&(u, v, _)| u == v), "self-loops");
    assert!((250..400).contains(&tie.n));
    assert!(has_zero_length(&cs[2]));
    let zero: Vec<_> = cs[4].edges.iter().filter(|e| e.2 == 0.0).collect();
    assert_eq!(zero.len(), 2);
    assert!(
        cs[4]
            .edges
            .iter()
            .filter(|e| e.0 == 196 || e.1 == 196)
            .count()
            > 2
    );
}

#[test]
fn matches_networkx_exact() {
    let dir = temp_dir("nx");
    for (i, c) in cases().iter().enumerate() {
        let g = Csr::from_edges(c.n, &c.edges).unwrap();
        let ours = betweenness(&g);
        let path = dir.join(format!("case{i}.json"));
        write_graph(&path, c.n, &c.edges, None);
        let nx = run_script("networkx_bc.py", &path, &[]);
        println!(
            "[{}] n={} m={} networkx {} ({:.2} s edges, {:.2} s nodes)",
            c.name,
            c.n,
            c.edges.len(),
            nx["networkx"],
            nx["edge_seconds"].as_f64().unwrap_or(f64::NAN),
            nx["node_seconds"].as_f64().unwrap_or(f64::NAN),
        );
        assert_matches(
            &format!("[{}] edge bc vs networkx", c.name),
            &ours.edges,
            &floats(&nx, "edge_bc"),
        );
        assert_matches(
            &format!("[{}] node bc vs networkx", c.name),
            &ours.nodes,
            &floats(&nx, "node_bc"),
        );
        // Sanity: the comparison is not vacuous.
        assert!(ours.edges.iter().filter(|&&b| b > 0.0).count() > c.edges.len() / 2);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn matches_networkx_with_sampled_sources() {
    let dir = temp_dir("nx-k");
    let c = &cases()[0];
    let g = Csr::from_edges(c.n, &c.edges).unwrap();
    for (k, seed) in [(1, 3), (40, 4)] {
        let sources = sample_sources(c.n, k, seed);
        let ours = betweenness_from_sources(&g, &sources);
        let path = dir.join(format!("k{k}.json"));
        write_graph(&path, c.n, &c.edges, Some(&sources));
        let nx = run_script("networkx_bc.py", &path, &[]);
        assert_matches(
            &format!("[{} k={k}] edge bc vs networkx", c.name),
            &ours.edges,
            &floats(&nx, "edge_bc"),
        );
        let nx_nodes = floats(&nx, "node_bc");
        if k == 1 {
            // NetworkX gives NaN to the single source node (0/0); so do we.
            let s = sources[0] as usize;
            assert!(ours.nodes[s].is_nan() && nx_nodes[s].is_nan());
            let strip = |v: &[f64]| {
                v.iter()
                    .enumerate()
                    .filter(|&(i, _)| i != s)
                    .map(|(_, &x)| x)
                    .collect::<Vec<_>>()
            };
            assert_matches(
                &format!("[{} k={k}] node bc vs networkx", c.name),
                &strip(&ours.nodes),
                &strip(&nx_nodes),
            );
        } else {
            assert_matches(
                &format!("[{} k={k}] node bc vs networkx", c.name),
                &ours.nodes,
                &nx_nodes,
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn matches_networkit() {
    let dir = temp_dir("nk");
    for (i, c) in cases().iter().enumerate() {
        if has_zero_length(c) {
            // networkit treats ties that reach settled nodes in its own heap
            // order, which differs from NetworkX's; only positive lengths.
            continue;
        }
        let g = Csr::from_edges(c.n, &c.edges).unwrap();
        let ours = betweenness(&g);
        let path = dir.join(format!("case{i}.json"));
        write_graph(&path, c.n, &c.edges, None);
        let nk = run_script("networkit_bc.py", &path, &[]);
        println!(
            "[{}] networkit {} on {} threads",
            c.name, nk["networkit"], nk["threads"]
        );
        assert_matches(
            &format!("[{}] edge bc vs networkit", c.name),
            &ours.edges,
            &floats(&nk, "edge_bc"),
        );
        assert_matches(
            &format!("[{}] node bc vs networkit", c.name),
            &ours.nodes,
            &floats(&nk, "node_bc"),
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
