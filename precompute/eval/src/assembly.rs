//! What `deepwarp build` adds to a body's modal asset beyond its modes: the correction network
//! with its static per-node data, and the dynamics corrections measured on the nonlinear body
//! ([`crate::damping::Corrections`]); and what it reports about the asset it wrote
//! ([`BuildReport`]).

use crate::budget;
use crate::damping::{Corrections, Measured, ModeRatios};
use crate::error::EvalError;
use deepwarp_fem::fem::Model;
use deepwarp_fem::modal::Modes;
use deepwarp_fem::progress::Progress;
use deepwarp_learn::asset::{ModalAsset, ModelModes, RuntimeSizes};
use deepwarp_learn::features::StaticNodeData;
use deepwarp_learn::net::NetFile;
use deepwarp_runtime::PhiPrecision;
use serde::Serialize;
use std::time::Instant;

/// The additions and what they need.
pub struct Additions<'a> {
    /// The network to embed, if any.
    pub net: Option<&'a NetFile>,
    /// The body's Poisson ratio (a network input).
    pub poisson: f64,
    /// The corrections to measure.
    pub corrections: Corrections,
    /// The stiffness-proportional Rayleigh coefficient (what the deformation damping scales).
    pub beta: f64,
    /// The nonlinear body the corrections are measured on (needed when any is asked for).
    pub truth: Option<&'a Model>,
}

impl std::fmt::Debug for Additions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Additions")
            .field("net", &self.net.map(NetFile::kind))
            .field("poisson", &self.poisson)
            .field("corrections", &self.corrections)
            .field("beta", &self.beta)
            .field("truth", &self.truth.is_some())
            .finish()
    }
}

/// `asset` (of the linear body `lin` with modes `modes`) with `add`'s network and measured
/// corrections, and what the measurement found. A network trained on bodies held less than
/// this one is reported through `progress` as a warning.
///
/// # Errors
/// [`EvalError`] for the static node data, the network's embedding, a correction asked for
/// without a `truth`, or the measurement.
pub fn add(
    mut asset: ModalAsset,
    lin: &Model,
    modes: &ModelModes,
    add: &Additions<'_>,
    progress: &dyn Progress,
) -> Result<(ModalAsset, Measured), EvalError> {
    let mut measured = Measured::default();
    if add.net.is_none() && !add.corrections.any() {
        return Ok((asset, measured));
    }
    let data = StaticNodeData::from_fixed_dofs(lin.mesh(), lin.fixed_dofs())?;
    if let Some(file) = add.net {
        if let Some(w) = file.hold_warning(&data) {
            progress.warn(&w);
        }
        asset = asset.with_net(&data, add.poisson, file.to_bytes()?)?;
    }
    if add.corrections.any() {
        let Some(truth) = add.truth else {
            return Err(EvalError::Invalid(
                "the dynamics corrections need the nonlinear body".into(),
            ));
        };
        measured = add
            .corrections
            .measure(truth, lin, modes, &data, add.beta, progress)?;
        asset.deformation_damping = measured.deformation_damping.clone();
        asset.period_correction = measured.period_correction.clone();
        asset.whirl_correction = measured.whirl_correction.clone();
    }
    Ok((asset, measured))
}

/// What `deepwarp build --json` reports about an asset it wrote.
#[derive(Debug, Serialize)]
pub struct BuildReport {
    bytes: usize,
    /// Memory one instance needs: the model (the asset, read in place), its prepared data and
    /// one state.
    runtime_bytes: usize,
    /// The read-only model, shared by every instance: the asset's bytes.
    model_bytes: usize,
    /// The prepared data every instance borrows (the modal law's plan, the widened network
    /// weights), once per model.
    prepared_bytes: usize,
    /// Storage of Φ: `f32`, `f16` or `i16`.
    phi: &'static str,
    /// One instance's state.
    state_bytes: usize,
    modes: usize,
    output_nodes: usize,
    stored_nodes: usize,
    warping: bool,
    net: Option<String>,
    frequencies_hz: Vec<f64>,
    max_residual: f64,
    wall_seconds: f64,
    /// The embedded render mesh, with `--render-mesh`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub render: Option<RenderReport>,
    /// With `--deformation-damping`: per mode (ι_j, g_j, s_j), as the runtime applies them.
    #[serde(skip_serializing_if = "Option::is_none")]
    deformation_damping: Option<Vec<[f64; 3]>>,
    /// With `--deformation-damping`: per measured mode, `[ρ, λ_eff / λ_j]` at each amplitude
    /// whose static solves converged ([`crate::damping::mode_ratios`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    deformation_damping_ratios: Option<Vec<Vec<[f64; 2]>>>,
    /// With `--period-correction`: per mode (ι_j, h_j, s_j), as the runtime applies them.
    #[serde(skip_serializing_if = "Option::is_none")]
    period_correction: Option<Vec<[f64; 3]>>,
    /// With `--period-correction`: per measured mode, `[ρ, t_truth, t_warped]` (the truth's
    /// and warping's stiffness along the mode about their equilibria, over λ_j) at each
    /// amplitude whose static solves converged ([`crate::damping::tangent_stiffness`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    period_correction_stiffness: Option<Vec<Vec<[f64; 3]>>>,
    /// With `--whirl-correction`: per mode (ι_j, h_j, s_j), as the runtime applies them.
    #[serde(skip_serializing_if = "Option::is_none")]
    whirl_correction: Option<Vec<[f64; 3]>>,
    /// With `--whirl-correction`: the axis the whirl turns about (anchors' centroid to mass
    /// centroid, unit).
    #[serde(skip_serializing_if = "Option::is_none")]
    whirl_axis: Option<[f64; 3]>,
    /// With `--whirl-correction`: per measured mode, `[ρ, κ]` (the share of the centrifugal
    /// load left after rotating it back, over its small-amplitude value) at each amplitude
    /// whose static solves converged ([`crate::damping::whirl()`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    whirl_share: Option<Vec<Vec<[f64; 2]>>>,
    /// With `--budget-us`: the budget, µs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub budget_us: Option<f64>,
    /// With `--budget-us`: the reference load of the accuracy score, as `--budget-load` spells
    /// loads.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub budget_load: Option<Vec<String>>,
    /// With `--budget-us`: every configuration measured.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub candidates: Option<Vec<budget::Measured>>,
    /// With `--budget-us`: the configuration written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chosen: Option<budget::Measured>,
}

/// What `deepwarp build --json` reports about an embedded render mesh.
#[derive(Debug, Serialize)]
pub struct RenderReport {
    /// The render mesh's vertices.
    pub vertices: usize,
    /// Its triangles.
    pub triangles: usize,
    /// Vertices outside the simulation mesh (embedded in their nearest tet, extrapolated).
    pub outside: usize,
    /// The largest distance of such a vertex from its tet (mesh units).
    pub max_outside_distance: f64,
    /// Wall time of reading the OBJ and embedding its vertices.
    pub embed_seconds: f64,
}

impl BuildReport {
    /// The report of `asset`, encoded as `bytes` with Φ in `phi`, cut from `modes`, with
    /// `warping`; the wall time counts from `started`. No render mesh, no corrections, no
    /// budget (set or add those after).
    ///
    /// # Errors
    /// [`EvalError`] if `bytes` is no valid asset or its network does not decode.
    pub fn new(
        asset: &ModalAsset,
        bytes: &[u8],
        phi: PhiPrecision,
        modes: &Modes,
        warping: bool,
        started: Instant,
    ) -> Result<Self, EvalError> {
        let sizes = RuntimeSizes::of(bytes)?;
        let r = asset.mode_count();
        let net = match &asset.net {
            Some(n) => Some(NetFile::from_bytes(&n.network)?.kind().to_string()),
            None => None,
        };
        Ok(Self {
            bytes: bytes.len(),
            runtime_bytes: sizes.model_bytes + sizes.prepared_bytes + sizes.state_bytes,
            prepared_bytes: sizes.prepared_bytes,
            model_bytes: sizes.model_bytes,
            phi: budget::phi_name(phi),
            state_bytes: sizes.state_bytes,
            modes: r,
            output_nodes: asset.output_nodes.len(),
            stored_nodes: asset.stored_node_count(),
            warping,
            net,
            frequencies_hz: modes.frequencies_hz().into_iter().take(r).collect(),
            max_residual: modes
                .residuals()
                .iter()
                .take(r)
                .fold(0.0, |m: f64, &x| m.max(x)),
            wall_seconds: started.elapsed().as_secs_f64(),
            render: None,
            deformation_damping: None,
            deformation_damping_ratios: None,
            period_correction: None,
            period_correction_stiffness: None,
            whirl_correction: None,
            whirl_axis: None,
            whirl_share: None,
            budget_us: None,
            budget_load: None,
            candidates: None,
            chosen: None,
        })
    }

    /// The measured dynamics corrections' coefficients and measurements (each only when
    /// asked for).
    pub fn add_corrections(&mut self, m: &Measured) {
        if !m.deformation_damping.is_empty() {
            self.deformation_damping = Some(m.deformation_damping.clone());
            let pairs = m.deformation_ratios.iter().map(ModeRatios::pairs);
            self.deformation_damping_ratios = Some(pairs.collect());
        }
        if !m.period_correction.is_empty() {
            self.period_correction = Some(m.period_correction.clone());
            let triples = m
                .period_stiffness
                .iter()
                .map(|t| t.iter().map(|&(rho, t, w)| [rho, t, w]).collect());
            self.period_correction_stiffness = Some(triples.collect());
        }
        if !m.whirl_correction.is_empty() {
            self.whirl_correction = Some(m.whirl_correction.clone());
            self.whirl_axis = m.whirl_axis;
            self.whirl_share = Some(m.whirl_shares.clone());
        }
    }
}
