//! `deepwarp build --budget-us`: the flags of the budget search, the candidates they allow
//! and the build it ends in. [`deepwarp_eval::budget`] builds, scores and times the candidates
//! and picks one (the method is described there); this file validates the flags and writes
//! the chosen asset and the report.

use super::common::{ModelArgs, emit_json, write_atomic};
use super::progress::Bars;
use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use deepwarp_eval::assembly::BuildReport;
use deepwarp_eval::budget::{self, BudgetCase, OutputSet, phi_name};
use deepwarp_eval::corrections::Chosen;
use deepwarp_fem::fem::Model;
use deepwarp_fem::load::Load;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::modal::Modes;
use deepwarp_learn::asset::{Damping, ModelModes, Provenance};
use deepwarp_learn::features::StaticNodeData;
use deepwarp_learn::net::{NetFile, WeightKind};
use deepwarp_runtime::PhiPrecision;
use std::path::Path;
use std::time::Instant;

/// Timed steps per candidate when `--budget-steps` is not given.
const DEFAULT_STEPS: usize = 2000;
/// Load increments of the truth solve (as `deepwarp compare`'s default).
const LOAD_STEPS: usize = 10;

#[derive(Debug, Args)]
pub struct BudgetArgs {
    /// Step-time budget in µs: build every candidate configuration — modes r/4, r/2 and r of
    /// --modes (rounded); Φ f32, f16 and i16; with --net, weights f32, i16 and i8 (a quantized
    /// file only its own kind); surface and all output nodes; a dimension whose flag is given
    /// stays fixed — score each against the nonlinear truth at --budget-load, time its step on
    /// this machine, and write the most accurate one whose median and 99th-percentile step
    /// both fit. Refused, writing nothing, when none fits.
    #[arg(long, allow_negative_numbers = true)]
    pub budget_us: Option<f64>,
    /// The reference load of the budget's accuracy score, a static case:
    /// gravity:GX,GY,GZ or nodes:REGION:FX,FY,FZ (REGION on the boundary surface). Repeatable;
    /// loads add up. Default: gravity along −y, scaled so that the linear (modal) static
    /// displacement peaks at 0.3 of the training range, 0.6 R (R: half the mesh's bounding-box
    /// diagonal); the JSON's `budget_load` says what was used.
    #[arg(long, requires = "budget_us", allow_hyphen_values = true)]
    pub budget_load: Vec<String>,
    /// Timed steps per candidate, after a tenth as many (at least 50) untimed ones [default:
    /// 2000].
    #[arg(long, requires = "budget_us")]
    pub budget_steps: Option<usize>,
}

/// The validated budget flags.
#[derive(Debug)]
pub struct Plan {
    budget_us: f64,
    /// `None`: the default, scaled to the body once its modes are known.
    loads: Option<Vec<Load>>,
    steps: usize,
}

/// The budget flags checked up front (before the eigensolve); `None` without `--budget-us`.
pub fn plan(a: &BudgetArgs) -> Result<Option<Plan>> {
    let Some(budget_us) = a.budget_us else {
        return Ok(None);
    };
    if !(budget_us.is_finite() && budget_us > 0.0) {
        bail!("--budget-us must be a positive, finite number of microseconds, got {budget_us}");
    }
    let loads = if a.budget_load.is_empty() {
        None
    } else {
        Some(
            a.budget_load
                .iter()
                .map(|s| s.parse().with_context(|| "--budget-load"))
                .collect::<Result<Vec<Load>>>()?,
        )
    };
    let steps = a.budget_steps.unwrap_or(DEFAULT_STEPS);
    if steps < 100 {
        bail!("--budget-steps must be at least 100 (the 99th percentile needs them), got {steps}");
    }
    Ok(Some(Plan {
        budget_us,
        loads,
        steps,
    }))
}

/// What the build's flags ask of the budget search: a dimension whose flag is given stays
/// fixed, the others are searched.
pub struct Request<'a> {
    /// The body (`--material` gives the nonlinear truth the candidates are scored against).
    pub model: &'a ModelArgs,
    /// `--modes`: the largest r tried.
    pub modes: usize,
    /// `--warping`.
    pub warping: bool,
    /// `--phi`.
    pub phi: Option<PhiPrecision>,
    /// `--quantize`.
    pub quantize: Option<WeightKind>,
    /// `--output-nodes`.
    pub output: Option<OutputSet>,
    /// `--output`: where the chosen asset goes.
    pub asset: &'a Path,
    /// `--json`.
    pub json: Option<&'a Path>,
}

/// What `build` computed before the budget search takes over.
pub struct Built<'a> {
    /// The linear model of the body (the modes' model).
    pub model: &'a Model,
    /// Its modes, as many as `--modes`.
    pub modes: &'a Modes,
    /// Their rows in the asset layout.
    pub buffers: &'a ModelModes,
    /// The network as `--net` and `--quantize` give it.
    pub net: Option<&'a NetFile>,
    /// The build provenance (each candidate records its own modes, output and weights).
    pub provenance: &'a Provenance,
    /// The assets' damping.
    pub damping: Damping,
    /// The dynamics corrections every candidate steps with.
    pub corrections: &'a Chosen,
    /// When the build started.
    pub started: Instant,
}

/// Measures the candidates the flags allow, writes the chosen asset and reports.
pub fn run(a: &Request<'_>, plan: Plan, b: Built<'_>) -> Result<()> {
    let kind = a.model.kind()?;
    let nonlinear = match kind {
        MaterialKind::Linear => None,
        _ => Some(a.model.build(true)?),
    };
    let data = match b.net {
        Some(_) => Some(StaticNodeData::from_fixed_dofs(
            b.model.mesh(),
            b.model.fixed_dofs(),
        )?),
        None => None,
    };
    let phis = match a.phi {
        Some(p) => vec![p],
        None => vec![PhiPrecision::F32, PhiPrecision::F16, PhiPrecision::I16],
    };
    let weights = match b.net {
        None => vec![None],
        Some(f) if a.quantize.is_none() && f.kind() == WeightKind::F32 => vec![
            Some(WeightKind::F32),
            Some(WeightKind::I16),
            Some(WeightKind::I8),
        ],
        Some(f) => vec![Some(f.kind())],
    };
    let outputs = match a.output {
        Some(o) => vec![o],
        None => vec![OutputSet::Surface, OutputSet::All],
    };
    let candidates = budget::candidates(&budget::mode_counts(a.modes), &phis, &weights, &outputs);
    let loads = match plan.loads {
        Some(l) => l,
        None => vec![budget::default_load(b.model, b.modes)?],
    };
    let case = BudgetCase {
        truth_model: nonlinear.as_ref().unwrap_or(b.model),
        lin_model: b.model,
        modes: b.buffers,
        residuals: b.modes.residuals(),
        warping: a.warping,
        net: b.net.zip(data.as_ref()),
        poisson: a.model.body.poisson,
        damping: b.damping,
        corrections: b.corrections,
        provenance: b.provenance,
        loads: &loads,
        load_steps: LOAD_STEPS,
        steps: plan.steps,
    };
    let table = budget::measure(&case, &candidates, &Bars::new())?;
    let Some(i) = budget::select(&table, plan.budget_us) else {
        let fastest = table
            .iter()
            .min_by(|x, y| x.p99_us.max(x.step_us).total_cmp(&y.p99_us.max(y.step_us)))
            .ok_or_else(|| anyhow!("no candidate was measured"))?;
        let c = fastest.candidate;
        bail!(
            "no candidate fits --budget-us {}: the fastest (r = {}, Φ {}, weights {}, output {}) takes {:.3} µs median and {:.3} µs p99 per step here",
            plan.budget_us,
            c.modes,
            phi_name(c.phi),
            c.weights.map_or("none".to_string(), |k| k.to_string()),
            c.output.name(),
            fastest.step_us,
            fastest.p99_us
        );
    };
    let chosen = table[i];
    let (asset, bytes) = case.asset(&chosen.candidate)?;
    let mut report = BuildReport::new(
        &asset,
        &bytes,
        chosen.candidate.phi,
        b.modes,
        a.warping,
        b.started,
    )?;
    report.add_corrections(b.corrections);
    report.budget_us = Some(plan.budget_us);
    report.budget_load = Some(loads.iter().map(ToString::to_string).collect());
    report.chosen = Some(chosen);
    report.candidates = Some(table);
    write_atomic(a.asset, &bytes).with_context(|| "writing the asset")?;
    emit_json(a.json, &report)
}
