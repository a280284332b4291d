//! Proof that `Model::from_bytes`, `State::new` and 10⁴ steps allocate nothing: a counting global
//! allocator, installed only in this test binary, counts every allocation made on the test's
//! own thread while "armed" (the harness's threads are not counted).

mod runtime_support;

mod counting_alloc;

use counting_alloc::allocations_in;

use deepwarp_learn::asset::Damping;
use deepwarp_runtime::{Load, Model, Prepared, State, copy_aligned};
use runtime_support::{all, system};

#[test]
fn load_and_thousands_of_steps_allocate_nothing() {
    // The counter works: a Vec allocates.
    assert_eq!(
        allocations_in(|| drop(std::hint::black_box(vec![1u8; 16]))),
        1
    );

    let sys = system([3, 3, 2], 1.0, 1e5, 1);
    let n = sys.nodes;
    for warping in [false, true] {
        let bytes = sys.asset(
            12,
            &all(n),
            Damping::Rayleigh {
                alpha: 0.1,
                beta: 1e-4,
            },
            true,
            warping,
        );
        // The caller's memory, made before the measurement: the asset copied once into
        // aligned storage, and the state's words.
        let mut aligned = vec![0u8; bytes.len() + 15];
        let file = copy_aligned(&bytes, &mut aligned).unwrap();
        let sizes = Model::from_bytes(file).unwrap();
        let mut words = vec![0.0f32; sizes.state_len()];
        let mut shared = vec![0.0f32; sizes.prepared_len()];
        let mut out = vec![0.0f32; 3 * n];
        let forces: Vec<f32> = (0..3 * n).map(|k| (k as f32).sin()).collect();
        let count = allocations_in(|| {
            let model = Model::from_bytes(file).unwrap();
            let prepared = Prepared::new(&model, &mut shared).unwrap();
            let mut state = State::new(&model, &prepared, &mut words).unwrap();
            for k in 0..10_000 {
                let load = match k % 3 {
                    0 => Load::uniform([0.0, -9.81, 0.0]),
                    1 => Load::forces(&forces),
                    _ => Load::uniform([1.0, 0.0, 0.0]).with_forces(&forces),
                };
                model.step(&mut state, 1e-3, load, &mut out).unwrap();
                if k % 2 == 0 {
                    model.step_linear(&mut state, 1e-3, load, &mut out).unwrap();
                }
            }
            // Refused steps and the state API allocate nothing either.
            assert!(model.step(&mut state, -1.0, Load::NONE, &mut out).is_err());
            std::hint::black_box(state.modal_energy(&model).unwrap());
            state.reset(&model).unwrap();
        });
        assert_eq!(count, 0, "warping={warping}: {count} allocations");
        assert!(out.iter().all(|x| x.is_finite()));
    }
}
