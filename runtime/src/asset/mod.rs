//! The `.dwa` scene asset: layout, validation and the storage it needs (DESIGN.md step 10).
//!
//! An asset carries only what one scene's step needs: for the N_s *stored* nodes (the output
//! nodes plus the stencil neighbours their gradients need) the r mode rows of Φ, and per mode
//! λ_j and the damping c_j of `q̈_j + c_j q̇_j + λ_j q_j = (Φᵀ f)_j`. Everything is written by
//! the host (`deepwarp_learn::asset`), which computes in `f64` and narrows to `f32` in
//! that one place.
//!
//! # Layout (format version 0, all little-endian)
//!
//! | bytes | field |
//! |---|---|
//! | 0..4 | magic `DWA\0` ([`crate::ASSET_MAGIC`]) |
//! | 4..6 | format version, `u16` ([`crate::ASSET_FORMAT_VERSION`]) |
//! | 6..8 | reserved, must be 0 |
//! | 8..12 | payload length in bytes, `u32` (the file is exactly 16 + this long) |
//! | 12..16 | CRC-32/IEEE of the payload, `u32` |
//! | 16.. | payload: postcard [`Header`], with [`flags::NET`] a postcard [`NetExtension`], then the arrays below, back to back |
//!
//! Arrays, in order (r modes, N_s stored nodes, N_o output nodes, E stencil entries):
//!
//! | array | type × count | meaning |
//! |---|---|---|
//! | eigenvalues | f32 × r | λ_j = ω_j² ≥ 0 (Φᵀ K Φ = Λ) |
//! | damping | f32 × r | c_j ≥ 0; Rayleigh C = αM + βK gives c_j = α + β λ_j |
//! | mode rows | f32 × 3 N_s r | Φ row of DOF (node i, axis a) at `(3 i + a) r`, r entries |
//! | uniform projection | f32 × 3 r | column a at `a r`: Φᵀ M e_a summed over **all** mesh nodes |
//! | masses | f32 × N_s | lumped mass m_i ≥ 0 of each stored node |
//! | rest positions | f32 × 3 N_s | x̄_i, mesh units (for rendering and probes) |
//! | stencil weights | f32 × 3 E | only with [`flags::STENCIL`]: w_ik per entry |
//! | node ids | u32 × N_s | the mesh node each stored node came from (opaque to the runtime) |
//! | output nodes | u32 × N_o | stored-node index of each output node (< N_s) |
//! | stencil offsets | u32 × (N_s + 1) | only with [`flags::STENCIL`]: CSR row starts, 0 … E |
//! | stencil neighbours | u32 × E | only with [`flags::STENCIL`]: stored-node indices (< N_s, ≠ own node) |
//! | network static | f32 × (8 + 7 N_s) | only with [`flags::NET`]: sphere centre (3), radius (1), anchors' centroid (3, unit-sphere), ν (1); then per stored node the unit-sphere rest position (3), the geodesic g (1) and the nearest anchor's unit-sphere position (3) |
//! | network | bytes × `network_bytes` | only with [`flags::NET`]: a complete `.dwn` file, validated by `net::Net::load` |
//! | metadata | bytes × `metadata_bytes` | host-only (the build's provenance as JSON); never read or stored by the runtime |
//!
//! The gradient stencil is the least-squares fit of eq. 6: with P_i the rest-position
//! differences x̄_k − x̄_i of node i's neighbours as columns, the weight of neighbour k is the
//! 3-vector w_ik = (P_i P_iᵀ)⁻¹ (x̄_k − x̄_i), so that
//! `G_i = Σ_k (ũ_k − ũ_i) w_ikᵀ` reproduces any linear displacement field exactly. A node
//! with an empty stencil row gets no rotation (R_i = I).
//!
//! The uniform projection lets a uniform acceleration g (gravity: f_i = m_i g on every mesh
//! node) reach the modes in O(r) without storing every node: `q_f = Σ_a g_a (Φᵀ M e_a)`.
//!
//! # Validation
//! [`crate::Scene::load`] rejects, as a [`LoadError`] and never a panic: short or long input,
//! bad magic, other versions, a nonzero reserved field, a CRC mismatch, a header that does not
//! decode, unknown flag bits, inconsistent counts or sizes that overflow, storage smaller than
//! [`StorageRequirement`], any NaN or infinity, negative λ, c or m, Φ rows so large that
//! `Φ q` could overflow, an output or stencil index ≥ N_s, and a stencil whose offsets are not
//! a CSR partition or that lists a node as its own neighbour.
//!
//! # Extending the format
//! New sections (the network kinds of a later issue) are appended after the stencil and
//! announced by a new [`flags`] bit plus their counts in the header; the runtime rejects bits it
//! does not know, so an old runtime never misreads a new asset.

mod error;
mod format;

#[cfg(any(feature = "net-f32", feature = "net-i16", feature = "net-i8"))]
pub(crate) use error::from_net as error_from_net;
pub use error::{LoadError, Section};
pub use format::{
    AssetInfo, Header, NET_FLOATS_PER_NODE, NET_SCALARS, NetExtension, PREAMBLE_LEN,
    StorageRequirement, flags, preamble,
};
pub(crate) use format::{Reader, parse};

/// Reads an asset's preamble and header — checking magic, version, exact length, CRC and the
/// counts — and reports what it holds and how much caller storage loading it needs. Costs one
/// CRC pass; the arrays are not validated until [`crate::Scene::load`].
///
/// # Errors
/// Any [`LoadError`] that needs only the preamble and header to detect.
pub fn inspect(bytes: &[u8]) -> Result<AssetInfo, LoadError> {
    let (header, layout, _) = parse(bytes)?;
    let storage = layout.storage().ok_or(LoadError::BadCounts)?;
    Ok(AssetInfo { header, storage })
}

/// The host-only metadata bytes at the end of a valid asset (empty if it has none), after
/// the same checks as [`inspect`]. The runtime itself never looks at them.
///
/// # Errors
/// As [`inspect`].
pub fn metadata(bytes: &[u8]) -> Result<&[u8], LoadError> {
    let (_, layout, _) = parse(bytes)?;
    let start = bytes
        .len()
        .checked_sub(layout.metadata)
        .ok_or(LoadError::Truncated)?;
    bytes.get(start..).ok_or(LoadError::Truncated)
}

/// The exact caller storage [`crate::Scene::load`] needs for this asset, known before loading so
/// a C caller can allocate once. Same checks as [`inspect`].
///
/// # Errors
/// As [`inspect`].
pub fn required_storage(bytes: &[u8]) -> Result<StorageRequirement, LoadError> {
    inspect(bytes).map(|info| info.storage)
}
