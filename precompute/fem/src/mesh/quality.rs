//! Mesh quality and topology: dihedral angles, the boundary surface, the edge list.
//!
//! Dihedral angle of a tet at edge (i, j): with n̂ₖ, n̂ₗ the outward unit normals of the two
//! faces meeting there (the faces opposite the other two vertices k, l),
//! θᵢⱼ = π − arccos(n̂ₖ · n̂ₗ). A regular tet has θ = arccos(1/3) ≈ 70.53° at every edge; small
//! angles (slivers, needles) make the stiffness matrix ill-conditioned (Shewchuk, "What is a
//! good linear finite element?", 2002), so the minimum over the mesh is the quality number
//! we report.
//!
//! Faces: face k of a positively oriented tet [v₀, v₁, v₂, v₃] is the one opposite vₖ, listed
//! in [`TET_FACES`] so that its normal (b − a) × (c − a) points out of the tet. A face shared
//! by two tets is interior (in a conforming mesh the two see it with opposite orientations);
//! a face of exactly one tet is on the boundary, and keeps that tet's outward orientation.

use super::{TetMesh, cross, dot, sub};

/// Local vertex triples of the four faces, face k opposite vertex k, each ordered so that its
/// normal points outward for a positively oriented tet.
pub const TET_FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// The six edges of a tet as local vertex pairs; [`dihedral_angles`] uses this order.
pub const TET_EDGES: [[usize; 2]; 6] = [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]];

/// The six dihedral angles of a tet, in radians, at the edges of [`TET_EDGES`] in that order.
/// Either orientation of the tet gives the same angles. A degenerate tet gives 0 or π at
/// some edges (never NaN) as long as its faces have nonzero area.
pub fn dihedral_angles(x: [[f64; 3]; 4]) -> [f64; 6] {
    // Outward unit normal of the face opposite vertex k: orient away from x_k, so the result
    // does not depend on the vertex order.
    let normal = |k: usize| {
        let f = TET_FACES[k];
        let (a, b, c) = (x[f[0]], x[f[1]], x[f[2]]);
        let mut n = cross(sub(b, a), sub(c, a));
        if dot(n, sub(x[k], a)) > 0.0 {
            n = [-n[0], -n[1], -n[2]];
        }
        let len = dot(n, n).sqrt();
        if len > 0.0 {
            [n[0] / len, n[1] / len, n[2] / len]
        } else {
            n
        }
    };
    let n = [normal(0), normal(1), normal(2), normal(3)];
    TET_EDGES.map(|[i, j]| {
        // The two faces at edge (i, j) are those opposite the two other vertices.
        let mut other = (0..4).filter(|&v| v != i && v != j);
        let k = other.next().unwrap_or(0);
        let l = other.next().unwrap_or(0);
        std::f64::consts::PI - dot(n[k], n[l]).clamp(-1.0, 1.0).acos()
    })
}

/// The smallest dihedral angle over all tets, in degrees.
pub fn min_dihedral_deg(mesh: &TetMesh) -> f64 {
    (0..mesh.tet_count())
        .flat_map(|t| dihedral_angles(mesh.tet_positions(t)))
        .fold(f64::INFINITY, f64::min)
        .to_degrees()
}

/// The largest dihedral angle over all tets, in degrees (near 180° means a flat sliver).
pub fn max_dihedral_deg(mesh: &TetMesh) -> f64 {
    (0..mesh.tet_count())
        .flat_map(|t| dihedral_angles(mesh.tet_positions(t)))
        .fold(f64::NEG_INFINITY, f64::max)
        .to_degrees()
}

/// How the triangular faces of a mesh are shared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FaceCensus {
    /// Faces of exactly one tet.
    pub boundary: usize,
    /// Faces of exactly two tets that see them with opposite orientations (as they must in a
    /// conforming, consistently oriented mesh).
    pub interior: usize,
    /// Faces of two tets that see them with the same orientation: the tets overlap.
    pub mismatched: usize,
    /// Faces of three or more tets: not a manifold.
    pub nonmanifold: usize,
}

/// Whether the oriented triple `f` is an even permutation of its sorted order.
fn even(f: [usize; 3]) -> bool {
    let inversions = usize::from(f[0] > f[1]) + usize::from(f[0] > f[2]) + usize::from(f[1] > f[2]);
    inversions % 2 == 0
}

fn sorted3(mut f: [usize; 3]) -> [usize; 3] {
    f.sort_unstable();
    f
}

/// Every face of every tet, outward oriented, grouped by vertex set (sorted by it).
fn grouped_faces(mesh: &TetMesh) -> Vec<([usize; 3], [usize; 3])> {
    let mut faces: Vec<([usize; 3], [usize; 3])> = mesh
        .tets()
        .iter()
        .flat_map(|tet| {
            TET_FACES.map(|f| {
                let oriented = f.map(|k| tet[k]);
                (sorted3(oriented), oriented)
            })
        })
        .collect();
    faces.sort_unstable();
    faces
}

/// Runs of equal keys in the grouped face list.
fn face_groups(
    faces: &[([usize; 3], [usize; 3])],
) -> impl Iterator<Item = &[([usize; 3], [usize; 3])]> {
    faces.chunk_by(|a, b| a.0 == b.0)
}

/// Count boundary, interior, mismatched and non-manifold faces.
pub fn face_census(mesh: &TetMesh) -> FaceCensus {
    let faces = grouped_faces(mesh);
    let mut c = FaceCensus::default();
    for g in face_groups(&faces) {
        match g.len() {
            1 => c.boundary += 1,
            2 if even(g[0].1) != even(g[1].1) => c.interior += 1,
            2 => c.mismatched += 1,
            _ => c.nonmanifold += 1,
        }
    }
    c
}

/// The boundary surface: every face that belongs to exactly one tet, oriented so that its
/// normal (b − a) × (c − a) points out of the body. Sorted by vertex set.
pub fn boundary_faces(mesh: &TetMesh) -> Vec<[usize; 3]> {
    let faces = grouped_faces(mesh);
    face_groups(&faces)
        .filter(|g| g.len() == 1)
        .map(|g| g[0].1)
        .collect()
}

/// The nodes on the boundary surface, sorted ascending.
pub fn boundary_nodes(mesh: &TetMesh) -> Vec<usize> {
    let mut nodes: Vec<usize> = boundary_faces(mesh).into_iter().flatten().collect();
    nodes.sort_unstable();
    nodes.dedup();
    nodes
}

/// Every edge of the mesh once, as `[a, b]` with a < b, sorted.
pub fn edges(mesh: &TetMesh) -> Vec<[usize; 2]> {
    let mut e: Vec<[usize; 2]> = mesh
        .tets()
        .iter()
        .flat_map(|tet| {
            TET_EDGES.map(|[i, j]| {
                let (a, b) = (tet[i], tet[j]);
                [a.min(b), a.max(b)]
            })
        })
        .collect();
    e.sort_unstable();
    e.dedup();
    e
}

/// Test helpers shared by the generators' tests.
#[cfg(test)]
pub(crate) mod checks {
    use super::super::{TetMesh, cross, dot, sub};
    use super::{boundary_faces, edges, face_census};

    /// Conformity and closure checks: every face of the census is boundary or a properly
    /// shared interior face; 4T = B + 2I; the boundary is a closed surface of sphere topology
    /// (V − E + F = 2) with the exact area; its outward orientation gives the exact volume by
    /// the divergence theorem, V = ⅓ ∮ x·n dA; and the mesh is a ball (V − E + F − T = 1).
    pub(crate) fn check_conforming(m: &TetMesh, volume: f64, area: f64) {
        let c = face_census(m);
        assert_eq!(c.mismatched, 0);
        assert_eq!(c.nonmanifold, 0);
        assert_eq!(4 * m.tet_count(), c.boundary + 2 * c.interior);
        assert!(((m.volume() - volume) / volume).abs() < 1e-12);
        let faces = boundary_faces(m);
        let mut a = 0.0;
        let mut v = 0.0;
        let mut surface_edges = Vec::new();
        for f in &faces {
            let x = f.map(|i| m.nodes()[i]);
            let n = cross(sub(x[1], x[0]), sub(x[2], x[0]));
            a += 0.5 * dot(n, n).sqrt();
            v += dot(x[0], n) / 6.0;
            for (p, q) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                surface_edges.push([p.min(q), p.max(q)]);
            }
        }
        assert!(((a - area) / area).abs() < 1e-12, "area {a} vs {area}");
        assert!(
            ((v - volume) / volume).abs() < 1e-12,
            "div volume {v} vs {volume}"
        );
        surface_edges.sort_unstable();
        let total = surface_edges.len();
        surface_edges.dedup();
        // Each surface edge is shared by exactly two boundary triangles: closed surface.
        assert_eq!(total, 2 * surface_edges.len());
        let mut surface_nodes: Vec<usize> = faces.iter().flatten().copied().collect();
        surface_nodes.sort_unstable();
        surface_nodes.dedup();
        let euler = surface_nodes.len() as i64 - surface_edges.len() as i64 + faces.len() as i64;
        assert_eq!(euler, 2);
        let ball = m.node_count() as i64 - edges(m).len() as i64 + (c.boundary + c.interior) as i64
            - m.tet_count() as i64;
        assert_eq!(ball, 1);
    }
}

#[cfg(test)]
mod tests {
    use super::super::generate::beam;
    use super::*;

    fn sorted_deg(x: [[f64; 3]; 4]) -> [f64; 6] {
        let mut a = dihedral_angles(x).map(f64::to_degrees);
        a.sort_by(f64::total_cmp);
        a
    }

    /// Regular tet: cos θ = 1/3 at every edge (the faces' normals meet at arccos(−1/3)).
    #[test]
    fn regular_tet_dihedral_is_arccos_one_third() {
        let x = [
            [1.0, 1.0, 1.0],
            [1.0, -1.0, -1.0],
            [-1.0, 1.0, -1.0],
            [-1.0, -1.0, 1.0],
        ];
        let want = (1.0f64 / 3.0).acos().to_degrees();
        assert!((want - 70.528_779_365_509_3).abs() < 1e-10);
        for a in sorted_deg(x) {
            assert!((a - want).abs() < 1e-10, "{a}");
        }
        // Swapping two vertices (negative orientation) changes nothing.
        assert_eq!(
            sorted_deg([x[0], x[2], x[1], x[3]]).map(|a| (a * 1e9).round()),
            sorted_deg(x).map(|a| (a * 1e9).round())
        );
    }

    /// The Kuhn tet (0,0,0), (1,0,0), (1,1,0), (1,1,1) of the unit cube. Its outward face
    /// normals are (1,0,0) (face x = 1), (0,0,−1) (face z = 0), (−1,1,0)/√2 (plane x = y) and
    /// (0,−1,1)/√2 (plane y = z). The pairwise dot products are 0 (three times), −1/√2 (twice)
    /// and −1/2, so θ = π − arccos(n̂ₖ·n̂ₗ) is 90° three times, 45° twice and 60° once.
    #[test]
    fn kuhn_tet_dihedrals_are_45_60_90() {
        let x = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [1.0, 1.0, 1.0],
        ];
        let want = [45.0, 45.0, 60.0, 90.0, 90.0, 90.0];
        for (a, w) in sorted_deg(x).iter().zip(want) {
            assert!((a - w).abs() < 1e-12, "{a} vs {w}");
        }
        // All six Kuhn tets of a cube are congruent, so a mesh of cubes has exactly 45°..90°.
        let m = beam([3.0, 2.0, 1.0], [3, 2, 1]);
        assert!((min_dihedral_deg(&m) - 45.0).abs() < 1e-12);
        assert!((m.min_dihedral_deg() - 45.0).abs() < 1e-12);
        assert!((max_dihedral_deg(&m) - 90.0).abs() < 1e-12);
        // Stretched cells are worse: a 4:1 cell has a dihedral below 45°.
        assert!(min_dihedral_deg(&beam([4.0, 1.0, 1.0], [1, 1, 1])) < 30.0);
    }

    #[test]
    fn flat_tet_gives_extreme_angles_not_nan() {
        let x = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 1e-300],
        ];
        let a = dihedral_angles(x);
        assert!(a.iter().all(|v| v.is_finite()));
    }

    /// One cube, six tets: 8 nodes, 19 edges (12 cube edges, 6 face diagonals, 1 body
    /// diagonal), 12 boundary + 6 interior faces; V − E + F − T = 8 − 19 + 18 − 6 = 1 (a ball).
    #[test]
    fn single_cube_topology() {
        let m = beam([1.0, 1.0, 1.0], [1, 1, 1]);
        assert_eq!(edges(&m).len(), 19);
        let c = face_census(&m);
        assert_eq!(
            c,
            FaceCensus {
                boundary: 12,
                interior: 6,
                mismatched: 0,
                nonmanifold: 0
            }
        );
        assert_eq!(boundary_nodes(&m), (0..8).collect::<Vec<_>>());
        assert!(edges(&m).iter().all(|[a, b]| a < b));
    }

    #[test]
    fn census_detects_overlap_and_nonmanifold() {
        let nodes = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
            [0.1, 0.1, 2.0],
            [0.1, 0.2, -2.0],
        ];
        // Tets 0 and 1 lie on the same side of face (0,1,2): same orientation there.
        let m = TetMesh::new(nodes.clone(), vec![[0, 1, 2, 3], [0, 1, 2, 5]]).unwrap();
        assert_eq!(face_census(&m).mismatched, 1);
        let m = TetMesh::new(nodes, vec![[0, 1, 2, 3], [0, 1, 2, 4], [0, 1, 2, 6]]).unwrap();
        assert_eq!(face_census(&m).nonmanifold, 1);
    }
}
