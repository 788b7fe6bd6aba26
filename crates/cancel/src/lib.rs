//! Cancellation tokens for CPU-bound work.
//!
//! A request's work (a betweenness sweep, zone distances, a simulation) checks a
//! [`Cancel`] between units of work and stops with [`Cancelled`] once it is cancelled:
//! by hand ([`Cancel::cancel`], e.g. when the request's future is dropped on a timeout or a
//! client disconnect, see [`DropGuard`]), through its parent (the service shutting down), by
//! a deadline, or — for work shared between requests ([`Cancel::shared`]) — when every
//! request that joined it has been cancelled.
//!
//! Checking costs a few relaxed atomic loads (and a short lock for shared work); call it
//! every few microseconds of work or more, not in the innermost loop.
//!
//! ```
//! use shyway_cancel::Cancel;
//! let service = Cancel::new();
//! let request = service.child();
//! let job = Cancel::shared(&service);
//! job.join(request.clone());
//! assert!(!job.is_cancelled());
//! request.cancel();
//! // Nobody wants the shared work any more.
//! assert!(job.is_cancelled());
//! assert!(!service.is_cancelled());
//! ```

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// The work was cancelled before it finished.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cancelled;

impl std::fmt::Display for Cancelled {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("cancelled")
    }
}

impl std::error::Error for Cancelled {}

/// A cheap-to-clone cancellation token; clones share one state.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Option<Arc<Inner>>);

#[derive(Debug, Default)]
struct Inner {
    flag: AtomicBool,
    parent: Option<Cancel>,
    deadline: Option<Instant>,
    /// For shared work: the tokens of the requests that want it.
    joined: Option<Mutex<Vec<Cancel>>>,
}

impl Cancel {
    /// A token that is never cancelled (tests, the command line).
    pub fn never() -> Self {
        Cancel(None)
    }

    /// A root token, cancelled only by [`Cancel::cancel`].
    pub fn new() -> Self {
        Self::with(Inner::default())
    }

    fn with(inner: Inner) -> Self {
        Cancel(Some(Arc::new(inner)))
    }

    /// A token cancelled with this one, or on its own.
    pub fn child(&self) -> Self {
        Self::with(Inner {
            parent: Some(self.clone()),
            ..Inner::default()
        })
    }

    /// A child that is also cancelled once `deadline` has passed.
    pub fn with_deadline(&self, deadline: Instant) -> Self {
        Self::with(Inner {
            parent: Some(self.clone()),
            deadline: Some(deadline),
            ..Inner::default()
        })
    }

    /// A token for work shared by several requests: cancelled with `parent`, or once at
    /// least one token has [joined](Cancel::join) and every joined token is cancelled.
    pub fn shared(parent: &Cancel) -> Self {
        Self::with(Inner {
            parent: Some(parent.clone()),
            joined: Some(Mutex::new(Vec::new())),
            ..Inner::default()
        })
    }

    /// Registers another request's interest in shared work (no effect on other tokens).
    pub fn join(&self, wanted_by: Cancel) {
        if let Some(joined) = self.0.as_ref().and_then(|i| i.joined.as_ref()) {
            let mut j = joined.lock().unwrap_or_else(|p| p.into_inner());
            // Forget requests that are gone, so a long-lived job does not pile them up.
            j.retain(|t| !t.is_cancelled());
            j.push(wanted_by);
        }
    }

    /// Cancels this token and every token derived from it.
    pub fn cancel(&self) {
        if let Some(i) = &self.0 {
            i.flag.store(true, Ordering::Release);
        }
    }

    /// Whether the work should stop.
    pub fn is_cancelled(&self) -> bool {
        let Some(i) = &self.0 else {
            return false;
        };
        if i.flag.load(Ordering::Acquire) {
            return true;
        }
        let gone = i.parent.as_ref().is_some_and(Cancel::is_cancelled)
            || i.deadline.is_some_and(|d| Instant::now() >= d)
            || i.joined.as_ref().is_some_and(|j| {
                let j = j.lock().unwrap_or_else(|p| p.into_inner());
                !j.is_empty() && j.iter().all(Cancel::is_cancelled)
            });
        if gone {
            // Latch: once cancelled, always cancelled (and cheaper to ask again).
            i.flag.store(true, Ordering::Release);
        }
        gone
    }

    /// `Err(Cancelled)` once cancelled.
    pub fn check(&self) -> Result<(), Cancelled> {
        if self.is_cancelled() {
            Err(Cancelled)
        } else {
            Ok(())
        }
    }

    /// A guard that cancels this token when dropped (e.g. with the future of the request
    /// that owns the work).
    pub fn drop_guard(&self) -> DropGuard {
        DropGuard(self.clone())
    }
}

/// Cancels its token on drop; see [`Cancel::drop_guard`].
#[derive(Debug)]
pub struct DropGuard(Cancel);

impl DropGuard {
    /// The guarded token.
    pub fn token(&self) -> &Cancel {
        &self.0
    }
}

impl Drop for DropGuard {
    fn drop(&mut self) {
        self.0.cancel();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn never_is_never_cancelled() {
        let t = Cancel::never();
        t.cancel();
        assert!(!t.is_cancelled());
        assert_eq!(t.child().check(), Ok(()));
    }

    #[test]
    fn parents_reach_children_not_the_other_way() {
        let root = Cancel::new();
        let a = root.child();
        let b = a.child();
        b.cancel();
        assert!(b.is_cancelled() && !a.is_cancelled() && !root.is_cancelled());
        let c = a.child();
        root.cancel();
        assert!(a.is_cancelled() && c.is_cancelled());
        assert_eq!(c.check(), Err(Cancelled));
    }

    #[test]
    fn deadlines_expire() {
        let root = Cancel::new();
        let past = root.with_deadline(Instant::now() - Duration::from_millis(1));
        let future = root.with_deadline(Instant::now() + Duration::from_secs(3600));
        assert!(past.is_cancelled());
        assert!(!future.is_cancelled());
    }

    #[test]
    fn shared_work_ends_when_everyone_has_gone() {
        let root = Cancel::new();
        let job = Cancel::shared(&root);
        // Nobody has joined yet: the job is not abandoned.
        assert!(!job.is_cancelled());
        let (r1, r2) = (root.child(), root.child());
        job.join(r1.clone());
        job.join(r2.clone());
        r1.cancel();
        assert!(!job.is_cancelled(), "r2 still wants it");
        {
            let _guard = r2.drop_guard();
        }
        assert!(job.is_cancelled());
        // Latched: a late joiner finds it cancelled and must start again.
        job.join(root.child());
        assert!(job.is_cancelled());
    }

    #[test]
    fn shared_work_ends_with_its_parent() {
        let root = Cancel::new();
        let job = Cancel::shared(&root);
        job.join(root.child());
        root.cancel();
        assert!(job.is_cancelled());
    }
}
