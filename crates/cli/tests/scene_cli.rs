//! `drape scene` run as a user runs it: its further looks, and a garment
//! laid ruffled.

mod common;

use std::path::PathBuf;

use common::{coarse_scene_args, drape, temp_dir};

/// A towel garment file in `dir`, and a runner of `drape scene` holding it
/// at `node:1` on a coarse mesh into `dir/<name>`, with `extra` options;
/// it returns the summary line.
fn towel_scenes(dir: &std::path::Path) -> impl Fn(&str, &[&str]) -> String {
    let garment = dir.join("towel.json").display().to_string();
    let (ok, _, stderr) = drape(&["garment", "--style", "towel", "--out", &garment]);
    assert!(ok, "{stderr}");
    let dir = dir.to_path_buf();
    move |name, extra| {
        let out = dir.join(name).display().to_string();
        let (ok, stdout, stderr) = drape(&coarse_scene_args(&garment, &out, extra));
        assert!(ok, "{stderr}");
        stdout
    }
}

#[test]
fn a_turn_writes_a_look_folder_and_a_scene_made_again_without_drops_it() {
    let tmp = temp_dir("turn");
    let dir = tmp.path();
    let out = dir.join("scene");
    let scenes = towel_scenes(dir);
    let scene = |extra: &[&str]| scenes("scene", extra);
    let stdout = scene(&["--turn", "-45", "--turn", "90"]);
    assert!(stdout.contains("3 look(s)"), "{stdout}");
    for look in ["look_2", "look_3"] {
        for file in ["left.png", "right.png", "rig.json", "grip.json"] {
            assert!(out.join(look).join(file).is_file(), "{look}/{file}");
        }
    }
    // The turned look's grip is the first's turned about the vertical; its rig
    // is the same.
    let read = |path: PathBuf| std::fs::read_to_string(path).unwrap();
    assert_eq!(
        read(out.join("rig.json")),
        read(out.join("look_2/rig.json"))
    );
    let grip = |path: PathBuf| drape_io::pose::read_pose(path).unwrap();
    let (first, turned) = (
        grip(out.join("grip.json")),
        grip(out.join("look_2/grip.json")),
    );
    // Clockwise seen from above, as asked.
    let normal = |pose: &drape_geom::Pose| (pose.rotation * drape_geom::Vector3::y()).xy();
    let (a, b) = (normal(&first), normal(&turned));
    let angle = a.perp(&b).atan2(a.dot(&b));
    assert!((angle + 45_f64.to_radians()).abs() < 1e-9, "{angle}");
    assert!((first.translation.vector - turned.translation.vector).norm() < 1e-12);

    // Made again without turns, the folder keeps no look of the old scene,
    // not even one past a gap in the numbers.
    std::fs::remove_dir_all(out.join("look_2")).unwrap();
    let stdout = scene(&[]);
    assert!(stdout.contains("1 look(s)"), "{stdout}");
    assert!(!out.join("look_2").exists() && !out.join("look_3").exists());
}

#[test]
fn a_ruffled_scene_records_its_ruffle_in_the_truth() {
    let tmp = temp_dir("ruffle");
    let dir = tmp.path();
    let scene = towel_scenes(dir);
    let truth = |name: &str, extra: &[&str]| {
        let stdout = scene(name, extra);
        let text = std::fs::read_to_string(dir.join(name).join("truth.json")).unwrap();
        let truth: serde_json::Value = serde_json::from_str(&text).unwrap();
        (stdout, truth)
    };
    let (stdout, ruffled) = truth("ruffled", &["--ruffle", "3"]);
    assert!(stdout.contains("after lying ruffled (seed 3)"), "{stdout}");
    assert_eq!(ruffled["ruffle"]["seed"], 3);
    assert_eq!(ruffled["ruffle"]["amplitude_m"], 0.02);
    let (_, flat) = truth("flat", &[]);
    assert!(flat["ruffle"].is_null());
    assert_ne!(flat["nodes"], ruffled["nodes"]);
}
