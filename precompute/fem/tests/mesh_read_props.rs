//! Every mesh reader, fed bytes it was never meant to see, returns a mesh or an error and
//! never panics: random bytes, and valid files of each format with bytes flipped, deleted,
//! duplicated or cut short (the mutations that reach past the first line and into index,
//! count and coordinate parsing).

use deepwarp_fem::mesh::generate::beam;
use deepwarp_fem::mesh::{self, TetMesh};
use proptest::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

const FORMATS: [&str; 4] = ["node", "msh", "mesh", "vtu"];

type File = (&'static str, Vec<u8>, Option<Vec<u8>>);

/// A valid file of each format for a small beam, as bytes (TetGen: the `.node` and `.ele`).
fn valid_files() -> &'static [File] {
    static FILES: OnceLock<Vec<File>> = OnceLock::new();
    FILES.get_or_init(written_files)
}

fn written_files() -> Vec<File> {
    let dir = tempfile::tempdir().unwrap();
    let m = beam([2.0, 1.0, 1.0], [2, 1, 1]);
    FORMATS
        .iter()
        .map(|&ext| {
            let path = dir.path().join(format!("m.{ext}"));
            mesh::write(&path, &m, None).unwrap();
            let ele = (ext == "node").then(|| std::fs::read(path.with_extension("ele")).unwrap());
            (ext, std::fs::read(&path).unwrap(), ele)
        })
        .collect()
}

/// Reads `bytes` as a `.ext` file (with `ele` beside a `.node`): the reader may refuse it, but
/// whatever it accepts is a valid mesh.
fn read(dir: &Path, ext: &str, bytes: &[u8], ele: Option<&[u8]>) {
    let path = dir.join(format!("f.{ext}"));
    std::fs::write(&path, bytes).unwrap();
    if let Some(e) = ele {
        std::fs::write(path.with_extension("ele"), e).unwrap();
    }
    if let Ok(r) = mesh::read_with_warnings(&path) {
        let m = r.mesh;
        // Rebuilding checks every index, coordinate and orientation again.
        TetMesh::new(m.nodes().to_vec(), m.tets().to_vec()).unwrap();
        assert!((0..m.tet_count()).all(|t| mesh::signed_volume(m.tet_positions(t)) > 0.0));
    }
}

/// One edit of a byte string.
#[derive(Clone, Debug)]
enum Edit {
    Set(usize, u8),
    Delete(usize),
    Duplicate(usize, usize),
    Truncate(usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<usize>(), prop::sample::select(b"0123456789-+.eE \n\t#$x\x00\xff".to_vec()))
            .prop_map(|(i, b)| Edit::Set(i, b)),
        2 => any::<usize>().prop_map(Edit::Delete),
        1 => (any::<usize>(), 1usize..40).prop_map(|(i, n)| Edit::Duplicate(i, n)),
        1 => any::<usize>().prop_map(Edit::Truncate),
    ]
}

fn apply(bytes: &mut Vec<u8>, e: &Edit) {
    if bytes.is_empty() {
        return;
    }
    let at = |i: usize| i % bytes.len();
    match *e {
        Edit::Set(i, b) => {
            let i = at(i);
            bytes[i] = b;
        }
        Edit::Delete(i) => {
            let i = at(i);
            bytes.remove(i);
        }
        Edit::Duplicate(i, n) => {
            let i = at(i);
            let end = (i + n).min(bytes.len());
            let copy = bytes[i..end].to_vec();
            bytes.splice(i..i, copy);
        }
        Edit::Truncate(i) => {
            let i = at(i);
            bytes.truncate(i);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn random_bytes_are_refused_without_panic(
        format in 0usize..FORMATS.len(),
        bytes in prop::collection::vec(any::<u8>(), 0..256),
    ) {
        let dir = tempfile::tempdir().unwrap();
        read(dir.path(), FORMATS[format], &bytes, Some(&bytes));
    }

    #[test]
    fn edited_valid_files_read_or_fail_without_panic(
        format in 0usize..FORMATS.len(),
        edits in prop::collection::vec(edit(), 1..6),
        edit_ele in any::<bool>(),
    ) {
        let files = valid_files();
        let (ext, mut bytes, mut ele) = files[format].clone();
        for e in &edits {
            match (&mut ele, edit_ele) {
                (Some(ele), true) => apply(ele, e),
                _ => apply(&mut bytes, e),
            }
        }
        let dir = tempfile::tempdir().unwrap();
        read(dir.path(), ext, &bytes, ele.as_deref());
    }
}
