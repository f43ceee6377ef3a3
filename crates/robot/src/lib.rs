//! What a robot cell gives drape's vision module, an [`Observation`] (one
//! look at the garment hanging from a gripper), and what it takes from the
//! controller, the actions of the [`Robot`] trait.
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
use drape_geom::{Pose, Real};

/// Which gripper; `"first"` or `"second"` in files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Hand {
    /// The gripper that holds the garment first (the hold).
    First,
    /// The gripper the vision module plans grasps for.
    Second,
}

impl Hand {
    /// The other gripper.
    pub fn other(self) -> Hand {
        match self {
            Hand::First => Hand::Second,
            Hand::Second => Hand::First,
        }
    }

    /// `"first"` or `"second"`.
    pub fn name(self) -> &'static str {
        match self {
            Hand::First => "first",
            Hand::Second => "second",
        }
    }
}

impl std::fmt::Display for Hand {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A two-armed cell as a controller drives it: look, move a gripper, close
/// it, open it. The simulated cell (`drape_world::Cell`) implements it; a
/// real robot would through an adapter over its arms' and cameras'
/// drivers. Nothing here reads the cell's ground truth.
pub trait Robot {
    /// Why an action failed.
    type Error: std::error::Error + Send + Sync + 'static;

    /// One look at the garment as it hangs now, from the gripper that holds
    /// it (the first when both do). Fails when no gripper holds it.
    fn observe(&mut self) -> Result<Observation, Self::Error>;

    /// Where a gripper is, `None` before it was ever placed.
    fn gripper_pose(&self, hand: Hand) -> Option<Pose>;

    /// Whether a gripper holds cloth.
    fn holds(&self, hand: Hand) -> bool;

    /// Moves a gripper to `world_from_grip`, gradually, carrying what it
    /// holds.
    fn move_gripper(&mut self, hand: Hand, world_from_grip: &Pose) -> Result<(), Self::Error>;

    /// Closes an open gripper where it is; `true` when it caught cloth (an
    /// empty close leaves it open).
    fn close(&mut self, hand: Hand) -> Result<bool, Self::Error>;

    /// Opens a gripper, letting go of what it holds; the garment settles.
    fn open(&mut self, hand: Hand) -> Result<(), Self::Error>;

    /// The robot's own clock, seconds since the cell was set up: what its
    /// arm motions, gripper closing and opening, and waits for the cloth to
    /// come to rest took, as the robot would take them, never the time a
    /// computer took to simulate or plan them. The cell keeps it; a
    /// controller only reads it to record what each action cost.
    fn clock_s(&self) -> Real;
}
use drape_imaging::Mask;
use image::{ImageBuffer, Luma, RgbImage};

/// A depth image, the conventions every producer and reader of depth in
/// drape keeps:
///
/// - each pixel holds `Z`, the depth in **metres along its camera's optical
///   axis** (the camera frame's +Z, OpenCV's convention), not the length of
///   the ray through the pixel: a plane facing the camera squarely reads
///   the same `Z` at every pixel;
/// - it is **aligned with its camera's image pixel for pixel**: the same
///   size, and pixel `(u, v)` of the depth is the point seen at pixel
///   `(u, v)` of the colour image (a depth camera's "aligned to colour"
///   output; the rig's intrinsics of that camera apply to both);
/// - **NaN where the sensor measured nothing** (a driver's 0 is read as
///   NaN), and never a placeholder such as 0 or +∞.
///
/// Files hold it as drivers write it (`drape_io::depth`): a 16-bit PNG in
/// millimetres, 0 for none, or a 32-bit float TIFF in metres.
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
    /// Optional depth per view, from a sensor that measures it (a stereo or
    /// time-of-flight depth camera aligned with that view's camera; see
    /// [`DepthImage`] for the conventions). Either view, both or neither
    /// may have one. The grasp registers the decided shape to it where a
    /// view has one (`drape-register`); without, every stage works on the
    /// images alone.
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
