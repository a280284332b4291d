//! The stiffness the truth and stiffness warping have about their static equilibria along a
//! mode, what sets the period of a swing about a loaded pose:
//!
//! ```text
//! t_truth  = vᵀMφ / vᵀMv                 (K_T v = λ M φ)
//! t_warped = Σ m_i (R_i v_i)·φ_i / vᵀMv   (K v − ∂(Rᵀ f)/∂ũ v = Rᵀ λ M φ)
//! ```
//!
//! the Rayleigh quotients along v over λ, with v = du/ds the equilibrium's motion under the
//! modal load s λ M φ and R_i warping's per-node rotations (paper §6, K ũ = Rᵀ(ũ) f);
//! ω_warped / ω_truth = √(t_warped / t_truth) (`docs/dynamics.md`, "the warped system's
//! stiffness about its equilibrium"). The period correction is fitted to their ratio.

use super::measure::{AMPLITUDES, central_difference, peak, truth_response, two_mode_load};
use deepwarp_fem::fem::Model;
use deepwarp_fem::fem::SparseCholesky;
use deepwarp_learn::features::StaticNodeData;
use deepwarp_learn::warping::{linear_response, relax};
use nalgebra::Vector3;

/// The stiffness along mode φ (eigenvalue λ, M-normalised) of the truth and of stiffness
/// warping about their static equilibria under the modal load s λ M φ, per unit mass and
/// over λ, at each amplitude of [`AMPLITUDES`] (ρ = 1 puts the linear answer's largest nodal
/// displacement at `range`): `(ρ, t_truth, t_warped)`.
///
/// As the load grows each equilibrium moves by v = du/ds (central differences of two static
/// solves). The truth's tangent K_T gives K_T v = λ M φ, so its Rayleigh quotient along v is
/// λ vᵀMφ / vᵀMv. Warping's equilibrium K ũ = Rᵀ(ũ) f gives K v − ∂(Rᵀ f)/∂ũ v = Rᵀ λ M φ,
/// so its tangent — the linear stiffness plus the load's turning with the body — has the
/// quotient λ Σ m_i (R_i v_i)·φ_i / vᵀMv. Both are 1 for a linear body at small amplitude;
/// their ratio estimates how much faster warping swings about its equilibrium than the truth
/// (ω_warped / ω_truth = √(t_warped / t_truth)). Stops at the first amplitude where a solve
/// does not converge.
pub fn tangent_stiffness(
    truth: &Model,
    lin: &Model,
    data: &StaticNodeData,
    phi: &[f64],
    lambda: f64,
    range: f64,
) -> Vec<(f64, f64, f64)> {
    cross_stiffness(truth, lin, data, (phi, lambda), (phi, lambda), range)
}

/// As [`tangent_stiffness`], but about the equilibria under mode `load`'s modal load
/// s λ_j M φ_j (ρ from φ_j's peak) and along another mode `probe` = (φ_k, λ_k): v is the
/// equilibrium's change under an added ε λ_k M φ_k (ε = s / 100, central differences), and
/// the quotients are taken with φ_k over λ_k. With k = j it is [`tangent_stiffness`]. A whirl
/// (a load turning about the axis of a bent body) moves the body across its deflection:
/// k ≠ j is the stiffness that sets its speed.
pub fn cross_stiffness(
    truth: &Model,
    lin: &Model,
    data: &StaticNodeData,
    load: (&[f64], f64),
    probe: (&[f64], f64),
    range: f64,
) -> Vec<(f64, f64, f64)> {
    let ((phi_j, lambda_j), (phi, lambda)) = (load, probe);
    let peak = peak(phi_j);
    let masses = lin.lumped_mass();
    let mut out = Vec::new();
    if peak <= 0.0 || lambda_j <= 0.0 || lambda <= 0.0 {
        return out;
    }
    let Some(mut chol) = SparseCholesky::new(lin) else {
        return out;
    };
    if chol.factorize(lin, lin.rest_stiffness().val()).is_err() {
        return out;
    }
    let mut solve = |b: &[f64]| linear_response(lin, &mut chol, b);
    let quotient = |v: &[f64], rotated: Option<&[f64]>| {
        let (mut num, mut den) = (0.0, 0.0);
        let rotations = rotated.map(|u| data.rotations(u));
        for (i, m) in masses.iter().enumerate() {
            let vi = Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
            let vi = rotations.as_ref().map_or(vi, |r| r[i] * vi);
            num += m * vi.dot(&Vector3::new(phi[3 * i], phi[3 * i + 1], phi[3 * i + 2]));
            den += m * vi.norm_squared();
        }
        if den > 0.0 { num / den } else { f64::NAN }
    };
    let load_at = |s: f64, e: f64| two_mode_load(masses, (phi_j, lambda_j, s), (phi, lambda, e));
    let (mut last_truth, mut last_warped): (Option<Vec<f64>>, Option<Vec<f64>>) = (None, None);
    for &rho in &AMPLITUDES {
        let s = rho * range / peak;
        let h = 1e-2 * s;
        let load = |e: f64| load_at(s, e);
        let Some((plus, vt)) = truth_response(truth, &load, h, last_truth.as_ref()) else {
            break;
        };
        let fp = load_at(s, h);
        let start = last_warped.take().unwrap_or_else(|| solve(&fp));
        let wp = relax(data, &mut solve, &fp, start, true);
        let wm = relax(data, &mut solve, &load_at(s, -h), wp.u.clone(), true);
        if !(wp.converged && wm.converged) {
            break;
        }
        let vw = central_difference(&wp.u, &wm.u, h);
        out.push((rho, quotient(&vt, None), quotient(&vw, Some(&wp.u))));
        last_truth = Some(plus);
        last_warped = Some(wp.u);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::damping::measure::fixtures::{first_mode, lowest_modes};

    /// A linear body's equilibrium moves along φ itself: its stiffness along the mode is λ at
    /// every amplitude. Stiffness warping's starts there and grows as the body turns (its
    /// load turns back with it); the Neo-Hookean truth's grows less.
    #[test]
    fn warping_stiffens_a_bending_cantilever_about_its_equilibrium() {
        let (lin, nh, all, data, range) = first_mode();
        let (phi, lambda) = (&all.rows, all.eigenvalues[0]);
        let linear = tangent_stiffness(&lin, &lin, &data, phi, lambda, range);
        assert_eq!(linear.len(), AMPLITUDES.len());
        for &(rho, t, _) in &linear {
            assert!((t - 1.0).abs() < 1e-6, "ρ = {rho}: {t}");
        }
        let m = tangent_stiffness(&nh, &lin, &data, phi, lambda, range);
        assert!(m.len() >= 4, "{m:?}");
        let (_, t0, w0) = m[0];
        assert!((t0 - 1.0).abs() < 0.02 && (w0 - 1.0).abs() < 0.02, "{m:?}");
        let (_, t, w) = m[m.len() - 1];
        assert!(w > t && w > 1.05, "{m:?}");
    }

    /// Across the deflection: a linear body's stiffness along mode 2 about mode 1's
    /// equilibria is λ_2 at every amplitude; the Neo-Hookean truth's and warping's both grow.
    #[test]
    fn the_stiffness_across_a_bent_cantilever() {
        let (lin, nh, all, data, range) = lowest_modes(2);
        let (p1, p2) = (all.mode(0), all.mode(1));
        let (l1, l2) = (all.eigenvalues[0], all.eigenvalues[1]);
        let linear = cross_stiffness(&lin, &lin, &data, (&p1, l1), (&p2, l2), range);
        assert_eq!(linear.len(), AMPLITUDES.len());
        for &(rho, t, _) in &linear {
            assert!((t - 1.0).abs() < 1e-6, "ρ = {rho}: {t}");
        }
        let m = cross_stiffness(&nh, &lin, &data, (&p1, l1), (&p2, l2), range);
        assert!(m.len() >= 4, "{m:?}");
        let (_, t, w) = m[m.len() - 1];
        assert!(t > 1.02 && w > 1.02, "{m:?}");
    }
}
