//! A render mesh for the asset: a triangle surface embedded in the simulation mesh
//! ([`deepwarp_fem::mesh::embed`]), its weights re-indexed onto the asset's output nodes, so
//! that the runtime reads a step's output as it is (`deepwarp_runtime::Model::render_positions`:
//! x_v = x̄_v + Σ_k w_vk u_k).
//!
//! The output nodes of a render asset are exactly the nodes its vertices touch — those with a
//! nonzero weight ([`touched_nodes`]); a zero weight is stored against one of the vertex's
//! touched nodes, so it multiplies a displacement the step writes anyway.

use deepwarp_fem::mesh::TetMesh;
use deepwarp_fem::mesh::embed::Embedding;
use deepwarp_fem::mesh::surface::SurfaceMesh;

use super::{AssetError, ModalAsset, expect_len};

/// The render-mesh sections of an asset, over its output nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSection {
    /// Rest position per render vertex (V ≥ 1).
    pub rest_positions: Vec<[f64; 3]>,
    /// Per vertex, the output-node indices (positions in [`ModalAsset::output_nodes`]) its
    /// four weights multiply.
    pub nodes: Vec<[usize; 4]>,
    /// Per vertex, four barycentric weights summing to 1.
    pub weights: Vec<[f64; 4]>,
    /// Triangles, three render-vertex indices each.
    pub triangles: Vec<[usize; 3]>,
}

/// The mesh nodes with a nonzero weight at some vertex of `embedding`, ascending: the output
/// nodes a render asset needs.
pub fn touched_nodes(mesh: &TetMesh, embedding: &Embedding) -> Vec<usize> {
    let mut nodes: Vec<usize> = (0..embedding.tets.len())
        .flat_map(|v| {
            let n = embedding.nodes(mesh, v);
            let w = embedding.weights[v];
            (0..4).filter(move |&k| w[k] != 0.0).map(move |k| n[k])
        })
        .collect();
    nodes.sort_unstable();
    nodes.dedup();
    nodes
}

impl RenderSection {
    /// The section for `surface`, embedded in `mesh` as `embedding`, over the output nodes of
    /// `asset` (cut from the same mesh; its output nodes must include every
    /// [`touched_nodes`]).
    ///
    /// # Errors
    /// [`AssetError::Length`] if the embedding does not cover the surface's vertices,
    /// [`AssetError::NotOutput`] for a touched node the asset does not output.
    pub fn new(
        mesh: &TetMesh,
        surface: &SurfaceMesh,
        embedding: &Embedding,
        asset: &ModalAsset,
    ) -> Result<Self, AssetError> {
        let v = surface.vertices().len();
        expect_len("render-mesh embedding", embedding.tets.len(), v)?;
        expect_len("render-mesh weights", embedding.weights.len(), v)?;
        let mut output_of = vec![usize::MAX; mesh.node_count()];
        for (o, &stored) in asset.output_nodes.iter().enumerate() {
            if let Some(&node) = asset.node_ids.get(stored)
                && let Some(slot) = output_of.get_mut(node)
            {
                *slot = o;
            }
        }
        let mut nodes = Vec::with_capacity(v);
        for (i, w) in embedding.weights.iter().enumerate() {
            let mesh_nodes = embedding.nodes(mesh, i);
            // The vertex's largest weight is nonzero (they sum to 1): its node stands in for
            // the zero weights.
            let main = (0..4)
                .max_by(|&a, &b| w[a].abs().total_cmp(&w[b].abs()))
                .unwrap_or(0);
            let mut out = [0usize; 4];
            for k in 0..4 {
                let node = mesh_nodes[if w[k] == 0.0 { main } else { k }];
                out[k] = match output_of[node] {
                    usize::MAX => return Err(AssetError::NotOutput { vertex: i, node }),
                    o => o,
                };
            }
            nodes.push(out);
        }
        Ok(Self {
            rest_positions: surface.vertices().to_vec(),
            nodes,
            weights: embedding.weights.clone(),
            triangles: surface.triangles().to_vec(),
        })
    }

    /// V.
    pub fn vertex_count(&self) -> usize {
        self.rest_positions.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::asset::{Damping, FullModalData};
    use deepwarp_fem::mesh::{embed, generate};

    #[test]
    fn a_subdivided_boundary_touches_the_boundary_nodes_and_loads() {
        let mesh = generate::beam([2.0, 1.0, 1.0], [2, 1, 1]);
        let surface = SurfaceMesh::boundary(&mesh).subdivided(1);
        let e = embed::embed(&mesh, surface.vertices()).unwrap();
        let touched = touched_nodes(&mesh, &e);
        // Every node of this mesh is on its boundary; the vertices touch all of them.
        assert_eq!(touched, (0..mesh.node_count()).collect::<Vec<_>>());
        let n = mesh.node_count();
        let r = 2;
        let phi: Vec<f64> = (0..3 * n * r).map(|k| (k as f64 * 0.37).sin()).collect();
        let masses = vec![0.5; n];
        let full = FullModalData {
            mode_rows: &phi,
            eigenvalues: &[1.0, 2.0],
            masses: &masses,
            rest_positions: mesh.nodes(),
            adjacency: None,
        };
        let damping = Damping::Rayleigh {
            alpha: 0.0,
            beta: 0.0,
        };
        // Output nodes in reverse: the section's indices are positions in that list.
        let outputs: Vec<usize> = touched.iter().rev().copied().collect();
        let asset = full.asset_for(&outputs, damping.clone(), false).unwrap();
        let section = RenderSection::new(&mesh, &surface, &e, &asset).unwrap();
        for (v, (nodes, w)) in section.nodes.iter().zip(&section.weights).enumerate() {
            let mesh_nodes = e.nodes(&mesh, v);
            for k in 0..4 {
                if w[k] != 0.0 {
                    assert_eq!(outputs[nodes[k]], mesh_nodes[k]);
                }
            }
        }
        let asset = asset.with_render(section).unwrap();
        let bytes = asset.to_bytes().unwrap();
        let back = ModalAsset::from_bytes(&bytes).unwrap();
        assert_eq!(back.to_bytes().unwrap(), bytes);
        let render = back.render.as_ref().unwrap();
        assert_eq!(render.vertex_count(), surface.vertices().len());
        assert_eq!(render.triangles, surface.triangles());
        // An asset that does not output a touched node has no place for its weight.
        let partial = full.asset_for(&outputs[1..], damping, false).unwrap();
        assert!(matches!(
            RenderSection::new(&mesh, &surface, &e, &partial),
            Err(AssetError::NotOutput { .. })
        ));
    }
}
