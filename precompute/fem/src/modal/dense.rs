//! Dense reference solver: with D = √M (lumped, so diagonal), K φ = λ M φ is the standard
//! symmetric problem A y = λ y, A = D⁻¹ K D⁻¹, y = D φ; faer's dense self-adjoint
//! eigensolver returns every eigenpair, ascending and orthonormal, so φ = D⁻¹ y is
//! M-orthonormal. O(n³) time and O(n²) memory: for small meshes, for "every mode", and as the
//! test reference for the shift-invert path.

use super::{ModalError, check_definite, lambda_scale};
use crate::fem::Model;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors, SelfAdjointEvdParams};
use faer::{Mat, Par};

const RECURSION: usize = usize::MAX;

/// The lowest `count` eigenpairs (λ ascending, Φ free DOFs × count) by a dense solve.
///
/// # Errors
/// [`ModalError::DenseFailed`] if faer's eigensolver fails, [`ModalError::NotPositiveDefinite`]
/// if the lowest eigenvalue is not clearly positive.
pub fn lowest_modes(model: &Model, count: usize) -> Result<(Vec<f64>, Mat<f64>), ModalError> {
    let n = model.free_dof_count();
    assert!(count >= 1 && count <= n);
    let dinv: Vec<f64> = model.free_mass().iter().map(|m| m.sqrt().recip()).collect();
    let k = model.rest_stiffness();
    let (sym, val) = k.parts();
    let mut a = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        let slots = sym.col_ptr()[j]..sym.col_ptr()[j + 1];
        for (&i, &v) in sym.row_idx()[slots.clone()].iter().zip(&val[slots]) {
            a[(i, j)] = dinv[i] * v * dinv[j];
        }
    }
    let mut s = faer::Col::<f64>::zeros(n);
    let mut u = Mat::<f64>::zeros(n, n);
    let params = SelfAdjointEvdParams {
        recursion_threshold: RECURSION,
        ..faer::Auto::<f64>::auto()
    };
    let par = Par::Seq;
    let mut mem = MemBuffer::try_new(evd::self_adjoint_evd_scratch::<f64>(
        n,
        ComputeEigenvectors::Yes,
        par,
        params.into(),
    ))
    .map_err(|_| ModalError::OutOfMemory)?;
    evd::self_adjoint_evd(
        a.as_ref(),
        s.as_diagonal_mut(),
        Some(u.as_mut()),
        par,
        MemStack::new(&mut mem),
        params.into(),
    )
    .map_err(|_| ModalError::DenseFailed)?;
    let lambdas: Vec<f64> = (0..count).map(|j| s[j]).collect();
    check_definite(lambdas[0], lambda_scale(model))?;
    let phi = Mat::from_fn(n, count, |i, j| dinv[i] * u[(i, j)]);
    Ok((lambdas, phi))
}
