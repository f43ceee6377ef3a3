//! Beyond the paper: the depth of the silhouette's edges, from the stereo
//! pair, against each state's.
//!
//! The paper matches each view's silhouette alone, and shapes that look
//! alike in the image (a cuff held by its top or its under corner, a shoulder
//! or a hem corner) stay alike however the two views are combined. Their
//! depths differ by several centimetres, and a calibrated stereo pair
//! measures the depth of the silhouette's edges directly: the leftmost point
//! of a row of the left region and the leftmost point of the right region
//! along that point's epipolar curve are, for a smooth surface, nearly the
//! same point of the cloth (exactly so at a frontier point, where the
//! epipolar plane touches the surface). No texture is needed, only the two
//! regions.
//!
//! For each row of the left region, [`observed_edges`] walks the epipolar
//! curve of its left and right edge through the right region, finds where it
//! enters the region, and keeps that depth (along the left camera's optical
//! axis). [`edge_depth_error`] compares these with the depths of a state's
//! adjusted appearance at its own left and right edges, row by row. Rows
//! and their extremes correspond this way for a side-by-side rig (baseline
//! mostly along the left camera's x axis); the estimate skips the cue for
//! any other.

use drape_camera::StereoRig;
use drape_geom::{Point2, Real};
use drape_imaging::Mask;

use crate::appearance::Appearance;

/// Depth range searched around the holding point's depth, metres: a garment
/// hangs within a metre of where it is held.
const SEARCH_HALF_RANGE_M: Real = 1.0;

/// Step of the walk along an epipolar curve, right-image pixels.
const WALK_STEP_PX: Real = 1.0;
/// Halvings of the step where the walk enters the region: to an eighth of a
/// pixel.
const BISECTIONS: usize = 3;

/// The most a row's end may move to either neighbouring row, pixels, for it
/// to be measured: the boundary there rises at least 27° from the
/// horizontal (tan 27° = 1/2).
const MAX_STEP_PX: usize = 2;

/// A per-row difference counts at most this much, metres, so that a row
/// where the edges are different parts of the cloth (a fold seen from one
/// camera only) does not outweigh the rest.
const ERROR_CAP_M: Real = 0.15;

/// A state that shares fewer edges than this with the observation (its
/// appearance reaches few of the rows measured) counts as `ERROR_CAP_M`
/// off, rather than as well as a mean of a few rows makes it.
const MIN_SHARED_EDGES: usize = 20;

/// The depth of a row's two edges, metres along the left camera's axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowEdges {
    /// At the row's leftmost point.
    pub left_m: Option<Real>,
    /// At the row's rightmost point.
    pub right_m: Option<Real>,
}

/// The observed edge depths, one entry per row of the left image (`None`
/// where the left region has no pixel).
#[derive(Clone, Debug, PartialEq)]
pub struct ObservedEdges {
    /// Row `v` of the left image.
    pub rows: Vec<Option<RowEdges>>,
}

/// The depth of the left region's edges, row by row, from where their
/// epipolar curves enter the right region; `grip_depth_m` (the holding
/// point's depth in the left camera) centres the search.
pub fn observed_edges(rig: &StereoRig, regions: [&Mask; 2], grip_depth_m: Real) -> ObservedEdges {
    let [left, right] = regions;
    let near = (grip_depth_m - SEARCH_HALF_RANGE_M).max(0.05);
    let far = grip_depth_m + SEARCH_HALF_RANGE_M;
    let walk = EpipolarWalk {
        rig,
        right,
        size: (right.width() as Real, right.height() as Real),
        rho_near: 1.0 / near,
        rho_far: 1.0 / far,
        rho_grip: 1.0 / grip_depth_m.max(near),
    };
    let extremes = row_extremes(left);
    // Where the boundary runs nearly along the row (its end moves more than
    // MAX_STEP_PX to a neighbouring row, or there is none), the walk meets
    // it at a grazing angle, so the row's end is not a point either view
    // pins down: no edge there.
    let steep = |v: usize, end: fn(&(usize, usize)) -> usize| {
        let here = extremes[v].as_ref().map(end);
        [v.checked_sub(1), Some(v + 1)].iter().all(|&n| {
            let there = n.and_then(|n| extremes.get(n)?.as_ref()).map(end);
            matches!((here, there), (Some(a), Some(b)) if a.abs_diff(b) <= MAX_STEP_PX)
        })
    };
    let rows = (0..left.height())
        .map(|v| {
            let (first, last) = extremes[v]?;
            let y = v as Real;
            // Pixel edges, not centres, as the walk in the right image finds;
            // none where the region meets the image's side.
            Some(RowEdges {
                left_m: (first > 0 && steep(v, |e| e.0))
                    .then(|| walk.entry(Point2::new(first as Real - 0.5, y), true))
                    .flatten(),
                right_m: (last + 1 < left.width() && steep(v, |e| e.1))
                    .then(|| walk.entry(Point2::new(last as Real + 0.5, y), false))
                    .flatten(),
            })
        })
        .collect();
    ObservedEdges { rows }
}

/// Each row's first and last pixel of `mask`, `None` for an empty row.
fn row_extremes(mask: &Mask) -> Vec<Option<(usize, usize)>> {
    (0..mask.height())
        .map(|v| {
            let first = (0..mask.width()).find(|&u| mask.get(u, v))?;
            let last = (first..mask.width()).rfind(|&u| mask.get(u, v))?;
            Some((first, last))
        })
        .collect()
}

/// A walk along left pixels' epipolar curves into the right region, over
/// inverse depths from `rho_near` to `rho_far`.
struct EpipolarWalk<'a> {
    rig: &'a StereoRig,
    right: &'a Mask,
    /// The right image's width and height, pixels.
    size: (Real, Real),
    rho_near: Real,
    rho_far: Real,
    /// The grip's inverse depth, where the walk's ends are pulled to.
    rho_grip: Real,
}

impl EpipolarWalk<'_> {
    fn inside(&self, p: Point2) -> bool {
        let (w, h) = self.size;
        let (u, v) = (p.x.round(), p.y.round());
        u >= 0.0 && v >= 0.0 && u < w && v < h && self.right.get(u as usize, v as usize)
    }

    /// A region cut by the image's border has no edge of the garment there.
    fn at_border(&self, p: Point2) -> bool {
        let (w, h) = self.size;
        p.x < 1.0 || p.y < 1.0 || p.x > w - 2.0 || p.y > h - 2.0
    }

    /// A point the walk can use: projected, and not far off the image (the
    /// near end of a close grip's range can lie beyond a distorted lens's
    /// fold, or thousands of pixels away).
    fn usable(&self, p: Point2) -> bool {
        let (w, h) = self.size;
        p.x > -w && p.x < 2.0 * w && p.y > -h && p.y < 2.0 * h
    }

    /// Where the curve of `left_px`, walked towards increasing right-image
    /// u (`rightwards`) or decreasing, first enters the right region: the
    /// depth halfway between the last point outside and the first inside, a
    /// step apart and then bisected.
    fn entry(&self, left_px: Point2, rightwards: bool) -> Option<Real> {
        let ray = self.rig.epipolar_ray(&left_px)?;
        let ok = |rho: Real| {
            ray.at_inverse_depth(rho)
                .filter(|s| self.usable(s.right_px))
        };
        // Each end of the range, pulled towards the grip's depth until usable.
        let end = |rho_end: Real| {
            if ok(rho_end).is_some() {
                return Some(rho_end);
            }
            let (mut good, mut bad) = (self.rho_grip, rho_end);
            ok(good)?;
            for _ in 0..30 {
                let mid = 0.5 * (good + bad);
                if ok(mid).is_some() {
                    good = mid
                } else {
                    bad = mid
                }
            }
            Some(good)
        };
        let (rho_near, rho_far) = (end(self.rho_near)?, end(self.rho_far)?);
        let (a, b) = (ok(rho_near)?, ok(rho_far)?);
        let (from, to) = if (a.right_px.x <= b.right_px.x) == rightwards {
            (rho_near, rho_far)
        } else {
            (rho_far, rho_near)
        };
        let steps = ((a.right_px - b.right_px).norm() / WALK_STEP_PX)
            .ceil()
            .max(1.0);
        let step = (to - from) / steps;
        let inside_at = |rho: Real| {
            ray.at_inverse_depth(rho)
                .map(|s| (self.inside(s.right_px), s))
        };
        if inside_at(from)?.0 {
            // Already inside at the end of the range: no edge found in it.
            return None;
        }
        let k = (1..=steps as usize)
            .find(|&k| matches!(inside_at(from + step * k as Real), Some((true, _))))?;
        let (mut out, mut into) = (from + step * (k - 1) as Real, from + step * k as Real);
        if self.at_border(inside_at(into)?.1.right_px) {
            return None;
        }
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (out + into);
            if inside_at(mid)?.0 {
                into = mid;
            } else {
                out = mid;
            }
        }
        Some(2.0 / (out + into))
    }
}

/// The mean absolute difference, metres, between the observed edge depths
/// and those of `appearance` (adjusted, in the left view) at its own edges,
/// over the rows and edges both have, each capped at `ERROR_CAP_M`; the
/// cap if they share fewer than `MIN_SHARED_EDGES`; `None` if nothing was
/// measured.
pub fn edge_depth_error(
    observed: &ObservedEdges,
    appearance: &Appearance,
    triangles: &[[usize; 3]],
) -> Option<Real> {
    let model = appearance.row_edges(triangles, observed.rows.len());
    let (mut sum, mut n) = (0.0, 0usize);
    for (seen, drawn) in observed.rows.iter().zip(&model) {
        let (Some(seen), Some(drawn)) = (seen, drawn) else {
            continue;
        };
        for (a, b) in [(seen.left_m, drawn.left_m), (seen.right_m, drawn.right_m)] {
            if let (Some(a), Some(b)) = (a, b) {
                sum += (a - b).abs().min(ERROR_CAP_M);
                n += 1;
            }
        }
    }
    let measured = observed
        .rows
        .iter()
        .flatten()
        .any(|r| r.left_m.is_some() || r.right_m.is_some());
    if n >= MIN_SHARED_EDGES {
        Some(sum / n as Real)
    } else {
        measured.then_some(ERROR_CAP_M)
    }
}
