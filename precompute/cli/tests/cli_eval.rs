//! `deepwarp eval` as a user runs it: a tiny scene produces every method with the contract
//! fields; with a linear material the truth is linear and `linear` matches it to round-off; with
//! a network the DeepWarp f32/i16/i8 entries appear and beat linear modal; bad scenes fail
//! cleanly.

mod common;

use common::*;

use std::path::{Path, PathBuf};

fn scene(t: &Tmp, mesh: &str, material: &str, net: Option<&str>, extra: &str) -> String {
    let net_line = net.map_or_else(String::new, |n| format!("net = \"{n}\"\n"));
    let text = format!(
        "mesh = \"{mesh}\"\nmaterial = \"{material}\"\nyoung = 1.0e5\npoisson = 0.3\n\
         fix = [\"x<=0.001\"]\nrayleigh = [0.1, 0.001]\ndt = 0.5\nsteps = 6\n\
         probe = \"x>=5.999\"\nmodes = [4, 8]\n{net_line}{extra}\
         [[load]]\nkind = \"gravity\"\nvector = [0.0, -0.3, 0.0]\ntime = \"step-off\"\nuntil = 1.5\n"
    );
    let p = t.s("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn method<'a>(v: &'a serde_json::Value, name: &str, modes: Option<u64>) -> &'a serde_json::Value {
    v["methods"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| {
            m["name"] == name
                && m["modes"].as_u64() == modes
                && m["quant"] != "i16"
                && m["quant"] != "i8"
        })
        .unwrap_or_else(|| panic!("no method {name} {modes:?}"))
}

/// The relative error of method `name` (f32 weights where it has any) at r = 8.
fn error_at_8(v: &serde_json::Value, name: &str) -> f64 {
    method(v, name, Some(8))["relative_error"].as_f64().unwrap()
}

/// The small beam's Neo-Hookean scene with the tiny shipped network, its text edited by
/// `edits` (pattern, replacement), evaluated with `flags`: the scene's path and the JSON.
fn tiny_net_eval(t: &Tmp, edits: &[(&str, &str)], flags: &[&str]) -> (String, serde_json::Value) {
    let mesh = small_beam(t);
    let net =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/nets/tiny-neo-hookean.dwn");
    let s = scene(t, &mesh, "neo-hookean", Some(net.to_str().unwrap()), "");
    let mut text = std::fs::read_to_string(&s).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "the scene has no '{from}'");
        text = text.replace(from, to);
    }
    std::fs::write(&s, text).unwrap();
    let json = t.path("e.json");
    let mut args = vec!["eval", "--scene", &s, "--json", json.to_str().unwrap()];
    args.extend_from_slice(flags);
    assert_ok(&deepwarp(&args));
    (s.clone(), common::json(&json))
}

#[test]
fn linear_scene_has_every_method_and_linear_matches_a_linear_truth() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let s = scene(&t, &mesh, "linear", None, "");
    let (json, report) = (t.path("e.json"), t.path("report"));
    let out = deepwarp(&[
        "eval",
        "--scene",
        &s,
        "--json",
        json.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
        "--frames",
        "3",
    ]);
    assert_ok(&out);
    // The terminal gets a table and the report's path; the JSON goes to the file only.
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.starts_with("method"), "{stdout}");
    assert!(!stdout.contains('{'), "{stdout}");
    assert!(stdout.contains("linear_modal") && stdout.contains("report.md"));
    let v = common::json(&json);
    assert_eq!(v["truth_converged"], true);
    let names: Vec<(String, Option<u64>)> = v["methods"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| (m["name"].as_str().unwrap().to_string(), m["modes"].as_u64()))
        .collect();
    for (n, r) in [
        ("truth", None),
        ("linear", None),
        ("modal_warping", None),
        ("rotation_strain", None),
        ("linear_modal", Some(4)),
        ("modal_warping", Some(4)),
        ("rotation_strain", Some(4)),
        ("warped_linear", Some(4)),
        ("linear_modal", Some(8)),
    ] {
        assert!(names.contains(&(n.to_string(), r)), "missing {n} {r:?}");
    }
    for m in v["methods"].as_array().unwrap() {
        for key in [
            "relative_error",
            "max_node_error",
            "probe_error",
            "ms_per_step",
            "speedup_vs_truth",
        ] {
            let x = m[key].as_f64().unwrap_or(f64::NAN);
            assert!(
                x.is_finite() && x >= 0.0,
                "{}: {key} = {}",
                m["name"],
                m[key]
            );
        }
        assert!(m.get("quant").is_some() && m.get("modes").is_some());
    }
    // The truth is linear Newmark solved by Newton: `linear` is the same trajectory.
    let lin = method(&v, "linear", None)["relative_error"]
        .as_f64()
        .unwrap();
    assert!(lin < 1e-8, "linear vs a linear truth: {lin:e}");
    assert_eq!(method(&v, "truth", None)["relative_error"], 0.0);
    // Fewer modes cannot be closer to the full linear truth than more modes, by much.
    let r4 = method(&v, "linear_modal", Some(4))["relative_error"]
        .as_f64()
        .unwrap();
    let r8 = method(&v, "linear_modal", Some(8))["relative_error"]
        .as_f64()
        .unwrap();
    assert!(r8 <= r4 * 1.01 && r4 > 0.0, "r=4 {r4}, r=8 {r8}");
    for f in [
        "report.md",
        "error_vs_time.svg",
        "trajectory.svg",
        "frames/step_00003.vtu",
        "frames/step_00006.vtu",
    ] {
        assert!(report.join(f).is_file(), "missing {f}");
    }
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    assert!(md.contains("| linear_modal | 4 |"));
    let svg = std::fs::read_to_string(report.join("error_vs_time.svg")).unwrap();
    assert!(svg.contains("linear_modal r=8"));
}

/// The scene's network is the shipped tiny Neo-Hookean net, trained on this same beam
/// (`fixtures/nets/tiny-neo-hookean.dwn`, see `fixtures/README.md`), and the load is strong
/// enough (gravity 2 along −y, against 0.3 in the other tests) for the nonlinearity
/// to matter: there DeepWarp must beat linear modal at every r and in every weight kind. A net
/// trained in the test on a few poses for a few epochs is not good enough for that claim.
#[test]
fn scene_with_a_network_evaluates_deepwarp_in_every_weight_kind() {
    let t = Tmp::new();
    let (_, v) = tiny_net_eval(
        &t,
        &[("[0.0, -0.3, 0.0]", "[0.0, -2.0, 0.0]")],
        &["--damping-scale", "2"],
    );
    let scaled = v["methods"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "deepwarp_damping_scaled")
        .expect("the damping-scaled DeepWarp run");
    assert_eq!(scaled["damping_scale"], 2.0);
    assert_eq!(scaled["modes"], 8);
    let plain = v["methods"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "deepwarp" && m["modes"] == 8 && m["quant"] == "f32")
        .unwrap();
    assert_ne!(
        scaled["relative_error"], plain["relative_error"],
        "the factor changes the run"
    );
    for r in [4u64, 8] {
        let modal = method(&v, "linear_modal", Some(r))["relative_error"]
            .as_f64()
            .unwrap();
        for q in ["f32", "i16", "i8"] {
            let m = v["methods"]
                .as_array()
                .unwrap()
                .iter()
                .find(|m| m["name"] == "deepwarp" && m["modes"] == r && m["quant"] == q)
                .unwrap_or_else(|| panic!("no deepwarp r={r} {q}"));
            let e = m["relative_error"].as_f64().unwrap();
            assert!(e.is_finite() && e > 0.0, "deepwarp r={r} {q}: {e}");
            assert_eq!(m["non_finite"], 0);
            // Measured: 0.17 against 0.38 at r = 4, 0.13 against 0.38 at r = 8.
            assert!(
                e < 0.6 * modal,
                "deepwarp r={r} {q}: {e} against linear modal's {modal}"
            );
        }
    }
    // A nonlinear truth: the linear trajectory is no longer exact.
    assert!(
        method(&v, "linear", None)["relative_error"]
            .as_f64()
            .unwrap()
            > 1e-6
    );
}

#[test]
fn bad_scenes_fail_cleanly_without_output() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let (json, report) = (t.path("e.json"), t.path("report"));
    let run = |scene: &str| {
        deepwarp(&[
            "eval",
            "--scene",
            scene,
            "--json",
            json.to_str().unwrap(),
            "--report",
            report.to_str().unwrap(),
        ])
    };
    let good = scene(&t, &mesh, "linear", None, "");
    let text = std::fs::read_to_string(&good).unwrap();
    for (edit, needle) in [
        (text.replace("dt = 0.5", "dt = 0"), "dt"),
        (text.replace("x>=5.999", "x>=99"), "probe"),
        (text.replace("modes = [4, 8]", "modes = [0]"), "modes"),
        (text.replace(&mesh, "/nonexistent/m.msh"), "m.msh"),
        (
            text.replace("material = \"linear\"", "material = \"jelly\""),
            "material",
        ),
        (format!("{text}colour = 3\n"), "colour"),
    ] {
        let p = t.path("bad.toml");
        std::fs::write(&p, edit).unwrap();
        assert_fails(&run(p.to_str().unwrap()), needle, &[&json, &report]);
    }
    assert_fails(
        &run(t.path("missing.toml").to_str().unwrap()),
        "missing.toml",
        &[&json, &report],
    );
    let out = deepwarp(&[
        "eval",
        "--scene",
        &good,
        "--damping-scale",
        "0",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_fails(&out, "--damping-scale", &[&json]);
    let out = deepwarp(&["eval", "--scene", &good, "--frames", "2"]);
    assert_fails(&out, "--report", &[Path::new(&report)]);
}

#[test]
fn circular_load_reaches_the_runtime_as_the_host_applies_it() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let s = scene(&t, &mesh, "linear", None, "");
    let text = std::fs::read_to_string(&s).unwrap().replace(
        "kind = \"gravity\"\nvector = [0.0, -0.3, 0.0]",
        "kind = \"circular\"\nvector = [0.5, 0.0, 0.0]",
    );
    std::fs::write(&s, &text).unwrap();
    let json = t.path("e.json");
    assert_ok(&deepwarp(&[
        "eval",
        "--scene",
        &s,
        "--json",
        json.to_str().unwrap(),
    ]));
    let v = common::json(&json);
    // Linear truth: the full linear run is exact, and the runtime's modal run (its own
    // circular force on every stored node) converges toward it with more modes.
    assert!(
        method(&v, "linear", None)["relative_error"]
            .as_f64()
            .unwrap()
            < 1e-8
    );
    let r4 = method(&v, "linear_modal", Some(4))["relative_error"]
        .as_f64()
        .unwrap();
    let r8 = method(&v, "linear_modal", Some(8))["relative_error"]
        .as_f64()
        .unwrap();
    assert!(r8 < 0.5 && r8 <= r4 * 1.01, "r=4 {r4}, r=8 {r8}");
    // One circular field per scene, and only with every node output.
    for (edit, needle) in [
        (
            format!("{text}[[load]]\nkind = \"circular\"\nvector = [0.0, 1.0, 0.0]\n"),
            "at most one",
        ),
        (format!("output = \"surface\"\n{text}"), "output"),
        (
            text.replace("vector = [0.5, 0.0, 0.0]", "vector = [0.0, 0.0, 0.0]"),
            "nonzero",
        ),
    ] {
        let p = t.path("bad.toml");
        std::fs::write(&p, edit).unwrap();
        let out = deepwarp(&["eval", "--scene", p.to_str().unwrap()]);
        assert_fails(&out, needle, &[]);
    }
}

/// The corrections a method stepped with, as the JSON lists them.
fn corrections_of(m: &serde_json::Value) -> Vec<String> {
    m["corrections"]
        .as_array()
        .unwrap_or_else(|| panic!("no corrections field in {m}"))
        .iter()
        .map(|c| c.as_str().unwrap().to_string())
        .collect()
}

/// With no flags, `deepwarp` and `warped_linear` step with every correction the body's static
/// measurement shows helps, and the JSON says which and why; `--uncorrected` adds the runs
/// without any, `--no-corrections` makes the default those runs (the same numbers), and
/// `--ablations` leaves each one out in turn.
#[test]
fn the_default_turns_on_what_helps_and_says_so() {
    let t = Tmp::new();
    let (s, v) = tiny_net_eval(&t, &[], &["--uncorrected", "--ablations"]);
    let decisions = v["corrections"].as_array().unwrap();
    let keys: Vec<&str> = decisions
        .iter()
        .map(|d| d["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        keys,
        [
            "deformation_damping",
            "period_correction",
            "whirl_correction"
        ]
    );
    let on: Vec<String> = decisions
        .iter()
        .filter(|d| d["on"] == true)
        .map(|d| d["name"].as_str().unwrap().to_string())
        .collect();
    assert!(!on.is_empty(), "{decisions:?}");
    for d in decisions {
        let (fitted, none) = (
            d["residual_fitted"].as_f64().unwrap(),
            d["residual_none"].as_f64().unwrap(),
        );
        // On exactly where the fitted law follows the static measurement better than none.
        assert_eq!(d["on"] == true, d["helps"] == true, "{d}");
        assert_eq!(d["helps"] == true, fitted < none, "{d}");
        if d["on"] == true {
            assert_eq!(d["reason"], "helps");
            assert_eq!(d["coefficients"].as_array().unwrap().len(), 8, "{d}");
        }
    }
    for r in [4, 8] {
        assert_eq!(corrections_of(method(&v, "deepwarp", Some(r))), on);
        assert_eq!(corrections_of(method(&v, "warped_linear", Some(r))), on);
        assert!(corrections_of(method(&v, "linear_modal", Some(r))).is_empty());
        for name in ["deepwarp_uncorrected", "warped_linear_uncorrected"] {
            let m = method(&v, name, Some(r));
            assert!(corrections_of(m).is_empty(), "{name}");
            assert_eq!(m["non_finite"], 0, "{name}");
        }
        for key in &on {
            let m = method(&v, &format!("deepwarp_no_{key}"), Some(r));
            let left: Vec<String> = on.iter().filter(|k| *k != key).cloned().collect();
            assert_eq!(corrections_of(m), left);
        }
    }
    let (_, off) = tiny_net_eval(&t, &[], &["--no-corrections"]);
    assert!(
        off["corrections"]
            .as_array()
            .unwrap()
            .iter()
            .all(|d| d["on"] == false && d["reason"] == "turned off")
    );
    let names: Vec<&str> = off["methods"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert!(
        !names.iter().any(|n| n.ends_with("_uncorrected")),
        "{names:?}"
    );
    for r in [4, 8] {
        let plain = method(&off, "deepwarp", Some(r))["relative_error"].as_f64();
        let before = method(&v, "deepwarp_uncorrected", Some(r))["relative_error"].as_f64();
        assert_eq!(plain, before, "r = {r}");
    }
    // A correction forced on a body that cannot have it is refused before any work.
    let linear = std::fs::read_to_string(&s)
        .unwrap()
        .replace("rayleigh = [0.1, 0.001]", "rayleigh = [0.1, 0.0]");
    let p = t.path("no-beta.toml");
    std::fs::write(&p, linear).unwrap();
    let out = deepwarp(&[
        "eval",
        "--scene",
        p.to_str().unwrap(),
        "--deformation-damping",
    ]);
    assert_fails(
        &out,
        "--deformation-damping scales the stiffness-proportional damping",
        &[],
    );
    // Without B the deformation damping is simply off by default, with the reason.
    let (_, v) = tiny_net_eval(
        &t,
        &[("rayleigh = [0.1, 0.001]", "rayleigh = [0.1, 0.0]")],
        &[],
    );
    let d = &v["corrections"][0];
    assert_eq!(d["on"], false);
    assert!(
        d["reason"]
            .as_str()
            .unwrap()
            .starts_with("not applicable: "),
        "{d}"
    );
}

/// A scene's `[corrections]` table sets the default a run starts from, and the flags act
/// over it; a bad table is refused with the key.
#[test]
fn a_scene_table_sets_the_corrections() {
    let t = Tmp::new();
    let table = "[corrections]\nperiod_correction = \"off\"\nwhirl_correction = \"off\"\ndeformation_damping = 2\n";
    let (s, v) = tiny_net_eval(&t, &[("[[load]]", &format!("{table}[[load]]"))], &[]);
    assert_eq!(
        corrections_of(method(&v, "deepwarp", Some(8))),
        ["deformation_damping"]
    );
    assert_eq!(v["corrections"][0]["modes"], 2);
    let json = t.path("flags.json");
    let out = deepwarp(&[
        "eval",
        "--scene",
        &s,
        "--no-deformation-damping",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_ok(&out);
    let v = common::json(&json);
    assert!(corrections_of(method(&v, "deepwarp", Some(8))).is_empty());
    for (from, to, needle) in [
        (
            "deformation_damping = 2",
            "bogus = 2",
            "corrections: unknown key 'bogus'",
        ),
        (
            "whirl_correction = \"off\"",
            "whirl_correction = 1",
            "corrections: whirl_correction = 1: \"auto\", \"off\" or the modes",
        ),
    ] {
        let text = std::fs::read_to_string(&s).unwrap().replace(from, to);
        let p = t.path("bad-table.toml");
        std::fs::write(&p, text).unwrap();
        let out = deepwarp(&["eval", "--scene", p.to_str().unwrap()]);
        assert_fails(&out, needle, &[]);
    }
}

/// The deformation damping alone (`--no-corrections --deformation-damping 2`), and the claim
/// behind it. A soft beam released from twice its static deflection, with damping that is
/// mostly stiffness-proportional: the nonlinear truth loses its large swings far faster than
/// linear modal damping can (K0 acting on the arcs the bent beam swings along), and the
/// deformation damping recovers most of that.
#[test]
fn deformation_damping_follows_the_truth_s_decay() {
    let t = Tmp::new();
    let (s, v) = tiny_net_eval(
        &t,
        &[
            ("rayleigh = [0.1, 0.001]", "rayleigh = [0.01, 0.05]"),
            ("dt = 0.5\nsteps = 6", "dt = 0.5\nsteps = 160"),
            ("until = 1.5", "until = 8"),
        ],
        &[
            "--no-corrections",
            "--deformation-damping",
            "2",
            "--uncorrected",
        ],
    );
    for name in ["deepwarp", "warped_linear"] {
        for r in [4, 8] {
            let m = method(&v, name, Some(r));
            assert_eq!(m["non_finite"], 0, "{name}, r = {r}");
            assert_eq!(corrections_of(m), ["deformation_damping"]);
        }
    }
    let err = |name: &str| error_at_8(&v, name);
    for plain in ["deepwarp", "warped_linear"] {
        let without = format!("{plain}_uncorrected");
        assert!(
            err(plain) < 0.5 * err(&without),
            "{plain}: {} with the scene's damping, {} with deformation damping",
            err(&without),
            err(plain)
        );
    }
    // Zero modes to measure is refused before any work.
    let out = deepwarp(&["eval", "--scene", &s, "--deformation-damping", "0"]);
    assert_fails(&out, "at least 1 mode", &[]);
}

/// The period correction alone, and with the deformation damping: each run finite; under a
/// load held on (the beam swinging about its loaded equilibrium, where warping stiffens more
/// than the truth), it brings warped linear and DeepWarp closer to the truth; it is refused
/// for zero modes.
#[test]
fn period_correction_brings_the_period_closer() {
    let t = Tmp::new();
    let edits = [
        ("rayleigh = [0.1, 0.001]", "rayleigh = [0.01, 0.01]"),
        ("dt = 0.5\nsteps = 6", "dt = 0.5\nsteps = 60"),
        ("until = 1.5", "until = 30"),
    ];
    let only = [
        "--no-corrections",
        "--period-correction",
        "2",
        "--uncorrected",
    ];
    let (s, v) = tiny_net_eval(&t, &edits, &only);
    let err = |name: &str| error_at_8(&v, name);
    for plain in ["deepwarp", "warped_linear"] {
        let m = method(&v, plain, Some(8));
        assert_eq!(m["non_finite"], 0, "{plain}");
        assert_eq!(corrections_of(m), ["period_correction"]);
        let without = format!("{plain}_uncorrected");
        assert!(
            err(plain) < 0.98 * err(&without),
            "{plain}: {} plain, {} period-corrected",
            err(&without),
            err(plain)
        );
    }
    let both = [
        "--no-whirl-correction",
        "--period-correction",
        "2",
        "--deformation-damping",
        "2",
    ];
    let (_, v) = tiny_net_eval(&t, &edits, &both);
    let m = method(&v, "deepwarp", Some(8));
    assert_eq!(m["non_finite"], 0);
    assert_eq!(
        corrections_of(m),
        ["deformation_damping", "period_correction"]
    );
    let out = deepwarp(&["eval", "--scene", &s, "--period-correction", "0"]);
    assert_fails(&out, "at least 1 mode", &[]);
}

/// The whirl correction: under a field turning about the beam's axis near the bending
/// period, alone it brings warped linear and DeepWarp much closer to the truth, whose whirl
/// turns faster than the linear modes; with both other corrections DeepWarp does better still
/// (the deformation damping takes the radial share of the whirl plane's motion, so it does not
/// over-damp the whirl); fewer than two modes are refused.
#[test]
fn whirl_correction_follows_the_whirl() {
    let t = Tmp::new();
    let edits = [
        ("rayleigh = [0.1, 0.001]", "rayleigh = [0.01, 0.01]"),
        ("dt = 0.5\nsteps = 6", "dt = 0.5\nsteps = 80"),
        ("vector = [0.0, -0.3, 0.0]", "vector = [0.0, -0.1, 0.0]"),
        (
            "time = \"step-off\"\nuntil = 1.5\n",
            "time = \"ramp\"\nuntil = 4.0\naxis = [1.0, 0.0, 0.0]\nperiod = 14.0\n",
        ),
    ];
    let only = [
        "--no-corrections",
        "--whirl-correction",
        "2",
        "--uncorrected",
    ];
    let (s, v) = tiny_net_eval(&t, &edits, &only);
    let err = |name: &str| error_at_8(&v, name);
    // Measured: DeepWarp 0.639 → 0.220, warped linear 0.722 → 0.391.
    for (plain, most) in [("deepwarp", 0.5), ("warped_linear", 0.7)] {
        let m = method(&v, plain, Some(8));
        assert_eq!(m["non_finite"], 0, "{plain}");
        assert_eq!(corrections_of(m), ["whirl_correction"]);
        let without = format!("{plain}_uncorrected");
        assert!(
            err(plain) < most * err(&without),
            "{plain}: {} plain, {} whirl-corrected",
            err(&without),
            err(plain)
        );
    }
    let whirl_only = err("deepwarp");
    let all = [
        "--whirl-correction",
        "2",
        "--period-correction",
        "2",
        "--deformation-damping",
        "2",
    ];
    let (_, v) = tiny_net_eval(&t, &edits, &all);
    let m = method(&v, "deepwarp", Some(8));
    assert_eq!(m["non_finite"], 0);
    assert_eq!(corrections_of(m).len(), 3);
    // Measured: DeepWarp with all three 0.174 against the whirl correction alone 0.220.
    let all_three = error_at_8(&v, "deepwarp");
    assert!(all_three < whirl_only, "{all_three} vs {whirl_only}");
    let out = deepwarp(&["eval", "--scene", &s, "--whirl-correction", "1"]);
    assert_fails(&out, "at least 2 modes", &[]);
}

/// `net_i8` gives the i8 rows an i8 file of the scene's network, embedded as it is: the
/// nearest-level file `quantize` writes gives the same i8 rows as the scene without it (which
/// rounds `net` itself), and the report names it. An f32 file, another network's i8 file, or
/// `net_i8` without `net` are refused with one line.
#[test]
fn the_i8_rows_take_the_scene_s_i8_file() {
    let t = Tmp::new();
    let fixtures = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/nets");
    let net = fixtures.join("tiny-neo-hookean.dwn");
    let nearest = t.path("n.i8.dwn");
    assert_ok(&deepwarp(&[
        "quantize",
        "--net",
        net.to_str().unwrap(),
        "--rounding",
        "nearest",
        "-o",
        nearest.to_str().unwrap(),
    ]));
    let i8_rows = |v: &serde_json::Value| -> Vec<serde_json::Value> {
        v["methods"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|m| m["quant"] == "i8")
            .map(|m| m["relative_error"].clone())
            .collect()
    };
    let (_, plain) = tiny_net_eval(&t, &[], &[]);
    let line = format!("net_i8 = \"{}\"\n[[load]]", nearest.display());
    let (scene, given) = tiny_net_eval(&t, &[("[[load]]", &line)], &[]);
    assert_eq!(i8_rows(&plain).len(), 2);
    assert_eq!(i8_rows(&plain), i8_rows(&given));

    let report = t.path("report");
    assert_ok(&deepwarp(&[
        "eval",
        "--scene",
        &scene,
        "--report",
        report.to_str().unwrap(),
    ]));
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    assert!(md.contains("n.i8.dwn"), "{md}");

    let text = std::fs::read_to_string(&scene).unwrap();
    let json = t.path("bad.json");
    let shipped = fixtures.join("neo-hookean.i8.dwn");
    for (edit, needle) in [
        (
            text.replace(nearest.to_str().unwrap(), net.to_str().unwrap()),
            "not i8",
        ),
        (
            text.replace(nearest.to_str().unwrap(), shipped.to_str().unwrap()),
            "not a quantization",
        ),
        (
            text.lines()
                .filter(|l| !l.starts_with("net = "))
                .collect::<Vec<_>>()
                .join("\n"),
            "net_i8",
        ),
    ] {
        let p = t.path("bad.toml");
        std::fs::write(&p, edit).unwrap();
        let out = deepwarp(&[
            "eval",
            "--scene",
            p.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ]);
        assert_fails(&out, needle, &[&json]);
    }
}

/// `build --scene` writes the asset `eval` scored as `deepwarp` on that scene: the same
/// corrections with the same coefficients (decided the same way, from the same modes), the
/// scene's largest r, its network with f32 weights, warping, and its output nodes; --modes
/// picks another of the scene's r and nothing else; body flags beside --scene are refused.
#[test]
fn build_from_a_scene_ships_what_eval_scored() {
    use deepwarp_learn::asset::ModalAsset;
    let t = Tmp::new();
    let (s, v) = tiny_net_eval(&t, &[], &[]);
    let (asset, json) = (t.path("scene.dwa"), t.path("build.json"));
    let args = [
        "build",
        "--scene",
        &s,
        "-o",
        asset.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ];
    assert_ok(&deepwarp(&args));
    let b = common::json(&json);
    assert_eq!(b["corrections"], v["corrections"]);
    assert_eq!(
        (&b["modes"], &b["warping"], &b["net"], &b["phi"]),
        (&8.into(), &true.into(), &"f32".into(), &"f32".into())
    );
    assert_eq!(b["output_nodes"], v["output_nodes"]);
    let decoded = ModalAsset::from_bytes(&std::fs::read(&asset).unwrap()).unwrap();
    let want = |k: usize| -> Vec<[f64; 3]> {
        let d = &v["corrections"][k];
        if d["on"] != true {
            return Vec::new();
        }
        // The asset stores them as f32.
        let c: Vec<[f64; 3]> = serde_json::from_value(d["coefficients"].clone()).unwrap();
        c.iter().map(|x| x.map(|v| f64::from(v as f32))).collect()
    };
    assert_eq!(decoded.deformation_damping, want(0));
    assert_eq!(decoded.period_correction, want(1));
    assert_eq!(decoded.whirl_correction, want(2));
    assert!(decoded.net.is_some() && decoded.warping);

    // Another of the scene's r: the same coefficients, cut to its modes.
    let small = t.path("r4.dwa");
    let out = deepwarp(&[
        "build",
        "--scene",
        &s,
        "--modes",
        "4",
        "-o",
        small.to_str().unwrap(),
    ]);
    assert_ok(&out);
    let decoded = ModalAsset::from_bytes(&std::fs::read(&small).unwrap()).unwrap();
    assert_eq!(decoded.mode_count(), 4);
    let cut: Vec<[f64; 3]> = want(0).into_iter().take(4).collect();
    assert_eq!(decoded.deformation_damping, cut);

    let bad = t.path("bad.dwa");
    let o = bad.to_str().unwrap();
    for (extra, needle) in [
        (
            &["--modes", "5"][..],
            "--modes 5: the scene evaluates r = [4, 8]",
        ),
        (&["--young", "1e6"], "cannot be used with"),
        (&["--warping"], "cannot be used with"),
    ] {
        let mut a = vec!["build", "--scene", &s, "-o", o];
        a.extend_from_slice(extra);
        assert_fails(&deepwarp(&a), needle, &[&bad]);
    }
    let no_net = std::fs::read_to_string(&s)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("net = "))
        .collect::<Vec<_>>()
        .join("\n");
    let p = t.path("no-net.toml");
    std::fs::write(&p, no_net).unwrap();
    let out = deepwarp(&["build", "--scene", p.to_str().unwrap(), "-o", o]);
    assert_fails(&out, "the scene has no net", &[&bad]);
    // Without --scene the body flags are required, named one at a time.
    let out = deepwarp(&["build", "--material", "neo-hookean", "-o", o]);
    assert_fails(&out, "--mesh is required (or give --scene)", &[&bad]);
}
