//! Speed stages of Section III: the prediction set of the default pullover.

use std::time::Instant;

use drape_garment::{GarmentSpec, Style};
use drape_physics::spring_model::HangParams;
use drape_predict::cloth_model::CLOTH_MODEL_EDGE_M;
use drape_predict::{Holds, PredictionModel, PredictionSet, predict, predict_shapes};

use crate::{BenchError, Timing, time_runs};

/// `prediction_set` (20 states, one thread), `prediction_set_parallel`
/// (rayon's threads), `prediction_set_midpoints` (nodes and midpoints,
/// one thread) and `prediction_set_8_lifts` (nodes, 8 lifts each, one
/// thread); `prediction_set_cloth_model`: the cloth model's set, nodes
/// and midpoints, one thread per core, timed once with no warm-up (it takes
/// minutes). Also that set, for the estimate's stages.
pub fn stages(runs: usize) -> Result<(Vec<(String, Timing)>, PredictionSet), BenchError> {
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let failed = |e: drape_predict::PredictError| BenchError::Stage {
        stage: "prediction_set".into(),
        reason: e.to_string(),
    };
    predict(&spec, Holds::Nodes, false).map_err(failed)?;
    let start = Instant::now();
    let cloth = drape_world::hanging_shapes_at(CLOTH_MODEL_EDGE_M);
    let cloth_set = drape_predict::Predictor::from(PredictionModel::Cloth)
        .predict(&spec, Holds::NodesAndMidpoints, &cloth)
        .map_err(|e| BenchError::Stage {
            stage: "prediction_set_cloth_model".into(),
            reason: e.to_string(),
        })?;
    let cloth_timing = Timing::from_samples(vec![start.elapsed().as_secs_f64()]);
    let stages = vec![
        (
            "prediction_set".into(),
            time_runs(runs, || predict(&spec, Holds::Nodes, false)),
        ),
        (
            "prediction_set_parallel".into(),
            time_runs(runs, || predict(&spec, Holds::Nodes, true)),
        ),
        (
            "prediction_set_midpoints".into(),
            time_runs(runs, || predict(&spec, Holds::NodesAndMidpoints, false)),
        ),
        (
            // Several rest shapes per hold: 8 lifts at each of the 12
            // holds solved (the 8 others are their mirrors), one thread.
            "prediction_set_8_lifts".into(),
            time_runs(runs, || {
                predict_shapes(&spec, Holds::Nodes, &HangParams::default(), 8, false)
            }),
        ),
        ("prediction_set_cloth_model".into(), cloth_timing),
    ];
    Ok((stages, cloth_set))
}
