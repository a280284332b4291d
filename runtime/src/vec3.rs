//! The runtime's one set of per-node 3-vector operations, on plain `[f32; 3]`: the
//! correction's frame and features, the warping rotation, load directions and axes. (The
//! batched correction works on eight nodes at once with nalgebra's lane types instead,
//! `crate::batch`.) Plain arrays keep the plain modal step free of a linear-algebra
//! dependency, which the builds without a network leave out.

// Each build uses the operations its features need.
#![allow(dead_code)]

use crate::Real;

/// A 3-vector.
pub(crate) type Vec3 = [Real; 3];

/// a · b.
#[inline]
pub(crate) fn dot(a: Vec3, b: Vec3) -> Real {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// |a|.
#[inline]
pub(crate) fn norm(a: Vec3) -> Real {
    libm::sqrtf(dot(a, a))
}

/// a × b.
#[inline]
pub(crate) fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `e / |e|`, or `None` for a zero or non-finite vector. Scaled by the largest component
/// first, so that no square overflows or underflows.
pub(crate) fn unit(e: Vec3) -> Option<Vec3> {
    let m = e.iter().fold(0.0 as Real, |m, x| m.max(x.abs()));
    if !(m > 0.0 && m.is_finite()) {
        return None;
    }
    let s = e.map(|x| x / m);
    let n = libm::sqrtf(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    Some(s.map(|x| x / n))
}

/// Entries `3i..3i + 3` of `s` as a vector, or zero past its end (callers index what the
/// model's validation proved in range).
#[inline]
pub(crate) fn at(s: &[Real], i: usize) -> Vec3 {
    match s.get(3 * i..3 * i + 3) {
        Some(v) => [v[0], v[1], v[2]],
        None => [0.0; 3],
    }
}
