//! `verify`: does the verdict tell a right grasp from a wrong one, and the
//! goal from what a user would confuse with it? (BENCHMARKS.md.)
//!
//! The cell plays the test rig: it places the second gripper by the truth,
//! and the verdicts see only the look after it.
//!
//! - **Grasps.** Per material and first hold of [`GRASP_HOLDS`], the cell
//!   holds the default pullover once, and a clone of it per placement takes
//!   the cloth with the second gripper, across the outline there: at the
//!   target ([`TARGET`]), at 5, 10 and 20 cm along the flat outline from it
//!   (alternately each way round), and at [`OTHER_PARTS`]; then carries it to the
//!   paper's goal. On the look there, two verdicts, both given the true
//!   first hold as the estimate's state (so that only the verdict is
//!   measured): the paper's (VI: the target's two-hold expectation, the
//!   better of its depth mirrors) and what is held
//!   ([`drape_verify::what_is_held`]: the target against every other node).
//!   Goals: of grasps 5 cm or more off, ≥ 90 % rejected; of grasps at the
//!   target, ≤ 5 % rejected.
//! - **Spreads.** Per material, the first gripper holds one part and the
//!   second takes another and carries it to the goal: both shoulders (the
//!   goal), and each of [`drape_verify::held::CONFUSIONS`]. On the look,
//!   the paper's verdict on "held at both shoulders" and the goal check
//!   ([`drape_verify::what_spread`]). Goals: ≥ 95 % of the wrong spreads
//!   refused (not confirmed), ≤ 5 % of the right ones.
//!
//! The vision module's garment is the tape-measured one (sizes off by the
//! cell's size error), its states the spring model's.

use std::fmt::Write as _;

use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Material, NodeId, Style};
use drape_geom::{Point3, Pose, Real};
use drape_grasp::{Frame, goal_pose};
use drape_physics::spring_model::HangParams;
use drape_predict::{Holds, Mirror, PredictedState, PredictionSet, predict};
use drape_robot::{Hand, Observation, Robot};
use drape_verify::held::{self, CONFUSIONS};
use drape_verify::{Decision, Expectation, VerifyParams, verify, what_is_held, what_spread};
use drape_world::cell::Cell;
use drape_world::scene::{SceneParams, outline_point};
use rayon::prelude::*;
use serde_json::{Value, json};

use crate::{BenchError, Outcome, wilson};

/// The first holds of the grasp half: a hem corner, the hem's middle and a
/// cuff, the starts of the episodes benchmark and one more.
pub const GRASP_HOLDS: [&str; 3] = ["node:10", "node:11", "node:15"];
/// The part the second gripper is meant to take.
pub const TARGET: &str = "left_shoulder";
/// Distances along the flat outline from the target, metres.
const ALONG_M: [Real; 3] = [0.05, 0.10, 0.20];
/// The other parts a grasp may take instead.
pub const OTHER_PARTS: [&str; 4] = ["neck", "left_armpit", "right_hem_corner", "right_cuff"];
/// How far inside the cloth along the approach the rig closes the jaws.
const JAW_DEPTH_M: Real = 0.025;

/// One look judged.
struct Judged {
    material: &'static str,
    /// The first hold, or the spread's parts.
    case: String,
    /// Where the second gripper took the cloth.
    placed: String,
    /// How far from the target along the outline (grasps), metres; 0 at
    /// the target, infinite at another part. Spreads: 0 right, else ∞.
    off_m: Real,
    /// The paper's verdict and its R.
    paper: Option<(Decision, Real)>,
    /// The judgement of what is held (grasps) or the goal check (spreads):
    /// its decision, the margin in R and what it believes held.
    held: Option<(Decision, Real, String)>,
}

/// The material's pullover, the vision module's garment and its states.
struct Setup {
    spec: GarmentSpec,
    model: GarmentModel,
    set: PredictionSet,
}

fn setup(material: Material, seed: u64) -> Result<Setup, String> {
    let spec = GarmentSpec {
        material,
        ..GarmentSpec::with_defaults(Style::Pullover)
    };
    let known = spec
        .perturbed(SceneParams::default().size_error, seed)
        .map_err(|e| e.to_string())?;
    let model = GarmentModel::build(&known).map_err(|e| e.to_string())?;
    let set = predict(&known, Holds::NodesAndMidpoints, true).map_err(|e| e.to_string())?;
    Ok(Setup { spec, model, set })
}

impl Setup {
    fn node(&self, part: &str) -> Result<NodeId, String> {
        self.model
            .part(part)
            .ok_or_else(|| format!("the pullover has no {part}"))
    }

    fn state(&self, hold: HoldSpec) -> Result<&PredictedState, String> {
        (self.set.states.iter())
            .find(|s| s.held == hold)
            .ok_or_else(|| format!("no state held at {hold}"))
    }
}

/// The second gripper of a clone of `cell` takes the cloth at the boundary
/// vertex `along_m` along the outline from `node`, across the outline
/// there, and carries it to the paper's goal; the look there and where the
/// gripper is. `None` when the jaws catch nothing.
fn place_and_carry(
    cell: &Cell,
    before: &Observation,
    node: NodeId,
    along_m: Real,
) -> Result<Option<(Observation, Point3)>, String> {
    let mut cell = cell.clone();
    let at = outline_point(cell.world(), node, along_m)
        .ok_or_else(|| format!("no outline point {along_m} m from node {node}"))?;
    let frame = Frame::from_normal_and_approach(&at.normal, &at.into_cloth)
        .ok_or("the outline point has no grasp frame")?;
    let grasp = Pose::from_parts(
        (at.world + at.into_cloth * JAW_DEPTH_M).coords.into(),
        frame.rotation(),
    );
    Robot::move_gripper(&mut cell, Hand::Second, &grasp).map_err(|e| e.to_string())?;
    if !Robot::close(&mut cell, Hand::Second).map_err(|e| e.to_string())? {
        return Ok(None);
    }
    let goal = goal_pose(before, &at.world);
    Robot::move_gripper(&mut cell, Hand::Second, &goal).map_err(|e| e.to_string())?;
    let look = cell.observe().map_err(|e| e.to_string())?;
    Ok(Some((look, Point3::from(goal.translation.vector))))
}

/// The paper's verdict on `state` also held at `node` by the second
/// gripper at `second_at`: the better of the two depth mirrors.
fn paper_verdict(
    look: &Observation,
    setup: &Setup,
    state: &PredictedState,
    node: NodeId,
    second_at: &Point3,
) -> Option<(Decision, Real)> {
    Mirror::BOTH
        .into_iter()
        .filter_map(|mirror| {
            let expected = Expectation::two_holds(
                &setup.model,
                state,
                mirror,
                look.world_from_grip(),
                node.index(),
                second_at,
                &HangParams::default(),
            )
            .ok()?;
            let verdict = verify(look, &expected, &VerifyParams::default()).ok()?;
            let r = (verdict.views.iter().flatten())
                .map(|v| v.overlap_ratio)
                .fold(Real::INFINITY, Real::min);
            Some((verdict.decision, if r.is_finite() { r } else { 0.0 }))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

/// The grasp half on one material and first hold.
fn grasps(
    material: (&'static str, Material),
    hold: HoldSpec,
    seed: u64,
) -> Result<Vec<Judged>, String> {
    let setup = setup(material.1, seed)?;
    let cell =
        Cell::hold(&setup.spec, hold, &SceneParams::default(), seed).map_err(|e| e.to_string())?;
    let before = cell.clone().observe().map_err(|e| e.to_string())?;
    let held_at = before.world_from_grip().translation.vector;
    let state = setup.state(hold)?;
    let target = setup.node(TARGET)?;
    let weights = hold.weights(&setup.model)?;
    let rivals = held::rivals(&setup.model, target.index(), &weights);
    let mut placements: Vec<(String, NodeId, Real, Real)> = vec![(TARGET.into(), target, 0.0, 0.0)];
    // Each distance one way round, alternately.
    for (k, d) in ALONG_M.into_iter().enumerate() {
        let along = if k % 2 == 0 { d } else { -d };
        placements.push((
            format!("{TARGET} {:+.0} cm", along * 100.0),
            target,
            along,
            d,
        ));
    }
    for part in OTHER_PARTS {
        placements.push((part.into(), setup.node(part)?, 0.0, Real::INFINITY));
    }
    // The placements branch off one hold, one a thread.
    let judged: Vec<Option<Judged>> = placements
        .into_par_iter()
        .map(
            |(placed, node, along, off_m)| -> Result<Option<Judged>, String> {
                let point = outline_point(cell.world(), node, along).ok_or("no outline point")?;
                // The first gripper's own cloth is no place for the second.
                if (point.world.coords - held_at).norm() < 0.05 {
                    return Ok(None);
                }
                let Some((look, second_at)) = place_and_carry(&cell, &before, node, along)? else {
                    eprintln!(
                        "verify/{} {hold} {placed}: the jaws caught nothing",
                        material.0
                    );
                    return Ok(None);
                };
                let paper = paper_verdict(&look, &setup, state, target, &second_at);
                let held = Mirror::BOTH
                    .into_iter()
                    .filter_map(|m| {
                        what_is_held(
                            &look,
                            &setup.model,
                            state,
                            m,
                            look.world_from_grip(),
                            &second_at,
                            target.index(),
                            &rivals,
                            &HangParams::default(),
                            &VerifyParams::default(),
                        )
                        .ok()
                    })
                    .max_by(|a, b| a.target.r.total_cmp(&b.target.r))
                    .map(|j| {
                        let believed = (j.believed.part.clone())
                            .unwrap_or(format!("node {}", j.believed.node));
                        (j.decision, j.margin, believed)
                    });
                let row = Judged {
                    material: material.0,
                    case: hold.to_string(),
                    placed,
                    off_m,
                    paper,
                    held,
                };
                eprintln!("verify/{} {}", row.material, line(&row));
                Ok(Some(row))
            },
        )
        .collect::<Result<_, String>>()?;
    Ok(judged.into_iter().flatten().collect())
}

/// The spread half: the first gripper holds `first`, the second takes
/// `second` and carries it to the goal.
fn spread(
    material: (&'static str, Material),
    first: &str,
    second: &str,
    seed: u64,
) -> Result<Judged, String> {
    let setup = setup(material.1, seed)?;
    let hold = HoldSpec::Node(setup.node(first)?);
    let cell =
        Cell::hold(&setup.spec, hold, &SceneParams::default(), seed).map_err(|e| e.to_string())?;
    let before = cell.clone().observe().map_err(|e| e.to_string())?;
    let (look, second_at) = place_and_carry(&cell, &before, setup.node(second)?, 0.0)?
        .ok_or_else(|| format!("the jaws caught nothing at {second}"))?;
    let goal = ("left_shoulder", "right_shoulder");
    let believed_first = setup.state(HoldSpec::Node(setup.node(goal.0)?))?;
    let paper = paper_verdict(
        &look,
        &setup,
        believed_first,
        setup.node(goal.1)?,
        &second_at,
    );
    let held = what_spread(
        &look,
        &setup.model,
        &setup.set,
        look.world_from_grip(),
        &second_at,
        goal,
        &CONFUSIONS,
        &HangParams::default(),
        &VerifyParams::default(),
    )
    .ok()
    .map(|j| {
        (
            j.decision,
            j.margin,
            format!("{} and {}", j.believed.0, j.believed.1),
        )
    });
    let right = [first, second] == [goal.0, goal.1];
    let row = Judged {
        material: material.0,
        case: format!("{first} and {second}"),
        placed: second.into(),
        off_m: if right { 0.0 } else { Real::INFINITY },
        paper,
        held,
    };
    eprintln!("verify/{} {}", row.material, line(&row));
    Ok(row)
}

fn line(j: &Judged) -> String {
    let paper = j
        .paper
        .map_or("-".into(), |(d, r)| format!("{d:?} (R {r:.2})"));
    let held = j.held.as_ref().map_or("-".into(), |(d, m, b)| {
        format!("{d:?} (margin {m:+.2}, believed {b})")
    });
    format!("{} | {} | {paper} | {held}", j.case, j.placed)
}

/// Rejected (grasps) or not confirmed (spreads) among `rows`, by one verdict.
fn refused(rows: &[&Judged], verdict: usize, grasps: bool) -> [usize; 2] {
    let decisions: Vec<Decision> = rows
        .iter()
        .filter_map(|j| match verdict {
            0 => j.paper.map(|p| p.0),
            _ => j.held.as_ref().map(|h| h.0),
        })
        .collect();
    let k = decisions
        .iter()
        .filter(|&&d| match grasps {
            true => d == Decision::Rejected,
            false => d != Decision::Confirmed,
        })
        .count();
    [k, decisions.len()]
}

/// Runs the protocol; `holds_limit` takes the first holds of [`GRASP_HOLDS`].
pub fn run(holds_limit: Option<usize>) -> Result<Outcome, BenchError> {
    let materials = [("stiff", Material::stiff()), ("soft", Material::soft())];
    let holds: Vec<HoldSpec> = GRASP_HOLDS
        .iter()
        .take(holds_limit.unwrap_or(GRASP_HOLDS.len()))
        .map(|h| h.parse().expect("the protocol's holds parse"))
        .collect();
    let mut spreads = vec![("left_shoulder", "right_shoulder")];
    spreads.extend(CONFUSIONS);
    // One cell per task: grasp cases first, the longer ones.
    let tasks: Vec<(usize, usize, usize)> = (0..materials.len())
        .flat_map(|m| (0..holds.len()).map(move |h| (0, m, h)))
        .chain((0..materials.len()).flat_map(|m| (0..spreads.len()).map(move |s| (1, m, s))))
        .collect();
    let results: Vec<Result<Vec<Judged>, String>> = tasks
        .par_iter()
        .map(|&(half, m, k)| {
            let seed = 7000 + 100 * m as u64 + k as u64;
            match half {
                0 => grasps(materials[m], holds[k], seed),
                _ => spread(materials[m], spreads[k].0, spreads[k].1, seed).map(|j| vec![j]),
            }
            .map_err(|e| format!("{}: {e}", materials[m].0))
        })
        .collect();
    let mut rows: [Vec<Judged>; 2] = [Vec::new(), Vec::new()];
    let mut failures = Vec::new();
    for (task, result) in tasks.iter().zip(results) {
        match result {
            Ok(judged) => rows[task.0].extend(judged),
            Err(e) => failures.push(e),
        }
    }
    let mut report = String::from(
        "The verdicts on looks the test rig made (the cell places the second gripper by the truth; \
         the verdicts see the look only, with the true first hold as their state). Grasps: refused \
         = rejected; spreads: refused = not confirmed.\n\n\
         | half | case | verdict | right refused | wrong refused (goal) |\n|---|---|---|---|---|\n",
    );
    let mut figures = serde_json::Map::new();
    let mut summary = Vec::new();
    for (half, name, goal) in [
        (0, "grasps", "≥ 90 %, right ≤ 5 %"),
        (1, "spreads", "≥ 95 %, right ≤ 5 %"),
    ] {
        let right: Vec<&Judged> = rows[half].iter().filter(|j| j.off_m <= 0.01).collect();
        let wrong: Vec<&Judged> = rows[half].iter().filter(|j| j.off_m >= 0.05).collect();
        let mut half_figures = serde_json::Map::new();
        for (v, verdict) in [
            "paper",
            if half == 0 {
                "what_is_held"
            } else {
                "goal_check"
            },
        ]
        .iter()
        .enumerate()
        {
            let [rk, rn] = refused(&right, v, half == 0);
            let [wk, wn] = refused(&wrong, v, half == 0);
            let share = |k: usize, n: usize| 100.0 * k as Real / n.max(1) as Real;
            half_figures.insert(
                verdict.to_string(),
                json!({
                    "right_refused": {"count": rk, "of": rn, "percent": share(rk, rn), "wilson95": wilson(rk, rn)},
                    "wrong_refused": {"count": wk, "of": wn, "percent": share(wk, wn), "wilson95": wilson(wk, wn)},
                }),
            );
            let _ = writeln!(
                report,
                "| {name} | pooled | {verdict} | {rk}/{rn} ({:.0} %) | {wk}/{wn} ({:.0} %) ({goal}) |",
                share(rk, rn),
                share(wk, wn)
            );
            summary.push(format!(
                "{name} {verdict}: wrong refused {wk}/{wn}, right {rk}/{rn}"
            ));
        }
        figures.insert(name.into(), Value::Object(half_figures));
    }
    report.push_str("\n| material | case | placed | paper | what is held / goal check |\n|---|---|---|---|---|\n");
    for j in rows.iter().flatten() {
        let _ = writeln!(report, "| {} | {} |", j.material, line(j));
    }
    if !failures.is_empty() {
        let _ = writeln!(report, "\nNot judged: {}", failures.join("; "));
    }
    figures.insert("not_judged".into(), json!(failures));
    Ok(Outcome {
        figures: Value::Object(figures),
        report_md: report,
        summary: summary.join("; "),
    })
}
