//! The `drape` binary: argument parsing, a one-line summary per command, and
//! exit codes. Every piece of work happens in the library crates.

use std::path::Path;
use std::process::ExitCode;

use clap::error::ErrorKind;
use clap::{Parser, Subcommand};

mod bench;
mod competition;
mod demo;
mod episode;
mod estimate;
mod garment;
mod grasp;
mod output;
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
    /// Section V: where the second gripper takes the garment, from a stereo
    /// pair (runs the estimate first).
    Grasp(grasp::GraspArgs),
    /// The estimate and the grasp from an ICRA 2024 cloth competition
    /// observation folder, answered in its grasp_pose.json too.
    Competition(competition::Args),
    /// One closed-loop episode in the simulated cell: observe, estimate,
    /// grasp, act and verify until both shoulders are held.
    Episode(episode::Args),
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
        Command::Grasp(args) => grasp::run(args),
        Command::Competition(args) => competition::run(args),
        Command::Episode(args) => episode::run(args),
        Command::Scene(args) => scene::run(args),
    }
}

/// Creates the output folder of option `flag` before a long run, so that a
/// path that cannot be a folder is refused at once rather than at the end.
fn create_output_folder(flag: &str, dir: &Path) -> anyhow::Result<()> {
    if dir.exists() && !dir.is_dir() {
        anyhow::bail!("{flag} {}: is a file, not a folder", dir.display());
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| anyhow::anyhow!("{flag} {}: cannot create the folder: {e}", dir.display()))
}

/// A command-line error on one line: clap's first paragraph (the reason,
/// with the arguments it lists), without its usage and tips.
fn usage_error(error: &clap::Error) -> String {
    let text = error.to_string();
    let reason: Vec<&str> = text
        .lines()
        .map(str::trim)
        .take_while(|line| !line.is_empty())
        .collect();
    reason.join(" ").trim_start_matches("error: ").to_string()
}

/// An error on one line: the chain of causes, outermost first, leaving out
/// a cause the message before it already ends with (errors that print
/// their source).
fn error_line(error: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in error.chain().map(ToString::to_string) {
        if !line.ends_with(&cause) {
            if !line.is_empty() {
                line.push_str(": ");
            }
            line.push_str(&cause);
        }
    }
    if let Some(hint) = flag_hint(error) {
        line.push_str(&format!(" ({hint})"));
    }
    line
}

/// The option of this program that fixes a library's error, where one does:
/// the libraries say what is wrong, not which flag to type.
fn flag_hint(error: &anyhow::Error) -> Option<&'static str> {
    use drape_camera::CameraError;
    use drape_io::rig::RigFileError;
    error.chain().find_map(|cause| {
        if let Some(RigFileError::Implausible {
            source: CameraError::BaselineTooLong { .. },
            ..
        }) = cause.downcast_ref()
        {
            return Some("drape rig --t-unit mm");
        }
        match cause.downcast_ref() {
            Some(drape_estimate::EstimateError::SizeMismatch { .. }) => {
                Some("or no --prediction, to compute it")
            }
            _ => None,
        }
    })
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(error)
            if matches!(
                error.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) =>
        {
            // --help, --version, and the help of a bare `drape` or `drape rig`.
            error.exit()
        }
        Err(error) => {
            eprintln!("drape: error: {}", usage_error(&error));
            return ExitCode::from(2);
        }
    };
    match dispatch(cli.command) {
        Ok(summary) => {
            println!("{summary}");
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("drape: error: {}", error_line(&error));
            ExitCode::from(2)
        }
    }
}
