//! Lumped mass: mᵢ = ρ Σ_{e ∋ i} Wₑ / 4 (row-sum lumping of the consistent linear-tet mass
//! matrix, whose rows each sum to ρW/4; Sifakis & Barbič 2012, §5). The lumped M is diagonal
//! and positive, so the implicit integrators' M/h² term is trivially invertible.

use super::element::TetGeometry;

/// Per-node lumped mass for tets `tets` with rest geometry `geometry`.
pub(crate) fn lumped_mass(
    node_count: usize,
    tets: &[[usize; 4]],
    geometry: &[TetGeometry],
    density: f64,
) -> Vec<f64> {
    let mut m = vec![0.0; node_count];
    for (tet, g) in tets.iter().zip(geometry) {
        let share = density * g.volume / 4.0;
        for &i in tet {
            m[i] += share;
        }
    }
    m
}
