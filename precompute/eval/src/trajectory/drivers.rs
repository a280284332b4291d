//! The methods' drivers: the nonlinear truth, full linear Newmark with the two geometric-warp
//! baselines on its ũ, and the no_std runtime itself (linear modal, warped linear, DeepWarp)
//! with the baselines on its modal ũ. Every driver starts at rest with no load at t = 0 and
//! applies step n's load at the step's end, as the runtime does.

use super::score::{MethodResult, Score};
use super::setup::Setup;
use crate::baselines::{RotationStrain, modal_warping};
use crate::corrections::Chosen;
use crate::error::{EvalError, invalid};
use crate::storage::{instance, model_of};
use deepwarp_fem::progress::Progress;
use deepwarp_fem::solver::{self, DynamicOptions, Integrator, LinearNewmark, NewtonOptions};
use deepwarp_learn::asset::{Damping, FullModalData};
use deepwarp_learn::net::{self, NetFile, WeightKind};
use deepwarp_runtime::{Circular, Load as RuntimeLoad, Model as Runtime, PhiPrecision};
use std::time::Instant;

/// The truth's output-node trajectory, step times, whether every step converged, and the
/// Newton iterations.
pub(crate) struct Truth {
    pub trajectory: Vec<Vec<f64>>,
    pub times: Vec<f64>,
    pub converged: bool,
    pub newton_iterations: usize,
}

/// The truth: full nonlinear Newmark.
pub(crate) fn run_truth(s: &Setup, progress: &dyn Progress) -> Truth {
    let dt = s.scene.dt;
    let opts = DynamicOptions {
        dt,
        steps: s.steps,
        integrator: Integrator::Newmark,
        rayleigh: s.scene.rayleigh,
        newton: NewtonOptions::default(),
    };
    progress.start("truth (nonlinear Newmark)", Some(s.steps as u64));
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
        progress.advance(1);
        last = Instant::now();
    });
    progress.finish();
    Truth {
        trajectory: traj,
        times,
        converged: result.converged,
        newton_iterations: result.newton_iterations,
    }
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
    ) -> Result<Self, EvalError> {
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
pub(crate) fn run_linear(
    s: &Setup,
    truth: &[Vec<f64>],
    frames: Option<usize>,
    progress: &dyn Progress,
) -> Result<Vec<MethodResult>, EvalError> {
    let [alpha, beta] = s.scene.rayleigh;
    let mut nm = LinearNewmark::new(&s.lin, alpha, beta, s.scene.dt)
        .map_err(|e| EvalError::Invalid(format!("linear Newmark: {e}")))?;
    let mut baselines = Baselines::new(s, truth, &s.probe, frames)?;
    let mut lin = Score::new(truth, &s.probe, frames);
    let (mut free, mut full, mut out) = (
        vec![0.0; s.lin.free_dof_count()],
        vec![0.0; s.lin.dof_count()],
        vec![0.0; 3 * s.outputs.len()],
    );
    progress.start("linear (full Newmark)", Some(truth.len() as u64));
    for (k, f) in s.forces.iter().take(truth.len()).enumerate() {
        s.lin.restrict(f, &mut free);
        let t0 = Instant::now();
        nm.step(&free);
        s.lin.extend(nm.displacement(), &mut full);
        let step = t0.elapsed().as_secs_f64();
        s.gather(&full, &mut out);
        lin.record(k, &out, step);
        baselines.record(s, k, &full, step);
        progress.advance(1);
    }
    progress.finish();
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
fn runtime_loads(
    s: &Setup,
    rt: &Runtime<'_>,
    steps: usize,
) -> Result<Vec<RuntimeStepLoad>, EvalError> {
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
                    invalid!(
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
                .map_err(EvalError::step(format!("circular load at step {n}")))?,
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
pub(crate) enum Variant {
    /// Modal step, no warping; ũ scored as is and through both baselines.
    Linear,
    /// Stiffness warping, no network.
    Warped,
    /// Warping and the network with this weight kind.
    DeepWarp(WeightKind),
}

pub(crate) fn quant_name(k: WeightKind) -> &'static str {
    match k {
        WeightKind::F32 => "f32",
        WeightKind::I16 => "i16",
        WeightKind::I8 => "i8",
    }
}

/// What a runtime run is built from: the r modes' full-space view and mode rows (3N × r,
/// row-major, which the baselines expand ũ from), and the scene's network.
#[derive(Clone, Copy)]
pub(crate) struct ModalRun<'a> {
    pub full: &'a FullModalData<'a>,
    pub rows: &'a [f64],
    pub r: usize,
    pub net: Option<&'a NetFile>,
    /// The i8 file the i8 runs embed as it is (else `net` is rounded to the nearest levels).
    pub net_i8: Option<&'a NetFile>,
    /// Storage of Φ in the asset.
    pub phi: PhiPrecision,
    /// The dynamics corrections a warped run steps with (a `Linear` run has none).
    pub corrections: &'a Chosen,
}

/// One runtime run of `variant` with the scene's Rayleigh coefficients times `damping_scale`.
pub(crate) fn run_modal(
    s: &Setup,
    truth: &[Vec<f64>],
    m: &ModalRun<'_>,
    variant: Variant,
    frames: Option<usize>,
    damping_scale: f64,
    progress: &dyn Progress,
) -> Result<Vec<MethodResult>, EvalError> {
    let (full, rows, r, net_file) = (m.full, m.rows, m.r, m.net);
    let [alpha, beta] = s.scene.rayleigh;
    let damping = Damping::Rayleigh {
        alpha: alpha * damping_scale,
        beta: beta * damping_scale,
    };
    let warping = !matches!(variant, Variant::Linear);
    let mut asset = full.asset_for(&s.outputs, damping, warping)?;
    let corrections = if warping {
        m.corrections.clone()
    } else {
        Chosen::none()
    };
    corrections.apply(&mut asset);
    if let (Variant::DeepWarp(kind), Some(file)) = (variant, net_file) {
        let file = match (kind, m.net_i8) {
            (WeightKind::I8, Some(fitted)) => fitted.clone(),
            _ => net::requantize(file.clone(), kind)?,
        };
        asset = asset.with_net(&s.data, s.scene.poisson, file.to_bytes()?)?;
    }
    let bytes = asset.to_bytes_with(m.phi)?;
    let owned = model_of(&bytes)?;
    let rt = owned.model();
    let mut state_words = instance(&rt)?;
    let mut state = state_words.state(&rt)?;
    let loads = runtime_loads(s, &rt, truth.len())?;
    let label = match variant {
        Variant::Linear => format!("linear_modal r={r} (+ baselines)"),
        Variant::Warped => format!("warped_linear r={r}"),
        Variant::DeepWarp(k) => format!("deepwarp {} r={r}", quant_name(k)),
    };
    progress.start(&label, Some(truth.len() as u64));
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
            Variant::Linear => rt.step_linear(&mut state, s.scene.dt as f32, load, &mut out32),
            _ => rt.step(&mut state, s.scene.dt as f32, load, &mut out32),
        }
        .map_err(EvalError::step(format!("runtime step {k}")))?;
        let step = t0.elapsed().as_secs_f64();
        for (o, &v) in out.iter_mut().zip(&out32) {
            *o = f64::from(v);
        }
        main.record(k, &out, step);
        if let Some(b) = baselines.as_mut() {
            // ũ on every node from the runtime's modal coordinates (what a host-side warp needs:
            // the gradient stencil reaches interior neighbours).
            let t0 = Instant::now();
            let q = state.q();
            for (d, u) in u_all.iter_mut().enumerate() {
                let row = &rows[d * r..(d + 1) * r];
                *u = row.iter().zip(q).map(|(a, &b)| a * f64::from(b)).sum();
            }
            b.record(s, k, &u_all, step + t0.elapsed().as_secs_f64());
        }
        progress.advance(1);
    }
    progress.finish();
    let phi = match m.phi {
        PhiPrecision::F16 => "f16",
        PhiPrecision::I16 => "i16",
        _ => "f32",
    };
    let mut results = match variant {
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
    };
    for x in &mut results {
        x.corrections = corrections.names();
        x.phi = Some(phi);
        if phi != "f32" {
            x.name = format!("{}_phi_{phi}", x.name);
        }
    }
    Ok(results)
}
