use super::*;
use deepwarp_fem::mesh::generate::beam;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn anchored_at_x0(mesh: &TetMesh) -> Vec<bool> {
    mesh.nodes().iter().map(|x| x[0] <= 1e-9).collect()
}

/// A smooth, genuinely nonlinear displacement field (so every node's G and w differ).
fn field(x: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(
        0.1 * x[1] * x[0] - 0.05 * x[2],
        0.2 * x[0] * x[0] + 0.03 * x[2] * x[1],
        -0.07 * x[0] * x[1] + 0.02 * x[2] * x[2],
    )
}

/// On a structured (Kuhn) beam anchored at x = 0 every node's shortest edge path to the
/// anchor face runs along grid edges parallel to x, and no path can be shorter than the
/// distance to the plane x = 0: Dijkstra gives exactly x, so g = x / L to round-off.
#[test]
fn geodesic_on_a_straight_beam_is_the_normalised_distance_from_the_anchored_end() {
    let mesh = beam([3.0, 1.0, 0.5], [12, 3, 2]);
    let data = StaticNodeData::new(&mesh, &anchored_at_x0(&mesh)).unwrap();
    for (i, x) in mesh.nodes().iter().enumerate() {
        assert!(
            (data.geodesic[i] - x[0] / 3.0).abs() < 1e-12,
            "node {i} at {x:?}: g = {}",
            data.geodesic[i]
        );
    }
    // The nearest anchor of a node is its projection onto the anchored face.
    for (i, x) in mesh.nodes().iter().enumerate() {
        let a = data.nearest_anchor[i];
        let want = data.to_unit([0.0, x[1], x[2]]);
        assert!((Vector3::from(a) - want).norm() < 1e-12, "node {i}");
    }
}

#[test]
fn unit_sphere_contains_the_body_and_touches_it() {
    let mesh = beam([6.0, 1.0, 1.0], [6, 1, 1]);
    let data = StaticNodeData::new(&mesh, &anchored_at_x0(&mesh)).unwrap();
    let r: Vec<f64> = data
        .rest_unit
        .iter()
        .map(|x| Vector3::from(*x).norm())
        .collect();
    assert!(r.iter().all(|&r| r <= 1.0 + 1e-15));
    assert!((r.iter().copied().fold(0.0, f64::max) - 1.0).abs() < 1e-15);
    // A symmetric beam: centred at its middle, radius half the diagonal.
    assert!((data.sphere_radius - 38f64.sqrt() / 2.0).abs() < 1e-12);
    assert!((Vector3::from(data.sphere_center) - Vector3::new(3.0, 0.5, 0.5)).norm() < 1e-12);
}

/// The stencil is exact for linear fields: w_i = axial(skew G) at every node.
#[test]
fn rotation_vector_of_a_linear_field_is_exact() {
    let mesh = beam([2.0, 1.0, 1.0], [4, 2, 2]);
    let data = StaticNodeData::new(&mesh, &anchored_at_x0(&mesh)).unwrap();
    let g = Matrix3::new(0.1, -0.3, 0.2, 0.4, 0.0, -0.1, -0.2, 0.25, 0.05);
    let u: Vec<f64> = mesh
        .nodes()
        .iter()
        .flat_map(|x| (g * Vector3::from(*x)).as_slice().to_vec())
        .collect();
    let want = rotation::axial_vector(&g);
    for i in 0..mesh.node_count() {
        assert!(
            (data.rotation_vector(i, &u) - want).norm() < 1e-13,
            "node {i}"
        );
    }
    let r = data.rotations(&u);
    assert!((r[0] - rotation::exp_so3(&want)).norm() < 1e-13);
}

/// On the same beam clamped at both ends, the path lengths to the two anchor faces are x and
/// L − x, so the hold is min(x, L − x) / max(x, L − x): 0 on the faces, 1 at mid-span; with
/// one anchored face it is 0 everywhere.
#[test]
fn hold_on_a_beam_clamped_at_both_ends() {
    let mesh = beam([3.0, 1.0, 0.5], [12, 3, 2]);
    let both: Vec<bool> = mesh
        .nodes()
        .iter()
        .map(|x| x[0] <= 1e-9 || x[0] >= 3.0 - 1e-9)
        .collect();
    let data = StaticNodeData::new(&mesh, &both).unwrap();
    for (i, x) in mesh.nodes().iter().enumerate() {
        let (a, b) = (x[0], 3.0 - x[0]);
        let want = a.min(b) / a.max(b);
        assert!(
            (data.hold[i] - want).abs() < 1e-12,
            "node {i} at {x:?}: h = {}",
            data.hold[i]
        );
    }
    let one = StaticNodeData::new(&mesh, &anchored_at_x0(&mesh)).unwrap();
    assert!(one.hold.iter().all(|&h| h == 0.0));
    let u: Vec<f64> = mesh
        .nodes()
        .iter()
        .flat_map(|x| field(x).data.0[0])
        .collect();
    let mid = (0..mesh.node_count())
        .find(|&i| (mesh.nodes()[i][0] - 1.5).abs() < 1e-12)
        .unwrap();
    let (f, _) = data.node_features(mid, &u, 0.5, 1.0, 0.3);
    assert_eq!(FEATURE_NAMES[7], "hold");
    assert!((f[7] - 1.0).abs() < 1e-12);
}

/// Rotating and translating the whole configuration — rest shape, linear displacement, load
/// direction or circular axis — leaves all eight features unchanged and rotates the
/// world-frame correction with it.
#[test]
fn rotating_the_whole_configuration_leaves_features_unchanged() {
    let mesh = beam([3.0, 1.0, 0.6], [6, 2, 2]);
    let anchored = anchored_at_x0(&mesh);
    let data = StaticNodeData::new(&mesh, &anchored).unwrap();
    let u: Vec<f64> = mesh
        .nodes()
        .iter()
        .flat_map(|x| field(x).as_slice().to_vec())
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    for trial in 0..4 {
        let axis = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let q = nalgebra::Rotation3::new(axis * rng.random_range(0.5..3.0)).into_inner();
        let t = Vector3::new(rng.random_range(-5.0..5.0), 2.0, -1.0);
        let nodes: Vec<[f64; 3]> = mesh
            .nodes()
            .iter()
            .map(|x| (q * Vector3::from(*x) + t).into())
            .collect();
        let rotated_mesh = TetMesh::new(nodes, mesh.tets().to_vec()).unwrap();
        let rdata = StaticNodeData::new(&rotated_mesh, &anchored).unwrap();
        let ru: Vec<f64> = u
            .chunks_exact(3)
            .flat_map(|c| (q * Vector3::new(c[0], c[1], c[2])).as_slice().to_vec())
            .collect();
        let e = Vector3::new(0.3, 0.8, -0.5);
        let fields = [
            (
                FieldShape::Directional {
                    direction: e.into(),
                },
                FieldShape::Directional {
                    direction: (q * e).into(),
                },
            ),
            (
                FieldShape::Circular {
                    point: data.anchor_centroid_mesh(),
                    axis: [0.2, 0.1, 1.0],
                },
                FieldShape::Circular {
                    point: rdata.anchor_centroid_mesh(),
                    axis: (q * Vector3::new(0.2, 0.1, 1.0)).into(),
                },
            ),
        ];
        for (f, rf) in &fields {
            let (p, d) = (data.potential(f), data.digression(f));
            let (rp, rd) = (rdata.potential(rf), rdata.digression(rf));
            for i in 0..mesh.node_count() {
                let (a, al) = data.node_features(i, &u, p[i], d[i], 0.3);
                let (b, bl) = rdata.node_features(i, &ru, rp[i], rd[i], 0.3);
                for k in 0..FEATURE_COUNT {
                    assert!(
                        (a[k] - b[k]).abs() < 1e-10,
                        "trial {trial} node {i} feature {}: {} vs {}",
                        FEATURE_NAMES[k],
                        a[k],
                        b[k]
                    );
                }
                if a[0] < 1e-12 {
                    // ũ = 0 (node 0 at the origin): the frame is the identity by definition,
                    // so nothing rotates with the body there.
                    continue;
                }
                let du = Vector3::new(0.01, -0.02, 0.03);
                let (c, rc) = (data.correction(&al, du), rdata.correction(&bl, du));
                assert!((rc - q * c).norm() < 1e-10, "node {i}");
                // And the target of a world correction is the same aligned vector.
                assert!(
                    (data.target(&al, c) - rdata.target(&bl, q * c)).norm() < 1e-10,
                    "node {i}"
                );
            }
        }
    }
}

#[test]
fn features_are_finite_and_in_range() {
    let mesh = beam([3.0, 1.0, 1.0], [6, 2, 2]);
    let data = StaticNodeData::new(&mesh, &anchored_at_x0(&mesh)).unwrap();
    let u: Vec<f64> = mesh
        .nodes()
        .iter()
        .flat_map(|x| field(x).as_slice().to_vec())
        .collect();
    let f = FieldShape::Directional {
        direction: [0.0, -1.0, 0.0],
    };
    let (p, d) = (data.potential(&f), data.digression(&f));
    for i in 0..mesh.node_count() {
        let (x, a) = data.node_features(i, &u, p[i], d[i], 0.25);
        assert!(x.iter().all(|v| v.is_finite()));
        assert!((0.0..=std::f64::consts::PI).contains(&x[2]));
        assert!((0.0..=1.0).contains(&x[3]) && (0.0..=1.0).contains(&x[4]));
        assert!((0.0..=std::f64::consts::PI).contains(&x[5]));
        // |ũ| in unit-sphere units.
        let ui = Vector3::new(u[3 * i], u[3 * i + 1], u[3 * i + 2]);
        assert!((x[0] - ui.norm() / data.sphere_radius).abs() < 1e-15);
        // Target and correction are inverse maps.
        let du = Vector3::new(0.1, 0.2, -0.3);
        assert!((data.correction(&a, data.target(&a, du)) - du).norm() < 1e-14);
    }
    // A node at rest (the anchors): identity frame, no NaN.
    let zero = vec![0.0; 3 * mesh.node_count()];
    let (x, a) = data.node_features(0, &zero, 0.0, 0.0, 0.3);
    assert!(x.iter().all(|v| v.is_finite()));
    assert_eq!(a.q, Matrix3::identity());
}

#[test]
fn bad_inputs_are_errors() {
    let mesh = beam([1.0, 1.0, 1.0], [1, 1, 1]);
    let n = mesh.node_count();
    assert!(matches!(
        StaticNodeData::new(&mesh, &vec![false; n]),
        Err(FeatureError::NoAnchor)
    ));
    assert!(matches!(
        StaticNodeData::from_fixed_dofs(&mesh, &[true]),
        Err(FeatureError::MaskLength { .. })
    ));
    // A DOF mask: one fixed DOF makes its node an anchor.
    let mut dofs = vec![false; 3 * n];
    dofs[4] = true;
    let d = StaticNodeData::from_fixed_dofs(&mesh, &dofs).unwrap();
    assert_eq!(d.anchored.iter().filter(|&&a| a).count(), 1);
    assert!(d.anchored[1]);
}
