//! `drape bench episodes` runs its episodes in parallel: the figures are the
//! same with one thread and with two, the timings aside.

use drape_bench::episodes::{EpisodesConfig, run};
use drape_episode::EpisodeParams;
use drape_world::WorldParams;
use drape_world::scene::SceneParams;
use serde_json::Value;

/// `value` without its wall-clock timings: the only figures a thread count
/// may change.
fn without_timings(value: &mut Value) {
    match value {
        Value::Object(map) => {
            for key in ["seconds", "cell_seconds", "compute_time_s"] {
                map.remove(key);
            }
            map.values_mut().for_each(without_timings);
        }
        Value::Array(items) => items.iter_mut().for_each(without_timings),
        _ => {}
    }
}

#[test]
fn the_episodes_benchmark_is_the_same_on_one_thread_and_on_two() {
    // A coarse cell (5 cm mesh) and one action an episode keep it small.
    let config = |threads: usize| EpisodesConfig {
        seeds: 1,
        threads,
        scene: SceneParams {
            world: WorldParams {
                edge_m: 0.05,
                lift_edge_m: 0.05,
                ..WorldParams::default()
            },
            ..SceneParams::default()
        },
        episode: EpisodeParams {
            max_grasps: 1,
            max_robot_s: 1.0,
            ..EpisodeParams::default()
        },
        ..EpisodesConfig::default()
    };
    let out = tempfile::tempdir().unwrap();
    let mut figures = [1, 2].map(|threads| {
        let mut figures = run(out.path(), &config(threads)).unwrap().figures;
        without_timings(&mut figures);
        figures
    });
    // Four episodes, each with its robot time.
    let runs = |set: &str| figures[0][set]["runs"].as_u64();
    assert_eq!(runs("stiff_near_hem"), Some(1));
    assert_eq!(runs("soft_anywhere"), Some(1));
    let robot_s = figures[0]["stiff_near_hem"]["episodes"][0]["robot_s"].as_f64();
    assert!(robot_s.is_some_and(|s| s > 0.0), "{robot_s:?}");
    let [one, two] = &mut figures;
    assert_eq!(one, two);
}
