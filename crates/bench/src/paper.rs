//! Protocol `paper`: Section VII.A, the estimation experiment, reproduced
//! and extended (BENCHMARKS.md).
//!
//! The default adult pullover, in the `stiff` and the `soft` material, is
//! held in the simulated cell at every node and at the midpoint of every
//! pair of adjacent nodes: one world scene each, with its own seed. The
//! vision module sees only the images, the rig, the first gripper's pose and
//! the garment as a tape measure gives it (sizes off by a few percent); its
//! prediction set is made from those sizes. Per scene we record the state
//! chosen after the overlap ratio (first priority: the best R summed over
//! both views), the state chosen after the consistency check and the
//! synthesis (final), and the rank of the true state. A hold between two
//! nodes counts as correct when either end node is chosen, and (for the
//! extended procedure, whose states include the midpoints) a midpoint state
//! counts as correct for a hold at either of its end nodes: the same half-edge
//! error, the other way round.
//!
//! # Two looks
//!
//! The `two_looks` run is the extended procedure given a second stereo
//! pair of each scene as well, taken after the first gripper has turned the
//! garment by [`LOOK_TURN_DEG`] about the vertical
//! ([`drape_world::scene::turned_look`], kept as the scene folder's
//! `look_2`; [`drape_estimate::Estimator::estimate`]). Its first priority is the
//! best R summed over the four views.
//!
//! # Held out
//!
//! The world hangs the garment the same way at a hold whatever the seed, and
//! the defaults were tuned on those shapes. With `--ruffle`, the garment
//! lies ruffled on the table before each hold ([`drape_world::Ruffle`],
//! bumps up to [`RUFFLE_AMPLITUDE_M`], seeded by the scene's seed), so it
//! hangs in other shapes, as a garment picked up again does: a held-out
//! run. The predictions (and the ceiling's twins) still hang from a flat
//! lay, as a prediction model knows nothing of how the garment lay. With
//! `--scenes S`, its scenes are kept in `S/ruffled/<material>/<hold>`.
//!
//! # Ceiling
//!
//! With `--ceiling`, the estimator is run a second time on every scene, with
//! the spring model's shapes replaced by the cloth's own: each material's
//! pullover is made again with its true sizes off by up to ±3 % (one twin
//! garment, seeded), held in the cell at every hold, and its coarse nodes
//! in its grip frame are the prediction set. This is how well the estimator
//! does with predictions as close as a second garment of the same make, so
//! it separates the estimator's errors from the prediction model's.
//!
//! The same flag runs a third pass with a finer prediction model than the
//! paper's spring model, as the paper's conclusion proposes: the twin held
//! in the cell's cloth simulation at a [`CLOTH_MODEL_EDGE_M`] mesh (the cloth
//! prediction model of `drape estimate --model cloth`) instead of
//! the cell's own, i.e. a continuum cloth with contact, simulated from a
//! garment measured once. It is the cell's own physics, so in this cell it
//! is an optimistic stand-in for what such a model gains on real cloth.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

use drape_camera::StereoRig;
use drape_estimate::overlay::figures;
use drape_estimate::{EstimateParams, Estimator, Observation, Procedure, StateEstimate};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Material, Style};
use drape_geom::{Point3, Pose, Rotation, Vector3};
use drape_io::twins::{self, TwinShape, TwinShapes};
use drape_physics::spring_model::SolveDiagnostics;
use drape_predict::cloth_model::{
    CLOTH_MODEL_EDGE_M, CLOTH_MODEL_SIZE_SPREAD, CLOTH_MODEL_VARIANTS,
};
use drape_predict::{
    Holds, Mirror, PredictedState, PredictionModel, PredictionSet, Predictor, Surface, hold_specs,
};
use drape_robot::ObservationError;
use drape_world::render::View;
use drape_world::scene::{
    LOOK_TURN_DEG, Look, Scene, SceneParams, look_seed, make_scene, turned_look,
};
use drape_world::{Build, RUFFLE_AMPLITUDE_M, Ruffle, WorldParams};
use image::RgbImage;
use serde_json::{Value, json};

use crate::{BenchError, Outcome};

/// The paper's table: 25 images, 19 right at first priority, 22 at the end.
const PAPER: (usize, usize, usize) = (25, 19, 22);

/// One scene's result.
struct SceneResult {
    hold: HoldSpec,
    truth_state: u32,
    first: Option<HoldSpec>,
    final_state: Option<HoldSpec>,
    rank_of_truth: Option<usize>,
    first_correct: bool,
    final_correct: bool,
    confidence: f64,
    seconds: f64,
    /// How far the true state's predicted shape is from the cloth: RMS over
    /// the model's nodes, metres, placed at the first gripper, the better of
    /// its two depth mirrors.
    shape_error_m: f64,
}

fn state_of(held: &HoldSpec) -> u32 {
    match held {
        HoldSpec::Node(n) | HoldSpec::Mid(n, _) => n.0,
        HoldSpec::Uv(_) => 0,
    }
}

/// Whether choosing the state held at `chosen` is right for a scene held at
/// `truth` ([`HoldSpec::within_half_edge`]).
fn correct(truth: &HoldSpec, chosen: Option<&HoldSpec>) -> bool {
    chosen.is_some_and(|c| c.within_half_edge(truth))
}

/// How well the decisions' confidences predict their rightness: the Brier
/// score beside a constant guess of the accuracy's, and per quarter of the
/// confidence range the scenes, their mean confidence and their accuracy
/// (as `bench.json`'s value and a Markdown table row's cells after the first).
fn calibration(results: &[SceneResult]) -> (Value, String) {
    let n = results.len().max(1) as f64;
    let outcome = |r: &SceneResult| f64::from(u8::from(r.final_correct));
    let accuracy = results.iter().map(outcome).sum::<f64>() / n;
    let brier = results
        .iter()
        .map(|r| (r.confidence - outcome(r)).powi(2))
        .sum::<f64>()
        / n;
    let constant = accuracy * (1.0 - accuracy);
    let mut rows = String::new();
    let mut bins = Vec::new();
    for k in 0..4 {
        let (low, high) = (0.25 * k as f64, 0.25 * (k + 1) as f64);
        let members: Vec<&SceneResult> = results
            .iter()
            .filter(|r| {
                r.confidence >= low && (r.confidence < high || (k == 3 && r.confidence <= high))
            })
            .collect();
        let m = members.len();
        let mean = |f: &dyn Fn(&SceneResult) -> f64| {
            members.iter().map(|r| f(r)).sum::<f64>() / m.max(1) as f64
        };
        let (confidence, right) = (mean(&|r| r.confidence), mean(&outcome));
        let _ = write!(
            rows,
            " {} |",
            if m == 0 {
                "–".to_string()
            } else {
                format!("{m}: {confidence:.2} → {right:.2}")
            }
        );
        bins.push(json!({"from": low, "to": high, "scenes": m, "mean_confidence": confidence, "accuracy": right}));
    }
    (
        json!({"brier": brier, "constant_brier": constant, "bins": bins}),
        format!("{brier:.3} | {constant:.3} |{rows}"),
    )
}

/// The states ranked by R summed over both views of every look (each state
/// once, its better depth mirror), best first.
fn ranking(estimate: &StateEstimate) -> Vec<usize> {
    let mut summed: BTreeMap<usize, BTreeMap<Mirror, f64>> = BTreeMap::new();
    for view in estimate
        .views
        .iter()
        .chain(estimate.further_looks.iter().flatten())
    {
        for c in &view.candidates {
            *summed
                .entry(c.index)
                .or_default()
                .entry(c.mirror)
                .or_insert(0.0) += c.r;
        }
    }
    let mut scores: Vec<(usize, f64)> = summed
        .into_iter()
        .map(|(i, by_mirror)| (i, by_mirror.values().copied().fold(f64::MIN, f64::max)))
        .collect();
    scores.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    scores.into_iter().map(|(i, _)| i).collect()
}

/// What the vision module gets of one scene, and where it came from.
struct SceneInputs {
    observation: Observation,
    /// The further look: the garment turned by [`LOOK_TURN_DEG`].
    further: Vec<Observation>,
    /// The garment as a tape measure gives it.
    garment_known: GarmentSpec,
    /// The cloth's coarse nodes in the world (the truth, for the shape error).
    truth_nodes: Vec<Point3>,
    /// The simulated scene and its further look, when simulated in this run.
    scene: Option<(Scene, Look)>,
    /// The scene's folder, when it is on disk.
    dir: Option<std::path::PathBuf>,
}

/// Reads the inputs of a scene folder written by `write_scene`.
fn read_scene_inputs(dir: &Path) -> Result<SceneInputs, String> {
    let folder = drape_scenes::read_scene(dir).map_err(|e| e.to_string())?;
    Ok(SceneInputs {
        further: folder.further,
        observation: folder.look,
        garment_known: folder.garment_known,
        truth_nodes: folder.truth.nodes,
        scene: None,
        dir: Some(dir.to_path_buf()),
    })
}

/// Copies the files of scene folder `from` into `to`, and with
/// `with_looks` those of its further looks' folders.
fn copy_scene(from: &Path, to: &Path, with_looks: bool) -> std::io::Result<()> {
    std::fs::create_dir_all(to)?;
    for entry in std::fs::read_dir(from)? {
        let entry = entry?;
        let kind = entry.file_type()?;
        if kind.is_file() {
            std::fs::copy(entry.path(), to.join(entry.file_name()))?;
        } else if with_looks
            && kind.is_dir()
            && entry.file_name().to_string_lossy().starts_with("look_")
        {
            copy_scene(&entry.path(), &to.join(entry.file_name()), false)?;
        }
    }
    Ok(())
}

/// Whether the scene folder `dir` has this run's turned look: a `look_2`
/// whose grip is the first look's turned by [`LOOK_TURN_DEG`] about the
/// vertical through the held point.
fn look_is_current(dir: &Path) -> bool {
    let grip = |d: &Path| drape_io::pose::read_pose(d.join("grip.json")).ok();
    let (Some(first), Some(turned)) = (grip(dir), grip(&drape_io::look::look_dir(dir, 2))) else {
        return false;
    };
    let turn = Rotation::from_axis_angle(&Vector3::z_axis(), LOOK_TURN_DEG.to_radians());
    let expected = Pose::rotation_wrt_point(turn, Point3::from(first.translation.vector)) * first;
    (expected.translation.vector - turned.translation.vector).norm() < 1e-9
        && expected.rotation.angle_to(&turned.rotation) < 1e-9
}

fn rgb_image(view: &View) -> RgbImage {
    RgbImage::from_raw(view.width as u32, view.height as u32, view.rgb.clone())
        .expect("a rendered view has width × height × 3 bytes")
}

fn observation(scene: &Scene) -> Result<Observation, ObservationError> {
    look_of(&scene.views, &scene.rig, scene.world_from_grip)
}

/// The look a robot gets of rendered `views`: their images alone.
fn look_of(
    views: &[View; 2],
    rig: &StereoRig,
    world_from_grip: Pose,
) -> Result<Observation, ObservationError> {
    Observation::new(
        views.each_ref().map(rgb_image),
        rig.clone(),
        world_from_grip,
    )
}

/// One way of running the estimator on a scene.
struct Run {
    procedure: Procedure,
    /// Its name in the report and the figures' key.
    label: &'static str,
    /// How many looks it is given: the first, or also the turned one.
    looks: usize,
}

/// The runs compared, in report order: the extended procedure (whose
/// figures are the protocol's keys), the paper's, and the extended one with
/// a second look at the garment turned by [`LOOK_TURN_DEG`].
const RUNS: [Run; 3] = [
    Run {
        procedure: Procedure::Extended,
        label: "extended",
        looks: 1,
    },
    Run {
        procedure: Procedure::Paper,
        label: "paper",
        looks: 1,
    },
    Run {
        procedure: Procedure::Extended,
        label: "two_looks",
        looks: 2,
    },
];

/// Scores one estimate of a scene held at `hold`.
fn score(hold: HoldSpec, set: &PredictionSet, result: &StateEstimate, seconds: f64) -> SceneResult {
    let ranked = ranking(result);
    let first = ranked.first().map(|&i| &set.states[i].held);
    let final_held = result.decision.chosen.as_ref().map(|c| &c.held);
    SceneResult {
        hold,
        truth_state: state_of(&hold),
        first: first.copied(),
        final_state: final_held.copied(),
        rank_of_truth: ranked
            .iter()
            .position(|&i| correct(&hold, Some(&set.states[i].held)))
            .map(|r| r + 1),
        first_correct: correct(&hold, first),
        final_correct: correct(&hold, final_held),
        confidence: result.decision.confidence,
        seconds,
        shape_error_m: f64::NAN,
    }
}

/// Runs `procedure` on the observation of a scene held at `hold` and scores
/// it (timed), with the true state's shape error given: the estimator, the
/// looks it was given, its estimate and the score.
fn estimate_scored(
    hold: HoldSpec,
    observation: &Observation,
    further: &[Observation],
    set: &PredictionSet,
    known: &GarmentModel,
    procedure: Procedure,
    shape_error_m: f64,
) -> Result<(Estimator, Vec<Observation>, StateEstimate, SceneResult), drape_estimate::EstimateError>
{
    let params = EstimateParams {
        procedure,
        ..Default::default()
    };
    let mut estimator = Estimator::new(set.clone(), known.clone(), params)?;
    let looks: Vec<Observation> = std::iter::once(observation)
        .chain(further)
        .cloned()
        .collect();
    let start = std::time::Instant::now();
    let result = estimator.estimate(&looks)?;
    let scored = SceneResult {
        shape_error_m,
        ..score(hold, set, &result, start.elapsed().as_secs_f64())
    };
    Ok((estimator, looks, result, scored))
}

/// The seed of the twin garments' size perturbation.
const TWIN_SEED: u64 = 5000;

/// A prediction model the estimator is also run with (`--ceiling`), from
/// the twin garment.
struct OtherModel {
    /// The key in `bench.json`.
    key: &'static str,
    /// How the report names it.
    label: String,
    /// How its shapes are made.
    shapes: OtherShapes,
    /// Its cache file in a material's scene folder.
    cache_file: &'static str,
}

/// How an [`OtherModel`]'s shapes are made.
#[derive(Clone, Debug)]
enum OtherShapes {
    /// The twin held in a cell of these parameters, one shape per hold.
    Twin(Box<WorldParams>),
    /// The cloth prediction model of the twin, as `drape estimate --model
    /// cloth` computes it for a garment file.
    ClothModel,
}

/// The ceiling (the cell's own mesh) and the cloth prediction model.
fn other_models(cell: &WorldParams) -> [OtherModel; 2] {
    [
        OtherModel {
            key: "ceiling",
            label: "Ceiling: the estimator given the cloth's own shapes, from a twin garment whose true \
                    sizes are off by up to ±3 %, instead of the spring model's"
                .into(),
            shapes: OtherShapes::Twin(Box::new(*cell)),
            cache_file: "twins.json",
        },
        OtherModel {
            key: "cloth_model",
            label: format!(
                "Cloth prediction model of the same twin's garment file: the garment and {} variants \
                 of sizes within ±{} %, each at a {} cm mesh (the cell's is {} cm)",
                CLOTH_MODEL_VARIANTS - 1,
                CLOTH_MODEL_SIZE_SPREAD * 100.0,
                CLOTH_MODEL_EDGE_M * 100.0,
                cell.edge_m * 100.0
            ),
            shapes: OtherShapes::ClothModel,
            cache_file: "cloth_model.json",
        },
    ]
}

/// The twin garment of `spec`: its sizes perturbed by up to `size_error`,
/// seeded by [`TWIN_SEED`].
pub(crate) fn twin_of(spec: &GarmentSpec, size_error: f64) -> Result<GarmentSpec, String> {
    spec.perturbed(size_error, TWIN_SEED)
        .map_err(|e| e.to_string())
}

/// The cloth prediction model's set of `garment`, read from the prediction
/// file `cache` when it is there and of that garment, else computed (and
/// written there when given).
fn cloth_model_set(
    garment: &GarmentSpec,
    holds: usize,
    cache: Option<&Path>,
) -> Result<PredictionSet, String> {
    if let Some(path) = cache.filter(|p| p.exists()) {
        // The garment's, and with a share per state (an older file's
        // states count 1 each).
        let shares = |set: &PredictionSet| set.states.iter().map(|s| s.share).sum::<f64>();
        if let Ok(set) = drape_io::prediction::read_prediction(path)
            && set.garment == *garment
            && (shares(&set) - holds as f64).abs() < 1e-6
        {
            return Ok(set);
        }
    }
    let cloth = drape_world::hanging_shapes_at(CLOTH_MODEL_EDGE_M);
    let set = Predictor::from(PredictionModel::Cloth)
        .predict(garment, Holds::NodesAndMidpoints, &cloth)
        .map_err(|e| e.to_string())?;
    if let Some(path) = cache {
        std::fs::create_dir_all(path.parent().unwrap_or(Path::new(".")))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        drape_io::prediction::write_prediction(path, &set).map_err(|e| e.to_string())?;
    }
    Ok(set)
}

/// The results of one material: per run (in [`RUNS`] order) the
/// scenes, and, when asked, the same for each of [`other_models`] (whose
/// shape errors are theirs).
struct MaterialResults {
    per_procedure: Vec<Vec<SceneResult>>,
    others: Vec<(OtherModel, Vec<Vec<SceneResult>>)>,
}

/// The twin garment of `spec` (its sizes perturbed by up to `size_error`,
/// seeded by [`TWIN_SEED`]) held at each of `holds` in a cell of `world`:
/// per hold its coarse nodes and its dense surface in its grip frame. Cached
/// in the file `cache` when given (`drape_io::twins`); a file of another
/// (older) format or of another twin's sizes, or none, is recomputed.
fn twin_shapes(
    spec: &GarmentSpec,
    holds: &[HoldSpec],
    world: &WorldParams,
    size_error: f64,
    cache: Option<&Path>,
) -> Result<Vec<(Vec<Point3>, Surface)>, String> {
    let twin = twin_of(spec, size_error)?;
    let sizes: BTreeMap<String, f64> = (twin.sizes.iter())
        .map(|(k, v)| (k.to_string(), v))
        .collect();
    let cached = match cache.map(twins::read_twins) {
        Some(Err(e)) if !twins::is_other_version(&e) => return Err(e.to_string()),
        Some(read) => read.ok(),
        None => None,
    };
    // A file of another twin (the garment's defaults changed) is made again.
    let twins = match cached.filter(|twins| twins.sizes == sizes) {
        Some(twins) => twins,
        None => {
            let model = GarmentModel::build(&twin).map_err(|e| e.to_string())?;
            let hung = drape_world::hanging_shapes(&model, holds, world)
                .map_err(|e| format!("twin: {e}"))?;
            let twins = TwinShapes {
                sizes,
                triangles: hung.triangles,
                shapes: holds
                    .iter()
                    .zip(hung.shapes)
                    .map(|(held, shape)| TwinShape {
                        held: *held,
                        nodes: shape.nodes,
                        vertices: shape.vertices,
                    })
                    .collect(),
            };
            if let Some(path) = cache {
                twins::write_twins(path, &twins).map_err(|e| e.to_string())?;
            }
            twins
        }
    };
    holds
        .iter()
        .map(|held| {
            let shape = twins.at(held).ok_or_else(|| {
                let file = cache.map_or("twins".into(), |path| path.display().to_string());
                format!("{file}: no shape held at {held}")
            })?;
            Ok((
                shape.nodes.clone(),
                Surface {
                    vertices: shape.vertices.clone(),
                    triangles: twins.triangles.clone(),
                },
            ))
        })
        .collect()
}

/// The ceiling's prediction set for the measured garment `garment`: one
/// state per hold, the twin's shape there (its coarse nodes, and its dense
/// surface when given), with the whole of its hold's prior. Nothing of the
/// spring model's set is in it: a spring model's further shapes of a hold
/// (its other lifts, a middle-line hold's other fold) would compete with
/// the twin's, and their shares would lower the twin's prior.
pub fn ceiling_set(
    garment: &GarmentSpec,
    twins: impl IntoIterator<Item = (HoldSpec, Vec<Point3>, Option<Surface>)>,
) -> PredictionSet {
    PredictionSet {
        garment: garment.clone(),
        states: (twins.into_iter())
            .map(|(held, nodes, surface)| PredictedState {
                held,
                nodes,
                surface,
                share: 1.0,
                // The cell settled it; the twins keep no solve record.
                diagnostics: SolveDiagnostics {
                    iterations: 0,
                    final_iterations: 0,
                    residual_relative: 0.0,
                    converged: true,
                },
            })
            .collect(),
    }
}

/// The default pullover in `material`, and its holds: every node, then
/// every adjacent-node midpoint.
pub fn pullover_holds(material: Material) -> Result<(GarmentSpec, Vec<HoldSpec>), String> {
    let spec = GarmentSpec {
        material,
        ..GarmentSpec::with_defaults(Style::Pullover)
    };
    let model = GarmentModel::build(&spec).map_err(|e| e.to_string())?;
    Ok((spec, hold_specs(&model, Holds::NodesAndMidpoints)))
}

fn run_material(
    material: Material,
    name: &str,
    out: &Path,
    options: &crate::Options,
) -> Result<MaterialResults, BenchError> {
    // Each build's scenes under a root of their own, the sheet's at the top.
    let scenes = options.scenes.as_deref().map(|d| match options.build {
        Build::Sheet => d.to_path_buf(),
        Build::Sewn => d.join("sewn"),
    });
    let (scenes, ceiling) = (scenes.as_deref(), options.ceiling);
    let failed = |reason: String| BenchError::Stage {
        stage: format!("paper/{name}"),
        reason,
    };
    let (spec, holds) = pullover_holds(material).map_err(failed)?;
    // The cell; the predictions of the other models hang from its flat lay.
    let mut scene_params = SceneParams::default();
    scene_params.world.build = options.build;
    let mut results: Vec<Vec<SceneResult>> = RUNS.iter().map(|_| Vec::new()).collect();
    // For the ceiling: each scene's observation, known model and prediction set.
    let mut kept = Vec::new();
    for (k, hold) in holds.iter().enumerate() {
        let seed = 1000 + k as u64;
        let mut lay = scene_params;
        lay.world.ruffle = options.ruffled.then_some(Ruffle {
            amplitude_m: RUFFLE_AMPLITUDE_M,
            seed,
        });
        // Ruffled scenes have folders of their own, so that the two runs do
        // not simulate each other's again.
        let folder = hold.to_string().replace(':', "_");
        let cached = scenes.map(|d| match options.ruffled {
            true => d.join("ruffled").join(name).join(&folder),
            false => d.join(name).join(&folder),
        });
        let start = std::time::Instant::now();
        let inputs = match &cached {
            // A folder without this run's turned look or lay is made again.
            Some(dir)
                if dir.join("truth.json").exists()
                    && look_is_current(dir)
                    && drape_scenes::read_truth(&dir.join("truth.json"))
                        .is_ok_and(|truth| truth.ruffle == lay.world.ruffle) =>
            {
                read_scene_inputs(dir).map_err(|e| failed(format!("{}: {e}", dir.display())))?
            }
            _ => {
                let scene = make_scene(&spec, *hold, &lay, seed)
                    .map_err(|e| failed(format!("{hold}: {e}")))?;
                let look = turned_look(
                    &scene,
                    &scene_params.render,
                    LOOK_TURN_DEG.to_radians(),
                    look_seed(seed, 2),
                );
                if let Some(dir) = &cached {
                    drape_scenes::write_scene(&scene, dir).map_err(|e| failed(e.to_string()))?;
                    drape_scenes::write_look(&look, dir, 2).map_err(|e| failed(e.to_string()))?;
                }
                SceneInputs {
                    further: vec![
                        look_of(&look.views, &look.rig, look.world_from_grip)
                            .map_err(|e| failed(e.to_string()))?,
                    ],
                    observation: observation(&scene).map_err(|e| failed(e.to_string()))?,
                    garment_known: scene.garment_known.clone(),
                    truth_nodes: scene.truth.nodes.clone(),
                    scene: Some((scene, look)),
                    dir: cached.clone(),
                }
            }
        };
        let scene_seconds = start.elapsed().as_secs_f64();
        // The vision module's own garment: the tape-measured sizes.
        let known =
            GarmentModel::build(&inputs.garment_known).map_err(|e| failed(e.to_string()))?;
        let set = (options.predictor)
            .predict(
                &inputs.garment_known,
                Holds::NodesAndMidpoints,
                &drape_predict::no_cloth_simulation,
            )
            .map_err(|e| failed(e.to_string()))?;
        let observation = &inputs.observation;
        // Of the hold's shapes (a hold on the middle line has two folds),
        // the nearest.
        let shape_error_m = set
            .states
            .iter()
            .filter(|s| s.held == *hold)
            .map(|s| s.placed_distance(observation.world_from_grip(), &inputs.truth_nodes))
            .min_by(f64::total_cmp)
            .ok_or_else(|| failed(format!("{hold}: not among the predicted states")))?;
        let mut line = format!(
            "paper/{name} {:>3}/{} {hold:<10} scene {scene_seconds:.1} s shape error {shape_error_m:.3} m",
            k + 1,
            holds.len()
        );
        for (p, run) in RUNS.iter().enumerate() {
            let label = run.label;
            let further = &inputs.further[..run.looks - 1];
            let (estimator, looks, result, scored) = estimate_scored(
                *hold,
                observation,
                further,
                &set,
                &known,
                run.procedure,
                shape_error_m,
            )
            .map_err(|e| failed(format!("{hold}: {e}")))?;
            let _ = write!(
                line,
                " | {label}: first {} final {} rank {}",
                scored.first.map_or("-".into(), |s| s.to_string()),
                scored.final_state.map_or("-".into(), |s| s.to_string()),
                scored.rank_of_truth.map_or("-".into(), |s| s.to_string())
            );
            if !scored.final_correct {
                // The whole scene, so `drape estimate --scene` reruns it, with
                // this run's estimate and its figures.
                let dir = out.join(format!(
                    "failures/{name}/{label}/{}",
                    hold.to_string().replace(':', "_")
                ));
                // With the turned look only where the run had it, so that
                // `drape estimate --scene` reruns this run.
                let with_look = run.looks > 1;
                match (&inputs.scene, &inputs.dir) {
                    (Some((scene, look)), _) => drape_scenes::write_scene(scene, &dir)
                        .and_then(|_| match with_look {
                            true => drape_scenes::write_look(look, &dir, 2),
                            false => Ok(Vec::new()),
                        })
                        .map(|_| ())
                        .map_err(|e| failed(e.to_string()))?,
                    (None, Some(from)) => copy_scene(from, &dir, with_look)
                        .map_err(|e| failed(format!("{}: {e}", dir.display())))?,
                    (None, None) => {}
                }
                let estimate_dir = dir.join("estimate");
                drape_io::estimate::write_estimate(
                    estimate_dir.join("estimate.json"),
                    &result,
                    estimator.timings(),
                    estimator.warnings(),
                    json!({"scene": dir.display().to_string()}),
                )
                .map_err(|e| failed(e.to_string()))?;
                for (file, image) in figures(&looks, &estimator, &result, 6) {
                    drape_io::image::write_png(estimate_dir.join(file), &image)
                        .map_err(|e| failed(e.to_string()))?;
                }
            }
            results[p].push(scored);
        }
        eprintln!("{line}");
        if ceiling {
            kept.push((
                *hold,
                inputs.observation,
                inputs.further,
                inputs.truth_nodes,
                known,
                set,
            ));
        }
    }
    let mut others = Vec::new();
    let to_run = if ceiling {
        Vec::from(other_models(&scene_params.world))
    } else {
        Vec::new()
    };
    for other in to_run {
        let cache = scenes.map(|d| d.join(name).join(other.cache_file));
        // The twin's shapes, set into each scene's spring-model set (the
        // ceiling), or one set for every scene (the cloth model).
        let (twins, cloth_set) = match &other.shapes {
            OtherShapes::Twin(world) => (
                twin_shapes(
                    &spec,
                    &holds,
                    world,
                    scene_params.size_error,
                    cache.as_deref(),
                )
                .map_err(failed)?,
                None,
            ),
            OtherShapes::ClothModel => {
                let twin = twin_of(&spec, scene_params.size_error).map_err(failed)?;
                (
                    Vec::new(),
                    Some(cloth_model_set(&twin, holds.len(), cache.as_deref()).map_err(failed)?),
                )
            }
        };
        let mut per_procedure: Vec<Vec<SceneResult>> = RUNS.iter().map(|_| Vec::new()).collect();
        for (hold, observation, further, truth_nodes, known, set) in &kept {
            let ceiling;
            let twin_set = match &cloth_set {
                Some(set) => set,
                None => {
                    let shapes = holds.iter().zip(&twins);
                    ceiling = ceiling_set(
                        &set.garment,
                        shapes.map(|(h, (nodes, surface))| {
                            (*h, nodes.clone(), Some(surface.clone()))
                        }),
                    );
                    &ceiling
                }
            };
            let shape_error_m = twin_set
                .states
                .iter()
                .find(|s| s.held == *hold)
                .map_or(f64::NAN, |state| {
                    state.placed_distance(observation.world_from_grip(), truth_nodes)
                });
            let mut line = format!(
                "paper/{name} {} {hold:<10} shape error {shape_error_m:.3} m",
                other.key
            );
            for (run, results) in RUNS.iter().zip(per_procedure.iter_mut()) {
                let (_, _, _, scored) = estimate_scored(
                    *hold,
                    observation,
                    &further[..run.looks - 1],
                    twin_set,
                    known,
                    run.procedure,
                    shape_error_m,
                )
                .map_err(|e| failed(format!("{} {hold}: {e}", other.key)))?;
                let _ = write!(
                    line,
                    " | {}: final {}",
                    run.label,
                    scored.final_state.map_or("-".into(), |s| s.to_string())
                );
                results.push(scored);
            }
            eprintln!("{line}");
        }
        others.push((other, per_procedure));
    }
    Ok(MaterialResults {
        per_procedure: results,
        others,
    })
}

/// Counts of (true state, final state) over `results`: rows 1–20 are the
/// true state's node, columns 1–20 the final state's node and column 0 no
/// decision.
fn confusion(results: &[SceneResult]) -> Vec<Vec<usize>> {
    let mut counts = vec![vec![0; 21]; 21];
    for r in results {
        let chosen = r.final_state.as_ref().map_or(0, state_of) as usize;
        counts[r.truth_state as usize][chosen] += 1;
    }
    counts
}

/// The confusion matrix as an SVG grid: a row per true state, a column per
/// final state (and "none"), darker for more scenes, the diagonal outlined.
fn confusion_svg(counts: &[Vec<usize>], title: &str) -> String {
    let cell = 22.0;
    let (left, top) = (40.0, 50.0);
    let size = left + 21.0 * cell + 10.0;
    let most = counts.iter().flatten().copied().max().unwrap_or(1).max(1) as f64;
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{size}\" height=\"{}\" font-family=\"sans-serif\" font-size=\"10\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{left}\" y=\"14\" font-size=\"12\" font-weight=\"bold\">{title}</text>\n\
         <text x=\"{left}\" y=\"28\">columns: final state (— = none); rows: true state</text>\n",
        top + 20.0 * cell + 10.0
    );
    // Column 0 ("none") is drawn last, at the right.
    let column_x = |c: usize| left + if c == 0 { 20.0 } else { c as f64 - 1.0 } * cell;
    for c in 0..21 {
        let label = if c == 0 {
            "—".to_string()
        } else {
            c.to_string()
        };
        let _ = writeln!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{label}</text>",
            column_x(c) + cell / 2.0,
            top - 4.0
        );
    }
    for (row, counts) in counts.iter().enumerate().skip(1) {
        let y = top + (row - 1) as f64 * cell;
        let _ = writeln!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{row}</text>",
            left - 4.0,
            y + cell * 0.65
        );
        for (c, &n) in counts.iter().enumerate() {
            let x = column_x(c);
            let shade = 255.0 - 200.0 * n as f64 / most;
            let stroke = if c == row { "#c03030" } else { "#dddddd" };
            let _ = writeln!(
                svg,
                "<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{cell}\" height=\"{cell}\" fill=\"rgb({shade:.0},{shade:.0},255)\" stroke=\"{stroke}\"/>"
            );
            if n > 0 {
                let _ = writeln!(
                    svg,
                    "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{n}</text>",
                    x + cell / 2.0,
                    y + cell * 0.65
                );
            }
        }
    }
    svg.push_str("</svg>\n");
    svg
}

fn figures_of(results: &[SceneResult]) -> Value {
    let (n, first, last) = tally(results);
    let (nodes, midpoints) = by_hold_kind(results);
    let kind = |kind: &[&SceneResult]| {
        let right = |f: fn(&SceneResult) -> bool| kind.iter().filter(|r| f(r)).count();
        json!({
            "first_priority": right(|r| r.first_correct),
            "final": right(|r| r.final_correct),
            "total": kind.len(),
        })
    };
    json!({
        "first_priority": {"correct": first, "total": n},
        "final": {"correct": last, "total": n},
        "by_hold_kind": {"nodes": kind(&nodes), "midpoints": kind(&midpoints)},
        "scenes": results.iter().map(|r| json!({
            "hold": r.hold.to_string(),
            "truth_state": r.truth_state,
            "first": r.first.as_ref().map(state_of),
            "final": r.final_state.as_ref().map(state_of),
            "first_hold": r.first.map(|h| h.to_string()),
            "final_hold": r.final_state.map(|h| h.to_string()),
            "rank_of_truth": r.rank_of_truth,
            "confidence": r.confidence,
            "estimate_s": r.seconds,
            "shape_error_m": r.shape_error_m,
        })).collect::<Vec<_>>(),
        "shape_error_m": quantiles_json(&shape_errors(results)),
        "confusion": {
            "rows": "true state (node 1-20)",
            "columns": "final state (0 = no decision, then node 1-20)",
            "counts": confusion(results),
        },
    })
}

/// The scenes held at a node, and those held between two.
fn by_hold_kind(results: &[SceneResult]) -> (Vec<&SceneResult>, Vec<&SceneResult>) {
    results
        .iter()
        .partition(|r| matches!(r.hold, HoldSpec::Node(_)))
}

/// `right/total` of the final decisions at nodes and at midpoints.
fn by_hold_kind_text(results: &[SceneResult]) -> String {
    let (nodes, midpoints) = by_hold_kind(results);
    let right = |kind: &[&SceneResult]| kind.iter().filter(|r| r.final_correct).count();
    format!(
        "held at a node {}/{}, between two {}/{}",
        right(&nodes),
        nodes.len(),
        right(&midpoints),
        midpoints.len()
    )
}

/// Scenes, right at first priority, right at the end.
fn tally(results: &[SceneResult]) -> (usize, usize, usize) {
    let count = |f: fn(&SceneResult) -> bool| results.iter().filter(|r| f(r)).count();
    (
        results.len(),
        count(|r| r.first_correct),
        count(|r| r.final_correct),
    )
}

/// The scenes' shape errors.
fn shape_errors(results: &[SceneResult]) -> Vec<f64> {
    results.iter().map(|r| r.shape_error_m).collect()
}

/// The `q` quantile (nearest rank) of `values`.
fn quantile(values: &[f64], q: f64) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len().max(1));
    sorted.get(rank - 1).copied().unwrap_or(f64::NAN)
}

/// Median and 90th percentile, for bench.json.
fn quantiles_json(values: &[f64]) -> Value {
    json!({"median": quantile(values, 0.5), "p90": quantile(values, 0.9)})
}

/// Median and 90th percentile of the shape errors (the same for every
/// procedure, so the first one's), for report.md.
fn shape_error_text(per_procedure: &[Vec<SceneResult>]) -> String {
    let errors = per_procedure
        .first()
        .map_or(Vec::new(), |r| shape_errors(r));
    format!(
        "median {:.3} m, 90th percentile {:.3} m",
        quantile(&errors, 0.5),
        quantile(&errors, 0.9)
    )
}

/// `k/n first, m/n final`, for report.md and the summary line.
fn counts_text(results: &[SceneResult]) -> String {
    let (n, first, last) = tally(results);
    format!("{first}/{n} first, {last}/{n} final")
}

/// Runs the protocol: both materials, the extended procedure (whose figures
/// are the protocol's keys), the paper's (under `paper_procedure`) and the
/// extended one with the turned look (under `two_looks`).
pub fn run(out: &Path, options: &crate::Options) -> Result<Outcome, BenchError> {
    let mut figures = serde_json::Map::new();
    figures.insert("ruffled".into(), Value::Bool(options.ruffled));
    figures.insert("build".into(), Value::String(options.build.to_string()));
    let mut report = format!(
        "The cell's garment: {}.\n\n",
        match options.build {
            Build::Sheet => "one sheet cut to the pullover's outline (`--build sheet`)",
            Build::Sewn =>
                "a front and a back sewn at the sides, shoulders and sleeves (`--build sewn`); \
                 the cloth prediction model stays one sheet",
        }
    );
    if options.ruffled {
        let _ = writeln!(
            report,
            "Held out (`--ruffle`): before each hold the garment lay ruffled on the table, so it hangs in \
             other shapes than those the defaults were tuned on.\n"
        );
    }
    let _ = writeln!(
        report,
        "Holds: every node and every adjacent-node midpoint of the default pullover, one world scene each \
         (a midpoint counts as correct when either end node is chosen, and a midpoint state for a hold at \
         either of its end nodes).\n\n\
         | material | procedure | first priority | final | paper: first | paper: final |\n|---|---|---|---|---|---|"
    );
    let mut summary = Vec::new();
    let mut shape_error_lines = Vec::new();
    // Per other model: its label and the lines of its paragraph.
    let mut others_text: Vec<(String, Vec<String>)> = Vec::new();
    let mut failures = String::new();
    let mut calibration_lines = Vec::new();
    let mut kind_lines = Vec::new();
    let pct = |k: usize, n: usize| 100.0 * k as f64 / n.max(1) as f64;
    for (material, name) in [(Material::stiff(), "stiff"), (Material::soft(), "soft")] {
        let MaterialResults {
            per_procedure,
            others,
        } = run_material(material, name, out, options)?;
        shape_error_lines.push(format!("{name}: {}", shape_error_text(&per_procedure)));
        let mut entry = serde_json::Map::new();
        for (run, results) in RUNS.iter().zip(&per_procedure) {
            let label = run.label;
            let (n, first, last) = tally(results);
            let _ = writeln!(
                report,
                "| {name} | {label} | {first}/{n} ({:.0} %) | {last}/{n} ({:.0} %) | {}/{} ({:.0} %) | {}/{} ({:.0} %) |",
                pct(first, n),
                pct(last, n),
                PAPER.1,
                PAPER.0,
                pct(PAPER.1, PAPER.0),
                PAPER.2,
                PAPER.0,
                pct(PAPER.2, PAPER.0)
            );
            let value = figures_of(results);
            let svg_name = format!("confusion_{name}_{label}.svg");
            crate::write(
                out,
                &svg_name,
                &confusion_svg(
                    &confusion(results),
                    &format!("{name}, {label} procedure: final state against true state"),
                ),
            )?;
            if label == "extended" {
                summary.push(format!("{name} {}", counts_text(results)));
                kind_lines.push(format!("{name}: {}", by_hold_kind_text(results)));
                let (calibrated, text) = calibration(results);
                entry.insert("calibration".into(), calibrated);
                calibration_lines.push(format!("| {name} | {text}"));
                let _ = writeln!(
                    failures,
                    "\n### Wrong final states, {name}, extended procedure\n\n| hold | truth | first | final | rank of truth |\n|---|---|---|---|---|"
                );
                for r in results.iter().filter(|r| !r.final_correct) {
                    let _ = writeln!(
                        failures,
                        "| {} | {} | {} | {} | {} |",
                        r.hold,
                        r.truth_state,
                        r.first.map_or("-".into(), |s| s.to_string()),
                        r.final_state.map_or("none".into(), |s| s.to_string()),
                        r.rank_of_truth.map_or("-".into(), |s| s.to_string())
                    );
                }
                if let Value::Object(map) = value {
                    entry.extend(map);
                }
            } else if run.procedure == Procedure::Paper {
                entry.insert("paper_procedure".into(), value);
            } else {
                entry.insert(label.into(), value);
            }
        }
        for (k, (other, results_of)) in others.iter().enumerate() {
            if others_text.len() <= k {
                others_text.push((other.label.clone(), Vec::new()));
            }
            let lines = &mut others_text[k].1;
            lines.push(format!(
                "{name}, its shape error: {}",
                shape_error_text(results_of)
            ));
            let mut by_procedure = serde_json::Map::new();
            for (run, results) in RUNS.iter().zip(results_of) {
                lines.push(format!("{name}, {}: {}", run.label, counts_text(results)));
                by_procedure.insert(run.label.into(), figures_of(results));
            }
            entry.insert(other.key.into(), Value::Object(by_procedure));
        }
        figures.insert(name.into(), Value::Object(entry));
    }
    let _ = writeln!(
        report,
        "\nFinal decisions of the extended procedure by where the garment is held: {}.",
        kind_lines.join("; ")
    );
    let _ = writeln!(
        report,
        "\nShape error of the true state's predicted shape against the cloth (RMS over the model's nodes, \
         placed at the first gripper, the better depth mirror): {}.",
        shape_error_lines.join("; ")
    );
    let _ = writeln!(
        report,
        "\nThe extended procedure's confidence against how often its final decision is right: the Brier \
         score (0 is perfect) beside a constant guess of the accuracy's, and per confidence range the \
         scenes, their mean confidence → the share right.\n\n\
         | material | Brier | constant | 0–0.25 | 0.25–0.5 | 0.5–0.75 | 0.75–1 |\n|---|---|---|---|---|---|---|\n{}",
        calibration_lines.join("\n")
    );
    for (label, lines) in &others_text {
        let _ = writeln!(report, "\n{label}: {}.", lines.join("; "));
    }
    report.push_str(&failures);
    let _ = writeln!(
        report,
        "\nImages and estimate.json of every wrong final state: `failures/<material>/<procedure>/<hold>/`. \
         Confusion figures (final state against true state): `confusion_<material>_<procedure>.svg`."
    );
    Ok(Outcome {
        figures: Value::Object(figures),
        report_md: report,
        summary: format!("paper: {}", summary.join("; ")),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hold(s: &str) -> HoldSpec {
        s.parse().unwrap()
    }

    /// A fresh scratch folder named after `name`, removed with everything
    /// in it when the value returned is dropped.
    fn temp_dir(name: &str) -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix(&format!("drape-bench-{name}-"))
            .tempdir()
            .unwrap()
    }

    /// A towel in a cell with a 5 cm mesh: quick to simulate.
    fn coarse_towel_cell() -> (GarmentSpec, SceneParams) {
        let params = SceneParams {
            world: drape_world::WorldParams {
                edge_m: 0.05,
                ..Default::default()
            },
            ..SceneParams::default()
        };
        (GarmentSpec::with_defaults(Style::Towel), params)
    }

    #[test]
    fn a_state_within_half_an_edge_is_correct_and_no_decision_is_not() {
        assert!(correct(&hold("mid:3-6"), Some(&hold("node:3"))));
        assert!(!correct(&hold("mid:3-6"), Some(&hold("mid:3-17"))));
        assert!(!correct(&hold("node:3"), None));
    }

    #[test]
    fn the_shape_error_is_the_rms_node_distance_of_the_better_depth_mirror() {
        let nodes = vec![
            Point3::new(0.1, 0.2, 0.3),
            Point3::new(-0.2, -0.1, 0.5),
            Point3::new(0.0, 0.3, 0.9),
        ];
        let state = drape_predict::PredictedState {
            held: hold("node:1"),
            nodes: nodes.clone(),
            surface: None,
            share: 1.0,
            diagnostics: drape_physics::spring_model::SolveDiagnostics {
                iterations: 0,
                final_iterations: 0,
                residual_relative: 0.0,
                converged: true,
            },
        };
        let grip = Pose::from_parts(
            drape_geom::Vector3::new(0.5, -0.2, 1.4).into(),
            drape_geom::Rotation::from_euler_angles(0.3, -0.2, 1.1),
        );
        let exact = state.place(&grip, Mirror::AsSimulated);
        assert!(state.placed_distance(&grip, &exact) < 1e-12);
        // The depth mirror is as good as the shape itself.
        let depth_mirror = state.place(&grip, Mirror::DepthMirror);
        assert!(state.placed_distance(&grip, &depth_mirror) < 1e-12);
        // Every node 3 cm off: 3 cm.
        let off: Vec<Point3> = exact
            .iter()
            .map(|p| p + drape_geom::Vector3::new(0.0, 0.03, 0.0))
            .collect();
        assert!((state.placed_distance(&grip, &off) - 0.03).abs() < 1e-12);
    }

    #[test]
    fn the_confusion_matrix_counts_every_scene_once() {
        let scene = |t: &str, f: Option<&str>| SceneResult {
            hold: hold(t),
            truth_state: state_of(&hold(t)),
            first: None,
            final_state: f.map(hold),
            rank_of_truth: None,
            first_correct: false,
            final_correct: false,
            confidence: 0.0,
            seconds: 0.0,
            shape_error_m: 0.0,
        };
        let counts = confusion(&[
            scene("node:3", Some("node:3")),
            scene("mid:3-6", Some("node:17")),
            scene("node:5", None),
        ]);
        assert_eq!(counts[3][3], 1);
        assert_eq!(counts[3][17], 1);
        assert_eq!(counts[5][0], 1);
        assert_eq!(counts.iter().flatten().sum::<usize>(), 3);
        let svg = confusion_svg(&counts, "t");
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    }

    #[test]
    fn a_twin_hangs_from_its_held_node_and_its_cache_reads_back() {
        let (spec, params) = coarse_towel_cell();
        let holds = [hold("node:1"), hold("node:3")];
        let tmp = temp_dir("twin");
        let dir = tmp.path();
        let file = dir.join("twins.json");
        let shapes =
            twin_shapes(&spec, &holds, &params.world, params.size_error, Some(&file)).unwrap();
        assert_eq!(shapes.len(), 2);
        for ((nodes, surface), node) in shapes.iter().zip([0, 2]) {
            // The held node is between the jaws, at the grip's origin; the
            // rest hangs below it (+Z down), the dense surface with it.
            assert!(nodes[node].coords.norm() < 1e-6, "{:?}", nodes[node]);
            for points in [nodes, &surface.vertices] {
                assert!(points.iter().all(|p| p.z > -0.05));
                assert!(points.iter().any(|p| p.z > 0.3));
            }
            assert!(surface.vertices.len() > nodes.len());
        }
        let cached =
            twin_shapes(&spec, &holds, &params.world, params.size_error, Some(&file)).unwrap();
        assert_eq!(cached, shapes);
    }

    #[test]
    fn the_ceiling_set_is_the_twins_alone_one_state_per_hold_with_its_whole_prior() {
        let (spec, holds) = pullover_holds(Material::stiff()).unwrap();
        // The spring model's set has further shapes at some holds (lifts,
        // a middle-line hold's other fold), so it has more states than holds.
        let spring = Predictor::default()
            .predict(
                &spec,
                Holds::NodesAndMidpoints,
                &drape_predict::no_cloth_simulation,
            )
            .unwrap();
        assert!(spring.states.len() > holds.len());
        let twins: Vec<(Vec<Point3>, Surface)> = (0..holds.len())
            .map(|k| {
                let nodes = vec![Point3::new(k as f64, 0.0, 0.0); 20];
                let surface = Surface {
                    vertices: nodes.clone(),
                    triangles: Vec::new(),
                };
                (nodes, surface)
            })
            .collect();
        let set = ceiling_set(
            &spring.garment,
            holds
                .iter()
                .zip(&twins)
                .map(|(h, (n, s))| (*h, n.clone(), Some(s.clone()))),
        );
        assert_eq!(set.garment, spring.garment);
        assert_eq!(set.states.len(), holds.len());
        for ((state, held), (nodes, surface)) in set.states.iter().zip(&holds).zip(&twins) {
            assert_eq!(state.held, *held);
            assert_eq!(&state.nodes, nodes);
            assert_eq!(state.surface.as_ref(), Some(surface));
            assert_eq!(state.share, 1.0);
        }
    }

    #[test]
    fn a_saved_scene_reads_back_as_the_same_inputs() {
        let (spec, params) = coarse_towel_cell();
        let scene = make_scene(&spec, hold("node:1"), &params, 7).unwrap();
        let tmp = temp_dir("scene");
        let dir = tmp.path();
        drape_scenes::write_scene(&scene, &dir.join("saved")).unwrap();
        let read = read_scene_inputs(&dir.join("saved")).unwrap();
        assert_eq!(read.truth_nodes, scene.truth.nodes);
        let direct = observation(&scene).unwrap();
        assert_eq!(read.observation.images(), direct.images());
        assert_eq!(read.garment_known, scene.garment_known);
        let (a, b) = (read.observation.world_from_grip(), direct.world_from_grip());
        assert!((a.translation.vector - b.translation.vector).norm() < 1e-9);
        assert!(a.rotation.angle_to(&b.rotation) < 1e-9);
        // The held point, which every scene keeps in view.
        let held = drape_geom::Point3::from(b.translation.vector);
        let project = |rig: &drape_camera::StereoRig| rig.left().project_in_image(&held);
        let (p, q) = (project(read.observation.rig()), project(direct.rig()));
        assert!((p.unwrap() - q.unwrap()).norm() < 1e-6);
        // Without its turned look, or with a look at another turn, the
        // folder is not this run's.
        let saved = dir.join("saved");
        assert!(!look_is_current(&saved));
        let look_at = |degrees: f64| turned_look(&scene, &params.render, degrees.to_radians(), 1);
        drape_scenes::write_look(&look_at(LOOK_TURN_DEG + 10.0), &saved, 2).unwrap();
        assert!(!look_is_current(&saved));
        drape_scenes::write_look(&look_at(LOOK_TURN_DEG), &saved, 2).unwrap();
        assert!(look_is_current(&saved));
        let read = read_scene_inputs(&saved).unwrap();
        assert_eq!(read.further.len(), 1);
        assert_eq!(
            *read.further[0].images(),
            look_at(LOOK_TURN_DEG).views.each_ref().map(rgb_image)
        );
        // A held-out run reads only scenes laid in its ruffle, and others
        // only flat ones.
        assert_eq!(
            drape_scenes::read_truth(&saved.join("truth.json"))
                .unwrap()
                .ruffle,
            None
        );
        let mut lay = params;
        lay.world.ruffle = Some(Ruffle {
            amplitude_m: RUFFLE_AMPLITUDE_M,
            seed: 7,
        });
        let ruffled = make_scene(&spec, hold("node:1"), &lay, 7).unwrap();
        drape_scenes::write_scene(&ruffled, &dir.join("ruffled")).unwrap();
        assert_eq!(
            drape_scenes::read_truth(&dir.join("ruffled").join("truth.json"))
                .unwrap()
                .ruffle,
            lay.world.ruffle
        );
        // A failure's folder is the scene's files, and its look's only for a
        // run that had it.
        let names = |d: &Path| {
            let mut n: Vec<_> = std::fs::read_dir(d)
                .unwrap()
                .map(|e| e.unwrap().file_name())
                .collect();
            n.sort();
            n
        };
        copy_scene(&saved, &dir.join("one"), false).unwrap();
        copy_scene(&saved, &dir.join("two"), true).unwrap();
        let files =
            |d: &Path| -> Vec<_> { names(d).into_iter().filter(|n| n != "look_2").collect() };
        assert_eq!(files(&saved), names(&dir.join("one")));
        assert_eq!(names(&saved), names(&dir.join("two")));
        assert_eq!(names(&saved.join("look_2")), names(&dir.join("two/look_2")));
    }
}
