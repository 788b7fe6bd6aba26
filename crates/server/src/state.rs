//! Shared state of the running service.

use crate::city::City;
use crate::config::Config;
use std::sync::Arc;
use std::time::Instant;

/// Cheap to clone: everything lives behind one `Arc`.
#[derive(Debug, Clone)]
pub struct AppState {
    inner: Arc<Inner>,
}

#[derive(Debug)]
struct Inner {
    city: City,
    config: Config,
    started: Instant,
}

impl AppState {
    /// State for a loaded city.
    pub fn new(city: City, config: Config) -> Self {
        Self {
            inner: Arc::new(Inner {
                city,
                config,
                started: Instant::now(),
            }),
        }
    }

    /// The loaded city.
    pub fn city(&self) -> &City {
        &self.inner.city
    }

    /// The configuration in force.
    pub fn config(&self) -> &Config {
        &self.inner.config
    }

    /// Seconds since the state was created.
    pub fn uptime_s(&self) -> f64 {
        self.inner.started.elapsed().as_secs_f64()
    }
}
