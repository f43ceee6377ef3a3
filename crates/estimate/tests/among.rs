//! `Estimator::estimate_among`: an estimator built once on the whole set,
//! asked among some of its states with other parameters, estimates exactly
//! as an estimator built on those states alone (its candidates' indices the
//! whole set's).

use std::path::Path;

use drape_camera::{StereoRig, StereoRigSpec};
use drape_estimate::{
    EstimateError, EstimateParams, Estimator, Observation, StateEstimate,
    overlay::synthetic_observation,
};
use drape_garment::{GarmentModel, HoldSpec, NodeId};
use drape_geom::{Point3, Pose, Real, Rotation, Vector3};
use drape_predict::{Holds, Mirror, PredictedState, PredictionSet, predict};

mod common;

use common::{BACKGROUND, CLOTH, pullover};

/// The states of `set` for which `among` is true, as a set of their own,
/// and each one's index in `set`.
fn subset(
    set: &PredictionSet,
    among: &impl Fn(&PredictedState) -> bool,
) -> (PredictionSet, Vec<usize>) {
    let kept: Vec<usize> = (0..set.states.len())
        .filter(|&i| among(&set.states[i]))
        .collect();
    let states = kept.iter().map(|&i| set.states[i].clone()).collect();
    let subset = PredictionSet {
        garment: set.garment.clone(),
        states,
    };
    (subset, kept)
}

/// `estimate`, made on a subset, with its state indices turned into the
/// whole set's (`kept[i]` is subset state i's).
fn in_whole_set(mut estimate: StateEstimate, kept: &[usize]) -> StateEstimate {
    let views = estimate.views.iter_mut();
    for view in views.chain(estimate.further_looks.iter_mut().flatten()) {
        for c in &mut view.candidates {
            c.index = kept[c.index];
        }
    }
    if let Some(chosen) = estimate.decision.chosen.as_mut() {
        chosen.index = kept[chosen.index];
    }
    estimate
}

/// Asserts that `looks` estimated among `among` of `set` with `params`, on
/// an estimator of the whole set made with the default parameters, is the
/// estimate of an estimator made on those states alone, to the last bit;
/// and returns it.
fn assert_among_is_subset(
    looks: &[Observation],
    set: &PredictionSet,
    model: &GarmentModel,
    among: impl Fn(&PredictedState) -> bool,
    params: &EstimateParams,
) -> StateEstimate {
    let (alone, kept) = subset(set, &among);
    assert!(!kept.is_empty() && kept.len() < set.states.len());
    let expected = Estimator::new(alone, model.clone(), params.clone())
        .unwrap()
        .estimate(looks)
        .unwrap();
    let mut whole = Estimator::new(set.clone(), model.clone(), EstimateParams::default()).unwrap();
    // Twice, so the scratch memory of one estimate among states is reused
    // by the next.
    for _ in 0..2 {
        let among = whole.estimate_among(looks, &among, params).unwrap();
        assert_eq!(among, in_whole_set(expected.clone(), &kept));
    }
    expected
}

/// The scene of the crate example (node 10 held) and its garment's set of
/// node and midpoint holds.
fn scene() -> (Observation, GarmentModel, PredictionSet) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/scene_pullover_node10");
    let look = drape_io::look::read_look(&dir).unwrap();
    let garment = drape_io::garment::read_garment(dir.join("garment.json")).unwrap();
    let set = predict(&garment, Holds::NodesAndMidpoints, false).unwrap();
    (look, GarmentModel::build(&garment).unwrap(), set)
}

#[test]
fn estimating_among_states_is_estimating_on_those_states_alone() {
    let (look, model, set) = scene();
    let looks = [look];
    let whole = Estimator::new(set.clone(), model.clone(), EstimateParams::default())
        .unwrap()
        .estimate(&looks)
        .unwrap();
    let decided = whole.decision.chosen.as_ref().expect("a decision").held;
    // A controller's round after the decided hold was rejected: every other
    // state, so the decision and the posterior's normalisation change.
    let rejected = [decided, set.states[0].held];
    let params = EstimateParams {
        targets: Some(vec!["right_shoulder".into()]),
        ..EstimateParams::default()
    };
    let after_rejection = assert_among_is_subset(
        &looks,
        &set,
        &model,
        |s| !rejected.contains(&s.held),
        &params,
    );
    let chosen = after_rejection
        .decision
        .chosen
        .as_ref()
        .expect("a decision");
    assert_ne!(chosen.held, decided);
    // A known hold's round: that hold's states only, without the length
    // selection, the consistency check and the test of the match.
    let params = EstimateParams {
        targets: Some(vec!["left_shoulder".into()]),
        length_tolerance: Real::INFINITY,
        consistency_min_iou: 0.0,
        min_best_r: 0.0,
        ..EstimateParams::default()
    };
    let known = assert_among_is_subset(&looks, &set, &model, |s| s.held == decided, &params);
    assert!(known.decision.chosen.is_some());
}

/// The grip 1.55 m up, its cloth normal (+Y) pointing away from the
/// cameras, fingers down, turned by `turn` about the vertical.
fn grip_turned(turn: Real) -> Pose {
    let facing = Rotation::from_basis_unchecked(&[-Vector3::x(), Vector3::y(), -Vector3::z()]);
    let about_vertical = Rotation::from_axis_angle(&Vector3::z_axis(), turn);
    Pose::from_parts(Vector3::new(0.0, 0.0, 1.55).into(), about_vertical * facing)
}

#[test]
fn a_further_looks_mirror_contenders_are_among_the_states_only() {
    let (model, set) = pullover();
    let target = Point3::new(0.0, 0.0, 0.95);
    let rig = StereoRig::looking_at(
        &StereoRigSpec::default(),
        &(target + Vector3::new(0.0, -2.4, 0.0)),
        &target,
        &Vector3::z(),
    )
    .unwrap();
    let looks = [0.0, -45.0_f64.to_radians()].map(|turn| {
        synthetic_observation(
            &rig,
            set,
            model,
            grip_turned(turn),
            9,
            Mirror::AsSimulated,
            CLOTH,
            BACKGROUND,
        )
        .unwrap()
    });
    // Node 10 held, its neighbours ruled out.
    let out = [8, 10].map(|i| HoldSpec::Node(NodeId(i)));
    let two = assert_among_is_subset(
        &looks,
        set,
        model,
        |s| !out.contains(&s.held),
        &EstimateParams::default(),
    );
    assert_eq!(two.further_looks.len(), 1);
}

#[test]
fn an_unknown_target_part_is_refused_per_estimate() {
    let (look, model, set) = scene();
    let mut estimator = Estimator::new(set, model, EstimateParams::default()).unwrap();
    let params = EstimateParams {
        targets: Some(vec!["left_sleeve_pocket".into()]),
        ..EstimateParams::default()
    };
    let refused = estimator.estimate_among(&[look], |_| true, &params);
    assert!(matches!(
        refused,
        Err(EstimateError::UnknownPart { part, .. }) if part == "left_sleeve_pocket"
    ));
}
