//! Assets with bytes changed, loaded by the runtime (`Scene::load_with_net`, `Scene::load`) and
//! decoded by the host (`ModalAsset::from_bytes`): each is an error or a valid load, never a
//! panic, and a scene that does load steps without panicking. Two kinds of damage: raw edits, which the
//! CRC catches, and edits resealed with a fresh preamble (magic, length, CRC), which reach the
//! header, count, index, float and network checks behind it.

mod correction_support;

use correction_support::{fixture, networks, storage, with_net};
use deepwarp_learn::asset::ModalAsset;
use deepwarp_runtime::asset::{PREAMBLE_LEN, preamble};
use deepwarp_runtime::{Load, Scene};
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

/// Loads `bytes` into storage sized for `original` (a caller's fixed budget), steps a loaded
/// scene a few times, and decodes `bytes` on the host; only the absence of a panic is asserted,
/// plus that a refused load leaves nothing half-built to step.
fn exercise(bytes: &[u8], original: &[u8]) {
    let mut s = storage(original);
    let loaded = Scene::load_with_net(bytes, &mut s.reals, &mut s.indices, &mut s.i16s, &mut s.i8s);
    if let Ok(mut scene) = loaded {
        let mut out = vec![0.0; 3 * scene.output_node_count()];
        for dt in [0.01, 0.01, 1.0] {
            let _ = scene.step(dt, Load::uniform([0.0, -9.81, 0.0]), &mut out);
        }
    }
    // The plain entry point, with no integer storage for a network.
    let mut s = storage(original);
    if let Ok(mut scene) = Scene::load(bytes, &mut s.reals, &mut s.indices) {
        let mut out = vec![0.0; 3 * scene.output_node_count()];
        let _ = scene.step(0.01, Load::uniform([0.0, -9.81, 0.0]), &mut out);
    }
    let _ = ModalAsset::from_bytes(bytes);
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
        let mut payload = original[PREAMBLE_LEN..].to_vec();
        for &(at, x) in &flips {
            let i = at % payload.len();
            payload[i] ^= x;
        }
        let mut bytes = preamble(&payload).expect("preamble").to_vec();
        bytes.extend_from_slice(&payload);
        exercise(&bytes, original);
    }

    #[test]
    fn truncated_assets_are_refused(which in 0usize..4, keep in any::<usize>()) {
        let original = &assets()[which];
        let keep = keep % original.len();
        let mut s = storage(original);
        prop_assert!(
            Scene::load_with_net(&original[..keep], &mut s.reals, &mut s.indices, &mut s.i16s, &mut s.i8s)
                .is_err()
        );
        prop_assert!(ModalAsset::from_bytes(&original[..keep]).is_err());
    }
}
