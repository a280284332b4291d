//! The hidden units' activation: a fast, bounded `tanh` for `f32`,
//!
//! ```text
//! tanh x = sign(x) · (1 − 2 / (e + 1)),   e = exp(2|x|) = 2^k · 2^f,   2|x| log₂e = k + f,
//! ```
//!
//! with |x| clamped to 9 first (tanh 9 = 1 − 3.0e-8, below half an f32 ulp of 1 from 1), k the
//! integer part and 2^f ≈ p(f) = 1 + c₁f + … + c₅f⁵ on [0, 1), a relative-error minimax fit
//! (Lawson's iteration, 4,001 Chebyshev points, relative error 9.2e-8) constrained to p(0) = 1
//! and p(1) = 2. A relative error δ in e moves tanh by at most δ/2, so the polynomial alone
//! costs ≤ 5e-8. The maximum absolute error against f64 `tanh` over every f32 input is measured
//! by `tests/tests/runtime_tanh.rs` (ignored by default; the figure is in `docs/training.md`);
//! < 2e-6 is asserted here.
//!
//! Why this form and not a rational minimax in x: every step is monotone by construction, so
//! the f32 result is non-decreasing in x (a rational p(x)/q(x) near 1 has ±1 ulp rounding noise
//! that is not): 2|x|·log₂e rounds monotonically, k = ⌊·⌋ is monotone, f = z − k is exact,
//! Horner with positive coefficients and f ≥ 0 is monotone, p(1⁻) ≤ 2 = 2 p(0) makes the jumps
//! in k monotone, and e + 1, 2/·, 1 − · are correctly rounded monotone operations. Oddness is
//! exact (the sign is copied), p ≥ 1 gives 0 ≤ 1 − 2/(e+1) < 1 so |tanh| ≤ 1, tanh(±0) = ±0,
//! ±∞ gives ±1 and NaN stays NaN (`clamp` propagates it; no branch turns it into a number).
//!
//! Cost: one clamp, two multiplies, a float→int→float round trip, five multiply-adds, one
//! integer add into the exponent, one divide — no branches, no table, so the loop over a
//! layer's outputs vectorises. libm's `tanhf`, which branches on |x| and calls `expm1f`, is what
//! the benches measure it against.

/// |x| beyond which tanh x is taken as tanh 9.
pub(crate) const SATURATE: f32 = 9.0;

/// 2 log₂ e.
pub(crate) const TWO_LOG2_E: f32 = 2.0 * core::f32::consts::LOG2_E;

/// p(f) = 1 + f (C1 + f (C2 + f (C3 + f (C4 + f C5)))) ≈ 2^f on [0, 1) (module doc).
pub(crate) const C1: f32 = 0.693_151_7;
pub(crate) const C2: f32 = 0.240_159_27;
pub(crate) const C3: f32 = 0.055_818_677;
pub(crate) const C4: f32 = 0.008_990_995;
pub(crate) const C5: f32 = 0.001_879_318_6;

/// Fast f32 tanh (see the module doc): odd, non-decreasing, |tanh x| ≤ 1, NaN → NaN.
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    let a = x.abs().clamp(0.0, SATURATE);
    let z = a * TWO_LOG2_E; // ∈ [0, 25.97]
    // For z ≥ 0 truncation is the floor; NaN becomes 0 and the NaN travels on in f.
    let k = z as i32;
    let f = z - k as f32;
    let p = 1.0 + f * (C1 + f * (C2 + f * (C3 + f * (C4 + f * C5))));
    // p · 2^k by adding k to the exponent field: exact, and 0 ≤ k ≤ 25 cannot overflow it.
    let e = f32::from_bits(p.to_bits().wrapping_add((k as u32).wrapping_shl(23)));
    let t = 1.0 - 2.0 / (e + 1.0);
    t.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(x: f32) -> f64 {
        (f64::from(tanh(x)) - libm::tanh(f64::from(x))).abs()
    }

    /// Every 61st f32 bit pattern in [0, 9] and a uniform grid over [−10, 10]: the error
    /// against f64 tanh (musl's, < 1 ulp of f64) stays below 2e-6, and the values never
    /// decrease along the sweep.
    #[test]
    fn error_against_f64_tanh_over_a_dense_sweep() {
        let (mut worst, mut at) = (0.0f64, 0.0f32);
        let mut prev = 0.0f32;
        let mut bits = 0u32;
        while bits <= SATURATE.to_bits() {
            let x = f32::from_bits(bits);
            let (e, t) = (err(x), tanh(x));
            if e > worst {
                (worst, at) = (e, x);
            }
            assert!(t >= prev, "not monotone at {x}: {t} < {prev}");
            assert!(tanh(-x) == -t, "not odd at {x}");
            prev = t;
            bits += 61;
        }
        for i in -2_000_000..=2_000_000 {
            let x = i as f32 * 5e-6;
            let e = err(x);
            if e > worst {
                (worst, at) = (e, x);
            }
        }
        assert!(worst < 2e-6, "max abs error {worst:e} at {at}");
        // It is an approximation, not a copy of the libm one (the test can fail).
        assert!(worst > 0.0);
    }

    /// Where k changes (2|x| log₂e an integer) the polynomial's end meets the next power of
    /// two: 2000 neighbouring f32 inputs around each of the 26 jumps are non-decreasing.
    #[test]
    fn monotone_across_every_exponent_jump() {
        for k in 1..=26 {
            let x0 = k as f32 / TWO_LOG2_E;
            let mut bits = x0.to_bits() - 1000;
            let mut prev = tanh(f32::from_bits(bits));
            for _ in 0..2000 {
                bits += 1;
                let t = tanh(f32::from_bits(bits));
                assert!(t >= prev, "k = {k}: {t} < {prev} at bits {bits:#x}");
                prev = t;
            }
        }
    }

    #[test]
    fn special_values() {
        assert_eq!(tanh(0.0).to_bits(), 0.0f32.to_bits());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0f32).to_bits());
        assert_eq!(tanh(f32::INFINITY), tanh(9.0));
        assert_eq!(tanh(f32::NEG_INFINITY), -tanh(9.0));
        assert_eq!(tanh(f32::MAX), tanh(9.0));
        assert!((1.0 - tanh(9.0)) < 1e-7 && tanh(9.0) <= 1.0);
        assert!(tanh(f32::NAN).is_nan() && tanh(-f32::NAN).is_nan());
        for x in [1e-30f32, 1e-7, 0.1, 0.5, 1.0, 3.0, 8.99, 1e30] {
            assert!(tanh(x).abs() <= 1.0 && tanh(x) >= 0.0);
        }
    }
}
