//! One scene's trajectory with every method, all in one run (ARCHITECTURE.md step 12 and "Numbers
//! the project reports about itself"); what `deepwarp eval` runs.
//!
//! Methods (each stepped with the scene's dt, steps, Rayleigh damping and loads):
//! - `truth`: full nonlinear Newmark (β = ¼, γ = ½), Newton + Wolfe per step;
//! - `linear`: full linear Newmark, the effective matrix factorized once;
//! - per r in `modes`, on the no_std runtime itself: `linear_modal` (the modal step, no
//!   warping), `modal_warping` and `rotation_strain` (the paper's eq. 4 and eq. 5 baselines
//!   applied on the host to that same modal ũ), `warped_linear` (the runtime with stiffness
//!   warping, no network) and `deepwarp` with f32, i16 and i8 weights (warping + the
//!   network correction), these two with the dynamics corrections [`EvalOptions::corrections`]
//!   turns on (by default, each one whose static measurement shows it helps: what `deepwarp
//!   build` ships);
//! - `modal_warping` and `rotation_strain` also on the full linear ũ (modes = null).
//!
//! Errors over the whole trajectory and the output nodes: `relative_error` =
//! ‖U − U_truth‖ / ‖U_truth‖ stacking every step; `max_node_error` = the worst node at any
//! step over the bounding-box diagonal; `probe_error` = the same relative error of the probe's
//! mean displacement over time. Times: `ms_per_step` is the median wall time of one step of
//! that method (for a runtime method: the runtime's `step`; for a baseline: the step plus the
//! warp, including expanding ũ on every node), `speedup_vs_truth` the truth's median over it.

mod decay;
mod drivers;
mod report;
mod score;
mod setup;

pub use decay::{Decay, dominant_axis, log_decrement, period_steps};
pub use score::MethodResult;

use crate::corrections::{Bench, BodyFacts, Chosen, Decision, Request};
use crate::error::{EvalError, invalid};
use crate::scene::Scene;
use deepwarp_fem::modal::{self, ModalOptions};
use deepwarp_fem::progress::Progress;
use deepwarp_learn::asset::ModelModes;
use deepwarp_learn::net::{NetFile, WeightKind};
use deepwarp_runtime::PhiPrecision;
use drivers::{ModalRun, Variant, run_linear, run_modal, run_truth};
use score::Score;
use serde::Serialize;
use setup::Setup;
use std::path::PathBuf;
use std::time::Instant;

/// What to run beyond the scene's own methods, and with which corrections.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EvalOptions {
    /// Evaluate only the first N steps of the scene (`None`: all).
    pub steps: Option<usize>,
    /// Keep every method's output-node displacements every K steps (for `.vtu` frames).
    pub frames: Option<usize>,
    /// Also fit one factor on the scene's Rayleigh coefficients so that DeepWarp's (f32,
    /// largest r) probe decay matches the truth's: `deepwarp_damping_matched`.
    pub calibrate_damping: bool,
    /// Also run the modal methods at the largest r — linear modal, both baselines and
    /// DeepWarp f32 — with the Rayleigh coefficients times this factor: `NAME_damping_scaled`.
    pub damping_scale: Option<f64>,
    /// How each dynamics correction is asked for ([`crate::corrections`]), over the scene's
    /// `[corrections]` table: by default each is on in `warped_linear` and `deepwarp` when
    /// the body can have it and its measurement on the truth's static equilibria (at the
    /// largest r) shows it helps.
    pub corrections: Request,
    /// Also run `warped_linear` and DeepWarp f32 at every r with no correction:
    /// `NAME_uncorrected`.
    pub uncorrected: bool,
    /// Also run DeepWarp f32 at every r without each correction that is on, one at a time:
    /// `deepwarp_no_KEY`.
    pub ablations: bool,
}

impl EvalOptions {
    /// Checks the options on their own (before any work).
    ///
    /// # Errors
    /// [`EvalError::Invalid`] for a damping factor that is not finite and positive, or
    /// frames every 0 steps.
    pub fn validate(&self) -> Result<(), EvalError> {
        if let Some(c) = self.damping_scale
            && !(c.is_finite() && c > 0.0)
        {
            invalid!("--damping-scale {c}: must be finite and > 0");
        }
        if self.frames == Some(0) {
            invalid!("--frames must be at least 1");
        }
        Ok(())
    }
}

/// A finished evaluation: every method's result and what the report needs.
pub struct Evaluation {
    setup: Setup,
    /// The methods in run order, the truth first.
    pub methods: Vec<MethodResult>,
    /// Where and how the probe's decay was measured.
    pub decay: Decay,
    /// Steps the truth completed (all of them unless it failed to converge).
    pub steps_done: usize,
    /// Whether the truth converged on every step.
    pub truth_converged: bool,
    /// The truth's Newton iterations, all steps together.
    pub truth_newton_iterations: usize,
    /// Wall time of the eigensolve (`None` without modes).
    pub modal_seconds: Option<f64>,
    /// Wall time of the whole evaluation.
    pub wall_seconds: f64,
    frames: Option<usize>,
    /// What was decided about each correction (every one off without modes).
    pub corrections: Chosen,
}

impl std::fmt::Debug for Evaluation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Evaluation")
            .field("scene", &self.setup.scene.path)
            .field("methods", &self.methods.len())
            .field("decay", &self.decay)
            .field("steps_done", &self.steps_done)
            .field("truth_converged", &self.truth_converged)
            .finish_non_exhaustive()
    }
}

/// The evaluation as one JSON object (`deepwarp eval --json`). Field names are a contract
/// (tools/scenes.sh and the tests read them); fields are declared in alphabetical order, the
/// order the keys are written in.
#[derive(Debug, Clone, Serialize)]
pub struct EvalJson {
    /// Each dynamics correction: on or off in `warped_linear` and `deepwarp`, why, and its
    /// coefficients ([`Decision`]).
    pub corrections: Vec<Decision>,
    /// Time step.
    pub dt: f64,
    /// The truth's material law.
    pub material: &'static str,
    /// Every method.
    pub methods: Vec<MethodJson>,
    /// Wall time of the eigensolve.
    pub modal_seconds: Option<f64>,
    /// The scene's name.
    pub name: String,
    /// Mesh nodes.
    pub nodes: usize,
    /// Output nodes.
    pub output_nodes: usize,
    /// The scene file.
    pub scene: PathBuf,
    /// Steps evaluated.
    pub steps: usize,
    /// Steps the truth completed.
    pub steps_done: usize,
    /// Mesh tets.
    pub tets: usize,
    /// Whether the truth converged on every one of the steps.
    pub truth_converged: bool,
    /// The truth's Newton iterations.
    pub truth_newton_iterations: usize,
    /// Wall time of the evaluation.
    pub wall_seconds: f64,
}

/// One method in [`EvalJson`] (see [`MethodResult`] for the meaning of each figure).
#[derive(Debug, Clone, Serialize)]
pub struct MethodJson {
    /// The dynamics corrections it stepped with (keys of [`crate::corrections::LIST`]).
    pub corrections: Vec<&'static str>,
    /// The factor on the scene's Rayleigh coefficients.
    pub damping_scale: f64,
    /// The worst node's error over the bounding-box diagonal.
    pub max_node_error: f64,
    /// Modes r (`null`: full space).
    pub modes: Option<usize>,
    /// Median ms per step.
    pub ms_per_step: f64,
    /// The method.
    pub name: String,
    /// Non-finite node values.
    pub non_finite: usize,
    /// The probe's relative error.
    pub probe_error: f64,
    /// The probe's logarithmic decrement per cycle.
    pub probe_log_decrement: Option<f64>,
    /// The period of the probe's free motion, seconds (after the last load change).
    pub probe_period_s: Option<f64>,
    /// The probe's free swings after the last load change, `[half amplitude, seconds]` each:
    /// how the half-period follows the amplitude.
    pub probe_swings: Vec<[f64; 2]>,
    /// Storage of Φ (`f32`, `f16`, `i16`) on the runtime; `null` in the full space.
    pub phi: Option<&'static str>,
    /// Network weights.
    pub quant: Option<&'static str>,
    /// The relative trajectory error.
    pub relative_error: f64,
    /// The truth's ms per step over this method's.
    pub speedup_vs_truth: f64,
}

/// Runs every method of `scene` and scores it against the nonlinear truth.
///
/// A truth that stops converging ends the trajectory there: every method is scored over the
/// steps it completed and [`Evaluation::truth_converged`] is false.
///
/// # Errors
/// [`EvalError`] for options out of range, a scene that cannot be built (mesh, anchors,
/// probe, a linear material with a network, a circular load without every node output), a
/// network file, the eigensolve, or a runtime step that is refused.
pub fn evaluate(
    scene: Scene,
    opts: &EvalOptions,
    progress: &dyn Progress,
) -> Result<Evaluation, EvalError> {
    let started = Instant::now();
    opts.validate()?;
    // The corrected runs all warp.
    let body = BodyFacts {
        material: scene.material,
        beta: scene.rayleigh[1],
        warping: true,
    };
    let request = opts.corrections.over(scene.corrections);
    request.check(&body)?;
    let s = Setup::new(scene, opts.steps)?;
    let net_file = match &s.scene.net {
        Some(p) => Some(
            NetFile::read(p).map_err(|e| EvalError::Invalid(format!("{}: {e}", p.display())))?,
        ),
        None => None,
    };
    if let Some(w) = net_file.as_ref().and_then(|f| f.hold_warning(&s.data)) {
        progress.warn(&w);
    }
    let net_i8 = match (&s.scene.net_i8, &net_file) {
        (Some(p), Some(net)) => {
            let bad = |m: String| EvalError::Invalid(format!("net_i8 {}: {m}", p.display()));
            let file = NetFile::read(p).map_err(|e| bad(e.to_string()))?;
            if file.kind() != WeightKind::I8 {
                return Err(bad(format!("holds {} weights, not i8", file.kind())));
            }
            if file.sizes() != net.sizes() || file.base != net.base || file.norm != net.norm {
                return Err(bad("is not a quantization of the scene's network".into()));
            }
            Some(file)
        }
        _ => None,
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

    let truth = run_truth(&s, progress);
    let (traj, frames) = (&truth.trajectory, opts.frames);
    let done = traj.len();
    let mut methods = Vec::new();
    let truth_score = {
        let mut sc = Score::new(traj, &s.probe, frames);
        for (k, (u, t)) in traj.iter().zip(&truth.times).enumerate() {
            sc.record(k, u, *t);
        }
        s.result("truth", None, None, sc)
    };
    let mut modal_seconds = None;
    let mut chosen = Chosen::none();
    // The probe's free decay is measured along the truth's dominant axis after the last load
    // change, the same way for every method.
    let decay = Decay::of_truth(&truth_score.probe_path, &s);
    methods.push(truth_score);
    if done > 0 {
        methods.extend(run_linear(&s, traj, frames, progress)?);
        if let Some(&r_max) = s.scene.modes.last() {
            let t = Instant::now();
            progress.start(&format!("{r_max} linear modes"), None);
            let modes = modal::compute(&s.lin, r_max, &ModalOptions::default())?;
            progress.finish();
            modal_seconds = Some(t.elapsed().as_secs_f64());
            let all = ModelModes::new(&s.lin, &modes);
            // The corrections' coefficients are per mode and measured on the lowest modes, so
            // one measurement at the largest r serves every r, cut to its modes.
            let bench = request.needs_measuring(&body).then(|| Bench {
                truth: &s.truth_model,
                lin: &s.lin,
                modes: &all,
                data: &s.data,
                beta: s.scene.rayleigh[1],
            });
            chosen = request.choose(&body, bench.as_ref(), progress)?;
            let none = Chosen::none();
            for &r in &s.scene.modes {
                let buffers = all.truncated(r);
                let full = buffers.view(&s.lin, true);
                let net = net_file.as_ref();
                let m = ModalRun {
                    full: &full,
                    rows: buffers.rows.as_slice(),
                    r,
                    net,
                    net_i8: net_i8.as_ref(),
                    phi: PhiPrecision::F32,
                    corrections: &chosen,
                };
                let mut variants = vec![Variant::Linear, Variant::Warped];
                variants.extend(kinds.iter().map(|&k| Variant::DeepWarp(k)));
                for v in variants {
                    methods.extend(run_modal(&s, traj, &m, v, frames, 1.0, progress)?);
                }
                // Each narrower Φ as its own method: DeepWarp (f32 weights), or the warped
                // step without a network.
                for p in s.scene.phi.iter().filter(|p| p.as_str() != "f32") {
                    let phi = if p == "f16" {
                        PhiPrecision::F16
                    } else {
                        PhiPrecision::I16
                    };
                    let narrow = ModalRun { phi, ..m };
                    let v = if net.is_some() {
                        Variant::DeepWarp(WeightKind::F32)
                    } else {
                        Variant::Warped
                    };
                    methods.extend(run_modal(&s, traj, &narrow, v, None, 1.0, progress)?);
                }
                if let (Some(c), true) = (opts.damping_scale, r == r_max) {
                    // The same factor on every modal method, so the comparison stays fair.
                    let mut variants = vec![Variant::Linear];
                    if net.is_some() {
                        variants.push(Variant::DeepWarp(WeightKind::F32));
                    }
                    for v in variants {
                        for mut m in run_modal(&s, traj, &m, v, None, c, progress)? {
                            m.name = format!("{}_damping_scaled", m.name);
                            m.damping_scale = c;
                            methods.push(m);
                        }
                    }
                }
                // Beside the default: no correction, and each one left out in turn.
                let mut extra: Vec<(Variant, Chosen, String)> = Vec::new();
                if opts.uncorrected && chosen.any() {
                    extra.push((Variant::Warped, none.clone(), "_uncorrected".into()));
                    if net.is_some() {
                        let v = Variant::DeepWarp(WeightKind::F32);
                        extra.push((v, none.clone(), "_uncorrected".into()));
                    }
                }
                if opts.ablations && net.is_some() {
                    for key in chosen.names() {
                        let v = Variant::DeepWarp(WeightKind::F32);
                        extra.push((v, chosen.without(key), format!("_no_{key}")));
                    }
                }
                for (v, corrections, suffix) in &extra {
                    let run = ModalRun { corrections, ..m };
                    for mut m in run_modal(&s, traj, &run, *v, None, 1.0, progress)? {
                        m.name = format!("{}{suffix}", m.name);
                        methods.push(m);
                    }
                }
                if opts.calibrate_damping
                    && r == r_max
                    && let Some(m) = decay::calibrate_damping(&s, traj, &m, &decay, progress)?
                {
                    methods.push(m);
                }
            }
        }
    }
    for m in &mut methods {
        m.log_decrement = decay.of(&m.probe_path);
        m.period = decay.period_of(&m.probe_path).map(|p| p * s.scene.dt);
        m.swings = decay
            .swings_of(&m.probe_path)
            .into_iter()
            .map(|(a, steps)| (a, steps * s.scene.dt))
            .collect();
    }
    Ok(Evaluation {
        truth_converged: truth.converged && done == s.steps,
        truth_newton_iterations: truth.newton_iterations,
        setup: s,
        methods,
        decay,
        steps_done: done,
        modal_seconds,
        wall_seconds: started.elapsed().as_secs_f64(),
        frames,
        corrections: chosen,
    })
}

impl Evaluation {
    /// The scene evaluated.
    pub fn scene(&self) -> &Scene {
        &self.setup.scene
    }

    /// Steps evaluated (the scene's, or fewer with [`EvalOptions::steps`]).
    pub fn steps(&self) -> usize {
        self.setup.steps
    }

    /// The result as the JSON object `deepwarp eval --json` writes.
    pub fn to_json(&self) -> EvalJson {
        let s = &self.setup;
        let truth_ms = self.methods[0].ms_per_step;
        EvalJson {
            corrections: self.corrections.decisions.clone(),
            dt: s.scene.dt,
            material: s.scene.material.name(),
            methods: self
                .methods
                .iter()
                .map(|m| MethodJson {
                    corrections: m.corrections.clone(),
                    damping_scale: m.damping_scale,
                    max_node_error: m.max_node_error,
                    modes: m.modes,
                    ms_per_step: m.ms_per_step,
                    name: m.name.clone(),
                    non_finite: m.non_finite,
                    probe_error: m.probe_error,
                    probe_log_decrement: m.log_decrement,
                    probe_period_s: m.period,
                    probe_swings: m.swings.iter().map(|&(a, t)| [a, t]).collect(),
                    phi: m.phi,
                    quant: m.quant,
                    relative_error: m.relative_error,
                    speedup_vs_truth: truth_ms / m.ms_per_step,
                })
                .collect(),
            modal_seconds: self.modal_seconds,
            name: s.scene.name.clone(),
            nodes: s.lin.mesh().node_count(),
            output_nodes: s.outputs.len(),
            scene: s.scene.path.clone(),
            steps: s.steps,
            steps_done: self.steps_done,
            tets: s.lin.mesh().tet_count(),
            truth_converged: self.truth_converged,
            truth_newton_iterations: self.truth_newton_iterations,
            wall_seconds: self.wall_seconds,
        }
    }
}
