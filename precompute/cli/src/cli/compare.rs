//! `deepwarp compare`: one quasi-static case, every method side by side against the nonlinear
//! truth (DESIGN.md "Numbers the project reports about itself").
//!
//! - `truth`: the nonlinear static equilibrium f_int(u) = f (load-stepped Newton).
//! - `linear`: the full linear static solution K ũ = f.
//! - `deepwarp`: stiffness warping driven to its static equilibrium, K ũ = Rᵀ(ũ) f (paper §6;
//!   a relaxed fixed point, R_i = exp([w_i]×) from the eq. 6 stencil), then the network
//!   correction u = ũ + δu(features(ũ)) on every free node. This is the **host** evaluation of
//!   the method (f64 features, the `.dwn` file's guarded forward); the runtime's own
//!   correction path is compared against it in its tests.
//! - `modal_warping`, `rotation_strain`: the geometric-warp baselines of paper eqs. 4 and 5
//!   ([`deepwarp_eval::baselines`]) applied to the full linear ũ (not to the warped
//!   one: they are the alternatives to stiffness warping plus the network).
//! - with `--modes R`: `linear_modal` (ũ = Φ Λ⁻¹ Φᵀ f) and `deepwarp_modal` (the same warping
//!   fixed point and correction in the r-mode subspace), `modal_warping_modal` and
//!   `rotation_strain_modal` (the baselines applied to the r-mode ũ), and `deepwarp_runtime`,
//!   `deepwarp_runtime_i16`, `deepwarp_runtime_i8`: the no_std runtime itself (an r-mode asset
//!   with warping and the network) stepped to its static equilibrium; `deepwarp_i16` and
//!   `deepwarp_i8` are the same two runtime results under the evaluation's names.
//!
//! Errors: relative nodal L2 error ‖u − u_truth‖ / ‖u_truth‖ over all nodes, and the worst
//! node's error over the bounding-box diagonal.
//!
//! Times (`ms`): each method's own work after the linear solve it starts from — the
//! baselines' entries are one evaluation; `rotation_strain_setup` is the one-off assembly and
//! factorization of its Laplacian (shared by the full and modal variants).

use super::common::{ModelArgs, RuntimeStorage, check_output, emit_json, max_displacement};
use anyhow::{Result, bail};
use clap::Args;
use deepwarp_eval::baselines::{RotationStrain, modal_warping};
use deepwarp_fem::fem::{Model, SparseCholesky};
use deepwarp_fem::load::{self, Load};
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::modal::{self, ModalOptions};
use deepwarp_fem::solver::{self, NewtonOptions};
use deepwarp_learn::asset::{Damping, FullModalData, ModelModes};
use deepwarp_learn::features::{FieldShape, StaticNodeData};
use deepwarp_learn::net::{NetFile, WeightKind};
use deepwarp_runtime::Load as RuntimeLoad;
use nalgebra::Vector3;
use serde_json::{Map, Value, json};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Load: gravity:GX,GY,GZ or nodes:REGION:FX,FY,FZ. Repeatable; loads add up.
    #[arg(long, required = true, allow_hyphen_values = true)]
    pub load: Vec<String>,
    /// The trained network (.dwn) for the scene's material.
    #[arg(long)]
    pub net: PathBuf,
    /// Also evaluate the r-mode linear and DeepWarp variants.
    #[arg(long)]
    pub modes: Option<usize>,
    /// Load increments of the nonlinear truth solve.
    #[arg(long, default_value_t = 10)]
    pub load_steps: usize,
    /// Write the result as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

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

/// Stiffness warping at static equilibrium: ũ = K⁻¹ Rᵀ(ũ) f, by a relaxed fixed point.
fn warped_equilibrium(
    model: &Model,
    data: &StaticNodeData,
    solver: &mut LinearSolve<'_>,
    f: &[f64],
) -> (Vec<f64>, usize) {
    let mut u = linear_response(model, solver, f);
    let scale = u
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt()
        .max(f64::MIN_POSITIVE);
    let mut iterations = 0;
    for _ in 0..200 {
        iterations += 1;
        let rot = data.rotations(&u);
        let mut fw = vec![0.0; f.len()];
        for (i, r) in rot.iter().enumerate() {
            let fi = Vector3::new(f[3 * i], f[3 * i + 1], f[3 * i + 2]);
            let w = r.transpose() * fi;
            fw[3 * i..3 * i + 3].copy_from_slice(w.as_slice());
        }
        let next = linear_response(model, solver, &fw);
        let change = next
            .iter()
            .zip(&u)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        // Under-relaxed: large rotations make the plain iteration overshoot.
        for (ui, ni) in u.iter_mut().zip(&next) {
            *ui = 0.5 * *ui + 0.5 * ni;
        }
        if change <= 1e-9 * scale {
            break;
        }
    }
    (u, iterations)
}

/// u = ũ + δu on every free node.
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
        let Some(du) = net.forward(&x32) else {
            continue;
        };
        let du = data.correction(&align, Vector3::new(du[0], du[1], du[2]));
        for k in 0..3 {
            u[3 * i + k] += du[k];
        }
    }
    u
}

/// The runtime's corrected static answer: every mode critically damped (c_j = 2ω_j) and
/// stepped with h = 2/ω_max — where Newmark's trapezoidal map sends the stiffest mode's
/// transient to zero in one step — until the slowest mode has decayed (≈ 30 ω_max/ω_1
/// steps). Returns u over all nodes and the number of steps.
fn runtime_static(
    full: &FullModalData<'_>,
    outputs: &[usize],
    data: &StaticNodeData,
    net: &NetFile,
    kind: WeightKind,
    f: &[f64],
    poisson: f64,
) -> Result<(Vec<f64>, usize)> {
    let omega: Vec<f64> = full.eigenvalues.iter().map(|l| l.max(0.0).sqrt()).collect();
    let (w1, wmax) = (omega[0].max(f64::MIN_POSITIVE), omega[omega.len() - 1]);
    let damping = Damping::PerMode(omega.iter().map(|w| 2.0 * w).collect());
    let file = super::build::requantize(net.clone(), kind)?;
    let asset =
        full.asset_for(outputs, damping, true)?
            .with_net(data, poisson, file.to_bytes()?)?;
    let bytes = asset.to_bytes()?;
    let mut storage = RuntimeStorage::for_bytes(&bytes)?;
    let mut scene = storage.scene(&bytes)?;
    // All nodes are output and stored in mesh order, so the stored-node forces are f itself.
    let forces: Vec<f32> = f.iter().map(|&x| x as f32).collect();
    let h = (2.0 / wmax) as f32;
    let steps = ((30.0 * wmax / w1).ceil() as usize).clamp(50, 20_000);
    let mut out = vec![0.0f32; 3 * outputs.len()];
    for _ in 0..steps {
        scene
            .step(h, RuntimeLoad::forces(&forces), &mut out)
            .map_err(|e| anyhow::anyhow!("runtime step: {e}"))?;
    }
    Ok((out.iter().map(|&x| f64::from(x)).collect(), steps))
}

/// Modal warping and rotation-strain warping of `u_lin`, timed into `ms` as
/// `modal_warping{suffix}` and `rotation_strain{suffix}`.
fn baselines(
    data: &StaticNodeData,
    rsw: &mut RotationStrain,
    u_lin: &[f64],
    suffix: &str,
    ms: &mut Map<String, Value>,
) -> (Vec<f64>, Vec<f64>) {
    let mut u_mw = vec![0.0; u_lin.len()];
    let t = Instant::now();
    modal_warping(data, u_lin, &mut u_mw);
    ms.insert(
        format!("modal_warping{suffix}"),
        json!(t.elapsed().as_secs_f64() * 1e3),
    );
    let mut u_rsw = vec![0.0; u_lin.len()];
    let t = Instant::now();
    rsw.apply(u_lin, &mut u_rsw);
    ms.insert(
        format!("rotation_strain{suffix}"),
        json!(t.elapsed().as_secs_f64() * 1e3),
    );
    (u_mw, u_rsw)
}

fn errors(u: &[f64], truth: &[f64], diagonal: f64) -> (f64, f64) {
    let (mut num, mut den, mut worst) = (0.0f64, 0.0f64, 0.0f64);
    for (a, b) in u.chunks_exact(3).zip(truth.chunks_exact(3)) {
        let e2: f64 = (0..3).map(|k| (a[k] - b[k]).powi(2)).sum();
        num += e2;
        den += (0..3).map(|k| b[k] * b[k]).sum::<f64>();
        worst = worst.max(e2.sqrt());
    }
    ((num / den.max(f64::MIN_POSITIVE)).sqrt(), worst / diagonal)
}

pub fn run(a: CompareArgs) -> Result<()> {
    let loads: Vec<Load> = a.load.iter().map(|s| s.parse()).collect::<Result<_, _>>()?;
    let kind = a.model.kind()?;
    if kind == MaterialKind::Linear {
        bail!(
            "--material linear: the truth would be the linear solution itself; choose a nonlinear law"
        );
    }
    if a.modes == Some(0) {
        bail!("--modes must be at least 1");
    }
    if let Some(p) = &a.json {
        check_output(p)?;
    }
    let net = NetFile::read(&a.net).map_err(|e| anyhow::anyhow!("{}: {e}", a.net.display()))?;
    let truth_model = a.model.build(true)?;
    let lin_model = a.model.body.build_with(MaterialKind::Linear, true)?;
    let f = load::assemble(&loads, lin_model.mesh().nodes(), lin_model.lumped_mass())?;
    let total: Vector3<f64> = f
        .chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .sum();
    if total.norm() == 0.0 {
        bail!("the load has zero resultant: no field direction for the features");
    }
    let shape = FieldShape::Directional {
        direction: total.normalize().into(),
    };
    let data = StaticNodeData::from_fixed_dofs(lin_model.mesh(), lin_model.fixed_dofs())?;
    let [lo, hi] = lin_model.mesh().bbox();
    let diagonal = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();

    let mut ms = Map::new();
    let mut results: Vec<(&str, Vec<f64>)> = Vec::new();
    let t = Instant::now();
    let truth = solver::solve_static(
        &truth_model,
        &f,
        &NewtonOptions {
            load_steps: a.load_steps.max(1),
            ..NewtonOptions::default()
        },
        None,
    );
    ms.insert("truth".into(), json!(t.elapsed().as_secs_f64() * 1e3));

    let t = Instant::now();
    let mut full = LinearSolve::Full(
        SparseCholesky::new(&lin_model)
            .ok_or_else(|| anyhow::anyhow!("symbolic factorization failed"))?,
    );
    if let LinearSolve::Full(c) = &mut full {
        c.factorize(&lin_model, lin_model.rest_stiffness().val())
            .map_err(|_| anyhow::anyhow!("the stiffness is not positive definite"))?;
    }
    let u_lin = linear_response(&lin_model, &mut full, &f);
    ms.insert("linear".into(), json!(t.elapsed().as_secs_f64() * 1e3));

    let t = Instant::now();
    let mut rsw = RotationStrain::new(&lin_model, &data.anchored)?;
    ms.insert(
        "rotation_strain_setup".into(),
        json!(t.elapsed().as_secs_f64() * 1e3),
    );
    let (u_mw, u_rsw) = baselines(&data, &mut rsw, &u_lin, "", &mut ms);
    results.push(("linear", u_lin));
    results.push(("modal_warping", u_mw));
    results.push(("rotation_strain", u_rsw));

    let t = Instant::now();
    let (u_w, it_full) = warped_equilibrium(&lin_model, &data, &mut full, &f);
    let u_dw = corrected(&lin_model, &data, &net, &u_w, &shape, a.model.body.poisson);
    ms.insert("deepwarp".into(), json!(t.elapsed().as_secs_f64() * 1e3));
    results.push(("warped_linear", u_w));
    results.push(("deepwarp", u_dw));
    let mut fixed_point = json!({"deepwarp": it_full});

    if let Some(r) = a.modes {
        let t = Instant::now();
        let modes = modal::compute(&lin_model, r, &ModalOptions::default())?;
        let mut reduced = LinearSolve::Modal {
            phi: modes.vectors.clone(),
            lambda: modes.eigenvalues.clone(),
        };
        let u_m = linear_response(&lin_model, &mut reduced, &f);
        ms.insert(
            "linear_modal".into(),
            json!(t.elapsed().as_secs_f64() * 1e3),
        );
        let t = Instant::now();
        let (u_mw, it_m) = warped_equilibrium(&lin_model, &data, &mut reduced, &f);
        let u_mdw = corrected(&lin_model, &data, &net, &u_mw, &shape, a.model.body.poisson);
        ms.insert(
            "deepwarp_modal".into(),
            json!(t.elapsed().as_secs_f64() * 1e3),
        );
        let (u_mmw, u_mrsw) = baselines(&data, &mut rsw, &u_m, "_modal", &mut ms);
        results.push(("linear_modal", u_m));
        results.push(("deepwarp_modal", u_mdw));
        results.push(("modal_warping_modal", u_mmw));
        results.push(("rotation_strain_modal", u_mrsw));
        fixed_point["deepwarp_modal"] = json!(it_m);

        // The runtime itself (f32, i16, i8 weights): an r-mode asset with warping and the
        // network, stepped to its static equilibrium.
        let buffers = ModelModes::new(&lin_model, &modes);
        let full = buffers.view(&lin_model, true);
        let outputs: Vec<usize> = (0..lin_model.mesh().node_count()).collect();
        // With the evaluation's names for the quantized results (issue 5) as aliases.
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
            let (u, steps) =
                runtime_static(&full, &outputs, &data, &net, kind, &f, a.model.body.poisson)?;
            let elapsed = json!(t.elapsed().as_secs_f64() * 1e3);
            fixed_point[name] = json!(steps);
            if let Some(alias) = alias {
                ms.insert(alias.into(), elapsed.clone());
                results.push((alias, u.clone()));
            }
            ms.insert(name.into(), elapsed);
            results.push((name, u));
        }
    }

    let mut rel = Map::new();
    let mut worst = Map::new();
    for (name, u) in &results {
        let (r, w) = errors(u, &truth.u, diagonal);
        rel.insert((*name).into(), json!(r));
        worst.insert((*name).into(), json!(w));
    }
    let max_truth = max_displacement(&truth.u);
    let out: Value = json!({
        "truth_converged": truth.converged,
        "truth_newton_iterations": truth.newton_iterations,
        "max_displacement_truth": max_truth,
        "relative_error": rel,
        "max_node_error": worst,
        "ms": ms,
        "warping_fixed_point_iterations": fixed_point,
        "modes": a.modes,
        "material": kind.name(),
        "net": a.net,
    });
    emit_json(a.json.as_deref(), &out)?;
    if !truth.converged {
        bail!(
            "the nonlinear truth did not converge (see --load-steps); errors are against an unconverged state"
        );
    }
    Ok(())
}
