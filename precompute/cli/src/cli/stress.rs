//! `deepwarp stress`: the no_std runtime on stiff and extreme cases — stiffness up to 10⁹,
//! ν = 0.49, dt = 1 s and 10⁻⁵ s, loads far beyond the network's training range, zero load,
//! 10⁶ steps — judged by [`deepwarp_eval::stability`]; with `--host`, the host's
//! nonlinear solver (Newton + Wolfe, backward Euler / Newmark) on the same cases.
//!
//! **Variants of the asset.** Stiffness: K is linear in Young's modulus k and M does not
//! depend on it, so scaling k by s leaves Φ unchanged and scales every λ_j by s; the stiff
//! cases decode the asset ([`ModalAsset::from_bytes`]), multiply λ_j by s = k / k_asset,
//! recompute Rayleigh damping c_j = α + β s λ_j from the build metadata, and re-encode it in
//! memory — exact, and no mesh needed. Poisson's ratio changes the mode shapes, so ν = 0.49
//! rebuilds the modes from the mesh named in the asset's metadata (skipped, with the reason,
//! when the mesh is not there), keeping the asset's output nodes, warping flag and embedded
//! network.
//!
//! **Loads.** Uniform gravity along −y. The reference magnitude g_ref makes the static
//! linear response's largest |ũ| over the output nodes equal to the network's training
//! maximum of |ũ| (feature 0 × the unit-sphere radius ρ); without a network, 10 % of the
//! body's bounding-box diagonal. "10×" and "1000×" cases multiply g_ref; with a network the
//! "10×" case is rerun with a larger load (up to 6 runs) until the run's own max |ũ| is at
//! least 10× the training maximum, since warping rotates the force and ũ is then not linear
//! in the load.
//!
//! A case that fails writes the JSON report all the same, then the command exits non-zero
//! with one line naming the first failed case. Bad input (asset, flags) writes nothing.

use super::common::{BodyArgs, RuntimeStorage, check_output, emit_json};
use anyhow::{Context, Result, bail};
use clap::Args;
use deepwarp_eval::stability::{EnergyMeasure, Monitor, Tolerances};
use deepwarp_fem::load::{self, Load as HostLoad};
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::mesh::generate;
use deepwarp_fem::modal::{self, ModalOptions};
use deepwarp_fem::solver::{self, DynamicOptions, Integrator, NewtonOptions};
use deepwarp_learn::asset::{Damping, ModalAsset, ModelModes};
use deepwarp_learn::features::StaticNodeData;
use deepwarp_runtime::Load;
use serde_json::{Value, json};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Args)]
pub struct StressArgs {
    /// The `.dwa` asset (from `deepwarp build`; its metadata gives k, ν, damping and mesh).
    #[arg(long)]
    pub asset: PathBuf,
    /// Steps of the two long cases [default: 1000000; 5000 with --quick].
    #[arg(long)]
    pub steps: Option<usize>,
    /// Steps of every other case [default: 2000; 200 with --quick].
    #[arg(long)]
    pub case_steps: Option<usize>,
    /// CI size: shorter runs (see --steps, --case-steps, --host-steps).
    #[arg(long)]
    pub quick: bool,
    /// Also run the host's nonlinear solver on the stiff and extreme cases.
    #[arg(long)]
    pub host: bool,
    /// Time steps of each host dynamic case [default: 20; 3 with --quick].
    #[arg(long)]
    pub host_steps: Option<usize>,
    /// The host section solves the asset's mesh if it has at most this many nodes, else a
    /// generated 6 × 1 × 1 beam (12 × 2 × 2 cells) with the same constants.
    #[arg(long, default_value_t = 5000)]
    pub host_max_nodes: usize,
    /// In the long cases, evaluate the network every N-th step (ũ alone otherwise; the modal
    /// state does not depend on the correction).
    #[arg(long, default_value_t = 100)]
    pub sample_every: usize,
    /// Write the report as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// What the build metadata says about the body (all optional: an asset may carry none).
struct Provenance {
    young: Option<f64>,
    poisson: Option<f64>,
    rayleigh: Option<[f64; 2]>,
    material: Option<MaterialKind>,
    body: Option<BodyArgs>,
}

impl Provenance {
    fn read(bytes: &[u8]) -> Self {
        let meta: Option<Value> = deepwarp_runtime::metadata(bytes)
            .ok()
            .and_then(|m| serde_json::from_slice(m).ok());
        let Some(m) = meta else {
            return Self {
                young: None,
                poisson: None,
                rayleigh: None,
                material: None,
                body: None,
            };
        };
        let num = |k: &str| m[k].as_f64();
        let rayleigh = match (m["rayleigh"][0].as_f64(), m["rayleigh"][1].as_f64()) {
            (Some(a), Some(b)) => Some([a, b]),
            _ => None,
        };
        let body = match (m["mesh"].as_str(), num("young"), num("poisson")) {
            (Some(mesh), Some(young), Some(poisson)) => Some(BodyArgs {
                mesh: PathBuf::from(mesh),
                young,
                poisson,
                density: num("density").unwrap_or(1000.0),
                fix: m["fix"]
                    .as_array()
                    .map(|v| {
                        v.iter()
                            .filter_map(|x| x.as_str().map(str::to_string))
                            .collect()
                    })
                    .unwrap_or_default(),
                fix_file: m["fix_file"].as_str().map(PathBuf::from),
            }),
            _ => None,
        };
        Self {
            young: num("young"),
            poisson: num("poisson"),
            rayleigh,
            material: m["material"].as_str().and_then(|s| s.parse().ok()),
            body,
        }
    }
}

/// How a case starts.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Start {
    Rest,
    /// At the static linear pose of this load (×g_ref), at rest; then released.
    StaticPose(f64),
}

/// Which asset a case steps.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Variant {
    Asset,
    Stiffness(f64),
    Poisson(f64),
}

struct CaseSpec {
    name: String,
    variant: Variant,
    dt: f64,
    steps: usize,
    /// Load as a multiple of g_ref (along −y).
    load: f64,
    start: Start,
    undamped: bool,
    long: bool,
    /// With a network: raise the load until the run's max |ũ| is at least this multiple of
    /// the training maximum (warping rotates the force, so ũ is not linear in the load).
    target_multiple: Option<f64>,
}

/// The decoded asset and the numbers every case needs.
struct Base {
    asset: ModalAsset,
    prov: Provenance,
    /// ρ · `Net::correction_bound` (= ρ B u_max) with a network.
    guard_bound: Option<f64>,
    /// Training maximum of |ũ| (mesh units) with a network.
    training_max_u: Option<f64>,
    /// Max |ũ| of the static linear response to a unit g along −y.
    unit_static_u: f64,
    g_ref: f64,
}

/// Modal force of a uniform acceleration g (Σ_a g_a Φᵀ M e_a).
fn modal_force(asset: &ModalAsset, g: [f64; 3]) -> Vec<f64> {
    (0..asset.mode_count())
        .map(|j| (0..3).map(|a| asset.uniform_projection[a][j] * g[a]).sum())
        .collect()
}

/// q* = Λ⁻¹ f (0 for a mode with λ = 0).
fn static_q(asset: &ModalAsset, f: &[f64]) -> Vec<f64> {
    f.iter()
        .zip(&asset.eigenvalues)
        .map(|(&f, &l)| if l > 0.0 { f / l } else { 0.0 })
        .collect()
}

/// Largest |Φ_o q| over the output nodes.
fn max_output(asset: &ModalAsset, q: &[f64]) -> f64 {
    let r = asset.mode_count();
    asset
        .output_nodes
        .iter()
        .map(|&o| {
            (0..3)
                .map(|a| {
                    let row = &asset.mode_rows[(3 * o + a) * r..(3 * o + a + 1) * r];
                    row.iter().zip(q).map(|(p, q)| p * q).sum::<f64>().powi(2)
                })
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max)
}

impl Base {
    fn new(bytes: &[u8]) -> Result<Self> {
        let asset =
            ModalAsset::from_bytes(bytes).map_err(|e| anyhow::anyhow!("invalid asset: {e}"))?;
        let prov = Provenance::read(bytes);
        let mut storage = RuntimeStorage::for_bytes(bytes)?;
        let scene = storage.scene(bytes)?;
        let (guard_bound, training_max_u) = match (scene.net(), &asset.net) {
            (Some(net), Some(sec)) => {
                let rho = sec.sphere_radius;
                (
                    Some(rho * f64::from(net.correction_bound())),
                    Some(rho * f64::from(net.feature_range().1[0])),
                )
            }
            _ => (None, None),
        };
        let unit_static_u = max_output(
            &asset,
            &static_q(&asset, &modal_force(&asset, [0.0, -1.0, 0.0])),
        );
        if !(unit_static_u > 0.0 && unit_static_u.is_finite()) {
            bail!("the asset's output nodes do not move under a load along -y");
        }
        let target = match training_max_u {
            Some(t) if t > 0.0 => t,
            _ => {
                let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
                for x in &asset.rest_positions {
                    for a in 0..3 {
                        lo[a] = lo[a].min(x[a]);
                        hi[a] = hi[a].max(x[a]);
                    }
                }
                0.1 * (0..3).map(|a| (hi[a] - lo[a]).powi(2)).sum::<f64>().sqrt()
            }
        };
        Ok(Self {
            g_ref: target / unit_static_u,
            asset,
            prov,
            guard_bound,
            training_max_u,
            unit_static_u,
        })
    }

    /// The bytes a case steps, or why it is skipped.
    fn variant(&self, v: Variant) -> Result<std::result::Result<ModalAsset, String>> {
        match v {
            Variant::Asset => Ok(Ok(self.asset.clone())),
            Variant::Stiffness(k) => {
                let Some(k0) = self.prov.young else {
                    return Ok(Err("the asset's metadata gives no Young's modulus".into()));
                };
                let s = k / k0;
                let mut a = self.asset.clone();
                for l in &mut a.eigenvalues {
                    *l *= s;
                }
                if let Some([alpha, beta]) = self.prov.rayleigh {
                    a.damping = Damping::Rayleigh { alpha, beta };
                }
                Ok(Ok(a))
            }
            Variant::Poisson(nu) => self.rebuild_with_poisson(nu),
        }
    }

    fn rebuild_with_poisson(&self, nu: f64) -> Result<std::result::Result<ModalAsset, String>> {
        let Some(body) = &self.prov.body else {
            return Ok(Err("the asset's metadata names no mesh".into()));
        };
        if !body.mesh.is_file() {
            return Ok(Err(format!(
                "the asset's mesh {} is not available",
                body.mesh.display()
            )));
        }
        let mut body = body.clone();
        body.poisson = nu;
        let model = body.build_with(MaterialKind::Linear, true)?;
        let modes = modal::compute(&model, self.asset.mode_count(), &ModalOptions::default())?;
        let buffers = ModelModes::new(&model, &modes);
        let full = buffers.view(&model, self.asset.stencil.is_some());
        let outputs: Vec<usize> = self
            .asset
            .output_nodes
            .iter()
            .map(|&o| self.asset.node_ids[o])
            .collect();
        if outputs.iter().any(|&i| i >= model.mesh().node_count()) {
            bail!(
                "the asset's node ids do not fit its mesh {}",
                body.mesh.display()
            );
        }
        let damping = match self.prov.rayleigh {
            Some([alpha, beta]) => Damping::Rayleigh { alpha, beta },
            None => self.asset.damping.clone(),
        };
        let mut a = full.asset_for(&outputs, damping, self.asset.warping)?;
        if let Some(net) = &self.asset.net {
            let data = StaticNodeData::from_fixed_dofs(model.mesh(), model.fixed_dofs())?;
            a = a.with_net(&data, nu, net.network.clone())?;
        }
        Ok(Ok(a))
    }
}

fn opt(x: Option<f64>) -> Value {
    x.filter(|v| v.is_finite()).map_or(Value::Null, Value::from)
}

fn run_case(base: &Base, spec: &CaseSpec, sample_every: usize) -> Result<Value> {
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
    let mut out = json!({
        "name": spec.name,
        "k": opt(k),
        "poisson": opt(poisson),
        "dt": spec.dt,
        "load": spec.load * base.g_ref,
        "load_vector": g,
        "load_factor": spec.load,
        "start": match spec.start { Start::Rest => "rest", Start::StaticPose(_) => "static pose, released" },
        "damping": if spec.undamped { "none" } else { "asset" },
    });
    let mut asset = match base.variant(spec.variant)? {
        Ok(a) => a,
        Err(reason) => {
            out["skipped"] = json!(true);
            out["skip_reason"] = json!(reason);
            out["passed"] = Value::Null;
            out["steps"] = json!(0);
            out["steps_planned"] = json!(spec.steps);
            for k in [
                "max_u",
                "nan_count",
                "energy_drift",
                "max_correction_ratio",
                "max_correction",
            ] {
                out[k] = Value::Null;
            }
            out["wall_seconds"] = json!(started.elapsed().as_secs_f64());
            return Ok(out);
        }
    };
    if spec.undamped {
        asset.damping = Damping::PerMode(vec![0.0; asset.mode_count()]);
    }
    let bytes = asset
        .to_bytes()
        .with_context(|| format!("case '{}': encoding the asset", spec.name))?;
    // The runtime's own f32 copy of every array: the monitor sees exactly what the step uses.
    let asset = ModalAsset::from_bytes(&bytes)
        .with_context(|| format!("case '{}': decoding the asset", spec.name))?;
    let mut storage = RuntimeStorage::for_bytes(&bytes)?;
    let mut scene = storage.scene(&bytes)?;
    let f = modal_force(&asset, g);
    if let Start::StaticPose(factor) = spec.start {
        let f0 = modal_force(&asset, [0.0, -factor * base.g_ref, 0.0]);
        let q: Vec<f32> = static_q(&asset, &f0).iter().map(|&x| x as f32).collect();
        let v = vec![0.0f32; q.len()];
        // q̈ = f − c q̇ − λ q at the start, with the case's own load f.
        let a: Vec<f32> = (0..q.len())
            .map(|j| (f[j] - asset.eigenvalues[j] * f64::from(q[j])) as f32)
            .collect();
        scene
            .set_state(&q, &v, &a)
            .map_err(|e| anyhow::anyhow!("case '{}': initial state: {e}", spec.name))?;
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
        (scene.q(), scene.velocities(), scene.accelerations()),
        measure,
        spec.steps,
        base.guard_bound,
        settles,
        Tolerances::default(),
    );
    let n_out = scene.output_node_count();
    let outputs: Vec<usize> = scene.output_nodes().iter().map(|&o| o as usize).collect();
    let mut u = vec![0.0f32; 3 * n_out];
    let mut lin = vec![0.0f32; 3 * n_out];
    let load = Load::uniform(g.map(|x| x as f32));
    let dt = spec.dt as f32;
    let net = scene.has_net();
    let mut max_linear = 0.0f64;
    for n in 0..spec.steps {
        let correct = net && (!spec.long || n % sample_every == 0 || n + 1 == spec.steps);
        let r = if correct {
            scene.step(dt, load, &mut u)
        } else {
            scene.step_linear(dt, load, &mut u)
        };
        if let Err(e) = r {
            mon.step_failed(e.to_string());
            break;
        }
        mon.record_state(scene.q(), scene.velocities(), scene.accelerations());
        if correct {
            let all = scene.linear_displacements();
            for (o, &s) in outputs.iter().enumerate() {
                lin[3 * o..3 * o + 3].copy_from_slice(&all[3 * s..3 * s + 3]);
            }
            mon.record_output(&u, Some(&lin));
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
    }
    let report = mon.finish();
    let o = out.as_object_mut().context("case object")?;
    let mut put = |k: &str, v: Value| {
        o.insert(k.to_string(), v);
    };
    put("steps", json!(report.steps));
    put("steps_planned", json!(spec.steps));
    put("max_u", json!(report.max_u));
    put("max_linear_u", json!(max_linear));
    put(
        "training_multiple",
        opt(base.training_max_u.map(|t| max_linear / t)),
    );
    put("nan_count", json!(report.nan_count));
    put("energy_measure", json!(report.energy_measure));
    put("energy_drift", opt(report.energy_drift));
    put("energy_balance_error", opt(report.energy_balance_error));
    put("late_energy_ratio", opt(report.late_energy_ratio));
    put("growth_checked", json!(report.growth_checked));
    put("final_correction_ratio", opt(report.final_correction_ratio));
    put("max_correction_ratio", opt(report.max_correction_ratio));
    put("max_correction", opt(report.max_correction));
    put("correction_bound", opt(base.guard_bound));
    put("guard_violations", json!(report.guard_violations));
    put(
        "corrected_every",
        json!(if !net {
            0
        } else if spec.long {
            sample_every
        } else {
            1
        }),
    );
    put("failures", json!(report.failures));
    put("passed", json!(report.passed()));
    put("skipped", json!(false));
    put("wall_seconds", json!(started.elapsed().as_secs_f64()));
    Ok(out)
}

fn cases(base: &Base, steps: usize, case_steps: usize) -> Vec<CaseSpec> {
    let c = |name: &str, variant, dt, load, start, undamped, long| CaseSpec {
        name: name.to_string(),
        variant,
        dt,
        steps: if long { steps } else { case_steps },
        load,
        start,
        undamped,
        long,
        target_multiple: None,
    };
    let beyond = if base.training_max_u.is_some() {
        "training range"
    } else {
        "reference"
    };
    let frame = 1.0 / 30.0;
    vec![
        c(
            "reference",
            Variant::Asset,
            frame,
            1.0,
            Start::Rest,
            false,
            false,
        ),
        c(
            "stiff k=1e7",
            Variant::Stiffness(1e7),
            frame,
            1.0,
            Start::Rest,
            false,
            false,
        ),
        c(
            "stiff k=1e9",
            Variant::Stiffness(1e9),
            frame,
            1.0,
            Start::Rest,
            false,
            false,
        ),
        c(
            "stiff k=1e9 undamped",
            Variant::Stiffness(1e9),
            frame,
            1.0,
            Start::Rest,
            true,
            false,
        ),
        c(
            "poisson 0.49",
            Variant::Poisson(0.49),
            frame,
            1.0,
            Start::Rest,
            false,
            false,
        ),
        c("dt=1", Variant::Asset, 1.0, 1.0, Start::Rest, false, false),
        c(
            "dt=1e-5",
            Variant::Asset,
            1e-5,
            1.0,
            Start::Rest,
            false,
            false,
        ),
        CaseSpec {
            target_multiple: Some(10.0),
            ..c(
                &format!("load 10x {beyond}"),
                Variant::Asset,
                frame,
                10.0,
                Start::Rest,
                false,
                false,
            )
        },
        c(
            &format!("load 1000x {beyond}"),
            Variant::Asset,
            frame,
            1000.0,
            Start::Rest,
            false,
            false,
        ),
        c(
            "zero load",
            Variant::Asset,
            frame,
            0.0,
            Start::Rest,
            false,
            false,
        ),
        c(
            "free vibration undamped",
            Variant::Asset,
            frame,
            0.0,
            Start::StaticPose(1.0),
            true,
            false,
        ),
        c(
            "long undamped free vibration",
            Variant::Asset,
            frame,
            0.0,
            Start::StaticPose(1.0),
            true,
            true,
        ),
        c(
            "long damped loaded",
            Variant::Asset,
            frame,
            1.0,
            Start::Rest,
            false,
            true,
        ),
    ]
}

/// The host's nonlinear solve of one case.
struct HostCase {
    name: &'static str,
    k: Option<f64>,
    poisson: Option<f64>,
    load: f64,
    kind: HostKind,
}

enum HostKind {
    Static { load_steps: usize },
    Dynamic { dt: f64, integrator: Integrator },
}

fn host_section(base: &Base, steps: usize, max_nodes: usize) -> Result<Value> {
    let (Some(body), Some(material)) = (&base.prov.body, base.prov.material) else {
        return Ok(
            json!({"skipped": true, "skip_reason": "the asset's metadata names no mesh or material"}),
        );
    };
    if !body.mesh.is_file() {
        return Ok(
            json!({"skipped": true, "skip_reason": format!("the asset's mesh {} is not available", body.mesh.display())}),
        );
    }
    let mesh = deepwarp_fem::mesh::read(&body.mesh)?;
    let (mesh_note, fix) = if mesh.node_count() <= max_nodes {
        (
            format!(
                "the asset's mesh {} ({} nodes, {} tets)",
                body.mesh.display(),
                mesh.node_count(),
                mesh.tet_count()
            ),
            None,
        )
    } else {
        let small = generate::beam([6.0, 1.0, 1.0], [12, 2, 2]);
        let note = format!(
            "the asset's mesh has {} nodes (> --host-max-nodes {max_nodes}): a generated 6 x 1 x 1 beam, 12 x 2 x 2 cells ({} nodes), clamped at x = 0, instead",
            mesh.node_count(),
            small.node_count()
        );
        (note, Some(small))
    };
    let rayleigh = base.prov.rayleigh.unwrap_or([0.0, 0.0]);
    let frame = 1.0 / 30.0;
    let list = [
        HostCase {
            name: "static reference",
            k: None,
            poisson: None,
            load: 1.0,
            kind: HostKind::Static { load_steps: 1 },
        },
        HostCase {
            name: "static k=1e9",
            k: Some(1e9),
            poisson: None,
            load: 1.0,
            kind: HostKind::Static { load_steps: 1 },
        },
        HostCase {
            name: "static poisson 0.49",
            k: None,
            poisson: Some(0.49),
            load: 1.0,
            kind: HostKind::Static { load_steps: 1 },
        },
        HostCase {
            name: "static load 10x, 1 load step",
            k: None,
            poisson: None,
            load: 10.0,
            kind: HostKind::Static { load_steps: 1 },
        },
        HostCase {
            name: "static load 10x, 10 load steps",
            k: None,
            poisson: None,
            load: 10.0,
            kind: HostKind::Static { load_steps: 10 },
        },
        HostCase {
            name: "static zero load",
            k: None,
            poisson: None,
            load: 0.0,
            kind: HostKind::Static { load_steps: 1 },
        },
        HostCase {
            name: "newmark dt=1",
            k: None,
            poisson: None,
            load: 1.0,
            kind: HostKind::Dynamic {
                dt: 1.0,
                integrator: Integrator::Newmark,
            },
        },
        HostCase {
            name: "newmark dt=1e-5",
            k: None,
            poisson: None,
            load: 1.0,
            kind: HostKind::Dynamic {
                dt: 1e-5,
                integrator: Integrator::Newmark,
            },
        },
        HostCase {
            name: "backward euler dt=1",
            k: None,
            poisson: None,
            load: 1.0,
            kind: HostKind::Dynamic {
                dt: 1.0,
                integrator: Integrator::BackwardEuler,
            },
        },
        HostCase {
            name: "backward euler dt=1e-5",
            k: None,
            poisson: None,
            load: 1.0,
            kind: HostKind::Dynamic {
                dt: 1e-5,
                integrator: Integrator::BackwardEuler,
            },
        },
        HostCase {
            name: "newmark k=1e9 dt=1/30",
            k: Some(1e9),
            poisson: None,
            load: 1.0,
            kind: HostKind::Dynamic {
                dt: frame,
                integrator: Integrator::Newmark,
            },
        },
        HostCase {
            name: "newmark poisson 0.49 dt=1/30",
            k: None,
            poisson: Some(0.49),
            load: 1.0,
            kind: HostKind::Dynamic {
                dt: frame,
                integrator: Integrator::Newmark,
            },
        },
        HostCase {
            name: "newmark load 10x dt=1/30",
            k: None,
            poisson: None,
            load: 10.0,
            kind: HostKind::Dynamic {
                dt: frame,
                integrator: Integrator::Newmark,
            },
        },
    ];
    let mut rows = Vec::new();
    for c in &list {
        let started = Instant::now();
        let mut b = body.clone();
        if let Some(k) = c.k {
            b.young = k;
        }
        if let Some(nu) = c.poisson {
            b.poisson = nu;
        }
        let model = match &fix {
            None => b.build_with(material, true)?,
            Some(small) => {
                let law = deepwarp_fem::material::make(material, b.young, b.poisson)?;
                let fixed = super::common::fixed_dofs(small, &["x<=0.001".to_string()], None)?;
                deepwarp_fem::fem::Model::new(small.clone(), law, b.density, fixed)?
            }
        };
        let g = c.load * base.g_ref;
        let f_ext = load::assemble(
            &[HostLoad::Gravity([0.0, -g, 0.0])],
            model.mesh().nodes(),
            model.lumped_mass(),
        )?;
        let mut row = json!({
            "name": c.name,
            "material": material.name(),
            "k": b.young,
            "poisson": b.poisson,
            "load": g,
        });
        let newton = |load_steps| NewtonOptions {
            load_steps,
            ..NewtonOptions::default()
        };
        match c.kind {
            HostKind::Static { load_steps } => {
                let r = solver::solve_static(&model, &f_ext, &newton(load_steps), None);
                row["kind"] = json!("static");
                row["load_steps"] = json!(load_steps);
                row["converged"] = json!(r.converged);
                row["newton_iterations"] = json!(r.newton_iterations);
                row["converged_at_roundoff"] = json!(r.converged_at_roundoff);
                row["definiteness_fixes"] = json!(r.definiteness_fixes);
                row["failure"] = json!(r.failure.map(|f| format!("{f:?}")));
                row["nan_count"] = json!(r.u.iter().filter(|x| !x.is_finite()).count());
                row["max_u"] = json!(super::common::max_displacement(&r.u));
            }
            HostKind::Dynamic { dt, integrator } => {
                let opts = DynamicOptions {
                    dt,
                    steps,
                    integrator,
                    rayleigh,
                    newton: newton(1),
                };
                let constant = |_t: f64, f: &mut [f64]| f.copy_from_slice(&f_ext);
                let mut max_u = 0.0f64;
                let mut nan = 0usize;
                let mut on_step = |_n: usize, _t: f64, u: &[f64]| {
                    nan += u.iter().filter(|x| !x.is_finite()).count();
                    max_u = max_u.max(super::common::max_displacement(u));
                };
                let r = solver::simulate(&model, &constant, &opts, &mut on_step);
                row["kind"] = json!(match integrator {
                    Integrator::Newmark => "newmark",
                    Integrator::BackwardEuler => "backward-euler",
                });
                row["dt"] = json!(dt);
                row["steps"] = json!(steps);
                row["steps_done"] = json!(r.steps_done);
                row["converged"] = json!(r.converged);
                row["newton_iterations"] = json!(r.newton_iterations);
                row["iterations_per_step"] =
                    json!(r.newton_iterations as f64 / r.steps_done.max(1) as f64);
                row["converged_at_roundoff"] = json!(r.converged_at_roundoff);
                row["definiteness_fixes"] = json!(r.definiteness_fixes);
                row["failure"] = json!(r.failure.map(|f| format!("{f:?}")));
                row["nan_count"] = json!(nan + r.u.iter().filter(|x| !x.is_finite()).count());
                row["max_u"] = json!(max_u);
            }
        }
        row["wall_seconds"] = json!(started.elapsed().as_secs_f64());
        rows.push(row);
    }
    Ok(
        json!({"skipped": false, "mesh": mesh_note, "material": material.name(), "rayleigh": rayleigh, "cases": rows}),
    )
}

pub fn run(a: StressArgs) -> Result<()> {
    let steps = a.steps.unwrap_or(if a.quick { 5000 } else { 1_000_000 });
    let case_steps = a.case_steps.unwrap_or(if a.quick { 200 } else { 2000 });
    let host_steps = a.host_steps.unwrap_or(if a.quick { 3 } else { 20 });
    if steps == 0 || case_steps == 0 || host_steps == 0 {
        bail!("--steps, --case-steps and --host-steps must be at least 1");
    }
    if a.sample_every == 0 {
        bail!("--sample-every must be at least 1");
    }
    if let Some(p) = &a.json {
        check_output(p)?;
    }
    let bytes = std::fs::read(&a.asset).with_context(|| format!("{}", a.asset.display()))?;
    let base = Base::new(&bytes).with_context(|| format!("{}", a.asset.display()))?;
    let started = Instant::now();
    let mut results = Vec::new();
    for mut spec in cases(&base, steps, case_steps) {
        let mut r = run_case(&base, &spec, a.sample_every)?;
        if let (Some(target), Some(_)) = (spec.target_multiple, base.training_max_u) {
            let mut runs = 1;
            while runs < 6 && r["passed"] == json!(true) {
                let Some(m) = r["training_multiple"].as_f64() else {
                    break;
                };
                if m >= target || m <= 0.0 {
                    break;
                }
                spec.load *= 1.25 * target / m;
                r = run_case(&base, &spec, a.sample_every)?;
                runs += 1;
            }
            r["load_calibration_runs"] = json!(runs);
        }
        results.push(r);
    }
    let host = if a.host {
        host_section(&base, host_steps, a.host_max_nodes)?
    } else {
        Value::Null
    };
    let failed = results
        .iter()
        .find(|c| c["passed"] == json!(false))
        .map(|c| {
            (
                c["name"].as_str().unwrap_or("?").to_string(),
                c["failures"][0].as_str().unwrap_or("").to_string(),
            )
        });
    let host_nan = host["cases"]
        .as_array()
        .and_then(|rows| {
            rows.iter()
                .find(|r| r["nan_count"].as_u64().unwrap_or(0) > 0)
        })
        .map(|r| r["name"].as_str().unwrap_or("?").to_string());
    let report = json!({
        "asset": a.asset.display().to_string(),
        "modes": base.asset.mode_count(),
        "output_nodes": base.asset.output_nodes.len(),
        "stored_nodes": base.asset.stored_node_count(),
        "warping": base.asset.warping,
        "net": base.asset.net.is_some(),
        "young": opt(base.prov.young),
        "poisson": opt(base.prov.poisson),
        "rayleigh": base.prov.rayleigh,
        "reference_load": base.g_ref,
        "reference_load_definition": if base.training_max_u.is_some() {
            "gravity along -y whose static linear max |u~| equals the network's training max |u~|"
        } else {
            "gravity along -y whose static linear max |u~| is 10% of the bounding-box diagonal"
        },
        "unit_load_static_max_u": base.unit_static_u,
        "training_max_u": opt(base.training_max_u),
        "correction_bound": opt(base.guard_bound),
        "tolerances": {"energy": Tolerances::default().energy, "guard": Tolerances::default().guard},
        "cases": results,
        "host": host,
        "passed": failed.is_none() && host_nan.is_none(),
        "wall_seconds": started.elapsed().as_secs_f64(),
    });
    emit_json(a.json.as_deref(), &report)?;
    if let Some((name, why)) = failed {
        bail!("stress case '{name}' failed: {why}");
    }
    if let Some(name) = host_nan {
        bail!("host case '{name}' produced non-finite displacements");
    }
    Ok(())
}
