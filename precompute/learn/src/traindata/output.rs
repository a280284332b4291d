//! The data set on disk: `DIR/{train,validation,test}_{features,targets}.npy` (n×8 and n×3
//! little-endian f32, C order) and `DIR/meta.json`. Written into a temporary folder beside
//! `DIR` and renamed into place at the end, so a failure never leaves a partial data set; an
//! existing `DIR` is replaced only if it holds nothing but these files.

use super::{FEATURE_COUNT, TARGET_COUNT, TrainDataError, TrainingSet};
use crate::features::FEATURE_NAMES;
use crate::npy::write_f32_2d;
use std::path::{Path, PathBuf};

/// Every file a data set folder holds.
pub const OUTPUT_FILES: [&str; 7] = [
    "train_features.npy",
    "train_targets.npy",
    "validation_features.npy",
    "validation_targets.npy",
    "test_features.npy",
    "test_targets.npy",
    "meta.json",
];

fn out_err(path: &Path, message: impl std::fmt::Display) -> TrainDataError {
    TrainDataError::Output {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// Check up front that `dir` can receive a data set: its parent exists, and `dir` is absent
/// or a folder holding only [`OUTPUT_FILES`] (a previous data set, which will be replaced).
///
/// # Errors
/// [`TrainDataError::Output`] naming the problem.
pub fn check_output_dir(dir: &Path) -> Result<(), TrainDataError> {
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        return Err(out_err(
            dir,
            format!("parent folder {} does not exist", parent.display()),
        ));
    }
    if dir.exists() {
        if !dir.is_dir() {
            return Err(out_err(dir, "exists and is not a folder"));
        }
        let entries = std::fs::read_dir(dir).map_err(|e| out_err(dir, e))?;
        for e in entries {
            let e = e.map_err(|e| out_err(dir, e))?;
            let name = e.file_name();
            if !OUTPUT_FILES.iter().any(|f| name == *f) {
                return Err(out_err(
                    dir,
                    format!(
                        "exists and holds '{}', which is not part of a data set; refusing to replace it",
                        name.to_string_lossy()
                    ),
                ));
            }
        }
    }
    Ok(())
}

impl TrainingSet {
    /// The JSON description written as `meta.json`; `extra` (an object) is merged in.
    pub fn meta(&self, extra: &serde_json::Value) -> serde_json::Value {
        let split = |s: &super::Split| serde_json::json!({"poses": s.poses, "pairs": s.rows()});
        let fields: Vec<serde_json::Value> = self
            .plan
            .iter()
            .map(|p| match p.shape {
                crate::features::FieldShape::Directional { direction } => serde_json::json!({
                    "kind": "directional", "direction": direction,
                    "poisson_index": p.poisson_index, "steps": p.steps,
                }),
                crate::features::FieldShape::Circular { point, axis } => serde_json::json!({
                    "kind": "circular", "axis": axis, "point": point,
                    "poisson_index": p.poisson_index, "steps": p.steps,
                }),
            })
            .collect();
        let s = &self.stats;
        let mut meta = serde_json::json!({
            "format": "deepwarp-train-data",
            "version": 1,
            "feature_names": FEATURE_NAMES,
            "feature_count": FEATURE_COUNT,
            "target_names": ["du_x_aligned", "du_y_aligned", "du_z_aligned"],
            "target_count": TARGET_COUNT,
            "units": "unit bounding sphere: lengths / sphere_radius; targets are δu = u − ũ in the aligned frame",
            "feature_min": self.feature_min,
            "feature_max": self.feature_max,
            "feature_range_over": "train",
            "sphere_center": self.sphere_center,
            "sphere_radius": self.sphere_radius,
            "split_rule": "kept poses in blocks of 8: one to test, one to validation (slots drawn per block from the seed), six to train",
            "train": split(&self.train),
            "validation": split(&self.validation),
            "test": split(&self.test),
            "poses": s.poses,
            "pairs": self.train.rows() + self.validation.rows() + self.test.rows(),
            "attempted_poses": s.attempted,
            "skipped_poses": s.skipped,
            "failed_registrations": s.failed_registrations,
            "off_branch_poses": s.off_branch,
            "branch_resolves": s.branch_resolves,
            "unwarped_poses": s.unwarped,
            "branch_jump_quantiles": s.branch_jump_quantiles(),
            "registration_solves": s.solves,
            "newton_iterations": s.newton_iterations,
            "nodes_per_pose": s.nodes_per_pose,
            "fields": fields,
        });
        if let (Some(m), Some(e)) = (meta.as_object_mut(), extra.as_object()) {
            for (k, v) in e {
                m.insert(k.clone(), v.clone());
            }
        }
        meta
    }

    /// Write the data set into `dir` (see the module doc); `extra` is merged into meta.json.
    ///
    /// # Errors
    /// [`TrainDataError::Output`] / [`TrainDataError::Npy`]; nothing is left under `dir` then
    /// (a previous data set there stays as it was).
    pub fn write_dir(&self, dir: &Path, extra: &serde_json::Value) -> Result<(), TrainDataError> {
        check_output_dir(dir)?;
        let name = dir
            .file_name()
            .ok_or_else(|| out_err(dir, "not a folder path"))?
            .to_string_lossy()
            .into_owned();
        let tmp = dir.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
        let old = dir.with_file_name(format!(".{name}.{}.old", std::process::id()));
        let result = self.write_into(&tmp, extra).and_then(|()| {
            if dir.exists() {
                std::fs::rename(dir, &old).map_err(|e| out_err(dir, e))?;
            }
            match std::fs::rename(&tmp, dir) {
                Ok(()) => {
                    // The previous data set is only removed once the new one is in place.
                    let _ = std::fs::remove_dir_all(&old);
                    Ok(())
                }
                Err(e) => {
                    let _ = std::fs::rename(&old, dir);
                    Err(out_err(dir, e))
                }
            }
        });
        if result.is_err() {
            let _ = std::fs::remove_dir_all(&tmp);
        }
        result
    }

    fn write_into(&self, tmp: &Path, extra: &serde_json::Value) -> Result<(), TrainDataError> {
        if tmp.exists() {
            std::fs::remove_dir_all(tmp).map_err(|e| out_err(tmp, e))?;
        }
        std::fs::create_dir(tmp).map_err(|e| out_err(tmp, e))?;
        for (name, split) in [
            ("train", &self.train),
            ("validation", &self.validation),
            ("test", &self.test),
        ] {
            let rows = split.rows();
            let p: PathBuf = tmp.join(format!("{name}_features.npy"));
            write_f32_2d(&p, &split.features, rows, FEATURE_COUNT)?;
            let p = tmp.join(format!("{name}_targets.npy"));
            write_f32_2d(&p, &split.targets, rows, TARGET_COUNT)?;
        }
        let mut text = serde_json::to_string_pretty(&self.meta(extra))
            .map_err(|e| out_err(&tmp.join("meta.json"), e))?;
        text.push('\n');
        let p = tmp.join("meta.json");
        std::fs::write(&p, text).map_err(|e| out_err(&p, e))
    }
}
