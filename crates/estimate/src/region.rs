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
    let like: Vec<bool> = image
        .as_raw()
        .chunks_exact(3)
        .map(|p| similar(chromaticity(&image::Rgb([p[0], p[1], p[2]])), cloth, params))
        .collect();
    let like = close_pinholes(&Mask::from_vec(w, h, like).expect("one flag per pixel"));
    // Parts of the cloth seen edge-on can leave hairline gaps; connect
    // across gaps of up to `BRIDGE_PX` pixels, then keep only cloth pixels.
    let bridged = dilate(&like, BRIDGE_PX);
    // The largest component (of the bridged mask) among those touching the
    // window, as pixel indices.
    let mut seen = vec![false; w * h];
    let mut best: Vec<usize> = Vec::new();
    for &(u, v, _) in &window {
        let start = v * w + u;
        if like.get(u, v) && !seen[start] {
            let component = flood(&bridged, start, &mut seen);
            if component.len() > best.len() {
                best = component;
            }
        }
    }
    let mut region = Mask::new(w, h);
    let cloth_pixels = like.as_slice();
    for &i in best.iter().filter(|&&i| cloth_pixels[i]) {
        region.set(i % w, i / w, true);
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

/// The 4-connected component of `mask` containing pixel index `start`, as
/// indices; marks them in `seen`.
fn flood(mask: &Mask, start: usize, seen: &mut [bool]) -> Vec<usize> {
    let (w, h) = (mask.width(), mask.height());
    let data = mask.as_slice();
    let mut out = Vec::new();
    let mut stack = vec![start];
    seen[start] = true;
    while let Some(i) = stack.pop() {
        out.push(i);
        let (u, v) = (i % w, i / w);
        let mut visit = |j: usize| {
            if data[j] && !seen[j] {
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

/// Dilation by a `(2r + 1)²` square: a pixel is set when a set pixel lies
/// within `r` of it along its row, and then along its column, found by
/// scanning each way with the distance to the last set pixel.
fn dilate(mask: &Mask, r: usize) -> Mask {
    let (w, h) = (mask.width(), mask.height());
    let mut rows = vec![false; w * h];
    for (line, out) in mask
        .as_slice()
        .chunks_exact(w)
        .zip(rows.chunks_exact_mut(w))
    {
        let mut since = usize::MAX;
        for (x, &set) in out.iter_mut().zip(line) {
            since = if set { 0 } else { since.saturating_add(1) };
            *x = since <= r;
        }
        since = usize::MAX;
        for (x, &set) in out.iter_mut().zip(line).rev() {
            since = if set { 0 } else { since.saturating_add(1) };
            *x |= since <= r;
        }
    }
    // Columns, a row at a time (cache-friendly): per column the distance
    // to the last set pixel above, then below.
    let mut both = vec![false; w * h];
    let mut since = vec![usize::MAX; w];
    for v in 0..h {
        let range = v * w..(v + 1) * w;
        for ((x, &set), s) in both[range.clone()]
            .iter_mut()
            .zip(&rows[range])
            .zip(&mut since)
        {
            *s = if set { 0 } else { s.saturating_add(1) };
            *x = *s <= r;
        }
    }
    since.fill(usize::MAX);
    for v in (0..h).rev() {
        let range = v * w..(v + 1) * w;
        for ((x, &set), s) in both[range.clone()]
            .iter_mut()
            .zip(&rows[range])
            .zip(&mut since)
        {
            *s = if set { 0 } else { s.saturating_add(1) };
            *x |= *s <= r;
        }
    }
    Mask::from_vec(w, h, both).expect("one flag per pixel")
}

/// Sets pixels whose four neighbours are all set.
fn close_pinholes(mask: &Mask) -> Mask {
    let (w, h) = (mask.width(), mask.height());
    let data = mask.as_slice();
    let mut out = data.to_vec();
    for v in 1..h.saturating_sub(1) {
        for i in v * w + 1..(v + 1) * w - 1 {
            out[i] |= data[i - 1] && data[i + 1] && data[i - w] && data[i + w];
        }
    }
    Mask::from_vec(w, h, out).expect("one flag per pixel")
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
        fn dilation_sets_exactly_the_pixels_within_the_square_of_a_set_one(
            w in 1usize..12, h in 1usize..12, r in 0usize..4,
            bits in proptest::collection::vec(proptest::bool::weighted(0.15), 1..144),
        ) {
            let mask = mask_of(w, h, &bits);
            let dilated = dilate(&mask, r);
            for v in 0..h {
                for u in 0..w {
                    let near = (v.saturating_sub(r)..=(v + r).min(h - 1)).any(|y| {
                        (u.saturating_sub(r)..=(u + r).min(w - 1)).any(|x| mask.get(x, y))
                    });
                    prop_assert_eq!(dilated.get(u, v), near, "({}, {})", u, v);
                }
            }
        }

        #[test]
        fn a_pinhole_is_closed_and_nothing_else_changes(
            w in 1usize..12, h in 1usize..12,
            bits in proptest::collection::vec(proptest::bool::weighted(0.8), 1..144),
        ) {
            let mask = mask_of(w, h, &bits);
            let closed = close_pinholes(&mask);
            for v in 0..h {
                for u in 0..w {
                    let surrounded = u > 0 && v > 0 && u + 1 < w && v + 1 < h
                        && mask.get(u - 1, v) && mask.get(u + 1, v)
                        && mask.get(u, v - 1) && mask.get(u, v + 1);
                    prop_assert_eq!(closed.get(u, v), mask.get(u, v) || surrounded);
                }
            }
        }
    }
}
