//! Garment physics.
//!
//! Everything here is an energy `E(x)` over node positions `x` (metres, world
//! frame, +Z up) with its gradient (the negative force) and Hessian:
//!
//! - [`ambient`]: gravity and the table (a one-sided penalty below the table
//!   top), shared by every model;
//! - [`spring_model`]: the vision module's coarse spring model and its static
//!   hanging solve (the paper's Section III procedure);
//! - [`cloth`]: the simulated cell's dense triangle cloth (membrane, bending,
//!   self-contact) and its implicit relaxation, and the shapes a garment's
//!   cloth hangs in ([`cloth::ClothShapes`]), which the cell computes and the
//!   cloth prediction model is made of.

pub mod ambient;
pub mod cloth;
pub mod spring_model;
