//! Several rest shapes per hold: lifts that come to the same shape are one
//! state, each state has its share of the lifts, and the set stays closed
//! under the garment's mirror.

use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Style};
use drape_geom::{Point3, Pose};
use drape_physics::spring_model::HangParams;
use drape_predict::{
    Holds, PredictedState, PredictionSet, SAME_SHAPE_M, merge_shapes, predict, predict_shapes,
};

const LIFTS: usize = 4;

fn pullover_with(lifts: usize) -> (GarmentModel, PredictionSet) {
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let model = GarmentModel::build(&spec).unwrap();
    let set = predict_shapes(&spec, Holds::Nodes, &HangParams::default(), lifts, true).unwrap();
    (model, set)
}

fn shapes_of<'a>(set: &'a PredictionSet, held: &HoldSpec) -> Vec<&'a PredictedState> {
    set.states.iter().filter(|s| s.held == *held).collect()
}

#[test]
fn lifts_that_come_to_the_same_rest_shape_are_merged_with_their_shares() {
    let spec = GarmentSpec::with_defaults(Style::Towel);
    let state = predict(&spec, Holds::Nodes, false).unwrap().states[0].clone();
    let moved = |d: f64| PredictedState {
        nodes: state
            .nodes
            .iter()
            .map(|p| p + drape_geom::Vector3::x() * d)
            .collect(),
        ..state.clone()
    };
    let depth_mirror = PredictedState {
        nodes: state.depth_mirror(),
        ..state.clone()
    };
    // The same shape, 2 mm aside, its depth mirror (the same appearance),
    // and one 10 cm aside: two shapes, three lifts and one.
    let merged = merge_shapes(vec![state.clone(), moved(0.002), depth_mirror, moved(0.1)]);
    assert_eq!(merged.len(), 2);
    assert_eq!(
        merged[0].nodes, state.nodes,
        "the first lift's shape is kept"
    );
    assert!((merged[0].share - 0.75).abs() < 1e-12);
    assert!((merged[1].share - 0.25).abs() < 1e-12);
}

#[test]
fn a_hold_s_shapes_are_apart_and_their_shares_sum_to_one() {
    let (model, set) = pullover_with(LIFTS);
    for held in HoldSpec::every_node(&model) {
        let shapes = shapes_of(&set, &held);
        let total: f64 = shapes.iter().map(|s| s.share).sum();
        assert!((total - 1.0).abs() < 1e-9, "{held}: shares sum to {total}");
        for (i, a) in shapes.iter().enumerate() {
            assert!(a.diagnostics.converged, "{held}: {:?}", a.diagnostics);
            for b in &shapes[..i] {
                let apart = b.placed_distance(&Pose::identity(), &a.nodes);
                assert!(apart >= SAME_SHAPE_M, "{held}: two shapes {apart} m apart");
            }
        }
    }
    assert!(
        set.states.len() > 20,
        "{LIFTS} lifts found no second shape at any of the 20 holds"
    );
}

#[test]
fn the_first_shape_of_every_hold_is_the_straight_lift_s() {
    let (_, one) = pullover_with(1);
    let (_, several) = pullover_with(LIFTS);
    for (a, b) in one.states.iter().zip(&several.states).take(20) {
        assert_eq!(a.held, b.held);
        assert_eq!(a.nodes, b.nodes, "{}", a.held);
    }
}

#[test]
fn every_shape_of_a_hold_has_its_reflection_at_the_mirror_hold() {
    let (model, set) = pullover_with(LIFTS);
    // Through the grip frame's X = 0 plane, each node in its mirror's place.
    let reflected = |s: &PredictedState| -> Vec<Point3> {
        let mut nodes = s.nodes.clone();
        for (i, p) in s.nodes.iter().enumerate() {
            nodes[model.mirror[i].index()] = Point3::new(-p.x, p.y, p.z);
        }
        nodes
    };
    for state in &set.states {
        let mirror = state.held.mirrored(&model);
        let image = reflected(state);
        let found = shapes_of(&set, &mirror).into_iter().find(|s| {
            s.placed_distance(&Pose::identity(), &image) < SAME_SHAPE_M
                && (s.share - state.share).abs() < 1e-9
        });
        assert!(
            found.is_some(),
            "{}: no shape of {mirror} is its reflection with its share",
            state.held
        );
    }
}
