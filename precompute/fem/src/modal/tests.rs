use super::*;
use crate::fem::Model;
use crate::material::{self, MaterialKind};
use crate::mesh::generate;

/// A linear-material box [0,L]×[0,W]×[0,H] clamped at x = 0.
fn clamped_beam(size: [f64; 3], cells: [usize; 3], young: f64, poisson: f64, rho: f64) -> Model {
    let mesh = generate::beam(size, cells);
    let fixed: Vec<bool> = mesh.nodes().iter().flat_map(|p| [p[0] == 0.0; 3]).collect();
    let mat = material::make(MaterialKind::Linear, young, poisson).unwrap();
    Model::new(mesh, mat, rho, fixed).unwrap()
}

fn opts(solver: Solver) -> ModalOptions {
    ModalOptions {
        solver,
        ..ModalOptions::default()
    }
}

/// |φᵢᵀ M ψⱼ| for two mode sets on the same model.
fn m_dot(model: &Model, a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(model.free_mass())
        .map(|((x, y), m)| x * m * y)
        .sum()
}

/// The shift-invert path agrees with the dense reference on a small clamped beam with a
/// rectangular (not square) section, so no pair is nearly degenerate and every eigenvector
/// is determined up to sign.
#[test]
fn shift_invert_matches_dense_reference() {
    let model = clamped_beam([4.0, 1.0, 0.7], [12, 3, 2], 1e5, 0.3, 1.0);
    let r = 12;
    let dense = compute(&model, r, &opts(Solver::Dense)).unwrap();
    let sparse = compute(&model, r, &opts(Solver::ShiftInvert)).unwrap();
    assert_eq!(sparse.info.solver, Some(Solver::ShiftInvert));
    assert_eq!(dense.info.solver, Some(Solver::Dense));
    for j in 0..r {
        let (a, b) = (dense.eigenvalues[j], sparse.eigenvalues[j]);
        assert!((a - b).abs() <= 1e-8 * a, "λ_{j}: dense {a}, sparse {b}");
        let c = m_dot(&model, dense.mode(j), sparse.mode(j)).abs();
        assert!((c - 1.0).abs() < 1e-6, "mode {j}: |φ_dᵀMφ_s| = {c}");
    }
    // The spectrum is increasing and the Sturm check ran and agreed.
    assert!(dense.eigenvalues.windows(2).all(|w| w[0] <= w[1]));
    let (below, tau) = sparse.info.sturm.expect("Sturm check ran");
    assert!(tau > sparse.eigenvalues[r - 1]);
    assert!(below >= r);
    assert!(dense.max_residual() < 1e-10 && sparse.max_residual() < 1e-8);
    assert!(dense.orthonormality_error() < 1e-12 && sparse.orthonormality_error() < 1e-10);
}

/// Residuals, M-orthonormality and the completeness count on a larger beam (2025 free DOFs,
/// r = 50, nearly degenerate bending pairs included), and the eigenvalues against the dense
/// solve of the same model.
#[test]
fn residuals_and_orthonormality_on_larger_beam() {
    let model = clamped_beam([6.0, 1.0, 1.0], [27, 4, 4], 1e5, 0.3, 1.0);
    assert_eq!(model.free_dof_count(), 2025);
    let r = 50;
    let modes = compute(&model, r, &opts(Solver::Auto)).unwrap();
    assert_eq!(modes.info.solver, Some(Solver::ShiftInvert));
    assert_eq!(modes.count(), r);
    assert_eq!(modes.vectors.nrows(), 2025);
    assert!(modes.max_residual() <= 1e-8, "{}", modes.max_residual());
    assert!(
        modes.orthonormality_error() <= 1e-10,
        "{}",
        modes.orthonormality_error()
    );
    let (below, tau) = modes.info.sturm.expect("Sturm check ran");
    assert!(below >= r && tau > modes.eigenvalues[r - 1]);
    let reference = compute(&model, r, &opts(Solver::Dense)).unwrap();
    for j in 0..r {
        let (a, b) = (reference.eigenvalues[j], modes.eigenvalues[j]);
        assert!((a - b).abs() <= 1e-8 * a, "λ_{j}: dense {a}, sparse {b}");
    }
    // Expanded modes are zero on the anchors and equal the free vector elsewhere.
    let full = modes.expand(7);
    assert_eq!(full.len(), model.dof_count());
    for (d, &fixed) in model.fixed_dofs().iter().enumerate() {
        match model.free_index(d) {
            Some(k) => assert_eq!(full[d], modes.mode(7)[k]),
            None => assert!(fixed && full[d] == 0.0),
        }
    }
}

/// Every mode of a tiny mesh (r = all 24 free DOFs, dense path): ΦᵀMΦ = I and ΦᵀKΦ = Λ.
#[test]
fn all_modes_of_tiny_mesh_diagonalise_k_and_m() {
    let model = clamped_beam([2.0, 1.0, 1.0], [2, 1, 1], 1e4, 0.25, 2.0);
    let n = model.free_dof_count();
    assert_eq!(n, 24);
    let modes = compute(&model, n, &opts(Solver::Auto)).unwrap();
    assert_eq!(modes.info.solver, Some(Solver::Dense));
    let lmax = modes.eigenvalues[n - 1];
    assert!(modes.eigenvalues[0] > 0.0);
    let mut kphi = vec![0.0; n];
    for j in 0..n {
        model.rest_stiffness_mul(modes.mode(j), &mut kphi);
        for i in 0..n {
            let kij: f64 = modes.mode(i).iter().zip(&kphi).map(|(a, b)| a * b).sum();
            let want = if i == j { modes.eigenvalues[j] } else { 0.0 };
            assert!(
                (kij - want).abs() <= 1e-11 * lmax,
                "(ΦᵀKΦ)[{i},{j}] = {kij}, want {want}"
            );
        }
    }
    assert!(modes.orthonormality_error() < 1e-12);
    // The frequencies are ω/2π.
    let f = modes.frequencies_hz();
    assert!((f[3] - modes.eigenvalues[3].sqrt() / (2.0 * std::f64::consts::PI)).abs() < 1e-12);
}

/// The Sturm count equals the number of dense eigenvalues below τ, for τ in several gaps.
#[test]
fn sturm_count_matches_dense_spectrum() {
    let model = clamped_beam([3.0, 1.0, 0.8], [6, 2, 2], 1e5, 0.3, 1.0);
    let n = model.free_dof_count();
    let all = compute(&model, n, &opts(Solver::Dense)).unwrap();
    for b in [1usize, 2, 5, 17, 40, n / 2] {
        let tau = 0.5 * (all.eigenvalues[b - 1] + all.eigenvalues[b]);
        assert_eq!(
            sturm::count_below(&model, tau),
            Some(b),
            "τ between λ_{b} and λ_{}",
            b + 1
        );
    }
    assert_eq!(
        sturm::count_below(&model, 0.5 * all.eigenvalues[0]),
        Some(0)
    );
}

#[test]
fn bad_requests_are_errors() {
    let model = clamped_beam([2.0, 1.0, 1.0], [2, 1, 1], 1e4, 0.25, 1.0);
    let o = opts(Solver::Auto);
    assert_eq!(compute(&model, 0, &o).unwrap_err(), ModalError::ZeroCount);
    assert_eq!(
        compute(&model, 25, &o).unwrap_err(),
        ModalError::TooManyModes {
            requested: 25,
            free: 24
        }
    );
    let bad = ModalOptions {
        tolerance: f64::NAN,
        ..o.clone()
    };
    assert!(matches!(
        compute(&model, 2, &bad),
        Err(ModalError::InvalidOptions(_))
    ));
    let forced = ModalOptions {
        dense_max: 10,
        ..opts(Solver::Dense)
    };
    assert!(matches!(
        compute(&model, 2, &forced),
        Err(ModalError::TooLargeForDense { .. })
    ));
}

/// No anchors: K has six rigid-body modes (λ = 0). Both solvers must say so rather than
/// return them as vibration modes (the shift-invert path factors K − σM with σ < 0, so the
/// factorisation succeeds and the rigid modes surface as λ ≈ 0).
#[test]
fn unanchored_body_is_not_positive_definite() {
    let mesh = generate::beam([3.0, 1.0, 1.0], [9, 3, 3]);
    let fixed = vec![false; 3 * mesh.node_count()];
    let mat = material::make(MaterialKind::Linear, 1e5, 0.3).unwrap();
    let model = Model::new(mesh, mat, 1.0, fixed).unwrap();
    for solver in [Solver::Dense, Solver::ShiftInvert] {
        let err = compute(&model, 8, &opts(solver)).unwrap_err();
        assert!(
            matches!(err, ModalError::NotPositiveDefinite { .. }),
            "{solver:?}: {err}"
        );
    }
    // One anchored node still leaves three rotations free.
    let mesh = generate::beam([3.0, 1.0, 1.0], [9, 3, 3]);
    let mut fixed = vec![false; 3 * mesh.node_count()];
    fixed[..3].fill(true);
    let mat = material::make(MaterialKind::Linear, 1e5, 0.3).unwrap();
    let model = Model::new(mesh, mat, 1.0, fixed).unwrap();
    for solver in [Solver::Dense, Solver::ShiftInvert] {
        let err = compute(&model, 8, &opts(solver)).unwrap_err();
        assert!(
            matches!(err, ModalError::NotPositiveDefinite { .. }),
            "{solver:?}: {err}"
        );
    }
}

/// An unattainable tolerance (below the f64 residual floor) ends in an honest
/// `NotConverged` after the allowed attempts, never in unverified modes.
#[test]
fn unattainable_tolerance_is_reported_not_hidden() {
    let model = clamped_beam([4.0, 1.0, 0.7], [12, 3, 2], 1e5, 0.3, 1.0);
    let o = ModalOptions {
        tolerance: 1e-17,
        attempts: 2,
        ..opts(Solver::ShiftInvert)
    };
    match compute(&model, 4, &o) {
        Err(ModalError::NotConverged {
            attempts,
            requested,
            max_residual,
            ..
        }) => {
            assert_eq!((attempts, requested), (2, 4));
            assert!(max_residual > 1e-17);
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
}
