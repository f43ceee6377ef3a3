//! Where the grasp point goes astray, measured against the truth on saved
//! scenes (it reads the truth: this studies the method, it is not the
//! method).
//!
//! For every scene folder `SCENES/<material>/<hold>/` (as `drape bench
//! paper --scenes` keeps them): the extended estimate on the first look
//! with the `MODEL` (`spring`, each scene's measured garment's set, or
//! `cloth`, one set per material from the benchmark's tape measurement,
//! through the prediction cache), then the grasp plan. Where the decided
//! state is right (within half an edge) and names a shoulder, it prints in
//! the left image the distance from the true part's projection of
//!
//! - the model's part, placed at the grip (the kept depth mirror),
//! - the model's part after the estimate's adjustment (step 3),
//! - the next point (the outline pixel nearest that),
//!
//! and in 3D the distance of the model's part and of the grasp point from
//! the true part, with whether the left camera sees the part at all. Then
//! the medians.
//!
//! `cargo run --release -p drape-bench --example grasp_point_truth -- SCENES [spring|cloth]`

use std::path::Path;

use drape_estimate::{EstimateParams, Estimator, PointKind};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Material, Style};
use drape_geom::{Point2, Point3, Real};
use drape_grasp::{GraspParams, plan_grasp};
use drape_predict::{Holds, PredictionModel, PredictionSet, predict};
use drape_world::scene::SceneParams;

/// The corner search's (reach px, disk radius px, distance weight) tried.
const VARIANTS: [(Real, i64, Real); 6] = [
    (30.0, 6, 0.0),
    (50.0, 6, 0.0),
    (50.0, 10, 0.0),
    (50.0, 6, 0.2),
    (80.0, 8, 0.2),
    (80.0, 8, 0.5),
];

#[derive(Default)]
struct Errors {
    placed_px: Vec<Real>,
    adjusted_px: Vec<Real>,
    next_px: Vec<Real>,
    corner_px: Vec<Vec<Real>>,
    model_m: Vec<Real>,
    grasp_m: Vec<Real>,
}

/// The share of the disk of radius `r` about `(u, v)` that `mask` covers:
/// a half on a straight outline, less at a convex corner.
fn coverage(mask: &drape_imaging::Mask, u: usize, v: usize, r: i64) -> Real {
    let (mut inside, mut all) = (0, 0);
    for dv in -r..=r {
        for du in -r..=r {
            if du * du + dv * dv > r * r {
                continue;
            }
            all += 1;
            let (x, y) = (u as i64 + du, v as i64 + dv);
            if x >= 0
                && y >= 0
                && (x as usize) < mask.width()
                && (y as usize) < mask.height()
                && mask.get(x as usize, y as usize)
            {
                inside += 1;
            }
        }
    }
    inside as Real / all as Real
}

/// The sharpest convex outline pixel within `reach` of `near`.
fn corner(
    mask: &drape_imaging::Mask,
    near: Point2,
    reach: Real,
    r: i64,
    weight: Real,
) -> Option<Point2> {
    let mut best: Option<(Real, Point2)> = None;
    let (w, h) = (mask.width(), mask.height());
    for v in 0..h {
        for u in 0..w {
            if !mask.get(u, v) {
                continue;
            }
            let edge = [(0i64, 1i64), (1, 0), (0, -1), (-1, 0)]
                .iter()
                .any(|(du, dv)| {
                    let (x, y) = (u as i64 + du, v as i64 + dv);
                    x < 0
                        || y < 0
                        || x as usize >= w
                        || y as usize >= h
                        || !mask.get(x as usize, y as usize)
                });
            let p = Point2::new(u as Real, v as Real);
            let d = (p - near).norm();
            if !edge || d > reach {
                continue;
            }
            let score = coverage(mask, u, v, r) + weight * d / reach;
            if best.is_none_or(|b| score < b.0) {
                best = Some((score, p));
            }
        }
    }
    best.map(|b| b.1)
}

fn median(v: &[Real]) -> Real {
    let mut v = v.to_vec();
    v.sort_by(Real::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(Real::NAN)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let scenes = args.next().expect("SCENES folder");
    let model_kind: PredictionModel = args
        .next()
        .unwrap_or_else(|| "spring".into())
        .parse()
        .expect("spring or cloth");
    for (name, material) in [("stiff", Material::stiff()), ("soft", Material::soft())] {
        let measured = GarmentSpec {
            material,
            ..GarmentSpec::with_defaults(Style::Pullover)
        }
        .perturbed(SceneParams::default().size_error, 7000)
        .unwrap();
        let shared: Option<PredictionSet> = (model_kind == PredictionModel::Cloth)
            .then(|| drape_trial::prediction_set(&measured, model_kind.into()).unwrap());
        let mut errors = [Errors::default(), Errors::default()];
        let (mut right, mut scenes_seen) = (0, 0);
        let dir = Path::new(&scenes).join(name);
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        let mut dirs: Vec<_> = entries.flatten().map(|e| e.path()).collect();
        dirs.sort();
        for scene in dirs {
            let Ok(truth) = std::fs::read_to_string(scene.join("truth.json")) else {
                continue;
            };
            let truth: serde_json::Value = serde_json::from_str(&truth).unwrap();
            let hold: HoldSpec = truth["held"]["spec"].as_str().unwrap().parse().unwrap();
            let look = drape_io::look::read_look(&scene).unwrap();
            let (set, garment) = match &shared {
                Some(set) => (set.clone(), measured.clone()),
                None => {
                    let known =
                        drape_io::garment::read_garment(scene.join("garment.json")).unwrap();
                    (
                        predict(&known, Holds::NodesAndMidpoints, true).unwrap(),
                        known,
                    )
                }
            };
            let model = GarmentModel::build(&garment).unwrap();
            let mut estimator =
                Estimator::new(set, model.clone(), EstimateParams::default()).unwrap();
            scenes_seen += 1;
            let Ok(estimate) = estimator.estimate(std::slice::from_ref(&look)) else {
                continue;
            };
            let Some(chosen) = estimate.decision.chosen.clone() else {
                continue;
            };
            if !hold.within_half_edge(&chosen.held) {
                continue;
            }
            right += 1;
            let plan = match plan_grasp(
                &look,
                &estimate,
                estimator.set(),
                &model,
                &GraspParams::default(),
            ) {
                Ok(plan) => plan,
                Err(e) => {
                    let kind = match &chosen.next {
                        Some(drape_estimate::NextTarget::Agreed(seen)) => {
                            format!("{:?}", seen.kind)
                        }
                        _ => "-".into(),
                    };
                    println!(
                        "{name} {hold:<10} as {:<10} no grasp: {e} [{kind}]",
                        chosen.held.to_string()
                    );
                    continue;
                }
            };
            let PointKind::TargetPart { part, node } = &plan.target else {
                continue;
            };
            let part_truth = &truth["parts"][part.as_str()];
            let world = |v: &serde_json::Value| {
                Point3::new(
                    v[0].as_f64().unwrap(),
                    v[1].as_f64().unwrap(),
                    v[2].as_f64().unwrap(),
                )
            };
            let true_part = world(&part_truth["world"]);
            let visible = part_truth["visible"]["left"].as_bool().unwrap_or(false);
            let camera = look.rig().left();
            let Some(true_px) = camera.project(&true_part) else {
                continue;
            };
            let index = node.index();
            let state = &estimator.set().states[chosen.index];
            let model_part = state.place(look.world_from_grip(), plan.mirror.kept)[index];
            let placed_px = camera
                .project(&model_part)
                .map_or(Real::NAN, |p| (p - true_px).norm());
            let adjusted_px = estimate
                .shape
                .as_ref()
                .and_then(|s| s.adjusted[0].as_ref())
                .map_or(Real::NAN, |a| (a.nodes_px[index] - true_px).norm());
            let next_px = (Point2::new(plan.pixels[0][0], plan.pixels[0][1]) - true_px).norm();
            let adjusted_at = estimate
                .shape
                .as_ref()
                .and_then(|s| s.adjusted[0].as_ref())
                .map(|a| a.nodes_px[index]);
            let corner_px: Vec<Real> = VARIANTS
                .iter()
                .map(|&(reach, r, weight)| {
                    adjusted_at
                        .zip(estimate.regions[0].as_ref())
                        .and_then(|(at, mask)| corner(mask, at, reach, r, weight))
                        .map_or(Real::NAN, |c| (c - true_px).norm())
                })
                .collect();
            // How far the next point snapped from the model's part to the
            // outline, per view.
            let snap_px: Vec<Real> = (0..2)
                .map(|k| {
                    estimate
                        .shape
                        .as_ref()
                        .and_then(|s| s.adjusted[k].as_ref())
                        .map_or(Real::NAN, |a| {
                            (Point2::new(plan.pixels[k][0], plan.pixels[k][1]) - a.nodes_px[index])
                                .norm()
                        })
                })
                .collect();
            let grasp = Point3::from(plan.point_in_world);
            let e = &mut errors[usize::from(!visible)];
            e.placed_px.push(placed_px);
            e.adjusted_px.push(adjusted_px);
            e.next_px.push(next_px);
            e.corner_px.push(corner_px.clone());
            e.model_m.push((model_part - true_part).norm());
            e.grasp_m.push((grasp - true_part).norm());
            println!(
                "{name} {hold:<10} as {:<10} {part:<15} {}: px placed {placed_px:5.1} adjusted {adjusted_px:5.1} next {next_px:5.1} snap {snap_px:.0?} corners {corner_px:.0?}; model {:4.1} cm, grasp {:4.1} cm, grasp from model {:4.1} cm",
                chosen.held.to_string(),
                if visible { "seen  " } else { "hidden" },
                100.0 * (model_part - true_part).norm(),
                100.0 * (grasp - true_part).norm(),
                100.0 * (grasp - model_part).norm(),
            );
        }
        for (k, label) in ["seen", "hidden"].iter().enumerate() {
            let e = &errors[k];
            for (j, variant) in VARIANTS.iter().enumerate() {
                let c: Vec<Real> = e.corner_px.iter().map(|v| v[j]).collect();
                println!(
                    "  corner {variant:?}: median {:.1} px, within 5 px {}",
                    median(&c),
                    c.iter().filter(|&&x| x < 5.0).count()
                );
            }
            println!(
                "  next: within 5 px {}",
                e.next_px.iter().filter(|&&x| x < 5.0).count()
            );
            println!(
                "{name} ({}): {right} right of {scenes_seen}; shoulder {label} in the left view, {} scenes: median px placed {:.1}, adjusted {:.1}, next {:.1}; model {:.1} cm, grasp {:.1} cm",
                model_kind.name(),
                e.next_px.len(),
                median(&e.placed_px),
                median(&e.adjusted_px),
                median(&e.next_px),
                100.0 * median(&e.model_m),
                100.0 * median(&e.grasp_m),
            );
        }
    }
}
