//! Proof that loading a correction network into caller buffers and evaluating it allocate
//! nothing, for every weight kind: a counting global allocator, installed only in this test
//! binary, counts the allocations made on the test's own thread while armed.

mod counting_alloc;

use counting_alloc::allocations_in;
use deepwarp_fem::progress::Silent;

use deepwarp_learn::net::{MaterialTag, NetFile, WeightKind};
use deepwarp_learn::train::{Dataset, FEATURES, TrainConfig, train};
use deepwarp_runtime::net::{Net, required_storage};

fn data(n: usize, phase: f32) -> Dataset {
    let features: Vec<[f32; FEATURES]> = (0..n)
        .map(|i| {
            let mut f: [f32; FEATURES] =
                std::array::from_fn(|k| ((i * 7 + k) as f32 * 0.37 + phase).sin());
            // Feature 0 is |ũ|: positive.
            f[0] = 0.55 + 0.45 * f[0];
            f
        })
        .collect();
    // Proportional to |ũ|, as a warp's correction is.
    let targets = features
        .iter()
        .map(|f| [f[0] * f[1], f[0] * (f[2] - f[3]).tanh(), 0.1 * f[0] * f[6]])
        .collect();
    Dataset { features, targets }
}

#[test]
fn net_load_and_forward_allocate_nothing() {
    assert_eq!(
        allocations_in(|| drop(std::hint::black_box(vec![1u8; 16]))),
        1,
        "the counter works"
    );
    let cfg = TrainConfig {
        epochs: 1,
        ..TrainConfig::default()
    };
    let (mlp, _) = train(&data(2000, 0.0), &data(200, 1.0), &cfg, &Silent).unwrap();
    for kind in [WeightKind::F32, WeightKind::I16, WeightKind::I8] {
        let bytes = NetFile::from_mlp(&mlp, kind, MaterialTag::Corotational)
            .unwrap()
            .to_bytes()
            .unwrap();
        let need = required_storage(&bytes).unwrap();
        let mut reals = vec![0.0f32; need.reals];
        let mut i16s = vec![0i16; need.i16s];
        let mut i8s = vec![0i8; need.i8s];
        let inputs = data(1000, 2.0).features;
        let mut sum = 0.0f32;
        let n = allocations_in(|| {
            let net = Net::load(&bytes, &mut reals, &mut i16s, &mut i8s).unwrap();
            let mut out = [0.0f32; 3];
            for f in &inputs {
                net.forward(f, &mut out).unwrap();
                sum += out[0] + out[1] + out[2];
            }
            // The error path too.
            let _ = net.forward(&[f32::NAN; FEATURES], &mut out);
        });
        assert_eq!(n, 0, "{kind}: {n} allocations");
        assert!(sum.is_finite() && sum != 0.0);
    }
}

mod correction_support;

/// `Model::from_bytes` and `State::new` of a model with an embedded network, and stepping it with the correction on —
/// including load-direction changes and circular fields whose axis changes, which recompute
/// p and d — allocates nothing.
#[test]
fn corrected_steps_allocate_nothing() {
    let f = correction_support::fixture();
    for net in correction_support::networks() {
        let bytes = correction_support::with_net(&f, &net);
        let mut out = vec![0.0f32; 3 * f.plain.output_nodes.len()];
        let forces = vec![0.01f32; 3 * f.plain.node_ids.len()];
        let axes = [[1.0f32, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3, 0.2, 1.0]];
        let point = f.data.anchor_centroid_mesh().map(|x| x as f32);
        let mut aligned = vec![0u8; bytes.len() + 15];
        let file = deepwarp_runtime::copy_aligned(&bytes, &mut aligned).unwrap();
        let sizes = deepwarp_runtime::Model::from_bytes(file).unwrap();
        let mut words = vec![0.0f32; sizes.state_len()];
        let mut shared = vec![0.0f32; sizes.prepared_len()];
        let n = allocations_in(|| {
            let model = deepwarp_runtime::Model::from_bytes(file).unwrap();
            let prepared = deepwarp_runtime::Prepared::new(&model, &mut shared).unwrap();
            let mut state = deepwarp_runtime::State::new(&model, &prepared, &mut words).unwrap();
            for k in 0..200 {
                let g = [(k % 7) as f32, -9.81, 0.5];
                let load = if k % 3 == 0 {
                    deepwarp_runtime::Load::uniform(g).with_forces(&forces)
                } else if k % 3 == 1 {
                    let c = deepwarp_runtime::Circular::new(axes[(k / 3) % 3], point, 5.0).unwrap();
                    deepwarp_runtime::Load::uniform(g).with_circular(c)
                } else {
                    deepwarp_runtime::Load::uniform(g)
                };
                model.step(&mut state, 0.01, load, &mut out).unwrap();
            }
        });
        assert_eq!(n, 0, "{}: {n} allocations", net.kind());
        assert!(out.iter().all(|x| x.is_finite()) && out.iter().any(|&x| x != 0.0));
    }
}
