//! The benchmark's record, `bench.json` (`drape.bench/1`):
//!
//! ```json
//! {"format": "drape.bench/1", "machine": "...", "commit": "...",
//!  "<protocol>": {...}}
//! ```
//!
//! `machine` says what it ran on, `commit` what it ran, and the one key
//! named after the protocol (`hang`, `paper`, `grasp`, ...) holds its
//! figures, as the protocol's own code lays them out.

use std::path::Path;

use serde_json::{Map, Value, json};

use crate::file_error::{JsonLayout, write_json_file};

/// Writes `bench.json` at `path`: the figures of `protocol` run on
/// `machine` at `commit`. The error is the system's, for the benchmark to
/// name the file in its own.
pub fn write_bench(
    path: impl AsRef<Path>,
    machine: &str,
    commit: &str,
    protocol: &str,
    figures: Value,
) -> std::io::Result<()> {
    let mut bench = Map::new();
    bench.insert("format".into(), json!("drape.bench/1"));
    bench.insert("machine".into(), json!(machine));
    bench.insert("commit".into(), json!(commit));
    bench.insert(protocol.into(), figures);
    write_json_file(path, &Value::Object(bench), JsonLayout::Pretty)
}
