//! GarmentCode's sewing-pattern specification (`*_specification.json`,
//! github.com/maria-korosteleva/GarmentCode), read into a validated
//! [`Pattern`].
//!
//! ```text
//! {"properties": {"units_in_meter": 100, "curvature_coords": "relative", …},
//!  "pattern": {
//!    "panels": {"right_ftorso": {"translation": [x, y, z], "rotation": [rx, ry, rz],
//!                                "vertices": [[x, y], …],
//!                                "edges": [{"endpoints": [i, j], "curvature": …}, …]}, …},
//!    "stitches": [[{"panel": "…", "edge": k}, {"panel": "…", "edge": k}], …],
//!    "panel_order": ["…", …]}}
//! ```
//!
//! Lengths are in the file's units (`units_in_meter` of them to the metre),
//! rotations in degrees, applied x, then y, then z (`R = Rz · Ry · Rx`). A
//! curvature is `{"type": "quadratic", "params": [[u, v]]}`, `{"type":
//! "cubic", "params": [[u1, v1], [u2, v2]]}` (relative control points, see
//! [`Curve`]) or `{"type": "circle", "params": [radius, large_arc, right]}`
//! (an SVG arc; `right` turns it counter-clockwise in the panel's y-up
//! frame, which GarmentCode's own sampling confirms).

use std::path::Path;

use drape_garment::pattern::{Curve, PatternEdge, PatternPanel};
use drape_garment::{Pattern, PatternError};
use drape_geom::{Point2, Pose, Real, Rotation, Vector2, Vector3};
use nalgebra::Translation3;
use serde_json::Value;

use crate::file_error::{FileError, read_json};

/// Reads and validates a GarmentCode pattern specification.
pub fn read_pattern(path: impl AsRef<Path>) -> Result<Pattern, FileError> {
    let path = path.as_ref();
    pattern_from_value(path, &read_json(path)?)
}

/// Validates a pattern specification's JSON; `path`, the file, is for
/// messages.
pub fn pattern_from_value(path: impl AsRef<Path>, value: &Value) -> Result<Pattern, FileError> {
    let path = path.as_ref();
    let field = |name: &str, reason: &str| FileError::field(path, name, reason);
    let properties = value
        .get("properties")
        .ok_or_else(|| field("properties", "missing"))?;
    let units = properties
        .get("units_in_meter")
        .and_then(Value::as_f64)
        .filter(|u| u.is_finite() && *u > 0.0)
        .ok_or_else(|| field("properties.units_in_meter", "must be a positive number"))?;
    match properties.get("curvature_coords").and_then(Value::as_str) {
        None | Some("relative") => {}
        Some(other) => {
            return Err(field(
                "properties.curvature_coords",
                &format!("{other:?}: only relative control points are read"),
            ));
        }
    }
    let pattern = value
        .get("pattern")
        .ok_or_else(|| field("pattern", "missing"))?;
    let panels = pattern
        .get("panels")
        .and_then(Value::as_object)
        .ok_or_else(|| field("pattern.panels", "must be an object of panels by name"))?;
    // The file's own order when it gives one, so that panel indices are the
    // pattern's; every name in it must be a panel.
    let order: Vec<String> = match pattern.get("panel_order") {
        None => panels.keys().cloned().collect(),
        Some(Value::Array(names)) => names
            .iter()
            .map(|n| n.as_str().map(str::to_string))
            .collect::<Option<_>>()
            .ok_or_else(|| field("pattern.panel_order", "must be a list of panel names"))?,
        Some(_) => {
            return Err(field(
                "pattern.panel_order",
                "must be a list of panel names",
            ));
        }
    };
    let mut read = Vec::with_capacity(order.len());
    for name in &order {
        let panel = panels.get(name).ok_or_else(|| {
            field(
                "pattern.panel_order",
                &format!("names panel {name:?}, which pattern.panels does not have"),
            )
        })?;
        read.push(read_panel(path, name, panel, 1.0 / units)?);
    }
    if let Some(unordered) = panels.keys().find(|k| !order.contains(k)) {
        return Err(field(
            "pattern.panel_order",
            &format!("does not list panel {unordered:?}"),
        ));
    }
    let stitches = read_stitches(path, pattern.get("stitches"))?;
    Pattern::new(read, &stitches).map_err(|source: PatternError| FileError::Pattern {
        path: path.display().to_string(),
        source,
    })
}

fn read_panel(
    path: &Path,
    name: &str,
    panel: &Value,
    metres: Real,
) -> Result<PatternPanel, FileError> {
    let at = |key: &str| format!("pattern.panels.{name}.{key}");
    let numbers = |key: &str, len: Option<usize>| -> Result<Vec<Real>, FileError> {
        let list: Option<Vec<Real>> = panel
            .get(key)
            .and_then(Value::as_array)
            .and_then(|a| a.iter().map(Value::as_f64).collect());
        list.filter(|l| len.is_none_or(|n| l.len() == n) && l.iter().all(|v| v.is_finite()))
            .ok_or_else(|| FileError::field(path, &at(key), "must be a list of 3 numbers"))
    };
    let t = numbers("translation", Some(3))?;
    let r = numbers("rotation", Some(3))?;
    let rotation = Rotation::from_axis_angle(&Vector3::z_axis(), r[2].to_radians())
        * Rotation::from_axis_angle(&Vector3::y_axis(), r[1].to_radians())
        * Rotation::from_axis_angle(&Vector3::x_axis(), r[0].to_radians());
    let placement = Pose::from_parts(
        Translation3::new(t[0] * metres, t[1] * metres, t[2] * metres),
        rotation,
    );
    let vertices: Vec<Point2> = panel
        .get("vertices")
        .and_then(Value::as_array)
        .and_then(|vs| {
            vs.iter()
                .map(|v| pair(v).map(|p| Point2::from(p * metres)))
                .collect()
        })
        .ok_or_else(|| {
            FileError::field(path, &at("vertices"), "must be a list of [x, y] numbers")
        })?;
    let edges = panel
        .get("edges")
        .and_then(Value::as_array)
        .ok_or_else(|| FileError::field(path, &at("edges"), "must be a list of edges"))?
        .iter()
        .enumerate()
        .map(|(k, edge)| read_edge(path, &at(&format!("edges[{k}]")), edge, metres))
        .collect::<Result<_, _>>()?;
    Ok(PatternPanel {
        name: name.to_string(),
        vertices,
        edges,
        placement,
    })
}

fn read_edge(path: &Path, at: &str, edge: &Value, metres: Real) -> Result<PatternEdge, FileError> {
    let ends: Option<Vec<usize>> = edge
        .get("endpoints")
        .and_then(Value::as_array)
        .and_then(|e| e.iter().map(|i| i.as_u64().map(|i| i as usize)).collect());
    let ends = match ends.as_deref() {
        Some(&[a, b]) => [a, b],
        _ => {
            return Err(FileError::field(
                path,
                &format!("{at}.endpoints"),
                "must be two vertex indices",
            ));
        }
    };
    let curve = match edge.get("curvature") {
        None | Some(Value::Null) => Curve::Straight,
        Some(c) => read_curve(c, metres).ok_or_else(|| {
            FileError::field(
                path,
                &format!("{at}.curvature"),
                "must be {\"type\": quadratic, cubic or circle, \"params\": …}",
            )
        })?,
    };
    Ok(PatternEdge { ends, curve })
}

fn read_curve(curve: &Value, metres: Real) -> Option<Curve> {
    let params = curve.get("params")?.as_array()?;
    match (curve.get("type")?.as_str()?, params.as_slice()) {
        ("quadratic", [c]) => Some(Curve::Quadratic(pair(c)?)),
        ("cubic", [c1, c2]) => Some(Curve::Cubic(pair(c1)?, pair(c2)?)),
        ("circle", [radius, large, right]) => Some(Curve::Arc {
            radius: radius.as_f64()? * metres,
            large: flag(large)?,
            counter_clockwise: flag(right)?,
        }),
        _ => None,
    }
}

/// `[x, y]`.
fn pair(value: &Value) -> Option<Vector2> {
    match value.as_array()?.as_slice() {
        [x, y] => Some(Vector2::new(x.as_f64()?, y.as_f64()?)),
        _ => None,
    }
}

/// A flag written as a number (0 or 1) or a boolean.
fn flag(value: &Value) -> Option<bool> {
    value.as_bool().or_else(|| value.as_f64().map(|v| v != 0.0))
}

fn read_stitches(
    path: &Path,
    stitches: Option<&Value>,
) -> Result<Vec<[(String, usize); 2]>, FileError> {
    let Some(stitches) = stitches else {
        return Ok(Vec::new());
    };
    let list = stitches
        .as_array()
        .ok_or_else(|| FileError::field(path, "pattern.stitches", "must be a list of stitches"))?;
    list.iter()
        .enumerate()
        .map(|(s, stitch)| {
            let side = |v: &Value| {
                Some((
                    v.get("panel")?.as_str()?.to_string(),
                    v.get("edge")?.as_u64()? as usize,
                ))
            };
            match stitch.as_array().map(Vec::as_slice) {
                Some([a, b]) => side(a).zip(side(b)).map(|(a, b)| [a, b]),
                _ => None,
            }
            .ok_or_else(|| {
                FileError::field(
                    path,
                    &format!("pattern.stitches[{s}]"),
                    "must be two {\"panel\": name, \"edge\": index} sides",
                )
            })
        })
        .collect()
}
