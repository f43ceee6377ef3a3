//! OpenCV FileStorage YAML stereo calibrations, as written by
//! `cv::stereoCalibrate` users and OpenCV's `stereo_calib` sample.
//!
//! ```yaml
//! %YAML:1.0
//! ---
//! imageSize: [ 640, 480 ]
//! M1: !!opencv-matrix
//!    rows: 3
//!    cols: 3
//!    dt: d
//!    data: [ 536.07, 0., 342.37, 0., 536.01, 235.53, 0., 0., 1. ]
//! D1: !!opencv-matrix { rows: 1, cols: 5, dt: d, data: [ ... ] }
//! M2: ...
//! D2: ...
//! R: !!opencv-matrix { rows: 3, cols: 3, dt: d, data: [ ... ] }
//! T: !!opencv-matrix { rows: 3, cols: 1, dt: d, data: [ ... ] }
//! ```
//!
//! One file with all of `M1 D1 M2 D2 R T`, or the sample's pair
//! `intrinsics.yml` (`M1 D1 M2 D2`) + `extrinsics.yml` (`R T R1 R2 P1 P2 Q`).
//! Accepted names: camera matrices `M1`, `K1`, `cameraMatrix1`,
//! `camera_matrix1`, `cameraMatrixL` (and `…2`, `…R`); distortion `D1`,
//! `distCoeffs1`, `dist_coeffs1`, `distortion1`, `distCoeffsL`; `R` or a
//! 3-vector Rodrigues `R`/`om`; `T`. Matrices are row-major and
//! `rows · cols` must equal the number of entries. Distortion vectors of
//! 4, 5, or more coefficients whose extra terms are zero are accepted.
//!
//! `T` is in the calibration target's unit (often millimetres):
//! [`RigReadOptions::translation_unit_m`] converts it. The image size may be
//! absent (`imageSize`, `image_size`, `image_width`/`image_height`,
//! `width`/`height` are looked for): then [`RigReadOptions::image_size`]
//! must give it. `R1 R2 P1 P2 Q` are ignored: the rig describes the raw
//! images.

use std::path::Path;

use drape_camera::{Distortion, Intrinsics, StereoRig, rotation_from_matrix};
use drape_geom::{Matrix3, Pose, Real, Rotation, Vector3};
use nalgebra::Translation3;
use serde_json::Value;

use crate::rig::{LoadedRig, RigFileError, RigFormat, RigReadOptions, build_rig, write_yaml};
use crate::rig_value::{Doc, alternatives};

const K1: &[&str] = &[
    "M1",
    "K1",
    "cameraMatrix1",
    "camera_matrix1",
    "cameraMatrixL",
];
const K2: &[&str] = &[
    "M2",
    "K2",
    "cameraMatrix2",
    "camera_matrix2",
    "cameraMatrixR",
];
const D1: &[&str] = &[
    "D1",
    "distCoeffs1",
    "dist_coeffs1",
    "distortion1",
    "distCoeffsL",
];
const D2: &[&str] = &[
    "D2",
    "distCoeffs2",
    "dist_coeffs2",
    "distortion2",
    "distCoeffsR",
];
const R: &[&str] = &["R", "om"];
const T: &[&str] = &["T"];

pub(crate) fn looks_like_opencv(doc: &Doc) -> bool {
    doc.find(K1).is_some() && doc.find(R).is_some()
}

pub(crate) fn looks_like_opencv_intrinsics_only(doc: &Doc) -> bool {
    doc.find(K1).is_some() && doc.find(R).is_none()
}

/// Finds the first of `keys` in any of the documents.
fn find_in<'a>(
    docs: &'a [Doc],
    keys: &[&'static str],
) -> Option<(&'a Doc, &'static str, &'a Value)> {
    docs.iter()
        .find_map(|d| d.find(keys).map(|(k, v)| (d, k, v)))
}

fn require_in<'a>(
    docs: &'a [Doc],
    keys: &[&'static str],
) -> Result<(&'a Doc, &'static str, &'a Value), RigFileError> {
    find_in(docs, keys).ok_or_else(|| RigFileError::Missing {
        path: paths_of(docs),
        key: alternatives(keys),
    })
}

fn image_size_in(doc: &Doc) -> Result<Option<(u32, u32)>, RigFileError> {
    if let Some((key, v)) = doc.find(&["imageSize", "image_size"]) {
        let [w, h] = doc.array::<2>(v, key)?;
        return Ok(Some((
            doc.size(&w.into(), &format!("{key}[0]"))?,
            doc.size(&h.into(), &format!("{key}[1]"))?,
        )));
    }
    for (wk, hk) in [("image_width", "image_height"), ("width", "height")] {
        if let (Some(w), Some(h)) = (doc.value.get(wk), doc.value.get(hk)) {
            return Ok(Some((doc.size(w, wk)?, doc.size(h, hk)?)));
        }
    }
    Ok(None)
}

/// Reads a rig from one OpenCV document or the intrinsics/extrinsics pair.
pub(crate) fn rig_from_docs(
    docs: &[Doc],
    options: &RigReadOptions,
) -> Result<LoadedRig, RigFileError> {
    let mut notes = Vec::new();
    let (w, h) = image_size_of(docs, options, &mut notes)?;
    let (kl, dl) = (camera_matrix_in(docs, K1, w, h)?, distortion_in(docs, D1)?);
    let (kr, dr) = (camera_matrix_in(docs, K2, w, h)?, distortion_in(docs, D2)?);
    let rotation = rotation_in(docs)?;
    let (doc, right_from_left) = right_from_left_in(docs, rotation, options, &mut notes)?;
    let rig = build_rig(doc, kl, dl, kr, dr, right_from_left, Pose::identity())?;
    let format = if docs.len() > 1 {
        RigFormat::OpenCvPair
    } else {
        RigFormat::OpenCv
    };
    Ok(LoadedRig {
        rig,
        format,
        world_pose_given: false,
        notes,
    })
}

/// The documents' paths, comma-separated, for errors about them all.
fn paths_of(docs: &[Doc]) -> String {
    docs.iter()
        .map(|d| d.path.as_str())
        .collect::<Vec<_>>()
        .join(",")
}

/// The image size: the last document's that gives one, which must agree
/// with `options.image_size` when both are known; else the options' (noted
/// in `notes`).
fn image_size_of(
    docs: &[Doc],
    options: &RigReadOptions,
    notes: &mut Vec<String>,
) -> Result<(u32, u32), RigFileError> {
    let paths = paths_of(docs);
    let mut size = None;
    for doc in docs {
        if let Some(s) = image_size_in(doc)? {
            size = Some(s);
        }
    }
    match (size, options.image_size) {
        (Some(file), Some(given)) if file != given => Err(RigFileError::Invalid {
            path: paths,
            field: "imageSize".into(),
            reason: format!(
                "the file says {}×{} but the images are {}×{}: the intrinsics are for another resolution",
                file.0, file.1, given.0, given.1
            ),
        }),
        (Some(file), _) => Ok(file),
        (None, Some(given)) => {
            notes.push(format!(
                "image size {}×{} from the images, not the file",
                given.0, given.1
            ));
            Ok(given)
        }
        (None, None) => Err(RigFileError::Missing {
            path: paths,
            key: "imageSize (or image_width/image_height); or give the image size from the images"
                .into(),
        }),
    }
}

/// The first of the camera matrices `keys`, for `w`×`h` images.
fn camera_matrix_in(
    docs: &[Doc],
    keys: &[&'static str],
    w: u32,
    h: u32,
) -> Result<Intrinsics, RigFileError> {
    let (doc, key, v) = require_in(docs, keys)?;
    let m = doc.matrix(v, key, 3, 3)?;
    Intrinsics::from_matrix(&Matrix3::from_row_slice(&m), w, h)
        .map_err(|e| doc.invalid(key, e.to_string()))
}

/// The first of the distortion vectors `keys` (1×n or n×1).
fn distortion_in(docs: &[Doc], keys: &[&'static str]) -> Result<Distortion, RigFileError> {
    let (doc, key, v) = require_in(docs, keys)?;
    let (rows, cols, data) = doc.matrix_any(v, key)?;
    if rows != 1 && cols != 1 {
        return Err(doc.invalid(
            key,
            format!("expected a 1×n or n×1 vector, got {rows}×{cols}"),
        ));
    }
    Distortion::from_opencv(&data).map_err(|e| doc.invalid(key, e.to_string()))
}

/// `R`: a 3×3 rotation matrix or a 3-vector Rodrigues rotation.
fn rotation_in(docs: &[Doc]) -> Result<Rotation, RigFileError> {
    let (doc, key, v) = require_in(docs, R)?;
    let (rows, cols, data) = doc.matrix_any(v, key)?;
    match (rows, cols) {
        (3, 3) => rotation_from_matrix(&Matrix3::from_row_slice(&data))
            .map_err(|e| doc.invalid(key, e.to_string())),
        (1, 3) | (3, 1) => Ok(Rotation::from_scaled_axis(Vector3::new(
            data[0], data[1], data[2],
        ))),
        _ => Err(doc.invalid(
            key,
            format!("expected a 3×3 rotation or a 3×1 Rodrigues vector, got {rows}×{cols}"),
        )),
    }
}

/// The right camera's pose in the left's: `rotation` and `T` in units of
/// `options.translation_unit_m` (noted in `notes` when not metres); with
/// the document `T` came from, which the rig's errors name.
fn right_from_left_in<'a>(
    docs: &'a [Doc],
    rotation: Rotation,
    options: &RigReadOptions,
    notes: &mut Vec<String>,
) -> Result<(&'a Doc, Pose), RigFileError> {
    let (doc, key, v) = require_in(docs, T)?;
    let t = doc.matrix(v, key, 3, 1)?;
    let unit = options.translation_unit_m;
    if !(unit.is_finite() && unit > 0.0) {
        return Err(doc.invalid(
            key,
            format!("the translation unit must be a positive number of metres, got {unit}"),
        ));
    }
    if unit != 1.0 {
        notes.push(format!("T read in units of {unit} m"));
    }
    let right_from_left = Pose::from_parts(
        Translation3::new(t[0] * unit, t[1] * unit, t[2] * unit),
        rotation,
    );
    Ok((doc, right_from_left))
}

fn matrix_yaml(name: &str, rows: usize, cols: usize, data: &[Real]) -> String {
    let data: Vec<String> = data.iter().map(|v| format!("{v:?}")).collect();
    format!(
        "{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n   data: [ {} ]\n",
        data.join(", ")
    )
}

/// The rig as one OpenCV FileStorage YAML document (`imageSize M1 D1 M2 D2
/// R T`), with `T` in units of `translation_unit_m` metres. The world pose
/// is not part of this format.
pub fn opencv_yaml(rig: &StereoRig, translation_unit_m: Real) -> String {
    let k = |m: Matrix3| -> Vec<Real> { m.transpose().iter().copied().collect() };
    let rfl = rig.right_from_left();
    let r = rfl.rotation.to_rotation_matrix().into_inner();
    let t = rfl.translation.vector / translation_unit_m;
    let (w, h) = rig.left().image_size();
    let mut out = format!("%YAML:1.0\n---\nimageSize: [ {w}, {h} ]\n");
    out += &matrix_yaml("M1", 3, 3, &k(rig.left().intrinsics().matrix()));
    out += &matrix_yaml("D1", 1, 5, &rig.left().distortion().to_opencv());
    out += &matrix_yaml("M2", 3, 3, &k(rig.right().intrinsics().matrix()));
    out += &matrix_yaml("D2", 1, 5, &rig.right().distortion().to_opencv());
    out += &matrix_yaml("R", 3, 3, &k(r));
    out += &matrix_yaml("T", 3, 1, &[t.x, t.y, t.z]);
    out
}

/// Writes [`opencv_yaml`] to `path`; refuses rigs whose two images differ in
/// size (the format has one `imageSize`).
pub fn write_opencv_yaml(
    path: impl AsRef<Path>,
    rig: &StereoRig,
    translation_unit_m: Real,
) -> Result<(), RigFileError> {
    let path = path.as_ref();
    if rig.left().image_size() != rig.right().image_size() {
        return Err(RigFileError::Invalid {
            path: path.display().to_string(),
            field: "imageSize".into(),
            reason: "the two cameras' images differ in size; OpenCV's file has one imageSize"
                .into(),
        });
    }
    write_yaml(path, &opencv_yaml(rig, translation_unit_m))
}
