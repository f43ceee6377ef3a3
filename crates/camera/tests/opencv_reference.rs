//! Our camera model against OpenCV on real data: the OpenCV sample stereo
//! chessboard pairs calibrated by OpenCV (`tests/data/opencv_stereo_chessboard`,
//! `reference_opencv.json`; unit = one chessboard square), and the AIRO lab's
//! camera test vectors (`tests/data/camera_vectors`).

use drape_camera::{
    Camera, Distortion, Intrinsics, StereoRig, UndistortOptions, triangulate_linear,
};
use drape_geom::{Matrix3, Point2, Point3, Pose, Real};
use nalgebra::{Matrix3x4, Matrix4, Translation3};
use serde_json::Value;

const CHESSBOARD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/data/opencv_stereo_chessboard/reference_opencv.json"
);
const VECTORS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/data/camera_vectors/airo_test_vectors.json"
);

fn load(path: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("test data in tests/data"))
        .expect("valid JSON")
}

fn numbers(v: &Value) -> Vec<Real> {
    match v {
        Value::Array(items) => items.iter().flat_map(numbers).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        other => panic!("not a number: {other}"),
    }
}

fn matrix3(v: &Value) -> Matrix3 {
    Matrix3::from_row_slice(&numbers(v))
}

fn matrix3x4(v: &Value) -> Matrix3x4<Real> {
    Matrix3x4::from_row_slice(&numbers(v))
}

fn points2(v: &Value) -> Vec<Point2> {
    numbers(v)
        .chunks(2)
        .map(|c| Point2::new(c[0], c[1]))
        .collect()
}

fn points3(v: &Value) -> Vec<Point3> {
    numbers(v)
        .chunks(3)
        .map(|c| Point3::new(c[0], c[1], c[2]))
        .collect()
}

/// The rig exactly as OpenCV calibrated it; the world is the left camera.
fn opencv_rig(r: &Value) -> StereoRig {
    let size = numbers(&r["image_size_wh"]);
    let (w, h) = (size[0] as u32, size[1] as u32);
    let kl = Intrinsics::from_matrix(&matrix3(&r["K1"]), w, h).unwrap();
    let kr = Intrinsics::from_matrix(&matrix3(&r["K2"]), w, h).unwrap();
    let dl = Distortion::from_opencv(&numbers(&r["D1"])).unwrap();
    let dr = Distortion::from_opencv(&numbers(&r["D2"])).unwrap();
    let rotation = drape_camera::rotation_from_matrix(&matrix3(&r["R"])).unwrap();
    let t = numbers(&r["T"]);
    let right_from_left = Pose::from_parts(Translation3::new(t[0], t[1], t[2]), rotation);
    let left = Camera::new(kl, dl, Pose::identity()).unwrap();
    StereoRig::new(left, kr, dr, right_from_left).unwrap()
}

/// OpenCV's `undistortPoints` algorithm (`cvUndistortPointsInternal`): a
/// fixed-point iteration `x ← (x₀ − δ_tangential(x)) / radial(x)`, run for a
/// fixed 5 iterations by the `undistortPoints(src, dst, K, D, R, P)` overload.
/// Here only to show that the reference is exactly that, unconverged.
fn opencv_fixed_point_undistort(camera: &Camera, px: &Point2, iterations: usize) -> Point2 {
    let d = camera.distortion();
    let x0 = camera.intrinsics().normalized_from_pixel(px);
    let (mut x, mut y) = (x0.x, x0.y);
    for _ in 0..iterations {
        let r2 = x * x + y * y;
        let icdist = 1.0 / (1.0 + ((d.k3 * r2 + d.k2) * r2 + d.k1) * r2);
        let dx = 2.0 * d.p1 * x * y + d.p2 * (r2 + 2.0 * x * x);
        let dy = d.p1 * (r2 + 2.0 * y * y) + 2.0 * d.p2 * x * y;
        x = (x0.x - dx) * icdist;
        y = (x0.y - dy) * icdist;
    }
    camera
        .intrinsics()
        .pixel_from_normalized(&Point2::new(x, y))
}

#[test]
fn undistorted_corners_match_opencv() {
    let r = load(CHESSBOARD);
    let rig = opencv_rig(&r);
    let scale = 640.0;
    let (mut worst_converged, mut worst_emulated, mut worst_opencv_residual): (Real, Real, Real) =
        (0.0, 0.0, 0.0);
    for view in r["views"].as_array().unwrap() {
        for (camera, raw, reference) in [
            (rig.left(), "corners_left_px", "undistorted_left_px"),
            (rig.right(), "corners_right_px", "undistorted_right_px"),
        ] {
            let raw = points2(&view[raw]);
            let reference = points2(&view[reference]);
            let reproject = |ideal: &Point2| {
                let xn = camera.intrinsics().normalized_from_pixel(ideal);
                camera
                    .intrinsics()
                    .pixel_from_normalized(&camera.distortion().distort(&xn))
            };
            for (observed, theirs) in raw.iter().zip(&reference) {
                let ours = camera.undistort_pixel(observed).unwrap();
                // Ours is converged: it distorts back onto the observed corner.
                assert!((reproject(&ours) - observed).norm() < 1e-8);
                worst_converged = worst_converged.max((ours - theirs).amax());
                let emulated = opencv_fixed_point_undistort(camera, observed, 5);
                worst_emulated = worst_emulated.max((emulated - theirs).amax());
                worst_opencv_residual =
                    worst_opencv_residual.max((reproject(theirs) - observed).norm());
            }
        }
    }
    // With OpenCV's algorithm and iteration count we reproduce its numbers
    // to 1e-6 of the image scale ...
    eprintln!(
        "undistortion: emulated-OpenCV diff {worst_emulated:.2e} px, converged diff {worst_converged:.2e} px, \
         OpenCV residual {worst_opencv_residual:.2e} px"
    );
    assert!(
        worst_emulated < 1e-6 * scale,
        "emulated OpenCV differs by {worst_emulated} px"
    );
    // ... and OpenCV's 5 iterations leave up to ~0.02 px on this strongly
    // distorted lens (k1 = -0.28), which is the whole of the difference
    // between its result and our converged one.
    assert!(worst_opencv_residual > 1e-3, "{worst_opencv_residual}");
    assert!(
        worst_converged < 0.03,
        "converged vs OpenCV: {worst_converged} px"
    );
    assert!(worst_converged <= 1.5 * worst_opencv_residual);
}

#[test]
fn fundamental_and_essential_matrices_match_opencv_up_to_scale() {
    let r = load(CHESSBOARD);
    let rig = opencv_rig(&r);
    for (ours, key) in [
        (rig.fundamental_matrix(), "F"),
        (rig.essential_matrix(), "E"),
    ] {
        let theirs = matrix3(&r[key]);
        let (a, b) = (ours / ours.norm(), theirs / theirs.norm());
        let sign = if (a.component_mul(&b)).sum() < 0.0 {
            -1.0
        } else {
            1.0
        };
        let diff = (a - b * sign).amax();
        assert!(diff < 1e-6, "{key}: {diff}");
    }
}

#[test]
fn epipolar_distances_of_real_corners_match_opencv() {
    let r = load(CHESSBOARD);
    let rig = opencv_rig(&r);
    let mut distances = Vec::new();
    for view in r["views"].as_array().unwrap() {
        for (l, rp) in points2(&view["corners_left_px"])
            .iter()
            .zip(points2(&view["corners_right_px"]))
        {
            distances.push(rig.epipolar_distance_px(l, &rp).unwrap());
        }
    }
    let mean = distances.iter().sum::<Real>() / distances.len() as Real;
    let reference = r["summary"]["epipolar_distance_px_mean"].as_f64().unwrap();
    eprintln!("epipolar distance: ours {mean:.6} px, OpenCV {reference:.6} px");
    assert!(
        (mean - reference).abs() < 1e-3,
        "ours {mean}, OpenCV {reference}"
    );
}

#[test]
fn linear_triangulation_reproduces_opencv_in_the_rectified_frame() {
    let r = load(CHESSBOARD);
    let rig = opencv_rig(&r);
    let (r1, r2) = (matrix3(&r["R1"]), matrix3(&r["R2"]));
    let (p1, p2) = (matrix3x4(&r["P1"]), matrix3x4(&r["P2"]));
    // undistortPoints(R = Ri, P = Pi): the ideal ray rotated into the
    // rectified frame and imaged by the rectified camera.
    let rectify = |camera: &Camera, rect: &Matrix3, p: &Matrix3x4<Real>, px: &Point2| {
        let xn = camera
            .undistort_normalized_with(px, &UndistortOptions::default())
            .unwrap();
        let ray = rect * nalgebra::Vector3::new(xn.x, xn.y, 1.0);
        let h = p.fixed_columns::<3>(0) * ray;
        Point2::new(h.x / h.z, h.y / h.z)
    };
    let mut worst_px: Real = 0.0;
    let mut worst_point: Real = 0.0;
    for view in r["views"].as_array().unwrap() {
        let left = points2(&view["corners_left_px"]);
        let right = points2(&view["corners_right_px"]);
        let reference = points3(&view["triangulated_rectified_frame"]);
        let rect_l = points2(&view["rectified_left_px"]);
        let rect_r = points2(&view["rectified_right_px"]);
        for i in 0..left.len() {
            let ul = rectify(rig.left(), &r1, &p1, &left[i]);
            let ur = rectify(rig.right(), &r2, &p2, &right[i]);
            worst_px = worst_px
                .max((ul - rect_l[i]).amax())
                .max((ur - rect_r[i]).amax());
            // Triangulating OpenCV's own rectified pixels isolates the DLT.
            let x = triangulate_linear(&[(p1, rect_l[i]), (p2, rect_r[i])]).unwrap();
            let scale = reference[i].coords.norm();
            worst_point = worst_point.max((x - reference[i]).norm() / scale);
        }
    }
    // Our rectified pixels differ from OpenCV's only by OpenCV's unconverged
    // undistortion (see `undistorted_corners_match_opencv`).
    eprintln!(
        "rectified pixels: worst diff {worst_px:.2e} px; DLT vs cv::triangulatePoints {worst_point:.2e} (relative)"
    );
    assert!(worst_px < 0.03, "rectified pixels differ by {worst_px}");
    assert!(
        worst_point < 1e-6,
        "DLT differs from cv::triangulatePoints by {worst_point} (relative)"
    );
}

#[test]
fn refined_triangulation_agrees_with_opencv_and_the_board_geometry() {
    let r = load(CHESSBOARD);
    let rig = opencv_rig(&r);
    let (cols, rows) = (9, 6);
    let mut spacing = Vec::new();
    let mut worst_planarity: Real = 0.0;
    let mut worst_vs_opencv: Real = 0.0;
    for view in r["views"].as_array().unwrap() {
        let left = points2(&view["corners_left_px"]);
        let right = points2(&view["corners_right_px"]);
        let reference = points3(&view["triangulated_left_camera_frame"]);
        let ours: Vec<Point3> = left
            .iter()
            .zip(&right)
            .map(|(l, rp)| rig.triangulate(l, rp).unwrap().point_in_world)
            .collect();
        for (a, b) in ours.iter().zip(&reference) {
            worst_vs_opencv = worst_vs_opencv.max((a - b).norm() / b.coords.norm());
        }
        for j in 0..rows {
            for i in 0..cols {
                let k = j * cols + i;
                if i + 1 < cols {
                    spacing.push((ours[k + 1] - ours[k]).norm());
                }
                if j + 1 < rows {
                    spacing.push((ours[k + cols] - ours[k]).norm());
                }
            }
        }
        // Planarity: smallest singular value of the centred points / sqrt(n).
        let n = ours.len() as Real;
        let centroid = ours
            .iter()
            .fold(nalgebra::Vector3::zeros(), |s, p| s + p.coords)
            / n;
        let mut scatter = Matrix3::zeros();
        for p in &ours {
            let d = p.coords - centroid;
            scatter += d * d.transpose();
        }
        let smallest = scatter.symmetric_eigenvalues().min().max(0.0).sqrt();
        worst_planarity = worst_planarity.max(smallest / n.sqrt());
    }
    let mean = spacing.iter().sum::<Real>() / spacing.len() as Real;
    // OpenCV: mean 1.0013, worst planarity RMS 0.065 squares. The refined
    // (maximum-likelihood) points differ from OpenCV's linear ones by the
    // noise level only.
    eprintln!(
        "refined triangulation: mean neighbour distance {mean:.5}, worst planarity RMS {worst_planarity:.4}, \
         vs OpenCV linear {worst_vs_opencv:.2e} (relative)"
    );
    assert!((mean - 1.0).abs() < 0.005, "mean neighbour distance {mean}");
    assert!(worst_planarity < 0.08, "planarity RMS {worst_planarity}");
    assert!(
        worst_vs_opencv < 5e-3,
        "refined vs OpenCV linear: {worst_vs_opencv} (relative)"
    );
}

#[test]
fn airo_projection_vectors() {
    let v = load(VECTORS);
    let k = Intrinsics::from_matrix(&matrix3(&v["intrinsics_K"]), 400, 300).unwrap();
    let m = Matrix4::from_row_slice(&numbers(&v["camera_pose_in_world_4x4"]));
    let rotation =
        drape_camera::rotation_from_matrix(&m.fixed_view::<3, 3>(0, 0).into_owned()).unwrap();
    let world_from_camera =
        Pose::from_parts(Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]), rotation);
    let camera = Camera::new(k, Distortion::NONE, world_from_camera).unwrap();
    let world = points3(&v["points_world"]);
    let in_camera = points3(&v["points_camera"]);
    let uv = points2(&v["points_image_uv"]);
    for i in 0..world.len() {
        assert!((camera.camera_from_world() * world[i] - in_camera[i]).norm() < 1e-6);
        let px = camera.project(&world[i]).unwrap();
        assert!((px - uv[i]).norm() < 0.01, "{px} vs {}", uv[i]);
        // And back: the ray through the pixel passes within 0.01 m of the point.
        let ray = camera.ray(&px).unwrap();
        let d = world[i] - ray.origin;
        let off_ray = (d - ray.direction.vector() * d.dot(&ray.direction.vector())).norm();
        assert!(off_ray < 1e-9);
    }
}

#[test]
fn airo_two_view_triangulation_case() {
    let v = &load(VECTORS)["two_view_triangulation_case"];
    let k = Intrinsics::from_matrix(&matrix3(&v["K_both"]), 4000, 4000).unwrap();
    let pose = |key: &str| {
        let m = Matrix4::from_row_slice(&numbers(&v[key]));
        let rotation =
            drape_camera::rotation_from_matrix(&m.fixed_view::<3, 3>(0, 0).into_owned()).unwrap();
        Pose::from_parts(Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]), rotation)
    };
    let left = Camera::new(k, Distortion::NONE, pose("camera1_pose_in_world")).unwrap();
    let right = Camera::new(k, Distortion::NONE, pose("camera2_pose_in_world")).unwrap();
    let rig = StereoRig::from_cameras(left, right).unwrap();
    let uv1 = points2(&v["uv1"])[0];
    let uv2 = points2(&v["uv2"])[0];
    let t = rig.triangulate(&uv1, &uv2).unwrap();
    let expected = points3(&v["point_world"])[0];
    let opencv = points3(&v["opencv_triangulatePoints_result"])[0];
    assert!(
        (t.point_in_world - expected).norm() < 1e-9,
        "{}",
        t.point_in_world
    );
    assert!((t.point_in_world - opencv).norm() < 1e-9);
    assert!(t.reprojection_error_px[0] < 1e-6 && t.reprojection_error_px[1] < 1e-6);
    // And forwards: the pixels are the projections of the point.
    assert!((rig.left().project(&expected).unwrap() - uv1).norm() < 1e-6);
    assert!((rig.right().project(&expected).unwrap() - uv2).norm() < 1e-6);
}
