//! `drape bench PROTOCOL --out DIR`.

use std::path::PathBuf;

use anyhow::Result;

/// Arguments of `drape bench`.
#[derive(clap::Args)]
pub struct Args {
    /// The protocol: speed, hang, paper, grasp or episodes.
    protocol: drape_bench::Protocol,
    /// Folder for bench.json and report.md.
    #[arg(long)]
    out: PathBuf,
    /// `paper` only: a folder of world scenes to read (`<material>/<hold>/`);
    /// scenes not there yet are simulated and saved there.
    #[arg(long)]
    scenes: Option<PathBuf>,
    /// `paper` only: also measure the estimator with the cloth's own shapes
    /// from twin garments (sizes off by ±3 %) as its predictions.
    #[arg(long)]
    ceiling: bool,
    /// `paper` only: lay the garment ruffled on the table before each hold,
    /// so that it hangs in other shapes than those the defaults were tuned
    /// on (a held-out run).
    #[arg(long)]
    ruffle: bool,
    /// `grasp`: the first N holds of each material (all 59 by default);
    /// `episodes`: N seeds per material and set of first holds (default 50).
    #[arg(long)]
    holds: Option<usize>,
    /// `episodes` only: the vision module's prediction model, spring (the
    /// paper's) or cloth (minutes to predict each material's garment, once:
    /// kept in the prediction cache).
    #[arg(long)]
    model: Option<drape_predict::PredictionModel>,
    /// `paper` and `episodes`: shapes tried at every hold (see `drape
    /// predict --shapes`).
    #[arg(long)]
    shapes: Option<usize>,
}

/// Runs the protocol and writes its files.
pub fn run(args: Args) -> Result<String> {
    let paper_only = [
        ("--scenes", args.scenes.is_some()),
        ("--ceiling", args.ceiling),
        ("--ruffle", args.ruffle),
    ];
    if let Some((flag, _)) = paper_only.iter().find(|(_, given)| *given)
        && args.protocol != drape_bench::Protocol::Paper
    {
        anyhow::bail!(
            "{flag} is an option of `drape bench paper`, not of {}",
            args.protocol.name()
        );
    }
    if args.holds.is_some()
        && !matches!(
            args.protocol,
            drape_bench::Protocol::Grasp | drape_bench::Protocol::Episodes
        )
    {
        anyhow::bail!(
            "--holds is an option of `drape bench grasp` and `episodes`, not of {}",
            args.protocol.name()
        );
    }
    if args.model.is_some() && args.protocol != drape_bench::Protocol::Episodes {
        anyhow::bail!(
            "--model is an option of `drape bench episodes`, not of {}",
            args.protocol.name()
        );
    }
    if args.shapes.is_some()
        && !matches!(
            args.protocol,
            drape_bench::Protocol::Paper | drape_bench::Protocol::Episodes
        )
    {
        anyhow::bail!(
            "--shapes is an option of `drape bench paper` and `episodes`, not of {}",
            args.protocol.name()
        );
    }
    let predictor = drape_predict::Predictor::new(args.model.unwrap_or_default(), args.shapes)
        .map_err(anyhow::Error::msg)?;
    crate::create_output_folder("--out", &args.out)?;
    if let Some(scenes) = &args.scenes {
        crate::create_output_folder("--scenes", scenes)?;
    }
    let options = drape_bench::Options {
        scenes: args.scenes,
        ceiling: args.ceiling,
        ruffled: args.ruffle,
        holds: args.holds,
        predictor,
    };
    Ok(drape_bench::run(args.protocol, &args.out, &options)?)
}
