//! One episode in the simulated cell, and the cell's truth's judgement of
//! it: what `drape episode`, `drape demo` and the `episodes` benchmark
//! share.
//!
//! [`run_one`] sets up the cell with the garment held at the first hold,
//! gives the vision module the tape-measured garment and its prediction
//! set, and runs the controller ([`drape_episode::run_episode`]) until it
//! stops, the cell wrapped in a [`JudgedCell`] that keeps aside the truth of
//! each grasp. Then the truth judges the end ([`judge`], the rule itself
//! [`judge_end`]): it succeeded when each gripper holds cloth whose centre
//! lies within 3 cm, in the flat garment, of a different true shoulder, and
//! the grippers are at least 70 % of the flat shoulder distance apart. The
//! controller never sees any of it; this crate sits beside the cell, above
//! the controller, and only the tools that measure the vision module
//! depend on it.

use drape_episode::{BelievedHold, Episode, EpisodeParams, Step, StepData, VisionModule};
use drape_estimate::PointKind;
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec};
use drape_geom::{Point2, Real};
use drape_io::prediction_cache::{cache_dir_from_env, load_prediction};
use drape_predict::cloth_model::CLOTH_MODEL_EDGE_M;
use drape_predict::{PredictionSet, Predictor};
use drape_robot::{Observation, Robot};
use drape_world::cell::Cell;
use drape_world::scene::{SceneParams, SceneTruth, SurfaceTruth};
use drape_world::{Hand, World, WorldError};
use serde::Serialize;

/// A shoulder held within this distance of the true one, flat metres, counts.
pub const SHOULDER_TOLERANCE_M: Real = 0.03;
/// The grippers at least this fraction of the flat shoulder distance apart
/// count as spread.
pub const SPREAD_FRACTION: Real = 0.7;

/// What one gripper holds, by the truth.
#[derive(Clone, Debug, Serialize)]
pub struct HeldTruth {
    /// The gripper.
    pub hand: Hand,
    /// The nearest named part to the held cloth's centre, flat.
    pub nearest_part: String,
    /// Flat distance to it, metres.
    pub part_distance_m: Real,
    /// Flat distance to the left and right shoulder, metres.
    pub shoulder_distance_m: [Real; 2],
}

/// The truth's judgement of an episode's end.
#[derive(Clone, Debug, Serialize)]
pub struct Judgement {
    /// Both shoulders held, spread.
    pub success: bool,
    /// Why it failed; `None` on success.
    pub failure: Option<Failure>,
    /// Per gripper holding.
    pub held: Vec<HeldTruth>,
    /// Distance between the grippers, metres, when both hold.
    pub grippers_apart_m: Option<Real>,
    /// Why it failed, in words; empty on success.
    pub why: String,
}

/// Why an episode's end is not a success, the first that applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// Fewer than two grippers hold the garment.
    NotBothHolding,
    /// Both hold, but not each a different shoulder.
    NotBothShoulders,
    /// Both shoulders held, too close together to be spread.
    NotSpread,
}

/// What gripper `hand` holds, by the truth; `None` when it holds nothing.
pub fn held_truth(world: &World, hand: Hand) -> Option<HeldTruth> {
    let model = &world.garment;
    let uv_of = |name: &str| model.part(name).map(|n| model.nodes[n.index()]);
    let gripper = world.gripper(hand)?;
    let vertices = &gripper.attachment.vertices;
    let n = vertices.len().max(1) as Real;
    let centre = Point2::from(
        vertices
            .iter()
            .fold(drape_geom::Vector2::zeros(), |s, &(v, _)| {
                s + world.mesh.uv[v].coords
            })
            / n,
    );
    let (nearest_part, part_distance_m) = model
        .parts
        .iter()
        .map(|p| {
            (
                p.name.clone(),
                (model.nodes[p.node.index()] - centre).norm(),
            )
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    let to = |name: &str| uv_of(name).map_or(Real::INFINITY, |s| (s - centre).norm());
    Some(HeldTruth {
        hand,
        nearest_part,
        part_distance_m,
        shoulder_distance_m: [to("left_shoulder"), to("right_shoulder")],
    })
}

/// Judges the cell as it is now (see the module docs).
pub fn judge(cell: &Cell) -> Judgement {
    let world = cell.world();
    let model = &world.garment;
    let uv_of = |name: &str| model.part(name).map(|n| model.nodes[n.index()]);
    let held: Vec<HeldTruth> = [Hand::First, Hand::Second]
        .into_iter()
        .filter_map(|hand| held_truth(world, hand))
        .collect();
    let poses = [Hand::First, Hand::Second].map(|h| cell.world_from_grip(h));
    let grippers_apart_m = match poses {
        [Some(a), Some(b)] => Some((a.translation.vector - b.translation.vector).norm()),
        _ => None,
    };
    let shoulder_span_m = match [uv_of("left_shoulder"), uv_of("right_shoulder")] {
        [Some(a), Some(b)] => (a - b).norm(),
        _ => Real::INFINITY,
    };
    judge_end(held, grippers_apart_m, shoulder_span_m)
}

/// The success rule on an episode's end: what each gripper holds, how far
/// apart the grippers are, and the shoulders' flat distance (metres).
pub fn judge_end(
    held: Vec<HeldTruth>,
    grippers_apart_m: Option<Real>,
    shoulder_span_m: Real,
) -> Judgement {
    let within = |h: &HeldTruth, k: usize| h.shoulder_distance_m[k] <= SHOULDER_TOLERANCE_M;
    let both = held.len() == 2
        && ((within(&held[0], 0) && within(&held[1], 1))
            || (within(&held[0], 1) && within(&held[1], 0)));
    let spread = grippers_apart_m.is_some_and(|d| d >= SPREAD_FRACTION * shoulder_span_m);
    let failure = match (held.len(), both, spread) {
        (n, _, _) if n < 2 => Some(Failure::NotBothHolding),
        (_, false, _) => Some(Failure::NotBothShoulders),
        (_, true, false) => Some(Failure::NotSpread),
        _ => None,
    };
    let why = match failure {
        None => String::new(),
        Some(Failure::NotBothHolding) => format!("{} gripper(s) hold the garment", held.len()),
        Some(Failure::NotBothShoulders) => {
            let parts: Vec<String> = held
                .iter()
                .map(|h| {
                    format!(
                        "{} holds near {} ({:.1} cm)",
                        h.hand,
                        h.nearest_part,
                        h.part_distance_m * 100.0
                    )
                })
                .collect();
            format!("not both shoulders: {}", parts.join(", "))
        }
        Some(Failure::NotSpread) => format!(
            "both shoulders, but only {:.2} m apart of {shoulder_span_m:.2} m",
            grippers_apart_m.unwrap_or(0.0)
        ),
    };
    Judgement {
        success: failure.is_none(),
        failure,
        held,
        grippers_apart_m,
        why,
    }
}

/// Whether what the controller believes each gripper holds at the end
/// (`believed`, an episode's [`Episode::believed`]) is what the truth says:
/// each believed part the named part nearest the cloth its gripper holds.
/// `None` when it believes nothing held.
pub fn belief_right(believed: &[BelievedHold], judgement: &Judgement) -> Option<bool> {
    (!believed.is_empty()).then(|| believed.iter().all(|b| hold_believed_right(b, judgement)))
}

/// Whether the gripper of `believed` holds cloth whose nearest named part
/// is the part believed.
pub fn hold_believed_right(believed: &BelievedHold, judgement: &Judgement) -> bool {
    (judgement.held.iter()).any(|h| h.hand == believed.hand && h.nearest_part == believed.part)
}

/// The cell as the controller drives it, with the truth of what each
/// successful close caught kept aside, for the benchmark only.
pub struct JudgedCell {
    /// The cell.
    pub cell: Cell,
    /// Per close that caught cloth, in order: what it caught.
    pub grasps: Vec<HeldTruth>,
    /// Seconds spent in the cell (the first hold, the looks and the
    /// actions: physics and rendering), apart from the controller's own.
    pub cell_seconds: Real,
}

impl JudgedCell {
    fn timed<T>(&mut self, f: impl FnOnce(&mut Cell) -> T) -> T {
        let start = std::time::Instant::now();
        let out = f(&mut self.cell);
        self.cell_seconds += start.elapsed().as_secs_f64();
        out
    }
}

impl Robot for JudgedCell {
    type Error = WorldError;

    fn observe(&mut self) -> Result<Observation, WorldError> {
        self.timed(|cell| cell.observe())
    }

    fn gripper_pose(&self, hand: Hand) -> Option<drape_geom::Pose> {
        Robot::gripper_pose(&self.cell, hand)
    }

    fn holds(&self, hand: Hand) -> bool {
        Robot::holds(&self.cell, hand)
    }

    fn move_gripper(&mut self, hand: Hand, to: &drape_geom::Pose) -> Result<(), WorldError> {
        self.timed(|cell| Robot::move_gripper(cell, hand, to))
    }

    fn close(&mut self, hand: Hand) -> Result<bool, WorldError> {
        let caught = self.timed(|cell| Robot::close(cell, hand))?;
        if caught {
            self.grasps.extend(held_truth(self.cell.world(), hand));
        }
        Ok(caught)
    }

    fn open(&mut self, hand: Hand) -> Result<(), WorldError> {
        self.timed(|cell| Robot::open(cell, hand))
    }

    fn clock_s(&self) -> Real {
        self.cell.clock_s()
    }
}

/// The vision module for the measured garment `known` and its set.
pub fn vision_for(known: &GarmentSpec, set: PredictionSet) -> Result<VisionModule, String> {
    let model = GarmentModel::build(known).map_err(|e| e.to_string())?;
    Ok(VisionModule::new(set, model))
}

/// The prediction set of the measured garment `known` by `predictor`, nodes
/// and midpoints: the vision module's set in an episode. It comes from the
/// prediction cache (`DRAPE_CACHE`, see `drape_io::prediction_cache`) when
/// there is one, and is stored there, since the cloth model's takes
/// minutes.
pub fn prediction_set(known: &GarmentSpec, predictor: Predictor) -> Result<PredictionSet, String> {
    let cache = cache_dir_from_env(|k| std::env::var(k).ok());
    load_prediction(
        known,
        predictor,
        None,
        cache.as_deref(),
        &drape_world::hanging_shapes_at(CLOTH_MODEL_EDGE_M),
    )
    .map(|(set, _)| set)
    .map_err(|e| e.to_string())
}

/// One episode's setup.
#[derive(Clone, Debug)]
pub struct EpisodeSetup {
    /// The true garment.
    pub spec: GarmentSpec,
    /// The first hold.
    pub hold: HoldSpec,
    /// The cell's seed (its sensor noise).
    pub seed: u64,
    /// The tape measure's seed: the vision module's garment is the true one
    /// with its sizes off by up to [`SceneParams::size_error`], drawn from it.
    pub measure_seed: u64,
    /// The cell (the default cell unless a test asks for a coarser one).
    pub scene: SceneParams,
}

/// An episode run and judged.
pub struct EpisodeRun {
    /// What the controller did.
    pub episode: Episode,
    /// The truth's judgement.
    pub judgement: Judgement,
    /// What each close that caught cloth caught, in order.
    pub grasps: Vec<HeldTruth>,
    /// Of the wall time, the seconds spent in the cell (its physics and
    /// renderer); the rest is the vision module's and the controller's.
    pub cell_seconds: Real,
    /// Wall time, seconds, from setting up the cell to the judgement.
    pub seconds: Real,
}

/// Sets up the cell, runs one episode with `predict_set` making the
/// measured garment's prediction set, and judges it.
pub fn run_one(
    setup: &EpisodeSetup,
    params: &EpisodeParams,
    predict_set: impl FnOnce(&GarmentSpec) -> Result<PredictionSet, String>,
    on_step: impl FnMut(&Step, &StepData),
) -> Result<EpisodeRun, String> {
    let start = std::time::Instant::now();
    let scene = setup.scene;
    let cell =
        Cell::hold(&setup.spec, setup.hold, &scene, setup.seed).map_err(|e| e.to_string())?;
    let mut cell = JudgedCell {
        cell,
        grasps: Vec::new(),
        // The first hold's simulation is the cell's too.
        cell_seconds: start.elapsed().as_secs_f64(),
    };
    let known = setup
        .spec
        .perturbed(scene.size_error, setup.measure_seed)
        .map_err(|e| e.to_string())?;
    let vision = vision_for(&known, predict_set(&known)?)?;
    let episode = drape_episode::run_episode(&mut cell, &vision, params, on_step)
        .map_err(|e| e.to_string())?;
    Ok(EpisodeRun {
        judgement: judge(&cell.cell),
        grasps: cell.grasps,
        cell_seconds: cell.cell_seconds,
        episode,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The truth of what a plan grasps: its target part's, or the lowest
/// point's; `None` for a part the truth does not have.
pub fn target_truth<'a>(truth: &'a SceneTruth, target: &PointKind) -> Option<&'a SurfaceTruth> {
    match target {
        PointKind::TargetPart { part, .. } => truth
            .parts
            .iter()
            .find(|p| &p.name == part)
            .map(|p| &p.surface),
        PointKind::LowestPoint => Some(&truth.lowest),
    }
}
