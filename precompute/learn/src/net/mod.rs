//! Network export: a trained [`Mlp`] → the `.dwn` bytes the runtime loads (ARCHITECTURE.md step 9),
//! in f32 (the reference) or with i16 / i8 weights and per-output-channel scales
//! ([`quantize`]).
//!
//! The layout and every rule the file must satisfy are the runtime's
//! (`deepwarp_runtime::net`): this module narrows the host's `f64` network to `f32` — the one
//! place it does so — quantizes, encodes, and then **loads the bytes with the runtime's own
//! validator** before returning them, so a file this writer produces is one the runtime
//! accepts. [`NetFile::from_bytes`] reads a file back (for tests and tools), again after the
//! runtime's validation.

pub mod provenance;
pub mod rounding;
mod tune;

use std::path::Path;

use deepwarp_runtime::net::{
    self as rt, INPUTS, MAX_LAYERS, MAX_WIDTH, NET_PREAMBLE_LEN, NORM_FLOATS, NetError, NetHeader,
    OUTPUTS, VALUE_LIMIT, net_preamble,
};
pub use deepwarp_runtime::net::{CorrectionBase, MaterialTag, WeightKind};

pub use crate::quantize::{self, quantize_row};
use crate::train::{Dataset, Mlp};
use deepwarp_fem::material::MaterialKind;
pub use provenance::Provenance;
pub use rounding::{RoundingConfig, RoundingFit, fit_rounding};
pub use tune::{I8Fit, I8Start, I8Tuning, TuneError, WeightFile, fit_i8, tune_i8, weight_file};

/// The runtime tag of a host material (`None` for linear elasticity, which needs no network).
pub fn material_tag(kind: MaterialKind) -> Option<MaterialTag> {
    match kind {
        MaterialKind::Linear => None,
        MaterialKind::Corotational => Some(MaterialTag::Corotational),
        MaterialKind::Stvk => Some(MaterialTag::Stvk),
        MaterialKind::NeoHookean => Some(MaterialTag::NeoHookean),
    }
}

/// `file` with its weights stored as `kind`: per-output-channel quantization of the f32
/// weights ([`quantize_row`]). A file already of `kind` is returned as is.
///
/// # Errors
/// [`NetFileError::Shape`] for a quantized file asked for another kind: quantized weights
/// cannot be requantized faithfully.
pub fn requantize(mut file: NetFile, kind: WeightKind) -> Result<NetFile, NetFileError> {
    if file.kind() == kind {
        return Ok(file);
    }
    if file.kind() != WeightKind::F32 {
        return Err(NetFileError::Shape(format!(
            "{} weights cannot be requantized to {kind}",
            file.kind()
        )));
    }
    for layer in &mut file.layers {
        let (n_in, n_out) = (layer.inputs, layer.outputs);
        let mut q = Vec::with_capacity(n_in * n_out);
        let mut scales = Vec::with_capacity(n_out);
        for o in 0..n_out {
            let row: Vec<f64> = (0..n_in).map(|j| layer.weights.value(n_in, o, j)).collect();
            let (qr, s) = quantize_row(&row, kind.qmax());
            q.extend(qr);
            scales.push(s);
        }
        // |q| ≤ qmax, which fits the narrow type.
        layer.weights = match kind {
            WeightKind::I16 => LayerWeights::I16 {
                q: q.iter().map(|&v| v as i16).collect(),
                scales,
            },
            _ => LayerWeights::I8 {
                q: q.iter().map(|&v| v as i8).collect(),
                scales,
            },
        };
    }
    Ok(file)
}

/// One layer's weights as stored: row-major `outputs × inputs`.
#[derive(Clone, Debug, PartialEq)]
pub enum LayerWeights {
    /// f32 weights.
    F32(Vec<f32>),
    /// i16 weights, W_oj = scales\[o\] · q\[o · inputs + j\].
    I16 {
        /// Quantized weights (never −32768).
        q: Vec<i16>,
        /// One positive scale per output channel.
        scales: Vec<f32>,
    },
    /// i8 weights, W_oj = scales\[o\] · q\[o · inputs + j\].
    I8 {
        /// Quantized weights (never −128).
        q: Vec<i8>,
        /// One positive scale per output channel.
        scales: Vec<f32>,
    },
}

impl LayerWeights {
    /// The weight kind.
    pub fn kind(&self) -> WeightKind {
        match self {
            Self::F32(_) => WeightKind::F32,
            Self::I16 { .. } => WeightKind::I16,
            Self::I8 { .. } => WeightKind::I8,
        }
    }

    /// Weight (o, j) as the runtime sees it (`s_o · Q_oj` for quantized kinds), in f64.
    pub fn value(&self, inputs: usize, o: usize, j: usize) -> f64 {
        let i = o * inputs + j;
        match self {
            Self::F32(w) => f64::from(w[i]),
            Self::I16 { q, scales } => f64::from(scales[o]) * f64::from(q[i]),
            Self::I8 { q, scales } => f64::from(scales[o]) * f64::from(q[i]),
        }
    }

    fn len(&self) -> usize {
        match self {
            Self::F32(w) => w.len(),
            Self::I16 { q, .. } => q.len(),
            Self::I8 { q, .. } => q.len(),
        }
    }

    fn scales(&self) -> &[f32] {
        match self {
            Self::F32(_) => &[],
            Self::I16 { scales, .. } | Self::I8 { scales, .. } => scales,
        }
    }
}

/// One dense layer of a network file.
#[derive(Clone, Debug, PartialEq)]
pub struct NetLayer {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// The weights.
    pub weights: LayerWeights,
    /// One bias per output.
    pub biases: Vec<f32>,
}

/// The normalisation and guard ranges, narrowed to f32 (see [`crate::train::Normalisation`]).
#[derive(Clone, Debug, PartialEq)]
pub struct NetNormalisation {
    /// μ_in.
    pub input_mean: [f32; INPUTS],
    /// σ_in (> 0).
    pub input_std: [f32; INPUTS],
    /// Training minimum per feature.
    pub feature_min: [f32; INPUTS],
    /// Training maximum per feature.
    pub feature_max: [f32; INPUTS],
    /// μ_out.
    pub output_mean: [f32; OUTPUTS],
    /// σ_out (> 0).
    pub output_std: [f32; OUTPUTS],
    /// B, the bound on |δu|.
    pub output_bound: f32,
}

impl NetNormalisation {
    fn floats(&self) -> impl Iterator<Item = f32> + '_ {
        self.input_mean
            .iter()
            .chain(&self.input_std)
            .chain(&self.feature_min)
            .chain(&self.feature_max)
            .chain(&self.output_mean)
            .chain(&self.output_std)
            .chain(std::iter::once(&self.output_bound))
            .copied()
    }
}

/// A network file's contents.
#[derive(Clone, Debug, PartialEq)]
pub struct NetFile {
    /// The material the network was trained for.
    pub material: MaterialTag,
    /// What the correction is added to: the linear ũ or modal warping's W_MW(w) ũ.
    pub base: CorrectionBase,
    /// Normalisation and guard.
    pub norm: NetNormalisation,
    /// Dense layers, input first; all of one [`WeightKind`].
    pub layers: Vec<NetLayer>,
    /// Host-only metadata (e.g. the training provenance as JSON); the runtime skips it.
    pub metadata: Vec<u8>,
}

/// Why a network could not be exported or read.
#[derive(Debug, thiserror::Error)]
pub enum NetFileError {
    /// A value is not finite in f32, or outside the range the runtime accepts.
    #[error("network {0} has a value that is not finite in f32 or is out of range")]
    Value(&'static str),
    /// The layer shapes do not chain 8 → … → 3 within the runtime's limits.
    #[error("invalid network shape: {0}")]
    Shape(String),
    /// The runtime's validator rejected the bytes (for a writer this is a bug; for a reader,
    /// a bad file).
    #[error("invalid network file: {0}")]
    Runtime(NetError),
    /// Writing or reading the file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
}

fn narrow<const N: usize>(x: &[f64; N]) -> [f32; N] {
    x.map(|v| v as f32)
}

impl NetFile {
    /// A warning when the body is held by several anchor groups (`data`'s hold reaches above
    /// 0) but the network never saw one (its training range of the hold is [0, 0]): its guard
    /// then clamps the hold to 0, and the correction is a cantilever's. `None` otherwise.
    pub fn hold_warning(&self, data: &crate::features::StaticNodeData) -> Option<String> {
        let hold = crate::features::HOLD;
        let body = data.hold_max();
        let trained = self.norm.feature_max[hold];
        (body > 0.0 && trained <= 0.0).then(|| {
            format!(
                "the body has several anchor groups (hold up to {body:.2}) but the network was \
                 trained on bodies with one (hold range [0, 0]): its correction ignores the \
                 second group; train it on data with several (`train --data` repeated)"
            )
        })
    }

    /// Narrows `mlp` to f32 and stores its weights as `kind` (quantizing per output channel
    /// for i16 and i8).
    ///
    /// # Errors
    /// [`NetFileError::Value`] if a value is not finite after narrowing, or
    /// [`NetFileError::Shape`] for an architecture the runtime cannot hold.
    pub fn from_mlp(
        mlp: &Mlp,
        kind: WeightKind,
        material: MaterialTag,
    ) -> Result<Self, NetFileError> {
        let n = &mlp.norm;
        let norm = NetNormalisation {
            input_mean: narrow(&n.input_mean),
            input_std: narrow(&n.input_std),
            feature_min: narrow(&n.feature_min),
            feature_max: narrow(&n.feature_max),
            output_mean: narrow(&n.output_mean),
            output_std: narrow(&n.output_std),
            output_bound: n.output_bound as f32,
        };
        let layers = mlp
            .layers
            .iter()
            .map(|l| {
                let weights = match kind {
                    WeightKind::F32 => LayerWeights::F32(l.w.iter().map(|&w| w as f32).collect()),
                    WeightKind::I16 | WeightKind::I8 => {
                        let mut q = Vec::with_capacity(l.w.len());
                        let mut scales = Vec::with_capacity(l.outputs);
                        for o in 0..l.outputs {
                            let (qr, s) = quantize_row(l.row(o), kind.qmax());
                            q.extend(qr);
                            scales.push(s);
                        }
                        // |q| ≤ qmax, which fits the narrow type.
                        if kind == WeightKind::I16 {
                            LayerWeights::I16 {
                                q: q.iter().map(|&v| v as i16).collect(),
                                scales,
                            }
                        } else {
                            LayerWeights::I8 {
                                q: q.iter().map(|&v| v as i8).collect(),
                                scales,
                            }
                        }
                    }
                };
                NetLayer {
                    inputs: l.inputs,
                    outputs: l.outputs,
                    weights,
                    biases: l.b.iter().map(|&b| b as f32).collect(),
                }
            })
            .collect();
        let file = Self {
            material,
            base: CorrectionBase::Linear,
            norm,
            layers,
            metadata: Vec::new(),
        };
        file.check()?;
        Ok(file)
    }

    /// The weight kind (of the first layer; [`Self::to_bytes`] requires all to agree).
    pub fn kind(&self) -> WeightKind {
        self.layers
            .first()
            .map_or(WeightKind::F32, |l| l.weights.kind())
    }

    /// Layer widths, 8 first and 3 last.
    pub fn sizes(&self) -> Vec<usize> {
        let mut s = vec![self.layers.first().map_or(0, |l| l.inputs)];
        s.extend(self.layers.iter().map(|l| l.outputs));
        s
    }

    fn check(&self) -> Result<(), NetFileError> {
        let sizes = self.sizes();
        let shape = |m: &str| Err(NetFileError::Shape(format!("{m} (sizes {sizes:?})")));
        if self.layers.is_empty() || self.layers.len() > MAX_LAYERS {
            return shape("1 to 8 layers");
        }
        if sizes[0] != INPUTS || sizes[sizes.len() - 1] != OUTPUTS {
            return shape("inputs must be 8 and outputs 3");
        }
        if sizes.iter().any(|&s| s == 0 || s > MAX_WIDTH) {
            return shape("widths must be 1..=64");
        }
        let kind = self.kind();
        for (l, pair) in self.layers.iter().zip(sizes.windows(2)) {
            if l.inputs != pair[0]
                || l.weights.kind() != kind
                || l.weights.len() != l.inputs * l.outputs
                || l.biases.len() != l.outputs
                || l.weights.scales().len() != if kind.quantized() { l.outputs } else { 0 }
            {
                return shape("layers do not chain or arrays have the wrong length");
            }
        }
        let ok = |v: f32| v.is_finite() && v.abs() <= VALUE_LIMIT;
        if !self.norm.floats().all(ok) {
            return Err(NetFileError::Value("normalisation"));
        }
        for l in &self.layers {
            if let LayerWeights::F32(w) = &l.weights
                && !w.iter().all(|&v| ok(v))
            {
                return Err(NetFileError::Value("weights"));
            }
            if !l.weights.scales().iter().all(|&v| ok(v) && v > 0.0) {
                return Err(NetFileError::Value("scales"));
            }
            if !l.biases.iter().all(|&v| ok(v)) {
                return Err(NetFileError::Value("biases"));
            }
        }
        Ok(())
    }

    /// Encodes the file, then loads it with the runtime's validator.
    ///
    /// # Errors
    /// As [`Self::check`]'s rules ([`NetFileError::Shape`], [`NetFileError::Value`]), or
    /// [`NetFileError::Runtime`] if the runtime rejects the result (a σ or bound that is zero
    /// in f32, a normalised range beyond the runtime's limit).
    pub fn to_bytes(&self) -> Result<Vec<u8>, NetFileError> {
        self.check()?;
        let sizes = self.sizes();
        let mut header_sizes = [0u16; MAX_LAYERS + 1];
        for (d, &s) in header_sizes.iter_mut().zip(&sizes) {
            *d = s as u16; // ≤ 64, checked
        }
        let header = NetHeader {
            kind: self.kind() as u8,
            material: self.material as u8,
            layers: self.layers.len() as u8,
            sizes: header_sizes,
            metadata_bytes: u32::try_from(self.metadata.len())
                .map_err(|_| NetFileError::Shape("metadata too long".into()))?,
            base: self.base as u8,
        };
        let mut buf = [0u8; NetHeader::MAX_ENCODED_LEN];
        let head = header
            .encode(&mut buf)
            .ok_or_else(|| NetFileError::Shape("header does not encode".into()))?;
        let mut payload = head.to_vec();
        for v in self.norm.floats() {
            payload.extend_from_slice(&v.to_le_bytes());
        }
        for l in &self.layers {
            match &l.weights {
                LayerWeights::F32(w) => w
                    .iter()
                    .for_each(|v| payload.extend_from_slice(&v.to_le_bytes())),
                LayerWeights::I16 { q, .. } => q
                    .iter()
                    .for_each(|v| payload.extend_from_slice(&v.to_le_bytes())),
                LayerWeights::I8 { q, .. } => q
                    .iter()
                    .for_each(|v| payload.extend_from_slice(&v.to_le_bytes())),
            }
            for v in l.weights.scales().iter().chain(&l.biases) {
                payload.extend_from_slice(&v.to_le_bytes());
            }
        }
        payload.extend_from_slice(&self.metadata);
        let pre = net_preamble(&payload)
            .ok_or_else(|| NetFileError::Shape("payload longer than 4 GiB".into()))?;
        let mut bytes = pre.to_vec();
        bytes.extend_from_slice(&payload);
        validate(&bytes)?;
        Ok(bytes)
    }

    /// Reads a file produced by [`Self::to_bytes`], after the runtime's full validation.
    ///
    /// # Errors
    /// [`NetFileError::Runtime`] for anything the runtime rejects.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, NetFileError> {
        validate(bytes)?;
        let bad = || NetFileError::Runtime(NetError::BadHeader);
        let payload = bytes.get(NET_PREAMBLE_LEN..).ok_or_else(bad)?;
        let version = u16::from_le_bytes([bytes[4], bytes[5]]);
        let (h, mut rest) = NetHeader::decode_version(payload, version).ok_or_else(bad)?;
        let mut take = |n: usize| -> Result<&[u8], NetFileError> {
            let (a, b) = rest.split_at_checked(n).ok_or_else(bad)?;
            rest = b;
            Ok(a)
        };
        let f32s = |b: &[u8]| -> Vec<f32> {
            b.chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect()
        };
        let norm_f = f32s(take(4 * NORM_FLOATS)?);
        let arr = |at: usize| -> [f32; INPUTS] { std::array::from_fn(|k| norm_f[at + k]) };
        let arr3 = |at: usize| -> [f32; OUTPUTS] { std::array::from_fn(|k| norm_f[at + k]) };
        let norm = NetNormalisation {
            input_mean: arr(0),
            input_std: arr(INPUTS),
            feature_min: arr(2 * INPUTS),
            feature_max: arr(3 * INPUTS),
            output_mean: arr3(4 * INPUTS),
            output_std: arr3(4 * INPUTS + OUTPUTS),
            output_bound: norm_f[NORM_FLOATS - 1],
        };
        let kind = WeightKind::from_tag(h.kind).ok_or_else(bad)?;
        let layers_n = usize::from(h.layers);
        let mut layers = Vec::with_capacity(layers_n);
        for l in 0..layers_n {
            let (inputs, outputs) = (usize::from(h.sizes[l]), usize::from(h.sizes[l + 1]));
            let count = inputs * outputs;
            let wb = take(count * kind.bytes_per_weight())?;
            let mut scales = || -> Result<Vec<f32>, NetFileError> { Ok(f32s(take(4 * outputs)?)) };
            let weights = match kind {
                WeightKind::F32 => LayerWeights::F32(f32s(wb)),
                WeightKind::I16 => LayerWeights::I16 {
                    q: wb
                        .chunks_exact(2)
                        .map(|c| i16::from_le_bytes([c[0], c[1]]))
                        .collect(),
                    scales: scales()?,
                },
                WeightKind::I8 => LayerWeights::I8 {
                    q: wb.iter().map(|&b| b as i8).collect(),
                    scales: scales()?,
                },
            };
            let biases = f32s(take(4 * outputs)?);
            layers.push(NetLayer {
                inputs,
                outputs,
                weights,
                biases,
            });
        }
        let metadata = rest.to_vec();
        Ok(Self {
            material: MaterialTag::from_tag(h.material).ok_or_else(bad)?,
            base: CorrectionBase::from_tag(h.base).ok_or_else(bad)?,
            norm,
            layers,
            metadata,
        })
    }

    /// Writes [`Self::to_bytes`] to `path` (nothing is written if encoding fails).
    ///
    /// # Errors
    /// Encoding errors, or [`NetFileError::Io`].
    pub fn write(&self, path: &Path) -> Result<(), NetFileError> {
        let bytes = self.to_bytes()?;
        std::fs::write(path, bytes).map_err(|source| NetFileError::Io {
            path: path.display().to_string(),
            source,
        })
    }

    /// Reads and validates a `.dwn` file.
    ///
    /// # Errors
    /// [`NetFileError::Io`] or any [`Self::from_bytes`] error.
    pub fn read(path: &Path) -> Result<Self, NetFileError> {
        let bytes = std::fs::read(path).map_err(|source| NetFileError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_bytes(&bytes)
    }

    /// Relative L2 error of [`NetFile::forward`] against the targets of `data` (a sample whose
    /// features are not finite counts as a zero prediction).
    pub fn relative_error(&self, data: &Dataset) -> f64 {
        let (mut num, mut den) = (0.0f64, 0.0f64);
        for (x, y) in data.features.iter().zip(&data.targets) {
            let p = self.forward(x).unwrap_or([0.0; OUTPUTS]);
            for k in 0..OUTPUTS {
                let d = p[k] - f64::from(y[k]);
                num += d * d;
                den += f64::from(y[k]) * f64::from(y[k]);
            }
        }
        (num / den.max(f64::MIN_POSITIVE)).sqrt()
    }

    /// The features clamped to the training range and normalised, as the first layer sees
    /// them; `None` for a non-finite feature.
    pub fn normalised_input(&self, features: &[f32; INPUTS]) -> Option<[f64; INPUTS]> {
        if !features.iter().all(|v| v.is_finite()) {
            return None;
        }
        let n = &self.norm;
        Some(std::array::from_fn(|k| {
            let v = features[k].max(n.feature_min[k]).min(n.feature_max[k]);
            (f64::from(v) - f64::from(n.input_mean[k])) / f64::from(n.input_std[k])
        }))
    }

    /// The file's network evaluated on the host in f64 with the runtime's semantics (guard,
    /// `s_o · Q_oj` weights): the reference the runtime's forward pass is tested against.
    /// `None` for a non-finite feature.
    pub fn forward(&self, features: &[f32; INPUTS]) -> Option<[f64; OUTPUTS]> {
        let n = &self.norm;
        let mut cur = self.normalised_input(features)?.to_vec();
        let last = self.layers.len() - 1;
        for (li, l) in self.layers.iter().enumerate() {
            cur = (0..l.outputs)
                .map(|o| {
                    let z = f64::from(l.biases[o])
                        + (0..l.inputs)
                            .map(|j| l.weights.value(l.inputs, o, j) * cur[j])
                            .sum::<f64>();
                    if li < last { z.tanh() } else { z }
                })
                .collect();
        }
        let mut d: [f64; OUTPUTS] = std::array::from_fn(|c| {
            f64::from(n.output_mean[c]) + f64::from(n.output_std[c]) * cur[c]
        });
        let norm = d.iter().map(|v| v * v).sum::<f64>().sqrt();
        let b = f64::from(n.output_bound);
        if norm > b {
            d.iter_mut().for_each(|v| *v *= b / norm);
        }
        // The output is relative to |ũ| (feature 0, at most its training maximum): zero at rest.
        let scale = f64::from(features[0].min(n.feature_max[0]).max(0.0));
        Some(d.map(|v| v * scale))
    }
}

/// Loads `bytes` with the runtime into scratch storage: the single source of truth for what
/// a valid file is.
fn validate(bytes: &[u8]) -> Result<(), NetFileError> {
    let need = rt::required_storage(bytes).map_err(NetFileError::Runtime)?;
    let mut reals = vec![0.0f32; need.reals];
    let mut i16s = vec![0i16; need.i16s];
    let mut i8s = vec![0i8; need.i8s];
    rt::Net::load(bytes, &mut reals, &mut i16s, &mut i8s)
        .map(|_| ())
        .map_err(NetFileError::Runtime)
}

#[cfg(test)]
mod tests;
