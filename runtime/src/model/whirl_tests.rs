//! The whirl correction: a deflection turning about the axis keeps only the share κ of its
//! centrifugal load, so a circular whirl turns with ω² = λ / κ; a swing in one plane, and
//! zero gains, step exactly as without it; a free orbit keeps its angular momentum and a
//! bounded energy; the deformation damping takes the radial share of the plane's motion; bad
//! coefficients do not load.

extern crate std;

use std::vec;
use std::vec::Vec;

use super::coefficient_tests::{check_bad_coefficients, two_modes_of, with_model};
use super::tests::prepared;
use super::*;
use crate::Load;

const DT: f32 = 1e-3;
/// Two modes of one eigenvalue: the bending pair of a symmetric beam.
const LAMBDA: [f32; 2] = [4.0, 4.0];
/// g_y drives mode 0 alone.
const ONE_PLANE: [f32; 6] = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0];

/// The two-mode asset, undamped, with whirl coefficients `whirl` (6 entries, or none).
fn asset(whirl: &[f32]) -> Vec<u8> {
    damped_asset(whirl, &[])
}

/// [`asset`] with the deformation damping `deformation` (6 entries, or none).
fn damped_asset(whirl: &[f32], deformation: &[f32]) -> Vec<u8> {
    two_modes_of(&LAMBDA, &[0.0, 0.0], &ONE_PLANE, |w| {
        w.whirl_correction(whirl).deformation_damping(deformation)
    })
}

/// (q, q̇) of both modes after each of `steps` steps from (`q`, `v`, q̈ = −`omega2` q),
/// under g_y = `g(k)` at step k.
fn orbit(
    model: &Model<'_>,
    (q, v, omega2): ([f32; 2], [f32; 2], f32),
    steps: usize,
    g: impl Fn(usize) -> f32,
) -> Vec<[f32; 4]> {
    let mut words = vec![0.0; model.state_len()];
    let mut state = State::new(model, &prepared(model), &mut words).unwrap();
    let a = [-omega2 * q[0], -omega2 * q[1]];
    state.set_state(model, &q, &v, &a).unwrap();
    let mut out = [0.0f32; 3];
    (0..steps)
        .map(|k| {
            let load = Load::uniform([0.0, g(k), 0.0]);
            model.step_linear(&mut state, DT, load, &mut out).unwrap();
            let (q, v) = (state.q(), state.velocities());
            [q[0], q[1], v[0], v[1]]
        })
        .collect()
}

fn radius(x: &[f32; 4]) -> f64 {
    f64::from(x[0]).hypot(f64::from(x[1]))
}

#[test]
fn a_whirl_turns_with_the_kept_share_of_its_centrifugal_load() {
    // ι = 1, h = 1, s = 0: at |q| = 1, κ = 1 / (1 + 1) = ½, so the circular whirl of radius 1
    // turns with ω² = λ / κ = 8.
    let whirl = [1.0f32, 1.0, 0.0, 1.0, 1.0, 0.0];
    let with = asset(&whirl);
    let without = asset(&[]);
    let omega = 8.0f64.sqrt();
    let start = ([1.0f32, 0.0], [0.0f32, omega as f32], 8.0);
    let period = core::f64::consts::TAU / omega;
    let steps = (3.0 * period / f64::from(DT)) as usize;
    with_model(&with, |m| {
        let m = m.unwrap();
        assert_eq!(m.whirl_correction(), &whirl);
        let path = orbit(&m, start, steps, |_| 0.0);
        let far = path
            .iter()
            .map(|x| (radius(x) - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(far < 1e-3, "the whirl left its circle by {far}");
        // The angle turned over the run, against ω t.
        let turned: f64 = path
            .windows(2)
            .map(|w| {
                let (a, b) = (&w[0], &w[1]);
                let cross = f64::from(a[0]) * f64::from(b[1]) - f64::from(a[1]) * f64::from(b[0]);
                let dot = f64::from(a[0]) * f64::from(b[0]) + f64::from(a[1]) * f64::from(b[1]);
                cross.atan2(dot)
            })
            .sum();
        let want = omega * f64::from(DT) * (steps - 1) as f64;
        assert!((turned / want - 1.0).abs() < 1e-3, "{turned} vs {want}");
    });
    // Without it the same start is no whirl: the orbit stretches to an ellipse of half-axes
    // 1 and ω / √λ = √2.
    with_model(&without, |m| {
        let path = orbit(&m.unwrap(), (start.0, start.1, 4.0), steps, |_| 0.0);
        let far = path.iter().map(radius).fold(0.0, f64::max);
        assert!(far > 1.4, "{far}");
    });
}

#[test]
fn a_swing_in_one_plane_or_zero_gains_step_as_without_it() {
    let g = |k: usize| {
        if k < 3000 {
            -6.0 + k as f32 * 1e-3
        } else {
            0.0
        }
    };
    let plain = with_model(&asset(&[]), |m| {
        orbit(&m.unwrap(), ([0.5, 0.0], [0.0; 2], 4.0), 6000, g)
    });
    let strong = asset(&[1.0, 3.0, 0.5, 1.0, 3.0, 0.5]);
    let planar = with_model(&strong, |m| {
        orbit(&m.unwrap(), ([0.5, 0.0], [0.0; 2], 4.0), 6000, g)
    });
    assert_eq!(plain, planar);
    assert!(plain.iter().all(|x| x[1] == 0.0 && x[3] == 0.0));
    // Zero gains through a whirl.
    let turning = |bytes: &[u8]| {
        with_model(bytes, |m| {
            orbit(&m.unwrap(), ([1.0, 0.0], [0.0, 1.5], 4.0), 4000, g)
        })
    };
    let zero = asset(&[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    assert_eq!(turning(&asset(&[])), turning(&zero));
    assert_ne!(turning(&asset(&[])), turning(&strong));
}

#[test]
fn a_free_orbit_keeps_its_angular_momentum_and_a_bounded_energy() {
    let bytes = asset(&[1.0, 2.0, 0.5, 1.0, 2.0, 0.5]);
    with_model(&bytes, |m| {
        let m = m.unwrap();
        let path = orbit(&m, ([1.0, 0.0], [0.3, 1.7], 4.0), 200_000, |_| 0.0);
        let momentum =
            |x: &[f32; 4]| f64::from(x[0]) * f64::from(x[3]) - f64::from(x[1]) * f64::from(x[2]);
        let energy = |x: &[f32; 4]| {
            let [q0, q1, v0, v1] = x.map(f64::from);
            0.5 * (v0 * v0 + v1 * v1) + 0.5 * 4.0 * (q0 * q0 + q1 * q1)
        };
        let (l0, e0) = (momentum(&path[0]), energy(&path[0]));
        let mut turns = 0.0;
        for w in path.windows(2) {
            let x = &w[1];
            assert!(
                (momentum(x) / l0 - 1.0).abs() < 1e-4,
                "{} vs {l0}",
                momentum(x)
            );
            let e = energy(x);
            assert!(e > 0.7 * e0 && e < 1.5 * e0, "{e} vs {e0}");
            turns +=
                (f64::from(w[0][0]) * f64::from(x[1]) - f64::from(w[0][1]) * f64::from(x[0])).abs();
        }
        assert!(turns > 100.0, "the orbit barely turned: {turns}");
        // The modal energy (which leaves out the whirl's share) swings with the radius, and
        // does not grow: the step takes ω² at its start, which lags the radial swing and
        // damps it a little (the whirl's stiffness falls as the radius grows).
        let most = |xs: &[[f32; 4]]| xs.iter().map(energy).fold(0.0, f64::max);
        let tenth = path.len() / 10;
        let (early, late) = (most(&path[..tenth]), most(&path[path.len() - tenth..]));
        assert!(late <= early && late > 0.75 * early, "{early} → {late}");
    });
}

#[test]
fn the_deformation_damping_takes_the_radial_share_of_the_whirl_plane() {
    // g = 2 at ρ² = 1: a swing at radius 1 would lose e^{−2t} of its energy.
    let deformation = [1.0f32, 2.0, 0.0, 1.0, 2.0, 0.0];
    let whirl = [1.0f32, 1.0, 0.0, 1.0, 1.0, 0.0];
    let (both, damped) = (
        damped_asset(&whirl, &deformation),
        damped_asset(&[], &deformation),
    );
    let energy = |x: &[f32; 4]| {
        let [q0, q1, v0, v1] = x.map(f64::from);
        0.5 * (v0 * v0 + v1 * v1) + 0.5 * 4.0 * (q0 * q0 + q1 * q1)
    };
    // A swing along one mode and along the plane's diagonal (q̇ ∥ q, χ = 1): damped exactly as
    // without the whirl correction, and hard.
    let released = |q: [f32; 2]| (q, [0.0f32; 2], 4.0);
    for q in [[1.0f32, 0.0], [0.7, 0.7]] {
        let path =
            |bytes: &[u8]| with_model(bytes, |m| orbit(&m.unwrap(), released(q), 3000, |_| 0.0));
        let (with, without) = (path(&both), path(&damped));
        assert_eq!(with, without);
        let (e0, e1) = (energy(&with[0]), energy(&with[with.len() - 1]));
        assert!(e1 < 0.5 * e0, "the swing kept {e1} of {e0}");
    }
    // A circular whirl (q̇ ⊥ q, χ = 0): its first step is the undamped whirl's, bit for bit,
    // and after three turns it has 99 % of the undamped whirl's energy.
    let omega = 8.0f64.sqrt();
    let start = ([1.0f32, 0.0], [0.0f32, omega as f32], 8.0);
    let steps = (3.0 * core::f64::consts::TAU / omega / f64::from(DT)) as usize;
    let turning = |bytes: &[u8]| with_model(bytes, |m| orbit(&m.unwrap(), start, steps, |_| 0.0));
    let (with, free) = (turning(&both), turning(&asset(&whirl)));
    assert_eq!(with[0], free[0]);
    let (e0, e1) = (energy(&free[free.len() - 1]), energy(&with[with.len() - 1]));
    assert!(
        e1 > 0.99 * e0,
        "the whirl kept {e1} of the undamped whirl's {e0}"
    );
}

#[test]
fn bad_whirl_coefficients_do_not_load() {
    check_bad_coefficients(
        Section::WhirlCorrection,
        SectionKind::WhirlCorrection,
        asset,
        |w, c| w.whirl_correction(c),
    );
}
