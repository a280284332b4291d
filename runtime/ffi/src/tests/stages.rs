//! The step's stages through the C ABI: in order they give `dw_step` bit for bit, output
//! ranges compose, and a bad range or modal buffer is refused with nothing written.

use super::*;

/// Stages 1–3a of one step of the state at `sp` under `g` (and `forces`, if any), `r` modes,
/// the stored nodes in the ranges `stored`.
fn stages_to_reconstruct(
    mp: *const DwModel,
    sp: *mut DwState,
    g: [f32; 3],
    forces: &[f32],
    r: usize,
    stored: &[(usize, usize)],
) {
    let mut force = vec![0.0f32; r];
    // SAFETY (test): buffers of the lengths given.
    unsafe {
        let fp = if forces.is_empty() {
            core::ptr::null()
        } else {
            forces.as_ptr()
        };
        let rc = dw_project(mp, sp, g.as_ptr(), fp, forces.len(), force.as_mut_ptr(), r);
        assert_eq!(rc, DW_OK);
        assert_eq!(dw_integrate(mp, sp, 0.01, force.as_ptr(), r), DW_OK);
        for &(first, end) in stored {
            assert_eq!(dw_reconstruct(mp, sp, first, end), DW_OK);
        }
    }
}

/// dw_reconstruct_correct of output nodes `first .. end` into `out`.
fn correct(mp: *const DwModel, sp: *mut DwState, first: usize, end: usize, out: &mut [f32]) -> i32 {
    // SAFETY (test): `out` is `out.len()` writable floats.
    unsafe { dw_reconstruct_correct(mp, sp, first, end, out.as_mut_ptr(), out.len()) }
}

#[test]
fn stages_in_order_are_the_step_bit_for_bit() {
    for warping in [false, true] {
        let mut a = asset_with(1.0, warping, false);
        let mut m = model(&mut a);
        let mp = m.ptr().cast::<DwModel>();
        // SAFETY (test): an initialised model.
        let (r, n, stored, keeps) = unsafe {
            (
                dw_mode_count(mp),
                dw_output_count(mp),
                dw_stored_count(mp),
                dw_keeps_linear_displacements(mp),
            )
        };
        assert_eq!((r, n, stored), (2, 2, 4));
        assert_eq!(keeps, i32::from(warping));
        let mut whole = state(&mut m);
        let mut staged = state(&mut m);
        let forces = [0.25f32; 12];
        let (mut u, mut w) = (vec![0.0f32; 3 * n], vec![0.0f32; 3 * n]);
        for k in 0..30 {
            let g = [0.0f32, -9.81, 0.5 * k as f32];
            let f: &[f32] = if k % 3 == 0 { &forces } else { &[] };
            let fp = if f.is_empty() {
                core::ptr::null()
            } else {
                f.as_ptr()
            };
            // SAFETY (test): buffers of the lengths given.
            let rc = unsafe {
                dw_step(
                    mp,
                    whole.ptr().cast(),
                    0.01,
                    g.as_ptr(),
                    fp,
                    f.len(),
                    u.as_mut_ptr(),
                    u.len(),
                )
            };
            assert_eq!(rc, DW_OK);
            let sp = staged.ptr().cast::<DwState>();
            // The stored nodes in two ranges, one of them empty.
            stages_to_reconstruct(mp, sp, g, f, r, &[(0, 3), (3, 3), (3, 4)]);
            assert_eq!(correct(mp, sp, 0, n, &mut w), DW_OK);
            assert_eq!(u, w, "warping {warping}, step {k}");
            assert_eq!(
                whole.0, staged.0,
                "warping {warping}, step {k}: states differ"
            );
            // Two halves of the output give the same as one call.
            let mut halves = vec![0.0f32; 3 * n];
            let (lo, hi) = halves.split_at_mut(3);
            assert_eq!(correct(mp, sp, 0, 1, lo), DW_OK);
            assert_eq!(correct(mp, sp, 1, n, hi), DW_OK);
            assert_eq!(halves, w);
        }
        assert!(u.iter().any(|x| *x != 0.0));
    }
}

#[test]
fn refused_stage_calls_change_nothing() {
    let mut a = asset_with(1.0, true, false);
    let mut m = model(&mut a);
    let mp = m.ptr().cast::<DwModel>();
    let mut s = state(&mut m);
    let sp = s.ptr().cast::<DwState>();
    let g = [0.0f32, -9.81, 0.0];
    stages_to_reconstruct(mp, sp, g, &[], 2, &[(0, 4)]);
    let mut out = vec![9.0f32; 6];
    assert_eq!(correct(mp, sp, 0, 2, &mut out), DW_OK);
    let (before, out_before) = (s.0.clone(), out.clone());
    let mut force = [5.0f32; 3];
    let fp = force.as_mut_ptr();
    let nan = [f32::NAN, 0.0];
    let inside = sp.cast::<f32>().wrapping_add(20);
    let op = out.as_mut_ptr();
    let null = core::ptr::null_mut::<f32>();
    let mut other_asset = asset_with(2.0, true, false);
    let mut other_model = model(&mut other_asset);
    let mut other = state(&mut other_model);
    let other = other.ptr().cast::<DwState>();
    // SAFETY (test): every call below passes memory of the sizes it names, or NULL.
    unsafe {
        let cases = [
            (
                DW_E_FORCE_MODES,
                "project: force of 3",
                dw_project(mp, sp, g.as_ptr(), core::ptr::null(), 0, fp, 3),
            ),
            (
                DW_E_FORCE_LENGTH,
                "project: short node forces",
                dw_project(mp, sp, g.as_ptr(), fp, 3, fp, 2),
            ),
            (
                DW_E_NULL,
                "project: NULL force",
                dw_project(mp, sp, g.as_ptr(), core::ptr::null(), 0, null, 2),
            ),
            (
                DW_E_OVERLAP,
                "project: force inside the state",
                dw_project(mp, sp, g.as_ptr(), core::ptr::null(), 0, inside, 2),
            ),
            (
                DW_E_WRONG_MODEL,
                "project: a state of another model",
                dw_project(mp, other, g.as_ptr(), core::ptr::null(), 0, fp, 2),
            ),
            (
                DW_E_FORCE_MODES,
                "integrate: force of 1",
                dw_integrate(mp, sp, 0.01, fp, 1),
            ),
            (
                DW_E_BAD_TIME_STEP,
                "integrate: dt = 0",
                dw_integrate(mp, sp, 0.0, fp, 2),
            ),
            (
                DW_E_OVERFLOW,
                "integrate: NaN force",
                dw_integrate(mp, sp, 0.01, nan.as_ptr(), 2),
            ),
            (
                DW_E_OVERLAP,
                "integrate: force inside the state",
                dw_integrate(mp, sp, 0.01, inside, 2),
            ),
            (
                DW_E_NODE_RANGE,
                "reconstruct: reversed",
                dw_reconstruct(mp, sp, 3, 1),
            ),
            (
                DW_E_NODE_RANGE,
                "reconstruct: past the stored nodes",
                dw_reconstruct(mp, sp, 2, 5),
            ),
            (
                DW_E_NULL,
                "reconstruct: NULL state",
                dw_reconstruct(mp, core::ptr::null_mut(), 0, 4),
            ),
            (
                DW_E_NODE_RANGE,
                "correct: reversed",
                dw_reconstruct_correct(mp, sp, 2, 1, op, 3),
            ),
            (
                DW_E_NODE_RANGE,
                "correct: reversed, empty buffer",
                dw_reconstruct_correct(mp, sp, 2, 1, op, 0),
            ),
            (
                DW_E_NODE_RANGE,
                "correct: past the output nodes",
                dw_reconstruct_correct(mp, sp, 1, 3, op, 6),
            ),
            (
                DW_E_NODE_RANGE,
                "correct: buffer not 3 per node",
                dw_reconstruct_correct(mp, sp, 0, 2, op, 5),
            ),
            (
                DW_E_NULL,
                "correct: NULL out",
                dw_reconstruct_correct(mp, sp, 0, 2, null, 6),
            ),
            (
                DW_E_STORAGE_MISALIGNED,
                "correct: misaligned out",
                dw_reconstruct_correct(mp, sp, 0, 1, op.cast::<u8>().add(1).cast(), 3),
            ),
            (
                DW_E_OVERLAP,
                "correct: out inside the state",
                dw_reconstruct_correct(mp, sp, 0, 2, inside, 6),
            ),
            (
                DW_E_WRONG_MODEL,
                "correct: a state of another model",
                dw_reconstruct_correct(mp, other, 0, 2, op, 6),
            ),
        ];
        for (want, what, got) in cases {
            assert_eq!(got, want, "{what}");
        }
    }
    assert_eq!(s.0, before, "a refused stage changed the state");
    assert_eq!(out, out_before, "a refused stage wrote the output");
    assert_eq!(force, [5.0; 3], "a refused projection wrote the force");
}

#[test]
fn reconstruct_without_kept_displacements_checks_the_range_and_does_nothing() {
    let mut a = asset(1.0);
    let mut m = model(&mut a);
    let mp = m.ptr().cast::<DwModel>();
    let mut s = state(&mut m);
    let sp = s.ptr().cast::<DwState>();
    let before = s.0.clone();
    // SAFETY (test): an initialised model and state.
    unsafe {
        assert_eq!(dw_keeps_linear_displacements(mp), 0);
        assert_eq!(dw_reconstruct(mp, sp, 0, 4), DW_OK);
        assert_eq!(dw_reconstruct(mp, sp, 4, 4), DW_OK);
        assert_eq!(dw_reconstruct(mp, sp, 1, 0), DW_E_NODE_RANGE);
        assert_eq!(dw_reconstruct(mp, sp, 0, 5), DW_E_NODE_RANGE);
    }
    assert_eq!(s.0, before);
}
