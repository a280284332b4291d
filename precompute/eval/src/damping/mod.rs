//! The dynamics corrections of a nonlinear body: what its truth does that the linear modes
//! and stiffness warping miss, measured on the truth's own static equilibria and fitted to the
//! O(r) terms the runtime adds to its modal equation,
//!
//! ```text
//! μ_j q̈_j + (c_j + d_j) q̇_j + (λ_j + (1 − κ_j) ω²) q_j = f_j
//! ```
//!
//! - d_j = g_j ρ² / (1 + s_j ρ²), the deformation damping (`deformation.rs`, [`coefficients`]):
//!   the extra stiffness-proportional damping of a deformed pose;
//! - μ_j = 1 + h_j ρ_f² / (1 + s_j ρ_f²), the period correction (`period.rs`,
//!   [`period_coefficients`]): a modal mass that gives warping the truth's period about a
//!   loaded equilibrium, fitted to both's stiffness there (`stiffness.rs`,
//!   [`tangent_stiffness`]);
//! - κ_j, the whirl correction (`whirl.rs`, [`whirl_coefficients`]): the share of a whirl's
//!   centrifugal load ω² q that rotating it back to the rest frame leaves.
//!
//! Each is measured at the amplitudes of [`AMPLITUDES`] (`measure.rs`) and fitted with one
//! saturating form ([`fit()`], `fit.rs`); each one's `check` says whether a body can have it
//! ([`CorrectionError`], `error.rs`). [`crate::corrections`] lists them for the front ends and
//! decides which a run gets. Derivations and measurements: `docs/dynamics.md`.

mod deformation;
mod error;
mod fit;
mod measure;
mod period;
mod stiffness;
mod whirl;

pub use deformation::{ModeRatios, check, coefficients, cross_ratios, mode_ratios};
pub use error::{Correction, CorrectionError};
pub use fit::fit;
pub use measure::{AMPLITUDES, RANGE_IN_RADII};
pub use period::{Stiffnesses, check_period, period_coefficients, period_ratios};
pub use stiffness::{cross_stiffness, tangent_stiffness};
pub use whirl::{
    Whirl, WhirlFit, WhirlShares, check_whirl, whirl, whirl_axis, whirl_coefficients, whirl_ratios,
};

#[cfg(test)]
pub(crate) use measure::fixtures as measure_fixtures;
