//! Where does the grasp land on saved scenes? A fast stand-in for `drape
//! bench grasp`'s planning half (no grasp executed, no cell simulated), to
//! study the registration on (it reads the truth: it studies the method, it
//! is not the method).
//!
//! For every scene folder `SCENES/<material>/<hold>/`: the extended
//! estimate on the look with sensor depth, then the grasp plan with depth
//! and without; on scenes whose decided state is right, each plan's point
//! against the true target (the part named, or the lowest point), and
//! whether a target refused as hidden was hidden from a camera.
//!
//! `cargo run --release -p drape-bench --example locate_study -- SCENES...`

mod common;

use std::path::Path;

use drape_estimate::{EstimateParams, Estimator, NextTarget, PointKind};
use drape_garment::GarmentModel;
use drape_geom::{Point3, Real};
use drape_grasp::{DepthSource, GraspError, GraspParams, plan_grasp};
use drape_predict::{Holds, predict};
use drape_register::{Anchor, RegisterParams, observed_plane, observed_points, register};
use rayon::prelude::*;

/// One registration start's target error (m), depth residual (m) and
/// outline residual (px).
type Start = (Real, Real, Real);

/// One scene's two plans, against the truth.
struct Row {
    line: String,
    right_seen: bool,
    right_hidden: bool,
    /// Depth path: error (m), or refused (hidden?).
    depth: Result<Real, bool>,
    /// Decided and registered target errors, m.
    registration: Option<[Real; 2]>,
    /// Depth path: the approach's angle from the true into-cloth direction,
    /// model frame and corrected, degrees.
    approach: Option<[Real; 3]>,
    outline: Option<Real>,
    on_depth: Option<(Real, Real)>,
    /// Per start (mirror, turn about the vertical): target error, depth
    /// residual, outline residual.
    starts: Vec<Start>,
    /// The target seen in the left view, by: the plan (not refused as
    /// hidden); the placed shape's own surface, estimate's mirror; the
    /// same, the mirror whose placed shape fits the depth better; the
    /// registered shape's by the depth readings, each mirror.
    seen_by: Option<[bool; 5]>,
}

fn study(dir: &Path, seed: u64) -> Option<Row> {
    let scene = common::read_scene(dir, seed).ok()?;
    let set = predict(&scene.garment, Holds::NodesAndMidpoints, true).ok()?;
    let model = GarmentModel::build(&scene.garment).ok()?;
    let mut estimator = Estimator::new(set, model, EstimateParams::default()).ok()?;
    let estimate = estimator.estimate(std::slice::from_ref(&scene.look)).ok()?;
    let right = estimate
        .decision
        .chosen
        .as_ref()
        .is_some_and(|c| c.held.within_half_edge(&scene.hold));
    let kind = match estimate.decision.chosen.as_ref()?.next.as_ref()? {
        NextTarget::Agreed(seen) => seen.kind.clone(),
        NextTarget::Disagree { .. } => return None,
    };
    if !right {
        return None;
    }
    let truth = match &kind {
        PointKind::TargetPart { part, .. } => &scene.truth["parts"][part],
        PointKind::LowestPoint => &scene.truth["lowest_point"],
    };
    let at = |v: &serde_json::Value| -> Option<Point3> {
        Some(Point3::new(v[0].as_f64()?, v[1].as_f64()?, v[2].as_f64()?))
    };
    let true_at = at(&truth["world"])?;
    let seen = ["left", "right"]
        .iter()
        .all(|s| truth["visible"][s].as_bool() == Some(true));
    let params = GraspParams::default();
    let plan = |look: &drape_robot::Observation| {
        plan_grasp(look, &estimate, estimator.set(), estimator.model(), &params)
    };
    let error = |p: Point3| (p - true_at).norm();
    let into_cloth = at(&truth["into_cloth"]).map(|p| p.coords);
    let mut approach = None;
    let (depth, registration) = match plan(&scene.look) {
        Ok(plan) => (
            {
                approach = into_cloth.map(|z| {
                    let [m, c] = [&plan.model_frame, &plan.corrected_frame]
                        .map(|f| f.axis(2).angle(&z).to_degrees());
                    [m, c, plan.correction.turned_deg]
                });
                Ok(error(plan.point_in_world))
            },
            match plan.depth {
                DepthSource::Measured {
                    predicted: Some(predicted),
                    registered: Some(registered),
                    ..
                } => Some([error(predicted), error(registered)]),
                _ => None,
            },
        ),
        Err(e) => (Err(matches!(e, GraspError::TargetHidden { .. })), None),
    };
    let starts = match (&kind, &estimate.regions) {
        (PointKind::TargetPart { node, .. }, [Some(l), Some(r)])
            if std::env::var_os("STARTS").is_some() =>
        {
            let chosen = estimate.decision.chosen.as_ref()?;
            let state = &estimator.set().states[chosen.index];
            let model = estimator.model();
            let n = state.nodes.len();
            let weights = chosen.held.weights(model).ok()?;
            let mut starts = Vec::new();
            for m in [chosen.mirror, chosen.mirror.other()] {
                let placed = state.place(scene.look.world_from_grip(), m);
                let at = held_point(&weights, &placed);
                for quarter in 0..4 {
                    let turn = drape_geom::Rotation::from_axis_angle(
                        &drape_geom::Vector3::z_axis(),
                        quarter as Real * std::f64::consts::FRAC_PI_2,
                    );
                    let initial: Vec<Point3> =
                        placed[..n].iter().map(|p| at + turn * (p - at)).collect();
                    let Ok(fit) = register(
                        &scene.look,
                        [l, r],
                        model,
                        &initial,
                        &[Anchor {
                            weights: weights.clone(),
                            at,
                        }],
                        &RegisterParams::default(),
                    ) else {
                        continue;
                    };
                    let i = node.index();
                    starts.push((
                        (fit.node(i) - true_at).norm(),
                        fit.depth_residual_m().unwrap_or(Real::INFINITY),
                        fit.views.iter().map(|v| v.outline_rms_px).sum::<Real>() / 2.0,
                    ));
                }
            }
            starts
        }
        _ => Vec::new(),
    };
    let outline_look = scene.look.clone().without_depth();
    let seen_by = match (&kind, &estimate.regions) {
        (PointKind::TargetPart { node, .. }, [Some(l), Some(r)]) => {
            let chosen = estimate.decision.chosen.as_ref()?;
            let state = &estimator.set().states[chosen.index];
            let model = estimator.model();
            let n = state.nodes.len();
            let weights = chosen.held.weights(model).ok()?;
            let i = node.index();
            let mut own = [false; 2];
            let mut fit = [0.0; 2];
            let mut registered = [false; 2];
            for (k, m) in [chosen.mirror, chosen.mirror.other()]
                .into_iter()
                .enumerate()
            {
                let placed = state.place(scene.look.world_from_grip(), m);
                let at = held_point(&weights, &placed);
                let anchors = [Anchor {
                    weights: weights.clone(),
                    at,
                }];
                let still = RegisterParams {
                    rounds: 0,
                    ..RegisterParams::default()
                };
                let z =
                    register(&outline_look, [l, r], model, &placed[..n], &anchors, &still).ok()?;
                own[k] = z.visibility[i][0] == drape_register::Visibility::Seen;
                let d =
                    register(&scene.look, [l, r], model, &placed[..n], &anchors, &still).ok()?;
                fit[k] = d
                    .initial_views
                    .iter()
                    .filter_map(|v| v.depth_rms_m)
                    .sum::<Real>();
                let g = register(
                    &scene.look,
                    [l, r],
                    model,
                    &placed[..n],
                    &anchors,
                    &RegisterParams::default(),
                )
                .ok()?;
                registered[k] = g.visibility[i][0] == drape_register::Visibility::Seen;
            }
            Some([
                !matches!(depth, Err(true)),
                own[0],
                own[usize::from(fit[1] < fit[0])],
                registered[0],
                registered[1],
            ])
        }
        _ => None,
    };
    let outline_plan = plan(&outline_look).ok();
    let outline = outline_plan.as_ref().map(|p| error(p.point_in_world));
    // The outline path's left pixel, its point read off the measured depth.
    let on_depth = outline_plan.as_ref().and_then(|p| {
        let [Some(l), Some(r)] = &estimate.regions else {
            return None;
        };
        let camera = scene.look.rig().left();
        let ray = camera.ray(&drape_geom::Point2::from(p.pixels[0]))?;
        let points = observed_points(&scene.look, [l, r], 4000);
        let d = ray.direction.vector();
        let along: Vec<Real> = points
            .iter()
            .filter_map(|q| {
                let t = (q - ray.origin).dot(&d);
                let off = ((q - ray.origin) - d * t).norm();
                (t > 0.0 && off < 0.015).then_some(t)
            })
            .collect();
        let front = along.iter().copied().fold(Real::INFINITY, Real::min);
        if !front.is_finite() {
            return None;
        }
        let layer: Vec<Real> = along
            .iter()
            .copied()
            .filter(|&t| t < front + 0.05)
            .collect();
        let t = median(layer);
        let at = ray.at(t);
        let towards = camera.centre_in_world();
        let onto = observed_plane(&points, &at, 0.04, &towards).map_or(at, |(_, n, _)| {
            let plane = observed_plane(&points, &at, 0.04, &towards).unwrap().0;
            let along = d.dot(&n);
            if along.abs() < 1e-3 {
                return at;
            }
            let t = (plane - ray.origin).dot(&n) / along;
            let q = ray.at(t);
            if (q - at).norm() < 0.04 { q } else { at }
        });
        Some(((at - true_at).norm(), (onto - true_at).norm()))
    });
    let cm = |m: Real| format!("{:5.1}", m * 100.0);
    let line = format!(
        "{:<28} {:<14} {:<6} depth {:>12} (decided {} registered {}) outline {}",
        format!(
            "{}/{}",
            dir.parent()?.file_name()?.to_string_lossy(),
            dir.file_name()?.to_string_lossy()
        ),
        match &kind {
            PointKind::TargetPart { part, .. } => part.as_str(),
            PointKind::LowestPoint => "lowest_point",
        },
        if seen { "seen" } else { "hidden" },
        match depth {
            Ok(m) => cm(m),
            Err(true) => "refused hid".into(),
            Err(false) => "refused".into(),
        },
        registration.map_or("  -  ".into(), |r| cm(r[0])),
        registration.map_or("  -  ".into(), |r| cm(r[1])),
        outline.map_or("  -  ".into(), cm),
    ) + &approach.map_or(String::new(), |[m, c, t]| {
        format!(" approach {m:.0}°->{c:.0}° (turned {t:.0}°)")
    }) + &on_depth.map_or(" on depth -".into(), |(a, b)| {
        format!(" on depth {} plane {}", cm(a), cm(b))
    }) + &starts
        .iter()
        .map(|s| format!(" [{}|{:.1}|{:.0}]", cm(s.0), s.1 * 100.0, s.2))
        .collect::<String>();
    Some(Row {
        line,
        right_seen: seen,
        right_hidden: !seen,
        depth,
        registration,
        approach,
        outline,
        on_depth,
        starts,
        seen_by,
    })
}

/// Where `shape` is held: its nodes weighted by the hold's `weights`.
fn held_point(weights: &[(usize, Real)], shape: &[Point3]) -> Point3 {
    Point3::from(
        weights
            .iter()
            .map(|&(i, w)| shape[i].coords * w)
            .sum::<drape_geom::Vector3>(),
    )
}

fn median(mut v: Vec<Real>) -> Real {
    if v.is_empty() {
        return Real::NAN;
    }
    v.sort_by(Real::total_cmp);
    v[v.len() / 2]
}

fn quantile(mut v: Vec<Real>, q: Real) -> Real {
    if v.is_empty() {
        return Real::NAN;
    }
    v.sort_by(Real::total_cmp);
    v[((v.len() - 1) as Real * q).round() as usize]
}

fn main() {
    let mut dirs = Vec::new();
    for scenes in std::env::args().skip(1) {
        for material in ["stiff", "soft"] {
            dirs.extend(common::scene_dirs(Path::new(&scenes), material));
        }
    }
    let rows: Vec<Row> = dirs
        .par_iter()
        .enumerate()
        .filter_map(|(seed, dir)| study(dir, seed as u64))
        .collect();
    for row in &rows {
        println!("{}", row.line);
    }
    let seen: Vec<&Row> = rows.iter().filter(|r| r.right_seen).collect();
    let depth: Vec<Real> = seen.iter().filter_map(|r| r.depth.ok()).collect();
    let outline: Vec<Real> = seen.iter().filter_map(|r| r.outline).collect();
    let within = |v: &[Real], m: Real| v.iter().filter(|&&e| e <= m).count();
    // One row of errors, metres: their median and 90th percentile, and how
    // many of them are within 3 cm.
    let print_errors = |name: &str, errors: &[Real]| {
        println!(
            "  {name:<26} median {:5.1} cm p90 {:5.1} within 3 cm {}/{}",
            median(errors.to_vec()) * 100.0,
            quantile(errors.to_vec(), 0.9) * 100.0,
            within(errors, 0.03),
            errors.len()
        );
    };
    println!(
        "right states {}; target seen {}: depth planned {} median {:.1} cm p90 {:.1} cm, within 3 cm {}; refused {} (as hidden {})",
        rows.len(),
        seen.len(),
        depth.len(),
        median(depth.clone()) * 100.0,
        quantile(depth.clone(), 0.9) * 100.0,
        within(&depth, 0.03),
        seen.iter().filter(|r| r.depth.is_err()).count(),
        seen.iter().filter(|r| r.depth == Err(true)).count(),
    );
    println!(
        "  outline planned {} median {:.1} cm p90 {:.1} cm, within 3 cm {}",
        outline.len(),
        median(outline.clone()) * 100.0,
        quantile(outline.clone(), 0.9) * 100.0,
        within(&outline, 0.03),
    );
    for (name, errors) in [
        (
            "outline pixel on depth",
            seen.iter()
                .filter_map(|r| r.on_depth.map(|d| d.0))
                .collect::<Vec<_>>(),
        ),
        (
            "  and onto its plane",
            seen.iter()
                .filter_map(|r| r.on_depth.map(|d| d.1))
                .collect(),
        ),
    ] {
        print_errors(name, &errors);
    }
    let approach: Vec<[Real; 3]> = seen.iter().filter_map(|r| r.approach).collect();
    println!(
        "  depth path's approach from the true into-cloth: model frame median {:.0}°, corrected {:.0}° p90 {:.0}° ({})",
        median(approach.iter().map(|a| a[0]).collect()),
        median(approach.iter().map(|a| a[1]).collect()),
        quantile(approach.iter().map(|a| a[1]).collect(), 0.9),
        approach.len()
    );
    println!(
        "    the correction turned it nearer in {}/{}",
        approach.iter().filter(|a| a[1] < a[0]).count(),
        approach.len()
    );
    let reg: Vec<[Real; 2]> = seen.iter().filter_map(|r| r.registration).collect();
    println!(
        "  registration: decided {:.1} cm -> registered {:.1} cm median, nearer in {}/{}",
        median(reg.iter().map(|r| r[0]).collect()) * 100.0,
        median(reg.iter().map(|r| r[1]).collect()) * 100.0,
        reg.iter().filter(|r| r[1] < r[0]).count(),
        reg.len()
    );
    let starts: Vec<&Vec<Start>> = seen
        .iter()
        .map(|r| &r.starts)
        .filter(|s| s.len() == 8)
        .collect();
    let pick =
        |f: &dyn Fn(&[Start]) -> Real| -> Vec<Real> { starts.iter().map(|s| f(s)).collect() };
    let best_by = |s: &[Start], key: &dyn Fn(&Start) -> Real| {
        s.iter()
            .min_by(|a, b| key(a).total_cmp(&key(b)))
            .map_or(Real::NAN, |b| b.0)
    };
    for (name, errors) in [
        ("decided start", pick(&|s| s[0].0)),
        (
            "better mirror by depth",
            pick(&|s| best_by(&[s[0], s[4]], &|t| t.1)),
        ),
        ("8 starts by depth", pick(&|s| best_by(s, &|t| t.1))),
        ("8 starts by outline", pick(&|s| best_by(s, &|t| t.2))),
        (
            "8 starts by depth+outline",
            pick(&|s| best_by(s, &|t| t.1 * 100.0 + t.2 / 5.0)),
        ),
        ("oracle of 2 mirrors", pick(&|s| s[0].0.min(s[4].0))),
        ("oracle of 8", pick(&|s| best_by(s, &|t| t.0))),
    ] {
        print_errors(name, &errors);
    }
    for (c, name) in [
        "the plan",
        "placed shape, estimate's mirror",
        "placed shape, mirror fitting depth",
        "registered, estimate's mirror",
        "registered, other mirror",
    ]
    .iter()
    .enumerate()
    {
        let judged: Vec<(bool, bool)> = rows
            .iter()
            .filter_map(|r| r.seen_by.map(|s| (r.right_seen, s[c])))
            .collect();
        let count = |t: bool, s: bool| judged.iter().filter(|&&j| j == (t, s)).count();
        println!(
            "  seen by {name:<36}: seen targets called seen {}/{}, hidden called hidden {}/{}",
            count(true, true),
            count(true, true) + count(true, false),
            count(false, false),
            count(false, false) + count(false, true)
        );
    }
    let hidden: Vec<&Row> = rows.iter().filter(|r| r.right_hidden).collect();
    println!(
        "  target hidden {}: named hidden {}",
        hidden.len(),
        hidden.iter().filter(|r| r.depth == Err(true)).count()
    );
}
