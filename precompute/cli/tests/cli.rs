//! The `deepwarp` command line as a user meets it: every bad input exits non-zero with one
//! line naming the problem and writes no output file; the documented JSON fields exist.

mod common;

use common::*;

use std::path::{Path, PathBuf};

/// A file of the paper's meshes, committed under `fixtures/meshes/paper/`.
fn paper(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/meshes/paper")
        .join(name)
}

fn small_beam(t: &Tmp) -> String {
    let mesh = t.s("beam.msh");
    let out = deepwarp(&[
        "mesh",
        "beam",
        "--size",
        "1,0.2,0.2",
        "--cells",
        "10,2,2",
        "-o",
        &mesh,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    mesh
}

fn solve_args<'a>(mesh: &'a str, json: &'a str) -> Vec<&'a str> {
    vec![
        "solve",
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
        "--load",
        "nodes:x>=0.999:0,-1,0",
        "--probe",
        "x>=0.999",
        "--json",
        json,
    ]
}

#[test]
fn mesh_info_reports_the_contract_fields() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let info = t.s("info.json");
    let out = deepwarp(&["mesh", "info", &mesh, "--json", &info]);
    assert!(out.status.success());
    let v = json(Path::new(&info));
    assert_eq!(v["nodes"], 11 * 3 * 3);
    assert_eq!(v["tets"], 6 * 10 * 2 * 2);
    assert!((v["volume"].as_f64().unwrap() - 0.04).abs() < 1e-12);
    assert!(v["min_dihedral_deg"].as_f64().unwrap() > 0.0);
    assert_eq!(v["bbox"][1][0].as_f64().unwrap(), 1.0);
}

#[test]
fn mesh_info_reads_the_paper_beam_node_file() {
    let t = Tmp::new();
    let info = t.s("info.json");
    let node = paper("dummybar.1.node");
    let out = deepwarp(&["mesh", "info", node.to_str().unwrap(), "--json", &info]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(Path::new(&info));
    assert_eq!(v["nodes"], 967);
    assert_eq!(v["tets"], 2629);
}

/// `mesh info` of a mesh the new generators wrote, as JSON.
fn generated_info(t: &Tmp, args: &[&str], file: &str) -> serde_json::Value {
    let mesh = t.s(file);
    let mut a = vec!["mesh"];
    a.extend_from_slice(args);
    a.extend_from_slice(&["-o", &mesh]);
    assert_ok(&deepwarp(&a));
    let info = t.s("info.json");
    assert_ok(&deepwarp(&["mesh", "info", &mesh, "--json", &info]));
    json(Path::new(&info))
}

#[test]
fn mesh_prism_cylinder_and_profiled_beam_are_read_back_by_info() {
    let t = Tmp::new();
    let close = |v: &serde_json::Value, want: f64| (v.as_f64().unwrap() - want).abs() < 1e-9;
    // Pentagon, 2 rings (1 + 5·3 = 16 section points, 5·4 = 20 triangles), 4 layers.
    let v = generated_info(
        &t,
        &[
            "prism", "--sides", "5", "--radius", "0.6", "--layers", "4", "--rings", "2",
        ],
        "p.vtu",
    );
    assert_eq!(v["nodes"], 5 * 16);
    assert_eq!(v["tets"], 3 * 4 * 20);
    let pentagon = 2.5 * 0.36 * 72f64.to_radians().sin();
    assert!(close(&v["volume"], 6.0 * pentagon));
    assert!(close(&v["bbox"][1][2], 0.5 + 0.6));
    // Cylinder, 2 rings (1 + 6·3 = 19 points, 24 triangles, a 12-gon), 3 layers, a bulge.
    let v = generated_info(
        &t,
        &[
            "cylinder",
            "--radius",
            "0.5",
            "--length",
            "3",
            "--layers",
            "3",
            "--rings",
            "2",
            "--center",
            "0,-1",
            "--profile",
            "bigger-middle",
        ],
        "c.msh",
    );
    assert_eq!(v["nodes"], 4 * 19);
    assert_eq!(v["tets"], 3 * 3 * 24);
    assert!(close(&v["bbox"][0][0], 0.0) && close(&v["bbox"][1][0], 3.0));
    // The top of the section, at station x = 1 (t = 1/3, half way up the bump): scale
    // 1 + 0.3 · ½(1 + cos(π/2)) = 1.15 about the axis z = −1.
    assert!(close(&v["bbox"][1][2], -1.0 + 0.5 * 1.15));
    // A box beam moved by --origin and tapered to 0.6 at its left end (x = 1).
    let v = generated_info(
        &t,
        &[
            "beam",
            "--size",
            "2,1,1",
            "--cells",
            "4,2,2",
            "--origin",
            "1,-0.5,-0.5",
            "--profile",
            "smaller-left",
        ],
        "b.mesh",
    );
    assert_eq!(v["tets"], 6 * 16);
    assert!(close(&v["bbox"][0][0], 1.0) && close(&v["bbox"][1][1], 0.5));
    // Layers of the frustum from scale 0.6 to 1: A h (s₀² + s₀s₁ + s₁²)/3 per cell layer.
    let s = [0.6, 0.7, 0.8, 0.9, 1.0];
    let vol: f64 = s
        .windows(2)
        .map(|w| 0.5 * (w[0] * w[0] + w[0] * w[1] + w[1] * w[1]) / 3.0)
        .sum();
    assert!(close(&v["volume"], vol));
}

#[test]
fn bad_mesh_generator_flags_fail_cleanly() {
    let t = Tmp::new();
    let out = t.path("m.msh");
    let o = out.to_str().unwrap();
    let prism = |sides: &str, radius: &str, extra: &[&str]| {
        let mut a = vec!["mesh", "prism", "--sides", sides, "--radius", radius];
        a.extend_from_slice(extra);
        a.extend_from_slice(&["-o", o]);
        deepwarp(&a)
    };
    assert_ok(&prism("5", "0.6", &["--layers", "2", "--rings", "1"]));
    std::fs::remove_file(&out).unwrap();
    assert_fails(&prism("2", "0.6", &[]), "3 to 64 sides", &[&out]);
    assert_fails(&prism("5", "-1", &[]), "radius must be positive", &[&out]);
    assert_fails(
        &prism("5", "0.6", &["--layers", "0"]),
        "at least 1",
        &[&out],
    );
    assert_fails(
        &prism("5", "0.6", &["--profile", "wobbly"]),
        "invalid profile 'wobbly'",
        &[&out],
    );
    assert_fails(
        &prism("5", "0.6", &["--profile", "left:0"]),
        "invalid profile",
        &[&out],
    );
    assert_fails(
        &prism("5", "0.6", &["--center", "1"]),
        "--center '1'",
        &[&out],
    );
    assert_fails(
        &prism("5", "0.6", &["--rings", "100000"]),
        "more than",
        &[&out],
    );
    let beam = |extra: &[&str]| {
        let mut a = vec!["mesh", "beam", "--size", "6,1,1", "--cells", "6,1,1"];
        a.extend_from_slice(extra);
        a.extend_from_slice(&["-o", o]);
        deepwarp(&a)
    };
    assert_fails(&beam(&["--origin", "0,0"]), "--origin '0,0'", &[&out]);
    assert_fails(
        &beam(&["--profile", "middle:-2"]),
        "invalid profile",
        &[&out],
    );
    let missing = t.path("no/such/dir/m.msh");
    let a = [
        "mesh",
        "cylinder",
        "--radius",
        "0.5",
        "-o",
        missing.to_str().unwrap(),
    ];
    assert_fails(&deepwarp(&a), "does not exist", &[&missing]);
}

#[test]
fn static_solve_reports_the_contract_fields() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let out_json = t.s("r.json");
    let vtu = t.s("u.vtu");
    let mut args = solve_args(&mesh, &out_json);
    args.extend(["--out", &vtu]);
    let out = deepwarp(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(Path::new(&out_json));
    for key in [
        "nodes",
        "tets",
        "material",
        "converged",
        "newton_iterations",
        "max_displacement",
        "probe_displacement",
        "wall_seconds",
        "residual",
        "tolerance",
        "load_scale",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["converged"], true);
    assert_eq!(v["material"], "neo-hookean");
    assert!(
        v["probe_displacement"][1].as_f64().unwrap() < 0.0,
        "the tip goes down"
    );
    // Converged by the load-relative tolerance, or (documented) at the round-off floor.
    let residual = v["residual"].as_f64().unwrap();
    let bound = if v["converged_at_roundoff"] == true {
        v["roundoff_floor"].as_f64().unwrap()
    } else {
        v["tolerance"].as_f64().unwrap()
    };
    assert!(residual <= bound, "{residual} > {bound}");
    assert!(Path::new(&vtu).exists());
}

#[test]
fn dynamic_solve_reports_one_trajectory_row_per_step() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let out_json = t.s("r.json");
    let mut args = solve_args(&mesh, &out_json);
    args.extend([
        "--dynamic",
        "--dt",
        "0.01",
        "--steps",
        "7",
        "--integrator",
        "backward-euler",
    ]);
    let out = deepwarp(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(Path::new(&out_json));
    let traj = v["probe_trajectory"].as_array().unwrap();
    assert_eq!(traj.len(), 7);
    assert!(
        (traj[6][0].as_f64().unwrap() - 0.07).abs() < 1e-12,
        "t after the step"
    );
    assert_eq!(traj[0].as_array().unwrap().len(), 4);
}

#[test]
fn bad_inputs_fail_cleanly() {
    let t = Tmp::new();
    let mesh = small_beam(&t);
    let j = t.s("out.json");
    let jp = t.path("out.json");
    let run = |edit: &dyn Fn(&mut Vec<String>)| {
        let mut a: Vec<String> = solve_args(&mesh, &j)
            .into_iter()
            .map(String::from)
            .collect();
        edit(&mut a);
        let refs: Vec<&str> = a.iter().map(String::as_str).collect();
        deepwarp(&refs)
    };
    let set = |flag: &'static str, value: &'static str| {
        move |a: &mut Vec<String>| match a.iter().position(|x| x == flag) {
            Some(i) => a[i + 1] = value.to_string(),
            None => a.extend([flag.to_string(), value.to_string()]),
        }
    };
    assert_fails(
        &run(&set("--mesh", "/nonexistent/beam.msh")),
        "/nonexistent/beam.msh",
        &[&jp],
    );
    assert_fails(&run(&set("--poisson", "0.5")), "Poisson", &[&jp]);
    assert_fails(&run(&set("--poisson", "-1.2")), "Poisson", &[&jp]);
    assert_fails(&run(&set("--young", "0")), "Young", &[&jp]);
    assert_fails(&run(&set("--young", "-5")), "Young", &[&jp]);
    assert_fails(&run(&set("--young", "inf")), "Young", &[&jp]);
    assert_fails(&run(&set("--young", "NaN")), "Young", &[&jp]);
    assert_fails(
        &run(&set("--material", "rubber")),
        "unknown material 'rubber'",
        &[&jp],
    );
    assert_fails(&run(&set("--fix", "x<=-5")), "matches no node", &[&jp]);
    assert_fails(&run(&set("--fix", "x<==0")), "invalid region", &[&jp]);
    assert_fails(&run(&set("--probe", "q>1")), "invalid region", &[&jp]);
    assert_fails(&run(&set("--probe", "x>5")), "matches no node", &[&jp]);
    assert_fails(
        &run(&set("--load", "gravity:0,NaN,0")),
        "not finite",
        &[&jp],
    );
    assert_fails(
        &run(&set("--load", "gravity:0,inf,0")),
        "not finite",
        &[&jp],
    );
    assert_fails(
        &run(&set("--load", "nodes:x>7:0,1,0")),
        "matches no node",
        &[&jp],
    );
    assert_fails(&run(&set("--density", "-1")), "density", &[&jp]);
    // A Newton solve that cannot converge in the iterations allowed: the JSON says so.
    let out = run(&|a: &mut Vec<String>| {
        set("--load", "nodes:x>=0.999:0,-2000,0")(a);
        a.extend(["--max-iterations".into(), "1".into()]);
    });
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("did not converge"),
        "{err}"
    );
    assert_eq!(json(&jp)["converged"], false);
}

#[test]
fn bad_mesh_files_name_file_and_line() {
    let t = Tmp::new();
    let info = t.path("info.json");
    let node = t.path("bad.node");
    let ele = t.path("bad.ele");
    let nodes = "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n";
    // Index out of range on line 2 of the .ele.
    std::fs::write(&node, nodes).unwrap();
    std::fs::write(&ele, "1 4 0\n0 0 1 2 9\n").unwrap();
    let out = deepwarp(&[
        "mesh",
        "info",
        node.to_str().unwrap(),
        "--json",
        info.to_str().unwrap(),
    ]);
    assert_fails(&out, "bad.ele:2", &[&info]);
    // A degenerate (flat) tet.
    std::fs::write(&node, "4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 1 1 0\n").unwrap();
    std::fs::write(&ele, "1 4 0\n0 0 1 2 3\n").unwrap();
    let out = deepwarp(&[
        "mesh",
        "info",
        node.to_str().unwrap(),
        "--json",
        info.to_str().unwrap(),
    ]);
    assert_fails(&out, "degenerate", &[&info]);
    // A malformed coordinate on line 3 of the .node.
    std::fs::write(&node, "4 3 0 0\n0 0 0 0\n1 1 zero 0\n2 0 1 0\n3 0 0 1\n").unwrap();
    std::fs::write(&ele, "1 4 0\n0 0 1 2 3\n").unwrap();
    let out = deepwarp(&[
        "mesh",
        "info",
        node.to_str().unwrap(),
        "--json",
        info.to_str().unwrap(),
    ]);
    assert_fails(&out, "bad.node:3", &[&info]);
}

#[test]
fn fix_file_from_the_paper_anchors_the_beam() {
    let t = Tmp::new();
    let j = t.s("r.json");
    let node = paper("dummybar.1.node");
    let fixed = paper("dummybar.1.fixed.txt");
    let out = deepwarp(&[
        "solve",
        "--mesh",
        node.to_str().unwrap(),
        "--fix-file",
        fixed.to_str().unwrap(),
        "--material",
        "linear",
        "--young",
        "30",
        "--poisson",
        "0.2",
        "--density",
        "1",
        "--load",
        "gravity:0,-0.01,0",
        "--probe",
        "x<=-2.999",
        "--json",
        &j,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(Path::new(&j));
    assert_eq!(v["converged"], true);
    // The free end (x = -3) sags under gravity; the anchored end is x = +3.
    assert!(v["probe_displacement"][1].as_f64().unwrap() < 0.0);
    // A fix file with a DOF beyond the mesh is rejected with its line.
    let bad = t.path("bad.fixed.txt");
    std::fs::write(&bad, "2\n0\n999999\n").unwrap();
    let out = deepwarp(&[
        "solve",
        "--mesh",
        node.to_str().unwrap(),
        "--fix-file",
        bad.to_str().unwrap(),
        "--material",
        "linear",
        "--young",
        "30",
        "--poisson",
        "0.2",
        "--load",
        "gravity:0,-1,0",
        "--json",
        &j,
    ]);
    assert_fails(&out, "bad.fixed.txt:3", &[]);
}
