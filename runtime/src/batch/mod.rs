//! The network correction δu of paper §3.3 and §5 for many nodes, eight at a time in
//! structure-of-arrays form, so that each step of it is one vector instruction over eight
//! nodes (ARCHITECTURE.md step 11e; the scalar `crate::correction::correct_node` is its oracle).
//!
//! Per node, with ũ its linear displacement (mesh units), w the axial vector of its eq. 6
//! stencil, g, h, p, d its static and load features, ν Poisson's ratio and ρ the unit-sphere
//! radius:
//!
//! ```text
//! u = ũ / ρ,   Q = rows(ŵ_⊥, û, ŵ_⊥ × û),   f = [|u|, |w|, atan2(|u × w|, u · w), g, p, d, ν, h]
//! δu = ρ Qᵀ N(f)       (N the guarded network of `crate::net`, output already × s = |u| capped)
//! ```
//!
//! with the scalar path's degenerate cases as lane masks: |u| < 1e-14 (or not finite) gives
//! Q = I, |u| or |w| < 1e-14 gives ∠ = π/2, w parallel to u (|w_⊥| < 1e-6 |w|) takes ê_x from
//! the world axis least aligned with û, and a node with any non-finite feature or frame entry
//! gets δu = 0 (the linear ũ stands). Every lane runs the same instructions whatever its data:
//! the time per batch is fixed by the network's shape.
//!
//! The network's weights (f32, i16 or i8) are widened once into an f32 buffer the caller owns
//! ([`widened_len`], [`widen_weights`]), laid out for the batched matvec: per layer, outputs in
//! blocks of four, and within a block input-major (`W[4b + i][j]` at `4 (b n_in + j) + i`), so
//! the matvec's inner loop broadcasts four weights onto eight lanes of one input; then the
//! layer's ⌈n_out/4⌉·4 scales (1 for f32 weights, whose `1 · a` is exactly `a`) and as many
//! biases, padding rows zero. The batched forward reads only f32. The hidden units always use
//! the fast [`tanh`] (`crate::net::tanh`).
//!
//! The lanes are nalgebra `Vector3<simba::simd::WideF32x8>` (`simd.rs`); the same batch on
//! plain `[f32; 8]` arrays measured slower (`docs/batched-correction.md`). The lanes are
//! tested against the scalar path (`scalar.rs`, test-only: node by node through
//! `crate::correction`). Per lane the operations and their order are the scalar path's —
//! frame, features, clamps, `s Σ W x + b`, tanh, saturation, rotation back — and the square
//! roots are correctly rounded on both sides, so on a target without FMA (the default x86-64
//! one) the two agree to the last bit except through the angle feature: the batched
//! `math::atan2` is branch-free (max error 2.68e-7 rad against the exact value; libm's
//! `atan2f` ≈ 1e-7). Where the target has FMA (`-C target-cpu=x86-64-v3`, aarch64) the
//! matvec's and tanh's multiply-adds are fused (one rounding instead of two), and with AVX the
//! output layer's sums run over the two halves of its inputs and are then added, so those
//! builds differ from the scalar path, and from the default build, in the last bits; the
//! oracle test's tolerance covers every build. See `docs/batched-correction.md` for the cost.
//!
//! [`tanh`]: crate::net::tanh

pub(crate) mod math;
#[cfg(test)]
mod scalar;
mod simd;

use core::fmt;

use crate::Real;
use crate::net::{INPUTS, MAX_LAYERS, Net, OUTPUTS};

pub use math::LANES;
pub(crate) use simd::Scratch;

/// Outputs per matvec block.
const BLOCK: usize = 4;

/// `n` rounded up to a multiple of [`BLOCK`].
const fn pad(n: usize) -> usize {
    n.div_ceil(BLOCK) * BLOCK
}

/// Floats of one widened layer: weights, scales and biases of `pad(n_out)` rows.
const fn layer_len(n_in: usize, n_out: usize) -> usize {
    pad(n_out) * (n_in + 2)
}

/// Why a batched call refused its arguments (nothing was written).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum BatchError {
    /// The widened-weight buffer is shorter than [`widened_len`].
    StorageTooSmall,
    /// The per-node slices disagree in length (3 per node for ũ, w and δu, 2 for g and h,
    /// 2 for p and d).
    Length,
}

impl fmt::Display for BatchError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::StorageTooSmall => "widened-weight buffer too small for the network",
            Self::Length => "per-node slices of different lengths",
        })
    }
}

impl core::error::Error for BatchError {}

/// A network with its weights widened to f32 in caller storage, ready for [`correct`].
#[derive(Clone, Copy, Debug)]
pub struct WideNet<'a> {
    layers: usize,
    sizes: [usize; MAX_LAYERS + 1],
    input_mean: [f32; INPUTS],
    input_std: [f32; INPUTS],
    feature_min: [f32; INPUTS],
    feature_max: [f32; INPUTS],
    output_mean: [f32; OUTPUTS],
    output_std: [f32; OUTPUTS],
    output_bound: f32,
    base: crate::net::CorrectionBase,
    weights: &'a [f32],
}

impl<'a> WideNet<'a> {
    /// `net` over weights already widened by [`widen_weights`] into `widened` (exactly
    /// [`widened_len`] words): a view, nothing is copied. `None` if the length is wrong.
    pub(crate) fn view(net: &Net<'_>, widened: &'a [f32]) -> Option<Self> {
        if widened.len() != widened_len(net) {
            return None;
        }
        let sizes_in = net.layer_sizes();
        let mut sizes = [0usize; MAX_LAYERS + 1];
        for (d, &s) in sizes.iter_mut().zip(sizes_in) {
            *d = s;
        }
        let (input_mean, input_std, output_mean, output_std) = net.standardisation();
        let (feature_min, feature_max) = net.feature_range();
        Some(WideNet {
            layers: sizes_in.len().saturating_sub(1),
            sizes,
            input_mean,
            input_std,
            feature_min: *feature_min,
            feature_max: *feature_max,
            output_mean,
            output_std,
            output_bound: net.output_bound(),
            base: net.base(),
            weights: widened,
        })
    }
}

/// The f32 words [`widen_weights`] needs for `net`: Σ over layers of
/// `⌈n_out / 4⌉ · 4 · (n_in + 2)`: 144 + 288 + 72 = 504 for 7-16-16-3, 792 for 7-16-16-16-3,
/// at most 8 · 64 · 66 = 33,792.
pub fn widened_len(net: &Net<'_>) -> usize {
    net.layer_sizes()
        .windows(2)
        .map(|w| layer_len(w[0], w[1]))
        .sum()
}

/// Widens `net`'s weights (f32, i16 or i8) once into `dst` (at least [`widened_len`] long)
/// in the batched layout (module doc) and copies its normalisation and guard.
///
/// # Errors
/// [`BatchError::StorageTooSmall`] if `dst` is too short; `dst` is then untouched.
pub fn widen_weights<'a>(net: &Net<'_>, dst: &'a mut [f32]) -> Result<WideNet<'a>, BatchError> {
    let need = widened_len(net);
    let dst = dst.get_mut(..need).ok_or(BatchError::StorageTooSmall)?;
    let sizes_in = net.layer_sizes();
    let mut sizes = [0usize; MAX_LAYERS + 1];
    for (d, &s) in sizes.iter_mut().zip(sizes_in) {
        *d = s;
    }
    let mut rest = &mut *dst;
    for (l, w) in sizes_in.windows(2).enumerate() {
        let (n_in, n_out) = (w[0], w[1]);
        let (block, tail) = core::mem::take(&mut rest).split_at_mut(layer_len(n_in, n_out));
        rest = tail;
        let (weights, sb) = block.split_at_mut(pad(n_out) * n_in);
        for (b, rows) in weights.chunks_exact_mut(BLOCK * n_in).enumerate() {
            for (j, four) in rows.chunks_exact_mut(BLOCK).enumerate() {
                for (i, v) in four.iter_mut().enumerate() {
                    *v = net.weight(l, BLOCK * b + i, j);
                }
            }
        }
        let (scales, biases) = sb.split_at_mut(pad(n_out));
        for (o, (s, b)) in scales.iter_mut().zip(biases.iter_mut()).enumerate() {
            (*s, *b) = net.scale_bias(l, o);
        }
    }
    let dst: &'a [f32] = dst;
    WideNet::view(net, dst).ok_or(BatchError::Length)
}

/// 3 per node in `u`, `w`, `du`, 2 in `gh` and `pd`.
fn check_lengths(
    u: &[Real],
    w: &[Real],
    gh: &[Real],
    pd: &[Real],
    du: &[Real],
) -> Result<(), BatchError> {
    let n = du.len() / 3;
    let lengths = [u.len(), w.len(), du.len(), gh.len(), pd.len()];
    if lengths != [3 * n, 3 * n, 3 * n, 2 * n, 2 * n] {
        return Err(BatchError::Length);
    }
    Ok(())
}

/// δu for every node, eight at a time (module doc). Per node i: `u[3i..3i+3]` its ũ (mesh
/// units), `w[3i..3i+3]` its stencil axial vector, `gh[2i]`, `gh[2i+1]` its geodesic g and
/// hold h, `pd[2i]`, `pd[2i+1]` its p and d; the correction goes to `du[3i..3i+3]` (0 for a
/// node with a non-finite feature), to be added to ũ. `radius` is ρ (> 0), `poisson` ν. A last batch of fewer than
/// eight nodes is padded.
///
/// Costs per node one eighth of a batch: about 30 lane operations for the frame, three
/// square roots and an atan2, then Σ ⌈n_out/4⌉ 4 n_in multiply-adds and one [`tanh`] per hidden
/// unit; uses 4 KiB of stack for the activations, zeroed once per call; allocates nothing.
///
/// # Errors
/// [`BatchError::Length`] if the slices disagree in node count; `du` is then untouched.
///
/// [`tanh`]: crate::net::tanh
#[allow(clippy::too_many_arguments)]
pub fn correct(
    net: &WideNet<'_>,
    radius: Real,
    poisson: Real,
    u: &[Real],
    w: &[Real],
    gh: &[Real],
    pd: &[Real],
    du: &mut [Real],
) -> Result<(), BatchError> {
    correct_with(net, &mut Scratch::new(), radius, poisson, u, w, gh, pd, du)
}

/// [`correct`] with the activation buffers `scratch` (zeroed once by `Scratch::new`), for a
/// caller that corrects many short node ranges in a row.
///
/// # Errors
/// As [`correct`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn correct_with(
    net: &WideNet<'_>,
    scratch: &mut Scratch,
    radius: Real,
    poisson: Real,
    u: &[Real],
    w: &[Real],
    gh: &[Real],
    pd: &[Real],
    du: &mut [Real],
) -> Result<(), BatchError> {
    check_lengths(u, w, gh, pd, du)?;
    let nodes = u
        .chunks(3 * LANES)
        .zip(w.chunks(3 * LANES))
        .zip(gh.chunks(2 * LANES))
        .zip(pd.chunks(2 * LANES));
    for ((((u, w), g), pd), du) in nodes.zip(du.chunks_mut(3 * LANES)) {
        simd::batch(net, scratch, radius, poisson, u, w, g, pd, du);
    }
    Ok(())
}

/// Adds modal warping's W_MW(w) ũ − ũ (`crate::correction::modal_warp_delta`) node by node to
/// `du`: the base of a [`crate::net::CorrectionBase::ModalWarping`] network, for the paths
/// that do not compute it in their lanes.
#[cfg(test)]
fn add_modal_warping(u: &[Real], w: &[Real], du: &mut [Real]) {
    let node = u.chunks_exact(3).zip(w.chunks_exact(3));
    for ((ui, wi), di) in node.zip(du.chunks_exact_mut(3)) {
        let dm = crate::correction::modal_warp_delta([ui[0], ui[1], ui[2]], [wi[0], wi[1], wi[2]]);
        di.iter_mut().zip(dm).for_each(|(d, m)| *d += m);
    }
}

#[cfg(test)]
mod tests;
