//! FEM hot paths, on the training beam (6 × 1 × 1, 27 × 4 × 4 cells = 2,592 tets, 700 nodes,
//! one end clamped) and on the paper's dragon (13,749 nodes, 51,850 tets, its own anchors,
//! `fixtures/meshes/paper/`), for the linear and the Neo-Hookean law:
//!
//! - `assembly/*`: internal force (+ energy), and the tangent stiffness into the precomputed
//!   CSC pattern;
//! - `newton_iteration/*`: one full Newton iteration at a deformed state — tangent assembly,
//!   numeric Cholesky (symbolic factorization cached), solve, and the force evaluation of the
//!   accepted full step;
//! - `newton_iteration/beam/linear/static_solve_one_iteration_warm`: a whole `solve_static`
//!   call that converges in one iteration from a warm start.
//!
//! Run: `cargo bench --bench fem`. Medians go in `docs/benchmarks.md`.

use criterion::{Criterion, criterion_group, criterion_main};
use deepwarp_fem::fem::{Model, SparseCholesky, TangentMode, Workspace};
use deepwarp_fem::material::{self, MaterialKind};
use deepwarp_fem::mesh::{self, generate};
use deepwarp_fem::solver::{NewtonOptions, solve_static};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn training_beam(kind: MaterialKind) -> Model {
    let mesh = generate::beam([6.0, 1.0, 1.0], [27, 4, 4]);
    let fixed = mesh
        .nodes()
        .iter()
        .flat_map(|p| [p[0] <= 1e-12; 3])
        .collect();
    let mat = material::make(kind, 1e5, 0.3).expect("valid material");
    Model::new(mesh, mat, 1000.0, fixed).expect("valid model")
}

fn dragon(kind: MaterialKind) -> Model {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/meshes/paper");
    let mesh = mesh::read(&dir.join("dragon.1.node")).expect("the dragon mesh");
    let text = std::fs::read_to_string(dir.join("dragon.1.fixed.txt")).expect("its anchors");
    let mut fixed = vec![false; 3 * mesh.node_count()];
    for dof in text.split_whitespace().skip(1) {
        fixed[dof.parse::<usize>().expect("a DOF index")] = true;
    }
    // The paper's default material: k = 30, ν = 0.2, density 1.
    let mat = material::make(kind, 30.0, 0.2).expect("valid material");
    Model::new(mesh, mat, 1.0, fixed).expect("valid model")
}

/// A gravity-like load along −y, scaled so the static answer sags by ≈ 5 % of the body size,
/// and that deformed state (where the iterations are timed).
fn sag_state(model: &Model) -> (Vec<f64>, Vec<f64>) {
    let mut f = vec![0.0; model.dof_count()];
    for (i, m) in model.lumped_mass().iter().enumerate() {
        f[3 * i + 1] = -m;
    }
    let [lo, hi] = model.mesh().bbox();
    let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let probe = solve_static(
        model,
        &f,
        &NewtonOptions {
            load_steps: 4,
            ..Default::default()
        },
        None,
    );
    let peak = probe
        .u
        .chunks_exact(3)
        .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
        .fold(0.0, f64::max);
    let scale = if peak > 0.0 { 0.05 * size / peak } else { 1.0 };
    let f: Vec<f64> = f.iter().map(|x| x * scale).collect();
    let u = solve_static(
        model,
        &f,
        &NewtonOptions {
            load_steps: 4,
            ..Default::default()
        },
        None,
    )
    .u;
    (u, f)
}

fn bench_model(c: &mut Criterion, name: &str, model: &Model) {
    let (u, _) = sag_state(model);
    let mut ws = Workspace::default();
    let mut f_int = vec![0.0; model.dof_count()];
    let mut values = vec![0.0; model.stiffness_pattern().row_idx().len()];
    let mut chol = SparseCholesky::new(model).expect("symbolic factorization");
    eprintln!(
        "{name}: {} tets, {} free DOFs, stiffness nnz {}, factor nnz {}",
        model.mesh().tet_count(),
        model.free_dof_count(),
        values.len(),
        chol.factor_nnz()
    );
    let law = model.material().kind().name();
    let mut g = c.benchmark_group(format!("assembly/{name}/{law}"));
    g.bench_function("internal_force", |b| {
        b.iter(|| black_box(model.energy_and_force(black_box(&u), &mut f_int, &mut ws)))
    });
    g.bench_function("tangent", |b| {
        b.iter(|| model.tangent_values(black_box(&u), TangentMode::Exact, &mut ws, &mut values))
    });
    g.finish();

    let mut rhs = vec![0.0; model.free_dof_count()];
    let mut g = c.benchmark_group(format!("newton_iteration/{name}/{law}"));
    g.bench_function("full_iteration", |b| {
        b.iter(|| {
            model.tangent_values(black_box(&u), TangentMode::Exact, &mut ws, &mut values);
            chol.factorize(model, &values).expect("positive definite");
            model.energy_and_force(&u, &mut f_int, &mut ws);
            model.restrict(&f_int, &mut rhs);
            chol.solve_in_place(&mut rhs);
            black_box(model.energy_and_force(&u, &mut f_int, &mut ws))
        })
    });
    g.bench_function("numeric_cholesky", |b| {
        b.iter(|| chol.factorize(model, &values).expect("positive definite"))
    });
    g.bench_function("cholesky_solve", |b| {
        b.iter(|| chol.solve_in_place(&mut rhs))
    });
    g.finish();
}

fn bench(c: &mut Criterion) {
    for kind in [MaterialKind::Linear, MaterialKind::NeoHookean] {
        bench_model(c, "beam", &training_beam(kind));
    }

    // A warm-started solve that takes exactly one iteration: from the solution for a 10 %
    // smaller load (the linear law converges in one step).
    let model = training_beam(MaterialKind::Linear);
    let (u, f) = sag_state(&model);
    let f2: Vec<f64> = f.iter().map(|x| 1.1 * x).collect();
    let opts = NewtonOptions::default();
    let check = solve_static(&model, &f2, &opts, Some(&u));
    assert!(check.converged && check.newton_iterations == 1);
    let mut g = c.benchmark_group("newton_iteration/beam/linear");
    g.bench_function("static_solve_one_iteration_warm", |b| {
        b.iter(|| black_box(solve_static(&model, black_box(&f2), &opts, Some(&u))))
    });
    g.finish();

    for kind in [MaterialKind::Linear, MaterialKind::NeoHookean] {
        bench_model(c, "dragon", &dragon(kind));
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(Duration::from_secs(4));
    targets = bench
}
criterion_main!(benches);
