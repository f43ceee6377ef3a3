//! World stages of `drape bench speed`.
//!
//! - `scene_default`: one default pullover scene made end to end as
//!   `drape scene` makes it (mesh the garment, lay it on the table, lift it
//!   at the hem corner `node:10`, turn the grip upright, settle, place the
//!   stereo rig, render both 640×480 views with noise, collect the truth),
//!   without writing files.
//! - `settle_600`, `settle_2300`, `settle_9000`: the final settle alone of
//!   the same hold, the garment meshed at about that many vertices (edges of
//!   3.2, 1.6 and 0.8 cm: 614, 2325 and 9002 vertices). It starts where the
//!   lift and turn leave the cloth (for the two finer meshes, lifted at
//!   `WorldParams::lift_edge_m` and carried over) and runs the default
//!   relaxation to its settle criterion or its step limit.
//! - `carry_0.7m` and `release_settle`: the cell's costly motions on the
//!   same hold ([`carry_and_hand_over`]): the first gripper carries the
//!   hanging garment 0.7 m and it settles; then the second gripper closes on
//!   the lowest vertex and lifts it 0.5 m, and the first lets go and the
//!   garment settles (timed from the opening). One run each: a release takes
//!   tens of seconds.

use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, NodeId, Style};
use drape_geom::{Point3, Pose, Real, Rotation, Vector3};
use drape_physics::cloth::{RelaxParams, SettleReport};
use drape_world::scene::{SceneParams, make_scene};
use drape_world::{Hand, World, WorldError, WorldParams};

use crate::{BenchError, Timing, time_runs};

/// Nominal vertex counts of the settle stages and the mesh edges that give
/// them for the default pullover.
const SETTLE_MESHES: [(&str, f64); 3] = [
    ("settle_600", 0.032),
    ("settle_2300", 0.016),
    ("settle_9000", 0.008),
];

/// The world stages, `scene_default` timed over `runs` runs and each settle
/// over `runs` runs.
pub fn stages(runs: usize) -> Result<Vec<(String, Timing)>, BenchError> {
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let params = SceneParams::default();
    let hold = HoldSpec::Node(NodeId(10));
    let fail = |stage: &str, e: drape_world::WorldError| BenchError::Stage {
        stage: stage.into(),
        reason: e.to_string(),
    };
    // One checked run first, so that a failing scene is an error, not a time.
    make_scene(&spec, hold, &params, 0).map_err(|e| fail("scene_default", e))?;
    let timing = time_runs(runs, || make_scene(&spec, hold, &params, 0).is_ok());
    let mut stages = vec![("scene_default".to_string(), timing)];
    let garment = GarmentModel::build(&spec).map_err(|e| BenchError::Stage {
        stage: "settle".into(),
        reason: e.to_string(),
    })?;
    for (name, edge_m) in SETTLE_MESHES {
        let defaults = WorldParams::default();
        // The hold without its final settle: the state every run starts from.
        let lifted_only = WorldParams {
            edge_m,
            relax: RelaxParams {
                max_steps: 0,
                ..defaults.relax
            },
            ..defaults
        };
        let mut world = World::new(garment.clone(), &lifted_only).map_err(|e| fail(name, e))?;
        world.hold(hold).map_err(|e| fail(name, e))?;
        let start = world.sim.x.clone();
        let mut seconds = Vec::new();
        for _ in 0..runs.max(1) {
            world.sim.x.clone_from(&start);
            world.sim.v.fill(Vector3::zeros());
            let report = world
                .sim
                .settle(&defaults.relax)
                .map_err(|e| fail(name, e.into()))?;
            seconds.push(report.wall_s);
        }
        stages.push((name.to_string(), Timing::from_samples(seconds)));
    }
    let motions = carry_and_hand_over(&garment, hold, &WorldParams::default())
        .map_err(|e| fail("carry", e))?;
    for stage in &motions[1..] {
        stages.push((stage.name.into(), Timing::from_samples(vec![stage.wall_s])));
    }
    Ok(stages)
}

/// One stage of [`carry_and_hand_over`]: its name, its wall seconds, and
/// where the garment's nodes are after it (world frame, metres).
pub struct MotionStage {
    /// `hold`, `carry_0.7m` or `release_settle`.
    pub name: &'static str,
    /// Wall seconds.
    pub wall_s: Real,
    /// The settles' simulated seconds (the robot's wait for rest).
    pub settled_s: Real,
    /// Numeric factorisations of the Newton matrix on the garment's mesh
    /// during the stage (the hold's: its final settle, since the lift runs
    /// on a coarser mesh).
    pub factorizations: usize,
    /// The garment's nodes after the stage.
    pub nodes: Vec<Point3>,
}

/// The cell's costly motions on `hold` of `garment`, in the cell of `params`:
/// 1. `hold`: the first gripper lifts the garment at `hold` and it settles;
/// 2. `carry_0.7m`: that gripper carries it 0.7 m along world +X, and it
///    settles;
/// 3. `release_settle`: the second gripper closes on the lowest vertex (the
///    jaws along its normal) and lifts it 0.5 m; then the first lets go and
///    the garment settles, hanging from the second (timed from the opening).
///
/// The `speed` rows time them; the drift study of `docs/figures.md` sets the
/// nodes after each against another build's.
pub fn carry_and_hand_over(
    garment: &GarmentModel,
    hold: HoldSpec,
    params: &WorldParams,
) -> Result<Vec<MotionStage>, WorldError> {
    let mut world = World::new(garment.clone(), params)?;
    let start = std::time::Instant::now();
    let held = world.hold(hold)?;
    let mut stages = vec![MotionStage {
        name: "hold",
        wall_s: start.elapsed().as_secs_f64(),
        settled_s: held.settle.simulated_s,
        factorizations: world.sim.solver_counts().0,
        nodes: node_positions(&world),
    }];
    let grip = world
        .gripper(Hand::First)
        .ok_or(WorldError::NotHolding("first"))?
        .world_from_grip;
    let to = Pose::from_parts(
        (grip.translation.vector + Vector3::new(0.7, 0.0, 0.0)).into(),
        grip.rotation,
    );
    stages.push(motion_stage(&mut world, "carry_0.7m", |world| {
        world.move_gripper(Hand::First, &to)
    })?);
    let at = grasp_at_the_lowest_vertex(&world);
    if !world.grasp_with(Hand::Second, &at)?.succeeded {
        return Err(WorldError::NotHolding("second"));
    }
    let up = Pose::from_parts(
        (at.translation.vector + Vector3::new(0.0, 0.0, 0.5)).into(),
        at.rotation,
    );
    world.move_gripper(Hand::Second, &up)?;
    stages.push(motion_stage(&mut world, "release_settle", |world| {
        world.release(Hand::First)
    })?);
    Ok(stages)
}

/// `motion` of `world` as the stage `name`: its wall seconds, the simulated
/// seconds it settled for, the factorisations it made and the garment's
/// nodes after it.
fn motion_stage(
    world: &mut World,
    name: &'static str,
    motion: impl FnOnce(&mut World) -> Result<SettleReport, WorldError>,
) -> Result<MotionStage, WorldError> {
    let start = std::time::Instant::now();
    let before = world.sim.solver_counts().0;
    let settle = motion(world)?;
    Ok(MotionStage {
        name,
        wall_s: start.elapsed().as_secs_f64(),
        settled_s: settle.simulated_s,
        factorizations: world.sim.solver_counts().0 - before,
        nodes: node_positions(world),
    })
}

/// Where the garment's nodes are in `world` (world frame, metres).
fn node_positions(world: &World) -> Vec<Point3> {
    (0..world.garment.nodes.len())
        .map(|k| world.node_position(k))
        .collect()
}

/// A grasp at the garment's lowest vertex, the jaws closing along its
/// normal and the fingers pointing as near straight down as the normal
/// allows.
fn grasp_at_the_lowest_vertex(world: &World) -> Pose {
    let lowest = (0..world.sim.x.len())
        .min_by(|&a, &b| world.sim.x[a].z.total_cmp(&world.sim.x[b].z))
        .unwrap_or(0);
    let normals = world.mesh.normals(&world.sim.x);
    let y = normals[lowest];
    let z = -Vector3::z().cross(&y).cross(&y).normalize();
    Pose::from_parts(
        world.sim.x[lowest].coords.into(),
        Rotation::from_basis_unchecked(&[y.cross(&z), y, z]),
    )
}
