//! The runtime's model of an asset on the host: its bytes copied once into aligned heap
//! memory (`OwnedModel`), and instances of it (`OwnedState`), for the evaluation drivers.

use crate::error::EvalError;
use deepwarp_runtime::{Model, OwnedModel, OwnedState};

/// The runtime model of `bytes`, validated by `Model::from_bytes`.
///
/// # Errors
/// [`EvalError::RuntimeLoad`] when the runtime refuses the asset.
pub fn model_of(bytes: &[u8]) -> Result<OwnedModel, EvalError> {
    OwnedModel::from_bytes(bytes).map_err(EvalError::RuntimeLoad)
}

/// A new instance of `model`, at rest.
///
/// # Errors
/// [`EvalError::RuntimeLoad`] (never in practice: the state is sized from the model).
pub fn instance(model: &Model<'_>) -> Result<OwnedState, EvalError> {
    OwnedState::new(model).map_err(EvalError::RuntimeLoad)
}
