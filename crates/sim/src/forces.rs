//! The force terms of both models, as pure functions (unit-tested against hand-computed values).
//!
//! All functions return accelerations in m/s^2 *before* the Table 2 factor is applied, unless the
//! doc says otherwise.

/// The study's extended social force model, equations (4)-(10), plus Moussaid 2009/2010.
///
/// Per agent *i* of kind *T* (Table 2 factors `T.goal`, `T.ped_repulsive`, ...):
///
/// ```text
/// dv_i/dt = T.goal            * (v0_i e_i - v_i) / tau_i                        (4)
///         + T.ped_repulsive   * sum_j w(e_i, f_ij) f_ij(r_ij)                   (6)  Helbing-Molnar
///         + T.space_repulsive * sum_segments a exp(-(d_iS - R_i)/b) n_iS         (5)
///         + T.social          * sum_j f^soc_ij                                  Moussaid 2009
///         + T.obstacle        * exp(-(d_iO - R_i)/0.2) n_iO   (nearest obstacle O only)
///         + f_att + f_vis + f_rep                                               (7)-(9) Moussaid 2010
///         + noise (optional)
/// ```
///
/// * (6): `V(b) = V0 exp(-b/sigma)`, `V0 = 2.1 m^2/s^2`, `sigma = 0.3 m`, `2b` from (6c) with
///   `s_j = |v_j| dt_p e_j` (`e_j` = j's desired direction, `dt_p = 0.4 s` as in pysocialforce's
///   PedPedPotential); the gradient is analytic. Field of view weighting: `w = 1` when the source
///   lies within 100 deg of i's desired direction, else 0.5 (Helbing & Molnar 1995, pysocialforce's
///   `fov_phi` / `fov_factor`).
/// * Optional, not in the study (`Scenario::anisotropy`, off by default): the (6) and Moussaid
///   2009 terms from j are further multiplied by `lambda + (1 - lambda) (1 + cos phi) / 2`, `phi`
///   the angle between `e_i` and the direction to j (Helbing & Johansson 2009). Applied in the
///   simulation's neighbour loop, not in these functions.
/// * (5): `a = 10 m/s^2`, `b = 0.1 m`, `d_iS` = distance to the nearest point of each segment
///   (so a wall is never "sampled"); cut off beyond `d - R > 2 m` (`a e^-20 = 2e-8`).
/// * Obstacle force: like pysocialforce's (`sigma = 0.2 m`, range 3 m beyond the body), but from the
///   exact nearest point of the nearest segment only, so it does not depend on any sampling.
/// * Moussaid 2009 social force with `lambda = 2`, `gamma = 0.35`, `n = 2`, `n' = 3` and the angle
///   wrapped to (-pi, pi] (pysocialforce does not wrap it, see [`crate::forces::pysf`]).
/// * Group forces (Moussaid 2010, `beta1 = 4`, `beta2 = 3`, `beta3 = 1`, vision half-angle 90 deg):
///   coherence `3 U_i` when i is farther than `(N-1)/2` m from the group's centre of mass;
///   gaze `-4 alpha_i v_i` with `alpha_i` the head rotation (rad) beyond 90 deg needed to see the
///   centre of mass of the other members; repulsion `-1 W_ik` (away from k) for every member k whose
///   body is closer than 0.2 m (centre distance `< R_i + R_k + 0.2`). The paper prints (9) with a
///   `+` sign and `W_ik` pointing from i to k, which would attract; Moussaid's force repels.
/// * Body contact (not in the study; Helbing, Farkas & Vicsek 2000): when two bodies or a body
///   and a wall overlap by `g > 0`, a compression force `k g` along the normal and a sliding
///   friction `kappa g dv_t` along the tangent, `k = 1.2e5 kg/s^2`, `kappa = 2.4e5 kg/(m s)`,
///   `m = 80 kg` ([`paper::contact`], [`paper::wall_contact`]). No Table 2 factor applies. These
///   forces are stiff, so the simulation integrates them in sub-steps of at most
///   [`paper::CONTACT_SUBSTEP_S`] for the agents that may touch within the step, holding the
///   other forces at their value at the start of the step (multiple time stepping).
pub mod paper {
    use crate::geom::{V2, dot, norm, normalize, scale, sub};

    /// Relaxation time default, s (paper: 0.5 s).
    pub const TAU: f64 = 0.5;
    /// Pedestrian potential strength, m^2/s^2.
    pub const V0: f64 = 2.1;
    /// Pedestrian potential range, m.
    pub const SIGMA: f64 = 0.3;
    /// Step-width time of the elliptical potential, s.
    pub const PED_STEP_S: f64 = 0.4;
    /// Field of view half-angle, degrees, and out-of-view weight.
    pub const FOV_PHI_DEG: f64 = 100.0;
    /// Weight of sources outside the field of view.
    pub const FOV_OUT: f64 = 0.5;
    /// Wall force strength, m/s^2.
    pub const WALL_A: f64 = 10.0;
    /// Wall force range, m.
    pub const WALL_B: f64 = 0.1;
    /// Wall force ignored beyond this body-to-wall distance, m.
    pub const WALL_RANGE: f64 = 2.0;
    /// Obstacle force range constant, m.
    pub const OBST_SIGMA: f64 = 0.2;
    /// Obstacle force ignored beyond this body-to-obstacle distance, m.
    pub const OBST_RANGE: f64 = 3.0;
    /// Moussaid 2009 constants.
    pub const LAMBDA: f64 = 2.0;
    /// Moussaid 2009 gamma.
    pub const GAMMA: f64 = 0.35;
    /// Moussaid 2009 n.
    pub const N: f64 = 2.0;
    /// Moussaid 2009 n'.
    pub const N_PRIME: f64 = 3.0;
    /// Moussaid 2010 gaze strength.
    pub const BETA1: f64 = 4.0;
    /// Moussaid 2010 coherence strength.
    pub const BETA2: f64 = 3.0;
    /// Moussaid 2010 repulsion strength.
    pub const BETA3: f64 = 1.0;
    /// Vision half-angle for the gaze force, degrees.
    pub const GAZE_PHI_DEG: f64 = 90.0;
    /// Group repulsion acts when bodies are closer than this, m.
    pub const GROUP_REP_GAP: f64 = 0.2;

    /// Body compression constant `k` of Helbing, Farkas & Vicsek 2000 ("Simulating dynamical
    /// features of escape panic", Nature 407), kg/s^2.
    pub const BODY_K: f64 = 1.2e5;
    /// Sliding friction constant `kappa` of Helbing, Farkas & Vicsek 2000, kg/(m s).
    pub const FRICTION_KAPPA: f64 = 2.4e5;
    /// Mass of every agent in the contact forces, kg (Helbing, Farkas & Vicsek's 80 kg; the
    /// study gives no masses, so PMDs use it too: the contact acceleration `k/m` is the same for
    /// every kind).
    pub const MASS_KG: f64 = 80.0;
    /// Longest sub-step of the contact forces, s. The stiffest mode is an agent pressed by six
    /// neighbours (hexagonal packing): `omega = sqrt(6 k / m) = 95 rad/s`; symplectic Euler is
    /// stable for `omega h < 2`, so `h <= 0.01 s` keeps `omega h <= 0.95`. The friction term,
    /// `kappa g / m` = 60 s^-1 at 2 cm overlap, needs `h < 2 / 60 = 0.033 s`.
    pub const CONTACT_SUBSTEP_S: f64 = 0.01;
    /// Overlap beyond which positions are projected apart (see the simulation's contact
    /// sub-steps), m. Below it only the Helbing-Farkas-Vicsek forces act.
    pub const PROJECT_ABOVE_M: f64 = 0.01;

    /// Helbing-Farkas-Vicsek body force on i from j (acceleration, m/s^2): with
    /// `g = max(R_i + R_j - d_ij, 0)`, `n_ij = (p_i - p_j) / d_ij`, `t_ij` = `n_ij` turned by
    /// +90 deg, `f = (k g n_ij + kappa g ((v_j - v_i) . t_ij) t_ij) / m`. Zero when the bodies do
    /// not touch. `n_tie` is the direction used when the centres coincide. Antisymmetric:
    /// the force on j from i is exactly the negative.
    #[inline]
    pub fn contact(p_i: V2, v_i: V2, r_i: f64, p_j: V2, v_j: V2, r_j: f64, n_tie: V2) -> V2 {
        contact_with(p_i, v_i, r_i, p_j, v_j, r_j, n_tie, FRICTION_KAPPA)
    }

    /// [`contact`] with the sliding friction constant `kappa`, kg/(m s) (0: no friction, see
    /// `Scenario::body_friction`).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn contact_with(
        p_i: V2,
        v_i: V2,
        r_i: f64,
        p_j: V2,
        v_j: V2,
        r_j: f64,
        n_tie: V2,
        kappa: f64,
    ) -> V2 {
        let (n, d) = normalize(sub(p_i, p_j));
        let g = r_i + r_j - d;
        if g <= 0.0 {
            return [0.0, 0.0];
        }
        let n = if d > 0.0 { n } else { n_tie };
        let t = [-n[1], n[0]];
        let dvt = dot(sub(v_j, v_i), t);
        let a = BODY_K * g / MASS_KG;
        let b = kappa * g * dvt / MASS_KG;
        [a * n[0] + b * t[0], a * n[1] + b * t[1]]
    }

    /// Helbing-Farkas-Vicsek wall contact on a body of radius `r` at `p` moving at `v`, `q` the
    /// nearest point of the wall (acceleration, m/s^2): `g = max(r - d, 0)`,
    /// `f = (k g n - kappa g (v . t) t) / m`. Zero when the centre lies on the wall (no
    /// direction).
    #[inline]
    pub fn wall_contact(p: V2, v: V2, r: f64, q: V2) -> V2 {
        wall_contact_with(p, v, r, q, FRICTION_KAPPA)
    }

    /// [`wall_contact`] with the sliding friction constant `kappa`, kg/(m s).
    #[inline]
    pub fn wall_contact_with(p: V2, v: V2, r: f64, q: V2, kappa: f64) -> V2 {
        let (n, d) = normalize(sub(p, q));
        let g = r - d;
        if g <= 0.0 || d == 0.0 {
            return [0.0, 0.0];
        }
        let t = [-n[1], n[0]];
        let vt = dot(v, t);
        let a = BODY_K * g / MASS_KG;
        let b = -kappa * g * vt / MASS_KG;
        [a * n[0] + b * t[0], a * n[1] + b * t[1]]
    }

    /// Eq. (4): `(v0 e - v) / tau`, `e` the unit vector to the goal (0 at the goal).
    pub fn goal(pos: V2, vel: V2, goal: V2, v0: f64, tau: f64) -> V2 {
        let (e, _) = normalize(sub(goal, pos));
        [(v0 * e[0] - vel[0]) / tau, (v0 * e[1] - vel[1]) / tau]
    }

    /// Eq. (6) with field-of-view weight: force on i from j. `r_ij = p_i - p_j`, `speed_j = |v_j|`,
    /// `e_j` / `e_i` desired directions.
    pub fn ped_repulsion(r_ij: V2, speed_j: f64, e_j: V2, e_i: V2) -> V2 {
        ped_repulsion_pre(r_ij, norm(r_ij), speed_j, e_j, e_i)
    }

    /// [`ped_repulsion`] with `nr = |r_ij|` already computed.
    #[inline]
    pub(crate) fn ped_repulsion_pre(r_ij: V2, nr: f64, speed_j: f64, e_j: V2, e_i: V2) -> V2 {
        let s = speed_j * PED_STEP_S;
        let y = sub(r_ij, scale(e_j, s));
        let ny = norm(y);
        if nr == 0.0 {
            return [0.0, 0.0];
        }
        let l = nr + ny;
        let in_sqrt = l * l - s * s;
        if in_sqrt <= 1e-18 {
            return [0.0, 0.0];
        }
        let b = 0.5 * in_sqrt.sqrt();
        // grad_r b = L / (4 b) (r/|r| + y/|y|)
        let mut g = [r_ij[0] / nr, r_ij[1] / nr];
        if ny > 0.0 {
            g[0] += y[0] / ny;
            g[1] += y[1] / ny;
        }
        let k = V0 / SIGMA * (-b / SIGMA).exp() * l / (4.0 * b);
        let f = [k * g[0], k * g[1]];
        // in sight when the source direction (-f) is within FOV_PHI of the desired direction
        let cosphi = (FOV_PHI_DEG.to_radians()).cos();
        let w = if dot(e_i, [-f[0], -f[1]]) > norm(f) * cosphi {
            1.0
        } else {
            FOV_OUT
        };
        [w * f[0], w * f[1]]
    }

    /// Eq. (5): wall force from the nearest point `q` of one segment on a body of radius `radius`
    /// centred at `p`.
    pub fn wall(p: V2, q: V2, radius: f64) -> V2 {
        let (n, dist) = normalize(sub(p, q));
        let d = dist - radius;
        if d > WALL_RANGE {
            return [0.0, 0.0];
        }
        scale(n, WALL_A * (-d / WALL_B).exp())
    }

    /// Obstacle force from the nearest point `q` of the nearest obstacle.
    pub fn obstacle(p: V2, q: V2, radius: f64) -> V2 {
        let (n, dist) = normalize(sub(p, q));
        let d = dist - radius;
        if d >= OBST_RANGE {
            return [0.0, 0.0];
        }
        scale(n, (-d / OBST_SIGMA).exp())
    }

    /// Wrap an angle to (-pi, pi]. NaN and infinities give NaN; angles beyond +-1000 rad are
    /// first reduced with `rem_euclid` (so the loop below always ends).
    pub fn wrap_angle(mut a: f64) -> f64 {
        use std::f64::consts::PI;
        if !a.is_finite() {
            return f64::NAN;
        }
        if a.abs() > 1000.0 {
            a = a.rem_euclid(2.0 * PI);
        }
        while a > PI {
            a -= 2.0 * PI;
        }
        while a <= -PI {
            a += 2.0 * PI;
        }
        a
    }

    /// Moussaid 2009 social force on i from j (factor 1), angle wrapped to (-pi, pi].
    /// Zero when the two coincide exactly with equal velocities (the simulation pushes such a
    /// pair apart instead, see the crate docs, "Degenerate input").
    pub fn social(p_i: V2, v_i: V2, p_j: V2, v_j: V2) -> V2 {
        super::social_core(p_i, v_i, p_j, v_j, true)
    }

    /// Eq. (7): coherence, `com` the group's centre of mass (all members), `n` the group size.
    pub fn group_coherence(p: V2, com: V2, n: usize) -> V2 {
        let (u, d) = normalize(sub(com, p));
        let threshold = (n as f64 - 1.0) / 2.0;
        if d > threshold {
            scale(u, BETA2)
        } else {
            [0.0, 0.0]
        }
    }

    /// Eq. (8): gaze, `com_others` the centre of mass of the other members, `e` the desired
    /// direction (heading when at rest).
    pub fn group_gaze(p: V2, v: V2, e: V2, com_others: V2) -> V2 {
        let (c, cd) = normalize(sub(com_others, p));
        if cd == 0.0 {
            return [0.0, 0.0];
        }
        let (h, sp) = normalize(v);
        let h = if sp > 1e-9 { h } else { e };
        if h == [0.0, 0.0] {
            return [0.0, 0.0];
        }
        let a0 = dot(h, c).clamp(-1.0, 1.0).acos();
        let alpha = (a0 - GAZE_PHI_DEG.to_radians()).max(0.0);
        scale(v, -BETA1 * alpha)
    }

    /// Eq. (9): repulsion from one group member k (away from k) when bodies are closer than 0.2 m.
    pub fn group_repulsion(p_i: V2, r_i: f64, p_k: V2, r_k: f64) -> V2 {
        let (w, d) = normalize(sub(p_k, p_i));
        if d < r_i + r_k + GROUP_REP_GAP {
            scale(w, -BETA3)
        } else {
            [0.0, 0.0]
        }
    }
}

/// Pairs whose common factor `exp(-d/B)` is below `exp(-SKIP_EXACT)` are skipped in exact mode
/// (4e-18: no effect on a sum of O(1) terms beyond its last bit).
pub const SKIP_EXACT: f64 = 40.0;
/// ... and below `exp(-SKIP_GRID)` = 1e-6 in grid mode, which is approximate anyway (the measured
/// cut-off error is orders of magnitude larger); saves most `atan2` calls.
pub const SKIP_GRID: f64 = 13.8;

/// Moussaid 2009 interaction in pysocialforce's arithmetic; `wrap` selects the wrapped angle.
/// Exactly coincident agents with equal velocities get no force (see [`social_core_skip`]).
#[inline]
pub(crate) fn social_core(
    p_i: crate::geom::V2,
    v_i: crate::geom::V2,
    p_j: crate::geom::V2,
    v_j: crate::geom::V2,
    wrap: bool,
) -> crate::geom::V2 {
    social_core_skip(p_i, v_i, p_j, v_j, wrap, SKIP_EXACT, [0.0, 0.0])
}

/// [`social_core`] with a chosen skip exponent, and `tie`, the force returned when the two
/// agents coincide exactly *and* move with the same velocity.
///
/// Coincident agents (`p_i == p_j`): the direction `e` from j to i is the zero vector (as
/// pysocialforce's `normalize` makes it). With different velocities the interaction vector
/// `lambda (v_j - v_i) + e` still has a direction and the force is the package's (finite). With
/// equal velocities too it is the zero vector, `B = 0` and the package's `exp(-d/B)` is `0/0 =
/// NaN`; `tie` replaces that. The simulation passes a unit vector (see `Simulation`), which is
/// the limit of this force as j approaches i along `-tie` with equal velocities (`B = gamma`,
/// `theta = 0`: the force is `e = tie`).
#[inline]
pub(crate) fn social_core_skip(
    p_i: crate::geom::V2,
    v_i: crate::geom::V2,
    p_j: crate::geom::V2,
    v_j: crate::geom::V2,
    wrap: bool,
    skip: f64,
    tie: crate::geom::V2,
) -> crate::geom::V2 {
    use crate::geom::normalize;
    // pysocialforce: pos_diff = p_i - p_j
    let (dd, dl) = normalize([p_i[0] - p_j[0], p_i[1] - p_j[1]]);
    social_core_pre(dd, dl, v_i, v_j, wrap, skip, tie)
}

/// [`social_core_skip`] with `p_i - p_j` already normalised: `(dd, dl)` =
/// `normalize(p_i - p_j)` (bit for bit the same result).
#[inline]
pub(crate) fn social_core_pre(
    dd: crate::geom::V2,
    dl: f64,
    v_i: crate::geom::V2,
    v_j: crate::geom::V2,
    wrap: bool,
    skip: f64,
    tie: crate::geom::V2,
) -> crate::geom::V2 {
    use crate::geom::normalize;
    use pysf::{GAMMA, LAMBDA, N, N_PRIME};
    // pysocialforce: vel_diff = -(v_i - v_j)
    let vd = [-(v_i[0] - v_j[0]), -(v_i[1] - v_j[1])]; // -1.0 * x == -x exactly
    let iv = [LAMBDA * vd[0] + dd[0], LAMBDA * vd[1] + dd[1]];
    let (it, il) = normalize(iv);
    let b = GAMMA * il;
    let q = dl / b;
    if q.is_nan() {
        // 0 / 0: coincident with equal velocities (positions and velocities are finite)
        return tie;
    }
    if q > skip {
        return [0.0, 0.0];
    }
    // |theta| >= |wrapped angle| >= |sin| (or pi/2 when |angle| > pi/2): skip without atan2 when
    // even the wider (n = 2) Gaussian term is below exp(-skip)
    let c = dd[0] * it[1] - dd[1] * it[0];
    let d = dd[0] * it[0] + dd[1] * it[1];
    let lower = if d > 0.0 {
        c.abs()
    } else {
        std::f64::consts::FRAC_PI_2
    };
    if q + (N * b * lower).powi(2) > skip {
        return [0.0, 0.0];
    }
    let theta = if wrap {
        // the wrapped angle from e to t in one atan2 (equal to wrap(atan2 t - atan2 e))
        let a = c.atan2(d);
        if a <= -std::f64::consts::PI {
            a + 2.0 * std::f64::consts::PI
        } else {
            a
        }
    } else {
        it[1].atan2(it[0]) - dd[1].atan2(dd[0])
    };
    let fv = (-dl / b - (N_PRIME * b * theta).powi(2)).exp();
    let sign = if theta > 0.0 {
        1.0
    } else if theta < 0.0 {
        -1.0
    } else {
        0.0
    };
    let fa = -sign * (-dl / b - (N * b * theta).powi(2)).exp();
    // left normal of t: [-t_y, t_x]
    [fv * it[0] + fa * -it[1], fv * it[1] + fa * it[0]]
}

/// pysocialforce 1.1.2 stock behaviour, constants as the code resolves its default config.
///
/// * `DefaultConfig` has `step_width = 1.0` under `[scene]`, but `PedState` reads the *root* key
///   and falls back to 0.4 s; likewise `tau` 0.5, `agent_radius` 0.35, `max_speed_multiplier`
///   1.3, `resolution` 10.
/// * Forces: desired (factor 1, relaxation 0.5 s, goal threshold 0.2 m, desired speed = max speed =
///   1.3 x initial speed), social (Moussaid 2009, unwrapped angle, factor 5.1), obstacle (sum over
///   sampled points within 3.35 m of the body surface, `exp(-(|r| - 0.35)/0.2)`, factor 10), and
///   the group forces coherence-alt, repulsive (0.55 m) and gaze-alt, each with factor 1.0
///   (their config sections are missing, or, for the repulsive one, say 1.0). Coherence-alt
///   computes its distances with `stateutils.speeds(force_vec)`, which reads columns 2:4 of a
///   two-column array and so returns 0: its softening factor is the constant
///   `(tanh(-(N-1)/2) + 1) / 2`, whatever the distance to the centre of mass.
/// * Integration: `v* = v + dt F`, capped at the max speed, zeroed within 0.5 m of the goal,
///   `x += dt v*`.
/// * In mixed scenes the social and obstacle factors are those of the receiving agent's kind
///   (Table 2); the other three Table 2 factors have no effect, as in the package.
pub mod pysf {
    use crate::geom::{V2, linspace, normalize, sub};

    /// Step width, s.
    pub const STEP_WIDTH: f64 = 0.4;
    /// Max speed = this x initial speed.
    pub const MAX_SPEED_MULTIPLIER: f64 = 1.3;
    /// Desired force relaxation time, s.
    pub const RELAXATION_TIME: f64 = 0.5;
    /// Desired force goal threshold, m.
    pub const GOAL_THRESHOLD: f64 = 0.2;
    /// Agents closer than this to the goal get a zero velocity, m.
    pub const FREEZE_DISTANCE: f64 = 0.5;
    /// Social force lambda.
    pub const LAMBDA: f64 = 2.0;
    /// Social force gamma.
    pub const GAMMA: f64 = 0.35;
    /// Social force n.
    pub const N: f64 = 2.0;
    /// Social force n'.
    pub const N_PRIME: f64 = 3.0;
    /// Obstacle force sigma, m.
    pub const OBST_SIGMA: f64 = 0.2;
    /// Obstacle force threshold from the config, m (the code adds the agent radius).
    pub const OBST_THRESHOLD: f64 = 3.0;
    /// Agent radius, m.
    pub const AGENT_RADIUS: f64 = 0.35;
    /// Obstacle samples per metre.
    pub const RESOLUTION: f64 = 10.0;
    /// Group repulsion threshold, m.
    pub const GROUP_REP_THRESHOLD: f64 = 0.55;

    /// DesiredForce (factor 1).
    pub fn desired(pos: V2, vel: V2, goal: V2, max_speed: f64) -> V2 {
        let (dir, dist) = normalize(sub(goal, pos));
        let f = if dist > GOAL_THRESHOLD {
            [dir[0] * max_speed - vel[0], dir[1] * max_speed - vel[1]]
        } else {
            [-vel[0], -vel[1]]
        };
        [f[0] / RELAXATION_TIME, f[1] / RELAXATION_TIME]
    }

    /// SocialForce contribution of j on i (factor 1), angle not wrapped. Where pysocialforce
    /// gives NaN (i and j coincide exactly with equal velocities) this gives zero.
    pub fn social(p_i: V2, v_i: V2, p_j: V2, v_j: V2) -> V2 {
        super::social_core(p_i, v_i, p_j, v_j, false)
    }

    /// ObstacleForce contribution of one sampled obstacle point `q` (factor 1), if within range.
    #[inline]
    pub fn obstacle_point(p: V2, q: V2) -> Option<V2> {
        let threshold = OBST_THRESHOLD + AGENT_RADIUS;
        let (d, dist) = normalize(sub(p, q));
        let dist = dist - AGENT_RADIUS;
        if dist < threshold {
            let e = (-dist / OBST_SIGMA).exp();
            Some([d[0] * e, d[1] * e])
        } else {
            None
        }
    }

    /// EnvState sampling of one segment `[x1, y1, x2, y2]`: `int(length * 10)` points by
    /// `linspace`, ends included (one point, the start, when `int(...) == 1`; none below 0.1 m,
    /// where pysocialforce itself would fail).
    pub fn sample_segment(s: [f64; 4]) -> Vec<V2> {
        let (dx, dy) = (s[0] - s[2], s[1] - s[3]);
        let len = (dx * dx + dy * dy).sqrt();
        let n = (len * RESOLUTION) as usize;
        let xs = linspace(s[0], s[2], n);
        let ys = linspace(s[1], s[3], n);
        xs.into_iter().zip(ys).map(|(x, y)| [x, y]).collect()
    }

    /// `capped_velocity`.
    pub fn cap(v: V2, max_speed: f64) -> V2 {
        let ds = (v[0] * v[0] + v[1] * v[1]).sqrt();
        if ds == 0.0 {
            return [0.0, 0.0];
        }
        let r = max_speed / ds;
        let f = if r < 1.0 { r } else { 1.0 };
        [v[0] * f, v[1] * f]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 2], b: [f64; 2], tol: f64) -> bool {
        (a[0] - b[0]).abs() < tol && (a[1] - b[1]).abs() < tol
    }

    #[test]
    fn goal_force() {
        // v0 = 1.3 towards +x, at rest, tau 0.5 -> 2.6 m/s^2
        let f = paper::goal([0.0, 0.0], [0.0, 0.0], [10.0, 0.0], 1.3, 0.5);
        assert!(close(f, [2.6, 0.0], 1e-12));
        // moving at 1 m/s along +y: (0 - 0, 1.3... ) -> ((1.3*1 - 0)/0.5, (0 - 1)/0.5)
        let f = paper::goal([0.0, 0.0], [0.0, 1.0], [3.0, 0.0], 1.3, 0.5);
        assert!(close(f, [2.6, -2.0], 1e-12));
        // pysocialforce: within 0.2 m of goal -> -v / 0.5
        let f = pysf::desired([0.0, 0.0], [1.0, 0.0], [0.1, 0.0], 1.3);
        assert!(close(f, [-2.0, 0.0], 1e-12));
        let f = pysf::desired([0.0, 0.0], [1.0, 0.0], [5.0, 0.0], 1.3);
        assert!(close(f, [0.6, 0.0], 1e-12));
    }

    #[test]
    fn ped_repulsion_static_target() {
        // j at rest 1 m to the left of i (r_ij = +x): b = |r| = 1 (s = 0), L = 2,
        // f = V0/sigma e^{-1/0.3} * L/(4b) * (r^ + r^) = 7 * e^{-3.333} * 0.5 * 2 along +x.
        let e_i = [-1.0, 0.0]; // i heads towards j: in view, w = 1
        let f = paper::ped_repulsion([1.0, 0.0], 0.0, [1.0, 0.0], e_i);
        let expect = 2.1 / 0.3 * (-1.0f64 / 0.3).exp();
        assert!(close(f, [expect, 0.0], 1e-12), "{f:?} vs {expect}");
        // i heads away from j: out of view, w = 0.5
        let f = paper::ped_repulsion([1.0, 0.0], 0.0, [1.0, 0.0], [1.0, 0.0]);
        assert!(close(f, [0.5 * expect, 0.0], 1e-12));
    }

    #[test]
    fn ped_repulsion_matches_finite_difference() {
        // compare with -grad V by central differences for a moving j
        let (sj, ej) = (1.2, [0.6, 0.8]);
        let v = |r: [f64; 2]| {
            let s = sj * paper::PED_STEP_S;
            let y = [r[0] - s * ej[0], r[1] - s * ej[1]];
            let l = (r[0].hypot(r[1])) + y[0].hypot(y[1]);
            let b = 0.5 * (l * l - s * s).sqrt();
            paper::V0 * (-b / paper::SIGMA).exp()
        };
        let r = [0.7, -0.4];
        let h = 1e-6;
        let gx = (v([r[0] + h, r[1]]) - v([r[0] - h, r[1]])) / (2.0 * h);
        let gy = (v([r[0], r[1] + h]) - v([r[0], r[1] - h])) / (2.0 * h);
        let e_i = [-0.7 / 0.806_225_774_829_855, 0.4 / 0.806_225_774_829_855];
        let f = paper::ped_repulsion(r, sj, ej, e_i);
        assert!(close(f, [-gx, -gy], 1e-6), "{f:?} vs {:?}", [-gx, -gy]);
    }

    #[test]
    fn wall_force() {
        // body radius 0.3 at 0.5 m from a wall point: d = 0.2, 10 e^{-2} along +y
        let f = paper::wall([0.0, 0.5], [0.0, 0.0], 0.3);
        assert!(close(f, [0.0, 10.0 * (-2.0f64).exp()], 1e-12));
        assert_eq!(paper::wall([0.0, 5.0], [0.0, 0.0], 0.3), [0.0, 0.0]);
    }

    #[test]
    fn obstacle_force() {
        let f = paper::obstacle([1.0, 0.0], [0.0, 0.0], 0.35);
        assert!(close(f, [(-0.65f64 / 0.2).exp(), 0.0], 1e-12));
        let p = pysf::obstacle_point([1.0, 0.0], [0.0, 0.0]).unwrap();
        assert!(close(p, [(-0.65f64 / 0.2).exp(), 0.0], 1e-12));
        assert!(pysf::obstacle_point([3.71, 0.0], [0.0, 0.0]).is_none());
        assert!(pysf::obstacle_point([3.69, 0.0], [0.0, 0.0]).is_some());
    }

    #[test]
    fn social_force_head_on() {
        // i at origin moving +x at 1, j at (2, 0) moving -x at 1.
        // pos_diff = (-2, 0), e = (-1, 0); vel_diff = v_j - v_i = (-2, 0);
        // interaction = 2 * (-2, 0) + (-1, 0) = (-5, 0), |D| = 5, t = (-1, 0), theta = pi - pi = 0,
        // B = 0.35 * 5 = 1.75, f = e^{-2/1.75} * t (angle term: sign(0) = 0).
        let f = pysf::social([0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [-1.0, 0.0]);
        let m = (-2.0f64 / 1.75).exp();
        assert!(close(f, [-m, 0.0], 1e-12), "{f:?}");
        let g = paper::social([0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [-1.0, 0.0]);
        assert!(close(g, [-m, 0.0], 1e-12));
    }

    #[test]
    fn social_force_angle_term_and_wrapping() {
        // i at origin moving +x at 1, j at rest at (1, 0.1): j slightly left, i should evade right.
        let p_j = [1.0, 0.1];
        let f = paper::social([0.0, 0.0], [1.0, 0.0], p_j, [0.0, 0.0]);
        // hand computation
        let r = (1.0f64 + 0.01).sqrt();
        let e = [-1.0 / r, -0.1 / r];
        let d = [-2.0 + e[0], e[1]];
        let dl = d[0].hypot(d[1]);
        let t = [d[0] / dl, d[1] / dl];
        let theta = t[1].atan2(t[0]) - e[1].atan2(e[0]);
        let b = 0.35 * dl;
        let fv = (-r / b - (3.0 * b * theta).powi(2)).exp();
        let fa = -theta.signum() * (-r / b - (2.0 * b * theta).powi(2)).exp();
        let expect = [fv * t[0] - fa * t[1], fv * t[1] + fa * t[0]];
        assert!(close(f, expect, 1e-12), "{f:?} vs {expect:?}");
        assert!(f[1] < 0.0, "evades to the right");
        // the same with j slightly right (y = -0.1... seen from i moving +x) is mirrored
        let g = paper::social([0.0, 0.0], [1.0, 0.0], [1.0, -0.1], [0.0, 0.0]);
        assert!(close(g, [f[0], -f[1]], 1e-12));
        // the straddling case: i moving +x, j ahead, slightly left, i heading slightly right
        // so that t and e lie on both sides of the -x axis: pysocialforce's unwrapped angle is
        // ~ -2 pi and its force almost vanishes; the wrapped one does not.
        let (pi, vi, pj) = ([0.0, 0.0], [1.0, -0.2], [1.0, 0.02]);
        let unwrapped = pysf::social(pi, vi, pj, [0.0, 0.0]);
        let wrapped = paper::social(pi, vi, pj, [0.0, 0.0]);
        let n = |v: [f64; 2]| v[0].hypot(v[1]);
        assert!(
            n(unwrapped) < 1e-3 * n(wrapped),
            "{unwrapped:?} {wrapped:?}"
        );
    }

    #[test]
    fn angle_wrap() {
        use std::f64::consts::PI;
        assert!((paper::wrap_angle(1.5 * PI) + 0.5 * PI).abs() < 1e-12);
        assert!((paper::wrap_angle(-PI) - PI).abs() < 1e-12);
        assert_eq!(paper::wrap_angle(0.3), 0.3);
    }

    #[test]
    fn group_forces() {
        // coherence: 3 members, threshold 1 m; 2 m from COM -> 3 * unit
        assert!(close(
            paper::group_coherence([0.0, 0.0], [2.0, 0.0], 3),
            [3.0, 0.0],
            1e-12
        ));
        assert_eq!(
            paper::group_coherence([0.0, 0.0], [0.5, 0.0], 3),
            [0.0, 0.0]
        );
        // gaze: moving +x, others' COM straight behind (180 deg): alpha = 90 deg = pi/2
        let f = paper::group_gaze([0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [-1.0, 0.0]);
        assert!(close(f, [-4.0 * std::f64::consts::FRAC_PI_2, 0.0], 1e-12));
        // COM to the side (90 deg): no rotation needed
        let f = paper::group_gaze([0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]);
        assert!(close(f, [0.0, 0.0], 1e-12));
        // repulsion: radii 0.3 + 0.3 + 0.2 = 0.8 > 0.7 -> pushed away from k
        assert_eq!(
            paper::group_repulsion([0.0, 0.0], 0.3, [0.7, 0.0], 0.3),
            [-1.0, 0.0]
        );
        assert_eq!(
            paper::group_repulsion([0.0, 0.0], 0.3, [0.9, 0.0], 0.3),
            [0.0, 0.0]
        );
    }

    #[test]
    fn contact_forces() {
        // 2 cm overlap, head on, no tangential motion: k g / m = 1.2e5 * 0.02 / 80 = 30 m/s^2
        let f = paper::contact(
            [0.58, 0.0],
            [-1.0, 0.0],
            0.3,
            [0.0, 0.0],
            [1.0, 0.0],
            0.3,
            [1.0, 0.0],
        );
        assert!(close(f, [30.0, 0.0], 1e-9), "{f:?}");
        // sliding: j moves +y at 1 m/s relative to i; t = (0, 1): friction 2.4e5 * 0.02 / 80 = 60
        let f = paper::contact(
            [0.58, 0.0],
            [0.0, 0.0],
            0.3,
            [0.0, 0.0],
            [0.0, 1.0],
            0.3,
            [1.0, 0.0],
        );
        assert!(close(f, [30.0, 60.0], 1e-9), "{f:?}");
        // without friction (`body_friction: false`) only the compression remains
        let f0 = paper::contact_with(
            [0.58, 0.0],
            [0.0, 0.0],
            0.3,
            [0.0, 0.0],
            [0.0, 1.0],
            0.3,
            [1.0, 0.0],
            0.0,
        );
        assert!(close(f0, [30.0, 0.0], 1e-9), "{f0:?}");
        let w0 = paper::wall_contact_with([0.0, 0.29], [1.0, 0.0], 0.3, [0.0, 0.0], 0.0);
        assert!(close(w0, [0.0, 15.0], 1e-9), "{w0:?}");
        let g = paper::contact(
            [0.0, 0.0],
            [0.0, 1.0],
            0.3,
            [0.58, 0.0],
            [0.0, 0.0],
            0.3,
            [-1.0, 0.0],
        );
        assert!(close(g, [-f[0], -f[1]], 1e-9), "antisymmetric: {g:?}");
        // apart: nothing
        let f = paper::contact(
            [0.61, 0.0],
            [0.0; 2],
            0.3,
            [0.0; 2],
            [0.0; 2],
            0.3,
            [1.0, 0.0],
        );
        assert_eq!(f, [0.0, 0.0]);
        // wall 1 cm into the body, sliding along +x at 1 m/s: t = (-1, 0) for n = (0, 1)
        let f = paper::wall_contact([0.0, 0.29], [1.0, 0.0], 0.3, [0.0, 0.0]);
        assert!(close(f, [-30.0, 15.0], 1e-9), "{f:?}");
        assert_eq!(
            paper::wall_contact([0.0, 0.31], [1.0, 0.0], 0.3, [0.0, 0.0]),
            [0.0, 0.0]
        );
    }

    #[test]
    fn obstacle_sampling_like_pysocialforce() {
        // length 1 -> 10 points from start to end inclusive
        let pts = pysf::sample_segment([0.0, 0.0, 1.0, 0.0]);
        assert_eq!(pts.len(), 10);
        assert_eq!(pts[0], [0.0, 0.0]);
        assert_eq!(pts[9], [1.0, 0.0]);
        assert!((pts[1][0] - 1.0 / 9.0).abs() < 1e-15);
        assert_eq!(
            pysf::sample_segment([0.0, 0.0, 0.15, 0.0]),
            vec![[0.0, 0.0]]
        );
        assert!(pysf::sample_segment([0.0, 0.0, 0.05, 0.0]).is_empty());
    }

    #[test]
    fn cap_velocity() {
        assert!(close(pysf::cap([3.0, 4.0], 1.0), [0.6, 0.8], 1e-15));
        assert_eq!(pysf::cap([0.3, 0.4], 1.0), [0.3, 0.4]);
        assert_eq!(pysf::cap([0.0, 0.0], 1.0), [0.0, 0.0]);
        assert_eq!(pysf::cap([1.0, 0.0], 0.0), [0.0, 0.0]);
    }
}
