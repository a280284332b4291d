//! The per-node network correction, batched, against the scalar network forward alone, in ns
//! per node: 4,096 nodes with seeded random ũ and w (magnitudes over four decades, as a load
//! ramp gives), random g, h, p, d, and random 7-16-16-3 and 7-16-16-16-3 networks of each
//! weight kind (the cost does not depend on the weights' values).
//!
//! - `scalar_forward`: `Net::forward` node by node on features built from the same data (|ũ|,
//!   |w|, g, p, d, ν, h; no frame and no rotation back), the baseline measured in the same run:
//!   a lower bound of the scalar path's cost;
//! - `batched`: `batch::correct` over the widened f32 weights, eight nodes per batch: frame,
//!   features, network and rotation back.
//!
//! Throughput is the node count, so criterion's time divided by 4,096 (or 1 / its elements/s)
//! is the ns per node. Time is the benchmark thread's on-CPU time (`clock_gettime(CLOCK_THREAD_CPUTIME_ID)`)
//! where the OS has it, wall time elsewhere: on a shared machine wall time also counts
//! the time other processes hold the core, on-CPU time does not (it still includes their cache
//! and hyper-thread interference). Run: `cargo bench -p deepwarp-runtime --bench correction_batch
//! --features net-f32,net-i16,net-i8`; `cargo test --benches` runs each case once. Medians go
//! in `docs/batched-correction.md`.

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use deepwarp_runtime::batch::{correct, widen_weights, widened_len};
use deepwarp_runtime::net::{
    MAX_LAYERS, Net, NetHeader, WeightKind, net_preamble, required_storage,
};
use std::hint::black_box;

const NODES: usize = 4096;

/// On-CPU time of the calling thread in ns (`CLOCK_THREAD_CPUTIME_ID`), if the OS reports it.
#[cfg(unix)]
#[allow(unsafe_code)]
fn cpu_ns() -> Option<u64> {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid, writable timespec for the duration of the call.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    (rc == 0).then(|| t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64)
}

#[cfg(not(unix))]
fn cpu_ns() -> Option<u64> {
    None
}

/// Criterion measurement: on-CPU ns of the benchmark thread (wall ns if unavailable).
struct CpuTime;

static WALL: WallTime = WallTime;

impl Measurement for CpuTime {
    type Intermediate = (Option<u64>, std::time::Instant);
    type Value = f64;
    fn start(&self) -> Self::Intermediate {
        (cpu_ns(), std::time::Instant::now())
    }
    fn end(&self, (c0, t0): Self::Intermediate) -> f64 {
        match (c0, cpu_ns()) {
            (Some(a), Some(b)) => (b - a) as f64,
            _ => t0.elapsed().as_nanos() as f64,
        }
    }
    fn add(&self, a: &f64, b: &f64) -> f64 {
        a + b
    }
    fn zero(&self) -> f64 {
        0.0
    }
    fn to_f64(&self, v: &f64) -> f64 {
        *v
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        WALL.formatter()
    }
}

const RADIUS: f32 = 0.7;
const POISSON: f32 = 0.35;

struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.next()
    }
}

/// A valid `.dwn` with random weights of `kind` and the given widths.
fn net_bytes(kind: WeightKind, sizes: &[usize], base: u8) -> Vec<u8> {
    let mut rng = Lcg(17);
    let mut hs = [0u16; MAX_LAYERS + 1];
    for (d, &s) in hs.iter_mut().zip(sizes) {
        *d = s as u16;
    }
    let header = NetHeader {
        kind: kind as u8,
        material: 0,
        layers: (sizes.len() - 1) as u8,
        sizes: hs,
        metadata_bytes: 0,
        base,
    };
    let mut buf = [0u8; NetHeader::MAX_ENCODED_LEN];
    let mut p = header.encode(&mut buf).expect("header fits").to_vec();
    let put = |p: &mut Vec<u8>, v: f32| p.extend_from_slice(&v.to_le_bytes());
    let norm: [[f32; 8]; 4] = [
        [0.05, 0.3, 1.5, 0.8, 0.5, 1.2, 0.35, 0.3],
        [0.05, 0.2, 0.8, 0.5, 0.3, 0.7, 0.1, 0.4],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 0.0],
        [0.2, 1.0, 3.0, 2.0, 1.0, 3.1, 0.45, 1.0],
    ];
    for v in norm.iter().flatten() {
        put(&mut p, *v);
    }
    for v in [0.01, -0.02, 0.0, 0.3, 0.2, 0.25, 0.9] {
        put(&mut p, v);
    }
    for w in sizes.windows(2) {
        let (n_in, n_out) = (w[0], w[1]);
        let amp = 1.5 / (n_in as f32).sqrt();
        for _ in 0..n_in * n_out {
            match kind {
                WeightKind::F32 => put(&mut p, rng.range(-amp, amp)),
                WeightKind::I16 => {
                    p.extend_from_slice(&(rng.range(-32767.0, 32767.0) as i16).to_le_bytes())
                }
                _ => p.push(rng.range(-127.0, 127.0) as i8 as u8),
            }
        }
        if kind != WeightKind::F32 {
            for _ in 0..n_out {
                put(&mut p, amp / kind.qmax() as f32);
            }
        }
        for _ in 0..n_out {
            put(&mut p, rng.range(-0.3, 0.3));
        }
    }
    let mut bytes = net_preamble(&p).expect("short payload").to_vec();
    bytes.extend_from_slice(&p);
    bytes
}

struct Nodes {
    u: Vec<f32>,
    w: Vec<f32>,
    /// (g, h) per node.
    gh: Vec<f32>,
    pd: Vec<f32>,
}

fn nodes() -> Nodes {
    let mut rng = Lcg(5);
    let mut n = Nodes {
        u: Vec::new(),
        w: Vec::new(),
        gh: Vec::new(),
        pd: Vec::new(),
    };
    for _ in 0..NODES {
        let su = RADIUS * 0.3 * 10f32.powf(rng.range(-4.0, 0.0));
        let sw = 10f32.powf(rng.range(-3.0, 0.0));
        for _ in 0..3 {
            n.u.push(rng.range(-su, su));
            n.w.push(rng.range(-sw, sw));
        }
        n.gh.extend_from_slice(&[rng.range(0.0, 2.2), rng.range(0.0, 1.0)]);
        n.pd.extend_from_slice(&[rng.range(0.0, 1.0), rng.range(0.0, 3.2)]);
    }
    n
}

fn bench(c: &mut Criterion<CpuTime>) {
    let nodes = nodes();
    let mut du = vec![0.0f32; 3 * NODES];
    let mut group = c.benchmark_group("correction");
    group.throughput(Throughput::Elements(NODES as u64));
    for (shape, sizes) in [
        ("8-16-16-3", &[8, 16, 16, 3][..]),
        ("8-16-16-16-3", &[8, 16, 16, 16, 3][..]),
    ] {
        for kind in [WeightKind::F32, WeightKind::I16, WeightKind::I8] {
            let bytes = net_bytes(kind, sizes, 0);
            let need = required_storage(&bytes).expect("valid net");
            let (mut reals, mut i16s, mut i8s) =
                (vec![0.0; need.reals], vec![0; need.i16s], vec![0; need.i8s]);
            let net = Net::load(&bytes, &mut reals, &mut i16s, &mut i8s).expect("load");
            let mut wide_buf = vec![0.0; widened_len(&net)];
            let wide = widen_weights(&net, &mut wide_buf).expect("widen");
            let Nodes { u, w, gh, pd } = &nodes;
            let features: Vec<[f32; 8]> = (0..NODES)
                .map(|i| {
                    let norm = |v: &[f32]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                    let (ui, wi) = (&u[3 * i..3 * i + 3], &w[3 * i..3 * i + 3]);
                    let (g, h, p, d) = (gh[2 * i], gh[2 * i + 1], pd[2 * i], pd[2 * i + 1]);
                    [norm(ui) / RADIUS, norm(wi), 1.0, g, p, d, POISSON, h]
                })
                .collect();
            group.bench_function(format!("{shape}/{kind}/scalar_forward"), |b| {
                b.iter(|| {
                    for (f, d) in features.iter().zip(du.chunks_exact_mut(3)) {
                        let mut y = [0.0f32; 3];
                        let _ = net.forward(black_box(f), &mut y);
                        d.copy_from_slice(&y);
                    }
                    black_box(&du);
                })
            });
            group.bench_function(format!("{shape}/{kind}/batched"), |b| {
                b.iter(|| {
                    correct(&wide, RADIUS, POISSON, black_box(u), w, gh, pd, &mut du)
                        .expect("lengths");
                    black_box(&du);
                })
            });
        }
    }
    // The same f32 net correcting modal warping's W_MW(w) ũ (one more sine and cosine per node).
    let bytes = net_bytes(WeightKind::F32, &[8, 16, 16, 3], 1);
    let need = required_storage(&bytes).expect("valid net");
    let (mut reals, mut i16s, mut i8s) =
        (vec![0.0; need.reals], vec![0; need.i16s], vec![0; need.i8s]);
    let net = Net::load(&bytes, &mut reals, &mut i16s, &mut i8s).expect("load");
    let mut wide_buf = vec![0.0; widened_len(&net)];
    let wide = widen_weights(&net, &mut wide_buf).expect("widen");
    let Nodes { u, w, gh, pd } = &nodes;
    group.bench_function("8-16-16-3/f32/batched, modal-warping base", |b| {
        b.iter(|| {
            correct(&wide, RADIUS, POISSON, black_box(u), w, gh, pd, &mut du).expect("lengths");
            black_box(&du);
        })
    });
    // Every |w| = 1: every node takes the closed form (sine, cosine) instead of the series.
    let w1: Vec<f32> = w
        .chunks_exact(3)
        .flat_map(|v| {
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-12);
            [v[0] / n, v[1] / n, v[2] / n]
        })
        .collect();
    group.bench_function("8-16-16-3/f32/batched, modal-warping base, |w| = 1", |b| {
        b.iter(|| {
            correct(&wide, RADIUS, POISSON, black_box(u), &w1, gh, pd, &mut du).expect("lengths");
            black_box(&du);
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().with_measurement(CpuTime);
    targets = bench
}
criterion_main!(benches);
