//! Proof that loading into caller buffers and stepping allocate nothing: a counting global
//! allocator, installed only in this test binary, counts every allocation made on the test's
//! own thread while "armed" (the harness's threads are not counted).

mod runtime_support;

mod counting_alloc;

use counting_alloc::allocations_in;

use deepwarp_learn::asset::Damping;
use deepwarp_runtime::{Load, Scene, required_storage};
use runtime_support::{all, storage, system};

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
        let (mut reals, mut indices) = storage(&bytes);
        let mut out = vec![0.0f32; 3 * n];
        let forces: Vec<f32> = (0..3 * n).map(|k| (k as f32).sin()).collect();
        let count = allocations_in(|| {
            let need = required_storage(&bytes).unwrap();
            assert!(need.reals <= reals.len());
            let mut scene = Scene::load(&bytes, &mut reals, &mut indices).unwrap();
            for k in 0..5000 {
                let load = match k % 3 {
                    0 => Load::uniform([0.0, -9.81, 0.0]),
                    1 => Load::forces(&forces),
                    _ => Load::uniform([1.0, 0.0, 0.0]).with_forces(&forces),
                };
                scene.step(1e-3, load, &mut out).unwrap();
            }
            // Refused steps and the state API allocate nothing either.
            assert!(scene.step(-1.0, Load::NONE, &mut out).is_err());
            std::hint::black_box(scene.modal_energy());
            scene.reset();
        });
        assert_eq!(count, 0, "warping={warping}: {count} allocations");
        assert!(out.iter().all(|x| x.is_finite()));
    }
}
