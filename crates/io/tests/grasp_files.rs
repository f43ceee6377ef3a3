//! The grasp's competition pose: its convention, and its round trip
//! through the competition's Euler angles.

use drape_geom::{Pose, Rotation, Vector3};
use drape_io::cloth_competition::{parse_pose, pose_to_value};
use drape_io::grasp::competition_grasp_pose;

fn approach_of(pose: &Pose) -> Vector3 {
    pose.rotation * Vector3::z()
}

#[test]
fn the_competition_pose_keeps_the_approach_and_puts_y_up() {
    // Our grasp: approach along world +X tilted down 20°, jaws closing along
    // some normal.
    let ours = Pose::from_parts(
        Vector3::new(0.1, -0.2, 0.9).into(),
        Rotation::from_euler_angles(0.3, 1.2, -0.4),
    );
    let theirs = competition_grasp_pose(&ours);
    let z = approach_of(&theirs);
    assert!((z - approach_of(&ours)).norm() < 1e-12);
    assert_eq!(theirs.translation, ours.translation);
    let y = theirs.rotation * Vector3::y();
    // Y is the world's up made perpendicular to the approach.
    assert!(y.dot(&z).abs() < 1e-12);
    let up = (Vector3::z() - z * z.z).normalize();
    assert!((y - up).norm() < 1e-9);
    // A vertical approach takes the world's −X as Y.
    let down = Pose::from_parts(
        Vector3::zeros().into(),
        Rotation::rotation_between(&Vector3::z(), &-Vector3::z())
            .unwrap_or_else(|| Rotation::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)),
    );
    let y = competition_grasp_pose(&down).rotation * Vector3::y();
    assert!((y + Vector3::x()).norm() < 1e-9);
}

#[test]
fn the_competition_pose_round_trips_through_its_euler_angles() {
    for (roll, pitch, yaw) in [(0.3, 1.2, -0.4), (-2.0, -0.7, 3.0), (0.0, 1.5, 0.0)] {
        let pose = Pose::from_parts(
            Vector3::new(0.4, 0.5, 0.6).into(),
            Rotation::from_euler_angles(roll, pitch, yaw),
        );
        let text = serde_json::to_string(&pose_to_value(&pose)).unwrap();
        let back = parse_pose("grasp_pose.json", &text).unwrap();
        assert!((back.translation.vector - pose.translation.vector).norm() < 1e-12);
        assert!(back.rotation.angle_to(&pose.rotation) < 1e-9);
    }
}
