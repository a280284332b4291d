//! Correction cost per output node: times `Model::step` against `Model::step_linear` on an
//! asset with an embedded network (`deepwarp build … --net`), in a release build (best of 7 runs of 2,000 steps each; the criterion
//! version on the training beam is `cargo bench --bench correction`):
//!
//! `cargo run -p deepwarp-runtime --release --example correction_cost --features net-f32,net-i16,net-i8 -- ASSET.dwa…`

use deepwarp_runtime::{Load, Model, Prepared, State, copy_aligned};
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
        // The model borrows its bytes in place: copy them once to a 16-byte boundary.
        let mut aligned = vec![0u8; bytes.len() + 15];
        let file = copy_aligned(&bytes, &mut aligned).expect("copy");
        let model = Model::from_bytes(file).expect("valid asset");
        let mut shared = vec![0.0f32; model.prepared_len()];
        let prepared = Prepared::new(&model, &mut shared).expect("prepared");
        let mut words = vec![0.0f32; model.state_len()];
        let mut state = State::new(&model, &prepared, &mut words).expect("state");
        let mut out = vec![0.0f32; model.output_len()];
        let load = Load::uniform([0.0, -9.81, 0.0]);
        let reps = 2000;
        let n = model.output_node_count() as f64;
        let kind = model.net().map_or("none".into(), |n| n.kind().to_string());
        {
            let lin = time(
                || model.step_linear(&mut state, 1e-3, load, &mut out).unwrap(),
                reps,
            );
            let cor = time(
                || model.step(&mut state, 1e-3, load, &mut out).unwrap(),
                reps,
            );
            println!(
                "{path}: {kind}, {} output nodes, r = {}: step_linear {:.0} ns, step {:.0} ns, correction {:.1} ns/node",
                model.output_node_count(),
                model.mode_count(),
                lin,
                cor,
                (cor - lin) / n
            );
        }
    }
}
