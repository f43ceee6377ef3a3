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
    /// Where below the holding point the colour is sampled, as a fraction of
    /// the image height: from 3 % (clear of a gripper drawn at the grip) to
    /// three times that.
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

/// The colour statistics of a set of pixels: median chromaticity and
/// brightness.
fn median_colour(samples: &[(f64, f64, f64)]) -> (f64, f64, f64) {
    let median = |key: fn(&(f64, f64, f64)) -> f64| {
        let mut values: Vec<f64> = samples.iter().map(key).collect();
        values.sort_by(f64::total_cmp);
        values[values.len() / 2]
    };
    (median(|c| c.0), median(|c| c.1), median(|c| c.2))
}

fn similar(a: (f64, f64, f64), b: (f64, f64, f64), params: &RegionParams) -> bool {
    (a.0 - b.0).powi(2) + (a.1 - b.1).powi(2) <= params.chromaticity_tolerance.powi(2)
        && a.2 <= b.2 * params.brightness_range
        && a.2 * params.brightness_range >= b.2
}

/// The observed garment region below the holding point `grip_px`.
///
/// The background's colour is the median of the image border. The garment's
/// is the median of the pixels unlike the background in a window below the
/// grip ([`RegionParams::sample_offset`] to three times that below it, and
/// as wide as it is tall), which skips the gripper drawn at the grip itself.
pub fn observed_region(
    image: &RgbImage,
    grip_px: Point2,
    params: &RegionParams,
) -> Result<Mask, NoRegion> {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let (gu, gv) = (grip_px.x.round(), grip_px.y.round());
    if !(gu >= 0.0
        && gv >= -(params.sample_offset * h as f64)
        && (gu as usize) < w
        && gv < h as f64)
        || w < 3
        || h < 3
    {
        return Err(NoRegion::GripOutside);
    }
    let colour = |u: usize, v: usize| chromaticity(image.get_pixel(u as u32, v as u32));
    let border: Vec<_> = (0..w)
        .flat_map(|u| [(u, 0), (u, h - 1)])
        .chain((0..h).flat_map(|v| [(0, v), (w - 1, v)]))
        .map(|(u, v)| colour(u, v))
        .collect();
    let background = median_colour(&border);
    let reach = params.sample_offset * h as f64;
    let rows = ((gv + reach).max(0.0) as usize)..((gv + 3.0 * reach).max(0.0) as usize).min(h);
    let columns = ((gu - reach).max(0.0) as usize)..((gu + reach) as usize + 1).min(w);
    let window: Vec<(usize, usize, (f64, f64, f64))> = rows
        .flat_map(|v| columns.clone().map(move |u| (u, v)))
        .map(|(u, v)| (u, v, colour(u, v)))
        .filter(|&(_, _, c)| !similar(c, background, params))
        .collect();
    if window.is_empty() {
        return Err(NoRegion::TooSmall(0));
    }
    let samples: Vec<_> = window.iter().map(|w| w.2).collect();
    let cloth = median_colour(&samples);
    let raw = image.as_raw();
    let mut pixels = ClothPixels::new(w, h, |i| {
        let p = &raw[3 * i..3 * i + 3];
        similar(chromaticity(&image::Rgb([p[0], p[1], p[2]])), cloth, params)
    });
    // The largest component among those touching the window, as pixel
    // indices.
    let mut seen = vec![false; w * h];
    let mut best: Vec<usize> = Vec::new();
    for &(u, v, _) in &window {
        let start = v * w + u;
        if !seen[start] && pixels.closed(start) {
            let component = flood(&mut pixels, start, &mut seen);
            if component.len() > best.len() {
                best = component;
            }
        }
    }
    let mut region = Mask::new(w, h);
    for i in best {
        if pixels.closed(i) {
            region.set(i % w, i / w, true);
        }
    }
    let count = region.count();
    if count < params.min_pixels {
        return Err(NoRegion::TooSmall(count));
    }
    Ok(region)
}

/// Step 1 for one view: the user's mask if given (its component under the
/// grip, or all of it when the grip's sample point misses it), otherwise
/// [`observed_region`].
pub fn view_region(
    image: &RgbImage,
    user_mask: Option<&Mask>,
    grip_px: Point2,
    params: &RegionParams,
) -> Result<Mask, NoRegion> {
    let Some(mask) = user_mask else {
        return observed_region(image, grip_px, params);
    };
    let (w, h) = (mask.width() as f64, mask.height() as f64);
    let u = grip_px.x.round().clamp(0.0, w - 1.0) as usize;
    let v = (grip_px.y + params.sample_offset * h)
        .round()
        .clamp(0.0, h - 1.0) as usize;
    let seeded = component_containing(mask, u, v);
    let region = if seeded.count() > 0 {
        seeded
    } else {
        mask.clone()
    };
    match region.count() {
        0 => Err(NoRegion::TooSmall(0)),
        _ => Ok(region),
    }
}

/// The 4-connected component of the bridged cloth pixels containing pixel
/// index `start`, as indices; marks them in `seen`.
fn flood<F: FnMut(usize) -> bool>(
    pixels: &mut ClothPixels<F>,
    start: usize,
    seen: &mut [bool],
) -> Vec<usize> {
    let (w, h) = (pixels.width, pixels.height);
    let mut out = Vec::new();
    let mut stack = vec![start];
    seen[start] = true;
    while let Some(i) = stack.pop() {
        out.push(i);
        let (u, v) = (i % w, i / w);
        let mut visit = |j: usize| {
            if !seen[j] && pixels.bridged(j) {
                seen[j] = true;
                stack.push(j);
            }
        };
        if u > 0 {
            visit(i - 1);
        }
        if u + 1 < w {
            visit(i + 1);
        }
        if v > 0 {
            visit(i - w);
        }
        if v + 1 < h {
            visit(i + w);
        }
    }
    out
}

/// The widest gap, pixels, across which cloth pixels count as one region.
const BRIDGE_PX: usize = 2;

/// The cloth pixels of an image, each worked out only when the flood
/// reaches it (a garment covers a small part of the image), and then kept:
/// `like`, the colour test, given; `closed`, with one-pixel holes (all four
/// neighbours cloth) closed; `bridged`, within [`BRIDGE_PX`] of a closed
/// pixel along both the row and the column (a `(2r + 1)²` square), which
/// connects across the hairline gaps that parts seen edge-on can leave.
struct ClothPixels<F> {
    width: usize,
    height: usize,
    like: F,
    /// Per pixel and mask: 0 not yet known, 1 unset, 2 set.
    known_like: Vec<u8>,
    known_closed: Vec<u8>,
    known_bridged: Vec<u8>,
}

impl<F: FnMut(usize) -> bool> ClothPixels<F> {
    fn new(width: usize, height: usize, like: F) -> Self {
        ClothPixels {
            width,
            height,
            like,
            known_like: vec![0; width * height],
            known_closed: vec![0; width * height],
            known_bridged: vec![0; width * height],
        }
    }

    fn like(&mut self, i: usize) -> bool {
        if self.known_like[i] == 0 {
            self.known_like[i] = 1 + u8::from((self.like)(i));
        }
        self.known_like[i] == 2
    }

    fn closed(&mut self, i: usize) -> bool {
        if self.known_closed[i] == 0 {
            let (w, h) = (self.width, self.height);
            let (u, v) = (i % w, i / w);
            let set = self.like(i)
                || (u > 0
                    && v > 0
                    && u + 1 < w
                    && v + 1 < h
                    && self.like(i - 1)
                    && self.like(i + 1)
                    && self.like(i - w)
                    && self.like(i + w));
            self.known_closed[i] = 1 + u8::from(set);
        }
        self.known_closed[i] == 2
    }

    fn bridged(&mut self, i: usize) -> bool {
        if self.known_bridged[i] == 0 {
            let (w, h) = (self.width, self.height);
            let (u, v) = (i % w, i / w);
            let rows = v.saturating_sub(BRIDGE_PX)..=(v + BRIDGE_PX).min(h - 1);
            let columns = u.saturating_sub(BRIDGE_PX)..=(u + BRIDGE_PX).min(w - 1);
            // The pixel itself first: inside the cloth that settles it.
            let set = self.closed(i)
                || rows
                    .into_iter()
                    .any(|y| columns.clone().any(|x| self.closed(y * w + x)));
            self.known_bridged[i] = 1 + u8::from(set);
        }
        self.known_bridged[i] == 2
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn mask_of(w: usize, h: usize, bits: &[bool]) -> Mask {
        Mask::from_fn(w, h, |u, v| bits[(v * w + u) % bits.len()])
    }

    proptest! {
        #[test]
        fn a_pinhole_is_closed_and_nothing_else_changes(
            w in 1usize..12, h in 1usize..12,
            bits in proptest::collection::vec(proptest::bool::weighted(0.8), 1..144),
        ) {
            let mask = mask_of(w, h, &bits);
            let mut pixels = ClothPixels::new(w, h, |i| mask.get(i % w, i / w));
            for v in 0..h {
                for u in 0..w {
                    let surrounded = u > 0 && v > 0 && u + 1 < w && v + 1 < h
                        && mask.get(u - 1, v) && mask.get(u + 1, v)
                        && mask.get(u, v - 1) && mask.get(u, v + 1);
                    prop_assert_eq!(pixels.closed(v * w + u), mask.get(u, v) || surrounded);
                }
            }
        }

        #[test]
        fn bridging_sets_exactly_the_pixels_within_the_square_of_a_closed_one(
            w in 1usize..12, h in 1usize..12,
            bits in proptest::collection::vec(proptest::bool::weighted(0.15), 1..144),
        ) {
            let mask = mask_of(w, h, &bits);
            let mut pixels = ClothPixels::new(w, h, |i| mask.get(i % w, i / w));
            // Asked in a scattered order, as the flood asks: the answers
            // may not depend on what was asked before.
            let order = (0..w * h).map(|k| (k * 7919) % (w * h));
            let r = BRIDGE_PX;
            for i in order {
                let (u, v) = (i % w, i / w);
                let near = (v.saturating_sub(r)..=(v + r).min(h - 1)).any(|y| {
                    (u.saturating_sub(r)..=(u + r).min(w - 1)).any(|x| {
                        let mut alone = ClothPixels::new(w, h, |j| mask.get(j % w, j / w));
                        alone.closed(y * w + x)
                    })
                });
                prop_assert_eq!(pixels.bridged(i), near, "({}, {})", u, v);
            }
        }
    }
}
