//! Helpers of the tests that run `drape` as a user runs it.

use std::process::Command;

use tempfile::TempDir;

/// Runs `drape` with `args`: whether it succeeded, its stdout and stderr.
#[allow(dead_code)]
pub fn drape(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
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
