//! The C ABI from C: builds `deepwarp-ffi` (`--profile ffi`), compiles the example
//! `runtime/ffi/examples/step.c` and the C tests in `runtime/ffi/tests/` (refusals, the modal
//! state, the render mesh and its normals, the version, states over a shared prepared, the
//! step's stages) with the system C compiler, links the static library (and the shared one),
//! runs them, and compares their output with `deepwarp play` or the runtime on the same
//! assets. The header also compiles as C++; the installed package (`runtime/ffi/install.sh`)
//! is used from CMake by the C++ test `runtime/ffi/tests/cpp/` and from pkg-config.

mod common;

use common::*;
use deepwarp_runtime::{Load, OwnedModel, OwnedState};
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

/// A second model, different from the shipped one: the small beam, 4 modes, no network.
fn other_asset(t: &Tmp) -> String {
    let mesh = small_beam(t);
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
    other
}

/// Runs the C check program `exe` with `args`: it must exit 0, print `0 failures`, no `FAIL`
/// and at least `checks` lines starting `ok `. Returns its stdout.
#[track_caller]
fn run_checks(exe: &Path, args: &[&std::ffi::OsStr], checks: usize) -> String {
    let run = Command::new(exe).args(args).output().unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stdout}{stderr}");
    assert!(stdout.contains("0 failures"), "{stdout}");
    assert!(!stdout.contains("FAIL"), "{stdout}");
    let ok = stdout.lines().filter(|l| l.starts_with("ok ")).count();
    assert!(
        ok >= checks,
        "{ok} checks passed, {checks} expected: {stdout}"
    );
    stdout
}

/// Compiles `runtime/ffi/tests/NAME.c` against the static library, into the temp folder.
fn compile_test(t: &Tmp, name: &str) -> PathBuf {
    let exe = t.path(name);
    compile(
        &workspace().join(format!("runtime/ffi/tests/{name}.c")),
        &[ffi_libs().join("libdeepwarp_ffi.a").to_str().unwrap()],
        &exe,
    );
    exe
}

fn shipped_asset() -> PathBuf {
    workspace().join("fixtures/assets/beam-neo-hookean.dwa")
}

#[test]
fn every_refusal_from_c() {
    let t = Tmp::new();
    let libs = ffi_libs();
    let other = other_asset(&t);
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
    // The defaults turn on every correction the beam's measurement shows helps: all three.
    build_beam(&["--output-nodes", "surface"], &fresh);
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

#[test]
fn version_from_c() {
    let t = Tmp::new();
    let exe = compile_test(&t, "version");
    let stdout = run_checks(&exe, &[shipped_asset().as_os_str()], 9);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("abi "))
        .expect("the version line");
    let w: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(w[2], "format");
    let format: u32 = w[3].parse().unwrap();
    assert_eq!(
        format,
        u32::from(deepwarp_runtime::ASSET_FORMAT_VERSION),
        "{line}"
    );
    let abi: u32 = w[1].parse().unwrap();
    assert!(abi >> 16 >= 1, "{line}");
}

/// 8 states over one shared prepared step as 8 inline states, and every misuse of the
/// prepared is refused (`runtime/ffi/tests/shared.c`). Prints the bytes per instance of the
/// shipped asset.
#[test]
fn shared_prepared_from_c() {
    let t = Tmp::new();
    let other = other_asset(&t);
    let exe = compile_test(&t, "shared");
    let stdout = run_checks(
        &exe,
        &[shipped_asset().as_os_str(), std::ffi::OsStr::new(&other)],
        40,
    );
    let line = stdout
        .lines()
        .find(|l| l.starts_with("bytes "))
        .expect("the bytes line");
    println!("beam-neo-hookean.dwa, {line}");
    let w: Vec<&str> = line.split_whitespace().collect();
    let (inline, shared, prepared): (usize, usize, usize) = (
        w[2].parse().unwrap(),
        w[4].parse().unwrap(),
        w[6].parse().unwrap(),
    );
    // The inline state carries the prepared words (less their 16-byte head) the shared one
    // borrows (its own 16-byte head aside).
    assert_eq!(inline + 16, shared - 16 + prepared, "{line}");
    assert!(
        prepared > 1000,
        "the shipped asset has a network to widen: {line}"
    );
}

/// The stages in order give `dw_step` bit for bit on the shipped asset (warping and a
/// network), output ranges compose, and bad ranges are refused
/// (`runtime/ffi/tests/stages.c`).
#[test]
fn stages_from_c() {
    let t = Tmp::new();
    let exe = compile_test(&t, "stages");
    run_checks(&exe, &[shipped_asset().as_os_str()], 18);
}

/// The `v` and `vn` lines of the normals program's output.
fn obj_normals(text: &str) -> Vec<[f32; 3]> {
    text.lines()
        .filter_map(|l| l.strip_prefix("vn "))
        .map(|rest| {
            let w: Vec<f32> = rest
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            [w[0], w[1], w[2]]
        })
        .collect()
}

/// `dw_render_normals` from C gives the runtime's `Model::render_normals` of the same
/// deformed render mesh, stepped in Rust (`runtime/ffi/tests/normals.c`).
#[test]
fn render_normals_from_c_match_the_runtime() {
    let t = Tmp::new();
    let ws = workspace();
    let asset = t.s("render.dwa");
    let obj = ws.join("fixtures/render/beam-fine.obj");
    build_beam(&["--render-mesh", obj.to_str().unwrap()], &asset);
    let exe = compile_test(&t, "normals");
    let (steps, dt) = (20, 0.01f32);
    let run = Command::new(&exe)
        .arg(&asset)
        .arg(shipped_asset())
        .args([steps.to_string(), dt.to_string()])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stdout = String::from_utf8(run.stdout).unwrap();
    let (c_xyz, c_normals) = (obj_vertices(&stdout), obj_normals(&stdout));

    // The same in Rust.
    let owned = OwnedModel::from_bytes(&std::fs::read(&asset).unwrap()).unwrap();
    let (model, prepared) = (owned.model(), owned.prepared());
    let mut words = OwnedState::new(&model, &prepared).unwrap();
    let mut state = words.state(&prepared);
    let mut u = vec![0.0f32; model.output_len()];
    for _ in 0..steps {
        model
            .step(&mut state, dt, Load::uniform([0.0, -9.81, 0.0]), &mut u)
            .unwrap();
    }
    let v = model.render_vertex_count();
    let mut xyz = vec![0.0f32; 3 * v];
    model.render_positions(&u, &mut xyz, 3).unwrap();
    let mut normals = vec![0.0f32; 3 * v];
    model.render_normals(&xyz, 3, &mut normals, 3).unwrap();

    assert!(v > 1000);
    assert_eq!((c_xyz.len(), c_normals.len()), (v, v));
    let mut unit = 0;
    for k in 0..v {
        let n = &normals[3 * k..3 * k + 3];
        for j in 0..3 {
            assert!(
                (c_xyz[k][j] - f64::from(xyz[3 * k + j])).abs() <= 1e-6 * 6.0,
                "vertex {k}: C {:?} vs Rust {:?}",
                c_xyz[k],
                &xyz[3 * k..3 * k + 3]
            );
            assert!(
                (c_normals[k][j] - n[j]).abs() <= 1e-5,
                "normal {k}: C {:?} vs Rust {n:?}",
                c_normals[k]
            );
        }
        let len = n.iter().map(|x| x * x).sum::<f32>().sqrt();
        unit += usize::from((len - 1.0).abs() < 1e-4);
    }
    assert!(unit > v * 9 / 10, "{unit} of {v} normals are unit vectors");
}

/// Whether `tool` runs (`tool --version`). Missing, the packaging test fails under CI
/// (`CI=true`, where `.ci/run` installs it) and is skipped with a printed line elsewhere.
fn have(tool: &str) -> bool {
    let found = Command::new(tool)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "{tool} is missing; .ci/run installs it"
        );
        println!("skipping: {tool} not found");
    }
    found
}

/// `runtime/ffi/install.sh PREFIX`, with the libraries `ffi_libs` built (so cargo has
/// nothing to do but check).
fn install(prefix: &Path) {
    ffi_libs();
    let out = Command::new("bash")
        .arg(workspace().join("runtime/ffi/install.sh"))
        .arg(prefix)
        .env(
            "CARGO_TARGET_DIR",
            Path::new(env!("CARGO_TARGET_TMPDIR")).join("ffi-target"),
        )
        .output()
        .expect("bash runs");
    assert!(
        out.status.success(),
        "install.sh failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    for file in [
        "include/deepwarp.h",
        "lib/libdeepwarp_ffi.a",
        "lib/libdeepwarp_ffi.so",
        "lib/pkgconfig/deepwarp.pc",
        "lib/cmake/deepwarp/deepwarpConfig.cmake",
        "lib/cmake/deepwarp/deepwarpConfigVersion.cmake",
    ] {
        assert!(prefix.join(file).is_file(), "{file} not installed");
    }
}

#[track_caller]
fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The installed package from CMake: `find_package(deepwarp)` and the C++ test
/// `runtime/ffi/tests/cpp/`, linked against `deepwarp::deepwarp` (shared) and
/// `deepwarp::deepwarp_static`, whose tip trajectory is `deepwarp play`'s.
#[test]
fn cpp_through_the_installed_cmake_package() {
    if !have("cmake") {
        return;
    }
    let t = Tmp::new();
    let prefix = t.path("prefix");
    install(&prefix);
    let build = t.path("build");
    run_ok(
        Command::new("cmake")
            .arg("-S")
            .arg(workspace().join("runtime/ffi/tests/cpp"))
            .arg("-B")
            .arg(&build)
            .arg(format!("-DCMAKE_PREFIX_PATH={}", prefix.display()))
            .env("CXX", cxx()),
    );
    run_ok(Command::new("cmake").arg("--build").arg(&build));
    let steps = 30;
    let asset = shipped_asset();
    let mut outputs = Vec::new();
    for exe in ["step_shared", "step_static"] {
        outputs.push(run_ok(
            Command::new(build.join(exe))
                .arg(&asset)
                .arg(steps.to_string())
                .arg("0.01"),
        ));
    }
    assert_eq!(outputs[0], outputs[1], "shared and static builds differ");
    let c = parse(&outputs[0]);
    assert_eq!(c.a.len(), steps);
    let probe = format!("x>={}", c.threshold);
    assert_same(&c.a, &play(&t, &asset, "gravity:0,-9.81,0", &probe, steps));

    // A version the package is not is refused.
    let bad = t.path("bad");
    std::fs::create_dir_all(&bad).unwrap();
    std::fs::write(
        bad.join("CMakeLists.txt"),
        "cmake_minimum_required(VERSION 3.16)\nproject(p LANGUAGES C)\n\
         find_package(deepwarp 9.0 REQUIRED CONFIG)\n",
    )
    .unwrap();
    let out = Command::new("cmake")
        .arg("-S")
        .arg(&bad)
        .arg("-B")
        .arg(bad.join("build"))
        .arg(format!("-DCMAKE_PREFIX_PATH={}", prefix.display()))
        .output()
        .unwrap();
    assert!(
        !out.status.success(),
        "find_package(deepwarp 9.0) succeeded"
    );
}

/// The installed package from pkg-config: `pkg-config --cflags --libs deepwarp` compiles and
/// links the C example, which prints what the example built in the tree prints.
#[test]
fn c_example_through_pkg_config() {
    if !have("pkg-config") {
        return;
    }
    let t = Tmp::new();
    let prefix = t.path("prefix");
    install(&prefix);
    let pc = prefix.join("lib/pkgconfig");
    let pkg = |args: &[&str]| {
        run_ok(
            Command::new("pkg-config")
                .args(args)
                .env("PKG_CONFIG_PATH", &pc),
        )
    };
    assert_eq!(
        pkg(&["--modversion", "deepwarp"]).trim(),
        env!("CARGO_PKG_VERSION")
    );
    let flags = pkg(&["--cflags", "--libs", "deepwarp"]);
    let flags: Vec<&str> = flags.split_whitespace().collect();
    assert!(flags.contains(&"-ldeepwarp_ffi"), "{flags:?}");
    let example = workspace().join("runtime/ffi/examples/step.c");
    let exe = t.path("step-pkg-config");
    let lib = prefix.join("lib");
    run_ok(
        Command::new(cc())
            .args([
                "-std=c11",
                "-O2",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
            ])
            .arg(&example)
            .args(&flags)
            .arg(format!("-Wl,-rpath,{}", lib.display()))
            .arg("-o")
            .arg(&exe),
    );
    let reference = t.path("step-tree");
    compile(
        &example,
        &[ffi_libs().join("libdeepwarp_ffi.a").to_str().unwrap()],
        &reference,
    );
    let asset = shipped_asset();
    let run = |exe: &Path| run_ok(Command::new(exe).arg(&asset).args(["20", "0.01"]));
    let (via_pkg, in_tree) = (run(&exe), run(&reference));
    assert!(via_pkg.lines().count() > 40, "{via_pkg}");
    assert_eq!(via_pkg, in_tree);
}
