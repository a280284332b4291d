//! Full-mesh inputs of [`super::FullModalData`] from a FEM model and its modes: Φ over all N
//! nodes in the asset's row layout, and the mesh's node adjacency for the gradient stencil.
//!
//! Shared by `deepwarp build` and by tests and benches that build assets without the CLI.

use deepwarp_fem::fem::Model;
use deepwarp_fem::mesh::topology;
use deepwarp_fem::modal::Modes;

/// Φ over all mesh nodes in the asset layout: entry `(3 i + a) r + j` is mode j's axis-a
/// component at node i; anchored rows are zero (the modes live on the free DOFs only).
pub fn full_mode_rows(model: &Model, modes: &Modes) -> Vec<f64> {
    let r = modes.count();
    let mut rows = vec![0.0; model.dof_count() * r];
    let mut phi = vec![0.0; model.dof_count()];
    for j in 0..r {
        modes.expand_into(j, &mut phi);
        for (dof, v) in phi.iter().enumerate() {
            rows[dof * r + j] = *v;
        }
    }
    rows
}

/// The owned buffers behind a [`super::FullModalData`] for one model: Φ rows over all nodes,
/// λ, and the mesh adjacency. Build once, then [`ModelModes::view`] (or cut to fewer modes
/// with [`ModelModes::truncated`]) for each asset.
#[derive(Clone, Debug)]
pub struct ModelModes {
    /// Φ in the asset layout ([`full_mode_rows`]).
    pub rows: Vec<f64>,
    /// λ_j, ascending.
    pub eigenvalues: Vec<f64>,
    /// The mesh's node adjacency ([`topology::node_adjacency`]), the stencil's 1-rings.
    pub adjacency: (Vec<usize>, Vec<usize>),
}

impl ModelModes {
    /// The buffers of `modes` on `model`.
    pub fn new(model: &Model, modes: &Modes) -> Self {
        Self {
            rows: full_mode_rows(model, modes),
            eigenvalues: modes.eigenvalues.clone(),
            adjacency: topology::node_adjacency(model.mesh()),
        }
    }

    /// The number of modes r.
    pub fn count(&self) -> usize {
        self.eigenvalues.len()
    }

    /// Mode j over every DOF of the mesh (φ_j, zero on anchors); empty if j ≥ r.
    pub fn mode(&self, j: usize) -> Vec<f64> {
        if j >= self.count() {
            return Vec::new();
        }
        self.rows
            .chunks_exact(self.count())
            .map(|row| row[j])
            .collect()
    }

    /// The first `r` modes only (all of them if `r` is larger).
    pub fn truncated(&self, r: usize) -> Self {
        let (from, r) = (self.count().max(1), r.min(self.count()));
        Self {
            rows: self
                .rows
                .chunks_exact(from)
                .flat_map(|row| row[..r].iter().copied())
                .collect(),
            eigenvalues: self.eigenvalues[..r].to_vec(),
            adjacency: self.adjacency.clone(),
        }
    }

    /// The [`super::FullModalData`] for `model` (its masses and rest positions), with the
    /// adjacency (for a gradient stencil) when `stencil` is true.
    pub fn view<'a>(&'a self, model: &'a Model, stencil: bool) -> super::FullModalData<'a> {
        super::FullModalData {
            mode_rows: &self.rows,
            eigenvalues: &self.eigenvalues,
            masses: model.lumped_mass(),
            rest_positions: model.mesh().nodes(),
            adjacency: stencil
                .then_some((self.adjacency.0.as_slice(), self.adjacency.1.as_slice())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::ModelModes;

    #[test]
    fn mode_is_one_column_of_the_rows() {
        let m = ModelModes {
            rows: vec![0.0, 1.0, 2.0, 10.0, 11.0, 12.0],
            eigenvalues: vec![1.0, 4.0, 9.0],
            adjacency: (vec![], vec![]),
        };
        assert_eq!(m.mode(1), vec![1.0, 11.0]);
        assert!(m.mode(3).is_empty());
    }

    #[test]
    fn truncated_keeps_the_first_modes_of_every_row() {
        // Two DOF rows, three modes: row d holds 10 d + j.
        let m = ModelModes {
            rows: vec![0.0, 1.0, 2.0, 10.0, 11.0, 12.0],
            eigenvalues: vec![1.0, 4.0, 9.0],
            adjacency: (vec![0, 0], vec![]),
        };
        let t = m.truncated(2);
        assert_eq!(t.rows, vec![0.0, 1.0, 10.0, 11.0]);
        assert_eq!(t.eigenvalues, vec![1.0, 4.0]);
        assert_eq!(t.count(), 2);
        assert_eq!(m.truncated(7).rows, m.rows);
    }
}
