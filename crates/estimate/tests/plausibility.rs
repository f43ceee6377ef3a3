//! The estimator refuses inputs that do not belong together, and says what
//! is doubtful about those it takes.

use drape_camera::{StereoRig, StereoRigSpec};
use drape_estimate::overlay::synthetic_observation;
use drape_estimate::{EstimateError, EstimateParams, Estimator};
use drape_garment::{Sizes, Style};
use drape_geom::{Point3, Pose, Rotation, Vector3};
use drape_predict::Mirror;

mod common;

use common::{BACKGROUND, CLOTH, pullover};

/// The set with its garment's trunk width scaled by `scale`.
fn set_scaled(scale: f64) -> drape_predict::PredictionSet {
    let (model, set) = pullover();
    let mut set = set.clone();
    let width = model.sizes.get("trunk_width_m") * scale;
    set.garment.sizes = Sizes::new(Style::Pullover, &[("trunk_width_m".into(), width)]).unwrap();
    set
}

#[test]
fn a_set_of_other_sizes_is_refused_and_a_tape_measures_reading_is_not() {
    let (model, _) = pullover();
    let params = EstimateParams::default();
    let error = Estimator::new(set_scaled(1.2), model.clone(), params.clone())
        .err()
        .unwrap();
    assert!(
        matches!(&error, EstimateError::SizeMismatch { size, .. } if size == "trunk_width_m"),
        "{error}"
    );
    assert!(
        error.to_string().contains("give the set of this garment"),
        "{error}"
    );
    // 3 % off, as a tape measure reads: the same garment.
    assert!(Estimator::new(set_scaled(1.03), model.clone(), params).is_ok());
}

#[test]
fn unconverged_states_are_a_warning_when_few_and_refused_when_most() {
    let (model, set) = pullover();
    let params = EstimateParams::default();
    let mut some = set.clone();
    some.states[0].diagnostics.converged = false;
    let mut estimator = Estimator::new(some, model.clone(), params.clone()).unwrap();
    let grip = Pose::from_parts(
        Vector3::new(0.0, 0.0, 1.55).into(),
        Rotation::from_basis_unchecked(&[-Vector3::x(), Vector3::y(), -Vector3::z()]),
    );
    let rig = StereoRig::looking_at(
        &StereoRigSpec::default(),
        &Point3::new(0.0, -2.4, 0.95),
        &Point3::new(0.0, 0.0, 0.95),
        &Vector3::z(),
    )
    .unwrap();
    let look = synthetic_observation(
        &rig,
        set,
        model,
        grip,
        12,
        Mirror::AsSimulated,
        CLOTH,
        BACKGROUND,
    )
    .unwrap();
    assert!(estimator.warnings().is_empty(), "before any estimate");
    estimator.estimate(&[look]).unwrap();
    let of = set.states.len();
    assert_eq!(
        estimator.warnings(),
        [format!(
            "1 of {of} predicted states did not converge (node:1); their shapes may be wrong"
        )]
    );
    let mut most = set.clone();
    let half = of / 2 + 1;
    for state in &mut most.states[..half] {
        state.diagnostics.converged = false;
    }
    let error = Estimator::new(most, model.clone(), params).err().unwrap();
    assert!(
        error
            .to_string()
            .contains(&format!("{half} of {of} predicted states did not converge")),
        "{error}"
    );
}
