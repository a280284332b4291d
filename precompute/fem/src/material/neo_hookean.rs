//! Compressible Neo-Hookean, paper eq. 8:
//!
//! Ψ = k/(4(1+ν)) [I1 − log I3 − 3] + kν/(8(1+ν)(1−2ν)) log²(I3)
//!   = μ/2 (I1 − 3) − μ log J + λ/2 (log J)²,
//!
//! with I1 = ‖F‖²_F = Σσi², I3 = det(FᵀF) = J², J = det F. Then
//!
//! P = μ (F − F⁻ᵀ) + λ log J F⁻ᵀ,
//! ∂Pij/∂Fab = μ δia δjb + (μ − λ log J) (F⁻ᵀ)ib (F⁻ᵀ)aj + λ (F⁻ᵀ)ij (F⁻ᵀ)ab,
//!
//! using d(F⁻ᵀ) = −F⁻ᵀ dFᵀ F⁻ᵀ and d log J = F⁻ᵀ : dF; the tangent is symmetric under
//! (ij) ↔ (ab).
//!
//! # Inversion policy
//!
//! Ψ is undefined for J ≤ 0 and P, ∂P/∂F blow up as J → 0⁺. So:
//! - [`Material::energy`] returns `+∞` for J ≤ 0 (and for non-finite F), so a line search
//!   rejects any step that inverts or collapses an element. For J > 0 it is exact.
//! - [`Material::pk1`] and [`Material::dpdf`] are never NaN or infinite for finite F. They are
//!   evaluated at a regularised F̃ = U diag(max(σi, [`MIN_STRETCH`])) Vᵀ, built from the
//!   rotation-variant SVD (signed σ3 < 0 for inverted F). When every signed σi ≥ MIN_STRETCH,
//!   F̃ = F and the results are exact; the clamp is continuous in F, so the stress is too
//!   (except on the measure-zero set of inverted F with σ2 = |σ3|, where the rotation-variant
//!   SVD cannot tell which direction is the inverted one; the output is finite there too).
//!   Inside the clamped region (some principal stretch below 5 %, or inverted) the stress
//!   is that of the nearest admissible stretch — it pushes an inverted element back towards
//!   J > 0 — but it is not the gradient of `energy` there; the solver only meets that region
//!   transiently, since the line search never accepts a step to J ≤ 0.
//!
//! From the displacement gradient G (F = I + G), `energy_g` and `pk1_g` compute
//! J − 1 = tr G + i₂(G) + det G (i₂ the sum of principal 2×2 minors), log J = log1p(J − 1),
//! F − F⁻ᵀ = G + F⁻ᵀGᵀ and I1 − 3 = 2 tr G + ‖G‖², so no O(1) quantities are subtracted and
//! the stress keeps full relative precision at any strain (see the methods). For J < ½ (and
//! where the regularisation may act) they take the F path: J − 1 has nothing to save there.
//!
//! The SVD is skipped on the common path: σ3 = J/(σ1σ2) ≥ 2J/‖F‖²_F, so when
//! 2J ≥ MIN_STRETCH ‖F‖²_F no singular value can be clamped and F itself is used.

use super::svd::RotSvd;
use super::{Elastic, Material, MaterialKind, Tangent, vec_index};
use nalgebra::Matrix3;

/// Smallest signed principal stretch at which `pk1`/`dpdf` are evaluated (see the module's
/// inversion policy). 5 %: compressions the paper's examples reach are far above it, and the
/// stress at the clamp, about (μ + λ |log J|)/0.05, stays finite and well scaled.
pub const MIN_STRETCH: f64 = 0.05;

/// Compressible Neo-Hookean material.
#[derive(Debug, Clone, Copy)]
pub struct NeoHookean {
    e: Elastic,
}

impl NeoHookean {
    /// A Neo-Hookean material with the given elastic constants.
    pub fn new(e: Elastic) -> Self {
        Self { e }
    }

    /// F itself when all its signed singular values are ≥ [`MIN_STRETCH`], otherwise F with
    /// them clamped there. The result always has det ≥ MIN_STRETCH³ > 0.
    pub fn regularised(f: &Matrix3<f64>) -> Matrix3<f64> {
        let j = f.determinant();
        if j > 0.0 && 2.0 * j >= MIN_STRETCH * f.norm_squared() {
            return *f;
        }
        let d = RotSvd::new(f);
        d.compose(&d.sigma.map(|s| s.max(MIN_STRETCH)))
    }

    /// log J and F⁻ᵀ of a regularised F (J > 0 guaranteed by [`Self::regularised`]).
    fn log_j_inv_t(f: &Matrix3<f64>) -> (f64, Matrix3<f64>) {
        let cof = cofactor(f);
        // J = c0 · (c1 × c2), the first column of cof(F) dotted with the first column of F.
        let j = f.column(0).dot(&cof.column(0));
        (j.ln(), cof / j)
    }
}

/// i₂(G), the sum of the principal 2×2 minors of G, so that
/// det(I + G) = 1 + tr G + i₂(G) + det G.
fn second_invariant(g: &Matrix3<f64>) -> f64 {
    g[(0, 0)] * g[(1, 1)] - g[(0, 1)] * g[(1, 0)] + g[(0, 0)] * g[(2, 2)] - g[(0, 2)] * g[(2, 0)]
        + g[(1, 1)] * g[(2, 2)]
        - g[(1, 2)] * g[(2, 1)]
}

/// J − 1 = det(I + G) − 1 = tr G + i₂(G) + det G, without the cancellation of det F − 1.
fn det_minus_one(g: &Matrix3<f64>) -> f64 {
    g.trace() + second_invariant(g) + g.determinant()
}

/// x − log(1 + x), accurate for small |x| too (where it is ≈ x²/2 and the direct difference
/// would lose every digit): the series Σₙ≥₂ (−1)ⁿ xⁿ/n for |x| < 0.1, with 17 terms the
/// truncation is below |x|¹⁸/18 < 10⁻¹⁶·x²/2; the direct form elsewhere (it loses at most
/// ~2 digits at |x| = 0.1 and fewer beyond).
fn x_minus_log1p(x: f64) -> f64 {
    if x.abs() < 0.1 {
        // Horner over c_n = (−1)ⁿ/n, n = 2..18, factored as x² Σ c_{n} x^{n−2}.
        let mut acc = 0.0;
        for n in (2..=18).rev() {
            let c = if n % 2 == 0 { 1.0 } else { -1.0 } / n as f64;
            acc = acc * x + c;
        }
        acc * x * x
    } else {
        x - x.ln_1p()
    }
}

/// Cofactor matrix cof(F) = J F⁻ᵀ = ∂J/∂F, by columns: (c1 × c2, c2 × c0, c0 × c1).
fn cofactor(f: &Matrix3<f64>) -> Matrix3<f64> {
    let (c0, c1, c2) = (f.column(0), f.column(1), f.column(2));
    Matrix3::from_columns(&[c1.cross(&c2), c2.cross(&c0), c0.cross(&c1)])
}

impl Material for NeoHookean {
    fn energy(&self, f: &Matrix3<f64>) -> f64 {
        let j = f.determinant();
        // NaN goes to +∞ too: a line search must reject it either way.
        if j.is_nan() || j <= 0.0 {
            return f64::INFINITY;
        }
        let log_j = j.ln();
        let (mu, lambda) = (self.e.mu, self.e.lambda);
        0.5 * mu * (f.norm_squared() - 3.0) - mu * log_j + 0.5 * lambda * log_j * log_j
    }

    fn pk1(&self, f: &Matrix3<f64>) -> Matrix3<f64> {
        let f = Self::regularised(f);
        let (log_j, g) = Self::log_j_inv_t(&f);
        (f - g) * self.e.mu + g * (self.e.lambda * log_j)
    }

    fn dpdf(&self, f: &Matrix3<f64>) -> Tangent {
        let f = Self::regularised(f);
        let (log_j, g) = Self::log_j_inv_t(&f);
        let (mu, lambda) = (self.e.mu, self.e.lambda);
        let c = mu - lambda * log_j;
        Tangent::from_fn(|row, col| {
            let (i, j) = (row % 3, row / 3);
            let (a, b) = (col % 3, col / 3);
            debug_assert_eq!((vec_index(i, j), vec_index(a, b)), (row, col));
            let id = if row == col { mu } else { 0.0 };
            id + c * g[(i, b)] * g[(a, j)] + lambda * g[(i, j)] * g[(a, b)]
        })
    }

    /// Ψ = μ/2 ‖G‖² + μ (tr G − log J) + λ/2 log² J with I1 − 3 = 2 tr G + ‖G‖², and
    /// tr G − log J = (x − log1p x) − (i₂ + det G), x = J − 1: every term is O(‖G‖²), no
    /// O(‖G‖) terms cancel.
    fn energy_g(&self, g: &Matrix3<f64>) -> f64 {
        let x = det_minus_one(g);
        // Far from J = 1 (J < ½, including J ≤ 0 and NaN) J − 1 has no digits to save and J
        // itself is better taken from F.
        if x.is_nan() || x < -0.5 {
            return self.energy(&(Matrix3::identity() + g));
        }
        let log_j = x.ln_1p();
        let (mu, lambda) = (self.e.mu, self.e.lambda);
        let tr_minus_log = x_minus_log1p(x) - (second_invariant(g) + g.determinant());
        0.5 * mu * g.norm_squared() + mu * tr_minus_log + 0.5 * lambda * log_j * log_j
    }

    /// P = μ (G + F⁻ᵀGᵀ) + λ log J F⁻ᵀ, using F − F⁻ᵀ = G + F⁻ᵀ(Fᵀ − I) and
    /// log J = log1p(J − 1). For J < ½ or where the regularisation may act, the F path.
    fn pk1_g(&self, g: &Matrix3<f64>) -> Matrix3<f64> {
        let f = Matrix3::identity() + g;
        let x = det_minus_one(g);
        let j = 1.0 + x;
        // As in `energy_g`, and the F path wherever the regularisation may act.
        if !(x >= -0.5 && 2.0 * j >= MIN_STRETCH * f.norm_squared()) {
            return self.pk1(&f);
        }
        let inv_t = cofactor(&f) / j;
        (g + inv_t * g.transpose()) * self.e.mu + inv_t * (self.e.lambda * x.ln_1p())
    }

    fn kind(&self) -> MaterialKind {
        MaterialKind::NeoHookean
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::test_util::{random_rotation, rng};
    use nalgebra::Vector3;

    fn mat() -> NeoHookean {
        // k = 1000, ν = 0.25 gives μ = λ = 400.
        NeoHookean::new(Elastic::new(1000.0, 0.25).unwrap())
    }

    /// Uniaxial stretch F = diag(s, 1, 1), μ = λ = 400. By hand: J = s, F⁻ᵀ = diag(1/s, 1, 1),
    /// P11 = μ (s − 1/s) + λ ln s / s, P22 = P33 = μ (1 − 1) + λ ln s = λ ln s,
    /// Ψ = μ/2 (s² − 1) − μ ln s + λ/2 ln² s.
    /// s = 2: P11 = 600 + 200 ln 2 = 738.6294361…, P22 = 400 ln 2 = 277.2588722…,
    ///        Ψ = 600 − 400 ln 2 + 200 ln² 2 = 418.8317…;
    /// s = ½: P11 = 400 (−1.5) − 800 ln 2 = −1154.5177444…, P22 = −277.2588722…,
    ///        Ψ = −150 + 400 ln 2 + 200 ln² 2 = 223.3494750…
    #[test]
    fn uniaxial_by_hand() {
        let m = mat();
        let ln2 = std::f64::consts::LN_2;
        for (s, p11, p22, psi) in [
            (
                2.0,
                600.0 + 200.0 * ln2,
                400.0 * ln2,
                600.0 - 400.0 * ln2 + 200.0 * ln2 * ln2,
            ),
            (
                0.5,
                -600.0 - 800.0 * ln2,
                -400.0 * ln2,
                -150.0 + 400.0 * ln2 + 200.0 * ln2 * ln2,
            ),
        ] {
            let f = Matrix3::from_diagonal(&Vector3::new(s, 1.0, 1.0));
            let want = Matrix3::from_diagonal(&Vector3::new(p11, p22, p22));
            assert!((m.pk1(&f) - want).norm() < 1e-10, "{}", m.pk1(&f));
            assert!((m.energy(&f) - psi).abs() < 1e-10);
        }
        assert!((600.0 + 200.0 * ln2 - 738.629_436_1).abs() < 1e-7);
        assert!((-150.0 + 400.0 * ln2 + 200.0 * ln2 * ln2 - 223.349_475_0).abs() < 1e-7);
    }

    /// The energy is the paper's eq. 8 verbatim, written in k, ν, I1 and I3.
    #[test]
    fn energy_is_paper_eq_8() {
        let (k, nu) = (3.0e5, 0.42);
        let m = NeoHookean::new(Elastic::new(k, nu).unwrap());
        let mut r = rng(11);
        for _ in 0..50 {
            let f = random_rotation(&mut r)
                * Matrix3::from_diagonal(&Vector3::new(1.7, 0.9, 0.4))
                * random_rotation(&mut r);
            let i1 = f.norm_squared();
            let i3 = (f.transpose() * f).determinant();
            let eq8 = k / (4.0 * (1.0 + nu)) * (i1 - i3.ln() - 3.0)
                + k * nu / (8.0 * (1.0 + nu) * (1.0 - 2.0 * nu)) * i3.ln().powi(2);
            assert!(
                (m.energy(&f) - eq8).abs() <= 1e-10 * eq8.abs(),
                "{} vs {eq8}",
                m.energy(&f)
            );
        }
    }

    /// The regularisation is the identity above the clamp, continuous across it, and the
    /// cheap test that skips the SVD agrees with the SVD.
    #[test]
    fn regularisation_is_exact_above_clamp_and_continuous() {
        let mut r = rng(12);
        for _ in 0..50 {
            let (q, p) = (random_rotation(&mut r), random_rotation(&mut r));
            let at = |s3: f64| q * Matrix3::from_diagonal(&Vector3::new(1.5, 1.0, s3)) * p;
            // Above the clamp (some of these take the SVD path, since the cheap bound is loose).
            for s3 in [1.0, 0.3, 0.1, 0.06, MIN_STRETCH] {
                let f = at(s3);
                assert!(
                    (NeoHookean::regularised(&f) - f).norm() < 1e-13,
                    "s3 = {s3}"
                );
            }
            // Below it every σ3 maps to the clamp.
            for s3 in [0.04, 0.0, -0.3, -0.9] {
                let want = at(MIN_STRETCH);
                assert!(
                    (NeoHookean::regularised(&at(s3)) - want).norm() < 1e-13,
                    "s3 = {s3}"
                );
            }
        }
    }

    /// Between the cheap bound and the clamp (2J < MIN_STRETCH ‖F‖² but every σ ≥
    /// MIN_STRETCH) the SVD path is taken and must still be exact: FD checks there.
    #[test]
    fn svd_path_above_clamp_matches_finite_differences() {
        let m = mat();
        let mut r = rng(13);
        for _ in 0..20 {
            let f = random_rotation(&mut r)
                * Matrix3::from_diagonal(&Vector3::new(4.0, 0.5, 0.06))
                * random_rotation(&mut r);
            assert!(2.0 * f.determinant() < MIN_STRETCH * f.norm_squared());
            let h = 1e-7;
            let mut fd_p = Matrix3::zeros();
            let mut fd_t = Tangent::zeros();
            for a in 0..9 {
                let mut e = Matrix3::zeros();
                e[a] = h;
                fd_p[a] = (m.energy(&(f + e)) - m.energy(&(f - e))) / (2.0 * h);
                let col = (m.pk1(&(f + e)) - m.pk1(&(f - e))) / (2.0 * h);
                fd_t.column_mut(a).copy_from_slice(col.as_slice());
            }
            let (p, t) = (m.pk1(&f), m.dpdf(&f));
            assert!(
                (fd_p - p).norm() <= 1e-6 * p.norm(),
                "{:e}",
                (fd_p - p).norm() / p.norm()
            );
            assert!(
                (fd_t - t).norm() <= 1e-6 * t.norm(),
                "{:e}",
                (fd_t - t).norm() / t.norm()
            );
        }
    }

    /// x − log1p(x) against its series to high order (|x| small: the series is exact to
    /// rounding there), and the two branches meet continuously at |x| = 0.1.
    #[test]
    fn x_minus_log1p_is_accurate() {
        for x in [1e-12, -3e-9, 1e-5, 0.02, -0.07] {
            let series: f64 = (2..40)
                .map(|n| (if n % 2 == 0 { 1.0 } else { -1.0 }) * f64::powi(x, n) / n as f64)
                .sum();
            let v = x_minus_log1p(x);
            assert!(
                (v - series).abs() <= 4.0 * f64::EPSILON * series,
                "{x}: {v} vs {series}"
            );
        }
        for x in [0.1, -0.1] {
            let (below, above) = (x_minus_log1p(x * (1.0 - 1e-15)), x_minus_log1p(x));
            assert!((below - above).abs() <= 1e-12 * above, "{below} vs {above}");
        }
        assert_eq!(x_minus_log1p(0.0), 0.0);
    }

    /// Inverted and collapsed elements: energy +∞, stress pushing back out (P33 of a
    /// flattened diag(1, 1, σ3) is a strong compression resistance, i.e. negative).
    #[test]
    fn inverted_pushes_back() {
        let m = mat();
        for s3 in [0.0, -0.5] {
            let f = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, s3));
            assert_eq!(m.energy(&f), f64::INFINITY);
            let p = m.pk1(&f);
            assert!(p.iter().all(|x| x.is_finite()));
            assert!(p[(2, 2)] < -1000.0, "{p}");
        }
    }
}
