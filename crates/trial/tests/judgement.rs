//! The truth's judgement of an episode's end, on constructed ends.

use drape_episode::BelievedHold;
use drape_trial::{Failure, HeldTruth, Judgement, belief_right, hold_believed_right, judge_end};
use drape_world::Hand;

/// What the controller believes each gripper holds.
fn believing(held: &[(Hand, &str)]) -> Vec<BelievedHold> {
    (held.iter())
        .map(|&(hand, part)| BelievedHold {
            hand,
            part: part.into(),
        })
        .collect()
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
    let believed = believing(&[(Hand::First, "left_shoulder"), (Hand::Second, "neck")]);
    let right = truth("left_shoulder", "neck");
    assert_eq!(belief_right(&believed, &right), Some(true));
    // The parts swapped between the grippers are not what is believed.
    let swapped = truth("neck", "left_shoulder");
    assert_eq!(belief_right(&believed, &swapped), Some(false));
    assert!(hold_believed_right(&believed[0], &right));
    assert_eq!(belief_right(&[], &right), None);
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
