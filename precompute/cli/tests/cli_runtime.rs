//! The runtime commands as a user meets them: `deepwarp modes`, `build`, `play` (which runs
//! the runtime crate) and `bench`. The documented JSON fields exist and make sense; every bad
//! input — a corrupted asset, a probe with no output node, dt ≤ 0, zero or too many modes, no
//! anchor — exits non-zero with one line naming the problem and writes no output file.

mod common;

use common::*;

use std::path::Path;
use std::process::Output;

/// A 1 × 0.2 × 0.2 beam with 10 × 2 × 2 cells (99 nodes; clamped at x = 0: 90 free nodes, 270
/// free DOFs).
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

/// `deepwarp build` arguments for the small beam with `modes` modes into `asset`.
fn build_args<'a>(mesh: &'a str, modes: &'a str, asset: &'a str) -> Vec<&'a str> {
    vec![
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
        modes,
        "--rayleigh",
        "0.5,1e-3",
        "-o",
        asset,
    ]
}

/// Builds an asset with `extra` flags, returns its path and the build JSON.
fn build(t: &Tmp, mesh: &str, name: &str, extra: &[&str]) -> (String, serde_json::Value) {
    let asset = t.s(&format!("{name}.dwa"));
    let j = t.s(&format!("{name}.build.json"));
    let mut args = build_args(mesh, "12", &asset);
    args.extend(["--json", &j]);
    args.extend(extra);
    assert_ok(&deepwarp(&args));
    (asset, json(Path::new(&j)))
}

fn play_args<'a>(asset: &'a str, json: &'a str) -> Vec<&'a str> {
    vec![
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
        "25",
        "--probe",
        "x>=0.999",
        "--json",
        json,
    ]
}

/// Without `--modes`, `build` keeps its documented default r (20); `--modes` overrides it.
#[test]
fn build_needs_no_modes() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (asset, j) = (t.s("default.dwa"), t.s("default.json"));
    let mut args = build_args(&mesh, "1", &asset);
    let at = args.iter().position(|a| *a == "--modes").unwrap();
    args.drain(at..at + 2);
    args.extend(["--json", &j]);
    assert_ok(&deepwarp(&args));
    assert_eq!(json(Path::new(&j))["modes"], 20);
    let (_, v) = build(&t, &mesh, "twelve", &[]);
    assert_eq!(v["modes"], 12);
}

#[test]
fn modes_reports_ascending_frequencies_and_small_residuals() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let j = t.path("modes.json");
    let vtu = t.path("modes.vtu");
    assert_ok(&deepwarp(&[
        "modes",
        "--mesh",
        &mesh,
        "--young",
        "1e5",
        "--poisson",
        "0.3",
        "--fix",
        "x<=0.001",
        "--count",
        "8",
        "--json",
        j.to_str().unwrap(),
        "--out",
        vtu.to_str().unwrap(),
    ]));
    let v = json(&j);
    for key in [
        "frequencies_hz",
        "max_residual",
        "orthonormality_error",
        "wall_seconds",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let f: Vec<f64> = v["frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(f.len(), 8);
    assert!(f[0] > 0.0);
    assert!(f.windows(2).all(|w| w[0] <= w[1]), "ascending: {f:?}");
    assert!(v["max_residual"].as_f64().unwrap() < 1e-8);
    assert!(v["orthonormality_error"].as_f64().unwrap() < 1e-8);
    assert!(v["wall_seconds"].as_f64().unwrap() > 0.0);
    assert_eq!(v["free_dofs"], 270);
    assert!(vtu.exists());
}

#[test]
fn build_then_play_round_trips_through_the_runtime() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (asset, b) = build(&t, &mesh, "all", &[]);
    for key in [
        "bytes",
        "runtime_bytes",
        "modes",
        "output_nodes",
        "stored_nodes",
    ] {
        assert!(b[key].as_u64().unwrap() > 0, "{key}: {}", b[key]);
    }
    assert_eq!(b["modes"], 12);
    assert_eq!(b["output_nodes"], 99);
    assert_eq!(b["stored_nodes"], 99);
    assert_eq!(
        b["bytes"].as_u64().unwrap(),
        std::fs::metadata(&asset).unwrap().len()
    );

    let j = t.path("play.json");
    let frames = t.path("frames");
    let mut args = play_args(&asset, j.to_str().unwrap());
    args.extend(["--out", frames.to_str().unwrap()]);
    assert_ok(&deepwarp(&args));
    let v = json(&j);
    for key in [
        "probe_trajectory",
        "max_displacement",
        "nan_count",
        "ns_per_step_median",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["nan_count"], 0);
    let traj = v["probe_trajectory"].as_array().unwrap();
    assert_eq!(traj.len(), 25);
    for (k, row) in traj.iter().enumerate() {
        let row = row.as_array().unwrap();
        assert_eq!(row.len(), 4);
        // t after the step, as `solve --dynamic` reports it.
        assert!((row[0].as_f64().unwrap() - 0.01 * (k + 1) as f64).abs() < 1e-12);
    }
    // The tip falls under gravity plus a downward force.
    let y_end = traj[24][2].as_f64().unwrap();
    assert!(y_end < 0.0, "tip y after 25 steps: {y_end}");
    let max = v["max_displacement"].as_f64().unwrap();
    assert!(max >= y_end.abs() && max.is_finite());
    assert!(v["ns_per_step_median"].as_f64().unwrap() > 0.0);
    assert_eq!(std::fs::read_dir(&frames).unwrap().count(), 25);
}

#[test]
fn surface_output_stores_fewer_nodes_than_all() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (_, all) = build(&t, &mesh, "all", &["--output-nodes", "all"]);
    let (surface, s) = build(&t, &mesh, "surface", &["--output-nodes", "surface"]);
    // 10 × 2 × 2 cells: 11 × 3 × 3 grid; the 9 centre-line nodes off the end faces are
    // interior.
    assert_eq!(s["output_nodes"], 99 - 9);
    assert!(s["stored_nodes"].as_u64().unwrap() < all["stored_nodes"].as_u64().unwrap());
    assert!(s["bytes"].as_u64().unwrap() < all["bytes"].as_u64().unwrap());
    let j = t.path("play.json");
    assert_ok(&deepwarp(&play_args(&surface, j.to_str().unwrap())));
    assert_eq!(json(&j)["nan_count"], 0);
}

/// Regression: `deepwarp build --warping` failed with "asset does not fit in the asset format
/// (u32)" whenever the precompute crate was built on its own. It linked the runtime without its
/// `warping` feature (the feature was only switched on by the `tests` crate, through feature
/// unification), so the runtime refused its own asset, and `ModalAsset::runtime_storage` mapped
/// every refusal to `TooLarge`. Fixed by enabling `warping` in precompute's runtime dependency
/// and reporting the refusal as `AssetError::Rejected`.
#[test]
fn build_with_warping_then_play_works() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (asset, b) = build(
        &t,
        &mesh,
        "warp",
        &["--warping", "--output-nodes", "surface"],
    );
    assert_eq!(b["warping"], true);
    // Surface nodes plus the interior stencil neighbours they need: here every node.
    assert!(b["stored_nodes"].as_u64().unwrap() >= b["output_nodes"].as_u64().unwrap());
    let j = t.path("play.json");
    assert_ok(&deepwarp(&play_args(&asset, j.to_str().unwrap())));
    let v = json(&j);
    assert_eq!(v["warping"], true);
    assert_eq!(v["nan_count"], 0);
    assert_eq!(v["probe_trajectory"].as_array().unwrap().len(), 25);
    assert!(v["probe_trajectory"][24][2].as_f64().unwrap() < 0.0);
}

/// The tip's y displacement over 200 steps of 0.01 s under gravity 10 m/s² along −y from
/// rest (`play` of `asset`, JSON in the temporary `name`); no NaN.
fn tip_under_a_large_load(t: &Tmp, asset: &str, name: &str) -> Vec<f64> {
    let j = t.s(name);
    assert_ok(&deepwarp(&[
        "play",
        "--asset",
        asset,
        "--load",
        "gravity:0,-10,0",
        "--dt",
        "0.01",
        "--steps",
        "200",
        "--probe",
        "x>=0.999",
        "--json",
        &j,
    ]));
    let v = json(Path::new(&j));
    assert_eq!(v["nan_count"], 0);
    let p = v["probe_trajectory"].as_array().unwrap();
    p.iter().map(|x| x[2].as_f64().unwrap()).collect()
}

/// `build` of the small beam with `extra` fails with `needle` and writes nothing. A
/// `--rayleigh` or `--material` in `extra` replaces the default arguments' value.
fn build_fails(t: &Tmp, mesh: &str, extra: &[&str], needle: &str) {
    let out_path = t.path("bad.dwa");
    let o = out_path.to_str().unwrap().to_string();
    let mut args = build_args(mesh, "12", &o);
    let mut rest = extra.iter().copied();
    while let Some(a) = rest.next() {
        match args.iter().position(|x| *x == a) {
            Some(at) if a == "--rayleigh" || a == "--material" => {
                args[at + 1] = rest.next().unwrap();
            }
            _ => args.push(a),
        }
    }
    assert_fails(&deepwarp(&args), needle, &[&out_path]);
}

/// `build --deformation-damping`: per-mode coefficients in the JSON, the measured modes with
/// a positive gain (a bending Neo-Hookean beam damps more as it deforms), the rest without; the
/// asset plays, and under a suddenly applied large load it rings less about its equilibrium
/// than the plain asset does.
/// Inputs it cannot use fail cleanly without output.
#[test]
fn build_with_deformation_damping_then_play_works() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (plain, _) = build(&t, &mesh, "plain", &["--warping", "--no-corrections"]);
    let (asset, b) = build(
        &t,
        &mesh,
        "deformed",
        &[
            "--warping",
            "--no-corrections",
            "--deformation-damping",
            "2",
        ],
    );
    let c = b["deformation_damping"].as_array().unwrap();
    assert_eq!(c.len(), 12);
    for (j, m) in c.iter().enumerate() {
        let (iota, gain) = (m[0].as_f64().unwrap(), m[1].as_f64().unwrap());
        assert!(iota > 0.0, "mode {j}: {m:?}");
        // Measured modes gain damping with the deformation; the others add none.
        assert_eq!(gain > 0.0, j < 2, "mode {j}: {m:?}");
    }
    // A large load from rest: how far the tip still swings about its last position late on.
    let swing = |asset: &str, name: &str| {
        let y = tip_under_a_large_load(&t, asset, name);
        (100..200)
            .map(|k| (y[k] - y[199]).abs())
            .fold(0.0, f64::max)
    };
    let (a, b) = (swing(&plain, "plain.json"), swing(&asset, "deformed.json"));
    // Measured: 0.75 against 1.30.
    assert!(
        b < 0.8 * a,
        "late swing {b} with deformation damping, {a} without"
    );
    for (extra, needle) in [
        (&["--deformation-damping", "0"][..], "at least 1 mode"),
        (
            &["--deformation-damping", "2", "--rayleigh", "0.5,0"],
            "B > 0",
        ),
        (
            &["--deformation-damping", "2", "--material", "linear"],
            "nonlinear --material",
        ),
    ] {
        build_fails(&t, &mesh, extra, needle);
    }
}

/// `build --period-correction`: per-mode coefficients and the measured stiffnesses in the
/// JSON (warping stiffens more than the Neo-Hookean truth at the largest amplitude, so the
/// measured modes get a positive gain, the rest none); the asset plays, and under a suddenly
/// applied large load the tip takes longer to reach its first turning point than on the plain
/// asset (the period about the loaded equilibrium is longer). Inputs it cannot use fail
/// cleanly without output.
#[test]
fn build_with_period_correction_then_play_works() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (plain, _) = build(&t, &mesh, "plain", &["--warping", "--no-corrections"]);
    let (asset, b) = build(
        &t,
        &mesh,
        "corrected",
        &["--warping", "--no-corrections", "--period-correction", "2"],
    );
    let c = b["period_correction"].as_array().unwrap();
    assert_eq!(c.len(), 12);
    for (j, m) in c.iter().enumerate() {
        let (iota, gain) = (m[0].as_f64().unwrap(), m[1].as_f64().unwrap());
        assert!(iota > 0.0, "mode {j}: {m:?}");
        assert_eq!(gain > 0.0, j < 2, "mode {j}: {m:?}");
    }
    let measured = b["period_correction_stiffness"].as_array().unwrap();
    assert_eq!(measured.len(), 2);
    for m in measured {
        let last = m.as_array().unwrap().last().unwrap();
        let (t, w) = (last[1].as_f64().unwrap(), last[2].as_f64().unwrap());
        assert!(w > t && t > 1.0, "{m:?}");
    }
    let first_turn = |asset: &str, name: &str| {
        let y = tip_under_a_large_load(&t, asset, name);
        (1..199)
            .find(|&k| y[k] < y[k - 1] && y[k] <= y[k + 1])
            .unwrap()
    };
    let (a, b) = (
        first_turn(&plain, "plain.json"),
        first_turn(&asset, "corrected.json"),
    );
    // Measured: step 77 against 68.
    assert!(
        b > a && b < 2 * a,
        "first turn at step {b} corrected, {a} plain"
    );
    for (extra, needle) in [
        (
            &["--warping", "--period-correction", "0"][..],
            "at least 1 mode",
        ),
        (&["--period-correction", "2"], "add --warping"),
        (
            &[
                "--warping",
                "--period-correction",
                "2",
                "--material",
                "linear",
            ],
            "nonlinear --material",
        ),
    ] {
        build_fails(&t, &mesh, extra, needle);
    }
}

/// `build --whirl-correction`: per-mode coefficients (the measured plane's modes gain, the
/// rest stay out of it), the beam's axis and the measured shares (falling with the amplitude)
/// in the JSON; the asset plays, and under a fixed-direction load (a swing in about one plane)
/// its tip stays within 1 % of the plain asset's. Inputs it cannot use fail cleanly without
/// output.
#[test]
fn build_with_whirl_correction_then_play_works() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (plain, _) = build(&t, &mesh, "plain", &["--warping", "--no-corrections"]);
    let (asset, b) = build(
        &t,
        &mesh,
        "whirl",
        &["--warping", "--no-corrections", "--whirl-correction", "2"],
    );
    let c = b["whirl_correction"].as_array().unwrap();
    assert_eq!(c.len(), 12);
    for (j, m) in c.iter().enumerate() {
        let (iota, gain) = (m[0].as_f64().unwrap(), m[1].as_f64().unwrap());
        assert_eq!((iota > 0.0, gain > 0.0), (j < 2, j < 2), "mode {j}: {m:?}");
    }
    let axis: Vec<f64> = b["whirl_axis"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        (axis[0] - 1.0).abs() < 1e-9 && axis[1].abs() < 1e-9,
        "{axis:?}"
    );
    let shares = b["whirl_share"].as_array().unwrap();
    assert_eq!(shares.len(), 2);
    for m in shares {
        let m = m.as_array().unwrap();
        let share = |p: &serde_json::Value| p[1].as_f64().unwrap();
        assert!(m.len() >= 4 && (share(&m[0]) - 1.0).abs() < 0.01, "{m:?}");
        assert!(share(m.last().unwrap()) < 0.9, "{m:?}");
    }
    let (a, b) = (
        tip_under_a_large_load(&t, &plain, "plain.json"),
        tip_under_a_large_load(&t, &asset, "whirl.json"),
    );
    let scale = a.iter().fold(0.0f64, |m, y| m.max(y.abs()));
    let apart = a
        .iter()
        .zip(&b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    // Measured: 0.24 % apart; a fixed load turns q only as far as it drives both modes.
    assert!(scale > 0.1 && apart < 1e-2 * scale, "{apart} of {scale}");
    for (extra, needle) in [
        (
            &["--warping", "--whirl-correction", "1"][..],
            "at least 2 modes",
        ),
        (&["--whirl-correction", "2"], "add --warping"),
        (
            &[
                "--warping",
                "--whirl-correction",
                "2",
                "--material",
                "linear",
            ],
            "nonlinear --material",
        ),
    ] {
        build_fails(&t, &mesh, extra, needle);
    }
}

#[test]
fn bench_reports_positive_timings_and_ratios() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (asset, _) = build(&t, &mesh, "all", &[]);
    let j = t.path("bench.json");
    assert_ok(&deepwarp(&[
        "bench",
        "--asset",
        &asset,
        "--steps",
        "50",
        "--json",
        j.to_str().unwrap(),
    ]));
    let v = json(&j);
    for key in [
        "runtime_ns_median",
        "runtime_ns_p10",
        "runtime_ns_p90",
        "runtime_forces_ns_median",
        "full_space_ns_median",
        "speedup_vs_full_space",
        "bytes_touched",
        "copy_bandwidth_bytes_per_s",
        "bandwidth_bound_ns",
        "ratio_to_bandwidth_bound",
    ] {
        let x = v[key]
            .as_f64()
            .unwrap_or_else(|| panic!("missing {key}: {v}"));
        assert!(x > 0.0 && x.is_finite(), "{key} = {x}");
    }
    assert!(v["runtime_ns_p10"].as_f64() <= v["runtime_ns_median"].as_f64());
    assert!(v["runtime_ns_median"].as_f64() <= v["runtime_ns_p90"].as_f64());
    assert_eq!(v["modes"], 12);
    assert_eq!(v["free_dofs"], 270);
}

#[test]
fn corrupted_assets_are_refused_by_play_and_bench() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (asset, _) = build(&t, &mesh, "all", &[]);
    let good = std::fs::read(&asset).unwrap();
    let j = t.path("out.json");
    let js = j.to_str().unwrap();
    let mut flipped = good.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 0x10;
    let mut header_flip = good.clone();
    header_flip[2] ^= 0x01;
    let cases: [(&str, Vec<u8>); 5] = [
        ("flipped.dwa", flipped),
        ("magic.dwa", header_flip),
        ("truncated.dwa", good[..good.len() - 7].to_vec()),
        ("stub.dwa", good[..5].to_vec()),
        ("trailing.dwa", [good.as_slice(), &[0u8]].concat()),
    ];
    for (name, bytes) in &cases {
        let p = t.s(name);
        std::fs::write(&p, bytes).unwrap();
        assert_fails(&deepwarp(&play_args(&p, js)), "invalid asset", &[&j]);
        assert_fails(
            &deepwarp(&["bench", "--asset", &p, "--steps", "20", "--json", js]),
            "invalid asset",
            &[&j],
        );
    }
    let missing = t.s("missing.dwa");
    assert_fails(&deepwarp(&play_args(&missing, js)), "missing.dwa", &[&j]);
}

#[test]
fn bad_play_inputs_fail_cleanly() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (asset, _) = build(&t, &mesh, "all", &[]);
    let j = t.path("out.json");
    let js = j.to_str().unwrap();
    let with = |flag: &str, value: &str| -> Output {
        let mut a: Vec<String> = play_args(&asset, js)
            .into_iter()
            .map(String::from)
            .collect();
        let i = a.iter().position(|x| x == flag).unwrap();
        a[i + 1] = value.to_string();
        let refs: Vec<&str> = a.iter().map(String::as_str).collect();
        deepwarp(&refs)
    };
    assert_fails(&with("--probe", "x>=5"), "matches no output node", &[&j]);
    assert_fails(&with("--dt", "0"), "--dt", &[&j]);
    assert_fails(&with("--dt", "-0.01"), "--dt", &[&j]);
    assert_fails(&with("--dt", "NaN"), "--dt", &[&j]);
    assert_fails(&with("--steps", "0"), "--steps", &[&j]);
    assert_fails(&with("--load", "nodes:x>7:0,1,0"), "matches no node", &[&j]);
    assert_fails(&with("--load", "gravity:0,NaN,0"), "not finite", &[&j]);
    // A probe on a node that a surface asset does not output (the interior centre line).
    let (surface, _) = build(&t, &mesh, "surface", &["--output-nodes", "surface"]);
    let mut a = play_args(&surface, js);
    let i = a.iter().position(|x| *x == "--probe").unwrap();
    a[i + 1] = "x>=0.05&x<=0.95&y>=0.09&y<=0.11&z>=0.09&z<=0.11";
    assert_fails(&deepwarp(&a), "matches no output node", &[&j]);
    // bench: dt ≤ 0.
    assert_fails(
        &deepwarp(&["bench", "--asset", &asset, "--dt", "0", "--json", js]),
        "--dt",
        &[&j],
    );
}

#[test]
fn bad_modal_inputs_fail_cleanly() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let asset = t.path("a.dwa");
    let j = t.path("out.json");
    let (a_s, js) = (asset.to_str().unwrap(), j.to_str().unwrap());
    let build_with = |modes: &str, edit: &dyn Fn(&mut Vec<&str>)| -> Output {
        let mut a = build_args(&mesh, modes, a_s);
        let i = a.iter().position(|x| *x == "--rayleigh").unwrap();
        a.drain(i..i + 2);
        a.extend(["--json", js]);
        edit(&mut a);
        deepwarp(&a)
    };
    let keep = |_: &mut Vec<&str>| {};
    assert_fails(&build_with("0", &keep), "--modes", &[&asset, &j]);
    assert_fails(&build_with("271", &keep), "271", &[&asset, &j]);
    let no_fix = |a: &mut Vec<&str>| {
        let i = a.iter().position(|x| *x == "--fix").unwrap();
        a.drain(i..i + 2);
    };
    assert_fails(&build_with("4", &no_fix), "no anchored node", &[&asset, &j]);
    assert_fails(
        &build_with("4", &|a: &mut Vec<&str>| a.extend(["--rayleigh", "-1,0"])),
        "--rayleigh",
        &[&asset, &j],
    );
    assert_fails(
        &build_with("4", &|a: &mut Vec<&str>| a.extend(["--rayleigh", "1"])),
        "--rayleigh",
        &[&asset, &j],
    );

    let modes = |count: &str, fix: bool| -> Output {
        let mut a = vec![
            "modes",
            "--mesh",
            &mesh,
            "--young",
            "1e5",
            "--poisson",
            "0.3",
            "--count",
            count,
            "--json",
            js,
        ];
        if fix {
            a.extend(["--fix", "x<=0.001"]);
        }
        deepwarp(&a)
    };
    assert_fails(&modes("0", true), "--count", &[&j]);
    assert_fails(&modes("271", true), "271", &[&j]);
    assert_fails(&modes("4", false), "no anchored node", &[&j]);
}

/// A network trained on one anchor group (the shipped tiny one: hold range [0, 0]) on a body
/// clamped at both ends: `build` warns once on stderr and still writes the asset, with the
/// hold section (a two-group body); on the cantilever it says nothing.
#[test]
fn a_one_group_network_on_a_two_group_body_is_warned_about() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let net = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/nets/tiny-neo-hookean.dwn")
        .to_string_lossy()
        .into_owned();
    let (one, two) = (t.s("one.dwa"), t.s("two.dwa"));
    let mut args = build_args(&mesh, "6", &one);
    args.extend(["--net", &net]);
    let out = deepwarp(&args);
    assert_ok(&out);
    assert!(
        !String::from_utf8_lossy(&out.stderr).contains("anchor groups"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut args = build_args(&mesh, "6", &two);
    args.extend(["--net", &net, "--fix", "x>=0.999"]);
    let out = deepwarp(&args);
    assert_ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    let warnings: Vec<&str> = err.lines().filter(|l| l.starts_with("warning:")).collect();
    assert_eq!(warnings.len(), 1, "{err}");
    assert!(warnings[0].contains("several anchor groups"), "{err}");
    // The two-group asset carries the hold (4 bytes per stored node, padded), the other not.
    let (a, b) = (
        std::fs::metadata(&one).unwrap(),
        std::fs::metadata(&two).unwrap(),
    );
    assert!(b.len() > a.len(), "{} vs {}", b.len(), a.len());
}
