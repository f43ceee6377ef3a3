//! The verdict on constructed cases: a pullover held at its hem corner by
//! the first gripper and at a second point by the second, before a known
//! rig, its images painted from the spring model's own two-hold shape.

use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Style};
use drape_geom::{Point3, Vector3};
use drape_physics::spring_model::HangParams;
use drape_predict::{Mirror, PredictedState, predict_state};
use drape_robot::Observation;
use drape_testkit::{first_grip, painted_pair, rig};
use drape_verify::{
    Decision, Expectation, VerifyParams, agreement, contour_distance, verify, what_instead,
};

struct Setup {
    model: GarmentModel,
    state: PredictedState,
}

fn held_at_hem() -> Setup {
    let model = GarmentModel::build(&GarmentSpec::with_defaults(Style::Pullover)).unwrap();
    let hem = model.part("left_hem_corner").unwrap();
    let state = predict_state(&model, HoldSpec::Node(hem), &HangParams::default()).unwrap();
    Setup { model, state }
}

impl Setup {
    /// The garment also held at `part` by a second gripper 40 cm along
    /// world X from the first, at its height.
    fn expect(&self, part: &str) -> Expectation {
        let node = self.model.part(part).unwrap().index();
        let at = first_grip() * Point3::origin() + Vector3::x() * 0.4;
        Expectation::two_holds(
            &self.model,
            &self.state,
            Mirror::AsSimulated,
            &first_grip(),
            node,
            &at,
            &HangParams::default(),
        )
        .unwrap()
    }
}

/// What the cameras see of `shape`: cloth blue on a grey background.
fn look_at(shape: &Expectation) -> Observation {
    let rig = rig();
    let images = painted_pair(&rig, |camera| shape.silhouette(camera).unwrap());
    Observation::new(images, rig, first_grip()).unwrap()
}

#[test]
fn an_action_that_went_as_planned_is_confirmed() {
    let setup = held_at_hem();
    let expected = setup.expect("left_shoulder");
    assert!(expected.solve.unwrap().converged);
    let verdict = verify(&look_at(&expected), &expected, &VerifyParams::default()).unwrap();
    assert_eq!(verdict.decision, Decision::Confirmed, "{verdict:?}");
    for view in verdict.views.iter().map(|v| v.as_ref().unwrap()) {
        // The region is grown from the painted image, so it is the
        // silhouette itself.
        assert!(view.overlap_ratio > 1.99, "{view:?}");
        assert!(view.contour_distance_px < 0.5, "{view:?}");
    }
}

#[test]
fn a_grasp_at_the_wrong_point_is_rejected() {
    // Believed: the second gripper took the left shoulder. In truth it took
    // the right cuff, and the garment hangs quite otherwise.
    let setup = held_at_hem();
    let believed = setup.expect("left_shoulder");
    let happened = setup.expect("right_cuff");
    let verdict = verify(&look_at(&happened), &believed, &VerifyParams::default()).unwrap();
    assert_eq!(verdict.decision, Decision::Rejected, "{verdict:?}");
    assert!(verdict.reason.contains("does not look as expected"));
}

#[test]
fn what_a_rejected_look_shows_instead_is_the_alternative_it_confirms() {
    let setup = held_at_hem();
    let happened = setup.expect("right_cuff");
    let look = look_at(&happened);
    let alternatives = [
        setup.expect("neck"),
        happened.clone(),
        setup.expect("left_cuff"),
    ];
    let instead = what_instead(&look, &alternatives, &VerifyParams::default()).unwrap();
    assert!(instead.starts_with(&happened.what), "{instead}");
    // None of them: nothing is named.
    let others = [setup.expect("neck"), setup.expect("left_shoulder")];
    assert_eq!(what_instead(&look, &others, &VerifyParams::default()), None);
}

#[test]
fn a_second_hold_where_the_model_already_hangs_expects_the_one_hold_shape() {
    // Holding the shoulder where the state already has it changes nothing,
    // so the two expectations look alike in both views.
    let setup = held_at_hem();
    let shoulder = setup.model.part("left_shoulder").unwrap().index();
    let at = setup.state.place(&first_grip(), Mirror::AsSimulated)[shoulder];
    let two = Expectation::two_holds(
        &setup.model,
        &setup.state,
        Mirror::AsSimulated,
        &first_grip(),
        shoulder,
        &at,
        &HangParams::default(),
    )
    .unwrap();
    let one = Expectation::one_hold(
        &setup.model,
        &setup.state,
        Mirror::AsSimulated,
        &first_grip(),
    );
    for camera in [rig().left(), rig().right()] {
        let a = agreement(
            &two.silhouette(camera).unwrap(),
            &one.silhouette(camera).unwrap(),
        );
        assert!(a.overlap_ratio > 1.9, "{a:?}");
    }
}

#[test]
fn contour_distance_of_a_shifted_square_is_the_shift() {
    let square = |x0: usize| {
        drape_imaging::Mask::from_fn(100, 100, |u, v| {
            (x0..x0 + 40).contains(&u) && (30..70).contains(&v)
        })
    };
    assert_eq!(contour_distance(&square(20), &square(20)), 0.0);
    // Shifted 3 px: the left and right sides are 3 px from the other's, the
    // top and bottom rows 0 px (they overlap but for 3 px at an end).
    let d = contour_distance(&square(20), &square(23));
    assert!(d > 1.0 && d < 3.0, "{d}");
    let empty = drape_imaging::Mask::new(100, 100);
    assert!(contour_distance(&square(20), &empty).is_infinite());
}

/// What is held, judged among every node the second gripper could hold.
fn judge_held(setup: &Setup, look: &Observation, target: &str) -> drape_verify::HeldJudgement {
    let model = &setup.model;
    let target = model.part(target).unwrap().index();
    let weights = setup.state.held.weights(model).unwrap();
    let rivals = drape_verify::held::rivals(model, target, &weights);
    assert!(!rivals.contains(&target));
    assert!(
        !rivals.contains(&model.part("left_hem_corner").unwrap().index()),
        "the first gripper's node is no rival"
    );
    let at = first_grip() * Point3::origin() + Vector3::x() * 0.4;
    drape_verify::what_is_held(
        look,
        model,
        &setup.state,
        Mirror::AsSimulated,
        &first_grip(),
        &at,
        target,
        &rivals,
        &HangParams::default(),
        &VerifyParams::default(),
    )
    .unwrap()
}

#[test]
fn a_grasp_of_the_target_wins_over_its_rivals() {
    let setup = held_at_hem();
    let look = look_at(&setup.expect("right_shoulder"));
    let judged = judge_held(&setup, &look, "right_shoulder");
    // The look is the target's own expectation: R 2, and every rival's
    // shape differs from it.
    assert!(judged.target.r > 1.99, "{judged:#?}");
    assert!(
        judged.margin >= VerifyParams::default().held_margin,
        "{judged:#?}"
    );
    assert_eq!(judged.decision, Decision::Confirmed, "{}", judged.reason);
    assert_eq!(judged.believed.part.as_deref(), Some("right_shoulder"));
    // Best first.
    assert!(judged.rivals.windows(2).all(|w| w[0].r >= w[1].r));
}

#[test]
fn a_grasp_of_another_part_is_named_for_what_it_holds() {
    // Aimed at the right shoulder, the gripper holds the right cuff.
    let setup = held_at_hem();
    let look = look_at(&setup.expect("right_cuff"));
    let judged = judge_held(&setup, &look, "right_shoulder");
    assert_eq!(judged.decision, Decision::Rejected, "{}", judged.reason);
    assert_eq!(
        judged.believed.part.as_deref(),
        Some("right_cuff"),
        "{judged:#?}"
    );
    assert!(judged.margin < 0.0);
}

/// The goal check on painted spreads: the pullover held by the first
/// gripper at `first` and by the second 40 cm along X at `second`, judged
/// as both shoulders against the confusions, from a set of the states
/// those holds hang in.
fn judge_spread(first: &str, second: &str) -> drape_verify::SpreadJudgement {
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let model = GarmentModel::build(&spec).unwrap();
    let mut parts = vec!["left_shoulder", "right_shoulder"];
    for (a, b) in drape_verify::held::CONFUSIONS {
        parts.extend([a, b]);
    }
    parts.sort();
    parts.dedup();
    let states: Vec<PredictedState> = parts
        .iter()
        .map(|p| {
            let hold = HoldSpec::Node(model.part(p).unwrap());
            predict_state(&model, hold, &HangParams::default()).unwrap()
        })
        .collect();
    let set = drape_predict::PredictionSet {
        garment: spec,
        states,
    };
    let held = set
        .states
        .iter()
        .find(|s| s.held == HoldSpec::Node(model.part(first).unwrap()))
        .unwrap()
        .clone();
    let setup = Setup { model, state: held };
    let look = look_at(&setup.expect(second));
    let at = first_grip() * Point3::origin() + Vector3::x() * 0.4;
    drape_verify::what_spread(
        &look,
        &setup.model,
        &set,
        &first_grip(),
        &at,
        ("left_shoulder", "right_shoulder"),
        &drape_verify::held::CONFUSIONS,
        &HangParams::default(),
        &VerifyParams::default(),
    )
    .unwrap()
}

fn unordered(spread: &(String, String)) -> [String; 2] {
    let mut parts = [spread.0.clone(), spread.1.clone()];
    parts.sort();
    parts
}

#[test]
fn both_shoulders_held_pass_the_goal_check() {
    let judged = judge_spread("left_shoulder", "right_shoulder");
    assert!(judged.goal.r > 1.99, "{judged:#?}");
    assert_eq!(judged.decision, Decision::Confirmed, "{}", judged.reason);
    assert_eq!(
        unordered(&judged.believed),
        ["left_shoulder", "right_shoulder"]
    );
    assert!(judged.rivals.windows(2).all(|w| w[0].r >= w[1].r));
}

/// The goal check of the spread held at `first` and `second` (in the
/// order of their names), asserted rejected with that spread believed held.
fn rejected_and_named(first: &str, second: &str) -> drape_verify::SpreadJudgement {
    let judged = judge_spread(first, second);
    assert_eq!(judged.decision, Decision::Rejected, "{}", judged.reason);
    assert_eq!(unordered(&judged.believed), [first, second], "{judged:#?}");
    judged
}

#[test]
fn an_upside_down_spread_fails_the_goal_check_and_is_named() {
    let judged = rejected_and_named("left_hem_corner", "right_hem_corner");
    assert!(judged.margin < 0.0);
}

#[test]
fn a_twisted_spread_fails_the_goal_check_and_is_named() {
    rejected_and_named("left_shoulder", "right_armpit");
}
