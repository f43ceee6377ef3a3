//! `drape bench PROTOCOL --out DIR`.

use std::path::PathBuf;

use anyhow::Result;

/// Arguments of `drape bench`.
#[derive(clap::Args)]
pub struct Args {
    /// The protocol: speed.
    protocol: drape_bench::Protocol,
    /// Folder for bench.json and report.md.
    #[arg(long)]
    out: PathBuf,
    /// `paper` only: a folder of world scenes to read (`<material>/<hold>/`);
    /// scenes not there yet are simulated and saved there.
    #[arg(long)]
    scenes: Option<PathBuf>,
}

/// Runs the protocol and writes its files.
pub fn run(args: Args) -> Result<String> {
    if args.scenes.is_some() && args.protocol != drape_bench::Protocol::Paper {
        anyhow::bail!(
            "--scenes is an option of `drape bench paper`, not of {}",
            args.protocol.name()
        );
    }
    let options = drape_bench::Options {
        scenes: args.scenes,
    };
    Ok(drape_bench::run(args.protocol, &args.out, &options)?)
}
