//! Checks that the estimate's inputs make sense together, beyond their
//! syntax: the prediction set is of this garment, a further look is not the
//! first again, left and right are not swapped, and the observation fits
//! some state of the garment at all.

use drape_garment::GarmentModel;
use drape_geom::{Point2, Real};
use drape_imaging::Mask;
use drape_predict::PredictionSet;

use crate::{EstimateError, Observation};

/// A size of the garment may differ from the prediction set's by this
/// fraction before the set counts as another garment's: a tape measure's
/// reading is within 3 % (the benchmark's), a garment of another size is
/// 10 % or more off (an adult M to L).
pub const SIZE_TOLERANCE: Real = 0.08;

/// Refuses a prediction set made for sizes other than the garment's.
pub fn check_set_matches(set: &PredictionSet, model: &GarmentModel) -> Result<(), EstimateError> {
    for (name, size) in model.sizes.iter() {
        let of_set = set
            .garment
            .sizes
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v);
        let Some(of_set) = of_set else { continue };
        if (of_set - size).abs() > SIZE_TOLERANCE * size {
            return Err(EstimateError::SizeMismatch {
                size: name.to_string(),
                set: of_set,
                garment: size,
            });
        }
    }
    Ok(())
}

/// A warning when some of the set's states did not converge (the estimate
/// still ranks them, but their shapes are not the garment's).
pub fn unconverged_warning(set: &PredictionSet) -> Option<String> {
    let unconverged: Vec<String> = set
        .states
        .iter()
        .filter(|s| !s.diagnostics.converged)
        .map(|s| s.held.to_string())
        .collect();
    match unconverged.len() {
        0 => None,
        n => Some(format!(
            "{n} of {} predicted states did not converge ({}); their shapes may be wrong",
            set.states.len(),
            unconverged.join(", ")
        )),
    }
}

/// Two looks whose left cameras see the grip from within this distance
/// and angle see the same thing: their evidence is one look's, counted
/// twice. A further look turns the gripper (by tens of degrees) or moves
/// the rig.
const SAME_VIEW_M: Real = 0.001;
const SAME_VIEW_RAD: Real = 0.5 * std::f64::consts::PI / 180.0;

/// Refuses a further look taken from where an earlier one was (the same
/// folder given twice, or a second capture without turning): it would
/// count the same evidence twice and double the confidence.
pub fn check_distinct_looks(looks: &[Observation]) -> Result<(), EstimateError> {
    for (k, look) in looks.iter().enumerate().skip(1) {
        if let Some(j) = looks[..k]
            .iter()
            .position(|earlier| same_view(earlier, look))
        {
            return Err(EstimateError::RepeatedLook {
                look: k + 1,
                of: j + 1,
            });
        }
    }
    Ok(())
}

/// Whether the left cameras of `a` and `b` see the grip from the same
/// place: the grip in the camera frame the same within 1 mm and 0.5°.
fn same_view(a: &Observation, b: &Observation) -> bool {
    let grip_in_camera = |o: &Observation| o.rig.left().camera_from_world() * o.world_from_grip;
    let (pa, pb) = (grip_in_camera(a), grip_in_camera(b));
    let moved = (pa.translation.vector - pb.translation.vector).norm();
    let turned = pa.rotation.angle_to(&pb.rotation);
    moved < SAME_VIEW_M && turned < SAME_VIEW_RAD
}

/// How much smaller the swapped reading's disagreement must be than the
/// given one's to call the images swapped: half, so that a garment hanging
/// a little in front of or behind the grip (its disparity 20 % off the
/// grip's at 1.5 m) never trips it.
const SWAP_MARGIN: Real = 0.5;

/// The least disparity of the grip, pixels, at which a swap can be told:
/// below it, the two readings differ by less than the garment's own depth
/// spread.
const SWAP_MIN_DISPARITY_PX: Real = 8.0;

/// Refuses left and right images that are swapped. The garment hangs about
/// the grip, so between the two images its region moves about as the grip's
/// projection does (the grip's disparity). Swapped, it moves the other way.
pub fn check_not_swapped(
    grip_px: [Option<Point2>; 2],
    regions: [Option<&Mask>; 2],
) -> Result<(), EstimateError> {
    let ([Some(gl), Some(gr)], [Some(ml), Some(mr)]) = (grip_px, regions) else {
        return Ok(());
    };
    let (Some(cl), Some(cr)) = (centroid(ml), centroid(mr)) else {
        return Ok(());
    };
    let expected = gr - gl;
    if expected.norm() < SWAP_MIN_DISPARITY_PX {
        return Ok(());
    }
    let observed = cr - cl;
    let as_given = (observed - expected).norm();
    let as_swapped = (observed + expected).norm();
    if as_swapped < SWAP_MARGIN * as_given {
        return Err(EstimateError::SwappedViews {
            observed_px: observed.x,
            expected_px: expected.x,
        });
    }
    Ok(())
}

/// The mean pixel of a mask's set pixels.
fn centroid(mask: &Mask) -> Option<Point2> {
    let (mut sum_u, mut sum_v, mut n) = (0.0, 0.0, 0usize);
    for (i, _) in mask.as_slice().iter().enumerate().filter(|(_, b)| **b) {
        sum_u += (i % mask.width()) as Real;
        sum_v += (i / mask.width()) as Real;
        n += 1;
    }
    (n > 0).then(|| Point2::new(sum_u / n as Real, sum_v / n as Real))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blob(u0: usize) -> Mask {
        Mask::from_fn(200, 100, |u, v| (u0..u0 + 20).contains(&u) && v < 50)
    }

    #[test]
    fn a_region_moving_against_the_grips_disparity_is_swapped() {
        let grip = [Some(Point2::new(100.0, 0.0)), Some(Point2::new(60.0, 0.0))];
        let (left, right) = (blob(90), blob(50));
        assert!(check_not_swapped(grip, [Some(&left), Some(&right)]).is_ok());
        let e = check_not_swapped(grip, [Some(&right), Some(&left)]).unwrap_err();
        assert!(e.to_string().contains("swapped"), "{e}");
        // A disparity too small to tell passes either way.
        let near = [Some(Point2::new(100.0, 0.0)), Some(Point2::new(96.0, 0.0))];
        assert!(check_not_swapped(near, [Some(&right), Some(&left)]).is_ok());
    }
}
