//! The network correction inside the runtime step, in ns per output node, for f32, i16 and i8
//! weights.
//!
//! The scene is the training beam as `deepwarp build` makes it for `docs/training.md`, built
//! in-process: `fixtures/meshes/beam.msh` (700 nodes, 2,592 tets) clamped at x ≤ 0.001, linear
//! modes (k = 1e5, ν = 0.3, ρ = 1000), r = 40, Rayleigh (0.5, 1e-3), the boundary-surface nodes
//! output, stiffness warping, and a 7-16-16-3 network (briefly trained on synthetic data: the
//! cost does not depend on the weights' values: `train::synthetic_correction_set`). The load is gravity along (0.3, −0.5, 0.2).
//!
//! Per kind, three numbers:
//! - `linear`: `Model::step_linear` (warping, no correction);
//! - `corrected`: `Model::step` (warping + the correction of every output node) — the
//!   runtime's whole DeepWarp step, to compare with the paper's 1.5 ms for its 2,629-tet beam;
//! - `correction`: per criterion iteration batch, the time of the corrected steps minus that of
//!   as many linear steps, with throughput = output nodes, so criterion's time divided by the
//!   output-node count (or 1 / its elements/s) is the ns per node.
//!
//! Run: `cargo bench --bench correction`. `cargo test --benches` runs every case once. Medians
//! go in `docs/benchmarks.md`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use deepwarp_fem::fem::Model;
use deepwarp_fem::material::{self, MaterialKind};
use deepwarp_fem::mesh::{self, topology};
use deepwarp_fem::modal::{self, ModalOptions};
use deepwarp_fem::progress::Silent;
use deepwarp_learn::asset::{Damping, ModelModes};
use deepwarp_learn::features::StaticNodeData;
use deepwarp_learn::net::{MaterialTag, NetFile, WeightKind};
use deepwarp_learn::train::{TrainConfig, synthetic_correction_set, train};
use deepwarp_runtime::{Load, OwnedModel, State};
use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

const POISSON: f64 = 0.3;
const DT: f32 = 0.05;
const GRAVITY: [f32; 3] = [0.3, -0.5, 0.2];

fn beam() -> Model {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/meshes/beam.msh");
    let mesh = mesh::read(&path).expect("fixtures/meshes/beam.msh");
    let fixed = mesh
        .nodes()
        .iter()
        .flat_map(|p| [p[0] <= 0.001; 3])
        .collect();
    let law = material::make(MaterialKind::Linear, 1e5, POISSON).expect("valid constants");
    Model::new(mesh, law, 1000.0, fixed).expect("valid model")
}

/// The beam asset with warping and the network of each kind.
fn assets() -> Vec<(WeightKind, Vec<u8>)> {
    let model = beam();
    let opts = ModalOptions::default();
    let modes = modal::compute(&model, 40, &opts).expect("modes");
    let buffers = ModelModes::new(&model, &modes);
    let full = buffers.view(&model, true);
    let outputs = topology::boundary_nodes(model.mesh());
    let plain = full
        .asset_for(
            &outputs,
            Damping::Rayleigh {
                alpha: 0.5,
                beta: 1e-3,
            },
            true,
        )
        .expect("asset");
    let data = StaticNodeData::from_fixed_dofs(model.mesh(), model.fixed_dofs()).expect("static");
    let cfg = TrainConfig {
        epochs: 1,
        ..TrainConfig::default()
    };
    let (mlp, _) = train(
        &synthetic_correction_set(3000, 0.0),
        &synthetic_correction_set(300, 1.0),
        &cfg,
        &Silent,
    )
    .expect("train");
    [WeightKind::F32, WeightKind::I16, WeightKind::I8]
        .into_iter()
        .map(|kind| {
            let net = NetFile::from_mlp(&mlp, kind, MaterialTag::Corotational)
                .and_then(|n| n.to_bytes())
                .expect("net");
            let bytes = plain
                .clone()
                .with_net(&data, POISSON, net)
                .and_then(|a| a.to_bytes())
                .expect("asset bytes");
            (kind, bytes)
        })
        .collect()
}

fn correction(c: &mut Criterion) {
    let load = Load::uniform(GRAVITY);
    let mut group = c.benchmark_group("correction");
    group.sample_size(20);
    group.measurement_time(Duration::from_secs(4));
    for (kind, bytes) in assets() {
        let owned = OwnedModel::from_bytes(&bytes).expect("valid asset");
        let model = owned.model();
        let prepared = owned.prepared();
        let mut words = vec![0.0f32; model.state_len()];
        let mut state = State::new(&model, &prepared, &mut words).expect("state");
        assert!(model.has_net() && model.uses_warping());
        let nodes = model.output_node_count();
        let mut out = vec![0.0f32; 3 * nodes];
        {
            state.reset(&model).expect("own state");
            // Settle the load direction (p, d are then cached) and the state.
            for _ in 0..50 {
                model.step(&mut state, DT, load, &mut out).expect("step");
            }
            group.throughput(Throughput::Elements(1));
            group.bench_function(format!("{kind}/linear"), |b| {
                b.iter(|| model.step_linear(&mut state, DT, black_box(load), &mut out))
            });
            group.bench_function(format!("{kind}/corrected"), |b| {
                b.iter(|| model.step(&mut state, DT, black_box(load), &mut out))
            });
            group.throughput(Throughput::Elements(nodes as u64));
            group.bench_function(format!("{kind}/correction_{nodes}_nodes"), |b| {
                b.iter_custom(|iters| {
                    let t = Instant::now();
                    for _ in 0..iters {
                        let _ = model.step(&mut state, DT, black_box(load), &mut out);
                    }
                    let corrected = t.elapsed();
                    let t = Instant::now();
                    for _ in 0..iters {
                        let _ = model.step_linear(&mut state, DT, black_box(load), &mut out);
                    }
                    corrected.saturating_sub(t.elapsed())
                })
            });
            black_box(&out);
        }
    }
    group.finish();
}

criterion_group!(benches, correction);
criterion_main!(benches);
