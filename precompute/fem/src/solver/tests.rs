use super::*;
use crate::fem::Model;
use crate::fem::test_support::{TestNeoHookean, TestStvk, cantilever, linear, tip_load};
use crate::mesh::generate;

fn kinetic(model: &Model, v: &[f64]) -> f64 {
    let m = model.lumped_mass();
    v.iter()
        .enumerate()
        .map(|(d, vi)| 0.5 * m[d / 3] * vi * vi)
        .sum()
}

fn assert_finite(v: &[f64]) {
    assert!(v.iter().all(|x| x.is_finite()), "non-finite entry");
}

fn beam_model() -> Model {
    cantilever([4.0, 1.0, 1.0], [8, 2, 2], linear(1e5, 0.3))
}

#[test]
fn zero_load_is_rest_after_zero_iterations() {
    let model = beam_model();
    let f = vec![0.0; model.dof_count()];
    let res = solve_static(&model, &f, &NewtonOptions::default(), None);
    assert!(res.converged);
    assert_eq!(res.newton_iterations, 0);
    assert!(res.u.iter().all(|&x| x == 0.0));
    assert_eq!(res.load_scale, 0.0);
}

/// Linear material: Π is quadratic, so one Newton step (α = 1) solves it to round-off.
#[test]
fn linear_cantilever_converges_in_one_iteration() {
    let model = beam_model();
    let f = tip_load(&model, [0.0, 0.0, -100.0]);
    let res = solve_static(&model, &f, &NewtonOptions::default(), None);
    assert!(res.converged, "{res:?}");
    assert_eq!(res.newton_iterations, 1);
    assert!(res.residual <= res.tolerance);
    let fnorm = f.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(
        (res.load_scale - fnorm).abs() < 1e-12 * fnorm,
        "load scale is ‖f_ext‖"
    );
    for (d, &fixed) in model.fixed_dofs().iter().enumerate() {
        if fixed {
            assert_eq!(res.u[d], 0.0);
        }
    }
    // The tip moves down, by the order of Euler–Bernoulli's F L³ / (3 E I) = 0.256 (two
    // linear tets across the section lock in bending, so noticeably less).
    let tip_min = res
        .u
        .iter()
        .skip(2)
        .step_by(3)
        .fold(0.0f64, |m, &z| m.min(z));
    assert!(tip_min < -0.05 && tip_min > -0.256, "tip {tip_min}");
    // A warm start at the solution needs no iteration.
    let again = solve_static(&model, &f, &NewtonOptions::default(), Some(&res.u));
    assert!(again.converged);
    assert_eq!(again.newton_iterations, 0);
}

/// Patch test: boundary nodes of a box held at u = A x̄ + b; the interior must reproduce the
/// affine field (linear tets represent it exactly, and it carries no internal force).
#[test]
fn patch_test_reproduces_affine_field() {
    let mesh = generate::beam([1.0, 1.2, 0.8], [3, 3, 3]);
    let [lo, hi] = mesh.bbox();
    let on_boundary =
        |p: &[f64; 3]| (0..3).any(|k| (p[k] - lo[k]).abs() < 1e-12 || (p[k] - hi[k]).abs() < 1e-12);
    let a = [
        [0.01, -0.02, 0.005],
        [0.015, 0.02, -0.01],
        [-0.005, 0.01, 0.03],
    ];
    let b = [0.1, -0.2, 0.05];
    let affine = |p: &[f64; 3]| -> [f64; 3] {
        std::array::from_fn(|i| b[i] + (0..3).map(|j| a[i][j] * p[j]).sum::<f64>())
    };
    let fixed: Vec<bool> = mesh
        .nodes()
        .iter()
        .flat_map(|p| [on_boundary(p); 3])
        .collect();
    let exact: Vec<f64> = mesh.nodes().iter().flat_map(affine).collect();
    let interior = fixed.iter().filter(|f| !**f).count() / 3;
    assert_eq!(interior, 8);
    let model = Model::new(mesh, linear(1e4, 0.3), 1000.0, fixed).unwrap();
    let f = vec![0.0; model.dof_count()];
    let res = solve_static_prescribed(&model, &f, &exact, &NewtonOptions::default(), None);
    assert!(res.converged, "{res:?}");
    assert!(res.load_scale > 0.0, "the prescription sets the scale");
    let err = res
        .u
        .iter()
        .zip(&exact)
        .fold(0.0f64, |m, (u, e)| m.max((u - e).abs()));
    assert!(err < 1e-10, "max deviation from the affine field {err:e}");
}

/// StVK under a load far into the nonlinear range (tip deflection ≈ beam length scale):
/// load stepping converges, and nothing is ever NaN even where the one-shot solve struggles.
#[test]
fn stvk_large_load_converges_with_load_stepping() {
    let model = cantilever(
        [4.0, 1.0, 1.0],
        [8, 2, 2],
        Box::new(TestStvk::new(1e5, 0.3)),
    );
    let f = tip_load(&model, [0.0, 0.0, -2500.0]);
    let lin = solve_static(
        &cantilever([4.0, 1.0, 1.0], [8, 2, 2], linear(1e5, 0.3)),
        &f,
        &NewtonOptions::default(),
        None,
    );
    let lin_tip = lin
        .u
        .iter()
        .skip(2)
        .step_by(3)
        .fold(0.0f64, |m, &z| m.min(z));
    assert!(
        lin_tip < -0.3,
        "the load must be large: linear tip {lin_tip}"
    );
    let opts = NewtonOptions {
        load_steps: 5,
        ..NewtonOptions::default()
    };
    let res = solve_static(&model, &f, &opts, None);
    assert!(res.converged, "{res:?}");
    assert!(res.residual <= res.tolerance);
    assert!(
        res.newton_iterations > 5,
        "nonlinear: more than one iteration per step"
    );
    eprintln!(
        "stvk large load: {} iterations, {} fixed",
        res.newton_iterations, res.definiteness_fixes
    );
    assert_finite(&res.u);
    // Large-deformation stiffening: StVK deflects less than the linear prediction.
    let tip = res
        .u
        .iter()
        .skip(2)
        .step_by(3)
        .fold(0.0f64, |m, &z| m.min(z));
    assert!(
        tip < 0.0 && tip > lin_tip,
        "stvk tip {tip} vs linear {lin_tip}"
    );
    // Independent check of the returned residual.
    let mut fi = vec![0.0; model.dof_count()];
    model.internal_force(&res.u, &mut fi);
    let r: f64 = model
        .free_dofs()
        .iter()
        .map(|&d| (f[d] - fi[d]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!((r - res.residual).abs() <= 1e-6 * res.load_scale);
    // One shot, few iterations: whatever happens, no NaN.
    let short = NewtonOptions {
        max_iterations: 3,
        ..NewtonOptions::default()
    };
    let one = solve_static(&model, &f, &short, None);
    assert_finite(&one.u);
    assert!(!one.residual.is_nan());
}

/// Compressing a StVK block far enough that the exact tangent is indefinite: the
/// definiteness fix still produces descent steps and converges to a finite state.
#[test]
fn stvk_compression_uses_definiteness_fix() {
    let mesh = generate::beam([1.0, 1.0, 1.0], [2, 2, 2]);
    let nodes = mesh.nodes().to_vec();
    // Bottom held at zero, top pushed down to 45 % of the height.
    let fixed: Vec<bool> = nodes
        .iter()
        .flat_map(|p| [p[2] < 1e-12 || p[2] > 1.0 - 1e-12; 3])
        .collect();
    let presc: Vec<f64> = nodes
        .iter()
        .flat_map(|p| [0.0, 0.0, if p[2] > 0.5 { -0.55 } else { 0.0 }])
        .collect();
    let model = Model::new(mesh, Box::new(TestStvk::new(1e4, 0.3)), 1000.0, fixed).unwrap();
    let f = vec![0.0; model.dof_count()];
    let opts = NewtonOptions {
        load_steps: 4,
        ..NewtonOptions::default()
    };
    let res = solve_static_prescribed(&model, &f, &presc, &opts, None);
    assert_finite(&res.u);
    assert!(res.converged, "{res:?}");
    assert!(
        res.definiteness_fixes > 0,
        "the exact tangent should have failed somewhere"
    );
    eprintln!(
        "compression: {} iterations, {} fixed",
        res.newton_iterations, res.definiteness_fixes
    );
}

#[test]
fn non_finite_load_is_refused_without_nan() {
    let model = beam_model();
    let mut f = tip_load(&model, [0.0, 0.0, -1.0]);
    *f.last_mut().unwrap() = f64::NAN;
    let res = solve_static(&model, &f, &NewtonOptions::default(), None);
    assert!(!res.converged);
    assert_eq!(res.failure, Some(SolveFailure::NonFiniteInput));
    assert_finite(&res.u);
    let opts = DynamicOptions {
        dt: 0.01,
        steps: 3,
        integrator: Integrator::BackwardEuler,
        rayleigh: [0.0, 0.0],
        newton: NewtonOptions::default(),
    };
    let bad = |_t: f64, f: &mut [f64]| f[f.len() - 1] = f64::INFINITY;
    let dr = simulate(&model, &bad, &opts, &mut |_, _, _| {});
    assert!(!dr.converged);
    assert_eq!(dr.steps_done, 0);
    assert_finite(&dr.u);
    let neg = DynamicOptions { dt: -1.0, ..opts };
    let dr = simulate(&model, &|_, _| {}, &neg, &mut |_, _, _| {});
    assert_eq!(dr.failure, Some(SolveFailure::InvalidOptions));
}

/// Undamped Newmark (trapezoidal rule) conserves ½vᵀMv + E(u) exactly for a linear system;
/// here the beam is released from a static deflection and run 500 steps (5 s, most of a
/// first-bending period and many periods of the higher modes), checking the total energy
/// after every step. on_step only sees u, so v is rebuilt with Newmark's own γ = ½ relation
/// v_{n+1} = 2(u_{n+1} − u_n)/h − v_n and checked against the returned v at the end.
#[test]
fn newmark_conserves_energy_undamped() {
    let model = beam_model();
    let f = tip_load(&model, [0.0, 0.0, -200.0]);
    let u0 = solve_static(&model, &f, &NewtonOptions::default(), None).u;
    let e0 = model.energy(&u0);
    let h = 0.01;
    let opts = DynamicOptions {
        dt: h,
        steps: 500,
        integrator: Integrator::Newmark,
        rayleigh: [0.0, 0.0],
        newton: NewtonOptions::default(),
    };
    let (mut u_prev, mut v) = (u0.clone(), vec![0.0; model.dof_count()]);
    let mut worst: f64 = 0.0;
    let mut elastic_min = f64::INFINITY;
    let zero_v = vec![0.0; model.dof_count()];
    let res = simulate_from(&model, &u0, &zero_v, &|_, _| {}, &opts, &mut |_, _, u| {
        for d in 0..u.len() {
            v[d] = 2.0 * (u[d] - u_prev[d]) / h - v[d];
        }
        u_prev.copy_from_slice(u);
        let elastic = model.energy(u);
        elastic_min = elastic_min.min(elastic);
        worst = worst.max((elastic + kinetic(&model, &v) - e0).abs() / e0);
    });
    assert!(res.converged);
    assert_eq!(res.steps_done, 500);
    assert_eq!(
        res.newton_iterations, 500,
        "linear: one Newton iteration per step"
    );
    let vmax = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let vdiff = v
        .iter()
        .zip(&res.v)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(vdiff <= 1e-8 * vmax, "rebuilt v differs by {vdiff:e}");
    assert!(worst < 1e-6, "relative energy drift {worst:e}");
    assert!(elastic_min < 0.5 * e0, "the beam must actually oscillate");
    eprintln!("newmark 500 steps: max relative energy drift {worst:e}");
}

/// Backward Euler dissipates: the total energy decreases strictly at every step.
#[test]
fn backward_euler_dissipates() {
    let model = beam_model();
    let f = tip_load(&model, [0.0, 0.0, -200.0]);
    let u0 = solve_static(&model, &f, &NewtonOptions::default(), None).u;
    let one = DynamicOptions {
        dt: 0.05,
        steps: 1,
        integrator: Integrator::BackwardEuler,
        rayleigh: [0.0, 0.0],
        newton: NewtonOptions::default(),
    };
    let (mut u, mut v) = (u0.clone(), vec![0.0; model.dof_count()]);
    let mut e_prev = model.energy(&u0);
    for k in 0..100 {
        let r = simulate_from(&model, &u, &v, &|_, _| {}, &one, &mut |_, _, _| {});
        assert!(r.converged);
        (u, v) = (r.u, r.v);
        let e = model.energy(&u) + kinetic(&model, &v);
        assert!(e < e_prev, "step {k}: {e} ≥ {e_prev}");
        e_prev = e;
    }
    assert!(e_prev < 0.9 * model.energy(&u0));
}

/// Rayleigh-damped motion under a constant load settles on the static solution. A stiffer
/// beam (first bending ω ≈ 6/s) with damping near critical for that mode, so 6 s suffice.
#[test]
fn damped_dynamics_converges_to_static() {
    for integrator in [Integrator::BackwardEuler, Integrator::Newmark] {
        let model = cantilever([4.0, 1.0, 1.0], [8, 2, 2], linear(1e7, 0.3));
        let f = tip_load(&model, [0.0, 0.0, -1e4]);
        let stat = solve_static(&model, &f, &NewtonOptions::default(), None);
        let opts = DynamicOptions {
            dt: 0.02,
            steps: 300,
            integrator,
            rayleigh: [12.0, 1e-3],
            newton: NewtonOptions::default(),
        };
        let fl = f.clone();
        let res = simulate(
            &model,
            &|_, out| out.copy_from_slice(&fl),
            &opts,
            &mut |_, _, _| {},
        );
        assert!(res.converged, "{integrator:?}: {:?}", res.failure);
        assert_eq!(res.steps_done, 300);
        assert!(res.max_residual_ratio <= 1.0);
        let scale = stat.u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let diff = res
            .u
            .iter()
            .zip(&stat.u)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            diff < 1e-6 * scale,
            "{integrator:?}: |u − u_static| = {diff:e}"
        );
    }
}

#[test]
fn zero_load_dynamics_stays_at_rest() {
    let model = cantilever(
        [4.0, 1.0, 1.0],
        [8, 2, 2],
        Box::new(TestStvk::new(1e5, 0.3)),
    );
    for integrator in [Integrator::BackwardEuler, Integrator::Newmark] {
        let opts = DynamicOptions {
            dt: 0.01,
            steps: 20,
            integrator,
            rayleigh: [0.1, 1e-3],
            newton: NewtonOptions::default(),
        };
        let mut n = 0;
        let res = simulate(&model, &|_, _| {}, &opts, &mut |_, _, u| {
            n += 1;
            assert!(u.iter().all(|&x| x == 0.0));
        });
        assert!(res.converged);
        assert_eq!(n, 20);
        assert_eq!(res.newton_iterations, 0);
        assert!(res.u.iter().chain(&res.v).all(|&x| x == 0.0));
    }
}

/// A nonlinear (StVK) dynamic run under a large suddenly applied load: every step converges
/// and stays finite.
#[test]
fn stvk_dynamics_under_large_load() {
    let model = cantilever(
        [4.0, 1.0, 1.0],
        [8, 2, 2],
        Box::new(TestStvk::new(1e5, 0.3)),
    );
    let f = tip_load(&model, [0.0, 0.0, -2500.0]);
    let opts = DynamicOptions {
        dt: 0.02,
        steps: 50,
        integrator: Integrator::BackwardEuler,
        rayleigh: [0.5, 1e-3],
        newton: NewtonOptions::default(),
    };
    let res = simulate(
        &model,
        &|_, out| out.copy_from_slice(&f),
        &opts,
        &mut |_, _, u| assert_finite(u),
    );
    assert!(res.converged, "{:?}", res.failure);
    assert!(res.newton_iterations > 50);
    assert_finite(&res.v);
}

/// Neo-Hookean (Ψ = +∞ for J ≤ 0) compressed to 45 % in one load step: the warm start of the
/// full increment inverts the top layer, so the increment is halved until it is defined; the
/// line search never accepts an inverted element; the result has J > 0 everywhere.
#[test]
fn neo_hookean_never_accepts_inversion() {
    let mesh = generate::beam([1.0, 1.0, 1.0], [2, 2, 2]);
    let nodes = mesh.nodes().to_vec();
    let fixed: Vec<bool> = nodes
        .iter()
        .flat_map(|p| [p[2] < 1e-12 || p[2] > 1.0 - 1e-12; 3])
        .collect();
    let presc: Vec<f64> = nodes
        .iter()
        .flat_map(|p| [0.0, 0.0, if p[2] > 0.5 { -0.55 } else { 0.0 }])
        .collect();
    let model = Model::new(mesh, Box::new(TestNeoHookean::new(1e4, 0.3)), 1000.0, fixed).unwrap();
    let f = vec![0.0; model.dof_count()];
    let opts = NewtonOptions {
        rel_tol: 1e-7,
        ..NewtonOptions::default()
    };
    // The undeformed interior under the full prescription is inverted: undefined energy.
    let mut start = presc.clone();
    for &d in model.free_dofs() {
        start[d] = 0.0;
    }
    assert_eq!(model.energy(&start), f64::INFINITY);
    let res = solve_static_prescribed(&model, &f, &presc, &opts, None);
    assert_finite(&res.u);
    assert!(res.converged, "{res:?}");
    assert!(model.energy(&res.u).is_finite());
    for t in 0..model.mesh().tet_count() {
        assert!(model.deformation_gradient(t, &res.u).determinant() > 0.0);
    }
}

/// Gravity on every node: f = m_i g with the lumped mass (anchored entries ignored).
fn gravity(model: &Model, g: [f64; 3]) -> Vec<f64> {
    let m = model.lumped_mass();
    (0..model.dof_count())
        .map(|d| m[d / 3] * g[d % 3])
        .collect()
}

fn law(kind: crate::material::MaterialKind, k: f64) -> Box<dyn crate::material::Material> {
    crate::material::make(kind, k, 0.3).unwrap()
}

/// The round-off bug: a linear cantilever converges in one or two iterations whatever the
/// load and stiffness scale, by the relative tolerance (the stress comes from G, so nothing
/// stalls at an absolute ε·k), and the outcome does not depend on the scale.
#[test]
fn linear_cantilever_converges_at_every_scale() {
    use crate::material::MaterialKind;
    for k in [1e3, 1e9] {
        let model = cantilever([1.0, 0.2, 0.2], [20, 2, 2], law(MaterialKind::Linear, k));
        for scale in [1e-9, 1e-3, 1.0, 1e3] {
            // A load that bends the beam by ≈ 1 % of its length at scale 1.
            let f = tip_load(&model, [0.0, -1e-5 * k * scale, 0.0]);
            let res = solve_static(&model, &f, &NewtonOptions::default(), None);
            assert!(res.converged, "k {k:e}, scale {scale:e}: {res:?}");
            assert!(
                res.newton_iterations <= 2,
                "k {k:e}, scale {scale:e}: {res:?}"
            );
            assert!(!res.converged_at_roundoff, "k {k:e}, scale {scale:e}");
            assert!(res.residual <= res.tolerance);
        }
    }
}

/// Slender beam (aspect 50): the Cholesky backward error ε·cond gives ≈ 4·10⁻⁹ relative after
/// one step, still under the tolerance at both load scales.
#[test]
fn slender_beam_converges_for_tiny_and_moderate_tip_loads() {
    use crate::material::MaterialKind;
    let model = cantilever(
        [1.0, 0.02, 0.02],
        [100, 2, 2],
        law(MaterialKind::Linear, 1e7),
    );
    let mut rel = Vec::new();
    for load in [1e-7, 1e-1] {
        let f = tip_load(&model, [0.0, -load, 0.0]);
        let res = solve_static(&model, &f, &NewtonOptions::default(), None);
        assert!(res.converged, "load {load:e}: {res:?}");
        assert!(res.newton_iterations <= 2, "load {load:e}: {res:?}");
        rel.push(res.residual / res.load_scale);
    }
    // Scale invariance: the relative residuals are the same up to rounding noise.
    assert!(
        rel[0] <= 10.0 * rel[1] && rel[1] <= 10.0 * rel[0],
        "{rel:?}"
    );
}

/// Stiff nonlinear laws under gravity (k = 10⁹: strains ≈ 10⁻⁷, the project's stability
/// case) converge, in few iterations.
#[test]
fn stiff_nonlinear_laws_converge_under_gravity() {
    use crate::material::MaterialKind;
    for kind in [
        MaterialKind::Stvk,
        MaterialKind::NeoHookean,
        MaterialKind::Corotational,
    ] {
        let model = cantilever([1.0, 0.2, 0.2], [20, 2, 2], law(kind, 1e9));
        let f = gravity(&model, [0.0, -9.81, 0.0]);
        let res = solve_static(&model, &f, &NewtonOptions::default(), None);
        assert!(res.converged, "{kind}: {res:?}");
        assert!(res.newton_iterations <= 3, "{kind}: {res:?}");
        assert_finite(&res.u);
    }
}

/// A beam so slender (aspect 100, 200 cells) that the residual's own round-off,
/// ≈ 0.15 ε‖|K||u|‖, is ≈ 6·10⁻⁸ ‖f‖ — above `rel_tol` = 10⁻⁸: only the round-off criterion
/// can end the solve, and it does, after one step, reporting so; scaling the load by 10⁻⁶
/// changes nothing.
#[test]
fn very_slender_beam_converges_at_roundoff() {
    use crate::material::MaterialKind;
    let model = cantilever(
        [1.0, 0.01, 0.01],
        [200, 2, 2],
        law(MaterialKind::Linear, 1e9),
    );
    let f = gravity(&model, [0.0, -9.81, 0.0]);
    let mut rel = Vec::new();
    for scale in [1.0, 1e-6] {
        let fs: Vec<f64> = f.iter().map(|x| x * scale).collect();
        let res = solve_static(&model, &fs, &NewtonOptions::default(), None);
        assert!(res.converged, "scale {scale:e}: {res:?}");
        assert!(res.converged_at_roundoff, "scale {scale:e}: {res:?}");
        assert!(res.newton_iterations <= 2, "scale {scale:e}: {res:?}");
        assert!(res.residual > res.tolerance && res.residual <= res.roundoff_floor);
        // The floor is far below anything a genuinely unconverged state shows.
        assert!(res.roundoff_floor <= 1e-5 * res.load_scale, "{res:?}");
        rel.push((
            res.residual / res.load_scale,
            res.roundoff_floor / res.load_scale,
        ));
    }
    let (a, b) = (rel[0], rel[1]);
    assert!(
        (a.1 - b.1).abs() <= 1e-6 * a.1,
        "floor not scale-invariant: {rel:?}"
    );
    assert!(a.0 <= 10.0 * b.0 && b.0 <= 10.0 * a.0, "{rel:?}");
}

/// The round-off criterion never rescues a genuinely unconverged state: one iteration on a
/// large StVK load, and zero iterations from rest, both report failure.
#[test]
fn unconverged_is_still_reported() {
    use crate::material::MaterialKind;
    let model = cantilever([4.0, 1.0, 1.0], [8, 2, 2], law(MaterialKind::Stvk, 1e5));
    let f = tip_load(&model, [0.0, 0.0, -2500.0]);
    for max_iterations in [0, 1] {
        let opts = NewtonOptions {
            max_iterations,
            ..NewtonOptions::default()
        };
        let res = solve_static(&model, &f, &opts, None);
        assert!(!res.converged, "{res:?}");
        assert!(!res.converged_at_roundoff);
        assert_eq!(res.failure, Some(SolveFailure::MaxIterations));
        assert!(res.residual > 1e-3 * res.load_scale, "{res:?}");
    }
}

/// Dynamics uses the same criterion: the very slender stiff beam under gravity steps fine,
/// every step converged (by tolerance or at round-off), the ratio ≤ 1.
#[test]
fn stiff_slender_dynamics_converges() {
    use crate::material::MaterialKind;
    let model = cantilever(
        [1.0, 0.01, 0.01],
        [200, 2, 2],
        law(MaterialKind::Linear, 1e9),
    );
    let f = gravity(&model, [0.0, -9.81, 0.0]);
    for integrator in [Integrator::BackwardEuler, Integrator::Newmark] {
        let opts = DynamicOptions {
            dt: 1e-3,
            steps: 5,
            integrator,
            rayleigh: [0.0, 0.0],
            newton: NewtonOptions::default(),
        };
        let res = simulate(
            &model,
            &|_, out| out.copy_from_slice(&f),
            &opts,
            &mut |_, _, _| {},
        );
        assert!(res.converged, "{integrator:?}: {res:?}");
        assert_eq!(res.steps_done, 5);
        assert!(res.max_residual_ratio <= 1.0, "{res:?}");
        assert!(res.newton_iterations <= 10, "{res:?}");
        assert_eq!(res.converged_at_roundoff, res.roundoff_steps > 0);
        eprintln!(
            "{integrator:?}: {} iterations, {} steps at round-off",
            res.newton_iterations, res.roundoff_steps
        );
    }
}
