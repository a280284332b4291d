//! The runtime's step against an independent full-space f64 Newmark, its energy behaviour over
//! 10⁶ steps for dt from 1e-5 s to 1 s and λ up to 1e9, refused inputs, and stiffness warping.

mod runtime_support;
mod sim;

use deepwarp_learn::asset::Damping;
use deepwarp_runtime::{Load, StepError};
use nalgebra::{DMatrix, DVector, Rotation3, Vector3};
use runtime_support::{UNDAMPED, all, system};
use sim::Sim;

/// Full-space Newmark (β = ¼, γ = ½) on M ü + C u̇ + K u = f, C = αM + βK, in f64, the
/// textbook way: predict, solve the effective system for a_{n+1} with the load at t_{n+1},
/// correct. Starts at rest with a₀ = 0.
struct FullNewmark {
    m: DMatrix<f64>,
    c: DMatrix<f64>,
    k: DMatrix<f64>,
    u: DVector<f64>,
    v: DVector<f64>,
    a: DVector<f64>,
}

impl FullNewmark {
    fn new(m: DMatrix<f64>, k: DMatrix<f64>, alpha: f64, beta: f64) -> Self {
        let n = m.nrows();
        let c = &m * alpha + &k * beta;
        Self {
            m,
            c,
            k,
            u: DVector::zeros(n),
            v: DVector::zeros(n),
            a: DVector::zeros(n),
        }
    }

    fn step(&mut self, h: f64, f: &DVector<f64>) {
        let u_pred = &self.u + &self.v * h + &self.a * (0.25 * h * h);
        let v_pred = &self.v + &self.a * (0.5 * h);
        let eff = &self.m + &self.c * (0.5 * h) + &self.k * (0.25 * h * h);
        let rhs = f - &self.c * &v_pred - &self.k * &u_pred;
        self.a = eff.lu().solve(&rhs).expect("effective matrix is SPD");
        self.u = u_pred + &self.a * (0.25 * h * h);
        self.v = v_pred + &self.a * (0.5 * h);
    }
}

/// With every mode kept, the runtime trajectory equals the full-space Newmark trajectory up to
/// f32 round-off, under gravity plus time-varying per-node forces, damped and undamped, for a
/// small and a large dt.
#[test]
fn all_modes_match_full_space_newmark() {
    let sys = system([2, 2, 1], 1.0, 1e4, 5);
    let n = sys.nodes;
    let dofs = 3 * n;
    let g = [0.3, -9.81, 0.5];
    for &(alpha, beta, h, steps) in &[
        (0.0, 0.0, 1e-3, 400),
        (0.5, 1e-3, 1e-2, 300),
        (0.1, 0.0, 0.5, 100),
    ] {
        let bytes = sys.asset(
            dofs,
            &all(n),
            Damping::Rayleigh { alpha, beta },
            false,
            false,
        );
        let mut scene = Sim::new(&bytes);
        let mut full = FullNewmark::new(sys.mass_matrix(), sys.stiffness(), alpha, beta);
        let mut out = vec![0.0f32; dofs];
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        for step in 1..=steps {
            let t = step as f64 * h;
            let nodal: Vec<f64> = (0..dofs)
                .map(|d| (3.0 * t + d as f64).sin() * (d % 4) as f64)
                .collect();
            let f = DVector::from_fn(dofs, |d, _| nodal[d] + sys.masses[d / 3] * g[d % 3]);
            full.step(h, &f);
            let nodal32: Vec<f32> = nodal.iter().map(|&x| x as f32).collect();
            let load = Load::uniform(g.map(|x| x as f32)).with_forces(&nodal32);
            scene.step(h as f32, load, &mut out).unwrap();
            for (&o, &u) in out.iter().zip(full.u.iter()) {
                worst = worst.max((f64::from(o) - u).abs());
                scale = scale.max(u.abs());
            }
        }
        let rel = worst / scale;
        eprintln!("all modes α={alpha} β={beta} h={h}: max |u - u_full| / max |u_full| = {rel:e}");
        assert!(
            rel < 2e-5,
            "α={alpha} β={beta} h={h}: max error {rel:e} of max |u| {scale:e}"
        );
    }
}

#[test]
fn zero_load_stays_exactly_at_rest() {
    let sys = system([2, 2, 2], 1.0, 1e9, 2);
    let bytes = sys.asset(
        24,
        &all(8),
        Damping::Rayleigh {
            alpha: 0.3,
            beta: 1e-4,
        },
        true,
        true,
    );
    let mut scene = Sim::new(&bytes);
    assert!(scene.uses_warping());
    let zeros = [0.0f32; 24];
    let mut out = [1.0f32; 24];
    for k in 0..10_000 {
        let load = if k % 2 == 0 {
            Load::NONE
        } else {
            Load::forces(&zeros)
        };
        scene
            .step(if k % 3 == 0 { 1.0 } else { 1e-4 }, load, &mut out)
            .unwrap();
    }
    assert!(
        scene
            .q()
            .iter()
            .chain(scene.velocities())
            .chain(scene.accelerations())
            .all(|&x| x == 0.0)
    );
    assert_eq!(out, [0.0; 24]);
    assert_eq!(scene.modal_energy(), 0.0);
}

fn energy(scene: &Sim) -> f64 {
    scene
        .q()
        .iter()
        .zip(scene.velocities())
        .zip(scene.eigenvalues())
        .map(|((&q, &v), &l)| {
            0.5 * f64::from(v).powi(2) + 0.5 * f64::from(l) * f64::from(q).powi(2)
        })
        .sum()
}

/// Drives a 2-node, 6-mode system with λ from 1 to 1e9 for 50 steps, releases it, and returns
/// the energy after release and the extreme relative deviation / largest one-step growth.
fn free_vibration(damping: Damping, dt: f32, steps: usize) -> (f64, f64, f64) {
    let sys = system([2, 1, 1], 1.0, 1e9, 8);
    let bytes = sys.asset(6, &all(2), damping, false, false);
    let mut scene = Sim::new(&bytes);
    let mut out = [0.0f32; 6];
    let forces = [1e3, -2e3, 5e2, 3e3, 1e3, -1e3];
    for _ in 0..50 {
        scene
            .step(
                dt,
                Load::uniform([0.0, -9.81, 0.0]).with_forces(&forces),
                &mut out,
            )
            .unwrap();
    }
    scene.step(dt, Load::NONE, &mut out).unwrap();
    let e0 = energy(&scene);
    let (mut dev, mut growth, mut prev) = (0.0f64, 0.0f64, e0);
    for _ in 0..steps {
        scene.step(dt, Load::NONE, &mut out).unwrap();
        let e = energy(&scene);
        dev = dev.max((e - e0).abs() / e0);
        growth = growth.max((e - prev) / e0);
        prev = e;
    }
    assert!(out.iter().all(|x| x.is_finite()));
    (e0, dev, growth)
}

/// Undamped: the modal energy stays constant to f32 round-off over 10⁶ steps, for every dt.
#[test]
fn undamped_energy_is_constant_over_a_million_steps() {
    for &dt in &[1e-5f32, 1e-3, 0.1, 1.0] {
        let (e0, dev, _) = free_vibration(UNDAMPED, dt, 1_000_000);
        eprintln!("undamped dt={dt}: max |E/E0 - 1| over 1e6 steps = {dev:e}");
        assert!(e0 > 0.0);
        assert!(dev < 1e-4, "dt={dt}: relative energy deviation {dev:e}");
    }
}

/// Damped (Rayleigh): the energy never grows, step to step, for every dt.
#[test]
fn damped_energy_never_grows() {
    for &dt in &[1e-5f32, 1e-3, 0.1, 1.0] {
        let (e0, _, growth) = free_vibration(
            Damping::Rayleigh {
                alpha: 0.5,
                beta: 1e-5,
            },
            dt,
            200_000,
        );
        eprintln!("damped dt={dt}: largest one-step growth = {growth:e} of E0");
        assert!(e0 > 0.0);
        assert!(
            growth <= 1e-7,
            "dt={dt}: energy grew by {growth:e} of E0 in one step"
        );
    }
}

#[test]
fn bad_inputs_are_refused_and_change_nothing() {
    let sys = system([2, 1, 1], 1.0, 1e3, 4);
    let bytes = sys.asset(4, &all(2), UNDAMPED, false, false);
    let mut scene = Sim::new(&bytes);
    let mut out = [0.0f32; 6];
    for _ in 0..10 {
        scene
            .step(1e-2, Load::uniform([0.0, -9.81, 0.0]), &mut out)
            .unwrap();
    }
    let snapshot = |s: &Sim| {
        (
            s.q().to_vec(),
            s.velocities().to_vec(),
            s.accelerations().to_vec(),
        )
    };
    let before = snapshot(&scene);
    let out_before = out;
    let good = [1.0f32; 6];
    let mut nan_forces = good;
    nan_forces[4] = f32::NAN;
    let mut inf_forces = good;
    inf_forces[0] = f32::NEG_INFINITY;
    let huge = [f32::MAX; 6];
    let cases: Vec<(f32, Load<'_>, StepError)> = vec![
        (0.0, Load::NONE, StepError::BadTimeStep),
        (-1e-3, Load::NONE, StepError::BadTimeStep),
        (f32::NAN, Load::NONE, StepError::BadTimeStep),
        (f32::INFINITY, Load::NONE, StepError::BadTimeStep),
        (
            1e-2,
            Load::uniform([0.0, f32::NAN, 0.0]),
            StepError::NonFiniteLoad,
        ),
        (
            1e-2,
            Load::uniform([f32::INFINITY, 0.0, 0.0]),
            StepError::NonFiniteLoad,
        ),
        (1e-2, Load::forces(&nan_forces), StepError::NonFiniteLoad),
        (
            1e-2,
            Load::uniform([0.0, -9.8, 0.0]).with_forces(&inf_forces),
            StepError::NonFiniteLoad,
        ),
        (1e-2, Load::forces(&good[..5]), StepError::ForceLength),
        (1e-2, Load::forces(&huge), StepError::Overflow),
    ];
    for (dt, load, want) in cases {
        assert_eq!(
            scene.step(dt, load, &mut out),
            Err(want),
            "dt={dt} {load:?}"
        );
        assert_eq!(snapshot(&scene), before);
        if want != StepError::Overflow {
            assert_eq!(out, out_before);
        }
    }
    let mut short = [0.0f32; 5];
    assert_eq!(
        scene.step(1e-2, Load::NONE, &mut short),
        Err(StepError::OutputLength)
    );
    assert_eq!(
        Load::directional([0.0; 3], 9.81),
        Err(StepError::ZeroDirection)
    );
    assert_eq!(
        Load::directional([0.0, 2.0, 0.0], f32::NAN),
        Err(StepError::NonFiniteLoad)
    );
    assert_eq!(
        Load::directional([0.0, -2.0, 0.0], 9.81)
            .unwrap()
            .acceleration,
        [0.0, -9.81, 0.0]
    );
    assert_eq!(
        scene.set_state(&[f32::NAN; 4], &[0.0; 4], &[0.0; 4]),
        Err(StepError::NonFiniteLoad)
    );
    assert_eq!(
        scene.set_state(&[0.0; 3], &[0.0; 4], &[0.0; 4]),
        Err(StepError::StateLength)
    );
    assert_eq!(snapshot(&scene), before);
    // The scene still works after every refusal, and reset returns it to rest.
    scene.step(1e-2, Load::NONE, &mut out).unwrap();
    assert!(out.iter().all(|x| x.is_finite()));
    scene.reset();
    assert!(
        scene
            .q()
            .iter()
            .chain(scene.velocities())
            .all(|&x| x == 0.0)
    );
}

/// Mode rows of a single "mode" that is the displacement field `field(x̄)` on the grid.
fn field_rows(
    sys: &runtime_support::System,
    field: impl Fn(Vector3<f64>) -> Vector3<f64>,
) -> Vec<f64> {
    sys.rest
        .iter()
        .flat_map(|x| {
            let u = field(Vector3::from(*x));
            [u.x, u.y, u.z]
        })
        .collect()
}

fn max_diff(a: &[[f32; 3]; 3], b: &Rotation3<f64>) -> f64 {
    let mut d = 0.0f64;
    for i in 0..3 {
        for j in 0..3 {
            d = d.max((f64::from(a[i][j]) - b[(i, j)]).abs());
        }
    }
    d
}

/// A linearised rotation field ũ = θ × x̄ has gradient exactly [θ]×, so every node's R is
/// exp([θ]×); a finite rotation field ũ = (R₀ − I) x̄ gives R ≈ R₀ (error ~φ³/6); at rest R = I.
#[test]
fn warping_rotation_follows_rotation_fields() {
    let sys = system([3, 3, 2], 1.0, 1e3, 6);
    let theta = Vector3::new(0.02, -0.03, 0.05);
    let rows = field_rows(&sys, |x| theta.cross(&x));
    let bytes = sys.asset_with_rows(&rows, &[1.0], &all(sys.nodes), UNDAMPED, true, true);
    let mut scene = Sim::new(&bytes);
    let eye = Rotation3::identity();
    for i in 0..sys.nodes {
        assert_eq!(max_diff(&scene.node_rotation(i).unwrap(), &eye), 0.0);
    }
    scene.set_state(&[1.0], &[0.0], &[0.0]).unwrap();
    let want = Rotation3::new(theta);
    for i in 0..sys.nodes {
        let d = max_diff(&scene.node_rotation(i).unwrap(), &want);
        assert!(d < 2e-6, "node {i}: {d:e}");
    }
    assert!(scene.node_rotation(sys.nodes).is_none());

    let r0 = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.05);
    let rows = field_rows(&sys, |x| r0 * x - x);
    let bytes = sys.asset_with_rows(&rows, &[1.0], &all(sys.nodes), UNDAMPED, true, true);
    let mut scene = Sim::new(&bytes);
    scene.set_state(&[1.0], &[0.0], &[0.0]).unwrap();
    for i in 0..sys.nodes {
        let d = max_diff(&scene.node_rotation(i).unwrap(), &r0);
        assert!(d < 1e-4, "node {i}: {d:e}");
    }
}

/// From rest every R_i = I, so the first step with warping is bit-identical to the step
/// without; the second (ũ ≠ 0) differs, so warping is really applied.
#[test]
fn warping_at_rest_changes_nothing() {
    let sys = system([3, 2, 2], 1.0, 1e4, 9);
    let n = sys.nodes;
    let r = 8;
    let damping = Damping::Rayleigh {
        alpha: 0.1,
        beta: 1e-4,
    };
    let plain = sys.asset(r, &all(n), damping.clone(), true, false);
    let warped = sys.asset(r, &all(n), damping, true, true);
    let mut a = Sim::new(&plain);
    let mut b = Sim::new(&warped);
    assert!(!a.uses_warping() && b.uses_warping());
    let forces: Vec<f32> = (0..3 * n)
        .map(|k| ((k * 7 % 11) as f32 - 5.0) * 100.0)
        .collect();
    let load = Load::uniform([0.0, -9.81, 0.0]).with_forces(&forces);
    let (mut oa, mut ob) = (vec![0.0f32; 3 * n], vec![0.0f32; 3 * n]);
    a.step(0.01, load, &mut oa).unwrap();
    b.step(0.01, load, &mut ob).unwrap();
    assert_eq!(oa, ob);
    assert_eq!(a.q(), b.q());
    // Uniform field alone goes through the O(r) path without warping and the per-node path
    // with it; from rest both are still identical.
    let mut c = Sim::new(&plain);
    let mut d = Sim::new(&warped);
    c.step(0.01, Load::uniform([1.0, -9.81, 0.0]), &mut oa)
        .unwrap();
    d.step(0.01, Load::uniform([1.0, -9.81, 0.0]), &mut ob)
        .unwrap();
    assert_eq!(oa, ob);
    a.step(0.01, load, &mut oa).unwrap();
    b.step(0.01, load, &mut ob).unwrap();
    assert_ne!(oa, ob);
}

/// The sign convention: in a state rotated by R (ũ = θ × x̄, so R_i = exp([θ]×) everywhere), a
/// warped scene pushed by R f₀ takes the same step as an unwarped one pushed by f₀ — the force
/// is un-rotated by R_iᵀ (K ũ = Rᵀ f), not rotated further.
#[test]
fn warping_unrotates_forces_by_the_node_rotation() {
    let sys = system([3, 2, 2], 1.0, 1e3, 10);
    let n = sys.nodes;
    let theta = Vector3::new(0.1, 0.2, -0.15);
    let mut rows = field_rows(&sys, |x| theta.cross(&x));
    // Interleave with a second, arbitrary mode so the step has two modes to update.
    let extra: Vec<f64> = (0..3 * n).map(|k| sys.phi[(k, 0)]).collect();
    rows = rows
        .iter()
        .zip(&extra)
        .flat_map(|(&a, &b)| [a, b])
        .collect();
    let plain = sys.asset_with_rows(&rows, &[1.0, 50.0], &all(n), UNDAMPED, true, false);
    let warped = sys.asset_with_rows(&rows, &[1.0, 50.0], &all(n), UNDAMPED, true, true);
    let mut a = Sim::new(&plain);
    let mut b = Sim::new(&warped);
    for s in [&mut a, &mut b] {
        s.set_state(&[1.0, 0.0], &[0.0, 0.0], &[0.0, 0.0]).unwrap();
    }
    let rot = Rotation3::new(theta);
    let f0: Vec<f32> = (0..3 * n).map(|k| ((k % 5) as f32 - 2.0) * 3.0).collect();
    let rotated: Vec<f32> = f0
        .chunks(3)
        .flat_map(|f| {
            let v = rot * Vector3::new(f64::from(f[0]), f64::from(f[1]), f64::from(f[2]));
            [v.x as f32, v.y as f32, v.z as f32]
        })
        .collect();
    let (mut oa, mut ob) = (vec![0.0f32; 3 * n], vec![0.0f32; 3 * n]);
    a.step(0.05, Load::forces(&f0), &mut oa).unwrap();
    b.step(0.05, Load::forces(&rotated), &mut ob).unwrap();
    for (x, y) in a.q().iter().zip(b.q()) {
        assert!(
            (x - y).abs() <= 1e-5 * (1.0 + x.abs()),
            "{:?} vs {:?}",
            a.q(),
            b.q()
        );
    }
    // And pushing the warped scene by f₀ itself gives a different step.
    let mut c = Sim::new(&warped);
    c.set_state(&[1.0, 0.0], &[0.0, 0.0], &[0.0, 0.0]).unwrap();
    c.step(0.05, Load::forces(&f0), &mut ob).unwrap();
    assert!((c.q()[1] - a.q()[1]).abs() > 1e-4 * a.q()[1].abs().max(1e-6));
}
