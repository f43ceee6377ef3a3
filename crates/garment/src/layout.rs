//! The common model of each style: node positions in the flat layout, the
//! quads between them, the left-right mirror, the named parts and the outline.

use drape_geom::{Point2, Vector2};

use crate::{Sizes, Style};

/// A style's common model scaled to sizes, before springs are derived.
pub struct Layout {
    /// Node positions, flat layout, metres (index = node − 1).
    pub nodes: Vec<Point2>,
    /// Counter-clockwise quads `[a, b, c, d]` (0-based), left half and middle.
    /// Each is split along `b-d`; `a-c` becomes a shear spring.
    pub left_quads: Vec<[usize; 4]>,
    /// `mirror[i]`: the node mirroring node `i` across the middle line.
    pub mirror: Vec<usize>,
    /// Named parts (1-based node numbers).
    pub parts: Vec<(&'static str, u32)>,
    /// The boundary, counter-clockwise.
    pub outline: Vec<Point2>,
    /// `sewn[i]`: the outline's edge from point `i` to the next is a seam.
    pub sewn: Vec<bool>,
}

/// Pairs (1-based) swapped by the mirror; unlisted nodes map to themselves.
fn mirror_map(count: usize, pairs: &[(usize, usize)]) -> Vec<usize> {
    let mut mirror: Vec<usize> = (0..count).collect();
    for &(a, b) in pairs {
        mirror[a - 1] = b - 1;
        mirror[b - 1] = a - 1;
    }
    mirror
}

/// 1-based quads to 0-based.
fn quads(list: &[[usize; 4]]) -> Vec<[usize; 4]> {
    list.iter().map(|q| q.map(|n| n - 1)).collect()
}

/// Outline through 1-based nodes, with extra points `(after_node, point)`
/// inserted after the named node.
fn outline(nodes: &[Point2], order: &[usize], extra: &[(usize, Point2)]) -> Vec<Point2> {
    let mut polygon = Vec::new();
    for &n in order {
        polygon.push(nodes[n - 1]);
        polygon.extend(
            extra
                .iter()
                .filter(|(after, _)| *after == n)
                .map(|(_, p)| *p),
        );
    }
    polygon
}

/// Which edges of `outline` are seams joining the garment's front and back:
/// all but the `open` ones (a hem, a cuff, the neckline: an edge given by its
/// two end points, in either order).
fn sewn_except(outline: &[Point2], open: &[(Point2, Point2)]) -> Vec<bool> {
    let n = outline.len();
    (0..n)
        .map(|i| {
            let (a, b) = (outline[i], outline[(i + 1) % n]);
            !open
                .iter()
                .any(|&(p, q)| (p == a && q == b) || (p == b && q == a))
        })
        .collect()
}

/// Three columns of trunk nodes at `x = -w/2, 0, w/2`, one row per height in
/// `rows_y` (top first), numbered left to right, top to bottom. The middle
/// node of the top row is lowered by `neck_drop`.
fn trunk_grid(half_width: f64, rows_y: &[f64], neck_drop: f64) -> Vec<Point2> {
    let mut nodes = Vec::new();
    for (row, &y) in rows_y.iter().enumerate() {
        for x in [-half_width, 0.0, half_width] {
            let drop = if row == 0 && x == 0.0 { neck_drop } else { 0.0 };
            nodes.push(Point2::new(x, y - drop));
        }
    }
    nodes
}

/// Builds the layout of `style` at `sizes`.
pub fn layout(style: Style, sizes: &Sizes) -> Layout {
    match style {
        Style::Pullover => upper_body(sizes, 45f64.to_radians()),
        Style::Tshirt => upper_body(sizes, 30f64.to_radians()),
        Style::Trousers => trousers(sizes),
        Style::Towel => towel(sizes),
    }
}

/// Pullover and T-shirt: the paper's 20 nodes. Sleeves leave the trunk
/// between shoulder and armpit, `sleeve_angle` below the horizontal.
fn upper_body(sizes: &Sizes, sleeve_angle: f64) -> Layout {
    let (nodes, neck_corners) = upper_body_nodes(sizes, sleeve_angle);
    let order = [
        10, 11, 12, 9, 6, 18, 20, 19, 17, 3, 2, 1, 13, 15, 16, 14, 4, 7,
    ];
    let outline = outline(&nodes, &order, &neck_corners);
    // Open: the hem, the cuffs and the neckline; the sides, the sleeves
    // (above and under) and the shoulders are sewn.
    let node = |n: usize| nodes[n - 1];
    let open = [
        (node(10), node(11)),
        (node(11), node(12)),
        (node(15), node(16)),
        (node(19), node(20)),
        (neck_corners[0].1, node(2)),
        (node(2), neck_corners[1].1),
    ];
    Layout {
        sewn: sewn_except(&outline, &open),
        outline,
        left_quads: quads(&[
            [1, 4, 5, 2],
            [4, 7, 8, 5],
            [7, 10, 11, 8],
            [1, 13, 14, 4],
            [13, 15, 16, 14],
        ]),
        mirror: mirror_map(
            20,
            &[
                (1, 3),
                (4, 6),
                (7, 9),
                (10, 12),
                (13, 17),
                (14, 18),
                (15, 19),
                (16, 20),
            ],
        ),
        parts: UPPER_BODY_PARTS.to_vec(),
        nodes,
    }
}

/// The pullover's and T-shirt's named parts (1-based nodes).
const UPPER_BODY_PARTS: [(&str, u32); 14] = [
    ("left_shoulder", 1),
    ("neck", 2),
    ("right_shoulder", 3),
    ("left_armpit", 4),
    ("right_armpit", 6),
    ("left_hem_corner", 10),
    ("hem_middle", 11),
    ("right_hem_corner", 12),
    ("left_elbow", 13),
    ("right_elbow", 17),
    ("left_cuff", 15),
    ("left_cuff_under", 16),
    ("right_cuff", 19),
    ("right_cuff_under", 20),
];

/// The 20 nodes of a pullover or T-shirt (the trunk's 12, then the left
/// sleeve's 4 and their mirror images), and the neckline's corners as
/// outline points after the nodes they follow.
fn upper_body_nodes(sizes: &Sizes, sleeve_angle: f64) -> (Vec<Point2>, [(usize, Point2); 2]) {
    let width = sizes.get("trunk_width_m");
    let length = sizes.get("trunk_length_m");
    let sleeve = sizes.get("sleeve_length_m");
    let cuff = sizes.get("sleeve_width_m");
    let neck = sizes.get("neck_width_m");
    // Armhole depth, shoulder to armpit: a third of the trunk length, as in
    // standard pattern drafting (GarmentCode's mean body gives 0.33-0.36).
    let armhole = length / 3.0;
    // The merged front and back neckline dips by a quarter of its width.
    let neck_drop = 0.25 * neck;
    let waist_y = 0.5 * (length - armhole);
    let mut nodes = trunk_grid(
        0.5 * width,
        &[length, length - armhole, waist_y, 0.0],
        neck_drop,
    );
    // Left sleeve: top edge 1-13-15 along `down_out`, under edge 4-14-16;
    // the cuff 15-16 is `cuff` wide, perpendicular to the sleeve.
    let down_out = Vector2::new(-sleeve_angle.cos(), -sleeve_angle.sin());
    let across = Vector2::new(sleeve_angle.sin(), -sleeve_angle.cos());
    let (shoulder, armpit) = (nodes[0], nodes[3]);
    let cuff_top = shoulder + down_out * sleeve;
    let cuff_under = cuff_top + across * cuff;
    let elbow_top = shoulder + down_out * (0.5 * sleeve);
    let elbow_under = Point2::from(0.5 * (armpit.coords + cuff_under.coords));
    let left_sleeve = [elbow_top, elbow_under, cuff_top, cuff_under];
    let mirrored = |p: &Point2| Point2::new(-p.x, p.y);
    nodes.extend(left_sleeve); // 13, 14, 15, 16
    nodes.extend(left_sleeve.iter().map(mirrored)); // 17, 18, 19, 20
    let neck_corners = [
        (3, Point2::new(0.5 * neck, length)),
        (2, Point2::new(-0.5 * neck, length)),
    ];
    (nodes, neck_corners)
}

/// Trousers: waist 1-2-3, crotch level 4-5-6, knees 7-8 | 9-10, hems
/// 11-12 | 13-14 (outer, inner | inner, outer).
fn trousers(sizes: &Sizes) -> Layout {
    let waist = sizes.get("waist_width_m");
    let length = sizes.get("length_m");
    let inseam = sizes.get("inseam_m");
    let hem = sizes.get("leg_width_m");
    let half = 0.5 * waist;
    let mut nodes = trunk_grid(half, &[length, inseam], 0.0);
    // The left leg's centre line stays at x = -waist/4; it narrows from half
    // the waist at the crotch to `hem` at the hem.
    let centre = -0.25 * waist;
    let knee_width = 0.5 * (half + hem);
    let left_leg = [
        Point2::new(centre - 0.5 * knee_width, 0.5 * inseam),
        Point2::new(centre + 0.5 * knee_width, 0.5 * inseam),
    ];
    let left_hem = [
        Point2::new(centre - 0.5 * hem, 0.0),
        Point2::new(centre + 0.5 * hem, 0.0),
    ];
    let mirrored = |p: Point2| Point2::new(-p.x, p.y);
    nodes.extend(left_leg); // 7, 8
    nodes.extend([mirrored(left_leg[1]), mirrored(left_leg[0])]); // 9, 10
    nodes.extend(left_hem); // 11, 12
    nodes.extend([mirrored(left_hem[1]), mirrored(left_hem[0])]); // 13, 14
    let order = [11, 12, 8, 5, 9, 13, 14, 10, 6, 3, 2, 1, 4, 7];
    let outline = outline(&nodes, &order, &[]);
    // Open: the waist and the leg hems; the outer and inner seams are sewn.
    let node = |n: usize| nodes[n - 1];
    let open = [
        (node(1), node(2)),
        (node(2), node(3)),
        (node(11), node(12)),
        (node(13), node(14)),
    ];
    Layout {
        sewn: sewn_except(&outline, &open),
        outline,
        left_quads: quads(&[[1, 4, 5, 2], [4, 7, 8, 5], [7, 11, 12, 8]]),
        mirror: mirror_map(14, &[(1, 3), (4, 6), (7, 10), (8, 9), (11, 14), (12, 13)]),
        parts: vec![
            ("waist_left", 1),
            ("waist_middle", 2),
            ("waist_right", 3),
            ("crotch", 5),
            ("left_hem_outer", 11),
            ("left_hem_inner", 12),
            ("right_hem_inner", 13),
            ("right_hem_outer", 14),
        ],
        nodes,
    }
}

/// Towel: three columns, four rows.
fn towel(sizes: &Sizes) -> Layout {
    let width = sizes.get("width_m");
    let length = sizes.get("length_m");
    let rows: Vec<f64> = (0..4).map(|r| length * (1.0 - r as f64 / 3.0)).collect();
    let nodes = trunk_grid(0.5 * width, &rows, 0.0);
    let order = [10, 11, 12, 9, 6, 3, 2, 1, 4, 7];
    let outline = outline(&nodes, &order, &[]);
    Layout {
        // A towel is one layer: nothing is sewn.
        sewn: vec![false; outline.len()],
        outline,
        left_quads: quads(&[[1, 4, 5, 2], [4, 7, 8, 5], [7, 10, 11, 8]]),
        mirror: mirror_map(12, &[(1, 3), (4, 6), (7, 9), (10, 12)]),
        parts: vec![
            ("top_left_corner", 1),
            ("top_right_corner", 3),
            ("bottom_left_corner", 10),
            ("bottom_right_corner", 12),
        ],
        nodes,
    }
}
