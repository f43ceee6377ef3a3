//! Every rig format: read against known values, round trips where the
//! format can be written, and bad files refused with the field named.
//!
//! The OpenCV and ROS fixtures carry OpenCV's own calibration of its sample
//! stereo chessboard pairs (`tests/data/opencv_stereo_chessboard/
//! reference_opencv.json`, unit = one square), written the way OpenCV's
//! FileStorage and ROS's `camera_calibration_parsers` write them.

use drape_camera::StereoRig;
use drape_geom::{Matrix3, Pose, Vector3};
use drape_io::rig::{
    RigFileError, RigFormat, RigReadOptions, read_rig, read_rig_file, rig_to_value, write_rig,
};
use drape_io::{cloth_competition, opencv, pose, ros};
use proptest::prelude::*;

mod common;

use common::temp_dir;

const REFERENCE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/data/opencv_stereo_chessboard/reference_opencv.json"
);

const M1: &str = "5.3606537523293332e+02, 0., 3.4237039756834781e+02, 0., 5.3600815520113190e+02, 2.3553241334219496e+02, 0., 0., 1.";
const D1: &str = "-2.6511712271421328e-01, -4.6614763959065324e-02, 1.8318965822874233e-03, -3.1472901897652448e-04, 2.5217982759859020e-01";
const M2: &str = "5.4234111043962025e+02, 0., 3.2832642305345576e+02, 0., 5.4160195350230936e+02, 2.4695513456279417e+02, 0., 0., 1.";
const D2: &str = "-2.8059633063996908e-01, 1.0444008200348959e-01, -5.5832990810393925e-04, 1.2987125011431691e-03, -2.3823949573684923e-02";
const R: &str = "9.9998527130771686e-01, 4.1277503239858810e-03, 3.5240381516941435e-03, -4.1267197493984036e-03, 9.9999144015654506e-01, -2.9966272518947549e-04, -3.5252449193902248e-03, 2.8511559371115891e-04, 9.9999374565911991e-01";
const T: &str = "-3.3442122557056382e+00, 4.1700079434119103e-02, 5.2806846187219127e-02";
const R1: &str = "9.9989002460432330e-01, -8.3442842236143532e-03, -1.2260163847233659e-02, 8.3424267783645950e-03, 9.9996518082060992e-01, -2.0263724345841828e-04, 1.2261427821143015e-02, 1.0033543916106538e-04, 9.9992482083433976e-01";
const P1: &str = "5.2077645514397977e+02, 0., 3.5057686614990234e+02, 0., 0., 5.2077645514397977e+02, 2.4305630493164062e+02, 0., 0., 0., 1., 0.";
const R2: &str = "0.9997976491247833, -0.012466804795486227, -0.01578732348271461, 0.012469196403044818, 0.9999222551406863, 5.306059250755414e-05, 0.015785434603422382, -0.000249905092834616, 0.9998753710347233";
const P2: &str = "520.7764551439798, 0.0, 350.57686614990234, -1741.9394867551541, 0.0, 520.7764551439798, 243.05630493164062, 0.0, 0.0, 0.0, 1.0, 0.0";

/// An OpenCV FileStorage matrix in block style, as `cv::FileStorage` writes it.
fn cv_matrix(name: &str, rows: usize, cols: usize, data: &str) -> String {
    format!(
        "{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n   data: [ {data} ]\n"
    )
}

fn opencv_single(image_size: bool) -> String {
    let mut s = String::from("%YAML:1.0\n---\n");
    if image_size {
        s += "imageSize: [ 640, 480 ]\n";
    }
    s += &cv_matrix("M1", 3, 3, M1);
    s += &cv_matrix("D1", 1, 5, D1);
    s += &cv_matrix("M2", 3, 3, M2);
    s += &cv_matrix("D2", 1, 5, D2);
    s += &cv_matrix("R", 3, 3, R);
    s += &cv_matrix("T", 3, 1, T);
    s
}

fn ros_info(name: &str, k: &str, d: &str, r: &str, p: &str) -> String {
    format!(
        "image_width: 640\nimage_height: 480\ncamera_name: {name}\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [{k}]\n\
         distortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [{d}]\n\
         rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [{r}]\nprojection_matrix:\n  rows: 3\n  cols: 4\n  data: [{p}]\n"
    )
}

fn put(dir: &std::path::Path, file: &str, text: &str) -> String {
    let path = dir.join(file);
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

fn reference_matrix(key: &str) -> Matrix3 {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(REFERENCE).unwrap()).unwrap();
    let flat: Vec<f64> = v[key]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r.as_array().unwrap().clone())
        .map(|x| x.as_f64().unwrap())
        .collect();
    Matrix3::from_row_slice(&flat)
}

fn assert_same_rig(a: &StereoRig, b: &StereoRig, tol: f64) {
    for (ca, cb) in [(a.left(), b.left()), (a.right(), b.right())] {
        assert_eq!(ca.image_size(), cb.image_size());
        let (ka, kb) = (ca.intrinsics(), cb.intrinsics());
        assert!(
            (ka.matrix() - kb.matrix()).amax() < tol * 1e3,
            "{ka:?} vs {kb:?}"
        );
        let (da, db) = (ca.distortion().to_opencv(), cb.distortion().to_opencv());
        assert!(
            da.iter().zip(db).all(|(x, y)| (x - y).abs() < tol),
            "{da:?} vs {db:?}"
        );
    }
    let diff = (a.right_from_left().to_homogeneous() - b.right_from_left().to_homogeneous()).amax();
    assert!(diff < tol, "right_from_left differs by {diff}");
    let diff = (a.world_from_left().to_homogeneous() - b.world_from_left().to_homogeneous()).amax();
    assert!(diff < tol, "world_from_left differs by {diff}");
}

fn expect_error(result: Result<drape_io::rig::LoadedRig, RigFileError>, needles: &[&str]) {
    match result {
        Ok(_) => panic!("accepted a bad file (expected {needles:?})"),
        Err(e) => {
            let message = e.to_string();
            for needle in needles {
                assert!(message.contains(needle), "{needle:?} not in {message:?}");
            }
        }
    }
}

#[test]
fn opencv_single_file_reproduces_opencvs_epipolar_geometry() {
    let tmp = temp_dir("rig-opencv-single");
    let dir = tmp.path();
    let path = put(dir, "stereo.yml", &opencv_single(true));
    let loaded = read_rig(&path, &RigReadOptions::default()).unwrap();
    assert_eq!(loaded.format, RigFormat::OpenCv);
    assert!(!loaded.world_pose_given);
    let f = loaded.rig.fundamental_matrix();
    let reference = reference_matrix("F");
    let reference = reference / reference.norm();
    let sign = if f.component_mul(&reference).sum() < 0.0 {
        -1.0
    } else {
        1.0
    };
    assert!((f - reference * sign).amax() < 1e-6);
    assert!((loaded.rig.baseline_m() - 3.3448).abs() < 1e-3);
}

#[test]
fn opencv_image_size_may_come_from_the_images_and_t_may_be_millimetres() {
    let tmp = temp_dir("rig-opencv-size");
    let dir = tmp.path();
    let path = put(dir, "stereo.yml", &opencv_single(false));
    expect_error(
        read_rig(&path, &RigReadOptions::default()),
        &["imageSize", "stereo.yml"],
    );
    let options = RigReadOptions {
        image_size: Some((640, 480)),
        translation_unit_m: 0.001,
        ..Default::default()
    };
    let loaded = read_rig(&path, &options).unwrap();
    assert_eq!(loaded.rig.left().image_size(), (640, 480));
    assert!((loaded.rig.baseline_m() - 3.3448e-3).abs() < 1e-6);
    assert!(loaded.notes.iter().any(|n| n.contains("image size")));
    // A file whose size disagrees with the images is refused.
    let path = put(dir, "sized.yml", &opencv_single(true));
    let other = RigReadOptions {
        image_size: Some((1280, 960)),
        ..Default::default()
    };
    expect_error(
        read_rig(&path, &other),
        &["imageSize", "another resolution"],
    );
}

#[test]
fn opencv_intrinsics_extrinsics_pair_with_other_names() {
    let tmp = temp_dir("rig-opencv-pair");
    let dir = tmp.path();
    // The stereo_calib sample's pair; intrinsics with cameraMatrix1-style
    // names in flow style, extrinsics with the rectification it also writes.
    let intrinsics = format!(
        "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n\
         cameraMatrix1: !!opencv-matrix {{ rows: 3, cols: 3, dt: d, data: [ {M1} ] }}\n\
         distCoeffs1: !!opencv-matrix {{ rows: 1, cols: 5, dt: d, data: [ {D1} ] }}\n\
         cameraMatrix2: !!opencv-matrix {{ rows: 3, cols: 3, dt: d, data: [ {M2} ] }}\n\
         distCoeffs2: !!opencv-matrix {{ rows: 5, cols: 1, dt: d, data: [ {D2} ] }}\n"
    );
    let extrinsics = format!(
        "%YAML:1.0\n---\n{}{}{}{}",
        cv_matrix("R", 3, 3, R),
        cv_matrix("T", 3, 1, T),
        cv_matrix("R1", 3, 3, R1),
        cv_matrix("P1", 3, 4, P1)
    );
    let spec = format!(
        "{},{}",
        put(dir, "intrinsics.yml", &intrinsics),
        put(dir, "extrinsics.yml", &extrinsics)
    );
    let pair = read_rig(&spec, &RigReadOptions::default()).unwrap();
    assert_eq!(pair.format, RigFormat::OpenCvPair);
    let single = read_rig(
        &put(dir, "single.yml", &opencv_single(true)),
        &RigReadOptions::default(),
    )
    .unwrap();
    assert_same_rig(&pair.rig, &single.rig, 1e-12);
    // Intrinsics alone are not a rig.
    expect_error(
        read_rig(spec.split(',').next().unwrap(), &RigReadOptions::default()),
        &["extrinsics"],
    );
}

#[test]
fn opencv_round_trip() {
    let tmp = temp_dir("rig-opencv-round-trip");
    let dir = tmp.path();
    let single = read_rig(
        &put(dir, "a.yml", &opencv_single(true)),
        &RigReadOptions::default(),
    )
    .unwrap();
    let written = dir.join("b.yml");
    opencv::write_opencv_yaml(&written, &single.rig, 1.0).unwrap();
    let back = read_rig_file(&written, &RigReadOptions::default()).unwrap();
    assert_same_rig(&single.rig, &back.rig, 1e-12);
}

#[test]
fn ros_camera_info_pair_recovers_opencvs_stereo_extrinsics() {
    // stereoRectify's R1 P1 / R2 P2 are what a ROS stereo calibration
    // stores; combining the two files must give back stereoCalibrate's R, T.
    let tmp = temp_dir("rig-ros");
    let dir = tmp.path();
    let left = put(
        dir,
        "left.yaml",
        &ros_info("narrow_stereo/left", M1, D1, R1, P1),
    );
    let right = put(
        dir,
        "right.yaml",
        &ros_info("narrow_stereo/right", M2, D2, R2, P2),
    );
    let loaded = read_rig(&format!("{left},{right}"), &RigReadOptions::default()).unwrap();
    assert_eq!(loaded.format, RigFormat::RosCameraInfoPair);
    let opencv = read_rig(
        &put(dir, "opencv.yml", &opencv_single(true)),
        &RigReadOptions::default(),
    )
    .unwrap();
    // R1 R2 P2 are stored to about 1e-16; the recovered T agrees to 1e-9 squares.
    assert_same_rig(&loaded.rig, &opencv.rig, 1e-9);

    // The rectified description: parallel ideal cameras, baseline = -Tx / fx.
    let rectified = read_rig(
        &format!("{left},{right}"),
        &RigReadOptions {
            rectified_images: true,
            ..Default::default()
        },
    )
    .unwrap();
    let report = rectified.rig.report();
    assert!(report.rectified, "{:?}", report.rectification_issues);
    assert!((rectified.rig.baseline_m() - 1741.9394867551541 / 520.7764551439798).abs() < 1e-12);
    assert!((rectified.rig.baseline_m() - opencv.rig.baseline_m()).abs() < 1e-9);
}

#[test]
fn ros_message_form_and_misspelled_key() {
    let tmp = temp_dir("rig-ros-message");
    let dir = tmp.path();
    let message = |p: &str| {
        format!(
            "header:\n  frame_id: cam\nheight: 480\nwidth: 640\ndistortion_model: plumb_bob\n\
             d: [{D1}]\nk: [{M1}]\nr: [1, 0, 0, 0, 1, 0, 0, 0, 1]\np: [{p}]\n"
        )
    };
    let p_left = "536.0, 0, 342.0, 0, 0, 536.0, 235.0, 0, 0, 0, 1, 0";
    let p_right = "536.0, 0, 342.0, -64.32, 0, 536.0, 235.0, 0, 0, 0, 1, 0";
    let left = put(dir, "l.yaml", &message(p_left));
    let misspelled = ros_info("right", M1, D1, "1, 0, 0, 0, 1, 0, 0, 0, 1", p_right)
        .replace("distortion_coefficients", "distortion_coefficents");
    let right = put(dir, "r.yaml", &misspelled);
    let loaded = read_rig(&format!("{left},{right}"), &RigReadOptions::default()).unwrap();
    assert!((loaded.rig.baseline_m() - 0.12).abs() < 1e-12);
}

#[test]
fn ros_round_trip_of_a_rectified_rig() {
    let tmp = temp_dir("rig-ros-round-trip");
    let dir = tmp.path();
    let rig = StereoRig::default_cell(1280, 960).unwrap();
    let (l, r) = (dir.join("l.yaml"), dir.join("r.yaml"));
    ros::write_camera_infos(&l, &r, &rig).unwrap();
    let pair = format!("{},{}", l.display(), r.display());
    let back = read_rig(&pair, &RigReadOptions::default()).unwrap();
    // camera_info has no world pose: compare in the left camera's frame.
    assert_same_rig(&rig.placed_at(Pose::identity()), &back.rig, 1e-12);
    // An unrectified rig cannot be written without a rectification.
    let opencv = read_rig(
        &put(dir, "o.yml", &opencv_single(true)),
        &RigReadOptions::default(),
    )
    .unwrap();
    assert!(ros::camera_info_yaml(&opencv.rig).is_err());
}

#[test]
fn cloth_competition_folder() {
    let tmp = temp_dir("rig-cloth");
    let dir = tmp.path();
    // As the competition's cloth-tools writes them (ZED2i numbers).
    put(
        dir,
        cloth_competition::INTRINSICS_FILE,
        r#"{"image_resolution": {"width": 2208, "height": 1242},
            "focal_lengths_in_pixels": {"fx": 1056.0, "fy": 1056.0},
            "principal_point_in_pixels": {"cx": 1104.0, "cy": 621.0}}"#,
    );
    put(
        dir,
        cloth_competition::CAMERA_POSE_FILE,
        r#"{"position_in_meters": {"x": 1.2, "y": 0.1, "z": 0.9},
            "rotation_euler_xyz_in_radians": {"roll": -1.5707963267948966, "pitch": 0.0, "yaw": 1.5707963267948966}}"#,
    );
    put(
        dir,
        cloth_competition::RIGHT_IN_LEFT_FILE,
        r#"{"position_in_meters": {"x": 0.12, "y": 0.0, "z": 0.0},
            "rotation_euler_xyz_in_radians": {"roll": 0.0, "pitch": 0.0, "yaw": 0.0}}"#,
    );
    let loaded = read_rig_file(dir, &RigReadOptions::default()).unwrap();
    assert_eq!(loaded.format, RigFormat::ClothCompetition);
    assert!(loaded.world_pose_given);
    assert!((loaded.rig.baseline_m() - 0.12).abs() < 1e-12);
    // roll -90° then yaw 90° (extrinsic): the camera's +Z (optical axis)
    // looks along world -X, its +Y (image down) is world -Z.
    let axis = loaded.rig.left().optical_axis_in_world().vector();
    assert!(
        (axis - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12,
        "{axis}"
    );
    let down = loaded.rig.world_from_left().rotation * Vector3::y();
    assert!(
        (down - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12,
        "{down}"
    );
    assert!(loaded.rig.report().rectified);

    // Round trip through the writer.
    let out = dir.join("written");
    cloth_competition::write_rig_dir(&out, &loaded.rig).unwrap();
    let back = read_rig_file(&out, &RigReadOptions::default()).unwrap();
    assert_same_rig(&loaded.rig, &back.rig, 1e-12);
}

#[test]
fn drape_rig_round_trip_with_and_without_world_pose() {
    let tmp = temp_dir("rig-drape");
    let dir = tmp.path();
    let dist = drape_camera::Distortion {
        k1: -0.05,
        k2: 0.02,
        p1: 1e-4,
        p2: -3e-4,
        k3: -0.01,
    };
    let spec = drape_camera::StereoRigSpec {
        distortion: dist,
        ..Default::default()
    };
    let rig = rig_from_the_side(&spec);
    let path = dir.join("rig.json");
    write_rig(&path, &rig, true).unwrap();
    let back = read_rig_file(&path, &RigReadOptions::default()).unwrap();
    assert_eq!(back.format, RigFormat::Drape);
    assert!(back.world_pose_given);
    assert_same_rig(&rig, &back.rig, 1e-12);
    write_rig(&path, &rig, false).unwrap();
    let back = read_rig_file(&path, &RigReadOptions::default()).unwrap();
    assert!(!back.world_pose_given);
    assert_same_rig(&rig.placed_at(Pose::identity()), &back.rig, 1e-12);
}

/// A rig of `spec` off to one side and looking down a little, so that no
/// axis of its pose is trivial.
fn rig_from_the_side(spec: &drape_camera::StereoRigSpec) -> StereoRig {
    let (centre, target) = ([0.3, -1.2, 1.1].into(), [0.0, 0.0, 0.9].into());
    StereoRig::looking_at(spec, &centre, &target, &Vector3::z()).unwrap()
}

#[test]
fn a_comma_in_a_folder_is_part_of_its_name_to_read_rig_file_and_joins_two_files_to_read_rig() {
    let tmp = temp_dir("rig-comma");
    let dir = tmp.path().join("left,right");
    let rig = StereoRig::default_cell(640, 480).unwrap();
    write_rig(dir.join("rig.json"), &rig, true).unwrap();
    let loaded = read_rig_file(&dir, &RigReadOptions::default()).unwrap();
    assert_eq!(loaded.format, RigFormat::Drape);
    let spec = dir.display().to_string();
    assert!(read_rig(&spec, &RigReadOptions::default()).is_err());
}

#[test]
fn pose_file_round_trip() {
    let tmp = temp_dir("rig-pose");
    let dir = tmp.path();
    let pose = Pose::new(Vector3::new(0.1, 0.2, 1.4), Vector3::new(-0.3, 0.2, 2.5));
    let path = dir.join("grip.json");
    pose::write_pose(&path, &pose).unwrap();
    let back = pose::read_pose(&path).unwrap();
    assert!((back.to_homogeneous() - pose.to_homogeneous()).amax() < 1e-12);
}

#[test]
fn rig_pose_and_competition_files_end_as_every_json_file() {
    // Pretty JSON and one final newline, as `file_error::write_json` writes.
    let tmp = temp_dir("rig-line-end");
    let dir = tmp.path();
    let rig = rig_from_the_side(&drape_camera::StereoRigSpec::default());
    let rig_file = dir.join("rig.json");
    write_rig(&rig_file, &rig, true).unwrap();
    let pose_file = dir.join("grip.json");
    pose::write_pose(&pose_file, rig.world_from_left()).unwrap();
    let competition = dir.join("competition");
    cloth_competition::write_rig_dir(&competition, &rig).unwrap();
    let competition_files = [
        cloth_competition::INTRINSICS_FILE,
        cloth_competition::CAMERA_POSE_FILE,
        cloth_competition::RIGHT_IN_LEFT_FILE,
    ]
    .map(|name| competition.join(name));
    for file in [rig_file, pose_file].iter().chain(&competition_files) {
        let text = std::fs::read_to_string(file).unwrap();
        let value: serde_json::Value = serde_json::from_str(&text).unwrap();
        let expected = serde_json::to_string_pretty(&value).unwrap() + "\n";
        assert_eq!(text, expected, "{}", file.display());
    }
}

// ---------------------------------------------------------------- bad files

/// A valid drape.rig/1 document to break.
fn good_drape_rig() -> serde_json::Value {
    rig_to_value(&StereoRig::default_cell(640, 480).unwrap(), true)
}

fn read_drape(
    dir: &std::path::Path,
    name: &str,
    text: &str,
) -> Result<drape_io::rig::LoadedRig, RigFileError> {
    read_rig(&put(dir, name, text), &RigReadOptions::default())
}

#[test]
fn bad_drape_rigs_are_refused_naming_the_field() {
    let tmp = temp_dir("rig-bad-drape");
    let dir = tmp.path();
    let good = good_drape_rig();
    let mut v = good.clone();
    v["left"]["fx"] = serde_json::json!(0.0);
    expect_error(read_drape(dir, "fx.json", &v.to_string()), &["left", "fx"]);
    let mut v = good.clone();
    v["right_from_left"]["orientation_xyzw"] = serde_json::json!([0.0, 0.0, 0.5, 0.5]);
    expect_error(
        read_drape(dir, "rot.json", &v.to_string()),
        &["right_from_left.orientation_xyzw"],
    );
    let mut v = good.clone();
    v["right_from_left"]["position"] = serde_json::json!([0.0, 0.0, 0.0]);
    expect_error(
        read_drape(dir, "base.json", &v.to_string()),
        &["right_from_left", "baseline"],
    );
    let mut v = good.clone();
    v["world_from_left"] = serde_json::json!([[1, 0, 0], [0, 1, 0], [0, 0, 1]]);
    expect_error(
        read_drape(dir, "shape.json", &v.to_string()),
        &["world_from_left", "4×4"],
    );
    let mut v = good.clone();
    v["left"]["cy"] = serde_json::Value::Null; // what a NaN becomes in JSON
    expect_error(
        read_drape(dir, "nan.json", &v.to_string()),
        &["left.cy", "NaN"],
    );
    let text = good
        .to_string()
        .replace("NaN", "")
        .replacen("\"fy\":", "\"fy\": NaN, \"_\":", 1);
    expect_error(read_drape(dir, "nan2.json", &text), &["nan2.json", "JSON"]);
    let mut v = good.clone();
    v["right"].as_object_mut().unwrap().remove("height_px");
    expect_error(
        read_drape(dir, "missing.json", &v.to_string()),
        &["right.height_px"],
    );
    let text = good.to_string();
    expect_error(
        read_drape(dir, "cut.json", &text[..text.len() / 2]),
        &["cut.json", "JSON"],
    );
    let mut v = good.clone();
    v["format"] = serde_json::json!("drape.rig/9");
    expect_error(read_drape(dir, "fmt.json", &v.to_string()), &["format"]);
    expect_error(read_drape(dir, "empty.json", ""), &["empty.json"]);
    expect_error(
        read_rig_file(dir.join("absent.json"), &RigReadOptions::default()),
        &["absent.json"],
    );
}

#[test]
fn bad_opencv_files_are_refused_naming_the_field() {
    let tmp = temp_dir("rig-bad-opencv");
    let dir = tmp.path();
    let good = opencv_single(true);
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "fx",
            good.replace(M1, &M1.replacen("5.3606537523293332e+02", "-5.36e+02", 1)),
            vec!["M1", "fx"],
        ),
        (
            "rot",
            good.replace(R, "1., 0., 0., 0., 1., 0., 0., 0., 3."),
            vec!["`R`", "not a rotation"],
        ),
        (
            "reflection",
            good.replace(R, "1., 0., 0., 0., 1., 0., 0., 0., -1."),
            vec!["`R`", "reflection"],
        ),
        ("baseline", good.replace(T, "0., 0., 0."), vec!["baseline"]),
        (
            "shape",
            good.replace(
                "   rows: 3\n   cols: 3\n   dt: d\n   data: [ 5.36",
                "   rows: 3\n   cols: 2\n   dt: d\n   data: [ 5.36",
            ),
            vec!["M1", "3 × 2"],
        ),
        (
            "nan",
            good.replace("-2.6511712271421328e-01", ".nan"),
            vec!["D1.data[0]"],
        ),
        ("missing", good.replace("M2:", "X2:"), vec!["M2 (or K2"]),
        (
            "truncated",
            good[..good.len() - 40].to_string() + "\n  data: [ 1, ",
            vec!["YAML"],
        ),
        (
            "distortion",
            good.replace(
                &cv_matrix("D1", 1, 5, D1),
                &cv_matrix("D1", 1, 8, &format!("{D1}, 0.5, 0., 0.")),
            ),
            vec!["D1", "k1 k2 p1 p2 k3"],
        ),
        (
            "size",
            good.replace("imageSize: [ 640, 480 ]", "imageSize: [ 640.5, 480 ]"),
            vec!["imageSize[0]"],
        ),
    ];
    for (name, text, needles) in cases {
        let result = read_rig(
            &put(dir, &format!("{name}.yml"), &text),
            &RigReadOptions::default(),
        );
        expect_error(result, &needles);
    }
}

#[test]
fn bad_ros_files_are_refused_naming_the_field() {
    let tmp = temp_dir("rig-bad-ros");
    let dir = tmp.path();
    let left = ros_info("l", M1, D1, R1, P1);
    let right = ros_info("r", M2, D2, R2, P2);
    let cases: Vec<(&str, String, String, Vec<&str>)> = vec![
        (
            "fx",
            left.replace("5.3606537523293332e+02", "0."),
            right.clone(),
            vec!["camera_matrix", "fx"],
        ),
        (
            "rot",
            left.clone(),
            right.replace("0.9997976491247833", "0.5"),
            vec!["rectification_matrix", "not a rotation"],
        ),
        (
            "baseline",
            left.clone(),
            right.replace("-1741.9394867551541", "0.0"),
            vec!["projection_matrix", "baseline"],
        ),
        (
            "shape",
            left.replace("  rows: 3\n  cols: 4", "  rows: 4\n  cols: 3"),
            right.clone(),
            vec!["projection_matrix", "3×4"],
        ),
        (
            "nan",
            left.replace("-2.6511712271421328e-01", ".nan"),
            right.clone(),
            vec!["distortion_coefficients.data[0]"],
        ),
        (
            "missing",
            left.replace("image_height: 480\n", ""),
            right.clone(),
            vec!["image_height (or height)"],
        ),
        (
            "truncated",
            left[..left.len() / 2].to_string() + "\n  data: [1, 2",
            right.clone(),
            vec!["l-truncated.yaml"],
        ),
        (
            "model",
            left.replace("plumb_bob", "equidistant"),
            right.clone(),
            vec!["distortion_model", "equidistant"],
        ),
        ("same", left.clone(), left.clone(), vec!["baseline"]),
    ];
    for (name, l, r, needles) in cases {
        let spec = format!(
            "{},{}",
            put(dir, &format!("l-{name}.yaml"), &l),
            put(dir, &format!("r-{name}.yaml"), &r)
        );
        expect_error(read_rig(&spec, &RigReadOptions::default()), &needles);
    }
    // One camera_info alone is not a rig.
    expect_error(
        read_rig(&put(dir, "alone.yaml", &left), &RigReadOptions::default()),
        &["left.yaml,right.yaml"],
    );
}

#[test]
fn bad_cloth_competition_files_are_refused_naming_the_field() {
    let good_intrinsics = r#"{"image_resolution": {"width": 2208, "height": 1242},
        "focal_lengths_in_pixels": {"fx": 1056.0, "fy": 1056.0},
        "principal_point_in_pixels": {"cx": 1104.0, "cy": 621.0}}"#;
    let pose = |x: &str, roll: &str| {
        format!(
            r#"{{"position_in_meters": {{"x": {x}, "y": 0.0, "z": 0.0}},
               "rotation_euler_xyz_in_radians": {{"roll": {roll}, "pitch": 0.0, "yaw": 0.0}}}}"#
        )
    };
    let cases: Vec<(&str, String, String, Vec<&str>)> = vec![
        (
            "fx",
            good_intrinsics.replace("\"fx\": 1056.0", "\"fx\": -3"),
            pose("0.12", "0.0"),
            vec!["fx"],
        ),
        (
            "baseline",
            good_intrinsics.to_string(),
            pose("0.0", "0.0"),
            vec!["baseline"],
        ),
        (
            "nan",
            good_intrinsics.to_string(),
            pose("0.12", "null"),
            vec!["rotation_euler_xyz_in_radians.roll"],
        ),
        (
            "missing",
            good_intrinsics.replace("\"cy\": 621.0", "\"cz\": 621.0"),
            pose("0.12", "0.0"),
            vec!["principal_point_in_pixels.cy"],
        ),
        (
            "truncated",
            good_intrinsics[..60].to_string(),
            pose("0.12", "0.0"),
            vec!["camera_intrinsics.json", "JSON"],
        ),
        (
            "shape",
            good_intrinsics.replace("}}", "}, \"radial_distortion_coefficients\": [0.1, 0.2]}"),
            pose("0.12", "0.0"),
            vec!["radial_distortion_coefficients", "3 numbers"],
        ),
    ];
    for (name, intrinsics, right_pose, needles) in cases {
        let tmp = temp_dir(&format!("rig-bad-cloth-{name}"));
        let dir = tmp.path();
        put(dir, cloth_competition::INTRINSICS_FILE, &intrinsics);
        put(
            dir,
            cloth_competition::CAMERA_POSE_FILE,
            &pose("1.0", "0.0"),
        );
        put(dir, cloth_competition::RIGHT_IN_LEFT_FILE, &right_pose);
        expect_error(read_rig_file(dir, &RigReadOptions::default()), &needles);
    }
}

#[test]
fn pairs_and_points_files() {
    use drape_io::rig_points::{pairs_to_value, points_to_value, read_pairs, read_points};
    let tmp = temp_dir("rig-points");
    let dir = tmp.path();
    let rig = StereoRig::default_cell(640, 480).unwrap();
    let p = drape_geom::Point3::new(0.05, 0.1, 1.1);
    let [l, r] = rig.project_in_images(&p);
    let pairs = vec![[l, r], [l, None]];
    let back = read_pairs(put(dir, "pairs.json", &pairs_to_value(&pairs).to_string())).unwrap();
    assert_eq!(back, pairs);
    let t = vec![rig.triangulate(&l.unwrap(), &r.unwrap()), None];
    let text = points_to_value(&t, false).to_string();
    let points = read_points(put(dir, "points.json", &text)).unwrap();
    assert!((points[0].unwrap() - p).norm() < 1e-9 && points[1].is_none());
    // Bad entries are named by index.
    let bad = r#"{"pairs": [{"left": [1, 2], "right": [3, 4]}, {"left": [1], "right": [3, 4]}]}"#;
    let e = read_pairs(put(dir, "bad.json", bad))
        .unwrap_err()
        .to_string();
    assert!(e.contains("pairs[1].left"), "{e}");
    let e = read_points(put(
        dir,
        "bad2.json",
        r#"{"points": [{"xyz": [0, "a", 1]}]}"#,
    ));
    assert!(e.unwrap_err().to_string().contains("points[0].xyz[1]"));
    let e = read_points(put(dir, "bad3.json", r#"{"pts": []}"#))
        .unwrap_err()
        .to_string();
    assert!(e.contains("points"), "{e}");
    // `null` is a point a camera does not see; a misspelt key is an error.
    let e = read_pairs(put(
        dir,
        "bad4.json",
        r#"{"pairs": [{"left": [1, 2], "rigth": [3, 4]}]}"#,
    ))
    .unwrap_err()
    .to_string();
    assert!(
        e.contains(r#"unknown key "rigth" in pairs[0] (did you mean "right"?)"#),
        "{e}"
    );
    let e = read_points(put(dir, "bad5.json", r#"{"points": [{"xzy": [0, 0, 1]}]}"#))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(r#"unknown key "xzy" in points[0] (did you mean "xyz"?)"#),
        "{e}"
    );
}

proptest! {
    #[test]
    fn euler_and_quaternion_conversions_round_trip(
        roll in -3.1..3.1f64,
        pitch in -1.5..1.5f64,
        yaw in -3.1..3.1f64,
    ) {
        let r = cloth_competition::rotation_from_euler_xyz(roll, pitch, yaw);
        let [r2, p2, y2] = cloth_competition::euler_xyz_from_rotation(&r);
        prop_assert!((r2 - roll).abs() < 1e-9 && (p2 - pitch).abs() < 1e-9 && (y2 - yaw).abs() < 1e-9);
        let q = drape_camera::xyzw_from_rotation(&r);
        let back = drape_camera::rotation_from_xyzw(q).unwrap();
        prop_assert!(back.angle_to(&r) < 1e-9);
        // Through both file forms.
        let text = pose::pose_to_value(&Pose::from_parts(Default::default(), r)).to_string();
        let text = text.replacen('{', "{\"format\": \"drape.pose/1\", ", 1);
        let parsed = pose::parse_pose("p.json", &text).unwrap();
        prop_assert!(parsed.rotation.angle_to(&r) < 1e-9);
        let text = cloth_competition::pose_to_value(&Pose::from_parts(Default::default(), r)).to_string();
        let parsed = cloth_competition::parse_pose("c.json", &text).unwrap();
        prop_assert!(parsed.rotation.angle_to(&r) < 1e-9);
    }
}

// ------------------------------------------------------- misspelt keys

#[test]
fn misspelt_drape_rig_keys_are_refused_with_the_key_meant() {
    let tmp = temp_dir("rig-typo-rig");
    let dir = tmp.path();
    let rename = |pointer: &str, from: &str, to: &str| {
        common::with_key_renamed(&good_drape_rig(), pointer, from, to).to_string()
    };
    let cases = [
        (
            rename("", "world_from_left", "world_from_lef"),
            r#"unknown key "world_from_lef" (did you mean "world_from_left"?)"#,
        ),
        (
            rename("/left", "fx", "fxx"),
            r#"unknown key "fxx" in left (did you mean "fx"?)"#,
        ),
        (
            rename("/right/distortion", "k3", "k_3"),
            r#"unknown key "k_3" in right.distortion (did you mean "k3"?)"#,
        ),
        (
            rename("/right_from_left", "position", "postion"),
            r#"unknown key "postion" in right_from_left (did you mean "position"?)"#,
        ),
    ];
    for (k, (text, needle)) in cases.iter().enumerate() {
        let name = format!("typo{k}.json");
        let e = read_drape(dir, &name, text).unwrap_err().to_string();
        assert!(e.contains(needle) && e.contains(&name), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
    // A pose in a rig given in both forms is refused.
    let mut v = good_drape_rig();
    v["world_from_left"]["matrix_4x4"] = serde_json::json!(pose::pose_to_matrix(&Pose::identity()));
    let e = read_drape(dir, "twice.json", &v.to_string())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(
            "`world_from_left` is given both as a matrix and as position + quaternion; give one"
        ),
        "{e}"
    );
}

#[test]
fn misspelt_or_doubled_pose_files_are_refused() {
    let grip = Pose::new(Vector3::new(0.1, 0.2, 1.4), Vector3::new(-0.3, 0.2, 2.5));
    let mut quaternion = pose::pose_to_value(&grip);
    quaternion["format"] = serde_json::json!(pose::POSE_FORMAT);
    let mut typo = quaternion.clone();
    let object = typo.as_object_mut().unwrap();
    let q = object.remove("orientation_xyzw").unwrap();
    object.insert("orientation_xyz".into(), q);
    let e = pose::parse_pose("grip.json", &typo.to_string())
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        r#"grip.json: unknown key "orientation_xyz" (did you mean "orientation_xyzw"?)"#
    );
    let mut both = quaternion.clone();
    both["matrix_4x4"] = serde_json::json!(pose::pose_to_matrix(&grip));
    let e = pose::parse_pose("grip.json", &both.to_string())
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "grip.json: the pose is given both as a matrix and as position + quaternion; give one"
    );
    // Each form alone still reads.
    let matrix =
        serde_json::json!({"format": pose::POSE_FORMAT, "matrix_4x4": pose::pose_to_matrix(&grip)});
    for text in [quaternion.to_string(), matrix.to_string()] {
        let back = pose::parse_pose("grip.json", &text).unwrap();
        assert!((back.to_homogeneous() - grip.to_homogeneous()).amax() < 1e-12);
    }
}

#[test]
fn the_committed_scene_files_still_read() {
    let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/scene_pullover_node10");
    read_rig_file(scene.join("rig.json"), &RigReadOptions::default()).unwrap();
    pose::read_pose(scene.join("grip.json")).unwrap();
    drape_io::garment::read_garment(scene.join("garment.json")).unwrap();
}
