//! `episodes`: the closed loop in the cell (BENCHMARKS.md).
//!
//! Each episode sets up the cell with the default pullover held by the
//! first gripper, gives the vision module the tape-measured garment and its
//! prediction set, and runs the controller ([`drape_episode::run_episode`])
//! until it stops. Then the cell's truth judges it ([`drape_trial::judge`]): it succeeded
//! when each gripper holds cloth whose centre lies within 3 cm, in the flat
//! garment, of a different true shoulder, and the grippers are at least
//! 70 % of the flat shoulder distance apart (spread). Two sets of first
//! holds, drawn per seed: near the hem (the paper's start: within 10 cm,
//! flat, of the hem line) and anywhere on the garment.

use std::fmt::Write as _;
use std::path::Path;

use drape_episode::{Action, Episode, EpisodeParams, HiddenThen, Outcome as EpisodeOutcome};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Material, Style};
use drape_geom::Real;
use drape_predict::{PredictionSet, Predictor};
use drape_verify::Decision;
use drape_world::scene::SceneParams;
use serde::Serialize;
use serde_json::{Value, json};

use drape_trial::{
    EpisodeRun, EpisodeSetup, HeldTruth, SHOULDER_TOLERANCE_M, belief_right, prediction_set,
    run_one,
};

use crate::{BenchError, Outcome, wilson};

/// The tape measure's seed of the benchmark's garments.
const MEASURE_SEED: u64 = 7000;

/// A first hold drawn from `seed`: a node or adjacent-node midpoint near
/// the hem (within 10 cm, flat, of its lowest line), or anywhere.
pub fn first_hold(model: &GarmentModel, seed: u64, near_hem: bool) -> HoldSpec {
    let holds: Vec<HoldSpec> =
        drape_predict::hold_specs(model, drape_predict::Holds::NodesAndMidpoints);
    let hem_v = model
        .nodes
        .iter()
        .map(|p| p.y)
        .fold(Real::INFINITY, Real::min);
    let eligible: Vec<HoldSpec> = holds
        .into_iter()
        .filter(|h| {
            !near_hem
                || h.weights(model).is_ok_and(|w| {
                    let v: Real = w.iter().map(|&(i, wi)| model.nodes[i].y * wi).sum();
                    v - hem_v <= 0.10
                })
        })
        .collect();
    // SplitMix64 of the seed picks one.
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    eligible[(z % eligible.len() as u64) as usize]
}

/// The verdicts while the garment still hung from its first hold, against
/// whether the state acted on was right there (within half an edge of the
/// first hold): (wrong states caught, wrong states acted on, right states
/// rejected, right states verified). After the first release the truth of
/// the hold is not the first hold's, and verdicts are not counted.
fn confusion(episode: &Episode, first: &HoldSpec) -> [usize; 4] {
    let mut counts = [0; 4];
    for step in &episode.steps {
        let state = step.estimate.as_ref().and_then(|e| e.state.as_ref());
        let state: Option<HoldSpec> = state.and_then(|s| s.parse().ok());
        if let (Some(verdict), Some(state)) = (&step.verdict, state) {
            let rejected = usize::from(verdict.decision == Decision::Rejected);
            match state.within_half_edge(first) {
                false => [counts[0], counts[1]] = [counts[0] + rejected, counts[1] + 1],
                true => [counts[2], counts[3]] = [counts[2] + rejected, counts[3] + 1],
            }
        }
        if step
            .actions
            .iter()
            .any(|a| matches!(a.action, Action::Release { .. }))
        {
            break;
        }
    }
    counts
}

/// The verdicts against what each verified grasp truly caught: right when
/// the caught cloth lies within [`SHOULDER_TOLERANCE_M`] of the shoulder
/// aimed at. Same order as [`confusion`].
fn grasp_confusion(episode: &Episode, grasps: &[HeldTruth]) -> [usize; 4] {
    let mut counts = [0; 4];
    let mut caught = grasps.iter();
    for step in &episode.steps {
        for timed in &step.actions {
            let Action::Grasp {
                target,
                caught: true,
                ..
            } = &timed.action
            else {
                continue;
            };
            let Some(truth) = caught.next() else {
                return counts;
            };
            let Some(verdict) = &step.verdict else {
                continue;
            };
            let k = match target.as_str() {
                "left_shoulder" => 0,
                "right_shoulder" => 1,
                _ => continue,
            };
            let rejected = usize::from(verdict.decision == Decision::Rejected);
            match truth.shoulder_distance_m[k] <= SHOULDER_TOLERANCE_M {
                false => [counts[0], counts[1]] = [counts[0] + rejected, counts[1] + 1],
                true => [counts[2], counts[3]] = [counts[2] + rejected, counts[3] + 1],
            }
        }
    }
    counts
}

/// How an episode went on after the plan found a target hidden, if it
/// did: whether a later grasp aimed at a part once hidden (the turns
/// revealed it), and whether one was given up.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct HiddenCourse {
    /// A later grasp aimed at a part found hidden before.
    pub revealed: bool,
    /// A hidden part was given up at its hold.
    pub given_up: bool,
}

/// [`HiddenCourse`] of `episode`; `None` when no target was found hidden.
pub fn hidden_course(episode: &Episode) -> Option<HiddenCourse> {
    let steps = &episode.steps;
    let first = steps.iter().position(|s| s.hidden.is_some())?;
    let revealed = steps[first..].iter().enumerate().any(|(i, s)| {
        s.hidden.as_ref().is_some_and(|h| {
            (steps[first + i + 1..].iter())
                .any(|later| later.grasp.as_ref().is_some_and(|g| g.target == h.part))
        })
    });
    let given_up = (steps.iter()).any(|s| {
        s.hidden
            .as_ref()
            .is_some_and(|h| h.then == HiddenThen::GivenUp)
    });
    Some(HiddenCourse { revealed, given_up })
}

/// How `drape bench episodes` runs: its size, the vision module's
/// predictor, the threads, and the cell and controller of every episode.
#[derive(Clone, Debug)]
pub struct EpisodesConfig {
    /// Seeds per material and per set of first holds. Default 50 (200
    /// episodes, BENCHMARKS.md).
    pub seeds: usize,
    /// The vision module's prediction model and shapes.
    pub predictor: Predictor,
    /// Episodes run at once, one a thread. Default one per core. The
    /// figures do not depend on it (each episode is its own cell, seeded).
    pub threads: usize,
    /// The cell of every episode. Default the default cell.
    pub scene: SceneParams,
    /// The controller's budget and choices. Default the default controller.
    pub episode: EpisodeParams,
}

impl Default for EpisodesConfig {
    fn default() -> Self {
        EpisodesConfig {
            seeds: 50,
            predictor: Predictor::default(),
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            scene: SceneParams::default(),
            episode: EpisodeParams::default(),
        }
    }
}

/// The sets of first holds: near the hem, and anywhere.
const FIRST_HOLDS: [(bool, &str); 2] = [(true, "near_hem"), (false, "anywhere")];
/// The materials.
const MATERIALS: [&str; 2] = ["stiff", "soft"];

/// One episode of the benchmark, before it runs.
struct Planned {
    material: usize,
    set: usize,
    setup: EpisodeSetup,
}

/// `drape bench episodes --out D [--seeds N]`: `config.seeds` seeds per
/// material and set of first holds, `config.threads` episodes at a time,
/// with a progress line and the time left on stderr.
pub fn run(out: &Path, config: &EpisodesConfig) -> Result<Outcome, BenchError> {
    let stage = |what: String| {
        move |reason: String| BenchError::Stage {
            stage: format!("episodes/{what}"),
            reason,
        }
    };
    let mut specs = Vec::new();
    let mut sets = Vec::new();
    let mut planned = Vec::new();
    for (m, name) in MATERIALS.iter().enumerate() {
        let spec = GarmentSpec {
            material: Material::preset(name).map_err(|e| stage(name.to_string())(e.to_string()))?,
            ..GarmentSpec::with_defaults(Style::Pullover)
        };
        let model =
            GarmentModel::build(&spec).map_err(|e| stage(name.to_string())(e.to_string()))?;
        // One tape measurement per garment, as a user measures theirs once:
        // every episode of a material has the same measured garment, and
        // its set is made once, before the episodes run.
        let known = spec
            .perturbed(config.scene.size_error, MEASURE_SEED)
            .map_err(|e| stage(name.to_string())(e.to_string()))?;
        sets.push(prediction_set(&known, config.predictor).map_err(stage(name.to_string()))?);
        for (s, &(near_hem, _)) in FIRST_HOLDS.iter().enumerate() {
            for k in 0..config.seeds {
                let seed = 7000 + k as u64 + if near_hem { 0 } else { 500 };
                planned.push(Planned {
                    material: m,
                    set: s,
                    setup: EpisodeSetup {
                        spec: spec.clone(),
                        hold: first_hold(&model, seed, near_hem),
                        seed,
                        measure_seed: MEASURE_SEED,
                        scene: config.scene,
                    },
                });
            }
        }
        specs.push(spec);
    }
    let runs = run_parallel(out, &planned, &sets, config)?;
    let mut figures = serde_json::Map::new();
    figures.insert("model".into(), json!(config.predictor.model.name()));
    figures.insert("shapes".into(), json!(config.predictor.shapes));
    let mut report = format!(
        "The closed loop in the cell (BENCHMARKS.md, `episodes`): the {} model ({} shapes per \
         hold), the default controller; success = both shoulders held within 3 cm, spread. \
         Believed done, wrongly: episodes that ended believing both shoulders held when the \
         truth says otherwise; end belief: what the controller believed each gripper held at \
         the end, against the part nearest the held cloth; met a hidden target: episodes in \
         which the plan found a target hidden, of them those in which a later grasp aimed at it \
         (revealed by the turns), those that gave one up, and those that succeeded. \
         Intervals are 95 % (Wilson's). Robot time: what a real robot would take (the cell's \
         clock: motions at 30 cm/s and 1 rad/s, 0.5 s to close or open the jaws, the cloth's \
         settles); compute: this machine's wall time per episode.\n\n\
         | material | first holds | episodes | succeeded | 95 % interval | believed done, wrongly | end belief right | met a hidden target | actions per success | robot time, median / p90 | compute, median / p90 | wrong states rejected | right states rejected | wrong grasps rejected | right grasps rejected |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        config.predictor.model.name(),
        config.predictor.shapes
    );
    let mut summary = Vec::new();
    for (m, name) in MATERIALS.iter().enumerate() {
        for (s, &(_, set_name)) in FIRST_HOLDS.iter().enumerate() {
            let of_set: Vec<(&Planned, &EpisodeRun)> = planned
                .iter()
                .zip(&runs)
                .filter(|(p, _)| p.material == m && p.set == s)
                .collect();
            let (value, row, line) = set_figures(name, set_name, &of_set);
            let _ = writeln!(report, "{row}");
            summary.push(format!("{name}/{set_name}: {line}"));
            figures.insert(format!("{name}_{set_name}"), value);
        }
    }
    Ok(Outcome {
        figures: Value::Object(figures),
        report_md: report,
        summary: summary.join("; "),
    })
}

/// Runs every planned episode, `config.threads` at a time, in a pool of
/// its own; the runs come back in the planned order whatever the threads.
/// A failed episode's record goes to `failures/<material>_<set>_<seed>.json`.
fn run_parallel(
    out: &Path,
    planned: &[Planned],
    sets: &[PredictionSet],
    config: &EpisodesConfig,
) -> Result<Vec<EpisodeRun>, BenchError> {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads.max(1))
        .build()
        .map_err(|e| BenchError::Stage {
            stage: "episodes".into(),
            reason: format!("cannot start {} threads: {e}", config.threads),
        })?;
    let start = std::time::Instant::now();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let total = planned.len();
    pool.install(|| {
        planned
            .par_iter()
            .map(|p| {
                let (name, set_name) = (MATERIALS[p.material], FIRST_HOLDS[p.set].1);
                let seed = p.setup.seed;
                let set = &sets[p.material];
                let run = run_one(&p.setup, &config.episode, |_| Ok(set.clone()), |_, _| {})
                    .map_err(|reason| BenchError::Stage {
                        stage: format!("episodes/{name}/{set_name}/seed {seed}"),
                        reason,
                    })?;
                let finished = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
                let elapsed = start.elapsed().as_secs_f64();
                let left = elapsed / finished as Real * (total - finished) as Real;
                eprintln!(
                    "episodes {finished:>3}/{total} ({:.0} min, about {:.0} min left): {name}/{set_name} seed {seed} {:<10} {} in {} actions, {:.0} s computing, {:.0} s robot: {}",
                    elapsed / 60.0,
                    left / 60.0,
                    p.setup.hold.to_string(),
                    if run.judgement.success { "succeeded" } else { "failed" },
                    run.episode.actions,
                    run.seconds,
                    run.episode.robot_s,
                    outcome_text(&run)
                );
                if !run.judgement.success {
                    let path = out.join(format!("failures/{name}_{set_name}_{seed}.json"));
                    let record = json!({"setup": episode_record(&p.setup, &run), "episode": run.episode});
                    // A failure's record is for study: one not written
                    // loses no figure.
                    let _ = drape_io::file_error::write_json(&path, &record);
                }
                Ok(run)
            })
            .collect()
    })
}

/// The median and the 90th percentile (nearest rank) of `values`.
fn median_p90(mut values: Vec<Real>) -> [Real; 2] {
    if values.is_empty() {
        return [Real::NAN; 2];
    }
    values.sort_by(Real::total_cmp);
    let rank =
        |q: Real| values[((q * values.len() as Real).ceil() as usize).clamp(1, values.len()) - 1];
    [values[values.len() / 2], rank(0.9)]
}

/// One row of the benchmark (a material, a set of first holds): its
/// figures, its report row and its summary.
fn set_figures(
    name: &str,
    set_name: &str,
    runs: &[(&Planned, &EpisodeRun)],
) -> (Value, String, String) {
    let mut confusion_total = [0usize; 4];
    let mut grasp_total = [0usize; 4];
    for (p, run) in runs {
        let c = confusion(&run.episode, &p.setup.hold);
        let g = grasp_confusion(&run.episode, &run.grasps);
        for i in 0..4 {
            confusion_total[i] += c[i];
            grasp_total[i] += g[i];
        }
    }
    let succeeded = runs.iter().filter(|(_, r)| r.judgement.success).count();
    let believed_done_wrongly = (runs.iter())
        .filter(|(_, r)| r.episode.outcome == EpisodeOutcome::BothShoulders && !r.judgement.success)
        .count();
    let beliefs: Vec<bool> = (runs.iter())
        .filter_map(|(_, r)| belief_right(&r.episode.believed, &r.judgement))
        .collect();
    let beliefs_right = beliefs.iter().filter(|&&b| b).count();
    let hidden: Vec<(HiddenCourse, bool)> = (runs.iter())
        .filter_map(|(_, r)| Some((hidden_course(&r.episode)?, r.judgement.success)))
        .collect();
    let count = |f: fn(&(HiddenCourse, bool)) -> bool| hidden.iter().filter(|h| f(h)).count();
    let [revealed, given_up, hidden_succeeded] = [
        count(|h| h.0.revealed),
        count(|h| h.0.given_up),
        count(|h| h.1),
    ];
    let actions_per_success = match succeeded {
        0 => None,
        n => Some(
            runs.iter()
                .filter(|(_, r)| r.judgement.success)
                .map(|(_, r)| r.episode.actions)
                .sum::<usize>() as Real
                / n as Real,
        ),
    };
    let [robot_median, robot_p90] =
        median_p90(runs.iter().map(|(_, r)| r.episode.robot_s).collect());
    let [compute_median, compute_p90] = median_p90(runs.iter().map(|(_, r)| r.seconds).collect());
    let [lo, hi] = wilson(succeeded, runs.len());
    let [caught, wrong, rejected_right, right] = confusion_total;
    let [g_caught, g_wrong, g_rejected, g_right] = grasp_total;
    let text = format!(
        "| {name} | {set_name} | {} | {succeeded} | {lo:.0}–{hi:.0} % | {believed_done_wrongly} | {beliefs_right} of {} | {}: {revealed} revealed, {given_up} given up, {hidden_succeeded} succeeded | {} | {robot_median:.0} / {robot_p90:.0} s | {compute_median:.0} / {compute_p90:.0} s | {caught} of {wrong} | {rejected_right} of {right} | {g_caught} of {g_wrong} | {g_rejected} of {g_right} |",
        runs.len(),
        beliefs.len(),
        hidden.len(),
        actions_per_success.map_or("–".into(), |a| format!("{a:.1}"))
    );
    let value = json!({
        "runs": runs.len(),
        "succeeded": succeeded,
        "success_interval_95_pct": [lo, hi],
        "believed_done_wrongly": believed_done_wrongly,
        "end_belief": {"right": beliefs_right, "of": beliefs.len()},
        "met_a_hidden_target": {"episodes": hidden.len(), "revealed": revealed, "given_up": given_up, "succeeded": hidden_succeeded},
        "actions_per_success": actions_per_success,
        "robot_time_s": {"median": robot_median, "p90": robot_p90},
        "compute_time_s": {"median": compute_median, "p90": compute_p90},
        "verification_by_state": {"wrong_caught": caught, "wrong_acted_on": wrong, "right_rejected": rejected_right, "right_verified": right},
        "verification_by_grasp": {"wrong_caught": g_caught, "wrong_acted_on": g_wrong, "right_rejected": g_rejected, "right_verified": g_right},
        "episodes": runs.iter().map(|(p, r)| episode_record(&p.setup, r)).collect::<Vec<_>>(),
    });
    let line = format!("{succeeded}/{} succeeded", runs.len());
    (value, text, line)
}

/// One episode's line in `bench.json`.
fn episode_record(setup: &EpisodeSetup, run: &EpisodeRun) -> Value {
    json!({
        "seed": setup.seed,
        "first_hold": setup.hold.to_string(),
        "success": run.judgement.success,
        "outcome": run.episode.outcome,
        "actions": run.episode.actions,
        "looks": run.episode.looks,
        "robot_s": run.episode.robot_s,
        "seconds": run.seconds,
        "cell_seconds": run.cell_seconds,
        "judgement": run.judgement,
        "grasps_caught": run.grasps,
    })
}

fn outcome_text(run: &EpisodeRun) -> String {
    match (&run.episode.outcome, run.judgement.success) {
        (_, true) => "both shoulders".into(),
        (EpisodeOutcome::BothShoulders, false) => {
            format!("believed done, but {}", run.judgement.why)
        }
        (EpisodeOutcome::BudgetSpent { budget }, _) => {
            format!("the {} budget spent; {}", budget.name(), run.judgement.why)
        }
        (EpisodeOutcome::SpreadUnconfirmed { reason }, _) => {
            format!(
                "stopped spread, unconfirmed ({reason}); {}",
                run.judgement.why
            )
        }
        (EpisodeOutcome::Dropped, _) => "dropped".into(),
    }
}

/// `drape bench speed`'s episode rows: the default episode (the pullover
/// held at node 10, seed 1, stiff), run once: `episode_default`, its wall
/// time, and `episode_default.vision`, that time less the cell's own
/// (physics and rendering), which a real robot's arms and cameras would
/// take instead.
pub fn speed_stages() -> Result<Vec<(String, crate::Timing)>, BenchError> {
    let setup = EpisodeSetup {
        spec: GarmentSpec::with_defaults(Style::Pullover),
        hold: HoldSpec::Node(drape_geom::NodeId(10)),
        seed: 1,
        measure_seed: 1,
        scene: SceneParams::default(),
    };
    let spring_set = |known: &GarmentSpec| prediction_set(known, Predictor::default());
    let run =
        run_one(&setup, &EpisodeParams::default(), spring_set, |_, _| {}).map_err(|reason| {
            BenchError::Stage {
                stage: "episode_default".into(),
                reason,
            }
        })?;
    let one = |s: Real| crate::Timing::from_samples(vec![s]);
    Ok(vec![
        ("episode_default".into(), one(run.seconds)),
        (
            "episode_default.vision".into(),
            one(run.seconds - run.cell_seconds),
        ),
    ])
}
