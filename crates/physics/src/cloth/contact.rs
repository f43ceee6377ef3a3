//! Self-contact: vertex–triangle and edge–edge repulsion found with a
//! spatial grid.
//!
//! A vertex `p` closer than the cloth's contact thickness `d` to a triangle
//! `t` that does not contain it (and is not within `exclusion_m` of it in the
//! cloth's rest shape, its flat layout for a sheet, so that neighbours are
//! never "in contact") costs
//!
//! `E = −κ (r − d)² ln(r/d)`,   `r = |p − c|`,   `c = Σ_j w_j x_j`
//!
//! (the barrier of Li et al., *Incremental Potential Contact*, 2020) with `c`
//! the closest point of the triangle and `w` its barycentric weights. A
//! quadratic penalty's force stops growing at `k d`, so a fold pressed by
//! stronger membrane forces is pushed into the triangle's plane, where every
//! step is refused and the relaxation stalls; the barrier's force grows
//! without bound as `r → 0`. By the envelope theorem the gradient treats `w`
//! as constant: `∂E/∂p = E′(r) n`, `∂E/∂x_j = −E′(r) w_j n`, `n = (p − c)/r`.
//!
//! Two edges `(a, b)` and `(c, d)` that share no vertex (and are not
//! neighbours in the rest layout) cost the same barrier of the distance
//! between their closest points `a + s (b − a)` and `c + t (d − c)`. Without
//! it two edges can pass through each other with every vertex staying on
//! its side of every triangle: on the default pullover's 59 benchmark holds,
//! 20 stiff and 36 soft hangs had such crossings farther than 10 cm from the
//! jaws, and the layers they tangled jammed the relaxation.
//!
//! The Gauss–Newton Hessian `E″(r) (c cᵀ) ⊗ n nᵀ`, with `c = (1, −w₀, −w₁, −w₂)`
//! or `(1 − s, s, −(1 − t), −t)`, couples vertices that are far apart in the mesh, which would change the
//! sparsity pattern every step. It is replaced by the diagonal bound
//! `c cᵀ ≼ diag(|c_i| Σ_j |c_j|) = diag(2 |c_i|)` (Cauchy–Schwarz), so the
//! implicit system keeps its pattern and stays positive definite, and the
//! step only becomes more conservative.
//!
//! Candidate pairs are found once per time step within `d + slack` (edge
//! pairs around the vertex–triangle ones, [`find_edge_pairs`]); the
//! relaxation keeps every vertex from moving more than `slack` within a step
//! and refuses a step that moves a vertex through a candidate triangle or an
//! edge through a candidate edge.

use drape_geom::{Point3, Real, Vector3};

/// Self-contact parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelfContact {
    /// Contact thickness `d`: the distance below which a vertex and a triangle
    /// repel, metres. Default 4 mm: about a double layer of knit fabric.
    pub thickness_m: Real,
    /// Barrier stiffness `κ`, N/m per contact pair. Default 20 N/m: the
    /// repulsion is 0.1 N at half the thickness, and a pair carrying a
    /// 1.5 cm vertex's weight (≈ 1 mN) rests about 3.5 mm apart.
    pub stiffness_n_m: Real,
    /// Vertex–triangle pairs closer than this in the rest shape
    /// ([`Cloth::rest_shape`](super::Cloth::rest_shape)) never interact (they
    /// are neighbours), metres. Default 1 cm.
    pub exclusion_m: Real,
    /// Extra search radius, and the most a vertex may move in one step while
    /// contact is on, metres. Default 5 mm.
    pub slack_m: Real,
    /// Cloth within this rest-shape distance of a gripper's jaws has no
    /// self-contact, metres. Default 4 cm: the jaws squeeze the cloth
    /// around them into a bunch thinner than the contact thickness, which
    /// the barrier would otherwise fight for ever.
    pub grip_zone_m: Real,
    /// Which pairs the grip zone frees. Default [`GripZone::AnySide`].
    pub grip_zone: GripZone,
}

/// Which contact pairs a gripper's contact-free zone
/// ([`SelfContact::grip_zone_m`]) frees.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GripZone {
    /// Every pair with a side in the zone: a single sheet's cloth bunched
    /// around the jaws.
    #[default]
    AnySide,
    /// Only pairs with both sides in it: a sewn garment's two layers, where
    /// the jaws hold one, still keep each other apart next to the jaws
    /// (freed, the held layer passed through the other there and stayed).
    BothSides,
}

impl Default for SelfContact {
    fn default() -> Self {
        SelfContact {
            thickness_m: 0.004,
            stiffness_n_m: 20.0,
            exclusion_m: 0.01,
            slack_m: 0.005,
            grip_zone_m: 0.04,
            grip_zone: GripZone::AnySide,
        }
    }
}

/// Distance from a triangle's plane below which a vertex has no recorded
/// side, metres (0.1 µm, far below any contact thickness). Without it a
/// vertex found exactly in the plane gets a side from rounding noise, and
/// every move of it fails [`kept_side`], freezing the relaxation.
pub const SIDE_TOLERANCE_M: Real = 1e-7;

/// A candidate vertex–triangle pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPair {
    /// The vertex.
    pub vertex: usize,
    /// The triangle (index into the triangle list).
    pub triangle: usize,
    /// Which side of the triangle the vertex was on when found (+1 or −1
    /// along the triangle's normal; 0 when it lay within
    /// [`SIDE_TOLERANCE_M`] of the triangle's plane, where the side is
    /// undecided and not enforced).
    pub side: Real,
}

/// Closest point of triangle `(a, b, c)` to `p`, as barycentric weights
/// (Ericson, *Real-Time Collision Detection*, 5.1.5).
pub fn closest_point_weights(p: &Point3, a: &Point3, b: &Point3, c: &Point3) -> [Real; 3] {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return [0.0, 1.0, 0.0];
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return [1.0 - v, v, 0.0];
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return [0.0, 0.0, 1.0];
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return [1.0 - w, 0.0, w];
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return [0.0, 1.0 - w, w];
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    [1.0 - v - w, v, w]
}

/// A uniform grid of cells over the bounding box of a point set, each cell
/// listing its points (a counting sort), rebuilt without allocating once
/// warmed up. A box query visits its cells row by row, and a row of cells is
/// one contiguous run of points: no hash and no search per cell.
#[derive(Clone, Default)]
pub struct SpatialGrid {
    cell_m: Real,
    origin: Point3,
    dims: [usize; 3],
    /// `starts[c]..starts[c + 1]` indexes `items` for cell `c`
    /// (`c = i + nx (j + ny k)`).
    starts: Vec<u32>,
    /// Point indices, by cell, ascending within a cell.
    items: Vec<u32>,
    /// Each point's cell, while rebuilding.
    cells: Vec<u32>,
}

/// At most this many cells per point (and a floor for small sets): coarser
/// cells beyond it, so a far-flung point cannot make the grid huge.
const CELLS_PER_POINT: usize = 64;

impl SpatialGrid {
    /// Rebuilds the grid over `points` with cells of `cell_m` (or larger, if
    /// the points spread over more than [`CELLS_PER_POINT`] cells each).
    pub fn rebuild(&mut self, points: &[Point3], cell_m: Real) {
        let (mut lo, mut hi) = (Point3::origin(), Point3::origin());
        if let Some(first) = points.first() {
            (lo, hi) = (*first, *first);
        }
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let span = hi - lo;
        let limit = (CELLS_PER_POINT * points.len()).max(4096) as Real;
        let count = |cell: Real| span.map(|d| (d / cell).floor() + 1.0);
        let mut cell = cell_m.max(1e-9);
        let n: [usize; 3] = if span.iter().all(|d| d.is_finite()) {
            while count(cell).product() > limit {
                cell *= 2.0;
            }
            let c = count(cell);
            [c.x as usize, c.y as usize, c.z as usize]
        } else {
            // A point at infinity: one cell holds everything.
            cell = Real::INFINITY;
            [1, 1, 1]
        };
        self.cell_m = cell;
        self.origin = lo;
        self.dims = n;
        let total = n[0] * n[1] * n[2];
        // Count per cell, sum to each cell's end, then place the points in
        // reverse, moving each end back to its cell's start.
        self.starts.clear();
        self.starts.resize(total + 1, 0);
        self.cells.clear();
        for p in points {
            let c = self.cell_index(p);
            self.cells.push(c as u32);
            self.starts[c] += 1;
        }
        for c in 1..=total {
            self.starts[c] += self.starts[c - 1];
        }
        self.items.clear();
        self.items.resize(points.len(), 0);
        for (i, &c) in self.cells.iter().enumerate().rev() {
            self.starts[c as usize] -= 1;
            self.items[self.starts[c as usize] as usize] = i as u32;
        }
    }

    /// The cell coordinate of `v` along `axis`, clamped into the grid.
    fn axis_cell(&self, v: Real, axis: usize) -> usize {
        let t = ((v - self.origin[axis]) / self.cell_m).floor();
        // `as` saturates (NaN to 0); the clamp keeps it in the grid.
        (t.max(0.0) as usize).min(self.dims[axis] - 1)
    }

    fn cell_index(&self, p: &Point3) -> usize {
        let [i, j, k] = [0, 1, 2].map(|a| self.axis_cell(p[a], a));
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// Calls `f` for every point in a cell overlapping the box `[lo, hi]`,
    /// once each.
    pub fn for_each_in_box(&self, lo: &Point3, hi: &Point3, mut f: impl FnMut(usize)) {
        if self.items.is_empty() {
            return;
        }
        let [i0, j0, k0] = [0, 1, 2].map(|a| self.axis_cell(lo[a], a));
        let [i1, j1, k1] = [0, 1, 2].map(|a| self.axis_cell(hi[a], a));
        for k in k0..=k1 {
            for j in j0..=j1 {
                let row = self.dims[0] * (j + self.dims[1] * k);
                let (from, to) = (self.starts[row + i0], self.starts[row + i1 + 1]);
                for &item in &self.items[from as usize..to as usize] {
                    f(item as usize);
                }
            }
        }
    }
}

/// Finds the candidate pairs for the current positions into `pairs`
/// (sorted by triangle, then vertex: deterministic).
pub fn find_pairs(
    x: &[Point3],
    triangles: &[[usize; 3]],
    rest: &[Point3],
    exempt: &[bool],
    params: &SelfContact,
    grid: &mut SpatialGrid,
    pairs: &mut Vec<ContactPair>,
) {
    pairs.clear();
    let radius = params.thickness_m + params.slack_m;
    grid.rebuild(x, radius.max(1e-4));
    let mut found: Vec<usize> = Vec::new();
    let any_side = params.grip_zone == GripZone::AnySide;
    for (t, tri) in triangles.iter().enumerate() {
        let triangle_exempt = tri.iter().any(|&v| exempt[v]);
        if triangle_exempt && any_side {
            continue;
        }
        let (a, b, c) = (x[tri[0]], x[tri[1]], x[tri[2]]);
        let (lo, hi) = triangle_box(&a, &b, &c, radius);
        vertices_in_box(grid, x, &lo, &hi, &mut found);
        let normal = (b - a).cross(&(c - a));
        for &v in &found {
            let freed = match params.grip_zone {
                GripZone::AnySide => exempt[v],
                GripZone::BothSides => exempt[v] && triangle_exempt,
            };
            if tri.contains(&v) || freed {
                continue;
            }
            let p = x[v];
            let w = closest_point_weights(&p, &a, &b, &c);
            let closest = a.coords * w[0] + b.coords * w[1] + c.coords * w[2];
            if (p.coords - closest).norm() > radius {
                continue;
            }
            let (ra, rb, rc) = (rest[tri[0]], rest[tri[1]], rest[tri[2]]);
            let w = closest_point_weights(&rest[v], &ra, &rb, &rc);
            let rest_closest = ra.coords * w[0] + rb.coords * w[1] + rc.coords * w[2];
            if (rest[v].coords - rest_closest).norm() < params.exclusion_m {
                continue;
            }
            // The signed distance to the triangle's plane; a vertex (nearly)
            // in the plane, e.g. a sleeve lying on the trunk with both
            // layers pressed to the same table height, has no side yet.
            let offset = (p.coords - closest).dot(&normal) / normal.norm().max(1e-300);
            pairs.push(ContactPair {
                vertex: v,
                triangle: t,
                side: side_of(offset),
            });
        }
    }
}

/// The box around triangle `(a, b, c)` grown by `radius` on every side.
fn triangle_box(a: &Point3, b: &Point3, c: &Point3, radius: Real) -> (Point3, Point3) {
    let lo = Point3::new(
        a.x.min(b.x).min(c.x),
        a.y.min(b.y).min(c.y),
        a.z.min(b.z).min(c.z),
    ) - Vector3::repeat(radius);
    let hi = Point3::new(
        a.x.max(b.x).max(c.x),
        a.y.max(b.y).max(c.y),
        a.z.max(b.z).max(c.z),
    ) + Vector3::repeat(radius);
    (lo, hi)
}

/// The vertices of `x` inside the box `[lo, hi]`, sorted, into `found`.
/// The grid's cells overlap a larger box; a vertex within the radius of a
/// triangle lies in its box, so testing it first is exact and cheap.
fn vertices_in_box(
    grid: &SpatialGrid,
    x: &[Point3],
    lo: &Point3,
    hi: &Point3,
    found: &mut Vec<usize>,
) {
    found.clear();
    grid.for_each_in_box(lo, hi, |v| {
        let p = x[v];
        if (lo.x..=hi.x).contains(&p.x)
            && (lo.y..=hi.y).contains(&p.y)
            && (lo.z..=hi.z).contains(&p.z)
        {
            found.push(v);
        }
    });
    found.sort_unstable();
}

/// The side of a triangle's plane a vertex at signed distance `offset`
/// is on: `±1`, or 0 within [`SIDE_TOLERANCE_M`] of the plane.
fn side_of(offset: Real) -> Real {
    if offset.abs() < SIDE_TOLERANCE_M {
        0.0
    } else {
        offset.signum()
    }
}

/// One pair within the contact thickness. Its separation is
/// `r = n · Σ_k coefficients_k x_{members_k}`, so `∂r/∂x_{members_k} =
/// coefficients_k n` (the closest points held fixed: the envelope theorem).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairContact {
    /// Barrier energy `E(r)`, J.
    pub energy: Real,
    /// The four vertices: a vertex and its triangle's three, or two edges'.
    pub members: [usize; 4],
    /// `(1, −w₀, −w₁, −w₂)` with the triangle's closest-point weights, or
    /// `(1 − s, s, −(1 − t), −t)` with the edges' closest-point parameters.
    pub coefficients: [Real; 4],
    /// Unit normal from the closest point of the second primitive to the
    /// first's.
    pub normal: Vector3,
    /// Repulsion `−E′(r)` along the normal, N (positive).
    pub force: Real,
    /// Curvature `E″(r)`, N/m (positive).
    pub stiffness: Real,
}

/// The state of one pair at positions `x`; `None` when the pair is out of
/// range.
pub fn evaluate_pair(
    pair: &ContactPair,
    x: &[Point3],
    triangles: &[[usize; 3]],
    params: &SelfContact,
) -> Option<PairContact> {
    let tri = triangles[pair.triangle];
    let p = x[pair.vertex];
    let d = params.thickness_m;
    // Most candidates, found within the search radius, are out of range:
    // the distance to the triangle is at least that to its bounding box,
    // so a box gap of `d` rejects them before the closest point is sought.
    if box_gap(&[p], &[x[tri[0]], x[tri[1]], x[tri[2]]]) >= d {
        return None;
    }
    let w = closest_point_weights(&p, &x[tri[0]], &x[tri[1]], &x[tri[2]]);
    let c = x[tri[0]].coords * w[0] + x[tri[1]].coords * w[1] + x[tri[2]].coords * w[2];
    let r_vec = p.coords - c;
    let r = r_vec.norm();
    if r >= d || r < 1e-12 {
        return None;
    }
    let (energy, force, stiffness) = barrier(r, d, params.stiffness_n_m);
    Some(PairContact {
        energy,
        members: [pair.vertex, tri[0], tri[1], tri[2]],
        coefficients: [1.0, -w[0], -w[1], -w[2]],
        normal: r_vec / r,
        force,
        stiffness,
    })
}

/// A candidate pair of edges `(a, b)` and `(c, d)` that share no vertex.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EdgePair {
    /// The two edges' vertices.
    pub edges: [[usize; 2]; 2],
    /// The sign of the volume `((b − a) × (d − c)) · (c − a)` when found:
    /// which way round the edges pass each other (0 when they were nearly
    /// coplanar, undecided and not enforced).
    pub side: Real,
}

/// Closest points of the segments `p1 q1` and `p2 q2` as their parameters
/// `(s, t)` in `[0, 1]` (Ericson, *Real-Time Collision Detection*, 5.1.9).
pub fn segment_closest_parameters(
    p1: &Point3,
    q1: &Point3,
    p2: &Point3,
    q2: &Point3,
) -> (Real, Real) {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    let tiny = 1e-24;
    if a <= tiny && e <= tiny {
        return (0.0, 0.0);
    }
    if a <= tiny {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(&r);
    if e <= tiny {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(&d2);
    let denom = a * e - b * b;
    let mut s = if denom > tiny * a * e {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

fn edge_volume(x: &[Point3], [[a, b], [c, d]]: [[usize; 2]; 2]) -> Real {
    (x[b] - x[a]).cross(&(x[d] - x[c])).dot(&(x[c] - x[a]))
}

/// The edge–edge candidates near the vertex–triangle ones: every edge at a
/// candidate vertex against every edge of its candidate triangle, within
/// `d + slack` in space and not neighbours in the rest layout (sorted,
/// deterministic). `vertex_edges[v]` lists the other ends of the edges at
/// `v`. Two edges can pass through each other with no vertex meeting a
/// triangle, but with a search radius of about an edge length (the cell's
/// 2.4 cm) two edges that come close nearly always have a vertex that close
/// to a triangle of the other layer: the vertex–triangle search marks the
/// places to look, at a fraction of the cost of an edge search of its own.
/// With the physics default's 9 mm it misses more.
#[allow(clippy::too_many_arguments)]
pub fn find_edge_pairs(
    x: &[Point3],
    triangles: &[[usize; 3]],
    vertex_pairs: &[ContactPair],
    vertex_edges: &[Vec<usize>],
    rest: &[Point3],
    params: &SelfContact,
    pairs: &mut Vec<EdgePair>,
) {
    pairs.clear();
    let radius = params.thickness_m + params.slack_m;
    // Each candidate as one integer whose order is the lexicographic order
    // of its four vertex indices (each below 2³²): sorting these is several
    // times cheaper than sorting the index arrays, in the same order.
    let key = |[[a, b], [c, d]]: [[usize; 2]; 2]| {
        (a as u128) << 96 | (b as u128) << 64 | (c as u128) << 32 | d as u128
    };
    let index = |k: u128, shift: u32| ((k >> shift) & 0xffff_ffff) as usize;
    debug_assert!(x.len() as u128 <= 1 << 32);
    let mut candidates: Vec<u128> = Vec::new();
    for pair in vertex_pairs {
        let tri = triangles[pair.triangle];
        for &u in &vertex_edges[pair.vertex] {
            let first = [pair.vertex.min(u), pair.vertex.max(u)];
            for k in 0..3 {
                let (c, d) = (tri[k], tri[(k + 1) % 3]);
                let second = [c.min(d), c.max(d)];
                if first.iter().any(|v| second.contains(v)) {
                    continue;
                }
                candidates.push(key(if first < second {
                    [first, second]
                } else {
                    [second, first]
                }));
            }
        }
    }
    candidates.sort_unstable();
    candidates.dedup();
    for k in candidates {
        let edges = [[index(k, 96), index(k, 64)], [index(k, 32), index(k, 0)]];
        let [[a, b], [c, d]] = edges;
        if box_gap(&[x[a], x[b]], &[x[c], x[d]]) > radius {
            continue;
        }
        let (s, t) = segment_closest_parameters(&x[a], &x[b], &x[c], &x[d]);
        let gap = x[a] + (x[b] - x[a]) * s - (x[c] + (x[d] - x[c]) * t);
        if gap.norm() > radius {
            continue;
        }
        let (ua, ub, uc, ud) = (rest[a], rest[b], rest[c], rest[d]);
        let (rs, rt) = segment_closest_parameters(&ua, &ub, &uc, &ud);
        if (ua + (ub - ua) * rs - (uc + (ud - uc) * rt)).norm() < params.exclusion_m {
            continue;
        }
        let volume = edge_volume(x, edges);
        let scale = (x[b] - x[a]).norm() * (x[d] - x[c]).norm();
        let side = if volume.abs() < SIDE_TOLERANCE_M * scale {
            0.0
        } else {
            volume.signum()
        };
        pairs.push(EdgePair { edges, side });
    }
}

/// The state of an edge pair at positions `x`; `None` when out of range.
pub fn evaluate_edge_pair(
    pair: &EdgePair,
    x: &[Point3],
    params: &SelfContact,
) -> Option<PairContact> {
    let [[a, b], [c, d]] = pair.edges;
    // As for a vertex and a triangle: the boxes' gap bounds the distance.
    if box_gap(&[x[a], x[b]], &[x[c], x[d]]) >= params.thickness_m {
        return None;
    }
    let (s, t) = segment_closest_parameters(&x[a], &x[b], &x[c], &x[d]);
    let r_vec = (x[a] + (x[b] - x[a]) * s) - (x[c] + (x[d] - x[c]) * t);
    let r = r_vec.norm();
    if r >= params.thickness_m || r < 1e-12 {
        return None;
    }
    let (energy, force, stiffness) = barrier(r, params.thickness_m, params.stiffness_n_m);
    Some(PairContact {
        energy,
        members: [a, b, c, d],
        coefficients: [1.0 - s, s, -(1.0 - t), -t],
        normal: r_vec / r,
        force,
        stiffness,
    })
}

/// Whether the edges of `pair` still pass each other the way they did when
/// found (only checked where their closest points are inside both, where a
/// change means one edge went through the other).
pub fn kept_edge_side(pair: &EdgePair, x: &[Point3]) -> bool {
    if pair.side == 0.0 {
        return true;
    }
    // The side is nearly always kept: the volume's sign, cheap, decides
    // first, and only a changed sign asks where the closest points are.
    if edge_volume(x, pair.edges) * pair.side >= 0.0 {
        return true;
    }
    let [[a, b], [c, d]] = pair.edges;
    let (s, t) = segment_closest_parameters(&x[a], &x[b], &x[c], &x[d]);
    let inside = |u: Real| u > 1e-9 && u < 1.0 - 1e-9;
    !(inside(s) && inside(t))
}

/// The barrier `E(r) = −κ (r − d)² ln(r/d)` with its repulsion `−E′(r)`
/// and curvature `E″(r)`. Below `r₀ = d/4` it continues as its second-order
/// Taylor expansion about `r₀`: a vertex that an edge–edge crossing (which
/// vertex–triangle contact cannot see) left on the wrong side of a triangle
/// is then held by a bounded force (≈ 0.8 N at the defaults) instead of
/// one that grows without limit and wrecks the relaxation.
fn barrier(r: Real, d: Real, kappa: Real) -> (Real, Real, Real) {
    let at = |r: Real| {
        let (gap, log) = (r - d, (r / d).ln());
        (
            -kappa * gap * gap * log,
            kappa * (2.0 * gap * log + gap * gap / r),
            kappa * (-2.0 * log - 4.0 * gap / r + gap * gap / (r * r)),
        )
    };
    let r0 = 0.25 * d;
    if r >= r0 {
        return at(r);
    }
    let (e0, f0, k0) = at(r0);
    let s = r - r0;
    (e0 - f0 * s + 0.5 * k0 * s * s, f0 - k0 * s, k0)
}

/// Whether the vertex of `pair` is still on the side of its triangle's plane
/// where it was found (only checked when its closest point is inside the
/// triangle, where crossing the plane means passing through the cloth).
pub fn kept_side(pair: &ContactPair, x: &[Point3], triangles: &[[usize; 3]]) -> bool {
    if pair.side == 0.0 {
        return true;
    }
    let tri = triangles[pair.triangle];
    let (a, b, c) = (x[tri[0]], x[tri[1]], x[tri[2]]);
    let p = x[pair.vertex];
    // The side is nearly always kept: the plane's sign, cheap, decides
    // first, and only a changed sign asks where the closest point is.
    let normal = (b - a).cross(&(c - a));
    if (p - a).dot(&normal) * pair.side >= 0.0 {
        return true;
    }
    let w = closest_point_weights(&p, &a, &b, &c);
    w.iter().any(|&v| v <= 1e-9)
}

/// The largest gap along an axis between the bounding boxes of `first` and
/// `second` (0 or less where they overlap on every axis): a lower bound of
/// the distance between any points of their convex hulls.
fn box_gap(first: &[Point3], second: &[Point3]) -> Real {
    let bounds = |points: &[Point3], axis: usize| {
        (points.iter().map(|p| p[axis]))
            .fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    (0..3)
        .map(|axis| {
            let ((lo1, hi1), (lo2, hi2)) = (bounds(first, axis), bounds(second, axis));
            (lo2 - hi1).max(lo1 - hi2)
        })
        .fold(Real::NEG_INFINITY, Real::max)
}

/// Number of (edge, triangle) pairs that intersect, where the edge and the
/// triangle share no vertex: a count of places where the cloth passes
/// through itself ([`self_intersecting_pairs`]).
pub fn self_intersections(x: &[Point3], triangles: &[[usize; 3]]) -> usize {
    self_intersecting_pairs(x, triangles).len()
}

/// The (edge, triangle index) pairs that intersect, where the edge and the
/// triangle share no vertex, edges as `(low, high)` vertex pairs. `O(n)`
/// with a spatial grid over triangle centroids.
pub fn self_intersecting_pairs(
    x: &[Point3],
    triangles: &[[usize; 3]],
) -> Vec<((usize, usize), usize)> {
    let edges = super::mesh_edges(triangles);
    let longest = edges
        .iter()
        .map(|&(a, b)| (x[a] - x[b]).norm())
        .fold(0.0, Real::max)
        .max(1e-6);
    let centroids: Vec<Point3> = triangles
        .iter()
        .map(|t| Point3::from((x[t[0]].coords + x[t[1]].coords + x[t[2]].coords) / 3.0))
        .collect();
    let mut grid = SpatialGrid::default();
    grid.rebuild(&centroids, longest);
    let mut crossings = Vec::new();
    let mut found = Vec::new();
    for &(a, b) in &edges {
        let (p, q) = (x[a], x[b]);
        let lo = Point3::new(p.x.min(q.x), p.y.min(q.y), p.z.min(q.z)) - Vector3::repeat(longest);
        let hi = Point3::new(p.x.max(q.x), p.y.max(q.y), p.z.max(q.z)) + Vector3::repeat(longest);
        found.clear();
        grid.for_each_in_box(&lo, &hi, |t| found.push(t));
        found.sort_unstable();
        for &t in &found {
            let tri = triangles[t];
            if tri.contains(&a) || tri.contains(&b) {
                continue;
            }
            if segment_hits_triangle(&p, &q, &x[tri[0]], &x[tri[1]], &x[tri[2]]) {
                crossings.push(((a, b), t));
            }
        }
    }
    crossings
}

/// Whether segment `pq` crosses triangle `abc` (Möller–Trumbore).
fn segment_hits_triangle(p: &Point3, q: &Point3, a: &Point3, b: &Point3, c: &Point3) -> bool {
    let dir = q - p;
    let e1 = b - a;
    let e2 = c - a;
    let h = dir.cross(&e2);
    let det = e1.dot(&h);
    if det.abs() < 1e-15 {
        return false;
    }
    let inv = 1.0 / det;
    let s = p - a;
    let u = inv * s.dot(&h);
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let qv = s.cross(&e1);
    let v = inv * dir.dot(&qv);
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t = inv * e2.dot(&qv);
    (0.0..=1.0).contains(&t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic scatter in [0, 1) (a fixed LCG) from `seed`.
    fn uniform(seed: u64) -> impl FnMut() -> Real {
        let mut state = seed;
        move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as Real / (1u64 << 53) as Real
        }
    }

    /// A box query visits every point in the box exactly once (and may add
    /// nearby ones), and a far-flung or infinite point only coarsens the grid.
    #[test]
    fn grid_box_queries_find_each_point_in_the_box_once() {
        // A deterministic scatter over a 1 m cube.
        let mut next = uniform(12345);
        let cloud: Vec<Point3> = (0..500)
            .map(|_| Point3::new(next(), next(), next()))
            .collect();
        let far = Point3::new(1e6, 0.0, 0.0);
        for extra in [None, Some(far), Some(Point3::new(Real::INFINITY, 0.0, 0.0))] {
            let points: Vec<Point3> = cloud.iter().copied().chain(extra).collect();
            let mut grid = SpatialGrid::default();
            grid.rebuild(&points, 0.05);
            assert!(grid.starts.len() <= CELLS_PER_POINT * points.len() + 1);
            for (lo, hi) in [
                (Point3::new(0.2, 0.3, 0.1), Point3::new(0.35, 0.5, 0.2)),
                (Point3::new(-1.0, -1.0, -1.0), Point3::new(2.0, 2.0, 2.0)),
                (Point3::new(0.9, 0.9, 0.9), Point3::new(0.95, 0.99, 1.0)),
            ] {
                let mut visits = vec![0; points.len()];
                grid.for_each_in_box(&lo, &hi, |i| visits[i] += 1);
                for (p, &n) in points.iter().zip(&visits) {
                    let inside = (0..3).all(|a| lo[a] <= p[a] && p[a] <= hi[a]);
                    assert!(n <= 1, "{p} visited {n} times");
                    assert!(!inside || n == 1, "{p} is in the box but was not visited");
                }
            }
        }
    }

    /// The boxes' gap is a lower bound of the distance between the hulls,
    /// so rejecting a pair by it never drops one in range: on a scatter of
    /// vertices, triangles and edges a few millimetres apart, the pair is
    /// in range exactly when its closest points are nearer than `d`.
    #[test]
    fn the_box_gap_rejects_only_pairs_out_of_range() {
        let mut next = uniform(99);
        let params = SelfContact::default();
        let d = params.thickness_m;
        let (mut near, mut rejected_by_box) = (0, 0);
        for _ in 0..4000 {
            // Points in a 1.2 cm cube: distances on both sides of 4 mm.
            let mut point = || Point3::new(next(), next(), next()) * 0.012;
            let x = [point(), point(), point(), point()];
            let triangles = [[1, 2, 3]];
            let pair = ContactPair {
                vertex: 0,
                triangle: 0,
                side: 1.0,
            };
            let w = closest_point_weights(&x[0], &x[1], &x[2], &x[3]);
            let closest = x[1].coords * w[0] + x[2].coords * w[1] + x[3].coords * w[2];
            let r = (x[0].coords - closest).norm();
            let gap = box_gap(&[x[0]], &[x[1], x[2], x[3]]);
            assert!(gap <= r + 1e-15, "box gap {gap} above the distance {r}");
            assert_eq!(
                evaluate_pair(&pair, &x, &triangles, &params).is_some(),
                r < d
            );
            let edges = EdgePair {
                edges: [[0, 1], [2, 3]],
                side: 1.0,
            };
            let (s, t) = segment_closest_parameters(&x[0], &x[1], &x[2], &x[3]);
            let r = ((x[0] + (x[1] - x[0]) * s) - (x[2] + (x[3] - x[2]) * t)).norm();
            let gap = box_gap(&[x[0], x[1]], &[x[2], x[3]]);
            assert!(gap <= r + 1e-15, "box gap {gap} above the distance {r}");
            assert_eq!(evaluate_edge_pair(&edges, &x, &params).is_some(), r < d);
            near += usize::from(r < d);
            rejected_by_box += usize::from(gap >= d);
        }
        // Both cases are exercised.
        assert!(
            near > 100 && rejected_by_box > 100,
            "{near} {rejected_by_box}"
        );
    }

    /// The side checks decide by the sign first: the same answers as
    /// asking where the closest points are first.
    #[test]
    fn the_side_checks_agree_with_the_closest_points() {
        let mut uniform_01 = uniform(7);
        let mut next = || uniform_01() - 0.5;
        let triangles = [[1, 2, 3]];
        for _ in 0..4000 {
            let x: Vec<Point3> = (0..4)
                .map(|_| Point3::new(next(), next(), next()))
                .collect();
            for side in [-1.0, 1.0] {
                let pair = ContactPair {
                    vertex: 0,
                    triangle: 0,
                    side,
                };
                let w = closest_point_weights(&x[0], &x[1], &x[2], &x[3]);
                let normal = (x[2] - x[1]).cross(&(x[3] - x[1]));
                let kept = w.iter().any(|&v| v <= 1e-9) || (x[0] - x[1]).dot(&normal) * side >= 0.0;
                assert_eq!(kept_side(&pair, &x, &triangles), kept);
                let edges = EdgePair {
                    edges: [[0, 1], [2, 3]],
                    side,
                };
                let (s, t) = segment_closest_parameters(&x[0], &x[1], &x[2], &x[3]);
                let inside = |u: Real| u > 1e-9 && u < 1.0 - 1e-9;
                let kept = !(inside(s) && inside(t)) || edge_volume(&x, edges.edges) * side >= 0.0;
                assert_eq!(kept_edge_side(&edges, &x), kept);
            }
        }
    }

    #[test]
    fn closest_point_matches_brute_force() {
        let (a, b, c) = (
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.1, 0.0),
            Point3::new(0.2, 0.9, 0.3),
        );
        for p in [
            Point3::new(0.3, 0.3, 0.5),
            Point3::new(-1.0, -1.0, 0.0),
            Point3::new(2.0, 0.0, 0.0),
            Point3::new(0.7, 0.7, -0.2),
        ] {
            let w = closest_point_weights(&p, &a, &b, &c);
            let best = (a.coords * w[0] + b.coords * w[1] + c.coords * w[2] - p.coords).norm();
            let n = 200;
            let mut brute = Real::INFINITY;
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let (u, v) = (i as Real / n as Real, j as Real / n as Real);
                    let q = a.coords * (1.0 - u - v) + b.coords * u + c.coords * v;
                    brute = brute.min((q - p.coords).norm());
                }
            }
            assert!(
                best <= brute + 1e-12 && best > brute - 1e-2,
                "{best} vs {brute}"
            );
        }
    }

    #[test]
    fn pair_gradient_matches_finite_differences() {
        let tri = vec![[0, 1, 2]];
        let x = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.02, 0.0, 0.0),
            Point3::new(0.0, 0.02, 0.0),
            Point3::new(0.006, 0.005, 0.002),
        ];
        let params = SelfContact::default();
        let pair = ContactPair {
            vertex: 3,
            triangle: 0,
            side: 1.0,
        };
        let energy =
            |x: &[Point3]| evaluate_pair(&pair, x, &tri, &params).map_or(0.0, |e| e.energy);
        let contact = evaluate_pair(&pair, &x, &tri, &params).unwrap();
        assert_eq!(contact.members, [3, 0, 1, 2]);
        let w = contact.coefficients.map(|c| -c);
        let (w, n, f) = ([w[1], w[2], w[3]], contact.normal, contact.force);
        // The curvature is the derivative of the force along the normal.
        let along = |r: Real| {
            let mut y = x.clone();
            y[3] = Point3::new(0.006, 0.005, r);
            evaluate_pair(&pair, &y, &tri, &params).map_or(0.0, |e| e.force)
        };
        let fd_stiffness = -(along(0.002 + 1e-8) - along(0.002 - 1e-8)) / 2e-8;
        assert!(
            (fd_stiffness - contact.stiffness).abs() < 1e-5 * contact.stiffness,
            "{fd_stiffness} vs {}",
            contact.stiffness
        );
        let mut grad = [Vector3::zeros(); 4];
        grad[3] = -f * n;
        for j in 0..3 {
            grad[j] = f * w[j] * n;
        }
        let h = 1e-8;
        for v in 0..4 {
            for k in 0..3 {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[v][k] += h;
                xm[v][k] -= h;
                let fd = (energy(&xp) - energy(&xm)) / (2.0 * h);
                assert!(
                    (fd - grad[v][k]).abs() < 1e-7,
                    "{v} {k}: {fd} vs {}",
                    grad[v][k]
                );
            }
        }
    }

    #[test]
    fn segment_closest_points_are_the_nearest_pair() {
        let (p1, q1) = (Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0));
        for (p2, q2) in [
            (Point3::new(0.3, -1.0, 0.2), Point3::new(0.6, 1.0, 0.3)),
            (Point3::new(1.5, 0.5, 0.0), Point3::new(2.0, 1.0, 0.1)),
            (Point3::new(-0.5, 0.1, 0.1), Point3::new(1.5, 0.1, 0.1)),
            (Point3::new(0.2, 0.0, 0.5), Point3::new(0.2, 0.0, 0.5)),
        ] {
            let (s, t) = segment_closest_parameters(&p1, &q1, &p2, &q2);
            let at = |s: Real, t: Real| (p1 + (q1 - p1) * s - (p2 + (q2 - p2) * t)).norm();
            let n = 400;
            let brute = (0..=n)
                .flat_map(|i| (0..=n).map(move |j| (i as Real / n as Real, j as Real / n as Real)))
                .map(|(u, v)| at(u, v))
                .fold(Real::INFINITY, Real::min);
            assert!(
                at(s, t) <= brute + 1e-12 && at(s, t) > brute - 1e-2,
                "{} vs {brute}",
                at(s, t)
            );
        }
    }

    #[test]
    fn edge_pair_gradient_matches_finite_differences_and_a_crossing_is_refused() {
        // Two edges crossing at right angles, 2 mm apart.
        let mut x = vec![
            Point3::new(-0.01, 0.001, 0.0),
            Point3::new(0.012, -0.002, 0.0),
            Point3::new(0.002, -0.01, 0.002),
            Point3::new(-0.001, 0.011, 0.0025),
        ];
        let params = SelfContact::default();
        let pair = EdgePair {
            edges: [[0, 1], [2, 3]],
            side: edge_volume(&x, [[0, 1], [2, 3]]).signum(),
        };
        let energy = |x: &[Point3]| evaluate_edge_pair(&pair, x, &params).map_or(0.0, |e| e.energy);
        let contact = evaluate_edge_pair(&pair, &x, &params).unwrap();
        assert!((contact.coefficients.iter().sum::<Real>()).abs() < 1e-12);
        let h = 1e-8;
        for (k, &v) in contact.members.iter().enumerate() {
            let grad = -contact.force * contact.coefficients[k] * contact.normal;
            for a in 0..3 {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[v][a] += h;
                xm[v][a] -= h;
                let fd = (energy(&xp) - energy(&xm)) / (2.0 * h);
                assert!((fd - grad[a]).abs() < 1e-7, "{v} {a}: {fd} vs {}", grad[a]);
            }
        }
        // The edges repel: the second is pushed up, away from the first.
        assert!(contact.normal.z < -0.9 && contact.force > 0.0);
        assert!(kept_edge_side(&pair, &x));
        // Moved down through the first edge, the second has crossed it.
        for p in &mut x[2..] {
            p.z -= 0.005;
        }
        assert!(!kept_edge_side(&pair, &x));
    }

    /// One triangle and a fourth vertex, apart in the rest shape (no
    /// neighbours).
    fn a_triangle_and_a_vertex_far_from_it_at_rest() -> (Vec<[usize; 3]>, [Point3; 4]) {
        let rest = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.1, 0.0, 0.0),
            Point3::new(0.0, 0.1, 0.0),
            Point3::new(0.5, 0.5, 0.0),
        ];
        (vec![[0, 1, 2]], rest)
    }

    #[test]
    fn a_vertex_in_the_plane_of_its_triangle_has_no_side_to_keep() {
        // Two layers pressed to the same height (a sleeve lying on the trunk
        // on the table): the upper vertex's side is undecided, so moving it
        // either way is allowed; one found clearly above must stay above.
        let (tri, rest) = a_triangle_and_a_vertex_far_from_it_at_rest();
        let params = SelfContact::default();
        let mut grid = SpatialGrid::default();
        let mut pairs = Vec::new();
        for (height, side) in [(1e-12, 0.0), (2e-3, 1.0)] {
            let mut x = vec![
                Point3::new(0.0, 0.0, 0.0),
                Point3::new(0.1, 0.0, 0.0),
                Point3::new(0.0, 0.1, 0.0),
                Point3::new(0.02, 0.02, height),
            ];
            find_pairs(&x, &tri, &rest, &[false; 4], &params, &mut grid, &mut pairs);
            assert_eq!(pairs.len(), 1);
            assert_eq!(pairs[0].side, side);
            x[3].z = -1e-3;
            assert_eq!(kept_side(&pairs[0], &x, &tri), side == 0.0);
        }
    }

    #[test]
    fn the_grip_zone_frees_a_pair_with_a_side_in_it_or_only_with_both() {
        // A vertex 2 mm over a triangle, far apart in the rest shape.
        let (tri, rest) = a_triangle_and_a_vertex_far_from_it_at_rest();
        let x = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.1, 0.0, 0.0),
            Point3::new(0.0, 0.1, 0.0),
            Point3::new(0.02, 0.02, 0.002),
        ];
        let (mut grid, mut pairs) = (SpatialGrid::default(), Vec::new());
        let found =
            |zone: GripZone, exempt: [bool; 4], grid: &mut SpatialGrid, pairs: &mut Vec<_>| {
                let params = SelfContact {
                    grip_zone: zone,
                    ..SelfContact::default()
                };
                find_pairs(&x, &tri, &rest, &exempt, &params, grid, pairs);
                pairs.len()
            };
        let vertex_held = [false, false, false, true];
        let triangle_held = [true, false, false, false];
        let both_held = [true, false, false, true];
        for (exempt, any, both) in [
            ([false; 4], 1, 1),
            (vertex_held, 0, 1),
            (triangle_held, 0, 1),
            (both_held, 0, 0),
        ] {
            assert_eq!(found(GripZone::AnySide, exempt, &mut grid, &mut pairs), any);
            assert_eq!(
                found(GripZone::BothSides, exempt, &mut grid, &mut pairs),
                both
            );
        }
    }

    #[test]
    fn crossing_sheets_are_counted_and_separate_ones_are_not() {
        // Two unit squares: one in z = 0, the other vertical through it.
        let mut x = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.5, -0.5, -0.5),
            Point3::new(0.5, 1.5, -0.5),
            Point3::new(0.5, 1.5, 0.5),
            Point3::new(0.5, -0.5, 0.5),
        ];
        let t = vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
        assert!(self_intersections(&x, &t) > 0);
        for p in x.iter_mut().skip(4) {
            p.z += 2.0;
        }
        assert_eq!(self_intersections(&x, &t), 0);
    }
}
