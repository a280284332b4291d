//! Sturm-sequence count: the number of eigenvalues of K φ = λ M φ below τ equals the number
//! of negative pivots of an LDLᵀ factorisation of K − τM (Sylvester's law of inertia: the
//! congruence K − τM = L D Lᵀ preserves inertia, and K − τM has one negative direction per
//! λ < τ). This is the classical completeness check of shift-invert Lanczos codes (Ericsson &
//! Ruhe 1980; Grimes, Lewis & Simon 1994): residuals prove each returned pair is an
//! eigenpair, the count proves none was skipped — the failure a Krylov method can hide behind
//! "converged" (DEPENDENCIES.md), most easily on a nearly degenerate pair.
//!
//! faer's sparse LDLᵀ does not pivot. For τ in a spectral gap near the bottom of the spectrum
//! this is the standard practice; a pivot that is exactly zero makes the count unavailable
//! (`None`), never wrong silently — the caller then moves τ.

use crate::fem::Model;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::SymbolicCholeskyRaw;
use faer::sparse::linalg::cholesky::supernodal::SupernodalLdltRef;
use faer::{Par, Side};

/// Number of generalized eigenvalues of (K0, M) strictly below `tau`, or `None` if the
/// factorisation could not be done (zero pivot, out of memory).
pub fn count_below(model: &Model, tau: f64) -> Option<usize> {
    if !tau.is_finite() {
        return None;
    }
    let symbolic = model.symbolic_cholesky()?;
    let mut values = model.rest_stiffness().val().to_vec();
    for (&slot, &m) in model.diagonal_slots().iter().zip(model.free_mass()) {
        values[slot] -= tau * m;
    }
    let par = if model.free_dof_count() < 20_000 {
        Par::Seq
    } else {
        Par::rayon(0)
    };
    let mut mem =
        MemBuffer::try_new(symbolic.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()))
            .ok()?;
    let mut l_values = vec![0.0; symbolic.len_val()];
    symbolic
        .factorize_numeric_ldlt(
            &mut l_values,
            model.matrix_view(&values),
            Side::Lower,
            LdltRegularization::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .ok()?;
    let mut negative = 0usize;
    let mut seen = 0usize;
    let mut tally = |d: f64| -> Option<()> {
        if !d.is_finite() || d == 0.0 {
            return None;
        }
        negative += usize::from(d < 0.0);
        seen += 1;
        Some(())
    };
    match symbolic.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
            // Column j of the simplicial factor holds D_jj in its diagonal slot (row j).
            let f = s.factor();
            let (cp, ri) = (f.col_ptr(), f.row_idx());
            for j in 0..s.ncols() {
                let p = (cp[j]..cp[j + 1]).find(|&p| ri[p] == j)?;
                tally(l_values[p])?;
            }
        }
        SymbolicCholeskyRaw::Supernodal(s) => {
            // Each supernode's block is column-major with D on the diagonal of its top square.
            let l = SupernodalLdltRef::new(s, &l_values);
            for si in 0..s.n_supernodes() {
                let block = l.supernode(si).val();
                for j in 0..block.ncols() {
                    tally(block[(j, j)])?;
                }
            }
        }
    }
    (seen == model.free_dof_count()).then_some(negative)
}
