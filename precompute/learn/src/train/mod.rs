//! Training the per-material correction network (paper §3.3 and §5; ARCHITECTURE.md step 8).
//!
//! One MLP per material maps the eight node features (the paper's seven and the hold,
//! `crate::features`) to the correction δu = u − ũ in the aligned frame: 8 → 16 → 16 → 3
//! with tanh hidden units for co-rotational and Neo-Hookean, 8 → 16 → 16 → 16 → 3 for StVK,
//! a linear output, trained on the mean squared error `1/(3n) Σ |N(x_s) − δu_s|²` (in
//! normalised target units) with Adam (lr 1e-3, β1 0.9, β2 0.999, ε 1e-8), minibatches of 1024
//! and about ten epochs — the paper's recipe.
//!
//! - [`mlp`]: the network, its normalisation, and the hand-written batched forward/backward.
//!   Hand-written rather than a framework because at this size the framework is all overhead
//!   (`DEPENDENCIES.md`: faster than candle and burn, builds instantly, no dependencies).
//! - [`adam`]: the optimiser.
//!
//! [`TrainHistory`] is the training curve's data; `deepwarp_eval::plot::training_curve` draws it.
//!
//! **Determinism.** The only randomness is a `ChaCha8Rng` seeded from [`TrainConfig::seed`]
//! (Glorot initialisation, then one shuffle per epoch). Minibatches are split into fixed
//! chunks of [`CHUNK`] samples whose gradients rayon computes in parallel and which are then
//! summed in chunk order, so the weights are bit-identical for a seed whatever the thread
//! count.

pub mod adam;
mod data;
pub mod mlp;

use std::time::Instant;

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

pub use adam::Adam;
pub use data::LoadError;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::progress::Progress;
pub use deepwarp_runtime::net::CorrectionBase;
pub use mlp::{BatchCache, Dense, Grads, Mlp, Normalisation};

/// Input features per sample (paper §3.3 and the hold; `crate::features::FEATURE_COUNT`).
pub const FEATURES: usize = crate::features::FEATURE_COUNT;
/// Targets per sample: δu in the aligned frame.
pub const TARGETS: usize = 3;
/// Samples per parallel gradient chunk (fixed, so the summation order is too).
pub const CHUNK: usize = 256;
/// Widest hidden layer the runtime accepts.
pub const MAX_HIDDEN_WIDTH: usize = deepwarp_runtime::net::MAX_WIDTH;

/// Feature rows and their δu targets, in memory. The training-data files (`features` n × 8,
/// `targets` n × 3, f32) map onto this one to one.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Dataset {
    /// Eight features per sample.
    pub features: Vec<[f32; FEATURES]>,
    /// δu per sample.
    pub targets: Vec<[f32; TARGETS]>,
}

impl Dataset {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.features.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.features.is_empty()
    }

    /// Every `step`-th sample (a deterministic subsample, for cheap per-epoch error).
    pub fn strided(&self, step: usize) -> Dataset {
        let step = step.max(1);
        Dataset {
            features: self.features.iter().step_by(step).copied().collect(),
            targets: self.targets.iter().step_by(step).copied().collect(),
        }
    }

    fn check(&self, set: &'static str) -> Result<(), TrainError> {
        if self.features.len() != self.targets.len() {
            return Err(TrainError::LengthMismatch {
                set,
                features: self.features.len(),
                targets: self.targets.len(),
            });
        }
        if self.is_empty() {
            return Err(TrainError::Empty(set));
        }
        let bad = self
            .features
            .iter()
            .zip(&self.targets)
            .position(|(f, t)| !f.iter().chain(t).all(|v| v.is_finite()));
        match bad {
            Some(index) => Err(TrainError::NonFinite { set, index }),
            None => Ok(()),
        }
    }
}

/// Hyper-parameters. [`Default`] is the paper's recipe, on the eight inputs: 8 → 16 → 16 → 3.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainConfig {
    /// Hidden layer widths (each 1 ..= 64, at most 7 of them).
    pub hidden: Vec<usize>,
    /// Passes over the training set.
    pub epochs: usize,
    /// Samples per Adam step.
    pub batch_size: usize,
    /// Adam learning rate (at the start, with [`Self::final_learning_rate`]).
    pub learning_rate: f64,
    /// With a value, the learning rate falls from [`Self::learning_rate`] to this one along a
    /// half cosine over the whole run (one value per Adam step); `None` keeps it constant.
    pub final_learning_rate: Option<f64>,
    /// With a value c, each sample's squared error is weighted by c² / (|y|² + c²), y its
    /// relative target δu / s: the loss then counts errors relative to the correction's own
    /// size above c, so the poses whose correction is small (small loads) are fitted as
    /// closely, relatively, as the large ones. `None`: every sample weighs 1.
    pub relative_floor: Option<f64>,
    /// Adam β1.
    pub beta1: f64,
    /// Adam β2.
    pub beta2: f64,
    /// Adam ε.
    pub eps: f64,
    /// Seed of initialisation and shuffling.
    pub seed: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            hidden: vec![16, 16],
            epochs: 10,
            batch_size: 1024,
            learning_rate: 1e-3,
            final_learning_rate: None,
            relative_floor: None,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            seed: 0,
        }
    }
}

impl TrainConfig {
    /// The paper's architecture for a material: three hidden layers of 16 for StVK, two for
    /// the others.
    pub fn for_material(kind: MaterialKind) -> Self {
        let hidden = match kind {
            MaterialKind::Stvk => vec![16, 16, 16],
            _ => vec![16, 16],
        };
        Self {
            hidden,
            ..Self::default()
        }
    }

    fn check(&self) -> Result<(), TrainError> {
        let bad = |what: &str| Err(TrainError::BadConfig(what.to_string()));
        if self.hidden.len() + 1 > deepwarp_runtime::net::MAX_LAYERS {
            return bad("too many hidden layers (at most 7)");
        }
        if self.hidden.iter().any(|&h| h == 0 || h > MAX_HIDDEN_WIDTH) {
            return bad("hidden widths must be 1..=64");
        }
        if self.epochs == 0 || self.batch_size == 0 {
            return bad("epochs and batch size must be positive");
        }
        let pos = |x: f64| x.is_finite() && x > 0.0;
        if !pos(self.learning_rate) || !pos(self.eps) {
            return bad("learning rate and epsilon must be positive");
        }
        if self.relative_floor.is_some_and(|x| !pos(x)) {
            return bad("the relative-loss floor must be positive");
        }
        if self.final_learning_rate.is_some_and(|x| !pos(x)) {
            return bad("the final learning rate must be positive");
        }
        if !(0.0..1.0).contains(&self.beta1) || !(0.0..1.0).contains(&self.beta2) {
            return bad("Adam betas must be in [0, 1)");
        }
        Ok(())
    }
}

/// Errors of a data set against the network's guarded prediction, in target units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SetError {
    /// Mean squared error per component, `Σ |δu_pred − δu|² / (3 n)`.
    pub mse: f64,
    /// Relative L2 error, `√(Σ |δu_pred − δu|² / Σ |δu|²)` (with Σ |δu|² floored at the smallest positive f64).
    pub relative: f64,
}

/// One epoch of [`TrainHistory`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EpochRecord {
    /// 1-based epoch number.
    pub epoch: usize,
    /// Error on (a strided subsample of at most 100k samples of) the training set.
    pub train: SetError,
    /// Error on the validation set.
    pub validation: SetError,
    /// Wall time of the epoch's optimisation (evaluation excluded).
    pub seconds: f64,
    /// Training samples per second in this epoch.
    pub samples_per_second: f64,
}

/// Per-epoch training and validation error (paper Fig. 14).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct TrainHistory {
    /// Error before the first update (epoch 0).
    pub initial: Option<EpochRecord>,
    /// One record per epoch.
    pub epochs: Vec<EpochRecord>,
}

/// Why training could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrainError {
    /// A data set has no samples.
    #[error("the {0} set is empty")]
    Empty(&'static str),
    /// Features and targets differ in count.
    #[error("the {set} set has {features} feature rows but {targets} target rows")]
    LengthMismatch {
        /// Which set.
        set: &'static str,
        /// Feature rows.
        features: usize,
        /// Target rows.
        targets: usize,
    },
    /// A sample has a NaN or infinite value.
    #[error("the {set} set has a non-finite value in sample {index}")]
    NonFinite {
        /// Which set.
        set: &'static str,
        /// The first bad sample.
        index: usize,
    },
    /// An invalid hyper-parameter.
    #[error("invalid training configuration: {0}")]
    BadConfig(String),
}

/// Synthetic feature rows spanning the ranges the features take on a small beam (|ũ| up to
/// 0.1, |w| up to 0.2, angles up to 3.2, geodesic and potential in [0, 1], digression up to
/// 3.2, ν around 0.3, hold in [0, 1]), with smooth targets proportional to |ũ| as a warp's
/// correction is: data for tests and benchmarks that need *a* trained network, not an
/// accurate one. `phase` shifts the deterministic sequence (use different phases for
/// training and validation).
pub fn synthetic_correction_set(n: usize, phase: f32) -> Dataset {
    let features: Vec<[f32; FEATURES]> = (0..n)
        .map(|i| {
            let s = |k: usize| ((i * 7 + k) as f32 * 0.37 + phase).sin();
            [
                0.05 * (1.0 + s(0)),
                0.1 * (1.0 + s(1)),
                1.6 * (1.0 + s(2)),
                0.5 * (1.0 + s(3)),
                0.5 * (1.0 + s(4)),
                1.6 * (1.0 + s(5)),
                0.3 + 0.1 * s(6),
                0.5 * (1.0 + s(7)),
            ]
        })
        .collect();
    let targets = features
        .iter()
        .map(|f| {
            [
                0.3 * f[0] * f[1],
                0.2 * f[0] * (f[2] - f[3]).tanh(),
                0.1 * f[0] * f[4] * f[5],
            ]
        })
        .collect();
    Dataset { features, targets }
}

/// Re-targets a data set whose targets are δu = u − ũ (as `train-data` writes them) to the
/// correction of `base`: for [`CorrectionBase::ModalWarping`], δu' = u − W_MW(w) ũ =
/// δu − (W_MW(w) ũ − ũ). In the aligned frame of a sample ũ = (0, |ũ|, 0) and
/// w = |w| (sin θ, cos θ, 0) (features 0, 1, 2), so W_MW(w) ũ − ũ = a (w × ũ) + b (w × (w × ũ))
/// = |ũ| (b w_x w_y, −b w_x², a w_x), with a, b of
/// [`crate::features::rotation::modal_warp_coefficients`]: the features alone give it, in the
/// targets' unit-sphere units. [`CorrectionBase::Linear`] leaves the data as it is.
pub fn rebase_targets(data: &mut Dataset, base: CorrectionBase) {
    if base == CorrectionBase::Linear {
        return;
    }
    for (f, t) in data.features.iter().zip(data.targets.iter_mut()) {
        let (u, w, angle) = (f64::from(f[0]), f64::from(f[1]), f64::from(f[2]));
        let (wx, wy) = (w * angle.sin(), w * angle.cos());
        let (a, b) = crate::features::rotation::modal_warp_coefficients(w * w);
        let change = [b * wx * wy * u, -b * wx * wx * u, a * wx * u];
        for (v, c) in t.iter_mut().zip(change) {
            *v = (f64::from(*v) - c) as f32;
        }
    }
}

/// Guarded prediction error of `mlp` on `data` (parallel, deterministic reduction).
pub fn evaluate(mlp: &Mlp, data: &Dataset) -> SetError {
    let parts: Vec<(f64, f64)> = data
        .features
        .par_chunks(4096)
        .zip(data.targets.par_chunks(4096))
        .map(|(fs, ts)| {
            let mut err = 0.0;
            let mut norm = 0.0;
            for (f, t) in fs.iter().zip(ts) {
                // Data sets are checked finite, so the prediction exists.
                let p = mlp.predict(f).unwrap_or([0.0; TARGETS]);
                for c in 0..TARGETS {
                    let tc = f64::from(t[c]);
                    err += (p[c] - tc).powi(2);
                    norm += tc * tc;
                }
            }
            (err, norm)
        })
        .collect();
    let (err, norm) = parts
        .iter()
        .fold((0.0, 0.0), |(a, b), (e, n)| (a + e, b + n));
    let n = (TARGETS * data.len().max(1)) as f64;
    // All-zero targets: relative to the smallest positive norm, large but finite.
    let relative = (err / norm.max(f64::MIN_POSITIVE)).sqrt();
    SetError {
        mse: err / n,
        relative,
    }
}

/// Trains a network on `train`, reporting the error on `val` after every epoch: to `progress`
/// as one stage, `"training"`, with one step per minibatch and the epoch's errors as the
/// message.
///
/// # Errors
/// [`TrainError`] for an empty or non-finite data set or an invalid configuration.
pub fn train(
    train: &Dataset,
    val: &Dataset,
    cfg: &TrainConfig,
    progress: &dyn Progress,
) -> Result<(Mlp, TrainHistory), TrainError> {
    cfg.check()?;
    train.check("training")?;
    val.check("validation")?;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let norm = Normalisation::fit(&train.features, &train.targets);
    let mut mlp = Mlp::new(&cfg.hidden, norm, &mut rng);
    let history = optimise(
        &mut mlp, train, val, cfg, &mut rng, None, "training", progress,
    );
    Ok((mlp, history))
}

/// Quantization-aware fine-tuning of a trained `mlp` for weights quantized per output channel
/// to `qmax` levels (127 for i8): `cfg.epochs` more epochs of the same loss and minibatches
/// (without `cfg.hidden`, which `mlp` fixes), each step's forward and backward pass run on
/// the network's quantized weights ([`Mlp::fake_quantized`]) and its gradient applied to the
/// unquantized ones (the straight-through estimator), so that the weights settle where their
/// quantization, not they themselves, fits the data. Quantize the result
/// (`crate::net::NetFile::from_mlp`) to get the network it was tuned for; the history's
/// errors are those of that quantized network. Reported to `progress` as the stage
/// `"quantization-aware tuning"`.
///
/// # Errors
/// As [`train`], and [`TrainError::BadConfig`] for `qmax` < 1.
pub fn fine_tune_quantized(
    mlp: &Mlp,
    train: &Dataset,
    val: &Dataset,
    cfg: &TrainConfig,
    qmax: i32,
    progress: &dyn Progress,
) -> Result<(Mlp, TrainHistory), TrainError> {
    let cfg = TrainConfig {
        hidden: mlp.sizes()[1..mlp.sizes().len() - 1].to_vec(),
        ..cfg.clone()
    };
    cfg.check()?;
    if qmax < 1 {
        return Err(TrainError::BadConfig(
            "quantization needs at least one level".into(),
        ));
    }
    train.check("training")?;
    val.check("validation")?;
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let mut tuned = mlp.clone();
    let history = optimise(
        &mut tuned,
        train,
        val,
        &cfg,
        &mut rng,
        Some(qmax),
        "quantization-aware tuning",
        progress,
    );
    Ok((tuned, history))
}

/// The minibatch Adam loop of [`train`] and [`fine_tune_quantized`] over `cfg.epochs` epochs
/// (one shuffle each from `rng`), on `mlp` itself or, with `quantize`, on its quantized
/// weights with the gradient applied to `mlp`'s.
#[allow(clippy::too_many_arguments)]
fn optimise(
    mlp: &mut Mlp,
    train: &Dataset,
    val: &Dataset,
    cfg: &TrainConfig,
    rng: &mut ChaCha8Rng,
    quantize: Option<i32>,
    stage: &str,
    progress: &dyn Progress,
) -> TrainHistory {
    let mut adam = Adam::new(mlp, cfg.learning_rate, cfg.beta1, cfg.beta2, cfg.eps);
    let train_probe = train.strided(train.len().div_ceil(100_000));
    let effective = |mlp: &Mlp| quantize.map(|q| mlp.fake_quantized(q));

    let record = |mlp: &Mlp, epoch: usize, seconds: f64| {
        let q = effective(mlp);
        let m = q.as_ref().unwrap_or(mlp);
        EpochRecord {
            epoch,
            train: evaluate(m, &train_probe),
            validation: evaluate(m, val),
            seconds,
            samples_per_second: if seconds > 0.0 {
                train.len() as f64 / seconds
            } else {
                0.0
            },
        }
    };
    let mut history = TrainHistory {
        initial: Some(record(mlp, 0, 0.0)),
        epochs: Vec::with_capacity(cfg.epochs),
    };

    let batches_per_epoch = train.len().div_ceil(cfg.batch_size);
    progress.start(stage, Some((batches_per_epoch * cfg.epochs) as u64));

    let mut order: Vec<usize> = (0..train.len()).collect();
    let mut grads = Grads::zeros_like(mlp);
    let total_steps = (batches_per_epoch * cfg.epochs) as f64;
    let mut step = 0usize;
    for epoch in 1..=cfg.epochs {
        let start = Instant::now();
        order.shuffle(rng);
        for batch in order.chunks(cfg.batch_size) {
            if let Some(end) = cfg.final_learning_rate {
                let phase = std::f64::consts::PI * step as f64 / total_steps;
                adam.lr = end + 0.5 * (cfg.learning_rate - end) * (1.0 + phase.cos());
            }
            step += 1;
            let scale = 1.0 / (TARGETS * batch.len()) as f64;
            let quantized = effective(mlp);
            let model = quantized.as_ref().unwrap_or(mlp);
            let parts: Vec<Grads> = batch
                .par_chunks(CHUNK)
                .map_init(
                    || (BatchCache::default(), Vec::new(), Vec::new()),
                    |(cache, x, t), idx| {
                        gather(train, &model.norm, idx, x, t);
                        cache.weights.clear();
                        if let Some(c) = cfg.relative_floor {
                            cache.weights.extend(idx.iter().map(|&i| {
                                model
                                    .norm
                                    .relative_weight(&train.features[i], &train.targets[i], c)
                            }));
                        }
                        let mut g = Grads::zeros_like(model);
                        model.accumulate_gradient(x, t, scale, cache, &mut g);
                        g
                    },
                )
                .collect();
            grads.clear();
            for g in &parts {
                grads.add(g);
            }
            adam.step(mlp, &grads);
            progress.advance(1);
        }
        let seconds = start.elapsed().as_secs_f64();
        let rec = record(mlp, epoch, seconds);
        progress.message(&format!(
            "epoch {epoch}: train {:.3e}, validation {:.3e}",
            rec.train.mse, rec.validation.mse
        ));
        history.epochs.push(rec);
    }
    progress.finish();
    history
}

/// Normalised inputs and targets of the samples `idx`, row-major, into `x` and `t`.
fn gather(data: &Dataset, norm: &Normalisation, idx: &[usize], x: &mut Vec<f64>, t: &mut Vec<f64>) {
    x.clear();
    x.resize(idx.len() * FEATURES, 0.0);
    t.clear();
    t.resize(idx.len() * TARGETS, 0.0);
    for ((&i, xr), tr) in idx
        .iter()
        .zip(x.chunks_exact_mut(FEATURES))
        .zip(t.chunks_exact_mut(TARGETS))
    {
        // Training samples are inside the training range, so the clamp is the identity.
        norm.normalise_input(&data.features[i], xr);
        norm.normalise_target(&data.features[i], &data.targets[i], tr);
    }
}

#[cfg(test)]
pub(crate) mod tests;
