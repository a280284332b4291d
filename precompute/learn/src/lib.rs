//! # deepwarp-learn
//!
//! The learning stage of the DeepWarp-rs host half: what turns a mesh and its modes into the
//! network and the asset the runtime loads.
//!
//! Module map, in data-flow order (see `ARCHITECTURE.md`):
//! - [`features`]: static per-node data (geodesic, unit-sphere rest shape, eq. 6 stencil) and
//!   the eight network inputs (the paper's seven and the hold) with the rotation-invariant
//!   alignment (paper §3.3, §5).
//! - [`traindata`]: registered linear/nonlinear training pairs (paper §3.2, eq. 7).
//! - [`warping`]: stiffness warping's static equilibrium K ũ = Rᵀ(ũ) f on the host.
//! - [`npy`]: NumPy `.npy` files for the training data.
//! - [`train`]: the per-material correction MLP, its training (Adam) and training curve.
//! - [`quantize`]: per-output-channel weight quantization, of the network file and of
//!   quantization-aware training.
//! - [`net`]: quantization and the `.dwn` network file the runtime loads.
//! - [`asset`]: the export of a scene asset (`.dwa`) and its decoding for host checks.

pub mod asset;
pub mod features;
pub mod net;
pub mod npy;
pub mod quantize;
pub mod train;
pub mod traindata;
pub mod warping;
