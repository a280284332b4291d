//! The model asset writer: sections in, one version-3 file out (or a version-2 one, for the
//! tests of that version's reader), into a caller buffer.
//!
//! `no_std` and allocation-free so that the host, a C tool through the FFI, and the tests
//! produce byte-identical files from the same arrays. It checks only that the arrays agree
//! with each other in length (the counts are derived from them); every value is checked by
//! [`crate::Model::from_bytes`], which a careful writer runs on its own output.
//!
//! The network comes in as a complete `.dwn` file ([`crate::net`]); the writer re-lays its
//! arrays as the asset's `Net*` sections, transposing each layer's row-major weights to the
//! input-major order the forward pass reads, so the runtime can borrow them as they are.

use core::fmt;

use super::format::{
    Element, HEADER_LEN, KNOWN_KINDS, MODEL_FORMAT_V2, MODEL_FORMAT_VERSION, NET_NORM_FLOATS,
    NET_SCALARS, NET_SHAPE_WORDS, PhiPrecision, SECTION_ENTRY_LEN, SectionKind, align_up, flags,
    model_crc,
};
use super::{NetNodeData, PhiRows, RenderMesh, Stencil};
use crate::Real;

/// The modal sections: per-mode arrays and the mode rows.
#[derive(Clone, Copy, Debug)]
pub struct ModeSections<'a> {
    /// λ_j, r entries (r is taken from this length).
    pub eigenvalues: &'a [Real],
    /// c_j, r entries.
    pub damping: &'a [Real],
    /// Φ rows of the stored nodes as `f32`, 3 N_s r entries: DOF (i, a) at `(3 i + a) r`.
    /// Not read when [`AssetWriter::phi_rows`] gives the rows in another form (pass `&[]`).
    pub mode_rows: &'a [Real],
    /// Φᵀ M e_a over all mesh nodes, 3 r entries: axis a at `a r`.
    pub uniform_projection: &'a [Real],
}

/// The per-node sections.
#[derive(Clone, Copy, Debug)]
pub struct NodeSections<'a> {
    /// Lumped mass per stored node, N_s entries (N_s is taken from this length).
    pub masses: &'a [Real],
    /// Rest position per stored node, 3 N_s entries.
    pub rest_positions: &'a [Real],
    /// Mesh node id per stored node, N_s entries.
    pub node_ids: &'a [u32],
    /// Stored-node index of each output node, N_o entries (N_o is taken from this length).
    pub output_nodes: &'a [u32],
}

/// The correction network and the static per-node data its features need.
#[derive(Clone, Copy, Debug)]
pub struct NetSections<'a> {
    /// The per-node data of the features (the `Net*` sections besides the network's own).
    pub data: NetNodeData<'a>,
    /// A complete `.dwn` network file.
    pub network: &'a [u8],
}

/// Why the writer refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum WriteError {
    /// A section's length disagrees with the counts taken from the others.
    Shape(SectionKind),
    /// A count or the file length does not fit the format's `u32` fields (4 GiB).
    TooLarge,
    /// The output buffer is shorter than [`AssetWriter::encoded_len`].
    BufferTooSmall,
    /// The `.dwn` file does not parse, or its weight kind's cargo feature is off.
    BadNetwork,
}

impl fmt::Display for WriteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WriteError::Shape(k) => write!(f, "{k} section length disagrees with the counts"),
            WriteError::TooLarge => f.write_str("asset too large for the format (4 GiB)"),
            WriteError::BufferTooSmall => f.write_str("output buffer too small"),
            WriteError::BadNetwork => f.write_str("network file is invalid"),
        }
    }
}

impl core::error::Error for WriteError {}

/// Builds one model asset (format version 3) from borrowed sections.
///
/// ```
/// use deepwarp_runtime::{AssetWriter, Model, ModeSections, NodeSections};
/// let modes = ModeSections {
///     eigenvalues: &[4.0],
///     damping: &[0.1],
///     mode_rows: &[0.0, 1.0, 0.0],
///     uniform_projection: &[0.0, 0.5, 0.0],
/// };
/// let nodes = NodeSections {
///     masses: &[0.25],
///     rest_positions: &[1.0, 0.0, 0.0],
///     node_ids: &[7],
///     output_nodes: &[0],
/// };
/// let writer = AssetWriter::new(modes, nodes);
/// let mut file = deepwarp_runtime::Aligned([0u8; 512]);
/// let n = writer.encoded_len().unwrap();
/// writer.write(&mut file.0[..n]).unwrap();
/// let model = Model::from_bytes(&file.0[..n]).unwrap();
/// assert_eq!(model.mode_count(), 1);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct AssetWriter<'a> {
    modes: ModeSections<'a>,
    nodes: NodeSections<'a>,
    stencil: Option<Stencil<'a>>,
    warping: bool,
    net: Option<NetSections<'a>>,
    render: Option<RenderMesh<'a>>,
    metadata: &'a [u8],
    phi: Option<PhiRows<'a>>,
    deformation_damping: &'a [Real],
    period_correction: &'a [Real],
    whirl_correction: &'a [Real],
    version: u16,
}

/// Where a section's bytes come from.
#[derive(Clone, Copy)]
enum Source<'a> {
    Reals(&'a [Real]),
    /// Columns written one after another (the modal law: λ, c, each present term).
    Columns([&'a [Real]; 5]),
    Words(&'a [u32]),
    Halves(&'a [u16]),
    Shorts(&'a [i16]),
    Bytes(&'a [u8]),
    Scalars([Real; NET_SCALARS]),
    #[cfg_attr(
        not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")),
        allow(dead_code)
    )]
    Shape([u32; NET_SHAPE_WORDS]),
    /// A part of the `.dwn` arrays.
    #[cfg_attr(
        not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")),
        allow(dead_code)
    )]
    Dwn(DwnPart, DwnView<'a>),
}

#[derive(Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")),
    allow(dead_code)
)]
enum DwnPart {
    Normalisation,
    Weights,
    Scales,
    Biases,
}

/// A parsed `.dwn`: its layer widths, bytes per weight and arrays (normalisation, then per
/// layer weights row-major, scales if quantized, biases).
#[derive(Clone, Copy)]
#[cfg_attr(
    not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")),
    allow(dead_code)
)]
struct DwnView<'a> {
    arrays: &'a [u8],
    layers: usize,
    sizes: [usize; 9],
    bpw: usize,
    quantized: bool,
}

/// One planned section.
#[derive(Clone, Copy)]
struct Planned<'a> {
    kind: SectionKind,
    element: Element,
    len: usize,
    source: Source<'a>,
}

const EMPTY: Planned<'static> = Planned {
    kind: SectionKind::Metadata,
    element: Element::Bytes,
    len: 0,
    source: Source::Bytes(&[]),
};

/// The sections in file order, and how many there are.
struct Plan<'a> {
    header: [u32; 5], // flags, r, N_s, N_o, E
    precision: PhiPrecision,
    sections: [Planned<'a>; KNOWN_KINDS.len()],
    count: usize,
}

impl<'a> Plan<'a> {
    fn push(&mut self, kind: SectionKind, element: Element, len: usize, source: Source<'a>) {
        if let Some(slot) = self.sections.get_mut(self.count) {
            *slot = Planned {
                kind,
                element,
                len,
                source,
            };
            self.count += 1;
        }
    }

    fn reals(&mut self, kind: SectionKind, xs: &'a [Real], want: usize) -> Result<(), WriteError> {
        if xs.len() != want {
            return Err(WriteError::Shape(kind));
        }
        self.push(kind, Element::F32, 4 * want, Source::Reals(xs));
        Ok(())
    }

    fn words(&mut self, kind: SectionKind, xs: &'a [u32], want: usize) -> Result<(), WriteError> {
        if xs.len() != want {
            return Err(WriteError::Shape(kind));
        }
        self.push(kind, Element::U32, 4 * want, Source::Words(xs));
        Ok(())
    }

    fn planned(&self) -> &[Planned<'a>] {
        self.sections.get(..self.count).unwrap_or(&[])
    }

    /// Offsets of each section and the file length.
    fn offsets(&self) -> Result<([usize; KNOWN_KINDS.len()], usize), WriteError> {
        let mut at = [0usize; KNOWN_KINDS.len()];
        let mut end = HEADER_LEN + SECTION_ENTRY_LEN * self.count;
        for (slot, s) in at.iter_mut().zip(self.planned()) {
            *slot = align_up(end).ok_or(WriteError::TooLarge)?;
            end = slot.checked_add(s.len).ok_or(WriteError::TooLarge)?;
        }
        if u32::try_from(end).is_err() {
            return Err(WriteError::TooLarge);
        }
        Ok((at, end))
    }
}

fn count(n: usize) -> Result<u32, WriteError> {
    u32::try_from(n).map_err(|_| WriteError::TooLarge)
}

impl<'a> AssetWriter<'a> {
    /// An asset of these modes and nodes, without stencil, warping, network or metadata.
    pub fn new(modes: ModeSections<'a>, nodes: NodeSections<'a>) -> Self {
        Self {
            modes,
            nodes,
            stencil: None,
            warping: false,
            net: None,
            render: None,
            metadata: &[],
            deformation_damping: &[],
            period_correction: &[],
            whirl_correction: &[],
            phi: None,
            version: MODEL_FORMAT_VERSION,
        }
    }

    /// Writes the previous format version instead: the per-mode dynamics as separate
    /// sections. Files of that version are still read; this exists to test that they are.
    pub fn version_2(self) -> Self {
        Self {
            version: MODEL_FORMAT_V2,
            ..self
        }
    }

    /// Stores Φ in the precision of `rows` (3 N_s r entries, and for `i16` r scales) instead
    /// of [`ModeSections::mode_rows`], which is then not read. The host narrows with
    /// [`crate::model::narrow_rows_f16`] or [`crate::model::quantize_rows_i16`].
    pub fn phi_rows(self, rows: PhiRows<'a>) -> Self {
        Self {
            phi: Some(rows),
            ..self
        }
    }

    /// Adds the gradient stencil (offsets N_s + 1, neighbours E, weights 3 E).
    pub fn stencil(self, stencil: Stencil<'a>) -> Self {
        Self {
            stencil: Some(stencil),
            ..self
        }
    }

    /// Sets the stiffness-warping flag (needs a stencil).
    pub fn warping(self, warping: bool) -> Self {
        Self { warping, ..self }
    }

    /// Adds the correction network (needs a stencil).
    pub fn net(self, net: NetSections<'a>) -> Self {
        Self {
            net: Some(net),
            ..self
        }
    }

    /// Adds the render mesh: V vertices (3 V rest positions, 4 V weights and 4 V output-node
    /// indices) and its triangles (3 T render-vertex indices).
    pub fn render(self, render: RenderMesh<'a>) -> Self {
        Self {
            render: Some(render),
            ..self
        }
    }

    /// Adds the deformation damping: per mode j, (ι_j, g_j, s_j) at `3 j`, 3 r entries
    /// ([`crate::Model::deformation_damping`]); an empty slice writes none.
    pub fn deformation_damping(self, coefficients: &'a [Real]) -> Self {
        Self {
            deformation_damping: coefficients,
            ..self
        }
    }

    /// Adds the period correction: per mode j, (ι_j, h_j, s_j) at `3 j`, 3 r entries
    /// ([`crate::Model::period_correction`]); an empty slice writes none.
    pub fn period_correction(self, coefficients: &'a [Real]) -> Self {
        Self {
            period_correction: coefficients,
            ..self
        }
    }

    /// Adds the whirl correction: per mode j, (ι_j, h_j, s_j) at `3 j`, 3 r entries
    /// ([`crate::Model::whirl_correction`]); an empty slice writes none.
    pub fn whirl_correction(self, coefficients: &'a [Real]) -> Self {
        Self {
            whirl_correction: coefficients,
            ..self
        }
    }

    /// Adds host-only metadata bytes (the runtime never reads them).
    pub fn metadata(self, metadata: &'a [u8]) -> Self {
        Self { metadata, ..self }
    }

    fn plan(&self) -> Result<Plan<'a>, WriteError> {
        use SectionKind as K;
        let m = &self.modes;
        let n = &self.nodes;
        let r = m.eigenvalues.len();
        let ns = n.masses.len();
        let no = n.output_nodes.len();
        let e = self.stencil.map_or(0, |s| s.neighbours.len());
        let mut fl = 0;
        if self.stencil.is_some() {
            fl |= flags::STENCIL;
        }
        if self.warping {
            fl |= flags::WARPING;
        }
        if self.net.is_some() {
            fl |= flags::NET;
        }
        let phi = self.phi.unwrap_or(PhiRows::F32(m.mode_rows));
        let mut p = Plan {
            header: [fl, count(r)?, count(ns)?, count(no)?, count(e)?],
            precision: phi.precision(),
            sections: [EMPTY; KNOWN_KINDS.len()],
            count: 0,
        };
        let big = |a: usize, b: usize| a.checked_mul(b).ok_or(WriteError::TooLarge);
        let terms = [
            (K::DeformationDamping, self.deformation_damping),
            (K::PeriodCorrection, self.period_correction),
            (K::WhirlCorrection, self.whirl_correction),
        ];
        if m.damping.len() != r {
            return Err(WriteError::Shape(K::Damping));
        }
        for (kind, xs) in terms {
            if !xs.is_empty() && xs.len() != big(3, r)? {
                return Err(WriteError::Shape(kind));
            }
        }
        if self.version == MODEL_FORMAT_V2 {
            p.reals(K::Eigenvalues, m.eigenvalues, r)?;
            p.reals(K::Damping, m.damping, r)?;
            for (kind, xs) in terms.into_iter().filter(|(_, xs)| !xs.is_empty()) {
                p.reals(kind, xs, big(3, r)?)?;
            }
        } else {
            let mut columns = 2;
            for ((_, xs), flag) in terms.iter().zip(flags::LAW_TERMS) {
                if !xs.is_empty() {
                    p.header[0] |= flag;
                    columns += 3;
                }
            }
            let [(_, dd), (_, pc), (_, wc)] = terms;
            let law = [m.eigenvalues, m.damping, dd, pc, wc];
            p.push(
                K::ModalLaw,
                Element::F32,
                4 * big(columns, r)?,
                Source::Columns(law),
            );
        }
        let entries = big(big(3, ns)?, r)?;
        if phi.len() != entries {
            return Err(WriteError::Shape(K::ModeRows));
        }
        match phi {
            PhiRows::F32(rows) => p.reals(K::ModeRows, rows, entries)?,
            PhiRows::F16(rows) => {
                p.push(K::ModeRows, Element::F16, 2 * entries, Source::Halves(rows));
            }
            PhiRows::I16 { rows, .. } => {
                p.push(K::ModeRows, Element::I16, 2 * entries, Source::Shorts(rows));
            }
        }
        if let PhiRows::I16 { scales, .. } = phi {
            p.reals(K::ModeScales, scales, r)?;
        }
        p.reals(K::UniformProjection, m.uniform_projection, big(3, r)?)?;
        p.reals(K::Masses, n.masses, ns)?;
        p.reals(K::RestPositions, n.rest_positions, big(3, ns)?)?;
        p.words(K::NodeIds, n.node_ids, ns)?;
        p.words(K::OutputNodes, n.output_nodes, no)?;
        if let Some(s) = self.stencil {
            p.words(K::StencilOffsets, s.offsets, ns + 1)?;
            p.words(K::StencilNeighbours, s.neighbours, e)?;
            p.reals(K::StencilWeights, s.weights, big(3, e)?)?;
        }
        if let Some(net) = self.net {
            let d = net.data;
            let (c, a) = (d.center, d.centroid);
            let scalars = [c[0], c[1], c[2], d.radius, a[0], a[1], a[2], d.poisson];
            p.push(
                K::NetScalars,
                Element::F32,
                4 * NET_SCALARS,
                Source::Scalars(scalars),
            );
            p.reals(K::NetRestUnit, d.rest_unit, big(3, ns)?)?;
            p.reals(K::NetGeodesic, d.geodesic, ns)?;
            p.reals(K::NetNearestAnchor, d.nearest_anchor, big(3, ns)?)?;
            if !d.hold.is_empty() {
                p.reals(K::NetHold, d.hold, ns)?;
            }
            plan_network(&mut p, net.network)?;
        }
        if let Some(mesh) = self.render {
            let rest = mesh.rest_positions.len();
            if rest == 0 || !rest.is_multiple_of(3) {
                return Err(WriteError::Shape(K::RenderVertices));
            }
            if !mesh.triangles.len().is_multiple_of(3) {
                return Err(WriteError::Shape(K::RenderTriangles));
            }
            let v = rest / 3;
            p.reals(K::RenderWeights, mesh.weights, big(4, v)?)?;
            p.reals(K::RenderVertices, mesh.rest_positions, rest)?;
            p.words(K::RenderTriangles, mesh.triangles, mesh.triangles.len())?;
            p.words(K::RenderNodes, mesh.nodes, big(4, v)?)?;
        }
        if !self.metadata.is_empty() {
            p.push(
                K::Metadata,
                Element::Bytes,
                self.metadata.len(),
                Source::Bytes(self.metadata),
            );
        }
        Ok(p)
    }

    /// The exact length in bytes of the file [`Self::write`] produces.
    ///
    /// # Errors
    /// [`WriteError::Shape`] if the sections disagree in length, [`WriteError::TooLarge`]
    /// beyond 4 GiB, [`WriteError::BadNetwork`] for a network that does not parse.
    pub fn encoded_len(&self) -> Result<usize, WriteError> {
        self.plan()?.offsets().map(|(_, len)| len)
    }

    /// Writes the file into `out[..encoded_len]` (any further bytes are left untouched) and
    /// returns its length. The file is 16-byte aligned relative to `out`'s start, so writing
    /// into an [`crate::Aligned`] buffer gives bytes [`crate::Model::from_bytes`] can borrow.
    ///
    /// # Errors
    /// As [`Self::encoded_len`], and [`WriteError::BufferTooSmall`].
    pub fn write(&self, out: &mut [u8]) -> Result<usize, WriteError> {
        let plan = self.plan()?;
        let (at, len) = plan.offsets()?;
        let file = out.get_mut(..len).ok_or(WriteError::BufferTooSmall)?;
        file.fill(0);
        let put = |file: &mut [u8], at: usize, v: u32| {
            if let Some(d) = file.get_mut(at..at + 4) {
                d.copy_from_slice(&v.to_le_bytes());
            }
        };
        file[0..4].copy_from_slice(&crate::ASSET_MAGIC);
        file[4..6].copy_from_slice(&self.version.to_le_bytes());
        file[6..8].copy_from_slice(&(HEADER_LEN as u16).to_le_bytes());
        put(file, 8, count(len)?);
        for (i, &h) in plan.header.iter().enumerate() {
            put(file, 16 + 4 * i, h);
        }
        file[36..38].copy_from_slice(&(plan.precision as u16).to_le_bytes());
        put(file, 40, count(plan.count)?);
        put(file, 44, HEADER_LEN as u32);
        for (i, (s, &off)) in plan.planned().iter().zip(&at).enumerate() {
            let e = HEADER_LEN + SECTION_ENTRY_LEN * i;
            put(file, e, s.kind as u32);
            put(file, e + 4, s.element as u32);
            put(file, e + 8, count(off)?);
            put(file, e + 12, count(s.len)?);
            let dst = file
                .get_mut(off..off + s.len)
                .ok_or(WriteError::BufferTooSmall)?;
            fill(dst, s.source);
        }
        let crc = model_crc(file);
        put(file, 12, crc);
        Ok(len)
    }
}

fn fill(dst: &mut [u8], source: Source<'_>) {
    fn reals(dst: &mut [u8], xs: &[Real]) {
        for (d, x) in dst.chunks_exact_mut(4).zip(xs) {
            d.copy_from_slice(&x.to_le_bytes());
        }
    }
    match source {
        Source::Reals(xs) => reals(dst, xs),
        Source::Columns(columns) => {
            let mut rest = dst;
            for xs in columns {
                let n = (4 * xs.len()).min(rest.len());
                let (d, tail) = core::mem::take(&mut rest).split_at_mut(n);
                reals(d, xs);
                rest = tail;
            }
        }
        Source::Scalars(xs) => reals(dst, &xs),
        Source::Words(xs) => {
            for (d, x) in dst.chunks_exact_mut(4).zip(xs) {
                d.copy_from_slice(&x.to_le_bytes());
            }
        }
        Source::Halves(xs) => {
            for (d, x) in dst.chunks_exact_mut(2).zip(xs) {
                d.copy_from_slice(&x.to_le_bytes());
            }
        }
        Source::Shorts(xs) => {
            for (d, x) in dst.chunks_exact_mut(2).zip(xs) {
                d.copy_from_slice(&x.to_le_bytes());
            }
        }
        Source::Shape(xs) => {
            for (d, x) in dst.chunks_exact_mut(4).zip(xs) {
                d.copy_from_slice(&x.to_le_bytes());
            }
        }
        Source::Bytes(b) => {
            for (d, s) in dst.iter_mut().zip(b) {
                *d = *s;
            }
        }
        Source::Dwn(part, view) => fill_network(dst, part, &view),
    }
}

/// Byte ranges of each part of a `.dwn`'s arrays, in file order, calling `f(part, layer,
/// offset, n_in, n_out)` for each.
fn walk_dwn(view: &DwnView<'_>, mut f: impl FnMut(DwnPart, usize, usize, usize)) {
    let mut at = 4 * NET_NORM_FLOATS;
    for l in 0..view.layers {
        let (n_in, n_out) = (view.sizes[l], view.sizes[l + 1]);
        f(DwnPart::Weights, at, n_in, n_out);
        at += n_in * n_out * view.bpw;
        if view.quantized {
            f(DwnPart::Scales, at, n_in, n_out);
            at += 4 * n_out;
        }
        f(DwnPart::Biases, at, n_in, n_out);
        at += 4 * n_out;
    }
}

fn fill_network(dst: &mut [u8], part: DwnPart, view: &DwnView<'_>) {
    let src = view.arrays;
    if part == DwnPart::Normalisation {
        let n = 4 * NET_NORM_FLOATS;
        if let (Some(d), Some(s)) = (dst.get_mut(..n), src.get(..n)) {
            d.copy_from_slice(s);
        }
        return;
    }
    let mut out = 0usize;
    let bpw = view.bpw;
    walk_dwn(view, |p, at, n_in, n_out| {
        if p != part {
            return;
        }
        if p == DwnPart::Weights {
            // Row-major (n_out rows of n_in) in the file, input-major in the asset.
            for j in 0..n_in {
                for o in 0..n_out {
                    let s = at + (o * n_in + j) * bpw;
                    if let (Some(d), Some(s)) = (dst.get_mut(out..out + bpw), src.get(s..s + bpw)) {
                        d.copy_from_slice(s);
                    }
                    out += bpw;
                }
            }
        } else if let (Some(d), Some(s)) = (
            dst.get_mut(out..out + 4 * n_out),
            src.get(at..at + 4 * n_out),
        ) {
            d.copy_from_slice(s);
            out += 4 * n_out;
        }
    });
}

#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
fn plan_network<'a>(p: &mut Plan<'a>, dwn: &'a [u8]) -> Result<(), WriteError> {
    use SectionKind as K;
    let (shape, arrays) = crate::net::parse_file(dwn).map_err(|_| WriteError::BadNetwork)?;
    if shape.base == crate::net::CorrectionBase::ModalWarping {
        p.header[0] |= flags::MODAL_WARPING_BASE;
    }
    let mut sizes = [0usize; 9];
    sizes.copy_from_slice(&shape.sizes);
    let view = DwnView {
        arrays,
        layers: shape.layers,
        sizes,
        bpw: shape.kind.bytes_per_weight(),
        quantized: shape.kind.quantized(),
    };
    let mut words = [0u32; NET_SHAPE_WORDS];
    words[0] = shape.kind as u32;
    words[1] = shape.material as u32;
    words[2] = shape.layers as u32;
    for (w, &s) in words[3..].iter_mut().zip(&shape.sizes) {
        *w = s as u32;
    }
    let (mut weights, mut outputs) = (0usize, 0usize);
    for l in 0..shape.layers {
        weights += shape.sizes[l] * shape.sizes[l + 1];
        outputs += shape.sizes[l + 1];
    }
    let element = match shape.kind {
        crate::net::WeightKind::F32 => Element::F32,
        crate::net::WeightKind::I16 => Element::I16,
        crate::net::WeightKind::I8 => Element::I8,
    };
    p.push(
        K::NetShape,
        Element::U32,
        4 * NET_SHAPE_WORDS,
        Source::Shape(words),
    );
    let norm = 4 * NET_NORM_FLOATS;
    p.push(
        K::NetNormalisation,
        Element::F32,
        norm,
        Source::Dwn(DwnPart::Normalisation, view),
    );
    p.push(
        K::NetWeights,
        element,
        weights * view.bpw,
        Source::Dwn(DwnPart::Weights, view),
    );
    if view.quantized {
        p.push(
            K::NetScales,
            Element::F32,
            4 * outputs,
            Source::Dwn(DwnPart::Scales, view),
        );
    }
    p.push(
        K::NetBiases,
        Element::F32,
        4 * outputs,
        Source::Dwn(DwnPart::Biases, view),
    );
    Ok(())
}

#[cfg(not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")))]
fn plan_network(_: &mut Plan<'_>, _: &[u8]) -> Result<(), WriteError> {
    Err(WriteError::BadNetwork)
}
