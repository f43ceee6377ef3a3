//! `drape grasp` run as a user runs it, on the committed demo scene: the
//! grasp file, the competition's pose and the figures; and its bad input.

mod common;

use common::{
    assert_grasp_outputs, drape_cached as drape, grasp_the_demo_scene, read_json, scene, temp_dir,
};

#[test]
fn a_grasp_writes_its_plan_the_competitions_pose_and_figures() {
    let tmp = temp_dir("grasp-plan");
    let dir = tmp.path();
    let out = dir.join("grasp");
    let text = grasp_the_demo_scene(&out, dir);
    assert!(text.starts_with("grasp: "), "{text}");
    let plan = read_json(&out.join("grasp.json"));
    assert_eq!(plan["format"], "drape.grasp/1");
    assert_eq!(plan["target"]["kind"], "target_part");
    // The grasp pose's rotation is orthonormal, and its Z is the corrected
    // frame's approach.
    let m = &plan["world_from_grasp"]["matrix"];
    let entry = |r: usize, c: usize| m[r][c].as_f64().unwrap();
    for (a, b) in [(0, 1), (1, 2), (0, 2)] {
        let dot: f64 = (0..3).map(|r| entry(r, a) * entry(r, b)).sum();
        assert!(dot.abs() < 1e-9);
    }
    for r in 0..3 {
        let z = plan["corrected_frame"]["z"][r].as_f64().unwrap();
        assert!((entry(r, 2) - z).abs() < 1e-9);
    }
    let competition = read_json(&out.join("grasp_pose.json"));
    for k in ["x", "y", "z"] {
        assert!(competition["position_in_meters"][k].is_f64());
    }
    assert_grasp_outputs(&out);
}

#[test]
fn an_impossible_jaw_depth_is_refused_in_one_line() {
    let tmp = temp_dir("grasp-jaw");
    let dir = tmp.path();
    let scene = scene().display().to_string();
    let out = dir.join("grasp");
    let (code, text) = drape(
        &[
            "grasp",
            "--scene",
            &scene,
            "--jaw-depth",
            "5",
            "--out",
            out.to_str().unwrap(),
        ],
        dir,
    );
    assert_eq!(code, Some(2), "{text}");
    assert_eq!(text.trim_end().lines().count(), 1, "{text}");
    assert!(text.contains("--jaw-depth 5"), "{text}");
    assert!(!out.exists(), "a refused grasp left its output folder");
    let (code, text) = drape(
        &[
            "bench",
            "paper",
            "--out",
            out.to_str().unwrap(),
            "--holds",
            "3",
        ],
        dir,
    );
    assert_eq!(code, Some(2), "{text}");
    assert!(
        text.contains("--holds is an option of `drape bench grasp`"),
        "{text}"
    );
}
