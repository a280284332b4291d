//! The C ABI from C: builds `deepwarp-ffi` (`--profile ffi`), compiles the example
//! `runtime/ffi/examples/step.c`, the refusal test `runtime/ffi/tests/bad_input.c` and the
//! modal-state test `runtime/ffi/tests/modal.c` with the system C compiler, links the static
//! library (and the shared one), runs them, and compares the example's trajectories with
//! `deepwarp play` on the same shipped asset. The header also compiles as C++.

mod common;

use common::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The C compiler: `$CC`, else `cc`.
fn cc() -> String {
    std::env::var("CC").unwrap_or_else(|_| "cc".into())
}

fn cxx() -> String {
    std::env::var("CXX").unwrap_or_else(|_| "c++".into())
}

/// The folder holding `libdeepwarp_ffi.a` and `.so`, built once per test binary. Its own
/// target folder: the outer `cargo test` holds the lock on the workspace's.
fn ffi_libs() -> &'static Path {
    static LIBS: OnceLock<PathBuf> = OnceLock::new();
    LIBS.get_or_init(|| {
        let target = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ffi-target");
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let out = Command::new(cargo)
            .args([
                "build",
                "-p",
                "deepwarp-ffi",
                "--profile",
                "ffi",
                "--manifest-path",
            ])
            .arg(workspace().join("Cargo.toml"))
            .env("CARGO_TARGET_DIR", &target)
            .output()
            .expect("cargo runs");
        assert!(
            out.status.success(),
            "building deepwarp-ffi failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        target.join("ffi")
    })
}

/// Compiles `source` with the header folder on the include path and `lib` linked, into `exe`.
fn compile(source: &Path, lib: &[&str], exe: &Path) {
    let out = Command::new(cc())
        .args([
            "-std=c11",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-I",
        ])
        .arg(workspace().join("runtime/ffi/include"))
        .arg(source)
        .args(lib)
        .arg("-o")
        .arg(exe)
        .output()
        .expect("the C compiler runs");
    assert!(
        out.status.success(),
        "compiling {} failed: {}",
        source.display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The example's output: the tip threshold and, per state name, (t, ux, uy, uz) per step.
struct Trajectories {
    threshold: String,
    a: Vec<[f64; 4]>,
    b: Vec<[f64; 4]>,
}

fn parse(stdout: &str) -> Trajectories {
    let mut lines = stdout.lines();
    let head: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
    assert_eq!(head[0], "tip", "{stdout}");
    let threshold = head[1].strip_prefix("x>=").unwrap().to_string();
    let nodes: usize = head[3].parse().unwrap();
    assert!(nodes > 0);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for line in lines {
        let w: Vec<&str> = line.split_whitespace().collect();
        let row: [f64; 4] = std::array::from_fn(|k| w[k + 1].parse().unwrap());
        match w[0] {
            "A" => a.push(row),
            "B" => b.push(row),
            other => panic!("unexpected line {other}"),
        }
    }
    Trajectories { threshold, a, b }
}

/// `deepwarp play`'s probe trajectory for `asset` under `gravity`.
fn play(t: &Tmp, asset: &Path, gravity: &str, probe: &str, steps: usize) -> Vec<[f64; 4]> {
    let json_path = t.path(&format!("play-{}.json", gravity.replace([',', ':'], "_")));
    assert_ok(&deepwarp(&[
        "play",
        "--asset",
        asset.to_str().unwrap(),
        "--load",
        gravity,
        "--dt",
        "0.01",
        "--steps",
        &steps.to_string(),
        "--probe",
        probe,
        "--json",
        json_path.to_str().unwrap(),
    ]));
    let report = json(&json_path);
    assert_eq!(report["corrected"], true);
    report["probe_trajectory"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| std::array::from_fn(|k| r[k].as_f64().unwrap()))
        .collect()
}

#[track_caller]
fn assert_same(c: &[[f64; 4]], rust: &[[f64; 4]]) {
    assert_eq!(c.len(), rust.len());
    let scale = rust
        .iter()
        .flat_map(|r| r[1..].iter())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(scale > 1e-3, "the tip barely moved: {scale}");
    for (k, (x, y)) in c.iter().zip(rust).enumerate() {
        assert!((x[0] - y[0]).abs() < 1e-9, "time of step {k}");
        for j in 1..4 {
            assert!(
                (x[j] - y[j]).abs() <= 1e-6 * scale,
                "step {k} component {j}: C {} vs play {} (scale {scale})",
                x[j],
                y[j]
            );
        }
    }
}

#[test]
fn c_example_matches_play_on_the_shipped_asset() {
    let t = Tmp::new();
    let libs = ffi_libs();
    let asset = workspace().join("fixtures/assets/beam-neo-hookean.dwa");
    let example = workspace().join("runtime/ffi/examples/step.c");
    let exe = t.path("step");
    compile(
        &example,
        &[libs.join("libdeepwarp_ffi.a").to_str().unwrap()],
        &exe,
    );
    let steps = 60;
    let run = Command::new(&exe)
        .arg(&asset)
        .arg(steps.to_string())
        .arg("0.01")
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stdout = String::from_utf8(run.stdout).unwrap();
    let c = parse(&stdout);
    assert_eq!(c.a.len(), steps);
    let probe = format!("x>={}", c.threshold);
    assert_same(&c.a, &play(&t, &asset, "gravity:0,-9.81,0", &probe, steps));
    assert_same(&c.b, &play(&t, &asset, "gravity:0,0,-4", &probe, steps));
    // The two instances really differ (one bends in y, the other in z).
    let (ya, za) = (c.a[steps - 1][2], c.a[steps - 1][3]);
    let (yb, zb) = (c.b[steps - 1][2], c.b[steps - 1][3]);
    assert!(ya.abs() > 10.0 * za.abs() && zb.abs() > 10.0 * yb.abs());

    // The same program linked against the shared library prints the same.
    let shared = t.path("step-shared");
    let dir = libs.to_str().unwrap();
    compile(
        &example,
        &[
            &format!("-L{dir}"),
            &format!("-Wl,-rpath,{dir}"),
            "-ldeepwarp_ffi",
        ],
        &shared,
    );
    let run = Command::new(&shared)
        .arg(&asset)
        .arg(steps.to_string())
        .arg("0.01")
        .output()
        .unwrap();
    assert!(run.status.success());
    assert_eq!(String::from_utf8(run.stdout).unwrap(), stdout);
}

#[test]
fn every_refusal_from_c() {
    let t = Tmp::new();
    let libs = ffi_libs();
    // A second, different model: the small beam, 4 modes, no network.
    let mesh = small_beam(&t);
    let other = t.s("other.dwa");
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
        "4",
        "--output-nodes",
        "all",
        "-o",
        &other,
    ]));
    let exe = t.path("bad_input");
    compile(
        &workspace().join("runtime/ffi/tests/bad_input.c"),
        &[libs.join("libdeepwarp_ffi.a").to_str().unwrap()],
        &exe,
    );
    let run = Command::new(&exe)
        .arg(workspace().join("fixtures/assets/beam-neo-hookean.dwa"))
        .arg(&other)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{stdout}");
    assert!(stdout.contains("0 failures"), "{stdout}");
    assert!(!stdout.contains("FAIL"), "{stdout}");
    assert!(
        stdout.lines().filter(|l| l.starts_with("ok ")).count() >= 35,
        "{stdout}"
    );
}

#[test]
fn modal_state_from_c() {
    let t = Tmp::new();
    let libs = ffi_libs();
    let exe = t.path("modal");
    compile(
        &workspace().join("runtime/ffi/tests/modal.c"),
        &[libs.join("libdeepwarp_ffi.a").to_str().unwrap()],
        &exe,
    );
    let run = Command::new(&exe)
        .arg(workspace().join("fixtures/assets/beam-neo-hookean.dwa"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{stdout}");
    assert!(stdout.contains("0 failures"), "{stdout}");
    assert!(!stdout.contains("FAIL"), "{stdout}");
    assert!(
        stdout.lines().filter(|l| l.starts_with("ok ")).count() >= 20,
        "{stdout}"
    );
}

#[test]
fn header_compiles_as_c_and_cpp() {
    let header = workspace().join("runtime/ffi/include/deepwarp.h");
    for (compiler, std) in [(cc(), "-std=c99"), (cxx(), "-std=c++11")] {
        let lang = if std.contains("++") { "c++" } else { "c" };
        let out = Command::new(&compiler)
            .args([
                "-fsyntax-only",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
                std,
                "-x",
                lang,
            ])
            .arg(&header)
            .output()
            .unwrap_or_else(|e| panic!("{compiler} runs: {e}"));
        assert!(
            out.status.success(),
            "{compiler} {std}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// `deepwarp build` of the shipped asset's body (fixtures/README.md: the training beam,
/// Neo-Hookean, r = 20, warping, the shipped network) with `extra` flags, into `out`.
fn build_beam(extra: &[&str], out: &str) {
    let ws = workspace();
    let (mesh, net) = (
        ws.join("fixtures/meshes/beam.msh"),
        ws.join("fixtures/nets/neo-hookean.dwn"),
    );
    let mut args = vec![
        "build",
        "--mesh",
        mesh.to_str().unwrap(),
        "--young",
        "1e5",
        "--poisson",
        "0.3",
        "--density",
        "1000",
        "--fix",
        "x<=0.001",
        "--material",
        "neo-hookean",
        "--modes",
        "20",
        "--rayleigh",
        "0.1,0.001",
        "--warping",
        "--net",
        net.to_str().unwrap(),
        "-o",
        out,
    ];
    args.extend_from_slice(extra);
    assert_ok(&deepwarp(&args));
}

/// The shipped asset is what its documented command builds today: stepping a fresh build and
/// the shipped file gives the same output, bit for bit.
#[test]
fn shipped_asset_is_current() {
    let t = Tmp::new();
    let fresh = t.s("fresh.dwa");
    let ws = workspace();
    build_beam(
        &[
            "--output-nodes",
            "surface",
            "--deformation-damping",
            "--period-correction",
            "--whirl-correction",
        ],
        &fresh,
    );
    let shipped = ws.join("fixtures/assets/beam-neo-hookean.dwa");
    let a = play(&t, &shipped, "gravity:0,-9.81,0", "x>=5.99", 40);
    let b = play(&t, Path::new(&fresh), "gravity:0,-9.81,0", "x>=5.99", 40);
    assert_eq!(
        a, b,
        "fixtures/assets/beam-neo-hookean.dwa is stale; rebuild it (fixtures/README.md)"
    );
}

/// The `v` lines of an OBJ file (or of the C program's output), as numbers.
fn obj_vertices(text: &str) -> Vec<[f64; 3]> {
    text.lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|rest| {
            let w: Vec<f64> = rest
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            [w[0], w[1], w[2]]
        })
        .collect()
}

#[test]
fn render_positions_from_c_match_play_out_obj() {
    let t = Tmp::new();
    let libs = ffi_libs();
    let ws = workspace();
    let asset = t.s("render.dwa");
    let obj = ws.join("fixtures/render/beam-fine.obj");
    build_beam(&["--render-mesh", obj.to_str().unwrap()], &asset);
    let exe = t.path("render");
    compile(
        &ws.join("runtime/ffi/tests/render.c"),
        &[libs.join("libdeepwarp_ffi.a").to_str().unwrap()],
        &exe,
    );
    let run = Command::new(&exe)
        .arg(&asset)
        .arg(ws.join("fixtures/assets/beam-neo-hookean.dwa"))
        .args(["20", "0.01"])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let c = obj_vertices(&String::from_utf8(run.stdout).unwrap());
    let obj = t.s("play.obj");
    assert_ok(&deepwarp(&[
        "play",
        "--asset",
        &asset,
        "--load",
        "gravity:0,-9.81,0",
        "--dt",
        "0.01",
        "--steps",
        "20",
        "--out-obj",
        &obj,
    ]));
    let rust = obj_vertices(&std::fs::read_to_string(&obj).unwrap());
    assert_eq!(c.len(), rust.len());
    assert!(c.len() > 1000);
    let rest =
        obj_vertices(&std::fs::read_to_string(ws.join("fixtures/render/beam-fine.obj")).unwrap());
    let moved = c
        .iter()
        .zip(&rest)
        .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    assert!(moved > 1e-3, "the render mesh did not move: {moved}");
    for (k, (a, b)) in c.iter().zip(&rust).enumerate() {
        for j in 0..3 {
            assert!(
                (a[j] - b[j]).abs() <= 1e-6 * 6.0,
                "vertex {k}: C {a:?} vs play {b:?}"
            );
        }
    }
}
