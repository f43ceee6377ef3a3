//! The estimator's decisions on recorded looks of the cell, pinned.
//!
//! `tests/data/decisions` holds 24 scenes of the benchmark (12 holds per
//! material, nodes and midpoints), each with its first look and the look
//! after the gripper turned the garment, and per material the garment as
//! measured and the twin garment's shapes (the ceiling's set, coarse nodes
//! only). Every look is estimated with the spring model's default set of
//! the measured garment and with the twin set, by the extended procedure
//! on one look and on two, and by the paper's. Each decision and its
//! confidence is compared with `decisions.json`.
//!
//! A change that moves a decision fails here until the record is made again
//! on purpose, in the commit that says why:
//! `REGENERATE=1 cargo test -p drape-estimate --test decisions`. The looks
//! themselves are made by the `decision_fixtures` example of `drape-bench`
//! (`tests/data/decisions/README.md`).

use std::path::{Path, PathBuf};

use drape_estimate::{EstimateParams, Estimator, Observation, Procedure};
use drape_garment::GarmentModel;
use drape_predict::{Holds, PredictionSet, Predictor, no_cloth_simulation};
use serde_json::{Value, json};

/// The runs: their name, procedure and number of looks.
const RUNS: [(&str, Procedure, usize); 3] = [
    ("extended", Procedure::Extended, 1),
    ("paper", Procedure::Paper, 1),
    ("two_looks", Procedure::Extended, 2),
];

/// A confidence that moves by more than this is a moved decision: the
/// controller's thresholds read it.
const CONFIDENCE_TOLERANCE: f64 = 0.005;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/decisions")
}

/// The scenes of a material's folder, by name: both looks of each.
fn looks_of(material: &Path) -> Vec<(String, Vec<Observation>)> {
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(material)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    scenes.sort();
    scenes
        .into_iter()
        .map(|dir| {
            let look = |d: &Path| drape_io::look::read_look(d).unwrap();
            let name = dir
                .file_name()
                .unwrap()
                .to_string_lossy()
                .replacen('_', ":", 1);
            (name, vec![look(&dir), look(&dir.join("look_2"))])
        })
        .collect()
}

/// Every decision on one material's scenes: per set and run, per scene.
fn decisions_of(material: &str) -> Vec<Value> {
    let dir = fixtures().join(material);
    let garment = drape_io::garment::read_garment(dir.join("garment.json")).unwrap();
    let model = GarmentModel::build(&garment).unwrap();
    let spring = Predictor::default()
        .predict(&garment, Holds::NodesAndMidpoints, &no_cloth_simulation)
        .unwrap();
    let twins = drape_io::prediction::read_prediction(dir.join("twins.json")).unwrap();
    let scenes = looks_of(&dir);
    assert_eq!(scenes.len(), 12, "{}", dir.display());
    let sets: [(&str, PredictionSet); 2] = [("spring", spring), ("twins", twins)];
    let mut decisions = Vec::new();
    for (set_name, set) in &sets {
        for (run, procedure, looks) in RUNS {
            let params = EstimateParams {
                procedure,
                ..Default::default()
            };
            let mut estimator = Estimator::new(set.clone(), model.clone(), params).unwrap();
            for (hold, observations) in &scenes {
                let estimate = estimator.estimate(&observations[..looks]).unwrap();
                let decision = &estimate.decision;
                decisions.push(json!({
                    "material": material,
                    "hold": hold,
                    "set": set_name,
                    "run": run,
                    "state": decision.chosen.as_ref().map(|c| c.held.to_string()),
                    "confidence": (decision.confidence * 1000.0).round() / 1000.0,
                }));
            }
        }
    }
    decisions
}

/// One decision as a line: where, and what was decided.
fn line(d: &Value) -> String {
    format!(
        "{} {} {} {}: {} ({})",
        d["material"].as_str().unwrap_or("?"),
        d["hold"].as_str().unwrap_or("?"),
        d["set"].as_str().unwrap_or("?"),
        d["run"].as_str().unwrap_or("?"),
        d["state"].as_str().unwrap_or("none"),
        d["confidence"]
    )
}

#[test]
fn the_estimator_decides_the_recorded_looks_as_recorded() {
    let decisions: Vec<Value> = std::thread::scope(|scope| {
        let runs = ["stiff", "soft"].map(|m| scope.spawn(move || decisions_of(m)));
        runs.into_iter().flat_map(|r| r.join().unwrap()).collect()
    });
    let record = fixtures().join("decisions.json");
    if std::env::var_os("REGENERATE").is_some() {
        let file = json!({"format": "drape.decisions/1", "decisions": decisions});
        let text = serde_json::to_string_pretty(&file).unwrap() + "\n";
        std::fs::write(&record, text).unwrap();
        return;
    }
    let recorded: Value = serde_json::from_str(&std::fs::read_to_string(&record).unwrap()).unwrap();
    let recorded = recorded["decisions"].as_array().unwrap();
    assert_eq!(recorded.len(), decisions.len(), "the record's decisions");
    let moved: Vec<String> = (recorded.iter().zip(&decisions))
        .filter(|(was, now)| {
            let confidence = |d: &Value| d["confidence"].as_f64();
            let near = match (confidence(was), confidence(now)) {
                (Some(a), Some(b)) => (a - b).abs() <= CONFIDENCE_TOLERANCE,
                _ => false,
            };
            let decided =
                |d: &Value| ["material", "hold", "set", "run", "state"].map(|k| d[k].clone());
            decided(was) != decided(now) || !near
        })
        .map(|(was, now)| format!("  recorded {}\n  now      {}", line(was), line(now)))
        .collect();
    assert!(
        moved.is_empty(),
        "{} of {} decisions moved:\n{}\nIf the change means to move them, record them again with \
         `REGENERATE=1 cargo test -p drape-estimate --test decisions` and say why in the commit.",
        moved.len(),
        decisions.len(),
        moved.join("\n")
    );
}
