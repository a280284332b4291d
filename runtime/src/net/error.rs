//! Why a network file was rejected, and why one forward pass returned no correction.

use core::fmt;

use super::WeightKind;

/// One part of a `.dwn` payload, named in errors so a bad file says where it is bad.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum NetSection {
    /// The postcard header.
    Header,
    /// Input and output normalisation, the training range and the output bound.
    Normalisation,
    /// A layer's weights.
    Weights,
    /// A quantized layer's per-output-channel scales.
    Scales,
    /// A layer's biases.
    Biases,
}

impl fmt::Display for NetSection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            NetSection::Header => "header",
            NetSection::Normalisation => "normalisation",
            NetSection::Weights => "weights",
            NetSection::Scales => "weight scales",
            NetSection::Biases => "biases",
        })
    }
}

/// A network file that cannot be loaded. Small and `Copy`, like [`crate::LoadError`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum NetError {
    /// Fewer bytes than the preamble or the header's sizes require.
    Truncated,
    /// More bytes than the preamble or the header's sizes account for.
    TrailingBytes,
    /// The first four bytes are not [`super::NET_MAGIC`].
    BadMagic,
    /// A format version this runtime does not read.
    UnsupportedVersion(u16),
    /// The payload's CRC-32 does not match the preamble.
    ChecksumMismatch,
    /// The postcard header does not decode, or a reserved field is not zero.
    BadHeader,
    /// A weight-kind tag this runtime does not know.
    UnknownKind(u8),
    /// A material tag this runtime does not know.
    UnknownMaterial(u8),
    /// The file's weight kind needs a cargo feature (`net-f32`, `net-i16`, `net-i8`) this
    /// build left out.
    FeatureDisabled(WeightKind),
    /// The layer sizes do not chain 8 → … → 3, a layer count or width is 0 or above
    /// [`super::MAX_LAYERS`] / [`super::MAX_WIDTH`], or an unused size slot is not 0.
    BadShape,
    /// A storage slice offered is smaller than [`super::NetStorage`] says.
    StorageTooSmall,
    /// A float is NaN or infinite.
    NonFinite(NetSection),
    /// A float is finite but outside its allowed range: a standard deviation, scale or output
    /// bound ≤ 0, a training minimum above its maximum, or a magnitude above
    /// [`super::VALUE_LIMIT`] (the bound that keeps every forward sum finite).
    OutOfRange(NetSection),
}

impl fmt::Display for NetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NetError::Truncated => f.write_str("network file is truncated"),
            NetError::TrailingBytes => f.write_str("network file has trailing bytes"),
            NetError::BadMagic => f.write_str("not a DeepWarp network (bad magic)"),
            NetError::UnsupportedVersion(v) => write!(
                f,
                "network format version {v} is not supported (this runtime reads 2 and {}{})",
                super::NET_FORMAT_VERSION,
                if *v == 1 {
                    "; version 1 has seven inputs, no hold: regenerate the data and retrain"
                } else {
                    ""
                }
            ),
            NetError::ChecksumMismatch => f.write_str("network checksum mismatch (corrupted)"),
            NetError::BadHeader => f.write_str("network header is malformed"),
            NetError::UnknownKind(k) => write!(f, "unknown network weight kind {k}"),
            NetError::UnknownMaterial(m) => write!(f, "unknown network material tag {m}"),
            NetError::FeatureDisabled(k) => write!(
                f,
                "network has {k} weights but this runtime was built without that feature"
            ),
            NetError::BadShape => f.write_str("network layer sizes are invalid"),
            NetError::StorageTooSmall => f.write_str("storage offered is too small"),
            NetError::NonFinite(s) => write!(f, "non-finite value in network {s}"),
            NetError::OutOfRange(s) => write!(f, "value out of range in network {s}"),
        }
    }
}

impl core::error::Error for NetError {}

/// Why [`super::Net::forward`] wrote a zero correction instead of the network's output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ForwardError {
    /// An input feature is NaN or infinite. The output is set to zero (no correction, i.e.
    /// the linear result stands), so a caller that ignores the error still gets no NaN.
    NonFiniteInput,
}

impl fmt::Display for ForwardError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ForwardError::NonFiniteInput => f.write_str("non-finite network input feature"),
        }
    }
}

impl core::error::Error for ForwardError {}
