//! `drape episode [--garment G.json] [--hold SPEC] [--material M] [--seed N]
//! [--max-actions K] [--model spring|cloth] --out DIR`: one closed-loop
//! episode in the simulated cell, from the first hold to both shoulders
//! held.
//!
//! The cell holds the garment at the hold; the vision module gets the
//! tape-measured garment (its sizes off by up to 3 %, drawn from the seed)
//! and its prediction set by `--model`; the controller
//! ([`drape_episode::run_episode`]) looks, estimates, grasps and verifies
//! until it stops. In DIR, per round `step_NN/`: the look's `left.png`
//! and `right.png`, `grasp_left.png` (the grasp frame) when a grasp was
//! planned and `verify_left.png` (the look the verdict compared with, the
//! outline it expected drawn in red), `estimate_left.png` (the decided
//! state's shape over the look, the estimate's Fig. 5) when an estimate
//! was made, each left image also cropped to the garment and what is drawn
//! over it (`left_crop.png`, `estimate_left_crop.png`,
//! `grasp_left_crop.png`, `verify_left_crop.png`); and
//! `episode.json` (`drape.episode/1`), rewritten after every round, so an
//! interrupted episode leaves one that says where it stopped; then
//! `report.html`, the filmstrip: first the end (what the controller
//! believes each gripper holds beside the cell's truth), then each round's
//! crops, the verdict's R per view and the goal check's scores. The cell's
//! truth judges the end in `episode.json`'s `truth`; the controller never
//! saw it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow};
use drape_episode::{Action, Episode, EpisodeParams, Step, StepData};
use drape_estimate::overlay::{crop, crop_box, first_look_overlay_left, observed_mask};
use drape_estimate::{Observation, RegionParams};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Material, Style};
use drape_geom::Point3;
use drape_imaging::Mask;
use drape_io::file_error::write_json;
use drape_predict::{PredictionModel, Predictor};
use drape_trial::{EpisodeSetup, Judgement, hold_believed_right, prediction_set, run_one};
use drape_verify::{SpreadJudgement, Verdict};
use drape_world::Hand;
use image::RgbImage;
use serde_json::{Value, json};

/// Arguments of `drape episode`.
#[derive(clap::Args, Clone)]
pub struct Args {
    /// The garment file (the default pullover if not given).
    #[arg(long)]
    garment: Option<PathBuf>,
    /// Where the first gripper holds it.
    #[arg(long, default_value = "node:10")]
    pub hold: HoldSpec,
    /// The cell's cloth: `stiff` or `soft` (the garment file's if not given).
    #[arg(long)]
    material: Option<String>,
    /// Seed of the cell (measured sizes, sensor noise).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    pub seed: u64,
    /// Grasps before the episode ends unfinished.
    #[arg(long, default_value_t = 8, allow_negative_numbers = true)]
    pub max_grasps: usize,
    /// The robot's seconds (motions, jaws, waits for the cloth) before the
    /// episode ends unfinished: they bound the turns and releases.
    #[arg(long, default_value_t = 1800.0, allow_negative_numbers = true)]
    pub max_robot_s: f64,
    /// The vision module's prediction model.
    #[command(flatten)]
    pub predictor: crate::predict::PredictorArgs,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
}

impl Args {
    /// The default episode (the default pullover, stiff, 8 grasps),
    /// written to `out`.
    pub fn default_in(out: PathBuf) -> Args {
        Args {
            garment: None,
            hold: "node:10".parse().expect("a hold"),
            material: None,
            seed: 1,
            max_grasps: 8,
            max_robot_s: 1800.0,
            predictor: crate::predict::PredictorArgs::DEFAULT,
            out,
        }
    }
}

/// What the episode wrote, for the demo's report.
pub struct Written {
    /// The one-line summary.
    pub summary: String,
    /// What the controller did.
    pub episode: Episode,
    /// The cell's truth on its end.
    pub judgement: Judgement,
}

/// Runs the episode and writes its files.
pub fn run(args: Args) -> Result<String> {
    Ok(run_written(&args)?.summary)
}

/// [`run`], returning what it wrote.
pub fn run_written(args: &Args) -> Result<Written> {
    let spec = garment_of(args)?;
    let model = GarmentModel::build(&spec)?;
    args.hold
        .weights(&model)
        .map_err(|e| anyhow!("--hold {}: {e}", args.hold))?;
    check_budget(args.max_grasps, args.max_robot_s)?;
    let predictor = args.predictor.predictor()?;
    let out = &args.out;
    crate::create_output_folder("--out", out)?;
    let setup = EpisodeSetup {
        spec: spec.clone(),
        hold: args.hold,
        seed: args.seed,
        measure_seed: args.seed,
        scene: drape_world::scene::SceneParams::default(),
    };
    let params = EpisodeParams {
        max_grasps: args.max_grasps,
        max_robot_s: args.max_robot_s,
        ..EpisodeParams::default()
    };
    let mut record = running_record(args, &spec, &predictor, &params);
    let episode_file = out.join("episode.json");
    write_json(&episode_file, &record)?;
    let mut failure: Option<anyhow::Error> = None;
    let mut steps: Vec<Step> = Vec::new();
    announce_start(args, &predictor);
    let predict_set = |known: &GarmentSpec| prediction_set(known, predictor);
    // Each round's wall seconds (the vision module's and the cell's
    // computing), beside the robot's seconds its actions record.
    let mut round_started = std::time::Instant::now();
    let mut compute_s: Vec<f64> = Vec::new();
    let run = run_one(&setup, &params, predict_set, |step, data| {
        compute_s.push(round_started.elapsed().as_secs_f64());
        round_started = std::time::Instant::now();
        eprintln!("episode: step {}: {}", step.number, step_line(step));
        if let Err(e) = write_step(out, step, data) {
            failure.get_or_insert(e);
        }
        steps.push(step.clone());
        record["steps"] = steps_value(&steps, &compute_s);
        if let Err(e) = write_json(&episode_file, &record) {
            failure.get_or_insert(e.into());
        }
    });
    if let Some(e) = failure {
        return Err(e);
    }
    let run = match run {
        Ok(run) => run,
        Err(e) => {
            record["status"] = json!("failed");
            record["error"] = json!(e);
            write_json(&episode_file, &record)?;
            anyhow::bail!("the episode stopped after {} steps: {e}", steps.len());
        }
    };
    finish_record(&mut record, &run, &compute_s)?;
    write_json(&episode_file, &record)?;
    let report = out.join("report.html");
    std::fs::write(&report, filmstrip(&run.episode, &run.judgement, args))
        .with_context(|| format!("cannot write {}", report.display()))?;
    Ok(Written {
        summary: summary_line(&run, &episode_file),
        episode: run.episode,
        judgement: run.judgement,
    })
}

/// `episode.json` as it starts: what runs, `running`, no steps yet.
fn running_record(
    args: &Args,
    spec: &GarmentSpec,
    predictor: &Predictor,
    params: &EpisodeParams,
) -> Value {
    json!({
        "format": "drape.episode/1",
        "garment": drape_io::garment::garment_to_value(spec),
        "first_hold": args.hold.to_string(),
        "seed": args.seed,
        "model": predictor.model.name(),
        "shapes": predictor.shapes,
        "params": params,
        "status": "running",
        "steps": [],
    })
}

/// Tells the user the episode starts, and when the prediction set takes
/// minutes.
fn announce_start(args: &Args, predictor: &Predictor) {
    eprintln!(
        "episode: holding the garment at {} in the cell ...",
        args.hold
    );
    if predictor.model == PredictionModel::Cloth {
        eprintln!(
            "episode: the cloth model's prediction set of the measured garment takes a few minutes, once"
        );
    }
}

/// The one-line summary of the run: its outcome, what the controller
/// believes it holds, its counts and seconds, and the truth's verdict.
fn summary_line(run: &drape_trial::EpisodeRun, episode_file: &Path) -> String {
    let verdict = match run.judgement.success {
        true => "both shoulders held, spread".to_string(),
        false => format!("not done: {}", run.judgement.why),
    };
    let believed: Vec<String> = (run.episode.believed.iter())
        .map(|b| format!("{} gripper: {}", b.hand, b.part))
        .collect();
    let believed = match believed.is_empty() {
        true => "no known hold".to_string(),
        false => believed.join(", "),
    };
    format!(
        "episode: {} ({believed}, as the controller believes) after {} actions, {} looks, {:.0} s computing, {:.0} s of the robot's; the truth: {verdict} (wrote {})",
        run.episode.outcome.name(),
        run.episode.actions,
        run.episode.looks,
        run.seconds,
        run.episode.robot_s,
        episode_file.display()
    )
}

/// The rounds as `episode.json` keeps them: each with its wall seconds
/// (`compute_s`, the computer's) beside its actions' `robot_s` (the robot's).
fn steps_value(steps: &[Step], compute_s: &[f64]) -> Value {
    let mut value = serde_json::to_value(steps).unwrap_or(Value::Null);
    if let Some(rounds) = value.as_array_mut() {
        for (round, seconds) in rounds.iter_mut().zip(compute_s) {
            round["compute_s"] = json!(seconds);
        }
    }
    value
}

/// `episode.json`'s ending: the whole record, the outcome and the truth's
/// judgement, with the cell's share of the wall time and the robot's time.
fn finish_record(
    record: &mut Value,
    run: &drape_trial::EpisodeRun,
    compute_s: &[f64],
) -> Result<()> {
    record["status"] = json!("finished");
    record["steps"] = steps_value(&run.episode.steps, compute_s);
    record["robot_time_s"] = json!(run.episode.robot_s);
    record["outcome"] = serde_json::to_value(&run.episode.outcome)?;
    record["actions"] = json!(run.episode.actions);
    record["looks"] = json!(run.episode.looks);
    record["wall_time_s"] = json!(run.seconds);
    record["cell_time_s"] = json!(run.cell_seconds);
    // The cell's truth, which the controller never saw.
    record["truth"] = serde_json::to_value(&run.judgement)?;
    record["truth"]["grasps_caught"] = serde_json::to_value(&run.grasps)?;
    Ok(())
}

/// Refuses a budget of no grasps or no time, or an absurd one.
pub fn check_budget(max_grasps: usize, max_robot_s: f64) -> Result<()> {
    anyhow::ensure!(
        (1..=100).contains(&max_grasps),
        "--max-grasps {max_grasps}: give 1 to 100"
    );
    anyhow::ensure!(
        max_robot_s > 0.0 && max_robot_s <= 86_400.0,
        "--max-robot-s {max_robot_s}: give more than 0 and at most a day (86400)"
    );
    Ok(())
}

fn garment_of(args: &Args) -> Result<GarmentSpec> {
    let mut spec = match &args.garment {
        Some(path) => drape_io::garment::read_garment(path)?,
        None => GarmentSpec::with_defaults(Style::Pullover),
    };
    if let Some(name) = &args.material {
        spec.material = Material::preset(name).map_err(|e| anyhow!("--material {name}: {e}"))?;
    }
    Ok(spec)
}

fn step_dir(out: &Path, number: usize) -> PathBuf {
    out.join(format!("step_{number:02}"))
}

/// The crops' margin round the garment and what is drawn over it, a
/// fraction of their box's longer side each way: the outline whole, with a
/// little of the background that sets it off.
const CROP_MARGIN: f64 = 0.1;

/// A round's images: the look, the grasp frame over it, the verdict's look,
/// each left image in full and cropped ([`garment_crop`]).
fn write_step(out: &Path, step: &Step, data: &StepData) -> Result<()> {
    let dir = step_dir(out, step.number);
    crate::create_output_folder("--out", &dir)?;
    let write = |file: &str, image: &RgbImage| drape_io::image::write_png(dir.join(file), image);
    if let Some(look) = data.looks.first() {
        // The region the estimate itself saw in this look, when it ran.
        let region =
            (data.estimate.and_then(|e| e.regions[0].clone())).or_else(|| garment_region(look));
        let left = &look.images()[0];
        write("left.png", left)?;
        write("right.png", &look.images()[1])?;
        write("left_crop.png", &garment_crop(left, left, region.as_ref()))?;
        // The decided state's shape over the look, before and after its
        // adjustment, with the next point (the estimate's Fig. 5).
        if let (Some(estimate), Some(set)) = (data.estimate, data.set)
            && let Some(overlay) =
                first_look_overlay_left(look, estimate, set, data.model, &RegionParams::default())
        {
            write("estimate_left.png", &overlay)?;
            write(
                "estimate_left_crop.png",
                &garment_crop(&overlay, left, region.as_ref()),
            )?;
        }
        if let Some(plan) = data.plan {
            let [grasp, _] = drape_grasp::overlay::grasp_figures(look, plan);
            write("grasp_left.png", &grasp)?;
            write(
                "grasp_left_crop.png",
                &garment_crop(&grasp, left, region.as_ref()),
            )?;
        }
    }
    if let Some(look) = data.verify_look {
        let left = &look.images()[0];
        let mut image = left.clone();
        // The expectation's outline over what the cameras saw.
        if let Some(mask) = data.expected.and_then(|e| e.silhouette(look.rig().left())) {
            for (u, v) in drape_estimate::region::boundary_pixels(&mask) {
                image.put_pixel(u as u32, v as u32, image::Rgb([230, 40, 40]));
            }
        }
        write("verify_left.png", &image)?;
        let region = garment_region(look);
        write(
            "verify_left_crop.png",
            &garment_crop(&image, left, region.as_ref()),
        )?;
    }
    Ok(())
}

/// The garment in the left image of `look`, found as the estimate finds it
/// (Section IV's step 1, grown under the first gripper), never from the
/// cell's truth; `None` when the view does not see the gripper or shows no
/// garment under it.
fn garment_region(look: &Observation) -> Option<Mask> {
    let grip = Point3::from(look.world_from_grip().translation.vector);
    let px = look.rig().left().project_in_image(&grip)?;
    observed_mask(
        &look.images()[0],
        look.masks()[0].as_ref(),
        Some(px),
        &RegionParams::default(),
    )
}

/// `figure`, drawn over the look's image `under`, cropped to the garment
/// (`region`) and to every pixel the figure changed (the grasp frame, the
/// outline expected: a figure's news may lie off the garment), with
/// [`CROP_MARGIN`] round them. With neither, the whole figure
/// ([`crop_box`]).
fn garment_crop(figure: &RgbImage, under: &RgbImage, region: Option<&Mask>) -> RgbImage {
    let (w, h) = figure.dimensions();
    let shown = Mask::from_fn(w as usize, h as usize, |u, v| {
        let (x, y) = (u as u32, v as u32);
        region.is_some_and(|r| r.get(u, v))
            || under.get_pixel_checked(x, y) != Some(figure.get_pixel(x, y))
    });
    let window = crop_box(Some(&shown), &[], CROP_MARGIN, w as usize, h as usize);
    crop(figure, window)
}

fn action_text(action: &Action) -> String {
    match action {
        Action::Turn { hand, angle_deg } => format!("{hand} gripper turns {angle_deg:.0}°"),
        Action::Grasp {
            hand,
            target,
            caught,
        } => format!(
            "{hand} gripper grasps the {target}: {}",
            if *caught { "caught" } else { "missed" }
        ),
        Action::Undo { hand } => format!("{hand} gripper opens again"),
        Action::Release { hand } => format!("{hand} gripper lets go"),
    }
}

fn step_line(step: &Step) -> String {
    let estimate = step
        .estimate
        .as_ref()
        .map_or("no estimate".to_string(), |e| {
            format!(
                "{} (confidence {:.2}{})",
                e.state.as_deref().unwrap_or("no decision"),
                e.confidence,
                if e.hold_known { ", hold known" } else { "" }
            )
        });
    let verdict = step.verdict.as_ref().map_or(String::new(), |v| {
        format!("; verdict {:?}", v.decision).to_lowercase()
    });
    let actions: Vec<String> = step
        .actions
        .iter()
        .map(|a| format!("{} ({:.1} s)", action_text(&a.action), a.robot_s))
        .collect();
    format!("{estimate}; {}{verdict}; {}", actions.join(", "), step.why)
}

/// `report.html`: first the end, the controller's belief beside the cell's
/// truth; then per round the left image cropped to the garment (with the
/// grasp frame when one was planned), the verdict's look, what was decided
/// and why, and the scores the verdict and the goal check weighed.
pub fn filmstrip(episode: &Episode, judgement: &Judgement, args: &Args) -> String {
    let mut page = String::from(
        "<!doctype html><meta charset=utf-8><title>drape episode</title>\n\
         <style>body{font-family:sans-serif;max-width:1250px;margin:2em auto}\
         .step{display:flex;gap:16px;border-top:1px solid #ccc;padding:8px 0}\
         .figures{display:flex;gap:8px;flex:none}figure{margin:0;width:300px}\
         figure img{width:300px}figcaption{font-size:85%;color:#555}\
         table{border-collapse:collapse;margin:4px 0}td,th{border:1px solid #ccc;padding:4px 8px}\
         .right{background:#dfd}.wrong{background:#fdd}.believed{font-weight:bold}\
         code{background:#eee;padding:2px 4px}</style>\n",
    );
    let _ = writeln!(
        page,
        "<h1>drape episode</h1><p>First hold {}, seed {}. The same from the command line: \
         <code>drape episode --hold {} --seed {} --out DIR</code></p>",
        args.hold, args.seed, args.hold, args.seed
    );
    let _ = writeln!(page, "{}", the_end(episode, judgement));
    for step in &episode.steps {
        let _ = writeln!(page, "{}", round(step, &args.out));
    }
    let _ = writeln!(
        page,
        "<p>In full: <a href=\"episode.json\">episode.json</a>.</p>"
    );
    page
}

/// One round of the filmstrip: the crops it wrote, each a link to its
/// full frame, beside what was decided and why and what was weighed.
fn round(step: &Step, out: &Path) -> String {
    let dir = format!("step_{:02}", step.number);
    // A round that never looked (every state rejected: afresh) has none.
    let figure =
        |name: &str, caption: &str| match out.join(&dir).join(format!("{name}_crop.png")).is_file()
        {
            true => format!(
                "<figure><a href=\"{dir}/{name}.png\"><img src=\"{dir}/{name}_crop.png\" \
             alt=\"{caption}\"></a><figcaption>{caption}</figcaption></figure>"
            ),
            false => String::new(),
        };
    let look = match step.grasp.is_some() {
        true => figure(
            "grasp_left",
            "The look, the grasp frame (X red, Y green, Z blue) and the outline fitted (cyan)",
        ),
        false => figure("left", "The look"),
    };
    let estimate = figure(
        "estimate_left",
        "The decided state over the look, before (yellow) and after (red) its adjustment, and the next point",
    );
    let verify = match step.verdict.is_some() {
        true => figure("verify_left", "After the grasp, red the outline expected"),
        false => String::new(),
    };
    let verdict = step.verdict.as_ref().map_or(String::new(), verdict_table);
    let goal = step.goal_check.as_ref().map_or(String::new(), goal_table);
    format!(
        "<div class=step><div class=figures>{estimate}{look}{verify}</div><div><p><b>Step {}</b>, \
         the garment hanging from the {} gripper{}.<br>{}</p>{verdict}{goal}</div></div>",
        step.number,
        step.holder,
        step.known_hold
            .as_ref()
            .map_or(String::new(), |h| format!(" (known to hold {h})")),
        step_line(step)
    )
}

/// The verdict's own scores, per view: the overlap ratio R, how far apart
/// the outlines lie and how far the garment hangs below the grippers
/// against the expectation; with its decision, why, and what the look
/// shows instead when it was rejected.
fn verdict_table(verdict: &Verdict) -> String {
    let mut rows = String::new();
    for (view, agreement) in ["left", "right"].iter().zip(&verdict.views) {
        let _ = match agreement {
            Some(a) => write!(
                rows,
                "<tr><td>{view}</td><td>{:.2}</td><td>{:.1} px</td><td>{:.2}</td></tr>",
                a.overlap_ratio, a.contour_distance_px, a.height_ratio
            ),
            None => write!(
                rows,
                "<tr><td>{view}</td><td colspan=3>not compared</td></tr>"
            ),
        };
    }
    format!(
        "<p>Verdict on the garment {}: <b>{:?}</b>, {}{}</p>\
         <table><tr><th>view</th><th>R</th><th>outlines apart</th>\
         <th>height expected / seen</th></tr>{rows}</table>",
        verdict.expected,
        verdict.decision,
        verdict.reason,
        verdict
            .instead
            .as_ref()
            .map_or(String::new(), |i| format!("; it looks instead {i}"))
    )
}

/// The goal check's spreads, best first, each with its R (its worse
/// view's) and its verdict, the goal and the one believed held marked.
fn goal_table(check: &SpreadJudgement) -> String {
    let mut scores: Vec<_> = std::iter::once(&check.goal).chain(&check.rivals).collect();
    // Stable: the goal stays above a confusion that ties it.
    scores.sort_by(|a, b| b.r.total_cmp(&a.r));
    let believed = scores.iter().position(|s| s.parts == check.believed);
    let mut rows = String::new();
    for (k, score) in scores.iter().enumerate() {
        let goal = match std::ptr::eq(*score, &check.goal) {
            true => " (the goal)",
            false => "",
        };
        let (class, mark) = match Some(k) == believed {
            true => (" class=believed", "believed held"),
            false => ("", ""),
        };
        let _ = write!(
            rows,
            "<tr{class}><td>{} and {}{goal}</td><td>{:.2}</td><td>{:?}</td><td>{mark}</td></tr>",
            score.parts.0, score.parts.1, score.r, score.verdict.decision
        );
    }
    format!(
        "<p>Goal check: <b>{:?}</b>, {}</p><table><tr><th>first and second gripper</th>\
         <th>R</th><th>verdict</th><th></th></tr>{rows}</table>",
        check.decision, check.reason
    )
}

/// What one gripper holds at the end: as the controller believes, as the
/// cell's truth says (which the controller never read), and whether they
/// agree (`None` when the controller believes nothing).
pub struct GripperEnd {
    /// Which gripper.
    pub hand: Hand,
    /// The part believed held, or "nothing known".
    pub believed: String,
    /// The named part nearest the cloth the gripper holds, with its
    /// distance, or "nothing".
    pub truth: String,
    /// Whether the belief is right.
    pub right: Option<bool>,
}

/// [`GripperEnd`] of both grippers, the first first.
pub fn gripper_ends(episode: &Episode, judgement: &Judgement) -> [GripperEnd; 2] {
    [Hand::First, Hand::Second].map(|hand| {
        let believed = (episode.believed.iter()).find(|b| b.hand == hand);
        let truth = judgement.held.iter().find(|h| h.hand == hand);
        GripperEnd {
            hand,
            believed: believed.map_or("nothing known".to_string(), |b| b.part.clone()),
            truth: truth.map_or("nothing".to_string(), |t| {
                format!(
                    "near the {} ({:.1} cm)",
                    t.nearest_part,
                    t.part_distance_m * 100.0
                )
            }),
            right: believed.map(|b| hold_believed_right(b, judgement)),
        }
    })
}

/// The truth's verdict on the episode, in words.
pub fn truth_verdict(judgement: &Judgement) -> String {
    match judgement.success {
        true => "both shoulders held, spread".to_string(),
        false => judgement.why.clone(),
    }
}

/// A table row's class and its last cell for a right, wrong or unjudged
/// answer.
pub fn rightness(right: Option<bool>) -> (&'static str, &'static str) {
    match right {
        Some(true) => ("right", "yes"),
        Some(false) => ("wrong", "no"),
        None => ("", "–"),
    }
}

/// The end as a table: per gripper, what the controller believes it holds
/// beside what the cell's truth says, and whether they agree.
fn the_end(episode: &Episode, judgement: &Judgement) -> String {
    let mut rows = String::new();
    for end in gripper_ends(episode, judgement) {
        let (class, agree) = rightness(end.right);
        let _ = write!(
            rows,
            "<tr class=\"{class}\"><td>{}</td><td>{}</td><td>{}</td><td>{agree}</td></tr>",
            end.hand, end.believed, end.truth
        );
    }
    format!(
        "<h2>The end: {} after {} actions, {:.0} s of the robot's</h2>\
         <table><tr><th>gripper</th><th>the controller believes it holds</th>\
         <th>the cell's truth</th><th>agree</th></tr>{rows}</table>\
         <p>The truth's verdict on the episode: {}.</p>",
        episode.outcome.name(),
        episode.actions,
        episode.robot_s,
        truth_verdict(judgement)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_crop_holds_the_garment_and_what_is_drawn_off_it() {
        let look = RgbImage::from_pixel(200, 100, image::Rgb([90, 90, 90]));
        // The garment: columns 80..120, rows 20..80; its box's longer side
        // is 59 pixels, so the margin is 5.9.
        let garment = Mask::from_fn(200, 100, |u, v| {
            (80..120).contains(&u) && (20..80).contains(&v)
        });
        assert_eq!(
            garment_crop(&look, &look, Some(&garment)).dimensions(),
            (52, 72)
        );
        // A mark drawn left of it, at column 40: the box reaches it, and
        // the margin grows with the box (a tenth of 79 pixels).
        let mut figure = look.clone();
        figure.put_pixel(40, 50, image::Rgb([230, 40, 40]));
        let cropped = garment_crop(&figure, &look, Some(&garment));
        assert_eq!(cropped.dimensions(), (96, 76));
        assert_eq!(cropped.get_pixel(8, 50 - 12).0, [230, 40, 40]);
    }

    #[test]
    fn the_goal_check_lists_its_spreads_best_first_the_believed_marked() {
        let score = |a: &str, b: &str, r: f64| drape_verify::SpreadScore {
            parts: (a.into(), b.into()),
            r,
            verdict: Verdict {
                expected: format!("held at {a} and {b}"),
                views: [None, None],
                decision: drape_verify::Decision::Unsure,
                reason: "between".into(),
                instead: None,
            },
        };
        let check = SpreadJudgement {
            goal: score("left_shoulder", "right_shoulder", 1.20),
            rivals: vec![
                score("left_cuff", "right_cuff", 1.31),
                score("left_hem_corner", "right_hem_corner", 0.80),
            ],
            margin: -0.11,
            decision: drape_verify::Decision::Rejected,
            believed: ("left_cuff".into(), "right_cuff".into()),
            reason: "held at left_cuff and right_cuff rather".into(),
        };
        let table = goal_table(&check);
        let rows: Vec<&str> = table.split("<tr").skip(2).collect();
        assert_eq!(rows.len(), 3, "{table}");
        assert!(rows[0].starts_with(" class=believed><td>left_cuff and right_cuff</td><td>1.31"));
        assert!(
            rows[1].starts_with("><td>left_shoulder and right_shoulder (the goal)</td><td>1.20")
        );
        assert!(rows[2].contains("left_hem_corner and right_hem_corner</td><td>0.80"));
        assert_eq!(table.matches("believed held").count(), 1, "{table}");
    }

    #[test]
    fn nothing_to_show_keeps_the_whole_frame() {
        let look = RgbImage::from_pixel(200, 100, image::Rgb([90, 90, 90]));
        assert_eq!(garment_crop(&look, &look, None).dimensions(), (200, 100));
        let empty = Mask::new(200, 100);
        assert_eq!(
            garment_crop(&look, &look, Some(&empty)).dimensions(),
            (200, 100)
        );
        // A look of another size than the figure: every pixel counts as
        // drawn, and the crop is the whole figure, not a panic.
        let small = RgbImage::new(10, 10);
        assert_eq!(garment_crop(&look, &small, None).dimensions(), (200, 100));
    }
}
