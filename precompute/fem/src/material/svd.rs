//! Rotation-variant SVD of a 3×3 matrix: F = U Σ Vᵀ with U, V ∈ SO(3) (proper rotations),
//! σ1 ≥ σ2 ≥ |σ3| and σ3 carrying the sign of det F (Irving, Teran and Fedkiw, "Invertible
//! finite elements for robust simulation of large deformation", SCA 2004). The polar
//! decomposition F = R S follows as R = U Vᵀ (a rotation even for inverted F) and
//! S = V Σ Vᵀ (symmetric, indefinite when det F < 0).
//!
//! Computed by one-sided (Hestenes) Jacobi: plane rotations applied to the columns of
//! B = F V until the columns are mutually orthogonal; then σi = ‖bi‖ and ui = bi / σi. We use
//! it instead of nalgebra's `Matrix3::svd`, whose 3×3 path goes through the eigenvectors of FᵀF
//! (squaring the condition number, so small singular values lose relative accuracy) — the
//! finite-difference checks of the co-rotational tangent and the Neo-Hookean regularisation
//! both need σ3 accurate when it is small. Jacobi is accurate to a few ulps relative to each
//! singular value.

use nalgebra::{Matrix3, Vector3};

/// Upper bound on Jacobi sweeps. Three to six suffice for any finite 3×3 in double
/// precision (quadratic convergence); the bound only guarantees termination for NaN input.
const MAX_SWEEPS: usize = 32;

/// Columns p, q count as orthogonal once |bp·bq| ≤ TOL ‖bp‖ ‖bq‖.
const TOL: f64 = 4.0 * f64::EPSILON;

/// F = U diag(σ) Vᵀ with U, V proper rotations, σ sorted by magnitude, only σ3 possibly
/// negative (exactly when det F < 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotSvd {
    /// Left rotation U, det U = +1.
    pub u: Matrix3<f64>,
    /// Signed singular values, σ1 ≥ σ2 ≥ |σ3|.
    pub sigma: Vector3<f64>,
    /// Right rotation V, det V = +1.
    pub v: Matrix3<f64>,
}

impl RotSvd {
    /// Decompose `f`. Never panics; a non-finite `f` gives non-finite factors (garbage in,
    /// garbage out: the iteration is bounded, so it cannot hang).
    pub fn new(f: &Matrix3<f64>) -> Self {
        let (mut b, mut v) = jacobi(f);

        // Sort columns by decreasing norm so σ3 is the smallest in magnitude: the one whose
        // sign flip costs the least when making U and V proper rotations.
        let norms = [
            b.column(0).norm_squared(),
            b.column(1).norm_squared(),
            b.column(2).norm_squared(),
        ];
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &c| norms[c].total_cmp(&norms[a]));
        let (b0, v0) = (b, v);
        for (dst, &src) in order.iter().enumerate() {
            b.set_column(dst, &b0.column(src));
            v.set_column(dst, &v0.column(src));
        }

        // Make V proper; negating v3 negates b3 = F v3 with it, and the sign ends up in σ3.
        if v.determinant() < 0.0 {
            v.column_mut(2).neg_mut();
            b.column_mut(2).neg_mut();
        }

        // U by Gram–Schmidt on the (already orthogonal) columns of B, with u3 = u1 × u2 so
        // det U = +1 by construction; the sign of det F then shows up as σ3 = u3 · b3 < 0.
        let sigma1 = b.column(0).norm();
        if sigma1.is_nan() || sigma1 <= 0.0 {
            // F = 0 (or NaN): any rotations will do.
            return Self {
                u: Matrix3::identity(),
                sigma: Vector3::repeat(sigma1),
                v,
            };
        }
        let u1: Vector3<f64> = b.column(0) / sigma1;
        let w = b.column(1) - u1 * u1.dot(&b.column(1));
        let sigma2 = w.norm();
        // Normalising w is accurate whenever it does not underflow; the floor is far below
        // any meaningful σ2 and only catches rank-1 (or numerically rank-1) F.
        let u2 = if sigma2 > f64::EPSILON * f64::EPSILON * sigma1 {
            w / sigma2
        } else {
            any_perpendicular(&u1)
        };
        let u3 = u1.cross(&u2);
        let sigma3 = u3.dot(&b.column(2));
        Self {
            u: Matrix3::from_columns(&[u1, u2, u3]),
            sigma: Vector3::new(sigma1, sigma2, sigma3),
            v,
        }
    }

    /// The rotation of the polar decomposition, R = U Vᵀ.
    pub fn rotation(&self) -> Matrix3<f64> {
        self.u * self.v.transpose()
    }

    /// The symmetric stretch of the polar decomposition, S = V Σ Vᵀ = Rᵀ F.
    pub fn stretch(&self) -> Matrix3<f64> {
        self.v * Matrix3::from_diagonal(&self.sigma) * self.v.transpose()
    }

    /// U diag(s) Vᵀ: the matrix with the same singular vectors and the given singular values.
    pub fn compose(&self, s: &Vector3<f64>) -> Matrix3<f64> {
        self.u * Matrix3::from_diagonal(s) * self.v.transpose()
    }
}

/// One-sided Jacobi: returns (B, V) with B = F V, V orthogonal (det ±1), columns of B
/// mutually orthogonal to within [`TOL`].
fn jacobi(f: &Matrix3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
    let mut b = *f;
    let mut v = Matrix3::identity();
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let alpha = b.column(p).norm_squared();
            let beta = b.column(q).norm_squared();
            let gamma = b.column(p).dot(&b.column(q));
            // Only a definite "not yet orthogonal" rotates: NaN skips, so the loop ends early
            // instead of spinning on garbage.
            let threshold = TOL * alpha.sqrt() * beta.sqrt();
            if gamma.abs().partial_cmp(&threshold) != Some(std::cmp::Ordering::Greater) {
                continue;
            }
            rotated = true;
            // The rotation angle zeroing the new bp·bq: t = tan θ is the smaller root of
            // t² + 2ζt − 1 = 0 (the smaller angle keeps the iteration stable).
            let zeta = (beta - alpha) / (2.0 * gamma);
            let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
            let c = 1.0 / (1.0 + t * t).sqrt();
            let s = c * t;
            rotate_columns(&mut b, p, q, c, s);
            rotate_columns(&mut v, p, q, c, s);
        }
        if !rotated {
            break;
        }
    }
    (b, v)
}

/// Columns (p, q) ← (c p − s q, s p + c q).
fn rotate_columns(m: &mut Matrix3<f64>, p: usize, q: usize, c: f64, s: f64) {
    let (cp, cq) = (m.column(p).into_owned(), m.column(q).into_owned());
    m.set_column(p, &(cp * c - cq * s));
    m.set_column(q, &(cp * s + cq * c));
}

/// A unit vector orthogonal to the unit vector `u`.
fn any_perpendicular(u: &Vector3<f64>) -> Vector3<f64> {
    // Project out u from the axis it is least aligned with: that projection has norm ≥ √(2/3).
    let k = u.iamin();
    let mut e = Vector3::zeros();
    e[k] = 1.0;
    (e - u * u[k]).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::test_util::{random_matrix, random_rotation, rng};

    fn check(f: &Matrix3<f64>) -> RotSvd {
        let d = RotSvd::new(f);
        let scale = f.norm().max(1e-300);
        let recon = d.compose(&d.sigma);
        assert!(
            (recon - f).norm() <= 1e-14 * scale,
            "reconstruction {} for {f}",
            (recon - f).norm() / scale
        );
        for m in [d.u, d.v] {
            assert!((m.transpose() * m - Matrix3::identity()).norm() < 1e-14);
            assert!((m.determinant() - 1.0).abs() < 1e-14);
        }
        let s = d.sigma;
        assert!(
            s[0] >= s[1] && s[1] >= s[2].abs() - 1e-15 * scale,
            "order {s}"
        );
        assert!(s[0] >= 0.0 && s[1] >= 0.0);
        let det = f.determinant();
        if det.abs() > 1e-12 * scale.powi(3) {
            assert_eq!(s[2] < 0.0, det < 0.0, "sign of σ3 {s} vs det {det}");
        }
        d
    }

    #[test]
    fn random_and_inverted_matrices_decompose() {
        let mut r = rng(1);
        for _ in 0..500 {
            let f = random_matrix(&mut r, 2.0);
            check(&f);
            // Force an inversion.
            check(&(f * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0))));
        }
    }

    #[test]
    fn degenerate_matrices_decompose() {
        let mut r = rng(2);
        let q = random_rotation(&mut r);
        let p = random_rotation(&mut r);
        let diag = |a: f64, b: f64, c: f64| q * Matrix3::from_diagonal(&Vector3::new(a, b, c)) * p;
        let cases = [
            Matrix3::zeros(),
            Matrix3::identity(),
            -Matrix3::identity(),
            q,
            diag(1.0, 1.0, 0.0),
            diag(1.0, 0.0, 0.0),
            diag(3.0, 3.0, -3.0),
            diag(1.0, 1e-9, 1e-12),
            diag(1.0, 1.0, -1e-13),
            diag(2.0, 1.0, -1.0),
        ];
        for f in &cases {
            check(f);
        }
        // Small singular values are accurate to the rounding of F itself (≈ ε‖F‖, the
        // rounding of forming Q Σ P), not to ε‖F‖²/σ3 as via the eigenvalues of FᵀF.
        let d = check(&diag(1.0, 0.5, 1e-9));
        assert!((d.sigma[2] - 1e-9).abs() < 1e-15, "σ3 = {}", d.sigma[2]);
        let d = check(&diag(1.0, 0.5, -1e-9));
        assert!((d.sigma[2] + 1e-9).abs() < 1e-15, "σ3 = {}", d.sigma[2]);
        // With F exact (a permuted diagonal), Jacobi recovers tiny σ to full relative accuracy.
        let perm = Matrix3::new(0.0, 1e-9, 0.0, 0.0, 0.0, 0.5, 1.0, 0.0, 0.0);
        let d = check(&perm);
        assert!(
            (d.sigma - Vector3::new(1.0, 0.5, 1e-9)).norm() < 1e-24,
            "{}",
            d.sigma
        );
    }

    #[test]
    fn polar_factors() {
        let mut r = rng(3);
        for _ in 0..100 {
            let f = random_matrix(&mut r, 1.0);
            let d = RotSvd::new(&f);
            let (rot, s) = (d.rotation(), d.stretch());
            assert!((rot * s - f).norm() < 1e-13 * f.norm());
            assert!((s - s.transpose()).norm() < 1e-13 * f.norm());
            assert!((rot.determinant() - 1.0).abs() < 1e-13);
        }
        // A pure rotation is its own rotation factor, with S = I.
        let q = random_rotation(&mut r);
        let d = RotSvd::new(&q);
        assert!((d.rotation() - q).norm() < 1e-14);
        assert!((d.stretch() - Matrix3::identity()).norm() < 1e-14);
    }

    #[test]
    fn nan_input_terminates_without_panic() {
        let mut f = Matrix3::identity();
        f[(1, 2)] = f64::NAN;
        let d = RotSvd::new(&f);
        assert!(d.sigma.iter().any(|s| s.is_nan()));
    }
}
