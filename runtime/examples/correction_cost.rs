//! Correction cost per output node: times `Scene::step` against `Scene::step_linear` on an
//! asset with an embedded network (`deepwarp build … --net`), with the fast tanh and with
//! `libm::tanhf`, in a release build (best of 7 runs of 2,000 steps each; the criterion
//! version on the training beam is `cargo bench --bench correction`):
//!
//! `cargo run -p deepwarp-runtime --release --example correction_cost --features net-f32,net-i16,net-i8 -- ASSET.dwa…`

use deepwarp_runtime::net::Tanh;
use deepwarp_runtime::{Load, Scene, required_storage};
use std::time::Instant;

fn time(mut f: impl FnMut(), reps: usize) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..7 {
        let t = Instant::now();
        for _ in 0..reps {
            f();
        }
        best = best.min(t.elapsed().as_nanos() as f64 / reps as f64);
    }
    best
}

fn main() {
    for path in std::env::args().skip(1) {
        let bytes = std::fs::read(&path).expect("read asset");
        let need = required_storage(&bytes).expect("valid asset");
        let mut reals = vec![0.0f32; need.reals];
        let mut indices = vec![0u32; need.indices];
        let mut i16s = vec![0i16; need.i16s];
        let mut i8s = vec![0i8; need.i8s];
        let mut scene = Scene::load_with_net(&bytes, &mut reals, &mut indices, &mut i16s, &mut i8s)
            .expect("load");
        let mut out = vec![0.0f32; 3 * scene.output_node_count()];
        let load = Load::uniform([0.0, -9.81, 0.0]);
        let reps = 2000;
        let n = scene.output_node_count() as f64;
        let kind = scene.net().map_or("none".into(), |n| n.kind().to_string());
        for (name, tanh) in [("fast tanh", Tanh::Fast), ("libm tanhf", Tanh::Libm)] {
            scene.set_net_tanh(tanh);
            let lin = time(|| scene.step_linear(1e-3, load, &mut out).unwrap(), reps);
            let cor = time(|| scene.step(1e-3, load, &mut out).unwrap(), reps);
            println!(
                "{path}: {kind}, {name}, {} output nodes, r = {}: step_linear {:.0} ns, step {:.0} ns, correction {:.1} ns/node",
                scene.output_node_count(),
                scene.mode_count(),
                lin,
                cor,
                (cor - lin) / n
            );
        }
    }
}
