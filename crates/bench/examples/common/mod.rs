//! Saved scenes read back as a look with its depth camera's readings, for
//! the studies that run on `drape bench paper --scenes` folders.

// Each study reads the fields it needs.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use drape_garment::HoldSpec;
use drape_geom::Real;
use drape_robot::Observation;
use drape_world::depth::{DepthSensorParams, sensor_depth};

/// One saved scene: its look (with sensor depth), its truth and the
/// vision module's measured garment.
pub struct SavedScene {
    pub hold: HoldSpec,
    pub look: Observation,
    pub truth: serde_json::Value,
    pub garment: drape_garment::GarmentSpec,
}

/// The scene folders of one material, sorted by name.
pub fn scene_dirs(scenes: &Path, material: &str) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(scenes.join(material)) else {
        return Vec::new();
    };
    let mut dirs: Vec<_> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.join("truth.json").is_file())
        .collect();
    dirs.sort();
    dirs
}

/// Reads a scene folder. Each camera's sensor depth is made from the
/// renderer's exact depth by the cell's depth camera, seeded by `seed` and
/// the camera (a folder of the old layout has the exact depth as
/// `depth_*.png`, a new one `truth_depth_*.png`).
pub fn read_scene(dir: &Path, seed: u64) -> Result<SavedScene, String> {
    let truth = std::fs::read_to_string(dir.join("truth.json")).map_err(|e| e.to_string())?;
    let truth: serde_json::Value = serde_json::from_str(&truth).map_err(|e| e.to_string())?;
    let hold: HoldSpec = truth["held"]["spec"]
        .as_str()
        .ok_or("truth.json names no hold")?
        .parse()?;
    let look = drape_io::look::read_look(dir).map_err(|e| e.to_string())?;
    let mut depth = [None, None];
    for (c, side) in ["left", "right"].into_iter().enumerate() {
        let exact = ["truth_depth", "depth"]
            .iter()
            .map(|stem| dir.join(format!("{stem}_{side}.png")))
            .find(|p| p.is_file())
            .ok_or("the scene has no exact depth")?;
        let size = look.images()[c].dimensions();
        let exact = drape_io::depth::read_depth(exact, size).map_err(|e| e.to_string())?;
        // The renderer's background is no surface (NaN): the depth
        // camera's wall stands there.
        let exact: Vec<Real> = exact.as_raw().iter().map(|&z| Real::from(z)).collect();
        let camera = [look.rig().left(), look.rig().right()][c];
        depth[c] = Some(
            sensor_depth(
                &exact,
                camera.intrinsics(),
                look.rig().baseline_m(),
                &DepthSensorParams::default(),
                seed * 2 + c as u64,
            )
            .depth,
        );
    }
    let look = look.with_depth(depth).map_err(|e| e.to_string())?;
    let garment =
        drape_io::garment::read_garment(dir.join("garment.json")).map_err(|e| e.to_string())?;
    Ok(SavedScene {
        hold,
        look,
        truth,
        garment,
    })
}
