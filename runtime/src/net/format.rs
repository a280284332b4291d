//! The byte layout of a `.dwn` network file and the checks that need only its preamble and
//! header. See the [module documentation](super) for the table.

use serde::{Deserialize, Serialize};

use super::{
    CorrectionBase, INPUTS, MAX_LAYERS, MAX_WIDTH, MaterialTag, NET_FORMAT_VERSION, NET_MAGIC,
    NORM_FLOATS, NetError, OUTPUTS, WeightKind,
};
use crate::crc::crc32;

/// Bytes before the payload: magic (4), version (u16), reserved (u16 = 0), payload length
/// (u32), payload CRC-32 (u32), all little-endian — the same preamble as the `.dwa` asset.
pub const NET_PREAMBLE_LEN: usize = 16;

/// The postcard-encoded header after the preamble (format version 3; version 2 files have
/// the same header without [`Self::base`], which then reads as 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct NetHeader {
    /// [`WeightKind`] tag: 0 f32, 1 i16, 2 i8.
    pub kind: u8,
    /// [`MaterialTag`] the network was trained for.
    pub material: u8,
    /// Dense layers L, 1 ..= [`MAX_LAYERS`].
    pub layers: u8,
    /// Layer widths: `sizes[0] = 8` inputs, `sizes[L] = 3` outputs, hidden widths between,
    /// each ≤ [`MAX_WIDTH`]; slots after `L` are 0.
    pub sizes: [u16; MAX_LAYERS + 1],
    /// Bytes of host-only metadata at the end of the payload (training provenance), covered
    /// by the CRC and never read by the runtime.
    pub metadata_bytes: u32,
    /// [`super::CorrectionBase`] tag: what the correction is added to, 0 the linear ũ, 1 modal
    /// warping's W_MW(w) ũ.
    pub base: u8,
}

/// The version 2 header: [`NetHeader`] without the base.
#[derive(Deserialize)]
struct NetHeaderV2 {
    kind: u8,
    material: u8,
    layers: u8,
    sizes: [u16; MAX_LAYERS + 1],
    metadata_bytes: u32,
}

impl NetHeader {
    /// An upper bound on the encoded size (4 one-byte fields, 9 u16 and one u32 varint).
    pub const MAX_ENCODED_LEN: usize = 4 + 3 * (MAX_LAYERS + 1) + 5;

    /// Postcard-encodes the header into `buf`, or `None` if `buf` is too short (it never is
    /// at [`Self::MAX_ENCODED_LEN`]).
    pub fn encode<'b>(&self, buf: &'b mut [u8]) -> Option<&'b mut [u8]> {
        postcard::to_slice(self, buf).ok()
    }

    /// Decodes a header from the front of `payload`, returning it and the bytes after it.
    /// Checks nothing beyond the encoding (see [`super::Net::load`] for validation).
    pub fn decode(payload: &[u8]) -> Option<(Self, &[u8])> {
        postcard::take_from_bytes(payload).ok()
    }

    /// [`Self::decode`] for a file of format `version`: version 2 headers have no base (0).
    pub fn decode_version(payload: &[u8], version: u16) -> Option<(Self, &[u8])> {
        match version {
            NET_FORMAT_VERSION => Self::decode(payload),
            2 => {
                let (h, rest) = postcard::take_from_bytes::<NetHeaderV2>(payload).ok()?;
                let header = Self {
                    kind: h.kind,
                    material: h.material,
                    layers: h.layers,
                    sizes: h.sizes,
                    metadata_bytes: h.metadata_bytes,
                    base: 0,
                };
                Some((header, rest))
            }
            _ => None,
        }
    }
}

/// The preamble for `payload` (header bytes, arrays, metadata). Writer and reader share it.
/// `None` if the payload is longer than `u32::MAX` bytes.
pub fn net_preamble(payload: &[u8]) -> Option<[u8; NET_PREAMBLE_LEN]> {
    let len = u32::try_from(payload.len()).ok()?;
    let mut out = [0u8; NET_PREAMBLE_LEN];
    out[0..4].copy_from_slice(&NET_MAGIC);
    out[4..6].copy_from_slice(&NET_FORMAT_VERSION.to_le_bytes());
    out[8..12].copy_from_slice(&len.to_le_bytes());
    out[12..16].copy_from_slice(&crc32(payload).to_le_bytes());
    Some(out)
}

/// Exactly how much caller storage [`super::Net::load`] needs, in elements of each type.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct NetStorage {
    /// `f32` words: biases, scales of quantized layers, f32 weights.
    pub reals: usize,
    /// `i16` words: the weights of an i16 network (0 otherwise).
    pub i16s: usize,
    /// `i8` words: the weights of an i8 network (0 otherwise).
    pub i8s: usize,
}

impl NetStorage {
    /// Total bytes (`4 reals + 2 i16s + i8s`).
    pub const fn bytes(&self) -> usize {
        4 * self.reals + 2 * self.i16s + self.i8s
    }
}

/// A validated header: kind, material and the layer chain.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Shape {
    pub kind: WeightKind,
    pub base: CorrectionBase,
    pub material: MaterialTag,
    pub layers: usize,
    pub sizes: [usize; MAX_LAYERS + 1],
    pub metadata: usize,
}

impl Shape {
    pub(crate) fn from_header(h: &NetHeader) -> Result<Self, NetError> {
        let kind = WeightKind::from_tag(h.kind).ok_or(NetError::UnknownKind(h.kind))?;
        if !kind.enabled() {
            return Err(NetError::FeatureDisabled(kind));
        }
        let material =
            MaterialTag::from_tag(h.material).ok_or(NetError::UnknownMaterial(h.material))?;
        let layers = usize::from(h.layers);
        if layers == 0 || layers > MAX_LAYERS {
            return Err(NetError::BadShape);
        }
        let mut sizes = [0usize; MAX_LAYERS + 1];
        for (i, (d, &s)) in sizes.iter_mut().zip(h.sizes.iter()).enumerate() {
            let s = usize::from(s);
            let ok = if i > layers {
                s == 0
            } else {
                (1..=MAX_WIDTH).contains(&s)
            };
            if !ok {
                return Err(NetError::BadShape);
            }
            *d = s;
        }
        if sizes[0] != INPUTS || sizes[layers] != OUTPUTS {
            return Err(NetError::BadShape);
        }
        let metadata = usize::try_from(h.metadata_bytes).map_err(|_| NetError::BadHeader)?;
        let base = CorrectionBase::from_tag(h.base).ok_or(NetError::BadHeader)?;
        Ok(Self {
            kind,
            base,
            material,
            layers,
            sizes,
            metadata,
        })
    }

    /// `(inputs, outputs)` of each layer.
    pub fn layer_dims(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.sizes
            .windows(2)
            .take(self.layers)
            .map(|w| (w[0], w[1]))
    }

    /// Bytes of the arrays between header and metadata. Widths are ≤ 64 and layers ≤ 8, so
    /// none of these sums can overflow; they are checked anyway.
    pub fn array_bytes(&self) -> Option<usize> {
        let wbytes = self.kind.bytes_per_weight();
        let mut total = NORM_FLOATS.checked_mul(4)?;
        for (n_in, n_out) in self.layer_dims() {
            let per_row = n_in.checked_mul(wbytes)?.checked_add(4)?; // weights + bias
            let scale = if self.kind.quantized() { 4 } else { 0 };
            total = total.checked_add(n_out.checked_mul(per_row.checked_add(scale)?)?)?;
        }
        Some(total)
    }

    pub fn storage(&self) -> NetStorage {
        // The normalisation lives inside `Net` itself; storage holds the layers only.
        let mut s = NetStorage {
            reals: 0,
            i16s: 0,
            i8s: 0,
        };
        for (n_in, n_out) in self.layer_dims() {
            let w = n_in * n_out;
            s.reals += n_out; // biases
            match self.kind {
                WeightKind::F32 => s.reals += w,
                WeightKind::I16 => {
                    s.reals += n_out;
                    s.i16s += w;
                }
                WeightKind::I8 => {
                    s.reals += n_out;
                    s.i8s += w;
                }
            }
        }
        s
    }
}

/// Checks preamble, exact length, CRC and header; returns the shape and the array bytes
/// (metadata excluded).
pub(crate) fn parse(bytes: &[u8]) -> Result<(Shape, &[u8]), NetError> {
    let (pre, payload) = bytes
        .split_at_checked(NET_PREAMBLE_LEN)
        .ok_or(NetError::Truncated)?;
    let word = |at: usize| u32::from_le_bytes([pre[at], pre[at + 1], pre[at + 2], pre[at + 3]]);
    if pre[0..4] != NET_MAGIC {
        return Err(NetError::BadMagic);
    }
    let version = u16::from_le_bytes([pre[4], pre[5]]);
    if version != NET_FORMAT_VERSION && version != 2 {
        return Err(NetError::UnsupportedVersion(version));
    }
    if pre[6] != 0 || pre[7] != 0 {
        return Err(NetError::BadHeader);
    }
    let declared = usize::try_from(word(8)).map_err(|_| NetError::Truncated)?;
    match payload.len().cmp(&declared) {
        core::cmp::Ordering::Less => return Err(NetError::Truncated),
        core::cmp::Ordering::Greater => return Err(NetError::TrailingBytes),
        core::cmp::Ordering::Equal => {}
    }
    if crc32(payload) != word(12) {
        return Err(NetError::ChecksumMismatch);
    }
    let (header, arrays) =
        NetHeader::decode_version(payload, version).ok_or(NetError::BadHeader)?;
    let shape = Shape::from_header(&header)?;
    let need = shape.array_bytes().ok_or(NetError::BadShape)?;
    let total = need
        .checked_add(shape.metadata)
        .ok_or(NetError::BadHeader)?;
    match arrays.len().cmp(&total) {
        core::cmp::Ordering::Less => Err(NetError::Truncated),
        core::cmp::Ordering::Greater => Err(NetError::TrailingBytes),
        core::cmp::Ordering::Equal => Ok((shape, &arrays[..need])),
    }
}

/// Reads little-endian values off the front of the array bytes, in payload order.
pub(crate) struct Bytes<'b> {
    rest: &'b [u8],
}

impl<'b> Bytes<'b> {
    pub fn new(rest: &'b [u8]) -> Self {
        Self { rest }
    }

    pub fn take(&mut self, n: usize) -> Result<&'b [u8], NetError> {
        let (head, tail) = self.rest.split_at_checked(n).ok_or(NetError::Truncated)?;
        self.rest = tail;
        Ok(head)
    }

    /// Fills `dst` with f32s, each finite and of magnitude ≤ [`super::VALUE_LIMIT`].
    pub fn reals(&mut self, dst: &mut [f32], section: super::NetSection) -> Result<(), NetError> {
        let src = self.take(dst.len().checked_mul(4).ok_or(NetError::BadShape)?)?;
        for (d, s) in dst.iter_mut().zip(src.chunks_exact(4)) {
            let v = f32::from_le_bytes([s[0], s[1], s[2], s[3]]);
            check_value(v, section)?;
            *d = v;
        }
        Ok(())
    }

    pub fn is_empty(&self) -> bool {
        self.rest.is_empty()
    }
}

/// A stored float must be finite and no larger than [`super::VALUE_LIMIT`].
pub(crate) fn check_value(v: f32, section: super::NetSection) -> Result<(), NetError> {
    if !v.is_finite() {
        Err(NetError::NonFinite(section))
    } else if v.abs() > super::VALUE_LIMIT {
        Err(NetError::OutOfRange(section))
    } else {
        Ok(())
    }
}
