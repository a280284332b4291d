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

use crate::error::{EvalError, invalid};
use deepwarp_fem::fem::Model;
use deepwarp_fem::fem::SparseCholesky;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::progress::Progress;
use deepwarp_fem::solver::{NewtonOptions, solve_static};
use deepwarp_learn::asset::ModelModes;
use deepwarp_learn::features::StaticNodeData;
use deepwarp_learn::warping::{linear_response, relax};
use nalgebra::Vector3;

/// The amplitudes ρ at which each mode's ratio is measured (fractions of `range`).
pub const AMPLITUDES: [f64; 6] = [0.05, 0.1, 0.2, 0.4, 0.7, 1.0];

/// The amplitude of ρ = 1 in units of the unit sphere's radius R: the networks' training
/// ramps end at a linear max |ũ| of 2 R.
pub const RANGE_IN_RADII: f64 = 2.0;

/// Whether a body can have the deformation damping: a nonlinear `material`, a
/// stiffness-proportional Rayleigh coefficient `beta` > 0 (the part it scales) and at least one
/// mode to measure.
///
/// # Errors
/// [`EvalError::Invalid`] naming what is missing.
pub fn check(material: MaterialKind, beta: f64, measured: usize) -> Result<(), EvalError> {
    if measured == 0 {
        invalid!("--deformation-damping must measure at least 1 mode");
    }
    if material == MaterialKind::Linear {
        invalid!("--deformation-damping needs a nonlinear --material (a linear body has none)");
    }
    if !(beta.is_finite() && beta > 0.0) {
        invalid!(
            "--deformation-damping scales the stiffness-proportional damping: give Rayleigh A,B with B > 0"
        );
    }
    Ok(())
}

/// Whether a body can have the period correction: a nonlinear `material`, stiffness
/// `warping` (whose stiffening it corrects) and at least one mode to measure.
///
/// # Errors
/// [`EvalError::Invalid`] naming what is missing.
pub fn check_period(
    material: MaterialKind,
    warping: bool,
    measured: usize,
) -> Result<(), EvalError> {
    if measured == 0 {
        invalid!("--period-correction must measure at least 1 mode");
    }
    if material == MaterialKind::Linear {
        invalid!("--period-correction needs a nonlinear --material (a linear body has none)");
    }
    if !warping {
        invalid!("--period-correction corrects stiffness warping's period: add --warping");
    }
    Ok(())
}

/// Whether a body can have the whirl correction: a nonlinear `material`, stiffness
/// `warping` (whose inertia it corrects) and at least two modes (a plane to turn in).
///
/// # Errors
/// [`EvalError::Invalid`] naming what is missing.
pub fn check_whirl(
    material: MaterialKind,
    warping: bool,
    measured: usize,
) -> Result<(), EvalError> {
    if measured < 2 {
        invalid!("--whirl-correction must measure at least 2 modes (the plane a whirl turns in)");
    }
    if material == MaterialKind::Linear {
        invalid!("--whirl-correction needs a nonlinear --material (a linear body has none)");
    }
    if !warping {
        invalid!("--whirl-correction corrects stiffness warping's inertia: add --warping");
    }
    Ok(())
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
/// get (0, 0, 0) and stay out of the plane. ι_j = 1 / a_j² as in [`coefficients`]. Also
/// returns the axis and the measured relative shares ([`WhirlFit`]). Reports one tick per
/// measured mode.
///
/// # Errors
/// [`EvalError::Invalid`] when the body has no whirl axis ([`whirl_axis`]).
pub fn whirl_coefficients(
    truth: &Model,
    lin: &Model,
    modes: &ModelModes,
    data: &StaticNodeData,
    measured: usize,
    progress: &dyn Progress,
) -> Result<WhirlFit, EvalError> {
    let Some(axis) = whirl_axis(lin) else {
        invalid!(
            "--whirl-correction needs fully anchored nodes whose centroid lies off the body's mass centroid (a whirl turns about the line between them)"
        );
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
            let ratios: Vec<(f64, f64)> = rel
                .iter()
                .filter(|p| p[1] > 0.0)
                .map(|p| (p[0], 1.0 / p[1]))
                .collect();
            let (kappa, inv_s) = fit(&ratios);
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

/// ‖v‖²_M with lumped masses `masses`, one per node.
fn mass_norm(masses: &[f64], v: &[f64]) -> f64 {
    v.chunks_exact(3)
        .zip(masses)
        .map(|(v, m)| m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))
        .sum()
}

/// The load s λ_j M φ_j + e λ_k M φ_k of two modes (φ, λ, amount) each.
fn two_mode_load(masses: &[f64], j: (&[f64], f64, f64), k: (&[f64], f64, f64)) -> Vec<f64> {
    modal_load(masses, j.0, j.1, j.2)
        .iter()
        .zip(modal_load(masses, k.0, k.1, k.2))
        .map(|(a, b)| a + b)
        .collect()
}

/// The modal load s λ M φ (lumped masses `masses`, one per node).
fn modal_load(masses: &[f64], phi: &[f64], lambda: f64, s: f64) -> Vec<f64> {
    phi.iter()
        .enumerate()
        .map(|(d, p)| lambda * s * masses[d / 3] * p)
        .collect()
}

/// The truth's static equilibrium under `load(h)` (load-stepped from `from`, or from rest
/// in 8 steps) and its derivative along the load's parameter by central differences with
/// `load(−h)`: `(u(h), du/de)`, or `None` if either solve does not converge.
fn truth_response(
    truth: &Model,
    load: &dyn Fn(f64) -> Vec<f64>,
    h: f64,
    from: Option<&Vec<f64>>,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let solve = |f: Vec<f64>, from: Option<&Vec<f64>>, steps: usize| {
        let opts = NewtonOptions {
            load_steps: steps,
            ..Default::default()
        };
        let r = solve_static(truth, &f, &opts, from.map(Vec::as_slice));
        r.converged.then_some(r.u)
    };
    let plus = solve(load(h), from, 8)?;
    let minus = solve(load(-h), Some(&plus), 1)?;
    let du = central_difference(&plus, &minus, h);
    Some((plus, du))
}

/// (p − m) / 2h, entry by entry.
fn central_difference(p: &[f64], m: &[f64], h: f64) -> Vec<f64> {
    p.iter().zip(m).map(|(a, b)| (a - b) / (2.0 * h)).collect()
}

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

/// A mode's largest nodal displacement.
fn peak(phi: &[f64]) -> f64 {
    phi.chunks_exact(3)
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .fold(0.0, f64::max)
}

/// (κ, 1/S) of ratio − 1 ≈ κ ρ² / (1 + κ ρ² / S) by least squares on 1/(ratio − 1) =
/// (1/κ)(1/ρ²) + 1/S, each point weighted by (ratio − 1)² so that the residuals are
/// relative; points with ratio ≤ 1 are left out. (0, 0) when fewer than two points are left
/// or the slope is not positive; 1/S ≥ 0 (no saturation when the fit asks for less).
pub fn fit(ratios: &[(f64, f64)]) -> (f64, f64) {
    let pts: Vec<(f64, f64, f64)> = ratios
        .iter()
        .filter(|&&(rho, r)| rho > 0.0 && r > 1.0 && r.is_finite())
        .map(|&(rho, r)| (1.0 / (rho * rho), 1.0 / (r - 1.0), (r - 1.0) * (r - 1.0)))
        .collect();
    if pts.len() < 2 {
        return (0.0, 0.0);
    }
    let sw: f64 = pts.iter().map(|p| p.2).sum();
    let mx = pts.iter().map(|p| p.2 * p.0).sum::<f64>() / sw;
    let my = pts.iter().map(|p| p.2 * p.1).sum::<f64>() / sw;
    let sxx: f64 = pts.iter().map(|p| p.2 * (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| p.2 * (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return (0.0, 0.0);
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    if !(slope > 0.0 && slope.is_finite()) {
        return (0.0, 0.0);
    }
    let kappa = 1.0 / slope;
    if intercept > 0.0 {
        (kappa, intercept)
    } else {
        // No saturation: refit κ alone through the origin.
        let num: f64 = pts.iter().map(|p| p.2 * p.0 * p.1).sum();
        let den: f64 = pts.iter().map(|p| p.2 * p.0 * p.0).sum();
        (if num > 0.0 { den / num } else { 0.0 }, 0.0)
    }
}

/// The runtime's (ι_j, g_j, s_j) for all r of `modes` (on `lin`, the linear model of the body
/// `truth` is the nonlinear one, `data` its static node data, whose sphere radius R sets
/// ρ = 1 at [`RANGE_IN_RADII`] R) with stiffness-proportional Rayleigh coefficient `beta`: the
/// first `measured` modes measured by [`mode_ratios`] and fitted, the others contributing to
/// ρ² with no extra damping of their own. Reports one tick per measured mode.
///
/// # Errors
/// [`EvalError::Invalid`] for a negative or non-finite `beta`.
pub fn coefficients(
    truth: &Model,
    lin: &Model,
    modes: &ModelModes,
    data: &StaticNodeData,
    beta: f64,
    measured: usize,
    progress: &dyn Progress,
) -> Result<(Vec<[f64; 3]>, Vec<ModeRatios>), EvalError> {
    if !(beta.is_finite() && beta >= 0.0) {
        invalid!("deformation damping needs β ≥ 0 (got {beta})");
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

/// One mode's `(ρ, t_truth, t_warped)` at each amplitude measured ([`tangent_stiffness`]).
pub type Stiffnesses = Vec<(f64, f64, f64)>;

/// The runtime's period correction (ι_j, h_j, s_j) for all r of `modes`
/// (`deepwarp_runtime::Model::period_correction`): the first `measured` modes measured by
/// [`tangent_stiffness`] on `truth` (the nonlinear body; `lin` its linear model, `data` its
/// static node data) and μ_j − 1 ≈ t_warped / t_truth − 1 fitted by [`fit`] as
/// κ ρ² / (1 + κ ρ² / S), giving h_j = κ and s_j = κ / S; the others contribute to ρ_f² with
/// μ_j = 1. ι_j = 1 / a_j² as in [`coefficients`], so that the runtime's ρ_f² of the modal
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
            let ratios: Vec<(f64, f64)> = t
                .iter()
                .filter(|&&(_, truth, _)| truth > 0.0)
                .map(|&(rho, truth, warped)| (rho, warped / truth))
                .collect();
            let (kappa, inv_s) = fit(&ratios);
            ([kappa, kappa * inv_s], t)
        },
    )
}

/// Per mode j of `modes`, (ι_j, a_j, b_j): ι_j = 1 / a_j² (a_j puts φ_j's largest nodal
/// displacement at ρ = 1, [`RANGE_IN_RADII`] R of `data`), which every mode has, and for the
/// first `measured` the pair `(a_j, b_j)` that `measure(φ_j, λ_j, range)` returns with what it
/// measured; (0, 0) for the others. One progress tick per measured mode under `label`.
fn per_mode<T>(
    modes: &ModelModes,
    data: &StaticNodeData,
    measured: usize,
    label: &str,
    progress: &dyn Progress,
    mut measure: impl FnMut(&[f64], f64, f64) -> ([f64; 2], T),
) -> (Vec<[f64; 3]>, Vec<T>) {
    let range = RANGE_IN_RADII * data.sphere_radius;
    let r = modes.count();
    let measured = measured.min(r);
    progress.start(label, Some(measured as u64));
    let mut out = Vec::with_capacity(r);
    let mut all = Vec::with_capacity(measured);
    for (j, &lambda) in modes.eigenvalues.iter().enumerate() {
        let phi = modes.mode(j);
        let iota = (peak(&phi) / range).powi(2);
        if j < measured {
            let ([a, b], m) = measure(&phi, lambda, range);
            out.push([iota, a, b]);
            all.push(m);
            progress.advance(1);
        } else {
            out.push([iota, 0.0, 0.0]);
        }
    }
    progress.finish();
    (out, all)
}

/// Which of a nonlinear body's dynamics corrections to measure, each on how many of its lowest
/// modes (`build`/`eval --deformation-damping`, `--period-correction`, `--whirl-correction`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Corrections {
    /// The deformation damping ([`coefficients`]).
    pub deformation_damping: Option<usize>,
    /// The period correction ([`period_coefficients`]).
    pub period_correction: Option<usize>,
    /// The whirl correction ([`whirl_coefficients`]).
    pub whirl_correction: Option<usize>,
}

/// What [`Corrections::measure`] found: each correction's runtime coefficients (empty when
/// not asked for) and the measurements behind them.
#[derive(Debug, Clone, Default)]
pub struct Measured {
    /// Per mode (ι_j, g_j, s_j) of the deformation damping.
    pub deformation_damping: Vec<[f64; 3]>,
    /// Per measured mode, the deformation damping's ratios.
    pub deformation_ratios: Vec<ModeRatios>,
    /// Per mode (ι_j, h_j, s_j) of the period correction.
    pub period_correction: Vec<[f64; 3]>,
    /// Per measured mode, the stiffnesses the period correction was fitted to.
    pub period_stiffness: Vec<Stiffnesses>,
    /// Per mode (ι_j, h_j, s_j) of the whirl correction.
    pub whirl_correction: Vec<[f64; 3]>,
    /// The axis the whirl correction's shares were measured about.
    pub whirl_axis: Option<[f64; 3]>,
    /// Per measured mode, the relative shares the whirl correction was fitted to.
    pub whirl_shares: Vec<WhirlShares>,
}

impl Corrections {
    /// Whether any correction is asked for.
    pub fn any(&self) -> bool {
        self.deformation_damping.is_some()
            || self.period_correction.is_some()
            || self.whirl_correction.is_some()
    }

    /// Checks the request against the body: [`check`] for the deformation damping (with the
    /// stiffness-proportional Rayleigh coefficient `beta`), [`check_period`] for the period
    /// correction and [`check_whirl`] for the whirl correction (with `warping`).
    ///
    /// # Errors
    /// [`EvalError::Invalid`] naming what is missing.
    pub fn check(&self, material: MaterialKind, beta: f64, warping: bool) -> Result<(), EvalError> {
        if let Some(measured) = self.deformation_damping {
            check(material, beta, measured)?;
        }
        if let Some(measured) = self.period_correction {
            check_period(material, warping, measured)?;
        }
        if let Some(measured) = self.whirl_correction {
            check_whirl(material, warping, measured)?;
        }
        Ok(())
    }

    /// Measures what is asked for on `truth` (`lin` the same body's linear model, `modes` its
    /// modes, `data` its static node data, `beta` its stiffness-proportional damping).
    ///
    /// # Errors
    /// As [`coefficients`].
    pub fn measure(
        &self,
        truth: &Model,
        lin: &Model,
        modes: &ModelModes,
        data: &StaticNodeData,
        beta: f64,
        progress: &dyn Progress,
    ) -> Result<Measured, EvalError> {
        let mut m = Measured::default();
        if let Some(measured) = self.deformation_damping {
            (m.deformation_damping, m.deformation_ratios) =
                coefficients(truth, lin, modes, data, beta, measured, progress)?;
        }
        if let Some(measured) = self.period_correction {
            (m.period_correction, m.period_stiffness) =
                period_coefficients(truth, lin, modes, data, measured, progress);
        }
        if let Some(measured) = self.whirl_correction {
            let w = whirl_coefficients(truth, lin, modes, data, measured, progress)?;
            (m.whirl_correction, m.whirl_axis, m.whirl_shares) =
                (w.coefficients, Some(w.axis), w.shares);
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_bodies::cantilever;
    use deepwarp_fem::modal::{self, ModalOptions};
    use deepwarp_fem::progress::Silent;

    #[test]
    fn check_names_what_is_missing() {
        assert!(check(MaterialKind::NeoHookean, 1e-3, 6).is_ok());
        for (material, beta, measured, needle) in [
            (MaterialKind::NeoHookean, 1e-3, 0, "at least 1 mode"),
            (MaterialKind::Linear, 1e-3, 6, "nonlinear --material"),
            (MaterialKind::Stvk, 0.0, 6, "B > 0"),
            (MaterialKind::Stvk, f64::NAN, 6, "B > 0"),
        ] {
            let e = check(material, beta, measured).unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
        }
    }

    #[test]
    fn check_period_names_what_is_missing() {
        assert!(check_period(MaterialKind::Stvk, true, 2).is_ok());
        for (material, warping, measured, needle) in [
            (MaterialKind::NeoHookean, true, 0, "at least 1 mode"),
            (MaterialKind::Linear, true, 2, "nonlinear --material"),
            (MaterialKind::Corotational, false, 2, "--warping"),
        ] {
            let e = check_period(material, warping, measured)
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{e}");
        }
    }

    #[test]
    fn fit_recovers_a_saturating_curve() {
        let (kappa, s) = (800.0, 400.0);
        let pts: Vec<(f64, f64)> = AMPLITUDES
            .iter()
            .map(|&rho| (rho, 1.0 + kappa * rho * rho / (1.0 + kappa * rho * rho / s)))
            .collect();
        let (k, inv_s) = fit(&pts);
        assert!((k / kappa - 1.0).abs() < 1e-9, "{k}");
        assert!((inv_s * s - 1.0).abs() < 1e-9, "{inv_s}");
        // Growing without saturation: 1/S = 0 and κ through the origin.
        let pts: Vec<(f64, f64)> = AMPLITUDES
            .iter()
            .map(|&rho| (rho, 1.0 + 5.0 * rho * rho))
            .collect();
        let (k, inv_s) = fit(&pts);
        assert!((k / 5.0 - 1.0).abs() < 1e-9 && inv_s == 0.0, "{k} {inv_s}");
        // Nothing above 1: no extra damping.
        assert_eq!(fit(&[(0.1, 1.0), (0.5, 0.9)]), (0.0, 0.0));
    }

    /// The linear and Neo-Hookean test cantilevers, the linear one's first mode, its static
    /// node data and the training range.
    fn first_mode() -> (Model, Model, ModelModes, StaticNodeData, f64) {
        lowest_modes(1)
    }

    /// [`first_mode`] with the `count` lowest modes.
    fn lowest_modes(count: usize) -> (Model, Model, ModelModes, StaticNodeData, f64) {
        let (lin, nh) = (
            cantilever(MaterialKind::Linear),
            cantilever(MaterialKind::NeoHookean),
        );
        let modes = modal::compute(&lin, count, &ModalOptions::default()).unwrap();
        let all = ModelModes::new(&lin, &modes);
        let data = StaticNodeData::from_fixed_dofs(lin.mesh(), lin.fixed_dofs()).unwrap();
        let range = RANGE_IN_RADII * data.sphere_radius;
        (lin, nh, all, data, range)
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

/// One amplitude of [`whirl`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Whirl {
    /// The amplitude (fraction of `range`, as in [`tangent_stiffness`]).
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
