//! The model's surface as the registration reads it: points fixed on the
//! triangles by barycentric weights over the nodes, and the point of a
//! triangle nearest a point in space.

use drape_garment::GarmentModel;
use drape_geom::{Point2, Point3, Real, Vector3};

/// A point of the model's surface, as weights over its nodes (0-based),
/// positive and summing to one: it moves with them.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfacePoint {
    /// `(node index, weight)`.
    pub weights: Vec<(usize, Real)>,
}

impl SurfacePoint {
    /// Where it is when the nodes are at `nodes`.
    pub fn at(&self, nodes: &[Point3]) -> Point3 {
        Point3::from(
            self.weights
                .iter()
                .map(|&(i, w)| nodes[i].coords * w)
                .sum::<Vector3>(),
        )
    }
}

/// The points the registration projects into the views: every node, and on
/// every triangle its centroid and the three points halfway from the
/// centroid to each corner. The nodes of a coarse model lie 10 to 25 cm
/// apart; these put a point every few centimetres over the cloth, so a
/// triangle that swings out of the silhouette is caught even where its
/// corners stay inside.
pub fn samples(nodes: usize, triangles: &[[usize; 3]]) -> Vec<SurfacePoint> {
    let mut points: Vec<SurfacePoint> = (0..nodes)
        .map(|i| SurfacePoint {
            weights: vec![(i, 1.0)],
        })
        .collect();
    for t in triangles {
        let third = 1.0 / 3.0;
        points.push(SurfacePoint {
            weights: t.iter().map(|&i| (i, third)).collect(),
        });
        for corner in 0..3 {
            // Halfway from the centroid to the corner: 2/3 at it, 1/6 each other.
            points.push(SurfacePoint {
                weights: (0..3)
                    .map(|k| (t[k], if k == corner { 2.0 / 3.0 } else { 1.0 / 6.0 }))
                    .collect(),
            });
        }
    }
    points
}

/// Points along the flat garment's boundary (`model`'s outline), `per_edge`
/// on each edge between two of its nodes, its nodes included: what the
/// region's outline in a view is matched to. `None` for an outline vertex
/// that is no node (the model's outlines have none).
pub fn boundary(model: &GarmentModel, per_edge: usize) -> Vec<SurfacePoint> {
    let node_at = |q: &Point2| model.nodes.iter().position(|p| (p - q).norm() < 1e-9);
    let corners: Vec<usize> = model.outline.iter().filter_map(node_at).collect();
    let mut points = Vec::new();
    for k in 0..corners.len() {
        let (a, b) = (corners[k], corners[(k + 1) % corners.len()]);
        for step in 0..per_edge.max(1) {
            let t = step as Real / per_edge.max(1) as Real;
            let weights = match step {
                0 => vec![(a, 1.0)],
                _ => vec![(a, 1.0 - t), (b, t)],
            };
            points.push(SurfacePoint { weights });
        }
    }
    points
}

/// The point of triangle `(a, b, c)` nearest `p`, as barycentric weights
/// of `a`, `b` and `c`: the cloth's contact search's
/// (`drape_physics::cloth::contact::closest_point_weights`), with a
/// collapsed triangle answered by its first corner.
pub fn closest_on_triangle(p: &Point3, a: &Point3, b: &Point3, c: &Point3) -> [Real; 3] {
    let w = drape_physics::cloth::contact::closest_point_weights(p, a, b, c);
    match w.iter().all(|x| x.is_finite()) {
        true => w,
        false => [1.0, 0.0, 0.0],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_nearest_point_of_a_triangle_is_inside_on_an_edge_or_at_a_corner() {
        let (a, b, c) = (
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        );
        // Above the inside: straight down.
        let w = closest_on_triangle(&Point3::new(0.25, 0.25, 0.7), &a, &b, &c);
        assert_relative_eq!(w[1], 0.25, epsilon = 1e-12);
        assert_relative_eq!(w[2], 0.25, epsilon = 1e-12);
        // Beyond the hypotenuse: its midpoint.
        let w = closest_on_triangle(&Point3::new(1.0, 1.0, 0.0), &a, &b, &c);
        assert_relative_eq!(w[1], 0.5, epsilon = 1e-12);
        assert_relative_eq!(w[2], 0.5, epsilon = 1e-12);
        // Behind a corner.
        let w = closest_on_triangle(&Point3::new(-1.0, -1.0, 0.3), &a, &b, &c);
        assert_eq!(w, [1.0, 0.0, 0.0]);
    }

    #[test]
    fn every_sample_is_a_convex_combination_of_its_triangle() {
        let points = samples(4, &[[0, 1, 2], [1, 3, 2]]);
        assert_eq!(points.len(), 4 + 2 * 4);
        for p in &points {
            let sum: Real = p.weights.iter().map(|w| w.1).sum();
            assert_relative_eq!(sum, 1.0, epsilon = 1e-12);
            assert!(p.weights.iter().all(|w| w.1 > 0.0));
        }
    }
}
