//! The mode rows Φ in the asset's precision: `f32`, IEEE binary16, or `i16` with one `f32`
//! scale per mode (Φ_ij = Φ̂_ij s_j), and the host-side narrowing into each.
//!
//! Φ (3 N_s × r) is the one array a step streams twice, so for a big body its bytes set the
//! step's memory traffic; half precision halves them. binary16 keeps 11 significant bits
//! (relative error ≤ 2⁻¹¹ per entry) over a range of 6·10⁻⁸ … 65504, which covers a
//! mass-normalised mode shape of any body whose mass is not below ~10⁻⁹; `i16` with a per-mode
//! scale keeps 15 bits of each mode's own range, so it is the finer of the two when a mode's
//! entries are of one magnitude, and the coarser for its small entries.
//!
//! Decoding happens inside the step's inner loops ([`crate::kernels`]); the `i16` scale is
//! applied outside them (`Φᵀ f = S (Φ̂ᵀ f)`, `Φ q = Φ̂ (S q)`), so an `i16` pass costs one
//! integer-to-float conversion per entry and a half-precision pass a few integer operations
//! and one select.

use core::fmt;

use super::format::PhiPrecision;
use crate::Real;

/// The mode rows of the stored nodes in one precision: DOF (i, a) at `(3 i + a) r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PhiRows<'a> {
    /// `f32` per entry.
    F32(&'a [Real]),
    /// IEEE binary16 bits per entry ([`f32_to_f16`], [`f16_to_f32`]).
    F16(&'a [u16]),
    /// `i16` per entry and one scale per mode: Φ_ij = `rows[i r + j]` × `scales[j]`
    /// ([`quantize_rows_i16`]).
    I16 {
        /// The quantized entries.
        rows: &'a [i16],
        /// s_j > 0, r entries.
        scales: &'a [Real],
    },
}

impl PhiRows<'_> {
    /// The header's precision for these rows.
    pub const fn precision(&self) -> PhiPrecision {
        match self {
            Self::F32(_) => PhiPrecision::F32,
            Self::F16(_) => PhiPrecision::F16,
            Self::I16 { .. } => PhiPrecision::I16,
        }
    }

    /// Number of entries (3 N_s r).
    pub const fn len(&self) -> usize {
        match self {
            Self::F32(x) => x.len(),
            Self::F16(x) => x.len(),
            Self::I16 { rows, .. } => rows.len(),
        }
    }

    /// Whether there are no entries.
    pub const fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Entry `index`, decoded to `f32` (`None` out of range).
    pub fn get(&self, index: usize) -> Option<Real> {
        match *self {
            Self::F32(x) => x.get(index).copied(),
            Self::F16(x) => x.get(index).map(|&h| f16_to_f32(h)),
            Self::I16 { rows, scales } => {
                let s = scales.get(index.checked_rem(scales.len())?)?;
                rows.get(index).map(|&v| Real::from(v) * s)
            }
        }
    }
}

/// Why a host's Φ could not be narrowed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum NarrowError {
    /// An entry is NaN or infinite.
    NonFinite,
    /// An entry's magnitude rounds above binary16's largest finite value, 65504.
    Overflow,
    /// The output slices' lengths disagree with the input's and the mode count.
    Shape,
}

impl fmt::Display for NarrowError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            NarrowError::NonFinite => "mode row entry is not finite",
            NarrowError::Overflow => "mode row entry is too large for half precision",
            NarrowError::Shape => "mode row lengths disagree",
        })
    }
}

impl core::error::Error for NarrowError {}

/// Exponent bits of binary16.
const F16_EXP: u16 = 0x7C00;

/// Whether binary16 bits `h` are a finite value (not an infinity or a NaN).
pub const fn f16_is_finite(h: u16) -> bool {
    h & F16_EXP != F16_EXP
}

/// binary16 bits → f32, exactly, for every bit pattern (infinities stay infinite, a NaN stays
/// a NaN with its payload).
pub fn f16_to_f32(h: u16) -> Real {
    if f16_is_finite(h) {
        crate::kernels::widen_f16(h)
    } else {
        let h = u32::from(h);
        Real::from_bits(((h & 0x8000) << 16) | 0x7F80_0000 | ((h & 0x03FF) << 13))
    }
}

/// `x` rounded to the nearest binary16 value, ties to even, as bits. Subnormal results are
/// rounded like the rest; magnitudes below 2⁻²⁵ become a zero of `x`'s sign.
///
/// # Errors
/// [`NarrowError::NonFinite`] for NaN or ±∞, [`NarrowError::Overflow`] where the rounded
/// magnitude would exceed 65504 (binary16 would round it to infinity).
pub fn f32_to_f16(x: Real) -> Result<u16, NarrowError> {
    if !x.is_finite() {
        return Err(NarrowError::NonFinite);
    }
    let bits = x.to_bits();
    let sign = ((bits >> 16) & 0x8000) as u16;
    let exp = (bits >> 23) & 0xFF;
    let frac = bits & 0x007F_FFFF;
    // Drops the low `shift` bits of `m`, rounding to nearest, ties to even.
    let round = |m: u32, shift: u32| -> u32 {
        if shift >= 32 {
            return 0;
        }
        let kept = m >> shift;
        let rest = m & ((1u32 << shift) - 1);
        let halfway = 1u32 << (shift - 1);
        kept + u32::from(rest > halfway || (rest == halfway && kept & 1 == 1))
    };
    let magnitude = if exp >= 127 - 14 {
        // Normal in binary16 (before rounding): exponent rebiased 127 → 15; a carry out of
        // the fraction moves into the exponent, which is the right result.
        if exp > 127 + 15 {
            return Err(NarrowError::Overflow);
        }
        ((exp - (127 - 15)) << 10) + round(frac, 13)
    } else {
        // Subnormal or zero in binary16: units of 2⁻²⁴. x = m 2^(e − 150) with the implicit
        // bit in m (none for an f32 subnormal, e = 1), so x / 2⁻²⁴ = m / 2^(126 − e).
        let (m, e) = if exp == 0 {
            (frac, 1)
        } else {
            (frac | 0x0080_0000, exp)
        };
        round(m, 126 - e)
    };
    if magnitude >= u32::from(F16_EXP) {
        return Err(NarrowError::Overflow);
    }
    Ok(sign | magnitude as u16)
}

/// Every entry of `rows` narrowed by [`f32_to_f16`] into `out` (same length).
///
/// # Errors
/// [`NarrowError::Shape`] if the lengths differ, else the first entry's error from
/// [`f32_to_f16`] (`out` is then partly written).
pub fn narrow_rows_f16(rows: &[Real], out: &mut [u16]) -> Result<(), NarrowError> {
    if rows.len() != out.len() {
        return Err(NarrowError::Shape);
    }
    for (h, &x) in out.iter_mut().zip(rows) {
        *h = f32_to_f16(x)?;
    }
    Ok(())
}

/// Largest quantized magnitude: the `i16` range made symmetric, so −Φ quantizes to −Φ̂.
const I16_MAX: Real = 32767.0;

/// `rows` (3 N_s × `modes`, DOF-major as [`PhiRows`]) quantized per mode: s_j =
/// max_i |Φ_ij| / 32767 and Φ̂_ij = round(Φ_ij / s_j), to nearest (ties away from zero), so
/// each entry is off by at most s_j / 2. A mode whose column is all zeros gets s_j = 1 and
/// zero entries (the loader requires every s_j > 0); s_j is rounded up where needed so that
/// |Φ̂_ij| ≤ 32767 (a column so small that s_j is subnormal keeps fewer bits).
///
/// # Errors
/// [`NarrowError::Shape`] unless `modes > 0`, `rows.len()` is a multiple of `modes`,
/// `out.len() == rows.len()` and `scales.len() == modes`; [`NarrowError::NonFinite`] for a
/// NaN or infinite entry (nothing is written then).
pub fn quantize_rows_i16(
    rows: &[Real],
    modes: usize,
    out: &mut [i16],
    scales: &mut [Real],
) -> Result<(), NarrowError> {
    if modes == 0
        || !rows.len().is_multiple_of(modes)
        || out.len() != rows.len()
        || scales.len() != modes
    {
        return Err(NarrowError::Shape);
    }
    if !rows.iter().all(|x| x.is_finite()) {
        return Err(NarrowError::NonFinite);
    }
    scales.fill(0.0);
    for row in rows.chunks_exact(modes) {
        for (s, &x) in scales.iter_mut().zip(row) {
            *s = s.max(x.abs());
        }
    }
    for s in scales.iter_mut() {
        let max = f64::from(*s);
        if max == 0.0 {
            *s = 1.0;
            continue;
        }
        // Rounded up where the quotient rounded down (always, for a subnormal scale), so
        // that max / s ≤ 32767 and no entry needs clamping.
        let mut scale = ((max / f64::from(I16_MAX)) as Real).max(Real::from_bits(1));
        while f64::from(scale) * f64::from(I16_MAX) < max {
            scale = Real::from_bits(scale.to_bits() + 1);
        }
        *s = scale;
    }
    for (q_row, row) in out.chunks_exact_mut(modes).zip(rows.chunks_exact(modes)) {
        for ((q, &x), &s) in q_row.iter_mut().zip(row).zip(scales.iter()) {
            // In f64, so the quotient is exact to far below the rounding step.
            let v = libm::round(f64::from(x) / f64::from(s));
            *q = v.clamp(-f64::from(I16_MAX), f64::from(I16_MAX)) as i16;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// binary16 by its definition, in f64: (−1)^s 2^(e − 15) (1 + f/1024), subnormals
    /// 2⁻¹⁴ f/1024.
    fn reference(h: u16) -> f64 {
        let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
        let e = i32::from((h >> 10) & 0x1F);
        let f = f64::from(h & 0x03FF);
        match e {
            0 => sign * f / 1024.0 * libm::pow(2.0, -14.0),
            31 if f == 0.0 => sign * f64::INFINITY,
            31 => f64::NAN,
            _ => sign * (1.0 + f / 1024.0) * libm::pow(2.0, f64::from(e - 15)),
        }
    }

    #[test]
    fn every_f16_pattern_decodes_exactly() {
        for h in 0..=u16::MAX {
            let want = reference(h);
            let got = f16_to_f32(h);
            if want.is_nan() {
                assert!(got.is_nan(), "{h:#06x}");
                assert!(!f16_is_finite(h));
                // The payload survives the widening.
                assert_eq!(f32_to_f16(got), Err(NarrowError::NonFinite));
                assert_eq!((got.to_bits() >> 13) & 0x03FF, u32::from(h & 0x03FF));
                continue;
            }
            assert_eq!(f64::from(got), want, "{h:#06x}");
            assert_eq!(got.is_sign_negative(), h & 0x8000 != 0, "{h:#06x}");
            assert_eq!(f16_is_finite(h), want.is_finite(), "{h:#06x}");
            if f16_is_finite(h) {
                assert_eq!(
                    crate::kernels::widen_f16(h).to_bits(),
                    got.to_bits(),
                    "{h:#06x}"
                );
                // Every finite value narrows back to itself.
                assert_eq!(f32_to_f16(got), Ok(h), "{h:#06x}");
            }
        }
    }

    /// The nearest binary16 (ties to even) to `x` by search over every finite positive
    /// pattern, in f64; `None` where it would round to infinity.
    fn nearest(x: f32) -> Option<u16> {
        let a = f64::from(x.abs());
        // Positive finite patterns are ordered like their values.
        let mut lo = 0u16;
        let mut hi = 0x7BFFu16;
        if a >= reference(hi) {
            // Above the largest finite value: it rounds down only below the halfway point
            // to 2¹⁶ (ties go to the even 2¹⁶, that is infinity).
            return (a < 65520.0).then_some(hi | sign_of(x));
        }
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if reference(mid) <= a {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (dl, dh) = (a - reference(lo), reference(hi) - a);
        let pick = if dl < dh || (dl == dh && lo & 1 == 0) {
            lo
        } else {
            hi
        };
        Some(pick | sign_of(x))
    }

    fn sign_of(x: f32) -> u16 {
        if x.is_sign_negative() { 0x8000 } else { 0 }
    }

    #[test]
    fn narrowing_rounds_to_nearest_even() {
        // Halfway points between neighbours, and one f32 step either side of them.
        for h in 0..0x7BFFu16 {
            let mid = (reference(h) + reference(h + 1)) / 2.0;
            let m = mid as f32;
            assert_eq!(f64::from(m), mid, "midpoint {h:#06x} not exact in f32");
            let even = if h & 1 == 0 { h } else { h + 1 };
            assert_eq!(f32_to_f16(m), Ok(even), "tie above {h:#06x}");
            assert_eq!(f32_to_f16(-m), Ok(even | 0x8000));
            let (below, above) = (
                f32::from_bits(m.to_bits() - 1),
                f32::from_bits(m.to_bits() + 1),
            );
            assert_eq!(f32_to_f16(below), Ok(h), "below the tie at {h:#06x}");
            assert_eq!(f32_to_f16(above), Ok(h + 1), "above the tie at {h:#06x}");
        }
        // A spread of f32 patterns (every 40009th, both signs) against the search.
        for k in 0..(0xFF80_0000u32 / 40009) {
            let x = f32::from_bits(k * 40009);
            if !x.is_finite() {
                continue;
            }
            match nearest(x) {
                Some(h) => assert_eq!(f32_to_f16(x), Ok(h), "{x:e}"),
                None => assert_eq!(f32_to_f16(x), Err(NarrowError::Overflow), "{x:e}"),
            }
        }
    }

    #[test]
    fn narrowing_edges() {
        assert_eq!(f32_to_f16(65504.0), Ok(0x7BFF));
        assert_eq!(f32_to_f16(65519.996), Ok(0x7BFF));
        assert_eq!(f32_to_f16(65520.0), Err(NarrowError::Overflow));
        assert_eq!(f32_to_f16(-1e6), Err(NarrowError::Overflow));
        assert_eq!(f32_to_f16(f32::INFINITY), Err(NarrowError::NonFinite));
        assert_eq!(f32_to_f16(f32::NAN), Err(NarrowError::NonFinite));
        assert_eq!(f32_to_f16(0.0), Ok(0));
        assert_eq!(f32_to_f16(-0.0), Ok(0x8000));
        assert_eq!(f32_to_f16(f32::from_bits(1)), Ok(0));
        assert_eq!(f32_to_f16(2.0f32.powi(-24)), Ok(1));
        assert_eq!(f32_to_f16(2.0f32.powi(-25)), Ok(0), "tie to even zero");
        assert_eq!(
            f32_to_f16(f32::from_bits(2.0f32.powi(-25).to_bits() + 1)),
            Ok(1)
        );
        assert_eq!(f32_to_f16(1.0), Ok(0x3C00));
        let mut out = [0u16; 2];
        assert_eq!(narrow_rows_f16(&[1.0], &mut out), Err(NarrowError::Shape));
        assert_eq!(narrow_rows_f16(&[1.0, -2.0], &mut out), Ok(()));
        assert_eq!(out, [0x3C00, 0xC000]);
    }

    #[test]
    fn quantization_per_mode() {
        // Three modes: an ordinary column, a zero column, a tiny one.
        let rows = [0.5, 0.0, 1e-40, -0.25, 0.0, -3e-40, 0.125, 0.0, 0.0];
        let mut q = [0i16; 9];
        let mut s = [0.0; 3];
        quantize_rows_i16(&rows, 3, &mut q, &mut s).unwrap();
        assert!(f64::from(s[0]) * 32767.0 >= 0.5 && s[0] - 0.5 / 32767.0 <= f32::EPSILON * s[0]);
        assert_eq!(s[1], 1.0);
        assert!(s[2] > 0.0);
        // The largest entry maps to the end of the range; −0.25 and 0.125 fall within
        // round-off of a half step (s_0 is rounded), so either neighbour is nearest.
        assert_eq!(q[0], 32767);
        assert!([-16383, -16384].contains(&q[3]) && [8191, 8192].contains(&q[6]));
        assert_eq!([q[1], q[4], q[7]], [0, 0, 0]);
        assert!(q[5] < -30000, "{}", q[5]);
        let phi = PhiRows::I16 {
            rows: &q,
            scales: &s,
        };
        for (i, &x) in rows.iter().enumerate() {
            let j = i % 3;
            let got = phi.get(i).unwrap();
            assert!((got - x).abs() <= 0.5 * s[j] * 1.0001, "{i}: {got} vs {x}");
        }
        assert_eq!(phi.get(9), None);
        assert_eq!(
            quantize_rows_i16(&rows, 2, &mut q, &mut s),
            Err(NarrowError::Shape)
        );
        assert_eq!(
            quantize_rows_i16(&[f32::NAN, 0.0, 0.0], 3, &mut q[..3], &mut s),
            Err(NarrowError::NonFinite)
        );
    }
}
