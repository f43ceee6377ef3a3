//! `drape bench episodes` runs its episodes in parallel: the figures are the
//! same with one thread and with two, the timings aside.

use drape_bench::episodes::{EpisodesConfig, hidden_course, run};
use drape_episode::{
    BelievedHold, Episode, EpisodeParams, GraspSummary, HiddenTarget, HiddenThen, Outcome, Step,
};
use drape_geom::Point3;
use drape_world::scene::SceneParams;
use drape_world::{Hand, WorldParams};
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

/// A round that does nothing but what its fields say.
fn step(hidden: Option<(&str, HiddenThen)>, grasp_target: Option<&str>) -> Step {
    Step {
        number: 1,
        holder: Hand::First,
        known_hold: None,
        estimate: None,
        grasp: grasp_target.map(|target| GraspSummary {
            target: target.into(),
            point_in_world: Point3::origin(),
            grasp_at: Point3::origin(),
            goal_at: Point3::origin(),
        }),
        verdict: None,
        goal_check: None,
        hidden: hidden.map(|(part, then)| HiddenTarget {
            part: part.into(),
            then,
        }),
        actions: Vec::new(),
        why: String::new(),
    }
}

fn episode(steps: Vec<Step>, believed: &[(Hand, &str)]) -> Episode {
    Episode {
        steps,
        outcome: Outcome::Dropped,
        actions: 0,
        looks: 0,
        robot_s: 0.0,
        holder: Hand::First,
        believed: (believed.iter())
            .map(|&(hand, part)| BelievedHold {
                hand,
                part: part.into(),
            })
            .collect(),
    }
}

#[test]
fn a_hidden_target_counts_as_revealed_only_when_a_later_grasp_aims_at_it() {
    let turned = |turn| Some(("right_shoulder", HiddenThen::Turned { turn }));
    let none = episode(vec![step(None, Some("right_shoulder"))], &[]);
    assert_eq!(hidden_course(&none), None);
    // Aimed at before it was found hidden, then given up: not revealed.
    let given_up = episode(
        vec![
            step(None, Some("right_shoulder")),
            step(turned(1), None),
            step(Some(("right_shoulder", HiddenThen::GivenUp)), None),
            step(None, Some("left_shoulder")),
        ],
        &[],
    );
    let course = hidden_course(&given_up).unwrap();
    assert!(!course.revealed && course.given_up, "{course:?}");
    // Turned for, then grasped.
    let revealed = episode(
        vec![step(turned(1), None), step(None, Some("right_shoulder"))],
        &[],
    );
    let course = hidden_course(&revealed).unwrap();
    assert!(course.revealed && !course.given_up, "{course:?}");
}
