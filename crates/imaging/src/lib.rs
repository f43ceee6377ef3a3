//! Image-space primitives: binary masks and a z-buffered triangle rasteriser.
//!
//! Pixel convention (OpenCV's): pixel `(u, v)` is column `u`, row `v`; its
//! centre is at the integer coordinates `(u, v)` and it covers
//! `[u − ½, u + ½) × [v − ½, v + ½)`. A triangle covers a pixel when it
//! contains the pixel's centre. A centre exactly on an edge belongs to one
//! side only (a tie rule in the spirit of Direct3D's top-left rule: with the
//! triangle oriented counter-clockwise in `(u, v)`, an edge owns its centres
//! when it runs toward +v, or toward −u if horizontal), so a mesh that tiles
//! a region covers every pixel centre in it exactly once, and a triangle's
//! pixel count converges to its polygon area.
//!
//! Depth is the camera-frame `z` (metres, along the optical axis). Under
//! perspective projection `1/z` is affine in image coordinates across a
//! planar triangle, so the rasteriser interpolates `1/z` and the
//! barycentric weights divided by `z` (perspective-correct), and keeps, per
//! pixel, the nearest triangle.
//!
//! ```
//! use drape_geom::Point2;
//! use drape_imaging::{Raster, rasterize};
//! let px = [Point2::new(1.0, 1.0), Point2::new(9.0, 1.0), Point2::new(1.0, 9.0)];
//! let raster = rasterize(12, 12, &px, &[2.0, 2.0, 2.0], &[[0, 1, 2]]);
//! assert!(raster.mask.get(2, 2));
//! assert_eq!(raster.depth_at(2, 2), Some(2.0));
//! assert!(!raster.mask.get(9, 9));
//! ```

use drape_geom::{Point2, Real};

/// A binary image, `width × height`, row-major.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mask {
    width: usize,
    height: usize,
    data: Vec<bool>,
}

impl Mask {
    /// An empty (all false) mask.
    pub fn new(width: usize, height: usize) -> Mask {
        Mask {
            width,
            height,
            data: vec![false; width * height],
        }
    }

    /// A mask from a predicate on `(u, v)`.
    pub fn from_fn(width: usize, height: usize, mut f: impl FnMut(usize, usize) -> bool) -> Mask {
        let data = (0..height)
            .flat_map(|v| (0..width).map(move |u| (u, v)))
            .map(|(u, v)| f(u, v))
            .collect();
        Mask {
            width,
            height,
            data,
        }
    }

    /// A mask from its pixels, row-major; `None` unless there are exactly
    /// `width × height` of them.
    pub fn from_vec(width: usize, height: usize, data: Vec<bool>) -> Option<Mask> {
        (data.len() == width * height).then_some(Mask {
            width,
            height,
            data,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Whether pixel `(u, v)` is set; false outside the image.
    pub fn get(&self, u: usize, v: usize) -> bool {
        u < self.width && v < self.height && self.data[v * self.width + u]
    }

    /// Whether the pixel whose centre is nearest the point `(x, y)` (pixel
    /// units, centres at integers) is set; false outside the image.
    pub fn covers(&self, x: f64, y: f64) -> bool {
        let (u, v) = (x.round(), y.round());
        u >= 0.0 && v >= 0.0 && self.get(u as usize, v as usize)
    }

    /// Sets pixel `(u, v)` (which must be inside the image).
    pub fn set(&mut self, u: usize, v: usize, value: bool) {
        assert!(
            u < self.width && v < self.height,
            "pixel ({u}, {v}) outside {}x{}",
            self.width,
            self.height
        );
        self.data[v * self.width + u] = value;
    }

    /// Number of set pixels.
    pub fn count(&self) -> usize {
        self.data.iter().filter(|&&b| b).count()
    }

    /// Number of pixels set in both masks (which must have the same size).
    pub fn intersection_count(&self, other: &Mask) -> usize {
        assert_eq!(
            (self.width, self.height),
            (other.width, other.height),
            "mask sizes differ"
        );
        self.data
            .iter()
            .zip(&other.data)
            .filter(|(a, b)| **a && **b)
            .count()
    }

    /// Clears every pixel.
    pub fn clear(&mut self) {
        self.data.fill(false);
    }

    /// The pixels, row-major.
    pub fn as_slice(&self) -> &[bool] {
        &self.data
    }

    /// Resizes to `width × height` and clears (reuses the allocation).
    pub fn reset(&mut self, width: usize, height: usize) {
        self.width = width;
        self.height = height;
        self.data.clear();
        self.data.resize(width * height, false);
    }
}

/// No triangle covers the pixel.
pub const NO_TRIANGLE: u32 = u32::MAX;

/// The rasteriser's output buffers: coverage mask, nearest depth, the
/// nearest triangle's index and the perspective-correct barycentric weights
/// of the pixel centre in it. Reusable across frames with
/// [`rasterize_into`].
#[derive(Clone, Debug)]
pub struct Raster {
    /// Which pixels any triangle covers.
    pub mask: Mask,
    /// Nearest camera-frame depth per pixel, metres: the z-buffer, `+∞`
    /// where uncovered, since each triangle keeps the nearer of its depth
    /// and what is there. Read it through [`Raster::depth_at`], which gives
    /// `None` there (depth images hold NaN where there is none).
    pub depth: Vec<Real>,
    /// Index of the nearest triangle per pixel ([`NO_TRIANGLE`] where uncovered).
    pub triangle: Vec<u32>,
    /// Barycentric weights `(w1, w2)` of vertices 1 and 2 of the nearest
    /// triangle (`w0 = 1 − w1 − w2`).
    pub barycentric: Vec<[f32; 2]>,
}

impl Raster {
    /// Empty buffers of `width × height`.
    pub fn new(width: usize, height: usize) -> Raster {
        let n = width * height;
        Raster {
            mask: Mask::new(width, height),
            depth: vec![Real::INFINITY; n],
            triangle: vec![NO_TRIANGLE; n],
            barycentric: vec![[0.0; 2]; n],
        }
    }

    /// Clears to `width × height`, keeping the allocations.
    pub fn reset(&mut self, width: usize, height: usize) {
        let n = width * height;
        self.mask.reset(width, height);
        self.depth.clear();
        self.depth.resize(n, Real::INFINITY);
        self.triangle.clear();
        self.triangle.resize(n, NO_TRIANGLE);
        self.barycentric.clear();
        self.barycentric.resize(n, [0.0; 2]);
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.mask.width()
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.mask.height()
    }

    /// Depth at pixel `(u, v)`, `None` if uncovered or outside.
    pub fn depth_at(&self, u: usize, v: usize) -> Option<Real> {
        self.mask
            .get(u, v)
            .then(|| self.depth[v * self.width() + u])
    }

    /// Nearest triangle at pixel `(u, v)`, `None` if uncovered or outside.
    pub fn triangle_at(&self, u: usize, v: usize) -> Option<usize> {
        self.mask
            .get(u, v)
            .then(|| self.triangle[v * self.width() + u] as usize)
    }
}

/// Rasterises `triangles` (indices into `vertices_px`, pixel coordinates, and
/// `depth`, camera-frame z in metres, one per vertex) into new buffers.
pub fn rasterize(
    width: usize,
    height: usize,
    vertices_px: &[Point2],
    depth: &[Real],
    triangles: &[[usize; 3]],
) -> Raster {
    let mut raster = Raster::new(width, height);
    rasterize_into(&mut raster, vertices_px, depth, triangles);
    raster
}

/// Rasterises into existing buffers (z-tested against what they hold: call
/// [`Raster::reset`] first for a fresh frame). Does not allocate.
/// Triangles with a vertex at non-positive or non-finite depth (behind the
/// camera) or non-finite pixel coordinates are skipped; either winding is
/// accepted.
pub fn rasterize_into(
    raster: &mut Raster,
    vertices_px: &[Point2],
    depth: &[Real],
    triangles: &[[usize; 3]],
) {
    assert_eq!(vertices_px.len(), depth.len(), "one depth per vertex");
    let (w, h) = (raster.width(), raster.height());
    if w == 0 || h == 0 {
        return;
    }
    for (t, tri) in triangles.iter().enumerate() {
        let p = tri.map(|i| vertices_px[i]);
        let z = tri.map(|i| depth[i]);
        if z.iter().any(|&d| !(d.is_finite() && d > 0.0))
            || p.iter().any(|q| !(q.x.is_finite() && q.y.is_finite()))
        {
            continue;
        }
        if let Some(screen) = ScreenTriangle::new(p, z, w, h) {
            screen.fill(raster, t as u32);
        }
    }
}

/// A triangle ready to fill: counter-clockwise in (u, v), with the pixel
/// box it may cover.
struct ScreenTriangle {
    /// Its corners, pixels, counter-clockwise.
    p: [Point2; 3],
    /// `order[k]`: the caller's index of corner `k`.
    order: [usize; 3],
    /// Twice its area, square pixels.
    area2: Real,
    /// The inverse depth at each corner, 1/m.
    inv_z: [Real; 3],
    /// Whether edge `k` (opposite corner `k`) owns the pixel centres on it.
    top_left: [bool; 3],
    /// The pixels it may cover: columns `u_lo..=u_hi`, rows `v_lo..=v_hi`.
    u_lo: usize,
    u_hi: usize,
    v_lo: usize,
    v_hi: usize,
}

impl ScreenTriangle {
    /// The triangle at pixel corners `p` and depths `z` in an image of
    /// `w × h`; `None` when degenerate or off the image.
    fn new(p: [Point2; 3], z: [Real; 3], w: usize, h: usize) -> Option<ScreenTriangle> {
        // Orient counter-clockwise in (u, v) (which is clockwise on screen,
        // as v points down; only consistency matters).
        let area2 = edge(&p[0], &p[1], &p[2]);
        if area2 == 0.0 {
            return None;
        }
        let (p, z, order) = if area2 > 0.0 {
            (p, z, [0, 1, 2])
        } else {
            ([p[0], p[2], p[1]], [z[0], z[2], z[1]], [0, 2, 1])
        };
        let area2 = area2.abs();
        let u_lo = p
            .iter()
            .map(|q| q.x)
            .fold(Real::INFINITY, Real::min)
            .ceil()
            .max(0.0);
        let u_hi = p
            .iter()
            .map(|q| q.x)
            .fold(Real::NEG_INFINITY, Real::max)
            .floor()
            .min((w - 1) as Real);
        let v_lo = p
            .iter()
            .map(|q| q.y)
            .fold(Real::INFINITY, Real::min)
            .ceil()
            .max(0.0);
        let v_hi = p
            .iter()
            .map(|q| q.y)
            .fold(Real::NEG_INFINITY, Real::max)
            .floor()
            .min((h - 1) as Real);
        if u_lo > u_hi || v_lo > v_hi {
            return None;
        }
        Some(ScreenTriangle {
            p,
            order,
            area2,
            inv_z: z.map(|d| 1.0 / d),
            // Edge k is opposite vertex k: from p[k+1] to p[k+2].
            top_left: std::array::from_fn(|k| is_top_left(&p[(k + 1) % 3], &p[(k + 2) % 3])),
            u_lo: u_lo as usize,
            u_hi: u_hi as usize,
            v_lo: v_lo as usize,
            v_hi: v_hi as usize,
        })
    }

    /// Writes triangle `t` into the pixels it covers where it is nearer
    /// than what `raster` holds.
    fn fill(&self, raster: &mut Raster, t: u32) {
        let (p, inv_z, w) = (&self.p, &self.inv_z, raster.width());
        for v in self.v_lo..=self.v_hi {
            for u in self.u_lo..=self.u_hi {
                let c = Point2::new(u as Real, v as Real);
                let e: [Real; 3] =
                    std::array::from_fn(|k| edge(&p[(k + 1) % 3], &p[(k + 2) % 3], &c));
                if (0..3).any(|k| e[k] < 0.0 || (e[k] == 0.0 && !self.top_left[k])) {
                    continue;
                }
                let b = e.map(|x| x / self.area2);
                let inv_depth = b[0] * inv_z[0] + b[1] * inv_z[1] + b[2] * inv_z[2];
                let d = 1.0 / inv_depth;
                let i = v * w + u;
                if d < raster.depth[i] {
                    raster.depth[i] = d;
                    raster.triangle[i] = t;
                    raster.mask.data[i] = true;
                    // Perspective-correct weights, back in the caller's vertex order.
                    let mut bary = [0.0; 3];
                    for k in 0..3 {
                        bary[self.order[k]] = b[k] * inv_z[k] * d;
                    }
                    raster.barycentric[i] = [bary[1] as f32, bary[2] as f32];
                }
            }
        }
    }
}

/// Twice the signed area of `(a, b, c)`: positive when `c` is to the left of
/// `a → b` in (u, v) coordinates.
fn edge(a: &Point2, b: &Point2, c: &Point2) -> Real {
    (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x)
}

/// The tie rule for a triangle with positive [`edge`] orientation: edge
/// `a → b` owns the pixel centres exactly on it when it runs toward +v, or
/// toward −u if horizontal. The neighbour across a shared edge runs it the
/// other way, so exactly one of the two owns it.
fn is_top_left(a: &Point2, b: &Point2) -> bool {
    let (du, dv) = (b.x - a.x, b.y - a.y);
    (dv == 0.0 && du < 0.0) || dv > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_is_covered_by_the_pixel_whose_centre_is_nearest() {
        let mut mask = Mask::new(3, 2);
        mask.set(2, 1, true);
        assert!(mask.covers(2.0, 1.0) && mask.covers(1.6, 1.4) && mask.covers(2.49, 0.5));
        assert!(!mask.covers(1.4, 1.0) && !mask.covers(2.0, 0.4));
        // Outside the image, left, above or beyond, nothing is covered.
        assert!(!mask.covers(-0.6, 1.0) && !mask.covers(3.5, 1.0) && !mask.covers(2.0, 1.6));
    }
    use drape_geom::polygon_signed_area;
    use proptest::prelude::*;

    #[test]
    fn a_tiled_rectangle_covers_each_pixel_once() {
        // A 5 × 4 grid of cells, each split in two, with vertices on pixel
        // centres (the hardest case for the fill rule).
        let (nx, ny, s) = (6, 5, 4.0);
        let px: Vec<Point2> = (0..ny)
            .flat_map(|j| {
                (0..nx).map(move |i| Point2::new(2.0 + s * i as Real, 3.0 + s * j as Real))
            })
            .collect();
        let mut tri = Vec::new();
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let a = j * nx + i;
                tri.push([a, a + 1, a + nx + 1]);
                tri.push([a, a + nx + 1, a + nx]);
            }
        }
        let depth = vec![1.0; px.len()];
        // Count coverage by rasterising each triangle into its own buffer.
        let mut covered = vec![0; 40 * 40];
        for t in &tri {
            let r = rasterize(40, 40, &px, &depth, std::slice::from_ref(t));
            for (i, &b) in r.mask.as_slice().iter().enumerate() {
                covered[i] += b as usize;
            }
        }
        // The rectangle [2, 22] × [3, 19] owns two of its four sides (the
        // tie rule): 20 × 16 pixel centres.
        assert!(covered.iter().all(|&c| c <= 1), "a pixel was covered twice");
        assert_eq!(covered.iter().sum::<usize>(), 20 * 16);
    }

    proptest! {
        #[test]
        fn pixel_count_matches_polygon_area(
            ax in 5.0..195.0f64, ay in 5.0..195.0f64,
            bx in 5.0..195.0f64, by in 5.0..195.0f64,
            cx in 5.0..195.0f64, cy in 5.0..195.0f64,
        ) {
            let px = [Point2::new(ax, ay), Point2::new(bx, by), Point2::new(cx, cy)];
            let area = polygon_signed_area(&px).abs();
            let perimeter = (px[1] - px[0]).norm() + (px[2] - px[1]).norm() + (px[0] - px[2]).norm();
            let r = rasterize(200, 200, &px, &[1.0, 1.0, 1.0], &[[0, 1, 2]]);
            // Pixels whose centres are inside differ from the area by at most
            // the boundary band (half a pixel wide on each side, plus corners).
            let count = r.mask.count() as f64;
            prop_assert!((count - area).abs() <= perimeter + 4.0, "count {} area {}", count, area);
        }
    }

    #[test]
    fn large_triangle_area_is_accurate() {
        let px = [
            Point2::new(10.3, 20.7),
            Point2::new(590.1, 60.2),
            Point2::new(200.9, 470.4),
        ];
        let area = polygon_signed_area(&px).abs();
        let r = rasterize(640, 480, &px, &[1.0; 3], &[[0, 1, 2]]);
        assert!((r.mask.count() as f64 / area - 1.0).abs() < 0.01);
    }

    #[test]
    fn nearer_triangle_wins_and_depth_is_perspective_correct() {
        // Two overlapping squares at depth 2 and 1: the nearer one is seen.
        let px = [
            Point2::new(0.0, 0.0),
            Point2::new(20.0, 0.0),
            Point2::new(20.0, 20.0),
            Point2::new(0.0, 20.0),
        ];
        let mut all = px.to_vec();
        all.extend(px.iter().map(|p| Point2::new(p.x + 10.0, p.y + 10.0)));
        let depth = [2.0, 2.0, 2.0, 2.0, 1.0, 1.0, 1.0, 1.0];
        let tris = [[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
        let r = rasterize(40, 40, &all, &depth, &tris);
        assert_eq!(r.depth_at(5, 5), Some(2.0));
        assert_eq!(r.depth_at(15, 15), Some(1.0));
        assert!(r.triangle_at(15, 15).unwrap() >= 2);
        // A plane receding in depth: a pinhole camera (f = 100, c = 0) sees
        // the plane z = 1 + X (X the camera-frame x); the true depth at pixel
        // u is z = 1 / (1 − u/f).
        let f = 100.0;
        let world = [(0.0, 0.0, 1.0), (0.5, 0.0, 1.5), (0.0, 0.5, 1.0)];
        let px: Vec<Point2> = world
            .iter()
            .map(|&(x, y, z)| Point2::new(f * x / z, f * y / z))
            .collect();
        let z: Vec<Real> = world.iter().map(|w| w.2).collect();
        let r = rasterize(60, 60, &px, &z, &[[0, 1, 2]]);
        for u in [5usize, 10, 20] {
            let d = r.depth_at(u, 2).unwrap();
            let expected = 1.0 / (1.0 - u as Real / f);
            assert!((d - expected).abs() < 1e-9, "u {u}: {d} vs {expected}");
        }
    }

    #[test]
    fn triangles_behind_the_camera_or_outside_are_skipped() {
        let px = [
            Point2::new(1.0, 1.0),
            Point2::new(9.0, 1.0),
            Point2::new(1.0, 9.0),
        ];
        assert_eq!(
            rasterize(10, 10, &px, &[1.0, -1.0, 1.0], &[[0, 1, 2]])
                .mask
                .count(),
            0
        );
        let far = px.map(|p| Point2::new(p.x + 100.0, p.y));
        assert_eq!(
            rasterize(10, 10, &far, &[1.0; 3], &[[0, 1, 2]])
                .mask
                .count(),
            0
        );
    }

    #[test]
    fn reset_reuses_buffers() {
        let px = [
            Point2::new(1.0, 1.0),
            Point2::new(9.0, 1.0),
            Point2::new(1.0, 9.0),
        ];
        let mut r = Raster::new(10, 10);
        rasterize_into(&mut r, &px, &[1.0; 3], &[[0, 1, 2]]);
        let first = r.mask.clone();
        r.reset(10, 10);
        assert_eq!(r.mask.count(), 0);
        rasterize_into(&mut r, &px, &[1.0; 3], &[[0, 1, 2]]);
        assert_eq!(r.mask, first);
    }
}
