//! `deepwarp eval --scene FILE [--json OUT] [--report DIR]`: one scene's trajectory with every
//! method, all in one run (issue 5; DESIGN.md step 12 and "Numbers the project reports about
//! itself").
//!
//! Methods (each stepped with the scene's dt, steps, Rayleigh damping and loads):
//! - `truth`: full nonlinear Newmark (β = ¼, γ = ½), Newton + Wolfe per step;
//! - `linear`: full linear Newmark, the effective matrix factorized once;
//! - per r in `modes`, on the no_std runtime itself: `linear_modal` (the modal step, no
//!   warping), `modal_warping` and `rotation_strain` (the paper's eq. 4 and eq. 5 baselines
//!   applied on the host to that same modal ũ), `warped_linear` (the runtime with stiffness
//!   warping, no network) and `deepwarp` with f32, i16 and i8 weights (warping + the
//!   network correction);
//! - `modal_warping` and `rotation_strain` also on the full linear ũ (modes = null).
//!
//! Errors over the whole trajectory and the output nodes: `relative_error` =
//! ‖U − U_truth‖ / ‖U_truth‖ stacking every step; `max_node_error` = the worst node at any
//! step over the bounding-box diagonal; `probe_error` = the same relative error of the probe's
//! mean displacement over time. Times: `ms_per_step` is the median wall time of one step of
//! that method (for a runtime method: the runtime's `step`; for a baseline: the step plus the
//! warp, including expanding ũ on every node), `speedup_vs_truth` the truth's median over it.

use super::common::{
    BodyArgs, RuntimeStorage, check_output, emit_json, mean_displacement, quantile, write_atomic,
};
use anyhow::{Context, Result, bail};
use clap::Args;
use deepwarp_eval::baselines::{RotationStrain, modal_warping};
use deepwarp_eval::plot::{Chart, Mark, Scale, Series};
use deepwarp_eval::scene::{LoadKind, Scene, SceneOutput};
use deepwarp_fem::fem::Model;
use deepwarp_fem::load::Load;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::mesh::{quality, vtu};
use deepwarp_fem::modal::{self, ModalOptions};
use deepwarp_fem::solver::{self, DynamicOptions, Integrator, LinearNewmark, NewtonOptions};
use deepwarp_learn::asset::{Damping, FullModalData, ModelModes};
use deepwarp_learn::features::FieldShape;
use deepwarp_learn::features::StaticNodeData;
use deepwarp_learn::net::{self, NetFile, WeightKind};
use deepwarp_learn::traindata::fields::unit_force;
use deepwarp_runtime::{Circular, Load as RuntimeLoad, Scene as Runtime};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The scene file (TOML; see `deepwarp_eval::scene` for the schema).
    #[arg(long)]
    pub scene: PathBuf,
    /// Write the result as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write report.md, error_vs_time.svg and trajectory.svg into this folder (created).
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Also write .vtu frames (every method's displacement as a point field) every K steps
    /// into the report folder's `frames/`.
    #[arg(long)]
    pub frames: Option<usize>,
    /// Evaluate only the first N steps of the scene (a quick look; the report says so).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Also fit one factor on the scene's Rayleigh coefficients so that DeepWarp's (f32, largest
    /// r) probe decay matches the truth's, and report that run as `deepwarp_damping_matched`
    /// (issue 5: linear damping dissipates differently from the nonlinear reference).
    #[arg(long)]
    pub calibrate_damping: bool,
    /// Also run the modal methods at the largest r — linear modal, both baselines and DeepWarp
    /// f32 — with the scene's Rayleigh coefficients times this factor, reported as
    /// `NAME_damping_scaled`: a factor fitted on another scene (`--calibrate-damping` there),
    /// checked on this one.
    #[arg(long)]
    pub damping_scale: Option<f64>,
}

/// One method's trajectory scored against the truth as it runs.
struct Score<'t> {
    truth: &'t [Vec<f64>],
    probe: &'t [usize],
    num: f64,
    worst: f64,
    probe_num: f64,
    non_finite: usize,
    probe_path: Vec<[f64; 3]>,
    times: Vec<f64>,
    frames: Vec<Vec<f64>>,
    frame_every: Option<usize>,
}

impl<'t> Score<'t> {
    fn new(truth: &'t [Vec<f64>], probe: &'t [usize], frame_every: Option<usize>) -> Self {
        Self {
            truth,
            probe,
            num: 0.0,
            worst: 0.0,
            probe_num: 0.0,
            non_finite: 0,
            probe_path: Vec::with_capacity(truth.len()),
            times: Vec::with_capacity(truth.len()),
            frames: Vec::new(),
            frame_every,
        }
    }

    /// Step n's output-node displacements (3 per output node) and its wall time.
    fn record(&mut self, n: usize, u: &[f64], seconds: f64) {
        let t = &self.truth[n];
        for (a, b) in u.chunks_exact(3).zip(t.chunks_exact(3)) {
            if !a.iter().all(|x| x.is_finite()) {
                self.non_finite += 1;
                continue;
            }
            let e2: f64 = (0..3).map(|k| (a[k] - b[k]).powi(2)).sum();
            self.num += e2;
            self.worst = self.worst.max(e2.sqrt());
        }
        let p = mean_displacement(u, self.probe);
        let pt = mean_displacement(t, self.probe);
        self.probe_num += (0..3).map(|k| (p[k] - pt[k]).powi(2)).sum::<f64>();
        self.probe_path.push(p);
        self.times.push(seconds);
        if self.frame_every.is_some_and(|k| (n + 1) % k == 0) {
            self.frames.push(u.to_vec());
        }
    }
}

fn median_ms(times: &[f64]) -> f64 {
    let mut t: Vec<f64> = times.iter().map(|s| s * 1e3).collect();
    t.sort_by(f64::total_cmp);
    quantile(&t, 0.5)
}

/// A finished method.
struct MethodResult {
    name: String,
    modes: Option<usize>,
    quant: Option<&'static str>,
    relative_error: f64,
    max_node_error: f64,
    probe_error: f64,
    ms_per_step: f64,
    non_finite: usize,
    probe_path: Vec<[f64; 3]>,
    frames: Vec<Vec<f64>>,
    /// The factor on the scene's Rayleigh coefficients this run used (1 unless calibrated).
    damping_scale: f64,
    /// The probe's logarithmic decrement per cycle (see [`log_decrement`]), filled in once
    /// every method has run.
    log_decrement: Option<f64>,
}

/// A circular field: unit axis, a point on the axis, magnitude.
type CircularField = ([f64; 3], [f64; 3], f64);

/// What every method shares: the scene, the models, the outputs and the per-step loads.
struct Setup {
    scene: Scene,
    steps: usize,
    lin: Model,
    truth_model: Model,
    data: StaticNodeData,
    outputs: Vec<usize>,
    probe: Vec<usize>,
    diagonal: f64,
    /// Full nodal force vector (3N) at the end of each step.
    forces: Vec<Vec<f64>>,
    /// The `nodes` loads' part of the nodal force at the end of each step (empty without any).
    node_forces: Vec<Vec<f64>>,
    /// The uniform (gravity) part of the load at the end of each step.
    gravity: Vec<[f64; 3]>,
    /// The circular field at the end of each step.
    circular: Vec<Option<CircularField>>,
    /// Whether any load is a `nodes` load (the runtime then takes per-node forces).
    has_node_loads: bool,
}

impl Setup {
    fn gather(&self, full: &[f64], out: &mut [f64]) {
        for (o, &i) in out.chunks_exact_mut(3).zip(&self.outputs) {
            o.copy_from_slice(&full[3 * i..3 * i + 3]);
        }
    }

    fn result(
        &self,
        name: &str,
        modes: Option<usize>,
        quant: Option<&'static str>,
        s: Score<'_>,
    ) -> MethodResult {
        let den: f64 = s.truth.iter().flatten().map(|x| x * x).sum();
        let pden: f64 = s
            .truth
            .iter()
            .map(|t| {
                mean_displacement(t, &self.probe)
                    .iter()
                    .map(|x| x * x)
                    .sum::<f64>()
            })
            .sum();
        let rel = |n: f64, d: f64| if d > 0.0 { (n / d).sqrt() } else { n.sqrt() };
        MethodResult {
            name: name.into(),
            modes,
            quant,
            relative_error: rel(s.num, den),
            max_node_error: s.worst / self.diagonal,
            probe_error: rel(s.probe_num, pden),
            ms_per_step: median_ms(&s.times),
            non_finite: s.non_finite,
            probe_path: s.probe_path,
            frames: s.frames,
            damping_scale: 1.0,
            log_decrement: None,
        }
    }
}

fn setup(a: &EvalArgs) -> Result<Setup> {
    let scene = Scene::read(&a.scene)?;
    let steps = match a.steps {
        Some(0) => bail!("--steps must be at least 1"),
        Some(n) => n.min(scene.steps),
        None => scene.steps,
    };
    if scene.material == MaterialKind::Linear && scene.net.is_some() {
        bail!(
            "{}: material = \"linear\" with a net: the network corrects toward a nonlinear law",
            scene.path.display()
        );
    }
    let body = BodyArgs {
        mesh: scene.mesh.clone(),
        young: scene.young,
        poisson: scene.poisson,
        density: scene.density,
        fix: scene.fix.clone(),
        fix_file: scene.fix_file.clone(),
    };
    let lin = body
        .build_with(MaterialKind::Linear, true)
        .with_context(|| format!("{}", scene.path.display()))?;
    let truth_model = body.build_with(scene.material, true)?;
    let data = StaticNodeData::from_fixed_dofs(lin.mesh(), lin.fixed_dofs())?;
    let outputs: Vec<usize> = match scene.output {
        SceneOutput::All => (0..lin.mesh().node_count()).collect(),
        SceneOutput::Surface => quality::boundary_nodes(lin.mesh()),
    };
    let nodes = lin.mesh().nodes();
    let probe: Vec<usize> = outputs
        .iter()
        .enumerate()
        .filter(|&(_, &i)| scene.probe.contains(nodes[i]))
        .map(|(k, _)| k)
        .collect();
    if probe.is_empty() {
        bail!(
            "{}: probe '{}' matches no output node",
            scene.path.display(),
            scene.probe_text
        );
    }
    let [lo, hi] = lin.mesh().bbox();
    let diagonal = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
    let has_node_loads = scene.loads.iter().any(|l| l.kind == LoadKind::Nodes);
    let circular_load = scene.loads.iter().find(|l| l.kind == LoadKind::Circular);
    if circular_load.is_some() && scene.output != SceneOutput::All {
        bail!(
            "{}: a circular load needs output = \"all\" (the runtime applies it to stored nodes)",
            scene.path.display()
        );
    }
    let centroid = data.anchor_centroid_mesh();
    // The circular field's unit nodal force (its axis and point do not change over time).
    let circular_unit = circular_load
        .and_then(|l| l.circular_at(0.0, centroid))
        .map(|(axis, point, _)| unit_force(&lin, &FieldShape::Circular { point, axis }));
    let mut forces = Vec::with_capacity(steps);
    let mut node_forces = Vec::with_capacity(steps);
    let mut gravity = Vec::with_capacity(steps);
    let mut circular = Vec::with_capacity(steps);
    for n in 0..steps {
        let t = (n + 1) as f64 * scene.dt;
        let mut f = vec![0.0; lin.dof_count()];
        let mut g = [0.0; 3];
        for l in scene.loads.iter().filter(|l| l.kind == LoadKind::Nodes) {
            if let Some(load) = l.at(t) {
                load.add_to(nodes, lin.lumped_mass(), 1.0, &mut f)
                    .with_context(|| format!("{}", scene.path.display()))?;
            }
        }
        if has_node_loads {
            node_forces.push(f.clone());
        }
        for l in scene.loads.iter().filter(|l| l.kind == LoadKind::Gravity) {
            let v = l.vector_at(t);
            for k in 0..3 {
                g[k] += v[k];
            }
        }
        Load::Gravity(g).add_to(nodes, lin.lumped_mass(), 1.0, &mut f)?;
        let c = circular_load.and_then(|l| l.circular_at(t, centroid));
        if let (Some((_, _, magnitude)), Some(unit)) = (c, &circular_unit) {
            for (fi, ui) in f.iter_mut().zip(unit) {
                *fi += magnitude * ui;
            }
        }
        forces.push(f);
        gravity.push(g);
        circular.push(c);
    }
    Ok(Setup {
        scene,
        steps,
        lin,
        truth_model,
        data,
        outputs,
        probe,
        diagonal,
        forces,
        node_forces,
        gravity,
        circular,
        has_node_loads,
    })
}

fn progress(len: usize, msg: &str) -> ProgressBar {
    let p = ProgressBar::new(len as u64).with_style(
        ProgressStyle::with_template("{msg:28} [{bar:30}] {pos}/{len} steps, eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    p.set_message(msg.to_string());
    p
}

/// The truth: full nonlinear Newmark. Returns the output-node trajectory, step times,
/// whether every step converged and the Newton iterations.
fn run_truth(s: &Setup) -> (Vec<Vec<f64>>, Vec<f64>, bool, usize) {
    let dt = s.scene.dt;
    let opts = DynamicOptions {
        dt,
        steps: s.steps,
        integrator: Integrator::Newmark,
        rayleigh: s.scene.rayleigh,
        newton: NewtonOptions::default(),
    };
    let bar = progress(s.steps, "truth (nonlinear Newmark)");
    let mut traj = Vec::with_capacity(s.steps);
    let mut times = Vec::with_capacity(s.steps);
    let mut last = Instant::now();
    // Every method starts at rest with no load at t = 0 (the runtime's and the linear
    // baseline's Newmark start, a_0 = 0); the load acts from the first step's end on.
    let load = |t: f64, f: &mut [f64]| {
        if t < 0.5 * dt {
            f.fill(0.0);
            return;
        }
        let n = ((t / dt).round() as usize).clamp(1, s.steps) - 1;
        f.copy_from_slice(&s.forces[n]);
    };
    let result = solver::simulate(&s.truth_model, &load, &opts, &mut |_, _, u| {
        times.push(last.elapsed().as_secs_f64());
        let mut out = vec![0.0; 3 * s.outputs.len()];
        s.gather(u, &mut out);
        traj.push(out);
        bar.inc(1);
        last = Instant::now();
    });
    bar.finish_and_clear();
    (traj, times, result.converged, result.newton_iterations)
}

/// The two geometric-warp baselines on one linear trajectory, each scored with its own cost
/// (the linear step's plus its warp's).
struct Baselines<'t> {
    rs: RotationStrain,
    mw: Score<'t>,
    rsw: Score<'t>,
    warped: Vec<f64>,
    out: Vec<f64>,
}

impl<'t> Baselines<'t> {
    fn new(
        s: &Setup,
        truth: &'t [Vec<f64>],
        probe: &'t [usize],
        frames: Option<usize>,
    ) -> Result<Self> {
        Ok(Self {
            rs: RotationStrain::new(&s.lin, &s.data.anchored)?,
            mw: Score::new(truth, probe, frames),
            rsw: Score::new(truth, probe, frames),
            warped: vec![0.0; s.lin.dof_count()],
            out: vec![0.0; 3 * s.outputs.len()],
        })
    }

    /// Step k: ũ on every node (`u_lin`), which cost `seconds` to produce.
    fn record(&mut self, s: &Setup, k: usize, u_lin: &[f64], seconds: f64) {
        let t0 = Instant::now();
        modal_warping(&s.data, u_lin, &mut self.warped);
        let w = t0.elapsed().as_secs_f64();
        s.gather(&self.warped, &mut self.out);
        self.mw.record(k, &self.out, seconds + w);
        let t0 = Instant::now();
        self.rs.apply(u_lin, &mut self.warped);
        let w = t0.elapsed().as_secs_f64();
        s.gather(&self.warped, &mut self.out);
        self.rsw.record(k, &self.out, seconds + w);
    }

    fn results(self, s: &Setup, modes: Option<usize>) -> [MethodResult; 2] {
        [
            s.result("modal_warping", modes, None, self.mw),
            s.result("rotation_strain", modes, None, self.rsw),
        ]
    }
}

/// Full linear Newmark, scored; `linear` plus the two baselines on its ũ.
fn run_linear(s: &Setup, truth: &[Vec<f64>], frames: Option<usize>) -> Result<Vec<MethodResult>> {
    let [alpha, beta] = s.scene.rayleigh;
    let mut nm = LinearNewmark::new(&s.lin, alpha, beta, s.scene.dt)
        .map_err(|e| anyhow::anyhow!("linear Newmark: {e}"))?;
    let mut baselines = Baselines::new(s, truth, &s.probe, frames)?;
    let mut lin = Score::new(truth, &s.probe, frames);
    let (mut free, mut full, mut out) = (
        vec![0.0; s.lin.free_dof_count()],
        vec![0.0; s.lin.dof_count()],
        vec![0.0; 3 * s.outputs.len()],
    );
    let bar = progress(truth.len(), "linear (full Newmark)");
    for (k, f) in s.forces.iter().take(truth.len()).enumerate() {
        s.lin.restrict(f, &mut free);
        let t0 = Instant::now();
        nm.step(&free);
        s.lin.extend(nm.displacement(), &mut full);
        let step = t0.elapsed().as_secs_f64();
        s.gather(&full, &mut out);
        lin.record(k, &out, step);
        baselines.record(s, k, &full, step);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let mut results = vec![s.result("linear", None, None, lin)];
    results.extend(baselines.results(s, None));
    Ok(results)
}

/// One step's runtime load: the uniform acceleration, with node loads the per-stored-node
/// forces, and the circular field.
struct RuntimeStepLoad {
    acceleration: [f32; 3],
    forces: Option<Vec<f32>>,
    circular: Option<Circular>,
}

/// Per-step runtime loads for one scene's stored nodes: the uniform part and, with node loads,
/// the per-stored-node forces of the node loads alone.
fn runtime_loads(s: &Setup, rt: &Runtime<'_>, steps: usize) -> Result<Vec<RuntimeStepLoad>> {
    let ids = rt.node_ids();
    let stored: std::collections::HashSet<usize> = ids.iter().map(|&i| i as usize).collect();
    let masses = s.lin.lumped_mass();
    let mut out = Vec::with_capacity(steps);
    for n in 0..steps {
        let g = s.gravity[n];
        let forces = if s.has_node_loads {
            let f = &s.node_forces[n];
            for i in 0..masses.len() {
                let moved = f[3 * i..3 * i + 3].iter().any(|x| *x != 0.0);
                if moved && !s.data.anchored[i] && !stored.contains(&i) {
                    bail!(
                        "a nodes load acts on node {i}, which this asset does not store (use output = \"all\")"
                    );
                }
            }
            let mut v = vec![0.0f32; 3 * ids.len()];
            for (slot, &i) in v.chunks_exact_mut(3).zip(ids) {
                let i = i as usize;
                for (k, x) in slot.iter_mut().enumerate() {
                    *x = f[3 * i + k] as f32;
                }
            }
            Some(v)
        } else {
            None
        };
        let circular = match s.circular[n] {
            Some((axis, point, magnitude)) => Some(
                Circular::new(
                    axis.map(|x| x as f32),
                    point.map(|x| x as f32),
                    magnitude as f32,
                )
                .map_err(|e| anyhow::anyhow!("circular load at step {n}: {e}"))?,
            ),
            None => None,
        };
        out.push(RuntimeStepLoad {
            acceleration: g.map(|x| x as f32),
            forces,
            circular,
        });
    }
    Ok(out)
}

/// Which variant of the runtime to step.
#[derive(Clone, Copy)]
enum Variant {
    /// Modal step, no warping; ũ scored as is and through both baselines.
    Linear,
    /// Stiffness warping, no network.
    Warped,
    /// Warping and the network with this weight kind.
    DeepWarp(WeightKind),
}

fn quant_name(k: WeightKind) -> &'static str {
    match k {
        WeightKind::F32 => "f32",
        WeightKind::I16 => "i16",
        WeightKind::I8 => "i8",
    }
}

#[allow(clippy::too_many_arguments)]
fn run_modal(
    s: &Setup,
    truth: &[Vec<f64>],
    full: &FullModalData<'_>,
    rows: &[f64],
    r: usize,
    variant: Variant,
    net_file: Option<&NetFile>,
    frames: Option<usize>,
    damping_scale: f64,
) -> Result<Vec<MethodResult>> {
    let [alpha, beta] = s.scene.rayleigh;
    let damping = Damping::Rayleigh {
        alpha: alpha * damping_scale,
        beta: beta * damping_scale,
    };
    let warping = !matches!(variant, Variant::Linear);
    let mut asset = full.asset_for(&s.outputs, damping, warping)?;
    if let (Variant::DeepWarp(kind), Some(file)) = (variant, net_file) {
        let file = net::requantize(file.clone(), kind)?;
        asset = asset.with_net(&s.data, s.scene.poisson, file.to_bytes()?)?;
    }
    let bytes = asset.to_bytes()?;
    let mut storage = RuntimeStorage::for_bytes(&bytes)?;
    let mut rt = storage.scene(&bytes)?;
    let loads = runtime_loads(s, &rt, truth.len())?;
    let label = match variant {
        Variant::Linear => format!("linear_modal r={r} (+ baselines)"),
        Variant::Warped => format!("warped_linear r={r}"),
        Variant::DeepWarp(k) => format!("deepwarp {} r={r}", quant_name(k)),
    };
    let bar = progress(truth.len(), &label);
    let n = s.lin.dof_count();
    let mut out32 = vec![0.0f32; 3 * rt.output_node_count()];
    let mut out = vec![0.0; out32.len()];
    let mut main = Score::new(truth, &s.probe, frames);
    let mut baselines = match variant {
        Variant::Linear => Some(Baselines::new(s, truth, &s.probe, frames)?),
        _ => None,
    };
    let mut u_all = vec![0.0; n];
    for (k, l) in loads.iter().enumerate() {
        let mut load = match &l.forces {
            Some(f) => RuntimeLoad::uniform(l.acceleration).with_forces(f),
            None => RuntimeLoad::uniform(l.acceleration),
        };
        if let Some(c) = l.circular {
            load = load.with_circular(c);
        }
        let t0 = Instant::now();
        match variant {
            Variant::Linear => rt.step_linear(s.scene.dt as f32, load, &mut out32),
            _ => rt.step(s.scene.dt as f32, load, &mut out32),
        }
        .map_err(|e| anyhow::anyhow!("runtime step {k}: {e}"))?;
        let step = t0.elapsed().as_secs_f64();
        for (o, &v) in out.iter_mut().zip(&out32) {
            *o = f64::from(v);
        }
        main.record(k, &out, step);
        if let Some(b) = baselines.as_mut() {
            // ũ on every node from the runtime's modal coordinates (what a host-side warp needs:
            // the gradient stencil reaches interior neighbours).
            let t0 = Instant::now();
            let q = rt.q();
            for (d, u) in u_all.iter_mut().enumerate() {
                let row = &rows[d * r..(d + 1) * r];
                *u = row.iter().zip(q).map(|(a, &b)| a * f64::from(b)).sum();
            }
            b.record(s, k, &u_all, step + t0.elapsed().as_secs_f64());
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(match variant {
        Variant::Linear => {
            let mut v = vec![s.result("linear_modal", Some(r), None, main)];
            v.extend(
                baselines
                    .map(|b| b.results(s, Some(r)))
                    .into_iter()
                    .flatten(),
            );
            v
        }
        Variant::Warped => vec![s.result("warped_linear", Some(r), None, main)],
        Variant::DeepWarp(kind) => {
            vec![s.result("deepwarp", Some(r), Some(quant_name(kind)), main)]
        }
    })
}

pub fn run(a: EvalArgs) -> Result<()> {
    let started = Instant::now();
    if let Some(p) = &a.json {
        check_output(p)?;
    }
    if let Some(d) = &a.report {
        check_output(&d.join("report.md")).or_else(|_| {
            // The report folder itself may be new; its parent must exist.
            check_output(d)
        })?;
    }
    if let Some(c) = a.damping_scale {
        if !(c.is_finite() && c > 0.0) {
            bail!("--damping-scale {c}: must be finite and > 0");
        }
    }
    if a.frames == Some(0) {
        bail!("--frames must be at least 1");
    }
    if a.frames.is_some() && a.report.is_none() {
        bail!("--frames needs --report DIR (frames go to DIR/frames)");
    }
    let s = setup(&a)?;
    let net_file = match &s.scene.net {
        Some(p) => Some(NetFile::read(p).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?),
        None => None,
    };
    let kinds: Vec<WeightKind> = s
        .scene
        .quant
        .iter()
        .map(|q| match q.as_str() {
            "i16" => WeightKind::I16,
            "i8" => WeightKind::I8,
            _ => WeightKind::F32,
        })
        .filter(|k| {
            net_file
                .as_ref()
                .is_some_and(|f| f.kind() == WeightKind::F32 || f.kind() == *k)
        })
        .collect();

    let (truth, truth_times, converged, newton) = run_truth(&s);
    let done = truth.len();
    let mut methods = Vec::new();
    let truth_score = {
        let mut sc = Score::new(&truth, &s.probe, a.frames);
        for (k, (u, t)) in truth.iter().zip(&truth_times).enumerate() {
            sc.record(k, u, *t);
        }
        s.result("truth", None, None, sc)
    };
    let truth_ms = truth_score.ms_per_step;
    let mut modal_seconds = None;
    // The probe's free decay is measured along the truth's dominant axis after the last load
    // change, the same way for every method.
    let decay = Decay::of_truth(&truth_score.probe_path, &s);
    methods.push(truth_score);
    if done > 0 {
        methods.extend(run_linear(&s, &truth, a.frames)?);
        if let Some(&r_max) = s.scene.modes.last() {
            let t = Instant::now();
            let bar = ProgressBar::new_spinner();
            bar.set_message(format!("{r_max} linear modes"));
            let modes = modal::compute(&s.lin, r_max, &ModalOptions::default())?;
            bar.finish_and_clear();
            modal_seconds = Some(t.elapsed().as_secs_f64());
            let all = ModelModes::new(&s.lin, &modes);
            for &r in &s.scene.modes {
                let buffers = all.truncated(r);
                let (full, rows) = (buffers.view(&s.lin, true), buffers.rows.as_slice());
                let mut variants = vec![Variant::Linear, Variant::Warped];
                variants.extend(kinds.iter().map(|&k| Variant::DeepWarp(k)));
                for v in variants {
                    methods.extend(run_modal(
                        &s,
                        &truth,
                        &full,
                        rows,
                        r,
                        v,
                        net_file.as_ref(),
                        a.frames,
                        1.0,
                    )?);
                }
                if let (Some(c), true) = (a.damping_scale, r == r_max) {
                    // The same factor on every modal method, so the comparison stays fair.
                    let mut variants = vec![Variant::Linear];
                    if net_file.is_some() {
                        variants.push(Variant::DeepWarp(WeightKind::F32));
                    }
                    for v in variants {
                        let runs =
                            run_modal(&s, &truth, &full, rows, r, v, net_file.as_ref(), None, c)?;
                        for mut m in runs {
                            m.name = format!("{}_damping_scaled", m.name);
                            m.damping_scale = c;
                            methods.push(m);
                        }
                    }
                }
                if a.calibrate_damping && r == r_max {
                    if let Some(m) =
                        calibrate_damping(&s, &truth, &full, rows, r, net_file.as_ref(), &decay)?
                    {
                        methods.push(m);
                    }
                }
            }
        }
    }
    for m in &mut methods {
        m.log_decrement = decay.of(&m.probe_path);
    }

    let entries: Vec<Value> = methods
        .iter()
        .map(|m| {
            json!({
                "name": m.name,
                "modes": m.modes,
                "quant": m.quant,
                "relative_error": m.relative_error,
                "max_node_error": m.max_node_error,
                "probe_error": m.probe_error,
                "ms_per_step": m.ms_per_step,
                "speedup_vs_truth": truth_ms / m.ms_per_step,
                "non_finite": m.non_finite,
                "probe_log_decrement": m.log_decrement,
                "damping_scale": m.damping_scale,
            })
        })
        .collect();
    let out = json!({
        "scene": s.scene.path,
        "name": s.scene.name,
        "material": s.scene.material.name(),
        "steps": s.steps,
        "steps_done": done,
        "dt": s.scene.dt,
        "nodes": s.lin.mesh().node_count(),
        "tets": s.lin.mesh().tet_count(),
        "output_nodes": s.outputs.len(),
        "truth_converged": converged && done == s.steps,
        "truth_newton_iterations": newton,
        "modal_seconds": modal_seconds,
        "methods": entries,
        "wall_seconds": started.elapsed().as_secs_f64(),
    });
    if let Some(dir) = &a.report {
        write_report(dir, &s, &methods, &out, a.frames, &decay)?;
    }
    emit_json(a.json.as_deref(), &out)?;
    if !(converged && done == s.steps) {
        bail!(
            "the nonlinear truth stopped after {done} of {} steps; errors cover those steps",
            s.steps
        );
    }
    Ok(())
}

/// Where the probe's free decay is measured: along the truth's dominant axis from the first
/// step after the last load change, the same way for every method.
struct Decay {
    axis: usize,
    start: usize,
    /// The truth's decrement (`None` when it cannot be measured).
    truth: Option<f64>,
}

impl Decay {
    fn of_truth(path: &[[f64; 3]], s: &Setup) -> Self {
        let (axis, start) = (dominant_axis(path), decay_start(s));
        Self {
            axis,
            start,
            truth: log_decrement(path, axis, start),
        }
    }

    /// A method's decrement, measured as the truth's is.
    fn of(&self, path: &[[f64; 3]]) -> Option<f64> {
        log_decrement(path, self.axis, self.start)
    }
}

/// The axis along which the truth's probe moves most.
fn dominant_axis(path: &[[f64; 3]]) -> usize {
    (0..3)
        .max_by(|&a, &b| {
            let range = |k: usize| {
                let v = path.iter().map(|p| p[k]);
                v.clone().fold(f64::NEG_INFINITY, f64::max) - v.fold(f64::INFINITY, f64::min)
            };
            range(a).total_cmp(&range(b))
        })
        .unwrap_or(1)
}

/// The first step after the last change of a load's shape (a release or the end of a ramp):
/// from there on the probe's motion decays freely about its final rest.
fn decay_start(s: &Setup) -> usize {
    use deepwarp_eval::scene::TimeShape;
    let t = s
        .scene
        .loads
        .iter()
        .filter(|l| matches!(l.time, TimeShape::StepOff | TimeShape::Ramp))
        .filter_map(|l| l.until)
        .fold(0.0, f64::max);
    (t / s.scene.dt).ceil() as usize
}

/// Logarithmic decrement per cycle of the probe's motion along `axis` from step `start` on:
/// turning points found with a hysteresis of 5 % of the motion's range (so higher-mode ripple
/// is not counted), swings a_k between successive turning points, and δ = −2 ln(a_last /
/// a_first) / (swings − 1) (two swings per cycle). `None` with fewer than three swings.
fn log_decrement(path: &[[f64; 3]], axis: usize, start: usize) -> Option<f64> {
    let p: Vec<f64> = path.iter().skip(start).map(|v| v[axis]).collect();
    let (lo, hi) = p
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let tol = 0.05 * (hi - lo);
    if tol.is_nan() || tol <= 0.0 {
        return None;
    }
    let mut turns = Vec::new();
    let (mut dir, mut cand) = (0i8, *p.first()?);
    for &x in &p[1..] {
        match dir {
            0 if x - cand > tol => (dir, cand) = (1, x),
            0 if cand - x > tol => (dir, cand) = (-1, x),
            0 => {}
            1 if x >= cand => cand = x,
            1 if cand - x > tol => {
                turns.push(cand);
                (dir, cand) = (-1, x);
            }
            -1 if x <= cand => cand = x,
            -1 if x - cand > tol => {
                turns.push(cand);
                (dir, cand) = (1, x);
            }
            _ => {}
        }
    }
    let swings: Vec<f64> = turns.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let (first, last) = (*swings.first()?, *swings.last()?);
    (swings.len() >= 3 && first > 0.0 && last > 0.0)
        .then(|| -2.0 * (last / first).ln() / (swings.len() - 1) as f64)
}

/// Fits one factor c on the Rayleigh coefficients so that DeepWarp's (f32, r modes) probe
/// decrement matches the truth's, both measured by `decay` (bisection on log c over
/// [1/8, 8], 16 runs), and returns that run as `deepwarp_damping_matched`. `None` when either
/// decrement cannot be measured.
fn calibrate_damping(
    s: &Setup,
    truth: &[Vec<f64>],
    full: &FullModalData<'_>,
    rows: &[f64],
    r: usize,
    net: Option<&NetFile>,
    decay: &Decay,
) -> Result<Option<MethodResult>> {
    let (Some(net), Some(target)) = (net, decay.truth) else {
        return Ok(None);
    };
    let run = |c: f64| -> Result<(MethodResult, Option<f64>)> {
        let mut m = run_modal(
            s,
            truth,
            full,
            rows,
            r,
            Variant::DeepWarp(WeightKind::F32),
            Some(net),
            None,
            c,
        )?
        .pop()
        .ok_or_else(|| anyhow::anyhow!("no DeepWarp run"))?;
        m.damping_scale = c;
        let d = decay.of(&m.probe_path);
        Ok((m, d))
    };
    let (mut lo, mut hi) = ((1.0f64 / 8.0).ln(), 8.0f64.ln());
    let mut best: Option<(f64, MethodResult)> = None;
    for _ in 0..16 {
        let mid = 0.5 * (lo + hi);
        let (m, d) = run(mid.exp())?;
        let Some(d) = d else { break };
        let gap = (d - target).abs();
        if best.as_ref().is_none_or(|(g, _)| gap < *g) {
            best = Some((gap, m));
        }
        if d < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(best.map(|(_, mut m)| {
        m.name = "deepwarp_damping_matched".into();
        m
    }))
}

fn fmt_r(m: &MethodResult) -> String {
    m.modes.map_or_else(|| "full".into(), |r| r.to_string())
}

fn label(m: &MethodResult) -> String {
    let mut l = m.name.clone();
    if let Some(r) = m.modes {
        let _ = write!(l, " r={r}");
    }
    if let Some(q) = m.quant {
        let _ = write!(l, " {q}");
    }
    l
}

fn write_report(
    dir: &Path,
    s: &Setup,
    methods: &[MethodResult],
    out: &Value,
    frames: Option<usize>,
    decay: &Decay,
) -> Result<()> {
    let (axis, start) = (decay.axis, decay.start);
    std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
    let truth_ms = methods[0].ms_per_step;
    let mut md = String::new();
    let _ = writeln!(md, "# {}\n", s.scene.name);
    if let Some(d) = &s.scene.description {
        let _ = writeln!(md, "{d}\n");
    }
    let _ = writeln!(
        md,
        "Scene `{}`: {} ({} nodes, {} tets, {} output nodes), {}, k = {}, ν = {}, ρ = {}, \
         Rayleigh {:?}, dt = {}, {} steps{}. Generated by `deepwarp eval --scene {} --report {}`.\n",
        s.scene.path.display(),
        s.scene.mesh.display(),
        s.lin.mesh().node_count(),
        s.lin.mesh().tet_count(),
        s.outputs.len(),
        s.scene.material.name(),
        s.scene.young,
        s.scene.poisson,
        s.scene.density,
        s.scene.rayleigh,
        s.scene.dt,
        s.steps,
        if s.steps < s.scene.steps {
            format!(" (of the scene's {}, --steps)", s.scene.steps)
        } else {
            String::new()
        },
        s.scene.path.display(),
        dir.display()
    );
    if out["truth_converged"] != json!(true) {
        let _ = writeln!(
            md,
            "**The truth did not converge on every step**: errors cover the {} steps it completed.\n",
            out["steps_done"]
        );
    }
    let _ = writeln!(
        md,
        "| method | r | weights | relative error | max node error / diagonal | probe error | ms per step | speed-up vs truth |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    for m in methods {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.0}× |",
            m.name,
            fmt_r(m),
            m.quant.unwrap_or("–"),
            m.relative_error,
            m.max_node_error,
            m.probe_error,
            m.ms_per_step,
            truth_ms / m.ms_per_step
        );
    }
    if let Some(d0) = methods[0].log_decrement {
        let _ = write!(
            md,
            "\nDissipation: the probe's logarithmic decrement per cycle (along {}, from step {start} on) is {d0:.4} for the truth",
            ["x", "y", "z"][axis]
        );
        let r_max = s.scene.modes.last().copied();
        for m in methods.iter().filter(|m| {
            (m.name == "linear" && m.modes.is_none())
                || (m.modes == r_max
                    && matches!(
                        m.name.as_str(),
                        "linear_modal"
                            | "deepwarp"
                            | "deepwarp_damping_matched"
                            | "deepwarp_damping_scaled"
                    )
                    && matches!(m.quant, None | Some("f32")))
        }) {
            if let Some(d) = m.log_decrement {
                let _ = write!(
                    md,
                    "; {} {d:.4} ({:+.1} %)",
                    label(m),
                    100.0 * (d / d0 - 1.0)
                );
                if m.damping_scale != 1.0 {
                    let _ = write!(
                        md,
                        " with the Rayleigh coefficients × {:.3}",
                        m.damping_scale
                    );
                }
            }
        }
        let _ = writeln!(md, ".");
    }
    let _ = writeln!(
        md,
        "\nErrors over the whole trajectory and all output nodes against `truth` (full nonlinear \
         Newmark); ms per step are medians over the run's steps on this machine, all measured in \
         the same run.\n\n![error against run time](error_vs_time.svg)\n\n![probe trajectory](trajectory.svg)"
    );
    write_atomic(&dir.join("report.md"), md.as_bytes())?;

    let pareto = Chart {
        title: format!("{}: error against run time", s.scene.name),
        x_label: "ms per step (median)".into(),
        y_label: "relative trajectory error".into(),
        x_scale: Scale::Log,
        y_scale: Scale::Log,
        series: methods
            .iter()
            .filter(|m| m.name != "truth")
            .map(|m| Series {
                label: label(m),
                points: vec![(m.ms_per_step, m.relative_error)],
                mark: Mark::Points,
            })
            .collect(),
    };
    write_atomic(&dir.join("error_vs_time.svg"), pareto.to_svg().as_bytes())?;

    // The probe's displacement along the truth's dominant direction, against time.
    let r_max = s.scene.modes.last().copied();
    let shown = |m: &MethodResult| {
        m.name == "truth"
            || (m.modes.is_none() && m.name == "linear")
            || (m.modes == r_max
                && m.modes.is_some()
                && matches!(m.quant, None | Some("f32"))
                && m.name != "warped_linear")
    };
    let traj = Chart {
        title: format!(
            "{}: probe displacement ({})",
            s.scene.name, s.scene.probe_text
        ),
        x_label: "time (s)".into(),
        y_label: format!("mean probe displacement, {}", ["x", "y", "z"][axis]),
        x_scale: Scale::Linear,
        y_scale: Scale::Linear,
        series: methods
            .iter()
            .filter(|m| shown(m))
            .map(|m| Series {
                label: label(m),
                points: m
                    .probe_path
                    .iter()
                    .enumerate()
                    .map(|(k, p)| ((k + 1) as f64 * s.scene.dt, p[axis]))
                    .collect(),
                mark: if m.name == "truth" {
                    Mark::ThickLine
                } else if m.name == "deepwarp" {
                    Mark::Line
                } else {
                    Mark::Dashed
                },
            })
            .collect(),
    };
    write_atomic(&dir.join("trajectory.svg"), traj.to_svg().as_bytes())?;

    if let Some(k) = frames {
        let fdir = dir.join("frames");
        std::fs::create_dir_all(&fdir)?;
        let n = s.lin.mesh().node_count();
        let count = methods[0].frames.len();
        for f in 0..count {
            let names: Vec<String> = methods
                .iter()
                .map(label)
                .map(|l| l.replace(' ', "_"))
                .collect();
            let fields: Vec<Vec<[f64; 3]>> = methods
                .iter()
                .map(|m| {
                    let mut v = vec![[0.0; 3]; n];
                    if let Some(u) = m.frames.get(f) {
                        for (c, &i) in u.chunks_exact(3).zip(&s.outputs) {
                            v[i] = [c[0], c[1], c[2]];
                        }
                    }
                    v
                })
                .collect();
            let refs: Vec<(&str, &[[f64; 3]])> = names
                .iter()
                .zip(&fields)
                .map(|(a, b)| (a.as_str(), b.as_slice()))
                .collect();
            vtu::write_fields(
                &fdir.join(format!("step_{:05}.vtu", (f + 1) * k)),
                s.lin.mesh(),
                &refs,
            )?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_decrement_of_a_damped_oscillation() {
        // x(t) = 1 + e^{−ζωt} cos(ω_d t): δ = 2π ζ / √(1 − ζ²) per cycle.
        let (zeta, omega, dt) = (0.03f64, 2.0f64, 0.01);
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let path: Vec<[f64; 3]> = (0..4000)
            .map(|k| {
                let t = k as f64 * dt;
                [0.0, 1.0 + (-zeta * omega * t).exp() * (wd * t).cos(), 0.0]
            })
            .collect();
        assert_eq!(dominant_axis(&path), 1);
        let d = log_decrement(&path, 1, 0).unwrap();
        let exact = 2.0 * std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt();
        assert!((d / exact - 1.0).abs() < 0.02, "{d} vs {exact}");
        // Undamped: zero; too short to swing three times: none.
        let flat: Vec<[f64; 3]> = (0..4000)
            .map(|k| [0.0, (wd * k as f64 * dt).cos(), 0.0])
            .collect();
        assert!(log_decrement(&flat, 1, 0).unwrap().abs() < 1e-3);
        assert_eq!(log_decrement(&path[..150], 1, 0), None);
    }
}
