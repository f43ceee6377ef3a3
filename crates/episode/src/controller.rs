//! The loop itself (see the crate docs).

use drape_estimate::{EstimateParams, Estimator, Observation, PointKind, StateEstimate};
use drape_garment::{HoldSpec, NodeId};
use drape_geom::{Point3, Pose, Real, Rotation, Vector3};
use drape_grasp::{GraspError, GraspPlan, plan_grasp};
use drape_predict::{Mirror, PredictedState};
use drape_robot::{Hand, Robot};
use drape_verify::held::CONFUSIONS;
use drape_verify::{Decision, Expectation, verify, what_instead, what_spread};

use crate::{
    Action, BelievedHold, Budget, Episode, EpisodeError, EpisodeParams, EstimateSummary,
    GraspSummary, HiddenTarget, HiddenThen, Outcome, Step, StepData, TimedAction, VisionModule,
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
    vision: &VisionModule,
    params: &EpisodeParams,
    mut on_step: impl FnMut(&Step, &StepData),
) -> Result<Episode, EpisodeError> {
    let shoulders = SHOULDERS.map(|name| vision.model.part(name));
    let [Some(left), Some(right)] = shoulders else {
        return Err(EpisodeError::NoShoulders(vision.model.style));
    };
    // One estimator for the whole set, asked each round among the round's
    // states with the round's parameters (which name their own targets).
    let estimate = EstimateParams {
        targets: None,
        ..vision.estimate.clone()
    };
    let estimator = Estimator::new(vision.set.clone(), vision.model.clone(), estimate)?;
    let holder = [Hand::First, Hand::Second]
        .into_iter()
        .find(|&h| robot.holds(h))
        .unwrap_or(Hand::First);
    let robot_clock = robot.clock_s();
    let mut controller = Controller {
        presentation: robot.gripper_pose(holder),
        robot,
        vision,
        estimator,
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
    vision: &'a VisionModule,
    /// Section IV on the vision module's whole set; each round estimates
    /// among its own states, so candidates index into the whole set.
    estimator: Estimator,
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
    /// The looks the estimate used, newest first.
    looks: Vec<Observation>,
    stage: Stage,
}

/// How far a round got. Each stage keeps what the ones before it found, so
/// what a round recorded is what it reached, on whichever path it ended.
#[expect(
    clippy::large_enum_variant,
    reason = "one per round, moved from stage to stage and never stored in bulk"
)]
enum Stage {
    /// No states to match (every one struck out at this hold).
    Started,
    /// Matching the round's states, which the looks could not be matched
    /// with.
    Matching,
    /// The looks matched the round's states (the estimate's indices are
    /// the vision module's whole set's).
    Estimated { estimate: StateEstimate },
    /// A grasp planned on the estimate.
    Planned {
        estimate: StateEstimate,
        plan: GraspPlan,
    },
    /// The grasp made, and the look after it compared with what the
    /// estimate expected (`None`: the model could not be held there).
    Verified {
        estimate: StateEstimate,
        plan: GraspPlan,
        look: Observation,
        expected: Option<Expectation>,
    },
}

impl Stage {
    /// The round's estimate, when it got that far.
    fn estimated(&self) -> Option<&StateEstimate> {
        match self {
            Stage::Started | Stage::Matching => None,
            Stage::Estimated { estimate }
            | Stage::Planned { estimate, .. }
            | Stage::Verified { estimate, .. } => Some(estimate),
        }
    }

    /// What a recorder sees of the stage reached, the estimate's states
    /// those of the vision module's `vision`.
    fn data<'a>(&'a self, looks: &'a [Observation], vision: &'a VisionModule) -> StepData<'a> {
        let (estimate, plan, verify_look, expected) = match self {
            Stage::Started | Stage::Matching => (None, None, None, None),
            Stage::Estimated { estimate } => (Some(estimate), None, None, None),
            Stage::Planned { estimate, plan } => (Some(estimate), Some(plan), None, None),
            Stage::Verified {
                estimate,
                plan,
                look,
                expected,
            } => (Some(estimate), Some(plan), Some(look), expected.as_ref()),
        };
        let started = matches!(self, Stage::Started);
        StepData {
            looks,
            estimate,
            set: (!started).then_some(&vision.set),
            model: &vision.model,
            plan,
            verify_look,
            expected,
        }
    }

    /// The matching stage, with the estimate it came to.
    fn estimated_as(self, estimate: StateEstimate) -> Stage {
        match self {
            Stage::Matching => Stage::Estimated { estimate },
            _ => unreachable!("an estimate is made on the round's states"),
        }
    }

    /// The estimated stage, planned.
    fn planned(self, plan: GraspPlan) -> Stage {
        match self {
            Stage::Estimated { estimate } => Stage::Planned { estimate, plan },
            _ => unreachable!("a plan is made on an estimate"),
        }
    }

    /// The planned stage, verified on `look`.
    fn verified(self, look: Observation, expected: Option<Expectation>) -> Stage {
        match self {
            Stage::Planned { estimate, plan } => Stage::Verified {
                estimate,
                plan,
                look,
                expected,
            },
            _ => unreachable!("a grasp is verified after it is planned"),
        }
    }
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
            stage: Stage::Started,
        };
        let outcome = self.play(&mut round)?;
        on_step(&round.step, &round.stage.data(&round.looks, self.vision));
        self.steps.push(round.step);
        Ok(outcome)
    }

    /// The round's work; `Some` when the episode is over.
    fn play(&mut self, round: &mut Round) -> Result<Option<Outcome>, EpisodeError> {
        if !self.look_and_estimate(round)? {
            return Ok(None);
        }
        let Some(estimate) = round.stage.estimated() else {
            return Ok(None);
        };
        let v = &self.vision;
        let plan = match plan_grasp(&round.looks[0], estimate, &v.set, &v.model, &v.grasp) {
            Ok(plan) => plan,
            Err(e) => return self.no_plan(&mut round.step, e),
        };
        round.step.grasp = Some(summary_of(&plan));
        let shoulder = self.shoulder_of(&plan.target);
        round.stage = std::mem::replace(&mut round.stage, Stage::Started).planned(plan);
        if let Some(node) = self.known
            && shoulder.is_none()
            && round.looks.len() == 1
        {
            // Holding a shoulder, the lowest point would give it up: look
            // from another side for the other shoulder first.
            round.step.why = "the other shoulder is not graspable from here".into();
            return self.turn_at_known(&mut round.step, node);
        }
        if self.budget_spent().is_some() {
            round.step.why = "the budget was spent before the grasp".into();
            return Ok(None);
        }
        self.grasp_and_verify(round, shoulder)
    }

    /// What a round does when no grasp could be planned: for a target the
    /// plan found hidden, turns to show it, up to a bound, then gives it up
    /// at this hold for the other shoulder or the lowest point.
    fn no_plan(&mut self, step: &mut Step, e: GraspError) -> Result<Option<Outcome>, EpisodeError> {
        match (e, self.known) {
            (GraspError::TargetHidden { part, .. }, None) => {
                self.hidden_turns += 1;
                if self.hidden_turns > self.params.max_hidden_turns {
                    self.hidden_turns = 0;
                    step.hidden = Some(HiddenTarget {
                        part: part.clone(),
                        then: HiddenThen::GivenUp,
                    });
                    self.given_up.push(part.clone());
                    let instead = match self.targets().first() {
                        Some(other) => format!("the {other} or the lowest point"),
                        None => "the lowest point".into(),
                    };
                    step.why = format!(
                        "the {part} stayed hidden through {} turns: taking {instead} instead",
                        self.params.max_hidden_turns
                    );
                    return Ok(None);
                }
                step.why = format!(
                    "the {part} is hidden: turning to show it ({} of {} turns)",
                    self.hidden_turns, self.params.max_hidden_turns
                );
                step.hidden = Some(HiddenTarget {
                    part,
                    then: HiddenThen::Turned {
                        turn: self.hidden_turns,
                    },
                });
                self.turn(step).map(|_| None)
            }
            (e, known) => {
                step.why = format!("no grasp: {e}");
                if let (Some(node), GraspError::TargetHidden { part, .. }) = (known, e) {
                    step.hidden = Some(HiddenTarget {
                        part,
                        then: HiddenThen::TurnedAtKnown,
                    });
                    // Holding a shoulder, the other one hidden: the turns
                    // of a known hold, doubted after as many.
                    return self.turn_at_known(step, node);
                }
                self.turn(step).map(|_| None)
            }
        }
    }

    /// A turn at the known hold `node` for a view of the other shoulder,
    /// or, after [`EpisodeParams::max_turns_at_known`] of them, the hold
    /// doubted and estimated again.
    fn turn_at_known(
        &mut self,
        step: &mut Step,
        node: NodeId,
    ) -> Result<Option<Outcome>, EpisodeError> {
        if self.turns_at_known >= self.params.max_turns_at_known {
            // Seen from three sides, the other shoulder never showed.
            step.why = format!(
                "the other shoulder never showed at the known hold {}: estimating the hold again",
                HoldSpec::Node(node)
            );
            self.known = None;
            self.turns_at_known = 0;
            return Ok(None);
        }
        self.turns_at_known += 1;
        self.turn(step).map(|_| None)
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

    /// Looks, estimates, and looks again after a turn while unsure; whether
    /// the round goes on to plan a grasp on the estimate it kept.
    fn look_and_estimate(&mut self, round: &mut Round) -> Result<bool, EpisodeError> {
        let mut params = EstimateParams {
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
        let among = || in_round(self.known, &self.rejected);
        if !self.vision.set.states.iter().any(among()) {
            // Every state was rejected here: start afresh.
            self.rejected.clear();
            self.unsure.clear();
            round.step.why = "every state was rejected at this hold; starting afresh".into();
            return Ok(false);
        }
        round.stage = Stage::Matching;
        let mut turns = 0;
        loop {
            round.looks.insert(0, self.observe()?);
            let among = in_round(self.known, &self.rejected);
            let estimate = match self.estimator.estimate_among(&round.looks, among, &params) {
                Ok(estimate) => estimate,
                Err(e) => {
                    round.step.why = format!("no estimate: {e}");
                    self.turn(&mut round.step)?;
                    return Ok(false);
                }
            };
            round.step.estimate = Some(self.summary(&estimate, round.looks.len()));
            self.matched |= estimate.decision.chosen.is_some();
            let decided = estimate.decision.chosen.is_some();
            let unsure = !decided
                || (self.known.is_none()
                    && estimate.decision.confidence < self.params.unsure_below);
            let out_of_turns =
                turns >= self.params.max_turns_per_round || self.budget_spent().is_some();
            if !unsure || out_of_turns {
                if !decided {
                    round.step.why = format!("no decision: {}", estimate.decision.reason);
                }
                round.stage =
                    std::mem::replace(&mut round.stage, Stage::Started).estimated_as(estimate);
                return Ok(decided);
            }
            self.turn(&mut round.step)?;
            turns += 1;
        }
    }

    fn summary(&self, estimate: &StateEstimate, looks: usize) -> EstimateSummary {
        let chosen = estimate.decision.chosen.as_ref();
        EstimateSummary {
            state: chosen.map(|c| c.held.to_string()),
            mirror: chosen.map_or(Mirror::AsSimulated, |c| c.mirror),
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
    fn act(&mut self, step: &mut Step, action: Action, started_s: Real) {
        self.actions += 1;
        self.grasps += usize::from(matches!(action, Action::Grasp { .. }));
        let robot_s = self.robot.clock_s() - started_s;
        step.actions.push(TimedAction { action, robot_s });
    }

    /// Turns the holder about the vertical through its grip point.
    fn turn(&mut self, step: &mut Step) -> Result<(), EpisodeError> {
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
            step,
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
                .find(|s| s == node && Some(*s) != self.known),
            PointKind::LowestPoint => None,
        }
    }

    /// Steps 3 to 5 of the crate docs, on the round's plan.
    fn grasp_and_verify(
        &mut self,
        round: &mut Round,
        shoulder: Option<NodeId>,
    ) -> Result<Option<Outcome>, EpisodeError> {
        let Stage::Planned { estimate, plan } = &round.stage else {
            return Ok(None);
        };
        let step = &mut round.step;
        let free = self.holder.other();
        let started_s = self.robot.clock_s();
        let caught = self.grasp(free, plan)?;
        let target = plan.target.to_string();
        self.act(
            step,
            Action::Grasp {
                hand: free,
                target,
                caught,
            },
            started_s,
        );
        if !caught {
            // The same look would plan the same grasp: look from elsewhere.
            step.why = "the grasp caught no cloth; turning for another view".into();
            return self.turn(step).map(|_| None);
        }
        let Some(node) = shoulder else {
            step.why = "took the lowest point; the hold is unknown from here".into();
            self.release(step, None)?;
            return Ok(None);
        };
        let state = estimate.decision.chosen.as_ref().map(|c| c.held);
        let first = round.looks[0].world_from_grip();
        let checked = self.verify(step, estimate, plan, first, node)?;
        let decision = step.verdict.as_ref().map(|v| v.decision);
        if let Some((look, expected)) = checked {
            round.stage =
                std::mem::replace(&mut round.stage, Stage::Started).verified(look, expected);
        }
        let step = &mut round.step;
        match decision {
            Some(Decision::Confirmed) => {}
            Some(Decision::Rejected) => {
                self.undo(step, state, true)?;
                return Ok(None);
            }
            // Unsure is not yes, nor is a verdict that could not be formed:
            // letting go on it would make an unverified hold the known one.
            // Undone, and looked at from another side; a state left unsure
            // twice at this hold is struck out as a rejected one is.
            Some(Decision::Unsure) | None => {
                let again = state.is_some_and(|s| self.unsure.contains(&s));
                self.unsure.extend(state);
                self.undo(step, state, again)?;
                return self.turn(step).map(|_| None);
            }
        }
        if self.known.is_some() {
            return Ok(Some(self.check_goal(round)));
        }
        round.step.why = "the first shoulder is held; the other gripper lets go".into();
        self.release(&mut round.step, Some(node))?;
        Ok(None)
    }

    /// Step 6 of the crate docs: the spread, after the second shoulder's
    /// grasp was confirmed, against the spreads a user would confuse with
    /// both shoulders, on the verdict's look.
    fn check_goal(&mut self, round: &mut Round) -> Outcome {
        let second = self.holder.other();
        let v = &self.vision;
        let look = match &round.stage {
            Stage::Verified { look, .. } => Some(look),
            _ => None,
        };
        let judgement = match (look, self.robot.gripper_pose(second)) {
            (Some(look), Some(at)) => what_spread(
                look,
                &v.model,
                &v.set,
                round.looks[0].world_from_grip(),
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
    /// estimated state and at the grasped shoulder where the gripper is,
    /// with the first gripper at `first`. The verdict goes into `step`; the
    /// look and what it was compared with are returned, when there was a
    /// look.
    fn verify(
        &mut self,
        step: &mut Step,
        estimate: &StateEstimate,
        plan: &GraspPlan,
        first: &Pose,
        node: NodeId,
    ) -> Result<Option<(Observation, Option<Expectation>)>, EpisodeError> {
        let chosen = estimate.decision.chosen.as_ref();
        let (Some(chosen), Some(at)) = (chosen, self.robot.gripper_pose(self.holder.other()))
        else {
            return Ok(None);
        };
        // The vision module outlives this borrow of the controller.
        let v = self.vision;
        let state = &v.set.states[chosen.index];
        let look = self.observe()?;
        let second_at = Point3::from(at.translation.vector);
        let expected = Expectation::two_holds(
            &v.model,
            state,
            plan.mirror.kept,
            first,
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
            let alternatives = self.alternatives(estimate, first, &second_at);
            rejected.instead = what_instead(&look, &alternatives, &self.vision.verify);
        }
        // A verdict that cannot be formed (an image of the wrong size, the
        // model unable to hold there) rejects nothing: the step says so.
        step.verdict = match verdict {
            Ok(verdict) => Some(verdict),
            Err(e) => {
                step.why = format!("no verdict: {e}");
                None
            }
        };
        Ok(Some((look, expected.ok())))
    }

    /// What else the look after a grasp may show: each of the estimate's
    /// next [`ALTERNATIVES`] states in the first view's ranking (other
    /// holds, not dropped), held also at its node nearest the grasping
    /// gripper `second_at`.
    fn alternatives(
        &self,
        estimate: &StateEstimate,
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
                let state = &v.set.states[c.index];
                let placed = state.place(first, c.mirror);
                let nearest = (0..placed.len()).min_by(|&a, &b| {
                    let d = |i: usize| (placed[i] - second_at).norm();
                    d(a).total_cmp(&d(b))
                })?;
                Expectation::two_holds(
                    &v.model, state, c.mirror, first, nearest, second_at, &v.hang,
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
        step: &mut Step,
        state: Option<HoldSpec>,
        strike: bool,
    ) -> Result<(), EpisodeError> {
        let free = self.holder.other();
        let started_s = self.robot.clock_s();
        self.robot.open(free).map_err(robot_error)?;
        self.act(step, Action::Undo { hand: free }, started_s);
        let rejected = step
            .verdict
            .as_ref()
            .is_some_and(|v| v.decision == Decision::Rejected);
        if strike && let Some(state) = state {
            self.rejected.push(state);
        }
        step.why = match (rejected, self.known) {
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
            (false, _) => match (&step.verdict, strike) {
                (Some(_), false) => {
                    "the verdict is unsure: undone, not let go on; looking from another side".into()
                }
                (Some(_), true) => {
                    "the verdict is unsure again for this state: undone, and struck out".into()
                }
                (None, _) => format!(
                    "{}; undone, not let go on",
                    match step.why.is_empty() {
                        true => "no verdict",
                        false => step.why.as_str(),
                    }
                ),
            },
        };
        Ok(())
    }

    /// The holder lets go; the new holder, now holding `known` (when it is
    /// a part), brings the garment back before the cameras.
    fn release(&mut self, step: &mut Step, known: Option<NodeId>) -> Result<(), EpisodeError> {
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
        self.act(step, Action::Release { hand: old }, started_s);
        Ok(())
    }
}

/// Whether a state is among those a round matches: the known hold's, or
/// every one not `rejected` at this hold.
fn in_round(known: Option<NodeId>, rejected: &[HoldSpec]) -> impl Fn(&PredictedState) -> bool + '_ {
    move |state| match known {
        Some(node) => state.held == HoldSpec::Node(node),
        None => !rejected.contains(&state.held),
    }
}

fn robot_error(e: impl std::error::Error + Send + Sync + 'static) -> EpisodeError {
    EpisodeError::Robot(Box::new(e))
}

fn summary_of(plan: &GraspPlan) -> GraspSummary {
    let at = |pose: &Pose| Point3::from(pose.translation.vector);
    GraspSummary {
        target: plan.target.to_string(),
        point_in_world: plan.point_in_world,
        grasp_at: at(&plan.world_from_grasp),
        goal_at: at(&plan.world_from_goal),
    }
}
