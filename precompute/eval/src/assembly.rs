//! What `deepwarp build` adds to a body's modal asset beyond its modes: the correction network
//! with its static per-node data, and the dynamics corrections measured on the nonlinear body
//! ([`crate::corrections`]); and what it reports about the asset it wrote
//! ([`BuildReport`]).

use crate::budget;
use crate::corrections::{Bench, BodyFacts, Chosen, Request};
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
    /// The dynamics corrections ([`choose`]); those that are on go into the asset.
    pub corrections: &'a Chosen,
}

impl std::fmt::Debug for Additions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Additions")
            .field("net", &self.net.map(NetFile::kind))
            .field("poisson", &self.poisson)
            .field("corrections", &self.corrections.names())
            .finish()
    }
}

/// Decides the dynamics corrections of the linear body `lin` with modes `modes`
/// ([`Request::choose`]), measuring on `truth`, the same body with its nonlinear law, when
/// any has to be measured.
///
/// # Errors
/// [`EvalError`] for a forced correction the body cannot have or its measurement, the static
/// node data, or a measurement without a `truth`.
pub fn choose(
    request: &Request,
    body: &BodyFacts,
    truth: Option<&Model>,
    lin: &Model,
    modes: &ModelModes,
    progress: &dyn Progress,
) -> Result<Chosen, EvalError> {
    request.check(body)?;
    if !request.needs_measuring(body) {
        return Ok(request.choose(body, None, progress)?);
    }
    let Some(truth) = truth else {
        return Err(EvalError::Invalid(
            "the dynamics corrections need the nonlinear body".into(),
        ));
    };
    let data = StaticNodeData::from_fixed_dofs(lin.mesh(), lin.fixed_dofs())?;
    let bench = Bench {
        truth,
        lin,
        modes,
        data: &data,
        beta: body.beta,
    };
    Ok(request.choose(body, Some(&bench), progress)?)
}

/// `asset` (of the linear body `lin`) with `add`'s network and the corrections that are on. A
/// network trained on bodies held less than this one is reported through `progress` as a
/// warning.
///
/// # Errors
/// [`EvalError`] for the static node data or the network's embedding.
pub fn add(
    mut asset: ModalAsset,
    lin: &Model,
    add: &Additions<'_>,
    progress: &dyn Progress,
) -> Result<ModalAsset, EvalError> {
    add.corrections.apply(&mut asset);
    if let Some(file) = add.net {
        let data = StaticNodeData::from_fixed_dofs(lin.mesh(), lin.fixed_dofs())?;
        if let Some(w) = file.hold_warning(&data) {
            progress.warn(&w);
        }
        asset = asset.with_net(&data, add.poisson, file.to_bytes()?)?;
    }
    Ok(asset)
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
    /// Every dynamics correction: on or off, and why ([`crate::corrections::Decision`]).
    pub corrections: Vec<crate::corrections::Decision>,
    /// Per correction that is on, its coefficients under its key (`deformation_damping`: per
    /// mode (ι_j, g_j, s_j), as the runtime applies them) and what its measurement showed
    /// (`deformation_damping_ratios`: per measured mode `[ρ, λ_eff / λ_j]`;
    /// `period_correction_stiffness`: `[ρ, t_truth, t_warped]`; `whirl_axis`, and
    /// `whirl_share`: `[ρ, κ]`), each at the amplitudes whose static solves converged.
    #[serde(flatten)]
    measured: serde_json::Map<String, serde_json::Value>,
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
            corrections: Vec::new(),
            measured: serde_json::Map::new(),
            budget_us: None,
            budget_load: None,
            candidates: None,
            chosen: None,
        })
    }

    /// The corrections' decisions, and the coefficients and measurements of each one that
    /// is on.
    pub fn add_corrections(&mut self, chosen: &Chosen) {
        for d in chosen.decisions.iter().filter(|d| d.on) {
            let coefficients = serde_json::to_value(&d.coefficients).unwrap_or_default();
            self.measured.insert(d.name.to_string(), coefficients);
            for (key, value) in &d.detail {
                self.measured.insert((*key).to_string(), value.clone());
            }
        }
        self.corrections = chosen.decisions.clone();
    }
}
