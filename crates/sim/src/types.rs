//! Agent kinds: the Table 2 factors, desired speed and radius of each kind.
//!
//! Three kinds are built in; a scenario may add or override kinds through its `types` table
//! (a JSON object `name -> AgentType`).
//!
//! | kind | desired speed | radius | goal | ped. repulsive | space repulsive | social | obstacle |
//! |---|---|---|---|---|---|---|---|
//! | `pedestrian` | 1.3 m/s | 0.30 m | 1 | 1.5 | 1 | 5.1 | 10 |
//! | `type1` (slow, small PMD) | 1.6 m/s | 0.35 m | 1 | 1.5 | 1 | 5.1 | 10 |
//! | `type2` (fast, space taking PMD) | 2.8 m/s | 0.50 m | 0.7 | 3.0 | 2.1 | 6.6 | 18 |
//!
//! The factors are the study's Table 2 (its Type-1 row equals pysocialforce's defaults, which is why
//! pedestrians use it too). The study gives no speeds or sizes: 1.3 m/s is its own "maximum desired
//! speed" of pedestrians, 1.6 m/s (~6 km/h) is the sidewalk speed limit of slow PMDs such as
//! electric wheelchairs, 2.8 m/s (~10 km/h) is a moderate e-scooter speed in a shared space;
//! 0.35 m is pysocialforce's agent radius, 0.5 m a scooter with rider.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// The five Table 2 factors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Factors {
    /// Goal attractive (relaxation towards the desired velocity).
    pub goal: f64,
    /// Pedestrian repulsive (elliptical Helbing-Molnar potential).
    pub ped_repulsive: f64,
    /// Space repulsive (`a exp(-d/b)` from every obstacle segment).
    pub space_repulsive: f64,
    /// Social (Moussaid 2009 interaction force).
    pub social: f64,
    /// Obstacle (force from the nearest obstacle).
    pub obstacle: f64,
}

impl Factors {
    /// Table 2, Type-1 (= pysocialforce defaults).
    pub const TYPE1: Factors = Factors {
        goal: 1.0,
        ped_repulsive: 1.5,
        space_repulsive: 1.0,
        social: 5.1,
        obstacle: 10.0,
    };
    /// Table 2, Type-2.
    pub const TYPE2: Factors = Factors {
        goal: 0.7,
        ped_repulsive: 3.0,
        space_repulsive: 2.1,
        social: 6.6,
        obstacle: 18.0,
    };
}

fn default_max_speed_factor() -> f64 {
    1.3
}

/// One kind of agent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentType {
    /// Desired speed `v0` in m/s (paper model; pysocialforce uses 1.3 x the initial speed instead).
    pub desired_speed: f64,
    /// Body radius in m (wall/obstacle distances of the paper model, gaps in the metrics).
    pub radius: f64,
    /// Maximum speed = this x desired speed (paper model). Default 1.3.
    #[serde(default = "default_max_speed_factor")]
    pub max_speed_factor: f64,
    /// Table 2 factors.
    pub factors: Factors,
    /// Whether the kind counts as a PMD in the metrics (`pmd_end_time_s`, PMD-pedestrian gaps).
    #[serde(default)]
    pub is_pmd: bool,
}

/// Built-in kinds (see the module docs).
pub fn builtin_types() -> BTreeMap<String, AgentType> {
    let mut m = BTreeMap::new();
    m.insert(
        "pedestrian".to_string(),
        AgentType {
            desired_speed: 1.3,
            radius: 0.3,
            max_speed_factor: 1.3,
            factors: Factors::TYPE1,
            is_pmd: false,
        },
    );
    m.insert(
        "type1".to_string(),
        AgentType {
            desired_speed: 1.6,
            radius: 0.35,
            max_speed_factor: 1.3,
            factors: Factors::TYPE1,
            is_pmd: true,
        },
    );
    m.insert(
        "type2".to_string(),
        AgentType {
            desired_speed: 2.8,
            radius: 0.5,
            max_speed_factor: 1.3,
            factors: Factors::TYPE2,
            is_pmd: true,
        },
    );
    m
}

impl AgentType {
    pub(crate) fn validate(&self, name: &str) -> crate::Result<()> {
        let bad = |reason: &str| crate::SimError::BadType {
            name: name.to_string(),
            reason: reason.to_string(),
        };
        let f = &self.factors;
        let all = [
            self.desired_speed,
            self.radius,
            self.max_speed_factor,
            f.goal,
            f.ped_repulsive,
            f.space_repulsive,
            f.social,
            f.obstacle,
        ];
        if all.iter().any(|v| !v.is_finite()) {
            return Err(bad("all values must be finite"));
        }
        if !(0.0..=50.0).contains(&self.desired_speed) {
            return Err(bad("desired_speed must be in [0, 50] m/s"));
        }
        if !(0.0..=5.0).contains(&self.radius) {
            return Err(bad("radius must be in [0, 5] m"));
        }
        if !(1.0..=10.0).contains(&self.max_speed_factor) {
            return Err(bad("max_speed_factor must be in [1, 10]"));
        }
        if [
            f.goal,
            f.ped_repulsive,
            f.space_repulsive,
            f.social,
            f.obstacle,
        ]
        .iter()
        .any(|v| !(0.0..=1000.0).contains(v))
        {
            return Err(bad("factors must be in [0, 1000]"));
        }
        Ok(())
    }
}
