//! The spring model fitted to the garment it predicts.
//!
//! A coarse model's few material parameters (how easily a spring shortens,
//! when it buckles, how stiff its hinges are) are not the cloth's measured
//! values: they stand for what twenty nodes cannot resolve. A user fits them
//! once to a handful of recorded hangs of their garment (node positions in
//! the grip frame, from markers or a labelled depth scan):
//! [`fit_hang_params`] searches them, in log space, for the least mean
//! shape distance ([`shape_distance`]) between the model's hangs and the
//! recorded ones.

use drape_garment::{GarmentModel, HoldSpec};
use drape_geom::{Point3, Pose, Real};
use drape_physics::spring_model::HangParams;
use rayon::prelude::*;

use crate::{PredictError, predict_state};

/// One recorded hang: where the garment was held, and its nodes in the grip
/// frame (node k at index k − 1), metres.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedHang {
    /// The hold.
    pub held: HoldSpec,
    /// Node positions, grip frame.
    pub nodes: Vec<Point3>,
}

/// The result of [`fit_hang_params`].
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationFit {
    /// The fitted parameters (the others as given).
    pub params: HangParams,
    /// The mean shape distance with the parameters given, metres.
    pub before_m: Real,
    /// And with the fitted ones.
    pub after_m: Real,
    /// How many times the hangs were solved.
    pub evaluations: usize,
}

/// The parameters fitted, as (name, get, set) over [`HangParams`].
type Knob = (
    &'static str,
    fn(&HangParams) -> Real,
    fn(&mut HangParams, Real),
);

/// The knobs: the compression ratio, the buckling strain, the bending scale.
pub const KNOBS: [Knob; 3] = [
    (
        "compression_ratio",
        |p| p.compression_ratio,
        |p, v| p.compression_ratio = v,
    ),
    (
        "buckling_strain",
        |p| p.buckling_strain,
        |p, v| p.buckling_strain = v,
    ),
    (
        "bending_scale",
        |p| p.bending_scale,
        |p, v| p.bending_scale = v,
    ),
];

/// The mean over `hangs` of the RMS node distance between the model's hang
/// at `params` and the recorded one, the nearer of the model's two depth
/// mirrors (a recording does not say which way the grip faced), metres.
pub fn shape_distance(
    model: &GarmentModel,
    params: &HangParams,
    hangs: &[RecordedHang],
) -> Result<Real, PredictError> {
    let distances: Vec<Real> = hangs
        .par_iter()
        .map(|hang| {
            let state = predict_state(model, hang.held, params)?;
            Ok(state.placed_distance(&Pose::identity(), &hang.nodes))
        })
        .collect::<Result<_, PredictError>>()?;
    Ok(distances.iter().sum::<Real>() / distances.len().max(1) as Real)
}

/// Fits the [`KNOBS`] of `start` to `hangs` by a compass search in log space:
/// each knob is scaled up and down by a factor that starts at 4 and halves
/// (in log) whenever no move improves, down to 1.1; every knob stays within
/// a factor of 100 of its start.
pub fn fit_hang_params(
    model: &GarmentModel,
    hangs: &[RecordedHang],
    start: &HangParams,
) -> Result<CalibrationFit, PredictError> {
    let before_m = shape_distance(model, start, hangs)?;
    let (mut best, mut best_m) = (*start, before_m);
    let mut evaluations = 1;
    let mut step = (4.0 as Real).ln();
    while step > (1.1 as Real).ln() {
        let mut improved = false;
        for (_, get, set) in KNOBS {
            for sign in [1.0, -1.0] {
                let mut trial = best;
                let value = get(&best) * (sign * step).exp();
                if !(1e-2..=1e2).contains(&(value / get(start))) {
                    continue;
                }
                set(&mut trial, value);
                let m = shape_distance(model, &trial, hangs)?;
                evaluations += 1;
                if m < best_m {
                    (best, best_m, improved) = (trial, m, true);
                    break;
                }
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    Ok(CalibrationFit {
        params: best,
        before_m,
        after_m: best_m,
        evaluations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use drape_garment::{GarmentSpec, Style};

    #[test]
    fn a_fit_recovers_the_shapes_of_known_parameters() {
        let model = GarmentModel::build(&GarmentSpec::with_defaults(Style::Towel)).unwrap();
        let truth = HangParams {
            bending_scale: 0.5,
            compression_ratio: 0.04,
            ..HangParams::default()
        };
        let hangs: Vec<RecordedHang> = [1, 4, 6, 11]
            .map(|n| HoldSpec::Node(drape_geom::NodeId(n)))
            .iter()
            .map(|&held| RecordedHang {
                held,
                nodes: predict_state(&model, held, &truth).unwrap().nodes,
            })
            .collect();
        let fit = fit_hang_params(&model, &hangs, &HangParams::default()).unwrap();
        assert!(fit.before_m > 0.01, "the start is off: {}", fit.before_m);
        assert!(
            fit.after_m < 0.1 * fit.before_m,
            "{} → {} m",
            fit.before_m,
            fit.after_m
        );
        assert!(
            (fit.params.bending_scale / truth.bending_scale).ln().abs() < 0.5,
            "{:?}",
            fit.params
        );
        // The truth itself scores nil.
        assert!(shape_distance(&model, &truth, &hangs).unwrap() < 1e-12);
    }
}
