//! # deepwarp-precompute
//!
//! The host half of DeepWarp-rs (std, faer, rayon): everything expensive is done here once —
//! meshes, the linear and nonlinear FEM that is the ground truth, and (in later issues) modes,
//! training data, training, quantization and the asset the runtime loads.
//!
//! Module map, in data-flow order (see `ARCHITECTURE.md`):
//! - [`mesh`]: linear tetrahedral meshes, generators, file IO, quality measures.
//! - [`material`]: hyperelastic energy densities Ψ(F), first Piola–Kirchhoff stress P(F) and
//!   ∂P/∂F for linear, co-rotational, StVK (paper eq. 3) and Neo-Hookean (paper eq. 8).
//! - [`fem`]: shape gradients, lumped mass, element forces and tangents, parallel sparse assembly.
//! - [`solver`]: static Newton with a Wolfe line search and load stepping; implicit dynamics.
//! - [`features`]: static per-node data (geodesic, unit-sphere rest shape, eq. 6 stencil) and
//!   the seven network inputs with the rotation-invariant alignment (paper §3.3, §5).
//! - [`traindata`]: registered linear/nonlinear training pairs (paper §3.2, eq. 7).
//! - [`npy`]: NumPy `.npy` files for the training data.
//! - [`train`]: the per-material correction MLP, its training (Adam) and training curve.
//! - [`net`]: quantization and the `.dwn` network file the runtime loads.
//! - [`baselines`]: the geometric-warp baselines, modal warping (eq. 4) and rotation-strain
//!   warping (eq. 5), for `deepwarp compare` and the evaluation.
//! - [`scene`], [`plot`]: scene files for `deepwarp eval` and the SVG charts of its reports.
//! - [`stability`]: the checks behind `deepwarp stress` (energy drift, growth, the guard).
//! - [`region`], [`load`]: the CLI's region selectors and load specifications.

pub mod asset;
pub mod baselines;
pub mod features;
pub mod fem;
pub mod load;
pub mod material;
pub mod mesh;
pub mod modal;
pub mod net;
pub mod npy;
pub mod plot;
pub mod region;
pub mod scene;
pub mod solver;
pub mod stability;
pub mod train;
pub mod traindata;
