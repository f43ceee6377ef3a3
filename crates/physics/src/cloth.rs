//! Dense triangle cloth for the simulated cell, and its implicit relaxation.
//!
//! # Energies
//!
//! Positions `x` (metres, world frame, +Z up); the rest state is the garment's
//! flat layout `uv` (metres). The potential energy is
//!
//! `E(x) = E_membrane + E_bending + E_gravity + E_table + E_self`
//!
//! - [`membrane`]: orthotropic St Venant–Kirchhoff per triangle (stretch
//!   and shear; plane stress, stiffness in N/m);
//! - [`bending`]: the quadratic isometric bending energy on every interior
//!   edge (bending stiffness in N·m);
//! - gravity `Σ m_i g z_i` with lumped masses `m_i = ρ Σ_t A_t / 3`;
//! - the table: [`crate::ambient::Table`]'s one-sided penalty per vertex,
//!   with Coulomb friction (below);
//! - [`contact`]: vertex–triangle self-contact repulsion.
//!
//! Pinned vertices (the vertices between a gripper's jaws) are not unknowns:
//! each step places them exactly at their targets.
//!
//! # The relaxation
//!
//! Backward Euler with mass-proportional damping `α` (1/s),
//! `M (v⁺ − v)/h = f(x⁺) − α M v⁺ − D_f v⁺`, `x⁺ = x + h v⁺`, is the
//! minimiser of the incremental potential
//!
//! `Φ(x⁺) = (1 + hα)/(2h²) |x⁺ − x̂|²_M + ½ h⁻¹ |x⁺ − x|²_{D_f} + E(x⁺)`,
//! `x̂ = x + h v / (1 + hα)`.
//!
//! Each step takes Newton iterations on `Φ` with a backtracking (Armijo)
//! line search. An iteration first tries the exact membrane Hessian,
//! compressive stress and all. Where the cloth is compressed that has
//! negative curvature (the membrane about to buckle), which bending and the
//! mass term usually outweigh. When they do not, the Cholesky factorisation
//! ([`solver`], `faer`) finds the matrix indefinite and the iteration takes
//! the Hessian projected to be positive semi-definite element by element
//! instead (membrane: compressive stress clamped; bending: constant and
//! PSD), and so do the step's further iterations (a step does not undo the
//! compression; trying the exact one again cost a second factorisation
//! each time). Contact always contributes the Gauss–Newton block
//! `E″ (c cᵀ ⊗ n nᵀ)`, and the mass term makes the projected system
//! positive definite, so a step never fails on finite input. With the
//! projected Hessian alone, a hanging garment crept to rest, its force
//! residual shrinking by ~3 % a step: the default pullover held at
//! `node:15` took 121 steps to settle after its lift, at `node:19` with a
//! 1.5 cm edge 205 (23 s); trying the exact one first, 1 and 42 (4.6 s).
//! The symbolic analysis is done when the cloth is built; every step
//! refactors numerically into the same buffers
//! ([`ClothSim::solver_counts`]: none anew without contact, 8 analyses for
//! 240 factorisations in the fold test). Contact pairs come and go:
//! the pattern couples the pairs in contact when it was last analysed, and
//! is analysed anew when more than a few of the pairs in contact fall outside
//! it (see `System`). A pair outside it gets a diagonal bound in the
//! factorisation, and a few preconditioned conjugate-gradient iterations,
//! with the factorisation as the preconditioner, restore its exact block.
//! A step's Newton iterations (at most `newton_per_step`) stop early once
//! every free vertex's gradient of Φ is below `newton_tol` (0.2 %) of the
//! mean vertex weight, a tenth of the settle's force tolerance: a further
//! iteration would refine the step below anything the settle criterion sees.
//! Near rest and while a gripper carries the cloth, one iteration often
//! does; the default pullover's 0.7 m carry (`node:10`, stiff) took 12 s instead of
//! 16, to the same shape (docs/figures.md).
//! The iterations start where the step starts (the pins at their
//! targets). Starting them from the motion continued, `x + h v`, was tried:
//! it saved 9 % of the factorisations of the drift study's `node:10` run
//! and moved the carried garment by 10 cm RMS at the nodes, since a move's
//! two iterations from rest damp a swing that the warm start keeps.
//! Steps start small and grow
//! geometrically while the line search takes full steps (to `max_step_s`),
//! and shrink when it backtracks: large backward Euler steps are heavily
//! damped, which is what makes the relaxation settle where static Newton
//! stalls on the slack modes of a hanging cloth.
//!
//! Friction (lagged, regularised Coulomb): a vertex pressed on the table
//! with normal force `N` gets the tangential damping
//! `D_f = μ N / max(|v_t|, v_ε)` from the previous step, so it sticks when
//! slow and slides with force `μ N` when fast.
//!
//! # Settling
//!
//! [`ClothSim::settle`] steps until the cloth is at rest
//! ([`RelaxParams::at_rest`]): every free vertex moves slower than
//! `speed_tol_m_s` **and** the static force residual of every free vertex is
//! below `residual_tol` times its weight (speed alone would stop a swing at
//! its turning point) (on the table, the tangential
//! residual counts only beyond what friction `μ N` can hold). Both are
//! reported with the number of steps, factorisations and the wall time.
//!
//! That is static equilibrium ([`Rest::Equilibrium`], the default): the
//! scenes' hanging shapes and `drape bench hang`. A robot waiting for the
//! cloth after an action does not wait for it: [`Rest::Still`] ends the
//! settle once every free vertex has stayed within `speed_tol_m_s ×
//! window_s` of where it was for a window of simulated time (5 mm over
//! 0.5 s in the cell, a mean speed under 1 cm/s) and the last step was
//! slower than 1 cm/s, or at a cap of simulated seconds (10 s in the
//! cell, `drape_world::WorldParams::wait`). Waiting for equilibrium, a
//! release in the default episode took 153 s of simulated time, most of
//! it a creep at 0.4 mm/s with a 5 % force residual; the default
//! pullover's hand-over at `node:10` (stiff) came to stillness after 27 s
//! instead of 213 s, and ends at the 10 s cap 9.4 cm RMS at the 20 nodes
//! from the equilibrium shape, where moving the hold by 1 mm moves that
//! shape by 6.8 cm (docs/figures.md).

pub mod bending;
pub mod contact;
pub mod hanging;
pub mod membrane;
pub mod solver;

pub use hanging::{ClothShape, ClothShapes};

use std::time::Instant;

use drape_geom::{Matrix3, Point2, Point3, Pose, Real, Vector3};

use crate::ambient::{GRAVITY_M_S2, Table};
use bending::BendingHinge;
use contact::{ContactPair, EdgePair, PairContact, SelfContact, SpatialGrid};
use membrane::{MembraneElement, MembraneStiffness, block_index};
use solver::{BlockSpd, Slot, SolverError};

/// Errors of building or stepping a cloth.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClothError {
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {vertex}, but the mesh has {count} vertices")]
    BadIndex {
        /// Triangle index.
        triangle: usize,
        /// The offending vertex index.
        vertex: usize,
        /// Number of vertices.
        count: usize,
    },
    /// A triangle has (nearly) zero rest area.
    #[error("triangle {0} has zero rest area in the flat layout")]
    Degenerate(usize),
    /// A material value is not positive and finite.
    #[error("material field {field} must be positive and finite, got {value}")]
    Material {
        /// The field name.
        field: &'static str,
        /// Its value.
        value: Real,
    },
    /// The positions do not match the mesh.
    #[error("{got} positions given for a cloth of {expected} vertices")]
    PositionCount {
        /// Expected count.
        expected: usize,
        /// Given count.
        got: usize,
    },
    /// A position is NaN or infinite.
    #[error("position of vertex {0} is not finite")]
    NonFinite(usize),
    /// The linear solver failed.
    #[error(transparent)]
    Solver(#[from] SolverError),
}

/// The physical constants of a cloth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClothMaterial {
    /// Mass per rest area, kg/m².
    pub areal_density_kg_m2: Real,
    /// Stretch stiffness `Y` (Young's modulus × thickness) along both
    /// layout axes, N/m.
    pub stretch_n_m: Real,
    /// Poisson's ratio `ν` of the membrane (dimensionless, in [0, 0.5)).
    pub poisson: Real,
    /// In-plane shear stiffness, N/m.
    pub shear_n_m: Real,
    /// Bending stiffness `D`, N·m.
    pub bending_n_m: Real,
}

impl ClothMaterial {
    fn validate(&self) -> Result<(), ClothError> {
        let check = |field: &'static str, value: Real| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(ClothError::Material { field, value })
            }
        };
        check("areal_density_kg_m2", self.areal_density_kg_m2)?;
        check("stretch_n_m", self.stretch_n_m)?;
        check("shear_n_m", self.shear_n_m)?;
        check("bending_n_m", self.bending_n_m)?;
        if !(0.0..0.5).contains(&self.poisson) {
            return Err(ClothError::Material {
                field: "poisson",
                value: self.poisson,
            });
        }
        Ok(())
    }
}

/// A cloth's rest geometry and elements (immutable once built).
#[derive(Clone, Debug)]
pub struct Cloth {
    /// Rest positions in the flat layout, metres.
    pub rest_uv: Vec<Point2>,
    /// Triangles (vertex index triples).
    pub triangles: Vec<[usize; 3]>,
    /// Lumped vertex masses, kg.
    pub mass_kg: Vec<Real>,
    /// The material.
    pub material: ClothMaterial,
    /// Where neighbourhood is measured: cloth closer than
    /// [`SelfContact::exclusion_m`] here never repels, and a gripper's
    /// contact-free zone is measured here. The flat layout `(u, v, 0)` for a
    /// single sheet; a sewn garment's panels lie on each other in the
    /// layout, so its rest shape holds them apart ([`Cloth::with_rest_shape`]).
    pub rest_shape: Vec<Point3>,
    membrane: Vec<MembraneElement>,
    stiffness: MembraneStiffness,
    hinges: Vec<BendingHinge>,
}

impl Cloth {
    /// Builds the elements of a mesh with flat rest layout `rest_uv`.
    pub fn new(
        rest_uv: Vec<Point2>,
        triangles: Vec<[usize; 3]>,
        material: ClothMaterial,
    ) -> Result<Cloth, ClothError> {
        material.validate()?;
        let n = rest_uv.len();
        let mut membrane = Vec::with_capacity(triangles.len());
        let mut mass_kg = vec![0.0; n];
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&vertex) = tri.iter().find(|&&v| v >= n) {
                return Err(ClothError::BadIndex {
                    triangle: t,
                    vertex,
                    count: n,
                });
            }
            let element = MembraneElement::new(*tri, tri.map(|v| rest_uv[v]))
                .ok_or(ClothError::Degenerate(t))?;
            for &v in tri {
                mass_kg[v] += material.areal_density_kg_m2 * element.rest_area_m2 / 3.0;
            }
            membrane.push(element);
        }
        let hinges = bending::hinges(&triangles, &rest_uv);
        let rest_shape = rest_uv.iter().map(|p| Point3::new(p.x, p.y, 0.0)).collect();
        Ok(Cloth {
            stiffness: MembraneStiffness::new(
                material.stretch_n_m,
                material.poisson,
                material.shear_n_m,
            ),
            rest_uv,
            triangles,
            mass_kg,
            material,
            rest_shape,
            membrane,
            hinges,
        })
    }

    /// This cloth with neighbourhood measured in `rest_shape` (one point per
    /// vertex) instead of the flat layout: for panels sewn together, which
    /// lie on each other in the layout but are apart in the garment.
    pub fn with_rest_shape(mut self, rest_shape: Vec<Point3>) -> Result<Cloth, ClothError> {
        if rest_shape.len() != self.rest_uv.len() {
            return Err(ClothError::PositionCount {
                expected: self.rest_uv.len(),
                got: rest_shape.len(),
            });
        }
        if let Some(i) = rest_shape
            .iter()
            .position(|p| !p.coords.iter().all(|c| c.is_finite()))
        {
            return Err(ClothError::NonFinite(i));
        }
        self.rest_shape = rest_shape;
        Ok(self)
    }

    /// This cloth with its bending stiffness multiplied by `factor(h)` at
    /// each hinge `h` (`[edge start, edge end, opposite 1, opposite 2]`):
    /// where a garment bends harder than its fabric, along a seam or a hem,
    /// whose layers are stitched together. A factor must be positive and
    /// finite.
    pub fn with_stiffer_hinges(
        mut self,
        factor: impl Fn([usize; 4]) -> Real,
    ) -> Result<Cloth, ClothError> {
        for hinge in &mut self.hinges {
            let f = factor(hinge.vertices);
            if !(f.is_finite() && f > 0.0) {
                return Err(ClothError::Material {
                    field: "hinge stiffness factor",
                    value: f,
                });
            }
            // The energy is quadratic in the weights.
            hinge.weights = hinge.weights.map(|w| w * f.sqrt());
        }
        Ok(self)
    }

    /// The bending energy alone at `x`, J.
    pub fn bending_energy(&self, x: &[Point3]) -> Real {
        let d = self.material.bending_n_m;
        self.hinges.iter().map(|h| h.energy(x, d)).sum()
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.rest_uv.len()
    }

    /// Total mass, kg.
    pub fn total_mass_kg(&self) -> Real {
        self.mass_kg.iter().sum()
    }

    /// The unique mesh edges `(a, b)`, `a < b`, sorted.
    pub fn edges(&self) -> Vec<(usize, usize)> {
        mesh_edges(&self.triangles)
    }

    /// The largest engineering strain `|l/l₀ − 1|` over the mesh edges at
    /// positions `x` (0 for a mesh without edges).
    pub fn max_edge_strain(&self, x: &[Point3]) -> Real {
        self.edges()
            .iter()
            .map(|&(a, b)| {
                let rest_m = (self.rest_uv[a] - self.rest_uv[b]).norm();
                ((x[a] - x[b]).norm() / rest_m - 1.0).abs()
            })
            .fold(0.0, Real::max)
    }

    /// The flat layout placed in the world by `world_from_layout` (layout
    /// `(u, v)` ↦ `(u, v, 0)` in the layout frame).
    pub fn flat_positions(&self, world_from_layout: &Pose) -> Vec<Point3> {
        self.rest_uv
            .iter()
            .map(|p| world_from_layout * Point3::new(p.x, p.y, 0.0))
            .collect()
    }
}

/// The unique edges `(a, b)`, `a < b`, of `triangles`, sorted.
pub fn mesh_edges(triangles: &[[usize; 3]]) -> Vec<(usize, usize)> {
    let mut edges: Vec<(usize, usize)> = triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    edges
}

/// A rectangular `nx × ny` vertex grid over `[0, width] × [0, height]`
/// (row-major: vertex `j * nx + i`), each cell split along its rising
/// diagonal, as in the peers' hanging task. `None` if `nx` or `ny` < 2.
pub fn grid_mesh(
    nx: usize,
    ny: usize,
    width_m: Real,
    height_m: Real,
) -> Option<(Vec<Point2>, Vec<[usize; 3]>)> {
    if nx < 2 || ny < 2 {
        return None;
    }
    let uv = (0..ny)
        .flat_map(|j| {
            (0..nx).map(move |i| {
                Point2::new(
                    width_m * i as Real / (nx - 1) as Real,
                    height_m * j as Real / (ny - 1) as Real,
                )
            })
        })
        .collect();
    let mut triangles = Vec::with_capacity(2 * (nx - 1) * (ny - 1));
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let a = j * nx + i;
            triangles.push([a, a + 1, a + nx + 1]);
            triangles.push([a, a + nx + 1, a + nx]);
        }
    }
    Some((uv, triangles))
}

/// What the cloth lives in: gravity, the table and self-contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surroundings {
    /// Gravity along −Z, m/s². Default standard gravity.
    pub gravity_m_s2: Real,
    /// The table, if any. Default none.
    pub table: Option<Table>,
    /// Coulomb friction coefficient on the table. Default 0.5 (cotton on
    /// wood or laminate, 0.4–0.6).
    pub friction: Real,
    /// Self-contact, if enabled. Default none.
    pub self_contact: Option<SelfContact>,
}

impl Default for Surroundings {
    fn default() -> Self {
        Surroundings {
            gravity_m_s2: GRAVITY_M_S2,
            table: None,
            friction: 0.5,
            self_contact: None,
        }
    }
}

/// Parameters of the relaxation (plain data; defaults settle a hanging
/// garment in a few dozen steps).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelaxParams {
    /// Mass-proportional damping `α`, 1/s. Default 2 (the peers' air
    /// damping).
    pub damping_per_s: Real,
    /// First time step, s. Default 0.02.
    pub first_step_s: Real,
    /// Largest time step, s. Default 1: a step this long is nearly a damped
    /// Newton step on the static problem.
    pub max_step_s: Real,
    /// Smallest time step, s. Default 1e-4.
    pub min_step_s: Real,
    /// Step growth factor after a full (unbacktracked) step. Default 1.6.
    pub growth: Real,
    /// Newton iterations per time step, at most. Default 3.
    pub newton_per_step: usize,
    /// A time step's Newton iterations stop once every free vertex's
    /// gradient of the incremental potential is below this fraction of the
    /// mean vertex weight: the step's equations are then solved well within
    /// what the settle criterion ([`RelaxParams::residual_tol`]) can see.
    /// Default 0.002, a tenth of it. 0 takes every iteration.
    pub newton_tol: Real,
    /// Settled when every free vertex is slower than this, m/s. Default
    /// 0.01 (the peers' criterion).
    pub speed_tol_m_s: Real,
    /// Settled when every free vertex's force residual is below this
    /// fraction of its weight. Default 0.02.
    pub residual_tol: Real,
    /// Give up after this many steps. Default 400.
    pub max_steps: usize,
    /// When a settle ends: at static equilibrium (the default,
    /// [`RelaxParams::at_rest`]) or, a robot's wait, once the cloth looks
    /// still ([`Rest::Still`]).
    pub rest: Rest,
}

/// When [`ClothSim::settle`] ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rest {
    /// At static equilibrium: [`RelaxParams::at_rest`], slow **and** every
    /// force residual small. The hanging shapes of the scenes and of
    /// `drape bench hang` are these.
    Equilibrium,
    /// Still to the eye, or waited long enough: how long a robot waits for
    /// the cloth after an action. The cloth is still once the last step
    /// was slower than [`RelaxParams::speed_tol_m_s`] everywhere **and**
    /// every free vertex has stayed within `speed_tol_m_s × window_s` of
    /// where it was for `window_s` simulated seconds (a mean speed under
    /// the tolerance over the window: 5 mm in 0.5 s at 1 cm/s). A swing's
    /// turning point is not still, since the cloth does not stay near it
    /// for a window comparable with the swing; a creep at 0.4 mm/s towards
    /// equilibrium with a 5 % force residual is, as a camera or a person
    /// watching would judge, where [`Rest::Equilibrium`] waits it out for
    /// minutes of simulated time. Static equilibrium counts as still. The
    /// wait ends at `cap_s` simulated seconds in any case (the report then
    /// says not settled): a robot proceeds after a bounded wait.
    Still {
        /// The window over which the cloth must stay put, s.
        window_s: Real,
        /// The longest wait, simulated seconds.
        cap_s: Real,
    },
}

/// The stillness test of [`Rest::Still`] over a settle's steps: the
/// positions the free vertices must stay near and since when.
#[derive(Clone, Debug)]
pub struct Stillness {
    anchor: Vec<Point3>,
    anchor_s: Real,
}

impl Stillness {
    /// Starts the window at positions `x` at simulated time 0.
    pub fn new(x: &[Point3]) -> Stillness {
        Stillness {
            anchor: x.to_vec(),
            anchor_s: 0.0,
        }
    }

    /// After a step ending at simulated time `t_s` at positions `x`
    /// (`free[i]` when vertex `i` is free), with the step's largest speed
    /// `speed_m_s`: whether the cloth is still (see [`Rest::Still`]). A free
    /// vertex farther than `speed_tol_m_s × window_s` from the anchor
    /// restarts the window here.
    pub fn still(
        &mut self,
        x: &[Point3],
        free: impl Fn(usize) -> bool,
        t_s: Real,
        speed_m_s: Real,
        speed_tol_m_s: Real,
        window_s: Real,
    ) -> bool {
        let reach = speed_tol_m_s * window_s;
        let moved = (0..x.len()).any(|i| free(i) && (x[i] - self.anchor[i]).norm() > reach);
        if moved {
            self.anchor.copy_from_slice(x);
            self.anchor_s = t_s;
            return false;
        }
        speed_m_s < speed_tol_m_s && t_s - self.anchor_s >= window_s - 1e-12
    }
}

impl Default for RelaxParams {
    fn default() -> Self {
        RelaxParams {
            damping_per_s: 2.0,
            first_step_s: 0.02,
            max_step_s: 1.0,
            min_step_s: 1e-4,
            growth: 1.6,
            newton_per_step: 3,
            newton_tol: 0.002,
            speed_tol_m_s: 0.01,
            residual_tol: 0.02,
            max_steps: 400,
            rest: Rest::Equilibrium,
        }
    }
}

impl RelaxParams {
    /// The settle criterion: the cloth is at rest after a step when every
    /// free vertex is slower than [`RelaxParams::speed_tol_m_s`] **and**
    /// every free vertex's static force residual is below
    /// [`RelaxParams::residual_tol`] of its weight. Speed alone would stop
    /// a swing at its turning point, where the cloth stands still for an
    /// instant far from equilibrium; the residual there is the pull back.
    pub fn at_rest(&self, step: &StepReport) -> bool {
        step.max_speed_m_s < self.speed_tol_m_s && step.max_residual < self.residual_tol
    }
}

/// Most conjugate-gradient iterations per Newton solve that restore the
/// contact coupling the factorised matrix lacks (see
/// `ClothSim::solve_coupled`), and the relative residual at which they stop.
/// 8 and 1 %: a hem-corner hold of the default pullover then meets the 2 %
/// force criterion at the end of its settle (with 3 iterations and 10⁻⁶ it
/// ends at 6 %; before the coupling, at 55 %).
const COUPLED_CG_ITERATIONS: usize = 8;
const COUPLED_CG_TOLERANCE: Real = 1e-2;

fn dot(a: &[Real], b: &[Real]) -> Real {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Diagnostics of one time step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// The step length used, s.
    pub step_s: Real,
    /// The line-search fraction of the last Newton iteration (1 = full).
    pub line_search: Real,
    /// Largest free-vertex speed after the step, m/s.
    pub max_speed_m_s: Real,
    /// Largest free-vertex static force residual over its weight.
    pub max_residual: Real,
    /// Self-contact candidate pairs this step.
    pub contact_pairs: usize,
    /// Whether a longer line-search fraction that lowered the energy was
    /// refused only because it pushed a vertex through the cloth: the step
    /// was shortened by contact, not by the nonlinearity of the forces.
    pub contact_limited: bool,
}

/// Diagnostics of a settle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettleReport {
    /// Whether the settle's criterion ([`RelaxParams::rest`]) was met: not
    /// at the step limit nor at a wait's cap.
    pub settled: bool,
    /// Time steps taken.
    pub steps: usize,
    /// Numeric Cholesky factorisations.
    pub factorizations: usize,
    /// Simulated time, s.
    pub simulated_s: Real,
    /// Largest free-vertex speed at the end, m/s.
    pub max_speed_m_s: Real,
    /// Largest free-vertex force residual over its weight at the end.
    pub max_residual: Real,
    /// Wall time of the settle, s (diagnostic only).
    pub wall_s: Real,
}

/// Vertices held by a gripper, with their positions in the grip frame.
#[derive(Clone, Debug, PartialEq)]
pub struct GripAttachment {
    /// `(vertex, p_in_grip)` pairs.
    pub vertices: Vec<(usize, Point3)>,
}

/// Which membrane Hessian a Newton iteration assembles (see the module
/// docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MembraneHessian {
    /// Compressive stress and all: negative curvature where the cloth is
    /// compressed.
    Exact,
    /// Compressive stress clamped to zero: positive semi-definite.
    Projected,
}

/// Most of the pairs in contact that the factorised pattern may leave
/// uncoupled before it is analysed anew (see [`System`]).
const MAX_UNCOUPLED_SHARE: Real = 0.05;

/// The Newton system matrix, its pattern and where each element's blocks
/// live in it.
///
/// The pattern couples the vertex pairs of every triangle and bending
/// stencil, and the members of the contact pairs it was last analysed for.
/// A pair in contact whose members the pattern couples gets its exact
/// Gauss–Newton block in the factorisation; the others get a diagonal bound
/// there and their coupling from `ClothSim::solve_coupled`. Contact pairs
/// come and go, so the pattern is analysed anew (about a factorisation's
/// cost: 10 ms at 2625 vertices) only when too many fall outside it.
#[derive(Clone)]
struct System {
    matrix: BlockSpd,
    membrane_slots: Vec<[Slot; 6]>,
    diagonal_slots: Vec<Slot>,
    /// The constant bending Hessian, in the matrix's value layout.
    bending_values: Vec<Real>,
    /// The contact vertex pairs `(a, b)`, `a < b`, the pattern couples
    /// besides the elements' (sorted).
    contact_blocks: Vec<(usize, usize)>,
}

impl System {
    /// The system of `cloth`, coupling `contact_blocks` too.
    fn new(cloth: &Cloth, contact_blocks: Vec<(usize, usize)>) -> Result<System, SolverError> {
        let n = cloth.n_vertices();
        let pairs = cloth
            .triangles
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[0], t[2])])
            .chain(cloth.hinges.iter().map(|h| (h.vertices[2], h.vertices[3])))
            .chain(contact_blocks.iter().copied());
        let mut matrix = BlockSpd::new(n, pairs)?;
        let slot = |m: &BlockSpd, a: usize, b: usize| {
            m.slot(a, b).expect("pattern holds every element pair")
        };
        let membrane_slots = cloth
            .membrane
            .iter()
            .map(|e| {
                let v = e.vertices;
                let mut s = [slot(&matrix, v[0], v[0]); 6];
                for a in 0..3 {
                    for b in a..3 {
                        s[block_index(a, b)] = slot(&matrix, v[a], v[b]);
                    }
                }
                s
            })
            .collect();
        let diagonal_slots = (0..n).map(|i| slot(&matrix, i, i)).collect();
        // The bending Hessian is constant: assemble it once.
        matrix.clear();
        let d = cloth.material.bending_n_m;
        for h in &cloth.hinges {
            for i in 0..4 {
                for j in i..4 {
                    let (a, b) = (h.vertices[i], h.vertices[j]);
                    let c = h.coefficient(i, j, d);
                    matrix.add(slot(&matrix, a, b), &(Matrix3::identity() * c));
                }
            }
        }
        let bending_values = matrix.values.clone();
        Ok(System {
            matrix,
            membrane_slots,
            diagonal_slots,
            bending_values,
            contact_blocks,
        })
    }

    /// Adds the exact Gauss–Newton block `E″ (c cᵀ ⊗ n nᵀ)` of `contact`
    /// over its free members, if the pattern couples them all; otherwise
    /// adds nothing and returns false.
    fn add_exact(&mut self, contact: &PairContact, pinned: &[Option<Point3>]) -> bool {
        let nn = contact.normal * contact.normal.transpose() * contact.stiffness;
        let free = |a: usize| pinned[contact.members[a]].is_none();
        let mut slots = [[None; 4]; 4];
        for a in 0..4 {
            for b in 0..4 {
                let (i, j) = (contact.members[a], contact.members[b]);
                if free(a) && free(b) && i <= j {
                    match self.matrix.slot(i, j) {
                        Some(slot) => slots[a][b] = Some(slot),
                        None => return false,
                    }
                }
            }
        }
        for (a, row) in slots.iter().enumerate() {
            for (b, slot) in row.iter().enumerate() {
                if let Some(slot) = slot {
                    // A diagonal block reads one triangle only, so two
                    // members at one vertex add twice, as they should.
                    let w = contact.coefficients[a] * contact.coefficients[b];
                    self.matrix.add(*slot, &(nn * w));
                }
            }
        }
        true
    }
}

/// Reusable buffers and the factorised system.
#[derive(Clone)]
struct Workspace {
    system: System,
    gradient: Vec<Vector3>,
    x_start: Vec<Point3>,
    x_hat: Vec<Point3>,
    x_trial: Vec<Point3>,
    dx: Vec<Real>,
    rhs: Vec<Real>,
    friction: Vec<Real>,
    pairs: Vec<ContactPair>,
    /// Edge–edge candidate pairs this step, found near `pairs`.
    edge_pairs: Vec<EdgePair>,
    /// The pairs in contact at the last assembly that the pattern does not
    /// couple and that have no pinned vertex, whose exact Gauss–Newton
    /// coupling `solve_coupled` restores.
    couplings: Vec<PairContact>,
    /// The pattern is analysed anew, coupling every pair in contact, when
    /// more than this share of them is left to `solve_coupled`.
    max_uncoupled_share: Real,
    /// What `pairs` were found for: positions, exemptions, parameters.
    pairs_found_for: (Vec<Point3>, Vec<bool>, Option<SelfContact>),
    grid: SpatialGrid,
}

/// A cloth in motion: positions, velocities, pins and the solver state.
/// A clone goes on from the same state (a test rig's branch point).
#[derive(Clone)]
pub struct ClothSim {
    /// The cloth.
    pub cloth: Cloth,
    /// Positions, metres (world frame).
    pub x: Vec<Point3>,
    /// Velocities, m/s.
    pub v: Vec<Vector3>,
    /// The surroundings.
    pub surroundings: Surroundings,
    pins: Vec<Option<Point3>>,
    /// The other ends of the mesh edges at each vertex.
    vertex_edges: Vec<Vec<usize>>,
    /// Vertices within the self-contact grip zone of a pinned vertex.
    contact_exempt: Vec<bool>,
    step_s: Real,
    factorizations: usize,
    /// Symbolic analyses of the pattern since the cloth was built (after
    /// the first, at [`ClothSim::new`]).
    analyses: usize,
    ws: Workspace,
}

impl ClothSim {
    /// A cloth at rest at positions `x`.
    pub fn new(
        cloth: Cloth,
        x: Vec<Point3>,
        surroundings: Surroundings,
    ) -> Result<ClothSim, ClothError> {
        let n = cloth.n_vertices();
        if x.len() != n {
            return Err(ClothError::PositionCount {
                expected: n,
                got: x.len(),
            });
        }
        if let Some(i) = x
            .iter()
            .position(|p| !p.coords.iter().all(|c| c.is_finite()))
        {
            return Err(ClothError::NonFinite(i));
        }
        let system = System::new(&cloth, Vec::new())?;
        let mut vertex_edges = vec![Vec::new(); n];
        for (a, b) in cloth.edges() {
            vertex_edges[a].push(b);
            vertex_edges[b].push(a);
        }
        Ok(ClothSim {
            vertex_edges,
            v: vec![Vector3::zeros(); n],
            ws: Workspace {
                system,
                gradient: vec![Vector3::zeros(); n],
                x_start: x.clone(),
                x_hat: x.clone(),
                x_trial: x.clone(),
                dx: vec![0.0; 3 * n],
                rhs: vec![0.0; 3 * n],
                friction: vec![0.0; n],
                pairs: Vec::new(),
                edge_pairs: Vec::new(),
                couplings: Vec::new(),
                max_uncoupled_share: MAX_UNCOUPLED_SHARE,
                pairs_found_for: (Vec::new(), Vec::new(), None),
                grid: SpatialGrid::default(),
            },
            x,
            cloth,
            surroundings,
            pins: vec![None; n],
            contact_exempt: vec![false; n],
            step_s: RelaxParams::default().first_step_s,
            factorizations: 0,
            analyses: 0,
        })
    }

    /// Pins `vertex` at `target` (it is placed there at the next step).
    pub fn pin(&mut self, vertex: usize, target: Point3) {
        self.pins[vertex] = Some(target);
    }

    /// Frees `vertex`.
    pub fn unpin(&mut self, vertex: usize) {
        self.pins[vertex] = None;
    }

    /// The pin target of `vertex`, if pinned.
    pub fn pin_target(&self, vertex: usize) -> Option<Point3> {
        self.pins[vertex]
    }

    /// Attaches `vertices` to a gripper at `world_from_grip`: they keep their
    /// current positions relative to the grip and are pinned there.
    pub fn attach(&mut self, vertices: &[usize], world_from_grip: &Pose) -> GripAttachment {
        let grip_from_world = world_from_grip.inverse();
        let attachment = GripAttachment {
            vertices: vertices
                .iter()
                .map(|&v| (v, grip_from_world * self.x[v]))
                .collect(),
        };
        self.move_attachment(&attachment, world_from_grip);
        attachment
    }

    /// Moves the pins of `attachment` to follow the gripper at `world_from_grip`.
    pub fn move_attachment(&mut self, attachment: &GripAttachment, world_from_grip: &Pose) {
        let newly = attachment
            .vertices
            .iter()
            .any(|&(v, _)| self.pins[v].is_none());
        for &(v, p_in_grip) in &attachment.vertices {
            self.pins[v] = Some(world_from_grip * p_in_grip);
        }
        if newly {
            self.update_contact_exemption();
        }
    }

    /// Marks the vertices in the self-contact grip zone of any pinned vertex.
    fn update_contact_exemption(&mut self) {
        let zone = self
            .surroundings
            .self_contact
            .map_or(0.0, |c| c.grip_zone_m);
        let rest = &self.cloth.rest_shape;
        let pinned: Vec<usize> = (0..rest.len())
            .filter(|&i| self.pins[i].is_some())
            .collect();
        for (i, exempt) in self.contact_exempt.iter_mut().enumerate() {
            *exempt = pinned.iter().any(|&p| (rest[i] - rest[p]).norm() < zone);
        }
    }

    /// Frees every vertex of `attachment`.
    pub fn detach(&mut self, attachment: &GripAttachment) {
        for &(v, _) in &attachment.vertices {
            self.pins[v] = None;
        }
        self.update_contact_exemption();
    }

    /// Total potential energy `E(x)`, J, with self-contact evaluated over the
    /// candidate pairs of `x` itself.
    pub fn potential_energy(&mut self, x: &[Point3]) -> Real {
        self.find_contacts(x);
        self.energy_with_pairs(x)
    }

    /// `∂E/∂x` into `gradient` (length = vertices), with the same contact
    /// pairs as [`ClothSim::potential_energy`].
    pub fn potential_gradient(&mut self, x: &[Point3], gradient: &mut [Vector3]) {
        self.find_contacts(x);
        gradient.iter_mut().for_each(|g| *g = Vector3::zeros());
        self.add_energy_gradient(x, gradient);
    }

    /// The candidate pairs at `x` into `self.ws.pairs`. A step ends by
    /// finding them at its result (for the residual) and the next starts
    /// from the same positions unless a pin moved, so the last search is
    /// reused when nothing it depends on changed.
    fn find_contacts(&mut self, x: &[Point3]) {
        let (last_x, last_exempt, last_params) = &self.ws.pairs_found_for;
        if last_x.as_slice() == x
            && *last_exempt == self.contact_exempt
            && *last_params == self.surroundings.self_contact
        {
            return;
        }
        match self.surroundings.self_contact {
            Some(params) => contact::find_pairs(
                x,
                &self.cloth.triangles,
                &self.cloth.rest_shape,
                &self.contact_exempt,
                &params,
                &mut self.ws.grid,
                &mut self.ws.pairs,
            ),
            None => self.ws.pairs.clear(),
        }
        match self.surroundings.self_contact {
            Some(params) => contact::find_edge_pairs(
                x,
                &self.cloth.triangles,
                &self.ws.pairs,
                &self.vertex_edges,
                &self.cloth.rest_shape,
                &params,
                &mut self.ws.edge_pairs,
            ),
            None => self.ws.edge_pairs.clear(),
        }
        let (last_x, last_exempt, last_params) = &mut self.ws.pairs_found_for;
        last_x.clear();
        last_x.extend_from_slice(x);
        last_exempt.clone_from(&self.contact_exempt);
        *last_params = self.surroundings.self_contact;
    }

    fn energy_with_pairs(&self, x: &[Point3]) -> Real {
        let c = &self.cloth;
        let mut e: Real = c.membrane.iter().map(|m| m.energy(x, &c.stiffness)).sum();
        e += c
            .hinges
            .iter()
            .map(|h| h.energy(x, c.material.bending_n_m))
            .sum::<Real>();
        let g = self.surroundings.gravity_m_s2;
        for (i, p) in x.iter().enumerate() {
            e += c.mass_kg[i] * g * p.z;
            if let Some(table) = &self.surroundings.table {
                e += table.penalty(p.z).0;
            }
        }
        e + self.contacts(x).map(|contact| contact.energy).sum::<Real>()
    }

    /// The candidate pairs (vertex–triangle, then edge–edge) within the
    /// contact thickness at `x`.
    fn contacts<'a>(&'a self, x: &'a [Point3]) -> impl Iterator<Item = PairContact> + 'a {
        let params = self.surroundings.self_contact;
        let triangles = &self.cloth.triangles;
        let vertex = self.ws.pairs.iter().filter_map(move |pair| {
            params.and_then(|p| contact::evaluate_pair(pair, x, triangles, &p))
        });
        let edge =
            self.ws.edge_pairs.iter().filter_map(move |pair| {
                params.and_then(|p| contact::evaluate_edge_pair(pair, x, &p))
            });
        vertex.chain(edge)
    }

    /// Adds `∂E/∂x` to `gradient`.
    fn add_energy_gradient(&self, x: &[Point3], gradient: &mut [Vector3]) {
        let c = &self.cloth;
        for m in &c.membrane {
            m.add_gradient(x, &c.stiffness, gradient);
        }
        for h in &c.hinges {
            h.add_gradient(x, c.material.bending_n_m, gradient);
        }
        let g = self.surroundings.gravity_m_s2;
        for (i, p) in x.iter().enumerate() {
            gradient[i].z += c.mass_kg[i] * g;
            if let Some(table) = &self.surroundings.table {
                gradient[i].z += table.penalty(p.z).1;
            }
        }
        for contact in self.contacts(x) {
            let push = contact.force * contact.normal;
            for (&v, &coefficient) in contact.members.iter().zip(&contact.coefficients) {
                gradient[v] -= coefficient * push;
            }
        }
    }

    /// The incremental potential Φ at `x` for the current step (see the
    /// module docs), with inertia coefficient `mu_i = m_i (1 + hα)/h²`.
    fn incremental_potential(&self, x: &[Point3], inertia: Real, h: Real) -> Real {
        let mut phi = self.energy_with_pairs(x);
        for i in 0..x.len() {
            if self.pins[i].is_some() {
                continue;
            }
            phi += 0.5 * inertia * self.cloth.mass_kg[i] * (x[i] - self.ws.x_hat[i]).norm_squared();
            let d = x[i] - self.ws.x_start[i];
            phi += 0.5 * self.ws.friction[i] / h * (d.x * d.x + d.y * d.y);
        }
        phi
    }

    /// Static force residual of free vertex `i` over `weight`, the mean
    /// vertex weight (boundary vertices carry a fraction of an interior
    /// one's mass), with the energy gradient in `self.ws.gradient`.
    fn residual_of(&self, i: usize, weight: Real) -> Real {
        let f = -self.ws.gradient[i];
        let mut tangential = (f.x * f.x + f.y * f.y).sqrt();
        if let Some(table) = &self.surroundings.table {
            let normal = -table.penalty(self.x[i].z).1;
            tangential = (tangential - self.surroundings.friction * normal).max(0.0);
        }
        (tangential * tangential + f.z * f.z).sqrt() / weight
    }

    /// One backward Euler step of length `h` (seconds).
    pub fn step(&mut self, h: Real, params: &RelaxParams) -> Result<StepReport, ClothError> {
        let alpha = params.damping_per_s;
        let inertia = (1.0 + h * alpha) / (h * h);
        self.start_step(h, alpha);
        let mut line_search = 1.0;
        let mut contact_limited = false;
        let weight = self.mean_vertex_weight();
        let mut membrane = MembraneHessian::Exact;
        for iteration in 0..params.newton_per_step.max(1) {
            if iteration > 0 && self.step_converged(inertia, h, params.newton_tol * weight) {
                break;
            }
            self.factorize_newton_system(inertia, h, &mut membrane)?;
            let mut dx = std::mem::take(&mut self.ws.dx);
            let (rhs_norm, slope) = self.newton_direction(inertia, h, &mut dx);
            let scale = self.trust_region_scale(&dx);
            let accepted = self.backtrack(&dx, inertia, h, scale, slope, &mut contact_limited);
            self.ws.dx = dx;
            line_search = accepted.map_or(0.0, |t| t / scale);
            if accepted.is_some() {
                std::mem::swap(&mut self.x, &mut self.ws.x_trial);
            }
            if accepted.is_none() || rhs_norm < 1e-14 {
                break;
            }
        }
        let (max_speed, max_residual) = self.finish_step(h, weight);
        Ok(StepReport {
            step_s: h,
            line_search,
            max_speed_m_s: max_speed,
            max_residual,
            contact_pairs: self.ws.pairs.len(),
            contact_limited,
        })
    }

    /// The step's start: its positions, the friction coefficients from
    /// them, the predicted positions `x̂` (the pinned vertices moved to
    /// their targets) and the contact candidates.
    fn start_step(&mut self, h: Real, alpha: Real) {
        let n = self.cloth.n_vertices();
        self.ws.x_start.copy_from_slice(&self.x);
        // Friction coefficients from the state at the start of the step.
        for i in 0..n {
            self.ws.friction[i] = match &self.surroundings.table {
                Some(table) => {
                    let normal = -table.penalty(self.x[i].z).1;
                    let vt = (self.v[i].x.powi(2) + self.v[i].y.powi(2)).sqrt();
                    self.surroundings.friction * normal / vt.max(1e-3)
                }
                None => 0.0,
            };
        }
        for i in 0..n {
            match self.pins[i] {
                Some(target) => {
                    self.x[i] = target;
                    self.ws.x_hat[i] = target;
                }
                None => self.ws.x_hat[i] = self.x[i] + self.v[i] * (h / (1.0 + h * alpha)),
            }
        }
        // Contact candidates, and the side of its triangle each vertex is on,
        // from the configuration the Newton iterations start from: the
        // pinned vertices already at their new targets. Recording the sides
        // before the pins move would let a jaw vertex that its gripper
        // carried across a nearby triangle fail the side test at every
        // line-search fraction, freezing the cloth while the pins move on.
        let x = std::mem::take(&mut self.x);
        self.find_contacts(&x);
        self.x = x;
    }

    /// Assembles and factorises the Newton system at `self.x`, with the
    /// membrane's Hessian as `membrane` says, switching it to the projected
    /// one for good when the exact one does not factorise.
    fn factorize_newton_system(
        &mut self,
        inertia: Real,
        h: Real,
        membrane: &mut MembraneHessian,
    ) -> Result<(), ClothError> {
        let x = std::mem::take(&mut self.x);
        self.assemble(&x, inertia, h, *membrane)?;
        self.factorizations += 1;
        if self.ws.system.matrix.factorize().is_err() {
            // Compressed cloth about to buckle, with too little bending
            // and inertia to hold it: this iteration, and the step's
            // further ones (a step does not undo the compression), take
            // the projected Hessian, positive definite by construction.
            *membrane = MembraneHessian::Projected;
            self.assemble(&x, inertia, h, *membrane)?;
            self.factorizations += 1;
            self.ws.system.matrix.factorize()?;
        }
        self.x = x;
        Ok(())
    }

    /// The Newton step into `dx`, with the right-hand side `−∇Φ` (in
    /// `self.ws.rhs`); returns the right-hand side's norm and the
    /// directional derivative of Φ along `dx` (negative: a descent
    /// direction).
    fn newton_direction(&mut self, inertia: Real, h: Real, dx: &mut [Real]) -> (Real, Real) {
        // Right-hand side: −∇Φ (zero on pinned vertices).
        for i in 0..self.cloth.n_vertices() {
            let g = self.incremental_gradient(i, inertia, h);
            for k in 0..3 {
                self.ws.rhs[3 * i + k] = -g[k];
            }
        }
        let rhs_norm: Real = self.ws.rhs.iter().map(|v| v * v).sum::<Real>().sqrt();
        self.solve_coupled(dx);
        let slope = -self
            .ws
            .rhs
            .iter()
            .zip(dx.iter())
            .map(|(r, d)| r * d)
            .sum::<Real>();
        (rhs_norm, slope)
    }

    /// The fraction of `dx` the trust region allows while self-contact is
    /// on: no vertex moves farther than the contact slack.
    fn trust_region_scale(&self, dx: &[Real]) -> Real {
        let mut scale: Real = 1.0;
        if let Some(sc) = &self.surroundings.self_contact {
            let largest = dx
                .chunks(3)
                .map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
                .fold(0.0, Real::max);
            if largest > sc.slack_m {
                scale = sc.slack_m / largest;
            }
        }
        scale
    }

    /// Backtracks from fraction `scale` of `dx` until Φ decreases enough
    /// and every contact pair keeps its side; returns the fraction taken,
    /// with the trial positions in `self.ws.x_trial`, or `None` after 16
    /// halvings. Sets `contact_limited` when a fraction decreased Φ but
    /// crossed a side.
    fn backtrack(
        &mut self,
        dx: &[Real],
        inertia: Real,
        h: Real,
        scale: Real,
        slope: Real,
        contact_limited: &mut bool,
    ) -> Option<Real> {
        let n = self.cloth.n_vertices();
        let phi0 = self.incremental_potential(&self.x, inertia, h);
        let mut t = scale;
        for _ in 0..16 {
            for i in 0..n {
                self.ws.x_trial[i] =
                    self.x[i] + Vector3::new(dx[3 * i], dx[3 * i + 1], dx[3 * i + 2]) * t;
            }
            let trial = std::mem::take(&mut self.ws.x_trial);
            let phi = self.incremental_potential(&trial, inertia, h);
            let sides_kept = self
                .ws
                .pairs
                .iter()
                .all(|p| contact::kept_side(p, &trial, &self.cloth.triangles))
                && self
                    .ws
                    .edge_pairs
                    .iter()
                    .all(|p| contact::kept_edge_side(p, &trial));
            self.ws.x_trial = trial;
            let decreases = phi.is_finite() && phi <= phi0 + 1e-4 * t * slope;
            if decreases && sides_kept {
                return Some(t);
            }
            *contact_limited |= decreases;
            t *= 0.5;
        }
        None
    }

    /// The velocities from the step's move, the contacts and gradient at
    /// the new positions, and the diagnostics: the largest free vertex's
    /// speed and static residual over `weight`.
    fn finish_step(&mut self, h: Real, weight: Real) -> (Real, Real) {
        let n = self.cloth.n_vertices();
        let mut max_speed: Real = 0.0;
        for i in 0..n {
            self.v[i] = (self.x[i] - self.ws.x_start[i]) / h;
            if self.pins[i].is_some() {
                self.v[i] = Vector3::zeros();
            } else {
                max_speed = max_speed.max(self.v[i].norm());
            }
        }
        let x = std::mem::take(&mut self.x);
        self.find_contacts(&x);
        self.energy_gradient_into_workspace(&x);
        self.x = x;
        let max_residual = (0..n)
            .filter(|&i| self.pins[i].is_none())
            .map(|i| self.residual_of(i, weight))
            .fold(0.0, Real::max);
        (max_speed, max_residual)
    }

    /// The mean vertex weight, N: the scale of the force tolerances.
    fn mean_vertex_weight(&self) -> Real {
        self.cloth.total_mass_kg() / self.cloth.n_vertices().max(1) as Real
            * self.surroundings.gravity_m_s2.max(1e-9)
    }

    /// Whether every free vertex's gradient of the step's incremental
    /// potential at the current positions is below `tolerance_n` (newtons):
    /// the step's equations are solved and a further Newton iteration would
    /// only refine them. Fills the workspace gradient with ∇E at `self.x`.
    fn step_converged(&mut self, inertia: Real, h: Real, tolerance_n: Real) -> bool {
        if tolerance_n <= 0.0 {
            return false;
        }
        let x = std::mem::take(&mut self.x);
        self.energy_gradient_into_workspace(&x);
        self.x = x;
        (0..self.x.len()).all(|i| self.incremental_gradient(i, inertia, h).norm() < tolerance_n)
    }

    /// Solves the Newton system `A dx = rhs` (`self.ws.rhs`).
    ///
    /// The factorised matrix couples a contact pair's vertex and triangle
    /// only through their diagonal blocks (its sparsity is analysed once and
    /// contact pairs come and go). That bound is stiff against the two
    /// layers moving together along the contact normal, which costs the true
    /// Hessian nothing, so a garment resting on itself crept towards
    /// equilibrium by ~1 % of the residual per step. A few preconditioned
    /// conjugate-gradient iterations on the Hessian with the exact
    /// Gauss–Newton contact blocks ([`ClothSim::coupled_product`], the
    /// couplings `assemble` recorded),
    /// preconditioned by the factorisation, restore the coupling at the cost
    /// of a few triangular solves.
    ///
    /// The exact blocks can leave the operator indefinite where the bounds
    /// were all that made the factorised matrix positive definite (an exact
    /// membrane Hessian next to a fold). The iterations then stop at the
    /// first direction of non-positive curvature with the iterate they
    /// reached, a descent direction; if that is the very first direction,
    /// the factorised solve itself. (Returning the zero iterate there froze
    /// a 1.5 cm `mid:7-8` hold for good: every step was a full step of zero
    /// length, at a residual of 0.87 weights.)
    fn solve_coupled(&mut self, dx: &mut [Real]) {
        dx.copy_from_slice(&self.ws.rhs);
        self.ws.system.matrix.solve_in_place(dx);
        let couplings = std::mem::take(&mut self.ws.couplings);
        if couplings.is_empty() {
            self.ws.couplings = couplings;
            return;
        }
        let b = &self.ws.rhs;
        let b_norm = dot(b, b).sqrt();
        let mut x = vec![0.0; b.len()];
        let mut r = b.clone();
        let mut z = dx.to_vec();
        let mut p = z.clone();
        let mut rz = dot(&r, &z);
        let mut q = vec![0.0; b.len()];
        let mut iterated = false;
        for _ in 0..COUPLED_CG_ITERATIONS {
            self.coupled_product(&couplings, &p, &mut q);
            let pq = dot(&p, &q);
            if pq.is_nan() || pq <= 0.0 {
                break;
            }
            iterated = true;
            let alpha = rz / pq;
            for i in 0..x.len() {
                x[i] += alpha * p[i];
                r[i] -= alpha * q[i];
            }
            if dot(&r, &r).sqrt() <= COUPLED_CG_TOLERANCE * b_norm {
                break;
            }
            z.copy_from_slice(&r);
            self.ws.system.matrix.solve_in_place(&mut z);
            let rz_next = dot(&r, &z);
            let beta = rz_next / rz;
            rz = rz_next;
            for i in 0..p.len() {
                p[i] = z[i] + beta * p[i];
            }
        }
        if iterated {
            dx.copy_from_slice(&x);
        }
        self.ws.couplings = couplings;
    }

    /// `out = A v` for the assembled matrix `M` with each pair's diagonal
    /// bound `D` (as [`ClothSim::assemble`] adds it) replaced by its
    /// Gauss–Newton block `G = E″ (c cᵀ ⊗ n nᵀ)`: `A v = M v + Σ (G − D) v`.
    fn coupled_product(&self, couplings: &[PairContact], v: &[Real], out: &mut [Real]) {
        self.ws.system.matrix.multiply(v, out);
        for coupling in couplings {
            let n = coupling.normal;
            let k = coupling.stiffness;
            let along = |i: usize| n.dot(&Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2]));
            let relative: Real = coupling
                .members
                .iter()
                .zip(&coupling.coefficients)
                .map(|(&i, w)| w * along(i))
                .sum();
            let total: Real = coupling.coefficients.iter().map(|w| w.abs()).sum();
            for (&i, &w) in coupling.members.iter().zip(&coupling.coefficients) {
                // The bound `assemble` added: E″ |w_i| Σ_j |w_j|.
                let bound = k * w.abs() * total;
                let f = n * (k * w * relative - bound * along(i));
                for a in 0..3 {
                    out[3 * i + a] += f[a];
                }
            }
        }
    }

    /// ∇Φ at vertex `i` (zero when pinned); needs `self.ws.gradient` to hold
    /// ∇E at `self.x` (filled by `assemble`).
    fn incremental_gradient(&self, i: usize, inertia: Real, h: Real) -> Vector3 {
        if self.pins[i].is_some() {
            return Vector3::zeros();
        }
        let m = self.cloth.mass_kg[i];
        let d = self.x[i] - self.ws.x_start[i];
        let friction = self.ws.friction[i] / h;
        self.ws.gradient[i]
            + inertia * m * (self.x[i] - self.ws.x_hat[i])
            + Vector3::new(friction * d.x, friction * d.y, 0.0)
    }

    /// Fills the Hessian of Φ at `x`, with the membrane's as asked, and ∇E
    /// at `x` (into the workspace gradient).
    fn assemble(
        &mut self,
        x: &[Point3],
        inertia: Real,
        h: Real,
        membrane: MembraneHessian,
    ) -> Result<(), SolverError> {
        let mut contacts = std::mem::take(&mut self.ws.couplings);
        contacts.clear();
        contacts.extend(self.contacts(x));
        self.couple_in_pattern(&contacts)?;
        let ws = &mut self.ws;
        let system = &mut ws.system;
        system.matrix.values.copy_from_slice(&system.bending_values);
        let c = &self.cloth;
        for (e, slots) in c.membrane.iter().zip(&system.membrane_slots) {
            let project = membrane == MembraneHessian::Projected;
            let blocks = e.hessian_blocks(x, &c.stiffness, project);
            for (slot, block) in slots.iter().zip(&blocks) {
                system.matrix.add(*slot, block);
            }
        }
        for i in 0..x.len() {
            let mut d = Matrix3::identity() * (inertia * c.mass_kg[i]);
            let f = ws.friction[i] / h;
            d[(0, 0)] += f;
            d[(1, 1)] += f;
            if let Some(table) = &self.surroundings.table {
                d[(2, 2)] += table.penalty(x[i].z).2;
            }
            system.matrix.add(system.diagonal_slots[i], &d);
        }
        let pins = &self.pins;
        contacts.retain(|contact| {
            if system.add_exact(contact, pins) {
                return false;
            }
            // The diagonal bound `diag(|c_i| Σ_j |c_j|) E″ n nᵀ` of the
            // pair's Gauss–Newton block (Σ_j |c_j| = 2 for both kinds of
            // pair).
            let n = contact.normal;
            let total: Real = contact.coefficients.iter().map(|c| c.abs()).sum();
            let nn = n * n.transpose() * (total * contact.stiffness);
            for (&v, &coefficient) in contact.members.iter().zip(&contact.coefficients) {
                system
                    .matrix
                    .add(system.diagonal_slots[v], &(nn * coefficient.abs()));
            }
            // The exact coupling is left to `solve_coupled`; a pair with a
            // pinned vertex keeps the diagonal bound alone.
            contact.members.iter().all(|&v| pins[v].is_none())
        });
        ws.couplings = contacts;
        for i in 0..x.len() {
            if self.pins[i].is_some() {
                ws.system.matrix.fix_block(i);
            }
        }
        self.energy_gradient_into_workspace(x);
        Ok(())
    }

    /// Analyses the pattern anew, coupling the free members of every pair
    /// in `contacts`, when it leaves more than
    /// [`Workspace::max_uncoupled_share`] of them uncoupled. The contact
    /// blocks it coupled before are kept unless they are more than twice
    /// those needed now, so that pairs flickering at the contact range do
    /// not force an analysis at every step.
    fn couple_in_pattern(&mut self, contacts: &[PairContact]) -> Result<(), SolverError> {
        let pins = &self.pins;
        let matrix = &self.ws.system.matrix;
        let blocks_of = |contact: &PairContact| {
            let free: Vec<usize> = contact
                .members
                .iter()
                .copied()
                .filter(|&v| pins[v].is_none())
                .collect();
            let mut blocks = Vec::with_capacity(6);
            for (k, &a) in free.iter().enumerate() {
                for &b in &free[k + 1..] {
                    if a != b {
                        blocks.push((a.min(b), a.max(b)));
                    }
                }
            }
            blocks
        };
        let uncoupled = contacts
            .iter()
            .filter(|contact| {
                blocks_of(contact)
                    .iter()
                    .any(|&(a, b)| matrix.slot(a, b).is_none())
            })
            .count();
        if uncoupled as Real <= self.ws.max_uncoupled_share * contacts.len() as Real {
            return Ok(());
        }
        let mut needed: Vec<(usize, usize)> = contacts.iter().flat_map(blocks_of).collect();
        needed.sort_unstable();
        needed.dedup();
        let kept = &self.ws.system.contact_blocks;
        if kept.len() <= 2 * needed.len() {
            needed.extend_from_slice(kept);
            needed.sort_unstable();
            needed.dedup();
        }
        // A fresh fill-reducing order: the elements' order, kept, let the
        // factor grow by 60 % with the contact blocks of a hanging pullover
        // (15 % in its own order).
        self.ws.system = System::new(&self.cloth, needed)?;
        self.analyses += 1;
        Ok(())
    }

    /// ∇E at `x` into the workspace gradient.
    fn energy_gradient_into_workspace(&mut self, x: &[Point3]) {
        let mut gradient = std::mem::take(&mut self.ws.gradient);
        gradient.iter_mut().for_each(|g| *g = Vector3::zeros());
        self.add_energy_gradient(x, &mut gradient);
        self.ws.gradient = gradient;
    }

    /// Steps until settled (see the module docs) or `params.max_steps`.
    pub fn settle(&mut self, params: &RelaxParams) -> Result<SettleReport, ClothError> {
        let start = Instant::now();
        let factorizations = self.factorizations;
        let mut h = params.first_step_s;
        let mut simulated = 0.0;
        let mut last = StepReport {
            step_s: h,
            line_search: 1.0,
            max_speed_m_s: Real::INFINITY,
            max_residual: Real::INFINITY,
            contact_pairs: 0,
            contact_limited: false,
        };
        let mut steps = 0;
        let mut settled = false;
        let mut still = Stillness::new(&self.x);
        while steps < params.max_steps {
            // A wait's last step ends at its cap.
            let step_s = match params.rest {
                Rest::Equilibrium => h,
                Rest::Still { cap_s, .. } => h.min(cap_s - simulated),
            };
            last = self.step(step_s, params)?;
            steps += 1;
            simulated += step_s;
            let rest = params.at_rest(&last)
                || match params.rest {
                    Rest::Equilibrium => false,
                    Rest::Still { window_s, .. } => still.still(
                        &self.x,
                        |i| self.pins[i].is_none(),
                        simulated,
                        last.max_speed_m_s,
                        params.speed_tol_m_s,
                        window_s,
                    ),
                };
            if rest {
                settled = true;
                break;
            }
            if let Rest::Still { cap_s, .. } = params.rest
                && simulated >= cap_s - 1e-12
            {
                break;
            }
            h = if last.line_search >= 0.999 {
                (h * params.growth).min(params.max_step_s)
            } else if last.line_search < 0.25 {
                (h * 0.5).max(params.min_step_s)
            } else {
                h
            };
        }
        self.step_s = h;
        Ok(SettleReport {
            settled,
            steps,
            factorizations: self.factorizations - factorizations,
            simulated_s: simulated,
            max_speed_m_s: last.max_speed_m_s,
            max_residual: last.max_residual,
            wall_s: start.elapsed().as_secs_f64(),
        })
    }

    /// The time step the last settle ended with, s.
    pub fn last_step_s(&self) -> Real {
        self.step_s
    }

    /// Numeric Cholesky factorisations and symbolic analyses of the Newton
    /// matrix since the cloth was built (the analysis at
    /// [`ClothSim::new`] not counted): a factorisation reuses the last
    /// analysis unless the contact pairs outgrew its pattern.
    pub fn solver_counts(&self) -> (usize, usize) {
        (self.factorizations, self.analyses)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two 6 × 6 cm sheets of one cloth, far apart in the rest layout, the
    /// second lying 2 mm over the first (inside the 4 mm contact thickness).
    fn stacked_sheets() -> ClothSim {
        stacked_sheets_apart(drape_geom::Vector2::new(1.0, 0.0))
    }

    /// [`stacked_sheets`] with the second sheet `far` from the first in the
    /// layout.
    fn stacked_sheets_apart(far: drape_geom::Vector2) -> ClothSim {
        let (uv, triangles) = grid_mesh(5, 5, 0.06, 0.06).unwrap();
        let offset = uv.len();
        let uv: Vec<Point2> = uv
            .iter()
            .copied()
            .chain(uv.iter().map(|p| p + far))
            .collect();
        let triangles: Vec<[usize; 3]> = triangles
            .iter()
            .copied()
            .chain(triangles.iter().map(|t| t.map(|i| i + offset)))
            .collect();
        let material = ClothMaterial {
            areal_density_kg_m2: 0.25,
            stretch_n_m: 500.0,
            poisson: 0.3,
            shear_n_m: 60.0,
            bending_n_m: 5e-5,
        };
        let cloth = Cloth::new(uv, triangles, material).unwrap();
        // The upper sheet slightly turned, so that its vertices fall inside
        // the lower sheet's triangles.
        let x: Vec<Point3> = cloth
            .rest_uv
            .iter()
            .enumerate()
            .map(|(i, p)| {
                if i < offset {
                    Point3::new(p.x, p.y, 0.0)
                } else {
                    let q = p - far;
                    Point3::new(0.003 + 0.97 * q.x, 0.002 + 0.97 * q.y, 0.002)
                }
            })
            .collect();
        let surroundings = Surroundings {
            self_contact: Some(SelfContact::default()),
            ..Surroundings::default()
        };
        ClothSim::new(cloth, x, surroundings).unwrap()
    }

    /// A 10 cm sheet that stretches hard and hardly bends: squeezed, it
    /// buckles.
    fn faint_bending_sheet() -> Cloth {
        let (uv, triangles) = grid_mesh(6, 6, 0.1, 0.1).unwrap();
        let material = ClothMaterial {
            areal_density_kg_m2: 0.25,
            stretch_n_m: 500.0,
            poisson: 0.3,
            shear_n_m: 60.0,
            bending_n_m: 1e-7,
        };
        Cloth::new(uv, triangles, material).unwrap()
    }

    #[test]
    fn a_step_on_cloth_about_to_buckle_falls_back_to_the_projected_hessian() {
        // A flat sheet squeezed to 70 % of its width: the exact membrane
        // Hessian has negative curvature out of the plane, far beyond what
        // the faint bending and a one-second step's mass term hold.
        let cloth = faint_bending_sheet();
        let params = RelaxParams {
            newton_per_step: 1,
            ..RelaxParams::default()
        };
        // One step from the flat sheet at `width` times its rest width,
        // slightly out of the plane so that buckling has somewhere to go:
        // the factorisations it took, and whether it lowered the energy.
        let step_at = |width: Real| {
            let x: Vec<Point3> = cloth
                .rest_uv
                .iter()
                .map(|p| Point3::new(width * p.x, p.y, 1e-4 * (31.0 * p.x + 17.0 * p.y).sin()))
                .collect();
            let surroundings = Surroundings {
                gravity_m_s2: 0.0,
                ..Surroundings::default()
            };
            let mut sim = ClothSim::new(cloth.clone(), x, surroundings).unwrap();
            let before = sim.potential_energy(&sim.x.clone());
            let report = sim.step(1.0, &params).unwrap();
            let lowered = report.line_search > 0.0 && sim.potential_energy(&sim.x.clone()) < before;
            (sim.factorizations, lowered)
        };
        // Stretched, the exact Hessian is positive definite and serves.
        assert_eq!(step_at(1.1), (1, true));
        // Squeezed, it is refused and the projected one serves.
        assert_eq!(step_at(0.7), (2, true));
    }

    #[test]
    fn once_the_exact_hessian_is_refused_the_step_keeps_the_projected_one() {
        // The squeezed sheet of the test above, three Newton iterations a
        // step, each taken in full: the exact Hessian is tried at the first
        // only, so 2 + 1 + 1 factorisations instead of 2 + 2 + 2.
        let cloth = faint_bending_sheet();
        let params = RelaxParams {
            newton_per_step: 3,
            newton_tol: 0.0,
            ..RelaxParams::default()
        };
        let x: Vec<Point3> = cloth
            .rest_uv
            .iter()
            .map(|p| Point3::new(0.7 * p.x, p.y, 1e-4 * (31.0 * p.x + 17.0 * p.y).sin()))
            .collect();
        let surroundings = Surroundings {
            gravity_m_s2: 0.0,
            ..Surroundings::default()
        };
        let mut sim = ClothSim::new(cloth, x, surroundings).unwrap();
        let report = sim.step(1.0, &params).unwrap();
        assert!(report.line_search > 0.0, "{report:?}");
        assert_eq!(sim.solver_counts(), (4, 0));
    }

    /// Assembles and factorises the first Newton system of a unit step at
    /// the current positions, and fills its right-hand side.
    fn first_newton_system(sim: &mut ClothSim) {
        let (h, n) = (1.0, sim.x.len());
        let inertia = 1.0 / (h * h);
        sim.ws.x_start.copy_from_slice(&sim.x);
        sim.ws.x_hat.copy_from_slice(&sim.x);
        let x = std::mem::take(&mut sim.x);
        sim.find_contacts(&x);
        sim.assemble(&x, inertia, h, MembraneHessian::Projected)
            .unwrap();
        sim.x = x;
        sim.ws.system.matrix.factorize().unwrap();
        for i in 0..n {
            let g = sim.incremental_gradient(i, inertia, h);
            for k in 0..3 {
                sim.ws.rhs[3 * i + k] = -g[k];
            }
        }
    }

    /// Where the exact contact blocks leave the Newton operator indefinite
    /// along the first conjugate direction, the coupled solve returns the
    /// factorised solve, a descent direction, instead of a zero step.
    #[test]
    fn a_coupled_solve_with_no_positive_curvature_still_descends() {
        let mut sim = stacked_sheets();
        sim.ws.max_uncoupled_share = Real::INFINITY;
        first_newton_system(&mut sim);
        let n = sim.x.len();
        // Exact blocks far stiffer than the bounds the factorised matrix
        // holds: they take away more than the matrix has, as an exact
        // membrane Hessian next to a fold can leave it.
        let mut couplings = std::mem::take(&mut sim.ws.couplings);
        assert!(!couplings.is_empty());
        for coupling in &mut couplings {
            coupling.stiffness *= 1e3;
        }
        let mut first = sim.ws.rhs.clone();
        sim.ws.system.matrix.solve_in_place(&mut first);
        let mut curvature = vec![0.0; 3 * n];
        sim.coupled_product(&couplings, &first, &mut curvature);
        assert!(
            dot(&first, &curvature) <= 0.0,
            "the operator is still positive there"
        );
        sim.ws.couplings = couplings;
        let mut dx = vec![0.0; 3 * n];
        sim.solve_coupled(&mut dx);
        assert_eq!(dx, first);
        assert!(dot(&sim.ws.rhs, &dx) > 0.0);
    }

    #[test]
    fn pairs_in_contact_get_their_exact_blocks_in_the_pattern_or_from_the_conjugate_gradients() {
        // `bound` keeps every pair's diagonal bound in the factorisation and
        // leaves the coupling to the conjugate gradients; `exact` analyses
        // its pattern anew to hold the pairs' exact blocks.
        let mut bound = stacked_sheets();
        bound.ws.max_uncoupled_share = Real::INFINITY;
        first_newton_system(&mut bound);
        let mut exact = stacked_sheets();
        first_newton_system(&mut exact);
        let n = bound.x.len();
        let couplings = bound.ws.couplings.clone();
        assert!(couplings.len() > 10, "{} pairs in contact", couplings.len());
        assert!(exact.ws.couplings.is_empty());
        assert!(!exact.ws.system.contact_blocks.is_empty());
        let mut plain = bound.ws.rhs.clone();
        bound.ws.system.matrix.solve_in_place(&mut plain);
        let mut coupled = vec![0.0; 3 * n];
        bound.solve_coupled(&mut coupled);
        let mut factorised = vec![0.0; 3 * n];
        exact.solve_coupled(&mut factorised);
        // Both are the same operator: the elements' Hessian and each pair's
        // Gauss–Newton block `E″ (c cᵀ ⊗ n nᵀ)`.
        let operator = |v: &[Real]| {
            let mut out = vec![0.0; 3 * n];
            bound.coupled_product(&couplings, v, &mut out);
            out
        };
        let u: Vec<Real> = (0..3 * n).map(|i| (i as Real * 0.37).sin()).collect();
        let v: Vec<Real> = (0..3 * n).map(|i| (i as Real * 0.91).cos()).collect();
        let mut exact_u = vec![0.0; 3 * n];
        exact.ws.system.matrix.multiply(&u, &mut exact_u);
        let bound_u = operator(&u);
        let difference: Vec<Real> = exact_u.iter().zip(&bound_u).map(|(a, b)| a - b).collect();
        assert!(dot(&difference, &difference).sqrt() < 1e-9 * dot(&bound_u, &bound_u).sqrt());
        // It is symmetric positive definite.
        let (au, av) = (operator(&u), operator(&v));
        assert!((dot(&v, &au) - dot(&u, &av)).abs() < 1e-9 * dot(&u, &au).abs());
        assert!(dot(&u, &au) > 0.0 && dot(&v, &av) > 0.0);
        // The relative residual of a solution of the Newton system.
        let residual = |dx: &[Real]| {
            let r: Vec<Real> = operator(dx)
                .iter()
                .zip(&bound.ws.rhs)
                .map(|(a, b)| a - b)
                .collect();
            dot(&r, &r).sqrt() / dot(&bound.ws.rhs, &bound.ws.rhs).sqrt()
        };
        // The diagonal bound alone misses the tolerance by far; the
        // conjugate gradients reach it; the exact factorisation solves it.
        let (before, after, direct) = (residual(&plain), residual(&coupled), residual(&factorised));
        assert!(
            before > 3.0 * COUPLED_CG_TOLERANCE,
            "diagonal bound {before}"
        );
        assert!(after <= COUPLED_CG_TOLERANCE, "coupled {after}");
        assert!(direct < 1e-9, "exact blocks {direct}");
    }

    #[test]
    fn a_stiffer_hinge_costs_its_factor_times_the_energy() {
        let cloth = faint_bending_sheet();
        // Bent about the v axis: every hinge not along v bends.
        let x: Vec<Point3> = (cloth.rest_uv.iter())
            .map(|p| {
                Point3::new(
                    0.2 * (5.0 * p.x).sin(),
                    p.y,
                    0.2 * (1.0 - (5.0 * p.x).cos()),
                )
            })
            .collect();
        let plain = cloth.bending_energy(&x);
        assert!(plain > 0.0);
        let tripled = cloth.clone().with_stiffer_hinges(|_| 3.0).unwrap();
        assert!((tripled.bending_energy(&x) - 3.0 * plain).abs() < 1e-12 * plain);
        // Stiffening the hinges of one half leaves the other's energy.
        let half = |h: [usize; 4]| cloth.rest_uv[h[0]].x.max(cloth.rest_uv[h[1]].x) <= 0.05;
        let left = cloth
            .clone()
            .with_stiffer_hinges(|h| if half(h) { 2.0 } else { 1.0 });
        let left = left.unwrap().bending_energy(&x);
        assert!(left > plain && left < 2.0 * plain, "{left} vs {plain}");
        assert!(matches!(
            cloth.with_stiffer_hinges(|_| 0.0),
            Err(ClothError::Material { .. })
        ));
    }

    #[test]
    fn layers_on_each_other_in_the_layout_repel_only_when_the_rest_shape_holds_them_apart() {
        // Two panels cut on one layout (a garment's front and back) are
        // neighbours there everywhere; in the rest shape 2 cm apart, they are
        // not, and the upper one lying 2 mm over the lower is pushed off it.
        let contact_energy = |sim: &mut ClothSim| {
            let x = sim.x.clone();
            let with = sim.potential_energy(&x);
            sim.surroundings.self_contact = None;
            let without = sim.potential_energy(&x);
            with - without
        };
        let mut on_one_layout = stacked_sheets_apart(drape_geom::Vector2::zeros());
        assert_eq!(contact_energy(&mut on_one_layout), 0.0);
        let sim = stacked_sheets_apart(drape_geom::Vector2::zeros());
        let n = sim.x.len();
        let rest: Vec<Point3> = (0..n)
            .map(|i| {
                let p = sim.cloth.rest_uv[i];
                Point3::new(p.x, p.y, if i < n / 2 { 0.0 } else { 0.02 })
            })
            .collect();
        let x = sim.x.clone();
        let surroundings = sim.surroundings;
        let cloth = sim.cloth.clone().with_rest_shape(rest).unwrap();
        let mut apart = ClothSim::new(cloth, x, surroundings).unwrap();
        assert!(contact_energy(&mut apart) > 0.0);
        assert!(matches!(
            sim.cloth.clone().with_rest_shape(vec![Point3::origin(); 3]),
            Err(ClothError::PositionCount { got: 3, .. })
        ));
    }
}
