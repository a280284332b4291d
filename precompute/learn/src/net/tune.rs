//! Quantization-aware tuning of the i8 network, kept only where it lowers the validation error.

use super::{
    MaterialTag, NetFile, NetFileError, RoundingConfig, RoundingFit, WeightKind, fit_rounding,
};
use crate::train::{Dataset, Mlp, TrainConfig, TrainError, TrainHistory, fine_tune_quantized};
use deepwarp_fem::progress::Progress;

/// The i8 network tuned through its quantization, and whether that helped.
#[derive(Clone, Debug)]
pub struct I8Tuning {
    /// The tuned network (f64; its i8 file is what was scored).
    pub mlp: Mlp,
    /// The tuning's epochs.
    pub history: TrainHistory,
    /// Validation error of the trained network's i8 file, quantized as it is.
    pub quantized: f64,
    /// Validation error of the tuned network's i8 file.
    pub tuned: f64,
}

impl I8Tuning {
    /// Whether the tuned i8 file is better than the plainly quantized one.
    pub fn kept(&self) -> bool {
        self.tuned < self.quantized
    }

    /// The network the i8 file should be made from: the tuned one if it was kept.
    pub fn kept_mlp(&self) -> Option<&Mlp> {
        self.kept().then_some(&self.mlp)
    }
}

/// Why the tuning failed.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// The fine-tuning itself (data or configuration).
    #[error(transparent)]
    Train(#[from] TrainError),
    /// A network could not be exported to an i8 file for scoring.
    #[error(transparent)]
    Export(#[from] NetFileError),
}

/// Fine-tunes `mlp` through i8 fake quantization for `epochs` at learning rate `lr` (the rest
/// of `cfg` as trained), then scores both i8 files on `val` with the runtime's rules. The
/// correction base does not enter the comparison: it is the same for both.
///
/// # Errors
/// [`TuneError`] for invalid data or configuration, or a network that cannot be exported.
#[allow(clippy::too_many_arguments)]
pub fn tune_i8(
    mlp: &Mlp,
    train: &Dataset,
    val: &Dataset,
    cfg: &TrainConfig,
    epochs: usize,
    lr: f64,
    tag: MaterialTag,
    progress: &dyn Progress,
) -> Result<I8Tuning, TuneError> {
    let qat = TrainConfig {
        epochs,
        learning_rate: lr,
        final_learning_rate: None,
        ..cfg.clone()
    };
    let (tuned, history) =
        fine_tune_quantized(mlp, train, val, &qat, WeightKind::I8.qmax(), progress)?;
    let score = |m: &Mlp| -> Result<f64, NetFileError> {
        Ok(NetFile::from_mlp(m, WeightKind::I8, tag)?.relative_error(val))
    };
    Ok(I8Tuning {
        quantized: score(mlp)?,
        tuned: score(&tuned)?,
        mlp: tuned,
        history,
    })
}

/// Where the i8 levels of [`fit_i8`] start from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum I8Start {
    /// The quantization-aware tuned network.
    Tuned,
    /// The trained f32 network itself.
    F32,
}

impl I8Start {
    /// `"tuned"` or `"f32"`.
    pub fn name(self) -> &'static str {
        match self {
            I8Start::Tuned => "tuned",
            I8Start::F32 => "f32",
        }
    }
}

/// What [`fit_i8`] chose.
#[derive(Clone, Debug)]
pub struct I8Fit {
    /// The fit it keeps.
    pub fit: RoundingFit,
    /// Its start.
    pub start: I8Start,
    /// [`RoundingFit::best_validation`] of the other start, where there were two.
    pub other_validation: Option<f64>,
    /// The floor c of the fit's sample weights.
    pub floor: f64,
}

/// One network file of a training run.
#[derive(Clone, Debug)]
pub struct WeightFile {
    /// The file (base and metadata still to be set).
    pub file: NetFile,
    /// Whether it stands for the quantization-aware tuned network.
    pub tuned: bool,
    /// Whether its levels were fitted to the data (an i8 file whose fit was kept).
    pub fitted: bool,
}

/// The file of weight kind `kind` for a trained network: the f32 and i16 files are `trained`
/// (quantized); the i8 file is the fit's ([`RoundingFit::best`]) where levels were fitted,
/// else `tuned` (the kept quantization-aware network) or `trained` at the nearest levels.
///
/// # Errors
/// [`NetFileError`] for a network that cannot be exported.
pub fn weight_file(
    kind: WeightKind,
    trained: &Mlp,
    tuned: Option<&Mlp>,
    fit: Option<&I8Fit>,
    tag: MaterialTag,
) -> Result<WeightFile, NetFileError> {
    if kind != WeightKind::I8 {
        return Ok(WeightFile {
            file: NetFile::from_mlp(trained, kind, tag)?,
            tuned: false,
            fitted: false,
        });
    }
    Ok(match fit {
        Some(f) => WeightFile {
            file: f.fit.best().clone(),
            tuned: f.start == I8Start::Tuned,
            fitted: f.fit.kept(),
        },
        None => WeightFile {
            file: NetFile::from_mlp(tuned.unwrap_or(trained), kind, tag)?,
            tuned: tuned.is_some(),
            fitted: false,
        },
    })
}

/// Fits the i8 levels of a trained network (`crate::net::rounding`), following `trained`,
/// as `config` says (its floor, passes and refinement). Without `tuned` the levels start from
/// `trained`; with it (the quantization-aware tuning was kept) they are fitted from both, and
/// the start whose written file deviates less on the validation split is kept (the tuned one
/// on a tie): the tuning's start is not always the better one for the fit.
///
/// # Errors
/// [`NetFileError`] for a network that cannot be exported, or data without a finite sample.
pub fn fit_i8(
    trained: &Mlp,
    tuned: Option<&Mlp>,
    train: &Dataset,
    val: &Dataset,
    config: &RoundingConfig,
    tag: MaterialTag,
    progress: &dyn Progress,
) -> Result<I8Fit, NetFileError> {
    let reference = NetFile::from_mlp(trained, WeightKind::F32, tag)?;
    let floor = config.floor;
    let fit_from = |source: &NetFile| {
        fit_rounding(
            &reference,
            source,
            WeightKind::I8,
            train,
            val,
            config,
            progress,
        )
    };
    let plain = fit_from(&reference)?;
    let Some(tuned) = tuned else {
        return Ok(I8Fit {
            fit: plain,
            start: I8Start::F32,
            other_validation: None,
            floor,
        });
    };
    let from_tuned = fit_from(&NetFile::from_mlp(tuned, WeightKind::F32, tag)?)?;
    let (t, p) = (from_tuned.best_validation(), plain.best_validation());
    Ok(if t <= p {
        I8Fit {
            fit: from_tuned,
            start: I8Start::Tuned,
            other_validation: Some(p),
            floor,
        }
    } else {
        I8Fit {
            fit: plain,
            start: I8Start::F32,
            other_validation: Some(t),
            floor,
        }
    })
}
