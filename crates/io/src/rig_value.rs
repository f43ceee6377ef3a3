//! Reading calibration documents (JSON or YAML) as `serde_json::Value`s with
//! errors that name the file and the field. Shared by the rig, pose, OpenCV,
//! ROS and cloth-competition readers.

use std::path::Path;

use drape_geom::Real;
use serde_json::Value;

use crate::rig::RigFileError;

/// A parsed document and where it came from.
pub(crate) struct Doc {
    /// The file, as its errors name it.
    pub path: String,
    pub value: Value,
}

pub(crate) fn read_text(path: &Path) -> Result<String, RigFileError> {
    std::fs::read_to_string(path).map_err(|source| RigFileError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// JSON or YAML by content: JSON documents start with `{` or `[`. `path`
/// is the file the text was read from.
pub(crate) fn parse(path: &Path, text: &str) -> Result<Doc, RigFileError> {
    let path = path.display().to_string();
    let trimmed = text.trim_start();
    let value = if trimmed.starts_with('{') || trimmed.starts_with('[') {
        crate::file_error::parse_json(text).map_err(|e| RigFileError::Syntax {
            path: path.clone(),
            syntax: "JSON",
            reason: e.to_string(),
        })?
    } else {
        // OpenCV writes a `%YAML:1.0` directive, which is not YAML 1.2's
        // `%YAML 1.0` spelling; normalise it before parsing.
        let text = match trimmed.strip_prefix("%YAML:") {
            Some(rest) => format!("%YAML {rest}"),
            None => text.to_string(),
        };
        // Non-finite floats (`.nan`) arrive as text, so that the error names
        // the field they sit in.
        let mut yaml_options = serde_saphyr::Options::default();
        yaml_options.non_finite_float_policy = serde_saphyr::NonFiniteFloatPolicy::AsString;
        serde_saphyr::from_str_with_options::<Value>(&text, yaml_options).map_err(|e| {
            RigFileError::Syntax {
                path: path.clone(),
                syntax: "YAML",
                reason: e.to_string().lines().next().unwrap_or("").to_string(),
            }
        })?
    };
    if !value.is_object() && !value.is_array() {
        return Err(RigFileError::Unrecognised {
            path,
            reason: "empty, or a single value, not a calibration: give a drape.rig/1 JSON, an OpenCV YAML, a ROS camera_info pair or a cloth-competition folder".into(),
        });
    }
    Ok(Doc { path, value })
}

pub(crate) fn read_doc(path: &Path) -> Result<Doc, RigFileError> {
    parse(path, &read_text(path)?)
}

impl Doc {
    pub fn invalid(&self, field: &str, reason: impl Into<String>) -> RigFileError {
        RigFileError::Invalid {
            path: self.path.clone(),
            field: field.to_string(),
            reason: reason.into(),
        }
    }

    /// Refuses a key of the object `v` not in `allowed` (see
    /// [`crate::file_error::check_keys`]); `parent` names the object.
    pub fn check_keys(
        &self,
        v: &Value,
        parent: &str,
        allowed: &[&str],
    ) -> Result<(), RigFileError> {
        crate::file_error::check_keys(v, parent, allowed).map_err(|unknown| {
            RigFileError::UnknownKey {
                path: self.path.clone(),
                unknown,
            }
        })
    }

    pub fn missing(&self, key: &str) -> RigFileError {
        RigFileError::Missing {
            path: self.path.clone(),
            key: key.to_string(),
        }
    }

    /// The first of `keys` present at the top level, with its name.
    pub fn find<'a>(&'a self, keys: &[&'static str]) -> Option<(&'static str, &'a Value)> {
        keys.iter().find_map(|k| self.value.get(k).map(|v| (*k, v)))
    }

    /// A top-level key that must be present (first of the alternatives).
    pub fn require<'a>(
        &'a self,
        keys: &[&'static str],
    ) -> Result<(&'static str, &'a Value), RigFileError> {
        self.find(keys)
            .ok_or_else(|| self.missing(&alternatives(keys)))
    }

    /// A nested key that must be present.
    pub fn child<'a>(
        &self,
        parent: &'a Value,
        parent_name: &str,
        key: &str,
    ) -> Result<&'a Value, RigFileError> {
        parent
            .get(key)
            .ok_or_else(|| self.missing(&format!("{parent_name}.{key}")))
    }

    /// A finite number.
    pub fn number(&self, v: &Value, field: &str) -> Result<Real, RigFileError> {
        match v.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(self.invalid(
                field,
                format!("expected a finite number, got {}", describe(v)),
            )),
        }
    }

    /// A finite number under `parent.key`.
    pub fn number_at(
        &self,
        parent: &Value,
        parent_name: &str,
        key: &str,
    ) -> Result<Real, RigFileError> {
        self.number(
            self.child(parent, parent_name, key)?,
            &format!("{parent_name}.{key}"),
        )
    }

    /// A positive integer (image sizes).
    pub fn size(&self, v: &Value, field: &str) -> Result<u32, RigFileError> {
        let x = self.number(v, field)?;
        if x >= 1.0 && x.fract() == 0.0 && x <= u32::MAX as Real {
            Ok(x as u32)
        } else {
            Err(self.invalid(
                field,
                format!("expected a positive whole number of pixels, got {x}"),
            ))
        }
    }

    /// A flat array of finite numbers.
    pub fn numbers(&self, v: &Value, field: &str) -> Result<Vec<Real>, RigFileError> {
        let items = v.as_array().ok_or_else(|| {
            self.invalid(
                field,
                format!("expected a list of numbers, got {}", describe(v)),
            )
        })?;
        items
            .iter()
            .enumerate()
            .map(|(i, x)| self.number(x, &format!("{field}[{i}]")))
            .collect()
    }

    /// A fixed-length array of finite numbers.
    pub fn array<const N: usize>(&self, v: &Value, field: &str) -> Result<[Real; N], RigFileError> {
        let values = self.numbers(v, field)?;
        values.try_into().map_err(|values: Vec<Real>| {
            self.invalid(field, format!("expected {N} numbers, got {}", values.len()))
        })
    }

    /// A matrix given as `{rows, cols, data}` (OpenCV `!!opencv-matrix`, ROS
    /// camera_info), as a list of rows, or as a flat row-major list. With
    /// explicit rows and cols the shape must be `rows × cols` exactly (a
    /// vector may be a row or a column); a flat list must have
    /// `rows · cols` entries.
    pub fn matrix(
        &self,
        v: &Value,
        field: &str,
        rows: usize,
        cols: usize,
    ) -> Result<Vec<Real>, RigFileError> {
        let (got_rows, got_cols, data) = self.matrix_any(v, field)?;
        let flat_list = v.get("data").is_none() && got_rows == 1;
        let both_vectors = (rows == 1 || cols == 1) && (got_rows == 1 || got_cols == 1);
        let same_shape = (got_rows, got_cols) == (rows, cols);
        if !(same_shape || ((flat_list || both_vectors) && data.len() == rows * cols)) {
            return Err(self.invalid(
                field,
                format!("expected a {rows}×{cols} matrix, got {got_rows}×{got_cols}"),
            ));
        }
        Ok(data)
    }

    /// A matrix of any shape: `(rows, cols, row-major data)`, checking that
    /// `rows · cols` equals the number of entries.
    pub fn matrix_any(
        &self,
        v: &Value,
        field: &str,
    ) -> Result<(usize, usize, Vec<Real>), RigFileError> {
        if let Some(data) = v.get("data") {
            let data = self.numbers(data, &format!("{field}.data"))?;
            let dim = |key: &str| -> Result<usize, RigFileError> {
                let d = self.child(v, field, key)?;
                Ok(self.size(d, &format!("{field}.{key}"))? as usize)
            };
            let (rows, cols) = (dim("rows")?, dim("cols")?);
            if rows * cols != data.len() {
                return Err(self.invalid(
                    field,
                    format!(
                        "rows × cols = {rows} × {cols} = {} but data has {} entries",
                        rows * cols,
                        data.len()
                    ),
                ));
            }
            return Ok((rows, cols, data));
        }
        match v.as_array() {
            Some(items) if items.iter().all(|r| r.is_array()) && !items.is_empty() => {
                let rows: Vec<Vec<Real>> = items
                    .iter()
                    .enumerate()
                    .map(|(i, r)| self.numbers(r, &format!("{field}[{i}]")))
                    .collect::<Result<_, _>>()?;
                let cols = rows[0].len();
                if rows.iter().any(|r| r.len() != cols) {
                    return Err(self.invalid(field, "rows of different lengths"));
                }
                Ok((rows.len(), cols, rows.concat()))
            }
            Some(_) => {
                let data = self.numbers(v, field)?;
                Ok((1, data.len(), data))
            }
            None => Err(self.invalid(field, format!("expected a matrix, got {}", describe(v)))),
        }
    }
}

/// `"M1" (or K1, cameraMatrix1)`.
pub(crate) fn alternatives(keys: &[&str]) -> String {
    match keys {
        [] => String::new(),
        [one] => one.to_string(),
        [first, rest @ ..] => format!("{first} (or {})", rest.join(", ")),
    }
}

fn describe(v: &Value) -> String {
    match v {
        Value::Null => "null (a NaN or an empty value?)".into(),
        Value::String(s) => format!("the text {s:?}"),
        Value::Array(a) => format!("a list of {}", a.len()),
        Value::Object(_) => "a mapping".into(),
        other => other.to_string(),
    }
}
