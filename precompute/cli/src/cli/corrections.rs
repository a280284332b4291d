//! The dynamics corrections' flags (`--deformation-damping`, `--period-correction`,
//! `--whirl-correction`, of `build` and `eval`): the library says what a body lacks by its
//! setting ([`CorrectionError`]); here it is said by the flags that change it.

use deepwarp_eval::EvalError;
use deepwarp_eval::damping::{Correction, CorrectionError};

/// The flag that asks for `c`.
fn flag(c: Correction) -> &'static str {
    match c {
        Correction::DeformationDamping => "--deformation-damping",
        Correction::PeriodCorrection => "--period-correction",
        Correction::WhirlCorrection => "--whirl-correction",
    }
}

/// `e` as a one-line message naming the flags.
pub(super) fn refusal_in_flags(e: CorrectionError) -> anyhow::Error {
    let message = match e {
        CorrectionError::TooFewModes(c) => {
            format!("{} must measure at least {}", flag(c), c.least_modes().1)
        }
        CorrectionError::LinearMaterial(c) => format!(
            "{} needs a nonlinear --material (a linear body has none)",
            flag(c)
        ),
        CorrectionError::NoStiffnessDamping => format!(
            "{} scales the stiffness-proportional damping: give Rayleigh A,B with B > 0",
            flag(Correction::DeformationDamping)
        ),
        CorrectionError::NoWarping(c) => {
            format!("{} corrects {}: add --warping", flag(c), c.corrects())
        }
        CorrectionError::NoWhirlAxis => format!(
            "{} needs fully anchored nodes whose centroid lies off the body's mass centroid (a whirl turns about the line between them)",
            flag(Correction::WhirlCorrection)
        ),
        // The rest (a measurement's own refusals, and any added later) keep the library's words.
        _ => e.to_string(),
    };
    anyhow::anyhow!(message)
}

/// `e`, with a correction's refusal worded by [`refusal_in_flags`] and anything else as it is.
pub(super) fn in_flags(e: EvalError) -> anyhow::Error {
    match e {
        EvalError::Correction(c) => refusal_in_flags(c),
        e => e.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each refusal names the flag that asks for the correction and, where a setting is
    /// missing, the flag that gives it.
    #[test]
    fn refusals_name_the_flags() {
        use Correction::*;
        for (e, want) in [
            (
                CorrectionError::TooFewModes(DeformationDamping),
                "--deformation-damping must measure at least 1 mode",
            ),
            (
                CorrectionError::TooFewModes(WhirlCorrection),
                "--whirl-correction must measure at least 2 modes (the plane a whirl turns in)",
            ),
            (
                CorrectionError::LinearMaterial(PeriodCorrection),
                "--period-correction needs a nonlinear --material (a linear body has none)",
            ),
            (
                CorrectionError::NoStiffnessDamping,
                "--deformation-damping scales the stiffness-proportional damping: give Rayleigh A,B with B > 0",
            ),
            (
                CorrectionError::NoWarping(PeriodCorrection),
                "--period-correction corrects stiffness warping's period: add --warping",
            ),
            (
                CorrectionError::NoWarping(WhirlCorrection),
                "--whirl-correction corrects stiffness warping's inertia: add --warping",
            ),
        ] {
            assert_eq!(refusal_in_flags(e).to_string(), want);
            assert_eq!(in_flags(EvalError::Correction(e)).to_string(), want);
        }
        let other = EvalError::Invalid("--steps must be at least 1".into());
        assert_eq!(in_flags(other).to_string(), "--steps must be at least 1");
    }
}
