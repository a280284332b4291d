//! # deepwarp-ffi
//!
//! The C ABI of the DeepWarp runtime (`include/deepwarp.h`): one read-only model borrowed in
//! place from the asset's bytes, shared by any number of instance states, every byte of both
//! in memory the caller allocates. No allocator and no `std`: each function is a thin, checked
//! wrapper over [`deepwarp_runtime::Model`], [`deepwarp_runtime::Prepared`] and
//! [`deepwarp_runtime::State`].
//!
//! ## Versions
//! [`dw_version`] gives the ABI version ([`DW_ABI_VERSION`], also `#define`d by the header:
//! major in the high 16 bits, minor in the low; a program runs with a library of the same
//! major and at least its minor) and the asset format version the library reads.
//!
//! ## Memory
//! - `DwModel`: [`dw_model_size`] bytes, 16-byte aligned. [`dw_model_init`] validates the
//!   asset completely and writes a model that borrows it: the asset's bytes must stay alive
//!   and unchanged while the model is used (zero copy).
//! - `DwPrepared`: [`dw_prepared_size`] bytes, 16-byte aligned, once per model.
//!   [`dw_prepared_init`] builds what every instance shares (the network's weights widened to
//!   f32); it is only read afterwards, by any number of states on any threads, and must
//!   outlive them unchanged.
//! - `DwState`, per instance, 16-byte aligned, one of two kinds (`instance` module):
//!   [`dw_shared_state_init`] ([`dw_shared_state_size`] bytes) makes one that borrows a
//!   `DwPrepared`; [`dw_state_init`] ([`dw_state_size`] bytes) one that keeps its own copy of
//!   the prepared words beside its state. Every other call takes either kind; each re-wraps
//!   the words in O(1) (their header carries the model's CRC, checked first).
//! - A `DwModel` and a `DwPrepared` may be read from several threads at once; a `DwState` by
//!   one thread at a time.
//!
//! ## The step and its stages
//! [`dw_step`] is, bit for bit, [`dw_project`] (the load to the modal force, r floats of the
//! caller's), [`dw_integrate`] (the modal Newmark step), [`dw_reconstruct`] over every stored
//! node (when [`dw_keeps_linear_displacements`]) and [`dw_reconstruct_correct`] over every
//! output node; the last two take node ranges, so an engine can split that work into pieces
//! (one at a time per state, as every call on a `DwState`).
//!
//! ## Checks
//! Every pointer is checked for NULL and alignment (16 for the model, prepared and states, 4
//! for float buffers), every length and node range against the model, and buffers a call
//! writes must not overlap anything else it is given or reaches (a shared state's prepared).
//! A refused call returns a negative code and changes nothing; [`dw_error_string`] names it.
//! Codes map one to one onto the runtime's `LoadError` and `StepError` variants, plus the
//! boundary's own (`DW_E_NULL` …).
//!
//! ## Panics
//! The wrappers have no panicking path (slices are formed from checked lengths, the runtime
//! never panics after a successful load). Built with `--profile ffi`, panics abort; were one to
//! happen anyway, the handler calls the C library's `abort()`, so no unwinding ever crosses
//! the boundary.

#![cfg_attr(not(test), no_std)]

use core::ffi::c_char;
use core::ops::Range;
use deepwarp_runtime::{Model, Real};

mod codes;
mod instance;
mod modal;
mod render;
mod step;
pub use codes::*;
pub use instance::{
    DwPrepared, DwState, dw_prepared_init, dw_prepared_size, dw_shared_state_init,
    dw_shared_state_size, dw_state_init, dw_state_size,
};
pub use modal::{dw_modal_energy, dw_modal_masses, dw_modal_state, dw_reset, dw_set_modal_state};
pub use render::{
    dw_positions, dw_render_normals, dw_render_positions, dw_render_triangle_count,
    dw_render_triangles, dw_render_vertex_count,
};
pub use step::{dw_integrate, dw_project, dw_reconstruct, dw_reconstruct_correct, dw_step};

/// The ABI's major version: changed by any change a program built against an older header
/// could trip on (a signature, a meaning, a code, a layout).
pub const DW_ABI_VERSION_MAJOR: u32 = 1;
/// The ABI's minor version: raised by additions (new functions, new codes).
pub const DW_ABI_VERSION_MINOR: u32 = 0;
/// `DW_ABI_VERSION_MAJOR << 16 | DW_ABI_VERSION_MINOR`, as the header's `DW_ABI_VERSION`.
pub const DW_ABI_VERSION: u32 = DW_ABI_VERSION_MAJOR << 16 | DW_ABI_VERSION_MINOR;

/// Opaque to C: a validated model, borrowing its asset. [`dw_model_size`] bytes.
#[repr(C, align(16))]
#[derive(Debug)]
pub struct DwModel {
    tag: u64,
    model: Model<'static>,
}

/// Marks memory [`dw_model_init`] has written ("DWMODEL1").
const MODEL_TAG: u64 = u64::from_le_bytes(*b"DWMODEL1");

/// The alignment the model, the prepared, the states and (so that they can be `Aligned`
/// arrays) assets need.
pub(crate) const ALIGN: usize = 16;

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
pub(crate) fn span<T>(p: *const T, len: usize) -> Range<usize> {
    let start = p as usize;
    start..start.saturating_add(len.saturating_mul(size_of::<T>()))
}

/// Whether two byte ranges share a byte.
pub(crate) fn overlap(a: &Range<usize>, b: &Range<usize>) -> bool {
    a.start < b.end && b.start < a.end && !a.is_empty() && !b.is_empty()
}

/// A float buffer of `len` elements at `p`: NULL only when empty, aligned, of a size a slice
/// can have.
pub(crate) fn check_floats(p: *const Real, len: usize) -> Result<(), i32> {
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
pub(crate) unsafe fn model_at<'m>(model: *const DwModel) -> Result<&'m Model<'static>, i32> {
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

/// The return code of a call's result.
pub(crate) fn result(r: Result<(), i32>) -> i32 {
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

/// The number of modes r of `model` (the length of each modal buffer below); 0 for a NULL
/// or uninitialised model.
///
/// # Safety
/// `model` as for [`dw_state_size`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_mode_count(model: *const DwModel) -> usize {
    // SAFETY: forwarded contract.
    unsafe { model_at(model) }.map_or(0, |m| m.mode_count())
}

/// The number of stored nodes of `model` (the nodes whose ũ a state keeps, and which take
/// per-node forces, 3 floats each); 0 for a NULL or uninitialised model.
///
/// # Safety
/// `model` as for [`dw_state_size`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_stored_count(model: *const DwModel) -> usize {
    // SAFETY: forwarded contract.
    unsafe { model_at(model) }.map_or(0, |m| m.stored_node_count())
}

/// 1 if states of `model` keep ũ of every stored node (warping or a network), so that
/// [`dw_reconstruct`] over every stored node must precede [`dw_reconstruct_correct`]; 0 if
/// not, or for a NULL or uninitialised model.
///
/// # Safety
/// `model` as for [`dw_state_size`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_keeps_linear_displacements(model: *const DwModel) -> i32 {
    // SAFETY: forwarded contract.
    unsafe { model_at(model) }.map_or(0, |m| i32::from(m.keeps_linear_displacements()))
}

/// Writes the ABI version ([`DW_ABI_VERSION`]) into `*abi` and the asset format version this
/// library reads into `*asset_format`, each unless NULL; an engine compares them with the
/// header's `DW_ABI_VERSION` and its assets at start. On error nothing is written.
///
/// # Safety
/// `abi` and `asset_format` are each NULL or one writable `u32`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_version(abi: *mut u32, asset_format: *mut u32) -> i32 {
    result((|| {
        if [abi, asset_format].iter().any(|p| !p.is_aligned()) {
            return Err(DW_E_STORAGE_MISALIGNED);
        }
        if !abi.is_null() && abi == asset_format {
            return Err(DW_E_OVERLAP);
        }
        let values = [
            (abi, DW_ABI_VERSION),
            (
                asset_format,
                u32::from(deepwarp_runtime::ASSET_FORMAT_VERSION),
            ),
        ];
        for (p, v) in values {
            if !p.is_null() {
                // SAFETY: `p` is one writable, aligned u32 (the caller's contract), apart
                // from the other.
                unsafe { p.write(v) };
            }
        }
        Ok(())
    })())
}

/// A static, NUL-terminated description of `code`; never NULL (unknown codes get one too).
#[unsafe(no_mangle)]
pub extern "C" fn dw_error_string(code: i32) -> *const c_char {
    codes::describe(code).as_ptr()
}

#[cfg(test)]
mod tests;
