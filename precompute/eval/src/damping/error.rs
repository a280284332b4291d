//! Why a body cannot have one of the dynamics corrections, named by the setting it lacks (a
//! nonlinear material, stiffness-proportional damping, warping, enough modes, a whirl axis)
//! so that each front end can say it in its own terms: `deepwarp`'s flags, a scene's keys.
//!
//! ```text
//! deformation damping: nonlinear material, Rayleigh β > 0,  ≥ 1 mode
//! period correction:   nonlinear material, warping,         ≥ 1 mode
//! whirl correction:    nonlinear material, warping,         ≥ 2 modes, a whirl axis
//! ```

/// The dynamics corrections, with what messages call them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Correction {
    /// The deformation damping ([`crate::damping::coefficients`]).
    DeformationDamping,
    /// The period correction ([`crate::damping::period_coefficients`]).
    PeriodCorrection,
    /// The whirl correction ([`crate::damping::whirl_coefficients`]).
    WhirlCorrection,
}

impl Correction {
    /// Its name in a sentence ("the period correction").
    pub fn name(self) -> &'static str {
        match self {
            Correction::DeformationDamping => "the deformation damping",
            Correction::PeriodCorrection => "the period correction",
            Correction::WhirlCorrection => "the whirl correction",
        }
    }

    /// The fewest modes it can be measured on, and that count as a message says it: a whirl
    /// needs a plane to turn in.
    pub fn least_modes(self) -> (usize, &'static str) {
        match self {
            Correction::DeformationDamping | Correction::PeriodCorrection => (1, "1 mode"),
            Correction::WhirlCorrection => (2, "2 modes (the plane a whirl turns in)"),
        }
    }

    /// What it corrects, as a message says it.
    pub fn corrects(self) -> &'static str {
        match self {
            Correction::DeformationDamping => "the damping of deformed poses",
            Correction::PeriodCorrection => "stiffness warping's period",
            Correction::WhirlCorrection => "stiffness warping's inertia",
        }
    }
}

/// What keeps a body from having a correction ([`crate::damping::Corrections::check`], and
/// the measurements themselves).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CorrectionError {
    /// Fewer modes to measure than [`Correction::least_modes`].
    #[error("{} must measure at least {}", .0.name(), .0.least_modes().1)]
    TooFewModes(Correction),
    /// A linear material, which has no nonlinear behaviour to correct.
    #[error("{} needs a nonlinear material (a linear body has none)", .0.name())]
    LinearMaterial(Correction),
    /// The deformation damping without a stiffness-proportional Rayleigh coefficient B > 0,
    /// the part it scales.
    #[error(
        "the deformation damping scales the stiffness-proportional damping: it needs Rayleigh damping with B > 0"
    )]
    NoStiffnessDamping,
    /// The deformation damping measured with a stiffness-proportional Rayleigh coefficient
    /// that is negative or not finite.
    #[error("deformation damping needs β ≥ 0 (got {0})")]
    InvalidBeta(f64),
    /// A correction of stiffness warping on a body stepped without it.
    #[error("{} corrects {}: it needs warping", .0.name(), .0.corrects())]
    NoWarping(Correction),
    /// The whirl correction on a body with no fully anchored node, or whose anchors' centroid
    /// is its mass centroid: no axis to whirl about ([`crate::damping::whirl_axis`]).
    #[error(
        "the whirl correction needs fully anchored nodes whose centroid lies off the body's mass centroid (a whirl turns about the line between them)"
    )]
    NoWhirlAxis,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The library's messages name settings; a flag is the front end's word for one.
    #[test]
    fn messages_name_the_setting_not_a_flag() {
        let all = [
            Correction::DeformationDamping,
            Correction::PeriodCorrection,
            Correction::WhirlCorrection,
        ];
        let mut errors = vec![
            CorrectionError::NoStiffnessDamping,
            CorrectionError::InvalidBeta(-1.0),
            CorrectionError::NoWhirlAxis,
        ];
        for c in all {
            errors.extend([
                CorrectionError::TooFewModes(c),
                CorrectionError::LinearMaterial(c),
                CorrectionError::NoWarping(c),
            ]);
        }
        for e in errors {
            let m = e.to_string();
            assert!(!m.contains("--"), "{m}");
        }
    }
}
