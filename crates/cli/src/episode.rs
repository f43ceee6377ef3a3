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
//! outline it expected drawn in red); and
//! `episode.json` (`drape.episode/1`), rewritten after every round, so an
//! interrupted episode leaves one that says where it stopped; then
//! `report.html`, the filmstrip. The cell's truth judges the end in
//! `episode.json`'s `truth`; the controller never saw it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow};
use drape_bench::episodes::{
    EpisodeSetup, Judgement, hold_believed_right, prediction_set, run_one,
};
use drape_episode::{Action, Episode, EpisodeParams, Step, StepData};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Material, Style};
use drape_predict::PredictionModel;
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
    let mut record = json!({
        "format": "drape.episode/1",
        "garment": drape_io::garment::garment_to_value(&spec),
        "first_hold": args.hold.to_string(),
        "seed": args.seed,
        "model": predictor.model.name(),
        "shapes": predictor.shapes,
        "params": params,
        "status": "running",
        "steps": [],
    });
    let episode_file = out.join("episode.json");
    write_json(&episode_file, &record)?;
    let mut failure: Option<anyhow::Error> = None;
    let mut steps: Vec<Step> = Vec::new();
    eprintln!(
        "episode: holding the garment at {} in the cell ...",
        args.hold
    );
    if predictor.model == PredictionModel::Cloth {
        eprintln!(
            "episode: the cloth model's prediction set of the measured garment takes a few minutes, once"
        );
    }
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
            failure.get_or_insert(e);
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
    Ok(Written {
        summary: format!(
            "episode: {} ({believed}, as the controller believes) after {} actions, {} looks, {:.0} s computing, {:.0} s of the robot's; the truth: {verdict} (wrote {})",
            run.episode.outcome.name(),
            run.episode.actions,
            run.episode.looks,
            run.seconds,
            run.episode.robot_s,
            episode_file.display()
        ),
    })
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
    run: &drape_bench::episodes::EpisodeRun,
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
        Some(path) => drape_io::garment::read_garment(&path.display().to_string())?,
        None => GarmentSpec::with_defaults(Style::Pullover),
    };
    if let Some(name) = &args.material {
        spec.material = Material::preset(name).map_err(|e| anyhow!("--material {name}: {e}"))?;
    }
    Ok(spec)
}

fn write_json(path: &Path, value: &Value) -> Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    std::fs::write(path, text + "\n").with_context(|| format!("cannot write {}", path.display()))
}

fn step_dir(out: &Path, number: usize) -> PathBuf {
    out.join(format!("step_{number:02}"))
}

/// A round's images: the look, the grasp frame over it, the verdict's look.
fn write_step(out: &Path, step: &Step, data: &StepData) -> Result<()> {
    let dir = step_dir(out, step.number);
    crate::create_output_folder("--out", &dir)?;
    let path = |file: &str| dir.join(file).display().to_string();
    if let Some(look) = data.looks.first() {
        drape_io::image::write_png(&path("left.png"), &look.images[0])?;
        drape_io::image::write_png(&path("right.png"), &look.images[1])?;
        if let Some(plan) = data.plan {
            let [left, _] = drape_grasp::overlay::grasp_figures(look, plan);
            drape_io::image::write_png(&path("grasp_left.png"), &left)?;
        }
    }
    if let Some(look) = data.verify_look {
        let mut image = look.images[0].clone();
        // The expectation's outline over what the cameras saw.
        if let Some(mask) = data.expected.and_then(|e| e.silhouette(look.rig.left())) {
            for (u, v) in drape_estimate::region::boundary_pixels(&mask) {
                image.put_pixel(u as u32, v as u32, image::Rgb([230, 40, 40]));
            }
        }
        drape_io::image::write_png(&path("verify_left.png"), &image)?;
    }
    Ok(())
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
/// truth; then per round the left image (with the grasp frame when one was
/// planned), the verdict's look, and what was decided and why.
pub fn filmstrip(episode: &Episode, judgement: &Judgement, args: &Args) -> String {
    let mut page = String::from(
        "<!doctype html><meta charset=utf-8><title>drape episode</title>\n\
         <style>body{font-family:sans-serif;max-width:1200px;margin:2em auto}\
         .step{display:flex;gap:12px;border-top:1px solid #ccc;padding:8px 0}\
         table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:4px 8px}\
         .right{background:#dfd}.wrong{background:#fdd}\
         img{width:400px}code{background:#eee;padding:2px 4px}</style>\n",
    );
    let _ = writeln!(
        page,
        "<h1>drape episode</h1><p>First hold {}, seed {}. The same from the command line: \
         <code>drape episode --hold {} --seed {} --out DIR</code></p>",
        args.hold, args.seed, args.hold, args.seed
    );
    let _ = writeln!(page, "{}", the_end(episode, judgement));
    for step in &episode.steps {
        let dir = format!("step_{:02}", step.number);
        let image = match step.grasp.is_some() {
            true => "grasp_left.png",
            false => "left.png",
        };
        let verify = match step.verdict.is_some() {
            true => format!("<img src=\"{dir}/verify_left.png\" alt=\"after the grasp\">"),
            false => String::new(),
        };
        let verdict = step.verdict.as_ref().map_or(String::new(), |v| {
            format!(
                "<br>Verdict (second image: after the grasp, red the outline expected): <b>{:?}</b>, {}{}",
                v.decision,
                v.reason,
                v.instead
                    .as_ref()
                    .map_or(String::new(), |i| format!("; it looks instead {i}"))
            )
        });
        let goal = step.goal_check.as_ref().map_or(String::new(), |g| {
            let scores: Vec<String> = std::iter::once(&g.goal)
                .chain(&g.rivals)
                .map(|s| format!("{} and {}: R {:.2}", s.parts.0, s.parts.1, s.r))
                .collect();
            format!(
                "<br>Goal check: <b>{:?}</b>, {} (weighed: {})",
                g.decision,
                g.reason,
                scores.join("; ")
            )
        });
        let _ = writeln!(
            page,
            "<div class=step><img src=\"{dir}/{image}\" alt=\"step {}\">{verify}<p><b>Step {}</b>, \
             the garment hanging from the {} gripper{}.<br>{}{verdict}{goal}</p></div>",
            step.number,
            step.number,
            step.holder,
            step.known_hold
                .as_ref()
                .map_or(String::new(), |h| format!(" (known to hold {h})")),
            step_line(step)
        );
    }
    let _ = writeln!(
        page,
        "<p>In full: <a href=\"episode.json\">episode.json</a>.</p>"
    );
    page
}

/// The end as a table: per gripper, what the controller believes it holds
/// beside what the cell's truth says (never read by the controller), and
/// whether they agree.
fn the_end(episode: &Episode, judgement: &Judgement) -> String {
    let mut rows = String::new();
    for hand in ["first", "second"] {
        let believed = (episode.believed.iter()).find(|b| b.hand == hand);
        let truth = judgement.held.iter().find(|h| h.hand == hand);
        let (class, agree) = match believed.map(|b| hold_believed_right(b, judgement)) {
            Some(true) => ("right", "yes"),
            Some(false) => ("wrong", "no"),
            None => ("", "–"),
        };
        let _ = write!(
            rows,
            "<tr class=\"{class}\"><td>{}</td><td>{}</td><td>{}</td><td>{agree}</td></tr>",
            hand,
            believed.map_or("nothing known".to_string(), |b| b.part.clone()),
            truth.map_or("nothing".to_string(), |t| format!(
                "near the {} ({:.1} cm)",
                t.nearest_part,
                t.part_distance_m * 100.0
            )),
        );
    }
    let truth = match judgement.success {
        true => "both shoulders held, spread".to_string(),
        false => judgement.why.clone(),
    };
    format!(
        "<h2>The end: {} after {} actions, {:.0} s of the robot's</h2>\
         <table><tr><th>gripper</th><th>the controller believes it holds</th>\
         <th>the cell's truth</th><th>agree</th></tr>{rows}</table>\
         <p>The truth's verdict on the episode: {truth}.</p>",
        episode.outcome.name(),
        episode.actions,
        episode.robot_s
    )
}
