//! The individual garment model: nodes, triangles, springs, parts, mirror.

use std::collections::BTreeSet;

use drape_geom::{NodeId, Point2, Real, Vector2};
use serde::Serialize;

use crate::layout::layout;
use crate::{GarmentError, GarmentSpec, Material, Sizes, Style};

/// What a spring stands for; see the crate docs for the design.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SpringKind {
    /// An edge of the triangulation.
    Structural,
    /// The second diagonal of a quad.
    Shear,
    /// Across a node, joining two edges that continue each other.
    Bending,
}

/// A spring between two nodes (0-based indices).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Spring {
    /// First node.
    pub a: usize,
    /// Second node.
    pub b: usize,
    /// Length in the flat layout, metres.
    pub rest_length_m: Real,
    /// Stiffness in tension, N/m.
    pub stiffness_n_m: Real,
    /// Its role.
    pub kind: SpringKind,
}

/// A named part of the garment at a node.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Part {
    /// The name (`left_shoulder`).
    pub name: String,
    /// The node.
    pub node: NodeId,
}

/// The edge a part is grasped across, in the flat layout: the jaws close
/// over it, the fingers pointing `into` the cloth perpendicular to it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspEdge {
    /// Unit direction of the edge from the part's node.
    pub along: Vector2,
    /// Unit direction perpendicular to it, into the cloth.
    pub into: Vector2,
}

/// An individual garment model in its flat layout (see the crate docs).
#[derive(Clone, Debug, PartialEq)]
pub struct GarmentModel {
    /// The style.
    pub style: Style,
    /// The sizes it was built from.
    pub sizes: Sizes,
    /// The material.
    pub material: Material,
    /// Node positions in the flat layout, metres.
    pub nodes: Vec<Point2>,
    /// Counter-clockwise triangles (front view), 0-based node indices.
    pub triangles: Vec<[usize; 3]>,
    /// Every spring, structural first, then shear, then bending.
    pub springs: Vec<Spring>,
    /// Named parts, in a fixed order.
    pub parts: Vec<Part>,
    /// `mirror[i]`: the node mirroring node `i + 1` left-right.
    pub mirror: Vec<NodeId>,
    /// The flat garment's boundary, counter-clockwise; every node lies on it
    /// or inside. Finer meshes of the same garment are made from it.
    pub outline: Vec<Point2>,
    /// `sewn[i]`: the outline's edge from point `i` to the next is a seam
    /// joining the garment's front and back (the sides, the shoulders, the
    /// sleeves); the others are open (the hem, the cuffs, the neckline) or,
    /// for a towel, a single layer's edge. Front and back are cut from one
    /// outline, mirrored.
    pub sewn: Vec<bool>,
    /// Lumped node masses, kg: a third of each adjacent triangle's mass.
    pub node_mass_kg: Vec<Real>,
}

impl GarmentModel {
    /// Builds the individual model of `spec`.
    pub fn build(spec: &GarmentSpec) -> Result<GarmentModel, GarmentError> {
        spec.material.validate()?;
        let given: Vec<(String, f64)> = spec.sizes.iter().map(|(k, v)| (k.into(), v)).collect();
        let sizes = Sizes::new(spec.style, &given)?;
        let layout = layout(spec.style, &sizes);
        let nodes = layout.nodes;
        let mirror = layout.mirror;
        let quads = mirrored_quads(&layout.left_quads, &mirror);
        let triangles: Vec<[usize; 3]> = quads
            .iter()
            .flat_map(|&[a, b, c, d]| [[a, b, d], [b, c, d]])
            .collect();
        let material = spec.material;
        let springs = springs(&nodes, &triangles, &quads, &material);
        let node_mass_kg = node_masses(&nodes, &triangles, &material, spec.style);
        Ok(GarmentModel {
            style: spec.style,
            sizes,
            material,
            triangles,
            springs,
            parts: layout
                .parts
                .iter()
                .map(|&(name, node)| Part {
                    name: name.to_string(),
                    node: NodeId(node),
                })
                .collect(),
            mirror: mirror.iter().map(|&m| NodeId::from_index(m)).collect(),
            outline: layout.outline,
            sewn: layout.sewn,
            node_mass_kg,
            nodes,
        })
    }

    /// The node of a named part.
    pub fn part(&self, name: &str) -> Option<NodeId> {
        self.parts.iter().find(|p| p.name == name).map(|p| p.node)
    }

    /// The edge a part at `node` is grasped across: of the two outline
    /// edges at the node, the more nearly horizontal in the flat layout
    /// (the shoulder line 1-2 at a shoulder, as the paper grasps it; the hem
    /// at a hem corner, the waist at a waist corner), the shorter of two
    /// equally steep ones (the cuff at a cuff). `None` for a node inside
    /// the outline.
    pub fn grasp_edge(&self, node: NodeId) -> Option<GraspEdge> {
        let p = self.nodes[node.index()];
        let n = self.outline.len();
        let at = self.outline.iter().position(|q| (q - p).norm() < 1e-9)?;
        // The outline runs counter-clockwise, so the cloth lies to the left
        // of the way forward and to the right of the way back.
        let left = |d: Vector2| Vector2::new(-d.y, d.x);
        let forward = self.outline[(at + 1) % n] - p;
        let back = self.outline[(at + n - 1) % n] - p;
        let steepness = |d: &Vector2| d.y.abs() / d.norm();
        let forward_first = match steepness(&forward) - steepness(&back) {
            s if s.abs() < 1e-6 => forward.norm() <= back.norm(),
            s => s < 0.0,
        };
        let (along, into) = if forward_first {
            (forward.normalize(), left(forward.normalize()))
        } else {
            (back.normalize(), -left(back.normalize()))
        };
        Some(GraspEdge { along, into })
    }

    /// Total mass, kg.
    pub fn mass_kg(&self) -> Real {
        self.node_mass_kg.iter().sum()
    }

    /// Pairs of nodes joined by an edge of the triangulation, each once, in
    /// a fixed order (`a < b`): the holds "between adjacent nodes".
    pub fn adjacent_pairs(&self) -> Vec<(NodeId, NodeId)> {
        self.springs
            .iter()
            .filter(|s| s.kind == SpringKind::Structural)
            .map(|s| {
                (
                    NodeId::from_index(s.a.min(s.b)),
                    NodeId::from_index(s.a.max(s.b)),
                )
            })
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect()
    }
}

/// The left half's quads and their mirror images (`mirror`: each node's
/// 0-based mirror), keeping counter-clockwise order; a quad on the middle
/// line mirrors onto itself and is kept once.
fn mirrored_quads(left_quads: &[[usize; 4]], mirror: &[usize]) -> Vec<[usize; 4]> {
    let mut quads = left_quads.to_vec();
    for q in left_quads {
        let m = [mirror[q[0]], mirror[q[3]], mirror[q[2]], mirror[q[1]]];
        if !quads.iter().any(|existing| same_cycle(existing, &m)) {
            quads.push(m);
        }
    }
    quads
}

/// The springs being collected, each pair of nodes joined at most once
/// (the first kind to join it wins), at its length in the flat layout.
struct SpringSet<'a> {
    nodes: &'a [Point2],
    springs: Vec<Spring>,
    joined: BTreeSet<(usize, usize)>,
}

impl SpringSet<'_> {
    fn add(&mut self, a: usize, b: usize, stiffness_n_m: Real, kind: SpringKind) {
        if self.joined.insert((a.min(b), a.max(b))) {
            self.springs.push(Spring {
                a,
                b,
                rest_length_m: (self.nodes[a] - self.nodes[b]).norm(),
                stiffness_n_m,
                kind,
            });
        }
    }
}

/// Every spring: the triangles' edges, the quads' second diagonals, then
/// the bending springs across each node.
fn springs(
    nodes: &[Point2],
    triangles: &[[usize; 3]],
    quads: &[[usize; 4]],
    material: &Material,
) -> Vec<Spring> {
    let structural: BTreeSet<(usize, usize)> = triangles
        .iter()
        .flat_map(|t| (0..3).map(|k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
        .collect();
    let mut set = SpringSet {
        nodes,
        springs: Vec::new(),
        joined: BTreeSet::new(),
    };
    for &(a, b) in &structural {
        set.add(a, b, material.stretch_stiffness_n_m, SpringKind::Structural);
    }
    for q in quads {
        set.add(q[0], q[2], material.shear_stiffness_n_m, SpringKind::Shear);
    }
    add_bending_springs(&mut set, &structural, material);
    set.springs
}

/// A bending spring joins the far ends of two `structural` edges at a node
/// that continue each other (at least 150° apart).
fn add_bending_springs(
    set: &mut SpringSet,
    structural: &BTreeSet<(usize, usize)>,
    material: &Material,
) {
    let nodes = set.nodes;
    for b in 0..nodes.len() {
        let neighbours: Vec<usize> = structural
            .iter()
            .filter_map(|&(p, q)| (p == b).then_some(q).or((q == b).then_some(p)))
            .collect();
        for (i, &a) in neighbours.iter().enumerate() {
            for &c in &neighbours[i + 1..] {
                let (u, v) = (nodes[a] - nodes[b], nodes[c] - nodes[b]);
                let cos = u.dot(&v) / (u.norm() * v.norm());
                if cos <= (150f64).to_radians().cos() {
                    // In tension a bending spring is as stiff as the
                    // membrane; its role is in compression (see crate docs).
                    set.add(a, c, material.stretch_stiffness_n_m, SpringKind::Bending);
                }
            }
        }
    }
}

/// Lumped node masses: a third of each adjacent triangle's mass. Panics on
/// a triangle that is not counter-clockwise (a layout bug of `style`).
fn node_masses(
    nodes: &[Point2],
    triangles: &[[usize; 3]],
    material: &Material,
    style: Style,
) -> Vec<Real> {
    let mut node_mass_kg = vec![0.0; nodes.len()];
    for &[a, b, c] in triangles {
        let area = 0.5 * (nodes[b] - nodes[a]).perp(&(nodes[c] - nodes[a]));
        assert!(
            area > 0.0,
            "triangle {a}-{b}-{c} of {style} is not counter-clockwise"
        );
        for n in [a, b, c] {
            node_mass_kg[n] += area * material.areal_density_kg_m2 / 3.0;
        }
    }
    node_mass_kg
}

/// Whether two quads are the same cycle of nodes, in either direction.
fn same_cycle(p: &[usize; 4], q: &[usize; 4]) -> bool {
    let mut a = *p;
    let mut b = *q;
    a.sort_unstable();
    b.sort_unstable();
    a == b
}
