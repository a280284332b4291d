//! Golden end-to-end test of `deepwarp eval`: the shipped golden scene
//! (`fixtures/scenes/golden-beam.toml`: a 117-node Neo-Hookean cantilever, 120 steps, r = 6,
//! the tiny shipped network `fixtures/nets/tiny-neo-hookean.dwn`), run with
//! `--calibrate-damping --damping-scale 1.5`, must reproduce every error figure of the
//! committed `fixtures/golden/eval-golden.json` to 1e-12 relative.
//!
//! What it catches: any change of the numbers an evaluation reports — the nonlinear truth
//! (Newton, Newmark, the material), full linear Newmark, the eigensolve and asset export, the
//! runtime's modal step, stiffness warping and network in f32/i16/i8, both geometric-warp
//! baselines, the trajectory and probe scoring, the log decrement and the damping
//! calibration — and any method appearing, disappearing or being renamed. Timings are not
//! compared. Regenerate the fixture only for an intended change of the numbers, saying why,
//! with `bash tools/golden.sh`.

mod common;

use common::*;
use serde_json::Value;
use std::path::PathBuf;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn run_golden(t: &Tmp, name: &str) -> Value {
    let json = t.path(name);
    let scene = repo().join("fixtures/scenes/golden-beam.toml");
    assert_ok(&deepwarp(&[
        "eval",
        "--scene",
        scene.to_str().unwrap(),
        "--calibrate-damping",
        "--damping-scale",
        "1.5",
        "--json",
        json.to_str().unwrap(),
    ]));
    common::json(&json)
}

/// `a` and `b` agree to `tol` relative (both null, or equal integers, or close numbers).
fn close(a: &Value, b: &Value, tol: f64) -> bool {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => x == y || (x - y).abs() <= tol * x.abs().max(y.abs()),
        _ => a == b,
    }
}

#[test]
fn eval_reproduces_the_committed_golden_figures() {
    let t = Tmp::new();
    let got = run_golden(&t, "e.json");
    let text = std::fs::read_to_string(repo().join("fixtures/golden/eval-golden.json")).unwrap();
    let want: Value = serde_json::from_str(&text).unwrap();
    for key in [
        "name",
        "material",
        "dt",
        "steps",
        "steps_done",
        "nodes",
        "tets",
        "output_nodes",
        "truth_converged",
        "truth_newton_iterations",
    ] {
        assert_eq!(got[key], want[key], "{key}");
    }
    let (got_m, want_m) = (
        got["methods"].as_array().unwrap(),
        want["methods"].as_array().unwrap(),
    );
    let id = |m: &Value| (m["name"].clone(), m["modes"].clone(), m["quant"].clone());
    assert_eq!(
        got_m.iter().map(id).collect::<Vec<_>>(),
        want_m.iter().map(id).collect::<Vec<_>>(),
        "the methods, in order"
    );
    for (g, w) in got_m.iter().zip(want_m) {
        for key in [
            "relative_error",
            "max_node_error",
            "probe_error",
            "probe_log_decrement",
            "damping_scale",
            "non_finite",
        ] {
            assert!(
                close(&g[key], &w[key], 1e-12),
                "{} r={} {}: {key} = {} (golden {})",
                g["name"],
                g["modes"],
                g["quant"],
                g[key],
                w[key]
            );
        }
    }
    // The scene is one where the claim holds: DeepWarp beats linear modal and both baselines.
    let err = |name: &str| {
        got_m
            .iter()
            .find(|m| {
                m["name"] == name && m["modes"] == 6 && m["quant"] != "i16" && m["quant"] != "i8"
            })
            .unwrap()["relative_error"]
            .as_f64()
            .unwrap()
    };
    for other in ["linear_modal", "modal_warping", "rotation_strain"] {
        assert!(err("deepwarp") < err(other), "deepwarp vs {other}");
    }
}

#[test]
fn eval_is_deterministic_across_runs() {
    let t = Tmp::new();
    let (a, b) = (run_golden(&t, "a.json"), run_golden(&t, "b.json"));
    for (x, y) in a["methods"]
        .as_array()
        .unwrap()
        .iter()
        .zip(b["methods"].as_array().unwrap())
    {
        for key in [
            "relative_error",
            "max_node_error",
            "probe_error",
            "probe_log_decrement",
        ] {
            assert_eq!(x[key], y[key], "{} {key}", x["name"]);
        }
    }
}
