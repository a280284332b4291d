//! # deepwarp-eval
//!
//! The evaluation stage of the DeepWarp-rs host half: every method side by side against the
//! nonlinear ground truth, and the stability checks on stiff and extreme cases. Everything
//! the `deepwarp eval`, `compare` and `stress` commands compute lives here, so a Rust program
//! can run it without the binary; long work reports through a
//! [`Progress`](deepwarp_fem::progress::Progress) sink ([`Silent`](deepwarp_fem::progress::Silent)
//! for none) and nothing here prints.
//!
//! Module map (see `ARCHITECTURE.md`):
//! - [`trajectory`]: a scene's trajectory with every method, scored over the whole run, the
//!   log decrement and the damping calibration, `report.md` and its SVG plots.
//! - [`compare`]: one quasi-static case, every method.
//! - [`budget`]: choosing an asset's configuration for a step-time budget: candidates scored
//!   against the truth and timed, the most accurate that fits.
//! - [`stability`]: the stress cases, their checks (energy drift, growth, the guard) and the
//!   host solver's section.
//! - [`baselines`]: the geometric-warp baselines, modal warping (eq. 4) and rotation-strain
//!   warping (eq. 5).
//! - [`scene`]: scene files (TOML).
//! - [`metrics`]: the relative L2 error and the displacement and quantile helpers.
//! - [`plot`]: SVG charts for reports and training curves.
//! - [`body`], [`storage`], [`output`]: building a model from a mesh and anchors, the
//!   runtime's caller-owned storage, atomic file output.
//! - [`error`] holds [`EvalError`], the crate's one error type.
//!
//! # Example
//!
//! A whole evaluation of a small generated beam — the nonlinear truth, full linear, linear
//! modal with r = 4 and both geometric-warp baselines — in a few milliseconds:
//!
//! ```
//! use deepwarp_eval::scene::Scene;
//! use deepwarp_eval::trajectory::{EvalOptions, evaluate};
//! use deepwarp_fem::mesh::{generate, msh};
//! use deepwarp_fem::progress::Silent;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let dir = tempfile::tempdir()?;
//! let beam = generate::beam([6.0, 1.0, 1.0], [6, 1, 1]);
//! msh::write(&dir.path().join("beam.msh"), &beam, None)?;
//! let scene = dir.path().join("scene.toml");
//! std::fs::write(
//!     &scene,
//!     r#"mesh = "beam.msh"
//! material = "neo-hookean"
//! young = 1.0e5
//! poisson = 0.3
//! fix = ["x<=0.001"]
//! rayleigh = [0.1, 0.001]
//! dt = 0.5
//! steps = 8
//! probe = "x>=5.999"
//! modes = [4]
//! [[load]]
//! kind = "gravity"
//! vector = [0.0, -0.5, 0.0]
//! "#,
//! )?;
//! let eval = evaluate(Scene::read(&scene)?, &EvalOptions::default(), &Silent)?;
//! assert!(eval.truth_converged);
//! let modal = eval.methods.iter().find(|m| m.name == "linear_modal").unwrap();
//! assert!(modal.relative_error > 0.0 && modal.relative_error < 1.0);
//! // The JSON `deepwarp eval --json` writes, and its report folder.
//! let json = serde_json::to_string(&eval.to_json())?;
//! assert!(json.contains("\"speedup_vs_truth\""));
//! eval.write_report(&dir.path().join("report"), "an example")?;
//! # Ok(())
//! # }
//! ```

pub mod assembly;
pub mod baselines;
pub mod bench;
pub mod body;
pub mod budget;
pub mod compare;
pub mod corrections;
pub mod damping;
pub mod error;
pub mod metrics;
pub mod output;
pub mod plot;
pub mod scene;
pub mod stability;
pub mod storage;
#[cfg(test)]
mod test_bodies;
pub mod trajectory;

pub use error::EvalError;
