//! The batch on plain `[f32; 8]` arrays left to the auto-vectoriser: the measured alternative
//! to the production lanes of [`super::simd`] (`docs/batched-correction.md`), built with the
//! `batch-arrays` feature (which makes it the path of [`super::correct`]) and in tests, where it
//! is checked against the scalar path like the production one.

mod forward;
mod frame;
pub(crate) mod lanes;

use super::WideNet;
use super::math::LANES;
use crate::Real;
use lanes::{F8, V3};

/// Loads up to eight 3-vectors (AoS) into lanes; missing lanes are zero.
#[inline(always)]
fn gather3(s: &[Real]) -> V3 {
    let mut v = [[0.0; LANES]; 3];
    let [x, y, z] = &mut v;
    for (((x, y), z), c) in x
        .iter_mut()
        .zip(y.iter_mut())
        .zip(z.iter_mut())
        .zip(s.chunks_exact(3))
    {
        (*x, *y, *z) = (c[0], c[1], c[2]);
    }
    V3(v.map(F8))
}

/// One batch of at most eight nodes (fewer lanes are padded with zeros and discarded).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn batch(
    net: &WideNet<'_>,
    radius: Real,
    poisson: Real,
    u: &[Real],
    w: &[Real],
    gh: &[Real],
    pd: &[Real],
    du: &mut [Real],
) {
    let (u_in, w_in) = (u, w);
    let ut = gather3(u);
    let u = V3(ut.0.map(|c| c / radius));
    let w = gather3(w);
    let (mut gl, mut hl) = ([0.0; LANES], [0.0; LANES]);
    let (mut pl, mut dl) = ([0.0; LANES], [0.0; LANES]);
    for ((g, h), s) in gl.iter_mut().zip(hl.iter_mut()).zip(gh.chunks_exact(2)) {
        (*g, *h) = (s[0], s[1]);
    }
    for ((p, d), s) in pl.iter_mut().zip(dl.iter_mut()).zip(pd.chunks_exact(2)) {
        (*p, *d) = (s[0], s[1]);
    }
    let (q, [un, wn, angle]) = frame::align(u, w);
    let mut f = [
        un,
        wn,
        angle,
        F8(gl),
        F8(pl),
        F8(dl),
        F8::splat(poisson),
        F8(hl),
    ];
    let ok = frame::finite(&f, &q);
    // A non-finite lane computes on zeros (no NaN or infinity in the network) and gets δu = 0.
    let zero = F8::splat(0.0);
    for x in f.iter_mut() {
        *x = ok.select(*x, zero);
    }
    let y = forward::forward(net, &f);
    // δu = ρ Qᵀ y, in the scalar `to_world`'s order.
    let [r0, r1, r2] = q;
    let world: [F8; 3] = core::array::from_fn(|a| {
        let (q0, q1, q2) = (r0.0[a], r1.0[a], r2.0[a]);
        ok.select(radius * (q0 * y[0] + q1 * y[1] + q2 * y[2]), zero)
    });
    let [x, y, z] = world;
    for (((o, x), y), z) in du.chunks_exact_mut(3).zip(x.0).zip(y.0).zip(z.0) {
        o.copy_from_slice(&[x, y, z]);
    }
    if net.base == crate::net::CorrectionBase::ModalWarping {
        super::add_modal_warping(u_in, w_in, du);
    }
}
