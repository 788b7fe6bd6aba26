//! Metrics gathered while the simulation runs (streaming, O(agents) memory), and their
//! assembly into [`Metrics`] when it ends (`Acc::into_metrics`).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::MAX_KINDS;
use crate::geom::{V2, dot, norm, normalize, sub};
use crate::scenario::{Resolved, Section};

/// Closest approach between two agents.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Approach {
    /// Smallest centre-to-centre distance, m.
    pub centre_m: f64,
    /// Smallest gap between the bodies (centre distance minus both radii; negative = overlap), m.
    pub gap_m: f64,
    /// When the smallest centre distance occurred, s.
    pub time_s: f64,
    /// The two agents (indices in the request) at that moment.
    pub agents: [usize; 2],
}

/// Per-agent metrics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentMetrics {
    /// Index in the request.
    pub agent: usize,
    /// Kind name.
    pub kind: String,
    /// Time to reach the goal (everyone starts at t = 0), s; `None` if it never arrived.
    pub travel_time_s: Option<f64>,
    /// Time at which the agent first crossed the section line, s (interpolated within the step).
    pub pass_time_s: Option<f64>,
    /// Time spent below `stop_speed_mps` before arriving (waiting/stopped), s.
    pub stopped_s: f64,
    /// Time spent with another agent closer than the shy distance (gap), s.
    pub below_shy_s: f64,
    /// Smallest gap to any other agent over the run, m (`None`: never had a neighbour in range).
    pub min_gap_m: Option<f64>,
}

/// Flow and density at the marked section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionMetrics {
    /// Section line `[x1, y1, x2, y2]`.
    pub line: [f64; 4],
    /// Length of the line, m.
    pub width_m: f64,
    /// Number of agents that crossed it.
    pub crossings: usize,
    /// First and last crossing time, s.
    pub first_pass_s: Option<f64>,
    /// Last crossing time, s.
    pub last_pass_s: Option<f64>,
    /// `(crossings - 1) / (last - first)`, agents/s (`None` for fewer than two crossings, or
    /// when they are so close in time that the rate is not a finite number).
    pub flow_agents_per_s: Option<f64>,
    /// The same per metre of section width, agents/(m s).
    pub specific_flow_per_m_s: Option<f64>,
    /// `crossings / simulated time`, agents/s.
    pub mean_flow_agents_per_s: f64,
    /// Density area: the rectangle reaching `depth_m` on both sides of the line, m^2.
    pub density_area_m2: f64,
    /// Mean agents per m^2 in that area over all steps.
    pub mean_density_per_m2: f64,
    /// Peak agents per m^2 in that area.
    pub peak_density_per_m2: f64,
}

/// Distribution of the distance between consecutive trajectory samples of moving (not yet
/// arrived) agents. Percentiles are read from a 1 mm histogram (error <= 0.5 mm).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spacing {
    /// Number of steps measured.
    pub count: u64,
    /// Smallest step length, m.
    pub min_m: f64,
    /// Smallest non-zero step length, m.
    pub min_nonzero_m: Option<f64>,
    /// Mean step length, m.
    pub mean_m: f64,
    /// Largest step length, m.
    pub max_m: f64,
    /// Percentiles `p1, p5, p10, p25, p50, p75, p90, p95, p99`, m.
    pub percentiles_m: BTreeMap<String, f64>,
    /// Fraction of steps shorter than 0.2 m (the study's claimed minimum spacing).
    pub fraction_below_0_2_m: f64,
    /// Histogram bin width, m.
    pub histogram_bin_m: f64,
    /// Counts per bin `[k * bin, (k + 1) * bin)`; the last bin also holds everything longer.
    pub histogram: Vec<u64>,
}

/// Body overlap over the run, measured on every state the trajectories record (`t = k dt`).
/// A body overlaps another when the centre distance is below the sum of the radii, a wall
/// when the distance from its centre to the segment is below its radius.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Overlap {
    /// Deepest overlap between two agents' bodies, m (0 when no two bodies ever touched).
    pub deepest_agent_m: f64,
    /// When it occurred, s.
    pub deepest_agent_time_s: Option<f64>,
    /// An agent of the deepest overlapping pair (index in the request).
    pub deepest_agent: Option<usize>,
    /// Deepest overlap of a body with a wall segment, m (0 when none ever touched one).
    pub deepest_wall_m: f64,
    /// When it occurred, s.
    pub deepest_wall_time_s: Option<f64>,
    /// Sum over agents of the time spent overlapping at least one other body, agent-s.
    pub agent_contact_s: f64,
    /// Sum over agents of the time spent overlapping a wall, agent-s.
    pub wall_contact_s: f64,
    /// Agents that ever overlapped another body.
    pub agents_ever_in_contact: usize,
}

/// All metrics of a run (the `meta.metrics` of the GeoJSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Number of agents.
    pub agents: usize,
    /// Number of agents that reached their goal.
    pub arrived: usize,
    /// Whether all did.
    pub all_arrived: bool,
    /// End time: the last arrival, s, when all agents arrived (`None` otherwise).
    pub end_time_s: Option<f64>,
    /// Last arrival among PMD kinds, s, when all PMDs arrived (`None` otherwise or without PMDs).
    pub pmd_end_time_s: Option<f64>,
    /// Last arrival among non-PMD kinds, s, when all of them arrived.
    pub pedestrian_end_time_s: Option<f64>,
    /// Mean travel time of the arrived agents, s.
    pub mean_travel_time_s: Option<f64>,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Steps run.
    pub steps: u64,
    /// Time step, s.
    pub dt_s: f64,
    /// Shy distance used, m (gap between bodies).
    pub shy_distance_m: f64,
    /// Sum over agents of the time spent below the shy distance, agent-s.
    pub time_below_shy_s: f64,
    /// The same for PMD kinds only.
    pub pmd_time_below_shy_s: f64,
    /// Sum over agents of the stopped/waiting time, agent-s.
    pub stopped_time_s: f64,
    /// Stop speed threshold, m/s.
    pub stop_speed_mps: f64,
    /// Closest approach over all pairs (by centre distance).
    pub closest_approach: Option<Approach>,
    /// Body overlap (agent-agent and agent-wall).
    pub overlap: Overlap,
    /// Closest approach per pair of kinds, key `"kindA-kindB"` (names sorted).
    pub closest_by_kinds: BTreeMap<String, Approach>,
    /// Agent pairs farther apart than this were not examined (grid mode), m; `None` = all pairs.
    pub approach_search_radius_m: Option<f64>,
    /// Section flow/density, when a section was given.
    pub section: Option<SectionMetrics>,
    /// Consecutive-sample spacing.
    pub spacing: Spacing,
    /// Per agent.
    pub per_agent: Vec<AgentMetrics>,
}

impl Metrics {
    /// Agents that crossed the section line (each counted once).
    pub fn section_crossings(&self) -> usize {
        self.per_agent
            .iter()
            .filter(|a| a.pass_time_s.is_some())
            .count()
    }

    /// Steady-state specific flow through the section, agents/(m s): the crossing times of the
    /// agents that crossed it, sorted, without the first and last 10 % (the crowd's build-up
    /// and tail), as `(crossings between) / (time between) / width_m`. `None` below 10
    /// crossings or when the kept crossings span no time.
    pub fn steady_specific_flow(&self, width_m: f64) -> Option<f64> {
        let mut t: Vec<f64> = self
            .per_agent
            .iter()
            .filter_map(|a| a.pass_time_s)
            .collect();
        if t.len() < 10 {
            return None;
        }
        t.sort_by(f64::total_cmp);
        let (a, z) = (t.len() / 10, t.len() - t.len() / 10 - 1);
        let span = t[z] - t[a];
        (span > 0.0).then(|| (z - a) as f64 / span / width_m)
    }
}

const FINE_BIN: f64 = 0.001;
const FINE_BINS: usize = 20_000;
const COARSE_BIN: f64 = 0.05;

#[derive(Debug, Clone)]
pub(crate) struct SpacingAcc {
    fine: Vec<u64>,
    count: u64,
    sum: f64,
    min: f64,
    min_nz: f64,
    max: f64,
}

impl SpacingAcc {
    pub(crate) fn new() -> Self {
        SpacingAcc {
            fine: vec![0; FINE_BINS + 1],
            count: 0,
            sum: 0.0,
            min: f64::INFINITY,
            min_nz: f64::INFINITY,
            max: 0.0,
        }
    }
    #[inline]
    pub(crate) fn add(&mut self, d: f64) {
        let b = ((d / FINE_BIN) as usize).min(FINE_BINS);
        self.fine[b] += 1;
        self.count += 1;
        self.sum += d;
        self.min = self.min.min(d);
        if d > 0.0 {
            self.min_nz = self.min_nz.min(d);
        }
        self.max = self.max.max(d);
    }
    pub(crate) fn finish(&self) -> Spacing {
        let mut percentiles = BTreeMap::new();
        if self.count > 0 {
            for p in [1u32, 5, 10, 25, 50, 75, 90, 95, 99] {
                let target = ((p as f64 / 100.0) * self.count as f64).ceil().max(1.0) as u64;
                let mut acc = 0;
                let mut val = self.max;
                for (b, c) in self.fine.iter().enumerate() {
                    acc += c;
                    if acc >= target {
                        val = if b == FINE_BINS {
                            self.max
                        } else {
                            // max/min rather than clamp: never panics, even if a NaN
                            // step length (which the simulation does not produce) slipped in
                            ((b as f64 + 0.5) * FINE_BIN).max(self.min).min(self.max)
                        };
                        break;
                    }
                }
                percentiles.insert(format!("p{p}"), val);
            }
        }
        let below: u64 = self.fine[..(0.2 / FINE_BIN).round() as usize].iter().sum();
        let per = (COARSE_BIN / FINE_BIN).round() as usize;
        let nbins = ((self.max / COARSE_BIN).floor() as usize + 1).min(FINE_BINS / per);
        let mut hist = vec![0u64; nbins.max(1)];
        for (b, c) in self.fine.iter().enumerate() {
            let k = (b / per).min(hist.len() - 1);
            hist[k] += c;
        }
        Spacing {
            count: self.count,
            min_m: if self.count > 0 { self.min } else { 0.0 },
            min_nonzero_m: self.min_nz.is_finite().then_some(self.min_nz),
            mean_m: if self.count > 0 {
                self.sum / self.count as f64
            } else {
                0.0
            },
            max_m: self.max,
            percentiles_m: percentiles,
            fraction_below_0_2_m: if self.count > 0 {
                below as f64 / self.count as f64
            } else {
                0.0
            },
            histogram_bin_m: COARSE_BIN,
            histogram: hist,
        }
    }
}

/// Running minimum per pair of kinds.
#[derive(Debug, Clone)]
pub(crate) struct PairMin {
    pub centre: f64,
    pub time: f64,
    pub agents: [usize; 2],
}

#[derive(Debug, Clone)]
pub(crate) struct Acc {
    pub stopped: Vec<f64>,
    pub below_shy: Vec<f64>,
    pub min_gap: Vec<f64>,
    pub pass_time: Vec<Option<f64>>,
    /// `kinds x kinds`, index `a * MAX_KINDS + b` with `a <= b`.
    pub pair: Vec<Option<PairMin>>,
    pub overall: Option<PairMin>,
    pub spacing: SpacingAcc,
    pub density_sum: f64,
    pub density_peak: f64,
    pub density_samples: u64,
    /// Deepest agent overlap so far: (depth m, time s, agent).
    pub deepest_agent: Option<(f64, f64, usize)>,
    /// Deepest wall overlap so far: (depth m, time s).
    pub deepest_wall: Option<(f64, f64)>,
    /// Per agent, time overlapping another body, s.
    pub agent_contact: Vec<f64>,
    pub wall_contact_s: f64,
}

impl Acc {
    pub(crate) fn new(n: usize) -> Self {
        Acc {
            stopped: vec![0.0; n],
            below_shy: vec![0.0; n],
            min_gap: vec![f64::INFINITY; n],
            pass_time: vec![None; n],
            pair: vec![None; MAX_KINDS * MAX_KINDS],
            overall: None,
            spacing: SpacingAcc::new(),
            density_sum: 0.0,
            density_peak: 0.0,
            density_samples: 0,
            deepest_agent: None,
            deepest_wall: None,
            agent_contact: vec![0.0; n],
            wall_contact_s: 0.0,
        }
    }

    pub(crate) fn pair_improves(&self, a: usize, b: usize, centre: f64) -> bool {
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.pair[a * MAX_KINDS + b]
            .as_ref()
            .is_none_or(|p| centre < p.centre)
    }

    pub(crate) fn pair_update(
        &mut self,
        a: usize,
        b: usize,
        centre: f64,
        time: f64,
        agents: [usize; 2],
    ) {
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        let slot = &mut self.pair[a * MAX_KINDS + b];
        if slot.as_ref().is_none_or(|p| centre < p.centre) {
            *slot = Some(PairMin {
                centre,
                time,
                agents,
            });
        }
    }
}

/// What the metrics need to know about a finished run besides the accumulators.
#[derive(Debug)]
pub(crate) struct RunFacts<'a> {
    pub r: &'a Resolved,
    /// Arrival time per agent, s.
    pub arrival: &'a [Option<f64>],
    pub is_pmd: &'a [bool],
    /// Body radius per agent, m.
    pub radius: &'a [f64],
    pub section: Option<Section>,
    /// Simulated time, s.
    pub sim_time: f64,
    pub steps: u64,
}

impl Acc {
    /// Count the agents `ids` (positions `pos`) in the density area of `sec` at one step.
    pub(crate) fn observe_density(&mut self, sec: &Section, pos: &[V2], ids: &[u32]) {
        let a = [sec.line[0], sec.line[1]];
        let (u, len) = normalize(sub([sec.line[2], sec.line[3]], a));
        let area = len * 2.0 * sec.depth_m;
        if area > 0.0 {
            let mut c = 0usize;
            for &i in ids {
                let r = sub(pos[i as usize], a);
                let along = dot(r, u);
                let across = r[0] * u[1] - r[1] * u[0];
                if (0.0..=len).contains(&along) && across.abs() <= sec.depth_m {
                    c += 1;
                }
            }
            let d = c as f64 / area;
            self.density_sum += d;
            self.density_peak = self.density_peak.max(d);
            self.density_samples += 1;
        }
    }

    /// The run's [`Metrics`]: end and pass-by times, closest approaches, section flow and
    /// density, sample spacing, per agent.
    pub(crate) fn into_metrics(self, run: &RunFacts<'_>) -> Metrics {
        let n = run.arrival.len();
        let arrived = run.arrival.iter().filter(|a| a.is_some()).count();
        let last = |sel: &dyn Fn(usize) -> bool| -> Option<f64> {
            let mut any = false;
            let mut m: f64 = 0.0;
            for i in 0..n {
                if sel(i) {
                    any = true;
                    m = m.max(run.arrival[i]?);
                }
            }
            any.then_some(m)
        };
        let end = last(&|_| true);
        let pmd_end = last(&|i| run.is_pmd[i]);
        let ped_end = last(&|i| !run.is_pmd[i]);
        let travel: Vec<f64> = run.arrival.iter().flatten().copied().collect();
        let per_agent: Vec<AgentMetrics> = (0..n)
            .map(|i| AgentMetrics {
                agent: i,
                kind: run.r.kind_names[run.r.kind_idx[i]].clone(),
                travel_time_s: run.arrival[i],
                pass_time_s: self.pass_time[i],
                stopped_s: self.stopped[i],
                below_shy_s: self.below_shy[i],
                min_gap_m: self.min_gap[i].is_finite().then_some(self.min_gap[i]),
            })
            .collect();
        let nk = run.r.kind_names.len();
        let mut by_kinds = std::collections::BTreeMap::new();
        for a in 0..nk {
            for b in a..nk {
                if let Some(p) = &self.pair[a * MAX_KINDS + b] {
                    let (na, nb) = (&run.r.kind_names[a], &run.r.kind_names[b]);
                    let key = if na <= nb {
                        format!("{na}-{nb}")
                    } else {
                        format!("{nb}-{na}")
                    };
                    by_kinds.insert(
                        key,
                        Approach {
                            centre_m: p.centre,
                            gap_m: p.centre
                                - run.r.kind_types[a].radius
                                - run.r.kind_types[b].radius,
                            time_s: p.time,
                            agents: p.agents,
                        },
                    );
                }
            }
        }
        let closest = self.overall.as_ref().map(|p| Approach {
            centre_m: p.centre,
            gap_m: p.centre - run.radius[p.agents[0]] - run.radius[p.agents[1]],
            time_s: p.time,
            agents: p.agents,
        });
        let section = run.section.map(|sec| {
            let mut passes: Vec<f64> = self.pass_time.iter().flatten().copied().collect();
            passes.sort_by(f64::total_cmp);
            let width = norm(sub([sec.line[2], sec.line[3]], [sec.line[0], sec.line[1]]));
            // `None` also when the crossings are so close in time that the rate overflows
            let flow = if passes.len() >= 2 {
                let span = passes[passes.len() - 1] - passes[0];
                (span > 0.0)
                    .then(|| (passes.len() - 1) as f64 / span)
                    .filter(|f| f.is_finite())
            } else {
                None
            };
            SectionMetrics {
                line: sec.line,
                width_m: width,
                crossings: passes.len(),
                first_pass_s: passes.first().copied(),
                last_pass_s: passes.last().copied(),
                flow_agents_per_s: flow,
                specific_flow_per_m_s: flow.map(|f| f / width).filter(|f| f.is_finite()),
                mean_flow_agents_per_s: if run.sim_time > 0.0 {
                    passes.len() as f64 / run.sim_time
                } else {
                    0.0
                },
                density_area_m2: width * 2.0 * sec.depth_m,
                mean_density_per_m2: if self.density_samples > 0 {
                    self.density_sum / self.density_samples as f64
                } else {
                    0.0
                },
                peak_density_per_m2: self.density_peak,
            }
        });
        Metrics {
            agents: n,
            arrived,
            all_arrived: arrived == n,
            end_time_s: end,
            pmd_end_time_s: pmd_end,
            pedestrian_end_time_s: ped_end,
            mean_travel_time_s: (!travel.is_empty())
                .then(|| travel.iter().sum::<f64>() / travel.len() as f64),
            sim_time_s: run.sim_time,
            steps: run.steps,
            dt_s: run.r.dt,
            shy_distance_m: run.r.shy,
            time_below_shy_s: self.below_shy.iter().sum(),
            pmd_time_below_shy_s: (0..n)
                .filter(|&i| run.is_pmd[i])
                .map(|i| self.below_shy[i])
                .sum(),
            stopped_time_s: self.stopped.iter().sum(),
            stop_speed_mps: run.r.stop_speed,
            closest_approach: closest,
            overlap: Overlap {
                deepest_agent_m: self.deepest_agent.map_or(0.0, |d| d.0),
                deepest_agent_time_s: self.deepest_agent.map(|d| d.1),
                deepest_agent: self.deepest_agent.map(|d| d.2),
                deepest_wall_m: self.deepest_wall.map_or(0.0, |d| d.0),
                deepest_wall_time_s: self.deepest_wall.map(|d| d.1),
                agent_contact_s: self.agent_contact.iter().sum(),
                wall_contact_s: self.wall_contact_s,
                agents_ever_in_contact: self.agent_contact.iter().filter(|&&t| t > 0.0).count(),
            },
            closest_by_kinds: by_kinds,
            approach_search_radius_m: (!run.r.exact).then_some(run.r.cutoff),
            section,
            spacing: self.spacing.finish(),
            per_agent,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spacing_stats() {
        let mut s = SpacingAcc::new();
        for k in 0..100 {
            s.add(k as f64 * 0.01);
        }
        let r = s.finish();
        assert_eq!(r.count, 100);
        assert_eq!(r.min_m, 0.0);
        assert!((r.min_nonzero_m.unwrap() - 0.01).abs() < 1e-12);
        assert!(
            (r.percentiles_m["p50"] - 0.49).abs() < 0.002,
            "{:?}",
            r.percentiles_m
        );
        assert!((r.fraction_below_0_2_m - 0.2).abs() < 0.011);
        assert_eq!(r.histogram.iter().sum::<u64>(), 100);
    }
}
