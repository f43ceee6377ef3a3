//! Every file reader on mutated and random input: an error or a valid
//! value, never a panic. Each starts from a valid document (the committed
//! scene's files, or what a writer writes) and either changes its text
//! (cut, a run of bytes replaced, bytes inserted) or one of its JSON values
//! (any value replaced by an extreme number, a string, null, a list or an
//! object), or is random text. A bounded number of cases per reader keeps
//! the suite to seconds.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use drape_camera::StereoRig;
use drape_io::rig::{RigReadOptions, read_rig, read_rig_file};
use proptest::prelude::*;
use serde_json::{Value, json};
use tempfile::TempDir;

mod common;

use common::temp_dir;

const CASES: u32 = 128;

fn scene_file(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/scene_pullover_node10")
        .join(name);
    std::fs::read_to_string(path).unwrap()
}

/// Writes `text` to the file `name` of `dir`, a case's own scratch folder
/// (tests run in parallel).
fn file(dir: &TempDir, name: &str, text: &str) -> PathBuf {
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn rig() -> StereoRig {
    read_rig_file(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/data/scene_pullover_node10/rig.json"),
        &RigReadOptions::default(),
    )
    .unwrap()
    .rig
}

/// A change to a document's text.
#[derive(Debug, Clone)]
enum TextEdit {
    Cut(usize),
    Replace(usize, Vec<u8>),
    Insert(usize, Vec<u8>),
}

fn text_edit() -> impl Strategy<Value = TextEdit> {
    let bytes = proptest::collection::vec(any::<u8>(), 1..8);
    prop_oneof![
        any::<usize>().prop_map(TextEdit::Cut),
        (any::<usize>(), bytes.clone()).prop_map(|(at, b)| TextEdit::Replace(at, b)),
        (any::<usize>(), bytes).prop_map(|(at, b)| TextEdit::Insert(at, b)),
    ]
}

fn apply_text(text: &str, edit: &TextEdit) -> String {
    let mut bytes = text.as_bytes().to_vec();
    let at = |i: usize| i % (bytes.len() + 1);
    match edit {
        TextEdit::Cut(i) => bytes.truncate(at(*i)),
        TextEdit::Replace(i, b) => {
            let start = at(*i);
            let end = (start + b.len()).min(bytes.len());
            bytes.splice(start..end, b.iter().copied());
        }
        TextEdit::Insert(i, b) => {
            let start = at(*i);
            bytes.splice(start..start, b.iter().copied());
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

/// A value to put in a document's place.
fn wild_value() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(json!(0)),
        Just(json!(-1)),
        Just(json!(1e308)),
        Just(json!(-1e308)),
        Just(json!(1e-308)),
        Just(json!(u64::MAX)),
        Just(json!(null)),
        Just(json!("")),
        Just(json!("node:99")),
        Just(json!([])),
        Just(json!([1e308, 1e308, 1e308])),
        Just(json!({})),
        any::<f64>()
            .prop_filter("finite", |f| f.is_finite())
            .prop_map(|f| json!(f)),
        "[a-z_:0-9]{0,12}".prop_map(|s| json!(s)),
    ]
}

/// Replaces the `k`-th value of `doc` (in a walk of every value, depth
/// first) by `with`.
fn replace_nth(doc: &mut Value, k: &mut usize, with: &Value) -> bool {
    if *k == 0 {
        *doc = with.clone();
        return true;
    }
    *k -= 1;
    let children: Vec<&mut Value> = match doc {
        Value::Array(items) => items.iter_mut().collect(),
        Value::Object(map) => map.values_mut().collect(),
        _ => Vec::new(),
    };
    children
        .into_iter()
        .any(|child| replace_nth(child, k, with))
}

fn count(doc: &Value) -> usize {
    1 + match doc {
        Value::Array(items) => items.iter().map(count).sum(),
        Value::Object(map) => map.values().map(count).sum(),
        _ => 0,
    }
}

/// `text` (JSON) with its `k`-th value, modulo the number of values,
/// replaced.
fn apply_value(text: &str, k: usize, with: &Value) -> String {
    let mut doc: Value = serde_json::from_str(text).unwrap();
    let mut k = k % count(&doc);
    replace_nth(&mut doc, &mut k, with);
    doc.to_string()
}

/// A mutated document: text edits, a value replaced, or random text.
#[derive(Debug, Clone)]
enum Mutation {
    Text(TextEdit),
    Value(usize, Value),
    Random(String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        text_edit().prop_map(Mutation::Text),
        (any::<usize>(), wild_value()).prop_map(|(k, v)| Mutation::Value(k, v)),
        "\\PC{0,64}".prop_map(Mutation::Random),
    ]
}

fn mutate(text: &str, m: &Mutation, json: bool) -> String {
    match m {
        Mutation::Text(edit) => apply_text(text, edit),
        Mutation::Value(k, with) if json => apply_value(text, *k, with),
        Mutation::Value(k, _) => apply_text(text, &TextEdit::Cut(*k)),
        Mutation::Random(s) => s.clone(),
    }
}

fn prediction_text() -> &'static str {
    static TEXT: OnceLock<String> = OnceLock::new();
    TEXT.get_or_init(|| {
        let spec = drape_garment::GarmentSpec::with_defaults(drape_garment::Style::Towel);
        let set = drape_predict::predict(&spec, drape_predict::Holds::Nodes, false).unwrap();
        drape_io::prediction::prediction_to_value(&set).to_string()
    })
}

const ESTIMATE: &str = r#"{"format": "drape.estimate/1", "procedure": "extended",
 "decision": {"state": 1, "held": "node:1", "confidence": 0.5, "reason": "agree"},
 "views": {"left": {"candidates": [{"r": 1.5}]}, "right": {"candidates": []}},
 "timing_s": {"synthesis": 0.1}, "warnings": ["a"], "inputs": {}}"#;

const PAIRS: &str = r#"{"format": "drape.pairs/1", "pairs": [
 {"left": [320.0, 240.0], "right": [300.0, 240.0]}, {"left": null, "right": [1.0, 2.0]}]}"#;

const POINTS: &str = r#"{"format": "drape.points/1", "frame": "world", "world_is_left_camera": false,
 "points": [{"xyz": [0.0, 0.0, 1.5], "reprojection_error_px": [0.1, 0.2]}, {"xyz": null}]}"#;

proptest! {
    #![proptest_config(ProptestConfig { cases: CASES, ..ProptestConfig::default() })]

    #[test]
    fn garment_files(m in mutation()) {
        let dir = temp_dir("fuzz-garment-files");
        let path = file(&dir, "garment.json", &mutate(&scene_file("garment.json"), &m, true));
        if let Ok(spec) = drape_io::garment::read_garment(&path) {
            // A garment read is one that builds.
            prop_assert!(drape_garment::GarmentModel::build(&spec).is_ok());
        }
    }

    #[test]
    fn grip_files(m in mutation()) {
        let dir = temp_dir("fuzz-grip-files");
        let path = file(&dir, "grip.json", &mutate(&scene_file("grip.json"), &m, true));
        if let Ok(pose) = drape_io::pose::read_pose(&path) {
            prop_assert!(pose.translation.vector.iter().all(|v| v.is_finite()));
        }
    }

    #[test]
    fn rig_files(m in mutation()) {
        let dir = temp_dir("fuzz-rig-files");
        let path = file(&dir, "rig.json", &mutate(&scene_file("rig.json"), &m, true));
        if let Ok(loaded) = read_rig_file(&path, &RigReadOptions::default()) {
            prop_assert!(loaded.rig.check_plausible().is_ok());
        }
    }

    #[test]
    fn opencv_rig_files(m in mutation()) {
        let dir = temp_dir("fuzz-opencv-rig-files");
        let yaml = drape_io::opencv::opencv_yaml(&rig(), 1.0);
        let path = file(&dir, "stereo.yml", &mutate(&yaml, &m, false));
        let options = RigReadOptions { image_size: Some((640, 480)), ..RigReadOptions::default() };
        let _ = read_rig_file(&path, &options);
    }

    #[test]
    fn ros_camera_info_pairs(m in mutation(), right in any::<bool>()) {
        let dir = temp_dir("fuzz-ros-camera-info-pairs");
        let [left_yaml, right_yaml] = drape_io::ros::camera_info_yaml(&rig()).unwrap();
        let (l, r) = match right {
            true => (left_yaml, mutate(&right_yaml, &m, false)),
            false => (mutate(&left_yaml, &m, false), right_yaml),
        };
        let [l, r] = [("left.yaml", &l), ("right.yaml", &r)].map(|(name, text)| file(&dir, name, text));
        let spec = format!("{},{}", l.display(), r.display());
        let _ = read_rig(&spec, &RigReadOptions::default());
    }

    #[test]
    fn pairs_and_points_files(m in mutation()) {
        let dir = temp_dir("fuzz-pairs-and-points-files");
        let pairs = file(&dir, "pairs.json", &mutate(PAIRS, &m, true));
        if let Ok(pairs) = drape_io::rig_points::read_pairs(&pairs) {
            let _ = drape_io::rig_points::check_pairs_in_images("pairs.json", &pairs, &rig());
        }
        let points = file(&dir, "points.json", &mutate(POINTS, &m, true));
        let _ = drape_io::rig_points::read_points(&points);
    }

    #[test]
    fn prediction_files(m in mutation()) {
        let dir = temp_dir("fuzz-prediction-files");
        let path = file(&dir, "prediction.json", &mutate(prediction_text(), &m, true));
        if let Ok(set) = drape_io::prediction::read_prediction(&path) {
            // A set read is one an estimator can be made of, or refused.
            if let Ok(model) = drape_garment::GarmentModel::build(&set.garment) {
                let _ = drape_estimate::Estimator::new(set, model, Default::default());
            }
        }
    }

    #[test]
    fn estimate_files(m in mutation()) {
        let dir = temp_dir("fuzz-estimate-files");
        let path = file(&dir, "estimate.json", &mutate(ESTIMATE, &m, true));
        let _ = drape_io::estimate::read_estimate(&path);
    }
}

#[test]
fn the_unmutated_documents_are_read() {
    let dir = temp_dir("fuzz-unmutated");
    let read = |name: &str, text: &str| file(&dir, name, text);
    assert!(drape_io::garment::read_garment(read("g.json", &scene_file("garment.json"))).is_ok());
    assert!(drape_io::pose::read_pose(read("p.json", &scene_file("grip.json"))).is_ok());
    assert!(drape_io::prediction::read_prediction(read("s.json", prediction_text())).is_ok());
    assert!(drape_io::estimate::read_estimate(read("e.json", ESTIMATE)).is_ok());
    assert!(drape_io::rig_points::read_pairs(read("pairs.json", PAIRS)).is_ok());
    assert!(drape_io::rig_points::read_points(read("points.json", POINTS)).is_ok());
    let options = RigReadOptions {
        image_size: Some((640, 480)),
        ..RigReadOptions::default()
    };
    let yaml = drape_io::opencv::opencv_yaml(&rig(), 1.0);
    assert!(read_rig_file(read("stereo.yml", &yaml), &options).is_ok());
}
