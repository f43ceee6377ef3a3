//! Estimate files, `drape.estimate/1`: what Section IV found in one stereo
//! pair.
//!
//! ```json
//! {"format": "drape.estimate/1", "procedure": "extended",
//!  "decision": {"state": 13, "held": "node:13", "index": 12, "mirrored": false,
//!               "confidence": 0.93, "reason": "left and right views agree",
//!               "next": {"agreement": "agreed", "kind": "target_part",
//!                        "part": "left_shoulder", "node": 1,
//!                        "pixels": [[u, v], [u, v]]}},
//!  "views": {"left": {"grip_px": [u, v], "region_pixels": n, "no_region": null,
//!                     "chosen": 0,
//!                     "candidates": [{"index": 12, "held": "node:13",
//!                                     "mirrored": false, "dropped": null,
//!                                     "length_ratio": 1.02,
//!                                     "adjustment": {"shift_px": -3.0,
//!                                                    "width_ratio_left": 0.97,
//!                                                    "width_ratio_right": 1.04},
//!                                     "r": 1.91, "edge_depth_error_m": 0.031,
//!                                     "next_point": {"pixel": [u, v], "kind": ...},
//!                                     "consistency": {"iou": 0.88, "consistent": true,
//!                                                     "waived": false}},
//!                                    ...]},
//!            "right": {...}},
//!  "further_looks": [{"left": {...}, "right": {...}}, ...],
//!  "timing_s": {"observed_region": 0.001, ...},
//!  "warnings": ["2 of 59 predicted states did not converge (...)", ...],
//!  "inputs": {...}}
//! ```
//!
//! `state` is the held node (the first of the two for a hold between nodes;
//! `held` is the hold exactly), or `null` with `held`, `index`, `mirrored`
//! and `next` when there is no decision, and `reason` says why. `next` is
//! the point to hold next in both views: `"agreement": "agreed"`, with its
//! kind (`target_part` with `part` and `node`, or `lowest_point`) and a
//! pixel per view (`null` in a view that did not reach the state), or
//! `"agreement": "disagree"` with the `left` and `right` view's own points
//! when they name different ones. Candidates are ranked (by `r`, the overlap
//! ratio R, 0 to 2, in the paper's procedure; by the hold's posterior in the
//! extended one), dropped ones last; `dropped` says why a candidate was
//! dropped; `chosen` indexes `candidates`; `length_ratio` is `null` where
//! step 2 did not reach the candidate. `edge_depth_error_m` is the extended
//! procedure's stereo cue (metres; left view only, `null` elsewhere). Pixels
//! follow OpenCV (centre of the top-left pixel at (0, 0)); a value that does
//! not exist (the grip's pixel in a view that does not see it) is `null`.
//! `further_looks` holds the views of each look after the first, in the same
//! form, none chosen (empty for one stereo pair). `timing_s` is seconds per
//! step ([`drape_estimate::Timings`]). `warnings` lists, a sentence each,
//! what was doubtful about the inputs though the estimate was made (empty
//! when nothing was; optional on reading, for files written before it).
//! `inputs` records what the estimate was run on (file names, the prediction
//! set's source); its content is free.

use std::path::Path;

use drape_estimate::{StateEstimate, Timings};
use serde_json::{Map, Value, json};

use crate::file_error::{FileError, check_format, read_json, write_json};

/// The format tag.
pub const FORMAT: &str = "drape.estimate/1";

const VIEWS: [&str; 2] = ["left", "right"];

/// The JSON of an estimate, its timings and warnings; `inputs` is stored
/// under `"inputs"`.
pub fn estimate_to_value(
    estimate: &StateEstimate,
    timings: &Timings,
    warnings: &[String],
    inputs: Value,
) -> Value {
    let per_view = |pair: Value| -> Value {
        match pair {
            Value::Array(items) if items.len() == 2 => {
                Value::Object(VIEWS.iter().map(|v| v.to_string()).zip(items).collect())
            }
            other => other,
        }
    };
    let decision = &estimate.decision;
    let chosen = decision.chosen.as_ref();
    let views = per_view(serde_json::to_value(&estimate.views).expect("views serialise to JSON"));
    let further_looks: Vec<Value> = estimate
        .further_looks
        .iter()
        .map(|look| per_view(serde_json::to_value(look).expect("views serialise to JSON")))
        .collect();
    let timing: Map<String, Value> = timings
        .steps()
        .iter()
        .map(|&(step, seconds)| (step.to_string(), json!(seconds)))
        .collect();
    json!({
        "format": FORMAT,
        "procedure": estimate.procedure,
        "decision": {
            "state": chosen.and_then(|c| c.held.state()).map(|n| n.0),
            "held": chosen.map(|c| c.held),
            "index": chosen.map(|c| c.index),
            "mirrored": chosen.map(|c| c.mirror),
            "confidence": decision.confidence,
            "reason": decision.reason,
            "next": chosen.and_then(|c| c.next.as_ref()),
        },
        "views": views,
        "further_looks": further_looks,
        "timing_s": timing,
        "warnings": warnings,
        "inputs": inputs,
    })
}

/// Writes an estimate file.
pub fn write_estimate(
    path: impl AsRef<Path>,
    estimate: &StateEstimate,
    timings: &Timings,
    warnings: &[String],
    inputs: Value,
) -> Result<(), FileError> {
    write_json(
        path,
        &estimate_to_value(estimate, timings, warnings, inputs),
    )
}

/// Reads an estimate file and checks the keys scripts rely on: `format`,
/// `decision.state` (a node number or null), `decision.confidence`,
/// `decision.reason`, `views.left`, `views.right` (each with a list of
/// `candidates`), `timing_s`, and `warnings` if present.
pub fn read_estimate(path: impl AsRef<Path>) -> Result<Value, FileError> {
    let path = path.as_ref();
    let value = read_json(path)?;
    check_format(path, &value, FORMAT)?;
    let object = |v: &Value, field: &str| -> Result<Map<String, Value>, FileError> {
        v.as_object()
            .cloned()
            .ok_or_else(|| FileError::field(path, field, "missing or not an object"))
    };
    let decision = object(value.get("decision").unwrap_or(&Value::Null), "decision")?;
    match decision.get("state") {
        Some(Value::Null) => {}
        Some(s) if s.as_u64().is_some_and(|n| n >= 1) => {}
        _ => {
            return Err(FileError::field(
                path,
                "decision.state",
                "missing, or neither a node number (1-based) nor null",
            ));
        }
    }
    if !decision.get("confidence").is_some_and(Value::is_number) {
        return Err(FileError::field(
            path,
            "decision.confidence",
            "missing or not a number",
        ));
    }
    if !decision.get("reason").is_some_and(Value::is_string) {
        return Err(FileError::field(
            path,
            "decision.reason",
            "missing or not a string",
        ));
    }
    let views = object(value.get("views").unwrap_or(&Value::Null), "views")?;
    for view in VIEWS {
        let field = format!("views.{view}");
        let v = object(views.get(view).unwrap_or(&Value::Null), &field)?;
        if !v.get("candidates").is_some_and(Value::is_array) {
            return Err(FileError::field(
                path,
                &format!("{field}.candidates"),
                "missing or not a list",
            ));
        }
    }
    object(value.get("timing_s").unwrap_or(&Value::Null), "timing_s")?;
    let strings = |w: &Value| w.as_array().is_some_and(|a| a.iter().all(Value::is_string));
    if value.get("warnings").is_some_and(|w| !strings(w)) {
        return Err(FileError::field(
            path,
            "warnings",
            "not a list of sentences",
        ));
    }
    Ok(value)
}
