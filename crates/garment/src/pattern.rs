//! Sewing patterns: flat panels and the stitches that join them, in
//! GarmentCode's terms (Korosteleva and Sorkine-Hornung, 2023), and the
//! sizes a garment sewn from one measures laid flat.
//!
//! A panel is a closed loop of edges in its own 2D frame (metres), each edge
//! straight, a quadratic or cubic Bézier, or a circular arc, and a placement
//! that puts the flat panel around the body (front panels toward +z). A
//! stitch joins two edges. Where the two lengths differ, the longer edge is
//! gathered onto the shorter: that difference is the seam's *ease*.
//!
//! drape's cell sews a garment from its model's outline
//! ([`crate::GarmentModel::sewn`]); what it takes from a pattern is the
//! garment's sizes ([`Pattern::sizes`]), so that a real pattern's garment is
//! modelled and hung at its own measurements.

use drape_geom::{Point2, Point3, Pose, Real, Vector2};

use crate::{GarmentError, Sizes, Style};

/// The longest ratio of a stitch's two edge lengths taken as ease; beyond
/// it the edges are not meant for each other. GarmentCode's own patterns
/// gather up to 1.10 (trousers, jumpsuit) and 1.30 (a dress's darts).
pub const MAX_EASE_RATIO: Real = 1.5;

/// The shape of an edge between its two end points `a` and `b`.
///
/// Bézier control points are relative, as GarmentCode stores them: `(u, v)`
/// is the point `a + u (b − a) + v ⊥(b − a)`, with `⊥(x, y) = (−y, x)`.
#[derive(Clone, Debug, PartialEq)]
pub enum Curve {
    /// A straight segment.
    Straight,
    /// A quadratic Bézier with one relative control point.
    Quadratic(Vector2),
    /// A cubic Bézier with two relative control points.
    Cubic(Vector2, Vector2),
    /// A circular arc, as an SVG path's arc command gives it: the radius
    /// (at least half the chord), whether it is the larger of the two arcs,
    /// and whether it turns counter-clockwise (GarmentCode's `right` flag).
    Arc {
        /// Radius, metres.
        radius: Real,
        /// The larger of the two arcs through the end points.
        large: bool,
        /// Counter-clockwise from `a` to `b`.
        counter_clockwise: bool,
    },
}

/// One edge of a panel's loop.
#[derive(Clone, Debug, PartialEq)]
pub struct PatternEdge {
    /// The panel vertices it runs from and to.
    pub ends: [usize; 2],
    /// Its shape.
    pub curve: Curve,
}

/// A flat piece of cloth.
#[derive(Clone, Debug, PartialEq)]
pub struct PatternPanel {
    /// Its name in the pattern (`right_ftorso`).
    pub name: String,
    /// Its corners, metres, in the panel's own frame.
    pub vertices: Vec<Point2>,
    /// Its boundary, a closed loop: each edge starts where the one before
    /// it ends.
    pub edges: Vec<PatternEdge>,
    /// Where the flat panel (its `z = 0` plane) sits around the body, metres.
    pub placement: Pose,
}

/// One side of a stitch: a panel's edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EdgeRef {
    /// Index into [`Pattern::panels`].
    pub panel: usize,
    /// Index into that panel's edges.
    pub edge: usize,
}

/// A validated sewing pattern.
#[derive(Clone, Debug, PartialEq)]
pub struct Pattern {
    /// The panels.
    pub panels: Vec<PatternPanel>,
    /// The stitches, each joining two edges.
    pub stitches: Vec<[EdgeRef; 2]>,
}

/// Why a pattern is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PatternError {
    /// The pattern has no panel at all.
    #[error("the pattern has no panels")]
    NoPanels,
    /// A panel's edges do not form one closed loop.
    #[error("panel {panel}: edge {edge} does not start where the edge before it ends")]
    OpenLoop {
        /// The panel.
        panel: String,
        /// The edge.
        edge: usize,
    },
    /// An edge names a vertex the panel does not have.
    #[error("panel {panel}: edge {edge} names vertex {vertex}, of {count}")]
    NoVertex {
        /// The panel.
        panel: String,
        /// The edge.
        edge: usize,
        /// The vertex named.
        vertex: usize,
        /// The panel's vertex count.
        count: usize,
    },
    /// An arc whose radius is not a positive length.
    #[error("panel {panel}: edge {edge} is an arc of radius {radius} m")]
    BadArc {
        /// The panel.
        panel: String,
        /// The edge.
        edge: usize,
        /// The radius given.
        radius: Real,
    },
    /// A stitch names a panel the pattern does not have.
    #[error("stitch {stitch} joins panel {name:?}, which the pattern does not have")]
    MissingPanel {
        /// The stitch's index.
        stitch: usize,
        /// The panel name.
        name: String,
    },
    /// A stitch names an edge its panel does not have.
    #[error("stitch {stitch} joins edge {edge} of panel {panel}, which has {count} edges")]
    MissingEdge {
        /// The stitch's index.
        stitch: usize,
        /// The panel.
        panel: String,
        /// The edge named.
        edge: usize,
        /// The panel's edge count.
        count: usize,
    },
    /// An edge is sewn twice, or to itself.
    #[error("stitch {stitch}: edge {edge} of panel {panel} is already sewn")]
    SewnTwice {
        /// The stitch's index.
        stitch: usize,
        /// The panel.
        panel: String,
        /// The edge.
        edge: usize,
    },
    /// A stitch's two edges are too different in length to be gathered.
    #[error(
        "stitch {stitch}: {a} is {a_m:.3} m long and {b} {b_m:.3} m; a seam gathers at most {MAX_EASE_RATIO}x"
    )]
    Mismatch {
        /// The stitch's index.
        stitch: usize,
        /// The first edge, as `panel edge N`.
        a: String,
        /// Its length.
        a_m: Real,
        /// The second edge.
        b: String,
        /// Its length.
        b_m: Real,
    },
    /// The pattern lacks a panel the style's sizes are measured on.
    #[error("a {style} pattern needs {role} (panels named *{key}*); this one has: {names}")]
    MissingRole {
        /// The style.
        style: Style,
        /// What the panel is.
        role: &'static str,
        /// What GarmentCode's names for it contain.
        key: &'static str,
        /// The pattern's panel names.
        names: String,
    },
    /// The style is not one sewn from a pattern.
    #[error("sizes from a pattern are measured for pullover, tshirt and trousers, not {0}")]
    Style(Style),
    /// The sizes measured are not a garment's.
    #[error("the pattern's measured sizes: {0}")]
    Sizes(#[from] GarmentError),
}

/// Samples of an edge's polyline when measuring lengths and extents.
const SAMPLES: usize = 64;

impl PatternEdge {
    /// The point at parameter `t ∈ [0, 1]` of this edge of `panel`: a
    /// Bézier's parameter, or the arc's angle fraction.
    pub fn point(&self, vertices: &[Point2], t: Real) -> Point2 {
        let (a, b) = (vertices[self.ends[0]], vertices[self.ends[1]]);
        let chord = b - a;
        let control = |c: &Vector2| a + chord * c.x + Vector2::new(-chord.y, chord.x) * c.y;
        let s = 1.0 - t;
        match &self.curve {
            Curve::Straight => a + chord * t,
            Curve::Quadratic(c) => {
                let p = control(c);
                Point2::from(a.coords * (s * s) + p.coords * (2.0 * s * t) + b.coords * (t * t))
            }
            Curve::Cubic(c1, c2) => {
                let (p, q) = (control(c1), control(c2));
                Point2::from(
                    a.coords * (s * s * s)
                        + p.coords * (3.0 * s * s * t)
                        + q.coords * (3.0 * s * t * t)
                        + b.coords * (t * t * t),
                )
            }
            &Curve::Arc {
                radius,
                large,
                counter_clockwise,
            } => {
                let (centre, radius, start, sweep) = arc(a, b, radius, large, counter_clockwise);
                let angle = start + sweep * t;
                centre + Vector2::new(angle.cos(), angle.sin()) * radius
            }
        }
    }

    /// `samples + 1` points from its start to its end, evenly in parameter.
    pub fn polyline(&self, vertices: &[Point2], samples: usize) -> Vec<Point2> {
        (0..=samples)
            .map(|i| self.point(vertices, i as Real / samples as Real))
            .collect()
    }

    /// Its length, metres (exact for straight edges and arcs, a fine
    /// polyline's for Béziers).
    pub fn length(&self, vertices: &[Point2]) -> Real {
        self.polyline(vertices, 4 * SAMPLES)
            .windows(2)
            .map(|w| (w[1] - w[0]).norm())
            .sum()
    }
}

/// An SVG arc's centre, radius, start angle and signed sweep (radians) from
/// its end points (the SVG specification's endpoint-to-centre conversion,
/// for a circle). A radius too short for the chord grows to half of it.
fn arc(a: Point2, b: Point2, radius: Real, large: bool, ccw: bool) -> (Point2, Real, Real, Real) {
    let half = (a - b) * 0.5;
    let d2 = half.norm_squared();
    let radius = radius.max(d2.sqrt());
    let mut offset = ((radius * radius - d2) / d2).max(0.0).sqrt();
    if large == ccw {
        offset = -offset;
    }
    let centre = Point2::from((a.coords + b.coords) * 0.5) + Vector2::new(half.y, -half.x) * offset;
    let angle = |p: Point2| (p.y - centre.y).atan2(p.x - centre.x);
    let start = angle(a);
    let mut sweep = angle(b) - start;
    if ccw && sweep < 0.0 {
        sweep += std::f64::consts::TAU;
    } else if !ccw && sweep > 0.0 {
        sweep -= std::f64::consts::TAU;
    }
    (centre, radius, start, sweep)
}

impl PatternPanel {
    /// Edge `e`'s polyline, placed around the body.
    pub fn placed_edge(&self, e: usize, samples: usize) -> Vec<Point3> {
        self.edges[e]
            .polyline(&self.vertices, samples)
            .into_iter()
            .map(|p| self.placement * Point3::new(p.x, p.y, 0.0))
            .collect()
    }

    /// Every boundary point, placed (`SAMPLES` per edge).
    fn placed_boundary(&self) -> Vec<Point3> {
        (0..self.edges.len())
            .flat_map(|e| self.placed_edge(e, SAMPLES))
            .collect()
    }

    /// The panel's extent in its own frame: width (x) and height (y).
    fn flat_extent(&self) -> Vector2 {
        let points: Vec<Point2> = (0..self.edges.len())
            .flat_map(|e| self.edges[e].polyline(&self.vertices, SAMPLES))
            .collect();
        let width = |(lo, hi): (Real, Real)| hi - lo;
        Vector2::new(
            width(span(points.iter().map(|p| p.x))),
            width(span(points.iter().map(|p| p.y))),
        )
    }

    fn check(&self) -> Result<(), PatternError> {
        let name = || self.name.clone();
        for (e, edge) in self.edges.iter().enumerate() {
            for vertex in edge.ends {
                if vertex >= self.vertices.len() {
                    return Err(PatternError::NoVertex {
                        panel: name(),
                        edge: e,
                        vertex,
                        count: self.vertices.len(),
                    });
                }
            }
            let before = &self.edges[(e + self.edges.len() - 1) % self.edges.len()];
            if before.ends[1] != edge.ends[0] {
                return Err(PatternError::OpenLoop {
                    panel: name(),
                    edge: e,
                });
            }
            if let Curve::Arc { radius, .. } = edge.curve
                && !(radius.is_finite() && radius > 0.0)
            {
                return Err(PatternError::BadArc {
                    panel: name(),
                    edge: e,
                    radius,
                });
            }
        }
        match self.edges.len() {
            0..3 => Err(PatternError::OpenLoop {
                panel: name(),
                edge: 0,
            }),
            _ => Ok(()),
        }
    }
}

impl Pattern {
    /// Validates `panels` and the stitches between them, each side given by
    /// panel name and edge index: every panel a closed loop, every stitch
    /// between two edges that exist, each sewn once, whose lengths differ by
    /// at most [`MAX_EASE_RATIO`].
    pub fn new(
        panels: Vec<PatternPanel>,
        stitches: &[[(String, usize); 2]],
    ) -> Result<Pattern, PatternError> {
        if panels.is_empty() {
            return Err(PatternError::NoPanels);
        }
        for panel in &panels {
            panel.check()?;
        }
        let mut sewn = std::collections::HashSet::new();
        let mut resolved = Vec::with_capacity(stitches.len());
        for (s, sides) in stitches.iter().enumerate() {
            let mut refs = [EdgeRef { panel: 0, edge: 0 }; 2];
            for (side, (name, edge)) in refs.iter_mut().zip(sides) {
                let panel = panels.iter().position(|p| &p.name == name).ok_or_else(|| {
                    PatternError::MissingPanel {
                        stitch: s,
                        name: name.clone(),
                    }
                })?;
                let count = panels[panel].edges.len();
                if *edge >= count {
                    return Err(PatternError::MissingEdge {
                        stitch: s,
                        panel: name.clone(),
                        edge: *edge,
                        count,
                    });
                }
                if !sewn.insert((panel, *edge)) {
                    return Err(PatternError::SewnTwice {
                        stitch: s,
                        panel: name.clone(),
                        edge: *edge,
                    });
                }
                *side = EdgeRef { panel, edge: *edge };
            }
            resolved.push(refs);
        }
        let pattern = Pattern {
            panels,
            stitches: resolved,
        };
        for (s, [a, b]) in pattern.stitches.iter().enumerate() {
            let (a_m, b_m) = (pattern.edge_length(*a), pattern.edge_length(*b));
            if a_m.max(b_m) > MAX_EASE_RATIO * a_m.min(b_m) {
                let label =
                    |r: EdgeRef| format!("{} edge {}", pattern.panels[r.panel].name, r.edge);
                return Err(PatternError::Mismatch {
                    stitch: s,
                    a: label(*a),
                    a_m,
                    b: label(*b),
                    b_m,
                });
            }
        }
        Ok(pattern)
    }

    /// An edge's length, metres.
    pub fn edge_length(&self, edge: EdgeRef) -> Real {
        let panel = &self.panels[edge.panel];
        panel.edges[edge.edge].length(&panel.vertices)
    }

    /// Stitch `s`'s ease: how much longer its longer edge is than its
    /// shorter, as a fraction (0 for a plain seam).
    pub fn ease(&self, s: usize) -> Real {
        let [a, b] = self.stitches[s];
        let (a_m, b_m) = (self.edge_length(a), self.edge_length(b));
        a_m.max(b_m) / a_m.min(b_m) - 1.0
    }

    /// Whether an edge is sewn to another.
    pub fn is_sewn(&self, edge: EdgeRef) -> bool {
        self.stitches.iter().flatten().any(|&e| e == edge)
    }

    /// The panels whose names contain `key` (GarmentCode names the two
    /// halves of a part `left_…` and `right_…`, or `…_l` and `…_r`); an
    /// error naming the role if there is none.
    fn role(
        &self,
        style: Style,
        role: &'static str,
        key: &'static str,
    ) -> Result<Vec<usize>, PatternError> {
        let found: Vec<usize> = (0..self.panels.len())
            .filter(|&p| self.panels[p].name.contains(key))
            .collect();
        match found.is_empty() {
            false => Ok(found),
            true => Err(PatternError::MissingRole {
                style,
                role,
                key,
                names: self
                    .panels
                    .iter()
                    .map(|p| p.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            }),
        }
    }

    /// The open (unsewn) edges of `panels`.
    fn open_edges(&self, panels: &[usize]) -> Vec<EdgeRef> {
        panels
            .iter()
            .flat_map(|&panel| {
                (0..self.panels[panel].edges.len()).map(move |edge| EdgeRef { panel, edge })
            })
            .filter(|&e| !self.is_sewn(e))
            .collect()
    }

    fn placed_points(&self, edges: &[EdgeRef]) -> Vec<Point3> {
        edges
            .iter()
            .flat_map(|e| self.panels[e.panel].placed_edge(e.edge, SAMPLES))
            .collect()
    }

    /// The sizes of `style` that a garment sewn from this pattern measures
    /// laid flat, as the style's sizes are defined
    /// ([`crate::SizeDef::doc`]), read off the placed panels' front view
    /// (x across, y up):
    ///
    /// - pullover, T-shirt (front torso halves `*ftorso`, sleeves
    ///   `*sleeve_f` and `*sleeve_b`): trunk width, the front torso's width;
    ///   trunk length, its height from the hem to the top of the shoulder
    ///   seams; sleeve length, a front sleeve panel's length; sleeve width,
    ///   half a cuff's girth (its front and back open edges); neck width, the
    ///   width of the front's open edges above the hem.
    /// - trousers (front legs `pant_f_*`, back legs `pant_b_*`, optional
    ///   waistband `wb_*`): waist width, half the waistband's girth (or the
    ///   front legs' width); length, a front leg's height plus the
    ///   waistband's; inseam, from the hem up to the crotch (the front leg's
    ///   point nearest the middle line); leg width, half a hem's girth.
    ///
    /// Each two-sided size is the mean of its left and right. A garment the
    /// style's model cannot take (legs laid flat wider than half the waist,
    /// as wide trousers' are) is refused with the size at fault.
    pub fn sizes(&self, style: Style) -> Result<Sizes, PatternError> {
        Ok(Sizes::new(style, &self.measurements(style)?)?)
    }

    /// The measurements [`Pattern::sizes`] takes, by size name, before they
    /// are checked as a garment's sizes.
    pub fn measurements(&self, style: Style) -> Result<Vec<(String, Real)>, PatternError> {
        match style {
            Style::Pullover | Style::Tshirt => self.upper_body_sizes(style),
            Style::Trousers => self.trouser_sizes(style),
            Style::Towel => Err(PatternError::Style(style)),
        }
    }

    fn upper_body_sizes(&self, style: Style) -> Result<Vec<(String, Real)>, PatternError> {
        let torso = self.role(style, "the front torso", "ftorso")?;
        let front_sleeves = self.role(style, "front sleeve panels", "sleeve_f")?;
        let back_sleeves = self.role(style, "back sleeve panels", "sleeve_b")?;
        let outline: Vec<Point3> = torso
            .iter()
            .flat_map(|&p| self.panels[p].placed_boundary())
            .collect();
        let (hem_y, top_y) = span(outline.iter().map(|p| p.y));
        let (left_x, right_x) = span(outline.iter().map(|p| p.x));
        // The neckline: the front's open edges that do not run along the hem.
        let neckline: Vec<EdgeRef> = self
            .open_edges(&torso)
            .into_iter()
            .filter(|&e| {
                let points = self.placed_points(&[e]);
                span(points.iter().map(|p| p.y)).1 > hem_y + 0.25 * (top_y - hem_y)
            })
            .collect();
        let neck = span(self.placed_points(&neckline).iter().map(|p| p.x));
        let sleeve_length = mean(
            front_sleeves
                .iter()
                .map(|&p| self.panels[p].flat_extent().x),
        );
        let cuff_girth: Real = self
            .open_edges(&front_sleeves)
            .into_iter()
            .chain(self.open_edges(&back_sleeves))
            .map(|e| self.edge_length(e))
            .sum();
        Ok(vec![
            ("trunk_width_m".into(), right_x - left_x),
            ("trunk_length_m".into(), top_y - hem_y),
            ("sleeve_length_m".into(), sleeve_length),
            (
                "sleeve_width_m".into(),
                0.5 * cuff_girth / front_sleeves.len() as Real,
            ),
            ("neck_width_m".into(), neck.1 - neck.0),
        ])
    }

    fn trouser_sizes(&self, style: Style) -> Result<Vec<(String, Real)>, PatternError> {
        let front = self.role(style, "front legs", "pant_f")?;
        let back = self.role(style, "back legs", "pant_b")?;
        // The waist laid flat is half its girth: the waistband's panels end
        // to end, or the front legs' width where there is no waistband.
        let bands: Vec<usize> = (0..self.panels.len())
            .filter(|&p| self.panels[p].name.starts_with("wb_"))
            .collect();
        let band_height = bands
            .iter()
            .map(|&b| self.panels[b].flat_extent().y)
            .fold(0.0, Real::max);
        let legs: Vec<Point3> = front
            .iter()
            .flat_map(|&p| self.panels[p].placed_boundary())
            .collect();
        let waist_width = match bands.is_empty() {
            false => {
                0.5 * bands
                    .iter()
                    .map(|&b| self.panels[b].flat_extent().x)
                    .sum::<Real>()
            }
            true => {
                let (left, right) = span(legs.iter().map(|p| p.x));
                right - left
            }
        };
        let length = mean(front.iter().map(|&p| self.panels[p].flat_extent().y)) + band_height;
        let inseam = mean(front.iter().map(|&p| {
            let boundary = self.panels[p].placed_boundary();
            let hem = span(boundary.iter().map(|q| q.y)).0;
            let crotch = boundary
                .iter()
                .min_by(|a, b| a.x.abs().total_cmp(&b.x.abs()))
                .expect("a checked panel has edges");
            crotch.y - hem
        }));
        // A leg's hem: its open edge lowest in the panel.
        let hem_length = |panels: &[usize]| -> Real {
            panels
                .iter()
                .filter_map(|&p| {
                    self.open_edges(&[p])
                        .into_iter()
                        .map(|e| (e, span(self.placed_points(&[e]).iter().map(|q| q.y)).1))
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                        .map(|(e, _)| self.edge_length(e))
                })
                .sum()
        };
        let girth = hem_length(&front) + hem_length(&back);
        Ok(vec![
            ("waist_width_m".into(), waist_width),
            ("length_m".into(), length),
            ("inseam_m".into(), inseam),
            ("leg_width_m".into(), 0.5 * girth / front.len() as Real),
        ])
    }
}

/// The least and greatest of `values`.
fn span(values: impl Iterator<Item = Real>) -> (Real, Real) {
    values.fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

fn mean(values: impl Iterator<Item = Real>) -> Real {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    sum / n as Real
}
