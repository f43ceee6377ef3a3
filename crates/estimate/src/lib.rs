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
//! 2. **selection by vertical length** ([`select_by_length`]): a state whose
//!    appearance reaches further below the grip than
//!    `1 + length_tolerance` times the observed region, or less than its
//!    inverse, is clearly something else and is dropped;
//! 3. **vertical translation** and **width normalisation**
//!    ([`adjust_appearance`]): a longer model is moved up by the difference
//!    (the garment may be held between nodes), then stretched horizontally to
//!    the observed width, separately left and right of the holding point;
//! 4. **overlap ratio** `R = overlap/model + overlap/observed` (0 to 2)
//!    ([`overlap_ratio`]), and **ranking** ([`rank_candidates`]): by R in
//!    the paper's procedure; in the extended one, by how probably the
//!    garment is held within half an edge of the candidate's hold, given both
//!    views' R ([`hold_posterior`]), then by R;
//! 5. **the next point to hold** ([`next_point`]): the observed edge point
//!    nearest the target part (a shoulder) if the part is easy to grasp in the
//!    model appearance (not concave, not overlapped), else the lowest point of
//!    the observed region;
//! 6. **contour consistency** ([`contour_consistency`]) around that point:
//!    if the observed and model silhouettes disagree there, the candidate is
//!    dropped and the next best R is tried;
//!
//! and finally 7. **synthesis** of the two views into one decision
//! ([`synthesise`]).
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
//! And it may look more than once ([`estimate_looks`]): a garment hanging
//! from one point hangs the same in the grip frame whichever way the
//! gripper faces, so after the first gripper turns it about the vertical a
//! second stereo pair sees the same shape from another side. Shapes alike
//! from the front (one whose layers hang apart in depth, and one flat) are
//! not alike from 45° aside. Every view of every look is scored alike, and
//! their R, less their edge depth penalties, are summed into the one
//! posterior; the decision and its next points are the first look's.

pub mod appearance;
pub mod edge_depth;
pub mod overlay;
pub mod region;

use std::collections::BTreeMap;
use std::time::Instant;

use drape_camera::{Camera, StereoRig};
use drape_garment::{GarmentModel, HoldSpec, Style};
use drape_geom::{Point2, Pose, Real};
use drape_imaging::Mask;
use drape_predict::PredictionSet;
use image::RgbImage;
use serde::Serialize;

pub use appearance::{Adjustment, Appearance, CoverageCounter, PackedMask};
/// The look the estimate reads ([`drape_robot::Observation`]).
pub use drape_robot::Observation;
pub use region::{NoRegion, RegionParams};

/// Which procedure to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Procedure {
    /// The paper's, as published.
    Paper,
    /// With midpoint states, depth mirrors, and ranking and synthesis by the
    /// posterior probability of the hold over both views (and those of any
    /// further look, [`estimate_looks`]).
    Extended,
}

/// Parameters of the estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimateParams {
    /// Which procedure.
    pub procedure: Procedure,
    /// The observed region.
    pub region: RegionParams,
    /// Allowed length mismatch in step 2: 0.15. Sizes are known to a few
    /// percent, the spring model's hanging length matched the simulated
    /// cell's dense cloth to 2-3 % (node heights of a hem-corner hold), and a
    /// hold between nodes shortens the garment by up to half an edge, ~8 %;
    /// beyond that the state is another. (0.35 let through states of clearly
    /// other lengths: 3/20 node holds right instead of 4/20, mean rank of the
    /// truth 8.3 instead of 5.6, on world scenes.)
    pub length_tolerance: Real,
    /// How far inside the convex hull (fraction of the image height) a node
    /// must be to count as concave: 0.02, about two cloth thicknesses of a
    /// fold seen at a metre.
    pub concave_margin: Real,
    /// Radius of the contour-consistency window, fraction of image height.
    pub consistency_radius: Real,
    /// Least intersection-over-union of observed and model silhouettes in
    /// that window: 0.5.
    pub consistency_min_iou: Real,
    /// How many ranked candidates the consistency check may try: 3, as in the
    /// paper (the true state was always within the first three).
    pub consistency_tries: usize,
    /// Parts to hold next, by name (the style's default if empty).
    pub targets: Vec<String>,
    /// Softmax temperature of the posterior over the holds, in units of R
    /// summed over the views: it is the decision's confidence, and the
    /// extended procedure's ranking. 0.25, the maximum-likelihood fit (when
    /// the decisions were still by R, at e6ce66c) of the decisions' rightness on
    /// 118 world scenes at the 1.5 cm mesh, the benchmark's holds in both
    /// materials with other seeds (5001 on; the world hangs the garment the
    /// same way whatever the seed, so these are the benchmark's shapes with
    /// other measured sizes and sensor noise, not a held-out set):
    /// log loss 0.536 there, against 0.573 at 0.15 (the fit on 40 node holds
    /// alone, still their best at 1.5 cm), 0.541 at 0.2 and 0.538 at 0.3. A
    /// temperature per material gained little (0.20 stiff, 0.35 soft: 0.499
    /// and 0.560 against 0.506 and 0.565). `tools/fit_confidence.py` refits it,
    /// now on held-out scenes (the garment laid ruffled, with the further
    /// look): there the spring model with two looks would be best at 0.6.
    pub confidence_temperature: Real,
    /// How much the stereo edge depth error ([`edge_depth`]) counts against
    /// a state in the extended procedure's posterior, in units of R per
    /// metre: 10, so a state whose edges lie 2 cm further from the measured
    /// depth needs 0.2 more summed R. Fitted on the 118 tuning scenes (seeds
    /// 5001 on, the benchmark's shapes again) with the cloth prediction model
    /// at four variants, final right stiff and soft:
    /// 39, 32 without the cue; 39, 32 at 3; 41, 32 at 10; 43, 31 at 25;
    /// 39, 30 at 50. The spring model's shapes are too coarse in depth for it
    /// to help (21, 19 without; 21, 18 at 10; 19, 17 at 25), so 10, where it
    /// costs the spring model least. 0 turns the cue off.
    pub edge_depth_weight: Real,
}

impl Default for EstimateParams {
    fn default() -> Self {
        EstimateParams {
            procedure: Procedure::Extended,
            region: RegionParams::default(),
            length_tolerance: 0.15,
            concave_margin: 0.02,
            consistency_radius: 0.06,
            consistency_min_iou: 0.5,
            consistency_tries: 3,
            targets: Vec::new(),
            confidence_temperature: 0.25,
            edge_depth_weight: 10.0,
        }
    }
}

/// The parts a style is held by next.
pub fn default_targets(style: Style) -> Vec<String> {
    let names: &[&str] = match style {
        Style::Pullover | Style::Tshirt => &["left_shoulder", "right_shoulder"],
        Style::Trousers => &["waist_left", "waist_right"],
        Style::Towel => &["top_left_corner", "top_right_corner"],
    };
    names.iter().map(|s| s.to_string()).collect()
}

/// What kind of point the next point is.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum PointKind {
    /// The observed edge point nearest a graspable target part.
    TargetPart {
        /// The part's name.
        part: String,
        /// Its node.
        node: u32,
    },
    /// The lowest point of the observed region.
    LowestPoint,
}

/// The point to hold next, in one image.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NextPoint {
    /// Pixel `(u, v)`.
    pub pixel: [Real; 2],
    /// What it is.
    #[serde(flatten)]
    pub kind: PointKind,
}

/// The contour-consistency check around the next point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Consistency {
    /// Intersection over union of the silhouettes in the window.
    pub iou: Real,
    /// Whether it passed (or was waived).
    pub consistent: bool,
    /// Whether the check was waived: the extended procedure does not check a
    /// state drawn from a surface at the lowest point.
    pub waived: bool,
}

/// One candidate state in one view.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Candidate {
    /// Index into the prediction set.
    pub index: usize,
    /// The state: the held node (the first node for a hold between nodes).
    pub state: u32,
    /// The hold, exactly.
    pub held: String,
    /// Whether this is the depth mirror.
    pub mirrored: bool,
    /// Why it was dropped, if it was.
    pub dropped: Option<String>,
    /// Model length below the grip over the observed one.
    pub length_ratio: Real,
    /// The adjustment of step 3.
    pub adjustment: Adjustment,
    /// The overlap ratio R (0 to 2), after adjustment.
    pub r: Real,
    /// The extended procedure's stereo cue, left view only: the mean
    /// difference, metres, between the observed depth of the silhouette's
    /// edges and this appearance's ([`edge_depth::edge_depth_error`]).
    pub edge_depth_error_m: Option<Real>,
    /// The next point, if step 5 reached this candidate.
    pub next_point: Option<NextPoint>,
    /// The consistency check, if step 6 reached this candidate.
    pub consistency: Option<Consistency>,
}

/// The result in one view.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ViewEstimate {
    /// The holding point's pixel.
    pub grip_px: [Real; 2],
    /// Pixels in the observed region (0 if none).
    pub region_pixels: usize,
    /// Why no region was found, if so.
    pub no_region: Option<String>,
    /// Candidates ranked ([`rank_candidates`]), those dropped before R
    /// (length, behind the camera) last; one that failed the consistency check keeps its rank
    /// and says why in `dropped`.
    pub candidates: Vec<Candidate>,
    /// Index (into `candidates`) of the one chosen in this view.
    pub chosen: Option<usize>,
}

/// The combined decision.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Decision {
    /// The state, or `None` when there is no decision.
    pub state: Option<u32>,
    /// The hold of the chosen state.
    pub held: Option<String>,
    /// Index into the prediction set.
    pub index: Option<usize>,
    /// Whether the depth mirror fits better.
    pub mirrored: Option<bool>,
    /// 0 to 1.
    pub confidence: Real,
    /// Why.
    pub reason: String,
    /// The next point in the left and right images.
    pub next_point: [Option<NextPoint>; 2],
}

/// Everything the estimate found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StateEstimate {
    /// The procedure run.
    pub procedure: Procedure,
    /// Left and right results.
    pub views: [ViewEstimate; 2],
    /// Left and right results of each further look ([`estimate_looks`]):
    /// candidates scored and ranked, none chosen.
    pub further_looks: Vec<[ViewEstimate; 2]>,
    /// The decision.
    pub decision: Decision,
    /// Seconds per step, summed over every view of every look.
    pub timing_s: BTreeMap<&'static str, Real>,
}

/// Bad input to the estimate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EstimateError {
    /// An image's size disagrees with its camera.
    #[error("the {view} image is {got_w}x{got_h} but the rig's {view} camera is {want_w}x{want_h}")]
    ImageSize {
        /// left or right.
        view: &'static str,
        /// Image width.
        got_w: u32,
        /// Image height.
        got_h: u32,
        /// Camera width.
        want_w: u32,
        /// Camera height.
        want_h: u32,
    },
    /// A mask's size disagrees with its image.
    #[error("the {0} mask's size differs from its image")]
    MaskSize(&'static str),
    /// The grip is in neither image.
    #[error("the first gripper is outside both images (or behind the cameras)")]
    GripNotVisible,
    /// The prediction set is for another garment style.
    #[error("the prediction set is for a {set}, but the garment is a {garment}")]
    StyleMismatch {
        /// The set's style.
        set: Style,
        /// The garment's.
        garment: Style,
    },
    /// Something is wrong with a further look (numbered from 2, the first
    /// look being 1).
    #[error("look {look}: {error}")]
    InLook {
        /// Its number.
        look: usize,
        /// What is wrong.
        error: Box<EstimateError>,
    },
    /// A target part does not exist.
    #[error("the {style} has no part {part:?}")]
    UnknownPart {
        /// The style.
        style: Style,
        /// The name.
        part: String,
    },
}

const VIEWS: [&str; 2] = ["left", "right"];

/// How many of the best-scoring states also have their depth mirror scored.
const MIRRORS_SCORED: usize = 10;

/// Runs Section IV on an observation.
pub fn estimate(
    observation: &Observation,
    set: &PredictionSet,
    model: &GarmentModel,
    params: &EstimateParams,
) -> Result<StateEstimate, EstimateError> {
    estimate_looks(observation, &[], set, model, params)
}

/// Beyond the paper: Section IV on the `first` look and `further` looks at
/// the same hold, each its own stereo pair, rig and gripper pose (the first
/// gripper turned about the vertical, say, or a second rig). The shape
/// hanging from the gripper is the same in each, so in the extended
/// procedure the views of every look are scored alike and their R summed
/// into one posterior; the decision, its next points and the consistency
/// check are the first look's. The paper's procedure reads the first look
/// only.
pub fn estimate_looks(
    first: &Observation,
    further: &[Observation],
    set: &PredictionSet,
    model: &GarmentModel,
    params: &EstimateParams,
) -> Result<StateEstimate, EstimateError> {
    if set.garment.style != model.style {
        return Err(EstimateError::StyleMismatch {
            set: set.garment.style,
            garment: model.style,
        });
    }
    let targets = if params.targets.is_empty() {
        default_targets(model.style)
    } else {
        params.targets.clone()
    };
    let target_nodes = targets
        .iter()
        .map(|name| {
            model
                .part(name)
                .map(|n| (name.clone(), n.index()))
                .ok_or_else(|| EstimateError::UnknownPart {
                    style: model.style,
                    part: name.clone(),
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let further = match params.procedure {
        Procedure::Paper => &[],
        Procedure::Extended => further,
    };
    let first_grip_px = grip_pixels(first)?;
    let further_grip_px = further
        .iter()
        .enumerate()
        .map(|(k, look)| {
            grip_pixels(look).map_err(|e| EstimateError::InLook {
                look: k + 2,
                error: Box::new(e),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    // Each state's triangles over its appearance's points.
    let triangles: Vec<Vec<[usize; 3]>> = set
        .states
        .iter()
        .map(|s| s.drawn_triangles(&model.triangles))
        .collect();
    let mut timing = BTreeMap::new();
    let mut scored = score_look(
        first,
        first_grip_px,
        set,
        &triangles,
        None,
        params,
        &mut timing,
    );
    // A further look scores the depth mirrors of the states that are among
    // the best both there and in the first look (where a state and its
    // mirror look alike, so its direct R tells which mirrors can win). The
    // first look's contenders alone, scored in every look, gave the cloth
    // model 47 and 40 of the benchmark's 59 holds right (stiff, soft)
    // instead of 50 and 39, and the spring model 17 and 17 instead of 17
    // and 20: more mirrors, more shapes to be confused with.
    let contenders: Vec<usize> = scored
        .iter()
        .flat_map(|s| &s.view.candidates)
        .filter(|c| c.mirrored && c.dropped.is_none())
        .map(|c| c.index)
        .collect();
    let mut further_looks: Vec<[ViewEstimate; 2]> = further
        .iter()
        .zip(further_grip_px)
        .map(|(look, grip_px)| {
            score_look(
                look,
                grip_px,
                set,
                &triangles,
                Some(&contenders),
                params,
                &mut timing,
            )
            .map(|s| s.view)
        })
        .collect();
    // The extended procedure ranks each view's candidates by how probably
    // the garment is held within half an edge of their hold, over every
    // view; the paper's, by the view's R alone.
    // The posterior over the holds, from every state scored, before the
    // consistency check drops any: the confidence's, and the extended
    // procedure's ranking.
    let posterior = timed(&mut timing, "ranking", || {
        let posterior = hold_posterior(
            [&scored[0].view, &scored[1].view],
            &further_looks,
            set,
            params,
        );
        let ranking: &[Real] = match params.procedure {
            Procedure::Paper => &[],
            Procedure::Extended => &posterior,
        };
        let views = scored.iter_mut().map(|s| &mut s.view);
        for view in views.chain(further_looks.iter_mut().flatten()) {
            rank_candidates(&mut view.candidates, ranking);
        }
        posterior
    });
    let views = scored.map(|view| {
        choose_in_view(
            view,
            set,
            &triangles,
            model,
            &target_nodes,
            params,
            &mut timing,
        )
    });

    let start = Instant::now();
    let decision = synthesise(&views, &further_looks, &posterior, set, params);
    *timing.entry("synthesis").or_insert(0.0) += start.elapsed().as_secs_f64();
    Ok(StateEstimate {
        procedure: params.procedure,
        views,
        further_looks,
        decision,
        timing_s: timing,
    })
}

/// The holding point's pixel in each view of `look`, after checking that
/// its images (and masks) are of its cameras' size and that at least one
/// view sees the grip.
fn grip_pixels(look: &Observation) -> Result<[Option<Point2>; 2], EstimateError> {
    let cameras = [look.rig.left(), look.rig.right()];
    for (k, camera) in cameras.iter().enumerate() {
        let (w, h) = camera.image_size();
        let image = &look.images[k];
        if (image.width(), image.height()) != (w, h) {
            return Err(EstimateError::ImageSize {
                view: VIEWS[k],
                got_w: image.width(),
                got_h: image.height(),
                want_w: w,
                want_h: h,
            });
        }
        if let Some(mask) = &look.masks[k]
            && (mask.width() as u32, mask.height() as u32) != (w, h)
        {
            return Err(EstimateError::MaskSize(VIEWS[k]));
        }
    }
    let grip_point = Pose::from(look.world_from_grip.translation) * drape_geom::Point3::origin();
    let grip_px = cameras.map(|c| c.project_in_image(&grip_point));
    if grip_px.iter().all(Option::is_none) {
        return Err(EstimateError::GripNotVisible);
    }
    Ok(grip_px)
}

/// Steps 1-4 in both views of one look, and in the extended procedure the
/// stereo depth of the silhouette's edges.
#[allow(clippy::too_many_arguments)]
fn score_look(
    look: &Observation,
    grip_px: [Option<Point2>; 2],
    set: &PredictionSet,
    triangles: &[Vec<[usize; 3]>],
    mirror_contenders: Option<&[usize]>,
    params: &EstimateParams,
    timing: &mut BTreeMap<&'static str, Real>,
) -> [ScoredView; 2] {
    let cameras = [look.rig.left(), look.rig.right()];
    // Step 1 in both views.
    let regions = [0, 1].map(|k| {
        let grip = grip_px[k].ok_or(NoRegion::GripOutside)?;
        timed(timing, "observed_region", || {
            region::view_region(
                &look.images[k],
                look.masks[k].as_ref(),
                grip,
                &params.region,
            )
        })
    });
    let grip_point = Pose::from(look.world_from_grip.translation) * drape_geom::Point3::origin();
    let seen_lengths = match params.procedure {
        Procedure::Paper => [None, None],
        Procedure::Extended => seen_lengths(&cameras, &grip_point, grip_px, &regions),
    };
    let mut regions = regions.map(Some);
    let mut scored = [0, 1].map(|k| {
        score_view(
            cameras[k],
            &look.images[k],
            regions[k].take().expect("each view's region is taken once"),
            grip_px[k],
            seen_lengths[k],
            set,
            triangles,
            &look.world_from_grip,
            mirror_contenders,
            params,
            timing,
        )
    });
    // Beyond the paper: how far each state's edges lie from the depth the
    // stereo pair measures for the silhouette's.
    if params.procedure == Procedure::Extended {
        timed(timing, "edge_depth", || {
            score_edge_depth(&mut scored, &look.rig, &grip_point, triangles)
        });
    }
    scored
}

/// Beyond the paper: how long each view sees the garment below the grip,
/// in pixels, as the *other* view of the look saw it (its observed length
/// scaled by the two cameras' pixels per metre at the grip's depth). A part
/// seen edge-on can be thinner than a pixel in one view and plain in the
/// other, so a view's own region can be shorter than the garment hangs, and
/// by more than step 2's tolerance (a sleeve's edge-on tip, 15 % of the
/// length, on a world scene). With it, whether that view's region was cut
/// by its image's bottom edge (then its length is only a lower bound). The
/// scaling takes both images' columns to be upright, as steps 2 and 3 do.
fn seen_lengths(
    cameras: &[&Camera; 2],
    grip_point: &drape_geom::Point3,
    grip_px: [Option<Point2>; 2],
    regions: &[Result<Mask, NoRegion>; 2],
) -> [Option<(Real, bool)>; 2] {
    let scale = |camera: &Camera| {
        let depth = (camera.camera_from_world() * grip_point).z;
        camera.intrinsics().fy / depth
    };
    let length = |k: usize| {
        let (grip, region) = (grip_px[k]?, regions[k].as_ref().ok()?);
        let (_, _, _, low) = region::bounding_box(region)?;
        let truncated = low + 1 >= region.height();
        Some((
            (low as Real - grip.y).max(1.0) / scale(cameras[k]),
            truncated,
        ))
    };
    [0, 1].map(|k| {
        let (metres, truncated) = length(1 - k)?;
        Some((metres * scale(cameras[k]), truncated))
    })
}

fn timed<T>(
    timing: &mut BTreeMap<&'static str, Real>,
    step: &'static str,
    f: impl FnOnce() -> T,
) -> T {
    let start = Instant::now();
    let out = f();
    *timing.entry(step).or_insert(0.0) += start.elapsed().as_secs_f64();
    out
}

/// Each candidate of the left view scored so far gets its
/// [`Candidate::edge_depth_error_m`], when both views found a region.
fn score_edge_depth(
    scored: &mut [ScoredView; 2],
    rig: &StereoRig,
    grip_point: &drape_geom::Point3,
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
        if let Some(appearance) = view.adjusted.get(&(c.index, c.mirrored)) {
            c.edge_depth_error_m =
                edge_depth::edge_depth_error(&observed, appearance, &triangles[c.index]);
        }
    }
}

/// Which states (index, mirrored) the procedure considers.
fn hypotheses(set: &PredictionSet, procedure: Procedure) -> Vec<(usize, bool)> {
    set.states
        .iter()
        .enumerate()
        .filter(|(_, s)| procedure == Procedure::Extended || matches!(s.held, HoldSpec::Node(_)))
        .flat_map(|(i, _)| match procedure {
            Procedure::Paper => vec![(i, false)],
            Procedure::Extended => vec![(i, false), (i, true)],
        })
        .collect()
}

fn state_number(held: &HoldSpec) -> u32 {
    match held {
        HoldSpec::Node(n) | HoldSpec::Mid(n, _) => n.0,
        HoldSpec::Uv(_) => 0,
    }
}

/// One view after steps 1-4: its candidates, the adjusted appearance of
/// each not dropped, and what steps 5-6 need of the observation.
struct ScoredView {
    view: ViewEstimate,
    adjusted: BTreeMap<(usize, bool), Appearance>,
    /// The observed region and its boundary pixels; none without a region.
    observed: Option<(Mask, Vec<(usize, usize)>)>,
    counter: CoverageCounter,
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
            .then(a.mirrored.cmp(&b.mirrored))
    });
}

/// Steps 2-4 in one view, given its observed region (step 1): every
/// hypothesis's appearance selected by length (against the longer of the
/// region's length and `seen_length`, the other view's, when given),
/// adjusted and scored by R (unranked). The
/// depth mirrors scored are those of the view's [`MIRRORS_SCORED`] best
/// direct states, of `mirror_contenders` only when given.
#[allow(clippy::too_many_arguments)]
fn score_view(
    camera: &Camera,
    image: &RgbImage,
    region: Result<Mask, NoRegion>,
    grip_px: Option<Point2>,
    seen_length: Option<(Real, bool)>,
    set: &PredictionSet,
    triangles: &[Vec<[usize; 3]>],
    world_from_grip: &Pose,
    mirror_contenders: Option<&[usize]>,
    params: &EstimateParams,
    timing: &mut BTreeMap<&'static str, Real>,
) -> ScoredView {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let mut counter = CoverageCounter::new(w, h);
    let empty = |grip: Option<Point2>, why: String, counter| ScoredView {
        view: ViewEstimate {
            grip_px: grip.map_or([Real::NAN; 2], |p| [p.x, p.y]),
            region_pixels: 0,
            no_region: Some(why),
            candidates: Vec::new(),
            chosen: None,
        },
        adjusted: BTreeMap::new(),
        observed: None,
        counter,
    };
    let Some(grip) = grip_px else {
        return empty(None, NoRegion::GripOutside.to_string(), counter);
    };
    let observed = match region {
        Ok(m) => m,
        Err(why) => return empty(Some(grip), why.to_string(), counter),
    };
    let observed_bits = PackedMask::new(&observed);
    let observed_pixels = observed_bits.total();
    let Some((obs_left, _, obs_right, obs_low)) = region::bounding_box(&observed) else {
        return empty(Some(grip), "empty region".into(), counter);
    };
    // The longer of this view's length and the other view's, and whether
    // the region it comes from was cut by its image's bottom.
    let own = ((obs_low as Real - grip.y).max(1.0), obs_low + 1 >= h);
    let (observed_length, truncated) = match seen_length {
        Some(seen) if seen.0 > own.0 => seen,
        _ => own,
    };

    // Step 2, for the direct states; a depth mirror is projected only
    // when it is scored (below).
    let project = |timing: &mut BTreeMap<&'static str, Real>, index: usize, mirrored: bool| {
        timed(timing, "model_appearance", || {
            appearance::project_state(camera, &set.states[index], world_from_grip, mirrored)
        })
    };
    let (direct, mirrors): (Vec<_>, Vec<_>) = hypotheses(set, params.procedure)
        .into_iter()
        .partition(|(_, mirrored)| !mirrored);
    let direct: Vec<(usize, Option<Appearance>)> = direct
        .into_iter()
        .map(|(index, _)| (index, project(timing, index, false)))
        .collect();

    // Steps 2-4: select, adjust, overlap ratio.
    let blank = |index: usize, mirrored: bool| Candidate {
        index,
        state: state_number(&set.states[index].held),
        held: set.states[index].held.to_string(),
        mirrored,
        dropped: None,
        length_ratio: Real::NAN,
        adjustment: Adjustment::NONE,
        r: 0.0,
        edge_depth_error_m: None,
        next_point: None,
        consistency: None,
    };
    let mut score = |timing: &mut BTreeMap<&'static str, Real>,
                     index: usize,
                     mirrored: bool,
                     appearance: Option<Appearance>| {
        let mut candidate = blank(index, mirrored);
        let Some(appearance) = appearance else {
            candidate.dropped = Some("a node is behind the camera".into());
            return (candidate, None);
        };
        let (ratio, keep) = timed(timing, "selection", || {
            select_by_length(
                &appearance,
                grip,
                observed_length,
                params.length_tolerance,
                truncated,
            )
        });
        candidate.length_ratio = ratio;
        if !keep {
            candidate.dropped = Some(format!("vertical length {ratio:.2} times the observed"));
            return (candidate, None);
        }
        let adjusted = timed(timing, "adjustment", || {
            let adjustment = adjust_appearance(
                &appearance,
                grip,
                observed_length,
                truncated,
                // Pixel edges, not centres: the region's outermost pixels
                // reach half a pixel further than their centres.
                obs_left as Real - 0.5,
                obs_right as Real + 0.5,
            );
            candidate.adjustment = adjustment;
            appearance.adjusted(&adjustment, grip.x)
        });
        candidate.r = timed(timing, "overlap_ratio", || {
            overlap_ratio(&mut counter, &adjusted, &triangles[index], &observed_bits)
        });
        (candidate, Some(adjusted))
    };
    // A depth mirror looks almost the same as its state (exactly so under
    // weak perspective), so it is scored only for the states whose direct
    // appearance ranks among the best: elsewhere it cannot win.
    let mut candidates: Vec<(Candidate, Option<Appearance>)> = direct
        .into_iter()
        .map(|(index, a)| score(timing, index, false, a))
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
        .filter(|i| mirror_contenders.is_none_or(|given| given.contains(i)))
        .collect();
    for (index, _) in mirrors {
        if contenders.contains(&index) {
            let appearance = project(timing, index, true);
            candidates.push(score(timing, index, true, appearance));
        } else {
            let mut candidate = blank(index, true);
            candidate.dropped = Some(format!(
                "depth mirror not scored: its state is not among the best {MIRRORS_SCORED} by R"
            ));
            candidates.push((candidate, None));
        }
    }
    let adjusted = candidates
        .iter_mut()
        .filter_map(|(c, a)| Some(((c.index, c.mirrored), a.take()?)))
        .collect();
    let candidates = candidates.into_iter().map(|(c, _)| c).collect();
    let boundary = region::boundary_pixels(&observed);
    ScoredView {
        view: ViewEstimate {
            grip_px: [grip.x, grip.y],
            region_pixels: observed_pixels,
            no_region: None,
            candidates,
            chosen: None,
        },
        adjusted,
        observed: Some((observed, boundary)),
        counter,
    }
}

/// Steps 5-6 in one view: the next point and the contour-consistency check,
/// down the ranking, until a candidate passes or
/// [`EstimateParams::consistency_tries`] holds have been tried.
fn choose_in_view(
    scored: ScoredView,
    set: &PredictionSet,
    triangles: &[Vec<[usize; 3]>],
    model: &GarmentModel,
    targets: &[(String, usize)],
    params: &EstimateParams,
    timing: &mut BTreeMap<&'static str, Real>,
) -> ViewEstimate {
    let ScoredView {
        mut view,
        adjusted,
        observed,
        mut counter,
    } = scored;
    let Some((observed, boundary)) = observed else {
        return view;
    };
    let h = observed.height() as Real;
    timed(timing, "next_point_and_consistency", || {
        // The holds tried so far: a hold's depth mirror and its other shapes
        // are the same try.
        let mut tried: Vec<&HoldSpec> = Vec::new();
        for (k, candidate) in view.candidates.iter_mut().enumerate() {
            let Some(adjusted) = adjusted.get(&(candidate.index, candidate.mirrored)) else {
                break;
            };
            let hold = &set.states[candidate.index].held;
            if !tried.contains(&hold) {
                if tried.len() >= params.consistency_tries {
                    break;
                }
                tried.push(hold);
            }
            // A part the first gripper already holds is not the next one.
            let held = hold.weights(model).unwrap_or_default();
            let free: Vec<(String, usize)> = targets
                .iter()
                .filter(|(_, node)| !held.iter().any(|&(i, _)| i == *node))
                .cloned()
                .collect();
            let point = next_point(
                adjusted,
                &observed,
                &boundary,
                &free,
                &triangles[candidate.index],
                params.concave_margin * h,
            );
            let silhouette = counter.mask(adjusted, &triangles[candidate.index]);
            let mut consistency = contour_consistency(
                &observed,
                &silhouette,
                &point,
                params.consistency_radius * h,
                params.consistency_min_iou,
            );
            if !consistency.consistent
                && params.procedure == Procedure::Extended
                && point.kind == PointKind::LowestPoint
                && set.states[candidate.index].surface.is_some()
            {
                // The lowest point is the observation's own, and where a
                // hanging cloth's shapes differ most: a state drawn from its
                // surface (the cloth model) failed the check there more
                // often when right than when wrong. Without this exemption
                // the cloth model's soft final states were right for 26 of
                // 59 tuning scenes, 32 with it; the spring model's nodes
                // keep the check (17 and 15 without it, 18 and 16 with).
                consistency.consistent = true;
                consistency.waived = true;
            }
            candidate.next_point = Some(point);
            candidate.consistency = Some(consistency);
            if consistency.consistent {
                view.chosen = Some(k);
                break;
            }
            candidate.dropped = Some(format!(
                "contour inconsistent near the next point (IoU {:.2})",
                consistency.iou
            ));
        }
    });
    view
}

/// Step 2 (i): the model's length below the grip over the observed one, and
/// whether it is within tolerance.
///
/// When the region reaches the image's bottom edge (`truncated`), the
/// observed length is only a lower bound, and only a shorter model is dropped.
pub fn select_by_length(
    appearance: &Appearance,
    grip: Point2,
    observed_length: Real,
    tolerance: Real,
    truncated: bool,
) -> (Real, bool) {
    let (low, _, _) = appearance.extent();
    let ratio = (low - grip.y).max(1.0) / observed_length;
    let short_enough = truncated || ratio <= 1.0 + tolerance;
    (ratio, short_enough && ratio >= 1.0 / (1.0 + tolerance))
}

/// Step 3 (ii a, b): move a longer model up by the difference, then match the
/// observed width left and right of the holding column.
///
/// A `truncated` observation (cut by the image's bottom edge) gives no
/// length to translate to.
pub fn adjust_appearance(
    appearance: &Appearance,
    grip: Point2,
    observed_length: Real,
    truncated: bool,
    observed_left: Real,
    observed_right: Real,
) -> Adjustment {
    let (low, left, right) = appearance.extent();
    let model_length = low - grip.y;
    let shift_px = if model_length > observed_length && !truncated {
        observed_length - model_length
    } else {
        0.0
    };
    let ratio = |observed: Real, model: Real| {
        if model > 1.0 {
            (observed.max(0.5) / model).clamp(0.2, 5.0)
        } else {
            1.0
        }
    };
    Adjustment {
        shift_px,
        width_ratio_left: ratio(grip.x - observed_left, grip.x - left),
        width_ratio_right: ratio(observed_right - grip.x, right - grip.x),
    }
}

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

/// Step 5 (iv): the observed edge point nearest a graspable target part,
/// else the lowest observed point. `targets` are the parts not already held;
/// `triangles` are the appearance's.
pub fn next_point(
    adjusted: &Appearance,
    observed: &Mask,
    boundary: &[(usize, usize)],
    targets: &[(String, usize)],
    triangles: &[[usize; 3]],
    concave_margin_px: Real,
) -> NextPoint {
    let graspable = targets
        .iter()
        .filter(|(_, node)| {
            !adjusted.concave(*node, concave_margin_px) && !adjusted.overlapped(*node, triangles)
        })
        .min_by(|a, b| {
            adjusted.nodes_px[a.1]
                .y
                .total_cmp(&adjusted.nodes_px[b.1].y)
        });
    if let Some((part, node)) = graspable {
        let p = adjusted.nodes_px[*node];
        if let Some(&(u, v)) = boundary.iter().min_by(|a, b| {
            let da = (a.0 as Real - p.x).powi(2) + (a.1 as Real - p.y).powi(2);
            let db = (b.0 as Real - p.x).powi(2) + (b.1 as Real - p.y).powi(2);
            da.total_cmp(&db)
        }) {
            return NextPoint {
                pixel: [u as Real, v as Real],
                kind: PointKind::TargetPart {
                    part: part.clone(),
                    node: *node as u32 + 1,
                },
            };
        }
    }
    NextPoint {
        pixel: lowest_point(observed),
        kind: PointKind::LowestPoint,
    }
}

/// The middle of the lowest row of a mask.
pub fn lowest_point(mask: &Mask) -> [Real; 2] {
    for v in (0..mask.height()).rev() {
        let row: Vec<usize> = (0..mask.width()).filter(|&u| mask.get(u, v)).collect();
        if !row.is_empty() {
            return [row[row.len() / 2] as Real, v as Real];
        }
    }
    [Real::NAN, Real::NAN]
}

/// Step 6: intersection over union of the observed and model silhouettes in
/// a disc of `radius_px` around the next point.
pub fn contour_consistency(
    observed: &Mask,
    model: &Mask,
    point: &NextPoint,
    radius_px: Real,
    min_iou: Real,
) -> Consistency {
    let [pu, pv] = point.pixel;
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

/// Step 7: one decision from the two views, with `posterior` the
/// [`hold_posterior`] of their states (and those of the `further_looks`)
/// before the consistency check.
pub fn synthesise(
    views: &[ViewEstimate; 2],
    further_looks: &[[ViewEstimate; 2]],
    posterior: &[Real],
    set: &PredictionSet,
    params: &EstimateParams,
) -> Decision {
    let chosen: Vec<Option<&Candidate>> = views
        .iter()
        .map(|v| v.chosen.map(|k| &v.candidates[k]))
        .collect();
    // The states' summed R over every view, for the better depth mirror and
    // to break ties of the posterior.
    let by_state = summed_r([&views[0], &views[1]], further_looks, params);
    let confidence_of = |index: usize| posterior.get(index).copied().unwrap_or(0.0);
    // The next point of the decided state, from the decided depth mirror
    // where that view reached it.
    let next = |index: usize, mirrored: bool| -> [Option<NextPoint>; 2] {
        [0, 1].map(|k| {
            let reached = |c: &&Candidate| c.index == index && c.next_point.is_some();
            let candidates = &views[k].candidates;
            candidates
                .iter()
                .filter(reached)
                .find(|c| c.mirrored == mirrored)
                .or_else(|| candidates.iter().find(reached))
                .and_then(|c| c.next_point.clone())
        })
    };
    let decide = |index: usize, mirrored: bool, reason: String| {
        let held = &set.states[index].held;
        Decision {
            state: Some(state_number(held)),
            held: Some(held.to_string()),
            index: Some(index),
            mirrored: Some(mirrored),
            confidence: confidence_of(index),
            reason,
            next_point: next(index, mirrored),
        }
    };
    let none = |reason: String| Decision {
        state: None,
        held: None,
        index: None,
        mirrored: None,
        confidence: 0.0,
        reason,
        next_point: [None, None],
    };
    // Of two views' choices, the one more probably within half an edge of
    // the hold, then of better summed R over both views.
    let better = |a: &'_ Candidate, b: &'_ Candidate| -> (usize, bool) {
        let score = |c: &Candidate| {
            (
                confidence_of(c.index),
                by_state.get(&c.index).map_or(c.r, |s| s.0),
            )
        };
        let best = if score(a) >= score(b) { a } else { b };
        let mirrored = by_state.get(&best.index).map_or(best.mirrored, |s| s.1);
        (best.index, mirrored)
    };
    match (chosen[0], chosen[1]) {
        // The same hold, though perhaps not the same of its shapes.
        (Some(a), Some(b)) if a.held == b.held => {
            let (index, mirrored) = better(a, b);
            decide(index, mirrored, "left and right views agree".into())
        }
        (Some(only), None) | (None, Some(only)) => decide(
            only.index,
            only.mirrored,
            "only one view found a consistent state".into(),
        ),
        (None, None) => none(
            views
                .iter()
                .zip(VIEWS)
                .map(|(v, name)| {
                    format!(
                        "{name}: {}",
                        v.no_region
                            .clone()
                            .unwrap_or_else(|| "no consistent state".into())
                    )
                })
                .collect::<Vec<_>>()
                .join("; "),
        ),
        (Some(a), Some(b)) => match params.procedure {
            Procedure::Paper => none(format!("left view chose {}, right view {}", a.held, b.held)),
            Procedure::Extended => {
                let (index, mirrored) = better(a, b);
                decide(
                    index,
                    mirrored,
                    format!(
                        "views disagreed ({} vs {}); the likelier hold over every view",
                        a.held, b.held
                    ),
                )
            }
        },
    }
}

/// The best summed R over the views of each state kept (not dropped) in
/// every view of the first look that kept any, less `edge_depth_weight`
/// times its edge depth error, and which depth mirror gave it. A further
/// look's view adds the same for the states it kept, and nothing for those
/// it dropped: a look that rules a state out (by its length, say) counts
/// against the state rather than taking it out of every look.
fn summed_r(
    views: [&ViewEstimate; 2],
    further_looks: &[[ViewEstimate; 2]],
    params: &EstimateParams,
) -> BTreeMap<usize, (Real, bool)> {
    let score =
        |c: &Candidate| c.r - params.edge_depth_weight * c.edge_depth_error_m.unwrap_or(0.0);
    let mut summed: BTreeMap<(usize, bool), (Real, usize)> = BTreeMap::new();
    for view in views {
        for c in view.candidates.iter().filter(|c| c.dropped.is_none()) {
            let entry = summed.entry((c.index, c.mirrored)).or_insert((0.0, 0));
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
            if let Some(entry) = summed.get_mut(&(c.index, c.mirrored)) {
                entry.0 += score(c);
            }
        }
    }
    let mut by_state: BTreeMap<usize, (Real, bool)> = BTreeMap::new();
    for (&(index, mirrored), &(r, _)) in &summed {
        let best = by_state.entry(index).or_insert((Real::MIN, mirrored));
        // The depth mirror (after the direct state in this order) must be
        // better by more than rounding: a flat state's two mirrors score
        // the same.
        if r > best.0 + 1e-9 {
            *best = (r, mirrored);
        }
    }
    by_state
}

/// For each state of the set, the probability that the garment is held
/// within half an edge of its hold (where deciding it is right): the softmax
/// weights, at the confidence's temperature, of the summed R of the states
/// not dropped, less their edge depth penalty (see `summed_r`), are a
/// posterior over where the garment is held, summed over the states held
/// within half an edge. All 0 when no state is left.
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
        .map(|(&index, &(r, _))| (&set.states[index].held, ((r - top) / temperature).exp()))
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
