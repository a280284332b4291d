//! `dw_render_normals`: the runtime's `Model::render_normals`, strided, bit for bit, and its
//! refusals.

use super::*;

#[test]
fn render_normals_match_the_runtime() {
    let mut a = asset_with(1.0, false, true);
    let mut m = model(&mut a);
    let mp = m.ptr().cast::<DwModel>();
    let mut s = state(&mut m);
    let g = [0.0f32, -9.81, 4.0];
    let mut u = vec![0.0f32; 6];
    // SAFETY (test): buffers of the lengths given.
    let rc = unsafe {
        dw_step(
            mp,
            s.ptr().cast(),
            0.01,
            g.as_ptr(),
            core::ptr::null(),
            0,
            u.as_mut_ptr(),
            6,
        )
    };
    assert_eq!(rc, DW_OK);
    // SAFETY (test): an initialised model.
    let v = unsafe { dw_render_vertex_count(mp) };
    assert_eq!(v, 3);
    let (stride, normal_stride) = (8, 5);
    let mut xyz = vec![0.0f32; (v - 1) * stride + 3];
    let mut normals = vec![-2.0f32; (v - 1) * normal_stride + 3];
    // SAFETY (test): buffers of the lengths the strides need.
    unsafe {
        assert_eq!(
            dw_render_positions(mp, u.as_ptr(), 6, xyz.as_mut_ptr(), stride, v),
            DW_OK
        );
        assert_eq!(
            dw_render_normals(
                mp,
                xyz.as_ptr(),
                stride,
                normals.as_mut_ptr(),
                normal_stride,
                v
            ),
            DW_OK
        );
    }
    let reference = Model::from_bytes(a.bytes()).unwrap();
    let mut expected = vec![-2.0f32; normals.len()];
    reference
        .render_normals(&xyz, stride, &mut expected, normal_stride)
        .unwrap();
    assert_eq!(normals, expected);
    // One triangle: every vertex has its unit normal; the floats between are untouched.
    for k in 0..v {
        let n = &normals[k * normal_stride..k * normal_stride + 3];
        let len = n.iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((len - 1.0).abs() < 1e-5, "{n:?}");
    }
    assert_eq!(&normals[3..5], &[-2.0, -2.0]);
}

#[test]
fn refused_render_normals_write_nothing() {
    let mut a = asset_with(1.0, false, true);
    let mut m = model(&mut a);
    let mp = m.ptr().cast::<DwModel>();
    let mut plain_asset = asset(1.0);
    let mut plain = model(&mut plain_asset);
    let pm = plain.ptr().cast::<DwModel>();
    let xyz = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let mut normals = [4.0f32; 12];
    let np = normals.as_mut_ptr();
    let nan = [f32::NAN; 9];
    let xp = xyz.as_ptr();
    // SAFETY (test): buffers of the sizes named, or NULL.
    unsafe {
        let cases = [
            (
                DW_E_NULL,
                "NULL model",
                dw_render_normals(core::ptr::null(), xp, 3, np, 3, 3),
            ),
            (
                DW_E_NULL,
                "NULL positions",
                dw_render_normals(mp, core::ptr::null(), 3, np, 3, 3),
            ),
            (
                DW_E_NULL,
                "NULL normals",
                dw_render_normals(mp, xp, 3, core::ptr::null_mut(), 3, 3),
            ),
            (
                DW_E_NO_RENDER_MESH,
                "no render mesh",
                dw_render_normals(pm, xp, 3, np, 3, 3),
            ),
            (
                DW_E_LENGTH,
                "wrong count",
                dw_render_normals(mp, xp, 3, np, 3, 2),
            ),
            (
                DW_E_STRIDE,
                "position stride 2",
                dw_render_normals(mp, xp, 2, np, 3, 3),
            ),
            (
                DW_E_STRIDE,
                "normal stride 2",
                dw_render_normals(mp, xp, 3, np, 2, 3),
            ),
            (
                DW_E_STORAGE_MISALIGNED,
                "misaligned normals",
                dw_render_normals(mp, xp, 3, np.cast::<u8>().add(2).cast(), 3, 3),
            ),
            (
                DW_E_OVERLAP,
                "normals over the positions",
                dw_render_normals(mp, np, 3, np.add(1), 3, 3),
            ),
            (
                DW_E_NON_FINITE_LOAD,
                "NaN positions",
                dw_render_normals(mp, nan.as_ptr(), 3, np, 3, 3),
            ),
        ];
        for (want, what, got) in cases {
            assert_eq!(got, want, "{what}");
        }
    }
    assert_eq!(normals, [4.0; 12]);
}
