//! Running the HTTP server until SIGTERM or SIGINT, then draining in-flight requests.
//!
//! The accept loop is hyper's own (as axum's `serve-with-hyper` example) so that slow or
//! idle clients are bounded:
//! * a client has `limits.header_timeout_s` to send a request's headers, and as long to
//!   start its next request on a kept-alive connection;
//! * at most `limits.max_connections` connections are open. When a new one arrives at the
//!   cap, the oldest connection with no request in flight (a client still sending headers,
//!   or an idle keep-alive) is closed to make room, so slow clients cannot lock everyone
//!   else out; only when every connection has a request in flight is the new one closed.
//!
//! On a shutdown signal the listener closes, in-flight requests get
//! `limits.shutdown_grace_s` to finish, then their work is cancelled, and the function
//! returns within a few seconds more.

use crate::app::router;
use crate::state::AppState;
use hyper_util::rt::{TokioIo, TokioTimer};
use std::collections::BTreeMap;
use std::convert::Infallible;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::{Notify, watch};
use tower::ServiceExt;

/// How long shutdown waits for connections after cancelling their work.
const AFTER_CANCEL: Duration = Duration::from_secs(3);
/// Connections being closed for room may briefly exceed the cap by this many.
const CLOSING_SLACK: usize = 64;

/// Binds `addr`, logs the bound address (port 0 picks a free port) and serves until a
/// shutdown signal.
pub async fn serve(state: AppState, addr: SocketAddr) -> std::io::Result<()> {
    let listener = tokio::net::TcpListener::bind(addr)
        .await
        .map_err(|e| std::io::Error::new(e.kind(), format!("cannot listen on {addr}: {e}")))?;
    let bound = listener.local_addr()?;
    tracing::info!(%bound, "listening");
    // A machine-readable line for scripts and tests that start the service on port 0.
    println!("shyway listening on http://{bound}");
    serve_on(listener, state, shutdown_signal()).await
}

/// One open connection, as the accept loop sees it.
#[derive(Debug, Default)]
struct Conn {
    /// Requests being answered on it now.
    busy: AtomicUsize,
    /// Asked to close (for room, or shutdown).
    closing: AtomicBool,
    close: Notify,
}

/// Open connections by arrival order (ids grow with time).
#[derive(Debug, Default)]
struct Conns {
    open: Mutex<BTreeMap<u64, Arc<Conn>>>,
}

impl Conns {
    fn lock(&self) -> std::sync::MutexGuard<'_, BTreeMap<u64, Arc<Conn>>> {
        self.open.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Admits connection `id`, closing the oldest idle one when at `max`; `None` when
    /// every open connection is busy.
    fn admit(&self, id: u64, max: usize) -> Option<Arc<Conn>> {
        let mut open = self.lock();
        let closing = open
            .values()
            .filter(|c| c.closing.load(Ordering::Relaxed))
            .count();
        if open.len() - closing >= max {
            let idle = open.values().find(|c| {
                !c.closing.load(Ordering::Relaxed) && c.busy.load(Ordering::Relaxed) == 0
            });
            match idle {
                Some(c) if open.len() < max + CLOSING_SLACK => {
                    c.closing.store(true, Ordering::Relaxed);
                    c.close.notify_one();
                }
                _ => return None,
            }
        }
        let c = Arc::new(Conn::default());
        open.insert(id, Arc::clone(&c));
        crate::metrics::connections_open(open.len());
        Some(c)
    }

    fn remove(&self, id: u64) {
        let mut open = self.lock();
        open.remove(&id);
        crate::metrics::connections_open(open.len());
    }

    fn len(&self) -> usize {
        self.lock().len()
    }
}

/// Serves on `listener` until `shutdown` completes (tests pass their own future).
pub async fn serve_on(
    listener: tokio::net::TcpListener,
    state: AppState,
    shutdown: impl std::future::Future<Output = ()>,
) -> std::io::Result<()> {
    let limits = state.config().limits.clone();
    let app = router(state.clone());
    let conns = Arc::new(Conns::default());
    let (stop_tx, stop_rx) = watch::channel(false);
    let mut http = hyper::server::conn::http1::Builder::new();
    http.timer(TokioTimer::new())
        .header_read_timeout(Duration::from_secs_f64(limits.header_timeout_s));
    tokio::pin!(shutdown);
    let mut next_id = 0u64;
    loop {
        let (stream, _peer) = tokio::select! {
            r = listener.accept() => match r {
                Ok(c) => c,
                Err(e) => {
                    // Out of file descriptors, or a connection reset before accept: back
                    // off briefly instead of spinning.
                    tracing::warn!(error = %e, "accept failed");
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
            () = &mut shutdown => break,
        };
        next_id += 1;
        let id = next_id;
        let Some(conn) = conns.admit(id, limits.max_connections) else {
            crate::metrics::connection_refused();
            drop(stream);
            continue;
        };
        let _ = stream.set_nodelay(true);
        let (app, http, conns, mut stop) = (
            app.clone(),
            http.clone(),
            Arc::clone(&conns),
            stop_rx.clone(),
        );
        tokio::spawn(async move {
            let busy = Arc::clone(&conn);
            let service = hyper::service::service_fn(move |req| {
                let app = app.clone();
                let busy = Arc::clone(&busy);
                async move {
                    busy.busy.fetch_add(1, Ordering::Relaxed);
                    let response = app.oneshot(req).await;
                    busy.busy.fetch_sub(1, Ordering::Relaxed);
                    Ok::<_, Infallible>(match response {
                        Ok(r) => r,
                        Err(never) => match never {},
                    })
                }
            });
            let served = http.serve_connection(TokioIo::new(stream), service);
            tokio::pin!(served);
            let mut closing = false;
            loop {
                tokio::select! {
                    r = served.as_mut() => {
                        // Errors here are a client's (reset, header timeout): nothing to answer.
                        if let Err(e) = r {
                            tracing::debug!(error = %e, "connection ended");
                        }
                        break;
                    }
                    () = conn.close.notified(), if !closing => {
                        // A connection still sending its headers does not end gracefully:
                        // drop it. One with a request in flight finishes that first.
                        if conn.busy.load(Ordering::Relaxed) == 0 {
                            break;
                        }
                        closing = true;
                        served.as_mut().graceful_shutdown();
                    }
                    _ = stop.changed(), if !closing => {
                        if conn.busy.load(Ordering::Relaxed) == 0 {
                            break;
                        }
                        closing = true;
                        served.as_mut().graceful_shutdown();
                    }
                }
            }
            conns.remove(id);
        });
    }
    drop(listener);
    let _ = stop_tx.send(true);
    let grace = Duration::from_secs_f64(limits.shutdown_grace_s);
    tracing::info!(
        grace_s = limits.shutdown_grace_s,
        open = conns.len(),
        "draining in-flight requests"
    );
    if !drained(&conns, grace).await {
        tracing::warn!(
            running = state.work().running(),
            "grace period over: cancelling the work of the requests still in flight"
        );
        state.work().shut_down();
        if !drained(&conns, AFTER_CANCEL).await {
            tracing::warn!(
                open = conns.len(),
                "connections still open after cancelling their work; closing"
            );
        }
    }
    state.work().shut_down();
    tracing::info!("shut down cleanly");
    Ok(())
}

/// Waits up to `limit` for every connection to close.
async fn drained(conns: &Conns, limit: Duration) -> bool {
    let t0 = Instant::now();
    while conns.len() > 0 {
        if t0.elapsed() >= limit {
            return false;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    true
}

async fn shutdown_signal() {
    let ctrl_c = async {
        if tokio::signal::ctrl_c().await.is_err() {
            std::future::pending::<()>().await;
        }
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => tracing::info!("SIGINT received, draining"),
        _ = term => tracing::info!("SIGTERM received, draining"),
    }
}
