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
//!
//! A sewn garment ([`DenseMesh::sew`]) is two panels cut from that mesh, a
//! front and its mirror the back, joined along the outline's seams: the
//! vertices on a seam are shared, the others are copied. Its front panel is
//! the single sheet's mesh, so its nodes are points of the front.

use drape_geom::{Point2, Point3, Real, Vector3, polygon_contains, polygon_signed_area};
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
    /// The front panel: vertices `0..front.vertices`, triangles
    /// `0..front.triangles`; the back panel's own vertices and its
    /// triangles follow. A single sheet is all front.
    pub front: PanelSize,
    /// `back_of[v]`: the back panel's vertex at front vertex `v`'s layout
    /// point (`v` itself on a seam); empty for a single sheet.
    pub back_of: Vec<usize>,
}

/// How much of a mesh is its front panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PanelSize {
    /// Vertices of the front panel.
    pub vertices: usize,
    /// Triangles of the front panel.
    pub triangles: usize,
}

/// A garment's panel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Panel {
    /// The front, which the model's nodes are points of.
    Front,
    /// The back, sewn to the front along the seams.
    Back,
}

impl Panel {
    /// Its name in files: `front` or `back`.
    pub fn name(self) -> &'static str {
        match self {
            Panel::Front => "front",
            Panel::Back => "back",
        }
    }
}

fn distance_to_segment(p: &Point2, a: &Point2, b: &Point2) -> (Real, Real) {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    ((a + ab * t - p).norm(), t)
}

/// How close to the outline a coarse node counts as on it, and how close
/// two points are one vertex, metres.
const ON_BOUNDARY_M: Real = 1e-7;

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
    let placed = place_nodes(outline, nodes)?;
    let mut vertices = Vertices {
        uv: Vec::new(),
        node_vertex: vec![usize::MAX; nodes.len()],
    };
    // 1. The boundary, as a closed chain of vertex indices.
    let chain = vertices.boundary_chain(outline, nodes, &placed.on_edges, edge_m);
    for &k in &placed.interior {
        vertices.node_vertex[k] = vertices.add_point(nodes[k]);
    }
    let Vertices {
        mut uv,
        node_vertex,
    } = vertices;
    // 2. The hexagonal lattice inside, away from the boundary and nodes.
    let fixed: Vec<Point2> = placed.interior.iter().map(|&k| nodes[k]).collect();
    add_lattice(&mut uv, outline, &fixed, edge_m);
    // 3. Constrained Delaunay triangulation.
    let triangles = triangulate(&uv, &chain, outline, edge_m)?;
    Ok(DenseMesh {
        front: PanelSize {
            vertices: uv.len(),
            triangles: triangles.len(),
        },
        back_of: Vec::new(),
        uv,
        triangles,
        node_vertex,
        edge_m,
    })
}

/// Where the coarse nodes lie: on which outline edge, or inside.
struct PlacedNodes {
    /// `on_edges[e]`: the nodes on outline edge `e` (from point `e` to the
    /// next), each as its parameter along the edge and its index.
    on_edges: Vec<Vec<(Real, usize)>>,
    /// The nodes strictly inside the outline.
    interior: Vec<usize>,
}

/// Sorts `nodes` onto the outline's edges or its inside; a node outside
/// is an error.
fn place_nodes(outline: &[Point2], nodes: &[Point2]) -> Result<PlacedNodes, MeshError> {
    let n_out = outline.len();
    let mut on_edges: Vec<Vec<(Real, usize)>> = vec![Vec::new(); n_out];
    let mut interior = Vec::new();
    for (k, p) in nodes.iter().enumerate() {
        let hit = (0..n_out).find_map(|e| {
            let (d, t) = distance_to_segment(p, &outline[e], &outline[(e + 1) % n_out]);
            (d < ON_BOUNDARY_M).then_some((e, t))
        });
        match hit {
            Some((e, t)) => on_edges[e].push((t, k)),
            None if polygon_contains(outline, *p) => interior.push(k),
            None => return Err(MeshError::NodeOutside(k + 1)),
        }
    }
    Ok(PlacedNodes { on_edges, interior })
}

/// The mesh's vertices as they are added, and the vertex of each coarse
/// node once it has one (`usize::MAX` before).
struct Vertices {
    uv: Vec<Point2>,
    node_vertex: Vec<usize>,
}

impl Vertices {
    /// The vertex at `p`, added unless one is already there: outline
    /// corners may coincide with nodes.
    fn add_point(&mut self, p: Point2) -> usize {
        if let Some(i) = self.uv.iter().rposition(|q| (q - p).norm() < ON_BOUNDARY_M) {
            return i;
        }
        self.uv.push(p);
        self.uv.len() - 1
    }

    /// Resamples the outline at most `edge_m` apart, splitting its edges
    /// at the nodes `on_edges` puts on them, and returns the boundary as a
    /// closed chain of vertex indices (the first not repeated at the end).
    fn boundary_chain(
        &mut self,
        outline: &[Point2],
        nodes: &[Point2],
        on_edges: &[Vec<(Real, usize)>],
        edge_m: Real,
    ) -> Vec<usize> {
        let n_out = outline.len();
        let mut chain: Vec<usize> = Vec::new();
        for e in 0..n_out {
            let (a, b) = (outline[e], outline[(e + 1) % n_out]);
            let mut on_edge = on_edges[e].clone();
            on_edge.sort_by(|x, y| x.0.total_cmp(&y.0));
            self.resample_edge(&mut chain, (a, b), &on_edge, nodes, edge_m);
            // A node exactly at the edge's end is the next edge's start (t = 0).
            for &(t, k) in &on_edge {
                if t >= 1.0 - 1e-12 {
                    self.node_vertex[k] = self.add_point(b);
                }
            }
        }
        if chain.first() == chain.last() {
            chain.pop();
        }
        chain
    }

    /// Appends to `chain` the vertices along outline edge `a → b`, split at
    /// the nodes `on_edge` (sorted by parameter), each piece divided evenly
    /// into parts of at most `edge_m`; the edge's end is left to the next.
    fn resample_edge(
        &mut self,
        chain: &mut Vec<usize>,
        (a, b): (Point2, Point2),
        on_edge: &[(Real, usize)],
        nodes: &[Point2],
        edge_m: Real,
    ) {
        let mut stops: Vec<(Real, Option<usize>)> = vec![(0.0, None)];
        stops.extend(on_edge.iter().map(|&(t, k)| (t, Some(k))));
        stops.push((1.0, None));
        for w in stops.windows(2) {
            let (t0, node0) = w[0];
            let t1 = w[1].0;
            let at = match node0 {
                Some(k) => nodes[k],
                None => a + (b - a) * t0,
            };
            let start = self.add_point(at);
            if let Some(k) = node0 {
                self.node_vertex[k] = start;
            }
            if chain.last() != Some(&start) {
                chain.push(start);
            }
            let length = (b - a).norm() * (t1 - t0);
            let pieces = (length / edge_m).ceil().max(1.0) as usize;
            for s in 1..pieces {
                let t = t0 + (t1 - t0) * s as Real / pieces as Real;
                let i = self.add_point(a + (b - a) * t);
                chain.push(i);
            }
        }
    }
}

/// The outline's bounding box, lowest then highest corner.
fn bounding_box(outline: &[Point2]) -> (Point2, Point2) {
    outline.iter().fold(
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
    )
}

/// Adds to `uv` the points of a hexagonal lattice of edge `edge_m` inside
/// `outline`, less those within half an edge of it or of a `fixed` point.
fn add_lattice(uv: &mut Vec<Point2>, outline: &[Point2], fixed: &[Point2], edge_m: Real) {
    let n_out = outline.len();
    let (lo, hi) = bounding_box(outline);
    let dy = edge_m * 3f64.sqrt() / 2.0;
    let rows = ((hi.y - lo.y) / dy).ceil() as usize + 1;
    let cols = ((hi.x - lo.x) / edge_m).ceil() as usize + 2;
    let keep_away = 0.5 * edge_m;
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
}

/// The constrained Delaunay triangulation of `uv` with the closed boundary
/// `chain` as constraints, keeping the counter-clockwise triangles inside
/// `outline`, sorted.
fn triangulate(
    uv: &[Point2],
    chain: &[usize],
    outline: &[Point2],
    edge_m: Real,
) -> Result<Vec<[usize; 3]>, MeshError> {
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
    Ok(triangles)
}

/// Splits edge `(a, b)` of `triangles` at a new vertex `m`.
fn split_edge(triangles: &mut Vec<[usize; 3]>, (a, b): (usize, usize), m: usize) {
    let mut halves = Vec::new();
    for t in triangles.iter_mut() {
        for k in 0..3 {
            let (p, q, r) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            if (p, q) == (a, b) || (p, q) == (b, a) {
                *t = [p, m, r];
                halves.push([m, q, r]);
                break;
            }
        }
    }
    triangles.extend(halves);
}

impl DenseMesh {
    /// The garment sewn from two panels of this single-sheet mesh of
    /// `outline`: the front (this mesh) and the back (its copy, wound the
    /// other way so that both face outward), sharing the vertices on the
    /// outline's edges marked `sewn`. An edge between two seam vertices that
    /// is not itself on a seam (a chord across a corner, or a short open
    /// edge) is split first, so that no edge and no triangle of one panel is
    /// also the other's: the panels meet at the seams only.
    pub fn sew(&self, outline: &[Point2], sewn: &[bool]) -> DenseMesh {
        let n_out = outline.len();
        let seam_segment = |p: &Point2| {
            (0..n_out).find(|&e| {
                sewn.get(e) == Some(&true)
                    && distance_to_segment(p, &outline[e], &outline[(e + 1) % n_out]).0 < 1e-7
            })
        };
        let mut uv = self.uv.clone();
        let mut triangles = self.triangles.clone();
        let mut on_seam: Vec<Option<usize>> = uv.iter().map(seam_segment).collect();
        for (a, b) in drape_physics::cloth::mesh_edges(&triangles) {
            let (Some(sa), Some(sb)) = (on_seam[a], on_seam[b]) else {
                continue;
            };
            // On a seam when both ends lie on one sewn outline edge (a
            // corner vertex may report either of its two edges).
            let midpoint = Point2::from(0.5 * (uv[a].coords + uv[b].coords));
            if sa == sb || seam_segment(&midpoint).is_some() {
                continue;
            }
            uv.push(midpoint);
            on_seam.push(None);
            split_edge(&mut triangles, (a, b), uv.len() - 1);
        }
        triangles.sort_unstable();
        let front = PanelSize {
            vertices: uv.len(),
            triangles: triangles.len(),
        };
        let mut back_of = Vec::with_capacity(front.vertices);
        for v in 0..front.vertices {
            match on_seam[v] {
                Some(_) => back_of.push(v),
                None => {
                    uv.push(uv[v]);
                    back_of.push(uv.len() - 1);
                }
            }
        }
        let back: Vec<[usize; 3]> = triangles
            .iter()
            .map(|t| [back_of[t[0]], back_of[t[2]], back_of[t[1]]])
            .collect();
        triangles.extend(back);
        DenseMesh {
            uv,
            triangles,
            node_vertex: self.node_vertex.clone(),
            edge_m: self.edge_m,
            front,
            back_of,
        }
    }

    /// Whether this is a sewn garment (two panels) rather than one sheet.
    pub fn is_sewn(&self) -> bool {
        !self.back_of.is_empty()
    }

    /// The panel of triangle `t`.
    pub fn triangle_panel(&self, t: usize) -> Panel {
        match t < self.front.triangles {
            true => Panel::Front,
            false => Panel::Back,
        }
    }

    /// The panel vertex `v` is cut from: the front for a seam vertex (and
    /// for every vertex of a single sheet).
    pub fn vertex_panel(&self, v: usize) -> Panel {
        match v < self.front.vertices {
            true => Panel::Front,
            false => Panel::Back,
        }
    }

    /// Whether vertex `v` belongs to `panel` (a seam vertex to both).
    pub fn on_panel(&self, v: usize, panel: Panel) -> bool {
        match panel {
            Panel::Front => v < self.front.vertices,
            Panel::Back => self.is_sewn() && (v >= self.front.vertices || self.on_seam(v)),
        }
    }

    /// The layers that `vertices` (held in a gripper's jaws, say) take: the
    /// front if any is the front's, the back if any is the back's own (a
    /// seam vertex alone joins the layers, it does not hold the back).
    pub fn layers(&self, vertices: &[usize]) -> Vec<Panel> {
        let front = vertices.iter().any(|&v| v < self.front.vertices);
        let back = vertices.iter().any(|&v| v >= self.front.vertices);
        [(front, Panel::Front), (back, Panel::Back)]
            .into_iter()
            .filter_map(|(held, panel)| held.then_some(panel))
            .collect()
    }

    /// Whether vertex `v` is on a seam (in both panels).
    pub fn on_seam(&self, v: usize) -> bool {
        self.back_of.get(v) == Some(&v)
    }

    /// The front panel's triangles (all of a single sheet's): its boundary
    /// is the garment's whole outline, seams included.
    pub fn front_triangles(&self) -> &[[usize; 3]] {
        &self.triangles[..self.front.triangles]
    }

    /// The cloth at `x` as a surface whose panels are apart: the back's
    /// triangles take copies of the seam vertices, appended after `x`, so
    /// that a vertex's normal is its own panel's (the front's on a seam). A
    /// single sheet's surface is `x` and its triangles.
    pub fn panels_apart(&self, x: &[Point3]) -> (Vec<Point3>, Vec<[usize; 3]>) {
        let mut vertices = x.to_vec();
        let mut copy = vec![usize::MAX; self.front.vertices];
        let mut triangles = self.front_triangles().to_vec();
        for t in &self.triangles[self.front.triangles..] {
            triangles.push(t.map(|v| match self.on_seam(v) {
                false => v,
                true => {
                    if copy[v] == usize::MAX {
                        copy[v] = vertices.len();
                        vertices.push(x[v]);
                    }
                    copy[v]
                }
            }));
        }
        (vertices, triangles)
    }

    /// Unit vertex normals of the cloth at `x`, each from its own panel's
    /// triangles (the front's on a seam, where the two panels face
    /// opposite ways): the front's point out of its front face, the back's
    /// out of the back's.
    pub fn normals(&self, x: &[Point3]) -> Vec<Vector3> {
        let (vertices, triangles) = self.panels_apart(x);
        let mut normals = crate::render::vertex_normals(&vertices, &triangles);
        normals.truncate(x.len());
        normals
    }

    /// The garment's rest shape, where neighbourhood is measured
    /// ([`drape_physics::cloth::Cloth::rest_shape`]): the flat layout, with
    /// a sewn garment's front raised and its back lowered by their layout
    /// distance to the nearest seam, up to `apart_m` each, so that the
    /// panels are `2 · apart_m` apart away from the seams and meet on them.
    pub fn rest_shape(&self, outline: &[Point2], sewn: &[bool], apart_m: Real) -> Vec<Point3> {
        let n_out = outline.len();
        let to_seam = |p: &Point2| {
            (0..n_out)
                .filter(|&e| sewn.get(e) == Some(&true))
                .map(|e| distance_to_segment(p, &outline[e], &outline[(e + 1) % n_out]).0)
                .fold(Real::MAX, Real::min)
                .min(apart_m)
        };
        (0..self.uv.len())
            .map(|v| {
                let p = self.uv[v];
                let side = match (self.on_seam(v), v < self.front.vertices) {
                    _ if !self.is_sewn() => 0.0,
                    (true, _) => 0.0,
                    (false, true) => 1.0,
                    (false, false) => -1.0,
                };
                Point3::new(p.x, p.y, side * to_seam(&p))
            })
            .collect()
    }

    /// A shape of this mesh (`x`, per vertex) carried over onto `onto`,
    /// another mesh of the same outline. Each of its vertices takes the
    /// barycentric blend of the triangle of its own panel that contains it
    /// in the layout (the front's for a seam vertex); a point a hair outside
    /// every triangle (the two outlines' chords differ along curves) takes
    /// the nearest one's, its weights clamped. The result is this mesh's
    /// piecewise-linear surface, sampled.
    pub fn carry_over(&self, x: &[Point3], onto: &DenseMesh) -> Vec<Point3> {
        let lowest = |w: &[Real; 3]| w.iter().copied().fold(Real::MAX, Real::min);
        let in_panel = |panel: Panel| -> Vec<&[usize; 3]> {
            let own: Vec<&[usize; 3]> = (0..self.triangles.len())
                .filter(|&t| self.triangle_panel(t) == panel)
                .map(|t| &self.triangles[t])
                .collect();
            match own.is_empty() {
                true => self.triangles.iter().collect(),
                false => own,
            }
        };
        let panels = [in_panel(Panel::Front), in_panel(Panel::Back)];
        (0..onto.uv.len())
            .map(|v| {
                let p = &onto.uv[v];
                let candidates = &panels[onto.vertex_panel(v) as usize];
                let (t, w) = candidates
                    .iter()
                    .map(|t| {
                        let [a, b, c] = t.map(|i| self.uv[i]);
                        (*t, barycentric(p, &a, &b, &c))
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
        for (p, q) in fine.uv.iter().zip(coarse.carry_over(&x, &fine)) {
            assert!((affine(p) - q).norm() < 1e-12, "{p} → {q}");
        }
        // Any shape: its own vertices come back, and the nodes, vertices of
        // both meshes, land on the coarse shape's nodes.
        let bent: Vec<Point3> = coarse
            .uv
            .iter()
            .map(|p| Point3::new(p.x, (9.0 * p.y).sin(), 4.0 * p.x * p.x))
            .collect();
        for (a, b) in coarse.carry_over(&bent, &coarse).iter().zip(&bent) {
            assert!((a - b).norm() < 1e-12);
        }
        let carried = coarse.carry_over(&bent, &fine);
        for k in 0..nodes.len() {
            let (a, b) = (carried[fine.node_vertex[k]], bent[coarse.node_vertex[k]]);
            assert!((a - b).norm() < 1e-12, "node {}: {a} vs {b}", k + 1);
        }
        assert!(fine.uv.len() > 4 * coarse.uv.len());
    }

    /// The L shape's outline edges: sewn along its two long outer sides and
    /// the inner corner's two edges, open at the two short ends.
    fn l_seams() -> Vec<bool> {
        vec![true, false, true, true, false, true]
    }

    fn signed_area(uv: &[Point2], t: &[usize; 3]) -> Real {
        0.5 * (uv[t[1]] - uv[t[0]]).perp(&(uv[t[2]] - uv[t[0]]))
    }

    #[test]
    fn sewn_panels_meet_at_the_seams_only() {
        let outline = l_shape();
        let nodes = vec![Point2::new(0.0, 0.0), Point2::new(0.05, 0.2)];
        let sheet = mesh_garment(&outline, &nodes, 0.02).unwrap();
        let sewn = sheet.sew(&outline, &l_seams());
        assert!(sewn.is_sewn() && !sheet.is_sewn());
        // Two panels of equal area, facing opposite ways, the nodes on the front.
        let (front, back) = sewn.triangles.split_at(sewn.front.triangles);
        assert_eq!(front.len(), back.len());
        let area = |ts: &[[usize; 3]]| ts.iter().map(|t| signed_area(&sewn.uv, t)).sum::<Real>();
        let outline_area = polygon_signed_area(&outline);
        assert!((area(front) - outline_area).abs() < 1e-12);
        assert!((area(back) + outline_area).abs() < 1e-12);
        assert!(front.iter().all(|t| signed_area(&sewn.uv, t) > 0.0));
        assert!(sewn.node_vertex.iter().all(|&v| v < sewn.front.vertices));
        // Each undirected edge is in one or two triangles; it is in both
        // panels exactly when it lies on a sewn outline edge, and then once in
        // each (the seam joins the panels' boundaries).
        let mut uses: std::collections::HashMap<(usize, usize), [usize; 2]> = Default::default();
        for (t, tri) in sewn.triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                uses.entry((a.min(b), a.max(b))).or_default()[sewn.triangle_panel(t) as usize] += 1;
            }
        }
        let seams = l_seams();
        let on_sewn_edge = |a: usize, b: usize| {
            let mid = Point2::from(0.5 * (sewn.uv[a].coords + sewn.uv[b].coords));
            (0..outline.len()).any(|e| {
                seams[e]
                    && distance_to_segment(&mid, &outline[e], &outline[(e + 1) % outline.len()]).0
                        < 1e-9
            })
        };
        let mut seam_edges = 0;
        for (&(a, b), &[f, k]) in &uses {
            assert!(
                (1..=2).contains(&(f + k)),
                "edge {a}-{b} in {f}+{k} triangles"
            );
            if f > 0 && k > 0 {
                assert!(
                    on_sewn_edge(a, b),
                    "edge {a}-{b} joins the panels off a seam"
                );
                assert_eq!((f, k), (1, 1));
                assert!(sewn.on_seam(a) && sewn.on_seam(b));
                seam_edges += 1;
            } else {
                assert!(!on_sewn_edge(a, b), "seam edge {a}-{b} left open");
            }
        }
        assert!(seam_edges > 20, "{seam_edges} seam edges");
        // The back's vertices off the seams are its own, at the front's points.
        for v in 0..sewn.front.vertices {
            let b = sewn.back_of[v];
            assert_eq!(sewn.uv[b], sewn.uv[v]);
            assert_eq!(b == v, sewn.on_seam(v));
            assert!(sewn.on_panel(v, Panel::Front) && sewn.on_panel(b, Panel::Back));
        }
        assert_eq!(sewn.front_triangles(), front);
    }

    #[test]
    fn the_rest_shape_holds_the_panels_apart_and_meets_at_the_seams() {
        let outline = l_shape();
        let sewn = mesh_garment(&outline, &[], 0.02)
            .unwrap()
            .sew(&outline, &l_seams());
        let apart = 0.01;
        let rest = sewn.rest_shape(&outline, &l_seams(), apart);
        for v in 0..sewn.front.vertices {
            let (f, b) = (rest[v], rest[sewn.back_of[v]]);
            assert_eq!((f.x, f.y), (sewn.uv[v].x, sewn.uv[v].y));
            match sewn.on_seam(v) {
                true => assert_eq!(f.z, 0.0),
                false => assert!(f.z > 0.0 && f.z <= apart && b.z == -f.z, "{f} {b}"),
            }
        }
        // The middle of the bottom arm's open end lies 5 cm from the nearest
        // seam: the full gap.
        let far = (0..sewn.front.vertices)
            .find(|&v| (sewn.uv[v] - Point2::new(0.4, 0.05)).norm() < 0.015 && !sewn.on_seam(v))
            .expect("a vertex near the open end's middle");
        assert!(rest[far].z > 0.5 * apart, "{}", rest[far]);
        // A single sheet's rest shape is its flat layout.
        let sheet = mesh_garment(&outline, &[], 0.02).unwrap();
        assert!(
            sheet
                .rest_shape(&outline, &l_seams(), apart)
                .iter()
                .all(|p| p.z == 0.0)
        );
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
