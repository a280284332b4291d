//! The period correction: a per-mode modal mass that follows the load's linear answer,
//!
//! ```text
//! μ_j = 1 + h_j ρ_f² / (1 + s_j ρ_f²),   ρ_f² = Σ_k ι_k (f_k / λ_k)²  (λ_k = 0 left out)
//! ```
//!
//! so that the warped body's swing about a loaded equilibrium has the truth's period while
//! the equilibrium itself does not move (a mass, not a stiffness). When μ changes between
//! steps, q̇ is rescaled by √(μ_old / μ_new), so no load sequence pumps energy.

use super::{Mode, RHO2_MAX};
use crate::Real;
use crate::newmark::ModeState;

/// ρ_f² of the modal load `force` (0 with no ι), capped at [`RHO2_MAX`] and rounded to the
/// `f32` the state stores, so the next step's μ_old is this step's μ.
pub(crate) fn rho2(modes: impl Iterator<Item = Mode>, force: &[Real]) -> Real {
    let rho2: f64 = modes
        .zip(force)
        .filter(|(m, _)| m.lambda > 0.0)
        .map(|(m, &f)| {
            let x = f64::from(f) / f64::from(m.lambda);
            f64::from(m.period[0]) * x * x
        })
        .sum();
    rho2.min(RHO2_MAX) as Real
}

/// The modal mass at ρ_f² = `rho2`: in [1, ∞) and finite for any stored ρ_f² (one outside
/// [0, [`RHO2_MAX`]], which only words changed behind the runtime's back hold, counts as 0);
/// exactly 1 with h = 0.
pub(crate) fn mass(period: [Real; 3], rho2: Real) -> f64 {
    let rho2 = f64::from(rho2);
    let [_, h, s] = period;
    if rho2 > 0.0 && rho2 <= RHO2_MAX {
        1.0 + f64::from(h) * rho2 / (1.0 + f64::from(s) * rho2)
    } else {
        1.0
    }
}

/// A mode's state carried from modal mass `m0` to `m1` (damping `c`): q̇ scaled by √(m0 / m1)
/// so that the kinetic energy ½ m q̇² carries over, and q̈ so that m q̈ + c q̇ (the load's
/// balance against λ q) does. The state itself when the masses are equal.
pub(crate) fn rescale(s: ModeState, c: Real, m0: f64, m1: f64) -> ModeState {
    if m0 == m1 {
        return s;
    }
    let (v0, a0) = (f64::from(s.v), f64::from(s.a));
    let v1 = v0 * libm::sqrt(m0 / m1);
    let a1 = (m0 * a0 + f64::from(c) * (v0 - v1)) / m1;
    ModeState {
        q: s.q,
        v: v1 as Real,
        a: a1 as Real,
    }
}
