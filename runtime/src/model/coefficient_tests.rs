//! What the per-mode coefficient sections' tests share: a one-node, two-mode asset written
//! with one optional section, a model over an aligned copy, and the load checks every such
//! section has (finite, ≥ 0, exactly 3 r values).

extern crate std;

use std::vec;
use std::vec::Vec;

use super::*;

/// The eigenvalues of [`two_modes`].
const LAMBDA: [f32; 2] = [4.0, 90.0];

/// A one-node, two-mode asset with damping `c` and uniform projection `projection` (axis a at
/// `2 a`), the writer then given to `with` (to add a section), encoded.
pub(super) fn two_modes<'a>(
    c: &'a [f32; 2],
    projection: &'a [f32; 6],
    with: impl FnOnce(AssetWriter<'a>) -> AssetWriter<'a>,
) -> Vec<u8> {
    two_modes_of(&LAMBDA, c, projection, with)
}

/// [`two_modes`] with the eigenvalues `lambda`.
pub(super) fn two_modes_of<'a>(
    lambda: &'a [f32; 2],
    c: &'a [f32; 2],
    projection: &'a [f32; 6],
    with: impl FnOnce(AssetWriter<'a>) -> AssetWriter<'a>,
) -> Vec<u8> {
    let writer = with(AssetWriter::new(
        ModeSections {
            eigenvalues: lambda,
            damping: c,
            mode_rows: &[0.0, 0.0, 1.0, 0.0, 0.0, 1.0],
            uniform_projection: projection,
        },
        NodeSections {
            masses: &[0.25],
            rest_positions: &[1.0, 0.0, 0.0],
            node_ids: &[0],
            output_nodes: &[0],
        },
    ));
    let len = writer.encoded_len().unwrap();
    let mut file = vec![0u8; len + 16];
    let at = file.as_ptr().align_offset(16);
    writer.write(&mut file[at..at + len]).unwrap();
    file.drain(..at);
    file.truncate(len);
    file
}

/// Copies `bytes` to a 16-byte-aligned buffer and runs `f` on the model.
pub(super) fn with_model<T>(bytes: &[u8], f: impl FnOnce(Result<Model<'_>, LoadError>) -> T) -> T {
    let mut buf = vec![0u8; bytes.len() + 16];
    let at = buf.as_ptr().align_offset(16);
    buf[at..at + bytes.len()].copy_from_slice(bytes);
    f(Model::from_bytes(&buf[at..at + bytes.len()]))
}

/// A section of per-mode coefficients (ι_j, x_j, y_j) refuses a negative, NaN or infinite
/// value in any of its 6 entries (`asset` writes one with the given coefficients) as
/// `section`'s error, and the writer refuses 2 entries for 1 mode (`add` adds the section
/// to a writer) as a shape error of `kind`.
pub(super) fn check_bad_coefficients(
    section: Section,
    kind: SectionKind,
    asset: impl Fn(&[f32]) -> Vec<u8>,
    add: impl for<'w> Fn(AssetWriter<'w>, &'w [f32]) -> AssetWriter<'w>,
) {
    for (bad, want) in [
        (-1.0f32, LoadError::Negative(section)),
        (f32::NAN, LoadError::NonFinite(section)),
        (f32::INFINITY, LoadError::NonFinite(section)),
    ] {
        for at in 0..6 {
            let mut d = [1.0f32; 6];
            d[at] = bad;
            let bytes = asset(&d);
            with_model(&bytes, |m| assert_eq!(m.unwrap_err(), want, "entry {at}"));
        }
    }
    let writer = AssetWriter::new(
        ModeSections {
            eigenvalues: &[4.0],
            damping: &[0.1],
            mode_rows: &[0.0, 1.0, 0.0],
            uniform_projection: &[0.0, 0.5, 0.0],
        },
        NodeSections {
            masses: &[0.25],
            rest_positions: &[1.0, 0.0, 0.0],
            node_ids: &[0],
            output_nodes: &[0],
        },
    );
    let two = [1.0f32, 1.0];
    assert_eq!(
        add(writer, &two).encoded_len().unwrap_err(),
        WriteError::Shape(kind)
    );
}
