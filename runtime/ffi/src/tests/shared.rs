//! States made against a shared `DwPrepared`: they step as inline states do, bit for bit, and
//! every misuse of the prepared is refused with nothing written.

use super::*;

/// A prepared of the model at `mp`.
fn prepared(mp: *const DwModel) -> Buf {
    // SAFETY (test): an initialised model.
    let size = unsafe { dw_prepared_size(mp) };
    let mut p = Buf::new(size);
    // SAFETY (test): `size` writable bytes.
    assert_eq!(unsafe { dw_prepared_init(mp, p.ptr().cast(), size) }, DW_OK);
    p
}

/// A state of the model at `mp` against the prepared at `pp`.
fn shared_state(mp: *const DwModel, pp: *const DwPrepared) -> Buf {
    // SAFETY (test): an initialised model.
    let size = unsafe { dw_shared_state_size(mp) };
    let mut s = Buf::new(size);
    // SAFETY (test): `size` writable bytes; a prepared of this model.
    assert_eq!(
        unsafe { dw_shared_state_init(mp, pp, s.ptr().cast(), size) },
        DW_OK
    );
    s
}

/// One dw_step of the state at `sp` under `g`, into `u`.
fn step(mp: *const DwModel, sp: *mut DwState, g: [f32; 3], u: &mut [f32]) -> i32 {
    // SAFETY (test): buffers of the lengths given.
    unsafe {
        dw_step(
            mp,
            sp,
            0.01,
            g.as_ptr(),
            core::ptr::null(),
            0,
            u.as_mut_ptr(),
            u.len(),
        )
    }
}

#[test]
fn sizes_of_the_two_kinds() {
    let mut a = asset_with(1.0, true, false);
    let mut m = model(&mut a);
    let mp = m.ptr().cast::<DwModel>();
    let reference = Model::from_bytes(a.bytes()).unwrap();
    // SAFETY (test): an initialised model, then NULL.
    unsafe {
        assert_eq!(
            dw_state_size(mp),
            4 * (reference.state_len() + reference.prepared_len())
        );
        assert_eq!(dw_shared_state_size(mp), 16 + 4 * reference.state_len());
        assert_eq!(dw_prepared_size(mp), 16 + 4 * reference.prepared_len());
        assert_eq!(dw_shared_state_size(core::ptr::null()), 0);
        assert_eq!(dw_prepared_size(core::ptr::null()), 0);
    }
}

#[test]
fn shared_states_step_as_inline_states() {
    let mut a = asset_with(1.0, true, false);
    let mut m = model(&mut a);
    let mp = m.ptr().cast::<DwModel>();
    let mut p = prepared(mp);
    let pp = p.ptr().cast::<DwPrepared>();
    let loads = [[0.0f32, -9.81, 0.0], [3.0, 0.0, -1.0], [0.0, 0.0, 5.0]];
    let mut inline: Vec<Buf> = loads.iter().map(|_| state(&mut m)).collect();
    let mut shared: Vec<Buf> = loads.iter().map(|_| shared_state(mp, pp)).collect();
    let (mut u, mut w) = (vec![0.0f32; 6], vec![0.0f32; 6]);
    for k in 0..40 {
        for ((g, i), s) in loads.iter().zip(&mut inline).zip(&mut shared) {
            assert_eq!(step(mp, i.ptr().cast(), *g, &mut u), DW_OK);
            assert_eq!(step(mp, s.ptr().cast(), *g, &mut w), DW_OK);
            assert_eq!(u, w, "step {k}");
            let (mi, ms) = (modal(mp, i.ptr().cast(), 2), modal(mp, s.ptr().cast(), 2));
            assert_eq!(mi, ms, "step {k}");
        }
    }
    assert!(u.iter().any(|x| *x != 0.0));
    // The prepared is only read.
    let before = p.0.clone();
    assert_eq!(step(mp, shared[0].ptr().cast(), loads[0], &mut w), DW_OK);
    assert_eq!(p.0, before);
}

#[test]
fn a_copied_shared_state_steps_as_the_original() {
    let mut a = asset_with(1.0, true, false);
    let mut m = model(&mut a);
    let mp = m.ptr().cast::<DwModel>();
    let mut p = prepared(mp);
    let mut s = shared_state(mp, p.ptr().cast());
    let g = [0.0f32, -9.81, 2.0];
    let (mut u, mut w) = (vec![0.0f32; 6], vec![0.0f32; 6]);
    for _ in 0..5 {
        assert_eq!(step(mp, s.ptr().cast(), g, &mut u), DW_OK);
    }
    let mut copy = Buf(s.0.clone());
    for _ in 0..5 {
        assert_eq!(step(mp, s.ptr().cast(), g, &mut u), DW_OK);
        assert_eq!(step(mp, copy.ptr().cast(), g, &mut w), DW_OK);
        assert_eq!(u, w);
    }
}

#[test]
fn refused_prepared_and_shared_state_inits_change_nothing() {
    let mut a = asset_with(1.0, true, false);
    let mut m = model(&mut a);
    let mp = m.ptr().cast::<DwModel>();
    let mut b = asset_with(2.0, true, false);
    let mut other = model(&mut b);
    let op = other.ptr().cast::<DwModel>();
    // SAFETY (test): initialised models.
    let (size, state_size) = unsafe { (dw_prepared_size(mp), dw_shared_state_size(mp)) };

    // dw_prepared_init.
    let mut raw = Buf::new(size + 64);
    raw.0.fill(u128::MAX);
    let rp = raw.ptr();
    // SAFETY (test): memory of the sizes named, or NULL; the overlapping prepared lies in
    // the model's own asset, which is refused before anything is written.
    unsafe {
        assert_eq!(dw_prepared_init(mp, core::ptr::null_mut(), size), DW_E_NULL);
        assert_eq!(
            dw_prepared_init(core::ptr::null(), rp.cast(), size),
            DW_E_NULL
        );
        assert_eq!(
            dw_prepared_init(mp, rp.add(8).cast(), size),
            DW_E_STORAGE_MISALIGNED
        );
        assert_eq!(
            dw_prepared_init(mp, rp.cast(), size - 4),
            DW_E_STORAGE_TOO_SMALL
        );
        assert_eq!(dw_prepared_init(mp, a.ptr().cast(), a.len), DW_E_OVERLAP);
    }
    assert!(raw.0.iter().all(|&w| w == u128::MAX));

    // dw_shared_state_init.
    let mut p = prepared(mp);
    let pp = p.ptr().cast::<DwPrepared>();
    let mut foreign = prepared(op);
    let zeroed = Buf::new(size);
    let mut s = Buf::new(state_size + 64);
    s.0.fill(u128::MAX);
    let sp = s.ptr();
    // A prepared with room for a state after it: the state inside it overlaps.
    let mut big = Buf::new(size + state_size + 64);
    // SAFETY (test): `size` writable bytes at its start.
    assert_eq!(
        unsafe { dw_prepared_init(mp, big.ptr().cast(), size) },
        DW_OK
    );
    let bp = big.ptr();
    // SAFETY (test): as above.
    unsafe {
        let cases = [
            (
                DW_E_NULL,
                "NULL state",
                dw_shared_state_init(mp, pp, core::ptr::null_mut(), state_size),
            ),
            (
                DW_E_NULL,
                "NULL prepared",
                dw_shared_state_init(mp, core::ptr::null(), sp.cast(), state_size),
            ),
            (
                DW_E_NULL,
                "NULL model",
                dw_shared_state_init(core::ptr::null(), pp, sp.cast(), state_size),
            ),
            (
                DW_E_STORAGE_MISALIGNED,
                "misaligned state",
                dw_shared_state_init(mp, pp, sp.add(4).cast(), state_size),
            ),
            (
                DW_E_STORAGE_MISALIGNED,
                "misaligned prepared",
                dw_shared_state_init(mp, pp.cast::<u8>().add(8).cast(), sp.cast(), state_size),
            ),
            (
                DW_E_STORAGE_TOO_SMALL,
                "short state",
                dw_shared_state_init(mp, pp, sp.cast(), state_size - 4),
            ),
            (
                DW_E_WRONG_PREPARED,
                "a prepared of another model",
                dw_shared_state_init(mp, foreign.ptr().cast(), sp.cast(), state_size),
            ),
            (
                DW_E_WRONG_PREPARED,
                "a prepared never written",
                dw_shared_state_init(mp, zeroed.0.as_ptr().cast(), sp.cast(), state_size),
            ),
            (
                DW_E_OVERLAP,
                "the state inside its prepared",
                dw_shared_state_init(mp, bp.cast(), bp.add(16).cast(), state_size),
            ),
            (
                DW_E_OVERLAP,
                "the state over the asset",
                dw_shared_state_init(mp, pp, a.ptr().cast(), state_size),
            ),
        ];
        for (want, what, got) in cases {
            assert_eq!(got, want, "{what}");
        }
    }
    assert!(s.0.iter().all(|&w| w == u128::MAX));
}

#[test]
fn a_shared_state_whose_prepared_changed_is_refused() {
    let mut a = asset_with(1.0, true, false);
    let mut m = model(&mut a);
    let mp = m.ptr().cast::<DwModel>();
    let mut b = asset_with(2.0, true, false);
    let mut other = model(&mut b);
    let op = other.ptr().cast::<DwModel>();
    let mut p = prepared(mp);
    let pp = p.ptr();
    let mut s = shared_state(mp, pp.cast());
    let mut u = vec![0.0f32; 6];
    assert_eq!(step(mp, s.ptr().cast(), [0.0, -9.81, 0.0], &mut u), DW_OK);
    let (before, u_before) = (s.0.clone(), u.clone());

    // Prepared again for the other model (the same size): the CRC no longer matches.
    // SAFETY (test): the prepared's own bytes.
    let size = unsafe { dw_prepared_size(op) };
    // SAFETY (test): as above.
    assert_eq!(unsafe { dw_prepared_init(op, pp.cast(), size) }, DW_OK);
    assert_eq!(
        step(mp, s.ptr().cast(), [0.0, -9.81, 0.0], &mut u),
        DW_E_WRONG_PREPARED
    );
    // Overwritten: no prepared head at all.
    p.0.fill(0);
    assert_eq!(
        step(mp, s.ptr().cast(), [0.0, -9.81, 0.0], &mut u),
        DW_E_WRONG_PREPARED
    );
    assert_eq!(s.0, before);
    assert_eq!(u, u_before);

    // Which model a state belongs to is checked before its prepared is read.
    let mut q = [0.0f32; 2];
    // SAFETY (test): two writable floats.
    let rc = unsafe {
        dw_modal_state(
            op,
            s.ptr().cast(),
            q.as_mut_ptr(),
            core::ptr::null_mut(),
            core::ptr::null_mut(),
            2,
        )
    };
    assert_eq!(rc, DW_E_WRONG_MODEL);
}

#[test]
fn outputs_may_not_overlap_a_shared_prepared() {
    let mut a = asset_with(1.0, true, false);
    let mut m = model(&mut a);
    let mp = m.ptr().cast::<DwModel>();
    let mut p = prepared(mp);
    let pp = p.ptr();
    let mut s = shared_state(mp, pp.cast());
    let before = p.0.clone();
    // SAFETY (test): pointers into the prepared's own words, refused before any write.
    unsafe {
        let inside = pp.add(16).cast::<f32>();
        let g = [0.0f32, -9.81, 0.0];
        assert_eq!(
            dw_modal_state(
                mp,
                s.ptr().cast(),
                inside,
                core::ptr::null_mut(),
                core::ptr::null_mut(),
                2
            ),
            DW_E_OVERLAP
        );
        assert_eq!(
            dw_project(
                mp,
                s.ptr().cast(),
                g.as_ptr(),
                core::ptr::null(),
                0,
                inside,
                2
            ),
            DW_E_OVERLAP
        );
    }
    assert_eq!(p.0, before);
}
