//! `drape bench PROTOCOL --out DIR`.

use std::path::PathBuf;

use anyhow::{Context, Result};

/// Arguments of `drape bench`.
#[derive(clap::Args)]
pub struct Args {
    /// The protocol: speed, hang, paper, grasp, episodes, verify or
    /// reproducibility.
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
    /// `paper` only: how the cell's garment is made, sheet or sewn (see
    /// `drape scene --build`; `reproducibility` measures both).
    #[arg(long)]
    build: Option<drape_world::Build>,
    /// `paper` only: lay the garment ruffled on the table before each hold,
    /// so that it hangs in other shapes than those the defaults were tuned
    /// on (a held-out run).
    #[arg(long)]
    ruffle: bool,
    /// `grasp`: the first N holds of each material (all 59 by default);
    /// `verify`: the first N of its 3 first holds; `reproducibility`: N
    /// holds of each kind (default 3); `episodes`: its older name of
    /// `--seeds`.
    #[arg(long, allow_negative_numbers = true)]
    holds: Option<usize>,
    /// `episodes` only: N seeds per material and set of first holds
    /// (default 50: 200 episodes).
    #[arg(long, allow_negative_numbers = true)]
    seeds: Option<usize>,
    /// `episodes` only: episodes run at once (default one per core; the
    /// figures are the same for any number).
    #[arg(long, allow_negative_numbers = true)]
    threads: Option<usize>,
    /// `episodes` only: the vision module's prediction model, spring (the
    /// paper's) or cloth (minutes to predict each material's garment, once:
    /// kept in the prediction cache).
    #[arg(long)]
    model: Option<drape_predict::PredictionModel>,
    /// `paper` and `episodes`: shapes tried at every hold (see `drape
    /// predict --shapes`).
    #[arg(long, allow_negative_numbers = true)]
    shapes: Option<usize>,
}

/// Runs the protocol and writes its files.
pub fn run(args: Args) -> Result<String> {
    use drape_bench::Protocol::{Episodes, Grasp, Paper, Reproducibility, Verify};
    // Each protocol-specific option and the protocols it belongs to.
    let specific: [(&str, bool, &[drape_bench::Protocol]); 9] = [
        ("--build", args.build.is_some(), &[Paper]),
        ("--scenes", args.scenes.is_some(), &[Paper]),
        ("--ceiling", args.ceiling, &[Paper]),
        ("--ruffle", args.ruffle, &[Paper]),
        (
            "--holds",
            args.holds.is_some(),
            &[Grasp, Episodes, Verify, Reproducibility],
        ),
        ("--seeds", args.seeds.is_some(), &[Episodes]),
        ("--threads", args.threads.is_some(), &[Episodes]),
        ("--model", args.model.is_some(), &[Episodes]),
        ("--shapes", args.shapes.is_some(), &[Paper, Episodes]),
    ];
    if let Some((flag, _, of)) =
        (specific.iter()).find(|(_, given, of)| *given && !of.contains(&args.protocol))
    {
        let names: Vec<&str> = of.iter().map(|p| p.name()).collect();
        anyhow::bail!(
            "{flag} is an option of `drape bench {}`, not of {}",
            names.join("` and `"),
            args.protocol.name()
        );
    }
    for (flag, value) in [
        ("--holds", args.holds),
        ("--seeds", args.seeds),
        ("--threads", args.threads),
    ] {
        if value == Some(0) {
            anyhow::bail!("{flag} 0: a benchmark of nothing; give at least 1");
        }
    }
    if args.holds.is_some() && args.seeds.is_some() {
        anyhow::bail!("--holds is the older name of --seeds: give one of them");
    }
    let predictor = drape_predict::Predictor::new(args.model.unwrap_or_default(), args.shapes)
        .context("--shapes")?;
    crate::create_output_folder("--out", &args.out)?;
    if let Some(scenes) = &args.scenes {
        crate::create_output_folder("--scenes", scenes)?;
    }
    let options = drape_bench::Options {
        scenes: args.scenes,
        ceiling: args.ceiling,
        build: args.build.unwrap_or_default(),
        ruffled: args.ruffle,
        holds: args.seeds.or(args.holds),
        threads: args.threads,
        predictor,
    };
    Ok(drape_bench::run(args.protocol, &args.out, &options)?)
}
