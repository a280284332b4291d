//! Shift-invert Krylov–Schur for the lowest modes.
//!
//! With D = √M and a shift σ, the operator C = D (K − σM)⁻¹ D is symmetric positive definite
//! and shares eigenvectors y = Dφ with D⁻¹ K D⁻¹, with eigenvalues μ = 1/(λ − σ): the lowest λ
//! become the largest, best separated μ, which is what Krylov methods find first (Ericsson &
//! Ruhe 1980). Each application of C is one forward/backward substitution with faer's sparse
//! Cholesky factor of K − σM (`fem::SparseCholesky`, factored once). faer's matrix-free
//! `partial_self_adjoint_eigen` (Stewart's Krylov–Schur with locking, full
//! reorthogonalisation) returns Ritz pairs of C; λ = σ + 1/μ, φ = D⁻¹ y.
//!
//! σ is a tiny negative shift, −10⁻¹⁰ · max K_ii/M_i: far below the lowest real mode of any
//! sane mesh (so convergence is unchanged), but it keeps K − σM positive definite when K is
//! singular (too few anchors), so that case surfaces as a computed λ ≈ 0 and a clear
//! [`ModalError::NotPositiveDefinite`] instead of a Cholesky that may or may not fail on
//! round-off.
//!
//! faer's convergence test is a Ritz-residual estimate with an absolute tolerance, and with a
//! small subspace it can lock wrong or incomplete sets (DEPENDENCIES.md: default max_dim =
//! max(64, 2r) "converged" with 12 wrong modes at r = 50). So this driver (1) asks for r plus
//! a few guard modes (r' = r + max(4, r/8)), with max_dim = max(2r', r' + 32) — on the dragon
//! (41k DOFs) that converges in one Krylov pass for r = 10…100, and is 1.4–2× faster than 3r'
//! because faer's reorthogonalisation costs O(n · max_dim²); (2) scales the tolerance by an
//! estimate of ‖C‖; (3) recomputes every residual ‖Kφ − λMφ‖/‖Kφ‖ and the M-orthonormality
//! itself; (4) counts the eigenvalues below a shift τ in the widest gap above λ_r by a
//! Sturm sequence ([`super::sturm`]) and requires exactly the modes it found; and on any
//! failure retries with a doubled subspace and a 100× tighter tolerance.

use super::{
    ModalError, ModalOptions, SolveInfo, Solver, check_definite, lambda_scale,
    orthonormality_error, residuals, sturm,
};
use crate::fem::{Model, SparseCholesky};
use crate::progress::{Progress, Silent};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::mat::{MatMut, MatRef};
use faer::matrix_free::LinOp;
use faer::matrix_free::eigen::{
    PartialEigenParams, partial_self_adjoint_eigen, partial_self_adjoint_eigen_scratch,
};
use faer::{Col, Mat, Par};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

/// σ = −SHIFT_RATIO · max K_ii/M_i (see the module doc).
const SHIFT_RATIO: f64 = 1e-10;
/// faer's Krylov–Schur floor on the subspace size (its `MIN_DIM` is 32, `max_dim` ≥ 64).
const FAER_MIN_MAX_DIM: usize = 64;
/// Restarts per attempt: generous (a restart costs max_dim − r' solves), but bounded so a
/// stagnating run ends in an honest error rather than hours of work.
const MAX_RESTARTS: usize = 300;
/// Report progress only for solves that take a noticeable time.
const PROGRESS_MIN_DOFS: usize = 10_000;

/// Ends the progress stage when dropped, whichever way the solve returns.
struct StageEnd<'p>(&'p dyn Progress);

impl Drop for StageEnd<'_> {
    fn drop(&mut self) {
        self.0.finish();
    }
}

/// The shift-invert operator C = D (K − σM)⁻¹ D.
struct ShiftInvert<'a, 'p> {
    /// The factor and one reusable RHS buffer (faer's `LinOp::apply` takes `&self`).
    inner: Mutex<(SparseCholesky<'a>, Vec<f64>)>,
    d: Vec<f64>,
    applications: AtomicUsize,
    /// Nanoseconds spent in applications.
    nanos: AtomicU64,
    /// Told of every application (one step each).
    progress: &'p dyn Progress,
}

impl std::fmt::Debug for ShiftInvert<'_, '_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShiftInvert")
            .field("n", &self.d.len())
            .field("applications", &self.applications.load(Ordering::Relaxed))
            .finish_non_exhaustive()
    }
}

impl ShiftInvert<'_, '_> {
    fn apply_into(&self, mut out: MatMut<'_, f64>, rhs: MatRef<'_, f64>) {
        let start = Instant::now();
        let mut guard = self.inner.lock().unwrap_or_else(|e| e.into_inner());
        let (chol, buf) = &mut *guard;
        for j in 0..rhs.ncols() {
            for (i, b) in buf.iter_mut().enumerate() {
                *b = self.d[i] * rhs[(i, j)];
            }
            chol.solve_in_place(buf);
            for (i, &b) in buf.iter().enumerate() {
                out[(i, j)] = self.d[i] * b;
            }
        }
        self.applications.fetch_add(rhs.ncols(), Ordering::Relaxed);
        let nanos = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.nanos.fetch_add(nanos, Ordering::Relaxed);
        self.progress.advance(rhs.ncols() as u64);
    }
}

impl LinOp<f64> for ShiftInvert<'_, '_> {
    fn apply_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        StackReq::EMPTY
    }

    fn nrows(&self) -> usize {
        self.d.len()
    }

    fn ncols(&self) -> usize {
        self.d.len()
    }

    fn apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>, _par: Par, _stack: &mut MemStack) {
        self.apply_into(out, rhs);
    }

    fn conj_apply(
        &self,
        out: MatMut<'_, f64>,
        rhs: MatRef<'_, f64>,
        _par: Par,
        _stack: &mut MemStack,
    ) {
        // Real symmetric: C̄ = C.
        self.apply_into(out, rhs);
    }
}

/// SplitMix64: a reproducible start vector without a runtime RNG dependency.
fn start_vector(n: usize, seed: u64) -> Col<f64> {
    let mut s = seed;
    Col::from_fn(n, |_| {
        s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        // Uniform in [−1, 1): a generic vector has a component along every mode.
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    })
}

/// Guard modes computed beyond r: they give the Sturm check a gap above λ_r and keep the
/// wanted modes away from the edge of the converged set.
fn guard_count(count: usize) -> usize {
    (count / 8).clamp(4, 32)
}

/// The lowest `count` modes by shift-invert Krylov–Schur, verified (module doc).
///
/// # Errors
/// [`ModalError`]: singular or indefinite K, out of memory, no verified convergence.
pub fn lowest_modes(
    model: &Model,
    count: usize,
    opts: &ModalOptions,
    progress: &dyn Progress,
) -> Result<(Vec<f64>, Mat<f64>, SolveInfo), ModalError> {
    let n = model.free_dof_count();
    let nev = (count + guard_count(count)).min(n);
    let scale = lambda_scale(model);
    let shift = -SHIFT_RATIO * scale;

    let mut chol = SparseCholesky::new(model).ok_or(ModalError::OutOfMemory)?;
    let mut values = model.rest_stiffness().val().to_vec();
    for (&slot, &m) in model.diagonal_slots().iter().zip(model.free_mass()) {
        values[slot] -= shift * m;
    }
    let t = Instant::now();
    chol.factorize(model, &values)
        .map_err(|_| ModalError::Indefinite { shift })?;
    let factor_seconds = t.elapsed().as_secs_f64();
    drop(values);

    let progress: &dyn Progress = if n >= PROGRESS_MIN_DOFS {
        progress
    } else {
        &Silent
    };
    // One stage, "modes", counting operator applications (linear solves); over on every exit.
    progress.start("modes", None);
    let _stage = StageEnd(progress);
    let op = ShiftInvert {
        inner: Mutex::new((chol, vec![0.0; n])),
        d: model.free_mass().iter().map(|m| m.sqrt()).collect(),
        applications: AtomicUsize::new(0),
        nanos: AtomicU64::new(0),
        progress,
    };

    // ‖C‖ = μ_max from below by two power steps (‖C²v‖/‖Cv‖ ≤ μ_max): faer's tolerance is
    // absolute, and "converged" must mean small relative to the operator.
    let v0 = start_vector(n, opts.seed);
    let mut cv = Mat::<f64>::zeros(n, 1);
    let mut c2v = Mat::<f64>::zeros(n, 1);
    op.apply_into(cv.as_mut(), v0.as_mat());
    op.apply_into(c2v.as_mut(), cv.as_ref());
    let mu_est = c2v.norm_l2() / cv.norm_l2();
    if !(mu_est.is_finite() && mu_est > 0.0) {
        return Err(ModalError::Indefinite { shift });
    }

    let base_dim = (2 * nev).max(nev + 32);
    let mut rel_tol = (opts.tolerance * 1e-4).max(1e-15);
    let mut last = (0usize, f64::INFINITY, String::from("not started"));
    let mut info = SolveInfo {
        solver: Some(Solver::ShiftInvert),
        shift,
        factor_seconds,
        ..SolveInfo::default()
    };
    for attempt in 0..opts.attempts {
        let max_dim = (base_dim << attempt).max(FAER_MIN_MAX_DIM);
        if max_dim >= n {
            // faer's Krylov–Schur needs a subspace strictly smaller than the problem; at that
            // point a dense solve is the right tool (compute() routes such cases there).
            last.2 = format!("subspace {max_dim} would reach the problem size {n}");
            break;
        }
        info.attempts = attempt + 1;
        info.max_dim = max_dim;
        op.progress
            .message(&format!("{n} DOFs, r = {count}, attempt {}", attempt + 1));
        let params = PartialEigenParams {
            max_dim,
            max_restarts: MAX_RESTARTS,
            ..PartialEigenParams::default()
        };
        let par = Par::Seq;
        let mut mem = MemBuffer::try_new(partial_self_adjoint_eigen_scratch(&op, nev, par, params))
            .map_err(|_| ModalError::OutOfMemory)?;
        let mut y = Mat::<f64>::zeros(n, nev);
        let mut mu = vec![0.0; nev];
        let got = partial_self_adjoint_eigen(
            y.as_mut(),
            &mut mu,
            &op,
            v0.as_ref(),
            rel_tol * mu_est,
            par,
            MemStack::new(&mut mem),
            params,
        )
        .n_converged_eigen
        .min(nev);
        drop(mem);
        rel_tol = (rel_tol * 1e-2).max(1e-15);

        // μ > 0 for SPD C; a non-positive or non-finite Ritz value is not a mode of it.
        let mut order: Vec<usize> = (0..got)
            .filter(|&j| mu[j].is_finite() && mu[j] > 0.0)
            .collect();
        order.sort_by(|&a, &b| mu[b].total_cmp(&mu[a]));
        let lambdas: Vec<f64> = order.iter().map(|&j| shift + 1.0 / mu[j]).collect();
        if let Some(&l0) = lambdas.first() {
            check_definite(l0, scale)?;
        }
        if lambdas.len() < count {
            last = (
                lambdas.len(),
                f64::INFINITY,
                format!("faer locked only {got} of {nev} pairs"),
            );
            continue;
        }
        let d = &op.d;
        let phi = Mat::from_fn(n, lambdas.len(), |i, k| y[(i, order[k])] / d[i]);
        let res = residuals(model, &lambdas, &phi);
        let good = res[..count]
            .iter()
            .filter(|&&r| r <= opts.tolerance)
            .count();
        let worst = res[..count].iter().copied().fold(0.0, f64::max);
        if good < count {
            last = (good, worst, "residual above tolerance".into());
            continue;
        }
        let orth = orthonormality_error(model, &phi);
        if orth.is_nan() || orth > opts.tolerance.sqrt() {
            last = (good, worst, format!("M-orthonormality error {orth:.3e}"));
            continue;
        }
        // Completeness: count the eigenvalues below τ in the widest relative gap among the
        // converged guard modes (whose residuals must be decent for τ to be placed right).
        let trusted = count
            + res[count..]
                .iter()
                .take_while(|&&r| r <= opts.tolerance.sqrt())
                .count();
        if trusted > count {
            let b = (count..trusted)
                .max_by(|&a, &b| {
                    let ga = (lambdas[a] - lambdas[a - 1]) / lambdas[a];
                    let gb = (lambdas[b] - lambdas[b - 1]) / lambdas[b];
                    ga.total_cmp(&gb)
                })
                .unwrap_or(count);
            let tau = 0.5 * (lambdas[b - 1] + lambdas[b]);
            let t = Instant::now();
            let counted = sturm::count_below(model, tau);
            info.sturm_seconds += t.elapsed().as_secs_f64();
            if let Some(below) = counted {
                info.sturm = Some((below, tau));
                if below != b {
                    last = (
                        good,
                        worst,
                        format!("Sturm count {below} eigenvalues below {tau:.6e}, found {b}"),
                    );
                    continue;
                }
            }
        }
        info.operator_applications = op.applications.load(Ordering::Relaxed);
        info.solve_seconds = op.nanos.load(Ordering::Relaxed) as f64 * 1e-9;
        let keep = Mat::from_fn(n, count, |i, j| phi[(i, j)]);
        let mut lambdas = lambdas;
        lambdas.truncate(count);
        return Ok((lambdas, keep, info));
    }
    Err(ModalError::NotConverged {
        attempts: info.attempts,
        converged: last.0,
        requested: count,
        max_residual: last.1,
        detail: last.2,
    })
}
