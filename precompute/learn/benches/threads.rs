//! The paper's dragon (13,749 nodes) with every node corrected, stepped on one thread and on
//! two. The runtime owns no threads: the two threads here are this bench's, standing in for
//! an engine's job system.
//!
//! Per step (`two_threads`), on the caller's thread and one helper that stays awake between
//! the step's sections (`Team`): each thread's `Model::project_range` (the warped projection,
//! O(N_s r)); after a meeting, on the caller, the two partial forces summed,
//! `Model::project_combine` and `Model::integrate` (O(r)); after a meeting, each thread's
//! `Model::reconstruct` range; after a meeting (the correction's stencil reads ũ across the
//! split), each thread's `Model::reconstruct_correct` range. The ranges are balanced by cost
//! (`balanced`): the dragon's node numbering puts about a fifth more stencil entries in the
//! second half of the nodes than in the first. The split projection sums in another order,
//! so the trajectory matches one thread's to rounding, not bit for bit (checked below to 1e-4
//! of the largest displacement); with the projection whole on one thread the rest of the
//! step is bit-identical to `Model::step` (checked below).
//!
//! `two_threads_rayon` is the same split into even halves with a `rayon::join` per section
//! and `ThreadPool::install` per step: the pool puts a waiting thread to sleep, and on this
//! virtual machine a wake-up (a futex, an interrupt to the other vCPU) per section costs more
//! than the split saves; the team's meetings cost a cache line each way.
//!
//! The asset: the dragon's nodes and lumped masses (k = 30, ν = 0.2, ρ = 1, its `.fixed.txt`
//! anchors), a synthetic Φ with r = 20 (seeded rows: the cost does not depend on the values),
//! stiffness warping, the mesh's 1-ring stencil, and a 7-16-16-3 f32 network briefly trained
//! on synthetic data, every node output. `one_thread` is `Model::step`. The ratio of the
//! times is the speed-up (medians in `docs/benchmarks.md`).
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
use std::ops::Range;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Mutex, RwLock};
use std::time::{Duration, Instant};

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

/// A node's own work in the warped projection, in stencil entries (its row of Φ, its
/// rotation): with it the two ranges time within 2 % of each other alone on this machine.
const PROJECT_NODE_COST: u64 = 8;
/// A node's own work in the correction, in stencil entries (its network evaluation).
const CORRECT_NODE_COST: u64 = 40;

/// Two contiguous ranges of `0..n` of about equal cost, item i costing `base` plus the length
/// of its node's stencil row (`node(i)`): the warped projection and the correction each walk
/// a node's row.
fn balanced(
    n: usize,
    base: u64,
    offsets: &[u32],
    node: impl Fn(usize) -> usize,
) -> [Range<usize>; 2] {
    let cost = |i: usize| base + u64::from(offsets[node(i) + 1] - offsets[node(i)]);
    let total: u64 = (0..n).map(cost).sum();
    let mut sum = 0;
    let cut = (0..n)
        .position(|i| {
            sum += cost(i);
            2 * sum >= total
        })
        .map_or(n, |i| i + 1);
    [0..cut, cut..n]
}

/// Two even ranges of `0..n`.
fn halves(n: usize) -> [Range<usize>; 2] {
    [0..n / 2, n / 2..n]
}

/// Each thread's part of a step: stored-node ranges for the projection and for ũ,
/// output-node ranges for the correction.
struct Split {
    project: [Range<usize>; 2],
    stored: [Range<usize>; 2],
    output: [Range<usize>; 2],
}

/// A step on two threads that meet at barriers instead of forking and joining per section:
/// the caller's thread (`step`) and one helper (`helper`), which spins between the sections
/// rather than sleeping. Safe Rust: the body sits behind a lock that only the caller writes
/// through, between meetings, so the helper reconstructs its ũ range into a buffer of its own
/// and the caller copies it into the state (3 words a node; an engine's job system would hand
/// the helper its slice of the state instead).
struct Team<'s, 'o> {
    state: RwLock<State<'s>>,
    /// Whether the projection is split (else the caller projects alone).
    split_projection: bool,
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
    /// Whether each thread is parked (or about to park) waiting at a meeting.
    asleep: [AtomicBool; 2],
    /// Each thread's handle, to unpark it.
    threads: [Mutex<Option<std::thread::Thread>>; 2],
    /// Set when the caller has no more steps: the helper returns.
    stop: AtomicBool,
}

impl<'s, 'o> Team<'s, 'o> {
    fn new(state: State<'s>, split: &Split, split_projection: bool, out: &'o mut [Real]) -> Self {
        let (a, b) = out.split_at_mut(3 * split.output[0].end);
        Self {
            state: RwLock::new(state),
            split_projection,
            partial: Mutex::new([0.0; MODES]),
            row_q: Mutex::new([0.0; MODES]),
            theirs: Mutex::new(vec![0.0; 3 * split.stored[1].len()]),
            out: [Mutex::new(a), Mutex::new(b)],
            met: [AtomicUsize::new(0), AtomicUsize::new(0)],
            asleep: [AtomicBool::new(false), AtomicBool::new(false)],
            threads: [Mutex::new(None), Mutex::new(None)],
            stop: AtomicBool::new(false),
        }
    }

    /// Runs `steps` (on the caller's thread) with the helper on a scoped thread beside it.
    fn run<T>(
        &self,
        split: &Split,
        m: &deepwarp_runtime::Model<'_>,
        load: &Load<'_>,
        steps: impl FnOnce(&dyn Fn()) -> T,
    ) -> T {
        self.met.iter().for_each(|c| c.store(0, Ordering::SeqCst));
        self.stop.store(false, Ordering::SeqCst);
        *self.threads[0].lock().expect("unpoisoned") = Some(std::thread::current());
        std::thread::scope(|sc| {
            std::thread::Builder::new()
                .name("team helper".into())
                .spawn_scoped(sc, || {
                    *self.threads[1].lock().expect("unpoisoned") = Some(std::thread::current());
                    self.helper(split, m, load);
                })
                .expect("a helper thread");
            let got = steps(&|| self.step(split, m, load));
            self.stop.store(true, Ordering::SeqCst);
            self.wake(1);
            got
        })
    }

    /// Thread `t`'s next meeting: returns once the other thread has reached it too, `false`
    /// if the team is stopping instead. A thread that arrives first spins, then yields its
    /// core for a while (the other is usually microseconds behind), then sleeps until the
    /// other arrives: between the benchmark's cases the helper sleeps.
    fn meet(&self, t: usize) -> bool {
        let k = self.met[t].fetch_add(1, Ordering::SeqCst) + 1;
        if self.asleep[1 - t].load(Ordering::SeqCst) {
            self.wake(1 - t);
        }
        let ready =
            || self.met[1 - t].load(Ordering::SeqCst) >= k || self.stop.load(Ordering::SeqCst);
        for spin in 0..SPINS {
            if ready() {
                return !self.stop.load(Ordering::SeqCst);
            }
            if spin < SPINS / 10 {
                std::hint::spin_loop();
            } else {
                // The other thread may be waiting for this core.
                std::thread::yield_now();
            }
        }
        // Either the other thread's next arrival sees `asleep` and wakes this one, or this
        // one sees that arrival before parking (both sides order their store before their
        // load); an early unpark makes the next park return at once.
        loop {
            self.asleep[t].store(true, Ordering::SeqCst);
            if ready() {
                self.asleep[t].store(false, Ordering::SeqCst);
                return !self.stop.load(Ordering::SeqCst);
            }
            std::thread::park();
            self.asleep[t].store(false, Ordering::SeqCst);
        }
    }

    /// Unparks thread `t`, once it has said which thread it is.
    fn wake(&self, t: usize) {
        if let Some(thread) = self.threads[t].lock().expect("unpoisoned").as_ref() {
            thread.unpark();
        }
    }

    /// The caller's side of one step.
    fn step(&self, split: &Split, m: &deepwarp_runtime::Model<'_>, load: &Load<'_>) {
        let r = m.mode_count();
        let mut force = [0.0 as Real; MODES];
        let force = &mut force[..r];
        self.meet(0);
        if self.split_projection {
            let s = self.state.read().expect("unpoisoned");
            m.project_range(&s, load, split.project[0].clone(), force)
                .expect("project");
        }
        self.meet(0);
        {
            let mut s = self.state.write().expect("unpoisoned");
            if self.split_projection {
                let partial = self.partial.lock().expect("unpoisoned");
                force
                    .iter_mut()
                    .zip(partial.iter())
                    .for_each(|(f, x)| *f += x);
                m.project_combine(&mut s, load, force).expect("project");
            } else {
                m.project(&mut s, load, force).expect("project");
            }
            m.integrate(&mut s, DT, force).expect("integrate");
            let (row_q, _) = s.reconstruct_parts();
            self.row_q.lock().expect("unpoisoned")[..r].copy_from_slice(row_q);
        }
        self.meet(0);
        let mut s = self.state.write().expect("unpoisoned");
        let (row_q, u) = s.reconstruct_parts();
        let (mine, rest) = u.split_at_mut(3 * split.stored[0].end);
        m.reconstruct(row_q, split.stored[0].clone(), mine)
            .expect("reconstruct");
        self.meet(0);
        rest.copy_from_slice(&self.theirs.lock().expect("unpoisoned"));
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
            if self.split_projection {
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

/// How many times a thread that reaches a meeting first checks for the other before it
/// sleeps: the first tenth spinning (a few microseconds), the rest yielding its core, in case
/// the other thread waits for that core (unpinned, with other work running, the two may
/// share one; spinning there made a step 2× slower than one thread); about 1 ms on this
/// machine in all when nothing else runs. Longer than the threads' usual imbalance at a
/// meeting: a wait that sleeps costs a wake-up, and with about 20 µs of spinning before the
/// sleep the step's six meetings took 42 µs at the median, with 0.2 ms under 2 µs (timed
/// meeting by meeting).
const SPINS: u32 = 2_200;

/// One step split into even halves, a `rayon::join` per section: the projection's partial
/// forces summed and `project_combine`d, `integrate` on the calling thread, then ũ of each
/// stored half, then each output half corrected.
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
        let [a, b] = halves(n);
        rayon::join(
            || m.project_range(s, load, a, force).expect("project"),
            || m.project_range(s, load, b, other).expect("project"),
        );
    }
    force.iter_mut().zip(&other).for_each(|(f, x)| *f += x);
    m.project_combine(s, load, force).expect("project");
    m.integrate(s, DT, force).expect("integrate");
    let (row_q, u) = s.reconstruct_parts();
    let [a, b] = halves(n);
    let (ua, ub) = u.split_at_mut(3 * a.end);
    rayon::join(
        || m.reconstruct(row_q, a, ua).expect("reconstruct"),
        || m.reconstruct(row_q, b, ub).expect("reconstruct"),
    );
    let s = &*s;
    let [a, b] = halves(m.output_node_count());
    let (oa, ob) = out.split_at_mut(3 * a.end);
    rayon::join(
        || m.reconstruct_correct(s, a, oa).expect("correct"),
        || m.reconstruct_correct(s, b, ob).expect("correct"),
    );
}

/// With `DEEPWARP_INTERLEAVED` set, the three ways in turn, in blocks of 10 steps, 100
/// rounds: on a shared machine whose load changes by the second, criterion's runs one after
/// another compare different loads, and blocks in turn compare like with like. Prints per way the fastest, the quartiles and the
/// median of the blocks' step times, and the median (quartiles) of each round's speed-up.
fn interleaved(
    m: &deepwarp_runtime::Model<'_>,
    team_step: &dyn Fn(),
    pool: &rayon::ThreadPool,
    load: &Load<'_>,
    [(one, out1), (joined, out4)]: [(&mut State<'_>, &mut Vec<Real>); 2],
    force: &mut [Real],
) {
    const ROUNDS: usize = 100;
    const STEPS: u32 = 10;
    let rounds: Vec<[f64; 3]> = (0..ROUNDS)
        .map(|_| {
            let mut round = [0.0; 3];
            let start = Instant::now();
            for _ in 0..STEPS {
                m.step(one, DT, *load, out1).expect("step");
            }
            round[0] = (start.elapsed() / STEPS).as_secs_f64();
            let start = Instant::now();
            for _ in 0..STEPS {
                pool.install(|| step_joined(m, joined, force, load, out4));
            }
            round[1] = (start.elapsed() / STEPS).as_secs_f64();
            let start = Instant::now();
            (0..STEPS).for_each(|_| team_step());
            round[2] = (start.elapsed() / STEPS).as_secs_f64();
            round
        })
        .collect();
    let quartiles = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        let n = v.len();
        [v[0], v[n / 4], v[n / 2], v[3 * n / 4]]
    };
    for (name, way) in ["one_thread", "two_threads_rayon", "two_threads"]
        .iter()
        .zip(0..3)
    {
        let [fastest, lo, mid, hi] = quartiles(rounds.iter().map(|t| t[way]).collect());
        let [_, rlo, rmid, rhi] = quartiles(rounds.iter().map(|t| t[0] / t[way]).collect());
        eprintln!(
            "{name:18} fastest {:6.0} us, median {:6.0} us ({:.0}..{:.0}); speed-up {rmid:.2} ({rlo:.2}..{rhi:.2})",
            1e6 * fastest,
            1e6 * mid,
            1e6 * lo,
            1e6 * hi,
        );
    }
}

/// The largest difference between two outputs, relative to the largest displacement.
fn relative_gap(a: &[Real], b: &[Real]) -> Real {
    let scale = a.iter().fold(0.0 as Real, |x, y| x.max(y.abs()));
    let worst = a
        .iter()
        .zip(b)
        .fold(0.0 as Real, |x, (y, z)| x.max((y - z).abs()));
    worst / scale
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
    let split = Split {
        project: balanced(n, PROJECT_NODE_COST, offsets, |i| i),
        stored: halves(n),
        output: balanced(o, CORRECT_NODE_COST, offsets, |k| {
            model.output_nodes()[k] as usize
        }),
    };
    let words = || vec![0.0 as Real; model.state_len()];
    let (mut w1, mut w2, mut w3, mut w4) = (words(), words(), words(), words());
    let mut one = State::new(&model, &prepared, &mut w1).expect("state");
    let whole = State::new(&model, &prepared, &mut w2).expect("state");
    let team_state = State::new(&model, &prepared, &mut w3).expect("state");
    let mut joined = State::new(&model, &prepared, &mut w4).expect("state");
    let outs = || vec![0.0 as Real; model.output_len()];
    let (mut out1, mut out2, mut out3, mut out4) = (outs(), outs(), outs(), outs());
    let mut force = vec![0.0 as Real; model.mode_count()];
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .thread_name(|i| format!("rayon {i}"))
        .build()
        .expect("a pool of two threads");
    // Checked once before timing: the team with the projection whole gives `Model::step`'s
    // output bit for bit; with it split, and the rayon split, to the force's rounding.
    let whole = Team::new(whole, &split, false, &mut out2);
    let team = Team::new(team_state, &split, true, &mut out3);
    for _ in 0..3 {
        model.step(&mut one, DT, load, &mut out1).expect("step");
        pool.install(|| step_joined(&model, &mut joined, &mut force, &load, &mut out4));
    }
    whole.run(&split, &model, &load, |step| (0..3).for_each(|_| step()));
    team.run(&split, &model, &load, |step| (0..3).for_each(|_| step()));
    let output = |t: &Team<'_, '_>| {
        let [a, b] = &t.out;
        let (a, b) = (a.lock().expect("unpoisoned"), b.lock().expect("unpoisoned"));
        [&a[..], &b[..]].concat()
    };
    assert_eq!(out1, output(&whole), "two threads give one thread's output");
    let team_gap = relative_gap(&out1, &output(&team));
    assert!(team_gap <= 1e-4, "split projection: {team_gap}");
    let joined_gap = relative_gap(&out1, &out4);
    assert!(joined_gap <= 1e-4, "split projection: {joined_gap}");

    // The team's helper lives through every case below (parked while the others run): a
    // thread spawned per case or per sample may start on the caller's core and run there
    // until the scheduler moves it.
    team.run(&split, &model, &load, |team_step| {
        if std::env::var_os("DEEPWARP_INTERLEAVED").is_some() {
            let pairs = [(&mut one, &mut out1), (&mut joined, &mut out4)];
            interleaved(&model, team_step, &pool, &load, pairs, &mut force);
        }
        let mut g = c.benchmark_group(format!("dragon_{o}_nodes_corrected"));
        g.sample_size(20).measurement_time(Duration::from_secs(5));
        g.bench_function("one_thread", |b| {
            b.iter(|| model.step(&mut one, DT, black_box(load), &mut out1))
        });
        g.bench_function("two_threads", |b| b.iter(team_step));
        g.bench_function("two_threads_rayon", |b| {
            b.iter(|| {
                pool.install(|| step_joined(&model, &mut joined, &mut force, &load, &mut out4))
            })
        });
        g.finish();
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
