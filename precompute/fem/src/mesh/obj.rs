//! Wavefront OBJ surface meshes (render meshes): read with the `tobj` crate, written by hand
//! (`v` and `f` lines, 1-based).
//!
//! A render mesh's vertices are, by default ([`VertexOrder::File`]), the file's own `v` lines
//! in file order — vertex k is the k-th `v` line, whatever order the faces use them in and
//! whatever objects and groups they belong to. That is the one order every engine's importer
//! agrees on, and the one a morph-target or skinning pipeline indexes by, so a vertex buffer
//! filled by the runtime's `render_positions` lines up with the engine's own copy of the mesh.
//! Faces are triangulated as fans (n-gon `a b c d …` → `a b c`, `a c d`, …), corners may carry
//! texture and normal indices (ignored) and negative (relative) indices; points and lines are
//! ignored.
//!
//! [`VertexOrder::Gpu`] takes instead the vertices `tobj` gives for
//! [`tobj::GPU_LOAD_OPTIONS`]: one index per vertex (a vertex used with two texture
//! coordinates or normals becomes two), renumbered in order of first use per object, with the
//! objects concatenated in file order — the order of a buffer loaded that way.

use std::io::Write as _;
use std::path::Path;

use super::MeshError;
use super::surface::SurfaceMesh;
use super::text::{self, Staged};

/// Which vertex order a render mesh read from an OBJ file has (module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum VertexOrder {
    /// The file's `v` lines, in file order (the default).
    #[default]
    File,
    /// `tobj`'s GPU order: one index per (position, texture, normal) corner, by first use.
    Gpu,
}

/// Read an OBJ file as one triangle surface, its vertices in the file's `v` order (module
/// doc).
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be read, [`MeshError::Obj`] if it is not an OBJ file
/// this reader understands or holds no triangle.
pub fn read(path: &Path) -> Result<SurfaceMesh, MeshError> {
    read_with(path, VertexOrder::File)
}

/// [`read`] with the vertex order `order`.
///
/// # Errors
/// As [`read`].
pub fn read_with(path: &Path, order: VertexOrder) -> Result<SurfaceMesh, MeshError> {
    let bytes = std::fs::read(path).map_err(|source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let obj = |message: String| MeshError::Obj {
        path: path.to_path_buf(),
        message,
    };
    if order == VertexOrder::File {
        let text = String::from_utf8_lossy(&bytes);
        let (vertices, triangles) = parse_file_order(&text).map_err(obj)?;
        if triangles.is_empty() {
            return Err(obj(
                "no faces (a render mesh needs at least one triangle)".into()
            ));
        }
        return SurfaceMesh::new(vertices, triangles).map_err(|e| obj(e.to_string()));
    }
    // Materials are not part of a render mesh: a `mtllib` is skipped, not opened.
    let (models, _) = tobj::load_obj_buf(&mut bytes.as_slice(), &tobj::GPU_LOAD_OPTIONS, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| obj(format!("not a readable OBJ file: {e}")))?;
    let (mut vertices, mut triangles) = (Vec::new(), Vec::new());
    for m in &models {
        let base = vertices.len();
        vertices.extend(m.mesh.positions.chunks_exact(3).map(|p| [p[0], p[1], p[2]]));
        triangles.extend(
            m.mesh
                .indices
                .chunks_exact(3)
                .map(|t| [0, 1, 2].map(|k| base + t[k] as usize)),
        );
    }
    if triangles.is_empty() {
        return Err(obj(
            "no faces (a render mesh needs at least one triangle)".into()
        ));
    }
    SurfaceMesh::new(vertices, triangles).map_err(|e| obj(e.to_string()))
}

/// The `v` positions in file order and the faces' triangles over them, from OBJ text.
/// Errors name the line (1-based).
#[allow(clippy::type_complexity)]
fn parse_file_order(text: &str) -> Result<(Vec<[f64; 3]>, Vec<[usize; 3]>), String> {
    let (mut vertices, mut faces) = (Vec::new(), Vec::new());
    // Faces are resolved after every `v` is known (a face may use a later vertex).
    let mut corners: Vec<(usize, Vec<i64>)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("");
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let xs: Vec<f64> = words
                    .map(str::parse::<f64>)
                    .collect::<Result<_, _>>()
                    .map_err(|_| {
                        format!(
                            "line {}: a `v` line with a number that does not parse",
                            i + 1
                        )
                    })?;
                let p = match xs.as_slice() {
                    [x, y, z] => [*x, *y, *z],
                    [x, y, z, w] if *w != 0.0 => [x / w, y / w, z / w],
                    _ => return Err(format!("line {}: a `v` line needs x y z [w ≠ 0]", i + 1)),
                };
                if !p.iter().all(|x| x.is_finite()) {
                    return Err(format!("line {}: a vertex that is not finite", i + 1));
                }
                vertices.push(p);
            }
            Some("f") => {
                let ids: Vec<i64> = words
                    .map(|c| c.split('/').next().unwrap_or("").parse::<i64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| {
                        format!(
                            "line {}: a face corner whose vertex index does not parse",
                            i + 1
                        )
                    })?;
                if ids.len() < 3 {
                    return Err(format!(
                        "line {}: a face needs at least three corners",
                        i + 1
                    ));
                }
                // A relative index counts back from the vertices defined so far.
                let so_far = vertices.len() as i64;
                let absolute = ids
                    .iter()
                    .map(|&k| if k < 0 { so_far + k + 1 } else { k })
                    .collect();
                corners.push((i + 1, absolute));
            }
            _ => {}
        }
    }
    for (line, ids) in corners {
        let index = |k: i64| {
            usize::try_from(k - 1)
                .ok()
                .filter(|&k| k < vertices.len())
                .ok_or_else(|| {
                    format!(
                        "line {line}: face vertex {k} is not one of the file's {} vertices",
                        vertices.len()
                    )
                })
        };
        let first = index(ids[0])?;
        for w in ids[1..].windows(2) {
            faces.push([first, index(w[0])?, index(w[1])?]);
        }
    }
    Ok((vertices, faces))
}

/// Where a vertex at exactly `position` is defined in the OBJ text `text`: its 1-based index
/// among the file's `v` lines and its 1-based line number, for error messages that name the
/// vertex as an OBJ user numbers it. The first `v` line with these coordinates (as `tobj`
/// parses them, a trailing w dividing) is taken; `None` if none has them.
pub fn locate_vertex(text: &str, position: [f64; 3]) -> Option<(usize, usize)> {
    let mut index = 0;
    for (line, l) in text.lines().enumerate() {
        let mut words = l.split_whitespace();
        if words.next() != Some("v") {
            continue;
        }
        index += 1;
        let nums: Vec<f64> = words.map_while(|w| w.parse().ok()).collect();
        let mut p = match nums.get(..3) {
            Some(p) => [p[0], p[1], p[2]],
            None => continue,
        };
        if nums.len() == 4 && nums[3] != 0.0 {
            p = p.map(|x| x / nums[3]);
        }
        if p == position {
            return Some((index, line + 1));
        }
    }
    None
}

/// Write `surface` as an OBJ file: one `v x y z` line per vertex (shortest round-trip
/// decimal), one `f a b c` line per triangle (1-based). The file appears complete or not at
/// all (a temporary file renamed into place).
///
/// # Errors
/// [`MeshError::Io`] if writing fails.
pub fn write(path: &Path, surface: &SurfaceMesh) -> Result<(), MeshError> {
    write_with(path, surface.vertices(), surface.triangles())
}

/// [`write`] for vertex positions and triangles given apart (a deformed render mesh), the
/// coordinates in any float type (each printed as its shortest round-trip decimal).
///
/// # Errors
/// [`MeshError::Io`] if writing fails.
pub fn write_with<T: std::fmt::Debug>(
    path: &Path,
    vertices: &[[T; 3]],
    triangles: &[[usize; 3]],
) -> Result<(), MeshError> {
    Staged::write(path, |w| {
        for p in vertices {
            writeln!(w, "v {:?} {:?} {:?}", p[0], p[1], p[2])?;
        }
        for t in triangles {
            writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
        Ok(())
    })?
    .commit()
}

/// The text of an OBJ file, invalid UTF-8 replaced (for [`locate_vertex`]).
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be read.
pub fn read_text(path: &Path) -> Result<String, MeshError> {
    text::read_text(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Faces that use the vertices out of order, across two objects, with texture and normal
    /// indices and a relative index: the file order keeps every `v` where the file has it;
    /// the GPU order renumbers by first use.
    #[test]
    fn the_file_order_is_the_v_lines_order() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("shuffled.obj");
        std::fs::write(
            &path,
            "o a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 3/1/1 4/1/1 1/1/1\no b\nv 5 5 5\nf -1 2 3\n",
        )
        .unwrap();
        let s = read(&path).unwrap();
        assert_eq!(s.vertices().len(), 5);
        assert_eq!(s.vertices()[0], [0.0, 0.0, 0.0]);
        assert_eq!(s.vertices()[4], [5.0, 5.0, 5.0]);
        assert_eq!(s.triangles(), &[[2, 3, 0], [4, 1, 2]]);
        let gpu = read_with(&path, VertexOrder::Gpu).unwrap();
        assert_eq!(
            gpu.vertices()[0],
            [1.0, 1.0, 0.0],
            "tobj renumbers by first use"
        );
        let bad = dir.path().join("bad.obj");
        std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap();
        let e = read(&bad).unwrap_err().to_string();
        assert!(e.contains("line 4") && e.contains("face vertex 9"), "{e}");
    }

    #[test]
    fn quads_are_triangulated_and_vertices_keep_their_order() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("quad.obj");
        std::fs::write(
            &path,
            "# a unit square and a triangle\nmtllib missing.mtl\no square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\no tri\nv 0 0 1\nv 1 0 1\nv 0 1 1.5 0.5\nf 5 6 7\n",
        )
        .unwrap();
        let s = read(&path).unwrap();
        assert_eq!(s.triangles(), &[[0, 1, 2], [0, 2, 3], [4, 5, 6]]);
        assert_eq!(s.vertices()[3], [0.0, 1.0, 0.0]);
        // The trailing w divides.
        assert_eq!(s.vertices()[6], [0.0, 2.0, 3.0]);
        let text = read_text(&path).unwrap();
        assert_eq!(locate_vertex(&text, [0.0, 2.0, 3.0]), Some((7, 12)));
        assert_eq!(locate_vertex(&text, [1.0, 1.0, 0.0]), Some((3, 6)));
        assert_eq!(locate_vertex(&text, [9.0, 9.0, 9.0]), None);
        // Written and read back: the same surface.
        let out = dir.path().join("back.obj");
        write(&out, &s).unwrap();
        assert_eq!(read(&out).unwrap(), s);
    }

    #[test]
    fn unreadable_files_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("missing.obj");
        let e = read(&missing).unwrap_err().to_string();
        assert!(e.contains("missing.obj"), "{e}");
        let bad = dir.path().join("bad.obj");
        std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap();
        let e = read_with(&bad, VertexOrder::Gpu).unwrap_err().to_string();
        assert!(
            e.contains("bad.obj") && e.contains("not a readable OBJ"),
            "{e}"
        );
        let e = read(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.obj"), "{e}");
        let empty = dir.path().join("empty.obj");
        std::fs::write(&empty, "v 0 0 0\n").unwrap();
        let e = read(&empty).unwrap_err().to_string();
        assert!(e.contains("empty.obj") && e.contains("no faces"), "{e}");
    }
}
