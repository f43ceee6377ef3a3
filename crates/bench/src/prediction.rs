//! Speed stages of Section III: the prediction set of the default pullover.

use drape_garment::{GarmentSpec, Style};
use drape_io::prediction_cache::PredictionModel;
use drape_predict::{Holds, predict};

use crate::{BenchError, Timing, time_runs};

/// `prediction_set` (20 states, one thread), `prediction_set_parallel`
/// (rayon's threads) and `prediction_set_midpoints` (nodes and midpoints,
/// one thread); `prediction_set_cloth_model`: the cloth model's set, nodes
/// and midpoints, one thread per core, timed once (it takes half a minute).
pub fn stages(runs: usize) -> Result<Vec<(String, Timing)>, BenchError> {
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let failed = |e: drape_predict::PredictError| BenchError::Stage {
        stage: "prediction_set".into(),
        reason: e.to_string(),
    };
    predict(&spec, Holds::Nodes, false).map_err(failed)?;
    Ok(vec![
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
            "prediction_set_cloth_model".into(),
            time_runs(1, || {
                PredictionModel::Cloth.predict(&spec, Holds::NodesAndMidpoints)
            }),
        ),
    ])
}
