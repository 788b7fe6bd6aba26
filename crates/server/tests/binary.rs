//! Starts the real `shyway` binary on port 0 and talks to it over loopback.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

struct Service {
    child: Child,
    base: String,
}

impl Service {
    fn start(args: &[&str]) -> Service {
        let mut child = Command::new(env!("CARGO_BIN_EXE_shyway"))
            .arg("serve")
            .args(["--listen", "127.0.0.1:0"])
            .args(args)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("binary starts");
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if let Some(url) = line.strip_prefix("shyway listening on ") {
                    let _ = tx.send(url.to_string());
                }
            }
        });
        let base = rx
            .recv_timeout(Duration::from_secs(120))
            .expect("service announces its address");
        Service { child, base }
    }

    fn get_json(&self, path: &str) -> (u16, serde_json::Value) {
        let url = format!("{}{path}", self.base);
        match ureq::get(&url).timeout(Duration::from_secs(30)).call() {
            Ok(r) => (r.status(), r.into_json().unwrap()),
            Err(ureq::Error::Status(code, r)) => (code, r.into_json().unwrap()),
            Err(e) => panic!("{url}: {e}"),
        }
    }

    /// Sends SIGTERM and waits for a clean exit.
    fn stop(mut self) -> std::process::ExitStatus {
        let pid = self.child.id().to_string();
        Command::new("kill").args(["-TERM", &pid]).status().unwrap();
        let t0 = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(20),
                "no exit after SIGTERM"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Service {
    fn drop(&mut self) {
        let _ = self.child.kill();
    }
}

#[test]
fn serves_health_on_the_embedded_default_city_and_stops_on_sigterm() {
    let svc = Service::start(&[]);
    let (status, body) = svc.get_json("/health");
    assert_eq!(status, 200);
    assert_eq!(body["status"], "ok");
    assert_eq!(body["city"], "Milan");
    let nodes = body["graphs"]["type1"]["nodes"].as_u64().unwrap();
    assert!(nodes > 20_000, "Milan type1 has {nodes} nodes");
    assert!(body["graphs"]["type2"]["edges"].as_u64().unwrap() > 20_000);
    assert_eq!(body["zones"]["shared_spaces"], 15);
    assert_eq!(
        body["simulation_simd"].as_str(),
        Some(shyway_sim::simd_level().name()),
        "the instruction set of this machine's simulation"
    );
    assert!(
        body["attribution"]
            .as_str()
            .unwrap()
            .contains("OpenStreetMap")
    );
    let (status, body) = svc.get_json("/no/such/thing");
    assert_eq!(status, 404);
    assert_eq!(body["code"], "NotFound");
    let status = svc.stop();
    assert!(status.success(), "exit after SIGTERM: {status:?}");
}

#[test]
fn serves_a_map_given_on_the_command_line_with_zones_from_the_map() {
    let map = repo("config/delhi_hauz_khas.osm.pbf");
    let svc = Service::start(&["--map", map.to_str().unwrap()]);
    let (status, body) = svc.get_json("/health");
    assert_eq!(status, 200);
    assert_eq!(body["zones"]["source"]["type"], "map");
    assert!(body["graphs"]["type1"]["nodes"].as_u64().unwrap() > 100);
    // A readable name from the file name, and a simulation anchor inside the map.
    assert_eq!(body["city"], "Delhi Hauz Khas");
    let area = &body["area"];
    let b: Vec<f64> = (0..4).map(|i| area["bbox"][i].as_f64().unwrap()).collect();
    for p in [&area["centre"], &area["sim_anchor"]["pos"]] {
        let (lon, lat) = (p["lon"].as_f64().unwrap(), p["lat"].as_f64().unwrap());
        assert!(
            b[0] <= lon && lon <= b[2] && b[1] <= lat && lat <= b[3],
            "{p} in {b:?}"
        );
    }
    svc.stop();
}

fn start_fails(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_shyway"))
        .arg("serve")
        .args(["--listen", "127.0.0.1:0"])
        .args(args)
        .output()
        .unwrap();
    assert!(!out.status.success(), "start-up must fail for {args:?}");
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!stderr.contains("panicked"), "no panic: {stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "one line: {stderr}");
    stderr
}

#[test]
fn bad_data_files_stop_start_up_with_one_clear_line() {
    let dir = std::env::temp_dir().join(format!("shyway-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = std::fs::read(repo("tests/fixtures/delhi_ina.osm.pbf")).unwrap();
    let truncated = dir.join("truncated.osm.pbf");
    std::fs::write(&truncated, &good[..good.len() / 2]).unwrap();
    let garbage = dir.join("garbage.osm.pbf");
    std::fs::write(&garbage, b"this is not a PBF file\n").unwrap();
    let zones = dir.join("zones.geojson");
    std::fs::write(
        &zones,
        r#"{"type":"FeatureCollection","features":[{"type":"Feature"#,
    )
    .unwrap();

    let msg = start_fails(&["--map", "/nonexistent/map.osm.pbf"]);
    assert!(msg.contains("/nonexistent/map.osm.pbf"), "{msg}");
    for bad in [&truncated, &garbage] {
        let msg = start_fails(&["--map", bad.to_str().unwrap()]);
        assert!(msg.contains(bad.to_str().unwrap()), "{msg}");
    }
    let msg = start_fails(&["--zones", zones.to_str().unwrap()]);
    assert!(
        msg.contains("zones file") && msg.contains("zones.geojson"),
        "{msg}"
    );
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, "listen = 12\n").unwrap();
    let msg = start_fails(&["--config", cfg.to_str().unwrap()]);
    assert!(msg.contains("bad.toml"), "{msg}");
    // The cause is said once, not once more after the message that already holds it.
    let msg = start_fails(&["--map", garbage.to_str().unwrap()]);
    let path = garbage.to_str().unwrap();
    assert_eq!(msg.matches(path).count(), 1, "{msg}");
    let tail = msg.rsplit(": ").next().unwrap().trim();
    assert_eq!(msg.matches(tail).count(), 1, "said twice: {msg}");
    // Config values out of range name the key and the range.
    for (text, key) in [
        (
            "[limits]\nrequest_timeout_s = -1\n",
            "limits.request_timeout_s",
        ),
        (
            "[limits]\nmax_concurrent_requests = 0\n",
            "limits.max_concurrent_requests",
        ),
        ("[routing]\nbox_m = nan\n", "routing.box_m"),
    ] {
        std::fs::write(&cfg, text).unwrap();
        let msg = start_fails(&["--config", cfg.to_str().unwrap()]);
        assert!(msg.contains(key) && msg.contains("must be"), "{msg}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_port_in_use_is_named() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let out = Command::new(env!("CARGO_BIN_EXE_shyway"))
        .args(["serve", "--listen", &addr])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    let last = stderr.trim().lines().last().unwrap_or("");
    assert!(
        last.contains(&format!("cannot listen on {addr}")),
        "{stderr}"
    );
}
