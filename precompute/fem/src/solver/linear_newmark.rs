//! The paper's runtime, as a baseline: full-space linear Newmark (β = ¼, γ = ½) on
//! M ü + C u̇ + K u = f with C = αM + βK, the effective matrix S = K + (2/h) C + (4/h²) M
//! factorized once, so each step is one right-hand side, one Cholesky solve and the update.

use crate::fem::{Model, SparseCholesky};

/// Why the baseline could not be set up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum LinearNewmarkError {
    /// The sparsity pattern could not be factorized symbolically.
    #[error("symbolic factorization failed")]
    Symbolic,
    /// S is not positive definite (an unanchored body with α = 0 and h → ∞, say).
    #[error("the Newmark matrix is not positive definite")]
    NotPositiveDefinite,
}

/// A pre-factorized full-space linear Newmark integrator over the model's free DOFs.
#[derive(Debug)]
pub struct LinearNewmark<'m> {
    model: &'m Model,
    chol: SparseCholesky<'m>,
    alpha: f64,
    beta: f64,
    h: f64,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    rhs: Vec<f64>,
    tmp: Vec<f64>,
    ku: Vec<f64>,
}

impl<'m> LinearNewmark<'m> {
    /// Factorizes S for step `h` and Rayleigh damping (α, β), starting at rest.
    ///
    /// # Errors
    /// [`LinearNewmarkError`] if S cannot be factorized.
    pub fn new(
        model: &'m Model,
        alpha: f64,
        beta: f64,
        h: f64,
    ) -> Result<Self, LinearNewmarkError> {
        let mut chol = SparseCholesky::new(model).ok_or(LinearNewmarkError::Symbolic)?;
        let mut values: Vec<f64> = model
            .rest_stiffness()
            .val()
            .iter()
            .map(|k| k * (1.0 + 2.0 * beta / h))
            .collect();
        for (&slot, &m) in model.diagonal_slots().iter().zip(model.free_mass()) {
            values[slot] += (4.0 / (h * h) + 2.0 * alpha / h) * m;
        }
        chol.factorize(model, &values)
            .map_err(|_| LinearNewmarkError::NotPositiveDefinite)?;
        let n = model.free_dof_count();
        Ok(Self {
            model,
            chol,
            alpha,
            beta,
            h,
            u: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
            rhs: vec![0.0; n],
            tmp: vec![0.0; n],
            ku: vec![0.0; n],
        })
    }

    /// One step under the free-DOF load `f` at the end of the step.
    ///
    /// # Panics
    /// If `f` is not one entry per free DOF.
    pub fn step(&mut self, f: &[f64]) {
        assert_eq!(f.len(), self.u.len(), "one load entry per free DOF");
        let (h, m) = (self.h, self.model.free_mass());
        // rhs = f + M(4/h² u + 4/h v + a) + C(2/h u + v), C = αM + βK.
        for i in 0..self.u.len() {
            self.tmp[i] = 2.0 / h * self.u[i] + self.v[i];
        }
        self.model.rest_stiffness_mul(&self.tmp, &mut self.ku);
        for i in 0..self.u.len() {
            self.rhs[i] = f[i]
                + m[i] * (4.0 / (h * h) * self.u[i] + 4.0 / h * self.v[i] + self.a[i])
                + self.alpha * m[i] * self.tmp[i]
                + self.beta * self.ku[i];
        }
        self.chol.solve_in_place(&mut self.rhs);
        for i in 0..self.u.len() {
            let a1 = 4.0 / (h * h) * (self.rhs[i] - self.u[i]) - 4.0 / h * self.v[i] - self.a[i];
            self.v[i] += 0.5 * h * (self.a[i] + a1);
            self.a[i] = a1;
            self.u[i] = self.rhs[i];
        }
    }

    /// The free-DOF displacement after the last step.
    pub fn displacement(&self) -> &[f64] {
        &self.u
    }

    /// Non-zeros of the Cholesky factor.
    pub fn factor_nnz(&self) -> usize {
        self.chol.factor_nnz()
    }
}
