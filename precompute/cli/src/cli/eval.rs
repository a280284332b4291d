//! `deepwarp eval --scene FILE [--json OUT] [--report DIR]`: one scene's trajectory with every
//! method ([`deepwarp_eval::trajectory`] runs and scores it). Prints a table of the methods
//! and, with `--report`, the report's path; the full result goes to `--json FILE`.

use super::common::{check_output, write_json};
use super::corrections::in_flags;
use super::progress::Bars;
use anyhow::{Result, bail};
use clap::Args;
use deepwarp_eval::scene::Scene;
use deepwarp_eval::trajectory::{EvalJson, EvalOptions, evaluate};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The scene file (TOML; see `deepwarp_eval::scene` for the schema).
    #[arg(long)]
    pub scene: PathBuf,
    /// Write the result as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write report.md, error_vs_time.svg and trajectory.svg into this folder (created).
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Also write .vtu frames (every method's displacement as a point field) every K steps
    /// into the report folder's `frames/`.
    #[arg(long)]
    pub frames: Option<usize>,
    /// Evaluate only the first N steps of the scene (a quick look; the report says so).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Also fit one factor on the scene's Rayleigh coefficients so that DeepWarp's (f32, largest
    /// r) probe decay matches the truth's, and report that run as `deepwarp_damping_matched`
    /// (linear damping dissipates differently from the nonlinear reference).
    #[arg(long)]
    pub calibrate_damping: bool,
    /// Also run the modal methods at the largest r — linear modal, both baselines and DeepWarp
    /// f32 — with the scene's Rayleigh coefficients times this factor, reported as
    /// `NAME_damping_scaled`: a factor fitted on another scene (`--calibrate-damping` there),
    /// checked on this one.
    #[arg(long)]
    pub damping_scale: Option<f64>,
    /// Also run the modal methods at every r — linear modal, both baselines and DeepWarp
    /// f32 — with the runtime's deformation damping (the scene's own Rayleigh coefficients; the
    /// extra stiffness-proportional damping of deformed poses, measured on the truth's static
    /// equilibria along the MODES lowest modes, default 6), reported as
    /// `NAME_deformation_damping`.
    #[arg(long, value_name = "MODES", num_args = 0..=1, default_missing_value = "6")]
    pub deformation_damping: Option<usize>,
    /// Also run stiffness-warped linear and DeepWarp f32 at every r with the runtime's
    /// period correction (a modal mass per mode giving warping the nonlinear body's period
    /// about a loaded equilibrium, measured on both's static equilibria along the MODES lowest
    /// modes, default 2), reported as `NAME_period_corrected`; with --deformation-damping the
    /// runs have both, reported as `NAME_deformation_damping_period_corrected`.
    #[arg(long, value_name = "MODES", num_args = 0..=1, default_missing_value = "2")]
    pub period_correction: Option<usize>,
    /// Also run stiffness-warped linear and DeepWarp f32 at every r with the runtime's
    /// whirl correction (a deflection turning about the body's axis keeps only the share of
    /// its centrifugal load that rotating it back leaves, measured at warping's static
    /// equilibria along the MODES lowest modes, default 2), together with whichever of
    /// --deformation-damping and --period-correction are given: reported as
    /// `NAME_whirl_corrected`, `NAME_deformation_damping_whirl_corrected`,
    /// `NAME_period_corrected_whirl_corrected` or
    /// `NAME_deformation_damping_period_corrected_whirl_corrected`.
    #[arg(long, value_name = "MODES", num_args = 0..=1, default_missing_value = "2")]
    pub whirl_correction: Option<usize>,
}

/// The methods as a plain-text table: method, r, weights, relative error, ms per step and
/// speed-up over the truth.
fn table(e: &EvalJson) -> String {
    let rows: Vec<[String; 6]> = e
        .methods
        .iter()
        .map(|m| {
            [
                m.name.clone(),
                m.modes.map_or_else(|| "full".into(), |r| r.to_string()),
                m.quant.unwrap_or("-").to_string(),
                format!("{:.4}", m.relative_error),
                format!("{:.4}", m.ms_per_step),
                format!("{:.0}x", m.speedup_vs_truth),
            ]
        })
        .collect();
    let head = ["method", "r", "weights", "error", "ms/step", "speed-up"];
    let mut width = head.map(str::len);
    for r in &rows {
        for (w, c) in width.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |cells: &[String]| {
        let mut l = String::new();
        for (k, (c, w)) in cells.iter().zip(width).enumerate() {
            // Names left-aligned, numbers right-aligned.
            if k == 0 {
                l.push_str(&format!("{c:<w$}"));
            } else {
                l.push_str(&format!("  {c:>w$}"));
            }
        }
        l.trim_end().to_string() + "\n"
    };
    let mut out = line(&head.map(String::from));
    for r in &rows {
        out.push_str(&line(r));
    }
    out
}

pub fn run(a: EvalArgs) -> Result<()> {
    if let Some(p) = &a.json {
        check_output(p)?;
    }
    if let Some(d) = &a.report {
        check_output(&d.join("report.md")).or_else(|_| {
            // The report folder itself may be new; its parent must exist.
            check_output(d)
        })?;
    }
    let opts = EvalOptions {
        steps: a.steps,
        frames: a.frames,
        calibrate_damping: a.calibrate_damping,
        damping_scale: a.damping_scale,
        deformation_damping: a.deformation_damping,
        period_correction: a.period_correction,
        whirl_correction: a.whirl_correction,
    };
    opts.validate()?;
    if a.frames.is_some() && a.report.is_none() {
        bail!("--frames needs --report DIR (frames go to DIR/frames)");
    }
    let scene = Scene::read(&a.scene)?;
    let eval = evaluate(scene, &opts, &Bars::new()).map_err(in_flags)?;
    let out = eval.to_json();
    if let Some(dir) = &a.report {
        let command = format!(
            "deepwarp eval --scene {} --report {}",
            a.scene.display(),
            dir.display()
        );
        eval.write_report(dir, &command)?;
    }
    if let Some(p) = &a.json {
        write_json(p, &serde_json::to_value(&out)?)?;
    }
    print!("{}", table(&out));
    if let Some(dir) = &a.report {
        println!("report: {}", dir.join("report.md").display());
    }
    if let Some(p) = &a.json {
        println!("json: {}", p.display());
    }
    if !eval.truth_converged {
        bail!(
            "the nonlinear truth stopped after {} of {} steps; errors cover those steps",
            eval.steps_done,
            eval.steps()
        );
    }
    Ok(())
}
