//! `Model::step` with Φ stored as f32, binary16 and i16 on a synthetic large body, against the
//! machine's read bandwidth.
//!
//! N_s = 20000 stored nodes, r = 40 modes, no warping, per-node forces (so the projection
//! streams Φ once) and every node an output node (so the reconstruction streams it again):
//! each step reads Φ twice, 2 · 3 N_s r entries. The bandwidth is that of a plain sum over
//! an f32 slice (32 lanes), once the size of the f32 Φ (the cache level Φ lives in here) and
//! once of 1 GiB (main memory). Run with `cargo bench -p deepwarp-runtime --bench phi`
//! (`PHI_BENCH_NODES=400000` for a body whose Φ is far out of cache); the figures go to
//! `docs/phi-precision.md`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use deepwarp_runtime::model::{SECTION_ALIGN, narrow_rows_f16, quantize_rows_i16};
use deepwarp_runtime::{
    AssetWriter, Load, ModeSections, Model, NodeSections, PhiRows, Prepared, State,
};

const MODES: usize = 40;

/// N_s: 20000, or `PHI_BENCH_NODES`.
fn stored() -> usize {
    std::env::var("PHI_BENCH_NODES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000)
}

/// A small deterministic generator (64-bit LCG, top bits), uniform in [lo, hi).
struct Rng(u64);

impl Rng {
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        lo + (hi - lo) * ((self.0 >> 40) as f32 / (1u64 << 24) as f32)
    }
}

/// The synthetic body's arrays.
struct Body {
    eigenvalues: Vec<f32>,
    damping: Vec<f32>,
    rows: Vec<f32>,
    projection: Vec<f32>,
    masses: Vec<f32>,
    rest: Vec<f32>,
    ids: Vec<u32>,
}

impl Body {
    fn new(stored: usize) -> Self {
        let mut rng = Rng(7);
        Self {
            eigenvalues: (0..MODES)
                .map(|j| 40.0 * (1.0 + j as f32).powi(2))
                .collect(),
            damping: (0..MODES).map(|_| rng.range(0.05, 1.5)).collect(),
            // Mass-normalised-looking entries: N_s nodes of mass ~1/N_s.
            rows: (0..3 * stored * MODES)
                .map(|_| rng.range(-1.0, 1.0))
                .collect(),
            projection: (0..3 * MODES).map(|_| rng.range(-0.8, 0.8)).collect(),
            masses: (0..stored).map(|_| 1.0 / stored as f32).collect(),
            rest: (0..3 * stored).map(|_| rng.range(-1.0, 1.0)).collect(),
            ids: (0..stored as u32).collect(),
        }
    }

    /// The asset with Φ as `phi` (the allocator aligns a block this large to 16 bytes).
    fn asset(&self, phi: PhiRows<'_>) -> Vec<u8> {
        let w = AssetWriter::new(
            ModeSections {
                eigenvalues: &self.eigenvalues,
                damping: &self.damping,
                mode_rows: &[],
                uniform_projection: &self.projection,
            },
            NodeSections {
                masses: &self.masses,
                rest_positions: &self.rest,
                node_ids: &self.ids,
                output_nodes: &self.ids,
            },
        )
        .phi_rows(phi);
        let len = w.encoded_len().expect("asset length");
        let mut buf = vec![0u8; len];
        assert_eq!(
            buf.as_ptr().align_offset(SECTION_ALIGN),
            0,
            "allocator alignment"
        );
        w.write(&mut buf).expect("asset");
        buf
    }
}

/// `Σ x` in 32 independent lanes, so it vectorises and no add waits on the one before (eight
/// lanes, two SSE registers, are bound by the add latency while the data is in cache): a
/// read-bandwidth probe.
fn sum(xs: &[f32]) -> f32 {
    let mut acc = [0.0f32; 32];
    for c in xs.chunks_exact(32) {
        for (a, &x) in acc.iter_mut().zip(c) {
            *a += x;
        }
    }
    acc.iter().sum()
}

fn bench(c: &mut Criterion) {
    let nodes = stored();
    let entries = 3 * nodes * MODES;
    let body = Body::new(nodes);
    let mut halves = vec![0u16; entries];
    narrow_rows_f16(&body.rows, &mut halves).expect("binary16");
    let mut shorts = vec![0i16; entries];
    let mut scales = vec![0.0f32; MODES];
    quantize_rows_i16(&body.rows, MODES, &mut shorts, &mut scales).expect("i16");
    let files = [
        ("f32", body.asset(PhiRows::F32(&body.rows)), 4usize),
        ("f16", body.asset(PhiRows::F16(&halves)), 2),
        (
            "i16",
            body.asset(PhiRows::I16 {
                rows: &shorts,
                scales: &scales,
            }),
            2,
        ),
    ];
    let forces: Vec<f32> = (0..3 * nodes).map(|i| 1e-3 * (i as f32).sin()).collect();

    let mut group = c.benchmark_group(format!("phi_step_{nodes}"));
    group
        .sample_size(30)
        .measurement_time(Duration::from_secs(6))
        .warm_up_time(Duration::from_secs(2));
    for (name, bytes, size) in &files {
        let model = Model::from_bytes(bytes).expect("model");
        let mut shared = vec![0.0f32; model.prepared_len()];
        let prepared = Prepared::new(&model, &mut shared).expect("prepared");
        let mut words = vec![0.0f32; model.state_len()];
        let mut state = State::new(&model, &prepared, &mut words).expect("state");
        let mut out = vec![0.0f32; model.output_len()];
        let load = Load::uniform([0.0, -9.81, 0.0]).with_forces(&forces);
        // Bytes of Φ one step streams: two passes.
        group.throughput(Throughput::Bytes((2 * entries * size) as u64));
        group.bench_function(*name, |b| {
            b.iter(|| {
                model
                    .step(&mut state, 1e-3, black_box(load), &mut out)
                    .expect("step");
                black_box(&out);
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("read_bandwidth");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(6))
        .warm_up_time(Duration::from_secs(2));
    // Named by size in bytes: the f32 Φ's, then 1 GiB.
    for floats in [entries, 1usize << 28] {
        let xs: Vec<f32> = (0..floats).map(|i| (i % 7) as f32).collect();
        group.throughput(Throughput::Bytes((4 * floats) as u64));
        group.bench_function(format!("sum_{}", 4 * floats), |b| {
            b.iter(|| black_box(sum(black_box(&xs))))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
