//! Stability of the runtime (and, with the host section, of the host's nonlinear solver) on
//! stiff and extreme cases: what `deepwarp stress` runs.
//!
//! - [`monitor`]: what "stable" means for one run of the modal step — energy drift, growth,
//!   the network guard — measured step by step ([`Monitor`]).
//! - [`cases`]: [`run`], which runs the case table (stiffness up to 10⁹, ν = 0.49, dt = 1 s
//!   and 10⁻⁵ s, loads far beyond the network's training range, zero load, 10⁶ steps;
//!   `table.rs`) on the asset variants and the reference load (`variants.rs`) into one
//!   [`StressReport`].
//! - [`host`]: the same stiff and extreme cases on the host's nonlinear solver (Newton +
//!   Wolfe, static, backward Euler and Newmark).

pub mod cases;
pub mod host;
pub mod monitor;
mod table;
mod variants;

pub use cases::{CaseJson, StressOptions, StressReport, run};
pub use monitor::{CaseReport, EnergyMeasure, Monitor, Tolerances};
