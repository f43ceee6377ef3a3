//! The dense garment mesh: the style's flat outline triangulated finely.
//!
//! 1. The outline (counter-clockwise) is resampled so that no boundary
//!    segment is longer than the target edge; coarse nodes that lie on the
//!    outline split its edges there, so they become boundary vertices.
//! 2. The interior is filled with a hexagonal lattice of the target edge
//!    (equilateral triangles: the bending model is isotropic on them), minus
//!    lattice points closer than half an edge to the boundary or to a coarse
//!    node; coarse nodes inside the outline are inserted exactly.
//! 3. A constrained Delaunay triangulation (`spade`) with the boundary as
//!    constraints; triangles outside the outline (in its concavities, e.g.
//!    between sleeve and trunk) are dropped.
//!
//! Every coarse node is a mesh vertex at its exact layout position
//! ([`DenseMesh::node_vertex`]), which is what ground truth refers to.

use drape_geom::{Point2, Point3, Real, polygon_contains, polygon_signed_area};
use spade::{ConstrainedDelaunayTriangulation, Triangulation};

/// Why a garment could not be meshed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// The outline is not a counter-clockwise polygon of at least 3 points.
    #[error("the garment outline must be a counter-clockwise polygon (signed area {area_m2} m²)")]
    BadOutline {
        /// Its signed area.
        area_m2: Real,
    },
    /// The target edge length is not positive or absurdly small.
    #[error("edge_m must be in [2 mm, 20 cm], got {0}")]
    BadEdge(Real),
    /// A coarse node lies outside the outline.
    #[error("coarse node {0} lies outside the garment outline")]
    NodeOutside(usize),
    /// The triangulator refused the points.
    #[error("triangulation failed: {0}")]
    Triangulation(String),
}

/// A dense triangle mesh of the flat garment.
#[derive(Clone, Debug, PartialEq)]
pub struct DenseMesh {
    /// Vertex positions in the flat layout, metres.
    pub uv: Vec<Point2>,
    /// Counter-clockwise triangles (front face toward +z of the layout).
    pub triangles: Vec<[usize; 3]>,
    /// `node_vertex[k]`: the vertex at coarse node `k + 1`.
    pub node_vertex: Vec<usize>,
    /// The target edge length used, metres.
    pub edge_m: Real,
}

fn distance_to_segment(p: &Point2, a: &Point2, b: &Point2) -> (Real, Real) {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    ((a + ab * t - p).norm(), t)
}

/// Meshes `outline` (counter-clockwise) with coarse `nodes` inserted exactly
/// and a target edge of `edge_m` metres.
pub fn mesh_garment(
    outline: &[Point2],
    nodes: &[Point2],
    edge_m: Real,
) -> Result<DenseMesh, MeshError> {
    let area = polygon_signed_area(outline);
    if outline.len() < 3 || area.is_nan() || area <= 0.0 {
        return Err(MeshError::BadOutline { area_m2: area });
    }
    if !(0.002..=0.2).contains(&edge_m) {
        return Err(MeshError::BadEdge(edge_m));
    }
    let on_boundary = 1e-7;
    let n_out = outline.len();
    // Which coarse nodes lie on which outline edge, at which parameter.
    let mut boundary_nodes: Vec<Vec<(Real, usize)>> = vec![Vec::new(); n_out];
    let mut interior_nodes = Vec::new();
    for (k, p) in nodes.iter().enumerate() {
        let hit = (0..n_out).find_map(|e| {
            let (d, t) = distance_to_segment(p, &outline[e], &outline[(e + 1) % n_out]);
            (d < on_boundary).then_some((e, t))
        });
        match hit {
            Some((e, t)) => boundary_nodes[e].push((t, k)),
            None if polygon_contains(outline, *p) => interior_nodes.push(k),
            None => return Err(MeshError::NodeOutside(k + 1)),
        }
    }
    let mut uv: Vec<Point2> = Vec::new();
    let mut node_vertex = vec![usize::MAX; nodes.len()];
    let add_point = |uv: &mut Vec<Point2>, p: Point2| -> usize {
        // Outline corners may coincide with nodes: reuse the vertex.
        if let Some(i) = uv.iter().rposition(|q| (q - p).norm() < on_boundary) {
            return i;
        }
        uv.push(p);
        uv.len() - 1
    };
    // 1. The boundary, as a closed chain of vertex indices.
    let mut chain: Vec<usize> = Vec::new();
    for e in 0..n_out {
        let (a, b) = (outline[e], outline[(e + 1) % n_out]);
        let mut stops: Vec<(Real, Option<usize>)> = vec![(0.0, None)];
        let mut on_edge = boundary_nodes[e].clone();
        on_edge.sort_by(|x, y| x.0.total_cmp(&y.0));
        stops.extend(on_edge.iter().map(|&(t, k)| (t, Some(k))));
        stops.push((1.0, None));
        for w in stops.windows(2) {
            let (t0, node0) = w[0];
            let t1 = w[1].0;
            let at = match node0 {
                Some(k) => nodes[k],
                None => a + (b - a) * t0,
            };
            let start = add_point(&mut uv, at);
            if let Some(k) = node0 {
                node_vertex[k] = start;
            }
            if chain.last() != Some(&start) {
                chain.push(start);
            }
            let length = (b - a).norm() * (t1 - t0);
            let pieces = (length / edge_m).ceil().max(1.0) as usize;
            for s in 1..pieces {
                let t = t0 + (t1 - t0) * s as Real / pieces as Real;
                let i = add_point(&mut uv, a + (b - a) * t);
                chain.push(i);
            }
        }
        // A node exactly at the edge's end is the next edge's start (t = 0).
        for &(t, k) in &on_edge {
            if t >= 1.0 - 1e-12 {
                node_vertex[k] = add_point(&mut uv, b);
            }
        }
    }
    if chain.first() == chain.last() {
        chain.pop();
    }
    for &k in &interior_nodes {
        node_vertex[k] = add_point(&mut uv, nodes[k]);
    }
    // 2. The hexagonal lattice inside, away from the boundary and nodes.
    let (lo, hi) = outline.iter().fold(
        (
            Point2::new(Real::MAX, Real::MAX),
            Point2::new(Real::MIN, Real::MIN),
        ),
        |(lo, hi), p| {
            (
                Point2::new(lo.x.min(p.x), lo.y.min(p.y)),
                Point2::new(hi.x.max(p.x), hi.y.max(p.y)),
            )
        },
    );
    let dy = edge_m * 3f64.sqrt() / 2.0;
    let rows = ((hi.y - lo.y) / dy).ceil() as usize + 1;
    let cols = ((hi.x - lo.x) / edge_m).ceil() as usize + 2;
    let keep_away = 0.5 * edge_m;
    let fixed: Vec<Point2> = interior_nodes.iter().map(|&k| nodes[k]).collect();
    for r in 0..rows {
        for c in 0..cols {
            let p = Point2::new(
                lo.x + edge_m * (c as Real + 0.5 * (r % 2) as Real) - 0.5 * edge_m,
                lo.y + dy * r as Real,
            );
            if !polygon_contains(outline, p) {
                continue;
            }
            let near_boundary = (0..n_out).any(|e| {
                distance_to_segment(&p, &outline[e], &outline[(e + 1) % n_out]).0 < keep_away
            });
            if near_boundary || fixed.iter().any(|q| (q - p).norm() < keep_away) {
                continue;
            }
            uv.push(p);
        }
    }
    // 3. Constrained Delaunay triangulation.
    let points: Vec<spade::Point2<Real>> =
        uv.iter().map(|p| spade::Point2::new(p.x, p.y)).collect();
    let edges: Vec<[usize; 2]> = (0..chain.len())
        .map(|i| [chain[i], chain[(i + 1) % chain.len()]])
        .collect();
    let cdt = ConstrainedDelaunayTriangulation::<spade::Point2<Real>>::bulk_load_cdt(points, edges)
        .map_err(|e| MeshError::Triangulation(format!("{e:?}")))?;
    if cdt.num_vertices() != uv.len() {
        return Err(MeshError::Triangulation(
            "duplicate points were merged".into(),
        ));
    }
    let mut triangles = Vec::with_capacity(cdt.num_inner_faces());
    for face in cdt.inner_faces() {
        let v = face.vertices().map(|h| h.fix().index());
        let centroid = Point2::from((uv[v[0]].coords + uv[v[1]].coords + uv[v[2]].coords) / 3.0);
        // Points resampled on a straight outline edge are collinear up to
        // rounding; the triangulator may join three of them into a sliver
        // of zero area outside the garment, whose centroid the containment
        // test cannot place: drop such slivers.
        let area2 = (uv[v[1]] - uv[v[0]]).perp(&(uv[v[2]] - uv[v[0]])).abs();
        if area2 > 1e-6 * edge_m * edge_m && polygon_contains(outline, centroid) {
            let t = [v[0], v[1], v[2]];
            let signed = (uv[t[1]] - uv[t[0]]).perp(&(uv[t[2]] - uv[t[0]]));
            triangles.push(if signed > 0.0 { t } else { [t[0], t[2], t[1]] });
        }
    }
    triangles.sort_unstable();
    Ok(DenseMesh {
        uv,
        triangles,
        node_vertex,
        edge_m,
    })
}

impl DenseMesh {
    /// A shape of this mesh (`x`, per vertex) carried over onto the layout
    /// points `uv` of another mesh of the same outline. Each point takes the
    /// barycentric blend of the triangle that contains it in the layout; a
    /// point a hair outside every triangle (the two outlines' chords differ
    /// along curves) takes the nearest one's, its weights clamped. The result
    /// is this mesh's piecewise-linear surface, sampled.
    pub fn carry_over(&self, x: &[Point3], uv: &[Point2]) -> Vec<Point3> {
        let lowest = |w: &[Real; 3]| w.iter().copied().fold(Real::MAX, Real::min);
        uv.iter()
            .map(|p| {
                let (t, w) = self
                    .triangles
                    .iter()
                    .map(|t| {
                        let [a, b, c] = t.map(|i| self.uv[i]);
                        (t, barycentric(p, &a, &b, &c))
                    })
                    .max_by(|(_, a), (_, b)| lowest(a).total_cmp(&lowest(b)))
                    .expect("a mesh has triangles");
                let w = w.map(|c| c.max(0.0));
                let sum: Real = w.iter().sum();
                let blend = (0..3).fold(Point3::origin().coords, |s, k| s + x[t[k]].coords * w[k]);
                Point3::from(blend / sum)
            })
            .collect()
    }
}

/// Barycentric weights of `p` in the triangle `(a, b, c)`.
fn barycentric(p: &Point2, a: &Point2, b: &Point2, c: &Point2) -> [Real; 3] {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let det = ab.x * ac.y - ab.y * ac.x;
    let wb = (ap.x * ac.y - ap.y * ac.x) / det;
    let wc = (ab.x * ap.y - ab.y * ap.x) / det;
    [1.0 - wb - wc, wb, wc]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l_shape() -> Vec<Point2> {
        [
            (0.0, 0.0),
            (0.4, 0.0),
            (0.4, 0.1),
            (0.1, 0.1),
            (0.1, 0.3),
            (0.0, 0.3),
        ]
        .iter()
        .map(|&(x, y)| Point2::new(x, y))
        .collect()
    }

    #[test]
    fn mesh_covers_the_outline_and_keeps_nodes_exact() {
        let outline = l_shape();
        let nodes = vec![
            Point2::new(0.0, 0.0),
            Point2::new(0.25, 0.0),
            Point2::new(0.05, 0.2),
            Point2::new(0.1, 0.1),
        ];
        let mesh = mesh_garment(&outline, &nodes, 0.02).unwrap();
        let area: Real = mesh
            .triangles
            .iter()
            .map(|t| 0.5 * (mesh.uv[t[1]] - mesh.uv[t[0]]).perp(&(mesh.uv[t[2]] - mesh.uv[t[0]])))
            .sum();
        assert!(
            (area - polygon_signed_area(&outline)).abs() < 1e-9,
            "area {area}"
        );
        assert!(
            mesh.triangles
                .iter()
                .all(
                    |t| (mesh.uv[t[1]] - mesh.uv[t[0]]).perp(&(mesh.uv[t[2]] - mesh.uv[t[0]]))
                        > 0.0
                )
        );
        for (k, p) in nodes.iter().enumerate() {
            assert_eq!(mesh.uv[mesh.node_vertex[k]], *p, "node {}", k + 1);
        }
        // Edges are about the target length.
        let mut longest: Real = 0.0;
        for t in &mesh.triangles {
            for k in 0..3 {
                longest = longest.max((mesh.uv[t[k]] - mesh.uv[t[(k + 1) % 3]]).norm());
            }
        }
        assert!(longest < 0.02 * 1.8, "longest edge {longest}");
    }

    #[test]
    fn carry_over_samples_the_piecewise_linear_surface() {
        let outline = l_shape();
        let nodes = vec![
            Point2::new(0.0, 0.0),
            Point2::new(0.25, 0.0),
            Point2::new(0.05, 0.2),
        ];
        let coarse = mesh_garment(&outline, &nodes, 0.05).unwrap();
        let fine = mesh_garment(&outline, &nodes, 0.015).unwrap();
        // Linear interpolation reproduces an affine shape exactly.
        let affine =
            |p: &Point2| Point3::new(0.3 * p.x - 0.2 * p.y + 1.0, 0.5 * p.y, p.x + p.y - 2.0);
        let x: Vec<Point3> = coarse.uv.iter().map(affine).collect();
        for (p, q) in fine.uv.iter().zip(coarse.carry_over(&x, &fine.uv)) {
            assert!((affine(p) - q).norm() < 1e-12, "{p} → {q}");
        }
        // Any shape: its own vertices come back, and the nodes, vertices of
        // both meshes, land on the coarse shape's nodes.
        let bent: Vec<Point3> = coarse
            .uv
            .iter()
            .map(|p| Point3::new(p.x, (9.0 * p.y).sin(), 4.0 * p.x * p.x))
            .collect();
        for (a, b) in coarse.carry_over(&bent, &coarse.uv).iter().zip(&bent) {
            assert!((a - b).norm() < 1e-12);
        }
        let carried = coarse.carry_over(&bent, &fine.uv);
        for k in 0..nodes.len() {
            let (a, b) = (carried[fine.node_vertex[k]], bent[coarse.node_vertex[k]]);
            assert!((a - b).norm() < 1e-12, "node {}: {a} vs {b}", k + 1);
        }
        assert!(fine.uv.len() > 4 * coarse.uv.len());
    }

    #[test]
    fn bad_input_is_refused() {
        let mut cw = l_shape();
        cw.reverse();
        assert!(matches!(
            mesh_garment(&cw, &[], 0.02),
            Err(MeshError::BadOutline { .. })
        ));
        assert!(matches!(
            mesh_garment(&l_shape(), &[Point2::new(0.3, 0.3)], 0.02),
            Err(MeshError::NodeOutside(1))
        ));
        assert!(matches!(
            mesh_garment(&l_shape(), &[], 0.0),
            Err(MeshError::BadEdge(_))
        ));
    }
}
