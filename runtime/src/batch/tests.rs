//! The batched correction against the scalar one (`crate::correction`), on seeded random
//! networks and nodes, degenerate lanes and tails included.

extern crate std;

use super::scalar::correct_scalar;
use super::*;
use crate::correction::{NetStatic, correct_node};
use crate::net::{NetHeader, WeightKind, net_preamble, required_storage};
use crate::warping::axial_vector;
use std::vec::Vec;

/// A 64-bit LCG (Knuth's MMIX constants); the high bits as uniform f32 in [0, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    /// Uniform in [a, b).
    fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.next()
    }
    fn vec3(&mut self, s: f32) -> [f32; 3] {
        [self.range(-s, s), self.range(-s, s), self.range(-s, s)]
    }
}

/// A `.dwn` of the given widths and kind with random weights (scaled 1/√n_in) and a
/// normalisation whose training ranges clip some of the random features.
fn net_bytes(kind: WeightKind, sizes: &[usize], seed: u64) -> Vec<u8> {
    net_bytes_on(kind, sizes, seed, 0)
}

/// [`net_bytes`] with the header's base tag `base`.
fn net_bytes_on(kind: WeightKind, sizes: &[usize], seed: u64, base: u8) -> Vec<u8> {
    let mut rng = Lcg(seed);
    let mut header_sizes = [0u16; MAX_LAYERS + 1];
    for (d, &s) in header_sizes.iter_mut().zip(sizes) {
        *d = s as u16;
    }
    let header = NetHeader {
        kind: kind as u8,
        material: 0,
        layers: (sizes.len() - 1) as u8,
        sizes: header_sizes,
        metadata_bytes: 0,
        base,
    };
    let mut buf = [0u8; NetHeader::MAX_ENCODED_LEN];
    let mut payload = header.encode(&mut buf).unwrap().to_vec();
    let put = |p: &mut Vec<u8>, v: f32| p.extend_from_slice(&v.to_le_bytes());
    // μ_in, σ_in, f_min, f_max over [|u|, |w|, ∠, g, p, d, ν, h].
    let mean = [0.05, 0.3, 1.5, 0.8, 0.5, 1.2, 0.35, 0.3];
    let std = [0.05, 0.2, 0.8, 0.5, 0.3, 0.7, 0.1, 0.4];
    let lo = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 0.0];
    let hi = [0.2, 1.0, 3.0, 2.0, 1.0, 3.1, 0.45, 0.9];
    for v in mean.iter().chain(&std).chain(&lo).chain(&hi) {
        put(&mut payload, *v);
    }
    for v in [0.01, -0.02, 0.0, 0.3, 0.2, 0.25, 0.9] {
        put(&mut payload, v); // μ_out, σ_out, B
    }
    for w in sizes.windows(2) {
        let (n_in, n_out) = (w[0], w[1]);
        let amp = 1.5 / (n_in as f32).sqrt();
        match kind {
            WeightKind::F32 => {
                for _ in 0..n_in * n_out {
                    put(&mut payload, rng.range(-amp, amp));
                }
            }
            WeightKind::I16 => {
                for _ in 0..n_in * n_out {
                    let q = rng.range(-32767.0, 32767.0) as i16;
                    payload.extend_from_slice(&q.to_le_bytes());
                }
            }
            WeightKind::I8 => {
                for _ in 0..n_in * n_out {
                    payload.push((rng.range(-127.0, 127.0) as i8) as u8);
                }
            }
        }
        if kind.quantized() {
            let q = kind.qmax() as f32;
            for _ in 0..n_out {
                put(&mut payload, rng.range(0.5, 1.0) * amp / q);
            }
        }
        for _ in 0..n_out {
            put(&mut payload, rng.range(-0.3, 0.3));
        }
    }
    let mut bytes = net_preamble(&payload).unwrap().to_vec();
    bytes.extend_from_slice(&payload);
    bytes
}

/// Storage for a loaded network.
struct Store {
    reals: Vec<f32>,
    i16s: Vec<i16>,
    i8s: Vec<i8>,
}

impl Store {
    fn new(bytes: &[u8]) -> Self {
        let need = required_storage(bytes).unwrap();
        Self {
            reals: std::vec![0.0; need.reals],
            i16s: std::vec![0; need.i16s],
            i8s: std::vec![0; need.i8s],
        }
    }
    fn load<'a>(&'a mut self, bytes: &[u8]) -> Net<'a> {
        Net::load(bytes, &mut self.reals, &mut self.i16s, &mut self.i8s).unwrap()
    }
}

/// Random nodes, one in five degenerate: ũ = 0, ũ below the 1e-14 threshold, w = 0, w
/// parallel or antiparallel to ũ, ũ ∥ a world axis with w ∥ ũ, ũ that overflows |ũ|²,
/// NaN in w or in ũ. Returns ũ, w, (g, h) and (p, d) per node.
fn nodes(n: usize, radius: f32, seed: u64) -> (Vec<f32>, Vec<f32>, Vec<f32>, Vec<f32>) {
    let mut rng = Lcg(seed);
    let (mut u, mut w, mut g, mut pd) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for i in 0..n {
        // Magnitudes over several decades, as a load ramp gives.
        let scale = radius * libm::exp10f(rng.range(-4.0, 0.0)) * 0.3;
        let mut ui = rng.vec3(scale);
        let wscale = libm::exp10f(rng.range(-3.0, 0.0));
        let mut wi = rng.vec3(wscale);
        match (i % 5 == 4).then_some(i / 5 % 9) {
            Some(0) => ui = [0.0; 3],
            Some(1) => ui = ui.map(|x| x * 1e-16),
            Some(2) => wi = [0.0; 3],
            Some(3) => wi = ui.map(|x| x * 2.5),
            Some(4) => wi = ui.map(|x| -x * 0.5),
            Some(5) => {
                ui = [0.0, 0.0, scale];
                wi = [0.0, 0.0, -0.2];
            }
            Some(6) => ui = [1e30, -2e30, 0.5],
            Some(7) => wi[1] = f32::NAN,
            Some(8) => ui[2] = f32::NAN,
            _ => {}
        }
        u.extend_from_slice(&ui);
        w.extend_from_slice(&wi);
        g.push(rng.range(0.0, 2.2));
        g.push(rng.range(0.0, 1.1));
        pd.push(rng.range(0.0, 1.0));
        pd.push(rng.range(0.0, 3.2));
    }
    (u, w, g, pd)
}

/// |δu_batch − δu_scalar| ≤ 1e-6 |δu_scalar| + floor, per node; returns the worst ratio of
/// the error to that allowance.
///
/// The floor, 1e-6 · ρ · s · |σ_out| with s the relative scale (|u| capped): the angle feature
/// differs by up to ~3e-7 rad (the fast atan2 against libm's), which moves the network output
/// y by |∂y/∂∠| · 3e-7 whatever |y| is, so where y passes near zero the error is not
/// proportional to |δu| but to the scale of δu's derivative, ρ s |σ_out| |∂z/∂∠| (|∂z/∂∠|
/// is O(1) for these 1/√n-scaled nets). Near y = 0 that term is all there is.
fn compare(net: &Net<'_>, n: usize, seed: u64) -> f64 {
    let (radius, poisson) = (0.7, 0.37);
    let (u, w, g, pd) = nodes(n, radius, seed);
    let mut wide_buf = std::vec![f32::NAN; widened_len(net)];
    let wide = widen_weights(net, &mut wide_buf).unwrap();
    let mut reference = std::vec![f32::NAN; 3 * n];
    correct_scalar(net, radius, poisson, &u, &w, &g, &pd, &mut reference).unwrap();
    let mut outputs = Vec::new();
    let mut du = std::vec![f32::NAN; 3 * n];
    correct(&wide, radius, poisson, &u, &w, &g, &pd, &mut du).unwrap();
    outputs.push(du);
    let sigma = net
        .standardisation()
        .3
        .iter()
        .fold(0.0f32, |m, s| m.max(*s));
    let mut worst = 0.0f64;
    let mut corrected = 0;
    for (i, du) in (0..n).flat_map(|i| outputs.iter().map(move |d| (i, d))) {
        let t = |s: &[f32]| [s[3 * i], s[3 * i + 1], s[3 * i + 2]];
        let (ui, wi) = (t(&u), t(&w));
        let (want, got) = (t(&reference), t(du));
        let norm = |v: [f32; 3]| v.iter().map(|x| f64::from(*x).powi(2)).sum::<f64>().sqrt();
        let diff = norm(core::array::from_fn(|a| got[a] - want[a]));
        let s = norm(ui.map(|x| x / radius)).min(f64::from(net.feature_range().1[0]));
        let floor = 1e-6 * f64::from(radius) * s * f64::from(sigma);
        let allow = 1e-6 * norm(want) + floor;
        assert!(got.iter().all(|x| x.is_finite()), "node {i}: {got:?}");
        if want == [0.0; 3] {
            assert_eq!(got, [0.0; 3], "node {i}: ũ {ui:?}, w {wi:?}");
        } else {
            corrected += 1;
        }
        let r = if diff == 0.0 { 0.0 } else { diff / allow };
        assert!(
            r <= 1.0,
            "node {i}: batched {got:?}, scalar {want:?} (ũ {ui:?}, w {wi:?})"
        );
        worst = worst.max(r);
    }
    assert!(
        corrected > n / 2 * outputs.len(),
        "too few corrected nodes: {corrected} of {n}"
    );
    worst
}

fn check_kind(kind: WeightKind) {
    check_kind_on(kind, 0);
}

fn check_kind_on(kind: WeightKind, base: u8) {
    for (sizes, seed) in [
        (&[INPUTS, 16, 16, 3][..], 1),
        (&[INPUTS, 16, 16, 16, 3][..], 2),
        (&[INPUTS, 5, 3][..], 3),
    ] {
        let bytes = net_bytes_on(kind, sizes, seed, base);
        let mut store = Store::new(&bytes);
        let net = store.load(&bytes);
        // 4001 nodes: 500 full batches and a tail of one; 13 nodes: one batch and a tail of 5.
        for (n, s) in [(4001, 10 + seed), (13, 20 + seed), (3, 30 + seed)] {
            let worst = compare(&net, n, s);
            std::println!("{kind} {sizes:?} n = {n}: worst error / allowance {worst:.3}");
        }
    }
}

#[cfg(feature = "net-f32")]
#[test]
fn batched_matches_scalar_f32() {
    check_kind(WeightKind::F32);
}

/// The same with the modal-warping base: both lane implementations add W_MW(w) ũ − ũ as the
/// scalar path does (these nodes have |w| < 1.8: the series; the closed form is checked lane
/// by lane below).
#[cfg(feature = "net-f32")]
#[test]
fn batched_matches_scalar_on_the_modal_warping_base() {
    check_kind_on(
        WeightKind::F32,
        crate::net::CorrectionBase::ModalWarping as u8,
    );
}

#[cfg(feature = "net-i16")]
#[test]
fn batched_matches_scalar_i16() {
    check_kind(WeightKind::I16);
}

#[cfg(feature = "net-i8")]
#[test]
fn batched_matches_scalar_i8() {
    check_kind(WeightKind::I8);
}

/// The full `correct_node` on a random stencil mesh, with w from `axial_vector`: u_scalar =
/// ũ + δu_batch to 1e-6 |δu| plus the rounding of that one addition (half an ulp of |ũ|'s
/// largest component, ≤ 6e-8 |ũ|) and the floor of [`compare`].
#[cfg(feature = "net-f32")]
#[test]
fn batched_matches_correct_node_on_a_stencil_mesh() {
    let bytes = net_bytes(WeightKind::F32, &[INPUTS, 16, 16, 3], 7);
    let mut store = Store::new(&bytes);
    let net = store.load(&bytes);
    let (radius, poisson, n) = (1.3f32, 0.3f32, 203usize);
    let mut rng = Lcg(99);
    let disp: Vec<f32> = (0..3 * n).map(|_| rng.range(-0.05, 0.05)).collect();
    let geodesic: Vec<f32> = (0..n).map(|_| rng.range(0.0, 2.0)).collect();
    let hold: Vec<f32> = (0..n).map(|_| rng.range(0.0, 1.0)).collect();
    let gh: Vec<f32> = geodesic
        .iter()
        .zip(&hold)
        .flat_map(|(&g, &h)| [g, h])
        .collect();
    let zeros = std::vec![0.0f32; 3 * n];
    let st = NetStatic {
        center: [0.0; 3],
        radius,
        centroid: [0.0; 3],
        poisson,
        rest_unit: &zeros,
        geodesic: &geodesic,
        nearest_anchor: &zeros,
        hold: &hold,
    };
    let (mut w, mut pd, mut stencils) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..n {
        let nb: Vec<u32> = (1..6).map(|j| ((k * 7 + j * 13) % n) as u32).collect();
        let wt: Vec<f32> = (0..15).map(|_| rng.range(-2.0, 2.0)).collect();
        w.extend_from_slice(&axial_vector(k, &nb, &wt, &disp));
        pd.extend_from_slice(&[rng.range(0.0, 1.0), rng.range(0.0, 3.0)]);
        stencils.push((nb, wt));
    }
    let mut wide_buf = std::vec![0.0; widened_len(&net)];
    let wide = widen_weights(&net, &mut wide_buf).unwrap();
    let mut du = std::vec![0.0; 3 * n];
    correct(&wide, radius, poisson, &disp, &w, &gh, &pd, &mut du).unwrap();
    let mut reference = std::vec![0.0; 3 * n];
    correct_scalar(&net, radius, poisson, &disp, &w, &gh, &pd, &mut reference).unwrap();
    for (k, (nb, wt)) in stencils.iter().enumerate() {
        let want = correct_node(&net, &st, k, nb, wt, &disp, pd[2 * k], pd[2 * k + 1]).unwrap();
        // The scalar reference is correct_node less the stencil gradient, bit for bit.
        for a in 0..3 {
            assert_eq!(disp[3 * k + a] + reference[3 * k + a], want[a], "node {k}");
        }
        let ut = [disp[3 * k], disp[3 * k + 1], disp[3 * k + 2]];
        let dn = libm::sqrtf((0..3).map(|a| du[3 * k + a].powi(2)).sum());
        let un = libm::sqrtf(ut.iter().map(|x| x * x).sum());
        let allow = 1e-6 * dn + 6e-8 * un + 1e-6 * radius * (un / radius).min(0.2) * 0.25;
        for a in 0..3 {
            let got = ut[a] + du[3 * k + a];
            assert!(
                (got - want[a]).abs() <= allow,
                "node {k}: {got} vs {}",
                want[a]
            );
        }
    }
}

#[test]
fn widening_layout_and_refusals() {
    #[cfg(feature = "net-i8")]
    {
        let bytes = net_bytes(WeightKind::I8, &[INPUTS, 16, 16, 3], 5);
        let mut store = Store::new(&bytes);
        let net = store.load(&bytes);
        assert_eq!(widened_len(&net), 16 * 10 + 16 * 18 + 4 * 18);
        let mut short = std::vec![0.0; widened_len(&net) - 1];
        assert_eq!(
            widen_weights(&net, &mut short).unwrap_err(),
            BatchError::StorageTooSmall
        );
        let mut buf = std::vec![f32::NAN; widened_len(&net) + 3];
        let wide = widen_weights(&net, &mut buf).unwrap();
        // Layer 0, block 1 (outputs 4..8), input 2, output 5: at (1·8 + 2)·4 + 1.
        assert_eq!(wide.weights[(8 + 2) * 4 + 1], net.weight(0, 5, 2));
        assert!(net.weight(0, 5, 2).fract() == 0.0 && net.weight(0, 5, 2) != 0.0);
        // The output layer's padding row is zero, weights, scale and bias.
        let last = 16 * 10 + 16 * 18;
        for j in 0..16 {
            assert_eq!(wide.weights[last + 4 * j + 3], 0.0);
        }
        assert_eq!(wide.weights[last + 4 * 16 + 3], 0.0);
        assert_eq!(wide.weights[last + 4 * 17 + 3], 0.0);
        let mut du = [0.0; 6];
        let e = correct(
            &wide, 1.0, 0.3, &[0.0; 6], &[0.0; 6], &[0.0; 4], &[0.0; 3], &mut du,
        );
        assert_eq!(e, Err(BatchError::Length));
        // Zero nodes is fine and writes nothing.
        assert_eq!(
            correct(&wide, 1.0, 0.3, &[], &[], &[], &[], &mut []),
            Ok(())
        );
    }
}

/// At rest every δu is exactly zero (s = 0), on every lane.
#[cfg(feature = "net-f32")]
#[test]
fn zero_displacement_gives_zero_correction() {
    let bytes = net_bytes(WeightKind::F32, &[INPUTS, 16, 16, 3], 11);
    let mut store = Store::new(&bytes);
    let net = store.load(&bytes);
    let mut buf = std::vec![0.0; widened_len(&net)];
    let wide = widen_weights(&net, &mut buf).unwrap();
    let n = 11;
    let mut du = std::vec![1.0; 3 * n];
    let w: Vec<f32> = (0..3 * n).map(|i| i as f32 * 0.01).collect();
    correct(
        &wide,
        0.5,
        0.3,
        &std::vec![0.0; 3 * n],
        &w,
        &std::vec![0.5; 2 * n],
        &std::vec![0.5; 2 * n],
        &mut du,
    )
    .unwrap();
    assert!(du.iter().all(|x| *x == 0.0));
}

/// The lanes' modal-warping change against the scalar one, in batches whose |w| spans both
/// branches (series below θ = 2, closed form in a batch with any lane above), with a NaN lane.
#[test]
fn lane_modal_warp_delta_matches_the_scalar_one() {
    use nalgebra::Vector3;
    use simba::simd::WideF32x8;
    let mut rng = Lcg(41);
    for batch in 0..40 {
        let top = if batch % 2 == 0 { 1.9 } else { 12.0 };
        let mut us = [[0.0f32; 3]; LANES];
        let mut ws = [[0.0f32; 3]; LANES];
        for (u, w) in us.iter_mut().zip(ws.iter_mut()) {
            *u = rng.vec3(2.0);
            let d = rng.vec3(1.0);
            let n = libm::sqrtf(d.iter().map(|x| x * x).sum::<f32>()).max(1e-6);
            let t = rng.range(0.0, top);
            *w = d.map(|x| x / n * t);
        }
        if batch == 7 {
            ws[3] = [f32::NAN, 0.0, 0.0];
        }
        let col = |v: &[[f32; 3]; LANES], a: usize| WideF32x8::from(v.map(|x| x[a]));
        let (u, w) = (
            Vector3::new(col(&us, 0), col(&us, 1), col(&us, 2)),
            Vector3::new(col(&ws, 0), col(&ws, 1), col(&ws, 2)),
        );
        let d = simd::modal_warp_delta(&u, &w);
        let lanes: [[f32; LANES]; 3] = [d.x.into(), d.y.into(), d.z.into()];
        for l in 0..LANES {
            let want = crate::correction::modal_warp_delta(us[l], ws[l]);
            for a in 0..3 {
                let got = lanes[a][l];
                assert!(
                    (got - want[a]).abs() <= 1e-6 * 4.0,
                    "batch {batch} lane {l}: {got} vs {}",
                    want[a]
                );
            }
        }
    }
}
