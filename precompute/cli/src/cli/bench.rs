//! `deepwarp bench`: the runtime's step against the paper's runtime — a full-space linear
//! Newmark step with a pre-factorized sparse Cholesky — on the same mesh, in the same run, and
//! against the memory-bandwidth bound of the bytes the runtime step touches.
//!
//! Timings are medians over individually timed steps (spread as the 10th–90th percentile);
//! the asset's own step is timed once more over `--tail-steps` steps for its 99th percentile,
//! on the wall clock and on the thread's CPU clock.
//! The machines are shared and noisy: read the ratios, not the absolute times.

use super::common::{BodyArgs, check_output, emit_json, model_of, new_state, quantile};
use anyhow::{Context, Result, bail};
use clap::Args;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::solver::LinearNewmark;
use deepwarp_learn::asset::{ModalAsset, Provenance, ProvenanceError};
use deepwarp_runtime::{Load, Model, PhiPrecision};
use serde::Serialize;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The `.dwa` asset (from `deepwarp build`; its metadata names the mesh and anchors).
    #[arg(long)]
    pub asset: PathBuf,
    /// Steps timed for each method.
    #[arg(long, default_value_t = 1000)]
    pub steps: usize,
    /// Steps of the asset's own step (`Model::step`, uniform gravity) timed for the tail of
    /// the step time: its median, 99th percentile and their ratio (a step whose cost does not
    /// depend on the data keeps p99 / median near 1 on a quiet machine).
    #[arg(long, default_value_t = 10_000)]
    pub tail_steps: usize,
    /// Time step (s) for both methods.
    #[arg(long, default_value_t = 1.0 / 60.0)]
    pub dt: f64,
    /// Write the result as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy)]
struct Stats {
    median: f64,
    p10: f64,
    p90: f64,
    p99: f64,
}

fn stats(mut ns: Vec<f64>) -> Stats {
    ns.sort_by(f64::total_cmp);
    let at = |q: f64| quantile(&ns, q);
    Stats {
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

/// Median and spread of `steps` timed steps (after a warm-up) of the model in `bytes` under
/// gravity: `Model::step` if `corrected`, else `Model::step_linear`.
fn time_steps(bytes: &[u8], corrected: bool, steps: usize, dt: f32) -> Result<Stats> {
    let owned = model_of(bytes)?;
    time_model(
        &owned.model(),
        Load::uniform([0.0, -9.81, 0.0]),
        corrected,
        steps,
        dt,
    )
}

/// Median and spread of `steps` timed steps (after a warm-up) of a fresh instance of `model`
/// under `load`: `Model::step` if `corrected`, else `Model::step_linear`.
fn time_model(
    model: &Model<'_>,
    load: Load<'_>,
    corrected: bool,
    steps: usize,
    dt: f32,
) -> Result<Stats> {
    let mut instance = new_state(model)?;
    let mut state = instance.state();
    let mut out = vec![0.0f32; model.output_len()];
    let warm = (steps / 10).max(5);
    let mut ns = Vec::with_capacity(steps);
    for i in 0..warm + steps {
        let t = Instant::now();
        let r = if corrected {
            model.step(&mut state, dt, black_box(load), black_box(&mut out))
        } else {
            model.step_linear(&mut state, dt, black_box(load), black_box(&mut out))
        };
        r.map_err(|e| anyhow::anyhow!("runtime step: {e}"))?;
        if i >= warm {
            ns.push(t.elapsed().as_nanos() as f64);
        }
    }
    Ok(stats(ns))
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
) -> Result<(Stats, Option<Stats>)> {
    let mut instance = new_state(model)?;
    let mut state = instance.state();
    let mut out = vec![0.0f32; model.output_len()];
    let warm = (steps / 10).max(5);
    let mut wall = Vec::with_capacity(steps);
    let mut cpu = Vec::with_capacity(steps);
    for i in 0..warm + steps {
        let c0 = cpu_ns();
        let t = Instant::now();
        model
            .step(&mut state, dt, black_box(load), black_box(&mut out))
            .map_err(|e| anyhow::anyhow!("runtime step: {e}"))?;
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
    asset_step: Stats,
    steps: usize,
    dt: f32,
) -> Result<(StepUs, Option<f64>)> {
    let asset = ModalAsset::from_bytes(bytes).map_err(|e| anyhow::anyhow!("invalid asset: {e}"))?;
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
struct StepUs {
    /// The modal step alone (`Model::step_linear` without warping).
    linear: f64,
    /// With stiffness warping (needs the asset's stencil).
    warped: Option<f64>,
    /// The asset as built, with its correction network (`Model::step`).
    corrected: Option<f64>,
}

pub fn run(a: BenchArgs) -> Result<()> {
    if a.steps < 10 {
        bail!("--steps must be at least 10");
    }
    if a.tail_steps < 100 {
        bail!("--tail-steps must be at least 100 (the 99th percentile needs them)");
    }
    if !(a.dt.is_finite() && a.dt > 0.0) {
        bail!("--dt must be positive and finite, got {}", a.dt);
    }
    if let Some(p) = &a.json {
        check_output(p)?;
    }
    let bytes = std::fs::read(&a.asset).with_context(|| format!("{}", a.asset.display()))?;
    let provenance = Provenance::from_asset(&bytes).map_err(|e| match e {
        ProvenanceError::Missing => anyhow::anyhow!(
            "{}: {e} (rebuild it with `deepwarp build`)",
            a.asset.display()
        ),
        e => anyhow::anyhow!("{}: {e}", a.asset.display()),
    })?;
    let body = BodyArgs::from_provenance(&provenance);
    let rayleigh = provenance.rayleigh;

    let owned = model_of(&bytes).with_context(|| format!("{}", a.asset.display()))?;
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
    let dt = a.dt as f32;
    let uniform = time_model(&scene, Load::uniform([0.0, -9.81, 0.0]), true, a.steps, dt)?;
    let forces: Vec<f32> = (0..3 * n_st)
        .map(|i| if i % 3 == 1 { -1.0 } else { 0.0 })
        .collect();
    let per_node = time_model(&scene, Load::forces(&forces), true, a.steps, dt)?;
    let (tail, tail_cpu) = time_tail(&scene, Load::uniform([0.0, -9.81, 0.0]), a.tail_steps, dt)?;

    let phi = scene.phi_precision();
    let (step_us, correction_ns_per_node) = step_kinds(&bytes, phi, uniform, a.steps, dt)?;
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

    let model = body.build_with(MaterialKind::Linear, true)?;
    let mut full = LinearNewmark::new(&model, rayleigh[0], rayleigh[1], a.dt)?;
    let mut f = vec![0.0; model.free_dof_count()];
    for (k, &dof) in model.free_dofs().iter().enumerate() {
        if dof % 3 == 1 {
            f[k] = -9.81 * model.free_mass()[k];
        }
    }
    let full_steps = a.steps.min(200);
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
        dt: a.dt,
        steps: a.steps,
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
        tail_steps: a.tail_steps,
        step_median_us: tail.median / 1e3,
        step_p99_us: tail.p99 / 1e3,
        p99_over_median: tail.p99 / tail.median,
        step_cpu_median_us: tail_cpu.map(|s| s.median / 1e3),
        step_cpu_p99_us: tail_cpu.map(|s| s.p99 / 1e3),
        p99_over_median_cpu: tail_cpu.map(|s| s.p99 / s.median),
    };
    emit_json(a.json.as_deref(), &result)
}

/// What `deepwarp bench` reports (`--json`): times in ns per step.
#[derive(Debug, Serialize)]
struct BenchReport {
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
