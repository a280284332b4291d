//! Branch-free functions for the batched correction: tanh on a whole `wide::f32x8`, atan2 a
//! scalar function applied lane by lane so that a loop over the eight lanes vectorises (the
//! same style as [`crate::net::tanh`]):
//!
//! - [`tanh`]: [`crate::net::tanh`] on `wide::f32x8`, with a packed truncation for its
//!   saturating float→int cast; bit for bit without FMA; with FMA its polynomial's
//!   multiply-adds are fused, which moves it by at most 1.19e-7 from `net::tanh` (every f32,
//!   the ignored `tanh_equals_the_scalar_one_for_every_f32` test on an x86-64-v3 build).
//! - [`atan2`]: octant reduction `t = min(|x|, |y|) / max(|x|, |y|) ∈ [0, 1]`, then
//!   `t > tan(π/8)` folds to `π/4 + atan((t − 1)/(t + 1))`, and atan on [−tan(π/8), tan(π/8)]
//!   is Cephes' `atanf` polynomial `r + r z p(z)`, z = r² (degree 4 in z, relative error
//!   ≈ 1e-7), unfolded with `π/2 − a`, `π − a` and the sign of y. Every quadrant, signed zero,
//!   infinity and NaN gives libm's `atan2f` result class (atan2(±0, −0) = ±π,
//!   atan2(±∞, ±∞) = ±π/4 or ±3π/4). Measured maximum absolute error against f64 `atan2`:
//!   2.68e-7 rad, at (y, x) = (1, −0.4584) (the ignored `atan2_dense_sweep` test over every
//!   f32 ratio in all eight octants; < 3e-7 is asserted by the default one).
//!
//! Why not libm: `atan2f` branches on its arguments; here every lane runs the same
//! instructions whatever the data. (The lanes, `wide::f32x8`, take the hardware's correctly
//! rounded square root.)

/// Lanes per batch.
pub const LANES: usize = 8;

use bytemuck::cast;
use wide::{f32x8, i32x8, u32x8};

/// All bits set for `true`, clear for `false`.
#[inline(always)]
pub(crate) fn mask(c: bool) -> u32 {
    u32::from(c).wrapping_neg()
}

/// 2^23, whose float bits plus an integer k < 2^23 are the bits of 2^23 + k.
const SHIFT: f32 = 8_388_608.0;

/// [`crate::net::tanh`] on eight lanes at once, written on `wide::f32x8` so that every step is
/// one packed instruction (a lane-by-lane loop left the compiler transposing whole layers).
/// The same operations as the scalar one; `z as i32` (a saturating conversion, which the
/// compiler scalarises) is the packed truncation, exact for z ∈ [0, 26], and k back to f32 is
/// `(2^23 + k) − 2^23` from the bits. Bit for bit the scalar tanh where the target has no FMA;
/// with FMA the polynomial's multiply-adds are fused (each rounds once instead of twice).
#[inline(always)]
pub(crate) fn tanh(x: f32x8) -> f32x8 {
    use crate::net::{C1, C2, C3, C4, C5, SATURATE, TWO_LOG2_E};
    let c = f32x8::splat;
    // `clamp(0, 9)` of |x| ≥ 0: the minimum returns its second operand, so NaN stays NaN.
    let a = c(SATURATE).fast_min(x.abs());
    let z = a * TWO_LOG2_E;
    let ki = cast::<i32x8, u32x8>(z.fast_trunc_int());
    let k = cast::<u32x8, f32x8>(ki + cast::<f32x8, u32x8>(c(SHIFT))) - SHIFT;
    let f = z - k;
    let p = f.mul_add(c(C5), c(C4));
    let p = f.mul_add(p, c(C3));
    let p = f.mul_add(p, c(C2));
    let p = f.mul_add(p, c(C1));
    let p = f.mul_add(p, c(1.0));
    let e = cast::<u32x8, f32x8>(cast::<f32x8, u32x8>(p) + (ki << 23));
    let t = c(1.0) - c(2.0) / (e + 1.0);
    // copysign: t ≥ +0.
    t | (x & c(-0.0))
}

/// tan(π/8).
const TAN_PI_8: f32 = 0.414_213_57;
/// Cephes `atanf`: atan r ≈ r + r z (P0 z³ + P1 z² + P2 z + P3), z = r², |r| ≤ tan(π/8).
const P0: f32 = 8.053_744_5e-2;
const P1: f32 = -1.387_768_6e-1;
const P2: f32 = 1.997_771_1e-1;
const P3: f32 = -3.333_295e-1;

/// Branch-free f32 `atan2(y, x)` (module doc): max abs error 2.68e-7 rad.
#[inline(always)]
pub(crate) fn atan2(y: f32, x: f32) -> f32 {
    use core::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let pick = |c: bool, a: f32, b: f32| {
        let m = mask(c);
        f32::from_bits((m & a.to_bits()) | (!m & b.to_bits()))
    };
    let (ax, ay) = (x.abs(), y.abs());
    // A select, not min/max, so that a NaN in either argument reaches t.
    let swap = ay > ax;
    let (lo, hi) = (pick(swap, ax, ay), pick(swap, ay, ax));
    // 0/0 and ∞/∞ would be NaN: atan2 defines them as 0 and π/4 before unfolding.
    let t = pick(hi == 0.0, 0.0, pick(ax == ay, 1.0, lo / hi));
    let fold = t > TAN_PI_8;
    let r = pick(fold, (t - 1.0) / (t + 1.0), t);
    let z = r * r;
    let p = ((P0 * z + P1) * z + P2) * z + P3;
    let a = p * z * r + r;
    let a = pick(fold, FRAC_PI_4 + a, a);
    let a = pick(swap, FRAC_PI_2 - a, a);
    let a = pick(x.is_sign_negative(), PI - a, a);
    a.copysign(y)
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::println;

    fn atan2_err(y: f32, x: f32) -> f64 {
        let r = f64::from(atan2(y, x));
        let t = libm::atan2(f64::from(y), f64::from(x));
        (r - t).abs()
    }

    /// Worst error over every ratio t = m / 2^23 (m ≤ 2^23) in each octant and quadrant.
    fn atan2_octants(step: usize) -> (f64, f32, f32) {
        let (mut worst, mut wy, mut wx) = (0.0f64, 0.0f32, 0.0f32);
        // Every f32 t in (0, 1] as atan2(t, 1), then the other octants by symmetry of the inputs.
        for b in (0..=1.0f32.to_bits()).step_by(step) {
            let t = f32::from_bits(b);
            for (y, x) in [
                (t, 1.0),
                (1.0, t),
                (t, -1.0),
                (1.0, -t),
                (-t, 1.0),
                (-1.0, t),
                (-t, -1.0),
                (-1.0, -t),
            ] {
                let e = atan2_err(y, x);
                if e > worst {
                    (worst, wy, wx) = (e, y, x);
                }
            }
        }
        (worst, wy, wx)
    }

    /// A sweep over the reduced argument in all eight octants (4 million points) and a
    /// seeded random set of (y, x) pairs over 40 decades: abs error < 3e-7.
    #[test]
    fn atan2_error_over_a_sweep() {
        let (worst, y, x) = atan2_octants(2_129);
        assert!(worst < 3e-7, "{worst:e} at ({y:e}, {x:e})");
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            s = s
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut worst = 0.0f64;
        for _ in 0..1_000_000 {
            let y = (next() - 0.5) * libm::exp10f(40.0 * next() - 20.0);
            let x = (next() - 0.5) * libm::exp10f(40.0 * next() - 20.0);
            worst = worst.max(atan2_err(y, x));
        }
        assert!(worst < 3e-7, "random pairs: {worst:e}");
    }

    /// Every f32 ratio in (0, 1] in all eight octants (8 × 2^30 evaluations; run with
    /// `--release -- --ignored --nocapture`).
    #[test]
    #[ignore = "dense: 8.6e9 evaluations"]
    fn atan2_dense_sweep() {
        let (worst, y, x) = atan2_octants(1);
        println!("atan2: max abs error {worst:e} rad at ({y:e}, {x:e})");
        assert!(worst < 3e-7, "{worst:e} at ({y:e}, {x:e})");
    }

    /// Signed zeros, infinities and NaN give libm's answers.
    #[test]
    fn atan2_special_values() {
        let s = [
            0.0f32,
            -0.0,
            1.0,
            -1.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1e-45,
            3e38,
        ];
        for &y in &s {
            for &x in &s {
                let (a, b) = (atan2(y, x), libm::atan2f(y, x));
                assert!(
                    (a - b).abs() <= 3e-7 && a.is_sign_negative() == b.is_sign_negative(),
                    "atan2({y}, {x}) = {a}, libm {b}"
                );
            }
        }
        assert!(atan2(f32::NAN, 1.0).is_nan());
        assert!(atan2(1.0, f32::NAN).is_nan());
        assert!(atan2(f32::NAN, f32::NAN).is_nan());
    }

    /// How far the lane tanh may be from `net::tanh`: not at all without FMA; with FMA its five
    /// fused multiply-adds move p(f) ≈ 2^f by a few ulps, which moves tanh by at most half
    /// that relative change of e (|∂t/∂e| e ≤ 1/2), plus t's own last bit: < 2^-22.
    const TANH_FMA_TOLERANCE: f32 = if cfg!(target_feature = "fma") {
        2.384_185_8e-7
    } else {
        0.0
    };

    /// The largest |lane tanh − `net::tanh`| over `bits` (eight at a time), NaN inputs
    /// skipped, and where it is.
    fn tanh_difference(bits: impl Iterator<Item = u32>) -> (f32, f32) {
        let (mut worst, mut at) = (0.0f32, 0.0f32);
        let mut lanes = [0.0f32; LANES];
        let mut n = 0;
        for b in bits {
            lanes[n] = f32::from_bits(b);
            n += 1;
            if n == LANES {
                n = 0;
                let t: [f32; LANES] = tanh(f32x8::from(lanes)).into();
                for (x, t) in lanes.iter().zip(t) {
                    let want = crate::net::tanh(*x);
                    let d = (t - want).abs();
                    if !x.is_nan() && (d > worst || d.is_nan()) {
                        (worst, at) = (d, *x);
                    }
                }
            }
        }
        (worst, at)
    }

    /// The lane tanh equals `net::tanh` bit for bit (within [`TANH_FMA_TOLERANCE`] with FMA):
    /// every 97th f32 (both signs), and NaN.
    #[test]
    fn tanh_equals_the_scalar_one_over_a_sweep() {
        let (worst, at) = tanh_difference((0..=u32::MAX).step_by(97));
        assert!(worst <= TANH_FMA_TOLERANCE, "{worst:e} at {at:e}");
        let nan = [f32::NAN, -f32::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let nan: [f32; LANES] = tanh(f32x8::from(nan)).into();
        assert!(nan[0].is_nan() && nan[1].is_nan());
    }

    /// Every f32 (run with `--release -- --ignored --nocapture`).
    #[test]
    #[ignore = "exhaustive: 2^32 inputs"]
    fn tanh_equals_the_scalar_one_for_every_f32() {
        let (worst, at) = tanh_difference(0..=u32::MAX);
        println!("lane tanh against net::tanh: max abs difference {worst:e} at {at:e}");
        assert!(worst <= TANH_FMA_TOLERANCE, "{worst:e} at {at:e}");
    }
}
