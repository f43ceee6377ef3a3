//! Beyond the paper: which further look to take. After the first look the
//! posterior still spreads over a few rival holds; a turn of the first
//! gripper about the vertical shows the garment from another side, where
//! some rivals look alike and others do not. Each candidate pose of the
//! gripper is rated by the posterior probability of a wrong hold to be
//! expected after a look from there, and the best is chosen.
//!
//! The expectation takes each rival `i` in turn as the truth, with its
//! first-look probability `p_i`, and the garment as looking exactly like
//! its shape: the look's two views then score rival `j` at `R_ij`, the
//! overlap ratio of the two shapes' silhouettes there, against the truth's
//! 2, and the posterior after the look weighs `j` by `p_j exp(−2 (2 −
//! R_ij) / T)` at the confidence's temperature `T`. The rating is
//! `Σ_i p_i Σ_{j wrong for i} w_ij / Σ_j w_ij`, where `j` is wrong for `i`
//! when its hold is not within half an edge of `i`'s (the benchmark's
//! rule). It needs only the prediction set, the rig and the poses: no image
//! of the look.

use drape_camera::StereoRig;
use drape_garment::GarmentModel;
use drape_geom::{Pose, Real};
use drape_predict::PredictionSet;
use serde::Serialize;

use crate::appearance::{self, CoverageCounter, PackedMask};
use crate::{EstimateParams, StateEstimate, summed_r};

/// At most this many of the first look's best states are compared.
pub const MAX_RIVALS: usize = 24;

/// States whose first-look weight is below this share of the best's are
/// left out of the comparison.
const LEAST_WEIGHT: Real = 1e-3;

/// The views a look scores each state in.
const VIEWS_PER_LOOK: Real = 2.0;

/// The further look chosen, and how each candidate was rated.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LookChoice {
    /// Index of the chosen candidate pose; `None` when there were no
    /// candidates or no rivals.
    pub chosen: Option<usize>,
    /// Per candidate pose, the expected posterior probability of a wrong
    /// hold after a look from there (see the module's notes).
    pub expected_error: Vec<Real>,
    /// The same before any further look, from the first look's posterior.
    pub error_before: Real,
    /// How many states were compared.
    pub rivals: usize,
}

/// Rates a further look from each of `candidates` (the first gripper's
/// pose, `world_from_grip`, after a turn), seen through `rig`'s left
/// camera, given the first look's `estimate` (extended procedure), and
/// chooses the one of least expected error (the first of equals).
pub fn choose_look(
    estimate: &StateEstimate,
    rig: &StereoRig,
    candidates: &[Pose],
    set: &PredictionSet,
    model: &GarmentModel,
    params: &EstimateParams,
) -> LookChoice {
    let temperature = params.confidence_temperature;
    let [left, right] = &estimate.views;
    let mut by_r: Vec<(usize, bool, Real)> = summed_r([left, right], &[], params)
        .into_iter()
        .map(|(index, (r, mirrored))| (index, mirrored, r))
        .collect();
    by_r.sort_by(|a, b| b.2.total_cmp(&a.2));
    let top = by_r.first().map_or(0.0, |s| s.2);
    let rivals: Vec<(usize, bool, Real)> = by_r
        .into_iter()
        .map(|(index, mirrored, r)| (index, mirrored, ((r - top) / temperature).exp()))
        .filter(|s| s.2 >= LEAST_WEIGHT)
        .take(MAX_RIVALS)
        .collect();
    let total: Real = rivals.iter().map(|s| s.2).sum();
    let p: Vec<Real> = rivals.iter().map(|s| s.2 / total).collect();
    let wrong: Vec<Vec<bool>> = rivals
        .iter()
        .map(|a| {
            let held = &set.states[a.0].held;
            rivals
                .iter()
                .map(|b| !held.within_half_edge(&set.states[b.0].held))
                .collect()
        })
        .collect();
    // Before the look every rival keeps its weight.
    let error_before = expected_wrong(&p, &wrong, |_, _| 1.0);
    let camera = rig.left();
    let (width, height) = camera.image_size();
    let counter = CoverageCounter::new(width as usize, height as usize);
    let expected_error: Vec<Real> = candidates
        .iter()
        .map(|pose| {
            let silhouettes: Vec<Option<PackedMask>> = rivals
                .iter()
                .map(|&(index, mirrored, _)| {
                    let state = &set.states[index];
                    let seen = appearance::project_state(camera, state, pose, mirrored)?;
                    Some(counter.packed(&seen, &state.drawn_triangles(&model.triangles)))
                })
                .collect();
            let r = |i: usize, j: usize| match (&silhouettes[i], &silhouettes[j]) {
                (Some(a), Some(b)) => a.overlap_ratio(b),
                _ => 0.0,
            };
            expected_wrong(&p, &wrong, |i, j| {
                (-VIEWS_PER_LOOK * (2.0 - r(i, j)) / temperature).exp()
            })
        })
        .collect();
    let chosen = (!rivals.is_empty())
        .then(|| {
            expected_error
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .map(|(k, _)| k)
        })
        .flatten();
    LookChoice {
        chosen,
        expected_error,
        error_before,
        rivals: rivals.len(),
    }
}

/// `Σ_i p_i Σ_{j wrong for i} p_j w(i, j) / Σ_j p_j w(i, j)`.
fn expected_wrong(p: &[Real], wrong: &[Vec<bool>], w: impl Fn(usize, usize) -> Real) -> Real {
    (0..p.len())
        .map(|i| {
            let (mut all, mut bad) = (0.0, 0.0);
            for j in 0..p.len() {
                let weight = p[j] * if i == j { 1.0 } else { w(i, j) };
                all += weight;
                if wrong[i][j] {
                    bad += weight;
                }
            }
            if all > 0.0 { p[i] * bad / all } else { 0.0 }
        })
        .sum()
}
