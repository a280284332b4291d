//! The runtime's network correction (paper §3.3, ARCHITECTURE.md step 11e) against the host:
//!
//! - the runtime's eight features equal the host's `features` pipeline on the same ũ;
//! - the corrected u equals a host reference (host features → `NetFile::forward` → Qᵀ, ρ)
//!   for every weight kind, added to the linear ũ or to modal warping's W_MW(w) ũ (the
//!   network's base); with a network whose output is zero, the modal-warping base gives modal
//!   warping itself;
//! - `step_linear` on a network asset equals `step` on the same asset without one, bit for
//!   bit, and a network adds only its cache and scratch to the state;
//! - a corrupted embedded network and a missing stencil are rejected.

mod correction_support;
mod sim;

use correction_support::{POISSON, fixture, fixture_two_ends, networks, with_net};
use deepwarp_learn::features::{FEATURE_COUNT, FieldShape, rotation};
use deepwarp_learn::net::CorrectionBase;
use deepwarp_runtime::model::{CRC_FIELD, HEADER_LEN, SECTION_ENTRY_LEN, SectionKind, model_crc};
use deepwarp_runtime::{Load, LoadError};
use nalgebra::Vector3;
use sim::Sim;

const G: [f32; 3] = [2.0, -9.0, 1.5];

/// Steps `bytes` 5 times under G (direction change midway) with correction; returns
/// (ũ of stored nodes, corrected output, runtime features per output node).
/// ũ of the stored nodes, the corrected output and each output node's features and base
/// (`Model::correction_base`) after five steps.
type Run = (
    Vec<f32>,
    Vec<f32>,
    Vec<Option<[f32; FEATURE_COUNT]>>,
    Vec<Option<[f32; 3]>>,
);

fn run(bytes: &[u8]) -> Run {
    let mut scene = Sim::new(bytes);
    assert!(scene.has_net());
    let mut out = vec![0.0; 3 * scene.output_node_count()];
    scene
        .step(0.01, Load::uniform([0.0, -9.81, 0.0]), &mut out)
        .unwrap();
    for _ in 0..4 {
        scene.step(0.01, Load::uniform(G), &mut out).unwrap();
    }
    let feats = (0..scene.output_node_count())
        .map(|o| scene.correction_features(o))
        .collect();
    let bases = (0..scene.output_node_count())
        .map(|o| scene.correction_base(o))
        .collect();
    (scene.linear_displacements().to_vec(), out, feats, bases)
}

/// Measured on this fixture (all three weight kinds alike): feature error 7.3e-8 (relative,
/// floored at 1), corrected-u error ≤ 7.4e-10 with max |u| 1.1e-2 (6.5e-8 relative), max |δu|
/// 2.2e-3 — f32 round-off. Asserted, as for the circular fields (`runtime_circular.rs`): 1e-6
/// for the features and 1e-6 max |u| for u, a margin of about 14× and 15×.
///
/// The second fixture is the beam clamped at both ends (hold up to 1). Its mid-span nodes have
/// w = 0 by symmetry: exactly 0 in the host's f64, about 1e-10 in f32, where the aligned frame's
/// ê_x and the angle are undefined, so each side picks its own (the host the world axis, the
/// runtime the direction of the round-off). Their corrected u is not compared (at most one
/// node in eight, asserted); their features are, except the angle.
#[test]
fn runtime_features_and_correction_match_the_host() {
    let nets = networks();
    let two_ends = fixture_two_ends();
    let hold_max = two_ends.data.hold.iter().fold(0.0f64, |m, &h| m.max(h));
    assert!(
        hold_max > 0.9,
        "mid-span is held from both sides: {hold_max}"
    );
    assert!(fixture().data.hold.iter().all(|&h| h == 0.0));
    let mut all = nets.clone();
    all.extend(nets.into_iter().map(|mut n| {
        n.base = CorrectionBase::ModalWarping;
        n
    }));
    for f in [fixture(), two_ends] {
        compare_with_host(&f, &all);
    }
}

/// A modal-warping-base network whose last layer is zero (δu = 0 whatever the features): the
/// runtime's output is modal warping's W_MW(w) ũ on every output node, from the host's f64
/// formula to f32 round-off, and is what `Model::correction_base` reports.
#[test]
fn a_zero_correction_on_the_modal_warping_base_is_modal_warping() {
    let f = fixture();
    let mut net = networks().swap_remove(0);
    net.base = CorrectionBase::ModalWarping;
    let last = net.layers.last_mut().expect("layers");
    if let deepwarp_learn::net::LayerWeights::F32(w) = &mut last.weights {
        w.iter_mut().for_each(|v| *v = 0.0);
    }
    last.biases.iter_mut().for_each(|v| *v = 0.0);
    net.norm.output_mean = [0.0; 3];
    let (ut, out, _, bases) = run(&with_net(&f, &net));
    let ids = &f.plain.node_ids;
    let mut u = vec![0.0f64; 3 * f.model.mesh().node_count()];
    for (s, &m) in ids.iter().enumerate() {
        for a in 0..3 {
            u[3 * m + a] = f64::from(ut[3 * s + a]);
        }
    }
    let umax = u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let (mut worst, mut dmax) = (0.0f64, 0.0f64);
    for (o, &s) in f.plain.output_nodes.iter().enumerate() {
        let m = ids[s];
        let um = Vector3::new(u[3 * m], u[3 * m + 1], u[3 * m + 2]);
        let dm = rotation::modal_warp_delta(&um, &f.data.rotation_vector(m, &u));
        dmax = dmax.max(dm.norm());
        for a in 0..3 {
            worst = worst.max((f64::from(out[3 * o + a]) - (um[a] + dm[a])).abs());
        }
    }
    assert!(
        dmax > 100.0 * worst,
        "modal warping must be visible: {dmax} vs {worst}"
    );
    assert!(
        worst < 1e-6 * umax,
        "differs from modal warping by {worst} (max |u| {umax})"
    );
    // With δu = 0 the output is the base the runtime reports.
    for (o, b) in bases.iter().enumerate() {
        let b = b.expect("a base for every output node");
        for a in 0..3 {
            let d = f64::from(out[3 * o + a] - b[a]).abs();
            assert!(d < 1e-6 * umax, "node {o}: output − base = {d}");
        }
    }
}

fn compare_with_host(f: &correction_support::Fixture, nets: &[deepwarp_learn::net::NetFile]) {
    let ids = &f.plain.node_ids;
    let n = f.model.mesh().node_count();
    let shape = FieldShape::Directional {
        direction: G.map(f64::from),
    };
    let pot = f.data.potential(&shape);
    let dig = f.data.digression(&shape);
    for net in nets {
        let bytes = with_net(f, net);
        let (ut, out, feats, _) = run(&bytes);
        let mut undefined_frames = 0;
        // Host ũ in mesh order from the runtime's stored-node ũ.
        let mut u = vec![0.0f64; 3 * n];
        for (s, &m) in ids.iter().enumerate() {
            for a in 0..3 {
                u[3 * m + a] = f64::from(ut[3 * s + a]);
            }
        }
        let umax = u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(umax > 1e-3, "the beam must deform: {umax}");
        let (mut worst_f, mut worst_u, mut dmax) = (0.0f64, 0.0f64, 0.0f64);
        for (o, &s) in f.plain.output_nodes.iter().enumerate() {
            let m = ids[s];
            let (hf, al) = f.data.node_features(m, &u, pot[m], dig[m], POISSON);
            let rf = feats[o].expect("finite features");
            // The angle is ill-conditioned where ũ or w vanish (the anchors).
            let skip_angle = hf[0] < 1e-4 || hf[1] < 1e-4;
            for k in 0..FEATURE_COUNT {
                if k == 2 && skip_angle {
                    continue;
                }
                let e = (f64::from(rf[k]) - hf[k]).abs() / hf[k].abs().max(1.0);
                worst_f = worst_f.max(e);
            }
            if hf[1] < 1e-6 && hf[0] > 1e-4 {
                undefined_frames += 1;
                continue;
            }
            // Host reference correction.
            let hf32 = hf.map(|x| x as f32);
            let d = net.forward(&hf32).expect("finite");
            let du = f.data.correction(&al, Vector3::from(d));
            dmax = dmax.max(du.norm());
            let base = match net.base {
                CorrectionBase::Linear => Vector3::zeros(),
                CorrectionBase::ModalWarping => {
                    let um = Vector3::new(u[3 * m], u[3 * m + 1], u[3 * m + 2]);
                    rotation::modal_warp_delta(&um, &f.data.rotation_vector(m, &u))
                }
            };
            for a in 0..3 {
                let want = u[3 * m + a] + base[a] + du[a];
                worst_u = worst_u.max((f64::from(out[3 * o + a]) - want).abs());
            }
        }
        eprintln!(
            "{} {:?}: feature err {worst_f:.2e}, |u| err {worst_u:.2e}, max|u| {umax:.3e}, max|δu| {dmax:.3e}",
            net.kind(),
            net.base
        );
        assert!(
            8 * undefined_frames <= f.plain.output_nodes.len(),
            "{undefined_frames} nodes with w = 0"
        );
        assert!(
            dmax > 100.0 * worst_u,
            "the correction must be visible: {dmax}"
        );
        assert!(
            worst_f < 1e-6,
            "{}: features differ by {worst_f}",
            net.kind()
        );
        assert!(
            worst_u < 1e-6 * umax,
            "{}: corrected u differs by {worst_u} (max |u| {umax})",
            net.kind()
        );
    }
}

#[test]
fn without_a_network_the_asset_behaves_as_before() {
    let f = fixture();
    let plain = f.plain.to_bytes().unwrap();
    let mut a = Sim::new(&plain);
    assert!(!a.has_net());
    let nets = networks();
    let bytes = with_net(&f, &nets[2]);
    let mut b = Sim::new(&bytes);
    // The network adds its p, d cache and the batch scratch to the state, nothing else.
    assert!(b.model().state_len() > a.model().state_len());
    let n = 3 * a.output_node_count();
    let (mut ua, mut ub, mut uc) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for k in 0..20 {
        let g = [0.1 * k as f32, -9.81, 0.0];
        a.step(0.005, Load::uniform(g), &mut ua).unwrap();
        b.step_linear(0.005, Load::uniform(g), &mut ub).unwrap();
        assert_eq!(ua, ub, "step {k}");
    }
    // And a network asset's `step` does change the result.
    b.step(0.005, Load::uniform([0.0, -9.81, 0.0]), &mut uc)
        .unwrap();
    a.step(0.005, Load::uniform([0.0, -9.81, 0.0]), &mut ua)
        .unwrap();
    assert_ne!(ua, uc);
}

/// Rewrites the CRC after a byte edit.
fn reseal(bytes: &mut [u8]) {
    let c = model_crc(bytes);
    bytes[CRC_FIELD].copy_from_slice(&c.to_le_bytes());
}

/// The byte range of the section of `kind` (from the section table after the 64-byte header).
fn section(bytes: &[u8], kind: SectionKind) -> std::ops::Range<usize> {
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let entry = (0..word(40))
        .map(|k| HEADER_LEN + k * SECTION_ENTRY_LEN)
        .find(|&e| word(e) == kind as usize)
        .expect("section present");
    word(entry + 8)..word(entry + 8) + word(entry + 12)
}

#[test]
fn corrupted_network_section_is_rejected() {
    let f = fixture();
    let nets = networks();
    let net_bytes = nets[0].to_bytes().unwrap();
    let good = with_net(&f, &nets[0]);
    // Each network section, edited at its start, middle and end, resealed so the edit
    // reaches the network's own checks: refused or, for a weight edit, accepted as another
    // valid network — never a panic. A NaN anywhere is refused.
    for kind in [
        SectionKind::NetShape,
        SectionKind::NetNormalisation,
        SectionKind::NetWeights,
        SectionKind::NetBiases,
    ] {
        let range = section(&good, kind);
        for at in [
            range.start,
            ((range.start + range.end) / 2) & !3,
            range.end - 4,
        ] {
            let mut bad = good.clone();
            bad[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
            reseal(&mut bad);
            let e = Sim::try_new(&bad).map(|_| ()).unwrap_err();
            assert!(
                matches!(
                    e,
                    LoadError::BadNetwork
                        | LoadError::BadCounts
                        | LoadError::BadSectionTable
                        | LoadError::NonFinite(_)
                ),
                "{kind} at byte {at}: {e:?}"
            );
        }
    }
    // The host writer refuses a network without a stencil.
    let mut no_stencil = f.plain.clone();
    no_stencil.stencil = None;
    assert!(no_stencil.with_net(&f.data, POISSON, net_bytes).is_err());
}

/// Writes the fixture's network assets (f32, i16, i8) to `$DEEPWARP_CORRECTION_ASSETS` for
/// the `correction_cost` timing example; ignored by default.
#[test]
#[ignore]
fn write_timing_assets() {
    let dir = std::env::var("DEEPWARP_CORRECTION_ASSETS").expect("set DEEPWARP_CORRECTION_ASSETS");
    let f = fixture();
    for net in networks() {
        let path = format!("{dir}/beam-{}.dwa", net.kind());
        std::fs::write(&path, with_net(&f, &net)).unwrap();
    }
}
