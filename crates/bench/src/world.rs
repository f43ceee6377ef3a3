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

use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, NodeId, Style};
use drape_geom::Vector3;
use drape_physics::cloth::RelaxParams;
use drape_world::scene::{SceneParams, make_scene};
use drape_world::{World, WorldParams};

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
    Ok(stages)
}
