//! The baselines against warps computed by hand: rigid rotations, stretches, the zero field,
//! quadrature of eq. 4's integral, and the optimality of the rotation-strain fit.

use super::*;
use deepwarp_fem::material::{self, Material, MaterialKind};
use deepwarp_fem::mesh::TetMesh;
use deepwarp_fem::mesh::generate::beam;
use nalgebra::Rotation3;

/// The linear law.
fn linear(young: f64, poisson: f64) -> Box<dyn Material> {
    material::make(MaterialKind::Linear, young, poisson).unwrap()
}

/// Mask fixing every DOF of the nodes with x ≤ 1e-12 (a cantilever's clamped end).
fn clamp_x0(mesh: &TetMesh) -> Vec<bool> {
    mesh.nodes()
        .iter()
        .flat_map(|p| [p[0] <= 1e-12; 3])
        .collect()
}

fn model(mesh: &TetMesh) -> Model {
    Model::new(mesh.clone(), linear(1e5, 0.3), 1000.0, clamp_x0(mesh)).unwrap()
}

/// u(x) for every node of `mesh`, full length.
fn sample(mesh: &TetMesh, f: impl Fn(Vector3<f64>) -> Vector3<f64>) -> Vec<f64> {
    mesh.nodes()
        .iter()
        .flat_map(|x| {
            let v = f(Vector3::from(*x));
            [v.x, v.y, v.z]
        })
        .collect()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn at_x0(mesh: &TetMesh) -> Vec<bool> {
    mesh.nodes().iter().map(|x| x[0] <= 1e-12).collect()
}

/// eq. 4's ∫₀¹ exp(s[w]×) ds by composite Simpson over nalgebra's axis–angle rotation, for
/// angles from 10⁻⁵ (series branch) through the branch switch at θ = 0.1 to 5 rad (> π).
#[test]
fn modal_warp_matrix_is_the_integral_of_the_rotation() {
    let axis = Vector3::new(0.4, -0.9, 0.6).normalize();
    for theta in [0.0, 1e-5, 3e-3, 0.0999, 0.1001, 0.7, 2.5, 5.0] {
        let w = axis * theta;
        let m = 4000;
        let h = 1.0 / m as f64;
        let mut quad = Matrix3::zeros();
        for j in 0..=m {
            let c = if j == 0 || j == m {
                1.0
            } else if j % 2 == 1 {
                4.0
            } else {
                2.0
            };
            quad += Rotation3::new(w * (j as f64 * h)).into_inner() * c;
        }
        quad *= h / 3.0;
        let got = modal_warp_matrix(&w);
        assert!((got - quad).norm() < 1e-12, "θ = {theta}: {got} vs {quad}");
    }
    assert_eq!(modal_warp_matrix(&Vector3::zeros()), Matrix3::identity());
}

/// For a rigid rotation field ũ = [w]× x̄ (exactly represented, so the stencil gives w
/// exactly), W_MW(w)[w]× = ∫₀¹ exp(s[w]×)[w]× ds = exp([w]×) − I: modal warping moves every
/// free node to R x̄ (rotation about the origin by |w| = 1.16 rad).
#[test]
fn modal_warping_of_a_rigid_rotation_field_is_the_rotated_shape() {
    let mesh = beam([2.0, 1.0, 0.5], [6, 3, 2]);
    let data = StaticNodeData::new(&mesh, &at_x0(&mesh)).unwrap();
    let w = Vector3::new(0.4, -0.9, 0.6);
    let u_lin = sample(&mesh, |x| w.cross(&x));
    let r = Rotation3::new(w).into_inner();
    let mut want = sample(&mesh, |x| r * x - x);
    for (i, &a) in data.anchored.iter().enumerate() {
        if a {
            want[3 * i..3 * i + 3].copy_from_slice(&u_lin[3 * i..3 * i + 3]);
        }
    }
    let mut out = vec![f64::NAN; u_lin.len()];
    modal_warping(&data, &u_lin, &mut out);
    assert!(max_diff(&out, &want) < 1e-12, "{}", max_diff(&out, &want));
    // The linear field itself is far from it: the test would notice no warping.
    assert!(max_diff(&u_lin, &want) > 0.3);
}

/// Rotation-strain warping of the same rigid field: every element's W is R − I exactly, so
/// u = (R − I) x̄ fits with zero residual, and anchoring only the node at the origin (which
/// neither field moves) pins the translation.
#[test]
fn rotation_strain_of_a_rigid_rotation_field_is_the_rotated_shape() {
    let mesh = beam([2.0, 1.0, 0.5], [6, 3, 2]);
    let origin: Vec<bool> = mesh
        .nodes()
        .iter()
        .map(|x| Vector3::from(*x).norm() < 1e-12)
        .collect();
    assert_eq!(origin.iter().filter(|&&a| a).count(), 1);
    let mut rsw = RotationStrain::new(&model(&mesh), &origin).unwrap();
    for w in [Vector3::new(0.4, -0.9, 0.6), Vector3::new(0.0, 0.0, 2.8)] {
        let u_lin = sample(&mesh, |x| w.cross(&x));
        let r = Rotation3::new(w).into_inner();
        let want = sample(&mesh, |x| r * x - x);
        let mut out = vec![f64::NAN; u_lin.len()];
        rsw.apply(&u_lin, &mut out);
        assert!(
            max_diff(&out, &want) < 1e-10,
            "{w}: {}",
            max_diff(&out, &want)
        );
    }
    // A line of anchors along the rotation axis (y = z = 0) is just as consistent.
    let axis_line: Vec<bool> = mesh
        .nodes()
        .iter()
        .map(|x| x[1].abs() < 1e-12 && x[2].abs() < 1e-12)
        .collect();
    let mut rsw = RotationStrain::new(&model(&mesh), &axis_line).unwrap();
    let w = Vector3::new(1.9, 0.0, 0.0);
    let u_lin = sample(&mesh, |x| w.cross(&x));
    let r = Rotation3::new(w).into_inner();
    let mut out = vec![0.0; u_lin.len()];
    rsw.apply(&u_lin, &mut out);
    assert!(max_diff(&out, &sample(&mesh, |x| r * x - x)) < 1e-10);
}

#[test]
fn a_zero_field_stays_zero() {
    let mesh = beam([2.0, 1.0, 1.0], [4, 2, 2]);
    let anchored = at_x0(&mesh);
    let data = StaticNodeData::new(&mesh, &anchored).unwrap();
    let zero = vec![0.0; 3 * mesh.node_count()];
    let mut out = vec![f64::NAN; zero.len()];
    modal_warping(&data, &zero, &mut out);
    assert_eq!(out, zero);
    let mut out = vec![f64::NAN; zero.len()];
    RotationStrain::new(&model(&mesh), &anchored)
        .unwrap()
        .apply(&zero, &mut out);
    assert_eq!(out, zero);
}

/// A pure stretch ũ = S x̄ + c (S symmetric, so skew G = 0 and exp(0) = I) is left as the
/// linear field by both: W_MW = I per node, W_RSW = S per element, which ũ itself fits
/// exactly, with the anchors at their (non-zero) ũ.
#[test]
fn a_pure_stretch_is_left_as_the_linear_field() {
    let mesh = beam([2.0, 1.0, 1.0], [4, 2, 2]);
    let anchored = at_x0(&mesh);
    let s = Matrix3::new(0.3, 0.1, -0.2, 0.1, -0.25, 0.05, -0.2, 0.05, 0.4);
    let c = Vector3::new(0.01, -0.02, 0.03);
    let u_lin = sample(&mesh, |x| s * x + c);
    let data = StaticNodeData::new(&mesh, &anchored).unwrap();
    let mut out = vec![f64::NAN; u_lin.len()];
    modal_warping(&data, &u_lin, &mut out);
    assert!(max_diff(&out, &u_lin) < 1e-14, "{}", max_diff(&out, &u_lin));
    let mut out = vec![f64::NAN; u_lin.len()];
    RotationStrain::new(&model(&mesh), &anchored)
        .unwrap()
        .apply(&u_lin, &mut out);
    assert!(max_diff(&out, &u_lin) < 1e-12, "{}", max_diff(&out, &u_lin));
}

/// eq. 5 by hand: G = [w]× + S gives exp([w]×)(I + S) − I (nalgebra's rotation for exp).
#[test]
fn rotation_strain_gradient_splits_rotation_and_strain() {
    let w = Vector3::new(0.7, 0.2, -1.1);
    let s = Matrix3::new(0.3, 0.1, -0.2, 0.1, -0.25, 0.05, -0.2, 0.05, 0.4);
    let got = rotation_strain_gradient(&(cross_matrix(&w) + s));
    let want = Rotation3::new(w).into_inner() * (Matrix3::identity() + s) - Matrix3::identity();
    assert!((got - want).norm() < 1e-14, "{got} vs {want}");
    assert_eq!(
        rotation_strain_gradient(&Matrix3::zeros()),
        Matrix3::zeros()
    );
}

/// On a curved field (no exact fit exists) the positions minimise
/// E(u) = Σₑ Vₑ ‖∇u|ₑ − Wₑ‖²_F: the gradient 2 Σₑ Vₑ (∇u|ₑ − Wₑ) ∇Nₐ vanishes on every free
/// node, and random perturbations of the free nodes increase E.
#[test]
fn rotation_strain_positions_minimise_the_gradient_fit() {
    let mesh = beam([3.0, 1.0, 0.5], [9, 3, 2]);
    let anchored = at_x0(&mesh);
    let m = model(&mesh);
    let u_lin = sample(&mesh, |x| {
        Vector3::new(
            -0.1 * x.x * x.y,
            0.25 * x.x * x.x + 0.03 * x.z * x.y,
            -0.07 * x.x * x.y + 0.02 * x.z * x.z,
        )
    });
    let mut u = vec![0.0; u_lin.len()];
    RotationStrain::new(&m, &anchored)
        .unwrap()
        .apply(&u_lin, &mut u);
    let targets: Vec<Matrix3<f64>> = (0..mesh.tet_count())
        .map(|t| rotation_strain_gradient(&m.displacement_gradient(t, &u_lin)))
        .collect();
    let energy = |u: &[f64]| -> f64 {
        (0..mesh.tet_count())
            .map(|t| {
                m.geometry()[t].volume * (m.displacement_gradient(t, u) - targets[t]).norm_squared()
            })
            .sum()
    };
    let mut grad = vec![0.0; u.len()];
    for (t, tet) in mesh.tets().iter().enumerate() {
        let geo = &m.geometry()[t];
        let d = (m.displacement_gradient(t, &u) - targets[t]) * (2.0 * geo.volume);
        for (a, &i) in tet.iter().enumerate() {
            let g = d * Vector3::from(geo.grads[a]);
            for k in 0..3 {
                grad[3 * i + k] += g[k];
            }
        }
    }
    // Scale: the same gradient at the linear field, which is not the minimiser.
    let mut grad_lin = vec![0.0; u.len()];
    for (t, tet) in mesh.tets().iter().enumerate() {
        let geo = &m.geometry()[t];
        let d = (m.displacement_gradient(t, &u_lin) - targets[t]) * (2.0 * geo.volume);
        for (a, &i) in tet.iter().enumerate() {
            let g = d * Vector3::from(geo.grads[a]);
            for k in 0..3 {
                grad_lin[3 * i + k] += g[k];
            }
        }
    }
    let free = |v: &[f64]| -> f64 {
        (0..mesh.node_count())
            .filter(|&i| !anchored[i])
            .flat_map(|i| (0..3).map(move |k| 3 * i + k))
            .map(|d| v[d].abs())
            .fold(0.0, f64::max)
    };
    assert!(free(&grad_lin) > 1e-3, "{}", free(&grad_lin));
    assert!(free(&grad) < 1e-12 * free(&grad_lin), "{}", free(&grad));
    let e0 = energy(&u);
    assert!(e0 > 0.0);
    let mut rng = 12345u64;
    for _ in 0..5 {
        let mut v = u.clone();
        for i in (0..mesh.node_count()).filter(|&i| !anchored[i]) {
            for k in 0..3 {
                rng = rng
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                v[3 * i + k] += 1e-3 * ((rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
            }
        }
        assert!(energy(&v) > e0);
    }
    // Anchored nodes keep ũ.
    for i in (0..mesh.node_count()).filter(|&i| anchored[i]) {
        assert_eq!(u[3 * i..3 * i + 3], u_lin[3 * i..3 * i + 3]);
    }
}

#[test]
fn rotation_strain_rejects_masks_it_cannot_solve() {
    let mesh = beam([2.0, 1.0, 1.0], [2, 1, 1]);
    let m = model(&mesh);
    let n = mesh.node_count();
    assert_eq!(
        RotationStrain::new(&m, &vec![true; n - 1]).unwrap_err(),
        BaselineError::MaskLength {
            expected: n,
            got: n - 1
        }
    );
    assert_eq!(
        RotationStrain::new(&m, &vec![false; n]).unwrap_err(),
        BaselineError::NoAnchor
    );
    // Two separate tets, only the first anchored: the second floats.
    let two = TetMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [5.0, 0.0, 0.0],
            [6.0, 0.0, 0.0],
            [5.0, 1.0, 0.0],
            [5.0, 0.0, 1.0],
        ],
        vec![[0, 1, 2, 3], [4, 5, 6, 7]],
    )
    .unwrap();
    let fixed: Vec<bool> = (0..24).map(|d| d < 3).collect();
    let m2 = Model::new(two, linear(1e5, 0.3), 1000.0, fixed).unwrap();
    let mut anchored = vec![false; 8];
    anchored[0] = true;
    assert_eq!(
        RotationStrain::new(&m2, &anchored).unwrap_err(),
        BaselineError::Unanchored { node: 4 }
    );
    // Everything anchored: nothing to solve, u = ũ.
    let mut all = RotationStrain::new(&m, &vec![true; n]).unwrap();
    let u: Vec<f64> = (0..3 * n).map(|d| d as f64 * 0.01).collect();
    let mut out = vec![0.0; u.len()];
    all.apply(&u, &mut out);
    assert_eq!(out, u);
}
