//! Synthetic modal systems for the runtime tests: a diagonal lumped mass M, a chosen spectrum
//! Λ and a random mass-orthonormal Φ (Φ = M^{-1/2} V, V orthogonal), so that
//! K = M Φ Λ Φᵀ M is known exactly and every mode is available (Φ is square).
#![allow(dead_code)]

use deepwarp_learn::asset::{Damping, FullModalData};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A small full system with all its modes.
pub struct System {
    /// Nodes N (3N DOFs, 3N modes).
    pub nodes: usize,
    /// Lumped mass per node.
    pub masses: Vec<f64>,
    /// Φ, 3N × 3N, mass-orthonormal.
    pub phi: DMatrix<f64>,
    /// λ_j, ascending.
    pub lambda: Vec<f64>,
    /// Rest positions on a grid (for stencils).
    pub rest: Vec<[f64; 3]>,
    /// Grid dimensions of `rest`.
    pub grid: [usize; 3],
}

/// Nodes on an `nx × ny × nz` grid of spacing 0.1, masses in [0.5, 2], spectrum log-spaced
/// from `lambda_min` to `lambda_max`.
pub fn system(grid: [usize; 3], lambda_min: f64, lambda_max: f64, seed: u64) -> System {
    let nodes = grid[0] * grid[1] * grid[2];
    let dofs = 3 * nodes;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let masses: Vec<f64> = (0..nodes).map(|_| rng.random_range(0.5..2.0)).collect();
    let a = DMatrix::<f64>::from_fn(dofs, dofs, |_, _| rng.random_range(-1.0..1.0));
    let v = a.qr().q();
    let phi = DMatrix::from_fn(dofs, dofs, |i, j| v[(i, j)] / masses[i / 3].sqrt());
    let lambda: Vec<f64> = (0..dofs)
        .map(|j| {
            let t = if dofs > 1 {
                j as f64 / (dofs - 1) as f64
            } else {
                0.0
            };
            lambda_min * (lambda_max / lambda_min).powf(t)
        })
        .collect();
    let mut rest = Vec::with_capacity(nodes);
    for z in 0..grid[2] {
        for y in 0..grid[1] {
            for x in 0..grid[0] {
                rest.push([0.1 * x as f64, 0.1 * y as f64, 0.1 * z as f64]);
            }
        }
    }
    System {
        nodes,
        masses,
        phi,
        lambda,
        rest,
        grid,
    }
}

impl System {
    /// The diagonal mass matrix.
    pub fn mass_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_fn(3 * self.nodes, 3 * self.nodes, |i, j| {
            if i == j { self.masses[i / 3] } else { 0.0 }
        })
    }

    /// K = M Φ Λ Φᵀ M (so that K Φ = M Φ Λ).
    pub fn stiffness(&self) -> DMatrix<f64> {
        let m = self.mass_matrix();
        let lam = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(self.lambda.clone()));
        &m * &self.phi * lam * self.phi.transpose() * &m
    }

    /// Φ keeping the first `r` modes, row-major (3N × r) as the asset wants it.
    pub fn rows(&self, r: usize) -> Vec<f64> {
        let mut out = Vec::with_capacity(3 * self.nodes * r);
        for i in 0..3 * self.nodes {
            for j in 0..r {
                out.push(self.phi[(i, j)]);
            }
        }
        out
    }

    /// Axis-neighbour adjacency of the grid (CSR).
    pub fn adjacency(&self) -> (Vec<usize>, Vec<usize>) {
        let [nx, ny, nz] = self.grid;
        let id = |x: usize, y: usize, z: usize| x + nx * (y + ny * z);
        let mut offsets = vec![0];
        let mut nb = Vec::new();
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    if x > 0 {
                        nb.push(id(x - 1, y, z));
                    }
                    if x + 1 < nx {
                        nb.push(id(x + 1, y, z));
                    }
                    if y > 0 {
                        nb.push(id(x, y - 1, z));
                    }
                    if y + 1 < ny {
                        nb.push(id(x, y + 1, z));
                    }
                    if z > 0 {
                        nb.push(id(x, y, z - 1));
                    }
                    if z + 1 < nz {
                        nb.push(id(x, y, z + 1));
                    }
                    offsets.push(nb.len());
                }
            }
        }
        (offsets, nb)
    }

    /// The asset bytes for the first `r` modes and `output` nodes, via the host writer.
    pub fn asset(
        &self,
        r: usize,
        output: &[usize],
        damping: Damping,
        stencil: bool,
        warping: bool,
    ) -> Vec<u8> {
        self.asset_with_rows(
            &self.rows(r),
            &self.lambda[..r],
            output,
            damping,
            stencil,
            warping,
        )
    }

    /// As [`Self::asset`] with explicit mode rows (3N × r row-major) and eigenvalues.
    pub fn asset_with_rows(
        &self,
        rows: &[f64],
        lambda: &[f64],
        output: &[usize],
        damping: Damping,
        stencil: bool,
        warping: bool,
    ) -> Vec<u8> {
        let adj = self.adjacency();
        let full = FullModalData {
            mode_rows: rows,
            eigenvalues: lambda,
            masses: &self.masses,
            rest_positions: &self.rest,
            adjacency: stencil.then_some((adj.0.as_slice(), adj.1.as_slice())),
        };
        full.asset_for(output, damping, warping)
            .expect("asset selection")
            .to_bytes()
            .expect("asset export")
    }
}

/// Every node index 0..n.
pub fn all(n: usize) -> Vec<usize> {
    (0..n).collect()
}

/// No damping.
pub const UNDAMPED: Damping = Damping::Rayleigh {
    alpha: 0.0,
    beta: 0.0,
};
