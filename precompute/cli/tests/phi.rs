//! `deepwarp build --phi f32|f16|i16`: the narrow precisions halve Φ's bytes, report what they
//! store, and play the same trajectory as f32 within their rounding (binary16 keeps 11
//! significant bits, i16 15 per mode).

mod common;

use common::*;

#[test]
fn narrow_phi_assets_are_smaller_and_play_like_f32() {
    let t = Tmp::new();
    let mesh = t.s("beam.msh");
    assert_ok(&deepwarp(&[
        "mesh",
        "beam",
        "--size",
        "1,0.2,0.2",
        "--cells",
        "10,2,2",
        "-o",
        &mesh,
    ]));
    let mut runs = Vec::new();
    for phi in ["f32", "f16", "i16"] {
        let (asset, build) = (t.s(&format!("{phi}.dwa")), t.s(&format!("{phi}.json")));
        assert_ok(&deepwarp(&[
            "build",
            "--mesh",
            &mesh,
            "--young",
            "1e5",
            "--poisson",
            "0.3",
            "--fix",
            "x<=0.001",
            "--material",
            "linear",
            "--modes",
            "12",
            "--rayleigh",
            "0.5,1e-3",
            "--warping",
            "--phi",
            phi,
            "-o",
            &asset,
            "--json",
            &build,
        ]));
        let b = json(std::path::Path::new(&build));
        assert_eq!(b["phi"], phi);
        let play = t.s(&format!("{phi}.play.json"));
        assert_ok(&deepwarp(&[
            "play",
            "--asset",
            &asset,
            "--load",
            "gravity:0,-9.81,0",
            "--dt",
            "0.01",
            "--steps",
            "50",
            "--probe",
            "x>=0.999",
            "--json",
            &play,
        ]));
        let traj: Vec<f64> = json(std::path::Path::new(&play))["probe_trajectory"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|r| {
                r.as_array().unwrap()[1..]
                    .iter()
                    .map(|x| x.as_f64().unwrap())
            })
            .collect();
        runs.push((b["bytes"].as_u64().unwrap(), traj));
    }
    let (f32_bytes, reference) = &runs[0];
    let scale = reference.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    // Φ is 3 N_s r = 3 · 99 · 12 entries: narrowing it saves 2 bytes each, less i16's r
    // scales (4 bytes each, plus a section entry) and up to 15 bytes of alignment padding.
    for ((bytes, traj), (name, bound)) in runs[1..].iter().zip([("f16", 2e-3), ("i16", 2e-4)]) {
        let saved = f32_bytes - bytes;
        assert!(
            saved + 4 * 12 + 16 + 15 >= 2 * 3 * 99 * 12,
            "{name}: {bytes} vs {f32_bytes} bytes"
        );
        let worst = reference
            .iter()
            .zip(traj)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(worst <= bound * scale, "{name}: {worst:e} of {scale:e}");
        assert!(worst > 0.0, "{name} rounds Φ, so it differs somewhat");
    }
    assert_fails(
        &deepwarp(&[
            "build",
            "--mesh",
            &mesh,
            "--modes",
            "4",
            "--phi",
            "f8",
            "-o",
            &t.s("x.dwa"),
        ]),
        "f8",
        &[&t.path("x.dwa")],
    );
}
