//! Mesh quality: dihedral angles.
//!
//! Dihedral angle of a tet at edge (i, j): with n̂ₖ, n̂ₗ the outward unit normals of the two
//! faces meeting there (the faces opposite the other two vertices k, l),
//! θᵢⱼ = π − arccos(n̂ₖ · n̂ₗ). A regular tet has θ = arccos(1/3) ≈ 70.53° at every edge; small
//! angles (slivers, needles) make the stiffness matrix ill-conditioned (Shewchuk, "What is a
//! good linear finite element?", 2002), so the minimum over the mesh is the quality number
//! we report.
//!
//! The boundary and edge queries live in [`super::topology`]; they are re-exported here so
//! that `quality::boundary_nodes` and friends keep working.

use super::topology::{TET_EDGES, TET_FACES};
use super::{TetMesh, cross, dot, sub};

pub use super::topology::{FaceCensus, boundary_faces, boundary_nodes, edges, face_census};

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
}
