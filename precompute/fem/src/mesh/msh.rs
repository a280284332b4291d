//! Gmsh `.msh` files, format version 4.1, ASCII.
//!
//! A file is a list of sections `$Name … $EndName`. We need `$MeshFormat` (`4.1 0 8`: version,
//! file type 0 = ASCII, size of a double), `$Nodes` and `$Elements`; every other section
//! (`$Entities`, `$PhysicalNames`, `$NodeData`, …) is skipped. Both `$Nodes` and `$Elements`
//! are split into entity blocks:
//!
//! ```text
//! $Nodes
//! numBlocks numNodes minTag maxTag
//! entityDim entityTag parametric numNodesInBlock
//! tag            (numNodesInBlock lines)
//! x y z [u v w]  (numNodesInBlock lines; parametric coordinates only if parametric = 1)
//! $EndNodes
//! $Elements
//! numBlocks numElements minTag maxTag
//! entityDim entityTag elementType numElementsInBlock
//! tag node₁ … nodeₖ   (numElementsInBlock lines)
//! $EndElements
//! ```
//!
//! Node tags need not be contiguous; they are mapped to 0-based indices in file order. Only
//! element type 4 (4-node tet) is kept; other types (the boundary triangles Gmsh writes next
//! to the tets, points, lines, quadratic tets) are skipped with a warning. Nodes that no kept
//! tet uses are dropped, with a warning (the others keep their file order).
//! Versions 2.x and 4.0 and binary files are rejected with a message saying so.

use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

use super::text::{self, Lines, Origin, Staged};
use super::{MeshError, ReadMesh, TetMesh};

/// Gmsh's element type for the linear tetrahedron.
const TET4: usize = 4;

/// A readable name for a Gmsh element type, for warnings.
fn type_name(t: usize) -> &'static str {
    match t {
        1 => "2-node lines",
        2 => "3-node triangles",
        3 => "4-node quadrangles",
        4 => "4-node tetrahedra",
        5 => "8-node hexahedra",
        6 => "6-node prisms",
        7 => "5-node pyramids",
        8 => "3-node lines",
        9 => "6-node triangles",
        11 => "10-node tetrahedra",
        15 => "points",
        _ => "other elements",
    }
}

/// Read a Gmsh 4.1 ASCII file.
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be read; [`MeshError::Parse`] naming the line of the
/// first problem (including an unsupported version or a binary file).
pub fn read(path: &Path) -> Result<ReadMesh, MeshError> {
    let text = text::read_text(path)?;
    parse(path, &text)
}

/// Parse a Gmsh 4.1 ASCII text (`path` is used in messages only).
pub(crate) fn parse(path: &Path, text: &str) -> Result<ReadMesh, MeshError> {
    let mut lines = Lines::new(path, text, None);
    let mut buf = Vec::new();
    let mut warnings = Vec::new();
    let mut seen_format = false;
    // Nodes in file order, their lines, and tag → index.
    let mut nodes: Vec<[f64; 3]> = Vec::new();
    let mut node_lines = Vec::new();
    let mut tag_index: Option<HashMap<usize, usize>> = None;
    let mut tets: Option<(Vec<[usize; 4]>, Vec<usize>)> = None;

    while let Some((ln, line)) = lines.next_line() {
        let Some(name) = line.strip_prefix('$') else {
            return Err(lines.error(
                ln,
                format!("expected a section header such as $Nodes, found '{line}'"),
            ));
        };
        if name != "MeshFormat" && !seen_format {
            return Err(lines.error(ln, "the file does not start with $MeshFormat"));
        }
        match name {
            "MeshFormat" => {
                let (fl, f) = lines.expect("the format line '4.1 0 8'")?;
                text::fields(f, &mut buf);
                let version = buf.first().copied().unwrap_or("");
                if version != "4.1" {
                    return Err(lines.error(
                        fl,
                        format!(
                            "MSH version {version} is not supported; only 4.1 ASCII is \
                             (re-export with `gmsh -save -format msh41`)"
                        ),
                    ));
                }
                if buf.len() != 3 {
                    return Err(lines.error(
                        fl,
                        format!("expected 'version file-type data-size', found '{f}'"),
                    ));
                }
                if buf[1] != "0" {
                    return Err(lines.error(
                        fl,
                        "binary MSH is not supported; only 4.1 ASCII is (save with Mesh.Binary = 0)",
                    ));
                }
                // A binary file's remainder is not lines; we stopped before it above.
                end_section(&mut lines, "MeshFormat")?;
                seen_format = true;
            }
            "Nodes" => {
                if tag_index.is_some() {
                    return Err(lines.error(ln, "a second $Nodes section"));
                }
                let map = read_nodes(&mut lines, &mut buf, &mut nodes, &mut node_lines)?;
                tag_index = Some(map);
            }
            "Elements" => {
                if tets.is_some() {
                    return Err(lines.error(ln, "a second $Elements section"));
                }
                let Some(map) = tag_index.as_ref() else {
                    return Err(lines.error(ln, "$Elements before $Nodes"));
                };
                tets = Some(read_elements(&mut lines, &mut buf, map, &mut warnings)?);
            }
            other if other.starts_with("End") => {
                return Err(lines.error(ln, format!("${other} without its opening section")));
            }
            other => {
                let other = other.to_owned();
                end_section(&mut lines, &other)?;
            }
        }
    }
    if !seen_format {
        return Err(lines.truncated("$MeshFormat"));
    }
    let Some((tets, tet_lines)) = tets else {
        return Err(lines.truncated(if tag_index.is_none() {
            "a $Nodes section"
        } else {
            "an $Elements section"
        }));
    };
    // Drop nodes no tet uses (msh files often carry geometry points or other volumes'
    // nodes), keeping the file order of the rest.
    let mut remap = vec![usize::MAX; nodes.len()];
    for tet in &tets {
        for &v in tet {
            remap[v] = 0;
        }
    }
    let mut kept_nodes = Vec::with_capacity(nodes.len());
    let mut kept_lines = Vec::with_capacity(nodes.len());
    for (i, r) in remap.iter_mut().enumerate() {
        if *r == 0 {
            *r = kept_nodes.len();
            kept_nodes.push(nodes[i]);
            kept_lines.push(node_lines[i]);
        }
    }
    let mut tets = tets;
    for tet in &mut tets {
        for v in tet.iter_mut() {
            *v = remap[*v];
        }
    }
    let dropped = nodes.len() - kept_nodes.len();
    if dropped > 0 {
        warnings.push(format!(
            "dropped {dropped} of {} nodes that no tet uses",
            nodes.len()
        ));
    }
    let origin = Origin {
        node_file: path,
        node_lines: kept_lines,
        tet_file: path,
        tet_lines,
        end_line: lines.end_line(),
    };
    let mesh = text::build_mesh(kept_nodes, tets, &origin, &mut warnings)?;
    Ok(ReadMesh { mesh, warnings })
}

/// Skip to `$End{name}`.
fn end_section(lines: &mut Lines<'_>, name: &str) -> Result<(), MeshError> {
    let end = format!("$End{name}");
    while let Some((_, line)) = lines.next_line() {
        if line == end {
            return Ok(());
        }
    }
    Err(lines.truncated(&end))
}

/// Parse a 4-field block or section header.
fn header4<'a>(
    lines: &mut Lines<'a>,
    buf: &mut Vec<&'a str>,
    what: &str,
    names: [&str; 4],
) -> Result<(usize, [usize; 4]), MeshError> {
    let path = lines.path();
    let (ln, line) = lines.expect(what)?;
    text::fields(line, buf);
    text::expect_fields(path, ln, buf.len(), 4, &names.join(" "))?;
    let mut v = [0; 4];
    for k in 0..4 {
        v[k] = text::parse_usize(path, ln, buf[k], names[k])?;
    }
    Ok((ln, v))
}

fn read_nodes<'a>(
    lines: &mut Lines<'a>,
    buf: &mut Vec<&'a str>,
    nodes: &mut Vec<[f64; 3]>,
    node_lines: &mut Vec<usize>,
) -> Result<HashMap<usize, usize>, MeshError> {
    let path = lines.path();
    let (hl, [blocks, total, _, _]) = header4(
        lines,
        buf,
        "the $Nodes header",
        ["numEntityBlocks", "numNodes", "minNodeTag", "maxNodeTag"],
    )?;
    let mut map = HashMap::with_capacity(total.min(1 << 24));
    nodes.reserve(total.min(1 << 24));
    let mut tags = Vec::new();
    for _ in 0..blocks {
        let (bl, [dim, _, parametric, count]) = header4(
            lines,
            buf,
            "a node block header",
            ["entityDim", "entityTag", "parametric", "numNodesInBlock"],
        )?;
        if parametric > 1 || dim > 3 {
            return Err(lines.error(bl, "parametric must be 0 or 1 and entityDim at most 3"));
        }
        let per_line = 3 + if parametric == 1 { dim } else { 0 };
        tags.clear();
        for i in 0..count {
            let (ln, line) = lines
                .next_line()
                .ok_or_else(|| lines.truncated(&format!("{count} node tags, found only {i}")))?;
            text::fields(line, buf);
            text::expect_fields(path, ln, buf.len(), 1, "node tag")?;
            let tag = text::parse_usize(path, ln, buf[0], "node tag")?;
            if map.insert(tag, nodes.len() + tags.len()).is_some() {
                return Err(lines.error(ln, format!("node tag {tag} is defined twice")));
            }
            tags.push(tag);
        }
        for i in 0..count {
            let (ln, line) = lines.next_line().ok_or_else(|| {
                lines.truncated(&format!("{count} node coordinate lines, found only {i}"))
            })?;
            text::fields(line, buf);
            text::expect_fields(path, ln, buf.len(), per_line, "x y z")?;
            let mut p = [0.0; 3];
            for (k, c) in p.iter_mut().enumerate() {
                *c = text::parse_f64(path, ln, buf[k], ["x", "y", "z"][k])?;
            }
            nodes.push(p);
            node_lines.push(ln);
        }
    }
    if nodes.len() != total {
        return Err(lines.error(
            hl,
            format!(
                "the $Nodes header announces {total} nodes but its blocks hold {}",
                nodes.len()
            ),
        ));
    }
    let (el, end) = lines.expect("$EndNodes")?;
    if end != "$EndNodes" {
        return Err(lines.error(el, format!("expected $EndNodes, found '{end}'")));
    }
    Ok(map)
}

fn read_elements<'a>(
    lines: &mut Lines<'a>,
    buf: &mut Vec<&'a str>,
    map: &HashMap<usize, usize>,
    warnings: &mut Vec<String>,
) -> Result<(Vec<[usize; 4]>, Vec<usize>), MeshError> {
    let path = lines.path();
    let (hl, [blocks, total, _, _]) = header4(
        lines,
        buf,
        "the $Elements header",
        [
            "numEntityBlocks",
            "numElements",
            "minElementTag",
            "maxElementTag",
        ],
    )?;
    let mut tets = Vec::with_capacity(total.min(1 << 24));
    let mut tet_lines = Vec::with_capacity(total.min(1 << 24));
    // Skipped element counts by type, in the order first met.
    let mut skipped: Vec<(usize, usize)> = Vec::new();
    let mut seen = 0;
    for _ in 0..blocks {
        let (_, [_, _, etype, count]) = header4(
            lines,
            buf,
            "an element block header",
            [
                "entityDim",
                "entityTag",
                "elementType",
                "numElementsInBlock",
            ],
        )?;
        for i in 0..count {
            let (ln, line) = lines
                .next_line()
                .ok_or_else(|| lines.truncated(&format!("{count} elements, found only {i}")))?;
            if etype != TET4 {
                continue;
            }
            text::fields(line, buf);
            text::expect_fields(path, ln, buf.len(), 5, "element tag and 4 node tags")?;
            text::parse_usize(path, ln, buf[0], "element tag")?;
            let mut tet = [0; 4];
            for (k, v) in tet.iter_mut().enumerate() {
                let tag = text::parse_usize(path, ln, buf[1 + k], "node tag")?;
                *v = *map.get(&tag).ok_or_else(|| {
                    lines.error(
                        ln,
                        format!(
                            "tet references node {tag} but no $Nodes block defines it \
                             ({} nodes)",
                            map.len()
                        ),
                    )
                })?;
            }
            tets.push(tet);
            tet_lines.push(ln);
        }
        seen += count;
        if etype != TET4 && count > 0 {
            match skipped.iter_mut().find(|(t, _)| *t == etype) {
                Some((_, c)) => *c += count,
                None => skipped.push((etype, count)),
            }
        }
    }
    if seen != total {
        return Err(lines.error(
            hl,
            format!("the $Elements header announces {total} elements but its blocks hold {seen}"),
        ));
    }
    let (el, end) = lines.expect("$EndElements")?;
    if end != "$EndElements" {
        return Err(lines.error(el, format!("expected $EndElements, found '{end}'")));
    }
    for (etype, count) in skipped {
        warnings.push(format!(
            "skipped {count} elements of type {etype} ({})",
            type_name(etype)
        ));
    }
    Ok((tets, tet_lines))
}

/// Write a Gmsh 4.1 ASCII file: one volume entity holding every node and tet (tags 1-based),
/// and, if given, the displacement as a 3-component `$NodeData` view named "displacement".
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be written; [`MeshError::Invalid`] for a displacement
/// whose length is not the node count or that holds a non-finite value.
pub fn write(
    path: &Path,
    mesh: &TetMesh,
    displacement: Option<&[[f64; 3]]>,
) -> Result<(), MeshError> {
    if let Some(u) = displacement {
        text::check_point_data(mesh, u, "displacement")?;
    }
    let n = mesh.node_count();
    let t = mesh.tet_count();
    let [lo, hi] = mesh.bbox();
    Staged::write(path, |w| {
        writeln!(w, "$MeshFormat\n4.1 0 8\n$EndMeshFormat")?;
        // One volume (tag 1) with its bounding box, no physical tags, no bounding surfaces.
        writeln!(w, "$Entities\n0 0 0 1")?;
        writeln!(
            w,
            "1 {:?} {:?} {:?} {:?} {:?} {:?} 0 0",
            lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
        )?;
        writeln!(w, "$EndEntities")?;
        writeln!(w, "$Nodes\n1 {n} 1 {n}\n3 1 0 {n}")?;
        for i in 1..=n {
            writeln!(w, "{i}")?;
        }
        for p in mesh.nodes() {
            writeln!(w, "{:?} {:?} {:?}", p[0], p[1], p[2])?;
        }
        writeln!(w, "$EndNodes")?;
        writeln!(w, "$Elements\n1 {t} 1 {t}\n3 1 {TET4} {t}")?;
        for (e, tet) in mesh.tets().iter().enumerate() {
            writeln!(
                w,
                "{} {} {} {} {}",
                e + 1,
                tet[0] + 1,
                tet[1] + 1,
                tet[2] + 1,
                tet[3] + 1
            )?;
        }
        writeln!(w, "$EndElements")?;
        if let Some(u) = displacement {
            // 1 string tag (view name), 1 real tag (time), 3 integer tags (time step,
            // components, number of entries).
            writeln!(w, "$NodeData\n1\n\"displacement\"\n1\n0.0\n3\n0\n3\n{n}")?;
            for (i, v) in u.iter().enumerate() {
                writeln!(w, "{} {:?} {:?} {:?}", i + 1, v[0], v[1], v[2])?;
            }
            writeln!(w, "$EndNodeData")?;
        }
        Ok(())
    })?
    .commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two tets sharing a face, with non-contiguous node tags (10, 20, 30, 40, 55), a point
    /// element, boundary triangles, an `$Entities` section and an unused node (tag 99).
    const MIXED: &str = "\
$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
1
3 1 \"body\"
$EndPhysicalNames
$Entities
0 0 0 1
1 0 0 0 1 1 1 0 0
$EndEntities
$Nodes
2 6 10 99
3 1 0 4
10
20
30
40
0 0 0
1 0 0
0 1 0
0 0 1
2 1 1 2
55
99
1 1 1 0.5 0.5
7 7 7 0.1 0.2
$EndNodes
$Elements
3 6 1 6
0 1 15 1
1 10
2 1 2 3
2 10 20 30
3 20 30 40
4 10 30 55
3 1 4 2
5 10 20 30 40
6 20 30 40 55
$EndElements
";

    #[test]
    fn non_contiguous_tags_skipped_elements_and_unused_nodes() {
        let r = parse(Path::new("m.msh"), MIXED).unwrap();
        assert_eq!(r.mesh.node_count(), 5);
        assert_eq!(r.mesh.tet_count(), 2);
        // Tag 55 is the fifth node kept, at (1, 1, 1).
        assert_eq!(r.mesh.nodes()[4], [1.0, 1.0, 1.0]);
        assert_eq!(r.mesh.tets()[1], [1, 2, 3, 4]);
        // Unit tet + tet (e1, e2, e3, (1,1,1)): volume |det[e2−e1, e3−e1, (0,1,1)]|/6 = 1/3.
        assert!((r.mesh.volume() - (1.0 / 6.0 + 1.0 / 3.0)).abs() < 1e-15);
        assert_eq!(
            r.warnings,
            [
                "skipped 1 elements of type 15 (points)",
                "skipped 3 elements of type 2 (3-node triangles)",
                "dropped 1 of 6 nodes that no tet uses",
            ]
        );
    }

    fn err(text: &str) -> String {
        parse(Path::new("m.msh"), text).unwrap_err().to_string()
    }

    #[test]
    fn rejects_other_versions_and_binary() {
        let e = err("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n");
        assert!(
            e.starts_with("m.msh:2: MSH version 2.2 is not supported"),
            "{e}"
        );
        let e = err("$MeshFormat\n4.1 1 8\n\u{1}\0\0\0\n$EndMeshFormat\n");
        assert!(e.starts_with("m.msh:2: binary MSH is not supported"), "{e}");
        let e = err("$Nodes\n");
        assert_eq!(e, "m.msh:1: the file does not start with $MeshFormat");
    }

    #[test]
    fn errors_name_lines() {
        let bad_tag = MIXED.replace("6 20 30 40 55", "6 20 30 40 56");
        assert_eq!(
            err(&bad_tag),
            "m.msh:39: tet references node 56 but no $Nodes block defines it (6 nodes)"
        );
        let bad_num = MIXED.replace("0 1 0\n", "0 1e 0\n");
        assert_eq!(
            err(&bad_num),
            "m.msh:21: malformed number '1e' (expected y)"
        );
        let truncated = &MIXED[..MIXED.find("6 20 30 40 55").unwrap()];
        assert_eq!(
            err(truncated),
            "m.msh:38: unexpected end of file: expected 2 elements, found only 1"
        );
        let degenerate = MIXED.replace("6 20 30 40 55", "6 20 30 40 40");
        assert!(err(&degenerate).starts_with("m.msh:39: degenerate tet"));
        let wrong_count = MIXED.replace("2 6 10 99", "2 7 10 99");
        assert_eq!(
            err(&wrong_count),
            "m.msh:13: the $Nodes header announces 7 nodes but its blocks hold 6"
        );
        let nan = MIXED.replace("0 0 1\n", "0 0 NaN\n");
        assert_eq!(
            err(&nan),
            "m.msh:22: non-finite coordinate (NaN or infinity)"
        );
        let no_tets = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n0 0 0 0\n$EndNodes\n";
        assert_eq!(
            err(no_tets),
            "m.msh:6: unexpected end of file: expected an $Elements section"
        );
    }
}
