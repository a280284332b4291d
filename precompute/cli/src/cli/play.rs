//! `deepwarp play`: steps an asset with the **runtime crate** (not the host solver), exactly as
//! an engine would: caller-owned storage sized from the asset header, one `Model::step` per
//! frame, ũ of the output nodes into a caller buffer — or, for an asset built with `--net`,
//! the corrected u = ũ + δu (JSON `"corrected": true`).

use super::common::{check_output, emit_json, quantile, read_model, write_atomic};
use super::instances::Instances;
use super::render;
use anyhow::{Context, Result, bail};
use clap::Args;
use deepwarp_fem::load::Load as HostLoad;
use deepwarp_fem::region::Region;
use deepwarp_runtime::Model;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Args)]
pub struct PlayArgs {
    /// The `.dwa` asset (from `deepwarp build`).
    #[arg(long)]
    pub asset: PathBuf,
    /// Load, constant in time: gravity:GX,GY,GZ or nodes:REGION:FX,FY,FZ (a total force shared
    /// by the asset's stored nodes in REGION). Repeatable; loads add up.
    #[arg(long, required = true, allow_hyphen_values = true)]
    pub load: Vec<String>,
    /// Time step (s).
    #[arg(long, allow_negative_numbers = true)]
    pub dt: f64,
    /// Number of steps.
    #[arg(long)]
    pub steps: usize,
    /// Region (over the output nodes' rest positions) whose mean displacement is traced.
    #[arg(long)]
    pub probe: Option<String>,
    /// Folder for one point-cloud .vtu frame per step (output nodes, displacement as point
    /// data); created if missing.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the deformed render mesh of the last step as a Wavefront OBJ file (`v` lines
    /// x̄_v + Σ w u, then the triangles as 1-based `f` lines); needs an asset built with
    /// --render-mesh. With --instances, instance 0's.
    #[arg(long, value_name = "FILE.obj")]
    pub out_obj: Option<PathBuf>,
    /// Write the result as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Bodies stepped from the one model, each with its own state: instance k of K under the
    /// loads scaled by 1 − k/(2K) (instance 0 as given). The probe trajectory and the .vtu
    /// frames are instance 0's; `nan_count` and `max_displacement` cover every instance.
    #[arg(long, default_value_t = 1)]
    pub instances: usize,
}

/// The runtime load for host load specs: a uniform field and/or forces on stored nodes.
pub fn runtime_forces(
    loads: &[HostLoad],
    scene: &Model<'_>,
) -> Result<([f32; 3], Option<Vec<f32>>)> {
    let mut g = [0.0f32; 3];
    let mut forces: Option<Vec<f32>> = None;
    for l in loads {
        match l {
            HostLoad::Gravity(v) => {
                for k in 0..3 {
                    g[k] += v[k] as f32;
                }
            }
            HostLoad::Nodes { region, force } => {
                let sel: Vec<usize> = (0..scene.stored_node_count())
                    .filter(|&i| region.contains(rest_of(scene, i)))
                    .collect();
                if sel.is_empty() {
                    bail!("load region '{region}' matches no node stored in the asset");
                }
                let f = forces.get_or_insert_with(|| vec![0.0; 3 * scene.stored_node_count()]);
                for &i in &sel {
                    for k in 0..3 {
                        f[3 * i + k] += (force[k] / sel.len() as f64) as f32;
                    }
                }
            }
        }
    }
    Ok((g, forces))
}

/// Rest position of stored node `i` (in range: callers iterate the scene's own indices).
fn rest_of(scene: &Model<'_>, i: usize) -> [f64; 3] {
    let rest = scene.rest_positions();
    [
        f64::from(rest[3 * i]),
        f64::from(rest[3 * i + 1]),
        f64::from(rest[3 * i + 2]),
    ]
}

/// Output-node indices whose rest positions lie in `region`.
pub fn probe_outputs(region: &Region, scene: &Model<'_>) -> Vec<usize> {
    scene
        .output_nodes()
        .iter()
        .enumerate()
        .filter(|(_, s)| region.contains(rest_of(scene, **s as usize)))
        .map(|(o, _)| o)
        .collect()
}

fn frame_vtu(scene: &Model<'_>, u: &[f32]) -> String {
    let rest = scene.rest_positions();
    let n = scene.output_node_count();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n      <PointData Vectors=\"displacement\">\n        <DataArray type=\"Float32\" Name=\"displacement\" NumberOfComponents=\"3\" format=\"ascii\">"
    );
    for c in u.chunks_exact(3) {
        let _ = writeln!(s, "          {:?} {:?} {:?}", c[0], c[1], c[2]);
    }
    let _ = writeln!(
        s,
        "        </DataArray>\n      </PointData>\n      <Points>\n        <DataArray type=\"Float32\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">"
    );
    for &o in scene.output_nodes() {
        let i = o as usize;
        let _ = writeln!(
            s,
            "          {:?} {:?} {:?}",
            rest[3 * i],
            rest[3 * i + 1],
            rest[3 * i + 2]
        );
    }
    let _ = writeln!(
        s,
        "        </DataArray>\n      </Points>\n      <Cells>\n        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
    );
    for i in 0..n {
        let _ = writeln!(s, "          {i}");
    }
    let _ = writeln!(
        s,
        "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
    );
    for i in 1..=n {
        let _ = writeln!(s, "          {i}");
    }
    let _ = writeln!(
        s,
        "        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">"
    );
    for _ in 0..n {
        let _ = writeln!(s, "          1");
    }
    let _ = writeln!(
        s,
        "        </DataArray>\n      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>"
    );
    s
}

pub fn run(a: PlayArgs) -> Result<()> {
    let loads: Vec<HostLoad> = a.load.iter().map(|s| s.parse()).collect::<Result<_, _>>()?;
    let probe: Option<Region> = a.probe.as_deref().map(str::parse).transpose()?;
    if !(a.dt.is_finite() && a.dt > 0.0) {
        bail!("--dt must be positive and finite, got {}", a.dt);
    }
    if a.steps == 0 {
        bail!("--steps must be at least 1");
    }
    if a.instances == 0 {
        bail!("--instances must be at least 1");
    }
    if let Some(p) = &a.json {
        check_output(p)?;
    }
    if let Some(p) = &a.out_obj {
        check_output(p)?;
    }
    let owned = read_model(&a.asset)?;
    let scene = owned.model();
    if a.out_obj.is_some() {
        render::check_out_obj(&a.asset, &scene)?;
    }
    let (g, forces) = runtime_forces(&loads, &scene)?;
    let probe_nodes = match &probe {
        Some(r) => {
            let sel = probe_outputs(r, &scene);
            if sel.is_empty() {
                bail!("--probe region '{r}' matches no output node of the asset");
            }
            Some(sel)
        }
        None => None,
    };
    let mut bodies = Instances::new(&scene, a.instances, g, forces.as_deref())?;
    let mut frames: Vec<String> = Vec::new();
    let mut times = Vec::with_capacity(a.steps);
    let mut frame_times = Vec::with_capacity(a.steps);
    let mut trajectory = Vec::new();
    let (mut max_disp, mut nan_count) = (0.0f64, 0usize);
    let dt = a.dt as f32;
    for step in 0..a.steps {
        let t0 = Instant::now();
        bodies.step_all(&scene, dt, step)?;
        let frame_ns = t0.elapsed().as_nanos() as f64;
        frame_times.push(frame_ns);
        times.push(frame_ns / bodies.len() as f64);
        for u in bodies.outputs() {
            nan_count += u.iter().filter(|v| !v.is_finite()).count();
            for c in u.chunks_exact(3) {
                let m = f64::from(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
                if m.is_finite() {
                    max_disp = max_disp.max(m);
                }
            }
        }
        let u = bodies.output(0);
        if let Some(nodes) = &probe_nodes {
            let mut m = [0.0f64; 3];
            for &o in nodes {
                for k in 0..3 {
                    m[k] += f64::from(u[3 * o + k]) / nodes.len() as f64;
                }
            }
            trajectory.push([(step + 1) as f64 * a.dt, m[0], m[1], m[2]]);
        }
        if a.out.is_some() {
            frames.push(frame_vtu(&scene, u));
        }
    }
    times.sort_by(f64::total_cmp);
    frame_times.sort_by(f64::total_cmp);
    let median = quantile(&times, 0.5);
    let model_bytes = std::fs::metadata(&a.asset)
        .with_context(|| format!("{}", a.asset.display()))?
        .len() as usize;
    let state_bytes_per_instance = 4 * scene.state_len();
    let out = PlayReport {
        steps: a.steps,
        dt: a.dt,
        modes: scene.mode_count(),
        output_nodes: scene.output_node_count(),
        warping: scene.uses_warping(),
        corrected: scene.has_net(),
        probe_trajectory: trajectory,
        max_displacement: max_disp,
        nan_count,
        ns_per_step_median: median,
        instances: a.instances,
        model_bytes,
        state_bytes_per_instance,
        step_us_per_instance: median / 1e3,
        frame_us_median: quantile(&frame_times, 0.5) / 1e3,
    };
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
        for (i, f) in frames.iter().enumerate() {
            write_atomic(&dir.join(format!("frame_{:05}.vtu", i + 1)), f.as_bytes())?;
        }
    }
    if let Some(path) = &a.out_obj {
        render::write_deformed(path, &scene, bodies.output(0))?;
    }
    if a.instances > 1 {
        eprintln!(
            "{} instances of one model: {} model bytes shared, {} state bytes each, {:.2} µs per instance step (median), {:.2} µs per frame",
            a.instances,
            out.model_bytes,
            out.state_bytes_per_instance,
            out.step_us_per_instance,
            out.frame_us_median
        );
    }
    emit_json(a.json.as_deref(), &out)
}

/// What `deepwarp play` reports (`--json`).
#[derive(Debug, Serialize)]
struct PlayReport {
    steps: usize,
    dt: f64,
    modes: usize,
    output_nodes: usize,
    warping: bool,
    corrected: bool,
    probe_trajectory: Vec<[f64; 4]>,
    max_displacement: f64,
    nan_count: usize,
    /// Median over the steps of the frame time divided by K, ns (one instance: its step).
    ns_per_step_median: f64,
    /// K: the bodies stepped from the one model.
    instances: usize,
    /// The read-only model every instance shares: the asset's bytes.
    model_bytes: usize,
    /// One instance's state, bytes.
    state_bytes_per_instance: usize,
    /// `ns_per_step_median` in µs: the step time per instance.
    step_us_per_instance: f64,
    /// Median time to step all K instances once, µs.
    frame_us_median: f64,
}
