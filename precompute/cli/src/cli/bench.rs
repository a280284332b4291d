//! `deepwarp bench`: flags, the asset file and its provenance, and the report; the timing is
//! [`deepwarp_eval::bench`].

use super::common::{check_output, emit_json};
use anyhow::{Context, Result, bail};
use clap::Args;
use deepwarp_eval::bench::{BenchOptions, bench};
use deepwarp_learn::asset::{Provenance, ProvenanceError};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The `.dwa` asset (from `deepwarp build`; its metadata names the mesh and anchors).
    #[arg(long)]
    pub asset: PathBuf,
    /// Steps timed for each method.
    #[arg(long, default_value_t = 1000)]
    pub steps: usize,
    /// Steps of the asset's own step (`Model::step`, uniform gravity) timed for the tail of
    /// the step time: its median, 99th percentile and their ratio (a step whose cost does not
    /// depend on the data keeps p99 / median near 1 on a quiet machine).
    #[arg(long, default_value_t = 10_000)]
    pub tail_steps: usize,
    /// Time step (s) for both methods.
    #[arg(long, default_value_t = 1.0 / 60.0)]
    pub dt: f64,
    /// Write the result as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn run(a: BenchArgs) -> Result<()> {
    if a.steps < 10 {
        bail!("--steps must be at least 10");
    }
    if a.tail_steps < 100 {
        bail!("--tail-steps must be at least 100 (the 99th percentile needs them)");
    }
    if !(a.dt.is_finite() && a.dt > 0.0) {
        bail!("--dt must be positive and finite, got {}", a.dt);
    }
    if let Some(p) = &a.json {
        check_output(p)?;
    }
    let bytes = std::fs::read(&a.asset).with_context(|| format!("{}", a.asset.display()))?;
    let provenance = Provenance::from_asset(&bytes).map_err(|e| match e {
        ProvenanceError::Missing => anyhow::anyhow!(
            "{}: {e} (rebuild it with `deepwarp build`)",
            a.asset.display()
        ),
        e => anyhow::anyhow!("{}: {e}", a.asset.display()),
    })?;

    let report = bench(
        &bytes,
        &provenance,
        &BenchOptions {
            steps: a.steps,
            tail_steps: a.tail_steps,
            dt: a.dt,
        },
    )
    .with_context(|| format!("{}", a.asset.display()))?;
    emit_json(a.json.as_deref(), &report)
}
