//! Small bodies the unit tests share.

use deepwarp_fem::fem::Model;
use deepwarp_fem::material::{self, MaterialKind};
use deepwarp_fem::mesh::generate;

/// A 6 × 1 × 1 beam of 12 × 2 × 2 cells clamped at x = 0, k = 1e5, ν = 0.3, ρ = 1000.
pub(crate) fn cantilever(kind: MaterialKind) -> Model {
    let mesh = generate::beam([6.0, 1.0, 1.0], [12, 2, 2]);
    let fixed: Vec<bool> = mesh
        .nodes()
        .iter()
        .flat_map(|x| [x[0] <= 1e-9; 3])
        .collect();
    Model::new(mesh, material::make(kind, 1e5, 0.3).unwrap(), 1000.0, fixed).unwrap()
}
