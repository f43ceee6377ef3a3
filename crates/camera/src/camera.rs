//! One calibrated camera: a lens (intrinsics + distortion) and its pose
//! `world_from_camera`, in OpenCV's camera frame (+X right, +Y down, +Z along
//! the optical axis).

use drape_geom::{Dir3, Point2, Point3, Pose, Real, Vector3};
use nalgebra::Matrix2x3;

use crate::CameraError;
use crate::lens::{Distortion, Intrinsics, UndistortOptions};

/// A ray in the world: the camera centre and the unit direction through a
/// pixel (pointing out of the camera, into the scene).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// The camera's optical centre, in the world.
    pub origin: Point3,
    /// Unit direction, in the world.
    pub direction: Dir3,
}

impl Ray {
    /// The point `distance_m` along the ray.
    pub fn at(&self, distance_m: Real) -> Point3 {
        self.origin + self.direction.vector() * distance_m
    }
}

/// A calibrated camera. Constructed through [`Camera::new`], which validates
/// the lens and caches the inverse pose and the distortion's fold radius.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    intrinsics: Intrinsics,
    distortion: Distortion,
    world_from_camera: Pose,
    camera_from_world: Pose,
    fold_radius_sq: Real,
}

impl Camera {
    /// A camera with the given lens, placed at `world_from_camera`.
    pub fn new(
        intrinsics: Intrinsics,
        distortion: Distortion,
        world_from_camera: Pose,
    ) -> Result<Camera, CameraError> {
        intrinsics.validate()?;
        distortion.validate()?;
        let finite = world_from_camera
            .translation
            .vector
            .iter()
            .all(|v| v.is_finite())
            && world_from_camera
                .rotation
                .coords
                .iter()
                .all(|v| v.is_finite());
        if !finite {
            return Err(CameraError::NotFinite {
                field: "world_from_camera",
            });
        }
        Ok(Camera {
            intrinsics,
            distortion,
            world_from_camera,
            camera_from_world: world_from_camera.inverse(),
            fold_radius_sq: distortion.fold_radius_sq(),
        })
    }

    /// The pinhole intrinsics.
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }

    /// The lens distortion.
    pub fn distortion(&self) -> &Distortion {
        &self.distortion
    }

    /// Where the camera sits: maps camera coordinates into the world.
    pub fn world_from_camera(&self) -> &Pose {
        &self.world_from_camera
    }

    /// The inverse pose: maps world coordinates into the camera frame.
    pub fn camera_from_world(&self) -> &Pose {
        &self.camera_from_world
    }

    /// Image size `(width, height)`, pixels.
    pub fn image_size(&self) -> (u32, u32) {
        (self.intrinsics.width_px, self.intrinsics.height_px)
    }

    /// Squared normalized radius beyond which the distortion model folds
    /// back (see [`Distortion::fold_radius_sq`]); no projection beyond it.
    pub fn fold_radius_sq(&self) -> Real {
        self.fold_radius_sq
    }

    /// The same lens at another pose.
    pub fn with_world_from_camera(&self, world_from_camera: Pose) -> Camera {
        Camera {
            world_from_camera,
            camera_from_world: world_from_camera.inverse(),
            ..self.clone()
        }
    }

    /// The optical centre in the world.
    pub fn centre_in_world(&self) -> Point3 {
        Point3::from(self.world_from_camera.translation.vector)
    }

    /// The optical axis (+Z of the camera) in the world.
    pub fn optical_axis_in_world(&self) -> Dir3 {
        Dir3::new(self.world_from_camera.rotation * Vector3::z())
            .expect("rotations keep unit length")
    }

    /// Pixel of a world point, distortion applied. `None` when the point is
    /// on or behind the camera plane (`z ≤ 0` in the camera frame) or beyond
    /// the distortion's fold. The pixel may lie outside the image; see
    /// [`Camera::project_in_image`].
    #[inline]
    pub fn project(&self, p_in_world: &Point3) -> Option<Point2> {
        self.project_from_camera_frame(&(self.camera_from_world * p_in_world))
    }

    /// [`Camera::project`] for a point already in the camera frame.
    #[inline]
    pub fn project_from_camera_frame(&self, p_in_camera: &Point3) -> Option<Point2> {
        let xn = self.normalized(p_in_camera)?;
        Some(
            self.intrinsics
                .pixel_from_normalized(&self.distortion.distort(&xn)),
        )
    }

    /// [`Camera::project`], but `None` also when the pixel is off the image.
    pub fn project_in_image(&self, p_in_world: &Point3) -> Option<Point2> {
        self.project(p_in_world)
            .filter(|px| self.intrinsics.contains(px))
    }

    /// Projects every point into `pixels` (cleared first), the allocation-free
    /// form of [`Camera::project`] for hot loops.
    pub fn project_into(&self, points_in_world: &[Point3], pixels: &mut Vec<Option<Point2>>) {
        pixels.clear();
        pixels.extend(points_in_world.iter().map(|p| self.project(p)));
    }

    #[inline]
    fn normalized(&self, p_in_camera: &Point3) -> Option<Point2> {
        if p_in_camera.z.is_nan() || p_in_camera.z <= 0.0 {
            return None;
        }
        let xn = Point2::new(p_in_camera.x / p_in_camera.z, p_in_camera.y / p_in_camera.z);
        (xn.coords.norm_squared() < self.fold_radius_sq).then_some(xn)
    }

    /// The pixel of a point in the camera frame and the Jacobian
    /// `∂pixel / ∂p_in_camera` (2×3), for refinement by least squares.
    pub fn project_with_jacobian_camera_frame(
        &self,
        p_in_camera: &Point3,
    ) -> Option<(Point2, Matrix2x3<Real>)> {
        let xn = self.normalized(p_in_camera)?;
        let (xd, d_xd_d_xn) = self.distortion.distort_with_jacobian(&xn);
        let iz = 1.0 / p_in_camera.z;
        // ∂(x, y)/∂(X, Y, Z) for x = X/Z, y = Y/Z.
        let d_xn_d_p = Matrix2x3::new(iz, 0.0, -xn.x * iz, 0.0, iz, -xn.y * iz);
        let mut j = d_xd_d_xn * d_xn_d_p;
        j.row_mut(0).scale_mut(self.intrinsics.fx);
        j.row_mut(1).scale_mut(self.intrinsics.fy);
        Some((self.intrinsics.pixel_from_normalized(&xd), j))
    }

    /// Ideal (undistorted) normalized coordinates of a pixel: the point on
    /// the plane `z = 1` of the camera frame whose projection is `pixel`.
    pub fn undistort_normalized(&self, pixel: &Point2) -> Result<Point2, CameraError> {
        self.undistort_normalized_with(pixel, &UndistortOptions::default())
    }

    /// [`Camera::undistort_normalized`] with explicit stopping rules.
    pub fn undistort_normalized_with(
        &self,
        pixel: &Point2,
        options: &UndistortOptions,
    ) -> Result<Point2, CameraError> {
        let xd = self.intrinsics.normalized_from_pixel(pixel);
        if self.distortion.is_none() {
            return if xd.x.is_finite() && xd.y.is_finite() {
                Ok(xd)
            } else {
                Err(CameraError::NotFinite { field: "pixel" })
            };
        }
        self.distortion.undistort(&xd, self.fold_radius_sq, options)
    }

    /// The pixel an ideal pinhole with the same `K` would have seen
    /// (OpenCV's `undistortPoints(..., P = K)`).
    pub fn undistort_pixel(&self, pixel: &Point2) -> Result<Point2, CameraError> {
        Ok(self
            .intrinsics
            .pixel_from_normalized(&self.undistort_normalized(pixel)?))
    }

    /// The ray through a pixel, in the world. `None` if the pixel cannot be
    /// undistorted (beyond the lens model's fold, or not finite).
    pub fn ray(&self, pixel: &Point2) -> Option<Ray> {
        let xn = self.undistort_normalized(pixel).ok()?;
        let d_in_camera = Vector3::new(xn.x, xn.y, 1.0);
        Some(Ray {
            origin: self.centre_in_world(),
            direction: Dir3::new(self.world_from_camera.rotation * d_in_camera)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn camera() -> Camera {
        let k = crate::lens::vga(600.0, 605.0, 330.0, 236.0);
        let d = Distortion {
            k1: -0.25,
            k2: 0.08,
            p1: 0.001,
            p2: -0.0005,
            k3: 0.02,
        };
        let pose = Pose::new(Vector3::new(0.1, -1.0, 1.2), Vector3::new(1.3, 0.1, -0.2));
        Camera::new(k, d, pose).unwrap()
    }

    #[test]
    fn ray_through_a_projection_hits_the_point() {
        let cam = camera();
        let p = cam.world_from_camera() * Point3::new(0.2, -0.1, 1.5);
        let px = cam.project(&p).unwrap();
        let ray = cam.ray(&px).unwrap();
        let distance = (p - ray.origin).norm();
        assert_relative_eq!(ray.at(distance), p, epsilon = 1e-9);
    }

    #[test]
    fn behind_the_camera_has_no_projection() {
        let cam = camera();
        let behind = cam.world_from_camera() * Point3::new(0.0, 0.0, -1.0);
        assert!(cam.project(&behind).is_none());
        let on_plane = cam.world_from_camera() * Point3::new(1.0, 0.0, 0.0);
        assert!(cam.project(&on_plane).is_none());
    }

    #[test]
    fn projection_jacobian_matches_finite_differences() {
        let cam = camera();
        let p = Point3::new(0.3, 0.2, 1.1);
        let (_, j) = cam.project_with_jacobian_camera_frame(&p).unwrap();
        let h = 1e-7;
        for c in 0..3 {
            let mut e = Vector3::zeros();
            e[c] = h;
            let fd = (cam.project_from_camera_frame(&(p + e)).unwrap()
                - cam.project_from_camera_frame(&(p - e)).unwrap())
                / (2.0 * h);
            assert_relative_eq!(j.column(c).into_owned(), fd, epsilon = 1e-5);
        }
    }

    #[test]
    fn bad_lens_is_refused() {
        let cam = camera();
        let bad = Intrinsics {
            fy: Real::NAN,
            ..*cam.intrinsics()
        };
        let e = Camera::new(bad, Distortion::NONE, Pose::identity())
            .unwrap_err()
            .to_string();
        assert!(e.contains("fy"), "{e}");
    }
}
