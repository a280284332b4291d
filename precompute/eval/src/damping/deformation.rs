//! The damping a deformed pose sees: how much more the nonlinear reference dissipates than
//! the linear modes do, measured on the reference's own static equilibria.
//!
//! The reference damps the motion it makes, C u̇ with C = αM + βK0 (K0 at rest), while the
//! modal methods damp the modal velocity, (α + βλ_j) q̇_j. Moving along mode j, the nonlinear
//! body's velocity is u̇ = J φ_j q̇ with J = ∂u/∂ũ: at rest J = I, but a deformed pose swings
//! its material along arcs whose stretch components K0 counts as strain (a cantilever's tip
//! moves back along its axis as it bends, and the axial stiffness is far above the bending
//! one). Per unit kinetic energy the reference dissipates α + β λ_eff,j, with
//!
//! ```text
//! λ_eff,j(ρ) = (J φ_j)ᵀ K0 (J φ_j) / ‖J φ_j‖²_M      (= λ_j at ρ = 0)
//! ```
//!
//! measured here at the static equilibria u(s) under the loads f = s λ_j M φ_j whose linear
//! answer is ũ = s φ_j, s = ρ a_j (a_j puts mode j's largest nodal displacement at `range`
//! when ρ = 1), with J φ_j = du/ds by central differences of two Newton solves. [`fit`] turns
//! each mode's ratios into λ_eff,j / λ_j − 1 ≈ κ_j ρ² / (1 + κ_j ρ² / S_j), and
//! [`coefficients`] into the runtime's (ι_j, g_j, s_j) = (1 / a_j², β λ_j κ_j, κ_j / S_j)
//! (`deepwarp_runtime::Model::deformation_damping`), applied in O(r) per step with ρ² =
//! Σ_k q_k² / a_k². A linear material gives λ_eff = λ exactly, so no extra damping.

use super::error::{Correction, CorrectionError};
use super::fit::fit;
use super::measure::{
    AMPLITUDES, mass_norm, modal_load, peak, per_mode, truth_response, two_mode_load,
};
use deepwarp_fem::fem::Model;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::progress::Progress;
use deepwarp_learn::asset::ModelModes;
use deepwarp_learn::features::StaticNodeData;

/// Whether a body can have the deformation damping: a nonlinear `material`, a
/// stiffness-proportional Rayleigh coefficient `beta` > 0 (the part it scales) and at least one
/// mode to measure.
///
/// # Errors
/// [`CorrectionError`] naming what is missing.
pub fn check(material: MaterialKind, beta: f64, measured: usize) -> Result<(), CorrectionError> {
    let c = Correction::DeformationDamping;
    if measured < c.least_modes().0 {
        return Err(CorrectionError::TooFewModes(c));
    }
    if material == MaterialKind::Linear {
        return Err(CorrectionError::LinearMaterial(c));
    }
    if !(beta.is_finite() && beta > 0.0) {
        return Err(CorrectionError::NoStiffnessDamping);
    }
    Ok(())
}

/// One mode's measurement: its amplitude scale a_j and λ_eff,j / λ_j at each converged
/// amplitude of [`AMPLITUDES`].
#[derive(Debug, Clone, PartialEq)]
pub struct ModeRatios {
    /// a_j: the modal coordinate of ρ = 1.
    pub scale: f64,
    /// (ρ, λ_eff / λ_j) for each amplitude whose two solves converged.
    pub ratios: Vec<(f64, f64)>,
}

impl ModeRatios {
    /// The ratios as `[ρ, λ_eff / λ_j]` pairs (the build report's form).
    pub fn pairs(&self) -> Vec<[f64; 2]> {
        self.ratios.iter().map(|&(rho, r)| [rho, r]).collect()
    }
}

/// Mode j's ratios on the nonlinear `truth` model; `lin` is the same body's linear model (its
/// energy is ½ xᵀK0x), `phi` the mode over all 3N DOFs (zero on anchors, mass-orthonormal).
pub fn mode_ratios(truth: &Model, lin: &Model, phi: &[f64], lambda: f64, range: f64) -> ModeRatios {
    let peak = peak(phi);
    let scale = if peak > 0.0 { range / peak } else { 0.0 };
    let masses = lin.lumped_mass();
    if scale <= 0.0 || lambda <= 0.0 {
        return ModeRatios {
            scale,
            ratios: Vec::new(),
        };
    }
    let load = |s: f64, e: f64| modal_load(masses, phi, lambda, s + e);
    ModeRatios {
        scale,
        ratios: energy_ratios(truth, lin, lambda, scale, load),
    }
}

/// λ_eff / `lambda` of du/de at the truth's equilibria under `load(s, 0)`, s = ρ `scale` at
/// each amplitude of [`AMPLITUDES`] (du/de by central differences of `load(s, ±s / 100)`),
/// load-stepped from the last amplitude's equilibrium; stops at the first that does not
/// converge.
fn energy_ratios(
    truth: &Model,
    lin: &Model,
    lambda: f64,
    scale: f64,
    load: impl Fn(f64, f64) -> Vec<f64>,
) -> Vec<(f64, f64)> {
    let masses = lin.lumped_mass();
    let mut ratios = Vec::new();
    let mut last: Option<Vec<f64>> = None;
    for &rho in &AMPLITUDES {
        let s = rho * scale;
        let at = |e: f64| load(s, e);
        let Some((plus, jphi)) = truth_response(truth, &at, 1e-2 * s, last.as_ref()) else {
            break;
        };
        let mass = mass_norm(masses, &jphi);
        if mass > 0.0 {
            ratios.push((rho, 2.0 * lin.energy(&jphi) / mass / lambda));
        }
        last = Some(plus);
    }
    ratios
}

/// As [`mode_ratios`], but about the equilibria under mode `load`'s modal load s λ_j M φ_j
/// (ρ from φ_j's peak) and for motion along another mode `probe` = (φ_k, λ_k): λ_eff / λ_k of
/// J φ_k, the equilibrium's change under an added ε λ_k M φ_k (ε = s / 100, central
/// differences): `(ρ, λ_eff / λ_k)` at each amplitude whose solves converged. A deflection
/// turning about the body's axis (a whirl) moves the body along φ_k while it is deflected
/// along φ_j; its material keeps the deflection's axial shortening, so K0 sees far less arc
/// to count as strain (on the training beam the excess over 1 is 9–12 % of j's own).
pub fn cross_ratios(
    truth: &Model,
    lin: &Model,
    load: (&[f64], f64),
    probe: (&[f64], f64),
    range: f64,
) -> Vec<(f64, f64)> {
    let ((phi_j, lambda_j), (phi, lambda)) = (load, probe);
    let peak = peak(phi_j);
    if peak <= 0.0 || lambda_j <= 0.0 || lambda <= 0.0 {
        return Vec::new();
    }
    let masses = lin.lumped_mass();
    let load = |s: f64, e: f64| two_mode_load(masses, (phi_j, lambda_j, s), (phi, lambda, e));
    energy_ratios(truth, lin, lambda, range / peak, load)
}

/// The runtime's (ι_j, g_j, s_j) for all r of `modes` (on `lin`, the linear model of the body
/// `truth` is the nonlinear one, `data` its static node data, whose sphere radius R sets
/// ρ = 1 at [`super::RANGE_IN_RADII`] R) with stiffness-proportional Rayleigh coefficient
/// `beta`: the first `measured` modes measured by [`mode_ratios`] and fitted, the others
/// contributing to ρ² with no extra damping of their own. Reports one tick per measured mode.
///
/// # Errors
/// [`CorrectionError::InvalidBeta`] for a negative or non-finite `beta`.
pub fn coefficients(
    truth: &Model,
    lin: &Model,
    modes: &ModelModes,
    data: &StaticNodeData,
    beta: f64,
    measured: usize,
    progress: &dyn Progress,
) -> Result<(Vec<[f64; 3]>, Vec<ModeRatios>), CorrectionError> {
    if !(beta.is_finite() && beta >= 0.0) {
        return Err(CorrectionError::InvalidBeta(beta));
    }
    let label = "deformation damping (static solves)";
    Ok(per_mode(
        modes,
        data,
        measured,
        label,
        progress,
        |phi, lambda, range| {
            let m = mode_ratios(truth, lin, phi, lambda, range);
            let (kappa, inv_s) = fit(&m.ratios);
            ([beta * lambda * kappa, kappa * inv_s], m)
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::damping::measure::fixtures::{first_mode, lowest_modes};
    use deepwarp_fem::progress::Silent;

    #[test]
    fn check_names_what_is_missing() {
        assert!(check(MaterialKind::NeoHookean, 1e-3, 6).is_ok());
        for (material, beta, measured, needle) in [
            (MaterialKind::NeoHookean, 1e-3, 0, "at least 1 mode"),
            (MaterialKind::Linear, 1e-3, 6, "nonlinear material"),
            (MaterialKind::Stvk, 0.0, 6, "B > 0"),
            (MaterialKind::Stvk, f64::NAN, 6, "B > 0"),
        ] {
            let e = check(material, beta, measured).unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
        }
    }

    /// A 6 × 1 × 1 cantilever's first bending mode: the linear body sees exactly its own
    /// eigenvalue (J = I), the Neo-Hookean one an effective stiffness that starts at λ and
    /// grows with the amplitude (the tip's axial motion).
    #[test]
    fn a_bending_cantilever_damps_more_as_it_deforms() {
        let (lin, nh, all, data, range) = first_mode();
        let linear = mode_ratios(&lin, &lin, &all.rows, all.eigenvalues[0], range);
        assert_eq!(linear.ratios.len(), AMPLITUDES.len());
        for &(rho, r) in &linear.ratios {
            assert!((r - 1.0).abs() < 1e-6, "ρ = {rho}: {r}");
        }
        let m = mode_ratios(&nh, &lin, &all.rows, all.eigenvalues[0], range);
        assert!(m.ratios.len() >= 4, "{m:?}");
        let first = m.ratios[0].1;
        assert!(first > 1.0 && first < 1.0 + 0.5 * m.ratios[1].1, "{m:?}");
        assert!(m.ratios.windows(2).all(|w| w[1].1 > w[0].1), "{m:?}");
        let (c, _) = coefficients(&nh, &lin, &all, &data, 1e-3, 1, &Silent).unwrap();
        assert!(c[0][0] > 0.0 && c[0][1] > 0.0, "{c:?}");
        let (c, _) = coefficients(&lin, &lin, &all, &data, 1e-3, 1, &Silent).unwrap();
        assert_eq!(c[0][1], 0.0);
    }

    /// The damping across the deflection: a linear body's ratio for motion along mode 2
    /// about mode 1's equilibria is 1 at every amplitude; the Neo-Hookean one's grows, and far
    /// less than along mode 1 itself (the deflection keeps its axial shortening).
    #[test]
    fn a_bent_cantilever_damps_little_across_its_deflection() {
        let (lin, nh, all, _, range) = lowest_modes(2);
        let (p1, p2) = (all.mode(0), all.mode(1));
        let (l1, l2) = (all.eigenvalues[0], all.eigenvalues[1]);
        let linear = cross_ratios(&lin, &lin, (&p1, l1), (&p2, l2), range);
        assert_eq!(linear.len(), AMPLITUDES.len());
        for &(rho, r) in &linear {
            assert!((r - 1.0).abs() < 1e-6, "ρ = {rho}: {r}");
        }
        let across = cross_ratios(&nh, &lin, (&p1, l1), (&p2, l2), range);
        let along = mode_ratios(&nh, &lin, &p1, l1, range).ratios;
        assert!(across.len() >= 4, "{across:?}");
        for (&(rho, a), &(_, b)) in across.iter().zip(&along).skip(1) {
            assert!(
                a > 1.0 && a - 1.0 < 0.3 * (b - 1.0),
                "ρ = {rho}: {a} across, {b} along"
            );
        }
    }
}
