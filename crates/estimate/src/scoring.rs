//! Steps 1 to 4 in each view of one look: the observed region, every
//! state's appearance selected by length, adjusted and scored by R, and in
//! the extended procedure the stereo depth of the silhouette's edges.

use std::collections::BTreeMap;

use drape_camera::{Camera, StereoRig};
use drape_garment::HoldSpec;
use drape_geom::{Point2, Point3, Pose, Real};
use drape_imaging::Mask;
use drape_predict::{Mirror, PredictionSet, StateKey};

use crate::appearance::{self, Appearance, CoverageCounter, PackedMask};
use crate::result::{Candidate, Dropped, EstimateError, Timings, ViewEstimate, timed};
use crate::{EstimateParams, Observation, Procedure, edge_depth, region};
use crate::{adjustment, ranking, selection};

/// The views' names, left first.
pub(crate) const VIEWS: [&str; 2] = ["left", "right"];

/// How many of the best-scoring states also have their depth mirror scored.
pub const MIRRORS_SCORED: usize = 10;

/// What scoring needs besides the look: the set, each state's triangles
/// over its appearance's points, which of the states to consider, and the
/// parameters.
pub(crate) struct Scoring<'a> {
    pub set: &'a PredictionSet,
    pub triangles: &'a [Vec<[usize; 3]>],
    /// Per state of the set, whether it is considered: one that is not is
    /// never a hypothesis, as if the set did not hold it.
    pub among: &'a [bool],
    pub params: &'a EstimateParams,
}

/// One view after steps 1-4: its candidates, the adjusted appearance of
/// each not dropped, and what steps 5-6 need of the observation.
pub(crate) struct ScoredView {
    pub view: ViewEstimate,
    pub adjusted: BTreeMap<StateKey, Appearance>,
    /// The observed region and its boundary pixels; none without a region.
    pub observed: Option<(Mask, Vec<(usize, usize)>)>,
}

/// The first gripper's position in the world.
pub(crate) fn grip_point(look: &Observation) -> Point3 {
    Pose::from(look.world_from_grip().translation) * Point3::origin()
}

/// The holding point's pixel in each view of `look`, after checking that
/// at least one view sees the grip (the look's images and masks are of its
/// cameras' size: `Observation` checked that when it was made).
pub(crate) fn grip_pixels(look: &Observation) -> Result<[Option<Point2>; 2], EstimateError> {
    let cameras = [look.rig().left(), look.rig().right()];
    let grip_px = cameras.map(|c| c.project_in_image(&grip_point(look)));
    if grip_px.iter().all(Option::is_none) {
        return Err(EstimateError::GripNotVisible);
    }
    Ok(grip_px)
}

impl Scoring<'_> {
    /// Steps 1-4 in both views of one look, and in the extended procedure
    /// the stereo depth of the silhouette's edges. The depth mirrors scored
    /// are of `mirror_contenders` only, when given.
    pub fn score_look(
        &self,
        look: &Observation,
        grip_px: [Option<Point2>; 2],
        mirror_contenders: Option<&[usize]>,
        counters: &mut [CoverageCounter; 2],
        timings: &mut Timings,
    ) -> [ScoredView; 2] {
        let cameras = [look.rig().left(), look.rig().right()];
        // Step 1 in both views.
        let regions = [0, 1].map(|k| {
            let grip = grip_px[k].ok_or(region::NoRegion::GripOutside)?;
            timed(&mut timings.observed_region, || {
                region::view_region(
                    &look.images()[k],
                    look.masks()[k].as_ref(),
                    grip,
                    &self.params.region,
                )
            })
        });
        let grip_point = grip_point(look);
        let seen_lengths = match self.params.procedure {
            Procedure::Paper => [None, None],
            Procedure::Extended => {
                selection::seen_lengths(&cameras, &grip_point, grip_px, &regions)
            }
        };
        let mut regions = regions.map(Some);
        let mut scored = [0, 1].map(|k| {
            let view = ViewScoring {
                scoring: self,
                camera: cameras[k],
                world_from_grip: look.world_from_grip(),
                mirror_contenders,
            };
            let region = regions[k].take().expect("each view's region is taken once");
            view.score(
                region,
                grip_px[k],
                seen_lengths[k],
                &mut counters[k],
                timings,
            )
        });
        // Beyond the paper: how far each state's edges lie from the depth
        // the stereo pair measures for the silhouette's.
        if self.params.procedure == Procedure::Extended {
            timed(&mut timings.edge_depth, || {
                score_edge_depth(&mut scored, look.rig(), &grip_point, self.triangles)
            });
        }
        scored
    }

    /// Which states (index and mirror) the procedure considers, in the
    /// set's order.
    fn hypotheses(&self) -> Vec<StateKey> {
        let procedure = self.params.procedure;
        self.set
            .states
            .iter()
            .enumerate()
            .filter(|&(index, s)| {
                self.among[index]
                    && (procedure == Procedure::Extended || matches!(s.held, HoldSpec::Node(_)))
            })
            .flat_map(|(index, _)| {
                let mirrors: &[Mirror] = match procedure {
                    Procedure::Paper => &[Mirror::AsSimulated],
                    Procedure::Extended => &Mirror::BOTH,
                };
                mirrors
                    .iter()
                    .map(move |&mirror| StateKey { index, mirror })
            })
            .collect()
    }
}

/// Each candidate of the left view scored so far gets its
/// [`Candidate::edge_depth_error_m`], when both views found a region.
fn score_edge_depth(
    scored: &mut [ScoredView; 2],
    rig: &StereoRig,
    grip_point: &Point3,
    triangles: &[Vec<[usize; 3]>],
) {
    let (Some((left, _)), Some((right, _))) = (&scored[0].observed, &scored[1].observed) else {
        return;
    };
    // A row's edges are its leftmost and rightmost points, which correspond
    // along the epipolar curves of a side-by-side rig only.
    let baseline = rig.right_from_left().translation.vector;
    if baseline.x.abs() < 0.9 * baseline.norm() {
        return;
    }
    let grip_depth_m = (rig.left().camera_from_world() * grip_point).z;
    let observed = edge_depth::observed_edges(rig, [left, right], grip_depth_m);
    let view = &mut scored[0];
    for c in &mut view.view.candidates {
        if let Some(appearance) = view.adjusted.get(&c.key()) {
            c.edge_depth_error_m =
                edge_depth::edge_depth_error(&observed, appearance, &triangles[c.index]);
        }
    }
}

/// One view's camera and grip, for steps 2-4.
struct ViewScoring<'a> {
    scoring: &'a Scoring<'a>,
    camera: &'a Camera,
    world_from_grip: &'a Pose,
    mirror_contenders: Option<&'a [usize]>,
}

/// The observed region as steps 2-4 compare with it.
struct Observed {
    grip: Point2,
    bits: PackedMask,
    /// Its leftmost and rightmost pixel columns.
    columns: (usize, usize),
    /// The longer of this view's length below the grip and the other
    /// view's, pixels, and whether the region it comes from was cut by its
    /// image's bottom.
    length: (Real, bool),
}

impl ViewScoring<'_> {
    /// Steps 2-4 in one view, given its observed region (step 1): every
    /// hypothesis's appearance selected by length (against the longer of the
    /// region's length and `seen_length`, the other view's, when given),
    /// adjusted and scored by R (unranked). The depth mirrors scored are
    /// those of the view's [`MIRRORS_SCORED`] best direct states, of the
    /// mirror contenders only when given.
    fn score(
        &self,
        region: Result<Mask, region::NoRegion>,
        grip_px: Option<Point2>,
        seen_length: Option<(Real, bool)>,
        counter: &mut CoverageCounter,
        timings: &mut Timings,
    ) -> ScoredView {
        let empty = |grip: Option<Point2>, why: String| ScoredView {
            view: ViewEstimate {
                grip_px: grip,
                region_pixels: 0,
                no_region: Some(why),
                candidates: Vec::new(),
                chosen: None,
            },
            adjusted: BTreeMap::new(),
            observed: None,
        };
        let Some(grip) = grip_px else {
            return empty(None, region::NoRegion::GripOutside.to_string());
        };
        let region = match region {
            Ok(m) => m,
            Err(why) => return empty(Some(grip), why.to_string()),
        };
        let Some((left, _, right, low)) = region::bounding_box(&region) else {
            return empty(Some(grip), "empty region".into());
        };
        let own = ((low as Real - grip.y).max(1.0), low + 1 >= region.height());
        let observed = Observed {
            grip,
            bits: PackedMask::new(&region),
            columns: (left, right),
            length: match seen_length {
                Some(seen) if seen.0 > own.0 => seen,
                _ => own,
            },
        };
        let mut candidates = self.score_candidates(&observed, counter, timings);
        let adjusted = candidates
            .iter_mut()
            .filter_map(|(c, a)| Some((c.key(), a.take()?)))
            .collect();
        let boundary = region::boundary_pixels(&region);
        ScoredView {
            view: ViewEstimate {
                grip_px: Some(grip),
                region_pixels: observed.bits.total(),
                no_region: None,
                candidates: candidates.into_iter().map(|(c, _)| c).collect(),
                chosen: None,
            },
            adjusted,
            observed: Some((region, boundary)),
        }
    }

    /// Every hypothesis scored: the direct states first, then the depth
    /// mirrors. A depth mirror looks almost the same as its state (exactly
    /// so under weak perspective), so it is projected and scored only for
    /// the states whose direct appearance ranks among the best: elsewhere
    /// it cannot win.
    fn score_candidates(
        &self,
        observed: &Observed,
        counter: &mut CoverageCounter,
        timings: &mut Timings,
    ) -> Vec<(Candidate, Option<Appearance>)> {
        let (direct, mirrors): (Vec<_>, Vec<_>) = self
            .scoring
            .hypotheses()
            .into_iter()
            .partition(|key| !key.mirror.is_mirrored());
        let mut candidates: Vec<(Candidate, Option<Appearance>)> = direct
            .into_iter()
            .map(|key| self.score_one(observed, key, counter, timings))
            .collect();
        let mut by_r: Vec<&Candidate> = candidates
            .iter()
            .map(|(c, _)| c)
            .filter(|c| c.dropped.is_none())
            .collect();
        by_r.sort_by(|a, b| b.r.total_cmp(&a.r));
        let contenders: Vec<usize> = by_r
            .iter()
            .take(MIRRORS_SCORED)
            .map(|c| c.index)
            .filter(|i| self.mirror_contenders.is_none_or(|given| given.contains(i)))
            .collect();
        for key in mirrors {
            if contenders.contains(&key.index) {
                candidates.push(self.score_one(observed, key, counter, timings));
            } else {
                let held = self.scoring.set.states[key.index].held;
                let mut candidate = Candidate::unscored(key.index, held, key.mirror);
                candidate.dropped = Some(Dropped::MirrorNotScored);
                candidates.push((candidate, None));
            }
        }
        candidates
    }

    /// Steps 2-4 for one hypothesis: project, select by length, adjust,
    /// overlap ratio. The adjusted appearance of a candidate kept.
    fn score_one(
        &self,
        observed: &Observed,
        StateKey { index, mirror }: StateKey,
        counter: &mut CoverageCounter,
        timings: &mut Timings,
    ) -> (Candidate, Option<Appearance>) {
        let state = &self.scoring.set.states[index];
        let params = self.scoring.params;
        let mut candidate = Candidate::unscored(index, state.held, mirror);
        let appearance = timed(&mut timings.model_appearance, || {
            appearance::project_state(self.camera, state, self.world_from_grip, mirror)
        });
        let Some(appearance) = appearance else {
            candidate.dropped = Some(Dropped::BehindCamera);
            return (candidate, None);
        };
        let (length, truncated) = observed.length;
        let (ratio, keep) = timed(&mut timings.selection, || {
            selection::select_by_length(
                &appearance,
                observed.grip,
                length,
                params.length_tolerance,
                truncated,
            )
        });
        candidate.length_ratio = Some(ratio);
        if !keep {
            candidate.dropped = Some(Dropped::Length { ratio });
            return (candidate, None);
        }
        let adjusted = timed(&mut timings.adjustment, || {
            let (left, right) = observed.columns;
            let adjustment = adjustment::adjust_appearance(
                &appearance,
                observed.grip,
                length,
                truncated,
                // Pixel edges, not centres: the region's outermost pixels
                // reach half a pixel further than their centres.
                left as Real - 0.5,
                right as Real + 0.5,
            );
            candidate.adjustment = adjustment;
            appearance.adjusted(&adjustment, observed.grip.x)
        });
        candidate.r = timed(&mut timings.overlap_ratio, || {
            ranking::overlap_ratio(
                counter,
                &adjusted,
                &self.scoring.triangles[index],
                &observed.bits,
            )
        });
        (candidate, Some(adjusted))
    }
}
