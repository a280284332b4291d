//! The runtime as an engine part: a read-only [`Model`] borrowed in place from the asset's
//! bytes and shared by any number of instances, and a small per-instance [`State`] in caller
//! memory (ARCHITECTURE.md, "The runtime as an engine part").
//!
//! The step integrates `q̈ + C_r q̇ + Λ q = Φᵀ f` per mode (Newmark β = ¼, γ = ½,
//! `crate::newmark`), reconstructs ũ = Φ q on the nodes it needs, and with a network corrects
//! each output node, u = ũ + δu (paper §3.3, §6). [`Model::from_bytes`] validates the file once
//! and copies nothing: Φ, λ, masses, stencils and the network stay where the bytes are — flash,
//! an mmap, `include_bytes!` ([`Aligned`]) — and a `Model` is a `Copy` handle of borrowed
//! slices and a few scalars, `Send + Sync`, that many threads can step their own states with.
//!
//! ```
//! # fn demo(bytes: &[u8]) -> Result<(), Box<dyn core::error::Error>> {
//! use deepwarp_runtime::{Load, Model, Prepared, State};
//! let model = Model::from_bytes(bytes)?; // 16-byte-aligned bytes, validated, not copied
//! let mut shared = vec![0.0f32; model.prepared_len()];
//! let prepared = Prepared::new(&model, &mut shared)?; // once per model, shared by every state
//! let mut words = vec![0.0f32; model.state_len()];
//! let mut state = State::new(&model, &prepared, &mut words)?; // at rest
//! let mut out = vec![0.0f32; model.output_len()];
//! model.step(&mut state, 1.0 / 60.0, Load::uniform([0.0, -9.81, 0.0]), &mut out)?;
//! # Ok(()) }
//! ```
//!
//! # Layout (format version 3, all little-endian; version 2 is still read)
//!
//! A fixed 64-byte header, a section table, then the sections. A fixed little-endian header
//! rather than a postcard-encoded one: every field sits at a known offset, so a C tool,
//! a Python script or a hex dump writes and reads it without a varint decoder, and the reader
//! can check it without copying it anywhere.
//!
//! | bytes | field |
//! |---|---|
//! | 0..4 | magic `DWA\0` ([`crate::ASSET_MAGIC`]) |
//! | 4..6 | format version, `u16` = 3 ([`MODEL_FORMAT_VERSION`]; 2, [`MODEL_FORMAT_V2`], is still read) |
//! | 6..8 | header length, `u16` = 64 ([`HEADER_LEN`]) |
//! | 8..12 | file length in bytes, `u32` (the file is exactly this long) |
//! | 12..16 | CRC-32/IEEE ([`crate::crc32`]'s variant) of every byte of the file except these four: bytes 0..12 then 16..end ([`model_crc`]) |
//! | 16..20 | [`flags`]: stencil, warping, network, the network's modal-warping base, and (version 3) which corrections the modal law has |
//! | 20..24 | r, modes |
//! | 24..28 | N_s, stored nodes (output nodes plus the stencil neighbours they need) |
//! | 28..32 | N_o, output nodes |
//! | 32..36 | E, stencil entries (0 without a stencil) |
//! | 36..38 | Φ precision, `u16` ([`PhiPrecision`]: 0 f32, 1 binary16, 2 i16 with per-mode scales) |
//! | 38..40 | reserved, 0 |
//! | 40..44 | section count S |
//! | 44..48 | section table offset, = 64 |
//! | 48..64 | reserved, 0 |
//! | 64..64 + 16 S | section table: per section `kind`, `element` ([`Element`]: 0 bytes, 1 f32, 2 u32, 3 i16, 4 i8, 5 binary16), `offset`, `length` in bytes, four `u32` |
//! | … | the sections, packed in table order: each at the first 16-byte boundary after the previous one (after the table for the first), zero padding between, the file ending with the last |
//!
//! Sections ([`SectionKind`]; r modes, N_s stored nodes, N_o output nodes, E stencil entries;
//! V render vertices and T render triangles, counted from their sections' lengths):
//!
//! | kind | section | element × count | present |
//! |---|---|---|---|
//! | 1 | eigenvalues λ_j ≥ 0 | f32 × r | version 2 only |
//! | 2 | damping c_j ≥ 0 | f32 × r | version 2 only |
//! | 3 | mode rows: DOF (i, a) at `(3 i + a) r` ([`PhiRows`]) | f32, binary16 or i16 (the precision's) × 3 N_s r | always |
//! | 4 | uniform projection Φᵀ M e_a over all mesh nodes, axis a at `a r` | f32 × 3 r | always |
//! | 5 | masses m_i ≥ 0 | f32 × N_s | always |
//! | 6 | rest positions x̄_i | f32 × 3 N_s | always |
//! | 7 | mesh node ids (opaque) | u32 × N_s | always |
//! | 8 | output nodes (stored-node indices < N_s) | u32 × N_o | always |
//! | 9 | stencil offsets (CSR, 0 … E) | u32 × (N_s + 1) | [`flags::STENCIL`] |
//! | 10 | stencil neighbours (< N_s, ≠ own node) | u32 × E | [`flags::STENCIL`] |
//! | 11 | stencil weights w_ik | f32 × 3 E | [`flags::STENCIL`] |
//! | 12 | network scalars: sphere centre (3), radius (1), anchors' centroid (3), ν (1) | f32 × 8 | [`flags::NET`] |
//! | 13 | unit-sphere rest positions | f32 × 3 N_s | [`flags::NET`] |
//! | 14 | geodesic g | f32 × N_s | [`flags::NET`] |
//! | 15 | nearest anchor's unit-sphere position | f32 × 3 N_s | [`flags::NET`] |
//! | 16 | network shape: weight kind, material, layers L, widths (9) | u32 × 12 | [`flags::NET`] |
//! | 17 | normalisation μ_in, σ_in, f_min, f_max (8 each), μ_out, σ_out (3 each), B | f32 × 39 | [`flags::NET`] |
//! | 18 | weights of every layer, each input-major | f32, i16 or i8 × Σ n_in n_out | [`flags::NET`] |
//! | 19 | per-output-channel scales of every layer | f32 × Σ n_out | [`flags::NET`], i16/i8 weights |
//! | 20 | biases of every layer | f32 × Σ n_out | [`flags::NET`] |
//! | 21 | host-only metadata (never read by the runtime) | bytes | optional |
//! | 22 | mode scales s_j > 0: Φ_ij = Φ̂_ij s_j | f32 × r | precision i16 |
//! | 23 | deformation damping (ι_j, g_j, s_j) ≥ 0 per mode at `3 j` ([`Model::deformation_damping`]) | f32 × 3 r | version 2, optional |
//! | 24 | hold h (absent: 0 at every node) | f32 × N_s | optional, [`flags::NET`] |
//! | 25 | period correction (ι_j, h_j, s_j) ≥ 0 per mode at `3 j` ([`Model::period_correction`]) | f32 × 3 r | version 2, optional |
//! | 26 | whirl correction (ι_j, h_j, s_j) ≥ 0 per mode at `3 j` ([`Model::whirl_correction`]) | f32 × 3 r | version 2, optional |
//! | 27 | the modal law: columns of r — λ_j ≥ 0, c_j ≥ 0, then the three columns (ι, gain, saturation, mode j's at `3 j`) of each correction the flags name, in the order deformation damping, period correction, whirl correction | f32 × r (2 + 3 terms) | version 3, always |
//! | 0x100 | render-mesh barycentric weights w_vk, vertex v's four at `4 v`, each vertex's summing to 1 | f32 × 4 V | render mesh |
//! | 0x101 | render-mesh rest positions x̄_v (V is this length / 3, ≥ 1) | f32 × 3 V | render mesh |
//! | 0x102 | render-mesh triangles (render-vertex indices < V) | u32 × 3 T | render mesh |
//! | 0x103 | render-mesh weight nodes: the output-node index (< N_o) each weight multiplies | u32 × 4 V | render mesh |
//! | 0x200–0x201 | reserved: substructuring (domain table, interface frames) | – | rejected in v2 |
//!
//! # Extending the format
//! A section kind is a number that is never reused. A body of several domains (paper §4,
//! substructuring) is added as new kinds — a domain table listing per domain its modal
//! subspace (its own eigenvalue, damping and mode-row sections, by table index), its parent
//! and its interface frame — beside the version-3 kinds, which stay the single-domain case; a
//! render mesh is the optional group 0x100–0x103: all four sections or none ([`RenderMesh`],
//! written into an engine's vertex buffer by [`Model::render_positions`]; an asset without
//! them loads and steps as before). A reader rejects every
//! kind it does not read ([`LoadError::UnsupportedSection`]), so it never steps a body it only
//! half understands; a new Φ precision is a new [`PhiPrecision`] value, rejected the same way.
//!
//! # Borrowing in place
//! The file must start at a 16-byte-aligned address ([`LoadError::Misaligned`] otherwise;
//! [`copy_aligned`] copies unaligned bytes once into caller storage, and [`Aligned`] aligns a
//! `static` or `include_bytes!`). Every section is then aligned for its element type and is
//! viewed as `&[f32]`, `&[u32]`, `&[i16]` or `&[i8]` by `bytemuck::try_cast_slice` — a
//! checked, safe reinterpretation, no decoding. The arrays are little-endian, so this is only
//! possible on little-endian targets (every platform the runtime is built for); on a
//! big-endian target [`Model::from_bytes`] returns [`LoadError::BigEndianTarget`].
//!
//! # Validation
//! [`Model::from_bytes`] rejects, as a [`LoadError`] and never a panic: short or long input, bad
//! magic, other versions, nonzero reserved fields, a CRC mismatch, unknown flags, zero or
//! inconsistent counts, a feature-gated flag whose cargo feature is off, any NaN or infinity
//! (binary16 mode rows included), a negative λ, c, m, deformation-damping or period-correction coefficient, a mode
//! scale that is not > 0, Φ rows whose absolute sums overflow, an output or stencil index ≥ N_s,
//! a stencil that is not a CSR partition or lists a node as its own neighbour, an output node
//! without a stencil row when there is a network, a network `crate::net` rejects — and beyond
//! that a misaligned slice, a section table that is not packed in order with zero padding, a
//! section listed twice, of the wrong element type (the mode rows' must be the precision's),
//! missing, or not allowed by the flags (the mode scales exactly with i16 rows), an unknown or
//! reserved section kind and an unknown Φ precision. The overflow guard's row bound is computed
//! from the decoded Φ. A render mesh must have all four of its sections with consistent lengths
//! (V ≥ 1), finite weights and rest positions, each vertex's weights summing to 1
//! ([`LoadError::WeightSum`]), every weight node < N_o and every triangle index < V. The
//! deformation damping and the period correction, when present, have exactly 3 r coefficients
//! each.

mod align;
#[cfg(test)]
mod coefficient_tests;
#[cfg(test)]
mod damping_tests;
mod error;
mod format;
#[cfg(feature = "alloc")]
mod owned;
#[cfg(test)]
mod period_tests;
mod phi;
mod positions;
mod prepared;
mod render;
#[cfg(test)]
mod stage_tests;
mod state;
mod step;
#[cfg(test)]
mod tests;
pub(crate) mod validate;
#[cfg(test)]
mod whirl_tests;
mod writer;

pub use crate::net_nodes::NetNodeData;
pub use align::{Aligned, copy_aligned};
pub use error::{LoadError, Section};
pub use format::{
    CRC_FIELD, Element, HEADER_LEN, MODEL_FORMAT_V2, MODEL_FORMAT_VERSION, NET_SCALARS,
    NET_SHAPE_WORDS, PhiPrecision, SECTION_ALIGN, SECTION_ENTRY_LEN, SectionKind, flags, model_crc,
};
#[cfg(feature = "alloc")]
pub use owned::{OwnedModel, OwnedState};
pub use phi::{
    NarrowError, PhiRows, f16_is_finite, f16_to_f32, f32_to_f16, narrow_rows_f16, quantize_rows_i16,
};
pub use prepared::{PREPARED_HEADER_WORDS, Prepared};
pub use render::RenderMesh;
pub use state::{STATE_HEADER_WORDS, State, StateView};
pub use step::DEFORMATION_RHO2_MAX;
pub use writer::{AssetWriter, ModeSections, NetSections, NodeSections, WriteError};

use crate::Real;
use format::{Layout, Span};
use validate::{check_finite, check_indices, check_non_negative, row_bound, validate_stencil};

/// The gradient stencil (CSR over stored nodes).
#[derive(Clone, Copy, Debug)]
pub struct Stencil<'a> {
    /// Row starts, N_s + 1 entries, from 0 to E.
    pub offsets: &'a [u32],
    /// Neighbour stored-node indices, E entries.
    pub neighbours: &'a [u32],
    /// Weight 3-vectors w_ik, 3 E entries.
    pub weights: &'a [Real],
}

/// The network and the static per-node data of its features, borrowed from the asset.
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
#[derive(Clone, Copy, Debug)]
pub(crate) struct ModelNet<'a> {
    pub net: crate::net::Net<'a>,
    pub st: crate::correction::NetStatic<'a>,
}

/// A validated model asset, borrowed in place: read-only, shared by every instance.
///
/// `Copy`: a value of borrowed slices and scalars (about 1 KiB with a network, whose layer
/// table and normalisation it holds by value); pass `&Model` in hot code.
#[derive(Clone, Copy, Debug)]
pub struct Model<'a> {
    bytes: &'a [u8],
    crc: u32,
    modes: usize,
    stored: usize,
    output: usize,
    warping: bool,
    /// max over Φ rows of Σ_j |Φ_row,j|: |ũ component| ≤ row_bound · max_j |q_j|.
    row_bound: Real,
    eigenvalues: &'a [Real],
    damping: &'a [Real],
    /// Per mode (ι_j, g_j, s_j), or empty without deformation damping.
    deformation_damping: &'a [Real],
    /// Per mode (ι_j, h_j, s_j), or empty without a period correction.
    period_correction: &'a [Real],
    /// Per mode (ι_j, h_j, s_j), or empty without a whirl correction.
    whirl_correction: &'a [Real],
    phi: PhiRows<'a>,
    projection: &'a [Real],
    masses: &'a [Real],
    rest_positions: &'a [Real],
    node_ids: &'a [u32],
    output_nodes: &'a [u32],
    stencil: Option<Stencil<'a>>,
    metadata: &'a [u8],
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    net: Option<ModelNet<'a>>,
    render: Option<RenderMesh<'a>>,
    /// What the load proved about the render mesh's values (zero without one).
    render_bound: render::RenderBound,
}

/// The bytes of `span`, or empty for an absent section.
fn raw(bytes: &[u8], span: Option<Span>) -> &[u8] {
    span.and_then(|s| bytes.get(s.offset..s.offset + s.len))
        .unwrap_or(&[])
}

/// A section's bytes viewed as `T`s in place (empty when absent or not viewable, which
/// validation has excluded).
fn view<T: bytemuck::Pod>(bytes: &[u8], span: Option<Span>) -> &[T] {
    bytemuck::try_cast_slice(raw(bytes, span)).unwrap_or(&[])
}

/// Whether `bytes` starts at a 16-byte boundary.
fn aligned(bytes: &[u8]) -> bool {
    bytes.as_ptr().align_offset(format::SECTION_ALIGN) == 0
}

impl<'a> Model<'a> {
    /// Validates the asset (format version 3 or 2) in `bytes` completely and borrows it in place.
    ///
    /// # Errors
    /// [`LoadError::Misaligned`] unless `bytes` starts at a 16-byte-aligned address,
    /// [`LoadError::BigEndianTarget`] on big-endian targets, and every check listed in the
    /// [module documentation](self).
    pub fn from_bytes(bytes: &'a [u8]) -> Result<Self, LoadError> {
        Self::load(bytes).map(|(model, _)| model)
    }

    /// [`Model::from_bytes`], also returning the checked layout.
    pub(crate) fn load(bytes: &'a [u8]) -> Result<(Self, Layout), LoadError> {
        if cfg!(target_endian = "big") {
            return Err(LoadError::BigEndianTarget);
        }
        if !aligned(bytes) {
            return Err(LoadError::Misaligned);
        }
        let layout = format::parse(bytes)?;
        check_layout(&layout)?;
        let mut model = Self::bind(bytes, &layout);
        model.row_bound = model.validate(&layout)?;
        if let Some(mesh) = &model.render {
            model.render_bound = render::validate(mesh, model.output)?;
        }
        Ok((model, layout))
    }

    /// The model over bytes whose layout [`format::parse`] and [`check_layout`] accepted:
    /// slicing only, no value checks (`row_bound` and `render_bound` are left 0 for the
    /// caller to set).
    pub(crate) fn bind(bytes: &'a [u8], layout: &Layout) -> Self {
        use SectionKind as K;
        let span = |k| layout.span(k);
        let law = bind_law(bytes, layout);
        let stencil = layout.has(flags::STENCIL).then(|| Stencil {
            offsets: view(bytes, span(K::StencilOffsets)),
            neighbours: view(bytes, span(K::StencilNeighbours)),
            weights: view(bytes, span(K::StencilWeights)),
        });
        Self {
            bytes,
            crc: layout.crc,
            modes: layout.modes,
            stored: layout.stored,
            output: layout.output,
            warping: layout.has(flags::WARPING),
            row_bound: 0.0,
            eigenvalues: law[0],
            damping: law[1],
            deformation_damping: law[2],
            period_correction: law[3],
            whirl_correction: law[4],
            phi: match layout.precision {
                PhiPrecision::F32 => PhiRows::F32(view(bytes, span(K::ModeRows))),
                PhiPrecision::F16 => PhiRows::F16(view(bytes, span(K::ModeRows))),
                PhiPrecision::I16 => PhiRows::I16 {
                    rows: view(bytes, span(K::ModeRows)),
                    scales: view(bytes, span(K::ModeScales)),
                },
            },
            projection: view(bytes, span(K::UniformProjection)),
            masses: view(bytes, span(K::Masses)),
            rest_positions: view(bytes, span(K::RestPositions)),
            node_ids: view(bytes, span(K::NodeIds)),
            output_nodes: view(bytes, span(K::OutputNodes)),
            stencil,
            metadata: raw(bytes, span(K::Metadata)),
            #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
            net: if layout.has(flags::NET) {
                bind_net(bytes, layout)
            } else {
                None
            },
            render: render::bind(bytes, layout),
            render_bound: render::RenderBound::default(),
        }
    }

    /// Checks every value (the layout is already checked); returns the mode-row bound.
    pub(crate) fn validate(&self, layout: &Layout) -> Result<Real, LoadError> {
        let n = self.stored;
        check_finite(self.eigenvalues, Section::Eigenvalues)?;
        check_non_negative(self.eigenvalues, Section::Eigenvalues)?;
        check_finite(self.damping, Section::Damping)?;
        check_non_negative(self.damping, Section::Damping)?;
        check_finite(self.deformation_damping, Section::DeformationDamping)?;
        check_non_negative(self.deformation_damping, Section::DeformationDamping)?;
        check_finite(self.period_correction, Section::PeriodCorrection)?;
        check_non_negative(self.period_correction, Section::PeriodCorrection)?;
        check_finite(self.whirl_correction, Section::WhirlCorrection)?;
        check_non_negative(self.whirl_correction, Section::WhirlCorrection)?;
        let r = self.modes;
        let bound = match self.phi {
            PhiRows::F32(rows) => {
                check_finite(rows, Section::ModeRows)?;
                row_bound(rows, r, &[])
            }
            PhiRows::F16(rows) => {
                if !rows.iter().all(|&h| f16_is_finite(h)) {
                    return Err(LoadError::NonFinite(Section::ModeRows));
                }
                row_bound(rows, r, &[])
            }
            PhiRows::I16 { rows, scales } => {
                check_finite(scales, Section::ModeScales)?;
                if !scales.iter().all(|&s| s > 0.0) {
                    return Err(LoadError::Negative(Section::ModeScales));
                }
                row_bound(rows, r, scales)
            }
        };
        if !bound.is_finite() {
            return Err(LoadError::NonFinite(Section::ModeRows));
        }
        check_finite(self.projection, Section::UniformProjection)?;
        check_finite(self.masses, Section::Masses)?;
        check_non_negative(self.masses, Section::Masses)?;
        check_finite(self.rest_positions, Section::RestPositions)?;
        check_indices(self.output_nodes, n, Section::OutputNodes)?;
        if let Some(st) = self.stencil {
            check_finite(st.weights, Section::StencilWeights)?;
            check_indices(st.neighbours, n, Section::StencilNeighbours)?;
            validate_stencil(st.offsets, st.neighbours, st.neighbours.len())?;
        }
        #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
        if layout.has(flags::NET) {
            self.validate_net(layout)?;
        }
        #[cfg(not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")))]
        let _ = layout;
        Ok(bound)
    }

    /// The network's checks (as `net::Net::load` makes them on a `.dwn` file), on the
    /// borrowed sections.
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    fn validate_net(&self, layout: &Layout) -> Result<(), LoadError> {
        let st = self.stencil.ok_or(LoadError::BadCounts)?;
        // Every output node needs its own stencil row: w_i is a network input.
        for &k in self.output_nodes {
            let k = k as usize;
            match (st.offsets.get(k), st.offsets.get(k + 1)) {
                (Some(lo), Some(hi)) if hi > lo => {}
                _ => return Err(LoadError::BadStencil),
            }
        }
        let parts = net_parts(self.bytes, layout).ok_or(LoadError::BadNetwork)?;
        crate::net::Net::validate_parts(&parts).map_err(error::from_net)?;
        let statics = net_static(self.bytes, layout);
        let arrays = [
            statics.rest_unit,
            statics.geodesic,
            statics.nearest_anchor,
            statics.hold,
        ];
        for xs in arrays {
            check_finite(xs, Section::NetStatic)?;
        }
        let scalars: &[Real] = view(self.bytes, layout.span(SectionKind::NetScalars));
        check_finite(scalars, Section::NetStatic)?;
        let net = crate::net::Net::from_parts(&parts).ok_or(LoadError::BadNetwork)?;
        // ρ B bounds |δu|; with |ũ| ≤ f32::MAX / 2 the sum ũ + δu then stays finite.
        let radius = statics.radius;
        if !(radius > 0.0 && radius * net.correction_bound() <= Real::MAX * 0.25) {
            return Err(LoadError::BadNetwork);
        }
        Ok(())
    }

    /// The asset's CRC-32, its identity: a [`State`] remembers it and [`Model::step`] refuses
    /// a state made for another model.
    pub fn crc(&self) -> u32 {
        self.crc
    }

    /// The whole asset, as borrowed.
    pub fn bytes(&self) -> &'a [u8] {
        self.bytes
    }

    /// f32 words of per-instance state ([`State::new`]'s storage):
    /// [`STATE_HEADER_WORDS`] + 3 r (q, q̇, q̈) + with warping or a network 3 N_s (ũ of the
    /// stored nodes) + with a network 2 N_o (the p, d cache) + the scratch, 3 r words for
    /// the modal force and the staged Newmark update. The widened network weights are not
    /// per instance: they are in the [`Prepared`] every state borrows
    /// ([`Model::prepared_len`]).
    pub fn state_len(&self) -> usize {
        state::StateDims::of(self).len()
    }

    /// Length of [`Model::step`]'s output: 3 per output node.
    pub fn output_len(&self) -> usize {
        3 * self.output
    }

    /// Length of a per-node force slice ([`crate::Load::forces`]): 3 per stored node.
    pub fn force_len(&self) -> usize {
        3 * self.stored
    }

    /// r, the number of modes.
    pub fn mode_count(&self) -> usize {
        self.modes
    }

    /// N_s, the number of stored nodes.
    pub fn stored_node_count(&self) -> usize {
        self.stored
    }

    /// N_o, the number of output nodes.
    pub fn output_node_count(&self) -> usize {
        self.output
    }

    /// Whether this model applies stiffness warping.
    pub fn uses_warping(&self) -> bool {
        self.warping
    }

    /// Whether this model carries a correction network ([`Model::step`] then writes the
    /// corrected u).
    pub fn has_net(&self) -> bool {
        #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
        {
            self.net.is_some()
        }
        #[cfg(not(any(feature = "net-f32", feature = "net-i16", feature = "net-i8")))]
        {
            false
        }
    }

    /// The correction network, if any.
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    pub fn net(&self) -> Option<&crate::net::Net<'a>> {
        self.net.as_ref().map(|n| &n.net)
    }

    /// The static per-node data of the network's features (`Net*` sections), if any.
    #[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
    pub fn net_node_data(&self) -> Option<NetNodeData<'a>> {
        self.net.as_ref().map(|n| n.st)
    }

    /// λ_j per mode.
    pub fn eigenvalues(&self) -> &'a [Real] {
        self.eigenvalues
    }

    /// c_j per mode.
    pub fn damping(&self) -> &'a [Real] {
        self.damping
    }

    /// The deformation damping's coefficients, per mode j at `3 j`: the inverse squared
    /// amplitude scale ι_j, the gain g_j and the saturation s_j, all ≥ 0; empty when the asset
    /// has none (the damping is then c_j alone). With them, each step damps mode j with
    ///
    /// ```text
    /// c_j(q) = c_j + g_j ρ² / (1 + s_j ρ²),   ρ² = Σ_k ι_k q_k²
    /// ```
    ///
    /// from the step's starting q: the stiffness-proportional damping a nonlinear body's
    /// deformed poses see beyond the linear modes' (`docs/dynamics.md`), at most c_j + g_j / s_j
    /// (or growing as ρ² where s_j = 0, ρ² capped at [`DEFORMATION_RHO2_MAX`]); a mode of a
    /// [`Model::whirl_correction`]'s plane takes the radial share of the extra term. O(r) per
    /// step.
    pub fn deformation_damping(&self) -> &'a [Real] {
        self.deformation_damping
    }

    /// The period correction's coefficients, per mode j at `3 j`: the inverse squared
    /// amplitude scale ι_j, the gain h_j and the saturation s_j, all ≥ 0; empty when the asset
    /// has none (every modal mass is then 1). With them, mode j's modal mass in a step is
    ///
    /// ```text
    /// μ_j = 1 + h_j ρ_f² / (1 + s_j ρ_f²),   ρ_f² = Σ_k ι_k (f_k / λ_k)²
    /// ```
    ///
    /// (modes with λ_k = 0 left out of the sum, ρ_f² capped at [`DEFORMATION_RHO2_MAX`]), and
    /// the step is Newmark's for μ_j q̈ + c_j q̇ + λ_j q = f_j: the static equilibrium stays
    /// λ_j q = f_j and only the period about it grows, by √μ_j. ρ_f is the amplitude of the
    /// step's modal load f = Φᵀ f's linear answer, not of the pose, so a constant load keeps
    /// μ constant and a released body (f = 0) swings with μ = 1. Stiffness warping stiffens
    /// more than a nonlinear body about a deformed equilibrium (`docs/dynamics.md`); μ_j puts
    /// the period back. When μ_j changes between steps, q̇_j is rescaled by √(μ_old / μ_new)
    /// so that ½ μ_j q̇_j² carries over, and q̈_j so that μ_j q̈_j + c_j q̇_j is unchanged: no
    /// sequence of loads can make the modal energy grow through μ. O(r) per step.
    pub fn period_correction(&self) -> &'a [Real] {
        self.period_correction
    }

    /// The whirl correction: per mode j at `3 j`, the inverse squared amplitude scale ι_j, the
    /// gain h_j and the saturation s_j, all ≥ 0; empty when the asset has none. The modes with
    /// ι_j > 0 (two bending modes, say) span the whirl plane W. Each step, from its starting
    /// q and q̇ over W, with ρ² = Σ_W ι_k q_k² and the squared turning rate of q's direction
    ///
    /// ```text
    /// ω² = Σ_{j<k in W} (q_j q̇_k − q_k q̇_j)² / |q_W|⁴,
    /// ```
    ///
    /// each mode j of W gets the modal force −(1 − κ_j) μ_j ω² q_j on the step's end q (a
    /// stiffness (1 − κ_j) ω² per unit modal mass added for the step; μ_j = 1 without a period
    /// correction), with κ_j = 1 / (1 + h_j ρ² / (1 + s_j ρ²)) ∈ (0, 1] (ρ² capped at
    /// [`DEFORMATION_RHO2_MAX`]).
    ///
    /// A deflection turning about the body's axis with rate ω is pulled outwards by the
    /// centrifugal load μ ω² q of the modal equation; this keeps the share κ of it that is
    /// left once the inertial load is rotated back to the rest frame, as stiffness warping
    /// rotates every other load (`docs/dynamics.md`). So a whirl turns with ω² = λ / (κ μ),
    /// where the modal equation alone gives λ / μ. The force is along q: it vanishes for a
    /// swing in one plane (ω = 0), keeps the angular momentum of q in W (modes of equal λ
    /// turn as one isotropic system within a step), and is smaller than the centrifugal term
    /// it reduces, so the effective centrifugal load stays ≥ 0. Taking ω² at the step's start lags a
    /// radial swing of the whirl and damps it slightly, never the other way: the stiffness
    /// falls as the radius grows.
    ///
    /// With a [`Model::deformation_damping`] too, each mode of W takes the share
    /// χ = (q_W·q̇_W)² / (|q_W|²|q̇_W|²) ∈ [0, 1] of its extra damping (from the step's start;
    /// χ = 1 when q does not turn): the extra term damps motion along the deflection, where a
    /// deformed body's material swings along arcs, and a whirl moves across it. A swing in
    /// one plane keeps all of it, a circular whirl none; the damping stays ≥ c_j, so the step
    /// still never adds energy. O(r) per step.
    pub fn whirl_correction(&self) -> &'a [Real] {
        self.whirl_correction
    }

    /// Φ rows of the stored nodes as `f32`: DOF (i, a) at `(3 i + a) r` — empty unless
    /// [`Model::phi_precision`] is [`PhiPrecision::F32`] ([`Model::phi_rows`] has every
    /// precision).
    pub fn mode_rows(&self) -> &'a [Real] {
        match self.phi {
            PhiRows::F32(rows) => rows,
            _ => &[],
        }
    }

    /// Φ rows of the stored nodes in the asset's precision, borrowed in place.
    pub fn phi_rows(&self) -> PhiRows<'a> {
        self.phi
    }

    /// The precision the asset stores Φ in.
    pub fn phi_precision(&self) -> PhiPrecision {
        self.phi.precision()
    }

    /// Φᵀ M e_a, axis a at `a r`.
    pub fn uniform_projection(&self) -> &'a [Real] {
        self.projection
    }

    /// Lumped mass per stored node.
    pub fn masses(&self) -> &'a [Real] {
        self.masses
    }

    /// Rest position per stored node (3 each).
    pub fn rest_positions(&self) -> &'a [Real] {
        self.rest_positions
    }

    /// Mesh node id per stored node.
    pub fn node_ids(&self) -> &'a [u32] {
        self.node_ids
    }

    /// Stored-node index of each output node.
    pub fn output_nodes(&self) -> &'a [u32] {
        self.output_nodes
    }

    /// The gradient stencil, if the asset has one.
    pub fn stencil(&self) -> Option<Stencil<'a>> {
        self.stencil
    }

    /// The host-only metadata bytes (empty if none); the runtime never reads them.
    pub fn metadata(&self) -> &'a [u8] {
        self.metadata
    }
}

/// What [`check_layout`] expects of one section.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Need {
    /// Must be absent (the flags exclude it).
    Absent,
    /// Must be present with exactly this many bytes.
    Exact(usize),
    /// Must be present; its length is checked with the values (the network's arrays).
    Present,
    /// May be present.
    Optional,
}

/// The layout checks that need the counts but no values: nonzero counts, flags against cargo
/// features, every required section present with its exact length, no section the flags
/// exclude.
/// Columns of r in a version-3 modal law: λ and c, and three per term `flags` names.
pub(crate) fn law_columns(flags: u32) -> usize {
    2 + 3 * flags::LAW_TERMS.iter().filter(|&&t| flags & t != 0).count()
}

/// The per-mode slices of the modal dynamics: from the version-3 law's columns, or the
/// version-2 sections (each correction empty when absent).
fn bind_law<'a>(bytes: &'a [u8], layout: &Layout) -> [&'a [Real]; 5] {
    use SectionKind as K;
    let span = |k| layout.span(k);
    if layout.version == format::MODEL_FORMAT_V2 {
        return [
            view(bytes, span(K::Eigenvalues)),
            view(bytes, span(K::Damping)),
            view(bytes, span(K::DeformationDamping)),
            view(bytes, span(K::PeriodCorrection)),
            view(bytes, span(K::WhirlCorrection)),
        ];
    }
    let law: &[Real] = view(bytes, span(K::ModalLaw));
    let r = layout.modes;
    let (lambda, rest) = law.split_at(r.min(law.len()));
    let (damping, mut rest) = rest.split_at(r.min(rest.len()));
    let mut terms: [&[Real]; 3] = [&[]; 3];
    for (term, flag) in terms.iter_mut().zip(flags::LAW_TERMS) {
        if layout.has(flag) {
            let (t, tail) = rest.split_at((3 * r).min(rest.len()));
            *term = t;
            rest = tail;
        }
    }
    [lambda, damping, terms[0], terms[1], terms[2]]
}

pub(crate) fn check_layout(layout: &Layout) -> Result<(), LoadError> {
    use SectionKind as K;
    let has_stencil = layout.has(flags::STENCIL);
    let warping = layout.has(flags::WARPING);
    let net = layout.has(flags::NET);
    if ((warping || net) && !has_stencil) || (layout.has(flags::MODAL_WARPING_BASE) && !net) {
        return Err(LoadError::BadCounts);
    }
    if warping && !cfg!(feature = "warping") {
        return Err(LoadError::FeatureDisabled);
    }
    if net
        && !cfg!(any(
            feature = "net-f32",
            feature = "net-i16",
            feature = "net-i8"
        ))
    {
        return Err(LoadError::FeatureDisabled);
    }
    let (r, n, o, e) = (layout.modes, layout.stored, layout.output, layout.entries);
    if r == 0 || n == 0 || o == 0 || (!has_stencil && e != 0) {
        return Err(LoadError::BadCounts);
    }
    let mul = |a: usize, b: usize| a.checked_mul(b).ok_or(LoadError::BadCounts);
    let words = |count: usize| mul(count, 4).map(Need::Exact);
    let mut want = [Need::Absent; format::KNOWN_KINDS.len()];
    let mut set = |k: SectionKind, need: Need| {
        if let Some(slot) = k.slot().and_then(|s| want.get_mut(s)) {
            *slot = need;
        }
    };
    if layout.version == format::MODEL_FORMAT_V2 {
        set(K::Eigenvalues, words(r)?);
        set(K::Damping, words(r)?);
        for k in [
            K::DeformationDamping,
            K::PeriodCorrection,
            K::WhirlCorrection,
        ] {
            if layout.span(k).is_some() {
                set(k, words(mul(3, r)?)?);
            }
        }
    } else {
        set(K::ModalLaw, words(mul(r, law_columns(layout.flags))?)?);
    }
    let phi = layout.precision;
    set(
        K::ModeRows,
        Need::Exact(mul(mul(mul(3, n)?, r)?, phi.element().size())?),
    );
    if phi == PhiPrecision::I16 {
        set(K::ModeScales, words(r)?);
    }
    set(K::UniformProjection, words(mul(3, r)?)?);
    set(K::Masses, words(n)?);
    set(K::RestPositions, words(mul(3, n)?)?);
    set(K::NodeIds, words(n)?);
    set(K::OutputNodes, words(o)?);
    set(K::Metadata, Need::Optional);
    if has_stencil {
        set(
            K::StencilOffsets,
            words(n.checked_add(1).ok_or(LoadError::BadCounts)?)?,
        );
        set(K::StencilNeighbours, words(e)?);
        set(K::StencilWeights, words(mul(3, e)?)?);
    }
    if net {
        set(K::NetScalars, words(NET_SCALARS)?);
        set(K::NetRestUnit, words(mul(3, n)?)?);
        set(K::NetGeodesic, words(n)?);
        set(K::NetNearestAnchor, words(mul(3, n)?)?);
        if layout.span(K::NetHold).is_some() {
            set(K::NetHold, words(n)?);
        }
        set(K::NetShape, words(NET_SHAPE_WORDS)?);
        set(K::NetNormalisation, words(format::NET_NORM_FLOATS)?);
        set(K::NetWeights, Need::Present);
        set(K::NetScales, Need::Optional);
        set(K::NetBiases, Need::Present);
    }
    // The render mesh: its four sections together or none, V taken from the rest positions.
    let render = [
        K::RenderWeights,
        K::RenderVertices,
        K::RenderTriangles,
        K::RenderNodes,
    ];
    if render.iter().any(|&k| layout.span(k).is_some()) {
        let rest = layout.span(K::RenderVertices).map_or(0, |s| s.len);
        let triangles = layout.span(K::RenderTriangles).map_or(0, |s| s.len);
        if !rest.is_multiple_of(12) || !triangles.is_multiple_of(12) {
            return Err(LoadError::BadCounts);
        }
        let v = rest / 12;
        if layout.span(K::RenderVertices).is_none() {
            return Err(LoadError::MissingSection(K::RenderVertices));
        }
        if v == 0 {
            return Err(LoadError::BadCounts);
        }
        set(K::RenderVertices, Need::Exact(rest));
        set(K::RenderWeights, words(mul(4, v)?)?);
        set(K::RenderNodes, words(mul(4, v)?)?);
        set(K::RenderTriangles, Need::Exact(triangles));
    }
    // The one section whose element type is not fixed by its kind alone (beside the
    // network's weights, checked with the network).
    if layout
        .span(K::ModeRows)
        .is_some_and(|s| s.element != phi.element())
    {
        return Err(LoadError::BadSectionTable);
    }
    for ((kind, have), need) in format::KNOWN_KINDS.iter().zip(&layout.sections).zip(want) {
        match (have, need) {
            (Some(_), Need::Absent) => return Err(LoadError::BadSectionTable),
            (None, Need::Exact(_) | Need::Present) => {
                return Err(LoadError::MissingSection(*kind));
            }
            (Some(s), Need::Exact(len)) if s.len != len => return Err(LoadError::BadCounts),
            _ => {}
        }
    }
    Ok(())
}

/// The network section as [`crate::net::NetParts`]; `None` if the shape words do not fit a
/// `.dwn` header or the weights are of no weight type.
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
fn net_parts<'a>(bytes: &'a [u8], layout: &Layout) -> Option<crate::net::NetParts<'a>> {
    use crate::net::{NetHeader, NetParts, WeightArray};
    use SectionKind as K;
    let words: &[u32] = view(bytes, layout.span(K::NetShape));
    let byte = |i: usize| words.get(i).and_then(|&w| u8::try_from(w).ok());
    let mut sizes = [0u16; 9];
    for (s, &w) in sizes.iter_mut().zip(words.get(3..)?) {
        *s = u16::try_from(w).ok()?;
    }
    let header = NetHeader {
        kind: byte(0)?,
        material: byte(1)?,
        layers: byte(2)?,
        sizes,
        metadata_bytes: 0,
        base: u8::from(layout.has(flags::MODAL_WARPING_BASE)),
    };
    let span = layout.span(K::NetWeights)?;
    let weights = match span.element {
        format::Element::F32 => WeightArray::F32(view(bytes, Some(span))),
        format::Element::I16 => WeightArray::I16(view(bytes, Some(span))),
        format::Element::I8 => WeightArray::I8(view(bytes, Some(span))),
        _ => return None,
    };
    Some(NetParts {
        header,
        normalisation: view(bytes, layout.span(K::NetNormalisation)),
        weights,
        scales: view(bytes, layout.span(K::NetScales)),
        biases: view(bytes, layout.span(K::NetBiases)),
    })
}

/// The network's static per-node data, borrowed.
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
fn net_static<'a>(bytes: &'a [u8], layout: &Layout) -> crate::correction::NetStatic<'a> {
    use SectionKind as K;
    let s: &[Real] = view(bytes, layout.span(K::NetScalars));
    let at = |i: usize| s.get(i).copied().unwrap_or(0.0);
    crate::correction::NetStatic {
        center: [at(0), at(1), at(2)],
        radius: at(3),
        centroid: [at(4), at(5), at(6)],
        poisson: at(7),
        rest_unit: view(bytes, layout.span(K::NetRestUnit)),
        geodesic: view(bytes, layout.span(K::NetGeodesic)),
        nearest_anchor: view(bytes, layout.span(K::NetNearestAnchor)),
        hold: view(bytes, layout.span(K::NetHold)),
    }
}

#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
fn bind_net<'a>(bytes: &'a [u8], layout: &Layout) -> Option<ModelNet<'a>> {
    let parts = net_parts(bytes, layout)?;
    Some(ModelNet {
        net: crate::net::Net::from_parts(&parts)?,
        st: net_static(bytes, layout),
    })
}
