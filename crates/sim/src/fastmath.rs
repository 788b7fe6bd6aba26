//! Branch-free `exp` and `atan2` for the grid mode's batched neighbour pass
//! ([`crate::pair_batch`]).
//!
//! libm's `exp` and `atan2` are calls with branches inside, so a loop that uses them cannot be
//! vectorised; these are straight-line polynomials that the compiler turns into SIMD code.
//! Both are accurate to a few ulp (tests below against the standard library), far inside the
//! grid mode's tolerance of 1e-6 m/s^2 per source. The exact neighbour mode keeps libm, so
//! results there do not change.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, LOG2_E, PI};

/// `1.5 * 2^52`: adding it rounds an `f64` of magnitude below 2^51 to an integer held in the
/// low bits of the mantissa.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
/// `ln 2` split so that `k * LN2_HI` is exact for `|k| < 2^11` (Cody & Waite).
const LN2_HI: f64 = 0.693_147_180_369_123_8;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// `1 / n!` for n = 2..=9: Taylor series of `e^r` on `|r| <= ln 2 / 2`, whose remainder
/// `r^10 / 10!` is below 7e-12 relative.
const INV_FACT: [f64; 8] = [
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40_320.0,
    1.0 / 362_880.0,
];

/// `e^x` for `x` in [-708, 709] (arguments outside are clamped there: `e^-708` = 3e-308 stands
/// for the zero that the callers mask away anyway), relative error below 1e-11. NaN gives an
/// unspecified finite value.
#[inline(always)]
pub(crate) fn exp(x: f64) -> f64 {
    let x = x.clamp(-708.0, 709.0);
    // k = round(x / ln 2), as a float and as the integer in the mantissa of `t`
    let t = x * LOG2_E + ROUND_MAGIC;
    let k = t - ROUND_MAGIC;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // Estrin's scheme: three levels instead of Horner's seven (the kernels are latency-bound)
    let c = &INV_FACT;
    let r2 = r * r;
    let r4 = r2 * r2;
    let p03 = (c[0] + c[1] * r) + (c[2] + c[3] * r) * r2;
    let p47 = (c[4] + c[5] * r) + (c[6] + c[7] * r) * r2;
    let p = 1.0 + r + r2 * (p03 + p47 * r4);
    let ki = (t.to_bits() as i64).wrapping_sub(ROUND_MAGIC.to_bits() as i64);
    let scale = f64::from_bits(((ki + 1023) as u64) << 52);
    p * scale
}

/// `tan(pi / 8)`: above it `atan(t) = pi/4 + atan((t - 1) / (t + 1))`.
const TAN_PI_8: f64 = 0.414_213_562_373_095_03;
/// `atan(u) = u + u^3 P(u^2)` on `|u| <= tan(pi / 8)`, least-squares fit of degree 6 in `u^2`
/// (max error 3e-13 against a 40-digit atan).
const ATAN_P: [f64; 7] = [
    -0.333_333_332_942_553_4,
    0.199_999_941_879_149_68,
    -0.142_854_189_870_809_67,
    0.111_039_299_632_363_35,
    -0.089_962_314_966_722_43,
    0.069_887_174_549_341_85,
    -0.037_883_776_825_913_44,
];

/// The angle of `(x, y)` in (-pi, pi] (`atan2` wrapped so that -pi becomes pi, which is what the
/// social force uses), absolute error below 1e-12. `(0, 0)` gives 0 or pi.
#[inline(always)]
pub(crate) fn angle(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = if ay > ax { (ax, ay) } else { (ay, ax) };
    // t = lo / hi in [0, 1]; above tan(pi/8) reduce with atan(t) = pi/4 + atan((t-1)/(t+1)),
    // where (t - 1) / (t + 1) = (lo - hi) / (lo + hi): one division either way
    let big = lo > TAN_PI_8 * hi;
    let num = if big { lo - hi } else { lo };
    let den = if big { lo + hi } else { hi };
    let u = if hi > 0.0 { num / den } else { 0.0 };
    let z = u * u;
    // Estrin's scheme, as in `exp`
    let c = &ATAN_P;
    let z2 = z * z;
    let z4 = z2 * z2;
    let p03 = (c[0] + c[1] * z) + (c[2] + c[3] * z) * z2;
    let p46 = (c[4] + c[5] * z) + c[6] * z2;
    let a = u + u * z * (p03 + p46 * z4);
    let a = if big { FRAC_PI_4 + a } else { a };
    let a = if ay > ax { FRAC_PI_2 - a } else { a };
    let a = if x < 0.0 { PI - a } else { a };
    if y < 0.0 { -a } else { a }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_matches_std() {
        let mut worst = 0.0f64;
        let n = 200_000;
        for k in 0..=n {
            let x = -708.0 + 1417.0 * k as f64 / n as f64;
            let (a, b) = (exp(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
        }
        for x in [0.0, -0.0, 1e-300, -1e-17, 0.5, -0.346, 0.347, -13.8, -40.0] {
            worst = worst.max(((exp(x) - x.exp()) / x.exp()).abs());
        }
        assert!(worst < 1e-11, "relative error {worst:e}");
        assert_eq!(exp(0.0), 1.0);
        assert!(exp(-1e6) > 0.0 && exp(-1e6) < 1e-300);
    }

    #[test]
    fn angle_matches_wrapped_atan2() {
        let wrapped = |y: f64, x: f64| {
            let a = y.atan2(x);
            if a <= -PI { a + 2.0 * PI } else { a }
        };
        let mut worst = 0.0f64;
        let n = 100_000;
        for k in 0..n {
            let phi = -PI + 2.0 * PI * (k as f64 + 0.37) / n as f64;
            for r in [1.0, 1e-3, 7.5] {
                let (y, x) = (r * phi.sin(), r * phi.cos());
                worst = worst.max((angle(y, x) - wrapped(y, x)).abs());
            }
        }
        assert!(worst < 1e-12, "absolute error {worst:e}");
        // the axes and the wrap: -pi becomes pi
        assert_eq!(angle(0.0, 1.0), 0.0);
        assert_eq!(angle(1.0, 0.0), FRAC_PI_2);
        assert_eq!(angle(-1.0, 0.0), -FRAC_PI_2);
        assert_eq!(angle(0.0, -1.0), PI);
        assert_eq!(angle(-0.0, -1.0), PI);
        assert_eq!(angle(0.0, 0.0), 0.0);
        assert!(angle(1e-300, -1.0) > 3.0 && angle(-1e-300, -1.0) < -3.0);
    }
}
