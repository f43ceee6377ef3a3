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
//! let look = Observation::new(images, rig, Pose::identity()).unwrap();
//! assert!(look.masks().iter().all(Option::is_none));
//!
//! // An image of another size is refused when the look is made.
//! let small = [RgbImage::new(w / 2, h / 2), RgbImage::new(w, h)];
//! let refused = Observation::new(small, look.rig().clone(), Pose::identity());
//! assert_eq!(refused.unwrap_err().view, "left");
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
///
/// It is checked once, when it is made: every image, mask and depth is of
/// its camera's size ([`ObservationError`] says which is not). The fields
/// are read through their getters, so no stage after the check can meet a
/// look that fails it, and none checks again.
#[derive(Clone, Debug)]
pub struct Observation {
    images: [RgbImage; 2],
    masks: [Option<Mask>; 2],
    depth: [Option<DepthImage>; 2],
    rig: StereoRig,
    world_from_grip: Pose,
}

/// The two views' names in messages, index 0 the left.
const VIEWS: [&str; 2] = ["left", "right"];

/// What an observation is made of, of the wrong size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layer {
    /// A colour image.
    Image,
    /// A garment mask.
    Mask,
    /// A depth image.
    Depth,
}

impl std::fmt::Display for Layer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Layer::Image => "image",
            Layer::Mask => "mask",
            Layer::Depth => "depth",
        })
    }
}

/// An observation that cannot be: one of its images, masks or depths is
/// not of its camera's size.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the {view} {layer} is {}x{} but the rig's {view} camera is {}x{}", got.0, got.1, camera.0, camera.1)]
pub struct ObservationError {
    /// `"left"` or `"right"`.
    pub view: &'static str,
    /// Which of the view's layers.
    pub layer: Layer,
    /// Its width and height, pixels.
    pub got: (u32, u32),
    /// The camera's image size.
    pub camera: (u32, u32),
}

impl Observation {
    /// A look of two images alone: no masks, no depth. Fails when an image
    /// is not of its camera's size.
    pub fn new(
        images: [RgbImage; 2],
        rig: StereoRig,
        world_from_grip: Pose,
    ) -> Result<Observation, ObservationError> {
        let look = Observation {
            images,
            masks: [None, None],
            depth: [None, None],
            rig,
            world_from_grip,
        };
        for k in 0..2 {
            look.check(k, Layer::Image, look.images[k].dimensions())?;
        }
        Ok(look)
    }

    /// The same look with these garment masks (replacing any it had).
    /// Fails when a mask is not of its camera's size.
    pub fn with_masks(mut self, masks: [Option<Mask>; 2]) -> Result<Observation, ObservationError> {
        for (k, mask) in masks.iter().enumerate() {
            if let Some(mask) = mask {
                self.check(k, Layer::Mask, (mask.width() as u32, mask.height() as u32))?;
            }
        }
        self.masks = masks;
        Ok(self)
    }

    /// The same look with these depths (replacing any it had; `[None,
    /// None]` for a look of the images alone). Fails when a depth is not
    /// of its camera's size.
    pub fn with_depth(
        mut self,
        depth: [Option<DepthImage>; 2],
    ) -> Result<Observation, ObservationError> {
        for (k, depth) in depth.iter().enumerate() {
            if let Some(depth) = depth {
                self.check(k, Layer::Depth, depth.dimensions())?;
            }
        }
        self.depth = depth;
        Ok(self)
    }

    /// The same look without its depths: what a cell without a depth
    /// sensor would have given.
    pub fn without_depth(mut self) -> Observation {
        self.depth = [None, None];
        self
    }

    /// Left and right images, each of its camera's size.
    pub fn images(&self) -> &[RgbImage; 2] {
        &self.images
    }

    /// Optional garment masks per view (a segmentation the cell already
    /// has), each of its camera's size; when given, they replace the colour
    /// region of Section IV's step 1.
    pub fn masks(&self) -> &[Option<Mask>; 2] {
        &self.masks
    }

    /// Optional depth per view, from a sensor that measures it (a stereo or
    /// time-of-flight depth camera aligned with that view's camera; see
    /// [`DepthImage`] for the conventions). Either view, both or neither
    /// may have one. The grasp registers the decided shape to it where a
    /// view has one (`drape-register`); without, every stage works on the
    /// images alone.
    pub fn depth(&self) -> &[Option<DepthImage>; 2] {
        &self.depth
    }

    /// The calibrated rig, in the world.
    pub fn rig(&self) -> &StereoRig {
        &self.rig
    }

    /// The first gripper's pose in the world (its grip frame: +Z the
    /// fingers, +Y the jaws' closing direction).
    pub fn world_from_grip(&self) -> &Pose {
        &self.world_from_grip
    }

    /// An error unless `size` is view `k`'s camera's image size.
    fn check(&self, k: usize, layer: Layer, got: (u32, u32)) -> Result<(), ObservationError> {
        let camera = [self.rig.left(), self.rig.right()][k].image_size();
        if got == camera {
            Ok(())
        } else {
            Err(ObservationError {
                view: VIEWS[k],
                layer,
                got,
                camera,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use drape_camera::StereoRigSpec;
    use drape_geom::{Point3, Vector3};

    fn rig() -> StereoRig {
        let spec = StereoRigSpec::default();
        let (centre, target) = (Point3::new(0.0, -1.5, 1.2), Point3::new(0.0, 0.0, 1.2));
        StereoRig::looking_at(&spec, &centre, &target, &Vector3::z()).unwrap()
    }

    fn look() -> Observation {
        let (w, h) = rig().left().image_size();
        Observation::new(
            [RgbImage::new(w, h), RgbImage::new(w, h)],
            rig(),
            Pose::identity(),
        )
        .unwrap()
    }

    #[test]
    fn each_layer_of_another_size_is_refused_naming_its_view() {
        let (w, h) = rig().right().image_size();
        let refused = Observation::new(
            [RgbImage::new(w, h), RgbImage::new(w + 1, h)],
            rig(),
            Pose::identity(),
        )
        .unwrap_err();
        assert_eq!(
            refused,
            ObservationError {
                view: "right",
                layer: Layer::Image,
                got: (w + 1, h),
                camera: (w, h),
            }
        );
        let mask = Mask::new(w as usize, h as usize - 1);
        let refused = look().with_masks([None, Some(mask)]).unwrap_err();
        assert_eq!((refused.view, refused.layer), ("right", Layer::Mask));
        assert_eq!(
            refused.to_string(),
            format!(
                "the right mask is {w}x{} but the rig's right camera is {w}x{h}",
                h - 1
            )
        );
        let depth = DepthImage::new(w / 2, h / 2);
        let refused = look().with_depth([Some(depth), None]).unwrap_err();
        assert_eq!((refused.view, refused.layer), ("left", Layer::Depth));
    }

    #[test]
    fn layers_of_the_cameras_size_are_kept_and_depth_can_be_taken_away() {
        let (w, h) = rig().left().image_size();
        let depth = DepthImage::from_pixel(w, h, image::Luma([1.5]));
        let deep = look().with_depth([None, Some(depth.clone())]).unwrap();
        assert!(deep.depth()[0].is_none());
        assert_eq!(deep.depth()[1].as_ref(), Some(&depth));
        let masked = deep
            .with_masks([Some(Mask::new(w as usize, h as usize)), None])
            .unwrap();
        assert!(masked.masks()[0].is_some() && masked.depth()[1].is_some());
        let flat = masked.without_depth();
        assert!(flat.depth().iter().all(Option::is_none) && flat.masks()[0].is_some());
    }
}
