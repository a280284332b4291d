//! The static per-node data of the correction network's features (paper §3.3: the unit-sphere
//! positions, the geodesic to the anchors, the nearest anchor, the hold), as the asset's
//! network sections hold it. Compiled without the network features too, for the writer.

use crate::Real;

/// The static per-node data the network's features read ([`crate::Model::net_node_data`]), as the
/// writer's [`NetSections`](crate::NetSections) without the network.
#[derive(Clone, Copy, Debug)]
pub struct NetNodeData<'a> {
    /// Unit-sphere centre, mesh coordinates.
    pub center: [Real; 3],
    /// Unit-sphere radius ρ, mesh units.
    pub radius: Real,
    /// Anchors' centroid, unit-sphere coordinates.
    pub centroid: [Real; 3],
    /// Poisson's ratio ν.
    pub poisson: Real,
    /// Unit-sphere rest position per stored node, 3 N_s entries.
    pub rest_unit: &'a [Real],
    /// Geodesic g per stored node, N_s entries.
    pub geodesic: &'a [Real],
    /// Nearest anchor's unit-sphere position per stored node, 3 N_s entries.
    pub nearest_anchor: &'a [Real],
    /// Hold h per stored node, N_s entries, or empty: h = 0 at every node (one anchor group;
    /// the writer then leaves the section out).
    pub hold: &'a [Real],
}
