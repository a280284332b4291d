//! Value checks of [`crate::Model::from_bytes`]:
//! signs, finiteness, index ranges and the stencil's CSR structure.

use super::Section;
use crate::kernels::Row;
use crate::{LoadError, Real};

/// Largest |ũ| component the bound check lets through; half of f32::MAX leaves room for the
/// round-off of the r-term sums.
pub(crate) const OUTPUT_LIMIT: Real = Real::MAX * 0.5;

pub(crate) fn check_non_negative(xs: &[Real], section: Section) -> Result<(), LoadError> {
    if xs.iter().any(|&x| x < 0.0) {
        Err(LoadError::Negative(section))
    } else {
        Ok(())
    }
}

/// Every value finite.
pub(crate) fn check_finite(xs: &[Real], section: Section) -> Result<(), LoadError> {
    if xs.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(LoadError::NonFinite(section))
    }
}

/// Every index `< bound`.
pub(crate) fn check_indices(xs: &[u32], bound: usize, section: Section) -> Result<(), LoadError> {
    if xs
        .iter()
        .all(|&v| usize::try_from(v).is_ok_and(|v| v < bound))
    {
        Ok(())
    } else {
        Err(LoadError::IndexOutOfRange(section))
    }
}

/// max over Φ rows (r entries each) of Σ_j |Φ_row,j|, Φ decoded (with `scales` the per-mode
/// scales of `i16` rows, else empty): |ũ component| ≤ this · max_j |q_j|. Not finite if a
/// row's absolute sum overflows, which could make Φ q overflow for a finite q.
pub(crate) fn row_bound<R: Row>(mode_rows: &[R], r: usize, scales: &[Real]) -> Real {
    let mut bound: Real = 0.0;
    for row in mode_rows.chunks_exact(r.max(1)) {
        let sum = if scales.is_empty() {
            row.iter().map(|x| x.widen().abs()).sum()
        } else {
            row.iter()
                .zip(scales)
                .map(|(x, s)| x.widen().abs() * s)
                .sum()
        };
        bound = bound.max(sum);
    }
    bound
}

pub(crate) fn validate_stencil(
    offsets: &[u32],
    neighbours: &[u32],
    entries: usize,
) -> Result<(), LoadError> {
    if offsets.first() != Some(&0) || offsets.last().map(|&x| x as usize) != Some(entries) {
        return Err(LoadError::BadStencil);
    }
    for (i, pair) in offsets.windows(2).enumerate() {
        let (lo, hi) = (pair[0] as usize, pair[1] as usize);
        if hi < lo {
            return Err(LoadError::BadStencil);
        }
        let row = neighbours.get(lo..hi).ok_or(LoadError::BadStencil)?;
        if row.iter().any(|&k| k as usize == i) {
            return Err(LoadError::BadStencil);
        }
    }
    Ok(())
}
