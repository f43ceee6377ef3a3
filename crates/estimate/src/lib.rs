//! Paper Section IV: estimating the state of a hanging garment from a stereo
//! pair, and where in each image the part to hold next lies.
//!
//! For each view separately, every predicted state is placed at the first
//! gripper's pose and projected through that camera ([`appearance`]). Then,
//! in the paper's order (the extended procedure takes the observed length of
//! steps 2 and 3 from both views, the longer of the two):
//!
//! 1. **observed region** ([`region::observed_region`]): the largest region
//!    of uniform colour under the holding position (or a mask the user gives);
//! 2. **selection by vertical length** ([`selection::select_by_length`]): a state whose
//!    appearance reaches further below the grip than
//!    `1 + length_tolerance` times the observed region, or less than its
//!    inverse, is clearly something else and is dropped;
//! 3. **vertical translation** and **width normalisation**
//!    ([`adjustment::adjust_appearance`]): a longer model is moved up by the difference
//!    (the garment may be held between nodes), then stretched horizontally to
//!    the observed width, separately left and right of the holding point;
//! 4. **overlap ratio** `R = overlap/model + overlap/observed` (0 to 2)
//!    ([`ranking::overlap_ratio`]), and **ranking** ([`ranking::rank_candidates`]): by R in
//!    the paper's procedure; in the extended one, by how probably the
//!    garment is held within half an edge of the candidate's hold, given both
//!    views' R ([`ranking::hold_posterior`]), then by R;
//! 5. **the next point to hold** ([`next_point::next_point`]): the observed edge point
//!    nearest the target part (a shoulder) if the part is easy to grasp in the
//!    model appearance (not concave, not overlapped), else the lowest point of
//!    the observed region;
//! 6. **contour consistency** ([`consistency::contour_consistency`]) around that point:
//!    if the observed and model silhouettes disagree there, the candidate is
//!    dropped and the next best R is tried;
//!
//! and finally 7. **synthesis** of the two views into one decision
//! ([`synthesis::synthesise`]).
//!
//! [`Procedure::Paper`] is the paper's procedure as it is: node states only,
//! and the views must agree. [`Procedure::Extended`] goes beyond it: states
//! held between nodes when the prediction set has them, both depth mirrors
//! (perspective tells them apart a little), a ranking by the posterior
//! probability of the hold's neighbourhood rather than by R (see below),
//! and, when the views disagree, the more probable of their choices. Either
//! way the decision carries a confidence: of the softmax weights of the
//! states' summed R, the share of the states within half an edge of it (for
//! which it would be right).
//!
//! Ranking by that probability makes the extended decision the hold most
//! probably within half an edge of the truth, not the single best-fitting
//! shape. Where shapes fit about equally, as those of the holds around one
//! node do, it prefers the node, which is right for itself and all its
//! midpoints, to one of those midpoints, which is right for itself and its
//! two end nodes only. The posterior is taken from every state scored,
//! before the consistency check drops any, and is also the decision's
//! confidence.
//!
//! The extended procedure also uses what the paper leaves unused in a
//! stereo pair: depth. The left region's edges are found in the right region
//! along their epipolar curves, which measures their depth row by row
//! ([`edge_depth`]); each state's left-view appearance is compared with it at
//! its own edges, and the mean difference counts against the state in the
//! posterior ([`EstimateParams::edge_depth_weight`]). It tells apart shapes
//! whose silhouettes are alike but which hang at other depths.
//!
//! And it may look more than once ([`Estimator::estimate`] with several looks): a garment hanging
//! from one point hangs the same in the grip frame whichever way the
//! gripper faces, so after the first gripper turns it about the vertical a
//! second stereo pair sees the same shape from another side. Shapes alike
//! from the front (one whose layers hang apart in depth, and one flat) are
//! not alike from 45° aside. Every view of every look is scored alike, and
//! their R, less their edge depth penalties, are summed into the one
//! posterior; the decision and its next points are the first look's.
//!
//! # Use
//!
//! An [`Estimator`] holds the prediction set, the garment model and the
//! parameters, and the scratch memory its estimates reuse. Give it a look
//! (an [`Observation`]: a stereo pair, its rig and the first gripper's pose),
//! or several looks at the same hold, and it returns a [`StateEstimate`]:
//!
//! ```
//! use drape_estimate::{EstimateParams, Estimator};
//! use drape_garment::GarmentModel;
//! use drape_predict::{Holds, predict};
//! use std::path::Path;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! # let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/scene_pullover_node10");
//! // A folder `drape scene` wrote: the stereo pair, the rig, the grip, the garment as measured.
//! let look = drape_io::look::read_look(&scene)?;
//! let garment = drape_io::garment::read_garment(scene.join("garment.json"))?;
//! let set = predict(&garment, Holds::NodesAndMidpoints, false)?;
//! let mut estimator = Estimator::new(set, GarmentModel::build(&garment)?, EstimateParams::default())?;
//! let estimate = estimator.estimate(&[look])?;
//! let chosen = estimate.decision.chosen.as_ref().expect("a decision");
//! println!("held at {} (confidence {:.2})", chosen.held, estimate.decision.confidence);
//! # Ok(())
//! # }
//! ```
//!
//! A caller that rules states out as it goes (the episode's controller,
//! round by round) builds one estimator on the whole set and asks it
//! [`Estimator::estimate_among`] the states still allowed, with its own
//! parameters: the estimate is that of an estimator built on those states
//! alone, its candidates' indices the whole set's.

pub mod adjustment;
pub mod appearance;
pub mod consistency;
pub mod edge_depth;
pub mod next_point;
pub mod overlay;
mod params;
pub mod plausibility;
pub mod ranking;
pub mod region;
mod result;
mod scoring;
pub mod selection;
pub mod synthesis;

use std::collections::BTreeMap;

use drape_garment::GarmentModel;
use drape_predict::{PredictedState, PredictionSet, StateKey};

pub use appearance::{Adjustment, Appearance, CoverageCounter, PackedMask};
/// The look the estimate reads ([`drape_robot::Observation`]).
pub use drape_robot::Observation;
pub use params::{EstimateParams, Procedure, default_targets};
pub use region::{NoRegion, RegionParams};
pub use result::{
    Candidate, Chosen, ChosenShape, Consistency, Decision, Dropped, EstimateError, NextPoint,
    NextTarget, PointKind, SeenPoint, StateEstimate, Timings, ViewEstimate,
};
pub use scoring::MIRRORS_SCORED;

use consistency::Choosing;
use result::timed;
use scoring::{ScoredView, Scoring};

/// Section IV, ready to run on looks at a hanging garment: the prediction
/// set, the garment model, the parameters, and scratch memory reused from
/// one estimate to the next.
pub struct Estimator {
    set: PredictionSet,
    model: GarmentModel,
    params: EstimateParams,
    /// The parts to hold next: name and node index.
    targets: Vec<(String, usize)>,
    /// Each state's triangles over its appearance's points.
    triangles: Vec<Vec<[usize; 3]>>,
    /// Per view, the coverage counter of the last image size seen.
    counters: Option<[CoverageCounter; 2]>,
    timings: Timings,
    /// What is doubtful about the set, for every estimate's warnings.
    set_warnings: Vec<String>,
    /// The last estimate's warnings.
    warnings: Vec<String>,
}

impl Estimator {
    /// An estimator of `model`'s states in `set`; fails when the set is of
    /// another style or other sizes ([`plausibility::check_set_matches`]),
    /// when most of its states did not converge, or when
    /// a target part (`params.targets`, or the style's [`default_targets`])
    /// does not exist.
    pub fn new(
        set: PredictionSet,
        model: GarmentModel,
        params: EstimateParams,
    ) -> Result<Estimator, EstimateError> {
        if set.garment.style != model.style {
            return Err(EstimateError::StyleMismatch {
                set: set.garment.style,
                garment: model.style,
            });
        }
        plausibility::check_set_matches(&set, &model)?;
        let set_warnings = set
            .convergence()
            .map_err(|e| EstimateError::Prediction(e.to_string()))?
            .into_iter()
            .collect();
        let targets = resolve_targets(&model, &params)?;
        let triangles = set
            .states
            .iter()
            .map(|s| s.drawn_triangles(&model.triangles))
            .collect();
        Ok(Estimator {
            set,
            model,
            params,
            targets,
            triangles,
            counters: None,
            timings: Timings::default(),
            set_warnings,
            warnings: Vec::new(),
        })
    }

    /// The prediction set.
    pub fn set(&self) -> &PredictionSet {
        &self.set
    }

    /// The garment model.
    pub fn model(&self) -> &GarmentModel {
        &self.model
    }

    /// The parameters.
    pub fn params(&self) -> &EstimateParams {
        &self.params
    }

    /// Seconds per step of the last estimate.
    pub fn timings(&self) -> &Timings {
        &self.timings
    }

    /// What was doubtful about the last estimate's inputs (the set's
    /// unconverged states, say), each a sentence; kept, like the timings,
    /// outside the result.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Section IV on `looks` at the same hold: the first, and beyond the
    /// paper further ones, each its own stereo pair, rig and gripper pose
    /// (the first gripper turned about the vertical, say, or a second rig).
    /// The shape hanging from the gripper is the same in each, so in the
    /// extended procedure the views of every look are scored alike and their
    /// R summed into one posterior; the decision, its next points and the
    /// consistency check are the first look's. The paper's procedure reads
    /// the first look only.
    pub fn estimate(&mut self, looks: &[Observation]) -> Result<StateEstimate, EstimateError> {
        let every = vec![true; self.set.states.len()];
        let mut counters = self.counters.take();
        let estimated =
            self.estimate_with(looks, &every, &self.params, &self.targets, &mut counters);
        self.counters = counters;
        self.keep_diagnostics(estimated)
    }

    /// [`Estimator::estimate`] among the states of the set for which
    /// `among` is true, with `params` instead of the estimator's own: a
    /// controller's round, say, that matches only the states it has not
    /// ruled out, with its own targets and tolerances, on an estimator
    /// built once for the whole set. A state left out is absent as if the
    /// set did not hold it (no candidate in any view, no weight in the
    /// posterior, not a depth mirror contender), so the estimate is that
    /// of an estimator built on the set of those states alone, except that
    /// candidates' indices are the whole set's. Fails as [`Estimator::new`]
    /// does on a target part (`params.targets`) that does not exist.
    pub fn estimate_among(
        &mut self,
        looks: &[Observation],
        among: impl Fn(&PredictedState) -> bool,
        params: &EstimateParams,
    ) -> Result<StateEstimate, EstimateError> {
        let targets = resolve_targets(&self.model, params)?;
        let among: Vec<bool> = self.set.states.iter().map(among).collect();
        let mut counters = self.counters.take();
        let estimated = self.estimate_with(looks, &among, params, &targets, &mut counters);
        self.counters = counters;
        self.keep_diagnostics(estimated)
    }

    /// The timings and warnings of an estimate made, kept beside it.
    fn keep_diagnostics(
        &mut self,
        estimated: Result<(StateEstimate, Timings), EstimateError>,
    ) -> Result<StateEstimate, EstimateError> {
        let (estimate, timings) = estimated?;
        self.timings = timings;
        self.warnings = self.set_warnings.clone();
        Ok(estimate)
    }

    /// Section IV on `looks` among the states marked in `among` (one flag
    /// per state of the set), with `params` and the parts to hold next
    /// `targets`; `counters` are the coverage counters of the last estimate
    /// and take this one's.
    fn estimate_with(
        &self,
        looks: &[Observation],
        among: &[bool],
        params: &EstimateParams,
        targets: &[(String, usize)],
        counters: &mut Option<[CoverageCounter; 2]>,
    ) -> Result<(StateEstimate, Timings), EstimateError> {
        let CheckedLooks {
            first,
            further,
            first_grip_px,
            further_grip_px,
        } = checked_looks(looks, params)?;
        let mut timings = Timings::default();
        let mut view_counters = counters_for(counters.take(), first);
        let scoring = Scoring {
            set: &self.set,
            triangles: &self.triangles,
            among,
            params,
        };
        let mut scored =
            scoring.score_look(first, first_grip_px, None, &mut view_counters, &mut timings);
        // A further look scores the depth mirrors of the states that are
        // among the best both there and in the first look (where a state and
        // its mirror look alike, so its direct R tells which mirrors can
        // win). The first look's contenders alone, scored in every look,
        // gave the cloth model 47 and 40 of the benchmark's 59 holds right
        // (stiff, soft) instead of 50 and 39, and the spring model 17 and 17
        // instead of 17 and 20: more mirrors, more shapes to be confused with.
        let contenders: Vec<usize> = scored
            .iter()
            .flat_map(|s| &s.view.candidates)
            .filter(|c| c.mirror.is_mirrored() && c.dropped.is_none())
            .map(|c| c.index)
            .collect();
        let mut further_looks = score_further_looks(
            &scoring,
            further,
            further_grip_px,
            &contenders,
            &mut timings,
        );
        let posterior = timed(&mut timings.ranking, || {
            rank_every_view(&mut scored, &mut further_looks, &self.set, params)
        });
        let choosing = Choosing {
            set: &self.set,
            triangles: &self.triangles,
            model: &self.model,
            targets,
            params,
        };
        for (k, view) in scored.iter_mut().enumerate() {
            choosing.choose_in_view(view, &mut view_counters[k], &mut timings);
        }
        let [left, right] = scored;
        let regions = [left.observed, right.observed].map(|o| o.map(|(mask, _)| mask));
        let views = [left.view, right.view];
        let mut adjusted = [left.adjusted, right.adjusted];
        let decision = timed(&mut timings.synthesis, || {
            synthesis::synthesise(&views, &further_looks, &posterior, &self.set, params)
        });
        let shape = decision
            .chosen
            .as_ref()
            .map(|c| self.chosen_shape(c, first, &mut adjusted));
        *counters = Some(view_counters);
        let estimate = StateEstimate {
            procedure: params.procedure,
            views,
            further_looks,
            decision,
            shape,
            regions,
        };
        Ok((estimate, timings))
    }

    /// The decided state placed at the first look's gripper and adjusted in
    /// each of its views (taken from the views' `adjusted` appearances).
    fn chosen_shape(
        &self,
        chosen: &Chosen,
        first: &Observation,
        adjusted: &mut [BTreeMap<StateKey, Appearance>; 2],
    ) -> ChosenShape {
        let key = chosen.key();
        ChosenShape {
            points_in_world: self.set.states[chosen.index]
                .place_drawn(first.world_from_grip(), chosen.mirror),
            adjusted: [0, 1].map(|k| adjusted[k].remove(&key)),
        }
    }
}

/// The parts to hold next, name and node index: `params.targets`, or the
/// style's [`default_targets`]; an error names a part `model` has not.
fn resolve_targets(
    model: &GarmentModel,
    params: &EstimateParams,
) -> Result<Vec<(String, usize)>, EstimateError> {
    let names = (params.targets.clone()).unwrap_or_else(|| default_targets(model.style));
    names
        .into_iter()
        .map(|name| match model.part(&name) {
            Some(node) => Ok((name, node.index())),
            None => Err(EstimateError::UnknownPart {
                style: model.style,
                part: name,
            }),
        })
        .collect()
}

/// Coverage counters for `look`'s image size: `previous` when the size is
/// the same.
fn counters_for(
    previous: Option<[CoverageCounter; 2]>,
    look: &Observation,
) -> [CoverageCounter; 2] {
    let sizes = look
        .images()
        .each_ref()
        .map(|i| (i.width() as usize, i.height() as usize));
    previous
        .filter(|c| (0..2).all(|k| c[k].size() == sizes[k]))
        .unwrap_or_else(|| sizes.map(|(w, h)| CoverageCounter::new(w, h)))
}

/// Steps 1-4 in each view of each further look, its depth mirrors scored
/// for `contenders` only.
fn score_further_looks(
    scoring: &Scoring,
    further: &[Observation],
    grip_px: Vec<[Option<drape_geom::Point2>; 2]>,
    contenders: &[usize],
    timings: &mut Timings,
) -> Vec<[ViewEstimate; 2]> {
    further
        .iter()
        .zip(grip_px)
        .map(|(look, grip_px)| {
            let mut counters = look
                .images()
                .each_ref()
                .map(|image| CoverageCounter::new(image.width() as usize, image.height() as usize));
            scoring
                .score_look(look, grip_px, Some(contenders), &mut counters, timings)
                .map(|s| s.view)
        })
        .collect()
}

/// The looks the procedure reads, checked: each sees the grip, none
/// repeats another, and no pair has its images swapped.
struct CheckedLooks<'l> {
    first: &'l Observation,
    /// In the extended procedure the further looks, in the paper's none.
    further: &'l [Observation],
    first_grip_px: [Option<drape_geom::Point2>; 2],
    further_grip_px: Vec<[Option<drape_geom::Point2>; 2]>,
}

/// Checks `looks` as the procedure of `params` reads them.
fn checked_looks<'l>(
    looks: &'l [Observation],
    params: &EstimateParams,
) -> Result<CheckedLooks<'l>, EstimateError> {
    let (first, further) = looks.split_first().ok_or(EstimateError::NoLook)?;
    let further = match params.procedure {
        Procedure::Paper => &[],
        Procedure::Extended => further,
    };
    let first_grip_px = scoring::grip_pixels(first)?;
    let further_grip_px = further_grip_pixels(further)?;
    plausibility::check_distinct_looks(&looks[..1 + further.len()])?;
    plausibility::check_not_swapped(first.images(), first_grip_px)?;
    for (k, (look, grip_px)) in further.iter().zip(&further_grip_px).enumerate() {
        plausibility::check_not_swapped(look.images(), *grip_px).map_err(|e| {
            EstimateError::InLook {
                look: k + 2,
                error: Box::new(e),
            }
        })?;
    }
    Ok(CheckedLooks {
        first,
        further,
        first_grip_px,
        further_grip_px,
    })
}

/// The holding point's pixels in each further look (numbered from 2 in an
/// error).
fn further_grip_pixels(
    further: &[Observation],
) -> Result<Vec<[Option<drape_geom::Point2>; 2]>, EstimateError> {
    further
        .iter()
        .enumerate()
        .map(|(k, look)| {
            scoring::grip_pixels(look).map_err(|e| EstimateError::InLook {
                look: k + 2,
                error: Box::new(e),
            })
        })
        .collect()
}

/// The posterior over the holds, from every state scored, before the
/// consistency check drops any: the confidence's, and the extended
/// procedure's ranking of every view's candidates (the paper's ranks by
/// each view's R alone).
fn rank_every_view(
    scored: &mut [ScoredView; 2],
    further_looks: &mut [[ViewEstimate; 2]],
    set: &PredictionSet,
    params: &EstimateParams,
) -> Vec<drape_geom::Real> {
    let posterior = ranking::hold_posterior(
        [&scored[0].view, &scored[1].view],
        further_looks,
        set,
        params,
    );
    let by: &[drape_geom::Real] = match params.procedure {
        Procedure::Paper => &[],
        Procedure::Extended => &posterior,
    };
    let views = scored.iter_mut().map(|s| &mut s.view);
    for view in views.chain(further_looks.iter_mut().flatten()) {
        ranking::rank_candidates(&mut view.candidates, by);
    }
    posterior
}
