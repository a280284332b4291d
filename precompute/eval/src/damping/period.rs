//! The period correction: a per-mode modal mass that gives stiffness warping the period the
//! nonlinear body has about a loaded equilibrium,
//!
//! ```text
//! μ_j q̈_j + c_j q̇_j + λ_j q_j = f_j,   μ_j = 1 + h_j ρ_f² / (1 + s_j ρ_f²),
//! ρ_f² = Σ_k ι_k (f_k / λ_k)²
//! ```
//!
//! driven by the load's linear answer, so a load held on keeps μ constant
//! (`deepwarp_runtime::Model::period_correction`; `docs/dynamics.md`, "the runtime's period
//! correction"). Warping's load turns back with the body and stiffens it more than the truth
//! stiffens, so μ_j − 1 is fitted to t_warped / t_truth − 1 of [`tangent_stiffness`].

use super::error::{Correction, CorrectionError};
use super::fit::fit;
use super::measure::per_mode;
use super::stiffness::tangent_stiffness;
use deepwarp_fem::fem::Model;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::progress::Progress;
use deepwarp_learn::asset::ModelModes;
use deepwarp_learn::features::StaticNodeData;

/// Whether a body can have the period correction: a nonlinear `material`, stiffness
/// `warping` (whose stiffening it corrects) and at least one mode to measure.
///
/// # Errors
/// [`CorrectionError`] naming what is missing.
pub fn check_period(
    material: MaterialKind,
    warping: bool,
    measured: usize,
) -> Result<(), CorrectionError> {
    let c = Correction::PeriodCorrection;
    if measured < c.least_modes().0 {
        return Err(CorrectionError::TooFewModes(c));
    }
    if material == MaterialKind::Linear {
        return Err(CorrectionError::LinearMaterial(c));
    }
    if !warping {
        return Err(CorrectionError::NoWarping(c));
    }
    Ok(())
}

/// One mode's `(ρ, t_truth, t_warped)` at each amplitude measured ([`tangent_stiffness`]).
pub type Stiffnesses = Vec<(f64, f64, f64)>;

/// What μ_j − 1 is fitted to: `(ρ, t_warped / t_truth)` at each amplitude of `t` whose
/// truth stiffness is positive.
pub fn period_ratios(t: &Stiffnesses) -> Vec<(f64, f64)> {
    t.iter()
        .filter(|&&(_, truth, _)| truth > 0.0)
        .map(|&(rho, truth, warped)| (rho, warped / truth))
        .collect()
}

/// The runtime's period correction (ι_j, h_j, s_j) for all r of `modes`
/// (`deepwarp_runtime::Model::period_correction`): the first `measured` modes measured by
/// [`tangent_stiffness`] on `truth` (the nonlinear body; `lin` its linear model, `data` its
/// static node data) and μ_j − 1 ≈ t_warped / t_truth − 1 fitted by [`fit`] as
/// κ ρ² / (1 + κ ρ² / S), giving h_j = κ and s_j = κ / S; the others contribute to ρ_f² with
/// μ_j = 1. ι_j = 1 / a_j² as in [`super::coefficients`], so that the runtime's ρ_f² of the modal
/// load s λ_j M φ_j is the ρ the stiffnesses were measured at. Also returns, per measured
/// mode, the `(ρ, t_truth, t_warped)` measured. Reports one tick per measured mode.
pub fn period_coefficients(
    truth: &Model,
    lin: &Model,
    modes: &ModelModes,
    data: &StaticNodeData,
    measured: usize,
    progress: &dyn Progress,
) -> (Vec<[f64; 3]>, Vec<Stiffnesses>) {
    let label = "period correction (static solves)";
    per_mode(
        modes,
        data,
        measured,
        label,
        progress,
        |phi, lambda, range| {
            let t = tangent_stiffness(truth, lin, data, phi, lambda, range);
            let (kappa, inv_s) = fit(&period_ratios(&t));
            ([kappa, kappa * inv_s], t)
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::damping::measure::fixtures::first_mode;
    use deepwarp_fem::progress::Silent;

    #[test]
    fn check_period_names_what_is_missing() {
        assert!(check_period(MaterialKind::Stvk, true, 2).is_ok());
        for (material, warping, measured, needle) in [
            (MaterialKind::NeoHookean, true, 0, "at least 1 mode"),
            (MaterialKind::Linear, true, 2, "nonlinear material"),
            (MaterialKind::Corotational, false, 2, "needs warping"),
        ] {
            let e = check_period(material, warping, measured)
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{e}");
        }
    }

    /// The period correction of that cantilever: the mass factor fitted to t_warped / t_truth
    /// follows the measured ratios; measured on no modes, every μ is 1.
    #[test]
    fn the_period_correction_follows_the_stiffness_ratio() {
        let (lin, nh, all, data, _) = first_mode();
        let (c, measured) = period_coefficients(&nh, &lin, &all, &data, 1, &Silent);
        assert_eq!((c.len(), measured.len()), (1, 1));
        let [iota, h, s] = c[0];
        assert!(iota > 0.0 && h > 0.0 && s >= 0.0, "{c:?}");
        for &(rho, t, w) in &measured[0] {
            let mu = 1.0 + h * rho * rho / (1.0 + s * rho * rho);
            let want = w / t;
            if want - 1.0 > 0.01 {
                assert!(
                    (mu - 1.0) / (want - 1.0) > 0.7 && (mu - 1.0) / (want - 1.0) < 1.3,
                    "ρ = {rho}: μ {mu} vs {want}"
                );
            }
        }
        let (c, measured) = period_coefficients(&nh, &lin, &all, &data, 0, &Silent);
        assert!(
            measured.is_empty() && c[0][1] == 0.0 && c[0][0] == iota,
            "{c:?}"
        );
    }
}
