//! The cell's scenes, renderer and actions, and the cell as a live robot
//! cell: observations, the fixed rig, actions.

use drape_camera::{StereoRig, StereoRigSpec};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, NodeId, Style};
use drape_geom::{Point3, Pose, Rotation, Vector3};
use drape_physics::cloth::contact::self_intersections;
use drape_robot::Robot;
use drape_world::render::{RenderParams, Surface, render_view};
use drape_world::scene::{
    SceneParams, look_seed, make_scene, outline_point, render_world, turned_look,
};
use drape_world::{Cell, Hand, World, WorldError, WorldParams};

mod common;

use common::coarse_towel_params;

fn towel() -> GarmentSpec {
    GarmentSpec::with_defaults(Style::Towel)
}

#[test]
fn same_seed_same_bytes_other_seed_other_noise() {
    let params = coarse_towel_params();
    let scene = make_scene(&towel(), HoldSpec::Node(NodeId(1)), &params, 7).unwrap();
    let again = render_world(&scene.world, &scene.rig, &params.render, 7);
    let other = render_world(&scene.world, &scene.rig, &params.render, 8);
    assert_eq!(scene.views[0].rgb, again[0].rgb);
    assert_eq!(scene.views[1].rgb, again[1].rgb);
    assert_ne!(scene.views[0].rgb, other[0].rgb);
    // The noise does not change what is where.
    assert_eq!(scene.views[0].garment_mask, other[0].garment_mask);
    // The whole garment is in both views, and the rig looks along the grip normal.
    for view in &scene.views {
        assert!(view.garment_mask.count() > 500);
    }
    let axis = scene.rig.left().optical_axis_in_world().vector();
    let normal = scene.world_from_grip.rotation * Vector3::y();
    assert!((axis + normal).norm() < 1e-6, "{axis} vs {normal}");
    for p in &scene.world.sim.x {
        let [l, r] = scene.rig.project_in_images(p);
        assert!(l.is_some() && r.is_some(), "vertex {p} outside an image");
    }
    // Truth: the held node is node 1 at distance 0, at the gripper, and
    // the towel hangs clear of the table.
    assert_eq!(scene.truth.held.nearest_node, NodeId(1));
    assert!(!scene.truth.touches_table);
    assert!(scene.truth.lowest_above_table_m > 0.05);
    assert!(scene.truth.held.distance_m < 1e-12);
    let lowest = &scene.truth.lowest;
    let surfaces = scene.truth.parts.iter().map(|p| &p.surface);
    for s in surfaces.chain([lowest]) {
        assert!((s.normal.norm() - 1.0).abs() < 1e-9);
        assert!(s.normal.dot(&s.into_cloth).abs() < 1e-9);
        assert!(s.edge_tangent.dot(&s.into_cloth).abs() < 1e-6);
        assert!(s.edge_tangent.dot(&s.normal).abs() < 1e-6);
    }
    // The lowest point is the lowest vertex, and a grasp there goes up.
    assert!(scene.world.sim.x.iter().all(|p| p.z >= lowest.world.z));
    assert!(lowest.into_cloth.z > 0.0);
}

#[test]
fn rendered_mask_matches_the_projected_mesh() {
    let params = coarse_towel_params();
    let scene = make_scene(&towel(), HoldSpec::Node(NodeId(2)), &params, 1).unwrap();
    let view = &scene.views[0];
    let camera = scene.rig.left();
    // Every projected triangle centroid (inside the image) is garment or
    // occluded by the gripper; every garment pixel lies within the bounding
    // box of the projected mesh.
    let mut inside = 0;
    let (mut lo_u, mut lo_v, mut hi_u, mut hi_v) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in &scene.world.sim.x {
        let px = camera.project_in_image(p).unwrap();
        lo_u = lo_u.min(px.x);
        lo_v = lo_v.min(px.y);
        hi_u = hi_u.max(px.x);
        hi_v = hi_v.max(px.y);
    }
    for t in &scene.world.mesh.triangles {
        let c = Point3::from(
            t.iter()
                .map(|&v| scene.world.sim.x[v].coords)
                .sum::<Vector3>()
                / 3.0,
        );
        let px = camera.project_in_image(&c).unwrap();
        let (u, v) = (px.x.round() as usize, px.y.round() as usize);
        if view.garment_mask.get(u, v) {
            inside += 1;
        }
    }
    assert!(inside as f64 > 0.95 * scene.world.mesh.triangles.len() as f64);
    for v in 0..view.height {
        for u in 0..view.width {
            if view.garment_mask.get(u, v) {
                let (uf, vf) = (u as f64, v as f64);
                assert!(
                    uf >= lo_u - 1.0 && uf <= hi_u + 1.0 && vf >= lo_v - 1.0 && vf <= hi_v + 1.0
                );
            }
        }
    }
}

#[test]
fn depth_is_right_on_a_known_plane() {
    let rig = StereoRig::looking_at(
        &StereoRigSpec::default(),
        &Point3::new(0.0, -2.0, 1.0),
        &Point3::new(0.0, 0.0, 1.0),
        &Vector3::z(),
    )
    .unwrap();
    // A 1 m square in the plane y = 0, facing the rig.
    let square = Surface {
        vertices: vec![
            Point3::new(-0.5, 0.0, 0.5),
            Point3::new(0.5, 0.0, 0.5),
            Point3::new(0.5, 0.0, 1.5),
            Point3::new(-0.5, 0.0, 1.5),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    };
    let view = render_view(rig.left(), &square, &[], &RenderParams::default(), 3);
    for q in [
        Point3::new(0.0, 0.0, 1.0),
        Point3::new(0.3, 0.0, 0.7),
        Point3::new(-0.4, 0.0, 1.4),
    ] {
        let px = rig.left().project_in_image(&q).unwrap();
        let (u, v) = (px.x.round() as usize, px.y.round() as usize);
        // The pixel centre's ray meets the plane at depth 2 m (the plane is
        // parallel to the image plane).
        assert!(view.garment_mask.get(u, v));
        assert!((view.depth_m[v * view.width + u] - 2.0).abs() < 1e-9);
        assert_eq!(view.depth_at(u, v), Some(view.depth_m[v * view.width + u]));
    }
    // No surface: NaN, as a depth image has it, and no depth to look up.
    assert!(view.depth_m[0].is_nan());
    assert_eq!(view.depth_at(0, 0), None);
    assert_eq!(view.depth_at(view.width, 0), None);
    assert!(!view.garment_mask.get(0, 0));
}

#[test]
fn a_grasp_in_empty_air_fails_and_one_on_cloth_holds() {
    let garment = GarmentModel::build(&towel()).unwrap();
    let params = WorldParams {
        edge_m: 0.05,
        ..WorldParams::default()
    };
    let mut world = World::new(garment, &params).unwrap();
    world.hold(HoldSpec::Node(NodeId(1))).unwrap();
    let grip = world.first.clone().unwrap();
    let air = Pose::from_parts(
        (grip.world_from_grip.translation.vector + Vector3::new(0.0, 0.0, 0.5)).into(),
        grip.world_from_grip.rotation,
    );
    let report = world.grasp(&air).unwrap();
    assert!(!report.succeeded && report.caught_vertices.is_empty());
    assert!(world.second.is_none());
    assert!(world.move_gripper(Hand::Second, &air).is_err());
    // On the cloth: at the lowest vertex, jaws closing along its normal.
    let (v, at) = grasp_at_the_lowest_vertex(&world);
    let report = world.grasp(&at).unwrap();
    assert!(report.succeeded && report.caught_vertices.contains(&v));
    assert_eq!(report.distance_to_parts_m.len(), world.garment.parts.len());
    // Jaw vertices follow the gripper exactly after a gradual move.
    let to = Pose::from_parts(
        (at.translation.vector + Vector3::new(0.1, 0.0, 0.2)).into(),
        at.rotation,
    );
    world.move_gripper(Hand::Second, &to).unwrap();
    let second = world.second.clone().unwrap();
    assert_eq!(second.world_from_grip, to);
    for &(v, p_in_grip) in &second.attachment.vertices {
        assert!((world.sim.x[v] - to * p_in_grip).norm() < 1e-12);
    }
    world.release(Hand::Second).unwrap();
    assert!(world.second.is_none());
    assert!(world.release(Hand::Second).is_err());
}

#[test]
fn a_cuff_hold_settles_without_self_penetration() {
    let garment = GarmentModel::build(&GarmentSpec::with_defaults(Style::Pullover)).unwrap();
    let mut world = World::new(garment, &WorldParams::default()).unwrap();
    let report = world.hold(HoldSpec::Node(NodeId(15))).unwrap();
    assert!(report.settle.max_speed_m_s < 0.01, "{:?}", report.settle);
    assert_eq!(
        self_intersections(&world.sim.x, &world.sim.cloth.triangles),
        0
    );
}

/// Holds of the default pullover: each settles (speed and residual
/// criterion), every vertex is in both images of the default cell, and no
/// hold blows up (bounded edge strain). `mid:10-11` used
/// to freeze during the lift (a sleeve vertex found exactly in the plane of
/// the trunk triangle under it got its contact side from rounding noise)
/// and end stretched into a line with a residual of 1.3e8 weights. The
/// strain is that of the edges the cloth moves (an edge between two jaw
/// vertices is held rigid, as the lift left it), and its bound allows for
/// the squeeze at the jaws' rim: an edge there of `mid:10-11`, at 1.5 cm, is
/// 20 % shorter than at rest.
#[test]
fn pullover_holds_stay_in_view_without_exploding() {
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let params = SceneParams::default();
    for hold in [
        "node:10",
        "node:1",
        "node:15",
        "mid:10-11",
        "mid:1-2",
        "mid:13-15",
    ] {
        let hold: HoldSpec = hold.parse().unwrap();
        let scene = make_scene(&spec, hold, &params, 1).unwrap();
        let settle = &scene.hold.settle;
        assert!(settle.settled, "{hold}: unsettled after {settle:?}");
        let (cloth, x) = (&scene.world.sim.cloth, &scene.world.sim.x);
        let held = |v: &usize| scene.hold.jaw_vertices.contains(v);
        let strain = cloth
            .edges()
            .iter()
            .filter(|(a, b)| !(held(a) && held(b)))
            .map(|&(a, b)| {
                ((x[a] - x[b]).norm() / (cloth.rest_uv[a] - cloth.rest_uv[b]).norm() - 1.0).abs()
            })
            .fold(0.0, f64::max);
        assert!(strain < 0.3, "{hold}: max edge strain {strain}");
        for p in &scene.world.sim.x {
            let [l, r] = scene.rig.project_in_images(p);
            assert!(
                l.is_some() && r.is_some(),
                "{hold}: vertex {p} outside an image (grip at {})",
                scene.world_from_grip.translation.vector
            );
        }
    }
}

#[test]
fn a_turned_look_sees_what_a_rig_turned_the_other_way_sees() {
    // Turning the garment by θ about the vertical through the held point is
    // turning the rig by −θ: the same silhouettes, pixel for pixel but for
    // rounding at a few boundary pixels, and a different one unturned.
    let params = coarse_towel_params();
    let hold = HoldSpec::Node(NodeId(2));
    let scene = make_scene(&towel(), hold, &params, 3).unwrap();
    let turn = 40_f64.to_radians();
    let look = drape_world::scene::turned_look(&scene, &params.render, turn, 3);
    assert_eq!(look.rig, scene.rig);
    let held = scene.world_from_grip.translation.vector;
    assert!((look.world_from_grip.translation.vector - held).norm() < 1e-12);
    let turned_normal = look.world_from_grip.rotation * Vector3::y();
    let normal = scene.world_from_grip.rotation * Vector3::y();
    assert!(
        (turned_normal - Rotation::from_axis_angle(&Vector3::z_axis(), turn) * normal).norm()
            < 1e-12
    );

    let counter = Pose::from_parts(
        scene.world_from_grip.translation,
        Rotation::from_axis_angle(&Vector3::z_axis(), -turn) * scene.world_from_grip.rotation,
    );
    let rig = drape_world::scene::rig_for_grip(&params, &counter).unwrap();
    let seen = render_world(&scene.world, &rig, &params.render, 3);
    for k in 0..2 {
        let (a, b) = (&look.views[k].garment_mask, &seen[k].garment_mask);
        let differ = (0..a.height())
            .flat_map(|v| (0..a.width()).map(move |u| (u, v)))
            .filter(|&(u, v)| a.get(u, v) != b.get(u, v))
            .count();
        assert!(a.count() > 500);
        assert!(
            differ * 200 < a.count(),
            "{differ} of {} pixels differ",
            a.count()
        );
        let unturned = &scene.views[k].garment_mask;
        let moved = (0..a.height())
            .flat_map(|v| (0..a.width()).map(move |u| (u, v)))
            .filter(|&(u, v)| a.get(u, v) != unturned.get(u, v))
            .count();
        assert!(moved * 20 > a.count(), "the turn moved only {moved} pixels");
    }
}

fn towel_cell(hold: u32, seed: u64) -> Cell {
    let hold = HoldSpec::Node(NodeId(hold));
    Cell::hold(&towel(), hold, &coarse_towel_params(), seed).unwrap()
}

/// A grasp of the second gripper at the garment's lowest vertex, the jaws
/// closing along its normal: the vertex and the grasp pose.
fn grasp_at_the_lowest_vertex(world: &World) -> (usize, Pose) {
    let (v, _) =
        world.sim.x.iter().enumerate().fold(
            (0, f64::MAX),
            |a, (i, p)| if p.z < a.1 { (i, p.z) } else { a },
        );
    let normals = world.mesh.normals(&world.sim.x);
    let y = normals[v];
    let z = -Vector3::z().cross(&y).cross(&y).normalize();
    let rotation = Rotation::from_basis_unchecked(&[y.cross(&z), y, z]);
    (v, Pose::from_parts(world.sim.x[v].coords.into(), rotation))
}

#[test]
fn observations_are_deterministic_per_seed_and_each_has_its_own_noise() {
    let params = coarse_towel_params();
    let mut cell = towel_cell(1, 7);
    let rig = cell.rig().clone();
    let first = cell.observe().unwrap();
    let second = cell.observe().unwrap();
    assert_eq!(cell.observations(), 2);
    // The first look has the scene's seed, the second the second look's.
    let expected = render_world(cell.world(), &rig, &params.render, 7);
    let further = render_world(cell.world(), &rig, &params.render, look_seed(7, 2));
    for k in 0..2 {
        assert_eq!(first.images()[k].as_raw(), &expected[k].rgb);
        assert_eq!(second.images()[k].as_raw(), &further[k].rgb);
        assert_ne!(first.images()[k], second.images()[k]);
        // No masks (a camera has none), and each camera's sensor depth,
        // with its own noise each look.
        assert!(first.masks()[k].is_none());
        let depth = first.depth()[k].as_ref().unwrap();
        assert_eq!(depth.dimensions(), first.images()[k].dimensions());
        assert_ne!(
            depth_bits(&first.depth()[k]),
            depth_bits(&second.depth()[k])
        );
    }
    assert_eq!(*first.rig(), rig);
    assert_eq!(
        Some(*first.world_from_grip()),
        cell.world_from_grip(Hand::First)
    );
    // Another cell with the same seed sees the same; with another, other noise.
    let mut again = towel_cell(1, 7);
    let repeated = again.observe().unwrap();
    assert_eq!(repeated.images(), first.images());
    for k in 0..2 {
        assert_eq!(
            depth_bits(&repeated.depth()[k]),
            depth_bits(&first.depth()[k])
        );
    }
    let mut other = towel_cell(1, 8);
    assert_ne!(other.observe().unwrap().images(), first.images());
    // make_scene is the first look of the same cell.
    let scene = make_scene(&towel(), HoldSpec::Node(NodeId(1)), &params, 7).unwrap();
    assert_eq!(scene.rig, rig);
    assert_eq!(scene.views[0].rgb, expected[0].rgb);
    assert_eq!(scene.truth, cell.truth());
}

#[test]
fn the_rig_stays_put_when_the_grippers_move() {
    let mut cell = towel_cell(2, 1);
    let rig = cell.rig().clone();
    let grip = cell.world_from_grip(Hand::First).unwrap();
    let unturned = cell.observe().unwrap();
    cell.turn_first_gripper(60_f64.to_radians()).unwrap();
    let turned = cell.observe().unwrap();
    assert_eq!(cell.rig(), &rig);
    assert_eq!(*turned.rig(), rig);
    assert_ne!(turned.world_from_grip(), unturned.world_from_grip());
    // The grip point stays; the garment turned with the gripper.
    let now = cell.world_from_grip(Hand::First).unwrap();
    assert!((now.translation.vector - grip.translation.vector).norm() < 1e-12);
    let attachment = &cell.world().first.as_ref().unwrap().attachment;
    for &(v, p_in_grip) in &attachment.vertices {
        assert!((cell.world().sim.x[v] - now * p_in_grip).norm() < 1e-12);
    }
    // A second gripper grasps and moves; the rig does not follow.
    let (_, at) = grasp_at_the_lowest_vertex(cell.world());
    assert!(cell.grasp(&at).unwrap().succeeded);
    let to = Pose::from_parts(
        (at.translation.vector + Vector3::new(0.1, 0.0, 0.2)).into(),
        at.rotation,
    );
    cell.carry(Hand::Second, &to).unwrap();
    assert_eq!(cell.world_from_grip(Hand::Second), Some(to));
    let moved = cell.observe().unwrap();
    assert_eq!(*moved.rig(), rig);
    assert_eq!(cell.rig(), &rig);
    assert_ne!(moved.images(), turned.images());
    // The truth follows the cloth.
    let truth = cell.truth();
    let node = |k: usize| cell.world().node_position(k);
    assert_eq!(truth.nodes[0], node(0));
    cell.release(Hand::Second).unwrap();
    assert_eq!(cell.world_from_grip(Hand::Second), None);
    // With no gripper holding the garment there is no observation to take.
    cell.release(Hand::First).unwrap();
    let taken = cell.observations();
    assert!(matches!(cell.observe(), Err(WorldError::NothingHeld)));
    assert!(cell.turn_first_gripper(0.1).is_err());
    assert_eq!(cell.observations(), taken);
    assert_eq!(cell.rig(), &rig);
}

#[test]
fn a_look_after_the_turn_is_the_turned_look() {
    let params = coarse_towel_params();
    let hold = HoldSpec::Node(NodeId(2));
    let scene = make_scene(&towel(), hold, &params, 3).unwrap();
    let turn = -45_f64.to_radians();
    let look = turned_look(&scene, &params.render, turn, look_seed(3, 2));
    let mut cell = Cell::hold(&towel(), hold, &params, 3).unwrap();
    let first = cell.observe().unwrap();
    cell.turn_first_gripper(turn).unwrap();
    let second = cell.observe().unwrap();
    for k in 0..2 {
        assert_eq!(first.images()[k].as_raw(), &scene.views[k].rgb);
        assert_eq!(second.images()[k].as_raw(), &look.views[k].rgb);
    }
    assert_eq!(*second.world_from_grip(), look.world_from_grip);
    assert_eq!(*second.rig(), look.rig);
}

/// The cell driven only through the controller's trait: place and close the
/// second gripper (empty air catches nothing), hand the garment over, and
/// look at it hanging from the second gripper.
fn hand_over<R: drape_robot::Robot>(robot: &mut R, air: &Pose, at: &Pose) {
    assert!(robot.close(Hand::Second).is_err(), "closed before placed");
    robot.move_gripper(Hand::Second, air).unwrap();
    assert!(!robot.close(Hand::Second).unwrap());
    assert!(!robot.holds(Hand::Second));
    robot.move_gripper(Hand::Second, at).unwrap();
    assert!(robot.close(Hand::Second).unwrap());
    assert!(robot.holds(Hand::Second) && robot.holds(Hand::First));
    let first = robot.gripper_pose(Hand::First).unwrap();
    robot.open(Hand::First).unwrap();
    assert!(!robot.holds(Hand::First));
    assert_eq!(robot.gripper_pose(Hand::First), Some(first));
    let look = robot.observe().unwrap();
    assert_eq!(
        Some(*look.world_from_grip()),
        robot.gripper_pose(Hand::Second)
    );
    let up = Pose::from_parts(
        (at.translation.vector + Vector3::new(0.0, 0.0, 0.1)).into(),
        at.rotation,
    );
    robot.move_gripper(Hand::Second, &up).unwrap();
    assert_eq!(robot.gripper_pose(Hand::Second), Some(up));
}

#[test]
fn the_cell_is_driven_through_the_robot_trait() {
    let mut cell = towel_cell(1, 3);
    let (_, at) = grasp_at_the_lowest_vertex(cell.world());
    let air = Pose::translation(5.0, 5.0, 5.0);
    hand_over(&mut cell, &air, &at);
    // The cloth hangs from the second gripper alone now.
    assert!(cell.world().first.is_none() && cell.world().second.is_some());
}

/// A look's depth image as bits, so that two with holes (NaN) compare.
fn depth_bits(depth: &Option<drape_robot::DepthImage>) -> Vec<u32> {
    let depth = depth.as_ref().expect("the cell's looks have depth");
    depth.as_raw().iter().map(|z| z.to_bits()).collect()
}

#[test]
fn the_cells_clock_adds_up_its_motions_jaws_and_waits() {
    let mut cell = towel_cell(1, 3);
    assert_eq!(
        cell.clock_s(),
        0.0,
        "the clock starts once the garment hangs"
    );
    let first = cell.world_from_grip(Hand::First).unwrap();
    let (_, at) = grasp_at_the_lowest_vertex(cell.world());
    let jaws = cell.world().params().jaws;
    // The second arm, never placed, starts over the first hold.
    drape_robot::Robot::move_gripper(&mut cell, Hand::Second, &at).unwrap();
    let mut expected = cell.world().motion_s(&first, &at);
    assert_eq!(cell.clock_s(), expected);
    let caught = cell.grasp(&at).unwrap();
    expected += jaws.close_s + caught.settle.unwrap().simulated_s;
    assert_eq!(cell.clock_s(), expected);
    let up = Pose::from_parts(
        (at.translation.vector + Vector3::new(0.0, 0.0, 0.2)).into(),
        at.rotation,
    );
    let carried = cell.carry(Hand::Second, &up).unwrap();
    expected += cell.world().motion_s(&at, &up) + carried.simulated_s;
    assert_eq!(cell.clock_s(), expected);
    // 20 cm at 30 cm/s: 7 steps of 0.1 s (3 cm each at most).
    assert!((cell.world().motion_s(&at, &up) - 0.7).abs() < 1e-12);
    let released = cell.release(Hand::First).unwrap();
    expected += jaws.open_s + released.simulated_s;
    assert_eq!(cell.clock_s(), expected);
    assert_eq!(drape_robot::Robot::clock_s(&cell), expected);
    // Each wait ends when the cloth looks still, or at the wait's cap.
    let drape_world::Rest::Still { cap_s, .. } = cell.world().params().wait else {
        panic!("the cell's waits are for stillness");
    };
    for wait in [caught.settle.unwrap(), carried, released] {
        assert!(
            wait.settled || (wait.simulated_s - cap_s).abs() < 1e-9,
            "{wait:?}"
        );
        assert!(wait.simulated_s <= cap_s + 1e-9, "{wait:?}");
    }
}

/// The test rig's outline walk on a towel lying flat: from a corner, a
/// point the asked distance along each of the two sides, with its
/// into-cloth direction across the side and into the towel.
#[test]
fn an_outline_point_lies_the_asked_distance_along_the_side_with_the_cloth_inside() {
    let garment = GarmentModel::build(&towel()).unwrap();
    let edge = 0.05;
    let world = World::new(
        garment,
        &WorldParams {
            edge_m: edge,
            ..WorldParams::default()
        },
    )
    .unwrap();
    let corner = world.node_position(0);
    let (lo, hi) = world.sim.x.iter().fold(
        (Point3::new(1e9, 1e9, 0.0), Point3::new(-1e9, -1e9, 0.0)),
        |(lo, hi), p| {
            (
                Point3::new(lo.x.min(p.x), lo.y.min(p.y), 0.0),
                Point3::new(hi.x.max(p.x), hi.y.max(p.y), 0.0),
            )
        },
    );
    let inside = |p: &Point3| p.x > lo.x && p.x < hi.x && p.y > lo.y && p.y < hi.y;
    let sides = [0.1, -0.1].map(|d| outline_point(&world, NodeId(1), d).unwrap());
    for p in &sides {
        assert!(p.along_m >= 0.1 && p.along_m < 0.1 + 1.5 * edge, "{p:?}");
        // Along a straight side, as far in the world as along the outline.
        assert!(
            ((p.world - corner).norm() - p.along_m).abs() < 1e-6,
            "{p:?}"
        );
        assert!(p.into_cloth.z.abs() < 1e-6 && p.into_cloth.dot(&(p.world - corner)).abs() < 1e-6);
        assert!(inside(&(p.world + p.into_cloth * 0.02)));
        assert!(!inside(&(p.world - p.into_cloth * 0.02)));
    }
    // The two ways round go along the two sides of the corner.
    assert!(
        (sides[0].world - corner)
            .dot(&(sides[1].world - corner))
            .abs()
            < 1e-6
    );
    assert!(outline_point(&world, NodeId(1), 100.0).is_none());
}
