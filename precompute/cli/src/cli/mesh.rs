//! `deepwarp mesh`: generate structured meshes and report on mesh files.

use super::common::{check_output, emit_json, parse_list};
use super::progress::Bars;
use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use deepwarp_fem::mesh::extrude::{self, Prism, Profile, Section};
use deepwarp_fem::mesh::surface::SurfaceMesh;
use deepwarp_fem::mesh::{self, TetMesh, generate, obj};
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, Subcommand)]
pub enum MeshCommand {
    /// A box beam [0,LX]×[0,LY]×[0,LZ] of NX×NY×NZ hex cells, six tets each (optionally moved
    /// by --origin and its cross-sections scaled along x by --profile).
    Beam(BeamArgs),
    /// A prism along x with a regular-polygon cross-section (e.g. --sides 5, a pentagon),
    /// triangulated by concentric rings and split into three tets per triangle and layer.
    Prism(PrismArgs),
    /// A cylinder along x: a prism whose section's rings lie on circles (boundary: a regular
    /// 6·RINGS-gon inscribed in the circle of --radius).
    Cylinder(CylinderArgs),
    /// A T-shaped beam: a web (along y) meeting the middle of a flange (along x).
    TBeam(ShapeArgs),
    /// An L-shaped beam: a web (along y) meeting the end of a flange (along x).
    LBeam(ShapeArgs),
    /// Counts, volume, quality and bounding box of a mesh file.
    Info(InfoArgs),
    /// The boundary surface of a tet mesh as a Wavefront OBJ render mesh, each triangle split
    /// into four at its edge midpoints --subdivide times (a finer surface that lies exactly on
    /// the mesh's boundary faces, for `build --render-mesh`).
    Surface(SurfaceArgs),
}

#[derive(Debug, Args)]
pub struct SurfaceArgs {
    /// Tetrahedral mesh (.msh, .node/.ele, .mesh, .vtu).
    #[arg(long)]
    mesh: PathBuf,
    /// Midpoint subdivision levels K: 4^K triangles per boundary face.
    #[arg(long, default_value_t = 0)]
    subdivide: usize,
    /// Output OBJ file.
    #[arg(short = 'o', long = "output", visible_alias = "out")]
    output: PathBuf,
}

#[derive(Debug, Args)]
pub struct BeamArgs {
    /// Size "LX,LY,LZ".
    #[arg(long)]
    size: String,
    /// Cells "NX,NY,NZ".
    #[arg(long)]
    cells: String,
    /// Lower corner "X,Y,Z" of the box (before the profile).
    #[arg(long, default_value = "0,0,0", allow_hyphen_values = true)]
    origin: String,
    /// Cross-section scale along x, about the box's axis: uniform, smaller-middle (0.7 at
    /// the middle), bigger-middle (1.3), smaller-left (0.6 at x = min, tapering linearly to
    /// 1), bigger-left (1.4), or middle:S / left:S for another scale S in (0, 10].
    #[arg(long, default_value = "uniform")]
    profile: String,
    /// Output file; format from the extension (.msh, .node, .mesh, .vtu).
    #[arg(short = 'o', long = "output")]
    output: PathBuf,
}

/// The flags every prism along x shares.
#[derive(Debug, Args)]
pub struct ExtrudeArgs {
    /// Circumradius: distance from the axis to the section's corners (the circle's radius).
    #[arg(long, allow_negative_numbers = true)]
    radius: f64,
    /// Length along x; the prism spans x ∈ [0, LENGTH].
    #[arg(long, default_value_t = 6.0, allow_negative_numbers = true)]
    length: f64,
    /// Layers of prisms along x.
    #[arg(long, default_value_t = 27)]
    layers: usize,
    /// Concentric rings of the section triangulation: SIDES·RINGS² triangles per layer for a
    /// prism, 6·RINGS² for a cylinder.
    #[arg(long, default_value_t = 3)]
    rings: usize,
    /// Axis position "Y,Z".
    #[arg(long, default_value = "0.5,0.5", allow_hyphen_values = true)]
    center: String,
    /// Cross-section scale along x, as for `mesh beam`: uniform, smaller-middle,
    /// bigger-middle, smaller-left, bigger-left, middle:S or left:S.
    #[arg(long, default_value = "uniform")]
    profile: String,
    /// Output file; format from the extension (.msh, .node, .mesh, .vtu).
    #[arg(short = 'o', long = "output")]
    output: PathBuf,
}

#[derive(Debug, Args)]
pub struct PrismArgs {
    /// Sides of the regular-polygon section, 3 to 64; corner 0 points along +z.
    #[arg(long)]
    sides: usize,
    #[command(flatten)]
    shape: ExtrudeArgs,
}

#[derive(Debug, Args)]
pub struct CylinderArgs {
    #[command(flatten)]
    shape: ExtrudeArgs,
}

#[derive(Debug, Args)]
pub struct ShapeArgs {
    /// Length of the flange, along x (at least the thickness).
    #[arg(long, default_value_t = 3.0)]
    flange: f64,
    /// Free length of the web, along y, from its end to the flange.
    #[arg(long, default_value_t = 2.0)]
    web: f64,
    /// Side of both bars' square cross-section.
    #[arg(long, default_value_t = 0.5)]
    thickness: f64,
    /// Largest cell edge; every straight stretch is split into equal cube-like cells.
    #[arg(long, default_value_t = 0.125)]
    cell: f64,
    /// Output file; format from the extension (.msh, .node, .mesh, .vtu).
    #[arg(short = 'o', long = "output")]
    output: PathBuf,
}

#[derive(Debug, Args)]
pub struct InfoArgs {
    /// Mesh file (.msh, .node/.ele, .mesh, .vtu); a .node path implies its .ele.
    file: PathBuf,
    /// Write the report as JSON here (otherwise it is printed).
    #[arg(long)]
    json: Option<PathBuf>,
}

pub fn run(c: MeshCommand) -> Result<()> {
    match c {
        MeshCommand::Beam(a) => {
            let size = parse_list::<3>("--size", &a.size)?;
            if size.iter().any(|&s| s <= 0.0) {
                bail!("--size '{}': every length must be positive", a.size);
            }
            let cells = parse_cells(&a.cells)?;
            let origin = parse_list::<3>("--origin", &a.origin)?;
            let profile = parse_profile(&a.profile)?;
            check_output(&a.output)?;
            let m = generate::beam(size, cells);
            let m = extrude::map_nodes(&m, |[x, y, z]| {
                [x + origin[0], y + origin[1], z + origin[2]]
            })?;
            let centre = [origin[1] + 0.5 * size[1], origin[2] + 0.5 * size[2]];
            let m = extrude::apply_profile(&m, profile, centre)?;
            write_mesh(&a.output, &m)
        }
        MeshCommand::Prism(a) => {
            let m = extruded(&a.shape, Section::Polygon { sides: a.sides })?;
            write_mesh(&a.shape.output, &m)
        }
        MeshCommand::Cylinder(a) => {
            let m = extruded(&a.shape, Section::Circle)?;
            write_mesh(&a.shape.output, &m)
        }
        MeshCommand::TBeam(a) => {
            let m = shape(&a, generate::t_beam)?;
            write_mesh(&a.output, &m)
        }
        MeshCommand::LBeam(a) => {
            let m = shape(&a, generate::l_beam)?;
            write_mesh(&a.output, &m)
        }
        MeshCommand::Surface(a) => {
            check_output(&a.output)?;
            let m = mesh::read_with_progress(&a.mesh, &Bars::new())?;
            let boundary = SurfaceMesh::boundary(&m);
            let triangles = u32::try_from(a.subdivide)
                .ok()
                .and_then(|k| 4usize.checked_pow(k))
                .and_then(|f| f.checked_mul(boundary.triangles().len()));
            if triangles.is_none_or(|t| t > 50_000_000) {
                bail!(
                    "--subdivide {}: more than 50 million triangles from {} boundary faces",
                    a.subdivide,
                    boundary.triangles().len()
                );
            }
            let s = boundary.subdivided(a.subdivide);
            obj::write(&a.output, &s)?;
            println!(
                "wrote {} ({} vertices, {} triangles)",
                a.output.display(),
                s.vertices().len(),
                s.triangles().len()
            );
            Ok(())
        }
        MeshCommand::Info(a) => {
            if let Some(p) = &a.json {
                check_output(p)?;
            }
            let m = mesh::read_with_progress(&a.file, &Bars::new())?;
            let [lo, hi] = m.bbox();
            let info = MeshInfo {
                nodes: m.node_count(),
                tets: m.tet_count(),
                volume: m.volume(),
                min_dihedral_deg: m.min_dihedral_deg(),
                bbox: [lo, hi],
            };
            emit_json(a.json.as_deref(), &info)
        }
    }
}

fn parse_cells(text: &str) -> Result<[usize; 3]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        bail!("--cells '{text}': expected three comma-separated counts");
    }
    let mut cells = [0usize; 3];
    for (c, p) in cells.iter_mut().zip(&parts) {
        *c = p
            .parse()
            .map_err(|_| anyhow::anyhow!("--cells '{text}': '{p}' is not a positive integer"))?;
        if *c == 0 {
            bail!("--cells '{text}': every count must be at least 1");
        }
    }
    if cells.iter().product::<usize>() > 20_000_000 {
        bail!("--cells '{text}': more than 20 million cells");
    }
    Ok(cells)
}

fn parse_profile(text: &str) -> Result<Profile> {
    text.parse::<Profile>()
        .map_err(|e| anyhow::anyhow!("--profile: {e}"))
}

fn extruded(a: &ExtrudeArgs, section: Section) -> Result<TetMesh> {
    let centre = parse_list::<2>("--center", &a.center)?;
    let profile = parse_profile(&a.profile)?;
    check_output(&a.output)?;
    let p = Prism {
        section,
        radius: a.radius,
        length: a.length,
        layers: a.layers,
        rings: a.rings,
        centre,
        profile,
    };
    Ok(extrude::prism(&p)?)
}

fn shape(
    a: &ShapeArgs,
    make: fn(&generate::JointBeam) -> Result<TetMesh, mesh::MeshError>,
) -> Result<TetMesh> {
    check_output(&a.output)?;
    let p = generate::JointBeam {
        flange: a.flange,
        web: a.web,
        thickness: a.thickness,
        h: a.cell,
    };
    Ok(make(&p)?)
}

fn write_mesh(path: &std::path::Path, m: &TetMesh) -> Result<()> {
    mesh::write(path, m, None)?;
    println!(
        "wrote {} ({} nodes, {} tets)",
        path.display(),
        m.node_count(),
        m.tet_count()
    );
    Ok(())
}

/// What `deepwarp mesh info` reports (`--json`).
#[derive(Debug, Serialize)]
struct MeshInfo {
    nodes: usize,
    tets: usize,
    volume: f64,
    min_dihedral_deg: f64,
    bbox: [[f64; 3]; 2],
}
