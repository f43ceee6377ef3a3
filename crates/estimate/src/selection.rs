//! Step 2, selection by simple attributes: a state whose appearance hangs
//! clearly longer or shorter below the grip than the observed region is
//! something else.

use drape_camera::Camera;
use drape_geom::{Point2, Point3, Real};
use drape_imaging::Mask;

use crate::appearance::Appearance;
use crate::region::{self, NoRegion};

/// Step 2 (i): the model's length below the grip over the observed one, and
/// whether it is within tolerance.
///
/// When the region reaches the image's bottom edge (`truncated`), the
/// observed length is only a lower bound, and only a shorter model is dropped.
pub fn select_by_length(
    appearance: &Appearance,
    grip: Point2,
    observed_length: Real,
    tolerance: Real,
    truncated: bool,
) -> (Real, bool) {
    let (low, _, _) = appearance.extent();
    let ratio = (low - grip.y).max(1.0) / observed_length;
    let short_enough = truncated || ratio <= 1.0 + tolerance;
    (ratio, short_enough && ratio >= 1.0 / (1.0 + tolerance))
}

/// Beyond the paper: how long each view sees the garment below the grip,
/// in pixels, as the *other* view of the look saw it (its observed length
/// scaled by the two cameras' pixels per metre at the grip's depth). A part
/// seen edge-on can be thinner than a pixel in one view and plain in the
/// other, so a view's own region can be shorter than the garment hangs, and
/// by more than step 2's tolerance (a sleeve's edge-on tip, 15 % of the
/// length, on a world scene). With it, whether that view's region was cut
/// by its image's bottom edge (then its length is only a lower bound). The
/// scaling takes both images' columns to be upright, as steps 2 and 3 do.
pub(crate) fn seen_lengths(
    cameras: &[&Camera; 2],
    grip_point: &Point3,
    grip_px: [Option<Point2>; 2],
    regions: &[Result<Mask, NoRegion>; 2],
) -> [Option<(Real, bool)>; 2] {
    let scale = |camera: &Camera| {
        let depth = (camera.camera_from_world() * grip_point).z;
        camera.intrinsics().fy / depth
    };
    let length = |k: usize| {
        let (grip, region) = (grip_px[k]?, regions[k].as_ref().ok()?);
        let (_, _, _, low) = region::bounding_box(region)?;
        let truncated = low + 1 >= region.height();
        Some((
            (low as Real - grip.y).max(1.0) / scale(cameras[k]),
            truncated,
        ))
    };
    [0, 1].map(|k| {
        let (metres, truncated) = length(1 - k)?;
        Some((metres * scale(cameras[k]), truncated))
    })
}
