//! End to end in the simulated cell (a dev-dependency only: the plan itself
//! never sees the world): a pullover held at a sleeve, estimated, its grasp
//! planned from the look alone (with the cameras' depth and without), then
//! checked against the cell's truth and executed there.

use drape_estimate::{EstimateParams, Estimator};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, NodeId, Style};
use drape_geom::Point3;
use drape_grasp::{DepthSource, GraspParams, plan_grasp};
use drape_predict::{Holds, predict};
use drape_robot::Robot;
use drape_world::Hand;
use drape_world::cell::Cell;
use drape_world::scene::SceneParams;

#[test]
fn a_planned_grasp_lands_on_the_cloth_and_catches_it() {
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let params = SceneParams::default();
    let mut cell = Cell::hold(&spec, HoldSpec::Node(NodeId(13)), &params, 1012).unwrap();
    let look = cell.observe().unwrap();
    let known = spec.perturbed(params.size_error, 1012).unwrap();
    let set = predict(&known, Holds::NodesAndMidpoints, true).unwrap();
    let model = GarmentModel::build(&known).unwrap();
    let mut estimator = Estimator::new(set, model, EstimateParams::default()).unwrap();
    let estimate = estimator.estimate(std::slice::from_ref(&look)).unwrap();
    let plan_of = |look: &drape_robot::Observation| {
        plan_grasp(
            look,
            &estimate,
            estimator.set(),
            estimator.model(),
            &GraspParams::default(),
        )
        .unwrap()
    };
    // The cell's look has each camera's depth: the named outline point's
    // depth is read off the measured cloth. Without the depth, the point
    // is triangulated on the outline.
    let plan = plan_of(&look);
    assert!(
        matches!(plan.depth, DepthSource::Measured { .. }),
        "{:?}",
        plan.depth
    );
    let outline_only = look.clone().without_depth();
    let triangulated = plan_of(&outline_only);
    assert!(
        matches!(triangulated.depth, DepthSource::Stereo { .. }),
        "{:?}",
        triangulated.depth
    );
    // Either point lies on the cloth the cameras see: within 3 cm of a
    // vertex of the true cloth (its mesh is 1.6 cm).
    for plan in [&plan, &triangulated] {
        let point = Point3::from(plan.point_in_world);
        let off = cell
            .world()
            .sim
            .x
            .iter()
            .map(|p| (p - point).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(off < 0.03, "the grasp point is {off} m off the cloth");
    }
    // The pose the plan gives catches that cloth.
    Robot::move_gripper(&mut cell, Hand::Second, &plan.world_from_grasp).unwrap();
    assert!(
        Robot::close(&mut cell, Hand::Second).unwrap(),
        "the grasp caught nothing"
    );
}
