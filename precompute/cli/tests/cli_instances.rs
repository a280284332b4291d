//! Many bodies and the step's tail: `deepwarp play --instances K` steps K states of one model
//! (instance 0 exactly as a single body would be), reporting the shared model bytes, the
//! per-instance state bytes and the step time per instance; `deepwarp bench` reports the
//! step's 99th percentile over `--tail-steps` steps. Times are checked for consistency only,
//! never against a speed.

mod common;

use common::*;

use serde_json::Value;
use std::path::Path;

/// The small beam built into `a.dwa` (12 modes, no network, every node output); returns the
/// asset and the build JSON.
fn asset(t: &Tmp) -> (String, Value) {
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
    let (a, j) = (t.s("a.dwa"), t.s("a.json"));
    assert_ok(&deepwarp(&[
        "build",
        "--mesh",
        &mesh,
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
        &a,
        "--json",
        &j,
    ]));
    (a, json(Path::new(&j)))
}

fn play(t: &Tmp, asset: &str, instances: &str) -> Value {
    let j = t.s(&format!("play{instances}.json"));
    assert_ok(&deepwarp(&[
        "play",
        "--asset",
        asset,
        "--load",
        "gravity:0,-9.81,0",
        "--load",
        "nodes:x>=0.999:0,-1,0",
        "--dt",
        "0.01",
        "--steps",
        "30",
        "--probe",
        "x>=0.999",
        "--instances",
        instances,
        "--json",
        &j,
    ]));
    json(Path::new(&j))
}

fn f(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number in {v}"))
}

#[test]
fn many_instances_share_one_model_and_instance_zero_is_the_single_body() {
    let t = Tmp::new();
    let (a, build) = asset(&t);
    let one = play(&t, &a, "1");
    let many = play(&t, &a, "7");
    let file_len = std::fs::metadata(&a).unwrap().len();
    for (v, k) in [(&one, 1u64), (&many, 7)] {
        assert_eq!(v["instances"], k);
        assert_eq!(v["model_bytes"].as_u64().unwrap(), file_len);
        assert_eq!(v["state_bytes_per_instance"], build["state_bytes"]);
        let per = f(v, "step_us_per_instance");
        assert!(per > 0.0 && per.is_finite());
        assert!((per * 1e3 - f(v, "ns_per_step_median")).abs() <= 1e-9 * per * 1e3);
        // The median of frame / K is the median frame over K.
        let frame = f(v, "frame_us_median");
        assert!(
            (frame - k as f64 * per).abs() <= 1e-9 * frame,
            "{frame} against {k} × {per}"
        );
        assert_eq!(v["nan_count"], 0);
    }
    // Instance 0 carries the loads as given: its probe trajectory is the single body's.
    assert_eq!(one["probe_trajectory"], many["probe_trajectory"]);
    assert_eq!(many["probe_trajectory"].as_array().unwrap().len(), 30);
    // The others are loaded less (a linear asset: u scales with the load), so the largest
    // displacement over all of them is instance 0's.
    assert_eq!(one["max_displacement"], many["max_displacement"]);
    assert!(f(&one, "max_displacement") > 0.0);
}

#[test]
fn zero_instances_are_refused() {
    let t = Tmp::new();
    let (a, _) = asset(&t);
    let j = t.path("p.json");
    let out = deepwarp(&[
        "play",
        "--asset",
        &a,
        "--load",
        "gravity:0,-9.81,0",
        "--dt",
        "0.01",
        "--steps",
        "3",
        "--instances",
        "0",
        "--json",
        j.to_str().unwrap(),
    ]);
    assert_fails(&out, "--instances must be at least 1", &[&j]);
}

#[test]
fn bench_reports_the_tail_of_the_step_time() {
    let t = Tmp::new();
    let (a, _) = asset(&t);
    let j = t.s("bench.json");
    assert_ok(&deepwarp(&[
        "bench",
        "--asset",
        &a,
        "--steps",
        "20",
        "--tail-steps",
        "500",
        "--json",
        &j,
    ]));
    let v = json(Path::new(&j));
    assert_eq!(v["tail_steps"], 500);
    let (median, p99) = (f(&v, "step_median_us"), f(&v, "step_p99_us"));
    assert!(median > 0.0 && p99 >= median, "median {median}, p99 {p99}");
    let ratio = f(&v, "p99_over_median");
    assert!((ratio - p99 / median).abs() <= 1e-12 * ratio && ratio >= 1.0);
    // The thread's CPU clock (Linux has one): the same consistency.
    if cfg!(unix) {
        let (median, p99) = (f(&v, "step_cpu_median_us"), f(&v, "step_cpu_p99_us"));
        assert!(
            median > 0.0 && p99 >= median,
            "CPU median {median}, p99 {p99}"
        );
        assert!((f(&v, "p99_over_median_cpu") - p99 / median).abs() <= 1e-12 * p99 / median);
    }
    // The old fields stay.
    for key in [
        "runtime_ns_median",
        "speedup_vs_full_space",
        "step_us",
        "model_bytes",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let bad = t.path("bad.json");
    let out = deepwarp(&[
        "bench",
        "--asset",
        &a,
        "--tail-steps",
        "10",
        "--json",
        bad.to_str().unwrap(),
    ]);
    assert_fails(&out, "--tail-steps must be at least 100", &[&bad]);
}
