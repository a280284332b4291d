//! Choosing what an asset stores: the output nodes, the stencil neighbours they need, and
//! their rows of the least-squares gradient stencil ([`crate::features::stencil`], paper
//! eq. 6).

use super::{AssetError, Damping, ModalAsset, StencilData};
use crate::features::stencil::{csr_row, stencil_row};

/// Full-mesh modal data, from which [`FullModalData::asset_for`] cuts one scene's asset.
#[derive(Clone, Copy, Debug)]
pub struct FullModalData<'a> {
    /// Φ over all N mesh nodes, entry `(3 i + a) r + j` (zero rows for anchored nodes),
    /// mass-orthonormal.
    pub mode_rows: &'a [f64],
    /// λ_j, r of them.
    pub eigenvalues: &'a [f64],
    /// Lumped mass of every mesh node (N).
    pub masses: &'a [f64],
    /// Rest position of every mesh node (N).
    pub rest_positions: &'a [[f64; 3]],
    /// Mesh adjacency (CSR over the N nodes: `neighbours[offsets[i]..offsets[i+1]]`), used for
    /// the gradient stencil; `None` writes no stencil.
    pub adjacency: Option<(&'a [usize], &'a [usize])>,
}

impl FullModalData<'_> {
    /// The asset that outputs `output_nodes` (mesh indices, in the order the runtime should
    /// write them). With adjacency, each output node gets a stencil row and its neighbours are
    /// stored too (with empty rows, i.e. no rotation of their own). The uniform-field
    /// projection `Φᵀ M e_a` is summed over all N nodes.
    ///
    /// # Errors
    /// [`AssetError`] for inconsistent lengths, an out-of-range node, a degenerate stencil, or
    /// warping without adjacency.
    pub fn asset_for(
        &self,
        output_nodes: &[usize],
        damping: Damping,
        warping: bool,
    ) -> Result<ModalAsset, AssetError> {
        let r = self.eigenvalues.len();
        let n = self.masses.len();
        if r == 0 {
            return Err(AssetError::Empty("modes"));
        }
        super::expect_len("full mode rows", self.mode_rows.len(), 3 * n * r)?;
        super::expect_len("full rest positions", self.rest_positions.len(), n)?;
        for (index, &node) in output_nodes.iter().enumerate() {
            if node >= n {
                return Err(AssetError::IndexOutOfRange {
                    what: "output nodes",
                    index,
                    value: node,
                    bound: n,
                });
            }
        }
        if warping && self.adjacency.is_none() {
            return Err(AssetError::WarpingWithoutStencil);
        }

        // Stored set: the output nodes first (in order, duplicates merged), then neighbours.
        let mut slot: Vec<Option<usize>> = vec![None; n];
        let mut stored: Vec<usize> = Vec::new();
        let mut add = |node: usize, stored: &mut Vec<usize>| {
            if slot[node].is_none() {
                slot[node] = Some(stored.len());
                stored.push(node);
            }
        };
        for &node in output_nodes {
            add(node, &mut stored);
        }
        if let Some((offsets, neighbours)) = self.adjacency {
            super::expect_len("adjacency offsets", offsets.len(), n + 1)?;
            for &node in output_nodes {
                for &k in csr_row(offsets, neighbours, node)? {
                    if k >= n {
                        return Err(AssetError::BadStencil("adjacency index out of range"));
                    }
                    add(k, &mut stored);
                }
            }
        }
        let slot_of = |node: usize| slot[node].unwrap_or(usize::MAX);

        let stencil = match self.adjacency {
            None => None,
            Some((offsets, neighbours)) => {
                let mut st = StencilData {
                    offsets: vec![0],
                    neighbours: Vec::new(),
                    weights: Vec::new(),
                };
                let is_output: Vec<bool> = {
                    let mut v = vec![false; n];
                    for &o in output_nodes {
                        v[o] = true;
                    }
                    v
                };
                for &node in &stored {
                    if is_output[node] {
                        let row = csr_row(offsets, neighbours, node)?;
                        let w = stencil_row(self.rest_positions, node, row)?;
                        for (&k, wk) in row.iter().zip(w) {
                            st.neighbours.push(slot_of(k));
                            st.weights.push(wk);
                        }
                    }
                    st.offsets.push(st.neighbours.len());
                }
                Some(st)
            }
        };

        let mut mode_rows = Vec::with_capacity(3 * stored.len() * r);
        for &node in &stored {
            mode_rows.extend_from_slice(&self.mode_rows[3 * node * r..3 * (node + 1) * r]);
        }
        let mut uniform_projection = [vec![0.0; r], vec![0.0; r], vec![0.0; r]];
        for (node, &m) in self.masses.iter().enumerate() {
            for (axis, column) in uniform_projection.iter_mut().enumerate() {
                let row = &self.mode_rows[(3 * node + axis) * r..(3 * node + axis + 1) * r];
                for (p, &phi) in column.iter_mut().zip(row) {
                    *p += m * phi;
                }
            }
        }
        Ok(ModalAsset {
            eigenvalues: self.eigenvalues.to_vec(),
            damping,
            mode_rows,
            uniform_projection,
            masses: stored.iter().map(|&i| self.masses[i]).collect(),
            rest_positions: stored.iter().map(|&i| self.rest_positions[i]).collect(),
            node_ids: stored.clone(),
            output_nodes: output_nodes.iter().map(|&o| slot_of(o)).collect(),
            stencil,
            warping,
            net: None,
            render: None,
            deformation_damping: Vec::new(),
            period_correction: Vec::new(),
            whirl_correction: Vec::new(),
            metadata: Vec::new(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::stencil::tests::cube;

    #[test]
    fn asset_for_stores_output_nodes_and_their_neighbours() {
        let (rest, offsets, nb) = cube();
        let r = 2;
        let phi: Vec<f64> = (0..3 * 8 * r).map(|k| (k as f64).sin()).collect();
        let masses = vec![0.5; 8];
        let full = FullModalData {
            mode_rows: &phi,
            eigenvalues: &[1.0, 2.0],
            masses: &masses,
            rest_positions: &rest,
            adjacency: Some((&offsets, &nb)),
        };
        let a = full
            .asset_for(
                &[0],
                Damping::Rayleigh {
                    alpha: 0.0,
                    beta: 0.0,
                },
                true,
            )
            .unwrap();
        // Node 0 plus neighbours 1, 2, 4, 7.
        assert_eq!(a.node_ids, vec![0, 1, 2, 4, 7]);
        assert_eq!(a.output_nodes, vec![0]);
        let st = a.stencil.as_ref().unwrap();
        assert_eq!(st.offsets, vec![0, 4, 4, 4, 4, 4]);
        assert_eq!(st.neighbours, vec![1, 2, 3, 4]);
        assert_eq!(&a.mode_rows[3 * r..6 * r], &phi[3 * r..6 * r]);
        // Projection over all 8 nodes.
        let want: f64 = (0..8).map(|i| 0.5 * phi[(3 * i + 1) * r]).sum();
        assert!((a.uniform_projection[1][0] - want).abs() < 1e-12);
        a.to_bytes().unwrap();
    }
}
