//! Co-rotational linear elasticity (Müller and Gross, "Interactive virtual materials", GI 2004;
//! the energy form of McAdams et al., "Efficient elasticity for character skinning with
//! contact and collisions", SIGGRAPH 2011), the paper's "co-rotation" law:
//!
//! Ψ = μ ‖F − R‖²_F + λ/2 tr²(RᵀF − I),  P = 2μ (F − R) + λ tr(RᵀF − I) R,
//!
//! with F = R S the polar decomposition taken from the rotation-variant SVD ([`RotSvd`]), so R
//! is a proper rotation even for inverted F. In singular values Ψ = μ Σ(σi − 1)² +
//! λ/2 (Σσi − 3)², an isotropic function of the signed σ, hence defined and smooth everywhere
//! except where R itself is not unique (σ2 + σ3 = 0).
//!
//! Tangent. Differentiating P, and using tr(dRᵀ F) = −tr(W S) = 0 for the skew W = Rᵀ dR,
//!
//! dP = 2μ dF + λ tr(Rᵀ dF) R + (λ (tr S − 3) − 2μ) dR.
//!
//! From F = R S: Rᵀ dF − dFᵀ R = W S + S W, which in the SVD frame decouples into
//! W'ij (σi + σj) = (Uᵀ dF V)ij − (Uᵀ dF V)ji with dR = U W' Vᵀ. So ∂vec(R)/∂vec(F) is the sum
//! over the three twist modes Tij = (ui vjᵀ − uj viᵀ)/√2 of 2/(σi + σj) vec(Tij) vec(Tij)ᵀ,
//! which makes the whole tangent manifestly symmetric.
//!
//! Small strains: from the displacement gradient G (F = I + G), `energy_g` and `pk1_g` take
//! R and S from the symmetric polar decomposition written in G (`SmallPolar`: S − I from the
//! eigen-decomposition of FᵀF − I = G + Gᵀ + GᵀG, R − I = (G − (S − I)) S⁻¹), so σi − 1 and
//! F − R keep full relative precision at any strain. Where F is inverted or nearly singular
//! (σ_min < 0.1) they fall back to the SVD path at F = I + G, which is accurate to an
//! absolute ε·k only; the tangent always uses the SVD path (it is O(k), so that is relative
//! precision).
//!
//! Near-singular guard: the rotation-variant SVD keeps σi + σj ≥ 0, with 0 only where F is
//! inverted onto a plane (σ3 = −σ2) or collapsed. There R jumps and its derivative is
//! unbounded; we clamp σi + σj at [`MIN_TWIST_DENOMINATOR`] so the tangent stays finite (and
//! simply inexact inside that sliver).

use super::svd::RotSvd;
use super::{Elastic, Material, MaterialKind, Tangent};
use nalgebra::{Matrix3, SVector, SymmetricEigen, Vector3};

/// Floor on σi + σj in the twist-mode denominators of ∂R/∂F. F is dimensionless (≈ 1 at
/// rest), so an absolute floor is meaningful; 1e-6 bounds the R-derivative term by about
/// 2·10⁶ (λ + μ) instead of letting it reach ∞ or NaN.
pub const MIN_TWIST_DENOMINATOR: f64 = 1e-6;

/// Co-rotational linear elasticity.
#[derive(Debug, Clone, Copy)]
pub struct Corotational {
    e: Elastic,
}

impl Corotational {
    /// A co-rotational material with the given elastic constants.
    pub fn new(e: Elastic) -> Self {
        Self { e }
    }

    fn stress(&self, f: &Matrix3<f64>, d: &RotSvd) -> Matrix3<f64> {
        let r = d.rotation();
        (f - r) * (2.0 * self.e.mu) + r * (self.e.lambda * (d.sigma.sum() - 3.0))
    }

    fn tangent(&self, d: &RotSvd) -> Tangent {
        let (mu, lambda) = (self.e.mu, self.e.lambda);
        let r = d.rotation();
        let vr = SVector::<f64, 9>::from_column_slice(r.as_slice());
        let mut t = Tangent::identity() * (2.0 * mu) + vr * vr.transpose() * lambda;
        let coef = lambda * (d.sigma.sum() - 3.0) - 2.0 * mu;
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            let (ui, uj) = (d.u.column(i), d.u.column(j));
            let (vi, vj) = (d.v.column(i), d.v.column(j));
            let twist =
                (ui * vj.transpose() - uj * vi.transpose()) * std::f64::consts::FRAC_1_SQRT_2;
            let vt = SVector::<f64, 9>::from_column_slice(twist.as_slice());
            let denom = (d.sigma[i] + d.sigma[j]).max(MIN_TWIST_DENOMINATOR);
            t += vt * vt.transpose() * (coef * 2.0 / denom);
        }
        t
    }
}

impl Material for Corotational {
    fn energy(&self, f: &Matrix3<f64>) -> f64 {
        let s = RotSvd::new(f).sigma;
        let dev = s.add_scalar(-1.0);
        let tr = s.sum() - 3.0;
        self.e.mu * dev.norm_squared() + 0.5 * self.e.lambda * tr * tr
    }

    fn pk1(&self, f: &Matrix3<f64>) -> Matrix3<f64> {
        self.stress(f, &RotSvd::new(f))
    }

    fn dpdf(&self, f: &Matrix3<f64>) -> Tangent {
        self.tangent(&RotSvd::new(f))
    }

    fn pk1_dpdf(&self, f: &Matrix3<f64>) -> (Matrix3<f64>, Tangent) {
        let d = RotSvd::new(f);
        (self.stress(f, &d), self.tangent(&d))
    }

    fn energy_g(&self, g: &Matrix3<f64>) -> f64 {
        match SmallPolar::new(g) {
            Some(p) => {
                let tr = p.stretch_minus_one.sum();
                self.e.mu * p.stretch_minus_one.norm_squared() + 0.5 * self.e.lambda * tr * tr
            }
            None => self.energy(&(Matrix3::identity() + g)),
        }
    }

    /// P = 2μ (G − (R − I)) + λ tr(S − I) R, with R − I and S − I from [`SmallPolar`].
    fn pk1_g(&self, g: &Matrix3<f64>) -> Matrix3<f64> {
        match SmallPolar::new(g) {
            Some(p) => {
                let r = Matrix3::identity() + p.rotation_minus_i;
                (g - p.rotation_minus_i) * (2.0 * self.e.mu)
                    + r * (self.e.lambda * p.stretch_minus_one.sum())
            }
            None => self.pk1(&(Matrix3::identity() + g)),
        }
    }

    fn kind(&self) -> MaterialKind {
        MaterialKind::Corotational
    }
}

/// The polar decomposition I + G = R S written in G: with A = G + Gᵀ + GᵀG = FᵀF − I
/// (accurate, no I − I) and A = Q diag(a) Qᵀ, S − I = Q diag(a/(1 + √(1 + a))) Qᵀ and
/// R − I = (F − S) S⁻¹ = (G − (S − I)) S⁻¹. Only used where F is safely invertible with
/// det F > 0 (then R is the same proper rotation the rotation-variant SVD gives, so the two
/// paths agree to rounding and switching between them is continuous).
struct SmallPolar {
    /// σi − 1.
    stretch_minus_one: Vector3<f64>,
    /// R − I.
    rotation_minus_i: Matrix3<f64>,
}

/// Smallest eigenvalue of FᵀF (σ_min²) for which [`SmallPolar`] is used: σ_min ≥ 0.1 keeps
/// ‖S⁻¹‖ ≤ 10, so R − I loses at most one digit; below it the SVD path is as good.
const SMALL_POLAR_MIN_SIGMA_SQ: f64 = 1e-2;

impl SmallPolar {
    fn new(g: &Matrix3<f64>) -> Option<Self> {
        // det F = 1 + tr G + i₂ + det G > 0 rules out the inverted branch (the
        // rotation-variant SVD's negative σ3), where S is not √(FᵀF).
        let f = Matrix3::identity() + g;
        if f.determinant().is_nan() || f.determinant() <= 0.0 {
            return None;
        }
        let a = g + g.transpose() + g.transpose() * g;
        let eig = SymmetricEigen::new(a);
        if !eig
            .eigenvalues
            .iter()
            .all(|&l| l.is_finite() && 1.0 + l >= SMALL_POLAR_MIN_SIGMA_SQ)
        {
            return None;
        }
        let m = eig.eigenvalues.map(|l| l / (1.0 + (1.0 + l).sqrt()));
        let q = &eig.eigenvectors;
        let s_minus_i = q * Matrix3::from_diagonal(&m) * q.transpose();
        let s_inv = q * Matrix3::from_diagonal(&m.map(|mi| 1.0 / (1.0 + mi))) * q.transpose();
        Some(Self {
            stretch_minus_one: m,
            rotation_minus_i: (g - s_minus_i) * s_inv,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat() -> Corotational {
        // k = 1000, ν = 0.25 gives μ = λ = 400.
        Corotational::new(Elastic::new(1000.0, 0.25).unwrap())
    }

    /// Uniaxial stretch F = diag(s, 1, 1), s = 2: R = I, so by hand
    /// Ψ = μ (s − 1)² + λ/2 (s − 1)² = 400 + 200 = 600,
    /// P11 = 2μ (s − 1) + λ (s − 1) = 800 + 400 = 1200, P22 = P33 = λ (s − 1) = 400.
    #[test]
    fn uniaxial_stretch_by_hand() {
        let m = mat();
        let f = Matrix3::from_diagonal(&Vector3::new(2.0, 1.0, 1.0));
        assert!((m.energy(&f) - 600.0).abs() < 1e-10);
        let p = m.pk1(&f);
        let want = Matrix3::from_diagonal(&Vector3::new(1200.0, 400.0, 400.0));
        assert!((p - want).norm() < 1e-10, "{p}");
    }

    /// An inversion onto a plane (σ3 = −σ2) is exactly where ∂R/∂F is unbounded: the clamp
    /// must keep the tangent finite there, and bounded by the documented floor.
    #[test]
    fn twist_denominator_clamped_at_planar_inversion() {
        let m = mat();
        let f = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        let t = m.dpdf(&f);
        assert!(t.iter().all(|x| x.is_finite()));
        let bound = 2.0 * 400.0 + 3.0 * 400.0 + 2.0 * (4.0 * 400.0 + 800.0) / MIN_TWIST_DENOMINATOR;
        assert!(t.amax() <= bound, "{}", t.amax());
        // And the stress is that of a proper rotation R with RᵀF = diag(1, 1, −1) up to
        // a rotation: P stays finite and Ψ = μ·4 + λ/2·4.
        assert!((m.energy(&f) - (400.0 * 4.0 + 200.0 * 4.0)).abs() < 1e-9);
    }
}
