//! The whirl correction: warping keeps the inertial load in the rest frame, so when the
//! deflection turns about the body's axis the centrifugal load rotated back keeps only a
//! share κ_j of itself. The whirl plane W (the modes with ι > 0) gets back the rest as a
//! stiffness per unit modal mass,
//!
//! ```text
//! k_j = (1 − κ_j) ω² = g / (1 + g) ω²,   g = h_j ρ² / (1 + s_j ρ²),   ρ² = Σ_W ι_k q_k²,
//! ```
//!
//! with ω² the turning rate of q in W at the step's start; and the deformation damping's
//! extra term on W is taken at the radial share χ = (q_W·q̇_W)² / (|q_W|²|q̇_W|²) of the
//! plane's motion (the truth damps a motion across the deflection far less than along it).

use super::{Mode, RHO2_MAX};
use crate::Real;

/// The whirl plane's motion at a step's start.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rates {
    /// The squared turning rate of q's direction in the plane.
    pub omega2: f64,
    /// ρ² = Σ_W ι_k q_k², capped at [`RHO2_MAX`].
    pub rho2: f64,
    /// The radial share ∈ [0, 1]; 1 when q does not turn.
    pub radial: f64,
}

/// The rates from the step's starting `q` and `v` over the whirl plane: ω² = 0 with no plane
/// or when q does not turn, the radial share 1 then. In `f64`, |q_W|²|q̇_W|² − (q_W·q̇_W)²
/// (Lagrange's identity, clamped at 0) is Σ_{j<k} (q_j q̇_k − q_k q̇_j)², exactly 0 when q
/// moves in one mode alone.
pub(crate) fn rates(modes: impl Iterator<Item = Mode>, q: &[Real], v: &[Real]) -> Rates {
    let still = Rates {
        omega2: 0.0,
        rho2: 0.0,
        radial: 1.0,
    };
    let plane = modes.zip(q.iter().zip(v)).filter(|(m, _)| m.whirl[0] > 0.0);
    let (mut qq, mut vv, mut qv, mut rho2) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (m, (&qj, &vj)) in plane {
        let (qj, vj) = (f64::from(qj), f64::from(vj));
        qq += qj * qj;
        vv += vj * vj;
        qv += qj * vj;
        rho2 += f64::from(m.whirl[0]) * qj * qj;
    }
    let turning = (qq * vv - qv * qv).max(0.0);
    if qq == 0.0 || turning == 0.0 {
        return still;
    }
    Rates {
        omega2: turning / (qq * qq),
        rho2: rho2.min(RHO2_MAX),
        // turning ≤ qq vv, and vv > 0 since turning > 0.
        radial: (1.0 - turning / (qq * vv)).clamp(0.0, 1.0),
    }
}

/// The share of the deformation damping's extra term mode `m` gets: the radial share for a
/// mode of the plane, 1 otherwise.
pub(crate) fn radial_share(m: &Mode, rates: &Rates) -> f64 {
    if m.whirl[0] > 0.0 { rates.radial } else { 1.0 }
}

/// Mode `m`'s added stiffness per unit modal mass: (1 − κ) ω² for a mode of the plane, 0
/// otherwise. It is the force −(1 − κ) ω² q taken on the step's end q, so that the plane's
/// modes, with equal λ, turn as one isotropic linear system within the step (Newmark keeps
/// its angular momentum exactly). Finite and ≥ 0: ω² < ∞ for `f32` q, q̇.
pub(crate) fn stiffness(m: &Mode, rates: &Rates) -> f64 {
    let [iota, h, s] = m.whirl;
    if iota > 0.0 && rates.omega2 > 0.0 {
        let g = f64::from(h) * rates.rho2 / (1.0 + f64::from(s) * rates.rho2);
        g / (1.0 + g) * rates.omega2
    } else {
        0.0
    }
}
