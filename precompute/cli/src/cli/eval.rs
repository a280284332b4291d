//! `deepwarp eval --scene FILE [--json OUT] [--report DIR]`: one scene's trajectory with every
//! method ([`deepwarp_eval::trajectory`] runs and scores it). Prints a table of the methods
//! and, with `--report`, the report's path; the full result goes to `--json FILE`.

use super::common::{check_output, write_json};
use super::corrections::{CorrectionArgs, in_flags};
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
    /// The dynamics corrections of `warped_linear` and `deepwarp` (each on by default where
    /// the body's static measurement shows it helps; over the scene's `[corrections]` table).
    #[command(flatten)]
    pub corrections: CorrectionArgs,
    /// Also run `warped_linear` and DeepWarp f32 at every r with no correction, reported as
    /// `NAME_uncorrected` (when any correction is on).
    #[arg(long)]
    pub uncorrected: bool,
    /// Also run DeepWarp f32 at every r without each correction that is on, one at a time,
    /// reported as `deepwarp_no_KEY` (what each correction adds).
    #[arg(long)]
    pub ablations: bool,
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
        corrections: a.corrections.request,
        uncorrected: a.uncorrected,
        ablations: a.ablations,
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
