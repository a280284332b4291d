//! The byte layout of a model asset, format version 3 (and the version 2 it still reads), and
//! the checks that need only its header and section table. See the [module documentation](super) for the tables.
//!
//! Everything here is O(1) in the array sizes except the CRC, one pass over the file.

use core::fmt;

use crate::LoadError;
use crate::crc::crc32_update;

/// The model asset format version this runtime writes (`.dwa` files start with
/// [`crate::ASSET_MAGIC`]). It also reads [`MODEL_FORMAT_V2`].
pub const MODEL_FORMAT_VERSION: u16 = 3;

/// The previous format version, still read: the per-mode dynamics in separate sections
/// (eigenvalues, damping and each correction's) instead of one [`SectionKind::ModalLaw`].
pub const MODEL_FORMAT_V2: u16 = 2;

/// Bytes of the fixed little-endian header; the section table follows it.
pub const HEADER_LEN: usize = 64;

/// Bytes of one section-table entry: kind, element type, offset, length (four `u32`).
pub const SECTION_ENTRY_LEN: usize = 16;

/// Alignment of every section's offset in the file, and of the file itself in memory.
pub const SECTION_ALIGN: usize = 16;

/// Byte range of the CRC field in the header; the CRC covers every other byte of the file.
pub const CRC_FIELD: core::ops::Range<usize> = 12..16;

/// u32 words of the [`SectionKind::NetShape`] section: weight kind, material, layer count and
/// the 9 layer widths (as the `.dwn` header, `net::NetHeader`).
pub const NET_SHAPE_WORDS: usize = 12;

/// Floats of the [`SectionKind::NetNormalisation`] section (`crate::net::NORM_FLOATS`).
pub(crate) const NET_NORM_FLOATS: usize = 39;

#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
const _: () = assert!(NET_NORM_FLOATS == crate::net::NORM_FLOATS);

/// Floats of the [`SectionKind::NetScalars`] section: unit-sphere centre (3), radius (1),
/// anchors' centroid in unit-sphere coordinates (3), Poisson's ratio ν (1).
pub const NET_SCALARS: usize = 8;

/// Header flag bits. Unknown bits are rejected ([`LoadError::UnsupportedFlags`]).
pub mod flags {
    /// The asset has the gradient stencil sections (offsets, neighbours, weights).
    pub const STENCIL: u32 = 1 << 0;
    /// The scene uses stiffness warping (paper §6); needs [`STENCIL`] and the `warping`
    /// cargo feature.
    pub const WARPING: u32 = 1 << 1;
    /// The asset carries a correction network and its static per-node data (the `Net*`
    /// sections); needs [`STENCIL`] and one of the `net-*` cargo features.
    pub const NET: u32 = 1 << 2;
    /// The network's correction is added to modal warping's W_MW(w) ũ, not to ũ
    /// (`crate::net::CorrectionBase::ModalWarping`); needs [`NET`].
    pub const MODAL_WARPING_BASE: u32 = 1 << 3;
    /// Version 3: the modal law has the deformation damping's terms.
    pub const DEFORMATION_DAMPING: u32 = 1 << 4;
    /// Version 3: the modal law has the period correction's terms.
    pub const PERIOD_CORRECTION: u32 = 1 << 5;
    /// Version 3: the modal law has the whirl correction's terms.
    pub const WHIRL_CORRECTION: u32 = 1 << 6;
    /// The modal law's optional terms, in the order their columns follow λ and c.
    pub const LAW_TERMS: [u32; 3] = [DEFORMATION_DAMPING, PERIOD_CORRECTION, WHIRL_CORRECTION];
    /// Every bit this runtime understands.
    pub const KNOWN: u32 = STENCIL
        | WARPING
        | NET
        | MODAL_WARPING_BASE
        | DEFORMATION_DAMPING
        | PERIOD_CORRECTION
        | WHIRL_CORRECTION;
}

/// How the mode rows Φ are stored (the header's precision field): the asset's per-scene
/// choice ([`super::PhiRows`]). A reader rejects any value it does not know
/// ([`LoadError::UnsupportedPrecision`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u16)]
#[non_exhaustive]
pub enum PhiPrecision {
    /// `f32` per entry.
    F32 = 0,
    /// IEEE binary16 per entry ([`Element::F16`]).
    F16 = 1,
    /// `i16` per entry, with one `f32` scale per mode in the [`SectionKind::ModeScales`]
    /// section: Φ_ij = Φ̂_ij s_j.
    I16 = 2,
}

impl PhiPrecision {
    /// The precision with header tag `tag`.
    pub const fn from_tag(tag: u16) -> Option<Self> {
        match tag {
            0 => Some(Self::F32),
            1 => Some(Self::F16),
            2 => Some(Self::I16),
            _ => None,
        }
    }

    /// The element type of the [`SectionKind::ModeRows`] section in this precision.
    pub const fn element(self) -> Element {
        match self {
            Self::F32 => Element::F32,
            Self::F16 => Element::F16,
            Self::I16 => Element::I16,
        }
    }
}

/// The element type of a section, as its table entry records it (so a generic tool can
/// dump any section without knowing its kind).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Element {
    /// Raw bytes.
    Bytes = 0,
    /// Little-endian `f32`.
    F32 = 1,
    /// Little-endian `u32`.
    U32 = 2,
    /// Little-endian `i16`.
    I16 = 3,
    /// `i8`.
    I8 = 4,
    /// IEEE binary16 bits, little-endian (the mode rows in [`PhiPrecision::F16`]).
    F16 = 5,
}

impl Element {
    /// The element with table tag `tag`.
    pub const fn from_tag(tag: u32) -> Option<Self> {
        match tag {
            0 => Some(Self::Bytes),
            1 => Some(Self::F32),
            2 => Some(Self::U32),
            3 => Some(Self::I16),
            4 => Some(Self::I8),
            5 => Some(Self::F16),
            _ => None,
        }
    }

    /// Bytes per element.
    pub const fn size(self) -> usize {
        match self {
            Self::Bytes | Self::I8 => 1,
            Self::I16 | Self::F16 => 2,
            Self::F32 | Self::U32 => 4,
        }
    }
}

/// What a section holds. The numbering is part of the format: kinds are never renumbered,
/// new ones take new numbers. Version 3 reads kinds 3–22, 24 and 27 (version 2: 1–26) and
/// the optional render mesh 0x100–0x103; the reserved ones name sections a later version adds (substructured bodies),
/// which this runtime rejects ([`LoadError::UnsupportedSection`]) rather than ignores, since
/// stepping without them would be wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
#[non_exhaustive]
pub enum SectionKind {
    /// λ_j, f32 × r.
    Eigenvalues = 1,
    /// c_j, f32 × r.
    Damping = 2,
    /// Φ rows of the stored nodes, 3 N_s r entries of the header's [`PhiPrecision`]: DOF
    /// (i, a) at `(3 i + a) r`.
    ModeRows = 3,
    /// Φᵀ M e_a over all mesh nodes, f32 × 3 r: axis a at `a r`.
    UniformProjection = 4,
    /// Lumped masses m_i, f32 × N_s.
    Masses = 5,
    /// Rest positions x̄_i, f32 × 3 N_s.
    RestPositions = 6,
    /// Mesh node id of each stored node, u32 × N_s (opaque to the runtime).
    NodeIds = 7,
    /// Stored-node index of each output node, u32 × N_o.
    OutputNodes = 8,
    /// CSR row starts of the gradient stencil, u32 × (N_s + 1).
    StencilOffsets = 9,
    /// Stencil neighbours (stored-node indices), u32 × E.
    StencilNeighbours = 10,
    /// Stencil weight 3-vectors w_ik, f32 × 3 E.
    StencilWeights = 11,
    /// Network scalars, f32 × [`NET_SCALARS`].
    NetScalars = 12,
    /// Unit-sphere rest positions, f32 × 3 N_s.
    NetRestUnit = 13,
    /// Geodesic distance g per stored node, f32 × N_s.
    NetGeodesic = 14,
    /// Nearest anchor's unit-sphere position per stored node, f32 × 3 N_s.
    NetNearestAnchor = 15,
    /// Network shape, u32 × [`NET_SHAPE_WORDS`].
    NetShape = 16,
    /// Network normalisation, f32 × 39 (`net::NORM_FLOATS`, the `.dwn` order).
    NetNormalisation = 17,
    /// Every layer's weights, concatenated, each layer input-major (`n_in` columns of
    /// `n_out`); f32, i16 or i8 by the shape's weight kind.
    NetWeights = 18,
    /// Per-output-channel scales of every quantized layer, concatenated, f32 (absent for
    /// f32 weights).
    NetScales = 19,
    /// Biases of every layer, concatenated, f32.
    NetBiases = 20,
    /// Host-only metadata bytes (provenance); covered by the CRC, never read by the runtime.
    Metadata = 21,
    /// Per-mode scales s_j > 0 of `i16` mode rows, f32 × r (present exactly when the
    /// precision is [`PhiPrecision::I16`]).
    ModeScales = 22,
    /// Deformation damping, f32 × 3 r: mode j's inverse squared amplitude scale ι_j, gain g_j
    /// and saturation s_j at `3 j` (optional; see [`super::Model::deformation_damping`]).
    DeformationDamping = 23,
    /// Hold h per stored node, f32 × N_s (optional, with the network; absent means h = 0 at
    /// every node, a body with one anchor group).
    NetHold = 24,
    /// Period correction, f32 × 3 r: mode j's inverse squared amplitude scale ι_j, gain h_j
    /// and saturation s_j at `3 j` (optional; see [`super::Model::period_correction`]).
    PeriodCorrection = 25,
    /// Whirl correction, f32 × 3 r: mode j's inverse squared amplitude scale ι_j, gain h_j
    /// and saturation s_j at `3 j` (optional; see [`super::Model::whirl_correction`]).
    WhirlCorrection = 26,
    /// Version 3: the modal law, every per-mode coefficient of the modal dynamics in one
    /// section, f32 column after column of r: λ, c, then for each term the header's flags
    /// name ([`flags::LAW_TERMS`] order) its three columns ι, gain, saturation, mode j's at
    /// `3 j` within the term (as the version-2 sections lay them).
    ModalLaw = 27,
    /// Render-mesh barycentric weights, f32 × 4 V: vertex v's four weights at `4 v`, summing
    /// to 1 (optional, with the other `Render*` sections).
    RenderWeights = 0x100,
    /// Render-mesh rest positions, f32 × 3 V: vertex v at `3 v` (V is taken from this length).
    RenderVertices = 0x101,
    /// Render-mesh triangles, u32 × 3 T: render-vertex indices < V.
    RenderTriangles = 0x102,
    /// Render-mesh weight nodes, u32 × 4 V: the output-node indices (< N_o, positions in
    /// [`Self::OutputNodes`] and in a step's output) that vertex v's weights multiply.
    RenderNodes = 0x103,
    /// Reserved: the domain table of a substructured body (one modal subspace per domain,
    /// its parent, its node and mode ranges).
    DomainTable = 0x200,
    /// Reserved: the interface frames between domains.
    InterfaceFrames = 0x201,
}

/// Kinds versions 2 and 3 read, in their canonical (writer) order; index = slot in [`Layout`].
pub(crate) const KNOWN_KINDS: [SectionKind; 31] = [
    SectionKind::Eigenvalues,
    SectionKind::Damping,
    SectionKind::ModeRows,
    SectionKind::UniformProjection,
    SectionKind::Masses,
    SectionKind::RestPositions,
    SectionKind::NodeIds,
    SectionKind::OutputNodes,
    SectionKind::StencilOffsets,
    SectionKind::StencilNeighbours,
    SectionKind::StencilWeights,
    SectionKind::NetScalars,
    SectionKind::NetRestUnit,
    SectionKind::NetGeodesic,
    SectionKind::NetNearestAnchor,
    SectionKind::NetShape,
    SectionKind::NetNormalisation,
    SectionKind::NetWeights,
    SectionKind::NetScales,
    SectionKind::NetBiases,
    SectionKind::Metadata,
    SectionKind::ModeScales,
    SectionKind::DeformationDamping,
    SectionKind::NetHold,
    SectionKind::PeriodCorrection,
    SectionKind::WhirlCorrection,
    SectionKind::ModalLaw,
    SectionKind::RenderWeights,
    SectionKind::RenderVertices,
    SectionKind::RenderTriangles,
    SectionKind::RenderNodes,
];

impl SectionKind {
    /// The slot of a kind versions 2 and 3 read (its index in `KNOWN_KINDS`: 1–27 → 0–26, the
    /// render kinds after them); `None` for the reserved ones.
    pub(crate) const fn slot(self) -> Option<usize> {
        let k = self as u32;
        let mut i = 0;
        while i < KNOWN_KINDS.len() {
            if KNOWN_KINDS[i] as u32 == k {
                return Some(i);
            }
            i += 1;
        }
        None
    }

    /// The element type this kind is stored as (`None` for [`Self::ModeRows`] and
    /// [`Self::NetWeights`], whose types follow the Φ precision and the network's weight
    /// kind, and for reserved kinds).
    pub(crate) const fn element(self) -> Option<Element> {
        use SectionKind as K;
        match self {
            K::NodeIds
            | K::OutputNodes
            | K::StencilOffsets
            | K::StencilNeighbours
            | K::NetShape
            | K::RenderTriangles
            | K::RenderNodes => Some(Element::U32),
            K::Metadata => Some(Element::Bytes),
            K::ModeRows | K::NetWeights | K::DomainTable | K::InterfaceFrames => None,
            _ => Some(Element::F32),
        }
    }

    /// The kind with table tag `tag`, known or reserved.
    pub const fn from_tag(tag: u32) -> Option<Self> {
        let mut i = 0;
        while i < KNOWN_KINDS.len() {
            if KNOWN_KINDS[i] as u32 == tag {
                return Some(KNOWN_KINDS[i]);
            }
            i += 1;
        }
        match tag {
            0x200 => Some(Self::DomainTable),
            0x201 => Some(Self::InterfaceFrames),
            _ => None,
        }
    }
}

impl fmt::Display for SectionKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use SectionKind as K;
        f.write_str(match self {
            K::Eigenvalues => "eigenvalues",
            K::Damping => "modal damping",
            K::ModeRows => "mode rows",
            K::UniformProjection => "uniform-field projection",
            K::Masses => "lumped masses",
            K::RestPositions => "rest positions",
            K::NodeIds => "mesh node ids",
            K::OutputNodes => "output nodes",
            K::StencilOffsets => "stencil offsets",
            K::StencilNeighbours => "stencil neighbours",
            K::StencilWeights => "stencil weights",
            K::NetScalars => "network scalars",
            K::NetRestUnit => "unit-sphere rest positions",
            K::NetGeodesic => "geodesic distances",
            K::NetNearestAnchor => "nearest anchors",
            K::NetShape => "network shape",
            K::NetNormalisation => "network normalisation",
            K::NetWeights => "network weights",
            K::NetScales => "network weight scales",
            K::NetBiases => "network biases",
            K::Metadata => "metadata",
            K::ModeScales => "mode scales",
            K::DeformationDamping => "deformation damping",
            K::NetHold => "hold",
            K::PeriodCorrection => "period correction",
            K::WhirlCorrection => "whirl correction",
            K::ModalLaw => "modal law",
            K::RenderWeights => "render-mesh weights",
            K::RenderVertices => "render-mesh rest positions",
            K::RenderTriangles => "render-mesh triangles",
            K::RenderNodes => "render-mesh weight nodes",
            K::DomainTable => "domain table",
            K::InterfaceFrames => "interface frames",
        })
    }
}

/// One section's place in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Span {
    pub element: Element,
    pub offset: usize,
    pub len: usize,
}

/// What the header and section table say, after [`parse`] checked them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    pub version: u16,
    pub crc: u32,
    pub flags: u32,
    pub precision: PhiPrecision,
    pub modes: usize,
    pub stored: usize,
    pub output: usize,
    pub entries: usize,
    pub sections: [Option<Span>; KNOWN_KINDS.len()],
}

impl Layout {
    pub fn has(&self, flag: u32) -> bool {
        self.flags & flag != 0
    }

    pub fn span(&self, kind: SectionKind) -> Option<Span> {
        self.sections.get(kind.slot()?).copied().flatten()
    }
}

/// Rounds `x` up to a multiple of [`SECTION_ALIGN`].
pub(crate) const fn align_up(x: usize) -> Option<usize> {
    match x.checked_add(SECTION_ALIGN - 1) {
        Some(y) => Some(y & !(SECTION_ALIGN - 1)),
        None => None,
    }
}

/// The little-endian `u32` at `at` (callers have checked the length).
pub(crate) fn word(bytes: &[u8], at: usize) -> u32 {
    match bytes.get(at..at + 4) {
        Some(b) => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        None => 0,
    }
}

fn half(bytes: &[u8], at: usize) -> u16 {
    match bytes.get(at..at + 2) {
        Some(b) => u16::from_le_bytes([b[0], b[1]]),
        None => 0,
    }
}

/// CRC-32/IEEE of every byte of `file` except [`CRC_FIELD`]: bytes 0..12, then 16..end.
pub fn model_crc(file: &[u8]) -> u32 {
    let (head, rest) = file.split_at(CRC_FIELD.start.min(file.len()));
    let tail = rest.get(CRC_FIELD.len()..).unwrap_or(&[]);
    !crc32_update(crc32_update(!0, head), tail)
}

/// Checks header, exact length, CRC and section table. Does not look at the arrays.
pub(crate) fn parse(bytes: &[u8]) -> Result<Layout, LoadError> {
    let head = bytes.get(..HEADER_LEN).ok_or(LoadError::Truncated)?;
    if head[0..4] != crate::ASSET_MAGIC {
        return Err(LoadError::BadMagic);
    }
    let version = half(head, 4);
    if version != MODEL_FORMAT_VERSION && version != MODEL_FORMAT_V2 {
        return Err(LoadError::UnsupportedVersion(version));
    }
    if usize::from(half(head, 6)) != HEADER_LEN {
        return Err(LoadError::BadHeader);
    }
    let declared = usize::try_from(word(head, 8)).map_err(|_| LoadError::Truncated)?;
    match bytes.len().cmp(&declared) {
        core::cmp::Ordering::Less => return Err(LoadError::Truncated),
        core::cmp::Ordering::Greater => return Err(LoadError::TrailingBytes),
        core::cmp::Ordering::Equal => {}
    }
    let crc = word(head, 12);
    if model_crc(bytes) != crc {
        return Err(LoadError::ChecksumMismatch);
    }
    let flags = word(head, 16);
    let known = if version == MODEL_FORMAT_V2 {
        flags::STENCIL | flags::WARPING | flags::NET | flags::MODAL_WARPING_BASE
    } else {
        flags::KNOWN
    };
    if flags & !known != 0 {
        return Err(LoadError::UnsupportedFlags(flags & !known));
    }
    let tag = half(head, 36);
    let precision = PhiPrecision::from_tag(tag).ok_or(LoadError::UnsupportedPrecision(tag))?;
    if half(head, 38) != 0 || head[48..64].iter().any(|&b| b != 0) {
        return Err(LoadError::BadHeader);
    }
    let cvt = |x: u32| usize::try_from(x).map_err(|_| LoadError::BadCounts);
    let mut layout = Layout {
        version,
        crc,
        flags,
        precision,
        modes: cvt(word(head, 20))?,
        stored: cvt(word(head, 24))?,
        output: cvt(word(head, 28))?,
        entries: cvt(word(head, 32))?,
        sections: [None; KNOWN_KINDS.len()],
    };
    let count = cvt(word(head, 40))?;
    if cvt(word(head, 44))? != HEADER_LEN {
        return Err(LoadError::BadSectionTable);
    }
    let table_len = count
        .checked_mul(SECTION_ENTRY_LEN)
        .ok_or(LoadError::BadSectionTable)?;
    let table_end = HEADER_LEN
        .checked_add(table_len)
        .ok_or(LoadError::BadSectionTable)?;
    let table = bytes
        .get(HEADER_LEN..table_end)
        .ok_or(LoadError::Truncated)?;
    // Sections are packed in table order: each starts at the first 16-byte boundary after the
    // previous one (the table for the first), the padding is zero, and the file ends where the
    // last section does. So no two overlap, none is out of bounds, and no byte is unaccounted.
    let mut end = table_end;
    for entry in table.chunks_exact(SECTION_ENTRY_LEN) {
        let tag = word(entry, 0);
        let kind = SectionKind::from_tag(tag).ok_or(LoadError::UnsupportedSection(tag))?;
        let slot = kind.slot().ok_or(LoadError::UnsupportedSection(tag))?;
        let element = Element::from_tag(word(entry, 4)).ok_or(LoadError::BadSectionTable)?;
        let offset = cvt(word(entry, 8))?;
        let len = cvt(word(entry, 12))?;
        let start = align_up(end).ok_or(LoadError::BadSectionTable)?;
        if offset != start {
            return Err(LoadError::BadSectionTable);
        }
        let padding = bytes.get(end..start).ok_or(LoadError::BadSectionTable)?;
        if padding.iter().any(|&b| b != 0) {
            return Err(LoadError::BadSectionTable);
        }
        end = offset.checked_add(len).ok_or(LoadError::BadSectionTable)?;
        if end > bytes.len() {
            return Err(LoadError::BadSectionTable);
        }
        if len % element.size() != 0 {
            return Err(LoadError::BadSectionTable);
        }
        if kind.element().is_some_and(|e| e != element) {
            return Err(LoadError::BadSectionTable);
        }
        let cell = layout
            .sections
            .get_mut(slot)
            .ok_or(LoadError::BadSectionTable)?;
        if cell.is_some() {
            return Err(LoadError::BadSectionTable);
        }
        *cell = Some(Span {
            element,
            offset,
            len,
        });
    }
    if end != bytes.len() {
        return Err(LoadError::TrailingBytes);
    }
    Ok(layout)
}
