//! Linear elasticity, paper eqs. 1–2: Ψ = μ ε:ε + λ/2 tr²(ε), ε = ½(G + Gᵀ), G = F − I,
//! P = μ (G + Gᵀ) + λ tr(G) I.
//!
//! A function of G alone: `energy_g` / `pk1_g` are the law, `energy` / `pk1` form G = F − I.

use super::{Elastic, Material, MaterialKind, Tangent, vec_index};
use nalgebra::Matrix3;

/// Linear (small-strain) elasticity. Defined for every F, inverted or not.
#[derive(Debug, Clone, Copy)]
pub struct Linear {
    e: Elastic,
}

impl Linear {
    /// A linear material with the given elastic constants.
    pub fn new(e: Elastic) -> Self {
        Self { e }
    }
}

impl Material for Linear {
    fn energy(&self, f: &Matrix3<f64>) -> f64 {
        self.energy_g(&(f - Matrix3::identity()))
    }

    fn pk1(&self, f: &Matrix3<f64>) -> Matrix3<f64> {
        self.pk1_g(&(f - Matrix3::identity()))
    }

    // The law is a function of G: from G directly it is exact to rounding at any scale.
    fn energy_g(&self, g: &Matrix3<f64>) -> f64 {
        let eps = (g + g.transpose()) * 0.5;
        let tr = eps.trace();
        self.e.mu * eps.component_mul(&eps).sum() + 0.5 * self.e.lambda * tr * tr
    }

    fn pk1_g(&self, g: &Matrix3<f64>) -> Matrix3<f64> {
        (g + g.transpose()) * self.e.mu + Matrix3::identity() * (self.e.lambda * g.trace())
    }

    fn dpdf(&self, _f: &Matrix3<f64>) -> Tangent {
        let mut t = Tangent::zeros();
        for i in 0..3 {
            for j in 0..3 {
                t[(vec_index(i, j), vec_index(i, j))] += self.e.mu;
                t[(vec_index(i, j), vec_index(j, i))] += self.e.mu;
            }
            for k in 0..3 {
                t[(vec_index(i, i), vec_index(k, k))] += self.e.lambda;
            }
        }
        t
    }

    fn kind(&self) -> MaterialKind {
        MaterialKind::Linear
    }
}
