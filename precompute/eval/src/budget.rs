//! Choosing an asset's configuration for a step-time budget: what `deepwarp build
//! --budget-us` runs. Every candidate configuration is built, scored once against the
//! nonlinear truth and timed on this machine; the most accurate one whose step fits the
//! budget at the median **and** the 99th percentile is chosen.
//!
//! - **Candidates** ([`candidates`]): modes r ∈ [`mode_counts`] (r/4, r/2 and r of the most
//!   modes asked for, rounded, at least 1), × Φ precision (f32, f16, i16) × network weight kind
//!   (f32, i16, i8; none without a network) × output set (boundary surface, every node). The
//!   caller narrows any dimension (a flag given explicitly, a quantized network file).
//! - **Accuracy**: one static case at a reference load, as [`crate::compare`] scores the
//!   runtime. The nonlinear truth f_int(u) = f is solved once (load-stepped Newton); each
//!   candidate's asset is driven to its static equilibrium by the runtime itself
//!   ([`crate::compare`]'s critically damped stepping), so Φ's precision, the weights'
//!   quantization and the output set's effect on the warping all show. `relative_error` is
//!   ‖u − u_truth‖ / ‖u_truth‖ over the mesh's boundary-surface nodes: the nodes every
//!   candidate outputs, so the figures of the two output sets compare.
//! - **Step time**: the candidate's asset bytes exactly as they would be written,
//!   `Model::step` under the reference load from rest (dt = 1/60 s), `steps` individually
//!   timed steps after `steps / 10` (at least 50) untimed ones; the median and the 99th
//!   percentile (nearest rank), µs.
//! - **Selection** ([`select`]): a candidate fits when its median and its p99 are both at
//!   most the budget; of those the smallest `relative_error` wins, exact ties going to the
//!   smaller p99, then the smaller median, then the earlier candidate.

use crate::bench::time_model;
use crate::compare::runtime_equilibrium;
use crate::corrections::Chosen;
use crate::error::{EvalError, invalid};
use crate::metrics::RelativeL2;
use crate::storage::model_of;
use deepwarp_fem::fem::Model;
use deepwarp_fem::load::{self, Load};
use deepwarp_fem::mesh::topology;
use deepwarp_fem::modal::Modes;
use deepwarp_fem::progress::Progress;
use deepwarp_fem::solver::{self, NewtonOptions};
use deepwarp_learn::asset::{Damping, ModalAsset, ModelModes, Provenance};
use deepwarp_learn::features::StaticNodeData;
use deepwarp_learn::net::{self, NetFile, WeightKind};
use deepwarp_runtime::{Load as RuntimeLoad, PhiPrecision};
use serde::{Serialize, Serializer};

/// Which nodes an asset outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OutputSet {
    /// The boundary-surface nodes (what a renderer draws).
    Surface,
    /// Every mesh node.
    All,
}

impl OutputSet {
    /// The name the JSON and the build provenance use.
    pub fn name(self) -> &'static str {
        match self {
            OutputSet::Surface => "surface",
            OutputSet::All => "all",
        }
    }

    /// The mesh nodes this set outputs, in output order.
    pub fn nodes(self, model: &Model) -> Vec<usize> {
        match self {
            OutputSet::Surface => topology::boundary_nodes(model.mesh()),
            OutputSet::All => (0..model.mesh().node_count()).collect(),
        }
    }
}

/// The name of a Φ precision: `f32`, `f16` or `i16`.
pub fn phi_name(phi: PhiPrecision) -> &'static str {
    match phi {
        PhiPrecision::F32 => "f32",
        PhiPrecision::F16 => "f16",
        PhiPrecision::I16 => "i16",
        _ => "unknown",
    }
}

fn serialize_phi<S: Serializer>(phi: &PhiPrecision, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(phi_name(*phi))
}

fn serialize_weights<S: Serializer>(w: &Option<WeightKind>, s: S) -> Result<S::Ok, S::Error> {
    match w {
        Some(k) => s.serialize_str(&k.to_string()),
        None => s.serialize_none(),
    }
}

/// One configuration of the asset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Candidate {
    /// Modes r.
    pub modes: usize,
    /// Storage of Φ.
    #[serde(serialize_with = "serialize_phi")]
    pub phi: PhiPrecision,
    /// The embedded network's weight kind; `None` (JSON `null`) without a network.
    #[serde(serialize_with = "serialize_weights")]
    pub weights: Option<WeightKind>,
    /// The nodes the asset outputs.
    pub output: OutputSet,
}

/// A candidate with its measured step time and error (the JSON's `candidates` rows).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Measured {
    /// The configuration.
    #[serde(flatten)]
    pub candidate: Candidate,
    /// Median step time, µs.
    pub step_us: f64,
    /// 99th-percentile step time, µs.
    pub p99_us: f64,
    /// Relative L2 error against the nonlinear truth over the boundary-surface nodes.
    pub relative_error: f64,
}

impl Measured {
    /// Whether the step fits `budget_us` at the median and at the 99th percentile.
    pub fn fits(&self, budget_us: f64) -> bool {
        self.step_us <= budget_us && self.p99_us <= budget_us
    }
}

/// The mode counts tried for at most `r` modes: r/4, r/2 and r, rounded to the nearest
/// integer, at least 1, ascending, without repeats.
pub fn mode_counts(r: usize) -> Vec<usize> {
    let mut v: Vec<usize> = [(r + 2) / 4, r.div_ceil(2), r]
        .into_iter()
        .map(|m| m.max(1))
        .collect();
    v.dedup();
    v
}

/// Every combination of the given values, modes outermost, output set innermost.
pub fn candidates(
    modes: &[usize],
    phis: &[PhiPrecision],
    weights: &[Option<WeightKind>],
    outputs: &[OutputSet],
) -> Vec<Candidate> {
    let mut out = Vec::new();
    for &m in modes {
        for &phi in phis {
            for &w in weights {
                for &output in outputs {
                    out.push(Candidate {
                        modes: m,
                        phi,
                        weights: w,
                        output,
                    });
                }
            }
        }
    }
    out
}

/// The index of the chosen row of `table` for `budget_us` (see the module doc), `None` when
/// no row with a finite error fits.
pub fn select(table: &[Measured], budget_us: f64) -> Option<usize> {
    table
        .iter()
        .enumerate()
        .filter(|(_, m)| m.fits(budget_us) && m.relative_error.is_finite())
        .min_by(|(i, a), (j, b)| {
            a.relative_error
                .total_cmp(&b.relative_error)
                .then(a.p99_us.total_cmp(&b.p99_us))
                .then(a.step_us.total_cmp(&b.step_us))
                .then(i.cmp(j))
        })
        .map(|(i, _)| i)
}

/// The body, its modes and the options the candidates are built and measured with.
pub struct BudgetCase<'a> {
    /// The body with the scene's law: the truth (the linear model itself for a linear law).
    pub truth_model: &'a Model,
    /// The same body, linear: the modes' model.
    pub lin_model: &'a Model,
    /// The modes of the largest candidate; the others keep the first r.
    pub modes: &'a ModelModes,
    /// Each mode's relative residual (the provenance records the worst kept).
    pub residuals: &'a [f64],
    /// Stiffness warping in every candidate.
    pub warping: bool,
    /// The network and the body's static per-node data, when the assets embed one.
    pub net: Option<(&'a NetFile, &'a StaticNodeData)>,
    /// Poisson's ratio (a feature of the network).
    pub poisson: f64,
    /// The damping every asset is built with.
    pub damping: Damping,
    /// The dynamics corrections every asset steps with (each cut to the candidate's modes).
    pub corrections: &'a Chosen,
    /// The build provenance; each candidate records its own modes, output set and weights.
    pub provenance: &'a Provenance,
    /// The reference load (loads add up).
    pub loads: &'a [Load],
    /// Load increments of the truth solve.
    pub load_steps: usize,
    /// Timed steps per candidate.
    pub steps: usize,
}

impl std::fmt::Debug for BudgetCase<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BudgetCase")
            .field("nodes", &self.lin_model.mesh().node_count())
            .field("modes", &self.modes.count())
            .field("warping", &self.warping)
            .field("net", &self.net.is_some())
            .field("loads", &self.loads)
            .field("steps", &self.steps)
            .finish_non_exhaustive()
    }
}

/// The reference load as the runtime takes it: the summed uniform acceleration, and the
/// `nodes:` loads' forces over the mesh (3N), if any.
struct RuntimeReference {
    g: [f32; 3],
    nodal: Option<Vec<f64>>,
}

impl BudgetCase<'_> {
    /// The candidate's asset and its bytes, exactly as `deepwarp build` writes them.
    ///
    /// # Errors
    /// [`EvalError`] for more modes than computed, weights without a network (or the
    /// reverse), a network that cannot be requantized to the kind, or an asset that does not
    /// encode.
    pub fn asset(&self, c: &Candidate) -> Result<(ModalAsset, Vec<u8>), EvalError> {
        if c.modes == 0 || c.modes > self.modes.count() {
            invalid!(
                "a candidate with {} modes: between 1 and {} were computed",
                c.modes,
                self.modes.count()
            );
        }
        let modes = self.modes.truncated(c.modes);
        let full = modes.view(self.lin_model, self.warping || self.net.is_some());
        let outputs = c.output.nodes(self.lin_model);
        let mut asset = full.asset_for(&outputs, self.damping.clone(), self.warping)?;
        self.corrections.apply(&mut asset);
        match (self.net, c.weights) {
            (Some((file, data)), Some(kind)) => {
                let file = net::requantize(file.clone(), kind)?;
                asset = asset.with_net(data, self.poisson, file.to_bytes()?)?;
            }
            (None, None) => {}
            (Some(_), None) => invalid!("a candidate without weights for an asset with a network"),
            (None, Some(k)) => invalid!("a candidate with {k} weights but no network"),
        }
        let mut p = self.provenance.clone();
        p.modes = c.modes;
        p.output_nodes = c.output.name().to_string();
        p.net_kind = c.weights.map(|k| k.to_string());
        p.max_residual = self
            .residuals
            .iter()
            .take(c.modes)
            .fold(0.0, |a: f64, &b| a.max(b));
        asset.metadata = p
            .to_json()
            .map_err(|e| EvalError::Invalid(format!("build provenance: {e}")))?;
        let bytes = asset.to_bytes_with(c.phi)?;
        Ok((asset, bytes))
    }

    fn reference(&self) -> Result<RuntimeReference, EvalError> {
        let mut g = [0.0f32; 3];
        let mut nodal: Vec<Load> = Vec::new();
        for l in self.loads {
            match l {
                Load::Gravity(v) => {
                    for k in 0..3 {
                        g[k] += v[k] as f32;
                    }
                }
                Load::Nodes { .. } => nodal.push(l.clone()),
            }
        }
        let nodal = if nodal.is_empty() {
            None
        } else {
            let mesh = self.lin_model.mesh();
            Some(load::assemble(
                &nodal,
                mesh.nodes(),
                self.lin_model.lumped_mass(),
            )?)
        };
        Ok(RuntimeReference { g, nodal })
    }

    /// The per-stored-node forces of `nodal` for `asset`.
    fn stored_forces(&self, asset: &ModalAsset, nodal: &[f64]) -> Result<Vec<f32>, EvalError> {
        let fixed = self.lin_model.fixed_dofs();
        let mut stored = vec![false; self.lin_model.mesh().node_count()];
        for &i in &asset.node_ids {
            stored[i] = true;
        }
        for (dof, &f) in nodal.iter().enumerate() {
            if f != 0.0 && !fixed[dof] && !stored[dof / 3] {
                invalid!(
                    "the reference load puts a force on node {}, which a surface-output asset does not store: choose a region on the boundary surface",
                    dof / 3
                );
            }
        }
        Ok(asset
            .node_ids
            .iter()
            .flat_map(|&i| (0..3).map(move |k| nodal[3 * i + k] as f32))
            .collect())
    }
}

/// Median and 99th percentile (µs) of `steps` individually timed `Model::step`s of a fresh
/// instance of the asset in `bytes` under `load`, after `steps / 10` (at least 50) untimed
/// ones, dt = 1/60 s.
///
/// # Errors
/// [`EvalError`] when the runtime refuses the asset or a step.
pub fn time_step(
    bytes: &[u8],
    load: RuntimeLoad<'_>,
    steps: usize,
) -> Result<(f64, f64), EvalError> {
    let owned = model_of(bytes)?;
    let warm = (steps / 10).max(50);
    let s = time_model(&owned.model(), load, true, (steps, warm), 1.0 / 60.0)?;
    Ok((s.median / 1e3, s.p99 / 1e3))
}

/// Builds, scores and times every candidate (see the module doc), in order.
///
/// # Errors
/// [`EvalError`] for no candidate, fewer than 10 timed steps, a load with zero resultant, a
/// truth solve that does not converge, a `nodes:` load on nodes a surface asset does not
/// store, or as [`BudgetCase::asset`] and the runtime.
pub fn measure(
    case: &BudgetCase<'_>,
    candidates: &[Candidate],
    progress: &dyn Progress,
) -> Result<Vec<Measured>, EvalError> {
    if candidates.is_empty() {
        invalid!("no candidate configuration to measure");
    }
    if case.steps < 10 {
        invalid!("at least 10 timed steps per candidate, got {}", case.steps);
    }
    let model = case.lin_model;
    let f = load::assemble(case.loads, model.mesh().nodes(), model.lumped_mass())?;
    if f.iter().all(|&x| x == 0.0) {
        invalid!("the reference load is zero: nothing to score the candidates on");
    }
    let reference = case.reference()?;

    progress.start("budget: truth (nonlinear static)", None);
    let truth = solver::solve_static(
        case.truth_model,
        &f,
        &NewtonOptions {
            load_steps: case.load_steps.max(1),
            ..NewtonOptions::default()
        },
        None,
    );
    progress.finish();
    if !truth.converged {
        invalid!(
            "the truth at the reference load did not converge in {} load steps; choose a smaller reference load",
            case.load_steps.max(1)
        );
    }
    let surface = OutputSet::Surface.nodes(model);
    let truth_surface: Vec<f64> = surface
        .iter()
        .flat_map(|&i| truth.u[3 * i..3 * i + 3].iter().copied())
        .collect();

    progress.start("budget: candidates", Some(candidates.len() as u64));
    let mut table = Vec::with_capacity(candidates.len());
    for c in candidates {
        let (asset, bytes) = case.asset(c)?;
        let forces = match &reference.nodal {
            Some(nodal) => Some(case.stored_forces(&asset, nodal)?),
            None => None,
        };
        let load = match &forces {
            Some(f) => RuntimeLoad::uniform(reference.g).with_forces(f),
            None => RuntimeLoad::uniform(reference.g),
        };
        let (step_us, p99_us) = time_step(&bytes, load, case.steps)?;
        let outputs = c.output.nodes(model);
        let (u, _) = runtime_equilibrium(asset, c.phi, load)?;
        let mut slot = vec![usize::MAX; model.mesh().node_count()];
        for (k, &node) in outputs.iter().enumerate() {
            slot[node] = k;
        }
        let u_surface: Vec<f64> = surface
            .iter()
            .flat_map(|&i| {
                u[3 * slot[i]..3 * slot[i] + 3]
                    .iter()
                    .map(|&x| f64::from(x))
            })
            .collect();
        let mut e = RelativeL2::new();
        e.add(&u_surface, &truth_surface);
        let m = Measured {
            candidate: *c,
            step_us,
            p99_us,
            relative_error: e.relative(),
        };
        progress.message(&format!(
            "r={} phi={} weights={} output={}: {:.2} µs median, {:.2} µs p99, error {:.4}",
            c.modes,
            phi_name(c.phi),
            c.weights.map_or("none".to_string(), |k| k.to_string()),
            c.output.name(),
            step_us,
            p99_us,
            m.relative_error
        ));
        progress.advance(1);
        table.push(m);
    }
    progress.finish();
    Ok(table)
}

/// Without `--budget-load`, the reference load is gravity along −y scaled so that the body's
/// linear static displacement peaks at this fraction of the training ramps' range
/// (`train-data --max-displacement 2`: max |ũ| = 2 R, R half the bounding-box diagonal here):
/// a load that bends every body as much, whatever its size and stiffness.
const DEFAULT_LOAD_FRACTION: f64 = 0.3;

/// Gravity along −y whose linear static displacement through the modes,
/// u = Σ_j φ_j φ_jᵀ M g / λ_j, peaks at [`DEFAULT_LOAD_FRACTION`] of 2 R.
///
/// # Errors
/// [`EvalError::Invalid`] when the modes do not move under that gravity.
pub fn default_load(model: &Model, modes: &Modes) -> Result<Load, EvalError> {
    let mass = model.lumped_mass();
    let nodes = model.mesh().nodes();
    let mut u = vec![0.0; 3 * nodes.len()];
    let mut phi = vec![0.0; 3 * nodes.len()];
    for (j, &lambda) in modes.eigenvalues.iter().enumerate() {
        modes.expand_into(j, &mut phi);
        // φ_jᵀ M g for g = (0, −1, 0).
        let f: f64 = -phi
            .iter()
            .skip(1)
            .step_by(3)
            .zip(mass)
            .map(|(p, m)| p * m)
            .sum::<f64>();
        for (u, p) in u.iter_mut().zip(&phi) {
            *u += p * f / lambda;
        }
    }
    let peak = u
        .chunks_exact(3)
        .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
        .fold(0.0, f64::max);
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for x in nodes {
        for k in 0..3 {
            lo[k] = lo[k].min(x[k]);
            hi[k] = hi[k].max(x[k]);
        }
    }
    let radius = 0.5 * (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
    let g = DEFAULT_LOAD_FRACTION * 2.0 * radius / peak;
    if !(g.is_finite() && g > 0.0) {
        invalid!(
            "cannot scale the default --budget-load to this body (its modes do not move under gravity along -y); give --budget-load"
        );
    }
    Ok(Load::Gravity([0.0, -g, 0.0]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(modes: usize, step_us: f64, p99_us: f64, relative_error: f64) -> Measured {
        Measured {
            candidate: Candidate {
                modes,
                phi: PhiPrecision::F32,
                weights: None,
                output: OutputSet::All,
            },
            step_us,
            p99_us,
            relative_error,
        }
    }

    /// The default reference load: gravity along −y, and its linear answer through the modes
    /// (the load assembled as any other, projected on each mode) peaks at 0.3 of 2 R.
    #[test]
    fn the_default_load_bends_the_body_to_its_fraction_of_the_range() {
        use deepwarp_fem::material::MaterialKind;
        use deepwarp_fem::modal::{self, ModalOptions};
        let model = crate::test_bodies::cantilever(MaterialKind::Linear);
        let modes = modal::compute(&model, 4, &ModalOptions::default()).unwrap();
        let load = default_load(&model, &modes).unwrap();
        let Load::Gravity(g) = load else {
            panic!("{load:?}")
        };
        assert!(g[0] == 0.0 && g[1] < 0.0 && g[2] == 0.0, "{g:?}");
        let nodes = model.mesh().nodes();
        let f = load::assemble(&[load], nodes, model.lumped_mass()).unwrap();
        let (mut u, mut phi) = (vec![0.0; f.len()], vec![0.0; f.len()]);
        for (j, &lambda) in modes.eigenvalues.iter().enumerate() {
            modes.expand_into(j, &mut phi);
            let fj: f64 = phi.iter().zip(&f).map(|(p, f)| p * f).sum();
            u.iter_mut()
                .zip(&phi)
                .for_each(|(u, p)| *u += p * fj / lambda);
        }
        let peak = u
            .chunks_exact(3)
            .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
            .fold(0.0, f64::max);
        // R: half the 6 × 1 × 1 box's diagonal.
        let want = DEFAULT_LOAD_FRACTION * 2.0 * 0.5 * 38.0f64.sqrt();
        assert!((peak / want - 1.0).abs() < 1e-9, "{peak} vs {want}");
    }

    #[test]
    fn the_most_accurate_candidate_that_fits_wins() {
        let t = [
            row(10, 5.0, 6.0, 0.30),
            row(20, 9.0, 11.0, 0.20),
            row(40, 18.0, 25.0, 0.10),
        ];
        assert_eq!(select(&t, 100.0), Some(2));
        assert_eq!(select(&t, 25.0), Some(2));
        assert_eq!(select(&t, 24.9), Some(1));
        assert_eq!(select(&t, 11.0), Some(1));
        assert_eq!(select(&t, 6.0), Some(0));
    }

    #[test]
    fn both_the_median_and_the_p99_must_fit() {
        // The most accurate row's median fits 12 µs, its p99 does not.
        let t = [row(10, 5.0, 6.0, 0.30), row(40, 10.0, 30.0, 0.10)];
        assert_eq!(select(&t, 12.0), Some(0));
        // A p99 below the median cannot happen in a measurement, but the rule is both.
        let odd = [row(10, 20.0, 5.0, 0.1)];
        assert_eq!(select(&odd, 10.0), None);
    }

    #[test]
    fn nothing_fits_gives_none() {
        let t = [row(10, 5.0, 6.0, 0.30), row(20, 9.0, 11.0, 0.20)];
        assert_eq!(select(&t, 5.5), None);
        assert_eq!(select(&t, 0.001), None);
        assert_eq!(select(&[], 1e9), None);
        assert_eq!(select(&t, f64::NAN), None);
    }

    #[test]
    fn ties_go_to_the_smaller_p99_then_median_then_the_earlier_row() {
        let t = [
            row(10, 5.0, 9.0, 0.2),
            row(20, 6.0, 7.0, 0.2),
            row(30, 4.0, 7.0, 0.2),
            row(40, 4.0, 7.0, 0.2),
        ];
        assert_eq!(select(&t, 100.0), Some(2));
        let same = [row(10, 5.0, 6.0, 0.2), row(20, 5.0, 6.0, 0.2)];
        assert_eq!(select(&same, 100.0), Some(0));
    }

    #[test]
    fn a_non_finite_error_is_never_chosen() {
        let t = [row(10, 5.0, 6.0, f64::NAN), row(20, 9.0, 11.0, 0.5)];
        assert_eq!(select(&t, 100.0), Some(1));
        assert_eq!(select(&t[..1], 100.0), None);
    }

    #[test]
    fn mode_counts_are_a_quarter_a_half_and_all() {
        assert_eq!(mode_counts(40), vec![10, 20, 40]);
        assert_eq!(mode_counts(12), vec![3, 6, 12]);
        assert_eq!(mode_counts(5), vec![1, 3, 5]);
        assert_eq!(mode_counts(2), vec![1, 2]);
        assert_eq!(mode_counts(1), vec![1]);
    }

    #[test]
    fn candidates_are_every_combination() {
        let c = candidates(
            &[3, 6],
            &[PhiPrecision::F32, PhiPrecision::I16],
            &[Some(WeightKind::F32), Some(WeightKind::I8)],
            &[OutputSet::Surface, OutputSet::All],
        );
        assert_eq!(c.len(), 16);
        assert_eq!(
            c[0],
            Candidate {
                modes: 3,
                phi: PhiPrecision::F32,
                weights: Some(WeightKind::F32),
                output: OutputSet::Surface
            }
        );
        assert_eq!(c[15].modes, 6);
        assert_eq!(c[15].output, OutputSet::All);
        for (i, a) in c.iter().enumerate() {
            assert!(
                c[i + 1..].iter().all(|b| b != a),
                "repeated candidate {a:?}"
            );
        }
    }

    #[test]
    fn a_row_serializes_with_the_contract_names() {
        let mut m = row(6, 1.5, 2.5, 0.25);
        m.candidate.weights = Some(WeightKind::I16);
        m.candidate.phi = PhiPrecision::F16;
        let v = serde_json::to_value(m).unwrap();
        assert_eq!(
            v,
            serde_json::json!({
                "modes": 6, "phi": "f16", "weights": "i16", "output": "all",
                "step_us": 1.5, "p99_us": 2.5, "relative_error": 0.25
            })
        );
        assert!(serde_json::to_value(row(1, 1.0, 1.0, 0.0)).unwrap()["weights"].is_null());
    }
}
