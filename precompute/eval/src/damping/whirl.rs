//! The whirl correction: the share of a whirl's centrifugal load that rotating it back to the
//! rest frame leaves, as stiffness warping rotates every other load,
//!
//! ```text
//! share = Σ m ũ·Rᵀ P R ũ / Σ m |ũ|²   (P the projection off the whirl's axis)
//! force_j = −(1 − κ_j) ω² q_j,   κ_j = 1 / (1 + h_j ρ² / (1 + s_j ρ²))
//! ```
//!
//! with ω² = (|q|²|q̇|² − (q·q̇)²) / |q|⁴ the turning rate of q in the plane of the measured
//! modes, so a swing in one plane is unchanged and a circular whirl turns with ω² = λ / κ
//! (`deepwarp_runtime::Model::whirl_correction`; `docs/dynamics.md`, "the runtime's whirl
//! correction"). κ is measured at warping's static equilibria ([`whirl`]) about the axis from
//! the anchors to the mass centroid ([`whirl_axis`]), relative to its small-amplitude value.

use super::error::{Correction, CorrectionError};
use super::fit::fit;
use super::measure::{AMPLITUDES, modal_load, peak, per_mode, truth_response};
use deepwarp_fem::fem::Model;
use deepwarp_fem::fem::SparseCholesky;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::progress::Progress;
use deepwarp_learn::asset::ModelModes;
use deepwarp_learn::features::StaticNodeData;
use deepwarp_learn::warping::{linear_response, relax};
use nalgebra::Vector3;

/// Whether a body can have the whirl correction: a nonlinear `material`, stiffness
/// `warping` (whose inertia it corrects) and at least two modes (a plane to turn in).
///
/// # Errors
/// [`CorrectionError`] naming what is missing.
pub fn check_whirl(
    material: MaterialKind,
    warping: bool,
    measured: usize,
) -> Result<(), CorrectionError> {
    let c = Correction::WhirlCorrection;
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

/// What 1/κ − 1 is fitted to: `(ρ, 1 / κ)` at each amplitude of `shares` with a positive
/// relative share κ.
pub fn whirl_ratios(shares: &WhirlShares) -> Vec<(f64, f64)> {
    shares
        .iter()
        .filter(|p| p[1] > 0.0)
        .map(|p| (p[0], 1.0 / p[1]))
        .collect()
}

/// The axis a whirl of `lin`'s body turns about: from its anchors' centroid to its mass
/// centroid (a cantilever's length), or `None` when the two coincide (a body held at its
/// middle, or by both ends) or nothing is anchored.
pub fn whirl_axis(lin: &Model) -> Option<[f64; 3]> {
    let nodes = lin.mesh().nodes();
    let masses = lin.lumped_mass();
    let fixed = lin.fixed_dofs();
    let (mut body, mut mass) = (Vector3::zeros(), 0.0);
    let (mut anchor, mut anchors) = (Vector3::zeros(), 0usize);
    for (i, (x, m)) in nodes.iter().zip(masses).enumerate() {
        let x = Vector3::from(*x);
        body += *m * x;
        mass += m;
        if fixed[3 * i..3 * i + 3].iter().all(|&f| f) {
            anchor += x;
            anchors += 1;
        }
    }
    if anchors == 0 || mass <= 0.0 {
        return None;
    }
    let a = body / mass - anchor / anchors as f64;
    let size = nodes
        .iter()
        .map(|x| (Vector3::from(*x) - body / mass).norm())
        .fold(0.0, f64::max);
    (a.norm() > 1e-6 * size).then(|| a.normalize().into())
}

/// One measured mode of the whirl correction: `(ρ, share / share at ρ → 0)` at each
/// amplitude ([`whirl`], the share relative to the mode's part across the axis).
pub type WhirlShares = Vec<[f64; 2]>;

/// What [`whirl_coefficients`] measured and fitted.
#[derive(Debug, Clone, PartialEq)]
pub struct WhirlFit {
    /// Per mode (ι_j, h_j, s_j), as the runtime applies them.
    pub coefficients: Vec<[f64; 3]>,
    /// The axis the whirl turns about ([`whirl_axis`]).
    pub axis: [f64; 3],
    /// Per measured mode, the relative shares fitted.
    pub shares: Vec<WhirlShares>,
}

/// The runtime's whirl correction (ι_j, h_j, s_j) for all r of `modes`
/// (`deepwarp_runtime::Model::whirl_correction`): the first `measured` modes (the whirl plane)
/// measured by [`whirl`] about [`whirl_axis`], the share κ relative to its small-amplitude
/// value (the mode's part across the axis, which the linear modes already have), and
/// 1/κ − 1 fitted by [`fit`] as h ρ² / (1 + s ρ²) (h = κ_fit, s = κ_fit / S); the other modes
/// get (0, 0, 0) and stay out of the plane. ι_j = 1 / a_j² as in [`super::coefficients`]. Also
/// returns the axis and the measured relative shares ([`WhirlFit`]). Reports one tick per
/// measured mode.
///
/// # Errors
/// [`CorrectionError::NoWhirlAxis`] when the body has no whirl axis ([`whirl_axis`]).
pub fn whirl_coefficients(
    truth: &Model,
    lin: &Model,
    modes: &ModelModes,
    data: &StaticNodeData,
    measured: usize,
    progress: &dyn Progress,
) -> Result<WhirlFit, CorrectionError> {
    let Some(axis) = whirl_axis(lin) else {
        return Err(CorrectionError::NoWhirlAxis);
    };
    let a = Vector3::from(axis);
    let masses = lin.lumped_mass();
    let label = "whirl correction (static solves)";
    let (mut c, shares) = per_mode(
        modes,
        data,
        measured,
        label,
        progress,
        |phi, lambda, range| {
            let (mut across, mut whole) = (0.0, 0.0);
            for (i, m) in masses.iter().enumerate() {
                let p = Vector3::new(phi[3 * i], phi[3 * i + 1], phi[3 * i + 2]);
                across += m * a.cross(&p).norm_squared();
                whole += m * p.norm_squared();
            }
            let base = if whole > 0.0 { across / whole } else { 0.0 };
            let rel: WhirlShares = if base > 0.0 {
                whirl(truth, lin, data, phi, lambda, range, axis)
                    .iter()
                    .map(|w| [w.rho, w.share / base])
                    .collect()
            } else {
                Vec::new()
            };
            let (kappa, inv_s) = fit(&whirl_ratios(&rel));
            ([kappa, kappa * inv_s], rel)
        },
    );
    for x in c.iter_mut().skip(measured) {
        x[0] = 0.0;
    }
    Ok(WhirlFit {
        coefficients: c,
        axis,
        shares,
    })
}

/// One amplitude of [`whirl`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Whirl {
    /// The amplitude (fraction of `range`, as in [`super::tangent_stiffness`]).
    pub rho: f64,
    /// Σ m |a × u|² of the truth's equilibrium over the same of warping's ũ: how far off
    /// the modal state's whirl mass is (1: not at all).
    pub lateral_ratio: f64,
    /// Σ m ũ·Rᵀ P R ũ / Σ m |ũ|² at warping's equilibrium ũ (R its rotations, P the projection
    /// off the axis a): the share of the centrifugal load Ω² M P R ũ of a whirl about a that is
    /// left once it is rotated back to the rest frame as warping rotates every load. The
    /// modal state's equation counts all of Ω² ũ; at small amplitude the share is the mode's
    /// part across the axis.
    pub share: f64,
}

/// A whirl about `axis` (a deflection turning about a bent body's axis) at the static
/// equilibria under mode φ's modal load s λ M φ, at each amplitude of [`AMPLITUDES`]: the
/// truth's and warping's whirl masses, and the share of the centrifugal load that warping
/// would keep if it rotated the inertial load back like every other ([`Whirl`]). A free
/// whirl of warping with its inertia rotated back turns with ω² = λ / share. Stops at the
/// first amplitude where a solve does not converge.
pub fn whirl(
    truth: &Model,
    lin: &Model,
    data: &StaticNodeData,
    phi: &[f64],
    lambda: f64,
    range: f64,
    axis: [f64; 3],
) -> Vec<Whirl> {
    let peak = peak(phi);
    let masses = lin.lumped_mass();
    let a = Vector3::from(axis);
    let mut out = Vec::new();
    if peak <= 0.0 || lambda <= 0.0 || a.norm() == 0.0 {
        return out;
    }
    let a = a.normalize();
    let Some(mut chol) = SparseCholesky::new(lin) else {
        return out;
    };
    if chol.factorize(lin, lin.rest_stiffness().val()).is_err() {
        return out;
    }
    let mut solve = |b: &[f64]| linear_response(lin, &mut chol, b);
    let node = |u: &[f64], i: usize| Vector3::new(u[3 * i], u[3 * i + 1], u[3 * i + 2]);
    let lateral = |u: &[f64]| -> f64 {
        let each = masses.iter().enumerate();
        each.map(|(i, m)| m * a.cross(&node(u, i)).norm_squared())
            .sum()
    };
    let mut last: Option<Vec<f64>> = None;
    for &rho in &AMPLITUDES {
        let s = rho * range / peak;
        // truth_response solves at the load's parameter ±h: shifted by h, its u is at s.
        let h = 1e-2 * s;
        let shifted = |e: f64| modal_load(masses, phi, lambda, s + e - h);
        let Some((u, _)) = truth_response(truth, &shifted, h, last.as_ref()) else {
            break;
        };
        let f = modal_load(masses, phi, lambda, s);
        let start = solve(&f);
        let w = relax(data, &mut solve, &f, start, true);
        if !w.converged {
            break;
        }
        let rotations = data.rotations(&w.u);
        let (mut kept, mut all) = (0.0, 0.0);
        for (i, (m, r)) in masses.iter().zip(&rotations).enumerate() {
            let ui = node(&w.u, i);
            let x = r * ui;
            kept += m * ui.dot(&(r.transpose() * (x - a * a.dot(&x))));
            all += m * ui.norm_squared();
        }
        out.push(Whirl {
            rho,
            lateral_ratio: lateral(&u) / lateral(&w.u),
            share: kept / all,
        });
        last = Some(u);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::damping::measure::fixtures::first_mode;
    use crate::test_bodies::cantilever;

    #[test]
    fn check_whirl_names_what_is_missing() {
        assert!(check_whirl(MaterialKind::Stvk, true, 2).is_ok());
        for (material, warping, measured, needle) in [
            (MaterialKind::NeoHookean, true, 1, "at least 2 modes"),
            (MaterialKind::Linear, true, 2, "nonlinear material"),
            (MaterialKind::Corotational, false, 2, "needs warping"),
        ] {
            let e = check_whirl(material, warping, measured)
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{e}");
        }
    }

    /// The whirl axis: a cantilever's length; none for a beam held at both ends (the anchors'
    /// centroid is the mass centroid) or for a body with no fully anchored node.
    #[test]
    fn the_whirl_axis_runs_from_the_anchors_to_the_mass_centroid() {
        let axis = whirl_axis(&cantilever(MaterialKind::Linear)).unwrap();
        assert!((axis[0] - 1.0).abs() < 1e-12 && axis[1].abs() < 1e-12 && axis[2].abs() < 1e-12);
        let mesh = deepwarp_fem::mesh::generate::beam([6.0, 1.0, 1.0], [12, 2, 2]);
        let held = |keep: &dyn Fn(&[f64; 3]) -> [bool; 3]| -> Model {
            let fixed: Vec<bool> = mesh.nodes().iter().flat_map(keep).collect();
            let material = deepwarp_fem::material::make(MaterialKind::Linear, 1e5, 0.3).unwrap();
            Model::new(mesh.clone(), material, 1000.0, fixed).unwrap()
        };
        let ends = held(&|x| [x[0] <= 1e-9 || x[0] >= 6.0 - 1e-9; 3]);
        assert_eq!(whirl_axis(&ends), None);
        // Only y held at x = 0: no node is fully anchored.
        let partial = held(&|x| [false, x[0] <= 1e-9, false]);
        assert_eq!(whirl_axis(&partial), None);
    }

    /// A whirl about the cantilever's axis: the share of the centrifugal load left after
    /// rotating it back starts at the mode's part across the axis and falls as the beam
    /// bends, while the truth's whirl mass stays warping's to a few per cent.
    #[test]
    fn a_whirl_about_a_bent_cantilever() {
        let (lin, nh, all, data, range) = first_mode();
        let phi = all.mode(0);
        let w = whirl(
            &nh,
            &lin,
            &data,
            &phi,
            all.eigenvalues[0],
            range,
            [2.0, 0.0, 0.0],
        );
        assert!(w.len() >= 4, "{w:?}");
        let masses = lin.lumped_mass();
        let (mut across, mut whole) = (0.0, 0.0);
        for (i, m) in masses.iter().enumerate() {
            let p = Vector3::new(phi[3 * i], phi[3 * i + 1], phi[3 * i + 2]);
            across += m * (p.y * p.y + p.z * p.z);
            whole += m * p.norm_squared();
        }
        let fraction = across / whole;
        assert!(
            (w[0].share / fraction - 1.0).abs() < 0.01,
            "{w:?} vs {fraction}"
        );
        for pair in w.windows(2) {
            assert!(pair[1].share < pair[0].share, "{w:?}");
        }
        assert!(w[w.len() - 1].share < 0.9 * fraction, "{w:?}");
        for x in &w {
            assert!((x.lateral_ratio - 1.0).abs() < 0.05, "{w:?}");
        }
        assert!(whirl(&nh, &lin, &data, &phi, all.eigenvalues[0], range, [0.0; 3]).is_empty());
    }
}
