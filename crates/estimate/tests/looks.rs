//! Several looks at one hold (`Estimator::estimate` with more than one): the garment turned by the
//! first gripper between stereo pairs.

use drape_camera::{StereoRig, StereoRigSpec};
use drape_estimate::{
    EstimateError, EstimateParams, Observation, Procedure, StateEstimate,
    overlay::synthetic_observation,
};
use drape_garment::{HoldSpec, NodeId};
use drape_geom::{Point3, Pose, Real, Rotation, Vector3};
use drape_predict::{Mirror, PredictionSet};
use image::RgbImage;

mod common;

use common::{BACKGROUND, CLOTH, estimate, estimate_looks, pullover};

/// The grip 1.55 m up, 2.4 m in front of the rig, its cloth normal (+Y)
/// pointing away from the cameras, fingers down, turned by `turn` about the
/// vertical.
fn grip_turned(turn: Real) -> Pose {
    let facing = Rotation::from_basis_unchecked(&[-Vector3::x(), Vector3::y(), -Vector3::z()]);
    let about_vertical = Rotation::from_axis_angle(&Vector3::z_axis(), turn);
    Pose::from_parts(Vector3::new(0.0, 0.0, 1.55).into(), about_vertical * facing)
}

/// The default cell's rig looking at the grip from `turn` about the
/// vertical (0: from −Y).
fn rig_turned(turn: Real) -> StereoRig {
    let about_vertical = Rotation::from_axis_angle(&Vector3::z_axis(), turn);
    let target = Point3::new(0.0, 0.0, 0.95);
    StereoRig::looking_at(
        &StereoRigSpec::default(),
        &(target + about_vertical * Vector3::new(0.0, -2.4, 0.0)),
        &target,
        &Vector3::z(),
    )
    .unwrap()
}

/// State `index` of `set` painted through `rig` held at `world_from_grip`.
fn look(set: &PredictionSet, index: usize, rig: &StereoRig, world_from_grip: Pose) -> Observation {
    let (model, _) = pullover();
    synthetic_observation(
        rig,
        set,
        model,
        world_from_grip,
        index,
        Mirror::AsSimulated,
        CLOTH,
        BACKGROUND,
    )
    .unwrap()
}

/// Summed R, over every view of every look, of the candidates of `index`.
fn summed_r(result: &StateEstimate, index: usize) -> Real {
    std::iter::once(&result.views)
        .chain(&result.further_looks)
        .flatten()
        .flat_map(|view| &view.candidates)
        .filter(|c| c.index == index && c.mirror == Mirror::AsSimulated)
        .map(|c| c.r)
        .sum()
}

/// `look` with other images (of its cameras' size).
fn with_images(look: &Observation, images: [RgbImage; 2]) -> Observation {
    Observation::new(images, look.rig().clone(), *look.world_from_grip()).unwrap()
}

#[test]
fn the_same_look_twice_is_refused_rather_than_counted_twice() {
    let (model, set) = pullover();
    let first = look(set, 12, &rig_turned(0.0), grip_turned(0.0));
    let params = EstimateParams::default();
    // The same look again, even with a pixel changed (a second capture
    // without turning): its evidence would double the confidence.
    let mut images = first.images().clone();
    images[0].put_pixel(0, 0, image::Rgb([1, 2, 3]));
    let again = with_images(&first, images);
    let error = estimate_looks(&first, &[again], set, model, &params).unwrap_err();
    assert!(
        matches!(error, EstimateError::RepeatedLook { look: 2, of: 1 }),
        "{error}"
    );
    assert!(
        error.to_string().starts_with("look 2 is look 1 again"),
        "{error}"
    );
    // Turned by 10°, it is a look of its own.
    let turned = look(set, 12, &rig_turned(0.0), grip_turned(10_f64.to_radians()));
    let two = estimate_looks(&first, &[turned], set, model, &params).unwrap();
    assert_eq!(two.further_looks.len(), 1);
}

#[test]
fn a_turned_look_tells_apart_shapes_alike_from_the_front() {
    // Node 10 held: the garment hangs out of its grip plane. Its shape
    // flattened into that plane looks the same from the front (up to
    // perspective) but not from 45° aside.
    let (model, nodes_set) = pullover();
    let held = nodes_set.states[9].clone();
    let mut flat = held.clone();
    flat.held = HoldSpec::Node(NodeId(1));
    for p in &mut flat.nodes {
        p.y = 0.0;
    }
    let set = PredictionSet {
        garment: nodes_set.garment.clone(),
        states: vec![held, flat],
    };
    let params = EstimateParams {
        edge_depth_weight: 0.0,
        ..Default::default()
    };
    let rig = rig_turned(0.0);
    let front = look(&set, 0, &rig, grip_turned(0.0));
    let turn = (-45.0_f64).to_radians();
    let turned = look(&set, 0, &rig, grip_turned(turn));
    let once = estimate(&front, &set, model, &params).unwrap();
    let alone = estimate(&turned, &set, model, &params).unwrap();
    let both = estimate_looks(&front, &[turned], &set, model, &params).unwrap();
    let margin = |result: &StateEstimate| summed_r(result, 0) - summed_r(result, 1);
    assert!(margin(&once).abs() < 0.05, "front: {}", margin(&once));
    assert!(margin(&alone) > 0.15, "turned: {}", margin(&alone));
    assert!((margin(&both) - margin(&once) - margin(&alone)).abs() < 1e-9);
    assert_eq!(both.decision.chosen.as_ref().map(|c| c.index), Some(0));
    assert!(both.decision.confidence > once.decision.confidence + 0.2);
}

#[test]
fn turning_the_garment_is_turning_the_rig_the_other_way() {
    let (model, set) = pullover();
    let turn = 30_f64.to_radians();
    let by_gripper = look(set, 4, &rig_turned(0.0), grip_turned(turn));
    let by_rig = look(set, 4, &rig_turned(-turn), grip_turned(0.0));
    let params = EstimateParams::default();
    let a = estimate(&by_gripper, set, model, &params).unwrap();
    let b = estimate(&by_rig, set, model, &params).unwrap();
    for k in 0..2 {
        for (x, y) in a.views[k].candidates.iter().zip(&b.views[k].candidates) {
            assert_eq!(x.key(), y.key());
            assert!(
                (x.r - y.r).abs() < 0.01,
                "{}: {} against {}",
                x.held,
                x.r,
                y.r
            );
        }
    }
    assert_eq!(
        a.decision.chosen.as_ref().map(|c| c.index),
        b.decision.chosen.as_ref().map(|c| c.index)
    );
}

#[test]
fn a_bad_further_look_is_named_and_the_paper_procedure_reads_the_first_only() {
    let (model, set) = pullover();
    let first = look(set, 12, &rig_turned(0.0), grip_turned(0.0));
    let params = EstimateParams::default();
    let turned = look(set, 12, &rig_turned(0.0), grip_turned(0.5));
    let away = Observation::new(
        first.images().clone(),
        first.rig().clone(),
        Pose::from_parts(Vector3::new(0.0, -9.0, 1.55).into(), Rotation::identity()),
    )
    .unwrap();
    let error = estimate_looks(&first, &[turned, away.clone()], set, model, &params).unwrap_err();
    assert!(matches!(error, EstimateError::InLook { look: 3, .. }));
    assert_eq!(
        error.to_string(),
        "look 3: the first gripper is outside both images (or behind the cameras)"
    );
    let paper = EstimateParams {
        procedure: Procedure::Paper,
        ..Default::default()
    };
    let with = estimate_looks(&first, &[away], set, model, &paper).unwrap();
    let without = estimate(&first, set, model, &paper).unwrap();
    assert!(with.further_looks.is_empty());
    assert_eq!(with.decision, without.decision);
}

#[test]
fn swapped_images_are_refused_in_the_first_look_and_in_a_further_one() {
    let (model, set) = pullover();
    let params = EstimateParams::default();
    let first = look(set, 12, &rig_turned(0.0), grip_turned(0.0));
    let turned = look(set, 12, &rig_turned(0.0), grip_turned(0.5));
    let swap = |look: &Observation| {
        let [left, right] = look.images().clone();
        with_images(look, [right, left])
    };
    assert!(estimate_looks(&first, std::slice::from_ref(&turned), set, model, &params).is_ok());
    let error = estimate(&swap(&first), set, model, &params).unwrap_err();
    assert!(
        matches!(error, EstimateError::SwappedViews { .. }),
        "{error}"
    );
    let error = estimate_looks(&first, &[swap(&turned)], set, model, &params).unwrap_err();
    assert!(
        error
            .to_string()
            .starts_with("look 2: the left and right images look swapped"),
        "{error}"
    );
}
