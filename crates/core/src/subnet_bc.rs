//! Betweenness of a query's sub-network, and the cache that shares it between queries.
//!
//! Betweenness is the expensive part of a route (tens of milliseconds to seconds per box),
//! so it is computed once per box and kept: the [`BcCache`] is bounded in entries *and*
//! bytes, refuses boxes over its cost caps before any work starts ([`BcCaps`]), computes
//! each box once however many queries want it at the same time, and stops a computation as
//! soon as every query that wanted it has gone (timed out, disconnected, or the service is
//! shutting down; see [`shyway_cancel`]).

use crate::geometry::LocalFrame;
use crate::graph::StreetGraph;
use crate::hazard::ProjectedZones;
use crate::subnet::{SquareBox, SubNetwork};
use crate::zones::Zones;
use crate::zones::field::{ZoneField, par_map_until};
use crate::zones::profile::{self, ExposureProfiles};
use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};
use shyway_cancel::{Cancel, Cancelled};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// How betweenness is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "mode")]
pub enum BcMode {
    /// Brandes from every node: equal to NetworkX.
    Exact,
    /// Brandes from `sources` sampled nodes, extrapolated (NetworkX's `k`).
    Sampled {
        /// Number of source nodes.
        sources: usize,
        /// RNG seed.
        seed: u64,
    },
    /// The exact computation's sweeps from a random `percent` % of its source groups,
    /// extrapolated ([`shyway_betweenness::edge_betweenness_estimated`]): about that
    /// share of the exact time. For batches of many boxes (`shyway flows --bc-percent`).
    Estimated {
        /// Share of the source groups, percent (1-100; 100 is exact).
        percent: u32,
        /// RNG seed.
        seed: u64,
    },
}

impl BcMode {
    /// [`BcMode::Estimated`] from `percent` % of the source groups, or [`BcMode::Exact`] at
    /// 100 % or more (the same numbers, without the sampling's bookkeeping).
    pub fn from_percent(percent: u32, seed: u64) -> Self {
        if percent >= 100 {
            BcMode::Exact
        } else {
            BcMode::Estimated { percent, seed }
        }
    }
}

/// Why a sub-network's betweenness was not computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BcError {
    /// The box is over a cost cap; nothing was computed.
    #[error("{0}")]
    TooBig(String),
    /// Every query that wanted it was cancelled first.
    #[error("cancelled")]
    Cancelled,
}

impl From<Cancelled> for BcError {
    fn from(_: Cancelled) -> Self {
        BcError::Cancelled
    }
}

/// Betweenness of one sub-network, shared by all queries that use the same box.
#[derive(Debug)]
pub struct SubnetBc {
    /// The box.
    pub square: SquareBox,
    /// The sub-network.
    pub net: SubNetwork,
    /// Normalised edge betweenness, `1/(n(n-1))`, by local edge id.
    pub bc_raw: Vec<f64>,
    /// Time the betweenness took, in milliseconds.
    pub compute_ms: f64,
    /// How it was computed.
    pub mode: BcMode,
    /// Zone distances of the edges for the zone sets used lately (by
    /// [`Zones::fingerprint`]), most recent first; they do not depend on the
    /// query's parameters, so a warm query only maps them to scores.
    zone_distances: Mutex<Vec<(u64, Arc<EdgeZoneDistances>)>>,
    /// The graph's distances to the city's zones, measured at load, when the cache that
    /// made this entry has them ([`BcCache::with_zone_field`]).
    field: Option<Arc<ZoneField>>,
}

/// Zone sets whose edge distances a [`SubnetBc`] keeps (the city's, and a what-if set).
const ZONE_SETS_KEPT: usize = 2;

/// Distances from every edge of a sub-network to the nearest zones, by local edge id.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EdgeZoneDistances {
    /// To the nearest shared-space zone, metres.
    pub zone_m: Vec<f64>,
    /// To the nearest specific intersection, metres.
    pub intersection_m: Vec<f64>,
    /// How far each stretch of an edge runs from the nearest shared space.
    pub profiles: ExposureProfiles,
}

impl SubnetBc {
    /// Extracts the sub-network of `square` and computes its betweenness.
    pub fn compute(graph: &StreetGraph, square: SquareBox, mode: BcMode) -> Self {
        match Self::compute_until(graph, square, mode, &Cancel::never()) {
            Ok(s) => s,
            Err(Cancelled) => unreachable!("a token that is never cancelled"),
        }
    }

    /// [`SubnetBc::compute`] that stops soon after `cancel` is cancelled.
    pub fn compute_until(
        graph: &StreetGraph,
        square: SquareBox,
        mode: BcMode,
        cancel: &Cancel,
    ) -> Result<Self, Cancelled> {
        let net = SubNetwork::extract(graph, &square.bbox);
        let t = Instant::now();
        let bc_raw = match mode {
            BcMode::Exact => shyway_betweenness::edge_betweenness_until(&net.csr, cancel)?,
            BcMode::Sampled { sources, seed } => {
                shyway_betweenness::edge_betweenness_sampled_until(
                    &net.csr,
                    sources.min(net.node_count()),
                    seed,
                    cancel,
                )?
            }
            BcMode::Estimated { percent, seed } => {
                shyway_betweenness::edge_betweenness_estimated_until(
                    &net.csr,
                    f64::from(percent) / 100.0,
                    seed,
                    cancel,
                )?
            }
        };
        Ok(SubnetBc {
            square,
            net,
            bc_raw,
            compute_ms: t.elapsed().as_secs_f64() * 1e3,
            mode,
            zone_distances: Mutex::new(Vec::new()),
            field: None,
        })
    }

    /// The whole graph, with the betweenness of `largest` on the edges inside its box and
    /// that box's smallest value everywhere else, so that min-max scaling gives the box's
    /// own scaled values inside it and 0 outside (the route may leave the box where its
    /// betweenness is unknown; it is not charged for what was not measured). Not cached:
    /// the fallback of a query whose every admitted box lacks a route. Extracting and
    /// mapping are linear in the graph, which is in memory already.
    pub fn spread_over(graph: &StreetGraph, largest: &SubnetBc) -> Self {
        let net = SubNetwork::whole(graph);
        let floor = largest.bc_raw.iter().copied().fold(f64::INFINITY, f64::min);
        let floor = if floor.is_finite() { floor } else { 0.0 };
        let inside: FxHashMap<_, f64> = largest
            .net
            .edges
            .iter()
            .copied()
            .zip(largest.bc_raw.iter().copied())
            .collect();
        let bc_raw = net
            .edges
            .iter()
            .map(|e| inside.get(e).copied().unwrap_or(floor))
            .collect();
        SubnetBc {
            square: SquareBox::from_bbox(graph.bbox()),
            net,
            bc_raw,
            compute_ms: largest.compute_ms,
            mode: largest.mode,
            zone_distances: Mutex::new(Vec::new()),
            field: largest.field.clone(),
        }
    }

    /// Bytes this entry holds on the heap, counting the zone distances of
    /// `ZONE_SETS_KEPT` (2) zone sets whether computed yet or not (so that an entry's
    /// weight in the cache does not change after it is admitted).
    pub fn heap_bytes(&self) -> usize {
        let m = self.net.edge_count();
        self.net.heap_bytes()
            + self.bc_raw.capacity() * 8
            + ZONE_SETS_KEPT * (2 * 8 * m + std::mem::size_of::<EdgeZoneDistances>() + 16)
            + std::mem::size_of::<Self>()
    }

    /// The same entry reading zone distances from `field` when asked for its zone set.
    pub fn with_zone_field(mut self, field: Option<Arc<ZoneField>>) -> Self {
        self.field = field;
        self
    }

    /// The field measured at load, if it was measured against `zones`.
    pub fn zone_field_for(&self, zones: &Zones) -> Option<&ZoneField> {
        self.field.as_deref().filter(|f| f.is_for(zones))
    }

    /// Distances from the edges to `zones`, computed once per zone set and kept (looked
    /// up in the [`ZoneField`] when it was measured against `zones`).
    pub fn zone_distances(&self, graph: &StreetGraph, zones: &Zones) -> Arc<EdgeZoneDistances> {
        match self.zone_distances_until(graph, zones, &Cancel::never()) {
            Ok(d) => d,
            Err(Cancelled) => unreachable!("a token that is never cancelled"),
        }
    }

    /// [`SubnetBc::zone_distances`] that stops soon after `cancel` is cancelled.
    pub fn zone_distances_until(
        &self,
        graph: &StreetGraph,
        zones: &Zones,
        cancel: &Cancel,
    ) -> Result<Arc<EdgeZoneDistances>, Cancelled> {
        let key = zones.fingerprint();
        let lock = || {
            self.zone_distances
                .lock()
                .unwrap_or_else(|p| p.into_inner())
        };
        if let Some((_, d)) = lock().iter().find(|(k, _)| *k == key) {
            return Ok(Arc::clone(d));
        }
        let d = match self.field.as_deref().filter(|f| f.fingerprint() == key) {
            Some(field) => {
                let (zone_m, intersection_m) = self
                    .net
                    .edges
                    .iter()
                    .map(|&e| {
                        let d = field.edge(e);
                        (d.shared_space_m, d.intersection_m)
                    })
                    .unzip();
                EdgeZoneDistances {
                    zone_m,
                    intersection_m,
                    profiles: field
                        .profiles()
                        .gather(self.net.edges.iter().map(|e| e.ix())),
                }
            }
            None => self.measure_zone_distances(graph, zones, cancel)?,
        };
        let d = Arc::new(d);
        let mut kept = lock();
        kept.retain(|(k, _)| *k != key);
        kept.insert(0, (key, Arc::clone(&d)));
        kept.truncate(ZONE_SETS_KEPT);
        Ok(d)
    }

    /// Measures the edges' distances to `zones` in the box's frame.
    fn measure_zone_distances(
        &self,
        graph: &StreetGraph,
        zones: &Zones,
        cancel: &Cancel,
    ) -> Result<EdgeZoneDistances, Cancelled> {
        // Computed outside the lock; two concurrent first queries may both compute (cheap
        // next to the betweenness: the zones are indexed).
        let frame = LocalFrame::new(self.square.center);
        let projected = ProjectedZones::new(zones, &frame);
        // Edges are independent: measured in parallel, in order.
        let measured = par_map_until(&self.net.edges, cancel, |&e| {
            // One projection serves the distances and the profile.
            let line: Vec<[f64; 2]> = graph
                .edge(e)
                .geometry
                .iter()
                .map(|p| frame.project(*p))
                .collect();
            let z = projected.line_distances(&line);
            (
                (z.shared_space_m, z.intersection_m),
                profile::measure(&projected, &line, z.shared_space_m),
            )
        })?;
        let (distances, profiles): (Vec<_>, Vec<_>) = measured.into_iter().unzip();
        let profiles = ExposureProfiles::from_profiles(profiles);
        let (zone_m, intersection_m) = distances.into_iter().unzip();
        Ok(EdgeZoneDistances {
            zone_m,
            intersection_m,
            profiles,
        })
    }

    /// Betweenness min-max scaled to `[0, bc_max]`, by local edge id.
    pub fn scaled(&self, bc_max: f64) -> Vec<f64> {
        let (lo, hi) = self
            .bc_raw
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &b| {
                (lo.min(b), hi.max(b))
            });
        if hi > lo {
            self.bc_raw
                .iter()
                .map(|b| (b - lo) / (hi - lo) * bc_max)
                .collect()
        } else {
            vec![0.0; self.bc_raw.len()]
        }
    }
}

/// What a box may cost before its betweenness is computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BcCaps {
    /// Longest box side, metres.
    pub max_side_m: f64,
    /// Most sub-network nodes (estimated from the spatial index).
    pub max_nodes: usize,
}

impl BcCaps {
    /// No caps (tests, the command line).
    pub const NONE: BcCaps = BcCaps {
        max_side_m: f64::INFINITY,
        max_nodes: usize::MAX,
    };

    /// Refuses `square` when it is over a cap, saying which and by how much.
    pub fn admit(&self, graph: &StreetGraph, square: &SquareBox) -> Result<(), BcError> {
        if square.side_m > self.max_side_m {
            return Err(BcError::TooBig(format!(
                "the sub-network box is {:.0} m on a side, over the limit of {:.0} m \
                 (limits.max_box_side_m; a far origin-destination pair grows the box): \
                 pick points closer together",
                square.side_m, self.max_side_m
            )));
        }
        if self.max_nodes < usize::MAX {
            let nodes = SubNetwork::estimate_nodes(graph, &square.bbox);
            if nodes > self.max_nodes {
                return Err(BcError::TooBig(format!(
                    "the {:.0} m sub-network box holds about {nodes} street nodes of profile {}, \
                     over the limit of {} (routing.max_bc_nodes): pick points closer together \
                     or a smaller box",
                    square.side_m,
                    graph.report().profile,
                    self.max_nodes
                )));
            }
        }
        Ok(())
    }
}

/// Something the cache did, for metrics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BcEvent {
    /// A query found the box computed (or joined its computation).
    Hit,
    /// A box was computed, in `ms` milliseconds, weighing `bytes`.
    Computed {
        /// Betweenness time, milliseconds.
        ms: f64,
        /// Heap bytes of the entry.
        bytes: usize,
    },
    /// A computation stopped because every query that wanted it had gone.
    Cancelled,
    /// A box was refused by the caps.
    Refused,
    /// Entries were evicted to stay within the bounds.
    Evicted {
        /// How many.
        entries: usize,
    },
}

/// What the cache holds, after an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CacheTotals {
    /// Computed entries held.
    pub entries: usize,
    /// Their heap bytes.
    pub bytes: usize,
    /// Computations running now.
    pub computing: usize,
}

type BoxKey = (String, [i64; 4], BcMode);
type Observer = Box<dyn Fn(BcEvent, CacheTotals) + Send + Sync>;

enum SlotState {
    /// Being computed; the token is the computation's, joined by every query waiting.
    Pending(Cancel),
    Ready(Arc<SubnetBc>),
    /// The computation was cancelled; a later query starts again.
    Abandoned,
}

struct Slot {
    last_use: AtomicU64,
    state: Mutex<SlotState>,
    ready: Condvar,
}

impl Slot {
    fn set(&self, state: SlotState) {
        *self.state.lock().unwrap_or_else(|p| p.into_inner()) = state;
        self.ready.notify_all();
    }
}

#[derive(Default)]
struct Entries {
    slots: FxHashMap<BoxKey, Arc<Slot>>,
    /// Bytes of the ready entries, by key (so that eviction knows each one's weight).
    weights: FxHashMap<BoxKey, usize>,
    bytes: usize,
}

/// How often a waiting query looks at its own token.
const WAIT_POLL: Duration = Duration::from_millis(20);

/// A cache of sub-network betweenness, keyed by profile, box and mode, bounded in
/// entries and bytes (least recently used out first).
///
/// Concurrent misses on the same key compute once: the first query computes, the others
/// wait for it; the computation is cancelled when every one of them has been.
pub struct BcCache {
    max_entries: usize,
    max_bytes: usize,
    caps: BcCaps,
    entries: Mutex<Entries>,
    clock: AtomicU64,
    hits: AtomicU64,
    misses: AtomicU64,
    observer: Option<Observer>,
    /// Zone fields by profile name, handed to every entry of that profile.
    fields: FxHashMap<String, Arc<ZoneField>>,
}

impl std::fmt::Debug for BcCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BcCache")
            .field("max_entries", &self.max_entries)
            .field("max_bytes", &self.max_bytes)
            .field("caps", &self.caps)
            .field("totals", &self.totals())
            .finish_non_exhaustive()
    }
}

impl BcCache {
    /// A cache holding at most `capacity` sub-networks (0 disables caching), with no
    /// byte bound and no caps.
    pub fn new(capacity: usize) -> Self {
        Self::bounded(capacity, usize::MAX, BcCaps::NONE)
    }

    /// A cache of at most `max_entries` sub-networks and `max_bytes` bytes, refusing
    /// boxes over `caps`.
    pub fn bounded(max_entries: usize, max_bytes: usize, caps: BcCaps) -> Self {
        Self {
            max_entries,
            max_bytes,
            caps,
            entries: Mutex::new(Entries::default()),
            clock: AtomicU64::new(0),
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
            observer: None,
            fields: FxHashMap::default(),
        }
    }

    /// Hands `field` (measured on the graph of `profile`) to the entries of that profile,
    /// so that their zone distances for its zone set are a lookup.
    pub fn with_zone_field(mut self, profile: &str, field: Arc<ZoneField>) -> Self {
        self.fields.insert(profile.to_owned(), field);
        self
    }

    fn field_of(&self, graph: &StreetGraph) -> Option<Arc<ZoneField>> {
        self.fields.get(&graph.report().profile).cloned()
    }

    /// Calls `f` on every event with the totals after it (metrics).
    pub fn observe(mut self, f: impl Fn(BcEvent, CacheTotals) + Send + Sync + 'static) -> Self {
        self.observer = Some(Box::new(f));
        self
    }

    /// The caps in force.
    pub fn caps(&self) -> BcCaps {
        self.caps
    }

    /// `(hits, misses)` so far.
    pub fn stats(&self) -> (u64, u64) {
        (
            self.hits.load(Ordering::Relaxed),
            self.misses.load(Ordering::Relaxed),
        )
    }

    /// Entries, bytes and running computations now.
    pub fn totals(&self) -> CacheTotals {
        let e = self.lock();
        Self::totals_of(&e)
    }

    fn totals_of(e: &Entries) -> CacheTotals {
        CacheTotals {
            entries: e.weights.len(),
            bytes: e.bytes,
            computing: e.slots.len() - e.weights.len(),
        }
    }

    /// Computed entries held now.
    pub fn len(&self) -> usize {
        self.totals().entries
    }

    /// True when nothing is cached.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Entries> {
        self.entries.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn emit(&self, event: BcEvent, totals: CacheTotals) {
        if let Some(f) = &self.observer {
            f(event, totals);
        }
    }

    /// The betweenness of `square` for the graph's profile, computed on a miss. Returns
    /// whether it was a hit. Never cancelled, but refused over the caps.
    pub fn get(
        &self,
        graph: &StreetGraph,
        square: SquareBox,
        mode: BcMode,
    ) -> (Arc<SubnetBc>, bool) {
        match self.get_until(graph, square, mode, &Cancel::never()) {
            Ok(r) => r,
            // Without caps nothing is refused; with caps, callers use `get_until`.
            Err(e) => panic!("BcCache::get: {e}; use get_until with caps"),
        }
    }

    /// [`BcCache::get`] for a query that may be cancelled: it waits for (or runs) the
    /// box's computation while `cancel` lives, and returns `Err(Cancelled)` soon after it
    /// is cancelled. A box over the caps is refused before any work.
    pub fn get_until(
        &self,
        graph: &StreetGraph,
        square: SquareBox,
        mode: BcMode,
        cancel: &Cancel,
    ) -> Result<(Arc<SubnetBc>, bool), BcError> {
        if let Err(e) = self.caps.admit(graph, &square) {
            self.emit(BcEvent::Refused, self.totals());
            return Err(e);
        }
        cancel.check()?;
        if self.max_entries == 0 {
            self.misses.fetch_add(1, Ordering::Relaxed);
            let sub = SubnetBc::compute_until(graph, square, mode, cancel)?
                .with_zone_field(self.field_of(graph));
            return Ok((Arc::new(sub), false));
        }
        let key: BoxKey = (
            graph.report().profile.clone(),
            square.bbox.to_array().map(|v| (v * 1e7).round() as i64),
            mode,
        );
        loop {
            cancel.check()?;
            let now = self.clock.fetch_add(1, Ordering::Relaxed);
            let (slot, mine) = {
                let mut e = self.lock();
                match e.slots.get(&key) {
                    Some(s) => (Arc::clone(s), false),
                    None => {
                        let s = Arc::new(Slot {
                            last_use: AtomicU64::new(now),
                            state: Mutex::new(SlotState::Pending(Cancel::shared(&Cancel::never()))),
                            ready: Condvar::new(),
                        });
                        e.slots.insert(key.clone(), Arc::clone(&s));
                        (s, true)
                    }
                }
            };
            slot.last_use.store(now, Ordering::Relaxed);
            if mine {
                return self.compute_into(graph, square, mode, cancel, &key, &slot);
            }
            // Someone else computes (or has computed) this box.
            let mut st = slot.state.lock().unwrap_or_else(|p| p.into_inner());
            let mut joined = false;
            loop {
                match &*st {
                    SlotState::Ready(v) => {
                        let v = Arc::clone(v);
                        drop(st);
                        self.hits.fetch_add(1, Ordering::Relaxed);
                        self.emit(BcEvent::Hit, self.totals());
                        return Ok((v, true));
                    }
                    SlotState::Abandoned => break,
                    SlotState::Pending(job) => {
                        if !joined {
                            job.join(cancel.clone());
                            joined = true;
                        }
                        if cancel.is_cancelled() {
                            return Err(BcError::Cancelled);
                        }
                        st = slot
                            .ready
                            .wait_timeout(st, WAIT_POLL)
                            .unwrap_or_else(|p| p.into_inner())
                            .0;
                    }
                }
            }
            // The computation we waited for was abandoned by everyone else: start again.
        }
    }

    fn compute_into(
        &self,
        graph: &StreetGraph,
        square: SquareBox,
        mode: BcMode,
        cancel: &Cancel,
        key: &BoxKey,
        slot: &Arc<Slot>,
    ) -> Result<(Arc<SubnetBc>, bool), BcError> {
        let job = match &*slot.state.lock().unwrap_or_else(|p| p.into_inner()) {
            SlotState::Pending(job) => job.clone(),
            _ => unreachable!("a new slot is pending"),
        };
        job.join(cancel.clone());
        match SubnetBc::compute_until(graph, square, mode, &job) {
            Ok(sub) => {
                let sub = Arc::new(sub.with_zone_field(self.field_of(graph)));
                let bytes = sub.heap_bytes();
                slot.set(SlotState::Ready(Arc::clone(&sub)));
                self.misses.fetch_add(1, Ordering::Relaxed);
                let (evicted, totals) = {
                    let mut e = self.lock();
                    e.weights.insert(key.clone(), bytes);
                    e.bytes += bytes;
                    let evicted = self.evict(&mut e);
                    (evicted, Self::totals_of(&e))
                };
                self.emit(
                    BcEvent::Computed {
                        ms: sub.compute_ms,
                        bytes,
                    },
                    totals,
                );
                if evicted > 0 {
                    self.emit(BcEvent::Evicted { entries: evicted }, totals);
                }
                Ok((sub, false))
            }
            Err(Cancelled) => {
                slot.set(SlotState::Abandoned);
                let totals = {
                    let mut e = self.lock();
                    if e.slots.get(key).is_some_and(|s| Arc::ptr_eq(s, slot)) {
                        e.slots.remove(key);
                    }
                    Self::totals_of(&e)
                };
                self.emit(BcEvent::Cancelled, totals);
                Err(BcError::Cancelled)
            }
        }
    }

    /// Evicts least recently used computed entries until within both bounds; returns
    /// how many went. An entry larger than the whole budget is not kept either.
    fn evict(&self, e: &mut Entries) -> usize {
        let mut n = 0;
        while e.bytes > self.max_bytes || e.weights.len() > self.max_entries {
            let Some(oldest) = e
                .weights
                .keys()
                .min_by_key(|k| e.slots[*k].last_use.load(Ordering::Relaxed))
                .cloned()
            else {
                break;
            };
            let w = e.weights.remove(&oldest).unwrap_or(0);
            e.bytes -= w;
            e.slots.remove(&oldest);
            n += 1;
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BuildOptions, LonLat, Profile, build_graph, read_pbf};
    use std::sync::OnceLock;

    fn graph() -> &'static StreetGraph {
        static G: OnceLock<StreetGraph> = OnceLock::new();
        G.get_or_init(|| {
            let bytes = include_bytes!("../../../tests/fixtures/delhi_ina.osm.pbf");
            let data = read_pbf(&bytes[..]).unwrap();
            build_graph(&data, &Profile::type1(), &BuildOptions::default()).unwrap()
        })
    }

    fn square(i: usize) -> SquareBox {
        let c = graph().bbox().center();
        SquareBox::new(LonLat::new(c.lon + 0.0005 * i as f64, c.lat), 800.0)
    }

    #[test]
    fn bounded_in_bytes_least_recently_used_out() {
        let g = graph();
        let bytes: Vec<usize> = (0..3)
            .map(|i| SubnetBc::compute(g, square(i), BcMode::Exact).heap_bytes())
            .collect();
        assert!(bytes.iter().all(|&b| b > 2_000), "{bytes:?} bytes");
        // Room for boxes 1 and 2 and half of box 0.
        let room = bytes[1] + bytes[2] + bytes[0] / 2;
        assert!(bytes[0] / 2 <= bytes[2], "{bytes:?}");
        let cache = BcCache::bounded(100, room, BcCaps::NONE);
        for i in 0..3 {
            cache.get(g, square(i), BcMode::Exact);
        }
        let t = cache.totals();
        assert_eq!(t.entries, 2, "{t:?}");
        assert!(t.bytes <= room);
        // Box 0 went first; box 2 is still there.
        assert!(cache.get(g, square(2), BcMode::Exact).1);
        assert!(!cache.get(g, square(0), BcMode::Exact).1);
        assert_eq!(cache.stats(), (1, 4));
    }

    #[test]
    fn caps_refuse_before_any_work() {
        let g = graph();
        let small = BcCache::bounded(
            8,
            usize::MAX,
            BcCaps {
                max_side_m: 500.0,
                max_nodes: usize::MAX,
            },
        );
        let err = small
            .get_until(g, square(0), BcMode::Exact, &Cancel::never())
            .unwrap_err();
        assert!(matches!(&err, BcError::TooBig(m) if m.contains("800 m") && m.contains("500 m")));
        let few = BcCache::bounded(
            8,
            usize::MAX,
            BcCaps {
                max_side_m: 1e6,
                max_nodes: 10,
            },
        );
        let err = few
            .get_until(g, square(0), BcMode::Exact, &Cancel::never())
            .unwrap_err();
        assert!(
            matches!(&err, BcError::TooBig(m) if m.contains("max_bc_nodes")),
            "{err}"
        );
        assert_eq!(few.stats(), (0, 0));
        assert!(few.is_empty());
    }

    #[test]
    fn a_cancelled_query_leaves_nothing_behind_and_a_retry_computes() {
        let g = graph();
        let cache = BcCache::new(8);
        let gone = Cancel::new();
        gone.cancel();
        assert_eq!(
            cache
                .get_until(g, square(1), BcMode::Exact, &gone)
                .unwrap_err(),
            BcError::Cancelled
        );
        assert_eq!(cache.totals(), CacheTotals::default());
        let (_, hit) = cache
            .get_until(g, square(1), BcMode::Exact, &Cancel::new())
            .unwrap();
        assert!(!hit);
    }

    #[test]
    fn concurrent_queries_share_one_computation() {
        let g = graph();
        let computed = Arc::new(AtomicU64::new(0));
        let c2 = Arc::clone(&computed);
        let cache = BcCache::new(8).observe(move |e, _| {
            if matches!(e, BcEvent::Computed { .. }) {
                c2.fetch_add(1, Ordering::Relaxed);
            }
        });
        std::thread::scope(|s| {
            for _ in 0..4 {
                s.spawn(|| cache.get_until(g, square(3), BcMode::Exact, &Cancel::new()));
            }
        });
        assert_eq!(computed.load(Ordering::Relaxed), 1);
        assert_eq!(cache.stats(), (3, 1));
    }

    #[test]
    fn a_waiter_that_is_cancelled_returns_while_the_other_query_goes_on() {
        let g = graph();
        let cache = BcCache::new(8);
        let first = Cancel::new();
        let second = Cancel::new();
        std::thread::scope(|s| {
            let a = s.spawn(|| cache.get_until(g, square(4), BcMode::Exact, &first));
            let b = s.spawn(|| {
                second.cancel();
                cache.get_until(g, square(4), BcMode::Exact, &second)
            });
            assert!(a.join().unwrap().is_ok());
            assert_eq!(b.join().unwrap().unwrap_err(), BcError::Cancelled);
        });
        assert_eq!(cache.len(), 1);
    }
}
