//! Stiffness warping: per-node rotations R_i from the linear displacement (paper eq. 6, §6).
//!
//! The least-squares gradient over node i's neighbours is
//! `G_i = Σ_k (ũ_k − ũ_i) w_ikᵀ` with the stencil weights w_ik = (P_i P_iᵀ)⁻¹ (x̄_k − x̄_i)
//! stored in the asset. Its skew part `(G_i − G_iᵀ)/2 = [w_i]×` gives the axial vector w_i —
//! half the curl of ũ, which for a rigid rotation `ũ = θ × x̄` is exactly θ (eq. 6 writes the
//! curl; the factor ½ is what makes it the rotation, and is what the authors' code uses). Then
//! `R_i = exp([w_i]×)` by Rodrigues' formula,
//!
//! ```text
//! R = I + A [w]× + B [w]×²,   A = sin θ / θ,   B = (1 − cos θ) / θ² = ½ (sin(θ/2) / (θ/2))²,
//! ```
//!
//! with θ = |w|, both from one `sincos` of θ/2 (A = sinc(θ/2) cos(θ/2)). B is evaluated in the half-angle form, which has no cancellation for small θ,
//! and both switch to their Taylor series below θ = 1e-4, where `sin θ / θ` would divide two
//! numbers that f32 already rounds to θ. At run time each stored node's force is un-rotated,
//! `f_i ← R_iᵀ f_i` (stiffness warping: K ũ = Rᵀ f), before the modal projection.

// Also compiled for the correction network (w_i is one of its inputs) without `warping`.
#![cfg_attr(not(feature = "warping"), allow(dead_code))]

use crate::Real;
use crate::vec3::cross;

/// The Rodrigues coefficients (A, B) for the axial vector `w`.
#[inline]
pub(crate) fn rodrigues(w: [Real; 3]) -> (Real, Real) {
    let t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    if t2 < 1e-8 {
        (1.0 - t2 / 6.0, 0.5 - t2 / 24.0)
    } else {
        // One sin/cos pair of the half angle serves both: sin θ = 2 sin(θ/2) cos(θ/2).
        let t = libm::sqrtf(t2);
        let half = 0.5 * t;
        let (s, c) = libm::sincosf(half);
        let sinc_half = s / half;
        (sinc_half * c, 0.5 * sinc_half * sinc_half)
    }
}

/// `(R_iᵀ − I) v` for R = exp([w]×): `−A (w × v) + B (w × (w × v))`. Computed as a difference
/// from the identity so that w = 0 gives exactly zero, and an unrotated node's force passes
/// through bit for bit.
#[inline]
pub(crate) fn unrotate_delta(w: [Real; 3], ab: (Real, Real), v: [Real; 3]) -> [Real; 3] {
    let (a, b) = ab;
    let wv = cross(w, v);
    let wwv = cross(w, wv);
    [
        b * wwv[0] - a * wv[0],
        b * wwv[1] - a * wv[1],
        b * wwv[2] - a * wv[2],
    ]
}

/// The 3×3 matrix exp([w]×), row-major.
pub(crate) fn rotation_matrix(w: [Real; 3]) -> [[Real; 3]; 3] {
    let (a, b) = rodrigues(w);
    let k = [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]];
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            let k2 = k[i][0] * k[0][j] + k[i][1] * k[1][j] + k[i][2] * k[2][j];
            *e = if i == j { 1.0 } else { 0.0 } + a * k[i][j] + b * k2;
        }
    }
    r
}

/// The axial vector of the skew part of `G_i = Σ_k (ũ_k − ũ_i) w_ikᵀ`.
///
/// `neighbours` and `weights` are node i's stencil row (weights three per entry); `u` holds
/// three displacement components per stored node. Load proved every neighbour index in range;
/// an index that were not would be skipped, not panic.
#[inline]
pub(crate) fn axial_vector(
    i: usize,
    neighbours: &[u32],
    weights: &[Real],
    u: &[Real],
) -> [Real; 3] {
    let node = |n: usize| -> [Real; 3] {
        match u.get(3 * n..3 * n + 3) {
            Some(s) => [s[0], s[1], s[2]],
            None => [0.0; 3],
        }
    };
    let ui = node(i);
    // Only the off-diagonal skew combinations are needed: w = ½ (G₂₁ − G₁₂, G₀₂ − G₂₀, G₁₀ − G₀₁).
    let mut w = [0.0 as Real; 3];
    for (&k, wk) in neighbours.iter().zip(weights.chunks_exact(3)) {
        let uk = node(k as usize);
        let d = [uk[0] - ui[0], uk[1] - ui[1], uk[2] - ui[2]];
        w[0] += d[2] * wk[1] - d[1] * wk[2];
        w[1] += d[0] * wk[2] - d[2] * wk[0];
        w[2] += d[1] * wk[0] - d[0] * wk[1];
    }
    [0.5 * w[0], 0.5 * w[1], 0.5 * w[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn apply(r: &[[Real; 3]; 3], v: [Real; 3]) -> [Real; 3] {
        core::array::from_fn(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
    }

    #[test]
    fn zero_axial_vector_is_identity() {
        assert_eq!(
            rotation_matrix([0.0; 3]),
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        );
        let v = [1.5, -2.0, 0.25];
        assert_eq!(unrotate_delta([0.0; 3], rodrigues([0.0; 3]), v), [0.0; 3]);
    }

    #[test]
    fn quarter_turn_about_z() {
        let r = rotation_matrix([0.0, 0.0, core::f32::consts::FRAC_PI_2]);
        let x = apply(&r, [1.0, 0.0, 0.0]);
        assert!((x[0]).abs() < 1e-6 && (x[1] - 1.0).abs() < 1e-6 && x[2].abs() < 1e-6);
        // R^T v via the delta form undoes R.
        let w = [0.0, 0.0, core::f32::consts::FRAC_PI_2];
        let d = unrotate_delta(w, rodrigues(w), x);
        let back = [x[0] + d[0], x[1] + d[1], x[2] + d[2]];
        assert!((back[0] - 1.0).abs() < 1e-6 && back[1].abs() < 1e-6 && back[2].abs() < 1e-6);
    }

    #[test]
    fn rotation_is_orthonormal_across_angles() {
        for &t in &[1e-7f32, 1e-5, 1e-4, 1e-3, 0.1, 1.0, 3.0] {
            let w = [0.6 * t, -0.8 * t, 0.0];
            let r = rotation_matrix(w);
            for i in 0..3 {
                for j in 0..3 {
                    let dot: Real = (0..3).map(|k| r[k][i] * r[k][j]).sum();
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((dot - want).abs() < 2e-6, "θ={t} ({i},{j}) {dot}");
                }
            }
            // The axis is fixed.
            let a = apply(&r, [0.6, -0.8, 0.0]);
            assert!(
                (a[0] - 0.6).abs() < 1e-6 && (a[1] + 0.8).abs() < 1e-6,
                "θ={t}"
            );
        }
    }

    #[test]
    fn axial_vector_of_linear_rotation_field() {
        // Four neighbours of node 0 at the origin; weights from (P Pᵀ)⁻¹ d_k with P Pᵀ = diag
        // for the symmetric star ±x, y, z: here P Pᵀ = diag(2, 1, 1).
        let pos = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let weights = [0.5, 0.0, 0.0, -0.5, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let theta = [0.01, -0.02, 0.03];
        let mut u = [0.0; 15];
        for (n, p) in pos.iter().enumerate() {
            let c = cross(theta, *p);
            u[3 * n..3 * n + 3].copy_from_slice(&c);
        }
        let w = axial_vector(0, &[1, 2, 3, 4], &weights, &u);
        for a in 0..3 {
            assert!((w[a] - theta[a]).abs() < 1e-7, "{w:?}");
        }
    }
}
