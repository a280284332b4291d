//! One runtime instance for the tests: an owned model and one owned state, stepped through
//! `Model::step` exactly as an engine would (the instance owns what `Model<'_>` and
//! `State<'_>` borrow, so a test can keep it in a variable).
#![allow(dead_code)]

use deepwarp_runtime::net::{INPUTS, Net};
use deepwarp_runtime::{Load, LoadError, Model, OwnedModel, OwnedState, Prepared, StepError};

/// A model and one state of it.
#[derive(Debug)]
pub struct Sim {
    model: OwnedModel,
    state: OwnedState,
}

impl Sim {
    /// The instance of a valid asset, at rest.
    pub fn new(bytes: &[u8]) -> Self {
        Self::try_new(bytes).expect("valid asset")
    }

    /// The instance of `bytes`, or the runtime's refusal.
    pub fn try_new(bytes: &[u8]) -> Result<Self, LoadError> {
        let model = OwnedModel::from_bytes(bytes)?;
        let state = OwnedState::new(&model.model(), &model.prepared())?;
        Ok(Self { model, state })
    }

    /// The model, borrowed.
    pub fn model(&self) -> Model<'_> {
        self.model.model()
    }

    /// The model's prepared data, borrowed.
    pub fn prepared(&self) -> Prepared<'_> {
        self.model.prepared()
    }

    /// `Model::step`.
    pub fn step(&mut self, dt: f32, load: Load<'_>, out: &mut [f32]) -> Result<(), StepError> {
        self.model
            .model()
            .step(&mut self.state.state(&self.model.prepared()), dt, load, out)
    }

    /// `Model::step_linear`.
    pub fn step_linear(
        &mut self,
        dt: f32,
        load: Load<'_>,
        out: &mut [f32],
    ) -> Result<(), StepError> {
        self.model
            .model()
            .step_linear(&mut self.state.state(&self.model.prepared()), dt, load, out)
    }

    pub fn q(&self) -> &[f32] {
        self.state.q()
    }

    pub fn velocities(&self) -> &[f32] {
        self.state.velocities()
    }

    pub fn accelerations(&self) -> &[f32] {
        self.state.accelerations()
    }

    pub fn linear_displacements(&self) -> &[f32] {
        self.state.linear_displacements()
    }

    pub fn modal_energy(&mut self) -> f32 {
        let m = self.model.model();
        self.state
            .state(&self.model.prepared())
            .modal_energy(&m)
            .expect("own state")
    }

    pub fn set_state(&mut self, q: &[f32], v: &[f32], a: &[f32]) -> Result<(), StepError> {
        let m = self.model.model();
        self.state
            .state(&self.model.prepared())
            .set_state(&m, q, v, a)
    }

    pub fn reset(&mut self) {
        let m = self.model.model();
        self.state
            .state(&self.model.prepared())
            .reset(&m)
            .expect("own state");
    }

    pub fn node_rotation(&mut self, node: usize) -> Option<[[f32; 3]; 3]> {
        let m = self.model.model();
        m.node_rotation(&self.state.state(&self.model.prepared()), node)
    }

    pub fn correction_base(&mut self, output: usize) -> Option<[f32; 3]> {
        let m = self.model.model();
        m.correction_base(&self.state.state(&self.model.prepared()), output)
    }

    pub fn correction_features(&mut self, output: usize) -> Option<[f32; INPUTS]> {
        let m = self.model.model();
        m.correction_features(&self.state.state(&self.model.prepared()), output)
    }

    pub fn net(&self) -> Option<Net<'_>> {
        self.model.model().net().copied()
    }

    pub fn uses_warping(&self) -> bool {
        self.model.model().uses_warping()
    }

    pub fn has_net(&self) -> bool {
        self.model.model().has_net()
    }

    pub fn mode_count(&self) -> usize {
        self.model.model().mode_count()
    }

    pub fn stored_node_count(&self) -> usize {
        self.model.model().stored_node_count()
    }

    pub fn output_node_count(&self) -> usize {
        self.model.model().output_node_count()
    }

    pub fn eigenvalues(&self) -> &[f32] {
        self.model.model().eigenvalues()
    }

    pub fn damping(&self) -> &[f32] {
        self.model.model().damping()
    }

    pub fn mode_rows(&self) -> &[f32] {
        self.model.model().mode_rows()
    }

    pub fn masses(&self) -> &[f32] {
        self.model.model().masses()
    }

    pub fn rest_positions(&self) -> &[f32] {
        self.model.model().rest_positions()
    }

    pub fn node_ids(&self) -> &[u32] {
        self.model.model().node_ids()
    }

    pub fn output_nodes(&self) -> &[u32] {
        self.model.model().output_nodes()
    }

    pub fn uniform_projection(&self) -> &[f32] {
        self.model.model().uniform_projection()
    }
}
