//! Steps V.1 and V.2: the grasp point. The left image's next point is
//! searched for along its epipolar curve in the right image, where the curve
//! crosses the right region's outline, and the pair is triangulated.

use drape_camera::StereoRig;
use drape_geom::{Matrix3, Point2, Point3, Real, Vector2};
use drape_imaging::Mask;
use nalgebra::{Matrix2, Matrix2x3};
use serde::Serialize;

/// Step of the search along the epipolar curve, right-image pixels.
const SEARCH_STEP_PX: Real = 0.5;
/// Halvings of a step where the curve crosses the outline: to 1/128 pixel.
const BISECTIONS: usize = 6;

/// Where the left point's epipolar curve crosses the right region's outline.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Crossing {
    /// The right pixel, sub-pixel.
    pub right_px: Point2,
    /// Depth along the left camera's optical axis, metres.
    pub depth_m: Real,
    /// The curve's unit direction there, right-image pixels, towards
    /// greater depth.
    #[serde(skip)]
    pub direction: Vector2,
}

/// The epipolar curve of `left_px` over left-camera depths `near_m` to
/// `far_m`, sampled every [`SEARCH_STEP_PX`] or so, and every place it
/// crosses the outline of `right` (a pixel counts as inside when its centre
/// is), refined by bisection. Returns the samples (for the figure) and the
/// crossings, nearest first.
pub fn epipolar_crossings(
    rig: &StereoRig,
    right: &Mask,
    left_px: &Point2,
    near_m: Real,
    far_m: Real,
) -> (Vec<Point2>, Vec<Crossing>) {
    let Some(ray) = rig.epipolar_ray(left_px) else {
        return (Vec::new(), Vec::new());
    };
    let at = |rho: Real| ray.at_inverse_depth(rho).map(|s| s.right_px);
    let (rho_near, rho_far) = (1.0 / near_m, 1.0 / far_m);
    let (Some(a), Some(b)) = (at(rho_near), at(rho_far)) else {
        return (Vec::new(), Vec::new());
    };
    let steps = ((a - b).norm() / SEARCH_STEP_PX).ceil().clamp(1.0, 1e5) as usize;
    let rho = |k: Real| rho_near + (rho_far - rho_near) * k / steps as Real;
    let inside = |p: &Point2| right.covers(p.x, p.y);
    let samples: Vec<(Real, Point2)> = (0..=steps)
        .filter_map(|k| at(rho(k as Real)).map(|p| (rho(k as Real), p)))
        .collect();
    let mut crossings = Vec::new();
    for pair in samples.windows(2) {
        let [(r0, p0), (r1, p1)] = [pair[0], pair[1]];
        let was = inside(&p0);
        if was == inside(&p1) {
            continue;
        }
        let (mut lo, mut hi) = (r0, r1);
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (lo + hi);
            match at(mid) {
                Some(p) if inside(&p) == was => lo = mid,
                Some(_) => hi = mid,
                None => break,
            }
        }
        let rho_c = 0.5 * (lo + hi);
        if let Some(p) = at(rho_c) {
            crossings.push(Crossing {
                right_px: p,
                depth_m: 1.0 / rho_c,
                direction: (p1 - p0).try_normalize(1e-12).unwrap_or_else(Vector2::x),
            });
        }
    }
    (samples.into_iter().map(|(_, p)| p).collect(), crossings)
}

/// A boundary pixel of `mask` moved onto the outline along `direction`
/// (unit, pixels): to where the line through it in that direction passes
/// from outside to inside, within two pixels, bisected as the right image's
/// search is, so both views place the outline alike. The pixel itself when
/// the line stays inside or outside there.
pub fn onto_outline(mask: &Mask, pixel: Point2, direction: &Vector2) -> Point2 {
    let p = pixel;
    let inside = |t: Real| {
        let q = p + direction * t;
        mask.covers(q.x, q.y)
    };
    let steps: Vec<Real> = (-8..=8).map(|k| k as Real * 0.25).collect();
    let nearest = steps
        .windows(2)
        .filter(|w| inside(w[0]) != inside(w[1]))
        .min_by(|a, b| (a[0] + a[1]).abs().total_cmp(&(b[0] + b[1]).abs()));
    let Some(w) = nearest else {
        return p;
    };
    let (mut lo, mut hi) = (w[0], w[1]);
    let was = inside(lo);
    for _ in 0..BISECTIONS {
        let mid = 0.5 * (lo + hi);
        if inside(mid) == was {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    p + direction * (0.5 * (lo + hi))
}

/// The left image's epipolar direction at the point `at` (world frame) of
/// a left pixel's ray: the image of a step along the baseline, which stays
/// in the epipolar plane.
pub fn left_epipolar_direction(rig: &StereoRig, at: &Point3) -> Option<Vector2> {
    let baseline = rig.right().centre_in_world() - rig.left().centre_in_world();
    let a = rig.left().project(at)?;
    let b = rig.left().project(&(at + baseline * 0.05))?;
    (b - a).try_normalize(1e-12)
}

/// The covariance, world frame, m², of the point triangulated from a pixel
/// pair, each pixel uncertain by `sigma_px` (one standard deviation) in each
/// direction, and the right one also along the epipolar curve `along`
/// (unit, pixels) by `sigma_px / sin θ`, where θ is the angle between the
/// curve and the right outline's direction `outline` there: a match along a
/// curve that grazes the outline is poorly placed along it. `None` when a
/// camera cannot project the point.
pub fn triangulation_covariance(
    rig: &StereoRig,
    point: &Point3,
    sigma_px: Real,
    along: &Vector2,
    outline: Option<&Vector2>,
) -> Option<Matrix3> {
    let jacobian = |k: usize| -> Option<Matrix2x3<Real>> {
        let camera = [rig.left(), rig.right()][k];
        let from_world = camera.camera_from_world();
        let (_, j) = camera.project_with_jacobian_camera_frame(&(from_world * point))?;
        Some(j * from_world.rotation.to_rotation_matrix().into_inner())
    };
    let (jl, jr) = (jacobian(0)?, jacobian(1)?);
    let sin = outline.map_or(1.0, |o| along.perp(o).abs().max(0.1));
    let n = Vector2::new(-along.y, along.x);
    let right_cov =
        (n * n.transpose() + along * along.transpose() / (sin * sin)) * sigma_px.powi(2);
    let right_info = right_cov.try_inverse()?;
    let left_info = Matrix2::identity() / sigma_px.powi(2);
    let info = jl.transpose() * left_info * jl + jr.transpose() * right_info * jr;
    info.try_inverse()
}

/// A unit direction's image direction at `point` in a camera (pixels per
/// metre, normalised): where `point + ε direction` projects from `point`.
pub fn image_direction(
    camera: &drape_camera::Camera,
    point: &Point3,
    direction: &drape_geom::Vector3,
) -> Option<Vector2> {
    let from_world = camera.camera_from_world();
    let (_, j) = camera.project_with_jacobian_camera_frame(&(from_world * point))?;
    let d = j * (from_world.rotation * direction);
    d.try_normalize(1e-12)
}

/// The point of `pixel`'s ray at `depth_m` along the camera's optical
/// axis, world frame; `None` when the pixel cannot be undistorted.
pub fn at_depth(camera: &drape_camera::Camera, pixel: &Point2, depth_m: Real) -> Option<Point3> {
    let ray = camera.ray(pixel)?;
    let axis = camera.optical_axis_in_world().vector();
    Some(ray.at(depth_m / ray.direction.vector().dot(&axis).max(1e-6)))
}

/// The outline pixel of `mask` (a set pixel with an unset one among its
/// four neighbours, or at the image's border) nearest `pixel` within
/// `radius_px`, and its distance; `None` where none lies that near.
pub fn nearest_outline_pixel(
    mask: &Mask,
    pixel: &Point2,
    radius_px: Real,
) -> Option<(Point2, Real)> {
    let r = radius_px.max(0.0).ceil() as i64;
    let (u0, v0) = (pixel.x.round() as i64, pixel.y.round() as i64);
    let set = |u: i64, v: i64| u >= 0 && v >= 0 && mask.get(u as usize, v as usize);
    let mut best: Option<(Point2, Real)> = None;
    for v in v0 - r..=v0 + r {
        for u in u0 - r..=u0 + r {
            let edge =
                set(u, v) && (!set(u - 1, v) || !set(u + 1, v) || !set(u, v - 1) || !set(u, v + 1));
            if !edge {
                continue;
            }
            let q = Point2::new(u as Real, v as Real);
            let d = (q - pixel).norm();
            if d <= radius_px && best.is_none_or(|b| d < b.1) {
                best = Some((q, d));
            }
        }
    }
    best
}
