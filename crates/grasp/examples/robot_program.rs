//! The README's robot program: from one look at a hanging garment to the
//! poses that take its next part. `cargo run -p drape-grasp --example
//! robot_program -- SCENE` on a folder `drape scene` wrote (the repository's
//! test scene by default); a real cell builds its `Observation` from its own
//! cameras and arm instead of reading one.

use std::error::Error;
use std::path::{Path, PathBuf};

use drape_estimate::EstimateParams;
use drape_garment::GarmentModel;
use drape_grasp::{GraspParams, GraspPlan, Vision};
use drape_predict::{Holds, predict};

/// Estimates the hold seen in `scene` and plans the grasp of the next part.
pub fn run(scene: &Path) -> Result<GraspPlan, Box<dyn Error>> {
    let look = drape_io::look::read_look(scene)?;
    let garment = drape_io::garment::read_garment(scene.join("garment.json"))?;
    // The README's snippet, from here:
    let set = predict(&garment, Holds::NodesAndMidpoints, false)?;
    let model = GarmentModel::build(&garment)?;
    let params = EstimateParams::default();
    let mut vision = Vision::new(set, model, params, GraspParams::default())?;
    // More looks at the same hold: more elements.
    let looks = [look];
    let estimate = vision.estimate(&looks)?;
    let plan = vision.plan(&looks[0], &estimate)?;
    // plan.world_from_pre_grasp, then plan.world_from_grasp, close, then plan.world_from_goal
    // (to here.)
    Ok(plan)
}

/// The repository's test scene: the default pullover held at its left hem
/// corner.
pub fn test_scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/scene_pullover_node10")
}

#[allow(dead_code)] // the README test runs `run`, not `main`
fn main() -> Result<(), Box<dyn Error>> {
    let scene = std::env::args()
        .nth(1)
        .map_or_else(test_scene, PathBuf::from);
    let plan = run(&scene)?;
    let p = plan.world_from_grasp.translation.vector;
    println!(
        "take {} at ({:.3}, {:.3}, {:.3}) m, world frame",
        plan.target, p.x, p.y, p.z
    );
    Ok(())
}
