//! `drape estimate` run as a user runs it: on a synthetic scene with a known
//! answer, and on bad input (one line on stderr, exit code 2).
//!
//! The scene is made without the world: a predicted state of the default
//! pullover is placed at the first gripper's pose, rasterised through each
//! camera of the default cell rig and painted in one colour on a different
//! background. The estimate must then find that state.

use std::path::Path;
use std::process::{Command, Output};
use std::sync::OnceLock;

use drape_camera::StereoRig;
use drape_estimate::overlay::synthetic_observation;
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Style};
use drape_geom::{Pose, Rotation, Vector3};
use drape_predict::{Holds, Mirror, PredictionSet, predict};
use image::Rgb;
use tempfile::TempDir;

mod common;

use common::temp_dir;

const GARMENT: Rgb<u8> = Rgb([200, 60, 50]);
const BACKGROUND: Rgb<u8> = Rgb([90, 110, 95]);

fn drape() -> Command {
    Command::new(env!("CARGO_BIN_EXE_drape"))
}

/// The default pullover, its model, and its prediction set (nodes and
/// midpoints), made once.
struct Shared {
    spec: GarmentSpec,
    model: GarmentModel,
    set: PredictionSet,
}

fn shared() -> &'static Shared {
    static SHARED: OnceLock<Shared> = OnceLock::new();
    SHARED.get_or_init(|| {
        let spec = GarmentSpec::with_defaults(Style::Pullover);
        let model = GarmentModel::build(&spec).unwrap();
        let set = predict(&spec, Holds::NodesAndMidpoints, true).unwrap();
        Shared { spec, model, set }
    })
}

/// The first gripper 1.4 m above the floor on the cell's vertical, its
/// approach (+Z) pointing down and the cloth normal (+Y) along the cameras'
/// viewing direction (+Y of the world).
fn world_from_grip() -> Pose {
    // Half a turn about the world's Y: X → −X, Z → −Z.
    let rotation = Rotation::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI);
    Pose::from_parts(Vector3::new(0.0, 0.0, 1.4).into(), rotation)
}

/// Writes a scene folder (left.png right.png rig.json grip.json
/// garment.json) of state `held` seen by the default cell rig.
fn write_scene(dir: &Path, held: HoldSpec, width: u32, height: u32) -> usize {
    write_look(dir, held, width, height, world_from_grip());
    drape_io::garment::write_garment(dir.join("garment.json"), &shared().spec).unwrap();
    shared()
        .set
        .states
        .iter()
        .position(|st| st.held == held)
        .expect("the hold is in the set")
}

/// Writes the images, rig and grip of state `held` held at `grip` into `dir`.
fn write_look(dir: &Path, held: HoldSpec, width: u32, height: u32, grip: Pose) {
    std::fs::create_dir_all(dir).unwrap();
    let s = shared();
    let index = s
        .set
        .states
        .iter()
        .position(|st| st.held == held)
        .expect("the hold is in the set");
    let rig = StereoRig::default_cell(width, height).unwrap();
    let observation = synthetic_observation(
        &rig,
        &s.set,
        &s.model,
        grip,
        index,
        Mirror::AsSimulated,
        GARMENT,
        BACKGROUND,
    )
    .unwrap();
    for (image, name) in observation.images().iter().zip(["left.png", "right.png"]) {
        drape_io::image::write_png(dir.join(name), image).unwrap();
    }
    drape_io::rig::write_rig(dir.join("rig.json"), &rig, true).unwrap();
    drape_io::pose::write_pose(dir.join("grip.json"), &grip).unwrap();
}

fn run(args: &[&str], cache: &Path) -> Output {
    drape()
        .args(args)
        .env("DRAPE_CACHE", cache)
        .output()
        .unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn finds_the_rendered_state_and_caches_the_prediction_set() {
    let tmp = temp_dir("estimate-e2e");
    let dir = tmp.path();
    let scene = dir.join("scene");
    std::fs::create_dir_all(&scene).unwrap();
    write_scene(&scene, HoldSpec::Node(drape_geom::NodeId(10)), 640, 480);
    let cache = dir.join("cache");
    let scene_arg = scene.display().to_string();

    let first = run(&["estimate", "--scene", &scene_arg], &cache);
    assert!(first.status.success(), "{}", stderr(&first));
    assert!(stdout(&first).contains("cached in"), "{}", stdout(&first));
    let out = scene.join("estimate");
    let estimate = drape_io::estimate::read_estimate(out.join("estimate.json")).unwrap();
    // Right: within half an edge of the hold painted (a neighbouring
    // midpoint's shapes may outweigh the painted shape's share).
    let decided: HoldSpec = estimate["decision"]["held"]
        .as_str()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        decided.within_half_edge(&HoldSpec::Node(drape_geom::NodeId(10))),
        "{estimate:#}"
    );
    for view in ["left", "right"] {
        // The painted shape itself matches all but perfectly.
        let candidates = estimate["views"][view]["candidates"].as_array().unwrap();
        let painted = (candidates.iter())
            .filter(|c| c["held"] == "node:10")
            .filter_map(|c| c["r"].as_f64())
            .fold(0.0, f64::max);
        assert!(painted > 1.9, "{view}: node:10 at R {painted}");
        for figure in ["overlay", "candidates"] {
            let png = out.join(format!("{figure}_{view}.png"));
            let image = image::open(&png).unwrap();
            assert!(image.width() > 0, "{}", png.display());
        }
    }

    // The second run reads the cache.
    let second = run(
        &["estimate", "--scene", &scene_arg, "--procedure", "paper"],
        &cache,
    );
    assert!(second.status.success(), "{}", stderr(&second));
    assert!(
        stdout(&second).contains("cached prediction set"),
        "{}",
        stdout(&second)
    );
}

/// A fresh scene of node 1 at 640×480, for the bad-input tests, in a
/// scratch folder of its own.
fn scene(name: &str) -> TempDir {
    let dir = temp_dir(&format!("estimate-{name}"));
    write_scene(dir.path(), HoldSpec::Node(drape_geom::NodeId(1)), 640, 480);
    dir
}

/// Runs `drape estimate` on `scene` with `extra` arguments and the shared
/// prediction set, written to a prediction file outside the scene.
fn estimate_in(scene: &Path, extra: &[&str]) -> Output {
    let scene_arg = scene.display().to_string();
    let prediction_dir = temp_dir("estimate-prediction");
    let prediction_file = prediction_dir.path().join("prediction.json");
    drape_io::prediction::write_prediction(&prediction_file, &shared().set).unwrap();
    let prediction = prediction_file.display().to_string();
    let mut args = vec![
        "estimate",
        "--scene",
        &scene_arg,
        "--prediction",
        &prediction,
    ];
    args.extend_from_slice(extra);
    run(&args, &scene.join("cache"))
}

/// Exit code 2, nothing on stdout, one line on stderr containing `needle`.
fn assert_refused(out: &Output, needle: &str) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert!(stdout(out).is_empty(), "stdout: {}", stdout(out));
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(needle), "{needle:?} not in: {err}");
}

#[test]
fn a_scene_folders_further_look_is_read_unless_a_single_look_is_asked() {
    let tmp = scene("turned");
    let dir = tmp.path();
    // The garment turned 45° clockwise by the first gripper.
    let turn = Rotation::from_axis_angle(&Vector3::z_axis(), -std::f64::consts::FRAC_PI_4);
    let grip = world_from_grip();
    let turned = Pose::from_parts(grip.translation, turn * grip.rotation);
    write_look(
        &dir.join("look_2"),
        HoldSpec::Node(drape_geom::NodeId(1)),
        640,
        480,
        turned,
    );
    let read = |out: &Output| {
        assert!(out.status.success(), "{}", stderr(out));
        drape_io::estimate::read_estimate(dir.join("estimate/estimate.json")).unwrap()
    };
    let out = estimate_in(dir, &[]);
    let both = read(&out);
    assert!(stdout(&out).contains(", 2 looks"), "{}", stdout(&out));
    // Node 1, or a hold within half an edge of it.
    assert_eq!(both["decision"]["state"], 1, "{}", stdout(&out));
    let further = &both["further_looks"][0];
    for view in ["left", "right"] {
        // The turned look's own shape fits it as the first look's fits the first.
        let candidates = further[view]["candidates"].as_array().unwrap();
        let truth = candidates
            .iter()
            .find(|c| c["held"] == "node:1" && c["mirrored"] == false)
            .unwrap();
        assert!(truth["r"].as_f64().unwrap() > 1.9, "{view}: {truth:#}");
    }
    assert!(
        both["inputs"]["further_looks"][0]
            .as_str()
            .unwrap()
            .ends_with("look_2")
    );
    for figure in ["look2_overlay_left.png", "look2_candidates_right.png"] {
        assert!(dir.join("estimate").join(figure).is_file(), "{figure}");
    }
    let out = estimate_in(dir, &["--single-look"]);
    let one = read(&out);
    assert_eq!(one["further_looks"], serde_json::json!([]));
    assert!(!stdout(&out).contains(" looks,"), "{}", stdout(&out));
    // Seeing the same shape twice makes the decision surer.
    let confidence = |e: &serde_json::Value| e["decision"]["confidence"].as_f64().unwrap();
    assert!(
        confidence(&both) > confidence(&one),
        "{} against {}",
        confidence(&both),
        confidence(&one)
    );
}

#[test]
fn a_missing_or_corrupt_further_look_is_refused() {
    let tmp = scene("bad-look");
    let dir = tmp.path();
    let missing = dir.join("nowhere").display().to_string();
    assert_refused(&estimate_in(dir, &["--look", &missing]), "look 2 (");
    let look = dir.join("look_2");
    write_look(
        &look,
        HoldSpec::Node(drape_geom::NodeId(1)),
        640,
        480,
        world_from_grip(),
    );
    std::fs::write(look.join("left.png"), b"not a png").unwrap();
    assert_refused(&estimate_in(dir, &[]), "look 2 (");
    // A look whose images are of another size than its rig.
    write_look(
        &look,
        HoldSpec::Node(drape_geom::NodeId(1)),
        320,
        240,
        world_from_grip(),
    );
    drape_io::rig::write_rig(
        look.join("rig.json"),
        &StereoRig::default_cell(640, 480).unwrap(),
        true,
    )
    .unwrap();
    assert_refused(
        &estimate_in(dir, &[]),
        "look_2): the left image is 320x240 but the rig's left camera is 640x480",
    );
    // The error names the look's folder, and one look with more is refused.
    assert_refused(&estimate_in(dir, &[]), "look_2)");
    let look = look.display().to_string();
    assert_refused(
        &estimate_in(dir, &["--look", &look, "--single-look"]),
        "cannot be used with",
    );
}

#[test]
fn the_shared_scene_is_estimated_with_an_explicit_prediction_file() {
    let tmp = scene("explicit");
    let dir = tmp.path();
    let out = estimate_in(
        dir,
        &["--out", &dir.join("elsewhere").display().to_string()],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stdout(&out).contains("node:1,"), "{}", stdout(&out));
    assert!(dir.join("elsewhere").join("estimate.json").is_file());
    assert!(
        !dir.join("cache").exists(),
        "an explicit prediction file bypasses the cache"
    );
}

#[test]
fn missing_inputs_are_refused() {
    let none = temp_dir("estimate-none");
    let out = run(&["estimate", "--left", "l.png"], none.path());
    assert_refused(&out, "give --scene DIR");
    let tmp = scene("missing");
    let dir = tmp.path();
    std::fs::remove_file(dir.join("right.png")).unwrap();
    assert_refused(&estimate_in(dir, &[]), "right.png");
}

#[test]
fn corrupt_images_and_masks_are_refused() {
    let tmp = scene("corrupt");
    let dir = tmp.path();
    std::fs::write(dir.join("left.png"), b"\x89PNG\r\n\x1a\nnot really").unwrap();
    assert_refused(
        &estimate_in(dir, &[]),
        "left.png: not a readable PNG or JPEG image",
    );
    let tmp = scene("corrupt-mask");
    let dir = tmp.path();
    let mask = dir.join("mask.png");
    std::fs::write(&mask, b"GIF89a").unwrap();
    let out = estimate_in(dir, &["--mask-left", &mask.display().to_string()]);
    assert_refused(&out, "mask.png");
}

#[test]
fn images_of_another_size_than_the_rig_are_refused() {
    let tmp = scene("size");
    let dir = tmp.path();
    let rig = StereoRig::default_cell(1280, 960).unwrap();
    drape_io::rig::write_rig(dir.join("rig.json"), &rig, true).unwrap();
    assert_refused(
        &estimate_in(dir, &[]),
        "the left image is 640x480 but the rig's left camera is 1280x960",
    );
    // A mask of another size than its image.
    let tmp = scene("mask-size");
    let dir = tmp.path();
    let mask = dir.join("mask.png");
    drape_io::image::write_png(&mask, &image::RgbImage::new(32, 24)).unwrap();
    let out = estimate_in(dir, &["--mask-right", &mask.display().to_string()]);
    assert_refused(
        &out,
        "the right mask is 32x24 but the rig's right camera is 640x480",
    );
}

#[test]
fn a_grip_outside_both_images_is_refused() {
    let tmp = scene("grip");
    let dir = tmp.path();
    let far = Pose::from_parts(
        Vector3::new(4.0, 0.0, 1.4).into(),
        world_from_grip().rotation,
    );
    drape_io::pose::write_pose(dir.join("grip.json"), &far).unwrap();
    assert_refused(&estimate_in(dir, &[]), "outside both images");
}

#[test]
fn a_garment_of_another_style_than_the_prediction_file_is_refused() {
    let tmp = scene("style");
    let dir = tmp.path();
    let towel = GarmentSpec::with_defaults(Style::Towel);
    drape_io::garment::write_garment(dir.join("garment.json"), &towel).unwrap();
    assert_refused(
        &estimate_in(dir, &[]),
        "the prediction set is for a pullover, but the garment is a towel",
    );
}

/// `estimate.json` of a run of `drape estimate` that succeeded.
fn estimate_json(dir: &Path, out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", stderr(out));
    let text = std::fs::read_to_string(dir.join("estimate.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn depth_maps_are_read_from_the_scene_or_the_options_recorded_and_change_nothing() {
    let tmp = scene("depth");
    let dir = tmp.path();
    let out_of = |name: &str| dir.join(name).display().to_string();
    // Without depth: every stage as before, and the inputs say so.
    let plain = estimate_json(
        &dir.join("plain"),
        &estimate_in(dir, &["--out", &out_of("plain")]),
    );
    assert_eq!(
        plain["inputs"]["depth"],
        serde_json::json!({"left": false, "right": false})
    );
    // A right depth map in the scene folder (a plane at 2 m, in millimetres)
    // and a left one given as a float TIFF.
    let plane = drape_robot::DepthImage::from_pixel(640, 480, image::Luma([2.0]));
    drape_io::depth::write_depth_png(dir.join("depth_right.png"), &plane).unwrap();
    drape_io::depth::write_depth_tiff(dir.join("left_depth.tiff"), &plane).unwrap();
    let with = estimate_json(
        &dir.join("with"),
        &estimate_in(
            dir,
            &[
                "--out",
                &out_of("with"),
                "--depth-left",
                &out_of("left_depth.tiff"),
            ],
        ),
    );
    let inputs = &with["inputs"];
    assert_eq!(
        inputs["depth"],
        serde_json::json!({"left": true, "right": true})
    );
    assert_eq!(inputs["depth_left"], out_of("left_depth.tiff"));
    assert_eq!(inputs["depth_right"], out_of("depth_right.png"));
    // No stage reads depth yet: the same decision and candidates.
    for key in ["decision", "views"] {
        assert_eq!(with[key], plain[key], "{key}");
    }
    // A depth map of the other camera's size is refused in one line.
    let small = drape_robot::DepthImage::from_pixel(320, 240, image::Luma([2.0]));
    drape_io::depth::write_depth_png(dir.join("small.png"), &small).unwrap();
    let out = estimate_in(dir, &["--depth-left", &out_of("small.png")]);
    assert_refused(&out, "320×240");
}
