//! Step 7, synthesis: one decision from the two views' choices.

use std::collections::BTreeMap;

use drape_geom::Real;
use drape_predict::{Mirror, PredictionSet, StateKey};

use crate::ranking::summed_r;
use crate::result::{Candidate, Chosen, Decision, NextPoint, NextTarget, ViewEstimate};
use crate::scoring::VIEWS;
use crate::{EstimateParams, Procedure};

/// Step 7: one decision from the two views, with `posterior` the
/// [`crate::ranking::hold_posterior`] of their states (and those of the
/// `further_looks`) before the consistency check.
pub fn synthesise(
    views: &[ViewEstimate; 2],
    further_looks: &[[ViewEstimate; 2]],
    posterior: &[Real],
    set: &PredictionSet,
    params: &EstimateParams,
) -> Decision {
    let chosen = views.each_ref().map(|v| v.chosen.map(|k| &v.candidates[k]));
    // The states' summed R over every view, for the better depth mirror and
    // to break ties of the posterior.
    let by_state = summed_r([&views[0], &views[1]], further_looks, params);
    let pick = Pick {
        by_state: &by_state,
        posterior,
    };
    let (choice, reason) = match (chosen[0], chosen[1]) {
        // The same hold, though perhaps not the same of its shapes.
        (Some(a), Some(b)) if a.held == b.held => {
            (Some(pick.better(a, b)), "left and right views agree".into())
        }
        (Some(only), None) | (None, Some(only)) => (
            Some(only.key()),
            "only one view found a consistent state".into(),
        ),
        (None, None) => (None, no_state_reason(views)),
        (Some(a), Some(b)) => match params.procedure {
            Procedure::Paper => (
                None,
                format!("left view chose {}, right view {}", a.held, b.held),
            ),
            Procedure::Extended => (
                Some(pick.better(a, b)),
                format!(
                    "views disagreed ({} vs {}); the likelier hold over every view",
                    a.held, b.held
                ),
            ),
        },
    };
    let best_r = best_r(views);
    match choice {
        Some(_) if best_r < params.min_best_r => Decision {
            chosen: None,
            confidence: 0.0,
            reason: format!(
                "does not match this garment: the best overlap ratio R is {best_r:.2}, below {:.2} (a right state scores 1.5 or more); check the garment file is of the garment held",
                params.min_best_r
            ),
        },
        Some(StateKey { index, mirror }) => {
            let next = NextTarget::of(next_points(views, index, mirror));
            let reason = match &next {
                Some(NextTarget::Disagree { left, right }) => format!(
                    "{reason}; but the views name different next points (left {}, right {}): no stereo pair to grasp",
                    left.kind, right.kind
                ),
                _ => reason,
            };
            Decision {
                chosen: Some(Chosen {
                    index,
                    held: set.states[index].held,
                    mirror,
                    next,
                }),
                confidence: pick.confidence(index),
                reason,
            }
        }
        None => Decision {
            chosen: None,
            confidence: 0.0,
            reason,
        },
    }
}

/// The best R of any candidate in either view.
fn best_r(views: &[ViewEstimate; 2]) -> Real {
    views
        .iter()
        .flat_map(|v| &v.candidates)
        .map(|c| c.r)
        .fold(0.0, Real::max)
}

/// How step 7 weighs two views' choices.
struct Pick<'a> {
    by_state: &'a BTreeMap<usize, (Real, Mirror)>,
    posterior: &'a [Real],
}

impl Pick<'_> {
    fn confidence(&self, index: usize) -> Real {
        self.posterior.get(index).copied().unwrap_or(0.0)
    }

    /// Of two views' choices, the one more probably within half an edge of
    /// the hold, then of better summed R over both views; and its better
    /// depth mirror.
    fn better(&self, a: &Candidate, b: &Candidate) -> StateKey {
        let score = |c: &Candidate| {
            (
                self.confidence(c.index),
                self.by_state.get(&c.index).map_or(c.r, |s| s.0),
            )
        };
        let best = if score(a) >= score(b) { a } else { b };
        let mirror = self.by_state.get(&best.index).map_or(best.mirror, |s| s.1);
        StateKey {
            index: best.index,
            mirror,
        }
    }
}

/// The next point of the decided state in each view, from the decided
/// depth mirror where that view reached it.
fn next_points(views: &[ViewEstimate; 2], index: usize, mirror: Mirror) -> [Option<NextPoint>; 2] {
    views.each_ref().map(|view| {
        let reached = |c: &&Candidate| c.index == index && c.next_point.is_some();
        let candidates = &view.candidates;
        candidates
            .iter()
            .filter(reached)
            .find(|c| c.mirror == mirror)
            .or_else(|| candidates.iter().find(reached))
            .and_then(|c| c.next_point.clone())
    })
}

/// Why neither view chose a state.
fn no_state_reason(views: &[ViewEstimate; 2]) -> String {
    views
        .iter()
        .zip(VIEWS)
        .map(|(v, name)| {
            let why = v.no_region.as_deref().unwrap_or("no consistent state");
            format!("{name}: {why}")
        })
        .collect::<Vec<_>>()
        .join("; ")
}
