//! The runtime's model of an asset on the host: its bytes copied once into aligned heap
//! memory (`OwnedModel`), and instances of it ([`Instance`]: a state with the prepared
//! words it borrows), for the evaluation drivers.

use crate::error::EvalError;
use deepwarp_runtime::{Model, OwnedModel, OwnedState, Prepared, Real, State};

/// The runtime model of `bytes`, validated by `Model::from_bytes`.
///
/// # Errors
/// [`EvalError::RuntimeLoad`] when the runtime refuses the asset.
pub fn model_of(bytes: &[u8]) -> Result<OwnedModel, EvalError> {
    OwnedModel::from_bytes(bytes).map_err(EvalError::RuntimeLoad)
}

/// One instance of a model on the host: its state's words and the prepared words the state
/// borrows (one per instance here, since the drivers run one body each).
#[derive(Debug)]
pub struct Instance {
    prepared: Vec<Real>,
    state: OwnedState,
}

impl Instance {
    /// The state, as the last step left it, viewed for `model` (the instance's own model).
    ///
    /// # Errors
    /// [`EvalError::RuntimeLoad`] if `model` is not the model the instance was made for.
    pub fn state<'a>(&'a mut self, model: &Model<'_>) -> Result<State<'a>, EvalError> {
        let prepared = Prepared::attach(model, &self.prepared).map_err(EvalError::RuntimeLoad)?;
        let state = self.state.state(&prepared);
        Ok(state)
    }
}

/// A new instance of `model`, at rest.
///
/// # Errors
/// [`EvalError::RuntimeLoad`] (never in practice: the words are sized from the model).
pub fn instance(model: &Model<'_>) -> Result<Instance, EvalError> {
    let mut prepared = vec![0.0; model.prepared_len()];
    let view = Prepared::new(model, &mut prepared).map_err(EvalError::RuntimeLoad)?;
    let state = OwnedState::new(model, &view).map_err(EvalError::RuntimeLoad)?;
    Ok(Instance { prepared, state })
}
