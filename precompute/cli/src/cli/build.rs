//! `deepwarp build`: the linear modal subspace of a body, cut down to what one scene needs, as
//! a validated `.dwa` asset for the no_std runtime (ARCHITECTURE.md step 10).
//!
//! The asset's host-only metadata records how it was built (mesh, constants, anchors, modes,
//! damping) so that host tools such as `deepwarp bench` can rebuild the full-space system the
//! runtime is compared against; the runtime never reads it.

use super::budget::{self, BudgetArgs};
use super::common::{BodyArgs, ModelArgs, check_output, emit_json, parse_list, write_atomic};
use super::corrections::{CorrectionArgs, in_flags, refusal_in_flags};
use super::progress::Bars;
use super::render;
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use deepwarp_eval::assembly::{self, BuildReport};
use deepwarp_eval::body::Body;
use deepwarp_eval::budget::OutputSet;
use deepwarp_eval::corrections::{BodyFacts, Request};
use deepwarp_eval::scene::{Scene, SceneOutput};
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

/// The body flags of `build`: those of every body command, each left out with `--scene`
/// (the scene gives them).
#[derive(Debug, Args)]
pub struct BuildBody {
    /// Tetrahedral mesh (.msh, .node/.ele, .mesh, .vtu) [required without --scene].
    #[arg(long)]
    pub mesh: Option<PathBuf>,
    /// Young's modulus k (Pa in mesh units), > 0 [required without --scene].
    #[arg(long, allow_negative_numbers = true)]
    pub young: Option<f64>,
    /// Poisson's ratio ν, in (-1, 0.5) [required without --scene].
    #[arg(long, allow_negative_numbers = true)]
    pub poisson: Option<f64>,
    /// Mass density ρ [default: 1000].
    #[arg(long, allow_negative_numbers = true)]
    pub density: Option<f64>,
    /// Anchored region, e.g. "x<=0.001"; all three DOFs of its nodes are fixed. Repeatable.
    #[arg(long)]
    pub fix: Vec<String>,
    /// Anchored DOFs file (first line the count, then 0-based DOF indices), as in the paper's
    /// meshes (`NAME.fixed.txt`).
    #[arg(long)]
    pub fix_file: Option<PathBuf>,
    /// Constitutive law: linear, corotational, stvk or neo-hookean [required without --scene].
    #[arg(long)]
    pub material: Option<String>,
}

impl BuildBody {
    /// The body flags as every body command takes them.
    fn model_args(&self) -> Result<ModelArgs> {
        let need = |name: &str| anyhow::anyhow!("--{name} is required (or give --scene)");
        Ok(ModelArgs {
            body: BodyArgs {
                mesh: self.mesh.clone().ok_or_else(|| need("mesh"))?,
                young: self.young.ok_or_else(|| need("young"))?,
                poisson: self.poisson.ok_or_else(|| need("poisson"))?,
                density: self.density.unwrap_or(1000.0),
                fix: self.fix.clone(),
                fix_file: self.fix_file.clone(),
            },
            material: self.material.clone().ok_or_else(|| need("material"))?,
        })
    }
}

#[derive(Debug, Args)]
pub struct BuildArgs {
    #[command(flatten)]
    pub body: BuildBody,
    /// A scene file (TOML, as `eval` reads): build exactly the asset `eval --scene` scores
    /// as `deepwarp` on it (its body, material, Rayleigh damping, output nodes and network,
    /// with warping, the largest of its `modes` computed, f32 weights and Φ, and the
    /// corrections `eval` decides on), so that what was measured is what ships. --modes
    /// picks another of the scene's r, --quantize and --phi another of its rows, and the
    /// correction flags act over its `[corrections]` table as in `eval`.
    #[arg(long, value_name = "FILE.toml", conflicts_with_all = [
        "mesh", "young", "poisson", "density", "fix", "fix_file", "material", "rayleigh",
        "output_nodes", "render_mesh", "warping", "net", "budget_us",
    ])]
    pub scene: Option<PathBuf>,
    /// Number of linear modes r kept in the asset [default: 20, the shipped asset's; with
    /// --budget-us, the largest r the search tries, 40 when not given; with --scene, the
    /// scene's largest].
    #[arg(long)]
    pub modes: Option<usize>,
    /// Rayleigh damping C = A·M + B·K, as "A,B" (per mode c_j = A + B λ_j) [default: 0,0].
    #[arg(long, allow_hyphen_values = true)]
    pub rayleigh: Option<String>,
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
    /// The dynamics corrections (each on by default where the body's static measurement
    /// shows it helps).
    #[command(flatten)]
    pub corrections: CorrectionArgs,
    #[command(flatten)]
    pub budget: BudgetArgs,
    /// The asset to write.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Write a summary as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// What a build is made of: from the flags, or from a scene file as `eval` scores it.
struct Spec {
    model: ModelArgs,
    rayleigh: [f64; 2],
    warping: bool,
    net: Option<PathBuf>,
    /// The scene's i8 file of its network (what `eval`'s i8 rows embed).
    net_i8: Option<PathBuf>,
    output_nodes: Option<OutputNodes>,
    /// The modes computed (the corrections are measured on them, and a budget search cuts
    /// its candidates from them).
    computed: usize,
    /// The modes the asset keeps.
    kept: usize,
    corrections: Request,
}

impl Spec {
    fn of_flags(a: &BuildArgs) -> Result<Self> {
        let r = a.modes.unwrap_or(if a.budget.budget_us.is_some() {
            BUDGET_MAX_MODES
        } else {
            DEFAULT_MODES
        });
        let rayleigh = a.rayleigh.as_deref().unwrap_or("0,0");
        let [alpha, beta] = parse_list::<2>("--rayleigh", rayleigh)?;
        if alpha < 0.0 || beta < 0.0 {
            bail!("--rayleigh '{rayleigh}': coefficients must be non-negative");
        }
        Ok(Self {
            model: a.body.model_args()?,
            rayleigh: [alpha, beta],
            warping: a.warping,
            net: a.net.clone(),
            net_i8: None,
            output_nodes: a.output_nodes,
            computed: r,
            kept: r,
            corrections: a.corrections.request,
        })
    }

    /// The configuration `eval --scene` scores as `deepwarp`: warping, the scene's network,
    /// its largest r's modes (cut to --modes), its corrections under the flags'.
    fn of_scene(path: &std::path::Path, a: &BuildArgs) -> Result<Self> {
        let scene = Scene::read(path)?;
        let (computed, kept) = scene
            .deepwarp_modes(a.modes)
            .map_err(|e| anyhow::anyhow!("--scene {}: {e}", path.display()))?;
        let body = Body::of_scene(&scene);
        Ok(Self {
            model: ModelArgs {
                body: BodyArgs {
                    mesh: body.mesh,
                    young: body.young,
                    poisson: body.poisson,
                    density: body.density,
                    fix: body.fix,
                    fix_file: body.fix_file,
                },
                material: scene.material.name().to_string(),
            },
            rayleigh: scene.rayleigh,
            warping: true,
            net: scene.net.clone(),
            net_i8: scene.net_i8.clone(),
            output_nodes: Some(match scene.output {
                SceneOutput::All => OutputNodes::All,
                SceneOutput::Surface => OutputNodes::Surface,
            }),
            computed,
            kept,
            corrections: a.corrections.request.over(scene.corrections),
        })
    }
}

pub fn run(a: BuildArgs) -> Result<()> {
    let started = Instant::now();
    if a.modes == Some(0) {
        bail!("--modes must be at least 1");
    }
    let spec = match &a.scene {
        Some(path) => Spec::of_scene(path, &a)?,
        None => Spec::of_flags(&a)?,
    };
    let kind = spec.model.kind()?;
    let [alpha, beta] = spec.rayleigh;
    check_output(&a.output)?;
    if let Some(p) = &a.json {
        check_output(p)?;
    }
    if a.quantize.is_some() && spec.net.is_none() {
        bail!("--quantize needs --net");
    }
    if a.render_mesh.is_some() && a.output_nodes.is_some() {
        bail!(
            "--render-mesh chooses the output nodes itself (the nodes its vertices need): drop --output-nodes"
        );
    }
    let plan = budget::plan(&a.budget)?;
    let facts = BodyFacts {
        material: kind,
        beta,
        warping: spec.warping,
    };
    spec.corrections.check(&facts).map_err(refusal_in_flags)?;
    if a.render_mesh.is_some() && plan.is_some() {
        bail!(
            "--render-mesh fixes the output nodes, which --budget-us varies: build the render asset without --budget-us"
        );
    }
    let net_file = match (&spec.net, a.quantize, &spec.net_i8) {
        (Some(_), Some(Quantize::I8), Some(fitted)) => {
            Some(NetFile::read(fitted).with_context(|| format!("net_i8 {}", fitted.display()))?)
        }
        (Some(path), q, _) => {
            let file = NetFile::read(path).with_context(|| format!("--net {}", path.display()))?;
            Some(match q {
                Some(q) => requantize(file, q.kind())?,
                None => file,
            })
        }
        (None, ..) => None,
    };
    // The modes come from the linear law with the body's constants; the scene's nonlinear
    // material is what the network and the corrections correct toward.
    let model = spec.model.body.build_with(MaterialKind::Linear, true)?;
    let render = a
        .render_mesh
        .as_deref()
        .map(|path| render::embed_obj(path, model.mesh(), a.render_order.into()))
        .transpose()?;
    let modes = modal::compute_with_progress(
        &model,
        spec.computed,
        &ModalOptions::default(),
        &Bars::new(),
    )?;
    let all = ModelModes::new(&model, &modes);
    let truth = spec
        .corrections
        .needs_measuring(&facts)
        .then(|| spec.model.body.build_with(kind, true))
        .transpose()?;
    let chosen = assembly::choose(
        &spec.corrections,
        &facts,
        truth.as_ref(),
        &model,
        &all,
        &Bars::new(),
    )
    .map_err(in_flags)?;
    let output_nodes = spec.output_nodes.unwrap_or(OutputNodes::All);
    let phi = a.phi.unwrap_or(Phi::F32);
    let body = &spec.model.body;
    let provenance = Provenance {
        density: body.density,
        fix: body.fix.clone(),
        // Paths as given (relative ones to the directory `build` ran in), so that an asset
        // built inside a repository names its inputs the same way in every clone.
        fix_file: body.fix_file.as_deref().map(|p| p.display().to_string()),
        material: kind.name().to_string(),
        max_residual: modes
            .residuals()
            .iter()
            .take(spec.kept)
            .fold(0.0, |m: f64, &x| m.max(x)),
        mesh: body.mesh.display().to_string(),
        modes: spec.kept,
        net: spec.net.as_ref().map(|path| path.display().to_string()),
        net_kind: net_file.as_ref().map(|f| f.kind().to_string()),
        output_nodes: match &render {
            Some(_) => "render".to_string(),
            None => output_nodes.name().to_string(),
        },
        poisson: body.poisson,
        rayleigh: [alpha, beta],
        warping: spec.warping,
        young: body.young,
    };
    if let Some(plan) = plan {
        let built = budget::Built {
            model: &model,
            modes: &modes,
            buffers: &all,
            net: net_file.as_ref(),
            provenance: &provenance,
            damping: Damping::Rayleigh { alpha, beta },
            corrections: &chosen,
            started,
        };
        let request = budget::Request {
            model: &spec.model,
            modes: spec.computed,
            warping: spec.warping,
            phi: a.phi.map(Phi::precision),
            quantize: a.quantize.map(Quantize::kind),
            output: a.output_nodes.map(OutputNodes::set),
            asset: &a.output,
            json: a.json.as_deref(),
        };
        return budget::run(&request, plan, built);
    }
    let buffers = all.truncated(spec.kept);
    let full = buffers.view(&model, spec.warping || net_file.is_some());
    let outputs: Vec<usize> = match (&render, output_nodes) {
        (Some(r), _) => r.output_nodes(model.mesh()),
        (None, OutputNodes::All) => (0..model.mesh().node_count()).collect(),
        (None, OutputNodes::Surface) => topology::boundary_nodes(model.mesh()),
    };
    let mut asset = full.asset_for(&outputs, Damping::Rayleigh { alpha, beta }, spec.warping)?;
    if let Some(r) = &render {
        asset = r.attach(model.mesh(), asset)?;
    }
    let additions = assembly::Additions {
        net: net_file.as_ref(),
        poisson: body.poisson,
        corrections: &chosen,
    };
    let mut asset = assembly::add(asset, &model, &additions, &Bars::new()).map_err(in_flags)?;
    asset.metadata = provenance.to_json()?;
    let bytes = asset.to_bytes_with(phi.precision())?;
    let mut out = BuildReport::new(
        &asset,
        &bytes,
        phi.precision(),
        &modes,
        spec.warping,
        started,
    )?;
    out.render = render.as_ref().map(render::Embedded::report);
    out.add_corrections(&chosen);
    write_atomic(&a.output, &bytes).with_context(|| "writing the asset")?;
    emit_json(a.json.as_deref(), &out)
}
