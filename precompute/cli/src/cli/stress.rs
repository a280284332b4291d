//! `deepwarp stress`: the no_std runtime on stiff and extreme cases — stiffness up to 10⁹,
//! ν = 0.49, dt = 1 s and 10⁻⁵ s, loads far beyond the network's training range, zero load,
//! 10⁶ steps — and, with `--host`, the host's nonlinear solver (Newton + Wolfe, backward
//! Euler / Newmark) on the same cases. [`deepwarp_eval::stability`] defines and runs the
//! cases (how the stiff and ν = 0.49 variants are made, what the reference load is); this
//! file parses the flags and writes the report.
//!
//! A case that fails writes the JSON report all the same, then the command exits non-zero
//! with one line naming the first failed case. Bad input (asset, flags) writes nothing.

use super::common::{check_output, emit_json};
use super::progress::Bars;
use anyhow::{Context, Result, bail};
use clap::Args;
use deepwarp_eval::stability::{self, StressOptions};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct StressArgs {
    /// The `.dwa` asset (from `deepwarp build`; its metadata gives k, ν, damping and mesh).
    #[arg(long)]
    pub asset: PathBuf,
    /// Steps of the long cases [default: 1000000; 5000 with --quick].
    #[arg(long)]
    pub steps: Option<usize>,
    /// Steps of every other case [default: 2000; 200 with --quick].
    #[arg(long)]
    pub case_steps: Option<usize>,
    /// CI size: shorter runs (see --steps, --case-steps, --host-steps).
    #[arg(long)]
    pub quick: bool,
    /// Also run the host's nonlinear solver on the stiff and extreme cases.
    #[arg(long)]
    pub host: bool,
    /// Time steps of each host dynamic case [default: 20; 3 with --quick].
    #[arg(long)]
    pub host_steps: Option<usize>,
    /// The host section solves the asset's mesh if it has at most this many nodes, else a
    /// generated 6 × 1 × 1 beam (12 × 2 × 2 cells) with the same constants.
    #[arg(long, default_value_t = 5000)]
    pub host_max_nodes: usize,
    /// In the long cases, evaluate the network every N-th step (ũ alone otherwise; the modal
    /// state does not depend on the correction).
    #[arg(long, default_value_t = 100)]
    pub sample_every: usize,
    /// Write the report as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn run(a: StressArgs) -> Result<()> {
    let opts = StressOptions {
        steps: a.steps.unwrap_or(if a.quick { 5000 } else { 1_000_000 }),
        case_steps: a.case_steps.unwrap_or(if a.quick { 200 } else { 2000 }),
        host: a.host.then(|| {
            let steps = a.host_steps.unwrap_or(if a.quick { 3 } else { 20 });
            (steps, a.host_max_nodes)
        }),
        sample_every: a.sample_every,
    };
    if a.host_steps == Some(0) {
        bail!("--steps, --case-steps and --host-steps must be at least 1");
    }
    opts.validate()?;
    if let Some(p) = &a.json {
        check_output(p)?;
    }
    let bytes = std::fs::read(&a.asset).with_context(|| format!("{}", a.asset.display()))?;
    let report = stability::run(&bytes, a.asset.display().to_string(), &opts, &Bars::new())
        .with_context(|| format!("{}", a.asset.display()))?;
    emit_json(a.json.as_deref(), &serde_json::to_value(&report)?)?;
    if let Some((name, why)) = report.first_failure() {
        bail!("stress case '{name}' failed: {why}");
    }
    if let Some(name) = report.host_non_finite() {
        bail!("host case '{name}' produced non-finite displacements");
    }
    Ok(())
}
