//! Scene folders, as `drape scene` writes them: `left.png`, `right.png`,
//! `rig.json` (`drape.rig/1`), `grip.json` (`drape.pose/1`), `garment.json`
//! (`drape.garment/1`, the sizes as measured), `truth.json`
//! (`drape.truth/1`, for benchmarks only), and for tests `mask_*.png` and
//! `depth_*.png`.

use drape_world::scene::Scene;

/// Why a scene folder could not be written.
#[derive(Debug, thiserror::Error)]
pub enum SceneFileError {
    /// The folder or a file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// An image could not be encoded.
    #[error("cannot write image {path}: {source}")]
    Image {
        /// The path.
        path: String,
        /// The cause.
        source: image::ImageError,
    },
    /// A rig, pose or garment file could not be written.
    #[error("{0}")]
    File(String),
}

/// Writes the scene folder: `left.png`, `right.png`, `rig.json`,
/// `grip.json`, `garment.json` (the perturbed sizes), `truth.json`, and
/// for tests `mask_left.png`, `mask_right.png` (white = garment) and
/// `depth_left.png`, `depth_right.png` (16-bit, millimetres along the
/// optical axis, 0 = nothing). Returns the paths written.
pub fn write_scene(scene: &Scene, dir: &std::path::Path) -> Result<Vec<String>, SceneFileError> {
    let path_of = |name: &str| dir.join(name).to_string_lossy().into_owned();
    std::fs::create_dir_all(dir).map_err(|source| SceneFileError::Io {
        path: dir.to_string_lossy().into_owned(),
        source,
    })?;
    let mut written = Vec::new();
    for (view, side) in scene.views.iter().zip(["left", "right"]) {
        let (w, h) = (view.width as u32, view.height as u32);
        let rgb = image::RgbImage::from_raw(w, h, view.rgb.clone())
            .expect("a view holds width × height × 3 bytes");
        let mask = image::GrayImage::from_fn(w, h, |u, v| {
            image::Luma([if view.garment_mask.get(u as usize, v as usize) {
                255
            } else {
                0
            }])
        });
        let depth = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(w, h, |u, v| {
            let d = view.depth_m[v as usize * view.width + u as usize];
            image::Luma([if d.is_finite() {
                (d * 1000.0).round().clamp(1.0, 65535.0) as u16
            } else {
                0
            }])
        });
        let save = |name: String, result: image::ImageResult<()>| {
            result.map_err(|source| SceneFileError::Image { path: name, source })
        };
        let p = path_of(&format!("{side}.png"));
        save(p.clone(), rgb.save(&p))?;
        written.push(p);
        let p = path_of(&format!("mask_{side}.png"));
        save(p.clone(), mask.save(&p))?;
        written.push(p);
        let p = path_of(&format!("depth_{side}.png"));
        save(p.clone(), depth.save(&p))?;
        written.push(p);
    }
    let file = |e: &dyn std::fmt::Display| SceneFileError::File(e.to_string());
    let p = path_of("rig.json");
    crate::rig::write_rig(&p, &scene.rig, true).map_err(|e| file(&e))?;
    written.push(p);
    let p = path_of("grip.json");
    crate::pose::write_pose(&p, &scene.world_from_grip).map_err(|e| file(&e))?;
    written.push(p);
    let p = path_of("garment.json");
    crate::garment::write_garment(&p, &scene.garment_known).map_err(|e| file(&e))?;
    written.push(p);
    let p = path_of("truth.json");
    let text = serde_json::to_string_pretty(&scene.truth.to_json()).expect("JSON values serialise");
    std::fs::write(&p, text + "\n").map_err(|source| SceneFileError::Io {
        path: p.clone(),
        source,
    })?;
    written.push(p);
    Ok(written)
}
