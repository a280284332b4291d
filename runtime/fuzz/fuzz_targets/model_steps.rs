//! `Model::from_bytes` on arbitrary bytes, then a few steps of every kind on what loads.
//!
//! The loader must answer every input with a model or a `LoadError`, and a loaded model must
//! step without panicking whatever the load. Half the inputs get their CRC patched to match
//! (the first byte's low bit chooses), so the fuzzer reaches the section table and the value
//! checks behind the checksum instead of stopping at it.
//!
//! Run (nightly): `cd runtime/fuzz && cargo +nightly fuzz run model_steps corpus -- -runs=1000000`
//! with `corpus/` seeded from valid assets (see docs/stability.md).
#![no_main]

use deepwarp_runtime::model::{CRC_FIELD, model_crc};
use deepwarp_runtime::copy_aligned;
use deepwarp_runtime::{Load, Model, Prepared, State};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut input = data.to_vec();
    if data.first().is_some_and(|b| b & 1 == 1) && input.len() >= CRC_FIELD.end {
        let crc = model_crc(&input);
        input[CRC_FIELD].copy_from_slice(&crc.to_le_bytes());
    }
    // The loader wants 16-byte-aligned bytes: copy them once into aligned storage.
    let mut storage = vec![0u8; input.len() + 15];
    let Ok(bytes) = copy_aligned(&input, &mut storage) else {
        return;
    };
    let Ok(model) = Model::from_bytes(bytes) else {
        return;
    };
    let mut shared = vec![0.0f32; model.prepared_len()];
    let Ok(prepared) = Prepared::new(&model, &mut shared) else {
        return;
    };
    let mut words = vec![0.0f32; model.state_len()];
    let Ok(mut state) = State::new(&model, &prepared, &mut words) else {
        return;
    };
    let mut out = vec![0.0f32; model.output_len()];
    let forces = vec![0.5f32; model.force_len()];
    let tail = &data[data.len().saturating_sub(16)..];
    let pick = |i: usize| tail.get(i).map_or(0.0, |&b| (b as f32 - 128.0) * 0.25);
    let loads = [
        Load::uniform([pick(0), pick(1), pick(2)]),
        Load::uniform([f32::MAX, 0.0, -f32::MAX]),
        Load::uniform([f32::NAN, 0.0, 0.0]),
    ];
    for (k, load) in loads.into_iter().enumerate() {
        let dt = [1.0 / 60.0, 1e-6, 10.0][k];
        let _ = model.step(&mut state, dt, load, &mut out);
        let _ = model.step_linear(&mut state, dt, load, &mut out);
    }
    let load = Load::uniform([pick(3), pick(4), pick(5)]).with_forces(&forces);
    let _ = model.step(&mut state, 1.0 / 30.0, load, &mut out);
    if let Ok(load) = Load::circular([pick(6), 1.0, pick(7)], [0.0; 3], pick(8)) {
        let _ = model.step(&mut state, 1.0 / 30.0, load, &mut out);
    }
    let _ = model.step(&mut state, -1.0, Load::uniform([0.0; 3]), &mut out);
});

