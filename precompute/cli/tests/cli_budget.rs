//! `deepwarp build --budget-us`: every candidate configuration is reported with its step
//! times and error, the chosen one is among them, fits the budget at the median and the p99,
//! and is what the build writes; a budget nothing fits, or a bad budget, is refused with one
//! line and no file. The timings themselves are never asserted (a shared machine), only the
//! choice made from them.

mod common;

use common::*;

use serde_json::Value;
use std::path::{Path, PathBuf};

/// A 1 × 0.2 × 0.2 beam with 10 × 2 × 2 cells (99 nodes, 90 of them on the surface).
fn small_beam(t: &Tmp) -> String {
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
    mesh
}

fn tiny_net() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/nets/tiny-neo-hookean.dwn")
        .to_string_lossy()
        .into_owned()
}

/// `deepwarp build` of the small beam with 12 modes into `asset`, 200 timed steps per
/// candidate, plus `extra`.
fn build_args<'a>(mesh: &'a str, asset: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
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
        "--budget-steps",
        "200",
        "-o",
        asset,
    ];
    v.extend(extra);
    v
}

fn f(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number in {v}"))
}

/// Every candidate row has every field, with a value of the right kind.
fn check_rows(rows: &[Value]) {
    for c in rows {
        assert!(c["modes"].as_u64().unwrap() >= 1, "{c}");
        assert!(
            ["f32", "f16", "i16"].contains(&c["phi"].as_str().unwrap()),
            "{c}"
        );
        assert!(c["weights"].is_null() || c["weights"].is_string(), "{c}");
        assert!(
            ["surface", "all"].contains(&c["output"].as_str().unwrap()),
            "{c}"
        );
        for key in ["step_us", "p99_us"] {
            assert!(f(c, key) > 0.0 && f(c, key).is_finite(), "{key} in {c}");
        }
        assert!(f(c, "p99_us") >= f(c, "step_us"), "{c}");
        let e = f(c, "relative_error");
        assert!(e.is_finite() && e > 0.0 && e < 1.0, "{c}");
    }
}

/// The candidate tuple of a row (what identifies it).
fn key(c: &Value) -> (u64, String, String, String) {
    (
        c["modes"].as_u64().unwrap(),
        c["phi"].to_string(),
        c["weights"].to_string(),
        c["output"].to_string(),
    )
}

#[test]
fn a_generous_budget_picks_the_most_accurate_of_every_candidate() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (asset, j) = (t.s("a.dwa"), t.s("a.json"));
    let net = tiny_net();
    assert_ok(&deepwarp(&build_args(
        &mesh,
        &asset,
        &[
            "--warping",
            "--net",
            &net,
            "--budget-us",
            "1e6",
            "--json",
            &j,
        ],
    )));
    let v = json(Path::new(&j));
    assert_eq!(f(&v, "budget_us"), 1e6);
    // The default reference load: gravity along −y, scaled to the body (not standard gravity,
    // which folds this soft beam), and reported.
    let load = v["budget_load"][0].as_str().unwrap();
    let gy: f64 = load
        .strip_prefix("gravity:0,")
        .and_then(|r| r.strip_suffix(",0"))
        .unwrap()
        .parse()
        .unwrap();
    assert!(gy < 0.0 && gy > -9.81, "{load}");
    let rows = v["candidates"].as_array().unwrap();
    // r ∈ {3, 6, 12} × Φ {f32, f16, i16} × weights {f32, i16, i8} × {surface, all}.
    assert_eq!(rows.len(), 54);
    check_rows(rows);
    let mut keys: Vec<_> = rows.iter().map(key).collect();
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), 54, "every candidate once");
    for m in [3, 6, 12] {
        assert_eq!(rows.iter().filter(|c| c["modes"] == m).count(), 18);
    }
    for w in ["f32", "i16", "i8"] {
        assert_eq!(rows.iter().filter(|c| c["weights"] == w).count(), 18);
    }

    let chosen = &v["chosen"];
    assert!(
        rows.contains(chosen),
        "chosen {chosen} among the candidates"
    );
    assert!(f(chosen, "p99_us") <= 1e6 && f(chosen, "step_us") <= 1e6);
    let best = rows
        .iter()
        .map(|c| f(c, "relative_error"))
        .fold(f64::INFINITY, f64::min);
    assert_eq!(f(chosen, "relative_error"), best);

    // The written asset is the chosen configuration.
    assert_eq!(v["modes"], chosen["modes"]);
    assert_eq!(v["phi"], chosen["phi"]);
    assert_eq!(v["net"], chosen["weights"]);
    let outputs = if chosen["output"] == "surface" {
        90
    } else {
        99
    };
    assert_eq!(v["output_nodes"], outputs);
    assert_eq!(
        v["bytes"].as_u64().unwrap(),
        std::fs::metadata(&asset).unwrap().len()
    );
    // The corrections are decided once, before the search; the asset has those that are on,
    // cut to its modes (every candidate was scored and timed with them).
    let decided = v["corrections"].as_array().unwrap();
    assert_eq!(decided.len(), 3);
    assert!(decided.iter().any(|d| d["on"] == true), "{decided:?}");
    let decoded =
        deepwarp_learn::asset::ModalAsset::from_bytes(&std::fs::read(&asset).unwrap()).unwrap();
    let r = chosen["modes"].as_u64().unwrap() as usize;
    for (d, terms) in decided.iter().zip([
        &decoded.deformation_damping,
        &decoded.period_correction,
        &decoded.whirl_correction,
    ]) {
        assert_eq!(terms.len(), if d["on"] == true { r } else { 0 }, "{d}");
    }
    let play = t.s("play.json");
    assert_ok(&deepwarp(&[
        "play",
        "--asset",
        &asset,
        "--load",
        "gravity:0,-9.81,0",
        "--dt",
        "0.01",
        "--steps",
        "5",
        "--json",
        &play,
    ]));
    let p = json(Path::new(&play));
    assert_eq!(p["modes"], chosen["modes"]);
    assert_eq!(p["output_nodes"], outputs);
    assert_eq!(p["corrected"], true);
    assert_eq!(p["warping"], true);
}

#[test]
fn flags_given_fix_their_dimension_and_a_surface_force_scores() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (asset, j) = (t.s("a.dwa"), t.s("a.json"));
    assert_ok(&deepwarp(&build_args(
        &mesh,
        &asset,
        &[
            "--phi",
            "i16",
            "--output-nodes",
            "surface",
            "--budget-us",
            "1e6",
            "--budget-load",
            "gravity:0,-2,0",
            "--budget-load",
            "nodes:x>=0.999:0,-1,0",
            "--json",
            &j,
        ],
    )));
    let v = json(Path::new(&j));
    let rows = v["candidates"].as_array().unwrap();
    check_rows(rows);
    let modes: Vec<u64> = rows.iter().map(|c| c["modes"].as_u64().unwrap()).collect();
    assert_eq!(modes, vec![3, 6, 12]);
    for c in rows {
        assert_eq!(c["phi"], "i16");
        assert_eq!(c["output"], "surface");
        assert!(c["weights"].is_null(), "no network, no weights: {c}");
    }
    assert!(rows.contains(&v["chosen"]));
    assert_eq!(v["output_nodes"], 90);
    assert!(v["net"].is_null());
}

#[test]
fn a_budget_nothing_fits_is_refused_and_writes_nothing() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (asset, j) = (t.path("a.dwa"), t.path("a.json"));
    let out = deepwarp(&build_args(
        &mesh,
        asset.to_str().unwrap(),
        &[
            "--phi",
            "f32",
            "--budget-us",
            "0.001",
            "--json",
            j.to_str().unwrap(),
        ],
    ));
    assert_fails(&out, "no candidate fits --budget-us 0.001", &[&asset, &j]);
}

#[test]
fn bad_budget_values_are_refused() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (asset, j) = (t.path("a.dwa"), t.path("a.json"));
    let (a, js) = (asset.to_str().unwrap(), j.to_str().unwrap());
    for bad in ["0", "-5", "NaN", "inf"] {
        let out = deepwarp(&build_args(&mesh, a, &["--budget-us", bad, "--json", js]));
        assert_fails(&out, "--budget-us must be a positive", &[&asset, &j]);
    }
    let out = deepwarp(&build_args(
        &mesh,
        a,
        &[
            "--budget-us",
            "100",
            "--budget-load",
            "gravity:1,2",
            "--json",
            js,
        ],
    ));
    assert_fails(&out, "gravity:1,2", &[&asset, &j]);
    let mut args = build_args(&mesh, a, &["--budget-us", "100", "--json", js]);
    let at = args.iter().position(|s| *s == "200").unwrap();
    args[at] = "20";
    assert_fails(
        &deepwarp(&args),
        "--budget-steps must be at least 100",
        &[&asset, &j],
    );
    // The budget's own flags need the budget.
    let mut args = build_args(&mesh, a, &["--json", js]);
    args.retain(|s| *s != "--budget-steps" && *s != "200");
    args.extend(["--budget-load", "gravity:0,-1,0"]);
    let out = deepwarp(&args);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--budget-us"));
    assert!(!asset.exists() && !j.exists());
}
