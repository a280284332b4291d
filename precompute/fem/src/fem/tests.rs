use super::test_support::{TestStvk, cantilever, linear};
use super::*;
use crate::mesh::generate;
use nalgebra::{DMatrix, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn dense(a: SparseColMatRef<'_, usize, f64>) -> DMatrix<f64> {
    let (sym, val) = a.parts();
    let mut d = DMatrix::zeros(a.nrows(), a.ncols());
    for j in 0..a.ncols() {
        for k in sym.col_ptr()[j]..sym.col_ptr()[j + 1] {
            d[(sym.row_idx()[k], j)] += val[k];
        }
    }
    d
}

fn random_u(model: &Model, amp: f64, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut u: Vec<f64> = (0..model.dof_count())
        .map(|_| rng.random_range(-amp..amp))
        .collect();
    for (d, x) in u.iter_mut().enumerate() {
        if model.fixed_dofs()[d] {
            *x = 0.0;
        }
    }
    u
}

/// f_int against central differences of E, for the linear law and the nonlinear StVK, at a
/// random deformation large enough (±0.15 on a unit cell) to exercise the nonlinearity.
#[test]
fn internal_force_matches_energy_gradient() {
    for (name, mat) in [
        ("linear", linear(1e4, 0.3)),
        (
            "stvk",
            Box::new(TestStvk::new(1e4, 0.3)) as Box<dyn Material>,
        ),
    ] {
        let mesh = generate::beam([1.0, 0.5, 0.5], [2, 1, 1]);
        let n = mesh.node_count();
        let model = Model::new(mesh, mat, 1000.0, vec![false; 3 * n]).unwrap();
        let mut u = random_u(&model, 0.15, 7);
        let mut f = vec![0.0; 3 * n];
        model.internal_force(&u, &mut f);
        let h = 1e-6;
        let fmax = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for d in 0..3 * n {
            let x = u[d];
            u[d] = x + h;
            let ep = model.energy(&u);
            u[d] = x - h;
            let em = model.energy(&u);
            u[d] = x;
            let fd = (ep - em) / (2.0 * h);
            assert!(
                (fd - f[d]).abs() <= 1e-6 * fmax,
                "{name}: dof {d}: fd {fd} vs {}",
                f[d]
            );
        }
    }
}

/// The assembled free-DOF tangent against central differences of f_int (StVK, some DOFs
/// fixed so the free↔full maps are exercised).
#[test]
fn tangent_matches_force_derivative() {
    let model = cantilever(
        [1.0, 0.5, 0.5],
        [2, 1, 1],
        Box::new(TestStvk::new(1e4, 0.3)),
    );
    let mut u = random_u(&model, 0.15, 11);
    let k = dense(model.tangent(&u).as_ref());
    let nf = model.free_dof_count();
    let (mut fp, mut fm) = (vec![0.0; model.dof_count()], vec![0.0; model.dof_count()]);
    let h = 1e-6;
    let kmax = k.amax();
    for (c, &d) in model.free_dofs().iter().enumerate() {
        let x = u[d];
        u[d] = x + h;
        model.internal_force(&u, &mut fp);
        u[d] = x - h;
        model.internal_force(&u, &mut fm);
        u[d] = x;
        for (r, &dr) in model.free_dofs().iter().enumerate() {
            let fd = (fp[dr] - fm[dr]) / (2.0 * h);
            assert!(
                (fd - k[(r, c)]).abs() <= 1e-6 * kmax,
                "K[{r},{c}] = {} vs fd {fd}",
                k[(r, c)]
            );
        }
    }
    assert_eq!(k.nrows(), nf);
}

/// K0 is symmetric and, with nothing fixed, has exactly the six rigid-body zero modes.
#[test]
fn rest_stiffness_is_symmetric_with_six_rigid_modes() {
    let mesh = generate::beam([1.0, 1.0, 1.0], [2, 1, 1]);
    let n = mesh.node_count();
    let model = Model::new(mesh, linear(1e4, 0.3), 1000.0, vec![false; 3 * n]).unwrap();
    let k = dense(model.rest_stiffness().as_ref());
    assert!((&k - k.transpose()).amax() <= 1e-12 * k.amax());
    let eig = SymmetricEigen::new(k.clone()).eigenvalues;
    let lmax = eig.amax();
    let zeros = eig.iter().filter(|l| l.abs() < 1e-9 * lmax).count();
    assert_eq!(zeros, 6, "eigenvalues {eig}");
    assert!(eig.iter().all(|&l| l > -1e-9 * lmax), "K0 must be PSD");
    // For the linear law the tangent is K0 everywhere.
    let u = random_u(&model, 0.3, 3);
    let k1 = dense(model.tangent(&u).as_ref());
    assert!((&k1 - &k).amax() <= 1e-12 * k.amax());
}

#[test]
fn lumped_mass_sums_to_total_mass() {
    let model = cantilever([2.0, 0.5, 0.3], [5, 2, 2], linear(1e4, 0.3));
    let total: f64 = model.lumped_mass().iter().sum();
    let expected = 1000.0 * model.mesh().volume();
    assert!((total - expected).abs() <= 1e-12 * expected);
    assert!(model.lumped_mass().iter().all(|&m| m > 0.0));
    assert_eq!(model.free_mass().len(), model.free_dof_count());
}

/// The projected tangent of a strongly compressed StVK block is PSD even though the exact one
/// is not.
#[test]
fn projected_tangent_is_psd_under_compression() {
    let mesh = generate::beam([1.0, 1.0, 1.0], [2, 2, 1]);
    let n = mesh.node_count();
    let nodes = mesh.nodes().to_vec();
    let model = Model::new(
        mesh,
        Box::new(TestStvk::new(1e4, 0.3)),
        1000.0,
        vec![false; 3 * n],
    )
    .unwrap();
    // Uniaxial compression to 40 %: StVK's energy softens and its Hessian goes indefinite.
    let u: Vec<f64> = nodes.iter().flat_map(|p| [-0.6 * p[0], 0.0, 0.0]).collect();
    let exact = SymmetricEigen::new(dense(model.tangent(&u).as_ref())).eigenvalues;
    let proj = dense(model.tangent_with(&u, TangentMode::Projected).as_ref());
    let pe = SymmetricEigen::new(proj.clone()).eigenvalues;
    assert!(
        exact.min() < -1e-3 * exact.amax(),
        "exact should be indefinite: {exact}"
    );
    assert!(pe.min() > -1e-9 * pe.amax(), "projected must be PSD: {pe}");
    assert!((&proj - proj.transpose()).amax() <= 1e-12 * proj.amax());
}

/// Forces, energies and matrices do not depend on the number of threads (fixed reduction
/// order).
#[test]
fn assembly_is_deterministic_across_thread_counts() {
    let model = cantilever(
        [2.0, 0.5, 0.5],
        [6, 2, 2],
        Box::new(TestStvk::new(1e4, 0.3)),
    );
    let u = random_u(&model, 0.05, 5);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut f = vec![0.0; model.dof_count()];
            let (e, _) = model.energy_and_force(&u, &mut f, &mut Workspace::default());
            let k = model.tangent(&u);
            (e, model.energy(&u), f, k.val().to_vec())
        })
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a.0.to_bits(), b.0.to_bits());
    assert_eq!(a.1.to_bits(), b.1.to_bits());
    assert_eq!(a.2, b.2);
    assert_eq!(a.3, b.3);
}

#[test]
fn invalid_inputs_are_errors() {
    let mesh = generate::beam([1.0, 1.0, 1.0], [1, 1, 1]);
    let n = mesh.node_count();
    assert!(matches!(
        Model::new(mesh.clone(), linear(1.0, 0.3), 0.0, vec![false; 3 * n]),
        Err(FemError::Density(_))
    ));
    assert!(matches!(
        Model::new(mesh.clone(), linear(1.0, 0.3), f64::NAN, vec![false; 3 * n]),
        Err(FemError::Density(_))
    ));
    assert!(matches!(
        Model::new(mesh.clone(), linear(1.0, 0.3), 1.0, vec![false; 3 * n - 1]),
        Err(FemError::FixedMaskLength { .. })
    ));
    assert!(matches!(
        Model::new(mesh.clone(), linear(1.0, 0.3), 1.0, vec![true; 3 * n]),
        Err(FemError::NoFreeDof)
    ));
    // A node in no tet with free DOFs has neither mass nor stiffness.
    let mut nodes = mesh.nodes().to_vec();
    nodes.push([5.0, 5.0, 5.0]);
    let lonely = TetMesh::new(nodes, mesh.tets().to_vec()).unwrap();
    assert!(matches!(
        Model::new(lonely.clone(), linear(1.0, 0.3), 1.0, vec![false; 3 * n + 3]),
        Err(FemError::IsolatedNode(i)) if i == n
    ));
    let mut fixed = vec![false; 3 * n + 3];
    fixed[3 * n..].fill(true);
    assert!(Model::new(lonely, linear(1.0, 0.3), 1.0, fixed).is_ok());
}

/// A non-finite displacement gives an undefined (+∞) energy, never NaN.
#[test]
fn nan_displacement_gives_infinite_energy() {
    let model = cantilever([1.0, 0.5, 0.5], [2, 1, 1], linear(1e4, 0.3));
    let mut u = vec![0.0; model.dof_count()];
    assert_eq!(model.energy(&u), 0.0);
    *u.last_mut().unwrap() = f64::NAN;
    assert_eq!(model.energy(&u), f64::INFINITY);
}

/// The reusable Cholesky solves K0 x = b to round-off, refactors after a failure, and reports
/// an indefinite matrix as an error.
#[test]
fn sparse_cholesky_solves_and_rejects_indefinite() {
    let model = cantilever([2.0, 0.5, 0.5], [6, 2, 2], linear(1e4, 0.3));
    let nf = model.free_dof_count();
    let mut chol = SparseCholesky::new(&model).unwrap();
    let k0 = model.rest_stiffness().val().to_vec();
    let neg: Vec<f64> = k0.iter().map(|v| -v).collect();
    assert_eq!(chol.factorize(&model, &neg), Err(NotPositiveDefinite));
    chol.factorize(&model, &k0).unwrap();
    let b: Vec<f64> = (0..nf).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut x = b.clone();
    chol.solve_in_place(&mut x);
    let mut kx = vec![0.0; nf];
    model.rest_stiffness_mul(&x, &mut kx);
    let err = kx
        .iter()
        .zip(&b)
        .fold(0.0f64, |m, (a, c)| m.max((a - c).abs()));
    assert!(err < 1e-10, "residual {err:e}");
    assert!(chol.factor_nnz() >= k0.len() / 2);
}
