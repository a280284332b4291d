//! The runtime's step against the paper's runtime — a full-space linear Newmark step with a
//! pre-factorized sparse Cholesky — on the same mesh, in the same run, and against the
//! memory-bandwidth bound of the bytes the runtime step touches (`deepwarp bench`).
//!
//! Timings are medians over individually timed steps (spread as the 10th–90th percentile);
//! the asset's own step is timed once more over [`BenchOptions::tail_steps`] steps for its
//! 99th percentile, on the wall clock and on the thread's CPU clock. The machines are shared
//! and noisy: read the ratios, not the absolute times.

use crate::body::Body;
use crate::error::EvalError;
use crate::metrics::quantile;
use crate::storage::{instance, model_of};
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::solver::LinearNewmark;
use deepwarp_learn::asset::{ModalAsset, Provenance};
use deepwarp_runtime::{Load, Model, PhiPrecision};
use serde::Serialize;
use std::hint::black_box;
use std::time::Instant;

/// What one benchmark run times.
#[derive(Debug, Clone, Copy)]
pub struct BenchOptions {
    /// Steps timed for each method.
    pub steps: usize,
    /// Steps of the asset's own step timed for the tail (median, p99).
    pub tail_steps: usize,
    /// Time step (s).
    pub dt: f64,
}

/// Median and spread of individually timed steps, ns.
#[derive(Debug, Clone, Copy)]
pub struct StepStats {
    /// The median.
    pub median: f64,
    /// The 10th percentile.
    pub p10: f64,
    /// The 90th percentile.
    pub p90: f64,
    /// The 99th percentile.
    pub p99: f64,
}

fn stats(mut ns: Vec<f64>) -> StepStats {
    ns.sort_by(f64::total_cmp);
    let at = |q: f64| quantile(&ns, q);
    StepStats {
        median: at(0.5),
        p10: at(0.1),
        p90: at(0.9),
        p99: at(0.99),
    }
}

/// Best-of-5 copy bandwidth (bytes read + written per second) over a buffer of `bytes`.
fn copy_bandwidth(bytes: usize) -> f64 {
    let n = (bytes / 8).max(1024);
    let src: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut dst = vec![0.0f64; n];
    let reps = (64 * 1024 * 1024 / (8 * n)).clamp(1, 10_000);
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        for _ in 0..reps {
            dst.copy_from_slice(black_box(&src));
            black_box(&mut dst);
        }
        best = best.min(t.elapsed().as_secs_f64() / reps as f64);
    }
    (2 * 8 * n) as f64 / best
}

/// Median and spread of `steps` timed steps (after `warm` untimed ones) of a fresh instance
/// of `model` under `load`: `Model::step` if `corrected`, else `Model::step_linear`.
///
/// # Errors
/// [`EvalError`] when the runtime refuses the state or a step.
pub fn time_model(
    model: &Model<'_>,
    load: Load<'_>,
    corrected: bool,
    (steps, warm): (usize, usize),
    dt: f32,
) -> Result<StepStats, EvalError> {
    let mut words = instance(model)?;
    let mut state = words.state(model)?;
    let mut out = vec![0.0f32; model.output_len()];
    let mut ns = Vec::with_capacity(steps);
    for i in 0..warm + steps {
        let t = Instant::now();
        let r = if corrected {
            model.step(&mut state, dt, black_box(load), black_box(&mut out))
        } else {
            model.step_linear(&mut state, dt, black_box(load), black_box(&mut out))
        };
        r.map_err(EvalError::step("timed step"))?;
        if i >= warm {
            ns.push(t.elapsed().as_nanos() as f64);
        }
    }
    Ok(stats(ns))
}

/// Untimed steps before `steps` timed ones in a benchmark.
fn warm_up(steps: usize) -> usize {
    (steps / 10).max(5)
}

/// [`time_model`] of the model in `bytes` under gravity.
fn time_steps(
    bytes: &[u8],
    corrected: bool,
    steps: usize,
    dt: f32,
) -> Result<StepStats, EvalError> {
    let owned = model_of(bytes)?;
    time_model(
        &owned.model(),
        Load::uniform([0.0, -9.81, 0.0]),
        corrected,
        (steps, warm_up(steps)),
        dt,
    )
}

/// On-CPU time of the calling thread in ns (`CLOCK_THREAD_CPUTIME_ID`), if the OS reports it.
#[cfg(unix)]
#[allow(unsafe_code)]
fn cpu_ns() -> Option<f64> {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid, writable timespec for the duration of the call.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    (rc == 0).then_some(t.tv_sec as f64 * 1e9 + t.tv_nsec as f64)
}

#[cfg(not(unix))]
fn cpu_ns() -> Option<f64> {
    None
}

/// `Model::step` of a fresh instance under `load` over `steps` steps (after a warm-up), each
/// timed on the wall clock and, where the OS has one, on the thread's CPU clock.
fn time_tail(
    model: &Model<'_>,
    load: Load<'_>,
    steps: usize,
    dt: f32,
) -> Result<(StepStats, Option<StepStats>), EvalError> {
    let mut words = instance(model)?;
    let mut state = words.state(model)?;
    let mut out = vec![0.0f32; model.output_len()];
    let warm = warm_up(steps);
    let mut wall = Vec::with_capacity(steps);
    let mut cpu = Vec::with_capacity(steps);
    for i in 0..warm + steps {
        let c0 = cpu_ns();
        let t = Instant::now();
        model
            .step(&mut state, dt, black_box(load), black_box(&mut out))
            .map_err(EvalError::step("timed step"))?;
        let w = t.elapsed().as_nanos() as f64;
        let c1 = cpu_ns();
        if i >= warm {
            wall.push(w);
            if let (Some(a), Some(b)) = (c0, c1) {
                cpu.push(b - a);
            }
        }
    }
    let cpu = (cpu.len() == steps).then(|| stats(cpu));
    Ok((stats(wall), cpu))
}

/// The step kinds of one asset: the plain modal step, with stiffness warping, and with the
/// correction network. Each is timed on the asset's own arrays (variants re-encoded without
/// the parts a kind leaves out), so they differ only in what the step does.
/// `asset_step` is the asset's own `Model::step` under gravity, already timed by the caller.
fn step_kinds(
    bytes: &[u8],
    phi: PhiPrecision,
    asset_step: StepStats,
    steps: usize,
    dt: f32,
) -> Result<(StepUs, Option<f64>), EvalError> {
    let asset = ModalAsset::from_bytes(bytes)?;
    let mut plain = asset.clone();
    plain.net = None;
    plain.warping = false;
    let linear = time_steps(&plain.to_bytes_with(phi)?, false, steps, dt)?;
    let warped = if asset.stencil.is_some() {
        let mut w = plain.clone();
        w.warping = true;
        Some(time_steps(&w.to_bytes_with(phi)?, false, steps, dt)?)
    } else {
        None
    };
    let (corrected, per_node) = if asset.net.is_some() {
        let with = asset_step;
        let without = time_steps(bytes, false, steps, dt)?;
        let nodes = asset.output_nodes.len().max(1) as f64;
        (Some(with), Some((with.median - without.median) / nodes))
    } else {
        (None, None)
    };
    Ok((
        StepUs {
            linear: linear.median / 1e3,
            warped: warped.map(|s| s.median / 1e3),
            corrected: corrected.map(|s| s.median / 1e3),
        },
        per_node,
    ))
}

/// Median µs per step of each step kind (`null` for a kind the asset cannot run).
#[derive(Debug, Serialize)]
pub struct StepUs {
    /// The modal step alone (`Model::step_linear` without warping).
    pub linear: f64,
    /// With stiffness warping (needs the asset's stencil).
    pub warped: Option<f64>,
    /// The asset as built, with its correction network (`Model::step`).
    pub corrected: Option<f64>,
}

/// Times the asset in `bytes` (whose build `provenance` names the body it was built from):
/// every step kind on the runtime, the full-space linear Newmark step on the same mesh, the
/// bandwidth bound and the step's tail.
///
/// # Errors
/// [`EvalError`] when the asset, the body it names or a step is refused.
pub fn bench(
    bytes: &[u8],
    provenance: &Provenance,
    o: &BenchOptions,
) -> Result<BenchReport, EvalError> {
    let owned = model_of(bytes)?;
    let scene = owned.model();
    let model_bytes = bytes.len();
    let state_bytes = 4 * scene.state_len();
    let runtime_bytes = model_bytes + state_bytes;
    let corrected = scene.has_net();
    let (r, n_out, n_st) = (
        scene.mode_count(),
        scene.output_node_count(),
        scene.stored_node_count(),
    );
    let dt = o.dt as f32;
    let uniform = time_model(
        &scene,
        Load::uniform([0.0, -9.81, 0.0]),
        true,
        (o.steps, warm_up(o.steps)),
        dt,
    )?;
    let forces: Vec<f32> = (0..3 * n_st)
        .map(|i| if i % 3 == 1 { -1.0 } else { 0.0 })
        .collect();
    let per_node = time_model(
        &scene,
        Load::forces(&forces),
        true,
        (o.steps, warm_up(o.steps)),
        dt,
    )?;
    let (tail, tail_cpu) = time_tail(&scene, Load::uniform([0.0, -9.81, 0.0]), o.tail_steps, dt)?;

    let phi = scene.phi_precision();
    let (step_us, correction_ns_per_node) = step_kinds(bytes, phi, uniform, o.steps, dt)?;
    let step_us_linear_ns = step_us.linear * 1e3;

    // Bytes one uniform-field step reads and writes: the output nodes' Φ rows, the per-mode
    // arrays (λ, c, projection 3r, state q, q̇, q̈, force), and the output buffer.
    let entry_bytes = match phi {
        PhiPrecision::F32 => 4,
        _ => 2,
    };
    let rows_bytes = entry_bytes * 3 * n_out * r;
    let touched = rows_bytes + 4 * (r * 9) + 4 * 3 * n_out;
    let bw_working_set = copy_bandwidth(touched.max(4096));
    let bw_dram = copy_bandwidth(256 * 1024 * 1024);
    let bound_ns = touched as f64 / bw_working_set * 1e9;

    let model = Body::from_provenance(provenance).build(MaterialKind::Linear, true)?;
    let rayleigh = provenance.rayleigh;
    let mut full = LinearNewmark::new(&model, rayleigh[0], rayleigh[1], o.dt)
        .map_err(|e| EvalError::Invalid(format!("the full-space Newmark step: {e}")))?;
    let mut f = vec![0.0; model.free_dof_count()];
    for (k, &dof) in model.free_dofs().iter().enumerate() {
        if dof % 3 == 1 {
            f[k] = -9.81 * model.free_mass()[k];
        }
    }
    let full_steps = o.steps.min(200);
    let mut ns = Vec::with_capacity(full_steps);
    for i in 0..5 + full_steps {
        let t = Instant::now();
        full.step(black_box(&f));
        if i >= 5 {
            ns.push(t.elapsed().as_nanos() as f64);
        }
    }
    let full_stats = stats(ns);

    let result = BenchReport {
        modes: r,
        output_nodes: n_out,
        stored_nodes: n_st,
        mesh_nodes: model.mesh().node_count(),
        free_dofs: model.free_dof_count(),
        dt: o.dt,
        steps: o.steps,
        runtime_ns_median: uniform.median,
        runtime_ns_p10: uniform.p10,
        runtime_ns_p90: uniform.p90,
        runtime_forces_ns_median: per_node.median,
        runtime_forces_ns_p10: per_node.p10,
        runtime_forces_ns_p90: per_node.p90,
        full_space_ns_median: full_stats.median,
        full_space_ns_p10: full_stats.p10,
        full_space_ns_p90: full_stats.p90,
        full_space_steps: full_steps,
        speedup_vs_full_space: full_stats.median / uniform.median,
        speedup_forces_vs_full_space: full_stats.median / per_node.median,
        bytes_touched: touched,
        copy_bandwidth_bytes_per_s: bw_working_set,
        dram_copy_bandwidth_bytes_per_s: bw_dram,
        bandwidth_bound_ns: bound_ns,
        ratio_to_bandwidth_bound: uniform.median / bound_ns,
        runtime_bytes,
        model_bytes,
        state_bytes,
        corrected,
        step_us,
        correction_ns_per_node,
        bandwidth_bound_us: bound_ns / 1e3,
        linear_ratio_to_bandwidth_bound: step_us_linear_ns / bound_ns,
        tail_steps: o.tail_steps,
        step_median_us: tail.median / 1e3,
        step_p99_us: tail.p99 / 1e3,
        p99_over_median: tail.p99 / tail.median,
        step_cpu_median_us: tail_cpu.map(|s| s.median / 1e3),
        step_cpu_p99_us: tail_cpu.map(|s| s.p99 / 1e3),
        p99_over_median_cpu: tail_cpu.map(|s| s.p99 / s.median),
    };
    Ok(result)
}

/// What `deepwarp bench` reports (`--json`): times in ns per step unless the name says µs.
#[derive(Debug, Serialize)]
pub struct BenchReport {
    modes: usize,
    output_nodes: usize,
    stored_nodes: usize,
    mesh_nodes: usize,
    free_dofs: usize,
    dt: f64,
    steps: usize,
    runtime_ns_median: f64,
    runtime_ns_p10: f64,
    runtime_ns_p90: f64,
    runtime_forces_ns_median: f64,
    runtime_forces_ns_p10: f64,
    runtime_forces_ns_p90: f64,
    full_space_ns_median: f64,
    full_space_ns_p10: f64,
    full_space_ns_p90: f64,
    full_space_steps: usize,
    speedup_vs_full_space: f64,
    speedup_forces_vs_full_space: f64,
    bytes_touched: usize,
    copy_bandwidth_bytes_per_s: f64,
    dram_copy_bandwidth_bytes_per_s: f64,
    bandwidth_bound_ns: f64,
    ratio_to_bandwidth_bound: f64,
    /// Memory one instance needs: the model (the asset, read in place) plus one state.
    runtime_bytes: usize,
    /// The read-only model shared by every instance (the asset's bytes).
    model_bytes: usize,
    /// One instance's state.
    state_bytes: usize,
    corrected: bool,
    /// Median µs per step of each step kind.
    step_us: StepUs,
    /// The network's cost per output node: (`step` − `step_linear`) / N_o, ns.
    correction_ns_per_node: Option<f64>,
    /// The uniform-field step's memory-bandwidth bound, µs (`bandwidth_bound_ns` / 1000).
    bandwidth_bound_us: f64,
    /// The plain modal step (`step_us.linear`) over that bound: what the bound describes,
    /// for any asset (`ratio_to_bandwidth_bound` times the asset's own step).
    linear_ratio_to_bandwidth_bound: f64,
    /// Steps timed for the tail figures below (`--tail-steps`).
    tail_steps: usize,
    /// The asset's own step under uniform gravity over `tail_steps` steps: median, µs.
    step_median_us: f64,
    /// Its 99th percentile, µs.
    step_p99_us: f64,
    /// `step_p99_us` / `step_median_us`.
    p99_over_median: f64,
    /// The same steps on the thread's CPU clock (leaves out the time other processes hold
    /// the core, not their cache traffic): median, µs; `null` where the OS has no such clock.
    step_cpu_median_us: Option<f64>,
    /// Its 99th percentile, µs.
    step_cpu_p99_us: Option<f64>,
    /// `step_cpu_p99_us` / `step_cpu_median_us`.
    p99_over_median_cpu: Option<f64>,
}
