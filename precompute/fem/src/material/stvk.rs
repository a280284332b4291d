//! St. Venant–Kirchhoff, paper eq. 3: with the Green strain E = ½ (FᵀF − I),
//!
//! Ψ = μ E:E + λ/2 tr²(E),  P = F S,  S = 2μ E + λ tr(E) I (second Piola–Kirchhoff stress).
//!
//! (The paper writes the constants as k/(2(1+ν)) = μ and kν/(2(1+ν)(1−2ν)) = λ/2.)
//!
//! Tangent, from dP = dF S + F dS with dE = ½ (dFᵀ F + Fᵀ dF) and tr dE = F : dF, in index form
//!
//! ∂Pij/∂Fab = δia Sbj + μ (Fib Faj + (F Fᵀ)ia δbj) + λ Fij Fab,
//!
//! symmetric under (ij) ↔ (ab) as a Hessian must be. A polynomial in F: defined and finite
//! for every F, inverted or singular (it does not resist inversion, which is StVK's known
//! weakness, but it never produces NaN).
//!
//! From the displacement gradient G (F = I + G), `energy_g` / `pk1_g` use
//! E = ½(G + Gᵀ + GᵀG) and P = S + G S, exact in relative terms at any strain.

use super::{Elastic, Material, MaterialKind, Tangent, vec_index};
use nalgebra::Matrix3;

/// St. Venant–Kirchhoff material.
#[derive(Debug, Clone, Copy)]
pub struct Stvk {
    e: Elastic,
}

impl Stvk {
    /// A StVK material with the given elastic constants.
    pub fn new(e: Elastic) -> Self {
        Self { e }
    }

    /// Green strain E and second Piola–Kirchhoff stress S.
    fn green_and_pk2(&self, f: &Matrix3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
        self.pk2_of_green((f.transpose() * f - Matrix3::identity()) * 0.5)
    }

    /// E = ½(G + Gᵀ + GᵀG) from the displacement gradient: no I − I cancellation, so E keeps
    /// full relative precision at any strain.
    fn green_and_pk2_g(&self, g: &Matrix3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
        self.pk2_of_green((g + g.transpose() + g.transpose() * g) * 0.5)
    }

    fn pk2_of_green(&self, e: Matrix3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
        let s = e * (2.0 * self.e.mu) + Matrix3::identity() * (self.e.lambda * e.trace());
        (e, s)
    }

    fn energy_of_green(&self, e: &Matrix3<f64>) -> f64 {
        let tr = e.trace();
        self.e.mu * e.norm_squared() + 0.5 * self.e.lambda * tr * tr
    }
}

impl Material for Stvk {
    fn energy(&self, f: &Matrix3<f64>) -> f64 {
        self.energy_of_green(&self.green_and_pk2(f).0)
    }

    fn pk1(&self, f: &Matrix3<f64>) -> Matrix3<f64> {
        f * self.green_and_pk2(f).1
    }

    fn energy_g(&self, g: &Matrix3<f64>) -> f64 {
        self.energy_of_green(&self.green_and_pk2_g(g).0)
    }

    /// P = (I + G) S = S + G S: S is O(strain) and accurate, so is P.
    fn pk1_g(&self, g: &Matrix3<f64>) -> Matrix3<f64> {
        let s = self.green_and_pk2_g(g).1;
        s + g * s
    }

    fn dpdf(&self, f: &Matrix3<f64>) -> Tangent {
        let (mu, lambda) = (self.e.mu, self.e.lambda);
        let s = self.green_and_pk2(f).1;
        let f_ft = f * f.transpose();
        Tangent::from_fn(|row, col| {
            let (i, j) = (row % 3, row / 3);
            let (a, b) = (col % 3, col / 3);
            debug_assert_eq!((vec_index(i, j), vec_index(a, b)), (row, col));
            let delta = |x: usize, y: usize| if x == y { 1.0 } else { 0.0 };
            delta(i, a) * s[(b, j)]
                + mu * (f[(i, b)] * f[(a, j)] + f_ft[(i, a)] * delta(b, j))
                + lambda * f[(i, j)] * f[(a, b)]
        })
    }

    fn kind(&self) -> MaterialKind {
        MaterialKind::Stvk
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// Uniaxial stretch F = diag(s, 1, 1), s = 2, with k = 1000, ν = 0.25 (μ = λ = 400). By
    /// hand: E = diag((s² − 1)/2, 0, 0) = diag(1.5, 0, 0), tr E = 1.5;
    /// S11 = 2μ·1.5 + λ·1.5 = 1800, S22 = S33 = λ·1.5 = 600;
    /// P = F S: P11 = 2·1800 = 3600, P22 = P33 = 600;
    /// Ψ = μ·1.5² + λ/2·1.5² = 900 + 450 = 1350.
    #[test]
    fn uniaxial_stretch_by_hand() {
        let m = Stvk::new(Elastic::new(1000.0, 0.25).unwrap());
        let f = Matrix3::from_diagonal(&Vector3::new(2.0, 1.0, 1.0));
        assert!((m.energy(&f) - 1350.0).abs() < 1e-10);
        let want = Matrix3::from_diagonal(&Vector3::new(3600.0, 600.0, 600.0));
        assert!((m.pk1(&f) - want).norm() < 1e-10, "{}", m.pk1(&f));
    }

    /// StVK's known defect, kept on purpose (it is the paper's law): a full inversion
    /// F = −I is another rest state, with zero energy and zero stress.
    #[test]
    fn point_reflection_is_stress_free() {
        let m = Stvk::new(Elastic::new(1000.0, 0.25).unwrap());
        let f = -Matrix3::identity();
        assert_eq!(m.energy(&f), 0.0);
        assert_eq!(m.pk1(&f), Matrix3::zeros());
    }
}
