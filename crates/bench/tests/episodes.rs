//! `drape bench episodes` runs its episodes in parallel: the figures are the
//! same with one thread and with two, the timings aside.

use drape_bench::episodes::{
    EpisodesConfig, Failure, HeldTruth, Judgement, belief_right, hidden_course,
    hold_believed_right, judge_end, run,
};
use drape_episode::{
    BelievedHold, Episode, EpisodeParams, GraspSummary, HiddenTarget, HiddenThen, Outcome, Step,
};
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
            point_in_world: [0.0; 3],
            grasp_at: [0.0; 3],
            goal_at: [0.0; 3],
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

#[test]
fn the_end_belief_is_right_only_when_every_gripper_holds_the_part_believed() {
    let truth = |first: &str, second: &str| Judgement {
        success: false,
        failure: Some(Failure::NotBothShoulders),
        held: [(Hand::First, first), (Hand::Second, second)]
            .map(|(hand, part)| HeldTruth {
                hand,
                nearest_part: part.into(),
                part_distance_m: 0.01,
                shoulder_distance_m: [0.3, 0.3],
            })
            .to_vec(),
        grippers_apart_m: Some(0.4),
        why: String::new(),
    };
    let believed = episode(
        Vec::new(),
        &[(Hand::First, "left_shoulder"), (Hand::Second, "neck")],
    );
    let right = truth("left_shoulder", "neck");
    assert_eq!(belief_right(&believed, &right), Some(true));
    // The parts swapped between the grippers are not what is believed.
    let swapped = truth("neck", "left_shoulder");
    assert_eq!(belief_right(&believed, &swapped), Some(false));
    assert!(hold_believed_right(&believed.believed[0], &right));
    assert_eq!(belief_right(&episode(Vec::new(), &[]), &right), None);
}

/// A gripper's hold `distances` (cm) from the left and right shoulder.
fn holding(hand: Hand, distances: [f64; 2]) -> HeldTruth {
    HeldTruth {
        hand,
        nearest_part: "left_shoulder".into(),
        part_distance_m: 0.0,
        shoulder_distance_m: distances.map(|cm| cm / 100.0),
    }
}

/// The success rule on constructed ends: each gripper within 3 cm of a
/// different shoulder, the grippers at least 70 % of the shoulders' 40 cm
/// apart.
#[test]
fn success_is_both_shoulders_each_within_3_cm_and_spread() {
    let span = 0.40;
    let end = |first: [f64; 2], second: [f64; 2], apart_m: f64| {
        judge_end(
            vec![holding(Hand::First, first), holding(Hand::Second, second)],
            Some(apart_m),
            span,
        )
    };
    let done = end([1.0, 40.0], [39.0, 2.9], 0.28);
    assert!(done.success && done.failure.is_none() && done.why.is_empty());
    // Either gripper may hold either shoulder.
    assert!(end([40.0, 1.0], [2.0, 39.0], 0.30).success);
    // 3.1 cm off a shoulder is not holding it.
    assert_eq!(
        end([1.0, 40.0], [39.0, 3.1], 0.30).failure,
        Some(Failure::NotBothShoulders)
    );
    // Both near the same shoulder.
    assert_eq!(
        end([1.0, 40.0], [2.0, 39.0], 0.30).failure,
        Some(Failure::NotBothShoulders)
    );
    // Both shoulders, 27 cm apart of the 28 cm spread needs.
    let close = end([1.0, 40.0], [39.0, 1.0], 0.27);
    assert_eq!(close.failure, Some(Failure::NotSpread));
    // One gripper holding, or none.
    let one = judge_end(vec![holding(Hand::First, [0.0, 40.0])], None, span);
    assert_eq!(one.failure, Some(Failure::NotBothHolding));
    assert_eq!(
        judge_end(Vec::new(), None, span).failure,
        Some(Failure::NotBothHolding)
    );
}
