//! Bad input across commands, run as a user runs them: one line on stderr,
//! exit code 2, and no long run before an output path is found unusable.

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

mod common;

use common::{drape_exit, temp_dir};

fn assert_refused(args: &[&str], needle: &str) {
    let (code, _, stderr) = drape_exit(args);
    assert_eq!(code, Some(2), "{args:?}: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
    assert!(stderr.contains(needle), "{args:?}: {stderr}");
}

#[test]
fn command_line_mistakes_give_one_line() {
    assert_refused(&["garment", "--style", "pullover"], "--out <OUT>");
    assert_refused(&["frobnicate"], "frobnicate");
    assert_refused(
        &["estimate", "--left", "l.png", "--grip", "g.json"],
        "missing --right --rig --garment",
    );
    assert_refused(
        &[
            "predict",
            "--garment",
            "g.json",
            "--out",
            "p",
            "--holds",
            "all",
        ],
        "nodes+midpoints",
    );
    assert_refused(
        &[
            "estimate", "--scene", ".", "--out", "e", "--model", "finite",
        ],
        "expected spring or cloth",
    );
    assert_refused(
        &[
            "scene",
            "--garment",
            "g.json",
            "--hold",
            "node:1",
            "--out",
            "s",
            "--turn",
            "400",
        ],
        "--turn 400: give a turn in degrees",
    );
    // A negative number is read as a value, so the message names the option.
    assert_refused(
        &["demo", "--seed", "-1", "--out", "d"],
        "invalid value '-1' for '--seed",
    );
    // The demo's hold is checked before any of its steps runs.
    let tmp = temp_dir("demo-hold");
    let dir = tmp.path();
    let out = dir.join("demo").display().to_string();
    assert_refused(&["demo", "--hold", "node:0", "--out", &out], "node:0");
    assert_refused(
        &["demo", "--hold", "node:99", "--out", &out],
        "nodes 1 to 20",
    );
    assert!(!dir.join("demo").exists(), "a step ran");
}

#[test]
fn a_cause_is_not_repeated() {
    let (_, _, stderr) = drape_exit(&["predict", "--garment", "/nonexistent/g.json", "--out", "p"]);
    assert_eq!(stderr.matches("(os error 2)").count(), 1, "{stderr}");
}

#[test]
fn an_output_folder_that_is_a_file_is_refused_before_the_run() {
    let tmp = temp_dir("out-file");
    let dir = tmp.path();
    let file = dir.join("taken");
    std::fs::write(&file, "").unwrap();
    let file = file.display().to_string();
    let garment = dir.join("g.json").display().to_string();
    let (code, _, stderr) = drape_exit(&["garment", "--style", "towel", "--out", &garment]);
    assert_eq!(code, Some(0), "{stderr}");
    let start = Instant::now();
    for args in [
        vec!["bench", "speed", "--out", &file],
        vec!["bench", "paper", "--out", &file],
        vec![
            "bench",
            "paper",
            "--out",
            dir.to_str().unwrap(),
            "--scenes",
            &file,
        ],
        vec![
            "scene",
            "--garment",
            &garment,
            "--hold",
            "node:1",
            "--out",
            &file,
        ],
        vec!["predict", "--garment", &garment, "--out", &file],
    ] {
        assert_refused(&args, "is a file, not a folder");
    }
    assert!(start.elapsed() < Duration::from_secs(30), "something ran");
}

/// The committed scene, copied into `dir` so that a file of it can be broken.
fn copy_scene(dir: &std::path::Path) -> PathBuf {
    let from = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/scene_pullover_node10");
    let to = dir.join("scene");
    std::fs::create_dir_all(&to).unwrap();
    for entry in std::fs::read_dir(&from).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
    }
    to
}

/// `text` with the first `"from"` key renamed `"to"`.
fn rename_key(text: &str, from: &str, to: &str) -> String {
    let (from, to) = (format!("\"{from}\""), format!("\"{to}\""));
    assert!(text.contains(&from), "{from} not in {text}");
    text.replacen(&from, &to, 1)
}

#[test]
fn misspelt_keys_and_doubled_poses_are_refused_in_one_line() {
    let tmp = temp_dir("typo-keys");
    let dir = tmp.path();
    let scene = copy_scene(dir);
    let read = |name: &str| std::fs::read_to_string(scene.join(name)).unwrap();
    let out = dir.join("out").display().to_string();
    // The scene's file `source` with its key `key` misspelt `typo`, written
    // as `file` beside the scene: its path.
    let misspelt = |source: &str, key: &str, typo: &str, file: &str| {
        let path = dir.join(file);
        std::fs::write(&path, rename_key(&read(source), key, typo)).unwrap();
        path.display().to_string()
    };

    // A garment file with `szies`.
    let garment = misspelt("garment.json", "sizes", "szies", "g.json");
    assert_refused(
        &["predict", "--garment", &garment, "--out", &out],
        r#"g.json: unknown key "szies" (did you mean "sizes"?)"#,
    );

    // A rig file with `world_from_lef`.
    let rig = misspelt("rig.json", "world_from_left", "world_from_lef", "rig.json");
    assert_refused(
        &["rig", "check", &rig],
        r#"rig.json: unknown key "world_from_lef" (did you mean "world_from_left"?)"#,
    );

    // A scene whose grip is given both as a quaternion and as a matrix.
    let mut grip: serde_json::Value = serde_json::from_str(&read("grip.json")).unwrap();
    grip["matrix_4x4"] = serde_json::json!([
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0]
    ]);
    std::fs::write(scene.join("grip.json"), grip.to_string()).unwrap();
    let start = Instant::now();
    assert_refused(
        &[
            "estimate",
            "--scene",
            scene.to_str().unwrap(),
            "--out",
            &out,
        ],
        "grip.json: the pose is given both as a matrix and as position + quaternion; give one",
    );
    assert!(start.elapsed() < Duration::from_secs(30), "something ran");
}

#[test]
fn a_refused_rerun_leaves_the_previous_outputs_whole_and_no_partial_files() {
    let tmp = temp_dir("rerun");
    let dir = tmp.path();
    let scene = copy_scene(dir);
    let out = dir.join("out");
    let s = |p: &std::path::Path| p.display().to_string();
    let run = |left: &str, right: &str| {
        Command::new(env!("CARGO_BIN_EXE_drape"))
            .args(["estimate", "--left", &s(&scene.join(left)), "--right"])
            .arg(scene.join(right))
            .args(["--rig", &s(&scene.join("rig.json")), "--grip"])
            .arg(scene.join("grip.json"))
            .arg("--garment")
            .arg(scene.join("garment.json"))
            .arg("--out")
            .arg(&out)
            .env("DRAPE_CACHE", dir.join("cache"))
            .output()
            .unwrap()
    };
    assert!(run("left.png", "right.png").status.success());
    let listing = || {
        let mut names: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        names
    };
    let (before, json) = (listing(), std::fs::read(out.join("estimate.json")).unwrap());
    // Swapped images are refused: the first run's files stay as they were.
    let refused = run("right.png", "left.png");
    assert_eq!(refused.status.code(), Some(2));
    assert_eq!(listing(), before);
    assert_eq!(std::fs::read(out.join("estimate.json")).unwrap(), json);
    // And no staging folder is left beside the output folder.
    let left_over: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.contains("partial"))
        .collect();
    assert!(left_over.is_empty(), "{left_over:?}");
}

#[test]
fn an_episode_refuses_bad_input_before_it_simulates() {
    let tmp = temp_dir("episode");
    let dir = tmp.path();
    let out = dir.join("episode").display().to_string();
    assert_refused(&["episode", "--hold", "node:99", "--out", &out], "node:99");
    assert_refused(
        &["episode", "--material", "rubber", "--out", &out],
        "rubber",
    );
    assert_refused(
        &["episode", "--max-grasps", "0", "--out", &out],
        "--max-grasps 0",
    );
    assert!(!dir.join("episode").exists(), "an episode began");
    // An output folder that cannot be made: a file stands in its place.
    let file = dir.join("a-file");
    std::fs::write(&file, "").unwrap();
    let file = file.display().to_string();
    assert_refused(&["episode", "--out", &file], "is a file");
}

#[test]
fn a_value_given_twice_is_refused_not_overwritten() {
    let tmp = temp_dir("given-twice");
    let dir = tmp.path();
    let garment = dir.join("g.json").display().to_string();
    // The later --size would win silently (a size meant for another name).
    assert_refused(
        &[
            "garment",
            "--style",
            "pullover",
            "--size",
            "trunk_width_m=0.5",
            "--size",
            "trunk_width_m=0.6",
            "--out",
            &garment,
        ],
        "--size trunk_width_m is given twice (0.5 and 0.6)",
    );
    assert!(!dir.join("g.json").exists());
    // Both camera_info files to one path: the right one overwrote the left.
    let scene = copy_scene(dir);
    let rig = scene.join("rig.json").display().to_string();
    let same = format!("{0},{0}", dir.join("cam.yaml").display());
    assert_refused(
        &["rig", "convert", &rig, "--to", "ros", "--out", &same],
        "the left and right camera_info files must differ",
    );
    let three = format!("{0}/a.yaml,{0}/b.yaml,{0}/c.yaml", dir.display());
    assert_refused(
        &["rig", "convert", &rig, "--to", "ros", "--out", &three],
        "--to ros writes two files",
    );
    assert!(!dir.join("cam.yaml").exists() && !dir.join("a.yaml").exists());
}

#[test]
fn points_in_a_world_the_rig_has_not_are_refused() {
    // Points triangulated with a rig in a world, projected with one whose
    // world is its left camera's frame, came out in the wrong place.
    let tmp = temp_dir("points-world");
    let dir = tmp.path();
    let scene = copy_scene(dir);
    let yaml = dir.join("stereo.yml").display().to_string();
    let rig = scene.join("rig.json").display().to_string();
    let (code, _, stderr) = drape_exit(&["rig", "convert", &rig, "--to", "opencv", "--out", &yaml]);
    assert_eq!(code, Some(0), "{stderr}");
    let points = dir.join("points.json");
    std::fs::write(
        &points,
        r#"{"format": "drape.points/1", "frame": "world", "world_is_left_camera": false,
            "points": [{"xyz": [-1.02, -1.09, 0.56]}]}"#,
    )
    .unwrap();
    let points = points.display().to_string();
    let out = dir.join("pairs.json").display().to_string();
    assert_refused(
        &[
            "rig", "project", "--rig", &yaml, "--points", &points, "--out", &out,
        ],
        "the points are in a world, but this rig has no world pose",
    );
    // With the rig of their world they project.
    let (code, _, stderr) = drape_exit(&[
        "rig", "project", "--rig", &rig, "--points", &points, "--out", &out,
    ]);
    assert_eq!(code, Some(0), "{stderr}");
}

#[test]
fn a_negative_number_names_its_option() {
    // Was "unexpected argument '-0' found": the value read as a flag.
    assert_refused(
        &["grasp", "--scene", ".", "--jaw-depth", "-0.1"],
        "--jaw-depth -0.1: give a depth from 0 to 0.2 m",
    );
    assert_refused(
        &["estimate", "--scene", ".", "--shapes", "-1"],
        "invalid value '-1' for '--shapes",
    );
    let garment = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/scene_pullover_node10/garment.json"
    );
    assert_refused(
        &[
            "scene",
            "--garment",
            garment,
            "--hold",
            "node:1",
            "--out",
            "s",
            "--max-seconds",
            "-1",
        ],
        "--max-seconds -1: give a positive number of seconds",
    );
}

#[test]
fn a_benchmark_of_nothing_is_refused() {
    // Was a bench.json and report.md of "0/0 caught", exit 0.
    let tmp = temp_dir("bench-nothing");
    let out = tmp.path().join("bench").display().to_string();
    for protocol in ["grasp", "episodes"] {
        assert_refused(
            &["bench", protocol, "--holds", "0", "--out", &out],
            "--holds 0: a benchmark of nothing; give at least 1",
        );
    }
    for flag in ["--seeds", "--threads"] {
        assert_refused(
            &["bench", "episodes", flag, "0", "--out", &out],
            &format!("{flag} 0: a benchmark of nothing; give at least 1"),
        );
        assert_refused(
            &["bench", "grasp", flag, "2", "--out", &out],
            &format!("{flag} is an option of `drape bench episodes`, not of grasp"),
        );
    }
    assert_refused(
        &[
            "bench", "episodes", "--holds", "2", "--seeds", "2", "--out", &out,
        ],
        "--holds is the older name of --seeds: give one of them",
    );
    assert!(!tmp.path().join("bench").exists());
}
