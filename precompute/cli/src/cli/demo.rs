//! `deepwarp demo`: a first look in a few seconds. A slender cantilever, clamped at x = 0, under a
//! dead tip load with P L² / (E I) = 4 — far outside small-deflection theory — solved with the
//! linear and the Neo-Hookean law; a table on stdout and `.vtu` files for ParaView.

use super::common::{max_displacement, mean_displacement, per_node};
use anyhow::{Context, Result, bail};
use clap::Args;
use deepwarp_fem::fem::Model;
use deepwarp_fem::load::{self, Load};
use deepwarp_fem::material::{self, MaterialKind};
use deepwarp_fem::mesh::{self, generate};
use deepwarp_fem::region::Region;
use deepwarp_fem::solver::{self, NewtonOptions};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Folder for the .vtu files (created if missing).
    #[arg(long, default_value = "demo_output")]
    out: PathBuf,
    /// Load parameter α = P L² / (E I).
    #[arg(long, default_value_t = 4.0)]
    alpha: f64,
}

const LENGTH: f64 = 4.0;
const SIDE: f64 = 0.4;
const YOUNG: f64 = 1.0e6;
const POISSON: f64 = 0.3;
const DENSITY: f64 = 1000.0;

pub fn run(a: DemoArgs) -> Result<()> {
    if !(a.alpha.is_finite() && a.alpha > 0.0 && a.alpha <= 20.0) {
        bail!("--alpha must be in (0, 20], got {}", a.alpha);
    }
    let second_moment = SIDE.powi(4) / 12.0;
    let force = a.alpha * YOUNG * second_moment / (LENGTH * LENGTH);
    let mesh = generate::beam([LENGTH, SIDE, SIDE], [40, 4, 4]);
    println!(
        "cantilever {LENGTH} x {SIDE} x {SIDE} m, {} nodes, {} tets; k = {YOUNG:e} Pa, nu = {POISSON}",
        mesh.node_count(),
        mesh.tet_count()
    );
    println!(
        "clamped at x = 0, tip load P = {force:.1} N downwards (P L^2 / EI = {})",
        a.alpha
    );
    let clamp: Region = "x<=1e-9".parse()?;
    let tip: Region = format!("x>={}", LENGTH - 1e-9).parse()?;
    let tip_nodes = tip.select(mesh.nodes());
    let mut fixed = vec![false; 3 * mesh.node_count()];
    for i in clamp.select(mesh.nodes()) {
        fixed[3 * i..3 * i + 3].fill(true);
    }
    let load = Load::Nodes {
        region: tip,
        force: [0.0, -force, 0.0],
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("{}", a.out.display()))?;

    println!();
    println!(
        "{:<14} {:>12} {:>12} {:>10} {:>8} {:>10}",
        "material", "tip dx (m)", "tip dy (m)", "|dy|/L", "Newton", "time (ms)"
    );
    for kind in [MaterialKind::Linear, MaterialKind::NeoHookean] {
        let law = material::make(kind, YOUNG, POISSON)?;
        let model = Model::new(mesh.clone(), law, DENSITY, fixed.clone())?;
        let f = load::assemble(
            std::slice::from_ref(&load),
            mesh.nodes(),
            model.lumped_mass(),
        )?;
        let opts = NewtonOptions {
            load_steps: if kind == MaterialKind::Linear { 1 } else { 10 },
            ..NewtonOptions::default()
        };
        let t0 = Instant::now();
        let r = solver::solve_static(&model, &f, &opts, None);
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        if !r.converged {
            bail!("{kind}: Newton did not converge");
        }
        let d = mean_displacement(&r.u, &tip_nodes);
        println!(
            "{:<14} {:>12.4} {:>12.4} {:>10.4} {:>8} {:>10.1}",
            kind.name(),
            d[0],
            d[1],
            d[1].abs() / LENGTH,
            r.newton_iterations,
            ms
        );
        let path = a.out.join(format!("cantilever_{}.vtu", kind.name()));
        mesh::write(&path, model.mesh(), Some(&per_node(&r.u)))?;
        debug_assert!(max_displacement(&r.u).is_finite());
    }
    println!();
    println!(
        "The linear law ignores geometric nonlinearity: its tip moves straight down by P L^3 / 3EI."
    );
    println!(
        "Elastica (Bisshopp & Drucker 1945) for a continuum beam at P L^2 / EI = 4: |dy|/L = 0.6700, dx/L = -0.3289."
    );
    println!(
        "Wrote .vtu files to {}/ (open them in ParaView; point data 'displacement').",
        a.out.display()
    );
    Ok(())
}
