//! Helpers shared by the cross-check tests and the `bench_vs_reference`
//! example: graph JSON, running the Python reference scripts, comparing.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{SystemTime, UNIX_EPOCH};

/// Absolute tolerance of the comparisons.
pub const ABS_TOL: f64 = 1e-12;
/// Relative tolerance of the comparisons.
pub const REL_TOL: f64 = 1e-9;

/// The workspace root (two levels above this crate).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Path of a script in `tests/reference/bc/`.
pub fn script(name: &str) -> PathBuf {
    repo_root().join("tests/reference/bc").join(name)
}

/// The Python interpreter: `$SHYWAY_PYTHON` or `python3`.
pub fn python() -> String {
    std::env::var("SHYWAY_PYTHON").unwrap_or_else(|_| "python3".to_owned())
}

/// A fresh, unique directory under the system temp dir.
pub fn temp_dir(tag: &str) -> PathBuf {
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let dir = std::env::temp_dir().join(format!("shyway-bc-{tag}-{}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

/// Writes `{"n", "edges", "sources"?}` as read by the reference scripts.
pub fn write_graph(path: &Path, n: usize, edges: &[(u32, u32, f64)], sources: Option<&[u32]>) {
    let mut doc = serde_json::json!({
        "n": n,
        "edges": edges.iter().map(|&(u, v, w)| serde_json::json!([u, v, w])).collect::<Vec<_>>(),
    });
    if let Some(s) = sources {
        doc["sources"] = serde_json::json!(s);
    }
    std::fs::write(path, serde_json::to_vec(&doc).expect("serialise")).expect("write graph json");
}

/// Reads `{"n", "edges": [[tail, head, length_m], ...]}` as written by
/// [`write_graph`] or `tests/reference/bc/osm_box_graph.py`.
pub fn read_graph(path: &Path) -> (usize, Vec<(u32, u32, f64)>) {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let doc: serde_json::Value = serde_json::from_str(&text).expect("graph json");
    let n = doc["n"].as_u64().expect("\"n\": node count") as usize;
    let edges = doc["edges"]
        .as_array()
        .expect("\"edges\": array")
        .iter()
        .map(|e| {
            let id = |i: usize| e[i].as_u64().expect("node id") as u32;
            (id(0), id(1), e[2].as_f64().expect("length"))
        })
        .collect();
    (n, edges)
}

/// Runs `python3 tests/reference/bc/<name> graph out [args]` and returns the
/// parsed output. Panics (so the calling test fails rather than skips) if
/// Python cannot be started or the script fails, e.g. because NetworkX or
/// networkit is not installed.
pub fn run_script(name: &str, graph: &Path, args: &[&str]) -> serde_json::Value {
    let out = graph.with_extension(format!("{}.out.json", name.trim_end_matches(".py")));
    let py = python();
    let result = Command::new(&py)
        .arg(script(name))
        .arg(graph)
        .arg(&out)
        .args(args)
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run `{py}` ({e}); the reference cross-check needs Python 3 with \
                 `pip install -r tests/reference/requirements-bc.txt`"
            )
        });
    assert!(
        result.status.success(),
        "{name} failed ({}):\n{}{}",
        result.status,
        String::from_utf8_lossy(&result.stdout),
        String::from_utf8_lossy(&result.stderr)
    );
    let text = std::fs::read_to_string(&out).expect("read reference output");
    serde_json::from_str(&text).expect("parse reference output")
}

/// A numeric array field of a reference output (`null` reads as NaN).
pub fn floats(doc: &serde_json::Value, key: &str) -> Vec<f64> {
    doc[key]
        .as_array()
        .unwrap_or_else(|| panic!("reference output has no array {key:?}"))
        .iter()
        .map(|x| {
            if x.is_null() {
                f64::NAN
            } else {
                x.as_f64().expect("number")
            }
        })
        .collect()
}

/// Largest absolute and relative deviation of `ours` from `theirs`, and the
/// number of entries outside `ABS_TOL + REL_TOL * |theirs|`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Deviation {
    pub max_abs: f64,
    pub max_rel: f64,
    pub violations: usize,
    pub first_violation: Option<usize>,
}

pub fn deviation(ours: &[f64], theirs: &[f64]) -> Deviation {
    assert_eq!(ours.len(), theirs.len(), "length mismatch");
    let mut d = Deviation::default();
    for (i, (&a, &b)) in ours.iter().zip(theirs).enumerate() {
        if a.is_nan() && b.is_nan() {
            continue;
        }
        let abs = (a - b).abs();
        let rel = if b != 0.0 {
            abs / b.abs()
        } else if abs == 0.0 {
            0.0
        } else {
            f64::INFINITY
        };
        d.max_abs = d.max_abs.max(abs);
        d.max_rel = d.max_rel.max(rel);
        let ok = (a.is_nan() && b.is_nan()) || abs <= ABS_TOL + REL_TOL * b.abs();
        if !ok {
            d.violations += 1;
            d.first_violation.get_or_insert(i);
        }
    }
    d
}

/// Asserts that every entry matches within tolerance, printing the deviation.
pub fn assert_matches(what: &str, ours: &[f64], theirs: &[f64]) -> Deviation {
    let d = deviation(ours, theirs);
    println!(
        "{what}: {} values, max abs dev {:.3e}, max rel dev {:.3e}",
        ours.len(),
        d.max_abs,
        d.max_rel
    );
    if let Some(i) = d.first_violation {
        panic!(
            "{what}: {} of {} values differ beyond abs {ABS_TOL:e} + rel {REL_TOL:e}; \
             first at index {i}: ours {} vs reference {}",
            d.violations,
            ours.len(),
            ours[i],
            theirs[i]
        );
    }
    d
}
