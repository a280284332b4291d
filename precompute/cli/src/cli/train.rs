//! `deepwarp train`: one small MLP per material on a `train-data` folder (paper §5, ARCHITECTURE.md
//! step 8), its training curve, and the f32 / i16 / i8 network files the runtime loads.

use super::common::{check_output, emit_json, write_atomic};
use super::progress::Bars;
use super::quantize::{Rounding, RoundingReport};
use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use deepwarp_fem::material::MaterialKind;
use deepwarp_learn::net::{self, CorrectionBase, I8Tuning, Provenance, RoundingConfig, WeightKind};
use deepwarp_learn::train::{self, Dataset, Mlp, SetError, TrainConfig};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What the network's correction is added to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Base {
    /// The linear displacement ũ (the paper's).
    Linear,
    /// Modal warping's W_MW(w) ũ (paper eq. 4): where the guard saturates the correction, modal
    /// warping's answer stands instead of linear's.
    ModalWarping,
}

/// Weight storage of the written network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Quantize {
    /// f32 weights (the reference).
    F32,
    /// i16 weights, one f32 scale per output channel.
    I16,
    /// i8 weights, one f32 scale per output channel.
    I8,
}

#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Folder written by `deepwarp train-data` ({train,validation,test}_{features,targets}.npy).
    /// Repeatable: the folders' samples are trained on together (bodies of several shapes or
    /// anchorings in one network), each split joined across them.
    #[arg(long, required = true)]
    pub data: Vec<PathBuf>,
    /// Material the data was registered with: corotational, stvk or neo-hookean.
    #[arg(long)]
    pub material: String,
    /// Hidden layer widths, e.g. "16,16" (default: 16,16; StVK 16,16,16).
    #[arg(long)]
    pub hidden: Option<String>,
    /// Training epochs.
    #[arg(long, default_value_t = 10)]
    pub epochs: usize,
    /// Seed for the initial weights and the shuffles.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Let Adam's learning rate fall from 1e-3 to this value along a half cosine over the run
    /// [default: constant 1e-3].
    #[arg(long)]
    pub final_lr: Option<f64>,
    /// Weight each sample's squared error by C² / (|y|² + C²), y = δu / |ũ| its relative
    /// target: errors count relative to the correction's size above C (small loads fitted as
    /// closely, relatively, as large ones) [default: every sample weighs 1].
    #[arg(long, value_name = "C")]
    pub relative_loss: Option<f64>,
    /// What the correction is added to: the data's targets are re-targeted to it (the data
    /// itself is the same) and the file says which, for the runtime.
    #[arg(long, value_enum, default_value_t = Base::Linear)]
    pub base: Base,
    /// Quantization-aware tuning of the i8 network: this many more epochs whose forward pass
    /// runs on the i8 weights (the gradient applied to the f32 ones), from the trained f32
    /// network. The tuned network is kept only if its error on the validation split is below
    /// that of the f32 network quantized as it is (the JSON's `qat_kept`); with fitted levels
    /// it is then one of the fit's two starts (--i8-rounding). The f32 and
    /// i16 files are unaffected; not with --quantize f32 or i16 [default: 0, the i8 file is the
    /// f32 network quantized].
    #[arg(long, default_value_t = 0, value_name = "EPOCHS")]
    pub qat_epochs: usize,
    /// Adam's learning rate of the quantization-aware tuning (constant).
    #[arg(long, default_value_t = 1e-4, value_name = "LR")]
    pub qat_lr: f64,
    /// How the i8 file's weights are rounded (after any --qat-epochs tuning). Fitted levels
    /// start from the tuned network where the tuning was kept and from the f32 one, and the
    /// start whose file deviates less from the f32 network on the validation split is kept.
    #[arg(long, value_enum, default_value_t = Rounding::Fitted)]
    pub i8_rounding: Rounding,
    /// The floor C of the fitted levels' sample weights C² / (|y|² + C²): a lower one weighs
    /// the small corrections more [default: --relative-loss, else 0.05].
    #[arg(long, value_name = "C")]
    pub i8_relative_loss: Option<f64>,
    /// Steps of the refinement of the fitted i8 file's scales and biases after its levels
    /// (full-batch Adam on the same deviation); 0 leaves them as the levels' fit ends
    /// [default: 300].
    #[arg(long, value_name = "N")]
    pub i8_refine: Option<usize>,
    /// Output network. Without --quantize, NET.dwn holds f32 weights and NET.i16.dwn,
    /// NET.i8.dwn the quantized variants beside it.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Write only this weight kind, to the output path.
    #[arg(long, value_enum)]
    pub quantize: Option<Quantize>,
    /// Training and validation error per epoch, as an SVG plot.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write the result as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// The sibling path `NET.<tag>.dwn` of `NET.dwn`.
fn variant_path(output: &Path, tag: &str) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "net".into());
    output.with_file_name(format!("{stem}.{tag}.dwn"))
}

/// The three splits' errors.
#[derive(Debug, Serialize)]
struct ErrorsReport {
    train: SetError,
    validation: SetError,
    test: SetError,
}

/// One written network file.
#[derive(Debug, Serialize)]
struct FileReport<'a> {
    path: &'a Path,
    bytes: usize,
    weights: &'a str,
}

/// What `deepwarp train` reports (`--json`).
#[derive(Debug, Serialize)]
struct TrainReport<'a> {
    train_error: f64,
    validation_error: f64,
    test_error: f64,
    test_error_by_weights: BTreeMap<&'a str, f64>,
    errors: ErrorsReport,
    epochs: usize,
    hidden: &'a [usize],
    history: &'a [train::EpochRecord],
    /// `--qat-epochs` (0: none) and the tuning's per-epoch errors of the i8 network.
    qat_epochs: usize,
    qat_history: &'a [train::EpochRecord],
    /// The i8 network's relative validation error quantized as it is and tuned (with
    /// `--qat-epochs`), and whether the tuned one was written.
    #[serde(skip_serializing_if = "Option::is_none")]
    qat_validation: Option<QatValidation>,
    qat_kept: bool,
    /// The fitted rounding of the i8 weights (`--i8-rounding fitted` with an i8 file).
    #[serde(skip_serializing_if = "Option::is_none")]
    i8_rounding: Option<TrainRounding>,
    train_samples: usize,
    files: Vec<FileReport<'a>>,
    wall_seconds: f64,
}

/// The i8 fit as `train` reports it: the fit, its start and floor, and the other start's
/// validation deviation where there were two.
#[derive(Debug, Serialize)]
struct TrainRounding {
    #[serde(flatten)]
    fit: RoundingReport,
    start: &'static str,
    relative_loss: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    other_start_validation: Option<f64>,
}

/// The i8 network's validation error without and with quantization-aware tuning.
#[derive(Debug, Serialize)]
struct QatValidation {
    quantized: f64,
    tuned: f64,
}

pub fn run(a: TrainArgs) -> Result<()> {
    let started = Instant::now();
    let kind: MaterialKind = a.material.parse()?;
    let Some(tag) = net::material_tag(kind) else {
        bail!("--material linear needs no network (choose corotational, stvk or neo-hookean)");
    };
    let mut cfg = TrainConfig::for_material(kind);
    if let Some(h) = &a.hidden {
        cfg.hidden = h
            .split(',')
            .map(|w| w.trim().parse::<usize>())
            .collect::<Result<_, _>>()
            .map_err(|_| anyhow::anyhow!("--hidden '{h}': expected comma-separated widths"))?;
    }
    if a.epochs == 0 {
        bail!("--epochs must be at least 1");
    }
    cfg.epochs = a.epochs;
    cfg.seed = a.seed;
    cfg.final_learning_rate = a.final_lr;
    cfg.relative_floor = a.relative_loss;
    if a.qat_epochs > 0 && matches!(a.quantize, Some(Quantize::F32 | Quantize::I16)) {
        bail!("--qat-epochs tunes the i8 network, but --quantize writes only another kind");
    }
    if !(a.qat_lr.is_finite() && a.qat_lr > 0.0) {
        bail!("--qat-lr must be a positive number");
    }
    if let Some(c) = a.i8_relative_loss
        && !(c.is_finite() && c > 0.0)
    {
        bail!("--i8-relative-loss must be a positive number, got {c}");
    }
    let fits_i8 = a.i8_rounding == Rounding::Fitted
        && !matches!(a.quantize, Some(Quantize::F32 | Quantize::I16));
    for (given, flag, what) in [
        (
            a.i8_relative_loss.is_some(),
            "--i8-relative-loss",
            "the floor",
        ),
        (a.i8_refine.is_some(), "--i8-refine", "the refinement"),
    ] {
        if given && !fits_i8 {
            bail!("{flag} sets {what} of fitted i8 levels, but none are fitted");
        }
    }
    for p in [Some(&a.output), a.plot.as_ref(), a.json.as_ref()]
        .into_iter()
        .flatten()
    {
        check_output(p)?;
    }
    let base = match a.base {
        Base::Linear => CorrectionBase::Linear,
        Base::ModalWarping => CorrectionBase::ModalWarping,
    };
    let mut train_set = Dataset::load(&a.data, "train")?;
    let mut val_set = Dataset::load(&a.data, "validation")?;
    let mut test_set = Dataset::load(&a.data, "test")?;
    for set in [&mut train_set, &mut val_set, &mut test_set] {
        train::rebase_targets(set, base);
    }

    let (mlp, history): (Mlp, _) = train::train(&train_set, &val_set, &cfg, &Bars::new())?;
    let train_err = train::evaluate(&mlp, &train_set);
    let val_err = train::evaluate(&mlp, &val_set);
    let test_err = train::evaluate(&mlp, &test_set);

    let kinds: Vec<(WeightKind, PathBuf, &str)> = match a.quantize {
        Some(Quantize::F32) => vec![(WeightKind::F32, a.output.clone(), "f32")],
        Some(Quantize::I16) => vec![(WeightKind::I16, a.output.clone(), "i16")],
        Some(Quantize::I8) => vec![(WeightKind::I8, a.output.clone(), "i8")],
        None => vec![
            (WeightKind::F32, a.output.clone(), "f32"),
            (WeightKind::I16, variant_path(&a.output, "i16"), "i16"),
            (WeightKind::I8, variant_path(&a.output, "i8"), "i8"),
        ],
    };
    let tuning = if a.qat_epochs > 0 {
        Some(net::tune_i8(
            &mlp,
            &train_set,
            &val_set,
            &cfg,
            a.qat_epochs,
            a.qat_lr,
            tag,
            &Bars::new(),
        )?)
    } else {
        None
    };
    let tuned_i8 = tuning.as_ref().and_then(I8Tuning::kept_mlp);
    let writes_i8 = kinds.iter().any(|(wk, ..)| *wk == WeightKind::I8);
    let rounding = if writes_i8 && a.i8_rounding == Rounding::Fitted {
        let config = RoundingConfig {
            refine: a.i8_refine.unwrap_or(RoundingConfig::default().refine),
            ..RoundingConfig::with_floor(a.i8_relative_loss.or(cfg.relative_floor))
        };
        Some(net::fit_i8(
            &mlp,
            tuned_i8,
            &train_set,
            &val_set,
            &config,
            tag,
            &Bars::new(),
        )?)
    } else {
        None
    };

    let canonical = |p: &PathBuf| std::fs::canonicalize(p).unwrap_or_else(|_| p.clone());
    let more_data: Vec<PathBuf> = a.data.iter().skip(1).map(canonical).collect();
    // Encode (and runtime-validate) every file before writing any.
    let mut files = Vec::new();
    let mut test_by_kind = BTreeMap::new();
    for (wk, path, name) in &kinds {
        let made = net::weight_file(*wk, &mlp, tuned_i8, rounding.as_ref(), tag)?;
        let mut file = made.file;
        file.base = base;
        file.metadata = serde_json::to_vec(&Provenance {
            base: (base == CorrectionBase::ModalWarping).then_some("modal-warping"),
            data: a.data.first().map(canonical).unwrap_or_default(),
            epochs: cfg.epochs,
            final_lr: cfg.final_learning_rate,
            hidden: &cfg.hidden,
            i8_rounding: made.fitted.then_some("fitted"),
            material: kind.name(),
            more_data: &more_data,
            qat_epochs: made.tuned.then_some(a.qat_epochs),
            qat_lr: made.tuned.then_some(a.qat_lr),
            relative_loss: cfg.relative_floor,
            seed: cfg.seed,
            weights: name,
        })?;
        let bytes = file.to_bytes()?;
        test_by_kind.insert(*name, file.relative_error(&test_set));
        files.push((path.clone(), bytes, *name));
    }
    let svg = a
        .plot
        .as_ref()
        .map(|_| deepwarp_eval::plot::training_curve(&history).to_svg());
    for (path, bytes, _) in &files {
        write_atomic(path, bytes)?;
    }
    if let (Some(p), Some(svg)) = (&a.plot, svg) {
        write_atomic(p, svg.as_bytes())?;
    }
    let out = TrainReport {
        train_error: train_err.relative,
        validation_error: val_err.relative,
        test_error: test_err.relative,
        test_error_by_weights: test_by_kind,
        errors: ErrorsReport {
            train: train_err,
            validation: val_err,
            test: test_err,
        },
        epochs: cfg.epochs,
        hidden: &cfg.hidden,
        history: &history.epochs,
        qat_epochs: if tuning.is_some() { a.qat_epochs } else { 0 },
        qat_history: tuning.as_ref().map_or(&[], |t| &t.history.epochs),
        qat_validation: tuning.as_ref().map(|t| QatValidation {
            quantized: t.quantized,
            tuned: t.tuned,
        }),
        qat_kept: tuning.as_ref().is_some_and(I8Tuning::kept),
        i8_rounding: rounding.as_ref().map(|f| TrainRounding {
            fit: RoundingReport::from(&f.fit),
            start: f.start.name(),
            relative_loss: f.floor,
            other_start_validation: f.other_validation,
        }),
        train_samples: train_set.len(),
        files: files
            .iter()
            .map(|(path, bytes, weights)| FileReport {
                path,
                bytes: bytes.len(),
                weights,
            })
            .collect(),
        wall_seconds: started.elapsed().as_secs_f64(),
    };
    emit_json(a.json.as_deref(), &out)
}
