//! `deepwarp compare`: one quasi-static case, every method side by side against the nonlinear
//! truth. [`deepwarp_eval::compare`] solves and scores it (the methods, the error figures and
//! the times are described there); this file parses the flags and writes the result.

use super::common::{ModelArgs, check_output, emit_json};
use super::progress::Bars;
use anyhow::{Result, bail};
use clap::Args;
use deepwarp_eval::compare::{CompareCase, compare};
use deepwarp_fem::load::Load;
use deepwarp_fem::material::MaterialKind;
use deepwarp_learn::net::NetFile;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Load: gravity:GX,GY,GZ or nodes:REGION:FX,FY,FZ. Repeatable; loads add up.
    #[arg(long, required = true, allow_hyphen_values = true)]
    pub load: Vec<String>,
    /// The trained network (.dwn) for the scene's material.
    #[arg(long)]
    pub net: PathBuf,
    /// Also evaluate the r-mode linear and DeepWarp variants.
    #[arg(long)]
    pub modes: Option<usize>,
    /// Load increments of the nonlinear truth solve.
    #[arg(long, default_value_t = 10)]
    pub load_steps: usize,
    /// Write the result as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn run(a: CompareArgs) -> Result<()> {
    let loads: Vec<Load> = a.load.iter().map(|s| s.parse()).collect::<Result<_, _>>()?;
    let kind = a.model.kind()?;
    if kind == MaterialKind::Linear {
        bail!(
            "--material linear: the truth would be the linear solution itself; choose a nonlinear law"
        );
    }
    if a.modes == Some(0) {
        bail!("--modes must be at least 1");
    }
    if let Some(p) = &a.json {
        check_output(p)?;
    }
    let net = NetFile::read(&a.net).map_err(|e| anyhow::anyhow!("{}: {e}", a.net.display()))?;
    let truth_model = a.model.build(true)?;
    let lin_model = a.model.body.build_with(MaterialKind::Linear, true)?;
    let case = CompareCase {
        truth_model: &truth_model,
        lin_model: &lin_model,
        loads: &loads,
        net: &net,
        net_path: a.net.clone(),
        poisson: a.model.body.poisson,
        modes: a.modes,
        load_steps: a.load_steps,
    };
    let out = compare(&case, &Bars::new())?;
    emit_json(a.json.as_deref(), &serde_json::to_value(&out)?)?;
    if !out.truth_converged {
        bail!(
            "the nonlinear truth did not converge (see --load-steps); errors are against an unconverged state"
        );
    }
    Ok(())
}
