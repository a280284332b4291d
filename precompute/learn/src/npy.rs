//! NumPy `.npy` files, format version 1.0, for 2-D little-endian `f32` arrays in C order —
//! the exchange format of the training data (features n×8, targets n×3).
//!
//! Layout (NumPy Enhancement Proposal 1, "A simple file format for NumPy arrays"):
//! the magic `\x93NUMPY`, the version bytes `1 0`, a little-endian `u16` header length
//! `HEADER_LEN`, then `HEADER_LEN` bytes of ASCII: a Python dict literal
//! `{'descr': '<f4', 'fortran_order': False, 'shape': (R, C), }` padded with spaces and ended
//! by `\n` so that the data starts at a multiple of 64 bytes (NumPy ≥ 1.x pads to 64; the spec
//! only requires 16, 64 keeps the data aligned for any reader), then R·C `f32` values row by row.
//!
//! The reader accepts what NumPy writes for such an array: versions 1.0, 2.0 and 3.0 (`u32`
//! header length), any key order, optional spaces and trailing commas; it refuses anything
//! else (other dtypes, Fortran order, other ranks) with an error rather than guessing.
//!
//! Writes are atomic: a temporary file beside the target, renamed into place once complete.

use std::io::Write;
use std::path::{Path, PathBuf};

/// The magic string that opens every `.npy` file.
const MAGIC: &[u8; 6] = b"\x93NUMPY";
/// The data offset is padded to a multiple of this.
const ALIGN: usize = 64;

/// Why an `.npy` file could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum NpyError {
    /// The file system refused.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// `data.len() != rows * cols` on write (or the product overflows).
    #[error("array of {len} values does not have shape {rows}×{cols}")]
    ShapeMismatch {
        /// Values given.
        len: usize,
        /// Rows claimed.
        rows: usize,
        /// Columns claimed.
        cols: usize,
    },
    /// Not an `.npy` file, or a malformed / unsupported one.
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> NpyError + '_ {
    move |source| NpyError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn format_err(path: &Path, message: impl Into<String>) -> NpyError {
    NpyError::Format {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// The complete version-1.0 header (magic through the padded dict) for a `rows × cols` f32 array.
fn header(rows: usize, cols: usize) -> Vec<u8> {
    let dict = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    // magic (6) + version (2) + header length (2) + dict + padding + '\n'.
    let unpadded = MAGIC.len() + 2 + 2 + dict.len() + 1;
    let total = unpadded.div_ceil(ALIGN) * ALIGN;
    let header_len = total - (MAGIC.len() + 4);
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[1, 0]);
    // A 2-D shape's dict is < 200 bytes: always fits the u16 of version 1.0.
    out.extend_from_slice(&(header_len as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out.resize(total - 1, b' ');
    out.push(b'\n');
    out
}

/// Write a 2-D `f32` array (C order: `data[r * cols + c]`) as an `.npy` v1.0 file, atomically.
///
/// # Errors
/// [`NpyError::ShapeMismatch`] if `data.len() != rows * cols`; [`NpyError::Io`] if the file
/// cannot be written (nothing is left under `path` then).
pub fn write_f32_2d(path: &Path, data: &[f32], rows: usize, cols: usize) -> Result<(), NpyError> {
    if rows.checked_mul(cols) != Some(data.len()) {
        return Err(NpyError::ShapeMismatch {
            len: data.len(),
            rows,
            cols,
        });
    }
    let mut bytes = header(rows, cols);
    bytes.reserve(4 * data.len());
    for v in data {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    let name = path
        .file_name()
        .ok_or_else(|| format_err(path, "not a file path"))?;
    let tmp = path.with_file_name(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(&bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        // Best effort: the temporary must not outlive a failed write.
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io_err(path))
}

/// Read a 2-D little-endian `f32` C-order `.npy` file: `(data, rows, cols)`.
///
/// # Errors
/// [`NpyError::Io`] if it cannot be read; [`NpyError::Format`] if it is not an `.npy` file, is
/// truncated or too long, or holds anything but a 2-D `<f4` C-order array.
pub fn read_f32_2d(path: &Path) -> Result<(Vec<f32>, usize, usize), NpyError> {
    let bytes = std::fs::read(path).map_err(io_err(path))?;
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        return Err(format_err(path, "not an .npy file (bad magic)"));
    }
    let (major, minor) = (bytes[6], bytes[7]);
    let (len_bytes, header_len): (usize, usize) = match major {
        1 => (2, u16::from_le_bytes([bytes[8], bytes[9]]) as usize),
        2 | 3 if bytes.len() >= 12 => (
            4,
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
        ),
        _ => {
            return Err(format_err(
                path,
                format!("unsupported .npy version {major}.{minor}"),
            ));
        }
    };
    let start = 8 + len_bytes;
    let data_start = start
        .checked_add(header_len)
        .filter(|&e| e <= bytes.len())
        .ok_or_else(|| format_err(path, "truncated header"))?;
    let dict = std::str::from_utf8(&bytes[start..data_start])
        .map_err(|_| format_err(path, "header is not text"))?;
    let (rows, cols) = parse_dict(dict).map_err(|m| format_err(path, m))?;
    let count = rows
        .checked_mul(cols)
        .ok_or_else(|| format_err(path, "shape overflows"))?;
    let payload = &bytes[data_start..];
    if count.checked_mul(4) != Some(payload.len()) {
        return Err(format_err(
            path,
            format!(
                "shape ({rows}, {cols}) needs {} data bytes, file has {}",
                count.saturating_mul(4),
                payload.len()
            ),
        ));
    }
    let data = payload
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    Ok((data, rows, cols))
}

/// Parse the header dict; only `<f4`, C order, 2-D is accepted.
fn parse_dict(dict: &str) -> Result<(usize, usize), String> {
    let d = dict.trim();
    let inner = d
        .strip_prefix('{')
        .and_then(|s| s.strip_suffix('}'))
        .ok_or("header is not a dict")?;
    let mut descr = None;
    let mut fortran = None;
    let mut shape = None;
    let mut rest = inner.trim();
    while !rest.is_empty() {
        let (key, after) = quoted(rest).ok_or("bad key in header")?;
        let after = after
            .trim_start()
            .strip_prefix(':')
            .ok_or("missing ':' in header")?
            .trim_start();
        let after = match key {
            "descr" => {
                let (v, a) = quoted(after).ok_or("bad 'descr'")?;
                descr = Some(v);
                a
            }
            "fortran_order" => {
                if let Some(a) = after.strip_prefix("False") {
                    fortran = Some(false);
                    a
                } else if let Some(a) = after.strip_prefix("True") {
                    fortran = Some(true);
                    a
                } else {
                    return Err("bad 'fortran_order'".into());
                }
            }
            "shape" => {
                let close = after.find(')').ok_or("bad 'shape'")?;
                let tuple = after
                    .strip_prefix('(')
                    .ok_or("bad 'shape'")?
                    .get(..close - 1)
                    .ok_or("bad 'shape'")?;
                let dims: Vec<&str> = tuple
                    .split(',')
                    .map(str::trim)
                    .filter(|s| !s.is_empty())
                    .collect();
                let dims: Vec<usize> = dims
                    .iter()
                    .map(|s| s.parse::<usize>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| "bad 'shape'")?;
                shape = Some(dims);
                &after[close + 1..]
            }
            other => return Err(format!("unexpected header key '{other}'")),
        };
        let after = after.trim_start();
        rest = after.strip_prefix(',').unwrap_or(after).trim_start();
        if !after.starts_with(',') && !rest.is_empty() {
            return Err("missing ',' in header".into());
        }
    }
    match descr {
        Some("<f4") => {}
        Some(other) => {
            return Err(format!("dtype '{other}' is not little-endian f32 ('<f4')"));
        }
        None => return Err("header lacks 'descr'".into()),
    }
    match fortran {
        Some(false) => {}
        Some(true) => return Err("Fortran-order arrays are not supported".into()),
        None => return Err("header lacks 'fortran_order'".into()),
    }
    match shape.as_deref() {
        Some(&[r, c]) => Ok((r, c)),
        Some(s) => Err(format!("array is {}-D, expected 2-D", s.len())),
        None => Err("header lacks 'shape'".into()),
    }
}

/// A leading `'…'` or `"…"` string: (contents, rest).
fn quoted(s: &str) -> Option<(&str, &str)> {
    let q = s.chars().next().filter(|c| *c == '\'' || *c == '"')?;
    let body = &s[1..];
    let end = body.find(q)?;
    Some((&body[..end], &body[end + 1..]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_header_bytes_follow_the_spec() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.npy");
        let data: Vec<f32> = (0..21).map(|k| k as f32 * 0.5 - 3.25).collect();
        write_f32_2d(&path, &data, 3, 7).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..6], b"\x93NUMPY");
        assert_eq!(&bytes[6..8], &[1, 0]);
        let hl = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + hl) % 64, 0, "data must start 64-byte aligned");
        let dict = std::str::from_utf8(&bytes[10..10 + hl]).unwrap();
        assert!(dict.starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (3, 7), }"));
        assert!(dict.ends_with('\n'));
        assert!(dict[..dict.len() - 1].ends_with(' ') || dict.len() < 64);
        assert_eq!(bytes.len(), 10 + hl + 4 * 21);
        // Row-major, little-endian: element (1, 2) is data[9].
        let off = 10 + hl + 4 * 9;
        assert_eq!(&bytes[off..off + 4], &data[9].to_le_bytes());
        let (back, r, c) = read_f32_2d(&path).unwrap();
        assert_eq!((r, c), (3, 7));
        assert_eq!(back, data);
        // No temporary left behind.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    /// Byte for byte what NumPy 2.4.6 writes for
    /// `np.save(f, np.arange(6, dtype='<f4').reshape(2, 3))` (checked on this machine).
    #[test]
    fn matches_numpy_byte_for_byte() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("np.npy");
        let data: Vec<f32> = (0..6).map(|k| k as f32).collect();
        write_f32_2d(&path, &data, 2, 3).unwrap();
        let mut numpy = b"\x93NUMPY\x01\x00\x76\x00".to_vec();
        numpy.extend_from_slice(b"{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }");
        numpy.resize(127, b' ');
        numpy.push(b'\n');
        for v in &data {
            numpy.extend_from_slice(&v.to_le_bytes());
        }
        assert_eq!(numpy.len(), 152);
        assert_eq!(std::fs::read(&path).unwrap(), numpy);
    }

    #[test]
    fn empty_array_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.npy");
        write_f32_2d(&path, &[], 0, 7).unwrap();
        assert_eq!(read_f32_2d(&path).unwrap(), (vec![], 0, 7));
    }

    #[test]
    fn reads_numpy_variants() {
        // What NumPy writes in version 2.0, with a different key order and no trailing comma.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("v2.npy");
        let dict = "{'shape': (2, 1), 'fortran_order': False, 'descr': '<f4'}";
        let mut b = b"\x93NUMPY\x02\x00".to_vec();
        let mut d = dict.as_bytes().to_vec();
        while !(12 + d.len() + 1).is_multiple_of(64) {
            d.push(b' ');
        }
        d.push(b'\n');
        b.extend_from_slice(&(d.len() as u32).to_le_bytes());
        b.extend_from_slice(&d);
        b.extend_from_slice(&1.5f32.to_le_bytes());
        b.extend_from_slice(&(-2.0f32).to_le_bytes());
        std::fs::write(&path, b).unwrap();
        assert_eq!(read_f32_2d(&path).unwrap(), (vec![1.5, -2.0], 2, 1));
    }

    #[test]
    fn bad_files_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.npy");
        let good = {
            write_f32_2d(&p, &[1.0, 2.0], 1, 2).unwrap();
            std::fs::read(&p).unwrap()
        };
        let check = |bytes: &[u8], needle: &str| {
            std::fs::write(&p, bytes).unwrap();
            let e = read_f32_2d(&p).unwrap_err().to_string();
            assert!(e.contains(needle), "{e} should mention {needle}");
        };
        check(b"hello", "magic");
        check(&good[..good.len() - 1], "data bytes");
        let mut long = good.clone();
        long.push(0);
        check(&long, "data bytes");
        // Same-length replacements inside the header (the magic is not UTF-8: work on bytes).
        let swap = |from: &str, to: &str| {
            assert_eq!(from.len(), to.len());
            let mut b = good.clone();
            let at = b
                .windows(from.len())
                .position(|w| w == from.as_bytes())
                .unwrap();
            b[at..at + from.len()].copy_from_slice(to.as_bytes());
            b
        };
        check(&swap("<f4", "<f8"), "dtype");
        check(&swap("False", "True "), "Fortran");
        check(&swap("(1, 2)", "(2,  )"), "1-D");
        check(&swap("(1, 2), ", "(1,2,1),"), "3-D");
        let mut v9 = good.clone();
        v9[6] = 9;
        check(&v9, "version");
        assert!(matches!(
            write_f32_2d(&p, &[1.0], 1, 2),
            Err(NpyError::ShapeMismatch { .. })
        ));
        assert!(matches!(
            read_f32_2d(&dir.path().join("missing.npy")),
            Err(NpyError::Io { .. })
        ));
    }
}
