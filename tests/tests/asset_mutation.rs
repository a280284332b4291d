//! Assets with bytes changed, loaded by the runtime (`Model::from_bytes`) and decoded by the
//! host (`ModalAsset::from_bytes`): each is an error or a valid load, never a panic, and a
//! model that does load steps without panicking. Two kinds of damage: raw edits, which the CRC
//! catches, and edits resealed with a fresh length and CRC, which reach the header, section
//! table, count, index, float and network checks behind it.

mod correction_support;

use correction_support::{fixture, networks, with_net};
use deepwarp_learn::asset::ModalAsset;
use deepwarp_runtime::model::{CRC_FIELD, model_crc};
use deepwarp_runtime::{Load, Model, State, copy_aligned};
use proptest::prelude::*;
use std::sync::OnceLock;

/// The plain asset and one with each kind of network (f32, i16, i8).
fn assets() -> &'static [Vec<u8>] {
    static ASSETS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    ASSETS.get_or_init(|| {
        let f = fixture();
        let mut all = vec![f.plain.to_bytes().expect("plain asset")];
        all.extend(networks().iter().map(|n| with_net(&f, n)));
        all
    })
}

/// Loads `bytes` from aligned storage, steps a loaded model a few times in a state sized for
/// `original` (a caller's fixed budget), and decodes `bytes` on the host; only the absence of
/// a panic is asserted, plus that a model which loads either gets a state or refuses one.
fn exercise(bytes: &[u8], original: &[u8]) {
    let mut aligned = vec![0u8; bytes.len() + 15];
    let Ok(file) = copy_aligned(bytes, &mut aligned) else {
        return;
    };
    if let Ok(model) = Model::from_bytes(file) {
        let budget =
            Model::from_bytes(copy_aligned(original, &mut vec![0u8; original.len() + 15]).unwrap())
                .unwrap()
                .state_len();
        let mut words = vec![0.0f32; budget.max(model.state_len())];
        if let Ok(mut state) = State::new(&model, &mut words) {
            let mut out = vec![0.0; model.output_len()];
            for dt in [0.01, 0.01, 1.0] {
                let _ = model.step(&mut state, dt, Load::uniform([0.0, -9.81, 0.0]), &mut out);
            }
        }
    }
    let _ = ModalAsset::from_bytes(bytes);
}

/// Writes the file length and CRC for the edited bytes.
fn reseal(bytes: &mut [u8]) {
    let len = bytes.len() as u32;
    bytes[8..12].copy_from_slice(&len.to_le_bytes());
    let crc = model_crc(bytes);
    bytes[CRC_FIELD].copy_from_slice(&crc.to_le_bytes());
}

fn edits() -> impl Strategy<Value = Vec<(usize, u8)>> {
    prop::collection::vec((any::<usize>(), 1u8..=255), 1..5)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn flipped_bytes_are_refused_or_load(which in 0usize..4, flips in edits()) {
        let original = &assets()[which];
        let mut bytes = original.clone();
        for &(at, x) in &flips {
            let i = at % bytes.len();
            bytes[i] ^= x;
        }
        exercise(&bytes, original);
    }

    #[test]
    fn resealed_edits_are_refused_or_load(which in 0usize..4, flips in edits()) {
        let original = &assets()[which];
        let mut bytes = original.clone();
        for &(at, x) in &flips {
            // Everything after the CRC field: the header's counts, the table, the sections.
            let i = CRC_FIELD.end + at % (bytes.len() - CRC_FIELD.end);
            bytes[i] ^= x;
        }
        reseal(&mut bytes);
        exercise(&bytes, original);
    }

    #[test]
    fn truncated_assets_are_refused(which in 0usize..4, keep in any::<usize>()) {
        let original = &assets()[which];
        let keep = keep % original.len();
        let mut aligned = vec![0u8; keep + 15];
        let file = copy_aligned(&original[..keep], &mut aligned).unwrap();
        prop_assert!(Model::from_bytes(file).is_err());
        prop_assert!(ModalAsset::from_bytes(&original[..keep]).is_err());
    }
}
