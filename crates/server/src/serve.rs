//! Running the HTTP server until SIGTERM or SIGINT, then draining in-flight requests.
//!
//! The accept loop is hyper's own (as axum's `serve-with-hyper` example) so that slow or
//! idle clients are bounded: at most `limits.max_connections` connections are open (more
//! are closed at once), a client has `limits.header_timeout_s` to send a request's headers,
//! and the same time to start its next request on a kept-alive connection. On a shutdown
//! signal the listener closes, in-flight requests get `limits.shutdown_grace_s` to finish,
//! then their work is cancelled, and the process returns within a few seconds more.

use crate::app::router;
use crate::state::AppState;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::server::graceful::GracefulShutdown;
use hyper_util::service::TowerToHyperService;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::Semaphore;

/// How long shutdown waits for connections after cancelling their work.
const AFTER_CANCEL: Duration = Duration::from_secs(3);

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

/// Serves on `listener` until `shutdown` completes (tests pass their own future).
pub async fn serve_on(
    listener: tokio::net::TcpListener,
    state: AppState,
    shutdown: impl std::future::Future<Output = ()>,
) -> std::io::Result<()> {
    let limits = state.config().limits.clone();
    let app = router(state.clone());
    let max = limits.max_connections;
    let open = Arc::new(Semaphore::new(max));
    let graceful = GracefulShutdown::new();
    let mut http = hyper::server::conn::http1::Builder::new();
    http.timer(TokioTimer::new())
        .header_read_timeout(Duration::from_secs_f64(limits.header_timeout_s));
    tokio::pin!(shutdown);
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
        let Ok(permit) = Arc::clone(&open).try_acquire_owned() else {
            crate::metrics::connection_refused();
            drop(stream);
            continue;
        };
        let _ = stream.set_nodelay(true);
        crate::metrics::connections_open(max - open.available_permits());
        let service = TowerToHyperService::new(app.clone());
        let conn = graceful.watch(http.serve_connection(TokioIo::new(stream), service));
        let open = Arc::clone(&open);
        tokio::spawn(async move {
            // Errors here are a client's (reset, header timeout): nothing to answer.
            if let Err(e) = conn.await {
                tracing::debug!(error = %e, "connection ended");
            }
            drop(permit);
            crate::metrics::connections_open(max - open.available_permits());
        });
    }
    drop(listener);
    let grace = Duration::from_secs_f64(limits.shutdown_grace_s);
    tracing::info!(
        grace_s = limits.shutdown_grace_s,
        "draining in-flight requests"
    );
    let drained = graceful.shutdown();
    tokio::pin!(drained);
    if tokio::time::timeout(grace, &mut drained).await.is_err() {
        tracing::warn!(
            running = state.work().running(),
            "grace period over: cancelling the work of the requests still in flight"
        );
        state.work().shut_down();
        if tokio::time::timeout(AFTER_CANCEL, &mut drained)
            .await
            .is_err()
        {
            tracing::warn!("connections still open after cancelling their work; closing");
        }
    }
    state.work().shut_down();
    tracing::info!("shut down cleanly");
    Ok(())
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
