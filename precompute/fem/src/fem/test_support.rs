//! Test-only helpers: a small St. Venant–Kirchhoff law (paper eq. 3) so nonlinear behaviour
//! can be tested before the real laws land, and model builders.
//!
//! Ψ = μ E:E + λ/2 tr²(E), E = ½(FᵀF − I), P = F (2μE + λ tr(E) I).

use super::Model;
use crate::material::{self, Elastic, Material, MaterialKind, Tangent, vec_index};
use crate::mesh::{TetMesh, generate};
use nalgebra::Matrix3;

/// St. Venant–Kirchhoff, defined (finite) for every F, inverted or not.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TestStvk {
    mu: f64,
    lambda: f64,
}

impl TestStvk {
    pub(crate) fn new(young: f64, poisson: f64) -> Self {
        let e = Elastic::new(young, poisson).unwrap();
        Self {
            mu: e.mu,
            lambda: e.lambda,
        }
    }

    fn green(f: &Matrix3<f64>) -> Matrix3<f64> {
        (f.transpose() * f - Matrix3::identity()) * 0.5
    }

    fn pk2(&self, e: &Matrix3<f64>) -> Matrix3<f64> {
        e * (2.0 * self.mu) + Matrix3::identity() * (self.lambda * e.trace())
    }
}

impl Material for TestStvk {
    fn energy(&self, f: &Matrix3<f64>) -> f64 {
        let e = Self::green(f);
        self.mu * e.component_mul(&e).sum() + 0.5 * self.lambda * e.trace().powi(2)
    }

    fn pk1(&self, f: &Matrix3<f64>) -> Matrix3<f64> {
        f * self.pk2(&Self::green(f))
    }

    fn dpdf(&self, f: &Matrix3<f64>) -> Tangent {
        let s = self.pk2(&Self::green(f));
        let mut t = Tangent::zeros();
        for j in 0..3 {
            for i in 0..3 {
                let mut df = Matrix3::zeros();
                df[(i, j)] = 1.0;
                let de = (df.transpose() * f + f.transpose() * df) * 0.5;
                let dp = df * s + f * self.pk2(&de);
                for q in 0..3 {
                    for p in 0..3 {
                        t[(vec_index(p, q), vec_index(i, j))] = dp[(p, q)];
                    }
                }
            }
        }
        t
    }

    fn kind(&self) -> MaterialKind {
        MaterialKind::Stvk
    }
}

/// Compressible Neo-Hookean (paper eq. 8), Ψ = μ/2 (tr FᵀF − 3) − μ ln J + λ/2 ln² J,
/// P = μ(F − F⁻ᵀ) + λ ln J F⁻ᵀ; Ψ = +∞ for J ≤ 0. Test-only: ∂P/∂F by central differences of
/// P (accurate to ≈1e-8 relative, enough for Newton), stress from J clamped at 1e-9 where
/// inverted so it stays finite.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TestNeoHookean {
    mu: f64,
    lambda: f64,
}

impl TestNeoHookean {
    pub(crate) fn new(young: f64, poisson: f64) -> Self {
        let e = Elastic::new(young, poisson).unwrap();
        Self {
            mu: e.mu,
            lambda: e.lambda,
        }
    }
}

impl Material for TestNeoHookean {
    fn energy(&self, f: &Matrix3<f64>) -> f64 {
        let j = f.determinant();
        if j.is_nan() || j <= 0.0 {
            return f64::INFINITY;
        }
        let lj = j.ln();
        0.5 * self.mu * ((f.transpose() * f).trace() - 3.0) - self.mu * lj
            + 0.5 * self.lambda * lj * lj
    }

    fn pk1(&self, f: &Matrix3<f64>) -> Matrix3<f64> {
        let j = f.determinant().max(1e-9);
        // F⁻ᵀ = cof(F) / J, with the cofactor matrix from cross products of the columns.
        let (c0, c1, c2) = (f.column(0), f.column(1), f.column(2));
        let cof = Matrix3::from_columns(&[c1.cross(&c2), c2.cross(&c0), c0.cross(&c1)]);
        let f_inv_t = cof / j;
        (f - f_inv_t) * self.mu + f_inv_t * (self.lambda * j.ln())
    }

    fn dpdf(&self, f: &Matrix3<f64>) -> Tangent {
        let h = 1e-6;
        let mut t = Tangent::zeros();
        for k in 0..9 {
            let (mut fp, mut fm) = (*f, *f);
            fp.as_mut_slice()[k] += h;
            fm.as_mut_slice()[k] -= h;
            let d = (self.pk1(&fp) - self.pk1(&fm)) / (2.0 * h);
            t.column_mut(k).copy_from_slice(d.as_slice());
        }
        t
    }

    fn kind(&self) -> MaterialKind {
        MaterialKind::NeoHookean
    }
}

/// The linear law.
pub(crate) fn linear(young: f64, poisson: f64) -> Box<dyn Material> {
    material::make(MaterialKind::Linear, young, poisson).unwrap()
}

/// Mask fixing every DOF of the nodes with x ≤ tol (a cantilever's clamped end).
pub(crate) fn clamp_x0(mesh: &TetMesh) -> Vec<bool> {
    mesh.nodes()
        .iter()
        .flat_map(|p| [p[0] <= 1e-12; 3])
        .collect()
}

/// A clamped cantilever beam `size`, `cells`, with the given law and ρ = 1000.
pub(crate) fn cantilever(size: [f64; 3], cells: [usize; 3], mat: Box<dyn Material>) -> Model {
    let mesh = generate::beam(size, cells);
    let fixed = clamp_x0(&mesh);
    Model::new(mesh, mat, 1000.0, fixed).unwrap()
}

/// Full-length load: a total `force` spread evenly over the nodes at the tip (x = max).
pub(crate) fn tip_load(model: &Model, force: [f64; 3]) -> Vec<f64> {
    let xmax = model.mesh().bbox()[1][0];
    let tip: Vec<usize> = (0..model.mesh().node_count())
        .filter(|&i| model.mesh().nodes()[i][0] >= xmax - 1e-12)
        .collect();
    let mut f = vec![0.0; model.dof_count()];
    for &i in &tip {
        for m in 0..3 {
            f[3 * i + m] = force[m] / tip.len() as f64;
        }
    }
    f
}
