//! The one error type of the evaluation crate: what an evaluation, a comparison or a stress
//! run can fail on, each variant naming its source so the CLI prints one line.

use deepwarp_fem::fem::FemError;
use deepwarp_fem::load::LoadError;
use deepwarp_fem::material::MaterialError;
use deepwarp_fem::mesh::MeshError;
use deepwarp_fem::modal::ModalError;
use deepwarp_fem::region::RegionError;
use deepwarp_learn::asset::AssetError;
use deepwarp_learn::features::FeatureError;
use deepwarp_learn::net::NetFileError;
use std::path::PathBuf;

use crate::baselines::BaselineError;
use crate::damping::CorrectionError;
use crate::scene::SceneError;

/// Why an evaluation stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// The input (scene, flags, asset contents) cannot be evaluated as asked; the message
    /// names the file or option and the value.
    #[error("{0}")]
    Invalid(String),
    /// A scene file.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A mesh file.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// Elastic constants.
    #[error(transparent)]
    Material(#[from] MaterialError),
    /// The FEM model.
    #[error(transparent)]
    Fem(#[from] FemError),
    /// An anchor region.
    #[error(transparent)]
    Region(#[from] RegionError),
    /// A load.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// The eigensolve.
    #[error(transparent)]
    Modal(#[from] ModalError),
    /// Per-node static data.
    #[error(transparent)]
    Features(#[from] FeatureError),
    /// Building or decoding an asset.
    #[error(transparent)]
    Asset(#[from] AssetError),
    /// A network file.
    #[error(transparent)]
    Net(#[from] NetFileError),
    /// A geometric-warp baseline.
    #[error(transparent)]
    Baseline(#[from] BaselineError),
    /// A dynamics correction the body cannot have.
    #[error(transparent)]
    Correction(#[from] CorrectionError),
    /// The runtime refused an asset.
    #[error("invalid asset: {0}")]
    RuntimeLoad(deepwarp_runtime::LoadError),
    /// The runtime refused a step.
    #[error("{context}: {source}")]
    RuntimeStep {
        /// Which step or input.
        context: String,
        /// The runtime's reason.
        source: deepwarp_runtime::StepError,
    },
    /// Reading or writing a file.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

impl EvalError {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Self::Io { path, source }
    }

    pub(crate) fn step(
        context: impl Into<String>,
    ) -> impl FnOnce(deepwarp_runtime::StepError) -> Self {
        let context = context.into();
        move |source| Self::RuntimeStep { context, source }
    }
}

/// Fails with [`EvalError::Invalid`] and a formatted message.
macro_rules! invalid {
    ($($t:tt)*) => {
        return Err($crate::error::EvalError::Invalid(format!($($t)*)))
    };
}
pub(crate) use invalid;
