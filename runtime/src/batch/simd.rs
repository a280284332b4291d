//! The production batch: eight nodes per nalgebra `Vector3<simba::simd::WideF32x8>`
//! (`wide::f32x8` lanes: two SSE registers, or one AVX register with `target-cpu` flags), with
//! simba's lane-wise compare and select. It measured faster than the same batch on plain
//! `[f32; 8]` arrays with default and native flags alike (`docs/batched-correction.md`). The square roots are wide's `sqrt` (the hardware's,
//! correctly rounded, so equal to the scalar path's `libm::sqrtf`); atan2 is the lane
//! function of [`super::math`] applied to the eight lanes of a vector, tanh its `wide::f32x8`
//! one.

use nalgebra::Vector3;
use simba::simd::{
    SimdBool, SimdComplexField, SimdPartialOrd, SimdValue, WideBoolF32x8, WideF32x8,
};

use super::math::{LANES, atan2, tanh};
use super::{BLOCK, WideNet};
use crate::Real;
use crate::correction::{MW_SERIES, MW_SERIES_TERMS, modal_warp_coefficients};
use crate::net::{INPUTS, MAX_WIDTH, OUTPUTS};
use core::f32::consts::FRAC_PI_2;

type W = WideF32x8;
type B = WideBoolF32x8;
type V = Vector3<W>;

const TINY: f32 = 1e-14;
const PARALLEL: f32 = 1e-6;

#[inline(always)]
fn splat(v: f32) -> W {
    W::splat(v)
}

/// `max(a, b)` and `min(a, b)` of finite lanes: one instruction each, without the NaN
/// fix-up simba's `simd_max` / `simd_min` carry on AVX.
#[inline(always)]
fn max(a: W, b: W) -> W {
    WideF32x8(a.0.fast_max(b.0))
}

#[inline(always)]
fn min(a: W, b: W) -> W {
    WideF32x8(a.0.fast_min(b.0))
}

#[inline(always)]
fn finite(v: W) -> B {
    v.simd_abs().simd_lt(splat(f32::INFINITY))
}

#[inline(always)]
fn select3(m: B, a: V, b: V) -> V {
    V::new(a.x.select(m, b.x), a.y.select(m, b.y), a.z.select(m, b.z))
}

#[inline(always)]
fn gather3(s: &[Real]) -> V {
    let mut v = [[0.0; LANES]; 3];
    let [x, y, z] = &mut v;
    let cols = x.iter_mut().zip(y.iter_mut()).zip(z.iter_mut());
    for (((x, y), z), c) in cols.zip(s.chunks_exact(3)) {
        (*x, *y, *z) = (c[0], c[1], c[2]);
    }
    let [x, y, z] = v;
    V::new(W::from(x), W::from(y), W::from(z))
}

/// `crate::correction::align` for eight lanes.
#[inline(always)]
fn align(u: &V, w: &V) -> ([V; 3], [W; 3]) {
    let (zero, one, tiny) = (splat(0.0), splat(1.0), splat(TINY));
    let un = u.norm();
    let wn = w.norm();
    let short = un.simd_lt(tiny) | wn.simd_lt(tiny);
    let y: [f32; LANES] = u.cross(w).norm().into();
    let x: [f32; LANES] = u.dot(w).into();
    let mut a = y;
    for (a, x) in a.iter_mut().zip(x) {
        *a = atan2(*a, x);
    }
    let angle = splat(FRAC_PI_2).select(short, W::from(a));
    let identity = un.simd_lt(tiny) | !finite(un);

    // Divides, as the scalar path: w's part across û below cancels, so for w nearly
    // parallel to u a last-bit change in ê_y would turn ê_x by far more.
    let ey = u.unscale(un);
    let along = ey.dot(w);
    let wp = w - ey * along;
    let wpn = wp.norm();
    let general = wpn.simd_ge((splat(PARALLEL) * wn).simd_max(tiny));
    let ex_general = wp.unscale(wpn);

    let (a0, a1, a2) = (ey.x.simd_abs(), ey.y.simd_abs(), ey.z.simd_abs());
    let pick1 = a1.simd_lt(a0);
    let best = a1.select(pick1, a0);
    let pick2 = a2.simd_lt(best);
    let on1 = pick1 & !pick2;
    let on0 = !pick1 & !pick2;
    let e = V::new(
        one.select(on0, zero),
        one.select(on1, zero),
        one.select(pick2, zero),
    );
    let t = ey.z.select(pick2, ey.y.select(on1, ey.x));
    let v = e - ey * t;
    let ex_parallel = v.unscale(v.norm());

    let ex = select3(general, ex_general, ex_parallel);
    let ez = ex.cross(&ey);
    let q = [
        select3(identity, V::new(one, zero, zero), ex),
        select3(identity, V::new(zero, one, zero), ey),
        select3(identity, V::new(zero, zero, one), ez),
    ];
    (q, [un, wn, angle])
}

/// The two activation vectors of [`forward`] (4 KiB), kept across batches (and, through
/// `super::correct_with`, across calls) so that they are zeroed once, not per batch: every
/// entry a layer reads was written by the layer before it.
pub(crate) struct Scratch {
    a: [W; MAX_WIDTH],
    b: [W; MAX_WIDTH],
}

impl Scratch {
    /// Zeroed buffers.
    pub(crate) fn new() -> Self {
        Scratch {
            a: [splat(0.0); MAX_WIDTH],
            b: [splat(0.0); MAX_WIDTH],
        }
    }
}

/// Output blocks summed in one pass over the inputs: enough independent sums to keep the
/// multiply-add units busy (eight registers: one block of four two-register vectors with
/// SSE, two blocks of one-register vectors with AVX).
const BLOCKS_TOGETHER: usize = if cfg!(target_feature = "avx") { 2 } else { 1 };

/// `acc[i] += W[4b + i][j] x_j` over the inputs j for the block whose weights are `w` (input
/// major, four outputs per input: the widened layout of `super`), in source order. The
/// multiply-adds are fused where the target has FMA.
#[inline(always)]
fn dense_block(w: &[[f32; BLOCK]], x: &[W]) -> [W; BLOCK] {
    let mut acc = [splat(0.0); BLOCK];
    for (wj, xj) in w.iter().zip(x) {
        for (a, &wo) in acc.iter_mut().zip(wj) {
            *a = splat(wo).simd_mul_add(*xj, *a);
        }
    }
    acc
}

/// [`dense_block`] of weights `w0` over inputs `x0` and of `w1` over `x1` in one pass: eight
/// independent sums (two blocks over the same inputs, or one block over two halves of them;
/// `x1` may be one longer than `x0`).
#[inline(always)]
fn dense_block_pair(
    w0: &[[f32; BLOCK]],
    x0: &[W],
    w1: &[[f32; BLOCK]],
    x1: &[W],
) -> [W; 2 * BLOCK] {
    let mut acc = [splat(0.0); 2 * BLOCK];
    let (a0, a1) = acc.split_at_mut(BLOCK);
    let n = w0.len().min(x0.len());
    for ((wj0, xj0), (wj1, xj1)) in w0.iter().zip(x0).zip(w1.iter().zip(x1)) {
        for (a, &wo) in a0.iter_mut().zip(wj0) {
            *a = splat(wo).simd_mul_add(*xj0, *a);
        }
        for (a, &wo) in a1.iter_mut().zip(wj1) {
            *a = splat(wo).simd_mul_add(*xj1, *a);
        }
    }
    for (wj1, xj1) in w1.iter().zip(x1).skip(n) {
        for (a, &wo) in a1.iter_mut().zip(wj1) {
            *a = splat(wo).simd_mul_add(*xj1, *a);
        }
    }
    acc
}

/// One dense layer `s ⊙ (W x) + b` into `out` (`pad(n_out)` long) from the layer's widened
/// weights, scales and biases.
#[inline(always)]
fn dense(weights: &[f32], scales: &[f32], biases: &[f32], x: &[W], out: &mut [W]) {
    let n_in = x.len().max(1);
    let group = BLOCKS_TOGETHER * BLOCK;
    let outs = out.chunks_mut(group);
    let rows = weights.chunks(group * n_in);
    let sbs = scales.chunks(group).zip(biases.chunks(group));
    for ((out, w), (s, b)) in outs.zip(rows).zip(sbs) {
        let (w, _) = w.as_chunks::<BLOCK>();
        let mut sums = [splat(0.0); BLOCKS_TOGETHER * BLOCK];
        if BLOCKS_TOGETHER == 2 && w.len() == 2 * n_in {
            let (w0, w1) = w.split_at(n_in);
            for (sum, v) in sums.iter_mut().zip(dense_block_pair(w0, x, w1, x)) {
                *sum = v;
            }
        } else if BLOCKS_TOGETHER == 2 {
            // A lone last block (the output layer's, or an odd block count's last): the sums
            // over the two halves of the inputs side by side, again eight independent
            // chains, then added.
            let h = n_in / 2;
            let (w0, w1) = w.split_at(h.min(w.len()));
            let (x0, x1) = x.split_at(h.min(x.len()));
            let halves = dense_block_pair(w0, x0, w1, x1);
            let (lo, hi) = halves.split_at(BLOCK);
            for ((sum, a), b) in sums.iter_mut().zip(lo).zip(hi) {
                *sum = *a + *b;
            }
        } else {
            // SSE: one block at a time already fills the registers.
            for (sum, w) in sums.chunks_exact_mut(BLOCK).zip(w.chunks(n_in)) {
                for (sum, v) in sum.iter_mut().zip(dense_block(w, x)) {
                    *sum = v;
                }
            }
        }
        for (((o, a), &s), &b) in out.iter_mut().zip(sums).zip(s).zip(b) {
            *o = splat(s).simd_mul_add(a, splat(b));
        }
    }
}

/// The guarded forward of [`crate::net::Net::forward`] for eight lanes of finite features,
/// per lane the same operations in the same order (module doc of `super`) up to rounding: δ
/// in the aligned frame, already multiplied by the relative scale.
#[inline(always)]
fn forward(net: &WideNet<'_>, f: &[W; INPUTS], scratch: &mut Scratch) -> [W; OUTPUTS] {
    let zero = splat(0.0);
    let Scratch { a, b } = scratch;
    for (k, (x, fk)) in a.iter_mut().zip(f).enumerate() {
        let (lo, hi) = (splat(net.feature_min[k]), splat(net.feature_max[k]));
        let (mu, sd) = (splat(net.input_mean[k]), splat(net.input_std[k]));
        // The features are finite here (a lane with any other is zeroed before).
        *x = (min(max(*fk, lo), hi) - mu) / sd;
    }
    let (mut cur, mut next) = (a, b);
    let last = net.layers.saturating_sub(1);
    let mut rest = net.weights;
    for l in 0..net.layers {
        let n_in = net.sizes.get(l).copied().unwrap_or(0);
        let n_out = net.sizes.get(l + 1).copied().unwrap_or(0);
        let n_pad = super::pad(n_out);
        let (block, tail) = rest.split_at(rest.len().min(super::layer_len(n_in, n_out)));
        rest = tail;
        let (weights, sb) = block.split_at(block.len().min(n_pad * n_in));
        let (scales, biases) = sb.split_at(sb.len().min(n_pad));
        let x = cur.get(..n_in).unwrap_or(&[]);
        let out = next.get_mut(..n_pad).unwrap_or(&mut []);
        dense(weights, scales, biases, x, out);
        if l < last {
            // The whole layer at once: its units are independent, so their tanh overlap.
            for o in out.iter_mut().take(n_out) {
                *o = WideF32x8(tanh(o.0));
            }
        }
        core::mem::swap(&mut cur, &mut next);
    }
    let mut y = [zero; OUTPUTS];
    for (c, (v, z)) in y.iter_mut().zip(cur.iter()).enumerate() {
        *v = splat(net.output_mean[c]) + splat(net.output_std[c]) * *z;
    }
    let m = y.iter().fold(zero, |m, v| max(m, v.simd_abs()));
    let positive = m.simd_gt(zero);
    let safe_m = m.select(positive, splat(1.0));
    let sum = y.iter().fold(zero, |acc, v| {
        let r = *v / safe_m;
        acc + r * r
    });
    let norm = safe_m * sum.simd_sqrt();
    let bound = splat(net.output_bound);
    let cap = positive & norm.simd_gt(bound);
    let k = (bound / norm).select(cap, splat(1.0));
    let scale = max(min(f[0], splat(net.feature_max[0])), zero);
    let [y0, y1, y2] = y;
    [y0 * k * scale, y1 * k * scale, y2 * k * scale]
}

/// `crate::correction::modal_warp_delta` for eight lanes: the series of a and b where every
/// lane has θ < 2, the closed form lane by lane otherwise; zero in a lane that is not finite.
#[inline(always)]
pub(super) fn modal_warp_delta(u: &V, w: &V) -> V {
    let t2 = w.dot(w);
    let (a, b) = if t2.simd_lt(splat(MW_SERIES)).all() {
        // The scalar path's series, term for term in the same order.
        let [a, b] = MW_SERIES_TERMS.map(|c| {
            let c = c.map(splat);
            c[0] - t2 * (c[1] - t2 * (c[2] - t2 * (c[3] - t2 * (c[4] - t2 * (c[5] - t2 * c[6])))))
        });
        (a, b)
    } else {
        let ab: [(f32, f32); LANES] = {
            let t: [f32; LANES] = t2.into();
            t.map(modal_warp_coefficients)
        };
        (W::from(ab.map(|p| p.0)), W::from(ab.map(|p| p.1)))
    };
    let wu = w.cross(u);
    let wwu = w.cross(&wu);
    let d = wu * a + wwu * b;
    let ok = finite(d.x) & finite(d.y) & finite(d.z);
    let zero = splat(0.0);
    V::new(
        d.x.select(ok, zero),
        d.y.select(ok, zero),
        d.z.select(ok, zero),
    )
}

/// One batch of at most eight nodes (fewer lanes are padded with zeros and discarded).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn batch(
    net: &WideNet<'_>,
    scratch: &mut Scratch,
    radius: Real,
    poisson: Real,
    u: &[Real],
    w: &[Real],
    gh: &[Real],
    pd: &[Real],
    du: &mut [Real],
) {
    let ut = gather3(u);
    let u = ut.unscale(splat(radius));
    let w = gather3(w);
    let (mut gl, mut hl) = ([0.0; LANES], [0.0; LANES]);
    let (mut pl, mut dl) = ([0.0; LANES], [0.0; LANES]);
    for ((g, h), s) in gl.iter_mut().zip(hl.iter_mut()).zip(gh.chunks_exact(2)) {
        (*g, *h) = (s[0], s[1]);
    }
    for ((p, d), s) in pl.iter_mut().zip(dl.iter_mut()).zip(pd.chunks_exact(2)) {
        (*p, *d) = (s[0], s[1]);
    }
    let (q, [un, wn, angle]) = align(&u, &w);
    let mut f = [
        un,
        wn,
        angle,
        W::from(gl),
        W::from(pl),
        W::from(dl),
        splat(poisson),
        W::from(hl),
    ];
    let mut ok = B::splat(true);
    for x in &f {
        ok = ok & finite(*x);
    }
    for row in &q {
        for x in row.iter() {
            ok = ok & finite(*x);
        }
    }
    let zero = splat(0.0);
    for x in f.iter_mut() {
        *x = x.select(ok, zero);
    }
    let y = forward(net, &f, scratch);
    let r = splat(radius);
    let world = (q[0] * y[0] + q[1] * y[1] + q[2] * y[2]) * r;
    let mut world = V::new(
        world.x.select(ok, zero),
        world.y.select(ok, zero),
        world.z.select(ok, zero),
    );
    // The base stands where the network gives nothing.
    if net.base == crate::net::CorrectionBase::ModalWarping {
        world += modal_warp_delta(&ut, &w);
    }
    let [x, y, z]: [[f32; LANES]; 3] = [world.x.into(), world.y.into(), world.z.into()];
    for (((o, x), y), z) in du.chunks_exact_mut(3).zip(x).zip(y).zip(z) {
        o.copy_from_slice(&[x, y, z]);
    }
}
