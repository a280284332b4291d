//! The per-node network inputs: the seven of paper §3.3 and §5 and the hold, and the static
//! per-node data they are computed from (ARCHITECTURE.md steps 5 and 7).
//!
//! For node i with linear displacement ũ_i and rotation vector w_i = axial(skew G_i) (eq. 6),
//! the feature vector, in this fixed order ([`FEATURE_NAMES`]), is
//!
//! ```text
//! [ |ũ_i|, |w_i|, ∠(ũ_i, w_i), g_i, p_i, d_i, ν, h_i ]
//! ```
//!
//! - |ũ_i| in unit-bounding-sphere units (the mesh scaled so that its bounding sphere has
//!   radius 1), |w_i| and the angle from the alignment of §5 ([`align`]);
//! - g_i the geodesic ([`geodesic`]), p_i the potential and d_i the digression (eq. 9)
//!   ([`field`]), ν Poisson's ratio;
//! - w_i from G_i, the eq. 6 least-squares gradient over the 1-ring ([`stencil`], [`rotation`]);
//! - h_i the hold ([`geodesic::hold`]), not in the paper: the ratio of the edge-path lengths
//!   to the nearest and the second-nearest anchor group, 0 for a body with one group. A beam
//!   clamped at both ends bends by stretching, a cantilever by rotating, and without h the
//!   mid-span node of the one has the features of the other's tip (`docs/training.md`).
//!
//! The network's output is δu_i = u_i − ũ_i, in unit-sphere units, expressed in the aligned
//! frame ([`align::Alignment`]); it is rotated back by Qᵀ and scaled back by the radius.
//! The authors' code orders its inputs differently (|w|, angle, −|ũ|, ν, g, p, d); only the
//! order here is a contract for this project.
//!
//! **The unit bounding sphere** is centred at the vertex centroid with radius the largest
//! vertex distance from it. It contains the body and, unlike a box-centred sphere, is
//! invariant under rotations and translations of the mesh, so every feature is too (for
//! symmetric bodies such as the training beam it is the smallest enclosing sphere).
//!
//! **Anchors** are the nodes with at least one fixed DOF; training nodes are those with none.

pub mod align;
pub mod field;
pub mod geodesic;
pub mod rotation;
pub mod stencil;

pub use align::Alignment;
use deepwarp_fem::mesh::TetMesh;
use deepwarp_fem::mesh::topology::{adjacency_from_edges, edges};
pub use field::FieldShape;
use nalgebra::{Matrix3, Vector3};
use stencil::{StencilData, StencilError, least_squares_stencil};

/// Number of network inputs.
pub const FEATURE_COUNT: usize = 8;

/// The features, in input order.
pub const FEATURE_NAMES: [&str; FEATURE_COUNT] = [
    "u_norm",
    "w_norm",
    "angle_u_w",
    "geodesic",
    "potential",
    "digression",
    "poisson",
    "hold",
];

/// Index of the hold h in the feature vector.
pub const HOLD: usize = 7;
const _: () = assert!(matches!(FEATURE_NAMES[HOLD].as_bytes(), b"hold"));

/// Why the static per-node data could not be built.
#[derive(Debug, thiserror::Error)]
pub enum FeatureError {
    /// No node is anchored: geodesic and digression are undefined.
    #[error("no anchored node: geodesic and digression need at least one")]
    NoAnchor,
    /// A node no anchor reaches along mesh edges (a floating part of the mesh).
    #[error("node {node} is not connected to any anchored node along mesh edges")]
    Unreachable {
        /// The node.
        node: usize,
    },
    /// The anchor mask does not have one entry per node.
    #[error("anchor mask has {got} entries, expected {expected}")]
    MaskLength {
        /// Node count (or 3 × node count for a DOF mask).
        expected: usize,
        /// The mask's length.
        got: usize,
    },
    /// Every node coincides: no bounding sphere.
    #[error("the mesh has zero extent")]
    ZeroExtent,
    /// A node's 1-ring does not span 3D (cannot happen for a valid tet mesh).
    #[error("gradient stencil: {0}")]
    Stencil(#[from] StencilError),
}

/// Per-node data that depends only on the rest shape and the anchors (ARCHITECTURE.md step 5).
#[derive(Debug, Clone, PartialEq)]
pub struct StaticNodeData {
    /// Centre of the unit bounding sphere (mesh coordinates).
    pub sphere_center: [f64; 3],
    /// Its radius (mesh units): unit-sphere coordinates are (x − centre) / radius.
    pub sphere_radius: f64,
    /// Rest positions in unit-sphere coordinates.
    pub rest_unit: Vec<[f64; 3]>,
    /// Whether each node is an anchor (has a fixed DOF).
    pub anchored: Vec<bool>,
    /// The anchors' centroid, unit-sphere coordinates.
    pub anchor_centroid: [f64; 3],
    /// Geodesic g ∈ [0, 1] per node.
    pub geodesic: Vec<f64>,
    /// Hold h ∈ [0, 1] per node ([`geodesic::hold`]); all 0 for one anchor group.
    pub hold: Vec<f64>,
    /// Rest position of each node's closest anchor (Euclidean; lowest index on ties),
    /// unit-sphere coordinates.
    pub nearest_anchor: Vec<[f64; 3]>,
    /// The eq. 6 least-squares gradient stencil over each node's 1-ring (mesh coordinates).
    pub stencil: StencilData,
}

impl StaticNodeData {
    /// From a mesh and a per-DOF anchor mask (length 3N, as [`deepwarp_fem::fem::Model`] takes).
    ///
    /// # Errors
    /// As [`StaticNodeData::new`]; [`FeatureError::MaskLength`] for a mask of the wrong length.
    pub fn from_fixed_dofs(mesh: &TetMesh, fixed_dofs: &[bool]) -> Result<Self, FeatureError> {
        if fixed_dofs.len() != 3 * mesh.node_count() {
            return Err(FeatureError::MaskLength {
                expected: 3 * mesh.node_count(),
                got: fixed_dofs.len(),
            });
        }
        let anchored: Vec<bool> = fixed_dofs
            .chunks_exact(3)
            .map(|c| c.iter().any(|&f| f))
            .collect();
        Self::new(mesh, &anchored)
    }

    /// From a mesh and a per-node anchor mask.
    ///
    /// # Errors
    /// [`FeatureError::NoAnchor`], [`FeatureError::Unreachable`] (a part of the mesh no anchor
    /// connects to), [`FeatureError::MaskLength`], [`FeatureError::ZeroExtent`],
    /// [`FeatureError::Stencil`].
    pub fn new(mesh: &TetMesh, anchored: &[bool]) -> Result<Self, FeatureError> {
        let n = mesh.node_count();
        if anchored.len() != n {
            return Err(FeatureError::MaskLength {
                expected: n,
                got: anchored.len(),
            });
        }
        let anchors: Vec<usize> = (0..n).filter(|&i| anchored[i]).collect();
        if anchors.is_empty() {
            return Err(FeatureError::NoAnchor);
        }
        let nodes = mesh.nodes();
        let mut center = Vector3::zeros();
        for x in nodes {
            center += Vector3::from(*x);
        }
        center /= n as f64;
        let radius = nodes
            .iter()
            .map(|x| (Vector3::from(*x) - center).norm())
            .fold(0.0, f64::max);
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(FeatureError::ZeroExtent);
        }
        let rest_unit: Vec<[f64; 3]> = nodes
            .iter()
            .map(|x| ((Vector3::from(*x) - center) / radius).into())
            .collect();
        let edge_list = edges(mesh);
        let lengths = geodesic::group_lengths(&rest_unit, &edge_list, &anchors)?;
        let to_nearest: Vec<f64> = lengths.iter().map(|l| l[0]).collect();
        let mut centroid = Vector3::zeros();
        for &a in &anchors {
            centroid += Vector3::from(rest_unit[a]);
        }
        centroid /= anchors.len() as f64;
        let nearest_anchor = rest_unit
            .iter()
            .map(|&x| {
                let mut best = (f64::INFINITY, anchors[0]);
                for &a in &anchors {
                    let d = geodesic::distance(x, rest_unit[a]);
                    if d < best.0 {
                        best = (d, a);
                    }
                }
                rest_unit[best.1]
            })
            .collect();
        let (offsets, neighbours) = adjacency_from_edges(n, &edge_list);
        let stencil = least_squares_stencil(nodes, &offsets, &neighbours)?;
        Ok(StaticNodeData {
            sphere_center: center.into(),
            sphere_radius: radius,
            rest_unit,
            anchored: anchored.to_vec(),
            anchor_centroid: centroid.into(),
            geodesic: geodesic::normalise(&to_nearest),
            hold: geodesic::hold(&lengths),
            nearest_anchor,
            stencil,
        })
    }

    /// The largest hold over the nodes: 0 for a body with one anchor group.
    pub fn hold_max(&self) -> f64 {
        self.hold.iter().copied().fold(0.0, f64::max)
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.rest_unit.len()
    }

    /// A mesh-coordinate point in unit-sphere coordinates.
    pub fn to_unit(&self, x: [f64; 3]) -> Vector3<f64> {
        (Vector3::from(x) - Vector3::from(self.sphere_center)) / self.sphere_radius
    }

    /// The anchors' centroid in mesh coordinates (where the circular fields' axes pass).
    pub fn anchor_centroid_mesh(&self) -> [f64; 3] {
        (Vector3::from(self.anchor_centroid) * self.sphere_radius
            + Vector3::from(self.sphere_center))
        .into()
    }

    /// w_i = axial(skew G_i), G_i from the stencil (eq. 6); `u` full, mesh units (G is
    /// dimensionless, so the units of u do not matter as long as they match the mesh's).
    pub fn rotation_vector(&self, i: usize, u: &[f64]) -> Vector3<f64> {
        rotation::axial_vector(&rotation::displacement_gradient(&self.stencil, i, u))
    }

    /// R_i = exp([w_i]×) for every node.
    pub fn rotations(&self, u: &[f64]) -> Vec<Matrix3<f64>> {
        assert_eq!(u.len(), 3 * self.node_count());
        (0..self.node_count())
            .map(|i| rotation::exp_so3(&self.rotation_vector(i, u)))
            .collect()
    }

    /// The potential p of every node under a field (see [`field`]).
    pub fn potential(&self, shape: &FieldShape) -> Vec<f64> {
        let point = match shape {
            FieldShape::Circular { point, .. } => self.to_unit(*point),
            FieldShape::Directional { .. } => Vector3::zeros(),
        };
        field::potential(
            &self.rest_unit,
            Vector3::from(self.anchor_centroid),
            shape,
            point,
        )
    }

    /// The digression d of every node under a field (eq. 9; −1 for circular fields).
    pub fn digression(&self, shape: &FieldShape) -> Vec<f64> {
        field::digression(&self.rest_unit, &self.nearest_anchor, shape)
    }

    /// Node i's feature vector and alignment for the full linear displacement `u` (mesh
    /// units), with p_i, d_i of the current field and Poisson's ratio ν.
    pub fn node_features(
        &self,
        i: usize,
        u: &[f64],
        potential: f64,
        digression: f64,
        poisson: f64,
    ) -> ([f64; FEATURE_COUNT], Alignment) {
        let ui = Vector3::new(u[3 * i], u[3 * i + 1], u[3 * i + 2]) / self.sphere_radius;
        let w = self.rotation_vector(i, u);
        let a = Alignment::new(&ui, &w);
        (
            [
                a.u_norm,
                a.w_norm,
                a.angle,
                self.geodesic[i],
                potential,
                digression,
                poisson,
                self.hold[i],
            ],
            a,
        )
    }

    /// A world-frame, mesh-unit correction δu as the network's target: Q δu / radius.
    pub fn target(&self, alignment: &Alignment, du: Vector3<f64>) -> Vector3<f64> {
        alignment.to_aligned(&du) / self.sphere_radius
    }

    /// The network's output back in the world frame and mesh units: Qᵀ δu_aligned · radius.
    pub fn correction(&self, alignment: &Alignment, du_aligned: Vector3<f64>) -> Vector3<f64> {
        alignment.to_world(&du_aligned) * self.sphere_radius
    }
}

#[cfg(test)]
mod tests;
