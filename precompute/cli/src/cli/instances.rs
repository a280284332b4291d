//! Many bodies of one asset for `deepwarp play --instances K`: one read-only `Model` shared by
//! K caller-owned `State`s, each under its own load, stepped one after the other every frame,
//! as an engine steps its bodies.
//!
//! Instance k (0-based) of K gets the given loads scaled by s_k = 1 − k / (2K): instance 0
//! the loads as given, the others evenly weaker down to just over half, so that no two bodies
//! follow the same trajectory and none is loaded beyond what was asked.

use anyhow::{Result, anyhow};
use deepwarp_runtime::{Load, Model, OwnedState, Prepared};

/// The load factor of instance `k` of `count`: 1 − k / (2 · count).
pub fn load_scale(k: usize, count: usize) -> f32 {
    1.0 - k as f32 / (2 * count.max(1)) as f32
}

/// K states of one model, borrowing one prepared model, with each one's load and output
/// buffer.
pub struct Instances {
    prepared: Vec<f32>,
    states: Vec<OwnedState>,
    gravity: Vec<[f32; 3]>,
    forces: Vec<Option<Vec<f32>>>,
    outputs: Vec<Vec<f32>>,
}

impl Instances {
    /// `count` instances of `model` at rest; instance k under `g` and `forces` (per stored
    /// node) scaled by [`load_scale`].
    pub fn new(
        model: &Model<'_>,
        count: usize,
        g: [f32; 3],
        forces: Option<&[f32]>,
    ) -> Result<Self> {
        let mut prepared = vec![0.0; model.prepared_len()];
        let view = Prepared::new(model, &mut prepared)?;
        let mut states = Vec::with_capacity(count);
        for _ in 0..count {
            states.push(OwnedState::new(model, &view)?);
        }
        let mut me = Self {
            prepared,
            states,
            gravity: Vec::with_capacity(count),
            forces: Vec::with_capacity(count),
            outputs: Vec::with_capacity(count),
        };
        for k in 0..count {
            let s = load_scale(k, count);
            me.gravity.push(g.map(|x| x * s));
            me.forces
                .push(forces.map(|f| f.iter().map(|x| x * s).collect()));
            me.outputs.push(vec![0.0; model.output_len()]);
        }
        Ok(me)
    }

    /// How many.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// One `Model::step` of every instance, in order.
    pub fn step_all(&mut self, model: &Model<'_>, dt: f32, step: usize) -> Result<()> {
        let prepared = Prepared::attach(model, &self.prepared)?;
        let all = self
            .states
            .iter_mut()
            .zip(&self.gravity)
            .zip(&self.forces)
            .zip(&mut self.outputs)
            .enumerate();
        for (k, (((state, &g), forces), out)) in all {
            let load = match forces {
                Some(f) => Load::uniform(g).with_forces(f),
                None => Load::uniform(g),
            };
            model
                .step(&mut state.state(&prepared), dt, load, out)
                .map_err(|e| anyhow!("step {step} of instance {k}: {e}"))?;
        }
        Ok(())
    }

    /// Instance `k`'s output after the last step.
    pub fn output(&self, k: usize) -> &[f32] {
        &self.outputs[k]
    }

    /// Every instance's output after the last step.
    pub fn outputs(&self) -> impl Iterator<Item = &[f32]> {
        self.outputs.iter().map(Vec::as_slice)
    }
}

#[cfg(test)]
mod tests {
    use super::load_scale;

    #[test]
    fn instance_zero_gets_the_load_as_given_and_the_rest_evenly_less() {
        assert_eq!(load_scale(0, 1), 1.0);
        assert_eq!(load_scale(0, 10), 1.0);
        assert_eq!(load_scale(5, 10), 0.75);
        assert!((load_scale(99, 100) - 0.505).abs() < 1e-6);
    }
}
