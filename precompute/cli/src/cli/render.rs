//! The render mesh of `deepwarp build --render-mesh` (read, embedded, its output nodes) and
//! the deformed one of `deepwarp play --out-obj`.

use anyhow::{Context, Result, anyhow, bail};
use deepwarp_eval::assembly::RenderReport;
use deepwarp_fem::mesh::TetMesh;
use deepwarp_fem::mesh::embed::{self, EmbedError, Embedding};
use deepwarp_fem::mesh::obj;
use deepwarp_fem::mesh::surface::SurfaceMesh;
use deepwarp_learn::asset::render::touched_nodes;
use deepwarp_learn::asset::{ModalAsset, RenderSection};
use deepwarp_runtime::Model;
use std::path::Path;
use std::time::Instant;

/// A render mesh read from an OBJ file and embedded in the simulation mesh.
#[derive(Debug)]
pub struct Embedded {
    pub surface: SurfaceMesh,
    pub embedding: Embedding,
    pub seconds: f64,
}

/// Reads `path` and embeds its vertices in `mesh`; errors name the file and, for a vertex
/// too far outside, the vertex as the OBJ numbers it (1-based), its line and coordinates.
pub fn embed_obj(path: &Path, mesh: &TetMesh, order: obj::VertexOrder) -> Result<Embedded> {
    let started = Instant::now();
    let surface = obj::read_with(path, order)?;
    let embedding = embed::embed(mesh, surface.vertices()).map_err(|e| describe(path, e))?;
    Ok(Embedded {
        surface,
        embedding,
        seconds: started.elapsed().as_secs_f64(),
    })
}

fn describe(path: &Path, e: EmbedError) -> anyhow::Error {
    let file = path.display();
    match e {
        EmbedError::Outside {
            point,
            position: p,
            distance,
            element,
            ..
        } => {
            let at = obj::read_text(path)
                .ok()
                .and_then(|text| obj::locate_vertex(&text, p));
            let vertex = match at {
                Some((index, line)) => format!("{file}:{line}: vertex {index}"),
                None => format!("{file}: render vertex {}", point + 1),
            };
            anyhow!(
                "{vertex} at ({}, {}, {}) lies {distance:.6} outside the simulation mesh, farther than the element size {element:.6} (the longest edge of the nearest tet)",
                p[0],
                p[1],
                p[2]
            )
        }
        EmbedError::NonFinite { point } => {
            anyhow!(
                "{file}: render vertex {} has a non-finite coordinate",
                point + 1
            )
        }
    }
}

impl Embedded {
    /// The output nodes of the render asset: every node a vertex's weights touch.
    pub fn output_nodes(&self, mesh: &TetMesh) -> Vec<usize> {
        touched_nodes(mesh, &self.embedding)
    }

    /// `asset` (cut for [`Self::output_nodes`]) with the render sections.
    pub fn attach(&self, mesh: &TetMesh, asset: ModalAsset) -> Result<ModalAsset> {
        let section = RenderSection::new(mesh, &self.surface, &self.embedding, &asset)?;
        Ok(asset.with_render(section)?)
    }

    /// The summary for `build --json`.
    pub fn report(&self) -> RenderReport {
        let d = &self.embedding.distances;
        RenderReport {
            vertices: self.surface.vertices().len(),
            triangles: self.surface.triangles().len(),
            outside: d.iter().filter(|&&x| x > 0.0).count(),
            max_outside_distance: d.iter().copied().fold(0.0, f64::max),
            embed_seconds: self.seconds,
        }
    }
}

/// Refuses `--out-obj` up front for an asset without a render mesh.
pub fn check_out_obj(asset: &Path, model: &Model<'_>) -> Result<()> {
    if model.render_vertex_count() == 0 {
        bail!(
            "--out-obj: {} has no render mesh (build it with --render-mesh FILE.obj)",
            asset.display()
        );
    }
    Ok(())
}

/// Writes the render mesh of `model` deformed by the step output `u` as an OBJ file.
pub fn write_deformed(path: &Path, model: &Model<'_>, u: &[f32]) -> Result<()> {
    let mut xyz = vec![0.0f32; 3 * model.render_vertex_count()];
    model
        .render_positions(u, &mut xyz, 3)
        .map_err(|e| anyhow!("--out-obj {}: {e}", path.display()))?;
    let vertices: Vec<[f32; 3]> = xyz.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let triangles: Vec<[usize; 3]> = model
        .render_triangles()
        .chunks_exact(3)
        .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
        .collect();
    obj::write_with(path, &vertices, &triangles).with_context(|| "--out-obj")
}
