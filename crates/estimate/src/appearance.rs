//! Step 2: the model appearance: a predicted state placed at the first
//! gripper's pose and projected through a camera, with the image-space
//! adjustments of Section IV ii (vertical shift, left and right width
//! ratios about the holding point) and what makes a node hard to grasp.

use drape_camera::Camera;
use drape_geom::{Point2, Pose, Real};
use drape_imaging::{Mask, Raster, rasterize_into};
use drape_predict::{Mirror, PredictedState};

use crate::edge_depth::RowEdges;

/// A state's projection into one camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Appearance {
    /// Node pixels (node k at index k − 1), then the pixels of the state's
    /// surface vertices when it has a surface
    /// ([`PredictedState::place_drawn`]).
    pub nodes_px: Vec<Point2>,
    /// Their depths along the optical axis, metres.
    pub depth_m: Vec<Real>,
}

/// Projects `state` (or its depth mirror) held at `world_from_grip`;
/// `None` when a point is behind the camera.
pub fn project_state(
    camera: &Camera,
    state: &PredictedState,
    world_from_grip: &Pose,
    mirror: Mirror,
) -> Option<Appearance> {
    let camera_from_world = camera.camera_from_world();
    let mut nodes_px = Vec::with_capacity(state.nodes.len());
    let mut depth_m = Vec::with_capacity(state.nodes.len());
    for p in state.place_drawn(world_from_grip, mirror) {
        let p_in_camera = camera_from_world * p;
        nodes_px.push(camera.project_from_camera_frame(&p_in_camera)?);
        depth_m.push(p_in_camera.z);
    }
    Some(Appearance { nodes_px, depth_m })
}

/// Counts the pixels an appearance covers, and how many of them a mask also
/// covers, a word of 64 pixels at a time: each triangle's span on a row sets
/// its bits in the row's bit set, so a pixel covered by several triangles
/// (cloth over cloth) is counted once, and the counts are the bits set, and
/// set in the mask's [`PackedMask`] too. The bit sets are kept between
/// appearances and cleared as they are counted.
#[derive(Clone, Debug)]
pub struct CoverageCounter {
    width: usize,
    height: usize,
    words_per_row: usize,
    bits: Vec<u64>,
    /// Per row, the first and last word with a bit set (`(usize::MAX, 0)`
    /// for none).
    extent: Vec<(usize, usize)>,
    /// The rows with a bit set.
    touched: Vec<usize>,
}

/// A mask as bits, 64 pixels to a word, rows padded to whole words.
#[derive(Clone, Debug)]
pub struct PackedMask {
    bits: Vec<u64>,
    total: usize,
}

impl PackedMask {
    /// The bits of `mask`.
    pub fn new(mask: &Mask) -> PackedMask {
        let (w, h) = (mask.width(), mask.height());
        let words_per_row = w.div_ceil(64);
        let mut bits = vec![0u64; words_per_row * h];
        let mut total = 0;
        for v in 0..h {
            for u in 0..w {
                if mask.get(u, v) {
                    bits[v * words_per_row + u / 64] |= 1 << (u % 64);
                    total += 1;
                }
            }
        }
        PackedMask { bits, total }
    }

    /// The mask's pixel count.
    pub fn total(&self) -> usize {
        self.total
    }
}

/// Calls `span(v, first, last)` for each row `v` of each triangle of
/// `appearance` with the columns, inclusive, whose pixel centres lie in it
/// (edges included), clipped to the `width × height` image.
fn row_spans(
    appearance: &Appearance,
    triangles: &[[usize; 3]],
    width: usize,
    height: usize,
    mut span: impl FnMut(usize, usize, usize),
) {
    for &[a, b, c] in triangles {
        let [p, q, r] = [a, b, c].map(|i| appearance.nodes_px[i]);
        let area = (q - p).perp(&(r - p));
        if area == 0.0 || !area.is_finite() {
            continue;
        }
        // Scanline: the corners top to bottom; each row's span runs from
        // the long edge (top to bottom) to the short edge beside it.
        let mut corners = [p, q, r];
        corners.sort_by(|s, t| s.y.total_cmp(&t.y));
        let [top, middle, bottom] = corners;
        let v0 = top.y.ceil().max(0.0);
        let v1 = bottom.y.floor().min(height as Real - 1.0);
        if v0 > v1 {
            continue;
        }
        // Columns per row along each edge (a non-zero area makes the long
        // edge span rows; a short edge's is used only on rows it spans).
        let long = (bottom.x - top.x) / (bottom.y - top.y);
        let upper = (middle.x - top.x) / (middle.y - top.y);
        let lower = (bottom.x - middle.x) / (bottom.y - middle.y);
        for v in v0 as usize..=v1 as usize {
            let y = v as Real;
            let x_long = top.x + (y - top.y) * long;
            let x_short = if y < middle.y {
                top.x + (y - top.y) * upper
            } else if middle.y < bottom.y {
                middle.x + (y - middle.y) * lower
            } else {
                // The flat bottom edge's row: it runs to the middle corner.
                middle.x
            };
            let u0 = x_long.min(x_short).ceil().max(0.0);
            let u1 = x_long.max(x_short).floor().min(width as Real - 1.0);
            if u0 <= u1 {
                span(v, u0 as usize, u1 as usize);
            }
        }
    }
}

impl CoverageCounter {
    /// A counter for `width × height` images.
    pub fn new(width: usize, height: usize) -> CoverageCounter {
        let words_per_row = width.div_ceil(64);
        CoverageCounter {
            width,
            height,
            words_per_row,
            bits: vec![0; words_per_row * height],
            extent: vec![(usize::MAX, 0); height],
            touched: Vec::new(),
        }
    }

    /// The image size it counts in: width, height.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// `(covered pixels, covered pixels also in `observed`)`, for a mask of
    /// this counter's size.
    pub fn area_and_overlap(
        &mut self,
        appearance: &Appearance,
        triangles: &[[usize; 3]],
        observed: &PackedMask,
    ) -> (usize, usize) {
        debug_assert_eq!(
            observed.bits.len(),
            self.bits.len(),
            "a mask of another size"
        );
        let words_per_row = self.words_per_row;
        let (bits, extent, touched) = (&mut self.bits, &mut self.extent, &mut self.touched);
        row_spans(appearance, triangles, self.width, self.height, |v, a, b| {
            let (first, last) = (a / 64, b / 64);
            let row = &mut extent[v];
            if row.0 == usize::MAX {
                touched.push(v);
            }
            *row = (row.0.min(first), row.1.max(last));
            for word in first..=last {
                let lo = if word == first { a % 64 } else { 0 };
                let hi = if word == last { b % 64 } else { 63 };
                // Bits lo..=hi.
                bits[v * words_per_row + word] |= (u64::MAX >> (63 - hi)) & (u64::MAX << lo);
            }
        });
        let (mut area, mut overlap) = (0, 0);
        for &v in touched.iter() {
            let (first, last) = std::mem::replace(&mut extent[v], (usize::MAX, 0));
            for i in v * words_per_row + first..=v * words_per_row + last {
                area += bits[i].count_ones() as usize;
                overlap += (bits[i] & observed.bits[i]).count_ones() as usize;
                bits[i] = 0;
            }
        }
        touched.clear();
        (area, overlap)
    }

    /// The covered pixels as a mask.
    pub fn mask(&mut self, appearance: &Appearance, triangles: &[[usize; 3]]) -> Mask {
        let mut mask = Mask::new(self.width, self.height);
        row_spans(appearance, triangles, self.width, self.height, |v, a, b| {
            for u in a..=b {
                mask.set(u, v, true);
            }
        });
        mask
    }
}

/// The adjustment of Section IV ii: `v → v + shift`, and `u → u_g + (u −
/// u_g)·ratio` with the left or right ratio by the side of the holding
/// point's column `u_g`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Adjustment {
    /// Vertical shift, pixels (negative: up).
    pub shift_px: Real,
    /// Width ratio left of the holding point.
    pub width_ratio_left: Real,
    /// Width ratio right of the holding point.
    pub width_ratio_right: Real,
}

impl Adjustment {
    /// No change.
    pub const NONE: Adjustment = Adjustment {
        shift_px: 0.0,
        width_ratio_left: 1.0,
        width_ratio_right: 1.0,
    };

    /// Applies the adjustment to a pixel, about the holding column `grip_u`.
    pub fn apply(&self, p: Point2, grip_u: Real) -> Point2 {
        let ratio = if p.x < grip_u {
            self.width_ratio_left
        } else {
            self.width_ratio_right
        };
        Point2::new(grip_u + (p.x - grip_u) * ratio, p.y + self.shift_px)
    }
}

impl Appearance {
    /// Lowest row and leftmost/rightmost column reached by the nodes.
    pub fn extent(&self) -> (Real, Real, Real) {
        self.nodes_px.iter().fold(
            (Real::MIN, Real::MAX, Real::MIN),
            |(low, left, right), p| (low.max(p.y), left.min(p.x), right.max(p.x)),
        )
    }

    /// The adjusted appearance.
    pub fn adjusted(&self, adjustment: &Adjustment, grip_u: Real) -> Appearance {
        Appearance {
            nodes_px: self
                .nodes_px
                .iter()
                .map(|&p| adjustment.apply(p, grip_u))
                .collect(),
            depth_m: self.depth_m.clone(),
        }
    }

    /// Rasterises the triangles into `raster` (reset first).
    pub fn rasterize(
        &self,
        triangles: &[[usize; 3]],
        raster: &mut Raster,
        width: usize,
        height: usize,
    ) {
        raster.reset(width, height);
        rasterize_into(raster, &self.nodes_px, &self.depth_m, triangles);
    }

    /// Per image row (`height` of them), the depth at the appearance's
    /// leftmost and rightmost point on the row, where its triangles cross
    /// the row (inverse depth linear along a triangle's edge, as the
    /// rasteriser has it; of two layers ending at the same point, the
    /// nearer); `None` for rows it does not reach.
    pub fn row_edges(&self, triangles: &[[usize; 3]], height: usize) -> Vec<Option<RowEdges>> {
        // (leftmost u, its depth, rightmost u, its depth) per row.
        let mut rows: Vec<Option<(Real, Real, Real, Real)>> = vec![None; height];
        for &[a, b, c] in triangles {
            let corners = [a, b, c].map(|i| (self.nodes_px[i], self.depth_m[i]));
            let [(p, _), (q, _), (r, _)] = corners;
            let area = (q - p).perp(&(r - p));
            // A sliver covers no pixel, as in the overlap ratio's count.
            if area == 0.0 || !area.is_finite() {
                continue;
            }
            let (lo, hi) = corners
                .iter()
                .fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), (p, _)| {
                    (lo.min(p.y), hi.max(p.y))
                });
            if !(lo.is_finite() && hi.is_finite()) {
                continue;
            }
            let v0 = lo.ceil().max(0.0);
            let v1 = hi.floor().min(height as Real - 1.0);
            if v0 > v1 {
                continue;
            }
            for v in v0 as usize..=v1 as usize {
                let y = v as Real;
                for k in 0..3 {
                    let ((p, zp), (q, zq)) = (corners[k], corners[(k + 1) % 3]);
                    if !((p.y <= y && y <= q.y) || (q.y <= y && y <= p.y)) {
                        continue;
                    }
                    let t = if q.y == p.y {
                        0.0
                    } else {
                        (y - p.y) / (q.y - p.y)
                    };
                    let x = p.x + t * (q.x - p.x);
                    let z = 1.0 / (1.0 / zp + t * (1.0 / zq - 1.0 / zp));
                    let row = rows[v].get_or_insert((x, z, x, z));
                    if x < row.0 || (x == row.0 && z < row.1) {
                        (row.0, row.1) = (x, z);
                    }
                    if x > row.2 || (x == row.2 && z < row.3) {
                        (row.2, row.3) = (x, z);
                    }
                }
            }
        }
        rows.into_iter()
            .map(|row| {
                row.map(|(_, left, _, right)| RowEdges {
                    left_m: Some(left),
                    right_m: Some(right),
                })
            })
            .collect()
    }

    /// Whether node `i` is overlapped: inside a triangle it is not a corner
    /// of (other cloth lies over or under it in the view).
    pub fn overlapped(&self, i: usize, triangles: &[[usize; 3]]) -> bool {
        let p = self.nodes_px[i];
        triangles
            .iter()
            .filter(|t| !t.contains(&i))
            .any(|&[a, b, c]| {
                let (a, b, c) = (self.nodes_px[a], self.nodes_px[b], self.nodes_px[c]);
                let area = (b - a).perp(&(c - a));
                if area.abs() < 1e-9 {
                    return false;
                }
                let wa = (b - p).perp(&(c - p)) / area;
                let wb = (c - p).perp(&(a - p)) / area;
                let wc = 1.0 - wa - wb;
                // Strictly inside, not merely touching an edge.
                wa > 0.05 && wb > 0.05 && wc > 0.05
            })
    }

    /// Whether node `i` lies in a concave part of the silhouette: farther
    /// than `margin_px` inside the convex hull of all nodes.
    pub fn concave(&self, i: usize, margin_px: Real) -> bool {
        let hull = convex_hull(&self.nodes_px);
        let p = self.nodes_px[i];
        let distance = (0..hull.len())
            .map(|k| segment_distance(p, hull[k], hull[(k + 1) % hull.len()]))
            .fold(Real::INFINITY, Real::min);
        distance > margin_px
    }
}

fn segment_distance(p: Point2, a: Point2, b: Point2) -> Real {
    let ab = b - a;
    let t = if ab.norm_squared() > 0.0 {
        ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t - p).norm()
}

/// Convex hull, counter-clockwise (Andrew's monotone chain).
pub fn convex_hull(points: &[Point2]) -> Vec<Point2> {
    let mut sorted = points.to_vec();
    sorted.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    sorted.dedup();
    if sorted.len() < 3 {
        return sorted;
    }
    let cross = |o: Point2, a: Point2, b: Point2| (a - o).perp(&(b - o));
    let mut hull: Vec<Point2> = Vec::with_capacity(2 * sorted.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point2>> = if pass == 0 {
            Box::new(sorted.iter())
        } else {
            Box::new(sorted.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}
