//! The vocabulary every drape crate speaks: scalar, points, vectors, rigid poses,
//! unit directions, triangle meshes and garment node identifiers.
//!
//! Conventions (see `METHOD.md`): SI units; world frame right-handed with +Z up;
//! transforms are named `a_from_b` and map coordinates in frame `b` into frame `a`.
//!
//! ```
//! use drape_geom::{Point3, Pose, Vector3, Dir3};
//! let world_from_grip = Pose::translation(0.0, 0.0, 1.2);
//! let p_in_world = world_from_grip * Point3::new(0.0, 0.0, -0.5);
//! assert!((p_in_world.z - 0.7).abs() < 1e-12);
//! assert!(Dir3::new(Vector3::zeros()).is_none());
//! ```

use serde::{Deserialize, Serialize};

/// The scalar type of all geometry: metres, radians, seconds.
pub type Real = f64;
/// A point (a position, transformed by the full pose).
pub type Point3 = nalgebra::Point3<Real>;
/// A 2D point (pixels, or a position in a garment's flat layout).
pub type Point2 = nalgebra::Point2<Real>;
/// A free vector (a displacement or force; rotated but not translated by a pose).
pub type Vector3 = nalgebra::Vector3<Real>;
/// A 2D vector.
pub type Vector2 = nalgebra::Vector2<Real>;
/// A 3x3 matrix.
pub type Matrix3 = nalgebra::Matrix3<Real>;
/// A rotation as a unit quaternion.
pub type Rotation = nalgebra::UnitQuaternion<Real>;
/// A rigid transform `a_from_b`: maps coordinates in frame `b` into frame `a`.
pub type Pose = nalgebra::Isometry3<Real>;

/// A unit-length direction, made only through a checked constructor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "[Real; 3]", into = "[Real; 3]")]
pub struct Dir3(Vector3);

impl Dir3 {
    /// +Z, the world's up.
    pub const UP: Dir3 = Dir3(Vector3::new(0.0, 0.0, 1.0));

    /// Normalises `v`; `None` if it is zero, tiny or not finite.
    pub fn new(v: Vector3) -> Option<Dir3> {
        let n = v.norm();
        (n.is_finite() && n > 1e-12).then(|| Dir3(v / n))
    }

    /// The unit vector.
    pub fn vector(&self) -> Vector3 {
        self.0
    }

    /// Angle to another direction, radians in [0, π].
    pub fn angle_to(&self, other: &Dir3) -> Real {
        self.0.dot(&other.0).clamp(-1.0, 1.0).acos()
    }
}

impl TryFrom<[Real; 3]> for Dir3 {
    type Error = String;
    fn try_from(v: [Real; 3]) -> Result<Self, String> {
        Dir3::new(Vector3::from(v)).ok_or_else(|| format!("{v:?} is not a usable direction"))
    }
}

impl From<Dir3> for [Real; 3] {
    fn from(d: Dir3) -> [Real; 3] {
        d.0.into()
    }
}

/// A garment model node as users see it: 1-based, as in the paper (state N is
/// "held at node N"). Code indexes arrays with [`NodeId::index`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct NodeId(pub u32);

impl NodeId {
    /// The node at 0-based array index `i`.
    pub fn from_index(i: usize) -> NodeId {
        NodeId(i as u32 + 1)
    }

    /// The 0-based array index.
    pub fn index(self) -> usize {
        assert!(self.0 >= 1, "node ids are 1-based");
        self.0 as usize - 1
    }
}

impl std::fmt::Display for NodeId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A triangle mesh: vertex positions and counter-clockwise (seen from the
/// front) triples of 0-based vertex indices.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TriMesh {
    /// Vertex positions.
    pub vertices: Vec<Point3>,
    /// Triangles as vertex index triples.
    pub triangles: Vec<[usize; 3]>,
}

impl TriMesh {
    /// Unnormalised normal of triangle `t` (length = twice its area).
    pub fn triangle_normal_scaled(&self, t: usize) -> Vector3 {
        let [a, b, c] = self.triangles[t];
        let (a, b, c) = (self.vertices[a], self.vertices[b], self.vertices[c]);
        (b - a).cross(&(c - a))
    }

    /// Total surface area.
    pub fn area(&self) -> Real {
        (0..self.triangles.len())
            .map(|t| 0.5 * self.triangle_normal_scaled(t).norm())
            .sum()
    }

    /// The same mesh with every vertex mapped by `pose`.
    pub fn transformed(&self, pose: &Pose) -> TriMesh {
        TriMesh {
            vertices: self.vertices.iter().map(|p| pose * p).collect(),
            triangles: self.triangles.clone(),
        }
    }
}

/// Area of a simple polygon (positive when counter-clockwise), shoelace formula.
pub fn polygon_signed_area(polygon: &[Point2]) -> Real {
    let n = polygon.len();
    (0..n)
        .map(|i| {
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum::<Real>()
        * 0.5
}

/// Whether `p` lies inside the polygon (even-odd rule).
pub fn polygon_contains(polygon: &[Point2], p: Point2) -> bool {
    let n = polygon.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn dir3_rejects_degenerate_vectors() {
        assert!(Dir3::new(Vector3::zeros()).is_none());
        assert!(Dir3::new(Vector3::new(Real::NAN, 0.0, 0.0)).is_none());
        let d = Dir3::new(Vector3::new(3.0, 4.0, 0.0)).unwrap();
        assert_relative_eq!(d.vector().norm(), 1.0);
    }

    #[test]
    fn node_ids_are_one_based() {
        assert_eq!(NodeId(1).index(), 0);
        assert_eq!(NodeId::from_index(19), NodeId(20));
    }

    #[test]
    fn unit_square_area_and_containment() {
        let sq = [
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(0.0, 1.0),
        ];
        assert_relative_eq!(polygon_signed_area(&sq), 1.0);
        assert!(polygon_contains(&sq, Point2::new(0.5, 0.5)));
        assert!(!polygon_contains(&sq, Point2::new(1.5, 0.5)));
    }

    #[test]
    fn pose_composed_with_inverse_is_identity() {
        let pose = Pose::new(Vector3::new(0.3, -1.0, 2.0), Vector3::new(0.2, 0.5, -0.7));
        let p = Point3::new(0.1, 0.2, 0.3);
        assert_relative_eq!(pose.inverse() * (pose * p), p, epsilon = 1e-12);
    }
}
