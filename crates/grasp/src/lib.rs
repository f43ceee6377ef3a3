//! Paper Section V: where and how the second gripper takes the garment,
//! and where it goes then, from the state estimate and the stereo pair.
//!
//! [`plan_grasp`] turns a [`StateEstimate`] of one look into a [`GraspPlan`]:
//!
//! 1. **the grasp point** (V.1, [`point`]): the left image's next point,
//!    moved onto the observed outline, is searched for along its epipolar
//!    curve (distortion included) in the right image, where the curve
//!    crosses the right region's outline, to 1/128 pixel; of the crossings,
//!    the one nearest the right view's own next point is kept, and the pair
//!    is triangulated. Without a crossing, the depth is the model's, and the
//!    plan says so;
//! 2. **the mirror** (V.2): of the decided state and its depth mirror, the
//!    one whose target lies nearer the triangulated point is kept;
//! 3. **the model frame** (V.3, [`frame::part_frame`]): Y the normal of the
//!    model's triangle beside the target's grasp edge (1-2-4 for node 1),
//!    towards the cameras; Z, the approach, the image of the flat layout's
//!    into-cloth direction (1 → 4); X = Y × Z, along the edge. At the
//!    lowest point, Z is straight up along the cloth;
//! 4. **the correction by observation** (V.4): the observed outline beside
//!    the target on the grasp edge's side (the shoulder line 1-2) is fitted
//!    with a line in each view; the two lines' interpretation planes meet
//!    in the edge's 3D direction (where the planes are nearly one, the left
//!    plane meets the model's cloth plane instead), and the frame is turned
//!    by the least rotation that puts its X along that edge, so the approach
//!    is perpendicular to the observed edge. Without a usable outline the
//!    model frame is kept, and the plan says why. With depth it is kept
//!    too, turned to the measured cloth's normal: there the outline's edge
//!    turned the approach further from the truth than the model's
//!    (docs/figures.md);
//! 5. **origin and goal** (V.5, V.6): the grip origin `jaw_depth_m` inside
//!    the cloth along Z, a pre-grasp pose backed off along −Z, and the goal
//!    pose: parallel to the first gripper, displaced horizontally and
//!    perpendicular to the view by the target's distance from it.
//!
//! Beyond the paper, the plan carries the grasp point's uncertainty (pixel
//! noise through the rig, with a match along a grazing epipolar curve
//! placed poorly along it) beside the estimate's confidence, and checks: how
//! near the approach passes the first gripper, whether it passes through the
//! model's cloth before the target, and how wide the jaws must open.
//!
//! Like the estimate, the plan sees only what a robot has: the look, the
//! estimate, the prediction set and the garment model.
//!
//! # Use
//!
//! From a look and its estimate (see `drape-estimate`; the whole program is
//! the crate's example `robot_program`), the plan gives the second
//! gripper's poses: to the pre-grasp pose, along its fingers to the grasp,
//! close, then to the goal.
//!
//! ```
//! # use std::path::Path;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! # let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/scene_pullover_node10");
//! # let look = drape_io::look::read_look(&scene)?;
//! # let garment = drape_io::garment::read_garment(scene.join("garment.json"))?;
//! # let set = drape_predict::predict(&garment, drape_predict::Holds::NodesAndMidpoints, false)?;
//! # let model = drape_garment::GarmentModel::build(&garment)?;
//! # let mut estimator = drape_estimate::Estimator::new(set, model, Default::default())?;
//! # let estimate = estimator.estimate(std::slice::from_ref(&look))?;
//! use drape_grasp::{GraspParams, plan_grasp};
//!
//! let (set, model) = (estimator.set(), estimator.model());
//! let plan = plan_grasp(&look, &estimate, set, model, &GraspParams::default())?;
//! let approach = plan.world_from_grasp.translation.vector
//!     - plan.world_from_pre_grasp.translation.vector;
//! let fingers = plan.world_from_grasp.rotation * drape_geom::Vector3::z();
//! assert!(approach.normalize().dot(&fingers) > 0.99);
//! println!("take {} at {:?} (world, metres)", plan.target, plan.point_in_world);
//! # Ok(())
//! # }
//! ```

pub mod frame;
pub mod overlay;
pub mod point;
mod vision;

use drape_estimate::{PointKind, StateEstimate};
use drape_garment::GarmentModel;
use drape_geom::{Point2, Point3, Pose, Real, Vector2, Vector3};
use drape_imaging::Mask;
use drape_predict::{Mirror, PredictionSet};
use drape_register::{
    Anchor, RegisterError, RegisterParams, Registration, Visibility, observed_plane,
    observed_points, register,
};
use drape_robot::Observation;
use serde::Serialize;

pub use frame::Frame;
pub use vision::Vision;

/// The plan's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspParams {
    /// How far inside the cloth, along the approach, the grip origin lies,
    /// metres. Default 2.5 cm: half the simulated cell's 5 cm jaw pads, so
    /// that they cover the first 5 cm of cloth.
    pub jaw_depth_m: Real,
    /// How far the pre-grasp pose is backed off along −Z from the origin,
    /// metres. Default 10 cm.
    pub pre_grasp_m: Real,
    /// The depth range searched along the epipolar curve, metres either side
    /// of the model's target. Default 30 cm.
    pub search_half_range_m: Real,
    /// How much observed outline beside the target the correction fits,
    /// metres (at the target's depth). Default 3 cm.
    pub edge_reach_m: Real,
    /// The fewest outline pixels a view's line is fitted to. Default 6.
    pub min_edge_pixels: usize,
    /// Below this angle between the two views' interpretation planes, their
    /// intersection is too poorly placed to use, degrees. Default 5°: a
    /// 12 cm baseline at 1.2 m puts them at most 6° apart, so with the
    /// cell's rig the left view and the model's cloth plane give the edge.
    pub min_plane_angle_deg: Real,
    /// An observed edge further than this from the model's is not the edge
    /// sought (the outline beside it was another part), degrees. Default 60°.
    pub max_turn_deg: Real,
    /// One standard deviation of a pixel's position, pixels. Default 0.5.
    pub pixel_sigma_px: Real,
    /// The approach must pass at least this far from the first gripper's
    /// origin, metres. Default 6 cm.
    pub first_gripper_clearance_m: Real,
    /// The jaw pads' half width along X and half length along Z, metres:
    /// the cloth between them sets the opening. Default 2.5 cm each.
    pub jaw_half_extent_m: [Real; 2],
    /// The registration of the decided shape to the look, where the look
    /// has depth.
    pub register: RegisterParams,
    /// With depth, the measured points within this distance of the left
    /// pixel's ray are the cloth it meets, metres.
    pub ray_reach_m: Real,
    /// Of them, those within this depth of the nearest are its front
    /// layer (the cloth the camera sees there), metres.
    pub front_layer_m: Real,
    /// The measured cloth's plane is fitted to the points within this
    /// distance of the point, metres.
    pub plane_radius_m: Real,
}

impl Default for GraspParams {
    fn default() -> Self {
        GraspParams {
            jaw_depth_m: 0.025,
            pre_grasp_m: 0.10,
            search_half_range_m: 0.30,
            edge_reach_m: 0.03,
            min_edge_pixels: 6,
            min_plane_angle_deg: 5.0,
            max_turn_deg: 60.0,
            pixel_sigma_px: 0.5,
            first_gripper_clearance_m: 0.06,
            jaw_half_extent_m: [0.025, 0.025],
            register: RegisterParams::default(),
            ray_reach_m: 0.015,
            front_layer_m: 0.05,
            plane_radius_m: 0.04,
        }
    }
}

/// Why no grasp can be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraspError {
    /// The estimate decided no state.
    #[error("the estimate decided no state ({0}), so there is nothing to grasp")]
    NoDecision(String),
    /// The decided state has no next point.
    #[error("the estimate has no next point to grasp")]
    NoNextPoint,
    /// The views named different next points.
    #[error(
        "the views name different points to grasp next (left: {left}, right: {right}); look again"
    )]
    ViewsDisagree {
        /// The left view's.
        left: String,
        /// The right view's.
        right: String,
    },
    /// The left view did not reach the decided state.
    #[error(
        "the left view has no next point; the grasp searches the right image from the left one"
    )]
    NotInLeftView,
    /// A view has no observed region.
    #[error("the {0} view has no observed region")]
    NoRegion(&'static str),
    /// The next point lies outside the left image.
    #[error("the next point ({u:.1}, {v:.1}) lies outside the {width}×{height} left image")]
    OutsideImage {
        /// Column.
        u: Real,
        /// Row.
        v: Real,
        /// Image width.
        width: u32,
        /// Image height.
        height: u32,
    },
    /// The estimate's state is not in the prediction set.
    #[error(
        "the estimate's state {index} is not in the prediction set of {states} states: an estimate made with another set"
    )]
    UnknownState {
        /// Its index.
        index: usize,
        /// The set's size.
        states: usize,
    },
    /// The registered shape has the target hidden from the left camera:
    /// it is not grasped blind.
    #[error(
        "the {part} is {visibility:?} in the left view by the registered shape (believed at ({:.3}, {:.3}, {:.3}) m): not grasped blind; turn the garment or take another part",
        believed_at.x, believed_at.y, believed_at.z
    )]
    TargetHidden {
        /// The part.
        part: String,
        /// What the left camera sees of it.
        visibility: Visibility,
        /// Where the registered shape has it, world metres.
        believed_at: Point3,
    },
    /// The registration failed.
    #[error("registering the decided shape to the look: {0}")]
    Register(#[from] RegisterError),
    /// The target part has no edge to be grasped across.
    #[error("node {0} lies inside the garment's outline: no edge to grasp it across")]
    NoGraspEdge(u32),
    /// The model frame is degenerate.
    #[error("the model's shape is degenerate at the target (a collapsed triangle)")]
    DegenerateModel,
    /// The point cannot be placed.
    #[error("the next point's ray cannot be placed at any depth (it is beyond the lens model)")]
    NoRay,
}

/// How the grasp point's depth was found.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "source", rename_all = "snake_case")]
pub enum DepthSource {
    /// Triangulated from the stereo pair.
    Stereo {
        /// How many times the epipolar curve crossed the right outline.
        crossings: usize,
        /// Reprojection error, left and right, pixels.
        reprojection_error_px: [Real; 2],
        /// Distance from the right view's own next point, pixels, when it
        /// has one.
        from_right_next_px: Option<Real>,
    },
    /// Read off the measured depth: the front layer of the measured cloth
    /// that the left pixel's ray meets, onto the plane of the measured
    /// points about it.
    Measured {
        /// How far it moved the triangulated point (or the model's depth),
        /// metres.
        from_triangulated_m: Real,
        /// The measured points near the ray that made its front layer.
        ray_points: usize,
        /// The measured points' RMS distance from their plane, metres.
        plane_rms_m: Real,
        /// At a part, the decided shape's target, world metres.
        predicted: Option<Point3>,
        /// At a part, the registered shape's target (the one whose
        /// visibility was checked), world metres.
        registered: Option<Point3>,
    },
    /// The model's target depth on the left pixel's ray.
    Model {
        /// Why not from stereo.
        why: String,
    },
}

/// Step V.2: which of the state's two depth mirrors was kept: the one
/// whose target lies nearer the grasp point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MirrorChoice {
    /// The shape kept: as simulated, or its depth mirror (written as the
    /// bool `"mirrored"`).
    #[serde(rename = "mirrored")]
    pub kept: Mirror,
    /// Whether that differs from the estimate's choice.
    pub changed: bool,
    /// Distance from the triangulated point to the kept shape's target,
    /// metres.
    pub distance_m: Real,
    /// And to the other one's.
    pub other_distance_m: Real,
}

/// What the correction (V.4) used.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "source", rename_all = "snake_case")]
pub enum CorrectionSource {
    /// The edge from both views' outlines.
    BothViews {
        /// Outline pixels fitted, left and right.
        pixels: [usize; 2],
        /// Angle between the two interpretation planes, degrees.
        plane_angle_deg: Real,
    },
    /// The edge from the left outline's plane and the model's cloth plane.
    LeftViewAndModel {
        /// Outline pixels fitted in the left view.
        pixels: usize,
        /// Why not both views.
        why: String,
    },
    /// No correction: the model frame is kept.
    None {
        /// Why.
        why: String,
    },
}

/// The correction of step V.4.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Correction {
    /// What it used.
    #[serde(flatten)]
    pub source: CorrectionSource,
    /// The angle it turned the approach by, degrees.
    pub turned_deg: Real,
}

/// How sure the plan is.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Uncertainty {
    /// One standard deviation of the grasp point along the grasp frame's X,
    /// Y and Z, metres, from pixel noise; `None` when its depth is the model's.
    pub position_sigma_m: Option<[Real; 3]>,
    /// The estimate's confidence that the state is right (0 to 1).
    pub state_confidence: Real,
}

/// Checks of the approach.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Checks {
    /// The least distance from the first gripper's origin to the approach
    /// (pre-grasp to origin), metres.
    pub first_gripper_distance_m: Real,
    /// Whether that is at least the clearance asked.
    pub clear_of_first_gripper: bool,
    /// Where the approach meets the model's cloth before the target, metres
    /// back from the grasp point along it; `None` when it does not.
    pub cloth_in_front_m: Option<Real>,
    /// How wide the jaws must open for the model's cloth between the pads,
    /// metres (1 cm more than its spread along Y).
    pub jaw_opening_m: Real,
}

/// Section V's result: where the second gripper takes the garment.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GraspPlan {
    /// What is grasped.
    pub target: PointKind,
    /// The stereo pair of pixels triangulated, left and right (the right
    /// one the model's when the depth is).
    pub pixels: [Point2; 2],
    /// The grasp point on the observed edge, world frame, metres.
    pub point_in_world: Point3,
    /// How its depth was found.
    pub depth: DepthSource,
    /// Step V.2.
    pub mirror: MirrorChoice,
    /// The model frame (V.3).
    pub model_frame: Frame,
    /// The frame corrected by observation (V.4); the model frame when
    /// there was no correction.
    pub corrected_frame: Frame,
    /// What the correction used.
    pub correction: Correction,
    /// The grasp pose: the corrected frame at the grip origin.
    #[serde(skip)]
    pub world_from_grasp: Pose,
    /// The pre-grasp pose, backed off along −Z.
    #[serde(skip)]
    pub world_from_pre_grasp: Pose,
    /// Where the second gripper goes once it holds (V.6).
    #[serde(skip)]
    pub world_from_goal: Pose,
    /// How sure.
    pub uncertainty: Uncertainty,
    /// Checks of the approach.
    pub checks: Checks,
    /// The decided shape registered to the look, when the look has depth:
    /// of the state and its depth mirror, the one that fits the measured
    /// cloth better. Its visibility of the target decides whether the
    /// target is hidden; it does not place the point.
    pub registration: Option<Registration>,
    /// What the figure draws.
    #[serde(skip)]
    pub seen: Seen,
}

/// What the plan looked at, for its figure.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Seen {
    /// The epipolar curve searched in the right image.
    pub epipolar_curve: Vec<Point2>,
    /// The outline pixels the correction fitted, left and right.
    pub edge_pixels: [Vec<Point2>; 2],
}

const VIEWS: [&str; 2] = ["left", "right"];

/// Section V on the first look of `estimate`: the grasp of its decided
/// state's next point (see the crate docs). `set` and `model` are the
/// estimate's.
pub fn plan_grasp(
    look: &Observation,
    estimate: &StateEstimate,
    set: &PredictionSet,
    model: &GarmentModel,
    params: &GraspParams,
) -> Result<GraspPlan, GraspError> {
    let (chosen, seen, left_px) = next_target(look, estimate)?;
    let regions = estimate_regions(estimate)?;
    let state = decided_state(set, chosen.index)?;
    let shapes = Mirror::BOTH.map(|m| state.place_drawn(look.world_from_grip(), m));
    let triangles = state.drawn_triangles(&model.triangles);
    let target_of = |points: &[Point3]| target_index(&seen.kind, points, state.nodes.len());
    let targets = [&shapes[0], &shapes[1]].map(|s| s[target_of(s)]);
    let (registration, chosen_mirror) =
        register_with_depth(look, regions, model, state, &shapes, chosen, params)?;
    let registered_target = seen_registered_target(&registration, &seen.kind, state.nodes.len())?;
    // The point is Section V's: the outline pixel the estimate named,
    // matched and triangulated. The registered shape does not move it: it
    // fits the measured cloth as well from starts whose targets lie 3 to
    // 35 cm apart (docs/figures.md), so it cannot say where the part is.
    // With depth, the pixel's depth is read off the measured cloth.
    let mut stereo = grasp_point(
        look,
        regions,
        left_px,
        seen.pixels[1],
        &targets,
        chosen_mirror,
        params,
    )?;
    if registration.is_some() {
        let predicted = registered_target.map(|_| targets[chosen_mirror.index()]);
        stereo = on_measured_cloth(look, regions, stereo, predicted, registered_target, params);
    }
    let point = stereo.point;
    let mirror = choose_mirror(&targets, &point, chosen.mirror);
    let towards = look.rig().left().centre_in_world();
    let nodes = state.nodes.len();
    let shape = &shapes[mirror.kept.index()];
    let model_frame = model_frame(&seen.kind, model, shape, nodes, &triangles, &towards)?;
    let approach = approach_at(look, regions, &stereo, model_frame, params);
    let right_edge = &approach.edge_pixels[1];
    let sigma = point_sigma(look, &stereo, right_edge, &approach.corrected_frame, params);
    let uncertainty = Uncertainty {
        position_sigma_m: sigma,
        state_confidence: estimate.decision.confidence,
    };
    let checks = check_approach(
        look,
        shape,
        &triangles,
        &point,
        [&approach.world_from_grasp, &approach.world_from_pre_grasp],
        params,
    );
    Ok(GraspPlan {
        target: seen.kind.clone(),
        pixels: [stereo.left, stereo.right],
        point_in_world: point,
        depth: stereo.source,
        mirror,
        model_frame: approach.model_frame,
        corrected_frame: approach.corrected_frame,
        correction: approach.correction,
        world_from_grasp: approach.world_from_grasp,
        world_from_pre_grasp: approach.world_from_pre_grasp,
        world_from_goal: goal_pose(look, &point),
        uncertainty,
        checks,
        registration,
        seen: Seen {
            epipolar_curve: stereo.curve,
            edge_pixels: approach.edge_pixels,
        },
    })
}

/// The estimate's garment region in each view.
fn estimate_regions(estimate: &StateEstimate) -> Result<[&Mask; 2], GraspError> {
    let region = |k: usize| {
        estimate.regions[k]
            .as_ref()
            .ok_or(GraspError::NoRegion(VIEWS[k]))
    };
    Ok([region(0)?, region(1)?])
}

/// The decided state, the set's `index`-th.
fn decided_state(
    set: &PredictionSet,
    index: usize,
) -> Result<&drape_predict::PredictedState, GraspError> {
    set.states.get(index).ok_or(GraspError::UnknownState {
        index,
        states: set.states.len(),
    })
}

/// With depth, both depth mirrors of `state` (placed as `shapes`) are
/// registered and the one that fits the measured cloth better is kept: a
/// shape seen from behind puts each shoulder where the other one is.
/// Returns it and which mirror is kept; without depth, no registration and
/// the mirror the estimate `chosen`.
fn register_with_depth(
    look: &Observation,
    regions: [&Mask; 2],
    model: &GarmentModel,
    state: &drape_predict::PredictedState,
    shapes: &[Vec<Point3>; 2],
    chosen: &drape_estimate::Chosen,
    params: &GraspParams,
) -> Result<(Option<Registration>, Mirror), GraspError> {
    if !look.depth().iter().any(Option::is_some) {
        return Ok((None, chosen.mirror));
    }
    let [a, b] = Mirror::BOTH.map(|m| {
        register_decided(
            look,
            regions,
            model,
            &state.held,
            &shapes[m.index()][..state.nodes.len()],
            params,
        )
    });
    let (a, b) = (a?, b?);
    let fit = |r: &Registration| r.depth_residual_m().unwrap_or(Real::INFINITY);
    Ok(if fit(&b) < fit(&a) {
        (Some(b), Mirror::DepthMirror)
    } else {
        (Some(a), Mirror::AsSimulated)
    })
}

/// Where the registered shape puts a target part, when there is a
/// registration and the target is a part (of a shape of `nodes` nodes). A
/// target the registered shape hides is not grasped blind: an error.
fn seen_registered_target(
    registration: &Option<Registration>,
    kind: &PointKind,
    nodes: usize,
) -> Result<Option<Point3>, GraspError> {
    match (registration, kind) {
        (Some(r), PointKind::TargetPart { node, part }) => {
            let i = node.index().min(nodes - 1);
            if r.visibility[i][0] != Visibility::Seen {
                return Err(GraspError::TargetHidden {
                    part: part.clone(),
                    visibility: r.visibility[i][0],
                    believed_at: r.node(i),
                });
            }
            Ok(Some(r.node(i)))
        }
        _ => Ok(None),
    }
}

/// The approach to the point: its frames, how the correction turned it,
/// and the grasp and pre-grasp poses on the corrected frame.
struct Approach {
    /// The model's frame at the point (V.3), turned to the measured normal
    /// where there is depth.
    model_frame: Frame,
    /// The frame V.4's observed edge turned it to (the model frame, with
    /// depth).
    corrected_frame: Frame,
    correction: Correction,
    world_from_grasp: Pose,
    world_from_pre_grasp: Pose,
    /// The outline pixels the correction fitted, left and right.
    edge_pixels: [Vec<Point2>; 2],
}

/// The approach at `stereo`'s point from the model's frame there: turned
/// to the measured cloth's normal where there is depth, else corrected to
/// V.4's observed edge beside the point.
fn approach_at(
    look: &Observation,
    regions: [&Mask; 2],
    stereo: &StereoPoint,
    mut model_frame: Frame,
    params: &GraspParams,
) -> Approach {
    if let Some(normal) = stereo.normal {
        model_frame = frame::with_normal(&model_frame, &normal).unwrap_or(model_frame);
    }
    let mut observed = observed_edge(look, regions, stereo, &model_frame, params);
    if stereo.normal.is_some() {
        // With the measured normal, V.4's outline edge turns the approach
        // further from the true into-cloth direction than the model's own
        // (41° against 25° median on saved scenes, docs/figures.md): the
        // outline beside a point on it is often another edge of the corner.
        observed.frame = None;
        observed.source = CorrectionSource::None {
            why: "with depth, the model frame turned to the measured cloth's normal is kept".into(),
        };
    }
    let corrected_frame = observed.frame.unwrap_or(model_frame);
    let correction = Correction {
        source: observed.source,
        turned_deg: model_frame.approach_angle_to(&corrected_frame).to_degrees(),
    };
    let (world_from_grasp, world_from_pre_grasp) =
        grasp_poses(&stereo.point, &corrected_frame, params);
    Approach {
        model_frame,
        corrected_frame,
        correction,
        world_from_grasp,
        world_from_pre_grasp,
        edge_pixels: observed.pixels,
    }
}

/// V.3: the model's frame at what is grasped in `shape` (its `nodes` nodes
/// first, then its surface's vertices, over `triangles`).
fn model_frame(
    kind: &PointKind,
    model: &GarmentModel,
    shape: &[Point3],
    nodes: usize,
    triangles: &[[usize; 3]],
    towards: &Point3,
) -> Result<Frame, GraspError> {
    match kind {
        PointKind::TargetPart { node, .. } => {
            model
                .grasp_edge(*node)
                .ok_or(GraspError::NoGraspEdge(node.0))?;
            frame::part_frame(model, &shape[..nodes], *node, towards)
        }
        PointKind::LowestPoint => {
            let lowest = target_index(kind, shape, nodes);
            frame::lowest_point_frame(shape, triangles, lowest, towards)
        }
    }
    .ok_or(GraspError::DegenerateModel)
}

/// The decided state, its next point seen in both views, and that point's
/// left pixel, checked to lie in the left image.
fn next_target<'e>(
    look: &Observation,
    estimate: &'e StateEstimate,
) -> Result<
    (
        &'e drape_estimate::Chosen,
        &'e drape_estimate::SeenPoint,
        Point2,
    ),
    GraspError,
> {
    let chosen = estimate
        .decision
        .chosen
        .as_ref()
        .ok_or_else(|| GraspError::NoDecision(estimate.decision.reason.clone()))?;
    let seen = match chosen.next.as_ref().ok_or(GraspError::NoNextPoint)? {
        drape_estimate::NextTarget::Agreed(seen) => seen,
        drape_estimate::NextTarget::Disagree { left, right } => {
            return Err(GraspError::ViewsDisagree {
                left: left.kind.to_string(),
                right: right.kind.to_string(),
            });
        }
    };
    let left_px = seen.pixels[0].ok_or(GraspError::NotInLeftView)?;
    let (width, height) = look.rig().left().image_size();
    if !(left_px.x >= 0.0
        && left_px.y >= 0.0
        && left_px.x <= width as Real - 1.0
        && left_px.y <= height as Real - 1.0)
    {
        return Err(GraspError::OutsideImage {
            u: left_px.x,
            v: left_px.y,
            width,
            height,
        });
    }
    Ok((chosen, seen, left_px))
}

/// V.2: of the target in the state (`targets[0]`) and in its depth mirror
/// (`targets[1]`), the one nearer the point seen.
fn choose_mirror(targets: &[Point3; 2], point: &Point3, estimated: Mirror) -> MirrorChoice {
    let distance = |m: Mirror| (targets[m.index()] - point).norm();
    let kept = if distance(Mirror::DepthMirror) < distance(Mirror::AsSimulated) {
        Mirror::DepthMirror
    } else {
        Mirror::AsSimulated
    };
    MirrorChoice {
        kept,
        changed: kept != estimated,
        distance_m: distance(kept),
        other_distance_m: distance(kept.other()),
    }
}

/// One standard deviation of the triangulated point along each axis of
/// `frame`, from pixel noise, the right match placed along its epipolar
/// curve as well as the right outline beside it (`right_outline`) allows;
/// `None` when the depth is the model's.
fn point_sigma(
    look: &Observation,
    stereo: &StereoPoint,
    right_outline: &[Point2],
    frame: &Frame,
    params: &GraspParams,
) -> Option<[Real; 3]> {
    if !matches!(stereo.source, DepthSource::Stereo { .. }) {
        return None;
    }
    let outline = frame::fit_line(right_outline).map(|line| line.direction);
    let covariance = point::triangulation_covariance(
        look.rig(),
        &stereo.point,
        params.pixel_sigma_px,
        &stereo.along,
        outline.as_ref(),
    )?;
    Some(sigma_in(&covariance, frame))
}

/// The index in `points` (a placed shape's drawn points, its `nodes` nodes
/// first) of what is grasped: the target part's node, or the lowest point.
/// The lowest point is one of the drawn triangles' vertices: the surface's
/// when the shape has one (its nodes lie on it, but no drawn triangle has
/// them as corners, so a node there would have no normal).
fn target_index(kind: &PointKind, points: &[Point3], nodes: usize) -> usize {
    match kind {
        PointKind::TargetPart { node, .. } => node.index().min(nodes - 1),
        PointKind::LowestPoint => {
            let drawn = if points.len() > nodes { nodes } else { 0 };
            (drawn..points.len())
                .min_by(|&a, &b| points[a].z.total_cmp(&points[b].z))
                .unwrap_or(0)
        }
    }
}

/// Step V.1's result.
struct StereoPoint {
    point: Point3,
    left: Point2,
    right: Point2,
    source: DepthSource,
    /// The epipolar curve's direction at the match, right pixels.
    along: Vector2,
    curve: Vec<Point2>,
    /// The measured cloth's normal at the point, when depth placed it.
    normal: Option<Vector3>,
}

/// V.1: the left next point on the outline, matched along its epipolar
/// curve in the right region, and triangulated. The curve is searched over
/// the depths of the target in both mirrors (`expected`, the estimate's
/// `chosen` one first in case of doubt) and `search_half_range_m` beyond.
fn grasp_point(
    look: &Observation,
    regions: [&Mask; 2],
    left_px: Point2,
    right_next: Option<Point2>,
    expected: &[Point3; 2],
    chosen: Mirror,
    params: &GraspParams,
) -> Result<StereoPoint, GraspError> {
    let rig = &look.rig();
    let depths = expected.map(|p| (rig.left().camera_from_world() * p).z);
    let depth = depths[chosen.index()];
    let expected = &expected[chosen.index()];
    let pixel = left_px;
    let left = point::at_depth(rig.left(), &pixel, depth)
        .and_then(|on_ray| point::left_epipolar_direction(rig, &on_ray))
        .map_or(pixel, |direction| {
            point::onto_outline(regions[0], left_px, &direction)
        });
    let near = (depths[0].min(depths[1]) - params.search_half_range_m).max(0.05);
    let far = depths[0].max(depths[1]) + params.search_half_range_m;
    let (curve, crossings) = point::epipolar_crossings(rig, regions[1], &left, near, far);
    let prior = right_next.or_else(|| rig.right().project(expected));
    let best = crossings.iter().min_by(|a, b| {
        let d = |c: &point::Crossing| match prior {
            Some(p) => (c.right_px - p).norm(),
            None => (c.depth_m - depth).abs(),
        };
        d(a).total_cmp(&d(b))
    });
    let triangulated = best.and_then(|c| {
        let right = c.right_px;
        Some((c, right, rig.triangulate(&left, &right)?))
    });
    if let Some((c, right, t)) = triangulated {
        return Ok(StereoPoint {
            point: t.point_in_world,
            left,
            right,
            source: DepthSource::Stereo {
                crossings: crossings.len(),
                reprojection_error_px: t.reprojection_error_px,
                from_right_next_px: right_next.map(|p| (right - p).norm()),
            },
            along: c.direction,
            curve,
            normal: None,
        });
    }
    // No match: the model's depth on the left pixel's ray.
    let point = point::at_depth(rig.left(), &left, depth).ok_or(GraspError::NoRay)?;
    let why = match crossings.len() {
        0 => "the epipolar curve does not cross the right region's outline".to_string(),
        n => format!("none of the {n} crossings triangulates"),
    };
    Ok(StereoPoint {
        point,
        left,
        right: rig.right().project(&point).unwrap_or(left),
        source: DepthSource::Model { why },
        along: Vector2::x(),
        curve,
        normal: None,
    })
}

/// The decided shape (`initial`, placed, held at `held`) registered to the
/// look, the held point fixed where the model has it at the gripper.
fn register_decided(
    look: &Observation,
    regions: [&Mask; 2],
    model: &GarmentModel,
    held: &drape_garment::HoldSpec,
    initial: &[Point3],
    params: &GraspParams,
) -> Result<Registration, GraspError> {
    let weights = held.weights(model).unwrap_or_default();
    let at = Point3::from(
        weights
            .iter()
            .map(|&(i, w)| initial[i].coords * w)
            .sum::<Vector3>(),
    );
    let anchors = [Anchor { weights, at }];
    Ok(register(
        look,
        regions,
        model,
        initial,
        &anchors,
        &params.register,
    )?)
}

/// The stereo point's depth read off the measured cloth: the measured
/// points within [`GraspParams::ray_reach_m`] of the left pixel's ray, the
/// front layer of them (the cloth the camera sees along it), and the ray
/// onto the plane of the points about their median. Unchanged where the
/// ray meets no measured cloth. `predicted` and `registered` are the
/// decided and registered shapes' targets, reported.
fn on_measured_cloth(
    look: &Observation,
    regions: [&Mask; 2],
    stereo: StereoPoint,
    predicted: Option<Point3>,
    registered: Option<Point3>,
    params: &GraspParams,
) -> StereoPoint {
    let cameras = [look.rig().left(), look.rig().right()];
    let Some(ray) = cameras[0].ray(&stereo.left) else {
        return stereo;
    };
    let points = observed_points(look, regions, params.register.points_per_view * 4);
    let direction = ray.direction.vector();
    let mut along: Vec<Real> = points
        .iter()
        .filter_map(|q| {
            let t = (q - ray.origin).dot(&direction);
            let off = ((q - ray.origin) - direction * t).norm();
            (t > 0.0 && off <= params.ray_reach_m).then_some(t)
        })
        .collect();
    along.sort_by(Real::total_cmp);
    let Some(&front) = along.first() else {
        return stereo;
    };
    let layer: Vec<Real> = along
        .into_iter()
        .take_while(|&t| t <= front + params.front_layer_m)
        .collect();
    let on_ray = ray.at(layer[layer.len() / 2]);
    let towards = cameras[0].centre_in_world();
    let (point, normal, plane_rms_m) =
        match observed_plane(&points, &on_ray, params.plane_radius_m, &towards) {
            Some((onto, normal, rms)) => {
                // The ray onto the plane; a ray grazing it would carry the
                // point off the cloth, so the plane's point is kept only
                // within the plane's own reach.
                let across = direction.dot(&normal);
                let t = (onto - ray.origin).dot(&normal) / across;
                let hit = ray.at(t);
                match across.abs() > 1e-3 && (hit - on_ray).norm() <= params.plane_radius_m {
                    true => (hit, Some(normal), rms),
                    false => (on_ray, Some(normal), rms),
                }
            }
            None => (on_ray, None, Real::NAN),
        };
    StereoPoint {
        left: cameras[0].project(&point).unwrap_or(stereo.left),
        right: cameras[1].project(&point).unwrap_or(stereo.right),
        source: DepthSource::Measured {
            from_triangulated_m: (point - stereo.point).norm(),
            ray_points: layer.len(),
            plane_rms_m,
            predicted,
            registered,
        },
        point,
        normal,
        ..stereo
    }
}

/// V.4's result.
struct ObservedEdge {
    frame: Option<Frame>,
    source: CorrectionSource,
    pixels: [Vec<Point2>; 2],
}

/// V.4: the observed edge beside the grasp point, from the outline pixels
/// on the grasp edge's side in each view, and the model frame turned to it.
fn observed_edge(
    look: &Observation,
    regions: [&Mask; 2],
    stereo: &StereoPoint,
    model: &Frame,
    params: &GraspParams,
) -> ObservedEdge {
    let cameras = [look.rig().left(), look.rig().right()];
    let at = [stereo.left, stereo.right];
    // At the lowest point the edge runs both ways; at a part, towards the
    // grasp edge's other end (+X of the frame).
    let both_sides = model.axis(2).z > 0.99;
    let pixels: [Vec<Point2>; 2] = [0, 1].map(|k| {
        let Some(direction) = point::image_direction(cameras[k], &stereo.point, &model.axis(0))
        else {
            return Vec::new();
        };
        let depth = (cameras[k].camera_from_world() * stereo.point).z.max(1e-3);
        let radius = cameras[k].intrinsics().fx * params.edge_reach_m / depth;
        outline_beside(regions[k], at[k], direction, radius, both_sides)
    });
    // Each view's line, as the normal of its interpretation plane (world).
    let planes = [0, 1].map(|k| {
        let normalised: Vec<Point2> = pixels[k]
            .iter()
            .filter_map(|p| cameras[k].undistort_normalized(p).ok())
            .collect();
        (pixels[k].len() >= params.min_edge_pixels)
            .then(|| frame::fit_line(&normalised))
            .flatten()
            .map(|line| {
                cameras[k].world_from_camera().rotation * frame::interpretation_plane(&line)
            })
    });
    let counts = [pixels[0].len(), pixels[1].len()];
    let (edge, source) = edge_from_planes(planes, counts, model, params);
    let (frame, source) = match edge.map(|e| (e, frame::corrected(model, &e))) {
        None => (None, source),
        Some((_, None)) => (
            None,
            CorrectionSource::None {
                why: "the observed edge runs along the model's normal".into(),
            },
        ),
        Some((_, Some(f))) => {
            let turn = f.axis(0).angle(&model.axis(0));
            match turn <= params.max_turn_deg.to_radians() {
                true => (Some(f), source),
                false => (
                    None,
                    CorrectionSource::None {
                        why: format!(
                            "the observed edge is {:.0}° from the model's: another part's outline",
                            turn.to_degrees()
                        ),
                    },
                ),
            }
        }
    };
    ObservedEdge {
        frame,
        source,
        pixels,
    }
}

/// The edge's direction from the two views' interpretation planes where
/// they are far enough apart, else from the left plane and the model's
/// cloth plane, and what was used.
fn edge_from_planes(
    planes: [Option<Vector3>; 2],
    counts: [usize; 2],
    model: &Frame,
    params: &GraspParams,
) -> (Option<Vector3>, CorrectionSource) {
    let apart = params.min_plane_angle_deg.to_radians().sin();
    match planes {
        [Some(l), Some(r)] if l.cross(&r).norm() >= apart => (
            Some(l.cross(&r)),
            CorrectionSource::BothViews {
                pixels: counts,
                plane_angle_deg: l.cross(&r).norm().asin().to_degrees(),
            },
        ),
        [Some(l), right] => (
            Some(l.cross(&model.axis(1))),
            CorrectionSource::LeftViewAndModel {
                pixels: counts[0],
                why: match right {
                    Some(_) => "the two views' planes of the edge nearly coincide (the edge runs along the epipolar lines)".into(),
                    None => format!("the right view has {} outline pixels beside the point", counts[1]),
                },
            },
        ),
        [None, _] => (
            None,
            CorrectionSource::None {
                why: format!(
                    "the left view has {} outline pixels beside the point",
                    counts[0]
                ),
            },
        ),
    }
}

/// The boundary pixels of `region` within `radius` pixels of `at` whose
/// direction from it lies within 60° of `direction` (or of either sense of
/// it, `both_sides`), with `at` itself: wide enough for a model edge 40°
/// off, narrow enough to leave out the other edge at a corner (a sleeve's,
/// 135° from a shoulder line).
fn outline_beside(
    region: &Mask,
    at: Point2,
    direction: Vector2,
    radius: Real,
    both_sides: bool,
) -> Vec<Point2> {
    let (w, h) = (region.width() as i64, region.height() as i64);
    let inside =
        |u: i64, v: i64| u >= 0 && v >= 0 && u < w && v < h && region.get(u as usize, v as usize);
    let r = radius.ceil() as i64;
    let (cu, cv) = (at.x.round() as i64, at.y.round() as i64);
    let mut out = Vec::new();
    for v in (cv - r)..=(cv + r) {
        for u in (cu - r)..=(cu + r) {
            if !inside(u, v)
                || (inside(u - 1, v) && inside(u + 1, v) && inside(u, v - 1) && inside(u, v + 1))
            {
                continue;
            }
            let q = Point2::new(u as Real, v as Real);
            let d = q - at;
            let n = d.norm();
            if n > radius {
                continue;
            }
            let cos = if n < 1.0 { 1.0 } else { d.dot(&direction) / n };
            let cos = if both_sides { cos.abs() } else { cos };
            if cos >= 0.5 {
                out.push(q);
            }
        }
    }
    out
}

/// V.5: the grasp pose `jaw_depth_m` inside the cloth along Z from the
/// edge point, and the pre-grasp pose backed off along −Z.
fn grasp_poses(point: &Point3, frame: &Frame, params: &GraspParams) -> (Pose, Pose) {
    let rotation = frame.rotation();
    let z = frame.axis(2);
    let origin = point + z * params.jaw_depth_m;
    let pre = origin - z * params.pre_grasp_m;
    (
        Pose::from_parts(origin.coords.into(), rotation),
        Pose::from_parts(pre.coords.into(), rotation),
    )
}

/// V.6: parallel to the first gripper, displaced horizontally and
/// perpendicular to the left camera's view by the target's distance from
/// the first gripper, on the target's side.
pub fn goal_pose(look: &Observation, point: &Point3) -> Pose {
    let grip = &look.world_from_grip();
    let at = Point3::from(grip.translation.vector);
    let view = look.rig().left().optical_axis_in_world().vector();
    let across = Vector3::z()
        .cross(&Vector3::new(view.x, view.y, 0.0))
        .try_normalize(1e-9)
        .unwrap_or_else(Vector3::x);
    let offset = point - at;
    let side = if offset.dot(&across) < 0.0 { -1.0 } else { 1.0 };
    let goal = at + across * (side * offset.norm());
    Pose::from_parts(goal.coords.into(), grip.rotation)
}

/// One standard deviation along each axis of `frame`, from a world-frame
/// covariance.
fn sigma_in(covariance: &drape_geom::Matrix3, frame: &Frame) -> [Real; 3] {
    [0, 1, 2].map(|k| {
        let a = frame.axis(k);
        (a.dot(&(covariance * a))).max(0.0).sqrt()
    })
}

/// The approach's checks (see [`Checks`]).
fn check_approach(
    look: &Observation,
    shape: &[Point3],
    triangles: &[[usize; 3]],
    point: &Point3,
    [grasp, pre]: [&Pose; 2],
    params: &GraspParams,
) -> Checks {
    let first = Point3::from(look.world_from_grip().translation.vector);
    let (a, b) = (
        Point3::from(pre.translation.vector),
        Point3::from(grasp.translation.vector),
    );
    let first_gripper_distance_m = segment_distance(&first, &a, &b);
    // The cloth the approach would push through before it reaches the edge:
    // triangles that have no corner near the grasp point.
    let near = 2.0 * params.jaw_half_extent_m[0].max(params.jaw_half_extent_m[1]);
    let cloth_in_front_m = triangles
        .iter()
        .filter(|t| t.iter().all(|&i| (shape[i] - point).norm() > near))
        .filter_map(|t| segment_hits_triangle(&a, point, [shape[t[0]], shape[t[1]], shape[t[2]]]))
        .map(|s| (1.0 - s) * (point - a).norm())
        .min_by(Real::total_cmp);
    let from_world = grasp.inverse();
    let [hx, hz] = params.jaw_half_extent_m;
    let spread = shape
        .iter()
        .map(|p| from_world * p)
        .filter(|q| q.x.abs() <= hx && q.z.abs() <= hz)
        .map(|q| q.y.abs())
        .fold(0.0, Real::max);
    Checks {
        first_gripper_distance_m,
        clear_of_first_gripper: first_gripper_distance_m >= params.first_gripper_clearance_m,
        cloth_in_front_m,
        jaw_opening_m: 2.0 * spread + 0.01,
    }
}

/// Distance from `p` to the segment `a`–`b`.
fn segment_distance(p: &Point3, a: &Point3, b: &Point3) -> Real {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-18)).clamp(0.0, 1.0);
    (a + ab * t - p).norm()
}

/// Where the segment `a`–`b` crosses a triangle, as a fraction from `a`
/// (Möller-Trumbore); `None` when it does not.
fn segment_hits_triangle(a: &Point3, b: &Point3, t: [Point3; 3]) -> Option<Real> {
    let d = b - a;
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let p = d.cross(&e2);
    let det = e1.dot(&p);
    if det.abs() < 1e-12 {
        return None;
    }
    let s = a - t[0];
    let u = s.dot(&p) / det;
    let q = s.cross(&e1);
    let v = d.dot(&q) / det;
    let f = e2.dot(&q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && (0.0..=1.0).contains(&f)).then_some(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_through_a_triangle_hits_it_where_it_crosses() {
        let t = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ];
        let hit =
            segment_hits_triangle(&Point3::new(0.2, 0.2, -1.0), &Point3::new(0.2, 0.2, 3.0), t);
        assert!((hit.unwrap() - 0.25).abs() < 1e-12);
        assert!(
            segment_hits_triangle(&Point3::new(0.8, 0.8, -1.0), &Point3::new(0.8, 0.8, 1.0), t)
                .is_none()
        );
        assert!(
            segment_hits_triangle(&Point3::new(0.2, 0.2, 1.0), &Point3::new(0.2, 0.2, 3.0), t)
                .is_none()
        );
    }

    #[test]
    fn the_distance_to_a_segment_is_to_its_nearest_point() {
        let (a, b) = (Point3::origin(), Point3::new(1.0, 0.0, 0.0));
        assert!((segment_distance(&Point3::new(0.5, 2.0, 0.0), &a, &b) - 2.0).abs() < 1e-12);
        assert!((segment_distance(&Point3::new(-3.0, 4.0, 0.0), &a, &b) - 5.0).abs() < 1e-12);
    }

    #[test]
    fn the_lowest_point_of_a_shape_with_a_surface_is_a_surface_vertex_with_a_normal() {
        // Two nodes, then a surface of three vertices, one where the lower
        // node is and as low: the tie goes to the surface's vertex, which
        // has a triangle, and so a frame.
        let node = Point3::new(0.0, 0.0, 0.5);
        let points = [
            Point3::new(0.0, 0.0, 1.0),
            node,
            Point3::new(-0.1, 0.0, 0.6),
            Point3::new(0.1, 0.0, 0.6),
            node,
        ];
        let triangles = [[2, 3, 4]];
        let lowest = target_index(&PointKind::LowestPoint, &points, 2);
        assert_eq!(lowest, 4);
        let towards = Point3::new(0.0, -2.0, 0.6);
        let frame = frame::lowest_point_frame(&points, &triangles, lowest, &towards).unwrap();
        assert!((frame.axis(1) - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-9);
        // Without a surface, the nodes are the drawn points.
        assert_eq!(target_index(&PointKind::LowestPoint, &points[..2], 2), 1);
    }
}
