//! Parameter sweeps: presets x PMD types x crowd sizes (x seeds), Table-3-like rows.

use serde::{Deserialize, Serialize};

use crate::presets::{PresetOptions, build_with};
use crate::scenario::{Limits, Model};
use crate::{Result, run};

/// What to sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Preset names.
    pub presets: Vec<String>,
    /// PMD kinds, e.g. `["type1", "type2"]`.
    pub pmd_types: Vec<String>,
    /// Numbers of pedestrians; `null` = the preset's default.
    #[serde(default = "default_crowds")]
    pub crowd_sizes: Vec<Option<usize>>,
    /// Placement seeds (default `[1]`).
    #[serde(default = "default_seeds")]
    pub seeds: Vec<u64>,
    /// Model (default `paper`).
    #[serde(default)]
    pub model: Model,
}

fn default_crowds() -> Vec<Option<usize>> {
    vec![None]
}
fn default_seeds() -> Vec<u64> {
    vec![1]
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRow {
    /// Preset name.
    pub preset: String,
    /// PMD kind.
    pub pmd_type: String,
    /// Seed.
    pub seed: u64,
    /// Pedestrians in the scene.
    pub pedestrians: usize,
    /// PMDs in the scene.
    pub pmds: usize,
    /// End time (last arrival of anyone), s, if all arrived.
    pub end_time_s: Option<f64>,
    /// Last arrival among the agents that arrived, s (a lower bound when not all arrived).
    pub last_arrival_s: Option<f64>,
    /// Last PMD arrival, s, if all PMDs arrived.
    pub pmd_end_time_s: Option<f64>,
    /// Mean PMD travel time, s.
    pub mean_pmd_travel_s: Option<f64>,
    /// Agents that arrived / total.
    pub arrived: usize,
    /// Total agents.
    pub agents: usize,
    /// Smallest PMD-pedestrian gap, m.
    pub min_pmd_pedestrian_gap_m: Option<f64>,
    /// PMD agent-seconds below the shy distance.
    pub pmd_time_below_shy_s: f64,
    /// Flow through the section, agents/s.
    pub flow_agents_per_s: Option<f64>,
    /// Smallest non-zero consecutive-sample spacing, m.
    pub min_spacing_m: Option<f64>,
}

/// Run every combination; `progress(done, total)` is called after each run (and once with 0).
pub fn sweep(
    spec: &SweepSpec,
    limits: &Limits,
    mut progress: impl FnMut(usize, usize),
) -> Result<Vec<SweepRow>> {
    let total =
        spec.presets.len() * spec.pmd_types.len() * spec.crowd_sizes.len() * spec.seeds.len();
    let mut rows = Vec::with_capacity(total);
    progress(0, total);
    for p in &spec.presets {
        for t in &spec.pmd_types {
            for c in &spec.crowd_sizes {
                for &seed in &spec.seeds {
                    let s = build_with(
                        p,
                        t,
                        &PresetOptions {
                            pedestrians: *c,
                            pmds: None,
                            seed,
                            model: spec.model,
                        },
                    )?;
                    let out = run(&s, limits)?;
                    let m = &out.metrics;
                    let pmd_travel: Vec<f64> = out
                        .agents
                        .iter()
                        .filter(|a| a.is_pmd)
                        .filter_map(|a| a.arrival_s)
                        .collect();
                    let key = if t.as_str() <= "pedestrian" {
                        format!("{t}-pedestrian")
                    } else {
                        format!("pedestrian-{t}")
                    };
                    rows.push(SweepRow {
                        preset: p.clone(),
                        pmd_type: t.clone(),
                        seed,
                        pedestrians: s.agents.iter().filter(|a| a.kind == "pedestrian").count(),
                        pmds: out.agents.iter().filter(|a| a.is_pmd).count(),
                        end_time_s: m.end_time_s,
                        pmd_end_time_s: m.pmd_end_time_s,
                        last_arrival_s: out
                            .agents
                            .iter()
                            .filter_map(|a| a.arrival_s)
                            .reduce(f64::max),
                        mean_pmd_travel_s: (!pmd_travel.is_empty())
                            .then(|| pmd_travel.iter().sum::<f64>() / pmd_travel.len() as f64),
                        arrived: m.arrived,
                        agents: m.agents,
                        min_pmd_pedestrian_gap_m: m.closest_by_kinds.get(&key).map(|a| a.gap_m),
                        pmd_time_below_shy_s: m.pmd_time_below_shy_s,
                        flow_agents_per_s: m.section.as_ref().and_then(|s| s.flow_agents_per_s),
                        min_spacing_m: m.spacing.min_nonzero_m,
                    });
                    progress(rows.len(), total);
                }
            }
        }
    }
    Ok(rows)
}
