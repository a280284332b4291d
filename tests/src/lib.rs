//! Shared helpers for the end-to-end tests: fixtures, reference values, small cantilevers.

use deepwarp_fem::fem::Model;
use deepwarp_fem::load::{self, Load};
use deepwarp_fem::material::{self, MaterialKind};
use deepwarp_fem::mesh::generate;
use deepwarp_fem::region::Region;
use deepwarp_fem::solver::{self, NewtonOptions, StaticResult};
use std::path::PathBuf;

/// The repository root (the workspace directory).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A file under `fixtures/`.
pub fn fixture(rel: &str) -> PathBuf {
    repo_root().join("fixtures").join(rel)
}

/// A file of the paper's meshes (`fixtures/meshes/paper/`).
pub fn paper_mesh(name: &str) -> PathBuf {
    fixture("meshes/paper").join(name)
}

/// A parsed JSON file under `fixtures/reference_values/`.
pub fn reference(name: &str) -> serde_json::Value {
    let path = fixture(&format!("reference_values/{name}"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A box cantilever along x, clamped at x = 0, loaded at x = L by a total transverse force
/// (0, −P, 0) shared equally by the tip face's nodes.
#[derive(Debug, Clone)]
pub struct Cantilever {
    /// Length L (x).
    pub length: f64,
    /// Height h (y, the bending direction).
    pub height: f64,
    /// Width b (z).
    pub width: f64,
    /// Hex cells along x, y, z (six tets each).
    pub cells: [usize; 3],
    /// Young's modulus.
    pub young: f64,
    /// Poisson's ratio.
    pub poisson: f64,
}

impl Cantilever {
    /// Second moment of area about the bending axis, b h³ / 12.
    pub fn second_moment(&self) -> f64 {
        self.width * self.height.powi(3) / 12.0
    }

    /// Static solve under tip force P with `load_steps` increments; returns the result and the
    /// mean displacement of the tip face.
    pub fn solve(
        &self,
        kind: MaterialKind,
        force: f64,
        load_steps: usize,
    ) -> (StaticResult, [f64; 3]) {
        let mesh = generate::beam([self.length, self.height, self.width], self.cells);
        let clamp: Region = "x<=1e-9".parse().unwrap();
        let tip: Region = format!("x>={}", self.length * (1.0 - 1e-9))
            .parse()
            .unwrap();
        let mut fixed = vec![false; 3 * mesh.node_count()];
        for i in clamp.select(mesh.nodes()) {
            fixed[3 * i..3 * i + 3].fill(true);
        }
        let tip_nodes = tip.select(mesh.nodes());
        let law = material::make(kind, self.young, self.poisson).unwrap();
        let model = Model::new(mesh, law, 1000.0, fixed).unwrap();
        let f = load::assemble(
            &[Load::Nodes {
                region: tip,
                force: [0.0, -force, 0.0],
            }],
            model.mesh().nodes(),
            model.lumped_mass(),
        )
        .unwrap();
        let opts = NewtonOptions {
            load_steps,
            ..NewtonOptions::default()
        };
        let r = solver::solve_static(&model, &f, &opts, None);
        let mut mean = [0.0; 3];
        for &i in &tip_nodes {
            for (k, m) in mean.iter_mut().enumerate() {
                *m += r.u[3 * i + k] / tip_nodes.len() as f64;
            }
        }
        (r, mean)
    }
}
