//! `deepwarp train-data`: registered linear/nonlinear training pairs (paper §3.2, §5) as
//! `.npy` files plus `meta.json` (see `deepwarp_learn::traindata`).

use super::common::{absolute, check_output, emit_json, fixed_dofs};
use super::progress::Bars;
use anyhow::{Result, bail};
use clap::Args;
use deepwarp_fem::material::{self, MaterialKind};
use deepwarp_fem::mesh;
use deepwarp_fem::solver::NewtonOptions;
use deepwarp_learn::features::{FEATURE_COUNT, FEATURE_NAMES};
use deepwarp_learn::traindata::{self, Body, Ramp, TrainDataConfig};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Args)]
pub struct TrainDataArgs {
    /// Tetrahedral training mesh (.msh, .node/.ele, .mesh, .vtu).
    #[arg(long)]
    pub mesh: PathBuf,
    /// Constitutive law the network learns: corotational, stvk or neo-hookean (linear is
    /// accepted, and gives δu = 0).
    #[arg(long)]
    pub material: String,
    /// Young's modulus k (> 0). It does not change the data: the ramp fixes ũ.
    #[arg(long, allow_negative_numbers = true)]
    pub young: f64,
    /// Poisson's ratios, comma-separated (e.g. 0.2,0.3,0.45): one model each; ν is a feature.
    #[arg(long, allow_negative_numbers = true)]
    pub poisson: String,
    /// Mass density ρ (does not change the data).
    #[arg(long, default_value_t = 1000.0, allow_negative_numbers = true)]
    pub density: f64,
    /// Anchored region, e.g. "x<=0.001"; all three DOFs of its nodes are fixed. Repeatable.
    #[arg(long)]
    pub fix: Vec<String>,
    /// Anchored DOFs file (first line the count, then 0-based DOF indices).
    #[arg(long)]
    pub fix_file: Option<PathBuf>,
    /// Poses from directional force fields, in total (spread over ⌈K / --steps⌉ fields).
    #[arg(long)]
    pub poses: usize,
    /// Poses from circular force fields, in total (axes x, y, z, then sampled).
    #[arg(long, default_value_t = 0)]
    pub circular: usize,
    /// Seed of the force-field sampling.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output folder: {train,validation,test}_{features,targets}.npy and meta.json.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Write the summary as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Poses per force field: the ramp to max |ũ| = --max-displacement takes this many steps.
    #[arg(long, default_value_t = 16)]
    pub steps: usize,
    /// Of each ramp's --steps poses, this many small ones below its first linear step,
    /// geometrically spaced from 1/256 of the ramp's end (0: the plain linear ramp), so that
    /// small loads are in the data.
    #[arg(long, default_value_t = 0)]
    pub small_poses: usize,
    /// The ramp's final max |ũ_i|, in unit-bounding-sphere units (paper: 2).
    #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
    pub max_displacement: f64,
    /// ... or at max |w_i| = this many radians, whichever comes first (caps torsion).
    #[arg(long, default_value_t = std::f64::consts::FRAC_PI_2, allow_negative_numbers = true)]
    pub max_rotation: f64,
    /// Sample directions over the whole sphere instead of the paper's octant α, β ∈ [0, π/2].
    #[arg(long)]
    pub full_sphere: bool,
    /// Pairs from free boundary nodes only (default: every free node).
    #[arg(long)]
    pub surface_only: bool,
    /// Newton tolerance of each registration, relative to ‖R K ũ‖.
    #[arg(long, default_value_t = 1e-8, allow_negative_numbers = true)]
    pub rel_tol: f64,
    /// Newton iterations allowed per registration solve (StVK at high ν needs ~45).
    #[arg(long, default_value_t = 100)]
    pub max_iterations: usize,
    /// Skip a pose whose ũ changed by less than this, relative, since the last kept one.
    #[arg(long, default_value_t = 1e-3, allow_negative_numbers = true)]
    pub min_relative_change: f64,
    /// A registered pose that leaves the secant continuation of the two poses before it by
    /// more than this fraction of its own step has jumped to another equilibrium branch (StVK
    /// under large loads): it is re-solved in small increments from the last pose and dropped
    /// if it stays off. "inf" turns the check off. Default: 0.5 for stvk, off for the other
    /// laws (whose equilibrium along a ramp is unique).
    #[arg(long, allow_negative_numbers = true)]
    pub max_branch_jump: Option<f64>,
    /// Which linear displacement ũ each pose registers: "linear", the linear response to the
    /// ramp's load (the paper's sequence), or "warped", stiffness warping's static equilibrium
    /// K ũ = Rᵀ(ũ) f under the same load — the ũ the runtime corrects. A warped pose whose
    /// fixed point does not converge is dropped and counted (`unwarped_poses`).
    #[arg(long, value_enum, default_value_t = RampArg::Linear)]
    pub ramp: RampArg,
}

/// `--ramp`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RampArg {
    Linear,
    Warped,
}

impl RampArg {
    fn ramp(self) -> Ramp {
        match self {
            RampArg::Linear => Ramp::Linear,
            RampArg::Warped => Ramp::Warped,
        }
    }

    fn name(self) -> &'static str {
        match self {
            RampArg::Linear => "linear",
            RampArg::Warped => "warped",
        }
    }
}

fn parse_poisson(text: &str) -> Result<Vec<f64>> {
    let mut out = Vec::new();
    for p in text.split(',').map(str::trim) {
        let nu: f64 = p
            .parse()
            .map_err(|_| anyhow::anyhow!("--poisson '{text}': '{p}' is not a number"))?;
        if out.contains(&nu) {
            bail!("--poisson '{text}': {nu} is listed twice");
        }
        out.push(nu);
    }
    Ok(out)
}

pub fn run(a: TrainDataArgs) -> Result<()> {
    let started = Instant::now();
    // Everything is validated before any work, so a bad flag costs nothing and writes nothing.
    let kind: MaterialKind = a.material.parse()?;
    let poisson = parse_poisson(&a.poisson)?;
    for &nu in &poisson {
        material::make(kind, a.young, nu)?;
    }
    if !(a.density.is_finite() && a.density > 0.0) {
        bail!("--density must be positive and finite, got {}", a.density);
    }
    if a.poses + a.circular == 0 {
        bail!("nothing to generate: --poses and --circular are both 0");
    }
    if a.steps == 0 {
        bail!("--steps must be at least 1");
    }
    if !(a.max_displacement.is_finite() && a.max_displacement > 0.0) {
        bail!(
            "--max-displacement must be positive and finite, got {}",
            a.max_displacement
        );
    }
    if !(a.max_rotation.is_finite() && a.max_rotation > 0.0) {
        bail!(
            "--max-rotation must be positive and finite, got {}",
            a.max_rotation
        );
    }
    if !(a.rel_tol.is_finite() && a.rel_tol > 0.0) {
        bail!("--rel-tol must be positive, got {}", a.rel_tol);
    }
    if a.max_iterations == 0 {
        bail!("--max-iterations must be at least 1");
    }
    if !(a.min_relative_change.is_finite() && a.min_relative_change >= 0.0) {
        bail!(
            "--min-relative-change must be non-negative, got {}",
            a.min_relative_change
        );
    }
    let max_branch_jump = match (a.max_branch_jump, kind) {
        (Some(x), _) => x,
        (None, MaterialKind::Stvk) => traindata::STVK_MAX_BRANCH_JUMP,
        (None, _) => f64::INFINITY,
    };
    if max_branch_jump.is_nan() || max_branch_jump <= 0.0 {
        bail!(
            "--max-branch-jump must be positive (inf turns the check off), got {max_branch_jump}"
        );
    }
    if let Some(p) = &a.json {
        check_output(p)?;
    }
    traindata::check_output_dir(&a.output)?;
    let mesh = mesh::read_with_progress(&a.mesh, &Bars::new())?;
    let fixed = fixed_dofs(&mesh, &a.fix, a.fix_file.as_deref())?;
    if !fixed.iter().any(|&f| f) {
        bail!("no anchored node: pass --fix REGION or --fix-file FILE");
    }
    let (nodes, tets) = (mesh.node_count(), mesh.tet_count());
    let body = Body {
        mesh,
        material: kind,
        young: a.young,
        poisson: poisson.clone(),
        density: a.density,
        fixed_dofs: fixed,
    };
    let config = TrainDataConfig {
        directional_poses: a.poses,
        circular_poses: a.circular,
        steps_per_field: a.steps,
        small_poses: a.small_poses,
        max_displacement: a.max_displacement,
        max_rotation: a.max_rotation,
        seed: a.seed,
        full_sphere: a.full_sphere,
        surface_only: a.surface_only,
        min_relative_change: a.min_relative_change,
        max_branch_jump,
        ramp: a.ramp.ramp(),
        newton: NewtonOptions {
            rel_tol: a.rel_tol,
            max_iterations: a.max_iterations,
            load_steps: 1,
        },
    };

    let set = traindata::generate(&body, &config, &Bars::new())?;
    let generation_seconds = started.elapsed().as_secs_f64();

    let s = &set.stats;
    let pairs = set.train.rows() + set.validation.rows() + set.test.rows();
    let extra = GenerationRecord {
        generator: "deepwarp train-data",
        mesh: absolute(&a.mesh),
        nodes,
        tets,
        material: kind.name(),
        young: a.young,
        poisson: &poisson,
        density: a.density,
        fix: &a.fix,
        fix_file: a.fix_file.as_deref().map(absolute),
        seed: a.seed,
        poses_requested: a.poses,
        circular_requested: a.circular,
        steps_per_field: a.steps,
        small_poses: a.small_poses,
        max_displacement: a.max_displacement,
        max_rotation: a.max_rotation,
        full_sphere: a.full_sphere,
        surface_only: a.surface_only,
        rel_tol: a.rel_tol,
        max_iterations: a.max_iterations,
        min_relative_change: a.min_relative_change,
        max_branch_jump,
        ramp: a.ramp.name(),
    };
    set.write_dir(&a.output, &serde_json::to_value(&extra)?)?;
    let wall = started.elapsed().as_secs_f64();
    let out = TrainDataReport {
        poses: s.poses,
        pairs,
        feature_names: FEATURE_NAMES,
        feature_min: set.feature_min,
        feature_max: set.feature_max,
        wall_seconds: wall,
        generation_seconds,
        poses_per_second: s.poses as f64 / generation_seconds,
        registration_solves: s.solves,
        registration_solves_per_second: s.solves as f64 / generation_seconds,
        newton_iterations: s.newton_iterations,
        attempted_poses: s.attempted,
        skipped_poses: s.skipped,
        failed_registrations: s.failed_registrations,
        off_branch_poses: s.off_branch,
        branch_resolves: s.branch_resolves,
        unwarped_poses: s.unwarped,
        branch_jump_quantiles: s.branch_jump_quantiles(),
        fields: s.fields,
        nodes_per_pose: s.nodes_per_pose,
        train_pairs: set.train.rows(),
        validation_pairs: set.validation.rows(),
        test_pairs: set.test.rows(),
        material: kind.name(),
        poisson: &poisson,
        seed: a.seed,
        output: absolute(&a.output),
    };
    emit_json(a.json.as_deref(), &out)
}

/// How the data set was generated: merged into its `meta.json`.
#[derive(Debug, Serialize)]
struct GenerationRecord<'a> {
    generator: &'static str,
    mesh: String,
    nodes: usize,
    tets: usize,
    material: &'static str,
    young: f64,
    poisson: &'a [f64],
    density: f64,
    fix: &'a [String],
    fix_file: Option<String>,
    seed: u64,
    poses_requested: usize,
    circular_requested: usize,
    steps_per_field: usize,
    small_poses: usize,
    max_displacement: f64,
    max_rotation: f64,
    full_sphere: bool,
    surface_only: bool,
    rel_tol: f64,
    max_iterations: usize,
    min_relative_change: f64,
    max_branch_jump: f64,
    ramp: &'static str,
}

/// What `deepwarp train-data` reports (`--json`).
#[derive(Debug, Serialize)]
struct TrainDataReport<'a> {
    poses: usize,
    pairs: usize,
    feature_names: [&'static str; FEATURE_COUNT],
    feature_min: [f32; FEATURE_COUNT],
    feature_max: [f32; FEATURE_COUNT],
    wall_seconds: f64,
    generation_seconds: f64,
    poses_per_second: f64,
    registration_solves: usize,
    registration_solves_per_second: f64,
    newton_iterations: usize,
    attempted_poses: usize,
    skipped_poses: usize,
    failed_registrations: usize,
    off_branch_poses: usize,
    branch_resolves: usize,
    unwarped_poses: usize,
    /// Median, 90th percentile and maximum branch jump over the poses with a continuation.
    branch_jump_quantiles: Option<[f64; 3]>,
    fields: usize,
    nodes_per_pose: usize,
    train_pairs: usize,
    validation_pairs: usize,
    test_pairs: usize,
    material: &'static str,
    poisson: &'a [f64],
    seed: u64,
    output: String,
}
