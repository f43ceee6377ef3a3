//! The coarse spring model and its static hanging solve (paper Section III).
//!
//! # Energy
//!
//! Over node positions `x_i` (world frame, metres):
//!
//! - springs: `½ k (l − l₀)²` in tension. In compression cloth buckles
//!   instead of resisting a push: the stiffness is `c k` with
//!   `c` = [`HangParams::compression_ratio`] ≪ 1 up to the buckling strain
//!   [`HangParams::buckling_strain`] (lower for longer springs, as Euler's
//!   load is), and past it the push stays at the buckling load (energy linear in the shortening), so a fold across a
//!   long spring costs little, as a real fold does;
//! - bending: the quadratic hinge energy of [`crate::cloth::bending`] over
//!   the model's triangles, with [`HangParams::bending_scale`] times the
//!   material's bending stiffness (the same code bends the dense cloth);
//! - gravity `Σ m_i g z_i` and the table penalty of [`crate::ambient`];
//! - the hold: a stiff spring `½ K |Σ w_i x_i − p|²` pulling the held point (a
//!   node, or a weighted point between nodes) to the gripper's point `p`;
//! - the flat grip, once the garment hangs: `½ k_g Σ_j (n·(x_j − p))²` over
//!   the nodes next to the held point, keeping the cloth there in the grip
//!   plane of normal `n`. It fixes the one free motion of a garment hanging
//!   from a point, the turn about the vertical;
//! - while lifting, a proximal term `½ Σ m_i/τ² |x_i − x_i⁻|²` towards the
//!   previous step's positions: one heavily damped backward-Euler step, which
//!   follows the garment along the path a slow lift takes and keeps every
//!   Newton system positive definite.
//!
//! # Procedure
//!
//! The model lies flat on the table, front up. The held point is raised
//! vertically in [`HangParams::lift_steps`] steps to a height where nothing
//! can touch the table (the longest spring path from the held point, plus a
//! margin), each step solved to a loose tolerance. Then the grip plane is
//! fitted to the hanging cloth around the held point, the proximal term is
//! dropped, and Newton solves the static equilibrium to
//! [`HangParams::residual_tolerance`] of a node's weight.
//!
//! Newton uses the exact Hessian; where it is not positive definite (springs
//! in compression) a multiple of the identity is added until the Cholesky
//! factorisation succeeds (Levenberg-Marquardt), and a backtracking line
//! search on the energy guarantees descent.

use std::ops::{AddAssign, SubAssign};

use drape_garment::GarmentModel;
use drape_geom::{Matrix3, Point3, Pose, Real, Rotation, Vector3};
use nalgebra::{DMatrix, DVector};

use crate::ambient::{GRAVITY_M_S2, Table};
use crate::cloth::bending::{self, BendingHinge};

/// The span at which [`HangParams::buckling_strain`] is given; a spring of
/// rest length `l₀` buckles at strain `ε (0.2 m / l₀)³`, i.e. at a load
/// falling as `1/l₀²`, as Euler's load of a strip does.
pub const BUCKLING_SPAN_M: Real = 0.2;

/// Half-width, as a strain, of the band over which a spring's stiffness
/// passes from compression to tension.
const SMOOTHING_STRAIN: Real = 1e-3;

/// The unit step in stiffness at zero extension, smoothed over `[0, 2 band]`
/// (on the tension side, so a push never meets more than the compression
/// stiffness) with the cubic smoothstep `S(t) = 3t² − 2t³`, `t = e/(2 band)`:
/// returns the energy `∫₀ᵉ∫₀ˣ S`, the force `∫₀ᵉ S` and the stiffness `S`, so
/// that a spring is `½k_c e² + (k − k_c)·energy`.
fn smoothed_step(e: Real, band: Real) -> (Real, Real, Real) {
    let width = 2.0 * band;
    if e <= 0.0 {
        (0.0, 0.0, 0.0)
    } else if e >= width {
        // ∫₀^w S = w/2 and ∫₀^w∫₀ˣ S = 0.15 w²; beyond, the step is 1.
        let past = e - width;
        (
            0.15 * width * width + 0.5 * width * past + 0.5 * past * past,
            past + 0.5 * width,
            1.0,
        )
    } else {
        let t = e / width;
        (
            width * width * (0.25 * t.powi(4) - 0.1 * t.powi(5)),
            width * (t.powi(3) - 0.5 * t.powi(4)),
            t * t * (3.0 - 2.0 * t),
        )
    }
}

/// Areal density over stretch stiffness of the `stiff` preset, s²/m
/// (0.5 kg/m² over 2000 N/m), at which [`HangParams::compression_ratio`] is
/// given.
///
/// The width a hanging cloth keeps is set by gravity against its resistance
/// to folding, not by how hard it is to stretch; the spring model has no
/// bending, and its pre-buckling compression stands in for that resistance.
/// With the ratio fixed, a light, stretchy cloth (the `soft` preset: 0.3
/// kg/m², 300 N/m) resisted folding four times less for its weight and hung
/// far narrower than the simulated soft cloth (silhouette width ~0.13 against
/// ~0.22 m); scaled by weight per stiffness, it resists as the stiff one does.
pub const REFERENCE_WEIGHT_PER_STIFFNESS: Real = 0.5 / 2000.0;

/// Parameters of the hanging solve. The defaults are what the prediction set
/// uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HangParams {
    /// Compression stiffness, before buckling, as a fraction of tension
    /// stiffness, for a cloth as heavy for its stretch stiffness as the
    /// `stiff` preset ([`REFERENCE_WEIGHT_PER_STIFFNESS`]); it scales with a
    /// material's weight per stiffness. 0.01: cloth shortens a hundred times
    /// more easily than it stretches, because it buckles into folds under a
    /// push.
    pub compression_ratio: Real,
    /// Shortening (as a fraction of the rest length) at which a spring of
    /// [`BUCKLING_SPAN_M`] buckles and its push stops growing; longer springs
    /// buckle sooner (see [`BUCKLING_SPAN_M`]). 0.01: cloth holds its width
    /// against small pushes, but folds freely, and a long sleeve folds at the
    /// elbow under its own weight.
    pub buckling_strain: Real,
    /// The model's bending stiffness over the material's (the quadratic
    /// hinge energy of [`crate::cloth::bending`] on the model's triangles).
    /// 2, chosen on tuning sets separate from the vision benchmark's scenes
    /// (20 node holds per material, world garments of perturbed sizes). In
    /// the cell as it is, the final state was right for 12 stiff and 7 soft
    /// holds of 20, against 8 and 7 without bending, 12 and 9 at 1, and 12
    /// and 7 at 3; in the cell before its contact coupling (`cloth`), 11 and
    /// 9, against 6 and 9 without bending, 8 and 9 at 1, 9 and 8 at 3, and 8
    /// and 8 at 10.
    /// A scale above 1 is plausible: a hinge of the coarse model spreads a
    /// fold over a triangle ~25 cm across, where cloth folds over a few
    /// centimetres, so the model's fold costs less than the cloth's.
    /// Without bending, only the compression springs resist folding, and
    /// they resist a fold either way alike.
    pub bending_scale: Real,
    /// Steps of the lift from flat to hanging free. 8 keeps each step's
    /// change small enough that every step converges in a few iterations.
    pub lift_steps: usize,
    /// Time scale of the proximal term while lifting, seconds. 0.05 s: the
    /// garment follows the gripper closely, as in a slow lift.
    pub lift_time_step_s: Real,
    /// Final force residual, as a fraction of the mean node weight.
    pub residual_tolerance: Real,
    /// Iteration cap per solve.
    pub max_iterations: usize,
}

impl Default for HangParams {
    fn default() -> Self {
        HangParams {
            compression_ratio: 0.01,
            buckling_strain: 0.01,
            bending_scale: 2.0,
            lift_steps: 8,
            lift_time_step_s: 0.05,
            residual_tolerance: 1e-7,
            max_iterations: 500,
        }
    }
}

/// Where the garment is held: a point of the model as weights over nodes
/// (one node with weight 1, or a point between nodes).
#[derive(Clone, Debug, PartialEq)]
pub struct Hold {
    /// `(node index, weight)`, weights positive and summing to 1.
    pub weights: Vec<(usize, Real)>,
}

impl Hold {
    /// Held at node `index` (0-based).
    pub fn node(index: usize) -> Hold {
        Hold {
            weights: vec![(index, 1.0)],
        }
    }

    /// Held midway between nodes `a` and `b` (0-based).
    pub fn midpoint(a: usize, b: usize) -> Hold {
        Hold {
            weights: vec![(a, 0.5), (b, 0.5)],
        }
    }

    fn point(&self, x: &[Point3]) -> Point3 {
        Point3::from(
            self.weights
                .iter()
                .map(|&(i, w)| x[i].coords * w)
                .sum::<Vector3>(),
        )
    }
}

/// What a solve reports about itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveDiagnostics {
    /// Newton iterations over the whole procedure.
    pub iterations: usize,
    /// Of which in the final static solve.
    pub final_iterations: usize,
    /// Largest net force on a node at the end, as a fraction of the mean node
    /// weight.
    pub residual_relative: Real,
    /// Whether the final solve met the tolerance.
    pub converged: bool,
}

/// A garment hanging at static equilibrium.
#[derive(Clone, Debug, PartialEq)]
pub struct HangingShape {
    /// Node positions in the grip frame (see `drape_garment`'s crate docs):
    /// origin at the held point, +Z down, +Y the cloth normal at the grip.
    pub nodes_in_grip: Vec<Point3>,
    /// Where the simulation's grip frame sat in its world (the table at
    /// z = 0), for figures.
    pub world_from_grip: Pose,
    /// How the solve went.
    pub diagnostics: SolveDiagnostics,
}

/// Errors of the hanging solve.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PhysicsError {
    /// The hold names no node or has bad weights.
    #[error("invalid hold: {0}")]
    BadHold(String),
    /// The lift's start displaces another number of nodes than the model has.
    #[error("invalid lift: {0}")]
    BadLift(String),
}

/// The energy of the model in a given situation.
struct Energy<'a> {
    model: &'a GarmentModel,
    params: &'a HangParams,
    table: Table,
    hold: &'a Hold,
    hold_target: Point3,
    /// A second held point and where it is pulled ([`hang_between`]).
    second: Option<(&'a Hold, Point3)>,
    hold_stiffness: Real,
    /// Grip plane normal and the nodes it applies to, once hanging.
    grip: Option<(Vector3, Vec<usize>, Real)>,
    /// Proximal anchor and per-node stiffness (m/τ²).
    proximal: Option<(Vec<Point3>, Vec<Real>)>,
    /// Bending hinges of the model's triangles, and their stiffness, N·m.
    hinges: Vec<BendingHinge>,
    bending_nm: Real,
}

impl Energy<'_> {
    /// Every held point and its target.
    fn holds(&self) -> impl Iterator<Item = (&Hold, Point3)> {
        std::iter::once((self.hold, self.hold_target)).chain(self.second)
    }

    fn value(&self, x: &[Point3]) -> Real {
        let mut e = 0.0;
        for s in &self.model.springs {
            let l = (x[s.a] - x[s.b]).norm();
            e += self.spring(s.stiffness_n_m, s.rest_length_m, l).0;
        }
        for (i, p) in x.iter().enumerate() {
            e += self.model.node_mass_kg[i] * GRAVITY_M_S2 * p.z + self.table.penalty(p.z).0;
        }
        for (hold, target) in self.holds() {
            e += 0.5 * self.hold_stiffness * (hold.point(x) - target).norm_squared();
        }
        if let Some((n, ring, k)) = &self.grip {
            e += ring
                .iter()
                .map(|&j| 0.5 * k * n.dot(&(x[j] - self.hold_target)).powi(2))
                .sum::<Real>();
        }
        e += self
            .hinges
            .iter()
            .map(|h| h.energy(x, self.bending_nm))
            .sum::<Real>();
        if let Some((anchor, k)) = &self.proximal {
            e += x
                .iter()
                .zip(anchor)
                .zip(k)
                .map(|((p, a), k)| 0.5 * k * (p - a).norm_squared())
                .sum::<Real>();
        }
        e
    }

    /// A spring's energy and its first and second derivative in its length.
    fn spring(&self, k: Real, rest_length: Real, length: Real) -> (Real, Real, Real) {
        let extension = length - rest_length;
        let k_compression = k * self.params.compression_ratio;
        // Euler: a strip's buckling load falls as 1/l₀², so the strain at
        // which it buckles falls as 1/l₀³.
        let strain = self.params.buckling_strain * (BUCKLING_SPAN_M / rest_length).powi(3);
        let buckle = -strain * rest_length;
        // The step from compression to tension stiffness is smoothed over a
        // small stretch: Newton then sees the stiffness a spring near its
        // rest length really has, instead of bouncing across the kink.
        let band = SMOOTHING_STRAIN * rest_length;
        let smooth = |e: Real| {
            let (energy, force, stiffness) = smoothed_step(e, band);
            let jump = k - k_compression;
            (
                0.5 * k_compression * e * e + jump * energy,
                k_compression * e + jump * force,
                k_compression + jump * stiffness,
            )
        };
        if extension >= buckle {
            smooth(extension)
        } else {
            // Past buckling the push stays at the buckling load.
            let (energy, load, _) = smooth(buckle);
            (energy + load * (extension - buckle), load, 0.0)
        }
    }
    /// Gradient and Hessian, dense over `3n` coordinates.
    fn gradient_hessian(&self, x: &[Point3], g: &mut DVector<Real>, h: &mut DMatrix<Real>) {
        g.fill(0.0);
        h.fill(0.0);
        let add_block = |h: &mut DMatrix<Real>, i: usize, j: usize, block: &Matrix3| {
            let mut view = h.fixed_view_mut::<3, 3>(3 * i, 3 * j);
            view += block;
        };
        for s in &self.model.springs {
            let d = x[s.a] - x[s.b];
            let l = d.norm();
            // Two nodes may meet (a symmetric hold folds the shoulders onto
            // each other); there the direction is undefined and the push nil.
            let u = if l > 1e-12 { d / l } else { Vector3::zeros() };
            let (_, tension, k) = self.spring(s.stiffness_n_m, s.rest_length_m, l);
            let f = tension * u;
            g.fixed_rows_mut::<3>(3 * s.a).add_assign(&f);
            g.fixed_rows_mut::<3>(3 * s.b).sub_assign(&f);
            let uu = u * u.transpose();
            // The geometric term, bounded where a spring has nearly vanished.
            let geometric = tension / l.max(0.01 * s.rest_length_m);
            let block = k * uu + geometric * (Matrix3::identity() - uu);
            add_block(h, s.a, s.a, &block);
            add_block(h, s.b, s.b, &block);
            add_block(h, s.a, s.b, &-block);
            add_block(h, s.b, s.a, &-block);
        }
        for (i, p) in x.iter().enumerate() {
            let (_, dz, dzz) = self.table.penalty(p.z);
            g[3 * i + 2] += self.model.node_mass_kg[i] * GRAVITY_M_S2 + dz;
            h[(3 * i + 2, 3 * i + 2)] += dzz;
        }
        for (hold, target) in self.holds() {
            let r = hold.point(x) - target;
            for &(i, wi) in &hold.weights {
                g.fixed_rows_mut::<3>(3 * i)
                    .add_assign(&(self.hold_stiffness * wi * r));
                for &(j, wj) in &hold.weights {
                    add_block(
                        h,
                        i,
                        j,
                        &(Matrix3::identity() * (self.hold_stiffness * wi * wj)),
                    );
                }
            }
        }
        if let Some((n, ring, k)) = &self.grip {
            let nn = n * n.transpose() * *k;
            for &j in ring {
                let along = n.dot(&(x[j] - self.hold_target));
                g.fixed_rows_mut::<3>(3 * j).add_assign(&(*k * along * n));
                add_block(h, j, j, &nn);
            }
        }
        for hinge in &self.hinges {
            let c = hinge.curvature_vector(x);
            for a in 0..4 {
                let i = hinge.vertices[a];
                g.fixed_rows_mut::<3>(3 * i)
                    .add_assign(&(c * (self.bending_nm * hinge.weights[a])));
                for b in 0..4 {
                    let j = hinge.vertices[b];
                    add_block(
                        h,
                        i,
                        j,
                        &(Matrix3::identity() * hinge.coefficient(a, b, self.bending_nm)),
                    );
                }
            }
        }
        if let Some((anchor, k)) = &self.proximal {
            for (i, (p, a)) in x.iter().zip(anchor).enumerate() {
                g.fixed_rows_mut::<3>(3 * i).add_assign(&(k[i] * (p - a)));
                add_block(h, i, i, &(Matrix3::identity() * k[i]));
            }
        }
    }
}

/// Largest per-node force norm in `g`.
fn max_node_force(g: &DVector<Real>) -> Real {
    (0..g.len() / 3)
        .map(|i| g.fixed_rows::<3>(3 * i).norm())
        .fold(0.0, Real::max)
}

/// Damped Newton with line search; returns (iterations, final max node force).
fn minimise(
    energy: &Energy,
    x: &mut [Point3],
    tolerance_n: Real,
    max_iterations: usize,
) -> (usize, Real) {
    let dofs = 3 * x.len();
    let mut g = DVector::zeros(dofs);
    let mut h = DMatrix::zeros(dofs, dofs);
    let mut trial = x.to_vec();
    for iteration in 0..max_iterations {
        energy.gradient_hessian(x, &mut g, &mut h);
        let force = max_node_force(&g);
        if force < tolerance_n {
            return (iteration, force);
        }
        let step = match h.clone().cholesky() {
            Some(cholesky) => cholesky.solve(&(-&g)),
            None => saddle_free_step(&h, &g),
        };
        let e0 = energy.value(x);
        let slope = g.dot(&step);
        let mut alpha = 1.0;
        loop {
            for (i, t) in trial.iter_mut().enumerate() {
                *t = x[i] + alpha * Vector3::new(step[3 * i], step[3 * i + 1], step[3 * i + 2]);
            }
            // The last term forgives round-off: near the solution the energy
            // decrease falls below what f64 resolves.
            if energy.value(&trial) <= e0 + 1e-4 * alpha * slope + 1e-13 * e0.abs() || alpha < 1e-10
            {
                break;
            }
            alpha *= 0.5;
        }
        x.copy_from_slice(&trial);
    }
    energy.gradient_hessian(x, &mut g, &mut h);
    (max_iterations, max_node_force(&g))
}

/// The Newton step with the Hessian's eigenvalues replaced by their absolute
/// values (floored): where the energy curves down, as at the unstable
/// symmetric shape of a garment held on its middle line, the step goes
/// downhill along that curvature instead of towards the saddle.
fn saddle_free_step(h: &DMatrix<Real>, g: &DVector<Real>) -> DVector<Real> {
    let eigen = nalgebra::SymmetricEigen::new(h.clone());
    let largest = eigen
        .eigenvalues
        .iter()
        .fold(0.0, |m: Real, v| m.max(v.abs()));
    let floor = 1e-9 * largest;
    let q = &eigen.eigenvectors;
    let mut coefficients = q.transpose() * g;
    for (c, lambda) in coefficients.iter_mut().zip(eigen.eigenvalues.iter()) {
        *c /= -lambda.abs().max(floor);
    }
    q * coefficients
}

/// How the garment is lifted from the table: the lift [`hang`] makes is
/// straight up from a garment laid flat ([`Lift::default`]). A hanging
/// garment has several rest shapes, and which one it comes to depends on
/// the lift; varying it samples them (`drape_predict`'s several shapes per
/// hold).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lift {
    /// Each node's displacement from the flat layout before the lift,
    /// metres (node k at index k − 1; empty: none): the garment not laid
    /// quite flat. A node is never put below the table.
    pub start_offsets: Vec<Vector3>,
    /// The lift's sway off the vertical, metres (its z is ignored): at
    /// fraction `s` of the lift the held point is `sway · sin(π s)` aside,
    /// so the lift ends straight above where it began.
    pub sway: Vector3,
}

/// Simulates the garment lifted straight up from the table at `hold` until
/// it hangs, and returns its static equilibrium in the grip frame.
pub fn hang(
    model: &GarmentModel,
    hold: &Hold,
    params: &HangParams,
) -> Result<HangingShape, PhysicsError> {
    hang_lifted(model, hold, params, &Lift::default())
}

/// [`hang`] with the lift given.
pub fn hang_lifted(
    model: &GarmentModel,
    hold: &Hold,
    params: &HangParams,
    lift: &Lift,
) -> Result<HangingShape, PhysicsError> {
    let n = model.nodes.len();
    check_hold(hold, n)?;
    check_lift(lift, n)?;
    let node_weight_n = model.mass_kg() * GRAVITY_M_S2 / n as Real;
    let mut x = lift_start(model, lift);
    let start = hold.point(&x);
    let lift_height = longest_spring_path(model, hold) * 1.1 + 0.05;
    let params = &for_material(params, &model.material);
    let mut energy = lift_energy(model, params, hold, start, node_weight_n);
    let mut iterations = lift_up(&mut energy, &mut x, lift, start, lift_height, node_weight_n);
    let ring = grip_ring(model, hold);
    let normal = fit_grip_normal(model, &x, hold, &ring, energy.hold_target);
    // Soft: the cloth 20 cm from a small grip may still bend out of its plane.
    energy.grip = Some((normal, ring, node_weight_n / 0.01));
    let (final_iterations, force) = minimise(
        &energy,
        &mut x,
        params.residual_tolerance * node_weight_n,
        params.max_iterations,
    );
    iterations += final_iterations;
    let world_from_grip = grip_frame(&normal, &energy.hold_target);
    let grip_from_world = world_from_grip.inverse();
    let residual_relative = force / node_weight_n;
    Ok(HangingShape {
        nodes_in_grip: x.iter().map(|p| grip_from_world * p).collect(),
        world_from_grip,
        diagnostics: SolveDiagnostics {
            iterations,
            final_iterations,
            residual_relative,
            converged: residual_relative < params.residual_tolerance,
        },
    })
}

/// Refuses a lift whose start displaces another number of nodes than the
/// model's `n` (none is fine).
fn check_lift(lift: &Lift, n: usize) -> Result<(), PhysicsError> {
    if !lift.start_offsets.is_empty() && lift.start_offsets.len() != n {
        return Err(PhysicsError::BadLift(format!(
            "its start displaces {} nodes; the model has {n}",
            lift.start_offsets.len()
        )));
    }
    Ok(())
}

/// The nodes on the table before the lift: the flat layout displaced by
/// the lift's start offsets, none below the table.
fn lift_start(model: &GarmentModel, lift: &Lift) -> Vec<Point3> {
    model
        .nodes
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let d = lift.start_offsets.get(i).copied().unwrap_or_default();
            Point3::new(p.x + d.x, p.y + d.y, d.z.max(0.0))
        })
        .collect()
}

/// The energy of the garment on the table held at `hold`, pulled to
/// `start`, with neither grip plane nor proximal anchor yet.
fn lift_energy<'a>(
    model: &'a GarmentModel,
    params: &'a HangParams,
    hold: &'a Hold,
    start: Point3,
    node_weight_n: Real,
) -> Energy<'a> {
    let total_weight_n = model.mass_kg() * GRAVITY_M_S2;
    let material = &model.material;
    Energy {
        model,
        params,
        // A resting node sinks 1 mm into the table.
        table: Table {
            z_m: 0.0,
            stiffness_n_m: node_weight_n / 1e-3,
        },
        hold,
        hold_target: start,
        second: None,
        // The held point gives by 10 µm under the whole garment's weight.
        hold_stiffness: total_weight_n / 1e-5,
        grip: None,
        proximal: None,
        hinges: bending::hinges(&model.triangles, &model.nodes),
        bending_nm: material.bending_stiffness_n_m * params.bending_scale,
    }
}

/// Lifts the held point from `start` to `lift_height` above it in the
/// energy's `lift_steps`, swaying as `lift` says, each step solved with
/// the proximal anchor at the previous step's shape to a tolerance of a
/// thousandth of `node_weight_n`; returns the Newton iterations taken. The
/// anchor is removed at the end.
fn lift_up(
    energy: &mut Energy,
    x: &mut [Point3],
    lift: &Lift,
    start: Point3,
    lift_height: Real,
    node_weight_n: Real,
) -> usize {
    let params = energy.params;
    let proximal_k = proximal_stiffness(energy.model, params);
    let mut iterations = 0;
    for step in 1..=params.lift_steps {
        let s = step as Real / params.lift_steps as Real;
        let sway = Vector3::new(lift.sway.x, lift.sway.y, 0.0) * (std::f64::consts::PI * s).sin();
        energy.hold_target = start + Vector3::z() * (lift_height * s) + sway;
        energy.proximal = Some((x.to_vec(), proximal_k.clone()));
        iterations += minimise(energy, x, 1e-3 * node_weight_n, params.max_iterations).0;
    }
    energy.proximal = None;
    iterations
}

/// The grip frame at `hold_target`: +Z down, +Y the grip `normal`,
/// X = Y × Z.
fn grip_frame(normal: &Vector3, hold_target: &Point3) -> Pose {
    let z_axis = -Vector3::z();
    let x_axis = normal.cross(&z_axis);
    let rotation = Rotation::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
        Matrix3::from_columns(&[x_axis, *normal, z_axis]),
    ));
    Pose::from_parts(hold_target.coords.into(), rotation)
}

/// The lift's proximal stiffness per node, `m / τ²`: one heavily damped
/// backward-Euler step of [`HangParams::lift_time_step_s`].
fn proximal_stiffness(model: &GarmentModel, params: &HangParams) -> Vec<Real> {
    model
        .node_mass_kg
        .iter()
        .map(|m| m / params.lift_time_step_s.powi(2))
        .collect()
}

/// Refuses a hold that names no node of the `n`, or whose weights are not
/// positive and summing to 1.
fn check_hold(hold: &Hold, n: usize) -> Result<(), PhysicsError> {
    let weight_sum: Real = hold.weights.iter().map(|w| w.1).sum();
    if hold.weights.is_empty()
        || hold
            .weights
            .iter()
            .any(|&(i, w)| i >= n || w.is_nan() || w <= 0.0)
        || (weight_sum - 1.0).abs() > 1e-9
    {
        return Err(PhysicsError::BadHold(format!(
            "weights {:?} must name nodes below {n}, be positive and sum to 1",
            hold.weights
        )));
    }
    Ok(())
}

/// `params` for `material`: the compression ratio scaled by its weight per
/// stiffness ([`REFERENCE_WEIGHT_PER_STIFFNESS`]).
fn for_material(params: &HangParams, material: &drape_garment::Material) -> HangParams {
    HangParams {
        compression_ratio: params.compression_ratio
            * (material.areal_density_kg_m2 / material.stretch_stiffness_n_m)
            / REFERENCE_WEIGHT_PER_STIFFNESS,
        ..*params
    }
}

/// The garment held at two points (paper Section VI: the shape to expect
/// after the second gripper's action), from the shape `start` it hangs in
/// from `first` alone (world frame, metres; a predicted state placed at the
/// first gripper, say).
///
/// The first held point stays where `start` has it. The second is drawn
/// from where `start` has it to `second_target` in
/// [`HangParams::lift_steps`] heavily damped steps, as a gripper carrying
/// it would, and the static equilibrium is then solved. There is no table:
/// the cell's grippers hold the garment in the air. Returns the node
/// positions, world frame, and how the final solve went.
pub fn hang_between(
    model: &GarmentModel,
    start: &[Point3],
    first: &Hold,
    second: &Hold,
    second_target: Point3,
    params: &HangParams,
) -> Result<(Vec<Point3>, SolveDiagnostics), PhysicsError> {
    let n = model.nodes.len();
    check_hold(first, n)?;
    check_hold(second, n)?;
    if start.len() != n {
        return Err(PhysicsError::BadHold(format!(
            "the start shape has {} nodes, the model {n}",
            start.len()
        )));
    }
    let node_weight_n = model.mass_kg() * GRAVITY_M_S2 / n as Real;
    let params = &for_material(params, &model.material);
    let mut x = start.to_vec();
    let from = second.point(&x);
    let mut energy = Energy {
        model,
        params,
        table: Table {
            z_m: Real::MIN,
            stiffness_n_m: 0.0,
        },
        hold: first,
        hold_target: first.point(&x),
        second: Some((second, from)),
        hold_stiffness: model.mass_kg() * GRAVITY_M_S2 / 1e-5,
        grip: None,
        proximal: None,
        hinges: bending::hinges(&model.triangles, &model.nodes),
        bending_nm: model.material.bending_stiffness_n_m * params.bending_scale,
    };
    let proximal_k = proximal_stiffness(model, params);
    let mut iterations = 0;
    for step in 1..=params.lift_steps {
        let f = step as Real / params.lift_steps as Real;
        energy.second = Some((second, from + (second_target - from) * f));
        energy.proximal = Some((x.clone(), proximal_k.clone()));
        iterations += minimise(&energy, &mut x, 1e-3 * node_weight_n, params.max_iterations).0;
    }
    energy.proximal = None;
    let (final_iterations, force) = minimise(
        &energy,
        &mut x,
        params.residual_tolerance * node_weight_n,
        params.max_iterations,
    );
    let residual_relative = force / node_weight_n;
    Ok((
        x,
        SolveDiagnostics {
            iterations: iterations + final_iterations,
            final_iterations,
            residual_relative,
            converged: residual_relative < params.residual_tolerance,
        },
    ))
}

/// The held nodes and their neighbours along structural springs.
fn grip_ring(model: &GarmentModel, hold: &Hold) -> Vec<usize> {
    let held: Vec<usize> = hold.weights.iter().map(|w| w.0).collect();
    let mut ring: Vec<usize> = model
        .springs
        .iter()
        .filter(|s| s.kind == drape_garment::SpringKind::Structural)
        .filter_map(|s| {
            if held.contains(&s.a) {
                Some(s.b)
            } else if held.contains(&s.b) {
                Some(s.a)
            } else {
                None
            }
        })
        .chain(held.iter().copied())
        .collect();
    ring.sort_unstable();
    ring.dedup();
    ring
}

/// The horizontal normal of the vertical grip plane through the held point,
/// on the side the front face looks toward.
///
/// A flat gripper that pinches the garment lying on the table does so with
/// its fingers pointing at the garment's middle (its layout centroid): the
/// cloth between the jaws runs across that direction, and once the gripper
/// is turned upright that across direction is horizontal, in the grip
/// plane. The same direction is found on the hanging model through the
/// local deformation gradient `F` (least squares over the ring nodes,
/// `x_j − x_h ≈ F (u_j − u_h)`): the grip plane contains `F a` (horizontal
/// part) for the layout direction `a` across the fingers. Fitting the plane
/// to the ring's scatter instead turned the model by up to 180° about the
/// vertical against the way the cloth was taken.
fn fit_grip_normal(
    model: &GarmentModel,
    x: &[Point3],
    hold: &Hold,
    ring: &[usize],
    held: Point3,
) -> Vector3 {
    let held_uv: nalgebra::Vector2<Real> = hold
        .weights
        .iter()
        .map(|&(i, w)| model.nodes[i].coords * w)
        .sum();
    // Area-weighted layout centroid.
    let (mut area, mut moment) = (0.0, nalgebra::Vector2::<Real>::zeros());
    for &[a, b, c] in &model.triangles {
        let (pa, pb, pc) = (model.nodes[a], model.nodes[b], model.nodes[c]);
        let t = 0.5 * (pb - pa).perp(&(pc - pa)).abs();
        area += t;
        moment += (pa.coords + pb.coords + pc.coords) * (t / 3.0);
    }
    let toward = moment / area.max(1e-300) - held_uv;
    let fingers = if toward.norm() > 1e-9 {
        toward.normalize()
    } else {
        nalgebra::Vector2::x()
    };
    let across = nalgebra::Vector2::new(-fingers.y, fingers.x);
    // F from the ring: minimise Σ |dx_j − F du_j|², F = (Σ dx duᵀ)(Σ du duᵀ)⁻¹.
    let mut xu = nalgebra::Matrix3x2::<Real>::zeros();
    let mut uu = nalgebra::Matrix2::<Real>::zeros();
    for &j in ring {
        let du = model.nodes[j].coords - held_uv;
        let dx = x[j] - held;
        xu += dx * du.transpose();
        uu += du * du.transpose();
    }
    let in_plane = uu
        .try_inverse()
        .map(|inverse| xu * inverse * across)
        .map(|v| Vector3::new(v.x, v.y, 0.0))
        .filter(|v| v.norm() > 1e-9)
        .unwrap_or_else(Vector3::x);
    let mut normal = in_plane.normalize().cross(&Vector3::z());
    // Front faces: area-weighted normal of the triangles touching the hold.
    let held_nodes: Vec<usize> = hold.weights.iter().map(|w| w.0).collect();
    let front: Vector3 = model
        .triangles
        .iter()
        .filter(|t| t.iter().any(|i| held_nodes.contains(i)))
        .map(|&[a, b, c]| (x[b] - x[a]).cross(&(x[c] - x[a])))
        .sum();
    if front.dot(&normal) < 0.0 {
        normal = -normal;
    }
    normal
}

/// The longest shortest path along springs from the held nodes, metres: no
/// node can hang lower than this below the held point.
fn longest_spring_path(model: &GarmentModel, hold: &Hold) -> Real {
    let n = model.nodes.len();
    let mut dist = vec![Real::INFINITY; n];
    for &(i, _) in &hold.weights {
        dist[i] = 0.0;
    }
    // Bellman-Ford: the graph is tiny.
    for _ in 0..n {
        for s in &model.springs {
            let (a, b, l) = (s.a, s.b, s.rest_length_m);
            dist[b] = dist[b].min(dist[a] + l);
            dist[a] = dist[a].min(dist[b] + l);
        }
    }
    dist.iter().copied().fold(0.0, Real::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use drape_garment::{GarmentSpec, Style};

    /// A crumpled configuration: springs in tension, in compression, on the
    /// table and off it.
    fn crumpled(model: &GarmentModel) -> Vec<Point3> {
        model
            .nodes
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let t = i as Real;
                Point3::new(
                    0.8 * p.x + 0.03 * t.sin(),
                    0.9 * p.y,
                    0.02 * (1.7 * t).cos(),
                )
            })
            .collect()
    }

    #[test]
    fn forces_are_the_negative_gradient_of_the_energy() {
        let model = GarmentModel::build(&GarmentSpec::with_defaults(Style::Pullover)).unwrap();
        for params in [
            HangParams::default(),
            HangParams {
                buckling_strain: 0.01,
                ..Default::default()
            },
        ] {
            let hold = Hold::midpoint(0, 1);
            // A second hold too, so its terms are checked (`hang_between`).
            let second = Hold::node(5);
            let x0 = crumpled(&model);
            let ring = grip_ring(&model, &hold);
            let energy = Energy {
                model: &model,
                params: &params,
                table: Table {
                    z_m: 0.0,
                    stiffness_n_m: 100.0,
                },
                hold: &hold,
                hold_target: Point3::new(0.1, 0.2, 0.3),
                second: Some((&second, Point3::new(-0.2, 0.1, 0.4))),
                hold_stiffness: 1e3,
                grip: Some((Vector3::new(0.6, 0.8, 0.0), ring, 5.0)),
                hinges: bending::hinges(&model.triangles, &model.nodes),
                bending_nm: 1e-3,
                proximal: Some((
                    x0.iter()
                        .map(|p| p + Vector3::new(0.01, 0.0, 0.02))
                        .collect(),
                    vec![3.0; x0.len()],
                )),
            };
            let n = 3 * x0.len();
            let (mut g, mut h) = (DVector::zeros(n), DMatrix::zeros(n, n));
            energy.gradient_hessian(&x0, &mut g, &mut h);
            let (mut g_plus, mut g_minus) = (DVector::zeros(n), DVector::zeros(n));
            let mut scratch = DMatrix::zeros(n, n);
            let step = 1e-6;
            for dof in 0..n {
                let mut x = x0.clone();
                x[dof / 3][dof % 3] += step;
                let e_plus = energy.value(&x);
                energy.gradient_hessian(&x, &mut g_plus, &mut scratch);
                x[dof / 3][dof % 3] -= 2.0 * step;
                let e_minus = energy.value(&x);
                energy.gradient_hessian(&x, &mut g_minus, &mut scratch);
                let fd = (e_plus - e_minus) / (2.0 * step);
                assert!(
                    (fd - g[dof]).abs() < 1e-6 * (1.0 + g[dof].abs()),
                    "dof {dof}: {fd} vs {}",
                    g[dof]
                );
                for other in 0..n {
                    let fd_h = (g_plus[other] - g_minus[other]) / (2.0 * step);
                    let tol = 1e-4 * (1.0 + h[(other, dof)].abs());
                    assert!(
                        (fd_h - h[(other, dof)]).abs() < tol,
                        "H[{other},{dof}]: {fd_h} vs {}",
                        h[(other, dof)]
                    );
                }
            }
        }
    }
}
