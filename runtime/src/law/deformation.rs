//! The deformation damping: the stiffness-proportional damping a nonlinear body's deformed
//! poses show, measured per mode on the truth's static equilibria (host: `deepwarp_eval`),
//! in the runtime's O(r) form
//!
//! ```text
//! c̃_j = c_j + χ_j g_j ρ² / (1 + s_j ρ²),   ρ² = Σ_k ι_k q_k²  (the step's starting q)
//! ```
//!
//! with χ_j the whirl correction's radial share (1 without one).

use super::{Mode, RHO2_MAX};
use crate::Real;

/// ρ² = Σ_k ι_k q_k² over `modes` and `q`, capped at [`RHO2_MAX`] (0 with no ι).
pub(crate) fn rho2(modes: impl Iterator<Item = Mode>, q: &[Real]) -> f64 {
    let rho2: f64 = modes
        .zip(q)
        .map(|(m, &q)| f64::from(m.deformation[0]) * f64::from(q) * f64::from(q))
        .sum();
    rho2.min(RHO2_MAX)
}

/// Mode `m`'s damping at `rho2` with the radial share `share` ∈ [0, 1]: finite and ≥ 0 for
/// any ρ² in [0, [`RHO2_MAX`]]; exactly c when ρ² = 0.
pub(crate) fn damping(m: &Mode, rho2: f64, share: f64) -> Real {
    let [_, g, s] = m.deformation;
    if rho2 > 0.0 {
        let extra = share * f64::from(g) * rho2 / (1.0 + f64::from(s) * rho2);
        (f64::from(m.c) + extra).min(f64::from(Real::MAX)) as Real
    } else {
        m.c
    }
}
