//! TetGen `.node` / `.ele` files (the paper's own meshes are in this format).
//!
//! `.node`: a header `N dim nattr nbound` (dim = 3), then N lines `index x y z [attr…]
//! [marker]`. `.ele`: a header `T nodes_per_tet nattr` (4: linear tets only), then T lines
//! `index n₀ n₁ n₂ n₃ [attr…]`. `#` starts a comment; blank lines are ignored. Nodes are
//! numbered consecutively from 0 or from 1: the first node's index decides, and the `.ele`
//! node references are shifted by the same base (TetGen's own rule). Attributes and boundary
//! markers are read past and dropped. The writer writes 0-based files with no attributes.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::text::{self, Lines, Origin, Staged};
use super::{MeshError, ReadMesh, TetMesh};

/// The `.node` and `.ele` paths of a pair named by either of them (or by a bare stem).
pub fn pair_paths(path: &Path) -> (PathBuf, PathBuf) {
    (path.with_extension("node"), path.with_extension("ele"))
}

/// Read the `.node`/`.ele` pair named by `path` (either extension).
///
/// # Errors
/// [`MeshError::Io`] if either file cannot be read; [`MeshError::Parse`] naming the file and
/// line of the first problem.
pub fn read(path: &Path) -> Result<ReadMesh, MeshError> {
    let (node_path, ele_path) = pair_paths(path);
    let node_text = text::read_text(&node_path)?;
    let ele_text = text::read_text(&ele_path)?;
    parse(&node_path, &node_text, &ele_path, &ele_text)
}

/// Parse a `.node` text and an `.ele` text (the paths are used in messages only).
pub(crate) fn parse(
    node_path: &Path,
    node_text: &str,
    ele_path: &Path,
    ele_text: &str,
) -> Result<ReadMesh, MeshError> {
    let mut warnings = Vec::new();
    let mut buf = Vec::new();

    // --- .node ---
    let mut lines = Lines::new(node_path, node_text, Some('#'));
    let (hl, header) = lines.expect("the .node header 'count 3 attributes markers'")?;
    text::fields(header, &mut buf);
    if buf.is_empty() || buf.len() > 4 {
        return Err(lines.error(
            hl,
            format!("expected the header 'count dim attributes markers', found '{header}'"),
        ));
    }
    let n = text::parse_usize(node_path, hl, buf[0], "node count")?;
    let dim = match buf.get(1) {
        Some(t) => text::parse_usize(node_path, hl, t, "dimension")?,
        None => 3,
    };
    let nattr = match buf.get(2) {
        Some(t) => text::parse_usize(node_path, hl, t, "attribute count")?,
        None => 0,
    };
    let nbound = match buf.get(3) {
        Some(t) => text::parse_usize(node_path, hl, t, "boundary marker flag")?,
        None => 0,
    };
    if dim != 3 {
        return Err(lines.error(hl, format!("dimension is {dim}, expected 3")));
    }
    if nbound > 1 {
        return Err(lines.error(
            hl,
            format!("boundary marker flag is {nbound}, expected 0 or 1"),
        ));
    }
    if n == 0 {
        return Err(lines.error(hl, "the header announces 0 nodes"));
    }
    let per_node = 4 + nattr + nbound;
    let what = format!("index x y z, {nattr} attributes, {nbound} markers");
    let mut nodes = Vec::with_capacity(n.min(1 << 24));
    let mut node_lines = Vec::with_capacity(n.min(1 << 24));
    let mut base = 0;
    for i in 0..n {
        let (ln, line) = lines
            .next_line()
            .ok_or_else(|| lines.truncated(&format!("{n} node lines, found only {i}")))?;
        text::fields(line, &mut buf);
        text::expect_fields(node_path, ln, buf.len(), per_node, &what)?;
        let index = text::parse_usize(node_path, ln, buf[0], "node index")?;
        if i == 0 {
            if index > 1 {
                return Err(lines.error(
                    ln,
                    format!("the first node index is {index}; TetGen numbers nodes from 0 or 1"),
                ));
            }
            base = index;
        } else if index != base + i {
            return Err(lines.error(
                ln,
                format!(
                    "node index {index} is out of sequence (expected {})",
                    base + i
                ),
            ));
        }
        let mut p = [0.0; 3];
        for (k, c) in p.iter_mut().enumerate() {
            *c = text::parse_f64(node_path, ln, buf[1 + k], ["x", "y", "z"][k])?;
        }
        nodes.push(p);
        node_lines.push(ln);
    }
    if let Some((ln, _)) = lines.next_line() {
        return Err(lines.error(
            ln,
            format!("unexpected data after the {n} nodes the header announces"),
        ));
    }

    // --- .ele ---
    let mut lines = Lines::new(ele_path, ele_text, Some('#'));
    let (hl, header) = lines.expect("the .ele header 'count 4 attributes'")?;
    text::fields(header, &mut buf);
    if buf.is_empty() || buf.len() > 3 {
        return Err(lines.error(
            hl,
            format!("expected the header 'count nodes_per_tet attributes', found '{header}'"),
        ));
    }
    let t_count = text::parse_usize(ele_path, hl, buf[0], "tet count")?;
    let npt = match buf.get(1) {
        Some(t) => text::parse_usize(ele_path, hl, t, "nodes per tet")?,
        None => 4,
    };
    let eattr = match buf.get(2) {
        Some(t) => text::parse_usize(ele_path, hl, t, "attribute count")?,
        None => 0,
    };
    if npt != 4 {
        return Err(lines.error(
            hl,
            format!("{npt} nodes per tet: only linear 4-node tets are supported"),
        ));
    }
    if t_count == 0 {
        return Err(lines.error(hl, "the header announces 0 tets"));
    }
    let per_tet = 5 + eattr;
    let what = format!("index and 4 nodes, {eattr} attributes");
    let mut tets = Vec::with_capacity(t_count.min(1 << 24));
    let mut tet_lines = Vec::with_capacity(t_count.min(1 << 24));
    for i in 0..t_count {
        let (ln, line) = lines
            .next_line()
            .ok_or_else(|| lines.truncated(&format!("{t_count} tet lines, found only {i}")))?;
        text::fields(line, &mut buf);
        text::expect_fields(ele_path, ln, buf.len(), per_tet, &what)?;
        text::parse_usize(ele_path, ln, buf[0], "tet index")?;
        let mut tet = [0; 4];
        for (k, v) in tet.iter_mut().enumerate() {
            let index = text::parse_usize(ele_path, ln, buf[1 + k], "node index")?;
            if index < base || index - base >= n {
                let numbering = if base == 0 { "" } else { ", numbered from 1" };
                return Err(lines.error(
                    ln,
                    format!("tet references node {index} but there are {n} nodes{numbering}"),
                ));
            }
            *v = index - base;
        }
        tets.push(tet);
        tet_lines.push(ln);
    }
    if let Some((ln, _)) = lines.next_line() {
        return Err(lines.error(
            ln,
            format!("unexpected data after the {t_count} tets the header announces"),
        ));
    }
    let origin = Origin {
        node_file: node_path,
        node_lines,
        tet_file: ele_path,
        tet_lines,
        end_line: lines.end_line(),
    };
    let mesh = text::build_mesh(nodes, tets, &origin, &mut warnings)?;
    Ok(ReadMesh { mesh, warnings })
}

/// Write the `.node`/`.ele` pair named by `path` (either extension), 0-based, every float in
/// its shortest round-trip form. Both files are staged and renamed into place only once both
/// are complete.
///
/// # Errors
/// [`MeshError::Io`] if either file cannot be written.
pub fn write(path: &Path, mesh: &TetMesh) -> Result<(), MeshError> {
    let (node_path, ele_path) = pair_paths(path);
    let node = Staged::write(&node_path, |w| {
        writeln!(w, "{} 3 0 0", mesh.node_count())?;
        for (i, p) in mesh.nodes().iter().enumerate() {
            writeln!(w, "{i} {:?} {:?} {:?}", p[0], p[1], p[2])?;
        }
        writeln!(w, "# written by deepwarp")
    })?;
    let ele = Staged::write(&ele_path, |w| {
        writeln!(w, "{} 4 0", mesh.tet_count())?;
        for (i, t) in mesh.tets().iter().enumerate() {
            writeln!(w, "{i} {} {} {} {}", t[0], t[1], t[2], t[3])?;
        }
        writeln!(w, "# written by deepwarp")
    })?;
    node.commit()?;
    ele.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    const NODE: &str = "# unit tet\n4 3 0 0\n0 0 0 0\n1 1 0 0\n\n2 0 1 0\n3 0 0 1 # apex\n";
    const ELE: &str = "1 4 0\n0 0 1 2 3\n";

    fn parse_str(node: &str, ele: &str) -> Result<ReadMesh, MeshError> {
        parse(Path::new("m.node"), node, Path::new("m.ele"), ele)
    }

    fn err(node: &str, ele: &str) -> String {
        parse_str(node, ele).unwrap_err().to_string()
    }

    #[test]
    fn reads_comments_blanks_and_zero_based() {
        let m = parse_str(NODE, ELE).unwrap();
        assert_eq!(m.mesh.node_count(), 4);
        assert_eq!(m.mesh.tets(), &[[0, 1, 2, 3]]);
        assert!((m.mesh.volume() - 1.0 / 6.0).abs() < 1e-15);
        assert!(m.warnings.is_empty());
    }

    #[test]
    fn detects_one_based_and_shifts_ele() {
        let node = "4 3 1 1\n1 0 0 0 7.5 1\n2 1 0 0 7.5 1\n3 0 1 0 7.5 0\n4 0 0 1 7.5 1\n";
        let ele = "1 4 1\n1 1 2 3 4 9\n";
        let m = parse_str(node, ele).unwrap();
        assert_eq!(m.mesh.tets(), &[[0, 1, 2, 3]]);
        assert_eq!(m.mesh.nodes()[3], [0.0, 0.0, 1.0]);
        // In a 1-based file, node 0 does not exist.
        let e = err(node, "1 4 1\n1 0 2 3 4 9\n");
        assert_eq!(
            e,
            "m.ele:2: tet references node 0 but there are 4 nodes, numbered from 1"
        );
    }

    #[test]
    fn negative_tet_is_reoriented() {
        let m = parse_str(NODE, "1 4 0\n0 0 2 1 3\n").unwrap();
        assert!(m.mesh.tet_volume(0) > 0.0);
        assert_eq!(m.mesh.tets()[0], [0, 2, 3, 1]);
    }

    #[test]
    fn errors_name_file_and_line() {
        assert_eq!(
            err(NODE, "1 4 0\n0 0 1 2 7\n"),
            "m.ele:2: tet references node 7 but there are 4 nodes"
        );
        assert_eq!(
            err("4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 x 0\n3 0 0 1\n", ELE),
            "m.node:4: malformed number 'x' (expected y)"
        );
        assert_eq!(
            err("4 3 0 0\n0 0 0 0\n1 1 0\n2 0 1 0\n3 0 0 1\n", ELE),
            "m.node:3: expected 4 values (index x y z, 0 attributes, 0 markers), found 3"
        );
        assert_eq!(
            err("4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n", ELE),
            "m.node:4: unexpected end of file: expected 4 node lines, found only 3"
        );
        assert_eq!(
            err("4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 inf\n", ELE),
            "m.node:5: non-finite coordinate (NaN or infinity)"
        );
        assert_eq!(
            err("4 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 1 1 0\n", ELE),
            "m.ele:2: degenerate tet (signed volume 0e0): its four nodes are (nearly) coplanar"
        );
        assert_eq!(
            err(NODE, "2 4 0\n0 0 1 2 3\n"),
            "m.ele:2: unexpected end of file: expected 2 tet lines, found only 1"
        );
        assert_eq!(
            err(NODE, "1 10 0\n0 0 1 2 3 4 5 6 7 8 9\n"),
            "m.ele:1: 10 nodes per tet: only linear 4-node tets are supported"
        );
        assert_eq!(
            err("4 3 0 0\n0 0 0 0\n2 1 0 0\n2 0 1 0\n3 0 0 1\n", ELE),
            "m.node:3: node index 2 is out of sequence (expected 1)"
        );
        assert_eq!(
            err(NODE, "1 4 0\n0 0 1 2 3\n1 0 1 2 3\n"),
            "m.ele:3: unexpected data after the 1 tets the header announces"
        );
        assert_eq!(
            err("", ELE),
            "m.node:1: unexpected end of file: expected the .node header 'count 3 attributes markers'"
        );
        assert_eq!(
            err("4 2 0 0\n", ELE),
            "m.node:1: dimension is 2, expected 3"
        );
    }

    #[test]
    fn unused_node_is_a_warning() {
        let node = "5 3 0 0\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n4 5 5 5\n";
        let m = parse_str(node, ELE).unwrap();
        assert_eq!(m.mesh.node_count(), 5);
        assert_eq!(m.warnings.len(), 1);
        assert!(m.warnings[0].starts_with("1 of 5 nodes"));
    }
}
