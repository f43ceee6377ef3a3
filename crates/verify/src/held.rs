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
//! Measured in the cell (`cargo run --release -p drape-bench --example
//! held_study`, docs/figures.md), silhouettes alone do not answer it yet:
//! grasps of the right shoulder lost to a rival by 0.3 to 0.5 in R, so the
//! controller does not act on this judgement.

use drape_estimate::Observation;
use drape_garment::GarmentModel;
use drape_geom::{Point3, Pose, Real};
use drape_physics::spring_model::HangParams;
use drape_predict::PredictedState;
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

/// Scores `target` and each of `rivals` (0-based nodes of `state`, in its
/// depth mirror if `mirrored`, placed at `world_from_first`) held by the
/// second gripper at `second_at`, against `look`.
#[allow(clippy::too_many_arguments)]
pub fn what_is_held(
    look: &Observation,
    model: &GarmentModel,
    state: &PredictedState,
    mirrored: bool,
    world_from_first: &Pose,
    second_at: &Point3,
    target: usize,
    rivals: &[usize],
    hang: &HangParams,
    params: &VerifyParams,
) -> Result<HeldJudgement, VerifyError> {
    let score = |node: usize| -> Result<HeldScore, VerifyError> {
        let expected = Expectation::two_holds(
            model,
            state,
            mirrored,
            world_from_first,
            node,
            second_at,
            hang,
        )?;
        let verdict = verify(look, &expected, params)?;
        let r = (verdict.views.iter().flatten())
            .map(|v| v.overlap_ratio)
            .fold(Real::INFINITY, Real::min);
        Ok(HeldScore {
            node: node as u32 + 1,
            part: model
                .parts
                .iter()
                .find(|p| p.node.index() == node)
                .map(|p| p.name.clone()),
            r: if r.is_finite() { r } else { 0.0 },
            verdict,
        })
    };
    let target = score(target)?;
    // A rival the model cannot hold there is no rival.
    let mut rivals: Vec<HeldScore> = rivals.iter().filter_map(|&n| score(n).ok()).collect();
    rivals.sort_by(|a, b| b.r.total_cmp(&a.r));
    let best_rival = rivals.first().map_or(0.0, |r| r.r);
    let margin = target.r - best_rival;
    let name = |s: &HeldScore| match &s.part {
        Some(part) => format!("{part} (node {})", s.node),
        None => format!("node {}", s.node),
    };
    let (decision, reason) = match (target.verdict.decision, rivals.first()) {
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
                rivals
                    .first()
                    .map_or(String::new(), |r| format!(" ({})", name(r)))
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
    };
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
