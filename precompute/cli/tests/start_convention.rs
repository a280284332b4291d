//! The start convention shared by the host's dynamics and the runtime: a body starts at rest
//! with no load at t = 0, and the load acts from the first step's end on (Newmark a₀ = 0).
//!
//! Regression: `deepwarp solve --dynamic` used to start from a₀ = M⁻¹ f(0) while the runtime
//! (`deepwarp play`) starts at rest with a₀ = 0, so with every mode kept the two trajectories
//! of the same linear body differed by 1.2e-2 relative. Now they agree to the runtime's f32
//! round-off.

mod common;

use common::*;

#[test]
fn solve_dynamic_and_play_with_every_mode_give_the_same_trajectory() {
    let t = Tmp::new();
    let mesh = t.s("beam.msh");
    assert_ok(&deepwarp(&[
        "mesh",
        "beam",
        "--size",
        "1,0.2,0.2",
        "--cells",
        "6,1,1",
        "-o",
        &mesh,
    ]));
    // 7 × 2 × 2 grid, the 4 nodes at x = 0 clamped: 24 free nodes, 72 free DOFs, all kept.
    let body = [
        "--mesh",
        &mesh,
        "--young",
        "1e5",
        "--poisson",
        "0.3",
        "--fix",
        "x<=0.001",
    ];
    let asset = t.s("all.dwa");
    let mut build = vec!["build"];
    build.extend(body);
    build.extend([
        "--material",
        "linear",
        "--modes",
        "72",
        "--rayleigh",
        "0.5,1e-3",
        "-o",
        &asset,
    ]);
    assert_ok(&deepwarp(&build));

    let run = ["--dt", "0.01", "--steps", "40", "--probe", "x>=0.999"];
    let loads = [
        "--load",
        "gravity:0,-9.81,0",
        "--load",
        "nodes:x>=0.999:0,-1,0.5",
    ];
    let solve_json = t.s("solve.json");
    let mut solve = vec!["solve", "--material", "linear", "--dynamic"];
    solve.extend(body);
    solve.extend(run);
    solve.extend(loads);
    solve.extend(["--rayleigh", "0.5,1e-3", "--json", &solve_json]);
    assert_ok(&deepwarp(&solve));

    let play_json = t.s("play.json");
    let mut play = vec!["play", "--asset", &asset];
    play.extend(run);
    play.extend(loads);
    play.extend(["--json", &play_json]);
    assert_ok(&deepwarp(&play));

    let rows = |p: &str| -> Vec<Vec<f64>> {
        json(std::path::Path::new(p))["probe_trajectory"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                r.as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect()
            })
            .collect()
    };
    let (host, runtime) = (rows(&solve_json), rows(&play_json));
    assert_eq!(host.len(), 40);
    assert_eq!(runtime.len(), 40);
    let scale = host
        .iter()
        .flat_map(|r| r[1..].iter())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(scale > 1e-3, "the probe barely moved: {scale}");
    let mut worst = 0.0f64;
    for (h, r) in host.iter().zip(&runtime) {
        assert!(
            (h[0] - r[0]).abs() < 1e-12,
            "times differ: {} vs {}",
            h[0],
            r[0]
        );
        for k in 1..4 {
            worst = worst.max((h[k] - r[k]).abs() / scale);
        }
    }
    assert!(
        worst < 1e-5,
        "solve vs play, every mode kept: {worst:.3e} relative"
    );
}
