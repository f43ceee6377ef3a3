//! Each step of Section IV on constructed cases with known answers, and the
//! whole estimate on synthetic stereo pairs of known state.

use drape_camera::{StereoRig, StereoRigSpec};
use drape_estimate::adjustment::adjust_appearance;
use drape_estimate::consistency::contour_consistency;
use drape_estimate::next_point::next_point;
use drape_estimate::ranking::{hold_posterior, overlap_ratio, rank_candidates};
use drape_estimate::selection::select_by_length;
use drape_estimate::synthesis::synthesise;
use drape_estimate::{
    Adjustment, Appearance, Candidate, CoverageCounter, Decision, Dropped, EstimateParams,
    NextPoint, NextTarget, Observation, PackedMask, PointKind, Procedure, ViewEstimate,
    appearance::project_state, region,
};
use drape_garment::{GarmentModel, HoldSpec, NodeId};
use drape_geom::{Point2, Point3, Pose, Rotation, Vector3};
use drape_imaging::{Mask, rasterize};
use drape_predict::{Mirror, PredictionSet, Surface};
use image::RgbImage;

mod common;

use common::{BACKGROUND, CLOTH, estimate, pullover};

/// The grip 1.55 m up in front of the default cell rig, its cloth normal
/// (+Y) pointing away from the cameras, fingers down.
fn world_from_grip() -> Pose {
    let rotation = Rotation::from_basis_unchecked(&[-Vector3::x(), Vector3::y(), -Vector3::z()]);
    Pose::from_parts(Vector3::new(0.0, 0.0, 1.55).into(), rotation)
}

/// The default cell's rig, moved back to 2.4 m so that a pullover held
/// at a cuff fits in the images.
fn rig() -> StereoRig {
    StereoRig::looking_at(
        &StereoRigSpec::default(),
        &Point3::new(0.0, -2.4, 0.95),
        &Point3::new(0.0, 0.0, 0.95),
        &Vector3::z(),
    )
    .unwrap()
}

/// An image of `appearance` in the garment colour on the background.
fn render(appearance: &Appearance, triangles: &[[usize; 3]]) -> (RgbImage, Mask) {
    let raster = rasterize(
        640,
        480,
        &appearance.nodes_px,
        &appearance.depth_m,
        triangles,
    );
    let image = RgbImage::from_fn(640, 480, |u, v| {
        if raster.mask.get(u as usize, v as usize) {
            CLOTH
        } else {
            BACKGROUND
        }
    });
    (image, raster.mask)
}

fn observation_of(state: usize, mirror: Mirror) -> Observation {
    let (model, set) = pullover();
    let rig = rig();
    let images = [rig.left(), rig.right()].map(|camera| {
        let appearance =
            project_state(camera, &set.states[state], &world_from_grip(), mirror).unwrap();
        render(&appearance, &model.triangles).0
    });
    Observation::new(images, rig, world_from_grip()).unwrap()
}

#[test]
fn a_model_that_matches_the_observation_exactly_has_r_2() {
    let (model, set) = pullover();
    let camera = rig().left().clone();
    let appearance = project_state(
        &camera,
        &set.states[9],
        &world_from_grip(),
        Mirror::AsSimulated,
    )
    .unwrap();
    let mut counter = CoverageCounter::new(640, 480);
    let mask = counter.mask(&appearance, &model.triangles);
    let r = overlap_ratio(
        &mut counter,
        &appearance,
        &model.triangles,
        &PackedMask::new(&mask),
    );
    assert_eq!(r, 2.0);
    // The counter covers what the rasteriser covers, give or take the
    // pixel centres exactly on an outer edge.
    let (_, rasterised) = render(&appearance, &model.triangles);
    let common = rasterised.intersection_count(&mask);
    assert_eq!(common, rasterised.count());
    assert!(common as f64 >= 0.99 * mask.count() as f64);
    // Disjoint: R = 0; partly overlapping: in between.
    let moved = |shift_px| {
        appearance.adjusted(
            &Adjustment {
                shift_px,
                ..Adjustment::NONE
            },
            320.0,
        )
    };
    let far = overlap_ratio(
        &mut counter,
        &moved(1000.0),
        &model.triangles,
        &PackedMask::new(&mask),
    );
    assert_eq!(far, 0.0);
    let partial = overlap_ratio(
        &mut counter,
        &moved(30.0),
        &model.triangles,
        &PackedMask::new(&mask),
    );
    assert!(partial > 0.0 && partial < 2.0, "{partial}");
}

/// `set` with each state's surface its nodes spread sideways by `spread`
/// (the grip frame's x), over the model's triangles: a surface that differs
/// from what the nodes' triangles draw.
fn with_spread_surfaces(set: &PredictionSet, model: &GarmentModel, spread: f64) -> PredictionSet {
    let mut set = set.clone();
    for state in &mut set.states {
        state.surface = Some(Surface {
            vertices: state
                .nodes
                .iter()
                .map(|p| Point3::new(spread * p.x, p.y, p.z))
                .collect(),
            triangles: model.triangles.clone(),
        });
    }
    set
}

/// State `index` of `set` painted in both cameras, held at
/// [`world_from_grip`].
fn painted(set: &PredictionSet, index: usize) -> Observation {
    let (model, _) = pullover();
    drape_estimate::overlay::synthetic_observation(
        &rig(),
        set,
        model,
        world_from_grip(),
        index,
        Mirror::AsSimulated,
        CLOTH,
        BACKGROUND,
    )
    .unwrap()
}

#[test]
fn a_state_with_a_surface_is_drawn_from_its_surface() {
    let (model, set) = pullover();
    let set = with_spread_surfaces(set, model, 1.5);
    let state = &set.states[9];
    let camera = rig().left().clone();
    let appearance =
        project_state(&camera, state, &world_from_grip(), Mirror::AsSimulated).unwrap();
    // The nodes first, then the surface's vertices.
    assert_eq!(appearance.nodes_px.len(), 2 * model.nodes.len());
    let drawn = state.drawn_triangles(&model.triangles);
    let mut counter = CoverageCounter::new(640, 480);
    let surface = counter.mask(&appearance, &drawn);
    let r = |triangles: &[[usize; 3]], counter: &mut CoverageCounter| {
        overlap_ratio(counter, &appearance, triangles, &PackedMask::new(&surface))
    };
    assert_eq!(r(&drawn, &mut counter), 2.0);
    // The nodes' own triangles draw a narrower garment, which matches the
    // surface's silhouette far less well.
    let nodes_only = r(&model.triangles, &mut counter);
    assert!(nodes_only < 1.85 && nodes_only > 1.0, "R = {nodes_only}");
    // The depth mirror mirrors the surface with the nodes: under the
    // mirror's own projection it matches itself exactly again.
    let mirror = project_state(&camera, state, &world_from_grip(), Mirror::DepthMirror).unwrap();
    let mirror_mask = counter.mask(&mirror, &drawn);
    let mirror_r = overlap_ratio(
        &mut counter,
        &mirror,
        &drawn,
        &PackedMask::new(&mirror_mask),
    );
    assert_eq!(mirror_r, 2.0);
    for (p, q) in state.place_drawn(&world_from_grip(), Mirror::DepthMirror)[model.nodes.len()..]
        .iter()
        .zip(state.surface.as_ref().unwrap().vertices.iter())
    {
        let back = world_from_grip().inverse() * p;
        assert!((back - Point3::new(q.x, -q.y, q.z)).norm() < 1e-12);
    }
}

#[test]
fn synthetic_pairs_drawn_from_surfaces_are_recognised() {
    let (model, set) = pullover();
    let set = with_spread_surfaces(set, model, 1.4);
    for state in [0, 9, 11] {
        let observation = painted(&set, state);
        let result = estimate(&observation, &set, model, &EstimateParams::default()).unwrap();
        let held = set.states[state].held;
        assert_eq!(
            result.decision.chosen.as_ref().map(|c| c.held),
            Some(held),
            "{:?}",
            result.decision
        );
        let best = &result.views[0].candidates[0];
        assert!(best.r > 1.9, "{held}: R = {}", best.r);
    }
}

/// The holding point's pixel and a state's appearance in the left camera.
fn left_view_of_state(state: usize) -> (Point2, Appearance) {
    let (_, set) = pullover();
    let camera = rig().left().clone();
    let grip = camera
        .project(&(world_from_grip() * Point3::origin()))
        .unwrap();
    let appearance = project_state(
        &camera,
        &set.states[state],
        &world_from_grip(),
        Mirror::AsSimulated,
    )
    .unwrap();
    (grip, appearance)
}

#[test]
fn translation_and_width_ratios_recover_a_known_distortion() {
    let (grip, model) = left_view_of_state(0);
    let truth = Adjustment {
        shift_px: -23.0,
        width_ratio_left: 0.7,
        width_ratio_right: 1.3,
    };
    // The observation is the model with its lower part cut by 23 px and its
    // halves narrowed and widened: shorter, so the model must move up.
    let observed = model.adjusted(
        &Adjustment {
            shift_px: 0.0,
            ..truth
        },
        grip.x,
    );
    let (low, left, right) = observed.extent();
    let observed_length = low - grip.y - 23.0;
    let found = adjust_appearance(&model, grip, observed_length, false, left, right);
    approx::assert_relative_eq!(found.shift_px, truth.shift_px, epsilon = 1e-9);
    approx::assert_relative_eq!(
        found.width_ratio_left,
        truth.width_ratio_left,
        epsilon = 1e-9
    );
    approx::assert_relative_eq!(
        found.width_ratio_right,
        truth.width_ratio_right,
        epsilon = 1e-9
    );
    // A shorter model is not moved down.
    let short = adjust_appearance(&model, grip, (low - grip.y) * 2.0, false, left, right);
    assert_eq!(short.shift_px, 0.0);
}

#[test]
fn selection_drops_clearly_different_lengths_only() {
    let (grip, model) = left_view_of_state(0);
    let length = model.extent().0 - grip.y;
    assert!(select_by_length(&model, grip, length, 0.35, false).1);
    assert!(select_by_length(&model, grip, length * 1.2, 0.35, false).1);
    assert!(!select_by_length(&model, grip, length * 2.0, 0.35, false).1);
    assert!(!select_by_length(&model, grip, length * 0.5, 0.35, false).1);
    // Cut off by the image's bottom edge, the observation is a lower bound:
    // a longer model stays.
    assert!(select_by_length(&model, grip, length * 0.5, 0.35, true).1);
    assert!(!select_by_length(&model, grip, length * 2.0, 0.35, true).1);
}

/// A square of four triangles (nodes 0-3 corners, 4 centre) as a tiny model.
fn square(extra: Point2) -> (Appearance, Vec<[usize; 3]>) {
    let nodes_px = vec![
        Point2::new(100.0, 100.0),
        Point2::new(200.0, 100.0),
        Point2::new(200.0, 200.0),
        Point2::new(100.0, 200.0),
        Point2::new(150.0, 150.0),
        extra,
    ];
    let triangles = vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
    (
        Appearance {
            depth_m: vec![1.0; nodes_px.len()],
            nodes_px,
        },
        triangles,
    )
}

#[test]
fn a_concave_or_overlapped_target_is_not_chosen() {
    let observed = Mask::from_fn(640, 480, |u, v| {
        (100..=200).contains(&u) && (100..=200).contains(&v)
    });
    let boundary = region::boundary_pixels(&observed);
    let next = |appearance: &Appearance, triangles: &[[usize; 3]], targets: &[(String, usize)]| {
        next_point(appearance, &observed, &boundary, targets, triangles, 5.0)
    };
    // Node 1, a corner on the hull and under no other cloth: chosen, snapped
    // to the observed edge nearest it.
    let (sq, tris) = square(Point2::new(400.0, 400.0));
    let corner = next(&sq, &tris, &[("corner".into(), 1)]).unwrap();
    assert_eq!(
        corner.kind,
        PointKind::TargetPart {
            part: "corner".into(),
            node: NodeId(2)
        }
    );
    assert_eq!(corner.pixel, Point2::new(200.0, 100.0));
    // Node 4 is the centre: concave (deep inside the hull) and overlapped
    // by the triangles it is not a corner of? It is a corner of all four, so
    // only concavity excludes it: the lowest point is indicated.
    let centre = next(&sq, &tris, &[("centre".into(), 4)]).unwrap();
    assert_eq!(centre.kind, PointKind::LowestPoint);
    assert_eq!(centre.pixel[1], 200.0);
    // Node 5 lies on the hull but inside triangle 0-1-4 seen from the front:
    // overlapped, not chosen; the other target is.
    let (over, tris) = square(Point2::new(150.0, 110.0));
    let mut hull_nodes = over.clone();
    hull_nodes.nodes_px[5] = Point2::new(150.0, 110.0);
    assert!(hull_nodes.overlapped(5, &tris));
    let choice = next(
        &hull_nodes,
        &tris,
        &[("hidden".into(), 5), ("corner".into(), 3)],
    )
    .unwrap();
    assert_eq!(
        choice.kind,
        PointKind::TargetPart {
            part: "corner".into(),
            node: NodeId(4)
        }
    );
}

#[test]
fn contour_consistency_compares_the_silhouettes_near_the_point() {
    let a = Mask::from_fn(100, 100, |u, _| u < 50);
    let b = Mask::from_fn(100, 100, |u, _| u < 50);
    let c = Mask::from_fn(100, 100, |u, _| u >= 50);
    let point = NextPoint {
        pixel: Point2::new(49.0, 50.0),
        kind: PointKind::LowestPoint,
    };
    let same = contour_consistency(&a, &b, &point, 10.0, 0.5);
    assert_eq!((same.iou, same.consistent), (1.0, true));
    let opposite = contour_consistency(&a, &c, &point, 10.0, 0.5);
    assert_eq!((opposite.iou, opposite.consistent), (0.0, false));
}

#[test]
fn the_observed_region_is_the_cloth_under_the_grip() {
    let observation = observation_of(9, Mirror::AsSimulated);
    let (model, set) = pullover();
    let camera = observation.rig().left();
    let appearance = project_state(
        camera,
        &set.states[9],
        observation.world_from_grip(),
        Mirror::AsSimulated,
    )
    .unwrap();
    let (_, truth) = render(&appearance, &model.triangles);
    let grip = camera
        .project(&(observation.world_from_grip() * drape_geom::Point3::origin()))
        .unwrap();
    let found =
        region::observed_region(&observation.images()[0], grip, &Default::default()).unwrap();
    // The region is the rendered cloth's component under the grip.
    let expected = region::component_containing(
        &truth,
        grip.x.round() as usize,
        (grip.y + 0.03 * 480.0).round() as usize,
    );
    assert_eq!(found.intersection_count(&expected), expected.count());
    assert!(found.count() <= truth.count());
    // A grip above an empty image finds nothing, and says so.
    let blank = RgbImage::from_pixel(640, 480, BACKGROUND);
    let none = region::observed_region(&blank, Point2::new(320.0, 100.0), &Default::default());
    assert!(none.is_err());
}

#[test]
fn synthetic_pairs_of_known_state_are_recognised() {
    let (model, set) = pullover();
    for (state, mirror) in [
        (0, Mirror::AsSimulated),
        (9, Mirror::AsSimulated),
        (14, Mirror::DepthMirror),
        (11, Mirror::AsSimulated),
    ] {
        let observation = observation_of(state, mirror);
        let result = estimate(&observation, set, model, &EstimateParams::default()).unwrap();
        let held = &set.states[state].held;
        assert_eq!(
            result.decision.chosen.as_ref().map(|c| c.held),
            Some(*held),
            "{:?}",
            result.decision
        );
        let best = &result.views[0].candidates[0];
        assert!(best.r > 1.9, "{held}: R = {}", best.r);
        assert!(result.decision.confidence > 0.5, "{:?}", result.decision);
    }
    assert_eq!(set.states[0].held, HoldSpec::Node(NodeId(1)));
    // Held at the left shoulder, the next part is the right one, never the
    // part the first gripper already holds.
    let result = estimate(
        &observation_of(0, Mirror::AsSimulated),
        set,
        model,
        &EstimateParams::default(),
    )
    .unwrap();
    let next = result.decision.chosen.as_ref().and_then(|c| c.next.clone());
    let next = next.expect("a next point");
    for point in (0..2).filter_map(|k| next.in_view(k)) {
        assert_ne!(
            point.kind,
            PointKind::TargetPart {
                part: "left_shoulder".into(),
                node: NodeId(1)
            }
        );
    }
}

#[test]
fn a_view_that_sees_the_garment_shorter_takes_the_other_views_length() {
    // The left image loses the lowest fifth of the garment (as a part seen
    // edge-on can vanish in one view): by its own length the true state is
    // 1.25 times too long there, beyond step 2's tolerance. The right
    // camera has a 15 % longer lens, so its length must be scaled.
    let (model, set) = pullover();
    let state = 9;
    let observation = observation_of(state, Mirror::AsSimulated);
    let right = observation.rig().right();
    let longer = drape_camera::Intrinsics {
        fx: 1.15 * right.intrinsics().fx,
        fy: 1.15 * right.intrinsics().fy,
        ..*right.intrinsics()
    };
    let right =
        drape_camera::Camera::new(longer, *right.distortion(), *right.world_from_camera()).unwrap();
    let rig = StereoRig::from_cameras(observation.rig().left().clone(), right).unwrap();
    let appearance = project_state(
        rig.right(),
        &set.states[state],
        &world_from_grip(),
        Mirror::AsSimulated,
    )
    .unwrap();
    let right_image = render(&appearance, &model.triangles).0;
    let grip_v = rig.left().project(&Point3::new(0.0, 0.0, 1.55)).unwrap().y;
    let [mut image, _] = observation.images().clone();
    let low = (0..image.height())
        .rev()
        .find(|&v| (0..image.width()).any(|u| *image.get_pixel(u, v) == CLOTH))
        .unwrap() as f64;
    let cut = grip_v + 0.8 * (low - grip_v);
    for (_, v, pixel) in image.enumerate_pixels_mut() {
        if v as f64 > cut {
            *pixel = BACKGROUND;
        }
    }
    let observation = Observation::new([image, right_image], rig, world_from_grip()).unwrap();
    let true_state_left = |procedure| {
        let params = EstimateParams {
            procedure,
            ..EstimateParams::default()
        };
        let result = estimate(&observation, set, model, &params).unwrap();
        result.views[0]
            .candidates
            .iter()
            .find(|c| c.index == state && c.mirror == Mirror::AsSimulated)
            .cloned()
            .unwrap()
    };
    // The paper's procedure takes each view's own length.
    let paper = true_state_left(Procedure::Paper);
    assert!(paper.dropped.is_some(), "{paper:?}");
    assert!(
        (paper.length_ratio.unwrap() - 1.25).abs() < 0.03,
        "{paper:?}"
    );
    // The extended one the longer of the two views'.
    let extended = true_state_left(Procedure::Extended);
    assert!(extended.dropped.is_none(), "{extended:?}");
    assert!(
        (extended.length_ratio.unwrap() - 1.0).abs() < 0.03,
        "{extended:?}"
    );
}

#[test]
fn a_failed_consistency_check_moves_to_the_next_candidate() {
    let (model, set) = pullover();
    let observation = observation_of(9, Mirror::AsSimulated);
    // An impossible threshold: every candidate the check may try fails, in
    // rank order, and none is chosen.
    let params = EstimateParams {
        consistency_min_iou: 1.01,
        procedure: Procedure::Paper,
        ..Default::default()
    };
    let result = estimate(&observation, set, model, &params).unwrap();
    for view in &result.views {
        assert_eq!(view.chosen, None);
        let tried: Vec<_> = view
            .candidates
            .iter()
            .filter(|c| c.consistency.is_some())
            .collect();
        assert_eq!(tried.len(), params.consistency_tries);
        assert!(
            tried
                .iter()
                .all(|c| matches!(c.dropped, Some(Dropped::Inconsistent { .. })))
        );
    }
    assert_eq!(result.decision.chosen, None);
}

/// Three states: node 3, the midpoint of its edge to node 6 (half an edge
/// away) and node 10 (far).
fn three_holds() -> PredictionSet {
    let (_, set) = pullover();
    let mut set = set.clone();
    set.states.truncate(3);
    set.states[0].held = HoldSpec::Node(NodeId(3));
    set.states[1].held = HoldSpec::Mid(NodeId(3), NodeId(6));
    set.states[2].held = HoldSpec::Node(NodeId(10));
    // Each the one shape of its hold.
    for state in &mut set.states {
        state.share = 1.0;
    }
    set
}

/// A view of [`three_holds`] whose candidates have overlap ratios `r`.
fn view_of(set: &PredictionSet, r: [f64; 3], chosen: Option<usize>) -> ViewEstimate {
    ViewEstimate {
        grip_px: Some(Point2::new(320.0, 100.0)),
        region_pixels: 1000,
        no_region: None,
        candidates: (0..3)
            .map(|index| Candidate {
                length_ratio: Some(1.0),
                r: r[index],
                ..Candidate::unscored(index, set.states[index].held, Mirror::AsSimulated)
            })
            .collect(),
        chosen,
    }
}

/// Step 7 on two views, with their posterior.
fn decide(views: &[ViewEstimate; 2], set: &PredictionSet, params: &EstimateParams) -> Decision {
    let posterior = hold_posterior([&views[0], &views[1]], &[], set, params);
    synthesise(views, &[], &posterior, set, params)
}

#[test]
fn views_naming_different_next_points_say_so_in_the_decision() {
    let set = three_holds();
    let params = EstimateParams::default();
    let shoulder = PointKind::TargetPart {
        part: "left_shoulder".into(),
        node: NodeId(1),
    };
    let views_with = |right: PointKind| {
        let mut views = [0, 1].map(|_| view_of(&set, [1.8, 1.0, 1.6], Some(0)));
        views[0].candidates[0].next_point = Some(NextPoint {
            pixel: Point2::new(300.0, 400.0),
            kind: PointKind::LowestPoint,
        });
        views[1].candidates[0].next_point = Some(NextPoint {
            pixel: Point2::new(280.0, 150.0),
            kind: right,
        });
        views
    };
    let decision = decide(&views_with(shoulder), &set, &params);
    let next = decision.chosen.as_ref().and_then(|c| c.next.clone());
    assert!(
        matches!(next, Some(NextTarget::Disagree { .. })),
        "{next:?}"
    );
    assert!(
        decision.reason.contains(
            "the views name different next points (left the lowest point, right left_shoulder)"
        ),
        "{}",
        decision.reason
    );
    // Both naming the lowest point: agreed, and the reason says nothing of it.
    let decision = decide(&views_with(PointKind::LowestPoint), &set, &params);
    let next = decision.chosen.as_ref().and_then(|c| c.next.clone());
    assert!(matches!(next, Some(NextTarget::Agreed(_))), "{next:?}");
    assert_eq!(decision.reason, "left and right views agree");
}

#[test]
fn an_observation_no_state_fits_does_not_match_the_garment() {
    let set = three_holds();
    let params = EstimateParams::default();
    // Below the threshold in both views: no decision, and why.
    let low = [0, 1].map(|_| view_of(&set, [1.2, 1.0, 1.1], Some(0)));
    let decision = decide(&low, &set, &params);
    assert!(decision.chosen.is_none());
    assert_eq!(decision.confidence, 0.0);
    assert!(
        decision
            .reason
            .starts_with("does not match this garment: the best overlap ratio R is 1.20"),
        "{}",
        decision.reason
    );
    // A right state's R decides as before.
    let good = [0, 1].map(|_| view_of(&set, [1.6, 1.0, 1.1], Some(0)));
    assert!(decide(&good, &set, &params).chosen.is_some());
}

#[test]
fn the_confidence_is_the_posterior_weight_of_the_holds_the_decision_is_right_for() {
    let set = three_holds();
    let view = |r: [f64; 3]| view_of(&set, r, Some(0));
    let params = EstimateParams::default();
    // Equal R everywhere: node 3 is right for two holds of the three.
    let decision = decide(&[view([1.8; 3]), view([1.8; 3])], &set, &params);
    assert_eq!(
        decision.chosen.map(|c| c.held.to_string()).as_deref(),
        Some("node:3")
    );
    assert!((decision.confidence - 2.0 / 3.0).abs() < 1e-12);
    // R lower by 0.1 and 0.3 per view: softmax weights over the summed R.
    let decision = decide(
        &[view([1.8, 1.7, 1.5]), view([1.8, 1.7, 1.5])],
        &set,
        &params,
    );
    let w = [0.0, -0.2, -0.6].map(|d: f64| (d / params.confidence_temperature).exp());
    let expected = (w[0] + w[1]) / (w[0] + w[1] + w[2]);
    assert!((decision.confidence - expected).abs() < 1e-12);
    assert!(decision.confidence > 2.0 / 3.0);
}

#[test]
fn a_further_look_adds_its_r_and_a_state_it_drops_scores_nothing_there() {
    let set = three_holds();
    let params = EstimateParams::default();
    let t = params.confidence_temperature;
    let first = [
        view_of(&set, [1.8, 1.0, 1.6], None),
        view_of(&set, [1.8, 1.0, 1.6], None),
    ];
    // The further look rules out node 3 by its length and sees node 10
    // well.
    let mut turned = view_of(&set, [0.0, 1.0, 1.9], None);
    turned.candidates[0].dropped = Some(Dropped::Length { ratio: 0.5 });
    let further = [turned.clone(), turned];
    let posterior = hold_posterior([&first[0], &first[1]], &[further], &set, &params);
    // Summed R: node 3 3.6 + 0, the midpoint 2.0 + 2.0, node 10 3.2 + 3.8.
    let w = [3.6, 4.0, 7.0].map(|r: f64| ((r - 7.0) / t).exp());
    let total: f64 = w.iter().sum();
    assert!((posterior[0] - (w[0] + w[1]) / total).abs() < 1e-12);
    assert!((posterior[2] - w[2] / total).abs() < 1e-12);
    // A further look that found no region says nothing.
    let mut blind = view_of(&set, [0.0; 3], None);
    blind.candidates.clear();
    let alone = hold_posterior([&first[0], &first[1]], &[], &set, &params);
    let with_blind = hold_posterior(
        [&first[0], &first[1]],
        &[[blind.clone(), blind]],
        &set,
        &params,
    );
    assert_eq!(alone, with_blind);
}

#[test]
fn the_extended_procedure_waives_the_check_at_the_lowest_point_of_a_surface_only() {
    let (model, set) = pullover();
    let surfaces = with_spread_surfaces(set, model, 1.0);
    // An impossible threshold: every check fails unless waived. The one
    // target is the part held in state 0: its candidates have the lowest
    // point to hold next.
    let strict = |procedure| EstimateParams {
        consistency_min_iou: 1.01,
        procedure,
        targets: Some(vec!["left_shoulder".into()]),
        ..Default::default()
    };
    let mut waived = 0;
    for state in [0, 9] {
        let observation = painted(&surfaces, state);
        for (set, procedure) in [
            (&surfaces, Procedure::Extended),
            (&surfaces, Procedure::Paper),
            (set, Procedure::Extended),
        ] {
            let result = estimate(&observation, set, model, &strict(procedure)).unwrap();
            for candidate in result.views.iter().flat_map(|v| &v.candidates) {
                let (Some(point), Some(check)) = (&candidate.next_point, candidate.consistency)
                else {
                    continue;
                };
                let waivable = procedure == Procedure::Extended
                    && point.kind == PointKind::LowestPoint
                    && set.states[candidate.index].surface.is_some();
                assert_eq!(check.waived, waivable, "{candidate:?}");
                assert_eq!(check.consistent, waivable, "{candidate:?}");
                waived += usize::from(waivable);
            }
        }
    }
    assert!(waived > 0, "no lowest point among the checked candidates");
}

#[test]
fn the_extended_ranking_prefers_the_hold_most_probably_within_half_an_edge() {
    let set = three_holds();
    let params = EstimateParams::default();
    // Node 10 fits best, by 0.05 per view, but node 3 and the midpoint beside
    // it fit equally well after it: together they are the likelier.
    let r = [1.75, 1.75, 1.8];
    let views = [0, 1].map(|_| view_of(&set, r, None));
    let posterior = hold_posterior([&views[0], &views[1]], &[], &set, &params);
    let w = (-0.1 / params.confidence_temperature).exp();
    let expected = [2.0 * w, 2.0 * w, 1.0].map(|m| m / (2.0 * w + 1.0));
    for (index, mass) in expected.iter().enumerate() {
        assert!((posterior[index] - mass).abs() < 1e-12, "{index}");
    }
    let order = |posterior: &[f64]| {
        let mut candidates = views[0].candidates.clone();
        rank_candidates(&mut candidates, posterior);
        candidates.iter().map(|c| c.index).collect::<Vec<_>>()
    };
    // By the posterior: node 3 and its midpoint (a tie, in set order), then
    // node 10; by R alone (the paper's ranking), node 10 first.
    assert_eq!(order(&posterior), [0, 1, 2]);
    assert_eq!(order(&[]), [2, 0, 1]);
    // A state dropped in one view is left out of the posterior's states, but
    // the holds within half an edge of it still count for it.
    let mut left = view_of(&set, r, None);
    left.candidates[0].dropped = Some(Dropped::Length { ratio: 0.5 });
    let right = view_of(&set, r, None);
    let posterior = hold_posterior([&left, &right], &[], &set, &params);
    assert!((posterior[0] - w / (w + 1.0)).abs() < 1e-12);
    assert!((posterior[2] - 1.0 / (w + 1.0)).abs() < 1e-12);
    // A view that kept no state at all does not veto the other's.
    let mut empty = view_of(&set, r, None);
    for c in &mut empty.candidates {
        c.dropped = Some(Dropped::Length { ratio: 0.5 });
    }
    let posterior = hold_posterior([&empty, &right], &[], &set, &params);
    let w_one = (-0.05 / params.confidence_temperature).exp();
    assert!((posterior[2] - 1.0 / (2.0 * w_one + 1.0)).abs() < 1e-12);
    // When the views choose differently, the extended synthesis takes the
    // likelier hold, and the paper's makes no decision.
    let views = [view_of(&set, r, Some(2)), view_of(&set, r, Some(0))];
    let decision = decide(&views, &set, &params);
    assert_eq!(
        decision.chosen.map(|c| c.held.to_string()).as_deref(),
        Some("node:3")
    );
    assert!((decision.confidence - expected[0]).abs() < 1e-12);
    let paper = EstimateParams {
        procedure: Procedure::Paper,
        ..params
    };
    assert_eq!(decide(&views, &set, &paper).chosen, None);
}

#[test]
fn a_state_whose_edges_lie_off_the_measured_depth_loses_posterior_weight() {
    let set = three_holds();
    let params = EstimateParams::default();
    // Equal R, but node 10's edges lie 5 cm off the stereo depth in the left
    // view, the others' 1 cm: it costs node 10 the weight times 4 cm of R.
    let mut left = view_of(&set, [1.8; 3], None);
    for (c, error) in left.candidates.iter_mut().zip([0.01, 0.01, 0.05]) {
        c.edge_depth_error_m = Some(error);
    }
    let right = view_of(&set, [1.8; 3], None);
    let posterior = hold_posterior([&left, &right], &[], &set, &params);
    let w = (-params.edge_depth_weight * 0.04 / params.confidence_temperature).exp();
    assert!((posterior[2] - w / (2.0 + w)).abs() < 1e-12);
    assert!((posterior[0] - 2.0 / (2.0 + w)).abs() < 1e-12);
    // Without the cue the three are alike again.
    let blind = EstimateParams {
        edge_depth_weight: 0.0,
        ..params
    };
    let posterior = hold_posterior([&left, &right], &[], &set, &blind);
    assert!((posterior[2] - 1.0 / 3.0).abs() < 1e-12);
}

#[test]
fn the_edge_depth_tells_a_state_from_its_depth_mirror() {
    let (model, set) = pullover();
    // Node 10 held: the garment hangs out of its grip plane, so its depth
    // mirror's edges lie centimetres off.
    for mirror in Mirror::BOTH {
        let observation = observation_of(9, mirror);
        let result = estimate(&observation, set, model, &EstimateParams::default()).unwrap();
        let error_of = |m: Mirror| {
            result.views[0]
                .candidates
                .iter()
                .find(|c| c.index == 9 && c.mirror == m)
                .and_then(|c| c.edge_depth_error_m)
                .unwrap()
        };
        let (seen, other) = (error_of(mirror), error_of(mirror.other()));
        assert!(seen + 0.02 < other, "{mirror:?}: {seen} against {other}");
        assert_eq!(result.decision.chosen.as_ref().map(|c| c.index), Some(9));
        assert_eq!(
            result.decision.chosen.as_ref().map(|c| c.mirror),
            Some(mirror)
        );
        // The right view's candidates carry no edge depth; the paper's
        // procedure measures none.
        assert!(
            result.views[1]
                .candidates
                .iter()
                .all(|c| c.edge_depth_error_m.is_none())
        );
        let paper = EstimateParams {
            procedure: Procedure::Paper,
            ..Default::default()
        };
        let result = estimate(&observation, set, model, &paper).unwrap();
        assert!(
            result
                .views
                .iter()
                .flat_map(|v| &v.candidates)
                .all(|c| c.edge_depth_error_m.is_none())
        );
    }
}

#[test]
fn coverage_counted_by_spans_is_the_union_of_the_triangles_pixels() {
    // Three overlapping triangles, one partly off the image, one a sliver,
    // one with a flat top and one with a flat bottom on a pixel row (clear
    // of the others), against a mask of every third column.
    let appearance = Appearance {
        nodes_px: vec![
            Point2::new(10.3, 5.2),
            Point2::new(80.7, 12.9),
            Point2::new(30.1, 70.4),
            Point2::new(60.0, -20.0),
            Point2::new(130.5, 50.5),
            Point2::new(20.0, 40.0),
            Point2::new(40.0, 40.0),
            Point2::new(100.5, 2.0),
            Point2::new(115.0, 2.0),
            Point2::new(108.2, 9.6),
            Point2::new(2.0, 58.0),
            Point2::new(14.0, 58.0),
            Point2::new(6.3, 47.5),
        ],
        depth_m: vec![2.0; 12],
    };
    let triangles = [
        [0, 1, 2],
        [1, 3, 4],
        [2, 4, 0],
        [5, 6, 5],
        [7, 8, 9],
        [10, 11, 12],
    ];
    let (w, h) = (120, 60);
    let observed = Mask::from_fn(w, h, |u, v| u % 3 == 0 && v > 10);
    let mut counter = CoverageCounter::new(w, h);
    let covered = counter.mask(&appearance, &triangles);
    // Pixel by pixel: a centre inside or on a triangle.
    let inside = |u: usize, v: usize| {
        let p = Point2::new(u as f64, v as f64);
        triangles.iter().any(|t| {
            let [a, b, c] = t.map(|i| appearance.nodes_px[i]);
            let area = (b - a).perp(&(c - a));
            let s = [(a, b), (b, c), (c, a)].map(|(x, y)| (y - x).perp(&(p - x)) * area.signum());
            area != 0.0 && s.iter().all(|&s| s >= -1e-9)
        })
    };
    let brute = Mask::from_fn(w, h, inside);
    assert_eq!(covered, brute);
    let (area, overlap) =
        counter.area_and_overlap(&appearance, &triangles, &PackedMask::new(&observed));
    assert_eq!(area, brute.count());
    assert_eq!(overlap, brute.intersection_count(&observed));
    // The buffers are reused: the same count again.
    let again = counter.area_and_overlap(&appearance, &triangles, &PackedMask::new(&observed));
    assert_eq!(again, (area, overlap));
}
