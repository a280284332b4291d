//! # deepwarp-eval
//!
//! The evaluation stage of the DeepWarp-rs host half: every method side by side against the
//! nonlinear ground truth, and the stability checks on stiff and extreme cases.
//!
//! Module map (see `ARCHITECTURE.md`):
//! - [`baselines`]: the geometric-warp baselines, modal warping (eq. 4) and rotation-strain
//!   warping (eq. 5).
//! - [`scene`]: scene files (TOML) for `deepwarp eval`.
//! - [`stability`]: the checks behind `deepwarp stress` (energy drift, growth, the guard).
//! - [`plot`]: SVG charts for reports and training curves.

pub mod baselines;
pub mod plot;
pub mod scene;
pub mod stability;
