//! The host's nonlinear solver (Newton + Wolfe; static with load stepping, backward Euler and
//! Newmark) on the same stiff and extreme cases as the runtime: k = 10⁹, ν = 0.49, loads 10×
//! the reference, zero load, dt = 1 s and 10⁻⁵ s. It must converge or fail cleanly, and never
//! produce a non-finite displacement.

use super::variants::Base;
use crate::body::fixed_dofs;
use crate::error::EvalError;
use crate::metrics::max_displacement;
use deepwarp_fem::load::{self, Load as HostLoad};
use deepwarp_fem::mesh::generate;
use deepwarp_fem::progress::Progress;
use deepwarp_fem::solver::{self, DynamicOptions, Integrator, NewtonOptions};
use serde::Serialize;
use std::time::Instant;

/// The host's nonlinear solve of one case.
struct HostCase {
    name: &'static str,
    k: Option<f64>,
    poisson: Option<f64>,
    load: f64,
    kind: HostKind,
}

enum HostKind {
    Static { load_steps: usize },
    Dynamic { dt: f64, integrator: Integrator },
}

/// One host case's outcome. Static cases carry `load_steps`; dynamic ones `dt`, `steps`,
/// `steps_done` and `iterations_per_step`. Fields are declared in alphabetical order, the
/// order the keys are written in.
#[derive(Debug, Clone, Serialize)]
pub struct HostCaseJson {
    /// Whether every solve converged.
    pub converged: bool,
    /// Whether a solve stopped at the round-off floor.
    pub converged_at_roundoff: bool,
    /// Tangent projections and shifts applied.
    pub definiteness_fixes: usize,
    /// Time step (dynamic only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Why a solve stopped, if it failed.
    pub failure: Option<String>,
    /// Newton iterations per time step (dynamic only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iterations_per_step: Option<f64>,
    /// Young's modulus.
    pub k: f64,
    /// `static`, `newmark` or `backward-euler`.
    pub kind: &'static str,
    /// Gravity magnitude along −y.
    pub load: f64,
    /// Load increments (static only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub load_steps: Option<usize>,
    /// The material law.
    pub material: &'static str,
    /// Largest |u| over the run.
    pub max_u: f64,
    /// The case.
    pub name: &'static str,
    /// Non-finite displacement values seen.
    pub nan_count: usize,
    /// Newton iterations, all solves together.
    pub newton_iterations: usize,
    /// Poisson's ratio.
    pub poisson: f64,
    /// Time steps asked for (dynamic only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
    /// Time steps done (dynamic only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steps_done: Option<usize>,
    /// Wall time of the case.
    pub wall_seconds: f64,
}

/// The host section of a stress report: skipped (with the reason) when the asset's metadata
/// names no mesh or material or the mesh is not there.
#[derive(Debug, Clone, Serialize)]
pub struct HostSection {
    /// Every host case (not skipped only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cases: Option<Vec<HostCaseJson>>,
    /// The material law (not skipped only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub material: Option<&'static str>,
    /// Which mesh was solved (not skipped only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    /// Rayleigh coefficients of the dynamic cases (not skipped only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rayleigh: Option<[f64; 2]>,
    /// Why the section was skipped.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skip_reason: Option<String>,
    /// Whether the section was skipped.
    pub skipped: bool,
}

impl HostSection {
    fn skipped(reason: String) -> Self {
        Self {
            cases: None,
            material: None,
            mesh: None,
            rayleigh: None,
            skip_reason: Some(reason),
            skipped: true,
        }
    }
}

/// Runs the host cases with `steps` time steps each on the asset's mesh, or on a generated
/// 6 × 1 × 1 beam (12 × 2 × 2 cells, clamped at x = 0) when the mesh has more than
/// `max_nodes` nodes.
pub(crate) fn host_section(
    base: &Base,
    steps: usize,
    max_nodes: usize,
    progress: &dyn Progress,
) -> Result<HostSection, EvalError> {
    let (Some(body), Some(material)) = (&base.prov.body, base.prov.material) else {
        return Ok(HostSection::skipped(
            "the asset's metadata names no mesh or material".into(),
        ));
    };
    if !body.mesh.is_file() {
        return Ok(HostSection::skipped(format!(
            "the asset's mesh {} is not available",
            body.mesh.display()
        )));
    }
    let mesh = deepwarp_fem::mesh::read(&body.mesh)?;
    let (mesh_note, fix) = if mesh.node_count() <= max_nodes {
        (
            format!(
                "the asset's mesh {} ({} nodes, {} tets)",
                body.mesh.display(),
                mesh.node_count(),
                mesh.tet_count()
            ),
            None,
        )
    } else {
        let small = generate::beam([6.0, 1.0, 1.0], [12, 2, 2]);
        let note = format!(
            "the asset's mesh has {} nodes (> --host-max-nodes {max_nodes}): a generated 6 x 1 x 1 beam, 12 x 2 x 2 cells ({} nodes), clamped at x = 0, instead",
            mesh.node_count(),
            small.node_count()
        );
        (note, Some(small))
    };
    let rayleigh = base.prov.rayleigh.unwrap_or([0.0, 0.0]);
    let frame = 1.0 / 30.0;
    let list = [
        HostCase {
            name: "static reference",
            k: None,
            poisson: None,
            load: 1.0,
            kind: HostKind::Static { load_steps: 1 },
        },
        HostCase {
            name: "static k=1e9",
            k: Some(1e9),
            poisson: None,
            load: 1.0,
            kind: HostKind::Static { load_steps: 1 },
        },
        HostCase {
            name: "static poisson 0.49",
            k: None,
            poisson: Some(0.49),
            load: 1.0,
            kind: HostKind::Static { load_steps: 1 },
        },
        HostCase {
            name: "static load 10x, 1 load step",
            k: None,
            poisson: None,
            load: 10.0,
            kind: HostKind::Static { load_steps: 1 },
        },
        HostCase {
            name: "static load 10x, 10 load steps",
            k: None,
            poisson: None,
            load: 10.0,
            kind: HostKind::Static { load_steps: 10 },
        },
        HostCase {
            name: "static zero load",
            k: None,
            poisson: None,
            load: 0.0,
            kind: HostKind::Static { load_steps: 1 },
        },
        HostCase {
            name: "newmark dt=1",
            k: None,
            poisson: None,
            load: 1.0,
            kind: HostKind::Dynamic {
                dt: 1.0,
                integrator: Integrator::Newmark,
            },
        },
        HostCase {
            name: "newmark dt=1e-5",
            k: None,
            poisson: None,
            load: 1.0,
            kind: HostKind::Dynamic {
                dt: 1e-5,
                integrator: Integrator::Newmark,
            },
        },
        HostCase {
            name: "backward euler dt=1",
            k: None,
            poisson: None,
            load: 1.0,
            kind: HostKind::Dynamic {
                dt: 1.0,
                integrator: Integrator::BackwardEuler,
            },
        },
        HostCase {
            name: "backward euler dt=1e-5",
            k: None,
            poisson: None,
            load: 1.0,
            kind: HostKind::Dynamic {
                dt: 1e-5,
                integrator: Integrator::BackwardEuler,
            },
        },
        HostCase {
            name: "newmark k=1e9 dt=1/30",
            k: Some(1e9),
            poisson: None,
            load: 1.0,
            kind: HostKind::Dynamic {
                dt: frame,
                integrator: Integrator::Newmark,
            },
        },
        HostCase {
            name: "newmark poisson 0.49 dt=1/30",
            k: None,
            poisson: Some(0.49),
            load: 1.0,
            kind: HostKind::Dynamic {
                dt: frame,
                integrator: Integrator::Newmark,
            },
        },
        HostCase {
            name: "newmark load 10x dt=1/30",
            k: None,
            poisson: None,
            load: 10.0,
            kind: HostKind::Dynamic {
                dt: frame,
                integrator: Integrator::Newmark,
            },
        },
    ];
    let mut rows = Vec::new();
    for c in &list {
        let started = Instant::now();
        progress.start(&format!("host: {}", c.name), None);
        let mut b = body.clone();
        if let Some(k) = c.k {
            b.young = k;
        }
        if let Some(nu) = c.poisson {
            b.poisson = nu;
        }
        let model = match &fix {
            None => b.build(material, true)?,
            Some(small) => {
                let law = deepwarp_fem::material::make(material, b.young, b.poisson)?;
                let fixed = fixed_dofs(small, &["x<=0.001".to_string()], None)?;
                deepwarp_fem::fem::Model::new(small.clone(), law, b.density, fixed)?
            }
        };
        let g = c.load * base.g_ref;
        let f_ext = load::assemble(
            &[HostLoad::Gravity([0.0, -g, 0.0])],
            model.mesh().nodes(),
            model.lumped_mass(),
        )?;
        let newton = |load_steps| NewtonOptions {
            load_steps,
            ..NewtonOptions::default()
        };
        let row = match c.kind {
            HostKind::Static { load_steps } => {
                let r = solver::solve_static(&model, &f_ext, &newton(load_steps), None);
                HostCaseJson {
                    converged: r.converged,
                    converged_at_roundoff: r.converged_at_roundoff,
                    definiteness_fixes: r.definiteness_fixes,
                    dt: None,
                    failure: r.failure.map(|f| format!("{f:?}")),
                    iterations_per_step: None,
                    k: b.young,
                    kind: "static",
                    load: g,
                    load_steps: Some(load_steps),
                    material: material.name(),
                    max_u: max_displacement(&r.u),
                    name: c.name,
                    nan_count: r.u.iter().filter(|x| !x.is_finite()).count(),
                    newton_iterations: r.newton_iterations,
                    poisson: b.poisson,
                    steps: None,
                    steps_done: None,
                    wall_seconds: 0.0,
                }
            }
            HostKind::Dynamic { dt, integrator } => {
                let opts = DynamicOptions {
                    dt,
                    steps,
                    integrator,
                    rayleigh,
                    newton: newton(1),
                };
                let constant = |_t: f64, f: &mut [f64]| f.copy_from_slice(&f_ext);
                let mut max_u = 0.0f64;
                let mut nan = 0usize;
                let mut on_step = |_n: usize, _t: f64, u: &[f64]| {
                    nan += u.iter().filter(|x| !x.is_finite()).count();
                    max_u = max_u.max(max_displacement(u));
                };
                let r = solver::simulate(&model, &constant, &opts, &mut on_step);
                HostCaseJson {
                    converged: r.converged,
                    converged_at_roundoff: r.converged_at_roundoff,
                    definiteness_fixes: r.definiteness_fixes,
                    dt: Some(dt),
                    failure: r.failure.map(|f| format!("{f:?}")),
                    iterations_per_step: Some(
                        r.newton_iterations as f64 / r.steps_done.max(1) as f64,
                    ),
                    k: b.young,
                    kind: match integrator {
                        Integrator::Newmark => "newmark",
                        Integrator::BackwardEuler => "backward-euler",
                    },
                    load: g,
                    load_steps: None,
                    material: material.name(),
                    max_u,
                    name: c.name,
                    nan_count: nan + r.u.iter().filter(|x| !x.is_finite()).count(),
                    newton_iterations: r.newton_iterations,
                    poisson: b.poisson,
                    steps: Some(steps),
                    steps_done: Some(r.steps_done),
                    wall_seconds: 0.0,
                }
            }
        };
        progress.finish();
        rows.push(HostCaseJson {
            wall_seconds: started.elapsed().as_secs_f64(),
            ..row
        });
    }
    Ok(HostSection {
        cases: Some(rows),
        material: Some(material.name()),
        mesh: Some(mesh_note),
        rayleigh: Some(rayleigh),
        skip_reason: None,
        skipped: false,
    })
}
