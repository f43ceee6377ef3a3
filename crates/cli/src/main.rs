//! The `drape` binary: argument parsing, a one-line summary per command, and
//! exit codes. Every piece of work happens in the library crates.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod bench;
mod demo;
mod estimate;
mod garment;
mod predict;
mod rig;
mod scene;

/// drape: the vision module of a two-arm clothes-handling robot.
#[derive(Parser)]
#[command(name = "drape", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The main job on built-in defaults: a pullover held near its hem in the
    /// simulated cell, its prediction set, the state estimate, a report.
    Demo(demo::Args),
    /// Write a garment file (style, sizes, material) with defaults filled in.
    Garment(garment::Args),
    /// Compute the prediction set of a garment and its figure.
    Predict(predict::Args),
    /// Run a benchmark protocol and write bench.json and report.md.
    Bench(bench::Args),
    /// Calibration tools: check, convert, triangulate, project.
    Rig(rig::Args),
    /// Section IV: which state a hanging garment is in, from a stereo pair.
    Estimate(estimate::Args),
    /// A world scene: the garment held, both camera images, rig, grip, truth.
    Scene(scene::Args),
}

/// Runs one command; `Ok` holds its one-line summary.
fn dispatch(command: Command) -> anyhow::Result<String> {
    match command {
        Command::Demo(args) => demo::run(args),
        Command::Garment(args) => garment::run(args),
        Command::Predict(args) => predict::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Rig(args) => rig::run(args),
        Command::Estimate(args) => estimate::run(args),
        Command::Scene(args) => scene::run(args),
    }
}

/// Parses and runs a command line as if typed, for commands that chain
/// others (the demo).
fn run_command_line(args: &[&str]) -> anyhow::Result<String> {
    let cli = Cli::try_parse_from(std::iter::once("drape").chain(args.iter().copied()))?;
    dispatch(cli.command)
}

fn main() -> ExitCode {
    match dispatch(Cli::parse().command) {
        Ok(summary) => {
            println!("{summary}");
            ExitCode::SUCCESS
        }
        Err(error) => {
            // One line: the chain of causes, outermost first.
            eprintln!("drape: error: {error:#}");
            ExitCode::from(2)
        }
    }
}
