//! Dissipation: the probe's logarithmic decrement per cycle after the last load change, and
//! the one-factor damping calibration that matches DeepWarp's decrement to the truth's
//! (linear Rayleigh damping on the modes dissipates differently from the nonlinear reference).

use super::drivers::{ModalRun, Variant, run_modal};
use super::score::MethodResult;
use super::setup::Setup;
use crate::error::EvalError;
use crate::scene::TimeShape;
use deepwarp_fem::progress::Progress;
use deepwarp_learn::net::WeightKind;

/// Where the probe's free decay is measured: along the truth's dominant axis from the first
/// step after the last load change, the same way for every method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decay {
    /// The axis (0, 1, 2 for x, y, z).
    pub axis: usize,
    /// The first step measured.
    pub start: usize,
    /// The truth's decrement (`None` when it cannot be measured).
    pub truth: Option<f64>,
}

impl Decay {
    pub(crate) fn of_truth(path: &[[f64; 3]], s: &Setup) -> Self {
        let (axis, start) = (dominant_axis(path), decay_start(s));
        Self {
            axis,
            start,
            truth: log_decrement(path, axis, start),
        }
    }

    /// A method's decrement, measured as the truth's is.
    pub fn of(&self, path: &[[f64; 3]]) -> Option<f64> {
        log_decrement(path, self.axis, self.start)
    }

    /// A method's swings (half amplitude, steps), measured as the truth's are.
    pub fn swings_of(&self, path: &[[f64; 3]]) -> Vec<(f64, f64)> {
        swings(path, self.axis, self.start)
    }

    /// A method's period of free motion in steps, measured as the truth's is.
    pub fn period_of(&self, path: &[[f64; 3]]) -> Option<f64> {
        period_steps(path, self.axis, self.start)
    }
}

/// The axis along which a probe path moves most.
pub fn dominant_axis(path: &[[f64; 3]]) -> usize {
    (0..3)
        .max_by(|&a, &b| {
            let range = |k: usize| {
                let v = path.iter().map(|p| p[k]);
                v.clone().fold(f64::NEG_INFINITY, f64::max) - v.fold(f64::INFINITY, f64::min)
            };
            range(a).total_cmp(&range(b))
        })
        .unwrap_or(1)
}

/// The first step after the last change of a load's shape (a release or the end of a ramp):
/// from there on the probe's motion decays freely about its final rest.
fn decay_start(s: &Setup) -> usize {
    let t = s
        .scene
        .loads
        .iter()
        .filter(|l| matches!(l.time, TimeShape::StepOff | TimeShape::Ramp))
        .filter_map(|l| l.until)
        .fold(0.0, f64::max);
    (t / s.scene.dt).ceil() as usize
}

/// The turning points (step index from `start`, value) of the probe's motion along `axis`
/// from step `start` on, found with a hysteresis of 5 % of the motion's range (so higher-mode
/// ripple is not counted). `None` for a motionless probe.
fn turning_points(path: &[[f64; 3]], axis: usize, start: usize) -> Option<Vec<(usize, f64)>> {
    let p: Vec<f64> = path.iter().skip(start).map(|v| v[axis]).collect();
    let (lo, hi) = p
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let tol = 0.05 * (hi - lo);
    if tol.is_nan() || tol <= 0.0 {
        return None;
    }
    let mut turns = Vec::new();
    let (mut dir, mut cand) = (0i8, (0usize, *p.first()?));
    for (i, &x) in p.iter().enumerate().skip(1) {
        match dir {
            0 if x - cand.1 > tol => (dir, cand) = (1, (i, x)),
            0 if cand.1 - x > tol => (dir, cand) = (-1, (i, x)),
            0 => {}
            1 if x >= cand.1 => cand = (i, x),
            1 if cand.1 - x > tol => {
                turns.push(cand);
                (dir, cand) = (-1, (i, x));
            }
            -1 if x <= cand.1 => cand = (i, x),
            -1 if x - cand.1 > tol => {
                turns.push(cand);
                (dir, cand) = (1, (i, x));
            }
            _ => {}
        }
    }
    Some(turns)
}

/// Logarithmic decrement per cycle of the probe's motion along `axis` from step `start` on:
/// swings a_k between successive turning points ([`turning_points`]), and δ = −2 ln(a_last /
/// a_first) / (swings − 1) (two swings per cycle). `None` with fewer than three swings.
pub fn log_decrement(path: &[[f64; 3]], axis: usize, start: usize) -> Option<f64> {
    let turns = turning_points(path, axis, start)?;
    let swings: Vec<f64> = turns.windows(2).map(|w| (w[1].1 - w[0].1).abs()).collect();
    let (first, last) = (*swings.first()?, *swings.last()?);
    (swings.len() >= 3 && first > 0.0 && last > 0.0)
        .then(|| -2.0 * (last / first).ln() / (swings.len() - 1) as f64)
}

/// The period of the probe's motion along `axis` from step `start` on, in steps: twice the
/// mean spacing of its turning points ([`turning_points`]), so a phase drift against the
/// truth shows as a different period. `None` with fewer than three turning points.
pub fn period_steps(path: &[[f64; 3]], axis: usize, start: usize) -> Option<f64> {
    let turns = turning_points(path, axis, start)?;
    let (first, last) = (turns.first()?.0, turns.last()?.0);
    (turns.len() >= 3).then(|| 2.0 * (last - first) as f64 / (turns.len() - 1) as f64)
}

/// The probe's swings along `axis` from step `start` on, one per pair of successive turning
/// points ([`turning_points`]): (half the swing's extent, its duration in steps). How the
/// half-period follows the amplitude is the frequency shift a nonlinear body shows and a
/// linear mode does not.
pub fn swings(path: &[[f64; 3]], axis: usize, start: usize) -> Vec<(f64, f64)> {
    turning_points(path, axis, start)
        .unwrap_or_default()
        .windows(2)
        .map(|w| (0.5 * (w[1].1 - w[0].1).abs(), (w[1].0 - w[0].0) as f64))
        .collect()
}

/// Fits one factor c on the Rayleigh coefficients so that DeepWarp's (f32, r modes) probe
/// decrement matches the truth's, both measured by `decay` (bisection on log c over
/// [1/8, 8], 16 runs), and returns that run as `deepwarp_damping_matched`. `None` when either
/// decrement cannot be measured.
pub(crate) fn calibrate_damping(
    s: &Setup,
    truth: &[Vec<f64>],
    modal: &ModalRun<'_>,
    decay: &Decay,
    progress: &dyn Progress,
) -> Result<Option<MethodResult>, EvalError> {
    let (Some(_), Some(target)) = (modal.net, decay.truth) else {
        return Ok(None);
    };
    let run = |c: f64| -> Result<(MethodResult, Option<f64>), EvalError> {
        let variant = Variant::DeepWarp(WeightKind::F32);
        let mut m = run_modal(s, truth, modal, variant, None, c, progress)?
            .pop()
            .ok_or_else(|| EvalError::Invalid("no DeepWarp run".into()))?;
        m.damping_scale = c;
        let d = decay.of(&m.probe_path);
        Ok((m, d))
    };
    let (mut lo, mut hi) = ((1.0f64 / 8.0).ln(), 8.0f64.ln());
    let mut best: Option<(f64, MethodResult)> = None;
    for _ in 0..16 {
        let mid = 0.5 * (lo + hi);
        let (m, d) = run(mid.exp())?;
        let Some(d) = d else { break };
        let gap = (d - target).abs();
        if best.as_ref().is_none_or(|(g, _)| gap < *g) {
            best = Some((gap, m));
        }
        if d < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(best.map(|(_, mut m)| {
        m.name = "deepwarp_damping_matched".into();
        m
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_decrement_of_a_damped_oscillation() {
        // x(t) = 1 + e^{−ζωt} cos(ω_d t): δ = 2π ζ / √(1 − ζ²) per cycle.
        let (zeta, omega, dt) = (0.03f64, 2.0f64, 0.01);
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let path: Vec<[f64; 3]> = (0..4000)
            .map(|k| {
                let t = k as f64 * dt;
                [0.0, 1.0 + (-zeta * omega * t).exp() * (wd * t).cos(), 0.0]
            })
            .collect();
        assert_eq!(dominant_axis(&path), 1);
        let d = log_decrement(&path, 1, 0).unwrap();
        let exact = 2.0 * std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt();
        assert!((d / exact - 1.0).abs() < 0.02, "{d} vs {exact}");
        // Undamped: zero; too short to swing three times: none.
        let flat: Vec<[f64; 3]> = (0..4000)
            .map(|k| [0.0, (wd * k as f64 * dt).cos(), 0.0])
            .collect();
        assert!(log_decrement(&flat, 1, 0).unwrap().abs() < 1e-3);
        assert_eq!(log_decrement(&path[..150], 1, 0), None);
    }

    #[test]
    fn period_of_a_damped_oscillation() {
        // x(t) = e^{−ζωt} cos(ω_d t) sampled every dt: the period 2π / ω_d in steps.
        let (zeta, omega, dt) = (0.03f64, 2.0f64, 0.01);
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let path: Vec<[f64; 3]> = (0..4000)
            .map(|k| {
                let t = k as f64 * dt;
                [(-zeta * omega * t).exp() * (wd * t).cos(), 0.0, 0.0]
            })
            .collect();
        let steps = period_steps(&path, 0, 0).unwrap();
        let exact = 2.0 * std::f64::consts::PI / wd / dt;
        assert!((steps / exact - 1.0).abs() < 0.01, "{steps} vs {exact}");
        // Every swing lasts half a period (to a step), and each is smaller than the one before.
        let sw = swings(&path, 0, 0);
        assert!(sw.len() >= 10, "{sw:?}");
        for w in sw.windows(2) {
            assert!((w[1].1 - 0.5 * exact).abs() <= 1.0, "{w:?}");
            assert!(w[1].0 < w[0].0, "{w:?}");
        }
        // Measured from a later start it is the same; a motionless probe has none.
        let later = period_steps(&path, 0, 700).unwrap();
        assert!((later / exact - 1.0).abs() < 0.01, "{later} vs {exact}");
        assert_eq!(period_steps(&[[0.0; 3]; 100], 0, 0), None);
        assert_eq!(period_steps(&path[..200], 0, 0), None);
    }
}
