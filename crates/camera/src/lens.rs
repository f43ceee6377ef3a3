//! Pinhole intrinsics and OpenCV's five-coefficient lens distortion.
//!
//! A point `p_in_camera = (X, Y, Z)` with `Z > 0` has *normalized* (ideal
//! pinhole) coordinates `x = X / Z`, `y = Y / Z`. OpenCV's "plumb bob" model
//! (ROS `plumb_bob`, OpenCV `k1 k2 p1 p2 k3`) maps them to distorted
//! normalized coordinates
//!
//! ```text
//! r² = x² + y²,   radial = 1 + k1 r² + k2 r⁴ + k3 r⁶
//! x_d = x · radial + 2 p1 x y + p2 (r² + 2 x²)
//! y_d = y · radial + p1 (r² + 2 y²) + 2 p2 x y
//! ```
//!
//! and the intrinsics map those to pixels: `u = fx x_d + cx`, `v = fy y_d + cy`,
//! with the centre of the top-left pixel at (0, 0) (OpenCV's convention), so
//! the image covers `[-0.5, width - 0.5) × [-0.5, height - 0.5)`.
//!
//! Undistortion inverts the polynomial by Newton's method on the 2×2 system
//! with the analytic Jacobian and a backtracking step, and reports failure
//! when the residual does not fall below the tolerance. The radial mapping
//! `r ↦ r · radial(r²)` is only invertible up to the first radius where its
//! derivative `1 + 3 k1 r² + 5 k2 r⁴ + 7 k3 r⁶` vanishes ("the fold"); beyond
//! it the model folds back and one distorted pixel has two pre-images, so
//! points beyond the fold have no projection and undistortion refuses them.

use drape_geom::{Point2, Real};
use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};

use crate::CameraError;

/// Pinhole intrinsics: focal lengths and principal point in pixels, and the
/// image size. Zero skew (OpenCV's calibration never estimates one).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Horizontal focal length, pixels (> 0).
    pub fx: Real,
    /// Vertical focal length, pixels (> 0).
    pub fy: Real,
    /// Principal point column, pixels (top-left pixel centre = 0).
    pub cx: Real,
    /// Principal point row, pixels.
    pub cy: Real,
    /// Image width, pixels (> 0).
    pub width_px: u32,
    /// Image height, pixels (> 0).
    pub height_px: u32,
}

impl Default for Intrinsics {
    /// The simulated cell's default: 640×480 with a 60° horizontal field of
    /// view (about a Kinect's or a ZED's at VGA), principal point centred.
    fn default() -> Self {
        Intrinsics::from_horizontal_fov(640, 480, 60f64.to_radians())
            .expect("the default field of view is valid")
    }
}

fn check_positive(field: &'static str, value: Real) -> Result<(), CameraError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(CameraError::InvalidParameter {
            field,
            value,
            requirement: "finite and > 0",
        })
    }
}

fn check_finite(field: &'static str, value: Real) -> Result<(), CameraError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(CameraError::InvalidParameter {
            field,
            value,
            requirement: "finite",
        })
    }
}

/// The longest focal length a calibration may have, pixels: a 2 m lens on
/// 2 µm pixels. Beyond it the value is a unit mistake, not a camera.
const MAX_FOCAL_PX: Real = 1e6;

fn check_at_most(
    field: &'static str,
    value: Real,
    max: Real,
    requirement: &'static str,
) -> Result<(), CameraError> {
    if value <= max {
        Ok(())
    } else {
        Err(CameraError::InvalidParameter {
            field,
            value,
            requirement,
        })
    }
}

impl Intrinsics {
    /// Checks every field: focal lengths finite, positive and at most 10⁶
    /// pixels, their ratio (pixel aspect) within 1:4 to 4:1, the principal
    /// point finite and within an image size of the image, the image size
    /// non-zero.
    pub fn validate(&self) -> Result<(), CameraError> {
        check_positive("fx", self.fx)?;
        check_positive("fy", self.fy)?;
        check_at_most("fx", self.fx, MAX_FOCAL_PX, "at most 1e6 px")?;
        check_at_most("fy", self.fy, MAX_FOCAL_PX, "at most 1e6 px")?;
        let aspect = self.fx / self.fy;
        if !(0.25..=4.0).contains(&aspect) {
            return Err(CameraError::InvalidParameter {
                field: "fx/fy",
                value: aspect,
                requirement: "within 0.25 to 4 (the pixel aspect)",
            });
        }
        check_finite("cx", self.cx)?;
        check_finite("cy", self.cy)?;
        check_positive("width_px", self.width_px as Real)?;
        check_positive("height_px", self.height_px as Real)?;
        let (w, h) = (self.width_px as Real, self.height_px as Real);
        if !(-w..=2.0 * w).contains(&self.cx) {
            return Err(CameraError::InvalidParameter {
                field: "cx",
                value: self.cx,
                requirement: "within an image width of the image",
            });
        }
        if !(-h..=2.0 * h).contains(&self.cy) {
            return Err(CameraError::InvalidParameter {
                field: "cy",
                value: self.cy,
                requirement: "within an image height of the image",
            });
        }
        Ok(())
    }

    /// Square pixels, principal point at the image centre, and the given
    /// horizontal field of view (radians, in (0, π)).
    pub fn from_horizontal_fov(
        width_px: u32,
        height_px: u32,
        horizontal_fov_rad: Real,
    ) -> Result<Intrinsics, CameraError> {
        if !(horizontal_fov_rad > 0.0 && horizontal_fov_rad < std::f64::consts::PI) {
            return Err(CameraError::InvalidParameter {
                field: "horizontal_fov_rad",
                value: horizontal_fov_rad,
                requirement: "in (0, π)",
            });
        }
        let f = 0.5 * width_px as Real / (0.5 * horizontal_fov_rad).tan();
        let k = Intrinsics {
            fx: f,
            fy: f,
            cx: 0.5 * width_px as Real - 0.5,
            cy: 0.5 * height_px as Real - 0.5,
            width_px,
            height_px,
        };
        k.validate()?;
        Ok(k)
    }

    /// The intrinsics of the same lens imaged at another resolution: the
    /// field of view is kept, focal lengths and principal point scale with
    /// the image (pixel-centre convention respected: the image edge `-0.5`
    /// maps to `-0.5`).
    pub fn resized(&self, width_px: u32, height_px: u32) -> Intrinsics {
        let sx = width_px as Real / self.width_px as Real;
        let sy = height_px as Real / self.height_px as Real;
        Intrinsics {
            fx: self.fx * sx,
            fy: self.fy * sy,
            cx: (self.cx + 0.5) * sx - 0.5,
            cy: (self.cy + 0.5) * sy - 0.5,
            width_px,
            height_px,
        }
    }

    /// The camera matrix `K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]`.
    pub fn matrix(&self) -> drape_geom::Matrix3 {
        drape_geom::Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    /// Intrinsics from a camera matrix `K`; refuses skew and a bottom row
    /// other than `[0, 0, 1]` (named as `K[row][col]`).
    pub fn from_matrix(
        k: &drape_geom::Matrix3,
        width_px: u32,
        height_px: u32,
    ) -> Result<Intrinsics, CameraError> {
        let expect = [
            (0, 1, 0.0, "K[0][1] (skew)"),
            (1, 0, 0.0, "K[1][0]"),
            (2, 0, 0.0, "K[2][0]"),
        ];
        let expect_more = [(2, 1, 0.0, "K[2][1]"), (2, 2, 1.0, "K[2][2]")];
        for (r, c, want, field) in expect.into_iter().chain(expect_more) {
            let got = k[(r, c)];
            let scale = k[(0, 0)].abs().max(1.0);
            if !(got - want).abs().le(&(1e-9 * scale)) {
                return Err(CameraError::InvalidParameter {
                    field,
                    value: got,
                    requirement: if want == 0.0 {
                        "0 (a pinhole camera matrix)"
                    } else {
                        "1"
                    },
                });
            }
        }
        let intrinsics = Intrinsics {
            fx: k[(0, 0)],
            fy: k[(1, 1)],
            cx: k[(0, 2)],
            cy: k[(1, 2)],
            width_px,
            height_px,
        };
        intrinsics.validate()?;
        Ok(intrinsics)
    }

    /// Pixel of a (distorted) normalized point.
    #[inline]
    pub fn pixel_from_normalized(&self, xn: &Point2) -> Point2 {
        Point2::new(self.fx * xn.x + self.cx, self.fy * xn.y + self.cy)
    }

    /// (Distorted) normalized point of a pixel.
    #[inline]
    pub fn normalized_from_pixel(&self, px: &Point2) -> Point2 {
        Point2::new((px.x - self.cx) / self.fx, (px.y - self.cy) / self.fy)
    }

    /// Whether a pixel lies on the image: `[-0.5, w - 0.5) × [-0.5, h - 0.5)`.
    #[inline]
    pub fn contains(&self, px: &Point2) -> bool {
        px.x >= -0.5
            && px.y >= -0.5
            && px.x < self.width_px as Real - 0.5
            && px.y < self.height_px as Real - 0.5
    }

    /// Horizontal field of view of the ideal pinhole, radians (edge to edge).
    pub fn horizontal_fov_rad(&self) -> Real {
        ((self.cx + 0.5) / self.fx).atan()
            + ((self.width_px as Real - 0.5 - self.cx) / self.fx).atan()
    }

    /// Vertical field of view of the ideal pinhole, radians (edge to edge).
    pub fn vertical_fov_rad(&self) -> Real {
        ((self.cy + 0.5) / self.fy).atan()
            + ((self.height_px as Real - 0.5 - self.cy) / self.fy).atan()
    }
}

/// OpenCV's distortion coefficients `k1 k2 p1 p2 k3` (dimensionless; they act
/// on normalized coordinates). All zero means an ideal pinhole.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Distortion {
    /// Radial, r².
    pub k1: Real,
    /// Radial, r⁴.
    pub k2: Real,
    /// Tangential (decentering), first.
    pub p1: Real,
    /// Tangential (decentering), second.
    pub p2: Real,
    /// Radial, r⁶.
    pub k3: Real,
}

/// When undistortion stops, in normalized units (1e-12 is about 1e-9 px at a
/// focal length of 1000 px).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UndistortOptions {
    /// Most Newton iterations; 20 is far more than the 3-6 the polynomial
    /// needs inside the image.
    pub max_iterations: usize,
    /// Converged when `|distort(x) - target| ≤ tolerance`.
    pub tolerance: Real,
}

impl Default for UndistortOptions {
    fn default() -> Self {
        UndistortOptions {
            max_iterations: 20,
            tolerance: 1e-12,
        }
    }
}

impl Distortion {
    /// No distortion.
    pub const NONE: Distortion = Distortion {
        k1: 0.0,
        k2: 0.0,
        p1: 0.0,
        p2: 0.0,
        k3: 0.0,
    };

    /// From OpenCV's coefficient vector: 4 (`k1 k2 p1 p2`) or 5 values, or a
    /// longer vector (8, 12, 14: rational, thin-prism, tilt) whose extra
    /// terms are all zero. Anything else cannot be represented by this model.
    pub fn from_opencv(coefficients: &[Real]) -> Result<Distortion, CameraError> {
        if coefficients.len() < 4 {
            return Err(CameraError::UnsupportedDistortion(format!(
                "{} coefficients; expected 4 or 5 (k1 k2 p1 p2 [k3])",
                coefficients.len()
            )));
        }
        if let Some((i, v)) = coefficients
            .iter()
            .enumerate()
            .skip(5)
            .find(|(_, v)| **v != 0.0)
        {
            return Err(CameraError::UnsupportedDistortion(format!(
                "coefficient {i} is {v}; only OpenCV's k1 k2 p1 p2 k3 model is supported \
                 (rational, thin-prism and tilt terms must be zero)"
            )));
        }
        let at = |i: usize| coefficients.get(i).copied().unwrap_or(0.0);
        let d = Distortion {
            k1: at(0),
            k2: at(1),
            p1: at(2),
            p2: at(3),
            k3: at(4),
        };
        d.validate()?;
        Ok(d)
    }

    /// The OpenCV order `[k1, k2, p1, p2, k3]`.
    pub fn to_opencv(&self) -> [Real; 5] {
        [self.k1, self.k2, self.p1, self.p2, self.k3]
    }

    /// Every coefficient finite.
    pub fn validate(&self) -> Result<(), CameraError> {
        for (field, v) in ["k1", "k2", "p1", "p2", "k3"]
            .into_iter()
            .zip(self.to_opencv())
        {
            check_finite(field, v)?;
        }
        Ok(())
    }

    /// Whether every coefficient is zero.
    pub fn is_none(&self) -> bool {
        self.to_opencv().iter().all(|c| *c == 0.0)
    }

    /// Distorted normalized coordinates of ideal ones.
    #[inline]
    pub fn distort(&self, xn: &Point2) -> Point2 {
        let (x, y) = (xn.x, xn.y);
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        Point2::new(
            x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x),
            y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y,
        )
    }

    /// [`Distortion::distort`] and its Jacobian `∂(x_d, y_d) / ∂(x, y)`.
    #[inline]
    pub fn distort_with_jacobian(&self, xn: &Point2) -> (Point2, Matrix2<Real>) {
        let (x, y) = (xn.x, xn.y);
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        // d radial / d r²
        let dradial = self.k1 + r2 * (2.0 * self.k2 + 3.0 * r2 * self.k3);
        let dxx = radial + 2.0 * x * x * dradial + 2.0 * self.p1 * y + 6.0 * self.p2 * x;
        let dxy = 2.0 * x * y * dradial + 2.0 * self.p1 * x + 2.0 * self.p2 * y;
        let dyy = radial + 2.0 * y * y * dradial + 6.0 * self.p1 * y + 2.0 * self.p2 * x;
        (self.distort(xn), Matrix2::new(dxx, dxy, dxy, dyy))
    }

    /// The squared normalized radius of the fold: the first `r² > 0` where
    /// `d(r · radial)/dr = 1 + 3 k1 r² + 5 k2 r⁴ + 7 k3 r⁶` reaches zero, or
    /// infinity if it never does. Found once per camera by a scan in `r`
    /// (up to r = 20, i.e. 174° of view) and bisection.
    pub fn fold_radius_sq(&self) -> Real {
        let slope = |s: Real| 1.0 + s * (3.0 * self.k1 + s * (5.0 * self.k2 + s * 7.0 * self.k3));
        let steps = 4000;
        let r_max: Real = 20.0;
        let mut prev = 0.0;
        for i in 1..=steps {
            let r = r_max * i as Real / steps as Real;
            let s = r * r;
            if slope(s) <= 0.0 {
                let (mut lo, mut hi) = (prev, s);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if slope(mid) > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                return lo;
            }
            prev = s;
        }
        Real::INFINITY
    }

    /// Ideal normalized coordinates whose distortion is `xd`, by damped
    /// Newton iteration from `xd`. Fails (with the residual) when it does not
    /// converge or leaves the invertible region `r² < fold_radius_sq`.
    pub fn undistort(
        &self,
        xd: &Point2,
        fold_radius_sq: Real,
        options: &UndistortOptions,
    ) -> Result<Point2, CameraError> {
        let fail =
            |x: &Point2, residual: Real, iterations: usize| CameraError::UndistortionFailed {
                normalized: [x.x, x.y],
                residual,
                iterations,
            };
        if !(xd.x.is_finite() && xd.y.is_finite()) {
            return Err(fail(xd, Real::NAN, 0));
        }
        let mut x = *xd;
        let mut residual: Vector2<Real> = self.distort(&x) - xd;
        let mut norm = residual.norm();
        for iteration in 0..options.max_iterations {
            if norm <= options.tolerance {
                return Ok(x);
            }
            let (_, jacobian) = self.distort_with_jacobian(&x);
            let Some(step) = jacobian.lu().solve(&residual) else {
                return Err(fail(xd, norm, iteration));
            };
            // Backtrack until the residual falls (Newton's step is accepted
            // at once inside the image).
            let mut t = 1.0;
            loop {
                let candidate = x - step * t;
                let r: Vector2<Real> = self.distort(&candidate) - xd;
                let candidate_in_range = candidate.coords.norm_squared() < fold_radius_sq;
                if candidate_in_range && r.norm() < norm {
                    x = candidate;
                    residual = r;
                    norm = r.norm();
                    break;
                }
                t *= 0.5;
                if t < 1e-6 {
                    return Err(fail(xd, norm, iteration));
                }
            }
        }
        if norm <= options.tolerance {
            Ok(x)
        } else {
            Err(fail(xd, norm, options.max_iterations))
        }
    }
}

/// A 640 × 480 lens with focal lengths `fx`, `fy` and principal point `cx`,
/// `cy` (pixels): the image size of this crate's tests.
#[cfg(test)]
pub(crate) fn vga(fx: Real, fy: Real, cx: Real, cy: Real) -> Intrinsics {
    Intrinsics {
        fx,
        fy,
        cx,
        cy,
        width_px: 640,
        height_px: 480,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const ZED: Distortion = Distortion {
        k1: -0.0542749,
        k2: 0.0268096,
        p1: 0.000204483,
        p2: -0.000310015,
        k3: -0.0104089,
    };
    const STRONG: Distortion = Distortion {
        k1: -0.28,
        k2: 0.03,
        p1: 0.0012,
        p2: -0.00014,
        k3: 0.15,
    };

    #[test]
    fn jacobian_matches_finite_differences() {
        for d in [ZED, STRONG] {
            let x = Point2::new(0.31, -0.22);
            let (_, j) = d.distort_with_jacobian(&x);
            let h = 1e-7;
            for c in 0..2 {
                let mut e = Vector2::zeros();
                e[c] = h;
                let fd = (d.distort(&(x + e)) - d.distort(&(x - e))) / (2.0 * h);
                assert_relative_eq!(j.column(c).into_owned(), fd, epsilon = 1e-8);
            }
        }
    }

    #[test]
    fn undistort_inverts_distort() {
        let x = Point2::new(0.5, 0.35);
        let fold = STRONG.fold_radius_sq();
        let back = STRONG
            .undistort(&STRONG.distort(&x), fold, &UndistortOptions::default())
            .unwrap();
        assert_relative_eq!(back, x, epsilon = 1e-11);
    }

    #[test]
    fn fold_radius_of_barrel_distortion() {
        // 1 + 3 k1 r² = 0  →  r² = 1 / (3 · 0.2)
        let d = Distortion {
            k1: -0.2,
            ..Distortion::NONE
        };
        assert_relative_eq!(d.fold_radius_sq(), 1.0 / 0.6, epsilon = 1e-9);
        assert_eq!(Distortion::NONE.fold_radius_sq(), Real::INFINITY);
        // A point beyond the fold shares its image with one inside it:
        // undistortion returns the one inside, never the folded branch.
        let fold = d.fold_radius_sq();
        let beyond = d.distort(&Point2::new(1.5, 0.0));
        let back = d
            .undistort(&beyond, fold, &UndistortOptions::default())
            .unwrap();
        assert!(back.x * back.x < fold);
        assert_relative_eq!(d.distort(&back), beyond, epsilon = 1e-12);
        // Distorted radii past the fold's image have no pre-image at all.
        let r_fold = fold.sqrt();
        let past = Point2::new(1.01 * r_fold * (1.0 + d.k1 * fold), 0.0);
        assert!(
            d.undistort(&past, fold, &UndistortOptions::default())
                .is_err()
        );
    }

    #[test]
    fn opencv_vectors_of_other_lengths() {
        assert_eq!(
            Distortion::from_opencv(&[0.1, 0.2, 0.0, 0.0]).unwrap().k3,
            0.0
        );
        let long = [0.1, 0.2, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0];
        assert_eq!(Distortion::from_opencv(&long).unwrap().k3, 0.3);
        assert!(Distortion::from_opencv(&[0.1, 0.2, 0.0, 0.0, 0.3, 0.5, 0.0, 0.0]).is_err());
        assert!(Distortion::from_opencv(&[0.1]).is_err());
        assert!(Distortion::from_opencv(&[Real::NAN, 0.0, 0.0, 0.0]).is_err());
    }

    #[test]
    fn intrinsics_resize_keeps_the_field_of_view() {
        let k = Intrinsics::default();
        let big = k.resized(1280, 960);
        assert_relative_eq!(k.horizontal_fov_rad(), 60f64.to_radians(), epsilon = 1e-12);
        assert_relative_eq!(
            big.horizontal_fov_rad(),
            k.horizontal_fov_rad(),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            big.vertical_fov_rad(),
            k.vertical_fov_rad(),
            epsilon = 1e-12
        );
        assert_relative_eq!(big.cx, 639.5);
    }

    #[test]
    fn camera_matrix_round_trip_and_refusals() {
        let k = vga(500.0, 501.0, 320.0, 240.0);
        assert_eq!(Intrinsics::from_matrix(&k.matrix(), 640, 480).unwrap(), k);
        let mut skewed = k.matrix();
        skewed[(0, 1)] = 2.0;
        let e = Intrinsics::from_matrix(&skewed, 640, 480)
            .unwrap_err()
            .to_string();
        assert!(e.contains("skew"), "{e}");
        let bad = Intrinsics { fx: -1.0, ..k };
        assert!(bad.validate().unwrap_err().to_string().contains("fx"));
        // Values no camera has: a unit mistake, said in one short line.
        for (bad, field) in [
            (
                Intrinsics {
                    fx: 1e300,
                    fy: 1e300,
                    ..k
                },
                "fx",
            ),
            (
                Intrinsics {
                    fy: 10.0 * k.fy,
                    ..k
                },
                "fx/fy",
            ),
            (Intrinsics { cx: 1e5, ..k }, "cx"),
            (Intrinsics { cy: -1e4, ..k }, "cy"),
        ] {
            let e = bad.validate().unwrap_err().to_string();
            assert!(e.starts_with(field) && e.len() < 80, "{e}");
        }
    }
}
