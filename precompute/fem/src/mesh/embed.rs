//! Barycentric embedding of points in a tet mesh: each point gets the tet that holds it and
//! its barycentric coordinates λ there (λ₀ + λ₁ + λ₂ + λ₃ = 1, p = Σ_k λ_k x_k), so anything
//! defined on the nodes — a displacement above all — is interpolated at the point as Σ_k λ_k
//! u_k. This is how a render mesh rides on the simulation mesh (Vega's `ObjMesh` embedding).
//!
//! A point inside the mesh (within round-off) gets the tet that contains it. A point just
//! outside — a render surface slightly larger than the simulation mesh — gets the *nearest*
//! tet, by Euclidean distance from the point to the tet, with its barycentric coordinates
//! extrapolated: still summing to 1 and still reproducing p, but some negative. A point
//! farther from its nearest tet than one **element size** is refused; the element size is the
//! longest edge of that nearest tet, so the bound follows the local resolution of the mesh.
//!
//! Tets are found through a uniform grid of their bounding boxes (cell side about the mean
//! longest tet edge): a point looks at the tets listed in its own cell, and only a point in
//! no tet looks further, at the cells within half a cell of it and, if no tet is that close,
//! within the largest tet edge h_max — every tet within one element size of a point is among
//! those, since no tet's longest edge exceeds h_max. The cost is O(T) to build plus, per
//! point, the few tets of one cell (inside) or of a few cells (just outside).

use super::topology::TET_EDGES;
use super::{TetMesh, cross, dot, sub};

/// Barycentric coordinates with |λ| at most this are set to 0 (and the rest renormalised to
/// sum 1): a point on a face or edge, as a subdivided boundary surface's vertices are, then
/// touches only the face's or edge's nodes, not the opposite ones by round-off.
pub const ZERO_WEIGHT: f64 = 1e-10;

/// Relative slack of the inside test, min_k λ_k ≥ −`INSIDE_TOL`.
const INSIDE_TOL: f64 = 1e-12;

/// Each point's tet and barycentric coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Embedding {
    /// The tet that holds (or, outside the mesh, is nearest to) each point.
    pub tets: Vec<usize>,
    /// λ per point over its tet's four nodes (in the tet's node order), summing to 1.
    pub weights: Vec<[f64; 4]>,
    /// Distance from each point to its tet (0 inside).
    pub distances: Vec<f64>,
}

impl Embedding {
    /// The mesh nodes of point `i`'s weights, in weight order.
    pub fn nodes(&self, mesh: &TetMesh, i: usize) -> [usize; 4] {
        mesh.tets()[self.tets[i]]
    }
}

/// Why a point could not be embedded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EmbedError {
    /// The point is farther from the nearest tet than that tet's longest edge.
    #[error(
        "point {point} at ({}, {}, {}) lies {distance:.6} outside the mesh, more than the element size {element:.6} (the longest edge of the nearest tet, {tet})",
        position[0], position[1], position[2]
    )]
    Outside {
        /// 0-based index of the point.
        point: usize,
        /// Its position.
        position: [f64; 3],
        /// Its distance to the nearest tet.
        distance: f64,
        /// The nearest tet.
        tet: usize,
        /// That tet's longest edge.
        element: f64,
    },
    /// A point has a non-finite coordinate.
    #[error("point {point} has a non-finite coordinate")]
    NonFinite {
        /// 0-based index of the point.
        point: usize,
    },
}

/// Embeds every point of `points` in `mesh` (see the module doc).
///
/// # Errors
/// [`EmbedError::Outside`] for the first point farther than one element size outside the
/// mesh, [`EmbedError::NonFinite`] for a NaN or infinite coordinate.
pub fn embed(mesh: &TetMesh, points: &[[f64; 3]]) -> Result<Embedding, EmbedError> {
    let grid = Grid::new(mesh);
    let mut out = Embedding {
        tets: Vec::with_capacity(points.len()),
        weights: Vec::with_capacity(points.len()),
        distances: Vec::with_capacity(points.len()),
    };
    // Marks 2 i and 2 i + 1: the tets measured in point i's two search passes.
    let mut stamp = vec![usize::MAX; mesh.tet_count()];
    for (i, &p) in points.iter().enumerate() {
        if p.iter().any(|c| !c.is_finite()) {
            return Err(EmbedError::NonFinite { point: i });
        }
        let (tet, distance) = match grid.containing(mesh, p) {
            Some(t) => (t, 0.0),
            None => {
                let near = grid.nearest(mesh, p, i, &mut stamp);
                let (t, d) = near.unwrap_or_else(|| nearest_brute(mesh, p));
                let element = longest_edge(mesh, t);
                if d > element {
                    return Err(EmbedError::Outside {
                        point: i,
                        position: p,
                        distance: d,
                        tet: t,
                        element,
                    });
                }
                (t, d)
            }
        };
        out.tets.push(tet);
        out.weights
            .push(snap(barycentric(mesh.tet_positions(tet), p)));
        out.distances.push(distance);
    }
    Ok(out)
}

/// The longest edge of tet `t`.
pub fn longest_edge(mesh: &TetMesh, t: usize) -> f64 {
    let x = mesh.tet_positions(t);
    TET_EDGES
        .iter()
        .map(|&[a, b]| norm(sub(x[a], x[b])))
        .fold(0.0, f64::max)
}

/// Barycentric coordinates of `p` in the tet `x` (non-degenerate, as [`TetMesh::new`]
/// guarantees), by Cramer's rule on [x₁ − x₀, x₂ − x₀, x₃ − x₀] λ₁₂₃ = p − x₀.
pub fn barycentric(x: [[f64; 3]; 4], p: [f64; 3]) -> [f64; 4] {
    let (a, b, c) = (sub(x[1], x[0]), sub(x[2], x[0]), sub(x[3], x[0]));
    let d = sub(p, x[0]);
    let det = dot(a, cross(b, c));
    let l1 = dot(d, cross(b, c)) / det;
    let l2 = dot(a, cross(d, c)) / det;
    let l3 = dot(a, cross(b, d)) / det;
    [1.0 - l1 - l2 - l3, l1, l2, l3]
}

/// λ with the round-off-sized entries set to 0 and the sum renormalised to 1.
fn snap(mut l: [f64; 4]) -> [f64; 4] {
    for x in &mut l {
        if x.abs() <= ZERO_WEIGHT {
            *x = 0.0;
        }
    }
    let s: f64 = l.iter().sum();
    l.map(|x| x / s)
}

/// Distance from `p` to the tet `x`: 0 inside, else to the nearest of its faces.
fn distance_to_tet(x: [[f64; 3]; 4], p: [f64; 3]) -> f64 {
    let l = barycentric(x, p);
    if l.iter().all(|&v| v >= 0.0) {
        return 0.0;
    }
    super::topology::TET_FACES
        .iter()
        .map(|f| {
            let q = closest_on_triangle(p, x[f[0]], x[f[1]], x[f[2]]);
            norm(sub(p, q))
        })
        .fold(f64::INFINITY, f64::min)
}

/// The point of triangle (a, b, c) closest to `p` (Ericson, Real-Time Collision Detection
/// §5.1.5: by the Voronoi region of p).
fn closest_on_triangle(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return axpy(a, d1 / (d1 - d3), ab);
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return axpy(a, d2 / (d2 - d6), ac);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return axpy(b, (d4 - d3) / ((d4 - d3) + (d5 - d6)), sub(c, b));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    axpy(axpy(a, v, ab), w, ac)
}

/// The nearest tet by a scan of all of them (for a point beyond every cell the grid
/// searches, which is refused anyway; this names its nearest tet in the error).
fn nearest_brute(mesh: &TetMesh, p: [f64; 3]) -> (usize, f64) {
    (0..mesh.tet_count())
        .map(|t| (t, distance_to_tet(mesh.tet_positions(t), p)))
        .fold(
            (0, f64::INFINITY),
            |best, c| if c.1 < best.1 { c } else { best },
        )
}

/// A uniform grid over the mesh's bounding box; cell c lists every tet whose bounding box
/// overlaps it (CSR).
struct Grid {
    lo: [f64; 3],
    cell: f64,
    dims: [usize; 3],
    starts: Vec<usize>,
    tets: Vec<usize>,
    boxes: Vec<[[f64; 3]; 2]>,
    /// The longest edge of any tet: the outside search radius.
    h_max: f64,
}

impl Grid {
    fn new(mesh: &TetMesh) -> Self {
        let boxes: Vec<[[f64; 3]; 2]> = (0..mesh.tet_count())
            .map(|t| {
                let x = mesh.tet_positions(t);
                let mut b = [x[0], x[0]];
                for p in &x[1..] {
                    for k in 0..3 {
                        b[0][k] = b[0][k].min(p[k]);
                        b[1][k] = b[1][k].max(p[k]);
                    }
                }
                b
            })
            .collect();
        let edges: Vec<f64> = (0..mesh.tet_count())
            .map(|t| longest_edge(mesh, t))
            .collect();
        let h_max = edges.iter().copied().fold(0.0, f64::max);
        let [lo, hi] = mesh.bbox();
        let extent = [0, 1, 2].map(|k| hi[k] - lo[k]);
        // About the mean longest edge, but never more than ~8 cells per tet.
        let mut cell = edges.iter().sum::<f64>() / edges.len() as f64;
        let volume_cap = (extent.iter().map(|e| e.max(cell)).product::<f64>()
            / (8.0 * mesh.tet_count() as f64))
            .cbrt();
        cell = cell.max(volume_cap);
        let dims = extent.map(|e| ((e / cell).ceil() as usize).max(1));
        let mut grid = Self {
            lo,
            cell,
            dims,
            starts: Vec::new(),
            tets: Vec::new(),
            boxes,
            h_max,
        };
        let n_cells = dims[0] * dims[1] * dims[2];
        let mut counts = vec![0usize; n_cells + 1];
        for b in &grid.boxes {
            grid.for_cells(b[0], b[1], |c| counts[c + 1] += 1);
        }
        for c in 0..n_cells {
            counts[c + 1] += counts[c];
        }
        let mut fill = counts.clone();
        let mut tets = vec![0usize; counts[n_cells]];
        for (t, b) in grid.boxes.iter().enumerate() {
            grid.for_cells(b[0], b[1], |c| {
                tets[fill[c]] = t;
                fill[c] += 1;
            });
        }
        grid.starts = counts;
        grid.tets = tets;
        grid
    }

    /// The cell index range along axis k covering [a, b] (clamped to the grid).
    fn range(&self, k: usize, a: f64, b: f64) -> Option<(usize, usize)> {
        let n = self.dims[k] as f64;
        let i0 = ((a - self.lo[k]) / self.cell).floor();
        let i1 = ((b - self.lo[k]) / self.cell).floor();
        if i1 < 0.0 || i0 >= n {
            return None;
        }
        Some((i0.max(0.0) as usize, i1.min(n - 1.0) as usize))
    }

    /// Calls `f` with every cell overlapping the box [lo, hi].
    fn for_cells(&self, lo: [f64; 3], hi: [f64; 3], mut f: impl FnMut(usize)) {
        let (Some(x), Some(y), Some(z)) = (
            self.range(0, lo[0], hi[0]),
            self.range(1, lo[1], hi[1]),
            self.range(2, lo[2], hi[2]),
        ) else {
            return;
        };
        for k in z.0..=z.1 {
            for j in y.0..=y.1 {
                for i in x.0..=x.1 {
                    f(i + self.dims[0] * (j + self.dims[1] * k));
                }
            }
        }
    }

    fn cell_tets(&self, c: usize) -> &[usize] {
        &self.tets[self.starts[c]..self.starts[c + 1]]
    }

    /// The tet of `p`'s cell that holds it most deeply (largest min λ), if one holds it.
    fn containing(&self, mesh: &TetMesh, p: [f64; 3]) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        self.for_cells(p, p, |c| {
            for &t in self.cell_tets(c) {
                let [lo, hi] = self.boxes[t];
                let slack = INSIDE_TOL * self.h_max;
                if (0..3).any(|k| p[k] < lo[k] - slack || p[k] > hi[k] + slack) {
                    continue;
                }
                let l = barycentric(mesh.tet_positions(t), p);
                let depth = l.iter().copied().fold(f64::INFINITY, f64::min);
                if depth >= -INSIDE_TOL && best.is_none_or(|(_, d)| depth > d) {
                    best = Some((t, depth));
                }
            }
        });
        best.map(|(t, _)| t)
    }

    /// The nearest tet to `p` among those within h_max of it, with its distance; `None` if
    /// none is that close. The cells within half a cell of p are searched first: a tet
    /// found there within that radius is the nearest of all, since any nearer tet's box
    /// reaches into the same cells; only otherwise is the whole h_max-neighbourhood searched.
    /// `stamp` (one slot per tet) marks the tets measured in one search, so a tet listed in
    /// several cells is measured once, and a tet's box farther than the best so far is
    /// skipped.
    fn nearest(
        &self,
        mesh: &TetMesh,
        p: [f64; 3],
        i: usize,
        stamp: &mut [usize],
    ) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for (pass, r) in [(0, 0.5 * self.cell), (1, self.h_max)] {
            let mark = 2 * i + pass;
            self.for_cells(p.map(|x| x - r), p.map(|x| x + r), |c| {
                for &t in self.cell_tets(c) {
                    if stamp[t] == mark {
                        continue;
                    }
                    stamp[t] = mark;
                    let bound = best.map_or(f64::INFINITY, |(_, d)| d);
                    if box_distance(self.boxes[t], p) > bound {
                        continue;
                    }
                    let d = distance_to_tet(mesh.tet_positions(t), p);
                    if best.is_none_or(|(bt, bd)| d < bd || (d == bd && t < bt)) {
                        best = Some((t, d));
                    }
                }
            });
            if let Some((t, d)) = best
                && d <= r
            {
                return Some((t, d));
            }
        }
        None
    }
}

/// Distance from `p` to the box [lo, hi] (0 inside): a lower bound on its tet's distance.
fn box_distance([lo, hi]: [[f64; 3]; 2], p: [f64; 3]) -> f64 {
    let gap = [0, 1, 2].map(|k| (lo[k] - p[k]).max(p[k] - hi[k]).max(0.0));
    norm(gap)
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// a + s b.
fn axpy(a: [f64; 3], s: f64, b: [f64; 3]) -> [f64; 3] {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate;
    use proptest::prelude::*;

    fn beam() -> TetMesh {
        generate::beam([3.0, 1.0, 1.0], [6, 2, 2])
    }

    fn interpolate(mesh: &TetMesh, e: &Embedding, i: usize) -> [f64; 3] {
        let x = mesh.tet_positions(e.tets[i]);
        let mut p = [0.0; 3];
        for (k, w) in e.weights[i].iter().enumerate() {
            p = axpy(p, *w, x[k]);
        }
        p
    }

    proptest! {
        /// Inside points: weights in [0, 1] summing to 1, reproducing the point.
        #[test]
        fn inside_points_are_reproduced(
            pts in prop::collection::vec((0.0f64..3.0, 0.0f64..1.0, 0.0f64..1.0), 1..64)
        ) {
            let mesh = beam();
            let points: Vec<[f64; 3]> = pts.iter().map(|&(x, y, z)| [x, y, z]).collect();
            let e = embed(&mesh, &points).unwrap();
            let size = 3.0f64.hypot(2.0f64.sqrt());
            for (i, p) in points.iter().enumerate() {
                let w = e.weights[i];
                prop_assert!((w.iter().sum::<f64>() - 1.0).abs() <= 1e-6);
                prop_assert!(w.iter().all(|&x| x >= -1e-9));
                prop_assert_eq!(e.distances[i], 0.0);
                let q = interpolate(&mesh, &e, i);
                prop_assert!(norm(sub(q, *p)) <= 1e-5 * size, "{:?} vs {:?}", q, p);
            }
        }

        /// Points just outside: the nearest tet's weights, extrapolated, still summing to 1
        /// and reproducing the point.
        #[test]
        fn points_just_outside_extrapolate(y in 0.0f64..1.0, z in 0.0f64..1.0, d in 0.001f64..0.4) {
            let mesh = beam();
            let p = [3.0 + d, y, z];
            let e = embed(&mesh, &[p]).unwrap();
            let w = e.weights[0];
            prop_assert!((w.iter().sum::<f64>() - 1.0).abs() <= 1e-9);
            prop_assert!(w.iter().any(|&x| x < 0.0));
            prop_assert!((e.distances[0] - d).abs() <= 1e-9);
            prop_assert!(norm(sub(interpolate(&mesh, &e, 0), p)) <= 1e-9);
        }
    }

    #[test]
    fn nodes_and_edge_midpoints_touch_only_their_nodes() {
        let mesh = beam();
        let nodes = mesh.nodes();
        let (a, b) = (nodes[0], nodes[1]);
        let mid = [0, 1, 2].map(|k| 0.5 * (a[k] + b[k]));
        let e = embed(&mesh, &[a, mid]).unwrap();
        let touched = |i: usize| -> Vec<(usize, f64)> {
            let n = e.nodes(&mesh, i);
            (0..4)
                .filter(|&k| e.weights[i][k] != 0.0)
                .map(|k| (n[k], e.weights[i][k]))
                .collect()
        };
        assert_eq!(touched(0), vec![(0, 1.0)]);
        let mut m = touched(1);
        m.sort_by_key(|x| x.0);
        assert_eq!(m.len(), 2);
        assert_eq!((m[0].0, m[1].0), (0, 1));
        assert!((m[0].1 - 0.5).abs() < 1e-15 && (m[1].1 - 0.5).abs() < 1e-15);
    }

    #[test]
    fn far_points_are_refused_naming_the_point() {
        let mesh = beam();
        // The beam's tets have longest edge √(0.5² + 0.5² + 0.5²) ≈ 0.866.
        let ok = [3.8, 0.5, 0.5];
        let far = [3.9, 0.5, 0.5];
        assert!(embed(&mesh, &[ok]).is_ok());
        match embed(&mesh, &[[1.0, 0.5, 0.5], far]) {
            Err(EmbedError::Outside {
                point,
                position,
                distance,
                element,
                ..
            }) => {
                assert_eq!((point, position), (1, far));
                assert!((distance - 0.9).abs() < 1e-9);
                assert!((element - 0.75f64.sqrt()).abs() < 1e-12);
            }
            other => panic!("{other:?}"),
        }
        // Beyond every grid cell the search looks at.
        assert!(matches!(
            embed(&mesh, &[[100.0, 0.5, 0.5]]),
            Err(EmbedError::Outside { point: 0, .. })
        ));
        assert_eq!(
            embed(&mesh, &[[f64::NAN, 0.0, 0.0]]),
            Err(EmbedError::NonFinite { point: 0 })
        );
    }

    #[test]
    fn barycentric_reproduces_affine_functions() {
        let x = [
            [0.1, 0.0, 0.0],
            [1.0, 0.2, 0.0],
            [0.0, 1.3, 0.1],
            [0.2, 0.1, 0.9],
        ];
        let p = [1.7, -0.4, 2.0];
        let l = barycentric(x, p);
        assert!((l.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        let mut q = [0.0; 3];
        for k in 0..4 {
            q = axpy(q, l[k], x[k]);
        }
        assert!(norm(sub(q, p)) < 1e-13);
    }
}
