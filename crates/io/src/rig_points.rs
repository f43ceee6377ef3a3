//! The files of `drape rig triangulate` and `drape rig project`.
//!
//! Pixel pairs (pixels as in the images, distorted; `null` where a camera
//! does not see the point):
//! ```json
//! {"format": "drape.pairs/1", "pairs": [{"left": [u, v], "right": [u, v]}, ...]}
//! ```
//! Points (only `xyz` is read, but `frame`, `world_is_left_camera` and
//! `reprojection_error_px`, which `drape rig triangulate` writes, are
//! allowed, and `world_is_left_camera` must agree with the rig the points
//! are projected with; `null` where no point could be made):
//! ```json
//! {"format": "drape.points/1", "frame": "world", "world_is_left_camera": false,
//!  "points": [{"xyz": [x, y, z], "reprojection_error_px": [left, right]}, ...]}
//! ```
//! `format` is optional on reading, so hand-written files work; any other
//! key is refused (a misspelt key must not pass unnoticed).

use std::path::Path;

use drape_camera::Triangulation;
use drape_geom::{Point2, Point3};
use serde_json::{Value, json};

use crate::rig::RigFileError;
use crate::rig_value::{Doc, read_doc};

/// The `format` of a pairs file.
pub const PAIRS_FORMAT: &str = "drape.pairs/1";
/// The `format` of a points file.
pub const POINTS_FORMAT: &str = "drape.points/1";

fn list<'a>(doc: &'a Doc, key: &'static str) -> Result<&'a Vec<Value>, RigFileError> {
    let (_, v) = doc.require(&[key])?;
    v.as_array()
        .ok_or_else(|| doc.invalid(key, "expected a list"))
}

/// `entry[key]` as N numbers, or `None` when null; `field` names it in
/// errors. An absent key is an error: a misspelt key must not pass for a
/// point nobody sees.
fn optional<const N: usize>(
    doc: &Doc,
    entry: &Value,
    key: &str,
    field: &str,
) -> Result<Option<[f64; N]>, RigFileError> {
    match entry.get(key) {
        None => Err(doc.missing(field)),
        Some(Value::Null) => Ok(None),
        Some(v) => doc.array::<N>(v, field).map(Some),
    }
}

/// Reads a pairs file: `[left, right]` per pair.
pub fn read_pairs(path: impl AsRef<Path>) -> Result<Vec<[Option<Point2>; 2]>, RigFileError> {
    let doc = read_doc(path.as_ref())?;
    doc.check_keys(&doc.value, "", &["format", "pairs"])?;
    list(&doc, "pairs")?
        .iter()
        .enumerate()
        .map(|(i, pair)| {
            doc.check_keys(pair, &format!("pairs[{i}]"), &["left", "right"])?;
            let left = optional::<2>(&doc, pair, "left", &format!("pairs[{i}].left"))?;
            let right = optional::<2>(&doc, pair, "right", &format!("pairs[{i}].right"))?;
            Ok([left.map(Point2::from), right.map(Point2::from)])
        })
        .collect()
}

/// How far outside its image a pixel may lie, pixels: a corner detector's
/// subpixel result at the border; farther, the pixel was not seen in that
/// image (another resolution, or the columns swapped with the rows).
pub const PIXEL_MARGIN_PX: f64 = 1.0;

/// Refuses a pixel of `pairs` (read from the file `path`) that lies
/// outside its camera's image by more than [`PIXEL_MARGIN_PX`].
pub fn check_pairs_in_images(
    path: impl AsRef<Path>,
    pairs: &[[Option<Point2>; 2]],
    rig: &drape_camera::StereoRig,
) -> Result<(), RigFileError> {
    let cameras = [("left", rig.left()), ("right", rig.right())];
    for (i, pair) in pairs.iter().enumerate() {
        for ((view, camera), pixel) in cameras.iter().zip(pair) {
            let Some(p) = pixel else { continue };
            let (w, h) = camera.image_size();
            let m = PIXEL_MARGIN_PX + 0.5;
            let inside =
                (-m..w as f64 - 1.0 + m).contains(&p.x) && (-m..h as f64 - 1.0 + m).contains(&p.y);
            if !inside {
                return Err(RigFileError::Invalid {
                    path: path.as_ref().display().to_string(),
                    field: format!("pairs[{i}].{view}"),
                    reason: format!(
                        "pixel ({}, {}) is outside the {view} camera's {w}x{h} image; give pixels of the images the rig was calibrated for",
                        p.x, p.y
                    ),
                });
            }
        }
    }
    Ok(())
}

/// The pairs document.
pub fn pairs_to_value(pairs: &[[Option<Point2>; 2]]) -> Value {
    let px = |p: &Option<Point2>| p.map_or(Value::Null, |p| json!([p.x, p.y]));
    let pairs: Vec<Value> = pairs
        .iter()
        .map(|[l, r]| json!({"left": px(l), "right": px(r)}))
        .collect();
    json!({"format": PAIRS_FORMAT, "pairs": pairs})
}

/// Reads a points file: the `xyz` of each point.
pub fn read_points(path: impl AsRef<Path>) -> Result<Vec<Option<Point3>>, RigFileError> {
    points_of(&read_doc(path.as_ref())?)
}

/// The `xyz` of each point of a points document.
fn points_of(doc: &Doc) -> Result<Vec<Option<Point3>>, RigFileError> {
    doc.check_keys(
        &doc.value,
        "",
        &["format", "frame", "world_is_left_camera", "points"],
    )?;
    list(doc, "points")?
        .iter()
        .enumerate()
        .map(|(i, p)| {
            doc.check_keys(
                p,
                &format!("points[{i}]"),
                &["xyz", "reprojection_error_px"],
            )?;
            Ok(optional::<3>(doc, p, "xyz", &format!("points[{i}].xyz"))?.map(Point3::from))
        })
        .collect()
}

/// Reads a points file to project with a rig ([`read_points`]), refusing
/// one whose `world_is_left_camera` says its points are in another frame
/// than the rig's world: `world_pose_given` is whether the rig places its
/// cameras in a world. Without the key, the points are in the rig's world.
pub fn read_points_for_rig(
    path: impl AsRef<Path>,
    world_pose_given: bool,
) -> Result<Vec<Option<Point3>>, RigFileError> {
    let doc = read_doc(path.as_ref())?;
    let points = points_of(&doc)?;
    let field = "world_is_left_camera";
    match doc.value.get(field) {
        None => Ok(points),
        Some(Value::Bool(left)) if *left != world_pose_given => Ok(points),
        Some(Value::Bool(true)) => Err(doc.invalid(
            field,
            "the points are in the left camera's frame, but this rig places its cameras in a world: project them with the rig they were triangulated with",
        )),
        Some(Value::Bool(false)) => Err(doc.invalid(
            field,
            "the points are in a world, but this rig has no world pose (its world is the left camera's frame): give the rig with its world_from_left",
        )),
        Some(v) => Err(doc.invalid(field, format!("expected true or false, got {v}"))),
    }
}

/// The points document of triangulations (`None` → `null`).
pub fn points_to_value(points: &[Option<Triangulation>], world_is_left_camera: bool) -> Value {
    let points: Vec<Value> = points
        .iter()
        .map(|t| match t {
            Some(t) => {
                let p = t.point_in_world;
                json!({"xyz": [p.x, p.y, p.z], "reprojection_error_px": t.reprojection_error_px})
            }
            None => json!({"xyz": null, "reprojection_error_px": null}),
        })
        .collect();
    json!({
        "format": POINTS_FORMAT,
        "frame": "world",
        "world_is_left_camera": world_is_left_camera,
        "points": points,
    })
}
