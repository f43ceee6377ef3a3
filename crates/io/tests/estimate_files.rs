//! Images and masks, estimate files and the prediction cache: round trips,
//! and bad files refused with the file named.

use std::path::{Path, PathBuf};

use drape_estimate::{
    Adjustment, Candidate, Chosen, Consistency, Decision, Dropped, NextPoint, NextTarget,
    PointKind, Procedure, StateEstimate, Timings, ViewEstimate,
};
use drape_garment::{GarmentSpec, HoldSpec, NodeId, Sizes, Style};
use drape_geom::Point2;
use drape_io::estimate::{read_estimate, write_estimate};
use drape_io::file_error::FileError;
use drape_io::image::{ImageFileError, read_mask, read_rgb_image, write_png};
use drape_io::prediction_cache::{
    PredictionCacheError, PredictionSource, cache_dir_from_env, cache_path, canonical_garment_json,
    garment_key, load_prediction,
};
use drape_physics::cloth::{ClothShape, ClothShapes, SettleReport};
use drape_predict::cloth_model::{CLOTH_MODEL_VARIANTS, ClothSimulation};
use drape_predict::{Mirror, PredictionModel, PredictionSet, Predictor, no_cloth_simulation};
use image::{Rgb, RgbImage};
use serde_json::json;

mod common;

use common::temp_dir;

#[test]
fn a_look_saved_as_jpeg_reads_where_there_is_no_png_and_a_png_wins_beside_one() {
    let scene =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/scene_pullover_node10");
    let tmp = temp_dir("jpeg-look");
    let dir = tmp.path();
    for name in ["rig.json", "grip.json"] {
        std::fs::copy(scene.join(name), dir.join(name)).unwrap();
    }
    let pngs =
        ["left", "right"].map(|side| read_rgb_image(scene.join(format!("{side}.png"))).unwrap());
    // A second, plainly different pair, as JPEG.
    for side in ["left", "right"] {
        let grey = RgbImage::from_pixel(pngs[0].width(), pngs[0].height(), Rgb([90, 90, 90]));
        grey.save(dir.join(format!("{side}.jpg"))).unwrap();
    }
    let look = drape_io::look::read_look(dir).unwrap();
    assert!(
        look.images()
            .iter()
            .all(|i| i.get_pixel(5, 5).0.iter().all(|&c| c.abs_diff(90) <= 2))
    );
    for (side, png) in ["left", "right"].iter().zip(&pngs) {
        write_png(dir.join(format!("{side}.png")), png).unwrap();
    }
    let look = drape_io::look::read_look(dir).unwrap();
    assert_eq!(*look.images(), pngs);
}

#[test]
fn png_and_jpeg_images_read_back_as_rgb() {
    let tmp = temp_dir("estimate-images");
    let dir = tmp.path();
    let image = RgbImage::from_fn(8, 6, |u, v| Rgb([u as u8 * 30, v as u8 * 40, 7]));
    let png = dir.join("sub").join("a.png");
    write_png(&png, &image).unwrap();
    assert_eq!(read_rgb_image(&png).unwrap(), image);
    // A JPEG under a misleading name is recognised by its bytes.
    let jpeg = dir.join("b.png");
    image::DynamicImage::ImageRgb8(RgbImage::from_pixel(16, 16, Rgb([200, 100, 50])))
        .save_with_format(&jpeg, image::ImageFormat::Jpeg)
        .unwrap();
    let back = read_rgb_image(&jpeg).unwrap();
    assert_eq!(back.dimensions(), (16, 16));
    let p = back.get_pixel(8, 8).0;
    assert!((i32::from(p[0]) - 200).abs() < 8, "{p:?}");
}

#[test]
fn a_mask_is_every_non_black_pixel() {
    let tmp = temp_dir("estimate-mask");
    let dir = tmp.path();
    let image = RgbImage::from_fn(5, 4, |u, v| match (u, v) {
        (0, 0) => Rgb([0, 0, 1]),
        (4, 3) => Rgb([255, 255, 255]),
        _ => Rgb([0, 0, 0]),
    });
    let path = dir.join("mask.png");
    write_png(&path, &image).unwrap();
    let mask = read_mask(&path).unwrap();
    assert_eq!((mask.width(), mask.height()), (5, 4));
    assert!(mask.get(0, 0) && mask.get(4, 3));
    assert_eq!(mask.count(), 2);
}

#[test]
fn a_16_bit_mask_is_read_at_its_own_depth() {
    // A 16-bit label image marks the garment 1: in 8 bits that is 0, and
    // the mask was read as empty ("the region under the grip has only 0
    // pixels").
    let tmp = temp_dir("estimate-mask-16");
    let path = tmp.path().join("labels.png");
    image::ImageBuffer::from_fn(5, 4, |u, v| image::Luma([u16::from((u, v) == (2, 1))]))
        .save_with_format(&path, image::ImageFormat::Png)
        .unwrap();
    let mask = read_mask(&path).unwrap();
    assert!(mask.get(2, 1));
    assert_eq!(mask.count(), 1);
}

#[test]
fn missing_and_corrupt_images_name_the_file() {
    let tmp = temp_dir("estimate-bad-images");
    let dir = tmp.path();
    let missing = dir.join("missing.png");
    let err = read_rgb_image(&missing).unwrap_err();
    assert!(matches!(err, ImageFileError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("missing.png"), "{err}");
    for (name, bytes) in [
        ("text.png", &b"hello, not an image"[..]),
        ("truncated.png", &b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR"[..]),
        ("empty.jpg", &b""[..]),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let err = read_rgb_image(&path).unwrap_err();
        assert!(
            matches!(err, ImageFileError::Decode { .. }),
            "{name}: {err:?}"
        );
        assert!(err.to_string().contains(name), "{err}");
    }
}

fn candidate(index: usize, r: f64, dropped: Option<Dropped>) -> Candidate {
    Candidate {
        index,
        held: HoldSpec::Node(NodeId(index as u32 + 1)),
        mirror: Mirror::AsSimulated,
        dropped,
        length_ratio: Some(1.0),
        adjustment: Adjustment {
            shift_px: -3.0,
            width_ratio_left: 0.9,
            width_ratio_right: 1.1,
        },
        r,
        edge_depth_error_m: Some(0.02),
        next_point: None,
        consistency: None,
    }
}

fn sample_estimate() -> StateEstimate {
    let next = NextPoint {
        pixel: Point2::new(320.0, 200.0),
        kind: PointKind::TargetPart {
            part: "left_shoulder".into(),
            node: drape_geom::NodeId(1),
        },
    };
    let mut chosen = candidate(12, 1.9, None);
    chosen.next_point = Some(next.clone());
    chosen.consistency = Some(Consistency {
        iou: 0.9,
        consistent: true,
        waived: false,
    });
    let left = ViewEstimate {
        grip_px: Some(Point2::new(320.0, 90.0)),
        region_pixels: 5000,
        no_region: None,
        candidates: vec![
            chosen,
            candidate(0, 1.5, None),
            candidate(4, 0.0, Some(Dropped::Length { ratio: 1.234 })),
        ],
        chosen: Some(0),
    };
    let right = ViewEstimate {
        grip_px: None,
        region_pixels: 0,
        no_region: Some("the holding point is outside the image".into()),
        candidates: Vec::new(),
        chosen: None,
    };
    StateEstimate {
        procedure: Procedure::Extended,
        views: [left.clone(), right.clone()],
        further_looks: vec![[right, left]],
        decision: Decision {
            chosen: Some(Chosen {
                index: 12,
                held: HoldSpec::Node(NodeId(13)),
                mirror: Mirror::AsSimulated,
                next: NextTarget::of([Some(next), None]),
            }),
            confidence: 0.8,
            reason: "only one view found a consistent state".into(),
        },
        shape: None,
        regions: [None, None],
    }
}

fn sample_timings() -> Timings {
    Timings {
        observed_region: 0.001,
        overlap_ratio: 0.004,
        ..Timings::default()
    }
}

#[test]
fn estimate_files_carry_the_keys_scripts_rely_on() {
    let tmp = temp_dir("estimate-estimate");
    let dir = tmp.path();
    let path = dir.join("out").join("estimate.json");
    write_estimate(
        &path,
        &sample_estimate(),
        &sample_timings(),
        &["a warning".to_string()],
        json!({"left": "left.png"}),
    )
    .unwrap();
    let value = read_estimate(&path).unwrap();
    assert_eq!(value["format"], "drape.estimate/1");
    assert_eq!(value["warnings"], json!(["a warning"]));
    assert_eq!(value["procedure"], "extended");
    assert_eq!(value["decision"]["state"], 13);
    assert_eq!(value["decision"]["confidence"], 0.8);
    assert_eq!(value["decision"]["held"], "node:13");
    let next = &value["decision"]["next"];
    assert_eq!(next["agreement"], "agreed");
    assert_eq!(next["kind"], "target_part");
    assert_eq!(next["part"], "left_shoulder");
    assert_eq!(next["pixels"], json!([[320.0, 200.0], null]));
    let left = &value["views"]["left"];
    assert_eq!(left["chosen"], 0);
    assert_eq!(left["candidates"][0]["r"], 1.9);
    assert_eq!(left["candidates"][0]["adjustment"]["shift_px"], -3.0);
    assert_eq!(left["candidates"][0]["adjustment"]["width_ratio_left"], 0.9);
    assert_eq!(left["candidates"][0]["consistency"]["consistent"], true);
    // The reason as its sentence.
    assert_eq!(
        left["candidates"][2]["dropped"],
        "vertical length 1.23 times the observed"
    );
    // A pixel that does not exist is null.
    assert!(value["views"]["right"]["grip_px"].is_null());
    // A further look's views, by name as the first look's.
    let look = &value["further_looks"][0];
    assert!(look["left"]["grip_px"].is_null());
    assert_eq!(look["right"]["candidates"][0]["r"], 1.9);
    assert_eq!(value["timing_s"]["overlap_ratio"], 0.004);
    assert_eq!(value["inputs"]["left"], "left.png");
}

#[test]
fn estimate_files_without_the_required_keys_are_refused() {
    let tmp = temp_dir("estimate-estimate-bad");
    let dir = tmp.path();
    let path = dir.join("estimate.json");
    let mut good = drape_io::estimate::estimate_to_value(
        &sample_estimate(),
        &sample_timings(),
        &[],
        json!({}),
    );
    for (field, breaks) in [
        ("format", json!("drape.prediction/1")),
        ("decision.state", json!(0)),
        ("decision.confidence", json!("high")),
        ("views.right.candidates", json!({})),
        ("warnings", json!("none")),
    ] {
        let mut bad = good.clone();
        let mut slot = &mut bad;
        for key in field.split('.') {
            slot = &mut slot[key];
        }
        *slot = breaks;
        std::fs::write(&path, bad.to_string()).unwrap();
        match read_estimate(&path) {
            Err(FileError::Field { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    good["decision"]["state"] = json!(null);
    std::fs::write(&path, good.to_string()).unwrap();
    assert!(
        read_estimate(&path).is_ok(),
        "no decision is a valid estimate"
    );
}

#[test]
fn the_cache_folder_follows_the_environment() {
    let env = |pairs: &'static [(&'static str, &'static str)]| {
        move |k: &str| {
            pairs
                .iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    };
    let all = env(&[
        ("DRAPE_CACHE", "/c"),
        ("XDG_CACHE_HOME", "/x"),
        ("HOME", "/h"),
    ]);
    assert_eq!(cache_dir_from_env(all), Some(PathBuf::from("/c")));
    let xdg = env(&[
        ("DRAPE_CACHE", ""),
        ("XDG_CACHE_HOME", "/x"),
        ("HOME", "/h"),
    ]);
    assert_eq!(cache_dir_from_env(xdg), Some(PathBuf::from("/x/drape")));
    let home = env(&[("HOME", "/h")]);
    assert_eq!(
        cache_dir_from_env(home),
        Some(PathBuf::from("/h/.cache/drape"))
    );
    assert_eq!(cache_dir_from_env(env(&[])), None);
}

fn towel(width_m: f64) -> GarmentSpec {
    GarmentSpec {
        sizes: Sizes::new(Style::Towel, &[("width_m".into(), width_m)]).unwrap(),
        ..GarmentSpec::with_defaults(Style::Towel)
    }
}

/// The spring model's set of `spec` through the cache folder `dir`, and
/// where it came from.
fn spring_set_cached(spec: &GarmentSpec, dir: &Path) -> (PredictionSet, PredictionSource) {
    load_prediction(
        spec,
        Predictor::default(),
        None,
        Some(dir),
        &no_cloth_simulation,
    )
    .unwrap()
}

/// The spring model's set of `spec` read from the prediction file `file`.
fn spring_set_from_file(
    spec: &GarmentSpec,
    file: &Path,
) -> Result<(PredictionSet, PredictionSource), PredictionCacheError> {
    load_prediction(
        spec,
        Predictor::default(),
        Some(file),
        None,
        &no_cloth_simulation,
    )
}

/// The cloth model's set of `spec` through the cache folder `dir`, hung by
/// `cloth` where the cache does not hold it.
fn cloth_set_cached(
    spec: &GarmentSpec,
    dir: &Path,
    cloth: &ClothSimulation<'_>,
) -> Result<(PredictionSet, PredictionSource), PredictionCacheError> {
    load_prediction(
        spec,
        Predictor::from(PredictionModel::Cloth),
        None,
        Some(dir),
        cloth,
    )
}

#[test]
fn the_cache_key_is_the_hash_of_the_canonical_garment() {
    let a = towel(0.5);
    let canonical = canonical_garment_json(&a);
    assert!(
        !canonical.contains(' ') && !canonical.contains('\n'),
        "{canonical}"
    );
    // Keys sorted at every level.
    assert!(canonical.starts_with("{\"format\":"), "{canonical}");
    assert!(canonical.find("\"material\"") < canonical.find("\"sizes\""));
    let key = garment_key(&a, Predictor::default());
    assert_eq!(key.len(), 16);
    assert!(key.chars().all(|c| c.is_ascii_hexdigit()));
    assert_eq!(key, garment_key(&towel(0.5), Predictor::default()));
    assert_ne!(key, garment_key(&towel(0.51), Predictor::default()));
    let soft = GarmentSpec {
        material: drape_garment::Material::soft(),
        ..towel(0.5)
    };
    assert_ne!(key, garment_key(&soft, Predictor::default()));
}

#[test]
fn the_prediction_set_is_computed_once_then_read_from_the_cache() {
    let tmp = temp_dir("estimate-cache");
    let dir = tmp.path();
    let spec = towel(0.5);
    let (first, source) = spring_set_cached(&spec, dir);
    let file = cache_path(dir, &spec, Predictor::default());
    assert_eq!(
        source,
        PredictionSource::Computed {
            written: Some(file.clone()),
            note: None
        }
    );
    // Nodes and midpoints, for both procedures.
    assert!(first.states.len() > 12);
    let (second, source) = spring_set_cached(&spec, dir);
    assert_eq!(source, PredictionSource::Cached(file.clone()));
    assert_eq!(second, first, "the cache reloads bit-exactly");
    // No temporary files are left behind.
    assert_eq!(std::fs::read_dir(dir).unwrap().count(), 1);

    // A corrupt cache file is replaced, and says so.
    std::fs::write(&file, "{\"format\": \"drape.prediction/1\"").unwrap();
    let (third, source) = spring_set_cached(&spec, dir);
    assert_eq!(third, first);
    match source {
        PredictionSource::Computed {
            written: Some(_),
            note: Some(note),
        } => assert!(note.contains("unreadable cache file replaced"), "{note}"),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        spring_set_cached(&spec, dir).1,
        PredictionSource::Cached(_)
    ));
}

#[test]
fn an_explicit_prediction_file_must_be_of_the_garment_style() {
    let tmp = temp_dir("estimate-explicit");
    let dir = tmp.path();
    let (set, _) = spring_set_cached(&towel(0.5), dir);
    let file = cache_path(dir, &towel(0.5), Predictor::default());
    // Other sizes of the same style: used, and flagged.
    let (other, source) = spring_set_from_file(&towel(0.6), &file).unwrap();
    assert_eq!(other, set);
    assert_eq!(
        source,
        PredictionSource::File {
            path: file.clone(),
            garment_differs: true
        }
    );
    // Another style: refused, naming the file.
    let pullover = GarmentSpec::with_defaults(Style::Pullover);
    let err = spring_set_from_file(&pullover, &file).unwrap_err();
    assert!(matches!(err, PredictionCacheError::Style { .. }), "{err:?}");
    let message = err.to_string();
    assert!(
        message.contains(&file.display().to_string())
            && message.contains("for a towel, but the garment is a pullover"),
        "{message}"
    );
}

/// A stand-in for the cell's cloth: the garment in its flat layout at
/// every hold, its dense mesh its nodes.
fn flat_cloth(
    garment: &drape_garment::GarmentModel,
    holds: &[HoldSpec],
) -> Result<ClothShapes, String> {
    let layout: Vec<drape_geom::Point3> = garment
        .nodes
        .iter()
        .map(|p| drape_geom::Point3::new(p.x, p.y, 0.0))
        .collect();
    let shape = ClothShape {
        nodes: layout.clone(),
        vertices: layout,
        lift_stages: 3,
        settle: SettleReport {
            settled: true,
            steps: 7,
            factorizations: 7,
            simulated_s: 1.0,
            max_speed_m_s: 0.0,
            max_residual: 1e-3,
            wall_s: 0.0,
        },
    };
    Ok(ClothShapes {
        triangles: garment.triangles.clone(),
        shapes: vec![shape; holds.len()],
    })
}

#[test]
fn the_cloth_models_set_is_hung_by_the_simulation_handed_in_and_cached_apart() {
    let tmp = temp_dir("estimate-cloth");
    let dir = tmp.path();
    let spec = towel(0.5);
    let (set, source) = cloth_set_cached(&spec, dir, &flat_cloth).unwrap();
    let file = cache_path(dir, &spec, Predictor::from(PredictionModel::Cloth));
    assert_ne!(file, cache_path(dir, &spec, Predictor::default()));
    assert_eq!(
        source,
        PredictionSource::Computed {
            written: Some(file.clone()),
            note: None
        }
    );
    // Every node and midpoint of the towel as described and of each variant,
    // those that hang alike one state with their share.
    let model = drape_garment::GarmentModel::build(&spec).unwrap();
    let holds = drape_predict::hold_specs(&model, drape_predict::Holds::NodesAndMidpoints);
    assert!((holds.len()..=holds.len() * CLOTH_MODEL_VARIANTS).contains(&set.states.len()));
    for held in &holds {
        let shapes = set.states.iter().filter(|s| s.held == *held);
        let share: f64 = shapes.map(|s| s.share).sum();
        assert!((share - 1.0).abs() < 1e-9, "{held}: {share}");
    }
    assert_eq!(set.states[0].nodes.len(), model.nodes.len());
    assert_eq!(set.states[0].nodes[1].x, model.nodes[1].x);
    assert!(set.states.iter().all(|s| s.surface.is_some()));
    // Read back from the cache, without simulating again.
    let failing = |_: &drape_garment::GarmentModel,
                   _: &[HoldSpec]|
     -> Result<ClothShapes, String> { Err("simulated again".into()) };
    let (again, source) = cloth_set_cached(&spec, dir, &failing).unwrap();
    assert_eq!(source, PredictionSource::Cached(file));
    assert_eq!(again, set);
    // A simulation that fails says so, in one line.
    let err = cloth_set_cached(&towel(0.6), dir, &failing).unwrap_err();
    let message = err.to_string();
    assert!(
        matches!(err, PredictionCacheError::Predict(_))
            && message.contains("cloth model's simulation: simulated again")
            && !message.contains('\n'),
        "{message}"
    );
}
