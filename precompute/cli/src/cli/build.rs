//! `deepwarp build`: the linear modal subspace of a body, cut down to what one scene needs, as
//! a validated `.dwa` asset for the no_std runtime (ARCHITECTURE.md step 10).
//!
//! The asset's host-only metadata records how it was built (mesh, constants, anchors, modes,
//! damping) so that host tools such as `deepwarp bench` can rebuild the full-space system the
//! runtime is compared against; the runtime never reads it.

use super::budget::{self, BudgetArgs};
use super::common::{ModelArgs, check_output, emit_json, parse_list, write_atomic};
use super::corrections::{in_flags, refusal_in_flags};
use super::progress::Bars;
use super::render;
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use deepwarp_eval::assembly::{self, BuildReport};
use deepwarp_eval::budget::OutputSet;
use deepwarp_eval::damping;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::mesh::topology;
use deepwarp_fem::modal::{self, ModalOptions};
use deepwarp_learn::asset::{Damping, ModelModes, Provenance};
use deepwarp_learn::net::{self, NetFile, WeightKind};
use deepwarp_runtime::PhiPrecision;
use std::path::PathBuf;
use std::time::Instant;

/// Which nodes the runtime writes out.
/// The modes a build keeps without `--modes`: the shipped asset's r.
pub const DEFAULT_MODES: usize = 20;

/// The largest r a `--budget-us` search tries without `--modes`.
pub const BUDGET_MAX_MODES: usize = 40;

/// The `--render-order` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RenderOrder {
    /// The OBJ file's own `v` order.
    File,
    /// tobj's GPU order (one index per position, texture and normal corner).
    Gpu,
}

impl From<RenderOrder> for deepwarp_fem::mesh::obj::VertexOrder {
    fn from(o: RenderOrder) -> Self {
        match o {
            RenderOrder::File => Self::File,
            RenderOrder::Gpu => Self::Gpu,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OutputNodes {
    /// Every mesh node.
    All,
    /// Boundary-surface nodes only (what a renderer draws), plus the stencil neighbours they
    /// need when warping.
    Surface,
}

/// Weight kind for `--quantize`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Quantize {
    /// f32 weights (the reference).
    F32,
    /// i16 weights with per-channel scales.
    I16,
    /// i8 weights with per-channel scales.
    I8,
}

/// Storage of the mode rows Φ for `--phi`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Phi {
    /// f32 per entry (the reference).
    F32,
    /// IEEE binary16 per entry: half the bytes.
    F16,
    /// i16 per entry with one scale per mode: half the bytes.
    I16,
}

impl Phi {
    /// The runtime's precision.
    pub fn precision(self) -> PhiPrecision {
        match self {
            Phi::F32 => PhiPrecision::F32,
            Phi::F16 => PhiPrecision::F16,
            Phi::I16 => PhiPrecision::I16,
        }
    }
}

impl OutputNodes {
    /// The name the provenance records.
    fn name(self) -> &'static str {
        match self {
            OutputNodes::All => "all",
            OutputNodes::Surface => "surface",
        }
    }

    /// The budget search's output set.
    fn set(self) -> OutputSet {
        match self {
            OutputNodes::All => OutputSet::All,
            OutputNodes::Surface => OutputSet::Surface,
        }
    }
}

impl Quantize {
    fn kind(self) -> WeightKind {
        match self {
            Quantize::F32 => WeightKind::F32,
            Quantize::I16 => WeightKind::I16,
            Quantize::I8 => WeightKind::I8,
        }
    }
}

/// `file` with its weights stored as `kind` (see [`deepwarp_learn::net::requantize`]).
pub(super) fn requantize(file: NetFile, kind: WeightKind) -> Result<NetFile> {
    let from = file.kind();
    net::requantize(file, kind).map_err(|_| {
        anyhow::anyhow!(
            "--quantize {kind}: the network file holds {from} weights; quantize from the f32 file"
        )
    })
}

#[derive(Debug, Args)]
pub struct BuildArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Number of linear modes r kept in the asset [default: 20, the shipped asset's; with
    /// --budget-us, the largest r the search tries, 40 when not given].
    #[arg(long)]
    pub modes: Option<usize>,
    /// Rayleigh damping C = A·M + B·K, as "A,B" (per mode c_j = A + B λ_j).
    #[arg(long, default_value = "0,0", allow_hyphen_values = true)]
    pub rayleigh: String,
    /// Nodes the runtime outputs [default: all; with --budget-us, both are tried unless
    /// given]. Not with --render-mesh, which outputs exactly the nodes its vertices need.
    #[arg(long, value_enum)]
    pub output_nodes: Option<OutputNodes>,
    /// A render mesh (Wavefront OBJ; faces of more than three vertices are triangulated) to
    /// embed: each vertex gets the barycentric weights of the tet holding it, or of the nearest
    /// tet, extrapolated, for a vertex just outside; a vertex farther outside than that tet's
    /// longest edge is an error. The output nodes become the nodes with a nonzero weight (a
    /// `render` output set; with --warping or --net their stencil neighbours are stored, not
    /// output), and `play --out-obj` writes the deformed mesh. Not with --budget-us.
    #[arg(long, value_name = "FILE.obj")]
    pub render_mesh: Option<PathBuf>,
    /// The render mesh's vertex order: `file` keeps the OBJ's own `v` order (vertex k is the
    /// k-th `v` line: what a morph-target or skinning pipeline indexes by), `gpu` takes tobj's
    /// one-index-per-corner order (a vertex with two texture coordinates or normals becomes
    /// two, numbered by first use).
    #[arg(long, value_enum, default_value = "file", requires = "render_mesh")]
    pub render_order: RenderOrder,
    /// Stiffness warping (paper §6): store the gradient stencil and un-rotate each node's
    /// force by its local rotation every step (needs the runtime's `warping` feature).
    #[arg(long)]
    pub warping: bool,
    /// A correction network (`.dwn`, from `deepwarp train`) to embed: the runtime then
    /// outputs corrected displacements u = ũ + δu (needs a `net-*` runtime feature). Stores
    /// the gradient stencil and the static per-node feature data as well.
    #[arg(long)]
    pub net: Option<PathBuf>,
    /// Weight kind of the embedded network. An f32 file is quantized to i16 or i8 here, to
    /// the nearest levels (the i8 file `train` or `quantize` writes is fitted to the training
    /// data: give it to --net instead); a quantized file must match (quantized weights cannot
    /// be requantized faithfully). With --budget-us, every kind the file allows is tried
    /// unless given.
    #[arg(long, value_enum)]
    pub quantize: Option<Quantize>,
    /// Storage of the mode rows Φ: f32, or half the bytes as binary16 or i16 with one scale
    /// per mode (Φ dominates a large body's asset and its step's memory traffic) [default:
    /// f32; with --budget-us, all three are tried unless given].
    #[arg(long, value_enum)]
    pub phi: Option<Phi>,
    /// Deformation damping: the extra stiffness-proportional damping the nonlinear
    /// `--material` shows in deformed poses (its own K0 acting on the arcs a bending body's
    /// material swings along), measured on its static equilibria along the MODES lowest modes
    /// (default 6) and applied by the runtime in O(r) per step as c_j + g_j ρ²/(1 + s_j ρ²).
    /// Needs a nonlinear --material and --rayleigh with B > 0. Not with --budget-us.
    #[arg(long, value_name = "MODES", num_args = 0..=1, default_missing_value = "6")]
    pub deformation_damping: Option<usize>,
    /// Period correction: a modal mass per mode that gives stiffness warping the period the
    /// nonlinear `--material` has about a loaded equilibrium (warping's load turns with the
    /// body and stiffens it more), measured on both's static equilibria along the MODES
    /// lowest modes (default 2) and applied by the runtime in O(r) per step as
    /// μ_j = 1 + h_j ρ_f²/(1 + s_j ρ_f²), ρ_f the amplitude of the load's linear answer.
    /// Needs a nonlinear --material and --warping. Not with --budget-us.
    #[arg(long, value_name = "MODES", num_args = 0..=1, default_missing_value = "2")]
    pub period_correction: Option<usize>,
    /// Whirl correction: when a deflection turns about the body's axis (a load turning about
    /// a cantilever), keep only the share of the modal centrifugal load that is left once it is
    /// rotated back to the rest frame, as warping rotates every other load; the share is
    /// measured at warping's static equilibria along the MODES lowest modes (default 2, the
    /// plane the whirl turns in) and applied by the runtime in O(r) per step as a stiffness
    /// (1 − κ_j) ω² from the turning rate ω. A swing in one plane is unchanged. Needs a
    /// nonlinear --material, --warping and anchors off the body's mass centroid. Not with
    /// --budget-us.
    #[arg(long, value_name = "MODES", num_args = 0..=1, default_missing_value = "2")]
    pub whirl_correction: Option<usize>,
    #[command(flatten)]
    pub budget: BudgetArgs,
    /// The asset to write.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Write a summary as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn run(a: BuildArgs) -> Result<()> {
    let started = Instant::now();
    let kind = a.model.kind()?;
    if a.modes == Some(0) {
        bail!("--modes must be at least 1");
    }
    let budgeted = a.budget.budget_us.is_some();
    let r = a.modes.unwrap_or(if budgeted {
        BUDGET_MAX_MODES
    } else {
        DEFAULT_MODES
    });
    let [alpha, beta] = parse_list::<2>("--rayleigh", &a.rayleigh)?;
    if alpha < 0.0 || beta < 0.0 {
        bail!(
            "--rayleigh '{}': coefficients must be non-negative",
            a.rayleigh
        );
    }
    check_output(&a.output)?;
    if let Some(p) = &a.json {
        check_output(p)?;
    }
    if a.quantize.is_some() && a.net.is_none() {
        bail!("--quantize needs --net");
    }
    if a.render_mesh.is_some() && a.output_nodes.is_some() {
        bail!(
            "--render-mesh chooses the output nodes itself (the nodes its vertices need): drop --output-nodes"
        );
    }
    let plan = budget::plan(&a.budget)?;
    let corrections = damping::Corrections {
        deformation_damping: a.deformation_damping,
        period_correction: a.period_correction,
        whirl_correction: a.whirl_correction,
    };
    corrections
        .check(kind, beta, a.warping)
        .map_err(refusal_in_flags)?;
    if corrections.any() && plan.is_some() {
        bail!(
            "--deformation-damping, --period-correction and --whirl-correction are not measured by --budget-us: build without them"
        );
    }
    if a.render_mesh.is_some() && plan.is_some() {
        bail!(
            "--render-mesh fixes the output nodes, which --budget-us varies: build the render asset without --budget-us"
        );
    }
    let net_file = match &a.net {
        Some(path) => {
            let file = NetFile::read(path).with_context(|| format!("--net {}", path.display()))?;
            Some(match a.quantize {
                Some(q) => requantize(file, q.kind())?,
                None => file,
            })
        }
        None => None,
    };
    // The modes come from the linear law with the body's constants; the scene's nonlinear
    // material is recorded for the network correction (a later stage).
    let model = a.model.body.build_with(MaterialKind::Linear, true)?;
    let render = a
        .render_mesh
        .as_deref()
        .map(|path| render::embed_obj(path, model.mesh(), a.render_order.into()))
        .transpose()?;
    let modes = modal::compute_with_progress(&model, r, &ModalOptions::default(), &Bars::new())?;
    let buffers = ModelModes::new(&model, &modes);
    let output_nodes = a.output_nodes.unwrap_or(OutputNodes::All);
    let phi = a.phi.unwrap_or(Phi::F32);
    let body = &a.model.body;
    let provenance = Provenance {
        density: body.density,
        fix: body.fix.clone(),
        // Paths as given (relative ones to the directory `build` ran in), so that an asset
        // built inside a repository names its inputs the same way in every clone.
        fix_file: body.fix_file.as_deref().map(|p| p.display().to_string()),
        material: kind.name().to_string(),
        max_residual: modes.max_residual(),
        mesh: body.mesh.display().to_string(),
        modes: r,
        net: a.net.as_ref().map(|path| path.display().to_string()),
        net_kind: net_file.as_ref().map(|f| f.kind().to_string()),
        output_nodes: match &render {
            Some(_) => "render".to_string(),
            None => output_nodes.name().to_string(),
        },
        poisson: body.poisson,
        rayleigh: [alpha, beta],
        warping: a.warping,
        young: body.young,
    };
    if let Some(plan) = plan {
        let built = budget::Built {
            model: &model,
            modes: &modes,
            buffers: &buffers,
            net: net_file.as_ref(),
            provenance: &provenance,
            damping: Damping::Rayleigh { alpha, beta },
            started,
        };
        let request = budget::Request {
            model: &a.model,
            modes: r,
            warping: a.warping,
            phi: a.phi.map(Phi::precision),
            quantize: a.quantize.map(Quantize::kind),
            output: a.output_nodes.map(OutputNodes::set),
            asset: &a.output,
            json: a.json.as_deref(),
        };
        return budget::run(&request, plan, built);
    }
    let full = buffers.view(&model, a.warping || net_file.is_some());
    let outputs: Vec<usize> = match (&render, output_nodes) {
        (Some(r), _) => r.output_nodes(model.mesh()),
        (None, OutputNodes::All) => (0..model.mesh().node_count()).collect(),
        (None, OutputNodes::Surface) => topology::boundary_nodes(model.mesh()),
    };
    let mut asset = full.asset_for(&outputs, Damping::Rayleigh { alpha, beta }, a.warping)?;
    if let Some(r) = &render {
        asset = r.attach(model.mesh(), asset)?;
    }
    let truth = corrections
        .any()
        .then(|| a.model.body.build_with(kind, true))
        .transpose()?;
    let additions = assembly::Additions {
        net: net_file.as_ref(),
        poisson: a.model.body.poisson,
        corrections,
        beta,
        truth: truth.as_ref(),
    };
    let (mut asset, measured) =
        assembly::add(asset, &model, &buffers, &additions, &Bars::new()).map_err(in_flags)?;
    asset.metadata = provenance.to_json()?;
    let bytes = asset.to_bytes_with(phi.precision())?;
    let mut out = BuildReport::new(&asset, &bytes, phi.precision(), &modes, a.warping, started)?;
    out.render = render.as_ref().map(render::Embedded::report);
    out.add_corrections(&measured);
    write_atomic(&a.output, &bytes).with_context(|| "writing the asset")?;
    emit_json(a.json.as_deref(), &out)
}
