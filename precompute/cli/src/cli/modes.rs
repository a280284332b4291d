//! `deepwarp modes`: the lowest r generalized eigenpairs K φ = λ M φ of the linear body
//! (anchors removed, Φᵀ M Φ = I), with their quality measures.

use super::common::{BodyArgs, check_output, emit_json, per_node};
use super::progress::Bars;
use anyhow::{Result, bail};
use clap::Args;
use deepwarp_fem::material::MaterialKind;
use deepwarp_fem::mesh;
use deepwarp_fem::modal::{self, ModalOptions};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Args)]
pub struct ModesArgs {
    #[command(flatten)]
    pub body: BodyArgs,
    /// Number of modes r (lowest first).
    #[arg(long)]
    pub count: usize,
    /// Write the result as one JSON object.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the mode shapes as point fields `mode_1`, `mode_2`, … of one .vtu file.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(a: ModesArgs) -> Result<()> {
    let started = Instant::now();
    if a.count == 0 {
        bail!("--count must be at least 1");
    }
    for p in a.out.iter().chain(a.json.iter()) {
        check_output(p)?;
    }
    let model = a.body.build_with(MaterialKind::Linear, true)?;
    let modes =
        modal::compute_with_progress(&model, a.count, &ModalOptions::default(), &Bars::new())?;
    if let Some(p) = &a.out {
        let shapes: Vec<Vec<[f64; 3]>> = (0..modes.count())
            .map(|j| per_node(&modes.expand(j)))
            .collect();
        let names: Vec<String> = (1..=modes.count()).map(|j| format!("mode_{j}")).collect();
        let fields: Vec<(&str, &[[f64; 3]])> = names
            .iter()
            .zip(&shapes)
            .map(|(n, s)| (n.as_str(), s.as_slice()))
            .collect();
        mesh::vtu::write_fields(p, model.mesh(), &fields)?;
    }
    let out = ModesReport {
        nodes: model.mesh().node_count(),
        tets: model.mesh().tet_count(),
        free_dofs: model.free_dof_count(),
        count: modes.count(),
        frequencies_hz: modes.frequencies_hz(),
        eigenvalues: &modes.eigenvalues,
        max_residual: modes.max_residual(),
        orthonormality_error: modes.orthonormality_error(),
        solver: format!("{:?}", modes.info.solver),
        wall_seconds: started.elapsed().as_secs_f64(),
    };
    emit_json(a.json.as_deref(), &out)
}

/// What `deepwarp modes` reports (`--json`).
#[derive(Debug, Serialize)]
struct ModesReport<'a> {
    nodes: usize,
    tets: usize,
    free_dofs: usize,
    count: usize,
    frequencies_hz: Vec<f64>,
    eigenvalues: &'a [f64],
    max_residual: f64,
    orthonormality_error: f64,
    solver: String,
    wall_seconds: f64,
}
