//! Structured mesh generators: boxes, and T- and L-shaped beams (the paper's §4 training
//! shape for concave bodies is a T-shaped beam of three rectangular domains).
//!
//! Every generator fills a union of axis-aligned boxes with a rectilinear grid of hex cells
//! whose grid lines pass through every box corner, and splits each cell into the six Kuhn
//! tets 0 → eᵢ → eᵢ + eⱼ → 1 (one per ordering of the axes, all sharing the cell's main
//! diagonal). Kuhn's split is translation invariant: each square face of a cell is cut along
//! its diagonal through the face's lowest and highest corners, and the neighbouring cell cuts
//! the shared face the same way, so the result is conforming (tested below: every interior
//! triangle belongs to exactly two tets, with opposite orientations).

use super::{MeshError, TetMesh};

/// The six-tet (Kuhn) split of the unit cube, as corner indices `i + 2j + 4k` for corner
/// (i, j, k). Tet [0, a, b, 7] walks from corner 0 to corner 7 along the three axes in one of
/// the 3! orders, so all six share the diagonal 0–7 and each cube face is cut along its
/// diagonal through its lowest and highest corner — the same cut the neighbouring cell makes,
/// so cells that use the same split match face to face (the mesh is conforming).
const KUHN: [[usize; 4]; 6] = [
    [0, 1, 3, 7],
    [0, 1, 5, 7],
    [0, 2, 3, 7],
    [0, 2, 6, 7],
    [0, 4, 5, 7],
    [0, 4, 6, 7],
];

/// Most hex cells a generator builds (6 tets each): guards against a cell size typo asking
/// for billions of tets.
pub const MAX_CELLS: usize = 4_000_000;

/// Mesh the cells `(i, j, k)` of the rectilinear grid `xs × ys × zs` for which `keep` is true.
/// Grid points no kept cell touches are left out; the others are numbered in (k, j, i)
/// lexicographic order, so a full box gets node `i + (nx+1)(j + (ny+1)k)`.
fn grid_mesh(
    xs: &[f64],
    ys: &[f64],
    zs: &[f64],
    keep: impl Fn(usize, usize, usize) -> bool,
) -> Result<TetMesh, MeshError> {
    let (nx, ny, nz) = (xs.len() - 1, ys.len() - 1, zs.len() - 1);
    let cells = nx.saturating_mul(ny).saturating_mul(nz);
    if cells > MAX_CELLS {
        return Err(MeshError::Invalid {
            message: format!(
                "the grid has {cells} cells, more than the {MAX_CELLS} allowed; use a larger \
                 cell size"
            ),
        });
    }
    let gid = |i: usize, j: usize, k: usize| i + (nx + 1) * (j + (ny + 1) * k);
    let mut kept = Vec::new();
    let mut used = vec![false; (nx + 1) * (ny + 1) * (nz + 1)];
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                if keep(i, j, k) {
                    kept.push((i, j, k));
                    for c in 0..8 {
                        used[gid(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))] = true;
                    }
                }
            }
        }
    }
    let mut id = vec![usize::MAX; used.len()];
    let mut nodes = Vec::new();
    for (k, &z) in zs.iter().enumerate() {
        for (j, &y) in ys.iter().enumerate() {
            for (i, &x) in xs.iter().enumerate() {
                let g = gid(i, j, k);
                if used[g] {
                    id[g] = nodes.len();
                    nodes.push([x, y, z]);
                }
            }
        }
    }
    let mut tets = Vec::with_capacity(6 * kept.len());
    for (i, j, k) in kept {
        let corner = |c: usize| id[gid(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1))];
        for t in KUHN {
            tets.push(t.map(corner));
        }
    }
    TetMesh::new(nodes, tets)
}

/// Grid coordinates along one axis: every break point, and each gap between consecutive
/// distinct break points divided evenly into ⌈gap / h⌉ cells (so no cell is longer than h).
fn axis(breaks: &[f64], h: f64) -> Vec<f64> {
    let mut xs = vec![breaks[0]];
    for w in breaks.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        // The 1e-9 keeps an exact multiple (3.0 / 0.25 = 12.000000000000002) at 12 cells.
        let n = ((b - a) / h - 1e-9).ceil().max(1.0) as usize;
        for m in 1..n {
            xs.push(a + (b - a) * m as f64 / n as f64);
        }
        xs.push(b);
    }
    xs
}

/// A box `[0,LX]×[0,LY]×[0,LZ]` with `NX×NY×NZ` hex cells, each split into six tets. Node
/// (i, j, k) of the grid has index `i + (NX+1)(j + (NY+1)k)`.
///
/// # Panics
/// If a size is not positive and finite, a cell count is zero, or there are more than
/// [`MAX_CELLS`] cells (the CLI checks first).
pub fn beam(size: [f64; 3], cells: [usize; 3]) -> TetMesh {
    assert!(
        size.iter().all(|s| s.is_finite() && *s > 0.0),
        "beam size must be positive"
    );
    assert!(cells.iter().all(|&c| c > 0), "beam cells must be positive");
    let uniform =
        |l: f64, n: usize| -> Vec<f64> { (0..=n).map(|i| l * i as f64 / n as f64).collect() };
    grid_mesh(
        &uniform(size[0], cells[0]),
        &uniform(size[1], cells[1]),
        &uniform(size[2], cells[2]),
        |_, _, _| true,
    )
    .expect("a structured box within MAX_CELLS is a valid mesh")
}

/// A beam made of two bars of square cross-section `thickness × thickness`, for
/// [`t_beam`] and [`l_beam`]. The shape lies in the x–y plane and spans z ∈ [0, thickness]:
///
/// - the *web* runs along y from its free end at y = 0 to y = `web`;
/// - the *flange* runs along x over [0, `flange`] and spans y ∈ [`web`, `web` + `thickness`].
///
/// So the web's free end is the face y = 0 (the natural place to anchor or load it). In a T
/// the web meets the flange's middle; in an L it meets the flange's end at x = 0 (drawn with
/// +y up the shape is a Γ, an L turned over).
///
/// `h` is the largest cell edge: each straight stretch between corners of the shape is split
/// into ⌈length / h⌉ equal cells, so the corners are on grid lines and the volume is exact;
/// when `h` divides every stretch the cells are cubes and the minimum dihedral angle is 45°.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointBeam {
    /// Length of the flange along x (at least `thickness`).
    pub flange: f64,
    /// Free length of the web along y, from its end to the flange.
    pub web: f64,
    /// Side of both bars' square cross-section.
    pub thickness: f64,
    /// Largest cell edge length.
    pub h: f64,
}

impl JointBeam {
    fn check(&self) -> Result<(), MeshError> {
        let fields = [
            ("flange", self.flange),
            ("web", self.web),
            ("thickness", self.thickness),
            ("h", self.h),
        ];
        for (name, v) in fields {
            if !(v.is_finite() && v > 0.0) {
                return Err(MeshError::Invalid {
                    message: format!("beam {name} must be positive and finite, got {v}"),
                });
            }
        }
        if self.flange < self.thickness {
            return Err(MeshError::Invalid {
                message: format!(
                    "beam flange ({}) must be at least the thickness ({})",
                    self.flange, self.thickness
                ),
            });
        }
        Ok(())
    }

    /// The exact volume of either shape: (flange + web) · thickness².
    pub fn volume(&self) -> f64 {
        (self.flange + self.web) * self.thickness * self.thickness
    }

    /// Mesh the union of the web over x ∈ [x0, x0 + t] and the flange.
    fn mesh(&self, web_x0: f64) -> Result<TetMesh, MeshError> {
        self.check()?;
        let Self {
            flange: f,
            web: w,
            thickness: t,
            h,
        } = *self;
        let mut xb = vec![0.0, web_x0, web_x0 + t, f];
        xb.sort_by(f64::total_cmp);
        let xs = axis(&xb, h);
        let ys = axis(&[0.0, w, w + t], h);
        let zs = axis(&[0.0, t], h);
        // A cell belongs to the shape if its centre does; cells never straddle a boundary
        // because every box corner is on a grid line.
        let in_web = |x: f64, y: f64| x > web_x0 && x < web_x0 + t && y < w;
        let in_flange = |y: f64| y > w;
        grid_mesh(&xs, &ys, &zs, |i, j, _| {
            let x = 0.5 * (xs[i] + xs[i + 1]);
            let y = 0.5 * (ys[j] + ys[j + 1]);
            in_web(x, y) || in_flange(y)
        })
    }
}

/// A T-shaped beam: the web meets the middle of the flange (see [`JointBeam`]).
///
/// # Errors
/// [`MeshError::Invalid`] if a parameter is not positive and finite, the flange is shorter
/// than the thickness, or the grid would exceed [`MAX_CELLS`].
pub fn t_beam(p: &JointBeam) -> Result<TetMesh, MeshError> {
    p.mesh(0.5 * (p.flange - p.thickness))
}

/// An L-shaped beam: the web meets the flange's end at x = 0 (see [`JointBeam`]).
///
/// # Errors
/// As [`t_beam`].
pub fn l_beam(p: &JointBeam) -> Result<TetMesh, MeshError> {
    p.mesh(0.0)
}

#[cfg(test)]
mod tests {
    use super::super::topology::checks::check_conforming;
    use super::super::topology::{FaceCensus, edges, face_census};
    use super::super::{dot, sub};
    use super::*;

    #[test]
    fn box_volume_and_counts() {
        let m = beam([2.0, 1.0, 0.5], [4, 2, 3]);
        assert_eq!(m.node_count(), 5 * 3 * 4);
        assert_eq!(m.tet_count(), 6 * 4 * 2 * 3);
        assert!((m.volume() - 1.0).abs() < 1e-12);
        for t in 0..m.tet_count() {
            assert!(m.tet_volume(t) > 0.0);
        }
        // Documented numbering: node (i, j, k) is i + 5(j + 3k); here (3, 2, 1).
        assert_eq!(m.nodes()[3 + 5 * (2 + 3)], [1.5, 1.0, 0.5 / 3.0]);
    }

    /// The Kuhn split matches across cells in all three directions.
    #[test]
    fn kuhn_split_is_conforming_across_cells() {
        let (nx, ny, nz) = (3, 2, 4);
        let m = beam([3.0, 1.0, 2.0], [nx, ny, nz]);
        let area = 2.0 * (3.0 * 1.0 + 1.0 * 2.0 + 3.0 * 2.0);
        check_conforming(&m, 6.0, area);
        // Two boundary triangles per boundary square.
        let squares = 2 * (nx * ny + ny * nz + nz * nx);
        assert_eq!(face_census(&m).boundary, 2 * squares);
    }

    /// Negative control: mirroring the split in y in every other cell along x cuts the shared
    /// x-faces along the other diagonal, and the census sees the hanging triangles.
    #[test]
    fn mirrored_split_is_not_conforming() {
        let xs = [0.0, 1.0, 2.0];
        let id = |i: usize, j: usize, k: usize| i + 3 * (j + 2 * k);
        let mut nodes = Vec::new();
        for k in 0..2 {
            for j in 0..2 {
                for &x in &xs {
                    nodes.push([x, j as f64, k as f64]);
                }
            }
        }
        let mut tets = Vec::new();
        for i in 0..2 {
            let flip = if i == 1 { 2 } else { 0 };
            for t in KUHN {
                tets.push(t.map(|c| {
                    let c = c ^ flip;
                    id(i + (c & 1), (c >> 1) & 1, (c >> 2) & 1)
                }));
            }
        }
        let m = TetMesh::new(nodes, tets).unwrap();
        let c = face_census(&m);
        assert_eq!(
            c,
            FaceCensus {
                boundary: 2 * 10 + 4,
                interior: 12,
                mismatched: 0,
                nonmanifold: 0
            }
        );
    }

    fn tee() -> JointBeam {
        JointBeam {
            flange: 3.0,
            web: 2.0,
            thickness: 0.5,
            h: 0.25,
        }
    }

    /// Surface area of either shape: the two bars' box areas minus the t × t joint counted on
    /// both: (4Ft + 2t²) + (4Wt + 2t²) − 2t².
    fn joint_area(p: &JointBeam) -> f64 {
        let (f, w, t) = (p.flange, p.web, p.thickness);
        4.0 * f * t + 4.0 * w * t + 2.0 * t * t
    }

    #[test]
    fn t_beam_is_conforming_with_exact_volume() {
        let p = tee();
        let m = t_beam(&p).unwrap();
        check_conforming(&m, p.volume(), joint_area(&p));
        assert!((p.volume() - 1.25).abs() < 1e-15);
        // Cells: flange 12 × 2 × 2, web 2 × 8 × 2.
        assert_eq!(m.tet_count(), 6 * (12 * 2 * 2 + 2 * 8 * 2));
        assert_eq!(m.bbox(), [[0.0, 0.0, 0.0], [3.0, 2.5, 0.5]]);
        // h divides every stretch: cubic cells, 45° exactly.
        assert!((m.min_dihedral_deg() - 45.0).abs() < 1e-9);
        // The web's free end (y = 0) spans x ∈ [1.25, 1.75].
        let foot: Vec<_> = m.nodes().iter().filter(|p| p[1] == 0.0).collect();
        assert_eq!(foot.len(), 3 * 3);
        assert!(foot.iter().all(|p| (1.25..=1.75).contains(&p[0])));
    }

    #[test]
    fn l_beam_is_conforming_with_exact_volume() {
        let p = JointBeam {
            flange: 2.0,
            web: 1.7,
            thickness: 0.3,
            h: 0.2,
        };
        let m = l_beam(&p).unwrap();
        check_conforming(&m, p.volume(), joint_area(&p));
        let foot: Vec<_> = m.nodes().iter().filter(|q| q[1] == 0.0).collect();
        assert!(!foot.is_empty() && foot.iter().all(|q| q[0] <= 0.3));
        // No axis-aligned cell edge is longer than h.
        for [a, b] in edges(&m) {
            let d = sub(m.nodes()[a], m.nodes()[b]);
            if d.iter().filter(|c| **c != 0.0).count() == 1 {
                assert!(dot(d, d).sqrt() <= p.h * (1.0 + 1e-12));
            }
        }
        // Non-cubic cells: angles below 45° but far from slivers.
        let q = m.min_dihedral_deg();
        assert!(q < 45.0 && q > 30.0, "{q}");
    }

    #[test]
    fn flange_equal_to_thickness_gives_a_straight_bar() {
        let p = JointBeam {
            flange: 0.5,
            web: 1.0,
            thickness: 0.5,
            h: 0.5,
        };
        let m = t_beam(&p).unwrap();
        assert_eq!(m.tet_count(), 6 * 3);
        assert_eq!(face_census(&m).boundary, 2 * 14);
    }

    #[test]
    fn bad_parameters_are_errors() {
        let bad = [
            JointBeam { h: 0.0, ..tee() },
            JointBeam {
                web: f64::NAN,
                ..tee()
            },
            JointBeam {
                thickness: -1.0,
                ..tee()
            },
            JointBeam {
                flange: 0.4,
                ..tee()
            },
            JointBeam { h: 1e-4, ..tee() },
        ];
        for p in bad {
            assert!(
                matches!(t_beam(&p), Err(MeshError::Invalid { .. })),
                "{p:?}"
            );
            assert!(
                matches!(l_beam(&p), Err(MeshError::Invalid { .. })),
                "{p:?}"
            );
        }
        let e = t_beam(&JointBeam { h: 0.0, ..tee() })
            .unwrap_err()
            .to_string();
        assert_eq!(e, "beam h must be positive and finite, got 0");
    }
}
