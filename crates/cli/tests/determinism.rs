//! A scene by seed and an estimate are the same bytes on every run and at
//! every thread count (rayon's `RAYON_NUM_THREADS`).

use std::path::Path;
use std::process::Command;

mod common;

use common::{coarse_scene_args, temp_dir};

/// Runs `drape args` on `threads` threads; panics unless it succeeds.
fn drape(args: &[&str], threads: usize, cache: &Path) {
    let out = Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .env("DRAPE_CACHE", cache)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Every file of `dir` (and its folders), by relative path, with its bytes;
/// an `estimate.json` without its `timing_s`, the one thing that varies.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(folder) = stack.pop() {
        for entry in std::fs::read_dir(&folder).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            let name = path.strip_prefix(dir).unwrap().display().to_string();
            let mut bytes = std::fs::read(&path).unwrap();
            if name.ends_with("estimate.json") {
                let mut value: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
                value.as_object_mut().unwrap().remove("timing_s");
                bytes = value.to_string().into_bytes();
            }
            files.push((name, bytes));
        }
    }
    files.sort();
    files
}

#[test]
fn a_scene_and_its_estimate_are_the_same_bytes_on_one_thread_and_on_two() {
    let tmp = temp_dir("determinism-scene");
    let dir = tmp.path();
    // Each run in the same paths from nothing (the estimate records its
    // input paths and whether the cache held the set).
    let cache = dir.join("cache");
    let out = dir.join("scene");
    let garment = dir.join("towel.json").display().to_string();
    let s = out.display().to_string();
    let mut runs = Vec::new();
    for threads in [1, 2] {
        for path in [&cache, &out] {
            let _ = std::fs::remove_dir_all(path);
        }
        drape(
            &["garment", "--style", "towel", "--out", &garment],
            1,
            &cache,
        );
        drape(
            &coarse_scene_args(&garment, &s, &["--seed", "3"]),
            threads,
            &cache,
        );
        drape(&["estimate", "--scene", &s], threads, &cache);
        runs.push(contents(&out));
    }
    assert!(
        runs[0]
            .iter()
            .any(|(name, _)| name.ends_with("estimate.json"))
    );
    assert!(
        runs[0].len() > 6,
        "{:?}",
        runs[0].iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for (a, b) in runs[0].iter().zip(&runs[1]) {
        assert!(a == b, "{} differs", a.0);
    }
    assert_eq!(runs[0].len(), runs[1].len());
}
