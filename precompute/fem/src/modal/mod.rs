//! Linear modal analysis: the lowest r generalized eigenpairs of the rest stiffness,
//!
//! K φ = λ M φ,   ΦᵀMΦ = I,   ΦᵀKΦ = Λ = diag(ω₁², …, ω_r²),
//!
//! over the free DOFs (anchors removed), with K = K0 the linear stiffness at rest and M the
//! lumped (diagonal) mass. This is the reduced basis of paper §6 / ARCHITECTURE.md step 4 (linear
//! modal analysis as in Pentland & Williams 1989 and Barbič & James 2005); ω = √λ and the
//! natural frequency is f = ω / 2π.
//!
//! Because M is diagonal, D = √M turns the generalized problem into a standard symmetric one
//! without any factorisation of M: with y = D φ,
//!
//! (D⁻¹ K D⁻¹) y = λ y,   and for shift-invert   C y = μ y,  C = D (K − σM)⁻¹ D,  λ = σ + 1/μ.
//!
//! Two solvers ([`Solver`]):
//! - [`Solver::Dense`] ([`dense`]): faer's dense symmetric eigensolver on D⁻¹ K D⁻¹. O(n³),
//!   used for small problems (and when r is a large fraction of the free DOFs — "every mode
//!   of a small mesh"), and as the test reference.
//! - [`Solver::ShiftInvert`] ([`krylov`]): faer's sparse Cholesky of K − σM (σ a tiny negative
//!   shift, see [`krylov`]), then faer's matrix-free Krylov–Schur
//!   (`matrix_free::eigen::partial_self_adjoint_eigen`) on C, whose largest eigenvalues μ
//!   are the smallest λ. Every returned pair is verified here, not trusted: the relative
//!   residual ‖Kφ − λMφ‖/‖Kφ‖ of every mode, the M-orthonormality, and a Sturm-sequence
//!   count ([`sturm`]: the inertia of K − τM for a τ just above λ_r) proving no mode below
//!   λ_r was skipped. If any check fails the solve is repeated with a larger Krylov subspace;
//!   if it still fails, the error says so ([`ModalError::NotConverged`]).

pub mod dense;
pub mod krylov;
pub mod sturm;
#[cfg(test)]
mod tests;

use crate::fem::Model;
use crate::progress::{Progress, Silent};
use faer::Mat;
use std::f64::consts::PI;

/// Which eigensolver [`compute`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Solver {
    /// Dense for at most [`ModalOptions::dense_limit`] free DOFs or when more than a quarter
    /// of all modes is asked for; shift-invert Krylov–Schur otherwise.
    #[default]
    Auto,
    /// Dense symmetric eigensolve of D⁻¹ K D⁻¹ (O(n³) time, O(n²) memory).
    Dense,
    /// Shift-invert Krylov–Schur on the sparse Cholesky factor.
    ShiftInvert,
}

/// Tuning for [`compute`].
#[derive(Debug, Clone)]
pub struct ModalOptions {
    /// Largest accepted relative residual ‖Kφ − λMφ‖/‖Kφ‖ of any mode (default 1e-8).
    pub tolerance: f64,
    /// Solver choice (default [`Solver::Auto`]).
    pub solver: Solver,
    /// [`Solver::Auto`] solves densely up to this many free DOFs (default 1500).
    pub dense_limit: usize,
    /// Largest free-DOF count [`Solver::Dense`] accepts (its n² matrix; default 12 000 ≈
    /// 1.2 GB).
    pub dense_max: usize,
    /// Krylov–Schur attempts, each with a larger subspace, before giving up (default 3).
    pub attempts: usize,
    /// Seed of the Krylov start vector (default fixed, so results are reproducible).
    pub seed: u64,
}

impl Default for ModalOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-8,
            solver: Solver::Auto,
            dense_limit: 1500,
            dense_max: 12_000,
            attempts: 3,
            seed: 0x5eed_d0d0,
        }
    }
}

/// Why [`compute`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModalError {
    /// r = 0.
    #[error("the number of modes must be at least 1")]
    ZeroCount,
    /// r > free DOFs.
    #[error("asked for {requested} modes but the model has only {free} free DOFs")]
    TooManyModes {
        /// r.
        requested: usize,
        /// Free DOFs.
        free: usize,
    },
    /// The dense solver was forced on a problem too large for it.
    #[error("dense eigensolve of {free} free DOFs exceeds the limit of {limit}")]
    TooLargeForDense {
        /// Free DOFs.
        free: usize,
        /// [`ModalOptions::dense_max`].
        limit: usize,
    },
    /// Bad [`ModalOptions`] (tolerance not in (0, 1), zero attempts).
    #[error("invalid modal options: {0}")]
    InvalidOptions(&'static str),
    /// K is singular or indefinite: not enough anchors to remove the rigid-body motions (or a
    /// broken material). `lambda` is the offending eigenvalue (≈ 0 for a rigid mode), `scale`
    /// the largest diagonal K_ii/M_i it is compared with.
    #[error(
        "stiffness is not positive definite (eigenvalue {lambda:.3e} vs scale {scale:.3e}): \
         anchor enough DOFs to remove every rigid-body motion"
    )]
    NotPositiveDefinite {
        /// The smallest eigenvalue found.
        lambda: f64,
        /// max K_ii / M_i.
        scale: f64,
    },
    /// The Cholesky factorisation of K − σM failed at the (tiny negative) shift σ: K has a
    /// clearly negative eigenvalue (an indefinite material tangent), not just a rigid mode.
    #[error("K − σM is not positive definite at σ = {shift:.3e}: the stiffness is indefinite")]
    Indefinite {
        /// σ.
        shift: f64,
    },
    /// The sparse symbolic analysis or a buffer could not be allocated.
    #[error("out of memory in the sparse factorisation")]
    OutOfMemory,
    /// The dense eigensolver did not converge.
    #[error("the dense eigensolver did not converge")]
    DenseFailed,
    /// The iterative solver did not deliver verified modes after every attempt.
    #[error(
        "eigensolve did not converge after {attempts} attempts: {converged} of {requested} \
         modes converged, max residual {max_residual:.3e}, {detail}"
    )]
    NotConverged {
        /// Attempts made.
        attempts: usize,
        /// Modes that passed on the last attempt.
        converged: usize,
        /// r.
        requested: usize,
        /// Largest relative residual on the last attempt (∞ if none).
        max_residual: f64,
        /// What failed last.
        detail: String,
    },
}

/// How a [`Modes`] was computed, for reports.
#[derive(Debug, Clone, Default)]
pub struct SolveInfo {
    /// The solver that produced the result.
    pub solver: Option<Solver>,
    /// Krylov–Schur attempts (0 for dense).
    pub attempts: usize,
    /// Largest Krylov subspace used (0 for dense).
    pub max_dim: usize,
    /// Applications of the shift-invert operator (sparse triangular solve pairs).
    pub operator_applications: usize,
    /// The shift σ of the factored K − σM (0 for dense).
    pub shift: f64,
    /// Eigenvalues below the Sturm-check shift τ counted from the inertia of K − τM, and τ;
    /// `None` for dense (exact by construction) or when the check could not run.
    pub sturm: Option<(usize, f64)>,
    /// Wall seconds in the numeric Cholesky factorisation of K − σM.
    pub factor_seconds: f64,
    /// Wall seconds inside operator applications (the triangular solves).
    pub solve_seconds: f64,
    /// Wall seconds in the Sturm-count LDLᵀ factorisations.
    pub sturm_seconds: f64,
    /// Wall seconds of the whole eigensolve, verification included.
    pub total_seconds: f64,
}

/// The lowest r modes: eigenvalues λ = ω² ascending, and M-orthonormal vectors over the free
/// DOFs.
#[derive(Debug, Clone)]
pub struct Modes {
    /// λ₁ ≤ … ≤ λ_r, in (rad/s)².
    pub eigenvalues: Vec<f64>,
    /// Φ, free DOFs × r, column j is mode j (M-orthonormal, ΦᵀMΦ = I). The sign of each
    /// column is fixed so that its largest-magnitude entry is positive (reproducible output).
    pub vectors: Mat<f64>,
    /// How it was solved.
    pub info: SolveInfo,
    free_dofs: Vec<usize>,
    dof_count: usize,
    residuals: Vec<f64>,
    orthonormality_error: f64,
}

impl Modes {
    /// r.
    pub fn count(&self) -> usize {
        self.eigenvalues.len()
    }

    /// Natural frequencies f = √λ / 2π in Hz, ascending.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues
            .iter()
            .map(|&l| l.max(0.0).sqrt() / (2.0 * PI))
            .collect()
    }

    /// Angular frequencies ω = √λ in rad/s, ascending.
    pub fn angular_frequencies(&self) -> Vec<f64> {
        self.eigenvalues
            .iter()
            .map(|&l| l.max(0.0).sqrt())
            .collect()
    }

    /// Mode j over the free DOFs.
    ///
    /// # Panics
    /// If j ≥ r.
    pub fn mode(&self, j: usize) -> &[f64] {
        self.vectors.col_as_slice(j)
    }

    /// Mode j as a full 3N vector (anchored entries zero).
    ///
    /// # Panics
    /// If j ≥ r.
    pub fn expand(&self, j: usize) -> Vec<f64> {
        let mut full = vec![0.0; self.dof_count];
        self.expand_into(j, &mut full);
        full
    }

    /// Write mode j into the full 3N vector `full`, zeroing the anchored entries.
    ///
    /// # Panics
    /// If j ≥ r or `full` is not 3N long.
    pub fn expand_into(&self, j: usize, full: &mut [f64]) {
        assert_eq!(
            full.len(),
            self.dof_count,
            "full vector must have 3N entries"
        );
        full.fill(0.0);
        for (&d, &v) in self.free_dofs.iter().zip(self.mode(j)) {
            full[d] = v;
        }
    }

    /// Relative residual ‖Kφ_j − λ_j Mφ_j‖ / ‖Kφ_j‖ of each mode.
    pub fn residuals(&self) -> &[f64] {
        &self.residuals
    }

    /// max_j ‖Kφ_j − λ_j Mφ_j‖ / ‖Kφ_j‖.
    pub fn max_residual(&self) -> f64 {
        self.residuals.iter().copied().fold(0.0, f64::max)
    }

    /// max |ΦᵀMΦ − I| (entrywise).
    pub fn orthonormality_error(&self) -> f64 {
        self.orthonormality_error
    }
}

/// The lowest `count` modes of `model`'s rest stiffness against its lumped mass.
///
/// # Errors
/// [`ModalError`]: `count` 0 or above the free DOFs, bad options, K not positive definite
/// (too few anchors), out of memory, or no verified convergence.
pub fn compute(model: &Model, count: usize, opts: &ModalOptions) -> Result<Modes, ModalError> {
    compute_with_progress(model, count, opts, &Silent)
}

/// [`compute`], reporting the Krylov–Schur solve of a large model (10 000 free DOFs or more)
/// to `progress` as one stage, `"modes"`, of unknown length: one step per linear solve, the
/// attempt in the message. Small and dense solves report nothing.
///
/// # Errors
/// As [`compute`].
pub fn compute_with_progress(
    model: &Model,
    count: usize,
    opts: &ModalOptions,
    progress: &dyn Progress,
) -> Result<Modes, ModalError> {
    let start = std::time::Instant::now();
    let n = model.free_dof_count();
    if count == 0 {
        return Err(ModalError::ZeroCount);
    }
    if count > n {
        return Err(ModalError::TooManyModes {
            requested: count,
            free: n,
        });
    }
    if !(opts.tolerance > 0.0 && opts.tolerance < 1.0) {
        return Err(ModalError::InvalidOptions("tolerance must be in (0, 1)"));
    }
    if opts.attempts == 0 {
        return Err(ModalError::InvalidOptions("attempts must be at least 1"));
    }
    let solver = match opts.solver {
        Solver::Auto => {
            // Krylov–Schur needs a subspace of ≈ 3r + guard modes strictly smaller than n, and
            // loses to the dense O(n³) solve long before r approaches n anyway.
            if n <= opts.dense_limit || (4 * count > n && n <= opts.dense_max) {
                Solver::Dense
            } else {
                Solver::ShiftInvert
            }
        }
        s => s,
    };
    let (eigenvalues, vectors, info) = match solver {
        Solver::Dense => {
            if n > opts.dense_max {
                return Err(ModalError::TooLargeForDense {
                    free: n,
                    limit: opts.dense_max,
                });
            }
            let (l, v) = dense::lowest_modes(model, count)?;
            let info = SolveInfo {
                solver: Some(Solver::Dense),
                ..SolveInfo::default()
            };
            (l, v, info)
        }
        _ => krylov::lowest_modes(model, count, opts, progress)?,
    };
    let mut modes = Modes {
        eigenvalues,
        vectors,
        info,
        free_dofs: model.free_dofs().to_vec(),
        dof_count: model.dof_count(),
        residuals: Vec::new(),
        orthonormality_error: 0.0,
    };
    normalize_signs(&mut modes.vectors);
    modes.residuals = residuals(model, &modes.eigenvalues, &modes.vectors);
    modes.orthonormality_error = orthonormality_error(model, &modes.vectors);
    modes.info.total_seconds = start.elapsed().as_secs_f64();
    // The dense path is exact to round-off; the iterative path already verified these, so a
    // failure here is a genuine loss of accuracy (e.g. an ill-conditioned K): report it.
    let worst = modes.max_residual();
    // (Both measures map NaN to ∞, so plain comparisons are safe.)
    if worst > opts.tolerance || modes.orthonormality_error > opts.tolerance.sqrt() {
        return Err(ModalError::NotConverged {
            attempts: modes.info.attempts,
            converged: modes
                .residuals
                .iter()
                .filter(|&&r| r <= opts.tolerance)
                .count(),
            requested: count,
            max_residual: worst,
            detail: format!(
                "final check failed (orthonormality error {:.3e})",
                modes.orthonormality_error
            ),
        });
    }
    Ok(modes)
}

/// Largest K_ii / M_i: an upper bound of order λ_max (Gershgorin-like), the scale against
/// which "λ ≈ 0" (a rigid-body mode) is judged.
pub(crate) fn lambda_scale(model: &Model) -> f64 {
    let k = model.rest_stiffness();
    let vals = k.val();
    model
        .diagonal_slots()
        .iter()
        .zip(model.free_mass())
        .map(|(&s, &m)| vals[s] / m)
        .fold(0.0, f64::max)
}

/// Relative eigenvalue below which a mode counts as rigid (K singular). Round-off puts a
/// rigid mode of a floating K near 1e-14 λ_max; the softest real mode of any sane mesh is far
/// above 1e-11 λ_max (that would be a condition number of 10¹¹).
pub(crate) const SINGULAR_RATIO: f64 = 1e-11;

/// Reject a spectrum whose lowest eigenvalue is not clearly positive.
pub(crate) fn check_definite(lambda_min: f64, scale: f64) -> Result<(), ModalError> {
    if lambda_min > SINGULAR_RATIO * scale && lambda_min.is_finite() {
        Ok(())
    } else {
        Err(ModalError::NotPositiveDefinite {
            lambda: lambda_min,
            scale,
        })
    }
}

/// Relative residual ‖Kφ − λMφ‖/‖Kφ‖ of each column.
pub fn residuals(model: &Model, eigenvalues: &[f64], vectors: &Mat<f64>) -> Vec<f64> {
    let n = model.free_dof_count();
    assert_eq!(vectors.nrows(), n);
    assert_eq!(vectors.ncols(), eigenvalues.len());
    let m = model.free_mass();
    let mut kphi = vec![0.0; n];
    eigenvalues
        .iter()
        .enumerate()
        .map(|(j, &lambda)| {
            let phi = vectors.col_as_slice(j);
            model.rest_stiffness_mul(phi, &mut kphi);
            let (mut num, mut den) = (0.0, 0.0);
            for ((&k, &p), &mi) in kphi.iter().zip(phi).zip(m) {
                let r = k - lambda * mi * p;
                num += r * r;
                den += k * k;
            }
            let rel = (num / den).sqrt();
            // A zero vector (or NaN) must not pass as converged.
            if rel.is_finite() { rel } else { f64::INFINITY }
        })
        .collect()
}

/// max |ΦᵀMΦ − I| entrywise.
pub fn orthonormality_error(model: &Model, vectors: &Mat<f64>) -> f64 {
    let d: Vec<f64> = model.free_mass().iter().map(|m| m.sqrt()).collect();
    let y = Mat::from_fn(vectors.nrows(), vectors.ncols(), |i, j| {
        d[i] * vectors[(i, j)]
    });
    let g = y.transpose() * &y;
    let mut err = 0.0f64;
    for j in 0..g.ncols() {
        for i in 0..g.nrows() {
            let e = (g[(i, j)] - if i == j { 1.0 } else { 0.0 }).abs();
            err = if e.is_finite() {
                err.max(e)
            } else {
                f64::INFINITY
            };
        }
    }
    err
}

/// Flip each column so its largest-magnitude entry is positive.
fn normalize_signs(v: &mut Mat<f64>) {
    for j in 0..v.ncols() {
        let col = v.col_as_slice(j);
        let big = col
            .iter()
            .copied()
            .fold(0.0f64, |a, x| if x.abs() > a.abs() { x } else { a });
        if big < 0.0 {
            for x in v.col_as_slice_mut(j) {
                *x = -*x;
            }
        }
    }
}
