//! The render mesh: a fine triangle surface embedded in the simulation mesh by barycentric
//! weights, as Vega embeds its rendering `ObjMesh` in the simulation mesh. Render vertex v,
//! at rest x̄_v, moves with the four output nodes k of the tet that holds it:
//!
//! ```text
//! x_v = x̄_v + Σ_k w_vk u_k,    Σ_k w_vk = 1,
//! ```
//!
//! u_k the displacements of a step's output ([`Model::step`]'s `out`, 3 per output node).
//! The weights are the vertex's barycentric coordinates in its tet — for a vertex just outside
//! the simulation mesh those of the nearest tet, extrapolated, so some are slightly negative —
//! and the node indices point into the output nodes, so the step's output is read as it is.
//! Linear in u and exact for every affine motion (a translation or a rotation moves the
//! render mesh rigidly with the body).
//!
//! The positions go straight into an engine's interleaved vertex buffer: vertex v's xyz at
//! floats `v · stride .. v · stride + 3`, every other float untouched, as
//! [`Model::output_positions`] writes the output nodes themselves (the same [`StepError`]s
//! for the same mistakes). Every length and every input value is checked before anything is
//! written; a refused call writes nothing. The
//! per-vertex normals ([`Model::render_normals`]) are area-weighted sums of the deformed
//! triangles' normals, accumulated in the caller's normal buffer: no allocation either.
//!
//! Cost per call: O(V) for the positions (four 3-vector multiply-adds per vertex) after an
//! O(N_o) scan of the displacements; O(V + T) for the normals. The gather through the node
//! indices does not vectorise in batches the way the step's node loops do, and needs not: it
//! is one pass over V vertices with no per-vertex branching.

use super::Model;
use super::format::{Layout, SectionKind};
use super::positions::check_strided;
use super::validate::{OUTPUT_LIMIT, check_finite, check_indices};
use super::{Section, view};
use crate::vec3::{self, Vec3};
use crate::{LoadError, Real, StepError};

/// The render mesh of a model, borrowed from the asset (V vertices, T triangles).
#[derive(Clone, Copy, Debug)]
pub struct RenderMesh<'a> {
    /// Barycentric weights, 4 V entries: vertex v's at `4 v`, summing to 1.
    pub weights: &'a [Real],
    /// The output-node index (< N_o) each weight multiplies, 4 V entries.
    pub nodes: &'a [u32],
    /// Rest position per render vertex, 3 V entries.
    pub rest_positions: &'a [Real],
    /// Triangles, 3 T render-vertex indices (< V), counter-clockwise seen from outside.
    pub triangles: &'a [u32],
}

impl RenderMesh<'_> {
    /// V, the number of render vertices.
    pub fn vertex_count(&self) -> usize {
        self.rest_positions.len() / 3
    }

    /// T, the number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len() / 3
    }
}

/// What the load proved about a render mesh's values, so that a call can rule out overflow
/// from one scan of its displacements.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct RenderBound {
    /// max over vertices of Σ_k |w_vk|.
    weights: Real,
    /// max |x̄_v component|.
    rest: Real,
}

/// The render sections, if the layout has them (slicing only; [`validate`] checks values).
pub(crate) fn bind<'a>(bytes: &'a [u8], layout: &Layout) -> Option<RenderMesh<'a>> {
    use SectionKind as K;
    layout.span(K::RenderVertices)?;
    Some(RenderMesh {
        weights: view(bytes, layout.span(K::RenderWeights)),
        nodes: view(bytes, layout.span(K::RenderNodes)),
        rest_positions: view(bytes, layout.span(K::RenderVertices)),
        triangles: view(bytes, layout.span(K::RenderTriangles)),
    })
}

/// Relative tolerance of Σ_k w_vk = 1: the f32 narrowing of four weights and their sum, with
/// a wide margin.
const WEIGHT_SUM_TOL: Real = 1e-5;

/// Checks every value of a render mesh whose lengths [`super::check_layout`] accepted: the
/// floats finite, each vertex's weights summing to 1, every node index < `outputs`, every
/// triangle index < V. Returns the bounds the calls' overflow check uses.
pub(crate) fn validate(mesh: &RenderMesh<'_>, outputs: usize) -> Result<RenderBound, LoadError> {
    check_finite(mesh.weights, Section::RenderWeights)?;
    check_finite(mesh.rest_positions, Section::RenderPositions)?;
    check_indices(mesh.nodes, outputs, Section::RenderNodes)?;
    check_indices(
        mesh.triangles,
        mesh.vertex_count(),
        Section::RenderTriangles,
    )?;
    let mut bound = RenderBound::default();
    for w in mesh.weights.chunks_exact(4) {
        let sum: Real = w.iter().sum();
        let abs: Real = w.iter().map(|x| x.abs()).sum();
        // Finite weights: `sum` is finite or infinite, never NaN (the latter fails below).
        if (sum - 1.0).abs() > WEIGHT_SUM_TOL * (1.0 + abs) {
            return Err(LoadError::WeightSum);
        }
        bound.weights = bound.weights.max(abs);
    }
    for x in mesh.rest_positions {
        bound.rest = bound.rest.max(x.abs());
    }
    if !bound.weights.is_finite() {
        return Err(LoadError::NonFinite(Section::RenderWeights));
    }
    // Room for the displacements: a position near f32::MAX could not move at all.
    if bound.rest > OUTPUT_LIMIT {
        return Err(LoadError::NonFinite(Section::RenderPositions));
    }
    Ok(bound)
}

/// Floats a buffer of `count` vertices `stride` apart needs: (count − 1) · stride + 3;
/// `None` if that overflows `usize`.
fn buffer_len(count: usize, stride: usize) -> Option<usize> {
    match count.checked_sub(1) {
        None => Some(0),
        Some(last) => last.checked_mul(stride)?.checked_add(3),
    }
}

/// Vertex `i`'s xyz in a buffer of stride `stride` (zero past its end: callers index what the
/// length checks proved in range).
#[inline]
fn vertex(buf: &[Real], stride: usize, i: usize) -> Vec3 {
    let at = i.saturating_mul(stride);
    match buf.get(at..at.saturating_add(3)) {
        Some(v) => [v[0], v[1], v[2]],
        None => [0.0; 3],
    }
}

/// Adds `n` to vertex `i`'s xyz in a buffer of stride `stride`.
#[inline]
fn accumulate(buf: &mut [Real], stride: usize, i: usize, n: Vec3) {
    let at = i.saturating_mul(stride);
    if let Some(v) = buf.get_mut(at..at.saturating_add(3)) {
        for (x, d) in v.iter_mut().zip(n) {
            *x += d;
        }
    }
}

impl<'a> Model<'a> {
    /// The render mesh, if the asset has one.
    pub fn render_mesh(&self) -> Option<RenderMesh<'a>> {
        self.render
    }

    /// V, the number of render vertices; 0 without a render mesh.
    pub fn render_vertex_count(&self) -> usize {
        self.render.map_or(0, |m| m.vertex_count())
    }

    /// The render triangles, 3 render-vertex indices each (< V), counter-clockwise seen from
    /// outside; empty without a render mesh.
    pub fn render_triangles(&self) -> &'a [u32] {
        self.render.map_or(&[], |m| m.triangles)
    }

    /// Floats a vertex buffer of stride `stride` must hold for [`Self::render_positions`]:
    /// (V − 1) · stride + 3 (0 without a render mesh); `None` if that overflows `usize`.
    pub fn render_buffer_len(&self, stride: usize) -> Option<usize> {
        buffer_len(self.render_vertex_count(), stride)
    }

    /// Writes the deformed render mesh, x_v = x̄_v + Σ_k w_vk u_k, into an interleaved vertex
    /// buffer: vertex v's xyz at `positions[v · stride .. v · stride + 3]`, every other float
    /// left as it was. `displacements` is a step's output (3 per output node, the order of
    /// [`Self::output_nodes`]); `stride` is in floats (3 for a packed xyz array, 8 for
    /// xyz + normal + uv, …). The buffer may be longer than it needs to be; floats past vertex
    /// V − 1's xyz are not touched.
    ///
    /// A C wrapper `dw_render_positions(model, displacements, len, out, stride_floats, count)`
    /// refuses a `count` other than [`Self::render_vertex_count`] (a buffer made for another
    /// mesh) and hands this function the (count − 1) · stride + 3 floats of `out`; every
    /// other refusal is one of these [`StepError`]s.
    ///
    /// # Errors
    /// Checked in this order, before anything is written: [`StepError::NoRenderMesh`],
    /// [`StepError::OutputLength`] (`displacements` not [`Self::output_len`] long),
    /// [`StepError::Stride`] (stride < 3), [`StepError::PositionsLength`] (`positions`
    /// shorter than [`Self::render_buffer_len`]), [`StepError::NonFiniteLoad`] (a NaN or
    /// infinite displacement), [`StepError::Overflow`] (displacements so large a position
    /// would not be finite).
    pub fn render_positions(
        &self,
        displacements: &[Real],
        positions: &mut [Real],
        stride: usize,
    ) -> Result<(), StepError> {
        let mesh = self.render.ok_or(StepError::NoRenderMesh)?;
        if displacements.len() != self.output_len() {
            return Err(StepError::OutputLength);
        }
        check_strided(positions.len(), stride, mesh.vertex_count())?;
        if !displacements.iter().all(|u| u.is_finite()) {
            return Err(StepError::NonFiniteLoad);
        }
        // |x_v component| ≤ max |x̄| + max_v Σ_k |w_vk| · max |u|: below OUTPUT_LIMIT, every
        // position is finite whatever the rounding.
        let umax = displacements
            .iter()
            .fold(0.0 as Real, |m, u| m.max(u.abs()));
        let bound = self.render_bound;
        // Both factors finite: the product is finite or +∞, never NaN.
        if bound.rest + bound.weights * umax > OUTPUT_LIMIT {
            return Err(StepError::Overflow);
        }
        let vertices = mesh
            .rest_positions
            .chunks_exact(3)
            .zip(mesh.nodes.chunks_exact(4))
            .zip(mesh.weights.chunks_exact(4));
        for (dst, ((rest, nodes), weights)) in positions.chunks_mut(stride).zip(vertices) {
            let mut x = [rest[0], rest[1], rest[2]];
            for (&k, &w) in nodes.iter().zip(weights) {
                let u = vec3::at(displacements, k as usize);
                for (xa, ua) in x.iter_mut().zip(u) {
                    *xa += w * ua;
                }
            }
            if let Some(d) = dst.get_mut(..3) {
                d.copy_from_slice(&x);
            }
        }
        Ok(())
    }

    /// Per-vertex unit normals of the render mesh at `positions` (as
    /// [`Self::render_positions`] wrote them, stride `stride`), into `normals` (stride
    /// `normal_stride`, both in floats; other floats untouched): each vertex's normal is the
    /// normalised sum of (b − a) × (c − a) over its triangles, so larger triangles weigh more
    /// (area weighting). A vertex of no triangle, or whose sum is zero or overflows `f32`,
    /// gets (0, 0, 0). The sums accumulate in `normals` itself; nothing is allocated.
    ///
    /// `positions` and `normals` are separate slices; for one interleaved buffer holding both,
    /// write the positions into it, copy them out once, or keep normals in a buffer of their
    /// own.
    ///
    /// # Errors
    /// Before anything is written: [`StepError::NoRenderMesh`], [`StepError::Stride`]
    /// (either stride < 3), [`StepError::PositionsLength`] (either buffer shorter than
    /// [`Self::render_buffer_len`] of its stride), [`StepError::NonFiniteLoad`] (a position
    /// that is NaN or infinite).
    pub fn render_normals(
        &self,
        positions: &[Real],
        stride: usize,
        normals: &mut [Real],
        normal_stride: usize,
    ) -> Result<(), StepError> {
        let mesh = self.render.ok_or(StepError::NoRenderMesh)?;
        let count = mesh.vertex_count();
        if stride < 3 || normal_stride < 3 {
            return Err(StepError::Stride);
        }
        check_strided(positions.len(), stride, count)?;
        check_strided(normals.len(), normal_stride, count)?;
        let finite = positions
            .chunks(stride)
            .take(count)
            .all(|p| p.iter().take(3).all(|x| x.is_finite()));
        if !finite {
            return Err(StepError::NonFiniteLoad);
        }
        for n in normals.chunks_mut(normal_stride).take(count) {
            for x in n.iter_mut().take(3) {
                *x = 0.0;
            }
        }
        for t in mesh.triangles.chunks_exact(3) {
            let (i, j, k) = (t[0] as usize, t[1] as usize, t[2] as usize);
            let a = vertex(positions, stride, i);
            let b = vertex(positions, stride, j);
            let c = vertex(positions, stride, k);
            let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = vec3::cross(e1, e2);
            for v in [i, j, k] {
                accumulate(normals, normal_stride, v, n);
            }
        }
        for n in normals.chunks_mut(normal_stride).take(count) {
            if let Some(d) = n.get_mut(..3) {
                let sum = [d[0], d[1], d[2]];
                let unit = if sum.iter().all(|x| x.is_finite()) {
                    vec3::unit(sum).unwrap_or([0.0; 3])
                } else {
                    [0.0; 3]
                };
                d.copy_from_slice(&unit);
            }
        }
        Ok(())
    }
}
