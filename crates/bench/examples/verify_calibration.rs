//! The verdict's thresholds, measured: what the verification gives when the
//! state it is told is right, and when it is wrong.
//!
//! Per material and first hold (`HOLDS`, by default the hem's nodes and
//! midpoints and a few others), the cell holds the pullover, and the second
//! gripper takes the true left shoulder at its true surface frame (read
//! from the truth: this studies the method, it is not the method) and
//! carries it to the paper's goal. The verification then compares the new
//! look with the expectation of the true state and with that of every state
//! not within half an edge of the truth, each with the better of its depth
//! mirrors (the plan keeps the mirror nearer the point): the worse view's R,
//! and the height ratio furthest from 1. Prints one line per hold, then how
//! many right and wrong states each threshold would reject.
//!
//! `cargo run --release -p drape-bench --example verify_calibration`

use drape_estimate::Observation;
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Material, Style};
use drape_geom::{Point3, Pose, Real};
use drape_grasp::{Frame, goal_pose};
use drape_physics::spring_model::HangParams;
use drape_predict::{Holds, Mirror, PredictionSet, predict};
use drape_robot::{Hand, Robot};
use drape_verify::{Expectation, VerifyParams, verify};
use drape_world::cell::Cell;
use drape_world::scene::SceneParams;

/// The worse view's R and the largest |ln height ratio|.
type Score = (Real, Real);

fn score(look: &Observation, expected: &Expectation) -> Score {
    let verdict = verify(look, expected, &VerifyParams::default()).unwrap();
    let views: Vec<_> = verdict.views.iter().flatten().collect();
    let r = views
        .iter()
        .map(|v| v.overlap_ratio)
        .fold(Real::INFINITY, Real::min);
    let h = views
        .iter()
        .map(|v| v.height_ratio.ln().abs())
        .fold(0.0, Real::max);
    match views.is_empty() {
        true => (Real::NAN, Real::NAN),
        false => (r, h),
    }
}

struct Case<'a> {
    model: &'a GarmentModel,
    set: &'a PredictionSet,
    look: &'a Observation,
    first: Pose,
    node: usize,
    second_at: Point3,
}

impl Case<'_> {
    /// The better mirror's score of state `index`.
    fn of(&self, index: usize) -> Score {
        Mirror::BOTH
            .map(|m| {
                let e = Expectation::two_holds(
                    self.model,
                    &self.set.states[index],
                    m,
                    &self.first,
                    self.node,
                    &self.second_at,
                    &HangParams::default(),
                );
                e.map(|e| score(self.look, &e)).unwrap_or((0.0, 9.0))
            })
            .into_iter()
            .fold(
                (Real::NEG_INFINITY, 9.0),
                |a, b| if b.0 > a.0 { b } else { a },
            )
    }
}

fn main() {
    let listed = std::env::var("HOLDS").unwrap_or_else(|_| {
        "node:10 node:11 node:12 mid:10-11 mid:11-12 node:7 node:15 node:5".into()
    });
    let materials = std::env::var("MATERIALS").unwrap_or_else(|_| "stiff soft".into());
    let (mut right, mut wrong): (Vec<Score>, Vec<Score>) = (Vec::new(), Vec::new());
    for name in materials.split_whitespace() {
        let spec = GarmentSpec {
            material: Material::preset(name).unwrap(),
            ..GarmentSpec::with_defaults(Style::Pullover)
        };
        for (k, hold) in listed.split_whitespace().enumerate() {
            let hold: HoldSpec = hold.parse().unwrap();
            let seed = 9000 + k as u64;
            let scene = SceneParams::default();
            let mut cell = Cell::hold(&spec, hold, &scene, seed).unwrap();
            let before = cell.observe().unwrap();
            let truth = cell.truth();
            let s = &truth
                .parts
                .iter()
                .find(|p| p.name == "left_shoulder")
                .unwrap()
                .surface;
            let frame = Frame::from_normal_and_approach(&s.normal, &s.into_cloth).unwrap();
            let at = s.world + s.into_cloth * 0.025;
            let grasp = Pose::from_parts(at.coords.into(), frame.rotation());
            Robot::move_gripper(&mut cell, Hand::Second, &grasp).unwrap();
            if !Robot::close(&mut cell, Hand::Second).unwrap() {
                println!("{name} {hold}: the true-shoulder grasp caught nothing");
                continue;
            }
            let goal = goal_pose(&before, &s.world);
            Robot::move_gripper(&mut cell, Hand::Second, &goal).unwrap();
            let look = cell.observe().unwrap();
            let known = spec.perturbed(scene.size_error, seed).unwrap();
            let model = GarmentModel::build(&known).unwrap();
            let set = predict(&known, Holds::NodesAndMidpoints, true).unwrap();
            let case = Case {
                model: &model,
                set: &set,
                look: &look,
                first: *before.world_from_grip(),
                node: model.part("left_shoulder").unwrap().index(),
                second_at: Point3::from(goal.translation.vector),
            };
            let truth_index = set.states.iter().position(|s| s.held == hold).unwrap();
            let r = case.of(truth_index);
            let others: Vec<Score> = (0..set.states.len())
                .filter(|&i| !set.states[i].held.within_half_edge(&hold))
                .map(|i| case.of(i))
                .collect();
            println!(
                "{name} {hold}: right R {:.3}, height off {:.3}; wrong with R above: {} of {}; wrong with height nearer: {}",
                r.0,
                r.1,
                others.iter().filter(|o| o.0 >= r.0).count(),
                others.len(),
                others.iter().filter(|o| o.1 <= r.1).count()
            );
            right.push(r);
            wrong.extend(others);
        }
    }
    let (right, wrong): (Vec<Score>, Vec<Score>) = (
        right.into_iter().filter(|s| s.0.is_finite()).collect(),
        wrong.into_iter().filter(|s| s.0.is_finite()).collect(),
    );
    for r_min in [0.8, 0.9, 1.0, 1.1, 1.2, 1.3] {
        for h_max in [0.1, 0.15, 0.2, 0.3, 9.0] {
            let bad = |s: &&Score| s.0 < r_min || s.1 > (1.0 + h_max as Real).ln();
            println!(
                "reject R < {r_min:.1} or height off > {h_max:.2}: right rejected {}/{}, wrong caught {}/{}",
                right.iter().filter(bad).count(),
                right.len(),
                wrong.iter().filter(bad).count(),
                wrong.len()
            );
        }
    }
}
