//! `drape estimate --scene DIR | --left L --right R --rig RIG --grip GRIP
//! --garment G [--out OUT] [--mask-left M] [--mask-right M]
//! [--depth-left D] [--depth-right D] [--procedure paper|extended]
//! [--prediction P.json] [--look DIR ...] [--single-look]`.
//!
//! Depth maps are read and checked (size, type, units) and recorded in
//! `estimate.json`'s `inputs.depth`. The estimate is the same with or
//! without them; `drape grasp` registers the decided shape to them.
//!
//! Writes `estimate.json` (`drape.estimate/1`), `overlay_left.png`,
//! `overlay_right.png` (the paper's Fig. 5) and `candidates_left.png`,
//! `candidates_right.png` (the top candidates with their R) in OUT, and the
//! same for each further look (`look2_overlay_left.png`, ...).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use drape_estimate::overlay;
use drape_estimate::{
    EstimateError, EstimateParams, Estimator, NextPoint, NextTarget, Observation, Procedure,
};
use drape_garment::GarmentModel;
use drape_io::image::{read_mask, read_rgb_image, write_png};
use drape_io::prediction_cache::{cache_dir_from_env, cache_path, load_prediction};
use drape_io::rig::{RigReadOptions, read_rig};
use drape_predict::PredictionModel;
use drape_predict::cloth_model::CLOTH_MODEL_EDGE_M;
use serde_json::json;

/// How many candidates the contact sheets show.
pub const CONTACT_SHEET_CANDIDATES: usize = 6;

/// Which Section IV procedure to run.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum ProcedureArg {
    /// The paper's: node states only, the two views must agree.
    Paper,
    /// Beyond the paper: states between nodes, depth mirrors, the stereo
    /// depth of the silhouette's edges, further looks, and ranking by the
    /// probability of the hold over every view.
    Extended,
}

/// Arguments of `drape estimate`.
#[derive(clap::Args)]
pub struct Args {
    /// A scene folder (from `drape scene`) holding left.png, right.png,
    /// rig.json, grip.json and garment.json; the explicit options below
    /// override single files of it.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// The left image (PNG or JPEG).
    #[arg(long)]
    left: Option<PathBuf>,
    /// The right image (PNG or JPEG).
    #[arg(long)]
    right: Option<PathBuf>,
    /// The stereo rig, in any format `drape rig check` reads; a file without
    /// an image size takes the left image's.
    #[arg(long)]
    rig: Option<String>,
    /// The first gripper's pose, world_from_grip (drape.pose/1 or 4x4).
    #[arg(long)]
    grip: Option<PathBuf>,
    /// The garment file (drape.garment/1).
    #[arg(long)]
    garment: Option<PathBuf>,
    /// Output folder [default: SCENE/estimate, or ./estimate].
    #[arg(long)]
    out: Option<PathBuf>,
    /// A garment mask for the left view (PNG; non-zero = garment), replacing
    /// the colour region.
    #[arg(long)]
    mask_left: Option<PathBuf>,
    /// A garment mask for the right view.
    #[arg(long)]
    mask_right: Option<PathBuf>,
    /// The left camera's depth map, aligned with the left image: a 16-bit
    /// PNG in millimetres (0 = no reading) or a 32-bit float TIFF in metres
    /// (NaN or 0 = none) [default: the scene's depth_left.png or .tiff, if
    /// any]. Checked and recorded; no stage uses depth yet.
    #[arg(long)]
    depth_left: Option<PathBuf>,
    /// The right camera's depth map, as --depth-left.
    #[arg(long)]
    depth_right: Option<PathBuf>,
    /// The procedure.
    #[arg(long, value_enum, default_value = "extended")]
    procedure: ProcedureArg,
    /// A prediction file (drape.prediction/1) to use instead of the cache
    /// ($DRAPE_CACHE, $XDG_CACHE_HOME/drape or ~/.cache/drape).
    #[arg(long)]
    prediction: Option<PathBuf>,
    /// The prediction model, when no --prediction is given.
    #[command(flatten)]
    predictor: crate::predict::PredictorArgs,
    /// A further look at the same hold, after the first gripper turned the
    /// garment: a folder of left.png, right.png, rig.json and grip.json
    /// (`drape scene --turn` writes them). Repeatable. The extended
    /// procedure weighs every look; the decision and its next points are
    /// the first look's. It helps the cloth model; the spring model hangs
    /// too flat in depth to be seen from aside (README). [default: the
    /// scene's look_2, look_3, … folders]
    #[arg(long)]
    look: Vec<PathBuf>,
    /// Use the first look only, even when the scene folder has more.
    #[arg(long, conflicts_with = "look")]
    single_look: bool,
}

/// The input files, with the scene's defaults filled in.
struct Inputs {
    left: PathBuf,
    right: PathBuf,
    rig: String,
    grip: PathBuf,
    garment: PathBuf,
    /// Each camera's depth map, when one is given or the scene has one.
    depth: [Option<PathBuf>; 2],
    out: PathBuf,
}

impl Inputs {
    /// The inputs of `args`; the output folder defaults to `SCENE/<stage>`,
    /// or `./<stage>`.
    fn resolve(args: &Args, stage: &str) -> Result<Inputs> {
        let scene = args.scene.as_deref();
        if let Some(dir) = scene
            && !dir.is_dir()
        {
            bail!("--scene {}: not a folder", dir.display());
        }
        if scene.is_none() {
            let missing: Vec<&str> = [
                ("--left", args.left.is_none()),
                ("--right", args.right.is_none()),
                ("--rig", args.rig.is_none()),
                ("--grip", args.grip.is_none()),
                ("--garment", args.garment.is_none()),
            ]
            .into_iter()
            .filter_map(|(flag, absent)| absent.then_some(flag))
            .collect();
            if !missing.is_empty() {
                bail!(
                    "give --scene DIR, or every one of --left --right --rig --grip --garment (missing {})",
                    missing.join(" ")
                );
            }
        }
        let pick = |given: &Option<PathBuf>, name: &str| -> PathBuf {
            match (given, scene) {
                (Some(path), _) => path.clone(),
                (None, dir) => dir.unwrap_or(Path::new(".")).join(name),
            }
        };
        let rig = match &args.rig {
            Some(spec) => spec.clone(),
            None => pick(&None, "rig.json").display().to_string(),
        };
        Ok(Inputs {
            left: pick(&args.left, "left.png"),
            right: pick(&args.right, "right.png"),
            rig,
            grip: pick(&args.grip, "grip.json"),
            garment: pick(&args.garment, "garment.json"),
            depth: [(&args.depth_left, "left"), (&args.depth_right, "right")].map(
                |(given, side)| {
                    given
                        .clone()
                        .or_else(|| scene.and_then(|dir| drape_io::look::depth_file(dir, side)))
                },
            ),
            out: args.out.clone().unwrap_or_else(|| match scene {
                Some(dir) => dir.join(stage),
                None => PathBuf::from(stage),
            }),
        })
    }
}

/// A path as `estimate.json` records it among its inputs.
fn name(path: &Path) -> String {
    path.display().to_string()
}

/// An estimate made, with what it was made from.
pub struct Estimated {
    /// The looks, the first first.
    pub looks: Vec<Observation>,
    /// The estimator, with its set and model.
    pub estimator: Estimator,
    /// The estimate.
    pub result: drape_estimate::StateEstimate,
    /// The output folder (checked, not created: [`crate::output::Staged`]
    /// writes it).
    pub out: PathBuf,
    /// What was doubtful about the inputs, each a sentence (printed, and
    /// written in `estimate.json`).
    pub warnings: Vec<String>,
    /// What it was made from, for the output files' `inputs`.
    pub record: serde_json::Value,
    /// Where the prediction set came from.
    pub source: String,
    /// Seconds the estimate took.
    pub seconds: f64,
}

/// The first look (its images, masks, rig and grip) and the further
/// looks of `args`, and the further looks' folders.
fn read_looks(args: &Args, inputs: &Inputs) -> Result<(Vec<Observation>, Vec<PathBuf>)> {
    let images = [
        read_rgb_image(&inputs.left)?,
        read_rgb_image(&inputs.right)?,
    ];
    let masks = [&args.mask_left, &args.mask_right].map(|m| m.as_deref().map(read_mask));
    let [mask_left, mask_right] = masks;
    let masks = [mask_left.transpose()?, mask_right.transpose()?];
    let options = RigReadOptions {
        image_size: Some((images[0].width(), images[0].height())),
        ..RigReadOptions::default()
    };
    let rig = read_rig(&inputs.rig, &options)?.rig;
    // The paper's procedure reads the first look only.
    let one_look = args.single_look || matches!(args.procedure, ProcedureArg::Paper);
    let look_dirs = match (one_look, &args.scene) {
        (true, _) => Vec::new(),
        (false, _) if !args.look.is_empty() => args.look.clone(),
        (false, Some(scene)) => drape_io::look::further_look_dirs(scene),
        (false, None) => Vec::new(),
    };
    let further = look_dirs
        .iter()
        .enumerate()
        .map(|(k, dir)| {
            drape_io::look::read_look(dir)
                .with_context(|| format!("look {} ({})", k + 2, dir.display()))
        })
        .collect::<Result<Vec<_>>>()?;
    let world_from_grip = drape_io::pose::read_pose(&inputs.grip)?;
    let depth = [0, 1].map(|k| {
        let size = images[k].dimensions();
        inputs.depth[k]
            .as_deref()
            .map(|p| drape_io::depth::read_depth(p, size))
            .transpose()
    });
    let [depth_left, depth_right] = depth;
    let depth = [depth_left?, depth_right?];
    let first = Observation::new(images, rig, world_from_grip)
        .and_then(|look| look.with_masks(masks))
        .and_then(|look| look.with_depth(depth))?;
    Ok((std::iter::once(first).chain(further).collect(), look_dirs))
}

/// The prediction set of `spec`: the file given, or the cache's
/// (computed by `predictor` when missing).
pub fn load_set(
    explicit: Option<&Path>,
    predictor: drape_predict::Predictor,
    spec: &drape_garment::GarmentSpec,
) -> Result<(drape_predict::PredictionSet, String)> {
    let cache_dir = cache_dir_from_env(|k| std::env::var(k).ok());
    let cached = cache_dir
        .as_deref()
        .is_some_and(|dir| cache_path(dir, spec, predictor).exists());
    if predictor.model == PredictionModel::Cloth && explicit.is_none() && !cached {
        // Minutes of silence would look like a hang.
        eprintln!(
            "drape: computing the cloth model's prediction set for this garment (a few minutes, once)"
        );
    }
    let (set, source) = load_prediction(
        spec,
        predictor,
        explicit,
        cache_dir.as_deref(),
        &drape_world::hanging_shapes_at(CLOTH_MODEL_EDGE_M),
    )?;
    Ok((set, source.to_string()))
}

/// Reads the inputs of `args` and runs Section IV on them; `stage` names
/// the default output folder.
pub fn estimate(args: &Args, stage: &str) -> Result<Estimated> {
    let inputs = Inputs::resolve(args, stage)?;
    crate::output::check_output_folder("--out", &inputs.out)?;
    let (looks, look_dirs) = read_looks(args, &inputs)?;
    let spec = drape_io::garment::read_garment(&inputs.garment)?;
    let model = GarmentModel::build(&spec)
        .with_context(|| format!("{}: cannot build the garment", inputs.garment.display()))?;
    let predictor = args.predictor.predictor()?;
    let (set, source) = load_set(args.prediction.as_deref(), predictor, &spec)?;

    let params = EstimateParams {
        procedure: match args.procedure {
            ProcedureArg::Paper => Procedure::Paper,
            ProcedureArg::Extended => Procedure::Extended,
        },
        ..EstimateParams::default()
    };
    let set_states = set.states.len();
    let mut estimator = Estimator::new(set, model, params).context("estimate")?;
    let start = std::time::Instant::now();
    let result = estimator.estimate(&looks).map_err(|e| {
        // A further look's trouble names its folder too.
        let folder = match &e {
            EstimateError::InLook { look, .. } => look_dirs.get(look - 2),
            _ => None,
        };
        match folder {
            Some(dir) => anyhow::anyhow!("estimate: {e} ({})", dir.display()),
            None => anyhow::Error::new(e).context("estimate"),
        }
    })?;
    let seconds = start.elapsed().as_secs_f64();
    let warnings = warnings(&estimator, &looks);
    for warning in &warnings {
        eprintln!("drape: warning: {warning}");
    }
    let record = json!({
        "left": name(&inputs.left),
        "right": name(&inputs.right),
        "rig": inputs.rig,
        "grip": name(&inputs.grip),
        "garment": name(&inputs.garment),
        "mask_left": args.mask_left.as_deref().map(name),
        "mask_right": args.mask_right.as_deref().map(name),
        // Which views of the first look came with depth, and from where.
        "depth": {
            "left": looks[0].depth()[0].is_some(),
            "right": looks[0].depth()[1].is_some(),
        },
        "depth_left": inputs.depth[0].as_deref().map(name),
        "depth_right": inputs.depth[1].as_deref().map(name),
        "further_looks": look_dirs.iter().map(|d| name(d)).collect::<Vec<_>>(),
        "prediction": source,
        // The model named is the one that computed the set unless a file
        // was given (`prediction` says which).
        "prediction_model": predictor.model.name(),
        "prediction_shapes": predictor.shapes,
        "prediction_states": set_states,
    });
    Ok(Estimated {
        looks,
        estimator,
        result,
        out: inputs.out,
        warnings,
        record,
        source,
        seconds,
    })
}

/// The estimator's warnings, then each look's rig's (a lens that folds
/// inside the image, say).
pub fn warnings(estimator: &Estimator, looks: &[Observation]) -> Vec<String> {
    let mut warnings = estimator.warnings().to_vec();
    for (k, look) in looks.iter().enumerate() {
        for warning in look.rig().report().warnings {
            let warning = match k {
                0 => format!("the rig: {warning}"),
                _ => format!("look {}'s rig: {warning}", k + 1),
            };
            if !warnings.contains(&warning) {
                warnings.push(warning);
            }
        }
    }
    warnings
}

/// Writes `estimate.json` and the estimate's figures into `dir` (a staging
/// folder, moved to the output folder once everything is written).
pub fn write_outputs(estimated: &Estimated, dir: &Path) -> Result<()> {
    drape_io::estimate::write_estimate(
        dir.join("estimate.json"),
        &estimated.result,
        estimated.estimator.timings(),
        &estimated.warnings,
        estimated.record.clone(),
    )?;
    let figures = overlay::figures(
        &estimated.looks,
        &estimated.estimator,
        &estimated.result,
        CONTACT_SHEET_CANDIDATES,
    );
    for (file, image) in figures {
        write_png(dir.join(file), &image)?;
    }
    Ok(())
}

/// Runs Section IV on one stereo pair (and any further looks) and writes the
/// estimate and figures.
pub fn run(args: Args) -> Result<String> {
    let estimated = estimate(&args, "estimate")?;
    let stage = crate::output::Staged::begin("--out", &estimated.out)?;
    write_outputs(&estimated, stage.path())?;
    stage.commit(crate::output::estimate_file)?;
    let json_path = estimated.out.join("estimate.json");
    let result = &estimated.result;
    let verdict = verdict(result);
    let look_count = match result.further_looks.len() {
        0 => String::new(),
        n => format!(", {} looks", n + 1),
    };
    Ok(format!(
        "estimate: {verdict}; {:.1} ms{look_count}, {} (wrote {})",
        estimated.seconds * 1e3,
        estimated.source,
        json_path.display()
    ))
}

/// The decision in a summary line: the hold, its confidence and why, and
/// the next point.
pub fn verdict(result: &drape_estimate::StateEstimate) -> String {
    let decision = &result.decision;
    match &decision.chosen {
        Some(chosen) => format!(
            "{}{}, confidence {:.2} ({}); next point {}",
            chosen.held,
            if chosen.mirror.is_mirrored() {
                " (depth mirror)"
            } else {
                ""
            },
            decision.confidence,
            decision.reason,
            next_summary(chosen.next.as_ref()),
        ),
        None => format!("no decision: {}", decision.reason),
    }
}

/// The next point in the summary line: per view its pixel and what it is.
fn next_summary(next: Option<&NextTarget>) -> String {
    let point = |view: &str, p: &NextPoint| {
        format!("{view} ({:.0}, {:.0}) {}", p.pixel[0], p.pixel[1], p.kind)
    };
    match next {
        None => "none".into(),
        Some(NextTarget::Disagree { left, right }) => format!(
            "not agreed: the views name different points, {} and {}",
            point("left", left),
            point("right", right)
        ),
        Some(target) => {
            let seen: Vec<String> = ["left", "right"]
                .iter()
                .enumerate()
                .filter_map(|(k, view)| Some(point(view, &target.in_view(k)?)))
                .collect();
            seen.join(", ")
        }
    }
}
