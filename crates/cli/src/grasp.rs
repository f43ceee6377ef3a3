//! `drape grasp` (the inputs of `drape estimate`) `[--jaw-depth M]`.
//!
//! Runs the estimate, then Section V on its decision, and writes in OUT
//! (default `SCENE/grasp`, or `./grasp`): `estimate.json` and its figures,
//! `grasp.json` (`drape.grasp/1`), `grasp_pose.json` (the ICRA 2024 cloth
//! competition's pose of the same grasp) and `grasp_left.png`,
//! `grasp_right.png` (the grasp frame, the epipolar curve searched and the
//! outline fitted).

use anyhow::{Context, Result};
use drape_grasp::{CorrectionSource, DepthSource, GraspParams, plan_grasp};
use drape_io::image::write_png;

use crate::estimate;

/// Arguments of `drape grasp`.
#[derive(clap::Args)]
pub struct GraspArgs {
    #[command(flatten)]
    estimate: estimate::Args,
    /// How far inside the cloth along the approach the grip origin lies,
    /// metres [default: 0.025, half the cell's jaw pads].
    #[arg(long, allow_negative_numbers = true)]
    jaw_depth: Option<f64>,
}

/// Estimates, plans the grasp, writes both.
pub fn run(args: GraspArgs) -> Result<String> {
    let params = params(args.jaw_depth)?;
    let estimated = estimate::estimate(&args.estimate, "grasp")?;
    plan_and_write(&estimated, &params)
}

/// The grasp parameters with `--jaw-depth`, checked.
pub fn params(jaw_depth: Option<f64>) -> Result<GraspParams> {
    let mut params = GraspParams::default();
    if let Some(depth) = jaw_depth {
        anyhow::ensure!(
            depth.is_finite() && (0.0..=0.2).contains(&depth),
            "--jaw-depth {depth}: give a depth from 0 to 0.2 m"
        );
        params.jaw_depth_m = depth;
    }
    Ok(params)
}

/// Plans the grasp of an estimate made and writes the estimate's files,
/// `grasp.json`, the competition's `grasp_pose.json` and the figures into
/// its output folder; the summary line.
pub fn plan_and_write(estimated: &estimate::Estimated, params: &GraspParams) -> Result<String> {
    let look = &estimated.looks[0];
    let estimator = &estimated.estimator;
    let start = std::time::Instant::now();
    let plan = plan_grasp(
        look,
        &estimated.result,
        estimator.set(),
        estimator.model(),
        params,
    )
    .with_context(|| format!("grasp: {}", estimate::verdict(&estimated.result)))?;
    let seconds = start.elapsed().as_secs_f64();
    // The estimate's files and the plan's are written together, or none.
    let stage = crate::output::Staged::begin("--out", &estimated.out)?;
    estimate::write_outputs(estimated, stage.path())?;
    let path = |file: &str| stage.path().join(file);
    drape_io::grasp::write_grasp(path("grasp.json"), &plan, seconds, estimated.record.clone())?;
    drape_io::grasp::write_competition_grasp(path("grasp_pose.json"), &plan.world_from_grasp)?;
    let [left, right] = drape_grasp::overlay::grasp_figures(look, &plan);
    write_png(path("grasp_left.png"), &left)?;
    write_png(path("grasp_right.png"), &right)?;
    stage.commit(crate::output::estimate_file)?;
    Ok(format!(
        "grasp: {}; {} ({:.1} ms) (wrote {})",
        estimate::verdict(&estimated.result),
        summary(&plan),
        seconds * 1e3,
        estimated.out.join("grasp.json").display()
    ))
}

/// The plan in a summary line.
pub fn summary(plan: &drape_grasp::GraspPlan) -> String {
    let p = plan.point_in_world;
    let depth = match &plan.depth {
        DepthSource::Stereo { .. } => "triangulated".to_string(),
        DepthSource::Measured {
            from_triangulated_m,
            ..
        } => format!(
            "on the measured cloth ({:.1} cm from the triangulated point)",
            from_triangulated_m * 100.0
        ),
        DepthSource::Model { why } => format!("model depth ({why})"),
    };
    let correction = match &plan.correction.source {
        CorrectionSource::BothViews { .. } => {
            format!(
                "corrected by the observed edge, {:.0}°",
                plan.correction.turned_deg
            )
        }
        CorrectionSource::LeftViewAndModel { .. } => format!(
            "corrected by the left view's edge, {:.0}°",
            plan.correction.turned_deg
        ),
        CorrectionSource::None { why } => format!("model frame kept ({why})"),
    };
    format!(
        "grasp at ({:.3}, {:.3}, {:.3}) m, {depth}, {correction}",
        p[0], p[1], p[2]
    )
}
