//! Fundamental diagram of the `paper` model with the Helbing-Johansson anisotropy against
//! Weidmann (1993), in the corridor of `presets::fd_corridor` (docs/simulation-validation.md).
//!
//! Tolerance 0.25 m/s: about the standard deviation of Weidmann's free walking speeds
//! (0.26 m/s), the spread of the data his curve is a fit to. The corridor is open; the box
//! x in [45, 55] m over t in [5, 25] s stays inside the crowd (checked: the measured density
//! is within 10 % of the initial one), and speeds are compared with Weidmann at the measured
//! density.

use shyway_sim::presets::fd_corridor;
use shyway_sim::{Limits, Outcome, run};

/// The anisotropy used for the validation (docs/simulation-validation.md).
const LAMBDA: f64 = 0.5;

/// Weidmann (1993): `v(rho) = 1.34 (1 - exp(-1.913 (1/rho - 1/5.4)))`, m/s.
fn weidmann(rho: f64) -> f64 {
    1.34 * (1.0 - (-1.913 * (1.0 / rho - 1.0 / 5.4)).exp())
}

/// The measurement box (x in [45, 55] m of the 3 m wide corridor) and window (t in [5, 25] s).
const BOX: (f64, f64) = (45.0, 55.0);
const WINDOW: (f64, f64) = (5.0, 25.0);
const WIDTH: f64 = 3.0;

/// The fundamental-diagram corridor at initial density `rho`, run to the end of the window.
fn fd_run(rho: f64, anisotropy: Option<f64>) -> Outcome {
    let mut s = fd_corridor(rho, 100.0, 1, 0.26, anisotropy);
    s.max_time_s = Some(WINDOW.1);
    run(&s, &Limits::unlimited()).expect("run")
}

/// (box density 1/m^2, mean speed m/s) of a run (`Outcome::box_density_speed`).
fn box_measure(out: &Outcome) -> (f64, f64) {
    out.box_density_speed(BOX, WIDTH, WINDOW)
        .expect("nobody in the box")
}

/// (box density 1/m^2, mean speed m/s) at initial density `rho`.
fn fd_point(rho: f64, anisotropy: Option<f64>) -> (f64, f64) {
    box_measure(&fd_run(rho, anisotropy))
}

#[test]
fn fundamental_diagram_is_weidmanns_with_anisotropy() {
    for rho in [0.5, 1.0, 1.5] {
        let (d, v) = fd_point(rho, Some(LAMBDA));
        assert!(
            (d - rho).abs() <= 0.1 * rho,
            "box density {d:.3} strays from the initial {rho}: not a steady state"
        );
        let w = weidmann(d);
        assert!(
            (v - w).abs() <= 0.25,
            "rho {d:.3}: speed {v:.3} m/s, Weidmann {w:.3} m/s"
        );
    }
}

/// Without the anisotropy (the study's model) the speed does not respond to density: at
/// 1.5 / m^2 it stays above the desired mean 1.34 m/s, 0.5 m/s above Weidmann. This is why the
/// validation needs the option; if it ever starts to hold, the documentation is out of date.
#[test]
fn study_model_does_not_slow_down_with_density() {
    let (d, v) = fd_point(1.5, None);
    assert!(v > weidmann(d) + 0.25, "rho {d:.3}: speed {v:.3} m/s");
}

/// Specific flow through the exit of `presets::bottleneck_validation` (1/(m s)): crossings of
/// the exit line within the preset's 200 s, without the first and last 10 %, exactly as
/// `examples/corridor.rs bottleneck --validation`.
fn bottleneck_flow(width: f64, seed: u64) -> f64 {
    let s = shyway_sim::presets::bottleneck_validation(150, width, seed, false);
    let out = run(&s, &Limits::unlimited()).expect("run");
    let crossed = out.metrics.section_crossings();
    assert!(
        crossed >= 100,
        "width {width} seed {seed}: only {crossed} crossed"
    );
    out.metrics.steady_specific_flow(width).expect("a flow")
}

/// Bottleneck flow against Seyfried et al. 2009 and Liddle et al. 2011: specific flows of about
/// 1.6-2.0 / (m s) for 0.8-1.2 m wide bottlenecks. The mean over seeds 1-3 must lie within
/// 0.1 / (m s) of that band, [1.5, 2.1]. Single runs are chaotic: force changes of 1e-6 m/s^2
/// move a single 0.8 m run by up to 0.1, and seeds 1-6 give 1.49-1.67 at 0.8 m, 1.76-1.84 at
/// 1.0 m and 1.85-1.90 at 1.2 m (docs/simulation-validation.md); the mean of seeds 1-3 is
/// 1.57 / 1.83 / 1.86. The nine runs go on parallel threads.
/// (Debug print with `--nocapture`.)
#[test]
fn bottleneck_flow_is_the_published_one() {
    let runs: Vec<(f64, u64)> = [0.8, 1.0, 1.2]
        .iter()
        .flat_map(|&b| (1..=3).map(move |seed| (b, seed)))
        .collect();
    let flows: Vec<f64> = std::thread::scope(|sc| {
        let hs: Vec<_> = runs
            .iter()
            .map(|&(b, seed)| sc.spawn(move || bottleneck_flow(b, seed)))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (k, b) in [0.8, 1.0, 1.2].iter().enumerate() {
        let f = &flows[3 * k..3 * k + 3];
        let mean = f.iter().sum::<f64>() / 3.0;
        println!("width {b}: seeds 1-3 {f:.3?}, mean {mean:.3}");
        assert!(
            (1.5..=2.1).contains(&mean),
            "width {b}: mean specific flow {mean:.3} / (m s) (seeds 1-3: {f:.3?})"
        );
    }
}

/// JuPedSim's (box density, speed) per model on the same corridor: the scenario of `fd_point`
/// (same agents, positions and desired speeds) as JSON, run by
/// `tests/reference/sim/jupedsim_corridor.py fd` in the same box and time window.
fn jupedsim_fd(rho: f64) -> Vec<(String, f64, f64)> {
    let dir = std::env::temp_dir().join(format!("shyway-sim-jupedsim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("fd_{rho}.json"));
    let s = fd_corridor(rho, 100.0, 1, 0.26, None);
    std::fs::write(&path, serde_json::to_vec(&s).unwrap()).unwrap();
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/reference/sim/jupedsim_corridor.py");
    let res = std::process::Command::new("python3")
        .arg(script)
        .args(["fd", path.to_str().unwrap(), "45", "55", "5", "25"])
        .output()
        .unwrap_or_else(|e| panic!("cannot run python3 (needed for the JuPedSim comparison): {e}"));
    let _ = std::fs::remove_file(&path);
    assert!(
        res.status.success(),
        "jupedsim_corridor.py failed (pip install -r tests/reference/requirements.txt):\n{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&res.stdout).expect("JSON from the script");
    v.as_array()
        .expect("one object per model")
        .iter()
        .map(|m| {
            (
                m["model"].as_str().unwrap().to_string(),
                m["density"].as_f64().unwrap(),
                m["speed"].as_f64().unwrap(),
            )
        })
        .collect()
}

/// The fundamental diagram against JuPedSim 1.4.2 (PyPI `jupedsim`, a C++ simulator) on the
/// same agents, run live. Two statements of docs/simulation-validation.md are checked:
///
/// * The study's model and JuPedSim's social force model (Helbing, Farkas & Vicsek 2000), both
///   social-force models without anisotropy, agree within 0.1 m/s at 0.5, 1.0 and 1.5 / m^2:
///   neither slows the crowd down. 0.1 m/s is well below Weidmann's own drop between 0.5 and
///   1.0 / m^2 (0.25 m/s), so a model (or a measurement) that slowed down like the data would
///   fail, while the two models' different repulsion laws (measured: 0.03-0.08 m/s apart) pass.
///   Both measure the same crowd: box densities within 10 % of each other.
/// * With the anisotropy, Shyway's speed is closer to Weidmann's than either JuPedSim model's
///   at 1.0 and 1.5 / m^2 (at 0.5 every model is near the free speed except the collision-free
///   speed model, whose start-lattice headways hold it at 0.73 m/s).
///
/// (Debug print with `--nocapture`.)
#[test]
fn fundamental_diagram_against_jupedsim() {
    for rho in [0.5, 1.0, 1.5] {
        let jps = jupedsim_fd(rho);
        let (d_study, v_study) = fd_point(rho, None);
        let (d_aniso, v_aniso) = fd_point(rho, Some(LAMBDA));
        println!(
            "rho {rho}: study {d_study:.3} / {v_study:.3}, anisotropy {d_aniso:.3} / {v_aniso:.3}, jupedsim {jps:.3?}"
        );
        let sfm = jps
            .iter()
            .find(|m| m.0 == "jupedsim SocialForceModel")
            .expect("the social force model");
        assert!(
            (sfm.1 - d_study).abs() <= 0.1 * d_study,
            "rho {rho}: JuPedSim box density {:.3}, Shyway {d_study:.3}: not the same crowd",
            sfm.1
        );
        assert!(
            (sfm.2 - v_study).abs() <= 0.1,
            "rho {rho}: JuPedSim SocialForceModel {:.3} m/s, Shyway study model {v_study:.3} m/s",
            sfm.2
        );
        if rho >= 1.0 {
            let err = (v_aniso - weidmann(d_aniso)).abs();
            for (name, d, v) in &jps {
                let jerr = (v - weidmann(*d)).abs();
                assert!(
                    err < jerr,
                    "rho {rho}: Shyway with anisotropy is {err:.3} m/s from Weidmann, {name} {jerr:.3}"
                );
            }
        }
    }
}

/// PedPy's measurements (classic density, mean speed, Voronoi density and speed) of a run, by
/// `tests/reference/sim/pedpy_fd.py` on its trajectories.
fn pedpy_measure(out: &Outcome, tag: &str) -> serde_json::Value {
    use std::fmt::Write;
    let dir = std::env::temp_dir().join(format!("shyway-sim-pedpy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("traj_{tag}.txt"));
    let mut text = String::new();
    for (id, a) in out.agents.iter().enumerate() {
        for (frame, p) in a.samples.iter().enumerate() {
            writeln!(text, "{id} {frame} {} {}", p[0], p[1]).unwrap();
        }
    }
    std::fs::write(&path, text).unwrap();
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/reference/sim/pedpy_fd.py");
    let fps = (1.0 / out.dt).to_string();
    let args = [-100.0, 200.0, WIDTH, BOX.0, BOX.1, WINDOW.0, WINDOW.1].map(|v| v.to_string());
    let res = std::process::Command::new("python3")
        .arg(script)
        .arg(&path)
        .arg(&fps)
        .args(&args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run python3 (needed for PedPy): {e}"));
    let _ = std::fs::remove_file(&path);
    assert!(
        res.status.success(),
        "pedpy_fd.py failed (pip install -r tests/reference/requirements.txt):\n{}",
        String::from_utf8_lossy(&res.stderr)
    );
    serde_json::from_slice(&res.stdout).expect("JSON from the script")
}

/// The fundamental diagram's measurement against PedPy (PyPI `pedpy`, the pedestrian-dynamics
/// analysis library of the JuPedSim group), run live on the validation runs' trajectories
/// (anisotropy 0.5) at 0.5, 1.0 and 1.5 / m^2:
///
/// * the box density above is PedPy's classic density (the same count: within 0.5 %, for the
///   boundary rule) and the box speed its mean speed within 0.02 m/s (a forward difference
///   here, PedPy's central one, on 0.1 s samples);
/// * PedPy's Voronoi method gives the same fundamental diagram within 3 % in density and
///   0.03 m/s in speed (a steady crowd, uniform across the box), and its speed too is within
///   the 0.25 m/s of Weidmann that `fundamental_diagram_is_weidmanns_with_anisotropy` asks.
///
/// Measured on 24 Dec 2026 (box / classic / Voronoi, density and speed): 0.502 / 0.502 / 0.501
/// and 1.235 / 1.237 / 1.238 at 0.5; 1.030 / 1.030 / 1.029 and 1.056 / 1.056 / 1.058 at 1.0;
/// 1.471 / 1.471 / 1.471 and 0.699 / 0.698 / 0.707 at 1.5.
///
/// (Debug print with `--nocapture`.)
#[test]
fn fundamental_diagram_measured_with_pedpy() {
    for rho in [0.5, 1.0, 1.5] {
        let out = fd_run(rho, Some(LAMBDA));
        let (d, v) = box_measure(&out);
        let p = pedpy_measure(&out, &rho.to_string());
        let f = |k: &str| p[k].as_f64().unwrap_or_else(|| panic!("{k} in {p}"));
        let (cd, cv, vd, vv) = (
            f("classic_density"),
            f("mean_speed"),
            f("voronoi_density"),
            f("voronoi_speed"),
        );
        println!(
            "rho {rho}: box {d:.3} / {v:.3}; PedPy classic {cd:.3} / {cv:.3}, Voronoi {vd:.3} / {vv:.3} (Weidmann at it {:.3})",
            weidmann(vd)
        );
        assert!(
            (cd - d).abs() <= 0.005 * d,
            "rho {rho}: PedPy classic density {cd:.4}, box {d:.4}"
        );
        assert!(
            (cv - v).abs() <= 0.02,
            "rho {rho}: PedPy mean speed {cv:.4}, box {v:.4}"
        );
        assert!(
            (vd - cd).abs() <= 0.03 * cd,
            "rho {rho}: Voronoi density {vd:.4}, classic {cd:.4}"
        );
        assert!(
            (vv - cv).abs() <= 0.03,
            "rho {rho}: Voronoi speed {vv:.4}, mean {cv:.4}"
        );
        assert!(
            (vv - weidmann(vd)).abs() <= 0.25,
            "rho {vd:.3}: Voronoi speed {vv:.3} m/s, Weidmann {:.3} m/s",
            weidmann(vd)
        );
    }
}
