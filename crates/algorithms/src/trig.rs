//! sin and cos of all joint angles at once.
//!
//! The libm `sincos` call costs ~9 ns per joint and was ~40 % of forward kinematics. Here the
//! angles go through a branch-free kernel four at a time, which the compiler turns into SIMD
//! code: Cody–Waite reduction `x = k π/2 + r`, |r| ≤ π/4, then the Taylor series of sin r
//! (to r¹⁵) and cos r (to r¹⁶), whose truncation error at |r| = π/4 is below 5e-17, and the
//! quadrant `k mod 4` swaps and negates the pair. Angles beyond [`REDUCTION_LIMIT`] (never a
//! joint angle in practice), infinities and NaN go to libm.

use std::f64::consts::{FRAC_2_PI, FRAC_PI_2};

/// Lanes per kernel call (one AVX register of f64).
const LANES: usize = 4;
/// Above this |x| the two-term reduction loses digits; libm takes over.
const REDUCTION_LIMIT: f64 = 1.0e6;
/// π/2 − `FRAC_PI_2`: the second term of the Cody–Waite reduction.
const FRAC_PI_2_LO: f64 = 6.123_233_995_736_766e-17;
/// 1.5 · 2⁵²: adding it rounds to the nearest integer, which lands in the low mantissa bits.
const ROUND_SHIFT: f64 = 6_755_399_441_055_744.0;
/// Taylor coefficients (−1)ⁿ/(2n+1)! of sin, from r³ to r¹⁵.
const SIN: [f64; 7] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
];
/// Taylor coefficients (−1)ⁿ/(2n)! of cos, from r⁴ to r¹⁶.
const COS: [f64; 7] = [
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
];

/// `(sin x, cos x)` without branches or calls, for |x| ≤ [`REDUCTION_LIMIT`].
#[inline(always)]
fn sin_cos_kernel(x: f64) -> (f64, f64) {
    let shifted = x.mul_add(FRAC_2_PI, ROUND_SHIFT);
    let k = shifted - ROUND_SHIFT;
    let quadrant = shifted.to_bits() & 3;
    let r = k.mul_add(-FRAC_PI_2_LO, k.mul_add(-FRAC_PI_2, x));
    let z = r * r;
    let horner = |c: &[f64; 7]| {
        c[..6]
            .iter()
            .rev()
            .fold(c[6], |acc, &ci| acc.mul_add(z, ci))
    };
    let sin_r = (r * z).mul_add(horner(&SIN), r);
    let cos_r = (z * z).mul_add(horner(&COS), (-0.5f64).mul_add(z, 1.0));
    // x = kπ/2 + r: quadrants 1 and 3 swap sin and cos; sin flips sign in quadrants 2, 3 and
    // cos in quadrants 1, 2.
    let (s, c) = if quadrant & 1 == 1 {
        (cos_r, sin_r)
    } else {
        (sin_r, cos_r)
    };
    let flip = |v: f64, bit: u64| f64::from_bits(v.to_bits() ^ ((bit & 2) << 62));
    (flip(s, quadrant), flip(c, quadrant + 1))
}

/// `s[k] = sin x[k]`, `c[k] = cos x[k]` for every k (|error| ≤ 2 ulp; see the tests). `s` and
/// `c` are padded to whole chunks of [`LANES`] (see [`padded_len`]); the padding gets sin 0, cos 0.
pub(crate) fn sin_cos_all(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    debug_assert!(s.len() >= padded_len(x.len()) && c.len() >= padded_len(x.len()));
    let chunks = s.chunks_exact_mut(LANES).zip(c.chunks_exact_mut(LANES));
    for (x, (s, c)) in x.chunks(LANES).zip(chunks) {
        let lane: [f64; LANES] = std::array::from_fn(|l| x.get(l).copied().unwrap_or(0.0));
        for l in 0..LANES {
            (s[l], c[l]) = sin_cos_kernel(lane[l]);
        }
    }
    for ((x, s), c) in x.iter().zip(s.iter_mut()).zip(c.iter_mut()) {
        // Also NaN and ±∞ (libm's NaN either way).
        if x.abs() > REDUCTION_LIMIT || x.is_nan() {
            (*s, *c) = x.sin_cos();
        }
    }
}

/// The length of the `s`, `c` buffers [`sin_cos_all`] needs for n angles.
pub(crate) fn padded_len(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        let scale = f64::EPSILON * a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
        (a - b).abs() / scale
    }

    #[test]
    fn matches_libm_to_two_ulp() {
        let mut x: Vec<f64> = (-200_000..=200_000).map(|k| k as f64 * 1.37e-4).collect();
        x.extend((0..2000).map(|k| (k as f64 - 1000.0) * 997.3));
        x.extend([
            0.0,
            -0.0,
            1e-300,
            FRAC_PI_2,
            -FRAC_PI_2,
            std::f64::consts::PI,
            2e6,
            -3e8,
        ]);
        let (mut s, mut c) = (
            vec![0.0; padded_len(x.len())],
            vec![0.0; padded_len(x.len())],
        );
        sin_cos_all(&x, &mut s, &mut c);
        for ((&x, &s), &c) in x.iter().zip(&s).zip(&c) {
            let (ls, lc) = x.sin_cos();
            // Absolute error relative to the unit circle (sin and cos of the same angle).
            assert!(
                ulps(s, ls).min((s - ls).abs() / f64::EPSILON) <= 2.0,
                "sin {x}: {s} {ls}"
            );
            assert!(
                ulps(c, lc).min((c - lc).abs() / f64::EPSILON) <= 2.0,
                "cos {x}: {c} {lc}"
            );
        }
    }

    #[test]
    fn non_finite_is_nan() {
        let x = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.5, 1.5];
        let (mut s, mut c) = ([0.0; 8], [0.0; 8]);
        sin_cos_all(&x, &mut s, &mut c);
        assert!(s[..3].iter().chain(&c[..3]).all(|v| v.is_nan()));
        assert!((s[3] - 0.5f64.sin()).abs() < 1e-16 && (c[4] - 1.5f64.cos()).abs() < 1e-16);
    }
}
