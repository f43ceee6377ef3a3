//! The cell's camera images: z-buffered triangles with Lambert shading.
//!
//! Each view rasterises the cloth mesh and the grippers' meshes together
//! through the camera (`drape_imaging::rasterize_into`, perspective-correct,
//! nearest depth wins), so the grippers occlude the cloth and vice versa.
//! Each covered pixel is shaded with Lambert's law on the interpolated
//! vertex normal `n` (two-sided: cloth has no inside) and a directional
//! light `l` plus ambient light:
//!
//! `I = albedo · (ambient + (1 − ambient) · |n · l|)`.
//!
//! The garment has one uniform albedo, the gripper another, the background a
//! third (plain, a seeded texture, or seeded clutter: discs and boxes of
//! other colours). Sensor noise is zero-mean Gaussian per channel from a
//! `rand_pcg::Pcg64` seeded by the caller, so the same seed gives the same
//! bytes. Besides the RGB image, every view keeps the exact garment mask
//! (pixels whose nearest surface is cloth) and the camera-frame depth of
//! the nearest surface, the truth for tests and benchmarks, and, when
//! [`RenderParams::depth`] asks for it, what a depth camera makes of that
//! depth ([`crate::depth`], drawn from a generator of its own after the
//! image, so the image is the same with or without it).
//!
//! Image layout: row-major RGB bytes, pixel `(u, v)` at `3 (v · width + u)`,
//! `u` right and `v` down with the top-left pixel's centre at (0, 0), as in
//! the camera crate.

use drape_camera::Camera;
use drape_geom::{Point2, Point3, Pose, Real, Vector3};
use drape_imaging::{Mask, NO_TRIANGLE, Raster, rasterize_into};
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;

use crate::depth::{DepthSensorParams, SensorDepth};

/// What lies behind the garment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Background {
    /// One colour (the default).
    #[default]
    Plain,
    /// The background colour modulated by a seeded wood-grain-like texture.
    Textured,
    /// A plain background with seeded discs and boxes of other colours.
    Cluttered,
}

impl std::str::FromStr for Background {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "plain" => Ok(Background::Plain),
            "textured" => Ok(Background::Textured),
            "cluttered" => Ok(Background::Cluttered),
            _ => Err(format!(
                "unknown background {s:?}; expected plain, textured or cluttered"
            )),
        }
    }
}

/// How to render (plain data; defaults are the default cell).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderParams {
    /// Garment albedo, sRGB bytes. Default a mid blue (a common pullover
    /// colour, far in hue from the background).
    pub garment_rgb: [u8; 3],
    /// Gripper albedo. Default dark grey.
    pub gripper_rgb: [u8; 3],
    /// Background colour. Default a light warm grey (a lab wall).
    pub background_rgb: [u8; 3],
    /// The background's kind.
    pub background: Background,
    /// Direction *towards* the light, world frame (normalised when used).
    /// Default from above, in front and to the side.
    pub light_in_world: Vector3,
    /// Ambient fraction of the light, 0..1. Default 0.35.
    pub ambient: Real,
    /// Standard deviation of the sensor noise, in 8-bit grey levels.
    /// Default 3 (a decent industrial camera in lab light).
    pub noise_sigma: Real,
    /// The depth camera beside each colour camera (aligned with it pixel
    /// for pixel); `None` renders no sensor depth. Default the ZED 2i /
    /// RealSense class of [`DepthSensorParams::default`].
    pub depth: Option<DepthSensorParams>,
}

impl Default for RenderParams {
    fn default() -> Self {
        RenderParams {
            garment_rgb: [40, 90, 170],
            gripper_rgb: [60, 60, 64],
            background_rgb: [205, 200, 190],
            background: Background::Plain,
            light_in_world: Vector3::new(0.4, 0.8, 1.0),
            ambient: 0.35,
            noise_sigma: 3.0,
            depth: Some(DepthSensorParams::default()),
        }
    }
}

/// A triangle mesh in the world, with one albedo.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// Vertex positions, world frame, metres.
    pub vertices: Vec<Point3>,
    /// Triangles (vertex index triples).
    pub triangles: Vec<[usize; 3]>,
}

/// One rendered camera view.
#[derive(Clone, Debug)]
pub struct View {
    /// Image width, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
    /// RGB bytes, row-major.
    pub rgb: Vec<u8>,
    /// Pixels whose nearest surface is the garment.
    pub garment_mask: Mask,
    /// Camera-frame depth (metres along the optical axis) of the nearest
    /// surface per pixel, row-major, NaN where only background is seen (as
    /// in a sensor's [`drape_robot::DepthImage`]): the truth.
    pub depth_m: Vec<Real>,
    /// What the depth camera beside this one measured ([`crate::depth`]),
    /// when the rendering asked for it.
    pub sensor_depth: Option<SensorDepth>,
}

impl View {
    /// The exact depth at pixel `(u, v)`, `None` outside the image or where
    /// only background is seen.
    pub fn depth_at(&self, u: usize, v: usize) -> Option<Real> {
        let inside = u < self.width && v < self.height;
        inside
            .then(|| self.depth_m[v * self.width + u])
            .filter(|d| !d.is_nan())
    }
}

impl View {
    /// The view's colour image.
    pub fn rgb_image(&self) -> image::RgbImage {
        image::RgbImage::from_raw(self.width as u32, self.height as u32, self.rgb.clone())
            .expect("a view holds width × height × 3 bytes")
    }
}

/// Area-weighted vertex normals of a mesh (unit, or zero for an isolated
/// vertex).
pub fn vertex_normals(x: &[Point3], triangles: &[[usize; 3]]) -> Vec<Vector3> {
    let mut n = vec![Vector3::zeros(); x.len()];
    for t in triangles {
        let face = (x[t[1]] - x[t[0]]).cross(&(x[t[2]] - x[t[0]]));
        for &v in t {
            n[v] += face;
        }
    }
    n.iter()
        .map(|v| v.try_normalize(1e-18).unwrap_or_else(Vector3::zeros))
        .collect()
}

/// The mesh of a parallel gripper at `world_from_grip`: a palm box behind
/// the grasp point (grip −Z) and two finger pads on either side of the
/// cloth (grip ±Y), jaws closed on the cloth.
pub fn gripper_surface(world_from_grip: &Pose) -> Surface {
    // (centre, half extents) of each box, grip frame, metres.
    let boxes = [
        (
            Vector3::new(0.0, 0.0, -0.09),
            Vector3::new(0.03, 0.025, 0.06),
        ),
        (
            Vector3::new(0.0, 0.008, 0.0),
            Vector3::new(0.015, 0.004, 0.03),
        ),
        (
            Vector3::new(0.0, -0.008, 0.0),
            Vector3::new(0.015, 0.004, 0.03),
        ),
    ];
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for (centre, half) in boxes {
        let base = vertices.len();
        for k in 0..8 {
            let s = Vector3::new(
                if k & 1 == 0 { -1.0 } else { 1.0 },
                if k & 2 == 0 { -1.0 } else { 1.0 },
                if k & 4 == 0 { -1.0 } else { 1.0 },
            );
            vertices.push(world_from_grip * Point3::from(centre + half.component_mul(&s)));
        }
        // Six faces, two triangles each (corner k has bits x, y, z).
        for quad in [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ] {
            triangles.push([base + quad[0], base + quad[1], base + quad[2]]);
            triangles.push([base + quad[0], base + quad[2], base + quad[3]]);
        }
    }
    Surface {
        vertices,
        triangles,
    }
}

/// Renders the garment (`cloth`) and the grippers through `camera`, with
/// sensor noise and background drawn from `seed`; no sensor depth (a rig's
/// views get theirs from [`crate::scene::render_world`], which knows the
/// baseline).
pub fn render_view(
    camera: &Camera,
    cloth: &Surface,
    grippers: &[Surface],
    params: &RenderParams,
    seed: u64,
) -> View {
    let (w, h) = camera.image_size();
    let (w, h) = (w as usize, h as usize);
    let (x, triangles) = combined_mesh(cloth, grippers);
    let n_cloth = cloth.triangles.len();
    let (pixels, depth) = project_vertices(camera, &x);
    let mut raster = Raster::new(w, h);
    rasterize_into(&mut raster, &pixels, &depth, &triangles);
    let normals = vertex_normals(&x, &triangles);
    let light = params
        .light_in_world
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::z);
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut rgb = background(w, h, params, &mut rng);
    let mut garment_mask = Mask::new(w, h);
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            let t = raster.triangle[i];
            if t == NO_TRIANGLE {
                continue;
            }
            let t = t as usize;
            let tri = triangles[t];
            let [b1, b2] = raster.barycentric[i].map(Real::from);
            let n = normals[tri[0]] * (1.0 - b1 - b2) + normals[tri[1]] * b1 + normals[tri[2]] * b2;
            let cos = n.try_normalize(1e-12).map_or(1.0, |n| n.dot(&light).abs());
            let shade = params.ambient + (1.0 - params.ambient) * cos;
            let albedo = if t < n_cloth {
                garment_mask.set(u, v, true);
                params.garment_rgb
            } else {
                params.gripper_rgb
            };
            for c in 0..3 {
                rgb[3 * i + c] = albedo[c] as Real * shade;
            }
        }
    }
    // Noise after shading, like a sensor; quantise to bytes.
    let noise = Normal::new(0.0, params.noise_sigma.max(0.0)).expect("sigma is finite and ≥ 0");
    let bytes = rgb
        .iter()
        .map(|&c| (c + noise.sample(&mut rng)).round().clamp(0.0, 255.0) as u8)
        .collect();
    View {
        width: w,
        height: h,
        rgb: bytes,
        garment_mask,
        // The z-buffer starts at +∞; a pixel it never covered has no
        // surface, which depth images write as NaN.
        depth_m: (raster.depth.into_iter())
            .map(|d| if d == Real::INFINITY { Real::NAN } else { d })
            .collect(),
        sensor_depth: None,
    }
}

/// One mesh of the cloth and the grippers: the cloth's triangles first,
/// then each gripper's.
fn combined_mesh(cloth: &Surface, grippers: &[Surface]) -> (Vec<Point3>, Vec<[usize; 3]>) {
    let mut x: Vec<Point3> = cloth.vertices.clone();
    let mut triangles = cloth.triangles.clone();
    for g in grippers {
        let base = x.len();
        x.extend_from_slice(&g.vertices);
        triangles.extend(g.triangles.iter().map(|t| t.map(|v| v + base)));
    }
    (x, triangles)
}

/// Each vertex's pixel in `camera` (NaN where it cannot be projected) and
/// its camera-frame depth.
fn project_vertices(camera: &Camera, x: &[Point3]) -> (Vec<Point2>, Vec<Real>) {
    let camera_from_world = camera.camera_from_world();
    let mut pixels = Vec::with_capacity(x.len());
    let mut depth = Vec::with_capacity(x.len());
    for p in x {
        let p_in_camera = camera_from_world * p;
        depth.push(p_in_camera.z);
        pixels.push(
            camera
                .project_from_camera_frame(&p_in_camera)
                .unwrap_or(Point2::new(Real::NAN, Real::NAN)),
        );
    }
    (pixels, depth)
}

/// The background as linear-in-bytes floats (`3 · w · h`).
fn background(w: usize, h: usize, params: &RenderParams, rng: &mut Pcg64) -> Vec<Real> {
    let base = params.background_rgb.map(Real::from);
    let mut rgb: Vec<Real> = (0..w * h).flat_map(|_| base).collect();
    match params.background {
        Background::Plain => {}
        Background::Textured => {
            // Grain: a few sinusoids of random frequency and phase, warped.
            let waves: Vec<(Real, Real, Real)> = (0..4)
                .map(|_| {
                    (
                        rng.random_range(0.01..0.06),
                        rng.random_range(0.0..std::f64::consts::TAU),
                        rng.random_range(0.002..0.01),
                    )
                })
                .collect();
            for v in 0..h {
                for u in 0..w {
                    let (uf, vf) = (u as Real, v as Real);
                    let g: Real = waves
                        .iter()
                        .map(|&(f, phase, warp)| (f * uf + phase + (warp * vf).sin() * 8.0).sin())
                        .sum::<Real>()
                        / waves.len() as Real;
                    let scale = 1.0 + 0.12 * g;
                    for c in 0..3 {
                        rgb[3 * (v * w + u) + c] *= scale;
                    }
                }
            }
        }
        Background::Cluttered => {
            // Objects whose hue is far from the garment's: reds, greens,
            // yellows, browns, greys.
            let palette = [
                [180.0, 60.0, 50.0],
                [70.0, 140.0, 70.0],
                [210.0, 180.0, 60.0],
                [120.0, 85.0, 60.0],
                [150.0, 150.0, 150.0],
            ];
            let (wf, hf) = (w as Real, h as Real);
            for _ in 0..8 {
                let colour = palette[rng.random_range(0..palette.len())];
                let (cu, cv) = (rng.random_range(0.0..wf), rng.random_range(0.0..hf));
                let r = rng.random_range(0.04..0.12) * wf;
                let disc = rng.random_bool(0.5);
                for v in 0..h {
                    for u in 0..w {
                        let (du, dv) = (u as Real - cu, v as Real - cv);
                        let inside = if disc {
                            du * du + dv * dv <= r * r
                        } else {
                            du.abs() <= r && dv.abs() <= 0.6 * r
                        };
                        if inside {
                            rgb[3 * (v * w + u)..3 * (v * w + u) + 3].copy_from_slice(&colour);
                        }
                    }
                }
            }
        }
    }
    rgb
}
