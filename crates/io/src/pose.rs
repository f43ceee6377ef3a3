//! Pose files: `drape.pose/1` and the 4×4 matrix form.
//!
//! ```json
//! {"format": "drape.pose/1", "position": [x, y, z], "orientation_xyzw": [x, y, z, w]}
//! {"format": "drape.pose/1", "matrix_4x4": [[r00, r01, r02, x], ..., [0, 0, 0, 1]]}
//! [[r00, r01, r02, x], [r10, r11, r12, y], [r20, r21, r22, z], [0, 0, 0, 1]]
//! ```
//!
//! A pose file holds a transform `a_from_b` (which frames is the name of
//! the file's role: `grip.json` is `world_from_grip`). Position in metres,
//! quaternion in ROS order `(x, y, z, w)`; the matrix form is `[R | p]` over
//! `[0 0 0 1]`, as numpy users and the AIRO toolkit write it. Reading checks
//! that the quaternion has unit norm (within 1e-3, then normalised) or that
//! the matrix's rotation block is a rotation; writing uses the quaternion
//! form with `w ≥ 0`. A pose given in both forms, or with a key not shown
//! here, is refused.

use std::path::Path;

use drape_camera::{rotation_from_matrix, rotation_from_xyzw, xyzw_from_rotation};
use drape_geom::{Matrix3, Pose, Real};
use nalgebra::Translation3;
use serde_json::{Value, json};

use crate::rig::RigFileError;
use crate::rig_value::{Doc, parse, read_text};

/// The `format` of a pose file.
pub const POSE_FORMAT: &str = "drape.pose/1";

/// Reads a pose file in either form.
pub fn read_pose(path: impl AsRef<Path>) -> Result<Pose, RigFileError> {
    let path = path.as_ref();
    parse_pose(path, &read_text(path)?)
}

/// Parses the text of a pose file (`path`, the file, names it in errors).
pub fn parse_pose(path: impl AsRef<Path>, text: &str) -> Result<Pose, RigFileError> {
    let doc = parse(path.as_ref(), text)?;
    if doc.value.is_object() {
        let (_, format) = doc.require(&["format"])?;
        if format.as_str() != Some(POSE_FORMAT) {
            return Err(doc.invalid("format", format!("expected {POSE_FORMAT:?}, got {format}")));
        }
    }
    pose_from_value(&doc, &doc.value, "pose", true)
}

/// Writes `pose` as `drape.pose/1` (quaternion form).
pub fn write_pose(path: impl AsRef<Path>, pose: &Pose) -> Result<(), RigFileError> {
    let mut value = pose_to_value(pose);
    value["format"] = json!(POSE_FORMAT);
    crate::rig::write_rig_json(path.as_ref(), &value)
}

/// `{"position": [..], "orientation_xyzw": [..]}`.
pub fn pose_to_value(pose: &Pose) -> Value {
    let p = pose.translation.vector;
    json!({"position": [p.x, p.y, p.z], "orientation_xyzw": xyzw_from_rotation(&pose.rotation)})
}

/// The 4×4 homogeneous matrix `[R | p; 0 0 0 1]`, row by row.
pub fn pose_to_matrix(pose: &Pose) -> [[Real; 4]; 4] {
    let m = pose.to_homogeneous();
    std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
}

/// A pose from a row-major 4×4 homogeneous matrix; `field` names it in
/// errors. The bottom row must be `[0, 0, 0, 1]` and the top-left 3×3 a
/// rotation.
pub(crate) fn pose_from_matrix_entries(
    doc: &Doc,
    m: &[Real],
    field: &str,
) -> Result<Pose, RigFileError> {
    let bottom = [m[12], m[13], m[14], m[15]];
    if bottom
        .iter()
        .zip([0.0, 0.0, 0.0, 1.0])
        .any(|(a, b)| (a - b).abs() > 1e-9)
    {
        return Err(doc.invalid(
            field,
            format!("the bottom row is {bottom:?}, not [0, 0, 0, 1]"),
        ));
    }
    let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let rotation = rotation_from_matrix(&r).map_err(|e| doc.invalid(field, e.to_string()))?;
    Ok(Pose::from_parts(
        Translation3::new(m[3], m[7], m[11]),
        rotation,
    ))
}

/// The keys of a pose object; a pose file's top level also has `format`.
const POSE_KEYS: [&str; 4] = ["format", "position", "orientation_xyzw", "matrix_4x4"];

/// A pose from a value of either form (`{position, orientation_xyzw}`,
/// `{matrix_4x4}` or a bare 4×4 list); `field` names it in errors.
/// `whole_file` when the value is a pose file's top level (which has
/// `format`, and whose errors say "the pose"). Both forms at once, or an
/// unknown key, are refused.
pub(crate) fn pose_from_value(
    doc: &Doc,
    v: &Value,
    field: &str,
    whole_file: bool,
) -> Result<Pose, RigFileError> {
    if v.is_object() {
        let quaternion_form = v.get("position").is_some() || v.get("orientation_xyzw").is_some();
        if v.get("matrix_4x4").is_some() && quaternion_form {
            return Err(RigFileError::PoseGivenTwice {
                path: doc.path.clone(),
                what: if whole_file {
                    "the pose".into()
                } else {
                    format!("`{field}`")
                },
            });
        }
        let allowed = if whole_file {
            &POSE_KEYS[..]
        } else {
            &POSE_KEYS[1..]
        };
        doc.check_keys(v, if whole_file { "" } else { field }, allowed)?;
    }
    if v.is_array() {
        let m = doc.matrix(v, field, 4, 4)?;
        return pose_from_matrix_entries(doc, &m, field);
    }
    if let Some(m) = v.get("matrix_4x4") {
        let name = format!("{field}.matrix_4x4");
        let m = doc.matrix(m, &name, 4, 4)?;
        return pose_from_matrix_entries(doc, &m, &name);
    }
    let position = doc.array::<3>(
        doc.child(v, field, "position")?,
        &format!("{field}.position"),
    )?;
    let name = format!("{field}.orientation_xyzw");
    let xyzw = doc.array::<4>(doc.child(v, field, "orientation_xyzw")?, &name)?;
    let rotation = rotation_from_xyzw(xyzw).map_err(|e| doc.invalid(&name, e.to_string()))?;
    Ok(Pose::from_parts(
        Translation3::new(position[0], position[1], position[2]),
        rotation,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use drape_geom::Vector3;

    fn sample() -> Pose {
        Pose::new(Vector3::new(0.4, -0.2, 1.3), Vector3::new(0.3, -1.1, 2.0))
    }

    #[test]
    fn both_forms_round_trip() {
        let pose = sample();
        let mut v = pose_to_value(&pose);
        v["format"] = json!(POSE_FORMAT);
        let back = parse_pose("p.json", &v.to_string()).unwrap();
        assert!((back.to_homogeneous() - pose.to_homogeneous()).amax() < 1e-12);
        let matrix = serde_json::to_string(&pose_to_matrix(&pose)).unwrap();
        let back = parse_pose("m.json", &matrix).unwrap();
        assert!((back.to_homogeneous() - pose.to_homogeneous()).amax() < 1e-12);
        let wrapped =
            json!({"format": POSE_FORMAT, "matrix_4x4": pose_to_matrix(&pose)}).to_string();
        assert!(parse_pose("w.json", &wrapped).is_ok());
    }

    #[test]
    fn bad_poses_name_the_field() {
        let cases = [
            (
                r#"{"format": "drape.pose/1", "position": [0, 0, 0], "orientation_xyzw": [0, 0, 0, 2]}"#,
                "orientation_xyzw",
            ),
            (
                r#"{"format": "drape.pose/1", "position": [0, 0], "orientation_xyzw": [0, 0, 0, 1]}"#,
                "position",
            ),
            (
                r#"{"format": "drape.pose/1", "orientation_xyzw": [0, 0, 0, 1]}"#,
                "position",
            ),
            (
                r#"{"position": [0, 0, 0], "orientation_xyzw": [0, 0, 0, 1]}"#,
                "format",
            ),
            (
                r#"{"format": "drape.pose/1", "position": [0, null, 0], "orientation_xyzw": [0, 0, 0, 1]}"#,
                "position[1]",
            ),
            (
                r#"[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]]"#,
                "not a rotation",
            ),
            (
                r#"[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]"#,
                "bottom row",
            ),
            (r#"[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]"#, "4×4"),
            (
                r#"{"format": "drape.pose/1", "position": [0, 0, 0], "orient"#,
                "JSON",
            ),
        ];
        for (text, needle) in cases {
            let e = parse_pose("bad.json", text).unwrap_err().to_string();
            assert!(
                e.contains(needle) && e.contains("bad.json"),
                "{needle:?} not in {e:?}"
            );
        }
    }
}
