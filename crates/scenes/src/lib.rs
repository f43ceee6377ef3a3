//! Scene folders: what the simulated cell saw at a hold, and its ground
//! truth, as `drape scene` writes them and the benchmarks read them.
//!
//! A scene folder is a look folder ([`drape_io::look`]: `left.png`,
//! `right.png`, each camera's sensor depth `depth_left.png`,
//! `depth_right.png`, `rig.json`, `grip.json`) with `garment.json`
//! (`drape.garment/1`, the sizes as measured) and the truth, for benchmarks
//! and tests only: `truth.json` (`drape.truth/1`, [`truth_json`]),
//! `truth_mask_*.png` (the renderer's exact garment masks) and
//! `truth_depth_*.png` (its exact depth, in the depth maps' layout). A
//! further look ([`drape_world::scene::turned_look`]) is a look folder
//! `look_2`, `look_3`, … inside the scene's ([`drape_io::look::look_dir`]),
//! with the truth's images too.
//!
//! This crate sits beside the cell, so that `io`, which a robot program
//! needs to read a rig or a look, does not compile the simulated cell.

use std::path::Path;

use drape_camera::StereoRig;
use drape_garment::{GarmentSpec, HoldSpec};
use drape_geom::{Point3, Pose, Vector3};
use drape_io::depth::DepthFileError;
use drape_io::file_error::FileError;
use drape_io::look::{LookFileError, further_look_dirs, look_dir, read_look};
use drape_io::rig::RigFileError;
use drape_robot::Observation;
use drape_world::Ruffle;
use drape_world::render::View;
use drape_world::scene::{Look, Scene, SceneTruth, SurfaceTruth};

/// Why a scene folder could not be written or read.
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
    /// The garment or the truth file cannot be written or read.
    #[error(transparent)]
    File(Box<FileError>),
    /// The rig or the grip cannot be written.
    #[error(transparent)]
    Rig(Box<RigFileError>),
    /// A depth map cannot be written.
    #[error(transparent)]
    Depth(Box<DepthFileError>),
    /// A look of the folder cannot be read.
    #[error(transparent)]
    Look(Box<LookFileError>),
}

// The causes are boxed: a folder's error is rare, and a small `Result`
// keeps every call that writes a file cheap.
impl From<FileError> for SceneFileError {
    fn from(e: FileError) -> Self {
        Self::File(Box::new(e))
    }
}

impl From<RigFileError> for SceneFileError {
    fn from(e: RigFileError) -> Self {
        Self::Rig(Box::new(e))
    }
}

impl From<DepthFileError> for SceneFileError {
    fn from(e: DepthFileError) -> Self {
        Self::Depth(Box::new(e))
    }
}

impl From<LookFileError> for SceneFileError {
    fn from(e: LookFileError) -> Self {
        Self::Look(Box::new(e))
    }
}

/// Writes the scene folder: `left.png`, `right.png`, the sensor depth
/// `depth_left.png`, `depth_right.png` (when the views have it),
/// `rig.json`, `grip.json`, `garment.json` (the perturbed sizes),
/// `truth.json`, and the truth's `truth_mask_left.png`,
/// `truth_mask_right.png` (white = garment) and `truth_depth_left.png`,
/// `truth_depth_right.png` (16-bit, millimetres along the optical axis,
/// 0 = nothing). Returns the paths written.
pub fn write_scene(scene: &Scene, dir: &Path) -> Result<Vec<String>, SceneFileError> {
    let mut written = write_look_files(&scene.views, &scene.rig, &scene.world_from_grip, dir)?;
    let path_of = |name: &str| dir.join(name).to_string_lossy().into_owned();
    let p = path_of("garment.json");
    drape_io::garment::write_garment(&p, &scene.garment_known)?;
    written.push(p);
    let p = path_of("truth.json");
    drape_io::file_error::write_json(&p, &truth_json(&scene.truth))?;
    written.push(p);
    Ok(written)
}

fn vec_json(v: &Vector3) -> serde_json::Value {
    serde_json::json!([v.x, v.y, v.z])
}

fn surface_json(s: &SurfaceTruth) -> serde_json::Value {
    serde_json::json!({
        "world": vec_json(&s.world.coords),
        "normal": vec_json(&s.normal),
        "edge_tangent": vec_json(&s.edge_tangent),
        "into_cloth": vec_json(&s.into_cloth),
        "visible": {"left": s.visible[0], "right": s.visible[1]},
    })
}

/// A scene's truth as `truth.json` (`drape.truth/1`; keys as in
/// ARCHITECTURE.md).
pub fn truth_json(truth: &SceneTruth) -> serde_json::Value {
    let parts: serde_json::Map<String, serde_json::Value> = truth
        .parts
        .iter()
        .map(|p| {
            let mut json = surface_json(&p.surface);
            json["node"] = p.node.0.into();
            (p.name.clone(), json)
        })
        .collect();
    serde_json::json!({
        "format": "drape.truth/1",
        "held": {
            "spec": truth.held.spec.to_string(),
            "nearest_node": truth.held.nearest_node.0,
            "distance_m": truth.held.distance_m,
            "world": vec_json(&truth.held.world.coords),
            "layers": truth.held.layers.iter().map(|p| p.name()).collect::<Vec<_>>(),
        },
        "parts": parts,
        "lowest_point": surface_json(&truth.lowest),
        "nodes": truth.nodes.iter().map(|p| vec_json(&p.coords)).collect::<Vec<_>>(),
        "ruffle": truth.ruffle.map(|r| serde_json::json!({
            "amplitude_m": r.amplitude_m,
            "seed": r.seed,
        })),
        "lowest_above_table_m": truth.lowest_above_table_m,
        "touches_table": truth.touches_table,
        "build": truth.build.to_string(),
    })
}

/// Writes a further look as look `number` of the scene folder `scene_dir`
/// (see [`look_dir`]). Returns the paths written.
pub fn write_look(
    look: &Look,
    scene_dir: &Path,
    number: usize,
) -> Result<Vec<String>, SceneFileError> {
    write_look_files(
        &look.views,
        &look.rig,
        &look.world_from_grip,
        &look_dir(scene_dir, number),
    )
}

/// Removes every further look's folder (`look_<n>`) of a scene folder, so
/// that a scene written again in it is not read with an older scene's
/// looks.
pub fn remove_looks(scene_dir: &Path) -> Result<(), SceneFileError> {
    let io = |path: &Path, source| SceneFileError::Io {
        path: path.display().to_string(),
        source,
    };
    let entries = match std::fs::read_dir(scene_dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io(scene_dir, e)),
    };
    for entry in entries {
        let entry = entry.map_err(|e| io(scene_dir, e))?;
        let name = entry.file_name();
        let is_look = name
            .to_str()
            .and_then(|n| n.strip_prefix("look_"))
            .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
        if is_look && entry.path().is_dir() {
            std::fs::remove_dir_all(entry.path()).map_err(|e| io(&entry.path(), e))?;
        }
    }
    Ok(())
}

/// The files every look has: the views (their images, sensor depth and
/// truth), the rig and the grip.
fn write_look_files(
    views: &[View; 2],
    rig: &StereoRig,
    world_from_grip: &Pose,
    dir: &Path,
) -> Result<Vec<String>, SceneFileError> {
    let path_of = |name: &str| dir.join(name).to_string_lossy().into_owned();
    drape_io::file_error::create_folder(dir).map_err(|source| SceneFileError::Io {
        path: dir.to_string_lossy().into_owned(),
        source,
    })?;
    let mut written = Vec::new();
    for (view, side) in views.iter().zip(["left", "right"]) {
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
        // A scene written over an older one leaves none of its depth maps,
        // nor the old layout's truth masks, to be taken for this one's.
        for stale in ["png", "tiff", "tif"].map(|ext| format!("depth_{side}.{ext}")) {
            remove_if_there(&dir.join(stale))?;
        }
        remove_if_there(&dir.join(format!("mask_{side}.png")))?;
        if let Some(sensor) = &view.sensor_depth {
            let p = path_of(&format!("depth_{side}.png"));
            drape_io::depth::write_depth_png(&p, &sensor.depth)?;
            written.push(p);
        }
        let p = path_of(&format!("truth_mask_{side}.png"));
        save(p.clone(), mask.save(&p))?;
        written.push(p);
        let p = path_of(&format!("truth_depth_{side}.png"));
        save(p.clone(), depth.save(&p))?;
        written.push(p);
    }
    let p = path_of("rig.json");
    drape_io::rig::write_rig(&p, rig, true)?;
    written.push(p);
    let p = path_of("grip.json");
    drape_io::pose::write_pose(&p, world_from_grip)?;
    written.push(p);
    Ok(written)
}

fn remove_if_there(path: &Path) -> Result<(), SceneFileError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(SceneFileError::Io {
            path: path.display().to_string(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// What the benchmarks read back of a scene's `truth.json`.
#[derive(Clone, Debug, PartialEq)]
pub struct TruthRecord {
    /// The hold the first gripper made.
    pub held: HoldSpec,
    /// The coarse nodes' world positions (node 1 first), for measuring a
    /// predicted shape against the cloth.
    pub nodes: Vec<Point3>,
    /// The ruffle the garment lay in before its hold (`None`: flat).
    pub ruffle: Option<Ruffle>,
}

/// Reads the truth file `path` (`drape.truth/1`).
pub fn read_truth(path: &Path) -> Result<TruthRecord, SceneFileError> {
    let name = path.display().to_string();
    let field = |field: &str, reason: &str| FileError::Field {
        path: name.clone(),
        field: field.into(),
        reason: reason.into(),
    };
    let text = std::fs::read_to_string(path).map_err(|source| FileError::Io {
        path: name.clone(),
        source,
    })?;
    let truth: serde_json::Value = serde_json::from_str(&text).map_err(|e| FileError::Syntax {
        path: name.clone(),
        reason: e.to_string(),
    })?;
    let held = truth["held"]["spec"]
        .as_str()
        .and_then(|s| s.parse::<HoldSpec>().ok())
        .ok_or_else(|| field("held.spec", "not a hold (node:N, mid:N-M or uv:U,V)"))?;
    let Some(nodes) = truth.get("nodes") else {
        return Err(field(
            "nodes",
            "missing (written by an older drape): delete its folder to simulate it again",
        )
        .into());
    };
    let point = |p: &serde_json::Value| match p.as_array()?.as_slice() {
        [x, y, z] => Some(Point3::new(x.as_f64()?, y.as_f64()?, z.as_f64()?)),
        _ => None,
    };
    let nodes = nodes
        .as_array()
        .and_then(|ps| ps.iter().map(point).collect())
        .ok_or_else(|| field("nodes", "not [[x, y, z], ...]"))?;
    let ruffle = match &truth["ruffle"] {
        serde_json::Value::Null => None,
        r => Some(Ruffle {
            amplitude_m: r["amplitude_m"]
                .as_f64()
                .ok_or_else(|| field("ruffle.amplitude_m", "not a number"))?,
            seed: r["seed"]
                .as_u64()
                .ok_or_else(|| field("ruffle.seed", "not a whole number"))?,
        }),
    };
    Ok(TruthRecord {
        held,
        nodes,
        ruffle,
    })
}

/// A scene folder as the benchmarks read it back.
#[derive(Clone, Debug)]
pub struct SceneFolder {
    /// The first look.
    pub look: Observation,
    /// The further looks, `look_2` on.
    pub further: Vec<Observation>,
    /// The garment as measured (`garment.json`).
    pub garment_known: GarmentSpec,
    /// The truth (`truth.json`).
    pub truth: TruthRecord,
}

/// Reads the scene folder `dir`, as [`write_scene`] and [`write_look`]
/// wrote it.
pub fn read_scene(dir: &Path) -> Result<SceneFolder, SceneFileError> {
    let further = further_look_dirs(dir)
        .iter()
        .map(read_look)
        .collect::<Result<Vec<_>, _>>()?;
    Ok(SceneFolder {
        look: read_look(dir)?,
        further,
        garment_known: drape_io::garment::read_garment(dir.join("garment.json"))?,
        truth: read_truth(&dir.join("truth.json"))?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use drape_geom::{NodeId, Point3};
    use drape_world::scene::{HeldTruth, PartTruth, SurfaceTruth};
    use drape_world::{Build, Panel};

    #[test]
    fn the_truth_file_holds_the_held_point_parts_nodes_and_ruffle() {
        let truth = SceneTruth {
            held: HeldTruth {
                spec: HoldSpec::Node(NodeId(10)),
                nearest_node: NodeId(10),
                distance_m: 0.0,
                world: Point3::new(0.0, 0.0, 1.5),
                layers: vec![Panel::Front, Panel::Back],
            },
            parts: vec![PartTruth {
                name: "left_shoulder".into(),
                node: NodeId(1),
                surface: SurfaceTruth {
                    world: Point3::new(0.1, 0.2, 0.3),
                    normal: Vector3::y(),
                    edge_tangent: Vector3::x(),
                    into_cloth: -Vector3::z(),
                    visible: [true, false],
                },
            }],
            lowest: SurfaceTruth {
                world: Point3::new(0.0, 0.0, 0.5),
                normal: Vector3::y(),
                edge_tangent: Vector3::x(),
                into_cloth: Vector3::z(),
                visible: [true, true],
            },
            nodes: vec![Point3::new(1.0, 2.0, 3.0)],
            ruffle: Some(Ruffle {
                amplitude_m: 0.02,
                seed: 4,
            }),
            lowest_above_table_m: 0.001,
            touches_table: true,
            build: Build::Sewn,
        };
        let json = truth_json(&truth);
        assert_eq!(json["format"], "drape.truth/1");
        assert_eq!(json["held"]["spec"], "node:10");
        assert_eq!(json["held"]["world"], serde_json::json!([0.0, 0.0, 1.5]));
        assert_eq!(json["held"]["layers"], serde_json::json!(["front", "back"]));
        assert_eq!(json["build"], "sewn");
        let part = &json["parts"]["left_shoulder"];
        assert_eq!(part["node"], 1);
        assert_eq!(part["into_cloth"], serde_json::json!([-0.0, -0.0, -1.0]));
        assert_eq!(
            part["visible"],
            serde_json::json!({"left": true, "right": false})
        );
        assert_eq!(
            json["lowest_point"]["world"],
            serde_json::json!([0.0, 0.0, 0.5])
        );
        assert_eq!(json["nodes"], serde_json::json!([[1.0, 2.0, 3.0]]));
        assert_eq!(json["ruffle"]["seed"], 4);
        assert_eq!(json["touches_table"], true);
        assert_eq!(json["lowest_above_table_m"], 0.001);
        let flat = truth_json(&SceneTruth {
            ruffle: None,
            ..truth
        });
        assert!(flat["ruffle"].is_null());
    }

    #[test]
    fn the_truth_reads_back_as_written_and_an_old_one_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("truth.json");
        let mut json = serde_json::json!({
            "format": "drape.truth/1",
            "held": {"spec": "mid:1-2"},
            "nodes": [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]],
            "ruffle": {"amplitude_m": 0.02, "seed": 4},
        });
        std::fs::write(&path, json.to_string()).unwrap();
        let truth = read_truth(&path).unwrap();
        assert_eq!(truth.held, "mid:1-2".parse().unwrap());
        assert_eq!(
            truth.nodes,
            [Point3::new(1.0, 2.0, 3.0), Point3::new(4.0, 5.0, 6.0)]
        );
        assert_eq!(
            truth.ruffle,
            Some(Ruffle {
                amplitude_m: 0.02,
                seed: 4
            })
        );
        json["ruffle"] = serde_json::Value::Null;
        std::fs::write(&path, json.to_string()).unwrap();
        assert_eq!(read_truth(&path).unwrap().ruffle, None);
        json.as_object_mut().unwrap().remove("nodes");
        std::fs::write(&path, json.to_string()).unwrap();
        let Err(SceneFileError::File(e)) = read_truth(&path) else {
            panic!("a truth without nodes is refused")
        };
        let FileError::Field { field, .. } = *e else {
            panic!("a missing field, not {e}")
        };
        assert_eq!(field, "nodes");
        let why = read_truth(&path).unwrap_err().to_string();
        assert!(why.contains("older drape") && !why.contains('\n'), "{why}");
        json["nodes"] = serde_json::json!([[1.0, 2.0]]);
        std::fs::write(&path, json.to_string()).unwrap();
        assert!(read_truth(&path).is_err());
        assert!(read_truth(&dir.path().join("none.json")).is_err());
    }
}
