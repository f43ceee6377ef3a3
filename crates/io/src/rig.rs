//! Stereo rig files: our `drape.rig/1`, and every calibration format drape
//! recognises by content ([`read_rig`]).
//!
//! ```json
//! {
//!   "format": "drape.rig/1",
//!   "left":  {"width_px": 640, "height_px": 480, "fx": 554.3, "fy": 554.3, "cx": 319.5, "cy": 239.5,
//!             "distortion": {"k1": 0, "k2": 0, "p1": 0, "p2": 0, "k3": 0}},
//!   "right": {...},
//!   "right_from_left": {"position": [-0.12, 0, 0], "orientation_xyzw": [0, 0, 0, 1]},
//!   "world_from_left": {"position": [x, y, z], "orientation_xyzw": [x, y, z, w]}
//! }
//! ```
//!
//! Conventions as in `drape-camera`: OpenCV camera frames and pixel centres,
//! metres, `right_from_left` is OpenCV's stereo `R`, `T`. `distortion` may be
//! omitted (none); `world_from_left` may be omitted, and then the world is
//! the left camera's frame. Either pose may also be a 4×4 matrix (see
//! [`crate::pose`]). A key not shown here is refused, naming the key it
//! probably meant (a misspelt `world_from_lef` must not silently put the
//! rig at the origin).
//!
//! [`read_rig`] takes one argument, as the command line does: a `drape.rig/1`
//! file; an OpenCV FileStorage YAML with `M1 D1 M2 D2 R T`; OpenCV's pair
//! `intrinsics.yml,extrinsics.yml`; a ROS camera_info pair
//! `left.yaml,right.yaml`; or an ICRA 2024 cloth-competition observation
//! folder. [`read_rig_file`] reads a file or a folder by its path, whatever
//! its name holds.

use std::path::Path;

use drape_camera::{Camera, Distortion, Intrinsics, RigReport, StereoRig};
use drape_geom::{Pose, Real};
use serde_json::{Value, json};

use crate::pose::{pose_from_value, pose_to_value};
use crate::rig_value::{Doc, parse, read_doc, read_text};

/// The `format` of our rig files.
pub const RIG_FORMAT: &str = "drape.rig/1";

/// A calibration file that cannot be read, with the file and the field.
#[derive(Debug, thiserror::Error)]
pub enum RigFileError {
    /// The file cannot be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The file cannot be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Not valid JSON or YAML (a truncated file lands here).
    #[error("{path}: not valid {syntax}: {reason}")]
    Syntax {
        /// The file.
        path: String,
        /// What it should have been.
        syntax: &'static str,
        /// The parser's message.
        reason: String,
    },
    /// A required key is absent.
    #[error("{path}: missing key `{key}`")]
    Missing {
        /// The file.
        path: String,
        /// The key (with its alternatives).
        key: String,
    },
    /// A field has an unusable value.
    #[error("{path}: `{field}`: {reason}")]
    Invalid {
        /// The file.
        path: String,
        /// The field.
        field: String,
        /// What is wrong and what is expected.
        reason: String,
    },
    /// An object has a key the format does not have (a typo, usually).
    #[error("{path}: {unknown}")]
    UnknownKey {
        /// The file.
        path: String,
        /// The key and the one it probably meant.
        unknown: crate::file_error::UnknownKey,
    },
    /// A pose is given in two forms at once (one would silently win).
    #[error("{path}: {what} is given both as a matrix and as position + quaternion; give one")]
    PoseGivenTwice {
        /// The file.
        path: String,
        /// `the pose`, or the pose's field (`world_from_left`).
        what: String,
    },
    /// The file is none of the formats drape reads.
    #[error("{path}: {reason}")]
    Unrecognised {
        /// The file.
        path: String,
        /// What it looks like and what to give instead.
        reason: String,
    },
    /// Valid numbers, but no real rig's (a unit slip, usually).
    #[error("{path}: {source}")]
    Implausible {
        /// The file.
        path: String,
        /// What is implausible.
        source: drape_camera::CameraError,
    },
}

/// What a calibration file cannot say by itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigReadOptions {
    /// Image size `(width, height)` in pixels for files that omit it
    /// (OpenCV's often do). Default none: such a file is refused.
    pub image_size: Option<(u32, u32)>,
    /// Metres per unit of OpenCV's `T` (it is in the calibration target's
    /// unit: 0.001 for millimetres). Default 1.
    pub translation_unit_m: Real,
    /// For ROS camera_info pairs: describe the rectified images (`P`, no
    /// distortion) instead of the raw ones (`K`, `D`, and the rig derived
    /// from `R` and `P`). Default false.
    pub rectified_images: bool,
}

impl Default for RigReadOptions {
    fn default() -> Self {
        RigReadOptions {
            image_size: None,
            translation_unit_m: 1.0,
            rectified_images: false,
        }
    }
}

/// The calibration formats drape reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RigFormat {
    /// `drape.rig/1`.
    Drape,
    /// One OpenCV FileStorage YAML with `M1 D1 M2 D2 R T`.
    OpenCv,
    /// OpenCV's `intrinsics.yml` + `extrinsics.yml`.
    OpenCvPair,
    /// Two ROS camera_info YAML files.
    RosCameraInfoPair,
    /// An ICRA 2024 cloth-competition observation folder.
    ClothCompetition,
}

impl RigFormat {
    /// A short human name.
    pub fn name(self) -> &'static str {
        match self {
            RigFormat::Drape => "drape.rig/1",
            RigFormat::OpenCv => "OpenCV FileStorage YAML",
            RigFormat::OpenCvPair => "OpenCV intrinsics.yml + extrinsics.yml",
            RigFormat::RosCameraInfoPair => "ROS camera_info pair",
            RigFormat::ClothCompetition => "ICRA 2024 cloth competition observation",
        }
    }
}

/// A rig read from a file, with what the file did and did not say.
#[derive(Clone, Debug)]
pub struct LoadedRig {
    /// The rig. Its world is the left camera's frame when the file gave no
    /// world pose.
    pub rig: StereoRig,
    /// The format recognised.
    pub format: RigFormat,
    /// Whether the file placed the rig in a world.
    pub world_pose_given: bool,
    /// Assumptions made while reading (units, sizes taken from options...).
    pub notes: Vec<String>,
}

/// Reads a rig in any supported format, recognised by content. `spec` is a
/// file, a folder (a `drape scene` folder's `rig.json`, else a cloth
/// competition observation), or two files joined by a comma (an OpenCV
/// intrinsics/extrinsics pair or a ROS camera_info pair, left first).
///
/// `spec` is not a path: a comma in it joins two files. A caller with the
/// path of one file or folder in hand reads it with [`read_rig_file`].
pub fn read_rig(spec: &str, options: &RigReadOptions) -> Result<LoadedRig, RigFileError> {
    match spec.split_once(',') {
        Some((first, second)) => {
            let pair = [first, second].map(|file| Path::new(file.trim()));
            checked(spec, read_rig_pair(spec, pair, options)?)
        }
        None => read_rig_file(spec, options),
    }
}

/// Reads a rig of one file or folder, in any format of [`read_rig`] but
/// the pairs: a comma in `path` is part of a name.
pub fn read_rig_file(
    path: impl AsRef<Path>,
    options: &RigReadOptions,
) -> Result<LoadedRig, RigFileError> {
    let path = path.as_ref();
    checked(&path.display().to_string(), read_rig_at(path, options)?)
}

/// `loaded`, read from `spec`, when its valid numbers are a real rig's.
fn checked(spec: &str, loaded: LoadedRig) -> Result<LoadedRig, RigFileError> {
    // Valid numbers can still be no real rig's (a unit slip): refused here,
    // so that every reader of a rig refuses it alike.
    loaded
        .rig
        .check_plausible()
        .map_err(|source| RigFileError::Implausible {
            path: spec.to_string(),
            source,
        })?;
    Ok(loaded)
}

/// The rig of two files, `spec` being them joined by a comma: an OpenCV
/// intrinsics/extrinsics pair or a ROS camera_info pair, left first.
fn read_rig_pair(
    spec: &str,
    [first, second]: [&Path; 2],
    options: &RigReadOptions,
) -> Result<LoadedRig, RigFileError> {
    let docs = [read_doc(first)?, read_doc(second)?];
    if docs.iter().all(crate::ros::is_camera_info) {
        return crate::ros::rig_from_camera_infos(&docs[0], &docs[1], options);
    }
    if docs.iter().any(crate::ros::is_camera_info) {
        return Err(RigFileError::Unrecognised {
            path: spec.to_string(),
            reason: "only one of the two files is a ROS camera_info; give left.yaml,right.yaml"
                .into(),
        });
    }
    crate::opencv::rig_from_docs(&docs, options)
}

/// The rig of one file or folder, before the plausibility check.
fn read_rig_at(path: &Path, options: &RigReadOptions) -> Result<LoadedRig, RigFileError> {
    if path.is_dir() {
        // A `drape scene` folder keeps its rig as rig.json.
        let scene_rig = path.join("rig.json");
        if scene_rig.is_file() {
            return read_rig_at(&scene_rig, options);
        }
        return crate::cloth_competition::read_rig_dir(path);
    }
    let doc = parse(path, &read_text(path)?)?;
    if doc.value.get("format").is_some() {
        return rig_from_doc(&doc);
    }
    if crate::opencv::looks_like_opencv(&doc) {
        return crate::opencv::rig_from_docs(std::slice::from_ref(&doc), options);
    }
    let reason = if crate::ros::is_camera_info(&doc) {
        "a single ROS camera_info describes one camera; give the pair as left.yaml,right.yaml"
    } else if doc.value.get("focal_lengths_in_pixels").is_some() {
        "a cloth-competition camera_intrinsics.json; give its observation folder instead"
    } else if crate::opencv::looks_like_opencv_intrinsics_only(&doc) {
        "OpenCV intrinsics without R and T; give the pair as intrinsics.yml,extrinsics.yml"
    } else {
        "not a rig drape recognises (drape.rig/1 JSON, OpenCV YAML with M1 D1 M2 D2 R T, \
         intrinsics.yml,extrinsics.yml, left.yaml,right.yaml ROS camera_info, or a cloth-competition folder)"
    };
    Err(RigFileError::Unrecognised {
        path: doc.path,
        reason: reason.into(),
    })
}

/// Parses a `drape.rig/1` document (`path`, the file, names it in errors).
pub fn parse_drape_rig(path: impl AsRef<Path>, text: &str) -> Result<LoadedRig, RigFileError> {
    rig_from_doc(&parse(path.as_ref(), text)?)
}

/// The top-level keys of `drape.rig/1`.
const RIG_KEYS: [&str; 5] = [
    "format",
    "left",
    "right",
    "right_from_left",
    "world_from_left",
];
/// The keys of a camera of `drape.rig/1`.
const LENS_KEYS: [&str; 7] = [
    "width_px",
    "height_px",
    "fx",
    "fy",
    "cx",
    "cy",
    "distortion",
];
/// The keys of a camera's `distortion`.
const DISTORTION_KEYS: [&str; 5] = ["k1", "k2", "p1", "p2", "k3"];

fn rig_from_doc(doc: &Doc) -> Result<LoadedRig, RigFileError> {
    doc.check_keys(&doc.value, "", &RIG_KEYS)?;
    let (_, format) = doc.require(&["format"])?;
    if format.as_str() != Some(RIG_FORMAT) {
        return Err(doc.invalid("format", format!("expected {RIG_FORMAT:?}, got {format}")));
    }
    let (_, left) = doc.require(&["left"])?;
    let (_, right) = doc.require(&["right"])?;
    let (kl, dl) = lens_from_value(doc, left, "left")?;
    let (kr, dr) = lens_from_value(doc, right, "right")?;
    let (_, rfl) = doc.require(&["right_from_left"])?;
    let right_from_left = pose_from_value(doc, rfl, "right_from_left", false)?;
    let world_from_left = match doc.find(&["world_from_left"]) {
        Some((_, v)) => Some(pose_from_value(doc, v, "world_from_left", false)?),
        None => None,
    };
    let rig = build_rig(
        doc,
        kl,
        dl,
        kr,
        dr,
        right_from_left,
        world_from_left.unwrap_or_else(Pose::identity),
    )?;
    Ok(LoadedRig {
        rig,
        format: RigFormat::Drape,
        world_pose_given: world_from_left.is_some(),
        notes: Vec::new(),
    })
}

fn lens_from_value(
    doc: &Doc,
    v: &Value,
    name: &str,
) -> Result<(Intrinsics, Distortion), RigFileError> {
    doc.check_keys(v, name, &LENS_KEYS)?;
    let size = |key: &str| doc.size(doc.child(v, name, key)?, &format!("{name}.{key}"));
    let k = Intrinsics {
        fx: doc.number_at(v, name, "fx")?,
        fy: doc.number_at(v, name, "fy")?,
        cx: doc.number_at(v, name, "cx")?,
        cy: doc.number_at(v, name, "cy")?,
        width_px: size("width_px")?,
        height_px: size("height_px")?,
    };
    k.validate().map_err(|e| doc.invalid(name, e.to_string()))?;
    let d = match v.get("distortion") {
        None => Distortion::NONE,
        Some(d) => {
            let field = format!("{name}.distortion");
            doc.check_keys(d, &field, &DISTORTION_KEYS)?;
            let c = |key: &str| match d.get(key) {
                None => Ok(0.0),
                Some(x) => doc.number(x, &format!("{field}.{key}")),
            };
            Distortion {
                k1: c("k1")?,
                k2: c("k2")?,
                p1: c("p1")?,
                p2: c("p2")?,
                k3: c("k3")?,
            }
        }
    };
    Ok((k, d))
}

/// Builds a rig, naming the file when the camera crate refuses it.
pub(crate) fn build_rig(
    doc: &Doc,
    kl: Intrinsics,
    dl: Distortion,
    kr: Intrinsics,
    dr: Distortion,
    right_from_left: Pose,
    world_from_left: Pose,
) -> Result<StereoRig, RigFileError> {
    let left = Camera::new(kl, dl, world_from_left)
        .map_err(|e| doc.invalid("left camera", e.to_string()))?;
    Camera::new(kr, dr, Pose::identity())
        .map_err(|e| doc.invalid("right camera", e.to_string()))?;
    StereoRig::new(left, kr, dr, right_from_left)
        .map_err(|e| doc.invalid("right_from_left", e.to_string()))
}

/// The `drape.rig/1` document of a rig; `world_from_left` is included when
/// `with_world_pose`.
pub fn rig_to_value(rig: &StereoRig, with_world_pose: bool) -> Value {
    let lens = |c: &Camera| {
        let (k, d) = (c.intrinsics(), c.distortion());
        json!({
            "width_px": k.width_px, "height_px": k.height_px,
            "fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy,
            "distortion": {"k1": d.k1, "k2": d.k2, "p1": d.p1, "p2": d.p2, "k3": d.k3},
        })
    };
    let mut v = json!({
        "format": RIG_FORMAT,
        "left": lens(rig.left()),
        "right": lens(rig.right()),
        "right_from_left": pose_to_value(&rig.right_from_left()),
    });
    if with_world_pose {
        v["world_from_left"] = pose_to_value(rig.world_from_left());
    }
    v
}

/// Writes a rig as `drape.rig/1`.
pub fn write_rig(
    path: impl AsRef<Path>,
    rig: &StereoRig,
    with_world_pose: bool,
) -> Result<(), RigFileError> {
    write_rig_json(path.as_ref(), &rig_to_value(rig, with_world_pose))
}

/// Writes a calibration file's JSON (a rig's, a pose's) as every JSON file
/// ([`crate::file_error::write_json_file`]), naming the file in the error.
pub(crate) fn write_rig_json(path: &Path, value: &Value) -> Result<(), RigFileError> {
    crate::file_error::write_json_file(path, value, crate::file_error::JsonLayout::Pretty).map_err(
        |source| RigFileError::Write {
            path: path.display().to_string(),
            source,
        },
    )
}

/// Writes a calibration file's YAML text, naming the file in the error.
pub(crate) fn write_yaml(path: &Path, text: &str) -> Result<(), RigFileError> {
    crate::file_error::write_text(path, text).map_err(|source| RigFileError::Write {
        path: path.display().to_string(),
        source,
    })
}

/// `drape rig check`'s record (`drape.rig_check/1`) of the rig read from
/// `spec` as `loaded`, checked as `report`: the format recognised, the
/// baseline, both cameras' focal lengths and fields of view, the rotation
/// between them, whether they are rectified (and why not), whether the
/// file placed the rig in a world, and the reader's notes and the check's
/// warnings.
pub fn rig_check_value(spec: &str, loaded: &LoadedRig, report: &RigReport) -> Value {
    let [fl, fr] = report.focal_lengths_px;
    let [vl, vr] = report.fields_of_view_deg;
    json!({
        "format": "drape.rig_check/1",
        "rig": spec,
        "recognised_as": loaded.format.name(),
        "baseline_m": report.baseline_m,
        "focal_lengths_px": {"left": fl, "right": fr},
        "fields_of_view_deg": {"left": vl, "right": vr},
        "rotation_between_deg": report.rotation_between_deg,
        "rectified": report.rectified,
        "rectification_issues": report.rectification_issues,
        "world_pose_given": loaded.world_pose_given,
        "notes": loaded.notes,
        "warnings": report.warnings,
    })
}
