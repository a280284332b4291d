//! Data sets read back from `train-data` folders.

use super::{Dataset, FEATURES, TARGETS};
use crate::npy::{self, NpyError};
use std::path::{Path, PathBuf};

/// Why a data set could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// A file is missing or not a 2-D f32 `.npy`.
    #[error(transparent)]
    Npy(#[from] NpyError),
    /// The arrays do not have the shapes of eight features and three targets per row.
    #[error(
        "{dir}: expected n×{FEATURES} features and n×{TARGETS} targets, got {features_rows}×{features_cols} and {targets_rows}×{targets_cols}{hint}",
        dir = dir.display(),
        hint = if *features_cols == 7 {
            " (seven features: data made before the hold input; regenerate it with train-data)"
        } else {
            ""
        }
    )]
    Shape {
        /// The folder.
        dir: PathBuf,
        /// Rows of the feature array.
        features_rows: usize,
        /// Columns of the feature array.
        features_cols: usize,
        /// Rows of the target array.
        targets_rows: usize,
        /// Columns of the target array.
        targets_cols: usize,
    },
}

impl Dataset {
    /// One split (`train`, `validation` or `test`) of every folder in `dirs`, joined in the
    /// order given: `{split}_features.npy` and `{split}_targets.npy` of each.
    ///
    /// # Errors
    /// [`LoadError`] for a file that cannot be read or arrays of the wrong shape.
    pub fn load(dirs: &[PathBuf], split: &str) -> Result<Self, LoadError> {
        let mut all = Dataset {
            features: Vec::new(),
            targets: Vec::new(),
        };
        for dir in dirs {
            let d = load_one(dir, split)?;
            all.features.extend(d.features);
            all.targets.extend(d.targets);
        }
        Ok(all)
    }
}

fn load_one(dir: &Path, split: &str) -> Result<Dataset, LoadError> {
    let (f, fr, fc) = npy::read_f32_2d(&dir.join(format!("{split}_features.npy")))?;
    let (t, tr, tc) = npy::read_f32_2d(&dir.join(format!("{split}_targets.npy")))?;
    if fc != FEATURES || tc != TARGETS || fr != tr {
        return Err(LoadError::Shape {
            dir: dir.to_path_buf(),
            features_rows: fr,
            features_cols: fc,
            targets_rows: tr,
            targets_cols: tc,
        });
    }
    Ok(Dataset {
        features: f
            .chunks_exact(FEATURES)
            .map(|c| c.try_into().unwrap_or([0.0; FEATURES]))
            .collect(),
        targets: t
            .chunks_exact(TARGETS)
            .map(|c| c.try_into().unwrap_or([0.0; TARGETS]))
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, split: &str, rows: usize, cols: usize, first: f32) {
        let f: Vec<f32> = (0..rows * cols).map(|i| first + i as f32).collect();
        let t: Vec<f32> = (0..rows * TARGETS).map(|i| -(first + i as f32)).collect();
        npy::write_f32_2d(&dir.join(format!("{split}_features.npy")), &f, rows, cols).unwrap();
        npy::write_f32_2d(&dir.join(format!("{split}_targets.npy")), &t, rows, TARGETS).unwrap();
    }

    #[test]
    fn folders_are_joined_in_order_and_bad_shapes_refused() {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        write(a.path(), "train", 2, FEATURES, 0.0);
        write(b.path(), "train", 1, FEATURES, 100.0);
        let dirs = [a.path().to_path_buf(), b.path().to_path_buf()];
        let d = Dataset::load(&dirs, "train").unwrap();
        assert_eq!(d.len(), 3);
        assert_eq!(d.features[1][0], FEATURES as f32);
        assert_eq!(d.features[2][0], 100.0);
        assert_eq!(d.targets[2][0], -100.0);

        write(a.path(), "test", 2, 7, 0.0);
        let e = Dataset::load(&dirs[..1], "test").unwrap_err().to_string();
        assert!(e.contains("2×7") && e.contains("seven features"), "{e}");
        let e = Dataset::load(&dirs[..1], "validation").unwrap_err();
        assert!(matches!(e, LoadError::Npy(_)), "{e}");
    }
}
