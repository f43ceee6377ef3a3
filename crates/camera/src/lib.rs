//! Calibrated cameras and stereo rigs: OpenCV's pinhole + `k1 k2 p1 p2 k3`
//! model, projection, pixel rays, undistortion, epipolar geometry and
//! triangulation.
//!
//! # Conventions
//!
//! - Camera frame as OpenCV's: +X right, +Y down, +Z forward along the
//!   optical axis. Units metres.
//! - Pixels `(u, v)` with the *centre* of the top-left pixel at `(0, 0)`;
//!   the image spans `[-0.5, w - 0.5) × [-0.5, h - 0.5)`.
//! - A camera's pose is `world_from_camera`; a rig's is its left camera's
//!   (`world_from_left`), and `right_from_left` is OpenCV's stereo `R`, `T`
//!   (`p_in_right = R p_in_left + T`).
//! - "Ideal" or "undistorted" coordinates are those of the same camera
//!   without lens distortion; "normalized" coordinates are `(X/Z, Y/Z)`.
//!
//! The lens model and its inverse are in [`lens`]; a placed camera in
//! [`camera`]; the two-view geometry (essential and fundamental matrices,
//! epipolar lines and curves, triangulation, rig diagnostics and the
//! simulated cell's rig) in [`stereo`].
//!
//! Why our own model rather than `cam-geom` + `opencv-ros-camera`: the
//! model is fifty lines of nalgebra, and we need what those crates do not
//! expose: the analytic projection Jacobian (for the reprojection-error
//! refinement), the radius where the distortion polynomial folds (so that
//! far off-axis points do not project into the image as ghosts), Newton
//! undistortion with a reported convergence check, and sampled distorted
//! epipolar curves. It is tested against OpenCV's own numbers on real
//! calibration data (`tests/opencv_reference.rs`).
//!
//! ```
//! use drape_camera::StereoRig;
//! use drape_geom::Point3;
//! let rig = StereoRig::default_cell(640, 480).unwrap();
//! let p_in_world = Point3::new(0.05, 0.02, 1.1);
//! let left_px = rig.left().project(&p_in_world).unwrap();
//! let right_px = rig.right().project(&p_in_world).unwrap();
//! let t = rig.triangulate(&left_px, &right_px).unwrap();
//! assert!((t.point_in_world - p_in_world).norm() < 1e-9);
//! ```

pub mod camera;
pub mod lens;
pub mod stereo;

pub use camera::{Camera, Ray};
pub use lens::{Distortion, Intrinsics, UndistortOptions};
pub use stereo::{
    DEFAULT_CELL_RIG_CENTRE, DEFAULT_CELL_TARGET, EpipolarLine, EpipolarSample, RigReport,
    StereoRig, StereoRigSpec, Triangulation, triangulate_linear,
};

use drape_geom::{Matrix3, Real, Rotation};

/// `value` as Rust prints it, or in exponent form when that would be long
/// (an absurd calibration value must not fill the terminal).
fn compact(value: Real) -> String {
    let plain = value.to_string();
    if plain.len() > 16 {
        format!("{value:e}")
    } else {
        plain
    }
}

/// Bad camera parameters or a failed camera computation.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CameraError {
    /// A parameter outside its valid range.
    #[error("{field} must be {requirement}, got {}", compact(*.value))]
    InvalidParameter {
        /// The parameter's name.
        field: &'static str,
        /// The value given.
        value: Real,
        /// What it must be.
        requirement: &'static str,
    },
    /// A non-finite value where a finite one is needed.
    #[error("{field} is not finite")]
    NotFinite {
        /// What was not finite.
        field: &'static str,
    },
    /// A distortion this model cannot represent.
    #[error("unsupported distortion: {0}")]
    UnsupportedDistortion(String),
    /// A matrix or quaternion that should be a rotation is not one.
    #[error("not a rotation: {0}")]
    NotARotation(String),
    /// The two cameras of a rig coincide.
    #[error("the stereo baseline is {baseline_m} m: the two cameras must be apart")]
    ZeroBaseline {
        /// Distance between the optical centres, metres.
        baseline_m: Real,
    },
    /// Undistortion did not converge (or left the lens model's valid region).
    #[error(
        "undistortion of normalized point ({:.6}, {:.6}) did not converge: residual {residual:.3e} after {iterations} iterations",
        normalized[0], normalized[1]
    )]
    UndistortionFailed {
        /// The distorted normalized point.
        normalized: [Real; 2],
        /// Remaining residual, normalized units.
        residual: Real,
        /// Iterations taken.
        iterations: usize,
    },
    /// A rig whose values are valid numbers but no real rig's.
    #[error("implausible rig: {0}")]
    Implausible(String),
    /// A rig whose cameras are further apart than any real stereo pair's:
    /// its translation is likely in millimetres, read as metres.
    #[error(
        "implausible rig: the baseline is {baseline_m:.3e} m (at most {max_m} m): was the translation given in millimetres?"
    )]
    BaselineTooLong {
        /// The baseline, metres.
        baseline_m: Real,
        /// The longest taken, metres.
        max_m: Real,
    },
    /// A rig cannot be placed as asked.
    #[error("cannot place the rig: {0}")]
    Placement(&'static str),
}

/// Largest deviation of `RᵀR` from the identity accepted as a rotation read
/// from a file (files written in single precision carry about 1e-7).
pub const ROTATION_TOLERANCE: Real = 1e-5;

/// A rotation from a 3×3 matrix read from a file: every entry finite,
/// `RᵀR = I` within [`ROTATION_TOLERANCE`], determinant +1 (a reflection is
/// refused). The result is the nearest exact rotation.
pub fn rotation_from_matrix(m: &Matrix3) -> Result<Rotation, CameraError> {
    if !m.iter().all(|v| v.is_finite()) {
        return Err(CameraError::NotARotation("an entry is not finite".into()));
    }
    let deviation = (m.transpose() * m - Matrix3::identity()).abs().max();
    if deviation > ROTATION_TOLERANCE {
        return Err(CameraError::NotARotation(format!(
            "RᵀR differs from the identity by {deviation:.2e} (tolerance {ROTATION_TOLERANCE:.0e})"
        )));
    }
    let det = m.determinant();
    if det < 0.0 {
        return Err(CameraError::NotARotation(format!(
            "determinant {det:.6} (a reflection)"
        )));
    }
    let q = Rotation::from_matrix_eps(m, 1e-15, 100, Rotation::identity());
    Ok(Rotation::new_normalize(q.into_inner()))
}

/// A rotation from a quaternion `(x, y, z, w)` read from a file (the ROS
/// order): finite, norm within 1e-3 of one (files round to a few digits),
/// then normalised.
pub fn rotation_from_xyzw(xyzw: [Real; 4]) -> Result<Rotation, CameraError> {
    let [x, y, z, w] = xyzw;
    let q = nalgebra::Quaternion::new(w, x, y, z);
    let n = q.norm();
    if !n.is_finite() || (n - 1.0).abs() > 1e-3 {
        return Err(CameraError::NotARotation(format!(
            "quaternion (x, y, z, w) = {xyzw:?} has norm {n}, not 1"
        )));
    }
    Ok(Rotation::new_normalize(q))
}

/// The `(x, y, z, w)` components of a rotation, with `w ≥ 0`.
pub fn xyzw_from_rotation(rotation: &Rotation) -> [Real; 4] {
    let q = rotation.quaternion();
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.i, s * q.j, s * q.k, s * q.w]
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use drape_geom::Vector3;

    #[test]
    fn rotation_checks() {
        let r = Rotation::from_scaled_axis(Vector3::new(0.3, -0.2, 1.0));
        let m = r.to_rotation_matrix().into_inner();
        assert_relative_eq!(
            rotation_from_matrix(&m).unwrap().angle_to(&r),
            0.0,
            epsilon = 1e-7
        );
        assert!(rotation_from_matrix(&(m * 1.01)).is_err());
        assert!(
            rotation_from_matrix(&(-m))
                .unwrap_err()
                .to_string()
                .contains("reflection")
        );
        let q = xyzw_from_rotation(&r);
        assert!(rotation_from_xyzw(q).unwrap().angle_to(&r) < 1e-7);
        assert!(rotation_from_xyzw([0.0; 4]).is_err());
        assert!(rotation_from_xyzw([Real::NAN, 0.0, 0.0, 1.0]).is_err());
    }
}
