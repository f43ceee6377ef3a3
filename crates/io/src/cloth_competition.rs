//! The ICRA 2024 Cloth Competition's observation files (`cloth-tools`,
//! `airo-dataset-tools`; see `docs/cloth_competition_format.md`).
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
//!
//! An observation, as [`read_observation_dir`] reads it, is those three
//! files and: `image_left.png`, `image_right.png` (the rectified pair);
//! `arm_left_tcp_pose_in_world.json`, `arm_right_tcp_pose_in_world.json`
//! (each arm's TCP, `world_from_tcp`, in the Pose JSON above); and, when
//! present, `depth_map.tiff` (the ZED's depth aligned with the left image,
//! 32-bit float metres). These names are the competition's as drape uses
//! them; the repository holds no copy of the competition's own description.
//! The TCP is taken to the grip frame of METHOD.md by [`tcp_from_grip`].

use std::path::Path;

use drape_camera::{Distortion, Intrinsics, StereoRig};
use drape_geom::{Pose, Real, Rotation, Vector3};
use nalgebra::Translation3;
use serde_json::{Value, json};

use crate::rig::{LoadedRig, RigFileError, RigFormat, build_rig, write_rig_json};
use crate::rig_value::{Doc, parse, read_doc};

/// File names in an observation folder.
pub const INTRINSICS_FILE: &str = "camera_intrinsics.json";
/// `world_from_left`.
pub const CAMERA_POSE_FILE: &str = "camera_pose_in_world.json";
/// `left_from_right`.
pub const RIGHT_IN_LEFT_FILE: &str = "right_camera_pose_in_left_camera.json";

/// The left image of an observation.
pub const IMAGE_LEFT_FILE: &str = "image_left.png";
/// The right image of an observation.
pub const IMAGE_RIGHT_FILE: &str = "image_right.png";
/// The left camera's depth map, when present (float metres).
pub const DEPTH_MAP_FILE: &str = "depth_map.tiff";
/// `world_from_tcp` of the left arm.
pub const ARM_LEFT_TCP_FILE: &str = "arm_left_tcp_pose_in_world.json";
/// `world_from_tcp` of the right arm.
pub const ARM_RIGHT_TCP_FILE: &str = "arm_right_tcp_pose_in_world.json";

/// The rotation part of `tcp_from_grip`, radians about the TCP's Z: the
/// competition's TCP (and grasp pose) has Z the approach out of the
/// fingers and X the direction the jaws close along (its grasp pose puts Y
/// up, so the jaws close across a hanging sheet along X;
/// [`crate::grasp::competition_grasp_pose`]); drape's grip frame has Z the
/// fingers too but Y the closing direction (X = Y × Z). So grip Y = TCP X,
/// grip X = −TCP Y: a turn of −90° about the shared Z. The origins are the
/// same point (the TCP sits between the fingertips, where the cloth is
/// held).
pub const TCP_FROM_GRIP_TURN_RAD: Real = -std::f64::consts::FRAC_PI_2;

/// `tcp_from_grip`, see [`TCP_FROM_GRIP_TURN_RAD`].
pub fn tcp_from_grip() -> Pose {
    Pose::from_parts(
        Translation3::identity(),
        Rotation::from_axis_angle(&Vector3::z_axis(), TCP_FROM_GRIP_TURN_RAD),
    )
}

/// The grip frame of an arm whose TCP is at `world_from_tcp`.
pub fn world_from_grip_of_tcp(world_from_tcp: &Pose) -> Pose {
    world_from_tcp * tcp_from_grip()
}

/// The TCP pose of an arm whose grip frame is at `world_from_grip`.
pub fn world_from_tcp_of_grip(world_from_grip: &Pose) -> Pose {
    world_from_grip * tcp_from_grip().inverse()
}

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

/// Parses a competition Pose JSON (`path`, the file, names it in errors).
pub fn parse_pose(path: impl AsRef<Path>, text: &str) -> Result<Pose, RigFileError> {
    pose_from_doc(&parse(path.as_ref(), text)?)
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

/// Parses `camera_intrinsics.json` (`path`, the file, names it in errors).
pub fn parse_intrinsics(
    path: impl AsRef<Path>,
    text: &str,
) -> Result<(Intrinsics, Distortion), RigFileError> {
    intrinsics_from_doc(&parse(path.as_ref(), text)?)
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

/// Reads the rig of an observation folder.
pub(crate) fn read_rig_dir(dir: &Path) -> Result<LoadedRig, RigFileError> {
    let intrinsics_doc = read_doc(&dir.join(INTRINSICS_FILE))?;
    let (k, d) = intrinsics_from_doc(&intrinsics_doc)?;
    let world_from_left = pose_from_doc(&read_doc(&dir.join(CAMERA_POSE_FILE))?)?;
    let right_doc = read_doc(&dir.join(RIGHT_IN_LEFT_FILE))?;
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
pub fn write_rig_dir(dir: impl AsRef<Path>, rig: &StereoRig) -> Result<(), RigFileError> {
    let dir = dir.as_ref();
    let (l, r) = (rig.left(), rig.right());
    if l.intrinsics() != r.intrinsics() || l.distortion() != r.distortion() {
        return Err(RigFileError::Invalid {
            path: dir.display().to_string(),
            field: INTRINSICS_FILE.into(),
            reason:
                "the competition format has one intrinsics file; the two cameras' lenses differ"
                    .into(),
        });
    }
    crate::file_error::create_folder(dir).map_err(|source| RigFileError::Write {
        path: dir.display().to_string(),
        source,
    })?;
    write_rig_json(
        &dir.join(INTRINSICS_FILE),
        &intrinsics_to_value(l.intrinsics(), l.distortion()),
    )?;
    write_rig_json(
        &dir.join(CAMERA_POSE_FILE),
        &pose_to_value(rig.world_from_left()),
    )?;
    write_rig_json(
        &dir.join(RIGHT_IN_LEFT_FILE),
        &pose_to_value(&rig.right_from_left().inverse()),
    )
}

/// One of the competition's two arms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arm {
    /// The left arm (the one that holds the cloth up at the start).
    Left,
    /// The right arm.
    Right,
}

impl Arm {
    /// `"left"` or `"right"`.
    pub fn name(self) -> &'static str {
        match self {
            Arm::Left => "left",
            Arm::Right => "right",
        }
    }

    /// The file of this arm's TCP pose.
    pub fn tcp_file(self) -> &'static str {
        match self {
            Arm::Left => ARM_LEFT_TCP_FILE,
            Arm::Right => ARM_RIGHT_TCP_FILE,
        }
    }
}

impl std::str::FromStr for Arm {
    type Err = String;
    fn from_str(text: &str) -> Result<Arm, String> {
        match text {
            "left" => Ok(Arm::Left),
            "right" => Ok(Arm::Right),
            other => Err(format!("{other:?} is not an arm: give left or right")),
        }
    }
}

/// A competition observation folder that cannot be read: each names the
/// file.
#[derive(Debug, thiserror::Error)]
pub enum ObservationError {
    /// A file the folder must hold is absent.
    #[error("{dir}: not a cloth competition observation folder: {file} is missing")]
    Missing {
        /// The folder.
        dir: String,
        /// The file's name.
        file: &'static str,
    },
    /// A calibration or pose file.
    #[error(transparent)]
    Rig(#[from] RigFileError),
    /// An image.
    #[error(transparent)]
    Image(#[from] crate::image::ImageFileError),
    /// The depth map.
    #[error(transparent)]
    Depth(#[from] crate::depth::DepthFileError),
    /// The right camera's size disagrees with the images.
    #[error("{0}")]
    Look(#[from] drape_robot::ObservationError),
    /// The images and the intrinsics disagree.
    #[error("{path}: the image is {found_w}×{found_h} pixels, but {INTRINSICS_FILE} says {w}×{h}")]
    ImageSize {
        /// The image file.
        path: String,
        /// The image's width.
        found_w: u32,
        /// The image's height.
        found_h: u32,
        /// The intrinsics' width.
        w: u32,
        /// The intrinsics' height.
        h: u32,
    },
}

/// A competition observation folder, read: the look as drape's vision
/// module takes it, and both arms' TCPs.
#[derive(Clone, Debug)]
pub struct CompetitionObservation {
    /// Both images, the rig, the holding arm's grip frame and the left
    /// depth when the folder has `depth_map.tiff`.
    pub look: drape_robot::Observation,
    /// `world_from_tcp` of the left and the right arm.
    pub world_from_tcp: [Pose; 2],
    /// The arm the look's `world_from_grip` is of.
    pub holding: Arm,
}

/// Reads an observation folder (the module docs' files); the garment hangs
/// from `holding`, whose TCP pose becomes the look's `world_from_grip`
/// ([`world_from_grip_of_tcp`]).
pub fn read_observation_dir(
    dir: impl AsRef<Path>,
    holding: Arm,
) -> Result<CompetitionObservation, ObservationError> {
    let dir = dir.as_ref();
    let required = [
        IMAGE_LEFT_FILE,
        IMAGE_RIGHT_FILE,
        INTRINSICS_FILE,
        CAMERA_POSE_FILE,
        RIGHT_IN_LEFT_FILE,
        ARM_LEFT_TCP_FILE,
        ARM_RIGHT_TCP_FILE,
    ];
    if let Some(file) = required.into_iter().find(|f| !dir.join(f).is_file()) {
        return Err(ObservationError::Missing {
            dir: dir.display().to_string(),
            file,
        });
    }
    let rig = read_rig_dir(dir)?.rig;
    let (w, h) = rig.left().image_size();
    let images = [IMAGE_LEFT_FILE, IMAGE_RIGHT_FILE].map(|name| {
        let path = dir.join(name);
        let image = crate::image::read_rgb_image(&path)?;
        if image.dimensions() != (w, h) {
            return Err(ObservationError::ImageSize {
                path: path.display().to_string(),
                found_w: image.width(),
                found_h: image.height(),
                w,
                h,
            });
        }
        Ok(image)
    });
    let [left, right] = images;
    let images = [left?, right?];
    let tcp = |arm: Arm| -> Result<Pose, RigFileError> {
        pose_from_doc(&read_doc(&dir.join(arm.tcp_file()))?)
    };
    let world_from_tcp = [tcp(Arm::Left)?, tcp(Arm::Right)?];
    let held = world_from_tcp[match holding {
        Arm::Left => 0,
        Arm::Right => 1,
    }];
    let left_depth = match dir.join(DEPTH_MAP_FILE).is_file() {
        true => Some(crate::depth::read_depth(dir.join(DEPTH_MAP_FILE), (w, h))?),
        false => None,
    };
    let look = drape_robot::Observation::new(images, rig, world_from_grip_of_tcp(&held))?
        .with_depth([left_depth, None])?;
    Ok(CompetitionObservation {
        look,
        world_from_tcp,
        holding,
    })
}

/// Writes an observation folder of `look` (for tests and tools that make
/// one from a simulated look): its images, rig and left depth, the holding
/// arm's TCP from the look's grip, the other arm's `other_tcp`.
pub fn write_observation_dir(
    dir: impl AsRef<Path>,
    look: &drape_robot::Observation,
    holding: Arm,
    other_tcp: &Pose,
) -> Result<(), ObservationError> {
    let dir = dir.as_ref();
    write_rig_dir(dir, look.rig())?;
    crate::image::write_png(dir.join(IMAGE_LEFT_FILE), &look.images()[0])?;
    crate::image::write_png(dir.join(IMAGE_RIGHT_FILE), &look.images()[1])?;
    let held = world_from_tcp_of_grip(look.world_from_grip());
    let (left, right) = match holding {
        Arm::Left => (held, *other_tcp),
        Arm::Right => (*other_tcp, held),
    };
    write_rig_json(&dir.join(ARM_LEFT_TCP_FILE), &pose_to_value(&left))?;
    write_rig_json(&dir.join(ARM_RIGHT_TCP_FILE), &pose_to_value(&right))?;
    if let Some(depth) = &look.depth()[0] {
        crate::depth::write_depth_tiff(dir.join(DEPTH_MAP_FILE), depth)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tcp_takes_its_x_to_the_grips_closing_direction_at_the_same_point() {
        // A TCP pointing down with X along the world's Y: the jaws close
        // along the world's Y, which is the grip frame's +Y; the fingers,
        // +Z of both, point down; the origin is kept.
        let world_from_tcp = Pose::from_parts(
            Translation3::new(0.1, 0.2, 1.5),
            Rotation::from_matrix(&drape_geom::Matrix3::from_columns(&[
                Vector3::y(),
                Vector3::x(),
                -Vector3::z(),
            ])),
        );
        let grip = world_from_grip_of_tcp(&world_from_tcp);
        assert!((grip.rotation * Vector3::y() - Vector3::y()).norm() < 1e-12);
        assert!((grip.rotation * Vector3::z() + Vector3::z()).norm() < 1e-12);
        // X = Y × Z.
        let x = (grip.rotation * Vector3::y()).cross(&(grip.rotation * Vector3::z()));
        assert!((grip.rotation * Vector3::x() - x).norm() < 1e-12);
        assert!((grip.translation.vector - world_from_tcp.translation.vector).norm() < 1e-15);
        // And back.
        let back = world_from_tcp_of_grip(&grip);
        assert!(back.rotation.angle_to(&world_from_tcp.rotation) < 1e-12);
    }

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
