//! One short episode end to end in the simulated cell (a dev-dependency
//! only: the controller drives it through `Robot` and never reads its
//! truth).

use drape_episode::{Action, EpisodeParams, Outcome, VisionModule, run_episode};
use drape_estimate::EstimateParams;
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, NodeId, Style};
use drape_grasp::GraspParams;
use drape_physics::spring_model::HangParams;
use drape_predict::{Holds, predict};
use drape_robot::{Hand, Robot};
use drape_verify::VerifyParams;
use drape_world::cell::Cell;
use drape_world::scene::SceneParams;

#[test]
fn a_short_episode_in_the_cell_acts_within_its_budget_and_says_how_it_ended() {
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let scene = SceneParams::default();
    let mut cell = Cell::hold(&spec, HoldSpec::Node(NodeId(10)), &scene, 1).unwrap();
    let known = spec.perturbed(scene.size_error, 1).unwrap();
    let vision = VisionModule {
        set: predict(&known, Holds::NodesAndMidpoints, true).unwrap(),
        model: GarmentModel::build(&known).unwrap(),
        estimate: EstimateParams::default(),
        grasp: GraspParams::default(),
        verify: VerifyParams::default(),
        hang: HangParams::default(),
    };
    let params = EpisodeParams {
        max_grasps: 1,
        max_robot_s: 1.0,
        ..EpisodeParams::default()
    };
    let mut seen = 0;
    let episode = run_episode(&mut cell, &vision, &params, |_, data| {
        seen += 1;
        assert!(!data.looks.is_empty(), "every round looks");
    })
    .unwrap();
    assert_eq!(seen, episode.steps.len());
    assert!(episode.actions <= 3, "{} actions", episode.actions);
    assert!(episode.looks >= episode.steps.len());
    assert!(matches!(
        episode.outcome,
        Outcome::BudgetSpent { .. } | Outcome::BothShoulders
    ));
    // What the steps say was done is what the cell shows.
    let mut holds = std::collections::HashMap::from([(Hand::First, true), (Hand::Second, false)]);
    for timed in episode.steps.iter().flat_map(|s| &s.actions) {
        match &timed.action {
            Action::Grasp { hand, caught, .. } => *holds.get_mut(hand).unwrap() |= caught,
            Action::Undo { hand } | Action::Release { hand } => {
                holds.insert(*hand, false).map(drop).unwrap_or(())
            }
            Action::Turn { .. } => {}
        }
    }
    assert_eq!(cell.holds(Hand::First), holds[&Hand::First]);
    assert_eq!(cell.holds(Hand::Second), holds[&Hand::Second]);
}
