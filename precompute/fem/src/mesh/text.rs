//! Shared plumbing of the text mesh formats: reading a file into memory, walking its
//! significant lines with their 1-based numbers, parsing numbers with `file:line` errors,
//! mapping [`TetMesh::new`]'s index-based errors back to lines, and all-or-nothing writes.

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use super::{MeshError, TetMesh};

/// Read a whole file as text. Invalid UTF-8 is replaced rather than rejected, so that a binary
/// file (e.g. a binary `.msh`) reaches the parser and gets a precise message instead of a bare
/// "stream did not contain valid UTF-8".
pub(crate) fn read_text(path: &Path) -> Result<String, MeshError> {
    let bytes = std::fs::read(path).map_err(|source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(match String::from_utf8(bytes) {
        Ok(s) => s,
        Err(e) => String::from_utf8_lossy(e.as_bytes()).into_owned(),
    })
}

/// A parse error at a line.
pub(crate) fn parse_error(path: &Path, line: usize, message: impl Into<String>) -> MeshError {
    MeshError::Parse {
        path: path.to_path_buf(),
        line,
        message: message.into(),
    }
}

/// The significant lines of a text file: comments (from `comment` to the end of the line) are
/// cut, surrounding whitespace is trimmed, and blank lines are skipped.
#[derive(Debug)]
pub(crate) struct Lines<'a> {
    path: &'a Path,
    inner: std::iter::Enumerate<std::str::Lines<'a>>,
    comment: Option<char>,
    /// Number of lines in the file, for "unexpected end of file" messages.
    total: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(path: &'a Path, text: &'a str, comment: Option<char>) -> Self {
        Self {
            path,
            inner: text.lines().enumerate(),
            comment,
            total: text.lines().count(),
        }
    }

    pub(crate) fn path(&self) -> &'a Path {
        self.path
    }

    /// The line an end-of-file error points at: the file's last line (1 for an empty file).
    pub(crate) fn end_line(&self) -> usize {
        self.total.max(1)
    }

    /// The next significant line and its 1-based number.
    pub(crate) fn next_line(&mut self) -> Option<(usize, &'a str)> {
        for (i, raw) in self.inner.by_ref() {
            let cut = match self.comment {
                Some(c) => raw.split(c).next().unwrap_or(""),
                None => raw,
            };
            let line = cut.trim();
            if !line.is_empty() {
                return Some((i + 1, line));
            }
        }
        None
    }

    /// The next significant line, or a "truncated" error saying what was expected.
    pub(crate) fn expect(&mut self, what: &str) -> Result<(usize, &'a str), MeshError> {
        match self.next_line() {
            Some(l) => Ok(l),
            None => Err(self.truncated(what)),
        }
    }

    /// "unexpected end of file" at the last line.
    pub(crate) fn truncated(&self, what: &str) -> MeshError {
        parse_error(
            self.path,
            self.end_line(),
            format!("unexpected end of file: expected {what}"),
        )
    }

    pub(crate) fn error(&self, line: usize, message: impl Into<String>) -> MeshError {
        parse_error(self.path, line, message)
    }
}

/// Split a line into whitespace-separated fields, reusing `buf`.
pub(crate) fn fields<'a>(line: &'a str, buf: &mut Vec<&'a str>) {
    buf.clear();
    buf.extend(line.split_ascii_whitespace());
}

/// Check a line's field count.
pub(crate) fn expect_fields(
    path: &Path,
    line: usize,
    got: usize,
    want: usize,
    what: &str,
) -> Result<(), MeshError> {
    if got == want {
        Ok(())
    } else {
        Err(parse_error(
            path,
            line,
            format!("expected {want} values ({what}), found {got}"),
        ))
    }
}

/// Parse a float; non-finite values are accepted here and rejected by [`build_mesh`], which
/// names the node.
pub(crate) fn parse_f64(path: &Path, line: usize, tok: &str, what: &str) -> Result<f64, MeshError> {
    tok.parse::<f64>().map_err(|_| {
        parse_error(
            path,
            line,
            format!("malformed number '{tok}' (expected {what})"),
        )
    })
}

/// Parse a non-negative integer.
pub(crate) fn parse_usize(
    path: &Path,
    line: usize,
    tok: &str,
    what: &str,
) -> Result<usize, MeshError> {
    tok.parse::<usize>().map_err(|_| {
        parse_error(
            path,
            line,
            format!("malformed integer '{tok}' (expected {what})"),
        )
    })
}

/// Where each node and tet of a file-read mesh came from, so that [`TetMesh::new`]'s errors
/// (which give a 0-based node or tet index) can be reported at the right file and line.
#[derive(Debug)]
pub(crate) struct Origin<'a> {
    pub node_file: &'a Path,
    pub node_lines: Vec<usize>,
    pub tet_file: &'a Path,
    pub tet_lines: Vec<usize>,
    /// Line for problems with no line of their own (an empty mesh): the tet file's end.
    pub end_line: usize,
}

/// Build the mesh, mapping validation errors back to file lines, and warn about nodes no tet
/// uses (they have no stiffness and no mass, so a solve on such a mesh is singular).
pub(crate) fn build_mesh(
    nodes: Vec<[f64; 3]>,
    tets: Vec<[usize; 4]>,
    origin: &Origin<'_>,
    warnings: &mut Vec<String>,
) -> Result<TetMesh, MeshError> {
    let node_line = |n: usize| origin.node_lines.get(n).copied().unwrap_or(origin.end_line);
    let tet_line = |t: usize| origin.tet_lines.get(t).copied().unwrap_or(origin.end_line);
    let mut used = vec![false; nodes.len()];
    for tet in &tets {
        for &i in tet {
            if let Some(u) = used.get_mut(i) {
                *u = true;
            }
        }
    }
    let unused = used.iter().filter(|&&u| !u).count();
    let mesh = TetMesh::new(nodes, tets).map_err(|e| match e {
        MeshError::IndexOutOfRange { tet, index, nodes } => parse_error(
            origin.tet_file,
            tet_line(tet),
            format!("tet references node {index} (0-based) but there are {nodes} nodes"),
        ),
        MeshError::Degenerate { tet, volume } => parse_error(
            origin.tet_file,
            tet_line(tet),
            format!(
                "degenerate tet (signed volume {volume:e}): its four nodes are (nearly) coplanar"
            ),
        ),
        MeshError::NonFinite { node } => parse_error(
            origin.node_file,
            node_line(node),
            "non-finite coordinate (NaN or infinity)",
        ),
        MeshError::Empty { nodes, tets } => parse_error(
            origin.tet_file,
            origin.end_line,
            format!("the file holds no mesh ({nodes} nodes, {tets} tets)"),
        ),
        other => other,
    })?;
    if unused > 0 {
        warnings.push(format!(
            "{unused} of {} nodes are used by no tet (they have no mass or stiffness)",
            mesh.node_count()
        ));
    }
    Ok(mesh)
}

/// Per-node data handed to a writer must have one finite entry per node: a NaN written to a
/// file would come back as garbage (or not at all) in the next tool.
pub(crate) fn check_point_data(
    mesh: &TetMesh,
    data: &[[f64; 3]],
    name: &str,
) -> Result<(), MeshError> {
    if data.len() != mesh.node_count() {
        return Err(MeshError::Invalid {
            message: format!(
                "{name} has {} entries but the mesh has {} nodes",
                data.len(),
                mesh.node_count()
            ),
        });
    }
    if let Some(i) = data.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
        return Err(MeshError::Invalid {
            message: format!("{name} of node {i} is not finite"),
        });
    }
    Ok(())
}

/// A file being written beside its target. [`Staged::commit`] renames it into place; dropping
/// it uncommitted deletes it, so an error half way never leaves a partial target behind.
#[derive(Debug)]
pub(crate) struct Staged {
    tmp: PathBuf,
    target: PathBuf,
    committed: bool,
}

static STAGE_COUNTER: AtomicUsize = AtomicUsize::new(0);

impl Staged {
    /// Write `target`'s future content into a fresh temporary file in the same directory (a
    /// rename is only atomic within one file system).
    pub(crate) fn write(
        target: &Path,
        body: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
    ) -> Result<Self, MeshError> {
        let io_err = |source| MeshError::Io {
            path: target.to_path_buf(),
            source,
        };
        let name = target
            .file_name()
            .ok_or_else(|| io_err(io::Error::other("the path names no file")))?;
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let n = STAGE_COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".{}.{n}.tmp", std::process::id()));
        let tmp = dir.join(tmp_name);
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(io_err)?;
        // From here on `staged` owns the temporary file and deletes it on any early return.
        let staged = Self {
            tmp,
            target: target.to_path_buf(),
            committed: false,
        };
        let mut w = BufWriter::new(file);
        body(&mut w).map_err(io_err)?;
        w.into_inner()
            .map_err(|e| io_err(e.into_error()))?
            .sync_all()
            .map_err(io_err)?;
        Ok(staged)
    }

    /// Move the finished file into place.
    pub(crate) fn commit(mut self) -> Result<(), MeshError> {
        std::fs::rename(&self.tmp, &self.target).map_err(|source| MeshError::Io {
            path: self.target.clone(),
            source,
        })?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            // Best effort: the temporary file is ours and hidden; failing to remove it must
            // not mask the error that brought us here.
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn lines_skip_comments_and_blanks_and_count_from_one() {
        let text = "# header\n\n  1 2 # tail\n\t\n3\n";
        let mut l = Lines::new(Path::new("f"), text, Some('#'));
        assert_eq!(l.next_line(), Some((3, "1 2")));
        assert_eq!(l.next_line(), Some((5, "3")));
        assert_eq!(l.next_line(), None);
        let e = l.expect("more").unwrap_err().to_string();
        assert_eq!(e, "f:5: unexpected end of file: expected more");
    }

    #[test]
    fn number_errors_name_file_line_and_token() {
        let p = Path::new("a.node");
        let e = parse_f64(p, 7, "1.2.3", "x coordinate")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "a.node:7: malformed number '1.2.3' (expected x coordinate)"
        );
        assert!(parse_usize(p, 1, "-1", "count").is_err());
        assert_eq!(parse_usize(p, 1, "42", "count").unwrap(), 42);
    }

    #[test]
    fn failed_stage_leaves_nothing_and_keeps_old_target() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.txt");
        std::fs::write(&target, "old").unwrap();
        let r = Staged::write(&target, |w| {
            w.write_all(b"partial")?;
            Err(io::Error::other("disk full"))
        });
        assert!(r.unwrap_err().to_string().contains("disk full"));
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        // An uncommitted success is discarded too.
        drop(Staged::write(&target, |w| w.write_all(b"new")).unwrap());
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        Staged::write(&target, |w| w.write_all(b"new"))
            .unwrap()
            .commit()
            .unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
