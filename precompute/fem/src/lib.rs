//! # deepwarp-fem
//!
//! The first stage of the DeepWarp-rs host half (std, faer, rayon): linear tetrahedral meshes,
//! hyperelastic materials, the FEM that is the ground truth every other result is measured
//! against, and the linear eigenmodes the runtime steps.
//!
//! Module map, in data-flow order (see `ARCHITECTURE.md`):
//! - [`mesh`]: linear tetrahedral meshes, generators, file IO, topology, quality measures.
//! - [`material`]: hyperelastic energy densities Ψ(F), first Piola–Kirchhoff stress P(F) and
//!   ∂P/∂F for linear, co-rotational, StVK (paper eq. 3) and Neo-Hookean (paper eq. 8).
//! - [`fem`]: shape gradients, lumped mass, element forces and tangents, parallel sparse assembly.
//! - [`solver`]: static Newton with a Wolfe line search and load stepping; implicit dynamics.
//! - [`modal`]: the lowest generalized eigenpairs K φ = λ M φ (shift-invert Krylov–Schur).
//! - [`region`], [`load`]: region selectors and load specifications.
//! - [`progress`]: the progress sink long routines report to (library code never prints).

pub mod fem;
pub mod load;
pub mod material;
pub mod mesh;
pub mod modal;
pub mod progress;
pub mod region;
pub mod solver;
