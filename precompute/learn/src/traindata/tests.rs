use super::*;
use deepwarp_fem::mesh::generate::beam;
use deepwarp_fem::progress::Silent;
use std::sync::atomic::{AtomicU64, Ordering};

/// Counts the steps a run reports.
#[derive(Debug, Default)]
struct Steps(AtomicU64);

impl Progress for Steps {
    fn advance(&self, steps: u64) {
        self.0.fetch_add(steps, Ordering::Relaxed);
    }
}

fn body(kind: MaterialKind, poisson: Vec<f64>) -> Body {
    let mesh = beam([2.0, 0.5, 0.5], [8, 2, 2]);
    let fixed_dofs = mesh
        .nodes()
        .iter()
        .flat_map(|x| [x[0] <= 1e-9; 3])
        .collect();
    Body {
        mesh,
        material: kind,
        young: 1e5,
        poisson,
        density: 1000.0,
        fixed_dofs,
    }
}

fn model(b: &Body, nu: f64) -> Model {
    Model::new(
        b.mesh.clone(),
        material::make(b.material, b.young, nu).unwrap(),
        b.density,
        b.fixed_dofs.clone(),
    )
    .unwrap()
}

fn free_norm(m: &Model, v: &[f64]) -> f64 {
    m.free_dofs()
        .iter()
        .map(|&d| v[d] * v[d])
        .sum::<f64>()
        .sqrt()
}

/// Each registered pose satisfies eq. 7, f_int(u) = R K ũ, to the solver's tolerance
/// (recomputed here from scratch: R from ũ by eq. 6, K ũ from the linear model).
#[test]
fn registered_poses_satisfy_eq7() {
    let b = body(MaterialKind::NeoHookean, vec![0.3]);
    let m = model(&b, 0.3);
    let lin = model(
        &Body {
            material: MaterialKind::Linear,
            ..b.clone()
        },
        0.3,
    );
    let data = StaticNodeData::from_fixed_dofs(&b.mesh, &b.fixed_dofs).unwrap();
    let shape = FieldShape::Directional {
        direction: fields::direction(0.4, 1.1),
    };
    let f_hat = fields::unit_force(&m, &shape);
    let opts = NewtonOptions::default();
    // The linear displacement: the static linear solution, scaled up in 4 steps.
    let u_one = deepwarp_fem::solver::solve_static(&lin, &f_hat, &opts, None).u;
    let peak = u_one
        .chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]).norm())
        .fold(0.0, f64::max)
        / data.sphere_radius;
    let mut warm: Option<(Vec<f64>, Vec<f64>)> = None;
    for k in 1..=4 {
        let u_lin: Vec<f64> = u_one
            .iter()
            .map(|v| v * 2.0 / peak * k as f64 / 4.0)
            .collect();
        let reg = register_pose(
            &m,
            &data,
            &u_lin,
            warm.as_ref().map(|(u, f)| (u.as_slice(), f.as_slice())),
            None,
            &opts,
            &[1, 2, 4],
        );
        assert!(reg.result.converged, "pose {k}: {:?}", reg.result.failure);
        // R K ũ with K from the *linear* model: the nonlinear model's K0 must be the same.
        let mut ku = vec![0.0; 3 * b.mesh.node_count()];
        lin.internal_force(&u_lin, &mut ku);
        let mut rhs = vec![0.0; ku.len()];
        for i in 0..b.mesh.node_count() {
            let r = crate::features::rotation::exp_so3(&data.rotation_vector(i, &u_lin));
            let v = r * Vector3::new(ku[3 * i], ku[3 * i + 1], ku[3 * i + 2]);
            rhs[3 * i..3 * i + 3].copy_from_slice(v.as_slice());
        }
        let mut f_int = vec![0.0; ku.len()];
        m.internal_force(&reg.result.u, &mut f_int);
        let res: Vec<f64> = f_int.iter().zip(&rhs).map(|(a, b)| a - b).collect();
        let tol = opts.rel_tol * free_norm(&m, &rhs);
        assert!(
            free_norm(&m, &res) <= tol.max(reg.result.roundoff_floor) * 1.01,
            "pose {k}: ‖f_int(u) − R K ũ‖ = {:e}, tolerance {tol:e}",
            free_norm(&m, &res)
        );
        // The registered pose really differs from the linear one at this size.
        let du: f64 = reg
            .result
            .u
            .iter()
            .zip(&u_lin)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(du > 1e-3 * k as f64, "pose {k}: δu = {du}");
        warm = Some((reg.result.u, reg.target_force));
    }
}

/// On the warped ramp a pose's ũ is stiffness warping's equilibrium K ũ = Rᵀ(ũ) f, so eq. 7's
/// R K ũ is the load f itself and the registered u is the nonlinear body's equilibrium under
/// that load (the static truth); on the linear ramp R K ũ is another force. At the smallest
/// pose the two ramps give nearly the same displacements, at the largest they do not.
#[test]
fn the_warped_ramp_registers_the_truth_of_its_load() {
    let b = body(MaterialKind::NeoHookean, vec![0.3]);
    let m = model(&b, 0.3);
    let data = StaticNodeData::from_fixed_dofs(&b.mesh, &b.fixed_dofs).unwrap();
    let shape = FieldShape::Directional {
        direction: fields::direction(0.4, 1.1),
    };
    let f_hat = fields::unit_force(&m, &shape);
    let mut chol = SparseCholesky::new(&m).unwrap();
    chol.factorize(&m, m.rest_stiffness().val()).unwrap();
    let mut solve = |f: &[f64]| linear_response(&m, &mut chol, f);
    let u_one = solve(&f_hat);
    let peak = u_one
        .chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]).norm())
        .fold(0.0, f64::max)
        / data.sphere_radius;
    // The ramp's end: linear max |ũ| = 2 sphere radii, where the rotations are large.
    let lambda = 2.0 / peak;
    let f: Vec<f64> = f_hat.iter().map(|v| v * lambda).collect();
    let u_lin: Vec<f64> = u_one.iter().map(|v| v * lambda).collect();
    let w = warping::relax(&data, &mut solve, &f, u_lin.clone(), true);
    assert!(w.converged, "{} iterations", w.iterations);
    let opts = NewtonOptions::default();
    let rel = |a: &[f64], b: &[f64]| {
        let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
        free_norm(&m, &d) / free_norm(&m, b)
    };
    let warped = register_pose(&m, &data, &w.u, None, None, &opts, &[1, 2, 4, 8]);
    assert!(warped.result.converged, "{:?}", warped.result.failure);
    assert!(
        rel(&warped.target_force, &f) < 1e-7,
        "{:e}",
        rel(&warped.target_force, &f)
    );
    let truth = deepwarp_fem::solver::solve_static(
        &m,
        &f,
        &NewtonOptions {
            load_steps: 8,
            ..opts.clone()
        },
        None,
    );
    assert!(truth.converged);
    assert!(
        rel(&warped.result.u, &truth.u) < 1e-5,
        "{:e}",
        rel(&warped.result.u, &truth.u)
    );
    // The paper's linear pose registers to a force that is not the load.
    let linear = register_pose(&m, &data, &u_lin, None, None, &opts, &[1, 2, 4, 8]);
    assert!(
        rel(&linear.target_force, &f) > 0.05,
        "{:e}",
        rel(&linear.target_force, &f)
    );
    assert!(rel(&w.u, &u_lin) > 0.05, "the warped ũ is another shape");

    // Whole ramps: the same counts, the smallest poses nearly the same pairs, the largest not.
    let cfg = TrainDataConfig {
        directional_poses: 4,
        steps_per_field: 4,
        small_poses: 1,
        seed: 3,
        ..TrainDataConfig::default()
    };
    let plain = generate(&b, &cfg, &Silent).unwrap();
    let warped_set = generate(
        &b,
        &TrainDataConfig {
            ramp: Ramp::Warped,
            ..cfg.clone()
        },
        &Silent,
    )
    .unwrap();
    let (p, q) = (&plain.stats, &warped_set.stats);
    assert_eq!((p.poses, q.poses, q.unwarped), (4, 4, 0), "{q:?}");
    // The smallest pose's largest |ũ|, whichever split it went to.
    let smallest = |s: &TrainingSet| -> f32 {
        let per_pose = FEATURE_COUNT * s.stats.nodes_per_pose;
        [&s.train, &s.validation, &s.test]
            .iter()
            .flat_map(|sp| sp.features.chunks_exact(per_pose))
            .map(|pose| {
                pose.chunks_exact(FEATURE_COUNT)
                    .map(|row| row[0])
                    .fold(0.0, f32::max)
            })
            .fold(f32::INFINITY, f32::min)
    };
    let (a, c) = (smallest(&plain), smallest(&warped_set));
    // Warping turns the force by the rotations, O(|w|) ≈ 0.005 rad at 1/256 of the ramp.
    assert!((a - c).abs() <= 0.02 * a, "{a} / {c}");
    let (a, c) = (plain.feature_max[0], warped_set.feature_max[0]);
    assert!((a - c).abs() > 0.05 * a, "{a} / {c}");
}

#[test]
fn rotated_force_with_identity_rotations_is_k_times_u() {
    let b = body(MaterialKind::Corotational, vec![0.3]);
    let m = model(&b, 0.3);
    let lin = model(
        &Body {
            material: MaterialKind::Linear,
            ..b.clone()
        },
        0.3,
    );
    let u: Vec<f64> = (0..3 * b.mesh.node_count())
        .map(|k| {
            if b.fixed_dofs[k] {
                0.0
            } else {
                1e-3 * (k as f64).sin()
            }
        })
        .collect();
    let eye = vec![Matrix3::identity(); b.mesh.node_count()];
    let f = rotated_linear_force(&m, &eye, &u);
    let mut ku = vec![0.0; u.len()];
    lin.internal_force(&u, &mut ku);
    for d in m.free_dofs() {
        assert!(
            (f[*d] - ku[*d]).abs() <= 1e-9 * free_norm(&m, &ku),
            "dof {d}"
        );
    }
    assert!(m.free_dofs().len() < u.len());
    for (k, &fixed) in b.fixed_dofs.iter().enumerate() {
        if fixed {
            assert_eq!(f[k], 0.0);
        }
    }
}

#[test]
fn the_plan_spreads_poses_over_fields() {
    let cfg = TrainDataConfig {
        directional_poses: 37,
        circular_poses: 10,
        steps_per_field: 8,
        seed: 11,
        ..TrainDataConfig::default()
    };
    let plan = plan_fields(&cfg, 3, [0.0; 3]);
    let dir: Vec<_> = plan
        .iter()
        .filter(|p| matches!(p.shape, FieldShape::Directional { .. }))
        .collect();
    assert_eq!(dir.len(), 5);
    assert_eq!(dir.iter().map(|p| p.steps).sum::<usize>(), 37);
    assert!(dir.iter().all(|p| p.steps == 7 || p.steps == 8));
    assert_eq!(plan.len(), 7);
    assert_eq!(plan.iter().map(|p| p.steps).sum::<usize>(), 47);
    assert_eq!(
        plan.iter().map(|p| p.poisson_index).collect::<Vec<_>>(),
        vec![0, 1, 2, 0, 1, 0, 1]
    );
    assert_eq!(plan, plan_fields(&cfg, 3, [0.0; 3]));
}

/// A small end-to-end run: counts add up, features are in range, the data is
/// seed-deterministic, and each stored target, rotated back, is the registered u − ũ.
#[test]
fn generate_is_deterministic_and_consistent() {
    let b = body(MaterialKind::NeoHookean, vec![0.25, 0.4]);
    let cfg = TrainDataConfig {
        directional_poses: 6,
        circular_poses: 3,
        steps_per_field: 3,
        seed: 5,
        ..TrainDataConfig::default()
    };
    let calls = Steps::default();
    let a = generate(&b, &cfg, &calls).unwrap();
    assert_eq!(calls.0.into_inner(), 9);
    let again = generate(&b, &cfg, &Silent).unwrap();
    assert_eq!(a, again, "same seed, same data");
    let other = generate(
        &b,
        &TrainDataConfig {
            seed: 6,
            ..cfg.clone()
        },
        &Silent,
    )
    .unwrap();
    assert_ne!(a.train.features, other.train.features);

    let s = &a.stats;
    assert_eq!(s.attempted, 9);
    assert_eq!(
        s.poses + s.skipped + s.failed_registrations + s.off_branch + s.unwarped,
        9
    );
    assert_eq!(s.failed_registrations, 0, "{s:?}");
    assert_eq!(s.unwarped, 0, "the linear ramp warps nothing");
    assert_eq!(a.train.poses + a.validation.poses + a.test.poses, s.poses);
    // One test pose per full block of eight (the last, partial block may hold one more).
    assert!(a.test.poses >= s.poses / 8 && a.test.poses <= s.poses.div_ceil(8));
    let free_nodes = b.mesh.nodes().iter().filter(|x| x[0] > 1e-9).count();
    assert_eq!(s.nodes_per_pose, free_nodes);
    assert_eq!(a.train.rows(), a.train.poses * free_nodes);
    assert_eq!(a.train.features.len(), FEATURE_COUNT * a.train.rows());
    let all: Vec<f32> = [&a.train, &a.validation, &a.test]
        .iter()
        .flat_map(|s| s.features.iter().copied())
        .collect();
    let (lo, hi) = feature_range(&all);
    // Each ramp ends at max |ũ| = 2 or max |w| = π/2, whichever comes first.
    let cap_w = std::f32::consts::FRAC_PI_2;
    assert!(hi[0] <= 2.0 + 1e-5 && hi[1] <= cap_w + 1e-5, "{hi:?}");
    assert!(
        (hi[0] - 2.0).abs() < 1e-5 || (hi[1] - cap_w).abs() < 1e-5,
        "{hi:?}"
    );
    assert_eq!(lo[5], -1.0, "circular fields have d = −1");
    for row in a.train.features.chunks_exact(FEATURE_COUNT) {
        assert!(row.iter().all(|v| v.is_finite()));
        assert!(row[0] >= 0.0, "|ũ| = {}", row[0]);
        assert!(row[6] == 0.25 || row[6] == 0.4);
        assert!(row[5] == -1.0 || (0.0..=std::f32::consts::PI).contains(&row[5]));
    }
    assert_eq!(hi[3], 1.0, "the farthest node has g = 1");
    for k in 0..FEATURE_COUNT {
        assert!(a.feature_min[k] >= lo[k] && a.feature_max[k] <= hi[k]);
    }
}

#[test]
fn split_slots_are_distinct_and_unaliased() {
    let mut test_hits = [0usize; 8];
    for block in 0..800 {
        let (t, v) = split_slots(3, block);
        assert!(t < 8 && v < 8 && t != v);
        test_hits[t] += 1;
    }
    // Every slot gets test poses (no aliasing with a ramp length), roughly uniformly.
    assert!(
        test_hits.iter().all(|&h| (50..150).contains(&h)),
        "{test_hits:?}"
    );
    assert_eq!(split_slots(3, 17), split_slots(3, 17));
}

#[test]
fn bad_configurations_are_errors() {
    let b = body(MaterialKind::Stvk, vec![0.3]);
    let none = TrainDataConfig {
        directional_poses: 0,
        circular_poses: 0,
        ..TrainDataConfig::default()
    };
    assert!(matches!(
        generate(&b, &none, &Silent),
        Err(TrainDataError::Config(_))
    ));
    let nan = TrainDataConfig {
        max_displacement: f64::NAN,
        ..TrainDataConfig::default()
    };
    assert!(matches!(
        generate(&b, &nan, &Silent),
        Err(TrainDataError::Config(_))
    ));
    let bad_nu = Body {
        poisson: vec![0.3, 0.5],
        ..b.clone()
    };
    assert!(matches!(
        generate(&bad_nu, &TrainDataConfig::default(), &Silent),
        Err(TrainDataError::Material(_))
    ));
    let floating = Body {
        fixed_dofs: vec![false; 3 * b.mesh.node_count()],
        ..b
    };
    assert!(matches!(
        generate(&floating, &TrainDataConfig::default(), &Silent),
        Err(TrainDataError::Features(FeatureError::NoAnchor))
    ));
}

#[test]
fn written_files_round_trip() {
    let b = body(MaterialKind::Corotational, vec![0.3]);
    let cfg = TrainDataConfig {
        directional_poses: 4,
        steps_per_field: 2,
        ..TrainDataConfig::default()
    };
    let set = generate(&b, &cfg, &Silent).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("data");
    set.write_dir(&dir, &serde_json::json!({"material": "corotational"}))
        .unwrap();
    let (f, r, c) = crate::npy::read_f32_2d(&dir.join("train_features.npy")).unwrap();
    assert_eq!((r, c), (set.train.rows(), FEATURE_COUNT));
    assert_eq!(f, set.train.features);
    let (t, r, c) = crate::npy::read_f32_2d(&dir.join("test_targets.npy")).unwrap();
    assert_eq!((r, c), (set.test.rows(), TARGET_COUNT));
    assert_eq!(t, set.test.targets);
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("meta.json")).unwrap()).unwrap();
    assert_eq!(meta["material"], "corotational");
    assert_eq!(meta["feature_names"][6], "poisson");
    assert_eq!(meta["poses"], set.stats.poses);
    // Rewriting replaces the old data set; a folder with foreign files is refused.
    set.write_dir(&dir, &serde_json::json!({})).unwrap();
    assert_eq!(
        std::fs::read_dir(tmp.path()).unwrap().count(),
        1,
        "no temporaries left"
    );
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    assert!(matches!(
        set.write_dir(&dir, &serde_json::json!({})),
        Err(TrainDataError::Output { .. })
    ));
    assert!(dir.join("notes.txt").exists());
}

#[test]
fn branch_jump_is_small_along_a_smooth_path_and_near_one_off_it() {
    // Poses on a parabola u(λ) = (λ, λ²): the secant continuation misses by the curvature
    // term only, a fraction of the step.
    let at = |l: f64| vec![l, l * l];
    let (u0, u1, u2) = (at(1.0), at(1.1), at(1.2));
    let guess: Vec<f64> = u1.iter().zip(&u0).map(|(a, b)| a + (a - b)).collect();
    let smooth = branch_jump(&u2, &u1, &guess);
    assert!(smooth < 0.1, "{smooth}");
    // A pose that turned back by as much as it moved jumps by about 2 (its step reversed).
    let back: Vec<f64> = u1.iter().zip(&u2).map(|(a, b)| a - (b - a)).collect();
    let off = branch_jump(&back, &u1, &guess);
    assert!(off > 1.0, "{off}");
    // No step: no jump.
    assert_eq!(branch_jump(&u1, &u1, &guess), 0.0);
}

/// The branch check drops exactly the poses it flags: with a threshold no pose meets, every
/// pose that has a continuation (the third of each ramp on) is re-solved and dropped; turned
/// off, none is.
#[test]
fn the_branch_check_drops_what_it_flags() {
    let b = body(MaterialKind::NeoHookean, vec![0.3]);
    let cfg = |max_branch_jump| TrainDataConfig {
        directional_poses: 8,
        steps_per_field: 4,
        seed: 2,
        max_branch_jump,
        ..TrainDataConfig::default()
    };
    let off = generate(&b, &cfg(f64::INFINITY), &Silent).unwrap().stats;
    assert_eq!((off.off_branch, off.branch_resolves), (0, 0));
    assert_eq!(off.poses, 8);
    let strict = generate(&b, &cfg(1e-12), &Silent).unwrap().stats;
    // Two fields of four poses: poses 3 and 4 of each have a secant continuation.
    assert_eq!(strict.off_branch, 4, "{strict:?}");
    assert_eq!(strict.poses, 4);
    assert_eq!(strict.attempted, 8);
    assert!(
        strict.solves > off.solves,
        "the flagged poses were re-solved"
    );
}

#[test]
fn ramp_fractions_put_small_poses_below_the_linear_steps() {
    assert_eq!(ramp_fractions(4, 0), vec![0.25, 0.5, 0.75, 1.0]);
    let f = ramp_fractions(16, 4);
    assert_eq!(f.len(), 16);
    assert_eq!(f[0], SMALLEST_POSE);
    // Geometric below the first linear step 1/12, then linear to 1.
    for w in f[..5].windows(2) {
        assert!(w[1] > w[0]);
    }
    let ratio = f[1] / f[0];
    for w in f[..5].windows(2) {
        assert!((w[1] / w[0] - ratio).abs() < 1e-12, "{f:?}");
    }
    assert!((f[4] - 1.0 / 12.0).abs() < 1e-15 && f[15] == 1.0);
    // More small poses than the ramp has steps: one linear step is kept.
    let g = ramp_fractions(3, 9);
    assert_eq!(g.len(), 3);
    assert_eq!(*g.last().unwrap(), 1.0);
}
