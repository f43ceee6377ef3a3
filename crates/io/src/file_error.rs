//! The error of the garment, prediction and scene-level files, and the
//! reading and writing of JSON every format shares.

use std::path::Path;

/// Why a file could not be read or written. Every message names the file
/// and, where one is at fault, the field.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The file cannot be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not valid JSON (truncated, or not JSON at all).
    #[error("{path}: not valid JSON: {reason}")]
    Syntax {
        /// The file.
        path: String,
        /// The parser's message.
        reason: String,
    },
    /// A field is missing or wrong.
    #[error("{path}: field {field}: {reason}")]
    Field {
        /// The file.
        path: String,
        /// The field, as a JSON path (`sizes.trunk_width_m`).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A sewing pattern's panels or stitches do not make a garment.
    #[error("{path}: {source}")]
    Pattern {
        /// The file.
        path: String,
        /// What is wrong.
        source: drape_garment::PatternError,
    },
    /// An object has a key the format does not have (a typo, usually).
    #[error("{path}: {unknown}")]
    UnknownKey {
        /// The file.
        path: String,
        /// The key and the one it probably meant.
        unknown: UnknownKey,
    },
}

impl FileError {
    /// A field error of the file `path`.
    pub fn field(path: impl AsRef<Path>, field: &str, reason: impl Into<String>) -> FileError {
        FileError::Field {
            path: path.as_ref().display().to_string(),
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// A key an object of a drape format does not allow, and the allowed key it
/// probably meant. Shared by every drape-format reader, so that a misspelt
/// key is refused rather than silently ignored.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownKey {
    /// The key found.
    pub key: String,
    /// The object it sits in, as a JSON path (`left`, `states[0]`); empty
    /// at the top level.
    pub parent: String,
    /// The nearest allowed key (edit distance at most 2), if any.
    pub suggestion: Option<String>,
    /// Every allowed key, for the message when nothing is near.
    pub allowed: Vec<String>,
}

impl std::fmt::Display for UnknownKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "unknown key {:?}", self.key)?;
        if !self.parent.is_empty() {
            write!(f, " in {}", self.parent)?;
        }
        match &self.suggestion {
            Some(s) => write!(f, " (did you mean {s:?}?)"),
            None => write!(f, " (expected one of: {})", self.allowed.join(", ")),
        }
    }
}

/// Checks that every key of `object` is one of `allowed`; `parent` names
/// the object in the error (empty at the top level). A value that is not an
/// object passes: its shape is the readers' business.
pub fn check_keys(
    object: &serde_json::Value,
    parent: &str,
    allowed: &[&str],
) -> Result<(), UnknownKey> {
    let Some(map) = object.as_object() else {
        return Ok(());
    };
    match map.keys().find(|k| !allowed.contains(&k.as_str())) {
        None => Ok(()),
        Some(key) => Err(UnknownKey {
            key: key.clone(),
            parent: parent.to_string(),
            suggestion: nearest(key, allowed).map(str::to_string),
            allowed: allowed.iter().map(|a| a.to_string()).collect(),
        }),
    }
}

/// Refuses a key of `object` not in `allowed`, naming the file.
pub(crate) fn known_keys(
    path: &Path,
    object: &serde_json::Value,
    parent: &str,
    allowed: &[&str],
) -> Result<(), FileError> {
    check_keys(object, parent, allowed).map_err(|unknown| FileError::UnknownKey {
        path: path.display().to_string(),
        unknown,
    })
}

/// The allowed key nearest `key` by edit distance (case-insensitive), if
/// within 2; the first such in `allowed` on a tie.
fn nearest<'a>(key: &str, allowed: &[&'a str]) -> Option<&'a str> {
    let key = key.to_lowercase();
    allowed
        .iter()
        .map(|a| (strsim::osa_distance(&key, &a.to_lowercase()), *a))
        .filter(|&(d, _)| d <= 2)
        .min_by_key(|&(d, _)| d)
        .map(|(_, a)| a)
}

/// Reads a JSON file.
pub fn read_json(path: impl AsRef<Path>) -> Result<serde_json::Value, FileError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| FileError::Io {
        path: path.display().to_string(),
        source,
    })?;
    parse_json(&text).map_err(|e| FileError::Syntax {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}

/// Parses JSON text as serde_json does, but refuses an object that names a
/// key twice: serde_json keeps the last silently, so a key added by hand
/// instead of changed (a second `"trunk_width_m"`) would pass for the later
/// value.
pub(crate) fn parse_json(text: &str) -> Result<serde_json::Value, serde_json::Error> {
    use serde::de::DeserializeSeed;
    let mut de = serde_json::Deserializer::from_str(text);
    let value = UniqueKeys.deserialize(&mut de)?;
    de.end()?;
    Ok(value)
}

/// A `serde_json::Value` seed that refuses a repeated key.
#[derive(Clone, Copy)]
struct UniqueKeys;

impl<'de> serde::de::DeserializeSeed<'de> for UniqueKeys {
    type Value = serde_json::Value;

    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for UniqueKeys {
    type Value = serde_json::Value;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, b: bool) -> Result<Self::Value, E> {
        Ok(b.into())
    }

    fn visit_i64<E>(self, n: i64) -> Result<Self::Value, E> {
        Ok(n.into())
    }

    fn visit_u64<E>(self, n: u64) -> Result<Self::Value, E> {
        Ok(n.into())
    }

    fn visit_f64<E>(self, x: f64) -> Result<Self::Value, E> {
        Ok(serde_json::Number::from_f64(x).map_or(serde_json::Value::Null, Into::into))
    }

    fn visit_str<E>(self, s: &str) -> Result<Self::Value, E> {
        Ok(s.into())
    }

    fn visit_string<E>(self, s: String) -> Result<Self::Value, E> {
        Ok(s.into())
    }

    fn visit_unit<E>(self) -> Result<Self::Value, E> {
        Ok(serde_json::Value::Null)
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element_seed(self)? {
            items.push(item);
        }
        Ok(items.into())
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut object = serde_json::Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if object.contains_key(&key) {
                return Err(serde::de::Error::custom(format!("key {key:?} given twice")));
            }
            let value = map.next_value_seed(self)?;
            object.insert(key, value);
        }
        Ok(object.into())
    }
}

/// Creates the folder `dir` and its parents; a file in their place is
/// named, with what to do, instead of the system's "File exists".
pub fn create_folder(dir: impl AsRef<Path>) -> std::io::Result<()> {
    let dir = dir.as_ref();
    if let Some(file) = dir.ancestors().find(|a| a.is_file()) {
        return Err(std::io::Error::other(format!(
            "{} is a file, not a folder: give a path in a folder",
            file.display()
        )));
    }
    std::fs::create_dir_all(dir)
}

/// How a JSON file lays its value out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JsonLayout {
    /// Indented, a key or an item to a line: the files people read.
    Pretty,
    /// No whitespace: the twin shapes' cache, thousands of points no one
    /// reads by eye.
    OneLine,
}

/// Writes `text` to `path`, creating the parent folder: what every JSON and
/// YAML writer of `io` ends in. The error is the system's; the caller names
/// the file in its own.
pub(crate) fn write_text(path: &Path, text: &str) -> std::io::Result<()> {
    if let Some(parent) = path.parent() {
        create_folder(parent)?;
    }
    std::fs::write(path, text)
}

/// Writes a JSON value in `layout` with a final newline, creating the
/// parent folder: every JSON file drape writes goes through here, so they
/// all end alike. The error is the system's, for a writer whose error type
/// is its own to name the file in ([`write_json`]'s [`FileError`], a rig's
/// or a pose's `RigFileError`, a benchmark's).
pub fn write_json_file(
    path: impl AsRef<Path>,
    value: &serde_json::Value,
    layout: JsonLayout,
) -> std::io::Result<()> {
    let mut text = match layout {
        JsonLayout::Pretty => serde_json::to_string_pretty(value),
        JsonLayout::OneLine => serde_json::to_string(value),
    }
    .expect("a JSON value serialises");
    text.push('\n');
    write_text(path.as_ref(), &text)
}

/// Writes a JSON value, pretty-printed with a final newline, creating the
/// parent folder ([`write_json_file`]), naming the file in the error.
pub fn write_json(path: impl AsRef<Path>, value: &serde_json::Value) -> Result<(), FileError> {
    let path = path.as_ref();
    write_json_file(path, value, JsonLayout::Pretty).map_err(|source| FileError::Io {
        path: path.display().to_string(),
        source,
    })
}

/// Checks `"format"` of the file `path`'s `value` is `expected`.
pub fn check_format(
    path: impl AsRef<Path>,
    value: &serde_json::Value,
    expected: &str,
) -> Result<(), FileError> {
    match value.get("format").and_then(|f| f.as_str()) {
        Some(f) if f == expected => Ok(()),
        Some(f) => Err(FileError::field(
            path,
            "format",
            format!("is {f:?}, expected {expected:?}"),
        )),
        None => Err(FileError::field(
            path,
            "format",
            format!("missing; expected {expected:?}"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn a_file_where_a_folder_should_be_is_named() {
        let tmp = tempfile::Builder::new()
            .prefix("drape-create-")
            .tempdir()
            .unwrap();
        let dir = tmp.path();
        let file = dir.join("taken");
        std::fs::write(&file, "").unwrap();
        let e = create_folder(file.join("sub")).unwrap_err().to_string();
        assert!(
            e.ends_with("taken is a file, not a folder: give a path in a folder"),
            "{e}"
        );
        assert!(create_folder(dir.join("new/sub")).is_ok());
    }

    #[test]
    fn unknown_keys_are_named_with_the_nearest_allowed() {
        let allowed = ["format", "style", "sizes", "material"];
        assert!(check_keys(&json!({"style": 1, "sizes": {}}), "", &allowed).is_ok());
        let e = check_keys(&json!({"szies": {}}), "", &allowed).unwrap_err();
        assert_eq!(
            e.to_string(),
            r#"unknown key "szies" (did you mean "sizes"?)"#
        );
        let e = check_keys(&json!({"materail": 1}), "", &allowed).unwrap_err();
        assert_eq!(e.suggestion.as_deref(), Some("material"));
        let e = check_keys(&json!({"colour": 1}), "garment", &allowed).unwrap_err();
        assert_eq!(
            e.to_string(),
            r#"unknown key "colour" in garment (expected one of: format, style, sizes, material)"#
        );
        assert_eq!(
            nearest("world_from_lef", &["world_from_left"]),
            Some("world_from_left")
        );
    }
}
