//! ROS `camera_info` YAML, one file per camera, combined into a rig.
//!
//! Both spellings are read: the calibration file of
//! `camera_calibration_parsers` (`image_width`, `camera_matrix: {rows, cols,
//! data}`, `distortion_model`, `distortion_coefficients` (also the common
//! misspelling `distortion_coefficents`), `rectification_matrix`,
//! `projection_matrix`) and a `CameraInfo` message dumped as YAML (`width`,
//! `K`/`k`, `D`/`d`, `R`/`r`, `P`/`p`, flat lists).
//!
//! **The stereo geometry** is in `R` and `P` (ROS `sensor_msgs/CameraInfo`):
//! `R` rotates a camera's frame into the common rectified frame, and the
//! right camera's `P = [K' | K' t]` carries the baseline (`Tx = −fx' B`).
//! With `t = K'⁻¹ P[:, 3]` (zero for the left camera), a point satisfies
//! `R_r p_r = R_l p_l + (t_r − t_l)`, so
//! `right_from_left = (R_rᵀ R_l, R_rᵀ (t_r − t_l))`. By default the rig
//! describes the raw images (`K`, `D`); with
//! [`RigReadOptions::rectified_images`] it describes the rectified ones
//! (`P`'s `K'`, no distortion, parallel cameras). ROS's unit is metres.
//!
//! Only rectified rigs can be written (then `R = I` and `P = [K | K t]`);
//! writing an unrectified rig would need a stereo rectification.

use std::path::Path;

use drape_camera::{Distortion, Intrinsics, StereoRig, rotation_from_matrix};
use drape_geom::{Matrix3, Pose, Vector3};
use nalgebra::{Matrix3x4, Translation3};

use crate::rig::{LoadedRig, RigFileError, RigFormat, RigReadOptions, build_rig, write_yaml};
use crate::rig_value::{Doc, parse, read_text};

/// One camera's `camera_info`.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraInfo {
    /// `camera_name`, if given.
    pub name: Option<String>,
    /// `K` and the image size.
    pub intrinsics: Intrinsics,
    /// `D` (plumb_bob).
    pub distortion: Distortion,
    /// `R`: rotates this camera's frame into the rectified frame.
    pub rectification: Matrix3,
    /// `P`: the rectified camera's projection matrix.
    pub projection: Matrix3x4<f64>,
}

const K: &[&str] = &["camera_matrix", "K", "k"];
const D: &[&str] = &[
    "distortion_coefficients",
    "distortion_coefficents",
    "D",
    "d",
];
const R: &[&str] = &["rectification_matrix", "R", "r"];
const P: &[&str] = &["projection_matrix", "P", "p"];

pub(crate) fn is_camera_info(doc: &Doc) -> bool {
    doc.find(K).is_some() && doc.find(P).is_some() && doc.find(&["M1", "K1"]).is_none()
}

/// Parses one camera_info document (`path` names it in errors).
pub fn parse_camera_info(path: impl AsRef<Path>, text: &str) -> Result<CameraInfo, RigFileError> {
    camera_info_from_doc(&parse(path.as_ref(), text)?)
}

/// Reads one camera_info file.
pub fn read_camera_info(path: impl AsRef<Path>) -> Result<CameraInfo, RigFileError> {
    let path = path.as_ref();
    parse_camera_info(path, &read_text(path)?)
}

fn camera_info_from_doc(doc: &Doc) -> Result<CameraInfo, RigFileError> {
    let (wk, w) = doc.require(&["image_width", "width"])?;
    let (hk, h) = doc.require(&["image_height", "height"])?;
    let (w, h) = (doc.size(w, wk)?, doc.size(h, hk)?);
    let (key, v) = doc.require(K)?;
    let k = Matrix3::from_row_slice(&doc.matrix(v, key, 3, 3)?);
    let intrinsics =
        Intrinsics::from_matrix(&k, w, h).map_err(|e| doc.invalid(key, e.to_string()))?;
    let model = doc
        .find(&["distortion_model"])
        .and_then(|(_, v)| v.as_str().map(str::to_string));
    if let Some(m) = &model
        && !matches!(m.as_str(), "plumb_bob" | "rational_polynomial" | "")
    {
        return Err(doc.invalid(
            "distortion_model",
            format!("{m:?} is not supported; only plumb_bob (OpenCV k1 k2 p1 p2 k3) is"),
        ));
    }
    let distortion = match doc.find(D) {
        Some((key, v)) => {
            let (rows, cols, data) = doc.matrix_any(v, key)?;
            if rows != 1 && cols != 1 {
                return Err(doc.invalid(key, format!("expected a vector, got {rows}×{cols}")));
            }
            if data.is_empty() {
                Distortion::NONE
            } else {
                Distortion::from_opencv(&data).map_err(|e| doc.invalid(key, e.to_string()))?
            }
        }
        None => return Err(doc.missing(&crate::rig_value::alternatives(D))),
    };
    let (key, v) = doc.require(R)?;
    let rectification = Matrix3::from_row_slice(&doc.matrix(v, key, 3, 3)?);
    rotation_from_matrix(&rectification).map_err(|e| doc.invalid(key, e.to_string()))?;
    let (key, v) = doc.require(P)?;
    let projection = Matrix3x4::from_row_slice(&doc.matrix(v, key, 3, 4)?);
    Intrinsics::from_matrix(&projection.fixed_columns::<3>(0).into_owned(), w, h)
        .map_err(|e| doc.invalid(key, format!("its left 3×3 block: {e}")))?;
    let name = doc
        .find(&["camera_name"])
        .and_then(|(_, v)| v.as_str().map(str::to_string));
    Ok(CameraInfo {
        name,
        intrinsics,
        distortion,
        rectification,
        projection,
    })
}

/// `K'⁻¹ P[:, 3]`: the rectified camera's offset, in the rectified frame.
fn rectified_offset(info: &CameraInfo) -> Vector3 {
    let k = info.projection.fixed_columns::<3>(0).into_owned();
    let p4 = info.projection.column(3).into_owned();
    k.try_inverse().map_or_else(Vector3::zeros, |inv| inv * p4)
}

pub(crate) fn rig_from_camera_infos(
    left: &Doc,
    right: &Doc,
    options: &RigReadOptions,
) -> Result<LoadedRig, RigFileError> {
    let (l, r) = (camera_info_from_doc(left)?, camera_info_from_doc(right)?);
    let t_rect = rectified_offset(&r) - rectified_offset(&l);
    if t_rect.norm() < 1e-9 {
        return Err(right.invalid(
            "projection_matrix",
            "P[0][3] and P[1][3] are zero in both files, so the pair has no baseline; the right camera's P must \
             carry Tx = -fx·baseline (is this a monocular calibration, or the same file twice?)",
        ));
    }
    let (kl, dl, kr, dr, right_from_left, note) = if options.rectified_images {
        let k = |info: &CameraInfo| {
            Intrinsics::from_matrix(
                &info.projection.fixed_columns::<3>(0).into_owned(),
                info.intrinsics.width_px,
                info.intrinsics.height_px,
            )
        };
        let kl = k(&l).map_err(|e| left.invalid("projection_matrix", e.to_string()))?;
        let kr = k(&r).map_err(|e| right.invalid("projection_matrix", e.to_string()))?;
        let pose = Pose::from_parts(Translation3::from(t_rect), Default::default());
        (
            kl,
            Distortion::NONE,
            kr,
            Distortion::NONE,
            pose,
            "the rig of the rectified images (P, no distortion)",
        )
    } else {
        let rl = rotation_from_matrix(&l.rectification)
            .map_err(|e| left.invalid("rectification_matrix", e.to_string()))?;
        let rr = rotation_from_matrix(&r.rectification)
            .map_err(|e| right.invalid("rectification_matrix", e.to_string()))?;
        let rotation = rr.inverse() * rl;
        let pose = Pose::from_parts(Translation3::from(rr.inverse() * t_rect), rotation);
        (
            l.intrinsics,
            l.distortion,
            r.intrinsics,
            r.distortion,
            pose,
            "the rig of the raw images (K, D)",
        )
    };
    let rig = build_rig(right, kl, dl, kr, dr, right_from_left, Pose::identity())?;
    Ok(LoadedRig {
        rig,
        format: RigFormat::RosCameraInfoPair,
        world_pose_given: false,
        notes: vec![note.to_string()],
    })
}

fn matrix_block(name: &str, rows: usize, cols: usize, data: &[f64]) -> String {
    let data: Vec<String> = data.iter().map(|v| format!("{v:?}")).collect();
    format!(
        "{name}:\n  rows: {rows}\n  cols: {cols}\n  data: [{}]\n",
        data.join(", ")
    )
}

/// The two camera_info documents `[left, right]` of a rectified rig.
pub fn camera_info_yaml(rig: &StereoRig) -> Result<[String; 2], RigFileError> {
    let report = rig.report();
    if !report.rectified {
        return Err(RigFileError::Invalid {
            path: "camera_info".into(),
            field: "rig".into(),
            reason: format!(
                "only rectified rigs can be written as camera_info without a stereo rectification: {}",
                report.rectification_issues.join("; ")
            ),
        });
    }
    let t = rig.right_from_left().translation.vector;
    let doc = |name: &str, camera: &drape_camera::Camera, t: Vector3| {
        let k = camera.intrinsics().matrix();
        let kt = k * t;
        let p = [
            k[(0, 0)],
            k[(0, 1)],
            k[(0, 2)],
            kt.x,
            k[(1, 0)],
            k[(1, 1)],
            k[(1, 2)],
            kt.y,
            0.0,
            0.0,
            1.0,
            kt.z,
        ];
        let rows = |m: Matrix3| -> Vec<f64> { m.transpose().iter().copied().collect() };
        let (w, h) = camera.image_size();
        let mut out = format!("image_width: {w}\nimage_height: {h}\ncamera_name: {name}\n");
        out += &matrix_block("camera_matrix", 3, 3, &rows(k));
        out += "distortion_model: plumb_bob\n";
        out += &matrix_block(
            "distortion_coefficients",
            1,
            5,
            &camera.distortion().to_opencv(),
        );
        out += &matrix_block("rectification_matrix", 3, 3, &rows(Matrix3::identity()));
        out += &matrix_block("projection_matrix", 3, 4, &p);
        out
    };
    Ok([
        doc("left", rig.left(), Vector3::zeros()),
        doc("right", rig.right(), t),
    ])
}

/// Writes a rectified rig as two camera_info files.
pub fn write_camera_infos(
    left_path: impl AsRef<Path>,
    right_path: impl AsRef<Path>,
    rig: &StereoRig,
) -> Result<(), RigFileError> {
    let [l, r] = camera_info_yaml(rig)?;
    write_yaml(left_path.as_ref(), &l)?;
    write_yaml(right_path.as_ref(), &r)
}
