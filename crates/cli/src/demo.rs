//! `drape demo [--out DIR]`: the main job on built-in defaults.
//!
//! The default adult pullover is held near its hem (at the left hem corner)
//! in the simulated cell; the vision module computes its prediction set,
//! looks at the stereo pair and decides which state the garment is in and
//! where the next part to hold lies in each image. Everything lands in DIR
//! with a `report.html` that shows it.

use std::fmt::Write;
use std::path::PathBuf;

use anyhow::{Context, Result, anyhow};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Style};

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
}

/// Runs the steps as the commands a user would type, then writes the report.
pub fn run(args: Args) -> Result<String> {
    // A hold the default pullover does not have is refused before any step runs.
    let pullover = GarmentModel::build(&GarmentSpec::with_defaults(Style::Pullover))?;
    args.hold.weights(&pullover).map_err(|e| anyhow!(e))?;
    let hold = args.hold.to_string();
    let out = &args.out;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let path = |name: &str| out.join(name).display().to_string();
    let (garment, prediction, scene) = (path("garment.json"), path("prediction"), path("scene"));
    let seed = args.seed.to_string();
    let steps: Vec<(&str, Vec<&str>)> = vec![
        (
            "garment",
            vec!["garment", "--style", "pullover", "--out", &garment],
        ),
        (
            "prediction set",
            vec!["predict", "--garment", &garment, "--out", &prediction],
        ),
        (
            "scene",
            vec![
                "scene",
                "--garment",
                &garment,
                "--hold",
                &hold,
                "--seed",
                &seed,
                "--out",
                &scene,
            ],
        ),
        ("estimate", vec!["estimate", "--scene", &scene]),
    ];
    let mut summaries = Vec::new();
    for (name, command_line) in steps {
        eprintln!("demo: {name} ...");
        let summary =
            crate::run_command_line(&command_line).with_context(|| format!("demo step {name}"))?;
        eprintln!("demo: {summary}");
        summaries.push((name, command_line.join(" "), summary));
    }
    let report = path("report.html");
    std::fs::write(&report, html(&summaries)).with_context(|| format!("cannot write {report}"))?;
    let estimate = &summaries.last().expect("four steps ran").2;
    Ok(format!(
        "demo: pullover held at {}; {estimate} (report: {report})",
        args.hold
    ))
}

fn html(summaries: &[(&str, String, String)]) -> String {
    let mut page = String::from(
        "<!doctype html><meta charset=utf-8><title>drape demo</title>\n\
         <style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}img{max-width:100%}\
         code{background:#eee;padding:2px 4px}figure{display:inline-block;margin:4px}</style>\n\
         <h1>drape demo</h1>\n",
    );
    for (name, command, summary) in summaries {
        let _ = writeln!(
            page,
            "<h2>{name}</h2><p><code>drape {command}</code></p><p>{summary}</p>"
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
            "scene/estimate/candidates_left.png",
            "Left: the top candidates with their R",
        ),
    ];
    page.push_str("<h2>Figures</h2>\n");
    for (file, caption) in figures {
        let _ = writeln!(
            page,
            "<figure><img src=\"{file}\"><figcaption>{caption}</figcaption></figure>"
        );
    }
    page.push_str("<p>The estimate in full: <a href=\"scene/estimate/estimate.json\">estimate.json</a>; \
                   the truth (never read by the vision module): <a href=\"scene/truth.json\">truth.json</a>.</p>\n");
    page
}
