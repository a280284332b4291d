//! Medit `.mesh` files (ASCII; the format of Medit, MMG and TetWild).
//!
//! A sequence of keywords, each followed by its data:
//!
//! ```text
//! MeshVersionFormatted 2
//! Dimension 3
//! Vertices
//! N
//! x y z ref          (N lines)
//! Tetrahedra
//! T
//! n₀ n₁ n₂ n₃ ref    (T lines, node indices 1-based)
//! End
//! ```
//!
//! A keyword's value or count may stand on its own line or after the keyword. Every other
//! counted section (`Triangles`, `Edges`, `Corners`, `Ridges`, `RequiredVertices`, …) is
//! skipped, one entry per line, with a warning. `#` starts a comment. Reference numbers are
//! read past and dropped; the writer writes 0.

use std::io::Write;
use std::path::Path;

use super::text::{self, Lines, Origin, Staged};
use super::{MeshError, ReadMesh, TetMesh};

/// Read a Medit `.mesh` file.
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be read; [`MeshError::Parse`] naming the line of the
/// first problem.
pub fn read(path: &Path) -> Result<ReadMesh, MeshError> {
    let text = text::read_text(path)?;
    parse(path, &text)
}

/// The integer that follows a keyword: on the keyword's own line, or on the next line.
fn keyword_value(
    lines: &mut Lines<'_>,
    rest: &[&str],
    kl: usize,
    keyword: &str,
) -> Result<(usize, usize), MeshError> {
    let path = lines.path();
    match rest {
        [v] => Ok((kl, text::parse_usize(path, kl, v, keyword)?)),
        [] => {
            let (ln, line) = lines.expect(&format!("the value of {keyword}"))?;
            let mut buf = Vec::new();
            text::fields(line, &mut buf);
            text::expect_fields(path, ln, buf.len(), 1, keyword)?;
            Ok((ln, text::parse_usize(path, ln, buf[0], keyword)?))
        }
        _ => Err(lines.error(kl, format!("expected one value after {keyword}"))),
    }
}

/// Parse a Medit text (`path` is used in messages only).
pub(crate) fn parse(path: &Path, text: &str) -> Result<ReadMesh, MeshError> {
    let mut lines = Lines::new(path, text, Some('#'));
    let mut buf = Vec::new();
    let mut warnings = Vec::new();
    let mut version = None;
    let mut nodes: Option<(Vec<[f64; 3]>, Vec<usize>)> = None;
    let mut tets: Option<(Vec<[usize; 4]>, Vec<usize>)> = None;
    let mut ended = false;

    while let Some((kl, line)) = lines.next_line() {
        text::fields(line, &mut buf);
        let keyword = buf[0].to_owned();
        let rest: Vec<&str> = buf[1..].to_vec();
        if !keyword.starts_with(|c: char| c.is_ascii_alphabetic()) {
            return Err(lines.error(kl, format!("expected a keyword, found '{line}'")));
        }
        if version.is_none() && keyword != "MeshVersionFormatted" {
            return Err(lines.error(
                kl,
                format!("expected MeshVersionFormatted first, found '{keyword}'"),
            ));
        }
        match keyword.as_str() {
            "MeshVersionFormatted" => {
                let (vl, v) = keyword_value(&mut lines, &rest, kl, "MeshVersionFormatted")?;
                if !(1..=4).contains(&v) {
                    return Err(lines.error(vl, format!("unknown MeshVersionFormatted {v}")));
                }
                version = Some(v);
            }
            "Dimension" => {
                let (dl, d) = keyword_value(&mut lines, &rest, kl, "Dimension")?;
                if d != 3 {
                    return Err(lines.error(dl, format!("Dimension is {d}, expected 3")));
                }
            }
            "Vertices" => {
                if nodes.is_some() {
                    return Err(lines.error(kl, "a second Vertices section"));
                }
                let (_, n) = keyword_value(&mut lines, &rest, kl, "Vertices")?;
                let mut pts = Vec::with_capacity(n.min(1 << 24));
                let mut pl = Vec::with_capacity(n.min(1 << 24));
                for i in 0..n {
                    let (ln, line) = lines.next_line().ok_or_else(|| {
                        lines.truncated(&format!("{n} vertex lines, found only {i}"))
                    })?;
                    text::fields(line, &mut buf);
                    text::expect_fields(path, ln, buf.len(), 4, "x y z ref")?;
                    let mut p = [0.0; 3];
                    for (k, c) in p.iter_mut().enumerate() {
                        *c = text::parse_f64(path, ln, buf[k], ["x", "y", "z"][k])?;
                    }
                    text::parse_f64(path, ln, buf[3], "reference number")?;
                    pts.push(p);
                    pl.push(ln);
                }
                nodes = Some((pts, pl));
            }
            "Tetrahedra" => {
                if tets.is_some() {
                    return Err(lines.error(kl, "a second Tetrahedra section"));
                }
                let Some((pts, _)) = nodes.as_ref() else {
                    return Err(lines.error(kl, "Tetrahedra before Vertices"));
                };
                let n = pts.len();
                let (_, t) = keyword_value(&mut lines, &rest, kl, "Tetrahedra")?;
                let mut ts = Vec::with_capacity(t.min(1 << 24));
                let mut tl = Vec::with_capacity(t.min(1 << 24));
                for i in 0..t {
                    let (ln, line) = lines.next_line().ok_or_else(|| {
                        lines.truncated(&format!("{t} tetrahedron lines, found only {i}"))
                    })?;
                    text::fields(line, &mut buf);
                    text::expect_fields(path, ln, buf.len(), 5, "4 node indices and ref")?;
                    let mut tet = [0; 4];
                    for (k, v) in tet.iter_mut().enumerate() {
                        let index = text::parse_usize(path, ln, buf[k], "node index")?;
                        if index == 0 || index > n {
                            return Err(lines.error(
                                ln,
                                format!(
                                    "tet references node {index} but there are {n} nodes, \
                                     numbered from 1"
                                ),
                            ));
                        }
                        *v = index - 1;
                    }
                    text::parse_f64(path, ln, buf[4], "reference number")?;
                    ts.push(tet);
                    tl.push(ln);
                }
                tets = Some((ts, tl));
            }
            "End" => {
                ended = true;
                break;
            }
            other => {
                let (_, count) = keyword_value(&mut lines, &rest, kl, other)?;
                for i in 0..count {
                    lines.next_line().ok_or_else(|| {
                        lines.truncated(&format!("{count} {other} lines, found only {i}"))
                    })?;
                }
                if count > 0 {
                    warnings.push(format!("skipped {count} {other}"));
                }
            }
        }
    }
    if !ended {
        return Err(lines.truncated("End"));
    }
    let Some((nodes, node_lines)) = nodes else {
        return Err(lines.error(lines.end_line(), "the file has no Vertices section"));
    };
    let Some((tets, tet_lines)) = tets else {
        return Err(lines.error(lines.end_line(), "the file has no Tetrahedra section"));
    };
    let origin = Origin {
        node_file: path,
        node_lines,
        tet_file: path,
        tet_lines,
        end_line: lines.end_line(),
    };
    let mesh = text::build_mesh(nodes, tets, &origin, &mut warnings)?;
    Ok(ReadMesh { mesh, warnings })
}

/// Write a Medit `.mesh` file (`MeshVersionFormatted 2`: double precision), references 0.
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be written.
pub fn write(path: &Path, mesh: &TetMesh) -> Result<(), MeshError> {
    Staged::write(path, |w| {
        writeln!(w, "MeshVersionFormatted 2\nDimension 3\n")?;
        writeln!(w, "Vertices\n{}", mesh.node_count())?;
        for p in mesh.nodes() {
            writeln!(w, "{:?} {:?} {:?} 0", p[0], p[1], p[2])?;
        }
        writeln!(w, "\nTetrahedra\n{}", mesh.tet_count())?;
        for t in mesh.tets() {
            writeln!(w, "{} {} {} {} 0", t[0] + 1, t[1] + 1, t[2] + 1, t[3] + 1)?;
        }
        writeln!(w, "\nEnd")
    })?
    .commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    const UNIT: &str = "\
MeshVersionFormatted 1
# a comment
Dimension
3
Vertices
4
0 0 0 1
1 0 0 1
0 1 0 1
0 0 1 2
Triangles 2
1 2 3 5
1 2 4 5
Tetrahedra
1
1 2 3 4 7
Corners
1
1
End
";

    fn err(text: &str) -> String {
        parse(Path::new("m.mesh"), text).unwrap_err().to_string()
    }

    #[test]
    fn reads_and_skips_other_sections() {
        let r = parse(Path::new("m.mesh"), UNIT).unwrap();
        assert_eq!(r.mesh.node_count(), 4);
        assert_eq!(r.mesh.tets(), &[[0, 1, 2, 3]]);
        assert_eq!(r.warnings, ["skipped 2 Triangles", "skipped 1 Corners"]);
    }

    #[test]
    fn errors_name_lines() {
        assert_eq!(
            err(&UNIT.replace("1 2 3 4 7", "1 2 3 5 7")),
            "m.mesh:16: tet references node 5 but there are 4 nodes, numbered from 1"
        );
        assert_eq!(
            err(&UNIT.replace("1 2 3 4 7", "0 2 3 4 7")),
            "m.mesh:16: tet references node 0 but there are 4 nodes, numbered from 1"
        );
        assert_eq!(
            err(&UNIT.replace("0 1 0 1", "0 1 0")),
            "m.mesh:9: expected 4 values (x y z ref), found 3"
        );
        assert_eq!(
            err(&UNIT.replace("0 0 1 2", "0 0 z 2")),
            "m.mesh:10: malformed number 'z' (expected z)"
        );
        assert!(err(&UNIT.replace("1 2 3 4 7", "1 2 3 3 7")).starts_with("m.mesh:16: degenerate"));
        assert_eq!(
            err(&UNIT.replace("\nEnd\n", "\n")),
            "m.mesh:19: unexpected end of file: expected End"
        );
        assert_eq!(
            err(&UNIT.replace("Dimension\n3", "Dimension 2")),
            "m.mesh:3: Dimension is 2, expected 3"
        );
    }
}
