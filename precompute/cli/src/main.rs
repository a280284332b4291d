//! `deepwarp`: the host precompute tool's command line.
//!
//! Every subcommand validates all of its input before it writes anything; on error it prints
//! one line naming the problem to stderr and exits non-zero, leaving no partial output.

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // `{:#}` joins the context chain with ": " on one line.
            let msg = format!("{e:#}").replace('\n', " ");
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}
