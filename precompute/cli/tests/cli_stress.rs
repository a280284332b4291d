//! `deepwarp stress` as CI runs it: on tiny generated beam assets (a plain modal one, and one
//! with warping and a quickly trained network) `--quick` runs every case, each passes, and
//! the JSON carries the documented fields; the host section reports Newton on the same
//! cases; a missing mesh skips only the ν = 0.49 case, with its reason; bad input fails with
//! one line and writes no JSON.

mod common;

use common::*;

use deepwarp_learn::asset::ModalAsset;
use std::path::{Path, PathBuf};

const CASES: [&str; 14] = [
    "reference",
    "stiff k=1e7",
    "stiff k=1e9",
    "stiff k=1e9 undamped",
    "poisson 0.49",
    "dt=1",
    "dt=1e-5",
    "load 10x",
    "load 1000x",
    "zero load",
    "free vibration undamped",
    "long undamped free vibration",
    WHIRL,
    "long damped loaded",
];

/// The case only an asset with a whirl correction runs (skipped on the others).
const WHIRL: &str = "long undamped whirl";

fn build(mesh: &str, asset: &str, extra: &[&str]) {
    let mut a = vec![
        "build",
        "--mesh",
        mesh,
        "--material",
        "neo-hookean",
        "--young",
        "1e5",
        "--poisson",
        "0.3",
        "--fix",
        "x<=0.001",
        "--modes",
        "12",
        "--rayleigh",
        "0.5,1e-3",
        "-o",
        asset,
    ];
    a.extend(extra);
    assert_ok(&deepwarp(&a));
}

fn stress(asset: &str, json: &str, extra: &[&str]) -> std::process::Output {
    let mut a = vec!["stress", "--asset", asset, "--quick", "--json", json];
    a.extend(extra);
    deepwarp(&a)
}

/// Every case is there, ran its planned steps and passed, with the contract fields.
#[track_caller]
fn check_cases(v: &serde_json::Value, skipped: &[&str]) {
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), CASES.len());
    for (c, want) in cases.iter().zip(CASES) {
        let name = c["name"].as_str().unwrap();
        assert!(name.starts_with(want), "{name} vs {want}");
        for field in [
            "name",
            "k",
            "poisson",
            "dt",
            "steps",
            "load",
            "max_u",
            "nan_count",
            "energy_drift",
            "max_correction_ratio",
            "passed",
            "wall_seconds",
        ] {
            assert!(c.get(field).is_some(), "{name}: no '{field}'");
        }
        if skipped.contains(&want) {
            assert_eq!(c["skipped"], true, "{name}");
            assert!(c["passed"].is_null());
            assert!(!c["skip_reason"].as_str().unwrap().is_empty());
            continue;
        }
        assert_eq!(c["passed"], true, "{name}: {}", c["failures"]);
        assert_eq!(c["nan_count"], 0, "{name}");
        let planned = if want.starts_with("long") { 5000 } else { 200 };
        assert_eq!(c["steps"], planned, "{name}");
        assert!(c["max_u"].as_f64().unwrap().is_finite());
        let drift = c["energy_drift"].as_f64().unwrap();
        if want == WHIRL {
            // The whirl correction changes the modal energy on purpose: it must not grow.
            assert_eq!(c["growth_checked"], true, "{name}");
            assert!(
                c["late_energy_ratio"].as_f64().unwrap() <= 1.0 + 1e-3,
                "{name}"
            );
        } else {
            assert!(drift <= 1e-3, "{name}");
        }
    }
    assert_eq!(v["passed"], true);
}

#[test]
fn quick_stress_of_a_plain_asset_passes_every_case_and_reports_the_host() {
    let t = Tmp::new();
    let m = small_beam(&t);
    let asset = t.s("plain.dwa");
    build(&m, &asset, &[]);
    let j = t.s("s.json");
    let out = stress(&asset, &j, &["--host"]);
    assert_ok(&out);
    let v = json(Path::new(&j));
    check_cases(&v, &[WHIRL]);
    let by = |name: &str| {
        v["cases"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"].as_str().unwrap().starts_with(name))
            .unwrap()
            .clone()
    };
    // The stiff copy's k is the requested one and it moves 1e4 times less (λ scales with k).
    let (soft, stiff) = (by("reference"), by("stiff k=1e9"));
    assert_eq!(stiff["k"], 1e9);
    assert_eq!(by("poisson 0.49")["poisson"], 0.49);
    let ratio = soft["max_u"].as_f64().unwrap() / stiff["max_u"].as_f64().unwrap();
    assert!(ratio > 1e3 && ratio < 1e5, "soft/stiff {ratio}");
    // A zero load from rest stays exactly at rest; an undamped release conserves energy.
    assert_eq!(by("zero load")["max_u"], 0.0);
    let drift = by("long undamped free vibration")["energy_drift"]
        .as_f64()
        .unwrap();
    assert!(drift.abs() < 1e-4, "undamped drift {drift}");
    // Without a network: no correction.
    assert!(soft["max_correction_ratio"].is_null());
    // Host: every case has a verdict and an iteration count; the rest state needs none.
    let host = v["host"]["cases"].as_array().unwrap();
    assert!(host.len() >= 10);
    for h in host {
        assert!(h["converged"].is_boolean(), "{h}");
        assert!(h["newton_iterations"].is_u64(), "{h}");
        assert_eq!(h["nan_count"], 0, "{h}");
    }
    let zero = host
        .iter()
        .find(|h| h["name"] == "static zero load")
        .unwrap();
    assert_eq!(
        (zero["converged"].clone(), zero["newton_iterations"].clone()),
        (true.into(), 0.into())
    );
}

#[test]
fn quick_stress_of_a_network_asset_keeps_the_guard_and_round_trips() {
    let t = Tmp::new();
    let m = small_beam(&t);
    let net = tiny_net(&t, &m, "6");
    let asset = t.s("net.dwa");
    build(
        &m,
        &asset,
        &["--output-nodes", "surface", "--warping", "--net", &net],
    );
    // The decoder the stiff cases use reproduces the asset byte for byte.
    let bytes = std::fs::read(&asset).unwrap();
    let decoded = ModalAsset::from_bytes(&bytes).unwrap();
    assert!(decoded.net.is_some() && decoded.warping);
    assert_eq!(decoded.to_bytes().unwrap(), bytes);

    // Built with the defaults, it has the corrections the beam's measurement shows help,
    // the whirl correction among them: so every case runs.
    assert!(!decoded.whirl_correction.is_empty());
    let j = t.s("s.json");
    assert_ok(&stress(&asset, &j, &[]));
    let v = json(Path::new(&j));
    check_cases(&v, &[]);
    let bound = v["correction_bound"].as_f64().unwrap();
    assert!(bound > 0.0);
    for c in v["cases"].as_array().unwrap() {
        if c["skipped"] == true {
            continue;
        }
        let du = c["max_correction"].as_f64().unwrap();
        assert!(du <= bound * (1.0 + 1e-4), "{}: {du} > {bound}", c["name"]);
    }
    let ten = &v["cases"][7];
    assert!(ten["training_multiple"].as_f64().unwrap() >= 10.0, "{ten}");
}

/// The shipped asset (a modal-warping-base f32 network, the deformation damping, the period
/// and the whirl corrections) passes every case. Its correction is checked against the network's
/// base W_MW(w) ũ, not ũ: at 1000× the training load modal warping's own change of ũ is
/// thousands of metres, the network's correction two, inside the guard's bound.
#[test]
fn quick_stress_of_the_shipped_asset_passes_with_the_guard_on_its_base() {
    let t = Tmp::new();
    let asset = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/assets/beam-neo-hookean.dwa");
    let bytes = std::fs::read(&asset).unwrap();
    let decoded = ModalAsset::from_bytes(&bytes).unwrap();
    assert!(!decoded.period_correction.is_empty() && !decoded.deformation_damping.is_empty());
    assert!(!decoded.whirl_correction.is_empty());
    let j = t.s("s.json");
    // The ν = 0.49 case rebuilds from the mesh the metadata names, relative to the
    // repository root (where the documented build command runs): so run from there.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = deepwarp_in(
        &root,
        &[
            "stress",
            "--asset",
            asset.to_str().unwrap(),
            "--quick",
            "--json",
            &j,
        ],
    );
    assert_ok(&out);
    let v = json(Path::new(&j));
    check_cases(&v, &[]);
    let bound = v["correction_bound"].as_f64().unwrap();
    for c in v["cases"].as_array().unwrap() {
        if c["skipped"] == true {
            continue;
        }
        let du = c["max_correction"].as_f64().unwrap_or(0.0);
        assert!(du <= bound * (1.0 + 1e-4), "{}: {du} > {bound}", c["name"]);
    }
    // There u and ũ differ by far more than the bound (measured: max |ũ| 2,504 m, max |u|
    // 203 m, bound 83 m), so measured from ũ the guard would look broken.
    let huge = &v["cases"][8];
    let (lin, u) = (
        huge["max_linear_u"].as_f64().unwrap(),
        huge["max_u"].as_f64().unwrap(),
    );
    assert!(lin - u > 10.0 * bound, "{huge}");
}

#[test]
fn a_missing_mesh_skips_only_the_poisson_case() {
    let t = Tmp::new();
    let m = small_beam(&t);
    let asset = t.s("plain.dwa");
    build(&m, &asset, &[]);
    std::fs::remove_file(&m).unwrap();
    let j = t.s("s.json");
    assert_ok(&stress(&asset, &j, &["--host"]));
    let v = json(Path::new(&j));
    check_cases(&v, &["poisson 0.49", WHIRL]);
    assert!(
        v["cases"][4]["skip_reason"]
            .as_str()
            .unwrap()
            .contains("not available")
    );
    assert_eq!(v["host"]["skipped"], true);
}

#[test]
fn bad_stress_input_fails_cleanly() {
    let t = Tmp::new();
    let m = small_beam(&t);
    let asset = t.s("plain.dwa");
    build(&m, &asset, &[]);
    let j = t.path("s.json");
    let js = j.to_string_lossy().into_owned();
    let missing = t.s("nope.dwa");
    assert_fails(&stress(&missing, &js, &[]), "nope.dwa", &[&j]);
    let mut bytes = std::fs::read(&asset).unwrap();
    let at = bytes.len() / 2;
    bytes[at] ^= 0x40;
    let bad = t.s("bad.dwa");
    std::fs::write(&bad, &bytes).unwrap();
    assert_fails(&stress(&bad, &js, &[]), "invalid asset", &[&j]);
    std::fs::write(&bad, b"DWA\0 short").unwrap();
    assert_fails(&stress(&bad, &js, &[]), "invalid asset", &[&j]);
    assert_fails(&stress(&asset, &js, &["--steps", "0"]), "--steps", &[&j]);
    assert_fails(
        &stress(&asset, &js, &["--sample-every", "0"]),
        "--sample-every",
        &[&j],
    );
    // clap's own usage message for an unknown flag spans several lines; it still exits
    // non-zero, names the flag and writes nothing.
    let out = stress(&asset, &js, &["--bogus"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--bogus"));
    assert!(!j.exists());
    let nodir = t.path("no/such/s.json");
    assert_fails(
        &stress(&asset, nodir.to_str().unwrap(), &[]),
        "does not exist",
        &[&nodir],
    );
}
