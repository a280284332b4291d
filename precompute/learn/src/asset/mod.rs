//! Asset export: a scene's modal data → the `.dwa` bytes the runtime loads (ARCHITECTURE.md
//! step 10).
//!
//! The runtime steps `q̈ + C_r q̇ + Λ q = Φᵀ f`, `ũ = Φ q`; this module writes what that needs
//! for the stored nodes (layout: `deepwarp_runtime::model`, format version 3). All host data
//! is `f64`; this module is the **one place** where it is narrowed to `f32`, and every value
//! is checked finite *after* narrowing (an `f64` like 1e300 is finite but becomes `inf` in
//! `f32`).
//!
//! - [`ModalAsset`] is the plain description of one asset, already restricted to the stored
//!   nodes; [`ModalAsset::to_bytes`] validates it as strictly as the runtime will and encodes it.
//! - [`select`] builds a [`ModalAsset`] from full-mesh data and a list of output nodes (adding
//!   the stencil neighbours they need), with their rows of the least-squares gradient stencil
//!   ([`crate::features::stencil`]).
//! - [`ModalAsset::from_bytes`] (`decode.rs`) reads an asset back, for host tools that derive
//!   variants of one.
//! - [`Provenance`] is the build record in an asset's host-only metadata tail.
//! - [`RenderSection`] (`render.rs`) is an optional render mesh embedded in the simulation
//!   mesh, its weights over the asset's output nodes.

mod decode;
pub mod full;
pub mod provenance;
pub mod render;
pub mod select;

use std::io::Write;

use deepwarp_runtime::model::{narrow_rows_f16, quantize_rows_i16};
use deepwarp_runtime::{
    AssetWriter, ModeSections, NetNodeData, NetSections, NodeSections, OwnedModel, PhiPrecision,
    PhiRows, RenderMesh, Stencil,
};

use crate::features::StaticNodeData;
use crate::features::stencil::StencilError;

/// The gradient stencil an asset stores, over its stored nodes.
pub use crate::features::stencil::StencilData;
pub use full::{ModelModes, full_mode_rows};
pub use provenance::{Provenance, ProvenanceError};
pub use render::RenderSection;
pub use select::FullModalData;

/// Damping of the modal equations, `q̈_j + c_j q̇_j + λ_j q_j = f_j`.
#[derive(Clone, Debug, PartialEq)]
pub enum Damping {
    /// Rayleigh C = αM + βK: c_j = α + β λ_j.
    Rayleigh {
        /// Mass-proportional coefficient α (1/s).
        alpha: f64,
        /// Stiffness-proportional coefficient β (s).
        beta: f64,
    },
    /// c_j given per mode directly (e.g. 2 ζ_j ω_j for modal damping ratios).
    PerMode(Vec<f64>),
}

/// One scene's asset contents, restricted to the N_s stored nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct ModalAsset {
    /// λ_j ≥ 0, r of them (Φᵀ K Φ = Λ).
    pub eigenvalues: Vec<f64>,
    /// Modal damping.
    pub damping: Damping,
    /// Φ rows of the stored nodes: entry `(3 i + a) r + j` is mode j's axis-a component at
    /// stored node i (3 N_s r values).
    pub mode_rows: Vec<f64>,
    /// `Φᵀ M e_a` over **all** mesh nodes, `[axis][mode]`, so a uniform acceleration reaches the
    /// modes in O(r) even when only some nodes are stored.
    pub uniform_projection: [Vec<f64>; 3],
    /// Lumped mass m_i ≥ 0 per stored node.
    pub masses: Vec<f64>,
    /// Rest position x̄_i per stored node.
    pub rest_positions: Vec<[f64; 3]>,
    /// The mesh node each stored node came from.
    pub node_ids: Vec<usize>,
    /// Stored-node index of each output node (at least one).
    pub output_nodes: Vec<usize>,
    /// The gradient stencil, needed for warping.
    pub stencil: Option<StencilData>,
    /// Whether the runtime applies stiffness warping (needs `stencil`).
    pub warping: bool,
    /// The correction network and its static per-node data (needs `stencil` with a row for
    /// every output node); `None` for a linear (or warped) scene.
    pub net: Option<NetSection>,
    /// The render mesh, if any ([`ModalAsset::with_render`]).
    pub render: Option<RenderSection>,
    /// The deformation damping, per mode (ι_j, g_j, s_j) (see
    /// `deepwarp_runtime::Model::deformation_damping`); empty for none.
    pub deformation_damping: Vec<[f64; 3]>,
    /// The period correction, per mode (ι_j, h_j, s_j) (see
    /// `deepwarp_runtime::Model::period_correction`); empty for none.
    pub period_correction: Vec<[f64; 3]>,
    /// The whirl correction, per mode (ι_j, h_j, s_j) (see
    /// `deepwarp_runtime::Model::whirl_correction`); empty for none.
    pub whirl_correction: Vec<[f64; 3]>,
    /// Host-only metadata appended to the payload (the build's [`Provenance`], as
    /// [`Provenance::to_json`]); the runtime never reads it. Empty for none.
    pub metadata: Vec<u8>,
}

/// What the runtime's network correction needs beyond the modal data, per **stored** node
/// (layout: `deepwarp_runtime::model`, the `Net*` sections). Built from the host's
/// [`StaticNodeData`] by [`NetSection::new`].
#[derive(Clone, Debug, PartialEq)]
pub struct NetSection {
    /// Centre of the unit bounding sphere (mesh coordinates).
    pub sphere_center: [f64; 3],
    /// Its radius (mesh units), > 0.
    pub sphere_radius: f64,
    /// The anchors' centroid, unit-sphere coordinates (for the potential p).
    pub anchor_centroid: [f64; 3],
    /// Poisson's ratio ν of the scene (the network's seventh input).
    pub poisson: f64,
    /// Unit-sphere rest position per stored node.
    pub rest_unit: Vec<[f64; 3]>,
    /// Geodesic g ∈ [0, 1] per stored node.
    pub geodesic: Vec<f64>,
    /// The nearest anchor's unit-sphere rest position per stored node.
    pub nearest_anchor: Vec<[f64; 3]>,
    /// Hold h ∈ [0, 1] per stored node, or empty where it is 0 at every node (one anchor
    /// group): the asset then has no hold section.
    pub hold: Vec<f64>,
    /// The `.dwn` network file, embedded verbatim (validated by the runtime on export).
    pub network: Vec<u8>,
}

impl NetSection {
    /// The section for the stored nodes `node_ids` (mesh indices, as
    /// [`ModalAsset::node_ids`]) of the mesh `data` was built from.
    ///
    /// # Errors
    /// [`AssetError::IndexOutOfRange`] for a node id outside the mesh.
    pub fn new(
        data: &StaticNodeData,
        node_ids: &[usize],
        poisson: f64,
        network: Vec<u8>,
    ) -> Result<Self, AssetError> {
        let n = data.node_count();
        for (index, &value) in node_ids.iter().enumerate() {
            if value >= n {
                return Err(AssetError::IndexOutOfRange {
                    what: "node ids",
                    index,
                    value,
                    bound: n,
                });
            }
        }
        Ok(Self {
            sphere_center: data.sphere_center,
            sphere_radius: data.sphere_radius,
            anchor_centroid: data.anchor_centroid,
            poisson,
            rest_unit: node_ids.iter().map(|&i| data.rest_unit[i]).collect(),
            geodesic: node_ids.iter().map(|&i| data.geodesic[i]).collect(),
            nearest_anchor: node_ids.iter().map(|&i| data.nearest_anchor[i]).collect(),
            hold: if data.hold.iter().all(|&h| h == 0.0) {
                Vec::new()
            } else {
                node_ids.iter().map(|&i| data.hold[i]).collect()
            },
            network,
        })
    }
}

/// Why an asset could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum AssetError {
    /// An array's length does not match the counts.
    #[error("{what} has {got} entries, expected {expected}")]
    Length {
        /// Which array.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length the counts imply.
        expected: usize,
    },
    /// A count the format needs nonzero is zero.
    #[error("asset has no {0}")]
    Empty(&'static str),
    /// A count or index does not fit the format's `u32`, or the asset exceeds 4 GiB.
    #[error("{0} does not fit in the asset format (u32)")]
    TooLarge(&'static str),
    /// A value is NaN or infinite, or overflows `f32`.
    #[error("{what}[{index}] = {value} is not finite in f32")]
    NonFinite {
        /// Which array.
        what: &'static str,
        /// Flat index into it.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A value that must be ≥ 0 is negative.
    #[error("{what}[{index}] = {value} is negative")]
    Negative {
        /// Which array.
        what: &'static str,
        /// Flat index into it.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// An index is not a valid stored node.
    #[error("{what}[{index}] = {value} is not a stored node (< {bound})")]
    IndexOutOfRange {
        /// Which array.
        what: &'static str,
        /// Flat index into it.
        index: usize,
        /// The offending index.
        value: usize,
        /// The number of nodes.
        bound: usize,
    },
    /// The stencil is not a valid CSR structure.
    #[error("stencil: {0}")]
    BadStencil(&'static str),
    /// Warping was requested without a stencil.
    #[error("stiffness warping needs a gradient stencil")]
    WarpingWithoutStencil,
    /// A stencil row's neighbours do not span 3D, so (P Pᵀ) is singular.
    #[error("node {node}: its neighbours do not span 3D, no least-squares gradient")]
    DegenerateStencil {
        /// Node whose neighbourhood is flat.
        node: usize,
    },
    /// The runtime this crate links rejects the encoded asset (e.g. a feature it was built
    /// without).
    #[error("the runtime rejects the asset: {0}")]
    Rejected(deepwarp_runtime::LoadError),
    /// A render vertex's weight falls on a mesh node the asset does not output.
    #[error("render vertex {vertex} needs mesh node {node}, which the asset does not output")]
    NotOutput {
        /// 0-based render vertex.
        vertex: usize,
        /// The mesh node.
        node: usize,
    },
    /// A network section without a stencil, or an output node without a stencil row.
    #[error("the correction network needs a stencil row for every output node")]
    NetWithoutStencil,
    /// The runtime's writer refused the sections (a shape it cannot hold).
    #[error("encoding the asset: {0}")]
    Encode(String),
    /// Writing the bytes failed.
    #[error("writing the asset: {0}")]
    Io(#[from] std::io::Error),
}

impl From<StencilError> for AssetError {
    fn from(e: StencilError) -> Self {
        match e {
            StencilError::OffsetsLength { got, expected } => AssetError::Length {
                what: "adjacency offsets",
                got,
                expected,
            },
            StencilError::BadAdjacency(why) => AssetError::BadStencil(why),
            StencilError::Degenerate { node } => AssetError::DegenerateStencil { node },
        }
    }
}

/// `x` as f32, or an error naming where it came from.
fn narrow(what: &'static str, index: usize, x: f64) -> Result<f32, AssetError> {
    let y = x as f32;
    if x.is_finite() && y.is_finite() {
        Ok(y)
    } else {
        Err(AssetError::NonFinite {
            what,
            index,
            value: x,
        })
    }
}

fn count(what: &'static str, n: usize) -> Result<u32, AssetError> {
    u32::try_from(n).map_err(|_| AssetError::TooLarge(what))
}

fn expect_len(what: &'static str, got: usize, expected: usize) -> Result<(), AssetError> {
    if got == expected {
        Ok(())
    } else {
        Err(AssetError::Length {
            what,
            got,
            expected,
        })
    }
}

/// Narrows and checks every value of one section.
fn reals(
    what: &'static str,
    xs: impl IntoIterator<Item = f64>,
    non_negative: bool,
) -> Result<Vec<f32>, AssetError> {
    xs.into_iter()
        .enumerate()
        .map(|(index, x)| {
            if non_negative && x < 0.0 {
                return Err(AssetError::Negative {
                    what,
                    index,
                    value: x,
                });
            }
            narrow(what, index, x)
        })
        .collect()
}

/// One index section as `u32`, each below `bound` if given.
fn indices(
    what: &'static str,
    xs: impl IntoIterator<Item = usize>,
    bound: Option<usize>,
) -> Result<Vec<u32>, AssetError> {
    xs.into_iter()
        .enumerate()
        .map(|(index, x)| {
            if let Some(bound) = bound
                && x >= bound
            {
                return Err(AssetError::IndexOutOfRange {
                    what,
                    index,
                    value: x,
                    bound,
                });
            }
            count(what, x)
        })
        .collect()
}

/// The sizes the runtime needs for one asset ([`RuntimeSizes::of`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RuntimeSizes {
    /// The asset's bytes: the read-only `Model`, shared by every instance.
    pub model_bytes: usize,
    /// One instance's `State`, in bytes (`4 · Model::state_len`).
    pub state_bytes: usize,
    /// The `Prepared` every instance borrows, once per model, in bytes
    /// (`4 · Model::prepared_len`).
    pub prepared_bytes: usize,
}

impl ModalAsset {
    /// r.
    pub fn mode_count(&self) -> usize {
        self.eigenvalues.len()
    }

    /// N_s.
    pub fn stored_node_count(&self) -> usize {
        self.masses.len()
    }

    /// Per-mode damping c_j, in f64.
    pub fn modal_damping(&self) -> Vec<f64> {
        match &self.damping {
            Damping::Rayleigh { alpha, beta } => {
                self.eigenvalues.iter().map(|l| alpha + beta * l).collect()
            }
            Damping::PerMode(c) => c.clone(),
        }
    }

    /// This asset with the correction network `network` (`.dwn` bytes) and its static data
    /// from `data` (built on the same mesh and anchors; gathered at [`Self::node_ids`]).
    ///
    /// # Errors
    /// [`AssetError::NetWithoutStencil`] without a stencil, or as [`NetSection::new`].
    pub fn with_net(
        mut self,
        data: &StaticNodeData,
        poisson: f64,
        network: Vec<u8>,
    ) -> Result<Self, AssetError> {
        if self.stencil.is_none() {
            return Err(AssetError::NetWithoutStencil);
        }
        self.net = Some(NetSection::new(data, &self.node_ids, poisson, network)?);
        Ok(self)
    }

    /// This asset with the render mesh `render` (its weights over this asset's output nodes,
    /// [`RenderSection::new`]).
    ///
    /// # Errors
    /// [`AssetError::Empty`] without vertices, [`AssetError::Length`] if the per-vertex
    /// arrays disagree, [`AssetError::IndexOutOfRange`] for an output-node or vertex index out
    /// of range.
    pub fn with_render(mut self, render: RenderSection) -> Result<Self, AssetError> {
        check_render(&render, self.output_nodes.len())?;
        self.render = Some(render);
        Ok(self)
    }

    /// Checks every shape, index and value as the runtime will, narrows to `f32` and encodes
    /// the asset.
    ///
    /// # Errors
    /// An [`AssetError`] naming the first problem; nothing is produced then.
    pub fn to_bytes(&self) -> Result<Vec<u8>, AssetError> {
        self.to_bytes_with(PhiPrecision::F32)
    }

    /// [`Self::to_bytes`] with Φ stored in `phi`: f32, IEEE binary16, or i16 with one scale
    /// per mode (half the bytes of Φ; the error each adds is measured by `deepwarp eval`).
    ///
    /// # Errors
    /// As [`Self::to_bytes`], plus [`AssetError::Encode`] when Φ does not narrow (a binary16
    /// entry beyond 65504).
    pub fn to_bytes_with(&self, phi: PhiPrecision) -> Result<Vec<u8>, AssetError> {
        let r = self.mode_count();
        let n = self.stored_node_count();
        if r == 0 {
            return Err(AssetError::Empty("modes"));
        }
        if n == 0 {
            return Err(AssetError::Empty("stored nodes"));
        }
        if self.output_nodes.is_empty() {
            return Err(AssetError::Empty("output nodes"));
        }
        let damping = self.modal_damping();
        expect_len("damping", damping.len(), r)?;
        expect_len("mode rows", self.mode_rows.len(), 3 * n * r)?;
        for column in &self.uniform_projection {
            expect_len("uniform projection", column.len(), r)?;
        }
        expect_len("rest positions", self.rest_positions.len(), n)?;
        expect_len("node ids", self.node_ids.len(), n)?;
        if self.warping && self.stencil.is_none() {
            return Err(AssetError::WarpingWithoutStencil);
        }
        if let Some(st) = &self.stencil {
            check_stencil(st, n)?;
        }
        if let Some(net) = &self.net {
            let st = self.stencil.as_ref().ok_or(AssetError::NetWithoutStencil)?;
            if self
                .output_nodes
                .iter()
                .any(|&o| o + 1 >= st.offsets.len() || st.offsets[o + 1] <= st.offsets[o])
            {
                return Err(AssetError::NetWithoutStencil);
            }
            expect_len("network rest positions", net.rest_unit.len(), n)?;
            expect_len("network geodesic", net.geodesic.len(), n)?;
            expect_len("network nearest anchors", net.nearest_anchor.len(), n)?;
            if !net.hold.is_empty() {
                expect_len("network hold", net.hold.len(), n)?;
            }
            if net.sphere_radius.is_nan() || net.sphere_radius <= 0.0 {
                return Err(AssetError::Negative {
                    what: "sphere radius",
                    index: 0,
                    value: net.sphere_radius,
                });
            }
        }
        if let Some(render) = &self.render {
            check_render(render, self.output_nodes.len())?;
        }
        // The runtime bounds |Φ q| by the largest row's absolute sum; keep it finite in f32.
        for (row, chunk) in self.mode_rows.chunks_exact(r).enumerate() {
            let s: f64 = chunk.iter().map(|x| x.abs()).sum();
            narrow("mode row absolute sum", row, s)?;
        }

        count("stored nodes", n)?;
        count("modes", r)?;
        let eigenvalues = reals("eigenvalues", self.eigenvalues.iter().copied(), true)?;
        let damping = reals("damping", damping.iter().copied(), true)?;
        let mode_rows = reals("mode rows", self.mode_rows.iter().copied(), false)?;
        let projection = reals(
            "uniform projection",
            self.uniform_projection.iter().flatten().copied(),
            false,
        )?;
        let masses = reals("masses", self.masses.iter().copied(), true)?;
        let rest = reals(
            "rest positions",
            self.rest_positions.iter().flatten().copied(),
            false,
        )?;
        let node_ids = indices("node ids", self.node_ids.iter().copied(), None)?;
        let outputs = indices("output nodes", self.output_nodes.iter().copied(), Some(n))?;
        let stencil = match &self.stencil {
            Some(st) => Some((
                indices("stencil offsets", st.offsets.iter().copied(), None)?,
                indices("stencil neighbours", st.neighbours.iter().copied(), Some(n))?,
                reals(
                    "stencil weights",
                    st.weights.iter().flatten().copied(),
                    false,
                )?,
            )),
            None => None,
        };
        let net = match &self.net {
            Some(net) => {
                let scalars = reals(
                    "network scalars",
                    net.sphere_center
                        .iter()
                        .chain(std::iter::once(&net.sphere_radius))
                        .chain(&net.anchor_centroid)
                        .chain(std::iter::once(&net.poisson))
                        .copied(),
                    false,
                )?;
                Some((
                    scalars,
                    reals(
                        "network rest positions",
                        net.rest_unit.iter().flatten().copied(),
                        false,
                    )?,
                    reals("network geodesic", net.geodesic.iter().copied(), false)?,
                    reals(
                        "network nearest anchors",
                        net.nearest_anchor.iter().flatten().copied(),
                        false,
                    )?,
                    reals("network hold", net.hold.iter().copied(), false)?,
                ))
            }
            None => None,
        };

        let render = match &self.render {
            Some(r) => Some((
                reals(
                    "render-mesh weights",
                    r.weights.iter().flatten().copied(),
                    false,
                )?,
                indices(
                    "render-mesh weight nodes",
                    r.nodes.iter().flatten().copied(),
                    Some(self.output_nodes.len()),
                )?,
                reals(
                    "render-mesh rest positions",
                    r.rest_positions.iter().flatten().copied(),
                    false,
                )?,
                indices(
                    "render-mesh triangles",
                    r.triangles.iter().flatten().copied(),
                    Some(r.vertex_count()),
                )?,
            )),
            None => None,
        };

        if !self.deformation_damping.is_empty() {
            expect_len("deformation damping", self.deformation_damping.len(), r)?;
        }
        let deformation = reals(
            "deformation damping",
            self.deformation_damping.iter().flatten().copied(),
            true,
        )?;
        if !self.period_correction.is_empty() {
            expect_len("period correction", self.period_correction.len(), r)?;
        }
        let period = reals(
            "period correction",
            self.period_correction.iter().flatten().copied(),
            true,
        )?;
        if !self.whirl_correction.is_empty() {
            expect_len("whirl correction", self.whirl_correction.len(), r)?;
        }
        let whirl = reals(
            "whirl correction",
            self.whirl_correction.iter().flatten().copied(),
            true,
        )?;
        let narrow =
            |e: deepwarp_runtime::model::NarrowError| AssetError::Encode(format!("Φ: {e}"));
        let (mut halves, mut ints, mut scales) = (Vec::new(), Vec::new(), Vec::new());
        match phi {
            PhiPrecision::F16 => {
                halves = vec![0u16; mode_rows.len()];
                narrow_rows_f16(&mode_rows, &mut halves).map_err(narrow)?;
            }
            PhiPrecision::I16 => {
                ints = vec![0i16; mode_rows.len()];
                scales = vec![0.0f32; r];
                quantize_rows_i16(&mode_rows, r, &mut ints, &mut scales).map_err(narrow)?;
            }
            _ => {}
        }
        let mut writer = AssetWriter::new(
            ModeSections {
                eigenvalues: &eigenvalues,
                damping: &damping,
                mode_rows: &mode_rows,
                uniform_projection: &projection,
            },
            NodeSections {
                masses: &masses,
                rest_positions: &rest,
                node_ids: &node_ids,
                output_nodes: &outputs,
            },
        )
        .warping(self.warping)
        .metadata(&self.metadata)
        .deformation_damping(&deformation)
        .period_correction(&period)
        .whirl_correction(&whirl);
        match phi {
            PhiPrecision::F16 => writer = writer.phi_rows(PhiRows::F16(&halves)),
            PhiPrecision::I16 => {
                writer = writer.phi_rows(PhiRows::I16 {
                    rows: &ints,
                    scales: &scales,
                })
            }
            _ => {}
        }
        if let Some((offsets, neighbours, weights)) = &stencil {
            writer = writer.stencil(Stencil {
                offsets,
                neighbours,
                weights,
            });
        }
        if let (Some((sc, rest_unit, geodesic, nearest, hold)), Some(section)) = (&net, &self.net) {
            writer = writer.net(NetSections {
                data: NetNodeData {
                    center: [sc[0], sc[1], sc[2]],
                    radius: sc[3],
                    centroid: [sc[4], sc[5], sc[6]],
                    poisson: sc[7],
                    rest_unit,
                    geodesic,
                    nearest_anchor: nearest,
                    hold,
                },
                network: &section.network,
            });
        }
        if let Some((weights, nodes, rest_positions, triangles)) = &render {
            writer = writer.render(RenderMesh {
                weights,
                nodes,
                rest_positions,
                triangles,
            });
        }
        let len = writer
            .encoded_len()
            .map_err(|e| AssetError::Encode(e.to_string()))?;
        let mut out = vec![0u8; len];
        writer
            .write(&mut out)
            .map_err(|e| AssetError::Encode(e.to_string()))?;
        // The runtime is the one judge of every value (the radius bound, the embedded
        // network): load the asset once, so that a written asset is one that loads.
        validate(&out)?;
        Ok(out)
    }

    /// [`Self::to_bytes`], written to `w`. Nothing is written if validation fails.
    ///
    /// # Errors
    /// As [`Self::to_bytes`], plus [`AssetError::Io`].
    pub fn write_to(&self, mut w: impl Write) -> Result<usize, AssetError> {
        let bytes = self.to_bytes()?;
        w.write_all(&bytes)?;
        Ok(bytes.len())
    }
}

impl RuntimeSizes {
    /// What the runtime needs for the asset `bytes`: the model's bytes (shared) and one
    /// instance's state (what `deepwarp build` reports).
    ///
    /// # Errors
    /// [`AssetError::Rejected`] if the runtime refuses the bytes.
    pub fn of(bytes: &[u8]) -> Result<Self, AssetError> {
        let owned = load(bytes)?;
        Ok(Self {
            model_bytes: bytes.len(),
            state_bytes: 4 * owned.model().state_len(),
            prepared_bytes: 4 * owned.model().prepared_len(),
        })
    }
}

/// The runtime's model of `bytes`, copied once into aligned storage.
pub fn load(bytes: &[u8]) -> Result<OwnedModel, AssetError> {
    OwnedModel::from_bytes(bytes).map_err(AssetError::Rejected)
}

/// Loads `bytes` with the runtime.
fn validate(bytes: &[u8]) -> Result<(), AssetError> {
    load(bytes).map(|_| ())
}

/// A render section's shapes and indices against an asset of `outputs` output nodes.
fn check_render(r: &RenderSection, outputs: usize) -> Result<(), AssetError> {
    let v = r.vertex_count();
    if v == 0 {
        return Err(AssetError::Empty("render-mesh vertices"));
    }
    expect_len("render-mesh weight nodes", r.nodes.len(), v)?;
    expect_len("render-mesh weights", r.weights.len(), v)?;
    let out_of_range = |what, flat: &mut dyn Iterator<Item = usize>, bound| match flat
        .enumerate()
        .find(|&(_, x)| x >= bound)
    {
        Some((index, value)) => Err(AssetError::IndexOutOfRange {
            what,
            index,
            value,
            bound,
        }),
        None => Ok(()),
    };
    out_of_range(
        "render-mesh weight nodes",
        &mut r.nodes.iter().flatten().copied(),
        outputs,
    )?;
    out_of_range(
        "render-mesh triangles",
        &mut r.triangles.iter().flatten().copied(),
        v,
    )
}

fn check_stencil(st: &StencilData, n: usize) -> Result<(), AssetError> {
    expect_len("stencil offsets", st.offsets.len(), n + 1)?;
    expect_len("stencil weights", st.weights.len(), st.neighbours.len())?;
    if st.offsets.first() != Some(&0) || st.offsets.last() != Some(&st.neighbours.len()) {
        return Err(AssetError::BadStencil(
            "offsets must run from 0 to the entry count",
        ));
    }
    for (i, w) in st.offsets.windows(2).enumerate() {
        if w[1] < w[0] {
            return Err(AssetError::BadStencil("offsets decrease"));
        }
        if st.neighbours[w[0]..w[1]].contains(&i) {
            return Err(AssetError::BadStencil("a node lists itself as a neighbour"));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> ModalAsset {
        ModalAsset {
            eigenvalues: vec![4.0, 9.0],
            damping: Damping::Rayleigh {
                alpha: 0.1,
                beta: 0.01,
            },
            mode_rows: (0..12).map(|k| k as f64 * 0.1).collect(),
            uniform_projection: [vec![1.0, 0.0], vec![0.0, 1.0], vec![0.5, 0.5]],
            masses: vec![1.0, 2.0],
            rest_positions: vec![[0.0; 3], [1.0, 0.0, 0.0]],
            node_ids: vec![7, 9],
            output_nodes: vec![1],
            stencil: None,
            warping: false,
            net: None,
            render: None,
            deformation_damping: Vec::new(),
            period_correction: Vec::new(),
            whirl_correction: Vec::new(),
            metadata: Vec::new(),
        }
    }

    #[test]
    fn encodes_and_the_runtime_accepts_it() {
        let a = tiny();
        let bytes = a.to_bytes().unwrap();
        let owned = load(&bytes).unwrap();
        let m = owned.model();
        let (modes, stored, warping, state) = (
            m.mode_count(),
            m.stored_node_count(),
            m.uses_warping(),
            m.state_len(),
        );
        assert_eq!((modes, stored, warping), (2, 2, false));
        // State header + q, q̇, q̈ + the modal law's one word + a 3r scratch.
        assert_eq!(
            state,
            deepwarp_runtime::model::STATE_HEADER_WORDS + 3 * 2 + 1 + 3 * 2
        );
        let sizes = RuntimeSizes::of(&bytes).unwrap();
        assert_eq!(sizes.model_bytes, bytes.len());
        assert_eq!(sizes.state_bytes, 4 * state);
        // Prepared: its header and the law's 11 words per mode (no network here).
        assert_eq!(
            sizes.prepared_bytes,
            4 * (deepwarp_runtime::model::PREPARED_HEADER_WORDS + 11 * 2)
        );
    }

    #[test]
    fn rejects_values_that_overflow_f32() {
        let mut a = tiny();
        a.mode_rows[3] = 1e300;
        match a.to_bytes() {
            Err(AssetError::NonFinite { what, index, .. }) => {
                assert_eq!((what, index), ("mode row absolute sum", 1));
            }
            other => panic!("{other:?}"),
        }
        let mut a = tiny();
        a.masses[0] = f64::NAN;
        assert!(matches!(
            a.to_bytes(),
            Err(AssetError::NonFinite { what: "masses", .. })
        ));
    }

    #[test]
    fn rejects_bad_shapes_and_indices() {
        let mut a = tiny();
        a.mode_rows.pop();
        assert!(matches!(a.to_bytes(), Err(AssetError::Length { .. })));
        let mut a = tiny();
        a.output_nodes = vec![2];
        assert!(matches!(
            a.to_bytes(),
            Err(AssetError::IndexOutOfRange { .. })
        ));
        let mut a = tiny();
        a.eigenvalues[1] = -1.0;
        assert!(matches!(a.to_bytes(), Err(AssetError::Negative { .. })));
        let mut a = tiny();
        a.warping = true;
        assert!(matches!(
            a.to_bytes(),
            Err(AssetError::WarpingWithoutStencil)
        ));
        let mut a = tiny();
        a.stencil = Some(StencilData {
            offsets: vec![0, 1, 1],
            neighbours: vec![0],
            weights: vec![[1.0, 0.0, 0.0]],
        });
        assert!(matches!(a.to_bytes(), Err(AssetError::BadStencil(_))));
    }
}
