//! Section IV and V stages of `drape bench speed`: `estimate_640x480` and
//! `estimate_1280x960`, the state estimate of one stereo pair (both views
//! and their synthesis, [`drape_estimate::estimate`] only) with the
//! prediction set already computed, and per step of the estimate
//! (`estimate_640x480.observed_region`, `.model_appearance`, ...: the
//! estimate's own `timing_s`, summed over its views, median over the same
//! runs).
//!
//! The observation is synthetic, so no world is needed: the default
//! pullover's prediction set by the default predictor (nodes and
//! midpoints, every rest shape its lifts reach, each with its depth mirror)
//! held at its hem corner
//! (node 10, where handling starts) 1.4 m up on the cell's vertical, painted
//! in one colour on a different background in both cameras of the default
//! cell rig at each resolution. Every run does the work of a real pair: the
//! region is grown, every hypothesis projected, adjusted and rasterised.
//!
//! `estimate_640x480_cloth_model` is the same at 640×480 with the cloth
//! model's set (every variant of every hold, each drawn from its mesh),
//! painted from its own node-10 state. `estimate_640x480_two_looks` is the
//! spring model's at 640×480 with a further look, the garment turned as
//! `bench paper`'s `two_looks` turns it
//! ([`drape_world::scene::LOOK_TURN_DEG`], [`drape_estimate::estimate_looks`]).
//! `grasp_640x480` is Section V's plan of the `estimate_640x480` pair's
//! decision, what it adds to the estimate. `verify_640x480` is Section VI
//! after that grasp: the spring model solved anew for the decided state
//! held also at the grasped part at the plan's goal, projected into both
//! views and compared with the garment region of a pair at 640×480 (the
//! same pair: the timing is the same work whatever the verdict).
//! `register_640x480` registers the decided shape to the same pair given
//! each camera's depth (the painted shape's exact depth);
//! `grasp_640x480_depth` is the plan with that depth (registration, the
//! target on the measured cloth), and `look_640x480_depth` the whole look:
//! estimate, registration and plan.

use std::collections::BTreeMap;

use drape_camera::StereoRig;
use drape_estimate::overlay::synthetic_observation;
use drape_estimate::{EstimateParams, Estimator};
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Style};
use drape_geom::{NodeId, Pose, Real, Rotation, Vector3};
use drape_predict::{Holds, Mirror, PredictionSet, Predictor, no_cloth_simulation};
use image::Rgb;

use crate::{BenchError, Timing, time_runs};

/// The stages at 640×480 and 1280×960, and at 640×480 with `cloth_set`
/// (the cloth model's set of the default pullover), `runs` runs each.
pub fn stages(runs: usize, cloth_set: &PredictionSet) -> Result<Vec<(String, Timing)>, BenchError> {
    let failed = |stage: &str, reason: String| BenchError::Stage {
        stage: stage.into(),
        reason,
    };
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let model = GarmentModel::build(&spec).map_err(|e| failed("estimate", e.to_string()))?;
    // The default predictor's set, as `drape estimate` has it.
    let set = (Predictor::default())
        .predict(&spec, Holds::NodesAndMidpoints, &no_cloth_simulation)
        .map_err(|e| failed("estimate", e.to_string()))?;
    let held = HoldSpec::Node(NodeId(10));
    let index_in = |set: &PredictionSet| {
        set.states
            .iter()
            .position(|s| s.held == held)
            .ok_or_else(|| failed("estimate", format!("{held} is not in the prediction set")))
    };
    // Approach (+Z) down, cloth normal (+Y) along the cameras' view (+Y).
    let world_from_grip = Pose::from_parts(
        Vector3::new(0.0, 0.0, 1.4).into(),
        Rotation::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI),
    );
    let params = EstimateParams::default();
    let mut out = Vec::new();
    let turn = Rotation::from_axis_angle(
        &Vector3::z_axis(),
        drape_world::scene::LOOK_TURN_DEG.to_radians(),
    );
    let turned_grip =
        Pose::from_parts(world_from_grip.translation, turn * world_from_grip.rotation);
    for (stage, (w, h), set, looks) in [
        ("estimate_640x480", (640, 480), &set, 1),
        ("estimate_1280x960", (1280, 960), &set, 1),
        ("estimate_640x480_cloth_model", (640, 480), cloth_set, 1),
        ("estimate_640x480_two_looks", (640, 480), &set, 2),
    ] {
        let index = index_in(set)?;
        let rig = StereoRig::default_cell(w, h).map_err(|e| failed(stage, e.to_string()))?;
        let look_at = |grip: Pose| {
            synthetic_observation(
                &rig,
                set,
                &model,
                grip,
                index,
                Mirror::AsSimulated,
                Rgb([200, 60, 50]),
                Rgb([90, 110, 95]),
            )
            .ok_or_else(|| failed(stage, "the garment is behind a camera".into()))
        };
        let mut views = vec![look_at(world_from_grip)?];
        if looks > 1 {
            views.push(look_at(turned_grip)?);
        }
        let mut estimator = Estimator::new(set.clone(), model.clone(), params.clone())
            .map_err(|e| failed(stage, e.to_string()))?;
        let check = estimator
            .estimate(&views)
            .map_err(|e| failed(stage, e.to_string()))?;
        if check.decision.chosen.is_none() {
            return Err(failed(stage, check.decision.reason));
        }
        // Per-step seconds of the timed runs (not of `time_runs`'s warm-up).
        let mut steps: BTreeMap<&'static str, Vec<Real>> = BTreeMap::new();
        let mut calls = 0usize;
        let total = time_runs(runs, || {
            let result = estimator.estimate(&views);
            if result.is_ok() && calls > 0 {
                for (step, seconds) in estimator.timings().steps() {
                    steps.entry(step).or_default().push(seconds);
                }
            }
            calls += 1;
            result
        });
        out.push((stage.to_string(), total));
        if stage == "estimate_640x480" {
            // Section V on the same pair: what the grasp plan adds.
            let params = drape_grasp::GraspParams::default();
            let plan = || {
                let (set, model) = (estimator.set(), estimator.model());
                drape_grasp::plan_grasp(&views[0], &check, set, model, &params)
            };
            let planned = plan().map_err(|e| failed("grasp_640x480", e.to_string()))?;
            out.push(("grasp_640x480".into(), time_runs(runs, plan)));
            let verify = verify_stage(&views[0], &check, estimator.set(), &model, &planned)
                .map_err(|e| failed("verify_640x480", e))?;
            out.push(("verify_640x480".into(), time_runs(runs, verify)));
            // The same pair with each camera's depth (the painted shape's
            // exact depth): the registration alone, the plan with it, and
            // the whole look (estimate, registration, plan).
            let depth = painted_depth(&views[0], &set.states[index], &model);
            let deep = (views[0].clone().with_depth(depth))
                .map_err(|e| failed("register_640x480", e.to_string()))?;
            let regions = [0, 1].map(|k| check.regions[k].clone());
            let (Some(left), Some(right)) = (&regions[0], &regions[1]) else {
                return Err(failed("register_640x480", "no region".into()));
            };
            let chosen = (check.decision.chosen.as_ref()).map_or(Mirror::AsSimulated, |c| c.mirror);
            let state = &set.states[index];
            let initial = state.place(deep.world_from_grip(), chosen);
            let anchors = [drape_register::Anchor {
                weights: state.held.weights(&model).unwrap_or_default(),
                at: deep.world_from_grip().translation.vector.into(),
            }];
            let register = || {
                drape_register::register(
                    &deep,
                    [left, right],
                    &model,
                    &initial,
                    &anchors,
                    &params.register,
                )
            };
            register().map_err(|e| failed("register_640x480", e.to_string()))?;
            out.push(("register_640x480".into(), time_runs(runs, register)));
            let deep_plan = || {
                let (set, model) = (estimator.set(), estimator.model());
                drape_grasp::plan_grasp(&deep, &check, set, model, &params)
            };
            out.push(("grasp_640x480_depth".into(), time_runs(runs, deep_plan)));
            let deep_views = [deep.clone()];
            let mut whole_estimator =
                Estimator::new(set.clone(), model.clone(), EstimateParams::default())
                    .map_err(|e| failed("look_640x480_depth", e.to_string()))?;
            let whole = || -> Result<(), String> {
                let estimate = whole_estimator
                    .estimate(&deep_views)
                    .map_err(|e| e.to_string())?;
                let (set, model) = (whole_estimator.set(), whole_estimator.model());
                drape_grasp::plan_grasp(&deep_views[0], &estimate, set, model, &params)
                    .map(|_| ())
                    .or_else(|e| match e {
                        drape_grasp::GraspError::TargetHidden { .. } => Ok(()),
                        e => Err(e.to_string()),
                    })
            };
            out.push(("look_640x480_depth".into(), time_runs(runs, whole)));
        }
        for (step, seconds) in steps {
            out.push((format!("{stage}.{step}"), Timing::from_samples(seconds)));
        }
    }
    Ok(out)
}

/// Each camera's exact depth of `state`'s shape placed at the look's
/// gripper: what a depth camera would give of the painted garment.
fn painted_depth(
    look: &drape_estimate::Observation,
    state: &drape_predict::PredictedState,
    model: &GarmentModel,
) -> [Option<drape_robot::DepthImage>; 2] {
    let points = state.place_drawn(look.world_from_grip(), Mirror::AsSimulated);
    let triangles = state.drawn_triangles(&model.triangles);
    [look.rig().left(), look.rig().right()].map(|camera| {
        let (w, h) = camera.image_size();
        let pixels: Vec<drape_geom::Point2> = points
            .iter()
            .map(|p| {
                camera
                    .project(p)
                    .unwrap_or(drape_geom::Point2::new(Real::NAN, Real::NAN))
            })
            .collect();
        let z: Vec<Real> = points
            .iter()
            .map(|p| (camera.camera_from_world() * p).z)
            .collect();
        let raster = drape_imaging::rasterize(w as usize, h as usize, &pixels, &z, &triangles);
        Some(drape_robot::DepthImage::from_fn(w, h, |u, v| {
            image::Luma([raster
                .depth_at(u as usize, v as usize)
                .map_or(f32::NAN, |d| d as f32)])
        }))
    })
}

/// Section VI's work after `plan`: the two-hold expectation and its
/// verdict against `look`, as a closure to time.
fn verify_stage<'a>(
    look: &'a drape_estimate::Observation,
    estimate: &'a drape_estimate::StateEstimate,
    set: &'a PredictionSet,
    model: &'a GarmentModel,
    plan: &'a drape_grasp::GraspPlan,
) -> Result<impl FnMut() -> Result<drape_verify::Verdict, drape_verify::VerifyError> + 'a, String> {
    let chosen = estimate.decision.chosen.as_ref().ok_or("no decision")?;
    let node = match &plan.target {
        drape_estimate::PointKind::TargetPart { node, .. } => node.index(),
        drape_estimate::PointKind::LowestPoint => {
            return Err("the plan takes the lowest point".into());
        }
    };
    let state = &set.states[chosen.index];
    let goal = plan.world_from_goal.translation.vector.into();
    let params = drape_verify::VerifyParams::default();
    Ok(move || {
        let expected = drape_verify::Expectation::two_holds(
            model,
            state,
            plan.mirror.kept,
            look.world_from_grip(),
            node,
            &goal,
            &drape_physics::spring_model::HangParams::default(),
        )?;
        drape_verify::verify(look, &expected, &params)
    })
}

/// The `estimate_640x480` stage's pair and prediction set, made as
/// [`stages`] makes them, for `python_estimate_640x480` to time the same
/// work called from Python.
pub(crate) fn pair_640x480() -> Result<(drape_estimate::Observation, PredictionSet), BenchError> {
    let failed = |reason: String| BenchError::Stage {
        stage: "python_estimate_640x480".into(),
        reason,
    };
    let spec = GarmentSpec::with_defaults(Style::Pullover);
    let model = GarmentModel::build(&spec).map_err(|e| failed(e.to_string()))?;
    let set = (Predictor::default())
        .predict(&spec, Holds::NodesAndMidpoints, &no_cloth_simulation)
        .map_err(|e| failed(e.to_string()))?;
    let held = HoldSpec::Node(NodeId(10));
    let index = (set.states.iter().position(|s| s.held == held))
        .ok_or_else(|| failed(format!("{held} is not in the prediction set")))?;
    let world_from_grip = Pose::from_parts(
        Vector3::new(0.0, 0.0, 1.4).into(),
        Rotation::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI),
    );
    let rig = StereoRig::default_cell(640, 480).map_err(|e| failed(e.to_string()))?;
    let look = synthetic_observation(
        &rig,
        &set,
        &model,
        world_from_grip,
        index,
        Mirror::AsSimulated,
        Rgb([200, 60, 50]),
        Rgb([90, 110, 95]),
    )
    .ok_or_else(|| failed("the garment is behind a camera".into()))?;
    Ok((look, set))
}
