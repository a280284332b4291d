//! Fitted rounding of quantized weights.
//!
//! Rounding every weight to its nearest level ([`super::quantize_row`]) bounds each weight's
//! error, not the network's: the errors of one row add up in the output, and at small
//! corrections, where the network's output is a few per cent of its range, the i8 deviation is
//! as large as the f32 network's own error. Here each weight may instead take any level within
//! one step of its unquantized value r = W / s (floor or ceiling of r; r − 1, r, r + 1 where r
//! is already a level), chosen greedily, one weight at a time, to make the quantized network's
//! correction closer to the f32 network's on training data:
//!
//! ```text
//! J = Σ_i w_i |σ_out ⊙ (y_q(x_i) − y_ref(x_i))|² / Σ_i w_i,    w_i = c² / (|t_i / s_i|² + c²)
//! ```
//!
//! y the network's last layer (normalised output units), σ_out the output scale, so that
//! σ_out ⊙ Δy is the deviation of δu / |ũ|; w_i the relative loss's weight
//! (`Normalisation::relative_weight`, c = [`RoundingConfig::floor`]), so a small correction's
//! deviation counts relative to its own size as in training. A weight's change moves one unit
//! of its layer, so each candidate costs one rank-one update of the layer above per sample,
//! not a forward pass. After the weights, the last layer's f32 biases take the weighted mean
//! deviation off (the least-squares bias, in closed form). Then, the levels fixed, the f32
//! parameters the format keeps — each row's scale and every bias — are refined by full-batch
//! Adam on the same J ([`RoundingConfig::refine`] steps; the scales as log s, so they stay
//! positive). The format is unchanged: the runtime reads the result as any quantized file.
//!
//! The fit is scored on the validation split; [`RoundingFit::kept`] says whether it beat the
//! nearest rounding there.

use rayon::prelude::*;

use super::{LayerWeights, NetFile, NetFileError, OUTPUTS, WeightKind, requantize};
use crate::train::Dataset;
use deepwarp_fem::progress::Progress;
use deepwarp_runtime::net::{INPUTS, MAX_WIDTH};

/// How the rounding is fitted.
#[derive(Clone, Debug, PartialEq)]
pub struct RoundingConfig {
    /// The relative loss's floor c (the weights w_i above).
    pub floor: f64,
    /// Training samples the objective is measured on (an evenly strided subset).
    pub samples: usize,
    /// Most passes over every weight; the fit stops earlier when a pass changes none.
    pub passes: usize,
    /// Steps of the refinement of the f32 parameters the format keeps (every row's scale and
    /// every bias) after the levels are fitted; 0 leaves them as the levels' fit ends.
    pub refine: usize,
}

impl Default for RoundingConfig {
    fn default() -> Self {
        Self {
            floor: 0.05,
            samples: 40_000,
            passes: 4,
            refine: 300,
        }
    }
}

impl RoundingConfig {
    /// The default configuration with the network's relative-loss floor, where it had one.
    pub fn with_floor(floor: Option<f64>) -> Self {
        let d = Self::default();
        Self {
            floor: floor.unwrap_or(d.floor),
            ..d
        }
    }
}

/// A fitted quantized network and what the fit achieved.
#[derive(Clone, Debug)]
pub struct RoundingFit {
    /// The network with fitted levels (and the last layer's biases re-centred).
    pub file: NetFile,
    /// The same network rounded to the nearest levels.
    pub nearest: NetFile,
    /// Weights whose level differs from the nearest rounding's.
    pub changed: usize,
    /// Passes run.
    pub passes: usize,
    /// Refinement steps run ([`RoundingConfig::refine`]).
    pub refined: usize,
    /// √J of the nearest rounding on the training subset.
    pub train_nearest: f64,
    /// √J on the training subset after the levels (and the last layer's bias shift), before
    /// the refinement of scales and biases.
    pub train_levels: f64,
    /// √J of the fitted levels on the training subset.
    pub train_fitted: f64,
    /// √J of the nearest rounding on the validation split.
    pub validation_nearest: f64,
    /// √J of the fitted levels on the validation split.
    pub validation_fitted: f64,
    /// Wall time of the fit.
    pub wall_seconds: f64,
}

impl RoundingFit {
    /// Whether the fitted levels deviate less from the f32 network on the validation split.
    pub fn kept(&self) -> bool {
        self.validation_fitted < self.validation_nearest
    }

    /// √J on the validation split of the file [`Self::best`] chooses.
    pub fn best_validation(&self) -> f64 {
        if self.kept() {
            self.validation_fitted
        } else {
            self.validation_nearest
        }
    }

    /// The file to write: the fitted levels if [`Self::kept`], else the nearest ones.
    pub fn best(&self) -> &NetFile {
        if self.kept() {
            &self.file
        } else {
            &self.nearest
        }
    }
}

/// Quantizes `source` (an f32 file) to `kind` with levels fitted so that its corrections
/// follow `reference` (the f32 network the quantized one stands for; often `source` itself,
/// or the network `source` was tuned from).
///
/// # Errors
/// [`NetFileError::Shape`] if either file is not f32, `kind` is f32, the two architectures
/// differ, or no training or validation sample has finite features.
pub fn fit_rounding(
    reference: &NetFile,
    source: &NetFile,
    kind: WeightKind,
    train: &Dataset,
    validation: &Dataset,
    cfg: &RoundingConfig,
    progress: &dyn Progress,
) -> Result<RoundingFit, NetFileError> {
    let started = std::time::Instant::now();
    let shape = |m: &str| Err(NetFileError::Shape(m.to_string()));
    if reference.kind() != WeightKind::F32 || source.kind() != WeightKind::F32 {
        return shape("fitted rounding starts from f32 networks");
    }
    if !kind.quantized() {
        return shape("fitted rounding needs a quantized weight kind");
    }
    if reference.sizes() != source.sizes() {
        return shape("the reference and source networks differ in shape");
    }
    let nearest = requantize(source.clone(), kind)?;
    let stride = train.len().div_ceil(cfg.samples.max(1)).max(1);
    let mut work = Work::new(reference, &nearest, &train.strided(stride), cfg.floor);
    let held = Work::new(reference, &nearest, validation, cfg.floor);
    if work.n == 0 || held.n == 0 {
        return shape("no training or validation sample with finite features");
    }
    let train_nearest = work.objective().sqrt();
    let validation_nearest = held.objective().sqrt();
    drop(held);

    let ranges = level_ranges(source, &nearest, kind.qmax());
    let total: usize = ranges.iter().map(Vec::len).sum();
    let mut passes = 0;
    for pass in 0..cfg.passes {
        progress.start(
            &format!("fitting {kind} levels, pass {}", pass + 1),
            Some(total as u64),
        );
        let mut moved = 0;
        for (l, layer) in ranges.iter().enumerate() {
            for (k, &(lo, hi)) in layer.iter().enumerate() {
                let q = work.level(l, k);
                for cand in lo..=hi {
                    if cand != q && work.try_level(l, k, cand) {
                        moved += 1;
                        break;
                    }
                }
            }
            progress.advance(layer.len() as u64);
        }
        passes += 1;
        progress.message(&format!(
            "{moved} levels moved, deviation {:.3e}",
            work.objective().sqrt()
        ));
        progress.finish();
        if moved == 0 {
            break;
        }
    }
    work.centre_output_biases();
    let train_levels = work.objective().sqrt();
    if cfg.refine > 0 {
        progress.start("refining scales and biases", Some(cfg.refine as u64));
        work.refine(cfg.refine, progress);
        progress.message(&format!("deviation {:.3e}", work.objective().sqrt()));
        progress.finish();
    }

    let file = work.to_file(&nearest);
    let validation_fitted = Work::new(reference, &file, validation, cfg.floor)
        .objective()
        .sqrt();
    Ok(RoundingFit {
        train_levels,
        train_fitted: work.objective().sqrt(),
        validation_fitted,
        validation_nearest,
        train_nearest,
        changed: count_changed(&nearest, &file),
        passes,
        refined: cfg.refine,
        file,
        nearest,
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}

/// Per layer, per weight: the lowest and highest level within one step of W / s.
fn level_ranges(source: &NetFile, nearest: &NetFile, qmax: i32) -> Vec<Vec<(i32, i32)>> {
    source
        .layers
        .iter()
        .zip(&nearest.layers)
        .map(|(src, q)| {
            let scales = q.weights.scales();
            (0..src.outputs * src.inputs)
                .map(|k| {
                    let (o, j) = (k / src.inputs, k % src.inputs);
                    let r = src.weights.value(src.inputs, o, j) / f64::from(scales[o]);
                    let (lo, hi) = if r == r.round() {
                        (r - 1.0, r + 1.0)
                    } else {
                        (r.floor(), r.ceil())
                    };
                    let clamp = |v: f64| (v as i32).clamp(-qmax, qmax);
                    (clamp(lo), clamp(hi))
                })
                .collect()
        })
        .collect()
}

fn count_changed(a: &NetFile, b: &NetFile) -> usize {
    let levels = |w: &LayerWeights| -> Vec<i32> {
        match w {
            LayerWeights::I16 { q, .. } => q.iter().map(|&v| i32::from(v)).collect(),
            LayerWeights::I8 { q, .. } => q.iter().map(|&v| i32::from(v)).collect(),
            LayerWeights::F32(_) => Vec::new(),
        }
    };
    a.layers
        .iter()
        .zip(&b.layers)
        .map(|(x, y)| {
            let (p, q) = (levels(&x.weights), levels(&y.weights));
            p.iter().zip(&q).filter(|(u, v)| u != v).count()
        })
        .sum()
}

/// One layer of the network being fitted, in f64.
struct Layer {
    inputs: usize,
    outputs: usize,
    /// Levels, row-major.
    q: Vec<i32>,
    scales: Vec<f64>,
    /// `scales[o] · q[o·inputs + j]`.
    w: Vec<f64>,
    b: Vec<f64>,
}

/// The quantized network on a fixed sample set, with every sample's activations cached.
///
/// Per sample, one record of `stride` values: the normalised input, then per layer its
/// pre-activations and (hidden layers) its tanh activations; the last layer's pre-activations
/// are the output y.
struct Work {
    layers: Vec<Layer>,
    /// Per sample: `[x | z_0 | h_0 | z_1 | h_1 | … | y]`.
    state: Vec<f64>,
    /// The reference network's output per sample (`OUTPUTS` each).
    reference: Vec<f64>,
    /// The sample weights w_i.
    weight: Vec<f64>,
    output_std2: [f64; OUTPUTS],
    n: usize,
    /// Σ_i w_i |σ ⊙ (y − y_ref)|², kept current as levels change.
    num: f64,
    stride: usize,
    /// Offset of layer l's input activations in a record.
    input_at: Vec<usize>,
    /// Offset of layer l's pre-activations.
    pre_at: Vec<usize>,
}

fn layers_of(file: &NetFile) -> Vec<Layer> {
    file.layers
        .iter()
        .map(|l| {
            let (q, scales): (Vec<i32>, Vec<f64>) = match &l.weights {
                LayerWeights::F32(w) => (vec![0; w.len()], Vec::new()),
                LayerWeights::I16 { q, scales } => (
                    q.iter().map(|&v| i32::from(v)).collect(),
                    scales.iter().map(|&s| f64::from(s)).collect(),
                ),
                LayerWeights::I8 { q, scales } => (
                    q.iter().map(|&v| i32::from(v)).collect(),
                    scales.iter().map(|&s| f64::from(s)).collect(),
                ),
            };
            let w = (0..l.outputs * l.inputs)
                .map(|k| l.weights.value(l.inputs, k / l.inputs, k % l.inputs))
                .collect();
            Layer {
                inputs: l.inputs,
                outputs: l.outputs,
                q,
                scales,
                w,
                b: l.biases.iter().map(|&b| f64::from(b)).collect(),
            }
        })
        .collect()
}

/// The last layer of `layers` on the normalised input `x`.
fn output_of(layers: &[Layer], x: &[f64]) -> [f64; OUTPUTS] {
    let mut cur = [0.0; MAX_WIDTH];
    let mut next = [0.0; MAX_WIDTH];
    cur[..x.len()].copy_from_slice(x);
    let last = layers.len() - 1;
    for (l, layer) in layers.iter().enumerate() {
        for ((nx, row), b) in next
            .iter_mut()
            .zip(layer.w.chunks_exact(layer.inputs))
            .zip(&layer.b)
        {
            let z = b + dot(row, &cur[..layer.inputs]);
            *nx = if l < last { z.tanh() } else { z };
        }
        cur[..layer.outputs].copy_from_slice(&next[..layer.outputs]);
    }
    let mut y = [0.0; OUTPUTS];
    y.copy_from_slice(&cur[..OUTPUTS]);
    y
}

/// Samples per chunk of [`ordered_sum`].
const SUM_CHUNK: usize = 1024;

/// Σ_{i < n} f(i), chunks summed in parallel and the chunk sums added in order: the same bits
/// whatever the thread count, so the fit (which compares such sums) is deterministic.
fn ordered_sum(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    let parts: Vec<f64> = (0..n.div_ceil(SUM_CHUNK))
        .into_par_iter()
        .map(|c| (c * SUM_CHUNK..n.min((c + 1) * SUM_CHUNK)).map(&f).sum())
        .collect();
    parts.iter().sum()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Work {
    fn new(reference: &NetFile, file: &NetFile, data: &Dataset, floor: f64) -> Self {
        let layers = layers_of(file);
        let ref_layers = layers_of(reference);
        let (mut input_at, mut pre_at) = (Vec::new(), Vec::new());
        let mut at = INPUTS;
        input_at.push(0);
        for (l, layer) in layers.iter().enumerate() {
            pre_at.push(at);
            at += layer.outputs;
            if l + 1 < layers.len() {
                input_at.push(at);
                at += layer.outputs;
            }
        }
        let stride = at;
        let norm = &reference.norm;
        let fmax0 = f64::from(norm.feature_max[0]);
        let (mut state, mut refs, mut weight) = (Vec::new(), Vec::new(), Vec::new());
        for (f, t) in data.features.iter().zip(&data.targets) {
            let Some(x) = reference.normalised_input(f) else {
                continue;
            };
            let s = f64::from(f[0]).min(fmax0).max(1e-12);
            let y2: f64 = t.iter().map(|&v| (f64::from(v) / s).powi(2)).sum();
            weight.push(floor * floor / (y2 + floor * floor));
            refs.extend(output_of(&ref_layers, &x));
            let start = state.len();
            state.resize(start + stride, 0.0);
            state[start..start + INPUTS].copy_from_slice(&x);
        }
        let n = weight.len();
        let mut work = Self {
            layers,
            state,
            reference: refs,
            weight,
            output_std2: norm.output_std.map(|s| f64::from(s).powi(2)),
            n,
            num: 0.0,
            stride,
            input_at,
            pre_at,
        };
        work.refresh(0);
        work.num = work.objective() * work.weight.iter().sum::<f64>();
        work
    }

    /// Recomputes every sample's record from layer `from` on.
    fn refresh(&mut self, from: usize) {
        let (layers, input_at, pre_at) = (&self.layers, &self.input_at, &self.pre_at);
        let last = layers.len() - 1;
        self.state
            .par_chunks_mut(self.stride.max(1))
            .for_each(|rec| {
                for (l, layer) in layers.iter().enumerate().skip(from) {
                    let (inp, pre) = (input_at[l], pre_at[l]);
                    for o in 0..layer.outputs {
                        let row = &layer.w[o * layer.inputs..(o + 1) * layer.inputs];
                        let z = layer.b[o] + dot(row, &rec[inp..inp + layer.inputs]);
                        rec[pre + o] = z;
                        if l < last {
                            rec[input_at[l + 1] + o] = z.tanh();
                        }
                    }
                }
            });
    }

    /// Σ_i w_i |σ ⊙ (y − y_ref)|² / Σ_i w_i.
    fn objective(&self) -> f64 {
        let y_at = self.pre_at[self.layers.len() - 1];
        let num = ordered_sum(self.n, |i| {
            let y = &self.state[i * self.stride + y_at..][..OUTPUTS];
            let r = &self.reference[i * OUTPUTS..][..OUTPUTS];
            let e: f64 = (0..OUTPUTS)
                .map(|c| self.output_std2[c] * (y[c] - r[c]).powi(2))
                .sum();
            self.weight[i] * e
        });
        num / self.weight.iter().sum::<f64>().max(f64::MIN_POSITIVE)
    }

    fn level(&self, l: usize, k: usize) -> i32 {
        self.layers[l].q[k]
    }

    /// Moves weight `k` of layer `l` to level `cand` if that lowers the objective; whether it
    /// did.
    fn try_level(&mut self, l: usize, k: usize, cand: i32) -> bool {
        let layer = &self.layers[l];
        let (o, j) = (k / layer.inputs, k % layer.inputs);
        let dw = layer.scales[o] * f64::from(cand - layer.q[k]);
        let change = ordered_sum(self.n, |i| self.change_of(i, l, o, j, dw));
        // A relative margin keeps rounding noise in the sums from accepting no-ops.
        if change >= -1e-9 * self.num {
            return false;
        }
        self.num += change;
        let layer = &mut self.layers[l];
        layer.q[k] = cand;
        layer.w[k] = layer.scales[o] * f64::from(cand);
        self.refresh(l);
        true
    }

    /// w_i times the change of sample i's squared deviation when weight (o, j) of layer l
    /// changes by `dw`.
    fn change_of(&self, i: usize, l: usize, o: usize, j: usize, dw: f64) -> f64 {
        let rec = &self.state[i * self.stride..][..self.stride];
        let last = self.layers.len() - 1;
        let y_at = self.pre_at[last];
        let dz = dw * rec[self.input_at[l] + j];
        if dz == 0.0 {
            return 0.0;
        }
        let mut y = [0.0; OUTPUTS];
        y.copy_from_slice(&rec[y_at..y_at + OUTPUTS]);
        if l == last {
            y[o] += dz;
        } else {
            let dh = (rec[self.pre_at[l] + o] + dz).tanh() - rec[self.input_at[l + 1] + o];
            let next = &self.layers[l + 1];
            let pre = self.pre_at[l + 1];
            let mut z = [0.0; MAX_WIDTH];
            for (p, zp) in z.iter_mut().enumerate().take(next.outputs) {
                *zp = rec[pre + p] + next.w[p * next.inputs + o] * dh;
            }
            if l + 1 == last {
                y.copy_from_slice(&z[..OUTPUTS]);
            } else {
                let mut cur = [0.0; MAX_WIDTH];
                let mut width = next.outputs;
                for (c, zc) in cur.iter_mut().zip(&z).take(width) {
                    *c = zc.tanh();
                }
                for (m, layer) in self.layers.iter().enumerate().skip(l + 2) {
                    let mut nxt = [0.0; MAX_WIDTH];
                    for (p, np) in nxt.iter_mut().enumerate().take(layer.outputs) {
                        let row = &layer.w[p * layer.inputs..(p + 1) * layer.inputs];
                        let v = layer.b[p] + dot(row, &cur[..width]);
                        *np = if m < last { v.tanh() } else { v };
                    }
                    cur = nxt;
                    width = layer.outputs;
                }
                y.copy_from_slice(&cur[..OUTPUTS]);
            }
        }
        let old = &rec[y_at..y_at + OUTPUTS];
        let r = &self.reference[i * OUTPUTS..][..OUTPUTS];
        let e: f64 = (0..OUTPUTS)
            .map(|c| self.output_std2[c] * ((y[c] - r[c]).powi(2) - (old[c] - r[c]).powi(2)))
            .sum();
        self.weight[i] * e
    }

    /// Shifts the last layer's biases by the weighted mean deviation (its least-squares value).
    fn centre_output_biases(&mut self) {
        let last = self.layers.len() - 1;
        let y_at = self.pre_at[last];
        let den: f64 = self.weight.iter().sum();
        if den <= 0.0 {
            return;
        }
        for c in 0..OUTPUTS {
            let mean: f64 = (0..self.n)
                .map(|i| {
                    let y = self.state[i * self.stride + y_at + c];
                    self.weight[i] * (y - self.reference[i * OUTPUTS + c])
                })
                .sum::<f64>()
                / den;
            // The bias is stored in f32: shift by what f32 can hold.
            let b = self.layers[last].b[c];
            self.layers[last].b[c] = f64::from((b - mean) as f32);
        }
        self.refresh(last);
        self.num = self.objective() * den;
    }

    /// `template` (the nearest rounding, same shape) with this network's levels, scales and
    /// biases.
    fn to_file(&self, template: &NetFile) -> NetFile {
        let mut file = template.clone();
        for (out, layer) in file.layers.iter_mut().zip(&self.layers) {
            // Levels stay within ±qmax, which fits the file's narrow type.
            match &mut out.weights {
                LayerWeights::I16 { q, scales } => {
                    q.iter_mut().zip(&layer.q).for_each(|(d, &v)| *d = v as i16);
                    scales
                        .iter_mut()
                        .zip(&layer.scales)
                        .for_each(|(d, &v)| *d = v as f32);
                }
                LayerWeights::I8 { q, scales } => {
                    q.iter_mut().zip(&layer.q).for_each(|(d, &v)| *d = v as i8);
                    scales
                        .iter_mut()
                        .zip(&layer.scales)
                        .for_each(|(d, &v)| *d = v as f32);
                }
                LayerWeights::F32(_) => {}
            }
            out.biases = layer.b.iter().map(|&b| b as f32).collect();
        }
        file
    }
}

mod refine;
#[cfg(test)]
mod tests;
