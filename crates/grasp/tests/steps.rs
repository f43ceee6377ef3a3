//! Section V's steps on constructed cases with known answers: a flat
//! pullover facing a known rig, its outline rendered as both views' regions.

use drape_camera::StereoRig;
use drape_estimate::{
    Chosen, Decision, NextTarget, PointKind, Procedure, SeenPoint, StateEstimate, ViewEstimate,
};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Style};
use drape_geom::{NodeId, Point2, Point3, Pose, Real, Rotation, Vector3};
use drape_grasp::{
    CorrectionSource, DepthSource, Frame, GraspError, GraspParams, GraspPlan, plan_grasp,
};
use drape_imaging::{Mask, rasterize};
use drape_physics::spring_model::SolveDiagnostics;
use drape_predict::{Mirror, PredictedState, PredictionSet};
use drape_robot::Observation;
use image::RgbImage;

/// The left shoulder, node 1.
const TARGET: u32 = 1;
/// The hem corner the garment is held at, node 12, across from the left
/// shoulder.
const HELD: usize = 12;

struct Flat {
    rig: StereoRig,
    model: GarmentModel,
    /// The garment as it really is: node k at index k − 1, world frame.
    truth: Vec<Point3>,
    /// Right (along the layout's +u) and up (+v) in the world, and the
    /// plane's normal towards the cameras.
    right: Vector3,
    up: Vector3,
    normal: Vector3,
}

/// The default pullover laid flat in the plane facing the default rig,
/// 1.2 m from it.
fn flat() -> Flat {
    flat_before(StereoRig::default_cell(640, 480).unwrap())
}

/// The same before a rig of `baseline_m` (the default is 12 cm).
fn flat_with_baseline(baseline_m: Real) -> Flat {
    let spec = drape_camera::StereoRigSpec {
        baseline_m,
        ..drape_camera::StereoRigSpec::default()
    };
    let rig = StereoRig::looking_at(
        &spec,
        &Point3::from(drape_camera::DEFAULT_CELL_RIG_CENTRE),
        &Point3::from(drape_camera::DEFAULT_CELL_TARGET),
        &Vector3::z(),
    )
    .unwrap();
    flat_before(rig)
}

fn flat_before(rig: StereoRig) -> Flat {
    let model = GarmentModel::build(&GarmentSpec::with_defaults(Style::Pullover)).unwrap();
    let camera = rig.left().world_from_camera();
    let right = camera.rotation * Vector3::x();
    let up = -(camera.rotation * Vector3::y());
    let normal = -(camera.rotation * Vector3::z());
    let centre = rig.left().centre_in_world() - normal * 1.2;
    let middle = model.nodes[4];
    let truth = model
        .nodes
        .iter()
        .map(|p| centre + right * (p.x - middle.x) + up * (p.y - middle.y))
        .collect();
    Flat {
        rig,
        model,
        truth,
        right,
        up,
        normal,
    }
}

/// A shape's silhouette in both views.
fn regions(rig: &StereoRig, points: &[Point3], triangles: &[[usize; 3]]) -> [Mask; 2] {
    [rig.left(), rig.right()].map(|camera| {
        let px: Vec<Point2> = points.iter().map(|p| camera.project(p).unwrap()).collect();
        let depth: Vec<Real> = points
            .iter()
            .map(|p| (camera.camera_from_world() * p).z)
            .collect();
        let (w, h) = camera.image_size();
        rasterize(w as usize, h as usize, &px, &depth, triangles).mask
    })
}

/// The outline pixel of `mask` nearest `p`, as the estimate's step 5 picks
/// the next point.
fn nearest_outline_pixel(mask: &Mask, p: Point2) -> Point2 {
    let (u, v) = drape_estimate::region::boundary_pixels(mask)
        .into_iter()
        .min_by(|a, b| {
            let d = |q: &(usize, usize)| (Point2::new(q.0 as Real, q.1 as Real) - p).norm();
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    Point2::new(u as Real, v as Real)
}

/// The plan for the garment seen as `seen` (world frame), when the
/// estimate decided a state whose shape placed at the grip is `model_shape`
/// (as simulated) and named the left shoulder in both views.
fn plan(flat: &Flat, seen: &[Point3], model_shape: &[Point3], params: &GraspParams) -> GraspPlan {
    let (look, estimate, set) = inputs(flat, seen, model_shape);
    plan_grasp(&look, &estimate, &set, &flat.model, params).unwrap()
}

/// What [`plan`] plans from: the look, the estimate and the prediction set.
fn inputs(
    flat: &Flat,
    seen: &[Point3],
    model_shape: &[Point3],
) -> (Observation, StateEstimate, PredictionSet) {
    let grip = Pose::translation(seen[HELD - 1].x, seen[HELD - 1].y, seen[HELD - 1].z);
    let nodes = model_shape.iter().map(|p| grip.inverse() * p).collect();
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let set = PredictionSet {
        garment: spec,
        states: vec![PredictedState {
            held: HoldSpec::Node(NodeId(HELD as u32)),
            nodes,
            surface: None,
            share: 1.0,
            diagnostics: SolveDiagnostics {
                iterations: 1,
                final_iterations: 1,
                residual_relative: 0.0,
                converged: true,
            },
        }],
    };
    let regions = regions(&flat.rig, seen, &flat.model.triangles);
    // The estimate's next point: the outline pixel nearest the adjusted
    // model's target, which adjustment brings to where the cloth's is.
    let target = seen[TARGET as usize - 1];
    let pixels = [0, 1].map(|k| {
        let camera = [flat.rig.left(), flat.rig.right()][k];
        Some(nearest_outline_pixel(
            &regions[k],
            camera.project(&target).unwrap(),
        ))
    });
    let view = ViewEstimate {
        grip_px: None,
        region_pixels: 0,
        no_region: None,
        candidates: Vec::new(),
        chosen: None,
    };
    let estimate = StateEstimate {
        procedure: Procedure::Extended,
        views: [view.clone(), view],
        further_looks: Vec::new(),
        decision: Decision {
            chosen: Some(Chosen {
                index: 0,
                held: HoldSpec::Node(NodeId(HELD as u32)),
                mirror: Mirror::AsSimulated,
                next: Some(NextTarget::Agreed(SeenPoint {
                    kind: PointKind::TargetPart {
                        part: "left_shoulder".into(),
                        node: NodeId(TARGET),
                    },
                    pixels,
                })),
            }),
            confidence: 0.9,
            reason: "constructed".into(),
        },
        shape: None,
        regions: regions.map(Some),
    };
    let images = [0, 1].map(|_| RgbImage::new(640, 480));
    let look = Observation::new(images, flat.rig.clone(), grip).unwrap();
    (look, estimate, set)
}

fn assert_orthonormal_right_handed(frame: &Frame) {
    let [x, y, z] = [0, 1, 2].map(|k| frame.axis(k));
    for (a, b) in [(x, y), (y, z), (z, x)] {
        assert!(a.dot(&b).abs() < 1e-9, "{a} · {b}");
    }
    for a in [x, y, z] {
        assert!((a.norm() - 1.0).abs() < 1e-9);
    }
    assert!((x.cross(&y) - z).norm() < 1e-9, "not right-handed");
    let r = frame.rotation();
    assert!((r * Vector3::z() - z).norm() < 1e-9 && (r * Vector3::y() - y).norm() < 1e-9);
}

/// A turn by `degrees` about the cloth plane's normal.
fn in_plane(flat: &Flat, degrees: Real) -> Rotation {
    Rotation::from_scaled_axis(flat.normal * degrees.to_radians())
}

/// The direction in the cloth's plane perpendicular to the shoulder line
/// 1-2 of `shape`, pointing down.
fn across_shoulder_line(flat: &Flat, shape: &[Point3]) -> Vector3 {
    let along = (shape[1] - shape[0]).normalize();
    let across = flat.normal.cross(&along);
    if across.dot(&flat.up) > 0.0 {
        -across
    } else {
        across
    }
}

fn degrees(a: &Vector3, b: &Vector3) -> Real {
    a.angle(b).to_degrees()
}

/// A model that matches the cloth: the grasp point is the shoulder's corner,
/// Y is the plane's normal towards the cameras, and Z runs down the trunk
/// (1 → 4), perpendicular to the shoulder line.
#[test]
fn a_flat_patch_gives_its_point_normal_and_approach() {
    let flat = flat();
    let plan = plan(&flat, &flat.truth, &flat.truth, &GraspParams::default());
    let point = Point3::from(plan.point_in_world);
    assert!(
        matches!(plan.depth, DepthSource::Stereo { .. }),
        "{:?}",
        plan.depth
    );
    // The regions are whole pixels: each view's outline is placed within
    // half a pixel, and at this rig a pixel of disparity is 2 cm of depth.
    let error = (point - flat.truth[0]).norm();
    assert!(error < 0.02, "grasp point {error} m from the shoulder");
    // The model's approach runs down the trunk (1 → 4); the corrected one
    // perpendicular to the shoulder line seen, which on this coarse outline
    // falls from node 1 to the neckline's node 2.
    for (frame, approach) in [
        (&plan.model_frame, -flat.up),
        (
            &plan.corrected_frame,
            across_shoulder_line(&flat, &flat.truth),
        ),
    ] {
        assert_orthonormal_right_handed(frame);
        assert!(degrees(&frame.axis(1), &flat.normal) < 1.0);
        let off = degrees(&frame.axis(2), &approach);
        assert!(off < 2.0, "approach {off}° off");
    }
    // The origin lies inside the cloth along the approach; the pre-grasp
    // pose outside it, backed off along −Z.
    let origin = Point3::from(plan.world_from_grasp.translation.vector);
    assert!((origin - point - plan.corrected_frame.axis(2) * 0.025).norm() < 1e-9);
    let pre = Point3::from(plan.world_from_pre_grasp.translation.vector);
    assert!(((origin - pre).norm() - 0.10).abs() < 1e-9);
    // Clear of the first gripper at the hem, and the approach from above
    // the shoulder crosses no cloth.
    assert!(plan.checks.clear_of_first_gripper && plan.checks.cloth_in_front_m.is_none());
    // Pixel noise: least across the edge in the image (X along it, Z
    // across), most in depth (Y), where the shoulder line's 12° slope makes
    // the right view's match slide along the nearly parallel epipolar line.
    let [sx, sy, sz] = plan.uncertainty.position_sigma_m.unwrap();
    assert!(
        sz > 0.0 && sz < 0.01 && sx < sy && sy < 0.1,
        "{sx} {sy} {sz}"
    );
}

/// The shoulder line is horizontal in both images of a side-by-side rig,
/// so its two interpretation planes nearly coincide: the correction takes
/// the edge from the left view's plane and the model's cloth plane.
#[test]
fn an_approach_tilted_40_degrees_is_turned_to_the_observed_edge() {
    let flat = flat();
    // The model's shape turned by 40° in the cloth's plane about the shoulder.
    let turn = in_plane(&flat, 40.0);
    let shoulder = flat.truth[0];
    let tilted: Vec<Point3> = flat
        .truth
        .iter()
        .map(|p| shoulder + turn * (p - shoulder))
        .collect();
    let plan = plan(&flat, &flat.truth, &tilted, &GraspParams::default());
    // The model's approach is its own trunk's, turned 40°; the corrected
    // one is perpendicular to the shoulder line seen.
    let approach = across_shoulder_line(&flat, &flat.truth);
    let before = degrees(&plan.model_frame.axis(2), &(turn * -flat.up));
    let after = degrees(&plan.corrected_frame.axis(2), &approach);
    assert!(before < 1.0, "model approach {before}° off its trunk");
    let off = degrees(&plan.model_frame.axis(2), &approach);
    assert!(
        off > 25.0,
        "the model's approach is only {off}° off the edge's"
    );
    assert!(after < 2.0, "corrected approach {after}° off");
    assert!(
        matches!(
            plan.correction.source,
            CorrectionSource::LeftViewAndModel { .. }
        ),
        "{:?}",
        plan.correction
    );
    assert_orthonormal_right_handed(&plan.corrected_frame);
}

/// A slanted shoulder line is seen differently by the two cameras of a
/// wide rig, and the two views alone give the edge. (At the default 12 cm
/// baseline and 1.2 m the two planes are at most 6° apart: the left view
/// and the model's cloth plane give it there.)
#[test]
fn a_slanted_edge_is_triangulated_from_both_views_of_a_wide_rig() {
    let flat = flat_with_baseline(0.3);
    // The whole cloth turned 60° in its plane: the shoulder line slants.
    let turn = in_plane(&flat, -60.0);
    let centre = flat.truth[4];
    let seen: Vec<Point3> = flat
        .truth
        .iter()
        .map(|p| centre + turn * (p - centre))
        .collect();
    let true_approach = turn * across_shoulder_line(&flat, &flat.truth);
    // The model hangs 25° off that in the cloth's plane.
    let off = in_plane(&flat, 25.0);
    let model: Vec<Point3> = seen.iter().map(|p| seen[0] + off * (p - seen[0])).collect();
    let plan = plan(&flat, &seen, &model, &GraspParams::default());
    assert!(
        matches!(plan.correction.source, CorrectionSource::BothViews { .. }),
        "{:?}",
        plan.correction
    );
    let before = degrees(&plan.model_frame.axis(2), &true_approach);
    let after = degrees(&plan.corrected_frame.axis(2), &true_approach);
    assert!(
        before > 20.0 && after < 3.0,
        "approach {before}° → {after}°"
    );
}

/// Of the state and its depth mirror, the one whose shoulder lies nearer the
/// triangulated point is kept.
#[test]
fn the_mirror_nearer_the_triangulated_point_is_kept() {
    let flat = flat();
    // The cloth turned 35° about the vertical through the grip: its mirror
    // (y → −y in the grip frame) is turned the other way, 30 cm deeper at
    // the shoulder.
    let grip = flat.truth[HELD - 1];
    let turn = Rotation::from_axis_angle(&Vector3::z_axis(), 35f64.to_radians());
    let turned: Vec<Point3> = flat
        .truth
        .iter()
        .map(|p| grip + turn * (p - grip))
        .collect();
    let depth_mirror: Vec<Point3> = turned
        .iter()
        .map(|p| Point3::new(p.x, 2.0 * grip.y - p.y, p.z))
        .collect();
    let kept = plan(&flat, &turned, &turned, &GraspParams::default());
    assert!(kept.mirror.kept == Mirror::AsSimulated && !kept.mirror.changed);
    let flipped = plan(&flat, &depth_mirror, &turned, &GraspParams::default());
    assert!(
        flipped.mirror.kept == Mirror::DepthMirror && flipped.mirror.changed,
        "{:?}",
        flipped.mirror
    );
    let m = flipped.mirror;
    assert!(m.distance_m < 0.03 && m.other_distance_m > 0.2, "{m:?}");
}

/// With too little outline beside the point to fit a line, the model frame
/// is kept and the plan says why.
#[test]
fn no_outline_keeps_the_model_frame_and_says_so() {
    let flat = flat();
    let params = GraspParams {
        edge_reach_m: 0.001,
        ..GraspParams::default()
    };
    let plan = plan(&flat, &flat.truth, &flat.truth, &params);
    match &plan.correction.source {
        CorrectionSource::None { why } => assert!(why.contains("outline pixels"), "{why}"),
        other => panic!("corrected with {other:?}"),
    }
    assert_eq!(plan.corrected_frame, plan.model_frame);
    assert_eq!(plan.correction.turned_deg, 0.0);
}

/// The goal is parallel to the first gripper, level with it, and as far
/// from it, across the view, as the grasp point is.
#[test]
fn the_goal_is_parallel_to_the_first_gripper_at_the_targets_distance() {
    let flat = flat();
    let plan = plan(&flat, &flat.truth, &flat.truth, &GraspParams::default());
    let grip = flat.truth[HELD - 1];
    let goal = Point3::from(plan.world_from_goal.translation.vector);
    let distance = (Point3::from(plan.point_in_world) - grip).norm();
    assert!(((goal - grip).norm() - distance).abs() < 1e-9);
    assert!((goal.z - grip.z).abs() < 1e-9);
    let view = flat.rig.left().optical_axis_in_world().vector();
    assert!((goal - grip).dot(&view).abs() < 1e-9);
    assert!(
        plan.world_from_goal
            .rotation
            .angle_to(&Rotation::identity())
            < 1e-12
    );
    // On the shoulder's side of the hem corner.
    assert!((goal - grip).dot(&flat.right) * (flat.truth[0] - grip).dot(&flat.right) > 0.0);
}

/// An estimate the plan cannot act on is refused, saying why.
#[test]
fn estimates_without_a_graspable_next_point_are_refused() {
    let flat = flat();
    let (look, estimate, set) = inputs(&flat, &flat.truth, &flat.truth);
    let params = GraspParams::default();
    let plan_of = |estimate: &StateEstimate| {
        plan_grasp(&look, estimate, &set, &flat.model, &params).map(|_| ())
    };
    assert_eq!(plan_of(&estimate), Ok(()));
    let with_next = |next: Option<NextTarget>| {
        let mut e = estimate.clone();
        e.decision.chosen.as_mut().unwrap().next = next;
        e
    };
    assert_eq!(plan_of(&with_next(None)), Err(GraspError::NoNextPoint));
    let point = |kind: PointKind| drape_estimate::NextPoint {
        pixel: Point2::new(100.0, 100.0),
        kind,
    };
    let disagree = NextTarget::Disagree {
        left: point(PointKind::LowestPoint),
        right: point(PointKind::TargetPart {
            part: "left_shoulder".into(),
            node: NodeId(1),
        }),
    };
    match plan_of(&with_next(Some(disagree))) {
        Err(GraspError::ViewsDisagree { left, right }) => {
            assert_eq!(
                (left.as_str(), right.as_str()),
                ("the lowest point", "left_shoulder")
            )
        }
        other => panic!("{other:?}"),
    }
    let outside = NextTarget::Agreed(SeenPoint {
        kind: PointKind::LowestPoint,
        pixels: [Some(Point2::new(700.0, 10.0)), None],
    });
    assert!(matches!(
        plan_of(&with_next(Some(outside))),
        Err(GraspError::OutsideImage { width: 640, .. })
    ));
    let mut other_set = estimate.clone();
    other_set.decision.chosen.as_mut().unwrap().index = 7;
    assert_eq!(
        plan_of(&other_set),
        Err(GraspError::UnknownState {
            index: 7,
            states: 1
        })
    );
    let mut no_region = estimate.clone();
    no_region.regions[1] = None;
    assert_eq!(plan_of(&no_region), Err(GraspError::NoRegion("right")));
    let mut undecided = estimate;
    undecided.decision.chosen = None;
    assert!(matches!(
        plan_of(&undecided),
        Err(GraspError::NoDecision(_))
    ));
}
