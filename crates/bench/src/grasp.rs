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

use drape_trial::target_truth;

use crate::{BenchError, Outcome, wilson};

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
    /// Whether the grasp was carried out in the cell.
    executed: bool,
    /// With depth: the decided shape's target and the registered one, each
    /// from the true target, metres.
    registration_m: Option<[Real; 2]>,
    plan_seconds: Real,
}

/// Which of the plan's paths.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Path_ {
    /// The look with each camera's depth: the decided shape registered.
    Depth,
    /// The same look without depth: Section V on the outline.
    Outline,
}

impl Path_ {
    fn name(self) -> &'static str {
        match self {
            Path_::Depth => "depth",
            Path_::Outline => "outline",
        }
    }
}

/// One path's attempt at a scene.
enum Attempt {
    /// A plan, measured.
    Planned(GraspResult),
    /// No plan; `hidden` when the plan named its target hidden.
    Refused {
        hidden: bool,
        state_right: bool,
        target_visible: bool,
    },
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
        PointKind::TargetPart { node, .. } => world.garment.nodes[node.index()],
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
) -> Result<Vec<Attempt>, String> {
    let params = SceneParams::default();
    let mut cell = Cell::hold(spec, hold, &params, seed).map_err(|e| e.to_string())?;
    let views = cell.observe_views();
    let truth = cell.truth_in(&views);
    let grip = cell
        .world_from_grip(Hand::First)
        .ok_or("the first gripper holds nothing")?;
    let depth = views
        .each_ref()
        .map(|v| v.sensor_depth.as_ref().map(|s| s.depth.clone()));
    let look = drape_robot::Observation::new(
        views.each_ref().map(|v| v.rgb_image()),
        cell.rig().clone(),
        grip,
    )
    .and_then(|look| look.with_depth(depth))
    .map_err(|e| e.to_string())?;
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
    let sought_visible =
        |kind: &PointKind| target_truth(&truth, kind).is_some_and(|t| t.visible.iter().all(|&v| v));
    let decided_kind = estimate
        .decision
        .chosen
        .as_ref()
        .and_then(|c| c.next.as_ref())
        .and_then(|n| match n {
            drape_estimate::NextTarget::Agreed(seen) => Some(seen.kind.clone()),
            drape_estimate::NextTarget::Disagree { .. } => None,
        });
    let target_visible = decided_kind.as_ref().is_some_and(sought_visible);
    // The outline-only path: the same look without its depth, planned and
    // measured, not executed (the cell is taken by the depth path's grasp).
    let outline_look = look.clone().without_depth();
    let mut attempts = Vec::new();
    for (path, look) in [(Path_::Depth, &look), (Path_::Outline, &outline_look)] {
        let start = std::time::Instant::now();
        let planned = plan_grasp(
            look,
            &estimate,
            estimator.set(),
            estimator.model(),
            &GraspParams::default(),
        );
        let plan_seconds = start.elapsed().as_secs_f64();
        let plan = match planned {
            Ok(plan) => plan,
            Err(e) => {
                eprintln!("grasp/{name} {hold:<10} {} no grasp: {e}", path.name());
                attempts.push(Attempt::Refused {
                    hidden: matches!(e, drape_grasp::GraspError::TargetHidden { .. }),
                    state_right,
                    target_visible,
                });
                continue;
            }
        };
        let execute = path == Path_::Depth;
        attempts.push(Attempt::Planned(measure(
            &mut cell,
            &truth,
            &plan,
            look,
            hold,
            state_right,
            plan_seconds,
            execute,
            out,
            &format!("{name}/{}", path.name()),
        )?));
    }
    Ok(attempts)
}

/// The plan against the truth; executed in the cell when `execute`.
fn measure(
    cell: &mut Cell,
    truth: &SceneTruth,
    plan: &GraspPlan,
    look: &drape_robot::Observation,
    hold: HoldSpec,
    state_right: bool,
    plan_seconds: Real,
    execute: bool,
    out: &Path,
    name: &str,
) -> Result<GraspResult, String> {
    let true_target = target_truth(truth, &plan.target).ok_or("the target is not in the truth")?;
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
    let sought = target_uv(cell, &plan.target);
    let caught_distance_m = match execute {
        true => {
            let report = cell
                .grasp(&plan.world_from_grasp)
                .map_err(|e| e.to_string())?;
            report.caught_uv.map(|uv| (uv - sought).norm())
        }
        false => None,
    };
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
        executed: execute,
        registration_m: match &plan.depth {
            drape_grasp::DepthSource::Measured {
                predicted: Some(predicted),
                registered: Some(registered),
                ..
            } => {
                Some([predicted, registered].map(|p| (Point3::from(*p) - true_target.world).norm()))
            }
            _ => None,
        },
        plan_seconds,
    };
    if (execute && !caught) || (state_right && point_error_m > CATCH_TOLERANCE_M) {
        let dir = out.join(format!(
            "failures/grasp/{name}/{}",
            hold.to_string().replace(':', "_")
        ));
        write_failure(&dir, look, plan)?;
    }
    Ok(result)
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
    drape_io::grasp::write_grasp(dir.join("grasp.json"), plan, 0.0, json!({}))
        .map_err(|e| e.to_string())?;
    let [left, right] = drape_grasp::overlay::grasp_figures(look, plan);
    for (file, image) in [("grasp_left.png", &left), ("grasp_right.png", &right)] {
        drape_io::image::write_png(dir.join(file), image).map_err(|e| e.to_string())?;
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

/// The median's 95 % interval from the order statistics (the binomial's
/// normal approximation), in `scale` units.
fn median_interval(values: &[Real], scale: Real) -> [Real; 2] {
    let n = values.len();
    if n == 0 {
        return [Real::NAN; 2];
    }
    let mut v = values.to_vec();
    v.sort_by(Real::total_cmp);
    let half = 0.98 * (n as Real).sqrt();
    let lo = ((n as Real / 2.0 - half).floor().max(0.0)) as usize;
    let hi = ((n as Real / 2.0 + half).ceil() as usize).min(n - 1);
    [v[lo] * scale, v[hi] * scale]
}

/// Runs the protocol.
pub fn run(out: &Path, holds_limit: Option<usize>) -> Result<Outcome, BenchError> {
    use rayon::prelude::*;
    let mut figures = serde_json::Map::new();
    let mut report = String::from(
        "The grasp half of `paper` (BENCHMARKS.md): per scene, the grasp of the extended estimate's \
         decision (spring model, one look) against the truth of the target it names. Two paths on \
         the same look: `depth`, with each camera's sensor depth (a target the registered shape \
         hides refused, Section V's point read off the measured cloth), executed in the cell; `outline`, the same \
         look without depth (Section V on the outline), measured, not executed.\n\n\
         | material | path | state | n | point error median / p95 | off the cloth | within 2 cm | approach, model frame, median / p95 | approach, corrected | normal, corrected | caught (3 cm) | corrected |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut summary = Vec::new();
    let mut plan_seconds = Vec::new();
    let mut pooled: [Vec<Attempt>; 2] = [Vec::new(), Vec::new()];
    for (material, name) in [(Material::stiff(), "stiff"), (Material::soft(), "soft")] {
        let failed = |reason: String| BenchError::Stage {
            stage: format!("grasp/{name}"),
            reason,
        };
        let (spec, holds) = crate::paper::pullover_holds(material).map_err(failed)?;
        let take = holds_limit.unwrap_or(holds.len()).min(holds.len());
        // One scene per core: each is its own cell, seeded by its index.
        let scenes: Vec<Result<Vec<Attempt>, String>> = (0..take)
            .into_par_iter()
            .map(|k| {
                let start = std::time::Instant::now();
                let hold = holds[k];
                let attempts = run_scene(&spec, hold, 1000 + k as u64, out, name)
                    .map_err(|e| format!("{hold}: {e}"))?;
                for (a, path) in attempts.iter().zip(["depth", "outline"]) {
                    if let Attempt::Planned(r) = a {
                        let registered = r.registration_m.map_or(String::new(), |[p, g]| {
                            format!(" target {:.1} → {:.1} cm registered", p * 100.0, g * 100.0)
                        });
                        eprintln!(
                            "grasp/{name} {:>3}/{take} {hold:<10} {path:<7} {} state {} point {:.1} cm (cloth {:.1} cm){registered} approach {:.0}° → {:.0}° normal {:.0}° {} ({:.1} s)",
                            k + 1,
                            r.target,
                            if r.state_right { "right" } else { "wrong" },
                            r.point_error_m * 100.0,
                            r.surface_error_m * 100.0,
                            r.approach_deg[0],
                            r.approach_deg[1],
                            r.normal_deg[1],
                            match (r.executed, r.caught) {
                                (false, _) => "not executed",
                                (true, true) => "caught",
                                (true, false) => "missed",
                            },
                            start.elapsed().as_secs_f64()
                        );
                    }
                }
                Ok(attempts)
            })
            .collect();
        let mut by_path: [Vec<Attempt>; 2] = [Vec::new(), Vec::new()];
        for scene in scenes {
            for (k, a) in scene.map_err(failed)?.into_iter().enumerate() {
                by_path[k.min(1)].push(a);
            }
        }
        for (k, path) in ["depth", "outline"].into_iter().enumerate() {
            let (value, rows, line) = path_figures(&by_path[k], name, path, take);
            report.push_str(&rows);
            summary.push(line);
            figures.insert(format!("{name}_{path}"), value);
        }
        for a in by_path[0].iter() {
            if let Attempt::Planned(r) = a {
                plan_seconds.push(r.plan_seconds);
            }
        }
        for (k, attempts) in by_path.into_iter().enumerate() {
            pooled[k].extend(attempts);
        }
    }
    for (k, path) in ["depth", "outline"].into_iter().enumerate() {
        let (value, rows, _) = path_figures(&pooled[k], "both", path, 0);
        report.push_str(&rows);
        figures.insert(format!("both_{path}"), value);
    }
    let (plan_value, plan_text) = spread(&plan_seconds, 1e6, "µs");
    figures.insert("plan_us".into(), plan_value);
    let _ = writeln!(report, "\n{}", hidden_table(&pooled));
    let _ = writeln!(
        report,
        "\nThe paper: approach 40° off before correction and under 5° after (stiff); 20° (soft), the \
         grasp still succeeded. Plan time per scene with depth (registration included), median / p95: \
         {plan_text}.\n\n\
         `off the cloth` is the grasp point's distance from the nearest point of the true cloth. The \
         cell's grasp catches the cloth between the pads at the pose; it has no collision on the way \
         in and no slip. Intervals are 95 %: Wilson's for shares, the order statistics' for medians."
    );
    Ok(Outcome {
        figures: Value::Object(figures),
        report_md: report,
        summary: summary.join("; "),
    })
}

/// One path's figures over `attempts`: JSON, the Markdown rows, a summary.
fn path_figures(
    attempts: &[Attempt],
    name: &str,
    path: &str,
    take: usize,
) -> (Value, String, String) {
    let results: Vec<&GraspResult> = attempts
        .iter()
        .filter_map(|a| match a {
            Attempt::Planned(r) => Some(r),
            Attempt::Refused { .. } => None,
        })
        .collect();
    let right: Vec<&GraspResult> = results.iter().copied().filter(|r| r.state_right).collect();
    let seen: Vec<&GraspResult> = right.iter().copied().filter(|r| r.target_visible).collect();
    let mut rows = String::new();
    let mut value = serde_json::Map::new();
    for (group, set) in [
        ("any", &results),
        ("right", &right),
        ("right, target seen", &seen),
    ] {
        let (v, text) = figures_of(set);
        let _ = writeln!(rows, "| {name} | {path} | {group} | {text} |");
        value.insert(group.replace(", ", "_").replace(' ', "_"), v);
    }
    let errors: Vec<Real> = seen.iter().map(|r| r.point_error_m).collect();
    let approach: Vec<Real> = seen.iter().map(|r| r.approach_deg[1]).collect();
    let caught = seen.iter().filter(|r| r.caught).count();
    value.insert(
        "right_target_seen_intervals".into(),
        json!({
            "grasp_error_median_cm": median_interval(&errors, 100.0),
            "approach_median_deg": median_interval(&approach, 1.0),
            "caught_pct": wilson(caught, seen.iter().filter(|r| r.executed).count()),
        }),
    );
    // Where registering took the target, on the right states.
    let moved: Vec<[Real; 2]> = right.iter().filter_map(|r| r.registration_m).collect();
    let from_truth =
        |k: usize| quantile(&moved.iter().map(|m| m[k]).collect::<Vec<_>>(), 0.5) * 100.0;
    let closer = moved.iter().filter(|m| m[1] < m[0]).count();
    value.insert(
        "right_target_from_truth_cm".into(),
        json!({"n": moved.len(), "decided_shape_median": from_truth(0), "registered_median": from_truth(1), "registered_closer": closer}),
    );
    if !moved.is_empty() {
        let _ = writeln!(
            rows,
            "| {name} | {path} | right: the target from the truth | {} | decided shape {:.1} cm, registered {:.1} cm (median); registered nearer in {closer} | | | | | | | |",
            moved.len(),
            from_truth(0),
            from_truth(1)
        );
    }
    let hidden = hidden_counts(attempts);
    value.insert("hidden".into(), json!(hidden));
    value.insert("scenes".into(), json!(take));
    value.insert(
        "per_scene".into(),
        results
            .iter()
            .map(|r| json!({
                "hold": r.hold.to_string(), "state_right": r.state_right, "target": r.target,
                "grasp_error_m": r.point_error_m, "surface_error_m": r.surface_error_m,
                "target_visible": r.target_visible,
                "approach_error_deg": {"model": r.approach_deg[0], "corrected": r.approach_deg[1]},
                "normal_error_deg": {"model": r.normal_deg[0], "corrected": r.normal_deg[1]},
                "executed": r.executed, "caught": r.caught, "caught_distance_m": r.caught_distance_m,
                "target_from_truth_m": r.registration_m.map(|[p, g]| json!({"decided_shape": p, "registered": g})),
            }))
            .collect(),
    );
    let line = format!(
        "{name} {path}: right states with the target seen {} (median {:.1} cm), caught {}/{}; hidden targets named hidden {}/{}",
        seen.len(),
        quantile(&errors, 0.5) * 100.0,
        caught,
        seen.iter().filter(|r| r.executed).count(),
        hidden.named,
        hidden.hidden,
    );
    (Value::Object(value), rows, line)
}

/// Of the right states, those whose target the cameras do not both see
/// (`hidden`) and how many of them the plan named hidden; and of those
/// whose target both see, how many it named hidden all the same.
#[derive(serde::Serialize)]
struct HiddenCounts {
    hidden: usize,
    named: usize,
    seen: usize,
    named_wrongly: usize,
}

fn hidden_counts(attempts: &[Attempt]) -> HiddenCounts {
    let mut c = HiddenCounts {
        hidden: 0,
        named: 0,
        seen: 0,
        named_wrongly: 0,
    };
    for a in attempts {
        let (right, visible, named) = match a {
            Attempt::Planned(r) => (r.state_right, r.target_visible, false),
            Attempt::Refused {
                hidden,
                state_right,
                target_visible,
            } => (*state_right, *target_visible, *hidden),
        };
        if !right {
            continue;
        }
        match visible {
            false => {
                c.hidden += 1;
                c.named += usize::from(named);
            }
            true => {
                c.seen += 1;
                c.named_wrongly += usize::from(named);
            }
        }
    }
    c
}

/// The hidden targets' table, both materials pooled.
fn hidden_table(pooled: &[Vec<Attempt>; 2]) -> String {
    let mut text = String::from(
        "| path | right states, target hidden | named hidden | 95 % | target seen | named hidden wrongly |\n|---|---|---|---|---|---|\n",
    );
    for (k, path) in ["depth", "outline"].into_iter().enumerate() {
        let c = hidden_counts(&pooled[k]);
        let [lo, hi] = wilson(c.named, c.hidden);
        let _ = writeln!(
            text,
            "| {path} | {} | {} | {lo:.0}–{hi:.0} % | {} | {} |",
            c.hidden, c.named, c.seen, c.named_wrongly
        );
    }
    text
}
