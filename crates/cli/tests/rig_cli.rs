//! `drape rig ...` run as a user would, on OpenCV's calibration of its
//! sample stereo chessboard (`tests/data/opencv_stereo_chessboard`).

use std::path::Path;

use serde_json::{Value, json};

mod common;

use common::{drape_exit as drape, read_json, temp_dir};

const REFERENCE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tests/data/opencv_stereo_chessboard/reference_opencv.json"
);

fn reference() -> Value {
    read_json(Path::new(REFERENCE))
}

fn flat(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(flat).collect(),
        other => vec![other.as_f64().unwrap()],
    }
}

/// OpenCV's calibration as the single-file FileStorage YAML users have
/// (no imageSize, as `stereo_calib.cpp` writes it).
fn write_opencv_yaml(dir: &Path) -> String {
    let r = reference();
    let matrix = |name: &str, rows: usize, cols: usize| {
        let data: Vec<String> = flat(&r[name]).iter().map(|x| format!("{x:e}")).collect();
        format!(
            "{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n   data: [ {} ]\n",
            data.join(", ")
        )
    };
    let text = format!(
        "%YAML:1.0\n---\n{}{}{}{}{}{}",
        matrix("K1", 3, 3),
        matrix("D1", 1, 5),
        matrix("K2", 3, 3),
        matrix("D2", 1, 5),
        matrix("R", 3, 3),
        matrix("T", 3, 1)
    );
    let path = dir.join("stereo.yml");
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn check_reports_the_rig_and_flags_the_unit() {
    let tmp = temp_dir("rig-check");
    let dir = tmp.path();
    let yml = write_opencv_yaml(dir);
    // No image size in the file and none given: refused, naming the key.
    let (code, _, err) = drape(&["rig", "check", &yml]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("imageSize") && err.lines().count() == 1,
        "{err}"
    );

    let (code, out, err) = drape(&["rig", "check", &yml, "--image-size", "640x480"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.contains("baseline 3.3449 m") && out.contains("not rectified"),
        "{out}"
    );
    assert!(out.contains("fx 536.07"), "{out}");
    // T is in chessboard squares; 3.3 "metres" is flagged.
    assert!(
        out.contains("warning") && out.contains("millimetres"),
        "{out}"
    );

    // Taking the image size from an image of the pair, with squares of 25 mm.
    let image = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/data/opencv_stereo_chessboard/left01.jpg"
    );
    let report = dir.join("check.json");
    let (code, out, err) = drape(&[
        "rig",
        "check",
        &yml,
        "--image",
        image,
        "--t-unit",
        "0.025",
        "--json",
        report.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.contains("baseline 0.0836 m") && !out.contains("millimetres"),
        "{out}"
    );
    let report = read_json(&report);
    assert_eq!(report["rectified"], json!(false));
}

#[test]
fn convert_triangulate_and_project_on_real_corners() {
    let tmp = temp_dir("rig-pipeline");
    let dir = tmp.path();
    let yml = write_opencv_yaml(dir);
    let rig_json = dir.join("rig.json");
    let (code, out, err) = drape(&[
        "rig",
        "convert",
        &yml,
        "--image-size",
        "640x480",
        "--out",
        rig_json.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("converted"), "{out}");
    let rig = read_json(&rig_json);
    assert_eq!(rig["format"], json!("drape.rig/1"));
    // A folder holding a rig.json, as a `drape scene` folder does, is that rig.
    let (code, out, err) = drape(&["rig", "check", dir.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("drape.rig/1 rig"), "{out}");

    // `drape rig COMMAND --rig rig.json INPUT_OPTION input --out output`.
    let on_rig = |command, input_option, input: &Path, output: &Path| {
        drape(&[
            "rig",
            command,
            "--rig",
            rig_json.to_str().unwrap(),
            input_option,
            input.to_str().unwrap(),
            "--out",
            output.to_str().unwrap(),
        ])
    };

    // The corners of the first view as pixel pairs.
    let r = reference();
    let view = &r["views"][0];
    let left = flat(&view["corners_left_px"]);
    let right = flat(&view["corners_right_px"]);
    let pairs: Vec<Value> =
        (0..54).map(|i| json!({"left": [left[2 * i], left[2 * i + 1]], "right": [right[2 * i], right[2 * i + 1]]})).collect();
    let pairs_path = dir.join("pairs.json");
    std::fs::write(&pairs_path, json!({"pairs": pairs}).to_string()).unwrap();
    let points_path = dir.join("points.json");
    let (code, out, err) = on_rig("triangulate", "--pairs", &pairs_path, &points_path);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("triangulated 54 of 54"), "{out}");
    let points = read_json(&points_path);
    assert_eq!(points["format"], json!("drape.points/1"));
    assert_eq!(points["frame"], json!("world"));
    assert_eq!(points["world_is_left_camera"], json!(true));
    let xyz: Vec<[f64; 3]> = points["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let v = flat(&p["xyz"]);
            [v[0], v[1], v[2]]
        })
        .collect();
    // Neighbouring corners one square apart.
    let d = |a: [f64; 3], b: [f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let spacing: Vec<f64> = (0..54)
        .filter(|i| i % 9 != 8)
        .map(|i| d(xyz[i], xyz[i + 1]))
        .collect();
    let mean = spacing.iter().sum::<f64>() / spacing.len() as f64;
    assert!((mean - 1.0).abs() < 0.01, "mean spacing {mean}");

    // And back: projecting the points lands within the reprojection error.
    let back_path = dir.join("back.json");
    let (code, out, err) = on_rig("project", "--points", &points_path, &back_path);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("54 seen by both"), "{out}");
    let back = read_json(&back_path);
    for (i, pair) in back["pairs"].as_array().unwrap().iter().enumerate() {
        let l = flat(&pair["left"]);
        let e = flat(&points["points"][i]["reprojection_error_px"]);
        let off = ((l[0] - left[2 * i]).powi(2) + (l[1] - left[2 * i + 1]).powi(2)).sqrt();
        assert!((off - e[0]).abs() < 1e-6, "{off} vs {}", e[0]);
    }
}

#[test]
fn points_nobody_sees_project_to_null() {
    let tmp = temp_dir("rig-null");
    let dir = tmp.path();
    let yml = write_opencv_yaml(dir);
    let points = dir.join("p.json");
    std::fs::write(
        &points,
        r#"{"points": [{"xyz": [0, 0, -5]}, {"xyz": [0, 0, 30]}]}"#,
    )
    .unwrap();
    let out_path = dir.join("pairs.json");
    let (code, _, err) = drape(&[
        "rig",
        "project",
        "--rig",
        &yml,
        "--image-size",
        "640x480",
        "--points",
        points.to_str().unwrap(),
        "--out",
        out_path.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let pairs = read_json(&out_path);
    assert_eq!(pairs["pairs"][0]["left"], Value::Null);
    assert_eq!(pairs["pairs"][0]["right"], Value::Null);
    assert!(pairs["pairs"][1]["left"].is_array());
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let tmp = temp_dir("rig-bad");
    let dir = tmp.path();
    let yml = write_opencv_yaml(dir);
    let broken = dir.join("broken.yml");
    std::fs::write(
        &broken,
        std::fs::read_to_string(&yml)
            .unwrap()
            .replacen("rows: 3", "rows: 2", 1),
    )
    .unwrap();
    for args in [
        vec![
            "rig",
            "check",
            broken.to_str().unwrap(),
            "--image-size",
            "640x480",
        ],
        vec!["rig", "check", &yml, "--image-size", "640by480"],
        vec![
            "rig",
            "check",
            &yml,
            "--image-size",
            "640x480",
            "--t-unit",
            "inch",
        ],
        vec!["rig", "check", "/nonexistent/rig.json"],
        vec![
            "rig",
            "triangulate",
            "--rig",
            &yml,
            "--image-size",
            "640x480",
            "--pairs",
            broken.to_str().unwrap(),
        ],
    ] {
        let (code, out, err) = drape(&args);
        assert_eq!(code, Some(2), "{args:?}: {out}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    }
    let (_, _, err) = drape(&[
        "rig",
        "check",
        broken.to_str().unwrap(),
        "--image-size",
        "640x480",
    ]);
    assert!(err.contains("K1"), "{err}");
}
