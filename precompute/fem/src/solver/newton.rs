//! Newton's method on a potential Π(x) over the free DOFs x, shared by statics and by every
//! implicit time step:
//!
//! Π(x) = E(u(x)) − f_extᵀx + Q(x),  r(x) = −∇Π = f_ext − f_int − ∇Q,
//! Q(x) = ½ α_M ‖x − p‖²_M + ½ (x − q)ᵀ(β_M M + β_K K0)(x − q) + lᵀx,
//!
//! where u(x) puts x into the free entries of a full vector whose anchored entries hold the
//! prescribed displacement. Statics has Q = 0; the integrators' Q is in `dynamics`. Each
//! iteration solves (K(u) + (α_M + β_M) M + β_K K0) d = r with a sparse Cholesky whose
//! symbolic part is computed once per model, then moves x ← x + α d with α from the Wolfe
//! line search.

use super::line_search::{Wolfe, strong_wolfe};
use super::{NewtonOptions, SolveFailure, StaticResult};
use crate::fem::{Model, SparseCholesky, TangentMode, Workspace};
use rayon::prelude::*;
use std::cmp::Ordering;

/// Relative size of Π's round-off: ε_f = `ENERGY_ROUNDOFF` · Σ|terms of Π|. Generous
/// (≈10⁶ ulp) because it only switches the line search to its derivative-based test.
const ENERGY_ROUNDOFF: f64 = 1e-10;

/// c in the round-off floor c·ε·‖|H||x|‖₂. Measured (module doc of `solver`): a residual
/// that Newton can no longer reduce sits at 0.10–0.17 ε‖|H||x|‖₂, one Cholesky step from far
/// away lands at 0.56–0.70; 4 is ≈25× the former, so it never asks for less than floating
/// point can give by more than that factor.
pub(crate) const ROUNDOFF_FACTOR: f64 = 4.0;

/// Consecutive halvings of a failed load increment before a static solve gives up.
const MAX_CUTS: usize = 6;

/// Failed increments allowed in a whole static solve, per requested load step (plus the
/// cuts of one step): a budget that bounds the work even when cuts and successes alternate.
const MAX_FAILED_INCREMENTS: usize = 8;

/// Diagonal shifts tried, ×10 each, after the PSD projection still fails to factor.
const MAX_SHIFTS: usize = 12;

/// The quadratic inertia/damping part of an implicit step's potential.
#[derive(Debug, Clone)]
pub(crate) struct Quadratic {
    pub alpha_m: f64,
    pub p: Vec<f64>,
    pub beta_m: f64,
    pub beta_k: f64,
    pub q: Vec<f64>,
    pub l: Vec<f64>,
}

/// Π for one solve: the model, the external force on the free DOFs, the full displacement
/// whose anchored entries are prescribed, and the optional quadratic.
#[derive(Debug)]
pub(crate) struct Objective<'a> {
    pub model: &'a Model,
    pub f_ext: Vec<f64>,
    pub base: Vec<f64>,
    pub quad: Option<Quadratic>,
}

impl Drop for Scratch<'_> {
    fn drop(&mut self) {
        // Hand the element buffers back so the next solve on this model reuses them.
        self.model.return_workspace(std::mem::take(&mut self.ws));
    }
}

/// Buffers reused over a whole solve.
#[derive(Debug)]
pub(crate) struct Scratch<'a> {
    model: &'a Model,
    ws: Workspace,
    chol: Option<SparseCholesky<'a>>,
    u: Vec<f64>,
    f: Vec<f64>,
    kx: Vec<f64>,
    dq: Vec<f64>,
    values: Vec<f64>,
    x_trial: Vec<f64>,
    r_trial: Vec<f64>,
}

impl<'a> Scratch<'a> {
    pub fn new(model: &'a Model) -> Self {
        let nf = model.free_dof_count();
        Self {
            model,
            ws: model.take_workspace(),
            chol: SparseCholesky::new(model),
            u: vec![0.0; model.dof_count()],
            f: vec![0.0; model.dof_count()],
            kx: vec![0.0; nf],
            dq: vec![0.0; nf],
            values: vec![0.0; model.stiffness_pattern().row_idx().len()],
            x_trial: vec![0.0; nf],
            r_trial: vec![0.0; nf],
        }
    }
}

/// ‖ |H| |x| ‖₂ for `values` in the model's stiffness pattern (both triangles stored, so
/// column i is row i): the scale of the round-off in evaluating r(x) (see the module doc).
fn abs_product_norm(model: &Model, values: &[f64], x: &[f64]) -> f64 {
    let (sym, val) = model.matrix_view(values).parts();
    let (col_ptr, row_idx) = (sym.col_ptr(), sym.row_idx());
    let y: Vec<f64> = (0..x.len())
        .into_par_iter()
        .with_min_len(512)
        .map(|i| {
            let k = col_ptr[i]..col_ptr[i + 1];
            row_idx[k.clone()]
                .iter()
                .zip(&val[k])
                .map(|(&j, v)| v.abs() * x[j].abs())
                .sum::<f64>()
        })
        .collect();
    norm(&y)
}

pub(crate) fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Objective<'_> {
    /// Π(x) and r = −∇Π(x) into `r`; returns `(Π, scale of Π's terms)`. Π is +∞ where E is.
    pub fn eval(&self, x: &[f64], r: &mut [f64], s: &mut Scratch<'_>) -> (f64, f64) {
        let m = self.model;
        s.u.copy_from_slice(&self.base);
        m.extend(x, &mut s.u);
        let (energy, mut scale) = m.energy_and_force(&s.u, &mut s.f, &mut s.ws);
        let work = dot(&self.f_ext, x);
        let mut value = energy - work;
        scale += work.abs();
        for ((ri, &d), &fe) in r.iter_mut().zip(m.free_dofs()).zip(&self.f_ext) {
            *ri = fe - s.f[d];
        }
        if let Some(q) = &self.quad {
            let mass = m.free_mass();
            for ((dq, xi), qi) in s.dq.iter_mut().zip(x).zip(&q.q) {
                *dq = xi - qi;
            }
            m.rest_stiffness_mul(&s.dq, &mut s.kx);
            let mut qv = 0.0;
            let mut qs = 0.0;
            for i in 0..x.len() {
                let dp = x[i] - q.p[i];
                let dq = s.dq[i];
                let grad = q.alpha_m * mass[i] * dp
                    + q.beta_m * mass[i] * dq
                    + q.beta_k * s.kx[i]
                    + q.l[i];
                r[i] -= grad;
                let terms = [
                    0.5 * q.alpha_m * mass[i] * dp * dp,
                    0.5 * (q.beta_m * mass[i] * dq + q.beta_k * s.kx[i]) * dq,
                    q.l[i] * x[i],
                ];
                qv += terms.iter().sum::<f64>();
                qs += terms.iter().map(|t| t.abs()).sum::<f64>();
            }
            value += qv;
            scale += qs;
        }
        if !value.is_finite() || r.iter().any(|v| !v.is_finite()) {
            return (f64::INFINITY, scale);
        }
        (value, scale)
    }

    /// The Hessian of Π at the full displacement `s.u` (set by the last `eval`) into
    /// `s.values`.
    fn hessian(&self, mode: TangentMode, s: &mut Scratch<'_>) {
        let m = self.model;
        m.tangent_values(&s.u, mode, &mut s.ws, &mut s.values);
        if let Some(q) = &self.quad {
            if q.beta_k != 0.0 {
                for (v, k0) in s.values.iter_mut().zip(m.rest_stiffness().val()) {
                    *v += q.beta_k * k0;
                }
            }
            for (&slot, &mi) in m.diagonal_slots().iter().zip(m.free_mass()) {
                s.values[slot] += (q.alpha_m + q.beta_m) * mi;
            }
        }
    }

    /// Solve H d = r. `Exact` gives up (false) if H is not positive definite; `Projected`
    /// then adds growing diagonal shifts until it factors. False also if d is not finite.
    fn direction(&self, mode: TangentMode, r: &[f64], d: &mut [f64], s: &mut Scratch<'_>) -> bool {
        self.hessian(mode, s);
        let Some(chol) = s.chol.as_mut() else {
            return false;
        };
        let diag_max = self
            .model
            .diagonal_slots()
            .iter()
            .map(|&k| s.values[k].abs())
            .fold(0.0, f64::max);
        let mut shift = 0.0;
        for attempt in 0..=MAX_SHIFTS {
            if chol.factorize(self.model, &s.values).is_ok() {
                d.copy_from_slice(r);
                chol.solve_in_place(d);
                return d.iter().all(|v| v.is_finite());
            }
            if mode == TangentMode::Exact
                || attempt == MAX_SHIFTS
                || diag_max.is_nan()
                || diag_max <= 0.0
            {
                return false;
            }
            // Last resort after the projection: H + τI with τ = 10⁻⁸·max diag, then ×10.
            let next = if shift == 0.0 {
                1e-8 * diag_max
            } else {
                10.0 * shift
            };
            for &k in self.model.diagonal_slots() {
                s.values[k] += next - shift;
            }
            shift = next;
        }
        false
    }
}

/// How one Newton solve ended.
#[derive(Debug, Clone)]
pub(crate) struct Outcome {
    pub converged: bool,
    pub iterations: usize,
    pub residual: f64,
    pub tolerance: f64,
    pub failure: Option<SolveFailure>,
    /// Iterations whose step came from the definiteness fix.
    pub fixes: usize,
    /// Converged by the round-off criterion (‖r‖ above `tolerance` but at its round-off floor).
    pub roundoff: bool,
    /// The round-off floor at the final state (0 where it was not evaluated).
    pub floor: f64,
}

/// Newton from `x` (updated in place; it only ever moves to states with finite Π). Converged
/// when ‖r‖ ≤ max(`abs_tol`, `rel_initial` · ‖r(x₀)‖), or at round-off when
/// ‖r‖ ≤ [`ROUNDOFF_FACTOR`]·ε·‖|H(x)||x|‖₂ (see the `solver` module doc).
pub(crate) fn newton(
    obj: &Objective<'_>,
    x: &mut Vec<f64>,
    abs_tol: f64,
    rel_initial: f64,
    max_iterations: usize,
    s: &mut Scratch<'_>,
) -> Outcome {
    let nf = x.len();
    let mut r = vec![0.0; nf];
    let mut d = vec![0.0; nf];
    let (mut phi, mut scale) = obj.eval(x, &mut r, s);
    if !phi.is_finite() {
        return Outcome {
            converged: false,
            iterations: 0,
            residual: f64::INFINITY,
            tolerance: abs_tol,
            failure: Some(SolveFailure::NonFinite),
            fixes: 0,
            roundoff: false,
            floor: 0.0,
        };
    }
    let mut fixes = 0;
    let mut rnorm = norm(&r);
    let tol = abs_tol.max(rel_initial * rnorm);
    let params = Wolfe::default();
    let mut iterations = 0;
    let mut floor = 0.0;
    loop {
        // Converged, by the load-relative tolerance or at the round-off floor.
        let converged = |iterations, fixes, roundoff, floor| Outcome {
            converged: true,
            iterations,
            residual: rnorm,
            tolerance: tol,
            failure: None,
            fixes,
            roundoff,
            floor,
        };
        if rnorm <= tol {
            return converged(iterations, fixes, false, floor);
        }
        // The exact Newton direction at x; its Hessian also gives the round-off floor.
        let exact_ok = obj.direction(TangentMode::Exact, &r, &mut d, s);
        floor = ROUNDOFF_FACTOR * f64::EPSILON * abs_product_norm(obj.model, &s.values, x);
        if rnorm <= floor {
            return converged(iterations, fixes, true, floor);
        }
        if iterations >= max_iterations {
            return Outcome {
                converged: false,
                iterations,
                residual: rnorm,
                tolerance: tol,
                failure: Some(SolveFailure::MaxIterations),
                fixes,
                roundoff: false,
                floor,
            };
        }
        iterations += 1;
        let mut accepted = false;
        for mode in [TangentMode::Exact, TangentMode::Projected] {
            // A direction that does not descend on Π is as useless as no direction.
            // (NaN-safe: a NaN slope counts as not descending.) The exact one is already in d.
            let found = match mode {
                TangentMode::Exact => exact_ok,
                TangentMode::Projected => obj.direction(mode, &r, &mut d, s),
            };
            if !found || dot(&d, &r).partial_cmp(&0.0) != Some(Ordering::Greater) {
                continue;
            }
            let dphi0 = -dot(&d, &r);
            let eps_f = ENERGY_ROUNDOFF * scale;
            // (α, Π, scale) of the latest trial, whose x, r and full u stay in `s`.
            let last = std::cell::Cell::new((f64::NAN, f64::INFINITY, 0.0));
            let mut trial = |alpha: f64| {
                for ((xt, xi), di) in s.x_trial.iter_mut().zip(x.iter()).zip(&d) {
                    *xt = xi + alpha * di;
                }
                let mut rt = std::mem::take(&mut s.r_trial);
                let xt = std::mem::take(&mut s.x_trial);
                let (p, sc) = obj.eval(&xt, &mut rt, s);
                let dp = -dot(&rt, &d);
                s.r_trial = rt;
                s.x_trial = xt;
                last.set((alpha, p, sc));
                (p, dp)
            };
            let Some(alpha) = strong_wolfe(phi, dphi0, eps_f, &params, &mut trial) else {
                continue;
            };
            if last.get().0 != alpha {
                // The search ended on an earlier trial: re-evaluate there.
                trial(alpha);
            }
            (_, phi, scale) = last.get();
            fixes += usize::from(mode == TangentMode::Projected);
            accepted = true;
            break;
        }
        if !accepted {
            // Neither the exact nor the fixed direction gives an acceptable step: stop at the
            // last (finite) state.
            return Outcome {
                converged: false,
                iterations,
                residual: rnorm,
                tolerance: tol,
                failure: Some(SolveFailure::LineSearch),
                fixes,
                roundoff: false,
                floor,
            };
        }
        std::mem::swap(x, &mut s.x_trial);
        std::mem::swap(&mut r, &mut s.r_trial);
        rnorm = norm(&r);
    }
}

/// Static equilibrium with the anchored DOFs held at `u_prescribed` (length 3N; only its
/// anchored entries are read). Free DOFs start from `u0` (or zero).
///
/// # Panics
/// If `f_ext`, `u_prescribed` or `u0` does not have 3N entries.
pub fn solve_static_prescribed(
    model: &Model,
    f_ext: &[f64],
    u_prescribed: &[f64],
    opts: &NewtonOptions,
    u0: Option<&[f64]>,
) -> StaticResult {
    let n = model.dof_count();
    assert_eq!(f_ext.len(), n, "f_ext must have 3N entries");
    assert_eq!(
        u_prescribed.len(),
        n,
        "prescribed displacement must have 3N entries"
    );
    if let Some(u0) = u0 {
        assert_eq!(u0.len(), n, "u0 must have 3N entries");
    }
    let nf = model.free_dof_count();
    let mut f_free = vec![0.0; nf];
    model.restrict(f_ext, &mut f_free);
    let mut base = vec![0.0; n];
    for (d, b) in base.iter_mut().enumerate() {
        if model.fixed_dofs()[d] {
            *b = u_prescribed[d];
        }
    }
    let failed = |u: Vec<f64>, failure| StaticResult {
        u,
        converged: false,
        newton_iterations: 0,
        residual: f64::INFINITY,
        tolerance: 0.0,
        load_scale: 0.0,
        failure: Some(failure),
        definiteness_fixes: 0,
        converged_at_roundoff: false,
        roundoff_floor: 0.0,
    };
    let inputs_finite = f_free.iter().chain(&base).all(|v| v.is_finite())
        && u0.is_none_or(|u| model.free_dofs().iter().all(|&d| u[d].is_finite()));
    if !inputs_finite {
        return failed(vec![0.0; n], SolveFailure::NonFiniteInput);
    }

    // Load scale: the larger of ‖f_ext‖ and the force the prescribed displacement alone
    // (free DOFs at rest) puts on the free DOFs, both over the free DOFs.
    // (The rest state is stress-free, so without a prescription this force is zero.)
    let f_prescribed = if base.iter().all(|&b| b == 0.0) {
        0.0
    } else {
        let mut f_int = vec![0.0; n];
        model.internal_force(&base, &mut f_int);
        model.free_norm(&f_int)
    };
    let load_scale = norm(&f_free).max(f_prescribed);
    if !load_scale.is_finite() {
        return failed(base, SolveFailure::NonFinite);
    }
    if load_scale == 0.0 {
        // No load and nothing prescribed: the rest state is the solution.
        return StaticResult {
            u: base,
            converged: true,
            newton_iterations: 0,
            residual: 0.0,
            tolerance: 0.0,
            load_scale,
            failure: None,
            definiteness_fixes: 0,
            converged_at_roundoff: false,
            roundoff_floor: 0.0,
        };
    }

    let steps = opts.load_steps.max(1);
    let mut x = vec![0.0; nf];
    if let Some(u0) = u0 {
        model.restrict(u0, &mut x);
    }
    let mut scratch = Scratch::new(model);
    let mut iterations = 0;
    let mut fixes = 0;
    // Load fraction reached and its solution; a failed increment is retried from there with
    // half the increment, up to MAX_CUTS times in a row.
    let mut reached = 0.0;
    let mut x_reached = x.clone();
    let mut increment = 1.0 / steps as f64;
    let mut cuts = 0;
    let mut attempts_failed = 0;
    let mut failure = None;
    let mut last_residual = f64::INFINITY;
    let (mut last_roundoff, mut last_floor) = (false, 0.0);
    while reached < 1.0 {
        // The fractions k/n are hit exactly so that the final one is exactly 1.
        let next_mark = ((reached * steps as f64 + 1e-9).floor() + 1.0) / steps as f64;
        let s = (reached + increment).min(next_mark).min(1.0);
        let obj = Objective {
            model,
            f_ext: f_free.iter().map(|f| s * f).collect(),
            base: base.iter().map(|b| s * b).collect(),
            quad: None,
        };
        let o = newton(
            &obj,
            &mut x,
            opts.rel_tol * s * load_scale,
            0.0,
            opts.max_iterations,
            &mut scratch,
        );
        iterations += o.iterations;
        fixes += o.fixes;
        last_floor = o.floor;
        if o.converged {
            last_residual = o.residual;
            last_roundoff = o.roundoff;
            reached = s;
            x_reached.copy_from_slice(&x);
            cuts = 0;
            // Grow a cut increment back after a success: without this, alternating cuts and
            // successes shrink it geometrically and the load fraction crawls towards a limit
            // below 1 without ever failing (seen: StVK, ν = 0.45, warm-started registrations
            // with 50 iterations per increment never finished).
            increment = (2.0 * increment).min(1.0 / steps as f64);
        } else {
            cuts += 1;
            attempts_failed += 1;
            if cuts > MAX_CUTS || attempts_failed > MAX_FAILED_INCREMENTS * (steps + MAX_CUTS) {
                failure = o.failure;
                break;
            }
            increment = 0.5 * (s - reached);
            x.copy_from_slice(&x_reached);
        }
    }
    let converged = failure.is_none();
    let mut u = base.clone();
    model.extend(&x_reached, &mut u);
    // The residual at the full load: the last Newton's when it got there, else evaluated at
    // the last converged state.
    let residual = if converged {
        last_residual
    } else {
        let obj = Objective {
            model,
            f_ext: f_free,
            base,
            quad: None,
        };
        let mut r = vec![0.0; nf];
        let (p, _) = obj.eval(&x_reached, &mut r, &mut scratch);
        if p.is_finite() {
            norm(&r)
        } else {
            f64::INFINITY
        }
    };
    StaticResult {
        u,
        converged,
        newton_iterations: iterations,
        residual,
        tolerance: opts.rel_tol * load_scale,
        load_scale,
        failure,
        definiteness_fixes: fixes,
        converged_at_roundoff: converged && last_roundoff,
        roundoff_floor: last_floor,
    }
}
