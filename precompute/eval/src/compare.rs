//! One quasi-static case, every method side by side against the nonlinear truth (ARCHITECTURE.md
//! "Numbers the project reports about itself"); what `deepwarp compare` runs.
//!
//! - `truth`: the nonlinear static equilibrium f_int(u) = f (load-stepped Newton).
//! - `linear`: the full linear static solution K ũ = f.
//! - `deepwarp`: stiffness warping driven to its static equilibrium, K ũ = Rᵀ(ũ) f (paper §6;
//!   a relaxed fixed point, R_i = exp([w_i]×) from the eq. 6 stencil), then the network
//!   correction u = ũ + δu(features(ũ)) on every free node. This is the **host** evaluation of
//!   the method (f64 features, the `.dwn` file's guarded forward); the runtime's own
//!   correction path is compared against it in its tests.
//! - `modal_warping`, `rotation_strain`: the geometric-warp baselines of paper eqs. 4 and 5
//!   ([`crate::baselines`]) applied to the full linear ũ (not to the warped one: they are the
//!   alternatives to stiffness warping plus the network).
//! - with modes r: `linear_modal` (ũ = Φ Λ⁻¹ Φᵀ f) and `deepwarp_modal` (the same warping
//!   fixed point and correction in the r-mode subspace), `modal_warping_modal` and
//!   `rotation_strain_modal` (the baselines applied to the r-mode ũ), and `deepwarp_runtime`,
//!   `deepwarp_runtime_i16`, `deepwarp_runtime_i8`: the no_std runtime itself (an r-mode asset
//!   with warping and the network) stepped to its static equilibrium; `deepwarp_i16` and
//!   `deepwarp_i8` are the same two runtime results under the evaluation's names.
//!
//! Errors: relative nodal L2 error ‖u − u_truth‖ / ‖u_truth‖ over all nodes
//! ([`crate::metrics::RelativeL2`]), and the worst node's error over the bounding-box diagonal.
//!
//! Times (`ms`): each method's own work after the linear solve it starts from — the
//! baselines' entries are one evaluation; `rotation_strain_setup` is the one-off assembly and
//! factorization of its Laplacian (shared by the full and modal variants).

use crate::baselines::{RotationStrain, modal_warping};
use crate::error::{EvalError, invalid};
use crate::metrics::{RelativeL2, diagonal, max_displacement};
use crate::storage::{instance, model_of};
use deepwarp_fem::fem::{Model, SparseCholesky};
use deepwarp_fem::load::{self, Load};
use deepwarp_fem::modal::{self, ModalOptions};
use deepwarp_fem::progress::Progress;
use deepwarp_fem::solver::{self, NewtonOptions};
use deepwarp_learn::asset::{Damping, FullModalData, ModalAsset, ModelModes};
use deepwarp_learn::features::{FieldShape, StaticNodeData, rotation};
use deepwarp_learn::net::{self, CorrectionBase, NetFile, WeightKind};
use deepwarp_learn::warping::{self, Warped};
use deepwarp_runtime::{Load as RuntimeLoad, PhiPrecision};
use nalgebra::Vector3;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

/// Solves K x = b on the free DOFs: either the factorized full K or r modes.
enum LinearSolve<'m> {
    Full(SparseCholesky<'m>),
    Modal {
        phi: faer::Mat<f64>,
        lambda: Vec<f64>,
    },
}

impl LinearSolve<'_> {
    fn solve(&mut self, b: &mut [f64]) {
        match self {
            LinearSolve::Full(c) => c.solve_in_place(b),
            LinearSolve::Modal { phi, lambda } => {
                let r = lambda.len();
                let mut q = vec![0.0; r];
                for (j, qj) in q.iter_mut().enumerate() {
                    let col = phi.col(j);
                    let s: f64 = (0..b.len()).map(|k| col[k] * b[k]).sum();
                    *qj = s / lambda[j];
                }
                for (k, bk) in b.iter_mut().enumerate() {
                    *bk = (0..r).map(|j| phi[(k, j)] * q[j]).sum();
                }
            }
        }
    }
}

/// ũ (full length) for a free-DOF load.
fn linear_response(model: &Model, solver: &mut LinearSolve<'_>, f: &[f64]) -> Vec<f64> {
    let mut b = vec![0.0; model.free_dof_count()];
    model.restrict(f, &mut b);
    solver.solve(&mut b);
    let mut u = vec![0.0; model.dof_count()];
    model.extend(&b, &mut u);
    u
}

/// Stages of the gradual loading that follows a fixed point which did not converge.
const WARP_STAGES: usize = 16;

/// Stiffness warping at static equilibrium: ũ = K⁻¹ Rᵀ(ũ) f.
///
/// First by a fixed point relaxed by ½ from the linear answer, which converges in under 100
/// iterations wherever the warped system has one equilibrium near that answer. Where it does
/// not converge within [`warping::WARP_CAP`] (large rotations: the warped system may have several
/// equilibria and the iteration cycles among them), the load is applied again from rest in
/// [`WARP_STAGES`] equal steps, each stage starting from the last one's equilibrium and halving
/// its relaxation whenever the change grows: the branch a body follows as it is loaded.
fn warped_equilibrium(
    model: &Model,
    data: &StaticNodeData,
    solver: &mut LinearSolve<'_>,
    f: &[f64],
) -> Warped {
    let start = linear_response(model, solver, f);
    let first = relax(model, data, solver, f, start, false);
    if first.converged {
        return first;
    }
    let mut u = vec![0.0; model.dof_count()];
    let mut iterations = first.iterations;
    let mut converged = false;
    for k in 1..=WARP_STAGES {
        let s = k as f64 / WARP_STAGES as f64;
        let fk: Vec<f64> = f.iter().map(|x| s * x).collect();
        let stage = relax(model, data, solver, &fk, u, true);
        iterations += stage.iterations;
        converged = stage.converged;
        u = stage.u;
    }
    Warped {
        u,
        iterations,
        converged,
    }
}

fn warn_unconverged(progress: &dyn Progress, name: &str, w: &Warped) {
    if !w.converged {
        progress.warn(&format!(
            "the stiffness-warped equilibrium of {name} did not converge in {} iterations; \
             warped_linear and {name} are scored at the last iterate",
            w.iterations
        ));
    }
}

/// The relaxed fixed point of [`warping::relax`] with `solver` as K⁻¹.
fn relax(
    model: &Model,
    data: &StaticNodeData,
    solver: &mut LinearSolve<'_>,
    f: &[f64],
    u: Vec<f64>,
    adaptive: bool,
) -> Warped {
    warping::relax(
        data,
        &mut |b: &[f64]| linear_response(model, solver, b),
        f,
        u,
        adaptive,
    )
}

/// u = base + δu on every free node: the base ũ, or modal warping's W_MW(w) ũ for a network
/// trained on it (as the runtime).
fn corrected(
    model: &Model,
    data: &StaticNodeData,
    net: &NetFile,
    u_lin: &[f64],
    shape: &FieldShape,
    poisson: f64,
) -> Vec<f64> {
    let p = data.potential(shape);
    let d = data.digression(shape);
    let mut u = u_lin.to_vec();
    for i in 0..model.mesh().node_count() {
        if data.anchored[i] {
            continue;
        }
        let (x, align) = data.node_features(i, u_lin, p[i], d[i], poisson);
        let x32 = x.map(|v| v as f32);
        // The base the correction is added to, which stands where the network gives none.
        let mut du = Vector3::zeros();
        if net.base == CorrectionBase::ModalWarping {
            let ui = Vector3::new(u_lin[3 * i], u_lin[3 * i + 1], u_lin[3 * i + 2]);
            du += rotation::modal_warp_delta(&ui, &data.rotation_vector(i, u_lin));
        }
        if let Some(y) = net.forward(&x32) {
            du += data.correction(&align, Vector3::new(y[0], y[1], y[2]));
        }
        for k in 0..3 {
            u[3 * i + k] += du[k];
        }
    }
    u
}

/// The runtime's corrected static answer on every node for the all-output, all-stored asset
/// cut from `full` with warping and the network (see [`runtime_equilibrium`]).
fn runtime_static(
    full: &FullModalData<'_>,
    outputs: &[usize],
    data: &StaticNodeData,
    net_file: &NetFile,
    kind: WeightKind,
    f: &[f64],
    poisson: f64,
) -> Result<(Vec<f64>, usize), EvalError> {
    let file = net::requantize(net_file.clone(), kind)?;
    let asset = full
        .asset_for(outputs, Damping::PerMode(Vec::new()), true)?
        .with_net(data, poisson, file.to_bytes()?)?;
    // All nodes are output and stored in mesh order, so the stored-node forces are f itself.
    let forces: Vec<f32> = f.iter().map(|&x| x as f32).collect();
    let (out, steps) = runtime_equilibrium(asset, PhiPrecision::F32, RuntimeLoad::forces(&forces))?;
    Ok((out.iter().map(|&x| f64::from(x)).collect(), steps))
}

/// The static equilibrium of `asset` under `load` as the runtime itself reaches it, with Φ
/// stored in `phi`: its damping replaced by critical damping of every mode (c_j = 2ω_j) and
/// stepped with h = 2/ω_max — where Newmark's trapezoidal map sends the stiffest mode's
/// transient to zero in one step — until the slowest mode has decayed (≈ 30 ω_max/ω_1
/// steps). `Model::step`, so an asset with a network gives the corrected u. Returns the
/// output buffer (3 per output node) and the number of steps.
///
/// # Errors
/// [`EvalError`] when the asset does not encode or the runtime refuses it or a step.
pub(crate) fn runtime_equilibrium(
    mut asset: ModalAsset,
    phi: PhiPrecision,
    load: RuntimeLoad<'_>,
) -> Result<(Vec<f32>, usize), EvalError> {
    let omega: Vec<f64> = asset
        .eigenvalues
        .iter()
        .map(|l| l.max(0.0).sqrt())
        .collect();
    let (Some(&w1), Some(&wmax)) = (omega.first(), omega.last()) else {
        invalid!("an asset without modes has no equilibrium");
    };
    let w1 = w1.max(f64::MIN_POSITIVE);
    asset.damping = Damping::PerMode(omega.iter().map(|w| 2.0 * w).collect());
    let bytes = asset.to_bytes_with(phi)?;
    let owned = model_of(&bytes)?;
    let scene = owned.model();
    let mut words = instance(&scene)?;
    let mut state = words.state(&scene)?;
    let h = (2.0 / wmax) as f32;
    let steps = ((30.0 * wmax / w1).ceil() as usize).clamp(50, 20_000);
    let mut out = vec![0.0f32; scene.output_len()];
    for _ in 0..steps {
        scene
            .step(&mut state, h, load, &mut out)
            .map_err(EvalError::step("runtime step"))?;
    }
    Ok((out, steps))
}

/// Modal warping and rotation-strain warping of `u_lin`, timed into `ms` as
/// `modal_warping{suffix}` and `rotation_strain{suffix}`.
fn baselines(
    data: &StaticNodeData,
    rsw: &mut RotationStrain,
    u_lin: &[f64],
    suffix: &str,
    ms: &mut BTreeMap<String, f64>,
) -> (Vec<f64>, Vec<f64>) {
    let mut u_mw = vec![0.0; u_lin.len()];
    let t = Instant::now();
    modal_warping(data, u_lin, &mut u_mw);
    ms.insert(
        format!("modal_warping{suffix}"),
        t.elapsed().as_secs_f64() * 1e3,
    );
    let mut u_rsw = vec![0.0; u_lin.len()];
    let t = Instant::now();
    rsw.apply(u_lin, &mut u_rsw);
    ms.insert(
        format!("rotation_strain{suffix}"),
        t.elapsed().as_secs_f64() * 1e3,
    );
    (u_mw, u_rsw)
}

/// The case to compare: the truth's model (a nonlinear law) and the linear model of the same
/// body, the loads, the network and the options.
pub struct CompareCase<'a> {
    /// The body with the nonlinear law.
    pub truth_model: &'a Model,
    /// The same body, linear.
    pub lin_model: &'a Model,
    /// The loads (they add up).
    pub loads: &'a [Load],
    /// The network for the material.
    pub net: &'a NetFile,
    /// The network file's path (reported).
    pub net_path: PathBuf,
    /// The i8 network of the runtime's i8 rows (a quantization-aware tuned file); `None`
    /// quantizes [`Self::net`].
    pub net_i8: Option<&'a NetFile>,
    /// Poisson's ratio (a feature of the network).
    pub poisson: f64,
    /// Also the r-mode variants and the runtime.
    pub modes: Option<usize>,
    /// Load increments of the nonlinear truth solve.
    pub load_steps: usize,
}

impl std::fmt::Debug for CompareCase<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CompareCase")
            .field("nodes", &self.lin_model.mesh().node_count())
            .field("loads", &self.loads)
            .field("net_path", &self.net_path)
            .field("poisson", &self.poisson)
            .field("modes", &self.modes)
            .field("load_steps", &self.load_steps)
            .finish_non_exhaustive()
    }
}

/// The comparison as the one JSON object `deepwarp compare --json` writes. Fields are declared
/// in alphabetical order, the order the keys are written in; names are a contract.
#[derive(Debug, Clone, Serialize)]
pub struct CompareReport {
    /// The truth's material law.
    pub material: &'static str,
    /// The truth's largest nodal displacement.
    pub max_displacement_truth: f64,
    /// Each method's worst node error over the bounding-box diagonal.
    pub max_node_error: BTreeMap<String, f64>,
    /// Modes r of the modal variants.
    pub modes: Option<usize>,
    /// Each method's own work, ms.
    pub ms: BTreeMap<String, f64>,
    /// The network file.
    pub net: PathBuf,
    /// Each method's relative L2 error.
    pub relative_error: BTreeMap<String, f64>,
    /// Whether the truth converged.
    pub truth_converged: bool,
    /// The truth's Newton iterations.
    pub truth_newton_iterations: usize,
    /// The truth's principal stretches over every element: how far from the rest state, and
    /// whether compressed or inverted, its equilibrium is.
    pub truth_stretches: Stretches,
    /// Whether each host warped equilibrium (`deepwarp`, `deepwarp_modal`) converged; one that
    /// did not leaves its method's error against the last iterate.
    pub warping_converged: BTreeMap<String, bool>,
    /// Fixed-point iterations of the warped equilibria, and runtime steps of the runtime runs.
    pub warping_fixed_point_iterations: BTreeMap<String, usize>,
}

/// The range of the principal stretches (the singular values of F) over every element of a
/// displaced body, and the smallest det F (negative for an inverted element).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stretches {
    /// Elements with det F ≤ 0 (inverted or flattened).
    pub inverted: usize,
    /// The largest principal stretch.
    pub max: f64,
    /// The smallest principal stretch.
    pub min: f64,
    /// The smallest det F.
    pub min_det_f: f64,
}

impl Stretches {
    /// Over every element of `model` under the full displacement `u`.
    pub fn of(model: &Model, u: &[f64]) -> Self {
        let mut s = Self {
            inverted: 0,
            max: f64::NEG_INFINITY,
            min: f64::INFINITY,
            min_det_f: f64::INFINITY,
        };
        for t in 0..model.mesh().tet_count() {
            let f = model.deformation_gradient(t, u);
            for &v in f.singular_values().iter() {
                s.max = s.max.max(v);
                s.min = s.min.min(v);
            }
            let det = f.determinant();
            s.min_det_f = s.min_det_f.min(det);
            s.inverted += usize::from(det <= 0.0 || det.is_nan());
        }
        s
    }
}

/// Solves the case with every method and scores each against the nonlinear truth.
///
/// # Errors
/// [`EvalError`] for a linear truth material, zero modes, a load with zero resultant, a
/// stiffness that is not positive definite, the eigensolve, or a refused runtime step.
pub fn compare(c: &CompareCase<'_>, progress: &dyn Progress) -> Result<CompareReport, EvalError> {
    let (lin_model, net) = (c.lin_model, c.net);
    let kind = c.truth_model.material().kind();
    if c.modes == Some(0) {
        invalid!("--modes must be at least 1");
    }
    let f = load::assemble(c.loads, lin_model.mesh().nodes(), lin_model.lumped_mass())?;
    let total: Vector3<f64> = f
        .chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .sum();
    if total.norm() == 0.0 {
        invalid!("the load has zero resultant: no field direction for the features");
    }
    let shape = FieldShape::Directional {
        direction: total.normalize().into(),
    };
    let data = StaticNodeData::from_fixed_dofs(lin_model.mesh(), lin_model.fixed_dofs())?;
    if let Some(w) = net.hold_warning(&data) {
        progress.warn(&w);
    }
    let diagonal = diagonal(lin_model.mesh().bbox());

    let mut ms = BTreeMap::new();
    let mut results: Vec<(&str, Vec<f64>)> = Vec::new();
    let t = Instant::now();
    progress.start("truth (nonlinear static)", None);
    let truth = solver::solve_static(
        c.truth_model,
        &f,
        &NewtonOptions {
            load_steps: c.load_steps.max(1),
            ..NewtonOptions::default()
        },
        None,
    );
    progress.finish();
    ms.insert("truth".into(), t.elapsed().as_secs_f64() * 1e3);

    let t = Instant::now();
    let mut full = LinearSolve::Full(
        SparseCholesky::new(lin_model)
            .ok_or_else(|| EvalError::Invalid("symbolic factorization failed".into()))?,
    );
    if let LinearSolve::Full(ch) = &mut full {
        ch.factorize(lin_model, lin_model.rest_stiffness().val())
            .map_err(|_| EvalError::Invalid("the stiffness is not positive definite".into()))?;
    }
    let u_lin = linear_response(lin_model, &mut full, &f);
    ms.insert("linear".into(), t.elapsed().as_secs_f64() * 1e3);

    let t = Instant::now();
    let mut rsw = RotationStrain::new(lin_model, &data.anchored)?;
    ms.insert(
        "rotation_strain_setup".into(),
        t.elapsed().as_secs_f64() * 1e3,
    );
    let (u_mw, u_rsw) = baselines(&data, &mut rsw, &u_lin, "", &mut ms);
    results.push(("linear", u_lin));
    results.push(("modal_warping", u_mw));
    results.push(("rotation_strain", u_rsw));

    let t = Instant::now();
    let w = warped_equilibrium(lin_model, &data, &mut full, &f);
    warn_unconverged(progress, "deepwarp", &w);
    let u_dw = corrected(lin_model, &data, net, &w.u, &shape, c.poisson);
    ms.insert("deepwarp".into(), t.elapsed().as_secs_f64() * 1e3);
    results.push(("warped_linear", w.u));
    results.push(("deepwarp", u_dw));
    let mut fixed_point = BTreeMap::from([("deepwarp".to_string(), w.iterations)]);
    let mut warping_converged = BTreeMap::from([("deepwarp".to_string(), w.converged)]);

    if let Some(r) = c.modes {
        let t = Instant::now();
        progress.start(&format!("{r} linear modes"), None);
        let modes = modal::compute(lin_model, r, &ModalOptions::default())?;
        progress.finish();
        let mut reduced = LinearSolve::Modal {
            phi: modes.vectors.clone(),
            lambda: modes.eigenvalues.clone(),
        };
        let u_m = linear_response(lin_model, &mut reduced, &f);
        ms.insert("linear_modal".into(), t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        let wm = warped_equilibrium(lin_model, &data, &mut reduced, &f);
        warn_unconverged(progress, "deepwarp_modal", &wm);
        let u_mdw = corrected(lin_model, &data, net, &wm.u, &shape, c.poisson);
        ms.insert("deepwarp_modal".into(), t.elapsed().as_secs_f64() * 1e3);
        let (u_mmw, u_mrsw) = baselines(&data, &mut rsw, &u_m, "_modal", &mut ms);
        results.push(("linear_modal", u_m));
        results.push(("deepwarp_modal", u_mdw));
        results.push(("modal_warping_modal", u_mmw));
        results.push(("rotation_strain_modal", u_mrsw));
        fixed_point.insert("deepwarp_modal".into(), wm.iterations);
        warping_converged.insert("deepwarp_modal".into(), wm.converged);

        // The runtime itself (f32, i16, i8 weights): an r-mode asset with warping and the
        // network, stepped to its static equilibrium.
        let buffers = ModelModes::new(lin_model, &modes);
        let full = buffers.view(lin_model, true);
        let outputs: Vec<usize> = (0..lin_model.mesh().node_count()).collect();
        // The quantized results also under the names `deepwarp eval` gives them.
        for (name, kind, alias) in [
            ("deepwarp_runtime", WeightKind::F32, None),
            (
                "deepwarp_runtime_i16",
                WeightKind::I16,
                Some("deepwarp_i16"),
            ),
            ("deepwarp_runtime_i8", WeightKind::I8, Some("deepwarp_i8")),
        ] {
            if net.kind() != WeightKind::F32 && net.kind() != kind {
                continue;
            }
            let t = Instant::now();
            progress.start(name, None);
            let source = match c.net_i8 {
                Some(tuned) if kind == WeightKind::I8 => tuned,
                _ => net,
            };
            let (u, steps) = runtime_static(&full, &outputs, &data, source, kind, &f, c.poisson)?;
            progress.finish();
            let elapsed = t.elapsed().as_secs_f64() * 1e3;
            fixed_point.insert(name.into(), steps);
            if let Some(alias) = alias {
                ms.insert(alias.into(), elapsed);
                results.push((alias, u.clone()));
            }
            ms.insert(name.into(), elapsed);
            results.push((name, u));
        }
    }

    let mut rel = BTreeMap::new();
    let mut worst = BTreeMap::new();
    for (name, u) in &results {
        let mut e = RelativeL2::new();
        e.add(u, &truth.u);
        rel.insert((*name).into(), e.relative());
        worst.insert((*name).into(), e.worst() / diagonal);
    }
    Ok(CompareReport {
        material: kind.name(),
        max_displacement_truth: max_displacement(&truth.u),
        max_node_error: worst,
        modes: c.modes,
        ms,
        net: c.net_path.clone(),
        relative_error: rel,
        truth_converged: truth.converged,
        truth_newton_iterations: truth.newton_iterations,
        truth_stretches: Stretches::of(c.truth_model, &truth.u),
        warping_converged,
        warping_fixed_point_iterations: fixed_point,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_bodies;
    use deepwarp_fem::material::MaterialKind;
    use deepwarp_learn::warping::{WARP_CAP, unrotated};

    /// The linear test cantilever, its static node data and a downward force of `per_node` on
    /// every node.
    fn cantilever(per_node: f64) -> (Model, StaticNodeData, Vec<f64>) {
        let model = test_bodies::cantilever(MaterialKind::Linear);
        let f: Vec<f64> = (0..model.mesh().node_count())
            .flat_map(|_| [0.0, -per_node, 0.0])
            .collect();
        let data = StaticNodeData::from_fixed_dofs(model.mesh(), model.fixed_dofs()).unwrap();
        (model, data, f)
    }

    /// |K⁻¹ Rᵀ(u) f − u| / |K⁻¹ f|: zero at a warped equilibrium.
    fn residual(
        model: &Model,
        data: &StaticNodeData,
        s: &mut LinearSolve<'_>,
        f: &[f64],
        u: &[f64],
    ) -> f64 {
        let next = linear_response(model, s, &unrotated(data, f, u));
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let d: Vec<f64> = next.iter().zip(u).map(|(a, b)| a - b).collect();
        norm(&d) / norm(&linear_response(model, s, f))
    }

    /// A uniform stretch by a in x stretches every element by a and 1, det F = a; a rigid
    /// rotation by none; the mirror image inverts every element.
    #[test]
    fn stretches_of_known_fields() {
        let model = test_bodies::cantilever(MaterialKind::Linear);
        let x = model.mesh().nodes();
        let field = |map: &dyn Fn([f64; 3]) -> [f64; 3]| -> Vec<f64> {
            x.iter()
                .flat_map(|p| {
                    let q = map(*p);
                    [q[0] - p[0], q[1] - p[1], q[2] - p[2]]
                })
                .collect()
        };
        let near = |a: f64, b: f64| (a - b).abs() < 1e-12;
        let s = Stretches::of(&model, &field(&|p| [1.5 * p[0], p[1], p[2]]));
        assert!(
            near(s.max, 1.5) && near(s.min, 1.0) && near(s.min_det_f, 1.5),
            "{s:?}"
        );
        assert_eq!(s.inverted, 0);
        let (c, n) = (0.6f64, 0.8f64);
        let s = Stretches::of(
            &model,
            &field(&|p| [c * p[0] - n * p[1], n * p[0] + c * p[1], p[2]]),
        );
        assert!(
            near(s.max, 1.0) && near(s.min, 1.0) && near(s.min_det_f, 1.0),
            "{s:?}"
        );
        let s = Stretches::of(&model, &field(&|p| [-p[0], p[1], p[2]]));
        assert!(near(s.min_det_f, -1.0), "{s:?}");
        assert_eq!(s.inverted, model.mesh().tet_count());
    }

    /// At a moderate load the plain fixed point converges and is the answer; at a linear tip
    /// displacement of 3.4 beam lengths it does not, and the gradual loading reaches an
    /// equilibrium the plain iterate is not.
    #[test]
    fn loads_too_large_for_the_plain_fixed_point_are_applied_gradually() {
        for (per_node, plain_converges) in [(10.0, true), (100.0, false)] {
            let (model, data, f) = cantilever(per_node);
            let mut ch = SparseCholesky::new(&model).unwrap();
            ch.factorize(&model, model.rest_stiffness().val()).unwrap();
            let mut s = LinearSolve::Full(ch);
            let start = linear_response(&model, &mut s, &f);
            let plain = relax(&model, &data, &mut s, &f, start, false);
            assert_eq!(plain.converged, plain_converges, "{per_node}");
            let w = warped_equilibrium(&model, &data, &mut s, &f);
            assert!(w.converged, "{per_node}");
            assert!(
                residual(&model, &data, &mut s, &f, &w.u) < 1e-8,
                "{per_node}"
            );
            if plain_converges {
                assert_eq!((w.u, w.iterations), (plain.u, plain.iterations));
            } else {
                assert!(w.iterations > WARP_CAP, "{}", w.iterations);
                assert!(residual(&model, &data, &mut s, &f, &plain.u) > 1e-3);
            }
        }
    }
}
