//! `python_estimate_640x480` of `drape bench speed`: the `estimate_640x480`
//! pair estimated through the Python package (`python/`), its arrays
//! passed from NumPy, as a Python robot program calls it; and
//! `python_estimate_640x480.overhead`, per call the wall time Python
//! measured minus the library's own estimate inside that call (the
//! package's promise: at most 1 ms).
//!
//! Measured by running `python3` (or `$DRAPE_PYTHON`) on the pair and its
//! set written to a scratch folder of the output folder; where no Python
//! or no installed `drape` package is found, the rows are skipped and the
//! report says why.

use std::path::Path;
use std::process::Command;

use crate::{BenchError, Timing};

/// The script Python runs: reads the pair, warms the estimator up, then
/// times `runs` calls of `drape.estimate` on the arrays.
const SCRIPT: &str = r#"
import json, sys, time
try:
    import drape
except ImportError as e:
    print(json.dumps({"skipped": "the drape Python package is not installed (%s)" % e}))
    sys.exit(0)
folder, runs = sys.argv[1], int(sys.argv[2])
look = drape.read_scene(folder)
left, right, rig, grip = look.left, look.right, look.rig, look.world_from_grip
prediction = drape.Prediction.load(folder + "/prediction.json")
drape.estimate(left, right, rig, grip, prediction)
calls, library = [], []
for _ in range(runs):
    start = time.perf_counter()
    estimate = drape.estimate(left, right, rig, grip, prediction)
    calls.append(time.perf_counter() - start)
    library.append(estimate.seconds)
print(json.dumps({"calls": calls, "library": library}))
"#;

/// What the Python stage gave: its rows, or why there are none.
pub enum PythonStage {
    /// The call's and its overhead's timings.
    Timed(Vec<(String, Timing)>),
    /// Why it was not measured.
    Skipped(String),
}

/// Times the pair through Python, `runs` calls.
pub fn stage(out: &Path, runs: usize) -> Result<PythonStage, BenchError> {
    let python = std::env::var("DRAPE_PYTHON").unwrap_or_else(|_| "python3".into());
    let failed = |reason: String| BenchError::Stage {
        stage: "python_estimate_640x480".into(),
        reason,
    };
    let (look, set) = crate::estimate::pair_640x480()?;
    let dir = out.join("python_estimate_640x480");
    std::fs::create_dir_all(&dir).map_err(|e| failed(format!("{}: {e}", dir.display())))?;
    let file = |name: &str| dir.join(name);
    let written = (|| -> Result<(), String> {
        drape_io::image::write_png(file("left.png"), &look.images()[0])
            .map_err(|e| e.to_string())?;
        drape_io::image::write_png(file("right.png"), &look.images()[1])
            .map_err(|e| e.to_string())?;
        drape_io::rig::write_rig(file("rig.json"), look.rig(), true).map_err(|e| e.to_string())?;
        drape_io::pose::write_pose(file("grip.json"), look.world_from_grip())
            .map_err(|e| e.to_string())?;
        drape_io::prediction::write_prediction(file("prediction.json"), &set)
            .map_err(|e| e.to_string())
    })();
    let result = written.map_err(failed).map(|()| {
        let output = Command::new(&python)
            .args(["-c", SCRIPT, &dir.display().to_string(), &runs.to_string()])
            .output();
        match output {
            Err(e) => PythonStage::Skipped(format!("no Python ({python}: {e})")),
            Ok(output) if !output.status.success() => PythonStage::Skipped(format!(
                "{python} failed: {}",
                String::from_utf8_lossy(&output.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            )),
            Ok(output) => parse(&String::from_utf8_lossy(&output.stdout)),
        }
    });
    // The scratch folder is not an output.
    let _ = std::fs::remove_dir_all(&dir);
    result
}

fn parse(stdout: &str) -> PythonStage {
    let value: serde_json::Value = match serde_json::from_str(stdout.trim()) {
        Ok(value) => value,
        Err(e) => return PythonStage::Skipped(format!("unreadable timing from Python: {e}")),
    };
    if let Some(why) = value["skipped"].as_str() {
        return PythonStage::Skipped(why.to_string());
    }
    let numbers = |key: &str| -> Vec<f64> {
        value[key]
            .as_array()
            .map(|a| a.iter().filter_map(|v| v.as_f64()).collect())
            .unwrap_or_default()
    };
    let (calls, library) = (numbers("calls"), numbers("library"));
    if calls.is_empty() || calls.len() != library.len() {
        return PythonStage::Skipped("Python gave no timings".into());
    }
    let overhead: Vec<f64> = calls.iter().zip(&library).map(|(c, l)| c - l).collect();
    PythonStage::Timed(vec![
        (
            "python_estimate_640x480".into(),
            Timing::from_samples(calls),
        ),
        (
            "python_estimate_640x480.overhead".into(),
            Timing::from_samples(overhead),
        ),
    ])
}
