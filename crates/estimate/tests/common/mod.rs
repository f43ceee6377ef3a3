//! What the estimate's integration tests share: the default pullover's
//! prediction set (node states), made once, and the colours its synthetic
//! images are painted in.

use std::sync::OnceLock;

use drape_garment::{GarmentModel, GarmentSpec, Style};
use drape_predict::{Holds, PredictionSet, predict};
use image::Rgb;

/// The garment's colour in synthetic images.
pub const CLOTH: Rgb<u8> = Rgb([190, 70, 60]);
/// The background's.
pub const BACKGROUND: Rgb<u8> = Rgb([60, 110, 170]);

/// The default pullover and its prediction set of node states.
pub fn pullover() -> &'static (GarmentModel, PredictionSet) {
    static SET: OnceLock<(GarmentModel, PredictionSet)> = OnceLock::new();
    SET.get_or_init(|| {
        let spec = GarmentSpec::with_defaults(Style::Pullover);
        (
            GarmentModel::build(&spec).unwrap(),
            predict(&spec, Holds::Nodes, true).unwrap(),
        )
    })
}

/// Section IV on the `first` look and `further` ones, with an estimator
/// made for this call.
#[allow(dead_code)]
pub fn estimate_looks(
    first: &drape_estimate::Observation,
    further: &[drape_estimate::Observation],
    set: &PredictionSet,
    model: &GarmentModel,
    params: &drape_estimate::EstimateParams,
) -> Result<drape_estimate::StateEstimate, drape_estimate::EstimateError> {
    let looks: Vec<_> = std::iter::once(first).chain(further).cloned().collect();
    drape_estimate::Estimator::new(set.clone(), model.clone(), params.clone())?.estimate(&looks)
}

/// Section IV on one look.
#[allow(dead_code)]
pub fn estimate(
    look: &drape_estimate::Observation,
    set: &PredictionSet,
    model: &GarmentModel,
    params: &drape_estimate::EstimateParams,
) -> Result<drape_estimate::StateEstimate, drape_estimate::EstimateError> {
    estimate_looks(look, &[], set, model, params)
}
