//! Mesh topology: the edge list, node-to-node adjacency, the boundary surface.
//!
//! Faces: face k of a positively oriented tet [v₀, v₁, v₂, v₃] is the one opposite vₖ, listed
//! in [`TET_FACES`] so that its normal (b − a) × (c − a) points out of the tet. A face shared
//! by two tets is interior (in a conforming mesh the two see it with opposite orientations);
//! a face of exactly one tet is on the boundary, and keeps that tet's outward orientation.
//!
//! Adjacency is compressed sparse rows: node i's neighbours are
//! `neighbours[offsets[i]..offsets[i + 1]]`, ascending. It is the 1-ring of the least-squares
//! gradient stencil (paper eq. 6) and the graph of the geodesic feature.

use super::TetMesh;

/// Local vertex triples of the four faces, face k opposite vertex k, each ordered so that its
/// normal points outward for a positively oriented tet.
pub const TET_FACES: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];

/// The six edges of a tet as local vertex pairs; [`super::quality::dihedral_angles`] uses this
/// order.
pub const TET_EDGES: [[usize; 2]; 6] = [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]];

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

/// CSR adjacency of `node_count` nodes over an undirected edge list (each edge once, in
/// either direction): `(offsets, neighbours)`, `offsets` of length `node_count + 1`, each
/// row ascending.
///
/// # Panics
/// If an edge names a node ≥ `node_count`.
pub fn adjacency_from_edges(node_count: usize, edges: &[[usize; 2]]) -> (Vec<usize>, Vec<usize>) {
    let n = node_count;
    let mut degree = vec![0usize; n];
    for &[a, b] in edges {
        degree[a] += 1;
        degree[b] += 1;
    }
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0);
    for d in &degree {
        offsets.push(offsets[offsets.len() - 1] + d);
    }
    let mut fill = offsets[..n].to_vec();
    let mut nb = vec![0usize; offsets[n]];
    for &[a, b] in edges {
        nb[fill[a]] = b;
        fill[a] += 1;
        nb[fill[b]] = a;
        fill[b] += 1;
    }
    for i in 0..n {
        nb[offsets[i]..offsets[i + 1]].sort_unstable();
    }
    (offsets, nb)
}

/// The node-to-node adjacency of a mesh over its [`edges`] (see [`adjacency_from_edges`]).
pub fn node_adjacency(mesh: &TetMesh) -> (Vec<usize>, Vec<usize>) {
    adjacency_from_edges(mesh.node_count(), &edges(mesh))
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

    #[test]
    fn adjacency_lists_each_edge_both_ways_ascending() {
        let m = beam([1.0, 1.0, 1.0], [1, 1, 1]);
        let (offsets, nb) = node_adjacency(&m);
        assert_eq!(offsets.len(), m.node_count() + 1);
        assert_eq!(nb.len(), 2 * edges(&m).len());
        for i in 0..m.node_count() {
            let row = &nb[offsets[i]..offsets[i + 1]];
            assert!(row.windows(2).all(|w| w[0] < w[1]), "row {i} not ascending");
            for &k in row {
                assert!(edges(&m).contains(&[i.min(k), i.max(k)]));
            }
        }
        let (o, n) = adjacency_from_edges(3, &[[2, 0], [0, 1]]);
        assert_eq!((o, n), (vec![0, 2, 3, 4], vec![1, 2, 0, 0]));
    }
}
