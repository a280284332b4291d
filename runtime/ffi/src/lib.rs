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
use deepwarp_runtime::{Load, LoadError, Model, Prepared, Real, State, StateView, StepError};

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

/// Words of one `DwState`: the runtime's state, then the model's prepared data (the widened
/// network weights), which each C instance keeps beside its state.
fn instance_len(m: &Model<'_>) -> usize {
    m.state_len() + m.prepared_len()
}

/// A new state of `m` at rest in `storage` ([`instance_len`] words).
fn new_state(m: &Model<'_>, storage: &mut [Real]) -> Result<(), i32> {
    let (head, tail) = storage.split_at_mut(m.state_len().min(storage.len()));
    let prepared = Prepared::new(m, tail).map_err(load_code)?;
    State::new(m, &prepared, head)
        .map(|_| ())
        .map_err(load_code)
}

/// The state [`new_state`] (and any steps since) left in `storage`, re-wrapped in O(1).
fn attach_state<'s>(m: &Model<'_>, storage: &'s mut [Real]) -> Result<State<'s>, i32> {
    let (head, tail) = storage.split_at_mut(m.state_len().min(storage.len()));
    let tail: &'s [Real] = tail;
    let prepared = Prepared::attach(m, tail).map_err(load_code)?;
    State::attach(m, &prepared, head).map_err(load_code)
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
    unsafe { model_at(model) }.map_or(0, |m| instance_len(m) * size_of::<Real>())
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
        let words = instance_len(m);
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
        new_state(m, storage)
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
        // SAFETY: forwarded contract.
        let st = unsafe { state_words(m, state) }?;
        let words = instance_len(m);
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
        let mut state = attach_state(m, storage)?;
        let load = match forces {
            Some(f) => Load::uniform(g).with_forces(f),
            None => Load::uniform(g),
        };
        m.step(&mut state, dt, load, out).map_err(step_code)
    })())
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

/// The words of the state at `state` for `m`, checked: non-NULL, aligned, carrying `m`'s
/// CRC in its header (so it is `instance_len(m)` words long).
///
/// # Safety
/// `state` is NULL or a state [`dw_state_init`] wrote (for any model).
unsafe fn state_words(m: &Model<'_>, state: *const DwState) -> Result<Range<usize>, i32> {
    if state.is_null() {
        return Err(DW_E_NULL);
    }
    if !(state as usize).is_multiple_of(ALIGN) {
        return Err(DW_E_STORAGE_MISALIGNED);
    }
    // The header first: its CRC fixes the model, and so how many words the state has.
    // SAFETY: a state of any model is at least STATE_HEADER_WORDS f32 long (the caller's
    // contract: dw_state_init wrote it), aligned.
    let head = unsafe { core::slice::from_raw_parts(state.cast::<Real>(), STATE_HEADER_WORDS) };
    match State::header_crc(head) {
        Some(crc) if crc == m.crc() => Ok(span(state.cast::<Real>(), instance_len(m))),
        Some(_) => Err(step_code(StepError::WrongModel)),
        None => Err(load_code(LoadError::BadState)),
    }
}

/// Whether the float buffers `outs` (each `len` long, NULL ones left out) overlap each other,
/// `state`, the model or its asset.
fn outputs_overlap(
    model: *const DwModel,
    m: &Model<'_>,
    state: &Range<usize>,
    outs: &[*mut Real],
    len: usize,
) -> bool {
    let fixed = [
        state.clone(),
        span(m.bytes().as_ptr(), m.bytes().len()),
        span(model, 1),
    ];
    let span_of = |p: *mut Real| (!p.is_null()).then(|| span(p.cast_const(), len));
    outs.iter().enumerate().any(|(k, &p)| {
        let Some(o) = span_of(p) else { return false };
        fixed.iter().any(|f| overlap(f, &o))
            || outs[k + 1..]
                .iter()
                .filter_map(|&other| span_of(other))
                .any(|other| overlap(&o, &other))
    })
}

/// Copies the modal state of `state` — q, q̇, q̈, r floats each — into whichever of `q`,
/// `velocities`, `accelerations` is not NULL (`len` = [`dw_mode_count`]). Reads the state
/// only. On error nothing is written.
///
/// # Safety
/// `model` as for [`dw_state_size`]; `state` NULL or a state [`dw_state_init`] wrote; each
/// buffer NULL or `len` writable floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_modal_state(
    model: *const DwModel,
    state: *const DwState,
    q: *mut f32,
    velocities: *mut f32,
    accelerations: *mut f32,
    len: usize,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        // SAFETY: forwarded contract.
        let words = unsafe { state_words(m, state) }?;
        let outs = [q, velocities, accelerations];
        for &p in outs.iter().filter(|p| !p.is_null()) {
            check_floats(p, len)?;
        }
        if len != m.mode_count() {
            return Err(step_code(StepError::StateLength));
        }
        if outputs_overlap(model, m, &words, &outs, len) {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: the state carries this model's CRC, so it is the state_len() words
        // dw_state_init wrote; read only, here and by the view.
        let storage = unsafe { core::slice::from_raw_parts(state.cast::<Real>(), instance_len(m)) };
        let view = StateView::attach(m, storage).map_err(load_code)?;
        let from = [view.q(), view.velocities(), view.accelerations()];
        for (&p, src) in outs.iter().zip(from) {
            if !p.is_null() {
                // SAFETY: `p` is `len` = r writable floats, aligned, apart from the state.
                unsafe { core::slice::from_raw_parts_mut(p, len) }.copy_from_slice(src);
            }
        }
        Ok(())
    })())
}

/// Replaces the modal state of `state` with q, q̇, q̈ (r floats each, `len` =
/// [`dw_mode_count`]), e.g. to start from a given pose or resume a saved simulation; ũ
/// follows the new q. With a period correction q̇ is that of unit modal masses. On error the
/// state is unchanged.
///
/// # Safety
/// `model` as for [`dw_state_size`]; `state` NULL or a state [`dw_state_init`] wrote; each
/// of `q`, `velocities`, `accelerations` NULL or `len` readable floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_set_modal_state(
    model: *const DwModel,
    state: *mut DwState,
    q: *const f32,
    velocities: *const f32,
    accelerations: *const f32,
    len: usize,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        // SAFETY: forwarded contract.
        let words = unsafe { state_words(m, state) }?;
        let ins = [q, velocities, accelerations];
        if ins.iter().any(|p| p.is_null()) {
            return Err(DW_E_NULL);
        }
        for &p in &ins {
            check_floats(p, len)?;
        }
        if len != m.mode_count() {
            return Err(step_code(StepError::StateLength));
        }
        if ins.iter().any(|&p| overlap(&span(p, len), &words)) {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: the state carries this model's CRC (state_len() words, apart from the
        // inputs, which are `len` readable floats each).
        let (storage, [q, v, a]) = unsafe {
            (
                core::slice::from_raw_parts_mut(state.cast::<Real>(), instance_len(m)),
                ins.map(|p| core::slice::from_raw_parts(p, len)),
            )
        };
        let mut state = attach_state(m, storage)?;
        state.set_state(m, q, v, a).map_err(step_code)
    })())
}

/// Puts `state` back at rest (q = q̇ = q̈ = 0), as [`dw_state_init`] left it.
///
/// # Safety
/// `model` as for [`dw_state_size`]; `state` NULL or a state [`dw_state_init`] wrote.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_reset(model: *const DwModel, state: *mut DwState) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        // SAFETY: forwarded contract.
        unsafe { state_words(m, state) }?;
        // SAFETY: the state carries this model's CRC: state_len() words.
        let storage =
            unsafe { core::slice::from_raw_parts_mut(state.cast::<Real>(), instance_len(m)) };
        let mut state = attach_state(m, storage)?;
        state.reset(m).map_err(step_code)
    })())
}

/// Writes the modal masses μ_j the last step used into `masses` (r floats, `len` =
/// [`dw_mode_count`]): all 1 without a period correction (`deepwarp build
/// --period-correction`), at rest and after [`dw_set_modal_state`]. The modal force the step
/// ended on is μ_j q̈_j + c_j q̇_j + λ_j q_j (c_j the step's damping; a whirl correction adds
/// its stiffness times μ_j to λ_j). Reads the state only. On error nothing is
/// written.
///
/// # Safety
/// `model` as for [`dw_state_size`]; `state` NULL or a state [`dw_state_init`] wrote;
/// `masses` NULL or `len` writable floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_modal_masses(
    model: *const DwModel,
    state: *const DwState,
    masses: *mut f32,
    len: usize,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        // SAFETY: forwarded contract.
        let words = unsafe { state_words(m, state) }?;
        if masses.is_null() {
            return Err(DW_E_NULL);
        }
        check_floats(masses, len)?;
        if len != m.mode_count() {
            return Err(step_code(StepError::StateLength));
        }
        if outputs_overlap(model, m, &words, &[masses], len) {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: as in dw_modal_state; `masses` is `len` writable floats apart from it.
        let (storage, out) = unsafe {
            (
                core::slice::from_raw_parts(state.cast::<Real>(), instance_len(m)),
                core::slice::from_raw_parts_mut(masses, len),
            )
        };
        let view = StateView::attach(m, storage).map_err(load_code)?;
        view.modal_masses(m, out).map_err(step_code)
    })())
}

/// Writes the modal energy ½ Σ μ_j q̇_j² + ½ Σ λ_j q_j² of `state` into `*energy`: the
/// kinetic plus strain energy of the linear modal body (what a step's damping removes and
/// its load puts in). Reads the state only. On error nothing is written.
///
/// # Safety
/// `model` as for [`dw_state_size`]; `state` NULL or a state [`dw_state_init`] wrote;
/// `energy` NULL or one writable float.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_modal_energy(
    model: *const DwModel,
    state: *const DwState,
    energy: *mut f32,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        // SAFETY: forwarded contract.
        let words = unsafe { state_words(m, state) }?;
        if energy.is_null() {
            return Err(DW_E_NULL);
        }
        check_floats(energy, 1)?;
        if outputs_overlap(model, m, &words, &[energy], 1) {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: as in dw_modal_state.
        let storage = unsafe { core::slice::from_raw_parts(state.cast::<Real>(), instance_len(m)) };
        let view = StateView::attach(m, storage).map_err(load_code)?;
        let e = view.modal_energy(m).map_err(step_code)?;
        // SAFETY: `energy` is one writable, aligned float apart from the state.
        unsafe { energy.write(e) };
        Ok(())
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
