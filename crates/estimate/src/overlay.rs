//! Figures of an estimate, like the paper's Fig. 5: per view, the observed
//! region with a candidate's model appearance before and after the
//! adjustment of Section IV ii and the point to hold next; and a contact
//! sheet of the top-ranked candidates with their overlap ratio R.
//!
//! The appearances are not stored in a [`StateEstimate`]; they are
//! recomputed here from what each [`Candidate`] records (its state, whether
//! it is the depth mirror, its [`Adjustment`](crate::Adjustment)) with
//! [`appearance::project_state`] and [`Appearance::adjusted`], so a figure
//! shows exactly what was scored.
//!
//! Colours (RGB):
//! - observed region: tinted blue `(40, 140, 255)` at 45 %;
//! - model appearance before adjustment: yellow outline `(255, 210, 0)`;
//! - model appearance after adjustment: red outline `(255, 40, 40)`;
//! - the next point to hold: a green cross `(0, 230, 0)`;
//! - the holding point (the first gripper): a white cross.
//!
//! On the contact sheet each tile is labelled `STATE R=r` (`M` after the
//! state for a depth mirror, `X` before R for a dropped candidate) and
//! framed green for the candidate chosen in that view, red for a dropped
//! one, grey otherwise. Outlines are the boundaries of the rasterised
//! silhouettes, so they show the garment's outer contour, not its mesh.

use drape_camera::{Camera, StereoRig};
use drape_garment::GarmentModel;
use drape_geom::{Point2, Pose, Real};
use drape_imaging::{Mask, Raster};
use drape_predict::{Mirror, PredictionSet};
use image::{Rgb, RgbImage};

use crate::appearance::{self, Appearance};
use crate::region::{self, RegionParams};
use crate::{Candidate, Decision, Estimator, NextPoint, Observation, StateEstimate, ViewEstimate};

/// Observed region tint.
pub const REGION_COLOUR: Rgb<u8> = Rgb([40, 140, 255]);
/// Model outline before adjustment.
pub const BEFORE_COLOUR: Rgb<u8> = Rgb([255, 210, 0]);
/// Model outline after adjustment.
pub const AFTER_COLOUR: Rgb<u8> = Rgb([255, 40, 40]);
/// The next point.
pub const NEXT_POINT_COLOUR: Rgb<u8> = Rgb([0, 230, 0]);
/// The holding point.
pub const GRIP_COLOUR: Rgb<u8> = Rgb([255, 255, 255]);

const REGION_ALPHA: f32 = 0.45;

/// What places a candidate in one view: the camera, the prediction set, the
/// garment model and the first gripper's pose.
#[derive(Clone, Copy, Debug)]
pub struct ViewContext<'a> {
    /// The view's camera.
    pub camera: &'a Camera,
    /// The prediction set the estimate ran on.
    pub set: &'a PredictionSet,
    /// The garment model (for its triangles).
    pub model: &'a GarmentModel,
    /// The first gripper's pose in the world.
    pub world_from_grip: &'a Pose,
}

impl ViewContext<'_> {
    /// A candidate's appearance before and after its adjustment, about the
    /// holding column `grip_u`; `None` if a node is behind the camera or the
    /// candidate's index is not in the set.
    pub fn appearances(
        &self,
        candidate: &Candidate,
        grip_u: Real,
    ) -> Option<(Appearance, Appearance)> {
        let state = self.set.states.get(candidate.index)?;
        let before =
            appearance::project_state(self.camera, state, self.world_from_grip, candidate.mirror)?;
        let after = before.adjusted(&candidate.adjustment, grip_u);
        Some((before, after))
    }

    /// The silhouette of an appearance of state `index` in a `width ×
    /// height` image.
    pub fn silhouette(
        &self,
        index: usize,
        appearance: &Appearance,
        width: usize,
        height: usize,
    ) -> Mask {
        let triangles = self
            .set
            .states
            .get(index)
            .map_or_else(Vec::new, |s| s.drawn_triangles(&self.model.triangles));
        let mut raster = Raster::new(width, height);
        appearance.rasterize(&triangles, &mut raster, width, height);
        raster.mask
    }

    /// State `index` of the set (or its depth mirror) painted in one flat
    /// `garment` colour on a `background`, at the camera's image size: a
    /// synthetic observation with a known answer, for tests and benchmarks.
    /// `None` if the index is not in the set or a node is behind the camera.
    pub fn paint_state(
        &self,
        index: usize,
        mirror: Mirror,
        garment: Rgb<u8>,
        background: Rgb<u8>,
    ) -> Option<RgbImage> {
        let state = self.set.states.get(index)?;
        let appearance =
            appearance::project_state(self.camera, state, self.world_from_grip, mirror)?;
        let (w, h) = self.camera.image_size();
        let mask = self.silhouette(index, &appearance, w as usize, h as usize);
        Some(RgbImage::from_fn(w, h, |u, v| {
            if mask.get(u as usize, v as usize) {
                garment
            } else {
                background
            }
        }))
    }
}

/// A synthetic observation with a known answer, for tests and benchmarks:
/// state `index` of `set` (or its depth mirror) held at `world_from_grip`,
/// painted by [`ViewContext::paint_state`] in both cameras of `rig`, with no
/// masks. `None` if the index is not in the set or a node is behind a
/// camera.
pub fn synthetic_observation(
    rig: &StereoRig,
    set: &PredictionSet,
    model: &GarmentModel,
    world_from_grip: Pose,
    index: usize,
    mirror: Mirror,
    garment: Rgb<u8>,
    background: Rgb<u8>,
) -> Option<Observation> {
    let paint = |camera: &Camera| {
        let context = ViewContext {
            camera,
            set,
            model,
            world_from_grip: &world_from_grip,
        };
        context.paint_state(index, mirror, garment, background)
    };
    // Each view is painted at its camera's size, so the look is never
    // refused.
    Observation::new(
        [paint(rig.left())?, paint(rig.right())?],
        rig.clone(),
        world_from_grip,
    )
    .ok()
}

/// Step 1 again, as the estimate ran it: the component of the user's mask
/// under the grip (the whole mask if the grip's sample misses it), or the
/// colour region; `None` when there is none (or the view does not see the
/// grip).
pub fn observed_mask(
    image: &RgbImage,
    user_mask: Option<&Mask>,
    grip_px: Option<Point2>,
    params: &RegionParams,
) -> Option<Mask> {
    region::view_region(image, user_mask, grip_px?, params).ok()
}

/// The candidate to draw in view `view` and its next point: the decided
/// state (its depth mirror as decided) if the view ranked it, else the
/// view's own choice, else its best-ranked candidate.
pub fn overlay_candidate<'v>(view: &'v ViewEstimate, decision: &Decision) -> Option<&'v Candidate> {
    let decided = decision.chosen.as_ref().and_then(|chosen| {
        let same = |c: &&Candidate| c.index == chosen.index;
        view.candidates
            .iter()
            .filter(same)
            .find(|c| c.mirror == chosen.mirror)
            .or_else(|| view.candidates.iter().find(same))
    });
    decided
        .or_else(|| view.chosen.and_then(|k| view.candidates.get(k)))
        .or_else(|| view.candidates.iter().find(|c| c.dropped.is_none()))
        .or_else(|| view.candidates.first())
}

/// The Fig. 5 overlay of one view: `image` with the observed region
/// tinted, `candidate`'s appearance before (yellow) and after (red)
/// adjustment, the holding point and `next_point`.
pub fn view_overlay(
    image: &RgbImage,
    observed: Option<&Mask>,
    view: &ViewEstimate,
    candidate: Option<&Candidate>,
    next_point: Option<&NextPoint>,
    context: &ViewContext,
) -> RgbImage {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let thickness = line_thickness(h);
    let mut out = image.clone();
    if let Some(mask) = observed {
        tint(&mut out, mask, REGION_COLOUR, REGION_ALPHA);
    }
    if let Some(candidate) = candidate
        && let Some(grip_u) = view.grip_px.map(|p| p.x)
        && let Some((before, after)) = context.appearances(candidate, grip_u)
    {
        let before_mask = context.silhouette(candidate.index, &before, w, h);
        outline(&mut out, &before_mask, BEFORE_COLOUR, thickness);
        let after_mask = context.silhouette(candidate.index, &after, w, h);
        outline(&mut out, &after_mask, AFTER_COLOUR, thickness);
    }
    let arm = (h as Real * 0.02).max(4.0);
    if let Some(grip) = view.grip_px {
        cross(&mut out, grip, arm * 0.6, thickness, GRIP_COLOUR);
    }
    if let Some(point) = next_point {
        cross(&mut out, point.pixel, arm, thickness + 1, NEXT_POINT_COLOUR);
    }
    out
}

/// Height of a contact-sheet tile, pixels (without its label strip).
pub const TILE_HEIGHT: u32 = 240;

/// The contact sheet of one view: its first `count` ranked candidates side
/// by side, each the observed region (tinted) with the candidate's adjusted
/// silhouette outlined, labelled with its state and R. Every tile shows the
/// same crop (the observed region and the holding point, with a margin), so
/// tiles compare directly. `None` when the view has no candidates.
pub fn contact_sheet(
    image: &RgbImage,
    observed: Option<&Mask>,
    view: &ViewEstimate,
    count: usize,
    context: &ViewContext,
) -> Option<RgbImage> {
    let shown: Vec<(usize, &Candidate)> = view.candidates.iter().enumerate().take(count).collect();
    if shown.is_empty() {
        return None;
    }
    let (w, h) = (image.width() as usize, image.height() as usize);
    let thickness = line_thickness(h);
    let window = crop_box(observed, view.grip_px.as_slice(), SHEET_MARGIN, w, h);
    let (u0, v0, u1, v1) = window;
    let crop_w = (u1 - u0 + 1) as u32;
    let crop_h = (v1 - v0 + 1) as u32;
    let tile_h = TILE_HEIGHT;
    let tile_w = ((crop_w as Real * tile_h as Real / crop_h as Real).round() as u32).max(1);
    let label_h = 7 * LABEL_SCALE + 4;
    let border = 3u32;
    let cell_w = tile_w + 2 * border;
    let cell_h = tile_h + label_h + 2 * border;
    let mut sheet = RgbImage::from_pixel(cell_w * shown.len() as u32, cell_h, Rgb([0, 0, 0]));
    let mut base = image.clone();
    if let Some(mask) = observed {
        tint(&mut base, mask, REGION_COLOUR, REGION_ALPHA);
    }
    for (slot, (k, candidate)) in shown.into_iter().enumerate() {
        let mut full = base.clone();
        if let Some(grip_u) = view.grip_px.map(|p| p.x)
            && let Some((_, after)) = context.appearances(candidate, grip_u)
        {
            outline(
                &mut full,
                &context.silhouette(candidate.index, &after, w, h),
                AFTER_COLOUR,
                thickness,
            );
        }
        let tile = image::imageops::resize(
            &crop(&full, window),
            tile_w,
            tile_h,
            image::imageops::FilterType::Triangle,
        );
        let frame = if view.chosen == Some(k) {
            Rgb([0, 200, 0])
        } else if candidate.dropped.is_some() {
            Rgb([220, 0, 0])
        } else {
            Rgb([110, 110, 110])
        };
        let x0 = slot as u32 * cell_w;
        fill_rect(&mut sheet, x0, 0, cell_w, cell_h, frame);
        fill_rect(
            &mut sheet,
            x0 + border,
            border,
            tile_w,
            label_h,
            Rgb([0, 0, 0]),
        );
        image::imageops::replace(
            &mut sheet,
            &tile,
            i64::from(x0 + border),
            i64::from(border + label_h),
        );
        text(
            &mut sheet,
            x0 + border + 2,
            border + 2,
            &tile_label(candidate),
            Rgb([255, 255, 255]),
        );
    }
    Some(sheet)
}

/// `13 R=1.84`, `1-2M R=1.70`, `7 XR=0.90`.
fn tile_label(candidate: &Candidate) -> String {
    let held = candidate.held.to_string();
    let state = held.split_once(':').map_or(held.as_str(), |(_, rest)| rest);
    let mirror = if candidate.mirror.is_mirrored() {
        "M"
    } else {
        ""
    };
    format!(
        "{state}{mirror} {}R={:.2}",
        if candidate.dropped.is_some() { "X" } else { "" },
        candidate.r
    )
}

/// The margin of a contact sheet's tiles, a fraction of the crop's longer
/// side each way.
const SHEET_MARGIN: Real = 0.15;

/// The window to crop a figure of a `w × h` image to: the bounding box of
/// `shown`'s set pixels and of `points`, grown by `margin` times its longer
/// side each way (the side counted at least 10 pixels, so that a speck
/// still gets some margin) and clamped to the image, as `(u0, v0, u1, v1)`,
/// both corners included. The whole image when `shown` is `None` or has no
/// pixel set: then nothing says where the garment is, and showing all of
/// it hides nothing. `points` only widen a box that `shown` gives (the
/// holding point alone is no garment).
pub fn crop_box(
    shown: Option<&Mask>,
    points: &[Point2],
    margin: Real,
    w: usize,
    h: usize,
) -> (usize, usize, usize, usize) {
    let whole = (0, 0, w.saturating_sub(1), h.saturating_sub(1));
    let Some((a, b, c, d)) = shown.and_then(region::bounding_box) else {
        return whole;
    };
    let (mut u0, mut v0, mut u1, mut v1) = (a as Real, b as Real, c as Real, d as Real);
    for p in points.iter().filter(|p| p.iter().all(|x| x.is_finite())) {
        let (pu, pv) = (p.x, p.y);
        u0 = u0.min(pu);
        u1 = u1.max(pu);
        v0 = v0.min(pv);
        v1 = v1.max(pv);
    }
    let margin = margin * (u1 - u0).max(v1 - v0).max(10.0);
    let clamp = |x: Real, n: usize| x.round().clamp(0.0, n.saturating_sub(1) as Real) as usize;
    (
        clamp(u0 - margin, w),
        clamp(v0 - margin, h),
        clamp(u1 + margin, w),
        clamp(v1 + margin, h),
    )
}

/// `image` cropped to `window` ([`crop_box`]'s corners, both included),
/// the window cut back to the image where it reaches past it.
pub fn crop(image: &RgbImage, window: (usize, usize, usize, usize)) -> RgbImage {
    let (u0, v0, u1, v1) = window;
    let width = (u1.saturating_sub(u0) + 1) as u32;
    let height = (v1.saturating_sub(v0) + 1) as u32;
    image::imageops::crop_imm(image, u0 as u32, v0 as u32, width, height).to_image()
}

/// One pixel per 480 rows of image.
fn line_thickness(height: usize) -> u32 {
    (height as u32 / 480).max(1)
}

fn tint(image: &mut RgbImage, mask: &Mask, colour: Rgb<u8>, alpha: f32) {
    for (u, v, pixel) in image.enumerate_pixels_mut() {
        if mask.get(u as usize, v as usize) {
            for (c, t) in pixel.0.iter_mut().zip(colour.0) {
                *c = (f32::from(*c) * (1.0 - alpha) + f32::from(t) * alpha).round() as u8;
            }
        }
    }
}

/// Paints a `size × size` square with its top-left corner at `(u, v)`,
/// clipped to the image.
fn dot(image: &mut RgbImage, u: i64, v: i64, size: u32, colour: Rgb<u8>) {
    for dv in 0..i64::from(size) {
        for du in 0..i64::from(size) {
            let (x, y) = (u + du, v + dv);
            if x >= 0 && y >= 0 && x < i64::from(image.width()) && y < i64::from(image.height()) {
                image.put_pixel(x as u32, y as u32, colour);
            }
        }
    }
}

fn outline(image: &mut RgbImage, mask: &Mask, colour: Rgb<u8>, thickness: u32) {
    let half = i64::from(thickness / 2);
    for (u, v) in region::boundary_pixels(mask) {
        dot(image, u as i64 - half, v as i64 - half, thickness, colour);
    }
}

/// An upright cross of half-length `arm` pixels centred at `pixel`.
fn cross(image: &mut RgbImage, pixel: Point2, arm: Real, thickness: u32, colour: Rgb<u8>) {
    if !pixel.iter().all(|x| x.is_finite()) {
        return;
    }
    let (cu, cv) = (pixel.x.round() as i64, pixel.y.round() as i64);
    let arm = arm.round() as i64;
    let half = i64::from(thickness / 2);
    for d in -arm..=arm {
        dot(image, cu + d - half, cv - half, thickness, colour);
        dot(image, cu - half, cv + d - half, thickness, colour);
    }
}

fn fill_rect(image: &mut RgbImage, x: u32, y: u32, w: u32, h: u32, colour: Rgb<u8>) {
    for v in y..(y + h).min(image.height()) {
        for u in x..(x + w).min(image.width()) {
            image.put_pixel(u, v, colour);
        }
    }
}

/// Label glyphs are 3 × 5 cells of this many pixels.
const LABEL_SCALE: u32 = 2;

/// A 3 × 5 bitmap font for labels: digits and `. - = R M X` (rows top to
/// bottom, bit 2 the left column). Other characters draw as blanks.
fn glyph(c: char) -> [u8; 5] {
    match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '.' => [0, 0, 0, 0, 2],
        '-' => [0, 0, 7, 0, 0],
        '=' => [0, 7, 0, 7, 0],
        'R' => [6, 5, 6, 5, 5],
        'M' => [5, 7, 7, 5, 5],
        'X' => [5, 5, 2, 5, 5],
        _ => [0; 5],
    }
}

fn text(image: &mut RgbImage, x: u32, y: u32, s: &str, colour: Rgb<u8>) {
    for (k, c) in s.chars().enumerate() {
        let x0 = x + k as u32 * 4 * LABEL_SCALE;
        for (row, bits) in glyph(c).iter().enumerate() {
            for col in 0..3u32 {
                if bits & (4 >> col) != 0 {
                    fill_rect(
                        image,
                        x0 + col * LABEL_SCALE,
                        y + row as u32 * LABEL_SCALE,
                        LABEL_SCALE,
                        LABEL_SCALE,
                        colour,
                    );
                }
            }
        }
    }
}

/// Every figure of an estimate of `looks` by `estimator`, as `(file name,
/// image)`: per view the Fig. 5 overlay (`overlay_left.png`, ...) and the
/// contact sheet of the first `candidates` candidates (`candidates_left.png`,
/// ...), and the same for each further look (`look2_overlay_left.png`, ...),
/// whose overlays show no next point: the decision's is the first look's.
pub fn figures(
    looks: &[Observation],
    estimator: &Estimator,
    result: &StateEstimate,
    candidates: usize,
) -> Vec<(String, RgbImage)> {
    let views = std::iter::once(&result.views).chain(&result.further_looks);
    looks
        .iter()
        .zip(views)
        .enumerate()
        .flat_map(|(k, (look, views))| {
            let prefix = match k {
                0 => String::new(),
                _ => format!("look{}_", k + 1),
            };
            let sources = Sources {
                set: estimator.set(),
                model: estimator.model(),
                region: &estimator.params().region,
            };
            look_figures(look, views, &prefix, &sources, result, candidates)
        })
        .collect()
}

/// The Fig. 5 overlay of the left view of `result`'s first look
/// `observation` (the figure [`figures`] writes as `overlay_left.png`), from
/// the prediction set and model the estimate ran on and its region
/// parameters: for a caller that keeps the estimate but not its estimator.
pub fn first_look_overlay_left(
    observation: &Observation,
    result: &StateEstimate,
    set: &PredictionSet,
    model: &GarmentModel,
    region: &RegionParams,
) -> Option<RgbImage> {
    let sources = Sources { set, model, region };
    let figures = look_figures(observation, &result.views, "", &sources, result, 0);
    (figures.into_iter())
        .find(|(name, _)| name == "overlay_left.png")
        .map(|(_, image)| image)
}

/// What the figures are drawn from besides the estimate itself.
struct Sources<'a> {
    set: &'a PredictionSet,
    model: &'a GarmentModel,
    region: &'a RegionParams,
}

/// The figures of one look's two `views`, their file names after `prefix`;
/// the decision's next points are drawn on the first look's only (no
/// prefix).
fn look_figures(
    observation: &Observation,
    views: &[ViewEstimate; 2],
    prefix: &str,
    sources: &Sources,
    result: &StateEstimate,
    candidates: usize,
) -> Vec<(String, RgbImage)> {
    let cameras = [observation.rig().left(), observation.rig().right()];
    let mut out = Vec::new();
    for (k, view_name) in ["left", "right"].into_iter().enumerate() {
        let view = &views[k];
        let context = ViewContext {
            camera: cameras[k],
            set: sources.set,
            model: sources.model,
            world_from_grip: observation.world_from_grip(),
        };
        let image = &observation.images()[k];
        let observed = observed_mask(
            image,
            observation.masks()[k].as_ref(),
            view.grip_px,
            sources.region,
        );
        let candidate = overlay_candidate(view, &result.decision);
        let decided = match prefix {
            "" => (result.decision.chosen.as_ref())
                .and_then(|c| c.next.as_ref())
                .and_then(|next| next.in_view(k)),
            _ => None,
        };
        let next = candidate.and_then(|c| c.next_point.clone()).or(decided);
        out.push((
            format!("{prefix}overlay_{view_name}.png"),
            view_overlay(
                image,
                observed.as_ref(),
                view,
                candidate,
                next.as_ref(),
                &context,
            ),
        ));
        if candidates == 0 {
            continue;
        }
        if let Some(sheet) = contact_sheet(image, observed.as_ref(), view, candidates, &context) {
            out.push((format!("{prefix}candidates_{view_name}.png"), sheet));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tint_blends_only_masked_pixels() {
        let mut image = RgbImage::from_pixel(4, 3, Rgb([100, 100, 100]));
        let mask = Mask::from_fn(4, 3, |u, _| u < 2);
        tint(&mut image, &mask, Rgb([200, 0, 100]), 0.5);
        assert_eq!(image.get_pixel(0, 0).0, [150, 50, 100]);
        assert_eq!(image.get_pixel(3, 2).0, [100, 100, 100]);
    }

    #[test]
    fn outline_draws_the_boundary_not_the_inside() {
        let mut image = RgbImage::new(9, 9);
        let mask = Mask::from_fn(9, 9, |u, v| (2..7).contains(&u) && (2..7).contains(&v));
        outline(&mut image, &mask, Rgb([255, 0, 0]), 1);
        assert_eq!(image.get_pixel(2, 4).0, [255, 0, 0]);
        assert_eq!(image.get_pixel(4, 2).0, [255, 0, 0]);
        assert_eq!(image.get_pixel(4, 4).0, [0, 0, 0]);
        assert_eq!(image.get_pixel(0, 0).0, [0, 0, 0]);
    }

    #[test]
    fn crosses_clip_at_the_border() {
        let mut image = RgbImage::new(5, 5);
        cross(&mut image, Point2::new(0.0, 0.0), 3.0, 1, Rgb([0, 255, 0]));
        assert_eq!(image.get_pixel(0, 2).0, [0, 255, 0]);
        assert_eq!(image.get_pixel(2, 0).0, [0, 255, 0]);
        assert_eq!(image.get_pixel(2, 2).0, [0, 0, 0]);
        cross(
            &mut image,
            Point2::new(Real::NAN, 1.0),
            3.0,
            1,
            Rgb([0, 0, 255]),
        );
    }

    #[test]
    fn a_crop_is_the_shown_box_and_a_margin_clamped_to_the_image() {
        // A 40 × 20 block at columns 30..70, rows 50..70 of a 200 × 100
        // image: the margin is a tenth of its longer side, 3.9 pixels.
        let block = Mask::from_fn(200, 100, |u, v| {
            (30..70).contains(&u) && (50..70).contains(&v)
        });
        assert_eq!(crop_box(Some(&block), &[], 0.1, 200, 100), (26, 46, 73, 73));
        // A point outside the block widens the box, and so the margin.
        assert_eq!(
            crop_box(Some(&block), &[Point2::new(29.0, 10.0)], 0.1, 200, 100),
            (23, 4, 75, 75)
        );
        // Near the border the margin is cut back to the image.
        let corner = Mask::from_fn(200, 100, |u, v| u >= 150 && v < 30);
        assert_eq!(
            crop_box(Some(&corner), &[], 0.2, 200, 100),
            (140, 0, 199, 39)
        );
        // A speck gets a margin of its 10-pixel floor.
        let speck = Mask::from_fn(200, 100, |u, v| (u, v) == (100, 50));
        assert_eq!(
            crop_box(Some(&speck), &[], 0.1, 200, 100),
            (99, 49, 101, 51)
        );
        let image = RgbImage::from_fn(200, 100, |u, v| Rgb([u as u8, v as u8, 0]));
        let cropped = crop(&image, (26, 46, 73, 73));
        assert_eq!(cropped.dimensions(), (48, 28));
        assert_eq!(cropped.get_pixel(0, 0).0, [26, 46, 0]);
        assert_eq!(cropped.get_pixel(47, 27).0, [73, 73, 0]);
    }

    #[test]
    fn nothing_shown_crops_to_the_whole_image() {
        let empty = Mask::new(200, 100);
        assert_eq!(
            crop_box(Some(&empty), &[Point2::new(5.0, 5.0)], 0.1, 200, 100),
            (0, 0, 199, 99)
        );
        assert_eq!(crop_box(None, &[], 0.1, 200, 100), (0, 0, 199, 99));
        // Not even an image: a window of nothing, no panic.
        assert_eq!(crop_box(None, &[], 0.1, 0, 0), (0, 0, 0, 0));
        assert_eq!(
            crop(&RgbImage::new(0, 0), (0, 0, 0, 0)).dimensions(),
            (0, 0)
        );
        // A non-finite point is ignored, not a NaN window.
        let speck = Mask::from_fn(200, 100, |u, v| (u, v) == (100, 50));
        assert_eq!(
            crop_box(Some(&speck), &[Point2::new(Real::NAN, 0.0)], 0.1, 200, 100),
            (99, 49, 101, 51)
        );
    }

    #[test]
    fn labels_name_state_mirror_drop_and_r() {
        let mut c = Candidate {
            r: 1.8412,
            ..Candidate::unscored(0, "mid:1-2".parse().unwrap(), Mirror::DepthMirror)
        };
        assert_eq!(tile_label(&c), "1-2M R=1.84");
        c.mirror = Mirror::AsSimulated;
        c.dropped = Some(crate::Dropped::BehindCamera);
        c.held = "node:13".parse().unwrap();
        assert_eq!(tile_label(&c), "13 XR=1.84");
        // Every character of a label has a glyph.
        assert!(
            tile_label(&c)
                .chars()
                .all(|ch| ch == ' ' || glyph(ch) != [0; 5])
        );
    }
}
