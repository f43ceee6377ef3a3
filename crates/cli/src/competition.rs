//! `drape competition --observation DIR --garment G [--holding left|right]
//! [--out OUT] [--prediction P.json] [--model spring|cloth] [--shapes N]
//! [--jaw-depth M]`.
//!
//! Reads an ICRA 2024 cloth competition observation folder as the
//! competition gives it (`drape_io::cloth_competition::read_observation_dir`:
//! both images, the calibration, both arms' TCP poses and `depth_map.tiff`
//! when present, as the left view's depth), takes the holding arm's TCP as
//! the first gripper (`world_from_grip_of_tcp`), runs the estimate and the
//! grasp, and writes what `drape grasp` writes into OUT (default
//! `DIR/grasp`): `estimate.json`, `grasp.json`, the figures, and the
//! competition's `grasp_pose.json`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use drape_estimate::{EstimateParams, Estimator};
use drape_garment::GarmentModel;
use drape_io::cloth_competition::{Arm, read_observation_dir};
use serde_json::json;

use crate::estimate::{self, Estimated};

/// Which arm holds the garment.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum HoldingArg {
    /// The left arm (the competition's start: it lifts the cloth).
    Left,
    /// The right arm.
    Right,
}

/// Arguments of `drape competition`.
#[derive(clap::Args)]
pub struct Args {
    /// The observation folder: image_left.png, image_right.png,
    /// camera_intrinsics.json, camera_pose_in_world.json,
    /// right_camera_pose_in_left_camera.json,
    /// arm_left_tcp_pose_in_world.json, arm_right_tcp_pose_in_world.json,
    /// and depth_map.tiff (optional).
    #[arg(long)]
    observation: PathBuf,
    /// The garment file (drape.garment/1).
    #[arg(long)]
    garment: PathBuf,
    /// The arm the garment hangs from; its TCP pose is the first gripper's.
    #[arg(long, value_enum, default_value = "left")]
    holding: HoldingArg,
    /// Output folder [default: OBSERVATION/grasp].
    #[arg(long)]
    out: Option<PathBuf>,
    /// A prediction file (drape.prediction/1) to use instead of the cache.
    #[arg(long)]
    prediction: Option<PathBuf>,
    /// The prediction model, when no --prediction is given.
    #[command(flatten)]
    predictor: crate::predict::PredictorArgs,
    /// How far inside the cloth along the approach the grip origin lies,
    /// metres [default: 0.025].
    #[arg(long, allow_negative_numbers = true)]
    jaw_depth: Option<f64>,
}

/// Reads the folder, estimates, plans and writes.
pub fn run(args: Args) -> Result<String> {
    let params = crate::grasp::params(args.jaw_depth)?;
    let dir = &args.observation;
    if !dir.is_dir() {
        anyhow::bail!("--observation {}: not a folder", dir.display());
    }
    let out = args.out.clone().unwrap_or_else(|| dir.join("grasp"));
    crate::output::check_output_folder("--out", &out)?;
    let holding = match args.holding {
        HoldingArg::Left => Arm::Left,
        HoldingArg::Right => Arm::Right,
    };
    let observation = read_observation_dir(dir, holding)?;
    let spec = drape_io::garment::read_garment(&args.garment)?;
    let model = GarmentModel::build(&spec)
        .with_context(|| format!("{}: cannot build the garment", args.garment.display()))?;
    let predictor = args.predictor.predictor()?;
    let (set, source) = estimate::load_set(args.prediction.as_deref(), predictor, &spec)?;
    let set_states = set.states.len();
    let mut estimator =
        Estimator::new(set, model, EstimateParams::default()).context("estimate")?;
    let looks = vec![observation.look];
    let start = std::time::Instant::now();
    let result = estimator.estimate(&looks).context("estimate")?;
    let seconds = start.elapsed().as_secs_f64();
    let warnings = estimate::warnings(&estimator, &looks);
    for warning in &warnings {
        eprintln!("drape: warning: {warning}");
    }
    let file = |name: &str| dir.join(name).display().to_string();
    let record = json!({
        "observation": dir.display().to_string(),
        "left": file(drape_io::cloth_competition::IMAGE_LEFT_FILE),
        "right": file(drape_io::cloth_competition::IMAGE_RIGHT_FILE),
        "rig": dir.display().to_string(),
        "holding": holding.name(),
        "grip": file(holding.tcp_file()),
        "garment": args.garment.display().to_string(),
        "depth": {"left": looks[0].depth()[0].is_some(), "right": false},
        "depth_left": looks[0].depth()[0].as_ref().map(|_| file(drape_io::cloth_competition::DEPTH_MAP_FILE)),
        "prediction": source,
        "prediction_model": predictor.model.name(),
        "prediction_shapes": predictor.shapes,
        "prediction_states": set_states,
    });
    let estimated = Estimated {
        looks,
        estimator,
        result,
        out,
        warnings,
        record,
        source,
        seconds,
    };
    let summary = crate::grasp::plan_and_write(&estimated, &params)?;
    Ok(format!(
        "competition: {} arm holding; {}",
        holding.name(),
        summary.trim_start_matches("grasp: ")
    ))
}
