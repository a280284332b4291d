//! The runtime on real assets (mesh → linear FEM → modes → `.dwa`) against the host's
//! full-space linear Newmark (`solver::simulate`, linear material, Rayleigh C = αM + βK0):
//!
//! - with every mode kept the two trajectories agree to `f32` round-off;
//! - with r modes the trajectory error falls as r grows;
//! - zero load stays exactly at rest; undamped modal energy stays constant and damped energy
//!   never grows over 10⁶ steps, dt from 1e-5 s to 1 s, Young's modulus k = 1e9.
//!
//! The synthetic-Φ versions of these checks live in `runtime_dynamics.rs`; here the asset comes
//! through the whole host pipeline, so a wrong row layout, mass, projection or damping mapping
//! between `precompute` and the runtime shows up as a trajectory mismatch.

mod sim;

use deepwarp_fem::fem::Model;
use deepwarp_fem::material::{self, MaterialKind};
use deepwarp_fem::mesh::generate;
use deepwarp_fem::modal::{self, ModalOptions};
use deepwarp_fem::solver::{self, DynamicOptions, Integrator, NewtonOptions};
use deepwarp_learn::asset::{Damping, ModelModes};
use deepwarp_runtime::Load;
use sim::Sim;

const GRAVITY: [f64; 3] = [0.0, -9.81, 0.0];

/// A linear cantilever beam `size` with `cells`, clamped at x = 0.
fn beam(size: [f64; 3], cells: [usize; 3], young: f64, density: f64) -> Model {
    let mesh = generate::beam(size, cells);
    let fixed = mesh
        .nodes()
        .iter()
        .flat_map(|p| [p[0] <= 1e-9; 3])
        .collect();
    let law = material::make(MaterialKind::Linear, young, 0.3).expect("valid constants");
    Model::new(mesh, law, density, fixed).expect("valid model")
}

/// Mesh nodes of the free end face x = max.
fn tip_nodes(model: &Model) -> Vec<usize> {
    let x_max = model.mesh().bbox()[1][0];
    (0..model.mesh().node_count())
        .filter(|&i| model.mesh().nodes()[i][0] >= x_max - 1e-9)
        .collect()
}

/// The asset of the lowest `r` modes, every mesh node output (in mesh order), optionally with
/// the warping stencil.
fn asset(model: &Model, r: usize, alpha: f64, beta: f64, warping: bool) -> Vec<u8> {
    let opts = ModalOptions::default();
    let modes = modal::compute(model, r, &opts).expect("modes");
    let buffers = ModelModes::new(model, &modes);
    let full = buffers.view(model, warping);
    let outputs: Vec<usize> = (0..model.mesh().node_count()).collect();
    full.asset_for(&outputs, Damping::Rayleigh { alpha, beta }, warping)
        .expect("asset selection")
        .to_bytes()
        .expect("asset export")
}

/// Host full-space linear Newmark under gravity plus a total force `tip_force` shared by the
/// tip nodes, switched on just after t = 0 (so a₀ = 0, the runtime's start from rest).
/// Returns u (3N) after each step.
fn host_trajectory(
    model: &Model,
    tip_force: [f64; 3],
    rayleigh: [f64; 2],
    dt: f64,
    steps: usize,
) -> Vec<Vec<f64>> {
    let tip = tip_nodes(model);
    let masses = model.lumped_mass().to_vec();
    let load = |t: f64, f: &mut [f64]| {
        if t <= 0.0 {
            return;
        }
        for (i, m) in masses.iter().enumerate() {
            for a in 0..3 {
                f[3 * i + a] += m * GRAVITY[a];
            }
        }
        for &i in &tip {
            for a in 0..3 {
                f[3 * i + a] += tip_force[a] / tip.len() as f64;
            }
        }
    };
    let opts = DynamicOptions {
        dt,
        steps,
        integrator: Integrator::Newmark,
        rayleigh,
        newton: NewtonOptions {
            // Linear: one Newton iteration is the exact solve; this only bounds its round-off.
            rel_tol: 1e-10,
            max_iterations: 10,
            load_steps: 1,
        },
    };
    let mut traj = Vec::with_capacity(steps);
    let result = solver::simulate(model, &load, &opts, &mut |_, _, u| traj.push(u.to_vec()));
    assert!(result.converged, "host run failed: {:?}", result.failure);
    assert_eq!(traj.len(), steps);
    traj
}

/// The runtime's trajectory (u over all mesh nodes, 3N, f64) for the same load.
fn runtime_trajectory(
    bytes: &[u8],
    model: &Model,
    tip_force: [f64; 3],
    dt: f64,
    steps: usize,
) -> Vec<Vec<f64>> {
    let mut scene = Sim::new(bytes);
    let tip = tip_nodes(model);
    let mut forces = vec![0.0f32; 3 * scene.stored_node_count()];
    for (s, &id) in scene.node_ids().iter().enumerate() {
        if tip.contains(&(id as usize)) {
            for a in 0..3 {
                forces[3 * s + a] = (tip_force[a] / tip.len() as f64) as f32;
            }
        }
    }
    let g = GRAVITY.map(|x| x as f32);
    let mesh_of_output: Vec<usize> = scene
        .output_nodes()
        .iter()
        .map(|&s| scene.node_ids()[s as usize] as usize)
        .collect();
    let mut out = vec![0.0f32; 3 * scene.output_node_count()];
    let mut traj = Vec::with_capacity(steps);
    for _ in 0..steps {
        scene
            .step(dt as f32, Load::uniform(g).with_forces(&forces), &mut out)
            .expect("step");
        let mut u = vec![0.0; model.dof_count()];
        for (o, &i) in mesh_of_output.iter().enumerate() {
            for a in 0..3 {
                u[3 * i + a] = f64::from(out[3 * o + a]);
            }
        }
        traj.push(u);
    }
    traj
}

/// max over steps and DOFs of |u_rt − u_host|, over max over steps and DOFs of |u_host|.
fn relative_error(rt: &[Vec<f64>], host: &[Vec<f64>]) -> f64 {
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    for (a, b) in rt.iter().zip(host) {
        for (x, y) in a.iter().zip(b) {
            worst = worst.max((x - y).abs());
            scale = scale.max(y.abs());
        }
    }
    assert!(scale > 0.0, "the host trajectory must move");
    worst / scale
}

/// All 216 modes of a 4 × 1 × 1 beam (8 × 2 × 2 cells, 81 nodes, 216 free DOFs; dense
/// eigensolve): the runtime's trajectory under gravity plus a tip force equals the host's
/// full-space linear Newmark over 100 steps, damped and undamped, at a small and a large dt.
///
/// Measured max |Δu| / max |u| (2026-12): 4.3e-7 (α = 0.4, β = 2e-3, dt = 0.01), 3.2e-7
/// (undamped, dt = 0.01), 4.6e-7 (damped, dt = 0.2) — `f32` round-off of Φ, q and the output
/// (ε₃₂ ≈ 6e-8, times the sum over 216 modes). Asserted bound: 2e-5.
#[test]
fn all_modes_equal_host_full_space_newmark() {
    let model = beam([4.0, 1.0, 1.0], [8, 2, 2], 1e5, 1000.0);
    let r = model.free_dof_count();
    assert_eq!(r, 216);
    let tip_force = [0.0, -2e3, 500.0];
    for &(alpha, beta, dt) in &[(0.4, 2e-3, 0.01), (0.0, 0.0, 0.01), (0.4, 2e-3, 0.2)] {
        let bytes = asset(&model, r, alpha, beta, false);
        let rt = runtime_trajectory(&bytes, &model, tip_force, dt, 100);
        let host = host_trajectory(&model, tip_force, [alpha, beta], dt, 100);
        let err = relative_error(&rt, &host);
        eprintln!("all modes, α={alpha} β={beta} dt={dt}: max|Δu|/max|u| = {err:.2e}");
        assert!(
            err < 2e-5,
            "α={alpha} β={beta} dt={dt}: relative error {err:e}"
        );
    }
}

/// With r of the 324 modes of a 6 × 1 × 1 beam (12 × 2 × 2 cells, 117 nodes), the trajectory
/// error against the host's full-space Newmark (gravity + tip force, α = 0.5, β = 1e-3,
/// dt = 5 ms, 200 steps) falls as r grows. Measured max |Δu| / max |u| (2026-12):
///
/// | r | relative error |
/// |---|---|
/// | 1 | 6.5e-1 |
/// | 2 | 3.6e-1 |
/// | 5 | 8.2e-2 |
/// | 10 | 1.4e-2 |
/// | 20 | 5.9e-3 |
/// | 40 | 4.6e-3 |
/// | 80 | 3.5e-3 |
/// | 160 | 1.0e-3 |
///
/// The error is truncation, not round-off: the load excites every mode statically and the
/// missing modes' share of the static deflection is lost. Asserted: each r is no worse than
/// 1.05 × the previous (near-monotone: adding a mode can slightly change the dynamic
/// mismatch), the error over the whole table falls by at least 10×, and at r = 160 it is
/// below 1e-2.
#[test]
fn truncation_error_falls_as_modes_are_added() {
    let model = beam([6.0, 1.0, 1.0], [12, 2, 2], 1e5, 1000.0);
    assert_eq!(model.free_dof_count(), 324);
    let tip_force = [0.0, -2e3, 500.0];
    let (alpha, beta, dt, steps) = (0.5, 1e-3, 5e-3, 200);
    let host = host_trajectory(&model, tip_force, [alpha, beta], dt, steps);
    let counts = [1usize, 2, 5, 10, 20, 40, 80, 160];
    let mut errors = Vec::new();
    for &r in &counts {
        let bytes = asset(&model, r, alpha, beta, false);
        let rt = runtime_trajectory(&bytes, &model, tip_force, dt, steps);
        let err = relative_error(&rt, &host);
        eprintln!("| {r} | {err:.2e} |");
        errors.push(err);
    }
    for w in 1..errors.len() {
        assert!(
            errors[w] <= 1.05 * errors[w - 1],
            "r = {} error {:e} grew past r = {} error {:e}",
            counts[w],
            errors[w],
            counts[w - 1],
            errors[w - 1]
        );
    }
    let last = *errors.last().unwrap();
    assert!(errors[0] >= 10.0 * last, "{errors:?}");
    assert!(last < 1e-2, "r = 160: {last:e}");
}

/// A small stiff beam (1 × 0.2 × 0.2 m, 4 × 1 × 1 cells, 20 nodes, 48 free DOFs, k = 1e9,
/// ν = 0.3, ρ = 1: λ from ≈ 1e8 to ≈ 1e11, all 48 modes), for the long runs. One output node
/// keeps the step O(r).
fn stiff_scene_bytes(alpha: f64, beta: f64, warping: bool) -> (Model, Vec<u8>) {
    let model = beam([1.0, 0.2, 0.2], [4, 1, 1], 1e9, 1.0);
    let r = model.free_dof_count();
    let opts = ModalOptions::default();
    let modes = modal::compute(&model, r, &opts).expect("modes");
    let buffers = ModelModes::new(&model, &modes);
    let full = buffers.view(&model, warping);
    let tip = *tip_nodes(&model).last().unwrap();
    let bytes = full
        .asset_for(&[tip], Damping::Rayleigh { alpha, beta }, warping)
        .expect("asset")
        .to_bytes()
        .expect("bytes");
    (model, bytes)
}

/// Modal energy in f64 from the f32 state (the runtime's own `modal_energy` sums in f32).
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

/// Zero load from rest stays exactly (bit-for-bit) at rest, with and without warping, for dt
/// from 1e-5 s to 1 s, on the k = 1e9 beam.
#[test]
fn zero_load_stays_exactly_at_rest_on_a_real_asset() {
    for warping in [false, true] {
        let (_, bytes) = stiff_scene_bytes(0.3, 1e-6, warping);
        let mut scene = Sim::new(&bytes);
        assert_eq!(scene.uses_warping(), warping);
        let zeros = vec![0.0f32; 3 * scene.stored_node_count()];
        let mut out = vec![1.0f32; 3];
        for k in 0..100_000 {
            let dt = [1e-5f32, 1e-3, 0.1, 1.0][k % 4];
            let load = if k % 2 == 0 {
                Load::NONE
            } else {
                Load::forces(&zeros)
            };
            scene.step(dt, load, &mut out).unwrap();
        }
        assert!(
            scene
                .q()
                .iter()
                .chain(scene.velocities())
                .chain(scene.accelerations())
                .all(|&x| x == 0.0)
        );
        assert_eq!(out, [0.0; 3]);
        assert_eq!(scene.modal_energy(), 0.0);
    }
}

/// Pushes the k = 1e9 beam with gravity and a tip force for 20 steps of `dt`, releases it, runs
/// `steps` free steps; returns (E after release, max |E/E₀ − 1|, largest one-step growth / E₀,
/// E at the end / E₀).
fn free_vibration(alpha: f64, beta: f64, dt: f32, steps: usize) -> (f64, f64, f64, f64) {
    let (model, bytes) = stiff_scene_bytes(alpha, beta, false);
    let mut scene = Sim::new(&bytes);
    assert_eq!(scene.mode_count(), 48);
    let lambda = scene.eigenvalues();
    assert!(
        lambda[0] > 1e7 && lambda[47] > 1e10,
        "{} .. {}",
        lambda[0],
        lambda[47]
    );
    let mut forces = vec![0.0f32; 3 * scene.stored_node_count()];
    forces[1] = -1e6;
    forces[2] = 3e5;
    let mut out = vec![0.0f32; 3];
    let g = GRAVITY.map(|x| x as f32);
    for _ in 0..20 {
        scene
            .step(dt, Load::uniform(g).with_forces(&forces), &mut out)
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
    drop(model);
    (e0, dev, growth, prev / e0)
}

/// Undamped, 10⁶ free steps on the k = 1e9 beam for each dt: the modal energy stays constant.
/// Measured max |E/E₀ − 1| over the 10⁶ steps (2026-12): 3.8e-5 (dt = 1e-5), 2.4e-5 (1e-3),
/// 4.9e-5 (0.1), 1.8e-5 (1 s) — the random walk of the `f32` state's rounding (≈ ε₃₂ √n).
/// Asserted: < 1e-4.
#[test]
fn undamped_energy_is_constant_over_a_million_steps_on_a_real_asset() {
    for &dt in &[1e-5f32, 1e-3, 0.1, 1.0] {
        let (e0, dev, _, _) = free_vibration(0.0, 0.0, dt, 1_000_000);
        eprintln!("undamped dt={dt}: E0 = {e0:.3e}, max |E/E0 - 1| over 1e6 steps = {dev:.2e}");
        assert!(e0 > 0.0);
        assert!(dev < 1e-4, "dt={dt}: relative energy deviation {dev:e}");
    }
}

/// Rayleigh-damped (α = 0.5, β = 1e-9), 10⁶ free steps for each dt: the energy never grows
/// from one step to the next beyond the rounding of the stored `f32` state (q and q̇ are
/// rounded every step, so E carries a relative noise of a few ε₃₂ ≈ 6e-8; bound 8 ε₃₂ of
/// E₀), and it is lower at the end. Measured largest one-step growth (2026-12): 2.5e-8
/// (dt = 1e-5), 0 (1e-3), 8.8e-8 (0.1), 2.5e-7 (1 s, where the stiff modes flip sign every
/// step and E is a sum of 48 rounded squares).
///
/// E_end/E₀ was 1.4e-3, 3.6e-4, 0.84 and 0.98: at dt = 0.1 and 1 s every mode has hω ≫ 1
/// (ω ≥ 1e4 rad/s), where average acceleration damps a mode by only |z|² ≈ 1 − 4c/(hλ) per
/// step (4c/(hλ) ≈ 2e-7 for the lowest mode at h = 0.1), so 10⁶ steps remove little energy.
/// That is the integrator's known behaviour far beyond its resolved band, not a runtime bug;
/// the exact-arithmetic guarantee (never grows) is what is checked.
#[test]
fn damped_energy_never_grows_over_a_million_steps_on_a_real_asset() {
    let bound = 8.0 * f64::from(f32::EPSILON);
    for &dt in &[1e-5f32, 1e-3, 0.1, 1.0] {
        let (e0, _, growth, end) = free_vibration(0.5, 1e-9, dt, 1_000_000);
        eprintln!(
            "damped dt={dt}: E0 = {e0:.3e}, largest one-step growth = {growth:.2e} of E0, E_end/E0 = {end:.2e}"
        );
        assert!(e0 > 0.0);
        assert!(growth <= bound, "dt={dt}: energy grew by {growth:e} of E0");
        assert!(end < 1.0, "dt={dt}: E_end/E0 = {end:e}, no decay");
    }
}
