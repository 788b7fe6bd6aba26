//! The real accept loop (`serve_on`) on loopback: slow clients cannot lock others out, and
//! shutdown cancels heavy work instead of waiting for it.

use shyway_server::config::{Config, Overrides};
use shyway_server::serve::serve_on;
use shyway_server::{AppState, city};
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn state(edit: impl FnOnce(&mut Config)) -> AppState {
    let mut config = Config::resolve(&Overrides {
        map: Some(
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../../tests/fixtures/delhi_ina.osm.pbf"),
        ),
        ..Overrides::default()
    })
    .unwrap();
    edit(&mut config);
    AppState::new(city::load(&config).unwrap(), config)
}

/// One blocking HTTP/1.1 request with `Connection: close`; the status code.
fn get(addr: SocketAddr, path: &str, timeout: Duration) -> std::io::Result<u16> {
    let mut s = TcpStream::connect_timeout(&addr, timeout)?;
    s.set_read_timeout(Some(timeout))?;
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
    )?;
    let mut head = [0u8; 12];
    s.read_exact(&mut head)?;
    Ok(std::str::from_utf8(&head[9..12]).unwrap().parse().unwrap())
}

/// Whether the server has closed `s` (EOF or reset) within `within`.
fn closed(s: &mut TcpStream, within: Duration) -> bool {
    s.set_read_timeout(Some(within)).unwrap();
    let mut buf = [0u8; 256];
    loop {
        match s.read(&mut buf) {
            Ok(0) => return true,
            Ok(_) => continue, // an error answer before the close
            Err(e)
                if e.kind() == std::io::ErrorKind::WouldBlock
                    || e.kind() == std::io::ErrorKind::TimedOut =>
            {
                return false;
            }
            Err(_) => return true,
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_clients_make_room_and_are_closed_after_the_header_timeout() {
    let state = state(|c| {
        c.limits.max_connections = 4;
        c.limits.header_timeout_s = 1.0;
    });
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(serve_on(listener, state, async {
        let _ = stop_rx.await;
    }));
    let (health, slow) = tokio::task::spawn_blocking(move || {
        // Ten clients that send half a request and wait: more than the cap of four.
        let mut slow: Vec<TcpStream> = (0..10)
            .map(|_| {
                let mut s = TcpStream::connect(addr).unwrap();
                s.write_all(b"GET /health HTTP/1.1\r\nHost: x\r\n").unwrap();
                s
            })
            .collect();
        std::thread::sleep(Duration::from_millis(200));
        // A real client still gets in: the oldest idle connection makes room.
        let health = get(addr, "/health", Duration::from_secs(5));
        // Past the header timeout every slow client has been closed.
        let t0 = Instant::now();
        let all_closed = slow
            .iter_mut()
            .all(|s| closed(s, Duration::from_secs(3).saturating_sub(t0.elapsed())));
        (health, all_closed)
    })
    .await
    .unwrap();
    assert_eq!(health.unwrap(), 200);
    assert!(slow, "a slow client was never closed");
    stop_tx.send(()).unwrap();
    tokio::time::timeout(Duration::from_secs(10), server)
        .await
        .expect("serve_on returns after shutdown")
        .unwrap()
        .unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_cancels_heavy_work_after_the_grace_period() {
    let state = state(|c| {
        c.limits.shutdown_grace_s = 0.5;
        c.limits.max_running_jobs = 1;
        // Room for a run of minutes: only the shutdown can end it in time.
        c.limits.max_steps = 1_000_000;
        c.limits.max_samples = 1_000_000_000;
        c.limits.max_wall_time_s = 600.0;
        c.limits.request_timeout_s = 600.0;
    });
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(serve_on(listener, state, async {
        let _ = stop_rx.await;
    }));
    // A simulation of 1,000 agents for 100,000 steps: minutes of work.
    let heavy = tokio::task::spawn_blocking(move || {
        let body = r#"{"agents":[AGENTS],"steps":100000}"#.replace(
            "AGENTS",
            &(0..1000)
                .map(|i| {
                    let (x, y) = ((i % 40) as f64, (i / 40) as f64);
                    format!(r#"{{"position":[{x},{y}],"goal":[{x},5000]}}"#)
                })
                .collect::<Vec<_>>()
                .join(","),
        );
        let mut s = TcpStream::connect(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
        write!(
            s,
            "POST /simulate HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
            body.len()
        )
        .unwrap();
        let mut answer = String::new();
        let _ = s.read_to_string(&mut answer);
        answer
    });
    tokio::time::sleep(Duration::from_millis(500)).await;
    let t0 = Instant::now();
    stop_tx.send(()).unwrap();
    tokio::time::timeout(Duration::from_secs(10), server)
        .await
        .expect("serve_on returns within the grace period and a few seconds")
        .unwrap()
        .unwrap();
    let took = t0.elapsed();
    let answer = heavy.await.unwrap();
    assert!(took < Duration::from_secs(5), "{took:?}");
    // The run was cancelled and its client told so.
    assert!(
        answer.starts_with("HTTP/1.1 503") && answer.contains("ShuttingDown"),
        "{}",
        answer.lines().next().unwrap_or("")
    );
}
