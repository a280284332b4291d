//! `deepwarp train-data` as a user meets it: a tiny run on a small beam finishes in seconds and
//! writes the documented files and JSON; the same seed gives byte-identical files; every bad
//! input exits non-zero with one line and writes nothing.

mod common;

use common::*;

use deepwarp_learn::npy::read_f32_2d;
use std::path::{Path, PathBuf};

fn small_beam(t: &Tmp) -> String {
    let mesh = t.s("beam.msh");
    assert_ok(&deepwarp(&[
        "mesh",
        "beam",
        "--size",
        "2,0.5,0.5",
        "--cells",
        "8,2,2",
        "-o",
        &mesh,
    ]));
    mesh
}

fn args<'a>(mesh: &'a str, out: &'a str, json: &'a str) -> Vec<&'a str> {
    vec![
        "train-data",
        "--mesh",
        mesh,
        "--material",
        "neo-hookean",
        "--young",
        "1e5",
        "--poisson",
        "0.25,0.4",
        "--fix",
        "x<=0.001",
        "--poses",
        "8",
        "--circular",
        "4",
        "--steps",
        "4",
        "--seed",
        "7",
        "-o",
        out,
        "--json",
        json,
    ]
}

const FILES: [&str; 7] = [
    "train_features.npy",
    "train_targets.npy",
    "validation_features.npy",
    "validation_targets.npy",
    "test_features.npy",
    "test_targets.npy",
    "meta.json",
];

#[test]
fn tiny_run_writes_the_documented_files_and_is_deterministic() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (d1, j1, d2, j2) = (t.s("d1"), t.s("j1.json"), t.s("d2"), t.s("j2.json"));
    assert_ok(&deepwarp(&args(&mesh, &d1, &j1)));
    assert_ok(&deepwarp(&args(&mesh, &d2, &j2)));

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&j1).unwrap()).unwrap();
    for key in [
        "poses",
        "pairs",
        "feature_names",
        "feature_min",
        "feature_max",
        "wall_seconds",
        "poses_per_second",
        "failed_registrations",
    ] {
        assert!(json.get(key).is_some(), "JSON lacks '{key}': {json}");
    }
    assert_eq!(json["poses"], 12);
    assert_eq!(json["failed_registrations"], 0);
    assert_eq!(json["feature_names"][0], "u_norm");
    assert_eq!(json["feature_names"].as_array().unwrap().len(), 8);
    assert_eq!(json["feature_names"][7], "hold");

    let mut total = 0;
    for split in ["train", "validation", "test"] {
        let (f, rows, cols) =
            read_f32_2d(&t.path("d1").join(format!("{split}_features.npy"))).unwrap();
        assert_eq!(cols, 8);
        assert_eq!(f.len(), rows * 8);
        let (y, trows, tcols) =
            read_f32_2d(&t.path("d1").join(format!("{split}_targets.npy"))).unwrap();
        assert_eq!((trows, tcols), (rows, 3));
        assert!(f.iter().chain(&y).all(|v| v.is_finite()));
        total += rows;
    }
    assert_eq!(json["pairs"], total);
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(t.path("d1").join("meta.json")).unwrap())
            .unwrap();
    assert_eq!(meta["material"], "neo-hookean");
    assert_eq!(meta["seed"], 7);
    assert_eq!(meta["poisson"], serde_json::json!([0.25, 0.4]));
    assert_eq!(meta["feature_names"], json["feature_names"]);

    // Same seed → byte-identical data files (meta.json differs only in nothing: compare too).
    for f in FILES {
        let a = std::fs::read(t.path("d1").join(f)).unwrap();
        let b = std::fs::read(t.path("d2").join(f)).unwrap();
        assert!(a == b, "{f} differs between two runs with the same seed");
    }
    // Nothing but the data set in the folder.
    assert_eq!(
        std::fs::read_dir(t.path("d1")).unwrap().count(),
        FILES.len()
    );
}

/// `--ramp warped` registers stiffness warping's equilibria instead of the linear responses:
/// the run says so in its JSON and meta.json, and its pairs are other ones.
#[test]
fn the_warped_ramp_is_recorded_and_gives_other_pairs() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (d1, j1, d2, j2) = (t.s("d1"), t.s("j1.json"), t.s("d2"), t.s("j2.json"));
    assert_ok(&deepwarp(&args(&mesh, &d1, &j1)));
    let mut warped = args(&mesh, &d2, &j2);
    warped.extend(["--ramp", "warped"]);
    assert_ok(&deepwarp(&warped));
    let read = |p: PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let (plain, json) = (read(t.path("j1.json")), read(t.path("j2.json")));
    assert_eq!(plain["unwarped_poses"], 0);
    let unwarped = json["unwarped_poses"].as_u64().unwrap();
    assert_eq!(
        json["poses"].as_u64().unwrap() + unwarped + json["skipped_poses"].as_u64().unwrap(),
        json["attempted_poses"].as_u64().unwrap() - json["failed_registrations"].as_u64().unwrap()
    );
    assert_eq!(read(t.path("d1").join("meta.json"))["ramp"], "linear");
    let meta = read(t.path("d2").join("meta.json"));
    assert_eq!(meta["ramp"], "warped");
    assert_eq!(meta["unwarped_poses"], unwarped);
    let a = std::fs::read(t.path("d1").join("train_features.npy")).unwrap();
    let b = std::fs::read(t.path("d2").join("train_features.npy")).unwrap();
    assert_ne!(a, b);
}

#[test]
fn bad_inputs_fail_with_one_line_and_write_nothing() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let out = t.s("out");
    let json = t.s("o.json");
    let outputs = [t.path("out"), t.path("o.json")];
    let outputs: Vec<&Path> = outputs.iter().map(PathBuf::as_path).collect();
    let run_with = |replace: &[(&str, &str)]| {
        let mut a = args(&mesh, &out, &json);
        for (flag, value) in replace {
            let i = a.iter().position(|x| x == flag).unwrap();
            a[i + 1] = value;
        }
        deepwarp(&a)
    };
    assert_fails(
        &run_with(&[("--material", "rubber")]),
        "unknown material",
        &outputs,
    );
    assert_fails(&run_with(&[("--poisson", "0.3,0.5")]), "Poisson", &outputs);
    assert_fails(
        &run_with(&[("--poisson", "0.3,x")]),
        "'x' is not a number",
        &outputs,
    );
    assert_fails(&run_with(&[("--young", "-1")]), "Young", &outputs);
    assert_fails(
        &run_with(&[("--fix", "x<=-5")]),
        "matches no node",
        &outputs,
    );
    assert_fails(&run_with(&[("--fix", "q<1")]), "q", &outputs);
    assert_fails(
        &run_with(&[("--poses", "0"), ("--circular", "0")]),
        "nothing to generate",
        &outputs,
    );
    assert_fails(&run_with(&[("--steps", "0")]), "--steps", &outputs);
    let mut a = args(&mesh, &out, &json);
    a.extend(["--ramp", "sideways"]);
    assert_fails(&deepwarp(&a), "--ramp", &outputs);
    for bad in ["0", "-1", "NaN"] {
        let mut a = args(&mesh, &out, &json);
        a.extend(["--max-branch-jump", bad]);
        assert_fails(&deepwarp(&a), "--max-branch-jump", &outputs);
    }
    assert_fails(
        &run_with(&[("--mesh", "/nonexistent/beam.msh")]),
        "beam.msh",
        &outputs,
    );
    let deep = t.s("no/such/dir/out");
    assert_fails(&run_with(&[("-o", &deep)]), "does not exist", &outputs);
    // An existing folder with foreign files is not replaced.
    std::fs::create_dir(t.path("mine")).unwrap();
    std::fs::write(t.path("mine").join("thesis.tex"), "x").unwrap();
    let mine = t.s("mine");
    assert_fails(&run_with(&[("-o", &mine)]), "thesis.tex", &outputs);
    assert!(t.path("mine").join("thesis.tex").exists());
    // No temporary folder was left anywhere.
    let names: Vec<String> = std::fs::read_dir(t.0.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains("tmp")), "{names:?}");
}
