//! Helpers shared by the CLI integration tests: run the `deepwarp` binary, assert a clean
//! success or a clean failure, temporary folders, JSON files.
// Each test binary uses its own subset of these.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the binary under test (`DEEPWARP_BIN` overrides it, e.g. to test an installed copy).
/// `deepwarp ARGS` run in `dir`.
pub fn deepwarp_in(dir: &Path, args: &[&str]) -> Output {
    let bin = std::env::var_os("DEEPWARP_BIN").map_or_else(
        || PathBuf::from(env!("CARGO_BIN_EXE_deepwarp")),
        PathBuf::from,
    );
    Command::new(bin)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the deepwarp binary runs")
}

pub fn deepwarp(args: &[&str]) -> Output {
    let bin = std::env::var_os("DEEPWARP_BIN").map_or_else(
        || PathBuf::from(env!("CARGO_BIN_EXE_deepwarp")),
        PathBuf::from,
    );
    Command::new(bin)
        .args(args)
        .output()
        .expect("the deepwarp binary runs")
}

/// A successful run.
#[track_caller]
pub fn assert_ok(out: &Output) {
    assert!(
        out.status.success(),
        "expected success; stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A failed run: non-zero exit, exactly one stderr line containing `needle`, and none of
/// `outputs` created.
#[track_caller]
pub fn assert_fails(out: &Output, needle: &str, outputs: &[&Path]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "expected failure, got success; stderr: {err}"
    );
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one-line error expected, got: {err}"
    );
    assert!(
        err.contains(needle),
        "error should mention '{needle}', got: {err}"
    );
    for p in outputs {
        assert!(
            !p.exists(),
            "{} must not be written on failure",
            p.display()
        );
    }
}

/// A temporary folder, removed when dropped.
pub struct Tmp(pub tempfile::TempDir);

impl Tmp {
    pub fn new() -> Self {
        Tmp(tempfile::tempdir().unwrap())
    }
    pub fn path(&self, name: &str) -> PathBuf {
        self.0.path().join(name)
    }
    pub fn s(&self, name: &str) -> String {
        self.path(name).to_string_lossy().into_owned()
    }
}

/// A JSON file, parsed.
pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The small test beam: 6 × 1 × 1, 12 × 2 × 2 cells (117 nodes), written as `b.msh` in `t`;
/// anchor it with `--fix "x<=0.001"`.
pub fn small_beam(t: &Tmp) -> String {
    let mesh = t.s("b.msh");
    assert_ok(&deepwarp(&[
        "mesh", "beam", "--size", "6,1,1", "--cells", "12,2,2", "-o", &mesh,
    ]));
    mesh
}

/// A tiny Neo-Hookean network for `mesh` (k = 1e5, ν = 0.3, clamped at x = 0): `poses`
/// directional training poses and 3 epochs, written as `nh.dwn` in `t`.
pub fn tiny_net(t: &Tmp, mesh: &str, poses: &str) -> String {
    let data = t.s("data");
    assert_ok(&deepwarp(&[
        "train-data",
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
        "--poses",
        poses,
        "--seed",
        "5",
        "-o",
        &data,
    ]));
    let net = t.s("nh.dwn");
    assert_ok(&deepwarp(&[
        "train",
        "--data",
        &data,
        "--material",
        "neo-hookean",
        "--epochs",
        "3",
        "-o",
        &net,
    ]));
    net
}
