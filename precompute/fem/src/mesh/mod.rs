//! Linear tetrahedral meshes: rest positions x̄ (N×3) and tets (T×4), paper §3.1.
//!
//! A tet (x₀, x₁, x₂, x₃) has signed volume V = det[x₁−x₀, x₂−x₀, x₃−x₀] / 6. Every mesh that
//! reaches the FEM has gone through [`TetMesh::new`]: indices are in range, no tet is
//! degenerate, and every tet is positively oriented (negatively oriented ones are reoriented
//! by swapping two vertices), so det(Dm) > 0 everywhere downstream.
//!
//! Submodules: [`generate`] (structured boxes, T- and L-shaped beams), [`extrude`] (prisms
//! along x with polygon or circle sections, cross-section profiles), [`quality`] (dihedral
//! angles), [`topology`] (edges, node adjacency, boundary surface), [`surface`] (triangle
//! surfaces: the boundary surface, midpoint subdivision), [`embed`] (barycentric embedding of
//! points, e.g. a render mesh's vertices, in the tets), and one file per format — [`tetgen`] (`.node`/`.ele`),
//! [`msh`] (Gmsh 4.1 ASCII), [`medit`] (`.mesh`), [`vtu`] (VTK XML, for ParaView), [`obj`]
//! (Wavefront OBJ surfaces, read with `tobj`). [`read()`] and
//! [`write()`] pick the format from the file extension. Readers report every problem as
//! `file:line: message`; writers never leave a partial file behind.

pub mod embed;
pub mod extrude;
pub mod generate;
pub mod medit;
pub mod msh;
pub mod obj;
pub mod quality;
pub mod surface;
pub mod tetgen;
mod text;
pub mod topology;
pub mod vtu;

use crate::progress::Progress;
use std::path::{Path, PathBuf};

/// Relative volume below which a tet counts as degenerate: |V| < `DEGENERATE_REL` · h³, with
/// h the tet's longest edge. A sliver this flat makes Dm⁻¹ blow up and the stiffness singular.
pub const DEGENERATE_REL: f64 = 1e-12;

/// Why a mesh could not be built or read.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is malformed at a line.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong there.
        message: String,
    },
    /// A tet references a node that does not exist.
    #[error("tet {tet} references node {index}, but the mesh has {nodes} nodes")]
    IndexOutOfRange {
        /// 0-based tet index.
        tet: usize,
        /// The offending (0-based) node index.
        index: usize,
        /// The node count.
        nodes: usize,
    },
    /// A tet has (numerically) zero volume.
    #[error("tet {tet} is degenerate (volume {volume:e})")]
    Degenerate {
        /// 0-based tet index.
        tet: usize,
        /// Its signed volume.
        volume: f64,
    },
    /// A node coordinate is NaN or infinite.
    #[error("node {node} has a non-finite coordinate")]
    NonFinite {
        /// 0-based node index.
        node: usize,
    },
    /// The mesh has no tets or no nodes.
    #[error("the mesh is empty ({nodes} nodes, {tets} tets)")]
    Empty {
        /// The node count.
        nodes: usize,
        /// The tet count.
        tets: usize,
    },
    /// An OBJ surface file that `tobj` rejects or that holds no triangle.
    #[error("{path}: {message}")]
    Obj {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// The file extension names no format we know.
    #[error("{path}: unknown mesh format (expected .msh, .node, .ele, .mesh or .vtu)")]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// A caller-supplied value is unusable: a generator parameter, or per-node data handed to
    /// a writer (wrong length, non-finite, or a format that cannot store it).
    #[error("{message}")]
    Invalid {
        /// What is wrong.
        message: String,
    },
}

/// A validated linear tetrahedral mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct TetMesh {
    nodes: Vec<[f64; 3]>,
    tets: Vec<[usize; 4]>,
}

/// Signed volume of the tet (x0, x1, x2, x3): det[x1−x0, x2−x0, x3−x0] / 6.
pub fn signed_volume(x: [[f64; 3]; 4]) -> f64 {
    let a = sub(x[1], x[0]);
    let b = sub(x[2], x[0]);
    let c = sub(x[3], x[0]);
    dot(a, cross(b, c)) / 6.0
}

/// 3-vector helpers shared by the mesh modules (orientation, embedding).
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl TetMesh {
    /// Validate and build a mesh: every index in range, every coordinate finite, no degenerate
    /// tet; negatively oriented tets are reoriented (vertices 2 and 3 swapped).
    ///
    /// # Errors
    /// The first problem found, as a [`MeshError`] naming the tet or node (readers add the
    /// file and line).
    pub fn new(nodes: Vec<[f64; 3]>, mut tets: Vec<[usize; 4]>) -> Result<Self, MeshError> {
        if nodes.is_empty() || tets.is_empty() {
            return Err(MeshError::Empty {
                nodes: nodes.len(),
                tets: tets.len(),
            });
        }
        if let Some(node) = nodes.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(MeshError::NonFinite { node });
        }
        for (t, tet) in tets.iter_mut().enumerate() {
            if let Some(&index) = tet.iter().find(|&&i| i >= nodes.len()) {
                return Err(MeshError::IndexOutOfRange {
                    tet: t,
                    index,
                    nodes: nodes.len(),
                });
            }
            let x = tet.map(|i| nodes[i]);
            let volume = signed_volume(x);
            let mut h2: f64 = 0.0;
            for i in 0..4 {
                for j in i + 1..4 {
                    let e = sub(x[i], x[j]);
                    h2 = h2.max(dot(e, e));
                }
            }
            let h3 = h2 * h2.sqrt();
            // Written so that a NaN volume (overflowing coordinates) also counts as degenerate.
            let thick_enough = volume.abs() > DEGENERATE_REL * h3;
            if !thick_enough {
                return Err(MeshError::Degenerate { tet: t, volume });
            }
            if volume < 0.0 {
                tet.swap(2, 3);
            }
        }
        Ok(Self { nodes, tets })
    }

    /// Rest positions x̄, one per node.
    pub fn nodes(&self) -> &[[f64; 3]] {
        &self.nodes
    }

    /// Tets as four 0-based node indices, positively oriented.
    pub fn tets(&self) -> &[[usize; 4]] {
        &self.tets
    }

    /// Number of nodes N.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of tets T.
    pub fn tet_count(&self) -> usize {
        self.tets.len()
    }

    /// The rest positions of tet `t`'s four vertices.
    pub fn tet_positions(&self, t: usize) -> [[f64; 3]; 4] {
        self.tets[t].map(|i| self.nodes[i])
    }

    /// Rest volume of tet `t` (positive).
    pub fn tet_volume(&self, t: usize) -> f64 {
        signed_volume(self.tet_positions(t))
    }

    /// Total rest volume.
    pub fn volume(&self) -> f64 {
        (0..self.tets.len()).map(|t| self.tet_volume(t)).sum()
    }

    /// The smallest of the 6·T dihedral angles, in degrees (see [`quality::min_dihedral_deg`]).
    pub fn min_dihedral_deg(&self) -> f64 {
        quality::min_dihedral_deg(self)
    }

    /// Axis-aligned bounding box `[min, max]`.
    pub fn bbox(&self) -> [[f64; 3]; 2] {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &self.nodes {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        [lo, hi]
    }
}

/// The mesh file formats [`read()`] and [`write()`] know, chosen by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// TetGen `.node` + `.ele` (either path names the pair).
    TetGen,
    /// Gmsh `.msh`, version 4.1 ASCII.
    Msh,
    /// Medit `.mesh` (ASCII).
    Medit,
    /// VTK XML unstructured grid `.vtu` (ASCII).
    Vtu,
}

impl Format {
    /// The format a path's extension names (case-insensitive), if any.
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "node" | "ele" => Some(Self::TetGen),
            "msh" => Some(Self::Msh),
            "mesh" => Some(Self::Medit),
            "vtu" => Some(Self::Vtu),
            _ => None,
        }
    }
}

/// A mesh read from a file, with the reader's warnings (what it skipped or found odd but
/// could still use, e.g. "skipped 120 elements of type 2 (3-node triangles)").
#[derive(Debug, Clone)]
pub struct ReadMesh {
    /// The validated mesh.
    pub mesh: TetMesh,
    /// Human-readable warnings, without the file name.
    pub warnings: Vec<String>,
}

/// Read a tet mesh, choosing the format from the extension (see [`Format::from_path`]), and
/// return the reader's warnings instead of printing them.
///
/// # Errors
/// [`MeshError::UnknownFormat`] for an unknown extension, [`MeshError::Io`] if the file cannot
/// be read, [`MeshError::Parse`] (file and 1-based line) for anything malformed or invalid in
/// it, including an out-of-range index, a degenerate tet or a non-finite coordinate.
pub fn read_with_warnings(path: &Path) -> Result<ReadMesh, MeshError> {
    match Format::from_path(path) {
        Some(Format::TetGen) => tetgen::read(path),
        Some(Format::Msh) => msh::read(path),
        Some(Format::Medit) => medit::read(path),
        Some(Format::Vtu) => vtu::read(path).map(|v| ReadMesh {
            mesh: v.mesh,
            warnings: v.warnings,
        }),
        None => Err(MeshError::UnknownFormat {
            path: path.to_path_buf(),
        }),
    }
}

/// Read a tet mesh, choosing the format from the extension, dropping the reader's warnings.
/// Use [`read_with_progress`] to show them, or [`read_with_warnings`] to handle them yourself.
///
/// # Errors
/// As [`read_with_warnings`].
pub fn read(path: &Path) -> Result<TetMesh, MeshError> {
    read_with_warnings(path).map(|r| r.mesh)
}

/// Read a tet mesh, choosing the format from the extension; each warning goes to
/// [`Progress::warn`] as `FILE: TEXT`.
///
/// # Errors
/// As [`read_with_warnings`].
pub fn read_with_progress(path: &Path, progress: &dyn Progress) -> Result<TetMesh, MeshError> {
    let ReadMesh { mesh, warnings } = read_with_warnings(path)?;
    for w in warnings {
        progress.warn(&format!("{}: {w}", path.display()));
    }
    Ok(mesh)
}

/// Write a tet mesh, choosing the format from the extension, with an optional per-node
/// displacement (stored by `.vtu` as point data and by `.msh` as `$NodeData`).
///
/// The file appears complete or not at all: it is written to a temporary file beside the
/// target and renamed into place only on success (for `.node`/`.ele`, both files).
///
/// # Errors
/// [`MeshError::UnknownFormat`] for an unknown extension, [`MeshError::Io`] if writing fails,
/// [`MeshError::Invalid`] if the displacement's length is not the node count, it holds a
/// non-finite value, or the format cannot store it (`.node`, `.mesh`).
pub fn write(
    path: &Path,
    mesh: &TetMesh,
    displacement: Option<&[[f64; 3]]>,
) -> Result<(), MeshError> {
    let Some(format) = Format::from_path(path) else {
        return Err(MeshError::UnknownFormat {
            path: path.to_path_buf(),
        });
    };
    if let Some(u) = displacement {
        text::check_point_data(mesh, u, "displacement")?;
        if matches!(format, Format::TetGen | Format::Medit) {
            return Err(MeshError::Invalid {
                message: format!(
                    "{}: this format cannot store a displacement; write .vtu or .msh instead",
                    path.display()
                ),
            });
        }
    }
    match format {
        Format::TetGen => tetgen::write(path, mesh),
        Format::Msh => msh::write(path, mesh, displacement),
        Format::Medit => medit::write(path, mesh),
        Format::Vtu => vtu::write(path, mesh, displacement),
    }
}
