//! `drape demo [--out DIR]`: the main job on built-in defaults, through the
//! libraries as a robot program would call them.
//!
//! The default adult pullover is held near its hem (at the left hem corner)
//! in the simulated cell, which writes the look to `DIR/scene` as a camera
//! rig would. From there the vision module sees only that folder: the
//! stereo pair, the rig, the first gripper's pose and the garment as a tape
//! measure gives it. It computes the garment's prediction set, estimates
//! which state the garment is in and where the next part to hold lies in
//! each image, and plans the second gripper's grasp of it (Section V).
//! Then the whole closed loop runs from the same hold in a cell of its own
//! (`drape episode`, in `DIR/episode`): look, estimate, grasp, verify
//! (Section VI), until both shoulders are held or the budget is spent.
//! Everything lands in DIR with a `report.html` that shows it, opening
//! with each answer beside the cell's truth and whether it was right: the
//! state (the estimate's hold beside the hold made), the grasp point (the
//! plan's beside the true target part's) and the episode's end (what the
//! controller believes each gripper holds beside what it holds). Only the
//! report reads the truth; `drape grasp --scene DIR/scene` reruns the
//! estimate and the grasp.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow};
use drape_estimate::{Chosen, EstimateParams, Estimator, overlay};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Style};
use drape_geom::Point3;
use drape_grasp::GraspPlan;
use drape_io::prediction_cache::{cache_dir_from_env, load_prediction};
use drape_predict::Predictor;
use drape_predict::cloth_model::CLOTH_MODEL_EDGE_M;
use drape_trial::{SHOULDER_TOLERANCE_M, belief_right};
use drape_world::scene::{SceneParams, SceneTruth, make_scene};

use crate::episode::Written;

/// Arguments of `drape demo`.
#[derive(clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "demo")]
    out: PathBuf,
    /// Where the first gripper holds the pullover.
    #[arg(long, default_value = "node:10")]
    hold: HoldSpec,
    /// Seed of the scene (sizes as measured, sensor noise).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
    seed: u64,
    /// The episode's budget of grasps.
    #[arg(long, default_value_t = 8, allow_negative_numbers = true)]
    max_grasps: usize,
    /// The episode's budget of the robot's seconds.
    #[arg(long, default_value_t = 1800.0, allow_negative_numbers = true)]
    max_robot_s: f64,
}

/// One step of the demo: its name, the command that does the same, and
/// its summary.
struct Step {
    name: &'static str,
    command: String,
    summary: String,
}

/// Runs the cell, then the vision module on what the cell wrote, then the
/// report.
pub fn run(args: Args) -> Result<String> {
    let garment = GarmentSpec::with_defaults(Style::Pullover);
    // A hold the default pullover does not have is refused before any step runs.
    let pullover = GarmentModel::build(&garment)?;
    args.hold.weights(&pullover).map_err(|e| anyhow!(e))?;
    crate::episode::check_budget(args.max_grasps, args.max_robot_s)?;
    let out = &args.out;
    crate::create_output_folder("--out", out)?;
    let garment_file = out.join("garment.json");
    drape_io::garment::write_garment(&garment_file, &garment)?;
    let scene_dir = out.join("scene");
    let (cell, truth) = cell_step(&args, &garment, &scene_dir)?;
    let mut steps = vec![cell];
    let vision = vision_steps(out, &scene_dir)?;
    steps.extend(vision.steps);
    let (episode, written) = episode_step(&args, out)?;
    steps.push(episode);
    let answers = answers(
        &truth,
        vision.chosen.as_ref(),
        vision.plan.as_ref(),
        &written,
    );
    let report = out.join("report.html");
    std::fs::write(&report, html(&answers, &steps, out))
        .with_context(|| format!("cannot write {}", report.display()))?;
    let summaries: Vec<&str> = steps[steps.len() - 3..]
        .iter()
        .map(|step| step.summary.as_str())
        .collect();
    Ok(format!(
        "demo: pullover held at {}; {} (report: {})",
        args.hold,
        summaries.join("; "),
        report.display()
    ))
}

/// The simulated cell: the garment lifted at the hold, the rig's look and
/// the truth written to `scene_dir`; the truth kept for the report alone.
fn cell_step(args: &Args, garment: &GarmentSpec, scene_dir: &Path) -> Result<(Step, SceneTruth)> {
    eprintln!(
        "demo: holding the pullover at {} in the simulated cell ...",
        args.hold
    );
    let scene = make_scene(garment, args.hold, &SceneParams::default(), args.seed)?;
    crate::create_output_folder("--out", scene_dir)?;
    drape_scenes::write_scene(&scene, scene_dir)?;
    drape_scenes::remove_looks(scene_dir)?;
    let summary = format!(
        "the pullover held at {} (nearest node {}), settled {}, both views rendered",
        args.hold, scene.truth.held.nearest_node, scene.hold.settle.settled
    );
    eprintln!("demo: {summary}");
    let step = Step {
        name: "scene",
        command: format!(
            "drape scene --garment garment.json --hold {} --seed {} --out scene",
            args.hold, args.seed
        ),
        summary,
    };
    Ok((step, scene.truth))
}

/// The vision module's steps and its answers: the state decided (`None`
/// without a decision) and the grasp planned (`None` when it refused).
struct Vision {
    steps: Vec<Step>,
    chosen: Option<Chosen>,
    plan: Option<GraspPlan>,
}

/// The vision module on the scene folder: the measured garment's prediction
/// set (and its figure in `out/prediction`), then the estimate (in
/// `scene/estimate`) and the grasp (in `scene/grasp`).
fn vision_steps(out: &Path, scene_dir: &Path) -> Result<Vision> {
    let look = drape_io::look::read_look(scene_dir)?;
    let measured = drape_io::garment::read_garment(scene_dir.join("garment.json"))?;
    let model = GarmentModel::build(&measured)?;
    eprintln!("demo: the prediction set of the measured pullover ...");
    let cache = cache_dir_from_env(|k| std::env::var(k).ok());
    let (set, source) = load_prediction(
        &measured,
        Predictor::default(),
        None,
        cache.as_deref(),
        &drape_world::hanging_shapes_at(CLOTH_MODEL_EDGE_M),
    )?;
    let prediction_dir = out.join("prediction");
    crate::create_output_folder("--out", &prediction_dir)?;
    drape_io::prediction::write_prediction(prediction_dir.join("prediction.json"), &set)?;
    let svg = prediction_dir.join("prediction.svg");
    std::fs::write(&svg, drape_predict::prediction_svg(&model, &set))
        .with_context(|| format!("cannot write {}", svg.display()))?;
    let predicted = Step {
        name: "prediction set",
        command: "drape predict --garment scene/garment.json --out prediction".into(),
        summary: format!("{} states, {source}", set.states.len()),
    };

    eprintln!("demo: estimating the state ...");
    let mut estimator = Estimator::new(set, model, EstimateParams::default())?;
    let looks = [look];
    let result = estimator.estimate(&looks)?;
    let estimate_dir = scene_dir.join("estimate");
    crate::create_output_folder("--out", &estimate_dir)?;
    let inputs = serde_json::json!({"scene": scene_dir.display().to_string()});
    drape_io::estimate::write_estimate(
        estimate_dir.join("estimate.json"),
        &result,
        estimator.timings(),
        estimator.warnings(),
        inputs,
    )?;
    let figures = overlay::figures(
        &looks,
        &estimator,
        &result,
        crate::estimate::CONTACT_SHEET_CANDIDATES,
    );
    for (file, image) in figures {
        drape_io::image::write_png(estimate_dir.join(file), &image)?;
    }
    let summary = format!(
        "estimate: {}; {:.1} ms",
        crate::estimate::verdict(&result),
        estimator.timings().total() * 1e3
    );
    eprintln!("demo: {summary}");
    let estimated = Step {
        name: "estimate",
        command: "drape estimate --scene scene".into(),
        summary,
    };
    let (grasped, plan) = grasp_step(&looks[0], &estimator, &result, scene_dir)?;
    Ok(Vision {
        steps: vec![predicted, estimated, grasped],
        chosen: result.decision.chosen,
        plan,
    })
}

/// The closed loop from the same hold and seed, in `out/episode`: the
/// controller acts in a cell of its own until both shoulders are held or
/// its budget is spent, and `episode/report.html` is its filmstrip.
fn episode_step(args: &Args, out: &Path) -> Result<(Step, Written)> {
    let mut episode = crate::episode::Args::default_in(out.join("episode"));
    episode.hold = args.hold;
    episode.seed = args.seed;
    episode.max_grasps = args.max_grasps;
    episode.max_robot_s = args.max_robot_s;
    let written = crate::episode::run_written(&episode)?;
    eprintln!("demo: {}", written.summary);
    let step = Step {
        name: "episode",
        command: format!(
            "drape episode --hold {} --seed {} --out episode",
            args.hold, args.seed
        ),
        summary: written.summary.clone(),
    };
    Ok((step, written))
}

/// Section V on the estimate: `grasp.json`, the competition's
/// `grasp_pose.json` and the grasp figures in `scene/grasp`. An estimate
/// with nothing to grasp is said in the report, not an error (and gives no
/// plan).
fn grasp_step(
    look: &drape_estimate::Observation,
    estimator: &Estimator,
    result: &drape_estimate::StateEstimate,
    scene_dir: &Path,
) -> Result<(Step, Option<GraspPlan>)> {
    eprintln!("demo: planning the grasp ...");
    let grasp_dir = scene_dir.join("grasp");
    crate::create_output_folder("--out", &grasp_dir)?;
    let path = |file: &str| grasp_dir.join(file);
    let start = std::time::Instant::now();
    let (summary, plan) = match drape_grasp::plan_grasp(
        look,
        result,
        estimator.set(),
        estimator.model(),
        &drape_grasp::GraspParams::default(),
    ) {
        Ok(plan) => {
            let seconds = start.elapsed().as_secs_f64();
            let inputs = serde_json::json!({"scene": scene_dir.display().to_string()});
            drape_io::grasp::write_grasp(path("grasp.json"), &plan, seconds, inputs)?;
            drape_io::grasp::write_competition_grasp(
                path("grasp_pose.json"),
                &plan.world_from_grasp,
            )?;
            let [left, right] = drape_grasp::overlay::grasp_figures(look, &plan);
            drape_io::image::write_png(path("grasp_left.png"), &left)?;
            drape_io::image::write_png(path("grasp_right.png"), &right)?;
            let summary = format!("{}; {:.2} ms", crate::grasp::summary(&plan), seconds * 1e3);
            (summary, Some(plan))
        }
        Err(e) => (format!("no grasp: {e}"), None),
    };
    eprintln!("demo: {summary}");
    let step = Step {
        name: "grasp",
        command: "drape grasp --scene scene".into(),
        summary,
    };
    Ok((step, plan))
}

/// One row of the report's first table: an answer beside the truth.
struct Answer {
    /// What was asked.
    question: &'static str,
    /// The vision module's answer (the controller's, for the episode).
    answer: String,
    /// What the cell's truth says.
    truth: String,
    /// Whether the answer was right; `None` when there was none to judge.
    right: Option<bool>,
}

/// The answers beside the cell's truth: the state (right when the hold
/// decided is within half an edge of the hold made), the grasp point
/// (right within the benchmark's [`SHOULDER_TOLERANCE_M`] of the true
/// target, here in the world rather than on the flat garment) and the
/// episode's end (right when every gripper believed to hold a part holds
/// it). The vision module never saw this truth.
fn answers(
    truth: &SceneTruth,
    chosen: Option<&Chosen>,
    plan: Option<&GraspPlan>,
    written: &Written,
) -> Vec<Answer> {
    let held = &truth.held;
    let state = Answer {
        question: "the state: where the first gripper holds the garment",
        answer: chosen.map_or("no decision".to_string(), |c| {
            format!(
                "{}{}",
                c.held,
                if c.mirror.is_mirrored() {
                    ", its depth mirror"
                } else {
                    ""
                }
            )
        }),
        truth: format!(
            "held at {} (nearest node {}, {:.1} cm from it)",
            held.spec,
            held.nearest_node,
            held.distance_m * 100.0
        ),
        right: chosen.map(|c| c.held.within_half_edge(&held.spec)),
    };
    let metres = |p: &Point3| format!("({:.3}, {:.3}, {:.3}) m", p.x, p.y, p.z);
    let grasp = match plan {
        None => Answer {
            question: "the grasp point",
            answer: "no grasp planned".into(),
            truth: "–".into(),
            right: None,
        },
        Some(plan) => {
            let target = plan.target.to_string();
            let point = Point3::from(plan.point_in_world);
            let true_target = drape_trial::target_truth(truth, &plan.target);
            let distance = true_target.map(|t| (point - t.world).norm());
            Answer {
                question: "the grasp point",
                answer: format!("the {target} at {}", metres(&point)),
                truth: match (true_target, distance) {
                    (Some(t), Some(d)) => format!(
                        "the {target} at {}: {:.1} cm from the answer",
                        metres(&t.world),
                        d * 100.0
                    ),
                    _ => format!("the garment has no {target}"),
                },
                right: distance.map(|d| d <= SHOULDER_TOLERANCE_M),
            }
        }
    };
    let ends = crate::episode::gripper_ends(&written.episode, &written.judgement);
    let each = |text: fn(&crate::episode::GripperEnd) -> &String| {
        (ends.iter())
            .map(|e| format!("{}: {}", e.hand, text(e)))
            .collect::<Vec<_>>()
            .join("; ")
    };
    let end = Answer {
        question: "the episode's end: what each gripper holds",
        answer: format!(
            "{}: {}",
            written.episode.outcome.name(),
            each(|e| &e.believed)
        ),
        truth: format!(
            "{}; {}",
            each(|e| &e.truth),
            crate::episode::truth_verdict(&written.judgement)
        ),
        right: belief_right(&written.episode.believed, &written.judgement),
    };
    vec![state, grasp, end]
}

/// `report.html`: the answers beside the truth first, then every step
/// with its command, the figures and the links.
fn html(answers: &[Answer], steps: &[Step], out: &Path) -> String {
    let mut page = String::from(
        "<!doctype html><meta charset=utf-8><title>drape demo</title>\n\
         <style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}img{max-width:100%}\
         code{background:#eee;padding:2px 4px}figure{display:inline-block;margin:4px}\
         table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:4px 8px}\
         .right{background:#dfd}.wrong{background:#fdd}</style>\n\
         <h1>drape demo</h1>\n",
    );
    let mut rows = String::new();
    for answer in answers {
        let (class, right) = crate::episode::rightness(answer.right);
        let _ = write!(
            rows,
            "<tr class=\"{class}\"><td>{}</td><td>{}</td><td>{}</td><td>{right}</td></tr>",
            answer.question, answer.answer, answer.truth
        );
    }
    let _ = writeln!(
        page,
        "<h2>The answers beside the truth</h2><table><tr><th>asked</th>\
         <th>the answer</th><th>the cell's truth (never read by the vision module)</th>\
         <th>right</th></tr>{rows}</table>"
    );
    for step in steps {
        let _ = writeln!(
            page,
            "<h2>{}</h2><p>{}</p><p>The same from the command line: <code>{}</code></p>",
            step.name, step.summary, step.command
        );
    }
    let figures = [
        (
            "prediction/prediction.svg",
            "The prediction set: every state in the front view (Fig. 3c)",
        ),
        ("scene/left.png", "Left image"),
        ("scene/right.png", "Right image"),
        (
            "scene/estimate/overlay_left.png",
            "Left: observed region, model before and after adjustment, next point (Fig. 5)",
        ),
        ("scene/estimate/overlay_right.png", "Right"),
        (
            "scene/grasp/grasp_left.png",
            "Left: the grasp frame (X red, Y green, Z blue; the model's Z light blue) and the outline fitted",
        ),
        (
            "scene/grasp/grasp_right.png",
            "Right: the epipolar curve searched (yellow) and the grasp frame",
        ),
        (
            "scene/estimate/candidates_left.png",
            "Left: the top candidates with their R",
        ),
    ];
    page.push_str("<h2>Figures</h2>\n");
    // A figure a step did not draw (no grasp planned, say) is left out.
    for (file, caption) in figures
        .into_iter()
        .filter(|(file, _)| out.join(file).is_file())
    {
        let _ = writeln!(
            page,
            "<figure><img src=\"{file}\"><figcaption>{caption}</figcaption></figure>"
        );
    }
    page.push_str(
        "<h2>The episode</h2><p>Every round of the closed loop, with its grasp frame, verdict and \
         decision: <a href=\"episode/report.html\">episode/report.html</a>.</p>\n",
    );
    page.push_str("<p>The estimate in full: <a href=\"scene/estimate/estimate.json\">estimate.json</a>; \
                   the grasp: <a href=\"scene/grasp/grasp.json\">grasp.json</a>; \
                   the truth (never read by the vision module): <a href=\"scene/truth.json\">truth.json</a>.</p>\n");
    page
}
