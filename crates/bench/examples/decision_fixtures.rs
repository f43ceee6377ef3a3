//! Makes the looks of the estimator's decision-regression test
//! (`crates/estimate/tests/decisions.rs`) from the scenes of a `drape bench
//! paper --ceiling --scenes S` run.
//!
//! For each material, of a fixed list of holds (nodes and midpoints), the
//! scene's first look and its turned look (`look_2`), each cropped to the
//! window both cameras' garment masks lie in (plus a margin, the same
//! window in both views, so that disparities stay as they were; the rig's
//! principal points move with it) and saved as JPEG: a few dozen looks in
//! a few megabytes. Beside them, per material, the garment as the first of
//! those scenes measured it (the test predicts the spring model's set of it
//! once and estimates every look of the material with it), and the twin's
//! shapes from `S/<material>/twins.json` as a prediction file of their
//! coarse nodes (the ceiling's set without its dense surfaces).
//!
//! `cargo run --release -p drape-bench --example decision_fixtures -- S tests/data/decisions`
//!
//! The test's record of decisions is then made again with
//! `REGENERATE=1 cargo test -p drape-estimate --test decisions`.

use std::path::{Path, PathBuf};

use serde_json::Value;

/// The holds kept, per material: nodes on a shoulder, the middle line, the
/// waist, the hem and a sleeve, and midpoints between them.
const HOLDS: [&str; 12] = [
    "node:1",
    "node:2",
    "node:5",
    "node:8",
    "node:10",
    "node:11",
    "node:13",
    "node:16",
    "mid:1-2",
    "mid:5-8",
    "mid:10-11",
    "mid:13-15",
];

/// Pixels kept around the garment's masks.
const MARGIN_PX: u32 = 24;

/// JPEG quality: the noise of the cell's renders survives it, and a look is
/// about a tenth of its PNG.
const JPEG_QUALITY: u8 = 90;

fn main() {
    let mut args = std::env::args().skip(1);
    let (Some(scenes), Some(out)) = (args.next(), args.next()) else {
        eprintln!("usage: decision_fixtures SCENES OUT");
        std::process::exit(2);
    };
    let (scenes, out) = (PathBuf::from(scenes), PathBuf::from(out));
    for name in ["stiff", "soft"] {
        let (from, to) = (scenes.join(name), out.join(name));
        let mut garment = None;
        for hold in HOLDS {
            let folder = hold.replace(':', "_");
            let scene = from.join(&folder);
            crop_look(&scene, &to.join(&folder));
            crop_look(&scene.join("look_2"), &to.join(&folder).join("look_2"));
            garment.get_or_insert_with(|| scene.join("garment.json"));
        }
        let garment = garment.expect("a hold per material");
        std::fs::copy(&garment, to.join("garment.json")).expect("the garment copies");
        write_twin_nodes(
            &from.join("twins.json"),
            &to.join("garment.json"),
            &to.join("twins.json"),
        );
        println!("{name}: {} looks in {}", 2 * HOLDS.len(), to.display());
    }
}

/// The look in `from` cropped to its garment's window, into `to`.
fn crop_look(from: &Path, to: &Path) {
    let read = |side: &str| {
        drape_io::image::read_rgb_image(from.join(format!("{side}.png")))
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let mask = |side: &str| {
        drape_io::image::read_mask(from.join(format!("mask_{side}.png")))
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let (images, masks) = ([read("left"), read("right")], [mask("left"), mask("right")]);
    let (width, height) = (images[0].width(), images[0].height());
    // The window both masks lie in.
    let (mut u0, mut v0, mut u1, mut v1) = (width, height, 0, 0);
    for m in &masks {
        for v in 0..m.height() {
            for u in 0..m.width() {
                if m.get(u, v) {
                    (u0, v0) = (u0.min(u as u32), v0.min(v as u32));
                    (u1, v1) = (u1.max(u as u32), v1.max(v as u32));
                }
            }
        }
    }
    assert!(u0 <= u1, "{}: no garment in the masks", from.display());
    let (u0, v0) = (u0.saturating_sub(MARGIN_PX), v0.saturating_sub(MARGIN_PX));
    let (u1, v1) = (
        (u1 + MARGIN_PX).min(width - 1),
        (v1 + MARGIN_PX).min(height - 1),
    );
    let (w, h) = (u1 - u0 + 1, v1 - v0 + 1);
    std::fs::create_dir_all(to).expect("the fixture folder");
    for (image, side) in images.iter().zip(["left", "right"]) {
        let cropped = image::imageops::crop_imm(image, u0, v0, w, h).to_image();
        let file = std::fs::File::create(to.join(format!("{side}.jpg"))).expect("a JPEG file");
        let encoder = image::codecs::jpeg::JpegEncoder::new_with_quality(file, JPEG_QUALITY);
        cropped
            .write_with_encoder(encoder)
            .expect("the JPEG writes");
    }
    // The rig's cameras see the window: their principal points move by its
    // corner, and the image size is the window's.
    let mut rig: Value = serde_json::from_str(
        &std::fs::read_to_string(from.join("rig.json")).expect("the scene's rig"),
    )
    .expect("the rig is JSON");
    for side in ["left", "right"] {
        let camera = &mut rig[side];
        let moved = |x: &Value, by: u32| Value::from(x.as_f64().expect("a number") - by as f64);
        camera["cx"] = moved(&camera["cx"], u0);
        camera["cy"] = moved(&camera["cy"], v0);
        camera["width_px"] = w.into();
        camera["height_px"] = h.into();
    }
    drape_io::file_error::write_json(to.join("rig.json"), &rig).expect("the rig writes");
    std::fs::copy(from.join("grip.json"), to.join("grip.json")).expect("the grip copies");
}

/// The twin's coarse nodes at every hold (`twins`, a `drape.twins/2` file),
/// as the ceiling's prediction set of the measured `garment`.
fn write_twin_nodes(twins: &Path, garment: &Path, out: &Path) {
    let twins = drape_io::twins::read_twins(twins).unwrap_or_else(|e| panic!("{e}"));
    let garment = drape_io::garment::read_garment(garment).unwrap_or_else(|e| panic!("{e}"));
    // In the benchmark's hold order, as the ceiling's set has them.
    let (_, holds) =
        drape_bench::pullover_holds(garment.material).unwrap_or_else(|e| panic!("{e}"));
    let shapes = holds.iter().map(|held| {
        let shape = twins
            .at(held)
            .unwrap_or_else(|| panic!("no twin at {held}"));
        (*held, shape.nodes.clone(), None)
    });
    let set = drape_bench::ceiling_set(&garment, shapes);
    drape_io::prediction::write_prediction(out, &set).unwrap_or_else(|e| panic!("{e}"));
}
