//! # deepwarp-ffi
//!
//! The C ABI of the DeepWarp runtime (`include/deepwarp.h`): one read-only model borrowed in
//! place from the asset's bytes, shared by any number of instance states, every byte of both
//! in memory the caller allocates. No allocator and no `std`: each function is a thin, checked
//! wrapper over [`deepwarp_runtime::Model`] and [`deepwarp_runtime::State`].
//!
//! ## Memory
//! - `DwModel`: [`dw_model_size`] bytes, 16-byte aligned. [`dw_model_init`] validates the
//!   asset completely and writes a model that borrows it: the asset's bytes must stay alive
//!   and unchanged while the model is used (zero copy).
//! - `DwState`: [`dw_state_size`] bytes, 16-byte aligned, per instance. [`dw_state_init`]
//!   puts the instance at rest; the words then belong to the runtime, and every later call
//!   re-wraps them in O(1) (their header carries the model's CRC, checked first).
//! - A `DwModel` may be read from several threads at once; one `DwState` at a time per thread.
//!
//! ## Checks
//! Every pointer is checked for NULL and alignment (16 for the model and states, 4 for float
//! buffers), every length against the model, and buffers a call writes must not overlap
//! anything else it is given. A refused call returns a negative code and changes nothing;
//! [`dw_error_string`] names it. Codes map one to one onto the runtime's `LoadError` and
//! `StepError` variants, plus the boundary's own (`DW_E_NULL` …).
//!
//! ## Panics
//! The wrappers have no panicking path (slices are formed from checked lengths, the runtime
//! never panics after a successful load). Built with `--profile ffi`, panics abort; were one to
//! happen anyway, the handler calls the C library's `abort()`, so no unwinding ever crosses
//! the boundary.

#![cfg_attr(not(test), no_std)]

use core::ffi::c_char;
use core::ops::Range;
use deepwarp_runtime::model::STATE_HEADER_WORDS;
use deepwarp_runtime::{Load, LoadError, Model, Real, State, StepError};

mod codes;
pub use codes::*;

/// Opaque to C: a validated model, borrowing its asset. [`dw_model_size`] bytes.
#[repr(C, align(16))]
#[derive(Debug)]
pub struct DwModel {
    tag: u64,
    model: Model<'static>,
}

/// Opaque to C: one instance's words ([`dw_state_size`] bytes), written only by the runtime.
#[repr(C, align(16))]
#[derive(Debug)]
pub struct DwState {
    _words: [Real; 0],
}

/// Marks memory [`dw_model_init`] has written ("DWMODEL1").
const MODEL_TAG: u64 = u64::from_le_bytes(*b"DWMODEL1");

/// The alignment the model, the states and (so that they can be `Aligned` arrays) assets need.
const ALIGN: usize = 16;

#[cfg(not(test))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    unsafe extern "C" {
        safe fn abort() -> !;
    }
    abort()
}

/// The precompiled `core` that a static library carries is built for unwinding, and its
/// unwind tables name this symbol even though, with panics aborting, nothing ever unwinds
/// and nothing calls it. Defining it lets a C program link `libdeepwarp_ffi.a` without
/// `--gc-sections`; it aborts if it were ever reached.
#[cfg(not(test))]
#[unsafe(no_mangle)]
extern "C" fn rust_eh_personality() {
    unsafe extern "C" {
        safe fn abort() -> !;
    }
    abort()
}

/// The caller's byte range of `len` `T`s at `p`.
fn span<T>(p: *const T, len: usize) -> Range<usize> {
    let start = p as usize;
    start..start.saturating_add(len.saturating_mul(size_of::<T>()))
}

fn overlap(a: &Range<usize>, b: &Range<usize>) -> bool {
    a.start < b.end && b.start < a.end && !a.is_empty() && !b.is_empty()
}

/// A float buffer of `len` elements at `p`: NULL only when empty, aligned, of a size a slice
/// can have.
fn check_floats(p: *const Real, len: usize) -> Result<(), i32> {
    if p.is_null() {
        return if len == 0 { Ok(()) } else { Err(DW_E_NULL) };
    }
    if !p.is_aligned() {
        return Err(DW_E_STORAGE_MISALIGNED);
    }
    if len > isize::MAX as usize / size_of::<Real>() {
        return Err(DW_E_LENGTH);
    }
    Ok(())
}

/// The model `dw_model_init` wrote at `model`.
///
/// # Safety
/// `model` is NULL or points at [`dw_model_size`] readable bytes.
unsafe fn model_at<'m>(model: *const DwModel) -> Result<&'m Model<'static>, i32> {
    if model.is_null() {
        return Err(DW_E_NULL);
    }
    if !(model as usize).is_multiple_of(ALIGN) {
        return Err(DW_E_STORAGE_MISALIGNED);
    }
    // SAFETY: `model` is aligned and points at dw_model_size() readable bytes (the caller's
    // contract); the tag is a plain u64, valid for any bits.
    let tag = unsafe { core::ptr::addr_of!((*model).tag).read() };
    if tag != MODEL_TAG {
        return Err(DW_E_NOT_INITIALIZED);
    }
    // SAFETY: the tag says dw_model_init wrote a valid `DwModel` here, whose asset the caller
    // keeps alive and unchanged while the model is used.
    Ok(unsafe { &(*model).model })
}

fn result(r: Result<(), i32>) -> i32 {
    match r {
        Ok(()) => DW_OK,
        Err(code) => code,
    }
}

/// The bytes a `DwModel` needs (16-byte aligned).
#[unsafe(no_mangle)]
pub extern "C" fn dw_model_size() -> usize {
    size_of::<DwModel>()
}

/// Validates the asset `asset[..asset_len]` (16-byte aligned) and writes a model borrowing it
/// into `model`. On error `model` is left as it was.
///
/// # Safety
/// `model` is NULL or points at [`dw_model_size`] writable bytes; `asset` is NULL or points at
/// `asset_len` readable bytes that stay alive and unchanged while the model is used.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_model_init(
    model: *mut DwModel,
    asset: *const u8,
    asset_len: usize,
) -> i32 {
    result((|| {
        if model.is_null() || asset.is_null() {
            return Err(DW_E_NULL);
        }
        if !(model as usize).is_multiple_of(ALIGN) {
            return Err(DW_E_STORAGE_MISALIGNED);
        }
        if asset_len > isize::MAX as usize {
            return Err(DW_E_LENGTH);
        }
        if overlap(&span(model, 1), &span(asset, asset_len)) {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: `asset` points at `asset_len` readable bytes that outlive the model and are
        // not written while it is used (the caller's contract), so the borrow may be 'static
        // for as long as the model is used.
        let bytes: &'static [u8] = unsafe { core::slice::from_raw_parts(asset, asset_len) };
        let m = Model::from_bytes(bytes).map_err(load_code)?;
        // SAFETY: `model` is non-NULL, 16-byte aligned and points at dw_model_size() writable
        // bytes that do not overlap the asset.
        unsafe {
            model.write(DwModel {
                tag: MODEL_TAG,
                model: m,
            })
        };
        Ok(())
    })())
}

/// The bytes one `DwState` of `model` needs (16-byte aligned); 0 for a NULL or
/// uninitialised model.
///
/// # Safety
/// `model` is NULL or points at [`dw_model_size`] readable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_state_size(model: *const DwModel) -> usize {
    // SAFETY: forwarded contract.
    unsafe { model_at(model) }.map_or(0, |m| m.state_len() * size_of::<Real>())
}

/// Puts the instance in `state[..state_size]` at rest for `model`.
///
/// # Safety
/// `model` as for [`dw_state_size`]; `state` is NULL or points at `state_size` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_state_init(
    model: *const DwModel,
    state: *mut DwState,
    state_size: usize,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        if state.is_null() {
            return Err(DW_E_NULL);
        }
        if !(state as usize).is_multiple_of(ALIGN) {
            return Err(DW_E_STORAGE_MISALIGNED);
        }
        let words = m.state_len();
        if state_size < words * size_of::<Real>() {
            return Err(load_code(LoadError::StorageTooSmall));
        }
        if overlap(
            &span(state, state_size),
            &span(m.bytes().as_ptr(), m.bytes().len()),
        ) || overlap(&span(state, state_size), &span(model, 1))
        {
            return Err(DW_E_OVERLAP);
        }
        let p = state.cast::<Real>();
        // SAFETY: `state` points at ≥ 4 · words writable bytes, aligned for f32 and apart
        // from the model and its asset; zeroing first makes every word an initialised f32.
        let storage = unsafe {
            core::ptr::write_bytes(p, 0, words);
            core::slice::from_raw_parts_mut(p, words)
        };
        State::new(m, storage).map(|_| ()).map_err(load_code)
    })())
}

/// The number of output nodes of `model` (3 displacement floats each); 0 for a NULL or
/// uninitialised model.
///
/// # Safety
/// `model` as for [`dw_state_size`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_output_count(model: *const DwModel) -> usize {
    // SAFETY: forwarded contract.
    unsafe { model_at(model) }.map_or(0, |m| m.output_node_count())
}

/// Advances `state` one step of `dt` seconds under the uniform `acceleration` plus, if
/// `node_forces_len` is not 0, forces on the stored nodes (3 per stored node), and writes the
/// output nodes' displacements (3 each) into `displacements`. On error neither the state nor
/// `displacements` changes.
///
/// # Safety
/// `model` as for [`dw_state_size`]; `state` is NULL or a state [`dw_state_init`] wrote for
/// a model of this asset; `acceleration` NULL or 3 readable floats; `node_forces` NULL or
/// `node_forces_len` readable floats; `displacements` NULL or `displacements_len` writable
/// floats.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn dw_step(
    model: *const DwModel,
    state: *mut DwState,
    dt: f32,
    acceleration: *const f32,
    node_forces: *const f32,
    node_forces_len: usize,
    displacements: *mut f32,
    displacements_len: usize,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        if state.is_null() || acceleration.is_null() || displacements.is_null() {
            return Err(DW_E_NULL);
        }
        if !(state as usize).is_multiple_of(ALIGN) {
            return Err(DW_E_STORAGE_MISALIGNED);
        }
        check_floats(acceleration, 3)?;
        check_floats(node_forces, node_forces_len)?;
        check_floats(displacements, displacements_len)?;
        if displacements_len != m.output_len() {
            return Err(step_code(StepError::OutputLength));
        }
        if node_forces_len != 0 && node_forces_len != m.force_len() {
            return Err(step_code(StepError::ForceLength));
        }
        // The header first: its CRC fixes the model, and so how many words the state has.
        // SAFETY: a state of any model is at least STATE_HEADER_WORDS f32 long (the caller's
        // contract: dw_state_init wrote it), aligned.
        let head = unsafe {
            core::slice::from_raw_parts(state.cast::<Real>().cast_const(), STATE_HEADER_WORDS)
        };
        match State::header_crc(head) {
            Some(crc) if crc == m.crc() => {}
            Some(_) => return Err(step_code(StepError::WrongModel)),
            None => return Err(load_code(LoadError::BadState)),
        }
        let words = m.state_len();
        let st = span(state.cast::<Real>().cast_const(), words);
        let out = span(displacements.cast_const(), displacements_len);
        let inputs = [
            span(acceleration, 3),
            span(node_forces, node_forces_len),
            span(m.bytes().as_ptr(), m.bytes().len()),
            span(model, 1),
        ];
        if overlap(&st, &out) || inputs.iter().any(|i| overlap(i, &st) || overlap(i, &out)) {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: the state carries this model's CRC, so it is the `words` f32 that
        // dw_state_init wrote for this model; every buffer is aligned, of the checked length
        // and apart from the others.
        let (storage, g, forces, out) = unsafe {
            (
                core::slice::from_raw_parts_mut(state.cast::<Real>(), words),
                [*acceleration, *acceleration.add(1), *acceleration.add(2)],
                (node_forces_len != 0)
                    .then(|| core::slice::from_raw_parts(node_forces, node_forces_len)),
                core::slice::from_raw_parts_mut(displacements, displacements_len),
            )
        };
        let mut state = State::attach(m, storage).map_err(load_code)?;
        let load = match forces {
            Some(f) => Load::uniform(g).with_forces(f),
            None => Load::uniform(g),
        };
        m.step(&mut state, dt, load, out).map_err(step_code)
    })())
}

/// Writes rest + displacement of every output node into `positions`: node k's x, y, z at
/// `positions[k * stride_floats ..]`, the other floats of each vertex untouched. `count` must
/// be [`dw_output_count`] and `positions` must hold `(count − 1) stride_floats + 3` floats.
///
/// # Safety
/// `model` as for [`dw_state_size`]; `displacements` NULL or `displacements_len` readable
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
/// `model` as for [`dw_state_size`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_render_vertex_count(model: *const DwModel) -> usize {
    // SAFETY: forwarded contract.
    unsafe { model_at(model) }.map_or(0, |m| m.render_vertex_count())
}

/// The number of render triangles of `model` (0 without a render mesh, or for a NULL or
/// uninitialised model).
///
/// # Safety
/// `model` as for [`dw_state_size`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_render_triangle_count(model: *const DwModel) -> usize {
    // SAFETY: forwarded contract.
    unsafe { model_at(model) }.map_or(0, |m| m.render_triangles().len() / 3)
}

/// The render triangles, 3 render-vertex indices each, counter-clockwise seen from outside:
/// a pointer into the asset (valid while it is), or NULL without a render mesh.
///
/// # Safety
/// `model` as for [`dw_state_size`].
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
/// `model` as for [`dw_state_size`]; `displacements` NULL or `len` readable floats; `out` NULL
/// or `(count − 1) stride_floats + 3` writable floats.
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
    let floats = count
        .checked_sub(1)
        .and_then(|c| c.checked_mul(stride))
        .and_then(|c| c.checked_add(3))
        .ok_or(DW_E_LENGTH)?;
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

/// A static, NUL-terminated description of `code`; never NULL (unknown codes get one too).
#[unsafe(no_mangle)]
pub extern "C" fn dw_error_string(code: i32) -> *const c_char {
    codes::describe(code).as_ptr()
}

#[cfg(test)]
mod tests;
