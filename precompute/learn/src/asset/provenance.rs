//! The build provenance an asset carries in its host-only metadata tail: enough to rebuild
//! the full-space model the runtime is compared against (mesh, constants, anchors, modes,
//! damping). The runtime never reads it; host tools (`deepwarp bench`, `deepwarp stress`)
//! read it back with [`Provenance::from_asset`].

use deepwarp_runtime::LoadError;
use serde::{Deserialize, Serialize};

/// How an asset was built, as `deepwarp build` records it.
///
/// The encoding ([`Provenance::to_json`]) is compact JSON with the keys in alphabetical
/// order; the fields are declared in that order so that the bytes are exactly those of the
/// same object written as a `serde_json::Value` (a test checks it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// Mass density ρ.
    pub density: f64,
    /// Anchored regions, as given to `--fix`.
    #[serde(default)]
    pub fix: Vec<String>,
    /// The anchored-DOF file (absolute path), if one was given.
    #[serde(default)]
    pub fix_file: Option<String>,
    /// The scene's constitutive law by name (`linear`, `corotational`, `stvk`,
    /// `neo-hookean`); the modes themselves are always linear.
    pub material: String,
    /// The largest relative residual ‖Kφ − λMφ‖ / ‖Kφ‖ of the stored modes.
    pub max_residual: f64,
    /// The mesh file (absolute path).
    pub mesh: String,
    /// The number of modes r.
    pub modes: usize,
    /// The embedded `.dwn` network's path, if the asset has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub net: Option<String>,
    /// Its weight kind (`f32`, `i16`, `i8`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub net_kind: Option<String>,
    /// The nodes the runtime outputs: `all`, `surface`, or `render` (those a render mesh's
    /// weights touch).
    pub output_nodes: String,
    /// Poisson's ratio ν.
    pub poisson: f64,
    /// Rayleigh damping `[α, β]`, C = αM + βK.
    pub rayleigh: [f64; 2],
    /// Whether the asset applies stiffness warping.
    pub warping: bool,
    /// Young's modulus k.
    pub young: f64,
}

/// Why an asset's provenance could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ProvenanceError {
    /// The bytes are not a valid asset.
    #[error("invalid asset: {0}")]
    Asset(LoadError),
    /// The metadata tail is empty or not JSON.
    #[error("the asset carries no build metadata")]
    Missing,
    /// The metadata is JSON but not a complete provenance (a field missing or mistyped).
    #[error("build metadata: {0}")]
    Invalid(serde_json::Error),
}

impl Provenance {
    /// The provenance in the metadata section of the asset `bytes`.
    ///
    /// # Errors
    /// [`ProvenanceError::Asset`] if the runtime rejects the bytes, otherwise as
    /// [`Provenance::from_json`].
    pub fn from_asset(bytes: &[u8]) -> Result<Self, ProvenanceError> {
        let owned =
            deepwarp_runtime::OwnedModel::from_bytes(bytes).map_err(ProvenanceError::Asset)?;
        Self::from_json(owned.model().metadata())
    }

    /// The provenance encoded in `json`.
    ///
    /// # Errors
    /// [`ProvenanceError::Missing`] for empty or non-JSON bytes, [`ProvenanceError::Invalid`]
    /// for JSON that lacks a field or has one of the wrong type.
    pub fn from_json(json: &[u8]) -> Result<Self, ProvenanceError> {
        serde_json::from_slice(json).map_err(|e| match e.classify() {
            serde_json::error::Category::Data => ProvenanceError::Invalid(e),
            _ => ProvenanceError::Missing,
        })
    }

    /// The metadata bytes to store in an asset ([`crate::asset::ModalAsset::metadata`]).
    ///
    /// # Errors
    /// [`ProvenanceError::Invalid`] if serialisation fails (it cannot for this struct: every
    /// field is a number, a string or a list of them).
    pub fn to_json(&self) -> Result<Vec<u8>, ProvenanceError> {
        serde_json::to_vec(self).map_err(ProvenanceError::Invalid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(net: bool) -> Provenance {
        Provenance {
            density: 1000.0,
            fix: vec!["x<=0.001".into()],
            fix_file: None,
            material: "neo-hookean".into(),
            max_residual: 3.5e-11,
            mesh: "/data/beam.msh".into(),
            modes: 12,
            net: net.then(|| "/data/beam.dwn".into()),
            net_kind: net.then(|| "i16".into()),
            output_nodes: "surface".into(),
            poisson: 0.45,
            rayleigh: [0.1, 0.002],
            warping: true,
            young: 1e5,
        }
    }

    #[test]
    fn encodes_as_the_sorted_json_object_and_reads_back() {
        for net in [false, true] {
            let p = sample(net);
            let bytes = p.to_json().unwrap();
            let value = serde_json::to_value(&p).unwrap();
            assert_eq!(bytes, serde_json::to_vec(&value).unwrap(), "key order");
            assert_eq!(value["fix_file"], serde_json::Value::Null);
            assert_eq!(value.get("net").is_some(), net);
            assert_eq!(Provenance::from_json(&bytes).unwrap(), p);
        }
    }

    #[test]
    fn missing_and_incomplete_metadata_are_told_apart() {
        assert!(matches!(
            Provenance::from_json(b""),
            Err(ProvenanceError::Missing)
        ));
        assert!(matches!(
            Provenance::from_json(b"not json"),
            Err(ProvenanceError::Missing)
        ));
        let e = Provenance::from_json(br#"{"young":1e5}"#).unwrap_err();
        assert!(matches!(e, ProvenanceError::Invalid(_)));
        assert!(e.to_string().contains("missing field"), "{e}");
        assert!(matches!(
            Provenance::from_asset(b"garbage"),
            Err(ProvenanceError::Asset(_))
        ));
    }
}
