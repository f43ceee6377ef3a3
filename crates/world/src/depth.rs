//! The cell's depth sensor: from the renderer's exact depth, the depth image
//! a stereo depth camera (a ZED 2i, a RealSense D4xx) would give, aligned
//! with the colour image of the same camera pixel for pixel.
//!
//! The renderer knows the exact camera-frame depth `Z` (metres along the
//! optical axis) of the nearest surface at every pixel ([`View::depth_m`]).
//! A stereo camera measures the disparity `d = f · B / Z` (pixels; `f` the
//! focal length in pixels, `B` the baseline in metres) by matching a window
//! of one image in the other, and it fails in the ways this model copies,
//! each decided per pixel from the exact depth of the pixel and of its eight
//! neighbours:
//!
//! - **Noise** that grows with the square of the depth. A matcher's
//!   disparity error of `s` pixels (RMS, its "subpixel" accuracy) is a depth
//!   error of `σ_Z = Z² · s / (f · B)`: Intel's formula for the D400
//!   series (Grunnet-Jepsen, Sweetser, Winer, Takagi, Woodfill, "Tuning
//!   depth cameras for best performance", Intel RealSense white paper,
//!   2018–2019, RMS error = distance² · subpixel / (focal length · baseline),
//!   with a subpixel of about 0.08 px for a well-textured scene). The rig's
//!   own `f` and `B` are used: at the default rig (f = 554 px, B = 0.12 m)
//!   that is 4.8 mm at 2 m.
//! - **Holes at depth edges.** Where a neighbour is nearer by more than
//!   [`DepthSensorParams::edge_disparity_px`] of disparity, the pixel lies
//!   on the far side of an edge: the matching window straddles two
//!   disparities, and the far side is half hidden from the other camera,
//!   so a matcher's left-right check rejects it. No reading.
//! - **Mixed pixels at silhouettes.** On the near side of such an edge
//!   (a neighbour farther by more than the same disparity), a matcher's
//!   window sees both surfaces and often settles between them: with
//!   probability [`DepthSensorParams::mixed_pixel_share`] the pixel reads
//!   the disparity `d_near + α (d_far − d_near)`, `α` uniform in [0, 1), of
//!   its own surface and its farthest neighbour's ("flying pixels"). Where
//!   the far side has no surface at all (an open background), there is
//!   nothing to mix with, and the pixel is a hole.
//! - **Holes on grazing surfaces.** Where the surface normal is nearly
//!   perpendicular to the view ray (more than
//!   [`DepthSensorParams::grazing_limit_deg`] from it), the surface's
//!   texture and a projector's pattern are squeezed to nothing and the
//!   window sees a steep disparity ramp: no reading. The normal is the one
//!   of the exact depth's own surface, from its central differences
//!   (back-projected through the pinhole; the lens distortion, none in the
//!   default rig, is ignored there as too small to move a normal).
//! - **Range.** Readings nearer than [`DepthSensorParams::min_depth_m`] or
//!   farther than [`DepthSensorParams::max_depth_m`] are none.
//!
//! What the renderer draws as the background is a wall the depth camera
//! sees too, at [`DepthSensorParams::background_depth_m`] (or nothing, when
//! that is `None`).
//!
//! The noise and the mixed pixels' draws come from a `rand_pcg::Pcg64` of
//! their own, seeded with [`depth_seed`] of the view's seed, so the colour
//! image's generator and its draws are untouched: adding depth to a scene
//! leaves its images byte for byte what they were.

use drape_camera::Intrinsics;
use drape_geom::{Real, Vector3};
use drape_robot::DepthImage;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

/// How the cell's depth camera measures (plain data; defaults are a ZED 2i
/// or RealSense D4xx class stereo camera).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthSensorParams {
    /// The stereo matcher's disparity error, pixels RMS. Default 0.08 px:
    /// the subpixel accuracy Intel gives for its D400 cameras on a
    /// well-textured scene (Grunnet-Jepsen et al., "Tuning depth cameras
    /// for best performance", see the module docs).
    pub subpixel_px: Real,
    /// A neighbour whose disparity differs by more than this, pixels, makes
    /// a depth edge. Default 1 px: a chosen value, the jump at which a
    /// matching window stops seeing one disparity (at the default rig's 2 m,
    /// a 6 cm step in depth).
    pub edge_disparity_px: Real,
    /// The share of the near side's edge pixels that read a mixed depth,
    /// 0..1. Default 0.5: a chosen value; flying pixels are common on the
    /// silhouettes of stereo depth, but not on every boundary pixel.
    pub mixed_pixel_share: Real,
    /// Surfaces seen more than this far from their normal, degrees, give no
    /// reading. Default 80°: a chosen value, after Nguyen, Izadi and Lovell
    /// ("Modeling Kinect sensor noise for improved 3D reconstruction and
    /// tracking", 3DIMPVT 2012), whose depth errors grow steeply past about
    /// 70° and whose readings vanish towards 90°.
    pub grazing_limit_deg: Real,
    /// The nearest reading, metres. Default 0.3 m: about a ZED 2i's and a
    /// D435's minimum depth.
    pub min_depth_m: Real,
    /// The farthest reading, metres. Default 10 m: about a D435's useful
    /// range (a ZED 2i's reaches 20 m; a depth map beyond 10 m is mostly
    /// noise at this baseline, 0.2 m RMS at 10 m).
    pub max_depth_m: Real,
    /// The camera-frame depth of the wall the renderer's background stands
    /// for, metres; `None` for an open background that gives no reading.
    /// Default 3.5 m: a wall 1.5 m behind the garment, which hangs 2 m from
    /// the rig ([`crate::scene::SceneParams::distance_m`]).
    pub background_depth_m: Option<Real>,
}

impl Default for DepthSensorParams {
    fn default() -> Self {
        DepthSensorParams {
            subpixel_px: 0.08,
            edge_disparity_px: 1.0,
            mixed_pixel_share: 0.5,
            grazing_limit_deg: 80.0,
            min_depth_m: 0.3,
            max_depth_m: 10.0,
            background_depth_m: Some(3.5),
        }
    }
}

/// What the depth camera made of one pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DepthReading {
    /// The surface's depth, with noise.
    Measured,
    /// A depth between the pixel's surface and a farther neighbour's, with
    /// noise: a flying pixel on the near side of an edge.
    Mixed,
    /// None: the pixel is on the far side of a depth edge.
    EdgeHole,
    /// None: the pixel's surface is seen at a grazing angle.
    GrazingHole,
    /// None: the reading fell outside the sensor's range.
    OutOfRange,
    /// None: there is no surface (an open background).
    NoSurface,
}

impl DepthReading {
    /// Whether the pixel has a reading.
    pub fn has_reading(self) -> bool {
        matches!(self, DepthReading::Measured | DepthReading::Mixed)
    }
}

/// The depth camera's image of one view, with what it made of each pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorDepth {
    /// Metres along the optical axis per pixel, NaN where there is no
    /// reading (`drape_robot::DepthImage`'s conventions).
    pub depth: DepthImage,
    /// What each pixel is, row-major (`v · width + u`).
    pub readings: Vec<DepthReading>,
}

impl SensorDepth {
    /// How many pixels are of `kind`.
    pub fn count(&self, kind: DepthReading) -> usize {
        self.readings.iter().filter(|&&r| r == kind).count()
    }
}

/// The depth noise seed of a view whose image noise is seeded with
/// `view_seed`: another seed, so that the depth's generator is never the
/// image's.
pub fn depth_seed(view_seed: u64) -> u64 {
    // "depthsns" in ASCII: any constant would do, one that is not a small
    // offset keeps it apart from the looks' and cameras' seeds.
    view_seed ^ 0x6465_7074_6873_6e73
}

/// The depth camera's image from the exact depth `exact_depth_m` of a view
/// (row-major, metres along the optical axis, NaN where no surface) seen
/// through `intrinsics` from a rig of baseline `baseline_m`, with the
/// noise of `seed` (see the module docs).
pub fn sensor_depth(
    exact_depth_m: &[Real],
    intrinsics: &Intrinsics,
    baseline_m: Real,
    params: &DepthSensorParams,
    seed: u64,
) -> SensorDepth {
    let (w, h) = (intrinsics.width_px as usize, intrinsics.height_px as usize);
    assert_eq!(exact_depth_m.len(), w * h, "a depth per pixel");
    // The exact depth with the wall behind (at +∞ without one: no reading).
    let wall = params.background_depth_m.unwrap_or(Real::INFINITY);
    let z: Vec<Real> = exact_depth_m
        .iter()
        .map(|&d| if d.is_finite() { d } else { wall })
        .collect();
    // f · B: disparity (pixels) times depth (metres).
    let fb = intrinsics.fx * baseline_m;
    let disparity = |z: Real| if z.is_finite() { fb / z } else { 0.0 };
    let cos_limit = params.grazing_limit_deg.to_radians().cos();
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut depth = DepthImage::from_pixel(w as u32, h as u32, image::Luma([f32::NAN]));
    let mut readings = vec![DepthReading::NoSurface; w * h];
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            if !z[i].is_finite() {
                continue;
            }
            let d = disparity(z[i]);
            // The nearest and the farthest neighbour, in disparity.
            let (mut nearest, mut farthest) = (d, d);
            for (nu, nv) in neighbours(u, v, w, h) {
                let dn = disparity(z[nv * w + nu]);
                nearest = nearest.max(dn);
                farthest = farthest.min(dn);
            }
            let reading_z = if nearest - d > params.edge_disparity_px {
                readings[i] = DepthReading::EdgeHole;
                continue;
            } else if d - farthest > params.edge_disparity_px {
                if !rng.random_bool(params.mixed_pixel_share.clamp(0.0, 1.0)) {
                    readings[i] = DepthReading::Measured;
                    z[i]
                } else if farthest <= 0.0 {
                    // Nothing behind to mix with.
                    readings[i] = DepthReading::EdgeHole;
                    continue;
                } else {
                    let alpha: Real = rng.random();
                    readings[i] = DepthReading::Mixed;
                    fb / (d + alpha * (farthest - d))
                }
            } else if grazing_cos(&z, u, v, w, h, intrinsics) < cos_limit {
                readings[i] = DepthReading::GrazingHole;
                continue;
            } else {
                readings[i] = DepthReading::Measured;
                z[i]
            };
            let sigma_m = reading_z * reading_z * params.subpixel_px.max(0.0) / fb;
            let noise = Normal::new(0.0, sigma_m).expect("sigma is finite and ≥ 0");
            let measured = reading_z + noise.sample(&mut rng);
            if !(params.min_depth_m..=params.max_depth_m).contains(&measured) {
                readings[i] = DepthReading::OutOfRange;
                continue;
            }
            depth.put_pixel(u as u32, v as u32, image::Luma([measured as f32]));
        }
    }
    SensorDepth { depth, readings }
}

/// The pixels around `(u, v)` inside a `w × h` image (up to eight).
fn neighbours(u: usize, v: usize, w: usize, h: usize) -> impl Iterator<Item = (usize, usize)> {
    (-1_i64..=1)
        .flat_map(|dv| (-1_i64..=1).map(move |du| (du, dv)))
        .filter(|&d| d != (0, 0))
        .filter_map(move |(du, dv)| {
            let (nu, nv) = (u as i64 + du, v as i64 + dv);
            (nu >= 0 && nv >= 0 && (nu as usize) < w && (nv as usize) < h)
                .then_some((nu as usize, nv as usize))
        })
}

/// `|cos|` of the angle between the view ray of pixel `(u, v)` and the
/// normal of the surface the depth `z` describes there (its central
/// differences, one-sided at the image's border); 1 where it cannot tell.
fn grazing_cos(z: &[Real], u: usize, v: usize, w: usize, h: usize, k: &Intrinsics) -> Real {
    let point = |u: usize, v: usize| {
        let zi = z[v * w + u];
        Vector3::new(
            (u as Real - k.cx) / k.fx * zi,
            (v as Real - k.cy) / k.fy * zi,
            zi,
        )
    };
    let (u0, u1) = (u.saturating_sub(1), (u + 1).min(w - 1));
    let (v0, v1) = (v.saturating_sub(1), (v + 1).min(h - 1));
    if u0 == u1 || v0 == v1 {
        return 1.0;
    }
    let along_u = point(u1, v) - point(u0, v);
    let along_v = point(u, v1) - point(u, v0);
    let (Some(normal), Some(ray)) = (
        along_u.cross(&along_v).try_normalize(1e-18),
        point(u, v).try_normalize(1e-18),
    ) else {
        return 1.0;
    };
    normal.dot(&ray).abs()
}
