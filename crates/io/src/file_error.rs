//! The error of the garment, prediction and scene-level files.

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
}

impl FileError {
    /// A field error.
    pub fn field(path: &str, field: &str, reason: impl Into<String>) -> FileError {
        FileError::Field {
            path: path.into(),
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// Reads a JSON file.
pub fn read_json(path: &str) -> Result<serde_json::Value, FileError> {
    let text = std::fs::read_to_string(path).map_err(|source| FileError::Io {
        path: path.into(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|e| FileError::Syntax {
        path: path.into(),
        reason: e.to_string(),
    })
}

/// Writes a JSON value, pretty-printed, creating the parent folder.
pub fn write_json(path: &str, value: &serde_json::Value) -> Result<(), FileError> {
    let io = |source| FileError::Io {
        path: path.into(),
        source,
    };
    if let Some(parent) = std::path::Path::new(path).parent() {
        std::fs::create_dir_all(parent).map_err(io)?;
    }
    let mut text = serde_json::to_string_pretty(value).expect("a JSON value serialises");
    text.push('\n');
    std::fs::write(path, text).map_err(io)
}

/// Checks `"format"` is `expected`.
pub fn check_format(
    path: &str,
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
