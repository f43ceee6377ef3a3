//! World stage of `drape bench speed`: `scene_default`, one default
//! pullover scene made end to end as `drape scene` makes it (mesh the
//! garment, lay it on the table, lift it at the hem corner `node:10`, turn
//! the grip upright, settle, place the stereo rig, render both 640×480
//! views with noise, collect the truth), without writing files.

use drape_garment::{GarmentSpec, HoldSpec, NodeId, Style};
use drape_world::scene::{SceneParams, make_scene};

use crate::{BenchError, Timing, time_runs};

/// The `scene_default` stage, timed over `runs` runs.
pub fn stages(runs: usize) -> Result<Vec<(String, Timing)>, BenchError> {
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let params = SceneParams::default();
    let hold = HoldSpec::Node(NodeId(10));
    let fail = |e: drape_world::WorldError| BenchError::Stage {
        stage: "scene_default".into(),
        reason: e.to_string(),
    };
    // One checked run first, so that a failing scene is an error, not a time.
    make_scene(&spec, hold, &params, 0).map_err(fail)?;
    let timing = time_runs(runs, || make_scene(&spec, hold, &params, 0).is_ok());
    Ok(vec![("scene_default".into(), timing)])
}
