//! The vision module for a robot program that looks and grasps: the
//! prediction set, the garment model and Section IV's estimator in one
//! value, which gives the estimate of a look and the plan of its grasp.

use drape_estimate::{
    EstimateError, EstimateParams, Estimator, Observation, StateEstimate, Timings,
};
use drape_garment::GarmentModel;
use drape_predict::PredictionSet;

use crate::{GraspError, GraspParams, GraspPlan, plan_grasp};

/// Section IV and Section V over one prediction set: built once per
/// garment, then [`Vision::estimate`] on each look and [`Vision::plan`] on
/// its estimate. The set and the model are given once, and the plan is
/// made on the same ones the estimate matched.
pub struct Vision {
    estimator: Estimator,
    grasp: GraspParams,
}

impl Vision {
    /// The vision module of `model`'s garment with the states of `set`;
    /// fails as [`Estimator::new`] does (a set of another garment, a target
    /// part the style does not have).
    pub fn new(
        set: PredictionSet,
        model: GarmentModel,
        estimate: EstimateParams,
        grasp: GraspParams,
    ) -> Result<Vision, EstimateError> {
        Ok(Vision {
            estimator: Estimator::new(set, model, estimate)?,
            grasp,
        })
    }

    /// Section IV on `looks` at the same hanging garment, the first the
    /// look to grasp from (see [`Estimator::estimate`]).
    pub fn estimate(&mut self, looks: &[Observation]) -> Result<StateEstimate, EstimateError> {
        self.estimator.estimate(looks)
    }

    /// Section V: the grasp of the part `estimate` chose, seen in `look`
    /// (the estimate's first look).
    pub fn plan(
        &self,
        look: &Observation,
        estimate: &StateEstimate,
    ) -> Result<GraspPlan, GraspError> {
        let e = &self.estimator;
        plan_grasp(look, estimate, e.set(), e.model(), &self.grasp)
    }

    /// The estimator, with its set, model and parameters.
    pub fn estimator(&self) -> &Estimator {
        &self.estimator
    }

    /// The grasp's parameters.
    pub fn grasp_params(&self) -> &GraspParams {
        &self.grasp
    }

    /// Seconds per step of the last estimate.
    pub fn timings(&self) -> &Timings {
        self.estimator.timings()
    }
}
