//! `drape bench`'s options, run as a user runs them.

use std::process::Command;

mod common;

use common::temp_dir;

#[test]
fn the_paper_protocols_options_are_refused_by_the_others() {
    let tmp = temp_dir("bench");
    let out = tmp.path().join("out");
    for (protocol, flag) in [
        ("speed", "--ceiling"),
        ("hang", "--ceiling"),
        ("speed", "--ruffle"),
    ] {
        let result = Command::new(env!("CARGO_BIN_EXE_drape"))
            .args(["bench", protocol, "--out", &out.display().to_string(), flag])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(2), "{stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
        assert!(
            stderr.contains(&format!("{flag} is an option of `drape bench paper`")),
            "{stderr}"
        );
    }
    let scenes = Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(["bench", "speed", "--out", &out.display().to_string()])
        .args(["--scenes", &out.display().to_string()])
        .output()
        .unwrap();
    assert_eq!(scenes.status.code(), Some(2));
    assert!(!out.join("bench.json").exists(), "nothing ran");
}
