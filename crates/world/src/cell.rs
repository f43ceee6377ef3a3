//! The cell as a live robot cell: the world, its fixed stereo rig and the
//! renderer, which a robot program observes and acts on step by step.
//!
//! A [`Cell`] is set up around the first hold ([`Cell::hold`]): the garment
//! is laid on the table, lifted by the first gripper at the hold point and
//! settled ([`World::hold`]), and the rig is mounted where
//! [`rig_for_grip`] puts it for that grip, facing the garment as first
//! presented. From then on the rig never moves, whatever the grippers do,
//! as a real rig bolted to the cell would not. The renderer's light is
//! fixed in the world frame too, so mounting the rig anywhere else (for
//! instance following the grip as the garment is turned) would change the
//! shading, and with it the images of every existing scene; mounting it
//! once keeps the cell's images what `drape scene` has always written.
//!
//! Each [`Robot::observe`] renders both views with its own sensor noise,
//! drawn deterministically from the cell's seed and the number of the
//! observation ([`observation_seed`]): the first look uses the seed itself,
//! as [`crate::scene::make_scene`] does, and look `n ≥ 2` uses
//! [`look_seed`]`(seed, n)`, as `drape scene --turn` does for its further
//! looks. The same seed and the same actions give the same images, byte for
//! byte.
//!
//! An [`Observation`] holds what a real robot would give the vision module:
//! the two images, each camera's sensor depth ([`crate::depth`], when the
//! render parameters ask for it, as they do by default), the calibrated rig
//! and the first gripper's pose. The renderer's exact garment masks and
//! depth are for the benchmarks and the truth only; [`Cell::observe_views`]
//! returns them, never the observation.
//!
//! The actions delegate to the world's ([`World::grasp`],
//! [`World::move_gripper`], [`World::release`]), plus
//! [`Cell::turn_first_gripper`], the turn of the further looks. The truth
//! ([`Cell::truth`]) is available at any moment.
//!
//! # The robot's clock
//!
//! The cell keeps the time a real robot would take for what it was asked
//! ([`Cell::clock_s`], [`Robot::clock_s`]), from zero once the garment
//! hangs from the first hold:
//! - a gripper's move, holding or not: [`World::motion_s`], at 30 cm/s
//!   and 1 rad/s (the carry's speed, [`crate::WorldParams::move_step_m`]
//!   per [`crate::WorldParams::move_step_s`]);
//! - closing and opening the jaws: [`crate::Jaws::close_s`] and
//!   [`crate::Jaws::open_s`] (an empty close opens again);
//! - waiting for the cloth to come to rest after each action that moves it:
//!   the settle's simulated seconds ([`SettleReport::simulated_s`]), until
//!   the cloth looks still or 10 s at most ([`crate::WorldParams::wait`]).
//!
//! Looks cost nothing on it (an exposure of the fixed cameras), nor does
//! the computer's time: the clock does not depend on how fast the cell's
//! physics runs.

use drape_camera::StereoRig;
use drape_garment::{GarmentModel, GarmentSpec, HoldSpec};
use drape_geom::{Point3, Pose, Real, Rotation, Vector3};
use drape_physics::cloth::SettleReport;
use drape_robot::Observation;

use crate::render::{RenderParams, View};
use crate::scene::{SceneParams, SceneTruth, look_seed, render_world, rig_for_grip, scene_truth};
use crate::{GraspReport, Hand, HoldReport, World, WorldError};
use drape_robot::Robot;

/// The sensor-noise seed of observation `number` (1 for the first look
/// after the hold) of a cell set up with `seed`: the seed itself for the
/// first, [`look_seed`]`(seed, number)` for every further one.
pub fn observation_seed(seed: u64, number: usize) -> u64 {
    if number <= 1 {
        seed
    } else {
        look_seed(seed, number)
    }
}

/// The rigid turn by `angle_rad` (counter-clockwise seen from above) about
/// the vertical through the origin of `world_from_grip`, as a world-frame
/// motion.
pub fn turn_about_grip(world_from_grip: &Pose, angle_rad: Real) -> Pose {
    Pose::rotation_wrt_point(
        Rotation::from_axis_angle(&Vector3::z_axis(), angle_rad),
        Point3::from(world_from_grip.translation.vector),
    )
}

/// The simulated robot cell: the world, the stereo rig fixed in it, the
/// renderer and its seed (see the module docs). A clone goes on from the
/// same state: a test rig tries several actions from one hold.
#[derive(Clone)]
pub struct Cell {
    world: World,
    rig: StereoRig,
    render: RenderParams,
    seed: u64,
    observations: usize,
    hold: HoldSpec,
    report: HoldReport,
    /// Where each open gripper is (first, second): placed by
    /// [`Robot::move_gripper`], `None` before that.
    open_at: [Option<Pose>; 2],
    /// The robot's clock (see the module docs), seconds.
    clock_s: Real,
    /// The first gripper's pose once the garment hung from the first hold.
    presented_at: Pose,
}

impl Cell {
    /// Sets up the cell around the first hold: builds the world of `spec`
    /// (`params.world`), holds the garment at `hold` with the first gripper,
    /// and mounts the rig once, where [`rig_for_grip`] puts it for that
    /// grip. `seed` decides the sensor noise of every observation.
    pub fn hold(
        spec: &GarmentSpec,
        hold: HoldSpec,
        params: &SceneParams,
        seed: u64,
    ) -> Result<Cell, WorldError> {
        let garment = GarmentModel::build(spec).map_err(|e| WorldError::Hold(e.to_string()))?;
        let mut world = World::new(garment, &params.world)?;
        let report = world.hold(hold)?;
        let world_from_grip = world
            .first
            .as_ref()
            .ok_or(WorldError::NotHolding("first"))?
            .world_from_grip;
        let rig =
            rig_for_grip(params, &world_from_grip).map_err(|e| WorldError::Hold(e.to_string()))?;
        Ok(Cell {
            world,
            rig,
            render: params.render,
            seed,
            observations: 0,
            hold,
            report,
            open_at: [None, None],
            clock_s: 0.0,
            presented_at: world_from_grip,
        })
    }

    /// The robot's clock (see the module docs): seconds a real robot would
    /// have taken for every action since the garment hung from the first
    /// hold.
    pub fn clock_s(&self) -> Real {
        self.clock_s
    }

    /// The world as it is now.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The stereo rig, fixed in the cell since the hold.
    pub fn rig(&self) -> &StereoRig {
        &self.rig
    }

    /// How the cell renders.
    pub fn render_params(&self) -> &RenderParams {
        &self.render
    }

    /// The seed the sensor noise of every observation is drawn from.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// How many observations have been taken.
    pub fn observations(&self) -> usize {
        self.observations
    }

    /// The first hold as asked.
    pub fn hold_spec(&self) -> HoldSpec {
        self.hold
    }

    /// What the first hold did.
    pub fn hold_report(&self) -> &HoldReport {
        &self.report
    }

    /// Where gripper `hand` is, when it holds the garment.
    pub fn world_from_grip(&self, hand: Hand) -> Option<Pose> {
        self.world.gripper(hand).map(|g| g.world_from_grip)
    }

    /// One look: both views of the rig with the next observation's noise
    /// seed, the renderer's exact garment masks and depth included (for
    /// benchmarks and the truth; a robot gets [`Robot::observe`]).
    pub fn observe_views(&mut self) -> [View; 2] {
        self.observations += 1;
        let seed = observation_seed(self.seed, self.observations);
        render_world(&self.world, &self.rig, &self.render, seed)
    }

    /// The truth now, with each part's visibility judged in `views` (a look
    /// at the cell as it is now, such as [`Cell::observe_views`] gave).
    pub fn truth_in(&self, views: &[View; 2]) -> SceneTruth {
        scene_truth(&self.world, self.hold, &self.report, &self.rig, views)
    }

    /// The truth now (see [`crate::scene`]), its visibility judged in views
    /// rendered for the purpose; no observation is taken.
    pub fn truth(&self) -> SceneTruth {
        // Visibility is judged on the exact depth; no sensor depth needed.
        let render = RenderParams {
            depth: None,
            ..self.render
        };
        let views = render_world(&self.world, &self.rig, &render, self.seed);
        self.truth_in(&views)
    }

    /// Turns the garment by `angle_rad` (counter-clockwise seen from above)
    /// about the vertical through the first gripper's grip point: the first
    /// gripper turns in place, and the cloth and a holding second gripper
    /// turn rigidly with it ([`World::move_rigidly`]). The cloth is not
    /// settled again: a garment at rest hanging from the grippers is at rest
    /// in the turned pose too, since gravity and the table are the same
    /// about the vertical.
    pub fn turn_first_gripper(&mut self, angle_rad: Real) -> Result<(), WorldError> {
        let world_from_grip = self
            .world_from_grip(Hand::First)
            .ok_or(WorldError::NotHolding("first"))?;
        let turned = turn_about_grip(&world_from_grip, angle_rad);
        self.clock_s += self
            .world
            .motion_s(&world_from_grip, &(turned * world_from_grip));
        self.world.move_rigidly(&turned);
        Ok(())
    }

    /// Closes the second gripper at `world_from_grasp` ([`World::grasp`]).
    pub fn grasp(&mut self, world_from_grasp: &Pose) -> Result<GraspReport, WorldError> {
        self.close_at(Hand::Second, world_from_grasp)
    }

    /// Closes the open gripper `hand` at `world_from_grasp`
    /// ([`World::grasp_with`]), on the clock: the jaws closing and the
    /// cloth's settle, or closing on air and opening again.
    fn close_at(&mut self, hand: Hand, world_from_grasp: &Pose) -> Result<GraspReport, WorldError> {
        let report = self.world.grasp_with(hand, world_from_grasp)?;
        let jaws = self.world.params().jaws;
        self.clock_s += match &report.settle {
            Some(settle) => jaws.close_s + settle.simulated_s,
            None => jaws.close_s + jaws.open_s,
        };
        Ok(report)
    }

    /// Carries the cloth: moves a holding gripper gradually to
    /// `world_from_grip` and settles ([`World::move_gripper`]); the
    /// settle's report. [`Robot::move_gripper`] moves either gripper, open
    /// or holding.
    pub fn carry(
        &mut self,
        hand: Hand,
        world_from_grip: &Pose,
    ) -> Result<SettleReport, WorldError> {
        let from = self
            .world_from_grip(hand)
            .ok_or(WorldError::NotHolding(hand.name()))?;
        let settle = self.world.move_gripper(hand, world_from_grip)?;
        self.clock_s += self.world.motion_s(&from, world_from_grip) + settle.simulated_s;
        Ok(settle)
    }

    /// Opens a gripper and settles ([`World::release`]).
    pub fn release(&mut self, hand: Hand) -> Result<SettleReport, WorldError> {
        let settle = self.world.release(hand)?;
        self.clock_s += self.world.params().jaws.open_s + settle.simulated_s;
        Ok(settle)
    }

    /// The world, the rig and the first hold's report, the cell taken apart.
    pub fn into_parts(self) -> (World, StereoRig, HoldReport) {
        (self.world, self.rig, self.report)
    }
}

fn slot(hand: Hand) -> usize {
    match hand {
        Hand::First => 0,
        Hand::Second => 1,
    }
}

/// The cell as a controller drives it. An open gripper moves through the
/// air at once (the cell has no arm to collide); a holding one moves
/// gradually, carrying the cloth ([`World::move_gripper`]). Closing catches
/// the cloth between the pads where the gripper is ([`World::grasp_with`]).
impl Robot for Cell {
    type Error = WorldError;

    /// One look as a robot's cameras and arm give it: both images, both
    /// cameras' sensor depth (when [`RenderParams::depth`] is given), the
    /// rig, and the pose of the gripper the garment hangs from (the first
    /// when both hold it); no masks, and never the exact depth. Fails,
    /// taking no look, when no gripper holds the garment.
    fn observe(&mut self) -> Result<Observation, WorldError> {
        let world_from_grip = self
            .world_from_grip(Hand::First)
            .or_else(|| self.world_from_grip(Hand::Second))
            .ok_or(WorldError::NothingHeld)?;
        let views = self.observe_views();
        let images = views.each_ref().map(View::rgb_image);
        let depth = views.map(|view| view.sensor_depth.map(|sensor| sensor.depth));
        Ok(Observation::new(images, self.rig.clone(), world_from_grip)?.with_depth(depth)?)
    }

    fn gripper_pose(&self, hand: Hand) -> Option<Pose> {
        self.world_from_grip(hand).or(self.open_at[slot(hand)])
    }

    fn holds(&self, hand: Hand) -> bool {
        self.world.gripper(hand).is_some()
    }

    fn move_gripper(&mut self, hand: Hand, world_from_grip: &Pose) -> Result<(), WorldError> {
        match self.holds(hand) {
            true => self.carry(hand, world_from_grip).map(|_| ()),
            false => {
                // An arm never placed starts where the first hold was made,
                // over the garment.
                let from = self.open_at[slot(hand)].unwrap_or(self.presented_at);
                self.clock_s += self.world.motion_s(&from, world_from_grip);
                self.open_at[slot(hand)] = Some(*world_from_grip);
                Ok(())
            }
        }
    }

    fn close(&mut self, hand: Hand) -> Result<bool, WorldError> {
        if self.holds(hand) {
            return Ok(true);
        }
        let at = self.open_at[slot(hand)].ok_or(WorldError::NotPlaced(hand.name()))?;
        Ok(self.close_at(hand, &at)?.succeeded)
    }

    fn open(&mut self, hand: Hand) -> Result<(), WorldError> {
        if let Some(at) = self.world_from_grip(hand) {
            self.release(hand)?;
            self.open_at[slot(hand)] = Some(at);
        }
        Ok(())
    }

    fn clock_s(&self) -> Real {
        self.clock_s
    }
}
