//! # deepwarp-runtime
//!
//! The target half of DeepWarp-rs: what a game engine or a fixed-budget embedded loop links.
//! It loads one validated scene asset (written by the `deepwarp` precompute tool) into memory
//! the caller owns and steps the reduced linear dynamics, warped node by node into the nonlinear
//! result by a small network (DeepWarp, Luo et al., paper §3 and §6).
//!
//! ## What a step does
//! One step integrates `q̈ + C_r q̇ + Λ q = Φᵀ f` (C_r = diag(c_j), Rayleigh c_j = α + β λ_j)
//! per mode with Newmark average acceleration (β = ¼, γ = ½) — unconditionally stable, and with
//! every mode kept identical up to `f32` round-off to the host's full-space Newmark on
//! M ü + C u̇ + K u = f — then writes ũ = Φ q for the output nodes into a caller buffer. See
//! [`scene`] for the step and [`asset`] for the file format and its validation.
//!
//! ```no_run
//! use deepwarp_runtime::{Load, LoadError, Scene, StepError, required_storage};
//! # #[derive(Debug)] enum Error { Load(LoadError), Step(StepError) }
//! # fn demo(bytes: &[u8], reals: &mut [f32], indices: &mut [u32], out: &mut [f32]) -> Result<(), Error> {
//! let need = required_storage(bytes).map_err(Error::Load)?; // need.reals f32 + need.indices u32
//! let mut scene = Scene::load(bytes, reals, indices).map_err(Error::Load)?;
//! scene.step(1.0 / 60.0, Load::uniform([0.0, -9.81, 0.0]), out).map_err(Error::Step)?;
//! # let _ = need; Ok(())
//! # }
//! ```
//!
//! ## Memory and time guarantees
//! - `#![no_std]` and no `alloc`: the crate never allocates. The no_std check crate
//!   (`runtime/nostd-check`) fails to link if anything pulls in `std` or needs an allocator, and
//!   a counting-allocator test (`tests/tests/runtime_no_alloc.rs`) shows load and thousands of
//!   steps allocate nothing.
//! - Memory: [`required_storage`] reads the header and returns the exact `f32` and `u32` word
//!   counts ([`StorageRequirement`]) before loading; [`Scene::load`] copies the asset into those
//!   caller slices and holds nothing else (the `Scene` struct itself is a few hundred bytes).
//! - Validation: [`Scene::load`] checks magic, version, exact length, CRC-32, counts, storage,
//!   every index and every float before returning. After a successful load the step has no
//!   panicking path: every index it uses was proven in range by load (slices are walked with
//!   iterators and `get`).
//! - Time: no data-dependent iteration counts. A step costs O(r) for a uniform field without
//!   warping, plus O(N_s r) with per-node forces or warping, plus O(N_o r) for the output.
//! - Bad input to a step (dt ≤ 0 or not finite, a NaN/inf load, wrong buffer lengths, a result
//!   that would overflow `f32`) returns [`StepError`] and leaves the state unchanged, so no NaN
//!   ever enters the state or the output.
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
//!   The hidden layers use a branch-free f32 tanh ([`net::tanh`], max abs error 1.6e-7);
//!   `libm::tanhf` stays selectable ([`net::Tanh::Libm`]) for comparison.
//!   Any of them also compiles [`batch`], the batched correction (eight nodes per batch,
//!   weights widened once to f32, branch-free per lane), on nalgebra `Vector3` lanes of
//!   simba's `WideF32x8` (nalgebra, simba and wide, all without std); `batch-arrays` switches
//!   it to plain `[f32; 8]` arrays, which measured slower and are kept to compare.
//! - `circular` (off by default): circular (torque-like) load fields about an axis
//!   (`Circular`, `Load::circular`), as the host's circular training fields. Costs one cross
//!   product, one sqrt and one divide per stored node per step plus the O(N_s r) projection;
//!   with a network, the circular features (p = distance to the axis, d = −1) are recomputed,
//!   O(N_s), only when the axis changes.
//!
//! ## MSRV
//! Rust 1.90 (edition 2024; `wide`, behind the optional `batch-nalgebra` feature, needs 1.89).

#![no_std]
#![deny(missing_docs)]

// With the MSRV at 1.90 clippy asks for let-chains in place of the nested `if let` in
// `asset::format`; that module is outside the batched-correction change, so the lint waits there.
#[allow(clippy::collapsible_if)]
pub mod asset;
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
pub mod batch;
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
mod correction;
mod crc;
mod kernels;
#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
pub mod net;
mod newmark;
pub mod scene;
#[cfg(any(
    feature = "warping",
    feature = "net-f32",
    feature = "net-i16",
    feature = "net-i8",
    feature = "circular"
))]
mod warping;

pub use asset::{LoadError, StorageRequirement, inspect, metadata, required_storage};
pub use crc::crc32;
#[cfg(feature = "circular")]
pub use scene::Circular;
pub use scene::{Load, Scene, StepError};

/// The runtime's one real type. The host computes in `f64` and narrows to `f32` only at asset
/// export, so every number the runtime sees has already been checked finite in `f32`.
pub type Real = f32;

/// Magic bytes that open every DeepWarp asset (`.dwa`).
pub const ASSET_MAGIC: [u8; 4] = *b"DWA\0";

/// The asset format version this runtime reads.
pub const ASSET_FORMAT_VERSION: u16 = 0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_is_single_precision() {
        assert_eq!(core::mem::size_of::<Real>(), 4);
        assert_eq!(&ASSET_MAGIC[..3], b"DWA");
    }
}
