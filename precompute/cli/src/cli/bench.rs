//! `deepwarp bench`: the runtime's step against the paper's runtime — a full-space linear
//! Newmark step with a pre-factorized sparse Cholesky — on the same mesh, in the same run, and
//! against the memory-bandwidth bound of the bytes the runtime step touches.
//!
//! Timings are medians over individually timed steps (spread as the 10th–90th percentile).
//! The machines are shared and noisy: read the ratios, not the absolute times.

use super::common::{BodyArgs, RuntimeStorage, check_output, emit_json, quantile};
use anyhow::{Context, Result, bail};
use clap::Args;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::solver::LinearNewmark;
use deepwarp_learn::asset::{Provenance, ProvenanceError};
use deepwarp_runtime::{Load, Scene};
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
}

fn stats(mut ns: Vec<f64>) -> Stats {
    ns.sort_by(f64::total_cmp);
    let at = |q: f64| quantile(&ns, q);
    Stats {
        median: at(0.5),
        p10: at(0.1),
        p90: at(0.9),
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

pub fn run(a: BenchArgs) -> Result<()> {
    if a.steps < 10 {
        bail!("--steps must be at least 10");
    }
    if !(a.dt.is_finite() && a.dt > 0.0) {
        bail!("--dt must be positive and finite, got {}", a.dt);
    }
    if let Some(p) = &a.json {
        check_output(p)?;
    }
    let (bytes, mut storage) = RuntimeStorage::read(&a.asset)?;
    let provenance = Provenance::from_asset(&bytes).map_err(|e| match e {
        ProvenanceError::Missing => anyhow::anyhow!(
            "{}: {e} (rebuild it with `deepwarp build`)",
            a.asset.display()
        ),
        e => anyhow::anyhow!("{}: {e}", a.asset.display()),
    })?;
    let body = BodyArgs::from_provenance(&provenance);
    let rayleigh = provenance.rayleigh;

    let runtime_bytes = storage.bytes();
    let mut scene = storage
        .scene(&bytes)
        .with_context(|| format!("{}", a.asset.display()))?;
    let corrected = scene.has_net();
    let (r, n_out, n_st) = (
        scene.mode_count(),
        scene.output_node_count(),
        scene.stored_node_count(),
    );
    let mut out = vec![0.0f32; 3 * n_out];
    let dt = a.dt as f32;
    let g = Load::uniform([0.0, -9.81, 0.0]);
    let warm = (a.steps / 10).max(5);
    let mut time_runtime = |load: Load<'_>, scene: &mut Scene<'_>| -> Result<Stats> {
        scene.reset();
        let mut ns = Vec::with_capacity(a.steps);
        for i in 0..warm + a.steps {
            let t = Instant::now();
            scene
                .step(dt, load, black_box(&mut out))
                .map_err(|e| anyhow::anyhow!("runtime step: {e}"))?;
            if i >= warm {
                ns.push(t.elapsed().as_nanos() as f64);
            }
        }
        Ok(stats(ns))
    };
    let uniform = time_runtime(g, &mut scene)?;
    let forces: Vec<f32> = (0..3 * n_st)
        .map(|i| if i % 3 == 1 { -1.0 } else { 0.0 })
        .collect();
    let per_node = time_runtime(Load::forces(&forces), &mut scene)?;

    // Bytes one uniform-field step reads and writes: the output nodes' Φ rows, the per-mode
    // arrays (λ, c, projection 3r, state q, q̇, q̈, force), and the output buffer.
    let rows_bytes = 4 * 3 * n_out * r;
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
        corrected,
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
    runtime_bytes: usize,
    corrected: bool,
}
