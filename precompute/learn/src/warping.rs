//! Stiffness warping's static equilibrium on the host: ũ = K⁻¹ Rᵀ(ũ) f, R_i = exp([w_i]×)
//! from the eq. 6 stencil (paper §6). The runtime steps this system; `compare` scores the
//! equilibrium it reaches, and `train-data --ramp warped` registers it.

use crate::features::StaticNodeData;
use deepwarp_fem::fem::{Model, SparseCholesky};
use nalgebra::Vector3;

/// Iterations of one relaxed fixed point before it is given up.
pub const WARP_CAP: usize = 200;

/// A warped static equilibrium and how it was reached.
#[derive(Debug, Clone)]
pub struct Warped {
    /// The last iterate (the equilibrium if `converged`), length 3N.
    pub u: Vec<f64>,
    /// Fixed-point iterations run.
    pub iterations: usize,
    /// Whether the change fell to the tolerance within [`WARP_CAP`] iterations.
    pub converged: bool,
}

/// K⁻¹ f with `chol` the factorized rest stiffness of `model`: `f` full length, the answer
/// full length and zero at anchored DOFs (the `solve` [`relax`] takes).
pub fn linear_response(model: &Model, chol: &mut SparseCholesky<'_>, f: &[f64]) -> Vec<f64> {
    let mut x = vec![0.0; model.free_dof_count()];
    model.restrict(f, &mut x);
    chol.solve_in_place(&mut x);
    let mut u = vec![0.0; model.dof_count()];
    model.extend(&x, &mut u);
    u
}

/// Rᵀ(u) f: each node's force turned back by the node's rotation at `u`.
pub fn unrotated(data: &StaticNodeData, f: &[f64], u: &[f64]) -> Vec<f64> {
    let mut fw = vec![0.0; f.len()];
    for (i, r) in data.rotations(u).iter().enumerate() {
        let w = r.transpose() * Vector3::new(f[3 * i], f[3 * i + 1], f[3 * i + 2]);
        fw[3 * i..3 * i + 3].copy_from_slice(w.as_slice());
    }
    fw
}

/// The relaxed fixed point u ← (1 − a) u + a K⁻¹ Rᵀ(u) f from `u`, a = ½; `adaptive` halves
/// a (down to 1/64) each time the change grows. `solve` is K⁻¹ on full-length vectors (zero
/// at anchored DOFs). Converged when the change is at most 1e-9 of ‖K⁻¹ f‖; a non-finite
/// iterate stops it unconverged.
pub fn relax(
    data: &StaticNodeData,
    solve: &mut dyn FnMut(&[f64]) -> Vec<f64>,
    f: &[f64],
    mut u: Vec<f64>,
    adaptive: bool,
) -> Warped {
    let scale = solve(f)
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt()
        .max(f64::MIN_POSITIVE);
    let mut a: f64 = 0.5;
    let mut last = f64::INFINITY;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < WARP_CAP {
        iterations += 1;
        let next = solve(&unrotated(data, f, &u));
        let change = next
            .iter()
            .zip(&u)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        if !change.is_finite() {
            break;
        }
        if adaptive && change > last {
            a = (0.5 * a).max(1.0 / 64.0);
        }
        last = change;
        // Under-relaxed: large rotations make the plain iteration overshoot.
        for (ui, ni) in u.iter_mut().zip(&next) {
            *ui = (1.0 - a) * *ui + a * ni;
        }
        if change <= 1e-9 * scale {
            converged = true;
            break;
        }
    }
    Warped {
        u,
        iterations,
        converged,
    }
}
