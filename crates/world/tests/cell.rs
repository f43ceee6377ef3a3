//! The cell as a live robot cell: observations, the fixed rig, actions.

use drape_garment::{GarmentSpec, HoldSpec, NodeId, Style};
use drape_geom::{Pose, Rotation, Vector3};
use drape_world::scene::{SceneParams, look_seed, make_scene, render_world, turned_look};
use drape_world::{Cell, Hand, WorldError, WorldParams};

fn coarse_towel_params() -> SceneParams {
    SceneParams {
        world: WorldParams {
            edge_m: 0.05,
            ..WorldParams::default()
        },
        ..SceneParams::default()
    }
}

fn towel() -> GarmentSpec {
    GarmentSpec::with_defaults(Style::Towel)
}

fn towel_cell(hold: u32, seed: u64) -> Cell {
    let hold = HoldSpec::Node(NodeId(hold));
    Cell::hold(&towel(), hold, &coarse_towel_params(), seed).unwrap()
}

/// A grasp of the second gripper at the garment's lowest vertex, the jaws
/// closing along its normal.
fn grasp_at_the_lowest_vertex(cell: &Cell) -> Pose {
    let world = cell.world();
    let (v, _) =
        world.sim.x.iter().enumerate().fold(
            (0, f64::MAX),
            |a, (i, p)| if p.z < a.1 { (i, p.z) } else { a },
        );
    let normals = drape_world::render::vertex_normals(&world.sim.x, &world.mesh.triangles);
    let y = normals[v];
    let z = -Vector3::z().cross(&y).cross(&y).normalize();
    let rotation = Rotation::from_basis_unchecked(&[y.cross(&z), y, z]);
    Pose::from_parts(world.sim.x[v].coords.into(), rotation)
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
        assert_eq!(first.images[k].as_raw(), &expected[k].rgb);
        assert_eq!(second.images[k].as_raw(), &further[k].rgb);
        assert_ne!(first.images[k], second.images[k]);
        assert!(first.masks[k].is_none() && first.depth[k].is_none());
    }
    assert_eq!(first.rig, rig);
    assert_eq!(
        Some(first.world_from_grip),
        cell.world_from_grip(Hand::First)
    );
    // Another cell with the same seed sees the same; with another, other noise.
    let mut again = towel_cell(1, 7);
    assert_eq!(again.observe().unwrap().images, first.images);
    let mut other = towel_cell(1, 8);
    assert_ne!(other.observe().unwrap().images, first.images);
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
    assert_eq!(turned.rig, rig);
    assert_ne!(turned.world_from_grip, unturned.world_from_grip);
    // The grip point stays; the garment turned with the gripper.
    let now = cell.world_from_grip(Hand::First).unwrap();
    assert!((now.translation.vector - grip.translation.vector).norm() < 1e-12);
    let attachment = &cell.world().first.as_ref().unwrap().attachment;
    for &(v, p_in_grip) in &attachment.vertices {
        assert!((cell.world().sim.x[v] - now * p_in_grip).norm() < 1e-12);
    }
    // A second gripper grasps and moves; the rig does not follow.
    let at = grasp_at_the_lowest_vertex(&cell);
    assert!(cell.grasp(&at).unwrap().succeeded);
    let to = Pose::from_parts(
        (at.translation.vector + Vector3::new(0.1, 0.0, 0.2)).into(),
        at.rotation,
    );
    cell.move_gripper(Hand::Second, &to).unwrap();
    assert_eq!(cell.world_from_grip(Hand::Second), Some(to));
    let moved = cell.observe().unwrap();
    assert_eq!(moved.rig, rig);
    assert_eq!(cell.rig(), &rig);
    assert_ne!(moved.images, turned.images);
    // The truth follows the cloth.
    let truth = cell.truth();
    let node = |k: usize| cell.world().node_position(k);
    assert_eq!(truth.nodes[0], node(0));
    cell.release(Hand::Second).unwrap();
    assert_eq!(cell.world_from_grip(Hand::Second), None);
    // Without the first gripper there is no observation to take.
    cell.release(Hand::First).unwrap();
    let taken = cell.observations();
    assert!(matches!(
        cell.observe(),
        Err(WorldError::NotHolding("first"))
    ));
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
        assert_eq!(first.images[k].as_raw(), &scene.views[k].rgb);
        assert_eq!(second.images[k].as_raw(), &look.views[k].rgb);
    }
    assert_eq!(second.world_from_grip, look.world_from_grip);
    assert_eq!(second.rig, look.rig);
}
