//! A scene: the garment held by the first gripper, seen by the stereo cell,
//! with the ground truth the benchmarks score against.
//!
//! # The stereo cell
//!
//! The paper views the hanging garment along the grip plane's normal. The
//! rig (`drape_camera::StereoRig::looking_at`, a rectified pair) sits on the
//! front side of the cloth, `distance_m` from the held point along the grip
//! +Y (the front-face normal), lowered by `drop_m` so that the garment,
//! which hangs below the held point, is centred; its optical axes are
//! horizontal and point along −Y of the grip (the view direction), image
//! "up" is world +Z. The rig is as close as keeps the whole garment in both
//! images at any hold: centred 0.72 m below the held point (the middle of
//! the longest hanging shape) and 2.0 m away, the default 60° horizontal
//! field of view at 640×480 (47° vertical) covers, in the plane of the held
//! point, 0.15 m above to 1.59 m below it and ±1.15 m sideways. An adult
//! pullover held at a cuff hangs ~1.45 m (its lowest vertex left the frame
//! at 1.9 m / 0.65 m), so this is the closest fixed placement; the tests
//! check every vertex of the hem corner, shoulder and cuff holds. The
//! garment is 1.2× larger in the image than at the former 2.4 m.
//!
//! # What a user knows
//!
//! The garment file of a scene holds the style and the true sizes each
//! multiplied by `1 + e`, `e` uniform in ±`size_error` (default 3 %) from
//! the seed: a tape measure's reading, not the truth.
//!
//! # Truth
//!
//! For the held point: its spec, the nearest coarse node (in the flat
//! layout) and that distance, and the gripper's world position. For every
//! named part (a node on the outline): its world position, the cloth normal
//! there (area-weighted vertex normal, front-face side), the edge tangent
//! (the mean of the unit directions of the two boundary edges at the node,
//! along the outline's counter-clockwise order), the into-cloth direction
//! (`normal × tangent`, in the tangent plane, perpendicular to the edge,
//! signed to point towards the cloth's interior), and whether each camera
//! sees it (inside the image and not occluded: the rendered depth at its
//! pixel is within 1.5 cm of its own). And every coarse node's world
//! position (`nodes`, node 1 first), against which a predicted shape's
//! fidelity is measured.

use drape_camera::{CameraError, StereoRig, StereoRigSpec};
use drape_garment::{GarmentSpec, HoldSpec};
use drape_geom::{NodeId, Point2, Point3, Pose, Real, Vector3};

use crate::cell::{Cell, turn_about_grip};
use crate::depth::{depth_seed, sensor_depth};
use crate::render::{RenderParams, Surface, View, gripper_surface, render_view};
use crate::{Hand, World, WorldError, WorldParams};

/// How to make a scene (plain data; defaults are the default cell).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneParams {
    /// The world (mesh, physics, actions).
    pub world: WorldParams,
    /// The stereo rig (image size, field of view, baseline, distortion).
    pub rig: StereoRigSpec,
    /// Distance from the held point to the rig along the grip normal,
    /// metres. Default 2.0 m (see the module docs).
    pub distance_m: Real,
    /// How far below the held point the rig centre sits, metres. Default
    /// 0.72 m: the middle of the longest hanging shape (a cuff hold).
    pub drop_m: Real,
    /// Rendering.
    pub render: RenderParams,
    /// Relative error of the sizes written to the scene's garment file.
    /// Default 0.03.
    pub size_error: Real,
}

impl Default for SceneParams {
    fn default() -> Self {
        SceneParams {
            world: WorldParams::default(),
            rig: StereoRigSpec::default(),
            distance_m: 2.0,
            drop_m: 0.72,
            render: RenderParams::default(),
            size_error: 0.03,
        }
    }
}

/// The truth about the held point.
#[derive(Clone, Debug, PartialEq)]
pub struct HeldTruth {
    /// The hold as asked (`node:N`, `mid:N-M`, `uv:U,V`).
    pub spec: HoldSpec,
    /// The coarse node nearest to the held point in the flat layout.
    pub nearest_node: NodeId,
    /// Its layout distance, metres.
    pub distance_m: Real,
    /// The held point in the world (the first gripper's origin), metres.
    pub world: Point3,
    /// The layers between the jaws: the front, and the back too where the
    /// jaws take a seam ([`crate::DenseMesh::layers`]; a sheet is all front).
    pub layers: Vec<crate::Panel>,
}

/// The truth about a point of the cloth where a gripper may take it.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceTruth {
    /// Position, world frame, metres.
    pub world: Point3,
    /// Unit cloth normal (front-face side), world frame.
    pub normal: Vector3,
    /// Unit tangent of the edge a gripper takes it across, world frame:
    /// for a part, along its grasp edge ([`drape_garment::GarmentModel::grasp_edge`],
    /// the shoulder line for a shoulder); at the lowest point, along the
    /// bottom edge.
    pub edge_tangent: Vector3,
    /// Unit into-cloth direction, perpendicular to the edge and the normal,
    /// world frame: the approach a grasp should take.
    pub into_cloth: Vector3,
    /// Whether the left and the right camera see it.
    pub visible: [bool; 2],
}

/// The truth about one named part.
#[derive(Clone, Debug, PartialEq)]
pub struct PartTruth {
    /// The part's name (`left_shoulder`).
    pub name: String,
    /// Its node.
    pub node: NodeId,
    /// Where it is and how a gripper takes it.
    pub surface: SurfaceTruth,
}

/// A scene's ground truth (for the benchmark only; the vision module never
/// reads it).
#[derive(Clone, Debug, PartialEq)]
pub struct SceneTruth {
    /// The held point.
    pub held: HeldTruth,
    /// Every named part, in the garment's part order.
    pub parts: Vec<PartTruth>,
    /// The cloth's lowest point (its into-cloth direction is up, along the
    /// cloth).
    pub lowest: SurfaceTruth,
    /// Every coarse node's place on the dense cloth, world frame, metres
    /// (node k at index k − 1): what a predicted shape is compared with.
    pub nodes: Vec<Point3>,
    /// How the garment lay on the table before the hold (`None`: flat).
    pub ruffle: Option<crate::Ruffle>,
    /// How high the cloth's lowest point is above the table, metres; at
    /// most [`TABLE_CONTACT_M`] when it touches the table.
    pub lowest_above_table_m: Real,
    /// Whether the garment touches the table: then it does not hang freely
    /// from the gripper (one longer than the lift's height, say), and its
    /// shape is not a hanging one.
    pub touches_table: bool,
    /// How the garment was made: [`crate::Build::Sewn`] when its mesh has
    /// two panels (a towel asked to be sewn has no seams and is a sheet).
    pub build: crate::Build,
}

/// The height of the cloth's lowest point above the table, metres, at or
/// below which the garment touches it: the table's contact is a stiff
/// spring, so cloth resting on it sinks a little below its surface, and
/// cloth hanging free clears it by the lift's clearance (10 cm).
pub const TABLE_CONTACT_M: Real = 0.005;

/// A rendered scene.
pub struct Scene {
    /// The world after the hold.
    pub world: World,
    /// The stereo rig.
    pub rig: StereoRig,
    /// The first gripper's pose.
    pub world_from_grip: Pose,
    /// What a user would know of the garment (sizes perturbed by the seed).
    pub garment_known: GarmentSpec,
    /// The left and right views.
    pub views: [View; 2],
    /// The truth.
    pub truth: SceneTruth,
    /// The hold's diagnostics.
    pub hold: crate::HoldReport,
}

/// The rig of the default cell for a first gripper at `world_from_grip`
/// (see the module docs).
pub fn rig_for_grip(
    params: &SceneParams,
    world_from_grip: &Pose,
) -> Result<StereoRig, CameraError> {
    let held = Point3::from(world_from_grip.translation.vector);
    let normal = world_from_grip.rotation * Vector3::y();
    let horizontal = Vector3::new(normal.x, normal.y, 0.0)
        .try_normalize(1e-9)
        .unwrap_or_else(Vector3::y);
    let centre = held + horizontal * params.distance_m - Vector3::z() * params.drop_m;
    let target = centre - horizontal * params.distance_m;
    StereoRig::looking_at(&params.rig, &centre, &target, &Vector3::z())
}

/// Builds the world, holds the garment at `hold`, places the rig, renders
/// both views and collects the truth: the first look of a [`Cell`] set up
/// with these inputs. The same inputs and seed give the same scene, byte
/// for byte.
pub fn make_scene(
    spec: &GarmentSpec,
    hold: HoldSpec,
    params: &SceneParams,
    seed: u64,
) -> Result<Scene, WorldError> {
    let mut cell = Cell::hold(spec, hold, params, seed)?;
    let views = cell.observe_views();
    let truth = cell.truth_in(&views);
    let world_from_grip = cell
        .world_from_grip(Hand::First)
        .ok_or(WorldError::NotHolding("first"))?;
    let garment_known = spec
        .perturbed(params.size_error, seed)
        .map_err(|e| WorldError::Hold(e.to_string()))?;
    let (world, rig, report) = cell.into_parts();
    Ok(Scene {
        world,
        rig,
        world_from_grip,
        garment_known,
        views,
        truth,
        hold: report,
    })
}

/// The turn of the further look that `drape bench paper` takes: the
/// garment turned by 45° clockwise seen from above. Probed on the
/// benchmark's scenes with the cloth prediction model (the rig turned the
/// other way, which sees the same silhouettes under other lighting), stiff:
/// the posterior's best hold was right for 45 of 59 with the first look
/// alone; with a second look, the view turned by 90°: 47, by 45°: 52, both
/// further looks: 52; soft: 38 alone, then 40, 41 and 43.
pub const LOOK_TURN_DEG: Real = -45.0;

/// The sensor-noise seed of look `number` (2 for the first further look) of
/// a scene made with `scene_seed`.
pub fn look_seed(scene_seed: u64, number: usize) -> u64 {
    scene_seed.wrapping_add(7777_u64.wrapping_mul(number as u64))
}

/// A further look at a scene's garment: another stereo pair, after the
/// first gripper has turned the garment about the vertical.
pub struct Look {
    /// The turn, radians, counter-clockwise seen from above.
    pub turn_rad: Real,
    /// The rig (the scene's: the cell's camera does not move).
    pub rig: StereoRig,
    /// The first gripper's pose after the turn.
    pub world_from_grip: Pose,
    /// The left and right views.
    pub views: [View; 2],
}

/// The scene as its rig sees it after the first gripper turned the garment
/// by `turn_rad` about the vertical through the held point (noise seeds
/// derived from `seed`): what [`Cell::observe`] sees after
/// [`Cell::turn_first_gripper`]. The whole cell is turned rigidly, cloth and
/// grippers: once the swing has died down, a garment hanging from one point
/// hangs the same in the grip frame whichever way the gripper faces, since
/// gravity is the same about the vertical. The cloth is not settled again.
///
/// The scene's world is borrowed, so it is turned here in the rendering
/// only, by the same motion ([`turn_about_grip`]) that the cell applies to
/// its world: the images are the cell's, byte for byte.
pub fn turned_look(scene: &Scene, params: &RenderParams, turn_rad: Real, seed: u64) -> Look {
    let turn = turn_about_grip(&scene.world_from_grip, turn_rad);
    Look {
        turn_rad,
        rig: scene.rig.clone(),
        world_from_grip: turn * scene.world_from_grip,
        views: render_moved(&scene.world, &turn, &scene.rig, params, seed),
    }
}

/// Renders the world's cloth and holding grippers in both cameras of `rig`
/// (noise seeds derived from `seed`, different per camera).
pub fn render_world(world: &World, rig: &StereoRig, params: &RenderParams, seed: u64) -> [View; 2] {
    let (vertices, triangles) = world.mesh.panels_apart(&world.sim.x);
    let cloth = Surface {
        vertices,
        triangles,
    };
    let grippers = holding_grippers(world, &Pose::identity());
    render_surfaces(&cloth, &grippers, rig, params, seed)
}

/// Renders the world's cloth and holding grippers as if moved rigidly by
/// `moved` ([`World::move_rigidly`]), in both cameras of `rig`.
fn render_moved(
    world: &World,
    moved: &Pose,
    rig: &StereoRig,
    params: &RenderParams,
    seed: u64,
) -> [View; 2] {
    let x: Vec<Point3> = world.sim.x.iter().map(|p| moved * p).collect();
    let (vertices, triangles) = world.mesh.panels_apart(&x);
    let cloth = Surface {
        vertices,
        triangles,
    };
    let grippers = holding_grippers(world, moved);
    render_surfaces(&cloth, &grippers, rig, params, seed)
}

/// The surfaces of the holding grippers, each placed at `moved` times its pose.
fn holding_grippers(world: &World, moved: &Pose) -> Vec<Surface> {
    [world.first.as_ref(), world.second.as_ref()]
        .into_iter()
        .flatten()
        .map(|g| gripper_surface(&(moved * g.world_from_grip)))
        .collect()
}

/// Renders a cloth and grippers in both cameras of `rig`, and when
/// `params.depth` asks for it each camera's sensor depth, from the rig's
/// baseline and a generator of its own ([`depth_seed`] of the camera's).
fn render_surfaces(
    cloth: &Surface,
    grippers: &[Surface],
    rig: &StereoRig,
    params: &RenderParams,
    seed: u64,
) -> [View; 2] {
    [rig.left(), rig.right()].map(|camera| {
        let camera_seed = seed
            .wrapping_mul(2)
            .wrapping_add(u64::from(camera == rig.right()));
        let mut view = render_view(camera, cloth, grippers, params, camera_seed);
        view.sensor_depth = params.depth.map(|depth| {
            sensor_depth(
                &view.depth_m,
                camera.intrinsics(),
                rig.baseline_m(),
                &depth,
                depth_seed(camera_seed),
            )
        });
        view
    })
}

/// The truth about `world` held at `hold`, each part's visibility judged in
/// `views` of `rig`.
pub(crate) fn scene_truth(
    world: &World,
    hold: HoldSpec,
    report: &crate::HoldReport,
    rig: &StereoRig,
    views: &[View; 2],
) -> SceneTruth {
    let g = &world.garment;
    let (nearest, distance) = nearest_node(&g.nodes, &report.held_uv);
    let held_world = world.first.as_ref().map_or(Point3::origin(), |grip| {
        Point3::from(grip.world_from_grip.translation.vector)
    });
    let x = &world.sim.x;
    let normals = world.mesh.normals(x);
    let boundary = boundary_neighbours(world.mesh.front_triangles(), x.len());
    let visible = |p: &Point3| visible_in_views(p, rig, views);
    let parts = g
        .parts
        .iter()
        .map(|part| {
            let v = world.mesh.node_vertex[part.node.index()];
            let (edge_tangent, into_cloth) =
                grasp_directions(world, part.node, &normals[v], &boundary);
            PartTruth {
                name: part.name.clone(),
                node: part.node,
                surface: SurfaceTruth {
                    world: x[v],
                    normal: normals[v],
                    edge_tangent,
                    into_cloth,
                    visible: visible(&x[v]),
                },
            }
        })
        .collect();
    let lowest = (0..x.len())
        .min_by(|&a, &b| x[a].z.total_cmp(&x[b].z))
        .expect("a garment has vertices");
    SceneTruth {
        held: HeldTruth {
            spec: hold,
            nearest_node: NodeId::from_index(nearest),
            distance_m: distance,
            world: held_world,
            layers: world.mesh.layers(&report.jaw_vertices),
        },
        parts,
        lowest: lowest_truth(x[lowest], normals[lowest], visible(&x[lowest])),
        nodes: world.mesh.node_vertex.iter().map(|&v| x[v]).collect(),
        ruffle: world.params().ruffle,
        lowest_above_table_m: x[lowest].z - world.params().table_z_m,
        touches_table: x[lowest].z - world.params().table_z_m <= TABLE_CONTACT_M,
        build: match world.mesh.is_sewn() {
            true => crate::Build::Sewn,
            false => crate::Build::Sheet,
        },
    }
}

/// The index of the flat-layout node nearest `held_uv`, and its distance
/// (the first of equals).
fn nearest_node(nodes: &[Point2], held_uv: &Point2) -> (usize, Real) {
    nodes
        .iter()
        .enumerate()
        .map(|(k, p)| (k, (p - held_uv).norm()))
        .fold((0, Real::MAX), |a, b| if b.1 < a.1 { b } else { a })
}

/// Whether the left and the right camera of `rig` see `p`: it projects into
/// the image and is no more than 1.5 cm behind the rendered depth there.
fn visible_in_views(p: &Point3, rig: &StereoRig, views: &[View; 2]) -> [bool; 2] {
    [0, 1].map(|k| {
        let camera = if k == 0 { rig.left() } else { rig.right() };
        let view = &views[k];
        let depth = (camera.camera_from_world() * p).z;
        camera.project_in_image(p).is_some_and(|px| {
            let (u, vv) = (px.x.round() as usize, px.y.round() as usize);
            // Where only background is seen, nothing hides the point.
            u < view.width
                && vv < view.height
                && view.depth_at(u, vv).is_none_or(|d| d > depth - 0.015)
        })
    })
}

/// The truth at the lowest vertex (at `world`, its normal `normal`): its
/// into-cloth direction is up along the cloth, its edge along the bottom.
fn lowest_truth(world: Point3, normal: Vector3, visible: [bool; 2]) -> SurfaceTruth {
    let into_cloth = (Vector3::z() - normal * normal.z)
        .try_normalize(1e-9)
        .unwrap_or_else(Vector3::z);
    SurfaceTruth {
        world,
        normal,
        edge_tangent: into_cloth.cross(&normal),
        into_cloth,
        visible,
    }
}

/// How far along its grasp edge a part's edge tangent is measured, flat
/// metres: a few dense edges, so that one vertex's placement does not set it.
const EDGE_TANGENT_REACH_M: Real = 0.02;

/// The edge tangent and into-cloth direction at the vertex `v` of the part at `node`: the
/// tangent from `v` to the boundary vertex `EDGE_TANGENT_REACH_M` along its
/// grasp edge, and the direction perpendicular to it and the normal on the
/// side of the cloth the flat layout's into-cloth direction points to.
fn grasp_directions(
    world: &World,
    node: drape_geom::NodeId,
    normal: &Vector3,
    boundary: &[Option<(usize, usize)>],
) -> (Vector3, Vector3) {
    let (x, uv) = (&world.sim.x, &world.mesh.uv);
    let v = world.mesh.node_vertex[node.index()];
    let edge = world.garment.grasp_edge(node);
    let (Some(edge), Some((prev, next))) = (edge, boundary[v]) else {
        let tangent = normal
            .cross(&Vector3::z())
            .try_normalize(1e-12)
            .unwrap_or_else(Vector3::x);
        return (tangent, tangent.cross(normal));
    };
    let forward = (uv[next] - uv[v]).dot(&edge.along) > (uv[prev] - uv[v]).dot(&edge.along);
    let mut end = v;
    while (uv[end] - uv[v]).norm() < EDGE_TANGENT_REACH_M {
        let Some((p, n)) = boundary[end] else { break };
        end = if forward { n } else { p };
        if end == v {
            break;
        }
    }
    let tangent = (x[end] - x[v])
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::x);
    let mut into = normal
        .cross(&tangent)
        .try_normalize(1e-12)
        .unwrap_or_else(Vector3::zeros);
    // The cloth's side: towards the vertex nearest a point just inside along
    // the layout's into-cloth direction.
    let inside = uv[v] + edge.into * EDGE_TANGENT_REACH_M;
    let w = (0..uv.len())
        .min_by(|&a, &b| (uv[a] - inside).norm().total_cmp(&(uv[b] - inside).norm()))
        .unwrap_or(v);
    if into.dot(&(x[w] - x[v])) < 0.0 {
        into = -into;
    }
    (tangent, into)
}

/// A point of the garment's outline on the cloth, for a test rig that
/// places a gripper a known distance from a part.
#[derive(Clone, Debug, PartialEq)]
pub struct OutlinePoint {
    /// The dense mesh's boundary vertex.
    pub vertex: usize,
    /// How far along the flat outline from the start it lies, metres.
    pub along_m: Real,
    /// Where it is and how a gripper takes it (across the outline there).
    pub world: Point3,
    /// Unit cloth normal (front-face side), world frame.
    pub normal: Vector3,
    /// Unit direction into the cloth, perpendicular to the outline and the
    /// normal, world frame.
    pub into_cloth: Vector3,
}

/// The boundary vertex at least `along_m` along the flat garment's outline
/// from `node`'s vertex (counter-clockwise for positive, clockwise for
/// negative), as the cloth of `world` has it now. `None` when the node is
/// not on the outline or the outline is shorter.
pub fn outline_point(
    world: &World,
    node: drape_geom::NodeId,
    along_m: Real,
) -> Option<OutlinePoint> {
    let (x, uv) = (&world.sim.x, &world.mesh.uv);
    let boundary = boundary_neighbours(world.mesh.front_triangles(), x.len());
    let start = *world.mesh.node_vertex.get(node.index())?;
    let mut v = start;
    let mut walked = 0.0;
    while walked < along_m.abs() {
        let (prev, next) = boundary[v]?;
        let w = if along_m >= 0.0 { next } else { prev };
        walked += (uv[w] - uv[v]).norm();
        v = w;
        if v == start {
            return None;
        }
    }
    let (prev, next) = boundary[v]?;
    let normal = world.mesh.normals(x)[v];
    let tangent = (x[next] - x[prev]).try_normalize(1e-12)?;
    let mut into = normal.cross(&tangent).try_normalize(1e-12)?;
    // The cloth's side: the outline runs counter-clockwise in the layout,
    // so the cloth lies to its left there.
    let along = uv[next] - uv[prev];
    let inside =
        uv[v] + drape_geom::Vector2::new(-along.y, along.x).normalize() * EDGE_TANGENT_REACH_M;
    let w = (0..uv.len())
        .min_by(|&a, &b| (uv[a] - inside).norm().total_cmp(&(uv[b] - inside).norm()))
        .unwrap_or(v);
    if into.dot(&(x[w] - x[v])) < 0.0 {
        into = -into;
    }
    Some(OutlinePoint {
        vertex: v,
        along_m: walked,
        world: x[v],
        normal,
        into_cloth: into,
    })
}

/// For each boundary vertex, its previous and next boundary neighbours
/// along the counter-clockwise outline (a boundary edge `a → b` is a
/// triangle edge in counter-clockwise order that no other triangle shares).
fn boundary_neighbours(triangles: &[[usize; 3]], n: usize) -> Vec<Option<(usize, usize)>> {
    let mut directed: Vec<(usize, usize)> = triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .collect();
    directed.sort_unstable();
    let mut next = vec![None; n];
    let mut prev = vec![None; n];
    for &(a, b) in &directed {
        if directed.binary_search(&(b, a)).is_err() {
            next[a] = Some(b);
            prev[b] = Some(a);
        }
    }
    (0..n)
        .map(|v| match (prev[v], next[v]) {
            (Some(p), Some(q)) => Some((p, q)),
            _ => None,
        })
        .collect()
}
