//! Every scene shipped in `fixtures/scenes/` reads, and the files it names resolve inside the
//! repository: the mesh reads, the anchors (regions and `fix_file`) anchor at least one node,
//! and the networks exist. Catches a scene whose relative paths point outside the repository
//! or at a file that was moved.

use deepwarp_eval::body::fixed_dofs;
use deepwarp_eval::scene::Scene;
use deepwarp_fem::mesh;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

#[test]
fn every_shipped_scene_reads_and_its_files_resolve_in_the_repository() {
    let root = repo();
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(root.join("fixtures/scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 8, "{scenes:?}");
    let inside = |p: &Path, what: &str, scene: &Path| {
        let p = p
            .canonicalize()
            .unwrap_or_else(|e| panic!("{}: {what} {}: {e}", scene.display(), p.display()));
        assert!(
            p.starts_with(&root),
            "{}: {what} {} is outside the repository",
            scene.display(),
            p.display()
        );
    };
    let mut with_fix_file = 0;
    for path in &scenes {
        let s = Scene::read(path).unwrap_or_else(|e| panic!("{e}"));
        inside(&s.mesh, "mesh", path);
        let m = mesh::read(&s.mesh).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if let Some(f) = &s.fix_file {
            inside(f, "fix_file", path);
            with_fix_file += 1;
        }
        let fixed = fixed_dofs(&m, &s.fix, s.fix_file.as_deref())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(fixed.iter().any(|&f| f), "{}: no anchor", path.display());
        for net in s.net.iter().chain(&s.net_i8) {
            inside(net, "net", path);
            assert!(net.is_file(), "{}: {}", path.display(), net.display());
        }
    }
    // The dragon scenes anchor the paper's mesh by its `.fixed.txt` file.
    assert!(with_fix_file >= 2, "{with_fix_file}");
}
