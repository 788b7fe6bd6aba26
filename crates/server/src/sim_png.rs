//! PNGs of simulation runs: a [`shyway_sim::Outcome`] as the plain data that
//! [`shyway_render::trajectories`] draws (neither crate knows the other).

use shyway_render::trajectories::{Scene, Track};
use shyway_sim::Outcome;

/// The picture's view of a run: every agent's samples, kind and group, the obstacles and the
/// section line.
pub fn scene(out: &Outcome) -> Scene<'_> {
    Scene {
        tracks: out
            .agents
            .iter()
            .map(|a| Track {
                samples: &a.samples,
                kind: &a.kind,
                group: a.group,
            })
            .collect(),
        obstacles: &out.obstacles,
        section: out.section.map(|s| s.line),
    }
}

/// The Fig. 6-style PNG of `out`, `width` x `height` pixels (clamped, see
/// [`shyway_render::trajectories_png`]).
pub fn trajectories_png(out: &Outcome, width: u32, height: u32) -> Vec<u8> {
    shyway_render::trajectories_png(&scene(out), width, height)
}
