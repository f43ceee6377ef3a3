//! Step 6, contour consistency: around the next point, the observed and the
//! model silhouettes must agree, or the candidate is dropped and the next
//! best is tried (with step 5 again).

use drape_garment::{GarmentModel, HoldSpec};
use drape_geom::Real;
use drape_imaging::Mask;
use drape_predict::PredictionSet;

use crate::appearance::{Appearance, CoverageCounter};
use crate::next_point::next_point;
use crate::result::{Consistency, Dropped, NextPoint, PointKind, Timings, timed};
use crate::scoring::ScoredView;
use crate::{EstimateParams, Procedure};

/// Step 6: intersection over union of the observed and model silhouettes in
/// a disc of `radius_px` around the next point.
pub fn contour_consistency(
    observed: &Mask,
    model: &Mask,
    point: &NextPoint,
    radius_px: Real,
    min_iou: Real,
) -> Consistency {
    let (pu, pv) = (point.pixel.x, point.pixel.y);
    let r = radius_px.max(1.0);
    let (mut both, mut either) = (0usize, 0usize);
    let range = |c: Real, n: usize| {
        ((c - r).floor().max(0.0) as usize)
            ..(((c + r).ceil() as usize).min(n.saturating_sub(1)) + 1)
    };
    for v in range(pv, observed.height()) {
        for u in range(pu, observed.width()) {
            if (u as Real - pu).powi(2) + (v as Real - pv).powi(2) > r * r {
                continue;
            }
            let (a, b) = (observed.get(u, v), model.get(u, v));
            both += usize::from(a && b);
            either += usize::from(a || b);
        }
    }
    let iou = if either == 0 {
        0.0
    } else {
        both as Real / either as Real
    };
    Consistency {
        iou,
        consistent: iou >= min_iou,
        waived: false,
    }
}

/// What steps 5 and 6 look for: the parts to hold next (name and node
/// index), in the garment, among the set's states.
pub(crate) struct Choosing<'a> {
    pub set: &'a PredictionSet,
    pub triangles: &'a [Vec<[usize; 3]>],
    pub model: &'a GarmentModel,
    pub targets: &'a [(String, usize)],
    pub params: &'a EstimateParams,
}

impl Choosing<'_> {
    /// Steps 5-6 in one view: the next point and the contour-consistency
    /// check, down the ranking, until a candidate passes or
    /// [`EstimateParams::consistency_tries`] holds have been tried; the
    /// view's choice is set in `scored`.
    pub fn choose_in_view(
        &self,
        scored: &mut ScoredView,
        counter: &mut CoverageCounter,
        timings: &mut Timings,
    ) {
        let ScoredView {
            view,
            adjusted,
            observed,
        } = scored;
        let Some((observed, boundary)) = observed else {
            return;
        };
        timed(&mut timings.next_point_and_consistency, || {
            // The holds tried so far: a hold's depth mirror and its other
            // shapes are the same try.
            let mut tried: Vec<HoldSpec> = Vec::new();
            for (k, candidate) in view.candidates.iter_mut().enumerate() {
                let Some(adjusted) = adjusted.get(&candidate.key()) else {
                    break;
                };
                if !tried.contains(&candidate.held) {
                    if tried.len() >= self.params.consistency_tries {
                        break;
                    }
                    tried.push(candidate.held);
                }
                let index = candidate.index;
                let Some(point) =
                    self.next_point(index, candidate.held, adjusted, observed, boundary)
                else {
                    break;
                };
                let silhouette = counter.mask(adjusted, &self.triangles[index]);
                let consistency = self.consistency(index, observed, &silhouette, &point);
                candidate.next_point = Some(point);
                candidate.consistency = Some(consistency);
                if consistency.consistent {
                    view.chosen = Some(k);
                    break;
                }
                candidate.dropped = Some(Dropped::Inconsistent {
                    iou: consistency.iou,
                });
            }
        });
    }

    /// Step 5 for candidate `index`, held at `hold`: a part the first
    /// gripper already holds is not the next one.
    fn next_point(
        &self,
        index: usize,
        hold: HoldSpec,
        adjusted: &Appearance,
        observed: &Mask,
        boundary: &[(usize, usize)],
    ) -> Option<NextPoint> {
        let held = hold.weights(self.model).unwrap_or_default();
        let free: Vec<(String, usize)> = self
            .targets
            .iter()
            .filter(|(_, node)| !held.iter().any(|&(i, _)| i == *node))
            .cloned()
            .collect();
        next_point(
            adjusted,
            observed,
            boundary,
            &free,
            &self.triangles[index],
            self.params.concave_margin * observed.height() as Real,
        )
    }

    /// Step 6 for candidate `index` whose silhouette is `model`.
    fn consistency(
        &self,
        index: usize,
        observed: &Mask,
        model: &Mask,
        point: &NextPoint,
    ) -> Consistency {
        let params = self.params;
        let h = observed.height() as Real;
        let mut consistency = contour_consistency(
            observed,
            model,
            point,
            params.consistency_radius * h,
            params.consistency_min_iou,
        );
        if !consistency.consistent
            && params.procedure == Procedure::Extended
            && point.kind == PointKind::LowestPoint
            && self.set.states[index].surface.is_some()
        {
            // The lowest point is the observation's own, and where a
            // hanging cloth's shapes differ most: a state drawn from its
            // surface (the cloth model) failed the check there more often
            // when right than when wrong. Without this exemption the cloth
            // model's soft final states were right for 26 of 59 tuning
            // scenes, 32 with it; the spring model's nodes keep the check
            // (17 and 15 without it, 18 and 16 with).
            consistency.consistent = true;
            consistency.waived = true;
        }
        consistency
    }
}
