//! Implicit time stepping as optimisation (incremental potential; e.g. Kane et al.,
//! "Variational integrators and the Newmark algorithm", IJNME 49, 2000, for Newmark's).
//!
//! Backward Euler, v_{n+1} = (u_{n+1} − u_n)/h, M(v_{n+1} − v_n)/h + C v_{n+1} + f_int = f_ext:
//! the stationarity condition of ½h⁻²‖u − u_n − h v_n‖²_M + ½h⁻¹‖u − u_n‖²_C + E − f_extᵀu.
//!
//! Newmark β = ¼, γ = ½: a_{n+1} = 4h⁻²(u − u_n − h v_n) − a_n, v_{n+1} = 2h⁻¹(u − u_n) − v_n,
//! M a_{n+1} + C v_{n+1} + f_int = f_ext: the stationarity condition of
//! 2h⁻²‖u − u_n − h v_n‖²_M − (M a_n + C v_n)ᵀu + h⁻¹‖u − u_n‖²_C + E − f_extᵀu.
//!
//! Both are `newton::Quadratic` with q = u_n, p = u_n + h v_n: backward Euler α_M = h⁻²,
//! (β_M, β_K) = (a, b)/h, l = 0; Newmark α_M = 4h⁻², (β_M, β_K) = 2(a, b)/h,
//! l = −(M a_n + C v_n). C = a M + b K0 is constant, so the step Hessian
//! K(u) + (α_M + β_M) M + β_K K0 differs from the static one only by fixed terms.

use super::newton::{Objective, Quadratic, Scratch, newton, norm};
use super::{DynamicOptions, DynamicResult, Integrator, SolveFailure};
use crate::fem::{Model, Workspace};

/// Implicit dynamics M ü + C u̇ + f_int(u) = f_ext(t) from (u0, v0), both length 3N.
///
/// The anchored DOFs are held at their `u0` values with zero velocity. `load(t, f)` fills
/// the external force at time t (f is zeroed first; entries at anchored DOFs are ignored),
/// evaluated at t_{n+1} for step n → n+1 and never at t = 0: no load acts at t = 0, so
/// Newmark's a_0 = M⁻¹(−C v_0 − f_int(u_0)) (the runtime's start: a body at rest has a_0 = 0); `on_step(n, t_{n+1}, u_{n+1})` is called after
/// every completed step. Each step minimises its integrator's incremental potential over
/// u = u_{n+1} with the static solver's Newton and line search, warm-started from the
/// predictor (u_n + h v_n for backward Euler, u_n + h v_n + h²/2 a_n for Newmark; u_n if the
/// predictor's energy is undefined):
///
/// - backward Euler: ½h⁻²‖u − u_n − h v_n‖²_M + ½h⁻¹‖u − u_n‖²_C + E(u) − f_extᵀu;
/// - Newmark: 2h⁻²‖u − u_n − h v_n‖²_M − (M a_n + C v_n)ᵀu + h⁻¹‖u − u_n‖²_C + E(u) − f_extᵀu.
///
/// A step has converged when its residual is below `rel_tol` · max(‖f_ext(t_{n+1})‖,
/// ‖f_int(u_n)‖, ‖r(predictor)‖) over the free DOFs, or below the round-off floor of the
/// module doc (with the step's Hessian, inertia and damping included); the first step that does not converge
/// ends the run (`converged = false`, state of the last completed step).
///
/// # Panics
/// If `u0`, `v0` or the length of the load buffer is not 3N.
pub fn simulate_from(
    model: &Model,
    u0: &[f64],
    v0: &[f64],
    load: &dyn Fn(f64, &mut [f64]),
    opts: &DynamicOptions,
    on_step: &mut dyn FnMut(usize, f64, &[f64]),
) -> DynamicResult {
    let n = model.dof_count();
    let nf = model.free_dof_count();
    assert_eq!(u0.len(), n, "u0 must have 3N entries");
    assert_eq!(v0.len(), n, "v0 must have 3N entries");
    let h = opts.dt;
    let [ra, rb] = opts.rayleigh;
    let mass = model.free_mass();

    // The held (anchored) entries of u0 stay in `base`; the free state lives in x, v.
    let mut base = vec![0.0; n];
    for (d, b) in base.iter_mut().enumerate() {
        if model.fixed_dofs()[d] {
            *b = u0[d];
        }
    }
    let mut x = vec![0.0; nf];
    let mut v = vec![0.0; nf];
    model.restrict(u0, &mut x);
    model.restrict(v0, &mut v);
    let full = |x: &[f64], base: &[f64]| {
        let mut u = base.to_vec();
        model.extend(x, &mut u);
        u
    };
    let mut result = DynamicResult {
        u: full(&x, &base),
        v: {
            let mut vf = vec![0.0; n];
            model.extend(&v, &mut vf);
            vf
        },
        converged: false,
        newton_iterations: 0,
        steps_done: 0,
        max_residual_ratio: 0.0,
        failure: None,
        definiteness_fixes: 0,
        roundoff_steps: 0,
        converged_at_roundoff: false,
    };
    let valid = h.is_finite() && h > 0.0 && [ra, rb].iter().all(|c| c.is_finite() && *c >= 0.0);
    if !valid {
        result.failure = Some(SolveFailure::InvalidOptions);
        return result;
    }
    if !x.iter().chain(&v).chain(&base).all(|c| c.is_finite()) {
        result.failure = Some(SolveFailure::NonFiniteInput);
        return result;
    }

    let mut ws = Workspace::default();
    let mut f_full = vec![0.0; n];
    let mut f_int = vec![0.0; n];
    let mut f_free = vec![0.0; nf];
    let mut kv = vec![0.0; nf];
    let mut external = |t: f64, f_free: &mut [f64]| {
        f_full.fill(0.0);
        load(t, &mut f_full);
        model.restrict(&f_full, f_free);
        f_free.iter().all(|f| f.is_finite())
    };
    // C v over the free DOFs.
    let damping = |v: &[f64], kv: &mut [f64], out: &mut [f64]| {
        model.rest_stiffness_mul(v, kv);
        for i in 0..v.len() {
            out[i] = ra * mass[i] * v[i] + rb * kv[i];
        }
    };
    // ‖f_int(u)‖ over the free DOFs, or None where E(u) is undefined.
    let mut internal = |u: &[f64], f_int: &mut [f64]| {
        let (e, _) = model.energy_and_force(u, f_int, &mut ws);
        e.is_finite().then(|| model.free_norm(f_int))
    };

    let Some(mut fint_norm) = internal(&result.u, &mut f_int) else {
        result.failure = Some(SolveFailure::NonFinite);
        return result;
    };
    // Newmark needs a_0 from the equation of motion at t = 0. The start convention (shared
    // with the runtime, `deepwarp play`, `eval` and `stress`): no load acts at t = 0, the load
    // acts from the first step's end on, so M a_0 = −C v_0 − f_int(u_0) — a body at rest
    // starts with a_0 = 0 whatever the load.
    let mut acc = vec![0.0; nf];
    if opts.integrator == Integrator::Newmark {
        let mut cv = vec![0.0; nf];
        damping(&v, &mut kv, &mut cv);
        for (i, &d) in model.free_dofs().iter().enumerate() {
            acc[i] = (-cv[i] - f_int[d]) / mass[i];
        }
    }

    let mut scratch = Scratch::new(model);
    let mut r = vec![0.0; nf];
    let mut cv = vec![0.0; nf];
    for step in 0..opts.steps {
        let t1 = (step + 1) as f64 * h;
        if !external(t1, &mut f_free) {
            result.failure = Some(SolveFailure::NonFiniteInput);
            return result;
        }
        let p: Vec<f64> = x.iter().zip(&v).map(|(xi, vi)| xi + h * vi).collect();
        let (quad, mut guess) = match opts.integrator {
            Integrator::BackwardEuler => (
                Quadratic {
                    alpha_m: 1.0 / (h * h),
                    p: p.clone(),
                    beta_m: ra / h,
                    beta_k: rb / h,
                    q: x.clone(),
                    l: vec![0.0; nf],
                },
                p,
            ),
            Integrator::Newmark => {
                damping(&v, &mut kv, &mut cv);
                let l = (0..nf).map(|i| -(mass[i] * acc[i] + cv[i])).collect();
                let guess = p
                    .iter()
                    .zip(&acc)
                    .map(|(pi, ai)| pi + 0.5 * h * h * ai)
                    .collect();
                (
                    Quadratic {
                        alpha_m: 4.0 / (h * h),
                        p,
                        beta_m: 2.0 * ra / h,
                        beta_k: 2.0 * rb / h,
                        q: x.clone(),
                        l,
                    },
                    guess,
                )
            }
        };
        let obj = Objective {
            model,
            f_ext: f_free.clone(),
            base: base.clone(),
            quad: Some(quad),
        };
        // A predictor that inverts a Neo-Hookean element has no energy: start from u_n.
        if !obj.eval(&guess, &mut r, &mut scratch).0.is_finite() {
            guess.copy_from_slice(&x);
        }
        let abs_tol = opts.newton.rel_tol * norm(&f_free).max(fint_norm);
        let o = newton(
            &obj,
            &mut guess,
            abs_tol,
            opts.newton.rel_tol,
            opts.newton.max_iterations,
            &mut scratch,
        );
        result.newton_iterations += o.iterations;
        result.definiteness_fixes += o.fixes;
        result.roundoff_steps += usize::from(o.roundoff);
        result.converged_at_roundoff = result.roundoff_steps > 0;
        // A step converged at round-off is measured against its floor.
        let tolerance = if o.roundoff {
            o.tolerance.max(o.floor)
        } else {
            o.tolerance
        };
        let ratio = if tolerance > 0.0 {
            o.residual / tolerance
        } else if o.residual == 0.0 {
            0.0
        } else {
            f64::INFINITY
        };
        result.max_residual_ratio = result.max_residual_ratio.max(ratio);
        if !o.converged {
            result.failure = o.failure;
            return result;
        }
        let x_new = guess;
        match opts.integrator {
            Integrator::BackwardEuler => {
                for i in 0..nf {
                    v[i] = (x_new[i] - x[i]) / h;
                }
            }
            Integrator::Newmark => {
                for i in 0..nf {
                    let a_new = 4.0 / (h * h) * (x_new[i] - x[i] - h * v[i]) - acc[i];
                    v[i] = 2.0 / h * (x_new[i] - x[i]) - v[i];
                    acc[i] = a_new;
                }
            }
        }
        x = x_new;
        let u = full(&x, &base);
        match internal(&u, &mut f_int) {
            Some(fi) => fint_norm = fi,
            None => {
                // Cannot happen (Newton only accepts finite energies); refuse to go on anyway.
                result.failure = Some(SolveFailure::NonFinite);
                return result;
            }
        }
        result.steps_done = step + 1;
        result.u.copy_from_slice(&u);
        result.v.fill(0.0);
        model.extend(&v, &mut result.v);
        on_step(step, t1, &result.u);
    }
    result.converged = true;
    result
}
