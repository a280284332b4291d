//! Mesh file IO through the public dispatcher (`mesh::read` / `mesh::write`): round trips
//! for every format, hand-made inputs the writers never produce (1-based TetGen, Gmsh files
//! with boundary triangles and sparse tags), each kind of bad input with its `file:line`
//! message, all-or-nothing writes, and the paper's own meshes (`fixtures/meshes/paper/`) with
//! their anchor and domain files.

use std::path::{Path, PathBuf};
use std::time::Instant;

use deepwarp_fem::mesh::generate::{JointBeam, beam, t_beam};
use deepwarp_fem::mesh::{self, MeshError, TetMesh, topology, vtu};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const FORMATS: [&str; 4] = ["node", "msh", "mesh", "vtu"];

/// A beam whose interior nodes are jittered by up to 20 % of a cell, so coordinates are
/// arbitrary doubles (not short decimals) and a writer that loses digits is caught.
fn jittered_beam() -> TetMesh {
    let m = beam([6.0, 1.0, 1.0], [12, 2, 2]);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let nodes: Vec<[f64; 3]> = m
        .nodes()
        .iter()
        .map(|p| {
            let mut q = *p;
            let inner = p[0] > 0.0 && p[0] < 6.0;
            if inner {
                q[0] += rng.random_range(-0.1..0.1);
            }
            q
        })
        .collect();
    TetMesh::new(nodes, m.tets().to_vec()).unwrap()
}

fn assert_same(a: &TetMesh, b: &TetMesh) {
    assert_eq!(a.node_count(), b.node_count());
    assert_eq!(a.tet_count(), b.tet_count());
    // Shortest round-trip float printing: bit-identical coordinates.
    assert_eq!(a.nodes(), b.nodes());
    assert_eq!(a.tets(), b.tets());
    assert!(((a.volume() - b.volume()) / a.volume()).abs() < 1e-12);
}

#[test]
fn round_trip_every_format() {
    let dir = tempfile::tempdir().unwrap();
    let tee = t_beam(&JointBeam {
        flange: 3.0,
        web: 2.0,
        thickness: 0.4,
        h: 0.3,
    })
    .unwrap();
    for m in [jittered_beam(), tee] {
        for ext in FORMATS {
            let path = dir.path().join(format!("m.{ext}"));
            mesh::write(&path, &m, None).unwrap();
            let read = mesh::read_with_warnings(&path).unwrap();
            assert!(read.warnings.is_empty(), "{ext}: {:?}", read.warnings);
            assert_same(&m, &read.mesh);
        }
        // TetGen: the .ele path names the same pair.
        assert_same(&m, &mesh::read(&dir.path().join("m.ele")).unwrap());
    }
    // No temporary files are left behind: m.node, m.ele, m.msh, m.mesh, m.vtu.
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, ["m.ele", "m.mesh", "m.msh", "m.node", "m.vtu"]);
}

#[test]
fn displacement_round_trips_through_vtu_and_is_skipped_by_msh_reader() {
    let dir = tempfile::tempdir().unwrap();
    let m = jittered_beam();
    let u: Vec<[f64; 3]> = m
        .nodes()
        .iter()
        .map(|p| [0.0, -0.1 * p[0] * p[0] / 3.0, 1e-9 * p[1]])
        .collect();
    let path = dir.path().join("d.vtu");
    mesh::write(&path, &m, Some(&u)).unwrap();
    let read = vtu::read(&path).unwrap();
    assert_same(&m, &read.mesh);
    assert_eq!(read.displacement.as_deref(), Some(&u[..]));
    let path = dir.path().join("d.msh");
    mesh::write(&path, &m, Some(&u)).unwrap();
    assert_same(&m, &mesh::read(&path).unwrap());
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("$NodeData\n1\n\"displacement\""));
}

#[test]
fn bad_displacement_or_format_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let m = beam([1.0, 1.0, 1.0], [1, 1, 1]);
    let short = vec![[0.0; 3]; 3];
    let mut nan = vec![[0.0; 3]; 8];
    nan[5][1] = f64::NAN;
    for (ext, u) in [("vtu", &short), ("msh", &nan), ("node", &vec![[0.0; 3]; 8])] {
        let path = dir.path().join(format!("x.{ext}"));
        let e = mesh::write(&path, &m, Some(u)).unwrap_err();
        assert!(matches!(e, MeshError::Invalid { .. }), "{e}");
    }
    let e = mesh::write(&dir.path().join("x.stl"), &m, None).unwrap_err();
    assert!(matches!(e, MeshError::UnknownFormat { .. }));
    assert!(e.to_string().contains("x.stl"));
    // A missing directory: an IO error naming the target, and nothing created anywhere.
    let e = mesh::write(&dir.path().join("no/such/dir/x.vtu"), &m, None).unwrap_err();
    assert!(matches!(e, MeshError::Io { .. }));
    assert!(e.to_string().contains("x.vtu"));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn existing_file_survives_a_failed_write() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("keep.vtu");
    let small = beam([1.0, 1.0, 1.0], [1, 1, 1]);
    mesh::write(&path, &small, None).unwrap();
    let before = std::fs::read(&path).unwrap();
    let bad = vec![[f64::INFINITY; 3]; 8];
    assert!(mesh::write(&path, &small, Some(&bad)).is_err());
    assert_eq!(std::fs::read(&path).unwrap(), before);
}

fn write_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn tetgen_one_based_with_attributes_and_markers() {
    let dir = tempfile::tempdir().unwrap();
    write_file(
        dir.path(),
        "one.node",
        "# 1-based, one attribute, boundary markers\n5 3 1 1\n\
         1 0 0 0 0.5 1\n2 1 0 0 0.5 1\n3 0 1 0 0.5 1\n4 0 0 1 0.5 1\n5 1 1 1 0.5 0\n",
    );
    write_file(dir.path(), "one.ele", "2 4 1\n1 1 2 3 4 -1\n2 2 4 3 5 -1\n");
    let m = mesh::read(&dir.path().join("one.node")).unwrap();
    assert_eq!(m.tets()[0], [0, 1, 2, 3]);
    assert_eq!(m.node_count(), 5);
    // Tet 2 is listed negatively oriented and comes back positive.
    assert!(m.tet_volume(1) > 0.0);
    assert!((m.volume() - 0.5).abs() < 1e-15);
}

#[test]
fn msh_with_triangles_and_sparse_tags() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(
        dir.path(),
        "sparse.msh",
        "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n\
         $Nodes\n2 5 3 900\n2 7 0 3\n3\n17\n900\n0 0 0\n1 0 0\n0 1 0\n3 1 0 2\n41\n42\n\
         0 0 1\n1 1 1\n$EndNodes\n\
         $Elements\n2 6 1 6\n2 7 2 4\n1 3 17 900\n2 3 17 41\n3 3 900 41\n4 17 900 41\n\
         3 1 4 2\n5 3 17 900 41\n6 17 41 900 42\n$EndElements\n",
    );
    let r = mesh::read_with_warnings(&path).unwrap();
    assert_eq!(r.mesh.node_count(), 5);
    assert_eq!(r.mesh.tet_count(), 2);
    assert_eq!(
        r.warnings,
        ["skipped 4 elements of type 2 (3-node triangles)"]
    );
    // The second tet was listed negatively oriented.
    assert!(r.mesh.tet_volume(1) > 0.0);
    assert!((r.mesh.volume() - (1.0 / 6.0 + 1.0 / 3.0)).abs() < 1e-15);
}

/// Write a small mesh in `ext`, then replace the `line`-th line (1-based) by `new` and read.
fn corrupt(ext: &str, file_ext: &str, line: usize, new: &str) -> (String, String) {
    let dir = tempfile::tempdir().unwrap();
    let m = beam([1.0, 1.0, 1.0], [1, 1, 1]);
    let path = dir.path().join(format!("bad.{ext}"));
    mesh::write(&path, &m, None).unwrap();
    let target = path.with_extension(file_ext);
    let text = std::fs::read_to_string(&target).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[line - 1] = new;
    std::fs::write(&target, lines.join("\n") + "\n").unwrap();
    let e = mesh::read(&path).unwrap_err();
    assert!(matches!(e, MeshError::Parse { .. }), "{e}");
    let name = target.display().to_string();
    (e.to_string(), name)
}

/// Each bad input names the file and the 1-based line. Line numbers follow the writers'
/// layouts for the 8-node cube (TetGen: nodes from line 2, tets from line 2 of the .ele;
/// Gmsh: coordinates from line 19, elements from line 31; Medit: vertices from line 6, tets
/// from line 17; VTU: coordinates from line 7, connectivity from line 19).
#[test]
fn bad_inputs_name_file_and_line() {
    let cases: [(&str, &str, usize, &str, &str); 16] = [
        ("node", "node", 3, "1 1 zero 0", "malformed number 'zero'"),
        ("node", "node", 3, "1 1 0", "expected 4 values"),
        (
            "node",
            "ele",
            2,
            "0 0 1 3 8",
            "tet references node 8 but there are 8 nodes",
        ),
        ("node", "ele", 2, "0 0 1 2 3", "degenerate tet"),
        ("node", "node", 9, "7 1 1 NaN", "non-finite coordinate"),
        ("msh", "msh", 20, "1 0 0.0.0", "malformed number '0.0.0'"),
        (
            "msh",
            "msh",
            31,
            "1 1 2 4 9",
            "tet references node 9 but no $Nodes block",
        ),
        ("msh", "msh", 31, "1 1 2 3 4", "degenerate tet"),
        ("msh", "msh", 20, "inf 0 0", "non-finite coordinate"),
        ("mesh", "mesh", 7, "1 0 0", "expected 4 values"),
        (
            "mesh",
            "mesh",
            17,
            "1 2 4 9 0",
            "tet references node 9 but there are 8 nodes",
        ),
        ("mesh", "mesh", 17, "1 2 3 4 0", "degenerate tet"),
        ("mesh", "mesh", 6, "-inf 0 0 0", "non-finite coordinate"),
        (
            "vtu",
            "vtu",
            7,
            "          1 0 oops",
            "malformed number 'oops'",
        ),
        (
            "vtu",
            "vtu",
            19,
            "          0 1 3 8",
            "tet references node 8 but there are 8 nodes",
        ),
        ("vtu", "vtu", 19, "          0 1 2 3", "degenerate tet"),
    ];
    for (ext, file_ext, line, new, want) in cases {
        let (msg, name) = corrupt(ext, file_ext, line, new);
        let prefix = format!("{name}:{line}: ");
        assert!(
            msg.starts_with(&prefix) && msg.contains(want),
            "{ext} line {line}: got '{msg}', want '{prefix}…{want}…'"
        );
    }
}

/// Cut each file inside its node data; the error points at the (new) last line.
#[test]
fn truncated_files_point_at_their_end() {
    for (ext, keep) in [("node", 8), ("msh", 9), ("mesh", 9), ("vtu", 9)] {
        let dir = tempfile::tempdir().unwrap();
        let m = beam([1.0, 1.0, 1.0], [1, 1, 1]);
        let path = dir.path().join(format!("cut.{ext}"));
        mesh::write(&path, &m, None).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let kept: Vec<&str> = text.lines().take(keep).collect();
        std::fs::write(&path, kept.join("\n")).unwrap();
        let msg = mesh::read(&path).unwrap_err().to_string();
        let want = format!("{}:{keep}: unexpected end of file", path.display());
        assert!(msg.starts_with(&want), "{ext}: {msg}");
    }
}

#[test]
fn missing_and_unknown_files() {
    let dir = tempfile::tempdir().unwrap();
    for ext in FORMATS {
        let path = dir.path().join(format!("absent.{ext}"));
        let e = mesh::read(&path).unwrap_err();
        assert!(matches!(e, MeshError::Io { .. }), "{e}");
        assert!(e.to_string().contains("absent."), "{e}");
    }
    // Only the .ele half of a pair missing: the message names the .ele.
    let m = beam([1.0, 1.0, 1.0], [1, 1, 1]);
    let node = dir.path().join("half.node");
    mesh::write(&node, &m, None).unwrap();
    std::fs::remove_file(dir.path().join("half.ele")).unwrap();
    assert!(
        mesh::read(&node)
            .unwrap_err()
            .to_string()
            .contains("half.ele")
    );
    let e = mesh::read(Path::new("model.stl")).unwrap_err();
    assert!(matches!(e, MeshError::UnknownFormat { .. }));
    assert!(e.to_string().starts_with("model.stl: unknown mesh format"));
}

#[test]
fn msh_version_2_is_rejected_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(
        dir.path(),
        "old.msh",
        "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n0\n$EndNodes\n",
    );
    let msg = mesh::read(&path).unwrap_err().to_string();
    assert!(
        msg.contains("old.msh:2: MSH version 2.2 is not supported"),
        "{msg}"
    );
}

/// A file of the paper's meshes, committed under `fixtures/meshes/paper/`.
fn paper(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/meshes/paper")
        .join(name)
}

/// The whitespace-separated integers of a text file.
fn integers(path: &Path) -> Vec<usize> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.split_whitespace()
        .map(|t| {
            t.parse()
                .unwrap_or_else(|e| panic!("{}: '{t}': {e}", path.display()))
        })
        .collect()
}

#[test]
fn paper_dummybar_counts_and_volume() {
    let r = mesh::read_with_warnings(&paper("dummybar.1.node")).unwrap();
    let m = r.mesh;
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    assert_eq!((m.node_count(), m.tet_count()), (967, 2629));
    let [lo, hi] = m.bbox();
    assert_eq!(lo, [-3.0, -0.5, -0.5]);
    assert_eq!(hi, [3.0, 0.5, 0.5]);
    assert!((m.volume() - 6.0).abs() < 1e-9, "{}", m.volume());
    let c = topology::face_census(&m);
    assert_eq!((c.mismatched, c.nonmanifold), (0, 0));
    // TetGen's -q bounds the radius-edge ratio, not dihedral angles: this mesh's worst tet
    // has 4.2° (measured here; pinned to catch a change in the angle code or the reader).
    assert!(
        (m.min_dihedral_deg() - 4.2048).abs() < 1e-3,
        "{}",
        m.min_dihedral_deg()
    );
}

#[test]
fn paper_dragon_and_armadillo_counts() {
    for (name, nodes, tets) in [
        ("dragon.1.node", 13749, 51850),
        ("armadillo.1.ele", 13776, 52278),
    ] {
        let start = Instant::now();
        let m = mesh::read(&paper(name)).unwrap();
        let took = start.elapsed();
        eprintln!("read {name}: {:.1} ms", took.as_secs_f64() * 1e3);
        assert_eq!((m.node_count(), m.tet_count()), (nodes, tets), "{name}");
        // A tetrahedralized closed surface: consistently oriented and manifold.
        let c = topology::face_census(&m);
        assert_eq!((c.mismatched, c.nonmanifold), (0, 0), "{name}");
        assert_eq!(4 * m.tet_count(), c.boundary + 2 * c.interior, "{name}");
    }
}

/// The anchor files are as `fixtures/meshes/README.md` describes them: the count, then
/// 0-based DOF indices, all three DOFs of each anchored node, distinct and in range; the
/// armadillo's domain file is the domain count, the tet count, then one id per tet, every
/// domain non-empty.
#[test]
fn paper_anchor_and_domain_files_have_their_documented_layout() {
    for (name, anchored_nodes) in [("dummybar", 49), ("dragon", 107), ("armadillo", 528)] {
        let m = mesh::read(&paper(&format!("{name}.1.node"))).unwrap();
        let v = integers(&paper(&format!("{name}.1.fixed.txt")));
        let (count, dofs) = (v[0], &v[1..]);
        assert_eq!(dofs.len(), count, "{name}");
        let set: std::collections::BTreeSet<usize> = dofs.iter().copied().collect();
        assert_eq!(set.len(), count, "{name}: repeated DOFs");
        assert!(set.iter().all(|&d| d < 3 * m.node_count()), "{name}");
        let nodes: std::collections::BTreeSet<usize> = set.iter().map(|d| d / 3).collect();
        assert_eq!(nodes.len(), anchored_nodes, "{name}");
        assert_eq!(
            count,
            3 * anchored_nodes,
            "{name}: a node with only some DOFs anchored"
        );
        if name == "dummybar" {
            // The beam is clamped at its x = +3 face.
            assert!(nodes.iter().all(|&i| m.nodes()[i][0] == 3.0));
        }
    }
    let m = mesh::read(&paper("armadillo.1.ele")).unwrap();
    let v = integers(&paper("armadillo.1.domains.txt"));
    let (domains, tets, ids) = (v[0], v[1], &v[2..]);
    assert_eq!(
        (domains, tets, ids.len()),
        (15, m.tet_count(), m.tet_count())
    );
    let mut size = vec![0usize; domains];
    for &d in ids {
        assert!(d < domains, "domain id {d}");
        size[d] += 1;
    }
    assert!(size.iter().all(|&s| s > 0), "{size:?}");
}
