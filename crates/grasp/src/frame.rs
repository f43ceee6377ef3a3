//! Steps V.3 and V.4: the grasp frame from the model, and its correction by
//! the observed edge.
//!
//! Frames follow METHOD.md's grip convention: +Z the approach (the fingers,
//! into the cloth), +Y the cloth normal (the jaws close along it), X = Y × Z.

use drape_garment::GarmentModel;
use drape_geom::{NodeId, Point2, Point3, Real, Rotation, Vector3};
use nalgebra::{Matrix2, Matrix3};
use serde::Serialize;

/// A right-handed orthonormal frame, world frame: the grasp's axes (unit
/// vectors; files write each as `[x, y, z]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Frame {
    /// X = Y × Z: along the edge.
    pub x: Vector3,
    /// The cloth normal, towards the cameras.
    pub y: Vector3,
    /// The approach, into the cloth.
    pub z: Vector3,
}

impl Frame {
    /// The frame of unit normal `y` and approach `z` (made perpendicular to
    /// `y`); `None` when they are parallel.
    pub fn from_normal_and_approach(y: &Vector3, z: &Vector3) -> Option<Frame> {
        let y = y.try_normalize(1e-12)?;
        let z = (z - y * y.dot(z)).try_normalize(1e-9)?;
        let x = y.cross(&z);
        Some(Frame { x, y, z })
    }

    /// Axis `k` (0 = X, 1 = Y, 2 = Z).
    pub fn axis(&self, k: usize) -> Vector3 {
        [self.x, self.y, self.z][k]
    }

    /// The rotation whose columns are X, Y, Z: `world_from_grasp`'s.
    pub fn rotation(&self) -> Rotation {
        let m = Matrix3::from_columns(&[self.axis(0), self.axis(1), self.axis(2)]);
        Rotation::from_matrix(&m)
    }

    /// The angle between this frame's approach and another's, radians.
    pub fn approach_angle_to(&self, other: &Frame) -> Real {
        self.axis(2).angle(&other.axis(2))
    }
}

/// The model's frame at the target part at node `node` of `points` (the
/// state placed at the first gripper, node k at index k − 1): of the model
/// triangles at the node, the one beside its grasp edge (whose corner at
/// the node contains the direction halfway between the edge and into the
/// cloth: 1-2-4 for a shoulder) maps the flat layout onto the hanging shape;
/// Y is its normal turned towards `towards` (a camera), Z the image of the
/// flat into-cloth direction (1 → 4), made perpendicular to Y. `None` for a
/// node off the outline.
pub fn part_frame(
    model: &GarmentModel,
    points: &[Point3],
    node: NodeId,
    towards: &Point3,
) -> Option<Frame> {
    let edge = model.grasp_edge(node)?;
    let n = node.index();
    let halfway = edge.along + edge.into;
    let flat = |i: usize| model.nodes[i] - model.nodes[n];
    let (a, b, coefficients) = model.triangles.iter().find_map(|t| {
        let k = t.iter().position(|&i| i == n)?;
        let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
        let m = Matrix2::from_columns(&[flat(a), flat(b)]);
        let c = m.try_inverse()? * halfway;
        (c.x >= -1e-9 && c.y >= -1e-9).then_some((a, b, m))
    })?;
    let inverse = coefficients.try_inverse()?;
    // The map from the flat layout to the hanging shape over the triangle.
    let shape = nalgebra::Matrix3x2::from_columns(&[points[a] - points[n], points[b] - points[n]])
        * inverse;
    let along = shape * edge.along;
    let into = shape * edge.into;
    let mut y = along.cross(&into);
    if y.dot(&(towards - points[n])) < 0.0 {
        y = -y;
    }
    Frame::from_normal_and_approach(&y, &into)
}

/// The model's frame at its lowest point `points[lowest]`: Y the
/// area-weighted normal of the triangles there turned towards `towards`,
/// Z straight up along the cloth (the fingers rise into it from below).
pub fn lowest_point_frame(
    points: &[Point3],
    triangles: &[[usize; 3]],
    lowest: usize,
    towards: &Point3,
) -> Option<Frame> {
    let mut y = triangles
        .iter()
        .filter(|t| t.contains(&lowest))
        .fold(Vector3::zeros(), |sum, t| {
            sum + (points[t[1]] - points[t[0]]).cross(&(points[t[2]] - points[t[0]]))
        });
    if y.dot(&(towards - points[lowest])) < 0.0 {
        y = -y;
    }
    Frame::from_normal_and_approach(&y, &Vector3::z())
}

/// The frame turned by the least rotation that makes its edge direction X
/// the observed edge direction `edge` (either sign): Y is the model's normal
/// made perpendicular to the edge, Z perpendicular to both, on the model
/// approach's side. `None` when the edge is along the model's normal.
pub fn corrected(model: &Frame, edge: &Vector3) -> Option<Frame> {
    let x_model = model.axis(0);
    let edge = edge.try_normalize(1e-12)?;
    let edge = if edge.dot(&x_model) < 0.0 {
        -edge
    } else {
        edge
    };
    let y = model.axis(1);
    let y = (y - edge * edge.dot(&y)).try_normalize(1e-6)?;
    let z = edge.cross(&y);
    Frame::from_normal_and_approach(&y, &z)
}

/// The frame turned by the least rotation that makes its normal Y the
/// measured cloth's `normal` (either sign, the frame's side kept): Z, the
/// approach, made perpendicular to it. `None` when the approach is along
/// the normal.
pub fn with_normal(frame: &Frame, normal: &Vector3) -> Option<Frame> {
    let y0 = frame.axis(1);
    let y = match normal.dot(&y0) < 0.0 {
        true => -normal,
        false => *normal,
    };
    let z0 = frame.axis(2);
    let z = (z0 - y * y.dot(&z0)).try_normalize(1e-6)?;
    Frame::from_normal_and_approach(&y, &z)
}

/// A fitted image line: a point on it and its unit direction, in ideal
/// normalised coordinates of its camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageLine {
    /// A point on the line.
    pub point: Point2,
    /// Its unit direction.
    pub direction: nalgebra::Vector2<Real>,
    /// RMS distance of the fitted points from it.
    pub rms: Real,
}

/// The total-least-squares line through `points`; `None` for fewer than
/// two distinct points.
pub fn fit_line(points: &[Point2]) -> Option<ImageLine> {
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as Real;
    let mean = points
        .iter()
        .fold(nalgebra::Vector2::zeros(), |s, p| s + p.coords)
        / n;
    let scatter = points.iter().fold(Matrix2::zeros(), |s, p| {
        let d = p.coords - mean;
        s + d * d.transpose()
    });
    let eigen = scatter.symmetric_eigen();
    let (major, minor) = if eigen.eigenvalues[0] >= eigen.eigenvalues[1] {
        (0, 1)
    } else {
        (1, 0)
    };
    if eigen.eigenvalues[major] <= 0.0 {
        return None;
    }
    Some(ImageLine {
        point: Point2::from(mean),
        direction: eigen.eigenvectors.column(major).into_owned(),
        rms: (eigen.eigenvalues[minor].max(0.0) / n).sqrt(),
    })
}

/// The unit normal, in the camera frame, of the plane through the camera
/// centre and an image line (its interpretation plane): the 3D edge the
/// line images lies in it.
pub fn interpretation_plane(line: &ImageLine) -> Vector3 {
    let p = Vector3::new(line.point.x, line.point.y, 1.0);
    let d = Vector3::new(line.direction.x, line.direction.y, 0.0);
    p.cross(&d).normalize()
}
