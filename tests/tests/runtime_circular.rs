//! Circular load fields at run time (runtime feature `circular`) against the host:
//!
//! - the runtime's circular nodal force equals the host's training-field force
//!   (`traindata::fields::unit_force` with `FieldShape::Circular`, times the magnitude): the
//!   same ũ as the host's forces passed in as per-node forces;
//! - the runtime's circular features (p = distance to the axis, d = −1) and corrected u equal
//!   the host's `features` pipeline + `NetFile::forward` for every weight kind, through axis
//!   changes and back to a directional field (the cached p, d follow the load);
//! - bad circular loads (zero axis, NaN, infinities, overflowing magnitudes or points) are
//!   errors, never panics, and leave the state unchanged.

mod correction_support;
mod sim;

use correction_support::{POISSON, fixture, networks, with_net};
use deepwarp_learn::features::FieldShape;
use deepwarp_learn::traindata::fields::unit_force;
use deepwarp_runtime::{Circular, Load, StepError};
use nalgebra::Vector3;
use sim::Sim;

const DT: f32 = 0.01;

/// The anchors' centroid of the fixture (mesh coordinates).
fn anchor_point(f: &correction_support::Fixture) -> [f32; 3] {
    f.data.anchor_centroid_mesh().map(|x| x as f32)
}

#[test]
fn circular_force_equals_the_host_training_field() {
    let f = fixture();
    let bytes = f.plain.to_bytes().unwrap();
    let point = anchor_point(&f);
    for (axis, s) in [([1.0f32, 0.0, 0.0], 30.0f32), ([0.2, 1.0, -0.4], -12.0)] {
        let shape = FieldShape::Circular {
            point: point.map(f64::from),
            axis: axis.map(f64::from),
        };
        let host = unit_force(&f.model, &shape);
        let forces: Vec<f32> = f
            .plain
            .node_ids
            .iter()
            .flat_map(|&m| (0..3).map(move |a| m * 3 + a))
            .map(|d| (host[d] * f64::from(s)) as f32)
            .collect();
        let run = |load: Load<'_>| {
            let mut scene = Sim::new(&bytes);
            let mut out = vec![0.0f32; 3 * scene.output_node_count()];
            for _ in 0..10 {
                scene.step(DT, load, &mut out).unwrap();
            }
            out
        };
        let a = run(Load::circular(axis, point, s).unwrap());
        let b = run(Load::forces(&forces));
        let umax = b.iter().fold(0.0f32, |m, x| m.max(x.abs()));
        let err = a
            .iter()
            .zip(&b)
            .fold(0.0f32, |m, (x, y)| m.max((x - y).abs()));
        eprintln!("axis {axis:?}: max |Δũ| {err:.2e}, max |ũ| {umax:.2e}");
        assert!(umax > 1e-4, "the field must deform the beam: {umax}");
        assert!(err <= 1e-5 * umax, "{err} vs {umax}");
    }
}

/// Host reference for the scene's current ũ: per output node, (features, corrected u).
fn host_reference(
    f: &correction_support::Fixture,
    net: &deepwarp_learn::net::NetFile,
    shape: &FieldShape,
    ut: &[f32],
) -> (
    Vec<[f64; deepwarp_learn::features::FEATURE_COUNT]>,
    Vec<[f64; 3]>,
) {
    let ids = &f.plain.node_ids;
    let mut u = vec![0.0f64; 3 * f.model.mesh().node_count()];
    for (s, &m) in ids.iter().enumerate() {
        for a in 0..3 {
            u[3 * m + a] = f64::from(ut[3 * s + a]);
        }
    }
    let pot = f.data.potential(shape);
    let dig = f.data.digression(shape);
    let mut feats = Vec::new();
    let mut corrected = Vec::new();
    for &s in &f.plain.output_nodes {
        let m = ids[s];
        let (hf, al) = f.data.node_features(m, &u, pot[m], dig[m], POISSON);
        let d = net.forward(&hf.map(|x| x as f32)).expect("finite");
        let du = f.data.correction(&al, Vector3::from(d));
        feats.push(hf);
        corrected.push(std::array::from_fn(|a| u[3 * m + a] + du[a]));
    }
    (feats, corrected)
}

/// Measured (2026-12, all three kinds): feature error ≤ 1.2e-7 (relative, floored at 1) for
/// the circular fields and 2.3e-7 for the directional one; corrected-u error ≤ 1.6e-8 with
/// max |u| 0.06–0.44 (≤ 1e-7 relative) — f32 round-off. Asserted: 1e-6 and 1e-6 max |u|.
#[test]
fn circular_features_and_correction_match_the_host() {
    let f = fixture();
    let point = anchor_point(&f);
    let off_centre = [point[0], point[1] + 0.1, point[2] - 0.05];
    let g = [2.0f32, -9.0, 1.5];
    let mut fields: Vec<(Load<'_>, FieldShape)> = Vec::new();
    for (axis, p, s) in [
        ([1.0f32, 0.0, 0.0], point, 40.0f32),
        ([0.0, 1.0, 0.0], point, 15.0),
        ([0.0, 1.0, 0.0], off_centre, 15.0),
    ] {
        fields.push((
            Load::circular(axis, p, s).unwrap(),
            FieldShape::Circular {
                point: p.map(f64::from),
                axis: axis.map(f64::from),
            },
        ));
    }
    fields.push((
        Load::uniform(g),
        FieldShape::Directional {
            direction: g.map(f64::from),
        },
    ));
    for net in &networks() {
        let bytes = with_net(&f, net);
        let mut scene = Sim::new(&bytes);
        let mut out = vec![0.0f32; 3 * scene.output_node_count()];
        for (load, shape) in &fields {
            for _ in 0..5 {
                scene.step(DT, *load, &mut out).unwrap();
            }
            let (hf, hu) = host_reference(&f, net, shape, scene.linear_displacements());
            let umax = hu.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(umax > 1e-4, "the beam must deform: {umax}");
            let ut = scene.linear_displacements().to_vec();
            let (mut worst_f, mut worst_u, mut p_max, mut dmax) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
            for (o, (hf, hu)) in hf.iter().zip(&hu).enumerate() {
                let rf = scene.correction_features(o).expect("finite features");
                let skip_angle = hf[0] < 1e-4 || hf[1] < 1e-4;
                for k in 0..deepwarp_learn::features::FEATURE_COUNT {
                    if k == 2 && skip_angle {
                        continue;
                    }
                    let e = (f64::from(rf[k]) - hf[k]).abs() / hf[k].abs().max(1.0);
                    worst_f = worst_f.max(e);
                }
                p_max = p_max.max(hf[4]);
                if matches!(shape, FieldShape::Circular { .. }) {
                    assert_eq!(rf[5], -1.0, "circular digression");
                }
                let k = f.plain.output_nodes[o];
                for a in 0..3 {
                    worst_u = worst_u.max((f64::from(out[3 * o + a]) - hu[a]).abs());
                    dmax = dmax.max((hu[a] - f64::from(ut[3 * k + a])).abs());
                }
            }
            eprintln!(
                "{} {shape:?}: feature err {worst_f:.2e}, |u| err {worst_u:.2e}, max|u| {umax:.2e}, max|δu| {dmax:.2e}",
                net.kind()
            );
            assert!(
                (p_max - 1.0).abs() < 1e-12,
                "p is scaled to [0, 1]: {p_max}"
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
}

#[test]
fn bad_circular_loads_are_errors_and_change_nothing() {
    assert_eq!(
        Circular::new([0.0; 3], [0.0; 3], 1.0),
        Err(StepError::ZeroAxis)
    );
    assert_eq!(
        Load::circular([0.0; 3], [1.0; 3], 1.0),
        Err(StepError::ZeroAxis)
    );
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert_eq!(
            Circular::new([bad, 0.0, 1.0], [0.0; 3], 1.0),
            Err(StepError::NonFiniteLoad)
        );
        assert_eq!(
            Circular::new([1.0, 0.0, 0.0], [0.0, bad, 0.0], 1.0),
            Err(StepError::NonFiniteLoad)
        );
        assert_eq!(
            Circular::new([1.0, 0.0, 0.0], [0.0; 3], bad),
            Err(StepError::NonFiniteLoad)
        );
    }
    // A tiny axis is fine (it is normalised), a huge one too.
    let c = Circular::new([0.0, 0.0, 1e-30], [0.0; 3], 1.0).unwrap();
    assert_eq!(c.axis(), [0.0, 0.0, 1.0]);
    let c = Circular::new([f32::MAX, f32::MAX, 0.0], [0.0; 3], 1.0).unwrap();
    assert!((c.axis()[0] - core::f32::consts::FRAC_1_SQRT_2).abs() < 1e-7);

    let f = fixture();
    let nets = networks();
    let bytes = with_net(&f, &nets[0]);
    let mut scene = Sim::new(&bytes);
    let mut out = vec![0.0f32; 3 * scene.output_node_count()];
    let good = Load::circular([1.0, 0.0, 0.0], anchor_point(&f), 10.0).unwrap();
    for _ in 0..3 {
        scene.step(DT, good, &mut out).unwrap();
    }
    let before = (scene.q().to_vec(), scene.velocities().to_vec(), out.clone());
    let feats: Vec<_> = (0..scene.output_node_count())
        .map(|o| scene.correction_features(o))
        .collect();
    for load in [
        // Forces m s ≈ 1e38 overflow the modal projection.
        Load::circular([1.0, 0.0, 0.0], anchor_point(&f), 1e38).unwrap(),
        // |x̄ − c|² overflows.
        Load::circular([1.0, 0.0, 0.0], [0.0, 3e38, 0.0], 1.0).unwrap(),
        Load::circular([0.0, 1.0, 0.0], [-3e38, 3e38, 3e38], 1.0).unwrap(),
    ] {
        assert_eq!(scene.step(DT, load, &mut out), Err(StepError::Overflow));
        assert_eq!(scene.q(), &before.0[..]);
        assert_eq!(scene.velocities(), &before.1[..]);
        let now: Vec<_> = (0..scene.output_node_count())
            .map(|o| scene.correction_features(o))
            .collect();
        assert_eq!(now, feats, "the cached features are untouched");
    }
    // A bad dt with a circular load is refused like any other.
    assert_eq!(scene.step(0.0, good, &mut out), Err(StepError::BadTimeStep));
    assert_eq!(scene.q(), &before.0[..]);
    // And the scene still steps.
    scene.step(DT, good, &mut out).unwrap();
    assert!(out.iter().all(|x| x.is_finite()));
}
