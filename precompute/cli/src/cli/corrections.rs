//! The dynamics corrections' flags of `build` and `eval`, made from the one list
//! ([`deepwarp_eval::corrections::LIST`]): `--no-corrections` (every one off but those its
//! own flag turns on), and per correction `--FLAG [MODES]` (on, measured on MODES modes,
//! whether or not it helps) and `--no-FLAG` (off).
//! Without any, each correction is on where the body's static measurement shows it helps.
//! The library says what a body lacks by its setting ([`CorrectionError`]); here it is said by
//! the flags that change it.

use clap::parser::ValueSource;
use clap::{Arg, ArgAction, ArgMatches, Args, Command, FromArgMatches};
use deepwarp_eval::EvalError;
use deepwarp_eval::corrections::{LIST, Request, Setting, entry};
use deepwarp_eval::damping::{Correction, CorrectionError};

/// The flag that turns every correction off.
const NO_CORRECTIONS: &str = "no-corrections";

/// How the flags ask for each correction.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CorrectionArgs {
    /// The settings, in the list's order.
    pub request: Request,
}

impl FromArgMatches for CorrectionArgs {
    fn from_arg_matches(m: &ArgMatches) -> Result<Self, clap::Error> {
        let mut out = Self::default();
        out.update_from_arg_matches(m)?;
        Ok(out)
    }

    fn update_from_arg_matches(&mut self, m: &ArgMatches) -> Result<(), clap::Error> {
        let all_off = m.get_flag(NO_CORRECTIONS);
        for e in &LIST {
            let given = m.value_source(e.flag) == Some(ValueSource::CommandLine);
            let setting = if given {
                let modes = m.get_one::<usize>(e.flag).copied();
                Setting::On(modes.unwrap_or(e.default_modes))
            } else if all_off || m.get_flag(e.no_flag) {
                Setting::Off
            } else {
                Setting::Auto
            };
            self.request = self.request.with(e.correction, setting);
        }
        Ok(())
    }
}

impl Args for CorrectionArgs {
    fn augment_args(cmd: Command) -> Command {
        let mut cmd = cmd.arg(
            Arg::new(NO_CORRECTIONS)
                .long(NO_CORRECTIONS)
                .action(ArgAction::SetTrue)
                .help("Step with none of the dynamics corrections but those turned on by their own flag (each is on by default where the body's static measurement shows it helps)"),
        );
        for e in &LIST {
            cmd = cmd
                .arg(
                    Arg::new(e.flag)
                        .long(e.flag)
                        .value_name("MODES")
                        .num_args(0..=1)
                        .value_parser(clap::value_parser!(usize))
                        .help(format!(
                            "Turn {} on, measured on the MODES lowest modes [default: {}], even where it does not help: {}",
                            e.correction.name(),
                            e.default_modes,
                            e.about
                        )),
                )
                .arg(
                    Arg::new(e.no_flag)
                        .long(e.no_flag)
                        .action(ArgAction::SetTrue)
                        .conflicts_with(e.flag)
                        .help(format!(
                            "Leave {} out (on by default where it helps)",
                            e.correction.name()
                        )),
                );
        }
        cmd
    }

    fn augment_args_for_update(cmd: Command) -> Command {
        Self::augment_args(cmd)
    }
}

/// The flag that turns `c` on.
fn flag(c: Correction) -> String {
    format!("--{}", entry(c).flag)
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
    use clap::Parser;

    #[derive(Parser, Debug)]
    struct Cli {
        #[command(flatten)]
        corrections: CorrectionArgs,
    }

    fn parse(args: &[&str]) -> Result<Request, clap::Error> {
        let mut all = vec!["cli"];
        all.extend_from_slice(args);
        Cli::try_parse_from(all).map(|c| c.corrections.request)
    }

    /// No flag: every correction automatic; `--FLAG [MODES]` forces one on (the entry's
    /// default modes without MODES), `--no-FLAG` one off, `--no-corrections` every one.
    #[test]
    fn the_flags_come_from_the_list() {
        use Correction::*;
        assert_eq!(parse(&[]).unwrap(), Request::default());
        let r = parse(&["--period-correction", "--whirl-correction", "3"]).unwrap();
        assert_eq!(r.get(PeriodCorrection), Setting::On(2));
        assert_eq!(r.get(WhirlCorrection), Setting::On(3));
        assert_eq!(r.get(DeformationDamping), Setting::Auto);
        let r = parse(&["--no-deformation-damping"]).unwrap();
        assert_eq!(r, Request::default().with(DeformationDamping, Setting::Off));
        assert_eq!(parse(&["--no-corrections"]).unwrap(), Request::none());
        let only = parse(&["--no-corrections", "--whirl-correction"]).unwrap();
        assert_eq!(only, Request::none().with(WhirlCorrection, Setting::On(2)));
        for bad in [
            &["--period-correction", "--no-period-correction"][..],
            &["--deformation-damping", "x"],
        ] {
            assert!(parse(bad).is_err(), "{bad:?}");
        }
    }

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
