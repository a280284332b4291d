//! What the dynamics corrections measure on: the truth's static equilibria under a mode's
//! modal load, and how they move as the load grows.
//!
//! ```text
//! f(s) = s λ_j M φ_j   (linear answer ũ = s φ_j),   s = ρ a_j
//! du/ds ≈ (u(s + h) − u(s − h)) / 2h,   h = s / 100
//! ```
//!
//! a_j puts mode j's largest nodal displacement at the training range, [`RANGE_IN_RADII`]
//! unit-sphere radii, when ρ = 1; each correction is measured at the ρ of [`AMPLITUDES`] and
//! every amplitude's Newton solve is load-stepped from the last one's equilibrium
//! (`docs/dynamics.md`). [`per_mode`] runs a correction's measurement over a body's lowest
//! modes and gives every mode its ι_j = 1 / a_j², so that the runtime's ρ² = Σ_k ι_k q_k² is
//! the ρ the corrections were measured at.

use deepwarp_fem::fem::Model;
use deepwarp_fem::progress::Progress;
use deepwarp_fem::solver::{NewtonOptions, solve_static};
use deepwarp_learn::asset::ModelModes;
use deepwarp_learn::features::StaticNodeData;

/// The amplitudes ρ at which each mode's ratio is measured (fractions of `range`).
pub const AMPLITUDES: [f64; 6] = [0.05, 0.1, 0.2, 0.4, 0.7, 1.0];

/// The amplitude of ρ = 1 in units of the unit sphere's radius R: the networks' training
/// ramps end at a linear max |ũ| of 2 R.
pub const RANGE_IN_RADII: f64 = 2.0;

/// ‖v‖²_M with lumped masses `masses`, one per node.
pub(super) fn mass_norm(masses: &[f64], v: &[f64]) -> f64 {
    v.chunks_exact(3)
        .zip(masses)
        .map(|(v, m)| m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))
        .sum()
}

/// The load s λ_j M φ_j + e λ_k M φ_k of two modes (φ, λ, amount) each.
pub(super) fn two_mode_load(
    masses: &[f64],
    j: (&[f64], f64, f64),
    k: (&[f64], f64, f64),
) -> Vec<f64> {
    modal_load(masses, j.0, j.1, j.2)
        .iter()
        .zip(modal_load(masses, k.0, k.1, k.2))
        .map(|(a, b)| a + b)
        .collect()
}

/// The modal load s λ M φ (lumped masses `masses`, one per node).
pub(super) fn modal_load(masses: &[f64], phi: &[f64], lambda: f64, s: f64) -> Vec<f64> {
    phi.iter()
        .enumerate()
        .map(|(d, p)| lambda * s * masses[d / 3] * p)
        .collect()
}

/// The truth's static equilibrium under `load(h)` (load-stepped from `from`, or from rest
/// in 8 steps) and its derivative along the load's parameter by central differences with
/// `load(−h)`: `(u(h), du/de)`, or `None` if either solve does not converge.
pub(super) fn truth_response(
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
pub(super) fn central_difference(p: &[f64], m: &[f64], h: f64) -> Vec<f64> {
    p.iter().zip(m).map(|(a, b)| (a - b) / (2.0 * h)).collect()
}

/// A mode's largest nodal displacement.
pub(super) fn peak(phi: &[f64]) -> f64 {
    phi.chunks_exact(3)
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .fold(0.0, f64::max)
}

/// Per mode j of `modes`, (ι_j, a_j, b_j): ι_j = 1 / a_j² (a_j puts φ_j's largest nodal
/// displacement at ρ = 1, [`RANGE_IN_RADII`] R of `data`), which every mode has, and for the
/// first `measured` the pair `(a_j, b_j)` that `measure(φ_j, λ_j, range)` returns with what it
/// measured; (0, 0) for the others. One progress tick per measured mode under `label`.
pub(super) fn per_mode<T>(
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

/// The bodies the corrections' unit tests measure.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::RANGE_IN_RADII;
    use crate::test_bodies::cantilever;
    use deepwarp_fem::fem::Model;
    use deepwarp_fem::material::MaterialKind;
    use deepwarp_fem::modal::{self, ModalOptions};
    use deepwarp_learn::asset::ModelModes;
    use deepwarp_learn::features::StaticNodeData;

    /// The linear and Neo-Hookean test cantilevers, the linear one's first mode, its static
    /// node data and the training range.
    pub(crate) fn first_mode() -> (Model, Model, ModelModes, StaticNodeData, f64) {
        lowest_modes(1)
    }

    /// [`first_mode`] with the `count` lowest modes.
    pub(crate) fn lowest_modes(count: usize) -> (Model, Model, ModelModes, StaticNodeData, f64) {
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
}
