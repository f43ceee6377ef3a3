//! Bad input across commands, run as a user runs them: one line on stderr,
//! exit code 2, and no long run before an output path is found unusable.

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

mod common;

use common::temp_dir;

fn drape(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn assert_refused(args: &[&str], needle: &str) {
    let (code, stderr) = drape(args);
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
    let (_, stderr) = drape(&["predict", "--garment", "/nonexistent/g.json", "--out", "p"]);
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
    let (code, stderr) = drape(&["garment", "--style", "towel", "--out", &garment]);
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

    // A garment file with `szies`.
    let garment = dir.join("g.json");
    std::fs::write(
        &garment,
        rename_key(&read("garment.json"), "sizes", "szies"),
    )
    .unwrap();
    let garment = garment.display().to_string();
    assert_refused(
        &["predict", "--garment", &garment, "--out", &out],
        r#"g.json: unknown key "szies" (did you mean "sizes"?)"#,
    );

    // A rig file with `world_from_lef`.
    let rig = dir.join("rig.json");
    std::fs::write(
        &rig,
        rename_key(&read("rig.json"), "world_from_left", "world_from_lef"),
    )
    .unwrap();
    let rig = rig.display().to_string();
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
        &["episode", "--max-actions", "0", "--out", &out],
        "--max-actions 0",
    );
    assert!(!dir.join("episode").exists(), "an episode began");
    // An output folder that cannot be made: a file stands in its place.
    let file = dir.join("a-file");
    std::fs::write(&file, "").unwrap();
    let file = file.display().to_string();
    assert_refused(&["episode", "--out", &file], "is a file");
}
