//! The period correction: the period about a loaded equilibrium grows by √μ while the
//! equilibrium stays, a released body swings at its linear period, an asset without it (or
//! with zero gains) steps as before, no sequence of loads pumps energy into a mode through
//! μ, and bad coefficients do not load.

extern crate std;

use std::vec;
use std::vec::Vec;

use super::coefficient_tests::{check_bad_coefficients, two_modes, with_model};
use super::tests::prepared;
use super::*;
use crate::newmark::{self, ModeState};
use crate::{Load, StepError};

/// Φᵀ M e_y per mode: a uniform g_y gives both modes the force g_y / 2.
const PROJ: f32 = 0.5;
const DT: f32 = 0.01;

/// The two-mode asset with damping `c` and period coefficients `period` (6 entries, or
/// none), both modes driven by g_y.
fn asset(c: [f32; 2], period: &[f32]) -> Vec<u8> {
    asset_with(c, period, &[0.0, 0.0, PROJ, PROJ, 0.0, 0.0])
}

/// [`asset`] with the uniform projection `projection` (axis a at `2 a`).
fn asset_with(c: [f32; 2], period: &[f32], projection: &[f32; 6]) -> Vec<u8> {
    two_modes(&c, projection, |w| w.period_correction(period))
}

/// q of both modes over `steps` steps from rest, under g_y = `g(k)` at step k.
fn path(model: &Model<'_>, steps: usize, g: impl Fn(usize) -> f32) -> Vec<[f32; 2]> {
    let mut words = vec![0.0; model.state_len()];
    let mut state = State::new(model, &prepared(model), &mut words).unwrap();
    let mut out = [0.0f32; 3];
    (0..steps)
        .map(|k| {
            let load = Load::uniform([0.0, g(k), 0.0]);
            model.step_linear(&mut state, DT, load, &mut out).unwrap();
            [state.q()[0], state.q()[1]]
        })
        .collect()
}

/// The mean period (s) of `x` about `centre`, from its upward crossings (linearly
/// interpolated), and the extremes of x.
fn period(x: &[f64], centre: f64) -> (f64, f64, f64) {
    let mut ups = Vec::new();
    for (k, w) in x.windows(2).enumerate() {
        let (a, b) = (w[0] - centre, w[1] - centre);
        if a < 0.0 && b >= 0.0 {
            ups.push((k as f64 + a / (a - b)) * f64::from(DT));
        }
    }
    assert!(ups.len() >= 5, "{} crossings", ups.len());
    let t = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    let lo = x.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (t, lo, hi)
}

/// Average-acceleration Newmark's period for q̈ + ω² q = 0 at step h: 2π / ω_h with
/// tan(ω_h h / 2) = ω h / 2.
fn newmark_period(omega2: f64) -> f64 {
    let h = f64::from(DT);
    core::f64::consts::TAU / (2.0 / h * (omega2.sqrt() * h / 2.0).atan())
}

#[test]
fn the_period_grows_by_the_root_of_mu_about_an_unmoved_equilibrium() {
    // Mode 0: ι = 1/3.75², so g_y = −30 (f = −15, f/λ = −3.75) gives ρ_f² = 1 and
    // μ = 1 + 0.5 / (1 + 1) = 1.25. Mode 1 has no gain: μ = 1.
    let d = [1.0 / (3.75f32 * 3.75), 0.5, 1.0, 0.0, 0.0, 0.0];
    let bytes = asset([0.0, 0.0], &d);
    with_model(&bytes, |m| {
        let m = m.unwrap();
        assert_eq!(m.period_correction(), &d);
        let (on, steps) = (4000, 8000);
        let x = path(&m, steps, |k| if k < on { -30.0 } else { 0.0 });
        let mode = |j: usize, r: core::ops::Range<usize>| -> Vec<f64> {
            x[r].iter().map(|q| f64::from(q[j])).collect()
        };
        // Under the load: mode 0 swings about −3.75 (a step from rest: down to −7.5) with
        // the period of λ / μ; mode 1 about −1/6 with its own.
        let (t, lo, hi) = period(&mode(0, 0..on), -3.75);
        let want = newmark_period(4.0 / 1.25);
        assert!((t / want - 1.0).abs() < 2e-4, "{t} vs {want}");
        assert!((lo + 7.5).abs() < 1e-3 && hi.abs() < 1e-3, "{lo} {hi}");
        let (t, _, _) = period(&mode(1, 0..on), -15.0 / 90.0);
        let want = newmark_period(90.0);
        assert!((t / want - 1.0).abs() < 2e-4, "{t} vs {want}");
        // Released, f = 0 and μ = 1: the linear period about rest.
        let (t, _, _) = period(&mode(0, on..steps), 0.0);
        let want = newmark_period(4.0);
        assert!((t / want - 1.0).abs() < 2e-4, "{t} vs {want}");
        // The masses a state reports: 1 at rest, μ after a loaded step, 1 again released.
        let mut words = vec![0.0; m.state_len()];
        let mut state = State::new(&m, &prepared(&m), &mut words).unwrap();
        let (mut mu, mut out) = ([0.0f32; 2], [0.0f32; 3]);
        state.modal_masses(&m, &mut mu).unwrap();
        assert_eq!(mu, [1.0, 1.0]);
        for (g, want) in [(-30.0, [1.25, 1.0]), (0.0, [1.0, 1.0])] {
            let load = Load::uniform([0.0, g, 0.0]);
            m.step_linear(&mut state, DT, load, &mut out).unwrap();
            state.modal_masses(&m, &mut mu).unwrap();
            assert!((mu[0] - want[0]).abs() < 1e-6 && mu[1] == want[1], "{mu:?}");
        }
        assert_eq!(
            state.modal_masses(&m, &mut [0.0; 3]),
            Err(StepError::StateLength)
        );
    });
}

#[test]
fn a_read_only_view_reads_what_the_state_holds() {
    let d = [1.0 / (3.75f32 * 3.75), 0.5, 1.0, 0.0, 0.0, 0.0];
    let bytes = asset([0.1, 0.0], &d);
    let other = asset([0.2, 0.0], &d);
    with_model(&bytes, |m| {
        let m = m.unwrap();
        let mut words = vec![0.0; m.state_len()];
        let mut state = State::new(&m, &prepared(&m), &mut words).unwrap();
        let mut out = [0.0f32; 3];
        for _ in 0..37 {
            let load = Load::uniform([0.0, -30.0, 0.0]);
            m.step_linear(&mut state, DT, load, &mut out).unwrap();
        }
        let (q, v, a) = (
            state.q().to_vec(),
            state.velocities().to_vec(),
            state.accelerations().to_vec(),
        );
        let (mut mu, mut seen) = ([0.0f32; 2], [0.0f32; 2]);
        state.modal_masses(&m, &mut mu).unwrap();
        let energy = state.modal_energy(&m).unwrap();
        assert!(mu[0] > 1.0 && energy > 0.0, "{mu:?} {energy}");
        let live = state.as_view();
        assert_eq!((live.q(), live.model_crc()), (&q[..], m.crc()));
        // The words alone, read-only, say the same.
        let view = StateView::attach(&m, &words).unwrap();
        assert_eq!(
            (view.q(), view.velocities(), view.accelerations()),
            (&q[..], &v[..], &a[..])
        );
        view.modal_masses(&m, &mut seen).unwrap();
        assert_eq!((seen, view.modal_energy(&m).unwrap()), (mu, energy));
        assert_eq!(
            view.modal_masses(&m, &mut [0.0; 3]),
            Err(StepError::StateLength)
        );
        assert_eq!(
            StateView::attach(&m, &words[..words.len() - 1]).err(),
            Some(LoadError::StorageTooSmall)
        );
        let zeros = vec![0.0; m.state_len()];
        assert_eq!(
            StateView::attach(&m, &zeros).err(),
            Some(LoadError::BadState)
        );
        with_model(&other, |o| {
            let o = o.unwrap();
            assert_eq!(
                StateView::attach(&o, &words).err(),
                Some(LoadError::BadState)
            );
            let mut mine = vec![0.0; m.state_len()];
            let s = State::new(&m, &prepared(&m), &mut mine).unwrap();
            assert_eq!(s.as_view().modal_energy(&o), Err(StepError::WrongModel));
        });
    });
}

#[test]
fn zero_gains_step_as_an_asset_without_them() {
    let c = [0.1f32, 0.3];
    let plain = asset(c, &[]);
    let zero = asset(c, &[5.0, 0.0, 1.0, 5.0, 0.0, 0.0]);
    assert!(zero.len() > plain.len());
    let g = |k: usize| if k < 300 { -30.0 + k as f32 * 0.1 } else { 0.0 };
    let a = with_model(&plain, |m| {
        let m = m.unwrap();
        assert!(m.period_correction().is_empty());
        path(&m, 600, g)
    });
    let b = with_model(&zero, |m| path(&m.unwrap(), 600, g));
    assert_eq!(a, b);
}

#[test]
fn a_reset_or_set_state_starts_the_masses_from_one() {
    let d = [0.1f32, 2.0, 0.0, 0.1, 2.0, 0.0];
    let bytes = asset([0.1, 0.3], &d);
    with_model(&bytes, |m| {
        let m = m.unwrap();
        let fresh = path(&m, 50, |_| -30.0);
        let mut words = vec![0.0; m.state_len()];
        let mut state = State::new(&m, &prepared(&m), &mut words).unwrap();
        // q of both modes after each of `steps` steps under g_y.
        let run = |state: &mut State<'_>, steps: usize, g: f32| -> Vec<[f32; 2]> {
            let mut out = [0.0f32; 3];
            (0..steps)
                .map(|_| {
                    let load = Load::uniform([0.0, g, 0.0]);
                    m.step_linear(state, DT, load, &mut out).unwrap();
                    [state.q()[0], state.q()[1]]
                })
                .collect()
        };
        run(&mut state, 37, -10.0);
        state.reset(&m).unwrap();
        assert_eq!(fresh, run(&mut state, 50, -30.0));
        run(&mut state, 13, -10.0);
        let zero = [0.0; 2];
        state.set_state(&m, &zero, &zero, &zero).unwrap();
        assert_eq!(fresh, run(&mut state, 50, -30.0));
    });
}

/// The uniform projection that drives mode 0 by g_y alone and mode 1 by g_z alone.
const SPLIT: [f32; 6] = [0.0, 0.0, PROJ, 0.0, 0.0, PROJ];

/// An adversary that picks each step's g_z from mode 0's state to pump it through its mass:
/// mode 0 is held by g_y = −30 about q = −3.75, and g_z (which only mode 1 feels, but which
/// sets ρ_f² and so μ_0) makes mode 0 heavy from each pass through its equilibrium (full speed) to the
/// next turning point (no speed), light on the way back. Kept as it is, q̇_0 would gain ½ (μ_heavy − μ_light) q̇²
/// every half period.
fn adversary(q: f64, v: f64) -> [f32; 3] {
    let heavy = (q + 3.75) * v > 0.0;
    [0.0, -30.0, if heavy { 270.0 } else { 0.0 }]
}

#[test]
fn no_sequence_of_loads_pumps_a_mode_through_its_mass() {
    // Undamped. μ_0 = 1 + ρ_f² with ρ_f² = (f_1 / λ_1)²: 1 at g_z = 0, 3.25 at g_z = 270.
    let d = [0.0, 1.0, 0.0, 1.0, 0.0, 0.0];
    let bytes = asset_with([0.0, 0.0], &d, &SPLIT);
    let mu = |gz: f32| 1.0 + (f64::from(PROJ * gz) / 90.0).powi(2);
    let steps = 20_000;
    // The same loads without the mass rescaling: each step Newmark with λ/μ, c/μ, f/μ of the
    // step's μ, q̇ and q̈ carried as they are.
    let naive = {
        let mut s = ModeState {
            q: 0.0,
            v: 0.0,
            a: 0.0,
        };
        let mut most = 0.0f64;
        for _ in 0..steps {
            let g = adversary(f64::from(s.q), f64::from(s.v));
            let m = mu(g[2]) as f32;
            s = newmark::step(s, 4.0 / m, 0.0, PROJ * g[1] / m, DT);
            most = most.max(f64::from(s.q).abs());
            if most > 1e3 {
                break;
            }
        }
        most
    };
    assert!(
        naive > 100.0,
        "the adversary only reached {naive} without the rescaling"
    );
    with_model(&bytes, |m| {
        let m = m.unwrap();
        let mut words = vec![0.0; m.state_len()];
        let mut state = State::new(&m, &prepared(&m), &mut words).unwrap();
        let mut out = [0.0f32; 3];
        let (mut most, mut switches, mut heavy) = (0.0f64, 0, false);
        for k in 0..steps {
            let g = adversary(f64::from(state.q()[0]), f64::from(state.v[0]));
            switches += usize::from((g[2] > 0.0) != heavy);
            heavy = g[2] > 0.0;
            m.step_linear(&mut state, DT, Load::uniform(g), &mut out)
                .unwrap();
            let q = f64::from(state.q()[0]);
            assert!(
                q.is_finite() && out.iter().all(|x| x.is_finite()),
                "step {k}"
            );
            most = most.max(q.abs());
        }
        // ½ μ q̇² + ½ λ (q − q_eq)² carries over every switch: the swing from rest keeps its
        // reach of twice the equilibrium.
        assert!(switches > 50, "{switches} switches");
        assert!(
            most < 7.5 * (1.0 + 1e-3),
            "the corrected step reached {most}"
        );
    });
}

#[test]
fn bad_coefficients_do_not_load() {
    check_bad_coefficients(
        Section::PeriodCorrection,
        SectionKind::PeriodCorrection,
        |d| asset([0.1, 0.3], d),
        |w, d| w.period_correction(d),
    );
}
