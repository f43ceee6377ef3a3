//! The closed loop: a controller that brings a garment hanging from one
//! gripper to being held at both shoulders, spread, over any [`Robot`].
//!
//! Each round it looks, estimates the state (Section IV), plans the grasp
//! of the next point (Section V), acts, and checks the result against the
//! model (Section VI):
//!
//! 1. **Look and estimate.** While the hold is unknown, the whole
//!    prediction set is searched, less the states a verdict has already
//!    rejected at this hold. When the estimate is unsure (its confidence
//!    below [`EpisodeParams::unsure_below`]), the holding gripper turns the
//!    garment about the vertical and the estimate takes the further look
//!    too. Once the controller has itself put a gripper on a part and
//!    verified it, the hold is known and only that hold's states are
//!    matched: the estimate then finds where the next part is, not what is
//!    held. Whether the garment matches its model at all
//!    ([`drape_estimate::EstimateParams::min_best_r`]) is asked until an
//!    estimate first decides, not after a regrasp.
//! 2. **Plan.** The next point is a shoulder when one is graspable, else
//!    the lowest point. A shoulder the plan finds hidden behind cloth is
//!    not grasped blind: the holder turns to show it, and after
//!    [`EpisodeParams::max_hidden_turns`] turns the controller takes the
//!    other shoulder or the lowest point instead; the step says which. With a shoulder already held, the lowest point would
//!    throw that away, so the controller turns and looks again first; after
//!    [`EpisodeParams::max_turns_at_known`] such turns without the other
//!    shoulder, the known hold is doubted and estimated again.
//! 3. **Grasp.** The free gripper goes to the pre-grasp pose, the grasp
//!    pose, closes, and carries its cloth to the goal pose (V.6). An empty
//!    close is a miss: the holder turns the garment, and the next round
//!    looks again from there.
//! 4. **Verify** while both grippers hold. The model garment, held at the
//!    estimated state and at the grasped part where the gripper now is, is
//!    compared with the new look ([`drape_verify`]). A rejected verdict is
//!    never acted on: the free gripper opens (the garment hangs as before),
//!    the state is struck out, and the next round estimates again; a
//!    rejection while the hold was known makes it unknown again. Unsure is
//!    not yes, nor is a verdict that could not be formed: the grasp is
//!    undone too and the holder turns for another view; a state left
//!    unsure twice at a hold is struck out. A grasp of the lowest point has
//!    nothing to verify (the hold is unknown from there).
//! 5. **Release.** Only on a confirmed verdict the old holder lets go and
//!    the new one brings the garment back where the cameras saw it first,
//!    so a known hold is always a verified one.
//! 6. **The goal check.** With the second shoulder confirmed instead, both
//!    grippers hold the garment spread, and the spread as a whole is
//!    checked against the spreads a user would confuse with it (upside
//!    down, twisted, a shoulder and the neck, the cuffs, the armpits:
//!    [`drape_verify::what_spread`]). Only when both shoulders win clearly
//!    does the episode end with [`Outcome::BothShoulders`]; otherwise it
//!    stops with [`Outcome::SpreadUnconfirmed`] and says what it believes
//!    held ([`Episode::believed`]), so a garment held upside down is never
//!    reported done.
//!
//! An action is a turn, a grasp (approach, close and carry), an undo or a
//! release. The budget is of grasps ([`EpisodeParams::max_grasps`]) and of
//! the robot's time ([`EpisodeParams::max_robot_s`], which bounds the
//! turns and releases): no round begins, no grasp and no turn starts, once
//! one is spent; the undo or release that completes a round's grasp may
//! still follow it, and the episode says which budget ended it. Looks are
//! not counted. The controller never reads the cell's truth: it sees
//! observations and gripper poses, as [`Robot`] gives them.
//!
//! # Example
//!
//! A robot program implements [`Robot`] over its drivers and hands it to
//! [`run_episode`] with the vision module of its garment. Here the arms are
//! a stand-in whose garment has slipped from the gripper, so the episode
//! ends at once, and says so:
//!
//! ```
//! use drape_episode::{EpisodeParams, Outcome, VisionModule, run_episode};
//! use drape_garment::{GarmentModel, GarmentSpec, Style};
//! use drape_geom::{Pose, Real};
//! use drape_predict::{Holds, predict};
//! use drape_robot::{Hand, Observation, Robot};
//!
//! /// The drivers of two arms and a stereo camera (here, holding nothing).
//! struct Arms {
//!     clock_s: Real,
//! }
//!
//! impl Robot for Arms {
//!     type Error = std::io::Error;
//!     fn observe(&mut self) -> Result<Observation, Self::Error> {
//!         Err(std::io::Error::other("no garment in view"))
//!     }
//!     fn gripper_pose(&self, _: Hand) -> Option<Pose> {
//!         Some(Pose::identity())
//!     }
//!     fn holds(&self, _: Hand) -> bool {
//!         false
//!     }
//!     fn move_gripper(&mut self, _: Hand, _: &Pose) -> Result<(), Self::Error> {
//!         self.clock_s += 1.0;
//!         Ok(())
//!     }
//!     fn close(&mut self, _: Hand) -> Result<bool, Self::Error> {
//!         Ok(false)
//!     }
//!     fn open(&mut self, _: Hand) -> Result<(), Self::Error> {
//!         Ok(())
//!     }
//!     fn clock_s(&self) -> Real {
//!         self.clock_s
//!     }
//! }
//!
//! let garment = GarmentSpec::with_defaults(Style::Pullover);
//! let set = predict(&garment, Holds::NodesAndMidpoints, false)?;
//! let vision = VisionModule::new(set, GarmentModel::build(&garment)?);
//! let mut arms = Arms { clock_s: 0.0 };
//! let episode = run_episode(&mut arms, &vision, &EpisodeParams::default(), |step, _| {
//!     println!("round {}: {}", step.number, step.why)
//! })?;
//! assert_eq!(episode.outcome, Outcome::Dropped);
//! assert!(episode.steps.is_empty() && episode.believed.is_empty());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod controller;

pub use controller::run_episode;

use drape_estimate::{EstimateError, EstimateParams, Observation, StateEstimate};
use drape_garment::{GarmentModel, HoldSpec};
use drape_geom::{Point3, Real};
use drape_grasp::{GraspParams, GraspPlan};
use drape_physics::spring_model::HangParams;
use drape_predict::{Mirror, PredictionSet};
use drape_robot::Hand;
use drape_verify::{SpreadJudgement, Verdict, VerifyParams};
use serde::Serialize;

/// What the vision module knows of the garment, and how each stage runs:
/// the controller builds one estimator from it for the episode, on the
/// whole set, and each round estimates among the round's states with the
/// round's targets ([`drape_estimate::Estimator::estimate_among`]; a
/// program that looks and grasps once has [`drape_grasp::Vision`]).
#[derive(Clone, Debug)]
pub struct VisionModule {
    /// The prediction set (Section III).
    pub set: PredictionSet,
    /// The garment model it was made from.
    pub model: GarmentModel,
    /// The estimate's parameters; the controller's rounds name their own
    /// targets (the shoulders still to take).
    pub estimate: EstimateParams,
    /// The grasp's.
    pub grasp: GraspParams,
    /// The verdict's.
    pub verify: VerifyParams,
    /// The two-hold solve of the verification.
    pub hang: HangParams,
}

impl VisionModule {
    /// The vision module of `model`'s garment with the states of `set`, each
    /// stage with its default parameters.
    pub fn new(set: PredictionSet, model: GarmentModel) -> VisionModule {
        VisionModule {
            set,
            model,
            estimate: EstimateParams::default(),
            grasp: GraspParams::default(),
            verify: VerifyParams::default(),
            hang: HangParams::default(),
        }
    }
}

/// The controller's budget and choices.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EpisodeParams {
    /// Grasps before the episode ends unfinished: 8. Turns, undos and
    /// releases are not counted here: the robot's time bounds them.
    pub max_grasps: usize,
    /// The robot's seconds ([`Robot::clock_s`]) before the episode ends
    /// unfinished: 1800. The cell's default episode takes about 420 s, most
    /// of it waiting for the cloth to come to rest after each motion.
    pub max_robot_s: Real,
    /// An estimate less confident than this takes a further look: 0.5.
    pub unsure_below: Real,
    /// The turn for a further look, radians: 45°, the further look of the
    /// estimation benchmark.
    pub turn_rad: Real,
    /// Further looks per round at most: 1.
    pub max_turns_per_round: usize,
    /// Rounds a known hold may turn for a view of the other shoulder before
    /// the controller doubts it and estimates the hold again: 2 (three
    /// sides seen, 90° apart at the ends). A hold believed a shoulder that
    /// never shows the other one is likely another part.
    pub max_turns_at_known: usize,
    /// Turns at a hold for a target the plan found hidden before the
    /// controller takes the other shoulder or the lowest point instead: 2
    /// (three sides seen).
    pub max_hidden_turns: usize,
}

impl Default for EpisodeParams {
    fn default() -> Self {
        EpisodeParams {
            max_grasps: 8,
            max_robot_s: 1800.0,
            unsure_below: 0.5,
            turn_rad: 45f64.to_radians(),
            max_turns_per_round: 1,
            max_turns_at_known: 2,
            max_hidden_turns: 2,
        }
    }
}

/// One action of the controller.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Action {
    /// The holding gripper turned the garment about the vertical.
    Turn {
        /// Which gripper.
        hand: Hand,
        /// By how much, degrees, counter-clockwise from above.
        angle_deg: Real,
    },
    /// The free gripper approached, closed and, holding, went to the goal.
    Grasp {
        /// Which gripper.
        hand: Hand,
        /// The part aimed at ("left_shoulder", "lowest point").
        target: String,
        /// Whether it caught cloth.
        caught: bool,
    },
    /// The grasping gripper opened again after a rejected verdict.
    Undo {
        /// Which gripper.
        hand: Hand,
    },
    /// The old holder let go; the new one brought the garment back before
    /// the cameras.
    Release {
        /// The gripper that let go.
        hand: Hand,
    },
}

/// An action and what it took on the robot's clock ([`drape_robot::Robot::clock_s`]):
/// the arm's motions, the jaws, the waits for the cloth to come to rest.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimedAction {
    /// The action.
    #[serde(flatten)]
    pub action: Action,
    /// The robot's seconds for it.
    pub robot_s: Real,
}

/// What an estimate decided, in short.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EstimateSummary {
    /// The hold decided on, `None` without a decision.
    pub state: Option<String>,
    /// As simulated or its depth mirror (as simulated without a decision;
    /// written as the bool `"mirrored"`).
    #[serde(rename = "mirrored")]
    pub mirror: Mirror,
    /// The decision's confidence.
    pub confidence: Real,
    /// Why.
    pub reason: String,
    /// How many looks it used.
    pub looks: usize,
    /// Whether only the known hold's states were matched.
    pub hold_known: bool,
}

/// What a grasp plan aimed at, in short.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GraspSummary {
    /// The target ("left_shoulder", "lowest point").
    pub target: String,
    /// The grasp point, world frame, metres.
    pub point_in_world: Point3,
    /// The grasp pose's position, world frame, metres.
    pub grasp_at: Point3,
    /// The goal pose's position.
    pub goal_at: Point3,
}

/// One round of the loop: what was seen, decided and done, and why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Step {
    /// 1-based.
    pub number: usize,
    /// The gripper the garment hung from at the start of the round.
    pub holder: Hand,
    /// The hold the controller knew it had made, if any.
    pub known_hold: Option<HoldSpec>,
    /// The estimate, if one was made.
    pub estimate: Option<EstimateSummary>,
    /// The grasp planned, if any.
    pub grasp: Option<GraspSummary>,
    /// The verdict after the grasp, if any.
    pub verdict: Option<Verdict>,
    /// The goal check of the spread, when the second shoulder's grasp was
    /// confirmed.
    pub goal_check: Option<SpreadJudgement>,
    /// The target the plan found hidden this round, and what the round did.
    pub hidden: Option<HiddenTarget>,
    /// The actions taken, in order, each with the robot's time for it.
    pub actions: Vec<TimedAction>,
    /// Why the round went as it did.
    pub why: String,
}

/// A target the plan found hidden behind cloth or out of view, and what
/// the round did about it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HiddenTarget {
    /// The part ("right_shoulder").
    pub part: String,
    /// What the round did.
    pub then: HiddenThen,
}

/// What a round did about a hidden target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum HiddenThen {
    /// The holder turned to show it: the `turn`-th turn for it at this hold.
    Turned {
        /// 1-based.
        turn: usize,
    },
    /// It stayed hidden through [`EpisodeParams::max_hidden_turns`] turns:
    /// given up at this hold, for the other shoulder or the lowest point.
    GivenUp,
    /// Holding a shoulder, the other one hidden: the known hold's turns
    /// (doubted after [`EpisodeParams::max_turns_at_known`] of them).
    TurnedAtKnown,
}

/// The round's data beside its [`Step`], for whoever records the episode:
/// the looks (newest first) and what the vision module made of them.
pub struct StepData<'a> {
    /// The looks the estimate used, newest first.
    pub looks: &'a [Observation],
    /// The estimate.
    pub estimate: Option<&'a StateEstimate>,
    /// The vision module's whole prediction set, which the estimate's
    /// candidates index into (the round matched some of its states only);
    /// none when the round matched no states.
    pub set: Option<&'a PredictionSet>,
    /// The garment model.
    pub model: &'a GarmentModel,
    /// The plan.
    pub plan: Option<&'a GraspPlan>,
    /// The look the verdict compared with.
    pub verify_look: Option<&'a Observation>,
    /// What the verdict expected to see.
    pub expected: Option<&'a drape_verify::Expectation>,
}

/// How an episode ended.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Outcome {
    /// Both shoulders held: each grasp confirmed, and the spread confirmed
    /// by the goal check (the controller's belief; a benchmark checks it
    /// against the truth).
    BothShoulders,
    /// Both grippers hold the garment spread, each grasp confirmed, but the
    /// goal check did not confirm both shoulders: the episode stops with
    /// what it believes held ([`Episode::believed`]) rather than report a
    /// spread it cannot tell from a confusion.
    SpreadUnconfirmed {
        /// The goal check's reason.
        reason: String,
    },
    /// A budget ran out first.
    BudgetSpent {
        /// Which one.
        budget: Budget,
    },
    /// No gripper holds the garment any more.
    Dropped,
}

/// The budgets of [`EpisodeParams`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Budget {
    /// [`EpisodeParams::max_grasps`].
    Grasps,
    /// [`EpisodeParams::max_robot_s`].
    RobotTime,
}

impl Outcome {
    /// In words.
    pub fn name(&self) -> &'static str {
        match self {
            Outcome::BothShoulders => "both shoulders held",
            Outcome::SpreadUnconfirmed { .. } => "spread, not confirmed as both shoulders",
            Outcome::BudgetSpent {
                budget: Budget::Grasps,
            } => "the grasp budget spent",
            Outcome::BudgetSpent {
                budget: Budget::RobotTime,
            } => "the robot time budget spent",
            Outcome::Dropped => "dropped",
        }
    }
}

impl Budget {
    /// In words.
    pub fn name(self) -> &'static str {
        match self {
            Budget::Grasps => "grasps",
            Budget::RobotTime => "robot time",
        }
    }
}

/// A whole episode.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Episode {
    /// Every round.
    pub steps: Vec<Step>,
    /// How it ended.
    pub outcome: Outcome,
    /// Actions taken.
    pub actions: usize,
    /// Looks taken.
    pub looks: usize,
    /// The robot's seconds over the episode ([`drape_robot::Robot::clock_s`]): the sum
    /// of its actions' (looks take none).
    pub robot_s: Real,
    /// The gripper holding the first shoulder at the end, when done.
    pub holder: Hand,
    /// What the controller believes each gripper holds at the end: both,
    /// as the goal check believes, when the garment ended spread; else the
    /// holder's known hold, when it has one. A benchmark scores it against
    /// the truth.
    pub believed: Vec<BelievedHold>,
}

/// A part the controller believes a gripper holds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BelievedHold {
    /// Which gripper.
    pub hand: Hand,
    /// The part ("left_shoulder"), or the node ("node 7") when it has no
    /// name.
    pub part: String,
}

/// Why an episode could not go on.
#[derive(Debug, thiserror::Error)]
pub enum EpisodeError {
    /// The robot failed an action or a look.
    #[error("the robot: {0}")]
    Robot(Box<dyn std::error::Error + Send + Sync>),
    /// The vision module cannot run on this garment.
    #[error("the estimate: {0}")]
    Estimate(#[from] EstimateError),
    /// The style has no shoulders to bring the garment to.
    #[error("style {0} has no left_shoulder and right_shoulder to hold")]
    NoShoulders(drape_garment::Style),
}
