//! The deformation damping: the step follows its formula exactly, an asset without it (or
//! with zero gains) steps as before, it never adds energy, and bad coefficients do not load.

extern crate std;

use std::vec;
use std::vec::Vec;

use super::coefficient_tests::{check_bad_coefficients, two_modes, with_model};
use super::tests::prepared;
use super::*;
use crate::Load;
use crate::newmark::{self, ModeState};

/// The two-mode asset with damping `c` and deformation coefficients `deformation` (6
/// entries, or none), both modes driven by g_y.
fn asset(c: [f32; 2], deformation: &[f32]) -> Vec<u8> {
    two_modes(&c, &[0.0, 0.0, 0.5, 0.5, 0.0, 0.0], |w| {
        w.deformation_damping(deformation)
    })
}

/// `steps` steps under a load that is on for the first `on` of them: the outputs and the
/// final (q, q̇) of both modes.
fn run(model: &Model<'_>, steps: usize, on: usize) -> (Vec<[f32; 3]>, [f32; 4]) {
    let mut words = vec![0.0; model.state_len()];
    let mut state = State::new(model, &prepared(model), &mut words).unwrap();
    let mut out = [0.0f32; 3];
    let mut path = Vec::new();
    for k in 0..steps {
        let g = if k < on { [0.0, -30.0, 6.0] } else { [0.0; 3] };
        model
            .step_linear(&mut state, 0.05, Load::uniform(g), &mut out)
            .unwrap();
        path.push(out);
    }
    let (q, v) = (state.q(), &*state.v);
    (path, [q[0], q[1], v[0], v[1]])
}

#[test]
fn the_step_follows_the_formula() {
    let (c, d) = ([0.1f32, 0.3], [2.0f32, 3.0, 0.5, 0.5, 7.0, 0.0]);
    let bytes = asset(c, &d);
    with_model(&bytes, |m| {
        let m = m.unwrap();
        assert_eq!(m.deformation_damping(), &d);
        let mut words = vec![0.0; m.state_len()];
        let mut state = State::new(&m, &prepared(&m), &mut words).unwrap();
        let mut out = [0.0f32; 3];
        // The reference: each mode's Newmark step with c_j + g_j ρ²/(1 + s_j ρ²) from the
        // step's starting q.
        let mut modes = [ModeState {
            q: 0.0,
            v: 0.0,
            a: 0.0,
        }; 2];
        let (lambda, proj) = ([4.0f32, 90.0], [0.5f32, 0.5]);
        for k in 0..60 {
            let g = if k < 20 { -30.0f32 } else { 0.0 };
            let rho2: f64 = (0..2)
                .map(|j| f64::from(d[3 * j]) * f64::from(modes[j].q).powi(2))
                .sum();
            for j in 0..2 {
                let extra = f64::from(d[3 * j + 1]) * rho2 / (1.0 + f64::from(d[3 * j + 2]) * rho2);
                let cj = (f64::from(c[j]) + extra) as f32;
                modes[j] = newmark::step(modes[j], lambda[j], cj, proj[j] * g, 0.05);
            }
            m.step_linear(&mut state, 0.05, Load::uniform([0.0, g, 0.0]), &mut out)
                .unwrap();
            for (j, mode) in modes.iter().enumerate() {
                assert_eq!(state.q()[j], mode.q, "step {k} mode {j}");
                assert_eq!(state.v[j], mode.v, "step {k} mode {j}");
            }
        }
        // And it damps: the free swing after the load is smaller than without it.
        let plain = asset(c, &[]);
        let (with, _) = run(&m, 200, 20);
        let (without, _) = with_model(&plain, |p| run(&p.unwrap(), 200, 20));
        let late = |p: &[[f32; 3]]| p[100..].iter().map(|x| x[1].abs()).fold(0.0, f32::max);
        assert!(
            late(&with) < 0.5 * late(&without),
            "{} vs {}",
            late(&with),
            late(&without)
        );
    });
}

#[test]
fn zero_gains_step_as_an_asset_without_them() {
    let c = [0.1f32, 0.3];
    let plain = asset(c, &[]);
    let zero = asset(c, &[5.0, 0.0, 1.0, 5.0, 0.0, 0.0]);
    assert!(zero.len() > plain.len());
    let a = with_model(&plain, |m| {
        let m = m.unwrap();
        assert!(m.deformation_damping().is_empty());
        run(&m, 120, 30)
    });
    let b = with_model(&zero, |m| run(&m.unwrap(), 120, 30));
    assert_eq!(a, b);
}

#[test]
fn it_never_adds_energy_even_with_huge_gains() {
    // Undamped modes but for an enormous, unsaturated deformation term, and a pose far past
    // any training range: ρ² is capped, every step finite, the energy never grows.
    let bytes = asset([0.0, 0.0], &[1e4, 1e30, 0.0, 1e4, 3e38, 0.0]);
    with_model(&bytes, |m| {
        let m = m.unwrap();
        let mut words = vec![0.0; m.state_len()];
        let mut state = State::new(&m, &prepared(&m), &mut words).unwrap();
        let mut out = [0.0f32; 3];
        let energy = |s: &State<'_>| -> f64 {
            (0..2)
                .map(|j| {
                    let (q, v) = (f64::from(s.q()[j]), f64::from(s.v[j]));
                    0.5 * v * v + 0.5 * [4.0, 90.0][j] * q * q
                })
                .sum()
        };
        let load = Load::uniform([0.0, -1e4, 0.0]);
        for _ in 0..5 {
            m.step_linear(&mut state, 0.05, load, &mut out).unwrap();
        }
        let mut last = energy(&state);
        for k in 0..500 {
            m.step_linear(&mut state, 0.05, Load::uniform([0.0; 3]), &mut out)
                .unwrap();
            let e = energy(&state);
            assert!(
                e.is_finite() && e <= last * (1.0 + 1e-6),
                "step {k}: {e} after {last}"
            );
            assert!(out.iter().all(|x| x.is_finite()));
            last = e;
        }
    });
}

#[test]
fn bad_coefficients_do_not_load() {
    check_bad_coefficients(
        Section::DeformationDamping,
        SectionKind::DeformationDamping,
        |d| asset([0.1, 0.3], d),
        |w, d| w.deformation_damping(d),
    );
}
