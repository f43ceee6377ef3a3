//! `drape predict --garment G.json --out DIR [--holds nodes|nodes+midpoints] [--model spring|cloth]
//! [--shapes N]`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use drape_garment::GarmentModel;
use drape_predict::cloth_model::CLOTH_MODEL_EDGE_M;
use drape_predict::{Holds, PredictionModel, Predictor, prediction_svg};

/// Arguments of `drape predict`.
#[derive(clap::Args)]
pub struct Args {
    /// The garment file.
    #[arg(long)]
    garment: PathBuf,
    /// Folder for prediction.json and prediction.svg.
    #[arg(long)]
    out: PathBuf,
    /// Which holds: nodes, or nodes+midpoints.
    #[arg(long, default_value = "nodes")]
    holds: Holds,
    #[command(flatten)]
    predictor: PredictorArgs,
}

/// The options of the commands that predict the hanging shapes.
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct PredictorArgs {
    /// The model that predicts the hanging shapes: spring (the paper's,
    /// milliseconds) or cloth (the cell's continuum cloth at a 5 cm mesh:
    /// about a minute for a pullover's nodes, three with its midpoints,
    /// then cached).
    #[arg(long, default_value = "spring")]
    pub model: PredictionModel,
    /// Shapes tried at every hold, 1 to 64: the spring model's lifts (the
    /// first straight up, the others perturbed; default 8), the cloth
    /// model's garments of slightly different sizes (default 8). Tries that
    /// come to the same shape are one state.
    #[arg(long, allow_negative_numbers = true)]
    pub shapes: Option<usize>,
}

impl PredictorArgs {
    /// The spring model with its default shapes.
    pub const DEFAULT: PredictorArgs = PredictorArgs {
        model: PredictionModel::Spring,
        shapes: None,
    };

    /// The predictor asked for, or why it cannot be.
    pub fn predictor(self) -> Result<Predictor> {
        Predictor::new(self.model, self.shapes).context("--shapes")
    }
}

/// Computes the prediction set, writes it and its figure.
pub fn run(args: Args) -> Result<String> {
    let predictor = args.predictor.predictor()?;
    let spec = drape_io::garment::read_garment(&args.garment)?;
    crate::output::check_output_folder("--out", &args.out)?;
    let start = std::time::Instant::now();
    if predictor.model == PredictionModel::Cloth {
        eprintln!(
            "drape: hanging the garment and its size variants in the cloth model at every hold (a few minutes)"
        );
    }
    let cloth = drape_world::hanging_shapes_at(CLOTH_MODEL_EDGE_M);
    let set = predictor.predict(&spec, args.holds, &cloth)?;
    // Refused before anything is written; some unconverged states are
    // written (each state's `converged` says which) and said.
    let warning = set.convergence()?;
    if let Some(warning) = &warning {
        eprintln!("drape: warning: {warning}");
    }
    let seconds = start.elapsed().as_secs_f64();
    let stage = crate::output::Staged::begin("--out", &args.out)?;
    drape_io::prediction::write_prediction(stage.path().join("prediction.json"), &set)?;
    let model = GarmentModel::build(&spec)?;
    let svg = stage.path().join("prediction.svg");
    std::fs::write(&svg, prediction_svg(&model, &set))
        .map_err(|e| anyhow::anyhow!("{}: {e}", svg.display()))?;
    stage.commit(crate::output::prediction_file)?;
    let json = args.out.join("prediction.json");
    let worst = set
        .states
        .iter()
        .map(|s| s.diagnostics.residual_relative)
        .fold(0.0, f64::max);
    let unconverged = set
        .states
        .iter()
        .filter(|s| !s.diagnostics.converged)
        .count();
    let mut holds = Vec::new();
    for state in &set.states {
        if !holds.contains(&state.held) {
            holds.push(state.held);
        }
    }
    Ok(format!(
        "predict: {} states ({} holds) of the {} in {:.1} ms, worst residual {worst:.1e} of a node's weight, {unconverged} unconverged (wrote {})",
        set.states.len(),
        holds.len(),
        spec.style,
        seconds * 1e3,
        json.display()
    ))
}
