//! The spring model calibrated to the cell's cloth, and what it buys.
//!
//! Per material, a calibration pullover whose sizes are not the
//! benchmark's (`CALIBRATION_SCALE`) is held in the cell at each of its 20
//! nodes; its nodes in the grip frame are the recorded hangs that
//! [`drape_predict::calibration::fit_hang_params`] fits the spring model's
//! knobs to. Then, on the benchmark's own scenes (`SCENES/<material>/<hold>/`,
//! as `drape bench paper --scenes` keeps them), with the default and the
//! fitted parameters, each with one lift per hold and with the default
//! predictor's [`SPRING_MODEL_LIFTS`]: the shape error of the true hold's
//! nearest shape against the cloth (RMS at the nodes, placed at the grip,
//! the nearer depth mirror and fold), per hold kind, and how many final
//! states the extended estimate on one look gets right. It reads the truth:
//! a study, not the method.
//!
//! `cargo run --release -p drape-bench --example calibrate_spring -- SCENES`

use std::path::Path;

use drape_estimate::{EstimateParams, Estimator};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Material, Sizes, Style};
use drape_geom::Real;
use drape_physics::spring_model::HangParams;
use drape_predict::calibration::{KNOBS, RecordedHang, fit_hang_params};
use drape_predict::cloth_model::SPRING_MODEL_LIFTS;
use drape_predict::{Holds, predict_shapes};
use drape_world::WorldParams;

/// The calibration garment's sizes over the default pullover's.
const CALIBRATION_SCALE: [(&str, Real); 5] = [
    ("trunk_width_m", 1.08),
    ("trunk_length_m", 0.93),
    ("sleeve_length_m", 1.06),
    ("sleeve_width_m", 0.95),
    ("neck_width_m", 1.05),
];

fn calibration_garment(material: Material) -> GarmentSpec {
    let defaults = Sizes::defaults(Style::Pullover);
    let given: Vec<(String, Real)> = CALIBRATION_SCALE
        .iter()
        .map(|&(name, scale)| (name.to_string(), defaults.get(name) * scale))
        .collect();
    GarmentSpec {
        style: Style::Pullover,
        sizes: Sizes::new(Style::Pullover, &given).unwrap(),
        material,
    }
}

fn median(v: &mut [Real]) -> Real {
    v.sort_by(Real::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(Real::NAN)
}

fn main() {
    let scenes = std::env::args().nth(1).expect("SCENES folder");
    for (name, material) in [("stiff", Material::stiff()), ("soft", Material::soft())] {
        let spec = calibration_garment(material);
        let model = GarmentModel::build(&spec).unwrap();
        let holds: Vec<HoldSpec> = HoldSpec::every_node(&model).collect();
        let start = std::time::Instant::now();
        let hung = drape_world::hanging_shapes(&model, &holds, &WorldParams::default()).unwrap();
        let cell_s = start.elapsed().as_secs_f64();
        let hangs: Vec<RecordedHang> = holds
            .iter()
            .zip(hung.shapes)
            .map(|(&held, shape)| RecordedHang {
                held,
                nodes: shape.nodes,
            })
            .collect();
        let start = std::time::Instant::now();
        let fit = fit_hang_params(&model, &hangs, &HangParams::default()).unwrap();
        let knobs: Vec<String> = KNOBS
            .iter()
            .map(|(knob, get, _)| format!("{knob} {:.4}", get(&fit.params)))
            .collect();
        println!(
            "{name}: calibration hangs {cell_s:.0} s; fit {:.1} s, {} solves of the {} hangs: {:.1} → {:.1} cm; {}",
            start.elapsed().as_secs_f64(),
            fit.evaluations,
            hangs.len(),
            100.0 * fit.before_m,
            100.0 * fit.after_m,
            knobs.join(", ")
        );
        evaluate(&scenes, name, &fit.params);
    }
}

/// Shape errors and estimates on the benchmark's scenes of `material`, with
/// the default and the `fitted` parameters, one lift and the default lifts.
fn evaluate(scenes: &str, material: &str, fitted: &HangParams) {
    let dir = Path::new(scenes).join(material);
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return;
    };
    let mut dirs: Vec<_> = entries.flatten().map(|e| e.path()).collect();
    dirs.sort();
    let runs = [
        ("default, 1 lift", HangParams::default(), 1),
        ("fitted, 1 lift", *fitted, 1),
        ("default lifts", HangParams::default(), SPRING_MODEL_LIFTS),
        ("fitted with the default lifts", *fitted, SPRING_MODEL_LIFTS),
    ];
    for (label, params, lifts) in runs {
        let (mut node_errors, mut mid_errors) = (Vec::new(), Vec::new());
        let (mut right, mut all) = (0, 0);
        for scene in &dirs {
            let Ok(truth) = drape_scenes::read_truth(&scene.join("truth.json")) else {
                continue;
            };
            let (hold, nodes) = (truth.held, truth.nodes);
            let look = drape_io::look::read_look(scene).unwrap();
            let known = drape_io::garment::read_garment(scene.join("garment.json")).unwrap();
            let set =
                predict_shapes(&known, Holds::NodesAndMidpoints, &params, lifts, true).unwrap();
            let error = set
                .states
                .iter()
                .filter(|s| s.held == hold)
                .map(|s| s.placed_distance(look.world_from_grip(), &nodes))
                .fold(Real::INFINITY, Real::min);
            match hold {
                HoldSpec::Node(_) => node_errors.push(error),
                _ => mid_errors.push(error),
            }
            let model = GarmentModel::build(&known).unwrap();
            let mut estimator = Estimator::new(set, model, EstimateParams::default()).unwrap();
            all += 1;
            if let Ok(estimate) = estimator.estimate(std::slice::from_ref(&look))
                && let Some(chosen) = &estimate.decision.chosen
                && hold.within_half_edge(&chosen.held)
            {
                right += 1;
            }
        }
        println!(
            "  {material} {label}: shape error median nodes {:.1} cm, midpoints {:.1} cm; final state right {right} of {all}",
            100.0 * median(&mut node_errors),
            100.0 * median(&mut mid_errors),
        );
    }
}
