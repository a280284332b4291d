//! Prisms along x (regular polygons, circles) and cross-section profiles s(x): the beam-like
//! shapes of the paper's Fig. 5, on which a network trained on the box beam is tested.
//!
//! **Cross-section.** A regular m-gon of circumradius R is cut into m sectors, each triangulated
//! by `rings` concentric rings: ring r (r = 1..=NR) is the polygon scaled by r/NR with each side
//! divided into r segments, so it holds m·r points and the strip between rings r−1 and r holds
//! m(2r − 1) triangles — m·NR² triangles and 1 + m·NR(NR + 1)/2 points in all. For a
//! [`Section::Circle`] the same six-sector topology is mapped onto circles: ring r's 6r points
//! sit evenly spaced on the circle of radius rR/NR, so the boundary is a regular 6NR-gon
//! inscribed in the circle of radius R, and the triangles are close to equilateral.
//!
//! **Extrusion.** The section is repeated at `layers + 1` evenly spaced stations x₀..x_NX, point
//! p of station i is node p + i·P, and each triangle (a, b, c) × layer i, a triangular prism, is
//! split into three tets by the *index rule*: with a < b < c the section indices, each quad
//! side face (p, q), p < q, is cut along the diagonal p_i → q_{i+1}, and the prism becomes
//!
//! ```text
//! [a_i, b_i, c_i, c_{i+1}],   [a_i, b_i, c_{i+1}, b_{i+1}],   [a_i, a_{i+1}, b_{i+1}, c_{i+1}]
//! ```
//!
//! (every linear order of a triangle's vertices yields a valid three-tet split, and the order
//! used here depends only on the global indices). Two prisms sharing a side face see the same
//! p < q and cut it the same way, and prisms of adjacent layers share whole triangles, so the
//! mesh is conforming (the face census in the tests proves it).
//!
//! **Profile.** A [`Profile`] scales the section about its centre by s(x) > 0, station by
//! station: "smaller/bigger middle" is a raised-cosine bump s = 1 + (S − 1)·½(1 + cos(π(t − ½)/⅓))
//! for |t − ½| < ⅓ (t = x/L; 1 elsewhere, so both end thirds keep the section: the end faces are
//! those of the unscaled shape), "smaller/bigger left end" a linear taper s = S + (1 − S)·t
//! from S at x = 0 to 1 at x = L. Because a section scaled about a fixed axis keeps each side
//! quad of a layer planar (its two x-edges meet on the axis), the tets fill the frustum exactly.
//! [`apply_profile`] applies the same profile to any mesh, e.g. the box beam.

use super::{MeshError, TetMesh, signed_volume};
use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

/// The cross-section of a [`Prism`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Section {
    /// A regular polygon with this many sides (at least 3); corner 0 points along +z.
    Polygon {
        /// Number of sides.
        sides: usize,
    },
    /// A circle, meshed by six sectors mapped onto concentric circles; its boundary is the
    /// regular 6·rings-gon inscribed in the circle.
    Circle,
}

impl Section {
    /// Number of sectors of the ring triangulation.
    fn sectors(self) -> usize {
        match self {
            Self::Polygon { sides } => sides,
            Self::Circle => 6,
        }
    }
}

/// A cross-section scale along x (see the module docs for the formulas).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Profile {
    /// s = 1 everywhere.
    Uniform,
    /// A raised-cosine bump over the middle third on each side of x = L/2, reaching
    /// `scale` at x = L/2 (< 1: a waist, > 1: a bulge).
    Middle {
        /// Section scale at the middle.
        scale: f64,
    },
    /// A linear taper from `scale` at x = 0 to 1 at x = L.
    Left {
        /// Section scale at the left end x = 0.
        scale: f64,
    },
}

/// Largest section scale a profile may ask for (a typo guard; 1.4 is the largest preset).
pub const MAX_PROFILE_SCALE: f64 = 10.0;

impl Profile {
    /// The named presets used for the paper's Fig. 5, with their scales.
    pub const PRESETS: [(&'static str, Profile); 5] = [
        ("uniform", Profile::Uniform),
        ("smaller-middle", Profile::Middle { scale: 0.7 }),
        ("bigger-middle", Profile::Middle { scale: 1.3 }),
        ("smaller-left", Profile::Left { scale: 0.6 }),
        ("bigger-left", Profile::Left { scale: 1.4 }),
    ];

    /// The section scale at t = (x − x₀)/L ∈ [0, 1].
    pub fn scale_at(&self, t: f64) -> f64 {
        match *self {
            Self::Uniform => 1.0,
            Self::Middle { scale } => {
                let d = (t - 0.5).abs() * 3.0;
                if d < 1.0 {
                    1.0 + (scale - 1.0) * 0.5 * (1.0 + (PI * d).cos())
                } else {
                    1.0
                }
            }
            Self::Left { scale } => scale + (1.0 - scale) * t,
        }
    }

    fn check(&self) -> Result<(), MeshError> {
        match *self {
            Self::Uniform => Ok(()),
            Self::Middle { scale } | Self::Left { scale } => {
                if scale.is_finite() && scale > 0.0 && scale <= MAX_PROFILE_SCALE {
                    Ok(())
                } else {
                    Err(MeshError::Invalid {
                        message: format!(
                            "profile scale must be in (0, {MAX_PROFILE_SCALE}], got {scale}"
                        ),
                    })
                }
            }
        }
    }
}

impl fmt::Display for Profile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Uniform => write!(f, "uniform"),
            Self::Middle { scale } => write!(f, "middle:{scale}"),
            Self::Left { scale } => write!(f, "left:{scale}"),
        }
    }
}

/// A profile string that does not parse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "invalid profile '{0}': expected uniform, smaller-middle, bigger-middle, smaller-left, \
     bigger-left, middle:S or left:S with 0 < S <= 10"
)]
pub struct ProfileError(pub String);

impl FromStr for Profile {
    type Err = ProfileError;

    /// A preset name ([`Profile::PRESETS`]) or `middle:S` / `left:S`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        if let Some((_, p)) = Self::PRESETS.iter().find(|(n, _)| *n == t) {
            return Ok(*p);
        }
        let bad = || ProfileError(s.to_string());
        let (kind, value) = t.split_once(':').ok_or_else(bad)?;
        let scale: f64 = value.trim().parse().map_err(|_| bad())?;
        let p = match kind.trim() {
            "middle" => Self::Middle { scale },
            "left" => Self::Left { scale },
            _ => return Err(bad()),
        };
        p.check().map_err(|_| bad())?;
        Ok(p)
    }
}

/// A prism along x: a [`Section`] of circumradius `radius` centred on the line
/// (y, z) = `centre`, extruded over x ∈ [0, `length`] in `layers` layers, scaled by `profile`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prism {
    /// The cross-section shape.
    pub section: Section,
    /// Circumradius R: distance from the axis to the polygon's corners (the circle's radius).
    pub radius: f64,
    /// Length along x.
    pub length: f64,
    /// Number of layers along x (NX).
    pub layers: usize,
    /// Number of concentric rings of the section triangulation (NR).
    pub rings: usize,
    /// The axis position (y, z).
    pub centre: [f64; 2],
    /// The section scale along x.
    pub profile: Profile,
}

/// Nodes and tets before validation.
type RawMesh = (Vec<[f64; 3]>, Vec<[usize; 4]>);

/// Most tets [`prism`] builds (as many as the box generators' cell limit allows).
pub const MAX_TETS: usize = 6 * super::generate::MAX_CELLS;

/// Most sides of a polygon section (beyond this use [`Section::Circle`]).
pub const MAX_SIDES: usize = 64;

impl Prism {
    /// Section points: 1 + m·NR(NR + 1)/2.
    pub fn section_points(&self) -> usize {
        1 + self.section.sectors() * self.rings * (self.rings + 1) / 2
    }

    /// Section triangles: m·NR².
    pub fn section_triangles(&self) -> usize {
        self.section.sectors() * self.rings * self.rings
    }

    /// Nodes: (NX + 1) · section points.
    pub fn node_count(&self) -> usize {
        (self.layers + 1) * self.section_points()
    }

    /// Tets: 3 · NX · section triangles.
    pub fn tet_count(&self) -> usize {
        3 * self.layers * self.section_triangles()
    }

    /// Number of corners of the meshed section's boundary polygon (m for a polygon, 6·NR for a
    /// circle).
    pub fn boundary_corners(&self) -> usize {
        match self.section {
            Section::Polygon { sides } => sides,
            Section::Circle => 6 * self.rings,
        }
    }

    /// Area of the meshed (unscaled) section: the regular N-gon of circumradius R, N the
    /// [`Prism::boundary_corners`]: A = (N/2) R² sin(2π/N).
    pub fn section_area(&self) -> f64 {
        let n = self.boundary_corners() as f64;
        0.5 * n * self.radius * self.radius * (2.0 * PI / n).sin()
    }

    /// Perimeter of the meshed (unscaled) section: 2NR sin(π/N).
    pub fn section_perimeter(&self) -> f64 {
        let n = self.boundary_corners() as f64;
        2.0 * n * self.radius * (PI / n).sin()
    }

    fn check(&self) -> Result<(), MeshError> {
        let bad = |message: String| Err(MeshError::Invalid { message });
        if let Section::Polygon { sides } = self.section
            && !(3..=MAX_SIDES).contains(&sides)
        {
            return bad(format!(
                "a polygon section needs 3 to {MAX_SIDES} sides, got {sides}"
            ));
        }
        for (name, v) in [("radius", self.radius), ("length", self.length)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("prism {name} must be positive and finite, got {v}"));
            }
        }
        if !self.centre.iter().all(|c| c.is_finite()) {
            return bad("prism centre must be finite".to_string());
        }
        if self.layers == 0 || self.rings == 0 {
            return bad(format!(
                "prism layers and rings must be at least 1, got {} and {}",
                self.layers, self.rings
            ));
        }
        self.profile.check()?;
        // Checked in f64 so that absurd counts cannot overflow.
        let tets = 3.0
            * self.layers as f64
            * (self.section.sectors() * self.rings) as f64
            * self.rings as f64;
        if tets > MAX_TETS as f64 {
            return bad(format!(
                "the prism would have {tets:.0} tets, more than the {MAX_TETS} allowed"
            ));
        }
        Ok(())
    }

    /// Section points (u, v) relative to the axis, numbered centre first, then ring by ring,
    /// sector by sector, and the CCW triangles (section indices).
    fn section_mesh(&self) -> (Vec<[f64; 2]>, Vec<[usize; 3]>) {
        let m = self.section.sectors();
        let nr = self.rings;
        // Index of point j (0..r, j = r wraps to the next sector) of sector k on ring r.
        let index = |r: usize, k: usize, j: usize| -> usize {
            if r == 0 {
                return 0;
            }
            let (k, j) = if j == r { ((k + 1) % m, 0) } else { (k, j) };
            1 + m * r * (r - 1) / 2 + k * r + j
        };
        let theta0 = 0.5 * PI;
        let mut points = vec![[0.0, 0.0]];
        for r in 1..=nr {
            let rho = self.radius * r as f64 / nr as f64;
            for k in 0..m {
                for j in 0..r {
                    let p = match self.section {
                        Section::Polygon { .. } => {
                            let corner = |k: usize| {
                                let a = theta0 + 2.0 * PI * k as f64 / m as f64;
                                [rho * a.cos(), rho * a.sin()]
                            };
                            let (c0, c1) = (corner(k), corner(k + 1));
                            let f = j as f64 / r as f64;
                            [c0[0] + f * (c1[0] - c0[0]), c0[1] + f * (c1[1] - c0[1])]
                        }
                        Section::Circle => {
                            let a = theta0 + 2.0 * PI * (k as f64 + j as f64 / r as f64) / m as f64;
                            [rho * a.cos(), rho * a.sin()]
                        }
                    };
                    debug_assert_eq!(points.len(), index(r, k, j));
                    points.push(p);
                }
            }
        }
        let mut triangles = Vec::with_capacity(self.section_triangles());
        for r in 1..=nr {
            for k in 0..m {
                // Outer ring points Q_0..Q_r, inner ring points P_0..P_{r−1} of this sector.
                let q = |j: usize| index(r, k, j);
                let p = |j: usize| index(r - 1, k, j);
                for j in 0..r {
                    triangles.push([q(j), q(j + 1), p(j)]);
                    if j + 1 < r {
                        triangles.push([p(j), q(j + 1), p(j + 1)]);
                    }
                }
            }
        }
        (points, triangles)
    }

    /// The raw nodes and tets, every tet positively oriented by construction.
    fn build(&self) -> Result<RawMesh, MeshError> {
        self.check()?;
        let (points, triangles) = self.section_mesh();
        for t in &triangles {
            let [a, b, c] = t.map(|i| points[i]);
            let area2 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            // The ring construction never inverts a triangle; guard it anyway, since an
            // inverted one would be silently reoriented by TetMesh::new into an overlap.
            if area2.is_nan() || area2 <= 0.0 {
                return Err(MeshError::Invalid {
                    message: format!("section triangle {t:?} is not counter-clockwise"),
                });
            }
        }
        let np = points.len();
        let mut nodes = Vec::with_capacity(self.node_count());
        for i in 0..=self.layers {
            let t = i as f64 / self.layers as f64;
            let s = self.profile.scale_at(t);
            for p in &points {
                nodes.push([
                    self.length * t,
                    self.centre[0] + s * p[0],
                    self.centre[1] + s * p[1],
                ]);
            }
        }
        let mut tets = Vec::with_capacity(self.tet_count());
        for i in 0..self.layers {
            for tri in &triangles {
                let mut s = *tri;
                s.sort_unstable();
                // The sorted order is CCW (normal +x) or CW; the split is by index order
                // either way, and a CW order mirrors every tet, fixed by swapping two vertices.
                let ccw =
                    s == *tri || s == [tri[1], tri[2], tri[0]] || s == [tri[2], tri[0], tri[1]];
                let [a, b, c] = s;
                let lo = |v: usize| v + i * np;
                let hi = |v: usize| v + (i + 1) * np;
                for mut t in [
                    [lo(a), lo(b), lo(c), hi(c)],
                    [lo(a), lo(b), hi(c), hi(b)],
                    [lo(a), hi(a), hi(b), hi(c)],
                ] {
                    if !ccw {
                        t.swap(2, 3);
                    }
                    // A strong taper on a coarse mesh could flatten or invert a tet, which
                    // TetMesh::new would reject or silently reorient into an overlap.
                    let v = signed_volume(t.map(|n| nodes[n]));
                    if v.is_nan() || v <= 0.0 {
                        return Err(MeshError::Invalid {
                            message: format!(
                                "the profile inverts or flattens tet {} (volume {v:e}); use \
                                 more layers or a milder profile",
                                tets.len()
                            ),
                        });
                    }
                    tets.push(t);
                }
            }
        }
        Ok((nodes, tets))
    }
}

/// Mesh a [`Prism`].
///
/// # Errors
/// [`MeshError::Invalid`] if the polygon has fewer than 3 or more than [`MAX_SIDES`] sides, the
/// radius or length is not positive and finite, the centre is not finite, layers or rings is
/// zero, the profile scale is out of range, or the mesh would exceed [`MAX_TETS`]; any
/// [`MeshError`] of [`TetMesh::new`] (a strong taper on a coarse mesh can flatten a tet).
pub fn prism(p: &Prism) -> Result<TetMesh, MeshError> {
    let (nodes, tets) = p.build()?;
    TetMesh::new(nodes, tets)
}

/// Scale a mesh's cross-sections by `profile`: node (x, y, z) moves to
/// (x, c_y + s(t)(y − c_y), c_z + s(t)(z − c_z)) with t = (x − x₀)/(x₁ − x₀), [x₀, x₁] the mesh's
/// x extent and (c_y, c_z) = `centre`.
///
/// # Errors
/// [`MeshError::Invalid`] if the profile scale is out of range, the centre is not finite, the
/// mesh has no extent along x, or the map turns a tet inside out or flat.
pub fn apply_profile(
    mesh: &TetMesh,
    profile: Profile,
    centre: [f64; 2],
) -> Result<TetMesh, MeshError> {
    profile.check()?;
    if !centre.iter().all(|c| c.is_finite()) {
        return Err(MeshError::Invalid {
            message: "profile centre must be finite".to_string(),
        });
    }
    let [lo, hi] = mesh.bbox();
    let len = hi[0] - lo[0];
    if len.is_nan() || len <= 0.0 {
        return Err(MeshError::Invalid {
            message: "a profile needs a mesh with an extent along x".to_string(),
        });
    }
    map_nodes(mesh, |[x, y, z]| {
        let s = profile.scale_at((x - lo[0]) / len);
        [
            x,
            centre[0] + s * (y - centre[0]),
            centre[1] + s * (z - centre[1]),
        ]
    })
}

/// Move every node of a mesh by `f`, keeping the tets; the map must keep every tet positively
/// oriented (so the result is the same mesh, deformed, never silently reoriented).
///
/// # Errors
/// [`MeshError::Invalid`] naming the first tet the map turns inside out or flat; any error of
/// [`TetMesh::new`] (a non-finite coordinate).
pub fn map_nodes(mesh: &TetMesh, f: impl Fn([f64; 3]) -> [f64; 3]) -> Result<TetMesh, MeshError> {
    let nodes: Vec<[f64; 3]> = mesh.nodes().iter().map(|&p| f(p)).collect();
    for (t, tet) in mesh.tets().iter().enumerate() {
        let v = signed_volume(tet.map(|i| nodes[i]));
        if v.is_nan() || v <= 0.0 {
            return Err(MeshError::Invalid {
                message: format!("the map turns tet {t} inside out or flat (volume {v:e})"),
            });
        }
    }
    TetMesh::new(nodes, mesh.tets().to_vec())
}

#[cfg(test)]
mod tests {
    use super::super::generate::beam;
    use super::super::topology::checks::check_conforming;
    use super::super::topology::{FaceCensus, face_census};
    use super::*;

    fn prism_of(section: Section, rings: usize, layers: usize) -> Prism {
        Prism {
            section,
            radius: 0.6,
            length: 6.0,
            layers,
            rings,
            centre: [0.5, 0.5],
            profile: Profile::Uniform,
        }
    }

    fn pentagon() -> Prism {
        prism_of(Section::Polygon { sides: 5 }, 3, 27)
    }

    fn cylinder() -> Prism {
        Prism {
            radius: 0.564,
            ..prism_of(Section::Circle, 3, 27)
        }
    }

    /// Counts, exact volume and area, closed ball topology, and every raw tet positively
    /// oriented as built (TetMesh::new kept every tet as given: nothing was reoriented).
    fn check_prism(p: &Prism) -> TetMesh {
        let (nodes, tets) = p.build().unwrap();
        for t in &tets {
            assert!(signed_volume(t.map(|i| nodes[i])) > 0.0, "{t:?}");
        }
        let m = prism(p).unwrap();
        assert_eq!(m.tets(), &tets[..]);
        assert_eq!(m.node_count(), p.node_count());
        assert_eq!(m.tet_count(), p.tet_count());
        let volume = p.section_area() * p.length;
        let area = 2.0 * p.section_area() + p.section_perimeter() * p.length;
        check_conforming(&m, volume, area);
        // Boundary triangles: both end sections, and two per boundary segment per layer.
        let rim = p.section.sectors() * p.rings;
        assert_eq!(
            face_census(&m).boundary,
            2 * p.section_triangles() + 2 * rim * p.layers
        );
        m
    }

    #[test]
    fn pentagon_is_conforming_with_the_regular_pentagon_area() {
        let p = pentagon();
        let m = check_prism(&p);
        // 1 + 5·3·4/2 = 31 section points, 5·9 = 45 triangles.
        assert_eq!(m.node_count(), 28 * 31);
        assert_eq!(m.tet_count(), 3 * 27 * 45);
        // Regular pentagon of circumradius R: A = (5/2) R² sin 72° (e.g. Weisstein,
        // MathWorld "Regular Pentagon"; equivalently (5/4) s² cot 36° with s = 2R sin 36°).
        let r = p.radius;
        let a_formula = 2.5 * r * r * (72.0f64).to_radians().sin();
        let side = 2.0 * r * (36.0f64).to_radians().sin();
        let a_side = 1.25 * side * side / (36.0f64).to_radians().tan();
        assert!((a_formula - a_side).abs() < 1e-14);
        assert!(((m.volume() / p.length - a_formula) / a_formula).abs() < 1e-12);
        // Corner 0 points along +z; the pentagon is symmetric about y = c_y.
        let [lo, hi] = m.bbox();
        assert_eq!([lo[0], hi[0]], [0.0, 6.0]);
        assert!((hi[2] - (0.5 + r)).abs() < 1e-15);
        assert!((lo[2] - (0.5 - r * (36.0f64).to_radians().cos())).abs() < 1e-12);
        let half_width = r * (72.0f64).to_radians().sin();
        assert!((hi[1] - 0.5 - half_width).abs() < 1e-12);
        assert!((0.5 - lo[1] - half_width).abs() < 1e-12);
        let q = m.min_dihedral_deg();
        assert!(q > 15.0, "min dihedral {q}");
    }

    #[test]
    fn cylinder_is_conforming_and_close_to_the_circle() {
        let p = cylinder();
        let m = check_prism(&p);
        // 1 + 6·3·4/2 = 37 section points, 6·9 = 54 triangles, an 18-gon boundary.
        assert_eq!(m.node_count(), 28 * 37);
        assert_eq!(m.tet_count(), 4374);
        assert_eq!(p.boundary_corners(), 18);
        // Every node on ring NR lies on the circle; none lies outside it.
        let r2 = |q: &[f64; 3]| (q[1] - 0.5).powi(2) + (q[2] - 0.5).powi(2);
        let rim = m
            .nodes()
            .iter()
            .filter(|q| (r2(q).sqrt() - p.radius).abs() < 1e-12)
            .count();
        assert_eq!(rim, 28 * 18);
        assert!(m.nodes().iter().all(|q| r2(q).sqrt() <= p.radius + 1e-12));
        // The inscribed 18-gon's area is within (1 − sin(2π/N)/(2π/N)) ≈ 2% of πR².
        let circle = PI * p.radius * p.radius;
        let rel = (circle - m.volume() / p.length) / circle;
        assert!(rel > 0.0 && rel < 0.021, "{rel}");
        let q = m.min_dihedral_deg();
        assert!(q > 20.0, "min dihedral {q}");
    }

    #[test]
    fn small_sections_and_many_sides_are_conforming() {
        for (section, rings, layers) in [
            (Section::Polygon { sides: 3 }, 1, 1),
            (Section::Polygon { sides: 3 }, 4, 2),
            (Section::Polygon { sides: 4 }, 2, 3),
            (Section::Polygon { sides: 7 }, 3, 2),
            (Section::Polygon { sides: 20 }, 2, 2),
            (Section::Circle, 1, 2),
            (Section::Circle, 5, 3),
        ] {
            check_prism(&prism_of(section, rings, layers));
        }
        // The smallest: a triangle of three fan triangles, one layer, nine tets.
        let m = prism(&prism_of(Section::Polygon { sides: 3 }, 1, 1)).unwrap();
        assert_eq!(m.tet_count(), 3 * 3);
        assert_eq!(m.node_count(), 2 * 4);
    }

    /// Negative control: splitting each prism by the triangle's listed order instead of the
    /// global index order cuts some shared side quads along different diagonals, and the
    /// census finds the unmatched triangles.
    #[test]
    fn split_by_local_order_is_not_conforming() {
        let p = pentagon();
        let (points, triangles) = p.section_mesh();
        let np = points.len();
        let (nodes, _) = p.build().unwrap();
        let mut tets = Vec::new();
        for i in 0..p.layers {
            for &[a, b, c] in &triangles {
                let lo = |v: usize| v + i * np;
                let hi = |v: usize| v + (i + 1) * np;
                tets.push([lo(a), lo(b), lo(c), hi(c)]);
                tets.push([lo(a), lo(b), hi(c), hi(b)]);
                tets.push([lo(a), hi(a), hi(b), hi(c)]);
            }
        }
        let m = TetMesh::new(nodes, tets).unwrap();
        let c = face_census(&m);
        let good = face_census(&prism(&p).unwrap());
        assert_eq!(c.nonmanifold, 0);
        assert!(c.boundary > good.boundary, "{c:?} vs {good:?}");
        assert_ne!(c, good);
        assert_eq!(
            good,
            FaceCensus {
                boundary: good.boundary,
                interior: (4 * m.tet_count() - good.boundary) / 2,
                mismatched: 0,
                nonmanifold: 0,
            }
        );
    }

    /// Largest distance of a station's nodes from the axis, and the station's x.
    fn station_extent(m: &TetMesh, x: f64) -> f64 {
        m.nodes()
            .iter()
            .filter(|q| (q[0] - x).abs() < 1e-9)
            .map(|q| (q[1] - 0.5).abs().max((q[2] - 0.5).abs()))
            .fold(0.0, f64::max)
    }

    #[test]
    fn profiles_scale_sections_as_stated() {
        for (name, s0, s_mid, s_end) in [
            ("uniform", 1.0, 1.0, 1.0),
            ("smaller-middle", 1.0, 0.7, 1.0),
            ("bigger-middle", 1.0, 1.3, 1.0),
            ("smaller-left", 0.6, 0.8, 1.0),
            ("bigger-left", 1.4, 1.2, 1.0),
        ] {
            let profile: Profile = name.parse().unwrap();
            // Box beam, 6 × 1 × 1, 27 × 4 × 4 cells: x = 3 is no station (27 is odd), so use
            // the prism with 30 layers (stations every 0.2, x = 3 among them) and a box with 30.
            let b = apply_profile(&beam([6.0, 1.0, 1.0], [30, 4, 4]), profile, [0.5, 0.5]).unwrap();
            let p = Prism {
                profile,
                ..prism_of(Section::Polygon { sides: 5 }, 2, 30)
            };
            let m = prism(&p).unwrap();
            let pent0 = station_extent(&prism(&prism_of(p.section, 2, 30)).unwrap(), 0.0);
            for (x, s) in [(0.0, s0), (3.0, s_mid), (6.0, s_end)] {
                let e = station_extent(&b, x);
                assert!((e - 0.5 * s).abs() < 1e-12, "{name} box at x={x}: {e}");
                let e = station_extent(&m, x);
                assert!((e - pent0 * s).abs() < 1e-12, "{name} prism at x={x}: {e}");
            }
            // The bump leaves the end thirds alone.
            if matches!(profile, Profile::Middle { .. }) {
                for x in [0.2, 1.0, 5.0, 5.8] {
                    assert!((station_extent(&b, x) - 0.5).abs() < 1e-12);
                }
            }
            // Exact frustum volume, layer by layer: A h (s₀² + s₀s₁ + s₁²)/3.
            let h = 1.0 / 30.0;
            let frusta = |area: f64| -> f64 {
                (0..30)
                    .map(|i| {
                        let (a, c) = (
                            profile.scale_at(i as f64 * h),
                            profile.scale_at((i + 1) as f64 * h),
                        );
                        area * 6.0 * h * (a * a + a * c + c * c) / 3.0
                    })
                    .sum()
            };
            assert!((b.volume() - frusta(1.0)).abs() < 1e-12, "{name}");
            assert!(
                (m.volume() - frusta(p.section_area())).abs() < 1e-12,
                "{name}"
            );
            // The profiled box stays conforming with positive volumes (map_nodes checks).
            let c = face_census(&b);
            assert_eq!((c.mismatched, c.nonmanifold), (0, 0));
        }
    }

    #[test]
    fn profile_strings_parse_and_print() {
        assert_eq!("middle:0.5".parse(), Ok(Profile::Middle { scale: 0.5 }));
        assert_eq!(" left:2 ".parse(), Ok(Profile::Left { scale: 2.0 }));
        assert_eq!("bigger-left".parse(), Ok(Profile::Left { scale: 1.4 }));
        for (name, p) in Profile::PRESETS {
            assert_eq!(name.parse(), Ok(p));
            let again: Profile = p.to_string().parse().unwrap();
            assert_eq!(again, p);
        }
        for bad in [
            "",
            "big",
            "middle",
            "middle:",
            "left:0",
            "left:-1",
            "middle:nan",
            "up:1",
            "left:11",
        ] {
            let e = bad.parse::<Profile>().unwrap_err();
            assert!(
                e.to_string()
                    .starts_with(&format!("invalid profile '{bad}'"))
            );
        }
    }

    #[test]
    fn bad_prisms_are_errors() {
        let ok = pentagon();
        let bad = [
            Prism {
                section: Section::Polygon { sides: 2 },
                ..ok
            },
            Prism {
                section: Section::Polygon { sides: 65 },
                ..ok
            },
            Prism { radius: 0.0, ..ok },
            Prism {
                length: f64::INFINITY,
                ..ok
            },
            Prism { layers: 0, ..ok },
            Prism { rings: 0, ..ok },
            Prism {
                centre: [f64::NAN, 0.0],
                ..ok
            },
            Prism {
                profile: Profile::Left { scale: 0.0 },
                ..ok
            },
            Prism {
                rings: 100_000,
                ..ok
            },
        ];
        for p in bad {
            assert!(matches!(prism(&p), Err(MeshError::Invalid { .. })), "{p:?}");
        }
        let e = prism(&Prism { layers: 0, ..ok }).unwrap_err().to_string();
        assert_eq!(e, "prism layers and rings must be at least 1, got 0 and 3");
    }

    #[test]
    fn a_map_that_inverts_tets_is_rejected() {
        let m = beam([1.0, 1.0, 1.0], [2, 2, 2]);
        let e = map_nodes(&m, |[x, y, z]| [-x, y, z]).unwrap_err();
        assert!(e.to_string().starts_with("the map turns tet 0 inside out"));
        // A translation keeps everything.
        let t = map_nodes(&m, |[x, y, z]| [x, y - 0.5, z - 0.5]).unwrap();
        assert_eq!(t.tets(), m.tets());
        assert_eq!(t.bbox(), [[0.0, -0.5, -0.5], [1.0, 0.5, 0.5]]);
    }
}
