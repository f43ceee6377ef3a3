//! Paper Section III: the possible hanging shapes of a garment.
//!
//! For every held point (every node, and optionally every midpoint of two
//! adjacent nodes) the garment model is lifted from the table and solved for
//! its hanging equilibrium ([`drape_physics::spring_model::hang`]). Each
//! shape is kept in the first gripper's frame (origin at the held point, +Z
//! down, +Y the cloth normal at the grip, the view direction), so it can be
//! placed at any gripper pose with [`PredictedState::place`].
//!
//! Two models predict the shapes ([`PredictionModel`]): the paper's spring
//! model, here, and the cloth model ([`cloth_model`]), a simulation of the
//! garment's cloth the caller hands in.
//!
//! The set is closed under the garment's **left-right mirror**: of two
//! mirror holds one is solved and the other is its reflection
//! ([`PredictedState::left_right_mirror`]), and a hold on the middle line,
//! which may fall to either side, has both folds where they differ.
//!
//! A hold has **several rest shapes**: [`predict`] lifts each hold straight
//! up once, [`predict_shapes`] tries several lifts ([`lift`]) and keeps each
//! rest shape they reach with its share of the tries
//! ([`PredictedState::share`]), the prior the estimate weighs it by. A
//! [`Predictor`] names the model and the tries per hold; its default, the
//! vision module's, is the spring model with
//! [`cloth_model::SPRING_MODEL_LIFTS`] lifts.
//!
//! Each shape has a **depth mirror**: its reflection through the plane that
//! contains the held point and is perpendicular to the view direction, i.e.
//! `y → −y` in the grip frame. Under weak perspective both look the same;
//! Section V picks one. [`Mirror`] names which of the two a shape is placed
//! as, and [`StateKey`] a state with it.
//!
//! ```
//! use drape_garment::{GarmentModel, GarmentSpec, Style};
//! use drape_predict::{Holds, predict};
//! let spec = GarmentSpec::with_defaults(Style::Towel);
//! let set = predict(&spec, Holds::Nodes, true).unwrap();
//! // A state per node, then the other fold of a hold on the middle line
//! // where its two folds differ.
//! assert!(set.states.len() >= 12);
//! assert_eq!(set.states[11].held.to_string(), "node:12");
//! ```

pub mod calibration;
pub mod cloth_model;
mod figure;
mod mirror;

pub use cloth_model::{ClothSimulation, PredictionModel, Predictor, no_cloth_simulation};
pub use figure::prediction_svg;
pub use mirror::{Mirror, StateKey};

/// The version of the predicted shapes: bump it whenever a change to the
/// spring model or its defaults changes what [`predict`] returns for the
/// same garment, so that stored prediction sets (the cache) are not reused.
/// 1: the first release; 2: the grip plane across the pinch, and the
/// pre-buckling compression scaled by the material's weight per stiffness;
/// 3: bending hinges; 4: closed under the left-right mirror, with both folds
/// of a hold on the middle line; 5: several rest shapes per hold, each with
/// its share of the lifts.
pub const MODEL_VERSION: u32 = 5;

use drape_garment::{GarmentError, GarmentModel, GarmentSpec, HoldSpec};
use drape_geom::{NodeId, Point3, Pose, Real};
use drape_physics::spring_model::{HangParams, Hold, Lift, SolveDiagnostics, hang_lifted};
use rayon::prelude::*;

/// Which held points to predict.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Holds {
    /// Every node.
    Nodes,
    /// Every node and the midpoint of every pair of adjacent nodes.
    NodesAndMidpoints,
}

impl std::str::FromStr for Holds {
    type Err = String;
    fn from_str(s: &str) -> Result<Holds, String> {
        match s {
            "nodes" => Ok(Holds::Nodes),
            "nodes+midpoints" => Ok(Holds::NodesAndMidpoints),
            other => Err(format!(
                "holds {other:?}: expected nodes or nodes+midpoints"
            )),
        }
    }
}

/// One predicted state: the garment hanging from one point.
#[derive(Clone, Debug, PartialEq)]
pub struct PredictedState {
    /// Where it is held.
    pub held: HoldSpec,
    /// Node positions in the grip frame, metres (node k at index k − 1).
    pub nodes: Vec<Point3>,
    /// A finer surface of the same shape, when the prediction model has one
    /// (the cloth model's mesh): the appearance is then drawn from it
    /// instead of the nodes' triangles.
    pub surface: Option<Surface>,
    /// The share of the hold's tries (lifts, or the cloth model's garments)
    /// that came to this shape: a prior over the hold's shapes, which sums
    /// to 1 over them (1 for a hold with one shape).
    pub share: Real,
    /// How the solve went.
    pub diagnostics: SolveDiagnostics,
}

impl PredictedState {
    /// The depth mirror: `y → −y` in the grip frame.
    pub fn depth_mirror(&self) -> Vec<Point3> {
        self.nodes
            .iter()
            .map(|p| Point3::new(p.x, -p.y, p.z))
            .collect()
    }

    /// The shape of the garment held at the mirror hold `held`: the garment
    /// and its lift are left-right symmetric, so that shape is this one
    /// reflected through the grip frame's X = 0 plane (the plane through the
    /// grip holding Z, down, and Y, the grip normal, which the reflection
    /// keeps), with each node taking its mirror's place (`mirror`, the
    /// model's). A surface is reflected too, its triangles turned back to
    /// face the same way.
    pub fn left_right_mirror(&self, held: HoldSpec, mirror: &[NodeId]) -> PredictedState {
        let reflect = |p: &Point3| Point3::new(-p.x, p.y, p.z);
        let mut nodes = self.nodes.clone();
        for (i, p) in self.nodes.iter().enumerate() {
            nodes[mirror.get(i).map_or(i, |m| m.index())] = reflect(p);
        }
        PredictedState {
            held,
            nodes,
            surface: self.surface.as_ref().map(|s| Surface {
                vertices: s.vertices.iter().map(reflect).collect(),
                triangles: s.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect(),
            }),
            share: self.share,
            diagnostics: self.diagnostics,
        }
    }

    /// The RMS distance of the nodes, placed at `world_from_grip`, from
    /// `points` (the same nodes, world frame), the nearer of the two depth
    /// mirrors, metres: how far the shape is from a measured one.
    pub fn placed_distance(&self, world_from_grip: &Pose, points: &[Point3]) -> Real {
        Mirror::BOTH
            .map(|mirror| rms_distance(&self.place(world_from_grip, mirror), points))
            .into_iter()
            .fold(Real::INFINITY, Real::min)
    }

    /// Node positions in the world for a gripper at `world_from_grip`, as
    /// simulated or the depth mirror (`mirror`).
    pub fn place(&self, world_from_grip: &Pose, mirror: Mirror) -> Vec<Point3> {
        place(&self.nodes, world_from_grip, mirror)
    }

    /// The points the state's appearance is drawn from, placed as
    /// [`PredictedState::place`] places the nodes: the nodes, then the
    /// surface's vertices when there is a surface. [`Self::drawn_triangles`]
    /// index into them.
    pub fn place_drawn(&self, world_from_grip: &Pose, mirror: Mirror) -> Vec<Point3> {
        let mut points = self.place(world_from_grip, mirror);
        if let Some(surface) = &self.surface {
            points.extend(place(&surface.vertices, world_from_grip, mirror));
        }
        points
    }

    /// The triangles the appearance is drawn with, over the points of
    /// [`Self::place_drawn`]: the surface's when there is one, else the
    /// model's own triangles over the nodes (`model_triangles`).
    pub fn drawn_triangles(&self, model_triangles: &[[usize; 3]]) -> Vec<[usize; 3]> {
        match &self.surface {
            Some(surface) => {
                let offset = self.nodes.len();
                surface
                    .triangles
                    .iter()
                    .map(|t| t.map(|i| i + offset))
                    .collect()
            }
            None => model_triangles.to_vec(),
        }
    }
}

fn place(points: &[Point3], world_from_grip: &Pose, mirror: Mirror) -> Vec<Point3> {
    let sign = mirror.y_sign();
    points
        .iter()
        .map(|p| world_from_grip * Point3::new(p.x, sign * p.y, p.z))
        .collect()
}

/// A triangulated surface in the grip frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// Vertex positions, metres.
    pub vertices: Vec<Point3>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[usize; 3]>,
}

/// The prediction set of one garment.
#[derive(Clone, Debug, PartialEq)]
pub struct PredictionSet {
    /// The garment it was computed for.
    pub garment: GarmentSpec,
    /// The states, nodes first (in node order), then midpoints. A model
    /// that gives several shapes per hold (the cloth model's variants)
    /// repeats that order for each. The spring model's set ends with the
    /// other fold of the holds on the middle line whose two folds differ.
    pub states: Vec<PredictedState>,
}

impl PredictionSet {
    /// Whether the set's shapes are the garment's hanging shapes: `Ok(None)`
    /// when every state converged, a warning naming the holds that did not
    /// when some did not (their shapes may be wrong, the rest are usable),
    /// and an error when more than half did not: such a set predicts
    /// nothing (a garment of absurd sizes or material, usually).
    pub fn convergence(&self) -> Result<Option<String>, PredictError> {
        let unconverged: Vec<String> = self
            .states
            .iter()
            .filter(|s| !s.diagnostics.converged)
            .map(|s| s.held.to_string())
            .collect();
        let n = unconverged.len();
        let of = self.states.len();
        if 2 * n > of {
            return Err(PredictError::Unconverged { unconverged: n, of });
        }
        Ok((n > 0).then(|| {
            format!(
                "{n} of {of} predicted states did not converge ({}); their shapes may be wrong",
                unconverged.join(", ")
            )
        }))
    }
}

/// Why a prediction set cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum PredictError {
    /// Most of the states did not converge.
    #[error(
        "{unconverged} of {of} predicted states did not converge: the garment's sizes or material are likely wrong; check the garment file"
    )]
    Unconverged {
        /// How many did not.
        unconverged: usize,
        /// Of how many.
        of: usize,
    },
    /// The garment is invalid.
    #[error(transparent)]
    Garment(#[from] GarmentError),
    /// A hold is invalid for the garment.
    #[error("{0}")]
    Hold(String),
    /// The solve failed.
    #[error(transparent)]
    Physics(#[from] drape_physics::spring_model::PhysicsError),
    /// A count of shapes per hold that is none, or absurdly many.
    #[error(
        "{0} shapes per hold: give 1 to {max} (16 gave no more than 8)",
        max = cloth_model::MAX_SHAPES
    )]
    Shapes(usize),
    /// The cloth model's simulation failed ([`ClothSimulation`]).
    #[error("the cloth model's simulation: {0}")]
    Cloth(String),
}

/// The held points of `holds` for `model`, in a fixed order.
pub fn hold_specs(model: &GarmentModel, holds: Holds) -> Vec<HoldSpec> {
    let mids = match holds {
        Holds::Nodes => Vec::new(),
        Holds::NodesAndMidpoints => HoldSpec::every_midpoint(model).collect(),
    };
    HoldSpec::every_node(model).chain(mids).collect()
}

/// Predicts the hanging shape at each hold of `holds`. `parallel` spreads the
/// states over rayon's threads; the result is identical either way, because
/// every state is solved on its own.
pub fn predict(
    spec: &GarmentSpec,
    holds: Holds,
    parallel: bool,
) -> Result<PredictionSet, PredictError> {
    predict_with(spec, holds, &HangParams::default(), parallel)
}

/// [`predict`] with the hanging solve's parameters given.
pub fn predict_with(
    spec: &GarmentSpec,
    holds: Holds,
    params: &HangParams,
    parallel: bool,
) -> Result<PredictionSet, PredictError> {
    predict_shapes(spec, holds, params, 1, parallel)
}

/// The prediction set with `lifts` lifts tried at every hold ([`lift`]): the
/// first straight up, as [`predict`] lifts, the others perturbed. Of the
/// rest shapes they come to, those that coincide (within
/// [`SAME_SHAPE_M`]) are one state, whose [`PredictedState::share`] is the
/// share of the lifts that came to it. The states are the first shape of
/// every hold in hold order, then the further shapes, again in hold order.
///
/// Of each mirror pair of holds the first in order is lifted and the other
/// takes its shapes reflected ([`PredictedState::left_right_mirror`]), so
/// the set is closed under the garment's symmetry. A hold on the middle line
/// (its own mirror) may fall to either side, so each of its shapes counts
/// its reflection as a lift too: with one lift it has both folds where they
/// differ.
pub fn predict_shapes(
    spec: &GarmentSpec,
    holds: Holds,
    params: &HangParams,
    lifts: usize,
    parallel: bool,
) -> Result<PredictionSet, PredictError> {
    let model = GarmentModel::build(spec)?;
    let specs = hold_specs(&model, holds);
    let source = mirror_sources(&model, &specs);
    let solves: Vec<(usize, usize)> = (0..specs.len())
        .filter(|&i| source[i] == i)
        .flat_map(|i| (0..lifts.max(1)).map(move |k| (i, k)))
        .collect();
    let solve = |&(i, k): &(usize, usize)| {
        let (lift, params) = lift(&model, params, k);
        predict_lifted(&model, specs[i], &params, &lift)
    };
    let lifted: Vec<PredictedState> = if parallel {
        solves.par_iter().map(solve).collect::<Result<_, _>>()?
    } else {
        solves.iter().map(solve).collect::<Result<_, _>>()?
    };
    let mut shapes: Vec<Vec<PredictedState>> = vec![Vec::new(); specs.len()];
    for ((i, _), state) in solves.iter().zip(lifted) {
        shapes[*i].push(state);
    }
    Ok(PredictionSet {
        garment: spec.clone(),
        states: firsts_then_the_rest(closed_under_mirror(&model, &specs, &source, shapes)),
    })
}

/// For each hold of `specs`, the index of the hold whose shapes it takes:
/// its own, or its mirror's where that comes first. Only the holds that are
/// their own source are solved.
pub(crate) fn mirror_sources(model: &GarmentModel, specs: &[HoldSpec]) -> Vec<usize> {
    (specs.iter().enumerate())
        .map(|(i, held)| {
            let mirror = held.mirrored(model);
            specs[..i].iter().position(|h| *h == mirror).unwrap_or(i)
        })
        .collect()
}

/// Every hold's merged shapes, from `tries`, the shapes solved at each
/// hold that is its own `source` (empty elsewhere): a mirror hold takes its
/// source's shapes reflected, and a hold on the middle line counts each
/// shape's reflection as a try too.
pub(crate) fn closed_under_mirror(
    model: &GarmentModel,
    specs: &[HoldSpec],
    source: &[usize],
    mut tries: Vec<Vec<PredictedState>>,
) -> Vec<Vec<PredictedState>> {
    for i in 0..specs.len() {
        tries[i] = if source[i] != i {
            (tries[source[i]].iter())
                .map(|s| s.left_right_mirror(specs[i], &model.mirror))
                .collect()
        } else if specs[i].mirrored(model) == specs[i] {
            let both_folds = (tries[i].iter())
                .flat_map(|s| [s.clone(), s.left_right_mirror(s.held, &model.mirror)])
                .collect();
            merge_shapes(both_folds)
        } else {
            merge_shapes(std::mem::take(&mut tries[i]))
        };
    }
    tries
}

/// The states of every hold's shapes, `shapes` in hold order: the first
/// shape of every hold, then the second of those that have one, and so on.
pub(crate) fn firsts_then_the_rest(shapes: Vec<Vec<PredictedState>>) -> Vec<PredictedState> {
    let most = shapes.iter().map(Vec::len).max().unwrap_or(0);
    let mut by_hold: Vec<std::vec::IntoIter<PredictedState>> =
        shapes.into_iter().map(Vec::into_iter).collect();
    (0..most)
        .flat_map(|_| {
            by_hold
                .iter_mut()
                .filter_map(Iterator::next)
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Two shapes of a hold closer than this, RMS over the nodes and the nearer
/// of their depth mirrors, are one rest shape, metres.
pub const SAME_SHAPE_M: Real = 0.01;

/// How far from the flat layout [`lift`] displaces a node at most before
/// its lift, metres: up to this high, and half of it sideways.
pub const LIFT_RUFFLE_M: Real = 0.03;

/// How far aside [`lift`] sways a lift at most, metres.
pub const LIFT_SWAY_M: Real = 0.15;

/// Lift `k` of a hold, and the solve's parameters for it: lift 0 is
/// straight up from the flat garment in `params`' steps
/// ([`drape_physics::spring_model::hang`]'s); lift
/// `k > 0` is drawn from seed `k` alone, the same at every hold: each node
/// displaced up to [`LIFT_RUFFLE_M`] up and half that sideways, a sway of
/// up to [`LIFT_SWAY_M`] in a random direction, and 4 to 12 lift steps.
pub fn lift(model: &GarmentModel, params: &HangParams, k: usize) -> (Lift, HangParams) {
    use rand::{RngExt, SeedableRng};
    if k == 0 {
        return (Lift::default(), *params);
    }
    let mut rng = rand_pcg::Pcg64::seed_from_u64(0x11f7_0000_0000_0000 ^ k as u64);
    let side = LIFT_RUFFLE_M / 2.0;
    let start_offsets = (model.nodes.iter())
        .map(|_| {
            drape_geom::Vector3::new(
                rng.random_range(-side..=side),
                rng.random_range(-side..=side),
                rng.random_range(0.0..=LIFT_RUFFLE_M),
            )
        })
        .collect();
    let angle = rng.random_range(0.0..std::f64::consts::TAU);
    let sway = rng.random_range(0.0..=LIFT_SWAY_M);
    let lift = Lift {
        start_offsets,
        sway: drape_geom::Vector3::new(angle.cos(), angle.sin(), 0.0) * sway,
    };
    let steps = rng.random_range(4..=12);
    (
        lift,
        HangParams {
            lift_steps: steps,
            ..*params
        },
    )
}

/// `states` (the shapes of one hold) with those that coincide merged: each
/// shape within [`SAME_SHAPE_M`] of an earlier one adds its share to it. The
/// first of each is kept, and the shares are scaled to sum to 1 (tries of
/// share 1 each count alike).
pub fn merge_shapes(states: Vec<PredictedState>) -> Vec<PredictedState> {
    let of: Real = states.iter().map(|s| s.share).sum();
    let mut kept: Vec<PredictedState> = Vec::new();
    for state in states {
        let share = state.share / of;
        match (kept.iter_mut())
            .find(|k| k.placed_distance(&Pose::identity(), &state.nodes) < SAME_SHAPE_M)
        {
            Some(same) => same.share += share,
            None => kept.push(PredictedState { share, ..state }),
        }
    }
    kept
}

/// The RMS distance between corresponding points, metres.
pub fn rms_distance(a: &[Point3], b: &[Point3]) -> Real {
    let sum: Real = a.iter().zip(b).map(|(p, q)| (p - q).norm_squared()).sum();
    (sum / a.len().max(1) as Real).sqrt()
}

/// The hanging shape of `model` held at `held`, lifted straight up.
pub fn predict_state(
    model: &GarmentModel,
    held: HoldSpec,
    params: &HangParams,
) -> Result<PredictedState, PredictError> {
    predict_lifted(model, held, params, &Lift::default())
}

/// The hanging shape of `model` held at `held` after `lift`.
pub fn predict_lifted(
    model: &GarmentModel,
    held: HoldSpec,
    params: &HangParams,
    lift: &Lift,
) -> Result<PredictedState, PredictError> {
    let weights = held.weights(model).map_err(PredictError::Hold)?;
    let shape = hang_lifted(model, &Hold { weights }, params, lift)?;
    Ok(PredictedState {
        held,
        nodes: shape.nodes_in_grip,
        surface: None,
        share: 1.0,
        diagnostics: shape.diagnostics,
    })
}
