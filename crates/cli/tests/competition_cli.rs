//! `drape competition` on a cloth competition observation folder made from
//! a world scene (the committed demo scene): the same grasp as `drape
//! grasp` on the scene itself, whichever arm holds; and a folder missing a
//! file refused in one line naming it.

use std::path::Path;

use drape_geom::{Pose, Vector3};
use drape_io::cloth_competition::{Arm, write_observation_dir};

mod common;

use common::{
    assert_grasp_outputs, drape_cached as drape, grasp_the_demo_scene, read_json, scene, temp_dir,
};

/// The scene's look as an observation folder, the garment held by `holding`
/// and the other arm parked aside.
fn observation_folder(dir: &Path, holding: Arm) {
    let look = drape_io::look::read_look(scene()).unwrap();
    let parked = Pose::new(Vector3::new(0.8, 0.3, 1.0), Vector3::x() * 2.0);
    write_observation_dir(dir, &look, holding, &parked).unwrap();
}

fn number(value: &serde_json::Value) -> f64 {
    value.as_f64().unwrap()
}

#[test]
fn a_competition_folder_gives_the_grasp_drape_grasp_gives_on_its_scene() {
    let tmp = temp_dir("competition");
    let dir = tmp.path();
    let grasp_out = dir.join("grasp");
    grasp_the_demo_scene(&grasp_out, dir);
    let theirs = read_json(&grasp_out.join("grasp_pose.json"));
    let plan = read_json(&grasp_out.join("grasp.json"));
    let garment = scene().join("garment.json").display().to_string();
    for holding in [Arm::Left, Arm::Right] {
        let observation = dir.join(format!("observation_{}", holding.name()));
        observation_folder(&observation, holding);
        let (code, text) = drape(
            &[
                "competition",
                "--observation",
                observation.to_str().unwrap(),
                "--garment",
                &garment,
                "--holding",
                holding.name(),
            ],
            dir,
        );
        assert_eq!(code, Some(0), "{text}");
        assert!(text.starts_with("competition: "), "{text}");
        let out = observation.join("grasp");
        let ours = read_json(&out.join("grasp_pose.json"));
        for (group, keys) in [
            ("position_in_meters", ["x", "y", "z"]),
            ("rotation_euler_xyz_in_radians", ["roll", "pitch", "yaw"]),
        ] {
            for k in keys {
                let (a, b) = (number(&ours[group][k]), number(&theirs[group][k]));
                assert!((a - b).abs() < 1e-6, "{holding:?} {group}.{k}: {a} vs {b}");
            }
        }
        let our_plan = read_json(&out.join("grasp.json"));
        assert_eq!(our_plan["target"], plan["target"], "{holding:?}");
        assert_eq!(our_plan["inputs"]["holding"], holding.name());
        assert_grasp_outputs(&out);
    }
}

#[test]
fn a_folder_without_an_arms_pose_or_holding_neither_arm_is_refused_in_one_line() {
    let tmp = temp_dir("competition-bad");
    let dir = tmp.path();
    let observation = dir.join("observation");
    observation_folder(&observation, Arm::Left);
    let garment = scene().join("garment.json").display().to_string();
    let obs = observation.to_str().unwrap();
    let (code, text) = drape(
        &[
            "competition",
            "--observation",
            obs,
            "--garment",
            &garment,
            "--holding",
            "middle",
        ],
        dir,
    );
    assert_eq!(code, Some(2), "{text}");
    assert_eq!(text.trim_end().lines().count(), 1, "{text}");
    std::fs::remove_file(observation.join("arm_right_tcp_pose_in_world.json")).unwrap();
    let (code, text) = drape(
        &["competition", "--observation", obs, "--garment", &garment],
        dir,
    );
    assert_eq!(code, Some(2), "{text}");
    assert_eq!(text.trim_end().lines().count(), 1, "{text}");
    assert!(
        text.contains("arm_right_tcp_pose_in_world.json is missing"),
        "{text}"
    );
    assert!(!observation.join("grasp").exists());
}
