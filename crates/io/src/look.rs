//! Look folders: one look of a stereo rig, as a camera cell saves it and as
//! `drape scene` writes it: `left.png`, `right.png` (or `.jpg`),
//! `depth_left.png`, `depth_right.png` (each camera's sensor depth, as a
//! depth camera's driver saves it: 16-bit, millimetres along the optical
//! axis, 0 = no reading; or float TIFF in metres; see [`crate::depth`]),
//! `rig.json` (any rig format [`crate::rig`] reads) and `grip.json`
//! (`drape.pose/1`). A scene folder's further looks are the folders
//! `look_2`, `look_3`, … inside it ([`look_dir`]). What else a scene folder
//! holds (the garment as measured, and the truth, for benchmarks and tests)
//! is written and read by `drape-scenes`, beside the simulated cell.
//!
//! Before the sensor depth, drape wrote the exact depth and masks as
//! `depth_*.png` and `mask_*.png`. A folder in that layout (a `mask_left.png`
//! or `mask_right.png`, and no `truth_depth_*.png`) is read as a look
//! without depth: its `depth_*.png` is the renderer's truth, which no camera
//! gives ([`is_old_layout`]).

use std::path::{Path, PathBuf};

use drape_robot::Observation;

use crate::depth::DepthFileError;
use crate::image::ImageFileError;
use crate::rig::RigFileError;

/// Why a look folder could not be read.
#[derive(Debug, thiserror::Error)]
pub enum LookFileError {
    /// An image is missing or cannot be decoded.
    #[error(transparent)]
    Image(#[from] ImageFileError),
    /// The rig or the grip cannot be read.
    #[error(transparent)]
    Rig(#[from] RigFileError),
    /// A depth map cannot be read, or does not fit its image.
    #[error(transparent)]
    Depth(#[from] DepthFileError),
    /// An image does not fit the rig's camera.
    #[error(transparent)]
    Look(#[from] drape_robot::ObservationError),
}

/// The folder of a scene's look `number` (2 for the first further look).
pub fn look_dir(scene_dir: impl AsRef<Path>, number: usize) -> PathBuf {
    scene_dir.as_ref().join(format!("look_{number}"))
}

/// The further looks' folders of a scene folder, `look_2` on while they
/// exist.
pub fn further_look_dirs(scene_dir: impl AsRef<Path>) -> Vec<PathBuf> {
    let scene_dir = scene_dir.as_ref();
    (2..)
        .map(|n| look_dir(scene_dir, n))
        .take_while(|dir| dir.is_dir())
        .collect()
}

/// Reads the look in `dir` (`left.png`, `right.png`, or `left.jpg`,
/// `right.jpg` where there is no PNG, as camera drivers save them;
/// `rig.json` in any rig format, sized by the left image when it says no
/// size; `grip.json`; and each camera's depth map when there is one,
/// [`depth_file`]) as the vision module sees it.
pub fn read_look(dir: impl AsRef<Path>) -> Result<Observation, LookFileError> {
    let dir = dir.as_ref();
    let image = |side: &str| {
        let png = dir.join(format!("{side}.png"));
        let jpg = dir.join(format!("{side}.jpg"));
        crate::image::read_rgb_image(match !png.exists() && jpg.exists() {
            true => jpg,
            false => png,
        })
    };
    let images = [image("left")?, image("right")?];
    let options = crate::rig::RigReadOptions {
        image_size: Some((images[0].width(), images[0].height())),
        ..Default::default()
    };
    let rig = crate::rig::read_rig_file(dir.join("rig.json"), &options)?.rig;
    let world_from_grip = crate::pose::read_pose(dir.join("grip.json"))?;
    let sizes = images.each_ref().map(|image| image.dimensions());
    let [left, right] = [("left", sizes[0]), ("right", sizes[1])].map(|(side, size)| {
        depth_file(dir, side)
            .map(|p| crate::depth::read_depth(p, size))
            .transpose()
    });
    let depth = [left?, right?];
    Ok(Observation::new(images, rig, world_from_grip)?.with_depth(depth)?)
}

/// The sensor depth map of camera `side` (`"left"`, `"right"`) in the look
/// folder `dir`: `depth_<side>.png`, else `depth_<side>.tiff` or `.tif`;
/// `None` when there is none, or when the folder is of the old layout
/// ([`is_old_layout`]), whose `depth_*.png` is the truth.
pub fn depth_file(dir: impl AsRef<Path>, side: &str) -> Option<PathBuf> {
    let dir = dir.as_ref();
    if is_old_layout(dir) {
        return None;
    }
    ["png", "tiff", "tif"]
        .iter()
        .map(|ext| dir.join(format!("depth_{side}.{ext}")))
        .find(|p| p.is_file())
}

/// Whether the look folder `dir` was written by a drape from before the
/// sensor depth, which named the renderer's exact masks and depth
/// `mask_*.png` and `depth_*.png`: it holds a `mask_left.png` or
/// `mask_right.png` and no `truth_depth_left.png`. No camera driver writes
/// masks beside its images, and drape now writes the truth as
/// `truth_*.png`.
pub fn is_old_layout(dir: impl AsRef<Path>) -> bool {
    let has = |name: &str| dir.as_ref().join(name).is_file();
    (has("mask_left.png") || has("mask_right.png")) && !has("truth_depth_left.png")
}
