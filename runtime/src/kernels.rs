//! The two dense kernels of the step: `q_f += Φ_iᵀ f_i` (per node) and `ũ_i = Φ_i q`.
//!
//! Written over slices with fixed-width independent accumulators: Rust keeps float sums in
//! source order, so a plain running sum cannot be vectorised, while eight independent lanes
//! can. The summation order is fixed, so results are deterministic run to run.
//!
//! Generic over the stored Φ entry ([`Row`]): each precision gets its own monomorphised
//! loop, with the widening to f32 inlined into it.

use crate::Real;

const LANES: usize = 8;

/// A stored Φ entry, widened to f32 inside the kernels' inner loops: `f32` as it is, `i16`
/// as its integer value (the per-mode scale is applied outside the loops), and `u16` as IEEE
/// binary16 bits — the only unsigned 16-bit element Φ has (a newtype would need its own
/// `unsafe` impl to be viewed in place, which the crate does without).
pub(crate) trait Row: Copy {
    /// The entry as f32.
    fn widen(self) -> Real;
}

impl Row for Real {
    #[inline(always)]
    fn widen(self) -> Real {
        self
    }
}

impl Row for i16 {
    #[inline(always)]
    fn widen(self) -> Real {
        Real::from(self)
    }
}

impl Row for u16 {
    /// binary16 bits, finite (the loader rejects infinities and NaNs).
    #[inline(always)]
    fn widen(self) -> Real {
        widen_f16(self)
    }
}

/// binary16 → f32 for finite bit patterns, exactly (every binary16 value is an f32). The
/// step's decode: no branch and no int-to-float conversion — integer adds, one float
/// subtract, one signed compare and a select, all of which SSE2 has lane-wise — so a loop
/// over it vectorises. An infinity or NaN pattern gives a finite wrong value;
/// [`crate::Model::from_bytes`] rejects those before any step.
#[inline(always)]
pub(crate) fn widen_f16(h: u16) -> Real {
    let h = u32::from(h);
    let em = (h & 0x7FFF) << 13;
    // Normal: the exponent rebiased 15 → 127, the 10-bit fraction widened to 23 bits.
    let normal = Real::from_bits(em + ((127 - 15) << 23));
    // Zero and subnormal (exponent field 0): 2⁻¹⁴ (1 + f/1024) − 2⁻¹⁴ = 2⁻¹⁴ f/1024, exact
    // (Sterbenz), and never an f32 subnormal, so no slow denormal arithmetic.
    const TWO_M14: Real = 1.0 / 16384.0;
    let subnormal = Real::from_bits(em + ((127 - 14) << 23)) - TWO_M14;
    // Signed compare (em < 2²⁸): SSE2 has no unsigned one.
    let magnitude = if (em as i32) < (0x0400 << 13) {
        subnormal
    } else {
        normal
    };
    Real::from_bits(magnitude.to_bits() | ((h & 0x8000) << 16))
}

/// `Σ_j a_j b_j` over the common length, in eight interleaved partial sums.
#[inline]
pub(crate) fn dot<R: Row>(a: &[R], b: &[Real]) -> Real {
    let mut acc = [0.0 as Real; LANES];
    let ca = a.chunks_exact(LANES);
    let cb = b.chunks_exact(LANES);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for ((s, &p), &q) in acc.iter_mut().zip(x).zip(y) {
            *s += p.widen() * q;
        }
    }
    let mut tail = 0.0;
    for (&p, &q) in ra.iter().zip(rb) {
        tail += p.widen() * q;
    }
    let pairs = [
        acc[0] + acc[4],
        acc[1] + acc[5],
        acc[2] + acc[6],
        acc[3] + acc[7],
    ];
    (pairs[0] + pairs[2]) + (pairs[1] + pairs[3]) + tail
}

/// `y += x0 f[0] + x1 f[1] + x2 f[2]`: one node's three Φ rows times its force.
#[inline]
pub(crate) fn axpy3<R: Row>(y: &mut [Real], x0: &[R], x1: &[R], x2: &[R], f: [Real; 3]) {
    for (((y, &a), &b), &c) in y.iter_mut().zip(x0).zip(x1).zip(x2) {
        *y += a.widen() * f[0] + b.widen() * f[1] + c.widen() * f[2];
    }
}

/// `ũ_i = Φ_i q` for one node whose three rows are `rows` (length 3r).
#[inline]
pub(crate) fn node_displacement<R: Row>(rows: &[R], q: &[Real]) -> [Real; 3] {
    let r = q.len();
    let (x, rest) = rows.split_at(r.min(rows.len()));
    let (y, z) = rest.split_at(r.min(rest.len()));
    [dot(x, q), dot(y, q), dot(z, q)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dot_matches_plain_sum_for_every_length() {
        let a: [Real; 37] = core::array::from_fn(|i| (i as Real) * 0.5 - 3.0);
        let b: [Real; 37] = core::array::from_fn(|i| 1.0 / (i as Real + 1.0));
        for n in 0..=37 {
            let plain: f64 = (0..n).map(|i| f64::from(a[i]) * f64::from(b[i])).sum();
            let got = f64::from(dot(&a[..n], &b[..n]));
            assert!((got - plain).abs() <= 1e-5 * (1.0 + plain.abs()), "n={n}");
        }
    }

    #[test]
    fn axpy3_and_node_displacement() {
        let rows: [Real; 6] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let mut y = [1.0, 1.0];
        axpy3(
            &mut y,
            &rows[0..2],
            &rows[2..4],
            &rows[4..6],
            [1.0, 10.0, 100.0],
        );
        assert_eq!(y, [1.0 + 1.0 + 30.0 + 500.0, 1.0 + 2.0 + 40.0 + 600.0]);
        assert_eq!(node_displacement(&rows, &[1.0, -1.0]), [-1.0, -1.0, -1.0]);
        // The same rows as i16 and as binary16 (all exact in both).
        let ints = rows.map(|x| x as i16);
        assert_eq!(node_displacement(&ints, &[1.0, -1.0]), [-1.0, -1.0, -1.0]);
        // 1.0 … 6.0 as binary16 bits.
        let halves: [u16; 6] = [0x3C00, 0x4000, 0x4200, 0x4400, 0x4500, 0x4600];
        assert_eq!(node_displacement(&halves, &[1.0, -1.0]), [-1.0, -1.0, -1.0]);
        let mut y = [1.0, 1.0];
        axpy3(
            &mut y,
            &halves[0..2],
            &halves[2..4],
            &halves[4..6],
            [1.0, 10.0, 100.0],
        );
        assert_eq!(y, [1.0 + 1.0 + 30.0 + 500.0, 1.0 + 2.0 + 40.0 + 600.0]);
    }
}
