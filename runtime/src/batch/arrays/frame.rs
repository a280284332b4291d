//! The alignment frame of paper §5 and the eight features, for eight nodes at once: the same
//! arithmetic as `crate::correction::align`, with each branch computed for every lane and
//! chosen by a mask, so the time does not depend on the data.

use super::lanes::{F8, M8, V3, atan2_8};
use crate::batch::math::LANES;
use core::f32::consts::FRAC_PI_2;

/// Norms below this count as zero (as `crate::correction`'s `TINY`).
const TINY: f32 = 1e-14;

/// w counts as parallel to u when |w_⊥| < PARALLEL |w| (as `crate::correction`).
const PARALLEL: f32 = 1e-6;

/// The frame Q (rows ê_x, ê_y, ê_z) and features |u|, |w|, ∠(u, w) of eight nodes, for
/// u = ũ / ρ and w the stencil's axial vector.
#[inline(always)]
pub(crate) fn align(u: V3, w: V3) -> ([V3; 3], [F8; 3]) {
    let zero = F8::splat(0.0);
    let one = F8::splat(1.0);
    let tiny = F8::splat(TINY);
    let un = u.norm();
    let wn = w.norm();
    let short = un.lt(tiny) | wn.lt(tiny);
    let angle = short.select(F8::splat(FRAC_PI_2), atan2_8(u.cross(w).norm(), u.dot(w)));
    let identity = un.lt(tiny) | !un.finite();

    let ey = u.div(un);
    let along = ey.dot(w);
    let wp = w.sub_scaled(ey, along);
    let wpn = wp.norm();
    let general = wpn.ge((F8::splat(PARALLEL) * wn).max(tiny));
    let ex_general = wp.div(wpn);

    // Parallel: ê_x from the world axis least aligned with ê_y (first of equals), as the
    // scalar loop `if |ey[a]| < |ey[axis]|` picks it.
    let [a0, a1, a2] = ey.0.map(F8::abs);
    let pick1 = a1.lt(a0);
    let best = pick1.select(a1, a0);
    let pick2 = a2.lt(best);
    let on1 = pick1 & !pick2;
    let on0 = !pick1 & !pick2;
    let e = V3([
        on0.select(one, zero),
        on1.select(one, zero),
        pick2.select(one, zero),
    ]);
    let [e0, e1, e2] = ey.0;
    let t = pick2.select(e2, on1.select(e1, e0));
    let v = e.sub_scaled(ey, t);
    let ex_parallel = v.div(v.norm());

    let ex = V3::select(general, ex_general, ex_parallel);
    let ez = ex.cross(ey);
    let q = [
        V3::select(identity, V3([one, zero, zero]), ex),
        V3::select(identity, V3([zero, one, zero]), ey),
        V3::select(identity, V3([zero, zero, one]), ez),
    ];
    (q, [un, wn, angle])
}

/// Lanes whose every feature and frame entry is finite.
#[inline(always)]
pub(crate) fn finite(f: &[F8], q: &[V3; 3]) -> M8 {
    let mut ok = M8([u32::MAX; LANES]);
    for x in f {
        ok = ok & x.finite();
    }
    for row in q {
        for x in row.0 {
            ok = ok & x.finite();
        }
    }
    ok
}
