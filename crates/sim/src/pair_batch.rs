//! The `paper` model's agent-agent terms in grid mode, a block of neighbours at a time.
//!
//! The scalar neighbour loop of the simulation evaluates the Moussaid 2009 social force and the
//! pedestrian potential (eq. 6) pair by pair with early exits and libm calls; most of its time
//! went to branches and to `atan2` / `exp`. Here an agent's candidates (the grid cells that
//! meet its cut-off disc) are gathered column-wise into one block and the same arithmetic runs
//! over it without a branch: every pair is evaluated and the pairs that the scalar loop skips
//! (beyond the cut-off, below the grid mode's tolerance `e^-SKIP_GRID`, the agent itself) are
//! masked to zero, so the compiler vectorises the loop; `exp` and `atan2` come from
//! [`crate::fastmath`]. The kernels are compiled three times (baseline, AVX2, AVX-512F) and
//! the widest the CPU has runs ([`simd_level`]); the results are the same bit for bit. The
//! simulation uses this pass where the CPU has AVX2: with two lanes it is slower than the pair
//! loop. The forces equal the pair loop's to about 3e-11 m/s^2 per agent (test
//! `batched_pair_pass_matches_pair_by_pair`).

use crate::forces::{SKIP_GRID, paper, pysf};
use crate::geom::V2;
use crate::{MAX_KINDS, fastmath};

/// Neighbour state in grid order, one array per field.
#[derive(Debug, Default)]
pub(crate) struct NbColumns {
    pub px: Vec<f64>,
    pub py: Vec<f64>,
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    /// desired direction
    pub ex: Vec<f64>,
    pub ey: Vec<f64>,
    pub speed: Vec<f64>,
    pub idx: Vec<u32>,
    pub kind: Vec<u32>,
}

impl NbColumns {
    pub(crate) fn clear(&mut self) {
        for c in [
            &mut self.px,
            &mut self.py,
            &mut self.vx,
            &mut self.vy,
            &mut self.ex,
            &mut self.ey,
            &mut self.speed,
        ] {
            c.clear();
        }
        self.idx.clear();
        self.kind.clear();
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn push(&mut self, p: V2, v: V2, e: V2, speed: f64, idx: u32, kind: u32) {
        self.px.push(p[0]);
        self.py.push(p[1]);
        self.vx.push(v[0]);
        self.vy.push(v[1]);
        self.ex.push(e[0]);
        self.ey.push(e[1]);
        self.speed.push(speed);
        self.idx.push(idx);
        self.kind.push(kind);
    }
}

/// The agent receiving the forces.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Receiver {
    pub p: V2,
    pub v: V2,
    /// desired direction
    pub e: V2,
    /// squared cut-off, m^2
    pub cut2: f64,
    /// Helbing-Johansson anisotropy lambda (1 = isotropic).
    pub lambda: f64,
}

/// Per-thread working space: the candidates of one agent gathered from their cell rows into
/// one block (so that each kernel runs once per agent, not once per short row), and the
/// kernels' per-candidate results.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    cand: NbColumns,
    x: Vec<f64>,
    y: Vec<f64>,
    /// centre distance, infinite beyond the cut-off (0 for the receiver itself)
    dist: Vec<f64>,
}

/// What the neighbours contribute to one agent.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NbSums {
    /// Moussaid 2009 social force (factor 1, anisotropy applied)
    pub soc: V2,
    /// pedestrian potential, eq. (6) (factor 1, anisotropy applied)
    pub rep: V2,
    /// distance to the nearest neighbour of each kind
    pub near: [f64; MAX_KINDS],
    /// distance to and index of the nearest neighbour
    pub nearest: (f64, u32),
}

impl NbSums {
    pub(crate) fn empty() -> NbSums {
        NbSums {
            soc: [0.0; 2],
            rep: [0.0; 2],
            near: [f64::INFINITY; MAX_KINDS],
            nearest: (f64::INFINITY, u32::MAX),
        }
    }
}

/// The largest centre distance at which the pedestrian potential of a source moving at up to
/// `max_speed` m/s is not skipped (`sim::PED_SKIP_B_GRID`): the skip holds for `d > s` and
/// `d (d - s) > B^2`, i.e. beyond `(s + sqrt(s^2 + 4 B^2)) / 2`, `s = max_speed * PED_STEP_S`
/// (infinite when `s > B`, where the skip never holds).
pub(crate) fn ped_reach(max_speed: f64) -> f64 {
    let b = crate::sim::PED_SKIP_B_GRID;
    let s = max_speed * paper::PED_STEP_S;
    if s <= b {
        // a hair wider than the bound, so that rounding never drops a pair
        (s + (s * s + 4.0 * b * b).sqrt()) / 2.0 * (1.0 + 1e-9) + 1e-9
    } else {
        f64::INFINITY
    }
}

/// The neighbour terms of the receiver `rc`: the social force from the neighbours in the
/// index ranges `social` of `nb` (and their distances, for the metrics; `kinds` are the kinds
/// that have agents in the scene), the pedestrian potential from those in `ped`. `None` when a
/// neighbour stands exactly on the receiver (the caller then takes the scalar loop, which has
/// the tie rule for that case). The receiver itself is recognised by its zero distance and
/// left out.
pub(crate) fn neighbour_sums(
    rc: &Receiver,
    nb: &NbColumns,
    kinds: &[usize],
    social: impl Iterator<Item = (usize, usize)>,
    ped: impl Iterator<Item = (usize, usize)>,
    scratch: &mut Scratch,
) -> Option<NbSums> {
    let mut sums = NbSums::empty();
    scratch.gather(nb, social, Need::Social);
    let Scratch { cand, x, y, dist } = scratch;
    social_block(rc, cand.block(), x, y, dist);
    sums.soc = sum4(x, y);
    // the receiver itself is the one neighbour at distance 0; a second one is a tie
    let (nearest, zeros) = min_and_zeros(dist);
    if zeros > 1 {
        return None;
    }
    if let ([kind], true) = (kinds, nearest < f64::INFINITY) {
        // one kind in the scene: its nearest is the nearest of all, the first at that distance
        let k = dist.iter().position(|&d| d == nearest).unwrap_or(0);
        sums.near[*kind] = nearest;
        sums.nearest = (nearest, cand.idx[k]);
    } else if nearest < f64::INFINITY {
        for ((&d, &kind), &idx) in dist.iter().zip(&cand.kind).zip(&cand.idx) {
            if d == f64::INFINITY || d == 0.0 {
                continue;
            }
            let kind = kind as usize;
            if d < sums.near[kind] {
                sums.near[kind] = d;
            }
            if d < sums.nearest.0 {
                sums.nearest = (d, idx);
            }
        }
    }
    scratch.gather(nb, ped, Need::Ped);
    let Scratch { cand, x, y, .. } = scratch;
    ped_block(rc, cand.block(), x, y);
    sums.rep = sum4(x, y);
    Some(sums)
}

impl Scratch {
    /// Copy the neighbours in `ranges` of `nb` into `self.cand` and size the outputs: the
    /// columns the social kernel reads (`Need::Social`: positions, velocities, kinds and
    /// indices) or those of the pedestrian potential (`Need::Ped`: positions, desired
    /// directions, speeds).
    fn gather(&mut self, nb: &NbColumns, ranges: impl Iterator<Item = (usize, usize)>, need: Need) {
        let c = &mut self.cand;
        c.clear();
        for (a, b) in ranges {
            c.px.extend_from_slice(&nb.px[a..b]);
            c.py.extend_from_slice(&nb.py[a..b]);
            match need {
                Need::Social => {
                    c.vx.extend_from_slice(&nb.vx[a..b]);
                    c.vy.extend_from_slice(&nb.vy[a..b]);
                    c.idx.extend_from_slice(&nb.idx[a..b]);
                    c.kind.extend_from_slice(&nb.kind[a..b]);
                }
                Need::Ped => {
                    c.ex.extend_from_slice(&nb.ex[a..b]);
                    c.ey.extend_from_slice(&nb.ey[a..b]);
                    c.speed.extend_from_slice(&nb.speed[a..b]);
                }
            }
        }
        let n = c.px.len();
        // every element is overwritten by the kernels: no need to clear
        for o in [&mut self.x, &mut self.y, &mut self.dist] {
            o.resize(n, 0.0);
        }
    }
}

/// Which columns a kernel reads.
#[derive(Debug, Clone, Copy)]
enum Need {
    Social,
    Ped,
}

impl NbColumns {
    /// The columns as a block; the ones not gathered are empty (the kernels do not read them).
    fn block(&self) -> Block<'_> {
        Block {
            px: &self.px,
            py: &self.py,
            vx: &self.vx,
            vy: &self.vy,
            ex: &self.ex,
            ey: &self.ey,
            sp: &self.speed,
        }
    }
}

/// The sums of `x` and of `y`, in four interleaved partial sums added in a fixed order (so the
/// result does not depend on the machine).
fn sum4(x: &[f64], y: &[f64]) -> V2 {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let mut acc = [[0.0f64; 4]; 2];
    let whole = n / 4 * 4;
    for k in (0..whole).step_by(4) {
        for l in 0..4 {
            acc[0][l] += x[k + l];
            acc[1][l] += y[k + l];
        }
    }
    for k in whole..n {
        acc[0][0] += x[k];
        acc[1][0] += y[k];
    }
    let total = |c: &[f64; 4]| (c[0] + c[1]) + (c[2] + c[3]);
    [total(&acc[0]), total(&acc[1])]
}

/// The smallest positive value of `dist` and the number of zeros in it, in eight lanes (so
/// that the compiler vectorises the loop).
fn min_and_zeros(dist: &[f64]) -> (f64, usize) {
    let mut m = [f64::INFINITY; 8];
    let mut z = [0u32; 8];
    let chunks = dist.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..8 {
            let d = c[l];
            let v = if d > 0.0 { d } else { f64::INFINITY };
            m[l] = if v < m[l] { v } else { m[l] };
            z[l] += u32::from(d == 0.0);
        }
    }
    for &d in rest {
        if d > 0.0 && d < m[0] {
            m[0] = d;
        }
        z[0] += u32::from(d == 0.0);
    }
    let min = m.iter().copied().fold(f64::INFINITY, f64::min);
    (min, z.iter().sum::<u32>() as usize)
}

/// Input columns of one block of candidates, all of the same length.
#[derive(Clone, Copy)]
struct Block<'a> {
    px: &'a [f64],
    py: &'a [f64],
    vx: &'a [f64],
    vy: &'a [f64],
    ex: &'a [f64],
    ey: &'a [f64],
    sp: &'a [f64],
}

/// The widest vector instructions the kernels use: what the CPU has, capped by the environment
/// variable `SHYWAY_SIM_SIMD` (`sse2`, `avx2` or `avx512`; for benchmarks of each on one
/// machine). Read once.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdLevel {
    /// x86-64's baseline (two f64 lanes), or no x86 at all
    Sse2,
    /// four lanes
    Avx2,
    /// eight lanes
    Avx512,
}

impl SimdLevel {
    /// `sse2`, `avx2` or `avx512` (the values of `SHYWAY_SIM_SIMD`).
    pub fn name(self) -> &'static str {
        match self {
            SimdLevel::Sse2 => "sse2",
            SimdLevel::Avx2 => "avx2",
            SimdLevel::Avx512 => "avx512",
        }
    }
}

/// The [`SimdLevel`] in use.
pub fn simd_level() -> SimdLevel {
    static LEVEL: std::sync::OnceLock<SimdLevel> = std::sync::OnceLock::new();
    *LEVEL.get_or_init(|| {
        #[allow(unused_mut)]
        let mut cpu = SimdLevel::Sse2;
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                cpu = SimdLevel::Avx512;
            } else if std::arch::is_x86_feature_detected!("avx2") {
                cpu = SimdLevel::Avx2;
            }
        }
        let cap = match std::env::var("SHYWAY_SIM_SIMD").as_deref() {
            Ok("sse2") => SimdLevel::Sse2,
            Ok("avx2") => SimdLevel::Avx2,
            _ => SimdLevel::Avx512,
        };
        cpu.min(cap)
    })
}

/// `fn $name(args)` runs `$body(args)` compiled for the [`simd_level`] (AVX-512F, AVX2, or
/// the baseline). The kernels use the same IEEE operations lane by lane whatever the width
/// (no fused multiply-add), so the results are the same bit for bit (test
/// `avx2_and_sse2_agree_bit_for_bit`).
macro_rules! simd_dispatch {
    ($name:ident, $avx512:ident, $avx2:ident, $body:ident, ($($arg:ident: $ty:ty),*)) => {
        fn $name($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            match simd_level() {
                // SAFETY: `simd_level` returns `Avx512` only when the CPU supports AVX-512F and
                // `Avx2` only when it supports AVX2 (runtime detection), the only requirements
                // of the `#[target_feature]` functions, whose bodies are safe Rust.
                #[allow(unsafe_code)]
                SimdLevel::Avx512 => unsafe { $avx512($($arg),*) },
                #[allow(unsafe_code)]
                SimdLevel::Avx2 => unsafe { $avx2($($arg),*) },
                SimdLevel::Sse2 => $body($($arg),*),
            }
            #[cfg(not(target_arch = "x86_64"))]
            $body($($arg),*)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        fn $avx2($($arg: $ty),*) {
            $body($($arg),*)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx512f")]
        fn $avx512($($arg: $ty),*) {
            $body($($arg),*)
        }
    };
}

simd_dispatch!(social_block, social_block_avx512, social_block_avx2, social_kernel,
    (rc: &Receiver, block: Block<'_>, ox: &mut [f64], oy: &mut [f64], odist: &mut [f64]));
simd_dispatch!(ped_block, ped_block_avx512, ped_block_avx2, ped_kernel,
    (rc: &Receiver, block: Block<'_>, ox: &mut [f64], oy: &mut [f64]));

/// The social force (Moussaid 2009, `forces::social_core_pre` with the wrapped angle and the
/// grid skip) of every neighbour in `block` into `ox`, `oy` (anisotropy weight applied), and
/// the centre distances into `odist` (infinite beyond the cut-off).
#[inline(always)]
fn social_kernel(
    rc: &Receiver,
    block: Block<'_>,
    ox: &mut [f64],
    oy: &mut [f64],
    odist: &mut [f64],
) {
    // without anisotropy the weight is 1 and its division is left out (same results)
    if rc.lambda == 1.0 {
        social_terms::<false>(rc, block, ox, oy, odist)
    } else {
        social_terms::<true>(rc, block, ox, oy, odist)
    }
}

#[inline(always)]
fn social_terms<const ANISOTROPIC: bool>(
    rc: &Receiver,
    block: Block<'_>,
    ox: &mut [f64],
    oy: &mut [f64],
    odist: &mut [f64],
) {
    use pysf::{GAMMA, LAMBDA, N, N_PRIME};
    let n = block.px.len();
    let (px, py, vx, vy) = (
        &block.px[..n],
        &block.py[..n],
        &block.vx[..n],
        &block.vy[..n],
    );
    let (ox, oy, odist) = (&mut ox[..n], &mut oy[..n], &mut odist[..n]);
    let [pix, piy] = rc.p;
    let [vix, viy] = rc.v;
    let [eix, eiy] = rc.e;
    let lam = rc.lambda;
    for k in 0..n {
        let dx = pix - px[k];
        let dy = piy - py[k];
        let d2 = dx * dx + dy * dy;
        let inside = d2 < rc.cut2;
        let dist = d2.sqrt();
        odist[k] = if inside { dist } else { f64::INFINITY };
        // Divisions, not reciprocals, and `-(v_i - v_j)`: the same roundings as the scalar
        // loop up to the angle. That matters: for two agents with equal velocities the angle
        // is 0 analytically and the sign of the term `fa` below, a jump of 2 exp(-d/B), is
        // decided by the rounding of `c`.
        let ddx = dx / dist;
        let ddy = dy / dist;
        // Helbing & Johansson 2009 weight
        let w = if ANISOTROPIC {
            lam + (1.0 - lam) * (1.0 - (dx * eix + dy * eiy) / dist) / 2.0
        } else {
            1.0
        };
        let ivx = LAMBDA * -(vix - vx[k]) + ddx;
        let ivy = LAMBDA * -(viy - vy[k]) + ddy;
        let il = (ivx * ivx + ivy * ivy).sqrt();
        let itx = ivx / il;
        let ity = ivy / il;
        let bb = GAMMA * il;
        let q = dist / bb;
        let c = ddx * ity - ddy * itx;
        let d = ddx * itx + ddy * ity;
        let lower = if d > 0.0 {
            c.abs()
        } else {
            std::f64::consts::FRAC_PI_2
        };
        let nbl = N * bb * lower;
        // false for NaN too (il = 0)
        let in_range = q <= SKIP_GRID && q + nbl * nbl <= SKIP_GRID;
        let theta = fastmath::angle(c, d);
        let t3 = N_PRIME * bb * theta;
        let t2 = N * bb * theta;
        let fv = fastmath::exp(-q - t3 * t3);
        let fa = fastmath::exp(-q - t2 * t2);
        // fa takes the sign of -theta (0 at theta = 0)
        let fa = if theta > 0.0 {
            -fa
        } else if theta < 0.0 {
            fa
        } else {
            0.0
        };
        let keep = inside && d2 > 0.0 && in_range;
        ox[k] = if keep { w * (fv * itx - fa * ity) } else { 0.0 };
        oy[k] = if keep { w * (fv * ity + fa * itx) } else { 0.0 };
    }
}

/// The pedestrian potential (eq. 6, `paper::ped_repulsion_pre` with the grid skip of
/// `sim::PED_SKIP_B_GRID`) of every neighbour in `block` into `ox`, `oy` (anisotropy weight
/// applied).
#[inline(always)]
fn ped_kernel(rc: &Receiver, block: Block<'_>, ox: &mut [f64], oy: &mut [f64]) {
    if rc.lambda == 1.0 {
        ped_terms::<false>(rc, block, ox, oy)
    } else {
        ped_terms::<true>(rc, block, ox, oy)
    }
}

#[inline(always)]
fn ped_terms<const ANISOTROPIC: bool>(
    rc: &Receiver,
    block: Block<'_>,
    ox: &mut [f64],
    oy: &mut [f64],
) {
    use paper::{FOV_OUT, PED_STEP_S, SIGMA, V0};
    let n = block.px.len();
    let (px, py) = (&block.px[..n], &block.py[..n]);
    let (ex, ey, sp) = (&block.ex[..n], &block.ey[..n], &block.sp[..n]);
    let (ox, oy) = (&mut ox[..n], &mut oy[..n]);
    let [pix, piy] = rc.p;
    let [eix, eiy] = rc.e;
    let lam = rc.lambda;
    let cos2 = paper::FOV_PHI_DEG.to_radians().cos().powi(2);
    let skip_b = crate::sim::PED_SKIP_B_GRID;
    for k in 0..n {
        let dx = pix - px[k];
        let dy = piy - py[k];
        let d2 = dx * dx + dy * dy;
        let dist = d2.sqrt();
        let inv_dist = 1.0 / dist;
        let ddx = dx * inv_dist;
        let ddy = dy * inv_dist;
        let w = if ANISOTROPIC {
            lam + (1.0 - lam) * (1.0 - (dx * eix + dy * eiy) * inv_dist) * 0.5
        } else {
            1.0
        };
        let s = sp[k] * PED_STEP_S;
        let far = s <= skip_b && dist > s && dist * (dist - s) > skip_b * skip_b;
        let yx = dx - ex[k] * s;
        let yy = dy - ey[k] * s;
        let ny = (yx * yx + yy * yy).sqrt();
        let inv_ny = if ny > 0.0 { 1.0 / ny } else { 0.0 };
        let l = dist + ny;
        let in_sqrt = l * l - s * s;
        let be = 0.5 * in_sqrt.sqrt();
        let gx = ddx + yx * inv_ny;
        let gy = ddy + yy * inv_ny;
        let kf = V0 / SIGMA * fastmath::exp(-be * (1.0 / SIGMA)) * l / (4.0 * be);
        // in view when the source direction -g lies within FOV_PHI (> 90 deg) of e_i:
        // -e.g > |g| cos(phi), i.e. e.g <= 0 or (e.g)^2 < |g|^2 cos^2(phi)
        let eg = eix * gx + eiy * gy;
        let in_view = eg <= 0.0 || eg * eg < (gx * gx + gy * gy) * cos2;
        let wf = if in_view { kf } else { FOV_OUT * kf };
        let keep = d2 < rc.cut2 && d2 > 0.0 && !far && in_sqrt > 1e-18;
        ox[k] = if keep { w * (wf * gx) } else { 0.0 };
        oy[k] = if keep { w * (wf * gy) } else { 0.0 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Candidates around a receiver at the origin: a lattice out to 12 m, moving both ways.
    fn candidates() -> NbColumns {
        let mut nb = NbColumns::default();
        let mut k = 0u32;
        for gx in -24..=24 {
            for gy in -24..=24 {
                let p = [gx as f64 * 0.5 + 0.013 * (k % 7) as f64, gy as f64 * 0.5];
                let east = (gx + gy) % 2 == 0;
                let v = if east { [1.3, 0.05] } else { [-1.2, -0.1] };
                let e = if east { [1.0, 0.0] } else { [-1.0, 0.0] };
                nb.push(p, v, e, (v[0] * v[0] + v[1] * v[1]).sqrt(), k, k % 2);
                k += 1;
            }
        }
        nb
    }

    fn receiver() -> Receiver {
        Receiver {
            p: [0.01, 0.02],
            v: [1.25, 0.1],
            e: [1.0, 0.0],
            cut2: 100.0,
            lambda: 0.5,
        }
    }

    type Kernel<'a> = dyn Fn(&mut [f64], &mut [f64], &mut [f64]) + 'a;

    /// The kernels give the same bits whichever instruction set runs them, so a run does not
    /// depend on the machine.
    #[test]
    #[allow(unsafe_code)]
    fn avx2_and_sse2_agree_bit_for_bit() {
        let (nb, rc) = (candidates(), receiver());
        let n = nb.px.len();
        let run = |f: &Kernel<'_>| {
            let (mut x, mut y, mut d) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            f(&mut x, &mut y, &mut d);
            (x, y, d)
        };
        let plain = run(&|x, y, d| social_kernel(&rc, nb.block(), x, y, d));
        let plain_ped = run(&|x, y, _| ped_kernel(&rc, nb.block(), x, y));
        assert!(plain.0.iter().any(|&f| f != 0.0) && plain_ped.0.iter().any(|&f| f != 0.0));
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: AVX2 is present (checked above).
                let v = run(&|x, y, d| unsafe { social_block_avx2(&rc, nb.block(), x, y, d) });
                assert_eq!(v, plain);
                let v = run(&|x, y, _| unsafe { ped_block_avx2(&rc, nb.block(), x, y) });
                assert_eq!(v, plain_ped);
            }
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: AVX-512F is present (checked above).
                let v = run(&|x, y, d| unsafe { social_block_avx512(&rc, nb.block(), x, y, d) });
                assert_eq!(v, plain);
                let v = run(&|x, y, _| unsafe { ped_block_avx512(&rc, nb.block(), x, y) });
                assert_eq!(v, plain_ped);
            }
        }
    }

    /// Beyond `ped_reach(v)` the pedestrian potential of a source at speed `v` is always
    /// skipped, just inside it is not.
    #[test]
    fn ped_reach_bounds_the_skip() {
        let b = crate::sim::PED_SKIP_B_GRID;
        for v in [0.0, 0.5, 1.3, 2.0, 4.0, 12.0] {
            let s = v * paper::PED_STEP_S;
            let far = |d: f64| s <= b && d > s && d * (d - s) > b * b;
            let r = ped_reach(v);
            assert!(far(r), "v {v}: r {r}");
            assert!(!far(r * (1.0 - 1e-6)), "v {v}: r {r}");
        }
        assert_eq!(ped_reach(12.2), f64::INFINITY);
    }

    #[test]
    fn min_and_zeros_of_a_block() {
        let mut d: Vec<f64> = (0..37).map(|k| 3.0 + k as f64).collect();
        d[20] = 0.0;
        d[33] = 1.5;
        d[5] = f64::INFINITY;
        assert_eq!(min_and_zeros(&d), (1.5, 1));
        d[34] = 0.0;
        assert_eq!(min_and_zeros(&d), (1.5, 2));
        assert_eq!(min_and_zeros(&[]), (f64::INFINITY, 0));
    }
}
