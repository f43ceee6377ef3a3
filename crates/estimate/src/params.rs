//! The estimate's parameters: plain data, each default explained.

use drape_garment::Style;
use drape_geom::Real;
use serde::Serialize;

use crate::region::RegionParams;

/// Which procedure to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Procedure {
    /// The paper's, as published.
    Paper,
    /// With midpoint states, depth mirrors, and ranking and synthesis by the
    /// posterior probability of the hold over both views (and those of any
    /// further look, [`crate::Estimator::estimate`]).
    Extended,
}

/// Parameters of the estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimateParams {
    /// Which procedure.
    pub procedure: Procedure,
    /// The observed region.
    pub region: RegionParams,
    /// Allowed length mismatch in step 2: 0.15. Sizes are known to a few
    /// percent, the spring model's hanging length matched the simulated
    /// cell's dense cloth to 2-3 % (node heights of a hem-corner hold), and a
    /// hold between nodes shortens the garment by up to half an edge, ~8 %;
    /// beyond that the state is another. (0.35 let through states of clearly
    /// other lengths: 3/20 node holds right instead of 4/20, mean rank of the
    /// truth 8.3 instead of 5.6, on world scenes.)
    pub length_tolerance: Real,
    /// How far inside the convex hull (fraction of the image height) a node
    /// must be to count as concave: 0.02, about two cloth thicknesses of a
    /// fold seen at a metre.
    pub concave_margin: Real,
    /// Radius of the contour-consistency window, fraction of image height.
    pub consistency_radius: Real,
    /// Least intersection-over-union of observed and model silhouettes in
    /// that window: 0.5.
    pub consistency_min_iou: Real,
    /// How many ranked candidates the consistency check may try: 3, as in the
    /// paper (the true state was always within the first three).
    pub consistency_tries: usize,
    /// Parts to hold next, by name: the style's default when `None`; with
    /// none named, the next point is the lowest point.
    pub targets: Option<Vec<String>>,
    /// Softmax temperature of the posterior over the holds, in units of R
    /// summed over the views: it is the decision's confidence, and the
    /// extended procedure's ranking. 0.25, the maximum-likelihood fit (when
    /// the decisions were still by R, at e6ce66c) of the decisions' rightness on
    /// 118 world scenes at the 1.5 cm mesh, the benchmark's holds in both
    /// materials with other seeds (5001 on; the world hangs the garment the
    /// same way whatever the seed, so these are the benchmark's shapes with
    /// other measured sizes and sensor noise, not a held-out set):
    /// log loss 0.536 there, against 0.573 at 0.15 (the fit on 40 node holds
    /// alone, still their best at 1.5 cm), 0.541 at 0.2 and 0.538 at 0.3. A
    /// temperature per material gained little (0.20 stiff, 0.35 soft: 0.499
    /// and 0.560 against 0.506 and 0.565). `tools/fit_confidence.py` refits it,
    /// now on held-out scenes (the garment laid ruffled, with the further
    /// look): there the spring model with two looks would be best at 0.6.
    pub confidence_temperature: Real,
    /// How much the stereo edge depth error ([`crate::edge_depth`]) counts against
    /// a state in the extended procedure's posterior, in units of R per
    /// metre: 10, so a state whose edges lie 2 cm further from the measured
    /// depth needs 0.2 more summed R. Fitted on the 118 tuning scenes (seeds
    /// 5001 on, the benchmark's shapes again) with the cloth prediction model
    /// at four variants, final right stiff and soft:
    /// 39, 32 without the cue; 39, 32 at 3; 41, 32 at 10; 43, 31 at 25;
    /// 39, 30 at 50. The spring model's shapes are too coarse in depth for it
    /// to help (21, 19 without; 21, 18 at 10; 19, 17 at 25), so 10, where it
    /// costs the spring model least. 0 turns the cue off.
    pub edge_depth_weight: Real,
    /// The least best R (over both views of the first look) at which the
    /// observation is taken to be this garment at all; below it the
    /// estimate says "does not match this garment" instead of deciding.
    /// 1.35: on the demo scene and seven more of the default pullover (held
    /// at nodes 1, 4, 10, 13, 17, mid:2-3) and a towel's and trousers'
    /// scene, each estimated with its own garment file, the best R was 1.53
    /// to 1.71; so 1.35 keeps a margin of 0.18 below the lowest right one.
    /// It catches only the grossest mismatches: a towel's file on those
    /// pullover scenes scored 1.14 to 1.63 (1.51 on the demo scene), since
    /// width normalisation stretches any silhouette to the observed one.
    pub min_best_r: Real,
}

impl Default for EstimateParams {
    fn default() -> Self {
        EstimateParams {
            procedure: Procedure::Extended,
            region: RegionParams::default(),
            length_tolerance: 0.15,
            concave_margin: 0.02,
            consistency_radius: 0.06,
            consistency_min_iou: 0.5,
            consistency_tries: 3,
            targets: None,
            confidence_temperature: 0.25,
            edge_depth_weight: 10.0,
            min_best_r: 1.35,
        }
    }
}

/// The parts a style is held by next.
pub fn default_targets(style: Style) -> Vec<String> {
    let names: &[&str] = match style {
        Style::Pullover | Style::Tshirt => &["left_shoulder", "right_shoulder"],
        Style::Trousers => &["waist_left", "waist_right"],
        Style::Towel => &["top_left_corner", "top_right_corner"],
    };
    names.iter().map(|s| s.to_string()).collect()
}
