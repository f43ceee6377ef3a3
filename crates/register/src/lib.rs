//! The chosen state's shape registered to the look: the model says which
//! state this is, the cloth says where its parts are.
//!
//! A prediction hangs 7 to 15 cm from the cell's cloth, so a part read off
//! it is read off the wrong place. [`register`] deforms the shape (its
//! nodes, in the world) until it fits what the cameras see, and keeps it a
//! shape the garment could hang in:
//!
//! - **data**: every measured point of the cloth (depth inside the region,
//!   a grid of about [`RegisterParams::points_per_view`] a view) pulls the
//!   model's surface point nearest it; every pixel of the region's outline
//!   pulls the model point whose image is nearest it, across the ray (a
//!   view without depth has only these);
//! - **visibility**: no model point may lie where a camera sees empty
//!   space (outside the region: it is pulled to the region's nearest pixel
//!   at its own depth), nor in front of the cloth a camera measured (it is
//!   pushed back onto the measured depth along its ray). A point behind the
//!   measured cloth may be hidden, but not farther behind it than a hanging
//!   garment's layers lie ([`RegisterParams::behind_limit_m`]);
//! - **prior**: the model's own springs with their stiffness, weaker in
//!   compression (cloth buckles and folds), and the nodes' weight, so what
//!   no camera sees hangs as the model hangs; the held points fixed at the
//!   grippers ([`Anchor`], one per holding gripper).
//!
//! It is non-rigid ICP in the local-global form of projective dynamics
//! (Bouaziz et al. 2014): each round fixes the correspondences and each
//! spring's direction, and the energy left is quadratic in the nodes, the
//! same matrix for x, y and z; a Cholesky solve of nodes × nodes gives the
//! round's shape. The correspondences' reach shrinks round by round in the second half
//! ([`RegisterParams::reach_m`]), so far points first move the shape as a
//! whole and near ones then fit it. Physics-regularised registration as in
//! Schulman et al. 2013 (tracking deformable objects with point clouds);
//! their soft CPD assignments are replaced by nearest points with a
//! shrinking reach, which the coarse model's few points make cheap.
//!
//! The result says, for every node in each view, whether the camera sees
//! it, whether cloth hides it, or whether it is out of the image
//! ([`Visibility`]), and how well each view fits ([`ViewFit`]).
//!
//! # Example
//!
//! A towel hangs flat from its first corner facing the cameras; the shape
//! to register stands 4 cm behind it, held at the same corner. The look is
//! each camera's exact depth of the towel, and the region it covers; the
//! registered towel lies on the measured cloth:
//!
//! ```
//! use drape_camera::{StereoRig, StereoRigSpec};
//! use drape_garment::{GarmentModel, GarmentSpec, Style};
//! use drape_geom::{Point2, Point3, Pose, Real, Vector3};
//! use drape_imaging::Mask;
//! use drape_register::{Anchor, RegisterParams, register};
//! use drape_robot::{DepthImage, Observation};
//!
//! let model = GarmentModel::build(&GarmentSpec::with_defaults(Style::Towel))?;
//! let top = model.nodes.iter().map(|p| p.y).fold(Real::MIN, Real::max);
//! let standing = |y: Real| -> Vec<Point3> {
//!     (model.nodes.iter()).map(|p| Point3::new(p.x, y, 1.5 - (top - p.y))).collect()
//! };
//! let (cloth, start) = (standing(0.0), standing(0.04));
//! let (centre, target) = (Point3::new(0.0, -1.6, 1.2), Point3::new(0.0, 0.0, 1.2));
//! let spec = StereoRigSpec::default();
//! let rig = StereoRig::looking_at(&spec, &centre, &target, &Vector3::z())?;
//! let (w, h) = rig.left().image_size();
//! let mut regions = Vec::new();
//! let blank = || image::RgbImage::new(w, h);
//! let mut depth = [None, None];
//! for (k, camera) in [rig.left(), rig.right()].into_iter().enumerate() {
//!     let pixels: Vec<Point2> = cloth.iter().map(|p| camera.project(p).unwrap()).collect();
//!     let z: Vec<Real> = cloth.iter().map(|p| (camera.camera_from_world() * p).z).collect();
//!     let seen = drape_imaging::rasterize(w as usize, h as usize, &pixels, &z, &model.triangles);
//!     depth[k] = Some(DepthImage::from_fn(w, h, |u, v| {
//!         image::Luma([seen.depth_at(u as usize, v as usize).map_or(f32::NAN, |d| d as f32)])
//!     }));
//!     regions.push(Mask::from_fn(w as usize, h as usize, |u, v| seen.depth_at(u, v).is_some()));
//! }
//! let look = Observation::new([blank(), blank()], rig.clone(), Pose::identity())?.with_depth(depth)?;
//! let held = [Anchor { weights: vec![(0, 1.0)], at: cloth[0] }];
//! let params = RegisterParams::default();
//! let fit = register(&look, [&regions[0], &regions[1]], &model, &start, &held, &params)?;
//! let worst = (fit.nodes.iter().zip(&cloth))
//!     .map(|(p, q)| (Point3::from(*p) - q).norm())
//!     .fold(0.0, Real::max);
//! // 4 cm off before; on the measured cloth after, within 2 cm along it.
//! assert!(worst < 0.02, "{worst} m off at worst");
//! assert!(fit.views.iter().all(|v| v.depth_rms_m.is_some_and(|rms| rms < 0.001)));
//! assert!((0..cloth.len()).all(|i| fit.seen_by_both(i)));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod observed;
pub mod surface;

use drape_camera::Camera;
use drape_garment::{GarmentModel, SpringKind};
use drape_geom::{Point2, Point3, Real, Vector3};
use drape_imaging::Mask;
use drape_physics::ambient::GRAVITY_M_S2;
use drape_robot::Observation;
use nalgebra::{DMatrix, Vector3 as V3};
use serde::Serialize;

use observed::ObservedView;
use surface::{SurfacePoint, boundary, closest_on_triangle, samples};

/// The registration's knobs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegisterParams {
    /// A spring shorter than its rest length pushes back with this share
    /// of its stiffness (see [`RegisterParams::prior_share`]).
    pub compression_share: Real,
    /// Rounds of correspondence and solve.
    pub rounds: usize,
    /// Of them, the first rounds that only turn the shape about its held
    /// point (with one gripper holding): the chosen state often hangs
    /// swung from the cloth, and a turn takes that out at once, where the
    /// deforming rounds would take many to slide the shape over.
    pub turning_rounds: usize,
    /// The reach of a correspondence in the first half of the rounds and
    /// in the last round, metres (shrinking between): a measured point
    /// farther from the model is not matched.
    pub reach_m: [Real; 2],
    /// About this many measured points a view.
    pub points_per_view: usize,
    /// The data's stiffness, summed over a view's points, N/m.
    pub data_n_m: Real,
    /// The outline's stiffness, summed over a view's outline pixels, N/m.
    pub outline_n_m: Real,
    /// The model's energy, its springs and its weight, counts this share:
    /// its rest lengths are the garment's measured sizes, a few per cent
    /// off, and the cloth seen knows better where it can see. Springs and
    /// weight scale together, so the model's own sag is kept.
    pub prior_share: Real,
    /// Each point outside the region, or in front of the measured cloth,
    /// is pulled back with this stiffness, N/m.
    pub visibility_n_m: Real,
    /// A held point's stiffness, N/m: it is as good as fixed.
    pub anchor_n_m: Real,
    /// A pull towards the last round's shape, N/m per node, which keeps a
    /// round's step short where nothing else holds a node.
    pub step_n_m: Real,
    /// A model point this much nearer than the measured depth is in front
    /// of the cloth; one this much farther is behind it, metres.
    pub depth_tolerance_m: Real,
    /// A model point may lie this far behind the measured cloth, metres,
    /// hidden by it; one farther is pulled up to this.
    pub behind_limit_m: Real,
    /// A node is classified from the depth readings within this many
    /// pixels of its image.
    pub window_px: usize,
}

impl Default for RegisterParams {
    fn default() -> Self {
        RegisterParams {
            compression_share: 0.35,
            rounds: 60,
            turning_rounds: 8,
            reach_m: [0.25, 0.05],
            points_per_view: 600,
            data_n_m: 2000.0,
            outline_n_m: 1000.0,
            prior_share: 0.03,
            visibility_n_m: 10.0,
            anchor_n_m: 1.0e5,
            step_n_m: 1.0,
            depth_tolerance_m: 0.025,
            behind_limit_m: 0.15,
            window_px: 3,
        }
    }
}

/// A held point of the model, fixed where a gripper holds it.
#[derive(Clone, Debug, PartialEq)]
pub struct Anchor {
    /// The held point as weights over the nodes (0-based), as
    /// `HoldSpec::weights` gives them.
    pub weights: Vec<(usize, Real)>,
    /// Where the gripper holds it, in the world.
    pub at: Point3,
}

/// What a camera sees of a node.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Visibility {
    /// In view and on the surface the camera sees.
    Seen,
    /// In view, behind cloth nearer the camera.
    Hidden,
    /// Outside the image.
    OutOfView,
}

/// How one view fits the registered shape.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ViewFit {
    /// The measured points of the view (0 without depth).
    pub points: usize,
    /// Their RMS distance from the registered surface, metres, each
    /// counted at most at the first round's reach; `None` without depth.
    pub depth_rms_m: Option<Real>,
    /// The share of the model's points whose image falls outside the
    /// region: 0 when the shape lies within the silhouette.
    pub outside_share: Real,
    /// The RMS distance of the region's outline pixels from the image of
    /// the nearest point of the garment's boundary, pixels.
    pub outline_rms_px: Real,
}

/// The registered shape.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Registration {
    /// The nodes in the world, metres (node k at index k − 1).
    pub nodes: Vec<Point3>,
    /// Per node, what the left and the right camera see of it.
    pub visibility: Vec<[Visibility; 2]>,
    /// How each view fits, left and right.
    pub views: [ViewFit; 2],
    /// How each view fitted the shape it started from.
    pub initial_views: [ViewFit; 2],
    /// The nodes' RMS move from the shape it started from, metres.
    pub moved_rms_m: Real,
    /// Whether any view had depth.
    pub used_depth: bool,
}

impl Registration {
    /// Node `index` (0-based).
    pub fn node(&self, index: usize) -> Point3 {
        self.nodes[index]
    }

    /// The measured points' RMS distance from the registered surface,
    /// averaged over the views with depth: how well the shape fits the
    /// cloth. `None` without depth.
    pub fn depth_residual_m(&self) -> Option<Real> {
        let rms: Vec<Real> = self.views.iter().filter_map(|v| v.depth_rms_m).collect();
        (!rms.is_empty()).then(|| rms.iter().sum::<Real>() / rms.len() as Real)
    }

    /// Whether both cameras see node `index`.
    pub fn seen_by_both(&self, index: usize) -> bool {
        self.visibility[index] == [Visibility::Seen; 2]
    }
}

/// Why a registration cannot be made.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
pub enum RegisterError {
    /// The shape does not match the model.
    #[error("the shape has {shape} nodes, the garment model {model}")]
    WrongShape {
        /// Nodes in the shape.
        shape: usize,
        /// Nodes in the model.
        model: usize,
    },
    /// A region of another size than its image.
    #[error("the {view} region is {region:?} pixels, its camera's image {image:?}")]
    RegionSize {
        /// `left` or `right`.
        view: &'static str,
        /// Its size.
        region: (usize, usize),
        /// The camera's.
        image: (u32, u32),
    },
    /// The solve broke down.
    #[error("the registration's solve broke down (the model's springs leave a node free)")]
    Singular,
}

/// One quadratic term of a round: a point of the model (`at`, weights over
/// the nodes) pulled towards `to` with `stiffness`, the energy
/// `stiffness / 2 · |Σ w x − to|²` (a spring's `at` is its two ends' difference).
struct Pull {
    at: Vec<(usize, Real)>,
    to: Vector3,
    stiffness: Real,
}

/// Registers `initial` (the chosen state's nodes placed in the world, the
/// depth mirror the estimate chose) to `look`, whose garment regions are
/// `regions` (the estimate's, left and right), with `model`'s springs and
/// weights, the held points at `anchors` (see the crate docs).
pub fn register(
    look: &Observation,
    regions: [&Mask; 2],
    model: &GarmentModel,
    initial: &[Point3],
    anchors: &[Anchor],
    params: &RegisterParams,
) -> Result<Registration, RegisterError> {
    let n = model.nodes.len();
    if initial.len() != n {
        return Err(RegisterError::WrongShape {
            shape: initial.len(),
            model: n,
        });
    }
    let cameras = [look.rig().left(), look.rig().right()];
    check_region_sizes(cameras, regions)?;
    let views: [ObservedView; 2] = std::array::from_fn(|k| {
        ObservedView::new(
            cameras[k],
            regions[k],
            look.depth()[k].as_ref(),
            params.points_per_view,
        )
    });
    let used_depth = views.iter().any(|v| !v.points.is_empty());
    let surface = samples(n, &model.triangles);
    let edge = boundary(model, 6);
    let mut x = initial.to_vec();
    for round in 0..params.rounds {
        let reach = reach_of_round(round, params);
        let mut pulls: Vec<Pull> = Vec::new();
        for view in &views {
            data_terms(view, &x, model, &edge, reach, params, &mut pulls);
            visibility_terms(view, &x, &surface, params, &mut pulls);
        }
        if round < params.turning_rounds
            && let [anchor] = anchors
        {
            turn_to_fit(&mut x, &anchor.at, &pulls);
            continue;
        }
        add_shape_terms(&mut pulls, model, &x, anchors, params);
        x = solve(n, &pulls, &gravity_force(model, params.prior_share))?;
    }
    let visibility = (0..n)
        .map(|i| [0, 1].map(|k| classify(&views[k], &x, model, i, params)))
        .collect();
    let moved_rms_m = rms_move(&x, initial);
    Ok(Registration {
        nodes: x.clone(),
        visibility,
        views: [0, 1].map(|k| fit_of(&views[k], &x, model, &surface, &edge, params)),
        initial_views: [0, 1].map(|k| fit_of(&views[k], initial, model, &surface, &edge, params)),
        moved_rms_m,
        used_depth,
    })
}

const VIEWS: [&str; 2] = ["left", "right"];

/// Refuses a region of another size than its camera's image.
fn check_region_sizes(cameras: [&Camera; 2], regions: [&Mask; 2]) -> Result<(), RegisterError> {
    for k in 0..2 {
        let image = cameras[k].image_size();
        let region = (regions[k].width(), regions[k].height());
        if region != (image.0 as usize, image.1 as usize) {
            return Err(RegisterError::RegionSize {
                view: VIEWS[k],
                region,
                image,
            });
        }
    }
    Ok(())
}

/// The data terms' reach in `round`, metres: the first of
/// [`RegisterParams::reach_m`] for the first half of the rounds, so a part
/// far off is drawn in before the near points alone fit the shape, then
/// down to the second.
fn reach_of_round(round: usize, params: &RegisterParams) -> Real {
    let t = (2.0 * round as Real / (params.rounds.max(2) - 1) as Real - 1.0).max(0.0);
    params.reach_m[0] + (params.reach_m[1] - params.reach_m[0]) * t
}

/// Adds the terms that hold the shape in a round: the model's springs, the
/// anchors, and each node's pull towards where it is (`x`), the step's.
fn add_shape_terms(
    pulls: &mut Vec<Pull>,
    model: &GarmentModel,
    x: &[Point3],
    anchors: &[Anchor],
    params: &RegisterParams,
) {
    pulls.extend(spring_terms(
        model,
        x,
        params.prior_share,
        params.compression_share,
    ));
    pulls.extend(fixed_terms(model, anchors, params));
    pulls.extend(x.iter().enumerate().map(|(i, p)| Pull {
        at: vec![(i, 1.0)],
        to: p.coords,
        stiffness: params.step_n_m,
    }));
}

/// The nodes' RMS distance from `initial` at `x`, metres.
fn rms_move(x: &[Point3], initial: &[Point3]) -> Real {
    (x.iter()
        .zip(initial)
        .map(|(a, b)| (a - b).norm_squared())
        .sum::<Real>()
        / x.len() as Real)
        .sqrt()
}

/// Gravity's force on each node, N, counted at `share`.
fn gravity_force(model: &GarmentModel, share: Real) -> Vec<Vector3> {
    model
        .node_mass_kg
        .iter()
        .map(|m| Vector3::new(0.0, 0.0, -m * GRAVITY_M_S2 * share))
        .collect()
}

/// The anchors' terms, the same every round.
fn fixed_terms(model: &GarmentModel, anchors: &[Anchor], params: &RegisterParams) -> Vec<Pull> {
    let n = model.nodes.len();
    anchors
        .iter()
        .map(|a| {
            let weights = a.weights.iter().copied().filter(|w| w.0 < n).collect();
            Pull {
                at: weights,
                to: a.at.coords,
                stiffness: params.anchor_n_m,
            }
        })
        .collect()
}

/// Each spring as projective dynamics projects it: the difference of its
/// ends towards its rest length along their present direction. In
/// compression it counts `compression_share`: a hanging garment is
/// crumpled and folded far more than the model, and springs that resisted
/// compression fully would rather keep the model spread and move it away
/// from the cameras, where it looks as small as the cloth; but a little
/// resistance keeps the nodes of a smooth stretch of cloth spread over it.
/// Bending springs only pull, at a tenth.
fn spring_terms(
    model: &GarmentModel,
    x: &[Point3],
    share: Real,
    compression_share: Real,
) -> Vec<Pull> {
    model
        .springs
        .iter()
        .filter_map(|s| {
            let d = x[s.a] - x[s.b];
            let length = d.norm();
            if length < 1e-9 {
                return None;
            }
            let compressed = length < s.rest_length_m;
            let (rest, weight) = match (s.kind, compressed) {
                (SpringKind::Bending, true) => (length, 0.0),
                (SpringKind::Bending, false) => (s.rest_length_m, 0.1 * s.stiffness_n_m),
                (_, true) => (s.rest_length_m, compression_share * s.stiffness_n_m),
                (_, false) => (s.rest_length_m, s.stiffness_n_m),
            };
            (weight > 0.0).then(|| Pull {
                at: vec![(s.a, 1.0), (s.b, -1.0)],
                to: d * (rest / length),
                stiffness: weight * share,
            })
        })
        .collect()
}

/// The model point of `x` (of `model`'s triangles) nearest `p`, as weights
/// over the nodes, and its distance.
fn nearest_on_surface(
    p: &Point3,
    x: &[Point3],
    model: &GarmentModel,
) -> Option<(Vec<(usize, Real)>, Real)> {
    let mut best: Option<(Vec<(usize, Real)>, Real)> = None;
    for t in &model.triangles {
        let w = closest_on_triangle(p, &x[t[0]], &x[t[1]], &x[t[2]]);
        let q = x[t[0]].coords * w[0] + x[t[1]].coords * w[1] + x[t[2]].coords * w[2];
        let d = (p.coords - q).norm();
        if best.as_ref().is_none_or(|b| d < b.1) {
            best = Some(((0..3).map(|k| (t[k], w[k])).collect(), d));
        }
    }
    best
}

/// The data's terms of one view: its measured points pull the surface
/// point nearest each; without depth, its outline pixels pull the model
/// point whose image is nearest each, across its ray.
fn data_terms(
    view: &ObservedView,
    x: &[Point3],
    model: &GarmentModel,
    edge: &[SurfacePoint],
    reach: Real,
    params: &RegisterParams,
    terms: &mut Vec<Pull>,
) {
    if !view.points.is_empty() {
        let weight = params.data_n_m / view.points.len() as Real;
        for p in &view.points {
            if let Some((weights, d)) = nearest_on_surface(p, x, model)
                && d <= reach
            {
                terms.push(Pull {
                    at: weights,
                    to: p.coords,
                    stiffness: weight,
                });
            }
        }
    }
    outline_terms(view, x, edge, reach, params, terms);
}

/// The outline's terms of one view: each outline pixel pulls the point of
/// the garment's boundary (`edge`) whose image is nearest it, across its
/// ray (at the point's own depth), of the boundary's points not behind the
/// measured cloth. Depth alone leaves the shape free to slide along the cloth's
/// surface; the outline pins where its edges are.
fn outline_terms(
    view: &ObservedView,
    x: &[Point3],
    edge: &[SurfacePoint],
    reach: Real,
    params: &RegisterParams,
    terms: &mut Vec<Pull>,
) {
    if view.outline.is_empty() {
        return;
    }
    // A point of the boundary behind measured cloth makes no outline: the
    // cloth in front of it does.
    let placed: Vec<(Point3, Option<Point2>)> = edge
        .iter()
        .map(|s| {
            let p = s.at(x);
            let pixel = view.camera.project(&p).filter(|q| {
                let z = (view.camera.camera_from_world() * p).z;
                let (u, v) = (q.x.round().max(0.0) as usize, q.y.round().max(0.0) as usize);
                view.depth_at(u, v)
                    .is_none_or(|d| d >= z - params.depth_tolerance_m)
            });
            (p, pixel)
        })
        .collect();
    let weight = params.outline_n_m / view.outline.len() as Real;
    for pixel in &view.outline {
        let nearest = placed
            .iter()
            .enumerate()
            .filter_map(|(i, (_, q))| q.map(|q| (i, (q - pixel).norm_squared())))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((i, _)) = nearest else { continue };
        let z = (view.camera.camera_from_world() * placed[i].0).z;
        if let Some(target) = observed::at_depth(view.camera, pixel, z)
            && (target - placed[i].0).norm() <= reach
        {
            terms.push(Pull {
                at: edge[i].weights.clone(),
                to: target.coords,
                stiffness: weight,
            });
        }
    }
}

/// The visibility's terms of one view: each model point whose image falls
/// outside the region is pulled to the region's nearest pixel at its own
/// depth; each in front of the measured cloth, back onto it along its ray.
fn visibility_terms(
    view: &ObservedView,
    x: &[Point3],
    surface: &[SurfacePoint],
    params: &RegisterParams,
    terms: &mut Vec<Pull>,
) {
    let weight = params.visibility_n_m;
    for s in surface {
        let p = s.at(x);
        let z = (view.camera.camera_from_world() * p).z;
        let Some(pixel) = view.camera.project_in_image(&p) else {
            continue;
        };
        let (u, v) = (pixel.x.round() as usize, pixel.y.round() as usize);
        if !view.region.get(u, v) {
            // A point of the garment's edge falls half the time a pixel
            // outside its own outline: only one clear of it is pulled.
            if near_region(view.region, u, v, EDGE_SLACK_PX) {
                continue;
            }
            if let Some(target) = view
                .nearest_in_region(&pixel)
                .and_then(|q| observed::at_depth(view.camera, &q, z))
            {
                terms.push(Pull {
                    at: s.weights.clone(),
                    to: target.coords,
                    stiffness: weight,
                });
            }
        } else if let Some(d) = view.depth_at(u, v) {
            let to = match z {
                z if z < d - params.depth_tolerance_m => d,
                z if z > d + params.behind_limit_m => d + params.behind_limit_m,
                _ => continue,
            };
            let p_cam = view.camera.camera_from_world() * p;
            let onto = view.camera.world_from_camera() * Point3::from(p_cam.coords * (to / z));
            terms.push(Pull {
                at: s.weights.clone(),
                to: onto.coords,
                stiffness: weight,
            });
        }
    }
}

/// How far outside the region, pixels, a point may fall unpulled.
const EDGE_SLACK_PX: usize = 2;

/// Whether `region` has a pixel within `slack` pixels of `(u, v)`.
fn near_region(region: &Mask, u: usize, v: usize, slack: usize) -> bool {
    (v.saturating_sub(slack)..=v + slack)
        .any(|y| (u.saturating_sub(slack)..=u + slack).any(|x| region.get(x, y)))
}

/// Turns `x` about `pivot` by the rotation that best takes the terms'
/// points onto their targets (weighted Kabsch, the pivot fixed).
fn turn_to_fit(x: &mut [Point3], pivot: &Point3, terms: &[Pull]) {
    let mut h = nalgebra::Matrix3::<Real>::zeros();
    for pull in terms {
        let q: Vector3 = pull.at.iter().map(|&(i, c)| x[i].coords * c).sum();
        h += (q - pivot.coords) * (pull.to - pivot.coords).transpose() * pull.stiffness;
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return;
    };
    let mut fix = nalgebra::Matrix3::<Real>::identity();
    if (v_t.transpose() * u.transpose()).determinant() < 0.0 {
        fix[(2, 2)] = -1.0;
    }
    let rotation = v_t.transpose() * fix * u.transpose();
    if !rotation.iter().all(|c| c.is_finite()) {
        return;
    }
    for p in x.iter_mut() {
        *p = pivot + rotation * (*p - pivot);
    }
}

/// The round's shape: the minimiser of the terms' sum less the work of
/// `force` (gravity), one `nodes × nodes` Cholesky solve for x, y and z.
fn solve(nodes: usize, terms: &[Pull], force: &[Vector3]) -> Result<Vec<Point3>, RegisterError> {
    let mut a = DMatrix::<Real>::zeros(nodes, nodes);
    let mut b = DMatrix::<Real>::zeros(nodes, 3);
    for (i, f) in force.iter().enumerate() {
        for c in 0..3 {
            b[(i, c)] += f[c];
        }
    }
    for pull in terms {
        for &(i, ci) in &pull.at {
            for &(j, cj) in &pull.at {
                a[(i, j)] += pull.stiffness * ci * cj;
            }
            for c in 0..3 {
                b[(i, c)] += pull.stiffness * ci * pull.to[c];
            }
        }
    }
    let solution = a.cholesky().ok_or(RegisterError::Singular)?.solve(&b);
    let x: Vec<Point3> = (0..nodes)
        .map(|i| Point3::new(solution[(i, 0)], solution[(i, 1)], solution[(i, 2)]))
        .collect();
    if x.iter().any(|p| !p.coords.iter().all(|c| c.is_finite())) {
        return Err(RegisterError::Singular);
    }
    Ok(x)
}

/// What the camera of `view` sees of node `i` of `x`: out of view outside
/// the image; else by the depth readings about its image (seen where most
/// lie at its depth, hidden where most lie nearer), and where there are
/// none, by the registered shape's own surface in front of it.
fn classify(
    view: &ObservedView,
    x: &[Point3],
    model: &GarmentModel,
    i: usize,
    params: &RegisterParams,
) -> Visibility {
    let p = x[i];
    let Some(pixel) = view.camera.project_in_image(&p) else {
        return Visibility::OutOfView;
    };
    let z = (view.camera.camera_from_world() * p).z;
    let (u0, v0) = (pixel.x.round() as i64, pixel.y.round() as i64);
    let r = params.window_px as i64;
    let (mut near, mut front) = (0usize, 0usize);
    for v in v0 - r..=v0 + r {
        for u in u0 - r..=u0 + r {
            if u < 0 || v < 0 || !view.region.get(u as usize, v as usize) {
                continue;
            }
            match view.depth_at(u as usize, v as usize) {
                Some(d) if d < z - params.depth_tolerance_m => front += 1,
                Some(d) if d <= z + params.depth_tolerance_m => near += 1,
                _ => {}
            }
        }
    }
    if near + front > 0 {
        return if front > near {
            Visibility::Hidden
        } else {
            Visibility::Seen
        };
    }
    // No reading: the registered shape's own surface, drawn in the view.
    let (w, h) = view.camera.image_size();
    let pixels: Vec<Point2> = x
        .iter()
        .map(|q| {
            view.camera
                .project(q)
                .unwrap_or(Point2::new(Real::NAN, Real::NAN))
        })
        .collect();
    let depths: Vec<Real> = x
        .iter()
        .map(|q| (view.camera.camera_from_world() * q).z)
        .collect();
    let raster =
        drape_imaging::rasterize(w as usize, h as usize, &pixels, &depths, &model.triangles);
    match raster.depth_at(u0.max(0) as usize, v0.max(0) as usize) {
        Some(d) if d < z - params.depth_tolerance_m => Visibility::Hidden,
        _ => Visibility::Seen,
    }
}

/// How the view fits the shape `x`.
fn fit_of(
    view: &ObservedView,
    x: &[Point3],
    model: &GarmentModel,
    surface: &[SurfacePoint],
    edge: &[SurfacePoint],
    params: &RegisterParams,
) -> ViewFit {
    let depth_rms_m = (!view.points.is_empty()).then(|| {
        let cap = params.reach_m[0];
        let sum: Real = view
            .points
            .iter()
            .map(|p| {
                nearest_on_surface(p, x, model)
                    .map_or(cap, |(_, d)| d.min(cap))
                    .powi(2)
            })
            .sum();
        (sum / view.points.len() as Real).sqrt()
    });
    let images: Vec<Option<Point2>> = surface
        .iter()
        .map(|s| view.camera.project(&s.at(x)))
        .collect();
    let outside = images
        .iter()
        .filter(|q| q.is_none_or(|q| !view.region.covers(q.x, q.y)))
        .count();
    let edge_images: Vec<Option<Point2>> =
        edge.iter().map(|s| view.camera.project(&s.at(x))).collect();
    let outline_sq: Real = view
        .outline
        .iter()
        .map(|o| {
            edge_images
                .iter()
                .flatten()
                .map(|q| (q - o).norm_squared())
                .fold(Real::INFINITY, Real::min)
        })
        .filter(|d| d.is_finite())
        .sum();
    ViewFit {
        points: view.points.len(),
        depth_rms_m,
        outside_share: outside as Real / surface.len().max(1) as Real,
        outline_rms_px: (outline_sq / view.outline.len().max(1) as Real).sqrt(),
    }
}

/// The unit normal of the measured cloth about `point` (the least-squares
/// plane of the measured points within `radius_m`, facing `towards`), with
/// `point` moved onto that plane, and the points' RMS distance from it;
/// `None` where fewer than six points lie that near.
pub fn observed_plane(
    points: &[Point3],
    point: &Point3,
    radius_m: Real,
    towards: &Point3,
) -> Option<(Point3, Vector3, Real)> {
    let near: Vec<&Point3> = points
        .iter()
        .filter(|p| (*p - point).norm() <= radius_m)
        .collect();
    if near.len() < 6 {
        return None;
    }
    let centre = near.iter().map(|p| p.coords).sum::<Vector3>() / near.len() as Real;
    let mut cov = nalgebra::Matrix3::<Real>::zeros();
    for p in &near {
        let d = p.coords - centre;
        cov += d * d.transpose();
    }
    let eigen = cov.symmetric_eigen();
    let k = (0..3)
        .min_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]))
        .unwrap_or(0);
    let mut normal: V3<Real> = eigen.eigenvectors.column(k).into_owned();
    if normal.dot(&(towards.coords - centre)) < 0.0 {
        normal = -normal;
    }
    let onto = point - normal * normal.dot(&(point.coords - centre));
    let rms = (eigen.eigenvalues[k].max(0.0) / near.len() as Real).sqrt();
    Some((onto, normal, rms))
}

/// The measured cloth's points of both views of `look` in its `regions`,
/// about `per_view` a view: what [`observed_plane`] fits.
pub fn observed_points(look: &Observation, regions: [&Mask; 2], per_view: usize) -> Vec<Point3> {
    let cameras = [look.rig().left(), look.rig().right()];
    (0..2)
        .flat_map(|k| {
            ObservedView::new(cameras[k], regions[k], look.depth()[k].as_ref(), per_view).points
        })
        .collect()
}
