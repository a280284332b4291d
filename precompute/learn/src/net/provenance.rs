//! The training provenance a `.dwn` file carries as its metadata (JSON), as `deepwarp train`
//! writes it.

use serde::Serialize;
use std::path::PathBuf;

/// The training provenance a `.dwn` file carries as metadata. Fields in alphabetical order,
/// the order of the keys in the encoded JSON.
#[derive(Debug, Serialize)]
pub struct Provenance<'a> {
    /// `--base`, when it is not the linear ũ.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base: Option<&'static str>,
    /// The first `--data` folder.
    pub data: PathBuf,
    /// Training epochs.
    pub epochs: usize,
    /// `--final-lr`, when the learning rate decayed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_lr: Option<f64>,
    /// Hidden layer widths.
    pub hidden: &'a [usize],
    /// `"fitted"` for an i8 file whose levels were fitted to the data.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub i8_rounding: Option<&'static str>,
    /// The law's name.
    pub material: &'a str,
    /// The folders after the first (`--data` given more than once).
    #[serde(skip_serializing_if = "<[PathBuf]>::is_empty")]
    pub more_data: &'a [PathBuf],
    /// `--qat-epochs` and `--qat-lr` of an i8 file that was tuned.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qat_epochs: Option<usize>,
    /// See `qat_epochs`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qat_lr: Option<f64>,
    /// `--relative-loss`, when the loss was weighted.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub relative_loss: Option<f64>,
    /// `--seed`.
    pub seed: u64,
    /// The file's weight kind: `f32`, `i16` or `i8`.
    pub weights: &'a str,
}
