//! Protocol `speed`: median wall time per stage, single thread.

use std::path::Path;

use serde_json::{Map, Value};

use crate::{BenchError, Outcome, Timing};

/// Runs every stage on one thread and tabulates the timings.
pub fn run(out: &Path) -> Result<Outcome, BenchError> {
    let mut stages: Vec<(String, Timing)> = Vec::new();
    let (prediction, cloth_set) = crate::prediction::stages(10)?;
    stages.extend(prediction);
    stages.extend(crate::camera::stages(5)?);
    stages.extend(crate::estimate::stages(15, &cloth_set)?);
    // Beside the library's estimate_640x480: the same pair from Python.
    let python = crate::python::stage(out, 15)?;
    if let crate::python::PythonStage::Timed(rows) = &python {
        stages.extend(rows.iter().cloned());
    }
    stages.extend(crate::world::stages(3)?);
    stages.extend(crate::episodes::speed_stages()?);
    let mut figures = Map::new();
    let mut table = String::from("| stage | median | min | max | runs |\n|---|---|---|---|---|\n");
    for (name, t) in &stages {
        figures.insert(name.clone(), serde_json::to_value(t).unwrap());
        table.push_str(&format!(
            "| {name} | {:.3} ms | {:.3} ms | {:.3} ms | {} |\n",
            t.median_s * 1e3,
            t.min_s * 1e3,
            t.max_s * 1e3,
            t.runs
        ));
    }
    if let crate::python::PythonStage::Skipped(why) = &python {
        figures.insert(
            "python_estimate_640x480".into(),
            serde_json::json!({ "skipped": why }),
        );
        table.push_str(&format!("\npython_estimate_640x480: skipped ({why}).\n"));
    }
    Ok(Outcome {
        figures: Value::Object(figures),
        report_md: table,
        summary: format!("speed: {} stages timed", stages.len()),
    })
}
