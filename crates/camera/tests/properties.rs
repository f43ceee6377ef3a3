//! Laws of the camera model, checked on random rigs, points and pixels.

use drape_camera::{Camera, Distortion, Intrinsics, StereoRig};
use drape_geom::{Point2, Point3, Pose, Real, Vector3};
use proptest::prelude::*;

/// A realistic lens: ZED-like to OpenCV-sample-like distortion.
fn lens() -> impl Strategy<Value = (Intrinsics, Distortion)> {
    (
        400.0..900.0f64,
        -0.02..0.02f64,
        -15.0..15.0f64,
        -15.0..15.0f64,
        -0.3..0.0f64,
        -0.05..0.1f64,
        -0.002..0.002f64,
        -0.002..0.002f64,
        -0.02..0.15f64,
    )
        .prop_map(|(f, aspect, dcx, dcy, k1, k2, p1, p2, k3)| {
            let k = Intrinsics {
                fx: f,
                fy: f * (1.0 + aspect),
                cx: 319.5 + dcx,
                cy: 239.5 + dcy,
                width_px: 640,
                height_px: 480,
            };
            (k, Distortion { k1, k2, p1, p2, k3 })
        })
        // A real lens is invertible over its image: strong barrel terms with
        // no compensating higher terms fold before the corners.
        .prop_filter("the lens model folds inside the image", |(k, d)| {
            let camera = Camera::new(*k, *d, Pose::identity()).unwrap();
            [(-0.5, -0.5), (639.5, -0.5), (-0.5, 479.5), (639.5, 479.5)]
                .iter()
                .all(|(u, v)| camera.undistort_normalized(&Point2::new(*u, *v)).is_ok())
        })
}

fn pose() -> impl Strategy<Value = Pose> {
    (
        prop::array::uniform3(-2.0..2.0f64),
        prop::array::uniform3(-3.0..3.0f64),
    )
        .prop_map(|(t, r)| Pose::new(Vector3::from(t), Vector3::from(r)))
}

fn rig() -> impl Strategy<Value = StereoRig> {
    (
        lens(),
        lens(),
        pose(),
        0.05..0.3f64,
        prop::array::uniform3(-0.05..0.05f64),
    )
        .prop_map(|((kl, dl), (kr, dr), world_from_left, baseline, angles)| {
            let right_from_left = Pose::new(
                Vector3::new(-baseline, 0.01 * angles[0], 0.01 * angles[1]),
                Vector3::from(angles),
            );
            let left = Camera::new(kl, dl, world_from_left).unwrap();
            StereoRig::new(left, kr, dr, right_from_left).unwrap()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn triangulate_inverts_projection(
        rig in rig(),
        x in -0.4..0.4f64,
        y in -0.3..0.3f64,
        depth in 0.4..4.0f64,
    ) {
        let p = rig.world_from_left() * Point3::new(x * depth, y * depth, depth);
        let (Some(l), Some(r)) = (rig.left().project(&p), rig.right().project(&p)) else {
            return Err(TestCaseError::reject("not seen by both cameras"));
        };
        let t = rig.triangulate(&l, &r).unwrap();
        prop_assert!((t.point_in_world - p).norm() < 1e-7 * depth, "{} vs {}", t.point_in_world, p);
        prop_assert!(t.reprojection_error_px[0] < 1e-6 && t.reprojection_error_px[1] < 1e-6);
    }

    #[test]
    fn undistort_after_distort_is_the_identity_over_the_image(
        (k, d) in lens(),
        u in -0.5..639.4f64,
        v in -0.5..479.4f64,
    ) {
        let camera = Camera::new(k, d, Pose::identity()).unwrap();
        let pixel = Point2::new(u, v);
        // pixel -> ideal -> pixel
        let xn = camera.undistort_normalized(&pixel).unwrap();
        let back = k.pixel_from_normalized(&d.distort(&xn));
        prop_assert!((back - pixel).norm() < 1e-8);
        // ideal -> pixel -> ideal
        let p_in_camera = Point3::new(xn.x, xn.y, 1.0);
        let projected = camera.project_from_camera_frame(&p_in_camera).unwrap();
        let again = camera.undistort_normalized(&projected).unwrap();
        prop_assert!((again - xn).norm() < 1e-10);
    }

    #[test]
    fn a_pose_composed_with_its_inverse_is_the_identity(a in pose(), p in prop::array::uniform3(-5.0..5.0f64)) {
        let p = Point3::from(p);
        prop_assert!(((a * a.inverse()) * p - p).norm() < 1e-12);
        prop_assert!((a.inverse() * (a * p) - p).norm() < 1e-12);
    }

    #[test]
    fn the_epipolar_curve_passes_through_the_match(
        rig in rig(),
        x in -0.4..0.4f64,
        y in -0.3..0.3f64,
        depth in 0.4..4.0f64,
    ) {
        let p_in_left = Point3::new(x * depth, y * depth, depth);
        let p = rig.world_from_left() * p_in_left;
        let (Some(l), Some(r)) = (rig.left().project(&p), rig.right().project(&p)) else {
            return Err(TestCaseError::reject("not seen by both cameras"));
        };
        // Sample exactly at the point's depth: the curve goes through it.
        let samples = rig.epipolar_curve(&l, 0.5 * depth, depth, 2);
        let last = samples.last().unwrap();
        prop_assert!((last.depth_m - depth).abs() < 1e-9 * depth);
        prop_assert!((last.right_px - r).norm() < 1e-6);
        prop_assert!(rig.epipolar_distance_px(&l, &r).unwrap() < 1e-6);
    }
}

#[test]
fn opposite_pixels_give_no_triangulation() {
    // Rays that meet behind the cameras are refused rather than returned.
    let rig = StereoRig::default_cell(640, 480).unwrap();
    let left_px = Point2::new(200.0, 240.0);
    let right_px = Point2::new(400.0, 240.0); // negative disparity
    assert!(rig.triangulate(&left_px, &right_px).is_none());
    let nan = Point2::new(Real::NAN, 1.0);
    assert!(rig.triangulate(&nan, &right_px).is_none());
}
