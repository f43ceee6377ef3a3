//! Paper Section VI: verification. The model that predicted the garment's
//! state also predicts what an action does to it; after the action, the
//! cameras see whether it did.
//!
//! An [`Expectation`] is the model garment as the estimate believes it hangs
//! after the action, in the world:
//!
//! - [`Expectation::two_holds`]: the estimated state, placed at the first
//!   gripper, also held at the grasped part by the second gripper where that
//!   gripper now is (its goal pose). The spring model is solved anew for the
//!   two holds ([`drape_physics::spring_model::hang_between`]). This is the
//!   paper's check, and it comes while the first gripper still holds: a
//!   wrong grasp is undone by opening the second gripper.
//! - [`Expectation::one_hold`]: a predicted state hanging from one gripper,
//!   as after the first gripper let go; its appearance is the prediction
//!   set's own.
//!
//! [`verify`] projects the expectation into both cameras and compares it with
//! the garment region observed under the holding gripper (Section IV's step
//! 1), per view: the overlap ratio `R = overlap/predicted + overlap/observed`
//! (0 to 2, as the estimate scores states) and the mean distance between the
//! two outlines, in pixels, and how far the garment hangs below the
//! grippers against the expectation. The [`Verdict`] confirms the
//! expectation when every view that sees the garment agrees well, rejects
//! it when one disagrees clearly, and is unsure in between
//! ([`VerifyParams`], with what its thresholds catch in the cell).
//!
//! Nothing here reads the simulated cell: an [`Observation`] is what a
//! real robot gives.
//!
//! # Use
//!
//! A look that shows the garment as expected confirms the expectation; the
//! same look against the state held at the neck is not confirmed (here the
//! look is painted from the spring model's own shape, as the tests paint
//! it). Hanging from one gripper, a wrong state's shape can be alike enough
//! to pass (this look confirms the state held at the left shoulder too): the
//! two-hold check after a grasp is the paper's.
//!
//! ```
//! use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Style};
//! use drape_physics::spring_model::HangParams;
//! use drape_predict::{Mirror, predict_state};
//! use drape_robot::Observation;
//! use drape_testkit::{first_grip, painted_pair, rig};
//! use drape_verify::{Decision, Expectation, VerifyParams, verify};
//!
//! let model = GarmentModel::build(&GarmentSpec::with_defaults(Style::Pullover)).unwrap();
//! let state_at = |part: &str| {
//!     let node = model.part(part).unwrap();
//!     predict_state(&model, HoldSpec::Node(node), &HangParams::default()).unwrap()
//! };
//! let held = Expectation::one_hold(
//!     &model,
//!     &state_at("left_hem_corner"),
//!     Mirror::AsSimulated,
//!     &first_grip(),
//! );
//! // What the cameras see: the garment hanging as expected.
//! let images = painted_pair(&rig(), |camera| held.silhouette(camera).unwrap());
//! let look = Observation::new(images, rig(), first_grip()).unwrap();
//! let params = VerifyParams::default();
//! assert_eq!(verify(&look, &held, &params).unwrap().decision, Decision::Confirmed);
//! let neck = Expectation::one_hold(&model, &state_at("neck"), Mirror::AsSimulated, &first_grip());
//! assert_ne!(verify(&look, &neck, &params).unwrap().decision, Decision::Confirmed);
//! ```

pub mod held;

pub use held::{HeldJudgement, HeldScore, SpreadJudgement, SpreadScore, what_is_held, what_spread};

use drape_camera::Camera;
use drape_estimate::region::{boundary_pixels, view_region};
use drape_estimate::{Observation, RegionParams};
use drape_garment::GarmentModel;
use drape_geom::{Point3, Pose, Real};
use drape_imaging::{Mask, rasterize};
use drape_physics::spring_model::{HangParams, Hold, SolveDiagnostics, hang_between};
use drape_predict::{Mirror, PredictedState};
use image::{GrayImage, Luma};
use serde::Serialize;

const VIEWS: [&str; 2] = ["left", "right"];

/// What the model predicts the garment looks like after an action: points
/// in the world and the triangles over them.
#[derive(Clone, Debug, PartialEq)]
pub struct Expectation {
    /// What was expected, in words ("held at node:10 and left_shoulder").
    pub what: String,
    /// The drawn points, world frame, metres.
    pub points_in_world: Vec<Point3>,
    /// Triangles over `points_in_world`.
    pub triangles: Vec<[usize; 3]>,
    /// Where the garment is held, world frame: the observed region is grown
    /// under the first of these that gives one.
    pub held_at: Vec<Point3>,
    /// The two-hold solve's diagnostics, when there was one.
    pub solve: Option<SolveDiagnostics>,
}

/// Why there is nothing to verify against.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VerifyError {
    /// The state's hold or the grasped node is not the model's.
    #[error("cannot hold the model there: {0}")]
    BadHold(String),
}

impl Expectation {
    /// `state` (as simulated or its depth mirror, `mirror`) placed at the first gripper
    /// `world_from_first`, then held also at node `second` (0-based) by a
    /// gripper at `second_at`: the spring model solved for both holds.
    pub fn two_holds(
        model: &GarmentModel,
        state: &PredictedState,
        mirror: Mirror,
        world_from_first: &Pose,
        second: usize,
        second_at: &Point3,
        params: &HangParams,
    ) -> Result<Expectation, VerifyError> {
        let first = Hold {
            weights: state.held.weights(model).map_err(VerifyError::BadHold)?,
        };
        let start = state.place(world_from_first, mirror);
        let (nodes, solve) = hang_between(
            model,
            &start,
            &first,
            &Hold::node(second),
            *second_at,
            params,
        )
        .map_err(|e| VerifyError::BadHold(e.to_string()))?;
        Ok(Expectation {
            what: format!("held at {} and at node {}", state.held, second + 1),
            points_in_world: nodes,
            triangles: model.triangles.clone(),
            held_at: vec![
                Point3::from(world_from_first.translation.vector),
                *second_at,
            ],
            solve: Some(solve),
        })
    }

    /// `state` (as simulated or its depth mirror, `mirror`) hanging from a gripper at
    /// `world_from_grip`, drawn as the prediction set draws it.
    pub fn one_hold(
        model: &GarmentModel,
        state: &PredictedState,
        mirror: Mirror,
        world_from_grip: &Pose,
    ) -> Expectation {
        Expectation {
            what: format!("held at {}", state.held),
            points_in_world: state.place_drawn(world_from_grip, mirror),
            triangles: state.drawn_triangles(&model.triangles),
            held_at: vec![Point3::from(world_from_grip.translation.vector)],
            solve: None,
        }
    }

    /// Its silhouette in `camera`; `None` when a point is behind it.
    pub fn silhouette(&self, camera: &Camera) -> Option<Mask> {
        let camera_from_world = camera.camera_from_world();
        let mut pixels = Vec::with_capacity(self.points_in_world.len());
        let mut depth = Vec::with_capacity(self.points_in_world.len());
        for p in &self.points_in_world {
            let q = camera_from_world * p;
            pixels.push(camera.project_from_camera_frame(&q)?);
            depth.push(q.z);
        }
        let (w, h) = camera.image_size();
        Some(rasterize(w as usize, h as usize, &pixels, &depth, &self.triangles).mask)
    }
}

/// The thresholds of the verdict.
///
/// Measured in the cell (`cargo run --release -p drape-bench --example
/// verify_calibration`): the pullover held at 8 first holds (hem corners,
/// hem middle, their midpoints, a waist corner, a sleeve and the trunk's
/// middle) in both materials, its true left shoulder taken at its true
/// frame and carried to the goal. The true state's expectation scored R
/// 0.76 to 1.72 there (median 1.29); the 876 expectations of the states not
/// within half an edge of the truth scored mostly lower, but a tenth to a
/// half of them, depending on the hold, above the true one. So the spring
/// model's two-hold shapes tell a right state from a wrong one only
/// roughly: rejecting below R 0.9 rejected 1 of the 16 right states and
/// caught 353 of the 876 wrong ones (40 %); below 1.0, 2 and 51 %; below
/// 1.3, 8 and 84 %. The observed garment hung up to 1.94 times less far
/// below the grippers than the true state's expectation (the hem corners,
/// where the cloth wraps round the first gripper when its shoulder is drawn
/// aside), so the height criterion is kept for gross mismatches only.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VerifyParams {
    /// The observed region's extraction (the estimate's step 1).
    #[serde(skip)]
    pub region: RegionParams,
    /// Every view seeing the garment at R at least this confirms: 1.3.
    pub confirm_overlap: Real,
    /// A view at R below this rejects: 0.9.
    pub reject_overlap: Real,
    /// A view whose observed garment hangs further below the grippers, or
    /// less far, than the expectation by more than this fraction rejects:
    /// 1.5 (2.5 times).
    pub height_tolerance: Real,
    /// What is held ([`held::what_is_held`]): the target must beat every
    /// rival's R by this much to be confirmed, and a rival beating it by
    /// this much rejects it.
    pub held_margin: Real,
}

impl Default for VerifyParams {
    fn default() -> Self {
        VerifyParams {
            region: RegionParams::default(),
            confirm_overlap: 1.3,
            reject_overlap: 0.9,
            height_tolerance: 1.5,
            held_margin: 0.05,
        }
    }
}

/// How well one view agrees with the expectation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ViewAgreement {
    /// `overlap/predicted + overlap/observed`, 0 to 2.
    pub overlap_ratio: Real,
    /// Mean distance from each outline's pixels to the other outline,
    /// pixels, both ways averaged.
    pub contour_distance_px: Real,
    /// The expectation's height in the image (its rows, top to bottom) over
    /// the observed region's: how far the garment hangs below the grippers.
    /// The spring model's hanging length is close to the cloth's (within
    /// 2–3 % for one hold), far closer than its width.
    pub height_ratio: Real,
    /// Pixels the expectation covers.
    pub predicted_pixels: usize,
    /// Pixels of the observed region.
    pub observed_pixels: usize,
}

/// The decision of a verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Decision {
    /// The observation is what the model expected.
    Confirmed,
    /// It is not: the state acted on was wrong, or the action went astray.
    Rejected,
    /// Neither clearly.
    Unsure,
}

/// Section VI's verdict on one expectation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    /// What was expected.
    pub expected: String,
    /// Per view (left, right), `None` where the view had no region or the
    /// expectation is behind its camera.
    pub views: [Option<ViewAgreement>; 2],
    /// The decision.
    pub decision: Decision,
    /// Why, in words.
    pub reason: String,
    /// For a rejected verdict, what the look shows instead when one of the
    /// other expectations tried agrees with it ([`what_instead`]).
    pub instead: Option<String>,
}

/// Compares `expected` with the garment in `look`, whose region is grown
/// under `look`'s gripper in each view.
pub fn verify(
    look: &Observation,
    expected: &Expectation,
    params: &VerifyParams,
) -> Result<Verdict, VerifyError> {
    let cameras = [look.rig().left(), look.rig().right()];
    // The look's gripper first, then the expectation's holds: with two
    // grippers holding, the cloth below one of them may run sideways.
    let mut seeds = vec![Point3::from(look.world_from_grip().translation.vector)];
    seeds.extend(expected.held_at.iter().copied());
    let mut views = [None, None];
    let mut missing = Vec::new();
    for k in 0..2 {
        let camera = cameras[k];
        let image = &look.images()[k];
        let observed = observed_region(camera, image, look.masks()[k].as_ref(), &seeds, params);
        let predicted = expected
            .silhouette(camera)
            .ok_or("the expectation is behind the camera".to_string());
        match (observed, predicted) {
            (Ok(observed), Ok(predicted)) => views[k] = Some(agreement(&predicted, &observed)),
            (Err(why), _) | (_, Err(why)) => missing.push(format!("{}: {why}", VIEWS[k])),
        }
    }
    let (decision, reason) = decide(&views, &missing, params);
    Ok(Verdict {
        expected: expected.what.clone(),
        views,
        decision,
        reason,
        instead: None,
    })
}

/// Of `alternatives` (what else the look might show: the estimate's other
/// states, held where the gripper now holds), the one `look` confirms
/// with the highest overlap ratio in its worse view, named with that ratio;
/// `None` when none is confirmed. A rejected verdict's
/// [`Verdict::instead`].
pub fn what_instead(
    look: &Observation,
    alternatives: &[Expectation],
    params: &VerifyParams,
) -> Option<String> {
    let worse_view = |v: &Verdict| {
        (v.views.iter().flatten())
            .map(|a| a.overlap_ratio)
            .fold(Real::INFINITY, Real::min)
    };
    alternatives
        .iter()
        .filter_map(|expected| verify(look, expected, params).ok())
        .filter(|v| v.decision == Decision::Confirmed)
        .map(|v| (worse_view(&v), v.expected))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(r, what)| format!("{what} (R {r:.2})"))
}

/// The garment region in one view, grown under the first of `seeds` that
/// the camera sees and that gives one; the last reason otherwise.
fn observed_region(
    camera: &Camera,
    image: &image::RgbImage,
    mask: Option<&Mask>,
    seeds: &[Point3],
    params: &VerifyParams,
) -> Result<Mask, String> {
    let mut why = "no holding point is inside the image".to_string();
    for seed in seeds {
        let Some(px) = camera.project_in_image(seed) else {
            continue;
        };
        match view_region(image, mask, px, &params.region) {
            Ok(region) => return Ok(region),
            Err(e) => why = e.to_string(),
        }
    }
    Err(why)
}

fn decide(
    views: &[Option<ViewAgreement>; 2],
    missing: &[String],
    params: &VerifyParams,
) -> (Decision, String) {
    let seen: Vec<(usize, &ViewAgreement)> = views
        .iter()
        .enumerate()
        .filter_map(|(k, v)| v.as_ref().map(|v| (k, v)))
        .collect();
    let Some(&(worst, agreement)) = seen
        .iter()
        .min_by(|a, b| a.1.overlap_ratio.total_cmp(&b.1.overlap_ratio))
    else {
        return (
            Decision::Unsure,
            format!("no view to compare in ({})", missing.join("; ")),
        );
    };
    let r = agreement.overlap_ratio;
    let what = format!(
        "R {r:.2} in the {} view (confirm at {:.2}, reject below {:.2})",
        VIEWS[worst], params.confirm_overlap, params.reject_overlap
    );
    let limit = 1.0 + params.height_tolerance;
    let off_height = seen
        .iter()
        .find(|(_, v)| !(v.height_ratio <= limit && v.height_ratio * limit >= 1.0));
    if let Some((k, v)) = off_height {
        let why = format!(
            "it hangs {:.2} times as far below the grippers as expected in the {} view (tolerance {:.0} %)",
            1.0 / v.height_ratio,
            VIEWS[*k],
            100.0 * params.height_tolerance
        );
        return (
            Decision::Rejected,
            format!("does not look as expected: {why}"),
        );
    }
    if r < params.reject_overlap {
        (
            Decision::Rejected,
            format!("does not look as expected: {what}"),
        )
    } else if r >= params.confirm_overlap {
        (Decision::Confirmed, format!("looks as expected: {what}"))
    } else {
        (Decision::Unsure, format!("between: {what}"))
    }
}

/// The overlap ratio and outline distance of `predicted` against
/// `observed`.
pub fn agreement(predicted: &Mask, observed: &Mask) -> ViewAgreement {
    let (a, b) = (predicted.count(), observed.count());
    let overlap = predicted.intersection_count(observed);
    let overlap_ratio = match a == 0 || b == 0 {
        true => 0.0,
        false => overlap as Real / a as Real + overlap as Real / b as Real,
    };
    let height_ratio = match (rows(predicted), rows(observed)) {
        (Some((a0, a1)), Some((b0, b1))) => (a1 - a0 + 1) as Real / (b1 - b0 + 1) as Real,
        _ => 0.0,
    };
    ViewAgreement {
        overlap_ratio,
        contour_distance_px: contour_distance(predicted, observed),
        height_ratio,
        predicted_pixels: a,
        observed_pixels: b,
    }
}

/// The first and last row a mask covers.
fn rows(mask: &Mask) -> Option<(usize, usize)> {
    let covered = |v: &usize| (0..mask.width()).any(|u| mask.get(u, *v));
    let first = (0..mask.height()).find(covered)?;
    let last = (0..mask.height()).rev().find(covered)?;
    Some((first, last))
}

/// The mean distance of each mask's outline pixels to the other's outline,
/// averaged both ways; infinite when either has no outline.
pub fn contour_distance(a: &Mask, b: &Mask) -> Real {
    let (outline_a, outline_b) = (boundary_pixels(a), boundary_pixels(b));
    if outline_a.is_empty() || outline_b.is_empty() {
        return Real::INFINITY;
    }
    let mean_to = |from: &[(usize, usize)], to: &[(usize, usize)]| {
        let distance = distance_to(to, a.width(), a.height());
        from.iter()
            .map(|&(u, v)| distance.get_pixel(u as u32, v as u32)[0].sqrt())
            .sum::<Real>()
            / from.len() as Real
    };
    0.5 * (mean_to(&outline_a, &outline_b) + mean_to(&outline_b, &outline_a))
}

/// The squared distance of every pixel to the nearest of `pixels`.
fn distance_to(
    pixels: &[(usize, usize)],
    width: usize,
    height: usize,
) -> image::ImageBuffer<Luma<Real>, Vec<Real>> {
    let mut marked = GrayImage::new(width as u32, height as u32);
    for &(u, v) in pixels {
        marked.put_pixel(u as u32, v as u32, Luma([255]));
    }
    imageproc::distance_transform::euclidean_squared_distance_transform(&marked)
}
