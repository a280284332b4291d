//! `deepwarp quantize`: an f32 network file to i8 or i16, its levels fitted to the training data
//! (`deepwarp_learn::net::fit_rounding`) or rounded to the nearest, without retraining.

use super::common::{check_output, emit_json, write_atomic};
use super::progress::Bars;
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use deepwarp_learn::net::{self, NetFile, RoundingConfig, RoundingFit, WeightKind};
use deepwarp_learn::train::{self, Dataset};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How quantized weights are rounded to their levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Rounding {
    /// Each weight to its nearest level.
    Nearest,
    /// Each weight down or up, whichever keeps the network's corrections closer to the f32
    /// network's on the training data (relative to each correction's size); kept only if it
    /// deviates less on the validation split too.
    Fitted,
}

/// What fitting the levels did: the weighted RMS deviation of the quantized network's δu / |ũ|
/// from the f32 network's, with the nearest and the fitted levels (`train`'s `i8_rounding`,
/// `quantize`'s `fit`).
#[derive(Debug, Serialize)]
pub(super) struct RoundingReport {
    kept: bool,
    changed_weights: usize,
    passes: usize,
    refine_steps: usize,
    train_nearest: f64,
    train_levels: f64,
    train_fitted: f64,
    validation_nearest: f64,
    validation_fitted: f64,
    wall_seconds: f64,
}

impl From<&RoundingFit> for RoundingReport {
    fn from(f: &RoundingFit) -> Self {
        Self {
            kept: f.kept(),
            changed_weights: f.changed,
            passes: f.passes,
            refine_steps: f.refined,
            train_nearest: f.train_nearest,
            train_levels: f.train_levels,
            train_fitted: f.train_fitted,
            validation_nearest: f.validation_nearest,
            validation_fitted: f.validation_fitted,
            wall_seconds: f.wall_seconds,
        }
    }
}

/// The quantized weight kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Weights {
    /// i8 weights, one f32 scale per output channel.
    I8,
    /// i16 weights, one f32 scale per output channel.
    I16,
}

#[derive(Debug, Args)]
pub struct QuantizeArgs {
    /// The f32 network file (as `deepwarp train` writes NET.dwn).
    #[arg(long)]
    pub net: PathBuf,
    /// The quantized weights to write.
    #[arg(long, value_enum, default_value_t = Weights::I8)]
    pub weights: Weights,
    /// How weights are rounded to their levels: `fitted` needs the training data (--data).
    #[arg(long, value_enum, default_value_t = Rounding::Fitted)]
    pub rounding: Rounding,
    /// The network's training data (`deepwarp train-data` folders, as given to `train`);
    /// repeatable. Its train split is fitted on and its validation split decides.
    #[arg(long)]
    pub data: Vec<PathBuf>,
    /// The relative loss's floor C that weighs each sample [default: the network's own
    /// `--relative-loss` from its provenance, else 0.05].
    #[arg(long, value_name = "C")]
    pub relative_loss: Option<f64>,
    /// Most passes of the fit over every weight (it stops earlier when a pass moves none).
    #[arg(long, default_value_t = RoundingConfig::default().passes, value_name = "N")]
    pub passes: usize,
    /// Steps of the refinement of every row's scale and every bias after the levels are
    /// fitted (full-batch Adam on the same deviation); 0 leaves them as the levels' fit ends.
    #[arg(long, default_value_t = RoundingConfig::default().refine, value_name = "N")]
    pub refine: usize,
    /// Start the levels from this network instead of --net (an f32 file of the same shape, e.g.
    /// a quantization-aware tuned one); the fit still follows --net.
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// The quantized network file to write.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Write the result as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// What `deepwarp quantize` reports.
#[derive(Debug, Serialize)]
struct QuantizeReport<'a> {
    net: &'a Path,
    output: &'a Path,
    weights: String,
    rounding: &'static str,
    bytes: usize,
    /// The fit (`--rounding fitted`): whether its levels were kept, and the deviations.
    #[serde(skip_serializing_if = "Option::is_none")]
    fit: Option<RoundingReport>,
    wall_seconds: f64,
}

fn read_f32(path: &Path, flag: &str) -> Result<NetFile> {
    let file = NetFile::read(path).with_context(|| format!("{flag} {}", path.display()))?;
    if file.kind() != WeightKind::F32 {
        bail!(
            "{flag} {}: holds {} weights; quantize starts from an f32 network",
            path.display(),
            file.kind()
        );
    }
    Ok(file)
}

/// The floor the network was trained with, from its provenance.
fn trained_floor(file: &NetFile) -> Option<f64> {
    let meta: serde_json::Value = serde_json::from_slice(&file.metadata).ok()?;
    meta.get("relative_loss")?.as_f64()
}

/// `file`'s provenance with the weight kind (and, as `train` records it, `"KIND_rounding":
/// "fitted"` for fitted levels) of the quantized file.
fn provenance(file: &NetFile, weights: &str, fitted: bool) -> Vec<u8> {
    let Ok(serde_json::Value::Object(mut meta)) = serde_json::from_slice(&file.metadata) else {
        return file.metadata.clone();
    };
    meta.insert("weights".into(), weights.into());
    if fitted {
        meta.insert(format!("{weights}_rounding"), "fitted".into());
    }
    serde_json::to_vec(&meta).unwrap_or_else(|_| file.metadata.clone())
}

pub fn run(a: QuantizeArgs) -> Result<()> {
    let started = Instant::now();
    check_output(&a.output)?;
    if let Some(p) = &a.json {
        check_output(p)?;
    }
    if a.rounding == Rounding::Fitted && a.data.is_empty() {
        bail!(
            "--rounding fitted needs the network's training data (--data DIR); --rounding nearest quantizes without it"
        );
    }
    if let Some(c) = a.relative_loss
        && !(c.is_finite() && c > 0.0)
    {
        bail!("--relative-loss must be a positive number");
    }
    let reference = read_f32(&a.net, "--net")?;
    let source = match &a.from {
        Some(p) => {
            let s = read_f32(p, "--from")?;
            if s.sizes() != reference.sizes() {
                bail!(
                    "--from {}: layer sizes {:?} differ from --net's {:?}",
                    p.display(),
                    s.sizes(),
                    reference.sizes()
                );
            }
            s
        }
        None => reference.clone(),
    };
    let kind = match a.weights {
        Weights::I8 => WeightKind::I8,
        Weights::I16 => WeightKind::I16,
    };
    let (mut file, fit) = match a.rounding {
        Rounding::Nearest => (net::requantize(source.clone(), kind)?, None),
        Rounding::Fitted => {
            let mut train_set = Dataset::load(&a.data, "train")?;
            let mut val_set = Dataset::load(&a.data, "validation")?;
            for set in [&mut train_set, &mut val_set] {
                train::rebase_targets(set, reference.base);
            }
            let cfg = RoundingConfig {
                passes: a.passes,
                refine: a.refine,
                ..RoundingConfig::with_floor(a.relative_loss.or_else(|| trained_floor(&reference)))
            };
            let fit = net::fit_rounding(
                &reference,
                &source,
                kind,
                &train_set,
                &val_set,
                &cfg,
                &Bars::new(),
            )?;
            (fit.best().clone(), Some(RoundingReport::from(&fit)))
        }
    };
    let fitted = fit.as_ref().is_some_and(|f| f.kept);
    file.metadata = provenance(&source, &kind.to_string(), fitted);
    let bytes = file.to_bytes()?;
    write_atomic(&a.output, &bytes)?;
    emit_json(
        a.json.as_deref(),
        &QuantizeReport {
            net: &a.net,
            output: &a.output,
            weights: kind.to_string(),
            rounding: match a.rounding {
                Rounding::Nearest => "nearest",
                Rounding::Fitted => "fitted",
            },
            bytes: bytes.len(),
            fit,
            wall_seconds: started.elapsed().as_secs_f64(),
        },
    )
}
