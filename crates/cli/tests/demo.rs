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
    assert!(report.contains("scene/grasp/grasp_left.png"));
}
