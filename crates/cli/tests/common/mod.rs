//! Helpers of the tests that run `drape` as a user runs it.

use std::path::{Path, PathBuf};
use std::process::Command;

use tempfile::TempDir;

/// Runs `drape` with `args`: whether it succeeded, its stdout and stderr.
#[allow(dead_code)]
pub fn drape(args: &[&str]) -> (bool, String, String) {
    let (code, stdout, stderr) = drape_exit(args);
    (code == Some(0), stdout, stderr)
}

/// Runs `drape` with `args`: its exit code (`None` if a signal ended it),
/// its stdout and stderr.
#[allow(dead_code)]
pub fn drape_exit(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A fresh scratch folder named after `name`, removed with everything in it
/// when the value returned is dropped: keep it bound while the test uses it.
pub fn temp_dir(name: &str) -> TempDir {
    tempfile::Builder::new()
        .prefix(&format!("drape-cli-{name}-"))
        .tempdir()
        .unwrap()
}

/// Runs `drape` with `args` and the prediction cache in `cache`: its exit
/// code, and its stdout and stderr joined.
#[allow(dead_code)]
pub fn drape_cached(args: &[&str], cache: &Path) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(args)
        .env("DRAPE_CACHE", cache)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.code(), text)
}

/// The committed demo scene: the default pullover held at its left hem
/// corner.
#[allow(dead_code)]
pub fn scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/scene_pullover_node10")
}

/// A JSON file's value.
#[allow(dead_code)]
pub fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The arguments of `drape scene` with the garment file `garment` held at
/// `node:1` on a coarse (5 cm) mesh, into `out`, with `extra` options.
#[allow(dead_code)]
pub fn coarse_scene_args<'a>(garment: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let scene = [
        "scene",
        "--garment",
        garment,
        "--hold",
        "node:1",
        "--edge",
        "0.05",
        "--out",
        out,
    ];
    [&scene, extra].concat()
}

/// Runs `drape grasp` on the committed demo scene into `out`, with the
/// prediction cache in `cache`; asserts that it succeeds and returns its
/// stdout and stderr joined.
#[allow(dead_code)]
pub fn grasp_the_demo_scene(out: &Path, cache: &Path) -> String {
    let scene = scene().display().to_string();
    let (code, text) = drape_cached(
        &["grasp", "--scene", &scene, "--out", out.to_str().unwrap()],
        cache,
    );
    assert_eq!(code, Some(0), "{text}");
    text
}

/// Asserts that the grasp output folder `out` holds the estimate and the
/// figure of each view.
#[allow(dead_code)]
pub fn assert_grasp_outputs(out: &Path) {
    for file in ["estimate.json", "grasp_left.png", "grasp_right.png"] {
        assert!(out.join(file).exists(), "{file} missing");
    }
}
