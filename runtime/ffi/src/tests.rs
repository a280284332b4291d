//! The boundary's checks, called as C would call them, and the header kept in step with the
//! exported functions and codes.

use super::*;
use deepwarp_runtime::{
    AssetWriter, Load, LoadError, ModeSections, NodeSections, Prepared, RenderMesh, State,
    StepError,
};
use std::vec;
use std::vec::Vec;

/// 16-byte-aligned bytes on the heap.
struct Buf(Vec<u128>);

impl Buf {
    fn new(bytes: usize) -> Self {
        Self(vec![0; bytes.div_ceil(16) + 1])
    }
    fn ptr(&mut self) -> *mut u8 {
        self.0.as_mut_ptr().cast()
    }
    fn bytes(&self) -> &[u8] {
        // SAFETY (test): a u128 buffer viewed as its bytes.
        unsafe { core::slice::from_raw_parts(self.0.as_ptr().cast(), self.0.len() * 16) }
    }
}

/// A two-mode, four-node asset in its first `len` bytes (`scale` varies it, so that two
/// models differ).
struct Asset {
    buf: Buf,
    len: usize,
}

impl Asset {
    fn ptr(&mut self) -> *mut u8 {
        self.buf.ptr()
    }
    fn bytes(&self) -> &[u8] {
        &self.buf.bytes()[..self.len]
    }
}

fn asset(scale: f32) -> Asset {
    asset_with(scale, false, false)
}

/// As [`asset`], with stiffness warping over a gradient stencil (each node's neighbours the
/// other three) if `warping`, and a render mesh of three vertices and one triangle
/// following the two output nodes if `render`.
fn asset_with(scale: f32, warping: bool, render: bool) -> Asset {
    let r = 2;
    let n = 4;
    let eigenvalues = [10.0 * scale, 40.0];
    let damping = [0.1, 0.2];
    let mode_rows: Vec<f32> = (0..3 * n * r).map(|k| 0.01 * (k as f32 + 1.0)).collect();
    let uniform_projection = [0.1, 0.2, 0.0, -0.3, 0.05, 0.0];
    let masses = [1.0; 4];
    let rest_positions = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let node_ids = [0, 1, 2, 3];
    let output_nodes = [1, 3];
    let offsets = [0u32, 3, 6, 9, 12];
    let neighbours: Vec<u32> = (0..n as u32)
        .flat_map(|i| (0..n as u32).filter(move |&k| k != i))
        .collect();
    let weights: Vec<f32> = (0..3 * neighbours.len())
        .map(|k| 0.3 * ((k % 5) as f32 - 2.0))
        .collect();
    let render_weights = [0.5, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.25, 0.75, 0.0, 0.0];
    let render_nodes = [0, 1, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0];
    let render_rest = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.5];
    let triangles = [0, 1, 2];
    let mut w = AssetWriter::new(
        ModeSections {
            eigenvalues: &eigenvalues,
            damping: &damping,
            mode_rows: &mode_rows,
            uniform_projection: &uniform_projection,
        },
        NodeSections {
            masses: &masses,
            rest_positions: &rest_positions,
            node_ids: &node_ids,
            output_nodes: &output_nodes,
        },
    );
    if warping {
        w = w.warping(true).stencil(deepwarp_runtime::Stencil {
            offsets: &offsets,
            neighbours: &neighbours,
            weights: &weights,
        });
    }
    if render {
        w = w.render(RenderMesh {
            weights: &render_weights,
            nodes: &render_nodes,
            rest_positions: &render_rest,
            triangles: &triangles,
        });
    }
    let len = w.encoded_len().unwrap();
    let mut buf = Buf::new(len);
    let bytes: &mut [u8] =
        // SAFETY (test): the buffer's own bytes.
        unsafe { core::slice::from_raw_parts_mut(buf.ptr(), len) };
    assert_eq!(w.write(bytes), Ok(len));
    Asset { buf, len }
}

/// A model initialised on `asset` (which must outlive it).
fn model(asset: &mut Asset) -> Buf {
    let len = asset.len;
    let mut m = Buf::new(dw_model_size());
    // SAFETY (test): sizes as the contract says.
    let rc = unsafe { dw_model_init(m.ptr().cast(), asset.ptr(), len) };
    assert_eq!(rc, DW_OK);
    m
}

fn state(model: &mut Buf) -> Buf {
    let mp = model.ptr().cast::<DwModel>();
    // SAFETY (test): an initialised model.
    let size = unsafe { dw_state_size(mp) };
    let mut s = Buf::new(size);
    // SAFETY (test): `size` writable bytes.
    assert_eq!(unsafe { dw_state_init(mp, s.ptr().cast(), size) }, DW_OK);
    s
}

#[test]
fn step_matches_the_runtime_bit_for_bit() {
    let mut a = asset(1.0);
    let mut m = model(&mut a);
    let mut s = state(&mut m);
    let mp = m.ptr().cast::<DwModel>();
    // SAFETY (test): initialised model.
    let n = unsafe { dw_output_count(mp) };
    assert_eq!(n, 2);

    let reference = Model::from_bytes(a.bytes()).unwrap();
    let mut shared = vec![0.0; reference.prepared_len()];
    let prepared = Prepared::new(&reference, &mut shared).unwrap();
    let mut words = vec![0.0; reference.state_len()];
    let mut rs = State::new(&reference, &prepared, &mut words).unwrap();
    let g = [0.0f32, -9.81, 1.0];
    let forces = [0.5f32; 12];
    let (mut u, mut ru) = (vec![0.0f32; 3 * n], vec![0.0f32; 3 * n]);
    for k in 0..50 {
        let (fp, fl) = if k % 2 == 0 {
            (core::ptr::null(), 0)
        } else {
            (forces.as_ptr(), forces.len())
        };
        // SAFETY (test): buffers of the lengths given.
        let rc = unsafe {
            dw_step(
                mp,
                s.ptr().cast(),
                0.01,
                g.as_ptr(),
                fp,
                fl,
                u.as_mut_ptr(),
                u.len(),
            )
        };
        assert_eq!(rc, DW_OK);
        let load = if fl == 0 {
            Load::uniform(g)
        } else {
            Load::uniform(g).with_forces(&forces)
        };
        reference.step(&mut rs, 0.01, load, &mut ru).unwrap();
        assert_eq!(u, ru, "step {k}");
    }
    assert!(u.iter().any(|x| *x != 0.0));

    // Positions: rest + u, strided, the other floats untouched.
    let stride = 5;
    let mut p = vec![7.0f32; (n - 1) * stride + 3];
    // SAFETY (test): `p` holds (n − 1) stride + 3 floats.
    let rc = unsafe { dw_positions(mp, u.as_ptr(), u.len(), p.as_mut_ptr(), stride, n) };
    assert_eq!(rc, DW_OK);
    let rest = reference.rest_positions();
    for (k, &o) in reference.output_nodes().iter().enumerate() {
        for c in 0..3 {
            assert_eq!(p[k * stride + c], rest[3 * o as usize + c] + u[3 * k + c]);
        }
    }
    assert_eq!(&p[3..5], &[7.0, 7.0]);
}

#[test]
fn refused_model_init_changes_nothing() {
    let mut a = asset(1.0);
    let len = a.len;
    let mut m = Buf::new(dw_model_size());
    m.0.fill(0xABAB_ABAB_ABAB_ABAB_ABAB_ABAB_ABAB_ABAB);
    let before = m.0.clone();
    let mp = m.ptr().cast::<DwModel>();
    // SAFETY (test): every call below passes memory of the sizes it names, or NULL.
    unsafe {
        assert_eq!(
            dw_model_init(core::ptr::null_mut(), a.ptr(), len),
            DW_E_NULL
        );
        assert_eq!(dw_model_init(mp, core::ptr::null(), len), DW_E_NULL);
        assert_eq!(
            dw_model_init(m.ptr().add(4).cast(), a.ptr(), len),
            DW_E_STORAGE_MISALIGNED
        );
        assert_eq!(dw_model_init(mp, a.ptr(), len - 1), DW_E_TRUNCATED);
        assert_eq!(dw_model_init(mp, a.ptr(), len + 16), DW_E_TRAILING_BYTES);
        // The same bytes one byte off: misaligned (a copy, so that it is the same asset).
        let mut off = Buf::new(len + 1);
        core::ptr::copy_nonoverlapping(a.ptr(), off.ptr().add(1), len);
        assert_eq!(dw_model_init(mp, off.ptr().add(1), len), DW_E_MISALIGNED);
        *a.ptr().add(len - 1) ^= 1;
        assert_eq!(dw_model_init(mp, a.ptr(), len), DW_E_CHECKSUM_MISMATCH);
        assert_eq!(dw_model_init(mp, mp.cast(), 64), DW_E_OVERLAP);
    }
    assert_eq!(m.0, before);
    // A model never initialised is refused by every call that reads one.
    // SAFETY (test): as above.
    unsafe {
        assert_eq!(dw_state_size(mp), 0);
        assert_eq!(dw_output_count(mp), 0);
        assert_eq!(dw_state_size(core::ptr::null()), 0);
        let mut s = Buf::new(4096);
        assert_eq!(
            dw_state_init(mp, s.ptr().cast(), 4096),
            DW_E_NOT_INITIALIZED
        );
    }
}

/// A refused call: the code it must return, what it does, the call.
type Case<'a> = (i32, &'a str, Box<dyn Fn() -> i32 + 'a>);

#[test]
fn refused_state_init_and_steps_change_nothing() {
    let mut a = asset(1.0);
    let mut m = model(&mut a);
    let mp = m.ptr().cast::<DwModel>();
    // SAFETY (test): initialised model.
    let size = unsafe { dw_state_size(mp) };
    let mut raw = Buf::new(size + 64);
    raw.0.fill(u128::MAX);
    // SAFETY (test): every call below passes memory of the sizes it names, or NULL.
    unsafe {
        assert_eq!(dw_state_init(mp, core::ptr::null_mut(), size), DW_E_NULL);
        assert_eq!(
            dw_state_init(core::ptr::null(), raw.ptr().cast(), size),
            DW_E_NULL
        );
        assert_eq!(
            dw_state_init(mp, raw.ptr().add(8).cast(), size),
            DW_E_STORAGE_MISALIGNED
        );
        assert_eq!(
            dw_state_init(mp, raw.ptr().cast(), size - 4),
            DW_E_STORAGE_TOO_SMALL
        );
    }
    assert!(raw.0.iter().all(|&w| w == u128::MAX));

    let mut s = state(&mut m);
    let sp = s.ptr().cast::<DwState>();
    let g = [0.0f32, -9.81, 0.0];
    let mut u = vec![0.0f32; 6];
    let up = u.as_mut_ptr();
    // One good step, so the state is not at rest.
    // SAFETY (test): as above.
    assert_eq!(
        unsafe { dw_step(mp, sp, 0.01, g.as_ptr(), core::ptr::null(), 0, up, 6) },
        DW_OK
    );
    let (state_before, u_before) = (s.0.clone(), u.clone());
    let nan = [f32::NAN, 0.0, 0.0];
    let forces = [1.0f32; 12];
    let mut other_asset = asset(2.0);
    let mut other_model = model(&mut other_asset);
    let other_words = state(&mut other_model);
    let other = other_words.0.as_ptr().cast::<DwState>().cast_mut();
    let zeroed_words = Buf::new(size);
    let zeroed = zeroed_words.0.as_ptr().cast::<DwState>().cast_mut();
    let cases: [Case; 14] = [
        (
            DW_E_NULL,
            "NULL model",
            Box::new(|| unsafe {
                dw_step(
                    core::ptr::null(),
                    sp,
                    0.01,
                    g.as_ptr(),
                    core::ptr::null(),
                    0,
                    up,
                    6,
                )
            }),
        ),
        (
            DW_E_NULL,
            "NULL state",
            Box::new(|| unsafe {
                dw_step(
                    mp,
                    core::ptr::null_mut(),
                    0.01,
                    g.as_ptr(),
                    core::ptr::null(),
                    0,
                    up,
                    6,
                )
            }),
        ),
        (
            DW_E_NULL,
            "NULL acceleration",
            Box::new(|| unsafe {
                dw_step(mp, sp, 0.01, core::ptr::null(), core::ptr::null(), 0, up, 6)
            }),
        ),
        (
            DW_E_NULL,
            "NULL forces, nonzero length",
            Box::new(|| unsafe { dw_step(mp, sp, 0.01, g.as_ptr(), core::ptr::null(), 12, up, 6) }),
        ),
        (
            DW_E_NULL,
            "NULL displacements",
            Box::new(|| unsafe {
                dw_step(
                    mp,
                    sp,
                    0.01,
                    g.as_ptr(),
                    core::ptr::null(),
                    0,
                    core::ptr::null_mut(),
                    6,
                )
            }),
        ),
        (
            DW_E_OUTPUT_LENGTH,
            "short output",
            Box::new(|| unsafe { dw_step(mp, sp, 0.01, g.as_ptr(), core::ptr::null(), 0, up, 5) }),
        ),
        (
            DW_E_FORCE_LENGTH,
            "short forces",
            Box::new(|| unsafe { dw_step(mp, sp, 0.01, g.as_ptr(), forces.as_ptr(), 11, up, 6) }),
        ),
        (
            DW_E_BAD_TIME_STEP,
            "dt = 0",
            Box::new(|| unsafe { dw_step(mp, sp, 0.0, g.as_ptr(), core::ptr::null(), 0, up, 6) }),
        ),
        (
            DW_E_BAD_TIME_STEP,
            "dt < 0",
            Box::new(|| unsafe { dw_step(mp, sp, -0.01, g.as_ptr(), core::ptr::null(), 0, up, 6) }),
        ),
        (
            DW_E_NON_FINITE_LOAD,
            "NaN acceleration",
            Box::new(|| unsafe {
                dw_step(mp, sp, 0.01, nan.as_ptr(), core::ptr::null(), 0, up, 6)
            }),
        ),
        (
            DW_E_STORAGE_MISALIGNED,
            "misaligned state",
            Box::new(|| unsafe {
                dw_step(
                    mp,
                    sp.cast::<u8>().add(4).cast(),
                    0.01,
                    g.as_ptr(),
                    core::ptr::null(),
                    0,
                    up,
                    6,
                )
            }),
        ),
        (
            DW_E_WRONG_MODEL,
            "state of another model",
            Box::new(|| unsafe {
                dw_step(mp, other, 0.01, g.as_ptr(), core::ptr::null(), 0, up, 6)
            }),
        ),
        (
            DW_E_BAD_STATE,
            "state never initialised",
            Box::new(|| unsafe {
                dw_step(mp, zeroed, 0.01, g.as_ptr(), core::ptr::null(), 0, up, 6)
            }),
        ),
        (
            DW_E_OVERLAP,
            "output inside the state",
            Box::new(|| unsafe {
                dw_step(
                    mp,
                    sp,
                    0.01,
                    g.as_ptr(),
                    core::ptr::null(),
                    0,
                    sp.cast::<f32>().add(20),
                    6,
                )
            }),
        ),
    ];
    for (want, what, call) in &cases {
        assert_eq!(call(), *want, "{what}");
        assert_eq!(s.0, state_before, "{what}: state changed");
        assert_eq!(u, u_before, "{what}: output changed");
    }
}

/// q, q̇, q̈ of the state at `sp` through [`dw_modal_state`].
fn modal(mp: *const DwModel, sp: *const DwState, r: usize) -> [Vec<f32>; 3] {
    let mut out = [vec![0.0f32; r], vec![0.0f32; r], vec![0.0f32; r]];
    let [q, v, a] = &mut out;
    // SAFETY (test): three buffers of r floats.
    let rc = unsafe { dw_modal_state(mp, sp, q.as_mut_ptr(), v.as_mut_ptr(), a.as_mut_ptr(), r) };
    assert_eq!(rc, DW_OK);
    out
}

#[test]
fn modal_state_calls_match_the_runtime() {
    let mut a = asset(1.0);
    let mut m = model(&mut a);
    let mp = m.ptr().cast::<DwModel>();
    // SAFETY (test): initialised model.
    let r = unsafe { dw_mode_count(mp) };
    assert_eq!(r, 2);
    // SAFETY (test): NULL model.
    assert_eq!(unsafe { dw_mode_count(core::ptr::null()) }, 0);
    let mut s = state(&mut m);
    let sp = s.ptr().cast::<DwState>();
    let reference = Model::from_bytes(a.bytes()).unwrap();
    let mut shared = vec![0.0; reference.prepared_len()];
    let prepared = Prepared::new(&reference, &mut shared).unwrap();
    let mut words = vec![0.0; reference.state_len()];
    let mut rs = State::new(&reference, &prepared, &mut words).unwrap();
    let g = [0.0f32, -9.81, 1.0];
    let (mut u, mut ru) = (vec![0.0f32; 6], vec![0.0f32; 6]);
    let step = |u: &mut [f32]| {
        // SAFETY (test): buffers of the lengths given.
        let rc = unsafe {
            dw_step(
                mp,
                sp,
                0.01,
                g.as_ptr(),
                core::ptr::null(),
                0,
                u.as_mut_ptr(),
                6,
            )
        };
        assert_eq!(rc, DW_OK);
    };
    assert_eq!(modal(mp, sp, r), [vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]]);
    for _ in 0..30 {
        step(&mut u);
        reference
            .step(&mut rs, 0.01, Load::uniform(g), &mut ru)
            .unwrap();
    }
    let [q, v, acc] = modal(mp, sp, r);
    assert_eq!(
        (&q[..], &v[..], &acc[..]),
        (rs.q(), rs.velocities(), rs.accelerations())
    );
    assert!(q.iter().all(|x| *x != 0.0));
    let (mut mu, mut e) = (vec![0.0f32; r], 0.0f32);
    // SAFETY (test): r floats, one float.
    unsafe {
        assert_eq!(dw_modal_masses(mp, sp, mu.as_mut_ptr(), r), DW_OK);
        assert_eq!(dw_modal_energy(mp, sp, &mut e), DW_OK);
    }
    assert_eq!(mu, [1.0, 1.0]);
    assert_eq!(e, rs.modal_energy(&reference).unwrap());
    assert!(e > 0.0);
    // Only the buffers asked for are written.
    let mut only_v = vec![9.0f32; r];
    // SAFETY (test): one buffer of r floats.
    let rc = unsafe {
        dw_modal_state(
            mp,
            sp,
            core::ptr::null_mut(),
            only_v.as_mut_ptr(),
            core::ptr::null_mut(),
            r,
        )
    };
    assert_eq!((rc, &only_v), (DW_OK, &v));

    // A pose set through the ABI steps as the runtime does from the same pose.
    let pose = [0.3f32, -0.2];
    let (speed, zero) = ([0.5f32, 0.0], [0.0f32; 2]);
    // SAFETY (test): three buffers of r floats.
    let rc = unsafe { dw_set_modal_state(mp, sp, pose.as_ptr(), speed.as_ptr(), zero.as_ptr(), r) };
    assert_eq!(rc, DW_OK);
    rs.set_state(&reference, &pose, &speed, &zero).unwrap();
    assert_eq!(
        modal(mp, sp, r),
        [pose.to_vec(), speed.to_vec(), zero.to_vec()]
    );
    for _ in 0..10 {
        step(&mut u);
        reference
            .step(&mut rs, 0.01, Load::uniform(g), &mut ru)
            .unwrap();
        assert_eq!(u, ru);
    }

    // Reset: the next steps are a fresh state's.
    // SAFETY (test): an initialised state.
    assert_eq!(unsafe { dw_reset(mp, sp) }, DW_OK);
    assert_eq!(modal(mp, sp, r), [vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]]);
    let mut fresh = state(&mut m);
    let fp = fresh.ptr().cast::<DwState>();
    let mut uf = vec![0.0f32; 6];
    for _ in 0..10 {
        step(&mut u);
        // SAFETY (test): buffers of the lengths given.
        let rc = unsafe {
            dw_step(
                mp,
                fp,
                0.01,
                g.as_ptr(),
                core::ptr::null(),
                0,
                uf.as_mut_ptr(),
                6,
            )
        };
        assert_eq!((rc, &u), (DW_OK, &uf));
    }
    assert_eq!(s.0, fresh.0);
}

#[test]
fn refused_modal_state_calls_change_nothing() {
    let mut a = asset(1.0);
    let mut m = model(&mut a);
    let mp = m.ptr().cast::<DwModel>();
    let mut s = state(&mut m);
    let sp = s.ptr().cast::<DwState>();
    let g = [0.0f32, -9.81, 0.0];
    let mut u = vec![0.0f32; 6];
    // SAFETY (test): buffers of the lengths given.
    let rc = unsafe {
        dw_step(
            mp,
            sp,
            0.01,
            g.as_ptr(),
            core::ptr::null(),
            0,
            u.as_mut_ptr(),
            6,
        )
    };
    assert_eq!(rc, DW_OK);
    let state_before = s.0.clone();
    let mut out = vec![7.0f32; 4];
    let op = out.as_mut_ptr();
    let mut energy = 7.0f32;
    let ep: *mut f32 = &mut energy;
    let good = [0.1f32, 0.2, 0.0];
    let nan = [f32::NAN, 0.0];
    let gp = good.as_ptr();
    let mut other_asset = asset(2.0);
    let mut other_model = model(&mut other_asset);
    let other_words = state(&mut other_model);
    let other = other_words.0.as_ptr().cast::<DwState>().cast_mut();
    let inside = sp.cast::<f32>().wrapping_add(20);
    let null = core::ptr::null_mut::<f32>();
    let cases: [Case; 16] = [
        (
            DW_E_NULL,
            "read: NULL model",
            Box::new(|| unsafe { dw_modal_state(core::ptr::null(), sp, op, null, null, 2) }),
        ),
        (
            DW_E_NULL,
            "read: NULL state",
            Box::new(|| unsafe { dw_modal_state(mp, core::ptr::null(), op, null, null, 2) }),
        ),
        (
            DW_E_STATE_LENGTH,
            "read: r + 1",
            Box::new(|| unsafe { dw_modal_state(mp, sp, op, null, null, 3) }),
        ),
        (
            DW_E_OVERLAP,
            "read: q and q̇ overlap",
            Box::new(|| unsafe { dw_modal_state(mp, sp, op, op.wrapping_add(1), null, 2) }),
        ),
        (
            DW_E_OVERLAP,
            "read: into the state",
            Box::new(|| unsafe { dw_modal_state(mp, sp, inside, null, null, 2) }),
        ),
        (
            DW_E_WRONG_MODEL,
            "read: a state of another model",
            Box::new(|| unsafe { dw_modal_state(mp, other, op, null, null, 2) }),
        ),
        (
            DW_E_STORAGE_MISALIGNED,
            "read: misaligned float buffer",
            Box::new(|| unsafe {
                dw_modal_state(
                    mp,
                    sp,
                    op.cast::<u8>().wrapping_add(1).cast(),
                    null,
                    null,
                    2,
                )
            }),
        ),
        (
            DW_E_NULL,
            "set: NULL accelerations",
            Box::new(|| unsafe { dw_set_modal_state(mp, sp, gp, gp, core::ptr::null(), 2) }),
        ),
        (
            DW_E_STATE_LENGTH,
            "set: r − 1",
            Box::new(|| unsafe { dw_set_modal_state(mp, sp, gp, gp, gp, 1) }),
        ),
        (
            DW_E_NON_FINITE_LOAD,
            "set: NaN q",
            Box::new(|| unsafe { dw_set_modal_state(mp, sp, nan.as_ptr(), gp, gp, 2) }),
        ),
        (
            DW_E_OVERLAP,
            "set: q from the state",
            Box::new(|| unsafe { dw_set_modal_state(mp, sp, inside, gp, gp, 2) }),
        ),
        (
            DW_E_WRONG_MODEL,
            "reset: a state of another model",
            Box::new(|| unsafe { dw_reset(mp, other) }),
        ),
        (
            DW_E_NULL,
            "masses: NULL buffer",
            Box::new(|| unsafe { dw_modal_masses(mp, sp, null, 2) }),
        ),
        (
            DW_E_STATE_LENGTH,
            "masses: r + 2",
            Box::new(|| unsafe { dw_modal_masses(mp, sp, op, 4) }),
        ),
        (
            DW_E_NULL,
            "energy: NULL",
            Box::new(|| unsafe { dw_modal_energy(mp, sp, null) }),
        ),
        (
            DW_E_OVERLAP,
            "energy: into the state",
            Box::new(|| unsafe { dw_modal_energy(mp, sp, inside) }),
        ),
    ];
    for (want, what, call) in &cases {
        assert_eq!(call(), *want, "{what}");
        assert_eq!(s.0, state_before, "{what}: state changed");
        assert_eq!(out, [7.0; 4], "{what}: output changed");
        // SAFETY (test): `ep` points at `energy`, alive.
        assert_eq!(unsafe { ep.read() }, 7.0, "{what}: energy written");
    }
}

#[test]
fn refused_positions_change_nothing() {
    let mut a = asset(1.0);
    let mut m = model(&mut a);
    let mp = m.ptr().cast::<DwModel>();
    let u = [0.1f32; 6];
    let mut p = vec![5.0f32; 16];
    let pp = p.as_mut_ptr();
    // SAFETY (test): `p` holds 16 floats, more than every call below may write.
    unsafe {
        assert_eq!(dw_positions(mp, u.as_ptr(), 6, pp, 2, 2), DW_E_STRIDE);
        assert_eq!(dw_positions(mp, u.as_ptr(), 6, pp, 3, 1), DW_E_LENGTH);
        assert_eq!(
            dw_positions(mp, u.as_ptr(), 5, pp, 3, 2),
            DW_E_OUTPUT_LENGTH
        );
        assert_eq!(dw_positions(mp, core::ptr::null(), 6, pp, 3, 2), DW_E_NULL);
        assert_eq!(
            dw_positions(mp, u.as_ptr(), 6, core::ptr::null_mut(), 3, 2),
            DW_E_NULL
        );
        assert_eq!(dw_positions(mp, pp, 6, pp.add(3), 3, 2), DW_E_OVERLAP);
        assert_eq!(
            dw_positions(mp, u.as_ptr(), 6, pp.cast::<u8>().add(2).cast(), 3, 2),
            DW_E_STORAGE_MISALIGNED
        );
        assert_eq!(
            dw_positions(mp, u.as_ptr(), 6, pp, usize::MAX, 2),
            DW_E_LENGTH
        );
    }
    assert!(p.iter().all(|&x| x == 5.0));
}

#[test]
fn every_runtime_error_has_its_own_code() {
    use deepwarp_runtime::{SectionKind, model::Section};
    let load = [
        LoadError::Truncated,
        LoadError::TrailingBytes,
        LoadError::BadMagic,
        LoadError::UnsupportedVersion(9),
        LoadError::ChecksumMismatch,
        LoadError::BadHeader,
        LoadError::UnsupportedFlags(8),
        LoadError::FeatureDisabled,
        LoadError::BadCounts,
        LoadError::StorageTooSmall,
        LoadError::IndexOutOfRange(Section::OutputNodes),
        LoadError::NonFinite(Section::ModeRows),
        LoadError::Negative(Section::Masses),
        LoadError::BadStencil,
        LoadError::BadNetwork,
        LoadError::Misaligned,
        LoadError::BadSectionTable,
        LoadError::UnsupportedSection(0x300),
        LoadError::MissingSection(SectionKind::Masses),
        LoadError::UnsupportedPrecision(7),
        LoadError::BadState,
        LoadError::BigEndianTarget,
        LoadError::WeightSum,
        LoadError::WrongPrepared,
    ];
    let step = [
        StepError::BadTimeStep,
        StepError::NonFiniteLoad,
        StepError::ZeroDirection,
        StepError::ZeroAxis,
        StepError::ForceLength,
        StepError::OutputLength,
        StepError::StateLength,
        StepError::Overflow,
        StepError::WrongModel,
        StepError::Stride,
        StepError::PositionsLength,
        StepError::NoRenderMesh,
        StepError::NodeRange,
        StepError::ForceModes,
    ];
    let mut codes: Vec<i32> = load.iter().map(|&e| load_code(e)).collect();
    codes.extend(step.iter().map(|&e| step_code(e)));
    for &c in &codes {
        assert!((-63..0).contains(&c), "{c}");
    }
    let mut sorted = codes.clone();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), codes.len(), "two variants share a code");
    // Every code in the table, and every table entry, has a distinct name and description.
    let mut names: Vec<&str> = CODES.iter().map(|(n, _, _)| *n).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), CODES.len());
    for c in codes {
        assert!(CODES.iter().any(|(_, k, _)| *k == c), "{c} not in CODES");
    }
    for (_, c, d) in CODES {
        // SAFETY (test): dw_error_string returns a static NUL-terminated string.
        let s = unsafe { core::ffi::CStr::from_ptr(dw_error_string(*c)) };
        assert_eq!(s, *d);
        assert!(!d.is_empty());
    }
    // SAFETY (test): as above.
    let unknown = unsafe { core::ffi::CStr::from_ptr(dw_error_string(12345)) };
    assert_eq!(unknown, c"unknown DeepWarp error code");
}

/// Every exported function's name, from the crate's sources.
fn exported() -> Vec<&'static str> {
    let sources = [
        include_str!("lib.rs"),
        include_str!("instance.rs"),
        include_str!("modal.rs"),
        include_str!("render.rs"),
        include_str!("step.rs"),
    ];
    sources
        .iter()
        .flat_map(|s| s.split("extern \"C\" fn ").skip(1))
        .filter_map(|rest| rest.split('(').next())
        .filter(|name| name.starts_with("dw_"))
        .collect()
}

/// The header `#define`s exactly the codes of [`CODES`] and the ABI version of
/// [`DW_ABI_VERSION`], and declares every exported function.
#[test]
fn header_is_current() {
    let header = include_str!("../include/deepwarp.h");
    let mut defined: Vec<(String, i32)> = Vec::new();
    let mut version: Vec<(String, String)> = Vec::new();
    for line in header.lines() {
        let mut words = line.split_whitespace();
        if words.next() != Some("#define") {
            continue;
        }
        let (Some(name), Some(value)) = (words.next(), words.next()) else {
            continue;
        };
        if name.starts_with("DW_ABI_VERSION") {
            version.push((name.into(), value.into()));
        } else if name.starts_with("DW_") {
            let v: i32 = value
                .trim_matches(|c| c == '(' || c == ')')
                .parse()
                .unwrap();
            defined.push((name.into(), v));
        }
    }
    let mut expected: Vec<(String, i32)> =
        CODES.iter().map(|(n, c, _)| ((*n).into(), *c)).collect();
    defined.sort();
    expected.sort();
    assert_eq!(defined, expected, "deepwarp.h's codes differ from CODES");
    let version_of = |name: &str| {
        version
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    };
    assert_eq!(
        version_of("DW_ABI_VERSION_MAJOR"),
        Some(std::format!("{DW_ABI_VERSION_MAJOR}u").as_str())
    );
    assert_eq!(
        version_of("DW_ABI_VERSION_MINOR"),
        Some(std::format!("{DW_ABI_VERSION_MINOR}u").as_str())
    );
    assert!(
        header.contains(
            "#define DW_ABI_VERSION ((DW_ABI_VERSION_MAJOR << 16) | DW_ABI_VERSION_MINOR)"
        )
    );

    let exported = exported();
    assert!(exported.len() >= 30, "{exported:?}");
    for name in exported {
        assert!(
            header.contains(&std::format!("{name}(")),
            "{name} is exported but not declared in deepwarp.h"
        );
    }
}

mod normals;
mod shared;
mod stages;
mod version;
