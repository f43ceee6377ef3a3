//! Twin shape files, `drape.twins/2`: a twin garment's shapes at each hold,
//! as `drape bench paper --ceiling` keeps them (`S/<material>/twins.json`).
//! The twin is a second garment of the same make (its sizes off by a few
//! percent) held in the cell; its shapes stand in for a perfect prediction
//! model.
//!
//! ```json
//! {"format": "drape.twins/2", "holds": {"node:1": {"nodes": [[x, y, z], ...],
//!  "vertices": [[x, y, z], ...]}, ...}, "sizes": {"trunk_width_m": 0.52, ...},
//!  "triangles": [[a, b, c], ...]}
//! ```
//!
//! One line of compact JSON, and its line end. Points are in each hold's grip frame, metres:
//! `nodes` the coarse nodes (node k at index k − 1), `vertices` the dense
//! mesh's, whose `triangles` (0-based vertex indices) are the same at every
//! hold. `sizes` are the twin's. The format is checked before the keys, so
//! that a file of another version is told apart by its `format` alone
//! ([`is_other_version`]).

use std::collections::BTreeMap;
use std::path::Path;

use drape_garment::HoldSpec;
use drape_geom::Point3;
use serde_json::{Value, json};

use crate::file_error::{
    FileError, JsonLayout, check_format, known_keys, read_json, write_json_file,
};
use crate::prediction::points_of;

/// The format tag.
pub const FORMAT: &str = "drape.twins/2";

/// A twin garment's shapes, one per hold, over one dense mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct TwinShapes {
    /// The twin's sizes, metres, by name.
    pub sizes: BTreeMap<String, f64>,
    /// The dense mesh's triangles, the same at every hold.
    pub triangles: Vec<[usize; 3]>,
    /// The shapes: in the order given when written, in the file's order
    /// (by the hold's text) when read.
    pub shapes: Vec<TwinShape>,
}

/// The twin held at one point, in its grip frame.
#[derive(Clone, Debug, PartialEq)]
pub struct TwinShape {
    /// Where it is held.
    pub held: HoldSpec,
    /// The coarse nodes, metres (node k at index k − 1).
    pub nodes: Vec<Point3>,
    /// Every vertex of the dense mesh, metres.
    pub vertices: Vec<Point3>,
}

impl TwinShapes {
    /// The shape held at `held`, if the file has it.
    pub fn at(&self, held: &HoldSpec) -> Option<&TwinShape> {
        self.shapes.iter().find(|s| s.held == *held)
    }
}

/// The top-level keys of a twin file.
const KEYS: [&str; 4] = ["format", "sizes", "triangles", "holds"];
/// The keys of a hold's shape.
const SHAPE_KEYS: [&str; 2] = ["nodes", "vertices"];

/// The JSON of a twin file.
pub fn twins_to_value(twins: &TwinShapes) -> Value {
    let points =
        |ps: &[Point3]| -> Vec<Value> { ps.iter().map(|p| json!([p.x, p.y, p.z])).collect() };
    let holds: serde_json::Map<String, Value> = twins
        .shapes
        .iter()
        .map(|shape| {
            (
                shape.held.to_string(),
                json!({"nodes": points(&shape.nodes), "vertices": points(&shape.vertices)}),
            )
        })
        .collect();
    json!({
        "format": FORMAT,
        "sizes": twins.sizes,
        "triangles": twins.triangles,
        "holds": holds,
    })
}

/// Writes a twin file (one line of JSON), creating its folder.
pub fn write_twins(path: impl AsRef<Path>, twins: &TwinShapes) -> Result<(), FileError> {
    let path = path.as_ref();
    write_json_file(path, &twins_to_value(twins), JsonLayout::OneLine).map_err(|source| {
        FileError::Io {
            path: path.display().to_string(),
            source,
        }
    })
}

/// Whether `error` (of [`read_twins`]) is that of a file of another version
/// of the format, or of none: one that was never this format's, which a
/// cache computes again rather than refuses. A file that cannot be read,
/// is not JSON, or whose `format` is missing or another.
pub fn is_other_version(error: &FileError) -> bool {
    match error {
        FileError::Io { .. } | FileError::Syntax { .. } => true,
        FileError::Field { field, .. } => field == "format",
        FileError::UnknownKey { .. } | FileError::Pattern { .. } => false,
    }
}

/// Reads and validates a twin file.
pub fn read_twins(path: impl AsRef<Path>) -> Result<TwinShapes, FileError> {
    let path = path.as_ref();
    let value = read_json(path)?;
    check_format(path, &value, FORMAT)?;
    known_keys(path, &value, "", &KEYS)?;
    let sizes = value
        .get("sizes")
        .and_then(Value::as_object)
        .and_then(|sizes| {
            sizes
                .iter()
                .map(|(name, v)| Some((name.clone(), v.as_f64().filter(|x| x.is_finite())?)))
                .collect::<Option<BTreeMap<_, _>>>()
        })
        .ok_or_else(|| FileError::field(path, "sizes", "must map each size's name to metres"))?;
    let triangles = value
        .get("triangles")
        .and_then(Value::as_array)
        .and_then(|ts| ts.iter().map(triangle_of).collect::<Option<Vec<_>>>())
        .filter(|ts| !ts.is_empty())
        .ok_or_else(|| {
            FileError::field(
                path,
                "triangles",
                "must be a non-empty list of [a, b, c] vertex indices",
            )
        })?;
    let holds = value
        .get("holds")
        .and_then(Value::as_object)
        .ok_or_else(|| FileError::field(path, "holds", "missing or not an object"))?;
    let mut shapes = Vec::with_capacity(holds.len());
    for (key, shape) in holds {
        let field = |name: &str| format!("holds.{key}.{name}");
        let held: HoldSpec = key
            .parse()
            .map_err(|e: String| FileError::field(path, &format!("holds.{key}"), e))?;
        known_keys(path, shape, &format!("holds.{key}"), &SHAPE_KEYS)?;
        let points = |name: &str| {
            shape
                .get(name)
                .and_then(Value::as_array)
                .and_then(|ps| points_of(ps))
                .ok_or_else(|| {
                    FileError::field(path, &field(name), "must be a list of [x, y, z] in metres")
                })
        };
        let (nodes, vertices) = (points("nodes")?, points("vertices")?);
        if let Some(t) = triangles.iter().flatten().find(|&&v| v >= vertices.len()) {
            return Err(FileError::field(
                path,
                &field("vertices"),
                format!(
                    "has {} vertices; the triangles name vertex {t}",
                    vertices.len()
                ),
            ));
        }
        shapes.push(TwinShape {
            held,
            nodes,
            vertices,
        });
    }
    Ok(TwinShapes {
        sizes,
        triangles,
        shapes,
    })
}

/// `[a, b, c]` as a triangle.
fn triangle_of(value: &Value) -> Option<[usize; 3]> {
    match value.as_array()?.as_slice() {
        [a, b, c] => Some([
            a.as_u64()? as usize,
            b.as_u64()? as usize,
            c.as_u64()? as usize,
        ]),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use drape_garment::NodeId;

    /// A fresh scratch folder, removed when the value returned is dropped.
    fn temp_dir() -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix("drape-io-twins-")
            .tempdir()
            .unwrap()
    }

    /// The path of a file `name` in the scratch folder `dir`.
    fn temp_file(dir: &tempfile::TempDir, name: &str) -> std::path::PathBuf {
        dir.path().join(name)
    }

    fn twins() -> TwinShapes {
        let p = |x: f64| Point3::new(x, 0.25, -1e-17);
        TwinShapes {
            sizes: [("side_m".to_string(), 0.51), ("width_m".to_string(), 0.3)].into(),
            triangles: vec![[0, 1, 2], [2, 1, 3]],
            shapes: vec![
                TwinShape {
                    held: HoldSpec::Node(NodeId(2)),
                    nodes: vec![p(0.1), p(0.2)],
                    vertices: vec![p(0.0), p(0.1), p(0.2), p(1.0 / 3.0)],
                },
                TwinShape {
                    held: HoldSpec::Mid(NodeId(1), NodeId(2)),
                    nodes: vec![p(0.3), p(0.4)],
                    vertices: vec![p(0.5), p(0.6), p(0.7), p(0.8)],
                },
            ],
        }
    }

    #[test]
    fn a_twin_file_reads_back_bit_exactly_as_one_line() {
        let dir = temp_dir();
        let path = temp_file(&dir, "back.json");
        write_twins(&path, &twins()).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let line = text.strip_suffix('\n').expect("the line ends");
        assert!(!line.contains('\n') && !line.contains(' '), "{text}");
        assert!(text.starts_with(r#"{"format":"drape.twins/2","holds":{"mid:1-2":"#));
        let read = read_twins(&path).unwrap();
        assert_eq!(read.sizes, twins().sizes);
        assert_eq!(read.triangles, twins().triangles);
        for shape in &twins().shapes {
            assert_eq!(read.at(&shape.held), Some(shape));
        }
        assert_eq!(read.at(&HoldSpec::Node(NodeId(1))), None);
    }

    #[test]
    fn a_bad_twin_file_is_refused_in_one_line_naming_the_file_and_field() {
        let value = twins_to_value(&twins());
        let dir = temp_dir();
        let refused_text = |name: &str, text: &str| {
            let path = temp_file(&dir, name);
            std::fs::write(&path, text).unwrap();
            let e = read_twins(&path).unwrap_err();
            let message = e.to_string();
            assert!(
                message.starts_with(&path.display().to_string()) && !message.contains('\n'),
                "{message}"
            );
            (e, message)
        };
        let refused = |name: &str, value: &Value| refused_text(name, &value.to_string());
        let mut v = value.clone();
        v["format"] = json!("drape.twins/1");
        v["shapes"] = json!({});
        let (e, message) = refused("old.json", &v);
        assert!(
            is_other_version(&e) && message.contains("format"),
            "{message}"
        );
        let mut v = value.clone();
        v["triangle"] = v["triangles"].take();
        let (e, message) = refused("typo.json", &v);
        assert!(!is_other_version(&e), "{message}");
        assert!(message.contains(r#"did you mean "triangles""#), "{message}");
        let mut v = value.clone();
        v["holds"]["node:2"]["normals"] = json!([]);
        let (_, message) = refused("key.json", &v);
        assert!(
            message.contains(r#"unknown key "normals" in holds.node:2"#),
            "{message}"
        );
        let mut v = value.clone();
        v["holds"]["node:2"]["vertices"] = json!([[0.0, 0.0, 0.0]]);
        let (_, message) = refused("short.json", &v);
        assert!(
            message.contains("holds.node:2.vertices: has 1 vertices"),
            "{message}"
        );
        let mut v = value.clone();
        v["holds"]["node:2"]["nodes"][0] = json!([0.0, 1.0]);
        let (_, message) = refused("point.json", &v);
        assert!(message.contains("holds.node:2.nodes"), "{message}");
        let mut v = value.clone();
        v["holds"]["nod:2"] = v["holds"]["node:2"].take();
        let (_, message) = refused("hold.json", &v);
        assert!(
            message.contains("holds.nod:2") && message.contains("not node:N"),
            "{message}"
        );
        let (e, _) = refused_text("truncated.json", r#"{"format": "drape.twins/2", "#);
        assert!(is_other_version(&e));
        assert!(is_other_version(
            &read_twins(temp_file(&dir, "absent.json")).unwrap_err()
        ));
    }
}
