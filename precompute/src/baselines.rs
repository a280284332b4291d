//! TEMPORARY placeholder so `eval` compiles before the baselines branch lands (not for main).
use crate::features::StaticNodeData;
use crate::fem::Model;

pub fn modal_warping(_data: &StaticNodeData, u_lin: &[f64], out: &mut [f64]) {
    out.copy_from_slice(u_lin);
}

#[derive(Debug)]
pub struct RotationStrain;

impl RotationStrain {
    pub fn new(_model: &Model, _anchored: &[bool]) -> anyhow::Result<Self> {
        Ok(Self)
    }
    pub fn apply(&mut self, u_lin: &[f64], out: &mut [f64]) {
        out.copy_from_slice(u_lin);
    }
}
