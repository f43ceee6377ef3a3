//! Which model predicts the hanging shapes ([`PredictionModel`]), and the
//! cloth prediction model: a finer one than the paper's spring model, as the
//! paper's conclusion calls for.
//!
//! The cloth model is a continuum cloth with contact, the simulated cell's,
//! hanging the garment file and [`CLOTH_MODEL_VARIANTS`] − 1 variants of its
//! sizes at a [`CLOTH_MODEL_EDGE_M`] mesh, each state keeping its mesh as
//! its [`Surface`]. This crate does not simulate cloth: the caller hands in
//! the simulation as a [`ClothSimulation`] (the cell's, at
//! [`CLOTH_MODEL_EDGE_M`]: `drape_world::hanging_shapes_at`), whose shapes
//! are `drape_physics`' [`ClothShapes`]. So the vision module never depends
//! on the cell, and sees only what a simulation of the garment description
//! gives.

use drape_garment::{GarmentModel, GarmentSpec, HoldSpec};
use drape_physics::cloth::ClothShapes;
use drape_physics::spring_model::{HangParams, SolveDiagnostics};

use crate::{
    Holds, PredictError, PredictedState, PredictionSet, Surface, closed_under_mirror,
    firsts_then_the_rest, hold_specs, merge_shapes, mirror_sources, predict_shapes,
};

/// Mesh edge of the cloth prediction model, metres: the edge the caller's
/// [`ClothSimulation`] runs at. 5 cm: the pullover's
/// 59 holds take about 27 s a garment on two cores. With one garment per
/// hold and its nodes only (at 3e0de6c, `drape bench paper --ceiling`), the
/// final state was right for 29 (stiff) and 22 (soft) of 59, against 21 and
/// 19 with the spring model; the same twin held at other edges gave 28 and
/// 21 at 3.5 cm, 24 and 16 at 7 cm, and 35 and 31 at 2.5 cm; but at 2.5 cm
/// the model lifts the garment exactly as the cell does (the cell's lift
/// edge), so there it is the cell's own simulation again, and it takes 3 to
/// 5 minutes.
pub const CLOTH_MODEL_EDGE_M: f64 = 0.05;

/// How many garments the cloth model hangs at every hold: the garment as
/// described, and `CLOTH_MODEL_VARIANTS − 1` more whose sizes are drawn
/// within [`CLOTH_MODEL_SIZE_SPREAD`] of it (it joins the cache key).
///
/// A hanging cloth has many resting shapes, and which one it takes turns on
/// details: two garments a few percent apart, held at the same point, often
/// hang 10 cm apart (RMS over the nodes). Each variant is one more shape the
/// estimate matches (states of the same hold; the decision is the hold).
/// The extended procedure's posterior sums over a hold's variants, so more
/// of them sample its shapes better: final states right of 59 on the
/// benchmark's scenes, stiff and soft, at b814c0d: 4 garments 41 and 32, 6
/// 43 and 34, 8 44 and 35. Eight, at twice four's cost; sixteen gave no
/// more (at 0b7ed49, two looks: 49 and 41 against eight's 51 and 39).
/// (Before the posterior ranking, at 36c5be0, with the tuning scenes'
/// figures added: 1 garment 68 and 65, 2 64 and 64, 3 70 and 61, 4 73 and
/// 67, 6 77 and 61.)
pub const CLOTH_MODEL_VARIANTS: usize = 8;

/// The spread of the variants' sizes: each size scaled by `1 + e`, `e`
/// uniform in ±3 %, a tape measure's error on cloth.
pub const CLOTH_MODEL_SIZE_SPREAD: f64 = 0.03;

/// The version of the cloth model's shapes (see [`crate::MODEL_VERSION`]).
/// 1: the first release; 2: each state keeps its mesh as its surface, and
/// the set holds [`CLOTH_MODEL_VARIANTS`] shapes per hold; 3: the variants
/// of a hold that hang alike are one state, with their share, and of each
/// mirror pair of holds one is hung and the other reflected.
pub const CLOTH_MODEL_VERSION: u32 = 3;

/// A simulation of a garment description held at each of `holds`: per hold
/// its coarse nodes and its dense mesh in the grip frame, in the order of
/// the holds, or why it failed. The cloth model is made of one; the caller
/// hands it in.
pub type ClothSimulation<'a> =
    dyn Fn(&GarmentModel, &[HoldSpec]) -> Result<ClothShapes, String> + 'a;

/// The cloth simulation of a caller that predicts with the spring model
/// only: it hangs nothing, and says so.
pub fn no_cloth_simulation(_: &GarmentModel, _: &[HoldSpec]) -> Result<ClothShapes, String> {
    Err("no cloth simulation was handed in: only the spring model can predict here".into())
}

/// Which model predicts the hanging shapes; the paper's by default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PredictionModel {
    /// The paper's spring model: milliseconds a garment.
    #[default]
    Spring,
    /// The cell's continuum cloth at [`CLOTH_MODEL_EDGE_M`], lifted from the
    /// table as the cell's gripper lifts it: closer to a hanging garment, a
    /// thousand times slower. In the simulated cell it is the cell's own
    /// physics (at a coarser mesh), so there its gain is an upper bound of
    /// what it gains on real cloth.
    Cloth,
}

impl std::str::FromStr for PredictionModel {
    type Err = String;
    fn from_str(s: &str) -> Result<PredictionModel, String> {
        [PredictionModel::Spring, PredictionModel::Cloth]
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("model {s:?}: expected spring or cloth"))
    }
}

impl PredictionModel {
    /// The model's name on the command line and in estimate files.
    pub fn name(self) -> &'static str {
        match self {
            PredictionModel::Spring => "spring",
            PredictionModel::Cloth => "cloth",
        }
    }

    /// How many shapes the model tries per hold unless told: the spring
    /// model's [`SPRING_MODEL_LIFTS`] lifts, the cloth model's
    /// [`CLOTH_MODEL_VARIANTS`] garments.
    pub fn default_shapes(self) -> usize {
        match self {
            PredictionModel::Spring => SPRING_MODEL_LIFTS,
            PredictionModel::Cloth => CLOTH_MODEL_VARIANTS,
        }
    }
}

/// How many lifts the spring model tries per hold by default
/// ([`crate::predict_shapes`]). 8: on the benchmark's 118 scenes (`drape
/// bench paper --scenes`) and on 118 held-out ruffled ones (`--ruffle`), the
/// final state was right, 1 lift → 8, stiff and soft: one look 21 → 20 and
/// 24 → 23, held out 21 → 22 and 23 → 25; two looks 18 → 21 and 18 → 24,
/// held out 21 → 20 and 16 → 22. 16 lifts gave no more (one look 18 and
/// 23, two looks 21 and 24). The set is about ten times the one-lift set's
/// cost, computed once per garment and cached.
pub const SPRING_MODEL_LIFTS: usize = 8;

/// What predicts a garment's set: a model, how many shapes it tries at
/// every hold (`--shapes`), and the spring model's knobs (fitted to the
/// garment, [`crate::calibration::fit_hang_params`], or the defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Predictor {
    /// The model.
    pub model: PredictionModel,
    /// Tries per hold, at least 1: the spring model's lifts
    /// ([`crate::predict_shapes`]), the cloth model's garments
    /// ([`predict_cloth`]). The tries that come to one shape are one state.
    pub shapes: usize,
    /// The spring model's hanging solve; the cloth model does not use it.
    pub hang: HangParams,
}

impl Default for Predictor {
    fn default() -> Self {
        Predictor::from(PredictionModel::default())
    }
}

impl From<PredictionModel> for Predictor {
    /// The model with its [`PredictionModel::default_shapes`].
    fn from(model: PredictionModel) -> Self {
        Predictor {
            model,
            shapes: model.default_shapes(),
            hang: HangParams::default(),
        }
    }
}

/// The most tries per hold [`Predictor::new`] takes. 16 lifts gave no more
/// than 8 (see [`SPRING_MODEL_LIFTS`]); 64 hang the cloth model's set for
/// most of an hour, and a mistyped count of thousands would run for days.
pub const MAX_SHAPES: usize = 64;

impl Predictor {
    /// `model` with `shapes` tries per hold, or its default; refuses 0 and
    /// more than [`MAX_SHAPES`].
    pub fn new(model: PredictionModel, shapes: Option<usize>) -> Result<Predictor, PredictError> {
        match shapes {
            Some(shapes) if shapes == 0 || shapes > MAX_SHAPES => Err(PredictError::Shapes(shapes)),
            Some(shapes) => Ok(Predictor {
                shapes,
                ..Predictor::from(model)
            }),
            None => Ok(Predictor::from(model)),
        }
    }

    /// Computes the prediction set of `spec` at `holds`, on every core; the
    /// cloth model hangs its garments with `cloth`, which the spring model
    /// does not use.
    pub fn predict(
        self,
        spec: &GarmentSpec,
        holds: Holds,
        cloth: &ClothSimulation<'_>,
    ) -> Result<PredictionSet, PredictError> {
        match self.model {
            PredictionModel::Spring => predict_shapes(spec, holds, &self.hang, self.shapes, true),
            PredictionModel::Cloth => predict_cloth(spec, holds, self.shapes, cloth),
        }
    }
}

/// The cloth model's prediction set with `variants` garments per hold (see
/// [`CLOTH_MODEL_VARIANTS`]), each hung by `simulate`: of each mirror pair
/// of holds only the first, the other taking its shape reflected, as the
/// spring model's set does (a hold on the middle line counts its
/// reflection as a second try). At each hold the variants that hang alike
/// are one state ([`merge_shapes`], its share the share of the tries), the
/// garment as described first: the states are the first shape of every hold
/// in hold order, then the further ones.
pub fn predict_cloth(
    spec: &GarmentSpec,
    holds: Holds,
    variants: usize,
    simulate: &ClothSimulation<'_>,
) -> Result<PredictionSet, PredictError> {
    let mut shapes: Vec<Vec<PredictedState>> = Vec::new();
    for variant in 0..variants {
        let garment = match variant {
            0 => spec.clone(),
            v => spec.perturbed(CLOTH_MODEL_SIZE_SPREAD, v as u64)?,
        };
        let model = GarmentModel::build(&garment)?;
        let specs = hold_specs(&model, holds);
        // Of each mirror pair one hold is hung and the other reflected.
        let source = mirror_sources(&model, &specs);
        let solved: Vec<HoldSpec> = (specs.iter().enumerate())
            .filter(|&(i, _)| source[i] == i)
            .map(|(_, held)| *held)
            .collect();
        let hung = simulate(&model, &solved).map_err(PredictError::Cloth)?;
        if hung.shapes.len() != solved.len() {
            return Err(PredictError::Cloth(format!(
                "{} shapes for {} holds",
                hung.shapes.len(),
                solved.len()
            )));
        }
        let mut tries: Vec<Vec<PredictedState>> = vec![Vec::new(); specs.len()];
        let own = (0..specs.len()).filter(|&i| source[i] == i);
        for (i, shape) in own.zip(hung.shapes) {
            tries[i].push(PredictedState {
                held: specs[i],
                nodes: shape.nodes,
                surface: Some(Surface {
                    vertices: shape.vertices,
                    triangles: hung.triangles.clone(),
                }),
                share: 1.0,
                // The cloth's settle in the spring solve's terms: its time
                // steps, and its largest vertex residual over the vertex's
                // weight.
                diagnostics: SolveDiagnostics {
                    iterations: shape.lift_stages + shape.settle.steps,
                    final_iterations: shape.settle.steps,
                    residual_relative: shape.settle.max_residual,
                    converged: shape.settle.settled,
                },
            });
        }
        let merged = closed_under_mirror(&model, &specs, &source, tries);
        shapes.resize_with(specs.len(), Vec::new);
        for (all, hold) in shapes.iter_mut().zip(merged) {
            all.extend(hold);
        }
    }
    Ok(PredictionSet {
        garment: spec.clone(),
        states: firsts_then_the_rest(shapes.into_iter().map(merge_shapes).collect()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use drape_garment::Style;
    use drape_physics::cloth::{ClothShape, SettleReport};

    /// The flat layout's nodes at z = 0.
    fn layout(garment: &GarmentModel) -> Vec<drape_geom::Point3> {
        garment
            .nodes
            .iter()
            .map(|p| drape_geom::Point3::new(p.x, p.y, 0.0))
            .collect()
    }

    /// A stand-in for the cell: each garment "hangs" in its flat layout,
    /// its one triangle of dense mesh over its first three nodes, settled
    /// in as many steps as it has holds.
    fn flat_layout(garment: &GarmentModel, holds: &[HoldSpec]) -> Result<ClothShapes, String> {
        let settle = SettleReport {
            settled: true,
            steps: holds.len(),
            factorizations: 1,
            simulated_s: 1.0,
            max_speed_m_s: 0.0,
            max_residual: 1e-4,
            wall_s: 0.0,
        };
        let shape = ClothShape {
            nodes: layout(garment),
            vertices: layout(garment)[..3].to_vec(),
            lift_stages: 5,
            settle,
        };
        Ok(ClothShapes {
            triangles: vec![[0, 1, 2]],
            shapes: vec![shape; holds.len()],
        })
    }

    /// [`flat_layout`] stretched tenfold, so that garments a few percent
    /// apart in size hang apart.
    fn stretched(garment: &GarmentModel, holds: &[HoldSpec]) -> Result<ClothShapes, String> {
        let mut hung = flat_layout(garment, holds)?;
        for shape in &mut hung.shapes {
            shape.nodes = stretch(&shape.nodes);
        }
        Ok(hung)
    }

    fn stretch(points: &[drape_geom::Point3]) -> Vec<drape_geom::Point3> {
        points.iter().map(|p| p * 10.0).collect()
    }

    #[test]
    fn the_cloth_model_hangs_one_hold_of_each_mirror_pair_of_the_garment_then_of_each_variant() {
        let spec = GarmentSpec::with_defaults(Style::Towel);
        let asked = std::cell::RefCell::new(Vec::new());
        let recorded = |garment: &GarmentModel, holds: &[HoldSpec]| {
            asked.borrow_mut().push(holds.len());
            stretched(garment, holds)
        };
        let set = predict_cloth(&spec, Holds::Nodes, 3, &recorded).unwrap();
        assert_eq!(set.garment, spec);
        let described = GarmentModel::build(&spec).unwrap();
        // Of the towel's 12 corner and edge nodes, 8 are hung: the other 4
        // are their mirrors.
        let pairs = HoldSpec::every_node(&described)
            .filter(|h| h.mirrored(&described).state() < h.state())
            .count();
        assert_eq!(*asked.borrow(), vec![12 - pairs; 3]);
        assert_eq!(set.states.len(), 36);
        let variant = |v: u64| {
            GarmentModel::build(&spec.perturbed(CLOTH_MODEL_SIZE_SPREAD, v).unwrap()).unwrap()
        };
        for (part, model) in set
            .states
            .chunks(12)
            .zip([described, variant(1), variant(2)])
        {
            let hung = stretch(&layout(&model));
            for (state, held) in part.iter().zip(HoldSpec::every_node(&model)) {
                assert_eq!(state.held, held);
                let reflected = held.mirrored(&model).state() < held.state();
                let mut expected = hung.clone();
                if reflected {
                    for (i, p) in hung.iter().enumerate() {
                        expected[model.mirror[i].index()] = drape_geom::Point3::new(-p.x, p.y, p.z);
                    }
                }
                assert_eq!(state.nodes, expected, "{held}");
                assert!((state.share - 1.0 / 3.0).abs() < 1e-12);
                let surface = state.surface.as_ref().unwrap();
                let triangle = if reflected { [0, 2, 1] } else { [0, 1, 2] };
                assert_eq!(surface.triangles, [triangle]);
                let expected = SolveDiagnostics {
                    iterations: 5 + 12 - pairs,
                    final_iterations: 12 - pairs,
                    residual_relative: 1e-4,
                    converged: true,
                };
                assert_eq!(state.diagnostics, expected);
            }
        }
    }

    #[test]
    fn variants_that_hang_alike_are_one_state_of_the_garment_as_described() {
        // A stand-in that hangs every variant as it hangs the garment.
        let spec = GarmentSpec::with_defaults(Style::Towel);
        let described = layout(&GarmentModel::build(&spec).unwrap());
        let alike = |garment: &GarmentModel, holds: &[HoldSpec]| {
            let mut hung = flat_layout(garment, holds)?;
            for shape in &mut hung.shapes {
                shape.nodes = described.clone();
            }
            Ok(hung)
        };
        let set = predict_cloth(&spec, Holds::Nodes, 3, &alike).unwrap();
        assert_eq!(set.states.len(), 12);
        for state in &set.states {
            assert_eq!(state.nodes, described);
            assert!((state.share - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn a_failed_or_short_simulation_is_an_error() {
        let spec = GarmentSpec::with_defaults(Style::Towel);
        let failing = |_: &GarmentModel, _: &[HoldSpec]| Err("diverged".to_string());
        let e = Predictor::from(PredictionModel::Cloth)
            .predict(&spec, Holds::Nodes, &failing)
            .unwrap_err();
        assert!(e.to_string().contains("diverged"), "{e}");
        let short = |g: &GarmentModel, h: &[HoldSpec]| flat_layout(g, &h[1..]);
        let e = predict_cloth(&spec, Holds::Nodes, 1, &short).unwrap_err();
        assert!(e.to_string().contains("7 shapes for 8 holds"), "{e}");
        // The spring model hangs nothing in it.
        let set = Predictor::from(PredictionModel::Spring)
            .predict(&spec, Holds::Nodes, &failing)
            .unwrap();
        assert!(set.states.iter().all(|s| s.surface.is_none()));
    }

    #[test]
    fn the_model_names_parse_and_others_are_refused() {
        assert_eq!("spring".parse(), Ok(PredictionModel::Spring));
        assert_eq!("cloth".parse(), Ok(PredictionModel::Cloth));
        let why = "mass".parse::<PredictionModel>().unwrap_err();
        assert!(why.contains("spring or cloth"), "{why}");
    }
}
