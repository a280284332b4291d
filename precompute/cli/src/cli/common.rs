//! Pieces shared by the subcommands: the model flags, anchors, atomic output.

use super::progress::Bars;
use deepwarp_runtime::{Model as RuntimeModel, OwnedModel, OwnedState};
use anyhow::{Context, Result, bail};
use clap::Args;
use deepwarp_fem::fem::Model;
use deepwarp_fem::material::{self, MaterialKind};
use deepwarp_fem::mesh::{self, TetMesh};
use deepwarp_fem::region::Region;
use deepwarp_learn::asset::Provenance;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The flags that define a body: mesh, elastic constants, density, anchors.
#[derive(Debug, Args, Clone)]
pub struct BodyArgs {
    /// Tetrahedral mesh (.msh, .node/.ele, .mesh, .vtu).
    #[arg(long)]
    pub mesh: PathBuf,
    /// Young's modulus k (Pa in mesh units), > 0.
    #[arg(long, allow_negative_numbers = true)]
    pub young: f64,
    /// Poisson's ratio ν, in (-1, 0.5).
    #[arg(long, allow_negative_numbers = true)]
    pub poisson: f64,
    /// Mass density ρ.
    #[arg(long, default_value_t = 1000.0, allow_negative_numbers = true)]
    pub density: f64,
    /// Anchored region, e.g. "x<=0.001"; all three DOFs of its nodes are fixed. Repeatable.
    #[arg(long)]
    pub fix: Vec<String>,
    /// Anchored DOFs file (first line the count, then 0-based DOF indices), as in the paper's
    /// meshes (`NAME.fixed.txt`).
    #[arg(long)]
    pub fix_file: Option<PathBuf>,
}

impl BodyArgs {
    /// Read the mesh, validate the constants and anchors, build the FEM model with `kind`.
    pub fn build_with(&self, kind: MaterialKind, require_anchor: bool) -> Result<Model> {
        let law = material::make(kind, self.young, self.poisson)?;
        let mesh = mesh::read_with_progress(&self.mesh, &Bars::new())?;
        let fixed = fixed_dofs(&mesh, &self.fix, self.fix_file.as_deref())?;
        if require_anchor && !fixed.iter().any(|&f| f) {
            bail!(
                "no anchored node: pass --fix REGION or --fix-file FILE (a free body's static problem is singular)"
            );
        }
        Ok(Model::new(mesh, law, self.density, fixed)?)
    }

    /// The body an asset was built from, as its build provenance records it.
    pub fn from_provenance(p: &Provenance) -> Self {
        Self {
            mesh: PathBuf::from(&p.mesh),
            young: p.young,
            poisson: p.poisson,
            density: p.density,
            fix: p.fix.clone(),
            fix_file: p.fix_file.as_deref().map(PathBuf::from),
        }
    }
}

/// A path made absolute (when it exists), as text: how provenance records name files.
pub fn absolute(p: &Path) -> String {
    std::fs::canonicalize(p)
        .unwrap_or_else(|_| p.to_path_buf())
        .to_string_lossy()
        .into_owned()
}

/// A body plus its constitutive law.
#[derive(Debug, Args, Clone)]
pub struct ModelArgs {
    #[command(flatten)]
    pub body: BodyArgs,
    /// Constitutive law: linear, corotational, stvk or neo-hookean.
    #[arg(long)]
    pub material: String,
}

impl ModelArgs {
    /// The material kind, validated.
    pub fn kind(&self) -> Result<MaterialKind> {
        Ok(self.material.parse()?)
    }

    /// Read the mesh, validate the material and anchors, build the FEM model.
    pub fn build(&self, require_anchor: bool) -> Result<Model> {
        let kind = self.kind()?;
        self.body.build_with(kind, require_anchor)
    }
}

/// The anchored-DOF mask (length 3N) from `--fix` regions and a `--fix-file`.
pub fn fixed_dofs(mesh: &TetMesh, regions: &[String], file: Option<&Path>) -> Result<Vec<bool>> {
    let mut fixed = vec![false; 3 * mesh.node_count()];
    for r in regions {
        let region: Region = r.parse()?;
        let sel = region.select(mesh.nodes());
        if sel.is_empty() {
            bail!("--fix region '{region}' matches no node of the mesh");
        }
        for i in sel {
            fixed[3 * i..3 * i + 3].fill(true);
        }
    }
    if let Some(path) = file {
        for dof in read_fix_file(path, fixed.len())? {
            fixed[dof] = true;
        }
    }
    Ok(fixed)
}

/// Read an anchored-DOF file: the count on the first line, then one 0-based DOF per line.
pub fn read_fix_file(path: &Path, dof_count: usize) -> Result<Vec<usize>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((line, first)) = lines.next() else {
        bail!("{}: empty anchored-DOF file", path.display());
    };
    let count: usize = first.parse().map_err(|_| {
        anyhow::anyhow!(
            "{}:{line}: expected the DOF count, got '{first}'",
            path.display()
        )
    })?;
    let mut dofs = Vec::with_capacity(count);
    for (line, l) in lines {
        let dof: usize = l.parse().map_err(|_| {
            anyhow::anyhow!("{}:{line}: expected a DOF index, got '{l}'", path.display())
        })?;
        if dof >= dof_count {
            bail!(
                "{}:{line}: DOF {dof} out of range (the mesh has {dof_count} DOFs)",
                path.display()
            );
        }
        dofs.push(dof);
    }
    if dofs.len() != count {
        bail!(
            "{}: header says {count} DOFs but the file lists {}",
            path.display(),
            dofs.len()
        );
    }
    if dofs.is_empty() {
        bail!("{}: lists no anchored DOF", path.display());
    }
    Ok(dofs)
}

/// Parse `A,B`-style lists of numbers.
pub fn parse_list<const N: usize>(flag: &str, text: &str) -> Result<[f64; N]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        bail!("{flag} '{text}': expected {N} comma-separated numbers");
    }
    let mut out = [0.0_f64; N];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p
            .parse()
            .map_err(|_| anyhow::anyhow!("{flag} '{text}': '{p}' is not a number"))?;
        if !o.is_finite() {
            bail!("{flag} '{text}': '{p}' is not finite");
        }
    }
    Ok(out)
}

/// Write a file atomically: a temporary file beside it, renamed into place on success, so a
/// failure never leaves a partial file under the final name.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let name = path
        .file_name()
        .with_context(|| format!("{}: not a file path", path.display()))?;
    let tmp = path.with_file_name(format!(".{}.tmp", name.to_string_lossy()));
    std::fs::write(&tmp, bytes).with_context(|| format!("{}", path.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("{}", path.display()))?;
    Ok(())
}

/// `value` as pretty JSON. It goes through a `serde_json::Value`, whose maps are sorted, so
/// every object's keys come out in alphabetical order whatever the struct's field order.
pub fn json_text<T: Serialize + ?Sized>(value: &T) -> Result<String> {
    Ok(serde_json::to_string_pretty(&serde_json::to_value(value)?)?)
}

/// Write one JSON object atomically.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    let mut text = json_text(value)?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// The command's result: written to `--json FILE` when given, else printed to stdout.
pub fn emit_json<T: Serialize + ?Sized>(path: Option<&Path>, value: &T) -> Result<()> {
    match path {
        Some(p) => write_json(p, value),
        None => {
            println!("{}", json_text(value)?);
            Ok(())
        }
    }
}

/// Check up front that an output file can be created (its folder exists), so a long run does
/// not fail at the very end.
pub fn check_output(path: &Path) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        bail!(
            "{}: output folder {} does not exist",
            path.display(),
            dir.display()
        );
    }
    Ok(())
}

/// Node displacements (length-3N vector) as one `[x, y, z]` per node.
pub fn per_node(u: &[f64]) -> Vec<[f64; 3]> {
    u.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

/// The largest nodal displacement magnitude.
pub fn max_displacement(u: &[f64]) -> f64 {
    u.chunks_exact(3)
        .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
        .fold(0.0, f64::max)
}

/// The mean displacement over a set of nodes.
pub fn mean_displacement(u: &[f64], nodes: &[usize]) -> [f64; 3] {
    let mut m = [0.0; 3];
    for &i in nodes {
        for k in 0..3 {
            m[k] += u[3 * i + k];
        }
    }
    m.map(|x| x / nodes.len().max(1) as f64)
}

/// The runtime model of an asset file: its bytes copied once into aligned memory and
/// validated (`Model::from_bytes`).
pub fn read_model(path: &Path) -> Result<OwnedModel> {
    let bytes = std::fs::read(path).with_context(|| format!("{}", path.display()))?;
    model_of(&bytes).with_context(|| format!("{}", path.display()))
}

/// The runtime model of asset bytes.
pub fn model_of(bytes: &[u8]) -> Result<OwnedModel> {
    OwnedModel::from_bytes(bytes).map_err(|e| anyhow::anyhow!("invalid asset: {e}"))
}

/// A new instance of `model`, at rest.
pub fn new_state(model: &RuntimeModel<'_>) -> Result<OwnedState> {
    OwnedState::new(model).map_err(|e| anyhow::anyhow!("invalid asset: {e}"))
}

/// The q-quantile (nearest rank) of values sorted ascending; NaN for none.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        n => sorted[((n - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize],
    }
}
