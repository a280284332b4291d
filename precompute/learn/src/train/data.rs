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
