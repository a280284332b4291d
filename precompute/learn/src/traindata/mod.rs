//! Training data by registration (paper §3.2, §5; ARCHITECTURE.md step 6): for each force field, a
//! quasi-static linear sequence ũ_1, ũ_2, … of growing magnitude, and for each ũ the
//! nonlinear displacement u registered to it by eq. 7,
//!
//! ```text
//! min_u | f_int(u) − R K ũ |,    R = diag(R_i),  R_i = exp([w_i]×)  (eq. 6),
//! ```
//!
//! solved by Newton with a Wolfe line search ([`deepwarp_fem::solver::solve_static`]) warm-started
//! from the previous pose, extrapolated along the ramp by a secant predictor from the two
//! previous poses (it cuts Newton iterations by 12–41% on the training beam; co-rotational
//! and Neo-Hookean data are identical to f32 precision with and without it; StVK, which has
//! several equilibria at large loads, lands on another branch in about 6% of its poses
//! either way). Each free node of each pose gives one pair
//! (8 features, δu_i = u_i − ũ_i in the aligned frame, unit-sphere units) ([`crate::features`]).
//!
//! **The linear sequence.** The paper marches strongly mass-damped linear dynamics so that ũ
//! follows a trajectory; we take the quasi-static limit of that march: ũ_k = (k/S) ũ_max,
//! ũ_max = λ K⁻¹ f̂ with λ such that max_i |ũ_i| = 2 in unit-sphere units (the paper's stop
//! rule) — or, if that comes first, max_i |w_i| = `max_rotation` (default π/2; see below) —
//! k = 1…S. Why: eq. 7 pairs u with K ũ, not with f_ext, so a pair is consistent
//! whatever produced ũ; the damped march's lag only adds transient shapes whose amount
//! depends on an arbitrary damping and time step, while the static ramp makes the number of
//! poses per field exact and the data independent of such parameters. One linear solve per
//! field; the cost is all in the registrations. The registration itself is quasi-static in
//! both. Known difference: shapes visited only by underdamped transients (at run time, an
//! undamped scene's overshoot) are not in the data.
//!
//! **The warped ramp** ([`Ramp::Warped`], `train-data --ramp warped`). The runtime does not
//! correct the linear response K⁻¹ f: it steps stiffness warping, whose static equilibrium
//! is K ũ = Rᵀ(ũ) f, and corrects that ũ. Under large rotations the two are different
//! shapes (wherever the body has turned, Rᵀ f points along it where f pointed across), so a
//! network trained on linear responses meets at run time displacements it was never shown.
//! The warped ramp registers, for the same loads λ f̂ (λ from the linear stop rule above, so
//! the same force range), the warped equilibrium instead: the relaxed
//! fixed point of [`crate::warping::relax`] started from the previous pose's equilibrium
//! scaled to the new load (the first pose from its linear response). There R K ũ = f, so
//! eq. 7 registers the nonlinear body's own equilibrium under the load: each pair is (the ũ
//! the runtime reaches, the static truth of that load). A pose whose fixed point does not
//! converge in [`crate::warping::WARP_CAP`] iterations is dropped and counted (`unwarped`);
//! the ramp goes on.
//!
//! **Rotation cap.** Under a circular field about a beam's axis (torsion) max |ũ| = 2 means a
//! linear twist of several radians (|w| ≈ 8 on the training beam), where exp([w]×) of a
//! linear field wraps around and the pairs describe nothing a simulation meets. Bending to
//! max |ũ| = 2 on the training beam reaches |w| ≈ 1.3, so the cap π/2 leaves directional
//! fields on the paper's rule and stops twisting at a quarter turn.
//!
//! **Materials.** Every law here linearises to the same K at rest, so the nonlinear model's
//! K0 is the linear stiffness; each ν builds one [`Model`]. Young's modulus and the density
//! do not change the data: the ramp fixes ũ, and f_int, K and the body force all scale with k
//! and ρ alike (the paper's "linear amplifier" remark).
//!
//! **Which nodes.** Pairs come from every node with no anchored DOF (or, with `surface_only`,
//! the free boundary nodes, which are the ones a scene usually renders).
//!
//! **Skips and failures.** A pose whose ũ changed by less than `min_relative_change`
//! (‖ũ_k − ũ_last‖ / ‖ũ_k‖, as the authors' 1e-3) since the last kept pose is skipped. A
//! registration that does not converge is retried from the last converged pose in 2, then 4
//! load increments of R K ũ; if it still fails the pose is dropped and counted, never written.
//!
//! **Branches.** StVK has several equilibria at large loads, and a registration can land on
//! another one than the ramp was following. Each registered pose is checked against the secant
//! continuation g of the two kept poses before it: the branch jump ‖u − g‖ / ‖u − u_prev‖ is
//! second order in the step along a smooth branch (median 0.08 on StVK training-beam ramps)
//! and near 1 where the solution turned away (0.67–0.96 measured). Above
//! `max_branch_jump` (`train-data`: 0.5 for StVK, off for the other laws) the pose is re-solved from the last kept pose in 4, then 8
//! load increments; if that still jumps, the pose is dropped and counted (`off_branch_poses`),
//! and the ramp goes on from the last kept pose. On StVK every field crossed it from about
//! the 12th of 16 poses on (and stayed above: the re-solves measured the same), so the check
//! cannot tell a jump to another branch from a branch that turns; co-rotational and
//! Neo-Hookean ramps crossed it once in 160 poses each (the last pose of a ν = 0.45 field,
//! 0.72–0.74).
//!
//! **Split.** Kept poses are numbered in field order and taken in blocks of eight: in each
//! block one pose goes to test (the paper's every eighth sample), one to validation, six to
//! train — by pose, not by node, so that no pose has nodes on both sides. Which two is drawn
//! per block from the seed ([`split_slots`]): a fixed slot would alias with the ramp (with 16
//! steps per field, slot 7 would put every field's largest pose in test and none in train).
//!
//! **Determinism.** Fields are planned sequentially from the seed, run in parallel (rayon),
//! and their pairs concatenated in field order; every solver reduction is in a fixed order.
//! The same inputs and seed give bit-identical files whatever the thread count.

pub mod fields;
mod output;

use crate::features::{FEATURE_COUNT, FeatureError, FieldShape, StaticNodeData};
use crate::npy::NpyError;
use crate::warping::{self, linear_response};
use deepwarp_fem::fem::{FemError, Model, SparseCholesky};
use deepwarp_fem::material::{self, MaterialError, MaterialKind};
use deepwarp_fem::mesh::TetMesh;
use deepwarp_fem::mesh::topology::boundary_nodes;
use deepwarp_fem::progress::Progress;
use deepwarp_fem::solver::{NewtonOptions, StaticResult, solve_static};
use nalgebra::{Matrix3, Vector3};
pub use output::{OUTPUT_FILES, check_output_dir};
use rayon::prelude::*;

/// Every training pair's target has this many components.
pub const TARGET_COUNT: usize = 3;

/// Why training data could not be generated or written.
#[derive(Debug, thiserror::Error)]
pub enum TrainDataError {
    /// Bad material constants.
    #[error(transparent)]
    Material(#[from] MaterialError),
    /// The FEM model could not be built.
    #[error(transparent)]
    Fem(#[from] FemError),
    /// The static per-node data could not be built.
    #[error(transparent)]
    Features(#[from] FeatureError),
    /// Invalid configuration.
    #[error("{0}")]
    Config(String),
    /// A field's force does not reach any free node, so it cannot be ramped.
    #[error("force field {field} exerts no force on the free nodes")]
    NoForce {
        /// The field's index in the plan.
        field: usize,
    },
    /// The rest stiffness did not factor (an under-anchored body).
    #[error("the rest stiffness is not positive definite: is the body anchored?")]
    Singular,
    /// Nothing could be registered.
    #[error("no pose was registered ({failed} registration solves failed)")]
    Empty {
        /// Dropped poses.
        failed: usize,
    },
    /// Writing a `.npy` file failed.
    #[error(transparent)]
    Npy(#[from] NpyError),
    /// Writing the output folder failed.
    #[error("{path}: {message}")]
    Output {
        /// The path.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// The body the data is generated on.
#[derive(Debug, Clone)]
pub struct Body {
    /// The training mesh.
    pub mesh: TetMesh,
    /// The nonlinear law the network will learn.
    pub material: MaterialKind,
    /// Young's modulus (does not change the data; see the module doc).
    pub young: f64,
    /// Poisson's ratios, one model each; ν is the seventh feature.
    pub poisson: Vec<f64>,
    /// Mass density (does not change the data).
    pub density: f64,
    /// Anchored DOFs, length 3N.
    pub fixed_dofs: Vec<bool>,
}

/// What to generate.
#[derive(Debug, Clone)]
pub struct TrainDataConfig {
    /// Poses from directional fields, in total.
    pub directional_poses: usize,
    /// Poses from circular fields, in total.
    pub circular_poses: usize,
    /// Poses per field (the ramp's length); the last fields of a kind share the remainder.
    pub steps_per_field: usize,
    /// Of each ramp's poses, this many are small ones below its first linear step, spaced
    /// geometrically from [`SMALLEST_POSE`] of the ramp's end (see [`ramp_fractions`]); the
    /// others step linearly to the end. 0 (the default) is the plain linear ramp.
    pub small_poses: usize,
    /// The ramp ends at max_i |ũ_i| = this, unit-sphere units (paper: 2) ...
    pub max_displacement: f64,
    /// ... or at max_i |w_i| = this (radians), whichever comes first.
    pub max_rotation: f64,
    /// Seed of the field sampling.
    pub seed: u64,
    /// Sample directions over the whole sphere instead of the paper's octant.
    pub full_sphere: bool,
    /// Pairs from free boundary nodes only.
    pub surface_only: bool,
    /// Skip a pose whose ũ changed by less than this (relative) since the last kept one.
    pub min_relative_change: f64,
    /// A registered pose is off the ramp's equilibrium branch when it leaves the secant
    /// continuation of the two poses before by more than this fraction of its step from the
    /// last pose (module doc, "Branches"); it is then re-solved in small increments and
    /// dropped if it stays off. `f64::INFINITY` (the default) turns the check off.
    pub max_branch_jump: f64,
    /// Which ũ each pose registers: the linear response (the paper's ramp) or stiffness
    /// warping's equilibrium under the same load (module doc, "The warped ramp").
    pub ramp: Ramp,
    /// Newton controls of each registration solve (`load_steps` is ignored: warm starts).
    pub newton: NewtonOptions,
}

/// The linear displacement a pose registers (module doc, "The warped ramp").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Ramp {
    /// ũ = λ K⁻¹ f̂: the paper's quasi-static linear sequence.
    #[default]
    Linear,
    /// ũ with K ũ = Rᵀ(ũ) λ f̂: stiffness warping's static equilibrium under the same load,
    /// the ũ the runtime corrects.
    Warped,
}

impl Default for TrainDataConfig {
    fn default() -> Self {
        Self {
            directional_poses: 64,
            circular_poses: 0,
            steps_per_field: 16,
            small_poses: 0,
            max_displacement: 2.0,
            max_rotation: std::f64::consts::FRAC_PI_2,
            seed: 0,
            full_sphere: false,
            surface_only: false,
            min_relative_change: 1e-3,
            max_branch_jump: f64::INFINITY,
            ramp: Ramp::Linear,
            // 100, not the solver's 50: StVK at ν = 0.45 under large bending needs up to ~45
            // iterations (indefinite tangents), and a solve that runs out of iterations falls
            // into the solver's load cutting, which from a warm start can crawl for minutes.
            newton: NewtonOptions {
                max_iterations: 100,
                ..NewtonOptions::default()
            },
        }
    }
}

/// One force field of the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldPlan {
    /// Its geometry (mesh coordinates).
    pub shape: FieldShape,
    /// Index into [`Body::poisson`].
    pub poisson_index: usize,
    /// Poses along its ramp.
    pub steps: usize,
}

/// The fields for a configuration: directional ones first, then circular, each kind's poses
/// spread over ⌈poses / steps_per_field⌉ fields as evenly as possible, ν assigned round-robin.
pub fn plan_fields(
    cfg: &TrainDataConfig,
    poisson_count: usize,
    axis_point: [f64; 3],
) -> Vec<FieldPlan> {
    let spread = |poses: usize| -> Vec<usize> {
        if poses == 0 || cfg.steps_per_field == 0 {
            return Vec::new();
        }
        let n = poses.div_ceil(cfg.steps_per_field);
        (0..n)
            .map(|j| poses / n + usize::from(j < poses % n))
            .collect()
    };
    let dir_steps = spread(cfg.directional_poses);
    let circ_steps = spread(cfg.circular_poses);
    let dirs = fields::directional_directions(cfg.seed, dir_steps.len(), cfg.full_sphere);
    let axes = fields::circular_axes(cfg.seed, circ_steps.len(), cfg.full_sphere);
    let pc = poisson_count.max(1);
    let mut plan: Vec<FieldPlan> = dirs
        .into_iter()
        .zip(dir_steps)
        .enumerate()
        .map(|(j, (direction, steps))| FieldPlan {
            shape: FieldShape::Directional { direction },
            poisson_index: j % pc,
            steps,
        })
        .collect();
    plan.extend(
        axes.into_iter()
            .zip(circ_steps)
            .enumerate()
            .map(|(j, (axis, steps))| FieldPlan {
                shape: FieldShape::Circular {
                    point: axis_point,
                    axis,
                },
                poisson_index: j % pc,
                steps,
            }),
    );
    plan
}

/// R K ũ over the full DOF vector (eq. 7's right-hand side): K ũ over the free DOFs, each
/// node's 3-vector rotated by R_i; zero at anchored DOFs (where the anchor reacts).
pub fn rotated_linear_force(model: &Model, rotations: &[Matrix3<f64>], u_lin: &[f64]) -> Vec<f64> {
    let nf = model.free_dof_count();
    let mut x = vec![0.0; nf];
    let mut y = vec![0.0; nf];
    model.restrict(u_lin, &mut x);
    model.rest_stiffness_mul(&x, &mut y);
    let mut f = vec![0.0; model.dof_count()];
    model.extend(&y, &mut f);
    let fixed = model.fixed_dofs();
    for (i, r) in rotations.iter().enumerate() {
        let v = r * Vector3::new(f[3 * i], f[3 * i + 1], f[3 * i + 2]);
        for k in 0..3 {
            f[3 * i + k] = if fixed[3 * i + k] { 0.0 } else { v[k] };
        }
    }
    f
}

/// One registered pose.
#[derive(Debug, Clone)]
pub struct Registration {
    /// R_i = exp([w_i]×) from ũ (eq. 6), per node.
    pub rotations: Vec<Matrix3<f64>>,
    /// R K ũ, length 3N.
    pub target_force: Vec<f64>,
    /// The last solve: `u` is the registered displacement if `converged`.
    pub result: StaticResult,
    /// Newton solves run (1, or more with the increment retries).
    pub solves: usize,
}

/// Register the linear displacement `u_lin` (eq. 7): u with f_int(u) = R K ũ, warm-started
/// from `warm = (u_prev, f_prev)`, the last converged pose and its target force (rest and
/// zero if `None`), or from `guess` if given (a predictor; only the first attempt uses it).
/// On failure retries from u_prev in 2, then 4 increments from f_prev to R K ũ.
pub fn register_pose(
    model: &Model,
    data: &StaticNodeData,
    u_lin: &[f64],
    warm: Option<(&[f64], &[f64])>,
    guess: Option<&[f64]>,
    opts: &NewtonOptions,
    increments: &[usize],
) -> Registration {
    let rotations = data.rotations(u_lin);
    let target = rotated_linear_force(model, &rotations, u_lin);
    let zero = vec![0.0; model.dof_count()];
    let (u_prev, f_prev) = warm.unwrap_or((&zero, &zero));
    let opts = NewtonOptions {
        load_steps: 1,
        ..opts.clone()
    };
    let mut solves = 0;
    let mut last = None;
    for &increments in increments {
        let increments = increments.max(1);
        let mut u = match guess {
            Some(g) if increments == 1 => g.to_vec(),
            _ => u_prev.to_vec(),
        };
        let mut ok = true;
        for j in 1..=increments {
            let t = j as f64 / increments as f64;
            let f: Vec<f64> = if j == increments {
                target.clone()
            } else {
                f_prev
                    .iter()
                    .zip(&target)
                    .map(|(a, b)| a + t * (b - a))
                    .collect()
            };
            let r = solve_static(model, &f, &opts, Some(&u));
            solves += 1;
            ok = r.converged;
            u.clone_from(&r.u);
            last = Some(r);
            if !ok {
                break;
            }
        }
        if ok {
            break;
        }
    }
    // The loop body runs at least once, so `last` is set; the fallback only avoids a panic path.
    let result = last.unwrap_or_else(|| solve_static(model, &target, &opts, Some(u_prev)));
    Registration {
        rotations,
        target_force: target,
        result,
        solves,
    }
}

/// The smallest pose of a ramp with small poses, as a fraction of its end.
pub const SMALLEST_POSE: f64 = 1.0 / 256.0;

/// The fractions of the ramp's end at which a ramp of `steps` poses registers: with `small`
/// = 0 the linear k / steps; otherwise `small` poses geometrically spaced from
/// [`SMALLEST_POSE`] up to (excluding) the first linear step 1 / (steps − small), then the
/// linear k / (steps − small). So small loads — where the network's error is measured
/// against a tiny δu — are in the data. `small` is clamped to `steps − 1`.
pub fn ramp_fractions(steps: usize, small: usize) -> Vec<f64> {
    let small = small.min(steps.saturating_sub(1));
    let linear = steps - small;
    let first = 1.0 / linear as f64;
    let ratio = (first / SMALLEST_POSE).max(1.0);
    let mut f: Vec<f64> = (0..small)
        .map(|j| SMALLEST_POSE * ratio.powf(j as f64 / small as f64))
        .collect();
    f.extend((1..=linear).map(|k| k as f64 / linear as f64));
    f
}

/// Load increments of a registration from the last pose: one (from the secant guess), then
/// 2 and 4 if that does not converge.
const FIRST_INCREMENTS: [usize; 3] = [1, 2, 4];
/// Load increments of the re-solve of a pose that left the branch: small steps from the last
/// pose, so that Newton follows the equilibrium it starts on.
const RESOLVE_INCREMENTS: [usize; 2] = [4, 8];
/// The branch-jump threshold `train-data` uses for StVK, the law with several equilibria
/// under the training loads (module doc, "Branches"); the check is off for the others.
pub const STVK_MAX_BRANCH_JUMP: f64 = 0.5;

/// How far the registered `u` left the secant continuation `guess` of the poses before,
/// relative to its step from the last pose `u_prev`: ‖u − guess‖ / ‖u − u_prev‖. Small along a
/// smooth branch (the continuation's error is second order in the step), about 1 or more
/// where the solve jumped to another equilibrium.
pub fn branch_jump(u: &[f64], u_prev: &[f64], guess: &[f64]) -> f64 {
    let dist = |a: &[f64], b: &[f64]| -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt()
    };
    let step = dist(u, u_prev);
    if step == 0.0 {
        return 0.0;
    }
    dist(u, guess) / step
}

/// The pairs of one field.
#[derive(Debug, Clone, Default)]
pub struct FieldOutput {
    /// Row-major features, 7 per pair.
    pub features: Vec<f32>,
    /// Row-major aligned targets δu, 3 per pair.
    pub targets: Vec<f32>,
    /// Pairs of each kept pose, in order.
    pub pose_pairs: Vec<usize>,
    /// Poses attempted.
    pub attempted: usize,
    /// Poses skipped by the relative-change rule.
    pub skipped: usize,
    /// Poses dropped because registration failed.
    pub failed: usize,
    /// Poses dropped because their registration stayed off the ramp's branch.
    pub off_branch: usize,
    /// Poses that left the branch and came back to it when re-solved in small increments.
    pub resolved: usize,
    /// Poses dropped because their warped equilibrium did not converge ([`Ramp::Warped`]).
    pub unwarped: usize,
    /// The branch jump of each pose that had a secant continuation, in ramp order.
    pub jumps: Vec<f64>,
    /// Newton solves run.
    pub solves: usize,
    /// Newton iterations, summed.
    pub newton_iterations: usize,
}

/// Everything the ramp of one field needs.
#[derive(Debug)]
pub struct Context<'a> {
    /// The model of each ν.
    pub models: &'a [Model],
    /// Poisson's ratio of each model.
    pub poisson: &'a [f64],
    /// Static per-node data (shared by all models: same mesh and anchors).
    pub data: &'a StaticNodeData,
    /// The nodes that give pairs.
    pub nodes: &'a [usize],
    /// The configuration.
    pub config: &'a TrainDataConfig,
}

/// Run one field's ramp: linear solve, then per pose eq. 6, eq. 7 and the pairs.
/// `progress` advances by one per attempted pose.
///
/// # Errors
/// [`TrainDataError::NoForce`] if the field does not load any free node;
/// [`TrainDataError::Singular`] if K0 does not factor.
pub fn run_field(
    ctx: &Context<'_>,
    index: usize,
    plan: &FieldPlan,
    progress: &dyn Progress,
) -> Result<FieldOutput, TrainDataError> {
    let model = &ctx.models[plan.poisson_index];
    let nu = ctx.poisson[plan.poisson_index];
    let data = ctx.data;
    let f_hat = fields::unit_force(model, &plan.shape);
    let mut free = vec![0.0; model.free_dof_count()];
    model.restrict(&f_hat, &mut free);
    if free.iter().all(|&v| v == 0.0) {
        return Err(TrainDataError::NoForce { field: index });
    }
    let mut chol = SparseCholesky::new(model).ok_or(TrainDataError::Singular)?;
    chol.factorize(model, model.rest_stiffness().val())
        .map_err(|_| TrainDataError::Singular)?;
    let u_dir = linear_response(model, &mut chol, &f_hat);
    let peak = u_dir
        .chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]).norm())
        .fold(0.0, f64::max)
        / data.sphere_radius;
    if !(peak.is_finite() && peak > 0.0) {
        return Err(TrainDataError::NoForce { field: index });
    }
    let peak_w = (0..data.node_count())
        .map(|i| data.rotation_vector(i, &u_dir).norm())
        .fold(0.0, f64::max);
    let mut scale = ctx.config.max_displacement / peak;
    if peak_w * scale > ctx.config.max_rotation {
        scale = ctx.config.max_rotation / peak_w;
    }
    let potential = data.potential(&plan.shape);
    let digression = data.digression(&plan.shape);

    let mut out = FieldOutput::default();
    let mut warm: Option<(Vec<f64>, Vec<f64>)> = None;
    // The pose before the warm start, for the secant predictor.
    let mut before: Option<(Vec<f64>, f64)> = None;
    let mut last_t = 0.0;
    let mut last_kept: Option<Vec<f64>> = None;
    // The warped ramp's last equilibrium and its load factor, the next fixed point's start.
    let mut warped_prev: Option<(Vec<f64>, f64)> = None;
    for fraction in ramp_fractions(plan.steps, ctx.config.small_poses) {
        out.attempted += 1;
        let lambda = scale * fraction;
        let mut u_lin: Vec<f64> = u_dir.iter().map(|v| v * lambda).collect();
        if ctx.config.ramp == Ramp::Warped {
            let start = match &warped_prev {
                Some((u, l)) => u.iter().map(|v| v * lambda / l).collect(),
                None => u_lin.clone(),
            };
            let f: Vec<f64> = f_hat.iter().map(|v| v * lambda).collect();
            let mut solve = |b: &[f64]| linear_response(model, &mut chol, b);
            let w = warping::relax(data, &mut solve, &f, start, true);
            if !w.converged {
                out.unwarped += 1;
                progress.advance(1);
                continue;
            }
            warped_prev = Some((w.u.clone(), lambda));
            u_lin = w.u;
        }
        if let Some(prev) = &last_kept {
            let num: f64 = u_lin.iter().zip(prev).map(|(a, b)| (a - b) * (a - b)).sum();
            let den: f64 = u_lin.iter().map(|a| a * a).sum();
            if num.sqrt() < ctx.config.min_relative_change * den.sqrt() {
                out.skipped += 1;
                progress.advance(1);
                continue;
            }
        }
        // Secant predictor along the ramp: u ≈ u_prev + (λ − λ_prev)/(λ_prev − λ_before) ·
        // (u_prev − u_before). It saves Newton iterations; the solve converges to the
        // equilibrium near the previous pose either way (falling back to u_prev on failure).
        let guess: Option<Vec<f64>> = match (&warm, &before) {
            (Some((u_prev, _)), Some((u_before, t_before))) if last_t > *t_before => {
                let c = (lambda - last_t) / (last_t - t_before);
                Some(
                    u_prev
                        .iter()
                        .zip(u_before)
                        .map(|(a, b)| a + c * (a - b))
                        .collect(),
                )
            }
            _ => None,
        };
        let from = warm.as_ref().map(|(u, f)| (u.as_slice(), f.as_slice()));
        let mut reg = register_pose(
            model,
            data,
            &u_lin,
            from,
            guess.as_deref(),
            &ctx.config.newton,
            &FIRST_INCREMENTS,
        );
        out.solves += reg.solves;
        out.newton_iterations += reg.result.newton_iterations;
        if let (Some(g), Some((u_prev, _)), true) = (&guess, &warm, reg.result.converged) {
            let jump = branch_jump(&reg.result.u, u_prev, g);
            out.jumps.push(jump);
            if jump > ctx.config.max_branch_jump {
                let again = register_pose(
                    model,
                    data,
                    &u_lin,
                    from,
                    None,
                    &ctx.config.newton,
                    &RESOLVE_INCREMENTS,
                );
                out.solves += again.solves;
                out.newton_iterations += again.result.newton_iterations;
                let jump_again = branch_jump(&again.result.u, u_prev, g);
                if again.result.converged && jump_again <= ctx.config.max_branch_jump {
                    out.resolved += 1;
                    reg = again;
                } else {
                    out.off_branch += 1;
                    progress.advance(1);
                    continue;
                }
            }
        }
        let pairs = reg
            .result
            .converged
            .then(|| pose_pairs(ctx, &u_lin, &reg.result.u, &potential, &digression, nu));
        match pairs {
            Some(Some((f, t))) => {
                out.pose_pairs.push(t.len() / TARGET_COUNT);
                out.features.extend(f);
                out.targets.extend(t);
                if let Some((u_prev, _)) = warm.take() {
                    before = Some((u_prev, last_t));
                }
                warm = Some((reg.result.u, reg.target_force));
                last_t = lambda;
                last_kept = Some(u_lin);
            }
            _ => out.failed += 1,
        }
        progress.advance(1);
    }
    Ok(out)
}

/// The pairs of one registered pose, or `None` if any value is not finite (then the pose is
/// dropped as failed: nothing non-finite is ever written).
fn pose_pairs(
    ctx: &Context<'_>,
    u_lin: &[f64],
    u: &[f64],
    potential: &[f64],
    digression: &[f64],
    nu: f64,
) -> Option<(Vec<f32>, Vec<f32>)> {
    let data = ctx.data;
    let mut f = Vec::with_capacity(FEATURE_COUNT * ctx.nodes.len());
    let mut t = Vec::with_capacity(TARGET_COUNT * ctx.nodes.len());
    for &i in ctx.nodes {
        let (x, al) = data.node_features(i, u_lin, potential[i], digression[i], nu);
        let du = Vector3::new(
            u[3 * i] - u_lin[3 * i],
            u[3 * i + 1] - u_lin[3 * i + 1],
            u[3 * i + 2] - u_lin[3 * i + 2],
        );
        let y = data.target(&al, du);
        f.extend(x.iter().map(|&v| v as f32));
        t.extend(y.iter().map(|&v| v as f32));
    }
    (f.iter().chain(&t).all(|v| v.is_finite())).then_some((f, t))
}

/// One split of the data set.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Split {
    /// Row-major, [`FEATURE_COUNT`] per row.
    pub features: Vec<f32>,
    /// Row-major, [`TARGET_COUNT`] per row.
    pub targets: Vec<f32>,
    /// Poses in this split.
    pub poses: usize,
}

impl Split {
    /// Number of pairs.
    pub fn rows(&self) -> usize {
        self.targets.len() / TARGET_COUNT
    }
}

/// Counts of a generation run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stats {
    /// Force fields run.
    pub fields: usize,
    /// Poses attempted.
    pub attempted: usize,
    /// Poses kept (registered and written).
    pub poses: usize,
    /// Poses skipped by the relative-change rule.
    pub skipped: usize,
    /// Poses dropped: registration did not converge.
    pub failed_registrations: usize,
    /// Poses dropped: the registration left the ramp's equilibrium branch and stayed off it.
    pub off_branch: usize,
    /// Poses that left the branch and were re-solved onto it.
    pub branch_resolves: usize,
    /// Poses dropped: their warped equilibrium did not converge ([`Ramp::Warped`]).
    pub unwarped: usize,
    /// The branch jump of every pose that had a secant continuation (module doc,
    /// "Branches"), in field order, measured whether or not the check is on.
    pub branch_jumps: Vec<f64>,
    /// Newton solves (retries included).
    pub solves: usize,
    /// Newton iterations.
    pub newton_iterations: usize,
    /// Nodes giving pairs per pose.
    pub nodes_per_pose: usize,
}

impl Stats {
    /// The median, 90th percentile and maximum of [`Stats::branch_jumps`] (`None` without
    /// any).
    pub fn branch_jump_quantiles(&self) -> Option<[f64; 3]> {
        let mut j = self.branch_jumps.clone();
        j.sort_by(f64::total_cmp);
        let at = |q: f64| j[((j.len() - 1) as f64 * q).round() as usize];
        (!j.is_empty()).then(|| [at(0.5), at(0.9), at(1.0)])
    }
}

/// A generated data set.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingSet {
    /// The training split.
    pub train: Split,
    /// The validation split.
    pub validation: Split,
    /// The test split.
    pub test: Split,
    /// Per-feature minimum over the training split (the range the network is fit on).
    pub feature_min: [f32; FEATURE_COUNT],
    /// Per-feature maximum over the training split.
    pub feature_max: [f32; FEATURE_COUNT],
    /// Counts.
    pub stats: Stats,
    /// The plan that produced it.
    pub plan: Vec<FieldPlan>,
    /// The unit bounding sphere's radius in mesh units (targets × radius = mesh units).
    pub sphere_radius: f64,
    /// Its centre (mesh coordinates).
    pub sphere_center: [f64; 3],
}

/// Generate the data set (see the module doc), reported to `progress` as one stage,
/// `"MATERIAL registration"`, of [`TrainDataConfig::directional_poses`] +
/// [`TrainDataConfig::circular_poses`] steps, one per attempted pose.
///
/// # Errors
/// [`TrainDataError`]: invalid configuration or material, a model or static data that cannot
/// be built, a field without force, or no pose registered at all.
pub fn generate(
    body: &Body,
    config: &TrainDataConfig,
    progress: &dyn Progress,
) -> Result<TrainingSet, TrainDataError> {
    validate(body, config)?;
    let data = StaticNodeData::from_fixed_dofs(&body.mesh, &body.fixed_dofs)?;
    let models = body
        .poisson
        .iter()
        .map(|&nu| {
            let law = material::make(body.material, body.young, nu)?;
            Ok(Model::new(
                body.mesh.clone(),
                law,
                body.density,
                body.fixed_dofs.clone(),
            )?)
        })
        .collect::<Result<Vec<_>, TrainDataError>>()?;
    let mut nodes: Vec<usize> = (0..body.mesh.node_count())
        .filter(|&i| !data.anchored[i])
        .collect();
    if config.surface_only {
        let surface = boundary_nodes(&body.mesh);
        nodes.retain(|i| surface.binary_search(i).is_ok());
    }
    if nodes.is_empty() {
        return Err(TrainDataError::Config(
            "no node without anchored DOFs gives training pairs".into(),
        ));
    }
    let plan = plan_fields(config, body.poisson.len(), data.anchor_centroid_mesh());
    let ctx = Context {
        models: &models,
        poisson: &body.poisson,
        data: &data,
        nodes: &nodes,
        config,
    };
    progress.start(
        &format!("{} registration", body.material),
        Some((config.directional_poses + config.circular_poses) as u64),
    );
    // One rayon task per field; results are collected in plan order (deterministic).
    let outputs = plan
        .par_iter()
        .enumerate()
        .map(|(j, p)| run_field(&ctx, j, p, progress))
        .collect::<Result<Vec<_>, _>>();
    progress.finish();
    let outputs = outputs?;
    let mut set = TrainingSet {
        train: Split::default(),
        validation: Split::default(),
        test: Split::default(),
        feature_min: [0.0; FEATURE_COUNT],
        feature_max: [0.0; FEATURE_COUNT],
        stats: Stats {
            fields: plan.len(),
            nodes_per_pose: nodes.len(),
            ..Stats::default()
        },
        plan,
        sphere_radius: data.sphere_radius,
        sphere_center: data.sphere_center,
    };
    let mut pose = 0usize;
    for out in &outputs {
        let s = &mut set.stats;
        s.attempted += out.attempted;
        s.skipped += out.skipped;
        s.failed_registrations += out.failed;
        s.off_branch += out.off_branch;
        s.unwarped += out.unwarped;
        s.branch_resolves += out.resolved;
        s.branch_jumps.extend_from_slice(&out.jumps);
        s.solves += out.solves;
        s.newton_iterations += out.newton_iterations;
        let mut row = 0;
        for &n in &out.pose_pairs {
            let (test, validation) = split_slots(config.seed, pose / 8);
            let split = match pose % 8 {
                r if r == test => &mut set.test,
                r if r == validation => &mut set.validation,
                _ => &mut set.train,
            };
            split
                .features
                .extend_from_slice(&out.features[FEATURE_COUNT * row..FEATURE_COUNT * (row + n)]);
            split
                .targets
                .extend_from_slice(&out.targets[TARGET_COUNT * row..TARGET_COUNT * (row + n)]);
            split.poses += 1;
            row += n;
            pose += 1;
        }
    }
    set.stats.poses = pose;
    if pose == 0 {
        return Err(TrainDataError::Empty {
            failed: set.stats.failed_registrations,
        });
    }
    let (lo, hi) = feature_range(&set.train.features);
    set.feature_min = lo;
    set.feature_max = hi;
    Ok(set)
}

/// The slots (test, validation), distinct, in 0..8, of block `block` of eight kept poses.
pub fn split_slots(seed: u64, block: usize) -> (usize, usize) {
    // Mix the block into the seed, then draw (hash of a counter: no state to carry).
    let mut rng =
        fields::SplitMix64::new(seed ^ (block as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    let test = (rng.next_u64() % 8) as usize;
    let validation = (test + 1 + (rng.next_u64() % 7) as usize) % 8;
    (test, validation)
}

/// Per-column minimum and maximum of row-major feature rows (zeros for no rows).
pub fn feature_range(features: &[f32]) -> ([f32; FEATURE_COUNT], [f32; FEATURE_COUNT]) {
    let mut lo = [f32::INFINITY; FEATURE_COUNT];
    let mut hi = [f32::NEG_INFINITY; FEATURE_COUNT];
    for row in features.chunks_exact(FEATURE_COUNT) {
        for k in 0..FEATURE_COUNT {
            lo[k] = lo[k].min(row[k]);
            hi[k] = hi[k].max(row[k]);
        }
    }
    if features.is_empty() {
        return ([0.0; FEATURE_COUNT], [0.0; FEATURE_COUNT]);
    }
    (lo, hi)
}

fn validate(body: &Body, c: &TrainDataConfig) -> Result<(), TrainDataError> {
    let bad = |m: &str| Err(TrainDataError::Config(m.to_string()));
    if body.poisson.is_empty() {
        return bad("at least one Poisson's ratio is needed");
    }
    if c.directional_poses + c.circular_poses == 0 {
        return bad("nothing to generate: ask for directional and/or circular poses");
    }
    if c.steps_per_field == 0 {
        return bad("steps per field must be at least 1");
    }
    if !(c.max_displacement.is_finite() && c.max_displacement > 0.0) {
        return bad("the ramp's final max |ũ| must be positive and finite");
    }
    if !(c.max_rotation.is_finite() && c.max_rotation > 0.0) {
        return bad("the ramp's final max |w| must be positive and finite");
    }
    if !(c.min_relative_change.is_finite() && c.min_relative_change >= 0.0) {
        return bad("the minimum relative change must be non-negative and finite");
    }
    if c.max_branch_jump.is_nan() || c.max_branch_jump <= 0.0 {
        return bad("the branch jump threshold must be positive (infinite turns the check off)");
    }
    if !(c.newton.rel_tol.is_finite() && c.newton.rel_tol > 0.0) {
        return bad("the Newton tolerance must be positive and finite");
    }
    Ok(())
}

#[cfg(test)]
mod tests;
