//! What one view shows of the garment, in the forms the registration asks
//! of it: the cloth's 3D points where the camera measured depth inside the
//! garment's region, the region's outline, and for any pixel the nearest
//! pixel of the region.

use drape_camera::Camera;
use drape_geom::{Point2, Point3, Real};
use drape_imaging::Mask;
use drape_robot::DepthImage;

/// One view of the garment.
pub struct ObservedView<'a> {
    /// The camera.
    pub camera: &'a Camera,
    /// The garment's region.
    pub region: &'a Mask,
    /// The camera's depth, when it has one.
    pub depth: Option<&'a DepthImage>,
    /// The cloth's measured points in the world (depth inside the region),
    /// on a grid of pixels.
    pub points: Vec<Point3>,
    /// Pixels of the region's outline, on the same grid along it.
    pub outline: Vec<Point2>,
    nearest: NearestPixel,
}

impl<'a> ObservedView<'a> {
    /// The view of `camera` with the garment's `region` and the camera's
    /// `depth`, its points taken about `max_points` of them.
    pub fn new(
        camera: &'a Camera,
        region: &'a Mask,
        depth: Option<&'a DepthImage>,
        max_points: usize,
    ) -> ObservedView<'a> {
        let area = region.count().max(1);
        let stride = ((area as Real / max_points.max(1) as Real).sqrt().ceil() as usize).max(1);
        let mut points = Vec::new();
        let mut depths = Vec::new();
        if let Some(depth) = depth {
            for v in (stride / 2..region.height()).step_by(stride) {
                for u in (stride / 2..region.width()).step_by(stride) {
                    if !region.get(u, v) {
                        continue;
                    }
                    let pixel = Point2::new(u as Real, v as Real);
                    if let Some(z) = depth_at(depth, u, v)
                        && let Some(p) = at_depth(camera, &pixel, z)
                    {
                        points.push(p);
                        depths.push(z);
                    }
                }
            }
        }
        // A colour region spills onto the background here and there, and
        // its readings there are the wall's: a hanging garment spans less
        // than a metre in depth, so readings that far from the median are
        // not the garment's.
        if !depths.is_empty() {
            let mut sorted = depths.clone();
            sorted.sort_by(Real::total_cmp);
            let median = sorted[sorted.len() / 2];
            points = points
                .into_iter()
                .zip(&depths)
                .filter(|(_, z)| (*z - median).abs() <= GARMENT_DEPTH_SPAN_M / 2.0)
                .map(|(p, _)| p)
                .collect();
        }
        let outline = outline_pixels(region, stride.div_ceil(2).max(1));
        ObservedView {
            camera,
            region,
            depth,
            points,
            outline,
            nearest: NearestPixel::new(region, NEAREST_CELL_PX),
        }
    }

    /// The depth reading at pixel `(u, v)`, `None` for no reading.
    pub fn depth_at(&self, u: usize, v: usize) -> Option<Real> {
        self.depth.and_then(|d| depth_at(d, u, v))
    }

    /// The region's pixel nearest `pixel`, to within a few pixels (see
    /// [`NEAREST_CELL_PX`]); `None` for an empty region.
    pub fn nearest_in_region(&self, pixel: &Point2) -> Option<Point2> {
        self.nearest.nearest(pixel)
    }
}

/// How deep a hanging garment is at most, metres: readings of a view
/// farther than half this from its median are dropped.
pub const GARMENT_DEPTH_SPAN_M: Real = 1.0;

/// The nearest-pixel map is kept on cells of this many pixels a side: the
/// pull it gives a point outside the region needs to point the right way,
/// not to land on the exact pixel (the depth and the outline place it).
pub const NEAREST_CELL_PX: usize = 4;

/// A depth image's reading, `None` where it has none or outside it.
pub fn depth_at(depth: &DepthImage, u: usize, v: usize) -> Option<Real> {
    (u < depth.width() as usize && v < depth.height() as usize)
        .then(|| Real::from(depth.get_pixel(u as u32, v as u32).0[0]))
        .filter(|z| z.is_finite() && *z > 0.0)
}

/// The point seen at `pixel` whose depth along the optical axis is `z`.
pub fn at_depth(camera: &Camera, pixel: &Point2, z: Real) -> Option<Point3> {
    let n = camera.undistort_normalized(pixel).ok()?;
    Some(camera.world_from_camera() * Point3::new(n.x * z, n.y * z, z))
}

/// Pixels of `region` with a pixel outside it among their four
/// neighbours, every `stride`-th along each row.
fn outline_pixels(region: &Mask, stride: usize) -> Vec<Point2> {
    let (w, h) = (region.width(), region.height());
    let mut pixels = Vec::new();
    for v in 0..h {
        let mut run = 0;
        for u in 0..w {
            let edge = region.get(u, v)
                && (u == 0
                    || v == 0
                    || !region.get(u - 1, v)
                    || !region.get(u + 1, v)
                    || !region.get(u, v - 1)
                    || !region.get(u, v + 1));
            if edge {
                if run % stride == 0 {
                    pixels.push(Point2::new(u as Real, v as Real));
                }
                run += 1;
            }
        }
    }
    pixels
}

/// For every cell of a coarse grid over the image, the nearest region
/// pixel: a breadth-first sweep out from the cells the region covers, each
/// cell taking the nearest of its neighbours' sources.
struct NearestPixel {
    cell: usize,
    columns: usize,
    rows: usize,
    source: Vec<Option<Point2>>,
}

impl NearestPixel {
    fn new(region: &Mask, cell: usize) -> NearestPixel {
        let columns = region.width().div_ceil(cell);
        let rows = region.height().div_ceil(cell);
        let mut source: Vec<Option<Point2>> = vec![None; columns * rows];
        let mut queue = std::collections::VecDeque::new();
        for r in 0..rows {
            for c in 0..columns {
                let inside = (0..cell * cell).find_map(|k| {
                    let (u, v) = (c * cell + k % cell, r * cell + k / cell);
                    region.get(u, v).then(|| Point2::new(u as Real, v as Real))
                });
                if inside.is_some() {
                    source[r * columns + c] = inside;
                    queue.push_back((c, r));
                }
            }
        }
        while let Some((c, r)) = queue.pop_front() {
            let from = source[r * columns + c];
            for (dc, dr) in [
                (-1i64, 0i64),
                (1, 0),
                (0, -1),
                (0, 1),
                (-1, -1),
                (1, 1),
                (-1, 1),
                (1, -1),
            ] {
                let (nc, nr) = (c as i64 + dc, r as i64 + dr);
                if nc < 0 || nr < 0 || nc >= columns as i64 || nr >= rows as i64 {
                    continue;
                }
                let k = nr as usize * columns + nc as usize;
                if source[k].is_none() {
                    source[k] = from;
                    queue.push_back((nc as usize, nr as usize));
                }
            }
        }
        NearestPixel {
            cell,
            columns,
            rows,
            source,
        }
    }

    fn nearest(&self, pixel: &Point2) -> Option<Point2> {
        let clamp = |x: Real, n: usize| ((x.max(0.0) as usize) / self.cell).min(n - 1);
        if self.columns == 0 || self.rows == 0 {
            return None;
        }
        let (c, r) = (clamp(pixel.x, self.columns), clamp(pixel.y, self.rows));
        self.source[r * self.columns + c]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearest_region_pixel_of_a_point_outside_lies_on_the_region_near_it() {
        let region = Mask::from_fn(100, 80, |u, v| {
            (40..60).contains(&u) && (20..50).contains(&v)
        });
        let nearest = NearestPixel::new(&region, 4);
        let p = nearest.nearest(&Point2::new(5.0, 30.0)).unwrap();
        assert!(region.get(p.x as usize, p.y as usize));
        // Within a cell or two of the true nearest pixel, (40, 30).
        assert!((p - Point2::new(40.0, 30.0)).norm() < 12.0, "{p}");
        let inside = nearest.nearest(&Point2::new(50.0, 30.0)).unwrap();
        assert!((inside - Point2::new(50.0, 30.0)).norm() < 6.0);
    }
}
