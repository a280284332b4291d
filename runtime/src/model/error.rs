//! Why an asset was rejected.

use core::fmt;

/// One array of the asset payload, named in errors so a bad asset says where it is bad.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Section {
    /// The postcard header.
    Header,
    /// λ_j, one per mode.
    Eigenvalues,
    /// c_j, one per mode.
    Damping,
    /// Φ rows of the stored nodes.
    ModeRows,
    /// Φᵀ M e_axis, three columns of r.
    UniformProjection,
    /// Lumped mass per stored node.
    Masses,
    /// Rest position per stored node.
    RestPositions,
    /// The mesh node each stored node came from.
    NodeIds,
    /// Output node → stored node.
    OutputNodes,
    /// CSR offsets of the gradient stencil.
    StencilOffsets,
    /// Stencil neighbour indices.
    StencilNeighbours,
    /// Stencil weight 3-vectors.
    StencilWeights,
    /// The network section's static per-node data and scalars.
    NetStatic,
    /// The per-mode scales of `i16` mode rows (model assets only).
    ModeScales,
    /// The deformation damping's per-mode coefficients.
    DeformationDamping,
    /// The period correction's per-mode coefficients.
    PeriodCorrection,
    /// The whirl correction's per-mode coefficients.
    WhirlCorrection,
    /// Render-mesh barycentric weights.
    RenderWeights,
    /// Render-mesh rest positions.
    RenderPositions,
    /// Render-mesh triangles (render-vertex indices).
    RenderTriangles,
    /// Render-mesh weight nodes (output-node indices).
    RenderNodes,
}

impl fmt::Display for Section {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Section::Header => "header",
            Section::Eigenvalues => "eigenvalues",
            Section::Damping => "modal damping",
            Section::ModeRows => "mode rows",
            Section::UniformProjection => "uniform-field projection",
            Section::Masses => "lumped masses",
            Section::RestPositions => "rest positions",
            Section::NodeIds => "mesh node ids",
            Section::OutputNodes => "output nodes",
            Section::StencilOffsets => "stencil offsets",
            Section::StencilNeighbours => "stencil neighbours",
            Section::StencilWeights => "stencil weights",
            Section::NetStatic => "network static data",
            Section::ModeScales => "mode scales",
            Section::DeformationDamping => "deformation damping",
            Section::PeriodCorrection => "period correction",
            Section::WhirlCorrection => "whirl correction",
            Section::RenderWeights => "render-mesh weights",
            Section::RenderPositions => "render-mesh rest positions",
            Section::RenderTriangles => "render-mesh triangles",
            Section::RenderNodes => "render-mesh weight nodes",
        })
    }
}

/// An asset that cannot be loaded. Small and `Copy`: it carries no text, only what went wrong
/// and where.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum LoadError {
    /// Fewer bytes than the preamble or the header's counts require.
    Truncated,
    /// More bytes than the preamble or the header's counts account for.
    TrailingBytes,
    /// The first four bytes are not [`crate::ASSET_MAGIC`].
    BadMagic,
    /// A format version this runtime does not read.
    UnsupportedVersion(u16),
    /// The payload's CRC-32 does not match the preamble.
    ChecksumMismatch,
    /// The postcard header does not decode, or a reserved field is not zero.
    BadHeader,
    /// Flag bits this runtime does not know (a newer asset, e.g. with a network section).
    UnsupportedFlags(u32),
    /// The asset needs a cargo feature this build left out (e.g. `warping`).
    FeatureDisabled,
    /// A count is zero where it cannot be, inconsistent with another, or the sizes overflow.
    BadCounts,
    /// The storage offered is smaller than [`crate::Model::state_len`] words.
    StorageTooSmall,
    /// An index that must point at a stored node does not.
    IndexOutOfRange(Section),
    /// A float is NaN or infinite (or so large that the step's sums would overflow).
    NonFinite(Section),
    /// A value has the wrong sign: a negative eigenvalue, damping or mass, or a mode scale
    /// that is not > 0.
    Negative(Section),
    /// The stencil's CSR offsets do not start at 0, decrease, or do not end at the entry
    /// count; or a node lists itself as its own neighbour.
    BadStencil,
    /// The embedded correction network is rejected by `crate::net`'s validation (bad
    /// bytes, or a value out of range), or its weight kind's cargo feature is off (then
    /// [`LoadError::FeatureDisabled`]).
    BadNetwork,
    /// The bytes of a model asset do not start at a 16-byte-aligned address, so its arrays
    /// cannot be borrowed in place (copy them once with [`crate::copy_aligned`]).
    Misaligned,
    /// The section table of a model asset is inconsistent: a section out of bounds, out of
    /// order, overlapping another, not 16-byte aligned or not packed, a kind listed twice,
    /// nonzero padding, the wrong element type, or a section the header's flags exclude.
    BadSectionTable,
    /// A section kind this runtime does not read (a later format's, or one reserved for later).
    UnsupportedSection(u32),
    /// A section the header's counts and flags require is absent.
    MissingSection(crate::SectionKind),
    /// A Φ precision this runtime does not read (it reads those of [`crate::PhiPrecision`]).
    UnsupportedPrecision(u16),
    /// Storage offered to [`crate::State::resume`] does not hold a state of this model: it
    /// was made for another model (another CRC), or holds values no step leaves (NaN, a q
    /// whose ũ would overflow, an unknown tag).
    BadState,
    /// A [`crate::Prepared`] built for another model (another CRC), or words offered to
    /// [`crate::Prepared::attach`] that [`crate::Prepared::new`] did not write for this model.
    WrongPrepared,
    /// A model asset borrowed in place on a big-endian target: the arrays are little-endian
    /// and would need decoding, which a borrow cannot do.
    BigEndianTarget,
    /// A render vertex's barycentric weights do not sum to 1.
    WeightSum,
}

/// A network-file error as an asset error.
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
pub(crate) fn from_net(e: crate::net::NetError) -> LoadError {
    match e {
        crate::net::NetError::FeatureDisabled(_) => LoadError::FeatureDisabled,
        _ => LoadError::BadNetwork,
    }
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoadError::Truncated => f.write_str("asset is truncated"),
            LoadError::TrailingBytes => f.write_str("asset has trailing bytes"),
            LoadError::BadMagic => f.write_str("not a DeepWarp asset (bad magic)"),
            LoadError::UnsupportedVersion(v) => {
                write!(
                    f,
                    "asset format version {v} is not supported (this runtime reads {}{})",
                    crate::ASSET_FORMAT_VERSION,
                    if *v == 1 {
                        "; version 1 networks have seven inputs, no hold: rebuild the asset"
                    } else {
                        ""
                    }
                )
            }
            LoadError::ChecksumMismatch => f.write_str("asset checksum mismatch (corrupted)"),
            LoadError::BadHeader => f.write_str("asset header is malformed"),
            LoadError::UnsupportedFlags(bits) => {
                write!(f, "asset uses unknown feature flags {bits:#x}")
            }
            LoadError::FeatureDisabled => {
                f.write_str("asset needs a runtime feature this build left out (warping or net-*)")
            }
            LoadError::BadCounts => f.write_str("asset counts are inconsistent"),
            LoadError::StorageTooSmall => f.write_str("storage offered is too small"),
            LoadError::IndexOutOfRange(s) => write!(f, "index out of range in {s}"),
            LoadError::NonFinite(s) => write!(f, "non-finite value in {s}"),
            LoadError::Negative(s) => write!(f, "negative value in {s}"),
            LoadError::BadStencil => f.write_str("gradient stencil is malformed"),
            LoadError::BadNetwork => f.write_str("embedded correction network is invalid"),
            LoadError::Misaligned => f.write_str("asset bytes are not 16-byte aligned"),
            LoadError::BadSectionTable => f.write_str("asset section table is inconsistent"),
            LoadError::UnsupportedSection(k) => {
                write!(f, "asset section kind {k} is not supported")
            }
            LoadError::MissingSection(k) => write!(f, "asset lacks its {k} section"),
            LoadError::UnsupportedPrecision(p) => {
                write!(f, "asset mode-row precision {p} is not supported")
            }
            LoadError::BadState => f.write_str("storage does not hold a state of this model"),
            LoadError::WrongPrepared => {
                f.write_str("the prepared model was built for another model")
            }
            LoadError::BigEndianTarget => {
                f.write_str("model assets are borrowed in place only on little-endian targets")
            }
            LoadError::WeightSum => f.write_str("render-mesh weights of a vertex do not sum to 1"),
        }
    }
}

impl core::error::Error for LoadError {}
