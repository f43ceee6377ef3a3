//! The loop itself (see the crate docs).

use drape_estimate::{Estimator, Observation, PointKind, StateEstimate};
use drape_garment::{HoldSpec, NodeId};
use drape_geom::{Point3, Pose, Real, Rotation, Vector3};
use drape_grasp::{GraspError, GraspPlan, plan_grasp};
use drape_predict::PredictionSet;
use drape_robot::{Hand, Robot};
use drape_verify::held::CONFUSIONS;
use drape_verify::{Decision, Expectation, Verdict, verify, what_instead, what_spread};

use crate::{
    Action, BelievedHold, Budget, Episode, EpisodeError, EpisodeParams, EstimateSummary,
    GraspSummary, HiddenTarget, HiddenThen, Outcome, Step, StepData, TimedAction, Vision,
};

const SHOULDERS: [&str; 2] = ["left_shoulder", "right_shoulder"];

/// How many of the estimate's other states a rejected verdict tries, to
/// name what the look shows instead: each costs a two-hold solve and a
/// verification (tens of milliseconds).
const ALTERNATIVES: usize = 3;

/// Runs one episode on `robot`, whose garment hangs from one gripper, until
/// both shoulders are held, the garment is dropped, or the budget is
/// spent. `on_step` sees every round as it ends (to record it, say).
pub fn run_episode<R: Robot>(
    robot: &mut R,
    vision: &Vision,
    params: &EpisodeParams,
    mut on_step: impl FnMut(&Step, &StepData),
) -> Result<Episode, EpisodeError> {
    let shoulders = SHOULDERS.map(|name| vision.model.part(name));
    let [Some(left), Some(right)] = shoulders else {
        return Err(EpisodeError::NoShoulders(vision.model.style));
    };
    let holder = [Hand::First, Hand::Second]
        .into_iter()
        .find(|&h| robot.holds(h))
        .unwrap_or(Hand::First);
    let robot_clock = robot.clock_s();
    let mut controller = Controller {
        presentation: robot.gripper_pose(holder),
        robot,
        vision,
        params,
        shoulders: [left, right],
        holder,
        known: None,
        turns_at_known: 0,
        matched: false,
        rejected: Vec::new(),
        unsure: Vec::new(),
        hidden_turns: 0,
        given_up: Vec::new(),
        actions: 0,
        grasps: 0,
        started_s: robot_clock,
        looks: 0,
        steps: Vec::new(),
        believed: Vec::new(),
    };
    let outcome = loop {
        if !controller.robot.holds(controller.holder) {
            break Outcome::Dropped;
        }
        if let Some(budget) = controller.budget_spent() {
            break Outcome::BudgetSpent { budget };
        }
        if let Some(outcome) = controller.round(&mut on_step)? {
            break outcome;
        }
    };
    if controller.believed.is_empty()
        && let Some(node) = controller.known
    {
        controller.believed = vec![BelievedHold {
            hand: controller.holder,
            part: controller.part_name(node),
        }];
    }
    let robot_s = controller
        .steps
        .iter()
        .flat_map(|s| &s.actions)
        .map(|a| a.robot_s)
        .sum();
    Ok(Episode {
        steps: controller.steps,
        outcome,
        actions: controller.actions,
        looks: controller.looks,
        robot_s,
        holder: controller.holder,
        believed: controller.believed,
    })
}

struct Controller<'a, R: Robot> {
    robot: &'a mut R,
    vision: &'a Vision,
    params: &'a EpisodeParams,
    shoulders: [NodeId; 2],
    /// Where the garment hung when the episode began: the cameras see it
    /// best there, so a new holder brings it back there.
    presentation: Option<Pose>,
    holder: Hand,
    /// The hold the controller made and verified.
    known: Option<NodeId>,
    /// Rounds the known hold has turned for the other shoulder.
    turns_at_known: usize,
    /// Whether an estimate has found the garment to match its model: the
    /// first hold's question, not asked again after a regrasp (a garment
    /// taken at its lowest point hangs less like the model's lift).
    matched: bool,
    /// States a verdict rejected at the present hold.
    rejected: Vec<HoldSpec>,
    /// States a verdict was unsure of at the present hold.
    unsure: Vec<HoldSpec>,
    /// Turns at this hold for the target the plan found hidden.
    hidden_turns: usize,
    /// Targets given up at this hold: they stayed hidden.
    given_up: Vec<String>,
    actions: usize,
    grasps: usize,
    /// The robot's clock when the episode began.
    started_s: Real,
    looks: usize,
    steps: Vec<Step>,
    /// What the goal check believes both grippers hold, once it ran.
    believed: Vec<BelievedHold>,
}

/// What one round saw and did, built up as it goes.
struct Round {
    step: Step,
    looks: Vec<Observation>,
    estimate: Option<StateEstimate>,
    /// The states the estimate matched.
    set: Option<PredictionSet>,
    plan: Option<GraspPlan>,
    verify_look: Option<Observation>,
    expected: Option<Expectation>,
}

impl<R: Robot> Controller<'_, R> {
    fn round(
        &mut self,
        on_step: &mut impl FnMut(&Step, &StepData),
    ) -> Result<Option<Outcome>, EpisodeError> {
        let mut round = Round {
            step: Step {
                number: self.steps.len() + 1,
                holder: self.holder,
                known_hold: self.known.map(HoldSpec::Node),
                estimate: None,
                grasp: None,
                verdict: None,
                goal_check: None,
                hidden: None,
                actions: Vec::new(),
                why: String::new(),
            },
            looks: Vec::new(),
            estimate: None,
            set: None,
            plan: None,
            verify_look: None,
            expected: None,
        };
        let outcome = self.play(&mut round)?;
        let data = StepData {
            looks: &round.looks,
            estimate: round.estimate.as_ref(),
            set: round.set.as_ref(),
            model: &self.vision.model,
            plan: round.plan.as_ref(),
            verify_look: round.verify_look.as_ref(),
            expected: round.expected.as_ref(),
        };
        on_step(&round.step, &data);
        self.steps.push(round.step);
        Ok(outcome)
    }

    /// The round's work; `Some` when the episode is over.
    fn play(&mut self, round: &mut Round) -> Result<Option<Outcome>, EpisodeError> {
        let Some(estimate) = self.look_and_estimate(round)? else {
            return Ok(None);
        };
        let set = self.set_for_round();
        let plan = match plan_grasp(
            &round.looks[0],
            &estimate,
            &set,
            &self.vision.model,
            &self.vision.grasp,
        ) {
            Ok(plan) => plan,
            Err(GraspError::TargetHidden { part, .. }) if self.known.is_none() => {
                // Sought from other sides, up to a bound; then the other
                // shoulder or the lowest point instead.
                round.estimate = Some(estimate);
                self.hidden_turns += 1;
                if self.hidden_turns > self.params.max_hidden_turns {
                    self.hidden_turns = 0;
                    round.step.hidden = Some(HiddenTarget {
                        part: part.clone(),
                        then: HiddenThen::GivenUp,
                    });
                    self.given_up.push(part.clone());
                    let instead = match self.targets().first() {
                        Some(other) => format!("the {other} or the lowest point"),
                        None => "the lowest point".into(),
                    };
                    round.step.why = format!(
                        "the {part} stayed hidden through {} turns: taking {instead} instead",
                        self.params.max_hidden_turns
                    );
                    return Ok(None);
                }
                round.step.why = format!(
                    "the {part} is hidden: turning to show it ({} of {} turns)",
                    self.hidden_turns, self.params.max_hidden_turns
                );
                round.step.hidden = Some(HiddenTarget {
                    part,
                    then: HiddenThen::Turned {
                        turn: self.hidden_turns,
                    },
                });
                return self.turn(round).map(|_| None);
            }
            Err(e) => {
                round.step.why = format!("no grasp: {e}");
                round.estimate = Some(estimate);
                if let (Some(node), GraspError::TargetHidden { part, .. }) = (self.known, &e) {
                    round.step.hidden = Some(HiddenTarget {
                        part: part.clone(),
                        then: HiddenThen::TurnedAtKnown,
                    });
                    // Holding a shoulder, the other one hidden: the turns
                    // of a known hold, doubted after as many.
                    return self.turn_at_known(round, node);
                }
                return self.turn(round).map(|_| None);
            }
        };
        round.step.grasp = Some(summary_of(&plan));
        let shoulder = self.shoulder_of(&plan.target);
        if let Some(node) = self.known
            && shoulder.is_none()
            && round.looks.len() == 1
        {
            round.estimate = Some(estimate);
            round.plan = Some(plan);
            // Holding a shoulder, the lowest point would give it up: look
            // from another side for the other shoulder first.
            round.step.why = "the other shoulder is not graspable from here".into();
            return self.turn_at_known(round, node);
        }
        if self.budget_spent().is_some() {
            round.step.why = "the budget was spent before the grasp".into();
            round.estimate = Some(estimate);
            round.plan = Some(plan);
            return Ok(None);
        }
        let outcome = self.grasp_and_verify(round, &estimate, &set, &plan, shoulder)?;
        round.estimate = Some(estimate);
        round.plan = Some(plan);
        Ok(outcome)
    }

    /// A turn at the known hold `node` for a view of the other shoulder,
    /// or, after [`EpisodeParams::max_turns_at_known`] of them, the hold
    /// doubted and estimated again.
    fn turn_at_known(
        &mut self,
        round: &mut Round,
        node: NodeId,
    ) -> Result<Option<Outcome>, EpisodeError> {
        if self.turns_at_known >= self.params.max_turns_at_known {
            // Seen from three sides, the other shoulder never showed.
            round.step.why = format!(
                "the other shoulder never showed at the known hold {}: estimating the hold again",
                HoldSpec::Node(node)
            );
            self.known = None;
            self.turns_at_known = 0;
            return Ok(None);
        }
        self.turns_at_known += 1;
        self.turn(round).map(|_| None)
    }

    /// The prediction set this round matches: the known hold's states, or
    /// every state not rejected at this hold.
    fn set_for_round(&self) -> PredictionSet {
        let set = &self.vision.set;
        let keep = |held: &HoldSpec| match self.known {
            Some(node) => *held == HoldSpec::Node(node),
            None => !self.rejected.contains(held),
        };
        PredictionSet {
            garment: set.garment.clone(),
            states: set
                .states
                .iter()
                .filter(|s| keep(&s.held))
                .cloned()
                .collect(),
        }
    }

    /// The shoulders still to take: the other one when one is held, less
    /// those that stayed hidden at this hold (none left: the lowest point).
    fn targets(&self) -> Vec<String> {
        let names = SHOULDERS.iter().zip(self.shoulders);
        names
            .filter(|&(_, node)| Some(node) != self.known)
            .map(|(name, _)| name.to_string())
            .filter(|name| !self.given_up.contains(name))
            .collect()
    }

    /// Looks, estimates, and looks again after a turn while unsure.
    fn look_and_estimate(
        &mut self,
        round: &mut Round,
    ) -> Result<Option<StateEstimate>, EpisodeError> {
        let mut params = drape_estimate::EstimateParams {
            targets: Some(self.targets()),
            ..self.vision.estimate.clone()
        };
        if self.known.is_some() {
            // The hold is known: the selection by length and the contour
            // consistency tell states apart, and there are none to tell
            // apart, only the next point to find.
            params.length_tolerance = Real::INFINITY;
            params.consistency_min_iou = 0.0;
        }
        if self.matched {
            // Whether the garment matches the model at all was the first
            // hold's question; here a poorer fit is the hold's own.
            params.min_best_r = 0.0;
        }
        let set = self.set_for_round();
        if set.states.is_empty() {
            // Every state was rejected here: start afresh.
            self.rejected.clear();
            self.unsure.clear();
            round.step.why = "every state was rejected at this hold; starting afresh".into();
            return Ok(None);
        }
        round.set = Some(set.clone());
        let mut estimator = Estimator::new(set, self.vision.model.clone(), params)?;
        let mut turns = 0;
        loop {
            round.looks.insert(0, self.observe()?);
            let estimate = match estimator.estimate(&round.looks) {
                Ok(estimate) => estimate,
                Err(e) => {
                    round.step.why = format!("no estimate: {e}");
                    self.turn(round)?;
                    return Ok(None);
                }
            };
            round.step.estimate = Some(self.summary(&estimate, round.looks.len()));
            self.matched |= estimate.decision.chosen.is_some();
            let unsure = estimate.decision.chosen.is_none()
                || (self.known.is_none()
                    && estimate.decision.confidence < self.params.unsure_below);
            if !unsure {
                return Ok(Some(estimate));
            }
            if turns >= self.params.max_turns_per_round || self.budget_spent().is_some() {
                if estimate.decision.chosen.is_none() {
                    round.step.why = format!("no decision: {}", estimate.decision.reason);
                    round.estimate = Some(estimate);
                    return Ok(None);
                }
                return Ok(Some(estimate));
            }
            self.turn(round)?;
            turns += 1;
        }
    }

    fn summary(&self, estimate: &StateEstimate, looks: usize) -> EstimateSummary {
        let chosen = estimate.decision.chosen.as_ref();
        EstimateSummary {
            state: chosen.map(|c| c.held.to_string()),
            mirrored: chosen.is_some_and(|c| c.mirrored),
            confidence: estimate.decision.confidence,
            reason: estimate.decision.reason.clone(),
            looks,
            hold_known: self.known.is_some(),
        }
    }

    fn observe(&mut self) -> Result<Observation, EpisodeError> {
        self.looks += 1;
        self.robot.observe().map_err(robot_error)
    }

    /// The budget that is spent, if one is.
    fn budget_spent(&self) -> Option<Budget> {
        if self.grasps >= self.params.max_grasps {
            Some(Budget::Grasps)
        } else if self.robot.clock_s() - self.started_s >= self.params.max_robot_s {
            Some(Budget::RobotTime)
        } else {
            None
        }
    }

    /// Records `action`, begun when the robot's clock read `started_s`.
    fn act(&mut self, round: &mut Round, action: Action, started_s: Real) {
        self.actions += 1;
        self.grasps += usize::from(matches!(action, Action::Grasp { .. }));
        let robot_s = self.robot.clock_s() - started_s;
        round.step.actions.push(TimedAction { action, robot_s });
    }

    /// Turns the holder about the vertical through its grip point.
    fn turn(&mut self, round: &mut Round) -> Result<(), EpisodeError> {
        if self.budget_spent().is_some() {
            return Ok(());
        }
        let Some(pose) = self.robot.gripper_pose(self.holder) else {
            return Ok(());
        };
        let angle = self.params.turn_rad;
        let turn = Rotation::from_axis_angle(&Vector3::z_axis(), angle);
        let turned = Pose::from_parts(pose.translation, turn * pose.rotation);
        let started_s = self.robot.clock_s();
        self.robot
            .move_gripper(self.holder, &turned)
            .map_err(robot_error)?;
        self.act(
            round,
            Action::Turn {
                hand: self.holder,
                angle_deg: angle.to_degrees(),
            },
            started_s,
        );
        Ok(())
    }

    /// The shoulder a target names, if it is one.
    fn shoulder_of(&self, target: &PointKind) -> Option<NodeId> {
        match target {
            PointKind::TargetPart { node, .. } => self
                .shoulders
                .into_iter()
                .find(|s| s.0 == *node && Some(*s) != self.known),
            PointKind::LowestPoint => None,
        }
    }

    /// Steps 3 to 5 of the crate docs.
    fn grasp_and_verify(
        &mut self,
        round: &mut Round,
        estimate: &StateEstimate,
        set: &PredictionSet,
        plan: &GraspPlan,
        shoulder: Option<NodeId>,
    ) -> Result<Option<Outcome>, EpisodeError> {
        let free = self.holder.other();
        let started_s = self.robot.clock_s();
        let caught = self.grasp(free, plan)?;
        self.act(
            round,
            Action::Grasp {
                hand: free,
                target: plan.target.to_string(),
                caught,
            },
            started_s,
        );
        if !caught {
            // The same look would plan the same grasp: look from elsewhere.
            round.step.why = "the grasp caught no cloth; turning for another view".into();
            return self.turn(round).map(|_| None);
        }
        let Some(node) = shoulder else {
            round.step.why = "took the lowest point; the hold is unknown from here".into();
            self.release(round, None)?;
            return Ok(None);
        };
        let verdict = self.verify(round, estimate, set, plan, node)?;
        let decision = verdict.as_ref().map(|v| v.decision);
        round.step.verdict = verdict;
        match decision {
            Some(Decision::Confirmed) => {}
            Some(Decision::Rejected) => {
                self.undo(round, estimate, true)?;
                return Ok(None);
            }
            // Unsure is not yes, nor is a verdict that could not be formed:
            // letting go on it would make an unverified hold the known one.
            // Undone, and looked at from another side; a state left unsure
            // twice at this hold is struck out as a rejected one is.
            Some(Decision::Unsure) | None => {
                let state = estimate.decision.chosen.as_ref().map(|c| c.held);
                let again = state.is_some_and(|s| self.unsure.contains(&s));
                self.unsure.extend(state);
                self.undo(round, estimate, again)?;
                return self.turn(round).map(|_| None);
            }
        }
        if self.known.is_some() {
            return Ok(Some(self.check_goal(round)));
        }
        round.step.why = "the first shoulder is held; the other gripper lets go".into();
        self.release(round, Some(node))?;
        Ok(None)
    }

    /// Step 6 of the crate docs: the spread, after the second shoulder's
    /// grasp was confirmed, against the spreads a user would confuse with
    /// both shoulders, on the verdict's look.
    fn check_goal(&mut self, round: &mut Round) -> Outcome {
        let second = self.holder.other();
        let v = &self.vision;
        let judgement = match (&round.verify_look, self.robot.gripper_pose(second)) {
            (Some(look), Some(at)) => what_spread(
                look,
                &v.model,
                &v.set,
                &round.looks[0].world_from_grip,
                &Point3::from(at.translation.vector),
                (SHOULDERS[0], SHOULDERS[1]),
                &CONFUSIONS,
                &v.hang,
                &v.verify,
            )
            .map_err(|e| e.to_string()),
            _ => Err("the second gripper's pose is unknown".into()),
        };
        let judgement = match judgement {
            Ok(judgement) => judgement,
            Err(e) => {
                round.step.why = format!("the second shoulder is held, but no goal check: {e}");
                return Outcome::SpreadUnconfirmed { reason: e };
            }
        };
        // Silhouettes do not tell a spread from its turned-about twin (the
        // same two parts in the other hands): the holder's part is the one
        // the controller verified, when the spread believed has it.
        let (mut first_part, mut second_part) = judgement.believed.clone();
        let known = self.known.map(|node| self.part_name(node));
        if known.as_ref() == Some(&second_part) {
            std::mem::swap(&mut first_part, &mut second_part);
        }
        self.believed = vec![
            BelievedHold {
                hand: self.holder,
                part: first_part,
            },
            BelievedHold {
                hand: second,
                part: second_part,
            },
        ];
        let outcome = match judgement.decision {
            Decision::Confirmed => {
                round.step.why = format!("both shoulders held: done ({})", judgement.reason);
                Outcome::BothShoulders
            }
            _ => {
                let believed: Vec<&str> = self.believed.iter().map(|b| b.part.as_str()).collect();
                round.step.why = format!(
                    "the second shoulder's grasp is confirmed, but the goal check is {}: {}; \
                     stopping, believing {} held",
                    format!("{:?}", judgement.decision).to_lowercase(),
                    judgement.reason,
                    believed.join(" and ")
                );
                Outcome::SpreadUnconfirmed {
                    reason: judgement.reason.clone(),
                }
            }
        };
        round.step.goal_check = Some(judgement);
        outcome
    }

    /// The part at `node`, by name when it has one.
    fn part_name(&self, node: NodeId) -> String {
        let parts = &self.vision.model.parts;
        match parts.iter().find(|p| p.node == node) {
            Some(part) => part.name.clone(),
            None => format!("node {}", node.index() + 1),
        }
    }

    /// Pre-grasp, grasp, close, and when it caught, the goal.
    fn grasp(&mut self, hand: Hand, plan: &GraspPlan) -> Result<bool, EpisodeError> {
        let robot = &mut *self.robot;
        robot
            .move_gripper(hand, &plan.world_from_pre_grasp)
            .map_err(robot_error)?;
        robot
            .move_gripper(hand, &plan.world_from_grasp)
            .map_err(robot_error)?;
        let caught = robot.close(hand).map_err(robot_error)?;
        if caught {
            robot
                .move_gripper(hand, &plan.world_from_goal)
                .map_err(robot_error)?;
        }
        Ok(caught)
    }

    /// Section VI: the look after the grasp against the model held at the
    /// estimated state and at the grasped shoulder where the gripper is.
    fn verify(
        &mut self,
        round: &mut Round,
        estimate: &StateEstimate,
        set: &PredictionSet,
        plan: &GraspPlan,
        node: NodeId,
    ) -> Result<Option<Verdict>, EpisodeError> {
        let chosen = estimate.decision.chosen.as_ref();
        let (Some(chosen), Some(at)) = (chosen, self.robot.gripper_pose(self.holder.other()))
        else {
            return Ok(None);
        };
        let state = &set.states[chosen.index];
        let look = self.observe()?;
        let first = round.looks[0].world_from_grip;
        let second_at = Point3::from(at.translation.vector);
        let v = &self.vision;
        let expected = Expectation::two_holds(
            &v.model,
            state,
            plan.mirror.mirrored,
            &first,
            node.index(),
            &second_at,
            &v.hang,
        );
        let mut verdict = expected
            .as_ref()
            .map_err(Clone::clone)
            .and_then(|expected| verify(&look, expected, &v.verify));
        if let Ok(rejected) = verdict.as_mut()
            && rejected.decision == Decision::Rejected
        {
            let alternatives = self.alternatives(estimate, set, &first, &second_at);
            rejected.instead = what_instead(&look, &alternatives, &self.vision.verify);
        }
        round.expected = expected.ok();
        round.verify_look = Some(look);
        // A verdict that cannot be formed (an image of the wrong size, the
        // model unable to hold there) rejects nothing: the step says so.
        Ok(match verdict {
            Ok(verdict) => Some(verdict),
            Err(e) => {
                round.step.why = format!("no verdict: {e}");
                None
            }
        })
    }

    /// What else the look after a grasp may show: each of the estimate's
    /// next [`ALTERNATIVES`] states in the first view's ranking (other
    /// holds, not dropped), held also at its node nearest the grasping
    /// gripper `second_at`.
    fn alternatives(
        &self,
        estimate: &StateEstimate,
        set: &PredictionSet,
        first: &Pose,
        second_at: &Point3,
    ) -> Vec<Expectation> {
        let chosen = estimate.decision.chosen.as_ref().map(|c| c.held);
        let mut holds = Vec::new();
        let candidates = (estimate.views[0].candidates.iter())
            .filter(|c| c.dropped.is_none() && Some(c.held) != chosen)
            .filter(|c| {
                let new = !holds.contains(&c.held);
                holds.push(c.held);
                new
            })
            .take(ALTERNATIVES);
        let v = &self.vision;
        candidates
            .filter_map(|c| {
                let state = &set.states[c.index];
                let placed = state.place(first, c.mirrored);
                let nearest = (0..placed.len()).min_by(|&a, &b| {
                    let d = |i: usize| (placed[i] - second_at).norm();
                    d(a).total_cmp(&d(b))
                })?;
                Expectation::two_holds(
                    &v.model, state, c.mirrored, first, nearest, second_at, &v.hang,
                )
                .ok()
            })
            .collect()
    }

    /// Opens the grasping gripper after a verdict that did not confirm the
    /// grasp, and strikes the state out when `strike` (a rejection, or a
    /// second unsure verdict).
    fn undo(
        &mut self,
        round: &mut Round,
        estimate: &StateEstimate,
        strike: bool,
    ) -> Result<(), EpisodeError> {
        let free = self.holder.other();
        let started_s = self.robot.clock_s();
        self.robot.open(free).map_err(robot_error)?;
        self.act(round, Action::Undo { hand: free }, started_s);
        let rejected = round
            .step
            .verdict
            .as_ref()
            .is_some_and(|v| v.decision == Decision::Rejected);
        if strike && let Some(chosen) = &estimate.decision.chosen {
            self.rejected.push(chosen.held);
        }
        round.step.why = match (rejected, self.known) {
            // The hold the controller believed it had made is what the
            // verdict doubts: from here the hold is estimated again.
            (true, Some(node)) => {
                self.known = None;
                format!(
                    "the verdict rejected the known hold {}: undone; estimating the hold again",
                    HoldSpec::Node(node)
                )
            }
            (true, None) => "the verdict rejected the state: undone, and struck out".into(),
            (false, _) => match (&round.step.verdict, strike) {
                (Some(_), false) => {
                    "the verdict is unsure: undone, not let go on; looking from another side".into()
                }
                (Some(_), true) => {
                    "the verdict is unsure again for this state: undone, and struck out".into()
                }
                (None, _) => format!(
                    "{}; undone, not let go on",
                    match round.step.why.is_empty() {
                        true => "no verdict",
                        false => round.step.why.as_str(),
                    }
                ),
            },
        };
        Ok(())
    }

    /// The holder lets go; the new holder, now holding `known` (when it is
    /// a part), brings the garment back before the cameras.
    fn release(&mut self, round: &mut Round, known: Option<NodeId>) -> Result<(), EpisodeError> {
        let old = self.holder;
        let started_s = self.robot.clock_s();
        self.robot.open(old).map_err(robot_error)?;
        self.holder = old.other();
        self.known = known;
        self.turns_at_known = 0;
        self.rejected.clear();
        self.unsure.clear();
        self.hidden_turns = 0;
        self.given_up.clear();
        if let (Some(presentation), Some(now)) =
            (self.presentation, self.robot.gripper_pose(self.holder))
        {
            // Back where the garment first hung, keeping the gripper's own
            // orientation (its goal pose is parallel to the first grip).
            let back = Pose::from_parts(presentation.translation, now.rotation);
            self.robot
                .move_gripper(self.holder, &back)
                .map_err(robot_error)?;
        }
        self.act(round, Action::Release { hand: old }, started_s);
        Ok(())
    }
}

fn robot_error(e: impl std::error::Error + Send + Sync + 'static) -> EpisodeError {
    EpisodeError::Robot(Box::new(e))
}

fn summary_of(plan: &GraspPlan) -> GraspSummary {
    let at = |pose: &Pose| pose.translation.vector.into();
    GraspSummary {
        target: plan.target.to_string(),
        point_in_world: plan.point_in_world,
        grasp_at: at(&plan.world_from_grasp),
        goal_at: at(&plan.world_from_goal),
    }
}
