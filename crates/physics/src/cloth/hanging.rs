//! A garment's dense cloth hanging from a gripper: what a simulation of a
//! garment description held at each of its holds gives, in the gripper's
//! frame. The simulated cell makes these (`drape_world::hanging_shapes`);
//! the cloth prediction model (`drape_predict::cloth_model`) is made of
//! them, so both name the type here, below either.

use drape_geom::Point3;

use super::SettleReport;

/// A garment hanging from the first gripper, in that gripper's frame.
#[derive(Clone, Debug)]
pub struct ClothShape {
    /// The coarse nodes (node k at index k − 1).
    pub nodes: Vec<Point3>,
    /// Every vertex of the dense mesh ([`ClothShapes::triangles`]).
    pub vertices: Vec<Point3>,
    /// Time steps taken while lifting and turning the gripper.
    pub lift_stages: usize,
    /// The final settle's diagnostics.
    pub settle: SettleReport,
}

/// One shape per hold, over one dense mesh.
#[derive(Clone, Debug)]
pub struct ClothShapes {
    /// The dense mesh's triangles, the same at every hold.
    pub triangles: Vec<[usize; 3]>,
    /// The shapes, in the order of the holds.
    pub shapes: Vec<ClothShape>,
}
