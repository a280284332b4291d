//! Hyperelastic materials: energy density Ψ(F), first Piola–Kirchhoff stress P = ∂Ψ/∂F and its
//! derivative ∂P/∂F, paper §3.1.
//!
//! Young's modulus k and Poisson's ratio ν as the paper uses them (eqs. 1, 3, 8), through the
//! Lamé parameters μ = k / (2(1+ν)) and λ = kν / ((1+ν)(1−2ν)).
//!
//! Conventions every material follows:
//! - `dpdf` is the 9×9 matrix ∂vec(P)/∂vec(F) with vec column-major: entry (i, j) of F is
//!   component `i + 3 j` (nalgebra's storage order, so `F.as_slice()` is vec(F)).
//! - Inversion policy: for finite F no function returns NaN. Where Ψ is undefined (Neo-Hookean at
//!   det F ≤ 0) `energy` returns `+∞`, so a line search rejects the step, and `pk1`/`dpdf`
//!   return finite values from a clamped F (its singular values floored at [`MIN_STRETCH`]);
//!   see the `neo_hookean` module. The co-rotational tangent clamps the denominators of
//!   ∂R/∂F at [`MIN_TWIST_DENOMINATOR`]. StVK and linear are polynomials, finite everywhere.
//!   A non-finite F is a caller bug; it gives non-finite (or, for `energy`, `+∞`) output
//!   but never hangs or panics.
//!
//! - Precision at small strain: F = I + G rounds G to an absolute ε, so a stress computed
//!   from F − I carries an absolute error ≈ ε·k whatever the strain, and at strains below
//!   ~10⁻⁸ the force residual of a solve cannot get under a relative tolerance. The `*_g`
//!   methods take the displacement gradient G = Σₐ uₐ gₐᵀ itself (which the FEM computes
//!   from displacements, accurate to relative ε at any scale) and every law here evaluates Ψ
//!   and P from G without forming I + G − I: linear exactly, StVK through
//!   E = ½(G + Gᵀ + GᵀG), Neo-Hookean through log J = log1p(tr G + i₂(G) + det G) and
//!   F − F⁻ᵀ = G + F⁻ᵀGᵀ, co-rotational through the symmetric polar decomposition
//!   S − I = √(I + A) − I, A = G + Gᵀ + GᵀG (see each module). The tangent keeps the F path:
//!   it is O(k) at every strain, so I + G costs it nothing in relative terms.
//!
//! One file per law (`linear`, `corotational`, `stvk`, `neo_hookean`); the rotation-variant
//! SVD / polar decomposition in [`svd`]; [`project_psd`] for Newton robustness.

mod corotational;
mod linear;
mod neo_hookean;
mod psd;
mod stvk;
pub mod svd;

pub use corotational::{Corotational, MIN_TWIST_DENOMINATOR};
pub use linear::Linear;
pub use neo_hookean::{MIN_STRETCH, NeoHookean};
pub use psd::project_psd;
pub use stvk::Stvk;
pub use svd::RotSvd;

use nalgebra::{Matrix3, SMatrix};
use std::fmt;
use std::str::FromStr;

/// 9×9 ∂vec(P)/∂vec(F), column-major vec.
pub type Tangent = SMatrix<f64, 9, 9>;

/// A hyperelastic constitutive law evaluated at a deformation gradient F.
pub trait Material: Send + Sync + fmt::Debug {
    /// Strain energy density Ψ(F) per unit rest volume; `+∞` where undefined.
    fn energy(&self, f: &Matrix3<f64>) -> f64;
    /// First Piola–Kirchhoff stress P = ∂Ψ/∂F.
    fn pk1(&self, f: &Matrix3<f64>) -> Matrix3<f64>;
    /// ∂vec(P)/∂vec(F).
    fn dpdf(&self, f: &Matrix3<f64>) -> Tangent;
    /// `(pk1(f), dpdf(f))` together; laws that need an SVD override it to decompose once.
    fn pk1_dpdf(&self, f: &Matrix3<f64>) -> (Matrix3<f64>, Tangent) {
        (self.pk1(f), self.dpdf(f))
    }
    /// Ψ at F = I + G from the displacement gradient G. The default forms I + G; laws that
    /// can be written without that subtraction override it (see the module doc).
    fn energy_g(&self, g: &Matrix3<f64>) -> f64 {
        self.energy(&(Matrix3::identity() + g))
    }
    /// P at F = I + G from the displacement gradient G (default: `pk1(I + G)`).
    fn pk1_g(&self, g: &Matrix3<f64>) -> Matrix3<f64> {
        self.pk1(&(Matrix3::identity() + g))
    }
    /// ∂P/∂F at F = I + G (default: `dpdf(I + G)`). The tangent is O(k) at every strain, so
    /// forming I + G costs it nothing relative; it exists for symmetry and overriding.
    fn dpdf_g(&self, g: &Matrix3<f64>) -> Tangent {
        self.dpdf(&(Matrix3::identity() + g))
    }
    /// `(pk1_g(g), dpdf_g(g))` together.
    fn pk1_dpdf_g(&self, g: &Matrix3<f64>) -> (Matrix3<f64>, Tangent) {
        (self.pk1_g(g), self.dpdf_g(g))
    }
    /// Which law this is.
    fn kind(&self) -> MaterialKind;
}

/// The four constitutive laws the paper uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MaterialKind {
    /// Linear elasticity (Cauchy strain), paper eq. 1.
    Linear,
    /// Co-rotational linear elasticity.
    Corotational,
    /// St. Venant–Kirchhoff, paper eq. 3.
    Stvk,
    /// Compressible Neo-Hookean, paper eq. 8.
    NeoHookean,
}

impl MaterialKind {
    /// Every kind, in a fixed order.
    pub const ALL: [MaterialKind; 4] = [
        MaterialKind::Linear,
        MaterialKind::Corotational,
        MaterialKind::Stvk,
        MaterialKind::NeoHookean,
    ];

    /// The CLI name: `linear`, `corotational`, `stvk`, `neo-hookean`.
    pub fn name(self) -> &'static str {
        match self {
            MaterialKind::Linear => "linear",
            MaterialKind::Corotational => "corotational",
            MaterialKind::Stvk => "stvk",
            MaterialKind::NeoHookean => "neo-hookean",
        }
    }
}

impl fmt::Display for MaterialKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for MaterialKind {
    type Err = MaterialError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        MaterialKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| MaterialError::UnknownMaterial(s.to_string()))
    }
}

/// Invalid material parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MaterialError {
    /// Not one of the four laws.
    #[error("unknown material '{0}' (expected linear, corotational, stvk or neo-hookean)")]
    UnknownMaterial(String),
    /// k ≤ 0 or not finite.
    #[error("Young's modulus must be positive and finite, got {0}")]
    Young(f64),
    /// ν ∉ (−1, 0.5).
    #[error("Poisson's ratio must lie in (-1, 0.5), got {0}")]
    Poisson(f64),
}

/// Young's modulus and Poisson's ratio, validated, with the Lamé parameters derived from them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Elastic {
    /// Young's modulus k.
    pub young: f64,
    /// Poisson's ratio ν.
    pub poisson: f64,
    /// Shear modulus μ = k / (2(1+ν)).
    pub mu: f64,
    /// Lamé's first parameter λ = kν / ((1+ν)(1−2ν)).
    pub lambda: f64,
}

impl Elastic {
    /// # Errors
    /// [`MaterialError::Young`] unless 0 < k < ∞; [`MaterialError::Poisson`] unless −1 < ν < ½.
    pub fn new(young: f64, poisson: f64) -> Result<Self, MaterialError> {
        if !(young.is_finite() && young > 0.0) {
            return Err(MaterialError::Young(young));
        }
        if !(poisson > -1.0 && poisson < 0.5) {
            return Err(MaterialError::Poisson(poisson));
        }
        Ok(Self {
            young,
            poisson,
            mu: young / (2.0 * (1.0 + poisson)),
            lambda: young * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson)),
        })
    }
}

/// Build a material of the given kind.
///
/// # Errors
/// As [`Elastic::new`].
pub fn make(
    kind: MaterialKind,
    young: f64,
    poisson: f64,
) -> Result<Box<dyn Material>, MaterialError> {
    let e = Elastic::new(young, poisson)?;
    Ok(match kind {
        MaterialKind::Linear => Box::new(Linear::new(e)),
        MaterialKind::Corotational => Box::new(Corotational::new(e)),
        MaterialKind::Stvk => Box::new(Stvk::new(e)),
        MaterialKind::NeoHookean => Box::new(NeoHookean::new(e)),
    })
}

/// Index of F(i, j) in column-major vec(F).
#[inline]
pub const fn vec_index(i: usize, j: usize) -> usize {
    i + 3 * j
}

/// Seeded random deformation gradients shared by the material tests.
#[cfg(test)]
pub(crate) mod test_util {
    use nalgebra::{Matrix3, UnitQuaternion, Vector3, Vector4};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    pub(crate) fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed)
    }

    /// Entries uniform in [−scale, scale].
    pub(crate) fn random_matrix(r: &mut ChaCha8Rng, scale: f64) -> Matrix3<f64> {
        Matrix3::from_fn(|_, _| r.random_range(-scale..scale))
    }

    /// A uniformly distributed rotation (normalised quaternion drawn in the unit ball).
    pub(crate) fn random_rotation(r: &mut ChaCha8Rng) -> Matrix3<f64> {
        loop {
            let q = Vector4::from_fn(|_, _| r.random_range(-1.0..1.0));
            let n = q.norm();
            if n > 0.1 && n <= 1.0 {
                let q = nalgebra::Quaternion::from_vector(q / n);
                return *UnitQuaternion::new_unchecked(q)
                    .to_rotation_matrix()
                    .matrix();
            }
        }
    }

    /// Q1 diag(σ) Q2 with random rotations and σi uniform in [lo, hi].
    pub(crate) fn with_singular_values(r: &mut ChaCha8Rng, lo: f64, hi: f64) -> Matrix3<f64> {
        let s = Vector3::from_fn(|_, _| r.random_range(lo..hi));
        random_rotation(r) * Matrix3::from_diagonal(&s) * random_rotation(r)
    }
}

/// Checks run on every law through [`make`], so each of the four gets the same battery.
#[cfg(test)]
mod tests {
    use super::test_util::{random_matrix, random_rotation, rng, with_singular_values};
    use super::*;
    use nalgebra::Vector3;
    use rand_chacha::ChaCha8Rng;

    /// Two parameter sets: moderate, and nearly incompressible (λ ≈ 10 μ), where the volume
    /// term dominates and cancellation in the tangent would show.
    const PARAMS: [(f64, f64); 2] = [(1.0e5, 0.3), (2.5e6, 0.45)];

    fn all() -> Vec<Box<dyn Material>> {
        PARAMS
            .iter()
            .flat_map(|&(k, nu)| MaterialKind::ALL.map(|kind| make(kind, k, nu).unwrap()))
            .collect()
    }

    fn nonlinear() -> Vec<Box<dyn Material>> {
        all()
            .into_iter()
            .filter(|m| m.kind() != MaterialKind::Linear)
            .collect()
    }

    /// The sample deformation gradients: (category, F). All have det F > 0 and singular
    /// values ≥ 0.2, where every law is smooth and exact.
    fn samples() -> Vec<(&'static str, Matrix3<f64>)> {
        let mut r: ChaCha8Rng = rng(7);
        let mut out = Vec::new();
        for _ in 0..25 {
            out.push(("mild", Matrix3::identity() + random_matrix(&mut r, 0.1)));
            out.push(("large", with_singular_values(&mut r, 1.0, 2.0)));
            out.push(("compressed", with_singular_values(&mut r, 0.2, 1.0)));
            let mild = Matrix3::identity() + random_matrix(&mut r, 0.3);
            out.push(("rotated", random_rotation(&mut r) * mild));
        }
        out
    }

    fn basis(a: usize) -> Matrix3<f64> {
        let mut e = Matrix3::zeros();
        e[a] = 1.0;
        e
    }

    /// FD step ≈ 1e-6 relative to the size of F: central differences then have truncation
    /// error O(h²) ≈ 1e-12 and rounding error O(ε/h) ≈ 1e-10, both well under 1e-6.
    fn step(f: &Matrix3<f64>) -> f64 {
        1e-6 * f.amax().max(1.0)
    }

    /// ‖P_fd − P‖_F / ‖P‖_F, P_fd by central differences of Ψ.
    fn pk1_fd_error(m: &dyn Material, f: &Matrix3<f64>) -> f64 {
        let h = step(f);
        let fd = Matrix3::from_fn(|i, j| {
            let e = basis(vec_index(i, j)) * h;
            (m.energy(&(f + e)) - m.energy(&(f - e))) / (2.0 * h)
        });
        let p = m.pk1(f);
        assert!(p.norm() > 0.0);
        (fd - p).norm() / p.norm()
    }

    /// ‖T_fd − T‖_F / ‖T‖_F over the whole 9×9, column a of T_fd by central differences of P.
    fn dpdf_fd_error(m: &dyn Material, f: &Matrix3<f64>) -> f64 {
        let h = step(f);
        let mut fd = Tangent::zeros();
        for a in 0..9 {
            let e = basis(a) * h;
            let col = (m.pk1(&(f + e)) - m.pk1(&(f - e))) / (2.0 * h);
            fd.set_column(
                a,
                &nalgebra::SVector::<f64, 9>::from_column_slice(col.as_slice()),
            );
        }
        let t = m.dpdf(f);
        (fd - t).norm() / t.norm()
    }

    /// (a) and (b): stress against FD of energy, tangent against FD of stress, per law and
    /// sample category; prints the maxima (run with `--nocapture` to see them).
    #[test]
    fn stress_and_tangent_match_finite_differences() {
        let samples = samples();
        for m in all() {
            let mut worst_p = 0.0f64;
            let mut worst_t = 0.0f64;
            let mut by_category = std::collections::BTreeMap::<&str, (f64, f64)>::new();
            for (cat, f) in &samples {
                let ep = pk1_fd_error(m.as_ref(), f);
                let et = dpdf_fd_error(m.as_ref(), f);
                let entry = by_category.entry(cat).or_default();
                entry.0 = entry.0.max(ep);
                entry.1 = entry.1.max(et);
                worst_p = worst_p.max(ep);
                worst_t = worst_t.max(et);
            }
            println!("{m:?}: max FD error P {worst_p:.2e}, dP/dF {worst_t:.2e}; {by_category:?}");
            assert!(worst_p <= 1e-6, "{m:?}: P vs FD of Ψ, {worst_p:e}");
            assert!(worst_t <= 1e-6, "{m:?}: dP/dF vs FD of P, {worst_t:e}");
        }
    }

    /// The laws that are defined through inversion (linear, StVK, co-rotational) stay exact
    /// there: FD checks at inverted F away from the planar case σ2 = |σ3|, where the
    /// co-rotational R is not unique.
    #[test]
    fn inverted_smooth_laws_match_finite_differences() {
        use rand::Rng;
        let mut r = rng(12);
        let mut worst = 0.0f64;
        for _ in 0..25 {
            let s = Vector3::new(
                r.random_range(1.0..2.0),
                r.random_range(0.8..1.0),
                r.random_range(-0.5..-0.2),
            );
            let f = random_rotation(&mut r) * Matrix3::from_diagonal(&s) * random_rotation(&mut r);
            for m in all()
                .iter()
                .filter(|m| m.kind() != MaterialKind::NeoHookean)
            {
                let (ep, et) = (pk1_fd_error(m.as_ref(), &f), dpdf_fd_error(m.as_ref(), &f));
                assert!(ep <= 1e-6 && et <= 1e-6, "{m:?} at {f}: {ep:e}, {et:e}");
                worst = worst.max(ep).max(et);
            }
        }
        println!("inverted F, linear/StVK/co-rotational: max FD error {worst:.2e}");
    }

    /// (c) Rest state: Ψ = 0 and P = 0 at F = I for all four, and at every pure rotation for
    /// the three rotation-invariant laws.
    #[test]
    fn rest_and_rotations_are_stress_free() {
        let mut r = rng(8);
        for m in all() {
            let f = Matrix3::identity();
            assert!(m.energy(&f).abs() < 1e-12 * m.dpdf(&f).norm(), "{m:?}");
            assert!(m.pk1(&f).norm() < 1e-12 * m.dpdf(&f).norm(), "{m:?}");
        }
        for m in nonlinear() {
            let scale = m.dpdf(&Matrix3::identity()).norm();
            for _ in 0..20 {
                let q = random_rotation(&mut r);
                assert!(
                    m.energy(&q).abs() < 1e-12 * scale,
                    "{m:?}: Ψ(Q) = {}",
                    m.energy(&q)
                );
                assert!(
                    m.pk1(&q).norm() < 1e-11 * scale,
                    "{m:?}: P(Q) = {}",
                    m.pk1(&q)
                );
            }
        }
    }

    /// (d) Frame indifference: Ψ(QF) = Ψ(F) and P(QF) = Q P(F) for the nonlinear laws; the
    /// linear law is *not* invariant (which is why the paper needs the nonlinear ones).
    #[test]
    fn rotation_invariance() {
        let samples = samples();
        let mut r = rng(9);
        for m in nonlinear() {
            for (_, f) in &samples {
                let q = random_rotation(&mut r);
                let (e, eq) = (m.energy(f), m.energy(&(q * f)));
                assert!((e - eq).abs() <= 1e-11 * e.abs(), "{m:?}: {e} vs {eq}");
                let (p, pq) = (m.pk1(f), m.pk1(&(q * f)));
                assert!((q * p - pq).norm() <= 1e-11 * p.norm(), "{m:?}");
            }
        }
        for (k, nu) in PARAMS {
            let lin = make(MaterialKind::Linear, k, nu).unwrap();
            let mu = Elastic::new(k, nu).unwrap().mu;
            for _ in 0..20 {
                let q = random_rotation(&mut r);
                let angle = ((q.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
                if angle < 0.2 {
                    continue;
                }
                // ε = sym(Q − I) ≠ 0 for any rotation but the identity: Ψ_lin(Q) > Ψ_lin(I) = 0.
                assert!(
                    lin.energy(&q) > 1e-3 * mu,
                    "linear Ψ(Q) = {}",
                    lin.energy(&q)
                );
                assert!(lin.pk1(&q).norm() > 1e-2 * mu);
            }
        }
    }

    /// (e) Small strain: at F = I + εH, ε = 1e-6, every law's P agrees with linear
    /// elasticity to relative 1e-5 (the difference is O(ε²) against an O(ε) stress), and
    /// at F = I the tangents coincide.
    #[test]
    fn small_strains_agree_with_linear() {
        let mut r = rng(10);
        for (k, nu) in PARAMS {
            let lin = make(MaterialKind::Linear, k, nu).unwrap();
            let c_lin = lin.dpdf(&Matrix3::identity());
            for kind in MaterialKind::ALL {
                let m = make(kind, k, nu).unwrap();
                let c = m.dpdf(&Matrix3::identity());
                assert!(
                    (c - c_lin).norm() <= 1e-12 * c_lin.norm(),
                    "{kind}: dP/dF(I)"
                );
                for _ in 0..20 {
                    let f = Matrix3::identity() + random_matrix(&mut r, 1.0) * 1e-6;
                    let (p, pl) = (m.pk1(&f), lin.pk1(&f));
                    let rel = (p - pl).norm() / pl.norm();
                    assert!(rel <= 1e-5, "{kind}: {rel:e}");
                    if kind != MaterialKind::Linear {
                        // Not trivially equal: the nonlinear part is visible at ε.
                        assert!(rel > 0.0, "{kind}");
                    }
                }
            }
        }
    }

    /// (f) ∂P/∂F is a Hessian of Ψ, hence symmetric.
    #[test]
    fn tangent_is_symmetric() {
        for m in all() {
            for (_, f) in samples() {
                let t = m.dpdf(&f);
                assert!(
                    (t - t.transpose()).norm() <= 1e-13 * t.norm(),
                    "{m:?} at {f}"
                );
            }
        }
    }

    /// (g) Inverted (det F < 0), singular, collapsed and planar-inverted F: pk1 and dpdf are
    /// finite for every law, energy is finite except Neo-Hookean's, which is +∞.
    #[test]
    fn inverted_and_singular_are_finite() {
        let mut r = rng(11);
        let reflect = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        let diag = |a: f64, b: f64, c: f64| Matrix3::from_diagonal(&Vector3::new(a, b, c));
        let mut cases = vec![
            Matrix3::zeros(),
            -Matrix3::identity(),
            reflect,
            diag(1.0, 1.0, 0.0),
            diag(2.0, 0.0, 0.0),
            diag(1.0, 0.5, -1e-12),
            diag(1.0, 0.7, -0.7),
            diag(1e-200, 1e-200, 1e-200),
        ];
        for _ in 0..50 {
            let q = random_rotation(&mut r);
            let p = random_rotation(&mut r);
            cases.push(q * with_singular_values(&mut r, 0.2, 2.0) * reflect);
            cases.push(q * diag(r_unit(&mut r), r_unit(&mut r), 0.0) * p);
            cases.push(q * diag(1.5, 0.8, -0.8) * p);
            cases.push(random_matrix(&mut r, 3.0));
        }
        for m in all() {
            for f in &cases {
                let (p, t) = (m.pk1(f), m.dpdf(f));
                assert!(p.iter().all(|x| x.is_finite()), "{m:?}: P({f}) = {p}");
                assert!(t.iter().all(|x| x.is_finite()), "{m:?}: dP/dF({f})");
                let (p2, t2) = m.pk1_dpdf(f);
                assert_eq!((p, t), (p2, t2), "{m:?}: pk1_dpdf differs");
                let e = m.energy(f);
                assert!(!e.is_nan(), "{m:?}");
                if m.kind() == MaterialKind::NeoHookean && f.determinant() <= 0.0 {
                    assert_eq!(e, f64::INFINITY, "{m:?} at {f}");
                } else if m.kind() != MaterialKind::NeoHookean {
                    assert!(e.is_finite() && e >= 0.0, "{m:?}: Ψ = {e}");
                }
            }
        }
    }

    fn r_unit(r: &mut ChaCha8Rng) -> f64 {
        use rand::Rng;
        r.random_range(0.1..2.0)
    }

    /// The `*_g` methods agree with the F methods wherever F − I loses nothing: at every
    /// sample (mild to large, compressed, rotated) and at the inverted and singular cases,
    /// where the laws fall back to the F path.
    #[test]
    fn g_methods_agree_with_f_methods() {
        let mut r = rng(13);
        let reflect = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        let mut fs: Vec<Matrix3<f64>> = samples().into_iter().map(|(_, f)| f).collect();
        for _ in 0..20 {
            fs.push(with_singular_values(&mut r, 0.2, 2.0) * reflect);
            fs.push(with_singular_values(&mut r, 0.01, 0.09));
        }
        for m in all() {
            let scale = m.dpdf(&Matrix3::identity()).norm();
            for f in &fs {
                let g = f - Matrix3::identity();
                let (p, pg) = (m.pk1(f), m.pk1_g(&g));
                assert!(
                    (p - pg).norm() <= 1e-12 * scale * (1.0 + f.norm_squared()),
                    "{m:?} at {f}: {p} vs {pg}"
                );
                let (e, eg) = (m.energy(f), m.energy_g(&g));
                if e.is_finite() {
                    assert!(
                        (e - eg).abs() <= 1e-12 * scale * (1.0 + f.norm_squared()).powi(2),
                        "{m:?}: {e} vs {eg}"
                    );
                } else {
                    assert_eq!(eg, e, "{m:?} at {f}");
                }
                // (I + (F − I) need not be F bit for bit.)
                let (t, tg) = (m.dpdf(f), m.dpdf_g(&g));
                assert!((t - tg).norm() <= 1e-12 * t.norm(), "{m:?} at {f}");
                assert_eq!(m.pk1_dpdf_g(&g), (pg, tg), "{m:?}");
            }
        }
    }

    /// The point of the `*_g` methods: at G = 10⁻¹² H every law's stress is the linear one
    /// (the nonlinear terms are 10⁻¹² relative) to 10⁻⁶, and so is its energy, while the F
    /// path, which sees G only through I + G, is off by ≈ ε/10⁻¹² ≈ 10⁻⁴.
    #[test]
    fn g_methods_are_accurate_at_tiny_strain() {
        let mut r = rng(14);
        for (k, nu) in PARAMS {
            let e = Elastic::new(k, nu).unwrap();
            let exact_p = |g: &Matrix3<f64>| {
                (g + g.transpose()) * e.mu + Matrix3::identity() * (e.lambda * g.trace())
            };
            let exact_e = |g: &Matrix3<f64>| {
                let eps = (g + g.transpose()) * 0.5;
                e.mu * eps.norm_squared() + 0.5 * e.lambda * eps.trace().powi(2)
            };
            for kind in MaterialKind::ALL {
                let m = make(kind, k, nu).unwrap();
                let mut worst_f_path = 0.0f64;
                for _ in 0..20 {
                    let g = random_matrix(&mut r, 1.0) * 1e-12;
                    let want = exact_p(&g);
                    let err_g = (m.pk1_g(&g) - want).norm() / want.norm();
                    assert!(err_g <= 1e-6, "{kind}: pk1_g off by {err_g:e}");
                    let err_e = (m.energy_g(&g) - exact_e(&g)).abs() / exact_e(&g);
                    assert!(err_e <= 1e-6, "{kind}: energy_g off by {err_e:e}");
                    let err_f = (m.pk1(&(Matrix3::identity() + g)) - want).norm() / want.norm();
                    worst_f_path = worst_f_path.max(err_f);
                }
                assert!(
                    worst_f_path > 1e-6,
                    "{kind}: the F path should lose digits here ({worst_f_path:e})"
                );
            }
        }
    }

    /// pk1_g is the G-gradient of energy_g at tiny strain too (central differences in G
    /// with a step 10⁻⁶ of G's size: both are accurate there, so this only passes if the
    /// energy's O(‖G‖) terms are cancelled analytically, not numerically).
    #[test]
    fn g_stress_matches_fd_of_g_energy_at_tiny_strain() {
        let mut r = rng(15);
        for m in all() {
            for scale in [1e-12, 1e-7, 1e-3] {
                let g = random_matrix(&mut r, scale);
                let h = 1e-6 * g.amax();
                let fd = Matrix3::from_fn(|i, j| {
                    let e = basis(vec_index(i, j)) * h;
                    (m.energy_g(&(g + e)) - m.energy_g(&(g - e))) / (2.0 * h)
                });
                let p = m.pk1_g(&g);
                let err = (fd - p).norm() / p.norm();
                assert!(err <= 1e-6, "{m:?} at scale {scale:e}: {err:e}");
            }
        }
    }

    #[test]
    fn make_builds_every_kind_and_validates() {
        for kind in MaterialKind::ALL {
            let m = make(kind, 1.0e4, 0.3).unwrap();
            assert_eq!(m.kind(), kind);
            assert_eq!(kind.name().parse::<MaterialKind>().unwrap(), kind);
            assert_eq!(
                make(kind, -1.0, 0.3).unwrap_err(),
                MaterialError::Young(-1.0)
            );
            assert_eq!(
                make(kind, 1.0, 0.5).unwrap_err(),
                MaterialError::Poisson(0.5)
            );
        }
        assert!(matches!(
            "neohookean".parse::<MaterialKind>(),
            Err(MaterialError::UnknownMaterial(_))
        ));
    }
}
