//! Argument definitions and dispatch. Flags and JSON fields named in the issues are contracts
//! other tests rely on: extend, never rename.

mod bench;
mod budget;
mod build;
mod common;
mod compare;
mod corrections;
mod demo;
mod eval;
mod instances;
mod mesh;
mod modes;
mod play;
mod progress;
mod quantize;
mod render;
mod solve;
mod stress;
mod train;
mod train_data;

use clap::{Parser, Subcommand};

/// Build a DeepWarp scene asset from a tetrahedral mesh and measure it: the nonlinear FEM
/// ground truth, the linear modes, the per-node correction network, the validated `.dwa` asset
/// the real-time runtime steps, and every method side by side against the truth.
///
/// A session: `mesh` makes a tetrahedral mesh (or bring your own); `build` writes the asset
/// (`--budget-us` picks the most accurate configuration whose step fits a time budget); `play`
/// and `bench` step and time it on the runtime; `train-data` and `train` make a network for a
/// new material; `eval --scene FILE.toml` runs a scene's trajectory with every method and
/// writes a report. Each subcommand has --help.
#[derive(Debug, Parser)]
#[command(name = "deepwarp", version)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Generate meshes and inspect mesh files.
    #[command(subcommand)]
    Mesh(mesh::MeshCommand),
    /// Static or dynamic FEM solve (linear or nonlinear material): the ground truth.
    Solve(Box<solve::SolveArgs>),
    /// Lowest linear eigenmodes K φ = λ M φ (anchors removed, mass-orthonormal).
    Modes(Box<modes::ModesArgs>),
    /// Build a scene asset (.dwa) for the no_std runtime: modes, damping, output nodes.
    Build(Box<build::BuildArgs>),
    /// Step an asset with the no_std runtime crate and report the trajectory.
    Play(Box<play::PlayArgs>),
    /// Time the runtime step against the full-space pre-factorized solve and the bandwidth bound.
    Bench(Box<bench::BenchArgs>),
    /// Registered linear/nonlinear training pairs (paper §3.2, §5) as .npy files.
    TrainData(Box<train_data::TrainDataArgs>),
    /// One quasi-static case, every method (truth, linear, DeepWarp, modal) side by side.
    Compare(Box<compare::CompareArgs>),
    /// A scene's trajectory with every method (truth, linear, modal, baselines, DeepWarp): error against run time.
    Eval(Box<eval::EvalArgs>),
    /// Train the per-material correction network on a train-data folder; write .dwn files.
    Train(Box<train::TrainArgs>),
    /// Quantize an f32 network file to i8 or i16, its levels fitted to the training data.
    Quantize(Box<quantize::QuantizeArgs>),
    /// Run the runtime on stiff and extreme cases (k up to 1e9, ν 0.49, dt 1 and 1e-5, huge and zero loads, 1e6 steps); with --host the nonlinear solver too.
    Stress(Box<stress::StressArgs>),
    /// Mesh a cantilever, solve it linear and Neo-Hookean under a large tip load, write .vtu.
    Demo(demo::DemoArgs),
}

/// Run one parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Mesh(c) => mesh::run(c),
        Command::Solve(a) => solve::run(*a),
        Command::Modes(a) => modes::run(*a),
        Command::Build(a) => build::run(*a),
        Command::Play(a) => play::run(*a),
        Command::Bench(a) => bench::run(*a),
        Command::Demo(a) => demo::run(a),
        Command::TrainData(a) => train_data::run(*a),
        Command::Train(a) => train::run(*a),
        Command::Quantize(a) => quantize::run(*a),
        Command::Compare(a) => compare::run(*a),
        Command::Eval(a) => eval::run(*a),
        Command::Stress(a) => stress::run(*a),
    }
}
