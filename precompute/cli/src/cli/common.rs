//! Pieces shared by the subcommands: the model flags, anchors, atomic output.
//!
//! Building a body, the anchored-DOF file, atomic writes and the displacement helpers live in `deepwarp-eval` (one of each); they are re-exported here
//! under the names the subcommands use.

use super::progress::Bars;
use anyhow::{Context, Result, bail};
use clap::Args;
use deepwarp_eval::body::Body;
use deepwarp_fem::fem::Model;
use deepwarp_fem::material::MaterialKind;
use deepwarp_runtime::OwnedModel;
use serde::Serialize;
use std::path::{Path, PathBuf};

pub use deepwarp_eval::body::fixed_dofs;
pub use deepwarp_eval::metrics::{max_displacement, mean_displacement, quantile};
pub use deepwarp_eval::output::write_atomic;
pub use deepwarp_eval::storage::model_of;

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
    /// The body these flags describe.
    pub fn body(&self) -> Body {
        Body {
            mesh: self.mesh.clone(),
            young: self.young,
            poisson: self.poisson,
            density: self.density,
            fix: self.fix.clone(),
            fix_file: self.fix_file.clone(),
        }
    }

    /// Read the mesh, validate the constants and anchors, build the FEM model with `kind`.
    pub fn build_with(&self, kind: MaterialKind, require_anchor: bool) -> Result<Model> {
        Ok(self
            .body()
            .build_with_progress(kind, require_anchor, &Bars::new())?)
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

/// `value` as pretty JSON. It goes through a `serde_json::Value`, whose maps are sorted, so
/// every object's keys come out in alphabetical order whatever the struct's field order.
pub fn json_text<T: Serialize + ?Sized>(value: &T) -> Result<String> {
    Ok(serde_json::to_string_pretty(&serde_json::to_value(value)?)?)
}

/// Write one JSON object atomically.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    let mut text = json_text(value)?;
    text.push('\n');
    Ok(write_atomic(path, text.as_bytes())?)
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

/// The runtime model of an asset file: its bytes copied once into aligned memory and
/// validated (`Model::from_bytes`).
pub fn read_model(path: &Path) -> Result<OwnedModel> {
    let bytes = std::fs::read(path).with_context(|| format!("{}", path.display()))?;
    model_of(&bytes).with_context(|| format!("{}", path.display()))
}
