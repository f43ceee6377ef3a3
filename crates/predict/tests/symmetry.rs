//! The prediction set is closed under the garment's left-right mirror.

use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, NodeId, Style};
use drape_geom::Point3;
use drape_physics::spring_model::HangParams;
use drape_predict::{Holds, PredictionSet, predict, predict_state, rms_distance};

fn pullover() -> (GarmentModel, PredictionSet) {
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let model = GarmentModel::build(&spec).unwrap();
    let set = predict(&spec, Holds::NodesAndMidpoints, true).unwrap();
    (model, set)
}

fn first_state<'a>(set: &'a PredictionSet, held: &HoldSpec) -> &'a drape_predict::PredictedState {
    set.states.iter().find(|s| s.held == *held).unwrap()
}

#[test]
fn mirror_holds_hang_in_mirror_shapes() {
    let (model, set) = pullover();
    let mut pairs = 0;
    for state in &set.states {
        let mirror = state.held.mirrored(&model);
        if mirror == state.held {
            continue;
        }
        pairs += 1;
        let other = first_state(&set, &mirror);
        for (i, p) in state.nodes.iter().enumerate() {
            let q = other.nodes[model.mirror[i].index()];
            let reflected = Point3::new(-p.x, p.y, p.z);
            assert!(
                (q - reflected).norm() < 1e-9,
                "{} node {} against {}: {q} vs {reflected}",
                state.held,
                i + 1,
                mirror
            );
        }
    }
    assert!(pairs > 20, "{pairs} states have a mirror hold");
}

#[test]
fn a_reflected_shape_is_the_mirror_hold_s_own_solve() {
    // The reflection keeps the grip frame's conventions: the mirror hold
    // solved on its own lands on the reflected shape (the solve of a node
    // pair is itself symmetric; it is the middle line's holds that fall to
    // one side).
    let (model, set) = pullover();
    let params = HangParams::default();
    let mut of = 0;
    for held in HoldSpec::every_node(&model) {
        let mirror = held.mirrored(&model);
        if mirror.state() <= held.state() {
            continue;
        }
        of += 1;
        let solved = predict_state(&model, mirror, &params).unwrap();
        let reflected = first_state(&set, &mirror);
        let d = rms_distance(&solved.nodes, &reflected.nodes);
        assert!(d < 1e-3, "{held} against {mirror}: {d} m");
    }
    assert_eq!(of, 8, "the pullover's node pairs");
}

#[test]
fn a_hold_on_the_middle_line_offers_both_folds_when_they_differ() {
    let (model, set) = pullover();
    let centre: Vec<HoldSpec> = HoldSpec::every_node(&model)
        .filter(|h| h.mirrored(&model) == *h)
        .collect();
    assert!(centre.contains(&HoldSpec::Node(NodeId(2))));
    let mut two = 0;
    for held in &centre {
        let folds: Vec<_> = set.states.iter().filter(|s| s.held == *held).collect();
        assert!(folds.len() <= 2, "{held}: {} folds", folds.len());
        if let [a, b] = folds[..] {
            two += 1;
            let mirrored = b.left_right_mirror(*held, &model.mirror);
            assert!(rms_distance(&mirrored.nodes, &a.nodes) < 1e-12);
            let apart =
                rms_distance(&a.nodes, &b.nodes).min(rms_distance(&a.depth_mirror(), &b.nodes));
            assert!(apart > drape_predict::SAME_SHAPE_M, "{held}: {apart}");
        }
    }
    eprintln!("{two} of {} middle-line nodes have two folds", centre.len());
    // Only holds on the middle line have a second state.
    for state in &set.states {
        let count = set.states.iter().filter(|s| s.held == state.held).count();
        assert!(count == 1 || state.held.mirrored(&model) == state.held);
    }
}
