//! The paper's dragon (13,749 nodes) with every node corrected, stepped on one thread and on
//! two: the runtime's stages with stage 3 split into node ranges over a thread pool (rayon's,
//! in this bench only: the runtime owns no threads; an engine's job system takes this part).
//! `two_threads_spawned` does the same with threads spawned per stage (`std::thread::scope`),
//! which on a virtual machine costs more than the split saves.
//!
//! Per step (`two_threads`): `Model::project_range` over two halves of the stored nodes (the
//! warped projection, O(N_s r)), their partial forces summed and `Model::project_combine`,
//! `Model::integrate` (O(r)) on the calling thread, then `Model::reconstruct` over the stored
//! nodes and `Model::reconstruct_correct` over the output nodes, each split in two with a
//! join between them (the correction's stencil reads its neighbours' ũ). The split
//! projection sums in another order, so the trajectory matches one thread's to rounding, not
//! bit for bit (checked below to 1e-4 of the largest displacement); stage 3 alone is
//! bit-identical (`two_threads_spawned`, whose projection is not split).
//!
//! The asset: the dragon's nodes and lumped masses (k = 30, ν = 0.2, ρ = 1, its `.fixed.txt`
//! anchors), a synthetic Φ with r = 20 (seeded rows: the cost does not depend on the values),
//! stiffness warping, the mesh's 1-ring stencil, and a 7-16-16-3 f32 network briefly trained
//! on synthetic data, every node output. `one_thread` is `Model::step`; `two_threads` the
//! split. Their ratio is the speed-up (medians in `docs/benchmarks.md`).
//!
//! Run: `cargo bench -p deepwarp-learn --bench threads`; `cargo test --benches` runs each
//! case once.

use criterion::{Criterion, criterion_group, criterion_main};
use deepwarp_fem::fem::Model;
use deepwarp_fem::material::{self, MaterialKind};
use deepwarp_fem::mesh::{self, topology};
use deepwarp_fem::progress::Silent;
use deepwarp_learn::asset::{Damping, FullModalData};
use deepwarp_learn::features::StaticNodeData;
use deepwarp_learn::net::{MaterialTag, NetFile, WeightKind};
use deepwarp_learn::train::{TrainConfig, synthetic_correction_set, train};
use deepwarp_runtime::{Load, OwnedModel, Real, State};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

const MODES: usize = 20;
const DT: f32 = 0.01;

/// The dragon with its anchors and the paper's default constants.
fn dragon() -> Model {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/meshes/paper");
    let mesh = mesh::read(&dir.join("dragon.1.node")).expect("fixtures/meshes/paper/dragon");
    let text = std::fs::read_to_string(dir.join("dragon.1.fixed.txt")).expect("anchors");
    let mut fixed = vec![false; 3 * mesh.node_count()];
    for dof in text.split_whitespace().skip(1) {
        fixed[dof.parse::<usize>().expect("a DOF index")] = true;
    }
    let law = material::make(MaterialKind::Linear, 30.0, 0.2).expect("valid constants");
    Model::new(mesh, law, 1.0, fixed).expect("valid model")
}

/// The dragon's asset: synthetic modes, warping, a network, every node output.
fn asset(model: &Model) -> Vec<u8> {
    let n = model.mesh().node_count();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let scale = 1.0 / model.lumped_mass().iter().sum::<f64>().sqrt();
    let mut rows: Vec<f64> = (0..3 * n * MODES)
        .map(|_| scale * rng.random_range(-1.0..1.0))
        .collect();
    for (d, row) in rows.chunks_exact_mut(MODES).enumerate() {
        if model.fixed_dofs()[d] {
            row.fill(0.0);
        }
    }
    let lambda: Vec<f64> = (0..MODES).map(|j| 1.0 + 50.0 * j as f64).collect();
    let (offsets, neighbours) = topology::node_adjacency(model.mesh());
    let full = FullModalData {
        mode_rows: &rows,
        eigenvalues: &lambda,
        masses: model.lumped_mass(),
        rest_positions: model.mesh().nodes(),
        adjacency: Some((&offsets, &neighbours)),
    };
    let outputs: Vec<usize> = (0..n).collect();
    let damping = Damping::Rayleigh {
        alpha: 0.1,
        beta: 1e-3,
    };
    let plain = full.asset_for(&outputs, damping, true).expect("asset");
    let data = StaticNodeData::from_fixed_dofs(model.mesh(), model.fixed_dofs()).expect("static");
    let cfg = TrainConfig {
        epochs: 1,
        ..TrainConfig::default()
    };
    let (mlp, _) = train(
        &synthetic_correction_set(2000, 0.0),
        &synthetic_correction_set(200, 1.0),
        &cfg,
        &Silent,
    )
    .expect("train");
    let net = NetFile::from_mlp(&mlp, WeightKind::F32, MaterialTag::Corotational)
        .and_then(|n| n.to_bytes())
        .expect("net");
    plain
        .with_net(&data, 0.2, net)
        .and_then(|a| a.to_bytes())
        .expect("asset bytes")
}

/// `count` ranges that split `0..n` evenly.
fn split(n: usize, count: usize) -> Vec<std::ops::Range<usize>> {
    (0..count)
        .map(|k| k * n / count..(k + 1) * n / count)
        .collect()
}

/// One step with the projection and stage 3 split in two, the halves on `rayon::join`'s two
/// threads: stage 3 bit-identical to `Model::step`'s, the force up to the order of its sum.
fn step_joined(
    m: &deepwarp_runtime::Model<'_>,
    s: &mut State<'_>,
    force: &mut [Real],
    load: &Load<'_>,
    out: &mut [Real],
) {
    let (n, r) = (m.stored_node_count(), m.mode_count());
    let mut other = [0.0 as Real; MODES];
    {
        let s = &*s;
        let other = &mut other[..r];
        rayon::join(
            || m.project_range(s, load, 0..n / 2, force).expect("project"),
            || m.project_range(s, load, n / 2..n, other).expect("project"),
        );
        force
            .iter_mut()
            .zip(other.iter())
            .for_each(|(f, x)| *f += x);
    }
    m.project_combine(s, load, force).expect("project");
    m.integrate(s, DT, force).expect("integrate");
    let (row_q, u) = s.reconstruct_parts();
    let half = m.stored_node_count() / 2;
    let (a, b) = u.split_at_mut(3 * half);
    let n = m.stored_node_count();
    rayon::join(
        || m.reconstruct(row_q, 0..half, a).expect("reconstruct"),
        || m.reconstruct(row_q, half..n, b).expect("reconstruct"),
    );
    let s = &*s;
    let (o, half) = (m.output_node_count(), m.output_node_count() / 2);
    let (a, b) = out.split_at_mut(3 * half);
    rayon::join(
        || m.reconstruct_correct(s, 0..half, a).expect("correct"),
        || m.reconstruct_correct(s, half..o, b).expect("correct"),
    );
}

/// One step with stage 3 over `threads` scoped threads; bit-identical to `Model::step`.
fn step_split(
    m: &deepwarp_runtime::Model<'_>,
    s: &mut State<'_>,
    force: &mut [Real],
    load: &Load<'_>,
    out: &mut [Real],
    threads: usize,
) {
    m.project(s, load, force).expect("project");
    m.integrate(s, DT, force).expect("integrate");
    let (row_q, u) = s.reconstruct_parts();
    std::thread::scope(|sc| {
        let mut rest = u;
        for nodes in split(m.stored_node_count(), threads) {
            let (chunk, tail) = std::mem::take(&mut rest).split_at_mut(3 * nodes.len());
            rest = tail;
            sc.spawn(move || m.reconstruct(row_q, nodes, chunk).expect("reconstruct"));
        }
    });
    let s = &*s;
    std::thread::scope(|sc| {
        let mut rest = out;
        for nodes in split(m.output_node_count(), threads) {
            let (chunk, tail) = std::mem::take(&mut rest).split_at_mut(3 * nodes.len());
            rest = tail;
            sc.spawn(move || m.reconstruct_correct(s, nodes, chunk).expect("correct"));
        }
    });
}

fn bench(c: &mut Criterion) {
    let owned = OwnedModel::from_bytes(&asset(&dragon())).expect("asset loads");
    let model = owned.model();
    let prepared = owned.prepared();
    let load = Load::uniform([0.0, -9.81, 0.0]);
    eprintln!(
        "dragon asset: {} stored nodes, r = {}; state {} words per instance, prepared {} words once",
        model.stored_node_count(),
        model.mode_count(),
        model.state_len(),
        model.prepared_len()
    );
    let mut words = vec![0.0f32; model.state_len()];
    let mut state = State::new(&model, &prepared, &mut words).expect("state");
    let mut out = vec![0.0f32; model.output_len()];
    let mut force = vec![0.0f32; model.mode_count()];
    // The split gives Model::step's output bit for bit (checked once here, before timing).
    let mut words2 = vec![0.0f32; model.state_len()];
    let mut state2 = State::new(&model, &prepared, &mut words2).expect("state");
    let mut out2 = vec![0.0f32; model.output_len()];
    let mut words3 = vec![0.0f32; model.state_len()];
    let mut state3 = State::new(&model, &prepared, &mut words3).expect("state");
    let mut out3 = vec![0.0f32; model.output_len()];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("a pool of two threads");
    for _ in 0..3 {
        model.step(&mut state, DT, load, &mut out).expect("step");
        step_split(&model, &mut state2, &mut force, &load, &mut out2, 2);
        pool.install(|| step_joined(&model, &mut state3, &mut force, &load, &mut out3));
    }
    assert_eq!(
        out, out2,
        "stage 3 on two threads gives one thread's output"
    );
    let scale = out.iter().fold(0.0f32, |a, x| a.max(x.abs()));
    let worst = out
        .iter()
        .zip(&out3)
        .fold(0.0f32, |a, (x, y)| a.max((x - y).abs()));
    assert!(
        worst <= 1e-4 * scale,
        "split projection: {worst} vs {scale}"
    );

    let mut g = c.benchmark_group(format!(
        "dragon_{}_nodes_corrected",
        model.output_node_count()
    ));
    g.sample_size(20).measurement_time(Duration::from_secs(5));
    g.bench_function("one_thread", |b| {
        b.iter(|| model.step(&mut state, DT, black_box(load), &mut out))
    });
    g.bench_function("two_threads", |b| {
        b.iter(|| pool.install(|| step_joined(&model, &mut state3, &mut force, &load, &mut out3)))
    });
    g.bench_function("two_threads_spawned", |b| {
        b.iter(|| step_split(&model, &mut state2, &mut force, &load, &mut out2, 2))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
