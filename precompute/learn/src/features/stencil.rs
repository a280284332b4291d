//! The least-squares gradient stencil of paper eq. 6, over each node's 1-ring.
//!
//! For node i with neighbours k (the 1-ring), let d_k = x̄_k − x̄_i and P_i = (d_k)_k, 3 × n_i.
//! The gradient G_i minimising `Σ_k |G d_k − (ũ_k − ũ_i)|²` is
//! `G_i = Σ_k (ũ_k − ũ_i) w_kᵀ` with `w_k = (P_i P_iᵀ)⁻¹ d_k` — exact for every linear field,
//! which is why rigid rotations give exactly their axis-angle vector at run time. The weights
//! depend on the rest shape only, so they are computed once on the host (the asset stores them)
//! and the runtime never sees P_i. `P_i P_iᵀ` is singular when the neighbours are coplanar;
//! such a node is an error rather than a silently wrong rotation.

use nalgebra::{Matrix3, Vector3};

/// The least-squares gradient stencil, CSR: node i's neighbours are
/// `neighbours[offsets[i]..offsets[i + 1]]`, with one weight 3-vector each, such that
/// `G_i = Σ_k (ũ_k − ũ_i) w_ikᵀ` (paper eq. 6). An empty row means "no rotation" (R_i = I).
#[derive(Clone, Debug, PartialEq)]
pub struct StencilData {
    /// Row starts, N + 1 entries from 0 to E.
    pub offsets: Vec<usize>,
    /// Node index of each entry (≠ the row's own node).
    pub neighbours: Vec<usize>,
    /// w_ik = (P_i P_iᵀ)⁻¹ (x̄_k − x̄_i) for each entry.
    pub weights: Vec<[f64; 3]>,
}

/// Why a stencil could not be computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum StencilError {
    /// The adjacency's row starts are not one per node plus one.
    #[error("adjacency offsets has {got} entries, expected {expected}")]
    OffsetsLength {
        /// Their count.
        got: usize,
        /// Node count + 1.
        expected: usize,
    },
    /// The adjacency is not a valid CSR structure over the nodes.
    #[error("stencil: {0}")]
    BadAdjacency(&'static str),
    /// A node's neighbours do not span 3D, so (P Pᵀ) is singular.
    #[error("node {node}: its neighbours do not span 3D, no least-squares gradient")]
    Degenerate {
        /// Node whose neighbourhood is flat.
        node: usize,
    },
}

pub(crate) fn csr_row<'n>(
    offsets: &[usize],
    neighbours: &'n [usize],
    node: usize,
) -> Result<&'n [usize], StencilError> {
    let (lo, hi) = (offsets[node], offsets[node + 1]);
    neighbours
        .get(lo..hi)
        .ok_or(StencilError::BadAdjacency("adjacency offsets out of range"))
}

/// The weights w_k = (P Pᵀ)⁻¹ d_k of one node's neighbours.
pub(crate) fn stencil_row(
    rest: &[[f64; 3]],
    node: usize,
    row: &[usize],
) -> Result<Vec<[f64; 3]>, StencilError> {
    let xi = Vector3::from(rest[node]);
    let d: Vec<Vector3<f64>> = row.iter().map(|&k| Vector3::from(rest[k]) - xi).collect();
    let ppt: Matrix3<f64> = d.iter().map(|dk| dk * dk.transpose()).sum();
    // Relative singularity test: a flat neighbourhood has a tiny smallest eigenvalue compared
    // with the largest; the inverse would amplify noise into a meaningless rotation.
    let eig = ppt.symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    if !(hi > 0.0 && lo > 1e-10 * hi) {
        return Err(StencilError::Degenerate { node });
    }
    let inv = ppt.try_inverse().ok_or(StencilError::Degenerate { node })?;
    Ok(d.iter().map(|dk| (inv * dk).into()).collect())
}

/// The least-squares stencil of every node of a mesh (CSR adjacency over the same nodes);
/// rows of nodes without neighbours stay empty.
///
/// # Errors
/// [`StencilError::Degenerate`] for a node whose neighbours do not span 3D;
/// [`StencilError::OffsetsLength`] or [`StencilError::BadAdjacency`] for malformed adjacency.
pub fn least_squares_stencil(
    rest: &[[f64; 3]],
    offsets: &[usize],
    neighbours: &[usize],
) -> Result<StencilData, StencilError> {
    if offsets.len() != rest.len() + 1 {
        return Err(StencilError::OffsetsLength {
            got: offsets.len(),
            expected: rest.len() + 1,
        });
    }
    let mut weights = Vec::with_capacity(neighbours.len());
    for node in 0..rest.len() {
        let row = csr_row(offsets, neighbours, node)?;
        if row.iter().any(|&k| k >= rest.len() || k == node) {
            return Err(StencilError::BadAdjacency(
                "adjacency index out of range or self",
            ));
        }
        if !row.is_empty() {
            weights.extend(stencil_row(rest, node, row)?);
        }
    }
    Ok(StencilData {
        offsets: offsets.to_vec(),
        neighbours: neighbours.to_vec(),
        weights,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A 2×2×2 grid of nodes, each adjacent to the nodes one step away along an axis.
    pub(crate) fn cube() -> (Vec<[f64; 3]>, Vec<usize>, Vec<usize>) {
        let rest: Vec<[f64; 3]> = (0..8)
            .map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64])
            .collect();
        let mut offsets = vec![0];
        let mut nb = Vec::new();
        for i in 0..8usize {
            for b in 0..3 {
                nb.push(i ^ (1 << b));
            }
            // One diagonal neighbour too, so the fit is over-determined.
            nb.push(i ^ 7);
            offsets.push(nb.len());
        }
        (rest, offsets, nb)
    }

    #[test]
    fn stencil_reproduces_linear_fields() {
        let (rest, offsets, nb) = cube();
        let st = least_squares_stencil(&rest, &offsets, &nb).unwrap();
        let g = Matrix3::new(0.1, -0.2, 0.3, 0.05, 0.0, -0.4, 0.7, 0.2, -0.1);
        let u: Vec<Vector3<f64>> = rest.iter().map(|x| g * Vector3::from(*x)).collect();
        for i in 0..8 {
            let mut gi = Matrix3::zeros();
            for e in st.offsets[i]..st.offsets[i + 1] {
                gi += (u[st.neighbours[e]] - u[i]) * Vector3::from(st.weights[e]).transpose();
            }
            assert!((gi - g).norm() < 1e-12, "node {i}");
        }
    }

    #[test]
    fn flat_neighbourhood_is_an_error() {
        let rest = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let err = least_squares_stencil(&rest, &[0, 2, 2, 2], &[1, 2]).unwrap_err();
        assert!(matches!(err, StencilError::Degenerate { node: 0 }));
    }
}
