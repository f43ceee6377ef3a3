//! Checks that the estimate's inputs make sense together, beyond their
//! syntax: the prediction set is of this garment, a further look is not the
//! first again, left and right are not swapped, and the observation fits
//! some state of the garment at all.

use drape_garment::GarmentModel;
use drape_geom::{Point2, Real};
use drape_predict::PredictionSet;
use image::RgbImage;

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
    let grip_in_camera = |o: &Observation| o.rig().left().camera_from_world() * o.world_from_grip();
    let (pa, pb) = (grip_in_camera(a), grip_in_camera(b));
    let moved = (pa.translation.vector - pb.translation.vector).norm();
    let turned = pa.rotation.angle_to(&pb.rotation);
    moved < SAME_VIEW_M && turned < SAME_VIEW_RAD
}

/// The least disparity of the grip, pixels, at which a swap can be told:
/// below it, the two readings differ by less than the garment's own depth
/// spread.
const SWAP_MIN_DISPARITY_PX: Real = 8.0;

/// The fractions of the grip's disparity tried as the images' shift, from
/// as swapped (−1.5) to as given (1.5). A garment hanging about the grip
/// shifts by about 1; swapped, by about −1; a far background by about 0.
const SWAP_SCAN: Real = 1.5;

/// Shifts tried per disparity: eighths.
const SWAP_STEPS_PER_DISPARITY: Real = 8.0;

/// The shift, in fractions of the grip's disparity, beyond which the
/// images are taken as swapped: halfway from still (0) to swapped (−1), so
/// that a textured background at infinity (0) never trips it.
const SWAP_THRESHOLD: Real = -0.5;

/// Refuses left and right images that are one image (the same file given
/// twice, say: with no disparity at all the garment would pass for one at
/// infinity), or swapped. The garment hangs about
/// the grip, so the right image is about the left one shifted as the
/// grip's projection is (its disparity, `grip_px[1] − grip_px[0]`).
/// Swapped, it is shifted the other way. The shift is found by the least
/// mean grey difference along that direction.
pub fn check_not_swapped(
    images: &[RgbImage; 2],
    grip_px: [Option<Point2>; 2],
) -> Result<(), EstimateError> {
    if images[0] == images[1] {
        return Err(EstimateError::SameImage);
    }
    let [Some(gl), Some(gr)] = grip_px else {
        return Ok(());
    };
    let disparity = gr - gl;
    let length = disparity.norm();
    if length < SWAP_MIN_DISPARITY_PX {
        return Ok(());
    }
    // Eighths of the disparity are fine enough to tell a shift along it
    // from one against it, and a pixel-by-pixel scan cost 20 ms a pair.
    let steps = (SWAP_SCAN * SWAP_STEPS_PER_DISPARITY).round() as i64;
    let best = (-steps..=steps)
        .map(|i| i as Real / SWAP_STEPS_PER_DISPARITY)
        .map(|t| (t, shifted_difference(images, disparity * t)))
        .filter_map(|(t, d)| Some((t, d?)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match best {
        Some((t, _)) if t < SWAP_THRESHOLD => Err(EstimateError::SwappedViews {
            observed_px: disparity.x * t,
            expected_px: disparity.x,
        }),
        _ => Ok(()),
    }
}

/// The mean absolute grey difference between the left image and the right
/// one shifted by `shift` pixels, over every second pixel both cover.
fn shifted_difference(images: &[RgbImage; 2], shift: drape_geom::Vector2) -> Option<Real> {
    let [left, right] = images;
    let grey = |p: &image::Rgb<u8>| p.0.iter().map(|&c| c as i32).sum::<i32>();
    let (du, dv) = (shift.x.round() as i64, shift.y.round() as i64);
    let (w, h) = (left.width() as i64, left.height() as i64);
    let (rw, rh) = (right.width() as i64, right.height() as i64);
    let (mut sum, mut n) = (0i64, 0i64);
    for v in (0..h).step_by(2) {
        for u in (0..w).step_by(2) {
            let (ru, rv) = (u + du, v + dv);
            if (0..rw).contains(&ru) && (0..rh).contains(&rv) {
                let a = grey(left.get_pixel(u as u32, v as u32));
                let b = grey(right.get_pixel(ru as u32, rv as u32));
                sum += (a - b).abs() as i64;
                n += 1;
            }
        }
    }
    (n > 0).then(|| sum as Real / n as Real)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 20-pixel square at column `u0` on black.
    fn blob(u0: u32) -> RgbImage {
        RgbImage::from_fn(200, 100, |u, v| {
            let on = (u0..u0 + 20).contains(&u) && v < 50;
            image::Rgb(if on { [200, 50, 50] } else { [0, 0, 0] })
        })
    }

    #[test]
    fn images_shifted_against_the_grips_disparity_are_swapped() {
        let grip = [Some(Point2::new(100.0, 0.0)), Some(Point2::new(60.0, 0.0))];
        let (left, right) = (blob(90), blob(50));
        assert!(check_not_swapped(&[left.clone(), right.clone()], grip).is_ok());
        let e = check_not_swapped(&[right.clone(), left.clone()], grip).unwrap_err();
        assert!(e.to_string().contains("swapped"), "{e}");
        // A disparity too small to tell passes either way.
        let near = [Some(Point2::new(100.0, 0.0)), Some(Point2::new(96.0, 0.0))];
        assert!(check_not_swapped(&[right.clone(), left], near).is_ok());
        // One image given as both views is refused at any disparity.
        let e = check_not_swapped(&[right.clone(), right], near).unwrap_err();
        assert_eq!(e, EstimateError::SameImage);
    }
}
