//! The no_std runtime on stiff and extreme cases — stiffness up to 10⁹, ν = 0.49, dt = 1 s
//! and 10⁻⁵ s, loads far beyond the network's training range, zero load, 10⁶ steps — each
//! judged by a [`Monitor`].
//!
//! **Loads.** Uniform gravity along −y. The reference magnitude g_ref makes the static
//! linear response's largest |ũ| over the output nodes equal to the network's training
//! maximum of |ũ| (feature 0 × the unit-sphere radius ρ); without a network, 10 % of the
//! body's bounding-box diagonal. "10×" and "1000×" cases multiply g_ref; with a network the
//! "10×" case is rerun with a larger load (up to 6 runs) until the run's own max |ũ| is at
//! least 10× the training maximum, since warping rotates the force and ũ is then not linear
//! in the load.

use super::host::{HostSection, host_section};
use super::monitor::{EnergyMeasure, Monitor, Tolerances};
use super::table::{CaseSpec, Start, cases};
use super::variants::{Base, Variant};
pub use super::variants::{max_output, modal_force, static_q};
use crate::error::{EvalError, invalid};
use crate::storage::{instance, model_of};
use deepwarp_fem::progress::Progress;
use deepwarp_learn::asset::{Damping, ModalAsset};
use deepwarp_runtime::Load;
use serde::Serialize;
use std::time::Instant;

/// How long the cases run, and whether the host section runs.
#[derive(Debug, Clone, PartialEq)]
pub struct StressOptions {
    /// Steps of the long cases.
    pub steps: usize,
    /// Steps of every other case.
    pub case_steps: usize,
    /// With `Some`, the host section too: (time steps of each dynamic case, the largest mesh
    /// it solves; a bigger one is replaced by a generated 6 × 1 × 1 beam).
    pub host: Option<(usize, usize)>,
    /// In the long cases, evaluate the network every N-th step (ũ alone otherwise; the modal
    /// state does not depend on the correction).
    pub sample_every: usize,
}

impl StressOptions {
    /// Checks the options on their own (before any work).
    ///
    /// # Errors
    /// [`EvalError::Invalid`] for a step count or sampling interval of 0.
    pub fn validate(&self) -> Result<(), EvalError> {
        if self.steps == 0 || self.case_steps == 0 || self.host.is_some_and(|(s, _)| s == 0) {
            invalid!("--steps, --case-steps and --host-steps must be at least 1");
        }
        if self.sample_every == 0 {
            invalid!("--sample-every must be at least 1");
        }
        Ok(())
    }
}

/// One case of [`StressReport`]. A skipped case has `skipped: true`, its `skip_reason`, null
/// figures and none of the run-only fields. Fields are declared in alphabetical order, the
/// order the keys are written in; names are a contract (tools/stability.sh reads them).
#[derive(Debug, Clone, Serialize)]
pub struct CaseJson {
    /// The guard's bound ρ B u_max (run only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub correction_bound: Option<Option<f64>>,
    /// The network ran every N-th step (0: no network; run only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub corrected_every: Option<usize>,
    /// `asset` or `none`.
    pub damping: &'static str,
    /// Time step.
    pub dt: f64,
    /// The measured energy's balance residual (run only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy_balance_error: Option<Option<f64>>,
    /// The energy drift.
    pub energy_drift: Option<f64>,
    /// `equilibrium` or `balance` (run only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub energy_measure: Option<&'static str>,
    /// Why the case failed (run only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failures: Option<Vec<String>>,
    /// max |δu| / max |ũ| of the last corrected frame (run only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_correction_ratio: Option<Option<f64>>,
    /// Whether the late-growth check applied (run only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub growth_checked: Option<bool>,
    /// Corrections beyond the guard's bound (run only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub guard_violations: Option<usize>,
    /// Young's modulus of the case.
    pub k: Option<f64>,
    /// The measured energy's late/early maximum ratio (run only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub late_energy_ratio: Option<Option<f64>>,
    /// The load's magnitude.
    pub load: f64,
    /// Runs of the load calibration (the "10×" case with a network only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub load_calibration_runs: Option<usize>,
    /// The load as a multiple of the reference load.
    pub load_factor: f64,
    /// The gravity vector.
    pub load_vector: [f64; 3],
    /// Largest |δu|.
    pub max_correction: Option<f64>,
    /// Largest max |δu| / max |ũ| over the frames.
    pub max_correction_ratio: Option<f64>,
    /// Largest finite max |ũ| (run only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_linear_u: Option<f64>,
    /// Largest finite |u| of an output node.
    pub max_u: Option<f64>,
    /// The case.
    pub name: String,
    /// Non-finite values seen.
    pub nan_count: Option<usize>,
    /// Whether every check passed (null when skipped).
    pub passed: Option<bool>,
    /// Poisson's ratio of the case.
    pub poisson: Option<f64>,
    /// Why the case was skipped (skipped only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skip_reason: Option<String>,
    /// Whether the case was skipped.
    pub skipped: bool,
    /// `rest` or `static pose, released`.
    pub start: &'static str,
    /// Steps completed.
    pub steps: usize,
    /// Steps planned.
    pub steps_planned: usize,
    /// max |ũ| over the training maximum (run only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub training_multiple: Option<Option<f64>>,
    /// Wall time of the case.
    pub wall_seconds: f64,
}

fn run_case(
    base: &Base,
    spec: &CaseSpec,
    sample_every: usize,
    progress: &dyn Progress,
) -> Result<CaseJson, EvalError> {
    let started = Instant::now();
    let k = match spec.variant {
        Variant::Stiffness(k) => Some(k),
        _ => base.prov.young,
    };
    let poisson = match spec.variant {
        Variant::Poisson(nu) => Some(nu),
        _ => base.prov.poisson,
    };
    let g = [0.0, -spec.load * base.g_ref, 0.0];
    let mut out = CaseJson {
        correction_bound: None,
        corrected_every: None,
        damping: if spec.undamped { "none" } else { "asset" },
        dt: spec.dt,
        energy_balance_error: None,
        energy_drift: None,
        energy_measure: None,
        failures: None,
        final_correction_ratio: None,
        growth_checked: None,
        guard_violations: None,
        k,
        late_energy_ratio: None,
        load: spec.load * base.g_ref,
        load_calibration_runs: None,
        load_factor: spec.load,
        load_vector: g,
        max_correction: None,
        max_correction_ratio: None,
        max_linear_u: None,
        max_u: None,
        name: spec.name.clone(),
        nan_count: None,
        passed: None,
        poisson,
        skip_reason: None,
        skipped: true,
        start: match spec.start {
            Start::Rest => "rest",
            Start::StaticPose(_) => "static pose, released",
            Start::Whirl(_) => "static pose turning about the axis, released",
        },
        steps: 0,
        steps_planned: spec.steps,
        training_multiple: None,
        wall_seconds: 0.0,
    };
    let mut asset = match base.variant(spec.variant)? {
        Ok(a) => a,
        Err(reason) => {
            out.skip_reason = Some(reason);
            out.wall_seconds = started.elapsed().as_secs_f64();
            return Ok(out);
        }
    };
    let whirl_plane: Vec<usize> = (0..asset.whirl_correction.len())
        .filter(|&j| asset.whirl_correction[j][0] > 0.0)
        .collect();
    if matches!(spec.start, Start::Whirl(_)) && whirl_plane.len() < 2 {
        out.skip_reason = Some("the asset has no whirl correction".into());
        out.wall_seconds = started.elapsed().as_secs_f64();
        return Ok(out);
    }
    if spec.undamped {
        asset.damping = Damping::PerMode(vec![0.0; asset.mode_count()]);
        asset.deformation_damping.clear();
        // The whirl correction is not a potential: with it the undamped modal energy is not
        // conserved, so only the whirl case keeps it (and checks that energy does not grow).
        if !matches!(spec.start, Start::Whirl(_)) {
            asset.whirl_correction.clear();
        }
    }
    let context = |what: &str| {
        let name = spec.name.clone();
        let what = what.to_string();
        move |e: deepwarp_learn::asset::AssetError| {
            EvalError::Invalid(format!("case '{name}': {what}: {e}"))
        }
    };
    let bytes = asset.to_bytes().map_err(context("encoding the asset"))?;
    // The runtime's own f32 copy of every array: the monitor sees exactly what the step uses.
    let asset = ModalAsset::from_bytes(&bytes).map_err(context("decoding the asset"))?;
    let owned = model_of(&bytes)?;
    let scene = owned.model();
    let mut words = instance(&scene)?;
    let mut state = words.state(&scene)?;
    let f = modal_force(&asset, g);
    if let Start::StaticPose(factor) | Start::Whirl(factor) = spec.start {
        let f0 = modal_force(&asset, [0.0, -factor * base.g_ref, 0.0]);
        let q: Vec<f32> = static_q(&asset, &f0).iter().map(|&x| x as f32).collect();
        let mut v = vec![0.0f32; q.len()];
        if let (Start::Whirl(_), [j, k, ..]) = (spec.start, whirl_plane.as_slice()) {
            // q turned by a quarter in the plane of the first two whirl modes, at √λ.
            let rate = asset.eigenvalues[*j].min(asset.eigenvalues[*k]).sqrt();
            v[*j] = (-rate * f64::from(q[*k])) as f32;
            v[*k] = (rate * f64::from(q[*j])) as f32;
        }
        // q̈ = f − c q̇ − λ q at the start, with the case's own load f.
        let a: Vec<f32> = (0..q.len())
            .map(|j| (f[j] - asset.eigenvalues[j] * f64::from(q[j])) as f32)
            .collect();
        state
            .set_state(&scene, &q, &v, &a)
            .map_err(EvalError::step(format!(
                "case '{}': initial state",
                spec.name
            )))?;
    }
    // Warping rotates each node's force with the body, so the modal force is constant only
    // without warping, or when there is no force to rotate.
    let measure = if asset.warping && spec.load != 0.0 {
        EnergyMeasure::Balance
    } else {
        EnergyMeasure::Equilibrium(f.clone())
    };
    // The least-damped mode's energy e-folds in 1/c: ten of those and the transient is gone.
    let c_min = scene
        .damping()
        .iter()
        .fold(f64::INFINITY, |m, &c| m.min(f64::from(c)));
    let settles = c_min > 0.0 && spec.steps as f64 * spec.dt >= 10.0 / c_min;
    let mut mon = Monitor::new(
        scene.eigenvalues(),
        scene.damping(),
        spec.dt,
        (state.q(), state.velocities(), state.accelerations()),
        measure,
        spec.steps,
        base.guard_bound,
        settles,
        Tolerances::default(),
    );
    if matches!(spec.start, Start::Whirl(_)) {
        mon = mon.without_drift_check();
    }
    let n_out = scene.output_node_count();
    let outputs: Vec<usize> = scene.output_nodes().iter().map(|&o| o as usize).collect();
    let mut u = vec![0.0f32; 3 * n_out];
    let mut lin = vec![0.0f32; 3 * n_out];
    let mut corrected_base = vec![0.0f32; 3 * n_out];
    let load = Load::uniform(g.map(|x| x as f32));
    let dt = spec.dt as f32;
    let net = scene.has_net();
    let mut max_linear = 0.0f64;
    let mut masses = vec![1.0f32; scene.mode_count()];
    // Progress in chunks: a long case has 10⁶ steps.
    const CHUNK: usize = 1000;
    progress.start(&spec.name, Some(spec.steps as u64));
    for n in 0..spec.steps {
        let correct = net && (!spec.long || n % sample_every == 0 || n + 1 == spec.steps);
        let r = if correct {
            scene.step(&mut state, dt, load, &mut u)
        } else {
            scene.step_linear(&mut state, dt, load, &mut u)
        };
        if let Err(e) = r {
            mon.step_failed(e.to_string());
            break;
        }
        state
            .modal_masses(&scene, &mut masses)
            .map_err(EvalError::step(format!(
                "case '{}': modal masses",
                spec.name
            )))?;
        mon.record_state_with_masses(
            state.q(),
            state.velocities(),
            state.accelerations(),
            &masses,
        );
        if correct {
            let all = state.linear_displacements();
            for (o, &s) in outputs.iter().enumerate() {
                lin[3 * o..3 * o + 3].copy_from_slice(&all[3 * s..3 * s + 3]);
                let b = scene.correction_base(&state, o).unwrap_or([f32::NAN; 3]);
                corrected_base[3 * o..3 * o + 3].copy_from_slice(&b);
            }
            mon.record_output(&u, Some(&corrected_base));
        } else {
            lin.copy_from_slice(&u);
            mon.record_output(&u, None);
        }
        for c in lin.chunks_exact(3) {
            let m = c.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>().sqrt();
            if m.is_finite() {
                max_linear = max_linear.max(m);
            }
        }
        if (n + 1) % CHUNK == 0 {
            progress.advance(CHUNK as u64);
        }
    }
    progress.finish();
    let report = mon.finish();
    out.steps = report.steps;
    out.max_u = Some(report.max_u);
    out.max_linear_u = Some(max_linear);
    out.training_multiple = Some(base.training_max_u.map(|t| max_linear / t));
    out.nan_count = Some(report.nan_count);
    out.energy_measure = Some(report.energy_measure);
    out.energy_drift = report.energy_drift;
    out.energy_balance_error = Some(report.energy_balance_error);
    out.late_energy_ratio = Some(report.late_energy_ratio);
    out.growth_checked = Some(report.growth_checked);
    out.final_correction_ratio = Some(report.final_correction_ratio);
    out.max_correction_ratio = report.max_correction_ratio;
    out.max_correction = report.max_correction;
    out.correction_bound = Some(base.guard_bound);
    out.guard_violations = Some(report.guard_violations);
    out.corrected_every = Some(if !net {
        0
    } else if spec.long {
        sample_every
    } else {
        1
    });
    out.passed = Some(report.passed());
    out.failures = Some(report.failures);
    out.skipped = false;
    out.wall_seconds = started.elapsed().as_secs_f64();
    Ok(out)
}
/// The tolerances the cases are judged with.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct TolerancesJson {
    /// [`Tolerances::energy`].
    pub energy: f64,
    /// [`Tolerances::guard`].
    pub guard: f64,
}

/// Every case of a stress run, as the one JSON object `deepwarp stress --json` writes.
/// Fields are declared in alphabetical order, the order the keys are written in; names are a
/// contract (tools/stability.sh reads them).
#[derive(Debug, Clone, Serialize)]
pub struct StressReport {
    /// The asset, as the caller names it.
    pub asset: String,
    /// Every case, in table order.
    pub cases: Vec<CaseJson>,
    /// The guard's bound ρ B u_max with a network.
    pub correction_bound: Option<f64>,
    /// The host section (`None` when not asked for).
    pub host: Option<HostSection>,
    /// Modes r of the asset.
    pub modes: usize,
    /// Whether the asset embeds a network.
    pub net: bool,
    /// Output nodes of the asset.
    pub output_nodes: usize,
    /// Every case passed and no host case produced a non-finite value.
    pub passed: bool,
    /// Poisson's ratio from the metadata.
    pub poisson: Option<f64>,
    /// Rayleigh coefficients from the metadata.
    pub rayleigh: Option<[f64; 2]>,
    /// g_ref.
    pub reference_load: f64,
    /// What g_ref is.
    pub reference_load_definition: &'static str,
    /// Stored nodes of the asset.
    pub stored_nodes: usize,
    /// The tolerances.
    pub tolerances: TolerancesJson,
    /// The network's training max |ũ| (mesh units).
    pub training_max_u: Option<f64>,
    /// Max |ũ| of the static linear response to a unit load along −y.
    pub unit_load_static_max_u: f64,
    /// Wall time of the cases and the host section.
    pub wall_seconds: f64,
    /// Whether the asset uses stiffness warping.
    pub warping: bool,
    /// Young's modulus from the metadata.
    pub young: Option<f64>,
}

impl StressReport {
    /// The first failed case's name and its first failure.
    pub fn first_failure(&self) -> Option<(&str, &str)> {
        self.cases
            .iter()
            .find(|c| c.passed == Some(false))
            .map(|c| {
                let why = c.failures.as_ref().and_then(|f| f.first());
                (c.name.as_str(), why.map_or("", String::as_str))
            })
    }

    /// The first host case whose displacements were not all finite.
    pub fn host_non_finite(&self) -> Option<&str> {
        let host = self.host.as_ref()?;
        host.cases
            .iter()
            .flatten()
            .find(|r| r.nan_count > 0)
            .map(|r| r.name)
    }
}

/// Runs every case of the table on the asset `bytes` (named `asset` in the report) and, with
/// [`StressOptions::host`], the host section. A case that fails is reported, not an error.
///
/// # Errors
/// [`EvalError`] for options out of range, an invalid asset or one whose output nodes do not
/// move under a load along −y, or a variant that cannot be built.
pub fn run(
    bytes: &[u8],
    asset: String,
    opts: &StressOptions,
    progress: &dyn Progress,
) -> Result<StressReport, EvalError> {
    opts.validate()?;
    let base = Base::new(bytes)?;
    let started = Instant::now();
    let mut results = Vec::new();
    for mut spec in cases(&base, opts.steps, opts.case_steps) {
        let mut r = run_case(&base, &spec, opts.sample_every, progress)?;
        if let (Some(target), Some(_)) = (spec.target_multiple, base.training_max_u) {
            let mut runs = 1;
            while runs < 6 && r.passed == Some(true) {
                let Some(Some(m)) = r
                    .training_multiple
                    .filter(|m| m.is_some_and(f64::is_finite))
                else {
                    break;
                };
                if m >= target || m <= 0.0 {
                    break;
                }
                spec.load *= 1.25 * target / m;
                r = run_case(&base, &spec, opts.sample_every, progress)?;
                runs += 1;
            }
            r.load_calibration_runs = Some(runs);
        }
        results.push(r);
    }
    let host = match opts.host {
        Some((steps, max_nodes)) => Some(host_section(&base, steps, max_nodes, progress)?),
        None => None,
    };
    let tolerances = Tolerances::default();
    let mut report = StressReport {
        asset,
        cases: results,
        correction_bound: base.guard_bound,
        host,
        modes: base.asset.mode_count(),
        net: base.asset.net.is_some(),
        output_nodes: base.asset.output_nodes.len(),
        passed: false,
        poisson: base.prov.poisson,
        rayleigh: base.prov.rayleigh,
        reference_load: base.g_ref,
        reference_load_definition: if base.training_max_u.is_some() {
            "gravity along -y whose static linear max |u~| equals the network's training max |u~|"
        } else {
            "gravity along -y whose static linear max |u~| is 10% of the bounding-box diagonal"
        },
        stored_nodes: base.asset.stored_node_count(),
        tolerances: TolerancesJson {
            energy: tolerances.energy,
            guard: tolerances.guard,
        },
        training_max_u: base.training_max_u,
        unit_load_static_max_u: base.unit_static_u,
        wall_seconds: started.elapsed().as_secs_f64(),
        warping: base.asset.warping,
        young: base.prov.young,
    };
    report.passed = report.first_failure().is_none() && report.host_non_finite().is_none();
    Ok(report)
}
