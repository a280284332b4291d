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
use deepwarp_learn::net::{NetFile, WeightKind};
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
    /// The i8 network of the runtime's i8 rows, e.g. the quantization-aware NET.i8.dwn of
    /// `deepwarp train --qat-epochs` (same material as --net) [default: --net quantized to i8].
    #[arg(long, value_name = "NET_I8")]
    pub net_i8: Option<PathBuf>,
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
    let net_i8 = match &a.net_i8 {
        None => None,
        Some(p) => {
            let f = NetFile::read(p).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
            if f.kind() != WeightKind::I8 {
                bail!(
                    "--net-i8 {}: holds {} weights, not i8",
                    p.display(),
                    f.kind()
                );
            }
            if f.material != net.material {
                bail!(
                    "--net-i8 {}: trained for {:?}, but --net for {:?}",
                    p.display(),
                    f.material,
                    net.material
                );
            }
            Some(f)
        }
    };
    if a.modes.is_none() && net_i8.is_some() {
        bail!("--net-i8 needs --modes (the runtime rows)");
    }
    let truth_model = a.model.build(true)?;
    let lin_model = a.model.body.build_with(MaterialKind::Linear, true)?;
    let case = CompareCase {
        truth_model: &truth_model,
        lin_model: &lin_model,
        loads: &loads,
        net: &net,
        net_path: a.net.clone(),
        net_i8: net_i8.as_ref(),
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
