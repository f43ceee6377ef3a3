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
}

/// Runs the protocol and writes its files.
pub fn run(args: Args) -> Result<String> {
    Ok(drape_bench::run(args.protocol, &args.out)?)
}
