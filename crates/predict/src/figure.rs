//! The figure of a prediction set: every state in the front view (the grip
//! frame's X right, Z down), one panel per hold, beside the rest layout,
//! like the paper's Fig. 3c. A hold's further shapes are drawn over its
//! first, in outline, and the title gives each shape's share. Plain SVG,
//! no dependencies.

use std::fmt::Write;

use drape_garment::GarmentModel;
use drape_geom::Point2;

use crate::PredictionSet;

/// Pixels per metre in the figure.
const SCALE: f64 = 120.0;

/// An SVG of the rest layout followed by every hold of `set`, each panel
/// drawing all of the hold's shapes, its first filled.
pub fn prediction_svg(model: &GarmentModel, set: &PredictionSet) -> String {
    // Each panel: a title and the 2D points of its shapes, in figure units
    // (y down).
    let mut panels: Vec<(String, Vec<Vec<Point2>>)> = vec![(
        "rest layout".into(),
        vec![model.nodes.iter().map(|p| Point2::new(p.x, -p.y)).collect()],
    )];
    let mut holds = Vec::new();
    for state in &set.states {
        if !holds.contains(&state.held) {
            holds.push(state.held);
        }
    }
    for held in holds {
        let shapes: Vec<&crate::PredictedState> =
            set.states.iter().filter(|s| s.held == held).collect();
        let mut title = format!("state {held}");
        if shapes.len() > 1 {
            let shares: Vec<String> = (shapes.iter())
                .map(|s| format!("{:.0}", s.share * 100.0))
                .collect();
            let _ = write!(title, " ({} %)", shares.join("/"));
        }
        let drawn = (shapes.iter())
            .map(|s| s.nodes.iter().map(|p| Point2::new(p.x, p.z)).collect())
            .collect();
        panels.push((title, drawn));
    }
    let cell = panels.iter().fold((0.0f64, 0.0f64), |(w, h), (_, shapes)| {
        let (lo, hi) = span(shapes.concat().as_slice());
        (w.max(hi.x - lo.x), h.max(hi.y - lo.y))
    });
    let (cell_w, cell_h) = (cell.0 * SCALE + 30.0, cell.1 * SCALE + 40.0);
    let columns = 7usize;
    let rows = panels.len().div_ceil(columns);
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{:.0}" height="{:.0}" font-family="sans-serif" font-size="12">"#,
        cell_w * columns as f64,
        cell_h * rows as f64
    );
    let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
    for (k, (title, shapes)) in panels.iter().enumerate() {
        let (lo, hi) = span(shapes.concat().as_slice());
        let ox =
            (k % columns) as f64 * cell_w + 15.0 + 0.5 * (cell_w - 30.0 - (hi.x - lo.x) * SCALE);
        let oy = (k / columns) as f64 * cell_h + 25.0;
        let at = |p: Point2| ((p.x - lo.x) * SCALE + ox, (p.y - lo.y) * SCALE + oy);
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" font-weight="bold">{}</text>"#,
            (k % columns) as f64 * cell_w + 8.0,
            oy - 10.0,
            title
        );
        // The further shapes in outline under the first.
        for pts in shapes.iter().skip(1) {
            draw_triangles(&mut svg, model, pts, at, OUTLINE_STYLE);
        }
        draw_shape(&mut svg, model, &shapes[0], at);
    }
    svg.push_str("</svg>\n");
    svg
}

/// The smallest box holding `pts`: its low and high corners.
fn span(pts: &[Point2]) -> (Point2, Point2) {
    let (mut lo, mut hi) = (
        Point2::new(f64::MAX, f64::MAX),
        Point2::new(f64::MIN, f64::MIN),
    );
    for p in pts {
        lo = Point2::new(lo.x.min(p.x), lo.y.min(p.y));
        hi = Point2::new(hi.x.max(p.x), hi.y.max(p.y));
    }
    (lo, hi)
}

/// A further shape of a hold: its triangles' edges only, dashed.
const OUTLINE_STYLE: &str =
    r##"fill="none" stroke="#d07020" stroke-width="0.6" stroke-dasharray="3 2""##;

/// The first shape of a hold: its triangles filled.
const SHAPE_STYLE: &str =
    r##"fill="#5a7fb0" fill-opacity="0.25" stroke="#2a4f80" stroke-width="0.8""##;

/// The model's triangles over `pts`, placed by `at`, as polygons of `style`.
fn draw_triangles(
    svg: &mut String,
    model: &GarmentModel,
    pts: &[Point2],
    at: impl Fn(Point2) -> (f64, f64),
    style: &str,
) {
    for corners in triangle_corners(model, pts, &at) {
        let _ = writeln!(svg, r#"<polygon points="{corners}" {style}/>"#);
    }
}

/// Each of the model's triangles as an SVG `points` list, its corners
/// `pts` placed by `at`.
fn triangle_corners(
    model: &GarmentModel,
    pts: &[Point2],
    at: impl Fn(Point2) -> (f64, f64),
) -> Vec<String> {
    (model.triangles.iter())
        .map(|corners| {
            let placed: Vec<String> = (corners.iter())
                .map(|&i| {
                    let (x, y) = at(pts[i]);
                    format!("{x:.1},{y:.1}")
                })
                .collect();
            placed.join(" ")
        })
        .collect()
}

/// One shape's triangles and numbered nodes, its points placed by `at`.
fn draw_shape(
    svg: &mut String,
    model: &GarmentModel,
    pts: &[Point2],
    at: impl Fn(Point2) -> (f64, f64),
) {
    draw_triangles(svg, model, pts, &at, SHAPE_STYLE);
    for (i, &p) in pts.iter().enumerate() {
        let (x, y) = at(p);
        let _ = writeln!(
            svg,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="2" fill="#c03030"/>"##
        );
        let _ = writeln!(
            svg,
            r##"<text x="{:.1}" y="{:.1}" font-size="8" fill="#603030">{}</text>"##,
            x + 2.5,
            y - 2.5,
            i + 1
        );
    }
}
