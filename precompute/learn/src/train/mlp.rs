//! The multilayer perceptron and its hand-written batched forward and backward passes.
//!
//! With x_0 the normalised features and L dense layers (W_l, b_l):
//!
//! ```text
//! a_l = tanh(W_l a_{l−1} + b_l)   (l < L),   y = W_L a_{L−1} + b_L
//! loss = 1/(3n) Σ_s |y_s − t_s|²                       (MSE in normalised target units)
//! δ_L = 2 (y − t) / (3n),   δ_{l−1} = (W_lᵀ δ_l) ⊙ (1 − a_{l−1}²)
//! ∂loss/∂W_l = Σ_s δ_l a_{l−1}ᵀ,   ∂loss/∂b_l = Σ_s δ_l
//! ```
//!
//! Host arithmetic is `f64` (STYLE.md: the host is f64, narrowing happens once, at the network
//! file export). For a net of ~450 weights the cost is dominated by the loops' memory traffic,
//! not the float width, and f64 makes the finite-difference gradient check meaningful to 1e-7.
//! Weights are row-major `outputs × inputs`, so both the forward dot products and the
//! backward rank-one updates walk contiguous rows.

use rand::Rng;

use super::{FEATURES, TARGETS};

/// One dense layer: `y = W x + b`, W row-major `outputs × inputs`.
#[derive(Clone, Debug, PartialEq)]
pub struct Dense {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// `outputs × inputs` weights, row-major.
    pub w: Vec<f64>,
    /// `outputs` biases.
    pub b: Vec<f64>,
}

impl Dense {
    /// Glorot-uniform weights (±√(6 / (in + out))) and zero biases: keeps tanh units out of
    /// saturation at the start.
    pub fn glorot(inputs: usize, outputs: usize, rng: &mut impl Rng) -> Self {
        let a = (6.0 / (inputs + outputs) as f64).sqrt();
        let w = (0..inputs * outputs)
            .map(|_| rng.random_range(-a..a))
            .collect();
        Self {
            inputs,
            outputs,
            w,
            b: vec![0.0; outputs],
        }
    }

    /// Row `o` of W.
    pub fn row(&self, o: usize) -> &[f64] {
        &self.w[o * self.inputs..(o + 1) * self.inputs]
    }
}

/// The output scale for |ũ| = `u`: `u` capped at the training maximum `hi`, never negative.
fn scale_of(u: f32, hi: f64) -> f64 {
    f64::from(u).min(hi).max(0.0)
}

/// The divisor that turns a training target into the relative target (floored so that a
/// degenerate sample with |ũ| = 0 stays finite).
fn divisor_of(u: f32, hi: f64) -> f64 {
    scale_of(u, hi).max(1e-12)
}

/// Input and output normalisation and the guard's ranges, stored with the weights.
///
/// Inputs are z-scored, `x = (clamp(f, f_min, f_max) − μ_in) / σ_in`; outputs are
/// `δu = sat(μ_out + σ_out ⊙ y)` with `sat` the saturation at |δu| ≤ `output_bound`. A
/// feature that is constant in training (ν with one Poisson ratio) gets σ = 1: after the clamp
/// it is constant anyway.
#[derive(Clone, Debug, PartialEq)]
pub struct Normalisation {
    /// μ_in per feature.
    pub input_mean: [f64; FEATURES],
    /// σ_in per feature (> 0).
    pub input_std: [f64; FEATURES],
    /// Smallest value of each feature in training (the clamp).
    pub feature_min: [f64; FEATURES],
    /// Largest value of each feature in training (the clamp).
    pub feature_max: [f64; FEATURES],
    /// μ_out per target component.
    pub output_mean: [f64; TARGETS],
    /// σ_out per target component (> 0).
    pub output_std: [f64; TARGETS],
    /// B: the largest |δu| the net may output (1.5 × the largest training |δu|).
    pub output_bound: f64,
}

impl Normalisation {
    /// The identity normalisation with unbounded-in-practice ranges (for tests).
    pub fn identity() -> Self {
        Self {
            input_mean: [0.0; FEATURES],
            input_std: [1.0; FEATURES],
            feature_min: [-1e3; FEATURES],
            feature_max: [1e3; FEATURES],
            output_mean: [0.0; TARGETS],
            output_std: [1.0; TARGETS],
            output_bound: 1e3,
        }
    }

    /// Statistics of a data set (f64 sums, one pass for means and one for variances).
    ///
    /// # Panics
    /// If `features` or `targets` is empty (callers check first).
    pub fn fit(features: &[[f32; FEATURES]], targets: &[[f32; TARGETS]]) -> Self {
        assert!(!features.is_empty() && !targets.is_empty());
        let (input_mean, input_std, feature_min, feature_max) = column_stats(features);
        // The network learns the correction relative to |ũ| (see `output_scale`).
        let relative: Vec<[f32; TARGETS]> = features
            .iter()
            .zip(targets)
            .map(|(f, t)| {
                let s = divisor_of(f[0], feature_max[0]);
                t.map(|v| (f64::from(v) / s) as f32)
            })
            .collect();
        let (output_mean, output_std, _, _) = column_stats(&relative);
        let max_norm = relative
            .iter()
            .map(|t| t.iter().map(|&v| f64::from(v).powi(2)).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
        Self {
            input_mean,
            input_std,
            feature_min,
            feature_max,
            output_mean,
            output_std,
            // A positive bound even for all-zero targets (the file requires B > 0).
            output_bound: (1.5 * max_norm).max(1e-20),
        }
    }

    /// The output scale of a sample: its |ũ| feature capped at the training maximum, ≥ 0.
    /// The network predicts δu / scale, so the correction vanishes with ũ (exactly zero at
    /// rest) and its error is relative to the displacement rather than absolute.
    pub fn output_scale(&self, f: &[f32; FEATURES]) -> f64 {
        scale_of(f[0], self.feature_max[0])
    }

    /// Clamps raw features to the training range and normalises them.
    pub fn normalise_input(&self, f: &[f32; FEATURES], x: &mut [f64]) {
        for k in 0..FEATURES {
            let v = f64::from(f[k])
                .max(self.feature_min[k])
                .min(self.feature_max[k]);
            x[k] = (v - self.input_mean[k]) / self.input_std[k];
        }
    }

    /// Normalises a target (no clamp: targets are what training fits).
    pub fn normalise_target(&self, f: &[f32; FEATURES], t: &[f32; TARGETS], y: &mut [f64]) {
        let s = divisor_of(f[0], self.feature_max[0]);
        for c in 0..TARGETS {
            y[c] = (f64::from(t[c]) / s - self.output_mean[c]) / self.output_std[c];
        }
    }

    /// The weight c² / (|y|² + c²) of a sample whose relative target is y = δu / s (the
    /// network's output before normalisation): 1 for small corrections, falling as 1 / |y|²
    /// past `floor`, so the loss counts each sample's error relative to its own size above
    /// the floor ([`super::TrainConfig::relative_floor`]).
    pub fn relative_weight(&self, f: &[f32; FEATURES], t: &[f32; TARGETS], floor: f64) -> f64 {
        let s = divisor_of(f[0], self.feature_max[0]);
        let y2: f64 = t.iter().map(|&v| (f64::from(v) / s).powi(2)).sum();
        floor * floor / (y2 + floor * floor)
    }

    /// Maps a network output back to δu and saturates it at the bound.
    pub fn denormalise_output(&self, f: &[f32; FEATURES], y: &[f64]) -> [f64; TARGETS] {
        let mut d = [0.0; TARGETS];
        for c in 0..TARGETS {
            d[c] = self.output_mean[c] + self.output_std[c] * y[c];
        }
        let norm = d.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm > self.output_bound {
            let k = self.output_bound / norm;
            d.iter_mut().for_each(|v| *v *= k);
        }
        let scale = self.output_scale(f);
        d.map(|v| v * scale)
    }
}

fn column_stats<const N: usize>(rows: &[[f32; N]]) -> ([f64; N], [f64; N], [f64; N], [f64; N]) {
    let n = rows.len() as f64;
    let mut mean = [0.0; N];
    let mut lo = [f64::INFINITY; N];
    let mut hi = [f64::NEG_INFINITY; N];
    for r in rows {
        for k in 0..N {
            let v = f64::from(r[k]);
            mean[k] += v;
            lo[k] = lo[k].min(v);
            hi[k] = hi[k].max(v);
        }
    }
    mean.iter_mut().for_each(|m| *m /= n);
    let mut var = [0.0; N];
    for r in rows {
        for k in 0..N {
            var[k] += (f64::from(r[k]) - mean[k]).powi(2);
        }
    }
    let mut std = [1.0; N];
    for k in 0..N {
        let s = (var[k] / n).sqrt();
        // Constant (or numerically constant) columns: σ = 1 keeps the scaling harmless.
        if s > 1e-12 * mean[k].abs().max(1e-30) && s > 0.0 {
            std[k] = s;
        }
    }
    (mean, std, lo, hi)
}

/// A tanh MLP with linear output, plus the normalisation it was trained with.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    /// Dense layers, input first; every layer but the last is followed by tanh.
    pub layers: Vec<Dense>,
    /// Input/output normalisation and the guard's ranges.
    pub norm: Normalisation,
}

/// Activations of one batch, reused between batches (sized on first use).
#[derive(Clone, Debug, Default)]
pub struct BatchCache {
    /// `acts[0]` = input batch, `acts[l]` = output of layer l, each `n × width`, row-major.
    acts: Vec<Vec<f64>>,
    /// Back-propagated δ of the current and the previous layer.
    delta: Vec<f64>,
    delta_prev: Vec<f64>,
    /// Per-sample loss weights of the batch (empty: every sample weighs 1).
    pub weights: Vec<f64>,
}

/// Gradients (or Adam moments) with the shape of an [`Mlp`]'s parameters: per layer
/// `(∂W, ∂b)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Grads {
    /// Per layer, the W part (`outputs × inputs`) and the b part (`outputs`).
    pub layers: Vec<(Vec<f64>, Vec<f64>)>,
}

impl Grads {
    /// Zeros shaped like `mlp`.
    pub fn zeros_like(mlp: &Mlp) -> Self {
        Self {
            layers: mlp
                .layers
                .iter()
                .map(|l| (vec![0.0; l.w.len()], vec![0.0; l.b.len()]))
                .collect(),
        }
    }

    /// `self += other`, element-wise in a fixed order (so sums are deterministic).
    pub fn add(&mut self, other: &Grads) {
        for ((w, b), (ow, ob)) in self.layers.iter_mut().zip(&other.layers) {
            w.iter_mut().zip(ow).for_each(|(a, b)| *a += b);
            b.iter_mut().zip(ob).for_each(|(a, b)| *a += b);
        }
    }

    /// Sets every entry to zero.
    pub fn clear(&mut self) {
        for (w, b) in &mut self.layers {
            w.fill(0.0);
            b.fill(0.0);
        }
    }
}

impl Mlp {
    /// A fresh network `8 → hidden… → 3` with Glorot weights drawn from `rng` and the given
    /// normalisation.
    pub fn new(hidden: &[usize], norm: Normalisation, rng: &mut impl Rng) -> Self {
        let mut sizes = vec![FEATURES];
        sizes.extend_from_slice(hidden);
        sizes.push(TARGETS);
        let layers = sizes
            .windows(2)
            .map(|w| Dense::glorot(w[0], w[1], rng))
            .collect();
        Self { layers, norm }
    }

    /// Layer widths, `8` first and `3` last.
    pub fn sizes(&self) -> Vec<usize> {
        let mut s = vec![self.layers.first().map_or(0, |l| l.inputs)];
        s.extend(self.layers.iter().map(|l| l.outputs));
        s
    }

    /// A copy whose weights are their per-output-channel quantization to `qmax` levels
    /// ([`crate::quantize::quantize_row`]), dequantized: `s_o · Q_oj`, what a quantized file's
    /// forward pass uses. Biases and normalisation are kept. The forward pass of
    /// quantization-aware training.
    pub fn fake_quantized(&self, qmax: i32) -> Mlp {
        let mut out = self.clone();
        for layer in &mut out.layers {
            let n_in = layer.inputs;
            for row in layer.w.chunks_exact_mut(n_in.max(1)) {
                let (q, scale) = crate::quantize::quantize_row(row, qmax);
                let s = f64::from(scale);
                for (w, qi) in row.iter_mut().zip(q) {
                    *w = s * f64::from(qi);
                }
            }
        }
        out
    }

    /// Number of trainable parameters.
    pub fn parameter_count(&self) -> usize {
        self.layers.iter().map(|l| l.w.len() + l.b.len()).sum()
    }

    /// The network on an already normalised input (no clamp, no denormalisation).
    pub fn forward_normalised(&self, x: &[f64]) -> [f64; TARGETS] {
        let mut cur = x.to_vec();
        let last = self.layers.len() - 1;
        for (l, layer) in self.layers.iter().enumerate() {
            let mut next = vec![0.0; layer.outputs];
            for (o, v) in next.iter_mut().enumerate() {
                let z = layer.b[o] + dot(layer.row(o), &cur);
                *v = if l < last { z.tanh() } else { z };
            }
            cur = next;
        }
        let mut y = [0.0; TARGETS];
        y.copy_from_slice(&cur[..TARGETS]);
        y
    }

    /// δu for raw features, with the same guard as the runtime (features clamped to the
    /// training range, |δu| saturated at the bound). `None` for a NaN or infinite feature,
    /// where the runtime returns a zero correction and an error.
    pub fn predict(&self, features: &[f32; FEATURES]) -> Option<[f64; TARGETS]> {
        if !features.iter().all(|v| v.is_finite()) {
            return None;
        }
        let mut x = [0.0; FEATURES];
        self.norm.normalise_input(features, &mut x);
        Some(
            self.norm
                .denormalise_output(features, &self.forward_normalised(&x)),
        )
    }

    /// Forward and backward over one batch of normalised inputs `x` (`n × 8`) and targets `t`
    /// (`n × 3`): adds `∂loss/∂θ` to `grads` where `loss` is the batch's squared error summed
    /// over samples and components, scaled by `scale` (pass `1 / (3 N)` for the MSE of an
    /// N-sample minibatch of which this batch is a part). Returns the unscaled squared error.
    pub fn accumulate_gradient(
        &self,
        x: &[f64],
        t: &[f64],
        scale: f64,
        cache: &mut BatchCache,
        grads: &mut Grads,
    ) -> f64 {
        let n = t.len() / TARGETS;
        assert_eq!(x.len(), n * FEATURES);
        assert_eq!(grads.layers.len(), self.layers.len());
        let nl = self.layers.len();
        cache.acts.resize_with(nl + 1, Vec::new);
        cache.acts[0].clear();
        cache.acts[0].extend_from_slice(x);
        // Forward, keeping every layer's activations.
        for (l, layer) in self.layers.iter().enumerate() {
            let (before, after) = cache.acts.split_at_mut(l + 1);
            let a_in = &before[l];
            let a_out = &mut after[0];
            a_out.clear();
            a_out.resize(n * layer.outputs, 0.0);
            let hidden = l + 1 < nl;
            for (xin, yout) in a_in
                .chunks_exact(layer.inputs)
                .zip(a_out.chunks_exact_mut(layer.outputs))
            {
                for (o, y) in yout.iter_mut().enumerate() {
                    let z = layer.b[o] + dot(layer.row(o), xin);
                    *y = if hidden { z.tanh() } else { z };
                }
            }
        }
        // Output error and δ_L.
        let y = &cache.acts[nl];
        let mut sse = 0.0;
        cache.delta.clear();
        let weights = &cache.weights;
        cache
            .delta
            .extend(y.iter().zip(t).enumerate().map(|(k, (&y, &t))| {
                let e = y - t;
                let w = weights.get(k / TARGETS).copied().unwrap_or(1.0);
                sse += w * e * e;
                2.0 * w * e * scale
            }));
        // Backward.
        for l in (0..nl).rev() {
            let layer = &self.layers[l];
            let a_in = &cache.acts[l];
            let (gw, gb) = &mut grads.layers[l];
            let propagate = l > 0;
            cache.delta_prev.clear();
            if propagate {
                cache.delta_prev.resize(n * layer.inputs, 0.0);
            }
            for s in 0..n {
                let d_row = &cache.delta[s * layer.outputs..(s + 1) * layer.outputs];
                let x_row = &a_in[s * layer.inputs..(s + 1) * layer.inputs];
                for (o, &d) in d_row.iter().enumerate() {
                    gb[o] += d;
                    axpy(d, x_row, &mut gw[o * layer.inputs..(o + 1) * layer.inputs]);
                    if propagate {
                        let dp = &mut cache.delta_prev[s * layer.inputs..(s + 1) * layer.inputs];
                        axpy(d, layer.row(o), dp);
                    }
                }
                if propagate {
                    // tanh' = 1 − a².
                    let dp = &mut cache.delta_prev[s * layer.inputs..(s + 1) * layer.inputs];
                    for (v, &a) in dp.iter_mut().zip(x_row) {
                        *v *= 1.0 - a * a;
                    }
                }
            }
            std::mem::swap(&mut cache.delta, &mut cache.delta_prev);
        }
        sse
    }
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[inline]
fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (y, &x) in y.iter_mut().zip(x) {
        *y += alpha * x;
    }
}
