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
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, RwLock};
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

/// Two contiguous ranges of `0..n` of equal cost, node i costing `base + stencil_len(i)`:
/// the warped projection and the correction each walk a node's stencil row.
fn balanced(n: usize, base: u64, offsets: &[u32]) -> [std::ops::Range<usize>; 2] {
    let cost = |i: usize| base + u64::from(offsets[i + 1] - offsets[i]);
    let total: u64 = (0..n).map(cost).sum();
    let mut acc = 0;
    let cut = (0..n)
        .find(|&i| {
            acc += cost(i);
            2 * acc >= total
        })
        .map_or(n, |i| i + 1);
    [0..cut, cut..n]
}

/// Where each thread's part of a step lies: stored-node ranges for the projection and ũ,
/// output-node ranges for the correction.
struct Split {
    project: [std::ops::Range<usize>; 2],
    stored: [std::ops::Range<usize>; 2],
    output: [std::ops::Range<usize>; 2],
}

/// One step with the projection and stage 3 each split in two at `split`, the parts on
/// `rayon::join`'s two threads: the partial forces summed and `project_combine`d, then
/// `integrate` (O(r)) on the calling thread, then ũ of each stored range, then (after the
/// join: the correction's stencil reads ũ across the split) each output range corrected.
/// Stage 3 is bit-identical to `Model::step`'s; with `split_projection` the force sums in
/// another order, else the projection runs whole on the calling thread.
#[allow(clippy::too_many_arguments)]
fn step_joined(
    split: &Split,
    split_projection: bool,
    m: &deepwarp_runtime::Model<'_>,
    s: &mut State<'_>,
    force: &mut [Real],
    load: &Load<'_>,
    out: &mut [Real],
) {
    let r = m.mode_count();
    if split_projection {
        let mut other = [0.0 as Real; MODES];
        {
            let s = &*s;
            let other = &mut other[..r];
            let [a, b] = &split.project;
            rayon::join(
                || m.project_range(s, load, a.clone(), force).expect("project"),
                || m.project_range(s, load, b.clone(), other).expect("project"),
            );
        }
        force.iter_mut().zip(&other).for_each(|(f, x)| *f += x);
        m.project_combine(s, load, force).expect("project");
    } else {
        m.project(s, load, force).expect("project");
    }
    m.integrate(s, DT, force).expect("integrate");
    let (row_q, u) = s.reconstruct_parts();
    let [a, b] = &split.stored;
    let (ua, ub) = u.split_at_mut(3 * a.end);
    rayon::join(
        || m.reconstruct(row_q, a.clone(), ua).expect("reconstruct"),
        || m.reconstruct(row_q, b.clone(), ub).expect("reconstruct"),
    );
    let s = &*s;
    let [a, b] = &split.output;
    let (oa, ob) = out.split_at_mut(3 * a.end);
    rayon::join(
        || m.reconstruct_correct(s, a.clone(), oa).expect("correct"),
        || m.reconstruct_correct(s, b.clone(), ob).expect("correct"),
    );
}

/// A step's work on two threads that meet at barriers instead of forking and joining: the
/// caller's thread and one helper, which stays awake between a step's sections (an engine's
/// job system in miniature, where a pool like rayon's puts an idle thread to sleep and pays a
/// wake-up, on a virtual machine an interrupt to the other vCPU, to get it back). Each meeting
/// costs a cache line each way. Safe Rust: the body sits behind a lock only the caller writes
/// through, between meetings, so the helper reconstructs its ũ range into its own buffer and
/// the caller copies it into the state (3 words a node, a few microseconds).
struct Team<'s, 'o> {
    state: RwLock<State<'s>>,
    /// The helper's partial modal force.
    partial: Mutex<[Real; MODES]>,
    /// The q the rows multiply, copied out for the helper after the modal solve.
    row_q: Mutex<[Real; MODES]>,
    /// The helper's ũ range, before the caller copies it into the state.
    theirs: Mutex<Vec<Real>>,
    /// Each thread's part of the output.
    out: [Mutex<&'o mut [Real]>; 2],
    /// Meetings each thread has reached.
    met: [AtomicUsize; 2],
    stop: AtomicBool,
}

impl<'s, 'o> Team<'s, 'o> {
    fn new(state: State<'s>, split: &Split, out: &'o mut [Real]) -> Self {
        let (a, b) = out.split_at_mut(3 * split.output[0].end);
        Self {
            state: RwLock::new(state),
            partial: Mutex::new([0.0; MODES]),
            row_q: Mutex::new([0.0; MODES]),
            theirs: Mutex::new(vec![0.0; 3 * split.stored[1].len()]),
            out: [Mutex::new(a), Mutex::new(b)],
            met: [AtomicUsize::new(0), AtomicUsize::new(0)],
            stop: AtomicBool::new(false),
        }
    }

    /// Thread `t`'s next meeting: returns once the other thread has reached it too, or
    /// `false` if the team is stopping.
    fn meet(&self, t: usize) -> bool {
        let k = self.met[t].fetch_add(1, Ordering::AcqRel) + 1;
        wait_for(|| {
            self.met[1 - t].load(Ordering::Acquire) >= k || self.stop.load(Ordering::Acquire)
        });
        !self.stop.load(Ordering::Acquire)
    }

    /// One step, called on the caller's thread while `helper` runs on the other.
    fn step(&self, split: &Split, m: &deepwarp_runtime::Model<'_>, load: &Load<'_>) {
        let r = m.mode_count();
        let mut force = [0.0 as Real; MODES];
        self.meet(0);
        {
            let s = self.state.read().expect("unpoisoned");
            m.project_range(&s, load, split.project[0].clone(), &mut force[..r])
                .expect("project");
        }
        self.meet(0);
        {
            let mut s = self.state.write().expect("unpoisoned");
            let partial = self.partial.lock().expect("unpoisoned");
            force.iter_mut().zip(partial.iter()).for_each(|(f, x)| *f += x);
            m.project_combine(&mut s, load, &mut force[..r])
                .expect("project");
            m.integrate(&mut s, DT, &force[..r]).expect("integrate");
            let (row_q, _) = s.reconstruct_parts();
            self.row_q.lock().expect("unpoisoned")[..r].copy_from_slice(row_q);
        }
        self.meet(0);
        let mut s = self.state.write().expect("unpoisoned");
        {
            let (row_q, u) = s.reconstruct_parts();
            let (mine, _) = u.split_at_mut(3 * split.stored[0].end);
            m.reconstruct(row_q, split.stored[0].clone(), mine)
                .expect("reconstruct");
        }
        self.meet(0);
        {
            let (_, u) = s.reconstruct_parts();
            u[3 * split.stored[1].start..].copy_from_slice(&self.theirs.lock().expect("unpoisoned"));
        }
        drop(s);
        self.meet(0);
        {
            let s = self.state.read().expect("unpoisoned");
            let mut out = self.out[0].lock().expect("unpoisoned");
            m.reconstruct_correct(&s, split.output[0].clone(), &mut out)
                .expect("correct");
        }
        self.meet(0);
    }

    /// The helper's side of every step until the team stops.
    fn helper(&self, split: &Split, m: &deepwarp_runtime::Model<'_>, load: &Load<'_>) {
        let r = m.mode_count();
        while self.meet(1) {
            {
                let s = self.state.read().expect("unpoisoned");
                let mut partial = self.partial.lock().expect("unpoisoned");
                m.project_range(&s, load, split.project[1].clone(), &mut partial[..r])
                    .expect("project");
            }
            self.meet(1);
            self.meet(1);
            {
                let row_q = self.row_q.lock().expect("unpoisoned");
                let mut theirs = self.theirs.lock().expect("unpoisoned");
                m.reconstruct(&row_q[..r], split.stored[1].clone(), &mut theirs)
                    .expect("reconstruct");
            }
            self.meet(1);
            self.meet(1);
            {
                let s = self.state.read().expect("unpoisoned");
                let mut out = self.out[1].lock().expect("unpoisoned");
                m.reconstruct_correct(&s, split.output[1].clone(), &mut out)
                    .expect("correct");
            }
            self.meet(1);
        }
    }
}

/// Spins on `ready`, then yields the core between tries (the machine may have other work).
fn wait_for(ready: impl Fn() -> bool) {
    let mut spins = 0u32;
    while !ready() {
        if spins < 20_000 {
            std::hint::spin_loop();
            spins += 1;
        } else {
            std::thread::yield_now();
        }
    }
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
    let (n, o) = (model.stored_node_count(), model.output_node_count());
    let offsets = model.stencil().expect("a stencil").offsets;
    let halves = |n: usize| [0..n / 2, n / 2..n];
    let split = Split {
        project: balanced(n, cost_base("DW_PB", 8), offsets),
        stored: halves(n),
        output: balanced(o, cost_base("DW_OB", 40), offsets),
    };
    eprintln!("split: {:?} {:?}", split.project, split.output);
    let mut words = vec![0.0f32; model.state_len()];
    let mut state = State::new(&model, &prepared, &mut words).expect("state");
    let mut out = vec![0.0f32; model.output_len()];
    let mut force = vec![0.0f32; model.mode_count()];
    let mut words2 = vec![0.0f32; model.state_len()];
    let mut state2 = State::new(&model, &prepared, &mut words2).expect("state");
    let mut out2 = vec![0.0f32; model.output_len()];
    let mut words3 = vec![0.0f32; model.state_len()];
    let mut state3 = State::new(&model, &prepared, &mut words3).expect("state");
    let mut out3 = vec![0.0f32; model.output_len()];
    let mut words4 = vec![0.0f32; model.state_len()];
    let mut state4 = State::new(&model, &prepared, &mut words4).expect("state");
    let mut out4 = vec![0.0f32; model.output_len()];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("a pool of two threads");
    let even = Split {
        project: halves(n),
        stored: halves(n),
        output: halves(o),
    };
    pool.install(|| {
        for _ in 0..3 {
            model.step(&mut state, DT, load, &mut out).expect("step");
            step_joined(&split, false, &model, &mut state2, &mut force, &load, &mut out2);
            step_joined(&split, true, &model, &mut state3, &mut force, &load, &mut out3);
            step_joined(&even, true, &model, &mut state4, &mut force, &load, &mut out4);
        }
        if std::env::var_os("DW_PROBE").is_some() {
            let mut w = vec![0.0f32; model.state_len()];
            let mut s = State::new(&model, &prepared, &mut w).expect("state");
            let mut o = vec![0.0f32; model.output_len()];
            for _ in 0..3 {
                model.step(&mut s, DT, load, &mut o).expect("step");
            }
            probe(&split, &model, &mut s, &load, &mut o);
            probe(&even, &model, &mut s, &load, &mut o);
        }
    });
    // Stage 3 on two threads gives Model::step's output bit for bit (checked once here,
    // before timing); the split projection matches it to the rounding of the force's sum.
    assert_eq!(out, out2, "stage 3 on two threads gives one thread's output");
    let scale = out.iter().fold(0.0f32, |a, x| a.max(x.abs()));
    for split_force in [&out3, &out4] {
        let worst = out
            .iter()
            .zip(split_force)
            .fold(0.0f32, |a, (x, y)| a.max((x - y).abs()));
        assert!(
            worst <= 1e-4 * scale,
            "split projection: {worst} vs {scale}"
        );
    }

    let mut g = c.benchmark_group(format!("dragon_{o}_nodes_corrected"));
    g.sample_size(20).measurement_time(Duration::from_secs(5));
    g.bench_function("one_thread", |b| {
        b.iter(|| model.step(&mut state, DT, black_box(load), &mut out))
    });
    g.bench_function("two_threads", |b| {
        pool.install(|| {
            b.iter(|| step_joined(&split, true, &model, &mut state3, &mut force, &load, &mut out3))
        })
    });
    let mut words5 = vec![0.0f32; model.state_len()];
    let mut state5 = State::new(&model, &prepared, &mut words5).expect("state");
    let mut out5 = vec![0.0f32; model.output_len()];
    for _ in 0..3 {
        step_joined(&split, true, &model, &mut state5, &mut force, &load, &mut out5);
    }
    let team = Team::new(state5, &split, &mut out5);
    g.bench_function("two_threads_team", |b| {
        team.stop.store(false, Ordering::Release);
        team.met[0].store(0, Ordering::Release);
        team.met[1].store(0, Ordering::Release);
        std::thread::scope(|sc| {
            sc.spawn(|| team.helper(&split, &model, &load));
            b.iter(|| team.step(&split, &model, &load));
            team.stop.store(true, Ordering::Release);
        });
    });
    g.bench_function("two_threads_install_per_step", |b| {
        b.iter(|| {
            pool.install(|| {
                step_joined(&even, true, &model, &mut state4, &mut force, &load, &mut out4)
            })
        })
    });
    g.finish();
}

fn cost_base(var: &str, default: u64) -> u64 {
    std::env::var(var).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Temporary: per-section, per-thread busy times of the paired step, and the serial stages.
fn probe(
    split: &Split,
    m: &deepwarp_runtime::Model<'_>,
    s: &mut State<'_>,
    load: &Load<'_>,
    out: &mut [Real],
) {
    use std::time::Instant;
    let (n, o, r) = (m.stored_node_count(), m.output_node_count(), m.mode_count());
    let reps = 300;
    let med = |v: &mut Vec<f64>| {
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        v[v.len() / 2]
    };
    // Serial stages, and each half of each stage, on one thread.
    let mut t: Vec<Vec<f64>> = vec![Vec::new(); 12];
    let mut force = vec![0.0; r];
    for _ in 0..reps {
        let c0 = Instant::now();
        m.project(s, load, &mut force).unwrap();
        let c1 = Instant::now();
        m.integrate(s, DT, &force).unwrap();
        let c2 = Instant::now();
        {
            let (row_q, u) = s.reconstruct_parts();
            m.reconstruct(row_q, 0..n, u).unwrap();
        }
        let c3 = Instant::now();
        m.reconstruct_correct(s, 0..o, out).unwrap();
        let c4 = Instant::now();
        let mut p = vec![0.0; r];
        let mut h = Vec::new();
        for k in 0..2 {
            let a = Instant::now();
            m.project_range(s, load, split.project[k].clone(), &mut p).unwrap();
            h.push(a.elapsed().as_secs_f64());
        }
        for k in 0..2 {
            let rg = split.output[k].clone();
            let a = Instant::now();
            m.reconstruct_correct(s, rg.clone(), &mut out[3 * rg.start..3 * rg.end]).unwrap();
            h.push(a.elapsed().as_secs_f64());
        }
        for k in 0..2 {
            let rg = [0..n / 2, n / 2..n][k].clone();
            let (row_q, u) = s.reconstruct_parts();
            let a = Instant::now();
            m.reconstruct(row_q, rg.clone(), &mut u[3 * rg.start..3 * rg.end]).unwrap();
            h.push(a.elapsed().as_secs_f64());
        }
        for (i, d) in [c1 - c0, c2 - c1, c3 - c2, c4 - c3].iter().enumerate() {
            t[i].push(d.as_secs_f64());
        }
        for (i, d) in h.into_iter().enumerate() {
            t[4 + i].push(d);
        }
    }
    let names = [
        "project", "integrate", "reconstruct", "correct", "projA", "projB", "corrA", "corrB",
        "recA", "recB",
    ];
    for (nm, v) in names.iter().zip(t.iter_mut()) {
        eprintln!("serial {nm:12} {:8.1} us", 1e6 * med(v));
    }
    // The paired step, sections timed per thread.
    let times: [Mutex<Vec<[f64; 3]>>; 2] = [Mutex::new(Vec::new()), Mutex::new(Vec::new())];
    let mut whole = Vec::new();
    for _ in 0..reps {
        let w0 = Instant::now();
        step_joined(split, true, m, s, &mut force, load, out);
        whole.push(w0.elapsed().as_secs_f64());
    }
    let _ = &times;
    // Each stage's two halves joined, alone.
    let mut jt: Vec<Vec<f64>> = vec![Vec::new(); 3];
    for _ in 0..reps {
        let mut p2 = vec![0.0; r];
        let a = Instant::now();
        {
            let s = &*s;
            let [x, y] = &split.project;
            let pp = &mut p2;
            let ff = &mut force;
            rayon::join(
                || m.project_range(s, load, x.clone(), ff).unwrap(),
                || m.project_range(s, load, y.clone(), pp).unwrap(),
            );
        }
        jt[0].push(a.elapsed().as_secs_f64());
        let (row_q, u) = s.reconstruct_parts();
        let [x, y] = &split.stored;
        let (ua, ub) = u.split_at_mut(3 * x.end);
        let a = Instant::now();
        rayon::join(
            || m.reconstruct(row_q, x.clone(), ua).unwrap(),
            || m.reconstruct(row_q, y.clone(), ub).unwrap(),
        );
        jt[1].push(a.elapsed().as_secs_f64());
        let s = &*s;
        let [x, y] = &split.output;
        let (oa, ob) = out.split_at_mut(3 * x.end);
        let a = Instant::now();
        rayon::join(
            || m.reconstruct_correct(s, x.clone(), oa).unwrap(),
            || m.reconstruct_correct(s, y.clone(), ob).unwrap(),
        );
        jt[2].push(a.elapsed().as_secs_f64());
    }
    for (nm, v) in ["proj", "rec", "corr"].iter().zip(jt.iter_mut()) {
        eprintln!("joined {nm:12} {:8.1} us", 1e6 * med(v));
    }
    eprintln!("paired step {:8.1} us", 1e6 * med(&mut whole));
}

criterion_group!(benches, bench);
criterion_main!(benches);
