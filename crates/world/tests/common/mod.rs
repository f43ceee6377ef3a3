//! What the cell's tests share.

use drape_world::WorldParams;
use drape_world::scene::SceneParams;

/// The default scene on a coarse (5 cm) mesh: a towel's scene in seconds.
pub fn coarse_towel_params() -> SceneParams {
    SceneParams {
        world: WorldParams {
            edge_m: 0.05,
            ..WorldParams::default()
        },
        ..SceneParams::default()
    }
}
