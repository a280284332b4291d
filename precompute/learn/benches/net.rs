//! The correction network's cost: the runtime's guarded forward pass per node for f32, i16 and
//! i8 weights (7 → 16 → 16 → 3 and StVK's 7 → 16 → 16 → 16 → 3, a batch of 10,000 nodes), and
//! the host's training throughput (one epoch over 100,000 synthetic samples, minibatch 1024).
//!
//! Run: `cargo bench --bench net`. Numbers go in `docs/training.md`; divide the batch time by
//! 10,000 for ns per node (criterion also reports elements/s).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use deepwarp_fem::progress::Silent;
use deepwarp_learn::net::{MaterialTag, NetFile, WeightKind};
use deepwarp_learn::train::{Dataset, FEATURES, Mlp, TrainConfig, train};
use deepwarp_runtime::net::{Net, required_storage};
use std::hint::black_box;
use std::time::Duration;

/// A deterministic smooth data set (no RNG needed for a benchmark).
fn data(n: usize, phase: f32) -> Dataset {
    let features: Vec<[f32; FEATURES]> = (0..n)
        .map(|i| {
            let mut f: [f32; FEATURES] =
                std::array::from_fn(|k| ((i * 7 + k) as f32 * 0.618 + phase).sin());
            f[0] = 0.55 + 0.45 * f[0]; // |ũ| is positive
            f
        })
        .collect();
    // Proportional to |ũ| = f[0], as a warp's correction is (the net learns δu / |ũ|).
    let targets = features
        .iter()
        .map(|f| {
            [
                f[0] * (f[0].sin() + 0.5 * f[1] * f[2]),
                f[0] * ((f[3] - f[4]).tanh() + 0.2 * f[5] * f[5]),
                f[6].cos() * f[0],
            ]
        })
        .collect();
    Dataset { features, targets }
}

fn trained(hidden: Vec<usize>) -> Mlp {
    let cfg = TrainConfig {
        hidden,
        epochs: 1,
        ..TrainConfig::default()
    };
    train(&data(5000, 0.0), &data(500, 1.0), &cfg, &Silent)
        .expect("valid data")
        .0
}

fn forward(c: &mut Criterion) {
    const NODES: usize = 10_000;
    let inputs = data(NODES, 2.0).features;
    let mut group = c.benchmark_group("net_forward");
    group.throughput(Throughput::Elements(NODES as u64));
    for (arch, hidden) in [
        ("7-16-16-3", vec![16, 16]),
        ("7-16-16-16-3", vec![16, 16, 16]),
    ] {
        let mlp = trained(hidden);
        for kind in [WeightKind::F32, WeightKind::I16, WeightKind::I8] {
            let bytes = NetFile::from_mlp(&mlp, kind, MaterialTag::Unspecified)
                .and_then(|f| f.to_bytes())
                .expect("valid net");
            let need = required_storage(&bytes).expect("valid net");
            let mut reals = vec![0.0f32; need.reals];
            let mut i16s = vec![0i16; need.i16s];
            let mut i8s = vec![0i8; need.i8s];
            let net = Net::load(&bytes, &mut reals, &mut i16s, &mut i8s).expect("valid net");
            let mut out = vec![[0.0f32; 3]; NODES];
            group.bench_function(format!("{arch}/{kind}/10k_nodes"), |b| {
                b.iter(|| {
                    for (f, o) in inputs.iter().zip(out.iter_mut()) {
                        let _ = net.forward(black_box(f), o);
                    }
                    black_box(&out);
                })
            });
        }
    }
    group.finish();
}

fn training(c: &mut Criterion) {
    const SAMPLES: usize = 100_000;
    let train_set = data(SAMPLES, 0.0);
    let val = data(1000, 1.0);
    let mut group = c.benchmark_group("train_epoch");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    group.throughput(Throughput::Elements(SAMPLES as u64));
    for (arch, hidden) in [
        ("7-16-16-3", vec![16, 16]),
        ("7-16-16-16-3", vec![16, 16, 16]),
    ] {
        let cfg = TrainConfig {
            hidden,
            epochs: 1,
            ..TrainConfig::default()
        };
        group.bench_function(format!("{arch}/100k_samples"), |b| {
            b.iter(|| black_box(train(&train_set, &val, &cfg, &Silent).expect("valid data")))
        });
    }
    group.finish();
}

criterion_group!(benches, forward, training);
criterion_main!(benches);
