//! Two calibrated cameras: epipolar geometry and triangulation.
//!
//! The rig is anchored at its left camera: `world_from_left` says where the
//! rig sits, `right_from_left` maps left-camera coordinates into the right
//! camera's frame (`p_in_right = R p_in_left + t`, OpenCV's `R`, `T` from
//! `stereoCalibrate`). The baseline is `|t|`, the distance between the two
//! optical centres.
//!
//! **Epipolar geometry.** With ideal normalized coordinates `x̃ = (x, y, 1)`,
//! corresponding points satisfy `x̃_rᵀ E x̃_l = 0` with the essential matrix
//! `E = [t]× R`; in ideal (undistorted) pixels `ũ_rᵀ F ũ_l = 0` with the
//! fundamental matrix `F = K_r⁻ᵀ E K_l⁻¹`. The epipolar line of a left pixel
//! is `F ũ_l`, a straight line among the *undistorted* right pixels. In the
//! real (distorted) right image it is a curve; [`StereoRig::epipolar_curve`]
//! samples it by walking the left pixel's ray in inverse depth
//! `ρ = 1/z_l`: the point `R x̃_l + ρ t` (a positive multiple of the ray's
//! point at depth `1/ρ`, in the right frame) is projected with distortion.
//! Uniform steps in `ρ` are near-uniform steps along the curve.
//!
//! **Triangulation** of a pixel pair: both pixels are undistorted, the
//! linear (DLT) solution of `x̃ × (P X) = 0` for both views is found by SVD
//! (as `cv::triangulatePoints` does), then refined by Levenberg-Marquardt
//! on the sum of squared reprojection errors in the distorted images, with
//! the analytic projection Jacobian. The refined point is the maximum
//! likelihood estimate under isotropic Gaussian pixel noise; its
//! reprojection error per image is returned beside it.

use drape_geom::{Point2, Point3, Pose, Real, Vector3};
use nalgebra::{Matrix3, Matrix3x4, Matrix4, Matrix4x3, Vector4};

use crate::CameraError;
use crate::camera::Camera;
use crate::lens::{Distortion, Intrinsics};

/// A stereo rig: two cameras whose world poses are consistent with
/// `right_from_left`. The left camera's pose is the rig's pose.
#[derive(Clone, Debug, PartialEq)]
pub struct StereoRig {
    left: Camera,
    right: Camera,
}

/// A line `a u + b v + c = 0` among ideal (undistorted) pixels, with
/// `a² + b² = 1` so that `a u + b v + c` is a signed distance in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpipolarLine {
    /// Coefficient of `u`.
    pub a: Real,
    /// Coefficient of `v`.
    pub b: Real,
    /// Constant term, pixels.
    pub c: Real,
}

impl EpipolarLine {
    /// Signed distance of an ideal pixel from the line, pixels.
    pub fn signed_distance_px(&self, pixel: &Point2) -> Real {
        self.a * pixel.x + self.b * pixel.y + self.c
    }
}

/// A left pixel's ray as the right camera sees it: the point at inverse
/// depth `ρ = 1/z_l` is, in the right frame, a positive multiple of
/// `R x̃_l + ρ t`.
#[derive(Clone, Copy, Debug)]
pub struct EpipolarRay<'a> {
    right: &'a Camera,
    ray_in_right: Vector3,
    baseline_in_right: Vector3,
}

impl EpipolarRay<'_> {
    /// The ray's point at inverse depth `rho` (1/metres along the left
    /// camera's axis; 0 is the point at infinity) in the right image,
    /// distortion applied; `None` where the right camera cannot project it.
    pub fn at_inverse_depth(&self, rho: Real) -> Option<EpipolarSample> {
        let p = Point3::from(self.ray_in_right + self.baseline_in_right * rho);
        let right_px = self.right.project_from_camera_frame(&p)?;
        Some(EpipolarSample {
            depth_m: 1.0 / rho,
            right_px,
        })
    }
}

/// One sample of a left pixel's epipolar curve in the right image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpipolarSample {
    /// Depth along the left camera's optical axis (`z` in the left frame),
    /// metres; infinite for the point at infinity.
    pub depth_m: Real,
    /// Where that point of the ray appears in the right image, distortion
    /// applied.
    pub right_px: Point2,
}

/// A triangulated pixel pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangulation {
    /// The point, in the world.
    pub point_in_world: Point3,
    /// Distance between each pixel and the point's projection, pixels:
    /// `[left, right]`.
    pub reprojection_error_px: [Real; 2],
    /// Levenberg-Marquardt iterations taken after the linear solution.
    pub iterations: usize,
}

/// What a user debugging a rig wants to know: sizes, fields of view,
/// whether the pair is rectified, and anything that looks wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct RigReport {
    /// Distance between the optical centres, metres.
    pub baseline_m: Real,
    /// `[fx, fy]` of each camera, pixels: `[left, right]`.
    pub focal_lengths_px: [[Real; 2]; 2],
    /// `[horizontal, vertical]` field of view of each camera, degrees.
    pub fields_of_view_deg: [[Real; 2]; 2],
    /// Angle of the rotation between the two camera frames, degrees.
    pub rotation_between_deg: Real,
    /// Whether the pair is a rectified horizontal pair (row-aligned ideal
    /// pinholes with parallel axes and a baseline along +X).
    pub rectified: bool,
    /// Why it is not rectified (empty when it is).
    pub rectification_issues: Vec<String>,
    /// Suspicious things, each a sentence.
    pub warnings: Vec<String>,
}

/// How to build a simulated rig: two identical parallel cameras (a
/// rectified pair, like a ZED's rectified output). Plain data with defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StereoRigSpec {
    /// Distance between the optical centres, metres. Default 0.12 m: a
    /// ZED2i's baseline (the ICRA 2024 cloth competition's camera).
    pub baseline_m: Real,
    /// Image width, pixels. Default 640.
    pub width_px: u32,
    /// Image height, pixels. Default 480.
    pub height_px: u32,
    /// Horizontal field of view, radians. Default 60°, which at 1.5 m sees
    /// a 1.7 m × 1.3 m window: a hanging pullover with margin.
    pub horizontal_fov_rad: Real,
    /// Lens distortion of both cameras. Default none (rectified images).
    pub distortion: Distortion,
}

impl Default for StereoRigSpec {
    fn default() -> Self {
        StereoRigSpec {
            baseline_m: 0.12,
            width_px: 640,
            height_px: 480,
            horizontal_fov_rad: 60f64.to_radians(),
            distortion: Distortion::NONE,
        }
    }
}

impl StereoRigSpec {
    /// The same rig at another resolution (same field of view): e.g.
    /// `StereoRigSpec::default().with_image_size(1280, 960)`.
    pub fn with_image_size(self, width_px: u32, height_px: u32) -> StereoRigSpec {
        StereoRigSpec {
            width_px,
            height_px,
            ..self
        }
    }

    /// Both cameras' intrinsics.
    pub fn intrinsics(&self) -> Result<Intrinsics, CameraError> {
        Intrinsics::from_horizontal_fov(self.width_px, self.height_px, self.horizontal_fov_rad)
    }
}

/// Where [`StereoRig::default_cell`] puts the rig's centre (midway between
/// the cameras): 1.5 m in front of the hanging garment (−Y), at 1.0 m.
pub const DEFAULT_CELL_RIG_CENTRE: [Real; 3] = [0.0, -1.5, 1.0];
/// What the default cell rig looks at: the garment's vertical through the
/// origin, at 1.0 m, the middle of a pullover hanging from about 1.4 m.
pub const DEFAULT_CELL_TARGET: [Real; 3] = [0.0, 0.0, 1.0];

/// Skew-symmetric cross-product matrix: `[t]× v = t × v`.
fn cross_matrix(t: &Vector3) -> Matrix3<Real> {
    Matrix3::new(0.0, -t.z, t.y, t.z, 0.0, -t.x, -t.y, t.x, 0.0)
}

/// The linear (DLT) triangulation of one point seen through several
/// projection matrices `P` (3×4, mapping homogeneous points to homogeneous
/// image coordinates): the right singular vector of the smallest singular
/// value of the stacked rows `x P₃ − P₁`, `y P₃ − P₂`, exactly as OpenCV's
/// `triangulatePoints` (no normalisation: pass well-scaled coordinates, e.g.
/// normalized ones). `None` for fewer than two views or a point at infinity.
pub fn triangulate_linear(views: &[(Matrix3x4<Real>, Point2)]) -> Option<Point3> {
    if views.len() < 2 {
        return None;
    }
    let mut ata = Matrix4::<Real>::zeros();
    let mut rows = Vec::with_capacity(2 * views.len());
    for (p, x) in views {
        rows.push(p.row(2) * x.x - p.row(0));
        rows.push(p.row(2) * x.y - p.row(1));
    }
    let homogeneous = if rows.len() == 4 {
        let a = Matrix4::from_rows(&[rows[0], rows[1], rows[2], rows[3]]);
        smallest_right_singular_vector(&a)?
    } else {
        for r in &rows {
            ata += r.transpose() * r;
        }
        smallest_right_singular_vector(&ata)?
    };
    let w = homogeneous[3];
    let scale = homogeneous.xyz().norm();
    if w.is_nan() || w.abs() <= 1e-12 * scale {
        return None;
    }
    let p = Point3::from(homogeneous.xyz() / w);
    p.coords.iter().all(|v| v.is_finite()).then_some(p)
}

fn smallest_right_singular_vector(a: &Matrix4<Real>) -> Option<Vector4<Real>> {
    let svd = a.try_svd(false, true, 1e-15, 200)?;
    let v_t = svd.v_t?;
    let (i, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(y.1))?;
    Some(v_t.row(i).transpose())
}

impl StereoRig {
    /// A rig from two placed cameras; refuses a baseline under a micrometre.
    pub fn from_cameras(left: Camera, right: Camera) -> Result<StereoRig, CameraError> {
        let baseline_m = (left.centre_in_world() - right.centre_in_world()).norm();
        if baseline_m.is_nan() || baseline_m <= 1e-6 {
            return Err(CameraError::ZeroBaseline { baseline_m });
        }
        Ok(StereoRig { left, right })
    }

    /// A rig from the left camera (placed in the world), the right lens and
    /// the calibrated `right_from_left`.
    pub fn new(
        left: Camera,
        right_intrinsics: Intrinsics,
        right_distortion: Distortion,
        right_from_left: Pose,
    ) -> Result<StereoRig, CameraError> {
        let world_from_right = left.world_from_camera() * right_from_left.inverse();
        let right = Camera::new(right_intrinsics, right_distortion, world_from_right)?;
        StereoRig::from_cameras(left, right)
    }

    /// A rectified rig of two identical cameras (see [`StereoRigSpec`])
    /// whose centre sits at `rig_centre_in_world` and whose parallel optical
    /// axes point at `target_in_world`; `up_in_world` fixes the roll (image
    /// rows are horizontal, image "up" is towards `up_in_world`). The right
    /// camera sits `baseline_m` along the left camera's +X.
    pub fn looking_at(
        spec: &StereoRigSpec,
        rig_centre_in_world: &Point3,
        target_in_world: &Point3,
        up_in_world: &Vector3,
    ) -> Result<StereoRig, CameraError> {
        let intrinsics = spec.intrinsics()?;
        if !(spec.baseline_m.is_finite() && spec.baseline_m > 0.0) {
            return Err(CameraError::InvalidParameter {
                field: "baseline_m",
                value: spec.baseline_m,
                requirement: "finite and > 0",
            });
        }
        let forward = target_in_world - rig_centre_in_world;
        let z = drape_geom::Dir3::new(forward)
            .ok_or(CameraError::Placement(
                "the target coincides with the rig centre",
            ))?
            .vector();
        let x = drape_geom::Dir3::new(z.cross(up_in_world))
            .ok_or(CameraError::Placement(
                "the viewing direction is parallel to `up`",
            ))?
            .vector();
        let y = z.cross(&x);
        let rotation = drape_geom::Rotation::from_rotation_matrix(
            &nalgebra::Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z])),
        );
        let half = x * (0.5 * spec.baseline_m);
        let left_pose = Pose::from_parts((rig_centre_in_world - half).coords.into(), rotation);
        let left = Camera::new(intrinsics, spec.distortion, left_pose)?;
        let right_from_left = Pose::translation(-spec.baseline_m, 0.0, 0.0);
        StereoRig::new(left, intrinsics, spec.distortion, right_from_left)
    }

    /// The simulated cell's default rig: [`StereoRigSpec::default`] at the
    /// given resolution (640×480 and 1280×960 have the same field of view),
    /// centred at [`DEFAULT_CELL_RIG_CENTRE`] looking at
    /// [`DEFAULT_CELL_TARGET`] with +Z up.
    pub fn default_cell(width_px: u32, height_px: u32) -> Result<StereoRig, CameraError> {
        StereoRig::looking_at(
            &StereoRigSpec::default().with_image_size(width_px, height_px),
            &Point3::from(DEFAULT_CELL_RIG_CENTRE),
            &Point3::from(DEFAULT_CELL_TARGET),
            &Vector3::z(),
        )
    }

    /// The left camera.
    pub fn left(&self) -> &Camera {
        &self.left
    }

    /// The right camera.
    pub fn right(&self) -> &Camera {
        &self.right
    }

    /// Where the rig sits: the left camera's pose in the world.
    pub fn world_from_left(&self) -> &Pose {
        self.left.world_from_camera()
    }

    /// Maps left-camera coordinates into the right camera's frame.
    pub fn right_from_left(&self) -> Pose {
        self.right.camera_from_world() * self.left.world_from_camera()
    }

    /// The same rig moved so that the left camera is at `world_from_left`.
    pub fn placed_at(&self, world_from_left: Pose) -> StereoRig {
        let right_from_left = self.right_from_left();
        StereoRig {
            left: self.left.with_world_from_camera(world_from_left),
            right: self
                .right
                .with_world_from_camera(world_from_left * right_from_left.inverse()),
        }
    }

    /// Distance between the optical centres, metres.
    pub fn baseline_m(&self) -> Real {
        self.right_from_left().translation.vector.norm()
    }

    /// Both projections of a world point: `[left, right]`, each `None` when
    /// that camera does not see it (behind, beyond the fold, or off the
    /// image).
    pub fn project_in_images(&self, p_in_world: &Point3) -> [Option<Point2>; 2] {
        [
            self.left.project_in_image(p_in_world),
            self.right.project_in_image(p_in_world),
        ]
    }

    /// The essential matrix `E = [t]× R`: `x̃_rᵀ E x̃_l = 0` for ideal
    /// normalized coordinates.
    pub fn essential_matrix(&self) -> Matrix3<Real> {
        let right_from_left = self.right_from_left();
        let r = right_from_left.rotation.to_rotation_matrix().into_inner();
        cross_matrix(&right_from_left.translation.vector) * r
    }

    /// The fundamental matrix `F = K_r⁻ᵀ E K_l⁻¹`: `ũ_rᵀ F ũ_l = 0` for ideal
    /// (undistorted) pixels, scaled to unit Frobenius norm.
    pub fn fundamental_matrix(&self) -> Matrix3<Real> {
        let inv = |k: &Intrinsics| {
            Matrix3::new(
                1.0 / k.fx,
                0.0,
                -k.cx / k.fx,
                0.0,
                1.0 / k.fy,
                -k.cy / k.fy,
                0.0,
                0.0,
                1.0,
            )
        };
        let f = inv(self.right.intrinsics()).transpose()
            * self.essential_matrix()
            * inv(self.left.intrinsics());
        f / f.norm()
    }

    /// The epipolar line of a left pixel (distorted, as in the image) among
    /// the right camera's ideal (undistorted) pixels. `None` if the left pixel
    /// cannot be undistorted.
    pub fn epipolar_line(&self, left_px: &Point2) -> Option<EpipolarLine> {
        let ideal = self.left.undistort_pixel(left_px).ok()?;
        let l = self.fundamental_matrix() * Vector3::new(ideal.x, ideal.y, 1.0);
        let n = l.xy().norm();
        (n > 0.0).then(|| EpipolarLine {
            a: l.x / n,
            b: l.y / n,
            c: l.z / n,
        })
    }

    /// Distance of a right pixel from the left pixel's epipolar line, in
    /// ideal right pixels (both pixels as in the images, i.e. distorted).
    pub fn epipolar_distance_px(&self, left_px: &Point2, right_px: &Point2) -> Option<Real> {
        let line = self.epipolar_line(left_px)?;
        let ideal_right = self.right.undistort_pixel(right_px).ok()?;
        Some(line.signed_distance_px(&ideal_right).abs())
    }

    /// The epipolar curve of a left pixel in the real (distorted) right
    /// image: `samples` points of the pixel's ray between depths
    /// `near_m` and `far_m` (left-frame `z`; `far_m` may be infinite),
    /// uniform in inverse depth, each projected into the right camera.
    /// Samples the right camera cannot project (behind it, beyond the
    /// fold) are left out; samples off the image are kept (filter with
    /// [`Intrinsics::contains`]). Empty if the left pixel cannot be
    /// undistorted, the depth range is not `0 < near < far`, or
    /// `samples < 2`.
    pub fn epipolar_curve(
        &self,
        left_px: &Point2,
        near_m: Real,
        far_m: Real,
        samples: usize,
    ) -> Vec<EpipolarSample> {
        let Some(ray) = self.epipolar_ray(left_px) else {
            return Vec::new();
        };
        if !(near_m > 0.0 && far_m > near_m) || samples < 2 {
            return Vec::new();
        }
        let (rho_near, rho_far) = (1.0 / near_m, 1.0 / far_m);
        (0..samples)
            .filter_map(|i| {
                let s = i as Real / (samples - 1) as Real;
                ray.at_inverse_depth(rho_near + (rho_far - rho_near) * s)
            })
            .collect()
    }

    /// A left pixel's ray, to be seen in the right image at any depth
    /// ([`EpipolarRay::at_inverse_depth`]); `None` if the pixel cannot be
    /// undistorted.
    pub fn epipolar_ray(&self, left_px: &Point2) -> Option<EpipolarRay<'_>> {
        let xn = self.left.undistort_normalized(left_px).ok()?;
        let right_from_left = self.right_from_left();
        Some(EpipolarRay {
            right: &self.right,
            ray_in_right: right_from_left.rotation * Vector3::new(xn.x, xn.y, 1.0),
            baseline_in_right: right_from_left.translation.vector,
        })
    }

    /// Triangulates a pixel pair (pixels as in the images): linear solution,
    /// then Levenberg-Marquardt on the reprojection error. `None` if a pixel
    /// cannot be undistorted, the rays are parallel, or the point lies
    /// behind either camera.
    pub fn triangulate(&self, left_px: &Point2, right_px: &Point2) -> Option<Triangulation> {
        let xl = self.left.undistort_normalized(left_px).ok()?;
        let xr = self.right.undistort_normalized(right_px).ok()?;
        let right_from_left = self.right_from_left();
        let r = right_from_left.rotation.to_rotation_matrix().into_inner();
        let t = right_from_left.translation.vector;
        let p_left = Matrix3x4::<Real>::identity();
        let p_right =
            Matrix3x4::from_columns(&[r.column(0), r.column(1), r.column(2), t.column(0)]);
        let mut p_in_left = triangulate_linear(&[(p_left, xl), (p_right, xr)])?;

        let observed = Vector4::new(left_px.x, left_px.y, right_px.x, right_px.y);
        // Residuals (projection − observation) and their Jacobian.
        let evaluate = |p: &Point3| -> Option<(Vector4<Real>, Matrix4x3<Real>)> {
            let (ul, jl) = self.left.project_with_jacobian_camera_frame(p)?;
            let (ur, jr) = self
                .right
                .project_with_jacobian_camera_frame(&(right_from_left * p))?;
            let jr = jr * r;
            let residual = Vector4::new(ul.x, ul.y, ur.x, ur.y) - observed;
            let jacobian = Matrix4x3::from_rows(&[jl.row(0), jl.row(1), jr.row(0), jr.row(1)]);
            Some((residual, jacobian))
        };
        let (mut residual, mut jacobian) = evaluate(&p_in_left)?;
        let mut cost = residual.norm_squared();
        let mut lambda = 1e-3;
        let mut iterations = 0;
        while iterations < 30 && cost > 0.0 {
            iterations += 1;
            let jtj = jacobian.transpose() * jacobian;
            let gradient = jacobian.transpose() * residual;
            let mut damped = jtj;
            for i in 0..3 {
                damped[(i, i)] += lambda * jtj[(i, i)].max(1e-12);
            }
            let Some(step) = damped.cholesky().map(|c| c.solve(&(-gradient))) else {
                break;
            };
            let candidate = p_in_left + step;
            match evaluate(&candidate) {
                Some((r_new, j_new)) if r_new.norm_squared() < cost => {
                    p_in_left = candidate;
                    residual = r_new;
                    jacobian = j_new;
                    cost = r_new.norm_squared();
                    lambda = (lambda * 0.1).max(1e-12);
                    if step.norm() <= 1e-12 * (1.0 + p_in_left.coords.norm()) {
                        break;
                    }
                }
                _ => {
                    lambda *= 10.0;
                    if lambda > 1e8 {
                        break;
                    }
                }
            }
        }
        Some(Triangulation {
            point_in_world: self.world_from_left() * p_in_left,
            reprojection_error_px: [
                residual.fixed_rows::<2>(0).norm(),
                residual.fixed_rows::<2>(2).norm(),
            ],
            iterations,
        })
    }

    /// Refuses a rig no cell has, though each number is valid: a camera
    /// farther than [`MAX_CAMERA_DISTANCE_M`] from the world origin, a
    /// baseline over [`MAX_BASELINE_M`], or a lens whose distortion scales
    /// the image's edge by more than [`MAX_DISTORTION_SCALE`] either way
    /// (or cannot be inverted there though it does not fold). Each is a unit
    /// or format slip, and an estimate on it would be silently wrong.
    pub fn check_plausible(&self) -> Result<(), CameraError> {
        let implausible = |why: String| Err(CameraError::Implausible(why));
        for (name, cam) in [("left", &self.left), ("right", &self.right)] {
            // The largest coordinate: a norm of 1e308 would overflow.
            let distance = cam.centre_in_world().coords.amax();
            if distance > MAX_CAMERA_DISTANCE_M {
                return implausible(format!(
                    "the {name} camera is {distance:.3e} m from the world origin (at most {MAX_CAMERA_DISTANCE_M} m): check world_from_left is in metres"
                ));
            }
            if let Some(why) = implausible_distortion(cam) {
                return implausible(format!("the {name} camera's distortion {why}"));
            }
        }
        let baseline_m = self.baseline_m();
        if baseline_m > MAX_BASELINE_M {
            return Err(CameraError::BaselineTooLong {
                baseline_m,
                max_m: MAX_BASELINE_M,
            });
        }
        Ok(())
    }

    /// Sizes, fields of view, rectification and warnings; see [`RigReport`].
    pub fn report(&self) -> RigReport {
        let right_from_left = self.right_from_left();
        let t = right_from_left.translation.vector;
        let baseline_m = t.norm();
        let rotation_between_deg = right_from_left.rotation.angle().to_degrees();
        let cams = [&self.left, &self.right];
        let focal_lengths_px = cams.map(|c| [c.intrinsics().fx, c.intrinsics().fy]);
        let fields_of_view_deg = cams.map(|c| {
            [
                c.intrinsics().horizontal_fov_rad().to_degrees(),
                c.intrinsics().vertical_fov_rad().to_degrees(),
            ]
        });
        let rectification_issues = self.rectification_issues(&t, baseline_m, rotation_between_deg);
        let warnings = self.warnings(baseline_m, &right_from_left);
        RigReport {
            baseline_m,
            focal_lengths_px,
            fields_of_view_deg,
            rotation_between_deg,
            rectified: rectification_issues.is_empty(),
            rectification_issues,
            warnings,
        }
    }

    /// Why the pair is not rectified (empty if it is), with `t` the right
    /// camera's translation from the left, `baseline_m` its length and
    /// `rotation_between_deg` the rotation between them.
    fn rectification_issues(
        &self,
        t: &Vector3,
        baseline_m: Real,
        rotation_between_deg: Real,
    ) -> Vec<String> {
        let (kl, kr) = (self.left.intrinsics(), self.right.intrinsics());
        let mut rectification_issues = Vec::new();
        if rotation_between_deg > 0.01 {
            rectification_issues.push(format!(
                "the cameras are rotated {rotation_between_deg:.3}° apart"
            ));
        }
        if (t.y.hypot(t.z)) > 1e-4 * baseline_m {
            rectification_issues.push(format!(
                "the baseline is not along image rows: t = ({:.4}, {:.4}, {:.4}) m",
                t.x, t.y, t.z
            ));
        }
        if (kl.fy - kr.fy).abs() > 1e-6 * kl.fy || (kl.cy - kr.cy).abs() > 0.01 {
            rectification_issues.push(format!(
                "rows do not align: fy {:.3} vs {:.3}, cy {:.3} vs {:.3} px",
                kl.fy, kr.fy, kl.cy, kr.cy
            ));
        }
        if !self.left.distortion().is_none() || !self.right.distortion().is_none() {
            rectification_issues.push("the lenses are distorted".to_string());
        }
        rectification_issues
    }

    /// What looks like a slip in the rig's numbers, the pair's then each
    /// camera's, with `right_from_left` its relative pose.
    fn warnings(&self, baseline_m: Real, right_from_left: &Pose) -> Vec<String> {
        let mut warnings = Vec::new();
        if baseline_m > 2.0 {
            warnings.push(format!(
                "the baseline is {baseline_m:.3} m, long for a stereo head: was the translation given in millimetres or board squares?"
            ));
        } else if baseline_m < 0.01 {
            warnings.push(format!(
                "the baseline is only {:.1} mm: depth will be very noisy",
                baseline_m * 1e3
            ));
        }
        let right_centre_in_left = right_from_left.inverse().translation.vector;
        if right_centre_in_left.x < 0.0 {
            warnings.push(
                "the right camera sits to the left (−X) of the left camera: are left and right swapped?".to_string(),
            );
        }
        let axes_deg = self
            .left
            .optical_axis_in_world()
            .angle_to(&self.right.optical_axis_in_world())
            .to_degrees();
        if axes_deg > 30.0 {
            warnings.push(format!(
                "the optical axes are {axes_deg:.1}° apart: the views may hardly overlap"
            ));
        }
        for (name, cam) in [("left", &self.left), ("right", &self.right)] {
            camera_warnings(name, cam, &mut warnings);
        }
        warnings
    }
}

/// What looks like a slip in one camera's intrinsics or distortion, into
/// `warnings`, each starting with its `name`.
fn camera_warnings(name: &str, cam: &Camera, warnings: &mut Vec<String>) {
    let k = cam.intrinsics();
    let (w, h) = (k.width_px as Real, k.height_px as Real);
    if ((k.cx + 0.5) / w - 0.5).abs() > 0.15 || ((k.cy + 0.5) / h - 0.5).abs() > 0.15 {
        warnings.push(format!(
            "{name}: the principal point ({:.1}, {:.1}) is far from the centre of a {}×{} image: intrinsics for another resolution?",
            k.cx, k.cy, k.width_px, k.height_px
        ));
    }
    if (k.fx / k.fy - 1.0).abs() > 0.05 {
        warnings.push(format!(
            "{name}: fx/fy = {:.3}: pixels far from square",
            k.fx / k.fy
        ));
    }
    let corners = [
        (-0.5, -0.5),
        (w - 0.5, -0.5),
        (-0.5, h - 0.5),
        (w - 0.5, h - 0.5),
    ];
    if let Some((u, v)) = corners
        .into_iter()
        .find(|(u, v)| cam.undistort_normalized(&Point2::new(*u, *v)).is_err())
    {
        warnings.push(format!(
            "{name}: the distortion model folds inside the image (corner ({u}, {v}) cannot be undistorted): coefficients for another lens or resolution?"
        ));
    }
}

/// No camera of a cell is farther from the world origin than this, metres:
/// a kilometre is beyond any robot's workspace, and a frame that far is a
/// unit slip.
pub const MAX_CAMERA_DISTANCE_M: Real = 1000.0;

/// No stereo head is wider than this, metres.
pub const MAX_BASELINE_M: Real = 10.0;

/// The most a lens may scale the radius of a point at the image's edge,
/// either way: strong wide-angle lenses in OpenCV's five-coefficient model
/// stay within 0.5 to 1.5; 4 is a model for another lens, resolution or
/// unit (k1 = 10⁶ scales the corner by hundreds).
pub const MAX_DISTORTION_SCALE: Real = 4.0;

/// Why `camera`'s distortion is no real lens's, if it is not: checked at
/// the image's corners and edge midpoints.
fn implausible_distortion(camera: &Camera) -> Option<String> {
    let k = camera.intrinsics();
    let (w, h) = (k.width_px as Real - 0.5, k.height_px as Real - 0.5);
    let edge = [
        (-0.5, -0.5),
        (w, -0.5),
        (-0.5, h),
        (w, h),
        (k.cx, -0.5),
        (k.cx, h),
        (-0.5, k.cy),
        (w, k.cy),
    ];
    for (u, v) in edge {
        let pixel = Point2::new(u, v);
        let distorted = k.normalized_from_pixel(&pixel).coords.norm();
        match camera.undistort_normalized(&pixel) {
            Ok(ideal) => {
                let ideal = ideal.coords.norm();
                if distorted < 1e-9 || ideal < 1e-9 {
                    continue;
                }
                let scale = distorted / ideal;
                if !(1.0 / MAX_DISTORTION_SCALE..=MAX_DISTORTION_SCALE).contains(&scale) {
                    return Some(format!(
                        "scales pixel ({u}, {v})'s radius by {scale:.3e} (a lens's is within 1/{MAX_DISTORTION_SCALE} to {MAX_DISTORTION_SCALE}): coefficients of another model or resolution?"
                    ));
                }
            }
            // A fold inside the image is a warning of the report.
            Err(_) if camera.fold_radius_sq().is_finite() => {}
            Err(_) => {
                return Some(format!(
                    "cannot be inverted at pixel ({u}, {v}): coefficients of another model or resolution?"
                ));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn implausible_rigs_are_refused_and_real_ones_pass() {
        let rig = calibrated_rig();
        assert!(rig.check_plausible().is_ok());
        let mut lens = *rig.left().distortion();
        lens.k1 = 1e6;
        let wild = Camera::new(
            *rig.left().intrinsics(),
            lens,
            *rig.left().world_from_camera(),
        )
        .unwrap();
        let bad = StereoRig::from_cameras(wild, rig.right().clone()).unwrap();
        let e = bad.check_plausible().unwrap_err().to_string();
        assert!(e.contains("left camera's distortion"), "{e}");
        let far = Pose::translation(1e308, 0.0, 0.0) * rig.left().world_from_camera();
        let moved = StereoRig::from_cameras(
            rig.left().with_world_from_camera(far),
            rig.right()
                .with_world_from_camera(far * rig.right_from_left().inverse()),
        )
        .unwrap();
        let e = moved.check_plausible().unwrap_err().to_string();
        assert!(e.contains("m from the world origin"), "{e}");
        let wide = StereoRig::new(
            rig.left().clone(),
            *rig.right().intrinsics(),
            *rig.right().distortion(),
            Pose::translation(-120.0, 0.0, 0.0),
        )
        .unwrap();
        assert!(matches!(
            wide.check_plausible(),
            Err(CameraError::BaselineTooLong { baseline_m, .. }) if baseline_m == 120.0
        ));
    }

    fn calibrated_rig() -> StereoRig {
        let kl = crate::lens::vga(536.0, 536.5, 342.0, 235.0);
        let kr = crate::lens::vga(538.0, 537.5, 326.0, 250.0);
        let dl = Distortion {
            k1: -0.26,
            k2: -0.04,
            p1: 0.0017,
            p2: -0.0003,
            k3: 0.25,
        };
        let dr = Distortion {
            k1: -0.28,
            k2: 0.09,
            p1: 0.0009,
            p2: -0.0001,
            k3: -0.01,
        };
        let world_from_left =
            Pose::new(Vector3::new(0.2, -1.4, 1.1), Vector3::new(-1.5, 0.05, 0.1));
        let right_from_left = Pose::new(
            Vector3::new(-0.12, 0.002, 0.001),
            Vector3::new(0.004, -0.01, 0.003),
        );
        let left = Camera::new(kl, dl, world_from_left).unwrap();
        StereoRig::new(left, kr, dr, right_from_left).unwrap()
    }

    #[test]
    fn triangulation_recovers_a_projected_point() {
        let rig = calibrated_rig();
        let p = rig.world_from_left() * Point3::new(0.1, -0.05, 1.3);
        let (l, r) = (
            rig.left().project(&p).unwrap(),
            rig.right().project(&p).unwrap(),
        );
        let t = rig.triangulate(&l, &r).unwrap();
        assert_relative_eq!(t.point_in_world, p, epsilon = 1e-9);
        assert!(t.reprojection_error_px[0] < 1e-8 && t.reprojection_error_px[1] < 1e-8);
    }

    #[test]
    fn noisy_pixels_are_refined_below_the_linear_error() {
        let rig = calibrated_rig();
        let p = rig.world_from_left() * Point3::new(-0.2, 0.1, 0.9);
        let l = rig.left().project(&p).unwrap() + nalgebra::Vector2::new(0.7, -0.4);
        let r = rig.right().project(&p).unwrap() + nalgebra::Vector2::new(-0.3, 0.5);
        let t = rig.triangulate(&l, &r).unwrap();
        // The refined point reprojects no worse than the true point would.
        let true_cost = (rig.left().project(&p).unwrap() - l).norm_squared()
            + (rig.right().project(&p).unwrap() - r).norm_squared();
        let cost = t.reprojection_error_px[0].powi(2) + t.reprojection_error_px[1].powi(2);
        assert!(cost <= true_cost, "{cost} > {true_cost}");
        assert!(cost > 0.0);
    }

    #[test]
    fn epipolar_constraint_holds_for_true_correspondences() {
        let rig = calibrated_rig();
        let e = rig.essential_matrix();
        for p_in_left in [Point3::new(0.1, 0.2, 1.0), Point3::new(-0.3, 0.0, 2.5)] {
            let p_in_right = rig.right_from_left() * p_in_left;
            let xl = p_in_left.coords / p_in_left.z;
            let xr = p_in_right.coords / p_in_right.z;
            assert!((xr.transpose() * e * xl)[0].abs() < 1e-12);
            let p = rig.world_from_left() * p_in_left;
            let (l, r) = (
                rig.left().project(&p).unwrap(),
                rig.right().project(&p).unwrap(),
            );
            assert!(rig.epipolar_distance_px(&l, &r).unwrap() < 1e-7);
            // The sampled (distorted) curve passes through the right pixel.
            let curve = rig.epipolar_curve(&l, 0.3, Real::INFINITY, 4001);
            let closest = curve
                .iter()
                .map(|s| (s.right_px - r).norm())
                .fold(Real::INFINITY, Real::min);
            assert!(closest < 0.05, "{closest}");
        }
    }

    #[test]
    fn looking_at_builds_a_rectified_rig_that_sees_its_target() {
        let rig = StereoRig::default_cell(640, 480).unwrap();
        let report = rig.report();
        assert!(report.rectified, "{:?}", report.rectification_issues);
        assert!(report.warnings.is_empty(), "{:?}", report.warnings);
        assert_relative_eq!(rig.baseline_m(), 0.12, epsilon = 1e-12);
        let target = Point3::from(DEFAULT_CELL_TARGET);
        let [l, r] = rig.project_in_images(&target);
        let (l, r) = (l.unwrap(), r.unwrap());
        // Rectified: same row; the target is on the left camera's axis + half a baseline.
        assert_relative_eq!(l.y, r.y, epsilon = 1e-9);
        assert_relative_eq!(l.y, 239.5, epsilon = 1e-9);
        assert!(l.x > r.x, "positive disparity");
        // Image up is world up.
        let above = rig
            .left()
            .project(&(target + Vector3::new(0.0, 0.0, 0.1)))
            .unwrap();
        assert!(above.y < l.y);
        // Same field of view at 1280×960.
        let big = StereoRig::default_cell(1280, 960).unwrap();
        let lb = big.left().project(&target).unwrap();
        assert_relative_eq!((lb.x + 0.5) / 2.0 - 0.5, l.x, epsilon = 1e-9);
    }

    #[test]
    fn report_flags_swapped_and_millimetre_rigs() {
        let rig = calibrated_rig();
        assert!(!rig.report().rectified);
        let left = rig.left().clone();
        let k = *rig.right().intrinsics();
        let mm = StereoRig::new(
            left.clone(),
            k,
            Distortion::NONE,
            Pose::translation(-120.0, 0.0, 0.0),
        )
        .unwrap();
        assert!(
            mm.report()
                .warnings
                .iter()
                .any(|w| w.contains("millimetres"))
        );
        let swapped = StereoRig::new(
            left.clone(),
            k,
            Distortion::NONE,
            Pose::translation(0.12, 0.0, 0.0),
        )
        .unwrap();
        assert!(
            swapped
                .report()
                .warnings
                .iter()
                .any(|w| w.contains("swapped"))
        );
        assert!(matches!(
            StereoRig::new(left, k, Distortion::NONE, Pose::identity()),
            Err(CameraError::ZeroBaseline { .. })
        ));
    }

    #[test]
    fn placed_at_keeps_the_relative_pose() {
        let rig = calibrated_rig();
        let moved = rig.placed_at(Pose::translation(1.0, 2.0, 3.0));
        assert_relative_eq!(
            moved.right_from_left().to_homogeneous(),
            rig.right_from_left().to_homogeneous(),
            epsilon = 1e-12
        );
    }
}
