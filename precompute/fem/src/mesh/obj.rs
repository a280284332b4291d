//! Wavefront OBJ surface meshes (render meshes): read with the `tobj` crate, written by hand
//! (`v` and `f` lines, 1-based).
//!
//! A render mesh's vertices are those `tobj` gives for [`tobj::GPU_LOAD_OPTIONS`] —
//! triangulated, one index per vertex (a vertex used with two texture coordinates or normals
//! becomes two), points and lines ignored — with the OBJ's objects and groups concatenated in
//! file order. That is the vertex order of an engine's buffer loaded the same way, and, for an
//! OBJ whose faces use each `v` once in order and carry no per-corner attributes (what
//! [`write`] produces), exactly the file's `v` order.

use std::io::Write as _;
use std::path::Path;

use super::MeshError;
use super::surface::SurfaceMesh;
use super::text::{self, Staged};

/// Read an OBJ file as one triangle surface (see the module doc for the vertex order).
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be read, [`MeshError::Obj`] if `tobj` rejects it or it
/// holds no triangle.
pub fn read(path: &Path) -> Result<SurfaceMesh, MeshError> {
    let bytes = std::fs::read(path).map_err(|source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let obj = |message: String| MeshError::Obj {
        path: path.to_path_buf(),
        message,
    };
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
        let e = read(&bad).unwrap_err().to_string();
        assert!(
            e.contains("bad.obj") && e.contains("not a readable OBJ"),
            "{e}"
        );
        let empty = dir.path().join("empty.obj");
        std::fs::write(&empty, "v 0 0 0\n").unwrap();
        let e = read(&empty).unwrap_err().to_string();
        assert!(e.contains("empty.obj") && e.contains("no faces"), "{e}");
    }
}
