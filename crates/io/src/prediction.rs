//! Prediction files, `drape.prediction/1`: a prediction set with the garment
//! it came from, so it can be cached and reloaded.
//!
//! ```json
//! {"format": "drape.prediction/1", "garment": {garment file},
//!  "states": [{"state": 1, "held": "node:1", "nodes": [[x, y, z], ...],
//!              "mirror_nodes": [...], "share": 1.0, "diagnostics": {...},
//!              "surface": {"vertices": [[x, y, z], ...], "triangles": [[a, b, c], ...]}},
//!             ...]}
//! ```
//!
//! Nodes are in the first gripper's frame, metres, node k at index k − 1.
//! A hold may have several states: shapes the garment may take there (the
//! spring model's lifts, the cloth model's variants), which the estimate
//! matches each on its own; `share` is the share of the hold's tries that
//! came to the state, a prior over the hold's shapes (1 when absent).
//! `surface` is there when the prediction model has a finer surface than
//! the nodes (the cloth model's mesh): vertices in the same frame, triangles
//! as 0-based vertex indices.
//! `state` is the held node; for a hold between nodes it is the first of
//! the two, and `held` tells the hold exactly.

use std::path::Path;

use drape_garment::{GarmentModel, HoldSpec};
use drape_geom::Point3;
use drape_physics::spring_model::SolveDiagnostics;
use drape_predict::{PredictedState, PredictionSet, Surface};
use serde_json::{Value, json};

use crate::file_error::{FileError, check_format, known_keys, read_json, write_json};
use crate::garment::{garment_from_value, garment_to_value};

/// The format tag.
pub const FORMAT: &str = "drape.prediction/1";

/// The JSON of a prediction set.
pub fn prediction_to_value(set: &PredictionSet) -> Value {
    let points = |nodes: &[Point3]| {
        nodes
            .iter()
            .map(|p| json!([p.x, p.y, p.z]))
            .collect::<Vec<_>>()
    };
    let states: Vec<Value> = set
        .states
        .iter()
        .map(|s| {
            let state = match s.held {
                HoldSpec::Node(n) | HoldSpec::Mid(n, _) => json!(n.0),
                HoldSpec::Uv(_) => Value::Null,
            };
            let mut value = json!({
                "state": state,
                "held": s.held.to_string(),
                "nodes": points(&s.nodes),
                "mirror_nodes": points(&s.depth_mirror()),
                "share": s.share,
                "diagnostics": {
                    "iterations": s.diagnostics.iterations,
                    "final_iterations": s.diagnostics.final_iterations,
                    "residual_relative": s.diagnostics.residual_relative,
                    "converged": s.diagnostics.converged,
                },
            });
            if let Some(surface) = &s.surface {
                value["surface"] = json!({
                    "vertices": points(&surface.vertices),
                    "triangles": surface.triangles,
                });
            }
            value
        })
        .collect();
    json!({"format": FORMAT, "garment": garment_to_value(&set.garment), "states": states})
}

/// Writes a prediction file.
pub fn write_prediction(path: impl AsRef<Path>, set: &PredictionSet) -> Result<(), FileError> {
    write_json(path, &prediction_to_value(set))
}

/// The top-level keys of a prediction file.
const KEYS: [&str; 3] = ["format", "garment", "states"];
/// The keys of a state.
const STATE_KEYS: [&str; 7] = [
    "state",
    "held",
    "nodes",
    "mirror_nodes",
    "share",
    "diagnostics",
    "surface",
];
/// The keys of a state's `diagnostics`.
const DIAGNOSTICS_KEYS: [&str; 4] = [
    "iterations",
    "final_iterations",
    "residual_relative",
    "converged",
];
/// The keys of a state's `surface`.
const SURFACE_KEYS: [&str; 2] = ["vertices", "triangles"];

/// Reads and validates a prediction file.
pub fn read_prediction(path: impl AsRef<Path>) -> Result<PredictionSet, FileError> {
    let path = path.as_ref();
    let value = read_json(path)?;
    known_keys(path, &value, "", &KEYS)?;
    check_format(path, &value, FORMAT)?;
    let garment = garment_from_value(
        path,
        value
            .get("garment")
            .ok_or_else(|| FileError::field(path, "garment", "missing"))?,
    )?;
    let model = GarmentModel::build(&garment)
        .map_err(|e| FileError::field(path, "garment", e.to_string()))?;
    let states = value
        .get("states")
        .and_then(Value::as_array)
        .ok_or_else(|| FileError::field(path, "states", "missing or not a list"))?;
    if states.is_empty() {
        return Err(FileError::field(
            path,
            "states",
            "is empty; a prediction set has a state per hold",
        ));
    }
    let mut out = Vec::with_capacity(states.len());
    for (k, s) in states.iter().enumerate() {
        out.push(state_of(path, k, s, &model)?);
    }
    Ok(PredictionSet {
        garment,
        states: out,
    })
}

/// The file's `k`-th state `s`, of a prediction of `model`.
fn state_of(
    path: &Path,
    k: usize,
    s: &Value,
    model: &GarmentModel,
) -> Result<PredictedState, FileError> {
    let field = |name: &str| format!("states[{k}].{name}");
    known_keys(path, s, &format!("states[{k}]"), &STATE_KEYS)?;
    if let Some(d) = s.get("diagnostics") {
        known_keys(path, d, &field("diagnostics"), &DIAGNOSTICS_KEYS)?;
    }
    if let Some(surface) = s.get("surface") {
        known_keys(path, surface, &field("surface"), &SURFACE_KEYS)?;
    }
    let held = held_of(path, s, &field("held"), model)?;
    let nodes = nodes_of(path, s, &field("nodes"), model)?;
    let surface = s
        .get("surface")
        .map(|surface| {
            surface_of(surface).map_err(|why| FileError::field(path, &field("surface"), why))
        })
        .transpose()?;
    let diagnostics = diagnostics_of(s.get("diagnostics"));
    let share = match s.get("share") {
        None => 1.0,
        Some(v) => v
            .as_f64()
            .filter(|w| *w > 0.0 && *w <= 1.0)
            .ok_or_else(|| {
                FileError::field(path, &field("share"), "must be a number above 0, at most 1")
            })?,
    };
    Ok(PredictedState {
        held,
        nodes,
        surface,
        share,
        diagnostics,
    })
}

/// A state's `held` (named `field` in errors), a hold on `model`.
fn held_of(
    path: &Path,
    s: &Value,
    field: &str,
    model: &GarmentModel,
) -> Result<HoldSpec, FileError> {
    let held: HoldSpec = s
        .get("held")
        .and_then(Value::as_str)
        .ok_or_else(|| FileError::field(path, field, "missing"))?
        .parse()
        .map_err(|e: String| FileError::field(path, field, e))?;
    held.weights(model)
        .map_err(|e| FileError::field(path, field, e))?;
    Ok(held)
}

/// A state's `nodes` (named `field` in errors): one point per node of `model`.
fn nodes_of(
    path: &Path,
    s: &Value,
    field: &str,
    model: &GarmentModel,
) -> Result<Vec<Point3>, FileError> {
    let nodes = s
        .get("nodes")
        .and_then(Value::as_array)
        .ok_or_else(|| FileError::field(path, field, "missing or not a list"))?;
    if nodes.len() != model.nodes.len() {
        return Err(FileError::field(
            path,
            field,
            format!(
                "has {} nodes; the {} has {}",
                nodes.len(),
                model.style,
                model.nodes.len()
            ),
        ));
    }
    points_of(nodes)
        .ok_or_else(|| FileError::field(path, field, "each node must be [x, y, z] in metres"))
}

/// A state's solver diagnostics `d`: what is absent or not a number reads as
/// none done (no iterations, residual NaN, not converged).
fn diagnostics_of(d: Option<&Value>) -> SolveDiagnostics {
    let number = |name: &str| d.and_then(|d| d.get(name)).and_then(Value::as_f64);
    SolveDiagnostics {
        iterations: number("iterations").unwrap_or(0.0) as usize,
        final_iterations: number("final_iterations").unwrap_or(0.0) as usize,
        residual_relative: number("residual_relative").unwrap_or(f64::NAN),
        converged: d
            .and_then(|d| d.get("converged"))
            .and_then(Value::as_bool)
            .unwrap_or(false),
    }
}

/// `[[x, y, z], ...]` as points, each coordinate finite.
pub(crate) fn points_of(values: &[Value]) -> Option<Vec<Point3>> {
    values
        .iter()
        .map(|p| match p.as_array().map(Vec::as_slice) {
            Some([x, y, z]) => {
                let [x, y, z] = [x.as_f64()?, y.as_f64()?, z.as_f64()?];
                [x, y, z]
                    .iter()
                    .all(|c| c.is_finite())
                    .then(|| Point3::new(x, y, z))
            }
            _ => None,
        })
        .collect()
}

/// A state's `surface`, or why it is malformed.
fn surface_of(value: &Value) -> Result<Surface, String> {
    let vertices = value
        .get("vertices")
        .and_then(Value::as_array)
        .and_then(|v| points_of(v))
        .ok_or("vertices must be a list of [x, y, z] in metres")?;
    let triangles = value
        .get("triangles")
        .and_then(Value::as_array)
        .and_then(|ts| {
            ts.iter()
                .map(|t| match t.as_array().map(Vec::as_slice) {
                    Some([a, b, c]) => {
                        let corners = [a.as_u64()?, b.as_u64()?, c.as_u64()?];
                        corners
                            .iter()
                            .all(|&i| (i as usize) < vertices.len())
                            .then(|| corners.map(|i| i as usize))
                    }
                    _ => None,
                })
                .collect::<Option<Vec<[usize; 3]>>>()
        })
        .ok_or_else(|| {
            format!(
                "triangles must be a list of [a, b, c], each a vertex index below {}",
                vertices.len()
            )
        })?;
    if triangles.is_empty() {
        return Err("has no triangles".into());
    }
    Ok(Surface {
        vertices,
        triangles,
    })
}
