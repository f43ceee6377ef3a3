//! Step 3, adjustment: a model longer than the observation moves up by the
//! difference (the garment may be held between nodes), then is stretched
//! horizontally to the observed width, separately left and right of the
//! holding point.

use drape_geom::{Point2, Real};

use crate::appearance::{Adjustment, Appearance};

/// Step 3 (ii a, b): move a longer model up by the difference, then match the
/// observed width left and right of the holding column.
///
/// A `truncated` observation (cut by the image's bottom edge) gives no
/// length to translate to.
pub fn adjust_appearance(
    appearance: &Appearance,
    grip: Point2,
    observed_length: Real,
    truncated: bool,
    observed_left: Real,
    observed_right: Real,
) -> Adjustment {
    let (low, left, right) = appearance.extent();
    let model_length = low - grip.y;
    let shift_px = if model_length > observed_length && !truncated {
        observed_length - model_length
    } else {
        0.0
    };
    let ratio = |observed: Real, model: Real| {
        if model > 1.0 {
            (observed.max(0.5) / model).clamp(0.2, 5.0)
        } else {
            1.0
        }
    };
    Adjustment {
        shift_px,
        width_ratio_left: ratio(grip.x - observed_left, grip.x - left),
        width_ratio_right: ratio(observed_right - grip.x, right - grip.x),
    }
}
