//! What a robot cell gives drape's vision module: an [`Observation`], one
//! look at the garment hanging from the first gripper.
//!
//! Both sides of the project produce it: a real cell from its cameras, its
//! calibration and its arm's forward kinematics; the simulated cell
//! (`drape-world`) from its renderer. The vision crates (`estimate`, and
//! after it `grasp` and `verify`) read nothing else of the cell, so they run
//! the same on either.
//!
//! ```
//! use drape_camera::{StereoRig, StereoRigSpec};
//! use drape_geom::{Point3, Pose, Vector3};
//! use drape_robot::Observation;
//! use image::RgbImage;
//!
//! let rig = StereoRig::looking_at(
//!     &StereoRigSpec::default(),
//!     &Point3::new(0.0, -1.5, 1.2),
//!     &Point3::new(0.0, 0.0, 1.2),
//!     &Vector3::z(),
//! )
//! .unwrap();
//! let (w, h) = rig.left().image_size();
//! let images = [RgbImage::new(w, h), RgbImage::new(w, h)];
//! let look = Observation::new(images, rig, Pose::identity());
//! assert!(look.masks.iter().all(Option::is_none));
//! ```

use drape_camera::StereoRig;
use drape_geom::Pose;
use drape_imaging::Mask;
use image::{ImageBuffer, Luma, RgbImage};

/// A depth image: metres along the camera's optical axis per pixel, NaN
/// where the sensor measured nothing.
pub type DepthImage = ImageBuffer<Luma<f32>, Vec<f32>>;

/// One look at the hanging garment: what a real robot gives the vision
/// module, and all it gives. Index 0 of every pair is the left view.
#[derive(Clone, Debug)]
pub struct Observation {
    /// Left and right images, each of its camera's size.
    pub images: [RgbImage; 2],
    /// Optional garment masks per view (a segmentation the cell already
    /// has); when given, they replace the colour region of Section IV's
    /// step 1.
    pub masks: [Option<Mask>; 2],
    /// Optional depth per view, from a sensor that measures it.
    pub depth: [Option<DepthImage>; 2],
    /// The calibrated rig, in the world.
    pub rig: StereoRig,
    /// The first gripper's pose in the world (its grip frame: +Z the
    /// fingers, +Y the jaws' closing direction).
    pub world_from_grip: Pose,
}

impl Observation {
    /// A look of two images alone: no masks, no depth.
    pub fn new(images: [RgbImage; 2], rig: StereoRig, world_from_grip: Pose) -> Observation {
        Observation {
            images,
            masks: [None, None],
            depth: [None, None],
            rig,
            world_from_grip,
        }
    }
}
