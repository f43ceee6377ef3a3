//! The controller's decisions on scripted observations: a robot whose
//! cameras see the spring model's own shapes, painted, and whose grasps
//! catch as the script says. The looks after a grasp show the garment
//! either as the controller's model expects it or held elsewhere.

use drape_episode::{
    Action, Budget, EpisodeParams, HiddenTarget, HiddenThen, Outcome, Step, VisionModule,
    run_episode,
};
use drape_estimate::{EstimateParams, Observation};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, NodeId, Style};
use drape_geom::{Point2, Point3, Pose};
use drape_grasp::GraspParams;
use drape_imaging::rasterize;
use drape_physics::spring_model::HangParams;
use drape_predict::{Holds, Mirror, PredictionSet, predict};
use drape_robot::{DepthImage, Hand, Robot};
use drape_testkit::{first_grip, painted_pair, rig};
use drape_verify::{Decision, Expectation, VerifyParams};

/// What the robot's cameras show once both grippers hold.
#[derive(Clone, Copy, PartialEq)]
enum AfterGrasp {
    /// The garment held at the hem corner and at the part `node` (0-based)
    /// where the second gripper is.
    HeldAt(usize),
}

struct ScriptedRobot {
    model: GarmentModel,
    set: PredictionSet,
    /// The state the garment hangs in from the first gripper.
    hanging: usize,
    after: AfterGrasp,
    catches: bool,
    /// After the first gripper let go, the second holding at `after`'s
    /// node, the script goes on: the garment hangs from the second gripper
    /// at that node, and a grasp by the first shows it held also at this
    /// node (0-based). `None`: the script ends when the first lets go.
    then: Option<usize>,
    /// Whether the first gripper let go, the script going on.
    released: bool,
    /// Whether the looks have depth, and with it a flap of cloth this far
    /// in front of each shoulder, metres.
    flap_m: Option<f32>,
    holds: [bool; 2],
    poses: [Option<Pose>; 2],
    actions: Vec<String>,
    /// The script's clock: each primitive takes its `*_S` seconds.
    clock_s: f64,
}

/// The scripted robot's seconds per primitive: binary fractions, so that
/// the sums the test expects are exact.
const MOVE_S: f64 = 1.5;
const TURN_S: f64 = 2.25;
const CLOSE_S: f64 = 0.5;
const OPEN_S: f64 = 0.75;

impl ScriptedRobot {
    fn new(after: AfterGrasp, catches: bool) -> ScriptedRobot {
        let spec = GarmentSpec::with_defaults(Style::Pullover);
        let model = GarmentModel::build(&spec).unwrap();
        let set = predict(&spec, Holds::NodesAndMidpoints, true).unwrap();
        let hem: HoldSpec = "node:10".parse().unwrap();
        let hanging = set.states.iter().position(|s| s.held == hem).unwrap();
        ScriptedRobot {
            model,
            set,
            hanging,
            after,
            catches,
            then: None,
            released: false,
            flap_m: None,
            holds: [true, false],
            poses: [Some(first_grip()), None],
            actions: Vec::new(),
            clock_s: 0.0,
        }
    }

    fn vision(&self) -> VisionModule {
        VisionModule {
            set: self.set.clone(),
            model: self.model.clone(),
            estimate: EstimateParams::default(),
            grasp: GraspParams::default(),
            // The painted looks are the model's own shapes, so the state
            // acted on is exactly right at R 2 and wrong below: the verdict
            // is made strict here, to test what the controller does with
            // it (the cell's thresholds are measured in drape-verify).
            verify: VerifyParams {
                confirm_overlap: 1.95,
                reject_overlap: 1.95,
                ..VerifyParams::default()
            },
            hang: HangParams::default(),
        }
    }

    /// The gripper the garment hangs from.
    fn holder(&self) -> Hand {
        match self.released {
            true => Hand::Second,
            false => Hand::First,
        }
    }

    fn shown(&self) -> Expectation {
        let AfterGrasp::HeldAt(caught) = self.after;
        let (state, grasped) = match (self.released, self.then) {
            (true, Some(then)) => {
                let held = HoldSpec::Node(NodeId::from_index(caught));
                let state = self.set.states.iter().position(|s| s.held == held);
                (state.unwrap(), then)
            }
            _ => (self.hanging, caught),
        };
        let state = &self.set.states[state];
        let holder = self.holder();
        let first = self.poses[holder as usize].unwrap();
        match self.holds {
            [true, true] => {
                let other = self.poses[holder.other() as usize].unwrap();
                let at = Point3::from(other.translation.vector);
                Expectation::two_holds(
                    &self.model,
                    state,
                    Mirror::AsSimulated,
                    &first,
                    grasped,
                    &at,
                    &HangParams::default(),
                )
                .unwrap()
            }
            _ => Expectation::one_hold(&self.model, state, Mirror::AsSimulated, &first),
        }
    }
}

#[derive(Debug, thiserror::Error)]
#[error("scripted robot: {0}")]
struct ScriptError(String);

impl Robot for ScriptedRobot {
    type Error = ScriptError;

    fn observe(&mut self) -> Result<Observation, ScriptError> {
        let holder = self.holder();
        if !self.holds[holder as usize] {
            return Err(ScriptError(
                "the script ends when the first gripper lets go".into(),
            ));
        }
        let shape = self.shown();
        let rig = rig();
        let images = painted_pair(&rig, |camera| shape.silhouette(camera).unwrap());
        let look = Observation::new(images, rig.clone(), self.poses[holder as usize].unwrap())
            .map_err(|e| ScriptError(e.to_string()))?;
        let Some(flap) = self.flap_m else {
            return Ok(look);
        };
        let depth = [rig.left(), rig.right()].map(|camera| {
            let (w, h) = camera.image_size();
            let from_world = camera.camera_from_world();
            let in_camera: Vec<Point3> = shape
                .points_in_world
                .iter()
                .map(|p| from_world * p)
                .collect();
            let pixels: Vec<Point2> = in_camera
                .iter()
                .map(|q| camera.project_from_camera_frame(q).unwrap())
                .collect();
            let depths: Vec<f64> = in_camera.iter().map(|q| q.z).collect();
            let raster = rasterize(w as usize, h as usize, &pixels, &depths, &shape.triangles);
            let shoulders = ["left_shoulder", "right_shoulder"]
                .map(|part| pixels[self.model.part(part).unwrap().index()]);
            Some(DepthImage::from_fn(w, h, |u, v| {
                let Some(z) = raster.depth_at(u as usize, v as usize) else {
                    return image::Luma([0.0]);
                };
                let at = Point2::new(u as f64, v as f64);
                image::Luma([match shoulders.iter().any(|s| (s - at).norm() < 60.0) {
                    true => z as f32 - flap,
                    false => z as f32,
                }])
            }))
        });
        look.with_depth(depth)
            .map_err(|e| ScriptError(e.to_string()))
    }

    fn gripper_pose(&self, hand: Hand) -> Option<Pose> {
        self.poses[hand as usize]
    }

    fn holds(&self, hand: Hand) -> bool {
        self.holds[hand as usize]
    }

    fn move_gripper(&mut self, hand: Hand, to: &Pose) -> Result<(), ScriptError> {
        let holder = self.holder();
        if hand == holder && self.poses[holder as usize].unwrap().rotation != to.rotation {
            // A turn: this script's garment does not turn; refuse rather
            // than show a look the controller did not ask for.
            self.actions.push("turn".into());
            self.clock_s += TURN_S;
            return Ok(());
        }
        self.poses[hand as usize] = Some(*to);
        self.actions.push(format!("move {hand}"));
        self.clock_s += MOVE_S;
        Ok(())
    }

    fn close(&mut self, hand: Hand) -> Result<bool, ScriptError> {
        self.actions.push(format!("close {hand}"));
        self.clock_s += CLOSE_S;
        self.holds[hand as usize] = self.catches;
        Ok(self.catches)
    }

    fn open(&mut self, hand: Hand) -> Result<(), ScriptError> {
        self.actions.push(format!("open {hand}"));
        self.clock_s += OPEN_S;
        self.released |= hand == Hand::First && self.holds[1] && self.then.is_some();
        self.holds[hand as usize] = false;
        Ok(())
    }

    fn clock_s(&self) -> f64 {
        self.clock_s
    }
}

/// The default episode parameters, but for a budget of `max_grasps` grasps.
fn at_most_grasps(max_grasps: usize) -> EpisodeParams {
    EpisodeParams {
        max_grasps,
        ..EpisodeParams::default()
    }
}

/// A scripted episode of two grasps, after each of which the garment shows
/// as held at the right cuff, not the shoulder the controller aimed at; and
/// the robot at its end.
fn cuff_caught_episode() -> (ScriptedRobot, drape_episode::Episode) {
    let model = GarmentModel::build(&GarmentSpec::with_defaults(Style::Pullover)).unwrap();
    let cuff = model.part("right_cuff").unwrap().index();
    let mut robot = ScriptedRobot::new(AfterGrasp::HeldAt(cuff), true);
    let vision = robot.vision();
    let episode = run_episode(&mut robot, &vision, &at_most_grasps(2), |_, _| {}).unwrap();
    (robot, episode)
}

/// The steps of `episode` whose grasp was verified.
fn verified_steps(episode: &drape_episode::Episode) -> Vec<&Step> {
    (episode.steps.iter())
        .filter(|s| s.verdict.is_some())
        .collect()
}

/// Whether the old holder let go in `step` (a release, done only on a
/// confirmed verdict).
fn released(step: &Step) -> bool {
    (step.actions.iter()).any(|a| matches!(a.action, Action::Release { .. }))
}

/// Asserts that `episode` ended on its grasp budget, after `max_grasps`.
fn assert_grasp_budget_spent(episode: &drape_episode::Episode, max_grasps: usize) {
    assert_eq!(
        episode.outcome,
        Outcome::BudgetSpent {
            budget: Budget::Grasps
        }
    );
    assert_eq!(grasps(episode), max_grasps);
}

#[test]
fn a_rejected_verdict_is_undone_and_never_released_on() {
    let (robot, episode) = cuff_caught_episode();
    let verified = verified_steps(&episode);
    assert!(
        !verified.is_empty(),
        "no grasp was verified: {:#?}",
        episode.steps
    );
    for step in &verified {
        let verdict = step.verdict.as_ref().unwrap();
        assert_eq!(verdict.decision, Decision::Rejected, "{verdict:?}");
        assert!(!released(step), "released on a rejected verdict: {step:?}");
        assert!(
            matches!(
                step.actions.last().map(|a| &a.action),
                Some(Action::Undo { .. })
            ),
            "{step:?}"
        );
    }
    assert_grasp_budget_spent(&episode, 2);
    assert!(
        robot.holds[0] && !robot.holds[1],
        "the first gripper keeps the garment"
    );
    // A rejected state is struck out: the next round decides another.
    let states: Vec<_> = episode
        .steps
        .iter()
        .filter(|s| s.verdict.is_some())
        .filter_map(|s| s.estimate.as_ref()?.state.clone())
        .collect();
    let mut distinct = states.clone();
    distinct.dedup();
    assert_eq!(distinct, states, "a rejected state was acted on again");
}

/// The shoulder the first plan aims at (0-based), and the other one: from
/// a dry run whose grasp misses.
fn first_target(vision: &VisionModule) -> [usize; 2] {
    let mut dry = ScriptedRobot::new(AfterGrasp::HeldAt(0), false);
    let one = at_most_grasps(1);
    let episode = run_episode(&mut dry, vision, &one, |_, _| {}).unwrap();
    let target = episode
        .steps
        .iter()
        .find_map(|s| s.grasp.as_ref())
        .map(|g| g.target.clone())
        .expect("a grasp was planned");
    let other = match target.as_str() {
        "left_shoulder" => "right_shoulder",
        _ => "left_shoulder",
    };
    [target.as_str(), other].map(|part| dry.model.part(part).expect("a shoulder").index())
}

#[test]
fn a_confirmed_grasp_of_a_shoulder_is_released_on() {
    // The script shows the garment held at the shoulder the first plan
    // aims at, where the gripper is: what the controller's model expects.
    let vision = ScriptedRobot::new(AfterGrasp::HeldAt(0), false).vision();
    let [node, _] = first_target(&vision);
    let mut robot = ScriptedRobot::new(AfterGrasp::HeldAt(node), true);
    let mut verdicts = Vec::new();
    let result = run_episode(&mut robot, &vision, &EpisodeParams::default(), |step, _| {
        verdicts.extend(step.verdict.clone());
    });
    // The script ends when the first gripper lets go.
    let error = result.unwrap_err().to_string();
    assert!(error.contains("the script ends"), "{error}");
    // States the painted shape is not are rejected, and struck out, until
    // the true one (node:10) is confirmed and the first gripper lets go.
    let (last, earlier) = verdicts.split_last().expect("a verdict");
    assert_eq!(last.decision, Decision::Confirmed, "{verdicts:#?}");
    assert!(last.expected.starts_with("held at node:10 "), "{last:?}");
    assert!(
        earlier.iter().all(|v| v.decision == Decision::Rejected),
        "{verdicts:#?}"
    );
    assert!(
        robot.actions.iter().any(|a| a == "open first"),
        "{:?}",
        robot.actions
    );
}

/// Grasps in an episode.
fn grasps(episode: &drape_episode::Episode) -> usize {
    (episode.steps.iter().flat_map(|s| &s.actions))
        .filter(|a| matches!(a.action, Action::Grasp { .. }))
        .count()
}

#[test]
fn the_grasp_budget_counts_grasps_and_not_the_turns_between_them() {
    let mut robot = ScriptedRobot::new(AfterGrasp::HeldAt(0), false);
    let vision = robot.vision();
    let params = at_most_grasps(2);
    let episode = run_episode(&mut robot, &vision, &params, |_, _| {}).unwrap();
    assert_grasp_budget_spent(&episode, 2);
    // Every grasp missed, and the holder turned after each for another
    // view: turns are not grasps.
    let actions: Vec<&Action> = (episode.steps.iter().flat_map(|s| &s.actions))
        .map(|a| &a.action)
        .collect();
    assert!(
        actions.iter().any(|a| matches!(a, Action::Turn { .. })),
        "{actions:?}"
    );
    for action in &actions {
        if let Action::Grasp { caught, .. } = action {
            assert!(!caught);
        }
    }
    assert!(robot.holds[0]);
}

#[test]
fn the_robot_time_budget_ends_an_episode_after_the_action_that_spends_it() {
    let mut robot = ScriptedRobot::new(AfterGrasp::HeldAt(0), false);
    let vision = robot.vision();
    // A missed grasp takes 3.5 s and a turn 2.25 s of the script's clock:
    // 10 s are spent within a few actions, well before 8 grasps.
    let params = EpisodeParams {
        max_robot_s: 10.0,
        ..EpisodeParams::default()
    };
    let episode = run_episode(&mut robot, &vision, &params, |_, _| {}).unwrap();
    assert_eq!(
        episode.outcome,
        Outcome::BudgetSpent {
            budget: Budget::RobotTime
        }
    );
    assert!(grasps(&episode) < 8);
    // No action began once the time was spent.
    let timed: Vec<_> = episode.steps.iter().flat_map(|s| &s.actions).collect();
    let (last, before) = timed.split_last().unwrap();
    let started: f64 = before.iter().map(|a| a.robot_s).sum();
    assert!(
        started < 10.0 && started + last.robot_s >= 10.0,
        "{timed:?}"
    );
    assert!(robot.holds[0]);
}

#[test]
fn an_unsure_verdict_is_undone_and_never_released_on() {
    // A verdict that can neither confirm nor reject: the painted look is
    // the model's own, but the thresholds leave every R in between.
    let model = GarmentModel::build(&GarmentSpec::with_defaults(Style::Pullover)).unwrap();
    let shoulder = model.part("left_shoulder").unwrap().index();
    let mut robot = ScriptedRobot::new(AfterGrasp::HeldAt(shoulder), true);
    let vision = VisionModule {
        verify: VerifyParams {
            confirm_overlap: 2.01,
            reject_overlap: 0.0,
            ..VerifyParams::default()
        },
        ..robot.vision()
    };
    let params = at_most_grasps(4);
    let episode = run_episode(&mut robot, &vision, &params, |_, _| {}).unwrap();
    let unsure = verified_steps(&episode);
    assert!(
        unsure.len() >= 2,
        "fewer than two grasps verified: {:#?}",
        episode.steps
    );
    for step in &unsure {
        assert_eq!(
            step.verdict.as_ref().unwrap().decision,
            Decision::Unsure,
            "{step:?}"
        );
        assert!(!released(step), "released on an unsure verdict: {step:?}");
        assert!(
            step.actions
                .iter()
                .any(|a| matches!(a.action, Action::Undo { .. })),
            "an unsure grasp kept: {step:?}"
        );
        assert!(step.known_hold.is_none(), "{step:?}");
    }
    // A state unsure twice at this hold is struck out: none is acted on a
    // third time.
    let states: Vec<_> = unsure
        .iter()
        .filter_map(|s| s.estimate.as_ref()?.state.clone())
        .collect();
    for state in &states {
        let times = states.iter().filter(|s| *s == state).count();
        assert!(times <= 2, "{state} acted on {times} times: {states:?}");
    }
    assert_ne!(episode.outcome, Outcome::BothShoulders);
    assert!(
        robot.holds[0] && !robot.holds[1],
        "the first gripper keeps the garment"
    );
}

#[test]
fn a_hidden_shoulder_is_sought_by_turning_then_given_up() {
    // Cloth lies in front of both shoulders in every look: the plan
    // refuses each as hidden; the holder turns for it a bounded number of
    // times, then takes the other shoulder, and last the lowest point.
    let mut robot = ScriptedRobot::new(AfterGrasp::HeldAt(0), false);
    robot.flap_m = Some(0.12);
    let mut vision = robot.vision();
    // The painted shape is the model's own, so the registration need not
    // reach far; so the flap, a disc of readings in the air, is not taken
    // for the shoulders' cloth.
    vision.grasp.register.reach_m = [0.05, 0.05];
    let params = at_most_grasps(8);
    let episode = run_episode(&mut robot, &vision, &params, |_, _| {}).unwrap();
    let whys: Vec<&str> = episode.steps.iter().map(|s| s.why.as_str()).collect();
    let hidden: Vec<&HiddenTarget> = episode
        .steps
        .iter()
        .filter_map(|s| s.hidden.as_ref())
        .collect();
    let turned = (hidden.iter())
        .filter(|h| matches!(h.then, HiddenThen::Turned { .. }))
        .count();
    assert!(turned >= 2, "{whys:#?}");
    // The first give-up follows max_hidden_turns turns for that part,
    // counted 1, 2, ...
    let first = (episode.steps.iter())
        .position(|s| {
            s.hidden
                .as_ref()
                .is_some_and(|h| h.then == HiddenThen::GivenUp)
        })
        .expect("a part given up");
    assert_eq!(first, params.max_hidden_turns, "{whys:#?}");
    let part = &episode.steps[first].hidden.as_ref().unwrap().part;
    for (k, step) in episode.steps[..first].iter().enumerate() {
        let hidden = step.hidden.as_ref().expect("a hidden target");
        assert_eq!(&hidden.part, part);
        assert_eq!(hidden.then, HiddenThen::Turned { turn: k + 1 });
    }
    assert!(whys[first].contains("stayed hidden"), "{whys:#?}");
    // A part given up is not aimed at again at this hold.
    for step in &episode.steps[first + 1..] {
        if let Some(grasp) = &step.grasp {
            assert_ne!(&grasp.target, part, "{whys:#?}");
        }
        if let Some(hidden) = &step.hidden {
            assert_ne!(&hidden.part, part, "{whys:#?}");
        }
    }
    assert!(robot.holds[0]);
}

#[test]
fn the_robot_clock_adds_up_each_action_of_a_scripted_episode_exactly() {
    // Grasps that catch the cuff instead of the shoulder: each round grasps
    // (two approach moves, the close, the carry to the goal) and undoes
    // (an open); an unsure estimate turns first.
    let (robot, episode) = cuff_caught_episode();
    let actions: Vec<_> = episode.steps.iter().flat_map(|s| &s.actions).collect();
    assert!(
        actions
            .iter()
            .any(|a| matches!(a.action, Action::Grasp { caught: true, .. })),
        "{actions:?}"
    );
    for timed in &actions {
        let expected = match timed.action {
            Action::Grasp { caught: true, .. } => 3.0 * MOVE_S + CLOSE_S,
            Action::Grasp { caught: false, .. } => 2.0 * MOVE_S + CLOSE_S,
            Action::Undo { .. } => OPEN_S,
            Action::Turn { .. } => TURN_S,
            Action::Release { .. } => OPEN_S + MOVE_S,
        };
        assert_eq!(timed.robot_s, expected, "{timed:?}");
    }
    // The episode's total is the robot's clock: looks take none of it.
    assert_eq!(episode.robot_s, robot.clock_s);
    let sum: f64 = actions.iter().map(|a| a.robot_s).sum();
    assert_eq!(sum, robot.clock_s);
}

/// Runs the scripted episode in which the second gripper takes the
/// shoulder the first plan aims at, the first gripper lets go, and its
/// grasp then shows the garment held also at `then` (`None`: the other
/// shoulder), with `vision`'s verdict.
fn spread_episode(
    then: Option<&str>,
    vision: &VisionModule,
) -> (drape_episode::Episode, [usize; 2]) {
    let [shoulder, other] = first_target(vision);
    let mut robot = ScriptedRobot::new(AfterGrasp::HeldAt(shoulder), true);
    // Depth tells the depth mirrors apart, as the verdicts need here: the
    // script paints one of them.
    robot.flap_m = Some(0.0);
    robot.then = Some(then.map_or(other, |part| robot.model.part(part).unwrap().index()));
    let episode = run_episode(&mut robot, vision, &EpisodeParams::default(), |_, _| {}).unwrap();
    assert!(robot.released, "{:#?}", episode.steps);
    (episode, [shoulder, other])
}

#[test]
fn both_shoulders_are_reported_once_the_goal_check_confirms_the_spread() {
    let vision = ScriptedRobot::new(AfterGrasp::HeldAt(0), false).vision();
    let (episode, [shoulder, other]) = spread_episode(None, &vision);
    let whys: Vec<&str> = episode.steps.iter().map(|s| s.why.as_str()).collect();
    assert_eq!(episode.outcome, Outcome::BothShoulders, "{whys:#?}");
    let check = (episode.steps.last().and_then(|s| s.goal_check.as_ref()))
        .expect("the goal check ran on the last round");
    assert_eq!(check.decision, Decision::Confirmed, "{}", check.reason);
    assert!(check.margin >= vision.verify.held_margin, "{check:#?}");
    let model = GarmentModel::build(&GarmentSpec::with_defaults(Style::Pullover)).unwrap();
    let name = |node: usize| {
        (model.parts.iter().find(|p| p.node.index() == node))
            .map(|p| p.name.clone())
            .unwrap()
    };
    let believed: Vec<(Hand, &str)> = (episode.believed.iter())
        .map(|b| (b.hand, b.part.as_str()))
        .collect();
    assert_eq!(
        believed,
        [
            (Hand::Second, name(shoulder).as_str()),
            (Hand::First, name(other).as_str())
        ]
    );
}

#[test]
fn a_shoulder_and_the_neck_held_are_not_reported_as_both_shoulders() {
    // The second grasp, aimed at the other shoulder, takes the neck; the
    // paper's verdict is made lax enough to confirm it, so that only the
    // goal check stands between the spread and a false success.
    let strict = ScriptedRobot::new(AfterGrasp::HeldAt(0), false).vision();
    let vision = VisionModule {
        verify: VerifyParams {
            confirm_overlap: 0.5,
            reject_overlap: 0.0,
            ..strict.verify.clone()
        },
        ..strict
    };
    let (episode, _) = spread_episode(Some("neck"), &vision);
    let whys: Vec<&str> = episode.steps.iter().map(|s| s.why.as_str()).collect();
    assert!(
        matches!(episode.outcome, Outcome::SpreadUnconfirmed { .. }),
        "{:?}: {whys:#?}",
        episode.outcome
    );
    let check = (episode.steps.last().and_then(|s| s.goal_check.as_ref()))
        .expect("the goal check ran on the last round");
    assert_eq!(check.decision, Decision::Rejected, "{}", check.reason);
    let first = episode
        .believed
        .iter()
        .find(|b| b.hand == Hand::First)
        .unwrap();
    assert_eq!(first.part, "neck", "{:?}", episode.believed);
}
