//! The guarded network forward of `crate::net` for eight nodes at once, over the widened f32
//! weights of [`crate::batch::WideNet`]: per lane the same operations in the same order as
//! [`crate::net::Net::forward`] (clamp, normalise, `s_o Σ_j W_oj x_j + b_o` summed over j in
//! order, [`crate::net::tanh`], the output map, the max-abs-prescaled saturation and the
//! relative scale), so the two agree to the last bit.
//!
//! The matvec runs over blocks of four outputs: per input j one load of x_j (eight lanes) and
//! four broadcast weights feed four accumulators of eight lanes, which keeps 32 accumulators in
//! registers on SSE and AVX alike.

use super::lanes::F8;
use crate::batch::math::{LANES, tanh};
use crate::batch::{BLOCK, WideNet};
use crate::net::{INPUTS, MAX_WIDTH, OUTPUTS};

/// Activations of one layer: one lane vector per unit.
type Acts = [[f32; LANES]; MAX_WIDTH];

/// One dense layer `y = s ⊙ (W x) + b` (then tanh if `hidden`) over the first `n_in` units
/// of `x`, for a layer block of `pad(n_out) (n_in + 2)` floats.
#[inline(always)]
fn layer(block: &[f32], n_in: usize, n_out_pad: usize, x: &Acts, y: &mut Acts, hidden: bool) {
    let (weights, rest) = block.split_at(block.len().min(n_out_pad * n_in));
    let (scales, biases) = rest.split_at(rest.len().min(n_out_pad));
    let outs = y.chunks_exact_mut(BLOCK);
    let rows = weights.chunks_exact(BLOCK * n_in.max(1));
    let sb = scales.chunks_exact(BLOCK).zip(biases.chunks_exact(BLOCK));
    for ((out, w), (s, b)) in outs.zip(rows).zip(sb) {
        let mut acc = [[0.0f32; LANES]; BLOCK];
        for (wj, xj) in w.chunks_exact(BLOCK).zip(x.iter()) {
            for (a, &wo) in acc.iter_mut().zip(wj) {
                for (al, &xl) in a.iter_mut().zip(xj) {
                    *al += wo * xl;
                }
            }
        }
        for (((o, a), &s), &b) in out.iter_mut().zip(acc).zip(s).zip(b) {
            for (ol, al) in o.iter_mut().zip(a) {
                *ol = s * al + b;
            }
            if hidden {
                for ol in o.iter_mut() {
                    *ol = tanh(*ol);
                }
            }
        }
    }
}

/// The guarded forward for eight lanes of (finite) features: δ in the aligned frame, already
/// multiplied by the relative scale s = clamp(|u|, 0, f_max\[0\]).
#[inline(always)]
pub(crate) fn forward(net: &WideNet<'_>, f: &[F8; INPUTS]) -> [F8; OUTPUTS] {
    let mut a: Acts = [[0.0; LANES]; MAX_WIDTH];
    let mut b: Acts = [[0.0; LANES]; MAX_WIDTH];
    for (k, (x, fk)) in a.iter_mut().zip(f).enumerate() {
        let (lo, hi) = (net.feature_min[k], net.feature_max[k]);
        let (mu, sd) = (net.input_mean[k], net.input_std[k]);
        // `max` then `min`, as the scalar clamp (total also for f_min = f_max).
        for (xl, &v) in x.iter_mut().zip(&fk.0) {
            *xl = (v.max(lo).min(hi) - mu) / sd;
        }
    }
    let (mut cur, mut next) = (&mut a, &mut b);
    let last = net.layers.saturating_sub(1);
    let mut rest = net.weights;
    for l in 0..net.layers {
        let n_in = net.sizes.get(l).copied().unwrap_or(0);
        let n_out = net.sizes.get(l + 1).copied().unwrap_or(0);
        let len = crate::batch::layer_len(n_in, n_out);
        let (block, tail) = rest.split_at(rest.len().min(len));
        rest = tail;
        layer(block, n_in, crate::batch::pad(n_out), cur, next, l < last);
        core::mem::swap(&mut cur, &mut next);
    }
    let mut y = [F8::splat(0.0); OUTPUTS];
    for (c, (v, z)) in y.iter_mut().zip(cur.iter()).enumerate() {
        *v = net.output_mean[c] + net.output_std[c] * F8(*z);
    }
    // |y| with a max-abs prescale so that it cannot overflow; a lane with m = 0 or |y| ≤ B
    // is multiplied by exactly 1.
    let zero = F8::splat(0.0);
    let m = y.iter().fold(zero, |m, v| m.max(v.abs()));
    let positive = m.gt(zero);
    let safe_m = positive.select(m, F8::splat(1.0));
    let sum = y.iter().fold(zero, |acc, v| {
        let r = *v / safe_m;
        acc + r * r
    });
    let norm = safe_m * sum.sqrt();
    let bound = F8::splat(net.output_bound);
    let cap = positive & norm.gt(bound);
    let k = cap.select(bound / norm, F8::splat(1.0));
    let scale = f[0].min(F8::splat(net.feature_max[0])).max(zero);
    y.map(|v| v * k * scale)
}
