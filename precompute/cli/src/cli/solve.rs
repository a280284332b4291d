//! `deepwarp solve`: static (load-stepped Newton) or dynamic (backward Euler / Newmark) FEM.

use super::common::{
    ModelArgs, check_output, json_text, max_displacement, mean_displacement, parse_list, per_node,
    write_json,
};
use super::progress::Bars;
use anyhow::{Result, bail};
use clap::{Args, ValueEnum};
use deepwarp_fem::load::{self, Load};
use deepwarp_fem::mesh;
use deepwarp_fem::progress::Progress;
use deepwarp_fem::region::Region;
use deepwarp_fem::solver::{self, DynamicOptions, Integrator, NewtonOptions};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// Time integrators for `--dynamic`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum IntegratorArg {
    /// Implicit backward Euler (first order, dissipative).
    BackwardEuler,
    /// Newmark average acceleration, β = ¼, γ = ½ (second order, energy-conserving).
    Newmark,
}

#[derive(Debug, Args)]
pub struct SolveArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Load: gravity:GX,GY,GZ or nodes:REGION:FX,FY,FZ. Repeatable; loads add up.
    #[arg(long, required = true, allow_hyphen_values = true)]
    pub load: Vec<String>,
    /// Static solve: apply the load in K equal increments, each Newton-solved.
    #[arg(long, default_value_t = 1)]
    pub load_steps: usize,
    /// Newton tolerance relative to the load scale (‖f_ext‖ over free DOFs).
    #[arg(long, default_value_t = 1e-8)]
    pub rel_tol: f64,
    /// Newton iterations allowed per load step or time step.
    #[arg(long, default_value_t = 50)]
    pub max_iterations: usize,
    /// Integrate in time instead of solving for the static equilibrium.
    #[arg(long)]
    pub dynamic: bool,
    /// Time step (s), with --dynamic.
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Number of time steps, with --dynamic.
    #[arg(long)]
    pub steps: Option<usize>,
    /// Time integrator, with --dynamic.
    #[arg(long, value_enum, default_value_t = IntegratorArg::Newmark)]
    pub integrator: IntegratorArg,
    /// Rayleigh damping C = A·M + B·K0, as "A,B", with --dynamic.
    #[arg(long, default_value = "0,0", allow_hyphen_values = true)]
    pub rayleigh: String,
    /// Region whose mean displacement is reported (and traced over time with --dynamic).
    #[arg(long)]
    pub probe: Option<String>,
    /// Write the final displacement as a .vtu file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the result as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn run(a: SolveArgs) -> Result<()> {
    let started = Instant::now();
    // Validate every flag before any work, so a bad one costs nothing and writes nothing.
    let loads: Vec<Load> = a.load.iter().map(|s| s.parse()).collect::<Result<_, _>>()?;
    let probe: Option<Region> = a.probe.as_deref().map(str::parse).transpose()?;
    if a.load_steps == 0 {
        bail!("--load-steps must be at least 1");
    }
    if !(a.rel_tol.is_finite() && a.rel_tol > 0.0) {
        bail!("--rel-tol must be positive, got {}", a.rel_tol);
    }
    let rayleigh = parse_list::<2>("--rayleigh", &a.rayleigh)?;
    if rayleigh.iter().any(|&c| c < 0.0) {
        bail!(
            "--rayleigh '{}': coefficients must be non-negative",
            a.rayleigh
        );
    }
    let dynamic = if a.dynamic {
        let Some(dt) = a.dt else {
            bail!("--dynamic needs --dt")
        };
        let Some(steps) = a.steps else {
            bail!("--dynamic needs --steps")
        };
        if !(dt.is_finite() && dt > 0.0) {
            bail!("--dt must be positive and finite, got {dt}");
        }
        if steps == 0 {
            bail!("--steps must be at least 1");
        }
        Some((dt, steps))
    } else {
        if a.dt.is_some() || a.steps.is_some() {
            bail!("--dt and --steps need --dynamic");
        }
        None
    };
    for p in a.out.iter().chain(a.json.iter()) {
        check_output(p)?;
    }

    let model = a.model.build(dynamic.is_none())?;
    let probe_nodes = match &probe {
        Some(r) => {
            let sel = r.select(model.mesh().nodes());
            if sel.is_empty() {
                bail!("--probe region '{r}' matches no node of the mesh");
            }
            Some(sel)
        }
        None => None,
    };
    let f_ext = load::assemble(&loads, model.mesh().nodes(), model.lumped_mass())?;
    let newton = NewtonOptions {
        rel_tol: a.rel_tol,
        max_iterations: a.max_iterations,
        load_steps: a.load_steps,
    };

    let mut trajectory: Vec<[f64; 4]> = Vec::new();
    // Progress on stderr: a bar over the time steps, a spinner for a static solve.
    let progress = Bars::new();
    progress.start(
        &format!(
            "{} {} solve",
            model.material().kind().name(),
            if dynamic.is_some() {
                "dynamic"
            } else {
                "static"
            }
        ),
        dynamic.map(|(_, steps)| steps as u64),
    );
    let (u, converged, iterations, extra) = match dynamic {
        None => {
            let r = solver::solve_static(&model, &f_ext, &newton, None);
            let extra = SolveDetails::Static {
                residual: r.residual,
                tolerance: r.tolerance,
                converged_at_roundoff: r.converged_at_roundoff,
                roundoff_floor: r.roundoff_floor,
                load_scale: r.load_scale,
                rel_tol: a.rel_tol,
                load_steps: a.load_steps,
            };
            (r.u, r.converged, r.newton_iterations, extra)
        }
        Some((dt, steps)) => {
            let opts = DynamicOptions {
                dt,
                steps,
                integrator: match a.integrator {
                    IntegratorArg::BackwardEuler => Integrator::BackwardEuler,
                    IntegratorArg::Newmark => Integrator::Newmark,
                },
                rayleigh,
                newton,
            };
            let constant = |_t: f64, f: &mut [f64]| f.copy_from_slice(&f_ext);
            let mut on_step = |_step: usize, t: f64, u: &[f64]| {
                progress.advance(1);
                if let Some(nodes) = &probe_nodes {
                    let m = mean_displacement(u, nodes);
                    trajectory.push([t, m[0], m[1], m[2]]);
                }
            };
            let r = solver::simulate(&model, &constant, &opts, &mut on_step);
            let extra = SolveDetails::Dynamic {
                dt,
                steps,
                steps_done: r.steps_done,
                integrator: match a.integrator {
                    IntegratorArg::BackwardEuler => "backward-euler",
                    IntegratorArg::Newmark => "newmark",
                },
                rayleigh,
                rel_tol: a.rel_tol,
                max_residual_ratio: r.max_residual_ratio,
                roundoff_steps: r.roundoff_steps,
            };
            (r.u, r.converged, r.newton_iterations, extra)
        }
    };

    progress.finish();
    let probe_displacement = probe_nodes.as_ref().map(|n| mean_displacement(&u, n));
    let out = SolveReport {
        nodes: model.mesh().node_count(),
        tets: model.mesh().tet_count(),
        material: model.material().kind().name(),
        converged,
        newton_iterations: iterations,
        max_displacement: max_displacement(&u),
        probe_displacement,
        wall_seconds: started.elapsed().as_secs_f64(),
        probe_trajectory: dynamic.is_some().then_some(trajectory),
        details: extra,
    };
    // A failed solve still gets its JSON (it says "converged": false: that is the report) but
    // no .vtu of an unconverged state. The .vtu goes first so a failure writing it leaves
    // nothing behind.
    if converged && let Some(p) = &a.out {
        mesh::write(p, model.mesh(), Some(&per_node(&u)))?;
    }
    if let Some(p) = &a.json {
        write_json(p, &out)?;
    }
    if !converged {
        bail!(
            "Newton did not converge ({iterations} iterations; see --load-steps, --max-iterations)"
        );
    }
    if a.json.is_none() {
        println!("{}", json_text(&out)?);
    }
    Ok(())
}

/// What `deepwarp solve` reports (`--json`): the common fields and those of the solve kind.
#[derive(Debug, Serialize)]
struct SolveReport {
    nodes: usize,
    tets: usize,
    material: &'static str,
    converged: bool,
    newton_iterations: usize,
    max_displacement: f64,
    probe_displacement: Option<[f64; 3]>,
    wall_seconds: f64,
    /// Dynamic solves only: `[t, mean u_x, u_y, u_z]` over the probe per step.
    #[serde(skip_serializing_if = "Option::is_none")]
    probe_trajectory: Option<Vec<[f64; 4]>>,
    #[serde(flatten)]
    details: SolveDetails,
}

/// The fields only one kind of solve reports.
#[derive(Debug, Serialize)]
#[serde(untagged)]
enum SolveDetails {
    Static {
        residual: f64,
        tolerance: f64,
        converged_at_roundoff: bool,
        roundoff_floor: f64,
        load_scale: f64,
        rel_tol: f64,
        load_steps: usize,
    },
    Dynamic {
        dt: f64,
        steps: usize,
        steps_done: usize,
        integrator: &'static str,
        rayleigh: [f64; 2],
        rel_tol: f64,
        max_residual_ratio: f64,
        roundoff_steps: usize,
    },
}
