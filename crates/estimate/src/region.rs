//! Step 1: the observed region, the largest region of uniform colour under
//! the holding position, found bottom-up.
//!
//! The garment's colour is sampled just below where the gripper holds it
//! (the gripper itself covers the held point). A pixel belongs to the cloth
//! when its chromaticity (`r, g` of `rgb / (r + g + b)`) is within
//! [`RegionParams::chromaticity_tolerance`] of the sample's and its brightness
//! within a factor [`RegionParams::brightness_range`]: chromaticity is what
//! Lambert shading leaves unchanged, brightness is what it changes. The
//! region is the 4-connected component of such pixels that contains the
//! sample, with one-pixel holes (sensor noise) closed.

use drape_geom::Point2;
use drape_imaging::Mask;
use image::RgbImage;

/// Parameters of the observed region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegionParams {
    /// How far below the holding point the colour is sampled, as a fraction
    /// of the image height: 3 % clears a gripper drawn at the grip.
    pub sample_offset: f64,
    /// Largest chromaticity distance to the sample. 0.06: sensor noise of a
    /// few grey levels moves chromaticity by under 0.02 on mid-tones.
    pub chromaticity_tolerance: f64,
    /// Brightness may be this many times darker or brighter than the
    /// sample: 3 covers Lambert shading from grazing to head-on light.
    pub brightness_range: f64,
    /// A region smaller than this (pixels) is not a garment.
    pub min_pixels: usize,
}

impl Default for RegionParams {
    fn default() -> Self {
        RegionParams {
            sample_offset: 0.03,
            chromaticity_tolerance: 0.06,
            brightness_range: 3.0,
            min_pixels: 200,
        }
    }
}

/// Why no region was found.
#[derive(Clone, Debug, PartialEq)]
pub enum NoRegion {
    /// The holding point is outside the image.
    GripOutside,
    /// The region under the grip is too small to be the garment.
    TooSmall(usize),
}

impl std::fmt::Display for NoRegion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NoRegion::GripOutside => f.write_str("the holding point is outside the image"),
            NoRegion::TooSmall(n) => write!(f, "the region under the grip has only {n} pixels"),
        }
    }
}

fn chromaticity(p: &image::Rgb<u8>) -> (f64, f64, f64) {
    let [r, g, b] = p.0.map(f64::from);
    let sum = r + g + b + 1.0;
    (r / sum, g / sum, sum)
}

/// The observed garment region below the holding point `grip_px`.
pub fn observed_region(
    image: &RgbImage,
    grip_px: Point2,
    params: &RegionParams,
) -> Result<Mask, NoRegion> {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let seed_u = grip_px.x.round();
    let seed_v = (grip_px.y + params.sample_offset * h as f64).round();
    if !(seed_u >= 0.0 && seed_v >= 0.0 && (seed_u as usize) < w && (seed_v as usize) < h) {
        return Err(NoRegion::GripOutside);
    }
    let (su, sv) = (seed_u as usize, seed_v as usize);
    // The sample: the median chromaticity and brightness of a 7 x 7 window.
    let mut window: Vec<(f64, f64, f64)> = Vec::new();
    for v in sv.saturating_sub(3)..(sv + 4).min(h) {
        for u in su.saturating_sub(3)..(su + 4).min(w) {
            window.push(chromaticity(image.get_pixel(u as u32, v as u32)));
        }
    }
    let median = |key: fn(&(f64, f64, f64)) -> f64| {
        let mut values: Vec<f64> = window.iter().map(key).collect();
        values.sort_by(f64::total_cmp);
        values[values.len() / 2]
    };
    let (r0, g0, s0) = (median(|c| c.0), median(|c| c.1), median(|c| c.2));
    let tolerance_sq = params.chromaticity_tolerance.powi(2);
    let like = Mask::from_fn(w, h, |u, v| {
        let (r, g, s) = chromaticity(image.get_pixel(u as u32, v as u32));
        (r - r0).powi(2) + (g - g0).powi(2) <= tolerance_sq
            && s <= s0 * params.brightness_range
            && s * params.brightness_range >= s0
    });
    let like = close_pinholes(&like);
    let region = component_containing(&like, su, sv);
    let count = region.count();
    if count < params.min_pixels {
        return Err(NoRegion::TooSmall(count));
    }
    Ok(region)
}

/// Sets pixels whose four neighbours are all set.
fn close_pinholes(mask: &Mask) -> Mask {
    let (w, h) = (mask.width(), mask.height());
    Mask::from_fn(w, h, |u, v| {
        mask.get(u, v)
            || (u > 0
                && v > 0
                && u + 1 < w
                && v + 1 < h
                && mask.get(u - 1, v)
                && mask.get(u + 1, v)
                && mask.get(u, v - 1)
                && mask.get(u, v + 1))
    })
}

/// The 4-connected component of `mask` containing `(u, v)`.
pub fn component_containing(mask: &Mask, u: usize, v: usize) -> Mask {
    let (w, h) = (mask.width(), mask.height());
    let mut out = Mask::new(w, h);
    if !mask.get(u, v) {
        return out;
    }
    let mut stack = vec![(u, v)];
    out.set(u, v, true);
    while let Some((u, v)) = stack.pop() {
        let neighbours = [
            (u.wrapping_sub(1), v),
            (u + 1, v),
            (u, v.wrapping_sub(1)),
            (u, v + 1),
        ];
        for (nu, nv) in neighbours {
            if nu < w && nv < h && mask.get(nu, nv) && !out.get(nu, nv) {
                out.set(nu, nv, true);
                stack.push((nu, nv));
            }
        }
    }
    out
}

/// Bounding box `(u_min, v_min, u_max, v_max)` of a mask's set pixels.
pub fn bounding_box(mask: &Mask) -> Option<(usize, usize, usize, usize)> {
    let mut bbox: Option<(usize, usize, usize, usize)> = None;
    for v in 0..mask.height() {
        for u in 0..mask.width() {
            if mask.get(u, v) {
                bbox = Some(match bbox {
                    None => (u, v, u, v),
                    Some((a, b, c, d)) => (a.min(u), b.min(v), c.max(u), d.max(v)),
                });
            }
        }
    }
    bbox
}

/// The set pixels with an unset (or outside) 4-neighbour: the contour.
pub fn boundary_pixels(mask: &Mask) -> Vec<(usize, usize)> {
    let (w, h) = (mask.width(), mask.height());
    let mut out = Vec::new();
    for v in 0..h {
        for u in 0..w {
            if mask.get(u, v)
                && (u == 0
                    || v == 0
                    || u + 1 == w
                    || v + 1 == h
                    || !mask.get(u - 1, v)
                    || !mask.get(u + 1, v)
                    || !mask.get(u, v - 1)
                    || !mask.get(u, v + 1))
            {
                out.push((u, v));
            }
        }
    }
    out
}
