//! The per-node correction network: a small MLP `δu = N(features)` evaluated node by node
//! (paper §3.3, Fig. 4; ARCHITECTURE.md step 11e), loaded from a validated `.dwn` file into caller
//! storage.
//!
//! With L dense layers of widths n_0 = 8 → n_1 → … → n_L = 3:
//!
//! ```text
//! x_0 = (clamp(f, f_min, f_max) − μ_in) / σ_in           (8 features, normalised)
//! x_l = tanh(W_l x_{l−1} + b_l),   l = 1 … L−1              (hidden layers, [`tanh`])
//! z   = W_L x_{L−1} + b_L                                   (linear output)
//! δu  = sat(μ_out + σ_out ⊙ z),  sat(y) = y · min(1, B / |y|)
//! ```
//!
//! Quantized layers store `W = diag(s) Q` with integer Q (i16 or i8) and one positive scale
//! per output channel (symmetric, `s_o = max_j |W_oj| / 32767` or `/ 127`); activations stay
//! `f32`, so a row is `y_o = s_o · Σ_j Q_oj x_j + b_o`: the integer weights are widened
//! exactly to f32, the sum accumulates in f32 and the scale is applied once per row. (Integer
//! accumulation would need the activations quantized too, which costs accuracy for no gain on
//! a CPU core: the network is 450 weights, always in L1.)
//!
//! # The guard beyond the training range
//! A network is only trustworthy where it was trained. Every input feature is clamped to the
//! range `[f_min, f_max]` seen in training before normalisation, so the hidden layers never see
//! an extrapolated input; the network's output y (the correction *relative to |ũ|*, see below)
//! is saturated to `|y| ≤ B`, B stored in the file (the host writes 1.5 × the largest
//! |δu| / |ũ| in the training targets); and δu = s · y with s = |ũ| (feature 0) capped at its
//! training maximum (so s = 0 at rest), so |δu| ≤ B · f_max\[0\] ([`Net::correction_bound`]). All are cheap (8 clamps,
//! one norm, one multiply) and together make the correction bounded for any finite input.
//!
//! # Why the output is relative to |ũ|
//! A network that predicts δu itself carries an absolute error (its bias) that does not vanish
//! as the load does, so at small loads it dwarfs the motion (measured in `docs/training.md`).
//! The correction of a physical warp vanishes with the displacement (δu = O(|ũ|²) for small
//! ũ), so the network learns δu / |ũ| and the runtime multiplies back: the error is then
//! relative to the motion. Version 0
//! files (absolute outputs) and version 1 files (seven inputs, no hold) are rejected rather
//! than misread. A NaN or infinite input
//! returns [`ForwardError::NonFiniteInput`] and a **zero** correction (the base stands) —
//! never NaN.
//!
//! # What the correction is added to
//! The header's [`CorrectionBase`]: the linear ũ (the paper's, and every version 2 file), or
//! modal warping's W_MW(w) ũ (paper eq. 4), which the runtime computes per node from the same
//! stencil rotation w the features use (`crate::correction::modal_warp_delta`). The forward
//! pass itself is the same; the base is added by the correction around it.
//!
//! # Layout (`.dwn`, format version 3, all little-endian)
//!
//! | bytes | field |
//! |---|---|
//! | 0..4 | magic `DWN\0` ([`NET_MAGIC`]) |
//! | 4..6 | format version, `u16` ([`NET_FORMAT_VERSION`]; version 2 is read too: the header without its `base`, a correction of the linear ũ) |
//! | 6..8 | reserved, must be 0 |
//! | 8..12 | payload length in bytes, `u32` (the file is exactly 16 + this long) |
//! | 12..16 | CRC-32/IEEE of the payload ([`crate::crc32`]) |
//! | 16.. | payload: postcard [`NetHeader`], normalisation, layers, metadata |
//!
//! Normalisation, 39 × f32: μ_in (8), σ_in (8, > 0), f_min (8), f_max (8, ≥ f_min), μ_out (3),
//! σ_out (3, > 0), B (1, > 0). Then for each layer l (n_in → n_out), in order: weights
//! n_out × n_in row-major (f32, i16 or i8 by the header's kind), scales f32 × n_out (i16 and
//! i8 only), biases f32 × n_out. Then `metadata_bytes` of host-only metadata.
//!
//! # Validation
//! [`Net::load`] rejects, as a [`NetError`] and never a panic: short or long input, bad magic,
//! other versions, nonzero reserved bytes, a CRC mismatch, a header that does not decode, an
//! unknown kind, material or base tag, a kind whose cargo feature is off, a layer count outside
//! 1 ..= [`MAX_LAYERS`], a width outside 1 ..= [`MAX_WIDTH`], sizes that do not start at 8 and
//! end at 3, storage smaller than [`required_storage`], any NaN or infinity, σ, scales or B
//! ≤ 0, f_min > f_max, any float above [`VALUE_LIMIT`] in magnitude, and a normalised training
//! range above [`VALUE_LIMIT`]. These bounds keep every sum of the forward pass finite (with
//! widths ≤ 64 the largest is below 1e20), so after a successful load the forward pass has no
//! failure mode other than a non-finite input.

mod activation;
mod error;
mod format;

pub use activation::tanh;
/// The fast tanh's constants, for the batched copy in `crate::batch::math`.
pub(crate) use activation::{C1, C2, C3, C4, C5, SATURATE, TWO_LOG2_E};
pub use error::{ForwardError, NetError, NetSection};
pub use format::{NET_PREAMBLE_LEN, NetHeader, NetStorage, net_preamble};
pub(crate) use format::{Shape, parse as parse_file};

use core::fmt;
use format::{Bytes, parse};

/// Magic bytes that open every network file (`.dwn`).
pub const NET_MAGIC: [u8; 4] = *b"DWN\0";

/// The network format version this runtime writes; it reads this one and version 2 (the same
/// layout without the header's base: a correction of the linear ũ).
pub const NET_FORMAT_VERSION: u16 = 3;

/// Input features per node (paper §3.3), in the order of the host's
/// `deepwarp_learn::features::FEATURE_NAMES` and of the correction's feature vector:
/// `[|ũ|, |w|, ∠(ũ, w), g, p, d, ν, h]` (|ũ| in unit-sphere units, g the geodesic, p the
/// potential, d the digression, ν Poisson's ratio, h the hold: how evenly two anchor groups
/// hold the node, 0 with one group).
pub const INPUTS: usize = 8;

/// Outputs per node: δu in the aligned frame.
pub const OUTPUTS: usize = 3;

/// Largest layer width; the forward pass keeps two activation vectors of this size on the
/// stack (2 × 256 bytes).
pub const MAX_WIDTH: usize = 64;

/// Largest number of dense layers.
pub const MAX_LAYERS: usize = 8;

/// Largest magnitude of any stored float and of the normalised training range. With widths
/// ≤ [`MAX_WIDTH`] and |tanh| ≤ 1 every pre-activation stays below 64 · 32767 · 1e6 · 1e6
/// + 1e6 ≈ 2e18 and the output below 1e32, far from `f32::MAX`.
pub const VALUE_LIMIT: f32 = 1e6;

/// Floats of normalisation at the start of the arrays.
pub const NORM_FLOATS: usize = 4 * INPUTS + 2 * OUTPUTS + 1;

/// What the network's correction is added to (the header's `base`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
pub enum CorrectionBase {
    /// The linear displacement: u = ũ + δu (the paper's).
    #[default]
    Linear = 0,
    /// Modal warping's displacement (paper eq. 4, static form): u = W_MW(w) ũ + δu with
    /// W_MW(w) = I + a \[w\]× + b \[w\]×², w the node's stencil rotation vector — where the guard
    /// saturates the correction, modal warping's answer stands instead of linear's.
    ModalWarping = 1,
}

impl CorrectionBase {
    /// The base with header tag `tag`.
    pub const fn from_tag(tag: u8) -> Option<Self> {
        match tag {
            0 => Some(Self::Linear),
            1 => Some(Self::ModalWarping),
            _ => None,
        }
    }
}

/// How the weights are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum WeightKind {
    /// `f32` weights: the reference.
    F32 = 0,
    /// `i16` weights with one `f32` scale per output channel.
    I16 = 1,
    /// `i8` weights with one `f32` scale per output channel.
    I8 = 2,
}

impl WeightKind {
    /// The kind with header tag `tag`.
    pub const fn from_tag(tag: u8) -> Option<Self> {
        match tag {
            0 => Some(Self::F32),
            1 => Some(Self::I16),
            2 => Some(Self::I8),
            _ => None,
        }
    }

    /// Whether this build's cargo features can evaluate this kind.
    pub const fn enabled(self) -> bool {
        match self {
            Self::F32 => cfg!(feature = "net-f32"),
            Self::I16 => cfg!(feature = "net-i16"),
            Self::I8 => cfg!(feature = "net-i8"),
        }
    }

    /// Bytes per stored weight.
    pub const fn bytes_per_weight(self) -> usize {
        match self {
            Self::F32 => 4,
            Self::I16 => 2,
            Self::I8 => 1,
        }
    }

    /// Whether the weights carry per-channel scales.
    pub const fn quantized(self) -> bool {
        !matches!(self, Self::F32)
    }

    /// The largest integer magnitude a quantized weight uses (symmetric range), 0 for f32.
    pub const fn qmax(self) -> i32 {
        match self {
            Self::F32 => 0,
            Self::I16 => i16::MAX as i32,
            Self::I8 => i8::MAX as i32,
        }
    }
}

impl fmt::Display for WeightKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::F32 => "f32",
            Self::I16 => "i16",
            Self::I8 => "i8",
        })
    }
}

/// The material law a network was trained for (one network per material, paper §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum MaterialTag {
    /// Not recorded (synthetic or test networks).
    Unspecified = 0,
    /// Co-rotational linear elasticity.
    Corotational = 1,
    /// St. Venant–Kirchhoff.
    Stvk = 2,
    /// Compressible Neo-Hookean.
    NeoHookean = 3,
}

impl MaterialTag {
    /// The material with header tag `tag`.
    pub const fn from_tag(tag: u8) -> Option<Self> {
        match tag {
            0 => Some(Self::Unspecified),
            1 => Some(Self::Corotational),
            2 => Some(Self::Stvk),
            3 => Some(Self::NeoHookean),
            _ => None,
        }
    }
}

/// The caller storage [`Net::load`] needs for the network in `bytes`, after checking its
/// preamble, CRC and header (the arrays are checked by [`Net::load`]).
///
/// # Errors
/// Any [`NetError`] that needs only the preamble and header to detect.
pub fn required_storage(bytes: &[u8]) -> Result<NetStorage, NetError> {
    parse(bytes).map(|(shape, _)| shape.storage())
}

/// Every layer's weights, concatenated in layer order, each layer input-major (`n_in` columns
/// of `n_out`, the order [`Net`] evaluates in): the network section of a model asset, borrowed
/// in place.
#[derive(Clone, Copy, Debug)]
pub(crate) enum WeightArray<'a> {
    F32(&'a [f32]),
    I16(&'a [i16]),
    I8(&'a [i8]),
}

/// A network as a model asset stores it: its shape (as a `.dwn` header, metadata 0), the
/// normalisation in file order ([`NORM_FLOATS`]), and the weights, per-channel scales
/// (quantized kinds only) and biases of every layer, each concatenated in layer order.
#[derive(Clone, Copy, Debug)]
pub(crate) struct NetParts<'a> {
    pub header: NetHeader,
    pub normalisation: &'a [f32],
    pub weights: WeightArray<'a>,
    pub scales: &'a [f32],
    pub biases: &'a [f32],
}

/// One layer's weights, transposed at load to input-major order (`n_in` columns of `n_out`)
/// so the forward pass is a sequence of contiguous multiply-adds over the outputs, which
/// vectorises without reassociating a dot product.
#[derive(Clone, Copy, Debug)]
enum Weights<'a> {
    /// Layer slot unused.
    Empty,
    #[cfg(feature = "net-f32")]
    F32(&'a [f32]),
    #[cfg(feature = "net-i16")]
    I16(&'a [i16]),
    #[cfg(feature = "net-i8")]
    I8(&'a [i8]),
}

/// One layer's weights as stored for the forward pass: input-major, weight (o, j) of an
/// `outputs × inputs` layer at `j · outputs + o`.
#[derive(Clone, Copy, Debug)]
#[non_exhaustive]
pub enum LayerWeights<'a> {
    /// f32 weights.
    #[cfg(feature = "net-f32")]
    F32(&'a [f32]),
    /// i16 weights; W_oj = scales\[o\] · q.
    #[cfg(feature = "net-i16")]
    I16(&'a [i16]),
    /// i8 weights; W_oj = scales\[o\] · q.
    #[cfg(feature = "net-i8")]
    I8(&'a [i8]),
}

/// A read-only view of one dense layer ([`Net::layer`]).
#[derive(Clone, Copy, Debug)]
pub struct LayerView<'a> {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// The weights, input-major.
    pub weights: LayerWeights<'a>,
    /// One scale per output for quantized kinds, empty for f32.
    pub scales: &'a [f32],
    /// One bias per output.
    pub biases: &'a [f32],
}

#[derive(Clone, Copy, Debug)]
struct Layer<'a> {
    n_out: usize,
    weights: Weights<'a>,
    /// Per-output scales (empty for f32).
    scales: &'a [f32],
    biases: &'a [f32],
}

const EMPTY_LAYER: Layer<'static> = Layer {
    n_out: 0,
    weights: Weights::Empty,
    scales: &[],
    biases: &[],
};

/// A loaded, validated network borrowing its weights from caller storage.
///
/// Loading copies the arrays out of the file (transposing the weights); the file bytes are not
/// needed afterwards. [`Net::forward`] allocates nothing and cannot panic.
#[derive(Clone, Copy, Debug)]
pub struct Net<'a> {
    kind: WeightKind,
    material: MaterialTag,
    base: CorrectionBase,
    layers: usize,
    sizes: [usize; MAX_LAYERS + 1],
    input_mean: [f32; INPUTS],
    input_std: [f32; INPUTS],
    feature_min: [f32; INPUTS],
    feature_max: [f32; INPUTS],
    output_mean: [f32; OUTPUTS],
    output_std: [f32; OUTPUTS],
    output_bound: f32,
    layer: [Layer<'a>; MAX_LAYERS],
}

fn take<'a, T>(buf: &mut &'a mut [T], n: usize) -> Result<&'a mut [T], NetError> {
    let whole = core::mem::take(buf);
    let (head, tail) = whole
        .split_at_mut_checked(n)
        .ok_or(NetError::StorageTooSmall)?;
    *buf = tail;
    Ok(head)
}

/// Reads an `n_out × n_in` row-major block of `W`-sized little-endian weights into `dst`
/// transposed (input-major), checking each with `check`.
fn read_transposed<W: Copy, const B: usize>(
    src: &[u8],
    n_in: usize,
    n_out: usize,
    dst: &mut [W],
    decode: impl Fn([u8; B]) -> W,
    check: impl Fn(W) -> Result<(), NetError>,
) -> Result<(), NetError> {
    for (o, row) in src.chunks_exact(n_in * B).enumerate() {
        for (j, bytes) in row.chunks_exact(B).enumerate() {
            let mut b = [0u8; B];
            b.copy_from_slice(bytes);
            let w = decode(b);
            check(w)?;
            *dst.get_mut(j * n_out + o)
                .ok_or(NetError::StorageTooSmall)? = w;
        }
    }
    Ok(())
}

impl<'a> Net<'a> {
    /// Validates the network in `bytes` and copies it into the caller's storage: `reals`,
    /// `i16s` and `i8s` at least as long as [`required_storage`] says (pass `&mut []` for a
    /// type the network does not use).
    ///
    /// # Errors
    /// Any [`NetError`]; nothing is kept on failure.
    pub fn load(
        bytes: &[u8],
        reals: &'a mut [f32],
        i16s: &'a mut [i16],
        i8s: &'a mut [i8],
    ) -> Result<Self, NetError> {
        let (shape, arrays) = parse(bytes)?;
        let need = shape.storage();
        if reals.len() < need.reals || i16s.len() < need.i16s || i8s.len() < need.i8s {
            return Err(NetError::StorageTooSmall);
        }
        let mut rd = Bytes::new(arrays);
        let mut norm = [0.0f32; NORM_FLOATS];
        rd.reals(&mut norm, NetSection::Normalisation)?;
        let mut net = Self::with_normalisation(&shape, &norm);
        net.check_normalisation()?;
        let positive = |x: &f32| *x > 0.0;

        let mut reals = reals;
        let mut i16s = i16s;
        let mut i8s = i8s;
        for (slot, (n_in, n_out)) in net.layer.iter_mut().zip(shape.layer_dims()) {
            let count = n_in * n_out;
            let src = rd.take(count * shape.kind.bytes_per_weight())?;
            let weights = match shape.kind {
                #[cfg(feature = "net-f32")]
                WeightKind::F32 => {
                    let dst = take(&mut reals, count)?;
                    read_transposed(src, n_in, n_out, dst, f32::from_le_bytes, |w| {
                        format::check_value(w, NetSection::Weights)
                    })?;
                    Weights::F32(dst)
                }
                #[cfg(feature = "net-i16")]
                WeightKind::I16 => {
                    let dst = take(&mut i16s, count)?;
                    // −32768 is outside the symmetric range the writer uses.
                    read_transposed(src, n_in, n_out, dst, i16::from_le_bytes, |w| {
                        if w == i16::MIN {
                            Err(NetError::OutOfRange(NetSection::Weights))
                        } else {
                            Ok(())
                        }
                    })?;
                    Weights::I16(dst)
                }
                #[cfg(feature = "net-i8")]
                WeightKind::I8 => {
                    let dst = take(&mut i8s, count)?;
                    read_transposed(src, n_in, n_out, dst, i8::from_le_bytes, |w| {
                        if w == i8::MIN {
                            Err(NetError::OutOfRange(NetSection::Weights))
                        } else {
                            Ok(())
                        }
                    })?;
                    Weights::I8(dst)
                }
                #[allow(unreachable_patterns)]
                kind => return Err(NetError::FeatureDisabled(kind)),
            };
            let scales: &'a [f32] = if shape.kind.quantized() {
                let s = take(&mut reals, n_out)?;
                rd.reals(s, NetSection::Scales)?;
                if !s.iter().all(positive) {
                    return Err(NetError::OutOfRange(NetSection::Scales));
                }
                s
            } else {
                &[]
            };
            let biases = take(&mut reals, n_out)?;
            rd.reals(biases, NetSection::Biases)?;
            *slot = Layer {
                n_out,
                weights,
                scales,
                biases,
            };
        }
        // `parse` sized the arrays exactly; anything left means the sizes disagree.
        if !rd.is_empty() {
            return Err(NetError::TrailingBytes);
        }
        let _ = (&mut i16s, &mut i8s);
        Ok(net)
    }

    /// A network of `shape` with normalisation `norm` (in file order) and no layers yet.
    fn with_normalisation(shape: &Shape, norm: &[f32; NORM_FLOATS]) -> Self {
        let mut net = Self {
            kind: shape.kind,
            material: shape.material,
            base: shape.base,
            layers: shape.layers,
            sizes: shape.sizes,
            input_mean: [0.0; INPUTS],
            input_std: [0.0; INPUTS],
            feature_min: [0.0; INPUTS],
            feature_max: [0.0; INPUTS],
            output_mean: [0.0; OUTPUTS],
            output_std: [0.0; OUTPUTS],
            output_bound: 0.0,
            layer: [EMPTY_LAYER; MAX_LAYERS],
        };
        let (a, rest) = norm.split_at(INPUTS);
        net.input_mean.copy_from_slice(a);
        let (a, rest) = rest.split_at(INPUTS);
        net.input_std.copy_from_slice(a);
        let (a, rest) = rest.split_at(INPUTS);
        net.feature_min.copy_from_slice(a);
        let (a, rest) = rest.split_at(INPUTS);
        net.feature_max.copy_from_slice(a);
        let (a, rest) = rest.split_at(OUTPUTS);
        net.output_mean.copy_from_slice(a);
        let (a, rest) = rest.split_at(OUTPUTS);
        net.output_std.copy_from_slice(a);
        net.output_bound = rest.first().copied().unwrap_or(0.0);
        net
    }

    /// The range checks of the normalisation (each value is already finite and within
    /// [`VALUE_LIMIT`]): σ and B positive, f_min ≤ f_max, a bounded normalised training range.
    fn check_normalisation(&self) -> Result<(), NetError> {
        let sec = NetSection::Normalisation;
        let positive = |x: &f32| *x > 0.0;
        if !self.input_std.iter().all(positive)
            || !self.output_std.iter().all(positive)
            || self.output_bound <= 0.0
        {
            return Err(NetError::OutOfRange(sec));
        }
        for k in 0..INPUTS {
            let (lo, hi) = (self.feature_min[k], self.feature_max[k]);
            if lo > hi {
                return Err(NetError::OutOfRange(sec));
            }
            // The normalised training range must be finite and bounded, or a tiny σ could
            // blow a clamped input up to infinity.
            for v in [lo, hi] {
                let x = (v - self.input_mean[k]) / self.input_std[k];
                if !x.is_finite() || x.abs() > VALUE_LIMIT {
                    return Err(NetError::OutOfRange(sec));
                }
            }
        }
        Ok(())
    }

    /// Checks a network borrowed in place from a model asset ([`NetParts`]): the shape as
    /// [`Net::load`] checks a header, then every value as [`Net::load`] checks the file's.
    pub(crate) fn validate_parts(p: &NetParts<'_>) -> Result<(), NetError> {
        let shape = Shape::from_header(&p.header)?;
        let norm: &[f32; NORM_FLOATS] =
            p.normalisation.try_into().map_err(|_| NetError::BadShape)?;
        for &v in norm {
            format::check_value(v, NetSection::Normalisation)?;
        }
        Self::with_normalisation(&shape, norm).check_normalisation()?;
        let weights: usize = shape.layer_dims().map(|(i, o)| i * o).sum();
        let outputs: usize = shape.layer_dims().map(|(_, o)| o).sum();
        let kind_matches = match p.weights {
            WeightArray::F32(w) => shape.kind == WeightKind::F32 && w.len() == weights,
            WeightArray::I16(w) => shape.kind == WeightKind::I16 && w.len() == weights,
            WeightArray::I8(w) => shape.kind == WeightKind::I8 && w.len() == weights,
        };
        let scales = if shape.kind.quantized() { outputs } else { 0 };
        if !kind_matches || p.scales.len() != scales || p.biases.len() != outputs {
            return Err(NetError::BadShape);
        }
        match p.weights {
            WeightArray::F32(w) => {
                for &v in w {
                    format::check_value(v, NetSection::Weights)?;
                }
            }
            // −32768 and −128 are outside the symmetric range the writer uses.
            WeightArray::I16(w) => {
                if w.contains(&i16::MIN) {
                    return Err(NetError::OutOfRange(NetSection::Weights));
                }
            }
            WeightArray::I8(w) => {
                if w.contains(&i8::MIN) {
                    return Err(NetError::OutOfRange(NetSection::Weights));
                }
            }
        }
        for &v in p.scales {
            format::check_value(v, NetSection::Scales)?;
            if v <= 0.0 {
                return Err(NetError::OutOfRange(NetSection::Scales));
            }
        }
        for &v in p.biases {
            format::check_value(v, NetSection::Biases)?;
        }
        Ok(())
    }

    /// The network over [`NetParts`] borrowed in place, without copying a weight; `None` for
    /// a header [`Net::validate_parts`] rejects. Parts it rejects for their lengths give empty
    /// layers (so nothing can panic); callers validate first.
    pub(crate) fn from_parts(p: &NetParts<'a>) -> Option<Self> {
        let shape = Shape::from_header(&p.header).ok()?;
        let norm: [f32; NORM_FLOATS] = p.normalisation.try_into().unwrap_or([0.0; NORM_FLOATS]);
        let mut net = Self::with_normalisation(&shape, &norm);
        let (mut w_at, mut o_at) = (0usize, 0usize);
        for (slot, (n_in, n_out)) in net.layer.iter_mut().zip(shape.layer_dims()) {
            let count = n_in * n_out;
            let w = w_at..w_at + count;
            let o = o_at..o_at + n_out;
            w_at += count;
            o_at += n_out;
            let weights = match p.weights {
                #[cfg(feature = "net-f32")]
                WeightArray::F32(a) => a.get(w).map_or(Weights::Empty, Weights::F32),
                #[cfg(feature = "net-i16")]
                WeightArray::I16(a) => a.get(w).map_or(Weights::Empty, Weights::I16),
                #[cfg(feature = "net-i8")]
                WeightArray::I8(a) => a.get(w).map_or(Weights::Empty, Weights::I8),
                #[allow(unreachable_patterns)]
                _ => Weights::Empty,
            };
            let scales = if shape.kind.quantized() {
                p.scales.get(o.clone()).unwrap_or(&[])
            } else {
                &[]
            };
            *slot = Layer {
                n_out,
                weights,
                scales,
                biases: p.biases.get(o).unwrap_or(&[]),
            };
        }
        Some(net)
    }

    /// The weight kind.
    pub fn kind(&self) -> WeightKind {
        self.kind
    }

    /// The material the network was trained for.
    pub fn material(&self) -> MaterialTag {
        self.material
    }

    /// What the correction is added to.
    pub fn base(&self) -> CorrectionBase {
        self.base
    }

    /// Layer widths, 8 first and 3 last.
    pub fn layer_sizes(&self) -> &[usize] {
        self.sizes.get(..=self.layers).unwrap_or(&[])
    }

    /// The training range of each input feature (the clamp of the guard).
    pub fn feature_range(&self) -> (&[f32; INPUTS], &[f32; INPUTS]) {
        (&self.feature_min, &self.feature_max)
    }

    /// The bound B on |δu| / s, s the clamped |ũ| feature (the saturation of the guard).
    pub fn output_bound(&self) -> f32 {
        self.output_bound
    }

    /// The largest |δu| the network can output: B times the largest |ũ| of its training range.
    pub fn correction_bound(&self) -> f32 {
        self.output_bound * self.feature_max[0].max(1e-12)
    }

    /// The normalisation and guard in `.dwn` file order: μ_in, σ_in, f_min, f_max (8 each),
    /// μ_out, σ_out (3 each), B.
    pub fn normalisation(&self) -> [f32; NORM_FLOATS] {
        let mut out = [0.0f32; NORM_FLOATS];
        let parts = self
            .input_mean
            .iter()
            .chain(&self.input_std)
            .chain(&self.feature_min)
            .chain(&self.feature_max)
            .chain(&self.output_mean)
            .chain(&self.output_std)
            .chain(core::iter::once(&self.output_bound));
        out.iter_mut().zip(parts).for_each(|(d, s)| *d = *s);
        out
    }

    /// Layer `i` (input first) as the forward pass reads it, or `None` past the last layer:
    /// what a host tool needs to write the network back out.
    pub fn layer(&self, i: usize) -> Option<LayerView<'a>> {
        if i >= self.layers {
            return None;
        }
        let l = self.layer.get(i)?;
        let weights = match l.weights {
            Weights::Empty => return None,
            #[cfg(feature = "net-f32")]
            Weights::F32(w) => LayerWeights::F32(w),
            #[cfg(feature = "net-i16")]
            Weights::I16(w) => LayerWeights::I16(w),
            #[cfg(feature = "net-i8")]
            Weights::I8(w) => LayerWeights::I8(w),
        };
        Some(LayerView {
            inputs: *self.sizes.get(i)?,
            outputs: l.n_out,
            weights,
            scales: l.scales,
            biases: l.biases,
        })
    }

    /// μ_in, σ_in, μ_out, σ_out: the affine maps around the layers, for the batched forward
    /// (`crate::batch`).
    pub(crate) fn standardisation(
        &self,
    ) -> ([f32; INPUTS], [f32; INPUTS], [f32; OUTPUTS], [f32; OUTPUTS]) {
        (
            self.input_mean,
            self.input_std,
            self.output_mean,
            self.output_std,
        )
    }

    /// Layer `l`'s weight from input `j` to output `o`, widened to f32 (0 outside the shape).
    pub(crate) fn weight(&self, l: usize, o: usize, j: usize) -> f32 {
        let Some(layer) = self.layer.get(l).filter(|_| l < self.layers) else {
            return 0.0;
        };
        if o >= layer.n_out {
            return 0.0;
        }
        let at = j * layer.n_out + o;
        match layer.weights {
            Weights::Empty => 0.0,
            #[cfg(feature = "net-f32")]
            Weights::F32(w) => w.get(at).copied().unwrap_or(0.0),
            #[cfg(feature = "net-i16")]
            Weights::I16(w) => w.get(at).copied().map_or(0.0, f32::from),
            #[cfg(feature = "net-i8")]
            Weights::I8(w) => w.get(at).copied().map_or(0.0, f32::from),
        }
    }

    /// Layer `l`'s output `o` scale (1 for f32 weights, whose rows are `W x + b`: `1 · a` is
    /// exactly `a`) and bias; (0, 0) outside the shape.
    pub(crate) fn scale_bias(&self, l: usize, o: usize) -> (f32, f32) {
        let Some(layer) = self.layer.get(l).filter(|_| l < self.layers) else {
            return (0.0, 0.0);
        };
        let Some(&b) = layer.biases.get(o) else {
            return (0.0, 0.0);
        };
        let s = if layer.scales.is_empty() {
            1.0
        } else {
            layer.scales.get(o).copied().unwrap_or(0.0)
        };
        (s, b)
    }

    /// Evaluates δu for one node's features into `out`, with the guard applied (features
    /// clamped to the training range, |δu| saturated at [`Self::output_bound`]).
    ///
    /// Costs Σ n_in n_out multiply-adds, one [`tanh`] per hidden unit and one `sqrtf`; uses
    /// 512 bytes of stack; allocates nothing.
    ///
    /// # Errors
    /// [`ForwardError::NonFiniteInput`] if a feature is NaN or infinite; `out` is then zero.
    pub fn forward(
        &self,
        input: &[f32; INPUTS],
        out: &mut [f32; OUTPUTS],
    ) -> Result<(), ForwardError> {
        if !input.iter().all(|x| x.is_finite()) {
            *out = [0.0; OUTPUTS];
            return Err(ForwardError::NonFiniteInput);
        }
        let mut a = [0.0f32; MAX_WIDTH];
        let mut b = [0.0f32; MAX_WIDTH];
        for (k, x) in a.iter_mut().take(INPUTS).enumerate() {
            // `max` then `min` so that the clamp is also total for f_min = f_max.
            let v = input[k].max(self.feature_min[k]).min(self.feature_max[k]);
            *x = (v - self.input_mean[k]) / self.input_std[k];
        }
        let (mut cur, mut next) = (&mut a, &mut b);
        let last = self.layers.saturating_sub(1);
        for (l, layer) in self.layer.iter().take(self.layers).enumerate() {
            layer.apply(&cur[..], &mut next[..]);
            if l < last {
                next.iter_mut()
                    .take(layer.n_out)
                    .for_each(|v| *v = tanh(*v));
            }
            core::mem::swap(&mut cur, &mut next);
        }
        let mut y = [0.0f32; OUTPUTS];
        for (c, v) in y.iter_mut().enumerate() {
            *v = self.output_mean[c] + self.output_std[c] * cur[c];
        }
        // |y| computed with a max-abs prescale so that it cannot overflow.
        let m = y.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        if m > 0.0 {
            let norm = m * libm::sqrtf(y.iter().map(|v| (v / m) * (v / m)).sum::<f32>());
            if norm > self.output_bound {
                let k = self.output_bound / norm;
                y.iter_mut().for_each(|v| *v *= k);
            }
        }
        // The network predicts δu relative to |ũ| (feature 0, at most its training maximum), so
        // the correction goes to zero with ũ — exactly zero at rest.
        let scale = input[0].min(self.feature_max[0]).max(0.0);
        *out = y.map(|v| v * scale);
        Ok(())
    }
}

impl Layer<'_> {
    /// `y[..n_out] = W x + b` (the activation is applied by the caller).
    #[inline]
    fn apply(&self, x: &[f32], y: &mut [f32]) {
        match self.weights {
            Weights::Empty => {}
            #[cfg(feature = "net-f32")]
            Weights::F32(w) => self.accumulate(w, x, y, |w| w),
            #[cfg(feature = "net-i16")]
            Weights::I16(w) => self.accumulate(w, x, y, f32::from),
            #[cfg(feature = "net-i8")]
            Weights::I8(w) => self.accumulate(w, x, y, f32::from),
        }
    }

    #[inline(always)]
    fn accumulate<W: Copy>(&self, wt: &[W], x: &[f32], y: &mut [f32], widen: impl Fn(W) -> f32) {
        let n = self.n_out.max(1);
        let y = y.iter_mut().take(self.n_out);
        let mut acc = [0.0f32; MAX_WIDTH];
        for (col, &xj) in wt.chunks_exact(n).zip(x) {
            for (a, &w) in acc.iter_mut().zip(col) {
                *a += widen(w) * xj;
            }
        }
        if self.scales.is_empty() {
            for ((v, a), b) in y.zip(acc).zip(self.biases) {
                *v = a + b;
            }
        } else {
            for (((v, a), b), s) in y.zip(acc).zip(self.biases).zip(self.scales) {
                *v = s * a + b;
            }
        }
    }
}
