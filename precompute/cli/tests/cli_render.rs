//! Render meshes through the binary: `mesh surface` makes the committed fine surface of the
//! training beam, `build --render-mesh` embeds it, `play --out-obj` writes it deformed — at
//! rest exactly the input, under gravity moving with the output nodes (a vertex at a node as
//! that node, a vertex at an edge midpoint as the mean of the edge's two nodes) — and bad
//! render input fails with one line naming the file and the vertex.

mod common;

use common::{Tmp, assert_fails, assert_ok, deepwarp, json};
use deepwarp_fem::mesh::{self, topology};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn fixture(rel: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(rel)
        .to_string_lossy()
        .into_owned()
}

fn beam() -> String {
    fixture("meshes/beam.msh")
}

fn fine() -> String {
    fixture("render/beam-fine.obj")
}

fn build_args<'a>(mesh: &'a str, asset: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "build",
        "--mesh",
        mesh,
        "--material",
        "linear",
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
        asset,
    ];
    args.extend_from_slice(extra);
    args
}

/// `v` and `f` lines of an OBJ file.
fn read_obj(path: &Path) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let (mut v, mut f) = (Vec::new(), Vec::new());
    for line in std::fs::read_to_string(path).unwrap().lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.first() {
            Some(&"v") => v.push([1, 2, 3].map(|k| w[k].parse::<f64>().unwrap())),
            Some(&"f") => f.push([1, 2, 3].map(|k| w[k].parse::<usize>().unwrap())),
            _ => {}
        }
    }
    (v, f)
}

/// The output nodes' displacements and rest positions from a `play --out` frame: the
/// three-number lines, displacements first, then the points.
fn read_frame(path: &Path) -> Vec<([f64; 3], [f64; 3])> {
    let triples: Vec<[f64; 3]> = std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter_map(|l| {
            let w: Vec<f64> = l.split_whitespace().map_while(|x| x.parse().ok()).collect();
            (w.len() == 3).then(|| [w[0], w[1], w[2]])
        })
        .collect();
    let n = triples.len() / 2;
    (0..n).map(|i| (triples[n + i], triples[i])).collect()
}

/// Coordinates as a hash key, in 1e-4 buckets: wide enough for the f32 rounding of a
/// frame's points, narrow beside the fixture's vertex spacing (1/18 by 1/16 by 1/16).
fn key(p: [f64; 3]) -> [i64; 3] {
    p.map(|x| (x * 1e4).round() as i64)
}

#[test]
fn the_fine_surface_fixture_is_what_mesh_surface_makes() {
    let t = Tmp::new();
    let out = t.s("fine.obj");
    let run = deepwarp(&[
        "mesh",
        "surface",
        "--mesh",
        &beam(),
        "--subdivide",
        "2",
        "--out",
        &out,
    ]);
    assert_ok(&run);
    assert_eq!(
        std::fs::read(&out).unwrap(),
        std::fs::read(fine()).unwrap(),
        "fixtures/render/beam-fine.obj is stale: regenerate it (fixtures/README.md)"
    );
    // 27 × 4 × 4 cells: 2 (27·4 + 27·4 + 4·4) = 464 quads, 928 triangles, 16 each after two
    // levels; a closed genus-0 surface has V = T / 2 + 2.
    let (v, f) = read_obj(Path::new(&out));
    assert_eq!(f.len(), 928 * 16);
    assert_eq!(v.len(), f.len() / 2 + 2);
}

#[test]
fn build_embeds_the_fine_surface_and_outputs_the_boundary_nodes() {
    let t = Tmp::new();
    let (mesh, obj, asset, j) = (beam(), fine(), t.s("r.dwa"), t.s("r.json"));
    assert_ok(&deepwarp(&build_args(
        &mesh,
        &asset,
        &["--render-mesh", &obj, "--json", &j],
    )));
    let report = json(Path::new(&j));
    let render = &report["render"];
    assert_eq!(render["vertices"], 7426);
    assert_eq!(render["triangles"], 14848);
    assert_eq!(render["outside"], 0);
    // The surface lies on the boundary faces: its weights touch exactly the boundary nodes.
    let m = mesh::read(Path::new(&mesh)).unwrap();
    let boundary = topology::boundary_nodes(&m).len();
    assert_eq!(report["output_nodes"], boundary);
    assert_eq!(report["stored_nodes"], boundary);
    // With warping the stencil neighbours are stored, but not output.
    let (warped, wj) = (t.s("w.dwa"), t.s("w.json"));
    assert_ok(&deepwarp(&build_args(
        &mesh,
        &warped,
        &["--render-mesh", &obj, "--warping", "--json", &wj],
    )));
    let w = json(Path::new(&wj));
    assert_eq!(w["output_nodes"], boundary);
    assert!(w["stored_nodes"].as_u64().unwrap() > boundary as u64);
}

#[test]
fn play_writes_the_render_mesh_at_rest_and_moved_with_the_output_nodes() {
    let t = Tmp::new();
    let (mesh, obj, asset) = (beam(), fine(), t.s("r.dwa"));
    assert_ok(&deepwarp(&build_args(
        &mesh,
        &asset,
        &["--render-mesh", &obj],
    )));
    let (rest, triangles) = read_obj(Path::new(&obj));

    // Zero load: the input's vertices to 1e-6, its faces exactly.
    let still = t.s("still.obj");
    let play = |load: &str, out_obj: &str, frames: &str| {
        deepwarp(&[
            "play",
            "--asset",
            &asset,
            "--load",
            load,
            "--dt",
            "0.05",
            "--steps",
            "20",
            "--out-obj",
            out_obj,
            "--out",
            frames,
        ])
    };
    assert_ok(&play("gravity:0,0,0", &still, &t.s("still")));
    let (v0, f0) = read_obj(Path::new(&still));
    assert_eq!(f0, triangles);
    assert_eq!(v0.len(), rest.len());
    for (a, b) in v0.iter().zip(&rest) {
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() <= 1e-6, "{a:?} vs {b:?}");
        }
    }

    // Gravity: each render vertex moves as the weights say.
    let moved = t.s("moved.obj");
    let frames = t.s("frames");
    assert_ok(&play("gravity:0,-2,0", &moved, &frames));
    let (v1, _) = read_obj(Path::new(&moved));
    let nodes = read_frame(&Path::new(&frames).join("frame_00020.vtu"));
    let umax = nodes
        .iter()
        .flat_map(|(_, u)| u.iter().map(|x| x.abs()))
        .fold(0.0, f64::max);
    assert!(
        umax > 0.1,
        "the load should bend the beam, max |u| = {umax}"
    );
    // f32 throughout: a position of size ≤ 6 + |u| is exact to a few ulps.
    let tol = 4.0 * f64::from(f32::EPSILON) * (6.0 + umax);
    let vertex_at: HashMap<[i64; 3], usize> =
        rest.iter().enumerate().map(|(i, &p)| (key(p), i)).collect();
    let moved_by = |v: usize| [0, 1, 2].map(|k| v1[v][k] - rest[v][k]);
    // A vertex at a node moves exactly as that node.
    let mut at_nodes = 0;
    let node_u: HashMap<[i64; 3], [f64; 3]> = nodes.iter().map(|&(x, u)| (key(x), u)).collect();
    for (x, u) in &nodes {
        let v = vertex_at[&key(*x)];
        let d = moved_by(v);
        for k in 0..3 {
            assert!(
                (d[k] - u[k]).abs() <= tol,
                "vertex {v}: {d:?} vs node {u:?}"
            );
        }
        at_nodes += 1;
    }
    assert_eq!(at_nodes, nodes.len());
    // A vertex at the midpoint of a boundary edge moves as the mean of its two nodes.
    let m = mesh::read(Path::new(&mesh)).unwrap();
    let x = m.nodes();
    let mut midpoints = 0;
    for f in topology::boundary_faces(&m) {
        for (a, b) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
            let mid = [0, 1, 2].map(|k| 0.5 * (x[a][k] + x[b][k]));
            let v = vertex_at[&key(mid)];
            let (ua, ub) = (node_u[&key(x[a])], node_u[&key(x[b])]);
            let d = moved_by(v);
            for k in 0..3 {
                let want = 0.5 * (ua[k] + ub[k]);
                assert!((d[k] - want).abs() <= tol, "midpoint {v}: {d:?} vs {want}");
            }
            midpoints += 1;
        }
    }
    assert_eq!(midpoints, 3 * 928);
}

#[test]
fn a_small_render_mesh_outputs_only_the_nodes_it_touches() {
    let t = Tmp::new();
    // One triangle through three nodes of the top face near the tip, one just above it
    // (y = 1.01, extrapolated into its nearest tet).
    let obj = t.path("patch.obj");
    std::fs::write(
        &obj,
        "v 6 1 0\nv 6 1 0.25\nv 5.7777777777777777 1 0\nv 5.9 1.01 0.1\nf 1 2 3\nf 1 4 2\n",
    )
    .unwrap();
    let (asset, j) = (t.s("p.dwa"), t.s("p.json"));
    let obj_s = obj.to_string_lossy().into_owned();
    assert_ok(&deepwarp(&build_args(
        &beam(),
        &asset,
        &["--render-mesh", &obj_s, "--warping", "--json", &j],
    )));
    let r = json(Path::new(&j));
    assert_eq!(r["render"]["vertices"], 4);
    assert_eq!(r["render"]["outside"], 1);
    let d = r["render"]["max_outside_distance"].as_f64().unwrap();
    assert!((d - 0.01).abs() < 1e-9, "{d}");
    let outputs = r["output_nodes"].as_u64().unwrap();
    // The three nodes, plus the nodes of the tet the lifted vertex extrapolates from.
    assert!((3..=6).contains(&outputs), "{outputs} output nodes");
    assert!(r["stored_nodes"].as_u64().unwrap() > outputs);
    // At rest the lifted vertex comes back where it was, from extrapolated weights.
    let out = t.s("p.obj");
    assert_ok(&deepwarp(&[
        "play",
        "--asset",
        &asset,
        "--load",
        "gravity:0,0,0",
        "--dt",
        "0.01",
        "--steps",
        "2",
        "--out-obj",
        &out,
    ]));
    let (v, _) = read_obj(Path::new(&out));
    assert!((v[3][1] - 1.01).abs() <= 1e-6 && (v[3][0] - 5.9).abs() <= 1e-6);
}

/// An OBJ whose faces use its vertices out of order (with texture indices): by default the
/// render mesh keeps the file's `v` order, so the deformed mesh `play --out-obj` writes has
/// vertex k where the input's k-th `v` line is; `--render-order gpu` renumbers by first use.
#[test]
fn the_render_mesh_keeps_the_obj_vertex_order() {
    let t = Tmp::new();
    let obj = t.path("shuffled.obj");
    let positions = [
        [6.0, 1.0, 0.0],
        [6.0, 1.0, 0.25],
        [5.777_777_777_777_778, 1.0, 0.0],
    ];
    std::fs::write(
        &obj,
        "v 6 1 0\nv 6 1 0.25\nv 5.7777777777777777 1 0\nvt 0 0\nvt 1 0\nf 3/1 1/2 2/1\n",
    )
    .unwrap();
    let obj_s = obj.to_string_lossy().into_owned();
    for (order, first) in [("file", positions[0]), ("gpu", positions[2])] {
        let asset = t.s(&format!("{order}.dwa"));
        assert_ok(&deepwarp(&build_args(
            &beam(),
            &asset,
            &["--render-mesh", &obj_s, "--render-order", order],
        )));
        let out = t.s(&format!("{order}.obj"));
        assert_ok(&deepwarp(&[
            "play",
            "--asset",
            &asset,
            "--load",
            "gravity:0,0,0",
            "--dt",
            "0.01",
            "--steps",
            "1",
            "--out-obj",
            &out,
        ]));
        let (v, _) = read_obj(Path::new(&out));
        assert_eq!(v.len(), 3);
        let near = |a: [f64; 3], b: [f64; 3]| (0..3).all(|k| (a[k] - b[k]).abs() <= 1e-6);
        assert!(near(v[0], first), "{order}: first vertex {:?}", v[0]);
        if order == "file" {
            assert!(v.iter().zip(&positions).all(|(a, b)| near(*a, *b)), "{v:?}");
        }
    }
}

#[test]
fn bad_render_input_fails_with_one_line_naming_the_file() {
    let t = Tmp::new();
    let asset = t.path("x.dwa");
    let a = asset.to_string_lossy().into_owned();
    let mesh = beam();
    // A file that does not exist.
    let missing = t.s("missing.obj");
    let out = deepwarp(&build_args(&mesh, &a, &["--render-mesh", &missing]));
    assert_fails(&out, "missing.obj", &[&asset]);
    // A face naming a vertex that does not exist.
    let bad = t.path("bad.obj");
    std::fs::write(&bad, "v 1 0.5 0.5\nv 2 0.5 0.5\nv 1 1 0.5\nf 1 2 7\n").unwrap();
    let out = deepwarp(&build_args(
        &mesh,
        &a,
        &["--render-mesh", &bad.to_string_lossy()],
    ));
    assert_fails(
        &out,
        "bad.obj: line 4: face vertex 7 is not one of the file's 3 vertices",
        &[&asset],
    );
    // No faces.
    std::fs::write(&bad, "v 1 0.5 0.5\n").unwrap();
    let out = deepwarp(&build_args(
        &mesh,
        &a,
        &["--render-mesh", &bad.to_string_lossy()],
    ));
    assert_fails(&out, "bad.obj: no faces", &[&asset]);
    // A vertex far outside: named as the OBJ numbers it, with its line and coordinates.
    let far = t.path("far.obj");
    std::fs::write(
        &far,
        "# a comment\nv 1 0.5 0.5\nv 2 0.5 0.5\nv 1 1 0.5\nv 9 0.5 0.5\nf 1 2 3\nf 2 3 4\n",
    )
    .unwrap();
    let out = deepwarp(&build_args(
        &mesh,
        &a,
        &["--render-mesh", &far.to_string_lossy()],
    ));
    assert_fails(
        &out,
        "far.obj:5: vertex 4 at (9, 0.5, 0.5) lies 3.0",
        &[&asset],
    );
    // --render-mesh chooses the output nodes; an explicit set conflicts.
    let out = deepwarp(&build_args(
        &mesh,
        &a,
        &["--render-mesh", &fine(), "--output-nodes", "surface"],
    ));
    assert_fails(&out, "--render-mesh chooses the output nodes", &[&asset]);
    // --out-obj on an asset without a render mesh.
    assert_ok(&deepwarp(&build_args(&mesh, &a, &[])));
    let obj = t.path("none.obj");
    let out = deepwarp(&[
        "play",
        "--asset",
        &a,
        "--load",
        "gravity:0,-1,0",
        "--dt",
        "0.01",
        "--steps",
        "2",
        "--out-obj",
        &obj.to_string_lossy(),
    ]);
    assert_fails(&out, "has no render mesh", &[&obj]);
}
