//! Shared state of the running service.

use crate::city::City;
use crate::config::Config;
use shyway_core::BcCache;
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
    bc_cache: BcCache,
    config: Config,
    started: Instant,
}

impl AppState {
    /// State for a loaded city.
    pub fn new(city: City, config: Config) -> Self {
        Self {
            inner: Arc::new(Inner {
                bc_cache: BcCache::new(config.routing.bc_cache_boxes),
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

    /// Betweenness of recently used sub-networks.
    pub fn bc_cache(&self) -> &BcCache {
        &self.inner.bc_cache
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
