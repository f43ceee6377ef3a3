//! Does ranking the estimate's best candidates by how well each registers to
//! the look beat ranking them by the estimate alone? A study on saved
//! scenes (it reads the truth: it studies the method, it is not the method).
//!
//! For every scene folder `SCENES/<material>/<hold>/` (as `drape bench
//! paper --scenes` keeps them; a folder of the old layout has the
//! renderer's exact depth as `depth_*.png`, a new one `truth_depth_*.png`):
//! each camera's sensor depth is made from the exact depth by the cell's
//! depth camera (`drape_world::depth`, seeded per scene and camera), the
//! extended estimate runs on the look with its measured garment's spring
//! set, and each of the left view's `K` best candidates by R (distinct
//! states, each with its mirror) is registered to the look. The candidate
//! with the least registration residual (the views' depth RMS, averaged) is
//! set beside the estimate's decision: each right when within half an edge
//! of the true hold.
//!
//! `cargo run --release -p drape-bench --example rank_by_fit -- SCENES [K]`

mod common;

use std::path::Path;

use drape_estimate::{EstimateParams, Estimator};
use drape_garment::{GarmentModel, HoldSpec};
use drape_geom::{Point3, Real, Vector3};
use drape_predict::{Holds, StateKey, predict};
use drape_register::{Anchor, RegisterParams, register};

fn main() {
    let mut args = std::env::args().skip(1);
    let scenes = args.next().expect("usage: rank_by_fit SCENES [K]");
    let k: usize = args.next().map_or(3, |k| k.parse().expect("K is a count"));
    let params = RegisterParams::default();
    for name in ["stiff", "soft"] {
        let (mut scenes_done, mut by_estimate, mut by_fit, mut truth_in_top) = (0, 0, 0, 0);
        for (seed, dir) in common::scene_dirs(Path::new(&scenes), name)
            .iter()
            .enumerate()
        {
            let Ok(common::SavedScene {
                hold,
                look,
                garment: known,
                ..
            }) = common::read_scene(dir, seed as u64)
            else {
                continue;
            };
            let set = predict(&known, Holds::NodesAndMidpoints, true).unwrap();
            let model = GarmentModel::build(&known).unwrap();
            let mut estimator =
                Estimator::new(set.clone(), model.clone(), EstimateParams::default()).unwrap();
            let Ok(estimate) = estimator.estimate(std::slice::from_ref(&look)) else {
                continue;
            };
            let (Some(left), Some(right)) = (&estimate.regions[0], &estimate.regions[1]) else {
                continue;
            };
            scenes_done += 1;
            let decided_right = estimate
                .decision
                .chosen
                .as_ref()
                .is_some_and(|c| c.held.within_half_edge(&hold));
            // The left view's best candidates by R, distinct states.
            let mut candidates: Vec<_> = estimate.views[0]
                .candidates
                .iter()
                .filter(|c| c.dropped.is_none())
                .collect();
            candidates.sort_by(|a, b| b.r.total_cmp(&a.r));
            let mut top: Vec<(StateKey, HoldSpec)> = Vec::new();
            for c in candidates {
                if top.len() < k && !top.iter().any(|t| t.0 == c.key()) {
                    top.push((c.key(), c.held));
                }
            }
            let fits: Vec<(Real, HoldSpec)> = top
                .iter()
                .filter_map(|&(StateKey { index, mirror }, held)| {
                    let state = &set.states[index];
                    let initial = state.place(look.world_from_grip(), mirror);
                    let weights = held.weights(&model).ok()?;
                    let at = Point3::from(
                        weights
                            .iter()
                            .map(|&(i, w)| initial[i].coords * w)
                            .sum::<Vector3>(),
                    );
                    let fit = register(
                        &look,
                        [left, right],
                        &model,
                        &initial,
                        &[Anchor { weights, at }],
                        &params,
                    )
                    .ok()?;
                    let rms: Vec<Real> = fit.views.iter().filter_map(|v| v.depth_rms_m).collect();
                    Some((rms.iter().sum::<Real>() / rms.len().max(1) as Real, held))
                })
                .collect();
            let best = fits.iter().min_by(|a, b| a.0.total_cmp(&b.0));
            let fit_right = best.is_some_and(|b| b.1.within_half_edge(&hold));
            truth_in_top += usize::from(top.iter().any(|t| t.1.within_half_edge(&hold)));
            by_estimate += usize::from(decided_right);
            by_fit += usize::from(fit_right);
            println!(
                "{name} {hold:<10} decided {} | by fit {} ({}) | {}",
                if decided_right { "right" } else { "wrong" },
                if fit_right { "right" } else { "wrong" },
                best.map_or("-".into(), |b| format!("{} {:.1} cm", b.1, b.0 * 100.0)),
                fits.iter()
                    .map(|f| format!("{} {:.1}", f.1, f.0 * 100.0))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        println!(
            "{name}: {scenes_done} scenes; right by the estimate {by_estimate}, by the fit of its {k} best by R {by_fit}; the truth among those {k}: {truth_in_top}"
        );
    }
}
