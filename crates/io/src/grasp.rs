//! Grasp files, `drape.grasp/1`: where Section V would have the second
//! gripper take the garment, and the same grasp as the ICRA 2024 cloth
//! competition's `grasp_pose.json`.
//!
//! ```json
//! {"format": "drape.grasp/1",
//!  "target": {"kind": "target_part", "part": "left_shoulder", "node": 1},
//!  "pixels": [[u, v], [u, v]], "point_in_world": [x, y, z],
//!  "depth": {"source": "stereo", "crossings": 2, "reprojection_error_px": [0.01, 0.01],
//!            "from_right_next_px": 1.2},
//!  "mirror": {"mirrored": false, "changed": false, "distance_m": 0.04, "other_distance_m": 0.09},
//!  "model_frame": {"x": [..], "y": [..], "z": [..]}, "corrected_frame": {...},
//!  "correction": {"source": "both_views", "pixels": [14, 12], "plane_angle_deg": 35.0,
//!                 "turned_deg": 12.0},
//!  "world_from_grasp": {"position": [..], "orientation_xyzw": [..], "matrix": [[..], ..]},
//!  "world_from_pre_grasp": {...}, "world_from_goal": {...},
//!  "uncertainty": {"position_sigma_m": [sx, sy, sz], "state_confidence": 0.8},
//!  "checks": {"first_gripper_distance_m": 0.3, "clear_of_first_gripper": true,
//!             "cloth_in_front_m": null, "jaw_opening_m": 0.012},
//!  "timing_s": 0.0004, "inputs": {...}}
//! ```
//!
//! Frames are world-frame unit axes of METHOD.md's grip convention (+Z the
//! approach, +Y the cloth normal the jaws close along, X = Y × Z); poses
//! are `drape.pose/1` values with their 4×4 matrix too. `depth.source` is
//! `stereo` or `model` (with `why`); `correction.source` is `both_views`,
//! `left_view_and_model` (with `why`) or `none` (with `why`).
//!
//! The competition's grasp pose follows its own convention (cloth_tools'
//! `grasp_hanging_cloth_pose`): Z the approach, Y the world's up made
//! perpendicular to it (the world's −X when the approach is nearly
//! vertical), X = Y × Z, at the same position ([`competition_grasp_pose`]).

use std::path::Path;

use drape_geom::{Matrix3, Pose, Real, Vector3};
use drape_grasp::GraspPlan;
use serde_json::{Value, json};

use crate::file_error::{FileError, write_json};
use crate::pose::{pose_to_matrix, pose_to_value};

/// The format tag.
pub const FORMAT: &str = "drape.grasp/1";

fn pose_json(pose: &Pose) -> Value {
    let mut value = pose_to_value(pose);
    value["matrix"] = json!(pose_to_matrix(pose));
    value
}

/// The JSON of a plan; `timing_s` is the plan's time, `inputs` what it
/// was made from.
pub fn grasp_to_value(plan: &GraspPlan, timing_s: Real, inputs: Value) -> Value {
    let mut value = serde_json::to_value(plan).expect("a grasp plan serialises");
    value["format"] = json!(FORMAT);
    value["world_from_grasp"] = pose_json(&plan.world_from_grasp);
    value["world_from_pre_grasp"] = pose_json(&plan.world_from_pre_grasp);
    value["world_from_goal"] = pose_json(&plan.world_from_goal);
    value["timing_s"] = json!(timing_s);
    value["inputs"] = inputs;
    value
}

/// Writes a grasp file.
pub fn write_grasp(
    path: impl AsRef<Path>,
    plan: &GraspPlan,
    timing_s: Real,
    inputs: Value,
) -> Result<(), FileError> {
    write_json(path, &grasp_to_value(plan, timing_s, inputs))
}

/// The same grasp in the cloth competition's convention: the approach kept
/// as Z, Y the world's up made perpendicular to it (the world's −X when the
/// approach is within about 6° of vertical), X = Y × Z.
pub fn competition_grasp_pose(world_from_grasp: &Pose) -> Pose {
    let z = world_from_grasp.rotation * Vector3::z();
    let up = Vector3::z();
    let y = match (up - z * z.dot(&up)).try_normalize(0.1) {
        Some(y) => y,
        None => (-Vector3::x() - z * z.dot(&-Vector3::x())).normalize(),
    };
    let x = y.cross(&z);
    let rotation = drape_geom::Rotation::from_matrix(&Matrix3::from_columns(&[x, y, z]));
    Pose::from_parts(world_from_grasp.translation, rotation)
}

/// Writes `grasp_pose.json` in the competition's format.
pub fn write_competition_grasp(
    path: impl AsRef<Path>,
    world_from_grasp: &Pose,
) -> Result<(), FileError> {
    let pose = competition_grasp_pose(world_from_grasp);
    write_json(path, &crate::cloth_competition::pose_to_value(&pose))
}
