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

use std::path::Path;

use drape_estimate::{EstimateParams, Estimator};
use drape_garment::{GarmentModel, HoldSpec};
use drape_geom::{Point3, Real, Vector3};
use drape_predict::{Holds, predict};
use drape_register::{Anchor, RegisterParams, register};
use drape_world::depth::{DepthSensorParams, sensor_depth};

fn main() {
    let mut args = std::env::args().skip(1);
    let scenes = args.next().expect("usage: rank_by_fit SCENES [K]");
    let k: usize = args.next().map_or(3, |k| k.parse().expect("K is a count"));
    let params = RegisterParams::default();
    for name in ["stiff", "soft"] {
        let Ok(entries) = std::fs::read_dir(Path::new(&scenes).join(name)) else {
            continue;
        };
        let mut dirs: Vec<_> = entries.flatten().map(|e| e.path()).collect();
        dirs.sort();
        let (mut scenes_done, mut by_estimate, mut by_fit, mut truth_in_top) = (0, 0, 0, 0);
        for (seed, scene) in dirs.iter().enumerate() {
            let Ok(truth) = std::fs::read_to_string(scene.join("truth.json")) else {
                continue;
            };
            let truth: serde_json::Value = serde_json::from_str(&truth).unwrap();
            let hold: HoldSpec = truth["held"]["spec"].as_str().unwrap().parse().unwrap();
            let mut look = drape_io::scene::read_look(scene).unwrap();
            for (c, side) in ["left", "right"].into_iter().enumerate() {
                let exact = ["truth_depth", "depth"]
                    .iter()
                    .map(|stem| scene.join(format!("{stem}_{side}.png")))
                    .find(|p| p.is_file())
                    .expect("the scene has its exact depth");
                let size = look.images[c].dimensions();
                let exact =
                    drape_io::depth::read_depth(&exact.display().to_string(), size).unwrap();
                // The renderer's background is no surface: the depth
                // camera's wall stands there.
                let exact: Vec<Real> = exact
                    .as_raw()
                    .iter()
                    .map(|&z| {
                        if z.is_finite() {
                            Real::from(z)
                        } else {
                            Real::INFINITY
                        }
                    })
                    .collect();
                let camera = [look.rig.left(), look.rig.right()][c];
                look.depth[c] = Some(
                    sensor_depth(
                        &exact,
                        camera.intrinsics(),
                        look.rig.baseline_m(),
                        &DepthSensorParams::default(),
                        (seed * 2 + c) as u64,
                    )
                    .depth,
                );
            }
            let known =
                drape_io::garment::read_garment(&scene.join("garment.json").display().to_string())
                    .unwrap();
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
            let mut top: Vec<(usize, bool, HoldSpec)> = Vec::new();
            for c in candidates {
                if top.len() < k && !top.iter().any(|t| t.0 == c.index && t.1 == c.mirrored) {
                    top.push((c.index, c.mirrored, c.held));
                }
            }
            let fits: Vec<(Real, HoldSpec)> = top
                .iter()
                .filter_map(|&(index, mirrored, held)| {
                    let state = &set.states[index];
                    let initial = state.place(&look.world_from_grip, mirrored);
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
            truth_in_top += usize::from(top.iter().any(|t| t.2.within_half_edge(&hold)));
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
