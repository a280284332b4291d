//! Getting asset bytes onto a 16-byte boundary, which [`crate::Model::from_bytes`] needs to
//! borrow them in place.
//!
//! Bytes embedded in the binary are aligned by wrapping them, with no copy and no `unsafe`:
//!
//! ```
//! use deepwarp_runtime::Aligned;
//! // In a real program: `&Aligned(*include_bytes!("beam.dwa"))`.
//! static ASSET: &Aligned<[u8]> = &Aligned(*b"any bytes, aligned to 16");
//! assert_eq!(ASSET.0.as_ptr() as usize % 16, 0);
//! // deepwarp_runtime::Model::from_bytes(&ASSET.0)
//! ```
//!
//! `&Aligned<[u8; N]>` coerces to `&Aligned<[u8]>` (an unsizing coercion of the struct's
//! last field), so the static's type does not name the file's length. Bytes read at run time
//! into memory of unknown alignment (a network buffer, a `Vec<u8>`) are copied once with
//! [`copy_aligned`] into caller storage.

use crate::LoadError;

/// A value placed at a 16-byte-aligned address: `Aligned<[u8; N]>` for a buffer or an
/// `include_bytes!` array, `Aligned<[u8]>` for a reference to one of any length.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[repr(C, align(16))]
pub struct Aligned<T: ?Sized>(pub T);

/// Copies `bytes` into `storage` at its first 16-byte-aligned offset and returns the aligned
/// copy, for [`crate::Model::from_bytes`]. `storage.len() ≥ bytes.len() + 15` always
/// suffices; storage that is itself aligned (an [`Aligned`] array) needs only `bytes.len()`.
///
/// # Errors
/// [`LoadError::StorageTooSmall`] if the copy does not fit after the alignment offset.
pub fn copy_aligned<'b>(bytes: &[u8], storage: &'b mut [u8]) -> Result<&'b [u8], LoadError> {
    let offset = storage.as_ptr().align_offset(super::SECTION_ALIGN);
    let end = offset
        .checked_add(bytes.len())
        .ok_or(LoadError::StorageTooSmall)?;
    let dst = storage
        .get_mut(offset..end)
        .ok_or(LoadError::StorageTooSmall)?;
    dst.copy_from_slice(bytes);
    Ok(dst)
}
