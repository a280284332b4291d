//! Caller-owned storage for one runtime asset, sized from its header: the memory the no_std
//! runtime borrows while it steps a scene (it allocates nothing itself).

use crate::error::EvalError;
use std::path::Path;

/// The arrays a [`deepwarp_runtime::Scene`] lives in, exactly as large as its asset needs.
#[derive(Debug)]
pub struct RuntimeStorage {
    /// f32 arrays (modes, state, per-node data, f32 weights).
    pub reals: Vec<f32>,
    /// u32 arrays (node ids, stencils).
    pub indices: Vec<u32>,
    /// Integer weights of an embedded i16 network (empty otherwise).
    pub i16s: Vec<i16>,
    /// Integer weights of an embedded i8 network (empty otherwise).
    pub i8s: Vec<i8>,
}

impl RuntimeStorage {
    /// Storage exactly as large as `bytes` needs.
    ///
    /// # Errors
    /// [`EvalError::RuntimeLoad`] when the header is not a valid asset's.
    pub fn for_bytes(bytes: &[u8]) -> Result<Self, EvalError> {
        let need = deepwarp_runtime::required_storage(bytes).map_err(EvalError::RuntimeLoad)?;
        Ok(Self {
            reals: vec![0.0; need.reals],
            indices: vec![0; need.indices],
            i16s: vec![0; need.i16s],
            i8s: vec![0; need.i8s],
        })
    }

    /// Reads an asset file and sizes its storage.
    ///
    /// # Errors
    /// [`EvalError::Io`] for an unreadable file; [`EvalError::Invalid`] naming the file when
    /// its header is not a valid asset's.
    pub fn read(path: &Path) -> Result<(Vec<u8>, Self), EvalError> {
        let bytes = std::fs::read(path).map_err(EvalError::io(path))?;
        let storage = Self::for_bytes(&bytes)
            .map_err(|e| EvalError::Invalid(format!("{}: {e}", path.display())))?;
        Ok((bytes, storage))
    }

    /// The runtime scene of `bytes` in this storage.
    ///
    /// # Errors
    /// [`EvalError::RuntimeLoad`] when the runtime refuses the asset.
    pub fn scene<'s>(&'s mut self, bytes: &[u8]) -> Result<deepwarp_runtime::Scene<'s>, EvalError> {
        deepwarp_runtime::Scene::load_with_net(
            bytes,
            &mut self.reals,
            &mut self.indices,
            &mut self.i16s,
            &mut self.i8s,
        )
        .map_err(EvalError::RuntimeLoad)
    }

    /// The storage's size in bytes.
    pub fn bytes(&self) -> usize {
        4 * (self.reals.len() + self.indices.len()) + 2 * self.i16s.len() + self.i8s.len()
    }
}
