//! The runtime's step (`deepwarp_runtime::Model::step`, uniform gravity, ũ = Φ q written for
//! every mesh node) for r = 10, 40, 100, beside the paper's runtime — one full-space linear
//! Newmark step M ü + C u̇ + K u = f with S = K + (2/h) C + (4/h²) M factorized once (rhs with
//! one K product, one sparse Cholesky solve, the state update) — on the same meshes:
//!
//! - `beam1k`: `generate::beam([6,1,1], [30,5,5])`, 1,116 nodes, clamped at x = 0;
//! - `dragon`, `armadillo`: the paper's meshes (≈ 14k nodes, ≈ 52k tets) with their own
//!   `.fixed.txt` anchors (`fixtures/meshes/paper/`);
//! - `box62k`: `generate::beam([2,1,1.1], [60,30,32])`, 62,403 nodes, 345,600 tets, clamped at
//!   x = 0 — only with `DEEPWARP_BENCH_LARGE=1` (its model and factorization take tens of
//!   seconds and ≈ 1 GB).
//!
//! The step's cost does not depend on the mode values, only on r and the node count, so the
//! assets here carry a synthetic Φ (seeded random rows, λ log-spaced in [1, 1e4]) over the
//! real mesh's nodes and masses: building them takes no eigensolve. `deepwarp bench` measures
//! the same comparison on an asset with real modes.
//!
//! Run: `cargo bench --bench runtime` (add `DEEPWARP_BENCH_LARGE=1` for the 62k-node box).
//! `cargo test --benches` runs every case once. Medians go in `docs/benchmarks.md`.

use criterion::{Criterion, criterion_group, criterion_main};
use deepwarp_fem::fem::Model;
use deepwarp_fem::material::{self, MaterialKind};
use deepwarp_fem::mesh::{self, generate};
use deepwarp_fem::solver::LinearNewmark;
use deepwarp_learn::asset::{Damping, FullModalData};
use deepwarp_runtime::{Load, OwnedModel, State};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

const DT: f64 = 1.0 / 60.0;
const RAYLEIGH: [f64; 2] = [0.1, 1e-3];

fn clamped_box(size: [f64; 3], cells: [usize; 3]) -> Model {
    let mesh = generate::beam(size, cells);
    let fixed = mesh
        .nodes()
        .iter()
        .flat_map(|p| [p[0] <= 1e-9; 3])
        .collect();
    let law = material::make(MaterialKind::Linear, 1e5, 0.3).expect("valid constants");
    Model::new(mesh, law, 1000.0, fixed).expect("valid model")
}

/// A paper mesh with its anchors, the paper's default constants (k = 30, ν = 0.2, ρ = 1).
fn paper(name: &str) -> Model {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/meshes/paper");
    let mesh = mesh::read(&dir.join(format!("{name}.1.node"))).expect("the paper mesh");
    let text =
        std::fs::read_to_string(dir.join(format!("{name}.1.fixed.txt"))).expect("its anchors");
    let mut fixed = vec![false; 3 * mesh.node_count()];
    for dof in text.split_whitespace().skip(1) {
        fixed[dof.parse::<usize>().expect("a DOF index")] = true;
    }
    let law = material::make(MaterialKind::Linear, 30.0, 0.2).expect("valid constants");
    Model::new(mesh, law, 1.0, fixed).expect("valid model")
}

/// An all-nodes-output asset with `r` synthetic modes over `model`'s nodes and masses.
fn synthetic_asset(model: &Model, r: usize, seed: u64) -> Vec<u8> {
    let n = model.mesh().node_count();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let scale = 1.0 / (model.lumped_mass().iter().sum::<f64>()).sqrt();
    let mut rows: Vec<f64> = (0..3 * n * r)
        .map(|_| scale * rng.random_range(-1.0..1.0))
        .collect();
    for (d, row) in rows.chunks_exact_mut(r).enumerate() {
        if model.fixed_dofs()[d] {
            row.fill(0.0);
        }
    }
    let lambda: Vec<f64> = (0..r)
        .map(|j| 10f64.powf(4.0 * j as f64 / (r.max(2) - 1) as f64))
        .collect();
    let full = FullModalData {
        mode_rows: &rows,
        eigenvalues: &lambda,
        masses: model.lumped_mass(),
        rest_positions: model.mesh().nodes(),
        adjacency: None,
    };
    let outputs: Vec<usize> = (0..n).collect();
    full.asset_for(
        &outputs,
        Damping::Rayleigh {
            alpha: RAYLEIGH[0],
            beta: RAYLEIGH[1],
        },
        false,
    )
    .expect("asset selection")
    .to_bytes()
    .expect("asset export")
}

fn bench_mesh(c: &mut Criterion, name: &str, model: &Model) {
    let t = Instant::now();
    let mut full = LinearNewmark::new(model, RAYLEIGH[0], RAYLEIGH[1], DT)
        .expect("the Newmark matrix factorizes");
    eprintln!(
        "{name}: {} nodes, {} tets, {} free DOFs, factor nnz {}, model + factorization {:.1} s",
        model.mesh().node_count(),
        model.mesh().tet_count(),
        model.free_dof_count(),
        full.factor_nnz(),
        t.elapsed().as_secs_f64()
    );
    let mut g = c.benchmark_group(format!("runtime_step/{name}"));
    for r in [10usize, 40, 100] {
        let bytes = synthetic_asset(model, r, r as u64);
        let owned = OwnedModel::from_bytes(&bytes).expect("asset loads");
        let model = owned.model();
        let prepared = owned.prepared();
        let mut words = vec![0.0f32; model.state_len()];
        let mut state = State::new(&model, &prepared, &mut words).expect("state");
        let mut out = vec![0.0f32; model.output_len()];
        let load = Load::uniform([0.0, -9.81, 0.0]);
        g.bench_function(format!("r{r}"), |b| {
            b.iter(|| {
                model
                    .step(&mut state, DT as f32, black_box(load), black_box(&mut out))
                    .expect("step")
            })
        });
    }
    let mut f = vec![0.0; model.free_dof_count()];
    for (k, &dof) in model.free_dofs().iter().enumerate() {
        if dof % 3 == 1 {
            f[k] = -9.81 * model.free_mass()[k];
        }
    }
    g.bench_function("full_space_newmark", |b| {
        b.iter(|| full.step(black_box(&f)))
    });
    g.finish();
}

fn bench(c: &mut Criterion) {
    bench_mesh(c, "beam1k", &clamped_box([6.0, 1.0, 1.0], [30, 5, 5]));
    for name in ["dragon", "armadillo"] {
        bench_mesh(c, name, &paper(name));
    }
    if std::env::var_os("DEEPWARP_BENCH_LARGE").is_some() {
        bench_mesh(c, "box62k", &clamped_box([2.0, 1.0, 1.1], [60, 30, 32]));
    } else {
        eprintln!("box62k skipped (set DEEPWARP_BENCH_LARGE=1)");
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
