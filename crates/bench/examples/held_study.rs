//! Verification by what is held, measured: does the look tell which node
//! the second gripper holds? A study for [`drape_verify::what_is_held`] and
//! its margin (it reads the truth: the test rig places the gripper; the
//! judgement itself sees only the look).
//!
//! Per material and first hold (`HOLDS`), and per part the second gripper
//! is placed at (`PLACED`, the left shoulder first: the target), the cell
//! holds the pullover, the second gripper takes that part at its true
//! surface frame and carries it to the paper's goal, and the judgement
//! compares the target (the left shoulder) with every other node held
//! there, in the true state, the depth mirror whose target scores better.
//! Prints a line per placement, then per margin how many right grasps
//! would be confirmed and wrong ones refused.
//!
//! `cargo run --release -p drape-bench --example held_study`

use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Material, Style};
use drape_geom::{Point3, Pose};
use drape_grasp::{Frame, goal_pose};
use drape_physics::spring_model::HangParams;
use drape_predict::{Holds, predict};
use drape_robot::{Hand, Robot};
use drape_verify::{Decision, HeldJudgement, VerifyParams, held, what_is_held};
use drape_world::cell::Cell;
use drape_world::scene::SceneParams;
use rayon::prelude::*;

const TARGET: &str = "left_shoulder";

/// One placement's judgement, or why there is none.
fn judge(
    spec: &GarmentSpec,
    hold: HoldSpec,
    seed: u64,
    placed: &str,
) -> Result<HeldJudgement, String> {
    let scene = SceneParams::default();
    let mut cell = Cell::hold(spec, hold, &scene, seed).map_err(|e| e.to_string())?;
    let before = cell.observe().map_err(|e| e.to_string())?;
    let truth = cell.truth();
    let s = &truth
        .parts
        .iter()
        .find(|p| p.name == placed)
        .ok_or("no such part")?
        .surface;
    if (s.world - truth.held.world).norm() < 0.05 {
        return Err("the first gripper holds it".into());
    }
    let frame = Frame::from_normal_and_approach(&s.normal, &s.into_cloth).ok_or("no frame")?;
    let at = s.world + s.into_cloth * 0.025;
    let grasp = Pose::from_parts(at.coords.into(), frame.rotation());
    Robot::move_gripper(&mut cell, Hand::Second, &grasp).map_err(|e| e.to_string())?;
    if !Robot::close(&mut cell, Hand::Second).map_err(|e| e.to_string())? {
        return Err("the grasp caught nothing".into());
    }
    let goal = goal_pose(&before, &s.world);
    Robot::move_gripper(&mut cell, Hand::Second, &goal).map_err(|e| e.to_string())?;
    let look = cell.observe().map_err(|e| e.to_string())?;
    let known = spec
        .perturbed(scene.size_error, seed)
        .map_err(|e| e.to_string())?;
    let model = GarmentModel::build(&known).map_err(|e| e.to_string())?;
    let set = predict(&known, Holds::NodesAndMidpoints, true).map_err(|e| e.to_string())?;
    let state = set
        .states
        .iter()
        .find(|s| s.held == hold)
        .ok_or("the true state is not in the set")?;
    let target = model.part(TARGET).ok_or("no target")?.index();
    let weights = hold.weights(&model)?;
    let rivals = held::rivals(&model, target, &weights);
    let second_at = Point3::from(goal.translation.vector);
    [false, true]
        .into_iter()
        .filter_map(|m| {
            what_is_held(
                &look,
                &model,
                state,
                m,
                &before.world_from_grip,
                &second_at,
                target,
                &rivals,
                &HangParams::default(),
                &VerifyParams::default(),
            )
            .ok()
        })
        .max_by(|a, b| a.target.r.total_cmp(&b.target.r))
        .ok_or_else(|| "no judgement".to_string())
}

fn main() {
    let holds = std::env::var("HOLDS")
        .unwrap_or_else(|_| "node:10 node:11 node:12 mid:10-11 node:7 node:15".into());
    let placed = std::env::var("PLACED").unwrap_or_else(|_| {
        "left_shoulder right_shoulder neck left_armpit left_hem_corner left_cuff".into()
    });
    let materials = std::env::var("MATERIALS").unwrap_or_else(|_| "stiff soft".into());
    let mut cases = Vec::new();
    for material in materials.split_whitespace() {
        for (k, hold) in holds.split_whitespace().enumerate() {
            for part in placed.split_whitespace() {
                cases.push((
                    material.to_string(),
                    hold.to_string(),
                    9000 + k as u64,
                    part,
                ));
            }
        }
    }
    let results: Vec<(bool, Option<HeldJudgement>)> = cases
        .par_iter()
        .map(|(material, hold, seed, part)| {
            let spec = GarmentSpec {
                material: Material::preset(material).unwrap(),
                ..GarmentSpec::with_defaults(Style::Pullover)
            };
            let judged = judge(&spec, hold.parse().unwrap(), *seed, part);
            let line = match &judged {
                Ok(j) => format!(
                    "{:?} target R {:.2} margin {:+.2}; believed {} R {:.2}; {}",
                    j.decision,
                    j.target.r,
                    j.margin,
                    j.believed
                        .part
                        .clone()
                        .unwrap_or(format!("node {}", j.believed.node)),
                    j.believed.r,
                    j.reason
                ),
                Err(e) => format!("skipped: {e}"),
            };
            println!("{material} {hold} placed at {part}: {line}");
            (*part == TARGET, judged.ok())
        })
        .collect();
    let right: Vec<&HeldJudgement> = results
        .iter()
        .filter(|r| r.0)
        .filter_map(|r| r.1.as_ref())
        .collect();
    let wrong: Vec<&HeldJudgement> = results
        .iter()
        .filter(|r| !r.0)
        .filter_map(|r| r.1.as_ref())
        .collect();
    let decided =
        |js: &[&HeldJudgement], d: Decision| js.iter().filter(|j| j.decision == d).count();
    println!(
        "right grasps {}: confirmed {}, unsure {}, rejected {}; wrong grasps {}: confirmed {}, unsure {}, rejected {}",
        right.len(),
        decided(&right, Decision::Confirmed),
        decided(&right, Decision::Unsure),
        decided(&right, Decision::Rejected),
        wrong.len(),
        decided(&wrong, Decision::Confirmed),
        decided(&wrong, Decision::Unsure),
        decided(&wrong, Decision::Rejected),
    );
    for margin in [-0.1, 0.0, 0.02, 0.05, 0.1, 0.15] {
        let wins = |j: &&&HeldJudgement| j.margin >= margin;
        println!(
            "target winning by {margin:+.2}: right {}/{}, wrong {}/{}",
            right.iter().filter(wins).count(),
            right.len(),
            wrong.iter().filter(wins).count(),
            wrong.len()
        );
    }
    println!(
        "believed held right: right grasps {}/{}",
        right
            .iter()
            .filter(|j| j.believed.part.as_deref() == Some(TARGET))
            .count(),
        right.len()
    );
}
