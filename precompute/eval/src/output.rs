//! Writing results: every file goes to a temporary name beside its target and is renamed into
//! place once complete, so a failure never leaves a partial file under the final name.

use crate::error::EvalError;
use std::path::Path;

/// Writes `bytes` to `path` atomically (a temporary file beside it, renamed on success).
///
/// # Errors
/// [`EvalError::Io`] naming `path`; [`EvalError::Invalid`] when `path` has no file name.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), EvalError> {
    let Some(name) = path.file_name() else {
        return Err(EvalError::Invalid(format!(
            "{}: not a file path",
            path.display()
        )));
    };
    let tmp = path.with_file_name(format!(".{}.tmp", name.to_string_lossy()));
    std::fs::write(&tmp, bytes).map_err(EvalError::io(path))?;
    std::fs::rename(&tmp, path).map_err(EvalError::io(path))?;
    Ok(())
}
