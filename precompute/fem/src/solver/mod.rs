//! Nonlinear ground-truth solvers: static equilibrium f_int(u) = f_ext by Newton's method
//! with a Wolfe line search and load stepping, and implicit dynamics
//! M ü + C u̇ + f_int(u) = f_ext(t) by backward Euler or Newmark (β = ¼, γ = ½), paper §3
//! (the nonlinear FEM whose results DeepWarp learns to reproduce).
//!
//! Every solve minimises a potential over the free DOFs — statics Π(u) = E(u) − f_extᵀu, a
//! time step the incremental potential of its integrator (see [`simulate`]) — by Newton with
//! the Wolfe line search of Nocedal & Wright (Algorithms 3.5/3.6).
//!
//! **Convergence.** A static solve has converged when ‖f_ext − f_int(u)‖ ≤ `rel_tol` · s over
//! the free DOFs, with the load scale s = max(‖f_ext‖, ‖f_int(u_D)‖): the external force,
//! or — for prescribed displacements u_D with free DOFs at rest — the force the prescription
//! alone exerts (both over the free DOFs). Zero load and nothing prescribed returns u = 0,
//! converged, after 0 iterations.
//!
//! **Round-off floor.** A solve also counts as converged — `converged_at_roundoff` — when
//! ‖r‖ ≤ c·ε·‖ |H| |x| ‖₂ over the free DOFs, c = 4, with H the exact Hessian of Π at the
//! current free displacement x (the Newton matrix, assembled anyway) and |·| entrywise.
//! Why this quantity: the residual is computed from G = Σₐ uₐ gₐᵀ, whose rounding
//! (≈ ε·|u|·|g| per entry) reaches the force through ∂P/∂F, i.e. through the element
//! stiffness: the evaluation error of r is ≈ ε·(|K||u|)ᵢ per DOF, and the Cholesky solve's
//! backward error ε·|L||Lᵀ||d| has the same scale. No iteration can push ‖r‖ reliably below
//! it. Measured on cantilevers (1×0.2×0.2, 1×0.02×0.02, 1×0.01×0.01 at up to 200×2×2 cells;
//! a 6³ cube), all four laws, k = 10⁹, tip loads 10⁻⁷ and gravity: where Newton stagnates
//! ‖r‖ = 0.10–0.17 ε‖|H||x|‖₂, and one exact step from rest lands at 0.56–0.70; on the
//! slender beams that is 4·10⁻⁹ ‖f_ext‖, too close to `rel_tol` = 10⁻⁸ for comfort, and more
//! slender meshes go past it. c = 4 thus accepts only residuals within ≈25× of what floating
//! point can deliver. The floor is relative (it scales with k·u, i.e. with the load): scaling
//! loads or k by any factor changes neither residual/floor nor whether a solve converges. It
//! is 0 at x = 0 (so the rest state never passes it) and far from equilibrium ‖r‖ exceeds it
//! by orders of magnitude (10²–10¹⁰ in the runs above), so no unconverged state passes.
//! Anchored DOFs' prescribed displacements are not in |H||x|: for them the floor can only be
//! too low (conservative). Every static solve and every time step uses the same test.
//!
//! **Definiteness fix.** The Newton step solves K d = r by sparse Cholesky (symbolic part
//! once per [`Model`], numeric each iteration). If K is not positive definite (Cholesky
//! fails — StVK or Neo-Hookean under compression), or its step is not a descent direction
//! or the line search finds nothing along it, the step is recomputed with the per-element
//! PSD projection of ∂P/∂F (eigenvalues clamped at zero, [`crate::fem::element::project_psd`]);
//! if that matrix still does not factor, diagonal shifts τI with τ = 10⁻⁸·max diag, ×10
//! each try, are added.
//!
//! **Inversion policy.** The line search accepts no step whose potential is not finite:
//! where a material's energy is undefined for an inverted element (Neo-Hookean at J ≤ 0
//! returns Ψ = +∞) the step shrinks until every element is back in the valid region. Laws
//! defined for inverted elements (linear, co-rotational, StVK) have finite energy there and
//! continue through inversion. No NaN ever leaves a solver: non-finite input is refused, and
//! if a direction, force or energy becomes non-finite the solve stops with
//! `converged = false` and the last finite state.
//!
//! **Prescribed displacements.** [`solve_static_prescribed`] holds the anchored DOFs at given
//! (possibly non-zero) values; [`solve_static`] holds them at zero.
//!
//! **Load stepping.** `load_steps` = n solves for the loads (and prescribed displacements)
//! k/n of the full ones, each warm-started from the previous solution, with tolerance
//! `rel_tol` · (k/n) · s. An increment that fails (undefined energy at its warm start, e.g.
//! a prescribed displacement that inverts a Neo-Hookean element; `max_iterations` reached;
//! line search failure) is retried from the last converged state with half the increment,
//! up to 6 times in a row; then the solve stops with `converged = false` and that state.

mod dynamics;
mod line_search;
mod linear_newmark;
mod newton;

pub use linear_newmark::{LinearNewmark, LinearNewmarkError};

use crate::fem::Model;

/// Why a solve did not converge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveFailure {
    /// The load, the prescribed displacement or the initial state was not finite.
    NonFiniteInput,
    /// The initial state's energy was undefined (+∞) or a quantity became non-finite.
    NonFinite,
    /// Newton reached `max_iterations` (per load step or time step).
    MaxIterations,
    /// No step along either Newton direction satisfied sufficient decrease.
    LineSearch,
    /// Invalid dynamic options (dt ≤ 0 or not finite, negative or non-finite damping).
    InvalidOptions,
}

/// Newton controls.
#[derive(Debug, Clone)]
pub struct NewtonOptions {
    /// Converged when ‖residual‖ ≤ `rel_tol` · load scale, or at the round-off floor (see the
    /// module doc).
    pub rel_tol: f64,
    /// Most Newton iterations per load step (statics) or per time step (dynamics).
    pub max_iterations: usize,
    /// Equal load increments for a static solve (0 counts as 1; unused by dynamics).
    pub load_steps: usize,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            rel_tol: 1e-8,
            max_iterations: 50,
            load_steps: 1,
        }
    }
}

/// The outcome of a static solve.
#[derive(Debug, Clone)]
pub struct StaticResult {
    /// Displacement, length 3N; anchored DOFs hold their prescribed values (zero for
    /// [`solve_static`]).
    pub u: Vec<f64>,
    /// Whether the final load step met the tolerance.
    pub converged: bool,
    /// Newton iterations, summed over load steps.
    pub newton_iterations: usize,
    /// Final ‖f_ext − f_int(u)‖ over the free DOFs, at the full load.
    pub residual: f64,
    /// The absolute tolerance used: `rel_tol` · `load_scale`.
    pub tolerance: f64,
    /// max(‖f_ext‖, ‖f_int(u_D)‖) over the free DOFs (see the module doc).
    pub load_scale: f64,
    /// Why it did not converge, if it did not.
    pub failure: Option<SolveFailure>,
    /// Newton iterations whose step came from the definiteness fix (PSD projection / shift).
    pub definiteness_fixes: usize,
    /// Whether the final load step converged by the round-off criterion (its residual above
    /// `tolerance` but below `roundoff_floor`; see the module doc) rather than by `rel_tol`.
    pub converged_at_roundoff: bool,
    /// The round-off floor c·ε·‖|H||x|‖₂ at the final state of the last Newton solve (0 where
    /// it was not evaluated: zero load, or converged by `rel_tol` before any iteration).
    pub roundoff_floor: f64,
}

/// Static equilibrium f_int(u) = f_ext with the anchored DOFs at zero.
///
/// `f_ext`: length 3N (entries at anchored DOFs are ignored: there the anchor reacts).
/// `u0`: optional initial guess, length 3N; its anchored entries are ignored.
///
/// # Panics
/// If `f_ext` or `u0` does not have 3N entries.
pub fn solve_static(
    model: &Model,
    f_ext: &[f64],
    opts: &NewtonOptions,
    u0: Option<&[f64]>,
) -> StaticResult {
    let zero = vec![0.0; model.dof_count()];
    newton::solve_static_prescribed(model, f_ext, &zero, opts, u0)
}

pub use newton::solve_static_prescribed;

/// Implicit time integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Backward (implicit) Euler: first order, numerically dissipative.
    BackwardEuler,
    /// Newmark average acceleration (β = ¼, γ = ½): second order, no numerical dissipation.
    Newmark,
}

/// Dynamic-run controls.
#[derive(Debug, Clone)]
pub struct DynamicOptions {
    /// Time step h > 0.
    pub dt: f64,
    /// Number of steps.
    pub steps: usize,
    /// The integrator.
    pub integrator: Integrator,
    /// Rayleigh damping `[a, b]`: C = a M + b K0, with K0 the stiffness at rest (constant, so
    /// the damping stays linear and symmetric whatever the deformation).
    pub rayleigh: [f64; 2],
    /// Newton controls for each step (`load_steps` unused).
    pub newton: NewtonOptions,
}

/// The outcome of a dynamic run.
#[derive(Debug, Clone)]
pub struct DynamicResult {
    /// Displacement after the last completed step, length 3N.
    pub u: Vec<f64>,
    /// Velocity after the last completed step, length 3N (zero at anchored DOFs).
    pub v: Vec<f64>,
    /// Whether every step converged.
    pub converged: bool,
    /// Newton iterations over all steps.
    pub newton_iterations: usize,
    /// Steps completed (each converged).
    pub steps_done: usize,
    /// Max over the steps attempted of final residual / tolerance, the tolerance of a step
    /// that converged at round-off being its floor (so ≤ 1 when all converged).
    pub max_residual_ratio: f64,
    /// Why the run stopped early, if it did.
    pub failure: Option<SolveFailure>,
    /// Newton iterations whose step came from the definiteness fix (PSD projection / shift).
    pub definiteness_fixes: usize,
    /// Steps that converged by the round-off criterion rather than by `rel_tol`.
    pub roundoff_steps: usize,
    /// Whether any step converged by the round-off criterion (`roundoff_steps > 0`).
    pub converged_at_roundoff: bool,
}

/// Implicit dynamics from rest (u = 0, v = 0). See [`simulate_from`].
pub fn simulate(
    model: &Model,
    load: &dyn Fn(f64, &mut [f64]),
    opts: &DynamicOptions,
    on_step: &mut dyn FnMut(usize, f64, &[f64]),
) -> DynamicResult {
    let zero = vec![0.0; model.dof_count()];
    dynamics::simulate_from(model, &zero, &zero, load, opts, on_step)
}

pub use dynamics::simulate_from;

#[cfg(test)]
mod tests;
