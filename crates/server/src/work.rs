//! The one place that runs CPU-bound work off the async executor.
//!
//! Every heavy request (a route, a hazard layer, a figure, a tile, a simulation) goes
//! through [`Work::run`], which
//! * waits for one of `limits.max_running_jobs` slots, so the concurrency limit counts
//!   running work, not open requests (a request that times out while it waits never
//!   starts; one whose work is still running after its answer keeps its slot until the
//!   work really stops);
//! * hands the work a [`Cancel`] token that is cancelled when the request's future is
//!   dropped (timeout, client gone) or the service shuts down, so domain code that checks
//!   it stops within milliseconds instead of computing on for minutes.

use crate::error::{AppError, Result};
use shyway_core::Cancel;
use std::sync::Arc;
use tokio::sync::Semaphore;

/// Slots for CPU-bound work and the service-wide shutdown token.
#[derive(Debug, Clone)]
pub struct Work {
    slots: Arc<Semaphore>,
    max: usize,
    shutdown: Cancel,
}

impl Work {
    /// At most `max_running` jobs at once (at least one).
    pub fn new(max_running: usize) -> Self {
        let max = max_running.max(1);
        Self {
            slots: Arc::new(Semaphore::new(max)),
            max,
            shutdown: Cancel::new(),
        }
    }

    /// Cancels all running and future work: the service is going down.
    pub fn shut_down(&self) {
        self.shutdown.cancel();
        self.slots.close();
    }

    /// Whether [`Work::shut_down`] was called.
    pub fn is_shut_down(&self) -> bool {
        self.shutdown.is_cancelled()
    }

    /// Jobs running now.
    pub fn running(&self) -> usize {
        self.max - self.slots.available_permits().min(self.max)
    }

    /// Runs `f` on the blocking pool once a slot is free, with a token cancelled when this
    /// future is dropped or the service shuts down.
    pub async fn run<T, F>(&self, what: &'static str, f: F) -> Result<T>
    where
        F: FnOnce(&Cancel) -> Result<T> + Send + 'static,
        T: Send + 'static,
    {
        let token = self.shutdown.child();
        // Dropped with this future: the request is gone, so is the reason to compute.
        let _guard = token.drop_guard();
        let permit = Arc::clone(&self.slots)
            .acquire_owned()
            .await
            .map_err(|_| shutting_down())?;
        if token.is_cancelled() {
            return Err(shutting_down());
        }
        crate::metrics::jobs_running(self.running());
        let slots = self.clone();
        let handle = tokio::task::spawn_blocking(move || {
            let out = f(&token);
            drop(permit);
            crate::metrics::jobs_running(slots.running());
            out
        });
        match handle.await {
            Ok(r) => r,
            Err(e) => Err(AppError::Internal(format!("{what} task failed: {e}"))),
        }
    }
}

fn shutting_down() -> AppError {
    AppError::ShuttingDown
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    #[tokio::test]
    async fn a_dropped_request_cancels_its_work_and_frees_its_slot() {
        let work = Work::new(1);
        let (tx, rx) = std::sync::mpsc::channel();
        let w = work.clone();
        let job = tokio::spawn(async move {
            w.run("test", move |cancel| {
                let t = Instant::now();
                while !cancel.is_cancelled() && t.elapsed() < Duration::from_secs(10) {
                    std::thread::sleep(Duration::from_millis(1));
                }
                tx.send(cancel.is_cancelled()).unwrap();
                Ok(())
            })
            .await
        });
        tokio::time::sleep(Duration::from_millis(50)).await;
        assert_eq!(work.running(), 1);
        job.abort();
        let cancelled =
            tokio::task::spawn_blocking(move || rx.recv_timeout(Duration::from_secs(5)))
                .await
                .unwrap();
        assert_eq!(cancelled, Ok(true));
        // The slot is free again: the next job runs.
        let r = tokio::time::timeout(Duration::from_secs(5), work.run("next", |_| Ok(7))).await;
        assert_eq!(r.unwrap().unwrap(), 7);
    }

    #[tokio::test]
    async fn shutdown_cancels_running_work_and_refuses_new_work() {
        let work = Work::new(2);
        let w = work.clone();
        let running = tokio::spawn(async move {
            w.run("test", |cancel| {
                let t = Instant::now();
                while !cancel.is_cancelled() && t.elapsed() < Duration::from_secs(10) {
                    std::thread::sleep(Duration::from_millis(1));
                }
                Ok(cancel.is_cancelled())
            })
            .await
        });
        tokio::time::sleep(Duration::from_millis(50)).await;
        work.shut_down();
        assert!(running.await.unwrap().unwrap());
        assert!(matches!(
            work.run("late", |_| Ok(())).await,
            Err(AppError::ShuttingDown)
        ));
    }
}
