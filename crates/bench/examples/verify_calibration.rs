//! The verdict's thresholds, measured: what R the verification gives when
//! the state it is told is right, and when it is wrong.
//!
//! Per material and first hold (the hem's nodes and midpoints, and a few
//! others), the cell holds the pullover, and the second gripper takes the
//! true left shoulder at its true surface frame (read from the truth: this
//! is a study of the method, not the method) and carries it to the paper's
//! goal. Then the verification compares the new look with the expectation
//! of the true state (the better of its two depth mirrors, as the plan
//! keeps the mirror nearer the point) and with that of every state not
//! within half an edge of the truth (its better mirror too): the worse
//! view's R of each. Prints one line per hold and the distributions.
//!
//! `cargo run --release -p drape-bench --example verify_calibration`

use drape_estimate::Observation;
use drape_garment::{GarmentSpec, HoldSpec, Material, Style};
use drape_geom::{Point3, Pose, Real};
use drape_grasp::{Frame, goal_pose};
use drape_physics::spring_model::HangParams;
use drape_predict::{Holds, predict};
use drape_robot::{Hand, Robot};
use drape_verify::{Expectation, VerifyParams, verify};
use drape_world::cell::Cell;
use drape_world::scene::SceneParams;

fn worst_r(look: &Observation, expected: &Expectation) -> Real {
    let verdict = verify(look, expected, &VerifyParams::default()).unwrap();
    verdict
        .views
        .iter()
        .flatten()
        .map(|v| v.overlap_ratio)
        .fold(Real::INFINITY, Real::min)
}

fn main() {
    let listed = std::env::var("HOLDS").unwrap_or_else(|_| {
        "node:10 node:11 node:12 mid:10-11 mid:11-12 node:7 node:15 node:5".into()
    });
    let holds: Vec<&str> = listed.split_whitespace().collect();
    let materials = std::env::var("MATERIALS").unwrap_or_else(|_| "stiff soft".into());
    let mut right = Vec::new();
    let mut wrong = Vec::new();
    for name in materials.split_whitespace() {
        let material = Material::preset(name).unwrap();
        let spec = GarmentSpec {
            material,
            ..GarmentSpec::with_defaults(Style::Pullover)
        };
        for (k, hold) in holds.iter().enumerate() {
            let hold: HoldSpec = hold.parse().unwrap();
            let seed = 9000 + k as u64;
            let scene = SceneParams::default();
            let mut cell = Cell::hold(&spec, hold, &scene, seed).unwrap();
            let before = cell.observe().unwrap();
            let truth = cell.truth();
            let shoulder = truth
                .parts
                .iter()
                .find(|p| p.name == "left_shoulder")
                .unwrap();
            let s = &shoulder.surface;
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
            let second_at = Point3::from(goal.translation.vector);
            let known = spec.perturbed(scene.size_error, seed).unwrap();
            let model = drape_garment::GarmentModel::build(&known).unwrap();
            let set = predict(&known, Holds::NodesAndMidpoints, true).unwrap();
            let node = model.part("left_shoulder").unwrap().index();
            let r_of = |index: usize| {
                [false, true]
                    .map(|m| {
                        Expectation::two_holds(
                            &model,
                            &set.states[index],
                            m,
                            &before.world_from_grip,
                            node,
                            &second_at,
                            &HangParams::default(),
                        )
                        .map(|e| worst_r(&look, &e))
                        .unwrap_or(0.0)
                    })
                    .into_iter()
                    .fold(0.0, Real::max)
            };
            let truth_index = set.states.iter().position(|s| s.held == hold).unwrap();
            if std::env::var("DUMP").is_ok() {
                let e = Expectation::two_holds(
                    &model,
                    &set.states[truth_index],
                    false,
                    &before.world_from_grip,
                    node,
                    &second_at,
                    &HangParams::default(),
                )
                .unwrap();
                let v = verify(&look, &e, &VerifyParams::default()).unwrap();
                println!("{v:?}");
                let mask = e.silhouette(look.rig.left()).unwrap();
                let mut img = look.images[0].clone();
                for (u, v, p) in img.enumerate_pixels_mut() {
                    if mask.get(u as usize, v as usize) {
                        p.0[0] = p.0[0].saturating_add(100);
                    }
                }
                img.save(format!("/tmp/cal_{name}_{hold}.png")).unwrap();
                before.images[0]
                    .save(format!("/tmp/cal_{name}_{hold}_before.png"))
                    .unwrap();
            }
            let r_right = r_of(truth_index);
            let mut r_wrong: Vec<Real> = (0..set.states.len())
                .filter(|&i| !set.states[i].held.within_half_edge(&hold))
                .map(r_of)
                .collect();
            r_wrong.sort_by(|a, b| b.total_cmp(a));
            println!(
                "{name} {hold}: right R {r_right:.3}; wrong R best {:.3}, 5th {:.3}, median {:.3}; wrong above right: {}",
                r_wrong[0],
                r_wrong[4.min(r_wrong.len() - 1)],
                r_wrong[r_wrong.len() / 2],
                r_wrong.iter().filter(|&&r| r >= r_right).count()
            );
            right.push(r_right);
            wrong.extend(r_wrong);
        }
    }
    right.sort_by(Real::total_cmp);
    wrong.sort_by(Real::total_cmp);
    let q = |v: &[Real], p: Real| v[((v.len() - 1) as Real * p).round() as usize];
    println!(
        "right: n {} min {:.3} p10 {:.3} median {:.3}; wrong: n {} median {:.3} p90 {:.3} p99 {:.3} max {:.3}",
        right.len(),
        q(&right, 0.0),
        q(&right, 0.1),
        q(&right, 0.5),
        wrong.len(),
        q(&wrong, 0.5),
        q(&wrong, 0.9),
        q(&wrong, 0.99),
        q(&wrong, 1.0)
    );
    for threshold in [1.2, 1.3, 1.4, 1.5, 1.6, 1.7] {
        let rejected_right = right.iter().filter(|&&r| r < threshold).count();
        let caught_wrong = wrong.iter().filter(|&&r| r < threshold).count();
        println!(
            "reject below {threshold:.1}: right rejected {rejected_right}/{}, wrong caught {caught_wrong}/{}",
            right.len(),
            wrong.len()
        );
    }
}
