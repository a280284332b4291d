//! VTK XML unstructured grids (`.vtu`, ASCII), for ParaView.
//!
//! The writer emits one `Piece` with `Points` (Float64 × 3), `Cells` (`connectivity`,
//! `offsets` — the end of each cell in `connectivity` — and `types`, 10 = VTK_TETRA) and,
//! when given, the displacement as 3-component point data named `displacement`, so ParaView's
//! "Warp By Vector" shows the deformed body.
//!
//! The reader is deliberately small: it reads what this writer produces and files like it
//! (one `Piece`, ASCII `DataArray`s; cells of other types are skipped with a warning). It is
//! not a general XML parser: no binary or appended data, no compression.

use std::io::Write;
use std::path::Path;

use super::text::{self, Origin, Staged};
use super::{MeshError, TetMesh};

/// VTK's cell type for the linear tetrahedron.
const VTK_TETRA: u8 = 10;

/// Write a `.vtu` file, with the displacement as point data if given.
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be written; [`MeshError::Invalid`] for a displacement
/// whose length is not the node count or that holds a non-finite value.
pub fn write(
    path: &Path,
    mesh: &TetMesh,
    displacement: Option<&[[f64; 3]]>,
) -> Result<(), MeshError> {
    match displacement {
        Some(u) => write_fields(path, mesh, &[("displacement", u)]),
        None => write_fields(path, mesh, &[]),
    }
}

/// Like [`write`], with any number of named 3-vector point fields (e.g. one per mode shape);
/// the first is marked as the active vector field.
///
/// # Errors
/// [`MeshError::Invalid`] for a field of the wrong length or with a non-finite value;
/// [`MeshError::Io`] if the file cannot be written (nothing is left behind then).
pub fn write_fields(
    path: &Path,
    mesh: &TetMesh,
    fields: &[(&str, &[[f64; 3]])],
) -> Result<(), MeshError> {
    for (name, u) in fields {
        text::check_point_data(mesh, u, name)?;
    }
    Staged::write(path, |w| {
        writeln!(w, "<?xml version=\"1.0\"?>")?;
        writeln!(
            w,
            "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" \
             header_type=\"UInt64\">"
        )?;
        writeln!(w, "  <UnstructuredGrid>")?;
        writeln!(
            w,
            "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
            mesh.node_count(),
            mesh.tet_count()
        )?;
        if let Some((first, _)) = fields.first() {
            writeln!(w, "      <PointData Vectors=\"{first}\">")?;
            for (name, u) in fields {
                writeln!(
                    w,
                    "        <DataArray type=\"Float64\" Name=\"{name}\" \
                     NumberOfComponents=\"3\" format=\"ascii\">"
                )?;
                for v in *u {
                    writeln!(w, "          {:?} {:?} {:?}", v[0], v[1], v[2])?;
                }
                writeln!(w, "        </DataArray>")?;
            }
            writeln!(w, "      </PointData>")?;
        }
        writeln!(w, "      <Points>")?;
        writeln!(
            w,
            "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" \
             format=\"ascii\">"
        )?;
        for p in mesh.nodes() {
            writeln!(w, "          {:?} {:?} {:?}", p[0], p[1], p[2])?;
        }
        writeln!(w, "        </DataArray>\n      </Points>")?;
        writeln!(w, "      <Cells>")?;
        writeln!(
            w,
            "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">"
        )?;
        for t in mesh.tets() {
            writeln!(w, "          {} {} {} {}", t[0], t[1], t[2], t[3])?;
        }
        writeln!(w, "        </DataArray>")?;
        writeln!(
            w,
            "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">"
        )?;
        for chunk in (1..=mesh.tet_count()).collect::<Vec<_>>().chunks(16) {
            write!(w, "         ")?;
            for c in chunk {
                write!(w, " {}", 4 * c)?;
            }
            writeln!(w)?;
        }
        writeln!(w, "        </DataArray>")?;
        writeln!(
            w,
            "        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">"
        )?;
        for chunk in (0..mesh.tet_count()).collect::<Vec<_>>().chunks(32) {
            write!(w, "         ")?;
            for _ in chunk {
                write!(w, " {VTK_TETRA}")?;
            }
            writeln!(w)?;
        }
        writeln!(w, "        </DataArray>\n      </Cells>")?;
        writeln!(w, "    </Piece>\n  </UnstructuredGrid>\n</VTKFile>")
    })?
    .commit()
}

/// What [`read`] finds in a `.vtu` file.
#[derive(Debug, Clone)]
pub struct VtuContents {
    /// The validated mesh (tetra cells only).
    pub mesh: TetMesh,
    /// The `displacement` point data, if the file has it.
    pub displacement: Option<Vec<[f64; 3]>>,
    /// Warnings, e.g. skipped non-tetra cells.
    pub warnings: Vec<String>,
}

/// Read a `.vtu` file: the mesh, and the `displacement` point data if the file has it.
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be read; [`MeshError::Parse`] naming the line of the
/// first problem (including binary or appended data, which this reader does not support).
pub fn read(path: &Path) -> Result<VtuContents, MeshError> {
    let text = text::read_text(path)?;
    parse(path, &text)
}

/// A `.vtu` text with a byte-offset → line map.
struct Doc<'a> {
    path: &'a Path,
    text: &'a str,
    line_starts: Vec<usize>,
    /// The last line, where end-of-file errors point (as `str::lines` counts lines).
    end_line: usize,
}

impl Doc<'_> {
    fn line(&self, offset: usize) -> usize {
        self.line_starts.partition_point(|&s| s <= offset)
    }
    fn error(&self, offset: usize, message: impl Into<String>) -> MeshError {
        text::parse_error(self.path, self.line(offset), message)
    }
}

/// One XML tag: its name, attributes, byte range, and whether it closes (`</x>`) or is empty
/// (`<x/>`).
#[derive(Debug)]
struct Tag<'a> {
    name: &'a str,
    attrs: Vec<(&'a str, &'a str)>,
    start: usize,
    end: usize,
    closing: bool,
    empty: bool,
}

impl<'a> Tag<'a> {
    fn attr(&self, key: &str) -> Option<&'a str> {
        self.attrs.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
    }
}

/// The next tag at or after `pos`, skipping the XML declaration and comments.
fn next_tag<'a>(doc: &Doc<'a>, mut pos: usize) -> Result<Option<Tag<'a>>, MeshError> {
    let t = doc.text;
    loop {
        let Some(lt) = t[pos..].find('<').map(|i| pos + i) else {
            return Ok(None);
        };
        let (skip_to, close) = if t[lt..].starts_with("<?") {
            ("?>", true)
        } else if t[lt..].starts_with("<!--") {
            ("-->", true)
        } else {
            (">", false)
        };
        let Some(gt) = t[lt..].find(skip_to).map(|i| lt + i) else {
            return Err(doc.error(lt, "unterminated tag"));
        };
        if close {
            pos = gt + skip_to.len();
            continue;
        }
        let mut inner = &t[lt + 1..gt];
        let closing = inner.starts_with('/');
        if closing {
            inner = &inner[1..];
        }
        let empty = inner.ends_with('/');
        if empty {
            inner = &inner[..inner.len() - 1];
        }
        let name_end = inner
            .find(|c: char| c.is_ascii_whitespace())
            .unwrap_or(inner.len());
        let name = &inner[..name_end];
        let mut attrs = Vec::new();
        let mut rest = inner[name_end..].trim_start();
        while !rest.is_empty() {
            let Some(eq) = rest.find('=') else {
                return Err(doc.error(lt, format!("malformed attribute in <{name}>")));
            };
            let key = rest[..eq].trim();
            let after = rest[eq + 1..].trim_start();
            let quote = after.chars().next().filter(|&c| c == '"' || c == '\'');
            let Some(q) = quote else {
                return Err(doc.error(lt, format!("unquoted attribute {key} in <{name}>")));
            };
            let Some(close) = after[1..].find(q) else {
                return Err(doc.error(lt, format!("unterminated attribute {key} in <{name}>")));
            };
            attrs.push((key, &after[1..1 + close]));
            rest = after[close + 2..].trim_start();
        }
        return Ok(Some(Tag {
            name,
            attrs,
            start: lt,
            end: gt + 1,
            closing,
            empty,
        }));
    }
}

/// Whitespace-separated tokens of `text[start..end]`, with their byte offsets.
fn tokens(text: &str, start: usize, end: usize) -> impl Iterator<Item = (usize, &str)> {
    let s = &text[start..end];
    let mut i = 0;
    let b = s.as_bytes();
    std::iter::from_fn(move || {
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        if i == b.len() {
            return None;
        }
        let j = i;
        while i < b.len() && !b[i].is_ascii_whitespace() {
            i += 1;
        }
        Some((start + j, &s[j..i]))
    })
}

/// A DataArray's content: the values as text tokens with offsets.
struct Array<'a> {
    tag_start: usize,
    values: Vec<(usize, &'a str)>,
}

fn parse_floats(doc: &Doc<'_>, a: &Array<'_>, what: &str) -> Result<Vec<f64>, MeshError> {
    a.values
        .iter()
        .map(|&(o, tok)| text::parse_f64(doc.path, doc.line(o), tok, what))
        .collect()
}

fn parse_ints(doc: &Doc<'_>, a: &Array<'_>, what: &str) -> Result<Vec<usize>, MeshError> {
    a.values
        .iter()
        .map(|&(o, tok)| text::parse_usize(doc.path, doc.line(o), tok, what))
        .collect()
}

/// Group a flat array into triples, checking its length against the point count.
fn triples(doc: &Doc<'_>, a: &Array<'_>, n: usize, what: &str) -> Result<Vec<[f64; 3]>, MeshError> {
    if a.values.len() != 3 * n {
        return Err(doc.error(
            a.tag_start,
            format!(
                "{what} holds {} values, expected 3 × {n} points",
                a.values.len()
            ),
        ));
    }
    let flat = parse_floats(doc, a, what)?;
    Ok(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// Parse a `.vtu` text (`path` is used in messages only).
pub(crate) fn parse(path: &Path, text: &str) -> Result<VtuContents, MeshError> {
    let mut line_starts = vec![0];
    line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
    let doc = Doc {
        path,
        text,
        line_starts,
        end_line: text.lines().count().max(1),
    };
    let mut stack: Vec<&str> = Vec::new();
    let mut piece: Option<(usize, usize, usize)> = None;
    let mut points = None;
    let mut connectivity = None;
    let mut offsets = None;
    let mut types = None;
    let mut displacement = None;
    let mut pos = 0;
    let mut saw_root = false;
    while let Some(tag) = next_tag(&doc, pos)? {
        pos = tag.end;
        if tag.closing {
            if stack.pop() != Some(tag.name) {
                return Err(doc.error(tag.start, format!("unexpected </{}>", tag.name)));
            }
            continue;
        }
        match tag.name {
            "VTKFile" => {
                if tag.attr("type") != Some("UnstructuredGrid") {
                    return Err(doc.error(tag.start, "not a VTK UnstructuredGrid file"));
                }
                if tag.attr("compressor").is_some() {
                    return Err(doc.error(tag.start, "compressed .vtu files are not supported"));
                }
                saw_root = true;
                stack.push(tag.name);
            }
            "AppendedData" => {
                return Err(doc.error(tag.start, "appended data is not supported (ASCII only)"));
            }
            "Piece" => {
                if piece.is_some() {
                    return Err(doc.error(tag.start, "only one Piece is supported"));
                }
                let count = |key: &str| -> Result<usize, MeshError> {
                    let v = tag
                        .attr(key)
                        .ok_or_else(|| doc.error(tag.start, format!("<Piece> without {key}")))?;
                    text::parse_usize(path, doc.line(tag.start), v, key)
                };
                piece = Some((count("NumberOfPoints")?, count("NumberOfCells")?, tag.start));
                if !tag.empty {
                    stack.push(tag.name);
                }
            }
            "DataArray" if !tag.empty => {
                let Some(close) = text[tag.end..].find("</DataArray>").map(|i| tag.end + i) else {
                    return Err(text::parse_error(
                        path,
                        doc.end_line,
                        format!(
                            "unexpected end of file: the <DataArray> of line {} is not closed",
                            doc.line(tag.start)
                        ),
                    ));
                };
                let parent = stack.last().copied().unwrap_or("");
                let name = tag.attr("Name").unwrap_or("");
                let slot = match (parent, name) {
                    ("Points", _) => Some(&mut points),
                    ("Cells", "connectivity") => Some(&mut connectivity),
                    ("Cells", "offsets") => Some(&mut offsets),
                    ("Cells", "types") => Some(&mut types),
                    ("PointData", "displacement") => Some(&mut displacement),
                    _ => None,
                };
                if let Some(slot) = slot {
                    let format = tag.attr("format").unwrap_or("");
                    if format != "ascii" {
                        return Err(doc.error(
                            tag.start,
                            format!(
                                "DataArray '{name}' has format=\"{format}\"; only ascii is \
                                 supported"
                            ),
                        ));
                    }
                    *slot = Some(Array {
                        tag_start: tag.start,
                        values: tokens(text, tag.end, close).collect(),
                    });
                }
                // The array's body holds no tags; resume at its closing tag.
                pos = close + "</DataArray>".len();
            }
            _ => {
                if !tag.empty {
                    stack.push(tag.name);
                }
            }
        }
    }
    let end = doc.end_line;
    let eof = |what: &str| text::parse_error(path, end, format!("unexpected end of file: {what}"));
    if !saw_root {
        return Err(eof("no <VTKFile type=\"UnstructuredGrid\">"));
    }
    if let Some(open) = stack.last() {
        return Err(eof(&format!("<{open}> is not closed")));
    }
    let (n, t, piece_at) = piece.ok_or_else(|| eof("no <Piece>"))?;
    let missing = |what: &str| doc.error(piece_at, format!("the Piece has no {what} array"));
    let points = points.ok_or_else(|| missing("Points"))?;
    let connectivity = connectivity.ok_or_else(|| missing("connectivity"))?;
    let offsets = offsets.ok_or_else(|| missing("offsets"))?;
    let types = types.ok_or_else(|| missing("types"))?;

    let nodes = triples(&doc, &points, n, "Points")?;
    let node_lines = points
        .values
        .chunks_exact(3)
        .map(|c| doc.line(c[0].0))
        .collect();
    let displacement = match displacement {
        Some(a) => {
            let u = triples(&doc, &a, n, "displacement")?;
            // Point data gets no TetMesh::new check; a NaN must not leave the reader.
            if let Some(i) = u.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
                return Err(doc.error(
                    a.values[3 * i].0,
                    "non-finite displacement (NaN or infinity)",
                ));
            }
            Some(u)
        }
        None => None,
    };
    for (a, what) in [(&offsets, "offsets"), (&types, "types")] {
        if a.values.len() != t {
            return Err(doc.error(
                a.tag_start,
                format!("{what} holds {} values, expected {t} cells", a.values.len()),
            ));
        }
    }
    let conn = parse_ints(&doc, &connectivity, "node index")?;
    let ends = parse_ints(&doc, &offsets, "cell offset")?;
    let kinds = parse_ints(&doc, &types, "cell type")?;
    let mut tets = Vec::with_capacity(t);
    let mut tet_lines = Vec::with_capacity(t);
    let mut skipped: Vec<(usize, usize)> = Vec::new();
    let mut start = 0;
    for c in 0..t {
        let stop = ends[c];
        if stop < start || stop > conn.len() {
            return Err(doc.error(
                offsets.values[c].0,
                format!(
                    "cell offset {stop} is out of order or past the {} connectivity entries",
                    conn.len()
                ),
            ));
        }
        if kinds[c] == usize::from(VTK_TETRA) {
            if stop - start != 4 {
                return Err(doc.error(
                    offsets.values[c].0,
                    format!("tetra cell {c} has {} nodes, expected 4", stop - start),
                ));
            }
            let mut tet = [0; 4];
            for (k, v) in tet.iter_mut().enumerate() {
                let i = conn[start + k];
                if i >= n {
                    return Err(doc.error(
                        connectivity.values[start + k].0,
                        format!("tet references node {i} but there are {n} nodes"),
                    ));
                }
                *v = i;
            }
            tets.push(tet);
            tet_lines.push(doc.line(connectivity.values[start].0));
        } else {
            match skipped.iter_mut().find(|(k, _)| *k == kinds[c]) {
                Some((_, count)) => *count += 1,
                None => skipped.push((kinds[c], 1)),
            }
        }
        start = stop;
    }
    let mut warnings: Vec<String> = skipped
        .into_iter()
        .map(|(kind, count)| format!("skipped {count} cells of VTK type {kind} (not tetra)"))
        .collect();
    let origin = Origin {
        node_file: path,
        node_lines,
        tet_file: path,
        tet_lines,
        end_line: end,
    };
    let mesh = text::build_mesh(nodes, tets, &origin, &mut warnings)?;
    Ok(VtuContents {
        mesh,
        displacement,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-written file: comment, attribute order different from ours, one triangle cell
    /// (type 5) to skip, and a second point-data array that is not the displacement.
    const HAND: &str = r#"<?xml version="1.0"?>
<!-- hand written -->
<VTKFile type="UnstructuredGrid" byte_order="LittleEndian">
 <UnstructuredGrid>
  <Piece NumberOfCells="2" NumberOfPoints="4">
   <PointData>
    <DataArray Name="temperature" type="Float32" format="ascii">1 2 3 4</DataArray>
   </PointData>
   <Points>
    <DataArray NumberOfComponents="3" type="Float64" format="ascii">
     0 0 0  1 0 0
     0 1 0  0 0 1
    </DataArray>
   </Points>
   <Cells>
    <DataArray type="Int32" Name="connectivity" format="ascii">0 1 2
     0 1 2 3</DataArray>
    <DataArray type="Int32" Name="offsets" format="ascii">3 7</DataArray>
    <DataArray type="UInt8" Name="types" format="ascii">5 10</DataArray>
   </Cells>
  </Piece>
 </UnstructuredGrid>
</VTKFile>
"#;

    fn err(text: &str) -> String {
        parse(Path::new("m.vtu"), text).unwrap_err().to_string()
    }

    #[test]
    fn reads_hand_written_file() {
        let r = parse(Path::new("m.vtu"), HAND).unwrap();
        assert!(r.displacement.is_none());
        assert_eq!(r.mesh.tets(), &[[0, 1, 2, 3]]);
        assert_eq!(r.mesh.nodes()[3], [0.0, 0.0, 1.0]);
        assert_eq!(r.warnings, ["skipped 1 cells of VTK type 5 (not tetra)"]);
    }

    #[test]
    fn errors_name_lines() {
        assert_eq!(
            err(&HAND.replace("0 1 2 3<", "0 1 2 4<")),
            "m.vtu:17: tet references node 4 but there are 4 nodes"
        );
        assert_eq!(
            err(&HAND.replace("0 1 0  0 0 1", "0 1 0  0 0 x")),
            "m.vtu:12: malformed number 'x' (expected Points)"
        );
        assert_eq!(
            err(&HAND.replace("0 1 0  0 0 1", "0 1 0  0 0")),
            "m.vtu:10: Points holds 11 values, expected 3 × 4 points"
        );
        assert!(err(&HAND.replace("0 1 2 3<", "0 1 2 2<")).starts_with("m.vtu:17: degenerate"));
        assert_eq!(
            err(&HAND.replace(
                "format=\"ascii\">\n     0 0 0",
                "format=\"binary\">\n     0 0 0"
            )),
            "m.vtu:10: DataArray '' has format=\"binary\"; only ascii is supported"
        );
        let with_u = HAND.replace(
            "   <PointData>\n",
            "   <PointData>\n    <DataArray Name=\"displacement\" format=\"ascii\">\n     \
             0 0 0 0 0 0\n     0 0 0 0 nan 0</DataArray>\n",
        );
        assert_eq!(
            err(&with_u),
            "m.vtu:9: non-finite displacement (NaN or infinity)"
        );
        let cut = &HAND[..HAND.find("  </Piece>").unwrap()];
        assert!(err(cut).contains("<Piece> is not closed"));
    }
}
