//! Assets of the previous format version still load and step: the shipped asset as it was
//! written in version 2 (`fixtures/assets/v2/`, the per-mode dynamics in separate sections)
//! against the same asset rebuilt in version 3 (`fixtures/assets/`, one modal-law section),
//! bit for bit over a trajectory that exercises every correction it carries.

mod sim;

use deepwarp_runtime::model::{MODEL_FORMAT_V2, MODEL_FORMAT_VERSION};
use deepwarp_runtime::{Load, LoadError};
use deepwarp_tests::fixture;
use sim::Sim;

fn read(rel: &str) -> Vec<u8> {
    std::fs::read(fixture(rel)).unwrap_or_else(|e| panic!("fixtures/{rel}: {e}"))
}

#[test]
fn the_version_2_shipped_asset_steps_as_the_version_3_one() {
    let (v2, v3) = (
        read("assets/v2/beam-neo-hookean.dwa"),
        read("assets/beam-neo-hookean.dwa"),
    );
    let version = |b: &[u8]| u16::from_le_bytes([b[4], b[5]]);
    assert_eq!(version(&v2), MODEL_FORMAT_V2);
    assert_eq!(version(&v3), MODEL_FORMAT_VERSION);
    let (mut a, mut b) = (Sim::new(&v2), Sim::new(&v3));
    // Every correction the asset was built with is read from both layouts alike.
    let (ma, mb) = (a.model(), b.model());
    assert!(!ma.deformation_damping().is_empty());
    assert!(!ma.period_correction().is_empty());
    assert!(!ma.whirl_correction().is_empty());
    assert_eq!(ma.eigenvalues(), mb.eigenvalues());
    assert_eq!(ma.damping(), mb.damping());
    assert_eq!(ma.deformation_damping(), mb.deformation_damping());
    assert_eq!(ma.period_correction(), mb.period_correction());
    assert_eq!(ma.whirl_correction(), mb.whirl_correction());
    let n = ma.output_len();
    let (mut oa, mut ob) = (vec![0.0f32; n], vec![0.0f32; n]);
    // A gravity that turns about the beam's axis and is switched off halfway: swing, whirl
    // and release.
    for k in 0..1200 {
        let t = k as f32 * 0.01;
        let on = if k < 600 { 1.0 } else { 0.0 };
        let g = [0.0, -9.81 * on * t.cos(), -9.81 * on * t.sin()];
        a.step(0.01, Load::uniform(g), &mut oa).unwrap();
        b.step(0.01, Load::uniform(g), &mut ob).unwrap();
        assert_eq!(oa, ob, "step {k}");
    }
    assert!(oa.iter().any(|x| x.abs() > 1e-3));
}

/// A version-2 header that claims a version-3 law flag is refused, not misread.
#[test]
fn a_version_2_file_with_a_law_flag_is_refused() {
    let mut v2 = read("assets/v2/beam-neo-hookean.dwa");
    let flags = u32::from_le_bytes(v2[16..20].try_into().unwrap()) | (1 << 5);
    v2[16..20].copy_from_slice(&flags.to_le_bytes());
    let crc = deepwarp_runtime::model::model_crc(&v2);
    v2[12..16].copy_from_slice(&crc.to_le_bytes());
    assert_eq!(
        Sim::try_new(&v2).unwrap_err(),
        LoadError::UnsupportedFlags(1 << 5)
    );
}
