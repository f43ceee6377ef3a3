//! The ICRA 2024 Cloth Competition's observation files (`cloth-tools`,
//! `airo-dataset-tools`; see `shared/data/cloth_competition_format.md`).
//!
//! An observation folder holds, among images and depth:
//! - `camera_intrinsics.json`: the left camera of a ZED2i, whose images are
//!   rectified: `{"image_resolution": {"width", "height"},
//!   "focal_lengths_in_pixels": {"fx", "fy"}, "principal_point_in_pixels":
//!   {"cx", "cy"}, "radial_distortion_coefficients": [k1, k2, k3]?,
//!   "tangential_distortion_coefficients": [p1, p2]?}`;
//! - `camera_pose_in_world.json`: `world_from_left`;
//! - `right_camera_pose_in_left_camera.json`: `left_from_right`.
//!
//! Every pose (also the TCP and grasp poses) is
//! `{"position_in_meters": {"x", "y", "z"}, "rotation_euler_xyz_in_radians":
//! {"roll", "pitch", "yaw"}}`, the rotation being scipy's
//! `from_euler("xyz", [roll, pitch, yaw])`: *extrinsic* x, then y, then z,
//! i.e. `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.
//!
//! The competition ships one intrinsics file: the right camera of the
//! rectified pair shares the left camera's intrinsics.

use drape_camera::{Distortion, Intrinsics, StereoRig};
use drape_geom::{Pose, Real, Rotation, Vector3};
use nalgebra::Translation3;
use serde_json::{Value, json};

use crate::rig::{LoadedRig, RigFileError, RigFormat, build_rig, write_text};
use crate::rig_value::{Doc, parse, read_doc};

/// File names in an observation folder.
pub const INTRINSICS_FILE: &str = "camera_intrinsics.json";
/// `world_from_left`.
pub const CAMERA_POSE_FILE: &str = "camera_pose_in_world.json";
/// `left_from_right`.
pub const RIGHT_IN_LEFT_FILE: &str = "right_camera_pose_in_left_camera.json";

/// `R = Rz(yaw) · Ry(pitch) · Rx(roll)`: extrinsic x-y-z Euler angles
/// (scipy's `"xyz"`), radians.
pub fn rotation_from_euler_xyz(roll: Real, pitch: Real, yaw: Real) -> Rotation {
    Rotation::from_axis_angle(&Vector3::z_axis(), yaw)
        * Rotation::from_axis_angle(&Vector3::y_axis(), pitch)
        * Rotation::from_axis_angle(&Vector3::x_axis(), roll)
}

/// `[roll, pitch, yaw]` of a rotation, the inverse of
/// [`rotation_from_euler_xyz`] with pitch in `[-π/2, π/2]`.
pub fn euler_xyz_from_rotation(rotation: &Rotation) -> [Real; 3] {
    let (roll, pitch, yaw) = rotation.euler_angles();
    [roll, pitch, yaw]
}

/// Parses a competition Pose JSON.
pub fn parse_pose(path: &str, text: &str) -> Result<Pose, RigFileError> {
    pose_from_doc(&parse(path, text)?)
}

fn pose_from_doc(doc: &Doc) -> Result<Pose, RigFileError> {
    let (_, p) = doc.require(&["position_in_meters"])?;
    let (_, r) = doc.require(&["rotation_euler_xyz_in_radians"])?;
    let pos = |k| doc.number_at(p, "position_in_meters", k);
    let ang = |k| doc.number_at(r, "rotation_euler_xyz_in_radians", k);
    let rotation = rotation_from_euler_xyz(ang("roll")?, ang("pitch")?, ang("yaw")?);
    Ok(Pose::from_parts(
        Translation3::new(pos("x")?, pos("y")?, pos("z")?),
        rotation,
    ))
}

/// A pose as competition Pose JSON.
pub fn pose_to_value(pose: &Pose) -> Value {
    let p = pose.translation.vector;
    let [roll, pitch, yaw] = euler_xyz_from_rotation(&pose.rotation);
    json!({
        "position_in_meters": {"x": p.x, "y": p.y, "z": p.z},
        "rotation_euler_xyz_in_radians": {"roll": roll, "pitch": pitch, "yaw": yaw},
    })
}

/// Parses `camera_intrinsics.json`.
pub fn parse_intrinsics(path: &str, text: &str) -> Result<(Intrinsics, Distortion), RigFileError> {
    intrinsics_from_doc(&parse(path, text)?)
}

fn intrinsics_from_doc(doc: &Doc) -> Result<(Intrinsics, Distortion), RigFileError> {
    let (_, res) = doc.require(&["image_resolution"])?;
    let (_, f) = doc.require(&["focal_lengths_in_pixels"])?;
    let (_, c) = doc.require(&["principal_point_in_pixels"])?;
    let size = |k: &str| {
        doc.size(
            doc.child(res, "image_resolution", k)?,
            &format!("image_resolution.{k}"),
        )
    };
    let k = Intrinsics {
        fx: doc.number_at(f, "focal_lengths_in_pixels", "fx")?,
        fy: doc.number_at(f, "focal_lengths_in_pixels", "fy")?,
        cx: doc.number_at(c, "principal_point_in_pixels", "cx")?,
        cy: doc.number_at(c, "principal_point_in_pixels", "cy")?,
        width_px: size("width")?,
        height_px: size("height")?,
    };
    k.validate()
        .map_err(|e| doc.invalid("camera intrinsics", e.to_string()))?;
    let optional = |key: &'static str, n: usize| -> Result<Vec<Real>, RigFileError> {
        match doc.find(&[key]) {
            None | Some((_, Value::Null)) => Ok(vec![0.0; n]),
            Some((_, v)) => {
                let values = doc.numbers(v, key)?;
                if values.len() != n {
                    return Err(
                        doc.invalid(key, format!("expected {n} numbers, got {}", values.len()))
                    );
                }
                Ok(values)
            }
        }
    };
    let radial = optional("radial_distortion_coefficients", 3)?;
    let tangential = optional("tangential_distortion_coefficients", 2)?;
    let d = Distortion {
        k1: radial[0],
        k2: radial[1],
        p1: tangential[0],
        p2: tangential[1],
        k3: radial[2],
    };
    Ok((k, d))
}

/// `camera_intrinsics.json` of a lens (distortion keys omitted when none).
pub fn intrinsics_to_value(k: &Intrinsics, d: &Distortion) -> Value {
    let mut v = json!({
        "image_resolution": {"width": k.width_px, "height": k.height_px},
        "focal_lengths_in_pixels": {"fx": k.fx, "fy": k.fy},
        "principal_point_in_pixels": {"cx": k.cx, "cy": k.cy},
    });
    if !d.is_none() {
        v["radial_distortion_coefficients"] = json!([d.k1, d.k2, d.k3]);
        v["tangential_distortion_coefficients"] = json!([d.p1, d.p2]);
    }
    v
}

fn in_dir(dir: &str, file: &str) -> String {
    std::path::Path::new(dir).join(file).display().to_string()
}

/// Reads the rig of an observation folder.
pub(crate) fn read_rig_dir(dir: &str) -> Result<LoadedRig, RigFileError> {
    let intrinsics_doc = read_doc(&in_dir(dir, INTRINSICS_FILE))?;
    let (k, d) = intrinsics_from_doc(&intrinsics_doc)?;
    let world_from_left = pose_from_doc(&read_doc(&in_dir(dir, CAMERA_POSE_FILE))?)?;
    let right_doc = read_doc(&in_dir(dir, RIGHT_IN_LEFT_FILE))?;
    let left_from_right = pose_from_doc(&right_doc)?;
    let rig = build_rig(
        &right_doc,
        k,
        d,
        k,
        d,
        left_from_right.inverse(),
        world_from_left,
    )?;
    Ok(LoadedRig {
        rig,
        format: RigFormat::ClothCompetition,
        world_pose_given: true,
        notes: vec![
            "the right camera shares the left camera's intrinsics (rectified ZED2i images)".into(),
        ],
    })
}

/// Writes the three calibration files of an observation folder (created if
/// needed); the two cameras must share their lens, as in the competition.
pub fn write_rig_dir(dir: &str, rig: &StereoRig) -> Result<(), RigFileError> {
    let (l, r) = (rig.left(), rig.right());
    if l.intrinsics() != r.intrinsics() || l.distortion() != r.distortion() {
        return Err(RigFileError::Invalid {
            path: dir.to_string(),
            field: INTRINSICS_FILE.into(),
            reason:
                "the competition format has one intrinsics file; the two cameras' lenses differ"
                    .into(),
        });
    }
    crate::file_error::create_folder(std::path::Path::new(dir)).map_err(|source| {
        RigFileError::Write {
            path: dir.to_string(),
            source,
        }
    })?;
    let pretty = |v: &Value| serde_json::to_string_pretty(v).unwrap_or_default();
    write_text(
        &in_dir(dir, INTRINSICS_FILE),
        &pretty(&intrinsics_to_value(l.intrinsics(), l.distortion())),
    )?;
    write_text(
        &in_dir(dir, CAMERA_POSE_FILE),
        &pretty(&pose_to_value(rig.world_from_left())),
    )?;
    write_text(
        &in_dir(dir, RIGHT_IN_LEFT_FILE),
        &pretty(&pose_to_value(&rig.right_from_left().inverse())),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_convention_is_extrinsic_xyz() {
        // scipy: from_euler("xyz", [a, 0, 0]) then about z: a point on x
        // rotated by yaw 90° goes to +y; roll 90° takes +y to +z.
        let yaw = rotation_from_euler_xyz(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert!((yaw * Vector3::x() - Vector3::y()).norm() < 1e-12);
        let roll = rotation_from_euler_xyz(std::f64::consts::FRAC_PI_2, 0.0, 0.0);
        assert!((roll * Vector3::y() - Vector3::z()).norm() < 1e-12);
        // Extrinsic: roll first, then yaw (about the fixed z).
        let both = rotation_from_euler_xyz(
            std::f64::consts::FRAC_PI_2,
            0.0,
            std::f64::consts::FRAC_PI_2,
        );
        assert!((both * Vector3::y() - Vector3::z()).norm() < 1e-12);
        assert!((both * Vector3::x() - Vector3::y()).norm() < 1e-12);
        // nalgebra's Euler angles are the same convention.
        let r = rotation_from_euler_xyz(0.3, -0.4, 1.2);
        let n = Rotation::from_euler_angles(0.3, -0.4, 1.2);
        assert!(r.angle_to(&n) < 1e-12);
    }
}
