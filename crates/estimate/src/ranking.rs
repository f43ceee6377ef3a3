//! Step 4, the overlap ratio and the ranking: `R = overlap/model +
//! overlap/observed` (0 to 2) per candidate, and the candidates ranked by R
//! (the paper's procedure) or by the posterior probability that the garment
//! is held within half an edge of their hold, over every view of every look
//! (the extended procedure).

use std::collections::BTreeMap;

use drape_garment::HoldSpec;
use drape_geom::Real;
use drape_predict::{Mirror, PredictionSet, StateKey};

use crate::EstimateParams;
use crate::appearance::{Appearance, CoverageCounter, PackedMask};
use crate::result::{Candidate, ViewEstimate};

/// Step 4 (iii): `R = overlap/model_area + overlap/observed_area`, 0 to 2.
pub fn overlap_ratio(
    counter: &mut CoverageCounter,
    appearance: &Appearance,
    triangles: &[[usize; 3]],
    observed: &PackedMask,
) -> Real {
    let (area, overlap) = counter.area_and_overlap(appearance, triangles, observed);
    let observed_pixels = observed.total();
    if area == 0 || observed_pixels == 0 {
        return 0.0;
    }
    overlap as Real / area as Real + overlap as Real / observed_pixels as Real
}

/// Step 4's ranking, dropped candidates last: by `posterior`, per state
/// (see [`hold_posterior`]; all equal when it is empty), then by R; ties
/// keep prediction-set order.
pub fn rank_candidates(candidates: &mut [Candidate], posterior: &[Real]) {
    let of = |c: &Candidate| posterior.get(c.index).copied().unwrap_or(0.0);
    candidates.sort_by(|a, b| {
        a.dropped
            .is_some()
            .cmp(&b.dropped.is_some())
            .then(of(b).total_cmp(&of(a)))
            .then(b.r.total_cmp(&a.r))
            .then(a.index.cmp(&b.index))
            .then(a.mirror.cmp(&b.mirror))
    });
}

/// The best summed R over the views of each state kept (not dropped) in
/// every view of the first look that kept any, less `edge_depth_weight`
/// times its edge depth error, and which depth mirror gave it. A further
/// look's view adds the same for the states it kept, and nothing for those
/// it dropped: a look that rules a state out (by its length, say) counts
/// against the state rather than taking it out of every look.
pub(crate) fn summed_r(
    views: [&ViewEstimate; 2],
    further_looks: &[[ViewEstimate; 2]],
    params: &EstimateParams,
) -> BTreeMap<usize, (Real, Mirror)> {
    let score =
        |c: &Candidate| c.r - params.edge_depth_weight * c.edge_depth_error_m.unwrap_or(0.0);
    let mut summed: BTreeMap<StateKey, (Real, usize)> = BTreeMap::new();
    for view in views {
        for c in view.candidates.iter().filter(|c| c.dropped.is_none()) {
            let entry = summed.entry(c.key()).or_insert((0.0, 0));
            entry.0 += score(c);
            entry.1 += 1;
        }
    }
    // A view that found a region but kept no state has nothing to say.
    let views_seen = views
        .iter()
        .filter(|v| v.candidates.iter().any(|c| c.dropped.is_none()))
        .count()
        .max(1);
    summed.retain(|_, &mut (_, n)| n == views_seen);
    for view in further_looks.iter().flatten() {
        for c in view.candidates.iter().filter(|c| c.dropped.is_none()) {
            if let Some(entry) = summed.get_mut(&c.key()) {
                entry.0 += score(c);
            }
        }
    }
    let mut by_state: BTreeMap<usize, (Real, Mirror)> = BTreeMap::new();
    for (&StateKey { index, mirror }, &(r, _)) in &summed {
        let best = by_state.entry(index).or_insert((Real::MIN, mirror));
        // The depth mirror (after the direct state in this order) must be
        // better by more than rounding: a flat state's two mirrors score
        // the same.
        if r > best.0 + 1e-9 {
            *best = (r, mirror);
        }
    }
    by_state
}

/// For each state of the set, the probability that the garment is held
/// within half an edge of its hold (where deciding it is right): the softmax
/// weights, at the confidence's temperature, of the summed R of the states
/// not dropped, less their edge depth penalty (see `summed_r`), each times
/// the state's prior share of its hold ([`drape_predict::PredictedState::share`]),
/// are a posterior over where the garment is held, summed over the states
/// held within half an edge. All 0 when no state is left.
pub fn hold_posterior(
    views: [&ViewEstimate; 2],
    further_looks: &[[ViewEstimate; 2]],
    set: &PredictionSet,
    params: &EstimateParams,
) -> Vec<Real> {
    let temperature = params.confidence_temperature;
    let by_state = summed_r(views, further_looks, params);
    let top = by_state.values().map(|s| s.0).fold(Real::MIN, Real::max);
    let weights: Vec<(&HoldSpec, Real)> = by_state
        .iter()
        .map(|(&index, &(r, _))| {
            let state = &set.states[index];
            (&state.held, state.share * ((r - top) / temperature).exp())
        })
        .collect();
    let total: Real = weights.iter().map(|(_, w)| w).sum();
    set.states
        .iter()
        .map(|state| {
            let near: Real = weights
                .iter()
                .filter(|(held, _)| held.within_half_edge(&state.held))
                .map(|(_, w)| w)
                .sum();
            if total > 0.0 { near / total } else { 0.0 }
        })
        .collect()
}
