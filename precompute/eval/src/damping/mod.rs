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
//! saturating form ([`fit()`], `fit.rs`); [`Corrections`] checks that a body can have the ones
//! asked for ([`CorrectionError`], `error.rs`) and measures them. Derivations and measurements:
//! `docs/dynamics.md`.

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
pub use period::{Stiffnesses, check_period, period_coefficients};
pub use stiffness::{cross_stiffness, tangent_stiffness};
pub use whirl::{Whirl, WhirlFit, WhirlShares, check_whirl, whirl, whirl_axis, whirl_coefficients};

use deepwarp_fem::fem::Model;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::progress::Progress;
use deepwarp_learn::asset::ModelModes;
use deepwarp_learn::features::StaticNodeData;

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
    /// [`CorrectionError`] naming what is missing.
    pub fn check(
        &self,
        material: MaterialKind,
        beta: f64,
        warping: bool,
    ) -> Result<(), CorrectionError> {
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
    /// As [`coefficients`] and [`whirl_coefficients`].
    pub fn measure(
        &self,
        truth: &Model,
        lin: &Model,
        modes: &ModelModes,
        data: &StaticNodeData,
        beta: f64,
        progress: &dyn Progress,
    ) -> Result<Measured, CorrectionError> {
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
