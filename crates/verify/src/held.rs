//! Verification by what is held: with both grippers holding, which node of
//! the garment does the second gripper hold? The target the grasp aimed at
//! is compared with its rivals (every other node the gripper could hold
//! where it now is), each as the two-hold expectation of the same state;
//! the look confirms the target only when it agrees best, by a margin.
//!
//! One expectation scored alone cannot tell a right grasp from a wrong one
//! well: the spring model's two-hold shape is as far from the cloth as its
//! one-hold shapes are, so a grasp 10 cm or 60 cm off may look no worse.
//! Rivals share that error: the question becomes which of them the look
//! resembles most, not whether one of them resembles it enough.
//!
//! [`what_spread`] asks the same of the whole spread: both shoulders against
//! the spreads a user would confuse with them ([`CONFUSIONS`]).
//!
//! Measured in the cell (`drape bench verify --holds 1`, docs/figures.md),
//! silhouettes alone do not answer it yet: the part held is named right in
//! 7 of 8 grasps at another part and 9 of 12 spreads, but a grasp at the
//! target loses to a neighbour (an armpit, an elbow) by 0.1 to 0.3 in R, and
//! both shoulders to both armpits, so the controller acts on neither.

use drape_estimate::Observation;
use drape_garment::GarmentModel;
use drape_garment::{HoldSpec, NodeId};
use drape_geom::{Point3, Pose, Real};
use drape_physics::spring_model::HangParams;
use drape_predict::{Mirror, PredictedState, PredictionSet};
use serde::Serialize;

use crate::{Decision, Expectation, Verdict, VerifyError, VerifyParams, verify};

/// One node's two-hold expectation, scored against the look.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HeldScore {
    /// The node held by the second gripper, 1-based as the paper numbers.
    pub node: u32,
    /// Its part name, when it has one.
    pub part: Option<String>,
    /// The worse view's overlap ratio R (0 where no view compares).
    pub r: Real,
    /// The verdict on its expectation.
    pub verdict: Verdict,
}

/// Which node the second gripper holds, as far as the look tells.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HeldJudgement {
    /// The target's score.
    pub target: HeldScore,
    /// The rivals', best first.
    pub rivals: Vec<HeldScore>,
    /// The target's R less the best rival's (positive: the target wins).
    pub margin: Real,
    /// Confirmed when the target's own verdict confirms and it wins by
    /// [`VerifyParams::held_margin`]; rejected when its verdict rejects or a
    /// rival wins by that margin; unsure otherwise.
    pub decision: Decision,
    /// The node believed held: the best scoring of all.
    pub believed: HeldScore,
    /// In words.
    pub reason: String,
}

/// The rivals of `target` (0-based) for a state held at `first_hold`
/// (0-based nodes with weights): every other node of the model, less those
/// the first gripper holds.
pub fn rivals(model: &GarmentModel, target: usize, first_hold: &[(usize, Real)]) -> Vec<usize> {
    (0..model.nodes.len())
        .filter(|&i| i != target && !first_hold.iter().any(|&(j, w)| j == i && w > 0.25))
        .collect()
}

/// Scores `target` and each of `rivals` (0-based nodes of `state`, as
/// simulated or its depth mirror, `mirror`, placed at `world_from_first`) held by the
/// second gripper at `second_at`, against `look`.
#[allow(clippy::too_many_arguments)]
pub fn what_is_held(
    look: &Observation,
    model: &GarmentModel,
    state: &PredictedState,
    mirror: Mirror,
    world_from_first: &Pose,
    second_at: &Point3,
    target: usize,
    rivals: &[usize],
    hang: &HangParams,
    params: &VerifyParams,
) -> Result<HeldJudgement, VerifyError> {
    let held = SecondHold {
        look,
        model,
        state,
        mirror,
        world_from_first,
        second_at,
        hang,
        params,
    };
    let target = held.score(target)?;
    // A rival the model cannot hold there is no rival.
    let mut rivals: Vec<HeldScore> = rivals.iter().filter_map(|&n| held.score(n).ok()).collect();
    rivals.sort_by(|a, b| b.r.total_cmp(&a.r));
    let best_rival = rivals.first().map_or(0.0, |r| r.r);
    let margin = target.r - best_rival;
    let (decision, reason) = held_decision(&target, rivals.first(), margin, params);
    let believed = match rivals.first() {
        Some(rival) if rival.r > target.r => rival.clone(),
        _ => target.clone(),
    };
    Ok(HeldJudgement {
        target,
        rivals,
        margin,
        decision,
        believed,
        reason,
    })
}

/// What [`what_is_held`] scores each node against: the look, and the
/// state held by the first gripper with the second at `second_at`.
struct SecondHold<'a> {
    look: &'a Observation,
    model: &'a GarmentModel,
    state: &'a PredictedState,
    mirror: Mirror,
    world_from_first: &'a Pose,
    second_at: &'a Point3,
    hang: &'a HangParams,
    params: &'a VerifyParams,
}

impl SecondHold<'_> {
    /// The two-hold expectation with the second gripper at `node`
    /// (0-based), scored against the look.
    fn score(&self, node: usize) -> Result<HeldScore, VerifyError> {
        let expected = Expectation::two_holds(
            self.model,
            self.state,
            self.mirror,
            self.world_from_first,
            node,
            self.second_at,
            self.hang,
        )?;
        let verdict = verify(self.look, &expected, self.params)?;
        let r = worse_view_r(&verdict);
        Ok(HeldScore {
            node: node as u32 + 1,
            part: self
                .model
                .parts
                .iter()
                .find(|p| p.node.index() == node)
                .map(|p| p.name.clone()),
            r,
            verdict,
        })
    }
}

/// [`what_is_held`]'s decision and its reason, from the target's score,
/// the best rival's and the target's `margin` over it.
fn held_decision(
    target: &HeldScore,
    best_rival: Option<&HeldScore>,
    margin: Real,
    params: &VerifyParams,
) -> (Decision, String) {
    let name = |s: &HeldScore| match &s.part {
        Some(part) => format!("{part} (node {})", s.node),
        None => format!("node {}", s.node),
    };
    match (target.verdict.decision, best_rival) {
        (Decision::Rejected, _) => (Decision::Rejected, target.verdict.reason.clone()),
        (_, Some(rival)) if -margin >= params.held_margin => (
            Decision::Rejected,
            format!(
                "held at {} rather: R {:.2} against the target's {:.2}",
                name(rival),
                rival.r,
                target.r
            ),
        ),
        (Decision::Confirmed, _) if margin >= params.held_margin => (
            Decision::Confirmed,
            format!(
                "the target wins: R {:.2}, {:.2} above the best rival{}",
                target.r,
                margin,
                best_rival.map_or(String::new(), |r| format!(" ({})", name(r)))
            ),
        ),
        (_, rival) => (
            Decision::Unsure,
            format!(
                "the target at R {:.2} ({:?}) does not win by {:.2}{}",
                target.r,
                target.verdict.decision,
                params.held_margin,
                rival.map_or(String::new(), |r| format!(
                    "; best rival {} at R {:.2}",
                    name(r),
                    r.r
                ))
            ),
        ),
    }
}

/// Two parts held, by name: the first gripper's, then the second's.
pub type Spread = (String, String);

/// The spreads a user would confuse with both shoulders held, each as the
/// first gripper's part and the second's (both orders are scored): upside
/// down (the hem corners), twisted (a shoulder and the other side's
/// armpit), a shoulder and the neck, the cuffs, the armpits. A shoulder's
/// confusions are listed for either shoulder: a state held at the left one
/// looks like the right one's turned about, not like its depth mirror.
pub const CONFUSIONS: [(&str, &str); 7] = [
    ("left_hem_corner", "right_hem_corner"),
    ("left_shoulder", "right_armpit"),
    ("right_shoulder", "left_armpit"),
    ("left_shoulder", "neck"),
    ("right_shoulder", "neck"),
    ("left_cuff", "right_cuff"),
    ("left_armpit", "right_armpit"),
];

/// One spread's two-hold expectation, scored against the look (the better
/// of its depth mirrors).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpreadScore {
    /// The first gripper's part and the second's.
    pub parts: Spread,
    /// The worse view's overlap ratio R.
    pub r: Real,
    /// The verdict on its expectation.
    pub verdict: Verdict,
}

/// Whether the spread held is the goal, as far as the look tells.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpreadJudgement {
    /// The goal's score (the better of its two orders).
    pub goal: SpreadScore,
    /// The confusions', best first.
    pub rivals: Vec<SpreadScore>,
    /// The goal's R less the best confusion's.
    pub margin: Real,
    /// Confirmed when the goal's verdict confirms and it beats every
    /// confusion by [`VerifyParams::held_margin`]; rejected when its verdict
    /// rejects or a confusion beats it by that margin; unsure otherwise.
    pub decision: Decision,
    /// The spread believed held: the best scoring of all.
    pub believed: Spread,
    /// In words.
    pub reason: String,
}

/// The goal check: the garment spread between the first gripper (at
/// `world_from_first`, holding the hold the set's state hangs from) and
/// the second (at `second_at`), scored as the `goal` spread and as each of
/// `confusions`, each in both orders and both depth mirrors, the spring
/// model solved anew for each.
#[allow(clippy::too_many_arguments)]
pub fn what_spread(
    look: &Observation,
    model: &GarmentModel,
    set: &PredictionSet,
    world_from_first: &Pose,
    second_at: &Point3,
    goal: (&str, &str),
    confusions: &[(&str, &str)],
    hang: &HangParams,
    params: &VerifyParams,
) -> Result<SpreadJudgement, VerifyError> {
    let spreads = Spreads {
        look,
        model,
        set,
        world_from_first,
        second_at,
        hang,
        params,
    };
    let goal = spreads.score(goal)?;
    let mut rivals: Vec<SpreadScore> = confusions
        .iter()
        .filter_map(|&c| spreads.score(c).ok())
        .collect();
    rivals.sort_by(|a, b| b.r.total_cmp(&a.r));
    let margin = goal.r - rivals.first().map_or(0.0, |r| r.r);
    let (decision, reason) = spread_decision(&goal, rivals.first(), margin, params);
    let believed = match rivals.first() {
        Some(rival) if rival.r > goal.r => rival.parts.clone(),
        _ => goal.parts.clone(),
    };
    Ok(SpreadJudgement {
        goal,
        rivals,
        margin,
        decision,
        believed,
        reason,
    })
}

/// What [`what_spread`] scores each spread against: the look, and the
/// set's states held by the first gripper with the second at `second_at`.
struct Spreads<'a> {
    look: &'a Observation,
    model: &'a GarmentModel,
    set: &'a PredictionSet,
    world_from_first: &'a Pose,
    second_at: &'a Point3,
    hang: &'a HangParams,
    params: &'a VerifyParams,
}

impl Spreads<'_> {
    /// The node of the garment's part `part`.
    fn node(&self, part: &str) -> Result<NodeId, VerifyError> {
        self.model
            .part(part)
            .ok_or_else(|| VerifyError::BadHold(format!("the garment has no part {part}")))
    }

    /// The best score of spread `(a, b)` in either order and either depth
    /// mirror, over the orders whose first part the set has a state for.
    fn score(&self, (a, b): (&str, &str)) -> Result<SpreadScore, VerifyError> {
        let mut best: Option<SpreadScore> = None;
        for (first, second) in [(a, b), (b, a)] {
            let held = HoldSpec::Node(self.node(first)?);
            let Some(state) = self.set.states.iter().find(|s| s.held == held) else {
                continue;
            };
            for mirror in Mirror::BOTH {
                let expected = Expectation::two_holds(
                    self.model,
                    state,
                    mirror,
                    self.world_from_first,
                    self.node(second)?.index(),
                    self.second_at,
                    self.hang,
                )?;
                let verdict = verify(self.look, &expected, self.params)?;
                let r = worse_view_r(&verdict);
                if best.as_ref().is_none_or(|b| r > b.r) {
                    best = Some(SpreadScore {
                        parts: (first.to_string(), second.to_string()),
                        r,
                        verdict,
                    });
                }
            }
        }
        best.ok_or_else(|| VerifyError::BadHold(format!("no state holds {a} or {b}")))
    }
}

/// [`what_spread`]'s decision and its reason, from the goal's score, the
/// best confusion's and the goal's `margin` over it.
fn spread_decision(
    goal: &SpreadScore,
    best_rival: Option<&SpreadScore>,
    margin: Real,
    params: &VerifyParams,
) -> (Decision, String) {
    let name = |s: &SpreadScore| format!("{} and {}", s.parts.0, s.parts.1);
    match (goal.verdict.decision, best_rival) {
        (Decision::Rejected, _) => (Decision::Rejected, goal.verdict.reason.clone()),
        (_, Some(rival)) if -margin >= params.held_margin => (
            Decision::Rejected,
            format!(
                "held at {} rather: R {:.2} against {:.2}",
                name(rival),
                rival.r,
                goal.r
            ),
        ),
        (Decision::Confirmed, _) if margin >= params.held_margin => (
            Decision::Confirmed,
            format!(
                "{} win: R {:.2}, {margin:.2} above the best confusion",
                name(goal),
                goal.r
            ),
        ),
        (_, rival) => (
            Decision::Unsure,
            format!(
                "{} at R {:.2} ({:?}) do not win by {:.2}{}",
                name(goal),
                goal.r,
                goal.verdict.decision,
                params.held_margin,
                rival.map_or(String::new(), |r| format!(
                    "; best confusion {} at R {:.2}",
                    name(r),
                    r.r
                ))
            ),
        ),
    }
}

/// A verdict's worse view's overlap ratio R (0 where no view compares).
fn worse_view_r(verdict: &Verdict) -> Real {
    let r = (verdict.views.iter().flatten())
        .map(|v| v.overlap_ratio)
        .fold(Real::INFINITY, Real::min);
    if r.is_finite() { r } else { 0.0 }
}
