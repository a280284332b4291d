//! The modal state of an instance: reading q, q̇, q̈, the modal masses and energy, setting a
//! pose, and the reset.

use crate::instance::{DwState, Instance, instance};
use crate::{DW_E_NULL, DW_E_OVERLAP, DwModel, check_floats, model_at, overlap, result, span};
use deepwarp_runtime::{Model, Real, StepError};

use crate::step_code;

/// Whether the float buffers `outs` (each `len` long, NULL ones left out) overlap each other,
/// the state, the prepared words it borrows, the model or its asset.
fn outputs_overlap(
    model: *const DwModel,
    m: &Model<'_>,
    inst: &Instance,
    outs: &[*mut Real],
    len: usize,
) -> bool {
    let fixed = [
        inst.bytes.clone(),
        inst.prepared.clone(),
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
/// `velocities`, `accelerations` is not NULL (`len` = [`crate::dw_mode_count`]). Reads the
/// state only. On error nothing is written.
///
/// # Safety
/// `model` as for [`crate::dw_state_size`]; `state` NULL or a state [`crate::dw_state_init`]
/// or [`crate::dw_shared_state_init`] wrote; each buffer NULL or `len` writable floats.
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
        let inst = unsafe { instance(m, state) }?;
        let outs = [q, velocities, accelerations];
        for &p in outs.iter().filter(|p| !p.is_null()) {
            check_floats(p, len)?;
        }
        if len != m.mode_count() {
            return Err(step_code(StepError::StateLength));
        }
        if outputs_overlap(model, m, &inst, &outs, len) {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: read only, here and by the view.
        let view = unsafe { inst.view(m) }?;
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
/// [`crate::dw_mode_count`]), e.g. to start from a given pose or resume a saved simulation;
/// ũ follows the new q. With a period correction q̇ is that of unit modal masses. On error
/// the state is unchanged.
///
/// # Safety
/// `model` as for [`crate::dw_state_size`]; `state` as for [`dw_modal_state`]; each of `q`,
/// `velocities`, `accelerations` NULL or `len` readable floats.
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
        let inst = unsafe { instance(m, state) }?;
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
        if ins.iter().any(|&p| overlap(&span(p, len), &inst.bytes)) {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: the inputs are `len` readable floats each, apart from the state; the
        // state's words are used by this call alone.
        let (mut state, [q, v, a]) = unsafe {
            (
                inst.state(m)?,
                ins.map(|p| core::slice::from_raw_parts(p, len)),
            )
        };
        state.set_state(m, q, v, a).map_err(step_code)
    })())
}

/// Puts `state` back at rest (q = q̇ = q̈ = 0), as its init left it.
///
/// # Safety
/// `model` as for [`crate::dw_state_size`]; `state` as for [`dw_modal_state`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dw_reset(model: *const DwModel, state: *mut DwState) -> i32 {
    result((|| {
        // SAFETY: forwarded contract.
        let m = unsafe { model_at(model) }?;
        // SAFETY: forwarded contract; the state's words are used by this call alone.
        let mut state = unsafe { instance(m, state)?.state(m) }?;
        state.reset(m).map_err(step_code)
    })())
}

/// Writes the modal masses μ_j the last step used into `masses` (r floats, `len` =
/// [`crate::dw_mode_count`]): all 1 without a period correction (`deepwarp build
/// --period-correction`), at rest and after [`dw_set_modal_state`]. The modal force the step
/// ended on is μ_j q̈_j + c_j q̇_j + λ_j q_j (c_j the step's damping; a whirl correction adds
/// its stiffness times μ_j to λ_j). Reads the state only. On error nothing is
/// written.
///
/// # Safety
/// `model` as for [`crate::dw_state_size`]; `state` as for [`dw_modal_state`]; `masses` NULL
/// or `len` writable floats.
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
        let inst = unsafe { instance(m, state) }?;
        if masses.is_null() {
            return Err(DW_E_NULL);
        }
        check_floats(masses, len)?;
        if len != m.mode_count() {
            return Err(step_code(StepError::StateLength));
        }
        if outputs_overlap(model, m, &inst, &[masses], len) {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: as in dw_modal_state; `masses` is `len` writable floats apart from it.
        let (view, out) = unsafe { (inst.view(m)?, core::slice::from_raw_parts_mut(masses, len)) };
        view.modal_masses(m, out).map_err(step_code)
    })())
}

/// Writes the modal energy ½ Σ μ_j q̇_j² + ½ Σ λ_j q_j² of `state` into `*energy`: the
/// kinetic plus strain energy of the linear modal body (what a step's damping removes and
/// its load puts in). Reads the state only. On error nothing is written.
///
/// # Safety
/// `model` as for [`crate::dw_state_size`]; `state` as for [`dw_modal_state`]; `energy` NULL
/// or one writable float.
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
        let inst = unsafe { instance(m, state) }?;
        if energy.is_null() {
            return Err(DW_E_NULL);
        }
        check_floats(energy, 1)?;
        if outputs_overlap(model, m, &inst, &[energy], 1) {
            return Err(DW_E_OVERLAP);
        }
        // SAFETY: as in dw_modal_state.
        let e = unsafe { inst.view(m) }?
            .modal_energy(m)
            .map_err(step_code)?;
        // SAFETY: `energy` is one writable, aligned float apart from the state.
        unsafe { energy.write(e) };
        Ok(())
    })())
}
