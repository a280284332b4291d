//! What every method of an evaluation shares: the scene's linear and nonlinear models, the
//! per-node static data, the output and probe nodes, and the load of every step.

use crate::body::Body;
use crate::error::{EvalError, invalid};
use crate::metrics::diagonal;
use crate::scene::{LoadKind, Scene, SceneOutput};
use deepwarp_fem::fem::Model;
use deepwarp_fem::load::Load;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::mesh::quality;
use deepwarp_learn::features::{FieldShape, StaticNodeData};
use deepwarp_learn::traindata::fields::unit_force;

/// A circular field: unit axis, a point on the axis, magnitude.
pub(crate) type CircularField = ([f64; 3], [f64; 3], f64);

/// The scene, its models, the outputs and the per-step loads.
pub(crate) struct Setup {
    pub scene: Scene,
    pub steps: usize,
    pub lin: Model,
    pub truth_model: Model,
    pub data: StaticNodeData,
    pub outputs: Vec<usize>,
    pub probe: Vec<usize>,
    pub diagonal: f64,
    /// Full nodal force vector (3N) at the end of each step.
    pub forces: Vec<Vec<f64>>,
    /// The `nodes` loads' part of the nodal force at the end of each step (empty without any).
    pub node_forces: Vec<Vec<f64>>,
    /// The uniform (gravity) part of the load at the end of each step.
    pub gravity: Vec<[f64; 3]>,
    /// The circular field at the end of each step.
    pub circular: Vec<Option<CircularField>>,
    /// Whether any load is a `nodes` load (the runtime then takes per-node forces).
    pub has_node_loads: bool,
}

impl Setup {
    /// The output nodes' values of a full-length (3N) vector.
    pub fn gather(&self, full: &[f64], out: &mut [f64]) {
        for (o, &i) in out.chunks_exact_mut(3).zip(&self.outputs) {
            o.copy_from_slice(&full[3 * i..3 * i + 3]);
        }
    }

    /// Builds everything from a scene, evaluating its first `steps` steps (all when `None`).
    pub fn new(scene: Scene, steps: Option<usize>) -> Result<Self, EvalError> {
        let steps = match steps {
            Some(0) => invalid!("--steps must be at least 1"),
            Some(n) => n.min(scene.steps),
            None => scene.steps,
        };
        if scene.material == MaterialKind::Linear && scene.net.is_some() {
            invalid!(
                "{}: material = \"linear\" with a net: the network corrects toward a nonlinear law",
                scene.path.display()
            );
        }
        let body = Body::of_scene(&scene);
        let lin = body
            .build(MaterialKind::Linear, true)
            .map_err(|e| EvalError::Invalid(format!("{}: {e}", scene.path.display())))?;
        let truth_model = body.build(scene.material, true)?;
        let data = StaticNodeData::from_fixed_dofs(lin.mesh(), lin.fixed_dofs())?;
        let outputs: Vec<usize> = match scene.output {
            SceneOutput::All => (0..lin.mesh().node_count()).collect(),
            SceneOutput::Surface => quality::boundary_nodes(lin.mesh()),
        };
        let nodes = lin.mesh().nodes();
        let probe: Vec<usize> = outputs
            .iter()
            .enumerate()
            .filter(|&(_, &i)| scene.probe.contains(nodes[i]))
            .map(|(k, _)| k)
            .collect();
        if probe.is_empty() {
            invalid!(
                "{}: probe '{}' matches no output node",
                scene.path.display(),
                scene.probe_text
            );
        }
        let diagonal = diagonal(lin.mesh().bbox());
        let has_node_loads = scene.loads.iter().any(|l| l.kind == LoadKind::Nodes);
        let circular_load = scene.loads.iter().find(|l| l.kind == LoadKind::Circular);
        if circular_load.is_some() && scene.output != SceneOutput::All {
            invalid!(
                "{}: a circular load needs output = \"all\" (the runtime applies it to stored nodes)",
                scene.path.display()
            );
        }
        let centroid = data.anchor_centroid_mesh();
        // The circular field's unit nodal force (its axis and point do not change over time).
        let circular_unit = circular_load
            .and_then(|l| l.circular_at(0.0, centroid))
            .map(|(axis, point, _)| unit_force(&lin, &FieldShape::Circular { point, axis }));
        let mut forces = Vec::with_capacity(steps);
        let mut node_forces = Vec::with_capacity(steps);
        let mut gravity = Vec::with_capacity(steps);
        let mut circular = Vec::with_capacity(steps);
        for n in 0..steps {
            let t = (n + 1) as f64 * scene.dt;
            let mut f = vec![0.0; lin.dof_count()];
            let mut g = [0.0; 3];
            for l in scene.loads.iter().filter(|l| l.kind == LoadKind::Nodes) {
                if let Some(load) = l.at(t) {
                    load.add_to(nodes, lin.lumped_mass(), 1.0, &mut f)
                        .map_err(|e| {
                            EvalError::Invalid(format!("{}: {e}", scene.path.display()))
                        })?;
                }
            }
            if has_node_loads {
                node_forces.push(f.clone());
            }
            for l in scene.loads.iter().filter(|l| l.kind == LoadKind::Gravity) {
                let v = l.vector_at(t);
                for k in 0..3 {
                    g[k] += v[k];
                }
            }
            Load::Gravity(g).add_to(nodes, lin.lumped_mass(), 1.0, &mut f)?;
            let c = circular_load.and_then(|l| l.circular_at(t, centroid));
            if let (Some((_, _, magnitude)), Some(unit)) = (c, &circular_unit) {
                for (fi, ui) in f.iter_mut().zip(unit) {
                    *fi += magnitude * ui;
                }
            }
            forces.push(f);
            gravity.push(g);
            circular.push(c);
        }
        Ok(Setup {
            scene,
            steps,
            lin,
            truth_model,
            data,
            outputs,
            probe,
            diagonal,
            forces,
            node_forces,
            gravity,
            circular,
            has_node_loads,
        })
    }
}
