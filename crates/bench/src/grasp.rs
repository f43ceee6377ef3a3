//! `grasp`: paper Section V measured in the cell, the grasp half of the
//! `paper` protocol (BENCHMARKS.md).
//!
//! The holds and seeds are `paper`'s: every node and adjacent-node midpoint
//! of the default pullover, stiff and soft, scene `k` seeded `1000 + k`.
//! Each scene is simulated anew, since the grasp is executed in the live
//! cell. Per scene: the extended estimate on one look with the spring
//! model, then the grasp plan of its decision, and against the truth of
//! the target it names (a part, or the cloth's lowest point):
//!
//! - the grasp point's 3D error against the true target, metres, and its
//!   distance from the nearest point of the true cloth (the triangulation's
//!   own error, whichever cloth point the estimate's next point names);
//! - the angle of the approach Z from the true into-cloth direction, and of
//!   Y from the true cloth normal (either side), degrees, with the model
//!   frame and with the corrected one;
//! - the grasp executed: the second gripper closes at the grasp pose (the
//!   cell's grasp catches the cloth between its pads; it does not collide
//!   on the way in from the pre-grasp pose), and it counts as caught when
//!   the caught cloth's centre lies within 3 cm, in the flat garment, of
//!   the true target. (The cell has no slip: a caught garment stays caught
//!   when the first gripper lets go, so that is not measured.)
//!
//! Scenes whose decided state is right are reported apart: on them the
//! target named is the one sought. Each failure (not caught, or on a right
//! state a point error over 3 cm) keeps its grasp figures.

use std::fmt::Write as _;
use std::path::Path;

use drape_estimate::{EstimateParams, Estimator, PointKind};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Material};
use drape_geom::{Point3, Real};
use drape_grasp::{CorrectionSource, Frame, GraspParams, GraspPlan, plan_grasp};
use drape_predict::{Holds, Predictor, no_cloth_simulation};
use drape_world::Hand;
use drape_world::cell::Cell;
use drape_world::scene::{SceneParams, SceneTruth, SurfaceTruth};
use serde_json::{Value, json};

use crate::{BenchError, Outcome};

/// Caught within this distance of the true target, flat metres, counts.
const CATCH_TOLERANCE_M: Real = 0.03;
/// The ICRA 2023 cloth manipulation challenge's corner tolerance, metres.
const HIT_TOLERANCE_M: Real = 0.02;

/// One scene's grasp, measured.
struct GraspResult {
    hold: HoldSpec,
    state_right: bool,
    target: String,
    point_error_m: Real,
    /// Distance from the grasp point to the nearest cloth vertex, metres.
    surface_error_m: Real,
    /// Whether both cameras see the true target.
    target_visible: bool,
    /// Approach and normal errors, degrees: model frame, corrected frame.
    approach_deg: [Real; 2],
    normal_deg: [Real; 2],
    corrected: bool,
    caught: bool,
    caught_distance_m: Option<Real>,
    plan_seconds: Real,
}

/// The truth of what the plan grasps.
fn target_truth<'a>(truth: &'a SceneTruth, target: &PointKind) -> Option<&'a SurfaceTruth> {
    match target {
        PointKind::TargetPart { part, .. } => truth
            .parts
            .iter()
            .find(|p| &p.name == part)
            .map(|p| &p.surface),
        PointKind::LowestPoint => Some(&truth.lowest),
    }
}

/// Angles of a frame's approach from the true into-cloth direction, and of
/// its Y from the true normal (either side), degrees.
fn frame_errors(frame: &Frame, truth: &SurfaceTruth) -> (Real, Real) {
    let approach = frame.axis(2).angle(&truth.into_cloth).to_degrees();
    let normal = frame.axis(1).angle(&truth.normal).to_degrees();
    (approach, normal.min(180.0 - normal))
}

/// The true target's place in the flat garment: its node, or the lowest
/// vertex.
fn target_uv(cell: &Cell, target: &PointKind) -> drape_geom::Point2 {
    let world = cell.world();
    match target {
        PointKind::TargetPart { node, .. } => world.garment.nodes[*node as usize - 1],
        PointKind::LowestPoint => {
            let x = &world.sim.x;
            let lowest = (0..x.len())
                .min_by(|&a, &b| x[a].z.total_cmp(&x[b].z))
                .unwrap_or(0);
            world.mesh.uv[lowest]
        }
    }
}

/// One scene: simulate, estimate, plan, measure, execute.
fn run_scene(
    spec: &GarmentSpec,
    hold: HoldSpec,
    seed: u64,
    out: &Path,
    name: &str,
) -> Result<Option<GraspResult>, String> {
    let params = SceneParams::default();
    let mut cell = Cell::hold(spec, hold, &params, seed).map_err(|e| e.to_string())?;
    let views = cell.observe_views();
    let truth = cell.truth_in(&views);
    let grip = cell
        .world_from_grip(Hand::First)
        .ok_or("the first gripper holds nothing")?;
    let look = drape_robot::Observation::new(
        views.each_ref().map(|v| v.rgb_image()),
        cell.rig().clone(),
        grip,
    );
    // The vision module's garment: the tape-measured sizes, as in `paper`.
    let known = spec
        .perturbed(params.size_error, seed)
        .map_err(|e| e.to_string())?;
    let model = GarmentModel::build(&known).map_err(|e| e.to_string())?;
    let set = (Predictor::default())
        .predict(&known, Holds::NodesAndMidpoints, &no_cloth_simulation)
        .map_err(|e| e.to_string())?;
    let mut estimator =
        Estimator::new(set, model, EstimateParams::default()).map_err(|e| e.to_string())?;
    let estimate = estimator
        .estimate(std::slice::from_ref(&look))
        .map_err(|e| e.to_string())?;
    let state_right = estimate
        .decision
        .chosen
        .as_ref()
        .is_some_and(|c| c.held.within_half_edge(&hold));
    let start = std::time::Instant::now();
    let plan = match plan_grasp(
        &look,
        &estimate,
        estimator.set(),
        estimator.model(),
        &GraspParams::default(),
    ) {
        Ok(plan) => plan,
        Err(e) => {
            eprintln!("grasp/{name} {hold:<10} no grasp: {e}");
            return Ok(None);
        }
    };
    let plan_seconds = start.elapsed().as_secs_f64();
    let true_target = target_truth(&truth, &plan.target).ok_or("the target is not in the truth")?;
    let point = Point3::from(plan.point_in_world);
    let point_error_m = (point - true_target.world).norm();
    let surface_error_m = cell
        .world()
        .sim
        .x
        .iter()
        .map(|p| (p - point).norm())
        .fold(Real::INFINITY, Real::min);
    let (model_approach, model_normal) = frame_errors(&plan.model_frame, true_target);
    let (approach, normal) = frame_errors(&plan.corrected_frame, true_target);
    let sought = target_uv(&cell, &plan.target);
    let report = cell
        .grasp(&plan.world_from_grasp)
        .map_err(|e| e.to_string())?;
    let caught_distance_m = report.caught_uv.map(|uv| (uv - sought).norm());
    let caught = caught_distance_m.is_some_and(|d| d <= CATCH_TOLERANCE_M);
    let result = GraspResult {
        hold,
        state_right,
        target: target_name(&plan.target),
        point_error_m,
        surface_error_m,
        target_visible: true_target.visible.iter().all(|&v| v),
        approach_deg: [model_approach, approach],
        normal_deg: [model_normal, normal],
        corrected: !matches!(plan.correction.source, CorrectionSource::None { .. }),
        caught,
        caught_distance_m,
        plan_seconds,
    };
    if !caught || (state_right && point_error_m > CATCH_TOLERANCE_M) {
        let dir = out.join(format!(
            "failures/grasp/{name}/{}",
            hold.to_string().replace(':', "_")
        ));
        write_failure(&dir, &look, &plan)?;
    }
    Ok(Some(result))
}

fn target_name(target: &PointKind) -> String {
    match target {
        PointKind::TargetPart { part, .. } => part.clone(),
        PointKind::LowestPoint => "lowest_point".into(),
    }
}

fn write_failure(
    dir: &Path,
    look: &drape_robot::Observation,
    plan: &GraspPlan,
) -> Result<(), String> {
    let path = |f: &str| dir.join(f).display().to_string();
    drape_io::grasp::write_grasp(&path("grasp.json"), plan, 0.0, json!({}))
        .map_err(|e| e.to_string())?;
    let [left, right] = drape_grasp::overlay::grasp_figures(look, plan);
    for (file, image) in [("grasp_left.png", &left), ("grasp_right.png", &right)] {
        drape_io::image::write_png(&path(file), image).map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn quantile(values: &[Real], q: Real) -> Real {
    if values.is_empty() {
        return Real::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(Real::total_cmp);
    v[((v.len() - 1) as Real * q).round() as usize]
}

/// Median and 95th percentile, as JSON and as text.
fn spread(values: &[Real], scale: Real, unit: &str) -> (Value, String) {
    let (m, p) = (
        quantile(values, 0.5) * scale,
        quantile(values, 0.95) * scale,
    );
    (
        json!({"median": m, "p95": p, "n": values.len()}),
        format!("{m:.1} {unit} / {p:.1} {unit}"),
    )
}

/// The figures of a group of scenes, and its Markdown table row's cells.
fn figures_of(results: &[&GraspResult]) -> (Value, String) {
    let n = results.len();
    let col = |f: &dyn Fn(&GraspResult) -> Real| results.iter().map(|r| f(r)).collect::<Vec<_>>();
    let (point, point_text) = spread(&col(&|r| r.point_error_m), 100.0, "cm");
    let (surface, surface_text) = spread(&col(&|r| r.surface_error_m), 100.0, "cm");
    let (model_approach, model_approach_text) = spread(&col(&|r| r.approach_deg[0]), 1.0, "°");
    let (approach, approach_text) = spread(&col(&|r| r.approach_deg[1]), 1.0, "°");
    let (normal, normal_text) = spread(&col(&|r| r.normal_deg[1]), 1.0, "°");
    let count = |f: &dyn Fn(&GraspResult) -> bool| results.iter().filter(|r| f(r)).count();
    let hits = count(&|r| r.point_error_m <= HIT_TOLERANCE_M);
    let caught = count(&|r| r.caught);
    let corrected = count(&|r| r.corrected);
    let pct = |k: usize| 100.0 * k as Real / n.max(1) as Real;
    let value = json!({
        "scenes": n,
        "grasp_error_cm": point,
        "surface_error_cm": surface,
        "approach_error_deg": {"model": model_approach, "corrected": approach},
        "normal_error_deg": normal,
        "hit_2cm": hits,
        "caught": caught,
        "corrected": corrected,
    });
    let text = format!(
        "{n} | {point_text} | {surface_text} | {hits} ({:.0} %) | {model_approach_text} | {approach_text} | {normal_text} | {caught} ({:.0} %) | {corrected}",
        pct(hits),
        pct(caught)
    );
    (value, text)
}

/// Runs the protocol.
pub fn run(out: &Path, holds_limit: Option<usize>) -> Result<Outcome, BenchError> {
    let mut figures = serde_json::Map::new();
    let mut report = String::from(
        "The grasp half of `paper` (BENCHMARKS.md): per scene, the grasp of the extended estimate's \
         decision (spring model, one look) against the truth of the target it names; the grasp \
         executed in the cell.\n\n\
         | material | scenes | state | n | point error median / p95 | off the cloth | within 2 cm | approach, model frame, median / p95 | approach, corrected | normal, corrected | caught (3 cm) | corrected |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut summary = Vec::new();
    let mut plan_seconds = Vec::new();
    for (material, name) in [(Material::stiff(), "stiff"), (Material::soft(), "soft")] {
        let failed = |reason: String| BenchError::Stage {
            stage: format!("grasp/{name}"),
            reason,
        };
        let (spec, holds) = crate::paper::pullover_holds(material).map_err(failed)?;
        let take = holds_limit.unwrap_or(holds.len()).min(holds.len());
        let mut results = Vec::new();
        let mut no_grasp = 0;
        for (k, hold) in holds.iter().take(take).enumerate() {
            let start = std::time::Instant::now();
            match run_scene(&spec, *hold, 1000 + k as u64, out, name)
                .map_err(|e| failed(format!("{hold}: {e}")))?
            {
                Some(r) => {
                    eprintln!(
                        "grasp/{name} {:>3}/{take} {hold:<10} {} state {} point {:.1} cm (cloth {:.1} cm) approach {:.0}° → {:.0}° normal {:.0}° {} ({:.1} s)",
                        k + 1,
                        r.target,
                        if r.state_right { "right" } else { "wrong" },
                        r.point_error_m * 100.0,
                        r.surface_error_m * 100.0,
                        r.approach_deg[0],
                        r.approach_deg[1],
                        r.normal_deg[1],
                        if r.caught { "caught" } else { "missed" },
                        start.elapsed().as_secs_f64()
                    );
                    plan_seconds.push(r.plan_seconds);
                    results.push(r);
                }
                None => no_grasp += 1,
            }
        }
        let all: Vec<&GraspResult> = results.iter().collect();
        let right: Vec<&GraspResult> = results.iter().filter(|r| r.state_right).collect();
        let seen: Vec<&GraspResult> = right.iter().copied().filter(|r| r.target_visible).collect();
        let (all_value, all_text) = figures_of(&all);
        let (right_value, right_text) = figures_of(&right);
        let (seen_value, seen_text) = figures_of(&seen);
        let _ = writeln!(report, "| {name} | {take} | any | {all_text} |");
        let _ = writeln!(report, "| {name} | {take} | right | {right_text} |");
        let _ = writeln!(
            report,
            "| {name} | {take} | right, target seen | {seen_text} |"
        );
        summary.push(format!(
            "{name}: {}/{} caught, {} of {} right states",
            all.iter().filter(|r| r.caught).count(),
            take,
            right.iter().filter(|r| r.caught).count(),
            right.len()
        ));
        figures.insert(
            name.into(),
            json!({"scenes": take, "no_grasp": no_grasp, "all": all_value, "state_right": right_value, "state_right_target_seen": seen_value,
                   "per_scene": results.iter().map(|r| json!({
                       "hold": r.hold.to_string(), "state_right": r.state_right, "target": r.target,
                       "grasp_error_m": r.point_error_m, "surface_error_m": r.surface_error_m,
                       "target_visible": r.target_visible,
                       "approach_error_deg": {"model": r.approach_deg[0], "corrected": r.approach_deg[1]},
                       "normal_error_deg": {"model": r.normal_deg[0], "corrected": r.normal_deg[1]},
                       "caught": r.caught, "caught_distance_m": r.caught_distance_m,
                   })).collect::<Vec<_>>()}),
        );
    }
    let (plan_value, plan_text) = spread(&plan_seconds, 1e6, "µs");
    figures.insert("plan_us".into(), plan_value);
    let _ = writeln!(
        report,
        "\nThe paper: approach 40° off before correction and under 5° after (stiff); 20° (soft), the \
         grasp still succeeded. Plan time per scene, median / p95: {plan_text}.\n\n\
         `off the cloth` is the grasp point's distance from the nearest point of the true cloth: the \
         triangulation's own error, whatever point the estimate named. The cell's grasp catches the \
         cloth between the pads at the pose; it has no collision on the way in and no slip."
    );
    Ok(Outcome {
        figures: Value::Object(figures),
        report_md: report,
        summary: summary.join("; "),
    })
}
