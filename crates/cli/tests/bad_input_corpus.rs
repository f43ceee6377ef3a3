//! The bad-input corpus (`tests/data/bad_input`, one folder per case, see
//! its README), each case run through the `drape` binary as a user runs
//! it: a refused case exits 2 with one line that says what is wrong and
//! leaves no output folder; an accepted one exits 0, prints its warning and
//! records it in its output file. Never a panic, never a silent success.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

mod common;

use common::temp_dir;

/// `tests/data`.
fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data")
}

/// One case: its arguments with `{case}`, `{data}` and `{out}` filled in.
struct Case {
    name: String,
    args: Vec<String>,
    out: PathBuf,
    spec: Value,
}

fn cases(scratch: &Path) -> Vec<Case> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(data().join("bad_input"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    dirs.into_iter()
        .map(|dir| {
            let name = dir.file_name().unwrap().to_string_lossy().into_owned();
            let text = std::fs::read_to_string(dir.join("case.json")).unwrap();
            let spec: Value = serde_json::from_str(&text).unwrap();
            let out = scratch.join(&name).join("out");
            let fill = |a: &Value| {
                a.as_str()
                    .unwrap()
                    .replace("{case}", &dir.display().to_string())
                    .replace("{data}", &data().display().to_string())
                    .replace("{out}", &out.display().to_string())
            };
            let args = spec["args"].as_array().unwrap().iter().map(fill).collect();
            Case {
                name,
                args,
                out,
                spec,
            }
        })
        .collect()
}

/// Runs the case; returns why it failed, if it did.
fn check(case: &Case, cache: &Path) -> Option<String> {
    std::fs::create_dir_all(case.out.parent().unwrap()).unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(&case.args)
        .env("DRAPE_CACHE", cache)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr).into_owned();
    let name = &case.name;
    let exit = case.spec["exit"].as_i64().unwrap() as i32;
    if run.status.code() != Some(exit) {
        return Some(format!(
            "{name}: exit {:?}, not {exit}: {stderr}",
            run.status.code()
        ));
    }
    if stderr.contains("panicked") {
        return Some(format!("{name}: panicked: {stderr}"));
    }
    if exit == 2 {
        let message = case.spec["message"].as_str().unwrap();
        if stderr.trim_end().lines().count() != 1 || !stderr.contains(message) {
            return Some(format!(
                "{name}: expected one line with {message:?}: {stderr}"
            ));
        }
        if case.out.exists() {
            return Some(format!("{name}: a refused run left {}", case.out.display()));
        }
        return None;
    }
    let warning = case.spec["warning"].as_str().unwrap();
    if !stderr.contains(&format!("drape: warning: {warning}")) {
        return Some(format!("{name}: warning {warning:?} not printed: {stderr}"));
    }
    let output = case.out.join(case.spec["output"].as_str().unwrap());
    let written: Value = serde_json::from_str(&std::fs::read_to_string(output).unwrap()).unwrap();
    // Recorded as a key of its own, or among the file's warnings.
    if let Some([key, value]) = case.spec["recorded"].as_array().map(Vec::as_slice) {
        let key = key.as_str().unwrap();
        return (&written[key] != value).then(|| format!("{name}: {key} is {}", written[key]));
    }
    let recorded = written["warnings"].as_array().is_some_and(|w| {
        w.iter()
            .any(|w| w.as_str().is_some_and(|w| w.contains(warning)))
    });
    (!recorded).then(|| format!("{name}: warning not in the output file: {written}"))
}

#[test]
fn every_case_of_the_corpus_is_refused_or_warned_as_it_says() {
    let tmp = temp_dir("corpus");
    let scratch = tmp.path();
    let cache = scratch.join("cache");
    let cases = cases(scratch);
    assert!(cases.len() >= 15, "{} cases", cases.len());
    let failures: Vec<String> = cases.iter().filter_map(|c| check(c, &cache)).collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
