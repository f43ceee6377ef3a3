//! The prediction set: complete, symmetric, deterministic.

use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, NodeId, Style};
use drape_geom::{Point3, Pose, Rotation, Vector3};
use drape_predict::{Holds, Mirror, PredictedState, predict};

#[test]
fn the_pullover_set_has_a_state_per_node_and_per_adjacent_pair() {
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let model = GarmentModel::build(&spec).unwrap();
    let set = predict(&spec, Holds::NodesAndMidpoints, true).unwrap();
    let pairs = model.adjacent_pairs().len();
    // Then the other fold of some holds on the middle line.
    let holds = 20 + pairs;
    assert!(set.states.len() >= holds);
    for state in &set.states[holds..] {
        assert_eq!(state.held.mirrored(&model), state.held);
    }
    for (i, state) in set.states.iter().take(20).enumerate() {
        assert_eq!(state.held, HoldSpec::Node(NodeId::from_index(i)));
        assert!(
            state.diagnostics.residual_relative < 1e-6,
            "{}: {:?}",
            state.held,
            state.diagnostics
        );
    }
    for state in &set.states[20..holds] {
        assert!(matches!(state.held, HoldSpec::Mid(..)));
        assert!(
            state.diagnostics.converged,
            "{}: {:?}",
            state.held, state.diagnostics
        );
        // The held point sits at the grip's origin.
        let HoldSpec::Mid(a, b) = state.held else {
            unreachable!()
        };
        let mid = (state.nodes[a.index()].coords + state.nodes[b.index()].coords) * 0.5;
        assert!(
            mid.norm() < 1e-4,
            "{}: held point {mid:?} off the grip",
            state.held
        );
    }
}

#[test]
fn the_depth_mirror_has_the_same_front_view() {
    let set = predict(
        &GarmentSpec::with_defaults(Style::Pullover),
        Holds::Nodes,
        true,
    )
    .unwrap();
    for state in &set.states {
        let mirror = state.depth_mirror();
        for (p, q) in state.nodes.iter().zip(&mirror) {
            // Front view = the grip's X (across) and Z (down); depth is Y.
            assert_eq!((p.x, p.z), (q.x, q.z));
            assert_eq!(p.y, -q.y);
        }
    }
}

#[test]
fn placing_the_depth_mirror_reflects_the_placed_shape_through_the_grip_plane() {
    let spec = GarmentSpec::with_defaults(Style::Towel);
    let set = predict(&spec, Holds::NodesAndMidpoints, false).unwrap();
    let world_from_grip = Pose::from_parts(
        Vector3::new(0.4, -0.3, 1.3).into(),
        Rotation::from_euler_angles(0.4, -0.3, 1.2),
    );
    // The grip plane: through the held point, normal to the grip's Y.
    let origin = Point3::from(world_from_grip.translation.vector);
    let normal = world_from_grip.rotation * Vector3::y();
    let reflect = |p: &Point3| p - 2.0 * (p - origin).dot(&normal) * normal;
    for state in &set.states {
        let simulated = state.place(&world_from_grip, Mirror::AsSimulated);
        let depth_mirror = state.place(&world_from_grip, Mirror::DepthMirror);
        for (p, q) in simulated.iter().zip(&depth_mirror) {
            assert!((reflect(p) - q).norm() < 1e-12, "{}", state.held);
        }
        // It is `depth_mirror()`'s nodes placed, and the nearer of the two
        // placements is at no distance from it.
        for (p, q) in state.depth_mirror().iter().zip(&depth_mirror) {
            assert!((world_from_grip * p - q).norm() < 1e-12, "{}", state.held);
        }
        assert!(state.placed_distance(&world_from_grip, &depth_mirror) < 1e-12);
    }
    // Not only flat shapes, which are their own depth mirror.
    let depth = |s: &PredictedState| s.nodes.iter().map(|p| p.y.abs()).fold(0.0, f64::max);
    assert!(set.states.iter().any(|s| depth(s) > 0.01));
}

#[test]
fn results_are_identical_with_and_without_threads() {
    for style in [Style::Pullover, Style::Trousers] {
        let spec = GarmentSpec::with_defaults(style);
        let serial = predict(&spec, Holds::NodesAndMidpoints, false).unwrap();
        let parallel = predict(&spec, Holds::NodesAndMidpoints, true).unwrap();
        assert_eq!(serial, parallel, "{style}");
    }
}

#[test]
fn every_style_can_be_predicted() {
    for style in Style::ALL {
        let set = predict(&GarmentSpec::with_defaults(style), Holds::Nodes, true).unwrap();
        for state in &set.states {
            assert!(
                state.diagnostics.residual_relative < 1e-6,
                "{style} {}: {:?}",
                state.held,
                state.diagnostics
            );
        }
    }
}

#[test]
fn a_set_says_which_states_did_not_converge_and_refuses_when_most_did_not() {
    let spec = drape_garment::GarmentSpec::with_defaults(drape_garment::Style::Towel);
    let mut set = drape_predict::predict(&spec, drape_predict::Holds::Nodes, false).unwrap();
    assert_eq!(set.convergence().unwrap(), None);
    set.states[1].diagnostics.converged = false;
    let of = set.states.len();
    let warning = set.convergence().unwrap().unwrap();
    assert!(
        warning.starts_with(&format!(
            "1 of {of} predicted states did not converge (node:2)"
        )),
        "{warning}"
    );
    let most = of / 2 + 1;
    for state in &mut set.states[..most] {
        state.diagnostics.converged = false;
    }
    let error = set.convergence().unwrap_err().to_string();
    assert!(
        error.contains(&format!("{most} of {of} predicted states did not converge")),
        "{error}"
    );
    assert!(error.contains("check the garment file"), "{error}");
}
