//! The step, whole or as its stages: projection of the load to the modal force, the modal
//! solve, ũ of the stored nodes, and the output (corrected with a network) over a range of
//! output nodes. `dw_step` is the four in order, bit for bit.

use crate::instance::{DwState, instance};
use crate::{
    DW_E_NULL, DW_E_OVERLAP, DW_E_STORAGE_MISALIGNED, DwModel, check_floats, model_at, overlap,
    result, span, step_code,
};
use core::ops::Range;
use deepwarp_runtime::{Load, Model, State, StepError};

/// The uniform `acceleration` plus, if `len` is not 0, the per-node `forces`.
///
/// # Safety
/// `acceleration` points at 3 readable floats; `forces` at `len` of them when `len` ≠ 0.
unsafe fn load<'f>(acceleration: *const f32, forces: *const f32, len: usize) -> Load<'f> {
    // SAFETY: the caller's contract.
    let g = unsafe { [*acceleration, *acceleration.add(1), *acceleration.add(2)] };
    match len {
        0 => Load::uniform(g),
        // SAFETY: the caller's contract.
        _ => Load::uniform(g).with_forces(unsafe { core::slice::from_raw_parts(forces, len) }),
    }
}

/// The bytes of the model and its asset, which every call reads.
fn model_spans(model: *const DwModel, m: &Model<'_>) -> [Range<usize>; 2] {
    [span(m.bytes().as_ptr(), m.bytes().len()), span(model, 1)]
}

/// The checks and the call that [`dw_step`] and [`dw_project`] share: a model, a state, the
/// load (`inputs` = the acceleration, 3 floats, and the per-node forces, `forces_len` of
/// them or none) and one output buffer `(out, out_len)` whose length must be `want(m).0`
/// (else `want(m).1`). Every pointer is checked for NULL and alignment, every length, and no
/// buffer may overlap another or the state, the model or its asset; then `call` runs on the
/// re-attached state.
///
/// # Safety
/// As [`dw_step`]: `model` and `state` valid or NULL, `inputs[0]` NULL or 3 readable floats,
/// `inputs[1]` NULL or `forces_len` readable floats, `out` NULL or `out_len` writable floats.
unsafe fn with_load(
    model: *const DwModel,
    state: *mut DwState,
    inputs: [*const f32; 2],
    forces_len: usize,
    (out, out_len): (*mut f32, usize),
    want: impl FnOnce(&Model<'_>) -> (usize, StepError),
    call: impl FnOnce(&Model<'_>, &mut State<'_>, Load<'_>, &mut [f32]) -> Result<(), StepError>,
) -> i32 {
    let [acceleration, node_forces] = inputs;
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        if state.is_null() || acceleration.is_null() || out.is_null() {
            return Err(DW_E_NULL);
        }
        if !(state as usize).is_multiple_of(crate::ALIGN) {
            return Err(DW_E_STORAGE_MISALIGNED);
        }
        check_floats(acceleration, 3)?;
        check_floats(node_forces, forces_len)?;
        check_floats(out, out_len)?;
        let (len, wrong) = want(m);
        if out_len != len {
            return Err(step_code(wrong));
        }
        if forces_len != 0 && forces_len != m.force_len() {
            return Err(step_code(StepError::ForceLength));
        }
        // SAFETY: forwarded contract.
        let inst = unsafe { instance(m, state) }?;
        let written = span(out.cast_const(), out_len);
        let [asset, model_bytes] = model_spans(model, m);
        let read = [
            span(acceleration, 3),
            span(node_forces, forces_len),
            asset,
            model_bytes,
            inst.prepared.clone(),
        ];
        let st = &inst.bytes;
        if overlap(st, &written) || read.iter().any(|i| overlap(i, st) || overlap(i, &written)) {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: every buffer is aligned, of the checked length and apart from the others;
        // the state's words are used by this call alone.
        let (mut state, load, out) = unsafe {
            (
                inst.state(m)?,
                load(acceleration, node_forces, forces_len),
                core::slice::from_raw_parts_mut(out, out_len),
            )
        };
        call(m, &mut state, load, out).map_err(step_code)
    })())
}

/// Advances `state` one step of `dt` seconds under the uniform `acceleration` plus, if
/// `node_forces_len` is not 0, forces on the stored nodes (3 per stored node), and writes the
/// output nodes' displacements (3 each) into `displacements`. On error neither the state nor
/// `displacements` changes.
///
/// # Safety
/// `model` as for [`crate::dw_state_size`]; `state` is NULL or a state
/// [`crate::dw_state_init`] or [`crate::dw_shared_state_init`] wrote for a model of this
/// asset; `acceleration` NULL or 3 readable floats; `node_forces` NULL or `node_forces_len`
/// readable floats; `displacements` NULL or `displacements_len` writable floats.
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
    // SAFETY: forwarded contract.
    unsafe {
        with_load(
            model,
            state,
            [acceleration, node_forces],
            node_forces_len,
            (displacements, displacements_len),
            |m| (m.output_len(), StepError::OutputLength),
            |m, state, load, out| m.step(state, dt, load, out),
        )
    }
}

/// Stage 1 of a step: the load — the uniform `acceleration` plus, if `node_forces_len` is not
/// 0, forces on the stored nodes (3 per stored node) — to the modal force, r floats into
/// `force` (`force_len` = [`crate::dw_mode_count`]). With warping the rotations come from the
/// state's ũ of the last step; with a network the state's cache of the load's features
/// follows the load's direction (so the state changes). On error neither the state nor
/// `force` changes.
///
/// # Safety
/// As [`dw_step`]; `force` NULL or `force_len` writable floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_project(
    model: *const DwModel,
    state: *mut DwState,
    acceleration: *const f32,
    node_forces: *const f32,
    node_forces_len: usize,
    force: *mut f32,
    force_len: usize,
) -> i32 {
    // SAFETY: forwarded contract.
    unsafe {
        with_load(
            model,
            state,
            [acceleration, node_forces],
            node_forces_len,
            (force, force_len),
            |m| (m.mode_count(), StepError::ForceModes),
            |m, state, load, force| m.project(state, &load, force),
        )
    }
}

/// Stage 2 of a step: one Newmark step of `dt` seconds of every mode under the modal force
/// `force` (r floats, `force_len` = [`crate::dw_mode_count`]; [`dw_project`]'s output).
/// Updates q, q̇, q̈ only if every mode's update is finite; on error the state is unchanged.
///
/// # Safety
/// `model` and `state` as for [`dw_step`]; `force` NULL or `force_len` readable floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_integrate(
    model: *const DwModel,
    state: *mut DwState,
    dt: f32,
    force: *const f32,
    force_len: usize,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        if state.is_null() || force.is_null() {
            return Err(DW_E_NULL);
        }
        if !(state as usize).is_multiple_of(crate::ALIGN) {
            return Err(DW_E_STORAGE_MISALIGNED);
        }
        check_floats(force, force_len)?;
        if force_len != m.mode_count() {
            return Err(step_code(StepError::ForceModes));
        }
        // SAFETY: forwarded contract.
        let inst = unsafe { instance(m, state) }?;
        if overlap(&span(force, force_len), &inst.bytes) {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: `force` is `force_len` readable floats apart from the state, whose words
        // are used by this call alone.
        let (mut state, force) = unsafe {
            (
                inst.state(m)?,
                core::slice::from_raw_parts(force, force_len),
            )
        };
        m.integrate(&mut state, dt, force).map_err(step_code)
    })())
}

/// Stage 3a of a step: ũ = Φ q of the stored nodes `first .. end` (of
/// [`crate::dw_stored_count`]) into the state, from the q of the last [`dw_integrate`]. With
/// warping or a network ([`crate::dw_keeps_linear_displacements`]) every stored node's ũ must
/// be written before [`dw_reconstruct_correct`], since the correction reads a node's
/// neighbours; otherwise the state keeps no ũ and a valid range does nothing. A range
/// reversed or past the stored nodes is `DW_E_NODE_RANGE`; on error the state is unchanged.
///
/// # Safety
/// `model` and `state` as for [`dw_step`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_reconstruct(
    model: *const DwModel,
    state: *mut DwState,
    first: usize,
    end: usize,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        // SAFETY: forwarded contract.
        let inst = unsafe { instance(m, state) }?;
        if first > end || end > m.stored_node_count() {
            return Err(step_code(StepError::NodeRange));
        }
        if !m.keeps_linear_displacements() {
            return Ok(());
        }
        // SAFETY: the state's words are used by this call alone.
        let mut state = unsafe { inst.state(m) }?;
        let (row_q, u) = state.reconstruct_parts();
        let u = u
            .get_mut(3 * first..3 * end)
            .ok_or(step_code(StepError::NodeRange))?;
        m.reconstruct(row_q, first..end, u).map_err(step_code)
    })())
}

/// Stage 3b of a step: the displacements of the output nodes `first .. end` (of
/// [`crate::dw_output_count`]) — ũ, corrected with a network — into `out`, 3 floats per
/// node of the range (`out_len` = 3 (end − first)), in output order; only those floats are
/// written. Two ranges that split `0 .. dw_output_count` give what one call over it gives,
/// which is [`dw_step`]'s output. Reads the state only. A range reversed, past the output
/// nodes or not matching `out_len` is `DW_E_NODE_RANGE`; on error nothing is written.
///
/// # Safety
/// `model` and `state` as for [`dw_step`]; `out` NULL or `out_len` writable floats.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_reconstruct_correct(
    model: *const DwModel,
    state: *mut DwState,
    first: usize,
    end: usize,
    out: *mut f32,
    out_len: usize,
) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        if out.is_null() {
            return Err(DW_E_NULL);
        }
        // SAFETY: forwarded contract.
        let inst = unsafe { instance(m, state) }?;
        check_floats(out, out_len)?;
        if first > end || end > m.output_node_count() || out_len != 3 * (end - first) {
            return Err(step_code(StepError::NodeRange));
        }
        let dst = span(out.cast_const(), out_len);
        let [asset, model_bytes] = model_spans(model, m);
        if [&inst.bytes, &inst.prepared, &asset, &model_bytes]
            .iter()
            .any(|r| overlap(r, &dst))
        {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: `out` is `out_len` writable floats apart from the state, whose words are
        // used by this call alone.
        let (state, out) = unsafe {
            (
                inst.state(m)?,
                core::slice::from_raw_parts_mut(out, out_len),
            )
        };
        m.reconstruct_correct(&state, first..end, out)
            .map_err(step_code)
    })())
}
