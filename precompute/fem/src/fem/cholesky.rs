//! Sparse Cholesky K = L Lᵀ of a matrix in the model's stiffness pattern, with the symbolic
//! analysis (AMD ordering, elimination tree, supernodes) done once per [`Model`] and the
//! numeric buffers (L's values, faer's scratch) kept between factorisations: a Newton
//! iteration then allocates nothing, which matters at a few milliseconds per iteration.

use super::Model;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::mat::MatMut;
use faer::sparse::linalg::cholesky::{LltRef, SymbolicCholesky};
use faer::{Conj, Par, Side};

/// Not positive definite (or faer could not allocate).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("matrix is not numerically positive definite")]
pub struct NotPositiveDefinite;

/// Reusable numeric Cholesky factor over a model's free DOFs.
pub struct SparseCholesky<'a> {
    symbolic: &'a SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    mem: MemBuffer,
    par: Par,
    factored: bool,
}

impl std::fmt::Debug for SparseCholesky<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseCholesky")
            .field("n", &self.symbolic.nrows())
            .field("l_nnz", &self.l_values.len())
            .field("par", &self.par)
            .field("factored", &self.factored)
            .finish_non_exhaustive()
    }
}

impl<'a> SparseCholesky<'a> {
    /// Buffers for `model`'s pattern; `None` if the symbolic analysis failed (out of memory).
    /// Sequential below 20k DOFs, where faer's parallel kernels cost more than they save.
    pub fn new(model: &'a Model) -> Option<Self> {
        let par = if model.free_dof_count() < 20_000 {
            Par::Seq
        } else {
            Par::rayon(0)
        };
        Self::with_parallelism(model, par)
    }

    /// As [`SparseCholesky::new`] with an explicit faer parallelism.
    pub fn with_parallelism(model: &'a Model, par: Par) -> Option<Self> {
        let symbolic = model.symbolic_cholesky()?;
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, par),
        ]);
        Some(Self {
            symbolic,
            l_values: vec![0.0; symbolic.len_val()],
            mem: MemBuffer::try_new(req).ok()?,
            par,
            factored: false,
        })
    }

    /// Stored entries of L (fill-in included).
    pub fn factor_nnz(&self) -> usize {
        self.l_values.len()
    }

    /// Factor the matrix whose values (in the model's pattern; the lower triangle is read)
    /// are `values`.
    ///
    /// # Errors
    /// [`NotPositiveDefinite`] if a pivot is not positive; the factor is then unusable until
    /// the next successful call.
    pub fn factorize(&mut self, model: &Model, values: &[f64]) -> Result<(), NotPositiveDefinite> {
        self.factored = false;
        self.symbolic
            .factorize_numeric_llt(
                &mut self.l_values,
                model.matrix_view(values),
                Side::Lower,
                LltRegularization::default(),
                self.par,
                MemStack::new(&mut self.mem),
                Default::default(),
            )
            .map_err(|_| NotPositiveDefinite)?;
        self.factored = true;
        Ok(())
    }

    /// x ← K⁻¹ x with the last successful factorisation.
    ///
    /// # Panics
    /// If no factorisation has succeeded since the last failure, or `x` has the wrong length.
    pub fn solve_in_place(&mut self, x: &mut [f64]) {
        assert!(self.factored, "solve without a successful factorisation");
        let n = x.len();
        LltRef::new(self.symbolic, &self.l_values).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(x, n, 1),
            self.par,
            MemStack::new(&mut self.mem),
        );
    }
}
