//! `drape demo`, the README's main job, end to end.

use std::process::Command;

#[test]
fn the_demo_writes_every_step_and_its_report() {
    let dir = std::env::temp_dir().join(format!("drape-demo-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(["demo", "--out", dir.to_str().unwrap()])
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
        "scene/grasp/grasp.json",
        "scene/grasp/grasp_pose.json",
        "scene/grasp/grasp_left.png",
        "report.html",
    ] {
        assert!(dir.join(file).is_file(), "{file} missing");
    }
    let estimate: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("scene/estimate/estimate.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(estimate["format"], "drape.estimate/1");
    let report = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(report.contains("scene/estimate/overlay_left.png"));
    assert!(report.contains("scene/grasp/grasp_left.png"));
    std::fs::remove_dir_all(&dir).ok();
}
