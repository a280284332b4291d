//! One linear tetrahedron: rest shape, deformation gradient, nodal forces and the 12×12
//! tangent (Sifakis & Barbič, "FEM simulation of 3D deformable solids", SIGGRAPH 2012
//! course, §4; paper §3.1).
//!
//! With rest vertices x̄₀..x̄₃ the rest edge matrix is Dm = [x̄₁−x̄₀, x̄₂−x̄₀, x̄₃−x̄₀], the rest
//! volume W = det(Dm)/6, and F = Ds Dm⁻¹ with Ds the deformed edge matrix. Writing
//! F = I + Σₐ uₐ gₐᵀ with the constant shape-function gradients gₐ = ∇Nₐ (g₁..g₃ are the rows
//! of Dm⁻¹, g₀ = −g₁−g₂−g₃) gives the same F without subtracting nearly equal positions, so
//! small displacements keep full relative precision — as long as G = F − I itself is what
//! the material sees: forming I + G rounds G to an absolute ε, so the model evaluates the
//! materials from G ([`TetGeometry::displacement_gradient`], `Material::*_g`).
//!
//! - Energy: W Ψ(F).
//! - Internal force on vertex a: fₐ = ∂(WΨ)/∂uₐ = W P gₐ (the elastic force H = −W P Dm⁻ᵀ of
//!   the course notes is its negative, for vertices 1..3).
//! - Tangent: ∂F_ik/∂u_{a,m} = δ_im g_{a,k}, so
//!   K_{(a,m),(b,n)} = W Σ_{k,l} g_{a,k} C_{(m,k),(n,l)} g_{b,l} with C = ∂vec(P)/∂vec(F).

use crate::material::{Tangent, vec_index};
use nalgebra::{Matrix3, SymmetricEigen};

/// Entries of an element matrix: 12 × 12, row-major over local DOFs `3a + m`.
pub const ELEMENT_ENTRIES: usize = 144;

/// Rest geometry of one tet, computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TetGeometry {
    /// Dm⁻¹, the inverse rest edge matrix.
    pub dm_inv: Matrix3<f64>,
    /// Shape-function gradients gₐ = ∇Nₐ, one per vertex.
    pub grads: [[f64; 3]; 4],
    /// Rest volume W > 0.
    pub volume: f64,
}

impl TetGeometry {
    /// Rest geometry of the tet with vertices `x` (positively oriented). `None` if Dm is not
    /// invertible, which a validated mesh rules out.
    pub fn new(x: [[f64; 3]; 4]) -> Option<Self> {
        let col = |a: usize| {
            nalgebra::Vector3::new(x[a][0] - x[0][0], x[a][1] - x[0][1], x[a][2] - x[0][2])
        };
        let dm = Matrix3::from_columns(&[col(1), col(2), col(3)]);
        let volume = dm.determinant() / 6.0;
        let dm_inv = dm.try_inverse()?;
        if !(volume > 0.0 && dm_inv.iter().all(|v| v.is_finite())) {
            return None;
        }
        let mut grads = [[0.0; 3]; 4];
        for j in 0..3 {
            for k in 0..3 {
                grads[j + 1][k] = dm_inv[(j, k)];
                grads[0][k] -= dm_inv[(j, k)];
            }
        }
        Some(Self {
            dm_inv,
            grads,
            volume,
        })
    }

    /// F = I + Σₐ uₐ gₐᵀ for the vertex displacements `u`.
    #[inline]
    pub fn deformation_gradient(&self, u: &[[f64; 3]; 4]) -> Matrix3<f64> {
        Matrix3::identity() + self.displacement_gradient(u)
    }

    /// G = ∇u = Σₐ uₐ gₐᵀ = F − I for the vertex displacements `u`, computed from the
    /// displacements themselves: accurate to relative rounding at any scale, where F − I
    /// would keep only an absolute ε (the materials' `*_g` methods take it).
    #[inline]
    pub fn displacement_gradient(&self, u: &[[f64; 3]; 4]) -> Matrix3<f64> {
        let mut g = Matrix3::zeros();
        for (ua, ga) in u.iter().zip(&self.grads) {
            for i in 0..3 {
                for k in 0..3 {
                    g[(i, k)] += ua[i] * ga[k];
                }
            }
        }
        g
    }

    /// Internal nodal forces fₐ = W P gₐ, written as 12 values (vertex-major).
    #[inline]
    pub fn forces(&self, p: &Matrix3<f64>, out: &mut [f64]) {
        debug_assert_eq!(out.len(), 12);
        for (a, ga) in self.grads.iter().enumerate() {
            for i in 0..3 {
                out[3 * a + i] =
                    self.volume * (p[(i, 0)] * ga[0] + p[(i, 1)] * ga[1] + p[(i, 2)] * ga[2]);
            }
        }
    }

    /// The 12×12 tangent W Bᵀ C B, row-major into `out` (144 values).
    ///
    /// Done in two contractions (T = C B, then Bᵀ T) that exploit the sparsity of B
    /// (∂F_ik/∂u_{a,m} = δ_im g_{a,k}): ≈760 multiplies instead of ≈2300 for dense products.
    pub fn stiffness(&self, c: &Tangent, out: &mut [f64]) {
        debug_assert_eq!(out.len(), ELEMENT_ENTRIES);
        // t[p][3b + n] = Σ_l C[p, (n, l)] g_{b,l}
        let mut t = [[0.0f64; 12]; 9];
        for (p, tp) in t.iter_mut().enumerate() {
            for (b, gb) in self.grads.iter().enumerate() {
                for n in 0..3 {
                    tp[3 * b + n] = c[(p, vec_index(n, 0))] * gb[0]
                        + c[(p, vec_index(n, 1))] * gb[1]
                        + c[(p, vec_index(n, 2))] * gb[2];
                }
            }
        }
        for (a, ga) in self.grads.iter().enumerate() {
            for m in 0..3 {
                let row = &mut out[12 * (3 * a + m)..12 * (3 * a + m) + 12];
                let t0 = &t[vec_index(m, 0)];
                let t1 = &t[vec_index(m, 1)];
                let t2 = &t[vec_index(m, 2)];
                for (col, r) in row.iter_mut().enumerate() {
                    *r = self.volume * (ga[0] * t0[col] + ga[1] * t1[col] + ga[2] * t2[col]);
                }
            }
        }
    }
}

/// The nearest (Frobenius) positive semi-definite matrix to the symmetric part of `c`:
/// eigenvalues below zero are clamped to zero.
///
/// This is the definiteness fix of the Newton solver: an element tangent W Bᵀ C⁺ B built
/// from the projected C⁺ is PSD, so the assembled stiffness is too (Teran et al., "Robust
/// quasistatic finite elements and flesh simulation", SCA 2005, project per element for the
/// same reason). A Hessian is symmetric in exact arithmetic; the symmetrisation only removes
/// round-off.
pub fn project_psd(c: &Tangent) -> Tangent {
    let sym = (c + c.transpose()) * 0.5;
    let eig = SymmetricEigen::new(sym);
    if eig.eigenvalues.iter().all(|&l| l >= 0.0) {
        return sym;
    }
    let clamped = eig.eigenvalues.map(|l| l.max(0.0));
    let q = &eig.eigenvectors;
    q * Tangent::from_diagonal(&clamped) * q.transpose()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{self, MaterialKind};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_tet(rng: &mut ChaCha8Rng) -> [[f64; 3]; 4] {
        loop {
            let mut x = [[0.0; 3]; 4];
            for p in &mut x {
                for c in p.iter_mut() {
                    *c = rng.random_range(-1.0..1.0);
                }
            }
            if crate::mesh::signed_volume(x) > 0.05 {
                return x;
            }
        }
    }

    #[test]
    fn gradients_reproduce_linear_fields_and_sum_to_zero() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let x = random_tet(&mut rng);
        let g = TetGeometry::new(x).unwrap();
        // u = A x̄ for a random A must give F = I + A exactly (linear completeness).
        let a = Matrix3::from_fn(|_, _| rng.random_range(-0.5..0.5));
        let u = x.map(|p| {
            let v = a * nalgebra::Vector3::from(p);
            [v[0], v[1], v[2]]
        });
        let f = g.deformation_gradient(&u);
        assert!((f - Matrix3::identity() - a).norm() < 1e-12);
        for k in 0..3 {
            let s: f64 = g.grads.iter().map(|ga| ga[k]).sum();
            assert!(s.abs() < 1e-12);
        }
        assert!((g.volume - crate::mesh::signed_volume(x)).abs() < 1e-14);
    }

    #[test]
    fn projection_is_psd_and_keeps_psd_input() {
        let lin = material::make(MaterialKind::Linear, 1e3, 0.3).unwrap();
        let c = lin.dpdf(&Matrix3::identity());
        assert!((project_psd(&c) - c).norm() < 1e-12 * c.norm());
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let m = Tangent::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let p = project_psd(&m);
        let e = SymmetricEigen::new(p).eigenvalues;
        assert!(e.iter().all(|&l| l > -1e-12));
        // Projection is idempotent.
        assert!((project_psd(&p) - p).norm() < 1e-10);
    }
}
