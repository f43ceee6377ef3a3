//! The README's robot program (`examples/robot_program.rs`) runs, and the
//! README shows it as it is.

#[path = "../examples/robot_program.rs"]
mod robot_program;

use drape_estimate::PointKind;

#[test]
fn the_readmes_robot_program_plans_a_grasp_of_the_test_scene() {
    let plan = robot_program::run(&robot_program::test_scene()).unwrap();
    // Held at a hem corner, the next part to take is a named part (not the
    // lowest point), approached from its pre-grasp pose along the fingers.
    assert!(
        matches!(plan.target, PointKind::TargetPart { .. }),
        "{:?}",
        plan.target
    );
    let approach =
        plan.world_from_grasp.translation.vector - plan.world_from_pre_grasp.translation.vector;
    let fingers = plan.world_from_grasp.rotation * drape_geom::Vector3::z();
    assert!(approach.norm() > 0.0 && approach.normalize().dot(&fingers) > 0.99);
}

/// The lines between the example's markers, trimmed, are the README's Rust
/// snippet.
#[test]
fn the_readme_shows_the_robot_program() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let snippet: Vec<&str> = readme
        .split("```rust\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("the README has a Rust snippet")
        .trim()
        .lines()
        .map(str::trim)
        .collect();
    let example = include_str!("../examples/robot_program.rs");
    let program: Vec<&str> = example
        .split("// The README's snippet, from here:\n")
        .nth(1)
        .and_then(|rest| rest.split("// (to here.)").next())
        .unwrap()
        .trim()
        .lines()
        .map(str::trim)
        .collect();
    assert_eq!(snippet, program);
}
