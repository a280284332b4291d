//! The network correction u = ũ + δu, node by node (paper §3.3 and §5; ARCHITECTURE.md step 11e).
//!
//! For output node i (stored node k) with linear displacement ũ_k (mesh units):
//!
//! 1. w_k = axial(skew G_k), `G_k = Σ_j (ũ_j − ũ_k) w_kjᵀ` from the eq. 6 stencil;
//! 2. the alignment of §5: with u = ũ_k / ρ (ρ the unit-sphere radius), Q has rows
//!    (ê_x, ê_y, ê_z) = (ŵ_⊥, û, ŵ_⊥ × û), so Q u = |u| ŷ and Q w lies in the xy-plane on +x;
//! 3. the eight features `[|u|, |w|, ∠(u, w), g_k, p_i, d_i, ν, h_k]` (the host's
//!    `precompute::features` order), the angle as `atan2(|u × w|, u · w)`;
//! 4. the guarded forward pass `δ = N(features)` (`crate::net`: features clamped to the
//!    training range, |δ| saturated);
//! 5. back to the world frame and mesh units, `δu = ρ Qᵀ δ`, and `u = ũ + δu`.
//!
//! p and d depend on the load direction e only (directional fields: potential
//! `p = ((x̄ − c)·e − min) / (max − min)` over the stored nodes, digression
//! `d = ∠(x̄ − x̄_a, e)`, eq. 9). They are recomputed, O(N_s), only when e changes, and cached
//! in caller storage (2 per output node). With the `circular` feature, a load with a circular
//! field (`Circular`, axis â through the point c_a) uses the circular features
//! instead, as the host's `FieldShape::Circular`: `p = |r_⊥| / max |r_⊥|` with
//! `r_⊥ = r − â (â · r)`, `r = x̄ − c̄_a` (unit-sphere coordinates, c̄_a = (c_a − centre) / ρ),
//! and d = −1; recomputed, O(N_s), only when the axis or its point changes.
//!
//! The min/max of the potential runs over the **stored** nodes, the host's over all mesh
//! nodes. A linear function's extremes over a point set lie at vertices of its convex hull,
//! which are boundary nodes, so for assets that store every node or every surface node the
//! two agree exactly.
//!
//! Degenerate cases follow the host (`precompute::features::align`): |u| tiny gives Q = I
//! and ∠ = π/2; w (almost) parallel to u takes ê_x from the world axis least aligned with u.
//! In f32 "almost parallel" means |w_⊥| < 1e-6 |w| (the host, in f64, uses 1e-14), because
//! f32 round-off leaves |w_⊥| ≈ 1e-7 |w| for exactly parallel vectors. A feature that is not
//! finite (a displacement near `f32::MAX`) skips the correction: the linear ũ stands.

use crate::Real;
#[cfg(test)]
use crate::net::Net;
#[cfg(test)]
use crate::net::OUTPUTS;
use crate::net::{CorrectionBase, INPUTS};
use crate::vec3::{at, cross, dot, norm};
use crate::warping::axial_vector;

/// Norms below this count as zero (as the host's `align::TINY`).
const TINY: Real = 1e-14;

/// Relative size of w's part perpendicular to u below which w counts as parallel to u.
const PARALLEL: Real = 1e-6;

/// The static data of the network sections, borrowed from the model's bytes.
pub(crate) use crate::net_nodes::NetNodeData as NetStatic;

/// `e / |e|`, or `None` for a zero or non-finite vector.
pub(crate) use crate::vec3::unit as unit_direction;

/// Fills `pd` (p, d per output node) for the unit direction `e`; `e = 0` gives the host's
/// zero-direction values p = 0, d = π/2.
pub(crate) fn potential_digression(
    st: &NetStatic<'_>,
    output_nodes: &[u32],
    e: [Real; 3],
    pd: &mut [Real],
) {
    let c = st.centroid;
    let proj = |k: usize| {
        let x = at(st.rest_unit, k);
        dot([x[0] - c[0], x[1] - c[1], x[2] - c[2]], e)
    };
    let (mut lo, mut hi) = (Real::INFINITY, Real::NEG_INFINITY);
    for k in 0..st.geodesic.len() {
        let p = proj(k);
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let span = hi - lo;
    for (slot, &k) in pd.chunks_exact_mut(2).zip(output_nodes) {
        let k = k as usize;
        let p = if span > 0.0 {
            (proj(k) - lo) / span
        } else {
            0.0
        };
        let x = at(st.rest_unit, k);
        let a = at(st.nearest_anchor, k);
        let r = [x[0] - a[0], x[1] - a[1], x[2] - a[2]];
        // atan2(|r × e|, r · e) is the arccos of eq. 9 without acos's loss near 0 and π.
        let d = if norm(r) > 0.0 {
            libm::atan2f(norm(cross(r, e)), dot(r, e))
        } else {
            core::f32::consts::FRAC_PI_2
        };
        slot[0] = p;
        slot[1] = d;
    }
}

/// Fills `pd` (p, d per output node) for a circular field about the unit axis `axis` through
/// `point` (mesh coordinates): p the distance to the axis over the largest one among the stored
/// nodes (0 if every node is on the axis), d = −1 (the host's `FieldShape::Circular`).
#[cfg(feature = "circular")]
pub(crate) fn circular_potential(
    st: &NetStatic<'_>,
    output_nodes: &[u32],
    axis: [Real; 3],
    point: [Real; 3],
    pd: &mut [Real],
) {
    let c = core::array::from_fn::<Real, 3, _>(|a| (point[a] - st.center[a]) / st.radius);
    let dist = |k: usize| {
        let x = at(st.rest_unit, k);
        let r = [x[0] - c[0], x[1] - c[1], x[2] - c[2]];
        let along = dot(r, axis);
        norm([
            r[0] - axis[0] * along,
            r[1] - axis[1] * along,
            r[2] - axis[2] * along,
        ])
    };
    let mut hi: Real = 0.0;
    for k in 0..st.geodesic.len() {
        hi = hi.max(dist(k));
    }
    // A point far outside the body can overflow the distances: then p = 0 (and the load's
    // forces overflow too, which the step refuses before it gets here).
    let ok = hi > 0.0 && hi.is_finite();
    for (slot, &k) in pd.chunks_exact_mut(2).zip(output_nodes) {
        slot[0] = if ok { dist(k as usize) / hi } else { 0.0 };
        slot[1] = -1.0;
    }
}

/// The aligned frame (rows ê_x, ê_y, ê_z) and the three kinematic features of one node.
pub(crate) fn align(u: [Real; 3], w: [Real; 3]) -> ([[Real; 3]; 3], [Real; 3]) {
    let un = norm(u);
    let wn = norm(w);
    let angle = if un < TINY || wn < TINY {
        core::f32::consts::FRAC_PI_2
    } else {
        libm::atan2f(norm(cross(u, w)), dot(u, w))
    };
    let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    if un < TINY || !un.is_finite() {
        return (id, [un, wn, angle]);
    }
    let ey = u.map(|x| x / un);
    let along = dot(ey, w);
    let wp = [
        w[0] - ey[0] * along,
        w[1] - ey[1] * along,
        w[2] - ey[2] * along,
    ];
    let wpn = norm(wp);
    let ex = if wpn >= (PARALLEL * wn).max(TINY) {
        wp.map(|x| x / wpn)
    } else {
        let mut axis = 0;
        for a in 1..3 {
            if ey[a].abs() < ey[axis].abs() {
                axis = a;
            }
        }
        let e = id[axis];
        let t = ey[axis];
        let v = [e[0] - ey[0] * t, e[1] - ey[1] * t, e[2] - ey[2] * t];
        let n = norm(v);
        v.map(|x| x / n)
    };
    let ez = cross(ex, ey);
    ([ex, ey, ez], [un, wn, angle])
}

/// Node features and frame for stored node `k` (p, d given), or `None` if not finite.
pub(crate) fn node_features(
    st: &NetStatic<'_>,
    k: usize,
    neighbours: &[u32],
    weights: &[Real],
    displacement: &[Real],
    p: Real,
    d: Real,
) -> Option<([Real; INPUTS], [[Real; 3]; 3])> {
    let ut = at(displacement, k);
    let u = ut.map(|x| x / st.radius);
    let w = axial_vector(k, neighbours, weights, displacement);
    let (q, [un, wn, angle]) = align(u, w);
    let g = st.geodesic.get(k).copied().unwrap_or(0.0);
    let h = st.hold.get(k).copied().unwrap_or(0.0);
    let f = [un, wn, angle, g, p, d, st.poisson, h];
    let finite = f.iter().all(|x| x.is_finite()) && q.iter().flatten().all(|x| x.is_finite());
    finite.then_some((f, q))
}

/// Modal warping's coefficients (a, b) for t2 = θ² (see [`modal_warp_delta`]).
#[inline]
pub(crate) fn modal_warp_coefficients(t2: Real) -> (Real, Real) {
    if t2 < MW_SERIES {
        // a = Σ (−θ²)^k / (2k + 2)!, b = Σ (−θ²)^k / (2k + 3)!, k ≤ 6: the first omitted
        // terms are below 8e-10 for θ < 2.
        let [a, b] = MW_SERIES_TERMS.map(|c| {
            c[0] - t2 * (c[1] - t2 * (c[2] - t2 * (c[3] - t2 * (c[4] - t2 * (c[5] - t2 * c[6])))))
        });
        (a, b)
    } else {
        let t = libm::sqrtf(t2);
        let s = libm::sinf(0.5 * t) / (0.5 * t);
        (0.5 * s * s, (t - libm::sinf(t)) / (t2 * t))
    }
}

/// θ² below which [`modal_warp_coefficients`] sums the series.
pub(crate) const MW_SERIES: Real = 4.0;

/// The series coefficients 1/(2k + 2)! (a) and 1/(2k + 3)! (b), k = 0 … 6.
pub(crate) const MW_SERIES_TERMS: [[Real; 7]; 2] = [
    [
        1.0 / 2.0,
        1.0 / 24.0,
        1.0 / 720.0,
        1.0 / 40_320.0,
        1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        1.0 / 87_178_291_200.0,
    ],
    [
        1.0 / 6.0,
        1.0 / 120.0,
        1.0 / 5_040.0,
        1.0 / 362_880.0,
        1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        1.0 / 1_307_674_368_000.0,
    ],
];

/// Modal warping's change of a node's displacement, W_MW(w) u − u = a (w × u) + b (w × (w × u))
/// (paper eq. 4, static form) with a = (1 − cos θ)/θ², b = (θ − sin θ)/θ³, θ = |w|: the base
/// a [`crate::net::CorrectionBase::ModalWarping`] network corrects. Below θ = 2 both
/// coefficients come from their series to θ¹² (no cancellation, and no sine: most nodes of a
/// deformed body), above it from the closed form. |a θ| ≤ 0.73 and |b θ²| ≤ 1.22 for every θ, so the change stays within
/// 2 |u| however large w is; zero if anything is not finite.
pub(crate) fn modal_warp_delta(u: [Real; 3], w: [Real; 3]) -> [Real; 3] {
    let (a, b) = modal_warp_coefficients(dot(w, w));
    let wu = cross(w, u);
    let wwu = cross(w, wu);
    let d = core::array::from_fn(|i| a * wu[i] + b * wwu[i]);
    if d.iter().all(|x: &Real| x.is_finite()) {
        d
    } else {
        [0.0; 3]
    }
}

/// The world-frame, mesh-unit correction ρ Qᵀ δ for the aligned-frame network output δ.
#[inline]
#[cfg(test)]
pub(crate) fn to_world(radius: Real, q: &[[Real; 3]; 3], delta: [Real; OUTPUTS]) -> [Real; 3] {
    core::array::from_fn(|a| {
        radius * (q[0][a] * delta[0] + q[1][a] * delta[1] + q[2][a] * delta[2])
    })
}

/// Stored node k's base displacement, the one a network of base `base` corrects: ũ_k, or
/// modal warping's W_MW(w_k) ũ_k.
#[inline]
pub(crate) fn correction_base(
    base: CorrectionBase,
    k: usize,
    neighbours: &[u32],
    weights: &[Real],
    displacement: &[Real],
) -> [Real; 3] {
    let ut = at(displacement, k);
    match base {
        CorrectionBase::Linear => ut,
        CorrectionBase::ModalWarping => {
            let w = axial_vector(k, neighbours, weights, displacement);
            let dm = modal_warp_delta(ut, w);
            [ut[0] + dm[0], ut[1] + dm[1], ut[2] + dm[2]]
        }
    }
}

/// One node's corrected displacement: the base (ũ, or modal warping's W_MW(w) ũ) plus the
/// network's correction. `None` leaves ũ: a linear-base network whose features are not finite.
/// With the modal-warping base such a node keeps the base.
#[cfg(test)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn correct_node(
    net: &Net<'_>,
    st: &NetStatic<'_>,
    k: usize,
    neighbours: &[u32],
    weights: &[Real],
    displacement: &[Real],
    p: Real,
    d: Real,
) -> Option<[Real; 3]> {
    let base = correction_base(net.base(), k, neighbours, weights, displacement);
    let Some((f, q)) = node_features(st, k, neighbours, weights, displacement, p, d) else {
        return (net.base() == CorrectionBase::ModalWarping).then_some(base);
    };
    let mut delta = [0.0; OUTPUTS];
    if net.forward(&f, &mut delta).is_err() {
        return (net.base() == CorrectionBase::ModalWarping).then_some(base);
    }
    let du = to_world(st.radius, &q, delta);
    Some([base[0] + du[0], base[1] + du[1], base[2] + du[2]])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// W_MW(w) u − u from the matrix ∫₀¹ exp(s[w]×) ds by the midpoint rule in f64 (the
    /// integrand is smooth: 4000 points give ≈ 1e-8 relative).
    fn reference(u: [f64; 3], w: [f64; 3]) -> [f64; 3] {
        let cr = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let t = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        let n = 4000;
        let mut acc = [0.0; 3];
        for i in 0..n {
            let s = (i as f64 + 0.5) / n as f64;
            // exp(s[w]×) u − u by Rodrigues with angle s θ.
            let (st, ct) = ((s * t).sin(), (s * t).cos());
            let k = if t > 0.0 { w.map(|x| x / t) } else { [0.0; 3] };
            let ku = cr(k, u);
            let kku = cr(k, ku);
            for a in 0..3 {
                acc[a] += (st * ku[a] + (1.0 - ct) * kku[a]) / n as f64;
            }
        }
        acc
    }

    #[test]
    fn modal_warp_delta_matches_the_integral_on_both_branches() {
        let u = [0.3, -1.2, 0.7];
        for t in [0.0, 1e-4, 0.3, 1.0, 1.999, 2.0, 2.001, 3.0, 6.0, 40.0] {
            let dir = [0.48, 0.6, -0.64]; // unit
            let w = dir.map(|x| x * t);
            let got = modal_warp_delta(u.map(|x| x as f32), w.map(|x| x as f32));
            let want = reference(u, w);
            let scale = 1.4; // |u|
            for a in 0..3 {
                let e = (f64::from(got[a]) - want[a]).abs();
                assert!(
                    e < 2e-6 * scale,
                    "θ = {t}: component {a}: {} vs {}",
                    got[a],
                    want[a]
                );
            }
            let n = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            assert!(
                n(got.map(f64::from)) <= 2.0 * scale,
                "bounded by 2 |u| at θ = {t}"
            );
        }
    }

    #[test]
    fn modal_warp_delta_is_zero_when_not_finite_and_bounded_when_huge() {
        let u = [1.0, 2.0, -0.5];
        assert_eq!(modal_warp_delta(u, [f32::NAN, 0.0, 0.0]), [0.0; 3]);
        assert_eq!(modal_warp_delta(u, [f32::INFINITY, 0.0, 0.0]), [0.0; 3]);
        assert_eq!(modal_warp_delta([f32::MAX; 3], [1.0, 1.0, 1.0]), [0.0; 3]);
        let d = modal_warp_delta(u, [3e18, -1e18, 2e18]);
        assert!(d.iter().all(|x| x.is_finite()));
        assert!(norm(d) <= 2.0 * norm(u), "{d:?}");
        assert_eq!(modal_warp_delta(u, [0.0; 3]), [0.0; 3]);
    }
}
