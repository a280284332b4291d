//! Triangle surface meshes: render meshes ([`super::obj`] reads and writes them as Wavefront
//! OBJ), the boundary surface of a tet mesh, and midpoint subdivision.
//!
//! Midpoint subdivision splits each triangle (a, b, c) into four — (a, m_ab, m_ca),
//! (m_ab, b, m_bc), (m_ca, m_bc, c), (m_ab, m_bc, m_ca) — with one midpoint per edge shared by
//! both triangles of the edge, so a closed surface stays closed: T → 4 T, and V → V + E. The
//! new vertices lie on the old triangles, so a subdivided boundary surface lies exactly on the
//! tet mesh's boundary faces, and each new vertex is an affine combination of the face's
//! corners (an edge midpoint is ½ + ½ of the edge's two nodes).

use std::collections::HashMap;

use super::{MeshError, TetMesh, topology};

/// A triangle surface: vertex positions and counter-clockwise triangles (normal
/// (b − a) × (c − a) pointing outward).
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceMesh {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[usize; 3]>,
}

impl SurfaceMesh {
    /// A surface of these vertices and triangles.
    ///
    /// # Errors
    /// [`MeshError::Invalid`] if a triangle names a vertex that does not exist or a coordinate
    /// is not finite.
    pub fn new(vertices: Vec<[f64; 3]>, triangles: Vec<[usize; 3]>) -> Result<Self, MeshError> {
        if let Some(v) = vertices
            .iter()
            .position(|p| p.iter().any(|c| !c.is_finite()))
        {
            return Err(MeshError::Invalid {
                message: format!("surface vertex {v} has a non-finite coordinate"),
            });
        }
        let n = vertices.len();
        if let Some(t) = triangles.iter().position(|t| t.iter().any(|&i| i >= n)) {
            return Err(MeshError::Invalid {
                message: format!("triangle {t} names a vertex beyond the {n} vertices"),
            });
        }
        Ok(Self {
            vertices,
            triangles,
        })
    }

    /// The boundary surface of `mesh` ([`topology::boundary_faces`], outward oriented), its
    /// vertices numbered in order of first use by the triangles.
    pub fn boundary(mesh: &TetMesh) -> Self {
        renumbered(mesh.nodes(), &topology::boundary_faces(mesh))
    }

    /// Vertex positions.
    pub fn vertices(&self) -> &[[f64; 3]] {
        &self.vertices
    }

    /// Triangles, three vertex indices each.
    pub fn triangles(&self) -> &[[usize; 3]] {
        &self.triangles
    }

    /// This surface with every triangle split into four at its edge midpoints, `levels` times
    /// (T · 4^levels triangles); vertices renumbered in order of first use.
    pub fn subdivided(&self, levels: usize) -> Self {
        let mut s = self.clone();
        for _ in 0..levels {
            s = s.subdivided_once();
        }
        renumbered(&s.vertices, &s.triangles)
    }

    fn subdivided_once(&self) -> Self {
        let mut vertices = self.vertices.clone();
        let mut midpoints: HashMap<[usize; 2], usize> = HashMap::new();
        let mut midpoint = |a: usize, b: usize, vertices: &mut Vec<[f64; 3]>| {
            *midpoints.entry([a.min(b), a.max(b)]).or_insert_with(|| {
                let (p, q) = (vertices[a], vertices[b]);
                vertices.push([0, 1, 2].map(|k| 0.5 * (p[k] + q[k])));
                vertices.len() - 1
            })
        };
        let mut triangles = Vec::with_capacity(4 * self.triangles.len());
        for &[a, b, c] in &self.triangles {
            let ab = midpoint(a, b, &mut vertices);
            let bc = midpoint(b, c, &mut vertices);
            let ca = midpoint(c, a, &mut vertices);
            triangles.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        Self {
            vertices,
            triangles,
        }
    }
}

/// The surface of `triangles` over `positions`, with its vertices numbered in order of first
/// use by the triangles (unused positions dropped): the order an OBJ reader that numbers
/// vertices by first use (`tobj`) gives back, so a written surface reads back unchanged.
fn renumbered(positions: &[[f64; 3]], triangles: &[[usize; 3]]) -> SurfaceMesh {
    let mut new_index: HashMap<usize, usize> = HashMap::with_capacity(3 * triangles.len());
    let mut vertices = Vec::new();
    let triangles = triangles
        .iter()
        .map(|t| {
            t.map(|i| {
                *new_index.entry(i).or_insert_with(|| {
                    vertices.push(positions[i]);
                    vertices.len() - 1
                })
            })
        })
        .collect();
    SurfaceMesh {
        vertices,
        triangles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate;
    use std::collections::HashSet;

    fn edges(s: &SurfaceMesh) -> HashSet<[usize; 2]> {
        s.triangles()
            .iter()
            .flat_map(|&[a, b, c]| [[a, b], [b, c], [c, a]])
            .map(|[a, b]| [a.min(b), a.max(b)])
            .collect()
    }

    fn area_vector(s: &SurfaceMesh) -> [f64; 3] {
        let mut total = [0.0; 3];
        for &[a, b, c] in s.triangles() {
            let (p, q, r) = (s.vertices()[a], s.vertices()[b], s.vertices()[c]);
            let e1 = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
            let e2 = [r[0] - p[0], r[1] - p[1], r[2] - p[2]];
            let n = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            for k in 0..3 {
                total[k] += 0.5 * n[k];
            }
        }
        total
    }

    fn area(s: &SurfaceMesh) -> f64 {
        s.triangles()
            .iter()
            .map(|&[a, b, c]| {
                let (p, q, r) = (s.vertices()[a], s.vertices()[b], s.vertices()[c]);
                let e1 = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
                let e2 = [r[0] - p[0], r[1] - p[1], r[2] - p[2]];
                let n = [
                    e1[1] * e2[2] - e1[2] * e2[1],
                    e1[2] * e2[0] - e1[0] * e2[2],
                    e1[0] * e2[1] - e1[1] * e2[0],
                ];
                0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
            })
            .sum()
    }

    #[test]
    fn boundary_of_a_box_is_closed_and_subdivision_keeps_it_so() {
        let mesh = generate::beam([3.0, 1.0, 2.0], [3, 1, 2]);
        let s = SurfaceMesh::boundary(&mesh);
        // 2·(3·1 + 3·2 + 1·2) quads, two triangles each.
        assert_eq!(s.triangles().len(), 44);
        for levels in 0..3 {
            let f = s.subdivided(levels);
            let (v, e, t) = (f.vertices().len(), edges(&f).len(), f.triangles().len());
            assert_eq!(t, 44 * 4usize.pow(levels as u32));
            // A closed surface of genus 0: every edge in two triangles, V − E + T = 2.
            assert_eq!(2 * e, 3 * t);
            assert_eq!(v + t, e + 2);
            // Same surface: area 2(3 + 6 + 2) = 22, outward orientation (zero net area vector).
            assert!((area(&f) - 22.0).abs() < 1e-12);
            assert!(area_vector(&f).iter().all(|x| x.abs() < 1e-12));
        }
    }

    #[test]
    fn subdivision_adds_the_shared_edge_midpoints_once() {
        let square = SurfaceMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [2.0, 0.0, 0.0],
                [2.0, 2.0, 0.0],
                [0.0, 2.0, 0.0],
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
        .unwrap();
        let f = square.subdivided(1);
        // 4 corners + 5 edge midpoints (the diagonal's shared by both triangles).
        assert_eq!((f.vertices().len(), f.triangles().len()), (9, 8));
        let mut seen: Vec<[i64; 2]> = f
            .vertices()
            .iter()
            .map(|p| [p[0] as i64, p[1] as i64])
            .collect();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), 9);
        // Every vertex first used in order: vertex i first appears after vertices < i.
        let mut next = 0;
        for &i in f.triangles().iter().flatten() {
            assert!(i <= next);
            next = next.max(i + 1);
        }
    }

    #[test]
    fn bad_surfaces_are_refused() {
        assert!(SurfaceMesh::new(vec![[0.0; 3]], vec![[0, 0, 1]]).is_err());
        assert!(SurfaceMesh::new(vec![[f64::NAN, 0.0, 0.0]], vec![]).is_err());
    }
}
