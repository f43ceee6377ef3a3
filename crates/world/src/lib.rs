//! The simulated robot cell: a dense garment on a table, grippers that hold
//! it, and the ground truth the benchmarks score against.
//!
//! The garment is the style's flat outline meshed finely ([`mesh`]), with
//! every coarse node of the vision module's model an exact mesh vertex, and
//! simulated as `drape_physics::cloth` (StVK membrane, hinge bending,
//! table with friction, self-contact). It is *not* the vision module's
//! 20-node spring model: it has ~100× the vertices, a continuum membrane and
//! contact, so agreement between the two is a finding, not a tautology.
//!
//! Holding follows the paper's procedure: the garment lies flat on the
//! table (front face up); the first gripper pinches the held point from
//! above (the vertices under its flat pads, [`WorldParams::jaws`], in the
//! flat layout are held rigidly in the jaws, see [`jaw_patch`]) and rises in steps of
//! [`WorldParams::lift_step_m`], relaxing a few steps after each, until the garment
//! hangs [`WorldParams::clearance_m`] clear of the table. Then the jaws
//! turn the held patch upright, so that the cloth plane at the held point is
//! the grip plane (grip +Y = cloth normal, +Z = approach pointing down), and
//! the garment settles to its static hanging shape.
//!
//! A [`Cell`] is the cell as a robot program sees it: set up around the
//! first hold, with its stereo rig mounted once and fixed from then on, it
//! gives an observation (both images, each camera's sensor depth, the rig,
//! the first gripper's pose) whenever asked, the truth at any moment, and
//! the actions. Here a towel, meshed coarsely to keep the example fast,
//! hangs from a corner and is seen twice, the second time turned by 45°:
//!
//! ```
//! use drape_garment::{GarmentSpec, HoldSpec, NodeId, Style};
//! use drape_robot::Robot;
//! use drape_world::scene::SceneParams;
//! use drape_world::{Cell, Hand, WorldParams};
//! let params = SceneParams {
//!     world: WorldParams { edge_m: 0.05, ..WorldParams::default() },
//!     ..SceneParams::default()
//! };
//! let towel = GarmentSpec::with_defaults(Style::Towel);
//! let mut cell = Cell::hold(&towel, HoldSpec::Node(NodeId(1)), &params, 7)?;
//! let look = cell.observe()?;
//! assert_eq!(look.images()[0].dimensions(), look.rig().left().image_size());
//! assert!(look.masks().iter().all(Option::is_none), "a robot has no perfect mask");
//! assert!(look.depth().iter().all(Option::is_some), "a depth camera's, with its holes");
//! cell.turn_first_gripper(-45_f64.to_radians())?;
//! let turned = cell.observe()?;
//! assert_eq!(turned.rig(), look.rig(), "the rig does not move");
//! assert_ne!(turned.images(), look.images());
//! assert_eq!(Some(*turned.world_from_grip()), cell.world_from_grip(Hand::First));
//! let truth = cell.truth();
//! assert_eq!(truth.held.nearest_node, NodeId(1));
//! # Ok::<(), drape_world::WorldError>(())
//! ```
//!
//! The world alone, without rig or renderer:
//!
//! ```no_run
//! use drape_garment::{GarmentModel, GarmentSpec, HoldSpec, Style};
//! use drape_world::{World, WorldParams};
//! let garment = GarmentModel::build(&GarmentSpec::with_defaults(Style::Pullover)).unwrap();
//! let mut world = World::new(garment, &WorldParams::default()).unwrap();
//! let report = world.hold("node:10".parse::<HoldSpec>().unwrap()).unwrap();
//! println!("max speed {} m/s", report.settle.max_speed_m_s);
//! ```

pub mod actions;
pub mod cell;
pub mod depth;
pub mod mesh;
pub mod render;
pub mod scene;

use drape_garment::{GarmentModel, HoldSpec, Material};
use drape_geom::{Point2, Point3, Pose, Real, Rotation, Vector3};
use drape_physics::ambient::Table;
use drape_physics::cloth::contact::{GripZone, SelfContact};
use drape_physics::cloth::{
    Cloth, ClothError, ClothMaterial, ClothSim, GripAttachment, RelaxParams, SettleReport,
    Surroundings,
};
pub use drape_physics::cloth::{ClothShape, ClothShapes, Rest};

pub use actions::{GraspReport, Hand, Jaws};
pub use cell::Cell;
pub use mesh::{DenseMesh, MeshError, Panel, PanelSize, mesh_garment};

/// Errors of the simulated cell.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// The garment could not be meshed.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// The cloth simulation failed.
    #[error(transparent)]
    Cloth(#[from] ClothError),
    /// The hold specification names no point of this garment.
    #[error("{0}")]
    Hold(String),
    /// An action needs a gripper that is not holding anything.
    #[error("the {0} gripper is not holding the garment")]
    NotHolding(&'static str),
    /// A look needs the garment held.
    #[error("no gripper holds the garment")]
    NothingHeld,
    /// A look's images or depth do not fit the rig (the renderer's size and
    /// the rig's disagree).
    #[error(transparent)]
    Look(#[from] drape_robot::ObservationError),
    /// A grasp needs an open gripper.
    #[error("the {0} gripper already holds the garment; open it first")]
    AlreadyHolding(&'static str),
    /// A gripper was closed before it was placed anywhere.
    #[error("the {0} gripper has not been moved to a pose yet")]
    NotPlaced(&'static str),
    /// A parameter of the cell is out of its range.
    #[error("{0}")]
    Params(String),
    /// [`World::hold`] ran over [`WorldParams::time_budget_s`].
    #[error(
        "the hold ran over its time budget of {budget_s} s ({during}, {vertices} vertices): give a coarser mesh edge or a larger budget"
    )]
    OverBudget {
        /// The budget, seconds.
        budget_s: Real,
        /// What it was doing.
        during: String,
        /// The mesh's vertices.
        vertices: usize,
    },
}

/// How the cell's garment is made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Build {
    /// One sheet of cloth cut to the garment's outline.
    #[default]
    Sheet,
    /// A front and a back cut from the outline and sewn along its seams
    /// (the sides, the shoulders, the sleeves), open at the hem, the cuffs
    /// and the neck; the layers touch and slide on each other under the
    /// self-contact. A towel has no seams and stays one sheet.
    Sewn,
}

impl std::str::FromStr for Build {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "sheet" => Ok(Build::Sheet),
            "sewn" => Ok(Build::Sewn),
            _ => Err(format!("unknown build {s:?}; expected sheet or sewn")),
        }
    }
}

impl std::fmt::Display for Build {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Build::Sheet => "sheet",
            Build::Sewn => "sewn",
        })
    }
}

/// Parameters of the cell (plain data; defaults are the default cell).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldParams {
    /// How the garment is made. Default [`Build::Sheet`].
    pub build: Build,
    /// Target mesh edge, metres. Default 1.5 cm (2625 vertices for the adult
    /// pullover), lifted at [`WorldParams::lift_edge_m`]: a hold at `node:10`
    /// takes ~4.3 s (~18 s lifted at its own edge). Over the vision
    /// benchmark's 59 stiff holds (`examples/hold.rs`) a hold took a median
    /// 8.3 s, against 4.9 s at 2.5 cm (975 vertices), which stays available.
    pub edge_m: Real,
    /// Mesh edge of the lift from the table, metres. Default 2.5 cm. A finer
    /// garment is lifted and turned at this edge and its shape carried over
    /// for the final settle (see [`World::hold`]): at the default 1.5 cm
    /// edge a hold at `node:10` takes ~4.3 s instead of ~18 s. The lift
    /// decides the configuration (which side a fold falls to); the final
    /// settle the fine shape. Lifted at 3.5 cm, the same hold's lift took a
    /// third of the time, but its final settle 64 steps instead of 11, and
    /// the whole hold longer.
    pub lift_edge_m: Real,
    /// Poisson's ratio of the fabric membrane. Default 0.3 (knits 0.2–0.4).
    pub poisson: Real,
    /// Table top height, metres. Default 0.
    pub table_z_m: Real,
    /// Table contact stiffness per vertex, N/m. Default 200: a resting
    /// vertex (~0.1 g) sinks by 5 µm.
    pub table_stiffness_n_m: Real,
    /// Cloth–table friction coefficient. Default 0.5.
    pub friction: Real,
    /// Self-contact; `None` turns it off. Default on, with a 2 cm slack
    /// (the most a vertex moves per Newton iteration) and a 2.5 cm rest
    /// exclusion (one edge of the lift's mesh). With the physics default of
    /// 1 cm, twelve benchmark holds at 2.5 cm lost their crossings far from
    /// the jaws, but took two to three times as long, the lift most of all.
    /// (Before the contact-free grip zone, 5 mm left the cloth next to the
    /// jaws torn open for hundreds of steps.) With contact off during the
    /// lift the garment passes through itself hundreds of times.
    pub self_contact: Option<SelfContact>,
    /// How far above the table the lowest vertex must hang before the lift
    /// stops, metres. Default 10 cm: the cloth still lags the jaws when the
    /// lift stops and sags a few centimetres more as it settles.
    pub clearance_m: Real,
    /// Relaxation of the final hanging shape. Default: the physics
    /// defaults, at most 400 steps. On the vision benchmark's 118 holds (59
    /// per material, `examples/hold.rs`), all meet the settle criterion
    /// (slower than 1 cm/s, every residual under 2 % of a vertex's weight)
    /// after a median 25 (stiff) and 33 (soft) steps, 108 and 146 at most.
    /// A limit of 40 steps, with the older projected-Hessian relaxation,
    /// left 99 of them unsettled and some still creeping: `node:5` was
    /// 7.5 cm RMS (at the model's nodes) from its settled shape.
    /// `SettleReport::settled` says which.
    pub relax: RelaxParams,
    /// How long the robot waits for the cloth after an action (a grasp, a
    /// move, a release; [`WorldParams::relax`] otherwise): until it looks
    /// still, every free vertex within 5 mm of where it was half a second
    /// before and slower than 1 cm/s, or 10 s at most
    /// ([`Rest::Still`]). A real robot does not wait out the creep to
    /// static equilibrium that [`Rest::Equilibrium`] does: in the default
    /// episode that took a 45° turn 17–65 s of waiting after 0.8 s of
    /// motion, a release 153 s, mostly at 0.4 mm/s with a 5 % force
    /// residual. The first hold ([`World::hold`]) still settles to
    /// equilibrium: the scenes' hanging shapes are unchanged.
    pub wait: Rest,
    /// Height gained per lift stage, metres. Default 4 cm. With 8 cm and few
    /// steps a hold near the trunk's middle (nodes 5, 8), where the cloth
    /// converges on the jaws from every side, jams against self-contact and
    /// never reaches the hanging shape; with 2–3 cm the many more stages
    /// let a cuff hold's sleeve pass through itself (edge–edge crossings,
    /// before the cloth had edge–edge contact).
    pub lift_step_m: Real,
    /// Relaxation steps allowed per lift stage. Default 10: the lift only
    /// needs to stay close to equilibrium, but with fewer the cloth lags the
    /// jaws far enough to jam (see `lift_step_m`).
    pub steps_per_stage: usize,
    /// Highest the lift may raise the gripper above the table, metres.
    /// Default 2.5 m (an adult pullover held at a cuff hangs ~1.5 m).
    pub max_lift_m: Real,
    /// Largest gripper translation per time step of a move, metres.
    /// Default 3 cm: with two Newton iterations of at most the
    /// self-contact slack (2 cm) each, the cloth next to the jaws keeps up.
    pub move_step_m: Real,
    /// Largest gripper rotation per time step of a move, radians. Default
    /// 0.1 (the 1.2 cm jaw patch's rim moves ≤ 1.2 mm).
    pub move_step_rad: Real,
    /// Time step while a gripper moves, s. Default 0.1: the gripper moves
    /// at 30 cm/s, a robot's careful speed.
    pub move_step_s: Real,
    /// Newton iterations per time step while a gripper moves. Default 2.
    pub move_newton_per_step: usize,
    /// The jaws of both grippers.
    pub jaws: actions::Jaws,
    /// How the garment lies on the table before the hold: flat (`None`, the
    /// default), or with seeded smooth bumps ([`Ruffle`]), so that the same
    /// hold can hang in other shapes.
    pub ruffle: Option<Ruffle>,
    /// Wall-clock seconds [`World::hold`] may take: checked after each lift
    /// stage and before the final settle, so a garment too large for the
    /// cell at this mesh edge is refused with a message instead of running
    /// for many minutes. Default unlimited.
    pub time_budget_s: Real,
}

/// The highest [`Ruffle`] the cell lays a garment in: 5 cm, where its
/// shortest waves would stretch the cloth by up to 45 %.
pub const RUFFLE_AMPLITUDE_MAX_M: Real = 0.05;

/// The [`Ruffle`] of `drape scene --ruffle`: bumps up to 2 cm high, a
/// garment smoothed out by hand on a table. With seeds 1 to 3 the stiff
/// pullover's hanging shapes at `node:10`, `node:5`, `node:14` and
/// `mid:8-12` moved by 0.6 to 17 cm RMS at the nodes (`examples/ruffle.rs`).
pub const RUFFLE_AMPLITUDE_M: Real = 0.02;

/// Smooth bumps in the garment lying on the table, as a garment dropped
/// there by hand lies: each vertex raised by `amplitude_m · (1 + f(uv)) / 2`
/// for a sum `f` (scaled to ±1) of four plane waves over the flat layout,
/// their wavelengths 15 to 40 cm, directions and phases drawn from `seed`.
/// The lift then starts from another state, and where the hanging shape
/// has more than one rest (which side a fold falls to), it may end in
/// another. Raising the vertices stretches the cloth a little (a slope `s`
/// lengthens it by `√(1 + s²) − 1`, at most 9 % at 2 cm, where the
/// shortest waves add up), and it relaxes as the lift begins.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ruffle {
    /// Highest bump, metres.
    pub amplitude_m: Real,
    /// The waves' seed.
    pub seed: u64,
}

impl Ruffle {
    /// The height added at layout point `uv`, metres (0 to `amplitude_m`).
    pub fn height_at(&self, uv: &Point2) -> Real {
        let waves = self.waves();
        let total: Real = waves.iter().map(|w| w.0).sum();
        let f: Real = waves
            .iter()
            .map(|&(a, k, phase)| a * (k.dot(&uv.coords) + phase).cos())
            .sum::<Real>()
            / total;
        self.amplitude_m * (1.0 + f) / 2.0
    }

    /// (weight, wave vector in rad/m, phase) of each wave.
    fn waves(&self) -> [(Real, drape_geom::Vector2, Real); 4] {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(self.seed ^ 0x7a11_e5ee_d000_0003);
        std::array::from_fn(|_| {
            let wavelength: Real = rng.random_range(0.15..0.40);
            let direction: Real = rng.random_range(0.0..std::f64::consts::TAU);
            let phase: Real = rng.random_range(0.0..std::f64::consts::TAU);
            let k = std::f64::consts::TAU / wavelength;
            (
                rng.random_range(0.5..1.0),
                drape_geom::Vector2::new(k * direction.cos(), k * direction.sin()),
                phase,
            )
        })
    }
}

impl Default for WorldParams {
    fn default() -> Self {
        WorldParams {
            build: Build::Sheet,
            edge_m: 0.015,
            lift_edge_m: 0.025,
            poisson: 0.3,
            table_z_m: 0.0,
            table_stiffness_n_m: 200.0,
            friction: 0.5,
            self_contact: Some(SelfContact {
                slack_m: 0.02,
                exclusion_m: 0.025,
                ..SelfContact::default()
            }),
            clearance_m: 0.10,
            relax: RelaxParams {
                max_steps: 400,
                ..RelaxParams::default()
            },
            wait: Rest::Still {
                window_s: 0.5,
                cap_s: 10.0,
            },
            lift_step_m: 0.04,
            steps_per_stage: 10,
            max_lift_m: 2.5,
            move_step_m: 0.03,
            move_step_rad: 0.1,
            move_step_s: 0.1,
            move_newton_per_step: 2,
            jaws: actions::Jaws::default(),
            ruffle: None,
            time_budget_s: Real::INFINITY,
        }
    }
}

/// The cell's mesh of `garment`: its outline meshed at
/// [`WorldParams::edge_m`], and for [`Build::Sewn`] (a garment with seams)
/// sewn from two panels, meshed at the lift's edge
/// ([`WorldParams::lift_edge_m`]) if that is coarser: a sewn garment's shape
/// carried over from a coarser mesh to a finer one puts one layer through
/// the other where the meshes' chords differ, the layers being a few
/// millimetres apart (26 crossings at `node:10`), so it is lifted and
/// settled on one mesh.
pub fn garment_mesh(garment: &GarmentModel, params: &WorldParams) -> Result<DenseMesh, MeshError> {
    let sewn = params.build == Build::Sewn && garment.sewn.contains(&true);
    let edge_m = match sewn {
        true => params.edge_m.max(params.lift_edge_m),
        false => params.edge_m,
    };
    let sheet = mesh_garment(&garment.outline, &garment.nodes, edge_m)?;
    Ok(match sewn {
        true => sheet.sew(&garment.outline, &garment.sewn),
        false => sheet,
    })
}

/// The jaws' contact-free zone of a sewn garment, metres: where the jaws
/// hold one layer, the other still repels it ([`GripZone::BothSides`]), and
/// where they hold both, they are free of each other only this near. With
/// the sheet's 4 cm the held layers passed through each other beside the
/// jaws and stayed through (`node:14` stiff: 15 crossings, as far as 4.7 cm
/// from the held point; at 1 cm, 11 within 2.3 cm; `node:7`, 7 to none).
pub const SEWN_GRIP_ZONE_M: Real = 0.01;

/// The width of a seam's allowance: each panel's fabric folded inside along
/// a seam, metres (knitwear's overlocked seams take 0.6 to 1 cm).
pub const SEAM_ALLOWANCE_M: Real = 0.01;

/// The width of a hem, the hem, the cuffs and the neckline turned in once
/// and stitched, metres (a T-shirt's are 2 to 3 cm).
pub const HEM_M: Real = 0.02;

/// How much harder a band of two stitched layers bends than one layer: two
/// loose layers bend 2× as hard, two bonded ones 8× (the cube of the
/// thickness); a stitched band lies between.
pub const STITCHED_BENDING: Real = 4.0;

/// A sewn garment's cloth with its seams and hems: along each panel's
/// boundary, a band of a second layer ([`SEAM_ALLOWANCE_M`] wide at a seam,
/// [`HEM_M`] at an open edge) adds its mass to the boundary's vertices, and
/// a hinge bends up to [`STITCHED_BENDING`] times as hard by the share of
/// its four vertices within a band. At the cell's 2.5 cm edge the bands are
/// narrower than a triangle: the mass is exact (by boundary length), the
/// bending an approximation.
fn finished(mut cloth: Cloth, mesh: &DenseMesh) -> Result<Cloth, drape_physics::cloth::ClothError> {
    let density = cloth.material.areal_density_kg_m2;
    // Each panel's boundary edges, with the band width they carry: an edge
    // whose ends are both on a seam is a seam's (sewing split every other).
    let mut boundary: Vec<((usize, usize), Real)> = Vec::new();
    for panel in [Panel::Front, Panel::Back] {
        let mut edges: Vec<(usize, usize)> = (0..mesh.triangles.len())
            .filter(|&t| mesh.triangle_panel(t) == panel)
            .flat_map(|t| {
                let [a, b, c] = mesh.triangles[t];
                [(a, b), (b, c), (c, a)].map(|(p, q)| (p.min(q), p.max(q)))
            })
            .collect();
        edges.sort_unstable();
        let once = edges.chunk_by(|p, q| p == q).filter(|run| run.len() == 1);
        for run in once {
            let (a, b) = run[0];
            let width = match mesh.on_seam(a) && mesh.on_seam(b) {
                true => SEAM_ALLOWANCE_M,
                false => HEM_M,
            };
            boundary.push(((a, b), width));
        }
    }
    for &((a, b), width) in &boundary {
        let half = 0.5 * (mesh.uv[b] - mesh.uv[a]).norm() * width * density;
        cloth.mass_kg[a] += half;
        cloth.mass_kg[b] += half;
    }
    let in_band: Vec<bool> = (mesh.uv.iter())
        .map(|p| {
            boundary.iter().any(|&((a, b), width)| {
                let (ua, ub) = (mesh.uv[a], mesh.uv[b]);
                let ab = ub - ua;
                let t = ((p - ua).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
                (ua + ab * t - p).norm() <= width + 1e-9
            })
        })
        .collect();
    cloth.with_stiffer_hinges(|hinge| {
        let share = hinge.iter().filter(|&&v| in_band[v]).count() as Real / 4.0;
        1.0 + (STITCHED_BENDING - 1.0) * share
    })
}

/// The dense cloth's material from a garment material preset, for a cloth
/// of `layers` layers: a garment's material is front and back together
/// ([`Material`]), so each of a sewn garment's two panels takes half its
/// mass and stiffness, and a sheet all of it.
pub fn cloth_material(material: &Material, poisson: Real, layers: usize) -> ClothMaterial {
    let share = 1.0 / layers.max(1) as Real;
    ClothMaterial {
        areal_density_kg_m2: material.areal_density_kg_m2 * share,
        stretch_n_m: material.stretch_stiffness_n_m * share,
        poisson,
        shear_n_m: material.shear_stiffness_n_m * share,
        bending_n_m: material.bending_stiffness_n_m * share,
    }
}

/// A gripper holding cloth.
#[derive(Clone, Debug, PartialEq)]
pub struct Gripper {
    /// Where the gripper is (grip frame: +Y cloth normal, +Z approach).
    pub world_from_grip: Pose,
    /// The held vertices and their place in the jaws.
    pub attachment: GripAttachment,
}

/// What a hold did.
#[derive(Clone, Debug, PartialEq)]
pub struct HoldReport {
    /// The held point in the flat layout, metres.
    pub held_uv: Point2,
    /// The vertices between the jaws.
    pub jaw_vertices: Vec<usize>,
    /// Time steps taken while lifting and turning the gripper.
    pub lift_stages: usize,
    /// The final settle's diagnostics.
    pub settle: SettleReport,
}

/// The simulated cell.
#[derive(Clone)]
pub struct World {
    /// The vision module's model of the same garment (sizes, nodes, parts).
    pub garment: GarmentModel,
    /// The dense mesh.
    pub mesh: DenseMesh,
    /// The cloth state.
    pub sim: ClothSim,
    /// The first gripper, when holding.
    pub first: Option<Gripper>,
    /// The second gripper, when holding.
    pub second: Option<Gripper>,
    params: WorldParams,
}

impl World {
    /// The garment meshed and laid on the table, front face up: flat, or in
    /// the ruffle of `params`, whose amplitude must be 0 to
    /// [`RUFFLE_AMPLITUDE_MAX_M`].
    pub fn new(garment: GarmentModel, params: &WorldParams) -> Result<World, WorldError> {
        if let Some(ruffle) = &params.ruffle
            && !(0.0..=RUFFLE_AMPLITUDE_MAX_M).contains(&ruffle.amplitude_m)
        {
            return Err(WorldError::Params(format!(
                "a ruffle's amplitude must be 0 to {RUFFLE_AMPLITUDE_MAX_M} m, not {}",
                ruffle.amplitude_m
            )));
        }
        let mesh = garment_mesh(&garment, params)?;
        let sewn = mesh.is_sewn();
        let mut cloth = Cloth::new(
            mesh.uv.clone(),
            mesh.triangles.clone(),
            cloth_material(&garment.material, params.poisson, 1 + usize::from(sewn)),
        )?;
        let contact = params.self_contact.unwrap_or_default();
        // The panels lie on each other on the table, a little more than the
        // contact thickness apart, meeting at the seams.
        let mut lift_above_table = 1e-3;
        let mut lying: Vec<Real> = vec![0.0; mesh.uv.len()];
        if sewn {
            cloth = finished(cloth, &mesh)?.with_rest_shape(mesh.rest_shape(
                &garment.outline,
                &garment.sewn,
                contact.exclusion_m,
            ))?;
            let half_gap = 0.5 * (contact.thickness_m + 1e-3);
            lying = mesh
                .rest_shape(&garment.outline, &garment.sewn, half_gap)
                .iter()
                .map(|p| p.z)
                .collect();
            lift_above_table += half_gap;
        }
        let on_table = Pose::translation(0.0, 0.0, params.table_z_m + lift_above_table);
        let mut x = cloth.flat_positions(&on_table);
        for (p, dz) in x.iter_mut().zip(&lying) {
            p.z += dz;
        }
        if let Some(ruffle) = &params.ruffle {
            for (p, uv) in x.iter_mut().zip(&mesh.uv) {
                p.z += ruffle.height_at(uv);
            }
        }
        let surroundings = Surroundings {
            table: Some(Table {
                z_m: params.table_z_m,
                stiffness_n_m: params.table_stiffness_n_m,
            }),
            friction: params.friction,
            // A sewn garment's layers keep apart next to the jaws.
            self_contact: params.self_contact.map(|c| match sewn {
                true => SelfContact {
                    grip_zone: GripZone::BothSides,
                    grip_zone_m: c.grip_zone_m.min(SEWN_GRIP_ZONE_M),
                    ..c
                },
                false => c,
            }),
            ..Surroundings::default()
        };
        let sim = ClothSim::new(cloth, x, surroundings)?;
        Ok(World {
            garment,
            mesh,
            sim,
            first: None,
            second: None,
            params: *params,
        })
    }

    /// The cell's parameters.
    pub fn params(&self) -> &WorldParams {
        &self.params
    }

    /// Position of coarse node `k` (0-based) in the world.
    pub fn node_position(&self, k: usize) -> Point3 {
        self.sim.x[self.mesh.node_vertex[k]]
    }

    /// Holds the garment at `spec` with the first gripper by lifting it from
    /// the table (see the crate docs) and settles the hanging shape.
    ///
    /// When [`WorldParams::lift_edge_m`] is coarser than this garment's mesh,
    /// the lift and turn run on the garment meshed at that edge. Its shape is
    /// then carried over onto this mesh ([`DenseMesh::carry_over`]), the
    /// gripper takes this mesh's jaw patch where it is, and the final settle
    /// runs here.
    pub fn hold(&mut self, spec: HoldSpec) -> Result<HoldReport, WorldError> {
        let held_uv = spec.layout_point(&self.garment).map_err(WorldError::Hold)?;
        let p = self.params;
        let start = std::time::Instant::now();
        let lifted = if p.lift_edge_m > self.mesh.edge_m {
            let coarse = WorldParams {
                edge_m: p.lift_edge_m,
                ..p
            };
            let mut lifting = World::new(self.garment.clone(), &coarse)?;
            let lifted = lifting.lift_and_turn(held_uv, start)?;
            self.sim.x = lifting.mesh.carry_over(&lifting.sim.x, &self.mesh);
            self.sim.v.fill(Vector3::zeros());
            let d = self.pinch_direction(&held_uv);
            let jaw = self.pinched(&held_uv, &d);
            Lifted {
                attachment: self.sim.attach(&jaw, &lifted.world_from_grip),
                jaw,
                ..lifted
            }
        } else {
            self.lift_and_turn(held_uv, start)?
        };
        self.check_budget(start, "before the final settle")?;
        let settle = self.sim.settle(&p.relax)?;
        self.first = Some(Gripper {
            world_from_grip: lifted.world_from_grip,
            attachment: lifted.attachment,
        });
        Ok(HoldReport {
            held_uv,
            jaw_vertices: lifted.jaw,
            lift_stages: lifted.stages,
            settle,
        })
    }

    /// The layout direction of the fingers of a gripper pinching the flat
    /// garment at `held_uv`: toward the layout centroid, where the mass lies.
    fn pinch_direction(&self, held_uv: &Point2) -> Vector3 {
        let n = self.mesh.uv.len() as Real;
        let centroid_uv = self
            .mesh
            .uv
            .iter()
            .fold(Vector3::zeros(), |s, q| s + Vector3::new(q.x, q.y, 0.0))
            / n;
        let toward = centroid_uv - Vector3::new(held_uv.x, held_uv.y, 0.0);
        if toward.norm() > 1e-6 {
            toward.normalize()
        } else {
            Vector3::x()
        }
    }

    /// The vertices the first gripper's jaws take pinching the flat garment
    /// at `held_uv` with the fingers along `fingers`: the front panel's
    /// [`jaw_patch`], and where the pads reach a seam, the back's under it
    /// too (the jaws take both layers there, as a real gripper's would).
    fn pinched(&self, held_uv: &Point2, fingers: &Vector3) -> Vec<usize> {
        let mesh = &self.mesh;
        let front = &mesh.uv[..mesh.front.vertices];
        let mut patch = jaw_patch(front, held_uv, fingers, &self.params.jaws);
        if patch.iter().any(|&v| mesh.on_seam(v)) {
            let back: Vec<usize> = patch.iter().map(|&v| mesh.back_of[v]).collect();
            patch.extend(back);
            patch.sort_unstable();
            patch.dedup();
        }
        patch
    }

    /// Refuses to go on past [`WorldParams::time_budget_s`] since `start`.
    fn check_budget(&self, start: std::time::Instant, during: &str) -> Result<(), WorldError> {
        let budget_s = self.params.time_budget_s;
        match start.elapsed().as_secs_f64() > budget_s {
            true => Err(WorldError::OverBudget {
                budget_s,
                during: during.to_string(),
                vertices: self.sim.x.len(),
            }),
            false => Ok(()),
        }
    }

    /// The lift of [`World::hold`] up to its final settle: pinch the flat
    /// garment at `held_uv`, lift it clear of the table, turn the jaws
    /// upright; within the time budget counted from `start`.
    fn lift_and_turn(
        &mut self,
        held_uv: Point2,
        start: std::time::Instant,
    ) -> Result<Lifted, WorldError> {
        let p = self.params;
        // The garment's mass lies toward its layout centroid: the jaws pinch
        // the flat cloth with the fingers pointing that way (+Z_grip = d),
        // closing along the cloth normal (+Y_grip = +Z), X = Y × Z.
        let d = self.pinch_direction(&held_uv);
        let pinch = Rotation::from_basis_unchecked(&[Vector3::z().cross(&d), Vector3::z(), d]);
        let grip_point = Point3::new(held_uv.x, held_uv.y, self.params.table_z_m + 1e-3);
        let mut world_from_grip = Pose::from_parts(grip_point.coords.into(), pinch);
        let jaw = self.pinched(&held_uv, &d);
        let attachment = self.sim.attach(&jaw, &world_from_grip);
        // Lift in stages: the jaws rise by `lift_step_m`, the cloth relaxes
        // for a few steps, until the lowest vertex clears the table.
        let stage_params = RelaxParams {
            max_steps: p.steps_per_stage,
            newton_per_step: 2,
            ..p.relax
        };
        let mut stages = 0;
        loop {
            let lowest = self.sim.x.iter().map(|q| q.z).fold(Real::MAX, Real::min);
            let height = world_from_grip.translation.vector.z - p.table_z_m;
            if lowest > p.table_z_m + p.clearance_m || height > p.max_lift_m {
                break;
            }
            self.check_budget(start, &format!("lifting, stage {stages}"))?;
            world_from_grip.translation.vector.z += p.lift_step_m;
            self.sim.move_attachment(&attachment, &world_from_grip);
            self.sim.settle(&stage_params)?;
            stages += 1;
        }
        // Turn the patch upright about the horizontal axis across d: the
        // fingers end pointing down and the cloth normal (+Y_grip) along d.
        let axis = nalgebra::Unit::new_normalize(Vector3::z().cross(&d));
        let turns = 3;
        let pinch_pose = world_from_grip;
        for k in 1..=turns {
            let turn = Rotation::from_axis_angle(
                &axis,
                std::f64::consts::FRAC_PI_2 * k as Real / turns as Real,
            );
            world_from_grip = Pose::from_parts(pinch_pose.translation, turn * pinch_pose.rotation);
            self.sim.move_attachment(&attachment, &world_from_grip);
            self.sim.settle(&stage_params)?;
        }
        Ok(Lifted {
            world_from_grip,
            attachment,
            jaw,
            stages,
        })
    }
}

/// The garment held at each of `holds`, each in a cell of its own (laid flat,
/// lifted, settled as [`World::hold`] does): per hold its coarse nodes and
/// its dense mesh in the first gripper's frame, and the hold's report. The
/// holds are independent and run one thread per core; the result is the
/// same for any number.
///
/// This is the cell's cloth simulation of a garment description, which is
/// what the cloth prediction model and the benchmark's twin garment are; it
/// knows nothing of any scene. The shapes' type is `drape_physics`', so the
/// prediction side can name it without this crate ([`hanging_shapes_at`]).
pub fn hanging_shapes(
    garment: &GarmentModel,
    holds: &[HoldSpec],
    params: &WorldParams,
) -> Result<ClothShapes, WorldError> {
    let triangles = garment_mesh(garment, params)?.triangles;
    let hang = |hold: &HoldSpec| -> Result<ClothShape, WorldError> {
        let mut world = World::new(garment.clone(), params)?;
        let report = world.hold(*hold)?;
        let grip_from_world = world
            .first
            .as_ref()
            .map(|g| g.world_from_grip.inverse())
            .ok_or_else(|| WorldError::Hold(format!("{hold}: not held")))?;
        let nodes = (0..garment.nodes.len())
            .map(|k| grip_from_world * world.node_position(k))
            .collect();
        let vertices = world.sim.x.iter().map(|p| grip_from_world * p).collect();
        Ok(ClothShape {
            nodes,
            vertices,
            lift_stages: report.lift_stages,
            settle: report.settle,
        })
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let chunk = holds.len().div_ceil(threads).max(1);
    std::thread::scope(|scope| {
        let workers: Vec<_> = holds
            .chunks(chunk)
            .map(|part| scope.spawn(move || part.iter().map(hang).collect::<Result<Vec<_>, _>>()))
            .collect();
        workers
            .into_iter()
            .map(|w| {
                w.join().unwrap_or_else(|_| {
                    Err(WorldError::Hold("a hold's simulation panicked".into()))
                })
            })
            .collect::<Result<Vec<_>, _>>()
    })
    .map(|parts| ClothShapes {
        triangles,
        shapes: parts.into_iter().flatten().collect(),
    })
}

/// [`hanging_shapes`] in a cell of the default parameters but a mesh edge of
/// `edge_m`, as a function of the garment and its holds with its error as
/// text: the form in which the prediction side is handed the cell's garment
/// simulation (`drape_predict::ClothSimulation`; the cloth prediction model
/// is this at `drape_predict::cloth_model::CLOTH_MODEL_EDGE_M`). It is one
/// sheet whatever the cell's build: a model of the garment, not a copy of
/// the cell.
pub fn hanging_shapes_at(
    edge_m: Real,
) -> impl Fn(&GarmentModel, &[HoldSpec]) -> Result<ClothShapes, String> {
    let params = WorldParams {
        edge_m,
        build: Build::Sheet,
        ..WorldParams::default()
    };
    move |garment, holds| hanging_shapes(garment, holds, &params).map_err(|e| e.to_string())
}

/// The first gripper after the lift and turn, and how many lift stages it took.
struct Lifted {
    world_from_grip: Pose,
    attachment: GripAttachment,
    jaw: Vec<usize>,
    stages: usize,
}

/// The vertices a flat gripper pinching the flat layout at `held_uv`, with
/// its fingers along the unit layout direction `fingers` (z = 0), holds:
/// those under its pads (`|x| ≤ half_width_m`, `|z| ≤ half_length_m` in the
/// grip frame; a held point on the outline has cloth under the inner half
/// of the pads only). If the pads cover fewer than three vertices that span
/// an area (a coarse mesh), the nearest vertices are added until they do:
/// the jaws always hold a patch, never a point or a line, so they fix the
/// cloth plane as a real flat gripper does. Ascending vertex order.
pub fn jaw_patch(uv: &[Point2], held_uv: &Point2, fingers: &Vector3, jaws: &Jaws) -> Vec<usize> {
    let across = Vector3::z().cross(fingers);
    let in_grip = |q: &Point2| {
        let r = Vector3::new(q.x - held_uv.x, q.y - held_uv.y, 0.0);
        (r.dot(&across), r.dot(fingers))
    };
    let mut patch: Vec<usize> = (0..uv.len())
        .filter(|&v| {
            let (x, z) = in_grip(&uv[v]);
            x.abs() <= jaws.half_width_m && z.abs() <= jaws.half_length_m
        })
        .collect();
    let spans_area = |patch: &[usize]| {
        patch.iter().any(|&a| {
            patch.iter().any(|&b| {
                patch.iter().any(|&c| {
                    let (ab, ac) = (uv[b] - uv[a], uv[c] - uv[a]);
                    (ab.x * ac.y - ab.y * ac.x).abs() > 1e-8
                })
            })
        })
    };
    if !spans_area(&patch) {
        let mut by_distance: Vec<usize> = (0..uv.len()).filter(|v| !patch.contains(v)).collect();
        by_distance.sort_by(|&a, &b| {
            (uv[a] - held_uv)
                .norm()
                .total_cmp(&(uv[b] - held_uv).norm())
                .then(a.cmp(&b))
        });
        for v in by_distance {
            patch.push(v);
            if patch.len() >= 3 && spans_area(&patch) {
                break;
            }
        }
    }
    patch.sort_unstable();
    patch
}

#[cfg(test)]
mod tests {
    use super::*;
    use drape_garment::{GarmentSpec, Style};
    use drape_physics::cloth::contact::self_intersections;

    fn towel_world() -> World {
        let garment = GarmentModel::build(&GarmentSpec::with_defaults(Style::Towel)).unwrap();
        let params = WorldParams {
            edge_m: 0.025,
            ..WorldParams::default()
        };
        World::new(garment, &params).unwrap()
    }

    #[test]
    fn a_ruffle_raises_the_flat_cloth_smoothly_by_up_to_its_amplitude() {
        let garment = GarmentModel::build(&GarmentSpec::with_defaults(Style::Towel)).unwrap();
        let laid = |ruffle: Option<Ruffle>| {
            let params = WorldParams {
                edge_m: 0.025,
                ruffle,
                ..WorldParams::default()
            };
            World::new(garment.clone(), &params).unwrap()
        };
        let flat = laid(None);
        let ruffle = Ruffle {
            amplitude_m: 0.02,
            seed: 7,
        };
        let ruffled = laid(Some(ruffle));
        let lift: Vec<Real> = flat
            .sim
            .x
            .iter()
            .zip(&ruffled.sim.x)
            .map(|(f, r)| {
                assert_eq!(f.xy(), r.xy(), "raised, not moved sideways");
                r.z - f.z
            })
            .collect();
        for (v, &dz) in lift.iter().enumerate() {
            assert!((0.0..=0.02).contains(&dz), "{dz}");
            assert!((dz - ruffle.height_at(&flat.mesh.uv[v])).abs() < 1e-12);
        }
        // Bumps, not a tilt or a constant: most of the range is used.
        let (lo, hi) = lift.iter().fold((Real::MAX, Real::MIN), |(lo, hi), &z| {
            (lo.min(z), hi.max(z))
        });
        assert!(hi - lo > 0.01, "{lo}..{hi}");
        // Smooth: a plane wave's slope is at most its wave number, and the
        // shortest wavelength is 15 cm.
        let steepest = 0.02 / 2.0 * std::f64::consts::TAU / 0.15;
        for t in &flat.mesh.triangles {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                let run = (flat.mesh.uv[a] - flat.mesh.uv[b]).norm();
                assert!((lift[a] - lift[b]).abs() <= steepest * run + 1e-12);
            }
        }
        // The seed decides the bumps.
        assert_eq!(laid(Some(ruffle)).sim.x, ruffled.sim.x);
        // Bumps higher than the cloth can follow, or no number, are refused.
        for amplitude_m in [-0.01, RUFFLE_AMPLITUDE_MAX_M + 0.01, Real::NAN] {
            let params = WorldParams {
                ruffle: Some(Ruffle {
                    amplitude_m,
                    ..ruffle
                }),
                ..WorldParams::default()
            };
            let refused = World::new(garment.clone(), &params).err();
            assert!(
                matches!(refused, Some(WorldError::Params(_))),
                "{amplitude_m}"
            );
        }
        let other = laid(Some(Ruffle { seed: 8, ..ruffle }));
        assert_ne!(other.sim.x, ruffled.sim.x);
    }

    /// Where a hold's hanging shape has more than one rest, how the cloth
    /// lay decides which: the towel held at a corner folds one way or the
    /// other about the vertical (see the next test).
    #[test]
    fn a_ruffled_towel_can_hang_in_another_shape() {
        let garment = GarmentModel::build(&GarmentSpec::with_defaults(Style::Towel)).unwrap();
        let hold = HoldSpec::Node(drape_geom::NodeId(1));
        let nodes = |ruffle: Option<Ruffle>| {
            let params = WorldParams {
                edge_m: 0.05,
                lift_edge_m: 0.05,
                ruffle,
                ..WorldParams::default()
            };
            let mut world = World::new(garment.clone(), &params).unwrap();
            world.hold(hold).unwrap();
            (0..world.garment.nodes.len())
                .map(|k| world.node_position(k))
                .collect::<Vec<_>>()
        };
        let flat = nodes(None);
        let rms: Vec<Real> = (1..=4)
            .map(|seed| {
                let ruffled = nodes(Some(Ruffle {
                    amplitude_m: RUFFLE_AMPLITUDE_M,
                    seed,
                }));
                let sum: Real = flat
                    .iter()
                    .zip(&ruffled)
                    .map(|(a, b)| (a - b).norm_squared())
                    .sum();
                (sum / flat.len() as Real).sqrt()
            })
            .collect();
        // One of the four seeds tips the towel into the other fold (24 cm
        // RMS away; the rest hang within 5 cm of the flat lay's shape).
        assert!(rms.iter().any(|&d| d > 0.15), "{rms:?}");
    }

    /// A towel corner held with the lift on a mesh twice as coarse: the
    /// final settle gives the fine mesh's own vertical profile, while how
    /// the hanging towel folds about the vertical (a bifurcation that the
    /// mesh resolution tips: the two native holds differ by 22 cm RMS at the
    /// nodes) is the coarse lift's.
    #[test]
    fn a_hold_lifted_on_a_coarser_mesh_keeps_its_configuration_and_the_fine_profile() {
        let garment = GarmentModel::build(&GarmentSpec::with_defaults(Style::Towel)).unwrap();
        let hold = HoldSpec::Node(drape_geom::NodeId(1));
        let held = |edge_m: Real, lift_edge_m: Real| {
            let params = WorldParams {
                edge_m,
                lift_edge_m,
                ..WorldParams::default()
            };
            let mut world = World::new(garment.clone(), &params).unwrap();
            let report = world.hold(hold).unwrap();
            (world, report)
        };
        let (fine, _) = held(0.025, 0.025);
        let (coarse, _) = held(0.05, 0.05);
        let (carried, report) = held(0.025, 0.05);
        assert!(report.settle.max_speed_m_s < 0.01, "{report:?}");
        let grip = carried.first.as_ref().unwrap();
        assert_eq!(grip.attachment.vertices.len(), report.jaw_vertices.len());
        for &(v, p_in_grip) in &grip.attachment.vertices {
            assert_eq!(carried.sim.x[v], grip.world_from_grip * p_in_grip);
        }
        let nodes = 0..carried.garment.nodes.len();
        let height_gap = nodes
            .clone()
            .map(|k| (carried.node_position(k).z - fine.node_position(k).z).abs())
            .fold(0.0, Real::max);
        assert!(height_gap < 0.003, "node heights differ by {height_gap} m");
        let rms = |a: &World, b: &World| {
            let sum: Real = nodes
                .clone()
                .map(|k| (a.node_position(k) - b.node_position(k)).norm_squared())
                .sum();
            (sum / nodes.len() as Real).sqrt()
        };
        let (to_coarse, to_fine) = (rms(&carried, &coarse), rms(&carried, &fine));
        assert!(
            to_coarse < 0.08 && to_coarse < to_fine / 2.0,
            "nodes {to_coarse} m RMS from the coarse lift's hold, {to_fine} m from the fine one's"
        );
    }

    #[test]
    fn jaw_patch_is_the_pad_footprint_and_never_a_line() {
        // A 1 cm grid over 0.2 × 0.2 m, pinched at the middle of the bottom
        // edge with the fingers pointing +v: the pads cover |u − 0.1| ≤ 2.5 cm,
        // 0 ≤ v ≤ 2.5 cm, i.e. 5 × 3 vertices.
        let (uv, _) = drape_physics::cloth::grid_mesh(21, 21, 0.2, 0.2).unwrap();
        let held = Point2::new(0.1, 0.0);
        let patch = jaw_patch(&uv, &held, &Vector3::y(), &Jaws::default());
        assert_eq!(patch.len(), 15, "{patch:?}");
        assert!(
            patch
                .iter()
                .all(|&v| (uv[v].x - 0.1).abs() <= 0.025 + 1e-12)
        );
        // A coarse mesh whose pads hold only two (collinear) edge vertices
        // gets the nearest vertex off the edge too.
        let (uv, _) = drape_physics::cloth::grid_mesh(5, 5, 0.2, 0.2).unwrap();
        let held = Point2::new(0.075, 0.0);
        let patch = jaw_patch(&uv, &held, &Vector3::y(), &Jaws::default());
        assert_eq!(patch, vec![1, 2, 6]);
    }

    #[test]
    fn dense_mesh_holds_every_node_exactly() {
        let world = towel_world();
        for (k, p) in world.garment.nodes.iter().enumerate() {
            let q = world.node_position(k);
            assert!((q.x - p.x).abs() < 1e-12 && (q.y - p.y).abs() < 1e-12);
        }
    }

    #[test]
    fn held_corner_hangs_free_with_the_jaws_at_the_top() {
        let mut world = towel_world();
        let report = world.hold(HoldSpec::Node(drape_geom::NodeId(1))).unwrap();
        assert!(report.settle.max_speed_m_s < 0.01, "{report:?}");
        let grip = world.first.as_ref().unwrap();
        for &(v, p_in_grip) in &grip.attachment.vertices {
            assert_eq!(world.sim.x[v], grip.world_from_grip * p_in_grip);
        }
        let top = world.sim.x.iter().map(|p| p.z).fold(Real::MIN, Real::max);
        let lowest = world.sim.x.iter().map(|p| p.z).fold(Real::MAX, Real::min);
        assert!(top - grip.world_from_grip.translation.vector.z < 0.02);
        assert!(
            lowest > world.params.table_z_m + 0.01,
            "touches the table: {lowest}"
        );
        // Fingers point down; the cloth normal is horizontal.
        let z = grip.world_from_grip.rotation * Vector3::z();
        let y = grip.world_from_grip.rotation * Vector3::y();
        assert!(z.z < -0.999 && y.z.abs() < 1e-9);
        // The cloth does not pass through itself: with vertex–triangle
        // contact alone 6 edges crossed on this hold, edge–edge contact
        // keeps them apart.
        let crossings = self_intersections(&world.sim.x, &world.sim.cloth.triangles);
        assert_eq!(crossings, 0, "{crossings} self-intersections");
    }

    #[test]
    fn a_garment_description_hangs_from_each_held_node_at_a_coarse_mesh() {
        // The towel at the cloth prediction model's 5 cm mesh, at its 12
        // node holds.
        let garment = GarmentModel::build(&GarmentSpec::with_defaults(Style::Towel)).unwrap();
        let holds: Vec<HoldSpec> = HoldSpec::every_node(&garment).collect();
        let hung = hanging_shapes_at(0.05)(&garment, &holds).unwrap();
        assert_eq!(hung.shapes.len(), 12);
        for (k, (hold, shape)) in holds.iter().zip(&hung.shapes).enumerate() {
            // The held node is between the jaws, at the grip frame's origin,
            // and the cloth hangs below it (+Z down), settled, its dense
            // mesh with it.
            assert!(
                shape.nodes[k].coords.norm() < 0.01,
                "{hold}: {:?}",
                shape.nodes[k]
            );
            assert!(shape.vertices.len() > shape.nodes.len());
            assert!(
                hung.triangles
                    .iter()
                    .flatten()
                    .all(|&v| v < shape.vertices.len())
            );
            for points in [&shape.nodes, &shape.vertices] {
                assert!(points.iter().all(|p| p.z > -0.05), "{hold}");
                assert!(points.iter().any(|p| p.z > 0.3), "{hold}");
            }
            assert!(shape.settle.settled, "{hold}: {:?}", shape.settle);
        }
    }
}
