//! `drape demo`, the README's main job, end to end.

use std::process::Command;

mod common;

use common::temp_dir;

#[test]
fn the_demo_writes_every_step_and_its_report() {
    let tmp = temp_dir("demo");
    let dir = tmp.path().join("demo");
    let out = Command::new(env!("CARGO_BIN_EXE_drape"))
        // One action keeps the episode short here; the loop itself is
        // tested in drape-episode.
        .args([
            "demo",
            "--max-grasps",
            "1",
            "--max-robot-s",
            "1",
            "--out",
            dir.to_str().unwrap(),
        ])
        .env("DRAPE_CACHE", dir.join("cache"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(stdout.trim().lines().count(), 1, "{stdout}");
    assert!(
        stdout.starts_with("demo: pullover held at node:10"),
        "{stdout}"
    );
    for file in [
        "garment.json",
        "prediction/prediction.json",
        "prediction/prediction.svg",
        "scene/left.png",
        "scene/right.png",
        "scene/truth.json",
        "scene/estimate/estimate.json",
        "scene/estimate/overlay_left.png",
        "episode/episode.json",
        "episode/report.html",
        "episode/step_01/left.png",
        "report.html",
    ] {
        assert!(dir.join(file).is_file(), "{file} missing");
    }
    // The grasp, or the report says why there is none (a target the
    // registered shape has hidden is not grasped blind).
    let report = std::fs::read_to_string(dir.join("report.html")).unwrap();
    if !report.contains("no grasp: ") {
        for file in ["grasp.json", "grasp_pose.json", "grasp_left.png"] {
            assert!(
                dir.join("scene/grasp").join(file).is_file(),
                "{file} missing"
            );
        }
    }
    let estimate: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("scene/estimate/estimate.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(estimate["format"], "drape.estimate/1");
    let episode: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("episode/episode.json")).unwrap())
            .unwrap();
    assert_eq!(episode["format"], "drape.episode/1");
    assert_eq!(episode["status"], "finished");
    // The budget, and the release or undo that may complete its grasp.
    let actions = episode["actions"].as_u64().unwrap();
    assert!((1..=2).contains(&actions), "{actions} actions");
    assert!(episode["truth"]["success"].is_boolean());
    let report = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(report.contains("episode/report.html"));
    assert!(report.contains("scene/estimate/overlay_left.png"));
    // A figure is linked exactly when it was drawn (no grasp, no grasp frame).
    assert_eq!(
        report.contains("scene/grasp/grasp_left.png"),
        dir.join("scene/grasp/grasp_left.png").is_file()
    );
    // It opens with the answers beside the truth, one row each.
    let first = first_section(&report);
    assert!(first.starts_with("The answers beside the truth"), "{first}");
    for asked in ["the state", "the grasp point", "the episode's end"] {
        assert!(first.contains(&format!("<td>{asked}")), "{asked}: {first}");
    }
    assert_eq!(first.matches("<tr").count(), 4, "{first}");
    // The filmstrip opens with the end, and shows the crops.
    let film = std::fs::read_to_string(dir.join("episode/report.html")).unwrap();
    let first = first_section(&film);
    assert!(first.starts_with("The end: "), "{first}");
    assert!(
        first.contains("the controller believes it holds"),
        "{first}"
    );
    assert!(film.contains("_crop.png"), "{film}");
    assert!(film.contains("estimate_left_crop.png"), "{film}");
    assert!(!film.contains("<img src=\"step_01/left.png"), "{film}");
    // Every left image of every round has its crop, smaller than the frame.
    let mut crops = 0;
    for round in std::fs::read_dir(dir.join("episode")).unwrap() {
        let round = round.unwrap().path();
        if !round.is_dir() {
            continue;
        }
        for name in ["left", "estimate_left", "grasp_left", "verify_left"] {
            let full = round.join(format!("{name}.png"));
            if !full.is_file() {
                continue;
            }
            let crop = round.join(format!("{name}_crop.png"));
            let (w, h) = image::image_dimensions(&full).unwrap();
            let (cw, ch) = image::image_dimensions(&crop)
                .unwrap_or_else(|e| panic!("{}: {e}", crop.display()));
            assert!(
                cw <= w && ch <= h && cw * ch < w * h,
                "{}: {cw}x{ch} of {w}x{h}",
                crop.display()
            );
            crops += 1;
        }
    }
    assert!(crops >= 1, "no crop written");
}

/// What a report's first `<h2>` heads, to the next one.
fn first_section(page: &str) -> &str {
    page.split("<h2>").nth(1).expect("a report with a section")
}
