//! Many instances of one model: one read-only `Model` borrowed by several threads at once,
//! each stepping its own `State` in its own memory under its own load. Every instance must
//! match the same instance stepped alone, bit for bit: the model is shared, never written.

mod correction_support;

use deepwarp_runtime::{Load, Model, Prepared, State, copy_aligned};

fn assert_send_sync<T: Send + Sync + Copy>() {}

#[test]
fn states_step_against_one_model_from_several_threads() {
    assert_send_sync::<Model<'static>>();
    let f = correction_support::fixture();
    let nets = correction_support::networks();
    let bytes = correction_support::with_net(&f, &nets[0]);
    let mut aligned = vec![0u8; bytes.len() + 15];
    let file = copy_aligned(&bytes, &mut aligned).unwrap();
    let model = Model::from_bytes(file).unwrap();
    // One prepared model, borrowed by every instance on every thread.
    let mut shared = vec![0.0f32; model.prepared_len()];
    let prepared = Prepared::new(&model, &mut shared).unwrap();
    let gravity = |k: usize| [0.3 * k as f32, -9.81, 0.1 * k as f32];

    // Each instance alone, one after the other.
    let alone = |k: usize| {
        let mut words = vec![0.0f32; model.state_len()];
        let mut state = State::new(&model, &prepared, &mut words).unwrap();
        let mut out = vec![0.0f32; model.output_len()];
        for _ in 0..50 {
            model
                .step(&mut state, 0.01, Load::uniform(gravity(k)), &mut out)
                .unwrap();
        }
        out
    };
    let want: Vec<Vec<f32>> = (0..8).map(alone).collect();

    // All at once, one thread per instance, sharing `&model`.
    let got: Vec<Vec<f32>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..8)
            .map(|k| {
                let (model, prepared) = (&model, &prepared);
                scope.spawn(move || {
                    let mut words = vec![0.0f32; model.state_len()];
                    let mut state = State::new(model, prepared, &mut words).unwrap();
                    let mut out = vec![0.0f32; model.output_len()];
                    for _ in 0..50 {
                        model
                            .step(&mut state, 0.01, Load::uniform(gravity(k)), &mut out)
                            .unwrap();
                    }
                    out
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(got, want);
    // Different loads give different motions (the instances really are separate).
    assert_ne!(want[0], want[7]);
    assert!(want.iter().flatten().all(|x| x.is_finite()));
}

#[test]
fn a_state_of_another_model_is_refused() {
    let f = correction_support::fixture();
    let nets = correction_support::networks();
    let (a, b) = (
        f.plain.to_bytes().unwrap(),
        correction_support::with_net(&f, &nets[1]),
    );
    let (mut sa, mut sb) = (vec![0u8; a.len() + 15], vec![0u8; b.len() + 15]);
    let ma = Model::from_bytes(copy_aligned(&a, &mut sa).unwrap()).unwrap();
    let mb = Model::from_bytes(copy_aligned(&b, &mut sb).unwrap()).unwrap();
    let mut shared = vec![0.0f32; ma.prepared_len()];
    let prepared = Prepared::new(&ma, &mut shared).unwrap();
    let mut words = vec![0.0f32; ma.state_len().max(mb.state_len())];
    let mut state = State::new(&ma, &prepared, &mut words).unwrap();
    let mut out = vec![0.0f32; mb.output_len()];
    let before = state.q().to_vec();
    assert_eq!(
        mb.step(&mut state, 0.01, Load::uniform([0.0, -9.81, 0.0]), &mut out),
        Err(deepwarp_runtime::StepError::WrongModel)
    );
    assert_eq!(state.q(), &before[..]);
}
