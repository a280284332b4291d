//! Projection of a symmetric 9×9 tangent onto the positive semi-definite cone:
//! T = Q diag(λ) Qᵀ ↦ Q diag(max(λ, 0)) Qᵀ, the nearest PSD matrix in the Frobenius norm
//! (Higham, "Computing a nearest symmetric positive semidefinite matrix", 1988).
//!
//! The nonlinear laws' ∂P/∂F is indefinite under strong compression (StVK, Neo-Hookean) or
//! large rotation-coupled stress (co-rotational); a Newton step on an indefinite element
//! stiffness need not descend. Projecting per element keeps the assembled stiffness PSD at
//! the price of Newton's quadratic convergence far from equilibrium.

use super::Tangent;
use nalgebra::SymmetricEigen;

/// The nearest symmetric PSD matrix to `t` (symmetrised first; the input is a Hessian, so
/// that only removes rounding). Non-finite input gives non-finite output.
pub fn project_psd(t: &Tangent) -> Tangent {
    let sym = (t + t.transpose()) * 0.5;
    if sym.iter().any(|x| !x.is_finite()) {
        // SymmetricEigen iterates without bound on NaN: never hand it one.
        return sym;
    }
    let mut eig = SymmetricEigen::new(sym);
    if eig.eigenvalues.iter().all(|&l| l >= 0.0) {
        return sym;
    }
    eig.eigenvalues.apply(|l| *l = l.max(0.0));
    let r = eig.recompose();
    // recompose() is Q Λ Qᵀ evaluated in floating point: re-symmetrise the rounding.
    (r + r.transpose()) * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::test_util::rng;
    use rand::Rng;

    fn min_eigenvalue(t: &Tangent) -> f64 {
        SymmetricEigen::new(*t).eigenvalues.min()
    }

    #[test]
    fn clamps_negative_eigenvalues_only() {
        let mut r = rng(21);
        for _ in 0..20 {
            let a = Tangent::from_fn(|_, _| r.random_range(-1.0..1.0));
            let t = a + a.transpose();
            assert!(min_eigenvalue(&t) < 0.0, "test matrix should be indefinite");
            let p = project_psd(&t);
            assert!((p - p.transpose()).norm() == 0.0);
            assert!(min_eigenvalue(&p) > -1e-12 * t.norm());
            // The kept part: P − T is PSD too (only negative eigenvalues were raised) and
            // the positive eigenvalues are unchanged.
            assert!(min_eigenvalue(&(p - t)) > -1e-12 * t.norm());
            let mut before: Vec<f64> = SymmetricEigen::new(t)
                .eigenvalues
                .iter()
                .copied()
                .filter(|&l| l > 1e-9)
                .collect();
            let mut after: Vec<f64> = SymmetricEigen::new(p)
                .eigenvalues
                .iter()
                .copied()
                .filter(|&l| l > 1e-9)
                .collect();
            before.sort_by(f64::total_cmp);
            after.sort_by(f64::total_cmp);
            assert_eq!(before.len(), after.len());
            for (x, y) in before.iter().zip(&after) {
                assert!((x - y).abs() < 1e-12 * t.norm());
            }
        }
    }

    #[test]
    fn known_diagonal_and_psd_input_unchanged() {
        let d = Tangent::from_diagonal(&nalgebra::SVector::<f64, 9>::from_column_slice(&[
            1.0, -2.0, 3.0, 0.0, -1e-3, 5.0, 6.0, 7.0, 8.0,
        ]));
        let want = Tangent::from_diagonal(&nalgebra::SVector::<f64, 9>::from_column_slice(&[
            1.0, 0.0, 3.0, 0.0, 0.0, 5.0, 6.0, 7.0, 8.0,
        ]));
        assert!((project_psd(&d) - want).norm() < 1e-14);
        let mut r = rng(22);
        let a = Tangent::from_fn(|_, _| r.random_range(-1.0..1.0));
        let spd = a * a.transpose() + Tangent::identity();
        assert_eq!(project_psd(&spd), (spd + spd.transpose()) * 0.5);
    }

    #[test]
    fn nan_input_does_not_hang() {
        let mut t = Tangent::identity();
        t[(3, 4)] = f64::NAN;
        assert!(project_psd(&t)[(3, 4)].is_nan());
    }
}
