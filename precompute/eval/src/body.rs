//! A body as the evaluation builds it: mesh file, elastic constants, density and anchors
//! (regions and/or an anchored-DOF file, as in the paper's `NAME.fixed.txt` meshes), turned
//! into an FEM [`Model`] with any material law.

use crate::error::{EvalError, invalid};
use crate::scene::Scene;
use deepwarp_fem::fem::Model;
use deepwarp_fem::material::{self, MaterialKind};
use deepwarp_fem::mesh::{self, TetMesh};
use deepwarp_fem::progress::{Progress, Silent};
use deepwarp_fem::region::Region;
use std::path::{Path, PathBuf};

/// What defines a body: mesh, elastic constants, density, anchors.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Tetrahedral mesh file (.msh, .node/.ele, .mesh, .vtu).
    pub mesh: PathBuf,
    /// Young's modulus k.
    pub young: f64,
    /// Poisson's ratio ν.
    pub poisson: f64,
    /// Mass density ρ.
    pub density: f64,
    /// Anchored regions ("x<=0.001"); all three DOFs of their nodes are fixed.
    pub fix: Vec<String>,
    /// Anchored-DOF file (first line the count, then 0-based DOF indices).
    pub fix_file: Option<PathBuf>,
}

impl Body {
    /// The body of `scene`: its mesh, elastic constants, density and anchors.
    pub fn of_scene(scene: &Scene) -> Body {
        Body {
            mesh: scene.mesh.clone(),
            young: scene.young,
            poisson: scene.poisson,
            density: scene.density,
            fix: scene.fix.clone(),
            fix_file: scene.fix_file.clone(),
        }
    }

    /// The body an asset was built from, as its build provenance records it.
    pub fn from_provenance(p: &deepwarp_learn::asset::Provenance) -> Self {
        Self {
            mesh: PathBuf::from(&p.mesh),
            young: p.young,
            poisson: p.poisson,
            density: p.density,
            fix: p.fix.clone(),
            fix_file: p.fix_file.as_deref().map(PathBuf::from),
        }
    }

    /// Reads the mesh, validates the constants and anchors, builds the model with `kind`.
    ///
    /// # Errors
    /// The constants ([`EvalError::Material`]), the mesh file, the anchors (a region that
    /// matches no node, a bad DOF file, no anchored node when `require_anchor`), the model.
    pub fn build(&self, kind: MaterialKind, require_anchor: bool) -> Result<Model, EvalError> {
        self.build_with_progress(kind, require_anchor, &Silent)
    }

    /// As [`Body::build`], with the mesh reader's warnings sent to `progress`.
    ///
    /// # Errors
    /// As [`Body::build`].
    pub fn build_with_progress(
        &self,
        kind: MaterialKind,
        require_anchor: bool,
        progress: &dyn Progress,
    ) -> Result<Model, EvalError> {
        let law = material::make(kind, self.young, self.poisson)?;
        let mesh = mesh::read_with_progress(&self.mesh, progress)?;
        let fixed = fixed_dofs(&mesh, &self.fix, self.fix_file.as_deref())?;
        if require_anchor && !fixed.iter().any(|&f| f) {
            invalid!(
                "no anchored node: pass --fix REGION or --fix-file FILE (a free body's static problem is singular)"
            );
        }
        Ok(Model::new(mesh, law, self.density, fixed)?)
    }
}

/// The anchored-DOF mask (length 3N) from anchor regions and an anchored-DOF file.
///
/// # Errors
/// A region that does not parse or matches no node; as [`read_fix_file`].
pub fn fixed_dofs(
    mesh: &TetMesh,
    regions: &[String],
    file: Option<&Path>,
) -> Result<Vec<bool>, EvalError> {
    let mut fixed = vec![false; 3 * mesh.node_count()];
    for r in regions {
        let region: Region = r.parse()?;
        let sel = region.select(mesh.nodes());
        if sel.is_empty() {
            invalid!("--fix region '{region}' matches no node of the mesh");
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

/// Reads an anchored-DOF file: the count on the first line, then one 0-based DOF per line
/// (blank lines and `#` comments skipped).
///
/// # Errors
/// An unreadable file, a line that is not a number, a DOF out of range, a count that does
/// not match, or no DOF at all; each message names the file and line.
pub fn read_fix_file(path: &Path, dof_count: usize) -> Result<Vec<usize>, EvalError> {
    let text = std::fs::read_to_string(path).map_err(EvalError::io(path))?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((line, first)) = lines.next() else {
        invalid!("{}: empty anchored-DOF file", path.display());
    };
    let Ok(count) = first.parse::<usize>() else {
        invalid!(
            "{}:{line}: expected the DOF count, got '{first}'",
            path.display()
        );
    };
    let mut dofs = Vec::with_capacity(count);
    for (line, l) in lines {
        let Ok(dof) = l.parse::<usize>() else {
            invalid!("{}:{line}: expected a DOF index, got '{l}'", path.display());
        };
        if dof >= dof_count {
            invalid!(
                "{}:{line}: DOF {dof} out of range (the mesh has {dof_count} DOFs)",
                path.display()
            );
        }
        dofs.push(dof);
    }
    if dofs.len() != count {
        invalid!(
            "{}: header says {count} DOFs but the file lists {}",
            path.display(),
            dofs.len()
        );
    }
    if dofs.is_empty() {
        invalid!("{}: lists no anchored DOF", path.display());
    }
    Ok(dofs)
}
