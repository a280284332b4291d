//! Positions for an engine's vertex buffers: the output nodes' (rest + displacement) and the
//! render mesh's, with its per-vertex normals, each written strided into the caller's
//! interleaved buffer.

use crate::{
    DW_E_LENGTH, DW_E_NULL, DW_E_OVERLAP, DwModel, check_floats, model_at, overlap, result, span,
    step_code,
};
use deepwarp_runtime::{Model, StepError};

/// Writes rest + displacement of every output node into `positions`: node k's x, y, z at
/// `positions[k * stride_floats ..]`, the other floats of each vertex untouched. `count` must
/// be [`crate::dw_output_count`] and `positions` must hold `(count − 1) stride_floats + 3` floats.
///
/// # Safety
/// `model` as for [`crate::dw_state_size`]; `displacements` NULL or `displacements_len` readable
/// floats; `positions` NULL or `(count − 1) stride_floats + 3` writable floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_positions(
    model: *const DwModel,
    displacements: *const f32,
    displacements_len: usize,
    positions: *mut f32,
    stride_floats: usize,
    count: usize,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        if displacements.is_null() || positions.is_null() {
            return Err(DW_E_NULL);
        }
        if count != m.output_node_count() {
            return Err(DW_E_LENGTH);
        }
        if stride_floats < 3 {
            return Err(step_code(StepError::Stride));
        }
        // SAFETY: forwarded contract; both pointers are non-NULL and count ≥ 1.
        let (u, p) = unsafe {
            strided_buffers(
                model,
                m,
                displacements,
                displacements_len,
                positions,
                stride_floats,
                count,
            )
        }?;
        m.output_positions(u, p, stride_floats).map_err(step_code)
    })())
}

/// The number of render vertices of `model` (0 without a render mesh, or for a NULL or
/// uninitialised model).
///
/// # Safety
/// `model` as for [`crate::dw_state_size`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_render_vertex_count(model: *const DwModel) -> usize {
    // SAFETY: forwarded contract.
    unsafe { model_at(model) }.map_or(0, |m| m.render_vertex_count())
}

/// The number of render triangles of `model` (0 without a render mesh, or for a NULL or
/// uninitialised model).
///
/// # Safety
/// `model` as for [`crate::dw_state_size`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_render_triangle_count(model: *const DwModel) -> usize {
    // SAFETY: forwarded contract.
    unsafe { model_at(model) }.map_or(0, |m| m.render_triangles().len() / 3)
}

/// The render triangles, 3 render-vertex indices each, counter-clockwise seen from outside:
/// a pointer into the asset (valid while it is), or NULL without a render mesh.
///
/// # Safety
/// `model` as for [`crate::dw_state_size`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_render_triangles(model: *const DwModel) -> *const u32 {
    // SAFETY: forwarded contract.
    match unsafe { model_at(model) }.map(|m| m.render_triangles()) {
        Ok(t) if !t.is_empty() => t.as_ptr(),
        _ => core::ptr::null(),
    }
}

/// Writes each render vertex's rest position + Σ w u (u: a step's `displacements`, 3 per
/// output node) into `out`: vertex v's x, y, z at `out[v * stride_floats ..]`, the other floats
/// untouched. `count` must be [`dw_render_vertex_count`], and `out` must hold
/// `(count − 1) stride_floats + 3` floats.
///
/// # Safety
/// `model` as for [`crate::dw_state_size`]; `displacements` NULL or `len` readable floats;
/// `out` NULL or `(count − 1) stride_floats + 3` writable floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_render_positions(
    model: *const DwModel,
    displacements: *const f32,
    len: usize,
    out: *mut f32,
    stride_floats: usize,
    count: usize,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        if displacements.is_null() || out.is_null() {
            return Err(DW_E_NULL);
        }
        if m.render_vertex_count() == 0 {
            return Err(step_code(StepError::NoRenderMesh));
        }
        if count != m.render_vertex_count() {
            return Err(DW_E_LENGTH);
        }
        if stride_floats < 3 {
            return Err(step_code(StepError::Stride));
        }
        // SAFETY: forwarded contract; both pointers are non-NULL and count ≥ 1.
        let (u, p) =
            unsafe { strided_buffers(model, m, displacements, len, out, stride_floats, count) }?;
        m.render_positions(u, p, stride_floats).map_err(step_code)
    })())
}

/// Writes each render vertex's unit normal into `normals`, from the render positions at
/// `positions` (as [`dw_render_positions`] wrote them): vertex v's normal at
/// `normals[v * normal_stride_floats ..]`, the area-weighted sum of its deformed triangles'
/// normals, normalised; (0, 0, 0) for a vertex of no triangle or a degenerate sum. The other
/// floats of `normals` are left untouched, and `positions` is only read. `count` must be
/// [`dw_render_vertex_count`]; each buffer holds `(count − 1) stride + 3` floats of its own
/// stride. The two buffers must not overlap: with positions and normals interleaved in one
/// vertex buffer, pass a copy of the positions (or a separate normal buffer).
///
/// # Safety
/// `model` as for [`crate::dw_state_size`]; `positions` NULL or
/// `(count − 1) stride_floats + 3` readable floats; `normals` NULL or
/// `(count − 1) normal_stride_floats + 3` writable floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_render_normals(
    model: *const DwModel,
    positions: *const f32,
    stride_floats: usize,
    normals: *mut f32,
    normal_stride_floats: usize,
    count: usize,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        if positions.is_null() || normals.is_null() {
            return Err(DW_E_NULL);
        }
        if m.render_vertex_count() == 0 {
            return Err(step_code(StepError::NoRenderMesh));
        }
        if count != m.render_vertex_count() {
            return Err(DW_E_LENGTH);
        }
        if stride_floats < 3 || normal_stride_floats < 3 {
            return Err(step_code(StepError::Stride));
        }
        let (from, to) = (
            strided_floats(count, stride_floats)?,
            strided_floats(count, normal_stride_floats)?,
        );
        check_floats(positions, from)?;
        check_floats(normals.cast_const(), to)?;
        let dst = span(normals.cast_const(), to);
        if overlap(&dst, &span(positions, from))
            || overlap(&dst, &span(m.bytes().as_ptr(), m.bytes().len()))
            || overlap(&dst, &span(model, 1))
        {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: both buffers are non-NULL, aligned, of the checked lengths (the caller's
        // contract) and apart.
        let (p, n) = unsafe {
            (
                core::slice::from_raw_parts(positions, from),
                core::slice::from_raw_parts_mut(normals, to),
            )
        };
        m.render_normals(p, stride_floats, n, normal_stride_floats)
            .map_err(step_code)
    })())
}

/// Floats of a buffer of `count` ≥ 1 vertices `stride` apart: (count − 1) stride + 3.
fn strided_floats(count: usize, stride: usize) -> Result<usize, i32> {
    count
        .checked_sub(1)
        .and_then(|c| c.checked_mul(stride))
        .and_then(|c| c.checked_add(3))
        .ok_or(DW_E_LENGTH)
}

/// The displacement slice and the `count` vertices of `stride` floats at `out`, checked:
/// aligned, of a size a slice can have, apart from each other, the model and its asset.
///
/// # Safety
/// As [`dw_positions`]: `displacements` `len` readable floats, `out` `(count − 1) stride + 3`
/// writable floats, `count` ≥ 1.
unsafe fn strided_buffers<'b>(
    model: *const DwModel,
    m: &Model<'_>,
    displacements: *const f32,
    len: usize,
    out: *mut f32,
    stride: usize,
    count: usize,
) -> Result<(&'b [f32], &'b mut [f32]), i32> {
    let floats = strided_floats(count, stride)?;
    check_floats(displacements, len)?;
    check_floats(out.cast_const(), floats)?;
    if len != m.output_len() {
        return Err(step_code(StepError::OutputLength));
    }
    let dst = span(out.cast_const(), floats);
    if overlap(&dst, &span(displacements, len))
        || overlap(&dst, &span(m.bytes().as_ptr(), m.bytes().len()))
        || overlap(&dst, &span(model, 1))
    {
        return Err(DW_E_OVERLAP);
    }
    // SAFETY: both buffers are non-NULL (checked by the callers), aligned, of the checked
    // lengths (the caller's contract) and apart.
    Ok(unsafe {
        (
            core::slice::from_raw_parts(displacements, len),
            core::slice::from_raw_parts_mut(out, floats),
        )
    })
}
