//! # deepwarp-runtime
//!
//! The target half of DeepWarp-rs: what a game engine or a fixed-budget embedded loop links.
//! It borrows one validated scene asset (written by the `deepwarp` precompute tool) in place —
//! from flash, an mmap or `include_bytes!` — and steps any number of instances of it, each in
//! memory the caller owns: the reduced linear dynamics, warped node by node into the nonlinear
//! result by a small network (DeepWarp, Luo et al., paper §3 and §6).
//!
//! ## Model, Prepared and State
//! - [`Model`] is the read-only part: [`Model::from_bytes`] validates an asset of format
//!   version 3 ([`ASSET_FORMAT_VERSION`]; version 2 is still read; [`model`] has the layout)
//!   and borrows every array where the bytes are, copying nothing. It is `Copy`, `Send` and
//!   `Sync`, shared by every instance. Bytes that are not 16-byte aligned are refused
//!   ([`LoadError::Misaligned`]): copy them once with [`copy_aligned`], or wrap an
//!   `include_bytes!` in [`Aligned`].
//! - [`Prepared`] is what every instance derives from the model alike, built once into
//!   [`Model::prepared_len`] words of caller memory: the modal law's per-mode plan and the
//!   network's weights widened for the batched correction. Every state borrows it.
//! - [`State`] is one instance: [`Model::state_len`] f32 words of caller memory holding q,
//!   q̇, q̈, the modal law's memory, the warping ũ, the network's p/d cache and scratch. It
//!   records its model's CRC; stepping it with another model is refused
//!   ([`StepError::WrongModel`]).
//! - [`Model::step`] is three stages, each public and callable alone, per node range and per
//!   thread: [`Model::project`] (the load to the modal force), [`Model::integrate`] (the
//!   O(r) modal solve under the modal law), and the per-node stage — [`Model::reconstruct`]
//!   over the stored nodes when the model keeps their ũ, then [`Model::reconstruct_correct`]
//!   over any range of output nodes, which reads the state only, so an engine can split it
//!   over its own job system with results identical to one call.
//! - A render mesh in the asset (optional; `deepwarp build --render-mesh`) is a fine triangle
//!   surface embedded in the simulation mesh by barycentric weights over the output nodes:
//!   [`Model::render_positions`] writes x̄ + Σ w u from a step's output into an engine's
//!   interleaved vertex buffer, [`Model::render_normals`] the area-weighted normals; both
//!   refuse bad input ([`StepError`]) before writing anything.
//! - [`AssetWriter`] writes an asset into a caller buffer (no_std, no allocation), so the host,
//!   other tools and the tests produce identical files.
//! - The asset stores the mode rows Φ — a big body's bandwidth — as f32, binary16 or i16 with
//!   a scale per mode ([`PhiRows`], [`PhiPrecision`]); the host narrows with
//!   [`model::narrow_rows_f16`] or [`model::quantize_rows_i16`], and every feature steps every
//!   precision.
//!
//! ```
//! # fn demo(bytes: &[u8], shared: &mut [f32], words: &mut [f32], out: &mut [f32]) -> Result<(), Box<dyn core::error::Error>> {
//! use deepwarp_runtime::{Load, Model, Prepared, State};
//! let model = Model::from_bytes(bytes)?; // 16-byte-aligned; nothing copied
//! let prepared = Prepared::new(&model, &mut shared[..model.prepared_len()])?; // once per model
//! let mut state = State::new(&model, &prepared, &mut words[..model.state_len()])?;
//! model.step(&mut state, 1.0 / 60.0, Load::uniform([0.0, -9.81, 0.0]), out)?;
//! # Ok(()) }
//! ```
//!
//! ## What a step does
//! One step integrates `q̈ + C_r q̇ + Λ q = Φᵀ f` (C_r = diag(c_j), Rayleigh c_j = α + β λ_j)
//! per mode with Newmark average acceleration (β = ¼, γ = ½) — unconditionally stable, and with
//! every mode kept identical up to `f32` round-off to the host's full-space Newmark on
//! M ü + C u̇ + K u = f — then writes ũ = Φ q for the output nodes, or with a network the
//! corrected u = ũ + δu (or W_MW(w) ũ + δu for a network trained on modal warping,
//! `net::CorrectionBase`), into a caller buffer ([`Model::step`]). An asset may add the
//! deformation damping: c_j grows with the pose as a nonlinear body's damping does, in O(r)
//! per step ([`Model::deformation_damping`]).
//!
//! ## Memory and time guarantees
//! - `#![no_std]` and no `alloc`: the crate never allocates. The no_std check crate
//!   (`runtime/nostd-check`) fails to link if anything pulls in `std` or needs an allocator, and
//!   a counting-allocator test (`tests/tests/runtime_no_alloc.rs`) shows `Model::from_bytes`,
//!   `State::new` and 10⁴ steps allocate nothing.
//! - Memory: the model is the asset's bytes, read in place; an instance is
//!   [`Model::state_len`] words (≤ 3r + 3 N_s + 2 N_o + 1024 for r ≤ 336).
//! - Validation: [`Model::from_bytes`] checks magic, version, exact length, CRC-32, the section
//!   table, counts, every index and every float before returning. After a successful load the
//!   step has no panicking path: every index it uses was proven in range by the load (slices
//!   are walked with iterators and `get`).
//! - Time: no data-dependent iteration counts. A step costs O(r) for a uniform field without
//!   warping, plus O(N_s r) with per-node forces or warping, plus O(N_o r) for the output.
//! - Bad input to a step (dt ≤ 0 or not finite, a NaN/inf load, wrong buffer lengths, a result
//!   that would overflow `f32`, a state of another model) returns [`StepError`] and leaves the
//!   state unchanged, so no NaN ever enters the state or the output.
//!
//! ## Features
//! - `warping` (off by default): stiffness warping, paper §6 — each stored node's force is
//!   un-rotated by R_iᵀ, R_i = exp(\[w_i\]×) from the least-squares gradient of the previous
//!   step's ũ (eq. 6). Costs 3 N_s floats of state and, per step, one stencil gradient and
//!   one sqrt and one sincos per stencil node plus the O(N_s r) projection. Without it, an asset that
//!   asks for warping is rejected ([`LoadError::FeatureDisabled`]).
//! - `net-f32`, `net-i16`, `net-i8` (off by default): the per-node correction network
//!   ([`net`], paper §3.3) with f32, i16 or i8 weights. Any one of them compiles the module; a
//!   `.dwn` file of a kind whose feature is off is rejected ([`net::NetError::FeatureDisabled`]).
//!   The hidden layers use a branch-free f32 tanh ([`net::tanh`], max abs error below 2e-6,
//!   measured in `docs/training.md`).
//!   Any of them also compiles [`batch`], the batched correction (eight nodes per batch,
//!   weights widened once to f32 into the shared [`Prepared`], branch-free per lane), on
//!   nalgebra `Vector3` lanes of simba's `WideF32x8` (nalgebra, simba and wide, all without
//!   std).
//! - `circular` (off by default): circular (torque-like) load fields about an axis
//!   (`Circular`, `Load::circular`), as the host's circular training fields. Costs one cross
//!   product, one sqrt and one divide per stored node per step plus the O(N_s r) projection;
//!   with a network, the circular features (p = distance to the axis, d = −1) are recomputed,
//!   O(N_s), only when the axis changes.
//! - `alloc` (off by default): `OwnedModel` and `OwnedState`, which own an aligned copy of
//!   the asset and the state words on the heap, for hosts with an allocator. Nothing else
//!   uses it; the no_std check builds without it.
//!
//! A model asset borrowed in place needs a little-endian target (its arrays are viewed, not
//! decoded); on a big-endian one [`Model::from_bytes`] returns
//! [`LoadError::BigEndianTarget`].
//!
//! ## MSRV
//! Rust 1.90 (edition 2024; `wide`, which simba pulls in with any net feature, needs 1.89).

#![no_std]
#![deny(missing_docs)]

#[cfg(feature = "alloc")]
extern crate alloc;

#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
pub mod batch;
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
mod correction;
mod crc;
mod kernels;
mod law;
mod load;
pub mod model;
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
pub mod net;
mod net_nodes;
mod newmark;
mod vec3;
#[cfg(any(
    feature = "warping",
    feature = "net-f32",
    feature = "net-i16",
    feature = "net-i8",
    feature = "circular"
))]
mod warping;

pub use crc::crc32;
#[cfg(feature = "circular")]
pub use load::Circular;
pub use load::{Load, StepError};
pub use model::{
    Aligned, AssetWriter, ModeSections, Model, NetNodeData, NetSections, NodeSections,
    PREPARED_HEADER_WORDS, PhiPrecision, PhiRows, Prepared, RenderMesh, SectionKind, State,
    StateView, Stencil, WriteError, copy_aligned,
};
pub use model::{LoadError, Section};
#[cfg(feature = "alloc")]
pub use model::{OwnedModel, OwnedState};

/// The runtime's one real type. The host computes in `f64` and narrows to `f32` only at asset
/// export, so every number the runtime sees has already been checked finite in `f32`.
pub type Real = f32;

/// Magic bytes that open every DeepWarp asset (`.dwa`).
pub const ASSET_MAGIC: [u8; 4] = *b"DWA\0";

/// The asset format version this runtime reads ([`model`]).
pub const ASSET_FORMAT_VERSION: u16 = model::MODEL_FORMAT_VERSION;
